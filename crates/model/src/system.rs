//! The whole system (network, source, limiter, controls) and its declared settings.

use gfmswing_params::{ConfigError, Kind, Param, Resolved, Schema};
use num_complex::Complex64;

use crate::apcl::{Apcl, ClassicalSg};
use crate::events::{Conditions, Fault, FaultSite};
use crate::limiter::{k_vi, AdaptivePi, CurrentLimiter, LimiterKind, Strategy};
use crate::limiter::{polar, Behind, QsPoint};
use crate::network::{polar_deg, LineReading, Network, Thevenin};

/// What drives the PCC.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Source {
    /// Grid-forming inverter with APCL and a current limiter.
    Gfm { apcl: Apcl, limiter: CurrentLimiter },
    /// Classical synchronous machine (reference trajectory, paper Fig. 5).
    Sg(ClassicalSg),
}

impl Source {
    /// The strategy this source follows.
    pub fn strategy(&self) -> Strategy {
        match self {
            Source::Gfm { limiter, .. } => Strategy::Gfm(limiter.kind()),
            Source::Sg(_) => Strategy::Sg,
        }
    }
}

/// Everything the equations need.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct System {
    pub network: Network,
    pub reading: LineReading,
    /// E_ref (GFM) or E′ (SG) magnitude; the phasor is `e_ref_pu + j0` in the source frame.
    pub e_ref_pu: f64,
    pub f_nominal_hz: f64,
    pub source: Source,
    /// The APCL of the scenario (also used for an SG's H and damping when not set).
    pub apcl: Apcl,
    /// The limiter the GFM would use (kept for the SG too, so a report can compare).
    pub limiter: CurrentLimiter,
}

impl System {
    /// Table I defaults: variable VI, APCL of Case A.
    pub fn table_one() -> System {
        let r = Resolved::defaults(&schema(), "built-in defaults").expect("valid defaults");
        System::from_resolved(&r).expect("consistent defaults")
    }

    pub fn omega_n(&self) -> f64 {
        2.0 * std::f64::consts::PI * self.f_nominal_hz
    }
    pub fn e_ref(&self) -> Complex64 {
        Complex64::new(self.e_ref_pu, 0.0)
    }
    /// α_VI of the limiter in force (0 when unlimited).
    pub fn alpha(&self) -> f64 {
        match self.limiter {
            CurrentLimiter::None
            | CurrentLimiter::SatCircular { .. }
            | CurrentLimiter::SatD { .. }
            | CurrentLimiter::SatQ { .. } => 0.0,
            CurrentLimiter::VariableVi { alpha, .. }
            | CurrentLimiter::AdaptiveVi { alpha, .. }
            | CurrentLimiter::Hybrid { alpha, .. } => alpha,
        }
    }
    /// The same system with a different limiter (theory compares strategies side by side).
    pub fn with_limiter(&self, limiter: CurrentLimiter) -> System {
        let mut s = *self;
        s.limiter = limiter;
        if let Source::Gfm { apcl, .. } = s.source {
            s.source = Source::Gfm { apcl, limiter };
        }
        s
    }
    /// Network seen from the source's internal EMF: the SG adds jX′_d in series.
    pub fn source_impedance(&self) -> Complex64 {
        match self.source {
            Source::Sg(sg) => Complex64::new(0.0, sg.x_d_prime_pu),
            Source::Gfm { .. } => Complex64::new(0.0, 0.0),
        }
    }
    /// Healthy network seen from the source EMF.
    pub fn thevenin(&self, delta: f64) -> Thevenin {
        let mut th = self.network.thevenin_healthy(delta);
        th.z += self.source_impedance();
        th
    }

    /// Network seen from the source EMF under `c` (fault, grid voltage), eq. M1/M10.
    pub fn thevenin_at(&self, delta: f64, c: &Conditions) -> Thevenin {
        let mut n = self.network;
        n.v_grid = c.v_grid_pu;
        let mut th = match c.fault {
            Some(Fault {
                site: FaultSite::Line { m },
                r_f_pu,
            }) => n.thevenin_faulted(delta, m, r_f_pu),
            Some(Fault {
                site: FaultSite::Pcc,
                r_f_pu,
            }) => crate::network::thevenin_pcc_fault(&n, delta, r_f_pu),
            None => n.thevenin_healthy(delta),
        };
        th.z += self.source_impedance();
        th
    }

