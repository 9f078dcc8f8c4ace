//! The data file: one record per sample, `n, timestamp, A1 … Ak, D1 … Dm`.
//!
//! * ASCII: comma-separated text, one record per line; status values `0`/`1`. A blank value
//!   is missing; so is `99999` from revision 1999 on. A blank time stamp is missing.
//! * BINARY / BINARY32 / FLOAT32: little-endian `u32` sample number, `u32` time stamp
//!   (`0xFFFFFFFF` missing), analog values as `i16` / `i32` / `f32` (missing: `0x8000` from
//!   1999 on, `0x80000000`, NaN), then ⌈m/16⌉ `u16` status words, channel 1 in bit 0 of
//!   the first word, channel 17 in bit 0 of the second, unused bits 0.
//!
//! The reader checks that the file holds exactly the `endsamp` records the configuration
//! declares, and allocates only what the file's size can hold.

use std::fmt::Write as _;

use super::cfg::parse_real;
use super::error::{quote, ComtradeError, Location, Result};
use super::warning::{Deviation, Lenience, ParseOptions, Parsed, Warning};
use super::{Config, Data, DataFormat, ReadOptions, Revision};

/// Largest time stamp the writer uses (`0xFFFFFFFF` marks a missing one).
const MAX_TIMESTAMP: f64 = 4_294_967_294.0;
const MISSING_TIMESTAMP: u32 = u32::MAX;

/// Scaling of one analog channel: the value is `a·x + b` for a raw data value `x` in
/// `[min, max]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scale {
    pub a: f64,
    pub b: f64,
    pub min: f64,
    pub max: f64,
}

impl Scale {
    /// The scaling that spreads the finite `values` over the format's whole raw range
    /// (±[`DataFormat::raw_max`]): `b` the midpoint of the values' range, `a` half the range
    /// divided by the raw maximum, so the smallest value is stored as `−raw_max` and the
    /// largest as `+raw_max`; `min` and `max` are the raw values actually used. A constant
    /// channel gets `a = 1`, `b` = the constant. FLOAT32 stores the values themselves:
    /// `a = 1`, `b = 0`, `min`/`max` the smallest and largest value.
    pub fn fit(values: &[f64], format: DataFormat) -> Scale {
        let (lo, hi) = values
            .iter()
            .filter(|x| x.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
                (lo.min(x), hi.max(x))
            });
        let (lo, hi) = if lo <= hi { (lo, hi) } else { (0.0, 0.0) };
        if format == DataFormat::Float32 {
            return Scale {
                a: 1.0,
                b: 0.0,
                min: lo as f32 as f64,
                max: hi as f32 as f64,
            };
        }
        let m = format.raw_max();
        let b = 0.5 * lo + 0.5 * hi;
        let half = 0.5 * hi - 0.5 * lo;
        let a = half / m;
        let a = if a > 0.0 && a.is_normal() { a } else { 1.0 };
        let raw = |x: f64| ((x - b) / a).round().clamp(-m, m);
        Scale {
            a,
            b,
            min: raw(lo),
            max: raw(hi),
        }
    }
}

/// Time stamps for `n` samples at `rate_hz` in units of `time_base_s` (1e-6 or 1e-9), and
/// the smallest whole `timemult` ≥ 1 that keeps the last one within 32 bits:
/// `timestamp_k = round(k / (rate · time_base · timemult))`.
pub fn uniform_timestamps(n: usize, rate_hz: f64, time_base_s: f64) -> (Vec<f64>, f64) {
    let step = 1.0 / (rate_hz * time_base_s);
    if !(step.is_finite() && step > 0.0) {
        return (vec![f64::NAN; n], 1.0);
    }
    let last = n.saturating_sub(1) as f64 * step;
    let mult = (last / MAX_TIMESTAMP).ceil().max(1.0);
    let per = step / mult;
    ((0..n).map(|k| (k as f64 * per).round()).collect(), mult)
}

/// Parse a data file against its configuration, strictly (see [`read_dat`]). `file` names
/// it in errors.
pub fn parse_dat(cfg: &Config, file: &str, bytes: &[u8], opts: &ReadOptions) -> Result<Data> {
    parse_dat_at(cfg, file, bytes, opts, 1, 0, &mut Lenience::new(true))
}

/// Read a data file against its configuration, leniently unless `parse.strict`: another
/// record count than `endsamp`, DOS end-of-file padding, an incomplete last binary record,
/// unusable time stamps when sampling rates time the samples, ASCII values that are not
/// numbers (missing) or status values that are not 0/1 (0), and extra fields are read with
/// a [`Warning`] each.
pub fn read_dat(
    cfg: &Config,
    file: &str,
    bytes: &[u8],
    opts: &ReadOptions,
    parse: &ParseOptions,
) -> Result<Parsed<Data>> {
    let mut len = Lenience::new(parse.strict);
    let value = parse_dat_at(cfg, file, bytes, opts, 1, 0, &mut len)?;
    Ok(Parsed {
        value,
        warnings: len.warnings,
    })
}

