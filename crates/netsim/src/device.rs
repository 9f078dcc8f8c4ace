//! The dynamic devices of a network (docs/network.md §N16–N18): GFM inverters with the
//! SMIB model's APCL and current limiters, classical synchronous machines, and infinite
//! buses. Every device value is on the device's own MVA base, as in the files users have.

use gfmswing_model::apcl::Apcl;
use gfmswing_model::limiter::{CurrentLimiter, LimiterKind};
use gfmswing_model::system::LimiterSettings;
use gfmswing_network::DeviceId;
use num_complex::Complex64;

/// A grid-forming inverter at the bus of generator `id` (N16): internal voltage
/// `E_ref∠δ` (E_ref from the power flow), the current limiter, and the coupling impedance
/// `z_c` from the converter terminal to the bus. It takes the generator's dispatch: `P0`
/// is the power flow's P (the `apcl.p0_pu` given is ignored).
#[derive(Debug, Clone, PartialEq)]
pub struct GfmSpec {
    pub id: DeviceId,
    pub mbase_mva: f64,
    pub apcl: Apcl,
    pub limiter: GfmLimiter,
    /// Coupling impedance converter terminal → bus, pu on `mbase_mva` (0 when the
    /// transformer is a branch of the network).
    pub z_c_pu: Complex64,
}

impl GfmSpec {
    /// The rates of its own fast modes, 1/s: the APCL's root `1/(2H·D_p)` and the P
    /// filter's `1/T_f` (0 without a filter).
    pub fn own_rates(&self) -> (f64, f64) {
        let a = &self.apcl;
        let filter = if a.p_filter_s > 0.0 {
            1.0 / a.p_filter_s
        } else {
            0.0
        };
        (1.0 / (2.0 * a.h_s * a.d_p), filter)
    }
}

/// How a GFM's current limiter is given.
#[derive(Debug, Clone, PartialEq)]
pub enum GfmLimiter {
    /// Built at initialisation as the SMIB scenario builds it (`LimiterSettings::build`),
    /// with the healthy network seen from the GFM as `Z_Σ` (α_VI = tan φ unless given) and
    /// `E_ref` from the power flow.
    Settings {
        kind: LimiterKind,
        settings: LimiterSettings,
    },
    /// Exactly this limiter (own base).
    Exact(CurrentLimiter),
}

impl GfmLimiter {
    pub fn kind(&self) -> LimiterKind {
        match self {
            GfmLimiter::Settings { kind, .. } => *kind,
            GfmLimiter::Exact(l) => l.kind(),
        }
    }
}

/// A classical machine at the bus of generator `id` (N13): constant `E′` behind
/// `r_a + jX′d`, `2H dω/dt = P_m − P_e − D Δω`, values on `mbase_mva`.
#[derive(Debug, Clone, PartialEq)]
pub struct SgSpec {
    pub id: DeviceId,
    pub mbase_mva: f64,
    pub h_s: f64,
    pub d_pu: f64,
    pub r_a_pu: f64,
    pub x_d_prime_pu: f64,
}

impl SgSpec {
    /// The fastest rate of its own modes, 1/s, at nominal angular frequency `omega_n`: the
    /// swing `√(ω_n/(2H·X′d))` (synchronising power ≈ 1/X′d on its base, `|E| ≈ |V| ≈ 1`,
    /// an upper bound: the network's reactance lowers it) or the damping `D/(2H)`.
    pub fn own_rate(&self, omega_n: f64) -> f64 {
        (omega_n / (2.0 * self.h_s * self.x_d_prime_pu))
            .sqrt()
            .max(self.d_pu / (2.0 * self.h_s))
    }

    /// The smallest inertia whose [`SgSpec::own_rate`] stays at or below `rate`.
    pub fn h_for_rate(&self, omega_n: f64, rate: f64) -> f64 {
        (omega_n / (2.0 * self.x_d_prime_pu * rate * rate)).max(self.d_pu / (2.0 * rate))
    }
}

/// An infinite bus in place of generator `id`: a constant EMF behind `z_pu` (system base;
/// 0: the bus voltage itself is held). Its EMF is the power flow's, unless `emf` is given
/// (magnitude pu, angle rad).
#[derive(Debug, Clone, PartialEq)]
pub struct InfiniteSpec {
    pub id: DeviceId,
    pub z_pu: Complex64,
    pub emf: Option<(f64, f64)>,
}

/// The dynamic devices of a study.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Devices {
    pub gfm: Vec<GfmSpec>,
    pub sg: Vec<SgSpec>,
    pub infinite: Vec<InfiniteSpec>,
}

/// The kind of a device (the `kind` column of `machines.*`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DeviceKind {
    Gfm,
    Sg,
    Infinite,
}

impl DeviceKind {
    pub fn name(self) -> &'static str {
        match self {
            DeviceKind::Gfm => "gfm",
            DeviceKind::Sg => "sg",
            DeviceKind::Infinite => "infinite",
        }
    }
}

