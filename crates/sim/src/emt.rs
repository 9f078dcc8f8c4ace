//! The dynamic (EMT, averaged) engine (docs/equations.md §9): RK4 on the 18-state dq model,
//! a fixed step that divides the relay's sampling period, event times inserted exactly,
//! limited states located, consistent switching at fault clearing.

use gfmswing_model::emt::{EmtModel, EmtNet, EmtParams, EmtPrepared, EmtState, N};
use gfmswing_model::{conditions_at, Conditions, CurrentLimiter, Event, Source, System};
use num_complex::Complex64;

use crate::analysis::{band, SettleCriteria};
use crate::integrate::rk4_located;
use crate::phasor::{check_delta_step, check_step, quiet_after, EarlyExit, TimeGrid};
use crate::trace::Trace;
use crate::SimError;

/// Fixed-step settings of the EMT engine: rows are recorded every `record_every` steps (and
/// before and after every event).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EmtSolver {
    pub step_s: f64,
    pub t_end_s: f64,
    pub record_every: usize,
}

pub(crate) fn bounds(sys: &System) -> [(f64, f64); N] {
    let mut b = [(f64::NEG_INFINITY, f64::INFINITY); N];
    if let Source::Gfm { apcl, limiter } = sys.source {
        b[1] = (-apcl.dw_max_pu, apcl.dw_max_pu);
        if let CurrentLimiter::AdaptiveVi { pi, .. } = limiter {
            b[3] = (0.0, pi.dv_max);
        }
    }
    b
}

fn net_of(c: &Conditions, theta_g: f64) -> EmtNet {
    EmtNet {
        v_grid: Complex64::from_polar(c.v_grid_pu, theta_g),
        p0_pu: c.p0_pu,
        fault: c.fault,
    }
}

fn record(tr: &mut Trace, m: &EmtPrepared, s: &EmtState, net: &EmtNet, t: f64, theta_g: f64) {
    let (_, out) = m.rates(s);
    let back = Complex64::from_polar(1.0, -(s.swing.delta + theta_g));
    tr.t.push(t);
    tr.delta.push(s.swing.delta);
    tr.dw.push(s.swing.dw);
    tr.p.push(out.p);
    tr.i.push(out.i_src * back);
    tr.i_line.push(out.i_b * back);
    tr.v_b.push(out.v_b * back);
    tr.z_vi.push(out.z_vi);
    tr.dv.push(out.dv);
    tr.theta_g.push(theta_g);
    tr.faulted.push(net.fault.is_some());
}

/// Whether an RK4 step from `x0` to `x1` moved no state by more than rounding: at most
/// [`REST_ULPS`] units in the last place of `max(|x|, 1e-3)` (the floor: states at rest near
/// zero, e.g. Δω, move by rounding of the terms that cancel in their rates, ≈ 1e-26 pu).
/// Measured on Case A before its event: every state moves by 0 or ≤ 4 ulp a step (the
/// current PI's q-axis integrator by −4.2e-22 at 7.4e-7), steadily, i.e. rounding, not
/// dynamics (whose steps are ≈ 1e-5 here). Only the run's first step is tested: a state
/// that comes to rest after a transient still moves, by less and less, and holding it
/// would cut off the tail.
fn at_rest(x0: &[f64; N], x1: &[f64; N]) -> bool {
    x0.iter()
        .zip(x1)
        .all(|(a, b)| (b - a).abs() <= REST_ULPS * f64::EPSILON * a.abs().max(1e-3))
}

/// Whether the last row's δ is in another band than the row before's (a pole slip as
/// `analysis::analyse` counts them).
fn slipped_at_last_row(tr: &Trace) -> bool {
    match tr.delta.as_slice() {
        [.., a, b] => band(*a) != band(*b),
        _ => false,
    }
}

/// The rounding a step at rest may add to a state, in units of `ε·max(|x|, 1e-3)`.
const REST_ULPS: f64 = 16.0;

