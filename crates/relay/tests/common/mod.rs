//! Shared helpers of the relay's integration tests: piecewise-linear impedance paths run
//! through the phasor path and the sampled path.
#![allow(dead_code)]

use gfmswing_relay::{phasors_to_samples, run_phasors, run_samples, RelayOutcome, RelaySettings};
use num_complex::Complex64;

pub const F: f64 = 50.0;
pub const CYCLE: f64 = 1.0 / F;
/// Trace step = one processing interval of the default sampled path (1/20 cycle).
pub const H: f64 = CYCLE / 20.0;

pub fn c(r: f64, x: f64) -> Complex64 {
    Complex64::new(r, x)
}

pub fn current() -> Complex64 {
    Complex64::from_polar(0.9, -0.35)
}

/// Impedance at `t` along the piecewise-linear path through `knots`; at a repeated time the
/// later value applies from that time on.
pub fn eval(knots: &[(f64, Complex64)], t: f64) -> Complex64 {
    let mut j = 0;
    while j + 2 < knots.len() && knots[j + 1].0 <= t {
        j += 1;
    }
    let ((t0, z0), (t1, z1)) = (knots[j], knots[j + 1]);
    if t1 > t0 {
        z0 + (z1 - z0) * ((t - t0) / (t1 - t0)).clamp(0.0, 1.0)
    } else {
        z1
    }
}

/// A phasor trace sampled every `h` along the path: (t, V, I) with I constant.
pub fn trace(knots: &[(f64, Complex64)], h: f64) -> (Vec<f64>, Vec<Complex64>, Vec<Complex64>) {
    let t_end = knots.last().unwrap().0;
    let n = (t_end / h + 1e-9).floor() as usize + 1;
    let t: Vec<f64> = (0..n).map(|k| k as f64 * h).collect();
    let v = t.iter().map(|&t| eval(knots, t) * current()).collect();
    (t, v, vec![current(); n])
}

pub fn phasor_run(s: &RelaySettings, knots: &[(f64, Complex64)]) -> RelayOutcome {
    let (t, v, i) = trace(knots, H);
    run_phasors(s, &t, &v, &i)
}

/// The same path through three-phase samples: the knots are the trace points, and
/// `phasors_to_samples` interpolates linearly between them, which is the same path.
pub fn sampled_run(s: &RelaySettings, knots: &[(f64, Complex64)]) -> RelayOutcome {
    let t: Vec<f64> = knots.iter().map(|k| k.0).collect();
    let v: Vec<Complex64> = knots.iter().map(|k| k.1 * current()).collect();
    let i = vec![current(); knots.len()];
    let rec = phasors_to_samples(&t, &v, &i, s.f_nominal_hz, s.samples_per_cycle);
    run_samples(s, &rec)
}

pub fn times(o: &RelayOutcome, element: &str, event: &str) -> Vec<f64> {
    o.events
        .iter()
        .filter(|e| e.element.name() == element && e.event.name() == event)
        .map(|e| e.t_s)
        .collect()
}

pub fn cot() -> f64 {
    1.0 / RelaySettings::default()
        .blinder_angle_deg
        .to_radians()
        .tan()
}

/// A horizontal line at X = 0.3 from R = 1.2 (+ offset) into MID, taking `cycles` nominal
/// cycles between the OUT and MID right blinders (0.23 pu of blinder resistance apart).
pub fn straight_into_mid(cycles: f64, offset: f64) -> Vec<(f64, Complex64)> {
    let v = 0.23 / (cycles * CYCLE);
    let r0 = 1.2 + offset * v * H;
    let r1 = 0.35; // r_b = 0.323: inside MID, outside INN
    vec![
        (0.0, c(r0, 0.3)),
        ((r0 - r1) / v, c(r1, 0.3)),
        ((r0 - r1) / v + 0.05, c(r1, 0.3)),
    ]
}
