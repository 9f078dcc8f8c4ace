//! The per-step δ invariant (docs/equations.md §8.3): inputs inside the declared ranges for
//! which fixed-step RK4 is unstable must end with `SimError::Unstable`, never with a trace.
//! These systems are built directly (the scenario's RK4 step bound in `gfmswing-study`
//! refuses them earlier), so only the engine's own check stands between them and a result.

use gfmswing_model::emt::EmtParams;
use gfmswing_model::{Event, System};
use gfmswing_params::Resolved;
use gfmswing_sim::{run_emt, run_phasor, EmtSolver, SimError, Solver};

fn system(text: &str) -> System {
    let r = Resolved::from_toml(&gfmswing_model::system::schema(), "test.toml", text).unwrap();
    System::from_resolved(&r).unwrap()
}

/// Case A's phase jump at 1 s (the disturbance comes after the instability).
fn case_a_jump() -> [Event; 1] {
    [Event::PhaseJump {
        t_s: 1.0,
        jump_rad: -1.59,
    }]
}

fn assert_unstable_early(r: Result<gfmswing_sim::Trace, SimError>, label: &str) {
    match r {
        Err(SimError::Unstable {
            t_s,
            t_last_s,
            partial,
            what,
        }) => {
            assert!(t_s < 0.1, "{label}: detected at {t_s} s");
            assert!(t_last_s < t_s, "{label}");
            assert_eq!(partial.t.last().copied(), Some(t_last_s), "{label}");
            assert!(what.contains("Δω_max"), "{label}: {what}");
        }
        other => panic!(
            "{label}: expected SimError::Unstable, got {:?}",
            other.map(|t| t.len())
        ),
    }
}

#[test]
fn tiny_inertia_is_caught_by_the_phasor_engine() {
    let sys = system("[controls]\nh_s = 0.0001\n");
    let sol = Solver {
        step_s: 0.001,
        t_end_s: 12.0,
    };
    assert_unstable_early(run_phasor(&sys, &case_a_jump(), &sol), "H = 1e-4");
}

#[test]
fn tiny_droop_is_caught_by_the_phasor_engine() {
    let sys = system("[controls]\nd_p = 1e-6\n");
    let sol = Solver {
        step_s: 0.001,
        t_end_s: 12.0,
    };
    assert_unstable_early(run_phasor(&sys, &case_a_jump(), &sol), "D_p = 1e-6");
}

#[test]
fn tiny_inertia_is_caught_by_the_emt_engine() {
    // h·λ = 1e-4 s · 1/(2·1e-6·0.05) s⁻¹ = 1000: far outside RK4's region.
    let sys = system("[controls]\nh_s = 0.000001\n");
    let sol = EmtSolver {
        step_s: 1e-4,
        t_end_s: 0.5,
        record_every: 10,
    };
    let r = run_emt(&sys, &EmtParams::default(), &case_a_jump(), &sol);
    assert_unstable_early(r, "EMT H = 1e-6");
}

/// The check reads the states only: a stable run is unchanged (Case A, no limiter).
#[test]
fn case_a_passes_the_check() {
    let sys = system("");
    let sol = Solver {
        step_s: 0.001,
        t_end_s: 12.0,
    };
    run_phasor(&sys, &case_a_jump(), &sol).unwrap();
}