/// Run the EMT model from the quasi-static equilibrium (which is its exact steady state).
/// A state at rest is held until the next event (`at_rest`).
pub fn run_emt(
    sys: &System,
    params: &EmtParams,
    events: &[Event],
    solver: &EmtSolver,
) -> Result<Trace, SimError> {
    let settle = SettleCriteria::default();
    run_emt_with(
        sys,
        params,
        events,
        solver,
        true,
        EarlyExit::default(),
        &settle,
    )
}

/// [`run_emt`] that may stop early: with `exit.at_first_slip`, at the first row whose δ is
/// in another band (180° + k·360°) than the row before — where the trace's analysis counts
/// its first pole slip, so the run is unstable whatever follows. With `exit.when_settled`,
/// once the rows after the last event have met `settle` over a whole window ([`Calm`]), the
/// state is held to `t_end`: the remaining rows repeat it (the relay's waveforms go on as
/// that steady state) and the trace's analysis finds the run settled, as the full run's
/// would unless the settled state drifted off again (docs/equations.md §9 "Early exit").
pub fn run_emt_until(
    sys: &System,
    params: &EmtParams,
    events: &[Event],
    solver: &EmtSolver,
    exit: EarlyExit,
    settle: &SettleCriteria,
) -> Result<Trace, SimError> {
    run_emt_with(sys, params, events, solver, true, exit, settle)
}

/// The settling test of `EarlyExit::when_settled` on an EMT run's rows after its last
/// event: the rows since `since` all have |Δω| below `dw_tol_pu` and δ in `[lo, hi]`, a
/// range narrower than `delta_tol_deg` — the test `analysis::analyse` applies to the run's
/// final window, so a run held once `since` is a window back is settled by its analysis.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Calm {
    since: f64,
    lo: f64,
    hi: f64,
}

impl Calm {
    /// Take the row (t, δ, Δω) into the calm stretch it extends (or starts, or breaks);
    /// whether the stretch now covers a whole settling window.
    fn row(calm: &mut Option<Calm>, t: f64, delta: f64, dw: f64, crit: &SettleCriteria) -> bool {
        if dw.abs() >= crit.dw_tol_pu || !delta.is_finite() {
            *calm = None;
            return false;
        }
        match calm {
            Some(c) if (c.hi.max(delta) - c.lo.min(delta)).to_degrees() < crit.delta_tol_deg => {
                c.lo = c.lo.min(delta);
                c.hi = c.hi.max(delta);
                t - c.since >= crit.window_s
            }
            _ => {
                *calm = Some(Calm {
                    since: t,
                    lo: delta,
                    hi: delta,
                });
                false
            }
        }
    }
}

