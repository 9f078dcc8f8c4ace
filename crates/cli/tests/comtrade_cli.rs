//! `gfmswing run --comtrade` and `gfmswing replay` end to end.

mod common;

use common::*;

#[test]
fn run_exports_and_replay_reads_back() {
    let d = tempfile::tempdir().unwrap();
    let run_out = d.path().join("run");
    let out = bin()
        .arg("run")
        .arg(case("case-b-variable.toml"))
        .args([
            "--comtrade",
            "--set",
            "outputs.comtrade_format=ascii",
            "--set",
            "outputs.plots=false",
        ])
        .arg("--out")
        .arg(&run_out)
        .output()
        .unwrap();
    let text = ok(&out);
    assert!(
        text.contains("COMTRADE: comtrade.cfg + comtrade.dat (ASCII, 4800 Hz)"),
        "{text}"
    );
    let cfg = std::fs::read_to_string(run_out.join("comtrade.cfg")).unwrap();
    assert!(
        cfg.starts_with(&format!(
            "case-b-variable,gfmswing {},2013\r\n14,6A,8D\r\n",
            gfmswing_study::version()
        )),
        "{cfg}"
    );
    assert!(
        cfg.contains("\r\n4800,96001\r\n") && cfg.contains("\r\nASCII\r\n"),
        "{cfg}"
    );
    assert!(run_out.join("comtrade.dat").exists());

    let rep = d.path().join("replay");
    let out = bin()
        .arg("replay")
        .arg(run_out.join("comtrade.cfg"))
        .arg("--out")
        .arg(&rep)
        .output()
        .unwrap();
    let text = ok(&out);
    assert!(text.contains("2013 ASCII record, 96001 samples"), "{text}");
    assert!(text.contains("OST yes"), "{text}");
    for f in [
        "events.csv",
        "summary.json",
        "rx.svg",
        "rx.png",
        "measurements.parquet",
        "measurements.csv",
    ] {
        assert!(rep.join(f).exists(), "{f} missing");
    }
    let events = std::fs::read_to_string(rep.join("events.csv")).unwrap();
    assert!(events.starts_with("t_s,element,event\n"));
    assert!(
        events.contains(",OST,trip\n") && events.contains(",PSB,on\n"),
        "{events}"
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(rep.join("summary.json")).unwrap()).unwrap();
    let relay = s["relay"].as_object().unwrap();
    assert_eq!(relay["ost"], true);
    assert!(
        relay.get("verdict").is_none() && s.get("ground_truth").is_none(),
        "no ground truth in a replay"
    );
    assert_eq!(s["channels"]["ia"]["id"], "IA");
    assert_eq!(s["revision"], "2013");
    assert!((s["trigger_s"].as_f64().unwrap() - 4.0).abs() < 1e-9);
}

