//! Active power control loop (APCL) of the GFM inverter, and the classical synchronous
//! machine it emulates (docs/equations.md §4).

use crate::blocks::{limited_integrator, low_pass};

/// APCL parameters (paper eq. 25–26).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Apcl {
    /// Inertia constant H.
    pub h_s: f64,
    /// Droop/damping coefficient D_p (the damping term is (ω − ω0)/D_p).
    pub d_p: f64,
    /// Active power set-point P0.
    pub p0_pu: f64,
    /// Frequency set-point ω0.
    pub omega0_pu: f64,
    /// Limit on ω − ω0 (limited integrator); `f64::INFINITY` for none.
    pub dw_max_pu: f64,
    /// Time constant of the P measurement filter; 0 for none.
    pub p_filter_s: f64,
}

impl Default for Apcl {
    /// Table I.
    fn default() -> Self {
        Apcl {
            h_s: 7.0,
            d_p: 0.05,
            p0_pu: 0.45,
            omega0_pu: 1.0,
            dw_max_pu: 0.01,
            p_filter_s: 0.0,
        }
    }
}

gfmswing_params::declare! {
    Apcl in "controls" {
        h_s: gfmswing_params::Kind::positive(1000.0), "s", "APCL inertia constant H";
        d_p: gfmswing_params::Kind::positive(10.0), "pu", "APCL damping coefficient D_p (damping term (ω−ω0)/D_p)";
        p0_pu: gfmswing_params::Kind::float(-2.0, 2.0), "pu", "active power set-point P0";
        omega0_pu: gfmswing_params::Kind::float(0.9, 1.1), "pu", "frequency set-point ω0";
        dw_max_pu: gfmswing_params::Kind::positive(1.0), "pu", "limit of ω − ω0 (limited integrator, paper: ±1 %)";
        p_filter_s: gfmswing_params::Kind::float(0.0, 10.0), "s", "time constant of the P measurement filter (0: none)";
    }
}

/// The swing state common to the APCL and the classical machine.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SwingState {
    /// Power angle δ = θ − θ_g (rad).
    pub delta: f64,
    /// ω − ω0 (pu).
    pub dw: f64,
    /// Filtered active power (pu); equals P when there is no filter.
    pub p_meas: f64,
}

/// Derivatives of [`SwingState`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SwingRates {
    pub delta: f64,
    pub dw: f64,
    pub p_meas: f64,
}

impl Apcl {
    /// `2H dω/dt = P0 − P_m − (ω − ω0)/D_p` with ω − ω0 held in ±Δω_max,
    /// `dδ/dt = ω_n (ω − ω0) − ω_n Δω_g`, `T_p dP_m/dt = P − P_m`
    /// (eq. 25–26, M7, M8). `p` is the instantaneous PCC power, `p0` the set-point in force,
    /// `dw_grid` the grid's own frequency offset (pu).
    #[inline]
    pub fn rates(&self, s: &SwingState, p: f64, p0: f64, omega_n: f64, dw_grid: f64) -> SwingRates {
        let r = self.rates_unlimited(s, p, p0, omega_n, dw_grid);
        SwingRates {
            dw: limited_integrator(s.dw, r.dw, -self.dw_max_pu, self.dw_max_pu),
            ..r
        }
    }

    /// [`Apcl::rates`] with the Δω limit left to the integrator: `dω/dt` is the raw
    /// acceleration also on the bound (an integrator that holds limited states itself needs
    /// to see when it turns inward).
    #[inline]
    pub fn rates_unlimited(
        &self,
        s: &SwingState,
        p: f64,
        p0: f64,
        omega_n: f64,
        dw_grid: f64,
    ) -> SwingRates {
        let (pm, dpm) = low_pass(s.p_meas, p, self.p_filter_s);
        SwingRates {
            delta: omega_n * (s.dw - dw_grid),
            dw: (p0 - pm - s.dw / self.d_p) / (2.0 * self.h_s),
            p_meas: dpm,
        }
    }
}

/// Classical synchronous machine: constant E′ behind X′_d, swing equation with H and D
/// (eq. M9). Its network solution is the unlimited one with `X′_d` added to Z_Σ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClassicalSg {
    pub h_s: f64,
    /// Damping (pu power per pu speed).
    pub d_pu: f64,
    pub pm_pu: f64,
    pub x_d_prime_pu: f64,
}

