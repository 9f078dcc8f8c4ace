"""Network scenarios (a `[network]` table): the package computes what `gfmswing run`
computes on the same file (summary bit for bit, machines.* and buses.* value for value),
with the documented columns and dtypes, and refuses what the CLI refuses."""

from __future__ import annotations

import math
import subprocess

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

import gfmswing
from conftest import REPO, _binary, read_json
from test_cli_parity import assert_same_json, sets

KUNDUR = "cases/networks/kundur-gfm-fault.toml"
IEEE9 = "cases/networks/ieee9-line-fault.toml"

MACHINES = {
    "t_s": "float64", "device": "string", "kind": "string", "delta_deg": "float64",
    "omega_pu": "float64", "p_pu": "float64", "q_pu": "float64", "i_pu": "float64",
}
BUSES = {"t_s": "float64", "bus": "int64", "v_pu": "float64", "angle_deg": "float64"}
RELATIVE = {
    "t_s": "float64", "device": "string", "kind": "string", "in_service": "bool",
    "delta_ref_deg": "float64", "delta_rel_deg": "float64",
}
POWERFLOW = {"bus": "int64", "kind": "string", "energised": "bool", "vm_pu": "float64", "va_deg": "float64"}
DEVICES = {
    "device": "string", "kind": "string", "lost_synchronism": "bool", "lost_at_s": "float64",
    "max_angle_deg": "float64",
}

# Kundur's fault held long enough for the areas to separate (the shipped 0.1 s is stable).
LOST = {"solver.t_end_s": 4.0, "events.0.duration_s": 0.5}


def dtypes(df):
    return {c: str(t) for c, t in df.dtypes.items()}


def same_bits(a, b):
    return all(
        (math.isnan(x) and math.isnan(y)) or float(x).hex() == float(y).hex() for x, y in zip(a, b)
    ) and len(a) == len(b)


@pytest.fixture(scope="module")
def kundur():
    return gfmswing.run(gfmswing.NetworkScenario.load(REPO / KUNDUR, **{"solver.t_end_s": 3.0}))


@pytest.mark.parametrize(
    "path, extra",
    [
        (KUNDUR, {}),
        (KUNDUR, LOST),
        (IEEE9, {"solver.t_end_s": 2.0}),
    ],
)
def test_network_summary_and_tables_equal_the_cli(cli, in_repo, tmp_path, path, extra):
    cli("run", path, "--out", tmp_path, *sets(extra))
    want = read_json(tmp_path / "summary.json")
    r = gfmswing.run(gfmswing.NetworkScenario.load(path, **extra))
    assert isinstance(r, gfmswing.NetworkResult)
    assert want["gfmswing_version"].split()[0] == gfmswing.version().split()[0]
    want["gfmswing_version"] = gfmswing.version()
    assert_same_json(r.summary, want)
    assert r.stable == want["stability"]["stable"]
    assert r.reference == want["stability"]["reference"]
    devs = want["stability"]["devices"]
    assert r.lost_synchronism == {d["device"]: d["lost_at_s"] for d in devs if d["lost_synchronism"]}
    assert r.max_angle_deg == {d["device"]: d["max_angle_deg"] for d in devs}
    # machines.csv, value for value (the CSV's floats are Rust's shortest round trip).
    lines = (tmp_path / "machines.csv").read_text().splitlines()
    m = r.machines
    assert lines[0].split(",") == list(m.columns) == list(MACHINES)
    assert len(lines) - 1 == len(m) == want["rows"] * len(devs)
    cells = [line.split(",") for line in lines[1:]]
    for j, name in enumerate(m.columns):
        col = [c[j] for c in cells]
        if MACHINES[name] == "string":
            assert col == m[name].tolist(), name
        else:
            assert same_bits([float(x) if x else math.nan for x in col], m[name].to_numpy()), name
    # The Parquet files, column for column.
    for table, frame in (("machines", m), ("buses", r.buses)):
        pw = pq.read_table(tmp_path / f"{table}.parquet")
        have = r.to_arrow(table)
        assert have.column_names == pw.column_names == list(frame.columns)
        for name in pw.column_names:
            assert have.column(name).to_pylist() == pw.column(name).to_pylist(), f"{table}.{name}"