    /// The limiter acting on the source (an SG has none).
    pub fn active_limiter(&self) -> CurrentLimiter {
        match self.source {
            Source::Gfm { limiter, .. } => limiter,
            Source::Sg(_) => CurrentLimiter::None,
        }
    }

    /// Quasi-static network solution at one instant, with the adaptive PI at state `x_pi`
    /// (eq. 10, M2–M5). Returns the operating point and the bus-B voltage.
    #[inline]
    pub fn solve(&self, delta: f64, c: &Conditions, x_pi: f64) -> (QsPoint, Complex64) {
        let (q, v_b, _) = self.prepare(c).solve(delta, x_pi);
        (q, v_b)
    }

    /// The network under fixed conditions, reduced once so that each solve costs one sincos
    /// and the limiter's solution (the engine's inner loop).
    pub fn prepare(&self, c: &Conditions) -> Prepared {
        // V_th = k_v · e^{−jδ}: the δ-independent part of M1/M10.
        let th0 = self.thevenin_at(0.0, c);
        let pcc_fault = matches!(
            c.fault,
            Some(Fault {
                site: FaultSite::Pcc,
                ..
            })
        );
        Prepared {
            k_v: th0.v,
            z_th: th0.z,
            z_out: self.source_impedance() + self.network.z_tr,
            e_ref: self.e_ref(),
            limiter: self.active_limiter(),
            behind: Behind::new(th0.z),
            line_from_pcc: pcc_fault.then_some((
                c.v_grid_pu,
                self.source_impedance(),
                self.network.z_sigma(),
                self.network.z_tr,
            )),
        }
    }

    /// The stable pre-disturbance equilibrium: the δ on the rising branch of the settled
    /// P-δ curve nearest zero where `P(δ) = p0`, and the adaptive PI state that holds it
    /// (`None` if P0 exceeds what the network can carry).
    pub fn equilibrium(&self, c: &Conditions) -> Option<(f64, f64)> {
        let lim = self.active_limiter();
        let p_of = |d: f64| lim.settled(self.e_ref(), self.thevenin_at(d, c)).p();
        // The grid −π + 2πk/n (0.1°), searched outward from δ = 0 (k = n/2): the first level
        // m whose interval on either side brackets a rising crossing holds the root nearest
        // zero (a root one level further out is at least as far from zero).
        let n = 3600_usize;
        let at =
            |k: usize| -std::f64::consts::PI + 2.0 * std::f64::consts::PI * k as f64 / n as f64;
        let f = |k: usize| p_of(at(k)) - c.p0_pu;
        let bisect = |(a, b): (f64, f64)| {
            let (mut lo, mut hi) = (a, b);
            for _ in 0..200 {
                let m = 0.5 * (lo + hi);
                if p_of(m) - c.p0_pu <= 0.0 {
                    lo = m;
                } else {
                    hi = m;
                }
                if hi - lo < 1e-15 {
                    break;
                }
            }
            0.5 * (lo + hi)
        };
        let mid = n / 2;
        // A walk at 1° first (every tenth point): the 0.1° walk then starts a degree short
        // of the first 1° level that brackets a crossing. The two agree unless P − P0 is
        // above zero for less than a degree nearer zero than that level (a grazing of P0 by
        // a local maximum of P, which the 0.1° grid may miss as well); without a 1° bracket
        // the 0.1° walk covers every level, as before.
        let coarse = {
            let s = 10;
            let (mut left, mut right) = (f(mid), f(mid));
            let mut found = None;
            let mut m = 0;
            while m + s <= mid {
                let (l_next, r_next) = (f(mid - m - s), f(mid + m + s));
                if (l_next <= 0.0 && left > 0.0) || (right <= 0.0 && r_next > 0.0) {
                    found = Some(m);
                    break;
                }
                (left, right) = (l_next, r_next);
                m += s;
            }
            found
        };
        let m0 = coarse.map_or(0, |m| m.saturating_sub(10));
        let (mut right, mut left) = (f(mid + m0), f(mid - m0));
        let mut best: Option<(f64, f64)> = None;
        for m in m0..mid {
            // Left interval [k−1, k] with k = mid − m, then right [k, k+1] with k = mid + m.
            let l_next = f(mid - m - 1);
            if l_next <= 0.0 && left > 0.0 {
                best = Some((bisect((at(mid - m - 1), at(mid - m))), 0.0));
            }
            let r_next = f(mid + m + 1);
            if right <= 0.0 && r_next > 0.0 {
                let d = bisect((at(mid + m), at(mid + m + 1)));
                if best.is_none_or(|(bd, _): (f64, f64)| d.abs() < bd.abs()) {
                    best = Some((d, 0.0));
                }
            }
            if best.is_some() {
                break;
            }
            (left, right) = (l_next, r_next);
        }
        let (d, _) = best?;
        let q = lim.settled(self.e_ref(), self.thevenin_at(d, c));
        let x = match lim {
            CurrentLimiter::AdaptiveVi { i_max, .. } => q.z_vi.norm() * i_max,
            _ => 0.0,
        };
        Some((d, x))
    }

