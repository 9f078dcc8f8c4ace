//! COMTRADE records (IEEE C37.111-1991, -1999 and -2013 / IEC 60255-24), the common format
//! for transient data recorded or simulated in power systems: the configuration file
//! (`.cfg`), the data file (`.dat`) in ASCII, BINARY, BINARY32 and FLOAT32, and the
//! single-file combined format (`.cff`), read in any revision and written in any revision.
//!
//! Everything works on bytes in memory; reading and writing files is the caller's business.
//! The parsers never panic and allocate no more than the input's size implies (a header that
//! claims 10¹⁸ samples over a short data file is an error, not an allocation); every error
//! names the file, the line (or the record and byte offset of binary data) and the field.
//! The crate depends on `std` only, but for `encoding_rs` (feature `encodings`, default) for
//! the cp1251 and GBK tables of names.
//!
//! * [`parse_cfg`] / [`write_cfg`] — the configuration: channels, scaling `a·x + b`, ratios,
//!   sampling rates, the start and trigger times, the data format, the time multiplier and
//!   (2013) the time-zone and time-quality fields.
//! * [`parse_dat`] / [`write_dat`] — the samples, in engineering units (`a·x + b` applied on
//!   reading, inverted and rounded on writing). Status channels are bits, packed 16 to a word
//!   in the binary formats, the lowest-numbered channel in the least significant bit.
//! * [`parse_cff`] / [`write_cff`] — one file holding `CFG`, `INF`, `HDR` and `DAT` sections.
//! * [`read_cfg`], [`read_dat`], [`read_cff`] — the same, lenient unless
//!   [`ParseOptions::strict`]: the deviations from the standard that other readers accept
//!   (an unknown `rev_year`, a record count off by one, DOS end-of-file padding, unusable
//!   time stamps beside sampling rates, 4-field status lines, …) are read with a typed
//!   [`Warning`] each (file, line, field, [`Deviation`]: what was found and assumed); names
//!   are decoded as UTF-8, latin-1, cp1251 or GBK ([`TextEncoding`], detected by default).
//!   The `parse_*` functions are strict.
//! * [`Scale::fit`] picks `a`, `b`, `min`, `max` for a channel; [`uniform_timestamps`] the
//!   data-file time stamps and `timemult` for a uniformly sampled record.
//! * [`Data::sample_times`] — the time of every sample from the sampling rates, or from the
//!   time stamps when they are critical.
//!
//! Read a record, then write its data again as BINARY32:
//!
//! ```
//! use gfmswing_comtrade::{parse_cfg, parse_dat, write_cfg, write_dat, DataFormat, ReadOptions};
//!
//! // Revision 2013: one analog channel (kV, 0.01 per count), no status channel, 1 kHz.
//! let cfg_text = "STATION,REC1,2013\r\n1,1A,0D\r\n1,VA,A,,kV,0.01,0,0,-1000,1000,4000,1,P\r\n\
//!                 50\r\n1\r\n1000,3\r\n01/01/2000,00:00:00.000000\r\n01/01/2000,00:00:00.001000\r\n\
//!                 ASCII\r\n1\r\n0,0\r\n0,0\r\n";
//! let cfg = parse_cfg("r.cfg", cfg_text.as_bytes())?;
//! let dat = b"1,0,100\r\n2,1000,-250\r\n3,2000,0\r\n";
//! let data = parse_dat(&cfg, "r.dat", dat, &ReadOptions::default())?;
//! assert_eq!(data.analog[0], [1.0, -2.5, 0.0]); // 0.01 · x + 0 kV
//! assert_eq!(data.sample_times(&cfg, "r.dat")?, [0.0, 0.001, 0.002]);
//! assert!((cfg.trigger_s() - 0.001).abs() < 1e-12);
//! assert_eq!(write_cfg(&cfg)?, cfg_text);
//!
//! let mut binary = cfg.clone();
//! binary.format = DataFormat::Binary32;
//! let bytes = write_dat(&binary, &data)?;
//! assert_eq!(bytes.len(), 3 * binary.record_bytes());
//! assert_eq!(parse_dat(&binary, "r.dat", &bytes, &ReadOptions::default())?, data);
//! # Ok::<(), gfmswing_comtrade::ComtradeError>(())
//! ```