/// As [`parse_dat`] for data starting at line `first_line` / byte `byte0` of `file`.
pub(crate) fn parse_dat_at(
    cfg: &Config,
    file: &str,
    bytes: &[u8],
    opts: &ReadOptions,
    first_line: usize,
    byte0: u64,
    len: &mut Lenience,
) -> Result<Data> {
    let mut selected = vec![opts.analog.is_none(); cfg.analog.len()];
    if let Some(list) = &opts.analog {
        for &i in list {
            if let Some(s) = selected.get_mut(i) {
                *s = true;
            }
        }
    }
    match cfg.format {
        DataFormat::Ascii => parse_ascii(cfg, file, bytes, &selected, opts.status, first_line, len),
        _ => parse_binary(cfg, file, bytes, &selected, opts.status, byte0, len),
    }
}

fn slice4(r: &[u8], at: usize) -> [u8; 4] {
    r.get(at..at + 4)
        .and_then(|s| s.try_into().ok())
        .unwrap_or([0; 4])
}

fn slice2(r: &[u8], at: usize) -> [u8; 2] {
    r.get(at..at + 2)
        .and_then(|s| s.try_into().ok())
        .unwrap_or([0; 2])
}

fn parse_binary(
    cfg: &Config,
    file: &str,
    bytes: &[u8],
    selected: &[bool],
    want_status: bool,
    byte0: u64,
    len: &mut Lenience,
) -> Result<Data> {
    let rec = cfg.record_bytes();
    let total = usize::try_from(cfg.total_samples()).unwrap_or(usize::MAX);
    let mut bytes = bytes;
    // DOS end-of-file bytes (0x1A) after the records: a remainder of them, or whole
    // "records" of them beyond the declared count.
    let subs = bytes.iter().rev().take_while(|&&b| b == 0x1A).count();
    let rem = bytes.len() % rec;
    let cut = if rem > 0 && subs >= rem {
        rem + (subs - rem) / rec * rec
    } else if rem == 0 && subs >= rec && bytes.len() / rec > total {
        (subs / rec).min(bytes.len() / rec - total) * rec
    } else {
        0
    };
    if cut > 0 && !len.strict {
        len.warnings.push(Warning::new(
            file,
            Location::File,
            "record",
            Deviation::DosEof { bytes: cut },
        ));
        bytes = &bytes[..bytes.len() - cut];
    }
    let whole = bytes.len() / rec;
    if !bytes.len().is_multiple_of(rec) {
        let refusal = ComtradeError::new(
            file,
            Location::Record {
                record: whole as u64 + 1,
                byte: byte0 + (whole * rec) as u64,
            },
            "record",
            format!(
                "the data ends inside record {}: {} bytes is not a whole number of {rec}-byte {} records",
                whole + 1,
                bytes.len(),
                cfg.format.name()
            ),
        );
        let rem = bytes.len() % rec;
        len.tolerate(
            refusal,
            Deviation::PartialRecord {
                bytes: rem,
                record_bytes: rec,
            },
        )?;
        bytes = &bytes[..bytes.len() - rem];
    }
    if whole as u64 != cfg.total_samples() {
        len.tolerate(
            ComtradeError::new(
                file,
                Location::File,
                "endsamp",
                format!(
                    "the data holds {whole} records of {rec} bytes, the configuration declares {} samples",
                    cfg.total_samples()
                ),
            ),
            Deviation::SampleCount {
                declared: cfg.total_samples(),
                found: whole as u64,
            },
        )?;
    }
    let n = whole;
    let na = cfg.analog.len();
    let mut data = Data {
        timestamps: Vec::with_capacity(n),
        analog: selected
            .iter()
            .map(|&s| Vec::with_capacity(if s { n } else { 0 }))
            .collect(),
        status: (0..cfg.status.len())
            .map(|_| Vec::with_capacity(if want_status { n } else { 0 }))
            .collect(),
    };
    let scale: Vec<(f64, f64)> = cfg.analog.iter().map(|c| (c.a, c.b)).collect();
    let marks_missing = cfg.revision >= Revision::R1999;
    let width = cfg.format.analog_bytes();
    let status_at = 8 + na * width;
    for r in bytes.chunks_exact(rec) {
        let ts = u32::from_le_bytes(slice4(r, 4));
        data.timestamps.push(if ts == MISSING_TIMESTAMP {
            f64::NAN
        } else {
            f64::from(ts)
        });
        for (c, ((col, &sel), &(a, b))) in
            data.analog.iter_mut().zip(selected).zip(&scale).enumerate()
        {
            if !sel {
                continue;
            }
            let at = 8 + c * width;
            let x = match cfg.format {
                DataFormat::Binary => {
                    let v = i16::from_le_bytes(slice2(r, at));
                    if marks_missing && v == i16::MIN {
                        f64::NAN
                    } else {
                        f64::from(v)
                    }
                }
                DataFormat::Binary32 => {
                    let v = i32::from_le_bytes(slice4(r, at));
                    if v == i32::MIN {
                        f64::NAN
                    } else {
                        f64::from(v)
                    }
                }
                _ => {
                    let v = f32::from_le_bytes(slice4(r, at));
                    // The most negative single (0xFF7FFFFF) marks a missing value too.
                    if v == -f32::MAX {
                        f64::NAN
                    } else {
                        f64::from(v)
                    }
                }
            };
            col.push(a * x + b);
        }
        if want_status {
            for (d, col) in data.status.iter_mut().enumerate() {
                let word = u16::from_le_bytes(slice2(r, status_at + 2 * (d / 16)));
                col.push((word >> (d % 16)) & 1 == 1);
            }
        }
    }
    Ok(data)
}

