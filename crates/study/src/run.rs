//! One run: simulate a scenario, run the relay on bus B with every scheme asked for, decide
//! the ground truth and judge each scheme; the summary as the files show it.

use gfmswing_model::apcl::Apcl;
use gfmswing_model::system::Prepared;
use gfmswing_model::Event;
use gfmswing_params::Origin;
use gfmswing_relay::{
    run_samples, verdict, ClockedRelay, Evaluation, GroundTruth, RelayOutcome, RelaySettings,
    SampledRecord, SchemeKind, Verdict,
};
use gfmswing_sim::adaptive::Tolerances;
use gfmswing_sim::{
    analyse, emt_step_check, phasor_step_check, run_emt_until, run_phasor, run_phasor_adaptive,
    AdaptiveOptions, Analysis, EarlyExit, EmtSolver, Method, OwnedStep, SimError, StepView, Trace,
};
use gfmswing_theory::Trajectory;
use num_complex::Complex64;
use serde_json::{json, Value};

use crate::scenario::Scenario;
use crate::{Fidelity, StudyError};

/// A swing smaller than this (largest |δ − δ0| after the first event) is "no swing".
pub const SWING_THRESHOLD_DEG: f64 = 5.0;

/// One power-swing scheme's behaviour on a run.
#[derive(Debug, Clone)]
pub struct SchemeRun {
    pub scheme: SchemeKind,
    pub relay: RelayOutcome,
    pub verdict: Verdict,
}

/// Everything one run produced.
#[derive(Debug, Clone)]
pub struct RunResult {
    pub trace: Trace,
    pub analysis: Analysis,
    pub truth: GroundTruth,
    /// The relay with its own scheme (the first of [`RunResult::schemes`]).
    pub relay: RelayOutcome,
    pub verdict: Verdict,
    /// Every scheme judged ([`Scenario::scheme_list`]), the relay's own first.
    pub schemes: Vec<SchemeRun>,
    pub summary: Value,
}

/// A scheme's outcome as the summaries show it.
pub fn scheme_json(scheme: SchemeKind, relay: &RelayOutcome, verdict: Option<Verdict>) -> Value {
    let mut v = json!({
        "scheme": scheme.name(),
        "entered_outer": relay.entered_outer,
        "entered_middle": relay.entered_middle,
        "entered_inner": relay.entered_inner,
        "psb": relay.psb,
        "ost": relay.ost,
        "ost_count": relay.ost_count,
        "zone_trips": relay.zone_trips,
        "first_trip_s": relay.first_trip_s,
    });
    if let Some(x) = verdict {
        v["verdict"] = json!(x.as_str());
    }
    v
}

fn sim_error(sc: &Scenario, e: SimError) -> StudyError {
    match e {
        SimError::NoEquilibrium { p0_pu } => StudyError::Config(sc.resolved.invalid(
            "controls.p0_pu",
            format!("P0 = {p0_pu} pu has no stable pre-disturbance equilibrium on this network"),
            "below the P-δ maximum of the chosen strategy (see `gfmswing theory`)",
        )),
        e @ SimError::TooManySteps { .. } => stiff_refusal(sc).unwrap_or(StudyError::Sim(e)),
        other => StudyError::Sim(other),
    }
}

/// The fault window `[onset, clearing]`, if the scenario has a fault.
fn fault_window(events: &[Event]) -> Option<(f64, f64)> {
    events.iter().find_map(|e| match *e {
        Event::Fault {
            t_s, duration_s, ..
        } => Some((t_s, t_s + duration_s)),
        _ => None,
    })
}

/// Ground truth from the simulation (docs/relay.md §5 uses it): a pole slip if δ passed
/// 180° + k·360°; otherwise a stable swing if δ moved more than [`SWING_THRESHOLD_DEG`]
/// after the first event (`Analysis::max_swing_deg`); otherwise a fault (if there was one)
/// or no swing.
pub fn ground_truth(a: &Analysis, events: &[Event]) -> GroundTruth {
    if a.pole_slips > 0 {
        GroundTruth::PoleSlip
    } else if a.max_swing_deg > SWING_THRESHOLD_DEG {
        GroundTruth::StableSwing
    } else if fault_window(events).is_some() {
        GroundTruth::Fault
    } else {
        GroundTruth::NoSwing
    }
}

