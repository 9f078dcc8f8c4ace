//! An adaptive embedded Runge–Kutta integrator for state vectors of any size: Dormand–Prince
//! 5(4) (DOPRI5, Hairer–Nørsett–Wanner's coefficients) with error control, FSAL, Hairer's
//! continuous extension for dense output, and limited states whose saturation is located on
//! the dense output; the phasor engine's `solver.method = "dopri5"` (docs/equations.md §8.5).
//!
//! Why DOPRI5: the swing dynamics are smooth between switching instants and tolerances of
//! 1e-6…1e-9 are wanted for relay timing; a fifth-order pair takes far fewer steps there
//! than Bogacki–Shampine 3(2), and its dense output is the standard, well-tested one (order
//! 4, local error O(h⁵), the order of the method's own error estimate). Tsitouras 5(4)
//! would do as well; DOPRI5's coefficients are the ones every reference implementation
//! (Hairer's `dopri5`, SciPy's `RK45`) uses, which makes cross-checks direct.

/// The most steps one run of an adaptive engine takes (the phasor engine's, the network
/// engine's): ≈ 7 s of the SMIB engine. A run that needs more is stiff at its inputs — its
/// steps are held to the integrator's stability limit by a mode far faster than the run —
/// and stops with an error instead of running for hours.
pub const MAX_STEPS: usize = 5_000_000;

/// Whether a run that has taken `steps` steps by `t` (from 0) of `t_end` is over its
/// `budget`: at the budget, or — at 1 024, 2 048, 4 096, … steps — when the pace so far
/// projects past it (`steps·t_end/t`). `Some(projected)` when it is.
pub fn over_budget(steps: usize, t: f64, t_end: f64, budget: usize) -> Option<f64> {
    let projected = if t > 0.0 {
        steps as f64 * (t_end / t).max(1.0)
    } else {
        f64::INFINITY
    };
    let checkpoint = steps >= 1024 && steps.is_power_of_two();
    (steps > budget || (checkpoint && projected > budget as f64)).then_some(projected)
}

/// DOPRI5's stability limit on the negative real axis, `h·|λ| ≈ 3.31` (about the same on
/// the imaginary axis): the longest step a mode of rate `|λ|` allows.
pub const REAL_AXIS_LIMIT: f64 = 3.31;

/// DOPRI5's stability limit on the negative real axis relative to RK4's (3.31 / 2.785): the
/// adaptive engine's longest stable step on a fast damped mode is this many times the
/// fixed-step RK4's.
pub const STABILITY_VS_RK4: f64 = 1.19;

/// Error tolerances: a step is accepted when the scaled RMS error
/// `sqrt(mean((e_i / (atol + rtol·max(|y0_i|, |y1_i|)))²)) ≤ 1`. `h_max` caps the step:
/// events (a bound reached or left) are found by probing each step's dense output at 16
/// points, so a limit visit or departure shorter than `h_max/16` could be missed.
/// While a state is held on its bound a step longer than `h_held_max` is taken only if no
/// held rate can turn inward within it ([`held_rates_at_probes`]); otherwise it is retried
/// shorter, down to `h_held_max`, where the 16 probes look every `h_held_max/16` (the held
/// mode is not the physical trajectory once the rate turns inward, and a short window in
/// which it points inward would otherwise be stepped over: the state held too long).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    pub rtol: f64,
    pub atol: f64,
    pub h_max: f64,
    pub h_held_max: f64,
}

// Nodes c = (0, 1/5, 3/10, 4/5, 8/9, 1, 1): unused, the systems are autonomous within a step.
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [0.2, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
/// 5th-order minus embedded 4th-order weights.
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];
/// Hairer's dense-output coefficients (`contd5` of dopri5).
const D: [f64; 7] = [
    -12715105075.0 / 11282082432.0,
    0.0,
    87487479700.0 / 32700410799.0,
    -10690763975.0 / 1880347072.0,
    701980252875.0 / 199316789632.0,
    -1453857185.0 / 822651844.0,
    69997945.0 / 29380423.0,
];

/// A state vector: a fixed-size array (the SMIB engines, no allocation) or a `Vec` (a
/// network, whose size is known at run time). `Mask` holds one flag per state.
pub trait State: Clone {
    type Mask: Clone + AsRef<[bool]> + AsMut<[bool]>;
    /// A vector of zeros of the same size.
    fn zeros_like(&self) -> Self;
    /// All-false flags of the same size.
    fn mask_like(&self) -> Self::Mask;
    fn as_slice(&self) -> &[f64];
    fn as_mut_slice(&mut self) -> &mut [f64];
}

impl<const N: usize> State for [f64; N] {
    type Mask = [bool; N];
    #[inline]
    fn zeros_like(&self) -> Self {
        [0.0; N]
    }
    #[inline]
    fn mask_like(&self) -> Self::Mask {
        [false; N]
    }
    #[inline]
    fn as_slice(&self) -> &[f64] {
        self
    }
    #[inline]
    fn as_mut_slice(&mut self) -> &mut [f64] {
        self
    }
}

impl State for Vec<f64> {
    type Mask = Vec<bool>;
    fn zeros_like(&self) -> Self {
        vec![0.0; self.len()]
    }
    fn mask_like(&self) -> Self::Mask {
        vec![false; self.len()]
    }
    fn as_slice(&self) -> &[f64] {
        self
    }
    fn as_mut_slice(&mut self) -> &mut [f64] {
        self
    }
}

/// One DOPRI5 step from `y0` (with `k1 = f(y0)`) over `h`: the fifth-order solution, the
/// error estimate, and the stages (k7 = f(y1), FSAL).
pub fn dopri5_step<S: State>(
    y0: &S,
    k1: &S,
    h: f64,
    f: &mut impl FnMut(&S) -> S,
) -> (S, S, [S; 7]) {
    let mut k: [S; 7] = std::array::from_fn(|_| y0.zeros_like());
    k[0] = k1.clone();
    for s in 1..7 {
        let mut y = y0.clone();
        {
            let ys = y.as_mut_slice();
            for (j, kj) in k.iter().enumerate().take(s) {
                let a = A[s][j];
                if a != 0.0 {
                    for (yi, ki) in ys.iter_mut().zip(kj.as_slice()) {
                        *yi += h * a * ki;
                    }
                }
            }
        }
        k[s] = f(&y);
    }
    // Row 7 of A is the fifth-order solution (FSAL): y1 is the argument of the last stage.
    let mut y1 = y0.clone();
    for (j, kj) in k.iter().enumerate().take(6) {
        for (yi, ki) in y1.as_mut_slice().iter_mut().zip(kj.as_slice()) {
            *yi += h * A[6][j] * ki;
        }
    }
    let mut err = y0.zeros_like();
    for (j, kj) in k.iter().enumerate() {
        for (ei, ki) in err.as_mut_slice().iter_mut().zip(kj.as_slice()) {
            *ei += h * E[j] * ki;
        }
    }
    (y1, err, k)
}

/// The dense output of one accepted step: `y(t0 + θh)`, θ ∈ [0, 1], order 4.
#[derive(Debug, Clone)]
pub struct DenseStep<S: State> {
    pub t0: f64,
    pub h: f64,
    r: [S; 5],
    /// The step's end state ([`DenseStep::end`]).
    y1: S,
}

impl<S: State> DenseStep<S> {
    pub fn new(t0: f64, h: f64, y0: &S, y1: &S, k: &[S; 7]) -> Self {
        let mut r: [S; 5] = std::array::from_fn(|_| y0.zeros_like());
        let (y0s, y1s) = (y0.as_slice(), y1.as_slice());
        for i in 0..y0s.len() {
            let ydiff = y1s[i] - y0s[i];
            let bspl = h * k[0].as_slice()[i] - ydiff;
            r[0].as_mut_slice()[i] = y0s[i];
            r[1].as_mut_slice()[i] = ydiff;
            r[2].as_mut_slice()[i] = bspl;
            r[3].as_mut_slice()[i] = ydiff - h * k[6].as_slice()[i] - bspl;
            r[4].as_mut_slice()[i] = h * (0..7).map(|j| D[j] * k[j].as_slice()[i]).sum::<f64>();
        }
        DenseStep {
            t0,
            h,
            r,
            y1: y1.clone(),
        }
    }

