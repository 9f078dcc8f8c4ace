//! Current limiters of the GFM inverter and their quasi-static (phasor) solution
//! (docs/equations.md §3).

use num_complex::Complex64;

use crate::network::Thevenin;

/// PI gains of the adaptive VI's ΔV loop (paper Fig. 3, which is missing; gains are ours,
/// see docs/equations.md §3.3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptivePi {
    pub kp: f64,
    pub ki: f64,
    /// Output (and integrator) clamp: ΔV ∈ [0, dv_max].
    pub dv_max: f64,
}

/// A current-limiting strategy. Every match on it lives in this module.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CurrentLimiter {
    /// No limitation: `V_ref = E_ref`.
    None,
    /// Variable VI with a constant gain `k_vi` (eq. 9).
    VariableVi {
        i_th: f64,
        i_max: f64,
        alpha: f64,
        k_vi: f64,
    },
    /// Adaptive VI: ΔV from a PI on `I − I_max` (eq. 7 with ΔV(t)).
    AdaptiveVi {
        i_th: f64,
        i_max: f64,
        alpha: f64,
        pi: AdaptivePi,
    },
    /// Current-reference saturation, circular: `|i_ref| ≤ I_max` (M40–M41).
    SatCircular { i_max: f64 },
    /// Current-reference saturation, d-priority: `|i_d| ≤ I_max`, then
    /// `|i_q| ≤ √(I_max² − i_d²)` (M40, M42).
    SatD { i_max: f64 },
    /// Current-reference saturation, q-priority (M40, M42 with d and q swapped).
    SatQ { i_max: f64 },
    /// Variable VI (as `VariableVi`) plus circular saturation of the current reference at
    /// `i_sat` (M43).
    Hybrid {
        i_th: f64,
        i_max: f64,
        alpha: f64,
        k_vi: f64,
        i_sat: f64,
    },
}

/// The kind of a current limiter (`limiter.kind`): the one name of each strategy that model,
/// theory, study and every output file share.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum LimiterKind {
    None,
    Variable,
    Adaptive,
    SatCircular,
    SatD,
    SatQ,
    Hybrid,
}

impl LimiterKind {
    /// Every kind, the paper's three first.
    pub const ALL: [LimiterKind; 7] = [
        LimiterKind::None,
        LimiterKind::Variable,
        LimiterKind::Adaptive,
        LimiterKind::SatCircular,
        LimiterKind::SatD,
        LimiterKind::SatQ,
        LimiterKind::Hybrid,
    ];
    /// The paper's strategies (no limitation, variable VI, adaptive VI).
    pub const PAPER: [LimiterKind; 3] = [
        LimiterKind::None,
        LimiterKind::Variable,
        LimiterKind::Adaptive,
    ];
    /// The names a file may choose, in [`LimiterKind::ALL`] order.
    pub const NAMES: &'static [&'static str] = &[
        "none",
        "variable",
        "adaptive",
        "sat_circular",
        "sat_d",
        "sat_q",
        "hybrid",
    ];

    /// The name in files (`sat_circular`).
    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }

    pub fn parse(s: &str) -> Option<LimiterKind> {
        LimiterKind::ALL.into_iter().find(|k| k.name() == s)
    }

    /// As a person reads it (`circular current-reference saturation`).
    pub fn label(self) -> &'static str {
        match self {
            LimiterKind::None => "no limitation",
            LimiterKind::Variable => "variable VI",
            LimiterKind::Adaptive => "adaptive VI",
            LimiterKind::SatCircular => "circular saturation",
            LimiterKind::SatD => "d-priority saturation",
            LimiterKind::SatQ => "q-priority saturation",
            LimiterKind::Hybrid => "hybrid VI + saturation",
        }
    }
}

impl gfmswing_params::Choice for LimiterKind {
    const NAMES: &'static [&'static str] = LimiterKind::NAMES;
    fn name(self) -> &'static str {
        LimiterKind::name(self)
    }
    fn parse(s: &str) -> Option<LimiterKind> {
        LimiterKind::parse(s)
    }
}

/// What drives the swing: a GFM inverter under a current limiter, or the classical
/// synchronous generator of the paper's baseline.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Strategy {
    Gfm(LimiterKind),
    Sg,
}

impl Strategy {
    /// The paper's four columns: no limitation, variable VI, adaptive VI, SG.
    pub const PAPER: [Strategy; 4] = [
        Strategy::Gfm(LimiterKind::None),
        Strategy::Gfm(LimiterKind::Variable),
        Strategy::Gfm(LimiterKind::Adaptive),
        Strategy::Sg,
    ];

    /// The name in files (`none` … `hybrid`, `sg`).
    pub fn name(self) -> &'static str {
        match self {
            Strategy::Gfm(k) => k.name(),
            Strategy::Sg => "sg",
        }
    }

    pub fn parse(s: &str) -> Option<Strategy> {
        match s {
            "sg" => Some(Strategy::Sg),
            _ => LimiterKind::parse(s).map(Strategy::Gfm),
        }
    }

    /// As a person reads it (`adaptive VI`, `synchronous generator`).
    pub fn label(self) -> &'static str {
        match self {
            Strategy::Gfm(k) => k.label(),
            Strategy::Sg => "synchronous generator",
        }
    }
}

/// Shape of a current-reference saturation (M40), in the GFM's dq frame (E_ref on d).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SatShape {
    /// `i·min(1, I_lim/|i|)`.
    Circular,
    /// `i_d = clamp(i_d, ±I_lim)`, `i_q = clamp(i_q, ±√(I_lim² − i_d²))`.
    DPriority,
    /// `i_q = clamp(i_q, ±I_lim)`, `i_d = clamp(i_d, ±√(I_lim² − i_q²))`.
    QPriority,
}

const J: Complex64 = Complex64 { re: 0.0, im: 1.0 };

