//! Dynamic (EMT, averaged) model: positive-sequence dq equations in a frame rotating at ω_n
//! (docs/equations.md §9). Pure equations: state → derivatives; `sim` steps them.
//!
//! Network states are in the *global* frame (rotating at ω_n, grid source at θ_g); the GFM's
//! controls work in its own frame, rotated by θ = δ + θ_g. Per unit with time in seconds:
//! an inductance of reactance x obeys `(x/ω_n) di/dt = v − (r + jx) i`.

use num_complex::Complex64;

use crate::apcl::SwingState;
use crate::blocks::pi_clamped;
use crate::events::{Fault, FaultSite};
use crate::limiter::{mag, CurrentLimiter};
use crate::network::Network;
use crate::system::{Source, System};

const J: Complex64 = Complex64 { re: 0.0, im: 1.0 };

/// Inverter filter and inner-loop parameters. Defaults: D'Arco, Suul, Fosso, "A Virtual
/// Synchronous Machine implementation for distributed control of power converters in
/// SmartGrids", EPSR 122 (2015), Table 1 — already per unit on the converter rating, which is
/// this system's base. (Its grid-side filter inductor l_g is not used: Z_tr plays that role.)
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EmtParams {
    pub lf_pu: f64,
    pub rf_pu: f64,
    pub cf_pu: f64,
    pub kpv: f64,
    pub kiv: f64,
    pub kpc: f64,
    pub kic: f64,
    /// Current feed-forward into the current reference (0 or 1).
    pub kffi: f64,
    /// Voltage feed-forward into the bridge voltage reference (0 or 1).
    pub kffv: f64,
    /// First-order lag standing for the PWM/computation delay (0: ideal averaged bridge).
    pub bridge_delay_s: f64,
    /// Realise the VI's reactance as a virtual *inductance*, `v = R i + jX i + (X/ω_n) di/dt`
    /// (`true`, default), or as the quasi-static `R i + jX i` of eq. 3–6 (`false`). With
    /// X_VI of several pu (α = 11.3) the quasi-static form inside the voltage loop's
    /// bandwidth makes the cascade unstable (docs/equations.md M21); both forms coincide in
    /// steady state, so the phasor theory is unchanged.
    pub dynamic_vi: bool,
    /// Back-calculation anti-windup gain k_aw of the voltage PI when the current reference
    /// is saturated (M45): `dξ/dt = e_v − (k_aw/k_pv)(i_u − i_sat)`; tracking time constant
    /// `T_t = k_pv/(k_aw k_iv)` (1 = the PI's own T_i = k_pv/k_iv). Default 1.
    pub aw_gain: f64,
}

impl Default for EmtParams {
    fn default() -> Self {
        EmtParams {
            lf_pu: 0.08,
            rf_pu: 0.003,
            cf_pu: 0.074,
            kpv: 0.59,
            kiv: 736.0,
            kpc: 1.27,
            kic: 14.3,
            kffi: 0.0,
            kffv: 0.0,
            bridge_delay_s: 0.0,
            dynamic_vi: true,
            aw_gain: 1.0,
        }
    }
}

impl EmtParams {
    /// Approximate closed-loop bandwidths (rad/s): current loop `k_pc ω_n / l_f`, voltage
    /// loop `k_pv ω_n / c_f` (the proportional gains over the plants' per-unit time constants).
    pub fn bandwidths(&self, omega_n: f64) -> (f64, f64) {
        (
            self.kpc * omega_n / self.lf_pu,
            self.kpv * omega_n / self.cf_pu,
        )
    }
}

/// Number of real state variables.
pub const N: usize = 18;

/// The dynamic state, named.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EmtState {
    /// δ, ω − ω0, filtered P.
    pub swing: SwingState,
    /// Adaptive-VI PI integrator.
    pub x_pi: f64,
    /// Voltage-PI integrator (GFM frame).
    pub xi: Complex64,
    /// Current-PI integrator (GFM frame).
    pub gamma: Complex64,
    /// Bridge voltage (global frame; a state only with a bridge delay).
    pub v_c: Complex64,
    /// Filter (bridge-side) current.
    pub i_f: Complex64,
    /// PCC (filter capacitor) voltage.
    pub v_o: Complex64,
    /// Current from the PCC towards F (through bus B: the relay's current).
    pub i_a: Complex64,
    /// Current from F towards the grid (equal to i_a when no fault is applied).
    pub i_b: Complex64,
}

