//! Was the relay right? Compare its outcome with what the simulation says happened
//! (docs/relay.md §5).
//!
//! # Rules
//!
//! A *zone trip* below means a zone `trip` event **outside** the fault window. Zone trips
//! inside the window `[start, end]` (inclusive) are the relay doing its job for the fault and
//! are ignored by every rule; callers who want to credit the front-end latency should widen
//! the window by it (about one cycle for the sampled path). An *OST* is any OST `trip`
//! event, wherever it falls. The first matching rule wins.
//!
//! **Stable swing** (the system stays in synchronism):
//! 1. an OST → `false_ost`;
//! 2. a zone trip → `zone_trip_on_stable_swing`;
//! 3. otherwise → `correct`.
//!
//! **Pole slip** (the system loses synchronism):
//! 4. the trajectory never entered OUT → `not_detected`;
//! 5. a zone trip strictly before the first OST, or any zone trip when there is no OST →
//!    `zone_trip_before_ost`;
//! 6. no OST → `missed_ost`;
//! 7. otherwise → `correct` (a zone trip at or after the first OST is harmless: the OST has
//!    already opened the line).
//!
//! **Fault** (a fault with no swing afterwards):
//! 8. an OST → `false_ost`;
//! 9. a zone trip (after the fault is cleared the system is healthy, so this is a trip on a
//!    stable system) → `zone_trip_on_stable_swing`;
//! 10. otherwise → `correct`. Whether the zones *should* have tripped for the fault itself
//!     depends on its location and the coordination, which this verdict does not know, so
//!     dependability for the fault is not judged here.
//!
//! **No swing** (nothing moved enough to be a swing):
//! 11. an OST → `false_ost`;
//! 12. a zone trip → `zone_trip_on_stable_swing` (the system is in synchronism and the relay
//!     tripped; the same malfunction class as rule 2);
//! 13. otherwise → `no_swing` (nothing to judge).

use serde::Serialize;

use crate::event::{Element, EventKind};
use crate::relay::RelayOutcome;

/// What the simulation says happened.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GroundTruth {
    StableSwing,
    PoleSlip,
    Fault,
    NoSwing,
}

impl GroundTruth {
    pub const ALL: [GroundTruth; 4] = [
        GroundTruth::StableSwing,
        GroundTruth::PoleSlip,
        GroundTruth::Fault,
        GroundTruth::NoSwing,
    ];

    /// The serialised name (`stable_swing`, …).
    pub fn as_str(self) -> &'static str {
        match self {
            GroundTruth::StableSwing => "stable_swing",
            GroundTruth::PoleSlip => "pole_slip",
            GroundTruth::Fault => "fault",
            GroundTruth::NoSwing => "no_swing",
        }
    }

    /// As a person reads it (`pole slip`).
    pub fn label(self) -> &'static str {
        match self {
            GroundTruth::StableSwing => "stable swing",
            GroundTruth::PoleSlip => "pole slip",
            GroundTruth::Fault => "fault",
            GroundTruth::NoSwing => "no swing",
        }
    }

    pub fn parse(s: &str) -> Option<GroundTruth> {
        GroundTruth::ALL.into_iter().find(|g| g.as_str() == s)
    }
}

/// [`GroundTruth::label`].
impl std::fmt::Display for GroundTruth {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.label())
    }
}

/// [`Verdict::label`].
impl std::fmt::Display for Verdict {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.label())
    }
}

/// The judgement of the relay's behaviour.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    Correct,
    ZoneTripOnStableSwing,
    FalseOst,
    MissedOst,
    ZoneTripBeforeOst,
    NotDetected,
    NoSwing,
}

impl Verdict {
    /// Every verdict, the correct one first (the order of legends and tallies).
    pub const ALL: [Verdict; 7] = [
        Verdict::Correct,
        Verdict::ZoneTripOnStableSwing,
        Verdict::FalseOst,
        Verdict::MissedOst,
        Verdict::ZoneTripBeforeOst,
        Verdict::NotDetected,
        Verdict::NoSwing,
    ];

    pub fn parse(s: &str) -> Option<Verdict> {
        Verdict::ALL.into_iter().find(|v| v.as_str() == s)
    }