impl SatShape {
    /// The saturated reference.
    #[inline]
    pub fn clip(self, i: Complex64, lim: f64) -> Complex64 {
        match self {
            SatShape::Circular => {
                let m = mag(i);
                if m > lim {
                    i * (lim / m)
                } else {
                    i
                }
            }
            SatShape::DPriority => {
                let d = i.re.clamp(-lim, lim);
                let qm = (lim * lim - d * d).max(0.0).sqrt();
                Complex64::new(d, i.im.clamp(-qm, qm))
            }
            // q-priority is d-priority in coordinates rotated by −90° (q → d).
            SatShape::QPriority => J * SatShape::DPriority.clip(-J * i, lim),
        }
    }
}

/// `k_VI = ΔV / ((I_max − I_th) I_max √(1+α²))` (paper eq. 7).
#[inline]
pub fn k_vi(dv: f64, i_max: f64, i_th: f64, alpha: f64) -> f64 {
    dv / k_vi_denominator(i_max, i_th, alpha)
}

/// The denominator of [`k_vi`], `(I_max − I_th) I_max √(1+α²)`: the voltage drop of
/// `k_VI = 1` at `I_max` (eq. 7).
#[inline]
pub fn k_vi_denominator(i_max: f64, i_th: f64, alpha: f64) -> f64 {
    (i_max - i_th) * i_max * (1.0 + alpha * alpha).sqrt()
}

/// `Z_VI = k_VI (I − I_th)(1 + jα)` for `I > I_th`, else 0 (paper eq. 1–2).
#[inline]
pub fn vi_impedance(k: f64, alpha: f64, i: f64, i_th: f64) -> Complex64 {
    if i > i_th {
        let r = k * (i - i_th);
        Complex64::new(r, alpha * r)
    } else {
        Complex64::new(0.0, 0.0)
    }
}

/// `|z|` without libm's overflow-safe `hypot` (several times slower, and per-unit magnitudes
/// are nowhere near overflow).
#[inline]
pub fn mag(z: Complex64) -> f64 {
    z.norm_sqr().sqrt()
}

/// `r·e^{jθ}` (`Complex64::from_polar`'s formula) with libm's sincos (musl's, error below
/// 1 ulp): one call for both, ≈ 70 instructions against glibc's separate sin and cos.
#[inline]
pub fn polar(r: f64, theta: f64) -> Complex64 {
    let (s, c) = libm::sincos(theta);
    Complex64::new(r * c, r * s)
}

/// The quasi-static operating point for one value of δ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QsPoint {
    /// Inverter current phasor (GFM frame).
    pub i: Complex64,
    /// Virtual impedance in force.
    pub z_vi: Complex64,
    /// PCC voltage `E_ref − Z_VI·I` (eq. 4–6).
    pub v_pcc: Complex64,
}

impl QsPoint {
    /// Active power at the PCC, `P = Re(V_PCC · I*)` (eq. 28).
    #[inline]
    pub fn p(&self) -> f64 {
        (self.v_pcc * self.i.conj()).re
    }
}