/// The first event's time (`+∞` without events).
fn first_event_s(events: &[Event]) -> f64 {
    events.iter().map(|e| e.t_s()).fold(f64::INFINITY, f64::min)
}

/// Every scheme to judge must be able to run on the relay's steps: the phasor path steps at
/// the solver step, the sampled path at its processing interval (exit 2 otherwise).
pub fn check_schemes(sc: &Scenario) -> Result<(), StudyError> {
    let emt = sc.fidelity == Fidelity::Emt;
    let step = if emt {
        sc.relay.sampled_interval_s()
    } else {
        sc.relay.processing_interval_s
    };
    for k in sc.scheme_list() {
        if let Err((path, msg, allowed)) = sc.relay.check_step(k, step) {
            let (field, what) = if emt {
                (
                    path.to_string(),
                    "relay.front_end.processing_interval_samples",
                )
            } else {
                (path.to_string(), "relay.processing_interval_s")
            };
            return Err(StudyError::Config(sc.resolved.invalid(
                &format!("relay.{field}"),
                format!("{msg} ({what})"),
                allowed,
            )));
        }
    }
    Ok(())
}

/// The fields whose values set the model's fastest modes: a step found unstable, or a run
/// too stiff for its budget of steps, is blamed on the one of these set on the command line.
const STEP_CAUSES: [&str; 5] = [
    "controls.h_s",
    "controls.d_p",
    "controls.p_filter_s",
    "source.sg.h_s",
    "source.sg.d_pu",
];

/// The fixed integration step against the model's own time constants (docs/equations.md
/// §8.3): at every equilibrium of the run's conditions (the EMT model: its pre-event steady
/// state) RK4's step matrix `R(hJ)` of the linearised model must not amplify any
/// deviation; otherwise a mode the model damps grows at every step and the trace is
/// numerical noise. Refused with exit 2, naming the field the user changed (else the step)
/// and the largest stable step.
pub fn check_fixed_step(sc: &Scenario) -> Result<(), StudyError> {
    let emt = sc.fidelity == Fidelity::Emt;
    let (h, found) = if emt {
        let h = sc.emt_step_s();
        (h, emt_step_check(&sc.system, &sc.emt, h))
    } else if sc.integration.method == Method::Dopri5 {
        // Error control picks stable steps itself, within its budget of steps: a run that
        // would need more stops early (`stiff_refusal` then names the field). The model's
        // explicit fast rates (the APCL's 1/(2·H·D_p), the P filter's 1/T, the SG's
        // D/(2H)) screen for the stiffness that would also freeze a run on its Δω bound
        // with a few long held steps: there the exact test runs before the first step.
        let a = &sc.system.apcl;
        let mut fast = 1.0 / (2.0 * a.h_s * a.d_p);
        if a.p_filter_s > 0.0 {
            fast = fast.max(1.0 / a.p_filter_s);
        }
        if let gfmswing_model::Source::Sg(g) = &sc.system.source {
            fast = fast.max(g.d_pu / (2.0 * g.h_s));
        }
        let h = gfmswing_sim::adaptive::STABILITY_VS_RK4 * sc.solver.t_end_s
            / gfmswing_sim::adaptive::MAX_STEPS as f64;
        if fast * h >= 0.5 || fast.is_nan() {
            if let Some(e) = stiff_refusal(sc) {
                return Err(e);
            }
        }
        return Ok(());
    } else {
        let h = sc.solver.step_s;
        (h, phasor_step_check(&sc.system, &sc.events, h))
    };
    let Some(u) = found else {
        return Ok(());
    };
    let (step_field, shrink) = if emt {
        (
            "emt.substeps_per_sample",
            "a larger emt.substeps_per_sample (step = 1/(f_n · samples_per_cycle · substeps))",
        )
    } else {
        ("solver.step_s", "a smaller solver.step_s")
    };
    let r = &sc.resolved;
    let field = STEP_CAUSES
        .iter()
        .chain(&[step_field])
        .find(|f| matches!(r.origin(f), Origin::Override))
        .copied()
        .unwrap_or(step_field);
    let allowed = match u.h_max {
        Some(hm) => format!(
            "a step ≤ {hm:.4e} s at these parameters ({shrink}), or a larger inertia, droop constant or filter time constant"
        ),
        None if u.growth.is_infinite() => "a value for which the model's rates do not \
            overflow: no step down to 1e-6 of this one is stable"
            .to_string(),
        None => "no step down to 1e-6 of this one is stable: the linearised model itself grows"
            .to_string(),
    };
    let model = if u.model_rate > 0.0 {
        format!(
            " (the model itself grows by only {:.4})",
            (u.model_rate * h).exp()
        )
    } else {
        String::new()
    };
    Err(StudyError::Config(r.invalid(
        field,
        format!(
            "the integration step {h:e} s is unstable at {}: RK4 amplifies a deviation by \
             {:.4} per step{model} (spectral radius of R(hJ); docs/equations.md §8.3)",
            u.at, u.growth
        ),
        allowed,
    )))
}

