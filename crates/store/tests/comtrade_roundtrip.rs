//! COMTRADE round trip (docs/comtrade.md): a simulated event exported as a record and
//! replayed gives the same relay events as the relay's sampled path run directly on the
//! simulated bus-B signals, to within one processing interval — in every data format, at the
//! relay's own rate and at 4800 Hz (resampled by the relay), with non-default bases and
//! ratios; and, for an EMT run (whose relay is the sampled path), the run's own events. The export's digital channels follow the run's relay log sample by sample, and
//! the bytes are the same each time.

use std::path::{Path, PathBuf};

use gfmswing_comtrade::{parse_cfg, parse_dat, ReadOptions};
use gfmswing_relay::Element;
use gfmswing_relay::{run_samples, RelayEvent};
use gfmswing_store::comtrade_io::{
    bus_b_samples, export_record, replay_record, write_run_record, ChannelMap, DIGITAL_CHANNELS,
};
use gfmswing_study::run::{run, RunResult};
use gfmswing_study::scenario::Scenario;

fn case(name: &str, sets: &[(&str, &str)]) -> Scenario {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../cases/paper")
        .join(format!("{name}.toml"));
    let mut all = vec![("outputs.comtrade".to_string(), "true".to_string())];
    all.extend(sets.iter().map(|(k, v)| (k.to_string(), v.to_string())));
    Scenario::load(&p, &all).unwrap_or_else(|e| panic!("{e}"))
}

/// The same events in the same order, each within `tol` seconds.
fn assert_same_events(a: &[RelayEvent], b: &[RelayEvent], tol: f64, what: &str) {
    let kinds = |v: &[RelayEvent]| {
        v.iter()
            .map(|e| format!("{} {}", e.element, e.event))
            .collect::<Vec<_>>()
    };
    assert_eq!(kinds(a), kinds(b), "{what}: event sequences differ");
    for (x, y) in a.iter().zip(b) {
        assert!(
            (x.t_s - y.t_s).abs() <= tol + 1e-9,
            "{what}: {} {} at {} s vs {} s (tolerance {tol} s)",
            x.element,
            x.event,
            x.t_s,
            y.t_s
        );
    }
}

fn export_and_replay(
    sc: &Scenario,
    r: &RunResult,
    map: &ChannelMap,
) -> (PathBuf, tempfile::TempDir, Vec<RelayEvent>) {
    let dir = tempfile::tempdir().unwrap();
    write_run_record(sc, r, sc.comtrade.as_ref().unwrap(), dir.path()).unwrap();
    let cfg = dir.path().join("comtrade.cfg");
    let rep = replay_record(&cfg, &sc.relay, "scenario", map, &[]).unwrap();
    (cfg, dir, rep.relay.events)
}

fn direct_events(sc: &Scenario, r: &RunResult) -> Vec<RelayEvent> {
    let rec = bus_b_samples(&r.trace, sc.system.f_nominal_hz, sc.relay.samples_per_cycle);
    run_samples(&sc.relay, &rec).events
}

#[test]
fn replay_matches_the_direct_sampled_run_in_every_format() {
    // Case B, variable VI: a fault, a swing into PSB, a pole slip and an OST trip.
    let base = case("case-b-variable", &[]);
    let r = run(&base).unwrap();
    let direct = direct_events(&base, &r);
    assert!(
        direct.iter().any(|e| e.element == Element::Ost),
        "the case exercises OST"
    );
    assert!(
        direct.iter().any(|e| e.element == Element::Psb),
        "the case exercises PSB"
    );
    let interval = base.relay.processing_interval_samples as f64
        / (base.relay.f_nominal_hz * base.relay.samples_per_cycle as f64);
    for format in ["ascii", "binary", "binary32", "float32"] {
        for rate in ["1000", "4800"] {
            let sc = case(
                "case-b-variable",
                &[
                    ("outputs.comtrade_format", format),
                    ("outputs.comtrade_rate_hz", rate),
                ],
            );
            let (_, _dir, replayed) = export_and_replay(&sc, &r, &ChannelMap::default());
            assert_same_events(
                &direct,
                &replayed,
                interval,
                &format!("{format} at {rate} Hz"),
            );
        }
    }
}