/// [`run_emt_until`], holding a state at rest (`hold`) or stepping it on (the reference the
/// hold is tested against).
fn run_emt_with(
    sys: &System,
    params: &EmtParams,
    events: &[Event],
    solver: &EmtSolver,
    hold: bool,
    exit: EarlyExit,
    settle: &SettleCriteria,
) -> Result<Trace, SimError> {
    check_step(solver.step_s, solver.t_end_s)?;
    let model = EmtModel {
        sys: *sys,
        p: *params,
    };
    if let Source::Sg(_) = sys.source {
        if events.iter().any(|e| {
            matches!(
                e,
                Event::Fault {
                    site: gfmswing_model::FaultSite::Pcc,
                    ..
                }
            )
        }) {
            return Err(SimError::Unsupported { what: "a PCC fault with the SG source in the EMT model (use a line fault, or the phasor model)" });
        }
    }
    let c0 = sys.initial_conditions();
    let (d0, x0) = sys
        .equilibrium(&c0)
        .ok_or(SimError::NoEquilibrium { p0_pu: c0.p0_pu })?;
    let mut s = model.initial_state(d0, x0);
    let mut grid = TimeGrid::new(solver.step_s, solver.t_end_s, events).peekable();
    let mut breaks: Vec<f64> = events.iter().flat_map(|e| e.breakpoints()).collect();
    breaks.sort_by(f64::total_cmp);
    let t_quiet = quiet_after(events, solver.t_end_s);
    let mut calm: Option<Calm> = None;
    let b = bounds(sys);
    let every = solver.record_every.max(1);
    let mut tr = Trace {
        omega0: sys.apcl.omega0_pu,
        ..Trace::default()
    };
    let (p0, vg) = (c0.p0_pu, c0.v_grid_pu);
    let mut theta_g = 0.0;
    let mut cond = conditions_at(events, 0.0, p0, vg);
    for e in events.iter().filter(|e| e.t_s() == 0.0) {
        s.swing.delta += e.delta_jump();
        theta_g -= e.delta_jump();
    }
    let mut net = net_of(&cond, theta_g);
    let mut prepared = model.prepare(&net);
    record(&mut tr, &prepared, &s, &net, 0.0, theta_g);
    // The run starts at the steady state: when the first step moves no state beyond
    // rounding (`at_rest`), the state is held until the first event (the conditions
    // between events do not depend on time, so the steps would only add rounding).
    // `held_row`: the last row was recorded at the held state.
    let (mut held, mut held_row) = (false, false);
    let mut t0 = grid.next().unwrap_or(0.0);
    while let Some(t1) = grid.next() {
        if !held {
            let x = rk4_located(&s.to_array(), t1 - t0, &b, &mut |a: &[f64; N]| {
                prepared.derivatives(&EmtState::from_array(a)).to_array()
            });
            if x.iter().any(|v| !v.is_finite()) {
                return Err(SimError::Diverged {
                    t_s: t1,
                    state: x.to_vec(),
                });
            }
            check_delta_step(sys, (t0, t1), (s.swing.delta, x[0]), &mut tr)?;
            held = hold && t0 == 0.0 && at_rest(&s.to_array(), &x);
            s = EmtState::from_array(&x);
        }
        let k = (t1 / solver.step_s).round();
        let on_grid = (t1 - k * solver.step_s).abs() < 1e-9;
        let is_break = breaks.binary_search_by(|v| v.total_cmp(&t1)).is_ok();
        if (on_grid && (k as usize).is_multiple_of(every)) || is_break || grid.peek().is_none() {
            if held && held_row {
                tr.repeat_last(t1);
            } else {
                record(&mut tr, &prepared, &s, &net, t1, theta_g);
            }
            held_row = held;
            if exit.at_first_slip && slipped_at_last_row(&tr) {
                return Ok(tr);
            }
            // Settled after the last event: the state is held from this row on.
            if exit.when_settled && !held && t1 > t_quiet {
                let (delta, dw) = (s.swing.delta, s.swing.dw);
                if Calm::row(&mut calm, t1, delta, dw, settle) {
                    (held, held_row) = (true, true);
                }
            }
        }
        if is_break {
            (held, held_row) = (false, false);
            for e in events.iter().filter(|e| e.t_s() == t1) {
                s.swing.delta += e.delta_jump();
                theta_g -= e.delta_jump();
            }
            let new = conditions_at(events, t1, p0, vg);
            match (cond.fault, new.fault) {
                (Some(f), None) => model.on_fault_cleared(&mut s, &f),
                (None, Some(f)) => model.on_fault_applied(&mut s, &f),
                _ => {}
            }
            cond = new;
            net = net_of(&cond, theta_g);
            prepared = model.prepare(&net);
            record(&mut tr, &prepared, &s, &net, t1, theta_g);
            if exit.at_first_slip && slipped_at_last_row(&tr) {
                return Ok(tr);
            }
        }
        t0 = t1;
    }
    Ok(tr)
}

#[cfg(test)]
mod tests {
    use super::*;
    use gfmswing_params::Resolved;

    fn system(text: &str) -> System {
        let r = Resolved::from_toml(&gfmswing_model::system::schema(), "t.toml", text).unwrap();
        System::from_resolved(&r).unwrap()
    }