def test_tables_have_the_documented_dtypes(kundur):
    assert dtypes(kundur.machines) == MACHINES
    assert dtypes(kundur.buses) == BUSES
    assert dtypes(kundur.relative_angles) == RELATIVE
    assert dtypes(kundur.powerflow) == POWERFLOW
    assert dtypes(kundur.devices) == DEVICES
    n_dev, n_bus = len(kundur.devices), len(kundur.powerflow)
    rows = kundur.summary["rows"]
    assert (n_dev, n_bus) == (4, 11)
    assert len(kundur.machines) == rows * n_dev and len(kundur.buses) == rows * n_bus
    assert kundur.devices["device"].tolist() == ["2:1", "1:1", "3:1", "4:1"]
    assert kundur.devices["kind"].tolist() == ["gfm", "sg", "sg", "sg"]
    assert kundur.powerflow["bus"].tolist() == kundur.scenario.buses
    assert kundur.buses["bus"].iloc[:n_bus].tolist() == kundur.scenario.buses
    # The relative angles are row for row the machines', and their largest magnitudes are the
    # summary's.
    rel = kundur.relative_angles
    assert rel["t_s"].equals(kundur.machines["t_s"]) and rel["device"].equals(kundur.machines["device"])
    assert rel["in_service"].all()
    for d, g in rel.groupby("device", sort=False):
        assert float(np.abs(g["delta_rel_deg"]).max()) == kundur.max_angle_deg[d]
    assert kundur.reference == "centre of inertia"
    assert kundur.stable and kundur.lost_synchronism == {}
    for t in ("machines", "buses", "relative_angles", "powerflow"):
        assert kundur.to_arrow(t).num_rows == len(getattr(kundur, t))
    with pytest.raises(ValueError):
        kundur.to_arrow("trace")
    assert "stable" in repr(kundur)


def test_a_run_that_loses_synchronism_says_who_and_when(in_repo):
    r = gfmswing.run(gfmswing.NetworkScenario.load(KUNDUR, **LOST))
    assert not r.stable and r.lost_synchronism
    devs = r.devices.set_index("device")
    for d, t in r.lost_synchronism.items():
        assert devs.loc[d, "lost_synchronism"] and devs.loc[d, "lost_at_s"] == t
        g = r.relative_angles[r.relative_angles["device"] == d]
        # The first row past ±180° is at the time given.
        first = g.loc[np.abs(g["delta_rel_deg"]) > 180.0, "t_s"].iloc[0]
        assert first == t
    assert devs.loc[~devs["lost_synchronism"], "lost_at_s"].isna().all()


def test_overrides_dicts_and_text_give_the_same_scenario(in_repo):
    base = gfmswing.NetworkScenario.load(KUNDUR)
    sc = base.with_(**{"solver.t_end_s": 2.0, "network.gfm.0.limiter.kind": "adaptive"})
    assert base.overrides == [] and sc.overrides == [("solver.t_end_s", "2.0"), ("network.gfm.0.limiter.kind", '"adaptive"')]
    assert sc.t_end_s == 2.0 and base.t_end_s == 10.0
    assert sc.get("network.gfm.0.limiter.kind") == "adaptive"
    assert sc.get("events.0.duration_s") == 0.1
    assert sc.name == "kundur-gfm-fault" and sc.fidelity == "phasor"
    assert sc.file == KUNDUR and sc.source.endswith("kundur_v33.raw")
    assert sc.f_nominal_hz in (50.0, 60.0) and len(sc.buses) == 11
    assert isinstance(sc.warnings, list) and "buses=11" in repr(sc)
    with pytest.raises(KeyError):
        sc.get("network.nope")
    same = gfmswing.NetworkScenario.load(KUNDUR, **{"solver.t_end_s": 2.0, "network.gfm.0.limiter.kind": "adaptive"})
    a = gfmswing.run(sc).summary
    assert_same_json(gfmswing.run(same).summary, a)
    # A dict with the file's structure (dotted keys nested), the network files relative to
    # base_dir, and TOML text: the same run (only the file's name differs).
    d = {
        "name": "kundur-gfm-fault",
        "description": sc.description,
        "network": {"raw": "kundur_v33.raw", "dyr": "kundur.dyr",
                    "gfm": [{"bus": 2, "mbase_mva": 900.0, "limiter.kind": "adaptive"}]},
        "solver.t_end_s": 2.0,
        "events": [{"kind": "fault", "bus": 7, "t_s": 1.0, "duration_s": 0.1}],
    }
    b = gfmswing.run(gfmswing.NetworkScenario.from_dict(d, base_dir="cases/networks")).summary
    assert b["scenario_file"] == "<dict>"
    for k in ("stability", "powerflow", "rows", "scenario"):
        assert_same_json(b[k], a[k], k)
    text = (in_repo / KUNDUR).read_text()
    c = gfmswing.NetworkScenario.from_toml(text, name="k.toml", base_dir="cases/networks").with_(
        **{"solver.t_end_s": 2.0, "network.gfm.0.limiter.kind": "adaptive"})
    assert_same_json(gfmswing.run(c).summary["stability"], a["stability"])


