//! The EMT model with current-reference saturation (docs/equations.md §3.4) against its
//! quasi-static reading (M41–M44).

use gfmswing_model::emt::{EmtModel, EmtOutputs, EmtParams, EmtState, N};
use gfmswing_model::{Conditions, CurrentLimiter, Event, Fault, FaultSite, System, Thevenin};
use gfmswing_params::Resolved;
use gfmswing_sim::{rk4_step, run_emt, run_phasor, EmtSolver, Solver};
use num_complex::Complex64;

fn system(text: &str) -> System {
    let r = Resolved::from_toml(&gfmswing_model::system::schema(), "t.toml", text).unwrap();
    System::from_resolved(&r).unwrap()
}

/// Run the EMT model with δ frozen (the quasi-static premise) at `delta` under `fault`, from
/// Case A's steady state, for `t` seconds; returns the final state and outputs (GFM frame
/// for the phasors returned alongside: `(i_o, v_o, i_f)`). With `settles`, every non-swing
/// derivative must then be below 1e-6. `each` sees the time and state after every step.
fn settle_frozen(
    sys: &System,
    delta: f64,
    fault: Option<Fault>,
    t: f64,
    settles: bool,
    each: &mut dyn FnMut(f64, &EmtState),
) -> (EmtState, EmtOutputs, [Complex64; 3]) {
    let m = EmtModel {
        sys: *sys,
        p: EmtParams::default(),
    };
    let c0 = sys.initial_conditions();
    let (d0, x0) = sys.equilibrium(&c0).unwrap();
    let mut s = m.initial_state(d0, x0);
    s.swing.delta = delta;
    if let Some(f) = fault {
        m.on_fault_applied(&mut s, &f);
    }
    let net = gfmswing_model::emt::EmtNet {
        v_grid: Complex64::new(sys.network.v_grid, 0.0),
        p0_pu: c0.p0_pu,
        fault,
    };
    let h = 5e-5;
    let mut x = s.to_array();
    for k in 1..=(t / h).round() as usize {
        x = rk4_step(&x, h, &mut |a: &[f64; N]| {
            let mut d = m.rates(&EmtState::from_array(a), &net).0;
            d.swing = Default::default();
            d.to_array()
        });
        each(k as f64 * h, &EmtState::from_array(&x));
    }
    let s = EmtState::from_array(&x);
    let (d, out) = m.rates(&s, &net);
    let worst = d
        .to_array()
        .iter()
        .skip(3)
        .fold(0.0_f64, |a, v| a.max(v.abs()));
    if settles {
        assert!(worst < 1e-6, "not settled: largest derivative {worst}");
    }
    let back = Complex64::from_polar(1.0, -delta);
    (s, out, [out.i_src * back, s.v_o * back, s.i_f * back])
}

fn conditions(sys: &System, fault: Option<Fault>) -> Conditions {
    Conditions {
        fault,
        ..sys.initial_conditions()
    }
}

/// A bolted PCC fault (held 1 s) under each limiter: the EMT current settles at the limit
/// (I_max; hybrid: I_sat = 1.1 below the VI's own 1.2, or 1.2 by the VI when I_sat = I_max).
/// The capacitor is shorted (v_o = 0), so the output current is the filter current, whose
/// reference has exactly the limit's magnitude; what remains is the current PI's integral
/// transient, decaying with k_pc/k_ic = 89 ms (≈ e^{−11} of a < 1 pu initial error after
/// 1 s): tolerance 1e-4 relative. The phasor engine holds the limit exactly.
#[test]
fn bolted_pcc_fault_held_at_the_limit() {
    for (text, want) in [
        ("limiter.kind = 'sat_circular'", 1.2),
        ("limiter.kind = 'sat_d'", 1.2),
        ("limiter.kind = 'sat_q'", 1.2),
        (
            "limiter.kind = 'hybrid'\nlimiter.hybrid.i_sat_pu = 1.1",
            1.1,
        ),
        ("limiter.kind = 'hybrid'", 1.2),
    ] {
        let sys = system(text);
        let ev = [Event::Fault {
            t_s: 0.5,
            duration_s: 1.0,
            site: FaultSite::Pcc,
            r_f_pu: 0.0,
        }];
        let tr = run_emt(
            &sys,
            &EmtParams::default(),
            &ev,
            &EmtSolver {
                step_s: 1e-4,
                t_end_s: 1.49,
                record_every: 10,
            },
        )
        .unwrap();
        let i_end = tr.i.last().unwrap().norm();
        eprintln!("{text}: EMT |i| at the end of the fault {i_end:.8}");
        assert!(
            (i_end - want).abs() < 1e-4 * want,
            "{text}: current at the end of the fault {i_end}"
        );
        let p = run_phasor(
            &sys,
            &ev,
            &Solver {
                step_s: 1e-3,
                t_end_s: 1.49,
            },
        )
        .unwrap();
        let tol = if want == 1.2 && text.contains("hybrid") {
            1e-7 // the VI's own limit behind Z_th = 0 (M3's solver)
        } else {
            1e-12
        };
        assert!((p.i.last().unwrap().norm() - want).abs() < tol);
    }
}

