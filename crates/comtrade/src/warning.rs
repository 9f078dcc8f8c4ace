//! What the lenient reader tolerates: each deviation from the standard that other readers
//! accept is read with a [`Warning`] naming the file, where in it, the field and what was
//! assumed. [`ParseOptions::strict`] refuses them instead (as an error naming the same).

use std::fmt;

use super::error::{quote, Location};
use super::text::TextEncoding;
use super::Revision;

/// How the readers treat deviations and decode text.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ParseOptions {
    /// Refuse every deviation a lenient reading would accept with a warning.
    pub strict: bool,
    /// The encoding of the text fields (names, units, the `.cff`'s INF and HDR).
    pub encoding: TextEncoding,
}

impl ParseOptions {
    /// Refuse every deviation; names are decoded as UTF-8 (invalid bytes replaced).
    pub fn strict() -> ParseOptions {
        ParseOptions {
            strict: true,
            encoding: TextEncoding::Utf8,
        }
    }
}

/// A value read leniently, with what was assumed on the way.
#[derive(Debug, Clone, PartialEq)]
pub struct Parsed<T> {
    pub value: T,
    pub warnings: Vec<Warning>,
}

/// One deviation that was read with an assumption.
#[derive(Debug, Clone, PartialEq)]
pub struct Warning {
    pub file: String,
    pub location: Location,
    /// The field as the standard names it.
    pub field: String,
    pub deviation: Deviation,
}

impl Warning {
    pub(crate) fn new(
        file: &str,
        location: Location,
        field: impl Into<String>,
        deviation: Deviation,
    ) -> Warning {
        Warning {
            file: file.to_string(),
            location,
            field: field.into(),
            deviation,
        }
    }
}

/// The deviations the lenient reader accepts, with what it assumes for each.
#[derive(Debug, Clone, PartialEq)]
pub enum Deviation {
    /// `rev_year` is not 1991, 1999 or 2013 (e.g. 1997, 2000, 2001).
    UnknownRevision { found: String, assumed: Revision },
    /// The text is not UTF-8; it was decoded as `encoding` (detected or as asked).
    TextEncoding {
        encoding: TextEncoding,
        detected: bool,
    },
    /// `TT` is not `##A + ##D`.
    ChannelTotal { tt: u64, analog: u64, status: u64 },
    /// An analog channel line with 11 or 12 fields (neither 1991's 10 nor 13).
    AnalogFields { found: usize },
    /// `PS` is neither P nor S.
    ScalingLetter { found: String },
    /// Secondary values (`PS = S`) with a ratio that is not positive.
    Ratio { primary: f64, secondary: f64 },
    /// A numeric field that is informational only (`skew`, `min`, `max`) could not be read.
    InformationalNumber { found: String, assumed: f64 },
    /// A status channel line with 4 fields (`Dn,ch_id,ph,y`) or more than 5.
    StatusFields { found: usize },
    /// A status channel's normal state `y` is not 0 or 1.
    NormalState { found: String },
    /// A `.cfg` date/time that cannot be read; `assumed` is the time used.
    Timestamp { found: String, assumed: String },
    /// `timemult` is not a positive number.
    TimeMultiplier { found: String },
    /// 2013 `time_code` or `local_code` is not a UTC offset.
    TimeCode { found: String, assumed: String },
    /// 2013 `tmq_code` is not one hex digit.
    TimeQuality { found: String, assumed: String },
    /// 2013 `leapsec` is not 0–3.
    LeapSecond { found: String },
    /// The `.dat` holds another number of records than `endsamp` declares.
    SampleCount { declared: u64, found: u64 },
    /// The `.dat` ends with DOS end-of-file bytes (0x1A).
    DosEof { bytes: usize },
    /// The binary `.dat` ends inside a record.
    PartialRecord { bytes: usize, record_bytes: usize },
    /// Time stamps that are negative or not numbers although sampling rates are given (they
    /// are then not used).
    UnusedTimestamps { count: u64, first: String },
    /// An ASCII status value that is not 0 or 1.
    StatusValue { count: u64, first: String },
    /// An ASCII analog value that is not a number (read as missing).
    AnalogValue { count: u64, first: String },
    /// More fields on an ASCII record than the channels declare.
    ExtraFields { count: u64 },
}

