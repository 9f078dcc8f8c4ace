//! The multi-machine phasor engine (docs/network.md N16–N23): devices initialised from the
//! power flow, the network's algebraic equations solved with the inverter currents at every
//! stage of the adaptive DOPRI5 integrator (`gfmswing_sim::adaptive`), events between
//! segments, rows from the dense output, and loss of synchronism per device.

use gfmswing_model::apcl::{Apcl, ClassicalSg, SwingState};
use gfmswing_model::limiter::{mag, polar, CurrentLimiter, QsPoint};
use gfmswing_model::network::Thevenin;
use gfmswing_network::{BranchId, DeviceId, Network, Solution};
use gfmswing_sim::adaptive::{integrate, DenseStep, Limits, Stats, Tolerances};
use num_complex::Complex64;

use crate::device::{DeviceKind, Devices, GfmLimiter, LoadModel};
use crate::event::{schedule, schedule_keyed, Action, FaultAt, NetEvent};
use crate::grid::{ActiveFault, Reduced, Site, Static, Tap, Topology};
use crate::observe::{Observer, Snapshot};
use crate::NetSimError;

type C = Complex64;

/// Gauss–Seidel sweeps allowed for the GFMs' currents at one instant (N20).
const MAX_SWEEPS: usize = 200;

/// Sweeps in a row whose change grows before Gauss–Seidel is abandoned for Newton (N20).
const GROWTH_SWEEPS: usize = 4;

/// The accepted LU solution's confirming evaluation: largest change of a current, relative to
/// `1 + max |I|`, for it to be the solution (N20a).
const CONFIRM_TOL: f64 = 1e-12;

/// Newton's method on the coupled limited equations (N20b): iterations, and the residual
/// `max |I − L(I)|` relative to `1 + max |I|` at which it stops.
const NEWTON_ITERATIONS: usize = 50;
const NEWTON_TOL: f64 = 1e-13;

#[derive(Debug, Clone)]
struct Gfm {
    id: DeviceId,
    bus: usize,
    /// `S_own / S_base`.
    k: f64,
    apcl: Apcl,
    limiter: CurrentLimiter,
    /// Coupling impedance, system base.
    z_c: C,
    e_ref: f64,
    p0: f64,
    /// Offset of `[δ, Δω, P_m, x_PI]` in the state.
    s: usize,
}

#[derive(Debug, Clone)]
struct Sg {
    id: DeviceId,
    bus: usize,
    k: f64,
    /// `r_a + jX′d`, system base.
    z: C,
    /// H, D, P_m on the machine base.
    sg: ClassicalSg,
    e: f64,
    /// Offset of `[δ, Δω]`.
    s: usize,
}

#[derive(Debug, Clone)]
struct Inf {
    id: DeviceId,
    bus: usize,
    z: C,
    emf: C,
}

/// The current and constant-power parts of a ZIP load (N19a); its impedance part is in the
/// topology's load admittances.
#[derive(Debug, Clone)]
struct ZipLoad {
    id: DeviceId,
    bus: usize,
    /// Power of the current part at 1 pu, system base.
    s_i: C,
    /// Power of the constant-power part.
    s_p: C,
    v_b: f64,
}

impl ZipLoad {
    /// The current the load's current and power parts draw at `v` (N19a).
    fn drawn(&self, v: C) -> C {
        let u = v.norm();
        if u >= self.v_b {
            ((self.s_i * u + self.s_p) / v).conj()
        } else {
            ((self.s_i * self.v_b + self.s_p) / (self.v_b * self.v_b)).conj() * v
        }
    }

    /// The current injected at its port (minus what it draws) when the rest of the network
    /// gives the port `w` through `z` (`V = w + z·I`): Newton on `V` from `v_guess`, the 2×2
    /// Jacobian by differences. `None`: no solution found (a load beyond the network's
    /// transfer limit).
    fn injection(&self, w: C, z: C, v_guess: C) -> Option<C> {
        let f = |v: C| v - w + z * self.drawn(v);
        let mut v = if v_guess.norm() > 0.0 { v_guess } else { w };
        for _ in 0..30 {
            let r = f(v);
            let h = 1e-7 * v.norm().max(1.0);
            let dr = (f(v + C::new(h, 0.0)) - r) / h;
            let di = (f(v + C::new(0.0, h)) - r) / h;
            let det = dr.re * di.im - di.re * dr.im;
            if det == 0.0 || !det.is_finite() {
                return None;
            }
            let dv = C::new(
                (di.im * r.re - di.re * r.im) / det,
                (dr.re * r.im - dr.im * r.re) / det,
            );
            v -= dv;
            if !(v.re.is_finite() && v.im.is_finite()) {
                return None;
            }
            if dv.norm() <= 1e-15 * (1.0 + v.norm()) {
                return Some(-self.drawn(v));
            }
        }
        (f(v).norm() <= 1e-12 * (1.0 + v.norm())).then(|| -self.drawn(v))
    }
}

/// A network with its devices, initialised from a power flow: ready to run.
#[derive(Debug, Clone)]
pub struct Plant {
    st: Static,
    gfm: Vec<Gfm>,
    sg: Vec<Sg>,
    inf: Vec<Inf>,
    zip: Vec<ZipLoad>,
    topo0: Topology,
    x0: Vec<f64>,
    bounds: Vec<(f64, f64)>,
    omega_n: f64,
    load_ids: Vec<DeviceId>,
    branch_ids: Vec<BranchId>,
    branch_buses: Vec<[usize; 2]>,
}

/// What changes during a run besides the state: the topology and the devices' inputs.
#[derive(Debug, Clone)]
struct Inputs {
    topo: Topology,
    /// Per device in tap order (GFMs, SGs, infinite buses).
    on: Vec<bool>,
    p0: Vec<f64>,
    emf: Vec<C>,
    /// Accumulated EMF angle of each infinite bus (unwrapped).
    emf_angle: Vec<f64>,
    fault_keys: Vec<usize>,
}

/// The network solution at one instant (N20).
#[derive(Debug, Clone)]
struct Op {
    /// GFM currents, system base, network frame, then the ZIP loads' injections.
    ig: Vec<C>,
    /// GFM operating points, own base, source frame.
    qs: Vec<QsPoint>,
    /// Injections at the ports (Norton currents of sources and the GFMs' currents).
    i_port: Vec<C>,
    v_port: Vec<C>,
}

/// Rows of a network run: every device and bus at each instant.
#[derive(Debug, Clone, Default)]
pub struct NetTrace {
    pub t: Vec<f64>,
    pub devices: Vec<(DeviceId, DeviceKind)>,
    /// Row-major `rows × devices`: internal-voltage angle (rad, nominal-frequency frame),
    /// speed (pu), P and Q delivered at the device's bus and |I| (pu on the device's own
    /// base).
    pub delta_rad: Vec<f64>,
    pub omega_pu: Vec<f64>,
    pub p_pu: Vec<f64>,
    pub q_pu: Vec<f64>,
    pub i_pu: Vec<f64>,
    pub buses: Vec<u32>,
    /// Row-major `rows × buses`.
    pub v: Vec<C>,
    /// The reference angle of each row (N23: the infinite bus's EMF angle, or the centre of
    /// inertia; NaN when no device is in service), rad.
    pub reference_rad: Vec<f64>,
    /// Whether each device is in service, row-major `rows × devices`.
    pub in_service: Vec<bool>,
}

/// Loss of synchronism per device (N23).
#[derive(Debug, Clone, PartialEq)]
pub struct Stability {
    /// `"infinite bus BUS:ID"` or `"centre of inertia"`.
    pub reference: String,
    /// First time each device's angle relative to the reference passed ±180°.
    pub lost_at_s: Vec<Option<f64>>,
    /// Largest |δ − δ_ref| of each device, degrees.
    pub max_angle_deg: Vec<f64>,
}

/// A finished run.
#[derive(Debug, Clone)]
pub struct NetRun {
    pub trace: NetTrace,
    pub stability: Stability,
    pub stats: Stats,
}

/// Settings of [`Plant::run`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunOptions {
    pub t_end_s: f64,
    pub tol: Tolerances,
    /// Row interval of the trace.
    pub rows_s: f64,
    /// First step tried.
    pub h_first_s: f64,
}

impl RunOptions {
    /// `t_end_s` with rows every `rows_s` at a network scenario's default tolerances: rtol
    /// 1e-8, atol 1e-10, steps up to 1 s (16 ms while a state is held), first step 1 ms.
    pub fn new(t_end_s: f64, rows_s: f64) -> RunOptions {
        RunOptions {
            t_end_s,
            tol: Tolerances {
                rtol: 1e-8,
                atol: 1e-10,
                h_max: 1.0,
                h_held_max: 0.016,
            },
            rows_s,
            h_first_s: 0.001,
        }
    }
}

fn cis(a: f64) -> C {
    polar(1.0, a)
}

impl Plant {
    /// Initialise `devices` on `net` from its power flow `pf` (N17): every in-service
    /// generator at an energised bus needs exactly one device; loads become constant
    /// admittances at their power-flow voltage (N19).
    pub fn new(
        net: &Network,
        pf: &Solution,
        devices: &Devices,
        f_nominal_hz: f64,
    ) -> Result<Plant, NetSimError> {
        Self::with_loads(net, pf, devices, f_nominal_hz, LoadModel::ConstantImpedance)
    }