mod cff;
mod cfg;
mod dat;
mod error;
mod text;
mod time;
mod warning;

pub use cff::{parse_cff, read_cff, write_cff, Cff};
pub use cfg::{parse_cfg, read_cfg, write_cfg};
pub use dat::{parse_dat, read_dat, uniform_timestamps, write_dat, Scale};
pub use error::{ComtradeError, Location};
pub use text::{decode, detect, TextEncoding};
pub use time::Timestamp;
pub use warning::{Deviation, ParseOptions, Parsed, Warning};

// The README's example is compiled and run as a doctest too.
#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;

/// Revision of the standard a file follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Revision {
    /// IEEE C37.111-1991: no revision year on line 1, `mm/dd/yy` dates, no `timemult`,
    /// 10-field analog and 3-field status channel lines, ASCII or BINARY data.
    R1991,
    /// IEEE C37.111-1999: adds the year, ratios and `P/S`, `timemult`, 5-field status lines.
    R1999,
    /// IEEE C37.111-2013 / IEC 60255-24:2013: adds BINARY32, FLOAT32, nanosecond time
    /// stamps, the time-code and time-quality lines, and the `.cff` combined file.
    R2013,
}

impl Revision {
    /// The year as written on line 1 of the `.cfg`.
    pub fn year(self) -> &'static str {
        match self {
            Revision::R1991 => "1991",
            Revision::R1999 => "1999",
            Revision::R2013 => "2013",
        }
    }
}

/// Encoding of the data file (`ft` in the `.cfg`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DataFormat {
    /// Comma-separated text, one record per line.
    Ascii,
    /// 16-bit two's-complement analog values.
    Binary,
    /// 32-bit two's-complement analog values (2013).
    Binary32,
    /// IEEE 754 single-precision analog values (2013).
    Float32,
}

impl DataFormat {
    pub const ALL: [DataFormat; 4] = [
        DataFormat::Ascii,
        DataFormat::Binary,
        DataFormat::Binary32,
        DataFormat::Float32,
    ];

    /// The `ft` word: `ASCII`, `BINARY`, `BINARY32`, `FLOAT32`.
    pub fn name(self) -> &'static str {
        match self {
            DataFormat::Ascii => "ASCII",
            DataFormat::Binary => "BINARY",
            DataFormat::Binary32 => "BINARY32",
            DataFormat::Float32 => "FLOAT32",
        }
    }

    /// Parse an `ft` word, ignoring case and surrounding blanks.
    pub fn from_name(s: &str) -> Option<DataFormat> {
        let s = s.trim();
        DataFormat::ALL
            .into_iter()
            .find(|f| f.name().eq_ignore_ascii_case(s))
    }

    /// Bytes per analog value in a binary data file (0 for ASCII).
    pub fn analog_bytes(self) -> usize {
        match self {
            DataFormat::Ascii => 0,
            DataFormat::Binary => 2,
            DataFormat::Binary32 | DataFormat::Float32 => 4,
        }
    }

    /// The largest raw magnitude [`Scale::fit`] uses: ±99 998 for ASCII (integers that every
    /// revision's readers accept, 99 999 being the missing-value marker), ±32 767 for BINARY,
    /// ±2 147 483 647 for BINARY32 (the most negative code marks a missing value), and the
    /// f32 range for FLOAT32.
    pub fn raw_max(self) -> f64 {
        match self {
            DataFormat::Ascii => 99_998.0,
            DataFormat::Binary => 32_767.0,
            DataFormat::Binary32 => 2_147_483_647.0,
            DataFormat::Float32 => f32::MAX as f64,
        }
    }

    /// Whether `rev` defines this format (BINARY32 and FLOAT32 are 2013 only).
    pub fn defined_in(self, rev: Revision) -> bool {
        match self {
            DataFormat::Ascii | DataFormat::Binary => true,
            DataFormat::Binary32 | DataFormat::Float32 => rev == Revision::R2013,
        }
    }
}

/// Whether `a·x + b` gives primary or secondary values (`PS`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Scaling {
    Primary,
    Secondary,
}

impl Scaling {
    pub fn letter(self) -> &'static str {
        match self {
            Scaling::Primary => "P",
            Scaling::Secondary => "S",
        }
    }
}

