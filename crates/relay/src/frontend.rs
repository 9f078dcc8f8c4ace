//! Measurement front end: from phasors or three-phase samples to the measured impedance
//! (docs/relay.md §1, eqs. F1–F8).
//!
//! **Phasor convention.** Phasors are RMS values in a frame rotating at the *nominal* angular
//! frequency ω_n = 2π f_n, referred to absolute time:
//!
//! ```text
//! x(t) = √2 · Re{ X · e^{j ω_n t} } = √2 |X| cos(ω_n t + arg X)          (F1)
//! ```
//!
//! A balanced positive-sequence set is `X_a = X`, `X_b = a²X`, `X_c = aX` with `a = 1∠120°`.
//! [`phasors_to_samples`] and the estimators ([`PhasorEstimator`], [`FrontEnd`]) use this same
//! convention, so a constant phasor survives the round trip samples → phasor exactly.
//!
//! Two paths feed the relay logic:
//!
//! * **Phasor path** — positive-sequence `(t, V, I)` straight from a quasi-static trace;
//!   [`impedance`] gives `Z = V/I` (F2), or `None` when the current is too small to measure.
//! * **Sampled path** — instantaneous `va, vb, vc, ia, ib, ic` at N samples per nominal cycle.
//!   Each channel is filtered by a full-cycle recursive DFT (F3–F4) or a cosine filter (F5–F6);
//!   the per-phase phasors are combined into the positive sequence (F7) and `Z = V1/I1` is
//!   produced every `processing_interval_samples` once the data window is full.

use num_complex::Complex64;
use std::f64::consts::{PI, SQRT_2};

use crate::settings::{PhasorFilter, RelaySettings};

/// The operator `a = 1∠120°`.
pub const A: Complex64 = Complex64::new(-0.5, 0.866_025_403_784_438_6);

/// Longest record (samples per channel) that [`phasors_to_samples`] and the resampling in
/// `run_samples` produce; longer spans are truncated (10⁸ samples is 28 h at 1 kHz).
pub const MAX_SAMPLES: usize = 100_000_000;

pub use crate::impedance::{impedance, MAX_IMPEDANCE};

/// Positive-sequence phasor `X1 = (Xa + a·Xb + a²·Xc)/3` (eq. F7).
pub fn positive_sequence(xa: Complex64, xb: Complex64, xc: Complex64) -> Complex64 {
    const A2: Complex64 = Complex64::new(-0.5, -0.866_025_403_784_438_6);
    (xa + A * xb + A2 * xc) * (1.0 / 3.0)
}

/// Uniformly sampled three-phase instantaneous voltages and currents.
///
/// Sample `k` is taken at `t0_s + k·dt_s`. The channels should have equal length; consumers
/// use the shortest one.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SampledRecord {
    pub t0_s: f64,
    pub dt_s: f64,
    pub va: Vec<f64>,
    pub vb: Vec<f64>,
    pub vc: Vec<f64>,
    pub ia: Vec<f64>,
    pub ib: Vec<f64>,
    pub ic: Vec<f64>,
}

