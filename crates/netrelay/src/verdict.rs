//! Was each relay right? Its outcome against what the network did (docs/network-relays.md
//! §4), extending the SMIB relay's verdicts (`gfmswing_relay::verdict`) to many relays: a
//! fault on the relay's own line, a fault elsewhere, a stable swing, or loss of synchronism
//! with an electrical centre on some line.
//!
//! # Rules
//!
//! A fault's *window* is `[start, end]`: from its inception to its removal (`duration_s`) or
//! to the instant its line is isolated at both ends, else the end of the run. A *zone trip*
//! is a zone `trip` event; an *OST* an OST `trip` event. The first matching rule wins.
//!
//! 1. A fault on the relay's own line, and no zone trip in its window although one was due —
//!    zone 1 picked up in the window, or the window lasted at least zone 2's delay →
//!    `missed_fault`.
//! 2. A zone trip inside the window of a fault on another branch (or at a bus), not inside
//!    an own-line fault's window → `trip_on_fault_elsewhere` (an overreach or a backup
//!    operation: the primary protection should have cleared it first).
//!
//! **In synchronism** (no device lost synchronism):
//! 3. an OST, or a zone trip outside every fault window → `trip_on_stable_swing`;
//! 4. otherwise → `correct`.
//!
//! **Loss of synchronism** (some device passed 180° against the reference):
//! 5. a zone trip outside every fault window strictly before the relay's first OST (any, when
//!    it has none) → `zone_trip_on_out_of_step`;
//! 6. its line holds the electrical centre and no OST → `missed_ost_at_centre`;
//! 7. its line does not hold the centre and an OST → `ost_away_from_centre`;
//! 8. otherwise → `correct`.
//!
//! The **electrical centre** of a run ([`electrical_centre`]) is every line across which the
//! bus voltage angle difference passes ±180° (unwrapped over the trace; rows where either
//! bus is below 0.05 pu are skipped, the angle being undefined there).

use gfmswing_network::{BranchId, BranchKind, Network};
use gfmswing_relay::{Element, EventKind, RelayOutcome, ZoneId};
use num_complex::Complex64;
use serde::Serialize;

/// A relay's verdict.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum NetVerdict {
    Correct,
    MissedFault,
    TripOnFaultElsewhere,
    TripOnStableSwing,
    ZoneTripOnOutOfStep,
    MissedOstAtCentre,
    OstAwayFromCentre,
}

impl NetVerdict {
    pub const ALL: [NetVerdict; 7] = [
        NetVerdict::Correct,
        NetVerdict::MissedFault,
        NetVerdict::TripOnFaultElsewhere,
        NetVerdict::TripOnStableSwing,
        NetVerdict::ZoneTripOnOutOfStep,
        NetVerdict::MissedOstAtCentre,
        NetVerdict::OstAwayFromCentre,
    ];

    pub fn as_str(self) -> &'static str {
        match self {
            NetVerdict::Correct => "correct",
            NetVerdict::MissedFault => "missed_fault",
            NetVerdict::TripOnFaultElsewhere => "trip_on_fault_elsewhere",
            NetVerdict::TripOnStableSwing => "trip_on_stable_swing",
            NetVerdict::ZoneTripOnOutOfStep => "zone_trip_on_out_of_step",
            NetVerdict::MissedOstAtCentre => "missed_ost_at_centre",
            NetVerdict::OstAwayFromCentre => "ost_away_from_centre",
        }
    }
}

/// A fault of the run and its window.
#[derive(Debug, Clone, PartialEq)]
pub struct FaultWindow {
    /// The faulted branch (`None`: a bus fault).
    pub branch: Option<BranchId>,
    pub start_s: f64,
    pub end_s: f64,
}

/// What the network did, for the verdicts.
#[derive(Debug, Clone, PartialEq)]
pub struct NetTruth {
    pub faults: Vec<FaultWindow>,
    pub lost_synchronism: bool,
    pub centre: Vec<BranchId>,
}