/// The capacitor seen from the filter current: `V_pcc = (V_th + Z i_f)/(1 + j c_f Z)`.
fn through_capacitor(th: Thevenin, cf: f64) -> Thevenin {
    let k = Complex64::new(1.0, cf * th.z.re) + Complex64::new(-cf * th.z.im, 0.0);
    Thevenin {
        v: th.v / k,
        z: th.z / k,
    }
}

/// EMT steady state (δ frozen, 3 s from Case A's state) at limited operating points — the
/// healthy network at δ = 120° and 180°, a bolted line fault at m = 0.5 and one at m = 0.2
/// through 0.05 pu — against the quasi-static reading:
/// * saturations: the EMT limits the *filter* current, so with the capacitor folded into the
///   network seen by i_f (`through_capacitor`) M41–M42 give the EMT state to 1e-6 (measured
///   ≤ 2e-8); against the capacitor-free QS point of the phasor model the network current
///   differs by the capacitor's share, measured ≤ 1.25·c_f|v_o|, asserted < 2·c_f|v_o|
///   (≤ 0.25 pu at δ = 180°, ≤ 0.1 pu elsewhere);
/// * hybrid (I_sat = 1.03, settled over 10 s): the EMT state satisfies M43 with the capacitor
///   (|i_f| = I_sat, `E − Z_VI(|i_o|) i_o − v_o = R_s i_f` with R_s real ≥ 0) to 1e-6; against
///   the capacitor-free QS the difference is amplified by the VI: |i_o| exceeds I_sat by about
///   the capacitor's share, and Z_VI grows by k_VI√(1+α²) ≈ 4.2 pu per pu of it (α = 11.3), so
///   the network current differs by up to 7.4·c_f|v_o| (0.27 pu on the bolted line fault);
///   asserted < 10·c_f|v_o|.
///   (With I_sat = 1.1 at δ = 120° the QS VI current, 1.1175, saturates while the EMT's
///   filter current, 1.098 — the capacitor's share taken off — does not: near I_sat the two
///   readings may disagree on whether the saturation acts);
/// * hybrid (I_sat = I_max): the VI keeps the current below I_sat at these points, the loops
///   hold the PCC voltage and the EMT equals the QS point to 1e-9.
#[test]
fn frozen_delta_steady_state_matches_quasi_static() {
    let cf = EmtParams::default().cf_pu;
    let j = Complex64::new(0.0, 1.0);
    let line = |m: f64, r: f64| {
        Some(Fault {
            site: FaultSite::Line { m },
            r_f_pu: r,
        })
    };
    let points = [
        (120.0, None),
        (180.0, None),
        (30.0, line(0.5, 0.0)),
        (30.0, line(0.2, 0.05)),
    ];
    for text in [
        "limiter.kind = 'sat_circular'",
        "limiter.kind = 'sat_d'",
        "limiter.kind = 'sat_q'",
        "limiter.kind = 'hybrid'\nlimiter.hybrid.i_sat_pu = 1.03",
        "limiter.kind = 'hybrid'",
    ] {
        let sys = system(text);
        let lim = sys.limiter;
        let (worst_exact, mut worst_ratio) = (std::cell::Cell::new(0.0_f64), 0.0_f64);
        for (deg, fault) in points {
            // q-priority's saturated equilibrium on a strongly inductive network is unstable
            // in the EMT, a known defect (see `q_priority_settles_on_an_inductive_network`,
            // ignored, and `q_priority_stays_bounded_on_an_inductive_network`).
            if text.contains("sat_q") && (deg == 180.0 || fault == line(0.5, 0.0)) {
                continue;
            }
            let delta = f64::to_radians(deg);
            let t_settle = if text.contains("1.03") { 10.0 } else { 3.0 };
            let (_, _, [i_o, v_o, i_f]) =
                settle_frozen(&sys, delta, fault, t_settle, true, &mut |_, _| {});
            let th = sys.thevenin_at(delta, &conditions(&sys, fault));
            let q = lim.settled(sys.e_ref(), th);
            let d_net = (i_o - q.i).norm();
            let cap = cf * v_o.norm();
            let ctx = format!("{text} at δ = {deg}°, {fault:?}");
            if matches!(lim, CurrentLimiter::Hybrid { i_sat, i_max, .. } if i_sat == i_max) {
                assert!(q.i.norm() < 1.2 - 1e-3, "{ctx}: not meant to saturate");
                assert!(
                    d_net < 1e-9 && (v_o - q.v_pcc).norm() < 1e-9,
                    "{ctx}: {d_net}"
                );
                continue;
            }
            let i_lim = lim.saturation().unwrap().1;
            assert!(
                (i_f.norm() - i_lim).abs() < 1e-6,
                "{ctx}: |i_f| = {}",
                i_f.norm()
            );
            // Hybrid: the VI acts on |i_o|, the saturation on i_f (see above).
            let k_tol = if lim.fixed_vi().is_some() { 10.0 } else { 2.0 };
            assert!(
                d_net < k_tol * cap,
                "{ctx}: |Δi| = {d_net}, c_f|v_o| = {cap}"
            );
            worst_ratio = worst_ratio.max(d_net / cap);
            if let Some((i_th, alpha, k)) = lim.fixed_vi() {
                // M43 with the capacitor: E − Z_VI(|i_o|) i_o − v_o = R_s i_f, R_s ≥ 0 real.
                let z_vi = gfmswing_model::vi_impedance(k, alpha, i_o.norm(), i_th);
                let r_s = (sys.e_ref() - z_vi * i_o - v_o) / i_f;
                let kvl = (v_o - th.v - th.z * i_o).norm() + (i_f - i_o - j * cf * v_o).norm();
                assert!(
                    r_s.im.abs() < 1e-6 && r_s.re > 0.0 && kvl < 1e-6,
                    "{ctx}: R_s = {r_s}"
                );
                worst_exact.set(worst_exact.get().max(r_s.im.abs()).max(kvl));
                continue;
            }
            let qc = lim.settled(sys.e_ref(), through_capacitor(th, cf));
            let e = (i_f - qc.i)
                .norm()
                .max((v_o - qc.v_pcc).norm())
                .max((i_o - (qc.i - j * cf * qc.v_pcc)).norm());
            assert!(e < 1e-6, "{ctx}: capacitor-aware QS off by {e}");
            worst_exact.set(worst_exact.get().max(e));
        }
        eprintln!(
            "{text}: EMT vs capacitor-aware QS ≤ {:.1e}, vs QS ≤ {worst_ratio:.2}·c_f|v_o|",
            worst_exact.get()
        );
    }
}

