//! Errors and warnings of the readers and the power flow.
//!
//! Every reader error names the file, the line, the record and the field, and the allowed
//! range where there is one ([`NetworkError::Record`]); the TOML reader reports through
//! [`gfmswing_params::ConfigError`], the same type as every other settings file.

use std::fmt;

use gfmswing_params::ConfigError;

/// Every way reading a network or solving its power flow can fail.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NetworkError {
    /// The file could not be read.
    #[error("{file}: cannot read: {message}")]
    Io { file: String, message: String },
    /// A record of a RAW, DYR or MATPOWER file is wrong: which one, which field, why.
    #[error(transparent)]
    Record(Box<RecordError>),
    /// A record the reader understands but this program does not model (a DYR model other
    /// than GENCLS when the caller refuses unsupported models).
    #[error("{file}:{line}: {record}: {message}")]
    Unsupported {
        file: String,
        line: usize,
        record: String,
        message: String,
    },
    /// An inline `[network]` table is wrong (file, line, column, dotted field, range).
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The network as a whole is inconsistent (a load at a bus that does not exist, an
    /// island without a slack bus...).
    #[error("{0}")]
    Topology(String),
    /// Newton–Raphson did not reach the tolerance: no solution is returned.
    #[error(
        "power flow did not converge in {iterations} iterations: largest mismatch \
         {mismatch_pu:.3e} pu at bus {bus} (tolerance {tolerance_pu:.1e} pu){hint}"
    )]
    NotConverged {
        iterations: usize,
        mismatch_pu: f64,
        bus: u32,
        tolerance_pu: f64,
        hint: String,
    },
}

/// A bad record: where it is, which field, what was found and what is allowed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}:{line}: {record}: field `{field}`{value}: {message}{allowed}",
    value = if value.is_empty() { String::new() } else { format!(" = {value}") },
    allowed = if allowed.is_empty() { String::new() } else { format!("; allowed: {allowed}") })]
pub struct RecordError {
    pub file: String,
    pub line: usize,
    /// The record as a person names it: `BUS record`, `transformer 3-7 '1'`, `mpc.gen row 4`.
    pub record: String,
    /// The field's name in the format's own spelling (`VM`, `BASKV`, `BR_X`).
    pub field: String,
    /// The text found (empty when the field is missing).
    pub value: String,
    pub message: String,
    /// What would have been accepted (empty when no range applies).
    pub allowed: String,
}

impl From<RecordError> for NetworkError {
    fn from(e: RecordError) -> NetworkError {
        NetworkError::Record(Box::new(e))
    }
}

impl NetworkError {
    /// 2 for bad input (every reader error), 1 for a power flow that did not converge.
    pub fn exit_code(&self) -> i32 {
        match self {
            NetworkError::NotConverged { .. } => 1,
            NetworkError::Io { .. }
            | NetworkError::Record(_)
            | NetworkError::Unsupported { .. }
            | NetworkError::Config(_)
            | NetworkError::Topology(_) => 2,
        }
    }
}

/// Something a reader skipped or changed; the caller decides whether to show it.
#[derive(Debug, Clone, PartialEq)]
pub struct Warning {
    pub file: String,
    pub line: usize,
    pub kind: WarningKind,
}

/// What a [`Warning`] is about.
#[derive(Debug, Clone, PartialEq)]
pub enum WarningKind {
    /// A RAW section that is not read, and how many lines it held.
    SkippedSection { section: String, lines: usize },
    /// A MATPOWER field (`mpc.gencost`, `mpc.bus_name`...) that is not read.
    SkippedField { field: String },
    /// A value this program does not model, replaced or ignored (remote voltage control...).
    Ignored { record: String, message: String },
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}: ", self.file, self.line)?;
        match &self.kind {
            WarningKind::SkippedSection { section, lines } => write!(
                f,
                "{section} data not read ({lines} line{}): not modelled",
                if *lines == 1 { "" } else { "s" }
            ),
            WarningKind::SkippedField { field } => write!(f, "{field} not read"),
            WarningKind::Ignored { record, message } => write!(f, "{record}: {message}"),
        }
    }
}