    /// [`Plant::new`] with the loads as `loads` says (N19, N19a).
    pub fn with_loads(
        net: &Network,
        pf: &Solution,
        devices: &Devices,
        f_nominal_hz: f64,
        loads: LoadModel,
    ) -> Result<Plant, NetSimError> {
        let st = Static::new(net);
        let dev_err = |id: &DeviceId, m: String| NetSimError::Device(format!("device {id}: {m}"));
        // Match devices to generators.
        let ids = devices.ids();
        for (n, (id, _)) in ids.iter().enumerate() {
            if ids[..n].iter().any(|(o, _)| o == id) {
                return Err(dev_err(id, "has two dynamic models".into()));
            }
            match net.generator(id) {
                None => {
                    return Err(dev_err(
                        id,
                        "there is no generator with this BUS:ID in the network".into(),
                    ))
                }
                Some(g) if !g.in_service => {
                    return Err(dev_err(id, "its generator is out of service".into()))
                }
                Some(_) => {}
            }
        }
        for (gi, g) in net.generators.iter().enumerate() {
            let b = st.bus_of[&g.id.bus];
            if g.in_service && pf.energised[b] && !ids.iter().any(|(id, _)| *id == g.id) {
                return Err(NetSimError::Device(format!(
                    "generator {} (P = {:.4} pu) has no dynamic model: give it a GENCLS record, \
                     a [[network.gfm]] or [[network.sg]] entry, or set network.default_machine",
                    g.id, pf.gen_p_pu[gi]
                )));
            }
        }
        let bus_of = st.bus_of.clone();
        let gen_of = |id: &DeviceId| {
            let gi = net
                .generators
                .iter()
                .position(|g| &g.id == id)
                .expect("matched above");
            let b = bus_of[&id.bus];
            let v = pf.voltage(b);
            let s = C::new(pf.gen_p_pu[gi], pf.gen_q_pu[gi]);
            (b, v, (s / v).conj())
        };
        let omega_n = 2.0 * std::f64::consts::PI * f_nominal_hz;
        let sbase = net.sbase_mva;
        let mut x0 = Vec::new();
        let mut bounds = Vec::new();
        let free = (f64::NEG_INFINITY, f64::INFINITY);
        let mut gfm = Vec::new();
        for d in &devices.gfm {
            if !(d.mbase_mva.is_finite() && d.mbase_mva > 0.0) {
                return Err(dev_err(
                    &d.id,
                    format!("MVA base {} must be > 0", d.mbase_mva),
                ));
            }
            let (bus, v, i) = gen_of(&d.id);
            let k = d.mbase_mva / sbase;
            let z_c = d.z_c_pu / k;
            let e = v + z_c * i;
            let s = x0.len();
            let p0 = (e * i.conj()).re / k;
            x0.extend([e.arg(), 0.0, p0, 0.0]);
            bounds.extend([free, (-d.apcl.dw_max_pu, d.apcl.dw_max_pu), free, free]);
            gfm.push(Gfm {
                id: d.id.clone(),
                bus,
                k,
                apcl: d.apcl,
                limiter: CurrentLimiter::None,
                z_c,
                e_ref: e.norm(),
                p0,
                s,
            });
        }
        let mut sg = Vec::new();
        for d in &devices.sg {
            if !(d.mbase_mva > 0.0 && d.h_s > 0.0 && d.x_d_prime_pu > 0.0 && d.d_pu >= 0.0) {
                return Err(dev_err(
                    &d.id,
                    format!(
                        "needs MVA base > 0, H > 0, X'd > 0 and D >= 0 (got {} MVA, H = {} s, \
                         X'd = {} pu, D = {} pu)",
                        d.mbase_mva, d.h_s, d.x_d_prime_pu, d.d_pu
                    ),
                ));
            }
            let (bus, v, i) = gen_of(&d.id);
            let k = d.mbase_mva / sbase;
            let z = C::new(d.r_a_pu, d.x_d_prime_pu) / k;
            let e = v + z * i;
            let s = x0.len();
            x0.extend([e.arg(), 0.0]);
            bounds.extend([free, free]);
            sg.push(Sg {
                id: d.id.clone(),
                bus,
                k,
                z,
                sg: ClassicalSg {
                    h_s: d.h_s,
                    d_pu: d.d_pu,
                    pm_pu: (e * i.conj()).re / k,
                    x_d_prime_pu: d.x_d_prime_pu,
                },
                e: e.norm(),
                s,
            });
        }
        let mut inf = Vec::new();
        for d in &devices.infinite {
            let (bus, v, i) = gen_of(&d.id);
            let emf = match d.emf {
                Some((m, a)) => polar(m, a),
                None => v + d.z_pu * i,
            };
            inf.push(Inf {
                id: d.id.clone(),
                bus,
                z: d.z_pu,
                emf,
            });
        }
        let mut load_y = Vec::with_capacity(net.loads.len());
        let mut zip = Vec::new();
        if let LoadModel::Zip(z) = &loads {
            z.check().map_err(NetSimError::Network)?;
        }
        for (l, &b) in net.loads.iter().zip(&st.load_bus) {
            if !l.in_service || !pf.energised[b] {
                load_y.push(C::default());
                continue;
            }
            let vm = pf.vm_pu[b];
            let s_p = C::new(l.p_pu, l.q_pu);
            let s_i = C::new(l.ip_pu, l.iq_pu);
            let s_z = C::new(l.yp_pu, l.yq_pu);
            let total = s_p + s_i * vm + s_z * vm * vm;
            let LoadModel::Zip(z) = &loads else {
                load_y.push(total.conj() / (vm * vm));
                continue;
            };
            // The parts at 1 pu (impedance, current) and constant (power).
            let split = |c: Option<[f64; 3]>, own: [f64; 3], p0: f64| match c {
                Some(c) => [c[0] * p0 / (vm * vm), c[1] * p0 / vm, c[2] * p0],
                None => own,
            };
            let pp = split(z.p, [s_z.re, s_i.re, s_p.re], total.re);
            let qq = split(z.q, [s_z.im, s_i.im, s_p.im], total.im);
            load_y.push(C::new(pp[0], qq[0]).conj());
            let part = ZipLoad {
                id: l.id.clone(),
                bus: b,
                s_i: C::new(pp[1], qq[1]),
                s_p: C::new(pp[2], qq[2]),
                v_b: z.v_break_pu,
            };
            if part.s_i == C::default() && part.s_p == C::default() {
                continue;
            }
            if vm < z.v_break_pu {
                return Err(NetSimError::Network(format!(
                    "load {}: its power-flow voltage {vm:.4} pu is below the ZIP break voltage \
                     {} pu (network.zip.v_break_pu): lower the break voltage",
                    l.id, z.v_break_pu
                )));
            }
            zip.push(part);
        }
        let closed = st
            .branches
            .iter()
            .map(|(f, t, b)| {
                let on = b.in_service && pf.energised[*f] && pf.energised[*t];
                [on, on]
            })
            .collect();
        let st_branch_buses = st.branches.iter().map(|(f, t, _)| [*f, *t]).collect();
        let mut plant = Plant {
            st,
            gfm,
            sg,
            inf,
            zip,
            topo0: Topology {
                closed,
                faults: Vec::new(),
                load_y,
            },
            x0,
            bounds,
            omega_n,
            load_ids: net.loads.iter().map(|l| l.id.clone()).collect(),
            branch_ids: net.branches.iter().map(|b| b.id.clone()).collect(),
            branch_buses: st_branch_buses,
        };
        // The limiters, built with the healthy network seen from each GFM (α_VI = tan φ of
        // that impedance unless given, eq. 8 of the paper with E_ref from the power flow).
        let inputs = plant.inputs0();
        let red = Reduced::build(
            &plant.st,
            &inputs.topo,
            &plant.taps(&inputs),
            &plant.column_taps(),
        )?;
        for (gi, d) in devices.gfm.iter().enumerate() {
            let g = &plant.gfm[gi];
            let p = red.port_of_tap[gi];
            let z_sigma = (g.z_c + red.z(p, p)) * g.k;
            let lim = match &d.limiter {
                GfmLimiter::Settings { kind, settings } => settings.build(*kind, z_sigma, g.e_ref),
                GfmLimiter::Exact(l) => *l,
            };
            if let CurrentLimiter::AdaptiveVi { pi, .. } = lim {
                plant.bounds[g.s + 3] = (0.0, pi.dv_max);
            }
            let (_, _, i) = gen_of(&d.id);
            let i_own = i.norm() / g.k;
            if let Some(act) = lim.activation_current() {
                if i_own >= act {
                    return Err(dev_err(
                        &d.id,
                        format!(
                            "starts with |I| = {i_own:.4} pu on its {} MVA base, at or above its \
                             limiter's activation current {act} pu: the limiter would act in \
                             steady state (lower its dispatch or raise its MVA base)",
                            d.mbase_mva
                        ),
                    ));
                }
            }
            plant.gfm[gi].limiter = lim;
        }
        // The initial point reproduces the power flow (a check of N17); below their
        // limiters the GFMs' coupled equations are solved at once (N20a).
        let lin = GfmLu::factor(&plant, &red, &inputs);
        let op = plant
            .operate(
                &red,
                &inputs,
                &plant.x0,
                &vec![C::default(); plant.gfm.len() + plant.zip.len()],
                lin.as_ref(),
            )
            .map_err(NetSimError::Network)?;
        for (gi, d) in devices.gfm.iter().enumerate() {
            let (_, _, i) = gen_of(&d.id);
            if (op.ig[gi] - i).norm() > 1e-8 * (1.0 + i.norm()) {
                return Err(NetSimError::Network(format!(
                    "the initial network solution does not reproduce the power flow at {} \
                     (|ΔI| = {:.3e} pu)",
                    d.id,
                    (op.ig[gi] - i).norm()
                )));
            }
        }
        // Set-points are what each device delivers in the dynamic network at t = 0 (equal
        // to the power flow's within its tolerance, checked above), so the initial point is
        // an equilibrium of the discretised equations to rounding: no drift.
        let ng = plant.gfm.len();
        for g in 0..ng {
            let p = op.qs[g].p();
            plant.gfm[g].p0 = p;
            let s = plant.gfm[g].s;
            plant.x0[s + 2] = p;
        }
        for j in 0..plant.sg.len() {
            let s = &plant.sg[j];
            let e = polar(s.e, plant.x0[s.s]);
            let i = (e - op.v_port[red.port_of_tap[ng + j]]) / s.z;
            plant.sg[j].sg.pm_pu = (e * i.conj()).re / s.k;
        }
        Ok(plant)
    }

