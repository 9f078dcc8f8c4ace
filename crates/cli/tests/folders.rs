//! Output folders: a run owns its folder (what an earlier run left is removed; the summary is
//! removed first and written last), and one gfmswing process at a time writes a folder.

mod common;

use common::*;
use std::path::Path;

fn short_run(out: &Path, extra: &[&str]) -> std::process::Output {
    bin()
        .arg("run")
        .arg(case("case-a-none.toml"))
        .arg("--out")
        .arg(out)
        .args(["--set", "solver.t_end_s=1", "--set", "events.0.t_s=0.5"])
        .args(extra)
        .output()
        .unwrap()
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| !n.starts_with('.'))
        .collect();
    v.sort();
    v
}

#[test]
fn a_rerun_with_fewer_outputs_leaves_no_stale_files() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("a");
    ok(short_run(&out, &["--comtrade", "--scheme", "all"]));
    let first = names(&out);
    for f in [
        "comtrade.cfg",
        "comtrade.dat",
        "trace.csv",
        "rx.svg",
        "events_scv.csv",
    ] {
        assert!(first.contains(&f.to_string()), "{f} in {first:?}");
    }
    std::fs::write(out.join("my-notes.txt"), b"mine").unwrap();
    ok(short_run(
        &out,
        &[
            "--set",
            "outputs.csv=false",
            "--set",
            "outputs.plots=false",
            "--set",
            "outputs.waveforms=false",
        ],
    ));
    assert_eq!(
        names(&out),
        [
            "events.csv",
            "my-notes.txt",
            "summary.json",
            "trace.parquet"
        ],
        "only this run's files (and the user's own) remain"
    );
}

#[test]
fn a_folder_held_by_another_process_is_refused() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("busy");
    std::fs::create_dir_all(&out).unwrap();
    // This test process plays the other writer: it holds the folder's lock.
    let lock = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(out.join(".gfmswing.lock"))
        .unwrap();
    lock.lock().unwrap();
    let err = fails_with_2(short_run(&out, &[]));
    assert!(err.contains("another gfmswing process"), "{err}");
    assert!(!out.join("summary.json").exists(), "nothing written");
    let sweep = d.path().join("s.toml");
    std::fs::write(
        &sweep,
        format!(
            "base = {:?}\nset = [\"solver.t_end_s=1\", \"events.0.t_s=0.5\"]\n[[axes]]\nkind = 'list'\nfield = 'controls.h_s'\nvalues = [5, 7]\n",
            case("case-a-none.toml").display().to_string()
        ),
    )
    .unwrap();
    let err = fails_with_2(
        bin()
            .args(["sweep"])
            .arg(&sweep)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap(),
    );
    assert!(err.contains("another gfmswing process"), "{err}");
    drop(lock);
    // Released (as the OS releases it when a process ends, even killed): the run goes ahead.
    ok(short_run(&out, &[]));
    assert!(out.join("summary.json").exists());
}

fn big_sweep(dir: &Path) -> std::path::PathBuf {
    let sweep = dir.join("big.toml");
    std::fs::write(
        &sweep,
        format!(
            "base = {:?}\nset = [\"solver.t_end_s=1\", \"events.0.t_s=0.5\"]\n\
             [[axes]]\nkind = 'linear'\nfield = 'controls.h_s'\nstart = 1\nstop = 9\nn = 1001\n\
             [[axes]]\nkind = 'linear'\nfield = 'controls.d_p'\nstart = 0.01\nstop = 0.1\nn = 1001\n",
            case("case-a-none.toml").display().to_string()
        ),
    )
    .unwrap();
    sweep
}

