//! The configuration file: parse any revision, write any revision.
//!
//! ```text
//! station_name,rec_dev_id,rev_year                      (1991: no rev_year)
//! TT,##A,##D
//! An,ch_id,ph,ccbm,uu,a,b,skew,min,max,primary,secondary,PS   (1991: first ten)
//! Dn,ch_id,ph,ccbm,y                                    (1991: Dn,ch_id,y)
//! lf
//! nrates
//! samp,endsamp                                          (nrates lines; one if nrates = 0)
//! dd/mm/yyyy,hh:mm:ss.ssssss                            first sample (1991: mm/dd/yy)
//! dd/mm/yyyy,hh:mm:ss.ssssss                            trigger
//! ft
//! timemult                                              (1999, 2013)
//! time_code,local_code                                  (2013)
//! tmq_code,leapsec                                      (2013)
//! ```
//!
//! Reading is lenient where the standard's own readers are (surrounding blanks, CR/LF or LF,
//! a byte-order mark, a trailing SUB (0x1A), a blank `b`, `skew`, `lf` or `timemult`, a
//! 2013 file without its last two lines, 10-field analog lines in any revision) and strict
//! everywhere else.

use std::borrow::Cow;
use std::fmt::Write as _;

use super::error::{quote, ComtradeError, Location, Result};
use super::text::{decode, TextEncoding};
use super::warning::{Deviation, Lenience, ParseOptions, Parsed, Warning};
use super::{
    AnalogChannel, Config, DataFormat, Revision, SampleRate, Scaling, StatusChannel, TimeInfo,
    Timestamp,
};

/// Text lines of a byte buffer with their 1-based numbers: LF or CR/LF endings, SUB (0x1A)
/// removed, invalid UTF-8 replaced.
pub(crate) struct TextLines<'a> {
    rest: &'a [u8],
    pub(crate) next_line: usize,
}

impl<'a> TextLines<'a> {
    pub(crate) fn new(bytes: &'a [u8], first_line: usize) -> TextLines<'a> {
        let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
        TextLines {
            rest: bytes,
            next_line: first_line,
        }
    }
}

impl<'a> Iterator for TextLines<'a> {
    type Item = (usize, Cow<'a, str>);
    fn next(&mut self) -> Option<Self::Item> {
        if self.rest.is_empty() {
            return None;
        }
        let (line, rest) = match self.rest.iter().position(|&b| b == b'\n') {
            Some(i) => (&self.rest[..i], &self.rest[i + 1..]),
            None => (self.rest, &[][..]),
        };
        self.rest = rest;
        let n = self.next_line;
        self.next_line += 1;
        let line = line.strip_suffix(b"\r").unwrap_or(line);
        let text = String::from_utf8_lossy(line);
        let text = if text.contains('\u{1A}') {
            Cow::Owned(text.replace('\u{1A}', ""))
        } else {
            text
        };
        Some((n, text))
    }
}

struct Reader<'a> {
    file: &'a str,
    lines: TextLines<'a>,
    last: usize,
}

impl<'a> Reader<'a> {
    /// The next line, or an error naming the field that should have been on it.
    fn required(&mut self, field: &str) -> Result<(usize, String)> {
        match self.lines.next() {
            Some((n, t)) => {
                self.last = n;
                Ok((n, t.into_owned()))
            }
            None => Err(ComtradeError::new(
                self.file,
                Location::Line(self.last + 1),
                field,
                format!("missing: the configuration ends after line {}", self.last),
            )),
        }
    }
    /// The next line if there is one that is not blank.
    fn optional(&mut self) -> Option<(usize, String)> {
        let (n, t) = self.lines.next()?;
        self.last = n;
        (!t.trim().is_empty()).then(|| (n, t.into_owned()))
    }
}

fn fields(line: &str) -> Vec<&str> {
    line.split(',').map(str::trim).collect()
}

struct Ctx<'a> {
    file: &'a str,
    line: usize,
}

impl Ctx<'_> {
    fn err(&self, field: impl Into<String>, message: impl Into<String>) -> ComtradeError {
        ComtradeError::new(self.file, Location::Line(self.line), field, message)
    }
    fn get<'f>(&self, f: &[&'f str], i: usize, field: &str, layout: &str) -> Result<&'f str> {
        f.get(i).copied().ok_or_else(|| {
            self.err(
                field,
                format!("missing: the line has {} fields ({layout})", f.len()),
            )
        })
    }
    fn uint(&self, s: &str, field: &str) -> Result<u64> {
        let t = s.strip_prefix('+').unwrap_or(s);
        if t.is_empty() || !t.bytes().all(|b| b.is_ascii_digit()) {
            return Err(self.err(
                field,
                format!("expected a non-negative integer, found {}", quote(s)),
            ));
        }
        t.parse()
            .map_err(|_| self.err(field, format!("integer {} is too large", quote(s))))
    }
    fn u32(&self, s: &str, field: &str) -> Result<u32> {
        let v = self.uint(s, field)?;
        u32::try_from(v).map_err(|_| self.err(field, format!("{v} is too large")))
    }
    fn real(&self, s: &str, field: &str) -> Result<f64> {
        parse_real(s)
            .ok_or_else(|| self.err(field, format!("expected a real number, found {}", quote(s))))
    }
    fn real_or(&self, s: &str, field: &str, default: f64) -> Result<f64> {
        if s.is_empty() {
            Ok(default)
        } else {
            self.real(s, field)
        }
    }
}