    /// An enclosure `(lo, hi)` of state `i` over the whole step, as [`DenseStep::at`]
    /// computes it: `y(θ) − y0 = θ r1 + θ(1−θ) r2 + θ²(1−θ) r3 + θ²(1−θ)² r4` with the
    /// weights at most 1, 1/4, 4/27 and 1/16 on [0, 1], widened by far more than the
    /// rounding of the nested evaluation. A probe of the dense output can only show what
    /// lies inside it, so a test that no probe can pass is skipped when the enclosure
    /// rules it out (the same answer, without the probes).
    #[inline]
    pub fn range(&self, i: usize) -> (f64, f64) {
        let [r0, r1, r2, r3, r4] = &self.r;
        let (a0, a1, a2, a3, a4) = (
            r0.as_slice()[i],
            r1.as_slice()[i].abs(),
            r2.as_slice()[i].abs(),
            r3.as_slice()[i].abs(),
            r4.as_slice()[i].abs(),
        );
        let reach = a1 + 0.25 * a2 + (4.0 / 27.0) * a3 + 0.0625 * a4;
        let slack = 1e-13 * (a0.abs() + a1 + a2 + a3 + a4);
        (a0 - reach - slack, a0 + reach + slack)
    }

    /// The step's end state, bit for bit: the last stage's argument, whose rates that stage
    /// computed (FSAL), and the state the next step starts from unless the integrator
    /// clamps a state onto its bound there. (`at(t0 + h)` evaluates the polynomial,
    /// `y0 + (y1 − y0)`, which may be a rounding off it.)
    #[inline]
    pub fn end(&self) -> &S {
        &self.y1
    }

    /// State `i` at θ of the step and its derivative in θ: the polynomial [`DenseStep::at`]
    /// evaluates, `y0 + θ r1 + θ(1−θ) r2 + θ²(1−θ) r3 + θ²(1−θ)² r4`, and its slope
    /// `r1 + (1−2θ) r2 + θ(2−3θ) r3 + 2θ(1−θ)(1−2θ) r4`.
    #[inline]
    fn value_and_slope(&self, i: usize, th: f64) -> (f64, f64) {
        let [r0, r1, r2, r3, r4] = &self.r;
        let (r0, r1, r2, r3, r4) = (
            r0.as_slice()[i],
            r1.as_slice()[i],
            r2.as_slice()[i],
            r3.as_slice()[i],
            r4.as_slice()[i],
        );
        let th1 = 1.0 - th;
        let y = r0 + dense_increment([r1, r2, r3, r4], th);
        let dy =
            r1 + (th1 - th) * r2 + th * (2.0 - 3.0 * th) * r3 + 2.0 * th * th1 * (th1 - th) * r4;
        (y, dy)
    }

    /// A time in `(lo, hi)` (inside the step) where state `i` of the dense output is zero,
    /// given opposite signs at `lo` and `hi`: Newton's iteration on the polynomial, kept in
    /// the bracket (bisection where a Newton step leaves it), to 1e-13 s or a zero value.
    /// (A bisection to 1e-12 s takes 40 evaluations; this takes three to five.)
    pub fn zero_of(&self, i: usize, (lo, hi): (f64, f64)) -> f64 {
        let th_of = |t: f64| ((t - self.t0) / self.h).clamp(0.0, 1.0);
        let (mut a, mut b) = (th_of(lo), th_of(hi));
        let fa = self.value_and_slope(i, a).0;
        let tol = 1e-13 / self.h;
        let mut th = 0.5 * (a + b);
        for _ in 0..60 {
            let (y, dy) = self.value_and_slope(i, th);
            if y == 0.0 {
                break;
            }
            if (y > 0.0) == (fa > 0.0) {
                a = th;
            } else {
                b = th;
            }
            let newton = th - y / dy;
            let next = if newton > a && newton < b {
                newton
            } else {
                0.5 * (a + b)
            };
            let done = (next - th).abs() <= tol || b - a <= tol;
            th = next;
            if done {
                break;
            }
        }
        self.t0 + self.h * th
    }

    /// The state at `t` (clamped into the step).
    pub fn at(&self, t: f64) -> S {
        let th = ((t - self.t0) / self.h).clamp(0.0, 1.0);
        let mut y = self.r[0].clone();
        let [_, r1, r2, r3, r4] = &self.r;
        for (i, yi) in y.as_mut_slice().iter_mut().enumerate() {
            let r = [r1, r2, r3, r4].map(|r| r.as_slice()[i]);
            *yi += dense_increment(r, th);
        }
        y
    }
}

/// `y(θ) − y0 = θ r1 + θ(1−θ) r2 + θ²(1−θ) r3 + θ²(1−θ)² r4` (Hairer's continuous
/// extension), nested: what [`DenseStep::at`] adds to the start state.
#[inline]
fn dense_increment([r1, r2, r3, r4]: [f64; 4], th: f64) -> f64 {
    let th1 = 1.0 - th;
    th * (r1 + th1 * (r2 + th * (r3 + th1 * r4)))
}

/// The scaled RMS norm of an error estimate.
fn error_norm(err: &[f64], y0: &[f64], y1: &[f64], tol: &Tolerances) -> f64 {
    let s: f64 = (0..err.len())
        .map(|i| {
            let sc = tol.atol + tol.rtol * y0[i].abs().max(y1[i].abs());
            (err[i] / sc).powi(2)
        })
        .sum();
    (s / err.len().max(1) as f64).sqrt()
}

/// A right-hand side without the clamps of limited integrators ([`Limits::raw`]).
pub type RawRates<'a, S> = &'a mut dyn FnMut(&S) -> S;

/// The limited states of [`integrate`]: the bounds of every state (±∞ for a free one) and,
/// when `f` clamps a limited integrator's rate on its bound, the rates without the clamp.
///
/// `switch`: a function of the state whose sign change marks a kink of `f` (a limiter that
/// starts or stops acting): a step across it is recomputed to end at the crossing, located
/// by bisection on the dense output, so no step straddles the kink.
pub struct Limits<'a, S: State> {
    pub bounds: &'a [(f64, f64)],
    pub raw: Option<RawRates<'a, S>>,
    pub switch: Option<Switch<'a, S>>,
}

/// A switching function ([`Limits::switch`]).
pub type Switch<'a, S> = &'a mut dyn FnMut(&S) -> f64;

impl<'a, S: State> Limits<'a, S> {
    /// Bounds for an `f` without clamp logic and without kinks.
    pub fn new(bounds: &'a [(f64, f64)]) -> Limits<'a, S> {
        Limits {
            bounds,
            raw: None,
            switch: None,
        }
    }
}

/// −1, 0 or +1.
fn sign(v: f64) -> i8 {
    if v > 0.0 {
        1
    } else if v < 0.0 {
        -1
    } else {
        0
    }
}

/// What [`integrate`] did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Stats {
    pub accepted: usize,
    pub rejected: usize,
    pub evaluations: usize,
    /// Bound reached or left (located on the dense output).
    pub events: usize,
    /// The step observer stopped the integration here.
    pub stopped_at: Option<f64>,
    /// The step size fell below `1e-12·(1 + |t|)` here (rates not finite, or an error that
    /// no step controls): the integration stopped; the state returned is the last accepted.
    pub underflow: Option<f64>,
}

/// Zero the rates of the held states.
fn zero_held<S: State>(d: &mut S, held: &S::Mask) {
    for (v, h) in d.as_mut_slice().iter_mut().zip(held.as_ref()) {
        if *h {
            *v = 0.0;
        }
    }
}

