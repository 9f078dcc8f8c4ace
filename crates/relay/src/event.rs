//! The relay's event log: typed elements and event kinds (docs/relay.md §6).
//!
//! The spellings are those of `events.csv` and of every summary (`OUT`, `Z2`, `entered`, …):
//! [`Element::name`] and [`EventKind::name`] are the only place they are written, and every
//! match on the enums is exhaustive, so a new element or event is a compile error wherever it
//! must be handled (figures, COMTRADE digital channels, verdicts).

use serde::{Serialize, Serializer};

/// A distance zone.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum ZoneId {
    Z1,
    Z2,
    Z3,
}

impl ZoneId {
    /// Every zone, in reach order.
    pub const ALL: [ZoneId; 3] = [ZoneId::Z1, ZoneId::Z2, ZoneId::Z3];

    /// The element name in the event log (`Z1`).
    pub fn name(self) -> &'static str {
        match self {
            ZoneId::Z1 => "Z1",
            ZoneId::Z2 => "Z2",
            ZoneId::Z3 => "Z3",
        }
    }

    /// The settings table of the zone (`zone1`, as in `relay.zone1.reach_pu`).
    pub fn table(self) -> &'static str {
        match self {
            ZoneId::Z1 => "zone1",
            ZoneId::Z2 => "zone2",
            ZoneId::Z3 => "zone3",
        }
    }

    /// The zone of an element name (`Z2`).
    pub fn parse(s: &str) -> Option<ZoneId> {
        ZoneId::ALL.into_iter().find(|z| z.name() == s)
    }
}

impl Serialize for ZoneId {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl std::fmt::Display for ZoneId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A blinder (region) level of the swing schemes, outermost first.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Level {
    Outer,
    Middle,
    Inner,
}

impl Level {
    /// Outermost first (the index of a level in [`crate::Obs::now`]).
    pub const ALL: [Level; 3] = [Level::Outer, Level::Middle, Level::Inner];

    pub fn index(self) -> usize {
        match self {
            Level::Outer => 0,
            Level::Middle => 1,
            Level::Inner => 2,
        }
    }

    /// The settings name of the level (`relay.blinders.outer`).
    pub fn table(self) -> &'static str {
        match self {
            Level::Outer => "outer",
            Level::Middle => "middle",
            Level::Inner => "inner",
        }
    }
}

/// A level as a setting (`concentric.outer = "middle"`), by its table name.
impl gfmswing_params::Choice for Level {
    const NAMES: &'static [&'static str] = &["outer", "middle", "inner"];
    fn name(self) -> &'static str {
        self.table()
    }
    fn parse(s: &str) -> Option<Level> {
        Level::ALL.into_iter().find(|l| l.table() == s)
    }
}

/// What logged an event.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Element {
    /// A blinder region (`OUT`, `MID`, `INN`).
    Region(Level),
    /// Power-swing blocking (`PSB`).
    Psb,
    /// The power-swing detector's fault decision (`PSD`; continuous and SCV schemes).
    Psd,
    /// Out-of-step tripping (`OST`).
    Ost,
    /// A distance zone (`Z1` … `Z3`).
    Zone(ZoneId),
}

impl Element {
    /// Every element, in the order figures and COMTRADE channels list them.
    pub const ALL: [Element; 9] = [
        Element::Region(Level::Outer),
        Element::Region(Level::Middle),
        Element::Region(Level::Inner),
        Element::Psb,
        Element::Psd,
        Element::Ost,
        Element::Zone(ZoneId::Z1),
        Element::Zone(ZoneId::Z2),
        Element::Zone(ZoneId::Z3),
    ];

    /// The element's name in `events.csv`.
    pub fn name(self) -> &'static str {
        match self {
            Element::Region(Level::Outer) => "OUT",
            Element::Region(Level::Middle) => "MID",
            Element::Region(Level::Inner) => "INN",
            Element::Psb => "PSB",
            Element::Psd => "PSD",
            Element::Ost => "OST",
            Element::Zone(z) => z.name(),
        }
    }

    pub fn parse(s: &str) -> Option<Element> {
        Element::ALL.into_iter().find(|e| e.name() == s)
    }
}

impl Serialize for Element {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl std::fmt::Display for Element {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// What happened to an element.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum EventKind {
    /// The impedance entered a region.
    Entered,
    /// The impedance left a region.
    Left,
    /// PSB asserted.
    On,
    /// PSB dropped.
    Off,
    /// A zone picked up (its timer starts).
    Pickup,
    /// A zone dropped out before tripping.
    Dropout,
    /// A zone or OST tripped.
    Trip,
    /// The swing detector judged a fast impedance change a fault.
    FaultDetected,
}

impl EventKind {
    pub const ALL: [EventKind; 8] = [
        EventKind::Entered,
        EventKind::Left,
        EventKind::On,
        EventKind::Off,
        EventKind::Pickup,
        EventKind::Dropout,
        EventKind::Trip,
        EventKind::FaultDetected,
    ];