    /// Conditions before any event.
    pub fn initial_conditions(&self) -> Conditions {
        Conditions {
            fault: None,
            p0_pu: self.apcl.p0_pu,
            v_grid_pu: self.network.v_grid,
        }
    }
}

/// A network reduced for fixed conditions: `V_th(δ) = k_v e^{−jδ}`, `Z_th` constant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prepared {
    pub k_v: Complex64,
    pub z_th: Complex64,
    /// Series impedance from the source EMF to bus B (jX′_d + Z_tr).
    pub z_out: Complex64,
    pub e_ref: Complex64,
    pub limiter: CurrentLimiter,
    /// `z_th` prepared for the limiter's solves.
    pub behind: Behind,
    /// During a PCC fault the relay's current is the line's, not the source's:
    /// `(|V_g|, Z_src, Z_Σ, Z_tr)` to compute it from the PCC voltage.
    pub line_from_pcc: Option<(f64, Complex64, Complex64, Complex64)>,
}

impl Prepared {
    /// `|E_ref − V_th(δ)|/|Z_th|` minus the limiter's activation current with the adaptive
    /// PI at `x_pi` ([`CurrentLimiter::onset_current`]): its sign says whether the limiter
    /// acts. `None` where there is no such threshold.
    pub fn activation_margin(&self, delta: f64, x_pi: f64) -> Option<f64> {
        let i_act = self.limiter.onset_current(x_pi)?;
        let de = self.e_ref - self.k_v * polar(1.0, delta).conj();
        let z = self.behind.magnitude();
        (z > 0.0).then(|| crate::limiter::mag(de) / z - i_act)
    }

    /// Operating point, bus-B voltage and the current through bus B at δ with the adaptive
    /// PI at `x_pi`. Away from a PCC fault the bus-B current is the source current.
    #[inline]
    pub fn solve(&self, delta: f64, x_pi: f64) -> (QsPoint, Complex64, Complex64) {
        // libm's sincos (`limiter::polar`; musl's, from fdlibm; error below 1 ulp): ≈ 70
        // instructions against glibc's ≈ 120, on the phasor engine's and the relay's every
        // solve.
        let rot = polar(1.0, delta).conj();
        let q = self
            .limiter
            .with_pi_state_behind(self.e_ref, self.k_v * rot, &self.behind, x_pi);
        match self.line_from_pcc {
            None => (q, q.v_pcc - self.z_out * q.i, q.i),
            Some((vg, z_src, z_sigma, z_tr)) => {
                let v_node = q.v_pcc - z_src * q.i;
                let i_line = (v_node - rot * vg) / z_sigma;
                (q, v_node - z_tr * i_line, i_line)
            }
        }
    }
}