/// `f(y)` with the held states' rates set to zero.
fn held_rates<S: State>(f: &mut impl FnMut(&S) -> S, held: &S::Mask, y: &S) -> S {
    let mut d = f(y);
    zero_held(&mut d, held);
    d
}

/// Which states are held: on a bound with the rate not pointing inward (a right-hand side
/// that clamps the state itself reports 0 there).
fn holding<S: State>(x: &S, fx: &S, b: &[(f64, f64)]) -> S::Mask {
    let mut h = x.mask_like();
    let (xs, fs) = (x.as_slice(), fx.as_slice());
    for (i, hi) in h.as_mut().iter_mut().enumerate() {
        *hi = (xs[i] >= b[i].1 && fs[i] >= 0.0) || (xs[i] <= b[i].0 && fs[i] <= 0.0);
    }
    h
}

/// What the held states' rates do at the 16 probes of a step.
enum Probed {
    /// Some held rate points inward at probe `j` (θ = j/16), none before.
    Turns(usize),
    /// Outward at every probe; `certain`: every held state's outward rate `g` stays above
    /// its largest change between neighbouring probes (`min g > max |g_{j+1} − g_j|`), so it
    /// cannot turn inward between probes either.
    Outward { certain: bool },
}

/// The rates `f` the step has already computed at its two ends, which the probes at θ = 0
/// and θ = 1 read instead of evaluating `f` again: at the start state and at the end state
/// ([`DenseStep::end`], the argument of the last stage, FSAL). Not used where the probes'
/// rates are not the stages' (`Limits::raw` given).
struct EndRates<'a, S: State> {
    start: &'a S,
    end: &'a S,
}

/// The release probes of one accepted step: its dense output, the rates `f` the probes
/// read, and those already known at the step's ends.
struct Probes<'a, S: State> {
    dense: &'a DenseStep<S>,
    f: &'a mut dyn FnMut(&S) -> S,
    ends: Option<EndRates<'a, S>>,
}

impl<'a, S: State> Probes<'a, S> {
    /// The probes read `raw` where it is given (the ends' rates then not known), else `f`
    /// with the ends' rates known.
    fn of<'g: 'a, 'h: 'a>(
        dense: &'a DenseStep<S>,
        raw: Option<&'a mut (dyn FnMut(&S) -> S + 'g)>,
        f: &'a mut (dyn FnMut(&S) -> S + 'h),
        ends: EndRates<'a, S>,
    ) -> Probes<'a, S> {
        match raw {
            Some(g) => Probes {
                dense,
                f: g,
                ends: None,
            },
            None => Probes {
                dense,
                f,
                ends: Some(ends),
            },
        }
    }

    /// The state and the rate at θ = j/16: read off [`EndRates`] at the ends, else `f` at
    /// the dense output.
    fn at(&mut self, j: usize) -> (S, S) {
        let (t, hh) = (self.dense.t0, self.dense.h);
        match (&self.ends, j) {
            (Some(k), 0) => (self.dense.at(t), k.start.clone()),
            (Some(k), 16) => (self.dense.end().clone(), k.end.clone()),
            _ => {
                let y = self.dense.at(t + hh * j as f64 / 16.0);
                let d = (self.f)(&y);
                (y, d)
            }
        }
    }
}

/// The held states' outward rates `g` (f on an upper bound, −f on a lower one) at
/// θ = j/16 for the probes `js` (increasing).
fn held_rates_at_probes<S: State>(
    p: &mut Probes<'_, S>,
    held: &S::Mask,
    b: &[(f64, f64)],
    js: impl Iterator<Item = usize>,
) -> Probed {
    let held = held.as_ref();
    // Per state: the smallest outward rate, the largest change between probes, the last.
    let mut lo = p.dense.r[0].zeros_like();
    lo.as_mut_slice().fill(f64::INFINITY);
    let mut jump = lo.zeros_like();
    let mut prev = lo.zeros_like();
    prev.as_mut_slice().fill(f64::NAN);
    let (lo, jump, prev) = (lo.as_mut_slice(), jump.as_mut_slice(), prev.as_mut_slice());
    for j in js {
        let (y, d) = p.at(j);
        let (ys, ds) = (y.as_slice(), d.as_slice());
        for i in (0..held.len()).filter(|i| held[*i]) {
            let g = if ys[i] >= b[i].1 { ds[i] } else { -ds[i] };
            if g < 0.0 {
                return Probed::Turns(j);
            }
            lo[i] = lo[i].min(g);
            if prev[i].is_finite() {
                jump[i] = jump[i].max((g - prev[i]).abs());
            }
            prev[i] = g;
        }
    }
    Probed::Outward {
        certain: (0..held.len()).all(|i| !held[i] || lo[i] > 2.0 * jump[i]),
    }
}

/// Which held states have their rate `f` pointing inward at θ of the step.
fn released<S: State>(
    dense: &DenseStep<S>,
    (t, hh): (f64, f64),
    th: f64,
    held: &S::Mask,
    b: &[(f64, f64)],
    f: &mut dyn FnMut(&S) -> S,
) -> S::Mask {
    let y = dense.at(t + hh * th);
    let d = f(&y);
    let (ys, ds, hd) = (y.as_slice(), d.as_slice(), held.as_ref());
    let mut r = y.mask_like();
    for (i, ri) in r.as_mut().iter_mut().enumerate() {
        *ri = hd[i] && ((ys[i] >= b[i].1 && ds[i] < 0.0) || (ys[i] <= b[i].0 && ds[i] > 0.0));
    }
    r
}

/// Where in the step a held state's rate `f` first turns inward, looking from probe `from`
/// on: `Ok(Some(θ))` (bisected between the probes), `Ok(None)` when none does — certainly,
/// or `short` (the step is no longer than `h_held_max`) — and `Err(())` when the step must
/// be retried shorter (a rate not clearly larger than its change between probes).
fn held_release<S: State>(
    p: &mut Probes<'_, S>,
    held: &S::Mask,
    b: &[(f64, f64)],
    from: usize,
    short: bool,
) -> Result<Option<f64>, ()> {
    // Three of the probes first (θ = from/16, ½, 1): when every held rate is outward there
    // and larger than twice its change between them, it is so at the sixteen too whenever
    // it is monotone between them (each change between the sixteen is then no larger than
    // its half's), and the step keeps its states held without the other looks. Anything
    // else is decided on the sixteen, as without this look. (Five probes cost 5 % more on
    // the adaptive-VI sweeps for the same results; the two ends alone let a release
    // through that the sixteen see.)
    let coarse = std::iter::once(from).chain([8, 16].into_iter().filter(|j| *j > from));
    if let Probed::Outward { certain: true } = held_rates_at_probes(p, held, b, coarse) {
        return Ok(None);
    }
    match held_rates_at_probes(p, held, b, from..=16) {
        Probed::Turns(0) => Ok(Some(0.0)),
        Probed::Turns(j) => {
            // Inward at probe j, outward at j − 1: bisect between them.
            let (mut lo, mut hi) = ((j - 1) as f64 / 16.0, j as f64 / 16.0);
            while hi - lo > 1e-13 {
                let m = 0.5 * (lo + hi);
                let step = (p.dense.t0, p.dense.h);
                if released(p.dense, step, m, held, b, p.f)
                    .as_ref()
                    .iter()
                    .any(|r| *r)
                {
                    hi = m;
                } else {
                    lo = m;
                }
            }
            Ok(Some(hi))
        }
        Probed::Outward { certain } if certain || short => Ok(None),
        Probed::Outward { .. } => Err(()),
    }
}