#[test]
fn replay_with_relay_settings_and_channel_map() {
    let d = tempfile::tempdir().unwrap();
    // A field-style record: odd names, kV and kA, secondary currents, one extra channel.
    let cfg = "FIELD,IED 9,1999\r\n7,7A,0D\r\n\
        1,UL1,,,kV,0.01,0,0,-32767,32767,400000,100,P\r\n\
        2,UL2,,,kV,0.01,0,0,-32767,32767,400000,100,P\r\n\
        3,UL3,,,kV,0.01,0,0,-32767,32767,400000,100,P\r\n\
        4,IL1,,,A,0.0001,0,0,-32767,32767,2000,1,S\r\n\
        5,IL2,,,A,0.0001,0,0,-32767,32767,2000,1,S\r\n\
        6,IL3,,,A,0.0001,0,0,-32767,32767,2000,1,S\r\n\
        7,F,,,Hz,0.01,0,0,-32767,32767,1,1,P\r\n\
        60\r\n1\r\n960,960\r\n01/02/2020,03:04:05.000000\r\n01/02/2020,03:04:05.500000\r\nASCII\r\n1\r\n";
    // One second of a balanced 60 Hz set: 1 pu voltage, 0.5 pu current at 30° lag, at
    // 400 kV / 100 MVA: 230.94 kV and 72.17 A primary (0.036 A secondary).
    let mut dat = String::new();
    let vpk = 400.0 / 3f64.sqrt() * 2f64.sqrt();
    let ipk = 0.5 * 144.3375673 * 2f64.sqrt() / 2000.0;
    for k in 0..960 {
        let th = 2.0 * std::f64::consts::PI * 60.0 * k as f64 / 960.0;
        let mut row = format!("{},{}", k + 1, (k as f64 * 1e6 / 960.0).round());
        for p in 0..3 {
            let sh = -2.0 * std::f64::consts::PI / 3.0 * p as f64;
            row += &format!(",{}", (vpk * (th + sh).cos() / 0.01).round());
        }
        for p in 0..3 {
            let sh = -2.0 * std::f64::consts::PI / 3.0 * p as f64 - std::f64::consts::FRAC_PI_6;
            row += &format!(",{}", (ipk * (th + sh).cos() / 0.0001).round());
        }
        row += ",6000\r\n";
        dat += &row;
    }
    std::fs::write(d.path().join("FIELD.CFG"), cfg).unwrap();
    std::fs::write(d.path().join("FIELD.DAT"), dat).unwrap();
    std::fs::write(
        d.path().join("relay.toml"),
        "f_nominal_hz = 60\n[front_end]\nsamples_per_cycle = 16\n",
    )
    .unwrap();
    let out = bin()
        .arg("replay")
        .arg(d.path().join("FIELD.CFG"))
        .arg("--relay")
        .arg(d.path().join("relay.toml"))
        .arg("--out")
        .arg(d.path().join("r1"))
        .output()
        .unwrap();
    let text = ok(&out);
    assert!(
        text.contains("va=UL1 vb=UL2 vc=UL3 ia=IL1 ib=IL2 ic=IL3"),
        "{text}"
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.path().join("r1/summary.json")).unwrap())
            .unwrap();
    assert_eq!(s["relay"]["samples_per_cycle"], 16);
    assert_eq!(s["relay"]["f_nominal_hz"], 60.0);
    // Z = 1/0.5 ∠30° = 2 pu: outside every characteristic, nothing happens.
    assert_eq!(s["relay"]["entered_outer"], false);
    // Secondary currents: ×2000 to primary, then / 144.34 A per pu.
    let to_pu = s["channels"]["ia"]["to_pu"].as_f64().unwrap();
    assert!(
        (to_pu - 2000.0 / 144.337_567_297_406_4).abs() < 1e-9,
        "{to_pu}"
    );

    // An explicit map that picks other channels and bases, with reversed currents.
    std::fs::write(
        d.path().join("map.toml"),
        "base_kv = 200\nia = \"#4\"\nib = \"il2\"\nic = \"IL3\"\ninvert_currents = true\n",
    )
    .unwrap();
    let out = bin()
        .arg("replay")
        .arg(d.path().join("FIELD.CFG"))
        .arg("--channels")
        .arg(d.path().join("map.toml"))
        .arg("--out")
        .arg(d.path().join("r2"))
        .output()
        .unwrap();
    ok(&out);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.path().join("r2/summary.json")).unwrap())
            .unwrap();
    assert_eq!(s["base_kv"], 200.0);
    assert!(s["channels"]["ia"]["to_pu"].as_f64().unwrap() < 0.0);
    assert_eq!(
        s["relay"]["f_nominal_hz"], 60.0,
        "default settings follow the record's lf"
    );
}