def test_a_bad_field_is_a_config_error_with_field_value_and_range(in_repo, tmp_path):
    with pytest.raises(gfmswing.ConfigError) as e:
        gfmswing.NetworkScenario.load(KUNDUR, **{"solver.t_end_s": -1.0})
    err = e.value
    assert isinstance(err, ValueError)
    assert err.field == "solver.t_end_s" and err.value == "-1" and err.allowed
    assert err.file is None and str(err).startswith("keyword override: ")
    with pytest.raises(gfmswing.ConfigError) as e:
        gfmswing.NetworkScenario.load(KUNDUR).with_(**{"network.gfm.0.limiter.kind": "bogus"})
    assert e.value.field == "network.gfm.0.limiter.kind" and e.value.value == '"bogus"'
    assert "variable" in e.value.allowed
    # In a file: its name, line and column.
    p = tmp_path / "s.toml"
    p.write_text('[network]\nraw = "x.raw"\ndefault_machine = "fancy"\n')
    with pytest.raises(gfmswing.ConfigError) as e:
        gfmswing.NetworkScenario.load(p)
    err = e.value
    assert (err.field, err.value, err.file, err.line) == ("network.default_machine", '"fancy"', str(p), 3)
    assert "classical" in err.allowed
    with pytest.raises(gfmswing.ConfigError) as e:
        gfmswing.NetworkScenario.from_dict({"network": {"raw": "x.raw", "speed": 1}})
    assert e.value.field == "network.speed" and e.value.line is None


def test_a_bad_network_record_is_a_config_error_naming_file_line_and_field(in_repo, tmp_path):
    raw = (in_repo / "cases/networks/ieee9_v33.raw").read_text().splitlines()
    at = next(k for k, line in enumerate(raw) if line.lstrip().startswith("1,"))
    fields = raw[at].split(",")
    fields[2] = "abc"
    raw[at] = ",".join(fields)
    (tmp_path / "grid.raw").write_text("\n".join(raw))
    (tmp_path / "s.toml").write_text('[network]\nraw = "grid.raw"\n[solver]\nt_end_s = 1.0\n')
    with pytest.raises(gfmswing.ConfigError) as e:
        gfmswing.NetworkScenario.load(tmp_path / "s.toml")
    err = e.value
    assert err.file == str(tmp_path / "grid.raw") and err.line == at + 1
    assert err.field and err.value == "abc"


def test_emt_is_refused_as_the_cli_refuses_it(in_repo, tmp_path):
    sc = gfmswing.NetworkScenario.load(KUNDUR)
    for make in (
        lambda: gfmswing.run(sc, fidelity="emt"),
        lambda: gfmswing.NetworkScenario.load(KUNDUR, fidelity="emt"),
    ):
        with pytest.raises(gfmswing.ConfigError) as e:
            make()
        assert e.value.field == "fidelity" and e.value.allowed == "phasor"
        assert "EMT" in str(e.value)
    # (A shortened run moves its fault inside it: an event at or after the end is refused.)
    short = sc.with_(**{"solver.t_end_s": 0.5, "events.0.t_s": 0.2})
    assert gfmswing.run(short, fidelity="phasor").fidelity == "phasor"
    with pytest.raises(gfmswing.ConfigError) as e:
        sc.with_(**{"solver.t_end_s": 0.5})
    assert e.value.field == "events.0.t_s" and "not before the end of the run" in str(e.value)
    p = subprocess.run([str(_binary()), "run", KUNDUR, "--fidelity", "emt", "--out", str(tmp_path)],
                       capture_output=True, text=True)
    assert p.returncode == 2 and "EMT" in p.stderr


