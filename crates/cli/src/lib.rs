//! The `gfmswing` command's library half: each command as a function that runs the
//! computation (`gfmswing-study`), writes its files (`gfmswing-store`) and draws its figures
//! (`gfmswing-report`), in the order that keeps a folder consistent (a run's `summary.json`
//! last). `main.rs` parses the command line, shows progress and maps errors to exit codes.

pub mod commands;
pub mod progress;

use gfmswing_report::ReportError;
use gfmswing_store::StoreError;
use gfmswing_study::StudyError;

/// Anything a command can fail with.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Study(#[from] StudyError),
    #[error(transparent)]
    Store(#[from] StoreError),
    #[error(transparent)]
    Report(#[from] ReportError),
    #[error(transparent)]
    Config(#[from] gfmswing_params::ConfigError),
}

impl Error {
    /// 2 for bad input, 1 for everything else.
    pub fn exit_code(&self) -> u8 {
        match self {
            Error::Study(e) => e.exit_code(),
            Error::Store(e) => e.exit_code(),
            Error::Report(e) => e.exit_code(),
            Error::Config(_) => 2,
        }
    }
}