impl ClassicalSg {
    /// `2H dω/dt = P_m − P_e − D (ω − ω0)`, `dδ/dt = ω_n (ω − ω0) − ω_n Δω_g`.
    #[inline]
    pub fn rates(&self, s: &SwingState, p: f64, pm: f64, omega_n: f64, dw_grid: f64) -> SwingRates {
        SwingRates {
            delta: omega_n * (s.dw - dw_grid),
            dw: (pm - p - self.d_pu * s.dw) / (2.0 * self.h_s),
            p_meas: 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    //! The swing equations integrated in time against their hand solutions (constant P, so
    //! every case is a linear first-order ODE with a closed-form answer). The object under
    //! test is `rates`; the integrator below is a plain RK4 that locates a limit crossing.

    use super::*;

    const WN: f64 = 100.0 * std::f64::consts::PI;

    fn case_a() -> Apcl {
        Apcl {
            h_s: 7.0,
            d_p: 0.05,
            p0_pu: 0.45,
            omega0_pu: 1.0,
            dw_max_pu: 0.01,
            p_filter_s: 0.0,
        }
    }

    fn st(a: [f64; 3]) -> SwingState {
        SwingState {
            delta: a[0],
            dw: a[1],
            p_meas: a[2],
        }
    }

    /// One RK4 step of `f` from `x`, returning its stage states too.
    fn rk4(
        f: &impl Fn(&SwingState) -> SwingRates,
        x: [f64; 3],
        h: f64,
    ) -> ([f64; 3], [[f64; 3]; 3]) {
        let g = |y: [f64; 3]| {
            let r = f(&st(y));
            [r.delta, r.dw, r.p_meas]
        };
        let add =
            |a: [f64; 3], k: [f64; 3], s: f64| [a[0] + s * k[0], a[1] + s * k[1], a[2] + s * k[2]];
        let k1 = g(x);
        let x2 = add(x, k1, h / 2.0);
        let k2 = g(x2);
        let x3 = add(x, k2, h / 2.0);
        let k3 = g(x3);
        let x4 = add(x, k3, h);
        let k4 = g(x4);
        let mut o = x;
        for i in 0..3 {
            o[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        (o, [x2, x3, x4])
    }

    /// One RK4 step; if Δω would leave `±lim` inside it, the step is cut where it does
    /// (bisection on the sub-step: the largest one whose stage states and result all stay
    /// inside), Δω is put on the bound and the step finished from there, the rates holding
    /// it. Returns the new state and the crossing time within the step.
    fn step(
        f: &impl Fn(&SwingState) -> SwingRates,
        x: [f64; 3],
        h: f64,
        lim: f64,
    ) -> ([f64; 3], Option<f64>) {
        let inside = |m: f64| {
            let (y, stages) = rk4(f, x, m);
            y[1].abs() <= lim && stages.iter().all(|s| s[1].abs() <= lim)
        };
        if x[1].abs() >= lim || inside(h) {
            return (rk4(f, x, h).0, None);
        }
        let (mut lo, mut hi) = (0.0, h);
        while hi - lo > 1e-15 {
            let m = 0.5 * (lo + hi);
            if inside(m) {
                lo = m;
            } else {
                hi = m;
            }
        }
        let mut z = rk4(f, x, lo).0;
        z[1] = lim * x[1].signum();
        (rk4(f, z, h - lo).0, Some(lo))
    }

    /// Droop: with P held below P0, `2H dΔω/dt = ΔP − Δω/D_p` gives
    /// `Δω(t) = D_p ΔP (1 − e^{−t/τ})`, τ = 2H D_p, and
    /// `δ(t) = δ0 + ω_n [D_p ΔP (t − τ(1 − e^{−t/τ})) − Δω_g t]` (grid frequency offset Δω_g).
    /// The classical machine with D = 1/D_p obeys the same equation (M9). ΔP = 0.05 keeps
    /// Δω (≤ 0.0025) inside the ±0.01 limit.
    #[test]
    fn droop_settles_at_dp_times_the_mismatch() {
        let a = case_a();
        let sg = ClassicalSg {
            h_s: 7.0,
            d_pu: 1.0 / 0.05,
            pm_pu: 0.45,
            x_d_prime_pu: 0.0,
        };
        let (p, dw_g) = (0.40, 1e-3);
        let (dp, tau) = (0.45 - p, 2.0 * 7.0 * 0.05);
        let dw_ss = 0.05 * dp;
        for (name, f) in [
            (
                "apcl",
                &(|s: &SwingState| a.rates(s, p, a.p0_pu, WN, dw_g))
                    as &dyn Fn(&SwingState) -> SwingRates,
            ),
            ("sg", &|s: &SwingState| sg.rates(s, p, sg.pm_pu, WN, dw_g)),
        ] {
            let mut x = [0.3, 0.0, 0.0];
            let (h, mut worst) = (1e-3, 0.0_f64);
            for k in 1..=10_000 {
                x = step(&f, x, h, 0.01).0;
                let t = k as f64 * h;
                let e = (-t / tau).exp();
                let dw = dw_ss * (1.0 - e);
                let delta = 0.3 + WN * (dw_ss * (t - tau * (1.0 - e)) - dw_g * t);
                worst = worst
                    .max((x[1] - dw).abs() / dw_ss)
                    .max((x[0] - delta).abs());
            }
            eprintln!("{name}: droop, worst deviation from the hand solution {worst:.1e}");
            assert!(worst < 1e-9, "{name}: {worst}");
            // e^{−10/0.7} = 6e-7 of the way left to go at 10 s.
            assert!(
                (x[1] - dw_ss).abs() < 1e-6 * dw_ss,
                "{name}: Δω(10 s) = {}",
                x[1]
            );
        }
    }

    /// The limited integrator (M7): with P = 0 the unlimited droop would settle at
    /// D_p P0 = 0.0225 > Δω_max = 0.01, so Δω follows `D_p P0 (1 − e^{−t/τ})` up to the
    /// limit, reached at `t* = τ ln(D_p P0 / (D_p P0 − Δω_max))` = 0.7 ln 1.8 = 0.411 s
    /// (undamped, D_p → ∞: `t* = 2H Δω_max/P0` = 0.311 s), and then stays *exactly* at
    /// Δω_max, δ rising at exactly ω_n Δω_max. Pushed back (P = 0.9 > P0), it leaves at once
    /// with the unlimited acceleration `(P0 − P − Δω_max/D_p)/(2H)`.
    #[test]
    fn limited_integrator_reaches_and_holds_the_limit() {
        for (d_p, t_star) in [
            (0.05, 0.7 * 1.8_f64.ln()),
            (f64::INFINITY, 2.0 * 7.0 * 0.01 / 0.45),
        ] {
            let a = Apcl { d_p, ..case_a() };
            let f = |s: &SwingState| a.rates(s, 0.0, a.p0_pu, WN, 0.0);
            let (h, mut x, mut hit) = (1e-3, [0.0, 0.0, 0.0], None);
            let mut held = (0.0, 0.0); // (t, δ) at the crossing
            for k in 0..2000 {
                let (y, c) = step(&f, x, h, a.dw_max_pu);
                if let Some(c) = c {
                    let t = k as f64 * h + c;
                    hit = Some(t);
                    // δ at the crossing: the state after the step, less the held remainder.
                    held = (t, y[0] - WN * a.dw_max_pu * (h - c));
                }
                x = y;
            }
            let t_hit = hit.expect("the limit is reached");
            let t_end = 2.0;
            eprintln!(
                "D_p = {d_p}: limit reached at {t_hit:.9} s (hand {t_star:.9} s, Δ {:.1e} s)",
                t_hit - t_star
            );
            assert!(
                (t_hit - t_star).abs() < 1e-9,
                "D_p = {d_p}: {t_hit} vs {t_star}"
            );
            assert_eq!(x[1], a.dw_max_pu, "held exactly at the limit");
            let slope = (x[0] - held.1) / (t_end - held.0);
            assert!((slope - WN * a.dw_max_pu).abs() < 1e-9, "δ slope {slope}");
            // Released by a reversed mismatch.
            let r = a.rates(&st(x), 0.9, a.p0_pu, WN, 0.0);
            let want = (0.45 - 0.9 - a.dw_max_pu / d_p) / 14.0;
            assert!(r.dw < 0.0 && (r.dw - want).abs() < 1e-15, "{}", r.dw);
        }
    }

    /// The P measurement filter (M8) is first order: after P steps from 0.3 to 0.5 with
    /// P_m(0) = 0.3, `P_m(t) = 0.5 − 0.2 e^{−t/T_p}`; and Δω, driven through it, is the
    /// cascade of two first-order lags: with c = P_m(0) − P,
    /// `Δω(t) = D_p(P0 − P) + K e^{−t/T_p} + (Δω(0) − D_p(P0 − P) − K) e^{−t/τ}`,
    /// `K = −D_p c/(1 − τ/T_p)`, τ = 2H D_p.
    #[test]
    fn p_filter_is_a_first_order_lag() {
        let tp = 0.2;
        let a = Apcl {
            p_filter_s: tp,
            p0_pu: 0.5,
            ..case_a()
        };
        let (p, pm0, tau, d_p) = (0.5, 0.3, 0.7, 0.05);
        let f = |s: &SwingState| a.rates(s, p, a.p0_pu, WN, 0.0);
        let mut x = [0.3, 0.0, pm0];
        let dw_ss = d_p * (a.p0_pu - p);
        let kk = -d_p * (pm0 - p) / (1.0 - tau / tp);
        let (h, mut worst) = (1e-3, 0.0_f64);
        for k in 1..=3000 {
            x = step(&f, x, h, 1.0).0;
            let t = k as f64 * h;
            let pm = p + (pm0 - p) * (-t / tp).exp();
            let dw = dw_ss + kk * (-t / tp).exp() + (0.0 - dw_ss - kk) * (-t / tau).exp();
            worst = worst.max((x[2] - pm).abs()).max((x[1] - dw).abs() / 0.01);
        }
        eprintln!("P filter: worst deviation from the hand solution {worst:.1e}");
        assert!(worst < 1e-9, "{worst}");
    }
}
