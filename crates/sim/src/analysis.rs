//! Ground truth from a trace: pole slips, settling, extremes (docs/equations.md §8.3).

use std::f64::consts::PI;

use crate::trace::Trace;

/// When a run counts as settled: over the last `window_s` seconds, |ω − ω0| stays below
/// `dw_tol_pu` and δ moves by less than `delta_tol_deg`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SettleCriteria {
    pub window_s: f64,
    pub dw_tol_pu: f64,
    pub delta_tol_deg: f64,
}

impl Default for SettleCriteria {
    fn default() -> Self {
        SettleCriteria {
            window_s: 2.0,
            dw_tol_pu: 1e-4,
            delta_tol_deg: 0.5,
        }
    }
}

gfmswing_params::declare! {
    SettleCriteria in "solver" {
        window_s = "settle_window_s": gfmswing_params::Kind::positive(1e4), "s", "'settled' is judged over this final window";
        dw_tol_pu = "settle_dw_tol_pu": gfmswing_params::Kind::positive(1.0), "pu", "settled: |ω − ω0| below this over the window";
        delta_tol_deg = "settle_delta_tol_deg": gfmswing_params::Kind::positive(360.0), "deg", "settled: δ moves less than this over the window";
    }
}

/// What the simulation says happened.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Analysis {
    /// Number of times δ passes 180° + k·360° (either direction).
    pub pole_slips: u32,
    pub settled: bool,
    /// No pole slip and settled.
    pub stable: bool,
    pub max_delta_deg: f64,
    pub min_delta_deg: f64,
    pub final_delta_deg: f64,
    pub max_i_pu: f64,
    /// Time of the first pole slip.
    pub first_slip_s: Option<f64>,
}

/// Which 360° band δ is in: band k covers (180° + (k−1)·360°, 180° + k·360°].
#[inline]
fn band(delta: f64) -> i64 {
    ((delta - PI) / (2.0 * PI)).ceil() as i64
}

pub fn analyse(tr: &Trace, crit: &SettleCriteria) -> Analysis {
    let mut slips = 0u32;
    let mut first = None;
    for k in 1..tr.len() {
        let d = (band(tr.delta[k]) - band(tr.delta[k - 1])).unsigned_abs() as u32;
        if d > 0 && first.is_none() {
            first = Some(tr.t[k]);
        }
        slips += d;
    }
    let t_end = tr.t.last().copied().unwrap_or(0.0);
    let (mut dmin, mut dmax, mut wmax) = (f64::INFINITY, f64::NEG_INFINITY, 0.0_f64);
    for k in 0..tr.len() {
        if tr.t[k] >= t_end - crit.window_s {
            dmin = dmin.min(tr.delta[k]);
            dmax = dmax.max(tr.delta[k]);
            wmax = wmax.max(tr.dw[k].abs());
        }
    }
    let settled =
        tr.len() > 1 && wmax < crit.dw_tol_pu && (dmax - dmin).to_degrees() < crit.delta_tol_deg;
    let fold = |f: fn(f64, f64) -> f64, init: f64, v: &[f64]| v.iter().copied().fold(init, f);
    Analysis {
        pole_slips: slips,
        settled,
        stable: slips == 0 && settled,
        max_delta_deg: fold(f64::max, f64::NEG_INFINITY, &tr.delta).to_degrees(),
        min_delta_deg: fold(f64::min, f64::INFINITY, &tr.delta).to_degrees(),
        final_delta_deg: tr.delta.last().copied().unwrap_or(f64::NAN).to_degrees(),
        max_i_pu: tr.i.iter().map(|i| i.norm()).fold(0.0, f64::max),
        first_slip_s: first,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_complex::Complex64;

    fn trace(delta_deg: &[f64]) -> Trace {
        let n = delta_deg.len();
        Trace {
            t: (0..n).map(|k| k as f64).collect(),
            delta: delta_deg.iter().map(|d| d.to_radians()).collect(),
            dw: vec![0.0; n],
            i: vec![Complex64::new(1.0, 0.0); n],
            ..Trace::default()
        }
    }

    #[test]
    fn counts_passages_through_180_plus_k_360() {
        let a = analyse(
            &trace(&[30.0, 170.0, 190.0, 400.0, 530.0, 550.0, 560.0]),
            &SettleCriteria::default(),
        );
        assert_eq!(a.pole_slips, 2, "crossed 180° and 540°");
        assert_eq!(a.first_slip_s, Some(2.0));
        assert!(!a.stable);
        let a = analyse(
            &trace(&[30.0, 170.0, 179.0, 100.0, 40.0, 40.0, 40.0]),
            &SettleCriteria::default(),
        );
        assert_eq!(a.pole_slips, 0);
        assert!(a.stable);
        let a = analyse(&trace(&[30.0, -170.0, -190.0]), &SettleCriteria::default());
        assert_eq!(a.pole_slips, 1, "backward slip through −180°");
    }
}
