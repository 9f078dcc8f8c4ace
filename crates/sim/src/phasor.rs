//! The quasi-static (phasor) engine (docs/equations.md §8).
//!
//! State `x = [δ, Δω, P_m, x_PI]`; the network is algebraic and solved exactly at every
//! stage (eq. 10, M3–M5). Conditions (fault, P0, V_g) are constant between event times.

use gfmswing_model::blocks::pi_clamped;
use gfmswing_model::{
    conditions_at, Conditions, CurrentLimiter, Event, Prepared, Source, SwingState, System,
};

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
}

impl Default for Integration {
    fn default() -> Self {
        Integration {
            method: Method::Rk4,
            rtol: 1e-8,
            atol: 1e-10,
        }
    }
}

gfmswing_params::declare! {
    Integration in "solver" {
        method: gfmswing_params::Kind::Choice(<Method as gfmswing_params::Choice>::NAMES), "-", "phasor engine: rk4 (fixed step_s) or dopri5 (adaptive, error-controlled; the trace keeps the step_s grid, read off the dense output; limits located on it)";
        rtol: gfmswing_params::Kind::Float { min: 1e-13, max: 1e-2, min_exclusive: false, max_exclusive: false }, "-", "dopri5: relative tolerance of the scaled RMS error per step";
        atol: gfmswing_params::Kind::Float { min: 1e-15, max: 1e-2, min_exclusive: false, max_exclusive: false }, "-", "dopri5: absolute tolerance (state units: rad, pu)";
    }
}

