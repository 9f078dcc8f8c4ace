//! The relay as a device with its own clock (docs/relay.md §2.5).
//!
//! A numerical relay runs its logic at fixed processing instants `t_k = k·Δ`
//! (`relay.processing_interval_s`), whatever produced the signal. [`ClockedRelay`] is fed a
//! continuous measurement — a closure giving the bus voltage and line current phasors at any
//! time, e.g. the phasor engine's dense output — and looks at the instants of each span it is
//! advanced over.
//!
//! **Event-driven evaluation.** Between processing instants the relay's state changes only
//! when a membership changes (a blinder quadrilateral, the blinder axis that decides the
//! side, a zone's circle) or a timer runs out ([`Relay::next_deadline`]). So a run of
//! instants may be skipped when
//!
//! 1. no timer runs out before its last instant, and
//! 2. the measurement provably keeps every membership: at five probes spread over the run
//!    (its first and last instant and three between), `max|z_p − z_ref| + g < m(z_ref)`,
//!    with `z_ref` the measurement at the last evaluated instant, `g` the largest distance
//!    between consecutive probes (how far the path may stray between them) and `m` the
//!    relay's distance to its nearest boundary ([`Relay::margin`], exact for circles and
//!    lines) — or, for a path that travels further, `m(z_ref) > g` and `m(z_p) > g` at
//!    every probe (a chain of boundary-free discs, each overlapping the next, holds the
//!    path in `z_ref`'s region; [`path_keeps`]). No measurement (`None`) at `z_ref` and at
//!    every probe keeps everything too.
//!    A memory-polarised relay also needs the voltage to keep its side of the memory
//!    threshold: the same test on the voltage's magnitude against [`Relay::voltage_margin`];
//!    the voltage at the run's last instant then refreshes its memory ([`Relay::remember`]),
//!    as evaluating every instant would.
//!
//! **Resolution.** The certificate takes every point of the path to lie within `g` of some
//! probe: true of a path the probes resolve, not of one with faster content (a 28 rad/s
//! component probed 250 ms apart aliases into a slow path, and a 33-ms visit of a zone was
//! skipped: the proptest's seed in `proptest-regressions/clock.txt`). The phasor engine's
//! error control resolves the path at its steps (DOPRI5 at the default tolerances takes
//! `ω·h` ≈ 0.1 on an oscillation), so the probes are held to the steps: a run is halved
//! until no gap between consecutive probes holds more than [`MAX_ENDS_PER_GAP`] step ends
//! ([`ClockedRelay::advance_over_steps`]; a gap then spans at most five steps, about half a
//! radian of the fastest oscillation), and a run that cannot be so held leaves its instants
//! to be looked at one by one.
//!
//! Runs are tried at a length that doubles after a success and halves after a failure
//! (at least [`MIN_RUN`] instants); a failed run longer than that is tried again at once
//! from the same instant at half its length (the probes already measured are reused), and
//! a span too short for [`MIN_RUN`] is tried whole from [`SHORT_RUN`] instants. An instant
//! outside such a run (one of a failed shortest run, or of a span shorter than
//! [`SHORT_RUN`]) is measured on its own and
//! skipped when it keeps the memberships exactly, `|z − z_ref| < m(z_ref)`, else evaluated.
//! A skipped instant's memberships are the relay's, so the latest one becomes the reference
//! (a rebase) before a run is tried and when a single instant fails against the older
//! reference. An instant that is evaluated is processed exactly as
//! [`Evaluation::EveryInstant`] would, so the event log equals the one of evaluating every
//! instant (tested on random trajectories).
//!
//! **Rate schemes.** The schemes that estimate rates from every sample (continuous, SCV)
//! see every instant (their deadline is `−∞`) while they supervise: inside their region, or
//! with anything pending (a swing being timed, a pass armed, a jump or fault just seen).
//! Outside it with nothing pending (quiet) a step changes nothing but their rate history and
//! PSB's reset timer, so they are skipped like the others ([`Relay::next_deadline_replaying`]).
//! Before the first step after a skip that reads the history (an instant inside the region:
//! [`Relay::reads_history`]), the samples of the `⌈history_s/Δ⌉ + 1` instants before it are
//! measured again and replayed ([`Relay::replay_vi`]): the history is then exactly the one
//! of evaluating every instant, since the rates reach no further back than
//! [`Relay::history_s`] (tested). `measure` may therefore be asked for instants up to
//! [`ClockedRelay::lookback_s`] before those of the span being advanced over.
//!
//! **Where an instant falls.** `advance(t_end, closed, ..)` processes the instants not yet
//! processed with `t_k < t_end` (`t_k ≤ t_end` when `closed`); an instant within `1e-9·Δ`
//! of `t_end` counts as at it. The phasor engine advances over each dense step and leaves an
//! instant at an event time to the step after the switching, so the relay sees the
//! post-event conditions there.

use num_complex::Complex64;

