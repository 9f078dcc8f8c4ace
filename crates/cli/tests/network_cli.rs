//! `gfmswing run` on a network scenario: the folder (machines.*, buses.*, the figures,
//! summary.json), what a SMIB run left there removed, and the options and fields that do
//! not apply to networks refused with exit code 2 and nothing written.

mod common;

use std::path::{Path, PathBuf};

use common::*;

fn network_case(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../cases/networks")
        .join(name)
}

#[test]
fn a_network_scenario_writes_machines_buses_figures_and_the_summary_and_removes_a_smib_runs_files()
{
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("k");
    // A SMIB run first: its trace, events and figures must not survive the network run.
    ok(bin()
        .arg("run")
        .arg(case("case-a-variable.toml"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap());
    assert!(out.join("trace.csv").exists());
    let stdout = ok(bin()
        .arg("run")
        .arg(network_case("kundur-gfm-fault.toml"))
        .args(["--set", "solver.t_end_s=3", "--out"])
        .arg(&out)
        .output()
        .unwrap());
    assert!(
        stdout.contains("stable: no device lost synchronism"),
        "{stdout}"
    );
    for f in [
        "trace.csv",
        "trace.parquet",
        "events.csv",
        "delta.svg",
        "rx.png",
    ] {
        assert!(!out.join(f).exists(), "{f} left from the SMIB run");
    }
    for f in [
        "machines.parquet",
        "machines.csv",
        "buses.parquet",
        "buses.csv",
        "delta_coi.svg",
        "delta_coi.png",
        "bus_voltages.svg",
        "bus_voltages.png",
        "summary.json",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let csv = std::fs::read_to_string(out.join("machines.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "t_s,device,kind,delta_deg,omega_pu,p_pu,q_pu,i_pu"
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    // Four devices a row of the trace, G2 the GFM, the others the DYR's GENCLS.
    let first: Vec<(&str, &str)> = rows[..4].iter().map(|r| (r[1], r[2])).collect();
    assert_eq!(
        first,
        [("2:1", "gfm"), ("1:1", "sg"), ("3:1", "sg"), ("4:1", "sg")]
    );
    assert_eq!(rows.len() % 4, 0);
    let last_t: f64 = rows.last().unwrap()[0].parse().unwrap();
    assert_eq!(last_t, 3.0);
    // Every machine starts at synchronous speed.
    assert!(rows[..4].iter().all(|r| r[4] == "1.0"), "{:?}", &rows[..4]);
    let buses = std::fs::read_to_string(out.join("buses.csv")).unwrap();
    assert_eq!(buses.lines().next().unwrap(), "t_s,bus,v_pu,angle_deg");
    // Eleven buses a row; the same times as the machines.
    assert_eq!((buses.lines().count() - 1) / 11, rows.len() / 4);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["kind"], "network");
    assert_eq!(s["stability"]["stable"], true);
    let devs = s["stability"]["devices"].as_array().unwrap();
    assert_eq!(devs.len(), 4);
    assert!(devs.iter().all(|d| d["lost_synchronism"] == false));
}

#[test]
fn options_and_fields_that_do_not_apply_to_networks_exit_2_and_write_nothing() {
    let d = tempfile::tempdir().unwrap();
    let kundur = network_case("kundur-gfm-fault.toml");
    for (args, needle) in [
        (vec!["--comtrade"], "--comtrade"),
        (vec!["--scheme", "concentric"], "--scheme"),
        (vec!["--fidelity", "emt"], "--fidelity emt"),
        (vec!["--set", "solver.t_end_s=-1"], "solver.t_end_s"),
        (
            vec!["--set", "network.gfm.0.limiter.kind=bogus"],
            "limiter.kind",
        ),
    ] {
        let out = d.path().join(needle.trim_start_matches('-'));
        let err = fails_with_2(
            bin()
                .arg("run")
                .arg(&kundur)
                .args(&args)
                .arg("--out")
                .arg(&out)
                .output()
                .unwrap(),
        );
        assert!(err.contains(needle), "{args:?}: {err}");
        if args[0] != "--set" {
            assert!(err.contains("kundur-gfm-fault.toml"), "{args:?}: {err}");
        }
        assert!(!out.join("summary.json").exists(), "{args:?}");
    }
}

#[test]
fn a_bad_network_file_names_its_file_and_line_and_exits_2() {
    let d = tempfile::tempdir().unwrap();
    let raw = std::fs::read_to_string(network_case("ieee9_v33.raw")).unwrap();
    // Break the first bus record's base voltage.
    let mut lines: Vec<String> = raw.lines().map(String::from).collect();
    let at = lines
        .iter()
        .position(|l| l.trim_start().starts_with("1,"))
        .unwrap();
    let mut fields: Vec<String> = lines[at].split(',').map(String::from).collect();
    fields[2] = "abc".into();
    lines[at] = fields.join(",");
    std::fs::write(d.path().join("grid.raw"), lines.join("\n")).unwrap();
    std::fs::write(
        d.path().join("s.toml"),
        "name = \"bad\"\n[network]\nraw = \"grid.raw\"\n[solver]\nt_end_s = 1.0\n",
    )
    .unwrap();
    let err = fails_with_2(
        bin()
            .arg("run")
            .arg(d.path().join("s.toml"))
            .arg("--out")
            .arg(d.path().join("o"))
            .output()
            .unwrap(),
    );
    assert!(
        err.contains("grid.raw") && err.contains(&format!(":{}", at + 1)),
        "{err}"
    );
    assert!(!d.path().join("o").join("summary.json").exists());
}

#[test]
fn relays_at_every_line_end_write_their_events_settings_verdicts_and_measurements() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("r");
    let stdout = ok(bin()
        .arg("run")
        .arg(network_case("kundur-relays-line-fault.toml"))
        .args(["--set", "solver.t_end_s=1.5", "--out"])
        .arg(&out)
        .output()
        .unwrap());
    assert!(
        stdout
            .contains("16 relays: 16 correct; breakers opened: 7-8#1 at 0.550 s, 8-7#1 at 0.550 s"),
        "{stdout}"
    );
    let ev = std::fs::read_to_string(out.join("events.csv")).unwrap();
    let mut lines = ev.lines();
    assert_eq!(lines.next().unwrap(), "t_s,relay,element,event");
    let rows: Vec<&str> = lines.collect();
    assert!(rows.contains(&"0.5,7-8#1,Z1,trip"), "{ev}");
    assert!(rows.contains(&"0.55,8-7#1,breaker,open"), "{ev}");
    // Time order.
    let t: Vec<f64> = rows
        .iter()
        .map(|r| r.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert!(t.windows(2).all(|w| w[0] <= w[1]));
    let relays = std::fs::read_to_string(out.join("relays.csv")).unwrap();
    assert!(relays.starts_with(
        "relay,bus,remote_bus,ckt,verdict,psb,ost,ost_count,zone_trips,first_trip_s,breaker_open_s,trips_breaker\n"
    ));
    assert_eq!(relays.lines().count(), 17);
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("relays.json")).unwrap()).unwrap();
    let r0 = &j["relays"][0];
    assert_eq!(r0["id"], "5-6#1");
    assert!(r0["set_by"]
        .as_array()
        .unwrap()
        .iter()
        .any(|s| s["setting"] == "zones.Z3.reach_pu"));
    assert!(r0["settings"]["zones"][0]["reach_pu"].as_f64().unwrap() > 0.0);
    assert!(out.join("relay_measurements.parquet").exists());
    for f in [
        "relays_rx.svg",
        "relays_rx.png",
        "oneline.svg",
        "oneline.png",
    ] {
        assert!(std::fs::metadata(out.join(f)).unwrap().len() > 5_000, "{f}");
    }
    let svg = std::fs::read_to_string(out.join("relays_rx.svg")).unwrap();
    assert!(svg.contains("7-8#1") && svg.contains("correct"));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["relays"].as_array().unwrap().len(), 16);
    assert_eq!(s["fault_windows"][0]["end_s"], 0.55);
}

/// A run that loses synchronism says how many devices of how many, the first to go first,
/// and keeps the line short on a large grid (the rest are in summary.json).
#[test]
fn the_devices_that_lost_synchronism_are_listed_first_to_go_first() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("k");
    let stdout = ok(bin()
        .arg("run")
        .arg(network_case("kundur-gfm-fault.toml"))
        .args([
            "--set",
            "events.0.duration_s=0.6",
            "--set",
            "solver.t_end_s=4",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap());
    let line = stdout
        .lines()
        .find(|l| l.starts_with("lost synchronism"))
        .unwrap_or_else(|| panic!("{stdout}"));
    assert!(line.contains(": 4 of 4 devices, first "), "{line}");
    let times: Vec<f64> = line
        .split(" at ")
        .skip(1)
        .map(|s| s.split(' ').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(times.len(), 4, "{line}");
    assert!(times.windows(2).all(|w| w[0] <= w[1]), "{line}");
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let first = s["stability"]["devices"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|d| d["lost_at_s"].as_f64())
        .fold(f64::INFINITY, f64::min);
    assert!((first - times[0]).abs() < 1e-3, "{first} vs {line}");
}
