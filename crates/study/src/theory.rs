//! Validated inputs of the closed-form theory (paper §III): the system, its limiter settings
//! and the relay; `gfmswing-report` draws and tabulates the closed forms from them.

use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::path::Path;

use gfmswing_model::system::{limiter_settings, schema as system_schema};
use gfmswing_model::{CurrentLimiter, LimiterKind, LimiterSettings, Strategy, System};
use gfmswing_params::Resolved;
use gfmswing_relay::characteristic::reach_coordinate;
use gfmswing_relay::{blinder_resistance, RelaySettings};
use gfmswing_theory::{find_roots, Trajectory};

use crate::{read_text, StudyError};

/// Validated inputs of the theory command.
#[derive(Debug, Clone)]
pub struct TheoryInputs {
    pub resolved: Resolved,
    pub system: System,
    pub limiters: LimiterSettings,
    pub x_d_prime: f64,
    pub relay: RelaySettings,
    pub relay_source: String,
}

impl TheoryInputs {
    /// Read the optional system and relay files (built-in Table I defaults otherwise).
    pub fn load(system: Option<&Path>, relay: Option<&Path>) -> Result<TheoryInputs, StudyError> {
        let schema = system_schema();
        let resolved = match system {
            Some(p) => Resolved::from_toml(&schema, &p.display().to_string(), &read_text(p)?)?,
            None => Resolved::defaults(&schema, "built-in Table I")?,
        };
        let (relay, relay_source) = match relay {
            Some(p) => (
                RelaySettings::from_toml(&p.display().to_string(), &read_text(p)?)?,
                p.display().to_string(),
            ),
            None => (RelaySettings::default(), "built-in Table I".to_string()),
        };
        Self::from_parts(resolved, relay, relay_source)
    }

    pub fn from_parts(
        resolved: Resolved,
        relay: RelaySettings,
        relay_source: String,
    ) -> Result<TheoryInputs, StudyError> {
        let system = System::from_resolved(&resolved)?;
        let limiters = limiter_settings(&resolved)?;
        let x_d_prime = resolved.f64("source.sg.x_d_prime_pu");
        Ok(TheoryInputs {
            resolved,
            system,
            limiters,
            x_d_prime,
            relay,
            relay_source,
        })
    }

    /// The limiter of `kind` built from the file's thresholds and gains.
    pub fn limiter(&self, kind: LimiterKind) -> CurrentLimiter {
        self.limiters
            .build(kind, self.system.network.z_sigma(), self.system.e_ref_pu)
    }

    /// The limiters beyond the paper's (current-reference saturations, hybrid), built from
    /// the same thresholds.
    pub fn extra_limiters(&self) -> Vec<(LimiterKind, CurrentLimiter)> {
        EXTRA_LIMITERS
            .iter()
            .map(|&k| (k, self.limiter(k)))
            .collect()
    }

    pub fn trajectory(&self, s: Strategy) -> Trajectory {
        Trajectory::new(
            self.system.network,
            self.system.e_ref_pu,
            s,
            &self.limiters,
            self.x_d_prime,
        )
    }
}

/// The limiters of `limiters.csv` and `rx_limiters.*` (the paper's are in `trajectory.csv`).
pub const EXTRA_LIMITERS: [LimiterKind; 4] = [
    LimiterKind::SatCircular,
    LimiterKind::SatD,
    LimiterKind::SatQ,
    LimiterKind::Hybrid,
];

/// Where one trajectory crosses each blinder (δ in degrees), per level and side.
pub type Crossings = BTreeMap<&'static str, BTreeMap<&'static str, Vec<f64>>>;

/// δ at which `t` crosses the right and left blinder of every level, counted only where the
/// crossing point lies between that level's forward and reverse reach (the blinder segment).
pub fn blinder_crossings(t: &Trajectory, relay: &RelaySettings) -> Crossings {
    let a = relay.blinder_angle_deg.to_radians();
    let mut out = Crossings::new();
    for (level, b) in [
        ("outer", relay.outer),
        ("middle", relay.middle),
        ("inner", relay.inner),
    ] {
        let mut sides = BTreeMap::new();
        for (side, r) in [("right", b.right_pu), ("left", b.left_pu)] {
            let roots = find_roots(
                |d| blinder_resistance(t.point(d).z_app, a) - r,
                0.0,
                2.0 * PI,
                7200,
                1e-12,
            );
            let hits: Vec<f64> = roots
                .into_iter()
                .filter(|&d| {
                    let s = reach_coordinate(t.point(d).z_app, a, relay.reach_reading);
                    s >= b.reverse_pu && s <= b.forward_pu
                })
                .map(f64::to_degrees)
                .collect();
            sides.insert(side, hits);
        }
        out.insert(level, sides);
    }
    out
}