/// The limiter's settings, kept whole so any strategy can be built from them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LimiterSettings {
    pub i_th: f64,
    pub i_max: f64,
    /// `None`: α_VI = tan φ (VI angle = angle of Z_Σ).
    pub alpha: Option<f64>,
    /// `None`: ΔV = |E_ref| (eq. 8).
    pub variable_dv: Option<f64>,
    pub pi: AdaptivePi,
    /// Hybrid: I_sat of the circular current-reference saturation (`None`: I_max).
    pub hybrid_i_sat: Option<f64>,
}

impl LimiterSettings {
    pub fn alpha_for(&self, z_sigma: Complex64) -> f64 {
        self.alpha.unwrap_or_else(|| z_sigma.arg().tan())
    }
    /// Table I's limiter settings (the built-in defaults of the `limiter` table).
    pub fn table_one() -> LimiterSettings {
        let r = Resolved::defaults(&schema(), "built-in defaults").expect("valid defaults");
        limiter_settings(&r).expect("consistent defaults")
    }
    /// Build the limiter of `kind` for a network with `z_sigma` and a source of
    /// `|E_ref| = e_ref`.
    pub fn build(&self, kind: LimiterKind, z_sigma: Complex64, e_ref: f64) -> CurrentLimiter {
        let alpha = self.alpha_for(z_sigma);
        let k = k_vi(
            self.variable_dv.unwrap_or(e_ref),
            self.i_max,
            self.i_th,
            alpha,
        );
        match kind {
            LimiterKind::None => CurrentLimiter::None,
            LimiterKind::Variable => CurrentLimiter::VariableVi {
                i_th: self.i_th,
                i_max: self.i_max,
                alpha,
                k_vi: k,
            },
            LimiterKind::SatCircular => CurrentLimiter::SatCircular { i_max: self.i_max },
            LimiterKind::SatD => CurrentLimiter::SatD { i_max: self.i_max },
            LimiterKind::SatQ => CurrentLimiter::SatQ { i_max: self.i_max },
            LimiterKind::Hybrid => CurrentLimiter::Hybrid {
                i_th: self.i_th,
                i_max: self.i_max,
                alpha,
                k_vi: k,
                i_sat: self.hybrid_i_sat.unwrap_or(self.i_max),
            },
            LimiterKind::Adaptive => CurrentLimiter::AdaptiveVi {
                i_th: self.i_th,
                i_max: self.i_max,
                alpha,
                pi: self.pi,
            },
        }
    }
}

/// The `system` table as written (Table I by default; unset impedances follow `line_reading`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SystemTable {
    pub line_reading: LineReading,
    pub z_tr_pu: f64,
    pub z_tr_angle_deg: f64,
    pub z_line_pu: Option<f64>,
    pub z_line_angle_deg: f64,
    pub z_grid_pu: Option<f64>,
    pub z_grid_angle_deg: f64,
    pub v_grid_pu: f64,
    pub e_ref_pu: f64,
    pub f_nominal_hz: f64,
}

impl Default for SystemTable {
    fn default() -> Self {
        SystemTable {
            line_reading: LineReading::ZoneConsistent,
            z_tr_pu: 0.16,
            z_tr_angle_deg: 88.57,
            z_line_pu: None,
            z_line_angle_deg: 84.29,
            z_grid_pu: None,
            z_grid_angle_deg: 84.29,
            v_grid_pu: 1.0,
            e_ref_pu: 1.0,
            f_nominal_hz: 50.0,
        }
    }
}

gfmswing_params::declare! {
    SystemTable in "system" {
        line_reading: Kind::Choice(LineReading::NAMES), "-",
            "Table I ambiguity: zone_consistent (Z_l = 0.6, Z_g = 0.3) or as_printed (Z_l = 0.3, Z_g = 0.6)";
        z_tr_pu: Kind::positive(100.0), "pu", "transformer impedance magnitude |Z_tr|";
        z_tr_angle_deg: Kind::float(0.0, 90.0), "deg", "transformer impedance angle";
        z_line_pu: Kind::positive(100.0), "pu", "line BC impedance magnitude |Z_l| (unset: from line_reading)";
        z_line_angle_deg: Kind::float(0.0, 90.0), "deg", "line BC impedance angle";
        z_grid_pu: Kind::positive(100.0), "pu", "grid Thevenin impedance magnitude |Z_g| (unset: from line_reading)";
        z_grid_angle_deg: Kind::float(0.0, 90.0), "deg", "grid Thevenin impedance angle";
        v_grid_pu: Kind::positive(2.0), "pu", "grid EMF magnitude |V_g|";
        e_ref_pu: Kind::positive(2.0), "pu", "GFM voltage set-point |E_ref| (reactive loop neglected)";
        f_nominal_hz: Kind::float(10.0, 1000.0), "Hz", "nominal frequency f_n";
    }
}