/// A finite real number in decimal or scientific notation.
pub(crate) fn parse_real(s: &str) -> Option<f64> {
    let s = s.trim();
    let ok = !s.is_empty()
        && s.bytes()
            .all(|b| b.is_ascii_digit() || matches!(b, b'+' | b'-' | b'.' | b'e' | b'E'));
    if !ok {
        return None;
    }
    s.parse::<f64>().ok().filter(|x| x.is_finite())
}

/// Parse a configuration file strictly (every deviation from the standard that
/// [`read_cfg`] would tolerate is an error; names are decoded as UTF-8). `file` names it in
/// errors.
pub fn parse_cfg(file: &str, bytes: &[u8]) -> Result<Config> {
    let mut len = Lenience::new(true);
    parse_cfg_at(file, bytes, 1, TextEncoding::Utf8, &mut len)
}

/// Read a configuration file, leniently unless `opts.strict`: the deviations other readers
/// accept (docs/comtrade.md, "Lenient reading") are read with a [`Warning`] each.
pub fn read_cfg(file: &str, bytes: &[u8], opts: &ParseOptions) -> Result<Parsed<Config>> {
    let mut len = Lenience::new(opts.strict);
    let value = parse_cfg_at(file, bytes, 1, opts.encoding, &mut len)?;
    Ok(Parsed {
        value,
        warnings: len.warnings,
    })
}

/// Decode the text of a configuration (or a `.cff` section) as `enc`, with a warning if it
/// is not UTF-8.
pub(crate) fn decode_text(
    file: &str,
    bytes: &[u8],
    enc: TextEncoding,
    len: &mut Lenience,
) -> String {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    let (text, used) = decode(bytes, enc);
    if used != TextEncoding::Utf8 && std::str::from_utf8(bytes).is_err() {
        len.warnings.push(Warning::new(
            file,
            Location::File,
            "text encoding",
            Deviation::TextEncoding {
                encoding: used,
                detected: enc == TextEncoding::Auto,
            },
        ));
    }
    text
}

