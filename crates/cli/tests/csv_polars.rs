//! Every CSV the tool writes reads into polars with its own type inference (no hints):
//! float columns are Float64, missing values are nulls, failed sweep points have null
//! results and an error, the trace's repeated time stamps carry `side`, and the trace holds
//! the relay's own impedance and state. polars is installed by pyoracle (pinned).

mod common;

use std::path::{Path, PathBuf};

use common::*;

const POLARS: &str = "polars==1.44.2";

/// A Python check run over every CSV under `root`: for each file with a Parquet twin the
/// CSV's inferred dtype of every column must equal the Parquet column's (Float64 ↔ Float64,
/// Int64 ↔ Int64, Boolean, String); for the others every column but the listed text
/// columns must be Float64. A column with no value at all is all null (polars has nothing
/// to infer from; the Parquet twin keeps its type). Prints one line per file checked.
const CHECK: &str = r#"
import sys, pathlib, polars as pl
root = pathlib.Path(sys.argv[1])
text = {"element", "event", "strategy", "limiter", "side", "relay_region", "relay_pickup",
        "relay_trips", "ground_truth", "zone_trips", "verdict", "error", "limiter.kind"}
files = sorted(root.rglob("*.csv"))
assert files, "no CSV under " + str(root)
for f in files:
    df = pl.read_csv(f)
    twin = f.with_suffix(".parquet")
    if twin.exists():
        pq = pl.read_parquet(twin)
        assert df.columns == pq.columns, (f, df.columns, pq.columns)
        for c in df.columns:
            if df[c].null_count() == len(df):
                assert pq[c].null_count() == len(pq) or pq[c].dtype == pl.String, (f, c)
                continue
            assert df[c].dtype == pq[c].dtype, (f.name, c, df[c].dtype, pq[c].dtype)
            if pq[c].dtype == pl.Float64:
                a, b = df[c].to_list(), pq[c].to_list()
                assert a == b or all((x == y) or (x != x and y != y) for x, y in zip(a, b)), (f, c)
    else:
        for c in df.columns:
            if c in text or c.startswith(("verdict.", "margin_status.")):
                continue
            if df[c].null_count() == len(df):
                continue
            assert df[c].dtype == pl.Float64, (f.name, c, df[c].dtype)
    print(f.relative_to(root), len(df), "rows")
"#;

fn python() -> PathBuf {
    pyoracle::python(&[POLARS]).unwrap_or_else(|e| panic!("{e}"))
}