impl fmt::Display for Deviation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use Deviation::*;
        match self {
            UnknownRevision { found, assumed } => write!(
                f,
                "{} is not 1991, 1999 or 2013; read as revision {}",
                quote(found),
                assumed.year()
            ),
            TextEncoding { encoding, detected } => write!(
                f,
                "text is not UTF-8; decoded as {} ({})",
                encoding.name(),
                if *detected {
                    "detected; --encoding sets it"
                } else {
                    "as asked"
                }
            ),
            ChannelTotal { tt, analog, status } => write!(
                f,
                "{tt} is not the sum of {analog} analog and {status} status channels; assumed {} channels (##A + ##D)",
                analog + status
            ),
            AnalogFields { found } => write!(
                f,
                "the line has {found} fields (10 or 13 expected); read the first ten, ratio 1:1, primary values unless given"
            ),
            ScalingLetter { found } => {
                write!(f, "expected P or S, found {}; assumed P (primary values)", quote(found))
            }
            Ratio { primary, secondary } => write!(
                f,
                "values are secondary but the ratio {primary}:{secondary} is not positive; assumed the values are primary"
            ),
            InformationalNumber { found, assumed } => write!(
                f,
                "expected a real number, found {}; assumed {assumed} (the field is informational)",
                quote(found)
            ),
            StatusFields { found } => write!(
                f,
                "the status line has {found} fields (Dn,ch_id,ph,ccbm,y expected); read as Dn,ch_id,ph,y with ccbm empty"
            ),
            NormalState { found } => {
                write!(f, "expected 0 or 1, found {}; assumed 0", quote(found))
            }
            Timestamp { found, assumed } => write!(
                f,
                "{} is not a date and time this reader knows; assumed {assumed}",
                quote(found)
            ),
            TimeMultiplier { found } => {
                write!(f, "{} is not a positive number; assumed 1", quote(found))
            }
            TimeCode { found, assumed } => write!(
                f,
                "{} is not a UTC offset like 0, -4 or +5h30; assumed {assumed}",
                quote(found)
            ),
            TimeQuality { found, assumed } => write!(
                f,
                "{} is not one hexadecimal digit; assumed {assumed}",
                quote(found)
            ),
            LeapSecond { found } => {
                write!(f, "{} is not 0, 1, 2 or 3; assumed 0 (no leap second)", quote(found))
            }
            SampleCount { declared, found } => {
                let why = if *found == declared + 1 {
                    " (samples numbered from 0?)"
                } else if found < declared {
                    " (the recording ends early?)"
                } else {
                    ""
                };
                write!(
                    f,
                    "the data holds {found} records, the configuration declares {declared}{why}; read the {found} records the file holds"
                )
            }
            DosEof { bytes } => write!(
                f,
                "{bytes} DOS end-of-file byte{} (0x1A) after the data; ignored",
                if *bytes == 1 { "" } else { "s" }
            ),
            PartialRecord {
                bytes,
                record_bytes,
            } => write!(
                f,
                "the data ends {bytes} bytes into a {record_bytes}-byte record; the incomplete record is ignored"
            ),
            UnusedTimestamps { count, first } => write!(
                f,
                "{count} time stamp{} negative or not a number (first {}); not used, since the sampling rates time the samples",
                if *count == 1 { " is" } else { "s are" },
                quote(first)
            ),
            StatusValue { count, first } => write!(
                f,
                "{count} status value{} not 0 or 1 (first {}); read as 0",
                if *count == 1 { " is" } else { "s are" },
                quote(first)
            ),
            AnalogValue { count, first } => write!(
                f,
                "{count} analog value{} not a number (first {}); read as missing",
                if *count == 1 { " is" } else { "s are" },
                quote(first)
            ),
            ExtraFields { count } => write!(
                f,
                "{count} record{} more fields than the channels declare; the extra fields are ignored",
                if *count == 1 { " has" } else { "s have" }
            ),
        }
    }
}

impl fmt::Display for Warning {
    /// `FILE:LINE: field `FIELD`: what was found; what was assumed`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}{}: field `{}`: {}",
            self.file, self.location, self.field, self.deviation
        )
    }
}

/// Collects warnings, or turns the first deviation into an error when strict.
pub(crate) struct Lenience {
    pub(crate) strict: bool,
    pub(crate) warnings: Vec<Warning>,
}

impl Lenience {
    pub(crate) fn new(strict: bool) -> Lenience {
        Lenience {
            strict,
            warnings: Vec::new(),
        }
    }

    /// Accept a deviation with a warning, or (strict) refuse it with `refusal`.
    pub(crate) fn tolerate(
        &mut self,
        refusal: super::ComtradeError,
        deviation: Deviation,
    ) -> super::error::Result<()> {
        if self.strict {
            return Err(refusal);
        }
        self.warnings.push(Warning {
            file: refusal.file,
            location: refusal.location,
            field: refusal.field,
            deviation,
        });
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_names_file_line_field_and_assumption() {
        let w = Warning::new(
            "r.cfg",
            Location::Line(1),
            "rev_year",
            Deviation::UnknownRevision {
                found: "2001".into(),
                assumed: Revision::R1999,
            },
        );
        assert_eq!(
            w.to_string(),
            "r.cfg:1: field `rev_year`: \"2001\" is not 1991, 1999 or 2013; read as revision 1999"
        );
        let w = Warning::new(
            "r.dat",
            Location::File,
            "endsamp",
            Deviation::SampleCount {
                declared: 10,
                found: 11,
            },
        );
        assert!(w.to_string().contains("samples numbered from 0?"), "{w}");
    }

    #[test]
    fn strict_refuses_lenient_warns() {
        let err = super::super::ComtradeError::new("r.cfg", Location::Line(3), "f", "bad");
        let mut l = Lenience::new(true);
        assert_eq!(
            l.tolerate(err.clone(), Deviation::LeapSecond { found: "9".into() }),
            Err(err.clone())
        );
        let mut l = Lenience::new(false);
        l.tolerate(err, Deviation::LeapSecond { found: "9".into() })
            .unwrap();
        assert_eq!(l.warnings.len(), 1);
        assert_eq!(l.warnings[0].location, Location::Line(3));
    }
}
