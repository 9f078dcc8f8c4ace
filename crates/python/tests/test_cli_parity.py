"""The package computes what the CLI computes: the same summary numbers, bit for bit, the
same trace, the same sweep rows, theory and replay."""

from __future__ import annotations

import math

import numpy as np
import pyarrow.parquet as pq
import pytest

import gfmswing
from conftest import read_json

# Figures and waveforms are not compared; leaving them out makes the CLI's runs faster.
QUIET = {"outputs.plots": False, "outputs.waveforms": False, "outputs.csv": False}


def sets(d):
    out = []
    for k, v in d.items():
        out += ["--set", f"{k}={str(v).lower() if isinstance(v, bool) else v}"]
    return out


def assert_same_json(a, b, path="summary"):
    """Equal dicts, numbers compared by their bits (NaN never appears: JSON has none)."""
    assert type(a) is type(b) or (isinstance(a, (int, float)) and isinstance(b, (int, float))), f"{path}: {a!r} vs {b!r}"
    if isinstance(a, dict):
        assert a.keys() == b.keys(), f"{path}: keys differ: {set(a) ^ set(b)}"
        for k in a:
            assert_same_json(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list):
        assert len(a) == len(b), f"{path}: lengths differ"
        for k, (x, y) in enumerate(zip(a, b)):
            assert_same_json(x, y, f"{path}[{k}]")
    elif isinstance(a, float) or isinstance(b, float):
        assert float(a).hex() == float(b).hex(), f"{path}: {a!r} vs {b!r}"
    else:
        assert a == b, f"{path}: {a!r} vs {b!r}"


@pytest.mark.parametrize(
    "case, extra",
    [
        ("case-a-variable", {}),
        ("case-a-none", {"controls.h_s": 9.0}),
        ("case-a-variable", {"limiter.kind": "adaptive", "controls.d_p": 0.15}),
        ("case-c1", {}),
        ("case-d", {}),
    ],
)
def test_run_summary_equals_the_cli_bit_for_bit(cli, in_repo, tmp_path, case, extra):
    path = f"cases/paper/{case}.toml"
    cli("run", path, "--out", tmp_path / "run", *sets({**QUIET, **extra}))
    want = read_json(tmp_path / "run" / "summary.json")
    r = gfmswing.run(gfmswing.Scenario.load(path, **QUIET, **extra))
    # The version names the commit each was built from (the same in CI, which builds both).
    assert r.summary["gfmswing_version"] == gfmswing.version()
    assert want["gfmswing_version"].split()[0] == gfmswing.version().split()[0]
    want["gfmswing_version"] = gfmswing.version()
    assert_same_json(r.summary, want)
    assert r.verdict == want["relay"]["verdict"]
    assert r.ground_truth == want["ground_truth"]
    # The built-in case is the same file, named the same way.
    r2 = gfmswing.run(gfmswing.paper_case(case, **QUIET, **extra))
    assert_same_json(r2.summary, want)


def test_trace_equals_the_cli_trace_parquet(cli, in_repo, tmp_path):
    path = "cases/paper/case-a-adaptive.toml"
    cli("run", path, "--out", tmp_path, *sets(QUIET))
    want = pq.read_table(tmp_path / "trace.parquet")
    r = gfmswing.run(gfmswing.Scenario.load(path, **QUIET))
    have = r.to_arrow("trace")
    assert have.column_names == want.column_names
    assert have.num_rows == want.num_rows == r.summary["rows"]
    for name in want.column_names:
        a, b = have.column(name).to_pylist(), want.column(name).to_pylist()
        if isinstance(a[0], float):
            same = all((x is None and y is None) or (x is not None and y is not None and
                       (x == y or (math.isnan(x) and math.isnan(y)))) for x, y in zip(a, b))
            assert same, name
        else:
            assert a == b, name
    df = r.trace
    assert np.array_equal(df["delta_deg"].to_numpy(), want.column("delta_deg").to_numpy())


def test_events_equal_the_cli_events_csv(cli, in_repo, tmp_path):
    path = "cases/paper/case-a-none.toml"
    cli("run", path, "--out", tmp_path, *sets(QUIET))
    lines = (tmp_path / "events.csv").read_text().splitlines()
    ev = gfmswing.run(gfmswing.Scenario.load(path, **QUIET)).events
    assert lines[0] == "t_s,element,event"
    assert len(lines) - 1 == len(ev) > 0
    for line, (t, el, kind) in zip(lines[1:], ev.itertuples(index=False)):
        ts, e, k = line.split(",")
        assert (e, k) == (el, kind)
        assert abs(float(ts) - t) < 5e-10  # the file keeps nanoseconds