    #[test]
    fn records_on_the_sampling_grid_and_at_events() {
        let ev = [Event::PhaseJump {
            t_s: 0.0123,
            jump_rad: -0.1,
        }];
        let sol = EmtSolver {
            step_s: 1e-4,
            t_end_s: 0.05,
            record_every: 10,
        };
        let tr = run_emt(&system(""), &EmtParams::default(), &ev, &sol).unwrap();
        let on_grid =
            tr.t.iter()
                .filter(|t| ((**t * 1000.0) - (**t * 1000.0).round()).abs() < 1e-6)
                .count();
        assert_eq!(on_grid, 51, "a row every millisecond");
        assert_eq!(
            tr.t.iter().filter(|t| **t == 0.0123).count(),
            2,
            "pre- and post-event rows"
        );
    }

    /// The hold at rest changes nothing but rounding: against stepping on through the
    /// rest, every row (δ, Δω, V_B, I_line) is the same to 1e-12 on four sources and
    /// limiters with a phase jump and a line fault; and it does hold (the rows before the
    /// first event repeat the same state bit for bit).
    #[test]
    fn a_state_at_rest_is_held_to_the_next_event_as_stepping_on_would_give() {
        let ev = [
            Event::PhaseJump {
                t_s: 0.3,
                jump_rad: -0.4,
            },
            Event::Fault {
                t_s: 0.8,
                duration_s: 0.1,
                site: gfmswing_model::FaultSite::Line { m: 0.5 },
                r_f_pu: 0.0,
            },
        ];
        let sol = EmtSolver {
            step_s: 1e-4,
            t_end_s: 1.5,
            record_every: 10,
        };
        for text in [
            "",
            "[limiter]\nkind = \"adaptive\"",
            "[limiter]\nkind = \"sat_circular\"",
            "[source]\nkind = \"sg\"",
        ] {
            let sys = system(text);
            let p = EmtParams::default();
            let crit = SettleCriteria::default();
            let held =
                run_emt_with(&sys, &p, &ev, &sol, true, EarlyExit::default(), &crit).unwrap();
            let stepped =
                run_emt_with(&sys, &p, &ev, &sol, false, EarlyExit::default(), &crit).unwrap();
            assert_eq!(held.t, stepped.t, "{text}: the same rows");
            let d = |a: &[Complex64], b: &[Complex64]| {
                a.iter()
                    .zip(b)
                    .map(|(x, y)| (x - y).norm())
                    .fold(0.0, f64::max)
            };
            let r = |a: &[f64], b: &[f64]| {
                a.iter()
                    .zip(b)
                    .map(|(x, y)| (x - y).abs())
                    .fold(0.0, f64::max)
            };
            let worst = [
                r(&held.delta, &stepped.delta),
                r(&held.dw, &stepped.dw),
                d(&held.v_b, &stepped.v_b),
                d(&held.i_line, &stepped.i_line),
            ];
            assert!(worst.iter().all(|w| *w < 1e-12), "{text}: {worst:?}");
            let pre: Vec<usize> = (0..held.len())
                .filter(|&k| held.t[k] > 0.05 && held.t[k] < 0.3)
                .collect();
            assert!(pre.len() > 200, "{text}");
            assert!(
                pre.iter().all(
                    |&k| held.v_b[k] == held.v_b[pre[0]] && held.delta[k] == held.delta[pre[0]]
                ),
                "{text}: held before the jump"
            );
            // An event at t = 0 leaves no state at rest: nothing is held, the runs are one.
            let at0 = [Event::PhaseJump {
                t_s: 0.0,
                jump_rad: -0.4,
            }];
            let held =
                run_emt_with(&sys, &p, &at0, &sol, true, EarlyExit::default(), &crit).unwrap();
            let stepped =
                run_emt_with(&sys, &p, &at0, &sol, false, EarlyExit::default(), &crit).unwrap();
            assert!(held == stepped, "{text}: disturbed at the start");
        }
    }

