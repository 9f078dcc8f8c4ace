//! `gfmswing compare`: runs read back from their folders overlay exactly as the runs in
//! memory do, and bad folders exit 2 before anything is written.

mod common;

use common::*;
use gfmswing_report::overlay::{from_saved, OverlayRun};
use gfmswing_study::scenario::Scenario;

/// A run written by `run` and read back gives the overlay of the run in memory: the same
/// samples (Parquet keeps full precision), the same relay events (to the nanosecond of
/// events.csv), the same theory curve.
#[test]
fn a_run_read_back_overlays_like_the_run_in_memory() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("b");
    let sets = [("outputs.plots".to_string(), "false".to_string())];
    let sc = Scenario::load(&case("case-b-variable.toml"), &sets).unwrap();
    let r = gfmswing::commands::run_and_write(&sc, &out).unwrap();
    let mem = OverlayRun::of(&sc, &r);
    let back = from_saved(&gfmswing_store::saved_run::read_run(&out).unwrap());
    assert_eq!(back.t, mem.t);
    assert_eq!(back.delta_deg, mem.delta_deg);
    assert_eq!(back.faulted, mem.faulted);
    // events.csv keeps times to the nanosecond.
    assert_eq!(back.events.len(), mem.events.len());
    for (a, b) in back.events.iter().zip(&mem.events) {
        assert!((a.t_s - b.t_s).abs() < 1e-9 && (a.element, a.event) == (b.element, b.event));
    }
    assert_eq!(back.theory, mem.theory);
    for k in 0..mem.t.len() {
        assert!((back.dw_pu[k] - mem.dw_pu[k]).abs() < 1e-15, "Δω row {k}");
        let (a, b) = (back.z[k], mem.z[k]);
        assert!(
            (a.0 - b.0).abs() <= 1e-12 * b.0.abs().max(1.0)
                && (a.1 - b.1).abs() <= 1e-12 * b.1.abs().max(1.0),
            "Z row {k}: {a:?} vs {b:?}"
        );
    }
    assert!(!mem.events.is_empty(), "Case B's relay acts");
}

#[test]
fn compare_writes_three_overlays_and_refuses_bad_folders() {
    let d = tempfile::tempdir().unwrap();
    let mut dirs = Vec::new();
    for s in ["none", "adaptive"] {
        let dir = d.path().join(s);
        ok(bin()
            .arg("run")
            .arg(case(&format!("case-a-{s}.toml")))
            .arg("--out")
            .arg(&dir)
            .args(["--set", "outputs.plots=false", "--set", "solver.t_end_s=10"])
            .output()
            .unwrap());
        dirs.push(dir);
    }
    let out = d.path().join("cmp");
    ok(bin()
        .arg("compare")
        .args(&dirs)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap());
    for f in ["rx", "delta", "phase"] {
        for ext in ["svg", "png"] {
            assert!(out.join(format!("{f}.{ext}")).exists(), "{f}.{ext}");
        }
    }
    // A folder without a run, and a run whose events.csv is damaged: exit 2, naming the
    // file; the output folder is not created.
    std::fs::write(dirs[1].join("events.csv"), "t_s,element,event\n8.1,PSB\n").unwrap();
    for (bad, what) in [
        (d.path().join("missing"), "summary.json"),
        (dirs[1].clone(), "events.csv: cannot read: line 2"),
    ] {
        let o = bin()
            .arg("compare")
            .arg(&dirs[0])
            .arg(&bad)
            .arg("--out")
            .arg(d.path().join("never"))
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(what), "{err}");
        assert!(!d.path().join("never").exists());
    }
}