use crate::frontend::impedance;
use crate::impedance::magnitude;
use crate::relay::{Relay, RelayOutcome};
use crate::scheme::TIME_EPS_S;
use crate::settings::RelaySettings;

/// Which processing instants the relay evaluates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Evaluation {
    /// Every instant (the reference).
    EveryInstant,
    /// Only the instants at which something can change (module docs).
    EventDriven,
}

/// The shortest run of instants the event-driven relay tries to skip.
pub const MIN_RUN: u64 = 16;
/// The shortest run tried in a span too short for [`MIN_RUN`] (five probes for eight
/// instants or more).
pub const SHORT_RUN: u64 = 8;
/// The most step ends a gap between consecutive probes may hold: the gap then spans at most
/// `MAX_ENDS_PER_GAP + 1` of the engine's steps, each of which resolves the path.
pub const MAX_ENDS_PER_GAP: usize = 4;
/// The longest run tried at once.
const MAX_RUN: u64 = 1 << 20;

/// How many instants the clocked relay evaluated, skipped, and probed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ClockStats {
    pub evaluated: u64,
    pub skipped: u64,
    pub probes: u64,
    /// Samples fed to a rate scheme's history again before a step that reads it.
    pub replayed: u64,
}

/// A [`Relay`] on its own processing clock (module docs).
#[derive(Debug, Clone)]
pub struct ClockedRelay {
    relay: Relay,
    interval: f64,
    mode: Evaluation,
    next: u64,
    /// The reference: the measurement at the last evaluated instant, or at a later skipped
    /// one after a rebase (`None`: nothing evaluated yet).
    z_ref: Option<Option<Complex64>>,
    /// The voltage there.
    v_ref: Complex64,
    /// The relay's margin at `z_ref` (`NaN`: not yet computed).
    m_ref: f64,
    /// The measurement and voltage at the latest instant skipped since, whose memberships
    /// are certified to be `z_ref`'s: the next test may start from it (a rebase).
    latest: Option<(Option<Complex64>, Complex64)>,
    /// [`Relay::next_deadline_replaying`] since the last evaluated instant (`NaN`: not yet
    /// asked).
    deadline: f64,
    run: u64,
    one_by_one: u64,
    /// The probes' measurements not yet used, `(instant, (V, I))`: a failed run's serve the
    /// next try and the instants looked at one by one, and the measurement of an instant is
    /// the same whenever it is taken (within one `advance`).
    probed: Vec<(u64, (Complex64, Complex64))>,
    /// How many instants before a step a rate scheme's history reaches (0: none).
    history_n: u64,
    /// The last instant skipped: the rate history misses it (`None`: complete).
    skipped_upto: Option<u64>,
    stats: ClockStats,
}

impl ClockedRelay {
    /// A relay looking at `k·interval_s`, k = 0, 1, … (`interval_s` must be positive and
    /// finite; the scenario checks it).
    pub fn new(settings: &RelaySettings, interval_s: f64, mode: Evaluation) -> ClockedRelay {
        let relay = Relay::new(settings);
        let h = relay.history_s();
        ClockedRelay {
            history_n: if h > 0.0 {
                (h / interval_s).ceil() as u64 + 1
            } else {
                0
            },
            skipped_upto: None,
            relay,
            interval: interval_s,
            mode,
            next: 0,
            z_ref: None,
            v_ref: Complex64::default(),
            m_ref: f64::NAN,
            latest: None,
            deadline: f64::NAN,
            run: MIN_RUN,
            one_by_one: 0,
            probed: Vec::new(),
            stats: ClockStats::default(),
        }
    }

    /// How long before the first instant not yet processed [`ClockedRelay::advance`] may
    /// ask `measure` for (a rate scheme's history replayed; 0: never).
    pub fn lookback_s(&self) -> f64 {
        if self.history_n == 0 {
            0.0
        } else {
            (self.history_n + 1) as f64 * self.interval
        }
    }

    /// The processing instant `k`.
    #[inline]
    pub fn time(&self, k: u64) -> f64 {
        k as f64 * self.interval
    }

    /// The last instant to process when advancing to `t_end`.
    fn last_index(&self, t_end: f64, closed: bool) -> Option<u64> {
        if !(t_end.is_finite() && t_end >= 0.0) {
            return None;
        }
        let eps = 1e-9 * self.interval;
        let mut k = (t_end / self.interval).floor() as u64 + 1;
        // Down to the last instant inside the span (the division may be off by one).
        loop {
            let t = self.time(k);
            let inside = if closed {
                t <= t_end + eps
            } else {
                t < t_end - eps
            };
            if inside {
                return Some(k);
            }
            if k == 0 {
                return None;
            }
            k -= 1;
        }
    }

    /// The first instant at which a deadline `dl` fires (`t_k ≥ dl − 1 ns`).
    fn first_at_or_after(&self, dl: f64) -> u64 {
        if dl == f64::INFINITY {
            return u64::MAX;
        }
        let target = dl - TIME_EPS_S;
        if target.is_nan() || target <= self.time(self.next) {
            return self.next;
        }
        let mut k = ((target / self.interval).ceil() as u64).max(self.next);
        while k > self.next && self.time(k - 1) >= target {
            k -= 1;
        }
        while self.time(k) < target {
            k += 1;
        }
        k
    }