/// The length of a retry ending at the first sign change of the switching function `sw`
/// from `side` on a rejected step's dense output, when it has one and the retry is at
/// least 10 % shorter than the step (`None` otherwise). The dense output of a rejected step
/// is only an estimate; it serves to choose the next try's length, never as a result: the
/// retry that is accepted ends a little before the kink (the next step then straddles it
/// near its start, where its own estimate is sharp) or a little after it (located on the
/// accepted step and recomputed to end there).
fn kink_in_rejected<S: State>(
    sw: &mut dyn FnMut(&S) -> f64,
    side: i8,
    (t, hh): (f64, f64),
    x: &S,
    y1: &S,
    k: &[S; 7],
) -> Option<f64> {
    let s1 = sign(sw(y1));
    if side == 0 || s1 == 0 || s1 == side || !y1.as_slice().iter().all(|v| v.is_finite()) {
        return None;
    }
    let hi = crossing_on(sw, side, &DenseStep::new(t, hh, x, y1, k));
    (hi <= 0.9).then_some(hh * hi)
}

/// The first θ of the step `dense` at which the switching function `sw` has left `side`,
/// bisected to 1e-12 (the step's end having left it).
fn crossing_on<S: State>(sw: &mut dyn FnMut(&S) -> f64, side: i8, dense: &DenseStep<S>) -> f64 {
    let (mut lo, mut hi) = (0.0, 1.0);
    while hi - lo > 1e-12 {
        let m = 0.5 * (lo + hi);
        if sign(sw(&dense.at(dense.t0 + dense.h * m))) == side {
            lo = m;
        } else {
            hi = m;
        }
    }
    hi
}

/// The earliest θ ∈ (0, 1] at which `event(θ)` holds, if it holds at some of 16 probes:
/// the first probe where it does, refined by bisection to 1e-13.
fn first_event(mut event: impl FnMut(f64) -> bool) -> Option<f64> {
    let n = 16;
    let mut lo = 0.0;
    let mut hi = None;
    for j in 1..=n {
        let th = j as f64 / n as f64;
        if event(th) {
            hi = Some(th);
            break;
        }
        lo = th;
    }
    let mut hi = hi?;
    while hi - lo > 1e-13 {
        let m = 0.5 * (lo + hi);
        if event(m) {
            hi = m;
        } else {
            lo = m;
        }
    }
    Some(hi)
}

