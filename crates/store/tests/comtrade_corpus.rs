//! Replay of the record corpus (`crates/comtrade/tests/corpus/`, README.md there): for each
//! record, the six signals found by name (or the refusal listing the candidates), the
//! warnings, and whether the verdict is marked unreliable — on the record's own base
//! (`--base-kv auto`) and, for the records of another voltage, on the default 400 kV base.
//! Prints the mapping success rate over the three-phase records.

use std::path::{Path, PathBuf};

use gfmswing_store::comtrade_io::{replay_inputs_with, BaseKv, ReplayOptions};
use gfmswing_store::StoreError;

fn corpus(file: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../comtrade/tests/corpus")
        .join(file)
}

/// What the replay of a record must give.
enum Want {
    /// Channel numbers of va, vb, vc, ia, ib, ic; the base `--base-kv auto` must find; the
    /// texts the warnings must hold.
    Mapped([u32; 6], f64, &'static [&'static str]),
    /// Refused with this text (mapping), the record being three-phase or not.
    Refused(&'static str, bool),
}

const CORPUS: &[(&str, Want)] = &[
    (
        "sel_311c_vs.cfg",
        Want::Mapped([5, 6, 7, 1, 2, 3], 230.0, &[]),
    ),
    (
        "ge_d60_rev2001.cfg",
        Want::Mapped([1, 2, 3, 5, 6, 7], 345.0, &["rev_year"]),
    ),
    (
        "abb_rel670_iec.cfg",
        Want::Mapped([1, 2, 3, 4, 5, 6], 400.0, &["time_code", "tmq_code"]),
    ),
    (
        "siemens_7sa_status4.cfg",
        Want::Mapped([1, 2, 3, 5, 6, 7], 110.0, &["4 fields"]),
    ),
    (
        "nr_pcs931_gbk.cfg",
        Want::Mapped([1, 2, 3, 5, 6, 7], 500.0, &["gbk", "DOS end-of-file"]),
    ),
    (
        "ru_terminal_cp1251.cfg",
        Want::Mapped([1, 2, 3, 4, 5, 6], 220.0, &["cp1251", "\"1997\""]),
    ),
    (
        "sepam_ph1_rev2000.cfg",
        Want::Mapped([1, 2, 3, 4, 5, 6], 20.0, &["\"2000\""]),
    ),
    (
        "rtds_float32_from0.cfg",
        Want::Mapped([1, 2, 3, 4, 5, 6], 230.0, &["numbered from 0"]),
    ),
    (
        "pscad_ea_ka.cfg",
        Want::Mapped([1, 2, 3, 4, 5, 6], 132.0, &[]),
    ),
    (
        "atp_1991_prefix.cfg",
        Want::Mapped([1, 2, 3, 4, 5, 6], 138.0, &[]),
    ),
    (
        "dfr_bad_timestamps.cfg",
        Want::Mapped([1, 2, 3, 4, 5, 6], 138.0, &["not used"]),
    ),
    ("gen_6kv.cfg", Want::Mapped([1, 2, 3, 4, 5, 6], 6.0, &[])),
    (
        "missing_99999.cfg",
        Want::Mapped(
            [1, 2, 3, 4, 5, 6],
            400.0,
            &["va: 2 missing samples", "vb: 1 missing", "ia: 1 missing"],
        ),
    ),
    (
        "lf0_trigger1970.cfg",
        Want::Mapped(
            [1, 2, 3, 4, 5, 6],
            400.0,
            &["line frequency 0 Hz", "placeholder"],
        ),
    ),
    (
        "multirate_gap.cfg",
        Want::Mapped(
            [1, 2, 3, 4, 5, 6],
            400.0,
            &["jump 0.051000 s after sample 100"],
        ),
    ),
    (
        "units_spelled.cfg",
        Want::Mapped(
            [1, 2, 3, 4, 5, 6],
            400.0,
            &["unit \"volt\"; read as V", "has no unit; assumed A"],
        ),
    ),
    (
        "hv_bus_rst.cfg",
        Want::Mapped([1, 2, 3, 4, 5, 6], 220.0, &[]),
    ),
    (
        "secondary_van.cfg",
        Want::Mapped([1, 2, 3, 4, 5, 6], 345.0, &[]),
    ),
    (
        "two_lines_ambiguous.cfg",
        Want::Refused("ia: 2 candidates #4 \"LINE1 IA\", #7 \"LINE2 IA\"", true),
    ),
    (
        "pyct_sample_ascii.cff",
        Want::Refused("va: no analog channel is recognisably va", false),
    ),
    (
        "pyct_sample_iso8859-1.cfg",
        Want::Refused("va: no analog channel is recognisably va", false),
    ),
];

