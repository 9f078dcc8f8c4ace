//! The adaptive phasor engine (`solver.method = "dopri5"`, the default, at its default
//! tolerances) with the event-driven relay against a fine fixed-step reference (RK4 at
//! 0.05 ms, the relay on the same 1-ms clock, every instant evaluated) on every paper case
//! and every power-swing scheme: identical relay event logs (element, event and instant),
//! verdicts and pole slips, max δ and δ on the 1-ms rows within 0.01° (issue 17 item 4;
//! measured: 1.1e-4° at worst, 4 287 events all at the same instants).
//! And on the same dense output, the event-driven relay against evaluating every instant:
//! identical event logs (item 2). Counts are printed
//! (`cargo test -p gfmswing-study --test adaptive_accuracy -- --nocapture`).

use std::path::{Path, PathBuf};

use gfmswing_relay::{ClockedRelay, Evaluation, SchemeKind};
use gfmswing_sim::{run_phasor_adaptive, AdaptiveOptions, EarlyExit};
use gfmswing_study::run::{run, RelayFeed};
use gfmswing_study::scenario::Scenario;

const SCHEMES: [SchemeKind; 4] = [
    SchemeKind::ThreeStep,
    SchemeKind::Concentric,
    SchemeKind::Continuous,
    SchemeKind::Scv,
];

fn paper_cases() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/paper");
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    v
}

fn load(f: &Path, pairs: &[(&str, &str)]) -> Scenario {
    let sets: Vec<(String, String)> = pairs
        .iter()
        .map(|(a, b)| (a.to_string(), b.to_string()))
        .collect();
    let mut sc = Scenario::load(f, &sets).unwrap();
    sc.set_schemes(&SCHEMES);
    sc
}

