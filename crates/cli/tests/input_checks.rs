//! Bad input is refused with exit code 2 and a message naming the file and field, never a
//! panic, and nothing is written (issue 16: event kinds changed by overrides, indexed field
//! names, bounded reads of regular files only, cross-field checks).

mod common;

use std::path::{Path, PathBuf};

use common::*;

/// The standard error of a command that must exit with 2 (no panic) and write nothing at `out`.
fn refused(cmd: &mut std::process::Command, out: &Path) -> String {
    let o = cmd.output().unwrap();
    let err = fails_with_2(&o);
    assert!(!err.contains("panicked"), "{err}");
    assert!(!out.exists(), "nothing written at {}: {err}", out.display());
    err
}

/// A scenario with a `p0_step` event (fields `t_s`, `dp_pu`).
fn p0_step_case(dir: &Path) -> PathBuf {
    let p = dir.join("step.toml");
    std::fs::write(
        &p,
        "[solver]\nt_end_s = 4\n[[events]]\nkind = \"p0_step\"\nt_s = 1\ndp_pu = 0.05\n",
    )
    .unwrap();
    p
}

#[test]
fn changing_an_event_kind_is_checked_in_run_sweep_and_margin() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("out");
    // A field the new kind does not have.
    let err = refused(
        bin()
            .arg("run")
            .arg(case("case-a-none.toml"))
            .arg("--out")
            .arg(&out)
            .args(["--set", "events.0.kind=fault"]),
        &out,
    );
    assert!(err.contains("`events.0.jump_rad`"), "{err}");
    // A required field of the new kind, missing: indexed, with its range.
    let step = p0_step_case(d.path());
    let err = refused(
        bin()
            .arg("run")
            .arg(&step)
            .arg("--out")
            .arg(&out)
            .args(["--set", "events.0.kind=p0_pulse"]),
        &out,
    );
    assert!(
        err.contains("`events.0.duration_s`") && err.contains("allowed:"),
        "{err}"
    );
    // Given by the next override: runs.
    ok(bin()
        .arg("run")
        .arg(&step)
        .arg("--out")
        .arg(&out)
        .args(["--set", "events.0.kind=p0_pulse"])
        .args(["--set", "events.0.duration_s=0.5"])
        .output()
        .unwrap());
    std::fs::remove_dir_all(&out).unwrap();

    // A sweep's `set`.
    let sweep = d.path().join("sw.toml");
    std::fs::write(
        &sweep,
        format!(
            "base = {:?}\nset = [\"events.0.kind=p0_pulse\"]\n\
             [[axes]]\nkind = \"list\"\nfield = \"controls.h_s\"\nvalues = [1, 2]\n",
            step.display().to_string()
        ),
    )
    .unwrap();
    let err = refused(bin().arg("sweep").arg(&sweep).arg("--out").arg(&out), &out);
    assert!(err.contains("`events.0.duration_s`"), "{err}");
    std::fs::write(
        &sweep,
        format!(
            "base = {:?}\nset = [\"events.0.kind=phase_jump\"]\n\
             [[axes]]\nkind = \"list\"\nfield = \"controls.h_s\"\nvalues = [1, 2]\n",
            step.display().to_string()
        ),
    )
    .unwrap();
    let err = refused(bin().arg("sweep").arg(&sweep).arg("--out").arg(&out), &out);
    assert!(err.contains("`events.0.dp_pu`"), "{err}");

    // `margin --set`.
    let json = d.path().join("m.json");
    let err = refused(
        bin()
            .arg("margin")
            .arg(&step)
            .args(["--param", "controls.h_s", "--lo", "1", "--hi", "2"])
            .args(["--set", "events.0.kind=fault"])
            .arg("--out")
            .arg(&json),
        &json,
    );
    assert!(err.contains("`events.0.dp_pu`"), "{err}");

    // `margin --out` naming a folder: refused before the bisection (was exit 1 after it).
    let folder = d.path().join("afolder");
    std::fs::create_dir(&folder).unwrap();
    let o = bin()
        .arg("margin")
        .arg(&step)
        .args(["--param", "controls.h_s", "--lo", "1", "--hi", "2"])
        .arg("--out")
        .arg(&folder)
        .output()
        .unwrap();
    let err = fails_with_2(&o);
    assert!(err.contains("is a folder"), "{err}");
    assert!(
        !String::from_utf8_lossy(&o.stdout).contains("stable up to"),
        "no bisection ran"
    );
}