/// The verdict of a relay on `branch` with `outcome` (module rules; `z2_delay_s` is its zone
/// 2 delay, for rule 1).
pub fn net_verdict(
    branch: &BranchId,
    outcome: &RelayOutcome,
    z2_delay_s: f64,
    truth: &NetTruth,
) -> NetVerdict {
    let in_window = |t: f64, w: &FaultWindow| t >= w.start_s - 1e-9 && t <= w.end_s + 1e-9;
    let own: Vec<&FaultWindow> = truth
        .faults
        .iter()
        .filter(|w| w.branch.as_ref() == Some(branch))
        .collect();
    let zone_trips: Vec<f64> = outcome
        .events
        .iter()
        .filter(|e| e.zone_trip().is_some())
        .map(|e| e.t_s)
        .collect();
    let osts: Vec<f64> = outcome
        .events
        .iter()
        .filter(|e| e.is(Element::Ost, EventKind::Trip))
        .map(|e| e.t_s)
        .collect();
    // Rule 1.
    for w in &own {
        let tripped = zone_trips.iter().any(|&t| in_window(t, w));
        let z1_seen = outcome
            .events
            .iter()
            .any(|e| e.is(Element::Zone(ZoneId::Z1), EventKind::Pickup) && in_window(e.t_s, w));
        if !tripped && (z1_seen || w.end_s - w.start_s >= z2_delay_s - 1e-9) {
            return NetVerdict::MissedFault;
        }
    }
    // Rule 2.
    let in_own = |t: f64| own.iter().any(|w| in_window(t, w));
    let elsewhere = zone_trips.iter().any(|&t| {
        !in_own(t)
            && truth
                .faults
                .iter()
                .any(|w| w.branch.as_ref() != Some(branch) && in_window(t, w))
    });
    if elsewhere {
        return NetVerdict::TripOnFaultElsewhere;
    }
    let outside: Vec<f64> = zone_trips
        .iter()
        .copied()
        .filter(|&t| !truth.faults.iter().any(|w| in_window(t, w)))
        .collect();
    if !truth.lost_synchronism {
        // Rules 3–4.
        return if !osts.is_empty() || !outside.is_empty() {
            NetVerdict::TripOnStableSwing
        } else {
            NetVerdict::Correct
        };
    }
    // Rules 5–8.
    let first_ost = osts.first().copied().unwrap_or(f64::INFINITY);
    if outside.iter().any(|&t| t < first_ost) {
        return NetVerdict::ZoneTripOnOutOfStep;
    }
    let at_centre = truth.centre.contains(branch);
    match (at_centre, osts.is_empty()) {
        (true, true) => NetVerdict::MissedOstAtCentre,
        (false, false) => NetVerdict::OstAwayFromCentre,
        _ => NetVerdict::Correct,
    }
}

