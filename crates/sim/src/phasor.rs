//! The quasi-static (phasor) engine (docs/equations.md §8).
//!
//! State `x = [δ, Δω, P_m, x_PI]`; the network is algebraic and solved exactly at every
//! stage (eq. 10, M3–M5). Conditions (fault, P0, V_g) are constant between event times.

use gfmswing_model::blocks::pi_clamped;
use gfmswing_model::{
    conditions_at, Conditions, CurrentLimiter, Event, Prepared, Source, SwingState, System,
};

use num_complex::Complex64;

use crate::adaptive::DenseStep;
use crate::integrate::rk4_located;
use crate::trace::Trace;
use crate::SimError;

/// Fixed-step solver settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Solver {
    pub step_s: f64,
    pub t_end_s: f64,
}

impl Default for Solver {
    fn default() -> Self {
        Solver {
            step_s: 0.001,
            t_end_s: 20.0,
        }
    }
}

gfmswing_params::declare! {
    Solver in "solver" {
        step_s: gfmswing_params::Kind::Float { min: 1e-6, max: 0.1, min_exclusive: false, max_exclusive: false },
            "s", "fixed integration step (event times are inserted exactly); must not amplify any mode of the model linearised at its equilibria — for the swing loop about step_s ≤ 2.785·2·H·D_p (the SG: 2.785·2·H/D), with a P filter also step_s ≤ 2.785·p_filter_s — else the run is refused naming the bound (docs/equations.md §8.3)";
        t_end_s: gfmswing_params::Kind::positive(1e5), "s", "end of the simulation; the time grid and trace, about (t_end_s/step)·(16 + 113/rows-per-step) bytes, must fit in GFMSWING_MAX_TRACE_MB (default 2048 MB), else the run is refused (docs/equations.md §8.4)";
    }
}

/// How the phasor engine integrates (`solver.method`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Classical RK4 on the fixed grid `k·step_s` (event times inserted), limits located.
    Rk4,
    /// Adaptive Dormand–Prince 5(4) with error control ([`crate::adaptive`]); the trace rows
    /// are the same grid, read off the dense output.
    Dopri5,
}

impl gfmswing_params::Choice for Method {
    const NAMES: &'static [&'static str] = &["rk4", "dopri5"];
    fn name(self) -> &'static str {
        match self {
            Method::Rk4 => "rk4",
            Method::Dopri5 => "dopri5",
        }
    }
    fn parse(s: &str) -> Option<Method> {
        [Method::Rk4, Method::Dopri5]
            .into_iter()
            .find(|m| gfmswing_params::Choice::name(*m) == s)
    }
}

/// The phasor engine's integration method and, for the adaptive one, its tolerances.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Integration {
    pub method: Method,
    pub rtol: f64,
    pub atol: f64,
    /// The longest adaptive step.
    pub h_max_s: f64,
}

impl Default for Integration {
    fn default() -> Self {
        Integration {
            method: Method::Dopri5,
            rtol: 1e-8,
            atol: 1e-10,
            h_max_s: 1.0,
        }
    }
}

gfmswing_params::declare! {
    Integration in "solver" {
        method: gfmswing_params::Kind::Choice(<Method as gfmswing_params::Choice>::NAMES), "-", "phasor engine: dopri5 (adaptive Dormand–Prince 5(4), error-controlled, limits and events located on its dense output; rows at outputs.trace_interval_s) or rk4 (fixed step_s, the cross-check; docs/equations.md §8.5)";
        rtol: gfmswing_params::Kind::Float { min: 1e-13, max: 1e-2, min_exclusive: false, max_exclusive: false }, "-", "dopri5: relative tolerance of the scaled RMS error per step";
        atol: gfmswing_params::Kind::Float { min: 1e-15, max: 1e-2, min_exclusive: false, max_exclusive: false }, "-", "dopri5: absolute tolerance (state units: rad, pu)";
        h_max_s: gfmswing_params::Kind::Float { min: 1e-5, max: 10.0, min_exclusive: false, max_exclusive: false }, "s", "dopri5: the longest step (a limit reached and left again within h_max_s/16 could be missed: each step's dense output is probed at 16 points)";
    }
}

/// The time grid: `k·h` for k = 0…, plus every event breakpoint inside (0, t_end), sorted.
pub fn time_grid(step: f64, t_end: f64, events: &[Event]) -> Vec<f64> {
    TimeGrid::new(step, t_end, events).collect()
}

/// [`time_grid`]'s points one at a time (an engine of fixed steps walks them without
/// holding a run's 10⁵–10⁶ of them): the multiples `k·h ≤ t_end` (and `t_end` itself when it
/// is not one of them) merged with the sorted breakpoints inside (0, t_end); points closer
/// than 1e-9 s are one, with a breakpoint's exact value.
pub struct TimeGrid<'a> {
    step: f64,
    /// The multiples are `k·step` for `k ≤ n`, then `tail` (`t_end`, if it is not one).
    n: usize,
    k: usize,
    tail: Option<f64>,
    breaks: Vec<f64>,
    b: usize,
    events: &'a [Event],
    /// The point read ahead: yielded once the next one is not within 1e-9 s of it.
    pending: Option<f64>,
}