    /// Device ids and kinds, in output order.
    pub fn devices(&self) -> Vec<(DeviceId, DeviceKind)> {
        self.gfm
            .iter()
            .map(|g| (g.id.clone(), DeviceKind::Gfm))
            .chain(self.sg.iter().map(|s| (s.id.clone(), DeviceKind::Sg)))
            .chain(
                self.inf
                    .iter()
                    .map(|s| (s.id.clone(), DeviceKind::Infinite)),
            )
            .collect()
    }

    /// The initial state (N17): per GFM `[δ, Δω, P_m, x_PI]`, per SG `[δ, Δω]`.
    pub fn initial_state(&self) -> &[f64] {
        &self.x0
    }

    fn n_dev(&self) -> usize {
        self.gfm.len() + self.sg.len() + self.inf.len()
    }

    fn inputs0(&self) -> Inputs {
        Inputs {
            topo: self.topo0.clone(),
            on: vec![true; self.n_dev()],
            p0: self.gfm.iter().map(|g| g.p0).collect(),
            emf: self.inf.iter().map(|i| i.emf).collect(),
            emf_angle: self.inf.iter().map(|i| i.emf.arg()).collect(),
            fault_keys: Vec::new(),
        }
    }

    /// The taps whose ports need a column of `Z_PP`: the GFMs' (the first ones) and the ZIP
    /// loads' (the last ones).
    fn column_taps(&self) -> Vec<usize> {
        let first_zip = self.n_dev();
        (0..self.gfm.len())
            .chain(first_zip..first_zip + self.zip.len())
            .collect()
    }

    /// The devices' connections (tap order: GFMs, SGs, infinite buses), then the ZIP loads'.
    fn taps(&self, inp: &Inputs) -> Vec<Tap> {
        let ng = self.gfm.len();
        let ns = self.sg.len();
        let mut t: Vec<Tap> = self
            .gfm
            .iter()
            .map(|g| Tap {
                bus: g.bus,
                y: C::default(),
                held: None,
            })
            .collect();
        for (j, s) in self.sg.iter().enumerate() {
            t.push(Tap {
                bus: s.bus,
                y: if inp.on[ng + j] {
                    1.0 / s.z
                } else {
                    C::default()
                },
                held: None,
            });
        }
        for (j, b) in self.inf.iter().enumerate() {
            let on = inp.on[ng + ns + j];
            let held = b.z == C::default();
            t.push(Tap {
                bus: b.bus,
                y: if on && !held { 1.0 / b.z } else { C::default() },
                held: (on && held).then_some(inp.emf[j]),
            });
        }
        t.extend(self.zip.iter().map(|l| Tap {
            bus: l.bus,
            y: C::default(),
            held: None,
        }));
        t
    }

    /// The network solution at state `x` (N20): sources' Norton currents, then the GFMs'
    /// currents from their limiters by block Gauss–Seidel, warm-started at `warm`.
    fn operate(
        &self,
        red: &Reduced,
        inp: &Inputs,
        x: &[f64],
        warm: &[C],
        lin: Option<&GfmLu>,
    ) -> Result<Op, String> {
        self.operate_with(red, inp, x, warm, lin, true)
    }

    /// [`Plant::operate`], with Newton's fallback (N20b) or without it (`newton = false`:
    /// Gauss–Seidel's failure is the error, as in the tests that show where it fails).
    fn operate_with(
        &self,
        red: &Reduced,
        inp: &Inputs,
        x: &[f64],
        warm: &[C],
        lin: Option<&GfmLu>,
        newton: bool,
    ) -> Result<Op, String> {
        let m = red.ports.len();
        let ng = self.gfm.len();
        let ns = self.sg.len();
        let mut inj = vec![C::default(); m];
        for (j, s) in self.sg.iter().enumerate() {
            if inp.on[ng + j] {
                inj[red.port_of_tap[ng + j]] += polar(s.e, x[s.s]) / s.z;
            }
        }
        for (j, b) in self.inf.iter().enumerate() {
            if inp.on[ng + ns + j] && b.z != C::default() {
                inj[red.port_of_tap[ng + ns + j]] += inp.emf[j] / b.z;
            }
        }
        let base = red.port_voltages(&inj);
        let mut ig: Vec<C> = warm.to_vec();
        let mut qs = vec![
            QsPoint {
                i: C::default(),
                z_vi: C::default(),
                v_pcc: C::default(),
            };
            ng
        ];
        // The units solved by Gauss–Seidel: GFMs in service (their index in `ig`, their
        // port), then the ZIP loads at live ports.
        let first_zip = self.n_dev();
        let mut active: Vec<(usize, usize)> = (0..ng)
            .filter(|g| inp.on[*g])
            .map(|g| (g, red.port_of_tap[g]))
            .collect();
        active.extend(
            (0..self.zip.len())
                .map(|k| (ng + k, red.port_of_tap[first_zip + k]))
                .filter(|&(_, p)| !red.port_held[p]),
        );
        for (u, i) in ig.iter_mut().enumerate() {
            if !active.iter().any(|a| a.0 == u) {
                *i = C::default();
            }
        }
        // The GFMs' coupled unlimited equations solved at once (N20a): when every GFM's
        // unlimited current is below where its limiter acts, that is the solution; without
        // ZIP loads one evaluation of every limiter map confirms it (no sweeps: with strong
        // coupling the sweeps' iteration diverges and would amplify the rounding), with them
        // the sweeps below start from it; otherwise they start from the warm start.
        let mut lu_accepted = false;
        if let Some(lu) = lin {
            let mut b: Vec<C> = lu
                .gfm
                .iter()
                .map(|&g| {
                    let p = red.port_of_tap[g];
                    let mut v = base[p];
                    for &(h, ph) in &active {
                        if h >= ng {
                            v += red.z(p, ph) * ig[h];
                        }
                    }
                    polar(self.gfm[g].e_ref, x[self.gfm[g].s]) - v
                })
                .collect();
            lu.solve(&mut b);
            let below = lu.gfm.iter().zip(&b).all(|(&g, i)| {
                let d = &self.gfm[g];
                d.limiter
                    .thresholds()
                    .is_none_or(|(act, _)| i.norm() < act * d.k * (1.0 - 1e-9))
            });
            if below {
                for (&g, i) in lu.gfm.iter().zip(b) {
                    ig[g] = i;
                }
                lu_accepted = true;
            }
        }
        let start = ig.clone();
        let mut solved = false;
        if lu_accepted && active.iter().all(|a| a.0 < ng) {
            // The confirming evaluation (Jacobi: every map at the LU's currents).
            let mut new_ig = ig.clone();
            let (mut worst, mut size) = (0.0_f64, 0.0_f64);
            for &(g, p) in &active {
                let v = self.thevenin_v(red, &base, &active, &ig, g, p);
                let (new, q) = self.unit_current(red, x, g, p, v, ig[g])?;
                worst = worst.max((new - ig[g]).norm());
                size = size.max(new.norm());
                new_ig[g] = new;
                if let Some(q) = q {
                    qs[g] = q;
                }
            }
            if worst <= CONFIRM_TOL * (1.0 + size) {
                ig = new_ig;
                solved = true;
            }
        }
        // Block Gauss–Seidel, the fast path; abandoned for Newton's method when it does not
        // converge or its change grows for `GROWTH_SWEEPS` sweeps in a row.
        let mut gs_failure: Option<String> = None;
        let mut last = f64::INFINITY;
        let mut grew = 0;
        let mut sweeps = 0;
        let mut worst = 0.0_f64;
        while !solved && sweeps < MAX_SWEEPS {
            sweeps += 1;
            worst = 0.0;
            let mut size = 0.0_f64;
            for &(g, p) in &active {
                let v = self.thevenin_v(red, &base, &active, &ig, g, p);
                let (new, q) = match self.unit_current(red, x, g, p, v, ig[g]) {
                    Ok(r) => r,
                    Err(e) => {
                        gs_failure = Some(e);
                        break;
                    }
                };
                worst = worst.max((new - ig[g]).norm());
                size = size.max(new.norm());
                ig[g] = new;
                if let Some(q) = q {
                    qs[g] = q;
                }
            }
            if gs_failure.is_some() || !worst.is_finite() {
                break;
            }
            if active.len() <= 1 || worst <= 1e-14 * (1.0 + size) {
                solved = true;
                break;
            }
            grew = if worst > last { grew + 1 } else { 0 };
            last = worst;
            if grew >= GROWTH_SWEEPS {
                break;
            }
        }
        if !solved && !newton {
            return Err(gs_failure.unwrap_or_else(|| {
                format!(
                    "the GFMs' currents (and the ZIP loads') did not converge: Gauss–Seidel \
                     stopped after {sweeps} sweeps (last change {worst:.3e} pu)"
                )
            }));
        }
        if !solved {
            // Newton from the start of the sweeps; where a kink of a limiter stops it, from
            // where the sweeps ended and from no current at all (when every coupled unit is
            // a GFM under a VI, the maps are continuous and bounded, so a solution exists
            // and a kink only stalls the descent from one side of it; the priority
            // saturations' maps choose among several consistent operating points and can
            // jump, unlimited GFMs and ZIP loads are not bounded: there a solution need not
            // exist). A restart may find another solution than the one the trajectory
            // followed; it is still a solution (residual within Newton's tolerance).
            let zero = vec![C::default(); ig.len()];
            let mut tried = self.newton(red, x, &base, &active, &start);
            for from in [&ig, &zero] {
                if tried.is_ok() {
                    break;
                }
                if let Ok(r) = self.newton(red, x, &base, &active, from) {
                    tried = Ok(r);
                }
            }
            let (i_new, q_new) = tried.map_err(|why| match &gs_failure {
                Some(e) => e.clone(),
                None => format!(
                    "the GFMs' currents (and the ZIP loads') did not converge: Gauss–Seidel \
                         stopped after {sweeps} sweeps (last change {worst:.3e} pu) and Newton's \
                         method failed ({why}): GFMs coupled more strongly through the network \
                         than through their own impedance (give them a coupling impedance z_c), \
                         or loads heavier than the network can carry"
                ),
            })?;
            ig = i_new;
            for (g, q) in q_new.into_iter().enumerate() {
                if let Some(q) = q {
                    qs[g] = q;
                }
            }
        }
        let mut i_port = inj;
        for &(g, pg) in &active {
            i_port[pg] += ig[g];
        }
        let mut v_port = base;
        for &(g, pg) in &active {
            for (i, v) in v_port.iter_mut().enumerate() {
                *v += red.z(i, pg) * ig[g];
            }
        }
        Ok(Op {
            ig,
            qs,
            i_port,
            v_port,
        })
    }