/// One analog channel line of the `.cfg`.
#[derive(Debug, Clone, PartialEq)]
pub struct AnalogChannel {
    /// `An`, the channel number (1-based).
    pub index: u32,
    /// `ch_id`.
    pub id: String,
    /// `ph`, the phase (e.g. `A`).
    pub phase: String,
    /// `ccbm`, the circuit component being monitored.
    pub ccbm: String,
    /// `uu`, the unit (e.g. `V`, `kA`).
    pub unit: String,
    /// Multiplier `a` and offset `b`: the value is `a·x + b` for the raw data value `x`.
    pub a: f64,
    pub b: f64,
    /// `skew`: the channel's sampling delay after the record's time stamp, µs.
    pub skew_us: f64,
    /// `min`, `max`: the range of raw data values.
    pub min: f64,
    pub max: f64,
    /// `primary`, `secondary`: the instrument transformer's ratio (1999+; 1 and 1 in 1991).
    pub primary: f64,
    pub secondary: f64,
    /// `PS`: whether `a·x + b` is a primary or a secondary value.
    pub scaling: Scaling,
}

impl AnalogChannel {
    /// A channel of primary values with unit scaling (`a = 1`, `b = 0`), raw range ±1, no
    /// skew, ratio 1:1 and no circuit name; callers set the fields that differ.
    pub fn primary_values(index: u32, id: &str, phase: &str, unit: &str) -> AnalogChannel {
        AnalogChannel {
            index,
            id: id.into(),
            phase: phase.into(),
            ccbm: String::new(),
            unit: unit.into(),
            a: 1.0,
            b: 0.0,
            skew_us: 0.0,
            min: -1.0,
            max: 1.0,
            primary: 1.0,
            secondary: 1.0,
            scaling: Scaling::Primary,
        }
    }

    /// The factor from the channel's values to primary values: 1 if they are primary,
    /// `primary/secondary` if they are secondary.
    pub fn to_primary(&self) -> f64 {
        match self.scaling {
            Scaling::Primary => 1.0,
            Scaling::Secondary => self.primary / self.secondary,
        }
    }
}

/// One status (digital) channel line of the `.cfg`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StatusChannel {
    /// `Dn`, the channel number (1-based).
    pub index: u32,
    pub id: String,
    pub phase: String,
    pub ccbm: String,
    /// `y`, the normal (inactive) state.
    pub normal: bool,
}

/// One `samp,endsamp` line: samples up to number `end_sample` (1-based, inclusive) were
/// taken at `rate_hz`. A rate of 0 means the data file's time stamps are the only clock.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleRate {
    pub rate_hz: f64,
    pub end_sample: u64,
}

/// The 2013 time-zone and time-quality fields.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TimeInfo {
    /// Offset of the time stamps from UTC, e.g. `0`, `-4`, `+5h30`.
    pub time_code: String,
    /// Offset of the recorder's local time from UTC (`x`: not applicable).
    pub local_code: String,
    /// Time quality of the recorder's clock, one hex digit (IEEE C37.118; 0 = locked).
    pub tmq_code: String,
    /// 0 no leap second, 1 added, 2 subtracted, 3 the clock cannot tell.
    pub leap_second: u8,
}

impl Default for TimeInfo {
    /// UTC time stamps, clock locked, no leap second.
    fn default() -> TimeInfo {
        TimeInfo {
            time_code: "0".into(),
            local_code: "0".into(),
            tmq_code: "0".into(),
            leap_second: 0,
        }
    }
}

/// A configuration file.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    pub station_name: String,
    pub rec_dev_id: String,
    pub revision: Revision,
    pub analog: Vec<AnalogChannel>,
    pub status: Vec<StatusChannel>,
    /// `lf`, the nominal line frequency (0 if the file left it blank).
    pub line_frequency_hz: f64,
    /// The `samp,endsamp` lines; `nrates = 0` is read as one line with rate 0.
    pub sample_rates: Vec<SampleRate>,
    /// Time of the first data sample.
    pub start: Timestamp,
    /// Time of the trigger.
    pub trigger: Timestamp,
    pub format: DataFormat,
    /// `timemult`: data-file time stamps are in units of `timemult` × the time base.
    pub time_multiplier: f64,
    /// 2013 only (`None` for earlier revisions, or a 2013 file that omits the lines).
    pub time_info: Option<TimeInfo>,
}