/// Why an adaptive run took more than its budget of steps (`SimError::TooManySteps`), when
/// the inputs explain it: error control keeps the steps stable, so a damped mode far faster
/// than the run (a tiny inertia, droop constant or filter time constant) holds every step
/// near DOPRI5's stability limit, ≈ 1.19 × RK4's largest stable step. Where RK4 at
/// `1.19 · t_end / MAX_STEPS` is unstable at an equilibrium of the run ([`check_fixed_step`]'s
/// test), the run needs more steps than the budget at any pace: a configuration error
/// (exit 2) naming the field behind the fastest mode (the one set on the command line, else
/// the APCL's `2·H·D_p` or the P filter's time constant, whichever is shorter) and the
/// steps it needs. `None` when the equilibria are not stiff (the transient is): the run's
/// own error stands (exit 1). Checked only after such a run stops, so it costs nothing on
/// the runs that finish.
fn stiff_refusal(sc: &Scenario) -> Option<StudyError> {
    use gfmswing_sim::adaptive::{MAX_STEPS, STABILITY_VS_RK4};
    if sc.fidelity == Fidelity::Emt {
        return None;
    }
    let t_end = sc.solver.t_end_s;
    let h = t_end / MAX_STEPS as f64;
    let u = phasor_step_check(&sc.system, &sc.events, STABILITY_VS_RK4 * h)?;
    let r = &sc.resolved;
    let a = &sc.system.apcl;
    let by_mode = if a.p_filter_s > 0.0 && a.p_filter_s < 2.0 * a.h_s * a.d_p {
        "controls.p_filter_s"
    } else if a.h_s / Apcl::default().h_s <= a.d_p / Apcl::default().d_p {
        "controls.h_s"
    } else {
        "controls.d_p"
    };
    let field = STEP_CAUSES
        .into_iter()
        .find(|f| matches!(r.origin(f), Origin::Override))
        .unwrap_or(by_mode);
    let limit = match u.h_max {
        Some(hm) => format!(
            "its steps stay below ≈ {:.3e} s (RK4's largest stable step there {hm:.3e} s × \
             {STABILITY_VS_RK4}), ≈ {:.2e} steps for the {t_end} s run",
            STABILITY_VS_RK4 * hm,
            t_end / (STABILITY_VS_RK4 * hm)
        ),
        None => format!(
            "its steps stay below {:.3e} s, more than {:.2e} steps for the {t_end} s run",
            STABILITY_VS_RK4 * h * 1e-6,
            MAX_STEPS as f64 / (STABILITY_VS_RK4 * 1e-6)
        ),
    };
    Some(StudyError::Config(r.invalid(
        field,
        format!(
            "the model is stiff at {}: a damped mode far faster than the run holds the \
             adaptive integrator to its stability limit, so {limit}, more than the \
             {MAX_STEPS} it takes (docs/equations.md §8.3)",
            u.at
        ),
        format!(
            "an inertia, droop constant and filter time constant whose fastest mode allows \
             steps ≥ {h:.3e} s (the APCL's fast root is near −1/(2·H·D_p)), or a shorter \
             solver.t_end_s; solver.method = \"rk4\" with a step below RK4's limit runs it \
             at that step"
        ),
    )))
}

