//! gfmswing-study: scenario files, the paper's cases, output tables, figures and reports.
//! It joins `model`, `theory`, `sim` and `relay`; nothing flows back up.

pub mod comtrade_io;
pub mod figures;
pub mod heatmap;
pub mod margin;
pub mod output;
pub mod plot;
pub mod report;
pub mod reproduce;
pub mod run;
pub mod scenario;
pub mod sweep;
pub mod tables;
pub mod theory_report;

use gfmswing_params::ConfigError;

/// Everything that can go wrong in a study. `Config` and `Usage` are the user's input
/// (exit code 2); `Io` is the environment.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error("{0}")]
    Usage(String),
    #[error("{path}: {message}")]
    Io { path: String, message: String },
    #[error("simulation failed: {0}")]
    Sim(#[from] gfmswing_sim::SimError),
    /// A malformed COMTRADE record (names the file, line or record, and field).
    #[error(transparent)]
    Comtrade(#[from] gfmswing_comtrade::ComtradeError),
}

impl StudyError {
    /// The process exit code a CLI should use: 2 for bad input, 1 otherwise.
    pub fn exit_code(&self) -> u8 {
        match self {
            StudyError::Config(_) | StudyError::Usage(_) | StudyError::Comtrade(_) => 2,
            StudyError::Io { .. } | StudyError::Sim(_) => 1,
        }
    }
}

/// Read a settings file, mapping failures to a `ConfigError::Io` naming it.
pub fn read_text(path: &std::path::Path) -> Result<String, StudyError> {
    std::fs::read_to_string(path).map_err(|e| {
        StudyError::Config(ConfigError::Io {
            file: path.display().to_string(),
            message: e.to_string(),
        })
    })
}