/// The two strongly inductive operating points where the q-priority saturation is known not
/// to settle in the EMT: a bolted line fault at m = 0.5 (δ frozen at 30°; Z_th ≈ 0.46 pu,
/// 86°) and the healthy network at δ = 180°.
fn q_priority_inductive_points() -> [(f64, Option<Fault>); 2] {
    [
        (
            30.0,
            Some(Fault {
                site: FaultSite::Line { m: 0.5 },
                r_f_pu: 0.0,
            }),
        ),
        (180.0, None),
    ]
}

/// **Known defect** (docs/equations.md M42, "EMT finding"). What q-priority saturation should
/// do on a strongly inductive network, and does for the other limiters at the same points
/// (`frozen_delta_steady_state_matches_quasi_static`): settle, with every non-swing
/// derivative < 1e-6 after 3 s, the filter current at exactly I_max (to 1e-6), and the EMT
/// state on the quasi-static rest point of M42 with the capacitor folded into the network
/// (to 1e-6). Today it does not: the QS rest point puts almost all the current on q
/// (I ≈ 0.09 − j1.20) and the d channel at its small remaining limit √(I_max² − I_q²); the
/// free q loop then sees the network through that limit, a gain `dV_q/dI_q ≈ R − X I_q/I_d`
/// of ≈ 6 pu instead of ≈ R, and the EMT keeps a bounded oscillation about the rest point
/// (|i_f| between ≈ 1.16 and 1.22 pu; in i_d ≈ 0.02 pu at 317 Hz and 635 Hz on the fault,
/// at 575 Hz at δ = 180°, from a DFT over the fourth second), independent of the step
/// (50 µs or 10 µs) and of the anti-windup gain (0.1–5). Run with `--ignored`: it fails
/// until the q-priority limiter (or its loop gains) is fixed.
#[test]
#[ignore = "known defect: q-priority EMT limit cycle on an inductive fault, see docs/equations.md M42 (EMT finding)"]
fn q_priority_settles_on_an_inductive_network() {
    let sys = system("limiter.kind = 'sat_q'\n");
    let cf = EmtParams::default().cf_pu;
    let j = Complex64::new(0.0, 1.0);
    for (deg, fault) in q_priority_inductive_points() {
        let delta = f64::to_radians(deg);
        let (_, _, [i_o, v_o, i_f]) = settle_frozen(&sys, delta, fault, 3.0, true, &mut |_, _| {});
        assert!(
            (i_f.norm() - 1.2).abs() < 1e-6,
            "δ = {deg}°: |i_f| = {}",
            i_f.norm()
        );
        let th = sys.thevenin_at(delta, &conditions(&sys, fault));
        let qc = sys.limiter.settled(sys.e_ref(), through_capacitor(th, cf));
        let e = (i_f - qc.i)
            .norm()
            .max((v_o - qc.v_pcc).norm())
            .max((i_o - (qc.i - j * cf * qc.v_pcc)).norm());
        assert!(e < 1e-6, "δ = {deg}°: capacitor-aware QS off by {e}");
    }
}