    /// The relay did the right thing, or there was nothing to do (the report's green class).
    pub fn is_good(self) -> bool {
        match self {
            Verdict::Correct | Verdict::NoSwing => true,
            Verdict::ZoneTripOnStableSwing
            | Verdict::FalseOst
            | Verdict::MissedOst
            | Verdict::ZoneTripBeforeOst
            | Verdict::NotDetected => false,
        }
    }

    /// As a person reads it (`zone trip on a stable swing`).
    pub fn label(self) -> &'static str {
        match self {
            Verdict::Correct => "correct",
            Verdict::ZoneTripOnStableSwing => "zone trip on a stable swing",
            Verdict::FalseOst => "false out-of-step trip",
            Verdict::MissedOst => "missed out-of-step trip",
            Verdict::ZoneTripBeforeOst => "zone trip before the out-of-step trip",
            Verdict::NotDetected => "swing not detected",
            Verdict::NoSwing => "no swing",
        }
    }

    /// The serialised name (`correct`, `zone_trip_on_stable_swing`, …).
    pub fn as_str(self) -> &'static str {
        match self {
            Verdict::Correct => "correct",
            Verdict::ZoneTripOnStableSwing => "zone_trip_on_stable_swing",
            Verdict::FalseOst => "false_ost",
            Verdict::MissedOst => "missed_ost",
            Verdict::ZoneTripBeforeOst => "zone_trip_before_ost",
            Verdict::NotDetected => "not_detected",
            Verdict::NoSwing => "no_swing",
        }
    }
}