/// How much a run produces beyond its analysis and verdicts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Detail {
    /// The trace at `outputs.trace_interval_s` and the summary: what `gfmswing run` writes.
    Full,
    /// Analysis, relay outcomes and verdicts only (sweeps, margins): no trace rows but at
    /// the events, no summary; the adaptive engine may stop early ([`EarlyExit`]).
    Lean(EarlyExit),
}

/// Simulate and judge (no files).
pub fn run(sc: &Scenario) -> Result<RunResult, StudyError> {
    run_with(sc, Detail::Full)
}

/// `sc`'s result from a run of the same system and events judged by more schemes (`wider`,
/// e.g. by every scheme, as the report's comparison runs them): `sc`'s schemes in its order
/// and the summary written for `sc` — what [`run`] of `sc` gives, since every scheme's relay
/// only observes the run (tested). `None` when `wider` lacks one of `sc`'s schemes.
pub fn narrowed(sc: &Scenario, wider: &RunResult) -> Option<RunResult> {
    let schemes: Vec<SchemeRun> = sc
        .scheme_list()
        .into_iter()
        .map(|k| wider.schemes.iter().find(|r| r.scheme == k).cloned())
        .collect::<Option<_>>()?;
    let first = schemes.first()?;
    let (relay, verdict) = (first.relay.clone(), first.verdict);
    let summary = summary(sc, &wider.trace, &wider.analysis, wider.truth, &schemes);
    Some(RunResult {
        trace: wider.trace.clone(),
        analysis: wider.analysis,
        truth: wider.truth,
        relay,
        verdict,
        schemes,
        summary,
    })
}

/// How much simulated time the relays may lag behind the adaptive engine (the longest run
/// of instants they can skip at once within a segment).
const RELAY_SPAN_S: f64 = 1.0;

/// Clocked relays fed by the adaptive engine's steps (the phasor path's relays: one per
/// scheme, each on its own clock, `relay.processing_interval_s`). The steps are kept until
/// a segment's end, the run's end or `RELAY_SPAN_S` (1 s), so that a run of instants the relays
/// skip may span steps (never an event); then the relays are advanced over them, and the
/// latest steps stay for the relays' lookback (a rate scheme's skipped samples replayed,
/// [`ClockedRelay::lookback_s`]).
///
/// Each instant is measured on the step it falls in as [`ClockedRelay::advance`] places it
/// (an instant within `1e-9` of an interval of a step's end belongs to the next step). The
/// relays share one clock, so they look at the same instants: each instant's measurement
/// is taken once and shared (by instant; the same values whoever asks first, so each
/// relay's log is the one it has alone).
pub struct RelayFeed {
    relays: Vec<ClockedRelay>,
    interval: f64,
    /// The steps not yet looked at, after `kept` steps already looked at, each with its
    /// network's index in `nets`.
    steps: Vec<(OwnedStep, usize)>,
    /// The networks of the steps, each once (a segment's steps share theirs).
    nets: Vec<Prepared>,
    kept: usize,
    lookback: f64,
    memo: Vec<Option<(Complex64, Complex64)>>,
    /// The steps' ends (the relays' probes may not skip across two).
    ends: Vec<f64>,
}

impl RelayFeed {
    /// Relays on one clock of `interval` s (the relays' own).
    pub fn new(relays: Vec<ClockedRelay>, interval: f64) -> RelayFeed {
        let lookback = relays
            .iter()
            .map(ClockedRelay::lookback_s)
            .fold(0.0, f64::max);
        RelayFeed {
            relays,
            interval,
            steps: Vec::with_capacity(64),
            nets: Vec::new(),
            kept: 0,
            lookback,
            memo: Vec::new(),
            ends: Vec::new(),
        }
    }