    /// The voltage unit `g` (at port `p`) sees from the rest of the network: the port
    /// voltage without the units plus every other unit's current through `Z_PP` (N20).
    #[inline]
    fn thevenin_v(
        &self,
        red: &Reduced,
        base: &[C],
        active: &[(usize, usize)],
        ig: &[C],
        g: usize,
        p: usize,
    ) -> C {
        let mut v = base[p];
        for &(h, ph) in active {
            if h != g {
                v += red.z(p, ph) * ig[h];
            }
        }
        v
    }

    /// Unit `g`'s current (system base, network frame) when the rest of the network gives
    /// its port `p` the voltage `v` behind `Z_pp`: a GFM's limiter map (and its operating
    /// point), or a ZIP load's injection warm-started at its current `cur` (N19a, N20).
    fn unit_current(
        &self,
        red: &Reduced,
        x: &[f64],
        g: usize,
        p: usize,
        v: C,
        cur: C,
    ) -> Result<(C, Option<QsPoint>), String> {
        let ng = self.gfm.len();
        if g >= ng {
            let l = &self.zip[g - ng];
            let zpp = red.z(p, p);
            let new = l.injection(v, zpp, v + zpp * cur).ok_or_else(|| {
                format!(
                    "load {} cannot draw its ZIP power: no network voltage at bus {} \
                     solves it (the load is beyond what the network can deliver)",
                    l.id, self.st.bus_number[l.bus]
                )
            })?;
            return Ok((new, None));
        }
        let d = &self.gfm[g];
        let rot = cis(-x[d.s]);
        let th = Thevenin {
            v: v * rot,
            z: (d.z_c + red.z(p, p)) * d.k,
        };
        let q = d
            .limiter
            .with_pi_state(C::new(d.e_ref, 0.0), th, x[d.s + 3]);
        Ok((q.i / rot * d.k, Some(q)))
    }

    /// The coupled limited equations `F(I) = I − L(I) = 0` over the `active` units (N20b),
    /// by Newton's method from `start`: `L` maps each unit's Thevenin voltage to its current
    /// (`unit_current`); its 2×2 real derivative with respect to that voltage by central
    /// differences, composed with `Z_PP`, gives the dense Jacobian `1 − ∂L/∂I`; steps are
    /// halved until `‖F‖₂` decreases. Returns the currents `L(I)` at the root and the GFMs'
    /// operating points, or why it failed.
    #[allow(clippy::type_complexity)]
    fn newton(
        &self,
        red: &Reduced,
        x: &[f64],
        base: &[C],
        active: &[(usize, usize)],
        start: &[C],
    ) -> Result<(Vec<C>, Vec<Option<QsPoint>>), String> {
        let n = active.len();
        let ng = self.gfm.len();
        // The maps at `ig`: `L(I)`, the operating points, `‖F‖₂`, `max |F|`, `max |L|`.
        let eval = |ig: &[C]| -> Result<(Vec<C>, Vec<Option<QsPoint>>, f64, f64, f64), String> {
            let mut mapped = ig.to_vec();
            let mut qs = vec![None; ng];
            let (mut f2, mut finf, mut size) = (0.0_f64, 0.0_f64, 0.0_f64);
            for &(g, p) in active {
                let v = self.thevenin_v(red, base, active, ig, g, p);
                let (new, q) = self.unit_current(red, x, g, p, v, ig[g])?;
                if !(new.re.is_finite() && new.im.is_finite()) {
                    return Err("a current is not finite".into());
                }
                let r = (ig[g] - new).norm();
                f2 += r * r;
                finf = finf.max(r);
                size = size.max(new.norm());
                mapped[g] = new;
                if g < ng {
                    qs[g] = q;
                }
            }
            Ok((mapped, qs, f2.sqrt(), finf, size))
        };
        let mut ig = start.to_vec();
        let (mut mapped, mut qs, mut f2, mut finf, mut size) = eval(&ig)?;
        let dim = 2 * n;
        let mut jac = vec![0.0; dim * dim];
        let mut rhs = vec![0.0; dim];
        for _ in 0..NEWTON_ITERATIONS {
            if finf <= NEWTON_TOL * (1.0 + size) {
                return Ok((mapped, qs));
            }
            // dL_a/dV_a (2×2 real) by central differences, then the Jacobian's block row a:
            // 1 on the diagonal, −(dL_a/dV_a)·Z_ah elsewhere.
            jac.iter_mut().for_each(|j| *j = 0.0);
            for (ra, &(g, p)) in active.iter().enumerate() {
                let v = self.thevenin_v(red, base, active, &ig, g, p);
                let h = 1e-6 * v.norm().max(1.0);
                let mut m = [[0.0; 2]; 2];
                for (col, dv) in [C::new(h, 0.0), C::new(0.0, h)].into_iter().enumerate() {
                    let up = self.unit_current(red, x, g, p, v + dv, ig[g])?.0;
                    let dn = self.unit_current(red, x, g, p, v - dv, ig[g])?.0;
                    let d = (up - dn) / (2.0 * h);
                    m[0][col] = d.re;
                    m[1][col] = d.im;
                }
                for (ca, &(hh, ph)) in active.iter().enumerate() {
                    let (r0, c0) = (2 * ra, 2 * ca);
                    if hh == g {
                        jac[r0 * dim + c0] = 1.0;
                        jac[(r0 + 1) * dim + c0 + 1] = 1.0;
                        continue;
                    }
                    let z = red.z(p, ph);
                    // dL = M · [[zr, −zi], [zi, zr]] · dI.
                    for r in 0..2 {
                        jac[(r0 + r) * dim + c0] = -(m[r][0] * z.re + m[r][1] * z.im);
                        jac[(r0 + r) * dim + c0 + 1] = -(-m[r][0] * z.im + m[r][1] * z.re);
                    }
                }
                let f = ig[g] - mapped[g];
                rhs[2 * ra] = -f.re;
                rhs[2 * ra + 1] = -f.im;
            }
            if !solve_dense(&jac, &mut rhs, dim) {
                return Err("singular Jacobian".into());
            }
            // Backtracking on ‖F‖₂ (Armijo with a small slope factor).
            let mut lambda = 1.0;
            loop {
                let mut trial = ig.clone();
                for (ra, &(g, _)) in active.iter().enumerate() {
                    trial[g] += C::new(rhs[2 * ra], rhs[2 * ra + 1]) * lambda;
                }
                if let Ok(e) = eval(&trial) {
                    if e.2 <= (1.0 - 1e-4 * lambda) * f2 || e.3 <= NEWTON_TOL * (1.0 + e.4) {
                        ig = trial;
                        (mapped, qs, f2, finf, size) = e;
                        break;
                    }
                }
                lambda *= 0.5;
                if lambda < 1e-6 {
                    return Err(format!(
                        "no step decreases the residual {finf:.3e} pu (a kink of a limiter)"
                    ));
                }
            }
        }
        if finf <= NEWTON_TOL * (1.0 + size) {
            return Ok((mapped, qs));
        }
        Err(format!(
            "residual {finf:.3e} pu after {NEWTON_ITERATIONS} iterations"
        ))
    }