/// With `fidelity = "emt"` the run's own relay is the sampled path: the replay of its
/// export reproduces the run's events themselves.
#[test]
fn emt_run_and_the_replay_of_its_export_agree() {
    let sc = case("case-b-variable", &[("fidelity", "emt")]);
    let r = run(&sc).unwrap();
    assert!(r.relay.ost, "the EMT case slips a pole");
    let interval = 1.0 / (sc.relay.f_nominal_hz * sc.relay.samples_per_cycle as f64);
    let (_, _dir, replayed) = export_and_replay(&sc, &r, &ChannelMap::default());
    assert_same_events(&r.relay.events, &replayed, interval, "EMT run vs replay");
}

#[test]
fn other_bases_ratios_and_a_channel_map() {
    let sc = case(
        "case-d",
        &[
            ("comtrade.base_kv", "230"),
            ("comtrade.base_mva", "500"),
            ("comtrade.ct_ratio", "1200"),
            ("comtrade.vt_ratio", "2090.9"),
            ("comtrade.station_name", "SUB 7"),
            ("comtrade.device_id", "LINE 3 RELAY"),
            ("outputs.comtrade_format", "float32"),
        ],
    );
    let r = run(&sc).unwrap();
    let direct = direct_events(&sc, &r);
    let interval = 1.0 / (sc.relay.f_nominal_hz * sc.relay.samples_per_cycle as f64);
    let map = ChannelMap::from_toml(
        "map.toml",
        "base_kv = 230\nbase_mva = 500\nva = \"#1\"\nvb = \"vb\"\nvc = \"VC\"\nia = \"IA\"\nib = \"#5\"\nic = \"IC\"\n",
    )
    .unwrap();
    let (cfg_path, _dir, replayed) = export_and_replay(&sc, &r, &map);
    assert_same_events(&direct, &replayed, interval, "case D, 230 kV / 500 MVA");
    let text = std::fs::read_to_string(&cfg_path).unwrap();
    assert!(text.starts_with("SUB 7,LINE 3 RELAY,2013\r\n"), "{text}");
    let cfg = parse_cfg("c", text.as_bytes()).unwrap();
    assert_eq!(
        (cfg.analog[0].primary, cfg.analog[0].secondary),
        (2090.9, 1.0)
    );
    assert_eq!(
        (cfg.analog[3].primary, cfg.analog[3].secondary),
        (1200.0, 1.0)
    );
    // With the default bases (400 kV, 100 MVA) the impedance is off by
    // (400²/100)/(230²/500) ≈ 15: a different story.
    let (_, _d2, wrong) = export_and_replay(&sc, &r, &ChannelMap::default());
    assert_ne!(wrong, replayed);
}

