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
}
