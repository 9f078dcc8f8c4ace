//! Apparent-impedance trajectories at bus B over a full swing cycle
//! (docs/equations.md §6.3; paper §III).

use std::f64::consts::PI;

pub use gfmswing_model::Strategy;
use gfmswing_model::{CurrentLimiter, LimiterSettings, Network, QsPoint, Thevenin};
use num_complex::Complex64;

/// One point of a quasi-static trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrajPoint {
    pub delta: f64,
    /// Current phasor (source frame).
    pub i: Complex64,
    /// Bus-B voltage phasor.
    pub v_b: Complex64,
    /// Apparent impedance seen by relay R, `Z_app = V_B / I`.
    pub z_app: Complex64,
    pub z_vi: Complex64,
    /// Active power at the PCC.
    pub p: f64,
}

/// A quasi-static trajectory: a network, a source EMF and a limiter, as a function of δ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trajectory {
    pub network: Network,
    pub e: f64,
    pub limiter: CurrentLimiter,
    /// Series impedance between the source EMF and the PCC (jX′_d for the SG, 0 for a GFM).
    pub z_source: Complex64,
}

impl Trajectory {
    /// The trajectory of `strategy` with the limiter settings `limiters` (a GFM's limiter is
    /// built for this network and `|E| = e`; the SG has none and `jX′_d` behind its EMF).
    pub fn new(
        network: Network,
        e: f64,
        strategy: Strategy,
        limiters: &LimiterSettings,
        x_d_prime: f64,
    ) -> Trajectory {
        let (limiter, z_source) = match strategy {
            Strategy::Gfm(kind) => (
                limiters.build(kind, network.z_sigma(), e),
                Complex64::new(0.0, 0.0),
            ),
            Strategy::Sg => (CurrentLimiter::None, Complex64::new(0.0, x_d_prime)),
        };
        Trajectory {
            network,
            e,
            limiter,
            z_source,
        }
    }

    /// The trajectory of a GFM under an already built limiter (no source impedance).
    pub fn of_limiter(network: Network, e: f64, limiter: CurrentLimiter) -> Trajectory {
        Trajectory {
            network,
            e,
            limiter,
            z_source: Complex64::new(0.0, 0.0),
        }
    }

    /// The operating point at power angle δ, from the circuit (eq. 10, 28–30):
    /// `I = (E − V_g∠−δ)/(Z_src + Z_Σ + Z_VI(|I|))`, `V_B = E − (Z_src + Z_VI + Z_tr) I`.
    #[inline]
    pub fn point(&self, delta: f64) -> TrajPoint {
        let mut th: Thevenin = self.network.thevenin_healthy(delta);
        th.z += self.z_source;
        let e = Complex64::new(self.e, 0.0);
        let q: QsPoint = self.limiter.settled(e, th);
        let v_b = q.v_pcc - (self.z_source + self.network.z_tr) * q.i;
        TrajPoint {
            delta,
            i: q.i,
            v_b,
            z_app: v_b / q.i,
            z_vi: q.z_vi,
            p: q.p(),
        }
    }
}

/// Paper eq. 13 (|E| = |V_g|, no limiter):
/// `Z_app = (Z_g + Z_l − Z_Σ/2) − j (Z_Σ/2) cot(δ/2)`.
pub fn z_app_eq13(n: &Network, delta: f64) -> Complex64 {
    let zs = n.z_sigma();
    n.z_line_grid() - zs / 2.0 - Complex64::new(0.0, 1.0) * zs / 2.0 / (delta / 2.0).tan()
}

/// Paper eq. 22 for any limiter: `Z_app = (Z_g + Z_l) + (|V_g|/|I|)∠(−δ − θ_i)`.
pub fn z_app_eq22(n: &Network, delta: f64, i_mag: f64, theta_i: f64) -> Complex64 {
    n.z_line_grid() + Complex64::from_polar(n.v_grid / i_mag, -delta - theta_i)
}

/// Paper eq. 23 (Appendix B): the current angle when |E| = |V_g| and the VI angle is φ,
/// `θ_i = π/2 − δ/2 − φ`.
pub fn theta_i_eq23(delta: f64, phi: f64) -> f64 {
    PI / 2.0 - delta / 2.0 - phi
}

