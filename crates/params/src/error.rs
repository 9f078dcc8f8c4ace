use std::fmt;
use std::sync::Arc;

/// Where a value came from: a line of a file, a `--set` override, or the built-in default.
#[derive(Debug, Clone, PartialEq)]
pub enum Origin {
    /// 1-based line and column in the named file.
    /// (The file's name shared: every value of a file carries it, and a sweep clones them
    /// for every point.)
    File {
        file: Arc<str>,
        line: usize,
        col: usize,
    },
    /// A `--set path=value` override on the command line.
    Override,
    /// The schema's default (the field was absent).
    Default { file: Arc<str> },
}

impl fmt::Display for Origin {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Origin::File { file, line, col } => write!(f, "{file}:{line}:{col}"),
            Origin::Override => write!(f, "command line (--set)"),
            Origin::Default { file } => write!(f, "{file} (built-in default)"),
        }
    }
}

/// Every way a settings file or override can be wrong. Each variant names where it happened,
/// the field, and what would have been accepted.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
pub enum ConfigError {
    #[error("{file}: cannot read: {message}")]
    Io { file: String, message: String },
    #[error("{file}:{line}:{col}: TOML syntax error: {message}")]
    Syntax {
        file: String,
        line: usize,
        col: usize,
        message: String,
    },
    #[error("{origin}: unknown field `{field}`{hint}")]
    UnknownField {
        origin: Origin,
        field: String,
        hint: String,
    },
    #[error("{origin}: field `{field}` must be {expected}, found {found}")]
    WrongType {
        origin: Origin,
        field: String,
        expected: String,
        found: String,
    },
    #[error("{origin}: field `{field}` = {value} is out of range; allowed: {allowed}")]
    OutOfRange {
        origin: Origin,
        field: String,
        value: String,
        allowed: String,
    },
    #[error("{file}: required field `{field}` is missing ({meaning})")]
    Missing {
        file: String,
        field: String,
        meaning: String,
    },
    #[error("{origin}: field `{field}`: {message}; allowed: {allowed}")]
    Invalid {
        origin: Origin,
        field: String,
        message: String,
        allowed: String,
    },
    #[error("--set `{text}`: {message}")]
    BadOverride { text: String, message: String },
}

impl ConfigError {
    /// The same error with `prefix` put before the field it names (an array element's
    /// field `duration_s` becomes `events.0.duration_s`).
    pub fn under(mut self, prefix: &str) -> ConfigError {
        match &mut self {
            ConfigError::UnknownField { field, .. }
            | ConfigError::WrongType { field, .. }
            | ConfigError::OutOfRange { field, .. }
            | ConfigError::Missing { field, .. }
            | ConfigError::Invalid { field, .. } => {
                if field.is_empty() {
                    *field = prefix.trim_end_matches('.').to_string();
                } else {
                    field.insert_str(0, prefix);
                }
            }
            ConfigError::Io { .. }
            | ConfigError::Syntax { .. }
            | ConfigError::BadOverride { .. } => {}
        }
        self
    }
}