/// The time grid: `k·h` for k = 0…, plus every event breakpoint inside (0, t_end), sorted.
pub fn time_grid(step: f64, t_end: f64, events: &[Event]) -> Vec<f64> {
    let n = (t_end / step).floor() as usize;
    let mut g: Vec<f64> = (0..=n).map(|k| k as f64 * step).collect();
    if g.last()
        .is_some_and(|&t| t_end - t > 1e-12 * t_end.max(1.0))
    {
        g.push(t_end);
    }
    for e in events {
        for b in e.breakpoints() {
            if b > 0.0 && b < t_end {
                g.push(b);
            }
        }
    }
    g.sort_by(f64::total_cmp);
    // Merge points closer than 1e-9 s, keeping the breakpoint's exact value.
    let mut out: Vec<f64> = Vec::with_capacity(g.len());
    for t in g {
        match out.last_mut() {
            Some(last) if (t - *last).abs() < 1e-9 => {
                if events.iter().any(|e| e.breakpoints().contains(&t)) {
                    *last = t;
                }
            }
            _ => out.push(t),
        }
    }
    out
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

/// Right-hand side of the phasor model at fixed conditions.
#[inline]
pub(crate) fn rates(sys: &System, net: &Prepared, c: &Conditions, x: &[f64; 4]) -> [f64; 4] {
    let (q, _, _) = net.solve(x[0], x[3]);
    let p = q.p();
    let s = SwingState {
        delta: x[0],
        dw: x[1],
        p_meas: x[2],
    };
    let omega_n = sys.omega_n();
    let r = match sys.source {
        Source::Gfm { apcl, .. } => apcl.rates(&s, p, c.p0_pu, omega_n, 0.0),
        Source::Sg(sg) => sg.rates(&s, p, c.p0_pu, omega_n, 0.0),
    };
    let dx_pi = match sys.active_limiter() {
        CurrentLimiter::AdaptiveVi { i_max, pi, .. } => {
            pi_clamped(
                x[3],
                gfmswing_model::limiter::mag(q.i) - i_max,
                pi.kp,
                pi.ki,
                0.0,
                pi.dv_max,
            )
            .1
        }
        _ => 0.0,
    };
    [r.delta, r.dw, r.p_meas, dx_pi]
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
    let moved = (d1 - d0).abs();
    if moved <= max {
        return Ok(());
    }
    Err(SimError::Unstable {
        t_s: t1,
        what: format!(
            "δ moved {:.4}° in one step of {:e} s, but |ω − ω0| ≤ Δω_max = {} pu allows at most {:.4}° \
             (ω_n·Δω_max·h with margin {DELTA_STEP_MARGIN})",
            moved.to_degrees(),
            t1 - t0,
            match sys.source {
                Source::Gfm { apcl, .. } => apcl.dw_max_pu,
                Source::Sg(_) => f64::INFINITY,
            },
            max.to_degrees()
        ),
        t_last_s: tr.t.last().copied().unwrap_or(t0),
        partial: Box::new(std::mem::take(tr)),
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

/// The phasor engine with the adaptive DOPRI5 integrator ([`crate::adaptive::integrate`]):
/// each interval between event breakpoints is integrated with error control (the limited
/// states held on their bounds, reaching and leaving them located on the dense output), and
/// the trace has the rows [`run_phasor`] records — the `solver.step_s` grid with two rows at
/// every event instant — read off the dense output. The per-step δ invariant holds between
/// consecutive rows.
pub fn run_phasor_adaptive(
    sys: &System,
    events: &[Event],
    solver: &Solver,
    tol: &crate::adaptive::Tolerances,
) -> Result<Trace, SimError> {
    let Start {
        mut x,
        grid,
        mut tr,
        c0,
    } = start(sys, events, solver)?;
    let mut breaks: Vec<f64> = events
        .iter()
        .flat_map(|e| e.breakpoints())
        .filter(|t| *t > 0.0 && *t < solver.t_end_s)
        .collect();
    breaks.sort_by(f64::total_cmp);
    breaks.dedup();
    let b = bounds(sys);
    let mut theta_g = 0.0;
    let (p0, vg) = (c0.p0_pu, c0.v_grid_pu);
    let mut cond = conditions_at(events, 0.0, p0, vg);
    let mut net = sys.prepare(&cond);
    apply_jumps(events, 0.0, &mut x, &mut theta_g);
    record(&mut tr, sys, &net, &cond, 0.0, &x, theta_g);
    let mut t = 0.0;
    let mut gi = 1;
    let mut h = solver.step_s;
    let ends: Vec<f64> = breaks.iter().copied().chain([solver.t_end_s]).collect();
    for te in ends {
        let (c, n) = (cond, net);
        let mut rows: Vec<(f64, [f64; 4])> = Vec::new();
        let (xe, stats) = crate::adaptive::integrate(
            &x,
            (t, te),
            &b,
            tol,
            h,
            &mut |s: &[f64; 4]| rates(sys, &n, &c, s),
            &mut |d| {
                while gi < grid.len() && grid[gi] < te - 1e-12 && grid[gi] <= d.t0 + d.h + 1e-12 {
                    rows.push((grid[gi], d.at(grid[gi])));
                    gi += 1;
                }
            },
        );
        if xe.iter().any(|v| !v.is_finite()) {
            return Err(SimError::Diverged {
                t_s: te,
                state: xe.to_vec(),
            });
        }
        // The next segment starts from a step like the last ones.
        h = ((te - t) / stats.accepted.max(1) as f64).max(solver.step_s * 1e-3);
        rows.push((te, xe));
        while gi < grid.len() && grid[gi] <= te + 1e-12 {
            gi += 1;
        }
        for (tk, xk) in rows {
            let (t_prev, d_prev) = (
                tr.t.last().copied().unwrap_or(0.0),
                tr.delta.last().copied().unwrap_or(xk[0]),
            );
            if tk > t_prev {
                check_delta_step(sys, (t_prev, tk), (d_prev, xk[0]), &mut tr)?;
            }
            record(&mut tr, sys, &net, &cond, tk, &xk, theta_g);
        }
        x = xe;
        t = te;
        if te < solver.t_end_s {
            apply_jumps(events, te, &mut x, &mut theta_g);
            cond = conditions_at(events, te, p0, vg);
            net = sys.prepare(&cond);
            record(&mut tr, sys, &net, &cond, te, &x, theta_g);
        }
    }
    Ok(tr)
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