/// The `limiter` table as written (Table I by default).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LimiterTable {
    pub kind: LimiterKind,
    pub i_th_pu: f64,
    pub i_max_pu: f64,
    pub alpha_vi: Option<f64>,
    pub variable_delta_v_pu: Option<f64>,
    pub adaptive_kp: f64,
    pub adaptive_ki: f64,
    pub adaptive_dv_max_pu: f64,
    pub hybrid_i_sat_pu: Option<f64>,
}

impl Default for LimiterTable {
    fn default() -> Self {
        LimiterTable {
            kind: LimiterKind::Variable,
            i_th_pu: 1.0,
            i_max_pu: 1.2,
            alpha_vi: None,
            variable_delta_v_pu: None,
            adaptive_kp: 0.2,
            adaptive_ki: 40.0,
            adaptive_dv_max_pu: 1.0,
            hybrid_i_sat_pu: None,
        }
    }
}

gfmswing_params::declare! {
    LimiterTable in "limiter" {
        kind: Kind::Choice(LimiterKind::NAMES), "-", "current-limiting strategy";
        i_th_pu: Kind::positive(10.0), "pu", "I_th: VI activation threshold";
        i_max_pu: Kind::positive(10.0), "pu", "I_max: current limit (must exceed I_th)";
        alpha_vi: Kind::float(0.0, 1000.0), "-", "α_VI = X_VI/R_VI (unset: tan φ, the angle of Z_Σ)";
        variable_delta_v_pu = "variable.delta_v_pu": Kind::positive(10.0), "pu", "variable VI: ΔV in eq. 7 (unset: |E_ref|, eq. 8)";
        adaptive_kp = "adaptive.kp": Kind::float(0.0, 100.0), "pu/pu", "adaptive VI: proportional gain of the ΔV PI";
        adaptive_ki = "adaptive.ki": Kind::positive(1e5), "pu/(pu·s)", "adaptive VI: integral gain of the ΔV PI";
        adaptive_dv_max_pu = "adaptive.dv_max_pu": Kind::positive(10.0), "pu", "adaptive VI: clamp of ΔV and of the integrator, [0, dv_max]";
        hybrid_i_sat_pu = "hybrid.i_sat_pu": Kind::positive(10.0), "pu",
            "hybrid: I_sat of the circular current-reference saturation behind the variable VI (unset: I_max; must exceed I_th)";
    }
}

/// What drives the swing (`source.kind`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SourceKind {
    Gfm,
    Sg,
}

impl gfmswing_params::Choice for SourceKind {
    const NAMES: &'static [&'static str] = &["gfm", "sg"];
    fn name(self) -> &'static str {
        match self {
            SourceKind::Gfm => "gfm",
            SourceKind::Sg => "sg",
        }
    }
    fn parse(s: &str) -> Option<SourceKind> {
        match s {
            "gfm" => Some(SourceKind::Gfm),
            "sg" => Some(SourceKind::Sg),
            _ => None,
        }
    }
}

/// The `source` table as written.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SourceTable {
    pub kind: SourceKind,
    pub sg_x_d_prime_pu: f64,
    pub sg_h_s: Option<f64>,
    pub sg_d_pu: Option<f64>,
}

impl Default for SourceTable {
    fn default() -> Self {
        SourceTable {
            kind: SourceKind::Gfm,
            sg_x_d_prime_pu: 0.0,
            sg_h_s: None,
            sg_d_pu: None,
        }
    }
}