fn trim(f: &[u8]) -> &[u8] {
    let start = f
        .iter()
        .position(|b| !b.is_ascii_whitespace())
        .unwrap_or(f.len());
    let end = f
        .iter()
        .rposition(|b| !b.is_ascii_whitespace())
        .map_or(start, |e| e + 1);
    f.get(start..end).unwrap_or(&[])
}

/// An integer (fast path) or a real number; `None` if the text is neither.
#[inline]
fn parse_num(f: &[u8]) -> Option<f64> {
    let (neg, digits) = match f.first() {
        Some(b'-') => (true, f.get(1..).unwrap_or(&[])),
        Some(b'+') => (false, f.get(1..).unwrap_or(&[])),
        _ => (false, f),
    };
    if !digits.is_empty() && digits.len() <= 15 {
        // One pass: accumulate while the bytes are digits.
        let mut v = 0i64;
        let mut all_digits = true;
        for &d in digits {
            let x = d.wrapping_sub(b'0');
            if x > 9 {
                all_digits = false;
                break;
            }
            v = v * 10 + i64::from(x);
        }
        if all_digits {
            let v = v as f64;
            return Some(if neg { -v } else { v });
        }
    }
    std::str::from_utf8(f).ok().and_then(parse_real)
}

fn parse_ascii(
    cfg: &Config,
    file: &str,
    bytes: &[u8],
    selected: &[bool],
    want_status: bool,
    first_line: usize,
    len: &mut Lenience,
) -> Result<Data> {
    let strict = len.strict;
    let mut bytes = bytes;
    if !strict {
        // DOS end-of-file bytes, on a line of their own or after the last value.
        let tail = bytes
            .iter()
            .rev()
            .take_while(|&&b| b == 0x1A || b.is_ascii_whitespace())
            .count();
        let subs = bytes[bytes.len() - tail..]
            .iter()
            .filter(|&&b| b == 0x1A)
            .count();
        if subs > 0 {
            len.warnings.push(Warning::new(
                file,
                Location::File,
                "record",
                Deviation::DosEof { bytes: subs },
            ));
            bytes = &bytes[..bytes.len() - tail];
        }
    }
    let critical = cfg.timestamps_critical();
    // Deviations counted over the whole file, each reported once: (count, first text, line).
    let mut bad_ts: (u64, String, usize) = (0, String::new(), 0);
    let mut bad_status: (u64, String, usize) = (0, String::new(), 0);
    let mut bad_analog: (u64, String, usize, usize) = (0, String::new(), 0, 0);
    let mut extra: (u64, usize) = (0, 0);
    let na = cfg.analog.len();
    let nd = cfg.status.len();
    let nfields = 2 + na + nd;
    let total = cfg.total_samples();
    // Every record needs at least one byte per field (its separator or line end).
    let cap = usize::try_from(total)
        .unwrap_or(usize::MAX)
        .min(bytes.len() / nfields + 1);
    let mut data = Data {
        timestamps: Vec::with_capacity(cap),
        analog: selected
            .iter()
            .map(|&s| Vec::with_capacity(if s { cap } else { 0 }))
            .collect(),
        status: (0..nd)
            .map(|_| Vec::with_capacity(if want_status { cap } else { 0 }))
            .collect(),
    };
    let scale: Vec<(f64, f64)> = cfg.analog.iter().map(|c| (c.a, c.b)).collect();
    let missing_99999 = cfg.revision >= Revision::R1999;
    let mut records: u64 = 0;
    for (i, raw_line) in bytes.split(|&b| b == b'\n').enumerate() {
        let line_no = first_line + i;
        let line = trim(raw_line);
        if line.iter().all(|&b| b == 0x1A || b.is_ascii_whitespace()) {
            continue;
        }
        records += 1;
        let err =
            |field: String, m: String| ComtradeError::new(file, Location::Line(line_no), field, m);
        if records > total && strict {
            return Err(err(
                "endsamp".into(),
                format!(
                    "record {records} is beyond the {total} samples the configuration declares"
                ),
            ));
        }
        let mut it = line.split(|&b| b == b',').map(trim);
        let mut next = |what: &dyn Fn() -> String| {
            it.next().ok_or_else(|| {
                err(
                    what(),
                    format!("missing: a record has {nfields} fields (n, timestamp, {na} analog, {nd} status)"),
                )
            })
        };
        let n_field = next(&|| "sample number".into())?;
        if n_field.is_empty() || !n_field.iter().all(u8::is_ascii_digit) {
            return Err(err(
                "sample number".into(),
                format!(
                    "expected a non-negative integer, found {}",
                    quote(&String::from_utf8_lossy(n_field))
                ),
            ));
        }
        let ts_field = next(&|| "timestamp".into())?;
        let ts = if ts_field.is_empty() {
            f64::NAN
        } else {
            match parse_num(ts_field) {
                Some(t) if t >= 0.0 => t,
                _ if !strict && !critical => {
                    if bad_ts.0 == 0 {
                        bad_ts = (0, String::from_utf8_lossy(ts_field).into_owned(), line_no);
                    }
                    bad_ts.0 += 1;
                    f64::NAN
                }
                _ => {
                    return Err(err(
                        "timestamp".into(),
                        format!(
                            "expected a non-negative number, found {}",
                            quote(&String::from_utf8_lossy(ts_field))
                        ),
                    ))
                }
            }
        };
        data.timestamps.push(ts);
        for c in 0..na {
            let f = next(&|| format!("analog channel {}", c + 1))?;
            if !selected.get(c).copied().unwrap_or(false) {
                continue;
            }
            let x = if f.is_empty() || (missing_99999 && f == b"99999") {
                f64::NAN
            } else {
                match parse_num(f) {
                    Some(x) => x,
                    None if !strict => {
                        if bad_analog.0 == 0 {
                            bad_analog =
                                (0, String::from_utf8_lossy(f).into_owned(), line_no, c + 1);
                        }
                        bad_analog.0 += 1;
                        f64::NAN
                    }
                    None => {
                        return Err(err(
                            format!("analog channel {}", c + 1),
                            format!(
                                "expected a number, found {}",
                                quote(&String::from_utf8_lossy(f))
                            ),
                        ))
                    }
                }
            };
            let (a, b) = scale.get(c).copied().unwrap_or((1.0, 0.0));
            if let Some(col) = data.analog.get_mut(c) {
                col.push(a * x + b);
            }
        }
        for d in 0..nd {
            let f = next(&|| format!("status channel {}", d + 1))?;
            let v = match f {
                b"0" => false,
                b"1" => true,
                other if !strict => {
                    if bad_status.0 == 0 {
                        bad_status = (0, String::from_utf8_lossy(other).into_owned(), line_no);
                    }
                    bad_status.0 += 1;
                    false
                }
                other => {
                    return Err(err(
                        format!("status channel {}", d + 1),
                        format!(
                            "expected 0 or 1, found {}",
                            quote(&String::from_utf8_lossy(other))
                        ),
                    ))
                }
            };
            if want_status {
                if let Some(col) = data.status.get_mut(d) {
                    col.push(v);
                }
            }
        }
        if it.next().is_some() {
            if strict {
                return Err(err(
                    "record".into(),
                    format!("more than {nfields} fields (n, timestamp, {na} analog, {nd} status)"),
                ));
            }
            if extra.0 == 0 {
                extra.1 = line_no;
            }
            extra.0 += 1;
        }
    }
    let at = |line: usize| Location::Line(line);
    if bad_ts.0 > 0 {
        len.warnings.push(Warning::new(
            file,
            at(bad_ts.2),
            "timestamp",
            Deviation::UnusedTimestamps {
                count: bad_ts.0,
                first: bad_ts.1,
            },
        ));
    }
    if bad_analog.0 > 0 {
        len.warnings.push(Warning::new(
            file,
            at(bad_analog.2),
            format!("analog channel {}", bad_analog.3),
            Deviation::AnalogValue {
                count: bad_analog.0,
                first: bad_analog.1,
            },
        ));
    }
    if bad_status.0 > 0 {
        len.warnings.push(Warning::new(
            file,
            at(bad_status.2),
            "status channel",
            Deviation::StatusValue {
                count: bad_status.0,
                first: bad_status.1,
            },
        ));
    }
    if extra.0 > 0 {
        len.warnings.push(Warning::new(
            file,
            at(extra.1),
            "record",
            Deviation::ExtraFields { count: extra.0 },
        ));
    }
    if records != total {
        len.tolerate(
            ComtradeError::new(
                file,
                Location::File,
                "endsamp",
                format!(
                    "the data holds {records} records, the configuration declares {total} samples"
                ),
            ),
            Deviation::SampleCount {
                declared: total,
                found: records,
            },
        )?;
    }
    Ok(data)
}