#[test]
fn malformed_records_exit_2_naming_file_line_and_field() {
    let d = tempfile::tempdir().unwrap();
    let cfg = "S,D,2013\r\n1,1A,0D\r\n1,VA,A,,V,x,0,0,-1,1,1,1,P\r\n";
    std::fs::write(d.path().join("bad.cfg"), cfg).unwrap();
    let out = bin()
        .arg("replay")
        .arg(d.path().join("bad.cfg"))
        .arg("--out")
        .arg(d.path().join("o"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad.cfg:3: field `a (analog channel 1)`"),
        "{err}"
    );
    assert!(!d.path().join("o").exists(), "no partial output folder");

    // A data file that ends early.
    let cfg = "S,D,2013\r\n6,6A,0D\r\n1,VA,A,,V,1,0,0,-1,1,1,1,P\r\n2,VB,B,,V,1,0,0,-1,1,1,1,P\r\n3,VC,C,,V,1,0,0,-1,1,1,1,P\r\n\
               4,IA,A,,A,1,0,0,-1,1,1,1,P\r\n5,IB,B,,A,1,0,0,-1,1,1,1,P\r\n6,IC,C,,A,1,0,0,-1,1,1,1,P\r\n\
               50\r\n1\r\n1000,3\r\n01/01/2000,00:00:00.000000\r\n01/01/2000,00:00:00.000000\r\nBINARY\r\n1\r\n";
    std::fs::write(d.path().join("short.cfg"), cfg).unwrap();
    std::fs::write(d.path().join("short.dat"), [0u8; 30]).unwrap();
    let out = bin()
        .arg("replay")
        .arg(d.path().join("short.cfg"))
        .arg("--strict")
        .arg("--out")
        .arg(d.path().join("o"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("short.dat: record 2 (byte 20): field `record`"),
        "{err}"
    );
    // Read leniently, the incomplete record and the missing ones are warned of.
    let out = bin()
        .arg("replay")
        .arg(d.path().join("short.cfg"))
        .arg("--out")
        .arg(d.path().join("o"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("short.dat: record 2 (byte 20): field `record`: the data ends 10 bytes into a 20-byte record"), "{err}");
    assert!(
        err.contains("the data holds 1 records, the configuration declares 3"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(d.path().join("o"));

    // A record whose channels cannot be recognised.
    let cfg = "S,D,2013\r\n1,1A,0D\r\n1,X1,,,Hz,1,0,0,-1,1,1,1,P\r\n50\r\n1\r\n1000,1\r\n\
               01/01/2000,00:00:00.000000\r\n01/01/2000,00:00:00.000000\r\nASCII\r\n1\r\n";
    std::fs::write(d.path().join("odd.cfg"), cfg).unwrap();
    std::fs::write(d.path().join("odd.dat"), "1,0,0\r\n").unwrap();
    let out = bin()
        .arg("replay")
        .arg(d.path().join("odd.cfg"))
        .arg("--out")
        .arg(d.path().join("o"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("no analog channel is recognisably va") && err.contains("--channels"),
        "{err}"
    );

    // A bad export rate is refused before anything runs.
    let out = bin()
        .arg("run")
        .arg(case("case-a-none.toml"))
        .args([
            "--comtrade",
            "--set",
            "outputs.comtrade_rate_hz=4725",
            "--out",
        ])
        .arg(d.path().join("o"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("outputs.comtrade_rate_hz"));
}

fn corpus(file: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../comtrade/tests/corpus")
        .join(file)
}

/// `--strict`, `--encoding`, `--base-kv` and `--channels-template` end to end, on records of
/// the corpus: warnings on standard error and in summary.json, refusals with exit code 2.
#[test]
fn replay_flags_for_field_records() {
    let d = tempfile::tempdir().unwrap();
    let summary = |dir: &str| -> serde_json::Value {
        serde_json::from_str(
            &std::fs::read_to_string(d.path().join(dir).join("summary.json")).unwrap(),
        )
        .unwrap()
    };
    // A 6-kV record on the default 400 kV base: exit 0, but warned and unreliable.
    let out = bin()
        .arg("replay")
        .arg(corpus("gen_6kv.cfg"))
        .arg("--out")
        .arg(d.path().join("g400"))
        .output()
        .unwrap();
    let text = ok(&out);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("did you mean base_kv = 6?"), "{err}");
    assert!(text.contains("verdict UNRELIABLE"), "{text}");
    let s = summary("g400");
    assert_eq!(s["reliable"], false);
    assert!(s["warnings"][0]
        .as_str()
        .unwrap()
        .contains("pre-fault voltage 0.015 pu"));
    // --base-kv auto: 6 kV, reliable; --base-kv 6 the same.
    for (arg, dir) in [("auto", "gauto"), ("6", "g6")] {
        ok(bin()
            .arg("replay")
            .arg(corpus("gen_6kv.cfg"))
            .args(["--base-kv", arg, "--out"])
            .arg(d.path().join(dir))
            .output()
            .unwrap());
        let s = summary(dir);
        assert_eq!(
            (s["base_kv"].as_f64(), &s["reliable"]),
            (Some(6.0), &serde_json::json!(true)),
            "{arg}"
        );
    }
    let e = fails_with_2(
        bin()
            .arg("replay")
            .arg(corpus("gen_6kv.cfg"))
            .args(["--base-kv", "x", "--out"])
            .arg(d.path().join("gx"))
            .output()
            .unwrap(),
    );
    assert!(e.contains("--base-kv"), "{e}");
    // --strict refuses what is otherwise read with a warning.
    let e = fails_with_2(
        bin()
            .arg("replay")
            .arg(corpus("ge_d60_rev2001.cfg"))
            .args(["--strict", "--out"])
            .arg(d.path().join("s"))
            .output()
            .unwrap(),
    );
    assert!(e.contains("ge_d60_rev2001.cfg:1: field `rev_year`"), "{e}");
    assert!(!d.path().join("s").exists());
    // --encoding: GBK names shown decoded; forced latin-1 they are not found by name.
    let out = bin()
        .arg("replay")
        .arg(corpus("nr_pcs931_gbk.cfg"))
        .args(["--base-kv", "auto", "--out"])
        .arg(d.path().join("nr"))
        .output()
        .unwrap();
    assert!(ok(&out).contains("va=线路A相电压"));
    assert_eq!(summary("nr")["channels"]["ia"]["id"], "线路A相电流");
    // Forced latin-1 the names are garbled (the `ph` fields A/B/C still tell the phases).
    ok(bin()
        .arg("replay")
        .arg(corpus("nr_pcs931_gbk.cfg"))
        .args(["--encoding", "latin-1", "--out"])
        .arg(d.path().join("nr2"))
        .output()
        .unwrap());
    assert_eq!(summary("nr2")["channels"]["ia"]["id"], "ÏßÂ·AÏàµçÁ÷");
    // --channels-template on an ambiguous record: exit 2, the map written.
    let t = d.path().join("map.toml");
    let e = fails_with_2(
        bin()
            .arg("replay")
            .arg(corpus("two_lines_ambiguous.cfg"))
            .arg("--channels-template")
            .arg(&t)
            .arg("--out")
            .arg(d.path().join("amb"))
            .output()
            .unwrap(),
    );
    assert!(
        e.contains("ia: 2 candidates #4 \"LINE1 IA\", #7 \"LINE2 IA\""),
        "{e}"
    );
    let map = std::fs::read_to_string(&t).unwrap();
    assert!(
        map.contains("# TODO ib: one of #5 \"LINE1 IB\", #8 \"LINE2 IB\""),
        "{map}"
    );
}