/// Integrate `dx/dt = f(x)` from `t0` to `t1` with error control, calling `on_step` with
/// the dense output of every accepted step; `on_step` returning `false` stops the
/// integration at the end of that step (the state there is returned, `Stats::stopped_at`
/// says when).
///
/// States with bounds `b` (±∞ for free ones) are limited integrators, handled as a hybrid
/// system whose mode changes only at located instants: a state on its bound with `f`
/// pushing outward is *held* (its rate is zero for the whole step, so no stage sees a
/// switch); a free state that leaves its bound on the step's dense output, or a held one
/// whose `f` turns inward, is an event, located by bisection on the dense output (to 1e-13
/// of the step); the step is then recomputed to end exactly there, the state is set on its
/// bound (or released), and integration continues. `f` itself needs no clamp logic; if it
/// has some (a limited integrator's rate zero on its bound while pushing outward), `raw`
/// gives the rates without it, which the check for a held state's release needs
/// ([`held_rates_at_probes`]: how far a held rate is from turning inward).
/// Returns the state at `t1` and the counts.
pub fn integrate<S: State>(
    x0: &S,
    (t0, t1): (f64, f64),
    lim: Limits<'_, S>,
    tol: &Tolerances,
    h_init: f64,
    f: &mut impl FnMut(&S) -> S,
    on_step: &mut impl FnMut(&DenseStep<S>) -> bool,
) -> (S, Stats) {
    let b = lim.bounds;
    let n = x0.as_slice().len();
    assert_eq!(b.len(), n, "one bound per state");
    let mut raw = lim.raw;
    let mut switch = lim.switch;
    // The switching function's side at the current state (0: on it, not yet known).
    let mut side = switch.as_deref_mut().map_or(0, |s| sign(s(x0)));
    let mut st = Stats::default();
    let mut x = x0.clone();
    let mut t = t0;
    let mut h = h_init.min(t1 - t0).max(1e-14);
    let fx = f(&x);
    let mut held = holding(&x, &fx, b);
    // `f` at the step's start and at the last stage (the step's end), the held states'
    // rates not zeroed: the release probes' values there ([`EndRates`]).
    let mut f_start = fx.clone();
    let mut f_end = fx.clone();
    let mut k1 = fx;
    zero_held(&mut k1, &held);
    st.evaluations += 1;
    // A free state counts as leaving its bound once it is beyond it by more than the
    // tolerance: a state released at a root of its rate may graze the bound again by
    // rounding, which would otherwise hold and release it at ever shorter intervals (Zeno);
    // such grazes are clamped at the step's end instead.
    let slack = |v: f64| tol.atol + tol.rtol * v.abs();
    let exits = |y: &S, held: &S::Mask| {
        let (ys, hd) = (y.as_slice(), held.as_ref());
        (0..n).any(|i| !hd[i] && (ys[i] < b[i].0 - slack(b[i].0) || ys[i] > b[i].1 + slack(b[i].1)))
    };
    // Whether any state has a finite bound at all (a free system skips the probes).
    let bounded = b.iter().any(|(lo, hi)| lo.is_finite() || hi.is_finite());
    while t < t1 {
        h = h.min(tol.h_max);
        let last = t + h >= t1;
        let hh = if last { t1 - t } else { h };
        // What is too short to be an event (or a retry's length) in this step.
        let tiny = 1e-9 * (t1 - t0).max(hh);
        let (y1, err, k) = dopri5_step(&x, &k1, hh, &mut |y| {
            let mut d = f(y);
            f_end.clone_from(&d);
            zero_held(&mut d, &held);
            d
        });
        st.evaluations += 6;
        let e = error_norm(err.as_slice(), x.as_slice(), y1.as_slice(), tol);
        if e.is_nan() || e > 1.0 {
            st.rejected += 1;
            h = hh
                * if e.is_finite() {
                    (0.9 * e.powf(-0.2)).clamp(0.2, 1.0)
                } else {
                    0.2
                };
            // A kink crossed in the rejected step inflates its error estimate, and the
            // shrinking above would step up to it in several rejected tries; the next try
            // ends where the dense output crosses it instead ([`kink_in_rejected`]). Only a
            // real shortening (by 10 % at least) is taken, so the tries always shrink.
            if let Some(hk) = switch
                .as_deref_mut()
                .and_then(|sw| kink_in_rejected(sw, side, (t, hh), &x, &y1, &k))
            {
                // A kink at the very start (a held state released where the limiter starts
                // to act) is no retry length: the error alone shortens the retry, and the
                // accepted step then finds the crossing at its start (too short to be an
                // event) and takes its end's side; a crossing later in it is still located.
                if hk > tiny {
                    h = hk;
                }
            }
            if h < 1e-12 * (1.0 + t.abs()) {
                st.underflow = Some(t);
                return (x, st);
            }
            continue;
        }
        let dense = DenseStep::new(t, hh, &x, &y1, &k);
        // Events: a free state leaving its bounds, a held one whose rate turns inward.
        // The probes only if some free state's enclosure over the step reaches beyond its
        // bound and slack ([`DenseStep::range`]): otherwise none of them can see an exit.
        let may_exit = bounded
            && (0..n).any(|i| {
                if held.as_ref()[i] || !(b[i].0.is_finite() || b[i].1.is_finite()) {
                    return false;
                }
                let (lo, hi) = dense.range(i);
                lo < b[i].0 - slack(b[i].0) || hi > b[i].1 + slack(b[i].1)
            });
        let exit = if may_exit {
            first_event(|th| exits(&dense.at(t + hh * th), &held)).map(|th_slack| {
                // Detected beyond the slack; located at the bound itself.
                let exact = |th: f64| {
                    let y = dense.at(t + hh * th);
                    let (ys, hd) = (y.as_slice(), held.as_ref());
                    (0..n).any(|i| !hd[i] && (ys[i] < b[i].0 || ys[i] > b[i].1))
                };
                let (mut lo, mut hi) = (0.0, th_slack);
                while hi - lo > 1e-13 {
                    let m = 0.5 * (lo + hi);
                    if exact(m) {
                        hi = m;
                    } else {
                        lo = m;
                    }
                }
                hi
            })
        } else {
            None
        };
        // The states that leave there, through their upper and their lower bound.
        let exited = exit.map(|th| {
            let (mut up, mut down) = (x.mask_like(), x.mask_like());
            let y = dense.at(t + hh * th);
            let (ys, hd) = (y.as_slice(), held.as_ref());
            for (i, (u, d)) in up.as_mut().iter_mut().zip(down.as_mut()).enumerate() {
                *u = !hd[i] && ys[i] > b[i].1;
                *d = !hd[i] && ys[i] < b[i].0;
            }
            (up, down)
        });
        let short = hh <= tol.h_held_max;
        let mut release = if held.as_ref().iter().any(|h| *h) {
            // The held states' outward rates at the 16 probes: a release between two probes
            // that both point outward needs the rate to fall by more than it is; when some
            // rate is not clearly larger than its change between probes, the step is
            // retried shorter (docs/equations.md §8.5), down to `h_held_max`.
            let ends = EndRates {
                start: &f_start,
                end: &f_end,
            };
            let mut probes = Probes::of(&dense, raw.as_deref_mut(), f, ends);
            let found = held_release(&mut probes, &held, b, 0, short);
            match found {
                Ok(r) => r,
                Err(()) => {
                    st.rejected += 1;
                    h = (0.25 * hh).max(tol.h_held_max);
                    continue;
                }
            }
        } else {
            None
        };
        if let Some(r) = release.filter(|r| *r * hh <= tiny && exit.is_none_or(|a| *r <= a)) {
            // A held state released at the very start of the step: free it and redo the
            // step (the mode was wrong for the whole step). The release is looked at again
            // with the probes' rates; a rate within rounding of zero may point outward on
            // the second look (a network's current solve warm-started from elsewhere):
            // then nothing is freed, the state stays held, and the probes go on from the
            // next one — a release later in the step, or the step taken (only when no held
            // rate can turn inward in it, or it is no longer than `h_held_max`), so the
            // loop always makes progress.
            let freed = match raw.as_deref_mut() {
                Some(g) => released(&dense, (t, hh), r, &held, b, g),
                None => released(&dense, (t, hh), r, &held, b, f),
            };
            st.evaluations += 1;
            if freed.as_ref().iter().any(|fr| *fr) {
                for (hd, fr) in held.as_mut().iter_mut().zip(freed.as_ref()) {
                    if *fr {
                        *hd = false;
                    }
                }
                k1 = held_rates(f, &held, &x);
                st.evaluations += 1;
                st.events += 1;
                h = hh;
                continue;
            }
            let ends = EndRates {
                start: &f_start,
                end: &f_end,
            };
            let mut probes = Probes::of(&dense, raw.as_deref_mut(), f, ends);
            let again = held_release(&mut probes, &held, b, 1, short);
            release = match again {
                Ok(r) => r,
                Err(()) => {
                    st.rejected += 1;
                    h = (0.25 * hh).max(tol.h_held_max);
                    continue;
                }
            };
        }
        // A kink crossed: the switching function's sign at the step's end differs.
        let mut end_side = side;
        let crossing = match switch.as_deref_mut() {
            Some(sw) => {
                let s1 = sign(sw(&y1));
                end_side = if s1 != 0 { s1 } else { side };
                if side != 0 && s1 != 0 && s1 != side {
                    let hi = crossing_on(sw, side, &dense);
                    (hi * hh > tiny).then_some(hi)
                } else {
                    None
                }
            }
            None => None,
        };
        let event = [exit, release, crossing]
            .into_iter()
            .flatten()
            .min_by(f64::total_cmp);
        match event {
            // An exit at the very start of the step (a state just released grazing its
            // bound again) is taken at the step's end, clamped: no zero-length steps.
            Some(th) if th < 1.0 && th * hh > tiny => {
                let freed = if release == Some(th) {
                    match raw.as_deref_mut() {
                        Some(g) => released(&dense, (t, hh), th, &held, b, g),
                        None => released(&dense, (t, hh), th, &held, b, f),
                    }
                } else {
                    x.mask_like()
                };
                let hc = hh * th;
                let (mut yc, _, kc) = dopri5_step(&x, &k1, hc, &mut |y| held_rates(f, &held, y));
                st.evaluations += 6;
                let go_on = on_step(&DenseStep::new(t, hc, &x, &yc, &kc));
                if crossing == Some(th) {
                    side = end_side;
                } else if let Some(sw) = switch.as_deref_mut() {
                    let s = sign(sw(&yc));
                    if s != 0 {
                        side = s;
                    }
                }
                // At a located exit the states that left are on their bounds (the step
                // recomputed to end there may stop short of one, by the dense output's
                // error): they are set on them.
                let left = exited.as_ref().filter(|_| exit == Some(th));
                let mut reached = x.mask_like();
                {
                    let (rs, hd) = (reached.as_mut(), held.as_ref());
                    for (i, (v, (lo, hi))) in yc.as_mut_slice().iter_mut().zip(b).enumerate() {
                        let on_hi = *v >= *hi || left.is_some_and(|(u, _)| u.as_ref()[i]);
                        let on_lo = *v <= *lo || left.is_some_and(|(_, d)| d.as_ref()[i]);
                        rs[i] = !hd[i] && (on_hi || on_lo);
                        if on_hi {
                            *v = *hi;
                        } else if on_lo {
                            *v = *lo;
                        }
                    }
                }
                st.accepted += 1;
                st.events += 1;
                t += hc;
                x = yc;
                if !go_on {
                    st.stopped_at = Some(t);
                    return (x, st);
                }
                // Held from here: the states that reached their bound (pushed outward) and
                // those still held; the released ones are free.
                let fx = f(&x);
                f_start.clone_from(&fx);
                let push = holding(&x, &fx, b);
                {
                    let (hd, fr, rs, ps) = (
                        held.as_mut(),
                        freed.as_ref(),
                        reached.as_ref(),
                        push.as_ref(),
                    );
                    for i in 0..n {
                        hd[i] =
                            !fr[i] && (hd[i] || (rs[i] && ps[i]) || (exit == Some(th) && ps[i]));
                    }
                }
                k1 = fx;
                zero_held(&mut k1, &held);
                st.evaluations += 1;
                // After a mode change the next step starts short: a state just released
                // from its bound has a rate near zero that grows, and a long first step
                // whose stages sit on the bound (where a clamping `f` reports zero) would
                // see a plateau that is not there.
                h = hh.min(tol.h_held_max);
            }
            _ => {
                let go_on = on_step(&dense);
                side = end_side;
                st.accepted += 1;
                t = if last { t1 } else { t + hh };
                x = y1;
                if !go_on {
                    st.stopped_at = Some(t);
                    return (x, st);
                }
                let [.., k7] = k;
                k1 = k7;
                std::mem::swap(&mut f_start, &mut f_end);
                let outside = x
                    .as_slice()
                    .iter()
                    .zip(b)
                    .any(|(v, (lo, hi))| v < lo || v > hi);
                if event.is_some() || outside {
                    for (v, (lo, hi)) in x.as_mut_slice().iter_mut().zip(b) {
                        *v = v.clamp(*lo, *hi);
                    }
                    let fx = f(&x);
                    st.evaluations += 1;
                    f_start.clone_from(&fx);
                    held = holding(&x, &fx, b);
                    k1 = fx;
                    zero_held(&mut k1, &held);
                }
                h = hh
                    * if e > 0.0 {
                        (0.9 * e.powf(-0.2)).clamp(0.2, 5.0)
                    } else {
                        5.0
                    };
                if event.is_some() {
                    // A mode change at the step's end: start short (as above).
                    h = h.min(tol.h_held_max);
                }
            }
        }
    }
    (x, st)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn osc(x: &[f64; 2]) -> [f64; 2] {
        [x[1], -x[0]]
    }

    /// rtol 1e-9, atol 1e-11, steps up to 0.5 and held steps checked below 0.01.
    fn held_tolerances() -> Tolerances {
        Tolerances {
            rtol: 1e-9,
            atol: 1e-11,
            h_max: 0.5,
            h_held_max: 0.01,
        }
    }

    /// Uniform numbers in [−1, 1) from a xorshift generator seeded with `seed`.
    fn uniform(mut seed: u64) -> impl FnMut() -> f64 {
        move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
    }

    /// The enclosure of a step's dense output holds every value `at` computes in the step,
    /// and is not much wider than the values' own spread.
    #[test]
    fn the_dense_enclosure_holds_every_probe() {
        let mut rnd = uniform(0x9e37_79b9_7f4a_7c15);
        for _ in 0..2000 {
            let (a, w, c) = (rnd() * 3.0, 1.0 + 5.0 * rnd().abs(), rnd());
            let mut f = |x: &[f64; 2]| [x[1], -w * w * x[0] + c * x[0].powi(2)];
            let x0 = [a, rnd()];
            let h = rnd().abs() * 0.5 + 1e-6;
            let k1 = f(&x0);
            let (y1, _, k) = dopri5_step(&x0, &k1, h, &mut f);
            let d = DenseStep::new(1.0, h, &x0, &y1, &k);
            for i in 0..2 {
                let (lo, hi) = d.range(i);
                let (mut mn, mut mx) = (f64::INFINITY, f64::NEG_INFINITY);
                for j in 0..=1000 {
                    let y = d.at(1.0 + h * j as f64 / 1000.0)[i];
                    assert!(lo <= y && y <= hi, "{lo} ≤ {y} ≤ {hi}");
                    mn = mn.min(y);
                    mx = mx.max(y);
                }
                assert!(hi - lo <= 4.0 * (mx - mn) + 1e-9, "{lo} {hi} vs {mn} {mx}");
            }
        }
    }

    /// `zero_of` finds the zero a bisection of the dense output finds, to 1e-12 s, in a few
    /// evaluations: on 2 000 random steps of a nonlinear oscillator, wherever a state changes
    /// sign between two of 8 probes (the slope it uses is the polynomial's: a wrong one would
    /// stall it on the bisection's pace or leave it off the zero).
    #[test]
    fn zero_of_finds_the_dense_outputs_zero() {
        let mut rnd = uniform(0x2545_f491_4f6c_dd1d);
        let mut found = 0;
        for _ in 0..2000 {
            let (w, c) = (1.0 + 20.0 * rnd().abs(), rnd());
            let mut f = |x: &[f64; 2]| [x[1], -w * w * x[0] + c * x[0].powi(2)];
            let x0 = [rnd(), 3.0 * rnd()];
            let h = rnd().abs() * 0.5 + 1e-6;
            let k1 = f(&x0);
            let (y1, _, k) = dopri5_step(&x0, &k1, h, &mut f);
            let d = DenseStep::new(2.0, h, &x0, &y1, &k);
            for i in 0..2 {
                let t = |j: usize| 2.0 + h * j as f64 / 8.0;
                for j in 0..8 {
                    let (ya, yb) = (d.at(t(j))[i], d.at(t(j + 1))[i]);
                    if ya * yb >= 0.0 {
                        continue;
                    }
                    let (mut lo, mut hi) = (t(j), t(j + 1));
                    while hi - lo > 1e-14 {
                        let m = 0.5 * (lo + hi);
                        if (d.at(m)[i] > 0.0) == (ya > 0.0) {
                            lo = m;
                        } else {
                            hi = m;
                        }
                    }
                    let z = d.zero_of(i, (t(j), t(j + 1)));
                    assert!((z - lo).abs() < 1e-12, "{z} vs {lo} (h = {h})");
                    found += 1;
                }
            }
        }
        assert!(found > 300, "{found} zeros");
    }

    /// Fifth order: halving a fixed step divides the global error by ~32.
    #[test]
    fn dopri5_is_fifth_order() {
        let err = |h: f64| {
            let n = (2.0 / h).round() as usize;
            let mut x = [1.0, 0.0];
            for _ in 0..n {
                let k1 = osc(&x);
                x = dopri5_step(&x, &k1, h, &mut osc).0;
            }
            ((x[0] - 2f64.cos()).powi(2) + (x[1] + 2f64.sin()).powi(2)).sqrt()
        };
        let (e1, e2) = (err(0.1), err(0.05));
        assert!((e1 / e2 - 32.0).abs() < 3.0, "{}", e1 / e2);
    }

    /// The dense output inside one step: local error O(h⁵) (halving h divides it by ~32),
    /// and it interpolates the step's end points exactly.
    #[test]
    fn dense_output_is_accurate_inside_the_step() {
        let mid_err = |h: f64| {
            let x0 = [1.0, 0.0];
            let k1 = osc(&x0);
            let (y1, _, k) = dopri5_step(&x0, &k1, h, &mut osc);
            let d = DenseStep::new(0.0, h, &x0, &y1, &k);
            assert_eq!(d.at(0.0), x0);
            assert!((d.at(h)[0] - y1[0]).abs() < 1e-15);
            let y = d.at(0.37 * h);
            let t = 0.37 * h;
            ((y[0] - t.cos()).powi(2) + (y[1] + t.sin()).powi(2)).sqrt()
        };
        let r = mid_err(0.2) / mid_err(0.1);
        assert!(r > 25.0 && r < 40.0, "ratio {r}");
    }

    /// Error control: over ten periods of the oscillator the global error follows the
    /// tolerance (about ten times smaller error for ten times tighter tolerances) and the
    /// step count grows like tol^(-1/5).
    #[test]
    fn error_follows_the_tolerance() {
        let free = [(f64::NEG_INFINITY, f64::INFINITY); 2];
        let run = |rtol: f64| {
            let tol = Tolerances {
                rtol,
                atol: rtol * 1e-3,
                h_max: f64::INFINITY,
                h_held_max: f64::INFINITY,
            };
            let (x, st) = integrate(
                &[1.0, 0.0],
                (0.0, 20.0 * std::f64::consts::PI),
                Limits::new(&free),
                &tol,
                1e-3,
                &mut osc,
                &mut |_| true,
            );
            ((x[0] - 1.0).hypot(x[1]), st)
        };
        let (e6, s6) = run(1e-6);
        let (e8, s8) = run(1e-8);
        assert!(e6 < 1e-4 && e8 < 1e-6, "{e6} {e8}");
        assert!(e6 / e8 > 20.0, "{}", e6 / e8);
        let growth = s8.accepted as f64 / s6.accepted as f64;
        assert!(
            (2.0..3.5).contains(&growth),
            "{growth} = {} / {}",
            s8.accepted,
            s6.accepted
        );
    }

    /// Free states `[x, y]` from 0 over `(0, t1)` with a switching function: the end
    /// state, the counts and every step's end.
    fn switched(
        f: &mut impl FnMut(&[f64; 2]) -> [f64; 2],
        sw: &mut dyn FnMut(&[f64; 2]) -> f64,
        t1: f64,
        tol: &Tolerances,
        h0: f64,
    ) -> ([f64; 2], Stats, Vec<f64>) {
        let free = [(f64::NEG_INFINITY, f64::INFINITY); 2];
        let mut ends = vec![];
        let lim = Limits {
            bounds: &free,
            raw: None,
            switch: Some(sw),
        };
        let (x, st) = integrate(&[0.0, 0.0], (0.0, t1), lim, tol, h0, f, &mut |d| {
            ends.push(d.t0 + d.h);
            true
        });
        (x, st, ends)
    }

    /// Tolerances without step limits.
    fn unlimited(rtol: f64, atol: f64) -> Tolerances {
        Tolerances {
            rtol,
            atol,
            h_max: f64::INFINITY,
            h_held_max: f64::INFINITY,
        }
    }

    /// A kink of `f` (y' = (x − 0.3)⁺ with x = t) marked by a switching function is a step
    /// end, located on the dense output: each piece is a polynomial DOPRI5 integrates
    /// exactly, so y(1) = 0.7²/2 to rounding even at a loose tolerance (without the switch
    /// a step straddles the kink).
    #[test]
    fn a_kink_marked_by_a_switch_is_a_step_end() {
        let free = [(f64::NEG_INFINITY, f64::INFINITY); 2];
        let tol = unlimited(1e-4, 1e-6);
        let mut f = |s: &[f64; 2]| [1.0, (s[0] - 0.3).max(0.0)];
        let (x, _, ends) = switched(&mut f, &mut |s| s[0] - 0.3, 1.0, &tol, 0.5);
        assert!((x[1] - 0.245).abs() < 1e-12, "{}", x[1]);
        assert!(ends.iter().any(|t| (t - 0.3).abs() < 1e-11), "{ends:?}");
        let (y, _) = integrate(
            &[0.0, 0.0],
            (0.0, 1.0),
            Limits::new(&free),
            &tol,
            0.5,
            &mut f,
            &mut |_| true,
        );
        assert!(
            (y[1] - 0.245).abs() > 1e-10,
            "the kink costs accuracy without it: {}",
            y[1]
        );
    }

    /// A step that straddles a marked kink is rejected on its inflated error estimate; the
    /// next try ends where that step's dense output crosses the kink, so a kink costs a try
    /// or two, not a cascade of shrinking ones. Nine kinks (y' = 50·(sin 2πx)⁺, x = t, a kink
    /// at every half period) at rtol 1e-8: the crossings are step ends, y(5) is the closed
    /// form 250/π to the tolerance, and 20 tries are rejected in all (115 when the retry
    /// takes the error estimate's shrinking alone; 1 438 evaluations against 593).
    #[test]
    fn a_kink_costs_a_try_or_two() {
        use std::f64::consts::PI;
        let tol = unlimited(1e-8, 1e-10);
        let mut f = |s: &[f64; 2]| [1.0, 50.0 * (2.0 * PI * s[0]).sin().max(0.0)];
        let (x, st, ends) = switched(&mut f, &mut |s| (2.0 * PI * s[0]).sin(), 5.0, &tol, 0.01);
        let exact = 50.0 * 5.0 / PI;
        assert!(
            (x[1] - exact).abs() < 1e-6 * exact,
            "y(5) = {} vs {exact}",
            x[1]
        );
        for k in 1..10 {
            let tk = 0.5 * k as f64;
            assert!(
                ends.iter().any(|t| (t - tk).abs() < 1e-10),
                "a step ends at {tk}: {ends:?}"
            );
        }
        assert!(st.rejected <= 30, "{st:?}");
    }

    /// A limited state driven into its bound: the crossing is located on the dense output
    /// (x = t − 0.37 reaches 0.5 at t = 0.87) and y' = x integrates the piecewise-linear x
    /// exactly: y(1) = 0.87²/2 − 0.37·0.87 + 0.5·0.13 (the case `rk4_located` gets wrong).
    #[test]
    fn a_bound_crossing_is_located_exactly() {
        let b = [(f64::NEG_INFINITY, 0.5), (f64::NEG_INFINITY, f64::INFINITY)];
        // No clamp logic in f: the integrator holds x on its bound.
        let mut f = |s: &[f64; 2]| [1.0, s[0]];
        let tol = Tolerances {
            rtol: 1e-10,
            atol: 1e-12,
            h_max: f64::INFINITY,
            h_held_max: f64::INFINITY,
        };
        let mut ends = vec![];
        let (x, _) = integrate(
            &[-0.37, 0.0],
            (0.0, 1.0),
            Limits::new(&b),
            &tol,
            0.1,
            &mut f,
            &mut |d| {
                ends.push(d.t0 + d.h);
                true
            },
        );
        let exact = 0.87_f64.powi(2) / 2.0 - 0.37 * 0.87 + 0.5 * 0.13;
        assert_eq!(x[0], 0.5);
        assert!((x[1] - exact).abs() < 1e-10, "y(1) = {} vs {exact}", x[1]);
        assert!(
            ends.iter().any(|t| (t - 0.87).abs() < 1e-11),
            "a step ends at the crossing: {ends:?}"
        );
    }

    /// Bound crossings from 400 starting points, x' = 1 + 0.3 sin 5τ (τ' = 1) under x ≤ 0.5,
    /// f without clamp logic: wherever the step recomputed to end at the located crossing
    /// stops (on the bound, beyond it, or a rounding short of it), the state is held from
    /// there: no later step's dense output has x beyond the bound. (Before, a state left a
    /// rounding short of its bound stayed free and ran past it for a whole step, clamped
    /// only at that step's end: by up to 0.1 here.) The recomputed crossing step itself ends
    /// within the dense output's error of the bound (4e-8 at worst here, at rtol 1e-8) and
    /// is set on it.
    #[test]
    fn a_state_stopped_a_rounding_short_of_its_bound_is_held() {
        let b = [(f64::NEG_INFINITY, 0.5), (f64::NEG_INFINITY, f64::INFINITY)];
        let mut f = |s: &[f64; 2]| [1.0 + 0.3 * (5.0 * s[1]).sin(), 1.0];
        let tol = unlimited(1e-8, 1e-10);
        let mut worst: (f64, f64) = (0.0, 0.0);
        for j in 0..400 {
            let x0 = -0.45 + 0.9 * j as f64 / 400.0;
            let mut over = 0.0_f64;
            let (x, _) = integrate(
                &[x0, 0.0],
                (0.0, 2.0),
                Limits::new(&b),
                &tol,
                0.1,
                &mut f,
                &mut |d| {
                    for k in 0..=16 {
                        over = over.max(d.at(d.t0 + d.h * k as f64 / 16.0)[0] - 0.5);
                    }
                    true
                },
            );
            assert_eq!(x[0], 0.5, "x0 = {x0}");
            if over > worst.0 {
                worst = (over, x0);
            }
        }
        assert!(
            worst.0 <= 1e-7,
            "x beyond its bound by {:e} (x0 = {})",
            worst.0,
            worst.1
        );
    }

    /// Held and released: x' = 1 − τ (τ' = 1) under x ≤ 0.5 from x = 0.4 reaches the bound
    /// at τc = 1 − √0.8, is held while its rate pushes outward, and is released exactly at
    /// τ = 1, then x = 0.5 − (τ − 1)²/2: x(2) = 0; y' = x integrates the three pieces,
    /// y(2) = 0.4τc + τc²/2 − τc³/6 + 0.5(1 − τc) + 1/3.
    #[test]
    fn a_held_state_is_released_when_its_rate_turns_inward() {
        let b = [
            (f64::NEG_INFINITY, 0.5),
            (f64::NEG_INFINITY, f64::INFINITY),
            (f64::NEG_INFINITY, f64::INFINITY),
        ];
        let mut f = |s: &[f64; 3]| [1.0 - s[1], 1.0, s[0]];
        let tol = Tolerances {
            rtol: 1e-11,
            atol: 1e-13,
            h_max: f64::INFINITY,
            h_held_max: f64::INFINITY,
        };
        let (x, st) = integrate(
            &[0.4, 0.0, 0.0],
            (0.0, 2.0),
            Limits::new(&b),
            &tol,
            0.05,
            &mut f,
            &mut |_| true,
        );
        let tc = 1.0 - 0.8_f64.sqrt();
        let y = 0.4 * tc + tc * tc / 2.0 - tc.powi(3) / 6.0 + 0.5 * (1.0 - tc) + 1.0 / 3.0;
        assert!(x[0].abs() < 1e-10, "x(2) = {}", x[0]);
        assert!((x[2] - y).abs() < 1e-9, "y(2) = {} vs {y}", x[2]);
        assert_eq!(st.events, 2, "{st:?}");
    }

    /// A held state whose rate sits within rounding of zero, pointing inward on one look and
    /// outward on the next (a network's current solve warm-started from a different guess),
    /// stays held and the integration goes on: before, the release at the step's start was
    /// confirmed by nothing, and the same step was retried for ever. x ≤ 0.5 is held at its
    /// bound; y' = 1 runs beside it, so y(2) = 2 shows the run ended.
    #[test]
    fn a_release_that_a_second_look_denies_does_not_stall_the_run() {
        let b = [(f64::NEG_INFINITY, 0.5), (f64::NEG_INFINITY, f64::INFINITY)];
        let calls = std::cell::Cell::new(0_u64);
        // On the bound the raw rate points inward (−1e-18) only right after a call of the
        // clamped f, so the probes see a release and the second look does not.
        let after_f = std::cell::Cell::new(false);
        let count = || {
            calls.set(calls.get() + 1);
            assert!(calls.get() < 1_000_000, "the integration does not progress");
        };
        let mut f = |s: &[f64; 2]| {
            count();
            after_f.set(true);
            [if s[0] >= 0.5 { 0.0 } else { 1.0 }, 1.0]
        };
        let mut raw = |s: &[f64; 2]| {
            count();
            let inward = after_f.replace(false);
            let x = match (s[0] >= 0.5, inward) {
                (true, true) => -1e-18,
                (true, false) => 1e-18,
                (false, _) => 1.0,
            };
            [x, 1.0]
        };
        let tol = Tolerances {
            rtol: 1e-9,
            atol: 1e-11,
            h_max: 0.1,
            h_held_max: 0.01,
        };
        let lim = Limits {
            bounds: &b,
            raw: Some(&mut raw),
            switch: None,
        };
        let (x, st) = integrate(
            &[0.5, 0.0],
            (0.0, 2.0),
            lim,
            &tol,
            0.01,
            &mut f,
            &mut |_| true,
        );
        assert!(st.underflow.is_none(), "{st:?}");
        assert!((x[1] - 2.0).abs() < 1e-9, "y(2) = {}", x[1]);
        assert!((x[0] - 0.5).abs() < 1e-9, "x stays on its bound: {}", x[0]);
    }

    /// The release probes at a step's ends read `f` off the stages ([`EndRates`]) instead
    /// of evaluating it: the same runs, step for step, as those whose probes all evaluate
    /// it (`Limits::raw` set to `f` itself, where nothing is read off). x' = cos ωτ − 0.2 +
    /// 0.3·sin 7y under −0.5 ≤ x ≤ 0.5, y' = x + 1, for slow to fast ω: the state is held
    /// on either bound and released again and again, with held rates that change from step
    /// to step.
    #[test]
    fn the_release_probes_read_the_step_ends_rates_off_the_stages() {
        let b = [
            (-0.5, 0.5),
            (f64::NEG_INFINITY, f64::INFINITY),
            (f64::NEG_INFINITY, f64::INFINITY),
        ];
        let tol = held_tolerances();
        for w in [0.7, 3.0, 11.0, 40.0] {
            let rhs = |s: &[f64; 3]| {
                [
                    (w * s[1]).cos() - 0.2 + 0.3 * (7.0 * s[2]).sin(),
                    1.0,
                    s[0] + 1.0,
                ]
            };
            let run = |evaluate_all: bool| {
                let (mut f, mut g) = (rhs, rhs);
                let mut steps = Vec::new();
                let lim = Limits {
                    bounds: &b,
                    raw: if evaluate_all { Some(&mut g) } else { None },
                    switch: None,
                };
                let (x, st) = integrate(
                    &[0.0, 0.0, 0.0],
                    (0.0, 12.0),
                    lim,
                    &tol,
                    0.01,
                    &mut f,
                    &mut |d| {
                        steps.push((d.t0, d.h, d.at(d.t0 + d.h)));
                        true
                    },
                );
                (x, st.events, steps)
            };
            let (read, evaluated) = (run(false), run(true));
            assert!(read.1 >= 8, "ω = {w}: {} events", read.1);
            assert_eq!(read.2.len(), evaluated.2.len(), "ω = {w}: steps");
            let first = read.2.iter().zip(&evaluated.2).position(|(a, e)| a != e);
            assert!(first.is_none(), "ω = {w}: step {first:?} differs");
            assert_eq!(read.0, evaluated.0, "ω = {w}");
        }
    }

    /// A run-time sized state (`Vec`, the networks' engine) takes exactly the steps of the
    /// same system as an array, bit for bit, through a bound and a kink crossed twice.
    #[test]
    fn a_vec_state_integrates_exactly_as_an_array() {
        let b = [
            (f64::NEG_INFINITY, 0.5),
            (f64::NEG_INFINITY, f64::INFINITY),
            (f64::NEG_INFINITY, f64::INFINITY),
        ];
        let tol = held_tolerances();
        let rhs = |s: &[f64]| [1.0 - s[1], 1.0, s[0] + (s[0] - 0.2).max(0.0)];
        let mut steps_a = Vec::new();
        let (xa, sa) = {
            let mut f = |s: &[f64; 3]| rhs(s);
            let mut sw = |s: &[f64; 3]| s[0] - 0.2;
            let lim = Limits {
                bounds: &b,
                raw: None,
                switch: Some(&mut sw),
            };
            integrate(
                &[0.0, 0.0, 0.0],
                (0.0, 2.0),
                lim,
                &tol,
                0.05,
                &mut f,
                &mut |d| {
                    steps_a.push((d.t0, d.h, d.at(d.t0 + 0.3 * d.h)));
                    true
                },
            )
        };
        let mut steps_v = Vec::new();
        let (xv, sv) = {
            let mut f = |s: &Vec<f64>| rhs(s).to_vec();
            let mut sw = |s: &Vec<f64>| s[0] - 0.2;
            let lim = Limits {
                bounds: &b,
                raw: None,
                switch: Some(&mut sw),
            };
            integrate(
                &vec![0.0; 3],
                (0.0, 2.0),
                lim,
                &tol,
                0.05,
                &mut f,
                &mut |d| {
                    let y = d.at(d.t0 + 0.3 * d.h);
                    steps_v.push((d.t0, d.h, [y[0], y[1], y[2]]));
                    true
                },
            )
        };
        // The kink, x = τ − τ²/2 = 0.2, crossed up and down, each at a step's end (to the
        // run's `tiny`: a retry may land within it of the kink).
        for tk in [1.0 - 0.6_f64.sqrt(), 1.0 + 0.6_f64.sqrt()] {
            assert!(
                steps_a.iter().any(|(t0, _, _)| (t0 - tk).abs() < 1e-8),
                "a step starts at the kink {tk}: {sa:?}"
            );
        }
        assert_eq!(sa, sv);
        assert_eq!(steps_a, steps_v);
        assert_eq!(xa.to_vec(), xv);
    }

    /// Rates that stop being finite stop the integration with `underflow` set, instead of
    /// shrinking the step for ever.
    #[test]
    fn non_finite_rates_stop_the_integration() {
        let free = [(f64::NEG_INFINITY, f64::INFINITY)];
        let tol = Tolerances {
            rtol: 1e-8,
            atol: 1e-10,
            h_max: 1.0,
            h_held_max: 1.0,
        };
        let mut f = |s: &[f64; 1]| [if s[0] < 0.5 { 1.0 } else { f64::NAN }];
        let (x, st) = integrate(
            &[0.0],
            (0.0, 2.0),
            Limits::new(&free),
            &tol,
            0.1,
            &mut f,
            &mut |_| true,
        );
        let t = st.underflow.expect("stopped");
        assert!(t <= 0.5 && t > 0.3, "{st:?}");
        assert!(x[0] <= 0.5 && (x[0] - t).abs() < 1e-9, "{x:?} at {t}");
    }
}
