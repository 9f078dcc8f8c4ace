//! Is a fixed RK4 step stable for the model it integrates? (docs/equations.md §8.3)
//!
//! Near an equilibrium `x*` the model is `dx/dt ≈ J (x − x*)`, and one classical RK4 step of
//! length h maps the deviation through the step matrix
//! `R(hJ) = I + hJ + (hJ)²/2 + (hJ)³/6 + (hJ)⁴/24` (the stability polynomial of RK4 applied to
//! J). The exact map is `exp(hJ)`, which grows by `e^{hα}` per step, α = max Re λ(J)
//! (α ≤ 0 at a stable equilibrium; α > 0 is the model's own, physical, instability, such as
//! an oscillatory P-filter loop). The fixed step is numerically unstable when `R(hJ)` grows
//! faster than that: `ρ(R(hJ)) > e^{h·max(α, 0)}`, a mode that the model damps (or grows
//! slowly) amplified at every step — what a small H, D_p or P-filter constant causes. The
//! check needs no eigenvalues: `ρ` is read off repeated squaring (Gelfand's formula), α
//! from `ρ(R(sJ))` at a step s with `s‖J‖∞ ≤ 0.5` (where R matches exp to 3e-4), and the
//! largest stable step by bisection on h.

use gfmswing_model::emt::{EmtModel, EmtNet, EmtParams, EmtState, N as EMT_N};
use gfmswing_model::{conditions_at, Conditions, Event, System};
use num_complex::Complex64;

/// Relative finite-difference step of [`jacobian`].
const FD_STEP: f64 = 1e-6;
/// `ρ` above `1 + GROWTH_TOL` counts as growth: far above the finite-difference error of the
/// Jacobian (≈1e-9 relative) and the polynomial growth that a Jordan block at ρ = 1 (a held
/// state) shows after [`SQUARINGS`] squarings (≈ p·ln k / k with k = 2²⁴).
pub const GROWTH_TOL: f64 = 1e-4;
/// Number of squarings in [`spectral_radius`]: `ρ ≈ ‖M^k‖^{1/k}`, k = 2²⁴.
const SQUARINGS: u32 = 24;

/// The Jacobian `∂f/∂x` at `x` by central differences (one-sided near a bound of `b`, so
/// that no evaluation leaves the bounds). A state *on* a bound (a limited integrator held at
/// its limit, like the adaptive VI's PI at 0 below I_max) is held there by the clamp for
/// small deviations and is not differentiable: its row and column are left zero (a mode at
/// λ = 0 that RK4 keeps at R = 1).
pub fn jacobian<const N: usize>(
    x: &[f64; N],
    b: &[(f64, f64); N],
    f: &mut impl FnMut(&[f64; N]) -> [f64; N],
) -> [[f64; N]; N] {
    let mut j = [[0.0; N]; N];
    for k in 0..N {
        let e = FD_STEP * x[k].abs().max(1.0);
        let (lo, hi) = b[k];
        if x[k] == lo || x[k] == hi {
            continue;
        }
        let (up, down) = (x[k] + e <= hi, x[k] - e >= lo);
        let (a, c) = match (up, down) {
            (true, true) => (x[k] + e, x[k] - e),
            (true, false) => (x[k] + e, x[k]),
            (false, true) => (x[k], x[k] - e),
            (false, false) => continue,
        };
        let (mut xa, mut xc) = (*x, *x);
        xa[k] = a;
        xc[k] = c;
        let (fa, fc) = (f(&xa), f(&xc));
        for i in 0..N {
            j[i][k] = (fa[i] - fc[i]) / (a - c);
        }
    }
    for (k, (lo, hi)) in b.iter().enumerate() {
        if x[k] == *lo || x[k] == *hi {
            j[k] = [0.0; N];
        }
    }
    j
}

fn mat_mul<const N: usize>(a: &[[f64; N]; N], b: &[[f64; N]; N]) -> [[f64; N]; N] {
    let mut o = [[0.0; N]; N];
    for i in 0..N {
        for k in 0..N {
            let aik = a[i][k];
            if aik != 0.0 {
                for j in 0..N {
                    o[i][j] += aik * b[k][j];
                }
            }
        }
    }
    o
}

