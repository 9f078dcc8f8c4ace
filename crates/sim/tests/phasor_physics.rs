//! The phasor engine against theory: closed-form trajectories, energy conservation, small-
//! signal frequency, and RK4's order on the real model.

use std::f64::consts::FRAC_PI_2;

use gfmswing_model::{Event, System};
use gfmswing_params::Resolved;
use gfmswing_sim::{run_phasor, Solver, Trace};
use num_complex::Complex64;

fn system(text: &str) -> System {
    let r = Resolved::from_toml(&gfmswing_model::system::schema(), "test.toml", text).unwrap();
    System::from_resolved(&r).unwrap()
}

const J: Complex64 = Complex64 { re: 0.0, im: 1.0 };

fn polar(mag: f64, deg: f64) -> Complex64 {
    Complex64::from_polar(mag, deg.to_radians())
}

/// Table I written out here (docs/equations.md §2.1, default `zone_consistent` reading):
/// `(Z_tr, Z_l, Z_g)`, |E| = |V_g| = 1, I_th = 1, I_max = 1.2. The expected values below are
/// computed from these numbers and the paper's closed forms, not from the model's code.
fn table_one() -> (Complex64, Complex64, Complex64) {
    (polar(0.16, 88.57), polar(0.6, 84.29), polar(0.3, 84.29))
}
const I_TH: f64 = 1.0;
const I_MAX: f64 = 1.2;

/// The system under test is Table I (guards the hand-written constants above).
fn assert_is_table_one(sys: &System) {
    let (z_tr, z_l, z_g) = table_one();
    let n = sys.network;
    assert!((n.z_tr - z_tr).norm() + (n.z_line - z_l).norm() + (n.z_grid - z_g).norm() < 1e-15);
    assert!(n.v_grid == 1.0 && sys.e_ref_pu == 1.0);
    assert_eq!(
        sys.limiter.thresholds().unwrap_or((I_TH, I_MAX)),
        (I_TH, I_MAX)
    );
}

fn case_a_jump() -> [Event; 1] {
    [Event::PhaseJump {
        t_s: 1.0,
        jump_rad: -1.59,
    }]
}

fn run(sys: &System) -> Trace {
    run_phasor(
        sys,
        &case_a_jump(),
        &Solver {
            step_s: 0.001,
            t_end_s: 6.0,
        },
    )
    .unwrap()
}

/// Case A's phase jump, no limiter: at every simulated row the relay's (δ, Z_app) pair is
/// the network's, computed here from first principles — `I = (E − V_g∠−δ)/Z_Σ`,
/// `V_B = V_g∠−δ + (Z_l + Z_g) I` (bus B seen from the grid side, M2), `Z_app = V_B/I` —
/// and lies on paper eq. 13, `Z_app = (Z_g + Z_l − Z_Σ/2) − j (Z_Σ/2) cot(δ/2)`.
/// The engine builds V_B from the PCC side (`V_PCC − Z_tr I`), so the two agree only if
/// the current, the network and the bus-B bookkeeping are all right.
#[test]
fn unlimited_pairs_lie_on_eq13() {
    let sys = system("limiter.kind = 'none'\n");
    assert_is_table_one(&sys);
    let (z_tr, z_l, z_g) = table_one();
    let z_s = z_tr + z_l + z_g;
    let tr = run(&sys);
    let (mut worst_i, mut worst_kvl, mut worst_13) = (0.0_f64, 0.0_f64, 0.0_f64);
    for k in 0..tr.len() {
        let d = tr.delta[k];
        let v_g = Complex64::from_polar(1.0, -d);
        let i = (1.0 - v_g) / z_s;
        let z_app = (v_g + (z_l + z_g) * i) / i;
        let eq13 = (z_g + z_l - z_s / 2.0) - J * (z_s / 2.0) / (d / 2.0).tan();
        worst_i = worst_i.max((tr.i[k] - i).norm());
        worst_kvl = worst_kvl.max((tr.z_app(k) - z_app).norm() / z_app.norm());
        worst_13 = worst_13.max((tr.z_app(k) - eq13).norm() / eq13.norm());
    }
    let span = tr.delta.iter().fold(0.0_f64, |m, d| m.max(*d)).to_degrees();
    let low = tr.delta.iter().fold(9.0_f64, |m, d| m.min(*d)).to_degrees();
    eprintln!(
        "none: {} rows, δ in [{low:.2}°, {span:.1}°]: |ΔI| ≤ {worst_i:.1e}, |ΔZ|/|Z| ≤ \
         {worst_kvl:.1e} (circuit), {worst_13:.1e} (eq. 13)",
        tr.len()
    );
    assert!(span > 100.0, "a large swing was exercised ({span}°)");
    assert!(worst_i < 1e-12 && worst_kvl < 1e-12 && worst_13 < 1e-12);
}

