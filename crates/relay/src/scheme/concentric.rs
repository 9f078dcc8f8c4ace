//! Two-blinder concentric timing scheme (`psb.scheme = "concentric"`, docs/relay.md §4.2).
//!
//! Two of the blinder quadrilaterals serve as an outer and an inner characteristic
//! (`concentric.outer`, `concentric.inner`; default OUT and MID). The time the trajectory
//! spends between them tells a swing (slow) from a fault (fast), as in the classic dual
//! quadrilateral out-of-step element of numerical relays, with two independent timers:
//!
//! 1. **Band timer.** Measures the uninterrupted dwell in the band (inside the outer, outside
//!    the inner characteristic); it starts at the first step in the band.
//! 2. **Blocking timer.** Entering the inner characteristic from the band after a dwell of at
//!    least `block_delay_cycles` declares a swing: PSB asserts.
//! 3. **Tripping timer.** Entering it after a dwell of at least `trip_delay_cycles` arms the
//!    out-of-step element for this pass and records the entry side of the blinder axis.
//!    The two timers are independent: with a trip delay above the block delay a fast swing
//!    is blocked but not tripped.
//! 4. **Pole-slip counter.** An armed pass that leaves the *outer* characteristic on the side
//!    opposite to its entry is a pole slip and is counted. With `ost.trip_on = way_out` the
//!    OST trips when the count reaches `slips_to_trip` (and at every further slip); with
//!    `way_in` it trips when the pass that would complete that count crosses the blinder
//!    axis inside the inner characteristic. The count resets after the trajectory has stayed
//!    outside the outer characteristic for `count_reset_s`.
//! 5. **Blocking reset.** PSB drops `psb.reset_delay_s` after the trajectory leaves the outer
//!    characteristic, or once it has stayed inside the inner characteristic for
//!    `unblock_s` (a fault during the swing; 0 disables): then the zones may trip, and PSB
//!    cannot assert again until the trajectory has left the outer characteristic.

use crate::event::{log, Element, EventKind, RelayEvent};
use crate::settings::{RelaySettings, TripOn};

use super::{Blocking, Obs, Pass, SchemeOutput, TIME_EPS_S};

/// State of the concentric scheme; see the module docs for the rules.
#[derive(Debug, Clone)]
pub struct Concentric {
    outer: usize,
    inner: usize,
    block_s: f64,
    trip_s: f64,
    unblock_s: f64,
    slips_to_trip: u32,
    count_reset_s: f64,
    reset_delay_s: f64,
    trip_on: TripOn,
    ost_enabled: bool,
    band_since: Option<f64>,
    blocking: Blocking,
    /// PSB was dropped by the unblock timer: no new block until the outer is left.
    unblocked: bool,
    inner_since: Option<f64>,
    pass: Option<Pass>,
    slips: u32,
    outside_since: Option<f64>,
}

impl Concentric {
    pub fn new(s: &RelaySettings) -> Concentric {
        let c = &s.concentric;
        Concentric {
            outer: c.outer.index(),
            inner: c.inner.index(),
            block_s: c.block_delay_cycles * s.cycle_s(),
            trip_s: c.trip_delay_cycles * s.cycle_s(),
            unblock_s: c.unblock_s,
            slips_to_trip: c.slips_to_trip.max(1),
            count_reset_s: c.count_reset_s,
            reset_delay_s: s.psb_reset_delay_s,
            trip_on: s.ost_trip_on,
            ost_enabled: s.ost_enabled,
            band_since: None,
            blocking: Blocking::default(),
            unblocked: false,
            inner_since: None,
            pass: None,
            slips: 0,
            outside_since: None,
        }
    }

    /// The timers that run between membership changes: the PSB reset delay, the unblock
    /// timer inside the inner characteristic, the slip counter's reset outside the outer.
    pub(crate) fn deadline(&self) -> f64 {
        let unblock = match self.inner_since {
            Some(t0) if self.blocking.on && self.unblock_s > 0.0 => t0 + self.unblock_s,
            _ => f64::INFINITY,
        };
        let count = match self.outside_since {
            Some(t0) if self.slips > 0 => t0 + self.count_reset_s,
            _ => f64::INFINITY,
        };
        self.blocking
            .deadline(self.reset_delay_s)
            .min(unblock)
            .min(count)
    }

    pub(crate) fn step(&mut self, o: &Obs, events: &mut Vec<RelayEvent>) -> SchemeOutput {
        let t = o.t;
        let (a, b) = (self.outer, self.inner);
        let (in_a, in_b) = (o.now[a], o.now[b]);
        let band = in_a && !in_b;
        let was_band = o.was[a] && !o.was[b];
        // 1–3. Band timer; block and trip timers on entering the inner characteristic.
        if o.entered(b) && was_band {
            let dwell = self.band_since.map_or(0.0, |t0| t - t0);
            if dwell >= self.block_s - TIME_EPS_S && !self.unblocked {
                self.blocking.assert(t, events);
            }
            // The first armed entry of this visit of the outer characteristic sets the entry
            // side; a re-entry from the far band does not replace it.
            if self.ost_enabled && dwell >= self.trip_s - TIME_EPS_S && self.pass.is_none() {
                self.pass = Some(Pass::new(o.side()));
            }
        }
        if !band {
            self.band_since = None;
        } else if !was_band {
            self.band_since = Some(t);
        }
        // 5. Unblock timer inside the inner characteristic; reset outside the outer one.
        if self.blocking.on && in_b {
            let since = *self.inner_since.get_or_insert(t);
            if self.unblock_s > 0.0 && t - since >= self.unblock_s - TIME_EPS_S {
                self.blocking.drop(t, events);
                self.unblocked = true;
            }
        } else {
            self.inner_since = None;
        }
        self.blocking.supervise(t, in_a, self.reset_delay_s, events);
        if !in_a {
            self.unblocked = false;
        }
        // 4. Pole slips.
        self.ost(o, events);
        if in_a {
            self.outside_since = None;
        } else {
            let since = *self.outside_since.get_or_insert(t);
            if t - since >= self.count_reset_s - TIME_EPS_S {
                self.slips = 0;
            }
        }
        SchemeOutput {
            psb: self.blocking.on,
        }
    }

    fn ost(&mut self, o: &Obs, events: &mut Vec<RelayEvent>) {
        let Some(p) = self.pass.as_mut() else {
            return;
        };
        let s = o.side();
        let (a, b) = (self.outer, self.inner);
        if o.now[a] {
            let crossed = p.see(s);
            let last_needed = self.slips + 1 >= self.slips_to_trip;
            if self.trip_on == TripOn::WayIn && crossed && o.now[b] && last_needed && !p.fired {
                p.fired = true;
                log(events, o.t, Element::Ost, EventKind::Trip);
            }
        } else if o.was[a] {
            if p.slipped_on_exit(s) {
                self.slips += 1;
                if self.trip_on == TripOn::WayOut && self.slips >= self.slips_to_trip {
                    log(events, o.t, Element::Ost, EventKind::Trip);
                }
            }
            self.pass = None;
        }
    }
}