/// RK4's step matrix `R(hJ) = I + hJ(I + hJ/2 (I + hJ/3 (I + hJ/4)))`.
pub fn rk4_step_matrix<const N: usize>(j: &[[f64; N]; N], h: f64) -> [[f64; N]; N] {
    let mut m = [[0.0; N]; N];
    for (i, row) in m.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for d in [4.0, 3.0, 2.0, 1.0] {
        let mut hj = *j;
        for row in hj.iter_mut() {
            for v in row.iter_mut() {
                *v *= h / d;
            }
        }
        m = mat_mul(&hj, &m);
        for (i, row) in m.iter_mut().enumerate() {
            row[i] += 1.0;
        }
    }
    m
}

/// RK4's amplification factor of one linear mode, `|R(z)|` with `z = hλ`.
pub fn rk4_amplification(z: Complex64) -> f64 {
    (1.0 + z * (1.0 + z / 2.0 * (1.0 + z / 3.0 * (1.0 + z / 4.0)))).norm()
}

/// The spectral radius of `m` by Gelfand's formula `ρ = lim ‖M^k‖^{1/k}`, with `k = 2²⁴`
/// reached by squaring (rescaled at every squaring, so nothing overflows).
pub fn spectral_radius<const N: usize>(m: &[[f64; N]; N]) -> f64 {
    // An entry not finite (a rate at 1e-300 s of inertia times a step overflows): nothing
    // bounds the growth. (The max-norm below skips NaN, and an all-NaN matrix read as 0.)
    if m.iter().flatten().any(|v| !v.is_finite()) {
        return f64::INFINITY;
    }
    let norm = |a: &[[f64; N]; N]| a.iter().flatten().fold(0.0_f64, |s, v| s.max(v.abs()));
    let n0 = norm(m);
    if n0 == 0.0 || !n0.is_finite() {
        return if n0 == 0.0 { 0.0 } else { f64::INFINITY };
    }
    let mut b = *m;
    for row in b.iter_mut() {
        for v in row.iter_mut() {
            *v /= n0;
        }
    }
    // M^(2^i) = exp(log_c) · B, ‖B‖ = 1.
    let mut log_c = n0.ln();
    for _ in 0..SQUARINGS {
        let sq = mat_mul(&b, &b);
        let n = norm(&sq);
        if n == 0.0 {
            return 0.0;
        }
        log_c = 2.0 * log_c + n.ln();
        for (row, src) in b.iter_mut().zip(sq.iter()) {
            for (v, s) in row.iter_mut().zip(src) {
                *v = s / n;
            }
        }
    }
    (log_c / f64::from(2u32).powi(SQUARINGS as i32)).exp()
}

/// The fixed step amplifies a mode of the linearised model at an operating point.
#[derive(Debug, Clone, PartialEq)]
pub struct UnstableStep {
    /// Which operating point: "the pre-event equilibrium", "the equilibrium after t = 8 s".
    pub at: String,
    /// `ρ(R(hJ))`: the growth per step of the fastest-growing deviation.
    pub growth: f64,
    /// α = max Re λ(J) (s⁻¹), the model's own growth rate (≤ 0 at a stable equilibrium).
    pub model_rate: f64,
    /// The largest step with `ρ(R(hJ)) ≤ e^{h·max(α,0)}·(1 + GROWTH_TOL)` (bisection to
    /// 0.1 %); `None` when even `h·10⁻⁶` is too large.
    pub h_max: Option<f64>,
}

fn growth<const N: usize>(j: &[[f64; N]; N], h: f64) -> f64 {
    spectral_radius(&rk4_step_matrix(j, h))
}

/// α = max Re λ(J) from `ρ(R(sJ)) ≈ e^{sα}` at `s‖J‖∞ ≤ 0.5` (and s ≤ `h`).
fn model_rate<const N: usize>(j: &[[f64; N]; N], h: f64) -> f64 {
    let norm = j
        .iter()
        .map(|row| row.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0_f64, f64::max);
    if norm == 0.0 {
        return 0.0;
    }
    let s = h.min(0.5 / norm);
    growth(j, s).ln() / s
}

/// Check step `h` against the Jacobian `j` of one operating point.
fn check_point<const N: usize>(j: &[[f64; N]; N], h: f64, at: String) -> Option<UnstableStep> {
    let alpha = model_rate(j, h);
    let ok = |step: f64| growth(j, step) <= (step * alpha.max(0.0)).exp() * (1.0 + GROWTH_TOL);
    if ok(h) {
        return None;
    }
    let (mut lo, mut hi) = (h * 1e-6, h);
    let h_max = if !ok(lo) {
        None
    } else {
        while hi - lo > 1e-3 * lo {
            let m = 0.5 * (lo + hi);
            if ok(m) {
                lo = m;
            } else {
                hi = m;
            }
        }
        Some(lo)
    };
    Some(UnstableStep {
        at,
        growth: growth(j, h),
        model_rate: alpha,
        h_max,
    })
}

