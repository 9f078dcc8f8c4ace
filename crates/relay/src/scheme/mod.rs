//! Power-swing blocking (PSB) and out-of-step tripping (OST) schemes (docs/relay.md §4).
//!
//! [`SwingScheme`] is the one place where the scheme is chosen (`psb.scheme`); each variant
//! carries its own state and is stepped once per processing instant with an [`Obs`]: the
//! measured impedance, the voltage and current phasors, and the membership of the three
//! blinder quadrilaterals OUT ⊃ MID ⊃ INN (eq. R4), which every scheme may use as its
//! characteristics.
//!
//! Common to every scheme (so the event log and the verdicts mean the same thing):
//!
//! * **Region events.** Membership of OUT, MID, INN is tested at every step and every change
//!   is logged (`left` innermost first, `entered` outermost first) by the relay, before the
//!   scheme runs. No measurement (`None`, e.g. no current) is outside every region.
//! * **PSB** is reported as `PSB on` / `PSB off`; **OST** as `OST trip`. A detector that
//!   recognises a fault during a swing logs `PSD fault_detected` and drops PSB at once.
//! * **Sides.** OST compares *sides* of an axis: which side of the blinder axis (the line
//!   through the origin at the blinder angle, `r_b` of eq. R2) the point is on, or for the
//!   SCV scheme the sign of the swing-centre voltage. `ost.trip_on = way_in` trips when the
//!   side changes while the scheme is armed; `way_out` when the trajectory leaves the
//!   scheme's outer boundary on the opposite side from where it entered.
//!
//! The zones run after the scheme at the same step, so a zone that picks up at the very step
//! PSB asserts is already blocked.
//!
//! | scheme (`psb.scheme`) | module | detects a swing by |
//! |---|---|---|
//! | `three_step` | [`three_step`] | OUT→MID dwell ≥ ΔT_PSB (the paper's scheme) |
//! | `concentric` | [`concentric`] | dwell between two characteristics, separate block and trip timers, pole-slip counter |
//! | `continuous` | [`continuous`] | continuity, monotony and smoothness of ΔZ inside a swing polygon |
//! | `scv` | [`scv`] | slow and fast dSCV/dt detectors with dwell times |

use std::collections::VecDeque;

use num_complex::Complex64;

use crate::characteristic::ReachReading;
use crate::event::{log, Element, EventKind, Level, RelayEvent};
use crate::settings::{RelaySettings, SchemeKind, TripOn};

pub mod concentric;
pub mod continuous;
pub mod scv;
pub mod three_step;

pub use concentric::Concentric;
pub use continuous::Continuous;
pub use scv::ScvRate;
pub use three_step::ThreeStepBlinder;

/// Timer comparisons accept this much rounding in the time stamps.
pub(crate) const TIME_EPS_S: f64 = 1e-9;

/// What a scheme tells the zones at one step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SchemeOutput {
    /// Power-swing blocking asserted.
    pub psb: bool,
}

/// One processing instant as a scheme sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Obs {
    pub t: f64,
    /// Measured impedance (`None`: no valid measurement).
    pub z: Option<Complex64>,
    /// Voltage and current phasors (`None` when only the impedance is known).
    pub vi: Option<(Complex64, Complex64)>,
    /// Blinder resistance `r_b(z)` (eq. R2); NaN without a measurement.
    pub rb: f64,
    /// Membership of OUT, MID, INN now …
    pub now: [bool; 3],
    /// … and at the previous step.
    pub was: [bool; 3],
}

impl Obs {
    /// Side of the blinder axis: −1, 0 (on it or unknown) or +1.
    pub fn side(&self) -> i8 {
        side(self.rb)
    }
    pub fn entered(&self, level: usize) -> bool {
        self.now[level] && !self.was[level]
    }
    /// Entered blinder level `level` at this step (`None`: no region, never).
    pub fn region_entered(&self, level: Option<usize>) -> bool {
        level.is_some_and(|k| self.entered(k))
    }
}

pub(crate) fn side(x: f64) -> i8 {
    if x > 0.0 {
        1
    } else if x < 0.0 {
        -1
    } else {
        0
    }
}

/// Bounds of one quadrilateral in blinder coordinates: `r_b ∈ [left, right]`,
/// reach coordinate `∈ [rev, fwd]` (eq. R4).
#[derive(Debug, Clone, Copy)]
struct Bounds {
    left: f64,
    right: f64,
    rev: f64,
    fwd: f64,
}