/// A sweep says how big it is before it starts; above a million points it needs `--yes`
/// (or a terminal's confirmation), and a thread count beyond 4 per core is refused at once.
#[test]
fn big_sweeps_ask_first_and_threads_are_bounded() {
    let d = tempfile::tempdir().unwrap();
    let sweep = big_sweep(d.path());
    let out = d.path().join("big");
    let o = bin()
        .arg("sweep")
        .arg(&sweep)
        .arg("--out")
        .arg(&out)
        .stdin(std::process::Stdio::null())
        .output()
        .unwrap();
    let err = fails_with_2(o);
    assert!(err.contains("1002001 points"), "{err}");
    assert!(err.contains("estimate"), "{err}");
    assert!(err.contains("--yes"), "{err}");
    assert!(!out.join("sweep.json").exists(), "nothing started");
    let o = bin()
        .arg("sweep")
        .arg(&sweep)
        .arg("--out")
        .arg(&out)
        .args(["--threads", "100000", "--yes"])
        .output()
        .unwrap();
    let err = fails_with_2(o);
    assert!(err.contains("--threads 100000: at most"), "{err}");
}

/// Chunks and results carry their sweep's fingerprint: a chunk of another sweep with the same
/// layout is rerun on resume, and shard results of another sweep are refused by merge.
#[test]
fn chunks_and_results_of_another_sweep_are_refused() {
    use gfmswing_store::sweep_dir::{merge, run_to_dir, SweepOptions};
    use gfmswing_study::sweep::{Shard, Sweep};
    use gfmswing_study::NO_PROGRESS;
    let d = tempfile::tempdir().unwrap();
    let sweep = |h: &str| {
        let text = format!(
            "base = {:?}\nset = [\"solver.t_end_s=1\", \"events.0.t_s=0.5\", \"solver.step_s=0.005\"]\nchunk_size = 1\n\
             [[axes]]\nkind = 'list'\nfield = 'controls.h_s'\nvalues = [{h}]\n",
            case("case-a-none.toml").display().to_string()
        );
        Sweep::from_text("s.toml", &text, None).unwrap()
    };
    let (a, b) = (sweep("5, 7"), sweep("5, 9"));
    let (da, db) = (d.path().join("a"), d.path().join("b"));
    run_to_dir(&a, &da, &SweepOptions::default(), NO_PROGRESS).unwrap();
    run_to_dir(&b, &db, &SweepOptions::default(), NO_PROGRESS).unwrap();
    // B's second chunk replaced by A's (same columns, same point index): not B's, so rerun.
    std::fs::copy(
        da.join("chunks/000001.parquet"),
        db.join("chunks/000001.parquet"),
    )
    .unwrap();
    std::fs::remove_file(db.join("results.parquet")).unwrap();
    let resume = SweepOptions {
        resume: true,
        ..Default::default()
    };
    let o = run_to_dir(&b, &db, &resume, NO_PROGRESS).unwrap();
    assert_eq!((o.computed, o.reused), (1, 1), "the foreign chunk is rerun");
    // Shards: results of another sweep under a shard's manifest are refused.
    let shards: Vec<_> = (1..=2)
        .map(|k| {
            let dir = d.path().join(format!("s{k}"));
            let opts = SweepOptions {
                shard: Shard { k, n: 2 },
                ..Default::default()
            };
            run_to_dir(&a, &dir, &opts, NO_PROGRESS).unwrap();
            dir
        })
        .collect();
    let other = d.path().join("other2");
    let opts = SweepOptions {
        shard: Shard { k: 2, n: 2 },
        ..Default::default()
    };
    run_to_dir(&b, &other, &opts, NO_PROGRESS).unwrap();
    std::fs::copy(
        other.join("results.parquet"),
        shards[1].join("results.parquet"),
    )
    .unwrap();
    let e = merge(&shards, &d.path().join("m"), false).unwrap_err();
    assert!(e.to_string().contains("not written by the sweep"), "{e}");
    assert_eq!(e.exit_code(), 2);
}