fn py(code: &str, args: &[&Path]) -> String {
    let o = std::process::Command::new(python())
        .arg("-c")
        .arg(code)
        .args(args)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "python failed:\n{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// A short run of a paper case: `--set` the event earlier and the end sooner.
fn short_run(case_file: &str, out: &Path, extra: &[&str]) {
    let mut c = bin();
    c.arg("run")
        .arg(case(case_file))
        .arg("--out")
        .arg(out)
        .args(["--set", "events.0.t_s=0.5", "--set", "solver.t_end_s=3"])
        .args(["--set", "outputs.waveforms_csv=true"])
        .args(extra);
    ok(c.output().unwrap());
}

#[test]
fn every_csv_reads_into_polars_with_the_right_types() {
    let d = tempfile::tempdir().unwrap();
    let root = d.path().join("out");
    // A fault (repeated time stamps at onset and clearing, zone pickups), phasor and EMT.
    short_run(
        "case-b-variable.toml",
        &root.join("run-phasor"),
        &["--scheme", "all"],
    );
    short_run(
        "case-b-variable.toml",
        &root.join("run-emt"),
        &["--fidelity", "emt", "--set", "solver.t_end_s=1.5"],
    );
    // A sweep with one point that cannot run (no equilibrium at P0 = 1.5 pu).
    let sweep = d.path().join("s.toml");
    std::fs::write(
        &sweep,
        format!(
            "name = \"s\"\nbase = {:?}\nset = [\"solver.t_end_s=3\", \"events.0.t_s=0.5\"]\n\
             [[axes]]\nkind = \"list\"\nfield = \"controls.p0_pu\"\nvalues = [0.3, 0.45, 1.5]\n\
             [[axes]]\nkind = \"list\"\nfield = \"limiter.kind\"\nvalues = [\"variable\"]\n",
            case("case-a-variable.toml").display().to_string()
        ),
    )
    .unwrap();
    ok(bin()
        .arg("sweep")
        .arg(&sweep)
        .arg("--out")
        .arg(root.join("sweep"))
        .args(["--scheme", "concentric", "-q"])
        .output()
        .unwrap());
    ok(bin()
        .args(["theory", "--out"])
        .arg(root.join("theory"))
        .output()
        .unwrap());
    // A replay of the phasor run's own COMTRADE export: its measurements table.
    short_run(
        "case-b-variable.toml",
        &root.join("run-ct"),
        &["--comtrade", "--set", "outputs.csv=false"],
    );
    ok(bin()
        .arg("replay")
        .arg(root.join("run-ct/comtrade.cfg"))
        .arg("--out")
        .arg(root.join("replay"))
        .output()
        .unwrap());
    let checked = py(CHECK, &[&root]);
    for f in [
        "run-phasor/trace.csv",
        "run-phasor/waveforms.csv",
        "run-phasor/events.csv",
        "run-phasor/events_scv.csv",
        "run-emt/trace.csv",
        "sweep/results.csv",
        "theory/trajectory.csv",
        "theory/pdelta.csv",
        "theory/limiters.csv",
        "replay/measurements.csv",
    ] {
        assert!(checked.contains(f), "{f} not checked:\n{checked}");
    }
    // The replay's measurements: one row per processing instant, time increasing, the PSB
    // column on exactly between the PSB on and off events of its events.csv.
    py(
        r#"
import sys, polars as pl
m = pl.read_csv(sys.argv[1])
ev = pl.read_csv(sys.argv[2])
t = m["t_s"].to_list()
assert len(t) > 100 and all(b > a for a, b in zip(t, t[1:]))
assert m["relay_r_pu"].null_count() == 0 and m["relay_x_pu"].dtype == pl.Float64
psb = [(r["t_s"], r["event"]) for r in ev.filter(pl.col("element") == "PSB").iter_rows(named=True)]
assert psb, "the replay asserts PSB"
def on(tk):
    state = False
    for (te, e) in psb:
        if te <= tk + 1e-9:
            state = (e == "on")
    return state
bad = [tk for tk, p in zip(t, m["relay_psb"].to_list()) if p != on(tk)]
assert not bad, bad[:5]
"#,
        &[
            &root.join("replay/measurements.csv"),
            &root.join("replay/events.csv"),
        ],
    );

    // Failed points: null results, an error; good points: values, no error.
    py(
        r#"
import sys, polars as pl
df = pl.read_csv(sys.argv[1])
bad = df.filter(pl.col("controls.p0_pu") == 1.5)
good = df.filter(pl.col("controls.p0_pu") != 1.5)
assert len(bad) == 1 and len(good) == 2
for c in ["stable", "settled", "pole_slips", "max_delta_deg", "psb", "ost", "zone_trip",
          "ground_truth", "verdict", "psb.concentric", "verdict.concentric"]:
    assert bad[c].null_count() == 1, c
    assert good[c].null_count() == 0, c
assert len(bad["error"][0]) > 0
assert good["error"].null_count() == 2
assert df["max_delta_deg"].dtype == pl.Float64 and df["stable"].dtype == pl.Boolean
# The Parquet twin: the same nulls, text columns included.
pq = pl.read_parquet(sys.argv[2])
pbad = pq.filter(pl.col("controls.p0_pu") == 1.5)
for c in ["stable", "max_delta_deg", "ground_truth", "verdict", "verdict.concentric"]:
    assert pbad[c].null_count() == 1, c
    assert pq[c].null_count() == 1, c
assert pq["error"].null_count() == 2 and len(pbad["error"][0]) > 0
"#,
        &[
            &root.join("sweep/results.csv"),
            &root.join("sweep/results.parquet"),
        ],
    );

    // The trace: `side` marks the two rows of each switching instant; without the `pre`
    // rows time is strictly increasing (np.interp works); the relay's columns are there.
    for run in ["run-phasor", "run-emt"] {
        py(
            r#"
import sys, polars as pl
df = pl.read_csv(sys.argv[1])
t = df["t_s"].to_list()
side = df["side"].to_list()
dup = [k for k in range(1, len(t)) if t[k] == t[k - 1]]
assert len(dup) >= 2, "fault onset and clearing"
for k in dup:
    assert side[k - 1] == "pre" and side[k] == "post", (k, t[k])
assert sum(s is not None for s in side) == 2 * len(dup)
kept = df.filter(pl.col("side").is_null() | (pl.col("side") != "pre"))["t_s"].to_list()
assert all(b > a for a, b in zip(kept, kept[1:]))
for c in ["relay_r_pu", "relay_x_pu"]:
    assert df[c].dtype == pl.Float64 and df[c].null_count() < len(df) // 2, c
assert df["relay_psb"].dtype == pl.Boolean
assert set(df["relay_region"].unique().to_list()) <= {"none", "OUT", "MID", "INN"}
# The measured impedance: on the phasor path the relay's V/I is the trace's Z_app; in EMT the
# DFT of the waveforms rebuilt from the trace agrees with it in the steady state before the
# event (0.2 s to 0.5 s: past the first cycle, before the fault).
if sys.argv[3] == "run-phasor":
    both = df.drop_nulls(["relay_r_pu", "relay_x_pu"])
    assert len(both) == len(df)
    for a, b in [("relay_r_pu", "r_pu"), ("relay_x_pu", "x_pu")]:
        assert ((both[a] - both[b]).abs() <= 1e-12 * both[b].abs().clip(lower_bound=1.0)).all(), a
else:
    assert df["relay_r_pu"][0] is None, "no estimate before the DFT window fills"
    pre = df.filter((pl.col("t_s") > 0.2) & (pl.col("t_s") < 0.5))
    assert len(pre) > 10
    for a, b in [("relay_r_pu", "r_pu"), ("relay_x_pu", "x_pu")]:
        assert ((pre[a] - pre[b]).abs() < 1e-6).all(), (a, (pre[a] - pre[b]).abs().max())

# The state columns follow events.csv: after each trip the element is listed in
# relay_trips, before the first one nothing is; PSB as logged.
ev = pl.read_csv(sys.argv[2])
trips = ev.filter(pl.col("event") == "trip")
assert len(trips) > 0, "the fault trips a zone"
for t, el in zip(trips["t_s"], trips["element"]):
    after = df.filter(pl.col("t_s") >= t + 1e-9)["relay_trips"].to_list()
    assert all(el in (s or "").split(";") for s in after), (t, el)
first = trips["t_s"].min()
# Z1 trips at the fault onset: the row before the switching has not tripped, the row after has.
onset = df.filter((pl.col("t_s") - first).abs() < 1e-9)
if len(onset) == 2:
    assert onset["side"].to_list() == ["pre", "post"]
    assert onset["relay_trips"][0] is None and onset["relay_trips"][1] is not None
assert df.filter(pl.col("t_s") < first - 1e-9)["relay_trips"].null_count() == \
    len(df.filter(pl.col("t_s") < first - 1e-9))
for t, e in zip(ev["t_s"], ev["event"]):
    if e in ("on", "off"):
        later = df.filter(pl.col("t_s") >= t + 1e-9)
        if len(later):
            nxt = ev.filter((pl.col("element") == "PSB") & (pl.col("t_s") > t))
            if len(nxt) == 0 or nxt["t_s"].min() > later["t_s"][0]:
                assert later["relay_psb"][0] == (e == "on"), (t, e)
"#,
            &[
                &root.join(run).join("trace.csv"),
                &root.join(run).join("events.csv"),
                Path::new(run),
            ],
        );
    }
}
