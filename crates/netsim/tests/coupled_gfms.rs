//! Strongly coupled GFMs (docs/network.md N20–N20b): IEEE 39 with all ten generators GFMs,
//! where block Gauss–Seidel between the GFMs diverges. Without limiters the accepted LU
//! solution is confirmed by one evaluation of every limiter map; with limiters acting,
//! Newton's method solves the coupled limited equations. Either way the written bus voltages
//! satisfy Kirchhoff's current law at every bus and row, and an unlimited GFM's current is
//! its internal voltage behind its coupling impedance: the solution is right, not just
//! converged.

use std::path::Path;

use gfmswing_model::apcl::Apcl;
use gfmswing_model::limiter::LimiterKind;
use gfmswing_model::system::LimiterSettings;
use gfmswing_netsim::{
    DeviceKind, Devices, Ends, FaultAt, GfmLimiter, GfmSpec, NetEvent, NetRun, Plant, RunOptions,
};
use gfmswing_network::{dyr, matpower, powerflow, raw, read_file, BranchId, Network};
use num_complex::Complex64 as C;

const T_FAULT: f64 = 0.5;
const T_CLEAR: f64 = 0.6;
const FAULT_BUS: u32 = 16;
/// The fault's impedance (a bolted fault would hold the bus at 0 V, where Kirchhoff's law
/// says nothing about the fault current).
const Z_F: C = C::new(0.0, 0.02);

fn ieee39() -> Network {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/networks/case39.m");
    read_file(&path, matpower::parse).unwrap().network
}

fn pf(net: &Network) -> powerflow::Solution {
    powerflow::solve(
        net,
        &powerflow::Options {
            tolerance_pu: 1e-13,
            ..powerflow::Options::default()
        },
    )
    .unwrap()
}

/// Every generator a GFM on 1.3 times its dispatch, `z_c = j0.1` on its own base.
fn all_gfms(net: &Network, pf: &powerflow::Solution, kinds: &[LimiterKind]) -> Devices {
    let mut d = Devices::default();
    for (gi, g) in net.generators.iter().enumerate() {
        let s = C::new(pf.gen_p_pu[gi], pf.gen_q_pu[gi]).norm() * net.sbase_mva;
        d.gfm.push(GfmSpec {
            id: g.id.clone(),
            mbase_mva: 1.3 * s.max(10.0),
            apcl: Apcl::default(),
            limiter: GfmLimiter::Settings {
                kind: kinds[gi % kinds.len()],
                settings: LimiterSettings::table_one(),
            },
            z_c_pu: C::new(0.0, 0.1),
        });
    }
    d
}

fn fault() -> Vec<NetEvent> {
    vec![NetEvent::Fault {
        t_s: T_FAULT,
        at: FaultAt::Bus(FAULT_BUS),
        z_f_pu: Z_F,
        duration_s: Some(T_CLEAR - T_FAULT),
        clear: vec![],
    }]
}

fn run(net: &Network, d: &Devices, t_end: f64) -> NetRun {
    Plant::new(net, &pf(net), d, 60.0)
        .unwrap_or_else(|e| panic!("{e}"))
        .run(&fault(), &RunOptions::new(t_end, 0.005))
        .unwrap_or_else(|e| panic!("{e}"))
}

/// Whether row `k` is during the fault: inside its interval, or the second of the two rows
/// at its start, or the first of the two at its end.
fn faulted(t: &[f64], k: usize) -> bool {
    let eq = |a: f64, b: f64| (a - b).abs() < 1e-12;
    (t[k] > T_FAULT + 1e-12 && t[k] < T_CLEAR - 1e-12)
        || (eq(t[k], T_FAULT) && k > 0 && eq(t[k - 1], T_FAULT))
        || (eq(t[k], T_CLEAR) && k + 1 < t.len() && eq(t[k + 1], T_CLEAR))
}

/// The largest Kirchhoff current mismatch over the buses and rows of `r` (pu, system base):
/// at each bus the GFMs' currents (from the written P, Q and bus voltage) minus what the
/// branches, shunts, constant-impedance loads and the fault take. Also the largest current
/// seen, for scale.
fn worst_kcl(net: &Network, pf: &powerflow::Solution, d: &Devices, r: &NetRun) -> (f64, f64) {
    worst_kcl_except(net, pf, d, r, &[], None)
}

