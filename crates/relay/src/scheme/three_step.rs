//! Three-step resistive blinder scheme (`psb.scheme = "three_step"`, the paper's §IV-A).
//!
//! Three nested blinder quadrilaterals OUT ⊃ MID ⊃ INN (eq. R4) and these rules, evaluated in
//! this order at every step:
//!
//! 1. **Region events** are logged by the relay before the scheme runs (module
//!    [`super`]).
//! 2. **ΔT timer.** The timer measures how long the trajectory has been in the band between
//!    OUT and MID (inside OUT, outside MID) without interruption: it starts at the first step
//!    in the band and stops when the trajectory leaves the band either way. Normally the band
//!    is entered by crossing OUT from outside; it may also be entered from inside MID (e.g.
//!    when a fault inside MID is cleared and the post-fault point lies in the band).
//! 3. **Swing or fault.** On entering MID *from the band*: if the trajectory spent at least
//!    ΔT_PSB = `psb.delta_t_cycles / f_nominal` in the band (1 ns tolerance), a power swing is
//!    declared and PSB asserts; otherwise the event is a fault and nothing is blocked.
//!    Entering MID without having been in the band at the previous step (the trajectory
//!    appeared inside MID: fault inception, phase jump, reclosing) declares nothing.
//!
//!    Why the band dwell rather than "time since OUT was entered": the phasor path sees a
//!    fault as a jump straight into MID, the sampled path as a passage of about one cycle
//!    through the band; with the dwell rule both paths classify the fault, and a post-fault
//!    swing that starts inside OUT, the same way.
//! 4. **PSB reset.** PSB stays asserted while the trajectory is inside OUT. From the first
//!    step outside OUT it drops once `psb.reset_delay_s` has elapsed (at that same step when the
//!    delay is 0); re-entering OUT before then cancels the reset. A fault during a swing does
//!    not unblock (no fault-during-swing detector is modelled).
//! 5. **OST** (if `ost.enabled`). An entry into INN while PSB is asserted arms the element and
//!    records the entry side: the sign of the blinder resistance `r_b` (eq. R2), i.e. which
//!    side of the blinder axis (the line through the origin at the blinder angle) the point is
//!    on. With `trip_on = way_out`, leaving INN on the opposite side is a pole slip; with
//!    `way_in`, the first step inside INN on the opposite side is. Returning to the entry side
//!    is not a slip. Each slip issues an OST `trip` event and is counted; at most one per INN
//!    visit. If the exit point is unknown (no measurement) the last side seen inside INN is
//!    used.
//!

use crate::event::RelayEvent;
use crate::settings::{RelaySettings, TripOn};

use super::{pass_step, Blocking, Obs, Pass, SchemeOutput, TIME_EPS_S};

/// State of the three-step blinder scheme; see the module docs for the rules.
#[derive(Debug, Clone)]
pub struct ThreeStepBlinder {
    delta_t_s: f64,
    reset_delay_s: f64,
    trip_on: TripOn,
    ost_enabled: bool,
    /// Since when the trajectory has been in the OUT–MID band without interruption.
    band_since: Option<f64>,
    /// PSB, dropping `reset_delay_s` after leaving OUT (rule 4).
    blocking: Blocking,
    /// The armed pass through INN.
    visit: Option<Pass>,
}

impl ThreeStepBlinder {
    pub fn new(s: &RelaySettings) -> ThreeStepBlinder {
        ThreeStepBlinder {
            delta_t_s: s.psb_delta_t_s(),
            reset_delay_s: s.psb_reset_delay_s,
            trip_on: s.ost_trip_on,
            ost_enabled: s.ost_enabled,
            band_since: None,
            blocking: Blocking::default(),
            visit: None,
        }
    }

    /// Is PSB asserted (after the last step)?
    pub fn psb(&self) -> bool {
        self.blocking.on
    }

    /// Only the PSB reset delay runs between membership changes.
    pub(crate) fn deadline(&self) -> f64 {
        self.blocking.deadline(self.reset_delay_s)
    }

    pub(crate) fn step(&mut self, o: &Obs, events: &mut Vec<RelayEvent>) -> SchemeOutput {
        let (t, now, was) = (o.t, o.now, o.was);
        // 2–3. Band dwell timer; swing or fault on entering MID from the band.
        let (band, was_band) = (now[0] && !now[1], was[0] && !was[1]);
        if o.entered(1) && was_band {
            let dwell = self.band_since.map_or(0.0, |t0| t - t0);
            if dwell >= self.delta_t_s - TIME_EPS_S {
                self.blocking.assert(t, events);
            }
        }
        if !band {
            self.band_since = None;
        } else if !was_band {
            self.band_since = Some(t);
        }
        // 4. PSB reset.
        self.blocking
            .supervise(t, now[0], self.reset_delay_s, events);
        // 5. OST: a pass through INN, armed on entry while PSB is asserted.
        if self.ost_enabled {
            let s = o.side();
            if o.entered(2) {
                self.visit = self.blocking.on.then_some(Pass::new(s));
            }
            pass_step(&mut self.visit, now[2], s, self.trip_on, t, events);
        }
        SchemeOutput {
            psb: self.blocking.on,
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::relay::Relay;
    use crate::settings::RelaySettings;
    use num_complex::Complex64;

    /// Losing the measurement inside INN after crossing the axis: the last side seen inside
    /// INN is the exit side, so way_out still trips; before crossing it does not.
    #[test]
    fn ost_exit_without_measurement_uses_last_side() {
        for (r_last, slip) in [(-0.1, true), (0.1, false)] {
            let mut s = Relay::new(&RelaySettings::default());
            let mut t = 0.0;
            // Slowly from R = 1.2 to r_last along X = 0.3 at 1 pu/s, 1 ms steps.
            let mut r = 1.2;
            while r > r_last {
                s.step(t, Some(Complex64::new(r, 0.3)));
                r -= 0.001;
                t += 0.001;
            }
            assert!(s.psb());
            s.step(t, None);
            let osts = s
                .events()
                .iter()
                .filter(|e| e.element == crate::event::Element::Ost)
                .count();
            assert_eq!(osts, usize::from(slip), "r_last {r_last}: {:?}", s.events());
        }
    }
}