impl Bounds {
    #[inline]
    fn contains(&self, rb: f64, s: f64) -> bool {
        rb >= self.left && rb <= self.right && s >= self.rev && s <= self.fwd
    }
}

/// The three blinder quadrilaterals with their precomputed geometry, and the membership at
/// the previous step: turns a measurement into an [`Obs`] and logs the region events.
#[derive(Debug, Clone)]
pub struct Regions {
    levels: [Bounds; 3],
    cot: f64,
    /// `sin θ_b = 1/√(1 + cot²θ_b)`: a line `r_b = c` lies `|r_b − c|·sin θ_b` from z.
    sin: f64,
    /// `e^{−jθ_b}` for the along-angle reach reading.
    unrotate: Complex64,
    reading: ReachReading,
    was: [bool; 3],
}

impl Regions {
    pub fn new(s: &RelaySettings) -> Regions {
        let b = |x: &crate::settings::BlinderSettings| Bounds {
            left: x.left_pu,
            right: x.right_pu,
            rev: x.reverse_pu,
            fwd: x.forward_pu,
        };
        let angle = s.blinder_angle_deg.to_radians();
        let cot = 1.0 / angle.tan();
        Regions {
            levels: [b(&s.outer), b(&s.middle), b(&s.inner)],
            cot,
            sin: 1.0 / (1.0 + cot * cot).sqrt(),
            unrotate: Complex64::from_polar(1.0, -angle),
            reading: s.reach_reading,
            was: [false; 3],
        }
    }

    /// Blinder resistance (R2) and membership of OUT, MID, INN (R4).
    #[inline]
    pub fn classify(&self, z: Option<Complex64>) -> (f64, [bool; 3]) {
        let Some(z) = z else {
            return (f64::NAN, [false; 3]);
        };
        let rb = z.re - z.im * self.cot;
        let s = match self.reading {
            ReachReading::Reactance => z.im,
            ReachReading::AlongAngle => (z * self.unrotate).re,
        };
        let m = [
            self.levels[0].contains(rb, s),
            self.levels[1].contains(rb, s),
            self.levels[2].contains(rb, s),
        ];
        (rb, m)
    }

    /// A lower bound on the distance from `z` to every boundary the regions test: each
    /// quadrilateral's boundary (eq. R4) and the blinder axis `r_b = 0` that decides the side
    /// (R2). A measurement that stays closer to `z` than this keeps every membership and the
    /// side (docs/relay.md §2.5). A quadrilateral is the intersection of two strips (between
    /// its blinders, between its reaches): inside it the distance is to its nearest edge;
    /// outside, at least the larger of the distances to the two strips (each 0 inside its
    /// strip) — not the distance to an edge's line, which is far smaller beside an edge's
    /// extension (a load point level with a reverse reach, say). Non-finite `z`: 0.
    pub fn margin(&self, z: Complex64) -> f64 {
        let rb = z.re - z.im * self.cot;
        let s = match self.reading {
            ReachReading::Reactance => z.im,
            ReachReading::AlongAngle => (z * self.unrotate).re,
        };
        if !(rb.is_finite() && s.is_finite()) {
            return 0.0;
        }
        let sin = self.sin;
        self.levels.iter().fold(rb.abs() * sin, |d, l| {
            // Signed distances inside each strip (negative: outside, by that much).
            let across = (rb - l.left).min(l.right - rb) * sin;
            let along = (s - l.rev).min(l.fwd - s);
            let m = if across >= 0.0 && along >= 0.0 {
                across.min(along)
            } else {
                (-across).max(-along)
            };
            d.min(m)
        })
    }

    /// Classify a measurement, log region changes (`left` innermost first, `entered`
    /// outermost first) and return the observation.
    pub fn observe(
        &mut self,
        t: f64,
        z: Option<Complex64>,
        vi: Option<(Complex64, Complex64)>,
        events: &mut Vec<RelayEvent>,
    ) -> Obs {
        let (rb, now) = self.classify(z);
        let was = std::mem::replace(&mut self.was, now);
        if now != was {
            for lvl in (0..3).rev() {
                if was[lvl] && !now[lvl] {
                    log(events, t, Element::Region(Level::ALL[lvl]), EventKind::Left);
                }
            }
            for lvl in 0..3 {
                if now[lvl] && !was[lvl] {
                    log(
                        events,
                        t,
                        Element::Region(Level::ALL[lvl]),
                        EventKind::Entered,
                    );
                }
            }
        }
        Obs {
            t,
            z,
            vi,
            rb,
            now,
            was,
        }
    }
}

