//! Stability margins by bisection: how far one scenario field can move before the system
//! stops being stable (`Analysis::stable`: no pole slip and settled by the end of the run).
//!
//! # Assumption
//!
//! Stability is taken to be **monotone** in the field over `[lo, hi]`: there is at most one
//! boundary, stable on one side and not stable on the other. Nothing between the ends is
//! checked beyond the bisection's own runs, so a field with several stable bands gives one
//! boundary among them. Both ends are always run first and say which case holds:
//!
//! | `lo` | `hi` | status | `margin` |
//! |---|---|---|---|
//! | stable | not stable | `stable_below` | the largest value found stable (the "largest value that stays stable") |
//! | not stable | stable | `stable_above` | the smallest value found stable |
//! | stable | stable | `stable_at_both_ends` | none: the boundary, if any, lies outside `[lo, hi]` |
//! | not stable | not stable | `unstable_at_both_ends` | none |
//!
//! What "stable" means is the [`Criterion`]: by default `Analysis::stable` (no pole slip and
//! settled by the end of the run, so a swing still ringing at `t_end` counts against it), or
//! `no_pole_slip` (synchronism kept, however slowly it settles).
//!
//! The bisection stops when the bracket `[margin, unstable]` is no wider than `tol`, so the
//! true boundary (under the assumption) lies within `tol` of `margin`, on its unstable side.
//! A run that fails (no equilibrium, divergence, an invalid combination) counts as not
//! stable; the first such failure is kept in [`MarginResult::note`].

use std::path::Path;

use gfmswing_params::{ConfigError, Kind, Origin, RawValue};
use serde_json::{json, Value as Json};

use crate::run::{run_with, Detail};
use crate::scenario::{field_param, Scenario};
use crate::StudyError;

/// Bad input to a margin search (exit code 2).
#[derive(Debug, thiserror::Error)]
pub enum MarginError {
    /// The field cannot be bisected (unknown, not real-valued, an event's kind).
    #[error("margin over `{field}`: {source}")]
    Field {
        field: String,
        #[source]
        source: Box<ConfigError>,
    },
    #[error("margin over `{field}`: need finite bounds with lo < hi (got lo = {lo}, hi = {hi})")]
    Bounds { field: String, lo: f64, hi: f64 },
    #[error("margin over `{field}`: tol must be a positive number (got {tol})")]
    Tolerance { field: String, tol: f64 },
    #[error("margin over `{field}`: bound {value} is outside the field's range {allowed}")]
    BoundOutOfRange {
        field: String,
        value: String,
        allowed: String,
    },
    #[error("margin over `{field}`: give {flag}; the field's range {allowed} has no closed finite end there")]
    NoDefaultBound {
        field: String,
        flag: &'static str,
        allowed: String,
    },
}

/// What counts as stable for a margin.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Criterion {
    /// `Analysis::stable`: no pole slip and settled by the end of the run.
    #[default]
    Stable,
    /// No pole slip (settling not required).
    NoPoleSlip,
}

impl Criterion {
    pub const NAMES: &'static [&'static str] = &["stable", "no_pole_slip"];
    pub fn as_str(self) -> &'static str {
        match self {
            Criterion::Stable => "stable",
            Criterion::NoPoleSlip => "no_pole_slip",
        }
    }
    pub fn parse(name: &str) -> Option<Criterion> {
        match name {
            "stable" => Some(Criterion::Stable),
            "no_pole_slip" => Some(Criterion::NoPoleSlip),
            _ => None,
        }
    }
    /// Does the run meet the criterion?
    pub fn holds(self, a: &gfmswing_sim::Analysis) -> bool {
        match self {
            Criterion::Stable => a.stable,
            Criterion::NoPoleSlip => a.pole_slips == 0,
        }
    }
}

/// Which side of the boundary is stable (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MarginStatus {
    StableBelow,
    StableAbove,
    StableAtBothEnds,
    UnstableAtBothEnds,
}

impl MarginStatus {
    pub fn as_str(self) -> &'static str {
        match self {
            MarginStatus::StableBelow => "stable_below",
            MarginStatus::StableAbove => "stable_above",
            MarginStatus::StableAtBothEnds => "stable_at_both_ends",
            MarginStatus::UnstableAtBothEnds => "unstable_at_both_ends",
        }
    }
}

/// The outcome of [`margin`].
#[derive(Debug, Clone, PartialEq)]
pub struct MarginResult {
    pub field: String,
    pub lo: f64,
    pub hi: f64,
    pub tol: f64,
    pub criterion: Criterion,
    pub status: MarginStatus,
    /// The stable end of the final bracket (see the module docs); `None` when both ends agree.
    pub margin: Option<f64>,
    /// The unstable end of the final bracket, within `tol` of `margin`.
    pub unstable: Option<f64>,
    /// Simulations run.
    pub runs: usize,
    /// The first run that failed and so counted as not stable: `field = value: error`.
    pub note: Option<String>,
}

