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

/// The adaptive engine's options for a lean run (no rows, no early exit, the study's step
/// budget) at `rtol`, `atol` and longest step `h_max`.
fn lean_options(rtol: f64, atol: f64, h_max: f64) -> gfmswing_sim::AdaptiveOptions {
    gfmswing_sim::AdaptiveOptions {
        tol: gfmswing_sim::adaptive::Tolerances {
            rtol,
            atol,
            h_max,
            h_held_max: 0.016,
        },
        rows_s: None,
        settle: gfmswing_sim::SettleCriteria::default(),
        exit: gfmswing_sim::EarlyExit::default(),
        max_steps: gfmswing_sim::adaptive::MAX_STEPS,
    }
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

/// The step check of `gfmswing_sim::stability` is exact, not only sufficient: with
/// H = 0.0025 s (swing-loop fast root near −1/(2 H D_p) = −4000 s⁻¹) the largest stable step
/// it reports is where the engine's behaviour changes. A small phase jump at 0.1 s decays
/// to the equilibrium with 3 % less than that step, and grows to the Δω clamp (or ends with
/// `SimError::Unstable`) with 3 % more, although |Δω| stays inside its limit, so the per-step
/// invariant alone cannot tell.
#[test]
fn step_check_marks_where_the_engine_becomes_unstable() {
    let sys = system("[controls]\nh_s = 0.0025\n");
    let kick = [Event::PhaseJump {
        t_s: 0.1,
        jump_rad: 0.01,
    }];
    let u = gfmswing_sim::phasor_step_check(&sys, &kick, 1e-3).expect("1 ms is unstable");
    assert!(u.growth > 1.1, "{u:?}");
    let h_max = u.h_max.expect("a smaller step is stable");
    // The fast root of λ² + aλ + b, a = 4000 s⁻¹, is near −a: h_max near 2.785/a.
    assert!((h_max * 4000.0 / 2.785 - 1.0).abs() < 0.02, "{h_max}");
    assert!(gfmswing_sim::phasor_step_check(&sys, &kick, 0.97 * h_max).is_none());
    let late_dw = |h: f64| -> f64 {
        match run_phasor(
            &sys,
            &kick,
            &Solver {
                step_s: h,
                t_end_s: 1.5,
            },
        ) {
            Ok(tr) => {
                tr.t.iter()
                    .zip(&tr.dw)
                    .filter(|(t, _)| **t > 1.2)
                    .fold(0.0_f64, |m, (_, w)| m.max(w.abs()))
            }
            Err(SimError::Unstable { .. }) => f64::INFINITY,
            Err(e) => panic!("{e}"),
        }
    };
    let (below, above) = (late_dw(0.97 * h_max), late_dw(1.03 * h_max));
    assert!(below < 1e-7, "stable step: late |Δω| = {below}");
    assert!(above > 1e-3, "unstable step: late |Δω| = {above}");
}

/// The defaults (Table I, H = 7 s, D_p = 0.05) pass both engines' checks at their default
/// steps: phasor 1 ms; EMT 1/(50 Hz · 20 samples per cycle · 10 substeps) = 0.1 ms.
#[test]
fn defaults_pass_the_step_check() {
    let sys = system("");
    assert_eq!(
        gfmswing_sim::phasor_step_check(&sys, &case_a_jump(), 1e-3),
        None
    );
    assert_eq!(
        gfmswing_sim::emt_step_check(&sys, &EmtParams::default(), 1.0 / (50.0 * 20.0 * 10.0)),
        None
    );
}

/// The adaptive engine keeps its steps stable by error control, so a damped mode far faster
/// than the run holds every step near DOPRI5's stability limit (h·|λ| ≈ 3.3): with
/// H = 1e-6 s the APCL's fast root is near −1/(2·H·D_p) = −1e7 s⁻¹, steps of ≈ 3.3e-7 s,
/// 6e7 of them for 20 s (83 s of CPU). The run stops with `SimError::TooManySteps` at the
/// first checkpoint whose pace projects past its budget (1 024 steps), never runs for
/// hours; the steps it reports are at that limit. With a budget the run fits in, it
/// finishes.
#[test]
fn a_stiff_run_stops_when_its_pace_projects_past_its_budget() {
    use gfmswing_sim::{run_phasor_adaptive, AdaptiveOptions};
    let sys = system("[controls]\nh_s = 0.000001\n");
    let sol = Solver {
        step_s: 0.001,
        t_end_s: 20.0,
    };
    let opts = lean_options(1e-6, 1e-8, 0.05);
    let h_limit = 3.31 / 1e7;
    match run_phasor_adaptive(&sys, &case_a_jump(), &sol, &opts, &mut |_| true) {
        Err(SimError::TooManySteps {
            t_s,
            steps,
            h_s,
            needed,
            budget,
        }) => {
            assert_eq!((steps, budget), (1024, gfmswing_sim::adaptive::MAX_STEPS));
            assert!(t_s > 0.0 && t_s < 1e-3, "stopped at {t_s} s");
            assert!(
                h_s > 0.3 * h_limit && h_s < 1.2 * h_limit,
                "last step {h_s} s"
            );
            // 20 s at the limit: ≈ 6e7 steps.
            assert!(needed > 2e7 && needed < 2e8, "projected {needed}");
        }
        other => panic!("expected TooManySteps, got {:?}", other.map(|r| r.stats)),
    }
    // A 0.1-s run at the same pace, ≈ 3e5 steps, fits a budget of 10⁶ and finishes; the
    // hard cap stops it at a budget of 2 000 (its 1 024-step pace projects ≈ 3e5).
    let short = Solver {
        step_s: 0.001,
        t_end_s: 0.1,
    };
    let fits = AdaptiveOptions {
        max_steps: 1_000_000,
        ..opts
    };
    let r = run_phasor_adaptive(&sys, &[], &short, &fits, &mut |_| true).expect("fits");
    assert!(r.stats.accepted > 100_000, "{:?}", r.stats);
    let capped = AdaptiveOptions {
        max_steps: 2_000,
        ..opts
    };
    match run_phasor_adaptive(&sys, &[], &short, &capped, &mut |_| true) {
        Err(SimError::TooManySteps { steps, .. }) => assert_eq!(steps, 1024),
        other => panic!("expected TooManySteps, got {:?}", other.map(|r| r.stats)),
    }
}

/// An integration whose step underflows (no step meets a zero tolerance: every try is
/// rejected, the step shrinks by 5× a try) ends with `SimError::StepUnderflow` at the
/// instant it stopped, never with the last accepted state reported as the state at the end
/// of the run (before, the engine took it for the end state and gave a result).
#[test]
fn an_underflowing_step_ends_the_run_with_an_error() {
    use gfmswing_sim::run_phasor_adaptive;
    let sys = system("[limiter]\nkind = 'adaptive'\n");
    let sol = Solver {
        step_s: 0.001,
        t_end_s: 20.0,
    };
    let opts = lean_options(0.0, 0.0, 1.0);
    match run_phasor_adaptive(&sys, &case_a_jump(), &sol, &opts, &mut |_| true) {
        Err(e @ SimError::StepUnderflow { t_s }) => {
            assert!((0.0..20.0).contains(&t_s), "stopped at {t_s} s");
            assert!(e.to_string().contains("no result"), "{e}");
        }
        other => panic!("expected StepUnderflow, got {:?}", other.map(|r| r.stats)),
    }
}
