//! Operating characteristics on the R-X plane (docs/relay.md §2, eqs. R1–R4).

use num_complex::Complex64;
use std::f64::consts::PI;

/// How the forward and reverse reaches of a blinder quadrilateral are measured.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ReachReading {
    /// Forward/reverse reaches are reactance lines `X = fwd`, `X = rev` (default).
    Reactance,
    /// Forward/reverse reaches are measured along the blinder angle: lines perpendicular to
    /// the blinder direction at `fwd` and `rev` from the origin.
    AlongAngle,
}

impl gfmswing_params::Choice for ReachReading {
    const NAMES: &'static [&'static str] = &["reactance", "along_angle"];
    fn name(self) -> &'static str {
        match self {
            ReachReading::Reactance => "reactance",
            ReachReading::AlongAngle => "along_angle",
        }
    }
    fn parse(s: &str) -> Option<ReachReading> {
        [ReachReading::Reactance, ReachReading::AlongAngle]
            .into_iter()
            .find(|r| r.name() == s)
    }
}

impl ReachReading {
    /// As a person reads it (`reactance lines`).
    pub fn label(self) -> &'static str {
        match self {
            ReachReading::Reactance => "reactance lines",
            ReachReading::AlongAngle => "distances along the blinder angle",
        }
    }
}

/// [`ReachReading::label`].
impl std::fmt::Display for ReachReading {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.label())
    }
}

/// How the mho zones are polarised (`polarisation`; docs/relay.md §3.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Polarisation {
    /// By the measured voltage itself: the circle through the origin (eq. R1). A bolted
    /// fault at the relay's bus (`V = 0`, `Z = 0`) is on it, whatever its direction.
    #[serde(rename = "self")]
    SelfPolarised,
    /// By the positive-sequence memory voltage while the measured voltage is below
    /// `memory_below_pu` (eq. R5), by the voltage itself otherwise (then identical to
    /// `SelfPolarised`).
    Memory,
}

impl gfmswing_params::Choice for Polarisation {
    const NAMES: &'static [&'static str] = &["self", "memory"];
    fn name(self) -> &'static str {
        match self {
            Polarisation::SelfPolarised => "self",
            Polarisation::Memory => "memory",
        }
    }
    fn parse(s: &str) -> Option<Polarisation> {
        [Polarisation::SelfPolarised, Polarisation::Memory]
            .into_iter()
            .find(|p| p.name() == s)
    }
}

/// The mho's phase comparator with a polarising voltage (eq. R5): with the operating
/// signal `S_op = I·Z_r − V` and the polarising one `S_pol = V_pol`, operate when
/// `Re(S_op·S_pol*) ≥ 0`. With `V_pol = V` it is eq. R1 times `|I|²` (the self-polarised
/// circle); with the pre-fault voltage it tells a forward fault at the relay's bus
/// (`V = 0`: `Re(I·Z_r·V_pol*) > 0`) from a reverse one (`< 0`).
pub fn mho_operates(reach: Complex64, v: Complex64, i: Complex64, v_pol: Complex64) -> bool {
    ((i * reach - v) * v_pol.conj()).re >= 0.0
}

/// A closed region of the impedance plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Characteristic {
    /// Directional (self-polarised) mho: the circle through the origin whose diameter is the
    /// reach phasor `reach` (magnitude ∠ characteristic angle).
    Mho { reach: Complex64 },
    /// Quadrilateral bounded by two resistive blinders (lines at `angle_rad` crossing the R
    /// axis at `r_left` < `r_right`) and a forward and reverse reach (`x_rev` < `x_fwd`),
    /// read according to `reading`. Used for the power-swing blinders and quadrilateral zones.
    Quad {
        r_right: f64,
        r_left: f64,
        x_fwd: f64,
        x_rev: f64,
        angle_rad: f64,
        reading: ReachReading,
        /// `angle_rad`'s trigonometry, computed once ([`Characteristic::quad`]).
        trig: QuadTrig,
    },
}

/// What a quadrilateral's tests take of its angle θ, computed once instead of at every
/// evaluation: `tan θ` (eq. R2's cot θ as a division by it), `|sin θ|` (the blinders'
/// distance, [`Characteristic::boundary_distance`]) and `e^{−jθ}` (eq. R3 along the angle)
/// — the values [`blinder_resistance`] and [`reach_coordinate`] compute, bit for bit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuadTrig {
    tan: f64,
    sin_abs: f64,
    rot: Complex64,
}

