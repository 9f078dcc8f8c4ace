//! gfmswing-sim: time-domain engines. A `System` holds parameters, an engine steps it, a
//! [`Trace`] records it; nothing steps itself.
//!
//! The phasor (quasi-static) engine integrates the swing states with classical RK4 on a fixed
//! grid `t_k = k·h`, with every event time inserted as an extra grid point so switching
//! happens exactly between steps (docs/equations.md §8).

pub mod adaptive;
pub mod analysis;
pub mod emt;
pub mod integrate;
pub mod phasor;
pub mod stability;
pub mod trace;

pub use analysis::{analyse, Analysis, SettleCriteria};
pub use emt::{run_emt, run_emt_until, EmtSolver};
pub use integrate::rk4_step;
pub use phasor::{
    run_phasor, run_phasor_adaptive, AdaptiveOptions, AdaptiveRun, EarlyExit, Integration, Method,
    OwnedStep, Solver, StepView,
};
pub use stability::{emt_step_check, phasor_step_check, UnstableStep};
pub use trace::Trace;

/// Why a run could not produce a trace.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    #[error(
        "no stable pre-disturbance equilibrium: P0 = {p0_pu} pu exceeds what the network can carry"
    )]
    NoEquilibrium { p0_pu: f64 },
    #[error("the solution diverged at t = {t_s} s (state {state:?})")]
    Diverged { t_s: f64, state: Vec<f64> },
    /// A step broke an invariant that the exact solution cannot break (docs/equations.md
    /// §8.3): the fixed-step integration is unstable for these inputs. `partial` is the trace
    /// up to the last step that passed (its rows are valid); the run has no result.
    #[error(
        "the fixed-step integration became unstable at t = {t_s} s: {what} (docs/equations.md §8.3); the trace up to t = {t_last_s} s is kept"
    )]
    Unstable {
        t_s: f64,
        what: String,
        t_last_s: f64,
        partial: Box<Trace>,
    },
    /// The adaptive integration would take more than its budget of steps
    /// ([`adaptive::MAX_STEPS`]): a mode far faster than the run holds every step near the
    /// integrator's stability limit (the model is stiff at these inputs). Stopped when the
    /// pace so far (checked at 1 024, 2 048, 4 096, … steps) projects past the budget, or
    /// at the budget; no result.
    #[error(
        "the adaptive integration took {steps} steps by t = {t_s} s (the last ones {h_s:.3e} s long): at that pace the run needs ≈ {needed:.2e} steps, more than the {budget} it may take; stopped: a mode of the model is far faster than the run (stiff at these inputs: a very small inertia, droop constant or filter time constant); no result"
    )]
    TooManySteps {
        t_s: f64,
        steps: usize,
        h_s: f64,
        needed: f64,
        budget: usize,
    },
    /// The adaptive step size fell below `1e-12·(1 + |t|)` s (`adaptive::Stats::underflow`):
    /// no step controls the error there; no result.
    #[error(
        "the adaptive integration stopped at t = {t_s} s: its step fell below 1e-12·(1 + t) s, where no step controls the error (rates not finite, or a discontinuity the error control cannot pass); no result"
    )]
    StepUnderflow { t_s: f64 },
    #[error("not supported: {what}")]
    Unsupported { what: &'static str },
    #[error("solver setting {field} = {value} is invalid: {why}")]
    BadSolver {
        field: &'static str,
        value: f64,
        why: &'static str,
    },
}