def test_sweep_rows_equal_the_cli_results_parquet(cli, in_repo, tmp_path):
    spec = tmp_path / "s.toml"
    spec.write_text(
        f'name = "parity"\nbase = "{in_repo / "cases/paper/case-a-variable.toml"}"\n'
        'set = ["solver.t_end_s=12", "outputs.plots=false"]\n'
        '[[axes]]\nkind = "list"\nfield = "controls.h_s"\nvalues = [1.0, 5.0, 9.0]\n'
        '[[axes]]\nkind = "log"\nfield = "controls.d_p"\nstart = 0.01\nstop = 0.32\nn = 3\n'
    )
    cli("sweep", spec, "--out", tmp_path / "out", "--quiet")
    want = pq.read_table(tmp_path / "out" / "results.parquet").to_pandas()
    df = gfmswing.sweep(spec, progress=False)
    assert list(df.columns) == list(want.columns)
    assert len(df) == 9
    for c in df.columns:
        a, b = df[c].tolist(), want[c].tolist()
        norm = lambda v: None if v is None or (isinstance(v, float) and math.isnan(v)) or v is getattr(__import__("pandas"), "NA") else v
        assert [norm(x) for x in a] == [norm(y) for y in b], c


def test_theory_equals_the_cli(cli, in_repo, tmp_path):
    cli("theory", "cases/paper/case-a-variable.toml", "--out", tmp_path)
    crit = read_json(tmp_path / "critical.json")
    th = gfmswing.theory(gfmswing.Scenario.load("cases/paper/case-a-variable.toml"))
    for k in ("delta_th_deg", "delta_lim_deg", "z_sigma_pu", "phi_deg", "p0_pu"):
        assert_same_json(th.critical[k], crit[k], k)
    for s in ("none", "variable", "adaptive", "sg"):
        for k in ("p_max_pu", "p_max_delta_deg", "equilibria", "blinder_crossings_deg",
                  "stable_equilibrium_deg"):
            assert_same_json(th.critical["strategies"][s][k], crit["strategies"][s][k], f"{s}.{k}")
    rows = (tmp_path / "trajectory.csv").read_text().splitlines()
    assert rows[0] == "strategy,delta_deg,i_pu,r_pu,x_pu"
    assert len(rows) - 1 == len(th.trajectory)
    for line, row in zip(rows[1:], th.trajectory.itertuples(index=False)):
        s, d, i, r, x = line.split(",")
        assert s == row.strategy and float(d) == row.delta_deg
        for a, b in ((i, row.i_pu), (r, row.r_pu), (x, row.x_pu)):
            assert math.isclose(float(a), b, rel_tol=1e-9, abs_tol=1e-12) or (a in ("", "NaN") and math.isnan(b))


def test_margin_equals_the_cli(cli, in_repo, tmp_path):
    path = "cases/paper/case-a-none.toml"
    kw = dict(lo=1.0, hi=16.0, tol=0.5)
    cli("margin", path, "--param", "controls.h_s", "--lo", "1", "--hi", "16", "--tol", "0.5",
        "--set", "solver.t_end_s=14", "--out", tmp_path / "m.json")
    want = read_json(tmp_path / "m.json")
    have = gfmswing.margin(gfmswing.Scenario.load(path, **{"solver.t_end_s": 14}), "controls.h_s", **kw)
    for k in ("field", "lo", "hi", "tol", "criterion", "status", "margin", "unstable", "runs"):
        assert_same_json(have[k], want[k], k)


def test_replay_equals_the_cli(cli, in_repo, tmp_path):
    cli("run", "cases/paper/case-a-variable.toml", "--out", tmp_path / "run", "--comtrade", *sets(QUIET))
    cfg = tmp_path / "run" / "comtrade.cfg"
    cli("replay", cfg, "--out", tmp_path / "replay")
    want = read_json(tmp_path / "replay" / "summary.json")
    rep = gfmswing.replay(cfg)
    for k in ("gfmswing_version", "rec_dev_id"):
        if k in want:
            want[k] = rep.summary[k]
    assert_same_json(rep.summary, want)
    m = pq.read_table(tmp_path / "replay" / "measurements.parquet")
    assert m.num_rows == len(rep.measurements) > 0
    assert np.array_equal(m.column("relay_r_pu").to_numpy(), rep.measurements["relay_r_pu"].to_numpy())