impl<'a> TimeGrid<'a> {
    pub fn new(step: f64, t_end: f64, events: &'a [Event]) -> TimeGrid<'a> {
        let n = (t_end / step).floor() as usize;
        let last = n as f64 * step;
        let tail = (t_end - last > 1e-12 * t_end.max(1.0)).then_some(t_end);
        let breaks = breakpoints_inside(events, t_end);
        let mut g = TimeGrid {
            step,
            n,
            k: 0,
            tail,
            breaks,
            b: 0,
            events,
            pending: None,
        };
        g.pending = g.raw();
        g
    }

    /// The next point of the union, unmerged (the smaller of the next multiple and the next
    /// breakpoint).
    fn raw(&mut self) -> Option<f64> {
        let multiple = if self.k <= self.n {
            Some(self.k as f64 * self.step)
        } else {
            self.tail
        };
        let brk = self.breaks.get(self.b).copied();
        match (multiple, brk) {
            (Some(m), Some(b)) if b.total_cmp(&m).is_lt() => {
                self.b += 1;
                Some(b)
            }
            (Some(m), _) => {
                if self.k <= self.n {
                    self.k += 1;
                } else {
                    self.tail = None;
                }
                Some(m)
            }
            (None, Some(b)) => {
                self.b += 1;
                Some(b)
            }
            (None, None) => None,
        }
    }
}

impl Iterator for TimeGrid<'_> {
    type Item = f64;
    fn next(&mut self) -> Option<f64> {
        let mut last = self.pending?;
        loop {
            match self.raw() {
                Some(t) if (t - last).abs() < 1e-9 => {
                    if self.events.iter().any(|e| e.breakpoints().contains(&t)) {
                        last = t;
                    }
                }
                next => {
                    self.pending = next;
                    return Some(last);
                }
            }
        }
    }
}

/// Every event breakpoint inside (0, t_end), sorted (repeats kept).
fn breakpoints_inside(events: &[Event], t_end: f64) -> Vec<f64> {
    let mut b: Vec<f64> = events
        .iter()
        .flat_map(|e| e.breakpoints())
        .filter(|t| *t > 0.0 && *t < t_end)
        .collect();
    b.sort_by(f64::total_cmp);
    b
}

/// Bounds of the limited-integrator states: Δω in ±Δω_max (M7, GFM only) and the adaptive
/// PI integrator in [0, ΔV_max] (M6).
pub(crate) fn bounds(sys: &System) -> [(f64, f64); 4] {
    let free = (f64::NEG_INFINITY, f64::INFINITY);
    let dw = match sys.source {
        Source::Gfm { apcl, .. } => (-apcl.dw_max_pu, apcl.dw_max_pu),
        Source::Sg(_) => free,
    };
    let pi = match sys.active_limiter() {
        CurrentLimiter::AdaptiveVi { pi, .. } => (0.0, pi.dv_max),
        _ => free,
    };
    [free, dw, free, pi]
}

/// One RK4 step of the phasor model with the limited states' saturation located in time.
fn step_located(
    sys: &System,
    net: &Prepared,
    b: &[(f64, f64); 4],
    c: &Conditions,
    x0: &[f64; 4],
    h: f64,
) -> [f64; 4] {
    rk4_located(x0, h, b, &mut |s: &[f64; 4]| rates(sys, net, c, s))
}

/// Right-hand side of the phasor model at fixed conditions, the limited integrators (Δω,
/// the adaptive PI) clamped on their bounds (M6, M7): the fixed-step engine's.
#[inline]
pub(crate) fn rates(sys: &System, net: &Prepared, c: &Conditions, x: &[f64; 4]) -> [f64; 4] {
    rates_with(sys, net, c, x, true)
}

/// The right-hand side with (`limited`, the fixed-step engine's) or without the limited
/// integrators' clamps (the adaptive engine's: it holds a state on its bound itself and
/// reads a held state's distance from release off these rates).
#[inline]
fn rates_with(
    sys: &System,
    net: &Prepared,
    c: &Conditions,
    x: &[f64; 4],
    limited: bool,
) -> [f64; 4] {
    rates_and_current(sys, net, c, x, limited).0
}

/// [`rates_with`] and the current's magnitude `|I|` at `x`, from the same network solve.
#[inline]
fn rates_and_current(
    sys: &System,
    net: &Prepared,
    c: &Conditions,
    x: &[f64; 4],
    limited: bool,
) -> ([f64; 4], f64) {
    let (q, _, _) = net.solve(x[0], x[3]);
    let i_mag = gfmswing_model::limiter::mag(q.i);
    let p = q.p();
    let s = SwingState {
        delta: x[0],
        dw: x[1],
        p_meas: x[2],
    };
    let omega_n = sys.omega_n();
    let r = match sys.source {
        Source::Gfm { apcl, .. } if limited => apcl.rates(&s, p, c.p0_pu, omega_n, 0.0),
        Source::Gfm { apcl, .. } => apcl.rates_unlimited(&s, p, c.p0_pu, omega_n, 0.0),
        Source::Sg(sg) => sg.rates(&s, p, c.p0_pu, omega_n, 0.0),
    };
    let dx_pi = match sys.active_limiter() {
        CurrentLimiter::AdaptiveVi { i_max, pi, .. } if !limited => pi.ki * (i_mag - i_max),
        CurrentLimiter::AdaptiveVi { i_max, pi, .. } => {
            pi_clamped(x[3], i_mag - i_max, pi.kp, pi.ki, 0.0, pi.dv_max).1
        }
        _ => 0.0,
    };
    ([r.delta, r.dw, r.p_meas, dx_pi], i_mag)
}

