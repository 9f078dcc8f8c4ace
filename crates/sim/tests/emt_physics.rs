//! The EMT (averaged dq) engine against the phasor engine and the closed forms.

use gfmswing_model::emt::EmtParams;
use gfmswing_model::{Event, FaultSite, System};
use gfmswing_params::Resolved;
use gfmswing_sim::{run_emt, run_phasor, EmtSolver, Solver, Trace};

fn system(text: &str) -> System {
    let r = Resolved::from_toml(&gfmswing_model::system::schema(), "t.toml", text).unwrap();
    System::from_resolved(&r).unwrap()
}

const EMT: EmtSolver = EmtSolver {
    step_s: 1e-4,
    t_end_s: 10.0,
    record_every: 10,
};

fn emt(sys: &System, ev: &[Event], t_end: f64) -> Trace {
    run_emt(
        sys,
        &EmtParams::default(),
        ev,
        &EmtSolver {
            t_end_s: t_end,
            ..EMT
        },
    )
    .unwrap()
}

/// 10 s without an event: the EMT model starts in its exact steady state (no start-up
/// transient above 1e-4 pu on δ, ω, P, the currents or the bus-B voltage).
#[test]
fn no_startup_transient() {
    for text in [
        "limiter.kind = 'none'",
        "limiter.kind = 'variable'",
        "limiter.kind = 'adaptive'",
        "limiter.kind = 'sat_circular'",
        "limiter.kind = 'sat_d'",
        "limiter.kind = 'sat_q'",
        "limiter.kind = 'hybrid'",
        "limiter.kind = 'hybrid'\nlimiter.hybrid.i_sat_pu = 1.05",
        "source.kind = 'sg'",
        "controls.p0_pu = 0.9\nlimiter.kind = 'adaptive'",
    ] {
        let tr = emt(&system(text), &[], 10.0);
        let dev = (0..tr.len())
            .map(|k| {
                [
                    (tr.delta[k] - tr.delta[0]).abs(),
                    tr.dw[k].abs(),
                    (tr.p[k] - tr.p[0]).abs(),
                    (tr.i[k] - tr.i[0]).norm(),
                    (tr.v_b[k] - tr.v_b[0]).norm(),
                ]
                .into_iter()
                .fold(0.0, f64::max)
            })
            .fold(0.0, f64::max);
        assert!(dev < 1e-4, "{text}: largest deviation {dev}");
    }
}

/// A slow swing without limiter: EMT and phasor δ(t) agree within 1°.
#[test]
fn emt_matches_phasor_in_a_slow_swing() {
    let sys = system("limiter.kind = 'none'");
    let ev = [Event::PhaseJump {
        t_s: 0.5,
        jump_rad: -0.5,
    }];
    let e = emt(&sys, &ev, 6.0);
    let p = run_phasor(
        &sys,
        &ev,
        &Solver {
            step_s: 1e-3,
            t_end_s: 6.0,
        },
    )
    .unwrap();
    let mut worst: f64 = 0.0;
    for (k, t) in e.t.iter().enumerate() {
        if *t == 0.5 {
            continue; // the pre/post-jump pair
        }
        if let Some(j) = p.t.iter().rposition(|x| x == t) {
            worst = worst.max((e.delta[k] - p.delta[j]).abs().to_degrees());
        }
    }
    assert!(worst < 1.0, "largest δ difference {worst}°");
    let swing = p.delta.iter().fold(0.0_f64, |m, d| m.max(*d)) - p.delta[0];
    assert!(swing.to_degrees() > 20.0, "a real swing was exercised");
}

/// A bolted fault at the PCC under variable VI: the inverter current settles at I_max
/// (eq. 8–9). The capacitor is shorted, so what remains after 1 s is the current PI's
/// integral transient (k_pc/k_ic = 89 ms, ≈ e^{−11}): 1e-4 relative, as for the saturations
/// in emt_saturation.rs (measured 2.5e-8).
#[test]
fn bolted_pcc_fault_held_at_i_max_by_variable_vi() {
    let sys = system("limiter.kind = 'variable'");
    let ev = [Event::Fault {
        t_s: 0.5,
        duration_s: 1.0,
        site: FaultSite::Pcc,
        r_f_pu: 0.0,
    }];
    let tr = emt(&sys, &ev, 1.49);
    let i_end = tr.i.last().unwrap().norm();
    assert!(
        (i_end - 1.2).abs() < 1e-4 * 1.2,
        "current at the end of the fault {i_end}"
    );
    // The phasor model holds it exactly.
    let p = run_phasor(
        &sys,
        &ev,
        &Solver {
            step_s: 1e-3,
            t_end_s: 1.49,
        },
    )
    .unwrap();
    assert!((p.i.last().unwrap().norm() - 1.2).abs() < 1e-9);
}