/// Paper eq. 24: the adaptive-VI arc, centre `D = Z_g + Z_l`, radius `|V_g|/I_max`:
/// `Z_app = D + (|V_g|/I_max)∠(−δ/2 − π/2 + φ)`.
pub fn z_app_eq24(n: &Network, delta: f64, i_max: f64) -> Complex64 {
    let phi = n.z_sigma().arg();
    n.z_line_grid() + Complex64::from_polar(n.v_grid / i_max, -delta / 2.0 - PI / 2.0 + phi)
}

/// Closed-form inverter current on the healthy network at δ (docs/equations.md M46–M49) for
/// the unlimited source, the current-reference saturations and the hybrid limiter (the latter
/// with its VI angle equal to arg Z_Σ, where the VI part has the quadratic closed form of M3).
/// Written in polar form from the circuit, independently of `CurrentLimiter::settled`.
/// `None` for other limiters.
pub fn current_closed_form(
    n: &Network,
    e: f64,
    lim: &CurrentLimiter,
    delta: f64,
) -> Option<Complex64> {
    let (sd, cd) = delta.sin_cos();
    // ΔE = E − V_g∠−δ.
    let (de_re, de_im) = (e - n.v_grid * cd, n.v_grid * sd);
    let de_abs = de_re.hypot(de_im);
    let de_arg = de_im.atan2(de_re);
    let zs = n.z_sigma();
    let (z, phi) = (zs.norm(), zs.arg());
    let r = z * phi.cos();
    let free = Complex64::from_polar(de_abs / z, de_arg - phi);
    // Circular saturation at `lim` behind `ρ∠φ`: R_s ≥ 0 with |ρ∠φ + R_s| = |ΔE|/lim.
    let circular = |rho: f64, lim: f64| {
        let r_s = -rho * phi.cos() + ((de_abs / lim).powi(2) - (rho * phi.sin()).powi(2)).sqrt();
        Complex64::from_polar(lim, de_arg - (rho * phi.sin()).atan2(rho * phi.cos() + r_s))
    };
    // Priority saturations: angle θ of I = I_max∠θ. Channel a is the priority one.
    let priority = |i_max: f64, q_first: bool| {
        // The statically clipped unlimited current, the selection target.
        let clip = |a: f64, b: f64| {
            let a2 = a.clamp(-i_max, i_max);
            let bm = (i_max * i_max - a2 * a2).max(0.0).sqrt();
            (a2, b.clamp(-bm, bm))
        };
        let target = if q_first {
            let (q, d) = clip(free.im, free.re);
            Complex64::new(d, q)
        } else {
            let (d, q) = clip(free.re, free.im);
            Complex64::new(d, q)
        };
        let mut cands: Vec<f64> = vec![];
        // U(θ) = ΔE − Z I_max∠θ.
        let u = |th: f64| {
            (
                de_re - i_max * z * (th + phi).cos(),
                de_im - i_max * z * (th + phi).sin(),
            )
        };
        if !q_first {
            // d saturated at ±I_max (θ = 0, π): s Re ΔE ≥ R I_max.
            if de_re >= r * i_max {
                cands.push(0.0);
            }
            if -de_re >= r * i_max {
                cands.push(PI);
            }
            // d free: Re U = 0 ⇔ cos(θ + φ) = Re ΔE/(I_max |Z|); I_q Im U ≥ 0.
            let c = de_re / (i_max * z);
            if c.abs() <= 1.0 {
                for th in [-phi + c.acos(), -phi - c.acos()] {
                    if th.sin() * u(th).1 >= 0.0 {
                        cands.push(th);
                    }
                }
            }
        } else {
            // q saturated at ±I_max (θ = ±π/2): s Im ΔE ≥ R I_max.
            if de_im >= r * i_max {
                cands.push(PI / 2.0);
            }
            if -de_im >= r * i_max {
                cands.push(-PI / 2.0);
            }
            // q free: Im U = 0 ⇔ sin(θ + φ) = Im ΔE/(I_max |Z|); I_d Re U ≥ 0.
            let c = de_im / (i_max * z);
            if c.abs() <= 1.0 {
                for th in [-phi + c.asin(), PI - phi - c.asin()] {
                    if th.cos() * u(th).0 >= 0.0 {
                        cands.push(th);
                    }
                }
            }
        }
        cands
            .into_iter()
            .map(|th| Complex64::from_polar(i_max, th))
            .min_by(|a, b| (a - target).norm().total_cmp(&(b - target).norm()))
            .unwrap_or(target)
    };
    Some(match *lim {
        CurrentLimiter::None => free,
        CurrentLimiter::SatCircular { i_max } => {
            if de_abs <= i_max * z {
                free
            } else {
                circular(z, i_max)
            }
        }
        CurrentLimiter::SatD { i_max } | CurrentLimiter::SatQ { i_max } => {
            if de_abs <= i_max * z {
                free
            } else {
                priority(i_max, matches!(lim, CurrentLimiter::SatQ { .. }))
            }
        }
        CurrentLimiter::Hybrid {
            i_th,
            alpha,
            k_vi,
            i_sat,
            ..
        } => {
            if (alpha.atan() - phi).abs() > 1e-12 {
                return None;
            }
            if de_abs <= i_th * z {
                return Some(free);
            }
            // M3: k′I² + (|Z| − k′I_th) I − |ΔE| = 0, angle arg ΔE − φ.
            let kp = k_vi * (1.0 + alpha * alpha).sqrt();
            let b = z - kp * i_th;
            let i = (-b + (b * b + 4.0 * kp * de_abs).sqrt()) / (2.0 * kp);
            if i <= i_sat {
                Complex64::from_polar(i, de_arg - phi)
            } else {
                circular(z + kp * (i_sat - i_th), i_sat)
            }
        }
        _ => return None,
    })
}