/// The power-swing detection scheme, with its state.
#[derive(Debug, Clone)]
pub enum SwingScheme {
    /// Three-step resistive blinders OUT/MID/INN with ΔT_PSB timing (paper Section IV-A).
    ThreeStepBlinder(ThreeStepBlinder),
    /// Two concentric characteristics with blocking and tripping timers.
    Concentric(Concentric),
    /// Continuous impedance-trajectory supervision inside a swing polygon.
    Continuous(Continuous),
    /// Swing-centre-voltage rate of change.
    ScvRate(ScvRate),
}

impl SwingScheme {
    /// The scheme `settings.scheme` selects.
    pub fn new(settings: &RelaySettings) -> SwingScheme {
        match settings.scheme {
            SchemeKind::ThreeStep => SwingScheme::ThreeStepBlinder(ThreeStepBlinder::new(settings)),
            SchemeKind::Concentric => SwingScheme::Concentric(Concentric::new(settings)),
            SchemeKind::Continuous => SwingScheme::Continuous(Continuous::new(settings)),
            SchemeKind::Scv => SwingScheme::ScvRate(ScvRate::new(settings)),
        }
    }

    /// Advance one processing instant, logging events.
    pub fn step(&mut self, o: &Obs, events: &mut Vec<RelayEvent>) -> SchemeOutput {
        match self {
            SwingScheme::ThreeStepBlinder(s) => s.step(o, events),
            SwingScheme::Concentric(s) => s.step(o, events),
            SwingScheme::Continuous(s) => s.step(o, events),
            SwingScheme::ScvRate(s) => s.step(o, events),
        }
    }

    /// The earliest time at which a step could change the scheme's state although no
    /// membership and no side changes (a running timer's expiry; `+∞`: none). The schemes
    /// that estimate rates from every sample (continuous, SCV) return `−∞`: they must see
    /// every processing instant (docs/relay.md §2.5), unless the caller replays their
    /// samples ([`SwingScheme::deadline_replaying`]).
    pub fn deadline(&self) -> f64 {
        match self {
            SwingScheme::ThreeStepBlinder(s) => s.deadline(),
            SwingScheme::Concentric(s) => s.deadline(),
            SwingScheme::Continuous(_) | SwingScheme::ScvRate(_) => f64::NEG_INFINITY,
        }
    }

    /// [`SwingScheme::deadline`] for a caller that replays the rate history
    /// ([`SwingScheme::replay`]) before every step that [`SwingScheme::reads_history`]: a
    /// rate scheme outside its supervised region with nothing pending (quiet) changes nothing
    /// at a step outside it but its rate history, so only its reset timer is a deadline then
    /// (docs/relay.md §5.1).
    pub fn deadline_replaying(&self) -> f64 {
        match self {
            SwingScheme::Continuous(s) => s.deadline_replaying(),
            SwingScheme::ScvRate(s) => s.deadline_replaying(),
            SwingScheme::ThreeStepBlinder(_) | SwingScheme::Concentric(_) => self.deadline(),
        }
    }

    /// How far before a step the samples its rates are estimated from reach (0: no rate
    /// history).
    pub fn history_s(&self) -> f64 {
        match self {
            SwingScheme::Continuous(s) => s.history_s(),
            SwingScheme::ScvRate(s) => s.history_s(),
            SwingScheme::ThreeStepBlinder(_) | SwingScheme::Concentric(_) => 0.0,
        }
    }

    /// Would a step whose measurement has the memberships `now` read the rate history?
    pub fn reads_history(&self, now: &[bool; 3]) -> bool {
        match self {
            SwingScheme::Continuous(s) => s.reads_history(now),
            SwingScheme::ScvRate(s) => s.reads_history(now),
            SwingScheme::ThreeStepBlinder(_) | SwingScheme::Concentric(_) => false,
        }
    }

    /// The rate history, exactly (`Debug` of the buffers: round-trip floats).
    #[cfg(test)]
    fn history_dump(&self) -> String {
        match self {
            SwingScheme::Continuous(s) => format!("{:?}", s.history_buffers()),
            SwingScheme::ScvRate(s) => format!("{:?}", s.history_buffers()),
            SwingScheme::ThreeStepBlinder(_) | SwingScheme::Concentric(_) => String::new(),
        }
    }