    /// The engine's next step.
    pub fn push(&mut self, v: &StepView<'_>) {
        if self.nets.last() != Some(v.net()) {
            self.nets.push(*v.net());
        }
        self.steps.push((v.to_owned(), self.nets.len() - 1));
        if v.ends_segment || v.is_last || v.t1 - self.steps[self.kept].0.t0 >= RELAY_SPAN_S {
            self.flush();
        }
    }

    /// The relays, advanced over every step pushed (a run stopped early ends on a step not
    /// yet looked at).
    pub fn finish(mut self) -> Vec<ClockedRelay> {
        if self.steps.len() > self.kept {
            self.flush();
        }
        self.relays
    }

    fn flush(&mut self) {
        let Some((last, _)) = self.steps.last() else {
            return;
        };
        let (t_end, closed) = (last.t1, last.is_last);
        let (steps, nets) = (&self.steps, &self.nets);
        self.ends.clear();
        self.ends.extend(steps.iter().map(|(s, _)| s.t1));
        let ends = &self.ends;
        let interval = self.interval;
        let eps = 1e-9 * interval;
        let at = |t: f64| {
            let j = ends
                .partition_point(|t1| t1 - eps <= t)
                .min(steps.len() - 1);
            let (s, n) = &steps[j];
            s.view(&nets[*n]).phasors(t)
        };
        let shared = self.relays.len() > 1;
        // By instant index from the first the steps can hold (the relays ask for `k·interval`).
        // (Times are non-negative: `as` truncates, rounding to nearest with the half added.)
        let index = |t: f64| (t / interval + 0.5) as usize;
        let k0 = index(steps[0].0.t0).saturating_sub(1);
        let memo = &mut self.memo;
        memo.clear();
        if shared {
            // (Capped for a pathologically fine clock: an instant beyond the slots is measured
            // each time it is asked for, the same value.)
            let n = (index(t_end) + 2).saturating_sub(k0);
            memo.resize(n.min(10_000_000), None);
        }
        for r in &mut self.relays {
            r.advance_over_steps(ends, closed, &mut |t| match memo
                .get_mut(index(t).wrapping_sub(k0))
            {
                Some(Some(m)) => *m,
                Some(slot) => *slot.insert(at(t)),
                None => at(t),
            });
        }
        // Keep the steps a later replay may reach into (those ending after the lookback).
        let cut = t_end - self.lookback;
        let done = self.steps.partition_point(|(s, _)| s.t1 <= cut);
        self.steps.drain(..done);
        self.kept = self.steps.len();
    }
}

fn clocked_relays(sc: &Scenario, mode: Evaluation) -> Vec<(SchemeKind, ClockedRelay)> {
    sc.scheme_list()
        .into_iter()
        .map(|k| {
            let s = sc.relay.with_scheme(k);
            (
                k,
                ClockedRelay::new(&s, sc.relay.processing_interval_s, mode),
            )
        })
        .collect()
}

/// A relay on its own clock fed by a trace (the fixed-step engine's rows): at each
/// processing instant the voltage and current are interpolated linearly between the rows
/// around it (at an event instant, the row after switching; instants on rows, as when the
/// interval is a multiple of the step, read the rows themselves). Every instant is evaluated:
/// the rows are read forwards only, so the clock's lookback (a rate scheme's replay, which
/// only an event-driven clock asks for) would not be served.
pub fn relay_on_trace(settings: &RelaySettings, interval_s: f64, tr: &Trace) -> RelayOutcome {
    let mut relay = ClockedRelay::new(settings, interval_s, Evaluation::EveryInstant);
    let Some(&t_end) = tr.t.last() else {
        return relay.finish();
    };
    let mut j = 0;
    relay.advance(t_end, true, &mut |t| {
        // The last row at or before t (rows are in time order; repeated times: the later).
        while j + 1 < tr.len() && tr.t[j + 1] <= t + 1e-12 {
            j += 1;
        }
        let k = j + 1;
        if k < tr.len() && tr.t[k] > tr.t[j] && t > tr.t[j] + 1e-12 {
            let f = (t - tr.t[j]) / (tr.t[k] - tr.t[j]);
            (
                tr.v_b[j] + (tr.v_b[k] - tr.v_b[j]) * f,
                tr.i_line[j] + (tr.i_line[k] - tr.i_line[j]) * f,
            )
        } else {
            (tr.v_b[j], tr.i_line[j])
        }
    });
    relay.finish()
}