    /// Process the instants up to `t_end` (module docs), measuring `(V, I)` with `measure`,
    /// which must give the same `(V, I)` whenever it is asked for the same time (a failed
    /// run's probes are reused for the instants looked at next) and may be asked for
    /// instants up to [`ClockedRelay::lookback_s`] before the first one not yet processed
    /// (a rate scheme's skipped samples, replayed): the values those were processed with.
    ///
    /// The span is taken as one step of the engine: a run may put its probes anywhere in it.
    /// Over several steps use [`ClockedRelay::advance_over_steps`].
    pub fn advance(
        &mut self,
        t_end: f64,
        closed: bool,
        measure: &mut impl FnMut(f64) -> (Complex64, Complex64),
    ) {
        self.advance_over_steps(&[t_end], closed, measure);
    }

    /// [`ClockedRelay::advance`] up to the last of `step_ends`, the ends of the engine's steps
    /// the span is made of (in time order; earlier ones are ignored): the path is taken to
    /// be resolved by each step, so no gap between consecutive probes of a run may hold more
    /// than [`MAX_ENDS_PER_GAP`] step ends (module docs).
    pub fn advance_over_steps(
        &mut self,
        step_ends: &[f64],
        closed: bool,
        measure: &mut impl FnMut(f64) -> (Complex64, Complex64),
    ) {
        let Some(&t_end) = step_ends.last() else {
            return;
        };
        let breaks = &step_ends[..step_ends.len() - 1];
        let Some(last) = self.last_index(t_end, closed) else {
            return;
        };
        while self.next <= last {
            if self.mode == Evaluation::EventDriven && self.z_ref.is_some() {
                if self.deadline.is_nan() {
                    self.deadline = self.relay.next_deadline_replaying();
                }
                let fire = self.first_at_or_after(self.deadline);
                // Candidates to skip: next ..= stop, all before the deadline.
                if fire > self.next {
                    let stop = last.min(fire - 1);
                    let run = (self.one_by_one == 0 && stop + 1 - self.next >= SHORT_RUN)
                        .then(|| self.resolved_run(stop.min(self.next + self.run - 1), breaks))
                        .flatten();
                    if let Some(b) = run {
                        self.rebase();
                        match self.keeps_memberships(self.next, b, measure) {
                            Ok(()) => {
                                self.stats.skipped += b + 1 - self.next;
                                self.skipped_upto = Some(b);
                                self.next = b + 1;
                                self.run = (self.run * 2).min(MAX_RUN);
                                continue;
                            }
                            Err(first) => {
                                // Half the run tried (which the steps' resolution may
                                // have made shorter than `run`).
                                let tried = b + 1 - self.next;
                                self.run = (tried / 2).max(MIN_RUN);
                                if tried > MIN_RUN {
                                    // A shorter run from the same instant at once (its
                                    // probes' measurements are kept): most failed runs
                                    // change nothing in their first half.
                                    continue;
                                }
                                self.one_by_one = tried;
                                // The first probe is this instant's measurement.
                                self.look_at(first, measure);
                                continue;
                            }
                        }
                    }
                    // Too few instants before the deadline or the span's end for a run, or
                    // just after a failed one: this instant alone, on its own measurement.
                    let vi = self.measurement(measure);
                    self.look_at(vi, measure);
                    continue;
                }
            }
            let vi = self.measurement(measure);
            self.evaluate_with(vi, measure);
        }
        self.probed.clear();
    }

    /// The run `next..=b` shortened (halved) until no gap between consecutive probes holds
    /// more than [`MAX_ENDS_PER_GAP`] of `breaks` (the steps resolve the path, the probes then
    /// do), if that leaves [`SHORT_RUN`] instants.
    fn resolved_run(&self, mut b: u64, breaks: &[f64]) -> Option<u64> {
        let a = self.next;
        // The step ends after instant `a`, in order: each gap's are counted in one pass.
        let first = breaks.partition_point(|&x| x <= self.time(a));
        let resolved = |b: u64| {
            let mut j = first;
            probes(a, b).windows(2).all(|w| {
                let (lo, hi) = (self.time(w[0]), self.time(w[1]));
                let mut n = 0;
                while j < breaks.len() && breaks[j] < hi {
                    n += usize::from(breaks[j] > lo);
                    j += 1;
                    if n > MAX_ENDS_PER_GAP {
                        return false;
                    }
                }
                true
            })
        };
        while !resolved(b) {
            let half = a + (b - a) / 2;
            if half + 1 - a < SHORT_RUN {
                return None;
            }
            b = half;
        }
        Some(b)
    }