#[test]
fn dopri5_with_the_event_driven_relay_matches_a_fine_rk4_reference_on_every_paper_case() {
    let mut table = Vec::new();
    let mut bad: Vec<String> = Vec::new();
    let mut worst = 0.0_f64;
    let mut total_events = 0usize;
    for f in paper_cases() {
        let name = f.file_stem().unwrap().to_string_lossy().into_owned();
        let ad = load(&f, &[("fidelity", "phasor")]);
        let fine = load(
            &f,
            &[
                ("fidelity", "phasor"),
                ("solver.method", "rk4"),
                ("solver.step_s", "5e-5"),
            ],
        );
        let (ra, rf) = (run(&ad).unwrap(), run(&fine).unwrap());
        // δ on the 1-ms rows (both have both rows of every event instant, in order).
        let reference: Vec<f64> = rf
            .trace
            .decimated_rows(1e-3)
            .into_iter()
            .map(|k| rf.trace.delta[k])
            .collect();
        assert_eq!(reference.len(), ra.trace.len(), "{name}: rows");
        let case_worst = ra
            .trace
            .delta
            .iter()
            .zip(&reference)
            .map(|(d, r)| (d - r).to_degrees().abs())
            .fold(0.0_f64, f64::max);
        worst = worst.max(case_worst);
        if case_worst >= 0.01 {
            bad.push(format!("{name}: δ on the rows differs by {case_worst}°"));
        }
        if ra.analysis.pole_slips != rf.analysis.pole_slips {
            bad.push(format!(
                "{name}: slips {} vs {}",
                ra.analysis.pole_slips, rf.analysis.pole_slips
            ));
        }
        if (ra.analysis.max_delta_deg - rf.analysis.max_delta_deg).abs() >= 0.01 {
            bad.push(format!(
                "{name}: max δ {} vs {}",
                ra.analysis.max_delta_deg, rf.analysis.max_delta_deg
            ));
        }
        let mut events = 0;
        for (a, r) in ra.schemes.iter().zip(&rf.schemes) {
            assert_eq!(a.scheme, r.scheme);
            events += a.relay.events.len();
            if a.verdict != r.verdict {
                bad.push(format!(
                    "{name} {}: verdict {} vs {}",
                    a.scheme.name(),
                    a.verdict.as_str(),
                    r.verdict.as_str()
                ));
            }
            // The same events in the same order at the same instants.
            if a.relay.events != r.relay.events {
                bad.push(format!(
                    "{name} {}: event logs differ\n  dopri5 {:?}\n  rk4    {:?}",
                    a.scheme.name(),
                    a.relay.events,
                    r.relay.events
                ));
            }
            total_events += a.relay.events.len();
        }
        table.push(format!(
            "{name}: |Δδ| {case_worst:.1e}°, max δ {:.4}° / {:.4}°, slips {} / {}, {events} relay events, verdicts {}",
            ra.analysis.max_delta_deg,
            rf.analysis.max_delta_deg,
            ra.analysis.pole_slips,
            rf.analysis.pole_slips,
            ra.schemes
                .iter()
                .map(|s| s.verdict.as_str())
                .collect::<Vec<_>>()
                .join(",")
        ));
    }
    println!("{}", table.join("\n"));
    println!("worst |Δδ| on the rows: {worst:.2e}°");
    println!("relay events compared: {total_events}");
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

#[test]
fn the_event_driven_relay_equals_evaluating_every_instant_on_every_paper_case() {
    let (mut evaluated, mut instants) = (0u64, 0u64);
    let (mut rate_evaluated, mut rate_instants, mut replayed) = (0u64, 0u64, 0u64);
    for f in paper_cases() {
        let name = f.file_stem().unwrap().to_string_lossy().into_owned();
        let sc = load(&f, &[("fidelity", "phasor")]);
        let tol = gfmswing_study::run::tolerances(&sc);
        let dt = sc.relay.processing_interval_s;
        let (driven, mut every): (Vec<ClockedRelay>, Vec<ClockedRelay>) = SCHEMES
            .iter()
            .map(|&k| {
                let s = sc.relay.with_scheme(k);
                (
                    ClockedRelay::new(&s, dt, Evaluation::EventDriven),
                    ClockedRelay::new(&s, dt, Evaluation::EveryInstant),
                )
            })
            .unzip();
        // The event-driven relays as a run feeds them (the steps kept for a rate scheme's
        // replay); the reference on each step alone (it never looks back).
        let mut feed = RelayFeed::new(driven, dt);
        let opts = AdaptiveOptions {
            tol,
            rows_s: None,
            settle: sc.settle,
            exit: EarlyExit::default(),
            max_steps: gfmswing_sim::adaptive::MAX_STEPS,
        };
        run_phasor_adaptive(&sc.system, &sc.events, &sc.solver, &opts, &mut |v| {
            feed.push(v);
            for b in &mut every {
                b.advance(v.t1, v.is_last, &mut |t| v.phasors(t));
            }
            true
        })
        .unwrap();
        for ((a, b), k) in feed.finish().into_iter().zip(every).zip(SCHEMES) {
            let (sa, sb) = (a.stats(), b.stats());
            assert_eq!(sa.evaluated + sa.skipped, sb.evaluated, "{name}: instants");
            if matches!(k, SchemeKind::ThreeStep | SchemeKind::Concentric) {
                evaluated += sa.evaluated;
                instants += sb.evaluated;
            } else {
                rate_evaluated += sa.evaluated;
                rate_instants += sb.evaluated;
                replayed += sa.replayed;
            }
            let (ea, eb) = (a.finish(), b.finish());
            assert_eq!(ea.events, eb.events, "{name} {}", k.name());
        }
    }
    println!(
        "event-driven relay (three_step, concentric): {evaluated} of {instants} instants evaluated"
    );
    // The point of it: nearly every instant is skipped — an instant is evaluated only where
    // the measurement leaves the ball around its reference in which no membership changes,
    // or a timer runs out (2.3 % on the paper cases; 27 % before single instants were
    // tested and the reference rebased, docs/relay.md §5.1).
    assert!(evaluated * 20 < instants, "{evaluated} of {instants}");
    println!(
        "rate schemes (continuous, scv): {rate_evaluated} of {rate_instants} instants evaluated, {replayed} samples replayed"
    );
    assert!(
        rate_evaluated * 2 < rate_instants,
        "{rate_evaluated} of {rate_instants}"
    );
}

/// Issue 17 item 4 on a representative subset of the report's six sweeps (every 60th of
/// the 1 908 points, 32 points over H × D_p and Z_l × Z_g for the three strategies): the
/// adaptive engine's verdict, ground truth and pole slips equal those of RK4 at 0.05 ms with
/// the same relay clock, max δ within 0.01° where no slip, the first trip at the same
/// instant or one processing instant apart. (The whole table: docs/sweeps.md.)
#[test]
fn report_sweep_points_match_the_fine_reference() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../sweeps");
    let mut bad = Vec::new();
    let mut n = 0;
    let mut k = 0usize;
    for name in [
        "case-a-h-dp-none",
        "case-a-h-dp-variable",
        "case-a-h-dp-adaptive",
        "case-d-zl-zg-none",
        "case-d-zl-zg-variable",
        "case-d-zl-zg-adaptive",
    ] {
        let sw = gfmswing_study::sweep::Sweep::load(&dir.join(format!("{name}.toml"))).unwrap();
        let fine_sw = gfmswing_study::sweep::Sweep::load_with(
            &dir.join(format!("{name}.toml")),
            &[
                ("solver.method".into(), "rk4".into()),
                ("solver.step_s".into(), "5e-5".into()),
            ],
        )
        .unwrap();
        for i in 0..sw.len() {
            k += 1;
            if !k.is_multiple_of(60) {
                continue;
            }
            let at = format!("{name} point {i}");
            let (a, r) = match (
                run(&sw.scenario_at(i).unwrap()),
                run(&fine_sw.scenario_at(i).unwrap()),
            ) {
                (Ok(a), Ok(r)) => (a, r),
                // Both refuse the point (e.g. no equilibrium): the same error row.
                (Err(x), Err(y)) if x.to_string() == y.to_string() => continue,
                (x, y) => {
                    bad.push(format!("{at}: {:?} vs {:?}", x.err(), y.err()));
                    continue;
                }
            };
            n += 1;
            if (a.verdict, a.truth, a.analysis.pole_slips)
                != (r.verdict, r.truth, r.analysis.pole_slips)
            {
                bad.push(format!(
                    "{at}: {:?}/{:?}/{} vs {:?}/{:?}/{}",
                    a.verdict,
                    a.truth,
                    a.analysis.pole_slips,
                    r.verdict,
                    r.truth,
                    r.analysis.pole_slips
                ));
            }
            if a.analysis.pole_slips == 0
                && (a.analysis.max_delta_deg - r.analysis.max_delta_deg).abs() >= 0.01
            {
                bad.push(format!(
                    "{at}: max δ {} vs {}",
                    a.analysis.max_delta_deg, r.analysis.max_delta_deg
                ));
            }
            let dt = sw.scenario_at(i).unwrap().relay.processing_interval_s;
            // The first slip where δ passes 180° + k·360° (the reference's: the first 0.05-ms
            // row beyond it), not at the end of the adaptive step that crossed it.
            match (a.analysis.first_slip_s, r.analysis.first_slip_s) {
                (None, None) => {}
                (Some(x), Some(y)) if (x - y).abs() <= 2e-4 => {}
                (x, y) => bad.push(format!("{at}: first slip {x:?} vs {y:?}")),
            }
            match (a.relay.first_trip_s, r.relay.first_trip_s) {
                (None, None) => {}
                (Some(x), Some(y)) if (x - y).abs() <= dt * (1.0 + 1e-6) => {}
                (x, y) => bad.push(format!("{at}: first trip {x:?} vs {y:?}")),
            }
            // The largest current where it is, at δ's extrema and crossings, not at the
            // step ends only.
            if (a.analysis.max_i_pu - r.analysis.max_i_pu).abs() > 1e-6 {
                bad.push(format!(
                    "{at}: max |I| {} vs {}",
                    a.analysis.max_i_pu, r.analysis.max_i_pu
                ));
            }
        }
    }
    assert!(n >= 24, "{n} points");
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

/// The schemes judged together share each instant's measurement (`run::run_with`): every
/// scheme's outcome (events, flags, verdict) is the one it has run alone, on every paper
/// case.
#[test]
fn schemes_judged_together_see_what_each_sees_alone() {
    let mut compared = 0;
    for f in paper_cases() {
        let together = run(&load(&f, &[])).unwrap();
        assert_eq!(together.schemes.len(), SCHEMES.len());
        for k in SCHEMES {
            let mut sc = load(&f, &[]);
            sc.set_schemes(&[k]);
            let alone = run(&sc).unwrap();
            let t = together.schemes.iter().find(|r| r.scheme == k).unwrap();
            assert_eq!(t.relay, alone.relay, "{}: {}", f.display(), k.name());
            assert_eq!(t.verdict, alone.verdict, "{}: {}", f.display(), k.name());
            compared += t.relay.events.len();
        }
    }
    assert!(compared > 100, "{compared} events compared");
}