    /// Once settled: the trace is the full run's, row for row, up to the row that closes a
    /// whole settling window after the last event, and repeats that row to `t_end`; the
    /// analysis finds both runs stable with final δ within the settling tolerance. A run too
    /// short for a window after its event is the full run bit for bit.
    #[test]
    fn when_settled_the_run_holds_the_state_once_a_whole_window_is_calm() {
        let ev = [Event::PhaseJump {
            t_s: 0.1,
            jump_rad: -0.3,
        }];
        let sol = EmtSolver {
            step_s: 1e-4,
            t_end_s: 12.0,
            record_every: 10,
        };
        let sys = system("");
        let p = EmtParams::default();
        let crit = SettleCriteria::default();
        let exit = EarlyExit {
            at_first_slip: true,
            when_settled: true,
        };
        let full = run_emt(&sys, &p, &ev, &sol).unwrap();
        let cut = run_emt_until(&sys, &p, &ev, &sol, exit, &crit).unwrap();
        assert_eq!(cut.t, full.t, "held to t_end on the same rows");
        let n = cut.len();
        let k = (1..n)
            .rev()
            .find(|&k| cut.delta[k - 1] != cut.delta[n - 1] || cut.dw[k - 1] != cut.dw[n - 1])
            .unwrap();
        let held_from = cut.t[k];
        assert!(
            held_from >= 0.1 + crit.window_s && held_from < 10.0,
            "held from {held_from} s"
        );
        assert_eq!(cut.delta[..=k], full.delta[..=k]);
        assert_eq!(cut.v_b[..=k], full.v_b[..=k]);
        assert!(cut.v_b[k..].iter().all(|v| *v == cut.v_b[k]));
        // The window before the hold is calm by the analysis' own test.
        let w: Vec<usize> = (0..=k)
            .filter(|&j| cut.t[j] >= held_from - crit.window_s)
            .collect();
        let (lo, hi) = w
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &j| {
                (a.min(cut.delta[j]), b.max(cut.delta[j]))
            });
        assert!((hi - lo).to_degrees() < crit.delta_tol_deg);
        assert!(w.iter().all(|&j| cut.dw[j].abs() < crit.dw_tol_pu));
        let (a_full, a_cut) = (
            crate::analyse(&full, &crit, 0.1),
            crate::analyse(&cut, &crit, 0.1),
        );
        assert!(a_full.stable && a_cut.stable, "{a_full:?} {a_cut:?}");
        assert!((a_full.final_delta_deg - a_cut.final_delta_deg).abs() < crit.delta_tol_deg);
        assert_eq!(a_full.max_delta_deg, a_cut.max_delta_deg);
        // No whole window after the event: never held.
        let short = EmtSolver {
            t_end_s: 2.0,
            ..sol
        };
        let full = run_emt(&sys, &p, &ev, &short).unwrap();
        let cut = run_emt_until(&sys, &p, &ev, &short, exit, &crit).unwrap();
        assert!(cut == full);
    }

    /// At the first slip: the trace is the full run's up to the first row in another band,
    /// and ends there (its analysis counts the slip, as the full run's does).
    #[test]
    fn at_first_slip_the_run_stops_at_the_row_the_analysis_counts_it_at() {
        let ev = [Event::PhaseJump {
            t_s: 0.1,
            jump_rad: -3.0,
        }];
        let sol = EmtSolver {
            step_s: 1e-4,
            t_end_s: 4.0,
            record_every: 10,
        };
        let sys = system("[controls]\np0_pu = 0.6");
        let p = EmtParams::default();
        let full = run_emt(&sys, &p, &ev, &sol).unwrap();
        let crit = crate::SettleCriteria::default();
        let a = crate::analyse(&full, &crit, 0.1);
        assert!(a.pole_slips > 0, "the case slips: {a:?}");
        let exit = EarlyExit {
            at_first_slip: true,
            when_settled: false,
        };
        let cut = run_emt_until(&sys, &p, &ev, &sol, exit, &crit).unwrap();
        let n = cut.len();
        assert!(n < full.len() && n > 2);
        assert_eq!(cut.t[..], full.t[..n]);
        assert_eq!(cut.delta[..], full.delta[..n]);
        assert_eq!(
            cut.t[n - 1],
            a.first_slip_s.unwrap(),
            "where the analysis counts it"
        );
        assert_eq!(crate::analyse(&cut, &crit, 0.1).pole_slips, 1);
    }
}