    /// The measurement at instant `next` (from the probes when one was taken there).
    fn measurement(
        &mut self,
        measure: &mut impl FnMut(f64) -> (Complex64, Complex64),
    ) -> (Complex64, Complex64) {
        let k = self.next;
        match self.probed.iter().position(|p| p.0 == k) {
            Some(j) => self.probed.swap_remove(j).1,
            None => measure(self.time(k)),
        }
    }

    /// Instant `next`, before its deadline, on its measurement `(v, i)`: skipped when it
    /// keeps every membership of the reference (the last evaluated instant, or a skipped one
    /// after a rebase) — the certificate of rule 2
    /// with one probe at the instant itself, exact there (no path between probes to bound:
    /// `|z − z_ref| < m(z_ref)`, and the voltage's magnitude on its side) — else evaluated.
    fn look_at(
        &mut self,
        (v, i): (Complex64, Complex64),
        measure: &mut impl FnMut(f64) -> (Complex64, Complex64),
    ) {
        let z = impedance(v, i);
        let keeps = self.instant_keeps(z, v)
            || (self.latest.is_some() && {
                self.rebase();
                self.instant_keeps(z, v)
            });
        if keeps {
            self.relay.remember(v);
            self.latest = Some((z, v));
            self.stats.skipped += 1;
            self.skipped_upto = Some(self.next);
            self.one_by_one = self.one_by_one.saturating_sub(1);
            self.next += 1;
        } else {
            self.evaluate_with((v, i), measure);
        }
    }

    /// Does a measurement `z` with voltage `v` keep the memberships of `z_ref` (exactly:
    /// `|z − z_ref| < m(z_ref)`, the voltage's magnitude on its side of the memory
    /// threshold)?
    fn instant_keeps(&mut self, z: Option<Complex64>, v: Complex64) -> bool {
        let Some(z_ref) = self.z_ref else {
            return false;
        };
        let vm = self.relay.voltage_margin(self.v_ref);
        let side = vm == f64::INFINITY || (magnitude(v) - magnitude(self.v_ref)).abs() < vm;
        side && match (z_ref, z) {
            (None, None) => true,
            (Some(zr), Some(z)) => magnitude(z - zr) < self.margin_ref(zr),
            _ => false,
        }
    }

    /// Take the latest skipped instant as the reference: its memberships are the relay's
    /// (certified when it was skipped), and the path from it is shorter than from the last
    /// evaluated instant.
    fn rebase(&mut self) {
        if let Some((z, v)) = self.latest.take() {
            self.z_ref = Some(z);
            self.v_ref = v;
            self.m_ref = f64::NAN;
        }
    }

    /// The relay's margin at the reference `zr`, computed once per reference.
    fn margin_ref(&mut self, zr: Complex64) -> f64 {
        if self.m_ref.is_nan() {
            self.m_ref = self.relay.margin(zr);
        }
        self.m_ref
    }

    /// Evaluate the relay at instant `next` on its measurement `(v, i)`, first replaying
    /// the rate history when an instant within it was skipped and the step reads it.
    fn evaluate_with(
        &mut self,
        (v, i): (Complex64, Complex64),
        measure: &mut impl FnMut(f64) -> (Complex64, Complex64),
    ) {
        let k = self.next;
        if let Some(s) = self.skipped_upto {
            if s + self.history_n < k {
                self.skipped_upto = None;
            } else if self.relay.reads_history(v, i) {
                let a = k.saturating_sub(self.history_n);
                let interval = self.interval;
                self.relay.replay_vi((a..k).map(|j| {
                    let t = j as f64 * interval;
                    let (v, i) = measure(t);
                    (t, v, i)
                }));
                self.stats.replayed += k - a;
                self.skipped_upto = None;
            }
        }
        let t = self.time(k);
        self.relay.step_vi(t, v, i);
        self.z_ref = Some(impedance(v, i));
        self.m_ref = f64::NAN;
        self.latest = None;
        self.deadline = f64::NAN;
        self.v_ref = v;
        self.stats.evaluated += 1;
        self.one_by_one = self.one_by_one.saturating_sub(1);
        self.next += 1;
    }

    /// The certificate of the module docs over instants `a..=b`; when it fails, the
    /// measurement at `a` (the first probe).
    fn keeps_memberships(
        &mut self,
        a: u64,
        b: u64,
        measure: &mut impl FnMut(f64) -> (Complex64, Complex64),
    ) -> Result<(), (Complex64, Complex64)> {
        let z_ref = self.z_ref.unwrap_or(None);
        let probes = probes(a, b);
        // The instants before this run are done with; a failed run's probes serve the next
        // try and the instants looked at one by one.
        self.probed.retain(|p| p.0 >= a);
        let mut vis = [(Complex64::default(), Complex64::default()); 5];
        for (vi, &k) in vis.iter_mut().zip(&probes) {
            *vi = match self.probed.iter().find(|p| p.0 == k) {
                Some(p) => p.1,
                None => {
                    let m = measure(self.time(k));
                    self.probed.push((k, m));
                    m
                }
            };
        }
        let first = vis[0];
        let zs = vis.map(|(v, i)| impedance(v, i));
        let vs = vis.map(|(v, _)| v);
        self.stats.probes += 5;
        let relay = &self.relay;
        let m_ref = &mut self.m_ref;
        let ok = path_keeps(
            (z_ref, |z| {
                if m_ref.is_nan() {
                    *m_ref = relay.margin(z);
                }
                *m_ref
            }),
            |z| relay.margin(z),
            (self.v_ref, relay.voltage_margin(self.v_ref)),
            &zs,
            &vs,
        );
        if ok {
            self.relay.remember(vs[4]);
            self.latest = Some((zs[4], vs[4]));
            self.probed.retain(|p| p.0 > b);
            Ok(())
        } else {
            Err(first)
        }
    }

