//! gfmswing-model: pure per-unit equations of the GFM-inverter/grid system of the paper's
//! Fig. 1. Nothing here steps in time: `sim` integrates, `theory` evaluates closed forms.
//! Equation numbers (eq. N) are the paper's; M-numbers are docs/equations.md's.

pub mod apcl;
pub mod blocks;
pub mod emt;
pub mod events;
pub mod limiter;
pub mod network;
pub mod system;

pub use apcl::{Apcl, ClassicalSg, SwingRates, SwingState};
pub use events::{conditions_at, Conditions, Event, Fault, FaultSite};
pub use limiter::{k_vi, vi_impedance, AdaptivePi, CurrentLimiter, LimiterKind, QsPoint, Strategy};
pub use network::{polar_deg, LineReading, Network, Thevenin};
pub use system::{LimiterSettings, Prepared, Source, System};