def test_a_network_file_is_not_a_smib_scenario(in_repo):
    for make in (
        lambda: gfmswing.Scenario.load(KUNDUR),
        lambda: gfmswing.Scenario.from_toml((in_repo / KUNDUR).read_text(), name="k.toml"),
    ):
        with pytest.raises(gfmswing.ConfigError) as e:
            make()
        assert e.value.field == "network" and "NetworkScenario" in str(e.value)
    with pytest.raises(TypeError):
        gfmswing.run(KUNDUR)


def test_delta_coi_draws_every_device_relative_to_the_reference(kundur, in_repo):
    import matplotlib.figure

    fig = gfmswing.plot.delta_coi(kundur)
    assert isinstance(fig, matplotlib.figure.Figure)
    ax = fig.axes[0]
    labels = [l.get_label() for l in ax.get_lines()]
    assert labels == ["2:1 gfm", "1:1 sg", "3:1 sg", "4:1 sg"]
    y = ax.get_lines()[0].get_ydata()
    want = kundur.relative_angles.query("device == '2:1'")["delta_rel_deg"].to_numpy()
    assert np.array_equal(y, want)
    assert "centre of inertia" in ax.get_title()
    one = gfmswing.plot.delta_coi(kundur, devices=["1:1"])
    assert [l.get_label() for l in one.axes[0].get_lines()] == ["1:1 sg"]
    with pytest.raises(ValueError):
        gfmswing.plot.delta_coi(kundur, devices=["9:9"])
    lost = gfmswing.run(gfmswing.NetworkScenario.load(KUNDUR, **LOST))
    ax = gfmswing.plot.delta_coi(lost).axes[0]
    crosses = [l for l in ax.get_lines() if l.get_marker() == "x"]
    assert len(crosses) == len(lost.lost_synchronism) > 0
    assert any("±180°" in l.get_label() for l in ax.get_lines())


def _two_bus(p_mw: float, load_bus: int = 2):
    """A slack bus with a classical machine feeding a load over a reactance (inline tables)."""
    return {
        "network": {
            "sbase_mva": 100.0,
            "bus": [{"number": 1, "type": "slack"}, {"number": 2}],
            "gen": [{"bus": 1, "p_mw": 0.0}],
            "load": [{"bus": load_bus, "p_mw": p_mw}],
            "branch": [{"from": 1, "to": 2, "x_pu": 0.1}],
            "default_machine": "classical",
        },
        "solver.t_end_s": 0.5,
    }


def test_inline_networks_run_and_bad_ones_raise_the_documented_errors():
    r = gfmswing.run(gfmswing.NetworkScenario.from_dict(_two_bus(50.0)))
    assert r.scenario.source == "<dict> [network]" and r.scenario.buses == [1, 2]
    assert r.stable and r.devices["device"].tolist() == ["1:1"]
    assert r.powerflow["kind"].tolist() == ["slack", "pq"]
    # Too much load: the power flow has no solution (a failed computation, no time).
    with pytest.raises(gfmswing.SimulationError) as e:
        gfmswing.run(gfmswing.NetworkScenario.from_dict(_two_bus(5000.0)))
    assert e.value.t_s is None and "power flow did not converge" in str(e.value)
    # A load at a bus that does not exist: bad input, not one field.
    with pytest.raises(gfmswing.InputError) as e:
        gfmswing.NetworkScenario.from_dict(_two_bus(50.0, load_bus=3))
    assert not isinstance(e.value, gfmswing.ConfigError) and "bus 3" in str(e.value)