/// The adaptive engine's tolerances: `solver.rtol`, `solver.atol`, `solver.h_max_s`, and
/// while a limited state is held on its bound steps of at most 16·`solver.step_s` (its
/// release is then probed every `step_s`, the fixed-step engine's resolution).
pub fn tolerances(sc: &Scenario) -> Tolerances {
    Tolerances {
        rtol: sc.integration.rtol,
        atol: sc.integration.atol,
        h_max: sc.integration.h_max_s,
        h_held_max: 16.0 * sc.solver.step_s,
    }
}

/// Simulate and judge with the given [`Detail`].
pub fn run_with(sc: &Scenario, detail: Detail) -> Result<RunResult, StudyError> {
    check_schemes(sc)?;
    check_fixed_step(sc)?;
    let emt = sc.fidelity == Fidelity::Emt;
    let t_first = first_event_s(&sc.events);
    let mut relays = Vec::new();
    let (trace, analysis) = if emt {
        let solver = EmtSolver {
            step_s: sc.emt_step_s(),
            t_end_s: sc.solver.t_end_s,
            record_every: sc.emt_substeps,
        };
        // Lean runs may stop at the first pole slip, or hold a settled state to the end.
        let exit = match detail {
            Detail::Full => EarlyExit::default(),
            Detail::Lean(exit) => exit,
        };
        let tr = run_emt_until(&sc.system, &sc.emt, &sc.events, &solver, exit, &sc.settle)
            .map_err(|e| sim_error(sc, e))?;
        let a = analyse(&tr, &sc.settle, t_first);
        (tr, a)
    } else if sc.integration.method == Method::Dopri5 {
        let tol = tolerances(sc);
        let (rows, exit) = match detail {
            Detail::Full => (Some(sc.outputs.trace_interval_s), EarlyExit::default()),
            Detail::Lean(exit) => (None, exit),
        };
        let clocked = clocked_relays(sc, Evaluation::EventDriven);
        let kinds: Vec<SchemeKind> = clocked.iter().map(|(k, _)| *k).collect();
        let opts = AdaptiveOptions {
            tol,
            rows_s: rows,
            settle: sc.settle,
            exit,
            max_steps: gfmswing_sim::adaptive::MAX_STEPS,
        };
        let mut feed = RelayFeed::new(
            clocked.into_iter().map(|(_, r)| r).collect(),
            sc.relay.processing_interval_s,
        );
        let out = run_phasor_adaptive(&sc.system, &sc.events, &sc.solver, &opts, &mut |v| {
            feed.push(v);
            true
        })
        .map_err(|e| sim_error(sc, e))?;
        relays = kinds
            .into_iter()
            .zip(feed.finish())
            .map(|(k, r)| (k, r.finish()))
            .collect();
        (out.trace, out.analysis)
    } else {
        let full = run_phasor(&sc.system, &sc.events, &sc.solver).map_err(|e| sim_error(sc, e))?;
        let a = analyse(&full, &sc.settle, t_first);
        let interval = sc.relay.processing_interval_s;
        relays = sc
            .scheme_list()
            .into_iter()
            .map(|k| (k, relay_on_trace(&sc.relay.with_scheme(k), interval, &full)))
            .collect();
        let tr = match detail {
            Detail::Full if sc.outputs.trace_interval_s > sc.solver.step_s * (1.0 + 1e-9) => {
                full.select(&full.decimated_rows(sc.outputs.trace_interval_s))
            }
            _ => full,
        };
        (tr, a)
    };
    let truth = ground_truth(&analysis, &sc.events);
    // Quasi-static runs feed the relay phasors on its own clock; EMT runs feed it sampled
    // waveforms through its DFT front end, whose one-cycle window also widens the fault
    // window by a cycle.
    let window = if emt {
        let cycle = 1.0 / sc.relay.f_nominal_hz;
        fault_window(&sc.events).map(|(a, b)| (a, b + cycle))
    } else {
        fault_window(&sc.events)
    };
    if emt {
        let rec = sampled_from_trace(&trace, sc.relay.f_nominal_hz, sc.relay.samples_per_cycle);
        relays = sc
            .scheme_list()
            .into_iter()
            .map(|k| (k, run_samples(&sc.relay.with_scheme(k), &rec)))
            .collect();
    }
    let schemes: Vec<SchemeRun> = relays
        .into_iter()
        .map(|(scheme, relay)| {
            let verdict = verdict(truth, &relay, window);
            SchemeRun {
                scheme,
                relay,
                verdict,
            }
        })
        .collect();
    let (relay, verdict) = (schemes[0].relay.clone(), schemes[0].verdict);
    let summary = match detail {
        Detail::Full => summary(sc, &trace, &analysis, truth, &schemes),
        Detail::Lean(_) => Value::Null,
    };
    Ok(RunResult {
        trace,
        analysis,
        truth,
        relay,
        verdict,
        schemes,
        summary,
    })
}