impl SampledRecord {
    /// The six channels in the order va, vb, vc, ia, ib, ic.
    pub fn channels(&self) -> [&Vec<f64>; 6] {
        [&self.va, &self.vb, &self.vc, &self.ia, &self.ib, &self.ic]
    }
    /// The six channels, mutable, in the order of [`SampledRecord::channels`].
    pub fn channels_mut(&mut self) -> [&mut Vec<f64>; 6] {
        [
            &mut self.va,
            &mut self.vb,
            &mut self.vc,
            &mut self.ia,
            &mut self.ib,
            &mut self.ic,
        ]
    }
    /// Number of complete three-phase samples (the shortest channel).
    pub fn len(&self) -> usize {
        self.channels().iter().map(|c| c.len()).min().unwrap_or(0)
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Time of sample `k`.
    pub fn time(&self, k: usize) -> f64 {
        self.t0_s + k as f64 * self.dt_s
    }
}

/// Turn a positive-sequence phasor trace into balanced three-phase samples (eq. F1), at
/// `samples_per_cycle` samples per nominal cycle from `t[0]` to the last trace time.
///
/// Between trace points the phasors are interpolated linearly (real and imaginary parts).
/// Two trace points with the same time represent a step: samples at or after that time take
/// the later value. Lengths are truncated to the shortest of `t`, `v`, `i`, the record to
/// [`MAX_SAMPLES`]; an empty trace,
/// a non-finite or non-positive frequency, or `samples_per_cycle == 0` give an empty record.
pub fn phasors_to_samples(
    t: &[f64],
    v: &[Complex64],
    i: &[Complex64],
    f_nominal_hz: f64,
    samples_per_cycle: u32,
) -> SampledRecord {
    let len = t.len().min(v.len()).min(i.len());
    let valid = len > 0
        && f_nominal_hz.is_finite()
        && f_nominal_hz > 0.0
        && samples_per_cycle > 0
        && t[0].is_finite()
        && t[len - 1].is_finite();
    if !valid {
        return SampledRecord::default();
    }
    let n = samples_per_cycle as usize;
    let dt = 1.0 / (f_nominal_hz * n as f64);
    let (t0, t_end) = (t[0], t[len - 1]);
    let count = sample_count((t_end - t0) / dt);
    // e^{jω_n t_k} = e^{jω_n t0} · e^{j2π(k mod N)/N}, with the b and c phase shifts folded in.
    let rot0 = nominal_rotation(f_nominal_hz, t0);
    let mut rot = [
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
    ];
    for k in 0..n {
        let r = rot0 * Complex64::from_polar(1.0, 2.0 * PI * k as f64 / n as f64);
        rot[0].push(r * SQRT_2);
        rot[1].push(r * A * A * SQRT_2);
        rot[2].push(r * A * SQRT_2);
    }
    let mut rec = SampledRecord {
        t0_s: t0,
        dt_s: dt,
        ..SampledRecord::default()
    };
    for ch in rec.channels_mut() {
        ch.reserve_exact(count);
    }
    let mut j = 0usize;
    for k in 0..count {
        let tk = t0 + k as f64 * dt;
        while j + 2 < len && t[j + 1] <= tk {
            j += 1;
        }
        let (vk, ik) = if len == 1 {
            (v[0], i[0])
        } else {
            let h = t[j + 1] - t[j];
            let s = if h > 0.0 {
                ((tk - t[j]) / h).clamp(0.0, 1.0)
            } else {
                1.0
            };
            let s = if s.is_finite() { s } else { 0.0 };
            (v[j] + (v[j + 1] - v[j]) * s, i[j] + (i[j + 1] - i[j]) * s)
        };
        let p = k % n;
        // √2·Re{X·r} for each phase.
        let re = |x: Complex64, r: Complex64| x.re * r.re - x.im * r.im;
        rec.va.push(re(vk, rot[0][p]));
        rec.vb.push(re(vk, rot[1][p]));
        rec.vc.push(re(vk, rot[2][p]));
        rec.ia.push(re(ik, rot[0][p]));
        rec.ib.push(re(ik, rot[1][p]));
        rec.ic.push(re(ik, rot[2][p]));
    }
    rec
}

/// Number of samples covering `span` sample intervals (both ends included), capped at
/// [`MAX_SAMPLES`]; 1 for a negative or non-finite span.
pub(crate) fn sample_count(span: f64) -> usize {
    if span.is_finite() && span >= 0.0 {
        ((span + 1e-9).floor().min((MAX_SAMPLES - 1) as f64) as usize) + 1
    } else {
        1
    }
}

/// `e^{j ω_n t}`, with the phase reduced modulo one cycle before the trigonometry.
fn nominal_rotation(f_hz: f64, t: f64) -> Complex64 {
    let cycles = f_hz * t;
    let frac = cycles - cycles.floor();
    if frac.is_finite() {
        Complex64::from_polar(1.0, 2.0 * PI * frac)
    } else {
        Complex64::new(1.0, 0.0)
    }
}

/// The smallest window the estimators accept; fewer samples per cycle are raised to this.
const MIN_SAMPLES_PER_CYCLE: usize = 4;

/// `C` channels sharing one sampling clock, one twiddle table and one filter.
///
/// DFT (eqs. F3–F4): the running sum `S_n = Σ_{k=n−N+1..n} x_k·w_{k mod N}`, with
/// `w_m = e^{−j2πm/N}`, is updated recursively `S_n = S_{n−1} + (x_n − x_{n−N})·w_{n mod N}`
/// and re-summed exactly from the window once per cycle, so rounding cannot accumulate. The
/// phasor is `X̂_n = (√2/N)·S_n`, referred to sample 0.
///
/// Cosine filter (eqs. F5–F6): `y_n = (2/N) Σ_{m=0..N−1} x_{n−m} cos(2πm/N)`, which equals
/// `(2/N)·Re{e^{j2πn/N} S_n}` and is computed that way from the same running sum; the
/// quadrature part comes from `y_{n−q}`, `q = round(N/4)` samples earlier.
#[derive(Debug, Clone)]
struct Bank<const C: usize> {
    filter: PhasorFilter,
    n: usize,
    /// `w_m = e^{−j2πm/N}`.
    tw: Vec<Complex64>,
    /// Quarter-cycle delay of the cosine filter and its exact angle β = 2πq/N.
    q: usize,
    cos_b: f64,
    inv_sin_b: f64,
    /// √2/N (DFT phasor scale) and 2/N (cosine-filter gain).
    dft_scale: f64,
    cos_gain: f64,
    /// Ring buffer of the last N samples; slot `k mod N` holds sample k.
    buf: Vec<[f64; C]>,
    /// Cosine-filter outputs `y`, same indexing.
    y: Vec<[f64; C]>,
    sum: [Complex64; C],
    /// Slot of the most recent sample.
    last: usize,
    /// Samples pushed, saturating at the fill length.
    filled: usize,
}

impl<const C: usize> Bank<C> {
    fn new(filter: PhasorFilter, samples_per_cycle: u32) -> Self {
        let n = (samples_per_cycle as usize).max(MIN_SAMPLES_PER_CYCLE);
        let tw = (0..n)
            .map(|m| Complex64::from_polar(1.0, -2.0 * PI * m as f64 / n as f64))
            .collect();
        let q = (n + 2) / 4;
        let beta = 2.0 * PI * q as f64 / n as f64;
        Bank {
            filter,
            n,
            tw,
            q,
            cos_b: beta.cos(),
            inv_sin_b: 1.0 / beta.sin(),
            dft_scale: SQRT_2 / n as f64,
            cos_gain: 2.0 / n as f64,
            buf: vec![[0.0; C]; n],
            y: vec![[0.0; C]; if filter == PhasorFilter::Cosine { n } else { 0 }],
            sum: [Complex64::new(0.0, 0.0); C],
            last: n - 1,
            filled: 0,
        }
    }