# Distance relays at branch ends (docs/network-relays.md): the relay tables equal the files
# `gfmswing run` writes (events.csv, relays.parquet, relay_measurements.parquet, relays.json).
RELAYS_CASE = "cases/networks/kundur-relays-line-fault.toml"
RELAYS = {
    "relay": "string", "bus": "int64", "remote_bus": "int64", "ckt": "string", "verdict": "string",
    "psb": "bool", "ost": "bool", "ost_count": "int64", "zone_trips": "string",
    "first_trip_s": "float64", "breaker_open_s": "float64", "trips_breaker": "bool",
}
RELAY_EVENTS = {"t_s": "float64", "relay": "string", "element": "string", "event": "string"}
RELAY_MEASUREMENTS = {"t_s": "float64", "relay": "string", "r_pu": "float64", "x_pu": "float64"}
RELAY_TABLES = {"relays": RELAYS, "relay_events": RELAY_EVENTS, "relay_measurements": RELAY_MEASUREMENTS}


def time_text(t: float) -> str:
    """A time as events.csv writes it: nanoseconds, trailing zeros dropped, at least `.0`."""
    s = f"{t:.9f}".rstrip("0")
    return s + "0" if s.endswith(".") else s


def events_csv_text(ev) -> str:
    rows = [f"{time_text(t)},{r},{e},{k}\n" for t, r, e, k in ev.itertuples(index=False)]
    return "t_s,relay,element,event\n" + "".join(rows)


def nan_as_none(values):
    """Cells as the Parquet file has them: NaN and pandas' NA are null."""
    return [None if v is pd.NA or (isinstance(v, float) and math.isnan(v)) else v for v in values]


@pytest.fixture(scope="module")
def with_relays():
    return gfmswing.run(gfmswing.NetworkScenario.load(REPO / RELAYS_CASE))


@pytest.mark.parametrize(
    "path, extra, cli_extra",
    [
        (RELAYS_CASE, {}, []),
        # Kundur held long enough to separate, relays at every line end (not tripping
        # breakers): out-of-step, an electrical centre.
        (KUNDUR, {"relays": "all_lines", **LOST}, ["--set", 'relays="all_lines"', *sets(LOST)]),
    ],
)
def test_relay_tables_equal_the_cli_relay_files(cli, in_repo, tmp_path, path, extra, cli_extra):
    cli("run", path, "--out", tmp_path, *cli_extra)
    r = gfmswing.run(gfmswing.NetworkScenario.load(path, **extra))
    want = read_json(tmp_path / "summary.json")
    want["gfmswing_version"] = gfmswing.version()
    assert_same_json(r.summary, want)
    ids = [x["id"] for x in want["relays"]]
    assert r.relay_ids == ids == r.relays["relay"].tolist() and len(ids) == 16
    # events.csv, text for text (the frame's times are full precision, the file's nanoseconds).
    ev = r.relay_events
    assert (tmp_path / "events.csv").read_text() == events_csv_text(ev)
    assert len(ev) > 0 and (ev["element"] == "breaker").any() == (path == RELAYS_CASE)
    # relays.parquet and relay_measurements.parquet, column for column (the frames have NaN
    # where the file has null: no trip, no breaker operation, no measurement).
    for table, frame in (("relays", r.relays), ("relay_measurements", r.relay_measurements)):
        pw = pq.read_table(tmp_path / f"{table}.parquet")
        have = r.to_arrow(table)
        assert have.column_names == pw.column_names == list(frame.columns) == list(RELAY_TABLES[table])
        assert have.num_rows == pw.num_rows == len(frame) > 0
        for name in pw.column_names:
            want_col = pw.column(name).to_pylist()
            assert nan_as_none(have.column(name).to_pylist()) == want_col, f"{table}.{name}"
            assert nan_as_none(frame[name].tolist()) == want_col, f"{table}.{name}"
    # relays.csv: the same rows as text.
    lines = (tmp_path / "relays.csv").read_text().splitlines()
    assert lines[0].split(",") == list(RELAYS) and len(lines) - 1 == len(r.relays)
    for line, row in zip(lines[1:], r.relays.itertuples(index=False)):
        cells = line.split(",")
        assert cells[:5] == [row.relay, str(row.bus), str(row.remote_bus), row.ckt, row.verdict]
        assert cells[8] == ("" if row.zone_trips is pd.NA else row.zone_trips)
        assert [c == "true" for c in (cells[5], cells[6], cells[11])] == [row.psb, row.ost, row.trips_breaker]
    # relays.json and the summary's electrical centre.
    assert_same_json(r.relay_settings, read_json(tmp_path / "relays.json")["relays"], "relays.json")
    assert r.electrical_centre == want["electrical_centre"]
    for t in RELAY_TABLES:
        assert dtypes(getattr(r, t)) == RELAY_TABLES[t]
    if path == KUNDUR:
        assert not r.stable and r.electrical_centre and r.relays["ost"].any()