    /// Rates at `x` without the limited integrators' clamps (N18): the integrator holds a
    /// state on its bound itself.
    fn rates(&self, red: &Reduced, inp: &Inputs, x: &[f64], op: &Op) -> Vec<f64> {
        let mut dx = vec![0.0; x.len()];
        let ng = self.gfm.len();
        for (g, d) in self.gfm.iter().enumerate() {
            if !inp.on[g] {
                continue;
            }
            let q = &op.qs[g];
            let s = SwingState {
                delta: x[d.s],
                dw: x[d.s + 1],
                p_meas: x[d.s + 2],
            };
            let r = d
                .apcl
                .rates_unlimited(&s, q.p(), inp.p0[g], self.omega_n, 0.0);
            let dx_pi = match d.limiter {
                CurrentLimiter::AdaptiveVi { i_max, pi, .. } => pi.ki * (mag(q.i) - i_max),
                _ => 0.0,
            };
            dx[d.s..d.s + 4].copy_from_slice(&[r.delta, r.dw, r.p_meas, dx_pi]);
        }
        for (j, s) in self.sg.iter().enumerate() {
            if !inp.on[ng + j] {
                continue;
            }
            let e = polar(s.e, x[s.s]);
            let i = (e - op.v_port[red.port_of_tap[ng + j]]) / s.z;
            let pe = (e * i.conj()).re / s.k;
            let st = SwingState {
                delta: x[s.s],
                dw: x[s.s + 1],
                p_meas: 0.0,
            };
            let r = s.sg.rates(&st, pe, s.sg.pm_pu, self.omega_n, 0.0);
            dx[s.s] = r.delta;
            dx[s.s + 1] = r.dw;
        }
        dx
    }

    /// The limiters' activation margins (unlimited current minus the activation current
    /// with the adaptive PI at its state, own base) multiplied: a sign change marks a kink
    /// of the rates (one GFM at a time).
    fn activation(&self, red: &Reduced, inp: &Inputs, x: &[f64], op: &Op) -> Option<f64> {
        let mut prod: Option<f64> = None;
        for (g, d) in self.gfm.iter().enumerate() {
            let Some(act) = d.limiter.onset_current(x[d.s + 3]) else {
                continue;
            };
            if !inp.on[g] {
                continue;
            }
            let p = red.port_of_tap[g];
            let v = op.v_port[p] - red.z(p, p) * op.ig[g];
            let e = polar(d.e_ref, x[d.s]);
            let zt = d.z_c + red.z(p, p);
            let margin = if zt.norm() > 0.0 {
                (e - v).norm() / (zt.norm() * d.k) - act
            } else {
                f64::INFINITY
            };
            prod = Some(prod.unwrap_or(1.0) * margin);
        }
        prod
    }

    /// Run `events` for `opt.t_end_s` (N22–N23).
    pub fn run(&self, events: &[NetEvent], opt: &RunOptions) -> Result<NetRun, NetSimError> {
        self.run_observed(events, opt, None)
    }