/// The distinct operating points of a run: the conditions before the first event and after
/// each event breakpoint, each with a label.
fn operating_points(sys: &System, events: &[Event]) -> Vec<(Conditions, String)> {
    let c0 = sys.initial_conditions();
    let mut pts = vec![(c0, "the pre-event equilibrium".to_string())];
    let mut ts: Vec<f64> = events.iter().flat_map(|e| e.breakpoints()).collect();
    ts.sort_by(f64::total_cmp);
    for t in ts {
        let c = conditions_at(events, t, c0.p0_pu, c0.v_grid_pu);
        if !pts.iter().any(|(p, _)| *p == c) {
            pts.push((
                c,
                format!("the equilibrium of the conditions after t = {t} s"),
            ));
        }
    }
    pts
}

/// The phasor engine's fixed step `h` at every equilibrium the run's conditions have (those
/// without one, such as most faults, are skipped; the per-step δ invariant of the engine
/// covers the transient). The first operating point where the step is unstable, if any.
pub fn phasor_step_check(sys: &System, events: &[Event], h: f64) -> Option<UnstableStep> {
    let b = crate::phasor::bounds(sys);
    for (c, at) in operating_points(sys, events) {
        let Some((d, x_pi)) = sys.equilibrium(&c) else {
            continue;
        };
        let net = sys.prepare(&c);
        let (q, _) = sys.solve(d, &c, x_pi);
        let x = [d, 0.0, q.p(), x_pi];
        let j = jacobian(&x, &b, &mut |s: &[f64; 4]| {
            crate::phasor::rates(sys, &net, &c, s)
        });
        if let Some(u) = check_point(&j, h, at) {
            return Some(u);
        }
    }
    None
}

