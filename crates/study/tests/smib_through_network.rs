//! Issue 18 item 6: every paper case run through the network path (`netsim::smib`: the SMIB
//! as a four-bus network) gives the SMIB engine's δ(t): the same pole slips, the same
//! stability, δ within the integration tolerance at every 1-ms row, and within 1e-9
//! (relative to max(1, |δ|)) of each other when both are integrated at rtol 1e-12.

use std::path::Path;

use gfmswing_netsim::smib::smib_network;
use gfmswing_netsim::{Plant, RunOptions};
use gfmswing_network::powerflow;
use gfmswing_sim::adaptive::Tolerances;
use gfmswing_sim::{run_phasor_adaptive, AdaptiveOptions, EarlyExit};
use gfmswing_study::run::tolerances;
use gfmswing_study::scenario::Scenario;

/// Pole slips: crossings of 180° + k·360° by δ.
fn slips(delta: &[f64]) -> i64 {
    let k = |d: f64| ((d.to_degrees() - 180.0) / 360.0).floor() as i64;
    delta.windows(2).map(|w| (k(w[1]) - k(w[0])).abs()).sum()
}

/// `(max |Δδ|/max(1, |δ|), slips SMIB, slips network, network stable)`.
fn compare(sc: &Scenario, tol: Tolerances) -> (f64, i64, i64, bool) {
    let opts = AdaptiveOptions {
        tol,
        rows_s: Some(0.001),
        settle: sc.settle,
        exit: EarlyExit::default(),
        max_steps: gfmswing_sim::adaptive::MAX_STEPS,
    };
    let smib =
        run_phasor_adaptive(&sc.system, &sc.events, &sc.solver, &opts, &mut |_| true).unwrap();
    let (net, dev, ev) = smib_network(&sc.system, &sc.events);
    let pf = powerflow::solve(&net, &powerflow::Options::default()).unwrap();
    let plant = Plant::new(&net, &pf, &dev, sc.system.f_nominal_hz).unwrap();
    let run = plant
        .run(
            &ev,
            &RunOptions {
                t_end_s: sc.solver.t_end_s,
                tol,
                rows_s: 0.001,
                h_first_s: sc.solver.step_s,
            },
        )
        .unwrap();
    let nd = run.trace.devices.len();
    let rel: Vec<f64> = (0..run.trace.t.len())
        .map(|k| run.trace.delta_rad[k * nd] - run.trace.delta_rad[k * nd + 1])
        .collect();
    assert_eq!(rel.len(), smib.trace.delta.len(), "{}", sc.name);
    let worst = rel
        .iter()
        .zip(&smib.trace.delta)
        .map(|(a, b)| (a - b).abs() / b.abs().max(1.0))
        .fold(0.0, f64::max);
    (
        worst,
        slips(&smib.trace.delta),
        slips(&rel),
        run.stability.lost_at_s[0].is_none(),
    )
}

#[test]
fn every_paper_case_gives_the_smib_result_through_the_network_path() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/paper");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 16);
    for f in files {
        let sc = Scenario::load(&f, &[]).unwrap();
        let t0 = tolerances(&sc);
        let (worst, sm, sn, lost) = compare(&sc, t0);
        println!(
            "{:<20} pole slips {sm} / {sn}, max |Δδ|/max(1,|δ|) = {worst:.2e} (rtol {:e})",
            sc.name, t0.rtol
        );
        assert_eq!(sn, sm, "{}: pole slips", sc.name);
        assert_eq!(lost, sm == 0, "{}: stability", sc.name);
        // The gap is the integrators' error on two floating-point paths: it shrinks with the
        // tolerance (a model difference would not).
        let tight = Tolerances {
            rtol: t0.rtol * 1e-2,
            atol: t0.atol * 1e-2,
            ..t0
        };
        let (w2, ..) = compare(&sc, tight);
        println!("{:<20} at rtol {:e}: {w2:.2e}", "", tight.rtol);
        // (A gap already far below the tolerance is rounding and other located events.)
        assert!(
            worst < t0.rtol / 10.0 || w2 < worst / 10.0,
            "{}: {worst:e} → {w2:e}",
            sc.name
        );
        assert!(worst < 1e-6, "{}: {worst:e}", sc.name);
        // Integrated tightly, both paths give one trajectory to 1e-9 (issue 18 item 6).
        let fine = Tolerances {
            rtol: 1e-12,
            atol: 1e-12,
            ..t0
        };
        let (w3, s3m, s3n, _) = compare(&sc, fine);
        println!("{:<20} at rtol 1e-12: {w3:.2e}", "");
        assert_eq!(
            (s3m, s3n),
            (sm, sm),
            "{}: pole slips at rtol 1e-12",
            sc.name
        );
        assert!(w3 <= 1e-9, "{}: {w3:e} at rtol 1e-12", sc.name);
    }
}