impl Devices {
    /// Classical machines only, one per DYR `GENCLS` record read for the network.
    pub fn classical(machines: &[gfmswing_network::dyr::ClassicalMachine]) -> Devices {
        Devices {
            sg: machines.iter().map(SgSpec::from).collect(),
            ..Devices::default()
        }
    }

    /// Every device id with its kind, in state order (GFMs, SGs, infinite buses).
    pub fn ids(&self) -> Vec<(DeviceId, DeviceKind)> {
        self.gfm
            .iter()
            .map(|g| (g.id.clone(), DeviceKind::Gfm))
            .chain(self.sg.iter().map(|s| (s.id.clone(), DeviceKind::Sg)))
            .chain(
                self.infinite
                    .iter()
                    .map(|s| (s.id.clone(), DeviceKind::Infinite)),
            )
            .collect()
    }
}

impl From<&gfmswing_network::dyr::ClassicalMachine> for SgSpec {
    /// A DYR `GENCLS` machine (X′d and R_a from the generator's ZSORCE, eq. N13).
    fn from(m: &gfmswing_network::dyr::ClassicalMachine) -> SgSpec {
        SgSpec {
            id: m.machine.clone(),
            mbase_mva: m.mbase_mva,
            h_s: m.h_s,
            d_pu: m.d_pu,
            r_a_pu: m.r_a_pu,
            x_d_prime_pu: m.x_d_prime_pu,
        }
    }
}

/// How loads behave in the dynamics (N19, N19a).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum LoadModel {
    /// Every load a constant admittance drawing its power-flow power at its power-flow
    /// voltage (N19): the network stays linear.
    #[default]
    ConstantImpedance,
    /// Constant impedance, constant current and constant power parts (N19a).
    Zip(ZipLoads),
}

/// ZIP loads (N19a). The power a load draws at voltage `u = |V|` is
/// `S(u) = S_Z·u² + S_I·u + S_P` (`S_Z`, `S_I`: the power at 1 pu of the impedance and
/// current parts); below `v_break_pu` the current and power parts become the impedance
/// that draws their power at `v_break_pu` (so `S_IP(u) = S_IP(v_b)·(u/v_b)²`), continuous
/// at the break, the way PSS/E reduces constant-MVA loads below PQBRAK (which uses an
/// undisclosed elliptical curve instead).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ZipLoads {
    /// Fractions `[Z, I, P]` of every load's active power at its power-flow voltage
    /// (summing to 1); `None`: each load's own components from the file (PSS/E `YP`, `IP`,
    /// `PL`; MATPOWER loads are constant power).
    pub p: Option<[f64; 3]>,
    /// The same for reactive power.
    pub q: Option<[f64; 3]>,
    /// The break voltage, pu (PSS/E's PQBRAK default: 0.7).
    pub v_break_pu: f64,
}

impl Default for ZipLoads {
    fn default() -> Self {
        ZipLoads {
            p: None,
            q: None,
            v_break_pu: 0.7,
        }
    }
}

impl ZipLoads {
    /// Why these settings cannot be used, if they cannot.
    pub fn check(&self) -> Result<(), String> {
        for (name, c) in [("p", self.p), ("q", self.q)] {
            if let Some(c) = c {
                if !c.iter().all(|x| x.is_finite()) || (c.iter().sum::<f64>() - 1.0).abs() > 1e-9 {
                    return Err(format!(
                        "ZIP fractions of {name} {c:?} must be finite and sum to 1"
                    ));
                }
            }
        }
        if !(self.v_break_pu > 0.0 && self.v_break_pu < 1.5) {
            return Err(format!(
                "ZIP break voltage {} pu must be in (0, 1.5)",
                self.v_break_pu
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sg(h_s: f64, d_pu: f64) -> SgSpec {
        SgSpec {
            id: DeviceId {
                bus: 1,
                id: "1".into(),
            },
            mbase_mva: 100.0,
            h_s,
            d_pu,
            r_a_pu: 0.0,
            x_d_prime_pu: 0.25,
        }
    }

    /// The swing's rate is `√(ω_n/(2H·X′d))` (hand value: ω_n = 100π, H = 5, X′d = 0.25:
    /// √(314.159/2.5) = 11.21 1/s) unless the damping `D/(2H)` is faster; the smallest
    /// inertia for a rate inverts it, whichever term binds.
    #[test]
    fn a_classical_machine_s_own_rate_and_the_inertia_for_a_rate() {
        let wn = 100.0 * std::f64::consts::PI;
        assert!((sg(5.0, 0.0).own_rate(wn) - 11.2100).abs() < 1e-4);
        assert!((sg(5.0, 400.0).own_rate(wn) - 40.0).abs() < 1e-12);
        for m in [sg(1e-6, 0.0), sg(2.0, 2e3), sg(7.0, 1.0)] {
            let h = m.h_for_rate(wn, m.own_rate(wn));
            assert!((h - m.h_s).abs() < 1e-9 * m.h_s, "{h} vs {}", m.h_s);
        }
    }
}