/// [`worst_kcl`] at the buses not in `skip`, without branch `cut` (a faulted line: its
/// sections and open ends are the engine's, not modelled here).
fn worst_kcl_except(
    net: &Network,
    pf: &powerflow::Solution,
    d: &Devices,
    r: &NetRun,
    skip: &[u32],
    cut: Option<&BranchId>,
) -> (f64, f64) {
    let idx = net.bus_index();
    let nb = net.buses.len();
    let nd = r.trace.devices.len();
    let mut y_bus = vec![C::default(); nb];
    for l in net.loads.iter().filter(|l| l.in_service) {
        let b = idx[&l.id.bus];
        let s = C::new(
            l.p_pu + l.ip_pu * pf.vm_pu[b] + l.yp_pu * pf.vm_pu[b].powi(2),
            0.0,
        ) + C::new(
            0.0,
            l.q_pu + l.iq_pu * pf.vm_pu[b] + l.yq_pu * pf.vm_pu[b].powi(2),
        );
        y_bus[b] += s.conj() / pf.vm_pu[b].powi(2);
    }
    for s in net.shunts.iter().filter(|s| s.in_service) {
        y_bus[idx[&s.id.bus]] += C::new(s.g_pu, s.b_pu);
    }
    let (mut worst, mut scale) = (0.0_f64, 0.0_f64);
    for k in 0..r.trace.t.len() {
        let v = &r.trace.v[k * nb..(k + 1) * nb];
        let mut mis: Vec<C> = (0..nb).map(|b| -y_bus[b] * v[b]).collect();
        if cut.is_none() && faulted(&r.trace.t, k) {
            let b = idx[&FAULT_BUS];
            mis[b] -= v[b] / Z_F;
        }
        for br in net.branches.iter().filter(|br| br.in_service) {
            if Some(&br.id) == cut {
                continue;
            }
            let [ff, ft, tf, tt] = br.admittances();
            let (f, t) = (idx[&br.id.from], idx[&br.id.to]);
            mis[f] -= ff * v[f] + ft * v[t];
            mis[t] -= tf * v[f] + tt * v[t];
        }
        for b in skip {
            mis[idx[b]] = C::default();
        }
        for (j, (id, kind)) in r.trace.devices.iter().enumerate() {
            assert_eq!(*kind, DeviceKind::Gfm);
            let g = d.gfm.iter().find(|g| g.id == *id).unwrap();
            let kb = g.mbase_mva / net.sbase_mva;
            let b = idx[&id.bus];
            let s = C::new(r.trace.p_pu[k * nd + j], r.trace.q_pu[k * nd + j]) * kb;
            let i = (s / v[b]).conj();
            scale = scale.max(i.norm());
            mis[b] += i;
        }
        worst = mis.iter().fold(worst, |w, m| w.max(m.norm()));
    }
    (worst, scale)
}

/// Ten unlimited GFMs: the Gauss–Seidel sweeps' iteration diverges here (it took the run to
/// "did not converge in 200 Gauss–Seidel sweeps (last change 5.8e21 pu)"); the LU solution,
/// confirmed by one evaluation, is exact: KCL holds at every bus and row to rounding, and
/// every GFM's current is `(E_ref∠δ − V)/z_c` with `E_ref` its initial |E|.
#[test]
fn ten_unlimited_gfms_satisfy_kcl_and_their_device_equation() {
    let net = ieee39();
    let pf = pf(&net);
    let d = all_gfms(&net, &pf, &[LimiterKind::None]);
    let r = run(&net, &d, 2.0);
    assert!(r.trace.t.last().unwrap() >= &(2.0 - 1e-12));
    let (worst, scale) = worst_kcl(&net, &pf, &d, &r);
    assert!(scale > 5.0, "largest current {scale} pu");
    assert!(
        worst < 1e-10,
        "KCL mismatch {worst:.3e} pu (largest current {scale:.3} pu)"
    );
    // The device equation: V + z_c I = E_ref∠δ.
    let idx = net.bus_index();
    let (nb, nd) = (net.buses.len(), r.trace.devices.len());
    let mut worst_e = 0.0_f64;
    for (j, (id, _)) in r.trace.devices.iter().enumerate() {
        let g = d.gfm.iter().find(|g| g.id == *id).unwrap();
        let kb = g.mbase_mva / net.sbase_mva;
        let z_c = g.z_c_pu / kb;
        let b = idx[&id.bus];
        let e_at = |k: usize| {
            let v = r.trace.v[k * nb + b];
            let s = C::new(r.trace.p_pu[k * nd + j], r.trace.q_pu[k * nd + j]) * kb;
            v + z_c * (s / v).conj()
        };
        let e_ref = e_at(0).norm();
        assert!((e_at(0).arg() - r.trace.delta_rad[j]).abs() < 1e-9);
        for k in 0..r.trace.t.len() {
            let e = C::from_polar(e_ref, r.trace.delta_rad[k * nd + j]);
            worst_e = worst_e.max((e_at(k) - e).norm());
        }
    }
    assert!(worst_e < 1e-10, "device equation mismatch {worst_e:.3e} pu");
    eprintln!(
        "unlimited: KCL {worst:.3e} pu (largest current {scale:.3} pu), device {worst_e:.3e} pu"
    );
}