impl QuadTrig {
    pub fn of(angle_rad: f64) -> QuadTrig {
        QuadTrig {
            tan: angle_rad.tan(),
            sin_abs: angle_rad.sin().abs(),
            rot: Complex64::from_polar(1.0, -angle_rad),
        }
    }
}

impl Characteristic {
    /// A quadrilateral (see [`Characteristic::Quad`]).
    pub fn quad(
        (r_left, r_right): (f64, f64),
        (x_rev, x_fwd): (f64, f64),
        angle_rad: f64,
        reading: ReachReading,
    ) -> Characteristic {
        Characteristic::Quad {
            r_right,
            r_left,
            x_fwd,
            x_rev,
            angle_rad,
            reading,
            trig: QuadTrig::of(angle_rad),
        }
    }

    /// Mho from magnitude and characteristic angle in degrees.
    pub fn mho(reach_pu: f64, angle_deg: f64) -> Characteristic {
        Characteristic::Mho {
            reach: Complex64::from_polar(reach_pu, angle_deg.to_radians()),
        }
    }

    /// Is `z` inside (boundary included)?
    ///
    /// Mho, phase-comparator form: with `S1 = Z_r − Z` and `S2 = Z`, the relay operates when
    /// the angle between S1 and S2 is at most 90°, i.e. `Re(S1·S2*) ≥ 0` (eq. R1).
    ///
    /// Quadrilateral: `r_left ≤ r_b(z) ≤ r_right` and `x_rev ≤ s(z) ≤ x_fwd` with `r_b` from
    /// eq. R2 and `s` from eq. R3 (eq. R4).
    pub fn contains(&self, z: Complex64) -> bool {
        match *self {
            Characteristic::Mho { reach } => ((reach - z) * z.conj()).re >= 0.0,
            Characteristic::Quad { .. } => {
                let (rb, s, [r_left, r_right, x_rev, x_fwd], _) = self.quad_reading(z);
                rb >= r_left && rb <= r_right && s >= x_rev && s <= x_fwd
            }
        }
    }

    /// Is the measurement `(v, i)` inside when polarised by `v_pol` (eq. R5 for a mho;
    /// a quadrilateral has no polariser: `Z = V/I` inside it, eq. R4)?
    pub fn contains_polarised(&self, v: Complex64, i: Complex64, v_pol: Complex64) -> bool {
        match *self {
            Characteristic::Mho { reach } => mho_operates(reach, v, i, v_pol),
            Characteristic::Quad { .. } => {
                crate::impedance::impedance(v, i).is_some_and(|z| self.contains(z))
            }
        }
    }

    /// A lower bound on the distance from `z` to the boundary (exact for a mho: the
    /// distance to its circle; for a quadrilateral the distance to the nearest of the four
    /// lines its sides lie on). A point that moves less than this cannot change
    /// [`Characteristic::contains`] (the event-driven relay's certificate, docs/relay.md §5.1).
    pub fn boundary_distance(&self, z: Complex64) -> f64 {
        match *self {
            // √(|·|²) rather than `norm` (hypot): the margin is evaluated at every relay
            // evaluation, and hypot's overflow care is not needed at impedance magnitudes.
            Characteristic::Mho { reach } => {
                ((z - reach / 2.0).norm_sqr().sqrt() - reach.norm_sqr().sqrt() / 2.0).abs()
            }
            Characteristic::Quad { .. } => {
                let (rb, s, [r_left, r_right, x_rev, x_fwd], sin_abs) = self.quad_reading(z);
                // r_b = R − X·cot θ: a line r_b = c lies |r_b − c|·sin θ from z.
                let d_r = (rb - r_left).abs().min((rb - r_right).abs()) * sin_abs;
                // The reach coordinate is X (lines X = c) or the projection on the angle.
                let d_s = (s - x_rev).abs().min((s - x_fwd).abs());
                d_r.min(d_s)
            }
        }
    }