def test_relay_tables_have_the_documented_dtypes_and_meaning(with_relays):
    r = with_relays
    for t, want in RELAY_TABLES.items():
        assert dtypes(getattr(r, t)) == want, t
        assert r.to_arrow(t).num_rows == len(getattr(r, t))
    rel = r.relays.set_index("relay")
    # The faulted line 7-8 #1 is cleared by its own two relays in zone 1, breakers 50 ms later.
    for rid in ("7-8#1", "8-7#1"):
        assert rel.loc[rid, "zone_trips"] == "Z1" and rel.loc[rid, "first_trip_s"] == 0.5
        assert rel.loc[rid, "breaker_open_s"] == 0.55 and rel.loc[rid, "trips_breaker"]
    assert rel["zone_trips"].isna().sum() == len(rel) - 2
    assert (rel["verdict"] == "correct").all()
    ev = r.relay_events
    assert ev["t_s"].is_monotonic_increasing
    opens = ev[ev["element"] == "breaker"]
    assert sorted(opens["relay"]) == ["7-8#1", "8-7#1"] and (opens["event"] == "open").all()
    assert (opens["t_s"] == 0.55).all()
    m = r.relay_measurements
    assert set(m["relay"]) == set(r.relay_ids) and m["relay"].tolist() == sorted(m["relay"], key=r.relay_ids.index)
    # After its breaker opened a relay measures nothing (NaN).
    after = m[(m["relay"] == "7-8#1") & (m["t_s"] > 0.6)]
    assert len(after) and after["r_pu"].isna().all()
    s = {x["id"]: x for x in r.relay_settings}
    assert list(s) == r.relay_ids and s["7-8#1"]["breaker_time_s"] == 0.05
    assert {"settings", "set_by", "warnings", "branch", "reclose_s"} <= set(s["7-8#1"])
    assert r.electrical_centre == [] and r.summary["electrical_centre"] == []
    chars = r.relay_characteristics("7-8#1")
    assert [k for _, k, _, _ in chars].count("zone") == 3 and "blinder" in {k for _, k, _, _ in chars}
    with pytest.raises(KeyError):
        r.relay_characteristics("1-2#9")


def test_a_scenario_without_relays_has_empty_relay_tables(kundur):
    assert kundur.summary["relays"] == [] and kundur.summary["electrical_centre"] is None
    for t, want in RELAY_TABLES.items():
        df = getattr(kundur, t)
        assert len(df) == 0 and dtypes(df) == want, t
        a = kundur.to_arrow(t)
        assert a.num_rows == 0 and a.column_names == list(want)
    assert kundur.relay_settings == [] and kundur.relay_ids == [] and kundur.electrical_centre == []
    with pytest.raises(ValueError, match="no relays"):
        gfmswing.plot.rx_relays(kundur)


def test_rx_relays_draws_each_relay_over_its_characteristics(with_relays):
    import matplotlib.figure

    r = with_relays
    fig = gfmswing.plot.rx_relays(r)
    assert isinstance(fig, matplotlib.figure.Figure)
    panels = [a for a in fig.axes if a.get_visible()]
    assert [a.get_title() for a in panels] == [f"{i}: correct" for i in r.relay_ids]
    one = gfmswing.plot.rx_relays(r, relays=["7-8#1"])
    ax = one.axes[0]
    measured = next(l for l in ax.get_lines() if l.get_label() == "measured")
    g = r.relay_measurements.query("relay == '7-8#1'")
    assert len(measured.get_xdata()) == len(g)
    assert any(l.get_label() == "first trip" for l in ax.get_lines())
    assert [l.get_label() for l in ax.get_lines() if "mho" in l.get_label()] == ["Z1 mho", "Z2 mho", "Z3 mho"]
    with pytest.raises(ValueError):
        gfmswing.plot.rx_relays(r, relays=["1-2#9"])
    with pytest.raises(ValueError):
        gfmswing.plot.rx_relays(r, ax=ax)