fn summary(
    sc: &Scenario,
    tr: &Trace,
    a: &Analysis,
    truth: GroundTruth,
    schemes: &[SchemeRun],
) -> Value {
    let mut relay_json = scheme_json(
        schemes[0].scheme,
        &schemes[0].relay,
        Some(schemes[0].verdict),
    );
    relay_json["settings"] = json!(sc.relay_source);
    // The resolved scenario as run: `--scheme` may have replaced the file's scheme.
    let mut scenario_json = sc.resolved.to_json();
    if let Some(x) = scenario_json.pointer_mut("/relay/psb/scheme") {
        *x = json!(schemes[0].scheme.name());
    }
    let theory = theory_of(sc);
    let deviation = theory_deviation(tr, &theory, &sc.events);
    json!({
        "gfmswing_version": crate::version(),
        "scenario_file": sc.file,
        "name": sc.name,
        "fidelity": sc.fidelity,
        "strategy": sc.strategy().name(),
        "line_reading": sc.system.reading.name(),
        "stable": a.stable,
        "settled": a.settled,
        "pole_slips": a.pole_slips,
        "first_slip_s": a.first_slip_s,
        "max_delta_deg": a.max_delta_deg,
        "min_delta_deg": a.min_delta_deg,
        "final_delta_deg": a.final_delta_deg,
        "delta0_deg": tr.delta.first().map(|d| d.to_degrees()),
        "max_i_pu": a.max_i_pu,
        "theory_deviation_pu": deviation,
        "ground_truth": truth,
        "relay": relay_json,
        "schemes": schemes
            .iter()
            .map(|s| scheme_json(s.scheme, &s.relay, Some(s.verdict)))
            .collect::<Vec<_>>(),
        "rows": tr.len(),
        "scenario": scenario_json,
    })
}

/// Rows within this time after a switching event are left out of `theory_deviation_pu`: they
/// hold the network's electromagnetic transient (EMT) or the PI's step response, which no
/// quasi-static trajectory describes.
pub const DEVIATION_SKIP_S: f64 = 0.1;

/// Trajectory deviations are measured where |Z_app| is below this (the blinders reach 1.9 pu).
pub const DEVIATION_REGION_PU: f64 = 3.0;

/// `theory_deviation_pu`: the largest distance between the simulated apparent impedance and
/// the closed-form one at the same δ, over rows where the VI acts, no fault is applied, and
/// no switching happened in the last [`DEVIATION_SKIP_S`].
pub fn theory_deviation(tr: &Trace, theory: &Trajectory, events: &[Event]) -> f64 {
    trajectory_deviation(tr, theory, events, true)
}

