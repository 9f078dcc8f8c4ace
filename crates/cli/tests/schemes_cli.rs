//! `--scheme` on `run`, `replay` and `sweep`: several power-swing schemes judged on one
//! simulation, each identical to a run with that scheme set in the scenario.

mod common;

use common::*;
use std::path::Path;

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn json(p: &Path) -> serde_json::Value {
    serde_json::from_str(&read(p)).unwrap()
}

const SCHEMES: [&str; 4] = ["three_step", "concentric", "continuous", "scv"];

#[test]
fn run_with_every_scheme_equals_one_run_per_scheme() {
    let d = tempfile::tempdir().unwrap();
    let all = d.path().join("all");
    let quick = [
        "--set",
        "outputs.plots=false",
        "--set",
        "outputs.parquet=false",
    ];
    let text = ok(bin()
        .arg("run")
        .arg(case("case-e1-none.toml"))
        .args(quick)
        .args(["--scheme", "concentric", "--scheme", "all"])
        .arg("--out")
        .arg(&all)
        .output()
        .unwrap());
    for s in SCHEMES {
        // Each scheme's line, in words (`  three-step blinders  PSB yes, …`).
        let label = gfmswing_relay::SchemeKind::parse(s).unwrap().label();
        assert!(text.contains(&format!("  {label} ")), "{text}");
    }
    let summary = json(&all.join("summary.json"));
    let listed: Vec<&str> = summary["schemes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["scheme"].as_str().unwrap())
        .collect();
    // `concentric` first (the relay's own), then the rest of `all` in order, no repeats.
    assert_eq!(listed, ["concentric", "three_step", "continuous", "scv"]);
    assert_eq!(summary["relay"]["scheme"], "concentric");
    assert_eq!(
        read(&all.join("events.csv")),
        read(&all.join("events_concentric.csv"))
    );
    for (k, s) in listed.iter().enumerate() {
        let one = d.path().join(s);
        ok(bin()
            .arg("run")
            .arg(case("case-e1-none.toml"))
            .args(quick)
            .args(["--set", &format!("relay.psb.scheme={s}")])
            .arg("--out")
            .arg(&one)
            .output()
            .unwrap());
        assert_eq!(
            read(&one.join("events.csv")),
            read(&all.join(format!("events_{s}.csv"))),
            "{s}"
        );
        let single = json(&one.join("summary.json"));
        assert_eq!(
            single["relay"]["verdict"], summary["schemes"][k]["verdict"],
            "{s}"
        );
        assert_eq!(single["relay"]["scheme"], *s);
        assert_eq!(single["schemes"].as_array().unwrap().len(), 1);
    }
    // Re-running one scheme into the same folder removes the other schemes' logs.
    ok(bin()
        .arg("run")
        .arg(case("case-e1-none.toml"))
        .args(quick)
        .arg("--out")
        .arg(&all)
        .output()
        .unwrap());
    for s in SCHEMES {
        assert!(!all.join(format!("events_{s}.csv")).exists(), "{s}");
    }
    assert_eq!(
        json(&all.join("summary.json"))["schemes"]
            .as_array()
            .unwrap()
            .len(),
        1
    );
}

#[test]
fn unknown_scheme_exits_2_and_writes_nothing() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("x");
    // The flag is checked by the parser, the scenario field like any other.
    for (args, names) in [
        (["--scheme", "zigzag"], ["zigzag", "concentric"]),
        (
            ["--set", "relay.psb.scheme=zigzag"],
            ["relay.psb.scheme", "three_step"],
        ),
    ] {
        let err = fails_with_2(
            bin()
                .arg("run")
                .arg(case("case-a-variable.toml"))
                .args(args)
                .arg("--out")
                .arg(&out)
                .output()
                .unwrap(),
        );
        for n in names {
            assert!(err.contains(n), "{args:?}: {err}");
        }
        assert!(!out.exists());
    }
}