gfmswing_params::declare! {
    SourceTable in "source" {
        kind: Kind::Choice(<SourceKind as gfmswing_params::Choice>::NAMES), "-", "gfm inverter, or classical synchronous generator baseline";
        sg_x_d_prime_pu = "sg.x_d_prime_pu": Kind::float(0.0, 10.0), "pu",
            "SG transient reactance X′_d in series with Z_tr (0: E′ at the PCC, as the paper's Fig. 5 compares)";
        sg_h_s = "sg.h_s": Kind::positive(1000.0), "s", "SG inertia H (unset: controls.h_s)";
        sg_d_pu = "sg.d_pu": Kind::float(0.0, 1e4), "pu", "SG damping D (unset: 1/controls.d_p)";
    }
}

/// The system's fields (tables `system`, `limiter`, `controls`, `source`), each declared
/// beside the struct it fills.
pub fn params() -> Vec<Param> {
    let mut v = SystemTable::params();
    v.extend(LimiterTable::params());
    v.extend(Apcl::params());
    v.extend(SourceTable::params());
    v
}

/// Schema of a stand-alone system file (`theory --system FILE`).
pub fn schema() -> Schema {
    let mut s = Schema::new();
    s.extend(params());
    s
}

impl System {
    /// Build from resolved values; cross-field rules are checked here (I_max > I_th).
    pub fn from_resolved(r: &Resolved) -> Result<System, ConfigError> {
        let st = SystemTable::from_resolved(r);
        let reading = st.line_reading;
        let t1 = Network::table_one(reading);
        let network = Network {
            z_tr: polar_deg(st.z_tr_pu, st.z_tr_angle_deg),
            z_line: polar_deg(
                st.z_line_pu.unwrap_or(t1.z_line.norm()),
                st.z_line_angle_deg,
            ),
            z_grid: polar_deg(
                st.z_grid_pu.unwrap_or(t1.z_grid.norm()),
                st.z_grid_angle_deg,
            ),
            v_grid: st.v_grid_pu,
        };
        let ls = limiter_settings(r)?;
        let e_ref_pu = st.e_ref_pu;
        let kind = LimiterTable::from_resolved(r).kind;
        let limiter = ls.build(kind, network.z_sigma(), e_ref_pu);
        let apcl = Apcl::from_resolved(r);
        let src = SourceTable::from_resolved(r);
        let source = match src.kind {
            SourceKind::Sg => Source::Sg(ClassicalSg {
                h_s: src.sg_h_s.unwrap_or(apcl.h_s),
                d_pu: src.sg_d_pu.unwrap_or(1.0 / apcl.d_p),
                pm_pu: apcl.p0_pu,
                x_d_prime_pu: src.sg_x_d_prime_pu,
            }),
            SourceKind::Gfm => Source::Gfm { apcl, limiter },
        };
        Ok(System {
            network,
            reading,
            e_ref_pu,
            f_nominal_hz: st.f_nominal_hz,
            source,
            apcl,
            limiter,
        })
    }
}