impl EmtState {
    pub fn to_array(&self) -> [f64; N] {
        let s = self;
        [
            s.swing.delta,
            s.swing.dw,
            s.swing.p_meas,
            s.x_pi,
            s.xi.re,
            s.xi.im,
            s.gamma.re,
            s.gamma.im,
            s.v_c.re,
            s.v_c.im,
            s.i_f.re,
            s.i_f.im,
            s.v_o.re,
            s.v_o.im,
            s.i_a.re,
            s.i_a.im,
            s.i_b.re,
            s.i_b.im,
        ]
    }
    pub fn from_array(a: &[f64; N]) -> EmtState {
        let c = |k: usize| Complex64::new(a[k], a[k + 1]);
        EmtState {
            swing: SwingState {
                delta: a[0],
                dw: a[1],
                p_meas: a[2],
            },
            x_pi: a[3],
            xi: c(4),
            gamma: c(6),
            v_c: c(8),
            i_f: c(10),
            v_o: c(12),
            i_a: c(14),
            i_b: c(16),
        }
    }
}

/// Conditions of the network in force (constant between events).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EmtNet {
    /// Grid EMF phasor in the global frame, `V_g e^{jθ_g}`.
    pub v_grid: Complex64,
    pub p0_pu: f64,
    /// The fault in force, if any.
    pub fault: Option<Fault>,
}

/// Quantities besides the derivatives that a recorder wants.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EmtOutputs {
    pub p: f64,
    pub z_vi: Complex64,
    pub dv: f64,
    /// Bus-B voltage (global frame), including the L di/dt drop of Z_tr.
    pub v_b: Complex64,
    /// Current through bus B (global frame).
    pub i_b: Complex64,
    /// Source (inverter output) current magnitude the VI acts on.
    pub i_src: Complex64,
}

/// The model: system parameters plus inverter parameters, with the network reduced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EmtModel {
    pub sys: System,
    pub p: EmtParams,
}

impl EmtModel {
    fn omega_n(&self) -> f64 {
        self.sys.omega_n()
    }

    /// Series branches `(Z_a, Z_b)` around the fault point of a line fault: source side
    /// (E′ or PCC → F) and F → grid EMF; the healthy network uses their sum.
    fn branches(&self, m: f64) -> (Complex64, Complex64) {
        let n: &Network = &self.sys.network;
        let z_src = self.sys.source_impedance();
        (
            z_src + n.z_tr + n.z_line * m,
            n.z_line * (1.0 - m) + n.z_grid,
        )
    }