    /// [`Plant::run`] with an observer (N25): it looks at the network at its own instants
    /// and the events it schedules happen, each splitting the run where it falls.
    pub fn run_observed(
        &self,
        events: &[NetEvent],
        opt: &RunOptions,
        mut observer: Option<&mut dyn Observer>,
    ) -> Result<NetRun, NetSimError> {
        if !(opt.t_end_s > 0.0 && opt.t_end_s.is_finite() && opt.rows_s > 0.0) {
            return Err(NetSimError::Event(format!(
                "run length {} s and row interval {} s must be > 0",
                opt.t_end_s, opt.rows_s
            )));
        }
        let obs_dt = observer.as_ref().map_or(f64::INFINITY, |o| o.interval_s());
        if obs_dt.is_nan() || obs_dt <= 0.0 {
            return Err(NetSimError::Event(format!(
                "observer interval {obs_dt} s must be > 0"
            )));
        }
        let mut actions = schedule(events);
        let mut next_key = events.len();
        // The observer's next instant `obs_k · obs_dt`.
        let mut obs_k: u64 = 0;
        let obs_t = |k: u64| k as f64 * obs_dt;
        const OBS_EPS: f64 = 1e-9;
        let mut inp = self.inputs0();
        let mut x = self.x0.clone();
        let mut trace = NetTrace {
            devices: self.devices(),
            buses: self.st.bus_number.clone(),
            ..NetTrace::default()
        };
        let mut stab = Stability {
            reference: match self.inf.first() {
                Some(b) => format!("infinite bus {}", b.id),
                None => "centre of inertia".into(),
            },
            lost_at_s: vec![None; self.n_dev()],
            max_angle_deg: vec![0.0; self.n_dev()],
        };
        // Rows: the grid, two per event instant; reserved once (a 20-s run at 1 ms of IEEE 39
        // is 20 k rows × 39 bus voltages).
        let rows = (opt.t_end_s / opt.rows_s).ceil() as usize + 2 * actions.len() + 2;
        let (nd, nb) = (self.n_dev(), self.st.n_bus());
        for v in [
            &mut trace.delta_rad,
            &mut trace.omega_pu,
            &mut trace.p_pu,
            &mut trace.q_pu,
            &mut trace.i_pu,
        ] {
            v.reserve(rows * nd);
        }
        trace.t.reserve(rows);
        trace.v.reserve(rows * nb);
        let mut stats = Stats::default();
        let mut t = 0.0;
        let mut ai = 0;
        let mut warm = vec![C::default(); self.gfm.len() + self.zip.len()];
        let mut h = opt.h_first_s;
        let mut row_k: u64 = 0;
        let mut steps = 0_usize;
        loop {
            while ai < actions.len() && actions[ai].0 <= t + 1e-12 {
                self.apply(&actions[ai].1, &mut inp, &mut x)?;
                ai += 1;
            }
            let red = Reduced::build(&self.st, &inp.topo, &self.taps(&inp), &self.column_taps())?;
            let lin = GfmLu::factor(self, &red, &inp);
            // The row at the segment's start (after its events).
            let op = self
                .operate(&red, &inp, &x, &warm, lin.as_ref())
                .map_err(|w| NetSimError::Sim { t_s: t, what: w })?;
            warm.clone_from(&op.ig);
            self.record(&mut trace, &mut stab, &red, &inp, t, &x, &op);
            // The observer's instants at the segment's start see the network after its
            // events; what it schedules now at this very instant is applied first.
            let mut new_events: Vec<NetEvent> = Vec::new();
            if let Some(o) = observer.as_deref_mut() {
                while obs_t(obs_k) <= t + OBS_EPS * obs_dt {
                    if obs_t(obs_k) >= t - OBS_EPS * obs_dt {
                        new_events.extend(self.observe(o, &red, &inp, obs_t(obs_k), &op));
                    }
                    obs_k += 1;
                }
            }
            if !new_events.is_empty() {
                let now = self.add_events(&mut actions, ai, &new_events, &mut next_key, t);
                if now {
                    continue;
                }
            }
            let te = actions
                .get(ai)
                .map_or(opt.t_end_s, |a| a.0.min(opt.t_end_s));
            let failure = std::cell::RefCell::new(None::<(f64, String)>);
            let warm_c = std::cell::RefCell::new(warm.clone());
            let solve = |s: &Vec<f64>| -> Option<Op> {
                let w = warm_c.borrow().clone();
                match self.operate(&red, &inp, s, &w, lin.as_ref()) {
                    Ok(op) => {
                        warm_c.borrow_mut().clone_from(&op.ig);
                        Some(op)
                    }
                    Err(e) => {
                        failure.borrow_mut().get_or_insert((f64::NAN, e));
                        None
                    }
                }
            };
            let nan = || vec![f64::NAN; x.len()];
            // The rates without the limited integrators' clamps (as the SMIB engine's): the
            // integrator holds a state on its bound itself, and a clamp in `f` would put a
            // kink in every step whose stages pass a bound.
            let mut f = |s: &Vec<f64>| match solve(s) {
                Some(op) => self.rates(&red, &inp, s, &op),
                None => nan(),
            };
            let mut kink = |s: &Vec<f64>| match solve(s) {
                Some(op) => self.activation(&red, &inp, s, &op).unwrap_or(f64::NAN),
                None => f64::NAN,
            };
            let has_kink = self.activation(&red, &inp, &x, &op).is_some();
            let lim = Limits {
                bounds: &self.bounds,
                raw: None,
                switch: has_kink.then_some(&mut kink as gfmswing_sim::adaptive::Switch<Vec<f64>>),
            };
            let mut rows: Vec<(f64, Vec<f64>)> = Vec::new();
            // Where the observer's events cut the segment short: the time, the state there.
            let mut cut: Option<(f64, Vec<f64>)> = None;
            let obs_cell = std::cell::RefCell::new(observer.as_deref_mut());
            let scheduled = std::cell::RefCell::new(Vec::<NetEvent>::new());
            let mut on_step = |d: &DenseStep<Vec<f64>>| {
                steps += 1;
                let t_step = d.t0 + d.h;
                let budget = gfmswing_sim::adaptive::MAX_STEPS;
                if let Some(needed) =
                    gfmswing_sim::adaptive::over_budget(steps, t_step, opt.t_end_s, budget)
                {
                    failure.borrow_mut().get_or_insert((
                        t_step,
                        format!(
                            "the adaptive integration took {steps} steps by t = {t_step} s (the \
                             last ones {:.3e} s long): at that pace the run needs ≈ {needed:.2e} \
                             steps, more than the {budget} it may take; stopped: a mode of the \
                             model is far faster than the run (stiff at these inputs: a very \
                             small inertia, droop constant or filter time constant); no result",
                            d.h
                        ),
                    ));
                    return false;
                }
                let mut t1 = d.t0 + d.h;
                if let Some(o) = obs_cell.borrow_mut().as_deref_mut() {
                    // The instants of this step, looked at on demand (`Observer::observe_span`).
                    let mut k_end = obs_k;
                    while obs_t(k_end) <= t1 + OBS_EPS * obs_dt
                        && obs_t(k_end) < te - OBS_EPS * obs_dt
                    {
                        k_end += 1;
                    }
                    while obs_k < k_end {
                        let warm_now = warm_c.borrow();
                        let mut span = StepInstants {
                            plant: self,
                            red: &red,
                            inp: &inp,
                            lin: lin.as_ref(),
                            warm: &warm_now,
                            dense: d,
                            dt: obs_dt,
                            range: (obs_k, k_end),
                            failure: None,
                        };
                        let (next, ev) = o.observe_span(&mut span);
                        let failed = span.failure.take();
                        drop(warm_now);
                        if let Some(f) = failed {
                            failure.borrow_mut().get_or_insert(f);
                            return false;
                        }
                        // At least one instant is consumed (a misbehaving observer cannot
                        // hold the run).
                        obs_k = next.clamp(obs_k + 1, k_end);
                        let tk = obs_t(obs_k - 1);
                        if !ev.is_empty() {
                            let first = ev
                                .iter()
                                .flat_map(|e| schedule(std::slice::from_ref(e)))
                                .map(|a| a.0)
                                .fold(f64::INFINITY, f64::min)
                                .max(tk);
                            scheduled.borrow_mut().extend(ev);
                            if first < te {
                                // The segment ends at the first new event, or at this step's
                                // end when that is later (the next segment runs to it).
                                let tc = first.min(t1);
                                cut = Some((tc, d.at(tc)));
                                t1 = tc;
                                break;
                            }
                        }
                    }
                }
                let row_end = cut.as_ref().map_or(te, |c| c.0);
                loop {
                    let tr = (row_k + 1) as f64 * opt.rows_s;
                    if tr > t1 + 1e-12 || tr >= row_end - 1e-12 {
                        break;
                    }
                    rows.push((tr, d.at(tr)));
                    row_k += 1;
                }
                if cut.is_some() {
                    return false;
                }
                let end = d.at(t1);
                if end.iter().any(|v| !v.is_finite()) {
                    failure
                        .borrow_mut()
                        .get_or_insert((t1, "the state is not finite".into()));
                    return false;
                }
                true
            };
            let (xe, st) = if te > t {
                integrate(&x, (t, te), lim, &opt.tol, h, &mut f, &mut on_step)
            } else {
                (x.clone(), Stats::default())
            };
            stats.accepted += st.accepted;
            stats.rejected += st.rejected;
            stats.evaluations += st.evaluations;
            stats.events += st.events;
            if let Some(tu) = st.underflow {
                let why = failure
                    .borrow()
                    .clone()
                    .map_or("the step size underflowed".to_string(), |(_, w)| w);
                return Err(NetSimError::Sim { t_s: tu, what: why });
            }
            if let Some((tf, w)) = failure.borrow().clone() {
                if tf.is_finite() || st.stopped_at.is_some() {
                    return Err(NetSimError::Sim { t_s: tf, what: w });
                }
            }
            for (tr, xr) in rows {
                let opr = self
                    .operate(&red, &inp, &xr, &warm_c.borrow(), lin.as_ref())
                    .map_err(|w| NetSimError::Sim { t_s: tr, what: w })?;
                self.record(&mut trace, &mut stab, &red, &inp, tr, &xr, &opr);
            }
            let scheduled = scheduled.into_inner();
            let (te, xe) = match cut {
                Some((tc, xc)) => (tc, xc),
                None => (te, xe),
            };
            if !scheduled.is_empty() {
                self.add_events(&mut actions, ai, &scheduled, &mut next_key, te);
            }
            // The grid rows at the segment's end are the end row just below.
            while ((row_k + 1) as f64) * opt.rows_s <= te + 1e-12 {
                row_k += 1;
            }
            x = xe;
            t = te;
            h = opt.tol.h_held_max.min(opt.h_first_s.max(1e-6));
            warm = warm_c.into_inner();
            // The row at the segment's end (before the next segment's events).
            let ope = self
                .operate(&red, &inp, &x, &warm, lin.as_ref())
                .map_err(|w| NetSimError::Sim { t_s: t, what: w })?;
            self.record(&mut trace, &mut stab, &red, &inp, t, &x, &ope);
            if te >= opt.t_end_s - 1e-12 {
                // The observer's instant at the end of the run, if it has one there.
                if let Some(o) = observer.as_deref_mut() {
                    while obs_t(obs_k) <= t + OBS_EPS * obs_dt {
                        self.observe(o, &red, &inp, obs_t(obs_k), &ope);
                        obs_k += 1;
                    }
                }
                break;
            }
        }
        Ok(NetRun {
            trace,
            stability: stab,
            stats,
        })
    }

    /// Insert `events` (scheduled by the observer at `now`) among the actions not yet
    /// applied (`actions[ai..]`), in time order after those at equal times; an event
    /// scheduled in the past happens now. Returns whether one happens at `now`.
    fn add_events(
        &self,
        actions: &mut Vec<(f64, Action)>,
        ai: usize,
        events: &[NetEvent],
        next_key: &mut usize,
        now: f64,
    ) -> bool {
        let new = schedule_keyed(events, *next_key);
        *next_key += events.len();
        let mut at_now = false;
        for (t, a) in new {
            let t = t.max(now);
            at_now |= t <= now + 1e-12;
            let pos = ai + actions[ai..].partition_point(|(u, _)| *u <= t);
            actions.insert(pos, (t, a));
        }
        at_now
    }