fn record(
    tr: &mut Trace,
    sys: &System,
    net: &Prepared,
    c: &Conditions,
    t: f64,
    x: &[f64; 4],
    theta_g: f64,
) {
    let (q, v_b, i_line) = net.solve(x[0], x[3]);
    tr.t.push(t);
    tr.delta.push(x[0]);
    tr.dw.push(x[1]);
    tr.p.push(q.p());
    tr.i.push(q.i);
    tr.i_line.push(i_line);
    tr.v_b.push(v_b);
    tr.z_vi.push(q.z_vi);
    tr.dv.push(sys.active_limiter().delta_v(q.i.norm(), x[3]));
    tr.theta_g.push(theta_g);
    tr.faulted.push(c.fault.is_some());
}

/// Both engines' solver checks: a positive, finite step and end time.
pub(crate) fn check_step(step_s: f64, t_end_s: f64) -> Result<(), SimError> {
    for (field, value) in [("step_s", step_s), ("t_end_s", t_end_s)] {
        if !(value > 0.0 && value.is_finite()) {
            return Err(SimError::BadSolver {
                field,
                value,
                why: "must be a positive number",
            });
        }
    }
    Ok(())
}

/// Margin of the per-step δ invariant (docs/equations.md §8.3).
pub const DELTA_STEP_MARGIN: f64 = 2.0;

/// The largest |Δδ| (rad) one step of length `h` may make (docs/equations.md §8.3): the exact
/// solution keeps |ω − ω0| ≤ Δω_max (M7) and `dδ/dt = ω_n (Δω − Δω_g)` with the grid at
/// nominal frequency in both engines (Δω_g = 0), so `|Δδ| ≤ ω_n Δω_max h`; RK4's stage
/// states may lie outside the limit by about `h·|dΔω/dt|` inside a step, which a step that
/// resolves the ±Δω_max band at all keeps below Δω_max: hence the margin 2. Event jumps of δ
/// happen between steps and are not part of a step. `None` when Δω has no limit (the SG).
pub fn max_delta_step(sys: &System, h: f64) -> Option<f64> {
    match sys.source {
        Source::Gfm { apcl, .. } if apcl.dw_max_pu.is_finite() => {
            Some(DELTA_STEP_MARGIN * sys.omega_n() * apcl.dw_max_pu * h)
        }
        _ => None,
    }
}

/// The per-step δ invariant of both engines: reads the states, changes nothing. On a
/// violation the trace recorded so far is moved into the error.
pub(crate) fn check_delta_step(
    sys: &System,
    (t0, t1): (f64, f64),
    (d0, d1): (f64, f64),
    tr: &mut Trace,
) -> Result<(), SimError> {
    let Some(max) = max_delta_step(sys, t1 - t0) else {
        return Ok(());
    };
    if (d1 - d0).abs() <= max {
        return Ok(());
    }
    Err(match unstable_step(sys, (t0, t1), (d0, d1), max) {
        SimError::Unstable { t_s, what, .. } => SimError::Unstable {
            t_s,
            what,
            t_last_s: tr.t.last().copied().unwrap_or(t0),
            partial: Box::new(std::mem::take(tr)),
        },
        other => other,
    })
}

/// What both phasor engines start from: the exact pre-event equilibrium state, the output
/// grid, an empty trace with room for it, and the initial conditions.
struct Start {
    x: [f64; 4],
    grid: Vec<f64>,
    tr: Trace,
    c0: Conditions,
}

fn start(sys: &System, events: &[Event], solver: &Solver) -> Result<Start, SimError> {
    check_step(solver.step_s, solver.t_end_s)?;
    let c0 = sys.initial_conditions();
    let (d0, x0) = sys
        .equilibrium(&c0)
        .ok_or(SimError::NoEquilibrium { p0_pu: c0.p0_pu })?;
    let (q0, _) = sys.solve(d0, &c0, x0);
    let grid = time_grid(solver.step_s, solver.t_end_s, events);
    let mut tr = Trace {
        omega0: sys.apcl.omega0_pu,
        ..Trace::default()
    };
    let cap = grid.len() + 2 * events.len() + 1;
    tr.t.reserve(cap);
    tr.delta.reserve(cap);
    tr.dw.reserve(cap);
    tr.p.reserve(cap);
    tr.i.reserve(cap);
    tr.i_line.reserve(cap);
    tr.v_b.reserve(cap);
    tr.z_vi.reserve(cap);
    tr.dv.reserve(cap);
    tr.theta_g.reserve(cap);
    tr.faulted.reserve(cap);
    Ok(Start {
        x: [d0, 0.0, q0.p(), x0],
        grid,
        tr,
        c0,
    })
}