    /// Derivatives and outputs at state `s` under `net` (docs/equations.md eq. M20–M29).
    pub fn rates(&self, s: &EmtState, net: &EmtNet) -> (EmtState, EmtOutputs) {
        let wn = self.omega_n();
        let theta = s.swing.delta + net.v_grid.arg();
        let rot = Complex64::from_polar(1.0, theta); // GFM frame → global
        let mut d = EmtState::default();
        let mut out = EmtOutputs::default();
        let gfm = matches!(self.sys.source, Source::Gfm { .. });
        let z_out = self.sys.source_impedance() + self.sys.network.z_tr;

        // Source terminal voltage (global frame): E′e^{jθ} for the SG, the PCC state for the GFM.
        let v_src = if gfm { s.v_o } else { rot * self.sys.e_ref() };

        // Network (M26–M28). `i_a` is the current leaving the source terminal towards the
        // grid through bus B; during a line fault `i_b` is the current beyond the fault.
        let mut i_node_fault = Complex64::new(0.0, 0.0); // current into a PCC fault
        match net.fault {
            None
            | Some(Fault {
                site: FaultSite::Pcc,
                ..
            }) => {
                let z = self.sys.network.z_sigma() + self.sys.source_impedance();
                d.i_a = (v_src - net.v_grid - z * s.i_a) * (wn / z.im);
                d.i_b = d.i_a;
                out.v_b = v_src - z_out * s.i_a - d.i_a * (z_out.im / wn);
                out.i_b = s.i_a;
                if let Some(Fault { r_f_pu, .. }) = net.fault {
                    if r_f_pu > 0.0 {
                        i_node_fault = s.v_o / r_f_pu;
                    }
                }
            }
            Some(Fault {
                site: FaultSite::Line { m },
                r_f_pu,
            }) => {
                let (za, zb) = self.branches(m);
                let v_f = (s.i_a - s.i_b) * r_f_pu;
                d.i_a = (v_src - v_f - za * s.i_a) * (wn / za.im);
                d.i_b = (v_f - net.v_grid - zb * s.i_b) * (wn / zb.im);
                out.v_b = v_src - z_out * s.i_a - d.i_a * (z_out.im / wn);
                out.i_b = s.i_a;
            }
        }
        out.p = (v_src * s.i_a.conj()).re;

        // Swing (eq. 25–26 / M9).
        let r = match self.sys.source {
            Source::Gfm { apcl, .. } => apcl.rates(&s.swing, out.p, net.p0_pu, wn, 0.0),
            Source::Sg(sg) => sg.rates(&s.swing, out.p, net.p0_pu, wn, 0.0),
        };
        d.swing = SwingState {
            delta: r.delta,
            dw: r.dw,
            p_meas: r.p_meas,
        };
        out.i_src = s.i_a;

        if let Source::Gfm { limiter, .. } = self.sys.source {
            let p = &self.p;
            let back = rot.conj(); // global → GFM frame
            let bolted_pcc =
                matches!(net.fault, Some(Fault { site: FaultSite::Pcc, r_f_pu }) if r_f_pu == 0.0);
            // The output current at the PCC: into the network plus into a PCC fault. For a
            // bolted PCC fault the capacitor is shorted and carries nothing: i_o = i_f.
            let i_out = if bolted_pcc {
                s.i_f
            } else {
                s.i_a + i_node_fault
            };
            out.i_src = i_out;
            let (i_o, v_o, i_f) = (i_out * back, s.v_o * back, s.i_f * back);
            // Virtual impedance from the measured output current (eq. 1–6, M6).
            let i_mag = mag(i_o);
            // The capacitor voltage's rate depends on states only; it gives a PCC fault's
            // current rate for the dynamic VI below.
            d.v_o = if bolted_pcc {
                Complex64::new(0.0, 0.0)
            } else {
                (s.i_f - s.i_a - i_node_fault - J * p.cf_pu * s.v_o) * (wn / p.cf_pu)
            };
            let (z_vi, dv, dx) = match limiter {
                CurrentLimiter::None
                | CurrentLimiter::SatCircular { .. }
                | CurrentLimiter::SatD { .. }
                | CurrentLimiter::SatQ { .. } => (Complex64::new(0.0, 0.0), 0.0, 0.0),
                CurrentLimiter::VariableVi {
                    i_th, alpha, k_vi, ..
                }
                | CurrentLimiter::Hybrid {
                    i_th, alpha, k_vi, ..
                } => (
                    crate::vi_impedance(k_vi, alpha, i_mag, i_th),
                    limiter.delta_v(i_mag, 0.0),
                    0.0,
                ),
                CurrentLimiter::AdaptiveVi {
                    i_th,
                    i_max,
                    alpha,
                    pi,
                } => {
                    let (dv, dx) = pi_clamped(s.x_pi, i_mag - i_max, pi.kp, pi.ki, 0.0, pi.dv_max);
                    let k = crate::k_vi(dv, i_max, i_th, alpha);
                    (crate::vi_impedance(k, alpha, i_mag, i_th), dv, dx)
                }
            };
            out.z_vi = z_vi;
            out.dv = dv;
            d.x_pi = dx;
            // Eq. 3–6, with the reactance realised as an inductance when `dynamic_vi` (M21):
            // in the GFM frame `R i + jωX i + (X/ω_n) d(i e^{−jθ})/dt`
            //   = `R i + jX i + (X/ω_n) e^{−jθ} di/dt` (global-frame derivative).
            let mut v_drop = z_vi * i_o;
            if p.dynamic_vi && !bolted_pcc && z_vi.im != 0.0 {
                let di_out = match net.fault {
                    Some(Fault {
                        site: FaultSite::Pcc,
                        r_f_pu,
                    }) => d.i_a + d.v_o / r_f_pu,
                    _ => d.i_a,
                };
                v_drop += di_out * back * (z_vi.im / wn);
            }
            let v_ref = self.sys.e_ref() - v_drop;
            let w = 1.0 + s.swing.dw;
            // Voltage PI with decoupling and optional current feed-forward (M22), its output
            // saturated (M40) with back-calculation anti-windup (M45).
            let ev = v_ref - v_o;
            let i_u = ev * p.kpv + s.xi * p.kiv + J * w * p.cf_pu * v_o + i_o * p.kffi;
            let i_ref = match limiter.saturation() {
                Some((shape, lim)) => shape.clip(i_u, lim),
                None => i_u,
            };
            d.xi = if i_ref != i_u {
                let k_aw = if p.kpv > 0.0 {
                    p.aw_gain / p.kpv
                } else {
                    p.aw_gain
                };
                // The equivalent series impedance the saturation adds (M44).
                if i_mag > 0.0 {
                    out.z_vi = (self.sys.e_ref() - v_o) / i_o;
                }
                ev - (i_u - i_ref) * k_aw
            } else {
                ev
            };
            // Current PI with decoupling and optional voltage feed-forward (M23).
            let ei = i_ref - i_f;
            d.gamma = ei;
            let v_c_ref = ei * p.kpc + s.gamma * p.kic + J * w * p.lf_pu * i_f + v_o * p.kffv;
            // Bridge (M24): ideal averaged, or a first-order delay.
            let v_c = if p.bridge_delay_s > 0.0 {
                d.v_c = (v_c_ref * rot - s.v_c) / p.bridge_delay_s;
                s.v_c
            } else {
                v_c_ref * rot
            };
            // LC filter in the global frame (M25); a bolted PCC fault holds v_o at 0 (above).
            d.i_f = (v_c - s.v_o - Complex64::new(p.rf_pu, p.lf_pu) * s.i_f) * (wn / p.lf_pu);
        }
        (d, out)
    }

