//! Inputs inside the declared ranges that the engines cannot honour (issue 16, items 1 and 3):
//! an RK4-unstable swing step and a trace too large for memory are refused with exit 2
//! before anything runs (docs/equations.md §8.3–8.4); in a sweep they are error rows.

mod common;

use std::path::Path;
use std::process::Command;

use common::{bin, case, fails_with_2, ok};

/// `gfmswing run` under an address-space cap of 1 GiB (util-linux `prlimit`, else the
/// shell's `ulimit -v`).
fn capped_run(out: &Path, sets: &[&str]) -> std::process::Output {
    let exe = env!("CARGO_BIN_EXE_gfmswing");
    let mut args: Vec<String> = vec![
        "run".into(),
        case("case-a-none.toml").display().to_string(),
        "--out".into(),
        out.display().to_string(),
    ];
    for s in sets {
        args.push("--set".into());
        args.push(s.to_string());
    }
    let have_prlimit = Command::new("prlimit")
        .args(["--as=1073741824", "true"])
        .status()
        .is_ok_and(|s| s.success());
    if have_prlimit {
        Command::new("prlimit")
            .arg("--as=1073741824")
            .arg(exe)
            .args(&args)
            .output()
            .unwrap()
    } else {
        Command::new("sh")
            .arg("-c")
            .arg("ulimit -v 1048576 && exec \"$0\" \"$@\"")
            .arg(exe)
            .args(&args)
            .output()
            .unwrap()
    }
}

#[test]
fn an_oversized_trace_is_refused_under_a_memory_cap_instead_of_aborting() {
    let d = tempfile::tempdir().unwrap();
    // The cap itself lets an ordinary (shortened) run through.
    ok(capped_run(&d.path().join("ok"), &["solver.t_end_s=12"]));
    // 1e8 steps: ≈ 12 GB of grid and trace; without the estimate the run dies allocating.
    let err = fails_with_2(capped_run(
        &d.path().join("long"),
        &["solver.t_end_s=100000"],
    ));
    assert!(
        err.contains("solver.t_end_s")
            && err.contains("MB")
            && err.contains("GFMSWING_MAX_TRACE_MB"),
        "{err}"
    );
    let err = fails_with_2(capped_run(
        &d.path().join("fine"),
        &["solver.method=rk4", "solver.step_s=1e-6"],
    ));
    assert!(
        err.contains("solver.step_s") && err.contains("2460 MB"),
        "{err}"
    );
    // The adaptive engine allocates its rows: the trace interval is what counts.
    let err = fails_with_2(capped_run(
        &d.path().join("rows"),
        &["outputs.trace_interval_s=1e-5", "solver.t_end_s=1000"],
    ));
    assert!(
        err.contains("outputs.trace_interval_s") && err.contains("MB"),
        "{err}"
    );
    assert!(!d.path().join("long").exists() && !d.path().join("fine").exists());
}

#[test]
fn the_limit_is_settable() {
    let d = tempfile::tempdir().unwrap();
    let run = |mb: &str| {
        bin()
            .arg("run")
            .arg(case("case-a-none.toml"))
            .arg("--out")
            .arg(d.path().join(mb))
            .args(["--set", "solver.t_end_s=12"])
            .env("GFMSWING_MAX_TRACE_MB", mb)
            .output()
            .unwrap()
    };
    // 12 001 rows ≈ 1.5 MB: refused under 1 MB, run under 2 MB.
    let err = fails_with_2(run("1"));
    assert!(err.contains("above the limit of 1 MB"), "{err}");
    ok(run("2"));
    let err = fails_with_2(run("lots"));
    assert!(err.contains("GFMSWING_MAX_TRACE_MB"), "{err}");
}

#[test]
fn an_rk4_unstable_swing_step_is_refused() {
    let d = tempfile::tempdir().unwrap();
    for (set, field) in [
        ("controls.h_s=0.0001", "controls.h_s"),
        ("controls.d_p=1e-6", "controls.d_p"),
        // h·λ ≈ −4 for the fast root near −1/(2 H D_p): it used to run to exit 0 with Δω
        // sawing inside its clamp ("not stable, 0 pole slips").
        ("controls.h_s=0.0025", "controls.h_s"),
    ] {
        let err = fails_with_2(
            bin()
                .arg("run")
                .arg(case("case-a-none.toml"))
                .arg("--out")
                .arg(d.path().join("x"))
                .args(["--set", set, "--set", "solver.t_end_s=12"])
                .args(["--set", "solver.method=rk4"])
                .output()
                .unwrap(),
        );
        assert!(
            err.contains(&format!("field `{field}`"))
                && err.contains("solver.step_s")
                && err.contains("RK4"),
            "{err}"
        );
        assert!(!d.path().join("x").exists(), "no result written");
    }
}

/// A sweep whose axis reaches an oversized and an RK4-unstable point completes; those
/// points are error rows, the others have verdicts.
#[test]
fn a_sweep_with_refused_points_completes_with_error_rows() {
    let d = tempfile::tempdir().unwrap();
    let file = d.path().join("limits.toml");
    std::fs::write(
        &file,
        format!(
            "base = {:?}\n\
             set = [\"events.0.t_s=1\", \"solver.method=rk4\", \"solver.step_s=0.004\", \"solver.settle_window_s=1\"]\n\
             combine = \"zip\"\n\
             [[axes]]\nkind = \"list\"\nfield = \"solver.t_end_s\"\nvalues = [4.0, 100000.0, 4.0]\n\
             [[axes]]\nkind = \"list\"\nfield = \"controls.h_s\"\nvalues = [7.0, 7.0, 0.0001]\n",
            case("case-c1.toml").display().to_string()
        ),
    )
    .unwrap();
    let out = d.path().join("out");
    ok(bin()
        .arg("sweep")
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap());
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert!(lines[0].ends_with(",verdict,error"), "{csv}");
    assert_eq!(lines.len(), 4, "{csv}");
    // The error text is quoted (it has commas); the verdict is the cell before it.
    assert!(lines[1].ends_with(",correct,"), "{csv}");
    assert!(
        lines[2].contains(",,\"") && lines[2].contains("GFMSWING_MAX_TRACE_MB"),
        "{csv}"
    );
    assert!(
        lines[3].contains(",,\"") && lines[3].contains("RK4"),
        "{csv}"
    );
}