    /// A quadrilateral's reading of `z`: `(r_b, s, [r_left, r_right, x_rev, x_fwd],
    /// |sin θ|)` (eq. R2–R4); for a mho, NaN coordinates.
    #[inline]
    fn quad_reading(&self, z: Complex64) -> (f64, f64, [f64; 4], f64) {
        match *self {
            Characteristic::Quad {
                r_right,
                r_left,
                x_fwd,
                x_rev,
                reading,
                trig,
                ..
            } => (
                r_b(z, trig.tan),
                reach_along(z, trig.rot, reading),
                [r_left, r_right, x_rev, x_fwd],
                trig.sin_abs,
            ),
            Characteristic::Mho { .. } => (f64::NAN, f64::NAN, [f64::NAN; 4], f64::NAN),
        }
    }

    /// Points along the boundary, closed (first point repeated), for plotting.
    pub fn outline(&self, n: usize) -> Vec<Complex64> {
        match *self {
            Characteristic::Mho { reach } => {
                let c = reach / 2.0;
                let r = reach.norm() / 2.0;
                (0..=n)
                    .map(|k| c + Complex64::from_polar(r, 2.0 * PI * k as f64 / n as f64))
                    .collect()
            }
            Characteristic::Quad { .. } => {
                let mut v = self.corners().to_vec();
                v.push(v[0]);
                v
            }
        }
    }

    /// Corners of a quadrilateral (counter-clockwise from bottom right); for a mho, the four
    /// extreme points of its circle.
    pub fn corners(&self) -> [Complex64; 4] {
        match *self {
            Characteristic::Mho { reach } => {
                let c = reach / 2.0;
                let r = reach.norm() / 2.0;
                [
                    c + r,
                    c + Complex64::new(0.0, r),
                    c - r,
                    c - Complex64::new(0.0, r),
                ]
            }
            Characteristic::Quad {
                r_right,
                r_left,
                x_fwd,
                x_rev,
                angle_rad,
                reading,
                ..
            } => [
                corner(r_right, x_rev, angle_rad, reading),
                corner(r_right, x_fwd, angle_rad, reading),
                corner(r_left, x_fwd, angle_rad, reading),
                corner(r_left, x_rev, angle_rad, reading),
            ],
        }
    }
}

/// The R-axis intercept of the line through `z` parallel to the blinders:
/// `r_b(Z) = R − X·cot(θ_b)` (eq. R2). A point lies between blinders at `R_L` and `R_R` when
/// `R_L ≤ r_b ≤ R_R`; its sign tells which side of the blinder axis it is on.
pub fn blinder_resistance(z: Complex64, angle_rad: f64) -> f64 {
    r_b(z, angle_rad.tan())
}

/// [`blinder_resistance`] with `tan θ_b` given.
#[inline]
fn r_b(z: Complex64, tan: f64) -> f64 {
    z.re - z.im / tan
}

/// The coordinate the forward/reverse reach is compared with (eq. R3).
pub fn reach_coordinate(z: Complex64, angle_rad: f64, reading: ReachReading) -> f64 {
    reach_along(z, Complex64::from_polar(1.0, -angle_rad), reading)
}

/// [`reach_coordinate`] with `e^{−jθ}` given.
#[inline]
fn reach_along(z: Complex64, rot: Complex64, reading: ReachReading) -> f64 {
    match reading {
        ReachReading::Reactance => z.im,
        ReachReading::AlongAngle => (z * rot).re,
    }
}