    /// The event's name in `events.csv`.
    pub fn name(self) -> &'static str {
        match self {
            EventKind::Entered => "entered",
            EventKind::Left => "left",
            EventKind::On => "on",
            EventKind::Off => "off",
            EventKind::Pickup => "pickup",
            EventKind::Dropout => "dropout",
            EventKind::Trip => "trip",
            EventKind::FaultDetected => "fault_detected",
        }
    }

    /// As a person reads it (`fault detected`).
    pub fn label(self) -> &'static str {
        match self {
            EventKind::FaultDetected => "fault detected",
            other => other.name(),
        }
    }

    pub fn parse(s: &str) -> Option<EventKind> {
        EventKind::ALL.into_iter().find(|e| e.name() == s)
    }
}

impl Serialize for EventKind {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl std::fmt::Display for EventKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One logged change of state.
///
/// Pairs that occur: regions × `entered`/`left`; `PSB` × `on`/`off`; `PSD` × `fault_detected`;
/// zones × `pickup`/`dropout`/`trip`; `OST` × `trip`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RelayEvent {
    pub t_s: f64,
    pub element: Element,
    pub event: EventKind,
}

impl RelayEvent {
    pub fn new(t_s: f64, element: Element, event: EventKind) -> RelayEvent {
        RelayEvent {
            t_s,
            element,
            event,
        }
    }

    /// An event from its `events.csv` names (`"Z2"`, `"trip"`), if both are known.
    pub fn from_names(t_s: f64, element: &str, event: &str) -> Option<RelayEvent> {
        Some(RelayEvent::new(
            t_s,
            Element::parse(element)?,
            EventKind::parse(event)?,
        ))
    }

    /// Is this `element event`?
    pub fn is(&self, element: Element, event: EventKind) -> bool {
        self.element == element && self.event == event
    }

    /// A trip of a zone or of OST.
    pub fn is_trip(&self) -> bool {
        self.event == EventKind::Trip
    }

    /// The zone, if this is a zone trip.
    pub fn zone_trip(&self) -> Option<ZoneId> {
        match (self.element, self.event) {
            (Element::Zone(z), EventKind::Trip) => Some(z),
            _ => None,
        }
    }
}

/// Append an event to a log.
pub(crate) fn log(events: &mut Vec<RelayEvent>, t_s: f64, element: Element, event: EventKind) {
    events.push(RelayEvent::new(t_s, element, event));
}

/// The event log as CSV, header `t_s,element,event`; times in seconds to the nanosecond,
/// trailing zeros trimmed.
pub fn events_csv(events: &[RelayEvent]) -> String {
    let mut s = String::from("t_s,element,event\n");
    for e in events {
        // Nanoseconds, trailing zeros cut but one decimal kept (`1.0`, not `1`): a data tool
        // reading the file infers a float column.
        let t = format!("{:.9}", e.t_s);
        let t = if t.contains('.') {
            t.trim_end_matches('0')
        } else {
            &t
        };
        s.push_str(t);
        if t.ends_with('.') {
            s.push('0');
        }
        s.push(',');
        s.push_str(e.element.name());
        s.push(',');
        s.push_str(e.event.name());
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_are_distinct() {
        let mut seen = std::collections::HashSet::new();
        for e in Element::ALL {
            assert_eq!(Element::parse(e.name()), Some(e));
            assert!(seen.insert(e.name()));
        }
        for k in EventKind::ALL {
            assert_eq!(EventKind::parse(k.name()), Some(k));
            assert!(seen.insert(k.name()));
        }
        assert_eq!(Element::parse("Z4"), None);
        assert_eq!(ZoneId::parse("Z2"), Some(ZoneId::Z2));
        assert_eq!(ZoneId::Z3.table(), "zone3");
    }

    #[test]
    fn csv_header_and_rows() {
        let ev = vec![
            RelayEvent::new(
                0.12000000000000001,
                Element::Region(Level::Outer),
                EventKind::Entered,
            ),
            RelayEvent::new(1.0, Element::Zone(ZoneId::Z2), EventKind::Trip),
            RelayEvent::new(1.5, Element::Psd, EventKind::FaultDetected),
        ];
        assert_eq!(
            events_csv(&ev),
            "t_s,element,event\n0.12,OUT,entered\n1.0,Z2,trip\n1.5,PSD,fault_detected\n"
        );
        assert_eq!(events_csv(&[]), "t_s,element,event\n");
        let json = serde_json::to_value(ev[1]).unwrap();
        assert_eq!(
            json,
            serde_json::json!({"t_s": 1.0, "element": "Z2", "event": "trip"})
        );
    }
}