impl CurrentLimiter {
    pub fn kind(&self) -> LimiterKind {
        match self {
            CurrentLimiter::None => LimiterKind::None,
            CurrentLimiter::VariableVi { .. } => LimiterKind::Variable,
            CurrentLimiter::AdaptiveVi { .. } => LimiterKind::Adaptive,
            CurrentLimiter::SatCircular { .. } => LimiterKind::SatCircular,
            CurrentLimiter::SatD { .. } => LimiterKind::SatD,
            CurrentLimiter::SatQ { .. } => LimiterKind::SatQ,
            CurrentLimiter::Hybrid { .. } => LimiterKind::Hybrid,
        }
    }
    /// The kind's name in files.
    pub fn name(&self) -> &'static str {
        self.kind().name()
    }
    /// The saturation applied to the current reference, `(shape, I_lim)`, if any.
    pub fn saturation(&self) -> Option<(SatShape, f64)> {
        match *self {
            CurrentLimiter::None
            | CurrentLimiter::VariableVi { .. }
            | CurrentLimiter::AdaptiveVi { .. } => None,
            CurrentLimiter::SatCircular { i_max } => Some((SatShape::Circular, i_max)),
            CurrentLimiter::SatD { i_max } => Some((SatShape::DPriority, i_max)),
            CurrentLimiter::SatQ { i_max } => Some((SatShape::QPriority, i_max)),
            CurrentLimiter::Hybrid { i_sat, .. } => Some((SatShape::Circular, i_sat)),
        }
    }
    /// The variable VI in force, `(I_th, α, k_VI)` (variable and hybrid).
    pub fn fixed_vi(&self) -> Option<(f64, f64, f64)> {
        match *self {
            CurrentLimiter::VariableVi {
                i_th, alpha, k_vi, ..
            }
            | CurrentLimiter::Hybrid {
                i_th, alpha, k_vi, ..
            } => Some((i_th, alpha, k_vi)),
            _ => None,
        }
    }
    /// The unlimited current magnitude `|E_ref − V_th|/|Z_th|` at which the limiter starts
    /// to act — `I_th` for the VIs and the hybrid's VI, `I_max` for circular saturation —
    /// where the network solution has a kink. For the adaptive VI this is the lowest it can
    /// be, its PI's integrator high enough ([`CurrentLimiter::onset_current`] gives it at
    /// any integrator state). `None` without a limiter and for the d/q-priority
    /// saturations, whose kinks depend on the current's angle (left to the error control).
    pub fn activation_current(&self) -> Option<f64> {
        match *self {
            CurrentLimiter::VariableVi { i_th, .. }
            | CurrentLimiter::AdaptiveVi { i_th, .. }
            | CurrentLimiter::Hybrid { i_th, .. } => Some(i_th),
            CurrentLimiter::SatCircular { i_max } => Some(i_max),
            CurrentLimiter::None | CurrentLimiter::SatD { .. } | CurrentLimiter::SatQ { .. } => {
                None
            }
        }
    }

    /// [`CurrentLimiter::activation_current`] with the adaptive PI's integrator at `x`,
    /// where the adaptive engines locate the kink. The adaptive VI's resistance
    /// `k(I)(I − I_th)⁺`, with `k ∝ clamp(kp (I − I_max) + x, 0, ΔV_max)`, is positive at the
    /// unlimited current `I_u` only when `I_u` exceeds both `I_th` and `I_max − x/kp`: held
    /// at `x = 0` (the PI at rest) it starts at `I_max`, not at `I_th`. Other limiters
    /// ignore `x`.
    pub fn onset_current(&self, x: f64) -> Option<f64> {
        match *self {
            CurrentLimiter::AdaptiveVi {
                i_th, i_max, pi, ..
            } => Some(if pi.kp > 0.0 {
                i_th.max(i_max - x / pi.kp)
            } else if x > 0.0 {
                i_th
            } else {
                // Never (finite, so that a margin times 0 is 0 and not NaN).
                f64::MAX
            }),
            _ => self.activation_current(),
        }
    }

    /// `(I_th, I_max)` when limited. A pure saturation acts exactly where it limits:
    /// `(I_max, I_max)`.
    pub fn thresholds(&self) -> Option<(f64, f64)> {
        match *self {
            CurrentLimiter::None => None,
            CurrentLimiter::VariableVi { i_th, i_max, .. }
            | CurrentLimiter::AdaptiveVi { i_th, i_max, .. }
            | CurrentLimiter::Hybrid { i_th, i_max, .. } => Some((i_th, i_max)),
            CurrentLimiter::SatCircular { i_max }
            | CurrentLimiter::SatD { i_max }
            | CurrentLimiter::SatQ { i_max } => Some((i_max, i_max)),
        }
    }

    /// Steady (settled) quasi-static solution: for adaptive VI, the PI at rest, so the
    /// current is held at exactly `I_max` whenever the unlimited current would exceed it
    /// (eq. 24), and no VI acts otherwise.
    pub fn settled(&self, e_ref: Complex64, th: Thevenin) -> QsPoint {
        self.settled_behind(e_ref, th.v, &Behind::new(th.z))
    }

    /// [`CurrentLimiter::settled`] behind an impedance prepared once ([`Behind`]).
    pub fn settled_behind(&self, e_ref: Complex64, v_th: Complex64, zb: &Behind) -> QsPoint {
        let th = Thevenin { v: v_th, z: zb.z };
        let de = e_ref - th.v;
        match *self {
            CurrentLimiter::None => unlimited(e_ref, de, zb),
            CurrentLimiter::VariableVi {
                i_th, alpha, k_vi, ..
            } => solve_vi_loop(e_ref, de, zb, alpha, (i_th, i_th), || 1.0, |_| (k_vi, 0.0)),
            CurrentLimiter::AdaptiveVi { i_max, alpha, .. } => {
                let i_u = mag(de) / zb.zn;
                if i_u <= i_max {
                    return unlimited(e_ref, de, zb);
                }
                // |Z + t w| = |ΔE| / I_max with w = 1 + jα, t ≥ 0: the smallest root.
                let w = Complex64::new(1.0, alpha);
                let rad = mag(de) / i_max;
                let b = (th.z * w.conj()).re;
                let c = th.z.norm_sqr() - rad * rad;
                let disc = (b * b - w.norm_sqr() * c).max(0.0);
                let t = (-b + disc.sqrt()) / w.norm_sqr();
                let z_vi = w * t;
                let i = de / (th.z + z_vi);
                QsPoint {
                    i,
                    z_vi,
                    v_pcc: e_ref - z_vi * i,
                }
            }
            CurrentLimiter::SatCircular { i_max } => {
                sat_circular(e_ref, th, th.z, i_max).unwrap_or_else(|| unlimited(e_ref, de, zb))
            }
            CurrentLimiter::SatD { i_max } => sat_priority(e_ref, th, zb, i_max, false),
            CurrentLimiter::SatQ { i_max } => sat_priority(e_ref, th, zb, i_max, true),
            CurrentLimiter::Hybrid {
                i_th,
                alpha,
                k_vi,
                i_sat,
                ..
            } => {
                let p = solve_vi_loop(e_ref, de, zb, alpha, (i_th, i_th), || 1.0, |_| (k_vi, 0.0));
                if mag(p.i) <= i_sat {
                    return p;
                }
                let z_base = th.z + vi_impedance(k_vi, alpha, i_sat, i_th);
                sat_circular(e_ref, th, z_base, i_sat).unwrap_or(p)
            }
        }
    }

    /// Quasi-static solution with the adaptive PI integrator at state `x` (ΔV is then
    /// `clamp(kp (I − I_max) + x, 0, dv_max)`, an algebraic loop in I solved exactly).
    /// Other limiters ignore `x`.
    pub fn with_pi_state(&self, e_ref: Complex64, th: Thevenin, x: f64) -> QsPoint {
        self.with_pi_state_behind(e_ref, th.v, &Behind::new(th.z), x)
    }

    /// [`CurrentLimiter::with_pi_state`] behind an impedance prepared once ([`Behind`]).
    pub fn with_pi_state_behind(
        &self,
        e_ref: Complex64,
        v_th: Complex64,
        zb: &Behind,
        x: f64,
    ) -> QsPoint {
        let de = e_ref - v_th;
        match *self {
            CurrentLimiter::AdaptiveVi {
                i_th,
                i_max,
                alpha,
                pi,
            } => {
                let scale = || 1.0 / ((i_max - i_th) * i_max * (1.0 + alpha * alpha).sqrt());
                let onset = self.onset_current(x).unwrap_or(i_th);
                solve_vi_loop(e_ref, de, zb, alpha, (i_th, onset), scale, |i| {
                    let raw = pi.kp * (i - i_max) + x;
                    if raw <= 0.0 || raw >= pi.dv_max {
                        (raw.clamp(0.0, pi.dv_max), 0.0)
                    } else {
                        (raw, pi.kp)
                    }
                })
            }
            _ => self.settled_behind(e_ref, v_th, zb),
        }
    }

    /// ΔV actually in force for current magnitude `i` and PI state `x` (adaptive), or the
    /// constant ΔV of the variable VI.
    pub fn delta_v(&self, i: f64, x: f64) -> f64 {
        match *self {
            CurrentLimiter::None => 0.0,
            CurrentLimiter::VariableVi {
                i_th,
                i_max,
                alpha,
                k_vi,
            } => k_vi * (i_max - i_th) * i_max * (1.0 + alpha * alpha).sqrt(),
            CurrentLimiter::AdaptiveVi { i_max, pi, .. } => {
                (pi.kp * (i - i_max) + x).clamp(0.0, pi.dv_max)
            }
            CurrentLimiter::Hybrid {
                i_th,
                i_max,
                alpha,
                k_vi,
                ..
            } => k_vi * (i_max - i_th) * i_max * (1.0 + alpha * alpha).sqrt(),
            CurrentLimiter::SatCircular { .. }
            | CurrentLimiter::SatD { .. }
            | CurrentLimiter::SatQ { .. } => 0.0,
        }
    }
}

