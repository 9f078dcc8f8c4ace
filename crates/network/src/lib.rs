//! gfmswing-network: a typed network model on a system base, readers for PSS/E RAW (v32–35)
//! and DYR, MATPOWER case files and inline TOML tables, and a Newton–Raphson power flow
//! (sparse Jacobian, faer's sparse LU). The equations are numbered N1… in `docs/network.md`.

pub mod dyr;
pub mod error;
pub mod inline;
pub mod matpower;
pub mod model;
pub mod powerflow;
pub mod raw;
mod text;
pub mod ybus;

pub use error::{NetworkError, RecordError, Warning, WarningKind};
pub use model::{
    Branch, BranchEnd, BranchId, BranchKind, Bus, BusKind, DeviceId, Generator, Load, Network,
    Shunt, ThreeWindingId,
};
pub use powerflow::{solve, IslandPolicy, Options, Solution};

/// A network read from a file, with what the reader skipped.
#[derive(Debug, Clone, PartialEq)]
pub struct Read {
    pub network: Network,
    pub warnings: Vec<Warning>,
}

/// Read `path` with `parse` (a reader's `parse(text, file_name)`), through
/// `gfmswing_params::read_limited` (regular files only, at most `DATA_LIMIT`).
pub fn read_file<T>(
    path: &std::path::Path,
    parse: impl FnOnce(&str, &str) -> Result<T, NetworkError>,
) -> Result<T, NetworkError> {
    let file = path.display().to_string();
    let bytes = gfmswing_params::read_limited(path, gfmswing_params::DATA_LIMIT).map_err(|e| {
        NetworkError::Io {
            file: file.clone(),
            message: e.to_string(),
        }
    })?;
    // PSS/E files are often latin-1: keep every byte (a non-UTF-8 byte in a name becomes
    // U+FFFD, which does not change a number).
    let text = String::from_utf8_lossy(&bytes);
    parse(&text, &file)
}
