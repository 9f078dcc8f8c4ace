//! The study's own vocabularies: which model runs, and which stability margin is asked for.
//! The spellings are those of the scenario files and of every output; the enums are matched
//! exhaustively, so a new variant is a compile error wherever it must be handled.

use serde::{Serialize, Serializer};

/// Which model runs a scenario (`fidelity`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Fidelity {
    /// Quasi-static phasor model (network algebraic, the relay on phasors).
    Phasor,
    /// Averaged EMT model (dq inner loops, LC filter, RL network; the relay through its DFT).
    Emt,
}

impl Fidelity {
    pub const ALL: [Fidelity; 2] = [Fidelity::Phasor, Fidelity::Emt];
    /// The names a file may choose, in [`Fidelity::ALL`] order.
    pub const NAMES: &'static [&'static str] = &["phasor", "emt"];

    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }

    pub fn parse(s: &str) -> Option<Fidelity> {
        Fidelity::ALL.into_iter().find(|f| f.name() == s)
    }

    /// As a person reads it.
    pub fn label(self) -> &'static str {
        match self {
            Fidelity::Phasor => "phasor (quasi-static)",
            Fidelity::Emt => "EMT (averaged dq)",
        }
    }
}

impl gfmswing_params::Choice for Fidelity {
    const NAMES: &'static [&'static str] = Fidelity::NAMES;
    fn name(self) -> &'static str {
        Fidelity::name(self)
    }
    fn parse(s: &str) -> Option<Fidelity> {
        Fidelity::parse(s)
    }
}

impl Serialize for Fidelity {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl std::fmt::Display for Fidelity {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The stability margins of the reproduction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum MarginKind {
    /// Largest permanent P0 step that stays stable (Case E-I base).
    P0Step,
    /// Largest grid phase jump that stays stable (Case A base).
    PhaseJump,
    /// Critical clearing time of Case B's fault.
    Cct,
}

impl MarginKind {
    pub const ALL: [MarginKind; 3] = [MarginKind::P0Step, MarginKind::PhaseJump, MarginKind::Cct];

    /// The name in `reproduction.json` (`p0_step`, `phase_jump`, `cct`).
    pub fn name(self) -> &'static str {
        match self {
            MarginKind::P0Step => "p0_step",
            MarginKind::PhaseJump => "phase_jump",
            MarginKind::Cct => "cct",
        }
    }

    /// As a person reads it.
    pub fn label(self) -> &'static str {
        match self {
            MarginKind::P0Step => "largest P0 step",
            MarginKind::PhaseJump => "largest grid phase jump",
            MarginKind::Cct => "critical clearing time",
        }
    }
}

impl Serialize for MarginKind {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for f in Fidelity::ALL {
            assert_eq!(Fidelity::parse(f.name()), Some(f));
            assert_eq!(serde_json::to_value(f).unwrap(), f.name());
        }
        assert_eq!(Fidelity::parse("EMT"), None);
        let names: Vec<_> = MarginKind::ALL.iter().map(|m| m.name()).collect();
        assert_eq!(names, ["p0_step", "phase_jump", "cct"]);
    }
}