    /// Rebuild the rate history from `samples` `(t, Z, (V, I))`, in time order, covering
    /// [`SwingScheme::history_s`] before the next step: forgotten, then fed each sample as a
    /// step would (no other state changes).
    pub fn replay(
        &mut self,
        samples: impl Iterator<Item = (f64, Option<Complex64>, Option<(Complex64, Complex64)>)>,
    ) {
        match self {
            SwingScheme::Continuous(s) => {
                s.clear_history();
                samples.for_each(|(t, z, _)| s.feed(t, z));
            }
            SwingScheme::ScvRate(s) => {
                s.clear_history();
                samples.for_each(|(t, _, vi)| {
                    s.feed(t, vi.and_then(|(v, i)| scv::swing_centre_voltage(v, i)));
                });
            }
            SwingScheme::ThreeStepBlinder(_) | SwingScheme::Concentric(_) => {}
        }
    }
}

/// An armed pass of the trajectory: the side it entered on and the last side seen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Pass {
    /// Side at entry (−1 or +1; 0 until known).
    pub entry: i8,
    /// Last non-zero side seen.
    pub last: i8,
    /// A trip has been issued for this pass.
    pub fired: bool,
}

impl Pass {
    pub(crate) fn new(s: i8) -> Pass {
        Pass {
            entry: s,
            last: s,
            fired: false,
        }
    }
    /// Note side `s` seen inside; true if it is opposite to the entry side (axis crossed).
    pub(crate) fn see(&mut self, s: i8) -> bool {
        if self.entry == 0 {
            self.entry = s;
        }
        if s != 0 {
            self.last = s;
        }
        s != 0 && self.entry != 0 && s != self.entry
    }
    /// Leaving at side `s` (0: unknown, the last side seen is used): a slip?
    pub(crate) fn slipped_on_exit(&self, s: i8) -> bool {
        let exit = if s != 0 { s } else { self.last };
        self.entry != 0 && exit == -self.entry
    }
}

/// One step of an armed pass for the schemes whose pass is bounded by one region (the
/// continuous polygon, the SCV region): inside, `way_in` trips at the first side change;
/// on the first step outside, `way_out` trips if the exit side is opposite to the entry
/// side, and the pass ends. At most one trip per pass.
pub(crate) fn pass_step(
    pass: &mut Option<Pass>,
    inside: bool,
    side: i8,
    trip_on: TripOn,
    t: f64,
    events: &mut Vec<RelayEvent>,
) {
    let Some(p) = pass.as_mut() else {
        return;
    };
    if inside {
        if p.see(side) && trip_on == TripOn::WayIn && !p.fired {
            p.fired = true;
            log(events, t, Element::Ost, EventKind::Trip);
        }
    } else {
        if trip_on == TripOn::WayOut && p.slipped_on_exit(side) && !p.fired {
            log(events, t, Element::Ost, EventKind::Trip);
        }
        *pass = None;
    }
}

/// PSB with a reset delay outside the scheme's boundary, shared by the schemes.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Blocking {
    pub on: bool,
    /// Since when the trajectory has been outside the boundary while PSB is asserted.
    out_since: Option<f64>,
}

impl Blocking {
    pub(crate) fn assert(&mut self, t: f64, events: &mut Vec<RelayEvent>) {
        if !self.on {
            self.on = true;
            self.out_since = None;
            log(events, t, Element::Psb, EventKind::On);
        }
    }
    pub(crate) fn drop(&mut self, t: f64, events: &mut Vec<RelayEvent>) {
        if self.on {
            self.on = false;
            self.out_since = None;
            log(events, t, Element::Psb, EventKind::Off);
        }
    }
    /// [`Blocking::deadline`] when `quiet`, else `−∞` (a rate scheme supervising: every
    /// instant).
    pub(crate) fn deadline_if(&self, quiet: bool, delay: f64) -> f64 {
        if quiet {
            self.deadline(delay)
        } else {
            f64::NEG_INFINITY
        }
    }
    /// When the reset delay runs out (`+∞` unless PSB is on and the trajectory is outside).
    pub(crate) fn deadline(&self, delay: f64) -> f64 {
        match (self.on, self.out_since) {
            (true, Some(from)) => from + delay,
            _ => f64::INFINITY,
        }
    }
    /// PSB stays asserted while `inside`; from the first step outside it drops once `delay`
    /// has elapsed (at that same step when the delay is 0); re-entering cancels the reset.
    pub(crate) fn supervise(
        &mut self,
        t: f64,
        inside: bool,
        delay: f64,
        events: &mut Vec<RelayEvent>,
    ) {
        if !self.on {
            return;
        }
        if inside {
            self.out_since = None;
        } else {
            let from = *self.out_since.get_or_insert(t);
            if t - from >= delay - TIME_EPS_S {
                self.drop(t, events);
            }
        }
    }
}