/// Case A's phase jump, variable VI: at every simulated row the pair lies on the paper's
/// closed form, written out here. With |E| = |V_g| = 1, |ΔE| = |1 − e^{−jδ}| = 2 sin(δ/2)
/// and arg ΔE = π/2 − δ/2. Below I_th (|ΔE| ≤ I_th |Z_Σ|) eq. 13 holds. Above it, eq. 7–9
/// give `k_VI √(1+α²) = ΔV/((I_max − I_th) I_max)` with ΔV = |E| = 1 (so k′ = 1/0.24 for any
/// α), the VI angle equals φ, magnitudes add and `k′I² + (|Z_Σ| − k′I_th) I − |ΔE| = 0`
/// (DESIGN §3.2); the current angle is eq. 23, `θ_i = π/2 − δ/2 − φ`, and
/// `Z_app = (Z_l + Z_g) + (V_g/|I|)∠(−δ − θ_i)` (eq. 22). The engine solves the VI loop by
/// a safeguarded Newton iteration on the general circuit (M3), not by this quadratic.
#[test]
fn variable_vi_pairs_lie_on_eq22_with_the_quadratic_current() {
    let sys = system("limiter.kind = 'variable'\n");
    assert_is_table_one(&sys);
    let (z_tr, z_l, z_g) = table_one();
    let z_s = z_tr + z_l + z_g;
    let (zn, phi) = (z_s.norm(), z_s.arg());
    let kp = 1.0 / ((I_MAX - I_TH) * I_MAX);
    let tr = run(&sys);
    let (mut worst_i, mut worst_z, mut limited) = (0.0_f64, 0.0_f64, 0);
    for k in 0..tr.len() {
        let d = tr.delta[k];
        let de = 2.0 * (d / 2.0).sin().abs();
        let (i_mag, z_app) = if de <= I_TH * zn {
            let eq13 = (z_g + z_l - z_s / 2.0) - J * (z_s / 2.0) / (d / 2.0).tan();
            (de / zn, eq13)
        } else {
            limited += 1;
            let b = zn - kp * I_TH;
            let i = (-b + (b * b + 4.0 * kp * de).sqrt()) / (2.0 * kp);
            let theta_i = FRAC_PI_2 - d / 2.0 - phi;
            (i, z_l + z_g + Complex64::from_polar(1.0 / i, -d - theta_i))
        };
        worst_i = worst_i.max((tr.i[k].norm() - i_mag).abs());
        worst_z = worst_z.max((tr.z_app(k) - z_app).norm() / z_app.norm());
    }
    eprintln!(
        "variable: {} rows, VI acting on {limited}: ||I| − quadratic| ≤ {worst_i:.1e}, \
         |ΔZ|/|Z| ≤ {worst_z:.1e}",
        tr.len()
    );
    assert!(limited > 500, "the VI acted on {limited} rows");
    assert!(worst_i < 1e-12 && worst_z < 1e-12, "{worst_i} {worst_z}");
}

/// Adaptive VI. While the VI acts, eq. 22–23 hold exactly for the simulated current: the
/// point sits at the angle of eq. 24 on a circle about D of radius V_g/|I| — only |I| lags
/// I_max while the PI catches up. That lag — the distance to the settled closed form, the
/// eq. 24 arc `D + (V_g/I_max)∠(−δ/2 − π/2 + φ)` where |ΔE| > I_max|Z_Σ| (eq. 21) and
/// eq. 13 elsewhere, written out here — shrinks as the swing slows (larger H), as a PI
/// tracking a slower ramp should.
#[test]
fn adaptive_pairs_approach_the_arc_as_the_swing_slows() {
    let (z_tr, z_l, z_g) = table_one();
    let z_s = z_tr + z_l + z_g;
    let (zn, phi) = (z_s.norm(), z_s.arg());
    let d_c = z_l + z_g;
    let settled = |d: f64| {
        if 2.0 * (d / 2.0).sin().abs() <= I_MAX * zn {
            (z_g + z_l - z_s / 2.0) - J * (z_s / 2.0) / (d / 2.0).tan()
        } else {
            d_c + Complex64::from_polar(1.0 / I_MAX, -d / 2.0 - FRAC_PI_2 + phi)
        }
    };
    let mut lag = vec![];
    for h_s in [7.0, 40.0, 1000.0] {
        let sys = system(&format!(
            "limiter.kind = 'adaptive'\ncontrols.h_s = {h_s}\n"
        ));
        assert_is_table_one(&sys);
        let tr = run(&sys);
        let (mut acting, mut worst) = (0, 0.0_f64);
        for k in 0..tr.len() {
            // Skip the PI's response to the jump itself (a step, the same for every H).
            if tr.t[k] > 1.3 {
                worst = worst.max((tr.z_app(k) - settled(tr.delta[k])).norm());
            }
            if tr.z_vi[k].norm() > 0.0 {
                acting += 1;
                let rel = tr.z_app(k) - d_c;
                let want = Complex64::from_polar(
                    1.0 / tr.i[k].norm(),
                    -tr.delta[k] / 2.0 - FRAC_PI_2 + phi,
                );
                assert!(
                    (rel - want).norm() < 1e-9,
                    "H = {h_s}, t = {}: {rel} vs {want}",
                    tr.t[k]
                );
            }
        }
        assert!(acting > 300, "H = {h_s}: VI acted on {acting} rows");
        lag.push(worst);
    }
    eprintln!("adaptive: lag behind the settled closed form by H = 7, 40, 1000: {lag:?}");
    assert!(
        lag[0] > lag[1] && lag[1] > lag[2] && lag[2] < 3e-3,
        "lag by H: {lag:?}"
    );
}