/// The δ jumps of the events that start at `t` (a grid phase jump moves δ and θ_g
/// oppositely), applied between steps.
fn apply_jumps(events: &[Event], t: f64, x: &mut [f64; 4], theta_g: &mut f64) {
    for e in events.iter().filter(|e| e.t_s() == t) {
        x[0] += e.delta_jump();
        *theta_g -= e.delta_jump();
    }
}

/// Run the phasor engine from the exact pre-event equilibrium.
///
/// At an event time two rows are recorded: the state reached by the step that ends there
/// (old conditions) and the state just after switching (new conditions, δ jumped).
pub fn run_phasor(sys: &System, events: &[Event], solver: &Solver) -> Result<Trace, SimError> {
    let Start {
        mut x,
        grid,
        mut tr,
        c0,
    } = start(sys, events, solver)?;
    let mut breaks: Vec<f64> = events.iter().flat_map(|e| e.breakpoints()).collect();
    breaks.sort_by(f64::total_cmp);
    let b = bounds(sys);
    let mut theta_g = 0.0;
    let (p0, vg) = (c0.p0_pu, c0.v_grid_pu);
    let mut cond = conditions_at(events, 0.0, p0, vg);
    let mut net = sys.prepare(&cond);
    // Events at t = 0 act before the first step.
    apply_jumps(events, 0.0, &mut x, &mut theta_g);
    record(&mut tr, sys, &net, &cond, 0.0, &x, theta_g);
    for w in grid.windows(2) {
        let (t0, t1) = (w[0], w[1]);
        let h = t1 - t0;
        let c = cond;
        let d_before = x[0];
        x = step_located(sys, &net, &b, &c, &x, h);
        if x.iter().any(|v| !v.is_finite()) {
            return Err(SimError::Diverged {
                t_s: t1,
                state: x.to_vec(),
            });
        }
        check_delta_step(sys, (t0, t1), (d_before, x[0]), &mut tr)?;
        let is_break = breaks.binary_search_by(|v| v.total_cmp(&t1)).is_ok();
        record(&mut tr, sys, &net, &cond, t1, &x, theta_g);
        if is_break {
            apply_jumps(events, t1, &mut x, &mut theta_g);
            cond = conditions_at(events, t1, p0, vg);
            net = sys.prepare(&cond);
            record(&mut tr, sys, &net, &cond, t1, &x, theta_g);
        }
    }
    Ok(tr)
}

/// One accepted step of the adaptive phasor engine, as an observer sees it: the dense
/// output over `[t0, t1]` under fixed conditions, and the network solved at any time in it.
pub struct StepView<'a> {
    pub t0: f64,
    pub t1: f64,
    /// The step ends at an event instant (the next step starts after the switching) …
    pub ends_segment: bool,
    /// … or at the end of the run (`t1 = t_end`, or the engine stops here early).
    pub is_last: bool,
    held: Option<[f64; 4]>,
    dense: Option<&'a DenseStep<[f64; 4]>>,
    net: &'a Prepared,
}

impl StepView<'_> {
    /// The state `[δ, Δω, P_m, x_PI]` at `t` (clamped into the step).
    #[inline]
    pub fn state(&self, t: f64) -> [f64; 4] {
        match (self.dense, self.held) {
            (Some(d), _) => d.at(t),
            (None, Some(x)) => x,
            (None, None) => [f64::NAN; 4],
        }
    }

    /// Bus-B voltage and line current phasors at `t` (what the relay measures).
    #[inline]
    pub fn phasors(&self, t: f64) -> (Complex64, Complex64) {
        let x = self.state(t);
        let (_, v_b, i_line) = self.net.solve(x[0], x[3]);
        (v_b, i_line)
    }

    /// The network the step was solved under (the same for every step of a segment).
    #[inline]
    pub fn net(&self) -> &Prepared {
        self.net
    }

    /// The step kept past the observer's call (an observer that looks at several steps at
    /// once: the relay's runs of instants may then span steps), without its network, which
    /// the observer keeps once per segment ([`OwnedStep::view`]).
    pub fn to_owned(&self) -> OwnedStep {
        OwnedStep {
            t0: self.t0,
            t1: self.t1,
            ends_segment: self.ends_segment,
            is_last: self.is_last,
            held: self.held,
            dense: self.dense.cloned(),
        }
    }
}

/// A [`StepView`] owned ([`StepView::to_owned`]) but for its network.
#[derive(Debug, Clone)]
pub struct OwnedStep {
    pub t0: f64,
    pub t1: f64,
    pub ends_segment: bool,
    pub is_last: bool,
    held: Option<[f64; 4]>,
    dense: Option<DenseStep<[f64; 4]>>,
}

impl OwnedStep {
    /// The step as its observer saw it, under its network `net` ([`StepView::net`]).
    pub fn view<'a>(&'a self, net: &'a Prepared) -> StepView<'a> {
        StepView {
            t0: self.t0,
            t1: self.t1,
            ends_segment: self.ends_segment,
            is_last: self.is_last,
            held: self.held,
            dense: self.dense.as_ref(),
            net,
        }
    }
}

/// When the adaptive engine may stop before `t_end` (issue 17 item 7; docs/equations.md
/// §8.6). Off by default: a run always covers `t_end`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct EarlyExit {
    /// Stop at the end of the step in which δ first passes 180° + k·360° (the run is
    /// unstable whatever follows).
    pub at_first_slip: bool,
    /// Stop once, after the last event, δ and Δω have stayed within the settling criteria
    /// over a whole settling window (the rest of the run is taken as that steady state:
    /// observers see the final state held to `t_end`).
    pub when_settled: bool,
}