/// Parse configuration text whose first line is line `first_line` of `file` (a `.cff`
/// passes the line after its section header).
pub(crate) fn parse_cfg_at(
    file: &str,
    bytes: &[u8],
    first_line: usize,
    enc: TextEncoding,
    len: &mut Lenience,
) -> Result<Config> {
    let decoded;
    let bytes = if enc == TextEncoding::Utf8 {
        bytes
    } else {
        decoded = decode_text(file, bytes, enc, len);
        decoded.as_bytes()
    };
    let mut rd = Reader {
        file,
        lines: TextLines::new(bytes, first_line),
        last: first_line.saturating_sub(1),
    };

    // Line 1: station_name,rec_dev_id[,rev_year]
    let (line, text) = rd.required("station_name")?;
    let cx = Ctx { file, line };
    let f = fields(&text);
    if f.len() < 2 {
        return Err(cx.err(
            "rec_dev_id",
            "missing: line 1 must be station_name,rec_dev_id[,rev_year]",
        ));
    }
    let station_name = f[0].to_string();
    let rec_dev_id = f[1].to_string();
    let revision = match f.get(2).copied().unwrap_or("") {
        "" | "1991" => Revision::R1991,
        "1999" => Revision::R1999,
        "2013" => Revision::R2013,
        other => {
            let assumed = assumed_revision(other);
            len.tolerate(
                cx.err(
                    "rev_year",
                    format!(
                        "{} is not a revision this reader knows (1991, 1999, 2013)",
                        quote(other)
                    ),
                ),
                Deviation::UnknownRevision {
                    found: other.to_string(),
                    assumed,
                },
            )?;
            assumed
        }
    };

    // Line 2: TT,##A,##D
    let (line, text) = rd.required("TT")?;
    let cx = Ctx { file, line };
    let f = fields(&text);
    let layout = "TT,##A,##D";
    let tt = cx.uint(cx.get(&f, 0, "TT", layout)?, "TT")?;
    let count = |s: &str, suffix: char, field: &str| -> Result<u64> {
        let digits = s
            .strip_suffix(suffix)
            .or_else(|| s.strip_suffix(suffix.to_ascii_lowercase()))
            .ok_or_else(|| {
                cx.err(
                    field,
                    format!(
                        "expected a count followed by `{suffix}`, found {}",
                        quote(s)
                    ),
                )
            })?;
        cx.uint(digits.trim(), field)
    };
    let n_analog = count(cx.get(&f, 1, "##A", layout)?, 'A', "##A")?;
    let n_status = count(cx.get(&f, 2, "##D", layout)?, 'D', "##D")?;
    if n_analog.checked_add(n_status) != Some(tt) {
        len.tolerate(
            cx.err(
                "TT",
                format!("{tt} is not the sum of {n_analog} analog and {n_status} status channels"),
            ),
            Deviation::ChannelTotal {
                tt,
                analog: n_analog,
                status: n_status,
            },
        )?;
    }

    let mut analog = Vec::new();
    for k in 1..=n_analog {
        let (line, text) = rd.required(&format!("An (analog channel {k})"))?;
        analog.push(parse_analog(&Ctx { file, line }, &text, k, len)?);
    }
    let mut status = Vec::new();
    for k in 1..=n_status {
        let (line, text) = rd.required(&format!("Dn (status channel {k})"))?;
        status.push(parse_status(&Ctx { file, line }, &text, k, len)?);
    }

    let (line, text) = rd.required("lf")?;
    let cx = Ctx { file, line };
    let lf = cx.real_or(text.trim(), "lf", 0.0)?;
    if lf < 0.0 {
        return Err(cx.err("lf", format!("line frequency {lf} Hz is negative")));
    }

    let (line, text) = rd.required("nrates")?;
    let cx = Ctx { file, line };
    let nrates = cx.uint(text.trim(), "nrates")?;
    let mut sample_rates = Vec::new();
    let mut prev_end = 0u64;
    for k in 1..=nrates.max(1) {
        let (line, text) = rd.required(&format!("samp (rate {k})"))?;
        let cx = Ctx { file, line };
        let f = fields(&text);
        let layout = "samp,endsamp";
        let rate_hz = cx.real(cx.get(&f, 0, "samp", layout)?, "samp")?;
        if rate_hz < 0.0 {
            return Err(cx.err("samp", format!("sampling rate {rate_hz} Hz is negative")));
        }
        if nrates > 0 && rate_hz == 0.0 && nrates > 1 {
            return Err(cx.err(
                "samp",
                "a rate of 0 (time stamps only) is allowed only with nrates = 0 or 1",
            ));
        }
        let end_sample = cx.uint(cx.get(&f, 1, "endsamp", layout)?, "endsamp")?;
        if end_sample < prev_end {
            return Err(cx.err(
                "endsamp",
                format!("{end_sample} is before the previous rate's last sample {prev_end}"),
            ));
        }
        prev_end = end_sample;
        sample_rates.push(SampleRate {
            rate_hz,
            end_sample,
        });
    }

    let mut stamp = |field: &str, fallback: Timestamp, len: &mut Lenience| -> Result<Timestamp> {
        let (line, text) = rd.required(field)?;
        if text.trim().is_empty() {
            return Ok(Timestamp::default());
        }
        match Timestamp::parse(text.trim(), revision, file, line, field) {
            Ok(t) => Ok(t),
            Err(e) => {
                len.tolerate(
                    e,
                    Deviation::Timestamp {
                        found: text.trim().to_string(),
                        assumed: if field == "trigger time" {
                            "the time of the first sample".to_string()
                        } else {
                            fallback.to_cfg(revision)
                        },
                    },
                )?;
                Ok(fallback)
            }
        }
    };
    let start = stamp("start time", Timestamp::default(), len)?;
    let trigger = stamp("trigger time", start, len)?;

    let (line, text) = rd.required("ft")?;
    let format = DataFormat::from_name(&text).ok_or_else(|| {
        Ctx { file, line }.err(
            "ft",
            format!(
                "{} is not a data file type (ASCII, BINARY, BINARY32, FLOAT32)",
                quote(text.trim())
            ),
        )
    })?;

    let mut time_multiplier = 1.0;
    let mut time_info = None;
    if revision >= Revision::R1999 {
        if let Some((line, text)) = rd.optional() {
            let cx = Ctx { file, line };
            let found = || Deviation::TimeMultiplier {
                found: text.trim().to_string(),
            };
            match cx.real(text.trim(), "timemult") {
                Ok(m) if m > 0.0 => time_multiplier = m,
                Ok(m) => {
                    len.tolerate(cx.err("timemult", format!("{m} must be positive")), found())?
                }
                Err(e) => len.tolerate(e, found())?,
            }
        }
    }
    if revision == Revision::R2013 {
        if let Some((line, text)) = rd.optional() {
            let cx = Ctx { file, line };
            let f = fields(&text);
            let layout = "time_code,local_code";
            let time_code = cx.get(&f, 0, "time_code", layout)?;
            let mut info = TimeInfo::default();
            if valid_time_code(time_code) {
                info.time_code = time_code.to_string();
            } else {
                len.tolerate(
                    cx.err(
                        "time_code",
                        format!(
                            "{} is not a UTC offset like 0, -4 or +5h30",
                            quote(time_code)
                        ),
                    ),
                    Deviation::TimeCode {
                        found: time_code.to_string(),
                        assumed: "0 (UTC)".into(),
                    },
                )?;
            }
            match cx.get(&f, 1, "local_code", layout) {
                Ok(lc) if valid_time_code(lc) || lc.eq_ignore_ascii_case("x") => {
                    info.local_code = lc.to_string();
                }
                other => {
                    let found = other.as_ref().map_or("", |s| *s).to_string();
                    let refusal = other.err().unwrap_or_else(|| {
                        cx.err(
                            "local_code",
                            format!(
                                "{} is not a UTC offset like 0, -4, +5h30, or x",
                                quote(&found)
                            ),
                        )
                    });
                    len.tolerate(
                        refusal,
                        Deviation::TimeCode {
                            found,
                            assumed: "x (not applicable)".into(),
                        },
                    )?;
                    info.local_code = "x".into();
                }
            }
            if let Some((line, text)) = rd.optional() {
                let cx = Ctx { file, line };
                let f = fields(&text);
                let layout = "tmq_code,leapsec";
                let tmq = cx.get(&f, 0, "tmq_code", layout)?;
                if tmq.len() == 1 && tmq.bytes().all(|b| b.is_ascii_hexdigit()) {
                    info.tmq_code = tmq.to_ascii_uppercase();
                } else {
                    // "0000": the same number written wider; anything else: F (fault).
                    let assumed = u8::from_str_radix(tmq, 16)
                        .ok()
                        .filter(|&v| v <= 15)
                        .map_or("F".to_string(), |v| format!("{v:X}"));
                    len.tolerate(
                        cx.err(
                            "tmq_code",
                            format!("{} is not one hexadecimal digit", quote(tmq)),
                        ),
                        Deviation::TimeQuality {
                            found: tmq.to_string(),
                            assumed: assumed.clone(),
                        },
                    )?;
                    info.tmq_code = assumed;
                }
                let leap = cx
                    .get(&f, 1, "leapsec", layout)
                    .and_then(|s| cx.uint(s, "leapsec"))
                    .and_then(|v| {
                        if v > 3 {
                            Err(cx.err("leapsec", format!("{v} is not 0, 1, 2 or 3")))
                        } else {
                            Ok(v)
                        }
                    });
                match leap {
                    Ok(v) => info.leap_second = v as u8,
                    Err(e) => len.tolerate(
                        e,
                        Deviation::LeapSecond {
                            found: f.get(1).copied().unwrap_or("").to_string(),
                        },
                    )?,
                }
            }
            time_info = Some(info);
        }
    }

    Ok(Config {
        station_name,
        rec_dev_id,
        revision,
        analog,
        status,
        line_frequency_hz: lf,
        sample_rates,
        start,
        trigger,
        format,
        time_multiplier,
        time_info,
    })
}

