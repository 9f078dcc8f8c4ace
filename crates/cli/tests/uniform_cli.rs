//! Inputs and outputs every command shares: `--quiet` and progress lines, the program version
//! in every manifest, `theory` on a scenario file with `--set`, `sweep --set/--fidelity`,
//! `reproduce` from any directory, completions and the man page, human wording.

mod common;

use std::path::Path;

use common::*;

fn json(p: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

/// A two-point sweep of Case A, shortened.
fn small_sweep(dir: &Path) -> std::path::PathBuf {
    let p = dir.join("s.toml");
    std::fs::write(
        &p,
        format!(
            "name = \"s\"\nbase = {:?}\nset = [\"solver.t_end_s=3\", \"events.0.t_s=0.5\"]\n\
             [[axes]]\nkind = \"list\"\nfield = \"controls.h_s\"\nvalues = [5.0, 7.0]\n",
            case("case-a-variable.toml").display().to_string()
        ),
    )
    .unwrap();
    p
}

#[test]
fn sweep_prints_progress_lines_off_a_terminal_and_nothing_with_quiet() {
    let d = tempfile::tempdir().unwrap();
    let sw = small_sweep(d.path());
    let o = bin()
        .arg("sweep")
        .arg(&sw)
        .arg("--out")
        .arg(d.path().join("a"))
        .env("CI", "true")
        .output()
        .unwrap();
    ok(&o);
    let err = String::from_utf8_lossy(&o.stderr);
    let lines: Vec<&str> = err.lines().filter(|l| l.contains(" % (")).collect();
    // Two points: a line at 50 % and at 100 %.
    assert_eq!(lines.len(), 2, "{err}");
    assert!(
        lines[0].contains("50 % (1/2)") && lines[0].contains("ETA"),
        "{err}"
    );
    assert!(
        lines[1].contains("100 % (2/2)") && lines[1].ends_with("done"),
        "{err}"
    );
    let o = bin()
        .arg("sweep")
        .arg(&sw)
        .arg("--out")
        .arg(d.path().join("b"))
        .arg("--quiet")
        .output()
        .unwrap();
    ok(&o);
    assert!(
        o.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // --set and --fidelity reach every point and the manifest.
    ok(bin()
        .arg("sweep")
        .arg(&sw)
        .arg("--out")
        .arg(d.path().join("c"))
        .args(["-q", "--set", "solver.t_end_s=2.5", "--fidelity", "emt"])
        .output()
        .unwrap());
    let m = json(&d.path().join("c/sweep.json"));
    assert_eq!(m["base_scenario"]["solver"]["t_end_s"], 2.5);
    assert_eq!(m["base_scenario"]["fidelity"], "emt");
    assert_eq!(m["gfmswing_version"], gfmswing_study::version());
    assert_ne!(
        m["fingerprint"],
        json(&d.path().join("a/sweep.json"))["fingerprint"],
        "the overrides are part of the sweep"
    );
    // A bad override names the field and its range, exit 2.
    let err = fails_with_2(
        bin()
            .arg("sweep")
            .arg(&sw)
            .arg("--out")
            .arg(d.path().join("e"))
            .args(["--set", "solver.t_end_s=-1"])
            .output()
            .unwrap(),
    );
    assert!(err.contains("solver.t_end_s"), "{err}");
}

#[test]
fn margin_prints_progress_lines() {
    let d = tempfile::tempdir().unwrap();
    let o = bin()
        .arg("margin")
        .arg(case("case-e1-variable.toml"))
        .args([
            "--param",
            "events.0.dp_pu",
            "--lo",
            "0",
            "--hi",
            "1",
            "--tol",
            "0.1",
        ])
        .args(["--set", "solver.t_end_s=4", "--set", "events.0.t_s=0.5"])
        .arg("--out")
        .arg(d.path().join("m.json"))
        .output()
        .unwrap();
    ok(&o);
    let err = String::from_utf8_lossy(&o.stderr);
    // 2 ends + 4 halvings of [0, 1] to 0.1: a line per run crossing a tenth.
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| l.starts_with("margin runs:"))
        .collect();
    assert!(lines.len() >= 3, "{err}");
    assert!(lines.iter().all(|l| l.contains("/6)")), "{err}");
    let q = bin()
        .arg("-q")
        .arg("margin")
        .arg(case("case-e1-variable.toml"))
        .args([
            "--param",
            "events.0.dp_pu",
            "--lo",
            "0",
            "--hi",
            "1",
            "--tol",
            "0.5",
        ])
        .args(["--set", "solver.t_end_s=4", "--set", "events.0.t_s=0.5"])
        .output()
        .unwrap();
    ok(&q);
    assert!(
        q.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&q.stderr)
    );
}

#[test]
fn run_summary_and_comtrade_carry_the_version_and_output_reads_as_words() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("r");
    let stdout = ok(bin()
        .arg("run")
        .arg(case("case-b-variable.toml"))
        .arg("--out")
        .arg(&out)
        .args([
            "--set",
            "events.0.t_s=0.5",
            "--set",
            "solver.t_end_s=3",
            "--comtrade",
        ])
        .output()
        .unwrap());
    let v = gfmswing_study::version();
    assert!(v.starts_with(env!("CARGO_PKG_VERSION")), "{v}");
    assert_eq!(json(&out.join("summary.json"))["gfmswing_version"], v);
    let cfg = std::fs::read_to_string(out.join("comtrade.cfg")).unwrap();
    let first = cfg.lines().next().unwrap();
    assert!(
        first.contains(&format!("gfmswing {v}")),
        "rec_dev_id carries the version: {first}"
    );
    // Words, not Debug names or snake_case.
    assert!(
        stdout.contains("relay (three-step blinders): PSB "),
        "{stdout}"
    );
    assert!(stdout.contains("verdict: "), "{stdout}");
    for debug in [
        "ThreeStep",
        "PoleSlip",
        "StableSwing",
        "_swing",
        "three_step",
        "{",
    ] {
        assert!(!stdout.contains(debug), "{debug} in {stdout}");
    }
}