/// What must hold for q-priority on the same strongly inductive points even with the known
/// limit cycle (see `q_priority_settles_on_an_inductive_network`): over the fourth second of
/// a δ-frozen run the state stays finite, the filter current — the one the saturation
/// clips — stays within 5 % of I_max (the clipped reference is ≤ I_max; the rest is the
/// current loop's tracking error; measured ≤ 2.1 %), the PCC voltage stays below E_ref
/// (measured ≤ 0.78 pu), and the oscillation is centred on the quasi-static rest point
/// (capacitor-aware M42): its time-mean filter current within 0.05 pu of it (measured
/// 0.022 pu on the fault, 0.009 pu at 180°). It does not assert that the cycle exists.
#[test]
fn q_priority_stays_bounded_on_an_inductive_network() {
    let sys = system("limiter.kind = 'sat_q'\n");
    let cf = EmtParams::default().cf_pu;
    for (deg, fault) in q_priority_inductive_points() {
        let delta = f64::to_radians(deg);
        let back = Complex64::from_polar(1.0, -delta);
        let (mut i_f, mut v_max, mut finite) = (vec![], 0.0_f64, true);
        settle_frozen(&sys, delta, fault, 4.0, false, &mut |t, s| {
            finite &= s.to_array().iter().all(|v| v.is_finite());
            if t > 3.0 {
                i_f.push(s.i_f * back);
                v_max = v_max.max(s.v_o.norm());
            }
        });
        let peak = i_f.iter().map(|i| i.norm()).fold(0.0, f64::max);
        let mean = i_f.iter().sum::<Complex64>() / i_f.len() as f64;
        let th = sys.thevenin_at(delta, &conditions(&sys, fault));
        let qc = sys.limiter.settled(sys.e_ref(), through_capacitor(th, cf));
        let off = (mean - qc.i).norm();
        eprintln!(
            "sat_q at δ = {deg}°, {fault:?}: max |i_f| = {peak:.4} ({:+.2} % of I_max), \
             max |v_o| = {v_max:.3}, mean i_f − QS = {off:.4} pu",
            100.0 * (peak / 1.2 - 1.0)
        );
        assert!(finite, "δ = {deg}°: diverged");
        assert!(peak < 1.05 * 1.2, "δ = {deg}°: |i_f| reached {peak}");
        assert!(v_max < 1.0, "δ = {deg}°: |v_o| reached {v_max}");
        assert!(
            off < 0.05,
            "δ = {deg}°: mean i_f {} pu from the QS point",
            off
        );
    }
}