/// How the adaptive engine runs: tolerances, trace rows (`None`: only t = 0, `t_end` and
/// the events), the settling criteria of its analysis, early exit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveOptions {
    pub tol: crate::adaptive::Tolerances,
    pub rows_s: Option<f64>,
    pub settle: crate::analysis::SettleCriteria,
    pub exit: EarlyExit,
    /// The run's budget of steps ([`crate::adaptive::MAX_STEPS`] in the study).
    pub max_steps: usize,
}

/// What the adaptive engine returns.
#[derive(Debug, Clone)]
pub struct AdaptiveRun {
    pub trace: Trace,
    /// Built on the dense output ([`crate::analysis::Online`]), not on the trace rows.
    pub analysis: crate::analysis::Analysis,
    pub stats: crate::adaptive::Stats,
    /// Where the integration stopped early ([`EarlyExit`]), if it did.
    pub stopped_at: Option<f64>,
}

/// From when a run of `t_end` has no event left (`EarlyExit::when_settled` is tested after
/// it): its last event breakpoint inside (0, t_end), and no earlier than its first event
/// (`t_end` when it has none — a run without events is never cut short).
pub(crate) fn quiet_after(events: &[Event], t_end: f64) -> f64 {
    let t_first = events.iter().map(|e| e.t_s()).fold(f64::INFINITY, f64::min);
    let last = breakpoints_inside(events, t_end).last().copied();
    last.unwrap_or(0.0).max(t_first.min(t_end))
}

/// The row times of an adaptive run: `k·interval` and `t_end` (none between with `None`),
/// plus every event instant.
fn row_grid(interval: Option<f64>, t_end: f64, events: &[Event]) -> Vec<f64> {
    time_grid(interval.unwrap_or(t_end), t_end, events)
}