#[test]
fn theory_reads_a_scenario_file_and_sets() {
    let d = tempfile::tempdir().unwrap();
    // A scenario file as --system (it used to be refused: unknown field `description`).
    ok(bin()
        .args(["theory", "--out"])
        .arg(d.path().join("a"))
        .arg("--system")
        .arg(case("case-a-adaptive.toml"))
        .output()
        .unwrap());
    // The same file as the positional scenario, with --set.
    ok(bin()
        .arg("theory")
        .arg(case("case-a-adaptive.toml"))
        .arg("--out")
        .arg(d.path().join("b"))
        .args(["--set", "controls.p0_pu=0.6"])
        .output()
        .unwrap());
    let a = json(&d.path().join("a/critical.json"));
    let b = json(&d.path().join("b/critical.json"));
    assert_eq!(a["p0_pu"], 0.45);
    assert_eq!(b["p0_pu"], 0.6);
    // --set without a file: the Table I defaults with the override.
    ok(bin()
        .args(["theory", "--out"])
        .arg(d.path().join("c"))
        .args(["--set", "limiter.i_max_pu=1.3"])
        .output()
        .unwrap());
    assert_eq!(json(&d.path().join("c/critical.json"))["i_max_pu"], 1.3);
    let err = fails_with_2(
        bin()
            .args(["theory", "--out"])
            .arg(d.path().join("e"))
            .args(["--set", "controls.p0_pu=-7"])
            .output()
            .unwrap(),
    );
    assert!(err.contains("controls.p0_pu"), "{err}");
}

#[test]
fn completions_and_man_page_come_from_the_parser() {
    for (shell, marker, quiet) in [
        ("bash", "_gfmswing()", "--quiet"),
        ("zsh", "#compdef gfmswing", "--quiet"),
        ("fish", "complete -c gfmswing", "-l quiet"),
    ] {
        let s = ok(bin().args(["completions", shell]).output().unwrap());
        assert!(s.contains(marker), "{shell}: {}", &s[..s.len().min(200)]);
        for sub in ["reproduce", "sweep", "margin", "completions"] {
            assert!(s.contains(sub), "{shell} completes {sub}");
        }
        assert!(s.contains(quiet), "{shell} completes --quiet");
    }
    let man = ok(bin().arg("man").output().unwrap());
    assert!(
        man.starts_with(".ie") || man.contains(".TH gfmswing"),
        "{}",
        &man[..200]
    );
    assert!(man.contains(".TH gfmswing"));
    for sub in ["reproduce", "sweep", "theory", "run"] {
        assert!(man.contains(sub), "man lists {sub}");
    }
    let err = bin().args(["completions", "tcsh"]).output().unwrap();
    assert_eq!(err.status.code(), Some(2));
}

#[test]
fn reproduce_runs_from_any_directory() {
    let d = tempfile::tempdir().unwrap();
    let o = bin()
        .current_dir(d.path())
        .args([
            "reproduce",
            "--fidelity",
            "phasor",
            "--no-margins",
            "-q",
            "--out",
            "rep",
        ])
        .output()
        .unwrap();
    let stdout = ok(&o);
    assert!(
        o.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(stdout.contains("phasor (quasi-static): "), "{stdout}");
    let rep = json(&d.path().join("rep/reproduction.json"));
    assert_eq!(rep["gfmswing_version"], gfmswing_study::version());
    let first = &rep["runs"][0]["summary"];
    assert_eq!(first["scenario_file"], "cases/paper/case-a-adaptive.toml");
    assert_eq!(first["gfmswing_version"], gfmswing_study::version());
    let html = std::fs::read_to_string(d.path().join("rep/index.html")).unwrap();
    assert!(html.contains(&format!(
        "<footer>gfmswing {}</footer>",
        gfmswing_study::version()
    )));
    assert!(!html.contains("Line { m"), "no Debug names in the report");
    assert!(html.contains("line B–C at 50 %"), "the fault site in words");
    assert!(
        html.contains("way out") && !html.contains("WayOut"),
        "OST trip in words"
    );
    assert!(
        html.contains("P0 step +0.4 pu at 8 s"),
        "Case E's step in words"
    );
    // --cases still overrides: a folder without case files is refused with exit 2.
    std::fs::create_dir(d.path().join("empty")).unwrap();
    let err = fails_with_2(
        bin()
            .current_dir(d.path())
            .args(["reproduce", "--cases", "empty", "--out", "rep2", "-q"])
            .output()
            .unwrap(),
    );
    assert!(
        err.contains("empty") && err.contains("no case files"),
        "{err}"
    );
    // `--maps` outside the repository (no sweeps/ here) is refused before anything runs.
    let err = fails_with_2(
        bin()
            .current_dir(d.path())
            .args(["reproduce", "--maps", "--out", "rep3", "-q"])
            .output()
            .unwrap(),
    );
    assert!(
        err.contains("--maps sweeps: no verdict-map sweep files"),
        "{err}"
    );
    assert!(!d.path().join("rep3").exists(), "nothing written");
}
