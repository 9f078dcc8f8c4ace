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
pub mod netrelays;
pub mod netreproduce;
pub mod netsweep;
pub mod network;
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

/// The bounded reading of input files (re-exported for the crates above that read them).
pub use gfmswing_params::{read_limited, read_text_limited, DATA_LIMIT, TEXT_LIMIT};
pub use progress::{Progress, NO_PROGRESS};
pub use vocab::{Fidelity, MarginKind};

/// The program version, with the git commit when built from a checkout:
/// `"0.1.0 (git 1a2b3c4)"`, or `"0.1.0"` (see `build.rs`). Every `summary.json`,
/// `sweep.json`, `reproduction.json`, the report's footer and the COMTRADE `rec_dev_id`
/// carry it.
pub fn version() -> &'static str {
    env!("GFMSWING_VERSION")
}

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
    #[error(transparent)]
    Network(Box<gfmswing_network::NetworkError>),
    #[error(transparent)]
    NetSim(Box<gfmswing_netsim::NetSimError>),
    #[error("{}: cannot list the case files: {source}", dir.display())]
    CaseDir {
        dir: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: no case files (*.toml)", dir.display())]
    NoCases { dir: PathBuf },
    #[error("--maps {}: no verdict-map sweep files there (case-a-h-dp-<limiter>.toml, case-d-zl-zg-<limiter>.toml; the repository's sweeps/ folder)", dir.display())]
    NoMaps { dir: PathBuf },
    #[error("--networks {}: no network-study sweep files there (networks-*.toml; the repository's sweeps/ folder)", dir.display())]
    NoNetworks { dir: PathBuf },
    #[error("--shard `{text}`: expected K/N with 1 ≤ K ≤ N (e.g. 3/8)")]
    Shard { text: String },
    #[error("environment variable {var} = `{value}`: allowed: {allowed}")]
    Env {
        var: &'static str,
        value: String,
        allowed: &'static str,
    },
    /// A request this kind of study cannot take (e.g. margins in a network sweep).
    #[error("{0}")]
    Unsupported(String),
    #[error("thread pool: {0}")]
    ThreadPool(#[from] rayon::ThreadPoolBuildError),
    #[error(
        "--threads {asked}: at most {max} ({} per core on {cores} cores)",
        sweep::MAX_THREADS_PER_CORE
    )]
    Threads {
        asked: usize,
        max: usize,
        cores: usize,
    },
}

impl From<gfmswing_network::NetworkError> for StudyError {
    fn from(e: gfmswing_network::NetworkError) -> StudyError {
        StudyError::Network(Box::new(e))
    }
}

impl From<gfmswing_netsim::NetSimError> for StudyError {
    fn from(e: gfmswing_netsim::NetSimError) -> StudyError {
        StudyError::NetSim(Box::new(e))
    }
}

impl StudyError {
    /// The process exit code a CLI should use: 2 for bad input, 1 otherwise.
    pub fn exit_code(&self) -> u8 {
        match self {
            StudyError::Config(_)
            | StudyError::Margin(_)
            | StudyError::CaseDir { .. }
            | StudyError::NoCases { .. }
            | StudyError::NoMaps { .. }
            | StudyError::NoNetworks { .. }
            | StudyError::Shard { .. }
            | StudyError::Threads { .. }
            | StudyError::Unsupported(_)
            | StudyError::Env { .. } => 2,
            StudyError::Sim(_) | StudyError::ThreadPool(_) => 1,
            StudyError::Network(e) => e.exit_code() as u8,
            StudyError::NetSim(e) => e.exit_code() as u8,
        }
    }
}

/// Read a settings file (a regular file of at most [`gfmswing_params::TEXT_LIMIT`] bytes),
/// mapping failures to a `ConfigError::Io` naming it.
pub fn read_text(path: &std::path::Path) -> Result<String, ConfigError> {
    gfmswing_params::read_text_limited(path).map_err(|e| ConfigError::Io {
        file: path.display().to_string(),
        message: e.to_string(),
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn version_is_the_package_version_with_the_commit_of_a_checkout() {
        let pkg = env!("CARGO_PKG_VERSION");
        let commit = std::process::Command::new("git")
            .args(["rev-parse", "--short=7", "HEAD"])
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string());
        match commit {
            Some(c) => assert_eq!(super::version(), format!("{pkg} (git {c})")),
            None => assert_eq!(super::version(), pkg),
        }
    }
}