fn write_err(record: Option<usize>, field: impl Into<String>, m: String) -> ComtradeError {
    let location = match record {
        Some(k) => Location::Record {
            record: k as u64 + 1,
            byte: 0,
        },
        None => Location::File,
    };
    ComtradeError::new("(writing .dat)", location, field, m)
}

/// The data file for `cfg` (its format and revision) holding `data`.
///
/// Analog values are stored as `round((x − b)/a)` (integers; FLOAT32: `(x − b)/a` as f32);
/// NaN is written as the format's missing-value code. Errors if the lengths disagree with
/// the configuration, a value does not fit the channel's scaling, a time stamp is not a
/// whole number in `[0, 0xFFFFFFFE]`, or a missing value cannot be coded (1991 BINARY).
pub fn write_dat(cfg: &Config, data: &Data) -> Result<Vec<u8>> {
    let n = data.len();
    if n as u64 != cfg.total_samples() {
        return Err(write_err(
            None,
            "endsamp",
            format!(
                "{n} samples, the configuration declares {}",
                cfg.total_samples()
            ),
        ));
    }
    if n > MAX_TIMESTAMP as usize {
        return Err(write_err(
            None,
            "sample number",
            format!("{n} samples exceed 32 bits"),
        ));
    }
    if data.analog.len() != cfg.analog.len() || data.status.len() != cfg.status.len() {
        return Err(write_err(
            None,
            "TT",
            format!(
                "{} analog and {} status columns for {} and {} channels",
                data.analog.len(),
                data.status.len(),
                cfg.analog.len(),
                cfg.status.len()
            ),
        ));
    }
    for (c, col) in data.analog.iter().enumerate() {
        if col.len() != n {
            return Err(write_err(
                None,
                format!("analog channel {}", c + 1),
                format!("{} values for {n} samples", col.len()),
            ));
        }
    }
    for (d, col) in data.status.iter().enumerate() {
        if col.len() != n {
            return Err(write_err(
                None,
                format!("status channel {}", d + 1),
                format!("{} values for {n} samples", col.len()),
            ));
        }
    }
    let timestamp = |k: usize| -> Result<Option<u32>> {
        let t = data.timestamps.get(k).copied().unwrap_or(f64::NAN);
        if t.is_nan() {
            return Ok(None);
        }
        if t.fract() != 0.0 || !(0.0..=MAX_TIMESTAMP).contains(&t) {
            return Err(write_err(
                Some(k),
                "timestamp",
                format!("{t} is not a whole number in [0, {MAX_TIMESTAMP}]"),
            ));
        }
        Ok(Some(t as u32))
    };
    let m = cfg.format.raw_max();
    let raw = |c: usize, k: usize| -> Result<Option<f64>> {
        let ch = cfg.analog.get(c);
        let (a, b) = ch.map_or((1.0, 0.0), |ch| (ch.a, ch.b));
        let x = data
            .analog
            .get(c)
            .and_then(|col| col.get(k))
            .copied()
            .unwrap_or(f64::NAN);
        if x.is_nan() {
            return Ok(None);
        }
        let r = (x - b) / a;
        let r = if cfg.format == DataFormat::Float32 {
            r
        } else {
            r.round()
        };
        if !(r.is_finite() && r.abs() <= m) {
            return Err(write_err(
                Some(k),
                format!("analog channel {}", c + 1),
                format!(
                    "{x} is outside what a = {a}, b = {b} can store in {}",
                    cfg.format.name()
                ),
            ));
        }
        Ok(Some(r))
    };
    let na = cfg.analog.len();
    let nd = cfg.status.len();
    let out: Vec<u8> = match cfg.format {
        DataFormat::Ascii => {
            let mut s = String::with_capacity(n.saturating_mul(12 + 8 * na + 2 * nd));
            for k in 0..n {
                let _ = write!(s, "{}", k + 1);
                s.push(',');
                if let Some(t) = timestamp(k)? {
                    let _ = write!(s, "{t}");
                }
                for c in 0..na {
                    s.push(',');
                    match raw(c, k)? {
                        Some(r) => {
                            let _ = write!(s, "{}", r as i64);
                        }
                        None if cfg.revision >= Revision::R1999 => s.push_str("99999"),
                        None => {}
                    }
                }
                for col in &data.status {
                    s.push(',');
                    s.push(if col.get(k).copied().unwrap_or(false) {
                        '1'
                    } else {
                        '0'
                    });
                }
                s.push_str("\r\n");
            }
            s.into_bytes()
        }
        format => {
            let rec = cfg.record_bytes();
            let mut bin = Vec::with_capacity(n.saturating_mul(rec));
            let words = cfg.status_words();
            for k in 0..n {
                bin.extend_from_slice(&(k as u32 + 1).to_le_bytes());
                bin.extend_from_slice(&timestamp(k)?.unwrap_or(MISSING_TIMESTAMP).to_le_bytes());
                for c in 0..na {
                    let r = raw(c, k)?;
                    match format {
                        DataFormat::Binary => {
                            let v = match r {
                                Some(r) => r as i16,
                                None if cfg.revision >= Revision::R1999 => i16::MIN,
                                None => {
                                    return Err(write_err(
                                        Some(k),
                                        format!("analog channel {}", c + 1),
                                        "revision 1991 BINARY has no code for a missing value"
                                            .into(),
                                    ))
                                }
                            };
                            bin.extend_from_slice(&v.to_le_bytes());
                        }
                        DataFormat::Binary32 => {
                            let v = r.map_or(i32::MIN, |r| r as i32);
                            bin.extend_from_slice(&v.to_le_bytes());
                        }
                        _ => {
                            let v = r.map_or(f32::NAN, |r| r as f32);
                            bin.extend_from_slice(&v.to_le_bytes());
                        }
                    }
                }
                for w in 0..words {
                    let mut word = 0u16;
                    for bit in 0..16 {
                        let on = data
                            .status
                            .get(16 * w + bit)
                            .and_then(|col| col.get(k))
                            .copied()
                            .unwrap_or(false);
                        word |= u16::from(on) << bit;
                    }
                    bin.extend_from_slice(&word.to_le_bytes());
                }
            }
            debug_assert_eq!(bin.len(), n * rec);
            bin
        }
    };
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{parse_cfg, AnalogChannel, SampleRate, StatusChannel, Timestamp};

    fn cfg(
        format: DataFormat,
        rev: Revision,
        n: u64,
        analog: Vec<(f64, f64)>,
        status: usize,
    ) -> Config {
        Config {
            station_name: "S".into(),
            rec_dev_id: "D".into(),
            revision: rev,
            analog: analog
                .into_iter()
                .enumerate()
                .map(|(i, (a, b))| AnalogChannel {
                    a,
                    b,
                    ..AnalogChannel::primary_values(i as u32 + 1, &format!("A{}", i + 1), "", "V")
                })
                .collect(),
            status: (0..status)
                .map(|i| StatusChannel {
                    index: i as u32 + 1,
                    id: format!("D{}", i + 1),
                    phase: String::new(),
                    ccbm: String::new(),
                    normal: false,
                })
                .collect(),
            line_frequency_hz: 50.0,
            sample_rates: vec![SampleRate {
                rate_hz: 1000.0,
                end_sample: n,
            }],
            start: Timestamp::default(),
            trigger: Timestamp::default(),
            format,
            time_multiplier: 1.0,
            time_info: None,
        }
    }

    /// Hand-computed scaling: values −2 … 6 in BINARY: b = 2 (the midpoint), a = 4/32767;
    /// −2 ↦ −32767, 6 ↦ 32767, 0 ↦ round(−2·32767/4) = round(−16383.5) = −16384, which
    /// reads back as −16384·4/32767 + 2 = −0.0000610370…
    #[test]
    fn scale_fit_by_hand() {
        let s = Scale::fit(&[-2.0, 0.0, 6.0, f64::NAN], DataFormat::Binary);
        assert_eq!(s.b, 2.0);
        assert_eq!(s.a, 4.0 / 32767.0);
        assert_eq!((s.min, s.max), (-32767.0, 32767.0));
        let c = cfg(DataFormat::Binary, Revision::R2013, 3, vec![(s.a, s.b)], 0);
        let d = Data {
            timestamps: vec![0.0, 1000.0, 2000.0],
            analog: vec![vec![-2.0, 0.0, 6.0]],
            status: vec![],
        };
        let bytes = write_dat(&c, &d).unwrap();
        // Record 2: n = 2, ts = 1000, raw = −16384 = 0xC000.
        assert_eq!(&bytes[10..20], &[2, 0, 0, 0, 0xE8, 0x03, 0, 0, 0x00, 0xC0]);
        let back = parse_dat(&c, "x.dat", &bytes, &ReadOptions::default()).unwrap();
        assert_eq!(back.analog[0][1], -16384.0 * 4.0 / 32767.0 + 2.0);
        assert!((back.analog[0][1] + 0.0000610370).abs() < 1e-10);
        assert_eq!(back.analog[0][0], -2.0);
        assert!((back.analog[0][2] - 6.0).abs() < 1e-12);
        // Constant and empty channels; FLOAT32 keeps values.
        assert_eq!(
            Scale::fit(&[5.0, 5.0], DataFormat::Binary32),
            Scale {
                a: 1.0,
                b: 5.0,
                min: 0.0,
                max: 0.0
            }
        );
        assert_eq!(
            Scale::fit(&[], DataFormat::Ascii),
            Scale {
                a: 1.0,
                b: 0.0,
                min: 0.0,
                max: 0.0
            }
        );
        assert_eq!(
            Scale::fit(&[-1.5, 0.1], DataFormat::Float32),
            Scale {
                a: 1.0,
                b: 0.0,
                min: -1.5,
                max: 0.1f32 as f64
            }
        );
        let s = Scale::fit(&[-1.0, 1.0], DataFormat::Ascii);
        assert_eq!(
            (s.a, s.b, s.min, s.max),
            (1.0 / 99998.0, 0.0, -99998.0, 99998.0)
        );
    }

    /// Status bits: channel 1 in bit 0 of word 1, channel 17 in bit 0 of word 2.
    #[test]
    fn status_bit_packing() {
        let c = cfg(
            DataFormat::Binary32,
            Revision::R2013,
            1,
            vec![(1.0, 0.0)],
            18,
        );
        let mut status = vec![vec![false]; 18];
        for d in [0usize, 2, 15, 16] {
            status[d] = vec![true];
        }
        let d = Data {
            timestamps: vec![7.0],
            analog: vec![vec![-3.0]],
            status,
        };
        let bytes = write_dat(&c, &d).unwrap();
        assert_eq!(bytes.len(), 4 + 4 + 4 + 2 + 2);
        assert_eq!(&bytes[0..8], &[1, 0, 0, 0, 7, 0, 0, 0]);
        assert_eq!(&bytes[8..12], &(-3i32).to_le_bytes());
        // Word 1: bits 0, 2, 15 = 0x8005; word 2: bit 0 (channel 17) = 0x0001.
        assert_eq!(&bytes[12..16], &[0x05, 0x80, 0x01, 0x00]);
        let back = parse_dat(&c, "x.dat", &bytes, &ReadOptions::default()).unwrap();
        assert_eq!(back.status, d.status);
        assert_eq!(back.timestamps, [7.0]);
        // ASCII writes the same bits as 0/1 columns.
        let mut ca = c.clone();
        ca.format = DataFormat::Ascii;
        let text = String::from_utf8(write_dat(&ca, &d).unwrap()).unwrap();
        assert_eq!(text, "1,7,-3,1,0,1,0,0,0,0,0,0,0,0,0,0,0,0,1,1,0\r\n");
    }

    #[test]
    fn float32_and_missing_values() {
        let c = cfg(DataFormat::Float32, Revision::R2013, 2, vec![(2.0, 1.0)], 0);
        let d = Data {
            timestamps: vec![0.0, f64::NAN],
            analog: vec![vec![4.0, f64::NAN]],
            status: vec![],
        };
        let bytes = write_dat(&c, &d).unwrap();
        // (4 − 1)/2 = 1.5 as f32; the missing time stamp is 0xFFFFFFFF.
        assert_eq!(&bytes[8..12], &1.5f32.to_le_bytes());
        assert_eq!(&bytes[16..20], &[0xFF; 4]);
        let back = parse_dat(&c, "x.dat", &bytes, &ReadOptions::default()).unwrap();
        assert_eq!(back.analog[0][0], 4.0);
        assert!(back.analog[0][1].is_nan() && back.timestamps[1].is_nan());
        for (format, code) in [
            (DataFormat::Binary, vec![0x00u8, 0x80]),
            (DataFormat::Binary32, vec![0, 0, 0, 0x80]),
        ] {
            let c = cfg(format, Revision::R2013, 2, vec![(1.0, 0.0)], 0);
            let bytes = write_dat(&c, &d).unwrap();
            let rec = c.record_bytes();
            assert_eq!(&bytes[rec + 8..], &code[..]);
            let back = parse_dat(&c, "x.dat", &bytes, &ReadOptions::default()).unwrap();
            assert!(back.analog[0][1].is_nan());
        }
        let c = cfg(DataFormat::Ascii, Revision::R1999, 2, vec![(1.0, 0.0)], 0);
        assert_eq!(write_dat(&c, &d).unwrap(), b"1,0,4\r\n2,,99999\r\n");
        let back = parse_dat(
            &c,
            "x.dat",
            b"1,0,4\r\n2,,99999\r\n",
            &ReadOptions::default(),
        )
        .unwrap();
        assert!(back.analog[0][1].is_nan() && back.timestamps[1].is_nan());
        let c = cfg(DataFormat::Ascii, Revision::R1991, 2, vec![(1.0, 0.0)], 0);
        assert_eq!(write_dat(&c, &d).unwrap(), b"1,0,4\r\n2,,\r\n");
        // 1991 BINARY has no missing code; a raw −32768 is a value there.
        let c = cfg(DataFormat::Binary, Revision::R1991, 2, vec![(1.0, 0.0)], 0);
        assert_eq!(write_dat(&c, &d).unwrap_err().field, "analog channel 1");
        let mut raw = vec![1, 0, 0, 0, 0, 0, 0, 0, 0x00, 0x80];
        raw.extend_from_slice(&[2, 0, 0, 0, 1, 0, 0, 0, 0xFF, 0xFF]);
        let back = parse_dat(&c, "x.dat", &raw, &ReadOptions::default()).unwrap();
        assert_eq!(back.analog[0], [-32768.0, -1.0]);
    }

    #[test]
    fn ascii_reals_blanks_and_selection() {
        let c = cfg(
            DataFormat::Ascii,
            Revision::R2013,
            3,
            vec![(0.5, 1.0), (1.0, 0.0)],
            1,
        );
        let text = b"1, 0 ,2,1.5e1,0\n\n2,100,-4,  -0.25 ,1\r\n3,200,0,0,0\r\n\x1a";
        let d = parse_dat(&c, "x.dat", text, &ReadOptions::default()).unwrap();
        assert_eq!(d.timestamps, [0.0, 100.0, 200.0]);
        assert_eq!(d.analog[0], [2.0, -1.0, 1.0]);
        assert_eq!(d.analog[1], [15.0, -0.25, 0.0]);
        assert_eq!(d.status[0], [false, true, false]);
        let only = ReadOptions {
            analog: Some(vec![1, 7]),
            status: false,
        };
        let d = parse_dat(&c, "x.dat", text, &only).unwrap();
        assert!(d.analog[0].is_empty() && d.status[0].is_empty());
        assert_eq!(d.analog[1].len(), 3);
    }

    #[test]
    fn dat_errors_name_line_record_and_field() {
        let c = cfg(DataFormat::Ascii, Revision::R2013, 2, vec![(1.0, 0.0)], 1);
        let e = |t: &[u8]| parse_dat(&c, "x.dat", t, &ReadOptions::default()).unwrap_err();
        let x = e(b"1,0,5,0\n2,1,x,0\n");
        assert_eq!((x.line(), &*x.field), (Some(2), "analog channel 1"));
        let x = e(b"1,0,5,0\n2,1,5,2\n");
        assert_eq!((x.line(), &*x.field), (Some(2), "status channel 1"));
        let x = e(b"1,0,5,0\n2,1,5\n");
        assert_eq!((x.line(), &*x.field), (Some(2), "status channel 1"));
        let x = e(b"1,0,5,0,1\n");
        assert_eq!((x.line(), &*x.field), (Some(1), "record"));
        let x = e(b"a,0,5,0\n");
        assert_eq!((x.line(), &*x.field), (Some(1), "sample number"));
        let x = e(b"1,-3,5,0\n");
        assert_eq!((x.line(), &*x.field), (Some(1), "timestamp"));
        let x = e(b"1,0,5,0\n");
        assert_eq!((x.location.clone(), &*x.field), (Location::File, "endsamp"));
        let x = e(b"1,0,5,0\n2,0,5,0\n3,0,5,0\n");
        assert_eq!((x.line(), &*x.field), (Some(3), "endsamp"));
        assert!(x.to_string().starts_with("x.dat:3: field `endsamp`"), "{x}");

        let c = cfg(DataFormat::Binary, Revision::R2013, 2, vec![(1.0, 0.0)], 1);
        let e = |t: &[u8]| parse_dat(&c, "x.dat", t, &ReadOptions::default()).unwrap_err();
        let x = e(&[0u8; 17]);
        assert_eq!(
            x.location,
            Location::Record {
                record: 2,
                byte: 12
            }
        );
        assert_eq!(x.field, "record");
        let x = e(&[0u8; 36]);
        assert_eq!((x.location.clone(), &*x.field), (Location::File, "endsamp"));
    }

    /// A header claiming 10¹⁸ samples over a tiny file: an error, not an allocation.
    #[test]
    fn huge_declared_counts_are_refused_cheaply() {
        let text =
            "S,D,2013\n1,1A,0D\n1,VA,A,,V,1,0,0,-1,1,1,1,P\n50\n1\n1000,1000000000000000000\n\
                    01/01/2000,00:00:00.000000\n01/01/2000,00:00:00.000000\nASCII\n1\n";
        let c = parse_cfg("x.cfg", text.as_bytes()).unwrap();
        let e = parse_dat(&c, "x.dat", b"1,0,1\n", &ReadOptions::default()).unwrap_err();
        assert_eq!(e.field, "endsamp");
        let mut b = c.clone();
        b.format = DataFormat::Binary32;
        let e = parse_dat(&b, "x.dat", &[0u8; 12], &ReadOptions::default()).unwrap_err();
        assert_eq!(e.field, "endsamp");
    }

    #[test]
    fn writer_checks_shapes_and_ranges() {
        let c = cfg(DataFormat::Binary, Revision::R2013, 2, vec![(1.0, 0.0)], 0);
        let ok = Data {
            timestamps: vec![0.0, 1.0],
            analog: vec![vec![0.0, 1.0]],
            status: vec![],
        };
        assert!(write_dat(&c, &ok).is_ok());
        let mut d = ok.clone();
        d.analog[0][1] = 40000.0;
        let e = write_dat(&c, &d).unwrap_err();
        assert_eq!(
            (e.field.as_str(), e.location),
            ("analog channel 1", Location::Record { record: 2, byte: 0 })
        );
        let mut d = ok.clone();
        d.timestamps[0] = 0.5;
        assert_eq!(write_dat(&c, &d).unwrap_err().field, "timestamp");
        let mut d = ok.clone();
        d.analog[0].pop();
        assert_eq!(write_dat(&c, &d).unwrap_err().field, "analog channel 1");
        let mut d = ok;
        d.timestamps.push(2.0);
        assert_eq!(write_dat(&c, &d).unwrap_err().field, "endsamp");
    }

    /// Time stamps in µs with the smallest whole multiplier that keeps them in 32 bits.
    #[test]
    fn uniform_timestamps_and_multiplier() {
        let (ts, m) = uniform_timestamps(4, 4800.0, 1e-6);
        assert_eq!(m, 1.0);
        // 1/4800 s = 208.333… µs.
        assert_eq!(ts, [0.0, 208.0, 417.0, 625.0]);
        // 8000 samples at 1 Hz: 7999 s = 7.999e9 µs > 2³² − 2, so timemult = 2.
        let (ts, m) = uniform_timestamps(8000, 1.0, 1e-6);
        assert_eq!(m, 2.0);
        assert_eq!(ts[1], 500_000.0);
        assert_eq!(ts[7999], 3_999_500_000.0);
        // Nanosecond base: 10 s at 1 kHz is 10¹⁰ ns: timemult 3.
        let (ts, m) = uniform_timestamps(10_001, 1000.0, 1e-9);
        assert_eq!(m, 3.0);
        assert!(ts.iter().all(|&t| t <= MAX_TIMESTAMP));
        assert!(uniform_timestamps(2, 0.0, 1e-6).0[0].is_nan());
    }
}