/// The EMT engine's fixed step `h` at its pre-event steady state (the quasi-static
/// equilibrium, which is the EMT model's exact steady state).
pub fn emt_step_check(sys: &System, params: &EmtParams, h: f64) -> Option<UnstableStep> {
    let c = sys.initial_conditions();
    let (d, x_pi) = sys.equilibrium(&c)?;
    let model = EmtModel {
        sys: *sys,
        p: *params,
    };
    let net = EmtNet {
        v_grid: Complex64::from_polar(c.v_grid_pu, 0.0),
        p0_pu: c.p0_pu,
        fault: None,
    };
    let x = model.initial_state(d, x_pi).to_array();
    let b = crate::emt::bounds(sys);
    let j = jacobian(&x, &b, &mut |a: &[f64; EMT_N]| {
        model.rates(&EmtState::from_array(a), &net).0.to_array()
    });
    check_point(&j, h, "the pre-event steady state".to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// |R(z)| at hand-computed points: R(−1) = 1 − 1 + 1/2 − 1/6 + 1/24 = 0.375; R(−2) =
    /// 1 − 2 + 2 − 4/3 + 2/3 = 1/3; on the negative real axis the region ends where
    /// R = −1, at z = −2.785293563 (the textbook value).
    #[test]
    fn amplification_by_hand() {
        let r = |x: f64| rk4_amplification(Complex64::new(x, 0.0));
        assert!((r(-1.0) - 0.375).abs() < 1e-15);
        assert!((r(-2.0) - 1.0 / 3.0).abs() < 1e-15);
        assert!((r(-2.785293563) - 1.0).abs() < 1e-8);
        assert!(r(-2.80) > 1.0 && r(-2.77) < 1.0);
    }

    /// The step matrix of a diagonal J is R(hλ) on the diagonal; its spectral radius is the
    /// largest |R(hλ)|.
    #[test]
    fn step_matrix_of_a_diagonal_jacobian() {
        let j = [[-1000.0, 0.0], [0.0, -2.0]];
        let m = rk4_step_matrix(&j, 0.003);
        let r = |z: f64| 1.0 + z + z * z / 2.0 + z.powi(3) / 6.0 + z.powi(4) / 24.0;
        assert!((m[0][0] - r(-3.0)).abs() < 1e-12, "{}", m[0][0]);
        assert!((m[1][1] - r(-0.006)).abs() < 1e-15);
        assert_eq!(m[0][1], 0.0);
        let rho = spectral_radius(&m);
        assert!(
            (rho - r(-3.0).abs()).abs() < 1e-9,
            "{rho} vs {}",
            r(-3.0).abs()
        );
    }

    /// A non-normal matrix (eigenvalues 0.5 and −0.9 hidden by a large off-diagonal term,
    /// ‖M‖ = 100): the spectral radius is 0.9, not the norm.
    #[test]
    fn spectral_radius_of_a_non_normal_matrix() {
        let m = [[0.5, 100.0], [0.0, -0.9]];
        assert!((spectral_radius(&m) - 0.9).abs() < 1e-6);
        // Overflowed entries bound nothing (an all-NaN matrix was read as radius 0).
        assert_eq!(spectral_radius(&[[f64::NAN; 2]; 2]), f64::INFINITY);
        assert_eq!(
            spectral_radius(&[[0.5, f64::NAN], [0.0, 0.1]]),
            f64::INFINITY
        );
        // A rotation: ρ = 1 exactly, read to the max-element norm's constant, ln(N)/k ≈ 4e-8
        // for N = 2, k = 2²⁴; a Jordan block at 1 stays within GROWTH_TOL.
        let (c, s) = (0.3f64.cos(), 0.3f64.sin());
        let rot = spectral_radius(&[[c, -s], [s, c]]);
        assert!((rot - 1.0).abs() < 1e-7, "{rot}");
        let jb = spectral_radius(&[[1.0, 1.0], [0.0, 1.0]]);
        assert!((1.0..1.0 + GROWTH_TOL).contains(&jb), "{jb}");
    }

    /// The Jacobian of a linear system is its matrix, also one-sided at a bound.
    #[test]
    fn jacobian_of_a_linear_system() {
        let a = [[-3.0, 2.0], [0.5, -7.0]];
        let mut f = |x: &[f64; 2]| {
            [
                a[0][0] * x[0] + a[0][1] * x[1],
                a[1][0] * x[0] + a[1][1] * x[1],
            ]
        };
        let free = (f64::NEG_INFINITY, f64::INFINITY);
        for b in [[free, free], [(-1e-7, 1.0), free]] {
            let j = jacobian(&[0.0, 0.4], &b, &mut f);
            for i in 0..2 {
                for k in 0..2 {
                    assert!((j[i][k] - a[i][k]).abs() < 1e-8, "{j:?}");
                }
            }
        }
        // On the bound: held, its row and column zero.
        let j = jacobian(&[0.0, 0.4], &[(0.0, 1.0), free], &mut f);
        assert_eq!([j[0][0], j[0][1], j[1][0]], [0.0; 3]);
        assert!((j[1][1] - a[1][1]).abs() < 1e-8);
    }

    /// The largest stable step of a single mode λ = −1000 s⁻¹ is 2.785293563/1000 s.
    #[test]
    fn largest_stable_step_of_one_mode() {
        let j = [[-1000.0]];
        let u = check_point(&j, 0.004, "here".into()).expect("h·λ = −4 is unstable");
        assert!((u.growth - rk4_amplification(Complex64::new(-4.0, 0.0))).abs() < 1e-9);
        let h = u.h_max.unwrap();
        assert!((h - 2.785293563e-3).abs() < 3e-3 * 2.785e-3, "{h}");
        assert!(check_point(&j, 0.0027, "here".into()).is_none());
        assert!((u.model_rate + 1000.0).abs() < 1.0, "{}", u.model_rate);
    }

    /// A mode the model itself grows (α > 0: a physical instability, like an oscillatory
    /// P-filter loop) is not the step's fault: RK4 follows it (|R(hλ)| ≈ e^{hα}). With a
    /// fast damped mode beside it, the fast one is still caught.
    #[test]
    fn a_growing_model_is_physics_not_a_bad_step() {
        // λ = 2 ± 5j (a growing oscillation) as a real 2×2 block.
        let j = [[2.0, -5.0, 0.0], [5.0, 2.0, 0.0], [0.0, 0.0, -1000.0]];
        assert!(check_point(&j, 0.002, "here".into()).is_none());
        let u = check_point(&j, 0.004, "here".into()).expect("−1000 s⁻¹ at 4 ms");
        assert!((u.model_rate - 2.0).abs() < 0.01, "{}", u.model_rate);
        assert!(
            (u.h_max.unwrap() - 2.785e-3).abs() < 0.01 * 2.785e-3,
            "{u:?}"
        );
    }
}