/// The phasor engine with the adaptive DOPRI5 integrator ([`crate::adaptive::integrate`]):
/// each interval between event breakpoints is integrated with error control (the limited
/// states held on their bounds, reaching and leaving them located on the dense output).
///
/// * **Rows** at `k·rows_s` (`outputs.trace_interval_s`; `None`: only t = 0, `t_end` and
///   the events), two at every event instant (before and after switching), read off the
///   dense output — independent of the steps.
/// * **Observers**: `on_step` sees every accepted step ([`StepView`]); returning `false`
///   stops the run there.
/// * **Analysis** on the dense output: pole slips, extremes of δ (located where Δω = 0
///   inside a step), the settling window (docs/equations.md §8.5).
/// * The per-step δ invariant (§8.3) holds across every accepted step.
pub fn run_phasor_adaptive(
    sys: &System,
    events: &[Event],
    solver: &Solver,
    opts: &AdaptiveOptions,
    on_step: &mut dyn FnMut(&StepView) -> bool,
) -> Result<AdaptiveRun, SimError> {
    let AdaptiveOptions {
        ref tol,
        rows_s,
        ref settle,
        exit,
        max_steps,
    } = *opts;
    let t_end = solver.t_end_s;
    let grid = row_grid(rows_s, t_end, events);
    let rows_solver = Solver {
        step_s: rows_s.unwrap_or(t_end).min(t_end),
        t_end_s: t_end,
    };
    check_step(solver.step_s, t_end)?;
    let Start {
        mut x, mut tr, c0, ..
    } = start(sys, events, &rows_solver)?;
    let mut breaks = breakpoints_inside(events, t_end);
    breaks.dedup();
    let t_first = events.iter().map(|e| e.t_s()).fold(f64::INFINITY, f64::min);
    let t_quiet = quiet_after(events, t_end);
    let mut online = crate::analysis::Online::new(settle, t_first, t_end);
    let b = bounds(sys);
    let mut theta_g = 0.0;
    let (p0, vg) = (c0.p0_pu, c0.v_grid_pu);
    let mut cond = conditions_at(events, 0.0, p0, vg);
    let mut net = sys.prepare(&cond);
    apply_jumps(events, 0.0, &mut x, &mut theta_g);
    record(&mut tr, sys, &net, &cond, 0.0, &x, theta_g);
    online.point(0.0, x[0], x[1], tr.i.last().map(|i| i.norm()));
    let mut t = 0.0;
    let mut gi = 1;
    let mut h = solver.step_s;
    let mut stats = crate::adaptive::Stats::default();
    let mut stopped_at = None;
    let max_step = |h: f64| max_delta_step(sys, h);
    // Early exit on settling: since when δ and Δω have stayed within the criteria.
    let mut calm: Option<(f64, f64)> = None;
    let window_start = online.window_start();
    let ends: Vec<f64> = breaks.iter().copied().chain([t_end]).collect();
    let mut steps = 0_usize;
    for (si, &te) in ends.iter().enumerate() {
        let (c, n) = (cond, net);
        let last_segment = si + 1 == ends.len();
        let mut failure: Option<SimError> = None;
        let mut stop = false;
        // The current's magnitude at the states the rates were last computed at (four, in
        // turn): the analysis's point at a step's end reads the last stage's, computed at
        // that very state (FSAL), instead of solving the network there again.
        let seen = std::cell::RefCell::new(([[f64::NAN; 4]; 4], [0.0; 4], 0_usize));
        // The current's magnitude at a state (the analysis's located points carry it).
        let i_abs = &|s: &[f64; 4]| {
            let known = {
                let (states, mags, _) = &*seen.borrow();
                states.iter().position(|v| v == s).map(|k| mags[k])
            };
            known.unwrap_or_else(|| gfmswing_model::limiter::mag(n.solve(s[0], s[3]).0.i))
        };
        // The limiter's activation (a kink of the network solution) is located.
        let mut kink = |s: &[f64; 4]| n.activation_margin(s[0], s[3]).unwrap_or(f64::NAN);
        // The rates without the limited integrators' clamps: the integrator holds a state on
        // its bound itself, and a clamp in `f` would put a kink in every step whose stages
        // pass a bound (Δω nearing Δω_max was retried a dozen times at ever shorter steps).
        let lim = crate::adaptive::Limits {
            bounds: &b,
            raw: None,
            switch: n
                .activation_margin(x[0], x[3])
                .is_some()
                .then_some(&mut kink as crate::adaptive::Switch<[f64; 4]>),
        };
        let (xe, st) = crate::adaptive::integrate(
            &x,
            (t, te),
            lim,
            tol,
            h,
            &mut |s: &[f64; 4]| {
                let (r, i_mag) = rates_and_current(sys, &n, &c, s, false);
                let (states, mags, next) = &mut *seen.borrow_mut();
                (states[*next], mags[*next]) = (*s, i_mag);
                *next = (*next + 1) % 4;
                r
            },
            &mut |d| {
                let (t0, t1) = (d.t0, d.t0 + d.h);
                steps += 1;
                if let Some(needed) = crate::adaptive::over_budget(steps, t1, t_end, max_steps) {
                    failure = Some(SimError::TooManySteps {
                        t_s: t1,
                        steps,
                        h_s: d.h,
                        needed,
                        budget: max_steps,
                    });
                    return false;
                }
                let (x0, x1) = (d.at(t0), *d.end());
                if let Some(max) = max_step(d.h) {
                    if (x1[0] - x0[0]).abs() > max {
                        failure = Some(unstable_step(sys, (t0, t1), (x0[0], x1[0]), max));
                        return false;
                    }
                }
                if x1.iter().any(|v| !v.is_finite()) {
                    failure = Some(SimError::Diverged {
                        t_s: t1,
                        state: x1.to_vec(),
                    });
                    return false;
                }
                // Rows inside the step (an event instant's rows come after the segment).
                while gi < grid.len() && grid[gi] < te - 1e-12 && grid[gi] <= t1 + 1e-12 {
                    let xr = d.at(grid[gi]);
                    let from = tr.t.last().copied().unwrap_or(t0).max(t0);
                    extremum_points(&mut online, d, from, grid[gi], i_abs);
                    slip_point(&mut online, d, grid[gi], xr[0], i_abs);
                    record(&mut tr, sys, &n, &c, grid[gi], &xr, theta_g);
                    online.point(grid[gi], xr[0], xr[1], tr.i.last().map(|i| i.norm()));
                    gi += 1;
                }
                let mut from = tr.t.last().copied().unwrap_or(t0).max(t0);
                if window_start > from && window_start < t1 {
                    extremum_points(&mut online, d, from, window_start, i_abs);
                    let xw = d.at(window_start);
                    slip_point(&mut online, d, window_start, xw[0], i_abs);
                    online.point(window_start, xw[0], xw[1], None);
                    from = window_start;
                }
                extremum_points(&mut online, d, from, t1, i_abs);
                // (At a segment's end the point at `te` comes after the integration.)
                slip_point(&mut online, d, t1, x1[0], i_abs);
                if t1 < te - 1e-12 {
                    online.point(t1, x1[0], x1[1], Some(i_abs(&x1)));
                }
                let is_last = last_segment && t1 >= te - 1e-12;
                let go_on = on_step(&StepView {
                    t0,
                    t1,
                    ends_segment: t1 >= te - 1e-12 && !last_segment,
                    is_last,
                    held: None,
                    dense: Some(d),
                    net: &n,
                });
                if !go_on {
                    stop = true;
                    return false;
                }
                if exit.at_first_slip && online_slipped(&online) {
                    stop = true;
                    return false;
                }
                if exit.when_settled && t1 > t_quiet {
                    let settled_now = (x1[1].abs() < settle.dw_tol_pu) as u8;
                    match calm {
                        Some((since, d_since))
                            if settled_now == 1
                                && (x1[0] - d_since).abs().to_degrees() < settle.delta_tol_deg =>
                        {
                            if t1 - since >= settle.window_s {
                                stop = true;
                                return false;
                            }
                        }
                        _ => calm = (settled_now == 1).then_some((t1, x1[0])),
                    }
                }
                true
            },
        );
        stats.accepted += st.accepted;
        stats.rejected += st.rejected;
        stats.evaluations += st.evaluations;
        stats.events += st.events;
        if let Some(e) = failure {
            let partial = std::mem::take(&mut tr);
            return Err(match e {
                SimError::Unstable { t_s, what, .. } => SimError::Unstable {
                    t_s,
                    what,
                    t_last_s: partial.t.last().copied().unwrap_or(0.0),
                    partial: Box::new(partial),
                },
                other => other,
            });
        }
        if xe.iter().any(|v| !v.is_finite()) {
            return Err(SimError::Diverged {
                t_s: te,
                state: xe.to_vec(),
            });
        }
        // The integration stopped short of `te`: its state is not the state at `te`.
        if let Some(t_s) = st.underflow {
            return Err(SimError::StepUnderflow { t_s });
        }
        if stop {
            let ts = st.stopped_at.unwrap_or(te);
            stopped_at = Some(ts);
            record(&mut tr, sys, &net, &cond, ts, &xe, theta_g);
            online.point(ts, xe[0], xe[1], tr.i.last().map(|i| i.norm()));
            if exit.when_settled && !online_slipped(&online) && ts < t_end {
                // The steady state held to the end: observers see it, the analysis ends there.
                if window_start > ts {
                    online.point(window_start, xe[0], xe[1], None);
                }
                online.point(t_end, xe[0], xe[1], None);
                on_step(&StepView {
                    t0: ts,
                    t1: t_end,
                    ends_segment: false,
                    is_last: true,
                    held: Some(xe),
                    dense: None,
                    net: &net,
                });
            }
            break;
        }
        // After a switching the next segment starts from the fixed step: the event
        // excites fast transients that a step like the last ones would only be rejected on.
        h = solver.step_s;
        while gi < grid.len() && grid[gi] < te - 1e-12 {
            gi += 1;
        }
        record(&mut tr, sys, &net, &cond, te, &xe, theta_g);
        online.point(te, xe[0], xe[1], tr.i.last().map(|i| i.norm()));
        while gi < grid.len() && grid[gi] <= te + 1e-12 {
            gi += 1;
        }
        x = xe;
        t = te;
        if te < t_end {
            apply_jumps(events, te, &mut x, &mut theta_g);
            cond = conditions_at(events, te, p0, vg);
            net = sys.prepare(&cond);
            record(&mut tr, sys, &net, &cond, te, &x, theta_g);
            online.point(te, x[0], x[1], tr.i.last().map(|i| i.norm()));
        }
    }
    Ok(AdaptiveRun {
        trace: tr,
        analysis: online.finish(),
        stats,
        stopped_at,
    })
}