impl MarginResult {
    pub fn to_json(&self) -> Json {
        json!({
            "field": self.field,
            "lo": self.lo,
            "hi": self.hi,
            "tol": self.tol,
            "criterion": self.criterion.as_str(),
            "status": self.status.as_str(),
            "margin": self.margin,
            "unstable": self.unstable,
            "runs": self.runs,
            "note": self.note,
            "assumption": "stability is monotone in the field over [lo, hi] (one boundary)",
        })
    }
}

/// The default tolerance: a thousandth of the interval.
pub fn default_tol(lo: f64, hi: f64) -> f64 {
    (hi - lo).abs() * 1e-3
}

/// Check that `field` can be bisected on `base`: a real-valued scenario field (array
/// elements by index), not an event's `kind`. `origin` is where the name was written.
pub(crate) fn check_field(
    base: &gfmswing_params::Resolved,
    field: &str,
    origin: &Origin,
) -> Result<(), ConfigError> {
    let mut probe = base.clone();
    // An unknown path fails here with the known fields as a hint, whatever the value.
    if let Err(e @ ConfigError::UnknownField { .. }) =
        probe.set_checked(field, RawValue::Float(f64::NAN), origin.clone())
    {
        return Err(e);
    }
    match field_param(base, field) {
        Some(p) if matches!(p.kind, Kind::Float { .. }) => Ok(()),
        Some(p) => Err(ConfigError::Invalid {
            origin: origin.clone(),
            field: field.to_string(),
            message: format!(
                "a margin needs a real-valued field; this one is {}",
                p.kind.allowed(p.unit)
            ),
            allowed: "a field whose allowed range is an interval of numbers".into(),
        }),
        None => Err(ConfigError::Invalid {
            origin: origin.clone(),
            field: field.to_string(),
            message: "the kind of an array element cannot be varied".into(),
            allowed: "a real-valued field".into(),
        }),
    }
}

/// The largest (or, see the module docs, smallest) value of `field` in `[lo, hi]` for which
/// `base` stays stable, by bisection to `tol`. Bad input (unknown or non-real field, a bound
/// outside the field's range, `lo ≥ hi`, `tol ≤ 0`) is a [`MarginError`].
pub fn margin(
    base: &Scenario,
    field: &str,
    lo: f64,
    hi: f64,
    tol: f64,
) -> Result<MarginResult, StudyError> {
    margin_with(base, field, lo, hi, tol, Criterion::Stable)
}

/// [`margin`] with another meaning of "stable".
pub fn margin_with(
    base: &Scenario,
    field: &str,
    lo: f64,
    hi: f64,
    tol: f64,
    criterion: Criterion,
) -> Result<MarginResult, StudyError> {
    margin_with_progress(base, field, lo, hi, tol, criterion, crate::NO_PROGRESS)
}

/// The runs a bisection of `[lo, hi]` down to `tol` makes: both ends, then one per halving
/// (fewer if the interval reaches the resolution of `f64` first).
pub fn planned_runs(lo: f64, hi: f64, tol: f64) -> u64 {
    let halvings = ((hi - lo).abs() / tol).log2().ceil();
    2 + if halvings.is_finite() && halvings > 0.0 {
        halvings.min(200.0) as u64
    } else {
        0
    }
}

/// [`margin_with`], telling `progress` of every run (a stage of [`planned_runs`] items).
pub fn margin_with_progress(
    base: &Scenario,
    field: &str,
    lo: f64,
    hi: f64,
    tol: f64,
    criterion: Criterion,
    progress: &dyn crate::Progress,
) -> Result<MarginResult, StudyError> {
    let field_error = |source: ConfigError| MarginError::Field {
        field: field.to_string(),
        source: Box::new(source),
    };
    check_field(&base.resolved, field, &Origin::Override).map_err(field_error)?;
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return Err(MarginError::Bounds {
            field: field.to_string(),
            lo,
            hi,
        }
        .into());
    }
    if !(tol.is_finite() && tol > 0.0) {
        return Err(MarginError::Tolerance {
            field: field.to_string(),
            tol,
        }
        .into());
    }
    for x in [lo, hi] {
        let mut probe = base.resolved.clone();
        probe
            .set_checked(field, RawValue::Float(x), Origin::Override)
            .map_err(|e| match e {
                ConfigError::OutOfRange { value, allowed, .. } => MarginError::BoundOutOfRange {
                    field: field.to_string(),
                    value,
                    allowed,
                },
                other => field_error(other),
            })?;
    }
    progress.start("margin runs", planned_runs(lo, hi, tol), 0);
    let m = bisect(base, field, lo, hi, tol, criterion, progress);
    progress.finish();
    Ok(m)
}