#[test]
fn export_fields_digital_channels_and_determinism() {
    let sc = case("case-b-variable", &[("outputs.comtrade_format", "binary")]);
    let r = run(&sc).unwrap();
    let ex = sc.comtrade.clone().unwrap();
    let (cfg, data) = export_record(&sc, &r, &ex);
    assert_eq!(cfg.revision.year(), "2013");
    assert_eq!(cfg.station_name, "case-b-variable");
    assert_eq!(cfg.line_frequency_hz, 50.0);
    assert_eq!(cfg.sample_rates.len(), 1);
    assert_eq!(cfg.sample_rates[0].rate_hz, 4800.0);
    // 20 s at 4800 Hz, both ends included.
    assert_eq!(cfg.total_samples(), 96_001);
    assert_eq!(cfg.start.to_cfg(cfg.revision), "01/01/2000,00:00:00.000000");
    // The trigger is the first disturbance (the fault at 4 s).
    assert!((cfg.trigger_s() - 4.0).abs() < 1e-9);
    assert_eq!(cfg.time_multiplier, 1.0);
    let ids: Vec<&str> = cfg.status.iter().map(|s| s.id.as_str()).collect();
    assert_eq!(ids, DIGITAL_CHANNELS);
    let units: Vec<&str> = cfg.analog.iter().map(|c| c.unit.as_str()).collect();
    assert_eq!(units, ["V", "V", "V", "A", "A", "A"]);
    // Primary values: at t = 0 the voltage is V_B·(400 kV/√3) in magnitude.
    let v0 = r.trace.v_b[0].norm() * 400e3 / 3f64.sqrt() * std::f64::consts::SQRT_2;
    let peak = data.analog[0][..96]
        .iter()
        .fold(0.0f64, |m, x| m.max(x.abs()));
    assert!((peak - v0).abs() < 0.01 * v0, "peak {peak} V vs {v0} V");
    // Each digital channel switches at the first sample at or after its logged event.
    for (c, name) in DIGITAL_CHANNELS.iter().enumerate() {
        let (el, on, off) = match *name {
            "PSB" => ("PSB", "on", Some("off")),
            "OST TRIP" => ("OST", "trip", None),
            n if n.ends_with("PICKUP") => (&n[..2], "pickup", Some("dropout")),
            n => (&n[..2], "trip", None),
        };
        for e in r.relay.events.iter().filter(|e| e.element.name() == el) {
            let k = (e.t_s * 4800.0 - 1e-6).ceil() as usize;
            if e.event.name() == on {
                assert!(data.status[c][k], "{name} on at {} s (sample {k})", e.t_s);
                assert!(
                    k == 0 || !data.status[c][k - 1] || off.is_none() || e.t_s <= 1e-9,
                    "{name} was already on before {} s",
                    e.t_s
                );
            } else if Some(e.event.name()) == off {
                assert!(!data.status[c][k], "{name} off at {} s", e.t_s);
            }
        }
    }
    // The files on disk decode to what was built, and are the same bytes every time.
    let d1 = tempfile::tempdir().unwrap();
    let d2 = tempfile::tempdir().unwrap();
    write_run_record(&sc, &r, &ex, d1.path()).unwrap();
    write_run_record(&sc, &run(&sc).unwrap(), &ex, d2.path()).unwrap();
    for f in ["comtrade.cfg", "comtrade.dat"] {
        assert_eq!(
            std::fs::read(d1.path().join(f)).unwrap(),
            std::fs::read(d2.path().join(f)).unwrap(),
            "{f}"
        );
    }
    let back = parse_cfg("c", &std::fs::read(d1.path().join("comtrade.cfg")).unwrap()).unwrap();
    assert_eq!(back, cfg);
    let dat = parse_dat(
        &back,
        "d",
        &std::fs::read(d1.path().join("comtrade.dat")).unwrap(),
        &ReadOptions::default(),
    )
    .unwrap();
    assert_eq!(dat.status, data.status);
    assert_eq!(dat.timestamps, data.timestamps);
    // Only the temporary-file-free pair is left.
    let names: Vec<String> = std::fs::read_dir(d1.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");
}

#[test]
fn rate_must_be_whole_samples_per_cycle() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/paper/case-a-none.toml");
    let e = Scenario::load(
        &p,
        &[
            ("outputs.comtrade".into(), "true".into()),
            ("outputs.comtrade_rate_hz".into(), "4725".into()),
        ],
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("outputs.comtrade_rate_hz")
            && e.to_string().contains("whole number"),
        "{e}"
    );
    // Not checked when the export is off.
    Scenario::load(&p, &[("outputs.comtrade_rate_hz".into(), "4725".into())]).unwrap();
    let e = Scenario::load(
        &p,
        &[
            ("outputs.comtrade".into(), "true".into()),
            ("comtrade.station_name".into(), "A,B".into()),
        ],
    )
    .unwrap_err();
    assert!(e.to_string().contains("comtrade.station_name"), "{e}");
}