/// Judge `outcome` against `truth` by the rules in the module docs. `fault_window` is
/// `(start, end)` in seconds (either order; a window with a NaN bound is ignored).
pub fn verdict(
    truth: GroundTruth,
    outcome: &RelayOutcome,
    fault_window: Option<(f64, f64)>,
) -> Verdict {
    let window = fault_window
        .filter(|(a, b)| !a.is_nan() && !b.is_nan())
        .map(|(a, b)| (a.min(b), a.max(b)));
    let in_window = |t: f64| window.is_some_and(|(a, b)| t >= a && t <= b);
    let first_zone_trip = outcome
        .events
        .iter()
        .filter(|e| e.zone_trip().is_some() && !in_window(e.t_s))
        .map(|e| e.t_s)
        .reduce(f64::min);
    let first_ost = outcome
        .events
        .iter()
        .filter(|e| e.is(Element::Ost, EventKind::Trip))
        .map(|e| e.t_s)
        .reduce(f64::min);
    match truth {
        GroundTruth::StableSwing | GroundTruth::Fault | GroundTruth::NoSwing => {
            if first_ost.is_some() {
                Verdict::FalseOst
            } else if first_zone_trip.is_some() {
                Verdict::ZoneTripOnStableSwing
            } else if truth == GroundTruth::NoSwing {
                Verdict::NoSwing
            } else {
                Verdict::Correct
            }
        }
        GroundTruth::PoleSlip => {
            if !outcome.entered_outer {
                Verdict::NotDetected
            } else if first_zone_trip.is_some_and(|z| first_ost.is_none_or(|o| z < o)) {
                Verdict::ZoneTripBeforeOst
            } else if first_ost.is_none() {
                Verdict::MissedOst
            } else {
                Verdict::Correct
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::event::RelayEvent;

    fn out(events: &[(f64, &str, &str)]) -> RelayOutcome {
        RelayOutcome::from_events(
            events
                .iter()
                .map(|&(t, el, ev)| RelayEvent::from_names(t, el, ev).unwrap())
                .collect(),
            Vec::new(),
        )
    }

    const OUT: (f64, &str, &str) = (0.1, "OUT", "entered");
    const W: Option<(f64, f64)> = Some((1.0, 1.1));

    #[test]
    fn serialised_names() {
        let all = [
            Verdict::Correct,
            Verdict::ZoneTripOnStableSwing,
            Verdict::FalseOst,
            Verdict::MissedOst,
            Verdict::ZoneTripBeforeOst,
            Verdict::NotDetected,
            Verdict::NoSwing,
        ];
        for v in all {
            assert_eq!(serde_json::to_value(v).unwrap(), v.as_str());
        }
        assert_eq!(
            serde_json::to_value(GroundTruth::StableSwing).unwrap(),
            "stable_swing"
        );
    }

    #[test]
    fn rules_1_to_3_stable_swing() {
        use GroundTruth::StableSwing as S;
        // 1: OST first, even with a zone trip.
        let o = out(&[OUT, (0.5, "OST", "trip"), (0.6, "Z2", "trip")]);
        assert_eq!(verdict(S, &o, None), Verdict::FalseOst);
        // 2: zone trip outside the window.
        let o = out(&[OUT, (0.5, "Z3", "trip")]);
        assert_eq!(verdict(S, &o, W), Verdict::ZoneTripOnStableSwing);
        // The same trip inside the window is the fault being cleared: 3.
        let o = out(&[OUT, (1.05, "Z1", "trip")]);
        assert_eq!(verdict(S, &o, W), Verdict::Correct);
        assert_eq!(verdict(S, &o, None), Verdict::ZoneTripOnStableSwing);
        // Window bounds inclusive and order-insensitive.
        let o = out(&[OUT, (1.1, "Z1", "trip")]);
        assert_eq!(verdict(S, &o, Some((1.1, 1.0))), Verdict::Correct);
        // 3: nothing tripped.
        assert_eq!(verdict(S, &out(&[OUT]), None), Verdict::Correct);
    }

    #[test]
    fn rules_4_to_7_pole_slip() {
        use GroundTruth::PoleSlip as P;
        // 4: never entered OUT, even if something else happened.
        assert_eq!(verdict(P, &out(&[]), None), Verdict::NotDetected);
        // 5: zone trip before the OST, and zone trip with no OST.
        let o = out(&[OUT, (0.5, "Z3", "trip"), (0.7, "OST", "trip")]);
        assert_eq!(verdict(P, &o, None), Verdict::ZoneTripBeforeOst);
        let o = out(&[OUT, (0.5, "Z3", "trip")]);
        assert_eq!(verdict(P, &o, None), Verdict::ZoneTripBeforeOst);
        // ... but not when that trip is inside the fault window: then 7.
        let o = out(&[OUT, (1.02, "Z1", "trip"), (1.5, "OST", "trip")]);
        assert_eq!(verdict(P, &o, W), Verdict::Correct);
        // 6: no OST, no zone trip.
        let o = out(&[OUT, (0.3, "PSB", "on")]);
        assert_eq!(verdict(P, &o, None), Verdict::MissedOst);
        // 7: OST first; a zone trip at the same instant or later is fine.
        let o = out(&[OUT, (0.7, "OST", "trip"), (0.7, "Z1", "trip")]);
        assert_eq!(verdict(P, &o, None), Verdict::Correct);
        let o = out(&[OUT, (0.7, "OST", "trip"), (2.0, "Z3", "trip")]);
        assert_eq!(verdict(P, &o, None), Verdict::Correct);
    }

    #[test]
    fn rules_8_to_10_fault() {
        use GroundTruth::Fault as F;
        let o = out(&[OUT, (1.01, "Z1", "trip"), (1.3, "OST", "trip")]);
        assert_eq!(verdict(F, &o, W), Verdict::FalseOst);
        let o = out(&[OUT, (1.01, "Z1", "trip"), (1.6, "Z2", "trip")]);
        assert_eq!(verdict(F, &o, W), Verdict::ZoneTripOnStableSwing);
        let o = out(&[OUT, (1.01, "Z1", "trip")]);
        assert_eq!(verdict(F, &o, W), Verdict::Correct);
        // Not tripping for the fault is not judged.
        assert_eq!(verdict(F, &out(&[OUT]), W), Verdict::Correct);
    }

    #[test]
    fn rules_11_to_13_no_swing() {
        use GroundTruth::NoSwing as N;
        let o = out(&[(0.2, "OST", "trip")]);
        assert_eq!(verdict(N, &o, None), Verdict::FalseOst);
        let o = out(&[(0.2, "Z3", "trip")]);
        assert_eq!(verdict(N, &o, None), Verdict::ZoneTripOnStableSwing);
        let o = out(&[(1.05, "Z1", "trip")]);
        assert_eq!(verdict(N, &o, W), Verdict::NoSwing);
        assert_eq!(verdict(N, &out(&[]), None), Verdict::NoSwing);
        // A NaN window is ignored.
        assert_eq!(
            verdict(N, &o, Some((f64::NAN, 2.0))),
            Verdict::ZoneTripOnStableSwing
        );
    }
}
