//! Distance zones: directional mho elements with definite-time delay (docs/relay.md §3).
//!
//! Per enabled zone, at every step (after the swing scheme):
//!
//! 1. **Pickup / dropout.** The zone is picked up while `Z` is inside its mho (eq. R1), or,
//!    memory-polarised below the memory threshold, while the comparator with the memory
//!    voltage operates (eq. R5; docs/relay.md §3.1); the transitions are logged `pickup` /
//!    `dropout`. No measurement is outside, and so is a low voltage with no memory yet;
//!    once the memory has expired with the voltage still low, every zone keeps its state.
//! 2. **Timer.** The delay timer starts at pickup.
//! 3. **Blocking.** While PSB is asserted and the zone is `blocked_by_psb`, the zone cannot
//!    trip and its timer is *held reset*: it restarts from zero at the first step at which
//!    the block has dropped (if the zone is still picked up). So a zone that sat picked up
//!    under the block for longer than its delay does not trip instantly at PSB reset; it must
//!    see the impedance for its full delay unblocked. (The state changes only when the
//!    pickup or the block changes, so steps at which neither changes may be skipped:
//!    docs/relay.md §2.5.)
//! 4. **Trip.** When picked up, not blocked, and the timer has reached `delay_s` (1 ns
//!    tolerance), the zone trips. The trip is latched: logged once, at the first trip time;
//!    pickups and dropouts continue to be logged afterwards.

use num_complex::Complex64;

use crate::characteristic::Characteristic;
use crate::event::{log, Element, EventKind, RelayEvent};
use crate::scheme::TIME_EPS_S;
use crate::settings::ZoneSettings;

/// What a zone's comparator is given at a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Operating {
    /// The impedance, self-polarised (eq. R1).
    Impedance(Option<Complex64>),
    /// The phasors and the memory voltage (`None`: none yet), memory-polarised (eq. R5).
    Memory {
        z: Option<Complex64>,
        v: Complex64,
        i: Complex64,
        v_pol: Option<Complex64>,
    },
    /// The memory has expired with the voltage still low: every zone keeps its pickup.
    Hold,
}

/// One zone's settings and state.
#[derive(Debug, Clone)]
pub(crate) struct Zone {
    /// The zone's element in the event log.
    pub(crate) element: Element,
    mho: Characteristic,
    delay_s: f64,
    blocked_by_psb: bool,
    picked_up: bool,
    timer_from: f64,
    /// The timer is held reset by PSB (restarts when the block drops).
    held: bool,
    tripped_at: Option<f64>,
}

impl Zone {
    /// The zone, or `None` if it is out of service.
    pub(crate) fn new(s: &ZoneSettings) -> Option<Zone> {
        s.enabled.then(|| Zone {
            element: Element::Zone(s.zone),
            mho: s.characteristic(),
            delay_s: s.delay_s,
            blocked_by_psb: s.blocked_by_psb,
            picked_up: false,
            timer_from: 0.0,
            held: false,
            tripped_at: None,
        })
    }

    #[cfg(test)]
    pub(crate) fn tripped_at(&self) -> Option<f64> {
        self.tripped_at
    }

    #[cfg(test)]
    pub(crate) fn step(
        &mut self,
        t: f64,
        z: Option<Complex64>,
        psb: bool,
        events: &mut Vec<RelayEvent>,
    ) {
        self.step_on(t, Operating::Impedance(z), psb, events);
    }

    /// [`Zone::step`] on what the comparator is given.
    #[inline]
    pub(crate) fn step_on(
        &mut self,
        t: f64,
        op: Operating,
        psb: bool,
        events: &mut Vec<RelayEvent>,
    ) {
        let inside = match op {
            Operating::Impedance(z) => z.is_some_and(|z| self.mho.contains(z)),
            Operating::Memory { z, v, i, v_pol } => {
                z.is_some() && v_pol.is_some_and(|vp| self.mho.contains_polarised(v, i, vp))
            }
            Operating::Hold => self.picked_up,
        };
        if inside != self.picked_up {
            self.picked_up = inside;
            if inside {
                self.timer_from = t;
                self.held = false;
                log(events, t, self.element, EventKind::Pickup);
            } else {
                log(events, t, self.element, EventKind::Dropout);
            }
        }
        if !self.picked_up {
            return;
        }
        if psb && self.blocked_by_psb {
            self.held = true;
            return;
        }
        if self.held {
            self.held = false;
            self.timer_from = t;
        }
        if self.tripped_at.is_none() && t - self.timer_from >= self.delay_s - TIME_EPS_S {
            self.tripped_at = Some(t);
            log(events, t, self.element, EventKind::Trip);
        }
    }
}

