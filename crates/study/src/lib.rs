//! gfmswing-study: validated inputs → typed results.
//!
//! Scenarios (files and `--set` overrides, validated against the declared parameters), runs
//! (engine dispatch, the relay on bus B, ground truth and verdicts), the closed-form theory
//! of the inputs, sweeps and margins as computation, and the reproduction of the paper's
//! claims. Nothing here writes a file or touches a terminal: long work reports progress
//! through a [`Progress`] callback, and `gfmswing-store` and `gfmswing-report` turn the
//! results into files and pictures.

pub mod export;
pub mod margin;
pub mod progress;
pub mod reproduce;
pub mod run;
pub mod scenario;
pub mod sweep;
pub mod table;
pub mod theory;
pub mod vocab;

use std::path::PathBuf;

use gfmswing_params::ConfigError;

pub use progress::{Progress, NO_PROGRESS};
pub use vocab::{Fidelity, MarginKind};

/// Everything that can go wrong in a study. Every variant but `Sim` and `ThreadPool` is the
/// user's input (exit code 2).
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error("simulation failed: {0}")]
    Sim(#[from] gfmswing_sim::SimError),
    #[error(transparent)]
    Margin(#[from] margin::MarginError),
    #[error("{}: cannot list the case files: {source}", dir.display())]
    CaseDir {
        dir: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: no case files (*.toml)", dir.display())]
    NoCases { dir: PathBuf },
    #[error("--shard `{text}`: expected K/N with 1 ≤ K ≤ N (e.g. 3/8)")]
    Shard { text: String },
    #[error("environment variable {var} = `{value}`: allowed: {allowed}")]
    Env {
        var: &'static str,
        value: String,
        allowed: &'static str,
    },
    #[error("thread pool: {0}")]
    ThreadPool(#[from] rayon::ThreadPoolBuildError),
}

impl StudyError {
    /// The process exit code a CLI should use: 2 for bad input, 1 otherwise.
    pub fn exit_code(&self) -> u8 {
        match self {
            StudyError::Config(_)
            | StudyError::Margin(_)
            | StudyError::CaseDir { .. }
            | StudyError::NoCases { .. }
            | StudyError::Shard { .. }
            | StudyError::Env { .. } => 2,
            StudyError::Sim(_) | StudyError::ThreadPool(_) => 1,
        }
    }
}

/// Read a settings file, mapping failures to a `ConfigError::Io` naming it.
pub fn read_text(path: &std::path::Path) -> Result<String, ConfigError> {
    std::fs::read_to_string(path).map_err(|e| ConfigError::Io {
        file: path.display().to_string(),
        message: e.to_string(),
    })
}
