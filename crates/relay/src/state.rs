//! The relay's state at given instants, rebuilt from its event log and its measurements:
//! what the trace's `relay_*` columns hold (one row per trace instant).

use num_complex::Complex64;

use crate::event::{Element, EventKind, Level, RelayEvent, ZoneId};

/// The relay's state after every event logged at or before an instant.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct RelayState {
    /// The innermost blinder region the impedance is in (`None`: outside OUT).
    pub region: Option<Level>,
    /// PSB asserted.
    pub psb: bool,
    /// Zones picked up and not yet dropped out or tripped, in zone order.
    pub picked_up: Vec<ZoneId>,
    /// Elements that have tripped so far (zones, OST), in order of their first trip.
    pub tripped: Vec<Element>,
}

impl RelayState {
    /// The region's name (`OUT`, `MID`, `INN`) or `none`.
    pub fn region_name(&self) -> &'static str {
        self.region.map_or("none", |l| Element::Region(l).name())
    }
}

/// `;`-separated names (`Z1;Z3`), empty for none.
pub fn join_names<T: Copy>(items: &[T], name: impl Fn(T) -> &'static str) -> String {
    items.iter().map(|&x| name(x)).collect::<Vec<_>>().join(";")
}

/// The state after each instant of `t` (ascending), from the time-ordered `events`: after
/// every event logged at or before `t[k]`, or strictly before it where `before[k]` is set
/// (the row just before a switching at `t[k]`, whose events the row after it caused; a
/// missing flag is unset).
pub fn states_at(events: &[RelayEvent], t: &[f64], before: &[bool]) -> Vec<RelayState> {
    let mut inside = [false; 3];
    let mut s = RelayState::default();
    let mut next = 0;
    let mut out = Vec::with_capacity(t.len());
    for (k, &tk) in t.iter().enumerate() {
        let strict = before.get(k).copied().unwrap_or(false);
        while next < events.len() && (events[next].t_s < tk || (!strict && events[next].t_s == tk))
        {
            let e = events[next];
            next += 1;
            match (e.element, e.event) {
                (Element::Region(l), EventKind::Entered) => inside[l.index()] = true,
                (Element::Region(l), EventKind::Left) => inside[l.index()] = false,
                (Element::Psb, EventKind::On) => s.psb = true,
                (Element::Psb, EventKind::Off) => s.psb = false,
                (Element::Zone(z), EventKind::Pickup) if !s.picked_up.contains(&z) => {
                    s.picked_up.push(z);
                    s.picked_up.sort();
                }
                (Element::Zone(z), EventKind::Dropout | EventKind::Trip) => {
                    s.picked_up.retain(|&p| p != z);
                }
                _ => {}
            }
            if e.event == EventKind::Trip && !s.tripped.contains(&e.element) {
                s.tripped.push(e.element);
            }
        }
        s.region = Level::ALL.into_iter().rev().find(|l| inside[l.index()]);
        out.push(s.clone());
    }
    out
}

/// The sampled front end's latest estimate at or before each instant of `t` (ascending),
/// as the relay holds it between processing instants (strictly before where `before[k]`
/// is set, as in [`states_at`]); `None` before the first estimate. `estimated` is
/// [`crate::RelayOutcome::estimated`] (time-ordered).
pub fn held_at(
    estimated: &[(f64, Complex64)],
    t: &[f64],
    before: &[bool],
) -> Vec<Option<Complex64>> {
    let mut next = 0;
    let mut last = None;
    t.iter()
        .enumerate()
        .map(|(k, &tk)| {
            // The front end's instants and the trace's are the same sampling grid computed
            // two ways: allow for rounding.
            let tol = 1e-9 * tk.abs().max(1.0);
            let until = if before.get(k).copied().unwrap_or(false) {
                tk - tol
            } else {
                tk + tol
            };
            while next < estimated.len() && estimated[next].0 < until {
                last = Some(estimated[next].1);
                next += 1;
            }
            last
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn e(t: f64, el: &str, ev: &str) -> RelayEvent {
        RelayEvent::from_names(t, el, ev).unwrap()
    }

    #[test]
    fn state_follows_the_log() {
        let log = [
            e(1.0, "OUT", "entered"),
            e(1.1, "MID", "entered"),
            e(1.1, "PSB", "on"),
            e(1.2, "Z3", "pickup"),
            e(1.2, "Z2", "pickup"),
            e(1.3, "Z2", "dropout"),
            e(1.4, "INN", "entered"),
            e(1.5, "Z3", "trip"),
            e(1.6, "INN", "left"),
            e(1.6, "OST", "trip"),
            e(1.7, "MID", "left"),
            e(1.7, "PSB", "off"),
            e(1.8, "OUT", "left"),
        ];
        let t = [0.5, 1.0, 1.15, 1.25, 1.45, 1.55, 1.65, 1.75, 2.0];
        let s = states_at(&log, &t, &[]);
        let regions: Vec<&str> = s.iter().map(|x| x.region_name()).collect();
        assert_eq!(
            regions,
            ["none", "OUT", "MID", "MID", "INN", "INN", "MID", "OUT", "none"]
        );
        let psb: Vec<bool> = s.iter().map(|x| x.psb).collect();
        assert_eq!(
            psb,
            [false, false, true, true, true, true, true, false, false]
        );
        assert_eq!(s[3].picked_up, [ZoneId::Z2, ZoneId::Z3]);
        assert_eq!(s[4].picked_up, [ZoneId::Z3]);
        assert!(s[5].picked_up.is_empty());
        assert_eq!(join_names(&s[5].tripped, Element::name), "Z3");
        assert_eq!(join_names(&s[8].tripped, Element::name), "Z3;OST");
        assert_eq!(join_names(&s[0].tripped, Element::name), "");
        // A switching at 1.1: the row before it has not seen the events logged at 1.1.
        let t = [1.0, 1.1, 1.1, 1.2];
        let s = states_at(&log, &t, &[false, true, false, false]);
        let regions: Vec<&str> = s.iter().map(|x| x.region_name()).collect();
        assert_eq!(regions, ["OUT", "OUT", "MID", "MID"]);
        assert_eq!((s[1].psb, s[2].psb), (false, true));
    }

    #[test]
    fn estimates_are_held_between_processing_instants() {
        let z = |r: f64| Complex64::new(r, 1.0);
        let est = [(0.02, z(1.0)), (0.04, z(2.0))];
        let t = [0.0, 0.01, 0.02 - 1e-12, 0.03, 0.04, 0.05];
        assert_eq!(
            held_at(&est, &t, &[]),
            [
                None,
                None,
                Some(z(1.0)),
                Some(z(1.0)),
                Some(z(2.0)),
                Some(z(2.0))
            ]
        );
        // A switching at 0.04: the row before it holds the previous estimate.
        let t = [0.03, 0.04, 0.04];
        assert_eq!(
            held_at(&est, &t, &[false, true, false]),
            [Some(z(1.0)), Some(z(1.0)), Some(z(2.0))]
        );
    }
}