/// Undamped classical SMIB on a lossless network conserves
/// `W = ω_n H Δω² − P_m δ − (E V/X) cos δ` (docs/equations.md M9).
#[test]
fn undamped_smib_conserves_energy() {
    let sys = system(
        "source.kind = 'sg'\nsource.sg.d_pu = 0.0\ncontrols.p0_pu = 0.5\nlimiter.kind = 'none'\n\
         [system]\nz_tr_angle_deg = 90.0\nz_line_angle_deg = 90.0\nz_grid_angle_deg = 90.0\n",
    );
    let ev = [Event::PhaseJump {
        t_s: 0.5,
        jump_rad: -0.8,
    }];
    let tr = run_phasor(
        &sys,
        &ev,
        &Solver {
            step_s: 0.001,
            t_end_s: 10.0,
        },
    )
    .unwrap();
    let x = sys.network.z_sigma().norm();
    let wn = sys.omega_n();
    let w = |k: usize| wn * 7.0 * tr.dw[k].powi(2) - 0.5 * tr.delta[k] - tr.delta[k].cos() / x;
    let k0 = tr.t.iter().rposition(|&t| t == 0.5).unwrap();
    let w0 = w(k0);
    let drift = (k0..tr.len())
        .map(|k| (w(k) - w0).abs())
        .fold(0.0, f64::max);
    let swing = tr.delta[k0..].iter().fold(0.0_f64, |m, d| m.max(*d))
        - tr.delta[k0..].iter().fold(9.0_f64, |m, d| m.min(*d));
    assert!(swing > 1.0, "a large swing ({swing} rad) was exercised");
    assert!(drift < 1e-9, "energy drift {drift}");
}

/// The small-signal oscillation of the APCL: simulated frequency = Im λ of the Jacobian of
/// the model's own rate function at the equilibrium, and of the closed form
/// `λ² + λ/(2H D_p) + ω_n K/(2H) = 0` with `K = dP/dδ`.
#[test]
fn small_signal_frequency_matches_jacobian_eigenvalue() {
    let sys = system("limiter.kind = 'none'\n");
    let c = sys.initial_conditions();
    let (d0, _) = sys.equilibrium(&c).unwrap();
    let apcl = sys.apcl;
    let f = |d: f64, dw: f64| {
        let (q, _) = sys.solve(d, &c, 0.0);
        let s = gfmswing_model::SwingState {
            delta: d,
            dw,
            p_meas: 0.0,
        };
        let r = apcl.rates(&s, q.p(), c.p0_pu, sys.omega_n(), 0.0);
        (r.delta, r.dw)
    };
    let h = 1e-7;
    let (a11, a21) = {
        let (p, q) = (f(d0 + h, 0.0), f(d0 - h, 0.0));
        ((p.0 - q.0) / (2.0 * h), (p.1 - q.1) / (2.0 * h))
    };
    let (a12, a22) = {
        let (p, q) = (f(d0, h), f(d0, -h));
        ((p.0 - q.0) / (2.0 * h), (p.1 - q.1) / (2.0 * h))
    };
    let (tr_a, det) = (a11 + a22, a11 * a22 - a12 * a21);
    let im = (det - tr_a * tr_a / 4.0).sqrt();
    // Closed form, from Table I by hand (eq. 28–30 with |E| = |V_g| = 1, no VI):
    // P(δ) = (cos φ − cos(φ + δ))/|Z_Σ|, so δ0 = arccos(cos φ − P0|Z_Σ|) − φ and
    // K = dP/dδ(δ0) = sin(φ + δ0)/|Z_Σ|.
    let (z_tr, z_l, z_g) = table_one();
    let z_s = z_tr + z_l + z_g;
    let (zn, phi) = (z_s.norm(), z_s.arg());
    let d0_cf = (phi.cos() - 0.45 * zn).acos() - phi;
    assert!((d0 - d0_cf).abs() < 1e-12, "δ0 {d0} vs {d0_cf}");
    let k = (phi + d0_cf).sin() / zn;
    let (hh, dp, wn) = (apcl.h_s, apcl.d_p, sys.omega_n());
    assert!(hh == 7.0 && dp == 0.05, "Case A's APCL");
    let im_cf = (wn * k / (2.0 * hh) - (1.0 / (4.0 * hh * dp)).powi(2)).sqrt();
    assert!((im - im_cf).abs() < 1e-6 * im_cf, "{im} vs {im_cf}");
    // Simulation: a 0.01 rad jump stays linear (and inside the Δω limit).
    let tr = run_phasor(
        &sys,
        &[Event::PhaseJump {
            t_s: 0.0,
            jump_rad: -0.01,
        }],
        &Solver {
            step_s: 0.001,
            t_end_s: 6.0,
        },
    )
    .unwrap();
    assert!(tr.dw.iter().all(|w| w.abs() < 0.01));
    let zc: Vec<f64> = (1..tr.len())
        .filter(|&k| tr.dw[k - 1] < 0.0 && tr.dw[k] >= 0.0)
        .map(|k| {
            tr.t[k - 1] + (tr.t[k] - tr.t[k - 1]) * (-tr.dw[k - 1]) / (tr.dw[k] - tr.dw[k - 1])
        })
        .collect();
    assert!(zc.len() >= 3, "{zc:?}");
    let period = (zc[zc.len() - 1] - zc[0]) / (zc.len() - 1) as f64;
    let w_sim = 2.0 * std::f64::consts::PI / period;
    eprintln!(
        "small signal: Jacobian {im:.6} rad/s, closed form {im_cf:.6} rad/s, simulated \
         {w_sim:.6} rad/s"
    );
    assert!(
        (w_sim - im_cf).abs() < 5e-3 * im_cf,
        "simulated {w_sim} rad/s vs closed form {im_cf} rad/s"
    );
}

