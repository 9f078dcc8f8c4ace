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

use crate::scenario::Scenario;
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
        Self::load_with(system, relay, &[])
    }

    /// The theory of a scenario: its system, limiter settings and relay (`relay`, if
    /// given, replaces the scenario's relay settings).
    pub fn from_scenario(sc: &Scenario, relay: Option<&Path>) -> Result<TheoryInputs, StudyError> {
        let (relay, relay_source) = match relay {
            Some(p) => (
                RelaySettings::from_toml(&p.display().to_string(), &read_text(p)?)?,
                p.display().to_string(),
            ),
            None => (sc.relay.clone(), sc.relay_source.clone()),
        };
        Ok(TheoryInputs {
            resolved: sc.resolved.clone(),
            system: sc.system,
            limiters: sc.limiters,
            x_d_prime: sc.x_d_prime,
            relay,
            relay_source,
        })
    }

    /// As [`TheoryInputs::load`], with `--set` overrides of the system fields. The system
    /// file may also be a whole scenario file (its system, limiter and relay settings are
    /// used; its events are not), as `gfmswing theory SCENARIO` reads it.
    pub fn load_with(
        system: Option<&Path>,
        relay: Option<&Path>,
        sets: &[(String, String)],
    ) -> Result<TheoryInputs, StudyError> {
        let schema = system_schema();
        let resolved = match system {
            Some(p) => {
                let text = read_text(p)?;
                match Resolved::from_toml(&schema, &p.display().to_string(), &text) {
                    Ok(r) => r,
                    Err(gfmswing_params::ConfigError::UnknownField { .. }) => {
                        // Fields beyond the system tables: a scenario file (the larger
                        // schema, whose errors name the same file, line and field).
                        let sc =
                            Scenario::from_text(&p.display().to_string(), &text, p.parent(), sets)?;
                        return Self::from_scenario(&sc, relay);
                    }
                    Err(e) => return Err(e.into()),
                }
            }
            None => Resolved::defaults(&schema, "built-in Table I")?,
        };
        let mut resolved = resolved;
        resolved.apply_overrides(sets)?;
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

#[cfg(test)]
mod tests {
    use super::*;
    use gfmswing_model::LimiterKind;
    use num_complex::Complex64;

    const NONE: Strategy = Strategy::Gfm(LimiterKind::None);
    const ADAPTIVE: Strategy = Strategy::Gfm(LimiterKind::Adaptive);

    fn inputs() -> TheoryInputs {
        TheoryInputs::load(None, None).unwrap()
    }

    /// For the unlimited straight-line trajectory (eq. 13) the blinder crossing has a
    /// closed form: r_b is real-linear, so r_b(A − j(Z_Σ/2)u) = R gives u = cot(δ/2).
    #[test]
    fn unlimited_crossings_equal_geometric_intersection() {
        let inp = inputs();
        let n = inp.system.network;
        let a = inp.relay.blinder_angle_deg.to_radians();
        let zs = n.z_sigma();
        let base = n.z_line_grid() - zs / 2.0;
        let dir = -Complex64::new(0.0, 1.0) * zs / 2.0;
        let rb_dir = blinder_resistance(dir, a);
        let c = blinder_crossings(&inp.trajectory(NONE), &inp.relay);
        for (level, b) in [
            ("outer", inp.relay.outer),
            ("middle", inp.relay.middle),
            ("inner", inp.relay.inner),
        ] {
            for (side, r) in [("right", b.right_pu), ("left", b.left_pu)] {
                // r_b(base + u·dir) = r_b(base) + u·r_b(dir)
                let u = (r - blinder_resistance(base, a)) / rb_dir;
                let delta = (2.0 * (1.0 / u).atan()).rem_euclid(2.0 * PI).to_degrees();
                let got = &c[level][side];
                assert_eq!(got.len(), 1, "{level} {side}: {got:?}");
                assert!(
                    (got[0] - delta).abs() < 1e-8,
                    "{level} {side}: {} vs {delta}",
                    got[0]
                );
            }
        }
    }

    /// For the adaptive arc, intersect the circle |Z − D| = V_g/I_max with the blinder line
    /// directly and convert the point back to δ through eq. 24.
    #[test]
    fn adaptive_crossings_equal_circle_line_intersection() {
        let inp = inputs();
        let n = inp.system.network;
        let a = inp.relay.blinder_angle_deg.to_radians();
        let t = inp.trajectory(ADAPTIVE);
        let c = blinder_crossings(&t, &inp.relay);
        let d = n.z_line_grid();
        let rad = 1.0 / 1.2;
        let u = Complex64::from_polar(1.0, a);
        let phi = n.z_sigma().arg();
        let d_lim =
            gfmswing_theory::critical::activation_angle(1.0, 1.0, n.z_sigma().norm(), 1.2).unwrap();
        // OUT is crossed at 65° < δ_lim, on the straight part; MID and INN on the arc.
        let mut on_arc = 0;
        for (level, b) in [("middle", inp.relay.middle), ("inner", inp.relay.inner)] {
            for (side, r) in [("right", b.right_pu), ("left", b.left_pu)] {
                // Points r + s·u with |r + s u − D| = rad.
                let w = Complex64::new(r, 0.0) - d;
                let bq = (w * u.conj()).re;
                let disc = bq * bq - (w.norm_sqr() - rad * rad);
                let mut want = vec![];
                for s in [-bq - disc.sqrt(), -bq + disc.sqrt()] {
                    let z = Complex64::new(r, 0.0) + u * s;
                    // eq. 24: arg(Z − D) = −δ/2 − π/2 + φ  →  δ = 2(φ − π/2 − arg)
                    let delta = (2.0 * (phi - PI / 2.0 - (z - d).arg())).rem_euclid(4.0 * PI);
                    // δ is unique mod 4π; only δ ∈ (δ_lim, 2π − δ_lim) is on the arc.
                    for cand in [delta] {
                        if cand > d_lim
                            && cand < 2.0 * PI - d_lim
                            && z.im <= b.forward_pu
                            && z.im >= b.reverse_pu
                        {
                            want.push(cand.to_degrees());
                        }
                    }
                }
                let got = &c[level][side];
                for w in &want {
                    assert!(
                        got.iter().any(|g| (g - w).abs() < 1e-8),
                        "{level} {side}: want {w} in {got:?}"
                    );
                    on_arc += 1;
                }
            }
        }
        assert_eq!(
            on_arc, 4,
            "MID and INN are each crossed on both sides on the arc"
        );
    }
}