/// A saturated operating point: the current `i`, `v_pcc = V_th + Z_th i`, and the
/// equivalent series impedance `(E_ref − v_pcc)/i` reported as the VI (M44).
fn saturated_point(e_ref: Complex64, th: Thevenin, i: Complex64) -> QsPoint {
    let v_pcc = th.v + th.z * i;
    QsPoint {
        i,
        z_vi: (e_ref - v_pcc) / i,
        v_pcc,
    }
}

/// Circular saturation at `lim` behind the series impedance `z_base` (Z_th, plus the fixed VI
/// for hybrid): `E_ref − V_th = (z_base + R_s) I`, `|I| = lim`, `R_s ≥ 0` (M41, M43). `None`
/// when `|ΔE|/|z_base| ≤ lim` (not saturated).
fn sat_circular(e_ref: Complex64, th: Thevenin, z_base: Complex64, lim: f64) -> Option<QsPoint> {
    let de = e_ref - th.v;
    let rad = mag(de) / lim;
    let c = z_base.norm_sqr() - rad * rad;
    if c >= 0.0 {
        return None;
    }
    // R² + 2R Re(z) + |z|² − rad² = 0 has exactly one positive root (c < 0).
    let b = z_base.re;
    let r_s = -b + (b * b - c).sqrt();
    Some(saturated_point(e_ref, th, de / (z_base + r_s)))
}

/// d-priority saturation at `lim` (q-priority: the same in coordinates rotated by −90°,
/// which maps q onto d and preserves KVL). The consistent equilibria (M42):
/// (a) d free, q saturated: `Re(E − V_pcc) = 0`, `|I| = lim`, `I_q·Im(E − V_pcc) ≥ 0`
///     (a line–circle intersection in the I plane);
/// (b) d saturated: `I = s·lim`, `s·Re(E − V_pcc) ≥ 0`, s = ±1.
///
/// When several are consistent the one nearest the statically clipped unlimited current
/// `sat(ΔE/Z_th)` is taken (M42).
fn sat_priority(e_ref: Complex64, th: Thevenin, zb: &Behind, lim: f64, q_first: bool) -> QsPoint {
    let de0 = e_ref - th.v;
    let zn = zb.zn;
    if zn > 0.0 && mag(de0) <= lim * zn {
        return unlimited(e_ref, de0, zb);
    }
    if mag(de0) == 0.0 {
        return unlimited(e_ref, de0, zb);
    }
    // Rotated coordinates: x' = r·x with r = −j for q-priority.
    let r = if q_first {
        -J
    } else {
        Complex64::new(1.0, 0.0)
    };
    let de = de0 * r;
    let z = th.z;
    let shape = SatShape::DPriority;
    let i_u = if zn > 0.0 { de / z } else { de * 1e12 };
    let target = shape.clip(i_u, lim);
    let u = |i: Complex64| de - z * i;
    let mut best: Option<(f64, Complex64)> = None;
    let mut offer = |i: Complex64| {
        let d = (i - target).norm_sqr();
        if best.is_none_or(|(bd, _)| d < bd) {
            best = Some((d, i));
        }
    };
    // (b) d saturated.
    for s in [1.0, -1.0] {
        let i = Complex64::new(s * lim, 0.0);
        if s * u(i).re >= 0.0 {
            offer(i);
        }
    }
    // (a) d free: R I_d − X I_q = Re ΔE on the circle |I| = lim.
    if zn > 0.0 {
        let n = Complex64::new(z.re, -z.im); // normal of the line in the I plane
        let c = de.re;
        let foot = n * (c / (zn * zn));
        let h2 = lim * lim - (c / zn) * (c / zn);
        if h2 >= 0.0 {
            let t = Complex64::new(z.im, z.re) / zn; // along the line
            for sgn in [1.0, -1.0] {
                let i = foot + t * (sgn * h2.sqrt());
                if i.im * u(i).im >= 0.0 {
                    offer(i);
                }
            }
        }
    }
    let i = match best {
        Some((_, i)) => i,
        // No consistent equilibrium (not met on the healthy or faulted networks tested):
        // keep the static clip.
        None => target,
    };
    saturated_point(e_ref, th, i * r.conj())
}

/// A Thevenin impedance `Z` with what every solve behind it takes of it computed once:
/// `|Z|` and `1/Z` (the unlimited current `ΔE·(1/Z)` then costs no division). The phasor
/// engine keeps one per set of conditions (`Prepared`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Behind {
    pub z: Complex64,
    zn: f64,
    inv: Complex64,
}

impl Behind {
    pub fn new(z: Complex64) -> Behind {
        Behind {
            z,
            zn: mag(z),
            inv: z.inv(),
        }
    }

    /// `|Z|`.
    #[inline]
    pub fn magnitude(&self) -> f64 {
        self.zn
    }
}

fn unlimited(e_ref: Complex64, de: Complex64, zb: &Behind) -> QsPoint {
    QsPoint {
        i: de * zb.inv,
        z_vi: Complex64::new(0.0, 0.0),
        v_pcc: e_ref,
    }
}