impl Config {
    /// Number of samples the data file must hold (the last `endsamp`).
    pub fn total_samples(&self) -> u64 {
        self.sample_rates.last().map_or(0, |r| r.end_sample)
    }

    /// The data file's time stamps are the clock: no sampling rate, or a rate of 0.
    pub fn timestamps_critical(&self) -> bool {
        self.sample_rates.is_empty() || self.sample_rates.iter().any(|r| r.rate_hz <= 0.0)
    }

    /// The unit of the data-file time stamps before `timemult`: 1 ns if a `.cfg` time stamp
    /// has nanosecond resolution (2013), else 1 µs.
    pub fn time_base_s(&self) -> f64 {
        if self.start.nanosecond_resolution || self.trigger.nanosecond_resolution {
            1e-9
        } else {
            1e-6
        }
    }

    /// Seconds from the first sample to the trigger.
    pub fn trigger_s(&self) -> f64 {
        self.trigger.seconds_since(&self.start)
    }

    /// The sampling rate if every sample was taken at one positive rate.
    pub fn uniform_rate_hz(&self) -> Option<f64> {
        let first = self.sample_rates.first()?.rate_hz;
        let same = self.sample_rates.iter().all(|r| r.rate_hz == first);
        (first > 0.0 && first.is_finite() && same).then_some(first)
    }

    /// 16-bit status words per binary record.
    pub fn status_words(&self) -> usize {
        self.status.len().div_ceil(16)
    }

    /// Bytes per record of a binary data file: sample number and time stamp (4 + 4), the
    /// analog values, the status words.
    pub fn record_bytes(&self) -> usize {
        8 + self.analog.len() * self.format.analog_bytes() + 2 * self.status_words()
    }
}

/// Decoded samples.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Data {
    /// The data-file time stamp of each sample, in time-base × `timemult` units (NaN if the
    /// file marks it missing or leaves it blank).
    pub timestamps: Vec<f64>,
    /// One vector per analog channel (in `.cfg` order) of `a·x + b`; NaN where the file marks
    /// a value missing; empty for channels not selected in [`ReadOptions`].
    pub analog: Vec<Vec<f64>>,
    /// One vector per status channel (empty if not read).
    pub status: Vec<Vec<bool>>,
}

impl Data {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.timestamps.len()
    }
    pub fn is_empty(&self) -> bool {
        self.timestamps.is_empty()
    }

    /// Time of every sample in seconds after the first sample.
    ///
    /// With sampling rates, sample `n` (1-based) of the segment that starts after sample
    /// `n0` at time `t0` is at `t0 + (n − n0)/samp` (the first segment starts at `n0 = 1`,
    /// `t0 = 0`), whatever the time stamps say. Without (`nrates = 0` or a rate of 0), the
    /// time stamps are critical: `t = timestamp × time base × timemult`, and a missing one
    /// is an error.
    pub fn sample_times(&self, cfg: &Config, file: &str) -> Result<Vec<f64>, ComtradeError> {
        let n = self.len();
        let mut out = Vec::with_capacity(n);
        if cfg.timestamps_critical() {
            let (base, mult) = (cfg.time_base_s(), cfg.time_multiplier);
            for (k, ts) in self.timestamps.iter().enumerate() {
                if !ts.is_finite() {
                    return Err(ComtradeError::new(
                        file,
                        Location::Record {
                            record: k as u64 + 1,
                            byte: 0,
                        },
                        "timestamp",
                        "missing, but the configuration gives no sampling rate, so time stamps are critical",
                    ));
                }
                out.push(ts * base * mult);
            }
            return Ok(out);
        }
        let (mut start_n, mut start_t) = (1u64, 0.0f64);
        let mut seg = 0usize;
        for k in 0..n as u64 {
            let num = k + 1;
            while seg + 1 < cfg.sample_rates.len()
                && cfg
                    .sample_rates
                    .get(seg)
                    .is_some_and(|r| num > r.end_sample)
            {
                if let Some(r) = cfg.sample_rates.get(seg) {
                    start_t += (r.end_sample.saturating_sub(start_n)) as f64 / r.rate_hz;
                    start_n = r.end_sample;
                }
                seg += 1;
            }
            let rate = cfg.sample_rates.get(seg).map_or(1.0, |r| r.rate_hz);
            out.push(start_t + (num.saturating_sub(start_n)) as f64 / rate);
        }
        Ok(out)
    }
}