    /// Samples needed before the first valid phasor: one cycle (DFT) or one cycle plus the
    /// quarter-cycle delay (cosine).
    fn fill_len(&self) -> usize {
        match self.filter {
            PhasorFilter::Dft => self.n,
            PhasorFilter::Cosine => self.n + self.q,
        }
    }

    /// Push one sample per channel; true when the phasors are valid.
    #[inline]
    fn push(&mut self, x: [f64; C]) -> bool {
        let p = if self.last + 1 == self.n {
            0
        } else {
            self.last + 1
        };
        self.last = p;
        let w = self.tw[p];
        let slot = &mut self.buf[p];
        for ((s, &new), &old) in self.sum.iter_mut().zip(&x).zip(slot.iter()) {
            *s += w * (new - old);
        }
        *slot = x;
        if p + 1 == self.n {
            self.resum();
        }
        if self.filter == PhasorFilter::Cosine {
            let k = self.cos_gain;
            for (yc, s) in self.y[p].iter_mut().zip(&self.sum) {
                // Re{conj(w)·S}
                *yc = k * (w.re * s.re + w.im * s.im);
            }
        }
        if self.filled < self.fill_len() {
            self.filled += 1;
        }
        self.filled >= self.fill_len()
    }

    /// Recompute every running sum exactly from the window.
    fn resum(&mut self) {
        let mut s = [Complex64::new(0.0, 0.0); C];
        for (x, w) in self.buf.iter().zip(&self.tw) {
            for (sc, &xc) in s.iter_mut().zip(x) {
                *sc += *w * xc;
            }
        }
        self.sum = s;
    }