/// The limiter table, with `I_max > I_th` and `I_sat > I_th` enforced.
pub fn limiter_settings(r: &Resolved) -> Result<LimiterSettings, ConfigError> {
    let t = LimiterTable::from_resolved(r);
    let (i_th, i_max) = (t.i_th_pu, t.i_max_pu);
    if i_max <= i_th {
        return Err(r.invalid(
            "limiter.i_max_pu",
            format!("I_max = {i_max} must exceed I_th = {i_th}"),
            format!("({i_th}, 10] pu"),
        ));
    }
    if let Some(i_sat) = t.hybrid_i_sat_pu {
        if i_sat <= i_th {
            return Err(r.invalid(
                "limiter.hybrid.i_sat_pu",
                format!("I_sat = {i_sat} must exceed I_th = {i_th}"),
                format!("({i_th}, 10] pu"),
            ));
        }
    }
    Ok(LimiterSettings {
        hybrid_i_sat: t.hybrid_i_sat_pu,
        i_th,
        i_max,
        alpha: t.alpha_vi,
        variable_dv: t.variable_delta_v_pu,
        pi: AdaptivePi {
            kp: t.adaptive_kp,
            ki: t.adaptive_ki,
            dv_max: t.adaptive_dv_max_pu,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `Prepared::activation_margin` changes sign exactly where the limiter starts to act:
    /// below it the solution is the unlimited one (no VI, |I| = |ΔE|/|Z|), above it the VI
    /// is in force or the circular saturation holds |I| at I_max (checked over δ, healthy
    /// and faulted networks, and for the adaptive VI at PI states below and above
    /// kp (I_max − I_th) = 0.04, where its onset moves from I_max down to I_th).
    #[test]
    fn the_activation_margin_marks_where_the_limiter_acts() {
        for kind in ["variable", "adaptive", "hybrid", "sat_circular"] {
            let text = format!("[limiter]\nkind = '{kind}'\n");
            let r = Resolved::from_toml(&schema(), "sys.toml", &text).unwrap();
            let sys = System::from_resolved(&r).unwrap();
            let mut c = sys.initial_conditions();
            for fault in [false, true] {
                if fault {
                    c.fault = Some(Fault {
                        site: FaultSite::Line { m: 0.5 },
                        r_f_pu: 0.05,
                    });
                }
                let net = sys.prepare(&c);
                for x in [0.0, 0.01, 0.03, 0.5] {
                    let (mut below, mut above) = (0, 0);
                    for k in 0..720 {
                        let d = -std::f64::consts::PI + k as f64 * std::f64::consts::PI / 360.0;
                        let m = net.activation_margin(d, x).unwrap();
                        if m.abs() < 1e-6 {
                            continue;
                        }
                        let (q, _, _) = net.solve(d, x);
                        let th = sys.thevenin_at(d, &c);
                        let i_u = ((sys.e_ref() - th.v) / th.z).norm();
                        let acts = q.z_vi.norm() > 0.0 || q.i.norm() < i_u - 1e-9;
                        assert_eq!(acts, m > 0.0, "{kind} fault {fault} x {x} δ {d}: {m}");
                        if m > 0.0 {
                            above += 1;
                        } else {
                            below += 1;
                        }
                    }
                    // On the healthy network both sides occur (a fault makes the current
                    // large at every δ).
                    assert!(fault || (above > 0 && below > 0), "{kind}: {above} {below}");
                }
            }
        }
    }

    #[test]
    fn i_max_must_exceed_i_th() {
        let text = "[limiter]\ni_th_pu = 1.2\ni_max_pu = 1.0\n";
        let r = Resolved::from_toml(&schema(), "sys.toml", text).unwrap();
        let e = System::from_resolved(&r).unwrap_err().to_string();
        assert_eq!(
            e,
            "sys.toml:3:1: field `limiter.i_max_pu`: I_max = 1 must exceed I_th = 1.2; allowed: (1.2, 10] pu"
        );
    }

    #[test]
    fn i_sat_must_exceed_i_th() {
        let text = "[limiter]\nkind = 'hybrid'\nhybrid.i_sat_pu = 0.9\n";
        let r = Resolved::from_toml(&schema(), "sys.toml", text).unwrap();
        let e = System::from_resolved(&r).unwrap_err().to_string();
        assert_eq!(
            e,
            "sys.toml:3:8: field `limiter.hybrid.i_sat_pu`: I_sat = 0.9 must exceed I_th = 1; allowed: (1, 10] pu"
        );
        // Unset: I_sat = I_max.
        let r = Resolved::from_toml(&schema(), "s.toml", "limiter.kind = 'hybrid'\n").unwrap();
        let s = System::from_resolved(&r).unwrap();
        assert!(matches!(s.limiter, CurrentLimiter::Hybrid { i_sat, i_max, .. } if i_sat == i_max));
    }

    #[test]
    fn case_a_equilibrium_is_27_93_deg() {
        let s = System::table_one();
        let (d, x) = s.equilibrium(&s.initial_conditions()).unwrap();
        // Table I, P0 = 0.45: δ0 = 27.93° (closed form: cos(φ+δ0) = cos φ − P0 |Z_Σ|).
        let z = s.network.z_sigma();
        let want = ((z.arg()).cos() - 0.45 * z.norm()).acos() - z.arg();
        assert!((d - want).abs() < 1e-12, "{d} vs {want}");
        assert!((d.to_degrees() - 27.93).abs() < 0.005);
        assert_eq!(x, 0.0);
        let c = Conditions {
            p0_pu: 1.2,
            ..s.initial_conditions()
        };
        assert!(
            s.equilibrium(&c).is_none(),
            "1.2 pu exceeds P_max of every strategy"
        );
    }

    /// The equilibrium against a brute-force scan of the settled P-δ curve on the 0.1° grid,
    /// for every limiter and loads from reverse to beyond P_max: P(δ0) = P0 with P rising
    /// there, and no rising crossing of P0 nearer δ = 0 on the grid; none found only when
    /// the grid has no rising crossing at all. (The search walks at 1° first.)
    #[test]
    fn the_equilibrium_is_the_rising_root_nearest_zero() {
        use std::f64::consts::PI;
        let kinds = [
            "none",
            "variable",
            "adaptive",
            "hybrid",
            "sat_circular",
            "sat_d",
            "sat_q",
        ];
        let mut found = 0;
        for kind in kinds {
            let text = format!("[limiter]\nkind = '{kind}'\n");
            let r = Resolved::from_toml(&schema(), "sys.toml", &text).unwrap();
            let sys = System::from_resolved(&r).unwrap();
            let lim = sys.active_limiter();
            for k in 0..25 {
                let c = Conditions {
                    p0_pu: -0.4 + 0.07 * k as f64,
                    ..sys.initial_conditions()
                };
                let p = |d: f64| lim.settled(sys.e_ref(), sys.thevenin_at(d, &c)).p() - c.p0_pu;
                let at = |j: usize| -PI + 2.0 * PI * j as f64 / 3600.0;
                // Every rising crossing of the grid: the interval's nearer end to zero.
                let rising: Vec<f64> = (0..3600)
                    .filter(|&j| p(at(j)) <= 0.0 && p(at(j + 1)) > 0.0)
                    .map(|j| if at(j + 1) <= 0.0 { at(j + 1) } else { at(j) })
                    .collect();
                match sys.equilibrium(&c) {
                    None => assert!(rising.is_empty(), "{kind} P0 {}: {rising:?}", c.p0_pu),
                    Some((d0, _)) => {
                        found += 1;
                        assert!(p(d0).abs() < 1e-9, "{kind} P0 {}: {}", c.p0_pu, p(d0));
                        assert!(
                            p(d0 + 1e-4) > p(d0 - 1e-4),
                            "{kind} P0 {}: falling",
                            c.p0_pu
                        );
                        let step = 2.0 * PI / 3600.0;
                        let nearest = rising.iter().map(|d| d.abs()).fold(f64::INFINITY, f64::min);
                        assert!(
                            d0.abs() <= nearest + step,
                            "{kind} P0 {}: δ0 {d0} but a rising crossing at |δ| {nearest}",
                            c.p0_pu
                        );
                    }
                }
            }
        }
        assert!(found > 100, "{found} equilibria");
    }

    #[test]
    fn readings_swap_line_and_grid() {
        let r = Resolved::from_toml(&schema(), "s.toml", "system.line_reading = 'as_printed'\n")
            .unwrap();
        let s = System::from_resolved(&r).unwrap();
        assert!((s.network.z_line.norm() - 0.3).abs() < 1e-15);
        assert!((s.network.z_grid.norm() - 0.6).abs() < 1e-15);
        let d = System::table_one();
        assert!((d.network.z_line.norm() - 0.6).abs() < 1e-15);
        assert!((d.network.z_sigma() - s.network.z_sigma()).norm() < 1e-15);
    }

    #[test]
    fn non_positive_impedance_rejected() {
        let e =
            Resolved::from_toml(&schema(), "s.toml", "[system]\nz_line_pu = 0.0\n").unwrap_err();
        assert_eq!(
            e.to_string(),
            "s.toml:2:13: field `system.z_line_pu` = 0 is out of range; allowed: (0, 100] pu"
        );
    }
}