fn online_slipped(o: &crate::analysis::Online) -> bool {
    o.finish().pole_slips > 0
}

/// The extrema of δ in `(from, to)` on a step's dense output (where Δω changes sign), added
/// as analysis points so that δ is monotone between points, with the current's magnitude
/// there (`i_abs` of the state: the swing's largest current is at its largest angle).
fn extremum_points(
    online: &mut crate::analysis::Online,
    d: &DenseStep<[f64; 4]>,
    from: f64,
    to: f64,
    i_abs: &dyn Fn(&[f64; 4]) -> f64,
) {
    if to <= from {
        return;
    }
    // Δω keeps one sign over the whole step: no probe can see a change (the same answer).
    let (lo, hi) = d.range(1);
    if lo > 0.0 || hi < 0.0 {
        return;
    }
    // Δω at a few probes; a sign change brackets an extremum of δ (dδ/dt = ω_n·Δω).
    const PROBES: usize = 4;
    let mut tp = from;
    let mut wp = d.at(from)[1];
    for j in 1..=PROBES {
        let tq = from + (to - from) * j as f64 / PROBES as f64;
        let wq = d.at(tq)[1];
        if wp * wq < 0.0 {
            let tm = d.zero_of(1, (tp, tq));
            let xm = d.at(tm);
            slip_point(online, d, tm, xm[0], i_abs);
            online.point(tm, xm[0], xm[1], Some(i_abs(&xm)));
        }
        tp = tq;
        wp = wq;
    }
}

/// Before a point at `to` with δ = `delta_to` in another 360° band than the last point's:
/// the first instant of the new band on the step's dense output (δ is monotone between
/// points), bisected to 1e-12 s and added as a point with the current's magnitude there, so
/// that a slip's time is where δ passes 180° + k·360° and not the next point's (a step's
/// end may be a long step on) — the first slip's time is this one's — and the current's
/// peak near the crossing is seen. A band change across a jump of δ (the last point before
/// the step) stays at the point after it.
fn slip_point(
    online: &mut crate::analysis::Online,
    d: &DenseStep<[f64; 4]>,
    to: f64,
    delta_to: f64,
    i_abs: &dyn Fn(&[f64; 4]) -> f64,
) {
    use crate::analysis::band;
    let Some((t_last, d_last)) = online.last_point() else {
        return;
    };
    let b = band(d_last);
    if band(delta_to) == b {
        return;
    }
    let from = t_last.max(d.t0);
    if to <= from || to.is_nan() || band(d.at(from)[0]) != b {
        return;
    }
    let (mut lo, mut hi) = (from, to);
    while hi - lo > 1e-12 {
        let m = 0.5 * (lo + hi);
        if band(d.at(m)[0]) == b {
            lo = m;
        } else {
            hi = m;
        }
    }
    if hi < to {
        let x = d.at(hi);
        online.point(hi, x[0], x[1], Some(i_abs(&x)));
    }
}

