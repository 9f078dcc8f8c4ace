//! Continuous impedance-trajectory scheme (`psb.scheme = "continuous"`, docs/relay.md §4.3).
//!
//! A swing moves the impedance continuously, in one direction and with a rate that changes
//! gradually; a fault makes it jump and then stand still. Relays that supervise the
//! trajectory sample by sample (rather than timing it between blinders) use exactly these
//! properties. Here, at every step, the rate `ż = ΔZ/Δt` is estimated over a window of
//! `window_cycles` and compared with the rate one window earlier, `ż₋`:
//!
//! * **continuous:** `min_rate ≤ |ż| ≤ max_rate` and the same for `ż₋` (moving, not jumping);
//! * **monotonous:** `Re ż · Re ż₋ > 0` (ΔR keeps its sign);
//! * **smooth:** `|ż| / |ż₋|` within `[1/smooth_ratio, smooth_ratio]`.
//!
//! 1. **Swing.** Inside the swing polygon (`continuous.polygon`, default OUT), when all three
//!    hold without interruption for `detect_cycles`, PSB asserts.
//! 2. **Jump.** `|ż| > max_rate`, or both rates moving and `|ż| > smooth_ratio·|ż₋|` (a
//!    sudden acceleration), is a jump: a fault. The first step of a jump inside the polygon
//!    logs `PSD fault_detected`; if PSB is asserted it drops at once (a fault during a swing
//!    unblocks the zones) and the armed pass is cancelled. A new swing must be detected
//!    afresh.
//! 3. **Reset.** PSB drops `psb.reset_delay_s` after the trajectory leaves the polygon.
//! 4. **OST.** While PSB is asserted every pass through the polygon is armed (also one that
//!    re-enters before PSB has reset) with the side of the blinder axis on which the
//!    trajectory entered the polygon. `way_in` trips when the
//!    side changes inside the polygon; `way_out` when the trajectory leaves the polygon on the
//!    opposite side.
//!
//! A lost measurement clears the rate history (the detector restarts); no verdict (swing or
//! jump) is given until a window of rates one window back exists.

use num_complex::Complex64;

use crate::event::{log, Element, EventKind, RelayEvent};
use crate::impedance::magnitude;
use crate::settings::{RelaySettings, TripOn};

use super::{pass_step, Blocking, Obs, Pass, Rate, SchemeOutput, TIME_EPS_S};

/// State of the continuous-trajectory scheme; see the module docs for the rules.
#[derive(Debug, Clone)]
pub struct Continuous {
    polygon: usize,
    min_rate: f64,
    max_rate: f64,
    ratio: f64,
    detect_s: f64,
    reset_delay_s: f64,
    trip_on: TripOn,
    ost_enabled: bool,
    z_rate: Rate<Complex64>,
    /// The rates, to look one window back.
    past: Rate<Complex64>,
    ok_since: Option<f64>,
    /// The current jump has been reported (inside the polygon).
    jump_seen: bool,
    blocking: Blocking,
    entry_side: i8,
    pass: Option<Pass>,
    /// The last step was inside the polygon.
    was_inside: bool,
}

/// How one step's rate looks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Motion {
    /// Not enough history, or not moving.
    Unknown,
    Swing,
    Jump,
}

impl Continuous {
    pub fn new(s: &RelaySettings) -> Continuous {
        let c = &s.continuous;
        let window = c.window_cycles * s.cycle_s();
        Continuous {
            polygon: c.polygon.index(),
            min_rate: c.min_rate_pu_s,
            max_rate: c.max_rate_pu_s,
            ratio: c.smooth_ratio,
            detect_s: c.detect_cycles * s.cycle_s(),
            reset_delay_s: s.psb_reset_delay_s,
            trip_on: s.ost_trip_on,
            ost_enabled: s.ost_enabled,
            z_rate: Rate::new(window),
            past: Rate::new(window),
            ok_since: None,
            jump_seen: false,
            blocking: Blocking::default(),
            entry_side: 0,
            pass: None,
            was_inside: false,
        }
    }

