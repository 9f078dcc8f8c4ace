//! The paper's SMIB is one network (issue 18 item 6): the same system through the network
//! engine gives the SMIB engine's trajectory.

use gfmswing_model::events::{Event, FaultSite};
use gfmswing_model::limiter::LimiterKind;
use gfmswing_model::system::{LimiterSettings, System};
use gfmswing_netsim::smib::smib_network;
use gfmswing_netsim::{Plant, RunOptions};
use gfmswing_network::powerflow;
use gfmswing_sim::adaptive::Tolerances;
use gfmswing_sim::{run_phasor_adaptive, AdaptiveOptions, EarlyExit, SettleCriteria, Solver};

fn tol(rtol: f64) -> Tolerances {
    Tolerances {
        rtol,
        atol: rtol * 1e-2,
        h_max: 1.0,
        h_held_max: 0.016,
    }
}

fn system(kind: LimiterKind) -> System {
    let s = System::table_one();
    let lim = LimiterSettings::table_one().build(kind, s.network.z_sigma(), s.e_ref_pu);
    s.with_limiter(lim)
}

/// Largest |δ_SMIB − (δ_GFM − θ_grid)| / max(1, |δ|) over the rows both engines write at
/// 1 ms.
fn worst_difference(sys: &System, events: &[Event], t_end: f64, rtol: f64) -> (f64, usize) {
    let solver = Solver {
        step_s: 0.001,
        t_end_s: t_end,
    };
    let opts = AdaptiveOptions {
        tol: tol(rtol),
        rows_s: Some(0.001),
        settle: SettleCriteria::default(),
        exit: EarlyExit::default(),
        max_steps: gfmswing_sim::adaptive::MAX_STEPS,
    };
    let smib = run_phasor_adaptive(sys, events, &solver, &opts, &mut |_| true).expect("smib");
    let (net, dev, nev) = smib_network(sys, events);
    let pf = powerflow::solve(&net, &powerflow::Options::default()).expect("power flow");
    let plant = Plant::new(&net, &pf, &dev, sys.f_nominal_hz).expect("plant");
    let run = plant
        .run(
            &nev,
            &RunOptions {
                t_end_s: t_end,
                tol: tol(rtol),
                rows_s: 0.001,
                h_first_s: 0.001,
            },
        )
        .expect("network run");
    let nd = run.trace.devices.len();
    let mut worst = 0.0_f64;
    let mut compared = 0;
    // Both traces have rows at k ms and two at each event instant; pair them by order.
    assert_eq!(smib.trace.t.len(), run.trace.t.len(), "row counts");
    for (r, &t) in run.trace.t.iter().enumerate() {
        assert!(
            (smib.trace.t[r] - t).abs() < 1e-12,
            "row {r}: {} vs {t}",
            smib.trace.t[r]
        );
        let rel = run.trace.delta_rad[r * nd] - run.trace.delta_rad[r * nd + 1];
        // Error control is relative to |δ| (which grows over pole slips).
        worst = worst.max((smib.trace.delta[r] - rel).abs() / smib.trace.delta[r].abs().max(1.0));
        compared += 1;
    }
    (worst, compared)
}

#[test]
fn a_phase_jump_gives_the_smib_trajectory_under_every_limiter() {
    let ev = [Event::PhaseJump {
        t_s: 1.0,
        jump_rad: -1.59,
    }];
    for kind in LimiterKind::ALL {
        // The two engines integrate the same equations along different floating-point
        // paths: the gap is the integrators' error and shrinks with the tolerance (~rtol;
        // up to 5·rtol where the limiter's kink is not located: sat_q, docs/equations.md
        // §8.5), while a model difference would not shrink.
        for rtol in [1e-8, 1e-10] {
            let (w, n) = worst_difference(&system(kind), &ev, 6.0, rtol);
            println!("{kind:?} rtol {rtol:e}: max |Δδ| = {w:.3e} rad over {n} rows");
            assert!(w < 10.0 * rtol, "{kind:?} at rtol {rtol:e}: {w:e} rad");
        }
    }
}

#[test]
fn a_line_fault_gives_the_smib_trajectory() {
    let ev = [Event::Fault {
        t_s: 0.5,
        duration_s: 0.15,
        site: FaultSite::Line { m: 0.3 },
        r_f_pu: 0.01,
    }];
    for kind in [
        LimiterKind::None,
        LimiterKind::Variable,
        LimiterKind::Adaptive,
    ] {
        let (w, n) = worst_difference(&system(kind), &ev, 4.0, 1e-8);
        println!("{kind:?}: max |Δδ| = {w:.3e} rad over {n} rows");
        assert!(w < 2e-8, "{kind:?}: {w:e} rad");
    }
}

#[test]
fn the_classical_machine_gives_the_smib_trajectory() {
    use gfmswing_model::apcl::ClassicalSg;
    use gfmswing_model::system::Source;
    let mut sys = System::table_one();
    sys.source = Source::Sg(ClassicalSg {
        h_s: 5.0,
        d_pu: 2.0,
        pm_pu: sys.apcl.p0_pu,
        x_d_prime_pu: 0.25,
    });
    let ev = [Event::Fault {
        t_s: 0.5,
        duration_s: 0.12,
        site: FaultSite::Line { m: 0.5 },
        r_f_pu: 0.0,
    }];
    let (w, n) = worst_difference(&sys, &ev, 5.0, 1e-8);
    println!("SG: max |Δδ| = {w:.3e} rad over {n} rows");
    assert!(w < 2e-8, "SG: {w:e} rad");
}