/// Solve `I·|Z + c(I)·w| = |ΔE|` for the current magnitude, where `c(I) = k(I)·(I − I_th)⁺`
/// and `k(I)`, `k'(I)` are `gain`'s times `scale` (the adaptive VI's `1/((I_max − I_th)
/// I_max √(1+α²))`, computed only where a VI acts); then the phasor `I = ΔE / (Z + c w)`
/// (eq. 10).
///
/// `h(I) = I |Z + c w| − |ΔE|` is increasing when `Re(Z w*) ≥ 0` and k is non-decreasing,
/// so a Newton iteration safeguarded by the bracket `[0, |ΔE|/|Z|]` converges to the unique
/// root. With the VI angle equal to arg Z the first Newton guess is the exact quadratic root
/// `k'I² + (|Z| − k'I_th) I − |ΔE| = 0` (DESIGN §3.2).
fn solve_vi_loop(
    e_ref: Complex64,
    de: Complex64,
    zb: &Behind,
    alpha: f64,
    (i_th, onset): (f64, f64),
    scale: impl FnOnce() -> f64,
    gain: impl Fn(f64) -> (f64, f64),
) -> QsPoint {
    let (z, zn) = (zb.z, zb.zn);
    // At an unlimited current up to the VI's onset (`I_th`, or the adaptive VI's
    // [`CurrentLimiter::onset_current`]) no VI acts: the unlimited point, told apart
    // without a square root or a division (|ΔE|² against (onset·|Z|)²), as most solves are.
    let reach = onset * zn;
    if zn > 0.0 && de.norm_sqr() <= reach * reach {
        return unlimited(e_ref, de, zb);
    }
    let dem = mag(de);
    // With Z = 0 (a bolted fault at the terminals) only the VI limits the current.
    let i_u = if zn > 0.0 { dem / zn } else { f64::INFINITY };
    if i_u <= i_th || dem == 0.0 {
        return unlimited(e_ref, de, zb);
    }
    // No VI at the unlimited current itself (the adaptive PI's ΔV clamped at 0 there): that
    // is the root, `h(I_u) = 0`, where Newton's step lands on the bracket's end and the
    // safeguard would bisect towards it for ~46 iterations. The loop's answer is the same
    // (its `I` ends below `I_u`, where c = 0 too).
    if i_u.is_finite() && gain(i_u).0 == 0.0 {
        return unlimited(e_ref, de, zb);
    }
    let w = Complex64::new(1.0, alpha);
    let wn = mag(w);
    let s = scale();
    // c, dc/dI and d²c/dI² (the gain is linear in I where it is not clamped).
    let c_of = |i: f64| {
        let (k, dk) = gain(i);
        let (k, dk) = (k * s, dk * s);
        let over = i - i_th;
        if over > 0.0 {
            (k * over, k + dk * over, 2.0 * dk)
        } else {
            (0.0, 0.0, 0.0)
        }
    };
    let (mut lo, mut hi) = (i_th, if i_u.is_finite() { i_u } else { 1e6 });
    // Initial guess: the aligned-angle quadratic with the gain at I_u.
    let k0 = gain(hi).0 * s;
    let kp = k0 * wn;
    let mut i = if kp > 0.0 {
        let b = zn - kp * i_th;
        (-b + (b * b + 4.0 * kp * dem).sqrt()) / (2.0 * kp)
    } else {
        i_u
    };
    if !(i > lo && i < hi) {
        i = 0.5 * (lo + hi);
    }
    // The aligned-angle model `I (|Z| + |w| c(I)) = |ΔE|` (exact where the VI's angle is
    // arg Z, the default), by Halley's step then Newton's from that guess with the gain where
    // the current is (no square root an iteration; the guess above takes the gain at I_u):
    // the loop below then has only the angle left to correct for.
    for n in 0..8 {
        let (c, dc, d2c) = c_of(i);
        let g = i * (zn + wn * c) - dem;
        if g.abs() <= 1e-15 * dem {
            break;
        }
        let dg = zn + wn * (c + i * dc);
        // Halley's step first: the guess is a few per cent off (cubic convergence).
        let step = if n == 0 {
            let d2g = wn * (2.0 * dc + i * d2c);
            2.0 * g * dg / (2.0 * dg * dg - g * d2g)
        } else {
            g / dg
        };
        let next = i - step;
        if !(next > lo && next < hi && next.is_finite()) {
            break;
        }
        i = next;
        // Newton converges quadratically: after a step of at most 1e-8·I the iterate is
        // within rounding of the model's root (the check above would pass there), and the
        // loop below checks it on the exact model anyway.
        if step.abs() <= 1e-8 * i {
            break;
        }
    }
    for _ in 0..60 {
        let (c, dc, _) = c_of(i);
        let zt = z + w * c;
        let zt_n = mag(zt);
        let h = i * zt_n - dem;
        if h.abs() <= 1e-15 * dem {
            break;
        }
        if h > 0.0 {
            hi = i;
        } else {
            lo = i;
        }
        let dh = zt_n + i * (zt * w.conj()).re * dc / zt_n;
        let mut next = i - h / dh;
        if !(next > lo && next < hi && next.is_finite()) {
            next = 0.5 * (lo + hi);
        }
        if (next - i).abs() <= 1e-16 * i {
            i = next;
            break;
        }
        i = next;
    }
    let (c, ..) = c_of(i);
    let z_vi = w * c;
    let cur = de / (z + z_vi);
    QsPoint {
        i: cur,
        z_vi,
        v_pcc: e_ref - z_vi * cur,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::network::{LineReading, Network};
    use approx::assert_relative_eq;

    fn table_alpha() -> f64 {
        Network::table_one(LineReading::ZoneConsistent)
            .z_sigma()
            .arg()
            .tan()
    }

    #[test]
    fn k_vi_table_one() {
        // Table I with α = tan φ: k_VI = 0.3678 (to the printed digits).
        let k = k_vi(1.0, 1.2, 1.0, table_alpha());
        assert!((k - 0.3678).abs() < 5e-4, "{k}");
    }

    #[test]
    fn variable_vi_holds_bolted_pcc_fault_at_i_max() {
        let alpha = table_alpha();
        let lim = CurrentLimiter::VariableVi {
            i_th: 1.0,
            i_max: 1.2,
            alpha,
            k_vi: k_vi(1.0, 1.2, 1.0, alpha),
        };
        let th = Thevenin {
            v: Complex64::new(0.0, 0.0),
            z: Complex64::new(0.0, 1e-9),
        };
        let p = lim.settled(Complex64::new(1.0, 0.0), th);
        assert_relative_eq!(p.i.norm(), 1.2, max_relative = 1e-7);
    }

    #[test]
    fn variable_vi_matches_quadratic_when_angles_align() {
        let n = Network::table_one(LineReading::ZoneConsistent);
        let alpha = n.z_sigma().arg().tan();
        let k = k_vi(1.0, 1.2, 1.0, alpha);
        let lim = CurrentLimiter::VariableVi {
            i_th: 1.0,
            i_max: 1.2,
            alpha,
            k_vi: k,
        };
        for deg in [70.0_f64, 100.0, 180.0, 250.0] {
            let th = n.thevenin_healthy(deg.to_radians());
            let de = (Complex64::new(1.0, 0.0) - th.v).norm();
            let kp = k * (1.0 + alpha * alpha).sqrt();
            let b = n.z_sigma().norm() - kp * 1.0;
            let want = (-b + (b * b + 4.0 * kp * de).sqrt()) / (2.0 * kp);
            let p = lim.settled(Complex64::new(1.0, 0.0), th);
            assert_relative_eq!(p.i.norm(), want, max_relative = 1e-12);
            // KVL: E − V_th = (Z + Z_VI) I
            assert!((Complex64::new(1.0, 0.0) - th.v - (th.z + p.z_vi) * p.i).norm() < 1e-12);
        }
    }

    /// The VI the solver returns is the one eq. 1–2 give at the current it returns, and that
    /// current closes KVL — the fixed point itself, checked where the Newton iteration has
    /// work to do (VI angle ≠ arg Z_Σ: its start point, the aligned-angle quadratic, is not
    /// the root) and on faulted networks. (KVL with the returned Z_VI alone proves nothing:
    /// the current is computed from it.)
    #[test]
    fn variable_vi_solution_is_self_consistent_for_any_alpha() {
        let n = Network::table_one(LineReading::ZoneConsistent);
        let e = Complex64::new(1.0, 0.0);
        let (mut worst, mut checked) = (0.0_f64, 0);
        for alpha in [0.0, 0.5, 3.0, table_alpha(), 30.0] {
            let k = k_vi(1.0, 1.2, 1.0, alpha);
            let lim = CurrentLimiter::VariableVi {
                i_th: 1.0,
                i_max: 1.2,
                alpha,
                k_vi: k,
            };
            let mut ths: Vec<Thevenin> = (140..=220)
                .map(|d| n.thevenin_healthy((d as f64).to_radians()))
                .collect();
            ths.extend(
                (0..36).map(|d| n.thevenin_faulted((d as f64 * 10.0).to_radians(), 0.3, 0.02)),
            );
            for th in ths {
                let p = lim.settled(e, th);
                if (e - th.v).norm() <= th.z.norm() {
                    continue; // below I_th: no VI
                }
                let z_vi = vi_impedance(k, alpha, p.i.norm(), 1.0);
                let kvl = (e - th.v - (th.z + z_vi) * p.i).norm();
                worst = worst.max((p.z_vi - z_vi).norm()).max(kvl);
                // Above I_th (where the VI acts); not necessarily below I_max: eq. 7–8 only
                // guarantee I_max behind Z_th = 0, and with α ≠ tan φ the drops add as
                // vectors, not magnitudes (|I| reaches 1.24 at α = 0, δ = 180°).
                checked += 1;
                assert!(p.i.norm() > 1.0, "{}", p.i.norm());
            }
        }
        eprintln!("variable VI fixed point: {checked} points, worst residual {worst:.1e}");
        assert!(checked > 300 && worst < 1e-12, "{checked} points, {worst}");
    }

    /// The adaptive VI's algebraic loop (eq. 1–2 with ΔV = clamp(kp (I − I_max) + x, 0,
    /// ΔV_max), eq. 7's k_VI) at its fixed point: the VI returned is the one the PI's ΔV
    /// gives at the current returned, and that current closes KVL — for VI angles off and on
    /// arg Z (off it the aligned-angle start is not the root), for PI states with ΔV clamped
    /// at 0, free and clamped at ΔV_max, on healthy and faulted networks.
    #[test]
    fn adaptive_vi_solution_is_self_consistent_for_any_alpha_and_pi_state() {
        let n = Network::table_one(LineReading::ZoneConsistent);
        let e = Complex64::new(1.0, 0.0);
        let pi = AdaptivePi {
            kp: 0.2,
            ki: 40.0,
            dv_max: 1.0,
        };
        let (mut worst, mut acting) = (0.0_f64, 0);
        for alpha in [0.0, 0.5, 3.0, table_alpha(), 30.0] {
            let lim = CurrentLimiter::AdaptiveVi {
                i_th: 1.0,
                i_max: 1.2,
                alpha,
                pi,
            };
            let mut ths: Vec<Thevenin> = (100..=260)
                .step_by(4)
                .map(|d| n.thevenin_healthy((d as f64).to_radians()))
                .collect();
            ths.extend(
                (0..36).map(|d| n.thevenin_faulted((d as f64 * 10.0).to_radians(), 0.3, 0.02)),
            );
            for th in &ths {
                for x in [0.0, 0.01, 0.03, 0.2, 0.6, 0.99, 1.0] {
                    let p = lim.with_pi_state(e, *th, x);
                    let i = mag(p.i);
                    let dv = lim.delta_v(i, x);
                    let z_vi = vi_impedance(k_vi(dv, 1.2, 1.0, alpha), alpha, i, 1.0);
                    let kvl = mag(e - th.v - (th.z + z_vi) * p.i);
                    worst = worst.max(mag(p.z_vi - z_vi)).max(kvl);
                    acting += usize::from(mag(z_vi) > 0.0);
                }
            }
        }
        eprintln!("adaptive VI fixed point: {acting} points with a VI, worst {worst:.1e}");
        assert!(acting > 1000 && worst < 1e-12, "{acting} points, {worst}");
    }

    #[test]
    fn adaptive_settled_current_is_i_max_when_limited() {
        let n = Network::table_one(LineReading::ZoneConsistent);
        let alpha = 0.5; // deliberately not tan φ: the general root must still hold I_max
        let lim = CurrentLimiter::AdaptiveVi {
            i_th: 1.0,
            i_max: 1.2,
            alpha,
            pi: AdaptivePi {
                kp: 0.2,
                ki: 40.0,
                dv_max: 1.0,
            },
        };
        let th = n.thevenin_healthy(2.0);
        let p = lim.settled(Complex64::new(1.0, 0.0), th);
        assert_relative_eq!(p.i.norm(), 1.2, max_relative = 1e-12);
        assert!((p.z_vi.im / p.z_vi.re - alpha).abs() < 1e-12);
        // Below δ_lim: no VI.
        let p = lim.settled(Complex64::new(1.0, 0.0), n.thevenin_healthy(1.0));
        assert_eq!(p.z_vi, Complex64::new(0.0, 0.0));
    }

    #[test]
    fn adaptive_pi_state_equilibrium_matches_settled() {
        // With the integrator at the value that puts I exactly at I_max, the algebraic
        // loop returns the settled point.
        let n = Network::table_one(LineReading::ZoneConsistent);
        let alpha = table_alpha();
        let pi = AdaptivePi {
            kp: 0.2,
            ki: 40.0,
            dv_max: 1.0,
        };
        let lim = CurrentLimiter::AdaptiveVi {
            i_th: 1.0,
            i_max: 1.2,
            alpha,
            pi,
        };
        let th = n.thevenin_healthy(2.2);
        let s = lim.settled(Complex64::new(1.0, 0.0), th);
        let dv = s.z_vi.norm() * 1.2; // ΔV = |Z_VI| I_max at I = I_max
        let p = lim.with_pi_state(Complex64::new(1.0, 0.0), th, dv);
        assert_relative_eq!(p.i.norm(), 1.2, max_relative = 1e-10);
        assert_relative_eq!(lim.delta_v(p.i.norm(), dv), dv, max_relative = 1e-9);
    }

    #[test]
    fn adaptive_pi_at_zero_below_i_max_is_the_unlimited_point() {
        // Between I_th and I_max with the integrator at 0 the PI's ΔV is clamped at 0: the
        // loop's root is the unlimited current itself (returned without iterating).
        let n = Network::table_one(LineReading::ZoneConsistent);
        let lim = CurrentLimiter::AdaptiveVi {
            i_th: 1.0,
            i_max: 1.2,
            alpha: table_alpha(),
            pi: AdaptivePi {
                kp: 0.2,
                ki: 40.0,
                dv_max: 1.0,
            },
        };
        let e = Complex64::new(1.0, 0.0);
        let mut seen = 0;
        for k in 0..3000 {
            let th = n.thevenin_healthy(k as f64 * 1e-3);
            let i_u = mag(e - th.v) / mag(th.z);
            if i_u > 1.0 && i_u < 1.2 {
                let p = lim.with_pi_state(e, th, 0.0);
                assert_eq!(p, unlimited(e, e - th.v, &Behind::new(th.z)));
                // Above zero the VI acts, and I stays below the unlimited current.
                let q = lim.with_pi_state(e, th, 0.05);
                assert!(q.z_vi.re > 0.0 && mag(q.i) < i_u);
                seen += 1;
            }
        }
        assert!(seen > 10, "{seen}");
    }

    fn sat_limiters(i_sat: f64) -> [CurrentLimiter; 4] {
        let alpha = table_alpha();
        [
            CurrentLimiter::SatCircular { i_max: 1.2 },
            CurrentLimiter::SatD { i_max: 1.2 },
            CurrentLimiter::SatQ { i_max: 1.2 },
            CurrentLimiter::Hybrid {
                i_th: 1.0,
                i_max: 1.2,
                alpha,
                k_vi: k_vi(1.0, 1.2, 1.0, alpha),
                i_sat,
            },
        ]
    }

    #[test]
    fn clip_shapes() {
        let i = Complex64::new(1.0, -2.0);
        assert_relative_eq!(
            SatShape::Circular.clip(i, 1.2).norm(),
            1.2,
            max_relative = 1e-15
        );
        let d = SatShape::DPriority.clip(i, 1.2);
        assert_relative_eq!(d.re, 1.0);
        assert_relative_eq!(d.im, -(1.44_f64 - 1.0).sqrt(), max_relative = 1e-15);
        let q = SatShape::QPriority.clip(i, 1.2);
        assert_relative_eq!(q.im, -1.2);
        assert!(q.re.abs() < 1e-15);
        let q = SatShape::QPriority.clip(Complex64::new(2.0, 0.5), 1.2);
        assert_relative_eq!(q.im, 0.5);
        assert_relative_eq!(q.re, (1.44_f64 - 0.25).sqrt(), max_relative = 1e-15);
        let small = Complex64::new(0.3, -0.4);
        for sh in [SatShape::Circular, SatShape::DPriority, SatShape::QPriority] {
            assert_eq!(sh.clip(small, 1.2), small);
        }
    }

    /// A bolted fault at the PCC (V_th = 0, Z_th → 0) is held at exactly the limit: I_max
    /// for the saturations; I_sat for hybrid when I_sat is below the VI's own I_max, else
    /// the VI's I_max.
    #[test]
    fn saturations_hold_bolted_pcc_fault_at_the_limit() {
        let th = Thevenin {
            v: Complex64::new(0.0, 0.0),
            z: Complex64::new(0.0, 1e-9),
        };
        let e = Complex64::new(1.0, 0.0);
        for lim in &sat_limiters(1.1)[..3] {
            let p = lim.settled(e, th);
            assert_relative_eq!(p.i.norm(), 1.2, max_relative = 1e-12);
        }
        let h = sat_limiters(1.1)[3];
        assert_relative_eq!(h.settled(e, th).i.norm(), 1.1, max_relative = 1e-12);
        let h = sat_limiters(1.3)[3];
        assert_relative_eq!(h.settled(e, th).i.norm(), 1.2, max_relative = 1e-7);
        // d-priority holds the fault with purely active current, q-priority reactive.
        let p = sat_limiters(1.2)[1].settled(e, th);
        assert!(p.i.im.abs() < 1e-12 && p.i.re > 0.0, "{}", p.i);
        let p = sat_limiters(1.2)[2].settled(e, th);
        assert!(p.i.re.abs() < 1e-12, "{}", p.i);
    }

    /// Below the limit every saturation gives exactly the unlimited answer, and hybrid
    /// exactly the variable VI's.
    #[test]
    fn below_the_limit_saturations_are_transparent() {
        let n = Network::table_one(LineReading::ZoneConsistent);
        let e = Complex64::new(1.0, 0.0);
        let var = CurrentLimiter::VariableVi {
            i_th: 1.0,
            i_max: 1.2,
            alpha: table_alpha(),
            k_vi: k_vi(1.0, 1.2, 1.0, table_alpha()),
        };
        let mut checked = 0;
        for k in 0..=720 {
            let th = n.thevenin_healthy((k as f64 * 0.5).to_radians());
            let free = CurrentLimiter::None.settled(e, th);
            let ls = sat_limiters(1.15);
            if free.i.norm() <= 1.2 {
                for lim in &ls[..3] {
                    assert_eq!(lim.settled(e, th), free);
                }
                checked += 1;
            }
            let v = var.settled(e, th);
            if v.i.norm() <= 1.15 {
                assert_eq!(ls[3].settled(e, th), v);
            }
        }
        assert!(checked > 200, "{checked}");
    }

    /// The defining equations of each saturated solution (M41–M43) to 1e-12 on the healthy
    /// Table I network over δ, on faulted networks, and on random networks.
    #[test]
    fn saturated_solutions_satisfy_their_equations() {
        let e = Complex64::new(1.0, 0.0);
        let n = Network::table_one(LineReading::ZoneConsistent);
        let mut cases: Vec<Thevenin> = (1..720)
            .map(|k| n.thevenin_healthy((k as f64 * 0.5).to_radians()))
            .collect();
        for m in [0.0, 0.3, 0.8] {
            for rf in [0.0, 0.05, 0.3] {
                for k in 0..36 {
                    cases.push(n.thevenin_faulted((k as f64 * 10.0).to_radians(), m, rf));
                }
            }
        }
        // Random (deterministic LCG) networks: any inductive Z_th, any V_th.
        let mut seed = 12345_u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..4000 {
            let z = Complex64::from_polar(0.01 + 2.0 * rnd(), rnd() * std::f64::consts::FRAC_PI_2);
            let v = Complex64::from_polar(1.5 * rnd(), 2.0 * std::f64::consts::PI * rnd());
            cases.push(Thevenin { v, z });
        }
        let mut limited = [0usize; 4];
        for th in cases {
            let de = e - th.v;
            let free = mag(de) / mag(th.z);
            for (k, lim) in sat_limiters(1.1).iter().enumerate() {
                let p = lim.settled(e, th);
                let scale = 1.0 + mag(de) + mag(th.z);
                // KVL through the network and the equivalent series impedance.
                assert!((p.v_pcc - th.v - th.z * p.i).norm() < 1e-12 * scale);
                assert!((e - p.v_pcc - p.z_vi * p.i).norm() < 1e-12 * scale);
                let u = e - p.v_pcc;
                let tol = 1e-12 * scale;
                match *lim {
                    CurrentLimiter::SatCircular { i_max } => {
                        if free <= i_max {
                            continue;
                        }
                        limited[0] += 1;
                        assert!((p.i.norm() - i_max).abs() < 1e-12);
                        // (E − V_pcc) ∥ I with a non-negative real ratio R_s.
                        assert!(p.z_vi.im.abs() < tol && p.z_vi.re > -tol, "{}", p.z_vi);
                    }
                    CurrentLimiter::SatD { i_max } | CurrentLimiter::SatQ { i_max } => {
                        if free <= i_max {
                            continue;
                        }
                        limited[k] += 1;
                        assert!((p.i.norm() - i_max).abs() < 1e-12, "{th:?} {p:?}");
                        // Priority channel a, other channel b.
                        let (ia, ib, ua, ub) = if k == 1 {
                            (p.i.re, p.i.im, u.re, u.im)
                        } else {
                            (p.i.im, -p.i.re, u.im, -u.re)
                        };
                        let a_free = ua.abs() < tol && ib * ub > -tol;
                        let a_sat = ib.abs() < 1e-12 && ia.signum() * ua > -tol;
                        assert!(a_free || a_sat, "{}: {th:?} {p:?}", lim.name());
                    }
                    CurrentLimiter::Hybrid {
                        i_th,
                        alpha,
                        k_vi,
                        i_sat,
                        ..
                    } => {
                        if p.i.norm() < i_sat - 1e-12 {
                            continue;
                        }
                        limited[3] += 1;
                        assert!((p.i.norm() - i_sat).abs() < 1e-12);
                        let r_s = de / p.i - th.z - vi_impedance(k_vi, alpha, i_sat, i_th);
                        assert!(r_s.im.abs() < tol && r_s.re > -tol, "{r_s}");
                    }
                    _ => unreachable!(),
                }
            }
        }
        assert!(limited.iter().all(|&c| c > 1000), "{limited:?}");
    }
}