/// Ten GFMs under acting current limiters of every kind (variable, adaptive, hybrid and the
/// three saturations in turn): Gauss–Seidel diverges during the fault (it took the run to
/// "last change 9.5 pu"), Newton's method solves the coupled limited equations, and the
/// solution satisfies KCL at every bus and row. (That each GFM's current is its limiter's
/// map of what it sees is `engine::tests`' check, with the network's internals.)
#[test]
fn ten_limited_gfms_are_solved_by_newton_and_satisfy_kcl() {
    let net = ieee39();
    let pf = pf(&net);
    let kinds = [
        LimiterKind::Variable,
        LimiterKind::Adaptive,
        LimiterKind::Hybrid,
        LimiterKind::SatCircular,
        LimiterKind::SatD,
        LimiterKind::SatQ,
    ];
    let d = all_gfms(&net, &pf, &kinds);
    let r = run(&net, &d, 2.0);
    assert!(r.trace.t.last().unwrap() >= &(2.0 - 1e-12));
    let (worst, scale) = worst_kcl(&net, &pf, &d, &r);
    assert!(
        worst < 1e-10,
        "KCL mismatch {worst:.3e} pu (largest current {scale:.3} pu)"
    );
    eprintln!("limited: KCL {worst:.3e} pu (largest current {scale:.3} pu)");
    // Some limiter acted: a GFM's current on its own base reached I_th.
    let i_th = LimiterSettings::table_one().i_th;
    let top = r.trace.i_pu.iter().fold(0.0_f64, |m, &i| m.max(i));
    assert!(top > i_th, "largest current {top} pu, I_th {i_th} pu");
}

/// Kundur's two-area system with all four machines GFMs (their DYR bases, the study's default
/// `z_c = 0.16∠88.57°`), under `kind`; a bolted fault at 90 % of tie line 7-8 #2 from 0.5 s,
/// its bus-8 end opened at 0.95 s and its bus-7 end at 1.45 s (the breakers of
/// `cases/networks/kundur-gfm-relays.toml` with `breaker_time_s = 0.45`).
fn kundur_run(kind: LimiterKind) -> (Network, powerflow::Solution, Devices, NetRun) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/networks");
    let net = read_file(&dir.join("kundur_v33.raw"), raw::parse)
        .unwrap()
        .network;
    let machines = read_file(&dir.join("kundur.dyr"), dyr::parse)
        .unwrap()
        .classical_machines(&net)
        .unwrap();
    let pf = pf(&net);
    let mut d = Devices::default();
    for g in net.generators.iter() {
        let m = machines.iter().find(|m| m.machine == g.id).unwrap();
        d.gfm.push(GfmSpec {
            id: g.id.clone(),
            mbase_mva: m.mbase_mva,
            apcl: Apcl::default(),
            limiter: GfmLimiter::Settings {
                kind,
                settings: LimiterSettings::table_one(),
            },
            z_c_pu: C::from_polar(0.16, 88.57_f64.to_radians()),
        });
    }
    let line = tie();
    let ev = [NetEvent::Fault {
        t_s: 0.5,
        at: FaultAt::Branch {
            id: line.clone(),
            m: 0.9,
        },
        z_f_pu: C::default(),
        duration_s: None,
        clear: vec![(line.clone(), Ends::To, 0.95), (line, Ends::From, 1.45)],
    }];
    let r = Plant::new(&net, &pf, &d, 60.0)
        .unwrap_or_else(|e| panic!("{e}"))
        .run(&ev, &RunOptions::new(3.0, 0.005))
        .unwrap_or_else(|e| panic!("{kind:?}: {e}"));
    (net, pf, d, r)
}

fn tie() -> BranchId {
    BranchId {
        from: 7,
        to: 8,
        ckt: "2".into(),
    }
}

/// Kundur with four limited GFMs through the tie-line fault: the solution satisfies KCL at
/// every bus away from the faulted line, at every row. (With the relays of
/// `kundur-gfm-relays.toml` also opening 6-7 and 10-9, the CLI's run of this fault hands
/// thousands of stages to Newton's method, 1–5 iterations each; without them, as here,
/// Gauss–Seidel converges.)
#[test]
fn kundur_with_four_limited_gfms_runs_through_a_tie_line_fault() {
    for kind in [
        LimiterKind::Variable,
        LimiterKind::Adaptive,
        LimiterKind::Hybrid,
    ] {
        let (net, pf, d, r) = kundur_run(kind);
        assert!(r.trace.t.last().unwrap() >= &(3.0 - 1e-12));
        let (worst, scale) = worst_kcl_except(&net, &pf, &d, &r, &[7, 8], Some(&tie()));
        assert!(
            worst < 1e-10,
            "{kind:?}: KCL mismatch {worst:.3e} pu (largest current {scale:.3} pu)"
        );
        let i_th = LimiterSettings::table_one().i_th;
        let top = r.trace.i_pu.iter().fold(0.0_f64, |m, &i| m.max(i));
        assert!(
            top > i_th,
            "{kind:?}: largest current {top} pu, I_th {i_th} pu"
        );
    }
}