    /// Quiet: the last step was outside the polygon with no jump pending, no swing being
    /// timed and no pass armed. A step outside the polygon then changes nothing but the rate
    /// history (rules 1–4 read the rates inside it only) and PSB's reset timer.
    fn quiet(&self) -> bool {
        !self.was_inside && !self.jump_seen && self.ok_since.is_none() && self.pass.is_none()
    }

    /// When quiet, the reset timer's expiry (`+∞`: none); else `−∞` (every instant).
    pub(crate) fn deadline_replaying(&self) -> f64 {
        self.blocking.deadline_if(self.quiet(), self.reset_delay_s)
    }

    /// Would a step with these memberships read the rate history?
    pub(crate) fn reads_history(&self, now: &[bool; 3]) -> bool {
        !self.quiet() || now[self.polygon]
    }

    /// How far back the rates at a step reach: the window of `ż` and the window of `ż₋`
    /// before it (a rounding's worth more each, as [`Rate::push`] keeps).
    pub(crate) fn history_s(&self) -> f64 {
        self.z_rate.span() + self.past.span() + 2.0 * TIME_EPS_S
    }

    /// Forget the rate history (before a replay).
    pub(crate) fn clear_history(&mut self) {
        self.z_rate.clear();
        self.past.clear();
    }

    #[cfg(test)]
    pub(crate) fn history_buffers(&self) -> (&Rate<Complex64>, &Rate<Complex64>) {
        (&self.z_rate, &self.past)
    }

    /// Feed one sample to the rate history only, as a step does.
    pub(crate) fn feed(&mut self, t: f64, z: Option<Complex64>) {
        self.motion(t, z);
    }

    fn motion(&mut self, t: f64, z: Option<Complex64>) -> Motion {
        let Some(z) = z else {
            self.z_rate.clear();
            self.past.clear();
            return Motion::Unknown;
        };
        let Some(r) = self.z_rate.push(t, z) else {
            return Motion::Unknown;
        };
        // ż₋: the rate about one window earlier; no verdict until that history exists.
        if self.past.push(t, r).is_none() {
            return Motion::Unknown;
        }
        let prev = self.past.oldest().unwrap_or(r);
        let (m, mp) = (magnitude(r), magnitude(prev));
        let moving = |x: f64| x >= self.min_rate && x <= self.max_rate;
        if m > self.max_rate || (moving(m) && moving(mp) && m > self.ratio * mp) {
            return Motion::Jump;
        }
        let smooth = m <= self.ratio * mp && mp <= self.ratio * m;
        if moving(m) && moving(mp) && r.re * prev.re > 0.0 && smooth {
            Motion::Swing
        } else {
            Motion::Unknown
        }
    }

    pub(crate) fn step(&mut self, o: &Obs, events: &mut Vec<RelayEvent>) -> SchemeOutput {
        let t = o.t;
        let inside = o.now[self.polygon];
        self.was_inside = inside;
        if o.entered(self.polygon) {
            self.entry_side = o.side();
        }
        let motion = self.motion(t, o.z);
        // 2. Jumps.
        let jump = motion == Motion::Jump;
        if jump && inside && !self.jump_seen {
            log(events, t, Element::Psd, EventKind::FaultDetected);
            self.blocking.drop(t, events);
            self.pass = None;
            self.jump_seen = true;
        }
        if !jump {
            self.jump_seen = false;
        }
        // 1. Swing detection.
        if inside && motion == Motion::Swing {
            let since = *self.ok_since.get_or_insert(t);
            if t - since >= self.detect_s - TIME_EPS_S {
                self.blocking.assert(t, events);
            }
        } else {
            self.ok_since = None;
        }
        // Every pass through the polygon while PSB is asserted is armed (also a re-entry
        // before PSB has reset), with the side on which it entered the polygon.
        if self.ost_enabled && self.blocking.on && inside && self.pass.is_none() {
            self.pass = Some(Pass::new(self.entry_side));
        }
        // 4. OST (before the reset, so the exit step still sees the armed pass).
        pass_step(&mut self.pass, inside, o.side(), self.trip_on, t, events);
        // 3. Reset outside the polygon.
        self.blocking
            .supervise(t, inside, self.reset_delay_s, events);
        SchemeOutput {
            psb: self.blocking.on,
        }
    }
}
