//! Swing-centre-voltage rate-of-change scheme (`psb.scheme = "scv"`, docs/relay.md §4.4).
//!
//! The swing-centre voltage is approximated at the relay by `SCV = |V| cos φ`, φ the angle
//! between V and I (so `SCV = P/|I|`). For two equal sources behind a uniform impedance
//! `SCV ≈ |E| cos(δ/2)`: it falls smoothly from near 1 pu towards 0 as the angle opens, and
//! crosses zero when δ passes 180° (the electrical centre). A swing therefore shows a
//! sustained, bounded dSCV/dt; a fault a step; a steady load none. The rate is estimated
//! over `window_cycles`.
//!
//! 1. **Supervision.** The detectors run while the impedance is inside `scv.region`
//!    (default OUT; `none`: everywhere). Outside it their timers reset and PSB drops
//!    `psb.reset_delay_s` after the trajectory left the region.
//! 2. **Slow and fast detectors.** The slow detector picks up while
//!    `slow_rate ≤ |dSCV/dt| ≤ max_rate` with an unchanged sign of dSCV/dt, the fast one while
//!    `fast_rate ≤ |dSCV/dt| ≤ max_rate`, likewise. A detector that stays picked up for its
//!    dwell (`slow_dwell_cycles`, `fast_dwell_cycles`) asserts PSB: the fast detector
//!    catches fast swings early, the slow one slow swings with a longer confirmation.
//! 3. **Fault.** `|dSCV/dt| > max_rate` inside the region is a fault: both detectors reset;
//!    its first step logs `PSD fault_detected` and drops PSB (a fault during a swing unblocks).
//! 4. **Reset.** PSB also drops once `|dSCV/dt|` has stayed below the slow threshold for
//!    `reset_s` (the trajectory stopped: a fault that stays, or the end of the swing).
//! 5. **OST.** The side is the sign of SCV. Every visit of the region while PSB is asserted
//!    is armed with the SCV sign at its entry (or at the assertion, for the visit in which
//!    PSB asserts); `way_in` trips when SCV changes sign (δ through 180°) inside the region,
//!    `way_out` when the trajectory leaves the region with SCV of the opposite sign. With
//!    `scv.region = none` there is no boundary to leave, so the settings refuse it while
//!    `ost.enabled`.
//!
//! Without voltage and current phasors (an impedance-only record) or with `|I|` below
//! 10⁻⁶ pu there is no SCV and the detectors restart.

use crate::event::{log, Element, EventKind, Level, RelayEvent};
use crate::settings::{RelaySettings, TripOn};

use super::{pass_step, side, Blocking, Obs, Pass, Rate, SchemeOutput, TIME_EPS_S};

/// One rate detector: picked up since when, with which sign.
#[derive(Debug, Clone, Copy, Default)]
struct Detector {
    since: Option<(f64, i8)>,
}

impl Detector {
    /// Update with rate `d`; true when picked up for at least `dwell`.
    fn update(&mut self, t: f64, d: f64, threshold: f64, max: f64, dwell: f64) -> bool {
        let a = d.abs();
        if a < threshold || a > max {
            self.since = None;
            return false;
        }
        let s = side(d);
        match self.since {
            Some((_, s0)) if s0 == s => {}
            _ => self.since = Some((t, s)),
        }
        let (t0, _) = self.since.expect("set above");
        t - t0 >= dwell - TIME_EPS_S
    }
}

/// State of the SCV scheme; see the module docs for the rules.
#[derive(Debug, Clone)]
pub struct ScvRate {
    region: Option<usize>,
    slow_rate: f64,
    slow_dwell_s: f64,
    fast_rate: f64,
    fast_dwell_s: f64,
    max_rate: f64,
    reset_s: f64,
    reset_delay_s: f64,
    trip_on: TripOn,
    ost_enabled: bool,
    rate: Rate<f64>,
    slow: Detector,
    fast: Detector,
    quiet_since: Option<f64>,
    faulted: bool,
    blocking: Blocking,
    pass: Option<Pass>,
    /// SCV sign at the entry into the region (0 outside or unknown).
    entry_sign: i8,
    /// The last step was inside the region.
    was_inside: bool,
}

/// `SCV = |V| cos φ = Re(V I*)/|I|`, if the current is measurable.
pub fn swing_centre_voltage(v: num_complex::Complex64, i: num_complex::Complex64) -> Option<f64> {
    let n = crate::impedance::magnitude(i);
    let scv = (v * i.conj()).re / n;
    (n > 1e-6 && scv.is_finite()).then_some(scv)
}