/// Is `base` with `field = x` stable? `Err` (counted as not stable) when it cannot run.
fn stable_at(base: &Scenario, field: &str, x: f64, c: Criterion) -> Result<bool, StudyError> {
    let mut r = base.resolved.clone();
    r.set_checked(field, RawValue::Float(x), Origin::Override)?;
    let sc = Scenario::from_resolved(r, Path::new(&base.file).parent())?;
    // Both criteria fail at the first pole slip and hold once settled after the last event:
    // the run may stop at either (issue 17 item 7; docs/equations.md §8.6).
    let exit = gfmswing_sim::EarlyExit {
        at_first_slip: true,
        when_settled: true,
    };
    Ok(c.holds(&run_with(&sc, Detail::Lean(exit))?.analysis))
}

/// [`margin`] without the input checks (the caller has validated field and bounds).
pub(crate) fn bisect(
    base: &Scenario,
    field: &str,
    lo: f64,
    hi: f64,
    tol: f64,
    criterion: Criterion,
    progress: &dyn crate::Progress,
) -> MarginResult {
    let mut runs = 0;
    let mut note: Option<String> = None;
    let mut probe = |x: f64| -> bool {
        runs += 1;
        progress.advance(1);
        stable_at(base, field, x, criterion).unwrap_or_else(|e| {
            note.get_or_insert_with(|| format!("{field} = {x}: {e}"));
            false
        })
    };
    let (s_lo, s_hi) = (probe(lo), probe(hi));
    let mut bracket = match (s_lo, s_hi) {
        (true, false) => Some((MarginStatus::StableBelow, lo, hi)),
        (false, true) => Some((MarginStatus::StableAbove, hi, lo)),
        _ => None,
    };
    if let Some((_, good, bad)) = bracket.as_mut() {
        // 200 halvings exhaust any f64 interval; the bound only guards a tol below resolution.
        for _ in 0..200 {
            let mid = *good + 0.5 * (*bad - *good);
            if (*bad - *good).abs() <= tol || mid == *good || mid == *bad {
                break;
            }
            if probe(mid) {
                *good = mid;
            } else {
                *bad = mid;
            }
        }
    }
    let (status, margin, unstable) = match bracket {
        Some((status, good, bad)) => (status, Some(good), Some(bad)),
        None if s_lo => (MarginStatus::StableAtBothEnds, None, None),
        None => (MarginStatus::UnstableAtBothEnds, None, None),
    };
    MarginResult {
        field: field.to_string(),
        lo,
        hi,
        tol,
        criterion,
        status,
        margin,
        unstable,
        runs,
        note,
    }
}

/// The search interval for the CLI: the given ends, or else the field's declared bounds
/// where they are closed and finite.
pub fn default_bounds(
    base: &Scenario,
    field: &str,
    lo: Option<f64>,
    hi: Option<f64>,
) -> Result<(f64, f64), StudyError> {
    check_field(&base.resolved, field, &Origin::Override).map_err(|source| MarginError::Field {
        field: field.to_string(),
        source: Box::new(source),
    })?;
    let p = field_param(&base.resolved, field).expect("checked above");
    let Kind::Float {
        min,
        max,
        min_exclusive,
        max_exclusive,
    } = p.kind
    else {
        unreachable!("check_field accepts real-valued fields only")
    };
    let pick = |given: Option<f64>, bound: f64, open: bool, flag: &'static str| {
        given.map(Ok).unwrap_or_else(|| {
            if bound.is_finite() && !open {
                Ok(bound)
            } else {
                Err(MarginError::NoDefaultBound {
                    field: field.to_string(),
                    flag,
                    allowed: p.kind.allowed(p.unit),
                })
            }
        })
    };
    Ok((
        pick(lo, min, min_exclusive, "--lo")?,
        pick(hi, max, max_exclusive, "--hi")?,
    ))
}

/// One line for a person.
pub fn describe(m: &MarginResult) -> String {
    let f = &m.field;
    let (yes, no) = match m.criterion {
        Criterion::Stable => ("stable", "not stable"),
        Criterion::NoPoleSlip => ("no pole slip", "a pole slip"),
    };
    let tail = format!(
        "{} runs; assumes this is monotone in `{f}` over [{}, {}]",
        m.runs, m.lo, m.hi
    );
    let mut s = match (m.status, m.margin, m.unstable) {
        (MarginStatus::StableBelow, Some(x), Some(u)) => format!(
            "{f}: {yes} up to {x} ({no} at {u}; bracket {}; {tail})",
            (u - x).abs()
        ),
        (MarginStatus::StableAbove, Some(x), Some(u)) => format!(
            "{f}: {yes} from {x} up ({no} at {u}; bracket {}; {tail})",
            (u - x).abs()
        ),
        (MarginStatus::StableAtBothEnds, ..) => format!(
            "{f}: {yes} at both ends of [{}, {}]; any boundary lies outside ({tail})",
            m.lo, m.hi
        ),
        _ => format!("{f}: {no} at either end of [{}, {}] ({tail})", m.lo, m.hi),
    };
    if let Some(n) = &m.note {
        s.push_str(&format!("\n  a run failed and counted as {no}: {n}"));
    }
    s
}