    /// Steady state with the controls at rest for the quasi-static operating point at δ0 (the
    /// capacitor draws `j c_f v_o` from the filter current but, at the PCC voltage the loops
    /// hold, does not change the network current: M30).
    pub fn initial_state(&self, delta0: f64, x_pi0: f64) -> EmtState {
        let c0 = self.sys.initial_conditions();
        let (q, _) = self.sys.solve(delta0, &c0, x_pi0);
        let rot = Complex64::from_polar(1.0, delta0);
        let p = &self.p;
        let mut s = EmtState {
            swing: SwingState {
                delta: delta0,
                dw: 0.0,
                p_meas: q.p(),
            },
            x_pi: x_pi0,
            ..EmtState::default()
        };
        s.i_a = q.i * rot;
        s.i_b = s.i_a;
        if let Source::Gfm { .. } = self.sys.source {
            let v_o = q.v_pcc;
            let i_f = q.i + J * p.cf_pu * v_o;
            let v_c = v_o + Complex64::new(p.rf_pu, p.lf_pu) * i_f;
            s.v_o = v_o * rot;
            s.i_f = i_f * rot;
            s.v_c = v_c * rot;
            s.xi = (i_f - J * p.cf_pu * v_o - q.i * p.kffi) / p.kiv;
            s.gamma = (v_c - J * p.lf_pu * i_f - v_o * p.kffv) / p.kic;
        }
        s
    }

    /// Consistent switching when a fault is applied: a bolted fault at the PCC discharges
    /// the filter capacitor at once (v_o = 0).
    pub fn on_fault_applied(&self, s: &mut EmtState, f: &Fault) {
        if matches!(f.site, FaultSite::Pcc)
            && f.r_f_pu == 0.0
            && matches!(self.sys.source, Source::Gfm { .. })
        {
            s.v_o = Complex64::new(0.0, 0.0);
        }
    }

    /// Consistent switching when a fault is cleared: for a line fault the two branch currents
    /// merge into one with the flux linkage `x_a i_a + x_b i_b` conserved (M29).
    pub fn on_fault_cleared(&self, s: &mut EmtState, f: &Fault) {
        if let FaultSite::Line { m } = f.site {
            let (za, zb) = self.branches(m);
            let i = (s.i_a * za.im + s.i_b * zb.im) / (za.im + zb.im);
            s.i_a = i;
            s.i_b = i;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn initial_state_is_an_equilibrium() {
        for kind in crate::LimiterKind::NAMES {
            for src in ["gfm", "sg"] {
                let text = format!(
                    "limiter.kind = '{kind}'\nsource.kind = '{src}'\ncontrols.p0_pu = 0.7\n"
                );
                let r =
                    gfmswing_params::Resolved::from_toml(&crate::system::schema(), "t.toml", &text)
                        .unwrap();
                let sys = System::from_resolved(&r).unwrap();
                let m = EmtModel {
                    sys,
                    p: EmtParams::default(),
                };
                let c = sys.initial_conditions();
                let (d0, x0) = sys.equilibrium(&c).unwrap();
                let s = m.initial_state(d0, x0);
                let net = EmtNet {
                    v_grid: Complex64::new(1.0, 0.0),
                    p0_pu: 0.7,
                    fault: None,
                };
                let (d, out) = m.rates(&s, &net);
                let worst = d.to_array().iter().fold(0.0_f64, |a, v| a.max(v.abs()));
                assert!(worst < 1e-9, "{kind}/{src}: largest derivative {worst}");
                assert!((out.p - 0.7).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn darco_bandwidths() {
        let (wc, wv) = EmtParams::default().bandwidths(2.0 * std::f64::consts::PI * 50.0);
        assert!(
            (wc - 1.27 * 314.159_265 / 0.08).abs() < 1e-3
                && (wv - 0.59 * 314.159_265 / 0.074).abs() < 1e-3
        );
    }
}