impl ScvRate {
    pub fn new(s: &RelaySettings) -> ScvRate {
        let c = &s.scv;
        let cycle = s.cycle_s();
        ScvRate {
            region: c.region.level().map(Level::index),
            slow_rate: c.slow_rate_pu_s,
            slow_dwell_s: c.slow_dwell_cycles * cycle,
            fast_rate: c.fast_rate_pu_s,
            fast_dwell_s: c.fast_dwell_cycles * cycle,
            max_rate: c.max_rate_pu_s,
            reset_s: c.reset_s,
            reset_delay_s: s.psb_reset_delay_s,
            trip_on: s.ost_trip_on,
            ost_enabled: s.ost_enabled,
            rate: Rate::new(c.window_cycles * cycle),
            slow: Detector::default(),
            fast: Detector::default(),
            quiet_since: None,
            faulted: false,
            blocking: Blocking::default(),
            pass: None,
            entry_sign: 0,
            was_inside: false,
        }
    }

    /// Quiet: a region is supervised and the last step was outside it (detectors and quiet
    /// timer reset, no fault, no pass armed, no entry sign). A step outside the region then
    /// changes nothing but the rate history (rules 2–5 read the rate inside it only) and
    /// PSB's reset timer.
    fn quiet(&self) -> bool {
        self.region.is_some()
            && !self.was_inside
            && self.slow.since.is_none()
            && self.fast.since.is_none()
            && self.quiet_since.is_none()
            && !self.faulted
            && self.pass.is_none()
            && self.entry_sign == 0
    }

    /// When quiet, the reset timer's expiry (`+∞`: none); else `−∞` (every instant).
    pub(crate) fn deadline_replaying(&self) -> f64 {
        self.blocking.deadline_if(self.quiet(), self.reset_delay_s)
    }

    /// Would a step with these memberships read the rate history?
    pub(crate) fn reads_history(&self, now: &[bool; 3]) -> bool {
        !self.quiet() || self.region.is_some_and(|k| now[k])
    }

    /// How far back the rate at a step reaches: its window (a rounding's worth more, as
    /// [`Rate::push`] keeps).
    pub(crate) fn history_s(&self) -> f64 {
        self.rate.span() + TIME_EPS_S
    }

    /// Forget the rate history (before a replay).
    pub(crate) fn clear_history(&mut self) {
        self.rate.clear();
    }

    #[cfg(test)]
    pub(crate) fn history_buffers(&self) -> &Rate<f64> {
        &self.rate
    }

    /// Feed one sample's SCV to the rate history only, as a step does (`None`: no SCV, the
    /// history restarts); the rate, if known.
    pub(crate) fn feed(&mut self, t: f64, scv: Option<f64>) -> Option<f64> {
        match scv {
            Some(x) => self.rate.push(t, x),
            None => {
                self.rate.clear();
                None
            }
        }
    }

    pub(crate) fn step(&mut self, o: &Obs, events: &mut Vec<RelayEvent>) -> SchemeOutput {
        let t = o.t;
        let scv = o.vi.and_then(|(v, i)| swing_centre_voltage(v, i));
        let inside = match self.region {
            Some(k) => o.now[k],
            None => o.z.is_some(),
        };
        self.was_inside = inside;
        let d = self.feed(t, scv);
        let s = scv.map_or(0, side);
        match d.filter(|_| inside) {
            Some(d) if d.abs() > self.max_rate => {
                // 3. Fault.
                self.slow = Detector::default();
                self.fast = Detector::default();
                if !self.faulted {
                    log(events, t, Element::Psd, EventKind::FaultDetected);
                    self.blocking.drop(t, events);
                    self.pass = None;
                }
                self.faulted = true;
            }
            Some(d) => {
                self.faulted = false;
                // 2. Detectors.
                let (sr, fr, mr) = (self.slow_rate, self.fast_rate, self.max_rate);
                let slow = self.slow.update(t, d, sr, mr, self.slow_dwell_s);
                let fast = self.fast.update(t, d, fr, mr, self.fast_dwell_s);
                if slow || fast {
                    self.blocking.assert(t, events);
                }
                // 4. Quiet reset.
                if d.abs() < sr {
                    let since = *self.quiet_since.get_or_insert(t);
                    if t - since >= self.reset_s - TIME_EPS_S {
                        self.blocking.drop(t, events);
                        self.pass = None;
                    }
                } else {
                    self.quiet_since = None;
                }
            }
            None => {
                self.slow = Detector::default();
                self.fast = Detector::default();
                self.quiet_since = None;
                self.faulted = false;
            }
        }
        // 5. OST: every visit of the region while PSB is asserted is armed, with the SCV
        // sign at the region's entry (or at the assertion, within the visit).
        if o.region_entered(self.region) || self.entry_sign == 0 {
            self.entry_sign = s;
        }
        if !inside {
            self.entry_sign = 0;
        }
        if self.ost_enabled && self.blocking.on && inside && self.pass.is_none() {
            self.pass = Some(Pass::new(self.entry_sign));
        }
        pass_step(&mut self.pass, inside, s, self.trip_on, t, events);
        // 1. Reset outside the region.
        self.blocking
            .supervise(t, inside, self.reset_delay_s, events);
        SchemeOutput {
            psb: self.blocking.on,
        }
    }
}