fn auto() -> ReplayOptions {
    ReplayOptions {
        base_kv: Some(BaseKv::Auto),
        ..ReplayOptions::default()
    }
}

#[test]
fn corpus_maps_and_judges_every_record() {
    let (mut three_phase, mut mapped) = (0, 0);
    for (file, want) in CORPUS {
        let path = corpus(file);
        let got = replay_inputs_with(&path, None, None, &[], &auto());
        match want {
            Want::Mapped(chs, kv, warns) => {
                three_phase += 1;
                let r = got.unwrap_or_else(|e| panic!("{file}: {e}"));
                mapped += 1;
                let idx: Vec<u32> = r
                    .mapping
                    .iter()
                    .map(|m| r.cfg.analog[m.position].index)
                    .collect();
                assert_eq!(idx, chs, "{file}: mapping");
                assert_eq!(r.summary["base_kv"], *kv, "{file}: --base-kv auto");
                let text: Vec<String> = r.warnings.iter().map(|w| w.to_string()).collect();
                for w in *warns {
                    assert!(
                        text.iter().any(|t| t.contains(w)),
                        "{file}: no warning with {w:?}: {text:?}"
                    );
                }
                // On its own base every record is plausible (the load is 1 pu, 0.5 pu).
                assert!(r.reliable, "{file}: {text:?}");
                assert_eq!(r.summary["reliable"], true);
                let v = r.summary["prefault"]["v_pu"].as_f64().unwrap();
                assert!((v - 1.0).abs() < 0.02, "{file}: pre-fault {v} pu");
                // The fault (0.4 pu, 4 pu at 80°) is seen: a zone-1 trip.
                assert!(r.relay.first_trip_s.is_some(), "{file}: no trip");
                // On the default 400 kV base, a record of another voltage is unreliable
                // (unless its voltage is within the band: 230 kV and up).
                if *kv < 200.0 {
                    let d = replay_inputs_with(&path, None, None, &[], &ReplayOptions::default())
                        .unwrap();
                    assert!(
                        !d.reliable,
                        "{file}: 400 kV base, pre-fault {} pu",
                        d.summary["prefault"]["v_pu"]
                    );
                    let t: Vec<String> = d.warnings.iter().map(|w| w.to_string()).collect();
                    let guess = format!("did you mean base_kv = {kv}?");
                    assert!(t.iter().any(|w| w.contains(&guess)), "{file}: {t:?}");
                    assert!(gfmswing_store::comtrade_io::describe(&d).contains("UNRELIABLE"));
                }
            }
            Want::Refused(text, is_three_phase) => {
                if *is_three_phase {
                    three_phase += 1;
                }
                let e = match got {
                    Err(e @ StoreError::Replay(_)) => e.to_string(),
                    Err(e) => panic!("{file}: refused for another reason: {e}"),
                    Ok(_) => panic!("{file}: replayed, but must be refused"),
                };
                assert!(e.contains(text), "{file}: {e}");
                assert!(e.contains("--channels-template"), "{file}: {e}");
            }
        }
    }
    println!(
        "corpus: {} records, {three_phase} three-phase, {mapped} mapped by name ({:.0} %)",
        CORPUS.len(),
        100.0 * mapped as f64 / three_phase as f64
    );
    assert!(mapped * 10 >= three_phase * 8);
}

#[test]
fn missing_samples_are_counted_and_cause_no_spurious_events() {
    let r = replay_inputs_with(&corpus("missing_99999.cfg"), None, None, &[], &auto()).unwrap();
    assert_eq!(r.summary["missing_samples"]["va"], 2);
    assert_eq!(r.summary["missing_samples"]["vb"], 1);
    assert_eq!(r.summary["missing_samples"]["ia"], 1);
    assert_eq!(r.summary["missing_samples"]["ic"], 0);
    // The same record without the missing samples gives the same events.
    let clean =
        replay_inputs_with(&corpus("lf0_trigger1970.cfg"), None, None, &[], &auto()).unwrap();
    let ev = |r: &gfmswing_store::comtrade_io::ReplayResult| {
        r.relay
            .events
            .iter()
            .map(|e| format!("{} {} {:.4}", e.element, e.event, e.t_s))
            .collect::<Vec<_>>()
    };
    assert_eq!(ev(&r), ev(&clean));
}

