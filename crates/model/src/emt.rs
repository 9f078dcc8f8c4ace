//! Dynamic (EMT, averaged) model: positive-sequence dq equations in a frame rotating at ω_n
//! (docs/equations.md §9). Pure equations: state → derivatives; `sim` steps them.
//!
//! Network states are in the *global* frame (rotating at ω_n, grid source at θ_g); the GFM's
//! controls work in its own frame, rotated by θ = δ + θ_g. Per unit with time in seconds:
//! an inductance of reactance x obeys `(x/ω_n) di/dt = v − (r + jx) i`.

use gfmswing_params::Kind;
use num_complex::Complex64;

use crate::apcl::SwingState;
use crate::blocks::pi_clamped;
use crate::events::{Fault, FaultSite};
use crate::limiter::{mag, polar, CurrentLimiter};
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

gfmswing_params::declare! {
    EmtParams in "emt" {
        lf_pu: Kind::positive(10.0), "pu", "filter inductance (reactance at f_n); D'Arco et al. 2015";
        rf_pu: Kind::float(0.0, 10.0), "pu", "filter resistance";
        cf_pu: Kind::positive(10.0), "pu", "filter capacitance (susceptance at f_n)";
        kpv: Kind::float(0.0, 1e3), "pu/pu", "voltage PI proportional gain";
        kiv: Kind::float(0.0, 1e6), "pu/(pu·s)", "voltage PI integral gain";
        kpc: Kind::float(0.0, 1e3), "pu/pu", "current PI proportional gain";
        kic: Kind::float(0.0, 1e6), "pu/(pu·s)", "current PI integral gain";
        kffi: Kind::float(0.0, 1.0), "-", "output-current feed-forward into the current reference (0 in the published set)";
        kffv: Kind::float(0.0, 1.0), "-", "PCC-voltage feed-forward into the bridge reference (0 in the published set)";
        bridge_delay_s: Kind::float(0.0, 0.01), "s", "first-order PWM/computation delay of the averaged bridge (0: none)";
        dynamic_vi: Kind::Bool, "-", "realise X_VI as a virtual inductance (true) or quasi-statically as in eq. 3–6 (false; unstable for large X_VI, see docs/equations.md M21)";
        aw_gain: Kind::float(0.0, 1e3), "-", "back-calculation anti-windup gain of the voltage PI while the current reference is saturated (docs/equations.md M45; 1: tracking time constant = the PI's own)";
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
    #[inline]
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
    #[inline]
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
        self.prepare(net).rates(s)
    }

    /// The model under fixed conditions, with what does not depend on the state computed
    /// once (an engine evaluates [`EmtPrepared::rates`] four times a step); the same
    /// numbers as [`EmtModel::rates`], bit for bit.
    pub fn prepare(&self, net: &EmtNet) -> EmtPrepared {
        let wn = self.omega_n();
        let z_out = self.sys.source_impedance() + self.sys.network.z_tr;
        let z = self.sys.network.z_sigma() + self.sys.source_impedance();
        let line = match net.fault {
            Some(Fault {
                site: FaultSite::Line { m },
                ..
            }) => {
                let (za, zb) = self.branches(m);
                Some((za, zb, wn / za.im, wn / zb.im))
            }
            _ => None,
        };
        let p = &self.p;
        // The limiter's state-independent terms: k_VI's denominator (eq. 7) for the adaptive
        // VI, the constant ΔV of the variable VI and the hybrid's VI.
        let vi = match self.sys.source {
            Source::Gfm { limiter, .. } => match limiter {
                CurrentLimiter::AdaptiveVi {
                    i_th, i_max, alpha, ..
                } => crate::limiter::k_vi_denominator(i_max, i_th, alpha),
                CurrentLimiter::VariableVi { .. } | CurrentLimiter::Hybrid { .. } => {
                    limiter.delta_v(0.0, 0.0)
                }
                _ => 0.0,
            },
            Source::Sg(_) => 0.0,
        };
        EmtPrepared {
            m: *self,
            net: *net,
            gfm: matches!(self.sys.source, Source::Gfm { .. }),
            e_ref: self.sys.e_ref(),
            vi,
            sat: match self.sys.source {
                Source::Gfm { limiter, .. } => limiter.saturation(),
                Source::Sg(_) => None,
            },
            theta_g: net.v_grid.arg(),
            wn,
            z_out,
            z,
            k_z: wn / z.im,
            k_out: z_out.im / wn,
            line,
            k_cf: wn / p.cf_pu,
            k_lf: wn / p.lf_pu,
            k_aw: if p.kpv > 0.0 {
                p.aw_gain / p.kpv
            } else {
                p.aw_gain
            },
        }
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

/// [`EmtModel`] under fixed conditions ([`EmtModel::prepare`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EmtPrepared {
    m: EmtModel,
    net: EmtNet,
    /// The source is the GFM inverter.
    gfm: bool,
    /// `E_ref` (or the SG's E′) as a phasor.
    e_ref: Complex64,
    /// The adaptive VI's `(I_max − I_th) I_max √(1+α²)` (eq. 7), or the variable VI's
    /// (and the hybrid's) constant ΔV.
    vi: f64,
    /// The saturation of the current reference, if any.
    sat: Option<(crate::limiter::SatShape, f64)>,
    /// `arg(v_grid)`.
    theta_g: f64,
    wn: f64,
    /// Source EMF to bus B.
    z_out: Complex64,
    /// The healthy network's series impedance, and `ω_n / x` of it.
    z: Complex64,
    k_z: f64,
    /// `x_out / ω_n`.
    k_out: f64,
    /// A line fault's branches `(Z_a, Z_b, ω_n/x_a, ω_n/x_b)`.
    line: Option<(Complex64, Complex64, f64, f64)>,
    k_cf: f64,
    k_lf: f64,
    k_aw: f64,
}

impl EmtPrepared {
    /// [`EmtModel::rates`] under the prepared conditions.
    pub fn rates(&self, s: &EmtState) -> (EmtState, EmtOutputs) {
        self.eval::<true>(s)
    }

    /// The derivatives alone (an integrator's stages): [`EmtPrepared::rates`]' first part,
    /// bit for bit, without the outputs only a recorder reads.
    #[inline]
    pub fn derivatives(&self, s: &EmtState) -> EmtState {
        self.eval::<false>(s).0
    }

    /// The derivatives, and with `OUT` every output (without it, those the derivatives
    /// need: `p`, `z_vi`, `dv`).
    #[inline]
    fn eval<const OUT: bool>(&self, s: &EmtState) -> (EmtState, EmtOutputs) {
        let (m, net, wn) = (&self.m, &self.net, self.wn);
        let theta = s.swing.delta + self.theta_g;
        let rot = polar(1.0, theta); // GFM frame → global (libm's sincos: below 1 ulp, faster than glibc's)
        let mut d = EmtState::default();
        let mut out = EmtOutputs::default();
        let z_out = self.z_out;

        // Source terminal voltage (global frame): E′e^{jθ} for the SG, the PCC state for the GFM.
        let v_src = if self.gfm { s.v_o } else { rot * self.e_ref };

        // Network (M26–M28). `i_a` is the current leaving the source terminal towards the
        // grid through bus B; during a line fault `i_b` is the current beyond the fault.
        let mut i_node_fault = Complex64::new(0.0, 0.0); // current into a PCC fault
        match net.fault {
            None
            | Some(Fault {
                site: FaultSite::Pcc,
                ..
            }) => {
                let z = self.z;
                d.i_a = (v_src - net.v_grid - z * s.i_a) * self.k_z;
                d.i_b = d.i_a;
                if OUT {
                    out.v_b = v_src - z_out * s.i_a - d.i_a * self.k_out;
                    out.i_b = s.i_a;
                }
                if let Some(Fault { r_f_pu, .. }) = net.fault {
                    if r_f_pu > 0.0 {
                        i_node_fault = s.v_o / r_f_pu;
                    }
                }
            }
            Some(Fault {
                site: FaultSite::Line { .. },
                r_f_pu,
            }) => {
                let (za, zb, k_a, k_b) = self.line.expect("prepared for the line fault");
                let v_f = (s.i_a - s.i_b) * r_f_pu;
                d.i_a = (v_src - v_f - za * s.i_a) * k_a;
                d.i_b = (v_f - net.v_grid - zb * s.i_b) * k_b;
                if OUT {
                    out.v_b = v_src - z_out * s.i_a - d.i_a * self.k_out;
                    out.i_b = s.i_a;
                }
            }
        }
        out.p = (v_src * s.i_a.conj()).re;

        // Swing (eq. 25–26 / M9).
        let r = match m.sys.source {
            Source::Gfm { apcl, .. } => apcl.rates(&s.swing, out.p, net.p0_pu, wn, 0.0),
            Source::Sg(sg) => sg.rates(&s.swing, out.p, net.p0_pu, wn, 0.0),
        };
        d.swing = SwingState {
            delta: r.delta,
            dw: r.dw,
            p_meas: r.p_meas,
        };
        if OUT {
            out.i_src = s.i_a;
        }

        if let Source::Gfm { limiter, .. } = m.sys.source {
            let p = &m.p;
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
            if OUT {
                out.i_src = i_out;
            }
            let (i_o, v_o, i_f) = (i_out * back, s.v_o * back, s.i_f * back);
            // Virtual impedance from the measured output current (eq. 1–6, M6).
            let i_mag = mag(i_o);
            // The capacitor voltage's rate depends on states only; it gives a PCC fault's
            // current rate for the dynamic VI below.
            d.v_o = if bolted_pcc {
                Complex64::new(0.0, 0.0)
            } else {
                (s.i_f - s.i_a - i_node_fault - J * p.cf_pu * s.v_o) * self.k_cf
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
                } => (crate::vi_impedance(k_vi, alpha, i_mag, i_th), self.vi, 0.0),
                CurrentLimiter::AdaptiveVi {
                    i_th,
                    i_max,
                    alpha,
                    pi,
                } => {
                    let (dv, dx) = pi_clamped(s.x_pi, i_mag - i_max, pi.kp, pi.ki, 0.0, pi.dv_max);
                    // k_VI (eq. 7) with its prepared denominator.
                    let k = dv / self.vi;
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
            let v_ref = self.e_ref - v_drop;
            let w = 1.0 + s.swing.dw;
            // Voltage PI with decoupling and optional current feed-forward (M22), its output
            // saturated (M40) with back-calculation anti-windup (M45).
            let ev = v_ref - v_o;
            let i_u = ev * p.kpv + s.xi * p.kiv + J * w * p.cf_pu * v_o + i_o * p.kffi;
            let i_ref = match self.sat {
                Some((shape, lim)) => shape.clip(i_u, lim),
                None => i_u,
            };
            d.xi = if i_ref != i_u {
                let k_aw = self.k_aw;
                // The equivalent series impedance the saturation adds (M44).
                if OUT && i_mag > 0.0 {
                    out.z_vi = (self.e_ref - v_o) / i_o;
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
            d.i_f = (v_c - s.v_o - Complex64::new(p.rf_pu, p.lf_pu) * s.i_f) * self.k_lf;
        }
        (d, out)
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

    // ---- The inner loops as linear systems (replaces a test that recomputed
    // `bandwidths()`'s own formula). The object under test is `EmtModel::rates`: it is
    // linearised numerically, or stepped in time, with the states outside the loop held; the
    // expectations are transfer functions derived by hand from docs/equations.md M22–M25
    // (written out below) and the approximate closed forms of `bandwidths()`.

    const ZERO: Complex64 = Complex64 { re: 0.0, im: 0.0 };

    /// Table I, no limiter (nothing nonlinear acts at the operating point), Case A's
    /// equilibrium: the model, its steady state and the healthy network.
    fn at_rest() -> (EmtModel, EmtState, EmtNet) {
        let r = gfmswing_params::Resolved::from_toml(
            &crate::system::schema(),
            "t.toml",
            "limiter.kind = 'none'\n",
        )
        .unwrap();
        let sys = System::from_resolved(&r).unwrap();
        let m = EmtModel {
            sys,
            p: EmtParams::default(),
        };
        let (d0, x0) = sys.equilibrium(&sys.initial_conditions()).unwrap();
        let net = EmtNet {
            v_grid: Complex64::new(1.0, 0.0),
            p0_pu: sys.apcl.p0_pu,
            fault: None,
        };
        (m, m.initial_state(d0, x0), net)
    }

    /// Indices into `EmtState::to_array`.
    const XI: usize = 4;
    const GAMMA: usize = 6;
    const I_F: usize = 10;
    const V_O: usize = 12;

    /// `rates` restricted to the real states `sub` (all other states held at `s0`), with an
    /// input `u` applied by `apply`; returns the derivatives of `sub`.
    fn sub_rates(
        m: &EmtModel,
        s0: &EmtState,
        net: &EmtNet,
        sub: &[usize],
        apply: &dyn Fn(&mut EmtModel, &mut [f64; N], f64),
        x: &[f64],
        u: f64,
    ) -> Vec<f64> {
        let mut a = s0.to_array();
        for (k, &i) in sub.iter().enumerate() {
            a[i] = x[k];
        }
        let mut mm = *m;
        apply(&mut mm, &mut a, u);
        let d = mm.rates(&EmtState::from_array(&a), net).0.to_array();
        sub.iter().map(|&i| d[i]).collect()
    }

    /// A linearisation `dx/dt = A x + b u`, outputs the d and q parts (GFM frame, rotated by
    /// −θ from the global frame) of the complex state at `out`.
    struct Lin {
        a: Vec<Vec<f64>>,
        b: Vec<f64>,
        c: [Vec<f64>; 2],
    }

    /// Central differences (the rates are linear in these states: exact up to rounding).
    fn linearise(
        m: &EmtModel,
        s0: &EmtState,
        net: &EmtNet,
        sub: &[usize],
        apply: &dyn Fn(&mut EmtModel, &mut [f64; N], f64),
        out: usize,
    ) -> Lin {
        let x0: Vec<f64> = sub.iter().map(|&i| s0.to_array()[i]).collect();
        let f = |x: &[f64], u: f64| sub_rates(m, s0, net, sub, apply, x, u);
        let h = 1e-4;
        let n = sub.len();
        let mut a = vec![vec![0.0; n]; n];
        for j in 0..n {
            let (mut xp, mut xm) = (x0.clone(), x0.clone());
            xp[j] += h;
            xm[j] -= h;
            let (fp, fm) = (f(&xp, 0.0), f(&xm, 0.0));
            for i in 0..n {
                a[i][j] = (fp[i] - fm[i]) / (2.0 * h);
            }
        }
        let (fp, fm) = (f(&x0, h), f(&x0, -h));
        let b = (0..n).map(|i| (fp[i] - fm[i]) / (2.0 * h)).collect();
        let (sn, cs) = s0.swing.delta.sin_cos();
        let k = sub.iter().position(|&i| i == out).unwrap();
        let (mut cd, mut cq) = (vec![0.0; n], vec![0.0; n]);
        // e^{−jθ}(x + jy) = (x cos θ + y sin θ) + j(y cos θ − x sin θ).
        (cd[k], cd[k + 1], cq[k], cq[k + 1]) = (cs, sn, -sn, cs);
        Lin { a, b, c: [cd, cq] }
    }

    impl Lin {
        /// `(G_d(jω), G_q(jω))`: the d and q outputs per unit of the (d-axis) input.
        fn response(&self, w: f64) -> (Complex64, Complex64) {
            let n = self.b.len();
            let mut m: Vec<Vec<Complex64>> = (0..n)
                .map(|i| {
                    (0..n)
                        .map(|j| {
                            let diag = if i == j { Complex64::new(0.0, w) } else { ZERO };
                            diag - self.a[i][j]
                        })
                        .collect()
                })
                .collect();
            let mut x: Vec<Complex64> = self.b.iter().map(|&v| Complex64::new(v, 0.0)).collect();
            // Gaussian elimination with partial pivoting.
            for col in 0..n {
                let p = (col..n)
                    .max_by(|&i, &j| m[i][col].norm().total_cmp(&m[j][col].norm()))
                    .unwrap();
                m.swap(col, p);
                x.swap(col, p);
                let (top, rest) = m.split_at_mut(col + 1);
                let pivot = &top[col];
                for (r, row) in rest.iter_mut().enumerate() {
                    let f = row[col] / pivot[col];
                    for (a, p) in row[col..].iter_mut().zip(&pivot[col..]) {
                        *a -= f * p;
                    }
                    let v = x[col];
                    x[col + 1 + r] -= f * v;
                }
            }
            for r in (0..n).rev() {
                let mut s = x[r];
                for k in r + 1..n {
                    s -= m[r][k] * x[k];
                }
                x[r] = s / m[r][r];
            }
            let dot = |c: &[f64]| c.iter().zip(&x).map(|(c, x)| x * *c).sum::<Complex64>();
            (dot(&self.c[0]), dot(&self.c[1]))
        }
    }

    /// The ω where `|g(ω)|` falls through `level` in `[lo, hi]` (bisection in log ω).
    fn crossing(g: impl Fn(f64) -> f64, level: f64, mut lo: f64, mut hi: f64) -> f64 {
        assert!(g(lo) > level && g(hi) < level);
        while hi / lo > 1.0 + 1e-12 {
            let mid = (lo * hi).sqrt();
            if g(mid) > level {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    }

    /// Current loop, PCC voltage held (a stiff source), d-axis reference stepped through the
    /// voltage integrator (Δi_ref = k_iv Δξ). Hand derivation from M23 and M25 in the GFM
    /// frame at rest (Δω = 0): the decoupling term jω l_f i_f cancels the filter's cross term,
    /// so each axis obeys `(l_f/ω_n) s Δi = (k_pc + k_ic/s)(Δi_ref − Δi) − r_f Δi`:
    /// `H_c(s) = (k_pc s + k_ic)/((l_f/ω_n) s² + (k_pc + r_f) s + k_ic)`, and no q response.
    /// The model's linearisation must equal H_c (to rounding), and its −3 dB bandwidth must
    /// equal `bandwidths()`'s `k_pc ω_n/l_f` to 0.5 %: the approximation drops r_f
    /// (r_f/k_pc = 0.24 %) and the PI zero −k_ic/k_pc = −11.26 rad/s, which all but cancels
    /// the slow pole (−11.26 rad/s too).
    #[test]
    fn current_loop_is_the_hand_derived_first_order_loop() {
        let (m, s0, net) = at_rest();
        let p = m.p;
        let wn = m.sys.omega_n();
        let step_ref = |_: &mut EmtModel, a: &mut [f64; N], u: f64| a[XI] += u / p.kiv;
        let lin = linearise(
            &m,
            &s0,
            &net,
            &[GAMMA, GAMMA + 1, I_F, I_F + 1],
            &step_ref,
            I_F,
        );
        let h_c = |w: f64| {
            let s = Complex64::new(0.0, w);
            (s * p.kpc + p.kic) / (s * s * (p.lf_pu / wn) + s * (p.kpc + p.rf_pu) + p.kic)
        };
        let (mut worst, mut cross) = (0.0_f64, 0.0_f64);
        for w in [1.0, 11.0, 100.0, 1e3, 5e3, 2e4, 1e5] {
            let (gd, gq) = lin.response(w);
            worst = worst.max((gd - h_c(w)).norm() / h_c(w).norm());
            cross = cross.max(gq.norm());
        }
        let bw = crossing(|w| lin.response(w).0.norm(), 0.5_f64.sqrt(), 100.0, 1e5);
        let approx = p.bandwidths(wn).0;
        eprintln!(
            "current loop: |G − H_c|/|H_c| ≤ {worst:.1e}, |G_qd| ≤ {cross:.1e}, −3 dB at \
             {bw:.1} rad/s vs k_pc ω_n/l_f = {approx:.1} ({:+.3} %)",
            100.0 * (bw / approx - 1.0)
        );
        assert!(worst < 1e-8, "model ≠ hand-derived H_c: {worst}");
        assert!(cross < 1e-8, "d → q coupling {cross}: decoupling broken");
        assert!((bw / approx - 1.0).abs() < 5e-3, "{bw} vs {approx}");
    }

    /// The same loop in the time domain: a 0.01 pu d-axis current-reference step, the
    /// model's rates stepped by RK4 (1 µs) with the PCC voltage held. A first-order loop of
    /// bandwidth ω_c reaches 1 − 1/e of the step at t = 1/ω_c; with `bandwidths()`'s ω_c that
    /// holds to 0.5 % (see above). The q axis stays at rest, and the response never
    /// overshoots (H_c's fast pole is real).
    #[test]
    fn current_loop_step_response_rises_with_the_stated_bandwidth() {
        let (m, s0, net) = at_rest();
        let p = m.p;
        let sub = [GAMMA, GAMMA + 1, I_F, I_F + 1];
        let du = 0.01;
        let step_ref = |_: &mut EmtModel, a: &mut [f64; N], u: f64| a[XI] += u / p.kiv;
        let f = |x: &[f64]| sub_rates(&m, &s0, &net, &sub, &step_ref, x, du);
        let back = Complex64::from_polar(1.0, -s0.swing.delta);
        let i_of = |x: &[f64]| Complex64::new(x[2], x[3]) * back;
        let mut x: Vec<f64> = sub.iter().map(|&i| s0.to_array()[i]).collect();
        let i0 = i_of(&x);
        let h = 1e-6;
        let (mut t, mut t63, mut worst_q, mut peak) = (0.0, f64::NAN, 0.0_f64, 0.0_f64);
        let mut prev = 0.0;
        while t < 2e-3 {
            let k1 = f(&x);
            let y = |k: &[f64], s: f64| x.iter().zip(k).map(|(a, b)| a + s * b).collect::<Vec<_>>();
            let k2 = f(&y(&k1, 0.5 * h));
            let k3 = f(&y(&k2, 0.5 * h));
            let k4 = f(&y(&k3, h));
            for i in 0..x.len() {
                x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            t += h;
            let di = (i_of(&x) - i0) / du;
            worst_q = worst_q.max(di.im.abs());
            peak = peak.max(di.re);
            let target = 1.0 - (-1.0_f64).exp();
            if t63.is_nan() && di.re >= target {
                t63 = t - h * (di.re - target) / (di.re - prev);
            }
            prev = di.re;
        }
        let approx = p.bandwidths(m.sys.omega_n()).0;
        eprintln!(
            "current step: t63 = {:.2} µs, 1/(k_pc ω_n/l_f) = {:.2} µs, q ≤ {worst_q:.1e}, \
             peak {peak:.6}",
            t63 * 1e6,
            1e6 / approx
        );
        assert!((t63 * approx - 1.0).abs() < 5e-3, "t63 = {t63}");
        assert!(worst_q < 1e-8, "q response {worst_q}");
        assert!(peak <= 1.0 + 1e-6 && peak > 0.999, "peak {peak}");
    }

    /// Voltage loop (M22) around the current loop, the network current held (i_a as a stiff
    /// current sink), input the set-point E_ref (d axis). Hand derivation, complex phasors in
    /// the GFM frame: `(c_f/ω_n) s Δv = Δi_f − j c_f Δv` (M25),
    /// `Δi_ref = K(s)(Δv_ref − Δv) + j c_f Δv` with `K = k_pv + k_iv/s` (M22), and the
    /// current loop with v_o now free,
    /// `Δi_f = H_c Δi_ref − (s/D_c) Δv` (k_ffv = 0, `D_c` the denominator of H_c), so
    /// `T(s) = H_c K / ((c_f/ω_n) s + j c_f (1 − H_c) + s/D_c + H_c K)`. The complex
    /// transfer T splits into the real d→d and d→q responses
    /// `G_dd(jω) = (T(jω) + conj T(−jω))/2`, `G_qd(jω) = (T(jω) − conj T(−jω))/(2j)`;
    /// the model's linearisation must equal both (to rounding).
    #[test]
    fn voltage_loop_is_the_hand_derived_cascade() {
        let (m, s0, net) = at_rest();
        let p = m.p;
        let wn = m.sys.omega_n();
        let set_point = |mm: &mut EmtModel, _: &mut [f64; N], u: f64| mm.sys.e_ref_pu += u;
        let sub: Vec<usize> = [XI, GAMMA, I_F, V_O]
            .iter()
            .flat_map(|&i| [i, i + 1])
            .collect();
        let lin = linearise(&m, &s0, &net, &sub, &set_point, V_O);
        let j = Complex64::new(0.0, 1.0);
        let t_of = |w: f64| {
            let s = Complex64::new(0.0, w);
            let d_c = s * s * (p.lf_pu / wn) + s * (p.kpc + p.rf_pu) + p.kic;
            let h_c = (s * p.kpc + p.kic) / d_c;
            let k = s.inv() * p.kiv + p.kpv;
            h_c * k / (s * (p.cf_pu / wn) + j * p.cf_pu * (1.0 - h_c) + s / d_c + h_c * k)
        };
        let mut worst = 0.0_f64;
        for w in [1.0, 30.0, 300.0, 1e3, 2.5e3, 5e3, 2e4, 1e5] {
            let (gd, gq) = lin.response(w);
            let (tp, tm) = (t_of(w), t_of(-w).conj());
            let (hd, hq) = ((tp + tm) / 2.0, (tp - tm) / (2.0 * j));
            worst = worst.max((gd - hd).norm().max((gq - hq).norm()));
        }
        let bw = crossing(|w| lin.response(w).0.norm(), 0.5_f64.sqrt(), 10.0, 1e5);
        // Loop gain of the complex loop: T = L/(1 + L).
        let l_of = |w: f64| {
            let t = t_of(w);
            (t / (1.0 - t)).norm()
        };
        let x_over = crossing(l_of, 1.0, 10.0, 1e5);
        eprintln!(
            "voltage loop: model vs hand cascade ≤ {worst:.1e}; −3 dB at {bw:.0} rad/s, loop \
             crossover {x_over:.0} rad/s; bandwidths() states k_pv ω_n/c_f = {:.0} rad/s",
            p.bandwidths(wn).1
        );
        assert!(worst < 1e-8, "model ≠ hand-derived cascade: {worst}");
    }

    /// `bandwidths()` and docs/equations.md M20 call `k_pv ω_n/c_f ≈ 2500 rad/s` the voltage
    /// loop's closed-loop bandwidth. It is not, for this parameter set: with k_ffv = 0 the
    /// current loop loads the PCC with an admittance ≈ 1/k_pc = 0.79 pu over 11–5000 rad/s,
    /// larger than k_pv = 0.59, which the formula neglects. The cascade verified above has its
    /// −3 dB point near 830 rad/s and its loop crossover near 1600 rad/s. This test asserts the
    /// documented claim (within 20 %) and fails today.
    #[test]
    #[ignore = "known defect: the documented voltage-loop bandwidth k_pv ω_n/c_f (M20) is ~3× the model's; see voltage_loop_is_the_hand_derived_cascade"]
    fn voltage_loop_bandwidth_is_kpv_wn_over_cf() {
        let (m, s0, net) = at_rest();
        let set_point = |mm: &mut EmtModel, _: &mut [f64; N], u: f64| mm.sys.e_ref_pu += u;
        let sub: Vec<usize> = [XI, GAMMA, I_F, V_O]
            .iter()
            .flat_map(|&i| [i, i + 1])
            .collect();
        let lin = linearise(&m, &s0, &net, &sub, &set_point, V_O);
        let bw = crossing(|w| lin.response(w).0.norm(), 0.5_f64.sqrt(), 10.0, 1e5);
        let approx = m.p.bandwidths(m.sys.omega_n()).1;
        assert!((bw / approx - 1.0).abs() < 0.2, "−3 dB at {bw} vs {approx}");
    }
}
