//! The apparent impedance `Z = V/I` (eq. F2), guarded: shared by the front end and the
//! characteristics (a module of its own, so neither imports the other).

use num_complex::Complex64;

/// Impedances of larger magnitude than this are treated as "no measurement" (the current is
/// too small for the ratio to mean anything).
pub const MAX_IMPEDANCE: f64 = 1e9;

/// The impedance `Z = V/I` (eq. F2), or `None` if the current is zero or too small
/// (`|Z| ≥` [`MAX_IMPEDANCE`]) or any input is not finite. Never returns NaN.
#[inline]
pub fn impedance(v: Complex64, i: Complex64) -> Option<Complex64> {
    // v·i*/|i|²: one division.
    let inv = 1.0 / i.norm_sqr();
    let z = Complex64::new(
        (v.re * i.re + v.im * i.im) * inv,
        (v.im * i.re - v.re * i.im) * inv,
    );
    let ok = z.re.is_finite() && z.im.is_finite() && z.norm_sqr() < MAX_IMPEDANCE * MAX_IMPEDANCE;
    ok.then_some(z)
}

/// `|z|` as `√(re² + im²)`: `Complex64::norm` is libm's overflow-safe `hypot`, several times
/// slower, and the relay's magnitudes (per unit, rates in pu/s) are nowhere near overflow.
/// Used where a magnitude is taken at every processing instant.
#[inline]
pub fn magnitude(z: Complex64) -> f64 {
    z.norm_sqr().sqrt()
}
