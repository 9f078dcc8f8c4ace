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
    /// The largest |δ − δ(0)| from the first event on (the ground truth's swing size).
    pub max_swing_deg: f64,
}

/// Which 360° band δ is in: band k covers (180° + (k−1)·360°, 180° + k·360°].
#[inline]
pub(crate) fn band(delta: f64) -> i64 {
    ((delta - PI) / (2.0 * PI)).ceil() as i64
}

/// The analysis of a trace; `t_first` is the first event's time (the swing is measured from
/// there).
pub fn analyse(tr: &Trace, crit: &SettleCriteria, t_first: f64) -> Analysis {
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
        max_swing_deg: swing_deg(tr, t_first),
    }
}

fn swing_deg(tr: &Trace, t_first: f64) -> f64 {
    let d0 = tr.delta.first().copied().unwrap_or(0.0);
    tr.t.iter()
        .zip(&tr.delta)
        .filter(|(t, _)| **t >= t_first)
        .map(|(_, d)| (d - d0).abs())
        .fold(0.0, f64::max)
        .to_degrees()
}

/// The same analysis built point by point while a run goes on (the adaptive engine feeds
/// it every trace row, every step's end, and the located extrema of δ inside a step, so
/// pole slips and the extremes of δ are exact on the dense output without a trace).
///
/// Definitions as [`analyse`]: slips are band changes between consecutive points (δ is
/// monotone between them: the extrema are points), the settling window is
/// `[t_end − window_s, t_end]` (its start is a point), `max_i_pu` is the largest |I| at the
/// points that carry one (rows and step ends).
#[derive(Debug, Clone)]
pub struct Online {
    crit: SettleCriteria,
    t_first: f64,
    t_end: f64,
    d0: Option<f64>,
    last: Option<(f64, f64)>,
    slips: u32,
    first: Option<f64>,
    dmin: f64,
    dmax: f64,
    imax: f64,
    swing: f64,
    win: (f64, f64, f64),
    final_delta: f64,
    points: usize,
}

impl Online {
    /// `t_end`: where the run will end (the settling window is measured back from it).
    pub fn new(crit: &SettleCriteria, t_first: f64, t_end: f64) -> Online {
        Online {
            crit: *crit,
            t_first,
            t_end,
            d0: None,
            last: None,
            slips: 0,
            first: None,
            dmin: f64::INFINITY,
            dmax: f64::NEG_INFINITY,
            imax: 0.0,
            swing: 0.0,
            win: (f64::INFINITY, f64::NEG_INFINITY, 0.0),
            final_delta: f64::NAN,
            points: 0,
        }
    }

    /// Where the settling window starts (the engine adds a point there).
    pub fn window_start(&self) -> f64 {
        self.t_end - self.crit.window_s
    }

    /// A point of the run, in time order: δ (rad), Δω (pu) and, where known, |I| (pu).
    pub fn point(&mut self, t: f64, delta: f64, dw: f64, i_abs: Option<f64>) {
        let d0 = *self.d0.get_or_insert(delta);
        if let Some((_, prev)) = self.last {
            let d = (band(delta) - band(prev)).unsigned_abs() as u32;
            if d > 0 && self.first.is_none() {
                self.first = Some(t);
            }
            self.slips += d;
        }
        self.last = Some((t, delta));
        self.points += 1;
        self.dmin = self.dmin.min(delta);
        self.dmax = self.dmax.max(delta);
        if let Some(i) = i_abs {
            self.imax = self.imax.max(i);
        }
        if t >= self.t_first {
            self.swing = self.swing.max((delta - d0).abs());
        }
        if t >= self.t_end - self.crit.window_s {
            self.win.0 = self.win.0.min(delta);
            self.win.1 = self.win.1.max(delta);
            self.win.2 = self.win.2.max(dw.abs());
        }
        self.final_delta = delta;
    }

    /// The latest point's time and δ.
    pub fn last_point(&self) -> Option<(f64, f64)> {
        self.last
    }

    pub fn finish(&self) -> Analysis {
        let (wmin, wmax, dwmax) = self.win;
        let settled = self.points > 1
            && dwmax < self.crit.dw_tol_pu
            && (wmax - wmin).to_degrees() < self.crit.delta_tol_deg;
        Analysis {
            pole_slips: self.slips,
            settled,
            stable: self.slips == 0 && settled,
            max_delta_deg: self.dmax.to_degrees(),
            min_delta_deg: self.dmin.to_degrees(),
            final_delta_deg: self.final_delta.to_degrees(),
            max_i_pu: self.imax,
            first_slip_s: self.first,
            max_swing_deg: self.swing.to_degrees(),
        }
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
            0.0,
        );
        assert_eq!(a.pole_slips, 2, "crossed 180° and 540°");
        assert_eq!(a.first_slip_s, Some(2.0));
        assert!(!a.stable);
        let a = analyse(
            &trace(&[30.0, 170.0, 179.0, 100.0, 40.0, 40.0, 40.0]),
            &SettleCriteria::default(),
            0.0,
        );
        assert_eq!(a.pole_slips, 0);
        assert!(a.stable);
        let a = analyse(
            &trace(&[30.0, -170.0, -190.0]),
            &SettleCriteria::default(),
            0.0,
        );
        assert_eq!(a.pole_slips, 1, "backward slip through −180°");
    }
}
