//! The recorded solution: one row per output instant, columns as plain vectors.

use num_complex::Complex64;

/// A time series of the swing and the bus-B signals. Phasors are in the source's own frame;
/// `theta_g` is the grid source angle relative to a nominal-frequency frame, so a phasor `X`
/// in that frame is `X·e^{j(δ+θ_g)}`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trace {
    pub t: Vec<f64>,
    /// Power angle (rad), unwrapped.
    pub delta: Vec<f64>,
    /// ω − ω0 (pu).
    pub dw: Vec<f64>,
    pub p: Vec<f64>,
    /// Source (inverter) current phasor.
    pub i: Vec<Complex64>,
    /// Current through bus B (the relay's current): the source current, except during a
    /// fault at the PCC, when it is the grid's contribution.
    pub i_line: Vec<Complex64>,
    /// Bus-B voltage phasor.
    pub v_b: Vec<Complex64>,
    /// Virtual impedance in force.
    pub z_vi: Vec<Complex64>,
    /// ΔV of the adaptive VI (0 otherwise).
    pub dv: Vec<f64>,
    /// Grid source angle (rad) relative to the nominal frame.
    pub theta_g: Vec<f64>,
    /// A fault is applied.
    pub faulted: Vec<bool>,
    /// ω0 used to report ω = ω0 + Δω.
    pub omega0: f64,
}

impl Trace {
    /// Repeat the last row at time `t` (a state held at rest); nothing without a row.
    pub fn repeat_last(&mut self, t: f64) {
        if self.t.is_empty() {
            return;
        }
        fn again<T: Copy>(v: &mut Vec<T>) {
            if let Some(&x) = v.last() {
                v.push(x);
            }
        }
        self.t.push(t);
        again(&mut self.delta);
        again(&mut self.dw);
        again(&mut self.p);
        again(&mut self.i);
        again(&mut self.i_line);
        again(&mut self.v_b);
        again(&mut self.z_vi);
        again(&mut self.dv);
        again(&mut self.theta_g);
        again(&mut self.faulted);
    }

    /// Bytes one row holds: six `f64` columns (t, δ, Δω, P, ΔV, θ_g), four complex columns
    /// (I, I_line, V_B, Z_VI) and the fault flag.
    pub const BYTES_PER_ROW: usize = 6 * std::mem::size_of::<f64>()
        + 4 * std::mem::size_of::<Complex64>()
        + std::mem::size_of::<bool>();

    /// What an engine holds for a run before it returns (bytes): the time grid of every
    /// step (`t_end/step + 1` points plus the event breakpoints; 16 B a point, since the grid
    /// is built as a sorted copy of itself) and the trace, one row every `record_every`
    /// steps plus two at every breakpoint (the phasor engine records every step:
    /// `record_every = 1`). Computed in `f64`, so absurd inputs give a large number, not an
    /// overflow.
    pub fn estimate_bytes(
        step_s: f64,
        t_end_s: f64,
        record_every: usize,
        breakpoints: usize,
    ) -> f64 {
        let steps = (t_end_s / step_s).floor() + 2.0 + breakpoints as f64;
        let rows = steps / record_every.max(1) as f64 + 2.0 * breakpoints as f64 + 1.0;
        16.0 * steps + Self::BYTES_PER_ROW as f64 * rows
    }

    pub fn len(&self) -> usize {
        self.t.len()
    }
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
    /// Apparent impedance at bus B, `V_B / I` (eq. 11).
    pub fn z_app(&self, k: usize) -> Complex64 {
        self.v_b[k] / self.i_line[k]
    }

    /// The rows `rows` (in order) of this trace.
    pub fn select(&self, rows: &[usize]) -> Trace {
        fn pick<T: Copy>(v: &[T], rows: &[usize]) -> Vec<T> {
            rows.iter().map(|&k| v[k]).collect()
        }
        Trace {
            t: pick(&self.t, rows),
            delta: pick(&self.delta, rows),
            dw: pick(&self.dw, rows),
            p: pick(&self.p, rows),
            i: pick(&self.i, rows),
            i_line: pick(&self.i_line, rows),
            v_b: pick(&self.v_b, rows),
            z_vi: pick(&self.z_vi, rows),
            dv: pick(&self.dv, rows),
            theta_g: pick(&self.theta_g, rows),
            faulted: pick(&self.faulted, rows),
            omega0: self.omega0,
        }
    }

    /// The rows a decimated copy keeps: the first and the last, every row at a multiple of
    /// `interval_s` (within 1e-9 s), and both rows of every event instant (a time stamp that
    /// repeats: the states before and after a switching).
    pub fn decimated_rows(&self, interval_s: f64) -> Vec<usize> {
        let n = self.len();
        (0..n)
            .filter(|&k| {
                let t = self.t[k];
                let on_grid = (t / interval_s - (t / interval_s).round()).abs() * interval_s < 1e-9;
                let repeated = (k > 0 && self.t[k - 1] == t) || (k + 1 < n && self.t[k + 1] == t);
                k == 0 || k + 1 == n || on_grid || repeated
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 1-ms trace with an event at 0.0123 s (two rows) keeps the 5-ms rows, both event
    /// rows and the last row, each row whole.
    #[test]
    fn decimation_keeps_the_grid_the_events_and_the_ends() {
        let mut t: Vec<f64> = (0..=20).map(|k| k as f64 * 1e-3).collect();
        t.insert(13, 0.0123);
        t.insert(14, 0.0123);
        t.push(0.0207);
        let n = t.len();
        let tr = Trace {
            delta: (0..n).map(|k| k as f64).collect(),
            dw: vec![0.0; n],
            p: vec![0.0; n],
            i: vec![Complex64::new(1.0, 0.0); n],
            i_line: vec![Complex64::new(1.0, 0.0); n],
            v_b: vec![Complex64::new(1.0, 0.0); n],
            z_vi: vec![Complex64::new(0.0, 0.0); n],
            dv: vec![0.0; n],
            theta_g: vec![0.0; n],
            faulted: vec![false; n],
            t,
            omega0: 1.0,
        };
        let rows = tr.decimated_rows(0.005);
        let kept: Vec<f64> = rows.iter().map(|&k| tr.t[k]).collect();
        assert_eq!(
            kept,
            [0.0, 0.005, 0.01, 0.0123, 0.0123, 0.015, 0.02, 0.0207]
        );
        let d = tr.select(&rows);
        assert_eq!(d.delta, rows.iter().map(|&k| k as f64).collect::<Vec<_>>());
        assert_eq!(d.len(), 8);
    }
}
