//! gfmswing-netsim: multi-machine phasor (quasi-static) dynamics on a network — GFM
//! inverters with the SMIB model's APCL and every current limiter, classical synchronous
//! machines and infinite buses, initialised from the power flow of `gfmswing-network`,
//! integrated by the adaptive DOPRI5 of `gfmswing-sim`, with faults, switching and device
//! events. Equations N16–N23 in `docs/network.md`.

pub mod device;
pub mod engine;
pub mod event;
pub mod grid;
pub mod observe;
pub mod smib;

pub use device::{
    DeviceKind, Devices, GfmLimiter, GfmSpec, InfiniteSpec, LoadModel, SgSpec, ZipLoads,
};
pub use engine::{NetRun, NetTrace, Plant, RunOptions, Stability};
pub use event::{Ends, FaultAt, NetEvent};
pub use grid::EndCurrent;
pub use observe::{Instants, Observer, Snapshot};

/// Why a network study cannot run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NetSimError {
    #[error("{0}")]
    Network(String),
    #[error("{0}")]
    Device(String),
    #[error("event: {0}")]
    Event(String),
    #[error("the network simulation failed at t = {t_s} s: {what}")]
    Sim { t_s: f64, what: String },
}

impl NetSimError {
    /// 2 for what the input can fix, 1 for a failed simulation.
    pub fn exit_code(&self) -> i32 {
        match self {
            NetSimError::Sim { .. } => 1,
            _ => 2,
        }
    }
}