impl Zone {
    /// Forget the latched trip (the breaker it opened has reclosed): the zone can trip
    /// again, after its full delay from its next pickup.
    pub(crate) fn reset_trip(&mut self) {
        self.tripped_at = None;
    }

    /// When the delay timer runs out (`+∞` unless picked up, not tripped and not held).
    pub(crate) fn deadline(&self) -> f64 {
        if self.picked_up && !self.held && self.tripped_at.is_none() {
            self.timer_from + self.delay_s
        } else {
            f64::INFINITY
        }
    }

    /// Distance from `z` to the zone's boundary.
    pub(crate) fn margin(&self, z: Complex64) -> f64 {
        self.mho.boundary_distance(z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn z2() -> Zone {
        Zone::new(&ZoneSettings {
            zone: crate::event::ZoneId::Z2,
            enabled: true,
            reach_pu: 0.72,
            angle_deg: 84.29,
            delay_s: 0.5,
            blocked_by_psb: true,
        })
        .unwrap()
    }

    fn names(ev: &[RelayEvent]) -> Vec<(f64, &str)> {
        ev.iter().map(|e| (e.t_s, e.event.name())).collect()
    }

    const INSIDE: Complex64 = Complex64::new(0.05, 0.6);

    #[test]
    fn unblocked_timer_trips_at_delay_and_latches() {
        let mut z = z2();
        let mut ev = Vec::new();
        let h = 0.001;
        for k in 0..2000 {
            let t = k as f64 * h;
            let zz = if (100..1200).contains(&k) || k >= 1500 {
                Some(INSIDE)
            } else {
                None
            };
            z.step(t, zz, false, &mut ev);
        }
        let got = names(&ev);
        assert_eq!(got.len(), 4, "{got:?}");
        assert_eq!(got[0].1, "pickup");
        assert!((got[0].0 - 0.1).abs() < 1e-12);
        assert_eq!(got[1].1, "trip");
        assert!((got[1].0 - 0.6).abs() < h + 1e-12, "{}", got[1].0);
        assert_eq!((got[2].1, got[3].1), ("dropout", "pickup"));
        assert_eq!(z.tripped_at(), Some(got[1].0));
    }

    #[test]
    fn dropout_before_delay_resets() {
        let mut z = z2();
        let mut ev = Vec::new();
        for k in 0..2000 {
            let t = k as f64 * 0.001;
            // Picked up for 0.4 s twice: never trips.
            let zz = ((100..500).contains(&k) || (600..1000).contains(&k)).then_some(INSIDE);
            z.step(t, zz, false, &mut ev);
        }
        assert!(z.tripped_at().is_none());
    }

    #[test]
    fn block_holds_timer_reset_and_it_restarts_at_unblock() {
        let mut z = z2();
        let mut ev = Vec::new();
        for k in 0..3000 {
            let t = k as f64 * 0.001;
            // Inside from 0.1 s; blocked until 1.0 s.
            z.step(t, (k >= 100).then_some(INSIDE), k < 1000, &mut ev);
        }
        // Unblocked from the step at 1.0 s: the full 0.5-s delay from there.
        let t = z.tripped_at().expect("trips after unblock");
        assert!((t - 1.5).abs() < 1e-9, "{t}");
        // Never trips while the block persists.
        let mut z = z2();
        for k in 0..3000 {
            z.step(k as f64 * 0.001, Some(INSIDE), true, &mut ev);
        }
        assert!(z.tripped_at().is_none());
        // A zone not blocked by PSB ignores it.
        let mut z = Zone::new(&ZoneSettings {
            blocked_by_psb: false,
            ..ZoneSettings {
                zone: crate::event::ZoneId::Z2,
                enabled: true,
                reach_pu: 0.72,
                angle_deg: 84.29,
                delay_s: 0.5,
                blocked_by_psb: true,
            }
        })
        .unwrap();
        for k in 0..1000 {
            z.step(k as f64 * 0.001, Some(INSIDE), true, &mut ev);
        }
        assert!((z.tripped_at().unwrap() - 0.5).abs() < 1e-9);
    }

    #[test]
    fn disabled_zone_is_absent() {
        let s = ZoneSettings {
            zone: crate::event::ZoneId::Z1,
            enabled: false,
            reach_pu: 0.48,
            angle_deg: 84.29,
            delay_s: 0.0,
            blocked_by_psb: true,
        };
        assert!(Zone::new(&s).is_none());
    }
}