fn unstable_step(sys: &System, (t0, t1): (f64, f64), (d0, d1): (f64, f64), max: f64) -> SimError {
    SimError::Unstable {
        t_s: t1,
        what: format!(
            "δ moved {:.4}° in one step of {:e} s, but |ω − ω0| ≤ Δω_max = {} pu allows at most {:.4}° \
             (ω_n·Δω_max·h with margin {DELTA_STEP_MARGIN})",
            (d1 - d0).abs().to_degrees(),
            t1 - t0,
            match sys.source {
                Source::Gfm { apcl, .. } => apcl.dw_max_pu,
                Source::Sg(_) => f64::INFINITY,
            },
            max.to_degrees()
        ),
        t_last_s: t0,
        partial: Box::default(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use gfmswing_params::Resolved;

    fn system(text: &str) -> System {
        let r = Resolved::from_toml(&gfmswing_model::system::schema(), "test.toml", text).unwrap();
        System::from_resolved(&r).unwrap()
    }

    #[test]
    fn time_grid_merges_breakpoints_into_the_multiples_in_order() {
        let ev = [
            Event::P0Step {
                t_s: 0.5 + 1e-10,
                dp_pu: 0.1,
            },
            Event::PhaseJump {
                t_s: 0.3,
                jump_rad: 0.1,
            },
            Event::P0Step {
                t_s: 0.0,
                dp_pu: 0.1,
            },
            Event::GridVoltageStep {
                t_s: 2.0,
                dv_pu: 0.1,
            },
            Event::P0Step {
                t_s: 1.1,
                dp_pu: 0.1,
            },
        ];
        // 0.5 + 1e-10 is one point with the multiple 0.5, keeping the breakpoint's value;
        // 0 and t_end are not breakpoints inside (0, t_end); 2.0 lies beyond; t_end = 1.1
        // ends the grid although it is no multiple of 0.25.
        let want = [0.0, 0.25, 0.3, 0.5 + 1e-10, 0.75, 1.0, 1.1];
        assert_eq!(time_grid(0.25, 1.1, &ev), want);
        assert_eq!(TimeGrid::new(0.25, 1.1, &ev).count(), want.len());
        // t_end a multiple: no second point at the end.
        assert_eq!(time_grid(0.25, 1.0, &[]), [0.0, 0.25, 0.5, 0.75, 1.0]);
        // A run shorter than one step.
        assert_eq!(time_grid(0.25, 0.1, &[]), [0.0, 0.1]);
    }

    #[test]
    fn event_times_land_exactly_on_steps() {
        let ev = [Event::Fault {
            t_s: 0.1234567,
            duration_s: 0.25,
            site: gfmswing_model::FaultSite::Line { m: 0.5 },
            r_f_pu: 0.0,
        }];
        let g = time_grid(0.01, 1.0, &ev);
        assert!(g.contains(&0.1234567) && g.contains(&(0.1234567 + 0.25)));
        assert!(g
            .windows(2)
            .all(|w| w[1] > w[0] && w[1] - w[0] <= 0.01 + 1e-15));
        assert_eq!(*g.last().unwrap(), 1.0);
        let tr = run_phasor(
            &system(""),
            &ev,
            &Solver {
                step_s: 0.01,
                t_end_s: 1.0,
            },
        )
        .unwrap();
        let k = tr.t.iter().position(|&t| t == 0.1234567).unwrap();
        assert!(
            !tr.faulted[k] && tr.faulted[k + 1],
            "pre- and post-switching rows"
        );
        assert_eq!(tr.t[k], tr.t[k + 1]);
    }

    #[test]
    fn no_drift_without_event() {
        for lim in gfmswing_model::LimiterKind::NAMES {
            for src in ["gfm", "sg"] {
                let sys = system(&format!("limiter.kind = '{lim}'\nsource.kind = '{src}'\n"));
                let tr = run_phasor(
                    &sys,
                    &[],
                    &Solver {
                        step_s: 0.001,
                        t_end_s: 10.0,
                    },
                )
                .unwrap();
                let d0 = tr.delta[0];
                let drift = tr.delta.iter().map(|d| (d - d0).abs()).fold(0.0, f64::max);
                assert!(drift < 1e-9, "{lim}/{src}: drift {drift}");
                assert!(
                    (d0.to_degrees() - 27.93).abs() < 0.005,
                    "δ0 = {}",
                    d0.to_degrees()
                );
            }
        }
    }

    #[test]
    fn phase_jump_raises_delta() {
        let ev = [Event::PhaseJump {
            t_s: 1.0,
            jump_rad: -1.59,
        }];
        let tr = run_phasor(
            &system(""),
            &ev,
            &Solver {
                step_s: 0.001,
                t_end_s: 1.5,
            },
        )
        .unwrap();
        let k = tr.t.iter().position(|&t| t == 1.0).unwrap();
        assert!((tr.delta[k + 1] - tr.delta[k] - 1.59).abs() < 1e-15);
        assert!((tr.theta_g[k + 1] + 1.59).abs() < 1e-15);
    }
}