    /// The relay so far.
    pub fn relay(&self) -> &Relay {
        &self.relay
    }

    /// The counts of evaluated, skipped and probed instants.
    pub fn stats(&self) -> ClockStats {
        self.stats
    }

    /// The relay's outcome.
    pub fn finish(self) -> RelayOutcome {
        self.relay.finish()
    }
}

/// The five probes of the run `a..=b`: its ends and three between.
fn probes(a: u64, b: u64) -> [u64; 5] {
    let n = b - a;
    [a, a + n / 4, a + n / 2, a + 3 * n / 4, b]
}

/// The certificate of the module docs (rule 2): the measurements `zs` and voltages `vs` at
/// the probes of a run, in time order, keep every membership of a relay last evaluated at
/// `(z_ref, v_ref)`. With `g` the largest step between consecutive probes (from `z_ref` to
/// the first, then probe to probe) — every point of the path is taken to lie within `g` of
/// some probe — either `max|z_p − z_ref| + g < m(z_ref)` (the whole path inside the
/// boundary-free disc around `z_ref`; `m` is the relay's margin, `z_margin` at `z_ref`,
/// `p_margin` elsewhere), or every probe's own disc and `z_ref`'s reach beyond `g`:
/// `m(z_ref) > g` and `m(z_p) > g` for every probe (the path then stays in a chain of
/// boundary-free discs, each overlapping the next, so in `z_ref`'s connected region: a path
/// that travels far from `z_ref` but keeps away from every boundary keeps its
/// memberships). The same on the voltage's magnitude against `v_margin` (`+∞`: no memory
/// threshold to keep) with the first form; no measurement at `z_ref` needs none at every
/// probe. Anything not finite fails it.
pub fn path_keeps(
    (z_ref, z_margin): (Option<Complex64>, impl FnOnce(Complex64) -> f64),
    mut p_margin: impl FnMut(Complex64) -> f64,
    (v_ref, v_margin): (Complex64, f64),
    zs: &[Option<Complex64>],
    vs: &[Complex64],
) -> bool {
    /// `(max|p − r|, max gap)` along `r, p_1, p_2, …`.
    fn spread(r: Complex64, ps: impl Iterator<Item = Complex64>) -> (f64, f64) {
        let (mut far, mut gap, mut prev) = (0.0_f64, 0.0_f64, r);
        for p in ps {
            far = far.max(magnitude(p - r));
            gap = gap.max(magnitude(p - prev));
            prev = p;
        }
        (far, gap)
    }
    // The threshold is on the voltage's magnitude, so its spread is too (a phasor that
    // turns, as the whole network's frequency drifts, keeps its side). A non-finite
    // voltage (NaN: not `<`) is evaluated.
    let mag = |v: Complex64| Complex64::new(magnitude(v), 0.0);
    let (v_far, v_gap) = spread(mag(v_ref), vs.iter().map(|v| mag(*v)));
    let keeps_side = v_far + v_gap < v_margin;
    if v_margin < f64::INFINITY && !keeps_side {
        return false;
    }
    match z_ref {
        None => zs.iter().all(Option::is_none),
        Some(zr) => {
            if !zs.iter().all(Option::is_some) {
                return false;
            }
            let (far, gap) = spread(zr, zs.iter().flatten().copied());
            let m = z_margin(zr);
            far + gap < m || (m > gap && zs.iter().flatten().all(|p| p_margin(*p) > gap))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::characteristic::{Characteristic, Polarisation};
    use crate::settings::SchemeKind;
    use proptest::prelude::*;
    use std::f64::consts::PI;

    /// A smooth impedance path as (V, I) with I = 1: a centre, a drift and two rotating
    /// components, optionally a jump (a fault) at `t_jump`.
    #[derive(Debug, Clone)]
    struct Path {
        c: Complex64,
        drift: Complex64,
        a: [(f64, f64, f64); 2],
        jump: Option<(f64, Complex64)>,
        /// From `t0` for `dt`: both phasors times `0.02·e^{jφ}` (the voltage below the memory
        /// threshold at an unchanged impedance, the current turned).
        dip: Option<(f64, f64, f64)>,
        /// Both phasors turn at this rate, rad/s (the impedance does not see it; a memory
        /// of an older voltage points elsewhere).
        rot: f64,
    }

    impl Path {
        /// The longest step an engine's error control would take on this path: its fastest
        /// rotating component turns by at most 0.25 rad a step (DOPRI5 at the default
        /// tolerances takes `ω·h` ≈ 0.1 on an oscillation: these steps are 2.5 times coarser).
        fn step(&self) -> f64 {
            let w = self
                .a
                .iter()
                .filter(|c| c.0 > 0.0)
                .map(|c| c.1)
                .fold(self.rot, f64::max);
            if w > 0.0 {
                0.25 / w
            } else {
                f64::INFINITY
            }
        }

        /// The ends of the steps from `t0` to `t1`: at most [`Path::step`] long, one ending
        /// at the jump (an engine's switching event).
        fn steps(&self, t0: f64, t1: f64) -> Vec<f64> {
            let h = self.step();
            let n = if h.is_finite() {
                ((t1 - t0) / h).ceil().max(1.0) as usize
            } else {
                1
            };
            let mut v: Vec<f64> = (1..=n)
                .map(|k| t0 + (t1 - t0) * k as f64 / n as f64)
                .collect();
            if let Some((tj, _)) = self.jump {
                if tj > t0 && tj < t1 {
                    v.push(tj);
                    v.sort_by(f64::total_cmp);
                }
            }
            *v.last_mut().expect("n ≥ 1") = t1;
            v
        }

        fn at(&self, t: f64) -> (Complex64, Complex64) {
            let mut z = self.c + self.drift * t;
            for (amp, w, ph) in self.a {
                z += Complex64::from_polar(amp, w * t + ph);
            }
            if let Some((tj, dz)) = self.jump {
                if t >= tj {
                    z += dz;
                }
            }
            let turn = Complex64::from_polar(1.0, self.rot * t);
            match self.dip {
                Some((t0, dt, phi)) if t >= t0 && t < t0 + dt => {
                    let g = Complex64::from_polar(0.02, phi) * turn;
                    (z * g, g)
                }
                _ => (z * turn, turn),
            }
        }
    }

    fn run(
        settings: &RelaySettings,
        path: &Path,
        ends: &[f64],
        mode: Evaluation,
    ) -> (RelayOutcome, ClockStats) {
        let mut r = ClockedRelay::new(settings, 0.001, mode);
        let n = ends.len();
        let mut t0 = 0.0;
        for (j, &te) in ends.iter().enumerate() {
            r.advance_over_steps(&path.steps(t0, te), j + 1 == n, &mut |t| path.at(t));
            t0 = te;
        }
        let st = r.stats();
        (r.finish(), st)
    }

    fn settings(scheme: SchemeKind) -> RelaySettings {
        RelaySettings {
            scheme,
            ..RelaySettings::default()
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]
        /// Event-driven evaluation gives the event log of evaluating every instant, for
        /// every scheme, on random smooth paths through the blinders and zones (swings that
        /// slip, swings that turn back, paths that stop near a boundary, jumps), advanced
        /// over random spans (the engine's hand-overs), each made of steps that resolve the
        /// path as an engine's error control would ([`Path::step`]; a path with content
        /// faster than the probes' spacing is not one the certificate can hold).
        #[test]
        fn event_driven_equals_every_instant(
            cr in -1.0f64..2.5, cx in -0.2f64..1.2,
            dr in -0.6f64..0.6, dx in -0.1f64..0.1,
            a1 in 0.0f64..1.5, w1 in 0.1f64..8.0, p1 in 0.0f64..(2.0 * PI),
            a2 in 0.0f64..0.3, w2 in 1.0f64..30.0, p2 in 0.0f64..(2.0 * PI),
            jump in proptest::option::of((0.2f64..2.5, -0.8f64..0.8, -0.8f64..0.8)),
            cuts in proptest::collection::vec(0.0005f64..0.4, 1..40),
            scheme in 0usize..4,
            memory in proptest::bool::ANY,
            rot in 0.0f64..20.0,
            dip in proptest::option::of((0usize..40, 1usize..10, 0.0f64..(2.0 * PI))),
        ) {
            let mut ends = Vec::new();
            let mut t = 0.0;
            for c in cuts {
                t += c;
                ends.push(t);
            }
            ends.push(t + 1.0);
            // A dip (a fault and its clearing) starts and ends at span ends, as the engine's
            // switching does: the probes see a path continuous inside a span.
            let n = ends.len();
            let dip = dip.map(|(i, j, phi)| {
                let (a, b) = (ends[i.min(n - 1)], ends[(i + j).min(n - 1)]);
                (a, b - a, phi)
            });
            let path = Path {
                c: Complex64::new(cr, cx),
                drift: Complex64::new(dr, dx),
                a: [(a1, w1, p1), (a2, w2, p2)],
                jump: jump.map(|(t, r, x)| (t, Complex64::new(r, x))),
                dip,
                rot,
            };
            let s = RelaySettings {
                polarisation: if memory { Polarisation::Memory } else { Polarisation::SelfPolarised },
                ..settings([SchemeKind::ThreeStep, SchemeKind::Concentric,
                    SchemeKind::Continuous, SchemeKind::Scv][scheme])
            };
            let (every, _) = run(&s, &path, &ends, Evaluation::EveryInstant);
            let (driven, _) = run(&s, &path, &ends, Evaluation::EventDriven);
            prop_assert_eq!(&driven.events, &every.events);
        }
    }

    /// The certificate's two forms, on a margin that is the distance to the line Re z = 0
    /// (one boundary). A path from z_ref = 1 out to 3.5 in steps of 0.5 leaves the disc
    /// around z_ref (m = 1) but keeps every probe's disc beyond the gap: kept, by the
    /// chain of discs. The same path bent to touch Re z = 0.3 (a probe's margin below the
    /// gap) fails, as does a probe on the other side and a gap beyond z_ref's margin.
    #[test]
    fn a_path_clear_of_every_boundary_keeps_its_memberships_far_from_its_reference() {
        let m = |z: Complex64| z.re.abs();
        let inf = f64::INFINITY;
        let v = [Complex64::new(1.0, 0.0); 5];
        let zr = Complex64::new(1.0, 0.0);
        let keeps = |zs: [f64; 5]| {
            let zs = zs.map(|x| Some(Complex64::new(x, 0.0)));
            path_keeps((Some(zr), m), m, (v[0], inf), &zs, &v)
        };
        // Inside the disc around z_ref: the first form.
        assert!(keeps([1.1, 1.2, 1.3, 1.2, 1.1]));
        // Far from z_ref, clear of the boundary: the second.
        assert!(keeps([1.5, 2.0, 2.5, 3.0, 3.5]));
        // A probe closer to the boundary than the gap (0.5): not certified.
        assert!(!keeps([1.5, 1.0, 0.3, 1.0, 1.5]));
        // Across it.
        assert!(!keeps([0.5, 0.0, -0.5, -1.0, -1.5]));
        // A first step beyond z_ref's own margin.
        assert!(!keeps([2.5, 3.0, 3.5, 4.0, 4.5]));
        // The voltage keeps the first form only: a magnitude spread beyond its margin fails.
        let vs = [0.9, 0.95, 1.0, 1.05, 1.1].map(|x| Complex64::new(x, 0.0));
        let zs = [1.1, 1.2, 1.3, 1.2, 1.1].map(|x| Some(Complex64::new(x, 0.0)));
        assert!(!path_keeps((Some(zr), m), m, (v[0], 0.15), &zs, &vs));
        assert!(path_keeps((Some(zr), m), m, (v[0], 0.25), &zs, &vs));
    }

    /// After 5 s at a standing load point (runs grown to 1 024 instants) a jump at a step
    /// end, then 2-ms steps: the hold to the steps cuts each run to 32 instants, and the
    /// first one fails (the jump). The retry is half the run tried (16), not half the run
    /// length: halving the length from 1 024 tried the same 32 instants again, on the same
    /// five probes, until the length came down to them (65 probes after the jump, not 25).
    #[test]
    fn a_failed_run_held_short_by_the_steps_is_retried_at_half_its_own_length() {
        let path = Path {
            c: Complex64::new(2.2, 0.4),
            drift: Complex64::new(0.0, 0.0),
            a: [(0.0, 1.0, 0.0), (0.0, 1.0, 0.0)],
            jump: Some((5.0, Complex64::new(1.5, 0.0))),
            dip: None,
            rot: 0.0,
        };
        let s = settings(SchemeKind::ThreeStep);
        let quiet: Vec<f64> = (1..=5).map(f64::from).collect();
        let after: Vec<f64> = (1..=50).map(|k| 5.0 + 0.002 * f64::from(k)).collect();
        let go = |mode| {
            let mut r = ClockedRelay::new(&s, 0.001, mode);
            r.advance_over_steps(&quiet, false, &mut |t| path.at(t));
            let before = r.stats();
            r.advance_over_steps(&after, true, &mut |t| path.at(t));
            let st = r.stats();
            (r.finish(), before, st)
        };
        let (every, _, _) = go(Evaluation::EveryInstant);
        let (driven, before, st) = go(Evaluation::EventDriven);
        assert_eq!(driven.events, every.events);
        assert_eq!(st.evaluated + st.skipped, 5_101);
        // From the jump on: the failed 32 and 16 (ten probes), the instant at the jump
        // evaluated, then a few short runs over the remaining 99 instants.
        let probes = st.probes - before.probes;
        eprintln!("after the jump: {st:?}, {probes} probes");
        assert!(probes <= 30, "{probes} probes after the jump: {st:?}");
    }

    #[test]
    fn a_standing_measurement_is_looked_at_rarely() {
        // 20 s of a load point far from every boundary: a handful of evaluations.
        let path = Path {
            c: Complex64::new(2.2, 0.4),
            drift: Complex64::new(0.0, 0.0),
            a: [(0.0, 1.0, 0.0), (0.0, 1.0, 0.0)],
            jump: None,
            dip: None,
            rot: 0.0,
        };
        let ends: Vec<f64> = (1..=20).map(f64::from).collect();
        let s = settings(SchemeKind::ThreeStep);
        let (every, all) = run(&s, &path, &ends, Evaluation::EveryInstant);
        let (driven, st) = run(&s, &path, &ends, Evaluation::EventDriven);
        assert_eq!(all.evaluated, 20_001);
        assert_eq!(driven.events, every.events);
        assert!(
            st.evaluated + st.probes < 500,
            "evaluated {} probed {}",
            st.evaluated,
            st.probes
        );
        assert_eq!(st.evaluated + st.skipped, 20_001);
    }

    #[test]
    fn a_zone_timer_fires_at_its_instant_inside_a_skipped_run() {
        // Standing inside Z2 (not Z1) from 0.3 s: Z2 trips at 0.3 + 0.5 s exactly as when
        // every instant is evaluated, although nothing moves.
        let s = settings(SchemeKind::ThreeStep);
        let z2 = s.zones[1].characteristic();
        let z1 = s.zones[0].characteristic();
        let inside = Complex64::from_polar(0.6, 84.29f64.to_radians());
        assert!(z2.contains(inside) && !z1.contains(inside));
        let path = Path {
            c: Complex64::new(2.5, 0.3),
            drift: Complex64::new(0.0, 0.0),
            a: [(0.0, 1.0, 0.0), (0.0, 1.0, 0.0)],
            jump: Some((0.3, inside - Complex64::new(2.5, 0.3))),
            dip: None,
            rot: 0.0,
        };
        let ends = [0.1, 0.3, 5.0];
        let (every, _) = run(&s, &path, &ends, Evaluation::EveryInstant);
        let (driven, st) = run(&s, &path, &ends, Evaluation::EventDriven);
        assert_eq!(driven.events, every.events);
        let trip = driven.first_trip_s.expect("Z2 trips");
        assert!((trip - 0.8).abs() < 1e-9, "{trip}");
        assert!(st.skipped > 4000, "{st:?}");
    }

    #[test]
    fn a_skipped_run_refreshes_the_memory_voltage_as_every_instant_would() {
        // A load point far from every boundary with both phasors turning at 1 rad/s (the
        // impedance stands still, the voltage does not), then at 1.0 s a 20-ms dip to 2 %
        // with the current turned by φ: zone 1's memory comparator is then
        // Re(w·e^{j(φ + Δ)}) with w = (Z_r − Z)·Z*, Δ the angle the voltage turned since the
        // memory was taken. φ puts it 0.05 rad on the non-operating side for the memory of
        // the instant before the dip (Δ = 1 mrad, 21 mrad at the dip's end); the memory of
        // the last evaluated instant (0.49 s older here: Δ ≈ 0.49 rad) would operate.
        let z = Complex64::new(2.2, 0.4);
        let s = RelaySettings {
            polarisation: Polarisation::Memory,
            ..settings(SchemeKind::ThreeStep)
        };
        let zr = s.zones[0].characteristic();
        let Characteristic::Mho { reach } = zr else {
            unreachable!()
        };
        let w = (reach - z) * z.conj();
        let phi = -PI / 2.0 - 0.05 - w.arg();
        let path = Path {
            c: z,
            drift: Complex64::new(0.0, 0.0),
            a: [(0.0, 1.0, 0.0), (0.0, 1.0, 0.0)],
            jump: None,
            dip: Some((1.0, 0.02, phi)),
            rot: 1.0,
        };
        let ends = [0.9, 1.0, 3.0];
        let (every, _) = run(&s, &path, &ends, Evaluation::EveryInstant);
        let (driven, st) = run(&s, &path, &ends, Evaluation::EventDriven);
        assert_eq!(driven.events, every.events);
        assert!(every.zone_trips.is_empty(), "{:?}", every.events);
        assert!(st.skipped > 1000, "{st:?}");
    }

    #[test]
    fn instants_at_a_span_end_belong_to_the_next_span() {
        let s = RelaySettings::default();
        let mut r = ClockedRelay::new(&s, 0.001, Evaluation::EveryInstant);
        let mut seen = Vec::new();
        r.advance(0.003, false, &mut |t| {
            seen.push(t);
            (Complex64::new(2.0, 0.0), Complex64::new(1.0, 0.0))
        });
        assert_eq!(seen.len(), 3, "0, 1, 2 ms: {seen:?}");
        r.advance(0.003, true, &mut |t| {
            seen.push(t);
            (Complex64::new(2.0, 0.0), Complex64::new(1.0, 0.0))
        });
        assert_eq!(seen.len(), 4);
        assert!((seen[3] - 0.003).abs() < 1e-15);
        // Nothing is processed twice.
        r.advance(0.003, true, &mut |_| panic!("already processed"));
    }
}
