//! Errors of the COMTRADE reader and writer: every one names the file, where in it (a line
//! of a text file, or a record and byte offset of a binary data file) and the field.

use std::fmt;

/// Where in a file a problem is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Location {
    /// 1-based line of a text file (`.cfg`, ASCII `.dat`, `.cff`).
    Line(usize),
    /// 1-based data record of a binary `.dat` (or the data section of a `.cff`) and the byte
    /// offset of that record's start in the file.
    Record { record: u64, byte: u64 },
    /// The file as a whole (its size, a missing section, or values handed to the writer).
    File,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::Line(l) => write!(f, ":{l}"),
            Location::Record { record, byte } => write!(f, ": record {record} (byte {byte})"),
            Location::File => Ok(()),
        }
    }
}

/// A malformed COMTRADE file (reading) or an inconsistent record (writing).
///
/// Displayed as `FILE:LINE: field `FIELD`: MESSAGE`, e.g.
/// ``rec.cfg:4: field `a` (analog channel 2): expected a real number, found "x"``.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ComtradeError {
    pub file: String,
    pub location: Location,
    /// The field as the standard names it (`nrates`, `endsamp`, `a` (analog channel 2), …).
    pub field: String,
    pub message: String,
}

impl ComtradeError {
    pub(crate) fn new(
        file: &str,
        location: Location,
        field: impl Into<String>,
        message: impl Into<String>,
    ) -> ComtradeError {
        ComtradeError {
            file: file.to_string(),
            location,
            field: field.into(),
            message: message.into(),
        }
    }

    /// The 1-based line, for errors in text files.
    pub fn line(&self) -> Option<usize> {
        match self.location {
            Location::Line(l) => Some(l),
            _ => None,
        }
    }
}

impl fmt::Display for ComtradeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}{}: field `{}`: {}",
            self.file, self.location, self.field, self.message
        )
    }
}

impl std::error::Error for ComtradeError {}

/// Shorthand for the parsers.
pub type Result<T> = std::result::Result<T, ComtradeError>;

/// Quote untrusted text for a message: at most 40 characters, control characters escaped.
pub(crate) fn quote(s: &str) -> String {
    let mut out: String = s.chars().take(40).flat_map(char::escape_debug).collect();
    if s.chars().count() > 40 {
        out.push('…');
    }
    format!("\"{out}\"")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_names_file_location_and_field() {
        let e = ComtradeError::new("r.cfg", Location::Line(4), "a (analog channel 2)", "bad");
        assert_eq!(e.to_string(), "r.cfg:4: field `a (analog channel 2)`: bad");
        assert_eq!(e.line(), Some(4));
        let e = ComtradeError::new(
            "r.dat",
            Location::Record {
                record: 3,
                byte: 68,
            },
            "A1",
            "x",
        );
        assert_eq!(e.to_string(), "r.dat: record 3 (byte 68): field `A1`: x");
        assert_eq!(e.line(), None);
        let e = ComtradeError::new("r.dat", Location::File, "size", "y");
        assert_eq!(e.to_string(), "r.dat: field `size`: y");
    }

    #[test]
    fn quote_is_bounded_and_escaped() {
        assert_eq!(quote("a\tb"), "\"a\\tb\"");
        let long = "x".repeat(100);
        assert_eq!(quote(&long).chars().count(), 40 + 3);
    }
}