    /// Phasor of channel `c` at the latest sample, referred to sample 0 (F4 / F6).
    #[inline]
    fn phasor(&self, c: usize) -> Complex64 {
        match self.filter {
            PhasorFilter::Dft => self.sum[c] * self.dft_scale,
            PhasorFilter::Cosine => {
                let p = self.last;
                let yn = self.y[p][c];
                let lag = if p >= self.q {
                    p - self.q
                } else {
                    p + self.n - self.q
                };
                let yq = self.y[lag][c];
                let rotating = Complex64::new(yn, (yq - yn * self.cos_b) * self.inv_sin_b);
                rotating * self.tw[p] * std::f64::consts::FRAC_1_SQRT_2
            }
        }
    }
}

/// A single-channel phasor estimator (full-cycle recursive DFT or cosine filter).
///
/// Feed samples `x_k` taken at `k/(N f_n)`; [`push`](Self::push) returns the RMS phasor `X̂`
/// with `x(t) ≈ √2·Re{X̂·e^{jω_n t}}` (time measured from the first sample), once the window
/// is full: after N samples for the DFT, N + round(N/4) for the cosine filter. For a pure
/// sinusoid at nominal frequency both are exact from then on.
#[derive(Debug, Clone)]
pub struct PhasorEstimator {
    bank: Bank<1>,
}

impl PhasorEstimator {
    /// `samples_per_cycle` below 4 is raised to 4.
    pub fn new(filter: PhasorFilter, samples_per_cycle: u32) -> PhasorEstimator {
        PhasorEstimator {
            bank: Bank::new(filter, samples_per_cycle),
        }
    }
    /// Push one sample; the phasor once the window is full.
    pub fn push(&mut self, x: f64) -> Option<Complex64> {
        self.bank.push([x]).then(|| self.bank.phasor(0))
    }
}

/// One output of the sampled front end: positive-sequence phasors in the convention of F1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    pub t_s: f64,
    pub v1: Complex64,
    pub i1: Complex64,
}

impl Measurement {
    /// `Z = V1/I1` (F8), guarded as in [`impedance`].
    pub fn impedance(&self) -> Option<Complex64> {
        impedance(self.v1, self.i1)
    }
}

/// The three-phase sampled front end: six phasor estimators on one clock, positive
/// sequence, and decimation to the processing interval.
#[derive(Debug, Clone)]
pub struct FrontEnd {
    bank: Bank<6>,
    interval: u32,
    since_output: u32,
    /// `e^{−jω_n t0}`: refers the phasors from sample 0 to absolute time.
    rot0: Complex64,
    t0_s: f64,
    dt_s: f64,
    k: u64,
}

impl FrontEnd {
    /// A front end for samples taken every `1/(N f_n)` from `t0_s`, with N, f_n, the filter and
    /// the processing interval from `settings`.
    pub fn new(settings: &RelaySettings, t0_s: f64) -> FrontEnd {
        let bank = Bank::new(settings.filter, settings.samples_per_cycle);
        let dt_s = 1.0 / (settings.f_nominal_hz * bank.n as f64);
        FrontEnd {
            bank,
            interval: settings.processing_interval_samples.max(1),
            since_output: 0,
            rot0: nominal_rotation(settings.f_nominal_hz, t0_s).conj(),
            t0_s,
            dt_s,
            k: 0,
        }
    }