/// A disk that fills up mid-run: the run fails (exit 1, the file named), and the folder does
/// not look complete (no summary.json, no half-written file). Needs a small tmpfs, which only
/// root can mount: where mounting is not allowed the test says so and checks nothing else.
#[test]
fn a_full_disk_leaves_no_folder_that_looks_complete() {
    let d = tempfile::tempdir().unwrap();
    let mnt = d.path().join("tiny");
    std::fs::create_dir_all(&mnt).unwrap();
    let mounted = std::process::Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=400k", "tmpfs"])
        .arg(&mnt)
        .output()
        .is_ok_and(|o| o.status.success());
    if !mounted {
        eprintln!("a_full_disk_leaves_no_folder_that_looks_complete: cannot mount a tmpfs here (not root?); not checked");
        return;
    }
    struct Unmount(std::path::PathBuf);
    impl Drop for Unmount {
        fn drop(&mut self) {
            let _ = std::process::Command::new("umount").arg(&self.0).status();
        }
    }
    let _guard = Unmount(mnt.clone());
    let out = mnt.join("run");
    // A 20-s Case A run writes several MB (trace.csv alone ~3 MB): more than the disk holds.
    let o = bin()
        .arg("run")
        .arg(case("case-a-none.toml"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(&out.display().to_string()),
        "names the file: {err}"
    );
    assert!(
        !out.join("summary.json").exists(),
        "an incomplete folder has no summary"
    );
    let temps: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp-"))
        .collect();
    assert!(
        temps.is_empty(),
        "no half-written temporary files: {temps:?}"
    );
}

/// A run the engine stops as numerically unstable leaves its partial trace and
/// `incomplete.json`, never a summary. Validation now refuses every input known to reach
/// the engine's per-step check (docs/equations.md §8.3: H = 1e-4 s is refused before the
/// first step), so the engine is run directly here on such an input, as `run_and_write`
/// runs it, and its error is written by the same function; the CLI refuses it with exit 2.
#[test]
fn an_unstable_run_keeps_its_partial_trace_and_no_summary() {
    use gfmswing_sim::SimError;
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("unstable");
    let sets = [("controls.h_s".to_string(), "0.0001".to_string())];
    let mut sc =
        gfmswing_study::scenario::Scenario::load(&case("case-a-none.toml"), &sets).unwrap();
    sc.outputs.csv = false;
    let Err(SimError::Unstable {
        t_s, partial, what, ..
    }) = gfmswing_sim::run_phasor(&sc.system, &sc.events, &sc.solver)
    else {
        panic!("H = 1e-4 s at 1 ms must stop at the per-step check");
    };
    gfmswing::commands::write_partial(&sc, &partial, t_s, &what, &out).unwrap();
    assert!(!out.join("summary.json").exists());
    let inc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("incomplete.json")).unwrap())
            .unwrap();
    assert_eq!(inc["complete"], false);
    let t = inc["detected_at_s"].as_f64().unwrap();
    assert!(t > 0.0 && t < 1.0, "{inc}");
    let rows = inc["rows"].as_u64().unwrap();
    assert!(rows > 0 && out.join("trace.parquet").exists(), "{inc}");
    // The CLI refuses the same input before the first step (exit 2), leaving the folder.
    let o = short_run(
        &out,
        &["--set", "controls.h_s=0.0001", "--set", "solver.method=rk4"],
    );
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(out.join("incomplete.json").exists());
    // A later good run into the same folder removes the marker.
    ok(short_run(&out, &[]));
    assert!(!out.join("incomplete.json").exists());
    assert!(out.join("summary.json").exists());
}

/// A reader that closes stdout early (`gfmswing run … | head -1`) neither panics the run
/// (exit 101) nor stops it before its files are written.
#[test]
fn a_closed_stdout_pipe_is_not_a_failure() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("piped");
    let mut child = bin()
        .arg("run")
        .arg(case("case-a-none.toml"))
        .arg("--out")
        .arg(&out)
        .args(["--set", "solver.t_end_s=1", "--set", "events.0.t_s=0.5"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(out.join("summary.json").exists());
}
