//! The single-machine network of paper Fig. 1 (docs/equations.md §2).
//!
//! ```text
//! GFM --(Lf)-- PCC --Z_tr-- B [relay] ---- m·Z_l ---- F ---- (1−m)·Z_l ---- C --Z_g-- V_g∠−δ
//! ```
//! Phasors are in the GFM's own frame (E_ref on the real axis); the grid source sits at −δ.

use num_complex::Complex64;

/// `mag ∠ angle_deg`.
#[inline]
pub fn polar_deg(mag: f64, angle_deg: f64) -> Complex64 {
    Complex64::from_polar(mag, angle_deg.to_radians())
}

/// Which of Table I's two printings of Z_l and Z_g is used (see docs/equations.md §2.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LineReading {
    /// Z_l = 0.6, Z_g = 0.3: fits the zone reaches "80/120/200 % of Z_l" (default).
    ZoneConsistent,
    /// Z_l = 0.3, Z_g = 0.6, as Table I prints them.
    AsPrinted,
}

impl gfmswing_params::Choice for LineReading {
    const NAMES: &'static [&'static str] = LineReading::NAMES;
    fn name(self) -> &'static str {
        LineReading::name(self)
    }
    fn parse(s: &str) -> Option<LineReading> {
        LineReading::NAMES
            .iter()
            .position(|n| *n == s)
            .map(|k| [LineReading::ZoneConsistent, LineReading::AsPrinted][k])
    }
}

impl LineReading {
    pub const NAMES: &'static [&'static str] = &["zone_consistent", "as_printed"];
    pub fn name(self) -> &'static str {
        match self {
            LineReading::ZoneConsistent => "zone_consistent",
            LineReading::AsPrinted => "as_printed",
        }
    }
}

/// Series impedances and sources of the system.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Network {
    pub z_tr: Complex64,
    pub z_line: Complex64,
    pub z_grid: Complex64,
    /// Grid Thevenin EMF magnitude |V_g|.
    pub v_grid: f64,
}

impl Network {
    /// Table I under the given reading.
    pub fn table_one(reading: LineReading) -> Network {
        let (zl, zg) = match reading {
            LineReading::ZoneConsistent => (0.6, 0.3),
            LineReading::AsPrinted => (0.3, 0.6),
        };
        Network {
            z_tr: polar_deg(0.16, 88.57),
            z_line: polar_deg(zl, 84.29),
            z_grid: polar_deg(zg, 84.29),
            v_grid: 1.0,
        }
    }

    /// `Z_Σ = Z_tr + Z_l + Z_g` (paper §II-A).
    #[inline]
    pub fn z_sigma(&self) -> Complex64 {
        self.z_tr + self.z_line + self.z_grid
    }

    /// `Z_l + Z_g`: the centre D of the VI-limited arcs (eq. 22, 24).
    #[inline]
    pub fn z_line_grid(&self) -> Complex64 {
        self.z_line + self.z_grid
    }

    /// Grid source phasor `V_g∠−δ` in the GFM frame.
    #[inline]
    pub fn grid_phasor(&self, delta_rad: f64) -> Complex64 {
        Complex64::from_polar(self.v_grid, -delta_rad)
    }

    /// The grid seen from the PCC, healthy network: `(V_th, Z_th) = (V_g∠−δ, Z_Σ)`.
    #[inline]
    pub fn thevenin_healthy(&self, delta_rad: f64) -> Thevenin {
        Thevenin {
            v: self.grid_phasor(delta_rad),
            z: self.z_sigma(),
        }
    }

    /// The grid seen from the PCC during a three-phase fault at fraction `m` of line BC
    /// (from B) through `r_f` (eq. M10):
    /// `Z_a = Z_tr + m Z_l`, `Z_b = (1−m) Z_l + Z_g`,
    /// `V_th = V_g∠−δ · R_f/(R_f + Z_b)`, `Z_th = Z_a + Z_b R_f/(Z_b + R_f)`.
    pub fn thevenin_faulted(&self, delta_rad: f64, m: f64, r_f: f64) -> Thevenin {
        let za = self.z_tr + self.z_line * m;
        let zb = self.z_line * (1.0 - m) + self.z_grid;
        let rf = Complex64::new(r_f, 0.0);
        let denom = zb + rf;
        if denom.norm() == 0.0 {
            return Thevenin {
                v: Complex64::new(0.0, 0.0),
                z: za,
            };
        }
        Thevenin {
            v: self.grid_phasor(delta_rad) * rf / denom,
            z: za + zb * rf / denom,
        }
    }
}

/// The grid seen from the PCC during a three-phase fault at the PCC through `r_f`:
/// `V_th = V_g∠−δ · R_f/(R_f + Z_Σ)`, `Z_th = Z_Σ R_f/(Z_Σ + R_f)` (eq. M11).
pub fn thevenin_pcc_fault(n: &Network, delta_rad: f64, r_f: f64) -> Thevenin {
    let rf = Complex64::new(r_f, 0.0);
    let zs = n.z_sigma();
    Thevenin {
        v: n.grid_phasor(delta_rad) * rf / (zs + rf),
        z: zs * rf / (zs + rf),
    }
}

/// Thevenin equivalent of everything beyond the PCC.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Thevenin {
    pub v: Complex64,
    pub z: Complex64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn z_sigma_matches_table_one_under_both_readings() {
        for reading in [LineReading::ZoneConsistent, LineReading::AsPrinted] {
            let zs = Network::table_one(reading).z_sigma();
            // Table I: |Z_Σ| = 1.0596, φ = 84.94° (to the printed digits).
            assert!((zs.norm() - 1.0596).abs() < 5e-5, "{}", zs.norm());
            assert!(
                (zs.arg().to_degrees() - 84.94).abs() < 5e-3,
                "{}",
                zs.arg().to_degrees()
            );
        }
    }

    #[test]
    fn faulted_thevenin_limits() {
        let n = Network::table_one(LineReading::ZoneConsistent);
        // A bolted fault: no source behind the fault, the PCC sees Z_tr + m Z_l.
        let th = n.thevenin_faulted(0.3, 0.5, 0.0);
        assert_eq!(th.v, Complex64::new(0.0, 0.0));
        assert!((th.z - (n.z_tr + n.z_line * 0.5)).norm() < 1e-15);
        // A very high fault resistance leaves the healthy network.
        let th = n.thevenin_faulted(0.3, 0.5, 1e12);
        let h = n.thevenin_healthy(0.3);
        assert!((th.v - h.v).norm() < 1e-9 && (th.z - h.z).norm() < 1e-9);
    }
}