#[test]
fn placeholder_trigger_is_not_reported_and_strict_refuses_deviations() {
    let r = replay_inputs_with(&corpus("lf0_trigger1970.cfg"), None, None, &[], &auto()).unwrap();
    assert!(r.summary["trigger_s"].is_null());
    assert_eq!(r.settings.f_nominal_hz, 50.0);
    let strict = ReplayOptions {
        parse: gfmswing_store::comtrade_io::ParseOptions::strict(),
        ..auto()
    };
    for file in [
        "units_spelled.cfg",
        "ge_d60_rev2001.cfg",
        "rtds_float32_from0.cfg",
    ] {
        assert!(
            replay_inputs_with(&corpus(file), None, None, &[], &strict).is_err(),
            "{file}"
        );
    }
}

#[test]
fn channels_template_is_written_on_refusal_and_replays_once_edited() {
    let d = tempfile::tempdir().unwrap();
    let t = d.path().join("map.toml");
    let opts = ReplayOptions {
        channels_template: Some(t.clone()),
        ..auto()
    };
    let e =
        replay_inputs_with(&corpus("two_lines_ambiguous.cfg"), None, None, &[], &opts).unwrap_err();
    assert!(
        e.to_string()
            .contains(&format!("written to {}", t.display())),
        "{e}"
    );
    let text = std::fs::read_to_string(&t).unwrap();
    assert!(text.contains("va = \"#1\""), "{text}");
    assert!(
        text.contains("# TODO ia: one of #4 \"LINE1 IA\", #7 \"LINE2 IA\""),
        "{text}"
    );
    // Choose line 2 by uncommenting its candidates.
    let edited = text
        .replace("# ia = \"#7\"", "ia = \"#7\"")
        .replace("# ib = \"#8\"", "ib = \"#8\"")
        .replace("# ic = \"#9\"", "ic = \"#9\"");
    std::fs::write(&t, edited).unwrap();
    let r = replay_inputs_with(
        &corpus("two_lines_ambiguous.cfg"),
        None,
        Some(&t),
        &[],
        &auto(),
    )
    .unwrap();
    let idx: Vec<u32> = r
        .mapping
        .iter()
        .map(|m| r.cfg.analog[m.position].index)
        .collect();
    assert_eq!(idx, [1, 2, 3, 7, 8, 9]);
    // One channel for three signals is refused.
    std::fs::write(&t, "ia = \"#4\"\nib = \"#4\"\nic = \"#4\"\n").unwrap();
    let e = replay_inputs_with(
        &corpus("two_lines_ambiguous.cfg"),
        None,
        Some(&t),
        &[],
        &auto(),
    )
    .unwrap_err();
    assert!(
        e.to_string()
            .contains("ia and ib are both mapped to analog channel #4"),
        "{e}"
    );
}

/// S1, S2: a record sampled too coarsely to represent the waveform (below 8 samples a
/// cycle), or shorter than two cycles, gives an unreliable verdict with a warning naming the
/// field; a record coarser than the relay but above 8 a cycle is warned about only. The
/// 6-kV record (1 000 Hz at 50 Hz, 20 a cycle, 200 samples) with its `samp` rewritten.
#[test]
fn coarse_or_short_records_are_unreliable() {
    let d = tempfile::tempdir().unwrap();
    let cfg = std::fs::read_to_string(corpus("gen_6kv.cfg")).unwrap();
    let dat = std::fs::read(corpus("gen_6kv.dat")).unwrap();
    let opts = ReplayOptions {
        base_kv: Some(BaseKv::Kv(6.0)),
        ..ReplayOptions::default()
    };
    for (rate, reliable, what) in [
        ("1000", true, None),
        ("500", true, Some("10.000 samples a cycle")),
        ("200", false, Some("below 8 a cycle")),
        ("100000", false, Some("fewer than 2")),
    ] {
        let name = format!("r{rate}");
        std::fs::write(
            d.path().join(format!("{name}.cfg")),
            cfg.replace("1000,200", &format!("{rate},200")),
        )
        .unwrap();
        std::fs::write(d.path().join(format!("{name}.dat")), &dat).unwrap();
        let r = replay_inputs_with(
            &d.path().join(format!("{name}.cfg")),
            None,
            None,
            &[],
            &opts,
        )
        .unwrap_or_else(|e| panic!("{rate} Hz: {e}"));
        let text: Vec<String> = r.warnings.iter().map(|w| w.to_string()).collect();
        assert_eq!(r.reliable, reliable, "{rate} Hz: {text:?}");
        match what {
            Some(w) => assert!(text.iter().any(|t| t.contains(w)), "{rate} Hz: {text:?}"),
            None => assert!(
                !text.iter().any(|t| t.contains("samples a cycle")),
                "{rate} Hz: {text:?}"
            ),
        }
    }
}