/// A running estimate of a signal's rate of change over a time window: the difference
/// between the newest sample and the oldest one no more than `span` older, over their time
/// difference. No estimate until the history covers half the window.
#[derive(Debug, Clone)]
pub(crate) struct Rate<T> {
    buf: VecDeque<(f64, T)>,
    span: f64,
}

impl<T> Rate<T>
where
    T: Copy + std::ops::Sub<Output = T> + std::ops::Div<f64, Output = T>,
{
    pub(crate) fn new(span: f64) -> Rate<T> {
        Rate {
            buf: VecDeque::new(),
            span,
        }
    }
    pub(crate) fn clear(&mut self) {
        self.buf.clear();
    }
    /// The window the rate is estimated over.
    pub(crate) fn span(&self) -> f64 {
        self.span
    }
    /// Add a sample and return the rate over the window, if the history is long enough.
    pub(crate) fn push(&mut self, t: f64, x: T) -> Option<T> {
        self.buf.push_back((t, x));
        while let Some(&(t0, _)) = self.buf.front() {
            if t - t0 > self.span + TIME_EPS_S {
                self.buf.pop_front();
            } else {
                break;
            }
        }
        let &(t0, x0) = self.buf.front()?;
        let dt = t - t0;
        (dt >= 0.5 * self.span - TIME_EPS_S && dt > 0.0).then(|| (x - x0) / dt)
    }
    /// The oldest retained sample (about one window old once the history is long enough).
    pub(crate) fn oldest(&self) -> Option<T> {
        self.buf.front().map(|&(_, x)| x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use proptest::prelude::*;

    /// The default relay with its reaches read along the blinder angle or as reactances,
    /// and the blinders at `ang` degrees.
    fn blinders(along: bool, ang: f64) -> RelaySettings {
        RelaySettings {
            reach_reading: if along {
                ReachReading::AlongAngle
            } else {
                ReachReading::Reactance
            },
            blinder_angle_deg: ang,
            ..RelaySettings::default()
        }
    }

    proptest! {
        /// The precomputed region test agrees with `Characteristic::contains`.
        #[test]
        fn classify_agrees_with_characteristics(
            r in -2.5f64..2.5, x in -1.0f64..2.5, along in proptest::bool::ANY,
            ang in 60.0f64..90.0,
        ) {
            let settings = blinders(along, ang);
            let regions = Regions::new(&settings);
            let z = Complex64::new(r, x);
            let (_, m) = regions.classify(Some(z));
            for (k, (_, ch)) in settings.blinder_levels().iter().enumerate() {
                // Skip points within 1e-9 of a boundary (different rounding of cot θ).
                let near = [1e-9, -1e-9].iter().any(|d| {
                        ch.contains(z + Complex64::new(*d, 0.0)) != ch.contains(z)
                            || ch.contains(z + Complex64::new(0.0, *d)) != ch.contains(z)
                    });
                prop_assume!(!near);
                prop_assert_eq!(m[k], ch.contains(z), "level {}", k);
            }
        }
    }

    proptest! {
        /// The margin is a valid bound: every measurement closer to `z` than it has `z`'s
        /// memberships and side (probed on the circle at 0.999 of it, in 16 directions).
        #[test]
        fn the_region_margin_keeps_every_membership_and_the_side(
            r in -2.5f64..2.5, x in -1.0f64..2.5, along in proptest::bool::ANY,
            ang in 60.0f64..90.0,
        ) {
            let settings = blinders(along, ang);
            let regions = Regions::new(&settings);
            let z = Complex64::new(r, x);
            let m = regions.margin(z);
            prop_assert!(m >= 0.0);
            let (rb, now) = regions.classify(Some(z));
            for k in 0..16 {
                let dz = Complex64::from_polar(0.999 * m, k as f64 * std::f64::consts::PI / 8.0);
                let (rb2, now2) = regions.classify(Some(z + dz));
                prop_assert_eq!(now2, now, "moved {} of margin {}", dz, m);
                prop_assert_eq!(rb2 > 0.0, rb > 0.0);
            }
        }
    }

    /// Beside a quadrilateral, level with its reverse reach (where the old bound, the
    /// distance to the reach's line, was 0): the margin is the distance to the quadrilateral
    /// or to the blinder axis, whichever is nearer, not 0.
    #[test]
    fn a_point_beside_a_quadrilateral_keeps_its_distance() {
        let regions = Regions::new(&blinders(false, 90.0));
        let outer = &regions.levels[0];
        let z = Complex64::new(outer.right + 0.3, outer.rev);
        let m = regions.margin(z);
        let expected = 0.3_f64.min(z.re);
        assert!(
            (m - expected).abs() < 1e-12,
            "margin {m}, expected {expected}"
        );
    }

    #[test]
    fn none_is_outside_everything() {
        let mut r = Regions::new(&RelaySettings::default());
        let mut ev = Vec::new();
        r.observe(0.0, Some(Complex64::new(0.0, 0.1)), None, &mut ev);
        r.observe(0.01, None, None, &mut ev);
        let o = r.observe(0.02, Some(Complex64::new(f64::NAN, 0.0)), None, &mut ev);
        assert_eq!(o.now, [false; 3]);
        let names: Vec<_> = ev
            .iter()
            .map(|e| (e.element.name(), e.event.name()))
            .collect();
        assert_eq!(
            names,
            [
                ("OUT", "entered"),
                ("MID", "entered"),
                ("INN", "entered"),
                ("INN", "left"),
                ("MID", "left"),
                ("OUT", "left")
            ]
        );
    }

    #[test]
    fn rate_of_a_ramp_and_a_step() {
        let mut r = Rate::<f64>::new(0.02);
        let mut last = None;
        for k in 0..=40 {
            let t = k as f64 * 0.001;
            last = r.push(t, 3.0 * t);
            if k < 10 {
                assert!(last.is_none(), "k = {k}");
            }
        }
        assert!((last.unwrap() - 3.0).abs() < 1e-9);
        // A step of 1 at a repeated time stamp: the window sees 1 over 20 ms.
        let t = 0.040;
        let v = r.push(t, 3.0 * t + 1.0).unwrap();
        assert!((v - (3.0 + 1.0 / 0.02)).abs() < 1e-6, "{v}");
        r.clear();
        assert!(r.push(1.0, 0.0).is_none());
    }

    proptest! {
        /// Replaying the samples the clock replays (the `⌈history_s/Δ⌉ + 1` instants before
        /// a step, then the step's own) leaves a rate scheme's history exactly as feeding
        /// every sample from the start does, lost measurements (history cleared) included:
        /// the rates reach no further back than `history_s`.
        #[test]
        fn replaying_history_s_rebuilds_the_rate_history(
            dt in 0.0002f64..0.005, window in 0.05f64..2.0, scv in proptest::bool::ANY,
            walk in proptest::collection::vec((-0.05f64..0.05, -0.05f64..0.05, 0u8..40), 1..600),
        ) {
            let mut settings = RelaySettings {
                scheme: if scv { SchemeKind::Scv } else { SchemeKind::Continuous },
                ..RelaySettings::default()
            };
            settings.continuous.window_cycles = window;
            settings.scv.window_cycles = window;
            let mut z = Complex64::new(1.0, 0.3);
            let samples: Vec<_> = walk
                .iter()
                .enumerate()
                .map(|(k, &(dr, dx, lost))| {
                    z += Complex64::new(dr, dx);
                    let t = k as f64 * dt;
                    // V = Z·I with I = e^{j·0.4}; no current: no measurement.
                    let i = if lost == 0 { Complex64::default() } else { Complex64::from_polar(1.0, 0.4) };
                    let v = z * i;
                    (t, crate::impedance::impedance(v, i), (lost != 0).then_some((v, i)))
                })
                .collect();
            let mut all = SwingScheme::new(&settings);
            all.replay(samples.iter().copied());
            let mut replayed = SwingScheme::new(&settings);
            let n = (replayed.history_s() / dt).ceil() as usize + 1;
            let from = samples.len().saturating_sub(n + 1);
            replayed.replay(samples[from..].iter().copied());
            prop_assert_eq!(all.history_dump(), replayed.history_dump());
        }
    }

    #[test]
    fn pass_sides() {
        let mut p = Pass::new(1);
        assert!(!p.see(1));
        assert!(!p.see(0));
        assert!(p.see(-1));
        assert!(p.slipped_on_exit(0), "last side seen was −1");
        assert!(!p.slipped_on_exit(1));
        let mut q = Pass::new(0);
        assert!(!q.see(-1), "the first known side becomes the entry side");
        assert!(q.see(1));
    }
}
