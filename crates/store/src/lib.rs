//! gfmswing-store: every file gfmswing writes or reads back, each written atomically
//! (temporary sibling + rename, so a reader never sees half a file).
//!
//! * [`atomic`] — atomic writes, JSON.
//! * [`table`] — CSV and Parquet codecs of [`gfmswing_study::table::Table`].
//! * [`run_files`] — a run's folder: `trace.*`, `waveforms.*`, `summary.json`.
//! * [`events`] — the relay's event logs, `events.csv` and `events_<scheme>.csv`.
//! * [`folder`] — output folders: one writer (a lock), one run (stale outputs removed).
//! * [`comtrade_io`] — COMTRADE export of a run and replay of a record through the relay.
//! * [`network`] — a network run's folder: `machines.*`, `buses.*`, `summary.json`.
//! * [`netrelay_files`] — its relays: `events.csv`, `relays.json`, `relays.*`,
//!   `relay_measurements.parquet`.
//! * [`sweep_dir`] — sweep folders: manifest, chunks, resume, results, merge.
//! * [`reproduction`] — the reproduction's per-case folders and `reproduction.json`.

pub mod atomic;
pub mod channels;
pub mod comtrade_io;
pub mod events;
pub mod folder;
pub mod netrelay_files;
pub mod network;
pub mod relay_columns;
pub mod reproduction;
pub mod run_files;
pub mod saved_run;
pub mod sweep_dir;
pub mod table;

use std::path::PathBuf;

use gfmswing_params::ConfigError;
use gfmswing_study::StudyError;

pub use atomic::{atomic_write, atomic_write_with, ensure_dir, ensure_file_target, write_json};
pub use comtrade_io::ReplayError;
pub use parquet::errors::ParquetError;
pub use sweep_dir::SweepDirError;
pub use table::TableIo;

/// Everything that can go wrong reading or writing files.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    #[error(transparent)]
    Study(#[from] StudyError),
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A malformed COMTRADE record (names the file, line or record, and field).
    #[error(transparent)]
    Comtrade(#[from] gfmswing_comtrade::ComtradeError),
    #[error(transparent)]
    Replay(Box<ReplayError>),
    #[error(transparent)]
    Sweep(Box<SweepDirError>),
    /// Another gfmswing process holds the output folder's lock.
    #[error("{}: another gfmswing process is writing into this folder (its lock {} is held); wait for it or choose another --out", dir.display(), dir.join(crate::folder::LOCK_FILE).display())]
    Busy { dir: PathBuf },
    /// An output folder where a file is (the folder itself or a parent).
    #[error("{}: is a file, so {} cannot be an output folder; give --out a new or existing folder", file.display(), dir.display())]
    NotAFolder { dir: PathBuf, file: PathBuf },
    /// An output file where a folder is.
    #[error("{}: is a folder, so it cannot be the output file; give --out a file name", path.display())]
    NotAFile { path: PathBuf },
    /// A folder that must be empty is not (without `--force`).
    #[error("{}: the folder is not empty; choose a new folder or pass --force to replace what it holds", dir.display())]
    NotEmpty { dir: PathBuf },
    /// An input file that cannot be read: missing, not a regular file (a FIFO, a device,
    /// a directory) or over its size limit (`gfmswing_params::read_limited`).
    #[error("{}: cannot read: {source}", path.display())]
    Input {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: {source}", path.display())]
    Parquet {
        path: PathBuf,
        #[source]
        source: parquet::errors::ParquetError,
    },
    #[error("{}: {source}", path.display())]
    Json {
        path: PathBuf,
        #[source]
        source: serde_json::Error,
    },
}

impl From<ReplayError> for StoreError {
    fn from(e: ReplayError) -> StoreError {
        StoreError::Replay(Box::new(e))
    }
}

impl From<SweepDirError> for StoreError {
    fn from(e: SweepDirError) -> StoreError {
        StoreError::Sweep(Box::new(e))
    }
}

impl StoreError {
    /// The process exit code a CLI should use: 2 for bad input, 1 otherwise.
    pub fn exit_code(&self) -> u8 {
        match self {
            StoreError::Study(e) => e.exit_code(),
            StoreError::Config(_)
            | StoreError::Comtrade(_)
            | StoreError::Replay(_)
            | StoreError::Sweep(_)
            | StoreError::Busy { .. }
            | StoreError::NotEmpty { .. }
            | StoreError::NotAFolder { .. }
            | StoreError::NotAFile { .. }
            | StoreError::Input { .. } => 2,
            StoreError::Io { .. } | StoreError::Parquet { .. } | StoreError::Json { .. } => 1,
        }
    }

    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> StoreError {
        StoreError::Io {
            path: path.into(),
            source,
        }
    }

    pub(crate) fn parquet(
        path: impl Into<PathBuf>,
        source: parquet::errors::ParquetError,
    ) -> StoreError {
        StoreError::Parquet {
            path: path.into(),
            source,
        }
    }
}