/// RK4 on the real model (smooth case: no limiter, no Δω saturation): the error at t = 3 s
/// falls 16-fold per halving of the step.
#[test]
fn rk4_fourth_order_on_the_model() {
    let sys = system("limiter.kind = 'none'\ncontrols.dw_max_pu = 1.0\n");
    let ev = [Event::PhaseJump {
        t_s: 0.0,
        jump_rad: -0.5,
    }];
    let at = |h: f64| {
        let tr = run_phasor(
            &sys,
            &ev,
            &Solver {
                step_s: h,
                t_end_s: 3.0,
            },
        )
        .unwrap();
        *tr.delta.last().unwrap()
    };
    let reference = at(0.000_25);
    let e: Vec<f64> = [0.04, 0.02, 0.01]
        .iter()
        .map(|&h| (at(h) - reference).abs())
        .collect();
    let (r1, r2) = (e[0] / e[1], e[1] / e[2]);
    assert!(
        (r1 - 16.0).abs() < 2.5 && (r2 - 16.0).abs() < 2.5,
        "ratios {r1} {r2}, errors {e:?}"
    );
}

/// Case A's phase jump under each current-reference saturation and the hybrid limiter: at
/// every row where the limiter acts, the simulated (δ, Z_app) pair lies on the closed form
/// (docs/equations.md M46–M49) to 1e-9 pu; the limit is held exactly there.
#[test]
fn saturation_pairs_lie_on_closed_form_trajectory() {
    use gfmswing_theory::trajectory::z_app_closed_form;
    let ev = [Event::PhaseJump {
        t_s: 1.0,
        jump_rad: -1.59,
    }];
    for text in [
        "limiter.kind = 'sat_circular'",
        "limiter.kind = 'sat_d'",
        "limiter.kind = 'sat_q'",
        "limiter.kind = 'hybrid'\nlimiter.hybrid.i_sat_pu = 1.1",
    ] {
        let sys = system(text);
        let lim = sys.limiter;
        let i_lim = lim.saturation().unwrap().1;
        let tr = run_phasor(
            &sys,
            &ev,
            &Solver {
                step_s: 0.001,
                t_end_s: 6.0,
            },
        )
        .unwrap();
        let (mut acting, mut worst) = (0, 0.0_f64);
        for k in 0..tr.len() {
            let want = z_app_closed_form(&sys.network, sys.e_ref_pu, &lim, tr.delta[k]).unwrap();
            worst = worst.max((tr.z_app(k) - want).norm());
            if (tr.i[k].norm() - i_lim).abs() < 1e-12 {
                acting += 1;
            }
        }
        let span = tr.delta.iter().fold(0.0_f64, |m, d| m.max(*d)).to_degrees();
        assert!(worst < 1e-9, "{text}: worst |ΔZ| = {worst}");
        assert!(
            acting > 200,
            "{text}: the limit held on {acting} rows (δ up to {span:.0}°)"
        );
    }
}