/// The revision an unknown `rev_year` is read as: years before 1999 (1997: the draft that
/// became 1999) and up to 2012 as 1999, later ones as 2013, and text that is no year as 1999.
fn assumed_revision(found: &str) -> Revision {
    match found.trim().parse::<u32>() {
        Ok(y) if y < 1991 => Revision::R1991,
        Ok(y) if y >= 2013 => Revision::R2013,
        _ => Revision::R1999,
    }
}

/// `0`, `-4`, `+10h30`: a sign (optional for 0), up to two digits of hours, optionally `h`
/// and two digits of minutes.
fn valid_time_code(s: &str) -> bool {
    let body = s.strip_prefix(['+', '-']).unwrap_or(s);
    let (h, m) = match body.split_once('h') {
        Some((h, m)) => (h, Some(m)),
        None => (body, None),
    };
    let digits = |t: &str, lo: usize, hi: usize| {
        (lo..=hi).contains(&t.len()) && t.bytes().all(|b| b.is_ascii_digit())
    };
    digits(h, 1, 2) && m.is_none_or(|m| digits(m, 2, 2))
}

fn parse_analog(cx: &Ctx, text: &str, k: u64, len: &mut Lenience) -> Result<AnalogChannel> {
    const NAMES: [&str; 13] = [
        "An",
        "ch_id",
        "ph",
        "ccbm",
        "uu",
        "a",
        "b",
        "skew",
        "min",
        "max",
        "primary",
        "secondary",
        "PS",
    ];
    let mut f = fields(text);
    let layout = "An,ch_id,ph,ccbm,uu,a,b,skew,min,max[,primary,secondary,PS]";
    let name = |field: &str| format!("{field} (analog channel {k})");
    if f.len() < 10 || (f.len() > 10 && f.len() < 13) {
        let missing = NAMES.get(f.len()).copied().unwrap_or("An");
        let refusal = cx.err(
            name(missing),
            format!("missing: the line has {} fields ({layout})", f.len()),
        );
        if f.len() < 10 {
            return Err(refusal);
        }
        len.tolerate(refusal, Deviation::AnalogFields { found: f.len() })?;
        if f.len() == 11 {
            f.truncate(10);
        } else {
            f.push("P");
        }
    }
    let g = |i: usize, field: &str| cx.get(&f, i, &name(field), layout);
    let index = cx.u32(g(0, "An")?, &name("An"))?;
    let a = cx.real(g(5, "a")?, &name("a"))?;
    let b = cx.real_or(g(6, "b")?, &name("b"), 0.0)?;
    let mut informational = |i: usize, field: &str, assumed: f64| -> Result<f64> {
        let s = g(i, field)?;
        match cx.real_or(s, &name(field), 0.0) {
            Ok(v) => Ok(v),
            Err(e) => {
                len.tolerate(
                    e,
                    Deviation::InformationalNumber {
                        found: s.to_string(),
                        assumed,
                    },
                )?;
                Ok(assumed)
            }
        }
    };
    let skew_us = informational(7, "skew", 0.0)?;
    let min = informational(8, "min", 0.0)?;
    let max = informational(9, "max", 0.0)?;
    if g(8, "min")?.is_empty() || g(9, "max")?.is_empty() {
        // Blank min/max were refused before; keep that for strict reading.
        let which = if g(8, "min")?.is_empty() {
            "min"
        } else {
            "max"
        };
        len.tolerate(
            cx.err(
                name(which),
                format!("expected a real number, found {}", quote("")),
            ),
            Deviation::InformationalNumber {
                found: String::new(),
                assumed: 0.0,
            },
        )?;
    }
    let (primary, secondary, scaling) = if f.len() == 10 {
        (1.0, 1.0, Scaling::Primary)
    } else {
        let primary = cx.real_or(g(10, "primary")?, &name("primary"), 1.0)?;
        let secondary = cx.real_or(g(11, "secondary")?, &name("secondary"), 1.0)?;
        let ps = g(12, "PS")?;
        let scaling = if ps.eq_ignore_ascii_case("p") {
            Scaling::Primary
        } else if ps.eq_ignore_ascii_case("s") {
            Scaling::Secondary
        } else {
            len.tolerate(
                cx.err(name("PS"), format!("expected P or S, found {}", quote(ps))),
                Deviation::ScalingLetter {
                    found: ps.to_string(),
                },
            )?;
            Scaling::Primary
        };
        if scaling == Scaling::Secondary && (primary <= 0.0 || secondary <= 0.0) {
            len.tolerate(
                cx.err(
                    name("primary"),
                    format!(
                        "values are secondary (PS = S) but the ratio {primary}:{secondary} is not positive"
                    ),
                ),
                Deviation::Ratio { primary, secondary },
            )?;
            (primary, secondary, Scaling::Primary)
        } else {
            (primary, secondary, scaling)
        }
    };
    Ok(AnalogChannel {
        index,
        id: g(1, "ch_id")?.to_string(),
        phase: g(2, "ph")?.to_string(),
        ccbm: g(3, "ccbm")?.to_string(),
        unit: g(4, "uu")?.to_string(),
        a,
        b,
        skew_us,
        min,
        max,
        primary,
        secondary,
        scaling,
    })
}