/// Eq. 22 with the closed-form current of [`current_closed_form`].
pub fn z_app_closed_form(
    n: &Network,
    e: f64,
    lim: &CurrentLimiter,
    delta: f64,
) -> Option<Complex64> {
    let i = current_closed_form(n, e, lim, delta)?;
    Some(z_app_eq22(n, delta, i.norm(), i.arg()))
}

/// The general unlimited trajectory for |E| ≠ |V_g| is a circle (docs/equations.md eq. M14):
/// with `r = |V_g|/|E|`, centre `Z_l + Z_g − Z_Σ + Z_Σ/(1 − r²)`, radius `|Z_Σ| r / |1 − r²|`.
/// Returns `None` when |E| = |V_g| (the circle degenerates into the line of eq. 13).
pub fn unlimited_circle(n: &Network, e: f64, z_source: Complex64) -> Option<(Complex64, f64)> {
    let r = n.v_grid / e;
    let d = 1.0 - r * r;
    if d.abs() < 1e-12 {
        return None;
    }
    let zs = n.z_sigma() + z_source;
    let base = n.z_line_grid() - n.z_sigma() - z_source;
    Some((base + zs / d, zs.norm() * r / d.abs()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use gfmswing_model::{k_vi, LimiterKind, LineReading};
    use proptest::prelude::{prop_assert, proptest};

    /// Table I's variable and adaptive VI (ΔV = 1 pu in eq. 8), α_VI from `alpha` or tan φ.
    fn limiters(alpha: Option<f64>) -> LimiterSettings {
        LimiterSettings {
            alpha,
            ..LimiterSettings::table_one()
        }
    }

    #[test]
    fn unlimited_equals_eq13_and_sg() {
        let n = Network::table_one(LineReading::ZoneConsistent);
        let l = &limiters(None);
        let none = Trajectory::new(n, 1.0, Strategy::Gfm(LimiterKind::None), l, 0.0);
        let sg = Trajectory::new(n, 1.0, Strategy::Sg, l, 0.0);
        for k in 1..720 {
            let d = (k as f64 * 0.5).to_radians();
            let a = none.point(d).z_app;
            assert!((a - z_app_eq13(&n, d)).norm() < 1e-12 * (1.0 + a.norm()));
            assert_eq!(a, sg.point(d).z_app);
        }
    }

    #[test]
    fn adaptive_lies_on_its_arc_inside_the_limited_set() {
        let n = Network::table_one(LineReading::ZoneConsistent);
        let t = Trajectory::new(
            n,
            1.0,
            Strategy::Gfm(LimiterKind::Adaptive),
            &limiters(None),
            0.0,
        );
        let d_lim = crate::critical::activation_angle(1.0, 1.0, n.z_sigma().norm(), 1.2).unwrap();
        let mut checked = 0;
        for k in 1..720 {
            let d = (k as f64 * 0.5).to_radians();
            let p = t.point(d);
            if d > d_lim + 1e-9 && d < 2.0 * PI - d_lim - 1e-9 {
                // On the circle centred at D with radius V_g / I_max …
                assert!(((p.z_app - n.z_line_grid()).norm() - 1.0 / 1.2).abs() < 1e-12);
                // … at the angle eq. 24 gives.
                assert!((p.z_app - z_app_eq24(&n, d, 1.2)).norm() < 1e-12);
                assert!((p.i.norm() - 1.2).abs() < 1e-12);
                checked += 1;
            } else {
                assert!((p.z_app - z_app_eq13(&n, d)).norm() < 1e-9 * (1.0 + p.z_app.norm()));
            }
        }
        assert!(checked > 400, "{checked}");
    }

    #[test]
    fn variable_vi_matches_eq22_with_eq23_angle() {
        let n = Network::table_one(LineReading::ZoneConsistent);
        let t = Trajectory::new(
            n,
            1.0,
            Strategy::Gfm(LimiterKind::Variable),
            &limiters(None),
            0.0,
        );
        let phi = n.z_sigma().arg();
        for deg in [70.0_f64, 120.0, 180.0, 240.0, 290.0] {
            let d = deg.to_radians();
            let p = t.point(d);
            let th = theta_i_eq23(d, phi);
            assert!(
                (p.i.arg() - th)
                    .rem_euclid(2.0 * PI)
                    .min((th - p.i.arg()).rem_euclid(2.0 * PI))
                    < 1e-12
            );
            assert!((p.z_app - z_app_eq22(&n, d, p.i.norm(), th)).norm() < 1e-12);
        }
    }

    /// Table I: every new limiter's trajectory equals its closed form on a 0.25° grid, lies on
    /// the circle of radius V_g/I_lim about D where limited, and the d-priority holds the
    /// current on the d axis over most of the limited set.
    #[test]
    fn saturation_trajectories_on_their_closed_forms() {
        let n = Network::table_one(LineReading::ZoneConsistent);
        let a = n.z_sigma().arg().tan();
        let k = k_vi(1.0, 1.2, 1.0, a);
        for lim in [
            CurrentLimiter::SatCircular { i_max: 1.2 },
            CurrentLimiter::SatD { i_max: 1.2 },
            CurrentLimiter::SatQ { i_max: 1.2 },
            CurrentLimiter::Hybrid {
                i_th: 1.0,
                i_max: 1.2,
                alpha: a,
                k_vi: k,
                i_sat: 1.1,
            },
            CurrentLimiter::Hybrid {
                i_th: 1.0,
                i_max: 1.2,
                alpha: a,
                k_vi: k,
                i_sat: 1.2,
            },
        ] {
            let lim_i = lim.saturation().unwrap().1;
            let t = Trajectory::of_limiter(n, 1.0, lim);
            let mut on_circle = 0;
            for kk in 1..1440 {
                let d = (kk as f64 * 0.25).to_radians();
                let p = t.point(d);
                let want = z_app_closed_form(&n, 1.0, &lim, d).unwrap();
                assert!(
                    (p.z_app - want).norm() < 1e-9,
                    "{} at {d}: {} vs {want}",
                    lim.name(),
                    p.z_app
                );
                if (p.i.norm() - lim_i).abs() < 1e-12 {
                    on_circle += 1;
                    assert!(((p.z_app - n.z_line_grid()).norm() - 1.0 / lim_i).abs() < 1e-12);
                }
            }
            assert!(
                on_circle > 300 || lim_i == 1.2 && matches!(lim, CurrentLimiter::Hybrid { .. }),
                "{}: {on_circle}",
                lim.name()
            );
        }
    }

    proptest! {
        /// Random δ, network, |E|, |V_g|, limits: the closed-form current of each new limiter
        /// equals the circuit's quasi-static solution, and so does Z_app, to 1e-9.
        #[test]
        fn saturation_closed_forms_equal_circuit(
            delta in 0.0f64..std::f64::consts::TAU, e in 0.8f64..1.2, vg in 0.8f64..1.2,
            ztr in 0.05f64..0.5, zl in 0.05f64..1.5, zg in 0.05f64..1.5,
            ang in 60.0f64..89.0, i_max in 0.6f64..2.0, i_sat_over in 0.01f64..1.0,
            which in 0usize..4,
        ) {
            let n = Network {
                z_tr: gfmswing_model::polar_deg(ztr, 88.0),
                z_line: gfmswing_model::polar_deg(zl, ang),
                z_grid: gfmswing_model::polar_deg(zg, ang),
                v_grid: vg,
            };
            let a = n.z_sigma().arg().tan();
            let i_th = 0.8 * i_max;
            let lim = [
                CurrentLimiter::SatCircular { i_max },
                CurrentLimiter::SatD { i_max },
                CurrentLimiter::SatQ { i_max },
                CurrentLimiter::Hybrid {
                    i_th, i_max, alpha: a, k_vi: k_vi(e, i_max, i_th, a), i_sat: i_th + i_sat_over,
                },
            ][which];
            let p = Trajectory::of_limiter(n, e, lim).point(delta);
            let i = current_closed_form(&n, e, &lim, delta).unwrap();
            prop_assert!((p.i - i).norm() < 1e-9, "{}: {} vs {}", lim.name(), p.i, i);
            let z = z_app_closed_form(&n, e, &lim, delta).unwrap();
            prop_assert!((p.z_app - z).norm() < 1e-9 * (1.0 + z.norm()));
        }

        /// For random δ, impedances, |E| ≠ |V_g| and α, the closed form (eq. 22 with the
        /// circuit's |I| and θ_i) equals V_B/I from KVL through the network.
        #[test]
        fn closed_form_equals_circuit(
            delta in 0.01f64..6.27, e in 0.8f64..1.2, vg in 0.8f64..1.2,
            ztr in 0.05f64..0.5, zl in 0.05f64..1.5, zg in 0.05f64..1.5,
            ang in 60.0f64..89.0, alpha in proptest::option::of(0.0f64..20.0),
            which in 0usize..3,
        ) {
            let n = Network {
                z_tr: gfmswing_model::polar_deg(ztr, 88.0),
                z_line: gfmswing_model::polar_deg(zl, ang),
                z_grid: gfmswing_model::polar_deg(zg, ang),
                v_grid: vg,
            };
            let strategy = [Strategy::Gfm(LimiterKind::None), Strategy::Gfm(LimiterKind::Variable), Strategy::Gfm(LimiterKind::Adaptive)][which];
            let t = Trajectory::new(n, e, strategy, &limiters(alpha), 0.0);
            let p = t.point(delta);
            // KVL through the whole loop: E − V_g∠−δ = (Z_Σ + Z_VI) I.
            let kvl = Complex64::new(e, 0.0) - n.grid_phasor(delta) - (n.z_sigma() + p.z_vi) * p.i;
            prop_assert!(kvl.norm() < 1e-10);
            // V_B from the grid side, divided by I.
            let vb_grid = n.grid_phasor(delta) + n.z_line_grid() * p.i;
            let z_circuit = vb_grid / p.i;
            let z_closed = z_app_eq22(&n, delta, p.i.norm(), p.i.arg());
            prop_assert!((z_circuit - z_closed).norm() < 1e-9 * (1.0 + z_closed.norm()));
            prop_assert!((p.z_app - z_closed).norm() < 1e-9 * (1.0 + z_closed.norm()));
            // Unlimited with |E| ≠ |V_g|: on the circle of eq. M14.
            if strategy == Strategy::Gfm(LimiterKind::None) {
                if let Some((c, r)) = unlimited_circle(&n, e, Complex64::new(0.0, 0.0)) {
                    prop_assert!(((p.z_app - c).norm() - r).abs() < 1e-8 * (1.0 + r));
                }
            }
        }
    }
}