/// The point whose blinder resistance is `rb` and whose reach coordinate is `s`.
fn corner(rb: f64, s: f64, angle_rad: f64, reading: ReachReading) -> Complex64 {
    let u = Complex64::from_polar(1.0, angle_rad);
    // z = rb + t·u, with the reach coordinate of z equal to s.
    let t = match reading {
        ReachReading::Reactance => s / u.im,
        ReachReading::AlongAngle => s - rb * u.re,
    };
    Complex64::new(rb, 0.0) + u * t
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// The phase comparator agrees with the geometric circle test |Z − Zr/2| ≤ |Zr|/2
        /// away from the boundary.
        #[test]
        fn mho_comparator_equals_circle(
            reach in 0.05f64..3.0, ang in 30.0f64..90.0,
            r in -3.0f64..3.0, x in -3.0f64..3.0,
        ) {
            let m = Characteristic::mho(reach, ang);
            let z = Complex64::new(r, x);
            let zr = Complex64::from_polar(reach, ang.to_radians());
            let d = (z - zr / 2.0).norm() - reach / 2.0;
            prop_assume!(d.abs() > 1e-9);
            prop_assert_eq!(m.contains(z), d < 0.0);
        }

        /// Corners satisfy the quadrilateral's own boundary equations, under both readings.
        #[test]
        fn quad_corners_on_boundaries(
            rr in 0.1f64..1.0, rl in -1.0f64..-0.1, f in 0.5f64..2.0, b in -0.6f64..-0.1,
            ang in 60.0f64..90.0, along in proptest::bool::ANY,
        ) {
            let reading = if along { ReachReading::AlongAngle } else { ReachReading::Reactance };
            let a = ang.to_radians();
            let q = Characteristic::quad((rl, rr), (b, f), a, reading);
            let c = q.corners();
            let want = [(rr, b), (rr, f), (rl, f), (rl, b)];
            for (z, (w_rb, w_s)) in c.iter().zip(want) {
                prop_assert!((blinder_resistance(*z, a) - w_rb).abs() < 1e-12);
                prop_assert!((reach_coordinate(*z, a, reading) - w_s).abs() < 1e-12);
            }
            // The centroid is inside, a point beyond the right blinder is not.
            let centroid = (c[0] + c[1] + c[2] + c[3]) / 4.0;
            prop_assert!(q.contains(centroid));
            prop_assert!(!q.contains(centroid + Complex64::new(rr - rl + 0.01, 0.0)));
        }
    }

    #[test]
    fn mho_hand_values() {
        // Reach 0.48∠90°: circle centre j0.24, radius 0.24.
        let m = Characteristic::mho(0.48, 90.0);
        assert!(m.contains(Complex64::new(0.0, 0.47)));
        assert!(!m.contains(Complex64::new(0.0, 0.49)));
        assert!(m.contains(Complex64::new(0.239, 0.24)));
        assert!(!m.contains(Complex64::new(0.241, 0.24)));
        assert!(
            !m.contains(Complex64::new(0.0, -0.01)),
            "directional: no reverse reach"
        );
    }

    #[test]
    fn memory_polarised_mho_tells_a_forward_bolted_fault_at_the_bus_from_a_reverse_one() {
        // Z_r = 0.48∠84.29°, pre-fault voltage 1∠0°, V = 0 (a bolted fault at the bus).
        let zr = Complex64::from_polar(0.48, 84.29f64.to_radians());
        let (v, v_mem) = (Complex64::default(), Complex64::new(1.0, 0.0));
        // Forward: the current into the line lags the pre-fault voltage by ~90° (I = −j):
        // Re(−j·Z_r) = 0.48·cos(−5.71°) = +0.4776 ≥ 0: operates.
        let fwd = Complex64::new(0.0, -1.0);
        assert!((((fwd * zr - v) * v_mem.conj()).re - 0.477_618).abs() < 1e-5);
        assert!(mho_operates(zr, v, fwd, v_mem));
        // Reverse: the current flows out of the line into the bus (I = +j): −0.4776 < 0.
        let rev = Complex64::new(0.0, 1.0);
        assert!(!mho_operates(zr, v, rev, v_mem));
        // Self-polarised (V_pol = V = 0) both are on the boundary, inside: today's trip of
        // every relay at a faulted bus.
        assert!(mho_operates(zr, v, fwd, v) && mho_operates(zr, v, rev, v));
        // With V_pol = V the comparator is the circle of eq. R1 (times |I|²): a point just
        // inside and one just outside the reach along the angle.
        let i = Complex64::from_polar(2.0, 0.3);
        for (k, inside) in [(0.99, true), (1.01, false)] {
            let v = zr * k * i;
            assert_eq!(mho_operates(zr, v, i, v), inside, "{k}");
            assert_eq!(Characteristic::Mho { reach: zr }.contains(v / i), inside);
        }
    }

    #[test]
    fn blinder_resistance_hand_values() {
        // A vertical blinder (90°): r_b is just R.
        assert!((blinder_resistance(Complex64::new(0.3, 5.0), PI / 2.0) - 0.3).abs() < 1e-12);
        // At 45°, the point (1, 1) lies on the blinder through the origin.
        assert!(blinder_resistance(Complex64::new(1.0, 1.0), PI / 4.0).abs() < 1e-12);
    }
}