fn parse_status(cx: &Ctx, text: &str, k: u64, len: &mut Lenience) -> Result<StatusChannel> {
    let f = fields(text);
    let name = |field: &str| format!("{field} (status channel {k})");
    let refusal = || {
        cx.err(
            name("y"),
            format!(
                "expected Dn,ch_id,ph,ccbm,y (or Dn,ch_id,y in 1991), found {} fields",
                f.len()
            ),
        )
    };
    let (id, phase, ccbm, y) = match f.as_slice() {
        [_, id, y] => (*id, "", "", *y),
        [_, id, ph, ccbm, y, ..] => (*id, *ph, *ccbm, *y),
        [_, id, ph, y] => {
            len.tolerate(refusal(), Deviation::StatusFields { found: 4 })?;
            (*id, *ph, "", *y)
        }
        [_, id] => {
            len.tolerate(
                refusal(),
                Deviation::NormalState {
                    found: String::new(),
                },
            )?;
            (*id, "", "", "0")
        }
        _ => return Err(refusal()),
    };
    let index = cx.u32(f.first().copied().unwrap_or(""), &name("Dn"))?;
    let normal = match y {
        "" | "0" => false,
        "1" => true,
        other => {
            len.tolerate(
                cx.err(
                    name("y"),
                    format!("expected 0 or 1, found {}", quote(other)),
                ),
                Deviation::NormalState {
                    found: other.to_string(),
                },
            )?;
            false
        }
    };
    Ok(StatusChannel {
        index,
        id: id.to_string(),
        phase: phase.to_string(),
        ccbm: ccbm.to_string(),
        normal,
    })
}

/// Text that reads back to `x` exactly: plain decimals when they are short (up to 16
/// characters), else the shorter of plain and scientific notation (always within the
/// standard's 32 characters).
pub(crate) fn fmt_real(x: f64) -> String {
    let s = format!("{x}");
    let e = format!("{x:e}");
    if s.len() <= 16 || s.len() <= e.len() {
        s
    } else {
        e
    }
}

/// The range field of a channel: integers for the integer formats, the shortest f32 text
/// for FLOAT32.
fn fmt_range(x: f64, format: DataFormat) -> String {
    if format == DataFormat::Float32 {
        let s = format!("{}", x as f32);
        if s.len() <= 32 {
            s
        } else {
            format!("{:e}", x as f32)
        }
    } else {
        fmt_real(x)
    }
}

fn check_text(s: &str, field: &str, max_len: usize) -> Result<()> {
    if s.contains([',', '\r', '\n']) {
        return Err(ComtradeError::new(
            "(writing .cfg)",
            Location::File,
            field,
            format!("{} contains a comma or a line break", quote(s)),
        ));
    }
    if s.chars().count() > max_len {
        return Err(ComtradeError::new(
            "(writing .cfg)",
            Location::File,
            field,
            format!("{} is longer than {max_len} characters", quote(s)),
        ));
    }
    Ok(())
}

fn check_finite(x: f64, field: &str) -> Result<()> {
    if x.is_finite() {
        Ok(())
    } else {
        Err(ComtradeError::new(
            "(writing .cfg)",
            Location::File,
            field,
            format!("{x} is not a finite number"),
        ))
    }
}