    /// The sampling interval the front end expects.
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// Push one three-phase sample `[a, b, c]` of voltage and current. Returns a measurement
    /// at this sample's time when the window is full and a processing instant is due (the
    /// first one as soon as the window fills, then every `processing_interval_samples`).
    #[inline]
    pub fn push(&mut self, v: [f64; 3], i: [f64; 3]) -> Option<Measurement> {
        let k = self.k;
        self.k += 1;
        if !self.bank.push([v[0], v[1], v[2], i[0], i[1], i[2]]) {
            return None;
        }
        let due = self.since_output == 0;
        self.since_output += 1;
        if self.since_output >= self.interval {
            self.since_output = 0;
        }
        if !due {
            return None;
        }
        let b = &self.bank;
        let v1 = positive_sequence(b.phasor(0), b.phasor(1), b.phasor(2)) * self.rot0;
        let i1 = positive_sequence(b.phasor(3), b.phasor(4), b.phasor(5)) * self.rot0;
        Some(Measurement {
            t_s: self.t0_s + k as f64 * self.dt_s,
            v1,
            i1,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const N: u32 = 20;

    fn sine(amp_rms: f64, phase: f64, f_over_fn: f64, k: usize, n: u32) -> f64 {
        SQRT_2 * amp_rms * (2.0 * PI * f_over_fn * k as f64 / n as f64 + phase).cos()
    }

    #[test]
    fn dft_exact_after_one_cycle() {
        let x = Complex64::from_polar(1.7, 0.6);
        let mut est = PhasorEstimator::new(PhasorFilter::Dft, N);
        for k in 0..(N as usize - 1) {
            assert!(
                est.push(sine(1.7, 0.6, 1.0, k, N)).is_none(),
                "window not full"
            );
        }
        for k in (N as usize - 1)..(5 * N as usize) {
            let p = est.push(sine(1.7, 0.6, 1.0, k, N)).expect("full window");
            assert!((p - x).norm() < 1e-9, "k={k}: {p} vs {x}");
        }
    }

    #[test]
    fn cosine_exact_at_nominal_including_odd_quarter() {
        // N = 20 has an exact quarter cycle; N = 18 does not (q = 5, β = 100°).
        for n in [20u32, 18, 16, 80] {
            let x = Complex64::from_polar(0.9, -2.1);
            let mut est = PhasorEstimator::new(PhasorFilter::Cosine, n);
            let q = (n as usize + 2) / 4;
            let mut first = None;
            for k in 0..(6 * n as usize) {
                if let Some(p) = est.push(sine(0.9, -2.1, 1.0, k, n)) {
                    first.get_or_insert(k);
                    assert!((p - x).norm() < 1e-9, "n={n} k={k}: {p} vs {x}");
                }
            }
            assert_eq!(first, Some(n as usize + q - 1), "n={n}");
        }
    }

    /// The cosine filter computed from the running DFT sum equals the textbook FIR
    /// correlation `y_n = (2/N) Σ x_{n−m} cos(2πm/N)` on an arbitrary signal.
    #[test]
    fn cosine_recursive_equals_direct_correlation() {
        let n = 20usize;
        let sig: Vec<f64> = (0..200)
            .map(|k| {
                let t = k as f64;
                (0.37 * t).sin() + 0.3 * (1.9 * t).cos() + 0.1 * ((k * 7919) % 13) as f64
            })
            .collect();
        let mut bank = Bank::<1>::new(PhasorFilter::Cosine, n as u32);
        for (k, &x) in sig.iter().enumerate() {
            bank.push([x]);
            if k + 1 >= n {
                let direct: f64 = (0..n)
                    .map(|m| sig[k - m] * (2.0 * PI * m as f64 / n as f64).cos())
                    .sum::<f64>()
                    * 2.0
                    / n as f64;
                assert!((bank.y[bank.last][0] - direct).abs() < 1e-12, "k={k}");
            }
        }
    }

    /// Off-nominal frequency: the full-cycle DFT of `x_k = √2 A cos(θk + φ)`,
    /// `θ = 2π f/(N f_n)`, `θ0 = 2π/N`, over the window `n−N+1..n`, is
    ///
    /// `X̂_n = (A/N)[ e^{jφ} D(θ−θ0) e^{j(θ−θ0)(n−(N−1)/2)} + e^{−jφ} D(θ+θ0) e^{−j(θ+θ0)(n−(N−1)/2)} ]`
    ///
    /// with the Dirichlet kernel `D(α) = sin(Nα/2)/sin(α/2)` (D is even). Its magnitude
    /// oscillates at 2f between `(A/N)(|D(θ−θ0)| ∓ |D(θ+θ0)|)`.
    #[test]
    fn dft_off_nominal_matches_leakage_formula() {
        let nn = N as usize;
        let nf = nn as f64;
        let d = |a: f64| (nf * a / 2.0).sin() / (a / 2.0).sin();
        for f_ratio in [49.0 / 50.0, 51.0 / 50.0, 47.0 / 50.0] {
            let (amp, phi) = (1.3, 0.4);
            let th = 2.0 * PI * f_ratio / nf;
            let th0 = 2.0 * PI / nf;
            let (p_mag, q_mag) = (amp / nf * d(th - th0).abs(), amp / nf * d(th + th0).abs());
            let mut est = PhasorEstimator::new(PhasorFilter::Dft, N);
            let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
            for k in 0..(40 * nn) {
                let Some(p) = est.push(sine(amp, phi, f_ratio, k, N)) else {
                    continue;
                };
                let c = k as f64 - (nf - 1.0) / 2.0;
                let want = (Complex64::from_polar(d(th - th0), phi + (th - th0) * c)
                    + Complex64::from_polar(d(th + th0), -phi - (th + th0) * c))
                    * (amp / nf);
                assert!(
                    (p.norm() - want.norm()).abs() < 1e-9,
                    "f/fn={f_ratio} k={k}: |X̂|={} formula {}",
                    p.norm(),
                    want.norm()
                );
                assert!((p - want).norm() < 1e-9);
                lo = lo.min(p.norm());
                hi = hi.max(p.norm());
            }
            // The envelope over many cycles approaches |P| ± |Q| (sampled, so within a hair).
            assert!(hi <= p_mag + q_mag + 1e-12 && lo >= p_mag - q_mag - 1e-12);
            assert!((hi - (p_mag + q_mag)) / q_mag > -0.05, "hi {hi}");
            assert!((lo - (p_mag - q_mag)) / q_mag < 0.05, "lo {lo}");
            // And the error is genuinely there: ~1 % ripple at 49 Hz.
            assert!(q_mag / amp > 5e-3);
        }
    }

    /// A balanced off-nominal set: each phase ripples (F9), the positive sequence does not
    /// (the images of the three phases cancel), and |V1| = (A/N)|D(θ−θ0)|.
    #[test]
    fn balanced_off_nominal_positive_sequence_has_no_ripple() {
        let s = RelaySettings::default();
        let (nf, f_ratio, amp) = (20.0f64, 0.98, 1.1);
        let th = 2.0 * PI * f_ratio / nf;
        let th0 = 2.0 * PI / nf;
        let d = (nf * (th - th0) / 2.0).sin() / ((th - th0) / 2.0).sin();
        let mut fe = FrontEnd::new(&s, 0.0);
        let mut est_a = PhasorEstimator::new(PhasorFilter::Dft, 20);
        let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
        for k in 0..400usize {
            let ph = |shift: f64| sine(amp, shift, f_ratio, k, 20);
            let v = [ph(0.0), ph(-2.0 * PI / 3.0), ph(2.0 * PI / 3.0)];
            if let Some(p) = est_a.push(v[0]) {
                lo = lo.min(p.norm());
                hi = hi.max(p.norm());
            }
            if let Some(m) = fe.push(v, [1.0, 0.0, 0.0]) {
                assert!((m.v1.norm() - amp * d.abs() / nf).abs() < 1e-9, "k={k}");
            }
        }
        assert!(hi - lo > 0.01 * amp, "the single phase does ripple");
    }

    /// Re-summing every cycle removes accumulated rounding: after a million samples of an
    /// unrelated signal (including a NaN), the estimate of a pure sinusoid is exact again.
    #[test]
    fn recursive_dft_does_not_drift_and_recovers_from_nan() {
        let mut est = PhasorEstimator::new(PhasorFilter::Dft, N);
        for k in 0..1_000_000usize {
            let x = if k == 500_000 {
                f64::NAN
            } else {
                1e3 * (k as f64 * 0.123).sin() + 1e-3 * k as f64
            };
            est.push(x);
        }
        let x = Complex64::from_polar(1.0, 1.0);
        let mut last = None;
        for k in 0..(2 * N as usize) {
            last = est.push(sine(1.0, 1.0, 1.0, k, N));
        }
        // The sample count 1e6 is a multiple of N, so phase references agree.
        let p = last.expect("full");
        assert!((p - x).norm() < 1e-9, "{p}");
    }

    #[test]
    fn round_trip_phasors_samples_phasors() {
        let s = RelaySettings::default();
        for filter in [PhasorFilter::Dft, PhasorFilter::Cosine] {
            let settings = RelaySettings {
                filter,
                processing_interval_samples: 3,
                ..s.clone()
            };
            let v = Complex64::from_polar(1.02, 0.3);
            let i = Complex64::from_polar(0.8, -0.5);
            // A start time that is not a multiple of the cycle, to exercise rot0.
            let t = [0.1234, 0.3234];
            let rec = phasors_to_samples(&t, &[v, v], &[i, i], 50.0, 20);
            assert_eq!(rec.len(), 201);
            let mut fe = FrontEnd::new(&settings, rec.t0_s);
            let mut outs = Vec::new();
            for k in 0..rec.len() {
                let m = fe.push(
                    [rec.va[k], rec.vb[k], rec.vc[k]],
                    [rec.ia[k], rec.ib[k], rec.ic[k]],
                );
                if let Some(m) = m {
                    assert!((m.t_s - rec.time(k)).abs() < 1e-12);
                    outs.push((k, m));
                }
            }
            let first = if filter == PhasorFilter::Dft { 19 } else { 24 };
            assert_eq!(outs[0].0, first, "{filter:?}");
            assert!(outs.windows(2).all(|w| w[1].0 - w[0].0 == 3));
            for (_, m) in &outs {
                assert!((m.v1 - v).norm() < 1e-9 && (m.i1 - i).norm() < 1e-9);
                let z = m.impedance().unwrap();
                assert!((z - v / i).norm() < 1e-9);
            }
        }
    }

    #[test]
    fn negative_sequence_is_rejected() {
        let x = Complex64::from_polar(1.0, 0.2);
        assert!(positive_sequence(x, A * x, A * A * x).norm() < 1e-15);
        assert!((positive_sequence(x, A * A * x, A * x) - x).norm() < 1e-15);
    }

    #[test]
    fn samples_follow_the_convention_and_steps() {
        let v0 = Complex64::new(1.0, 0.0);
        let v1 = Complex64::new(0.0, 2.0);
        let one = Complex64::new(1.0, 0.0);
        // Step at 0.01 s (duplicate time stamp).
        let t = [0.0, 0.01, 0.01, 0.02];
        let rec = phasors_to_samples(&t, &[v0, v0, v1, v1], &[one; 4], 50.0, 20);
        assert_eq!(rec.len(), 21);
        // k = 0: va = √2·1·cos 0; vb = √2 cos(−120°).
        assert!((rec.va[0] - SQRT_2).abs() < 1e-12);
        assert!((rec.vb[0] + SQRT_2 / 2.0).abs() < 1e-12);
        assert!((rec.vc[0] + SQRT_2 / 2.0).abs() < 1e-12);
        // k = 10 is t = 0.01: the later value, 2∠90° at ω t = π → va = √2·2·cos(3π/2) = 0,
        // vb = √2·2·cos(π/2 + π − 2π/3).
        assert!(rec.va[10].abs() < 1e-12);
        let want_b = SQRT_2 * 2.0 * (PI / 2.0 + PI - 2.0 * PI / 3.0).cos();
        assert!((rec.vb[10] - want_b).abs() < 1e-12);
        // Linear interpolation: halfway along a ramp.
        let rec = phasors_to_samples(&[0.0, 0.02], &[v0, v0 * 3.0], &[one; 2], 50.0, 20);
        assert!((rec.va[10] - SQRT_2 * 2.0 * (PI).cos()).abs() < 1e-12);
    }

    #[test]
    fn degenerate_inputs_do_not_panic() {
        let one = Complex64::new(1.0, 0.0);
        assert!(phasors_to_samples(&[], &[], &[], 50.0, 20).is_empty());
        assert!(phasors_to_samples(&[0.0], &[one], &[one], f64::NAN, 20).is_empty());
        assert!(phasors_to_samples(&[0.0], &[one], &[one], 50.0, 0).is_empty());
        assert_eq!(
            phasors_to_samples(&[0.0], &[one], &[one], 50.0, 20).len(),
            1
        );
        // Decreasing or NaN times inside the trace: finite output, no panic.
        let r = phasors_to_samples(&[0.0, f64::NAN, 0.01], &[one; 3], &[one; 3], 50.0, 20);
        assert_eq!(r.len(), 11);
        let r = phasors_to_samples(&[0.02, 0.0], &[one; 2], &[one; 2], 50.0, 20);
        assert_eq!(r.len(), 1);
        assert_eq!(sample_count(1e300), MAX_SAMPLES);
        assert_eq!(sample_count(f64::INFINITY), 1);
        assert_eq!(sample_count(f64::NAN), 1);
        assert_eq!(sample_count(-3.0), 1);
        assert_eq!(sample_count(19.9999999999), 21);
        assert_eq!(sample_count(20.5), 21);
        assert_eq!(impedance(one, Complex64::new(0.0, 0.0)), None);
        assert_eq!(impedance(one, Complex64::new(1e-300, 0.0)), None);
        assert_eq!(impedance(Complex64::new(f64::NAN, 0.0), one), None);
        assert_eq!(impedance(one, one), Some(one));
        let mut est = PhasorEstimator::new(PhasorFilter::Cosine, 1);
        for k in 0..20 {
            let _ = est.push(k as f64);
        }
    }
}