#[test]
fn replay_with_schemes() {
    let d = tempfile::tempdir().unwrap();
    let run_out = d.path().join("run");
    ok(bin()
        .arg("run")
        .arg(case("case-b-variable.toml"))
        .args(["--comtrade", "--set", "outputs.plots=false", "--out"])
        .arg(&run_out)
        .output()
        .unwrap());
    let rep = d.path().join("replay");
    let text = ok(bin()
        .arg("replay")
        .arg(run_out.join("comtrade.cfg"))
        .args(["--scheme", "three_step,scv", "--out"])
        .arg(&rep)
        .output()
        .unwrap());
    assert!(
        text.contains("  swing-centre voltage ") && text.contains("  three-step blinders "),
        "{text}"
    );
    let s = json(&rep.join("summary.json"));
    assert_eq!(s["schemes"].as_array().unwrap().len(), 2);
    assert_eq!(s["relay"]["scheme"], "three_step");
    assert_eq!(
        read(&rep.join("events.csv")),
        read(&rep.join("events_three_step.csv"))
    );
    // Case B under the variable VI slips: both schemes see the swing and trip out of step.
    for k in 0..2 {
        assert_eq!(s["schemes"][k]["psb"], true, "{s}");
        assert_eq!(s["schemes"][k]["ost"], true, "{s}");
    }
}

#[test]
fn sweep_adds_columns_per_scheme() {
    let d = tempfile::tempdir().unwrap();
    let file = d.path().join("s.toml");
    std::fs::write(
        &file,
        format!(
            "base = {:?}\n\
             set = [\"events.0.t_s=1\", \"solver.t_end_s=6\", \"solver.settle_window_s=1\"]\n\
             [[axes]]\nkind = \"list\"\nfield = \"events.0.jump_rad\"\nvalues = [-0.5, -3.0]\n",
            case("case-c1.toml").display().to_string()
        ),
    )
    .unwrap();
    let out = d.path().join("out");
    ok(bin()
        .arg("sweep")
        .arg(&file)
        .args(["--scheme", "continuous,scv", "--out"])
        .arg(&out)
        .output()
        .unwrap());
    let csv = read(&out.join("results.csv"));
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    for c in [
        "verdict.continuous",
        "psb.continuous",
        "ost.continuous",
        "zone_trip.continuous",
        "verdict.scv",
    ] {
        assert!(header.contains(&c), "{header:?}");
    }
    // Each scheme column equals the plain verdict of a sweep with that scheme in the base.
    let col = |text: &str, name: &str| -> Vec<String> {
        let mut lines = text.lines();
        let h: Vec<&str> = lines.next().unwrap().split(',').collect();
        let j = h.iter().position(|c| *c == name).unwrap();
        lines
            .map(|l| l.split(',').nth(j).unwrap().to_string())
            .collect()
    };
    for s in ["continuous", "scv"] {
        let one = d.path().join(format!("one-{s}"));
        let f1 = d.path().join(format!("s-{s}.toml"));
        std::fs::write(
            &f1,
            read(&file).replace(
                "\"solver.settle_window_s=1\"]",
                &format!("\"solver.settle_window_s=1\", \"relay.psb.scheme={s}\"]"),
            ),
        )
        .unwrap();
        ok(bin()
            .arg("sweep")
            .arg(&f1)
            .arg("--out")
            .arg(&one)
            .output()
            .unwrap());
        assert_eq!(
            col(&csv, &format!("verdict.{s}")),
            col(&read(&one.join("results.csv")), "verdict"),
            "{s}"
        );
    }
    // A map of a scheme's verdicts uses the verdict palette.
    let map = d.path().join("map.svg");
    ok(bin()
        .arg("map")
        .arg(&out)
        .args([
            "--x",
            "events.0.jump_rad",
            "--y",
            "events.0.jump_rad",
            "--color",
            "verdict.scv",
            "--out",
        ])
        .arg(&map)
        .output()
        .unwrap());
    assert!(map.exists());
}