/// The configuration as text with CR/LF line ends, for `cfg.revision` (a 1991 file has no
/// fields for the ratios, `PS` and `timemult`, nor for the status channels' `ph`, `ccbm`;
/// they are left out).
///
/// Errors (located at `Location::File` of "(writing .cfg)") if the record cannot be written
/// as that revision: BINARY32/FLOAT32 before 2013, text fields with commas or line breaks or
/// over the standard's lengths (station and device 64 characters, `ch_id` 128, `ph` 2,
/// `ccbm` 64, `uu` 32), non-finite numbers, decreasing `endsamp`, a non-positive
/// `timemult`.
pub fn write_cfg(cfg: &Config) -> Result<String> {
    let rev = cfg.revision;
    let err =
        |field: &str, m: String| ComtradeError::new("(writing .cfg)", Location::File, field, m);
    if !cfg.format.defined_in(rev) {
        return Err(err(
            "ft",
            format!(
                "{} is not defined by revision {}",
                cfg.format.name(),
                rev.year()
            ),
        ));
    }
    check_text(&cfg.station_name, "station_name", 64)?;
    check_text(&cfg.rec_dev_id, "rec_dev_id", 64)?;
    let mut s = String::new();
    let mut line = |t: &str| {
        s.push_str(t);
        s.push_str("\r\n");
    };
    match rev {
        Revision::R1991 => line(&format!("{},{}", cfg.station_name, cfg.rec_dev_id)),
        _ => line(&format!(
            "{},{},{}",
            cfg.station_name,
            cfg.rec_dev_id,
            rev.year()
        )),
    }
    line(&format!(
        "{},{}A,{}D",
        cfg.analog.len() + cfg.status.len(),
        cfg.analog.len(),
        cfg.status.len()
    ));
    for (k, c) in cfg.analog.iter().enumerate() {
        let n = |f: &str| format!("{f} (analog channel {})", k + 1);
        check_text(&c.id, &n("ch_id"), 128)?;
        check_text(&c.phase, &n("ph"), 2)?;
        check_text(&c.ccbm, &n("ccbm"), 64)?;
        check_text(&c.unit, &n("uu"), 32)?;
        for (x, f) in [
            (c.a, "a"),
            (c.b, "b"),
            (c.skew_us, "skew"),
            (c.min, "min"),
            (c.max, "max"),
            (c.primary, "primary"),
            (c.secondary, "secondary"),
        ] {
            check_finite(x, &n(f))?;
        }
        let mut t = format!(
            "{},{},{},{},{},{},{},{},{},{}",
            c.index,
            c.id,
            c.phase,
            c.ccbm,
            c.unit,
            fmt_real(c.a),
            fmt_real(c.b),
            fmt_real(c.skew_us),
            fmt_range(c.min, cfg.format),
            fmt_range(c.max, cfg.format)
        );
        if rev >= Revision::R1999 {
            let _ = write!(
                t,
                ",{},{},{}",
                fmt_real(c.primary),
                fmt_real(c.secondary),
                c.scaling.letter()
            );
        }
        line(&t);
    }
    for (k, c) in cfg.status.iter().enumerate() {
        let n = |f: &str| format!("{f} (status channel {})", k + 1);
        check_text(&c.id, &n("ch_id"), 128)?;
        check_text(&c.phase, &n("ph"), 2)?;
        check_text(&c.ccbm, &n("ccbm"), 64)?;
        let y = u8::from(c.normal);
        match rev {
            Revision::R1991 => line(&format!("{},{},{y}", c.index, c.id)),
            _ => line(&format!("{},{},{},{},{y}", c.index, c.id, c.phase, c.ccbm)),
        }
    }
    check_finite(cfg.line_frequency_hz, "lf")?;
    line(&fmt_real(cfg.line_frequency_hz));
    if cfg.sample_rates.is_empty() {
        return Err(err(
            "nrates",
            "no sampling rate line (use rate 0 for time stamps only)".into(),
        ));
    }
    let only_stamps =
        cfg.sample_rates.len() == 1 && cfg.sample_rates.first().is_some_and(|r| r.rate_hz == 0.0);
    line(
        if only_stamps {
            "0".to_string()
        } else {
            cfg.sample_rates.len().to_string()
        }
        .as_str(),
    );
    let mut prev = 0;
    for r in &cfg.sample_rates {
        check_finite(r.rate_hz, "samp")?;
        if r.rate_hz < 0.0 || (r.rate_hz == 0.0 && !only_stamps) {
            return Err(err(
                "samp",
                format!("rate {} Hz is not positive", r.rate_hz),
            ));
        }
        if r.end_sample < prev {
            return Err(err("endsamp", format!("{} decreases", r.end_sample)));
        }
        prev = r.end_sample;
        line(&format!("{},{}", fmt_real(r.rate_hz), r.end_sample));
    }
    line(&cfg.start.to_cfg(rev));
    line(&cfg.trigger.to_cfg(rev));
    line(cfg.format.name());
    if rev >= Revision::R1999 {
        if !(cfg.time_multiplier.is_finite() && cfg.time_multiplier > 0.0) {
            return Err(err(
                "timemult",
                format!("{} must be positive", cfg.time_multiplier),
            ));
        }
        line(&fmt_real(cfg.time_multiplier));
    }
    if rev == Revision::R2013 {
        let info = cfg.time_info.clone().unwrap_or_default();
        if !valid_time_code(&info.time_code) {
            return Err(err(
                "time_code",
                format!("{} is not a UTC offset", quote(&info.time_code)),
            ));
        }
        if !(valid_time_code(&info.local_code) || info.local_code.eq_ignore_ascii_case("x")) {
            return Err(err(
                "local_code",
                format!("{} is not a UTC offset", quote(&info.local_code)),
            ));
        }
        if info.tmq_code.len() != 1 || !info.tmq_code.bytes().all(|b| b.is_ascii_hexdigit()) {
            return Err(err(
                "tmq_code",
                format!("{} is not one hex digit", quote(&info.tmq_code)),
            ));
        }
        if info.leap_second > 3 {
            return Err(err("leapsec", format!("{} is not 0–3", info.leap_second)));
        }
        line(&format!("{},{}", info.time_code, info.local_code));
        line(&format!("{},{}", info.tmq_code, info.leap_second));
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(crate) const CFG_2013: &str = "SUB ONE,REL-7,2013\r\n\
        4,2A,2D\r\n\
        1,VA,A,LINE 1,kV,0.5,-1.25,12.5,-32767,32767,4000,1,P\r\n\
        2,IA,A,LINE 1,A,2,0,0,-100,100,2000,1,S\r\n\
        1,TRIP,,LINE 1,0\r\n\
        2,52A,A,,1\r\n\
        50\r\n\
        1\r\n\
        4800,9600\r\n\
        13/07/2024,10:20:30.123456\r\n\
        13/07/2024,10:20:31.000000\r\n\
        BINARY\r\n\
        1\r\n\
        +5h30,x\r\n\
        A,3\r\n";

    #[test]
    fn reads_every_2013_field() {
        let c = parse_cfg("r.cfg", CFG_2013.as_bytes()).unwrap();
        assert_eq!(c.station_name, "SUB ONE");
        assert_eq!(c.rec_dev_id, "REL-7");
        assert_eq!(c.revision, Revision::R2013);
        assert_eq!(c.analog.len(), 2);
        let va = &c.analog[0];
        assert_eq!(
            (va.index, &*va.id, &*va.phase, &*va.ccbm, &*va.unit),
            (1, "VA", "A", "LINE 1", "kV")
        );
        assert_eq!(
            (va.a, va.b, va.skew_us, va.min, va.max),
            (0.5, -1.25, 12.5, -32767.0, 32767.0)
        );
        assert_eq!(
            (va.primary, va.secondary, va.scaling),
            (4000.0, 1.0, Scaling::Primary)
        );
        assert_eq!(c.analog[1].scaling, Scaling::Secondary);
        assert_eq!(c.analog[1].to_primary(), 2000.0);
        assert_eq!(c.status[0].id, "TRIP");
        assert!(!c.status[0].normal && c.status[1].normal);
        assert_eq!(c.status[1].phase, "A");
        assert_eq!(c.line_frequency_hz, 50.0);
        assert_eq!(
            c.sample_rates,
            [SampleRate {
                rate_hz: 4800.0,
                end_sample: 9600
            }]
        );
        assert_eq!(c.total_samples(), 9600);
        assert_eq!(c.uniform_rate_hz(), Some(4800.0));
        assert!((c.trigger_s() - 0.876544).abs() < 1e-12);
        assert_eq!(c.format, DataFormat::Binary);
        assert_eq!(c.time_multiplier, 1.0);
        let info = c.time_info.clone().unwrap();
        assert_eq!(
            (
                &*info.time_code,
                &*info.local_code,
                &*info.tmq_code,
                info.leap_second
            ),
            ("+5h30", "x", "A", 3)
        );
        // Written back byte for byte.
        assert_eq!(write_cfg(&c).unwrap(), CFG_2013);
    }

    #[test]
    fn reads_1991_and_1999_layouts() {
        let c91 = "S,D\n2,1A,1D\n1,IA,A,,A,0.1,0,0,-999,999\n1,TRIP,1\n60\n0\n0,3\n07/13/91,10:20:30.5\n07/13/91,10:20:30.5\nBINARY\n";
        let c = parse_cfg("r.cfg", c91.as_bytes()).unwrap();
        assert_eq!(c.revision, Revision::R1991);
        assert_eq!(
            (c.analog[0].primary, c.analog[0].scaling),
            (1.0, Scaling::Primary)
        );
        assert!(c.status[0].normal);
        assert!(c.timestamps_critical());
        assert_eq!(
            c.sample_rates,
            [SampleRate {
                rate_hz: 0.0,
                end_sample: 3
            }]
        );
        assert_eq!((c.start.month, c.start.day, c.start.year), (7, 13, 91));
        assert_eq!(c.time_multiplier, 1.0);
        assert_eq!(c.time_info, None);
        let w = write_cfg(&c).unwrap();
        assert_eq!(
            w,
            c91.replace('\n', "\r\n").replace("30.5\r", "30.500000\r")
        );
        let c99 = "S,D,1999\r\n1,1A,0D\r\n1,IA,A,,A,0.1,,,-999,999,600,5,S\r\n60\r\n1\r\n1000,3\r\n13/07/1999,10:20:30.5\r\n13/07/1999,10:20:30.5\r\nascii\r\n1000\r\n\x1a";
        let c = parse_cfg("r.cfg", c99.as_bytes()).unwrap();
        assert_eq!(c.revision, Revision::R1999);
        assert_eq!((c.analog[0].b, c.analog[0].skew_us), (0.0, 0.0));
        assert_eq!(c.time_multiplier, 1000.0);
        assert_eq!(c.format, DataFormat::Ascii);
    }

    fn err(text: &str) -> ComtradeError {
        parse_cfg("bad.cfg", text.as_bytes()).unwrap_err()
    }

    #[test]
    fn errors_name_line_and_field() {
        let base = CFG_2013.replace("\r\n", "\n");
        let lines: Vec<&str> = base.lines().collect();
        let with = |i: usize, new: &str| {
            let mut l = lines.clone();
            l[i] = new;
            l.join("\n")
        };
        let cases: Vec<(String, usize, &str)> = vec![
            (with(0, "ONLY"), 1, "rec_dev_id"),
            (with(0, "S,D,2020"), 1, "rev_year"),
            (with(1, "5,2A,2D"), 2, "TT"),
            (with(1, "4,2,2D"), 2, "##A"),
            (with(1, "4,2A"), 2, "##D"),
            (
                with(2, "1,VA,A,LINE 1,kV,x,-1.25,12.5,-32767,32767,4000,1,P"),
                3,
                "a (analog channel 1)",
            ),
            (
                with(2, "1,VA,A,LINE 1,kV,inf,-1.25,12.5,-32767,32767,4000,1,P"),
                3,
                "a (analog channel 1)",
            ),
            (
                with(2, "1,VA,A,LINE 1,kV,1,0,0,-1,1,4000,1,Q"),
                3,
                "PS (analog channel 1)",
            ),
            (
                with(2, "1,VA,A,LINE 1,kV,1,0,0,-1,1,4000"),
                3,
                "secondary (analog channel 1)",
            ),
            (with(2, "1,VA,A"), 3, "ccbm (analog channel 1)"),
            (
                with(3, "2,IA,A,LINE 1,A,2,0,0,-100,100,0,1,S"),
                4,
                "primary (analog channel 2)",
            ),
            (with(4, "1,TRIP,,LINE 1,2"), 5, "y (status channel 1)"),
            (with(4, "1,TRIP,,0"), 5, "y (status channel 1)"),
            (with(4, "x,TRIP,,,0"), 5, "Dn (status channel 1)"),
            (with(6, "-50"), 7, "lf"),
            (with(7, "one"), 8, "nrates"),
            (with(8, "4800"), 9, "endsamp"),
            (with(8, "-1,5"), 9, "samp"),
            (with(8, "4800,99999999999999999999"), 9, "endsamp"),
            (with(9, "13/07/2024"), 10, "start time"),
            (with(10, "13/07/2024,25:00:00"), 11, "trigger time"),
            (with(11, "BINARY64"), 12, "ft"),
            (with(12, "0"), 13, "timemult"),
            (with(13, "+5h3,x"), 14, "time_code"),
            (with(13, "0,y"), 14, "local_code"),
            (with(14, "G,0"), 15, "tmq_code"),
            (with(14, "0,4"), 15, "leapsec"),
        ];
        for (text, line, field) in cases {
            let e = err(&text);
            assert_eq!((e.line(), &*e.field), (Some(line), field), "{e}");
            assert!(
                e.to_string()
                    .starts_with(&format!("bad.cfg:{line}: field `{field}`")),
                "{e}"
            );
        }
        // Two rates where the second goes back.
        let e = err(&with(7, "2").replace("4800,9600", "4800,9600\n1200,100"));
        assert_eq!((e.line(), &*e.field), (Some(10), "endsamp"));
        // Truncated: the missing line is named.
        let e = err(&lines[..6].join("\n"));
        assert_eq!((e.line(), &*e.field), (Some(7), "lf"));
        let e = err("");
        assert_eq!((e.line(), &*e.field), (Some(1), "station_name"));
        let e = err("S,D,2013\n1000000000,1000000000A,0D\n");
        assert_eq!((e.line(), &*e.field), (Some(3), "An (analog channel 1)"));
    }

    #[test]
    fn optional_2013_lines_and_tolerated_blanks() {
        let base = CFG_2013.replace("\r\n", "\n");
        let short: Vec<&str> = base.lines().take(13).collect();
        let c = parse_cfg("r.cfg", short.join("\n").as_bytes()).unwrap();
        assert_eq!(c.time_info, None);
        let shorter: Vec<&str> = base.lines().take(12).collect();
        let c = parse_cfg(
            "r.cfg",
            format!("\u{feff}{}\n\n", shorter.join("\n")).as_bytes(),
        )
        .unwrap();
        assert_eq!(c.time_multiplier, 1.0);
    }

    #[test]
    fn writer_refuses_what_the_standard_forbids() {
        let c = parse_cfg("r.cfg", CFG_2013.as_bytes()).unwrap();
        let mut x = c.clone();
        x.revision = Revision::R1999;
        x.format = DataFormat::Float32;
        assert_eq!(write_cfg(&x).unwrap_err().field, "ft");
        let mut x = c.clone();
        x.analog[1].id = "I,A".into();
        assert_eq!(write_cfg(&x).unwrap_err().field, "ch_id (analog channel 2)");
        let mut x = c.clone();
        x.station_name = "s".repeat(65);
        assert_eq!(write_cfg(&x).unwrap_err().field, "station_name");
        let mut x = c.clone();
        x.analog[0].a = f64::NAN;
        assert_eq!(write_cfg(&x).unwrap_err().field, "a (analog channel 1)");
        let mut x = c.clone();
        x.time_multiplier = 0.0;
        assert_eq!(write_cfg(&x).unwrap_err().field, "timemult");
        let mut x = c;
        x.sample_rates.clear();
        assert_eq!(write_cfg(&x).unwrap_err().field, "nrates");
    }

    #[test]
    fn real_text_is_shortest_and_bounded() {
        assert_eq!(fmt_real(0.1), "0.1");
        assert_eq!(fmt_real(-32767.0), "-32767");
        assert_eq!(fmt_real(1.5e-20), "1.5e-20");
        assert_eq!(fmt_real(2000.0), "2000");
        assert_eq!(fmt_real(0.00015211327587300684), "1.5211327587300684e-4");
        assert_eq!(fmt_real(1.5e-40), "1.5e-40");
        assert_eq!(fmt_real(1e300).parse::<f64>().unwrap(), 1e300);
        assert!(fmt_real(1e300).len() <= 32);
        let r = fmt_range(326598.12345678, DataFormat::Float32);
        assert_eq!(r.parse::<f32>().unwrap(), 326598.12345678f64 as f32);
        assert_eq!(r.len(), 9, "{r}: shortest f32 text, not the f64 expansion");
        assert!(valid_time_code("0") && valid_time_code("-4") && valid_time_code("+10h30"));
        assert!(!valid_time_code("") && !valid_time_code("+123") && !valid_time_code("1h5"));
        assert_eq!(parse_real(" 1e3 "), Some(1000.0));
        assert_eq!(parse_real("nan"), None);
        assert_eq!(parse_real("1e999"), None);
    }
}