/// What [`parse_dat`] decodes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReadOptions {
    /// Positions (0-based, in `.cfg` order) of the analog channels to decode; `None`: all.
    /// The others are left empty, which saves memory on records with many channels.
    pub analog: Option<Vec<usize>>,
    /// Decode the status channels.
    pub status: bool,
}

impl Default for ReadOptions {
    fn default() -> ReadOptions {
        ReadOptions {
            analog: None,
            status: true,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg_with_rates(rates: &[(f64, u64)]) -> Config {
        Config {
            station_name: String::new(),
            rec_dev_id: String::new(),
            revision: Revision::R2013,
            analog: Vec::new(),
            status: Vec::new(),
            line_frequency_hz: 50.0,
            sample_rates: rates
                .iter()
                .map(|&(rate_hz, end_sample)| SampleRate {
                    rate_hz,
                    end_sample,
                })
                .collect(),
            start: Timestamp::default(),
            trigger: Timestamp::default(),
            format: DataFormat::Ascii,
            time_multiplier: 1.0,
            time_info: None,
        }
    }

    /// Two segments: samples 1–3 at 1 kHz, 4–5 at 250 Hz. Sample 4 is one 250 Hz interval
    /// after sample 3: t = 2 ms + 4 ms.
    #[test]
    fn multi_rate_sample_times() {
        let cfg = cfg_with_rates(&[(1000.0, 3), (250.0, 5)]);
        let data = Data {
            timestamps: vec![f64::NAN; 5],
            ..Data::default()
        };
        let t = data.sample_times(&cfg, "x.dat").unwrap();
        let want = [0.0, 0.001, 0.002, 0.006, 0.010];
        for (a, b) in t.iter().zip(want) {
            assert!((a - b).abs() < 1e-15, "{t:?}");
        }
        assert_eq!(cfg.uniform_rate_hz(), None);
        assert!(!cfg.timestamps_critical());
    }

    /// No rate: the time stamps, times the time base (µs, or ns with nanosecond `.cfg`
    /// stamps), times `timemult`.
    #[test]
    fn critical_time_stamps_use_base_and_multiplier() {
        let mut cfg = cfg_with_rates(&[(0.0, 3)]);
        cfg.time_multiplier = 2.5;
        let data = Data {
            timestamps: vec![0.0, 4.0, 10.0],
            ..Data::default()
        };
        assert!(cfg.timestamps_critical());
        let t = data.sample_times(&cfg, "x.dat").unwrap();
        for (a, b) in t.iter().zip([0.0, 10e-6, 25e-6]) {
            assert!((a - b).abs() < 1e-18, "{t:?}");
        }
        cfg.trigger.nanosecond_resolution = true;
        let t = data.sample_times(&cfg, "x.dat").unwrap();
        assert!((t[2] - 25e-9).abs() < 1e-24);
        let missing = Data {
            timestamps: vec![0.0, f64::NAN],
            ..Data::default()
        };
        let e = missing.sample_times(&cfg, "x.dat").unwrap_err();
        assert_eq!(e.field, "timestamp");
        assert!(matches!(e.location, Location::Record { record: 2, .. }));
    }

    #[test]
    fn record_layout() {
        let mut cfg = cfg_with_rates(&[(1000.0, 1)]);
        cfg.format = DataFormat::Binary32;
        cfg.analog = vec![AnalogChannel::primary_values(1, "VA", "A", "V"); 3];
        cfg.status = (1..=17)
            .map(|i| StatusChannel {
                index: i,
                id: format!("D{i}"),
                phase: String::new(),
                ccbm: String::new(),
                normal: false,
            })
            .collect();
        assert_eq!(cfg.status_words(), 2);
        assert_eq!(cfg.record_bytes(), 8 + 12 + 4);
        cfg.format = DataFormat::Binary;
        assert_eq!(cfg.record_bytes(), 8 + 6 + 4);
        assert_eq!(
            DataFormat::from_name(" binary32 "),
            Some(DataFormat::Binary32)
        );
        assert_eq!(DataFormat::from_name("BIN"), None);
        assert!(!DataFormat::Float32.defined_in(Revision::R1999));
    }
}