#[test]
fn errors_about_event_fields_name_the_indexed_path() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("out");
    let sc = d.path().join("bad.toml");
    let head = "[[events]]\nkind = \"p0_step\"\nt_s = 1\ndp_pu = 0.05\n[[events]]\n";
    for (text, needle) in [
        (
            "kind = \"fault\"\nt_s = 2\n",
            "bad.toml:5:1): required field `events.1.duration_s`",
        ),
        (
            "kind = \"p0_step\"\nt_s = 2\ndp_pu = 9\n",
            "bad.toml:8:9: field `events.1.dp_pu` = 9",
        ),
        (
            "kind = \"p0_step\"\nt_s = 2\ndp_pu = 'x'\n",
            "bad.toml:8:9: field `events.1.dp_pu` must be",
        ),
        (
            "kind = \"p0_step\"\nt_s = 2\ndp_pu = 0.1\nbogus = 1\n",
            "bad.toml:9:1: unknown field `events.1.bogus`",
        ),
        (
            "kind = \"p0_step\"\nt_s = 2\nt_s = 3\ndp_pu = 0.1\n",
            "bad.toml:8:1: TOML syntax error: duplicate key `t_s`",
        ),
    ] {
        std::fs::write(&sc, format!("{head}{text}")).unwrap();
        let err = refused(bin().arg("run").arg(&sc).arg("--out").arg(&out), &out);
        assert!(err.contains(needle), "{needle}\n{err}");
    }
    std::fs::write(&sc, head.trim_end_matches("[[events]]\n")).unwrap();
    let err = refused(
        bin()
            .arg("run")
            .arg(&sc)
            .arg("--out")
            .arg(&out)
            .args(["--set", "events.0.dp_pu=9"]),
        &out,
    );
    assert!(
        err.contains("command line (--set): field `events.0.dp_pu` = 9"),
        "{err}"
    );
}

#[test]
fn replay_with_missing_files_exits_2_naming_them() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("out");
    let missing = d.path().join("NOPE.cfg");
    let err = refused(
        bin().arg("replay").arg(&missing).arg("--out").arg(&out),
        &out,
    );
    assert!(err.contains("NOPE.cfg"), "{err}");
    for flag in ["--relay", "--channels"] {
        let err = refused(
            bin()
                .arg("replay")
                .arg(&missing)
                .arg(flag)
                .arg(d.path().join("absent.toml"))
                .arg("--out")
                .arg(&out),
            &out,
        );
        assert!(err.contains("absent.toml"), "{flag}: {err}");
    }
}

#[test]
fn fifos_devices_directories_and_oversized_files_are_refused() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("out");
    let fifo = d.path().join("fifo.toml");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap();
    assert!(made.success());
    let big = d.path().join("big.toml");
    std::fs::File::create(&big)
        .unwrap()
        .set_len(gfmswing_params::TEXT_LIMIT + 1)
        .unwrap();
    let dir = d.path().join("adir");
    std::fs::create_dir(&dir).unwrap();
    let zero = Path::new("/dev/zero");
    for (input, needle) in [
        (&fifo, "not a regular file"),
        (&zero.to_path_buf(), "not a regular file"),
        (&dir, "a directory"),
        (&big, "more than the limit of 16777216 bytes"),
    ] {
        let name = input.display().to_string();
        // The scenario itself.
        let err = refused(bin().arg("run").arg(input).arg("--out").arg(&out), &out);
        assert!(err.contains(&name) && err.contains(needle), "{err}");
        // A scenario's relay file.
        let sc = d.path().join("sc.toml");
        std::fs::write(&sc, format!("[relay]\nfile = {name:?}\n")).unwrap();
        let err = refused(bin().arg("run").arg(&sc).arg("--out").arg(&out), &out);
        assert!(err.contains(&name) && err.contains(needle), "{err}");
        // A sweep file and a sweep's base.
        let err = refused(bin().arg("sweep").arg(input).arg("--out").arg(&out), &out);
        assert!(err.contains(&name), "{err}");
        let sw = d.path().join("sw.toml");
        std::fs::write(
            &sw,
            format!("base = {name:?}\n[[axes]]\nkind = \"list\"\nfield = \"controls.h_s\"\nvalues = [1]\n"),
        )
        .unwrap();
        let err = refused(bin().arg("sweep").arg(&sw).arg("--out").arg(&out), &out);
        assert!(err.contains(&name), "{err}");
        // Replay: the record, the relay settings, the channel map.
        let err = refused(bin().arg("replay").arg(input).arg("--out").arg(&out), &out);
        assert!(err.contains(&name), "{err}");
        for flag in ["--relay", "--channels"] {
            let err = refused(
                bin()
                    .arg("replay")
                    .arg(d.path().join("NOPE.cfg"))
                    .arg(flag)
                    .arg(input)
                    .arg("--out")
                    .arg(&out),
                &out,
            );
            assert!(err.contains(&name), "{flag}: {err}");
        }
        // `map`'s results.
        if input != &dir {
            let svg = d.path().join("map.svg");
            let err = refused(
                bin()
                    .arg("map")
                    .arg(input)
                    .args(["--x", "a", "--y", "b", "--out"])
                    .arg(&svg),
                &svg,
            );
            assert!(err.contains(&name), "{err}");
        }
    }
}

#[test]
fn questionable_combinations_exit_2_naming_field_and_range() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("out");
    for (case_name, set, needle) in [
        (
            "case-b-none.toml",
            "events.0.duration_s=30",
            "`events.0.duration_s`",
        ),
        (
            "case-a-none.toml",
            "solver.settle_window_s=25",
            "`solver.settle_window_s`",
        ),
        (
            "case-a-none.toml",
            "relay.f_nominal_hz=60",
            "`relay.f_nominal_hz`",
        ),
    ] {
        let err = refused(
            bin()
                .arg("run")
                .arg(case(case_name))
                .arg("--out")
                .arg(&out)
                .args(["--set", set]),
            &out,
        );
        assert!(
            err.contains(needle) && err.contains("allowed:"),
            "{set}: {err}"
        );
    }
}