    /// The snapshot at `t` (N25) from the network solution `op`, given to `f`.
    fn snapshot_then(
        &self,
        red: &Reduced,
        inp: &Inputs,
        t: f64,
        op: &Op,
        f: &mut dyn FnMut(&Snapshot<'_>),
    ) {
        let snap = Snapshot::new(
            t,
            red,
            &op.i_port,
            self.st.n_bus(),
            &inp.topo.closed,
            &self.branch_ids,
            &self.branch_buses,
        );
        f(&snap);
    }

    /// What the observer sees at `t` (N25): bus voltages and branch-end currents from the
    /// network solution `op`; returns what it schedules.
    fn observe(
        &self,
        o: &mut dyn Observer,
        red: &Reduced,
        inp: &Inputs,
        t: f64,
        op: &Op,
    ) -> Vec<NetEvent> {
        let mut events = Vec::new();
        self.snapshot_then(red, inp, t, op, &mut |snap| events = o.observe(snap));
        events
    }

    /// Apply one action (N22).
    fn apply(&self, a: &Action, inp: &mut Inputs, x: &mut [f64]) -> Result<(), NetSimError> {
        let dev = |id: &DeviceId| -> Result<usize, NetSimError> {
            self.devices()
                .iter()
                .position(|(d, _)| d == id)
                .ok_or_else(|| NetSimError::Event(format!("no device {id} in the study")))
        };
        let ng = self.gfm.len();
        let ns = self.sg.len();
        match a {
            Action::FaultOn { key, at, z } => {
                let site =
                    match at {
                        FaultAt::Bus(b) => Site::Bus(*self.st.bus_of.get(b).ok_or_else(|| {
                            NetSimError::Event(format!("fault at bus {b}: no such bus"))
                        })?),
                        FaultAt::Branch { id, m } => {
                            let index = self.branch_index(id)?;
                            if !(*m > 0.0 && *m < 1.0) {
                                return Err(NetSimError::Event(format!(
                                "fault on branch {id}: m = {m} must be in (0, 1) (a fault at an \
                                 end is a bus fault)"
                            )));
                            }
                            if inp.topo.faults.iter().any(
                                |f| matches!(f.site, Site::Branch { index: i, .. } if i == index),
                            ) {
                                return Err(NetSimError::Event(format!(
                                "a second fault on branch {id} at the same time is not supported"
                            )));
                            }
                            Site::Branch { index, m: *m }
                        }
                    };
                inp.topo.faults.push(ActiveFault { site, z: *z });
                inp.fault_keys.push(*key);
            }
            Action::FaultOff { key } => {
                if let Some(i) = inp.fault_keys.iter().position(|k| k == key) {
                    inp.fault_keys.remove(i);
                    inp.topo.faults.remove(i);
                }
            }
            Action::Branch { id, ends, close } => {
                let k = self.branch_index(id)?;
                for (e, on) in ends.mask().into_iter().enumerate() {
                    if on {
                        inp.topo.closed[k][e] = *close;
                    }
                }
            }
            Action::Trip(id) => {
                let d = dev(id)?;
                inp.on[d] = false;
            }
            Action::LoadStep { load, dy } => {
                let l = self
                    .load_ids
                    .iter()
                    .position(|i| i == load)
                    .ok_or_else(|| NetSimError::Event(format!("no load {load} in the network")))?;
                inp.topo.load_y[l] += dy;
            }
            Action::P0Step { device, dp } => {
                let d = dev(device)?;
                if d >= ng {
                    return Err(NetSimError::Event(format!(
                        "P0 step at {device}: it is not a GFM"
                    )));
                }
                inp.p0[d] += dp;
            }
            Action::PhaseJump { device, jump } => {
                let d = dev(device)?;
                if d < ng {
                    x[self.gfm[d].s] += jump;
                } else if d >= ng + ns {
                    inp.emf[d - ng - ns] *= cis(*jump);
                    inp.emf_angle[d - ng - ns] += jump;
                } else {
                    return Err(NetSimError::Event(format!(
                        "phase jump at {device}: only a GFM or an infinite bus can jump"
                    )));
                }
            }
            Action::VoltageStep { device, dv } => {
                let d = dev(device)?;
                if d < ng + ns {
                    return Err(NetSimError::Event(format!(
                        "voltage step at {device}: it is not an infinite bus"
                    )));
                }
                let e = &mut inp.emf[d - ng - ns];
                *e = polar(e.norm() + dv, e.arg());
            }
        }
        Ok(())
    }

    fn branch_index(&self, id: &BranchId) -> Result<usize, NetSimError> {
        self.branch_ids
            .iter()
            .position(|b| b == id)
            .ok_or_else(|| NetSimError::Event(format!("no branch {id} in the network")))
    }

    /// One row of the trace and the loss-of-synchronism check on it (N23).
    #[allow(clippy::too_many_arguments)]
    fn record(
        &self,
        tr: &mut NetTrace,
        stab: &mut Stability,
        red: &Reduced,
        inp: &Inputs,
        t: f64,
        x: &[f64],
        op: &Op,
    ) {
        let ng = self.gfm.len();
        let ns = self.sg.len();
        tr.t.push(t);
        let mut angles = Vec::with_capacity(self.n_dev());
        for (g, d) in self.gfm.iter().enumerate() {
            let v = op.v_port[red.port_of_tap[g]];
            let s = v * op.ig[g].conj() / d.k;
            tr.delta_rad.push(x[d.s]);
            tr.omega_pu.push(d.apcl.omega0_pu + x[d.s + 1]);
            tr.p_pu.push(s.re);
            tr.q_pu.push(s.im);
            tr.i_pu.push(op.ig[g].norm() / d.k);
            angles.push((x[d.s], d.apcl.h_s * d.k, inp.on[g]));
        }
        for (j, s) in self.sg.iter().enumerate() {
            let v = op.v_port[red.port_of_tap[ng + j]];
            let i = if inp.on[ng + j] {
                (polar(s.e, x[s.s]) - v) / s.z
            } else {
                C::default()
            };
            let sv = v * i.conj() / s.k;
            tr.delta_rad.push(x[s.s]);
            tr.omega_pu.push(1.0 + x[s.s + 1]);
            tr.p_pu.push(sv.re);
            tr.q_pu.push(sv.im);
            tr.i_pu.push(i.norm() / s.k);
            angles.push((x[s.s], s.sg.h_s * s.k, inp.on[ng + j]));
        }
        for (j, b) in self.inf.iter().enumerate() {
            let on = inp.on[ng + ns + j];
            let v = op.v_port[red.port_of_tap[ng + ns + j]];
            let i = if !on {
                C::default()
            } else if b.z == C::default() {
                // A held bus: its current is what the network draws from it.
                red.held_current(b.bus, &red.node_voltages(&op.i_port))
            } else {
                (inp.emf[j] - v) / b.z
            };
            let sv = v * i.conj();
            tr.delta_rad.push(inp.emf_angle[j]);
            tr.omega_pu.push(1.0);
            tr.p_pu.push(sv.re);
            tr.q_pu.push(sv.im);
            tr.i_pu.push(i.norm());
        }
        let v = red.node_voltages(&op.i_port);
        tr.v.extend_from_slice(&v[..self.st.n_bus()]);
        // Loss of synchronism: |δ − δ_ref| > 180° (N23).
        let reference = match inp.emf_angle.first() {
            Some(a) if inp.on[ng + ns] => Some(*a),
            _ => {
                let (num, den) = angles
                    .iter()
                    .filter(|a| a.2)
                    .fold((0.0, 0.0), |(n, d), a| (n + a.0 * a.1, d + a.1));
                (den > 0.0).then(|| num / den)
            }
        };
        tr.reference_rad.push(reference.unwrap_or(f64::NAN));
        tr.in_service.extend_from_slice(&inp.on);
        if let Some(r) = reference {
            for (i, (a, _, on)) in angles.iter().enumerate() {
                if !on {
                    continue;
                }
                let dev = (a - r).abs().to_degrees();
                stab.max_angle_deg[i] = stab.max_angle_deg[i].max(dev);
                if dev > 180.0 && stab.lost_at_s[i].is_none() {
                    stab.lost_at_s[i] = Some(t);
                }
            }
        }
    }
}

/// The GFMs' unlimited equations coupled through the network (N20a):
/// `(Z_GG + diag z_c) I_G = E_G − V_G`, LU-factorised with partial pivoting once per
/// topology, over the GFMs in service.
struct GfmLu {
    gfm: Vec<usize>,
    lu: DenseLu<C>,
}

impl GfmLu {
    /// `None` with fewer than two GFMs in service (the sweep is then exact at once) or a
    /// singular matrix (the sweeps alone then).
    fn factor(plant: &Plant, red: &Reduced, inp: &Inputs) -> Option<GfmLu> {
        let gfm: Vec<usize> = (0..plant.gfm.len()).filter(|&g| inp.on[g]).collect();
        let n = gfm.len();
        if n < 2 {
            return None;
        }
        let mut a = vec![C::default(); n * n];
        for (r, &g) in gfm.iter().enumerate() {
            let pg = red.port_of_tap[g];
            for (c, &h) in gfm.iter().enumerate() {
                a[r * n + c] = red.z(pg, red.port_of_tap[h]);
            }
            a[r * n + r] += plant.gfm[g].z_c;
        }
        Some(GfmLu {
            gfm,
            lu: DenseLu::factor(a, n)?,
        })
    }

    /// Solve `A x = b` in place.
    fn solve(&self, b: &mut [C]) {
        self.lu.solve(b);
    }
}

/// What a dense LU factorises over: real or complex numbers.
trait Scalar:
    Copy
    + std::ops::Sub<Output = Self>
    + std::ops::Mul<Output = Self>
    + std::ops::Div<Output = Self>
    + std::ops::SubAssign
    + std::ops::DivAssign
{
    /// The size partial pivoting compares.
    fn magnitude(self) -> f64;
}

impl Scalar for f64 {
    fn magnitude(self) -> f64 {
        self.abs()
    }
}

impl Scalar for C {
    fn magnitude(self) -> f64 {
        self.norm()
    }
}

/// The LU factors, with partial pivoting, of a dense row-major `n × n` matrix.
struct DenseLu<T> {
    n: usize,
    lu: Vec<T>,
    piv: Vec<usize>,
}

impl<T: Scalar> DenseLu<T> {
    /// `None` for a singular matrix (a zero or non-finite pivot).
    fn factor(mut a: Vec<T>, n: usize) -> Option<DenseLu<T>> {
        let mut piv: Vec<usize> = (0..n).collect();
        for k in 0..n {
            let p = (k..n).max_by(|&i, &j| {
                a[i * n + k]
                    .magnitude()
                    .total_cmp(&a[j * n + k].magnitude())
            })?;
            let d = a[p * n + k];
            if d.magnitude() == 0.0 || !d.magnitude().is_finite() {
                return None;
            }
            if p != k {
                for c in 0..n {
                    a.swap(k * n + c, p * n + c);
                }
                piv.swap(k, p);
            }
            for r in k + 1..n {
                let f = a[r * n + k] / d;
                a[r * n + k] = f;
                for c in k + 1..n {
                    let v = a[k * n + c];
                    a[r * n + c] -= f * v;
                }
            }
        }
        Some(DenseLu { n, lu: a, piv })
    }