/// As [`theory_deviation`], over every unfaulted row outside the switching windows when
/// `vi_only` is false (how well the whole trajectory follows theory), and only where
/// |Z_app| < [`DEVIATION_REGION_PU`] (the relay's region; near δ = 0 Z_app runs to infinity
/// and a tiny difference in δ is a large one in Z).
pub fn trajectory_deviation(
    tr: &Trace,
    theory: &Trajectory,
    events: &[Event],
    vi_only: bool,
) -> f64 {
    let breaks: Vec<f64> = events.iter().flat_map(|e| e.breakpoints()).collect();
    (0..tr.len())
        .filter(|&k| (!vi_only || tr.z_vi[k].norm() > 0.0) && !tr.faulted[k])
        .filter(|&k| {
            !breaks
                .iter()
                .any(|b| tr.t[k] >= *b && tr.t[k] < b + DEVIATION_SKIP_S)
        })
        .filter(|&k| tr.z_app(k).norm() < DEVIATION_REGION_PU)
        .map(|k| (tr.z_app(k) - theory.point(tr.delta[k]).z_app).norm())
        .fold(0.0_f64, f64::max)
}

/// The closed-form trajectory of the scenario's own strategy.
pub fn theory_of(sc: &Scenario) -> Trajectory {
    Trajectory::new(
        sc.system.network,
        sc.system.e_ref_pu,
        sc.strategy(),
        &sc.limiters,
        sc.x_d_prime,
    )
}

/// Bus-B phasors in the nominal-frequency frame: `X·e^{j(δ+θ_g)}` (see `Trace`).
pub fn nominal_frame(tr: &Trace) -> (Vec<Complex64>, Vec<Complex64>) {
    (0..tr.len())
        .map(|k| {
            let r = Complex64::from_polar(1.0, tr.delta[k] + tr.theta_g[k]);
            (tr.v_b[k] * r, tr.i_line[k] * r)
        })
        .unzip()
}

/// Three-phase samples for the relay from an EMT trace recorded at the relay's sampling
/// instants: one sample per row on the grid `k/(f_n N)` (at an event instant, the row after
/// switching), `x_a(t) = √2 Re(X e^{jω_n t})`, b and c at ∓120°.
pub fn sampled_from_trace(tr: &Trace, f_nominal_hz: f64, samples_per_cycle: u32) -> SampledRecord {
    let dt = 1.0 / (f_nominal_hz * samples_per_cycle as f64);
    let (v, i) = nominal_frame(tr);
    let wn = 2.0 * std::f64::consts::PI * f_nominal_hz;
    let a = Complex64::from_polar(1.0, -2.0 * std::f64::consts::PI / 3.0);
    let mut rec = SampledRecord {
        t0_s: tr.t.first().copied().unwrap_or(0.0),
        dt_s: dt,
        ..SampledRecord::default()
    };
    let mut last_k: Option<i64> = None;
    for k in 0..tr.len() {
        let n = (tr.t[k] / dt).round();
        if (tr.t[k] - n * dt).abs() > 1e-9 * dt.max(1.0) {
            continue;
        }
        let n = n as i64;
        let rot = Complex64::from_polar(std::f64::consts::SQRT_2, wn * tr.t[k]);
        let (vx, ix) = (v[k] * rot, i[k] * rot);
        let vals = [
            vx.re,
            (vx * a).re,
            (vx * a.conj()).re,
            ix.re,
            (ix * a).re,
            (ix * a.conj()).re,
        ];
        if last_k == Some(n) {
            // The post-switching row replaces the pre-switching one at an event instant.
            for (col, x) in rec.channels_mut().into_iter().zip(vals) {
                if let Some(last) = col.last_mut() {
                    *last = x;
                }
            }
            continue;
        }
        last_k = Some(n);
        for (col, x) in rec.channels_mut().into_iter().zip(vals) {
            col.push(x);
        }
    }
    rec
}