/// The lines across which the bus voltage angle difference passes ±180° (module docs):
/// `buses` the trace's bus numbers, `t` its row times, `v` its voltages row-major
/// (rows × buses). A line counts only while it is closed at both ends (`closed(line, t)`):
/// across an open line no current flows and no relay sees the swing, so an angle that
/// drifts across it (islands separating) is not a centre; the angle is followed afresh
/// from each reclosure.
pub fn electrical_centre(
    net: &Network,
    buses: &[u32],
    t: &[f64],
    v: &[Complex64],
    closed: &dyn Fn(&BranchId, f64) -> bool,
) -> Vec<BranchId> {
    let nb = buses.len();
    if nb == 0 {
        return Vec::new();
    }
    let rows = v.len() / nb;
    let col = |bus: u32| buses.iter().position(|&b| b == bus);
    let mut out = Vec::new();
    for br in net
        .branches
        .iter()
        .filter(|b| matches!(b.kind, BranchKind::Line))
    {
        let (Some(f), Some(to)) = (col(br.id.from), col(br.id.to)) else {
            continue;
        };
        let mut unwrapped: Option<f64> = None;
        let mut last = 0.0;
        let mut passed = false;
        for k in 0..rows {
            if !t.get(k).is_none_or(|&tk| closed(&br.id, tk)) {
                unwrapped = None;
                continue;
            }
            let (a, b) = (v[k * nb + f], v[k * nb + to]);
            if a.norm() < 0.05 || b.norm() < 0.05 {
                continue;
            }
            let d = (a * b.conj()).arg();
            let u = match unwrapped {
                None => d,
                Some(prev) => {
                    let mut step = d - last;
                    step -= (step / std::f64::consts::TAU).round() * std::f64::consts::TAU;
                    prev + step
                }
            };
            last = d;
            unwrapped = Some(u);
            if u.abs() >= std::f64::consts::PI {
                passed = true;
                break;
            }
        }
        if passed {
            out.push(br.id.clone());
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use gfmswing_relay::RelayEvent;

    fn line() -> BranchId {
        BranchId {
            from: 7,
            to: 8,
            ckt: "1".into(),
        }
    }

    fn other() -> BranchId {
        BranchId {
            from: 8,
            to: 9,
            ckt: "1".into(),
        }
    }

    fn outcome(ev: &[(f64, Element, EventKind)]) -> RelayOutcome {
        let mut r = gfmswing_relay::Relay::new(&gfmswing_relay::RelaySettings::default());
        // An empty relay's outcome, then the events given (the summary fields are not read).
        r.step(0.0, None);
        let mut o = r.finish();
        o.events = ev
            .iter()
            .map(|&(t, e, k)| RelayEvent::new(t, e, k))
            .collect();
        o
    }

    fn truth(faults: Vec<FaultWindow>, lost: bool, centre: Vec<BranchId>) -> NetTruth {
        NetTruth {
            faults,
            lost_synchronism: lost,
            centre,
        }
    }

    fn window(branch: Option<BranchId>, a: f64, b: f64) -> FaultWindow {
        FaultWindow {
            branch,
            start_s: a,
            end_s: b,
        }
    }

    const Z1: Element = Element::Zone(ZoneId::Z1);
    const Z2: Element = Element::Zone(ZoneId::Z2);

    #[test]
    fn rule_1_missed_fault_when_zone_1_saw_it_and_nothing_tripped() {
        let o = outcome(&[(0.2, Z1, EventKind::Pickup)]);
        let t = truth(vec![window(Some(line()), 0.2, 0.3)], false, vec![]);
        assert_eq!(net_verdict(&line(), &o, 0.5, &t), NetVerdict::MissedFault);
        // Seen only by zone 2 and removed before its delay: nothing was due.
        let o = outcome(&[(0.2, Z2, EventKind::Pickup)]);
        assert_eq!(net_verdict(&line(), &o, 0.5, &t), NetVerdict::Correct);
        // A fault that lasted longer than zone 2's delay was due a trip.
        let t = truth(vec![window(Some(line()), 0.2, 1.0)], false, vec![]);
        assert_eq!(net_verdict(&line(), &o, 0.5, &t), NetVerdict::MissedFault);
        let o = outcome(&[(0.2, Z1, EventKind::Pickup), (0.2, Z1, EventKind::Trip)]);
        assert_eq!(net_verdict(&line(), &o, 0.5, &t), NetVerdict::Correct);
    }

    #[test]
    fn rule_2_a_zone_trip_during_a_fault_elsewhere() {
        let o = outcome(&[(0.7, Z2, EventKind::Trip)]);
        let t = truth(vec![window(Some(other()), 0.2, 1.0)], false, vec![]);
        assert_eq!(
            net_verdict(&line(), &o, 0.5, &t),
            NetVerdict::TripOnFaultElsewhere
        );
        let t = truth(vec![window(None, 0.2, 1.0)], false, vec![]);
        assert_eq!(
            net_verdict(&line(), &o, 0.5, &t),
            NetVerdict::TripOnFaultElsewhere
        );
    }

    #[test]
    fn rules_3_and_4_in_synchronism_any_trip_after_the_faults_is_a_mis_operation() {
        let t = truth(vec![window(Some(other()), 0.2, 0.3)], false, vec![]);
        let zone = outcome(&[(1.5, Z2, EventKind::Trip)]);
        let ost = outcome(&[(1.5, Element::Ost, EventKind::Trip)]);
        assert_eq!(
            net_verdict(&line(), &zone, 0.5, &t),
            NetVerdict::TripOnStableSwing
        );
        assert_eq!(
            net_verdict(&line(), &ost, 0.5, &t),
            NetVerdict::TripOnStableSwing
        );
        let quiet = outcome(&[(1.0, Element::Psb, EventKind::On)]);
        assert_eq!(net_verdict(&line(), &quiet, 0.5, &t), NetVerdict::Correct);
    }

    #[test]
    fn rules_5_to_8_out_of_step_ost_only_at_the_centre() {
        let faults = vec![window(Some(other()), 0.2, 0.3)];
        let ost = outcome(&[(1.2, Element::Ost, EventKind::Trip)]);
        let none = outcome(&[(1.0, Element::Psb, EventKind::On)]);
        let zone_first = outcome(&[
            (1.1, Z1, EventKind::Trip),
            (1.2, Element::Ost, EventKind::Trip),
        ]);
        let at = truth(faults.clone(), true, vec![line()]);
        let away = truth(faults, true, vec![other()]);
        assert_eq!(
            net_verdict(&line(), &zone_first, 0.5, &at),
            NetVerdict::ZoneTripOnOutOfStep
        );
        assert_eq!(
            net_verdict(&line(), &none, 0.5, &at),
            NetVerdict::MissedOstAtCentre
        );
        assert_eq!(
            net_verdict(&line(), &ost, 0.5, &away),
            NetVerdict::OstAwayFromCentre
        );
        assert_eq!(net_verdict(&line(), &ost, 0.5, &at), NetVerdict::Correct);
        assert_eq!(net_verdict(&line(), &none, 0.5, &away), NetVerdict::Correct);
    }
}