    /// Solve `A x = b` in place.
    fn solve(&self, b: &mut [T]) {
        let n = self.n;
        let mut y: Vec<T> = self.piv.iter().map(|&p| b[p]).collect();
        for r in 0..n {
            for c in 0..r {
                let v = y[c];
                y[r] -= self.lu[r * n + c] * v;
            }
        }
        for r in (0..n).rev() {
            for c in r + 1..n {
                let v = y[c];
                y[r] -= self.lu[r * n + c] * v;
            }
            y[r] /= self.lu[r * n + r];
        }
        b.copy_from_slice(&y);
    }
}

/// The observer's instants within one dense step (`Observer::observe_span`): the state at an
/// instant from the step's dense output, the network solved there on demand.
struct StepInstants<'a> {
    plant: &'a Plant,
    red: &'a Reduced,
    inp: &'a Inputs,
    lin: Option<&'a GfmLu>,
    warm: &'a [C],
    dense: &'a DenseStep<Vec<f64>>,
    dt: f64,
    range: (u64, u64),
    /// Where and why the network could not be solved.
    failure: Option<(f64, String)>,
}

impl crate::observe::Instants for StepInstants<'_> {
    fn range(&self) -> (u64, u64) {
        self.range
    }

    fn time(&self, k: u64) -> f64 {
        k as f64 * self.dt
    }

    fn look(&mut self, k: u64, f: &mut dyn FnMut(&Snapshot<'_>)) -> bool {
        if self.failure.is_some() || !(self.range.0..self.range.1).contains(&k) {
            return false;
        }
        let tk = self.time(k);
        let xk = self.dense.at(tk);
        match self
            .plant
            .operate(self.red, self.inp, &xk, self.warm, self.lin)
        {
            Ok(op) => {
                self.plant.snapshot_then(self.red, self.inp, tk, &op, f);
                true
            }
            Err(e) => {
                self.failure = Some((tk, e));
                false
            }
        }
    }
}

/// Solve the dense real system `A x = b` (`A` row-major `n × n`) in place ([`DenseLu`]);
/// `false` when `A` is singular or the solution is not finite.
fn solve_dense(a: &[f64], b: &mut [f64], n: usize) -> bool {
    let Some(lu) = DenseLu::factor(a.to_vec(), n) else {
        return false;
    };
    lu.solve(b);
    b.iter().all(|v| v.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::device::{GfmSpec, SgSpec};
    use gfmswing_model::limiter::LimiterKind;
    use gfmswing_model::system::LimiterSettings;
    use gfmswing_network::{matpower, powerflow, read_file};
    use std::path::Path;

    /// IEEE 39 with its generators at `gfm_buses` GFMs under `kind` (1.3 times their
    /// dispatch, `z_c = j0.1`), the others classical machines.
    fn ieee39(gfm_buses: &[u32], kinds: &[LimiterKind]) -> Plant {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/networks/case39.m");
        let net = read_file(&path, matpower::parse).unwrap().network;
        let pf = powerflow::solve(
            &net,
            &powerflow::Options {
                tolerance_pu: 1e-13,
                ..powerflow::Options::default()
            },
        )
        .unwrap();
        let mut d = Devices::default();
        for (gi, g) in net.generators.iter().enumerate() {
            let s = C::new(pf.gen_p_pu[gi], pf.gen_q_pu[gi]).norm() * net.sbase_mva;
            if gfm_buses.contains(&g.id.bus) {
                d.gfm.push(GfmSpec {
                    id: g.id.clone(),
                    mbase_mva: 1.3 * s.max(10.0),
                    apcl: Apcl::default(),
                    limiter: GfmLimiter::Settings {
                        kind: kinds[d.gfm.len() % kinds.len()],
                        settings: LimiterSettings::table_one(),
                    },
                    z_c_pu: C::new(0.0, 0.1),
                });
            } else {
                d.sg.push(SgSpec {
                    id: g.id.clone(),
                    mbase_mva: g.mbase_mva.max(s).max(100.0),
                    h_s: 5.0,
                    d_pu: 0.0,
                    r_a_pu: 0.0,
                    x_d_prime_pu: 0.3,
                });
            }
        }
        Plant::new(&net, &pf, &d, 60.0).unwrap_or_else(|e| panic!("{e}"))
    }

    const ALL: [u32; 10] = [30, 31, 32, 33, 34, 35, 36, 37, 38, 39];

    /// One of each limiter, in turn (the order of `tests/coupled_gfms.rs`).
    const KINDS: [LimiterKind; 6] = [
        LimiterKind::Variable,
        LimiterKind::Adaptive,
        LimiterKind::Hybrid,
        LimiterKind::SatCircular,
        LimiterKind::SatD,
        LimiterKind::SatQ,
    ];

    /// A fault of impedance `z` at bus 16 applied to the plant's initial inputs.
    fn faulted(p: &Plant, z: C) -> (Inputs, Reduced, Option<GfmLu>) {
        let mut inp = p.inputs0();
        let mut x = p.x0.clone();
        p.apply(
            &Action::FaultOn {
                key: 0,
                at: FaultAt::Bus(16),
                z,
            },
            &mut inp,
            &mut x,
        )
        .unwrap();
        let red = Reduced::build(&p.st, &inp.topo, &p.taps(&inp), &p.column_taps()).unwrap();
        let lin = GfmLu::factor(p, &red, &inp);
        (inp, red, lin)
    }

    /// `max_g |I_g − L_g(I)|` over the GFMs in service, each GFM's limiter map evaluated
    /// anew on the Thevenin it sees in the solution (`V_g − Z_gg I_g`, from the port
    /// voltages `op` reports), and the largest current.
    fn residual(p: &Plant, red: &Reduced, x: &[f64], op: &Op) -> (f64, f64) {
        let (mut worst, mut size) = (0.0_f64, 0.0_f64);
        for (g, d) in p.gfm.iter().enumerate() {
            let pt = red.port_of_tap[g];
            let rot = cis(-x[d.s]);
            let th = Thevenin {
                v: (op.v_port[pt] - red.z(pt, pt) * op.ig[g]) * rot,
                z: (d.z_c + red.z(pt, pt)) * d.k,
            };
            let q = d
                .limiter
                .with_pi_state(C::new(d.e_ref, 0.0), th, x[d.s + 3]);
            worst = worst.max((q.i / rot * d.k - op.ig[g]).norm());
            worst = worst.max((q.i - op.qs[g].i).norm() * d.k);
            size = size.max(op.ig[g].norm());
        }
        (worst, size)
    }

    /// Ten GFMs under limiters of every kind at the healthy initial point, from zero
    /// currents without the LU (as `Plant::new` solved it before N20a applied there):
    /// block Gauss–Seidel alone oscillates; Newton's fallback solves it and the currents
    /// satisfy every GFM's limiter map.
    #[test]
    fn newton_solves_the_coupled_gfms_gauss_seidel_cannot() {
        let p = ieee39(&ALL, &KINDS);
        let zero = vec![C::default(); p.gfm.len()];
        let inp = p.inputs0();
        let red = Reduced::build(&p.st, &inp.topo, &p.taps(&inp), &p.column_taps()).unwrap();
        let Err(e) = p.operate_with(&red, &inp, &p.x0, &zero, None, false) else {
            panic!("Gauss–Seidel alone converged here: the test shows nothing")
        };
        assert!(e.contains("Gauss–Seidel"), "{e}");
        let op = p
            .operate(&red, &inp, &p.x0, &zero, None)
            .unwrap_or_else(|e| panic!("{e}"));
        let (worst, _) = residual(&p, &red, &p.x0, &op);
        assert!(worst < 1e-9, "limiter-map residual {worst:.3e} pu");
        eprintln!("{e}; limiter-map residual {worst:.3e} pu");
    }

    /// Ten unlimited GFMs at a bolted fault at bus 16: the LU solution is accepted after one
    /// confirming evaluation, and it satisfies every GFM's equation to rounding.
    #[test]
    fn the_accepted_lu_solution_satisfies_every_gfm() {
        let p = ieee39(&ALL, &[LimiterKind::None]);
        let (inp, red, lin) = faulted(&p, C::default());
        assert!(lin.is_some());
        let warm = vec![C::default(); p.gfm.len()];
        let op = p
            .operate_with(&red, &inp, &p.x0, &warm, lin.as_ref(), false)
            .unwrap_or_else(|e| panic!("{e}"));
        let (worst, size) = residual(&p, &red, &p.x0, &op);
        assert!(size > 1.0);
        assert!(worst < 1e-12 * (1.0 + size), "residual {worst:.3e} pu");
        eprintln!("accepted LU: residual {worst:.3e} pu, largest current {size:.3} pu");
    }

    /// The dense solve of Newton's step: a 3×3 system that needs pivoting, and a singular
    /// matrix refused.
    #[test]
    fn the_dense_solve_solves_and_refuses_a_singular_matrix() {
        let a = vec![0.0, 2.0, 1.0, 1.0, 1.0, 0.0, 3.0, 0.0, 1.0];
        let mut b = vec![4.0, 1.0, 5.0];
        assert!(solve_dense(&a, &mut b, 3));
        // x = (1, 1.5, 2) − check A x = b with the original A.
        let a0 = [0.0, 2.0, 1.0, 1.0, 1.0, 0.0, 3.0, 0.0, 1.0];
        for r in 0..3 {
            let s: f64 = (0..3).map(|c| a0[r * 3 + c] * b[c]).sum();
            assert!((s - [4.0, 1.0, 5.0][r]).abs() < 1e-14, "{b:?}");
        }
        let sing = vec![1.0, 2.0, 2.0, 4.0];
        let mut b2 = vec![1.0, 1.0];
        assert!(!solve_dense(&sing, &mut b2, 2));
    }
}
