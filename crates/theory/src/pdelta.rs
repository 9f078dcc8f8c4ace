//! P-δ curves (paper eq. 28–30), their maxima and equilibria (docs/equations.md §6.4).

use std::f64::consts::PI;

use crate::crossings::find_roots;
use crate::trajectory::Trajectory;

/// An equilibrium `P(δ) = P0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Equilibrium {
    pub delta: f64,
    /// `dP/dδ > 0`: a stable node of the swing equation.
    pub stable: bool,
}

/// The largest P over δ ∈ (0, 2π) and where it occurs (dense scan refined by golden section).
pub fn p_max(t: &Trajectory) -> (f64, f64) {
    let n = 3600;
    let mut best = (f64::NEG_INFINITY, 0.0);
    for k in 1..n {
        let d = 2.0 * PI * k as f64 / n as f64;
        let p = t.point(d).p;
        if p > best.0 {
            best = (p, d);
        }
    }
    let h = 2.0 * PI / n as f64;
    let (mut a, mut b) = (best.1 - h, best.1 + h);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..80 {
        let c = b - g * (b - a);
        let d = a + g * (b - a);
        if t.point(c).p > t.point(d).p {
            b = d;
        } else {
            a = c;
        }
    }
    let d = 0.5 * (a + b);
    (t.point(d).p, d)
}

/// All δ ∈ (0, 2π) with `P(δ) = p0`, classified by the slope.
pub fn equilibria(t: &Trajectory, p0: f64) -> Vec<Equilibrium> {
    let f = |d: f64| t.point(d).p - p0;
    find_roots(f, 0.0, 2.0 * PI, 7200, 1e-13)
        .into_iter()
        .map(|d| {
            let h = 1e-6;
            let slope = (t.point(d + h).p - t.point(d - h).p) / (2.0 * h);
            Equilibrium {
                delta: d,
                stable: slope > 0.0,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::Strategy;
    use gfmswing_model::{LimiterKind, LimiterSettings, LineReading, Network};

    #[test]
    fn unlimited_p_delta_closed_form() {
        // |E| = |V_g| = 1: P = (cos φ − cos(φ + δ)) / |Z_Σ|, P_max = (1 + cos φ)/|Z_Σ| ≈ 1.027.
        let n = Network::table_one(LineReading::ZoneConsistent);
        let t = Trajectory::new(
            n,
            1.0,
            Strategy::Gfm(LimiterKind::None),
            &LimiterSettings::table_one(),
            0.0,
        );
        let (z, phi) = (n.z_sigma().norm(), n.z_sigma().arg());
        for d in [0.3, 1.0, 2.0, 4.0] {
            assert!((t.point(d).p - (phi.cos() - (phi + d).cos()) / z).abs() < 1e-12);
        }
        let (pm, dm) = p_max(&t);
        assert!((pm - (1.0 + phi.cos()) / z).abs() < 1e-12);
        assert!((dm - (PI - phi)).abs() < 1e-6);
        assert!((pm - 1.027).abs() < 5e-4, "{pm}");
        // Case A: P0 = 0.45 → δ0 = 27.93° (stable) and its unstable partner.
        let eq = equilibria(&t, 0.45);
        assert_eq!(eq.len(), 2);
        assert!(eq[0].stable && !eq[1].stable);
        assert!(
            (eq[0].delta.to_degrees() - 27.93).abs() < 0.005,
            "{}",
            eq[0].delta.to_degrees()
        );
        let want_u = 2.0 * (PI - phi) - eq[0].delta; // symmetric about the peak
        assert!((eq[1].delta - want_u).abs() < 1e-9);
    }
}
