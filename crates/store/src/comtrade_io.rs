//! COMTRADE glue (docs/comtrade.md): export a run's bus-B signals and relay decisions as a
//! record a test set can play into a real relay, and replay a record — exported, recorded in
//! the field or simulated elsewhere — through the relay's sampled front end and logic.
//!
//! The format itself lives in the `gfmswing-comtrade` crate; this module knows about traces,
//! per-unit bases, channel maps and output folders.

use std::path::{Path, PathBuf};

pub use gfmswing_comtrade::ParseOptions;
use gfmswing_comtrade::{
    read_cff, read_cfg, read_dat, uniform_timestamps, write_cfg, write_dat, AnalogChannel, Config,
    Data, DataFormat, ReadOptions, Revision, SampleRate, Scale, StatusChannel, TimeInfo, Timestamp,
};
use gfmswing_params::{ConfigError, Default as D, Kind, Param, Resolved, Schema};
use gfmswing_relay::relay::MAX_UPSAMPLING;
use gfmswing_relay::{
    events_csv, phasors_to_samples, run_samples, Element, EventKind, RelayEvent, RelayOutcome,
    RelaySettings, SampledRecord, SchemeKind, ZoneId,
};
use gfmswing_sim::Trace;
use serde_json::{json, Value};

use gfmswing_study::export::{Bases, ExportSettings};
use gfmswing_study::read_text;
use gfmswing_study::run::{nominal_frame, scheme_json, RunResult};
use gfmswing_study::scenario::Scenario;

use crate::channels::{self, Proposal, Quantity, RecordRoles};

use crate::{atomic_write, ensure_dir, StoreError};
/// The reading options of a replay (`--strict`, `--encoding`), from the format crate.
pub use gfmswing_comtrade::TextEncoding;
use gfmswing_study::table::{Column, Table};
use num_complex::Complex64;

/// The file's field names, each written once: its declarations and its reading use these.
mod map_keys {
    pub const BASE_KV: &str = "base_kv";
    pub const BASE_MVA: &str = "base_mva";
    pub const CURRENT_UNIT: &str = "current_unit";
    pub const INVERT_CURRENTS: &str = "invert_currents";
    pub const VOLTAGE_UNIT: &str = "voltage_unit";
}

/// A record that cannot be replayed as asked (exit code 2).
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    #[error("{map}: `{target} = {want:?}` names no analog channel of {file}; it has {channels}")]
    MapNamesNothing {
        map: String,
        target: &'static str,
        want: String,
        file: String,
        channels: String,
    },
    #[error("{file}: the six signals cannot all be found by name: {roles}. Name them in a channel map (--channels MAP.toml, `va = \"CH_ID\"` or `\"#n\"`){template}. Channels: {channels}")]
    Mapping {
        file: String,
        /// Per signal that failed: `va: no analog channel is recognisably va (voltage
        /// phase A)` or `ia: 2 candidates #4 "LINE1 IA", #7 "LINE2 IA"`.
        roles: String,
        /// `; a map to edit was written to FILE` when `--channels-template` was given.
        template: String,
        channels: String,
    },
    #[error("{map}: {first} and {second} are both mapped to analog channel #{index} {id:?} of {file}; each signal needs its own channel")]
    DuplicateRole {
        map: String,
        file: String,
        first: &'static str,
        second: &'static str,
        index: u32,
        id: String,
    },
    #[error("{file}: channel {position} missing")]
    MissingChannel { file: String, position: usize },
    #[error("{file}: analog channel #{index} {id:?} ({target}) has unit {unit:?}, not a {} unit this replay knows ({}); set `{}` in a channel map",
        if *voltage { "voltage" } else { "current" },
        if *voltage { "V, kV, MV, mV" } else { "A, kA, mA" },
        if *voltage { "voltage_unit" } else { "current_unit" })]
    Unit {
        file: String,
        index: u32,
        id: String,
        target: &'static str,
        unit: String,
        voltage: bool,
    },
    #[error("{file}: analog channel #{index} {id:?} cannot be converted to per unit (ratio {primary}:{secondary}, PS {ps})")]
    NotPerUnit {
        file: String,
        index: u32,
        id: String,
        primary: f64,
        secondary: f64,
        ps: &'static str,
    },
    #[error("{dat_file}: the record holds no samples")]
    NoSamples { dat_file: String },
    #[error("{dat_file}: sample {} is timed {later} s, before sample {} at {earlier} s", k + 2, k + 1)]
    TimeOrder {
        dat_file: String,
        k: usize,
        later: f64,
        earlier: f64,
    },
    #[error("{dat_file}: {n} samples over {span} s are more than {MAX_UPSAMPLING} times coarser than the relay's sampling interval of {dt} s")]
    TooCoarse {
        dat_file: String,
        n: usize,
        span: f64,
        dt: f64,
    },
    #[error("{settings}: field `{path}`: {message} (front_end.processing_interval_samples); allowed: {allowed}")]
    Step {
        settings: String,
        path: String,
        message: String,
        allowed: String,
    },
}

/// The file stem of an exported record: `comtrade.cfg` and `comtrade.dat`.
pub const RECORD_STEM: &str = "comtrade";

/// The digital channels written with an export, in order.
pub const DIGITAL_CHANNELS: [&str; 8] = [
    "Z1 PICKUP",
    "Z2 PICKUP",
    "Z3 PICKUP",
    "Z1 TRIP",
    "Z2 TRIP",
    "Z3 TRIP",
    "PSB",
    "OST TRIP",
];

/// The time of the simulation's t = 0 in an exported record (the simulation has no date).
pub const EPOCH: Timestamp = Timestamp {
    year: 2000,
    month: 1,
    day: 1,
    hour: 0,
    minute: 0,
    second: 0,
    nanos: 0,
    nanosecond_resolution: false,
};

/// Bus-B three-phase samples in pu at `samples_per_cycle` samples per cycle of
/// `f_nominal_hz` (eq. F1 of docs/relay.md on the nominal-frame phasors, linearly
/// interpolated between trace rows).
pub fn bus_b_samples(tr: &Trace, f_nominal_hz: f64, samples_per_cycle: u32) -> SampledRecord {
    let (v, i) = nominal_frame(tr);
    phasors_to_samples(&tr.t, &v, &i, f_nominal_hz, samples_per_cycle)
}

/// The state of each of [`DIGITAL_CHANNELS`] at each time of `t`: the state after every
/// event logged at or before that time. Pickups follow pickup/dropout, PSB follows on/off,
/// trips are latched (a zone trip is latched by the relay; the OST output is latched from
/// its first trip, like a trip contact).
pub fn digital_states(events: &[RelayEvent], t: &[f64]) -> Vec<Vec<bool>> {
    let mut state = [false; 8];
    let mut out: Vec<Vec<bool>> = (0..8).map(|_| Vec::with_capacity(t.len())).collect();
    let mut j = 0;
    for &tk in t {
        while let Some(e) = events.get(j).filter(|e| e.t_s <= tk + 1e-9) {
            let zone = |z: ZoneId| match z {
                ZoneId::Z1 => 0,
                ZoneId::Z2 => 1,
                ZoneId::Z3 => 2,
            };
            match (e.element, e.event) {
                (Element::Zone(z), EventKind::Pickup) => state[zone(z)] = true,
                (Element::Zone(z), EventKind::Dropout) => state[zone(z)] = false,
                (Element::Zone(z), EventKind::Trip) => state[3 + zone(z)] = true,
                (Element::Psb, EventKind::On) => state[6] = true,
                (Element::Psb, EventKind::Off) => state[6] = false,
                (Element::Ost, EventKind::Trip) => state[7] = true,
                (Element::Zone(_), _)
                | (Element::Psb, _)
                | (Element::Ost, _)
                | (Element::Region(_), _)
                | (Element::Psd, _) => {}
            }
            j += 1;
        }
        for (col, s) in out.iter_mut().zip(state) {
            col.push(s);
        }
    }
    out
}

/// The six bus-B analog channels of a record in primary values (`bases` per pu): the
/// channel definitions (ids VA…IC, phases, units, scaling fitted to `format`, VT and CT
/// ratios as primary/secondary) and the sample columns, cut to the record's length.
pub fn bus_b_analog(
    rec: &SampledRecord,
    bases: Bases,
    format: DataFormat,
    vt_ratio: f64,
    ct_ratio: f64,
) -> (Vec<AnalogChannel>, Vec<Vec<f64>>) {
    let n = rec.len();
    let names = [
        ("VA", "A", "V"),
        ("VB", "B", "V"),
        ("VC", "C", "V"),
        ("IA", "A", "A"),
        ("IB", "B", "A"),
        ("IC", "C", "A"),
    ];
    let mut channels = Vec::with_capacity(6);
    let mut analog = Vec::with_capacity(6);
    for (k, ((id, ph, unit), col)) in names.into_iter().zip(rec.channels()).enumerate() {
        let (base, primary) = if unit == "V" {
            (bases.volts(), vt_ratio)
        } else {
            (bases.amperes(), ct_ratio)
        };
        let x: Vec<f64> = col[..n].iter().map(|x| x * base).collect();
        let s = Scale::fit(&x, format);
        channels.push(AnalogChannel {
            ccbm: "BUS B".into(),
            a: s.a,
            b: s.b,
            min: s.min,
            max: s.max,
            primary,
            ..AnalogChannel::primary_values(k as u32 + 1, id, ph, unit)
        });
        analog.push(x);
    }
    (channels, analog)
}

/// The COMTRADE record of a run (revision 2013): VA, VB, VC in V and IA, IB, IC in A
/// (primary values) at bus B, sampled at `ex.rate_hz` from the first trace row to the last,
/// and the eight digital channels of the run's relay. The first sample is at
/// [`EPOCH`] + `t[0]`; the trigger is the first scenario event (or the first sample).
pub fn export_record(sc: &Scenario, r: &RunResult, ex: &ExportSettings) -> (Config, Data) {
    let f_n = sc.system.f_nominal_hz;
    let rec = bus_b_samples(&r.trace, f_n, ex.samples_per_cycle);
    let n = rec.len();
    let (channels, analog) = bus_b_analog(&rec, ex.bases, ex.format, ex.vt_ratio, ex.ct_ratio);
    let status = DIGITAL_CHANNELS
        .iter()
        .enumerate()
        .map(|(k, id)| StatusChannel {
            index: k as u32 + 1,
            id: (*id).into(),
            phase: String::new(),
            ccbm: "RELAY".into(),
            normal: false,
        })
        .collect();
    let times: Vec<f64> = (0..n).map(|k| rec.time(k)).collect();
    let digital = digital_states(&r.relay.events, &times);
    let start = EPOCH.plus_seconds(rec.t0_s);
    let first_event = sc
        .events
        .iter()
        .map(|e| e.t_s())
        .fold(f64::INFINITY, f64::min);
    let trigger = if first_event.is_finite() {
        EPOCH.plus_seconds(first_event)
    } else {
        start
    };
    let (timestamps, time_multiplier) = uniform_timestamps(n, ex.rate_hz, 1e-6);
    let cfg = Config {
        station_name: ex.station_name.clone(),
        rec_dev_id: ex.device_id.clone(),
        revision: Revision::R2013,
        analog: channels,
        status,
        line_frequency_hz: f_n,
        sample_rates: vec![SampleRate {
            rate_hz: ex.rate_hz,
            end_sample: n as u64,
        }],
        start,
        trigger,
        format: ex.format,
        time_multiplier,
        time_info: Some(TimeInfo::default()),
    };
    let data = Data {
        timestamps,
        analog,
        status: digital,
    };
    (cfg, data)
}

/// Write `stem.dat`, then `stem.cfg`, each atomically (a reader that finds the `.cfg` finds
/// a complete `.dat`).
pub fn write_record(dir: &Path, stem: &str, cfg: &Config, data: &Data) -> Result<(), StoreError> {
    let cfg_text = write_cfg(cfg)?;
    let dat = write_dat(cfg, data)?;
    atomic_write(&dir.join(format!("{stem}.dat")), &dat)?;
    atomic_write(&dir.join(format!("{stem}.cfg")), cfg_text.as_bytes())
}

/// Export a finished run into `out` (`comtrade.cfg`, `comtrade.dat`).
pub fn write_run_record(
    sc: &Scenario,
    r: &RunResult,
    ex: &ExportSettings,
    out: &Path,
) -> Result<(), StoreError> {
    let (cfg, data) = export_record(sc, r, ex);
    write_record(out, RECORD_STEM, &cfg, &data)
}

// ---------------------------------------------------------------------------------------
// Replay.

/// The six signals the relay needs, in order.
pub const TARGETS: [&str; 6] = ["va", "vb", "vc", "ia", "ib", "ic"];

/// The channel-map file's fields (`--channels MAP.toml`).
pub fn channel_map_schema() -> Schema {
    let mut s = Schema::new();
    s.extend([
        Param::new(
            map_keys::BASE_KV,
            Kind::positive(2000.0),
            D::Float(400.0),
            "kV",
            "base voltage (line-to-line RMS): 1 pu voltage is base_kv/√3 phase to neutral",
        ),
        Param::new(
            map_keys::BASE_MVA,
            Kind::positive(1e5),
            D::Float(100.0),
            "MVA",
            "base power: 1 pu current is base_mva/(√3·base_kv)",
        ),
    ]);
    for t in TARGETS {
        let doc: &'static str = match t {
            "va" => "analog channel of phase-A voltage: its ch_id, or #n for channel number n",
            "vb" => "analog channel of phase-B voltage",
            "vc" => "analog channel of phase-C voltage",
            "ia" => "analog channel of phase-A current",
            "ib" => "analog channel of phase-B current",
            _ => "analog channel of phase-C current",
        };
        s.extend([Param::new(t, Kind::Text, D::Unset, "-", doc)]);
    }
    s.extend([
        Param::new(
            map_keys::VOLTAGE_UNIT,
            Kind::Text,
            D::Unset,
            "-",
            "unit of the voltage channels if the record's is missing or wrong (V, kV, MV)",
        ),
        Param::new(
            map_keys::CURRENT_UNIT,
            Kind::Text,
            D::Unset,
            "-",
            "unit of the current channels if the record's is missing or wrong (A, kA)",
        ),
        Param::new(
            map_keys::INVERT_CURRENTS,
            Kind::Bool,
            D::Bool(false),
            "-",
            "reverse the current channels (CT polarity towards the relay's forward direction)",
        ),
    ]);
    s
}

/// How replay turns a record into the relay's per-unit samples.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelMap {
    pub bases: Bases,
    /// Per [`TARGETS`]: a `ch_id`, or `#n`; `None` maps by name.
    pub channels: [Option<String>; 6],
    pub voltage_unit: Option<String>,
    pub current_unit: Option<String>,
    pub invert_currents: bool,
    /// Where the map came from (for the summary).
    pub source: String,
}

impl Default for ChannelMap {
    fn default() -> ChannelMap {
        let r = Resolved::defaults(&channel_map_schema(), "built-in defaults")
            .expect("defaults are valid");
        ChannelMap::from_resolved(&r)
    }
}

impl ChannelMap {
    /// Read a channel-map file (errors name the file, line and field).
    pub fn from_toml(file: &str, text: &str) -> Result<ChannelMap, ConfigError> {
        let r = Resolved::from_toml(&channel_map_schema(), file, text)?;
        Ok(ChannelMap::from_resolved(&r))
    }
    fn from_resolved(r: &Resolved) -> ChannelMap {
        ChannelMap {
            bases: Bases {
                base_kv: r.f64(map_keys::BASE_KV),
                base_mva: r.f64(map_keys::BASE_MVA),
            },
            channels: TARGETS.map(|t| r.opt_text(t).map(str::to_string)),
            voltage_unit: r.opt_text(map_keys::VOLTAGE_UNIT).map(str::to_string),
            current_unit: r.opt_text(map_keys::CURRENT_UNIT).map(str::to_string),
            invert_currents: r.bool(map_keys::INVERT_CURRENTS),
            source: r.file.clone(),
        }
    }
}

/// Volts or amperes per unit of `unit` (`V`, `kV`, `MV`, `mV`, `volt(s)`; `A`, `kA`, `mA`,
/// `amp(s)`, `ampere(s)`; case ignored but for milli and mega), `None` if unknown or of the
/// other quantity (see [`channels::unit_factor`]).
pub fn unit_factor(unit: &str, voltage: bool) -> Option<f64> {
    let want = if voltage {
        Quantity::Voltage
    } else {
        Quantity::Current
    };
    channels::unit_factor(unit)
        .filter(|(q, _)| *q == want)
        .map(|(_, f)| f)
}

/// What a replay read with an assumption (besides the record's own [`gfmswing_comtrade::Warning`]s):
/// printed, written to `summary.json` (`warnings`) and shown in the figure.
#[derive(Debug, Clone, PartialEq)]
pub enum ReplayWarning {
    /// A deviation of the record from the standard.
    Record(gfmswing_comtrade::Warning),
    /// A unit spelled otherwise than the standard's (`volt`, `ampere`), or blank.
    Unit {
        file: String,
        index: u32,
        id: String,
        unit: String,
        assumed: &'static str,
    },
    /// The record's line frequency is not usable for the default relay settings.
    LineFrequency {
        file: String,
        found: f64,
        assumed: f64,
    },
    /// A trigger time stamp far from the record (a placeholder date).
    Trigger {
        file: String,
        trigger: String,
        trigger_s: f64,
    },
    /// The time stamps show a gap between two sampling-rate segments.
    SegmentGap {
        file: String,
        after_sample: u64,
        gap_s: f64,
        step_s: f64,
    },
    /// Missing samples of a mapped channel.
    Missing {
        file: String,
        target: &'static str,
        count: usize,
        longest: usize,
        per_cycle: usize,
    },
    /// Pre-fault per-unit values outside the plausible band.
    Implausible { file: String, message: String },
    /// The record is sampled more coarsely than the relay's front end (it is resampled to
    /// the relay's rate by interpolation, whose error on a sine grows as `(π/N)²/2` of the
    /// amplitude with `N` samples a cycle: 1.9 % at 16, 7.7 % at 8); below
    /// [`MIN_SAMPLES_PER_CYCLE`] the waveform is not represented well enough to judge.
    Coarse {
        file: String,
        rate_hz: f64,
        per_cycle: f64,
        relay_per_cycle: u32,
    },
    /// The record is shorter than [`MIN_CYCLES`] cycles: the front end's one-cycle window
    /// has no settled phasor in it.
    Short {
        file: String,
        span_s: f64,
        cycles: f64,
    },
    /// `--base-kv auto`: the base derived from the pre-fault voltage.
    BaseAuto {
        file: String,
        base_kv: f64,
        measured_kv: f64,
    },
}

/// Fewer samples a cycle than this and a replay's verdict is unreliable
/// ([`ReplayWarning::Coarse`]).
pub const MIN_SAMPLES_PER_CYCLE: f64 = 8.0;

/// A record shorter than this many cycles gives an unreliable verdict
/// ([`ReplayWarning::Short`]).
pub const MIN_CYCLES: f64 = 2.0;

impl ReplayWarning {
    /// Whether the relay's verdict cannot be trusted with this warning.
    pub fn makes_unreliable(&self) -> bool {
        match self {
            ReplayWarning::Implausible { .. } | ReplayWarning::Short { .. } => true,
            ReplayWarning::Coarse { per_cycle, .. } => *per_cycle < MIN_SAMPLES_PER_CYCLE,
            ReplayWarning::Missing {
                longest, per_cycle, ..
            } => longest >= per_cycle,
            ReplayWarning::Record(_)
            | ReplayWarning::Unit { .. }
            | ReplayWarning::LineFrequency { .. }
            | ReplayWarning::Trigger { .. }
            | ReplayWarning::SegmentGap { .. }
            | ReplayWarning::BaseAuto { .. } => false,
        }
    }
}

impl std::fmt::Display for ReplayWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ReplayWarning::Record(w) => write!(f, "{w}"),
            ReplayWarning::Unit { file, index, id, unit, assumed } => {
                if unit.trim().is_empty() {
                    write!(f, "{file}: analog channel #{index} {id:?} has no unit; assumed {assumed} (from its name)")
                } else {
                    write!(f, "{file}: analog channel #{index} {id:?} has unit {unit:?}; read as {assumed}")
                }
            }
            ReplayWarning::LineFrequency { file, found, assumed } => write!(
                f,
                "{file}: field `lf`: line frequency {found} Hz is not within 10–1000 Hz; assumed {assumed} Hz (Table I; --relay sets it)"
            ),
            ReplayWarning::Trigger { file, trigger, trigger_s } => write!(
                f,
                "{file}: field `trigger time`: {trigger} is {trigger_s:.4e} s from the first sample, a placeholder; trigger_s not reported"
            ),
            ReplayWarning::SegmentGap { file, after_sample, gap_s, step_s } => write!(
                f,
                "{file}: the time stamps jump {gap_s:.6} s after sample {after_sample} (a rate segment ends there; one step is {step_s:.6} s); the segments are spliced as if contiguous"
            ),
            ReplayWarning::Missing { file, target, count, longest, per_cycle } => write!(
                f,
                "{file}: {target}: {count} missing sample{} (longest run {longest}); each replaced by the sample one cycle ({per_cycle} samples) away{}",
                if *count == 1 { "" } else { "s" },
                if longest >= per_cycle { "; runs of a cycle or more: the verdict is unreliable" } else { "" }
            ),
            ReplayWarning::Implausible { file, message } => {
                write!(f, "{file}: {message}; the verdict is unreliable")
            }
            ReplayWarning::Coarse { file, rate_hz, per_cycle, relay_per_cycle } => write!(
                f,
                "{file}: field `samp`: {} Hz is {} samples a cycle, coarser than the relay's {relay_per_cycle}; resampled by interpolation{}",
                if (1e-3..1e9).contains(rate_hz) { format!("{rate_hz}") } else { format!("{rate_hz:e}") },
                if *per_cycle >= 1e-3 { format!("{per_cycle:.3}") } else { format!("{per_cycle:.3e}") },
                if *per_cycle < MIN_SAMPLES_PER_CYCLE {
                    format!(" (below {MIN_SAMPLES_PER_CYCLE} a cycle the waveform is not represented): the verdict is unreliable")
                } else {
                    String::new()
                }
            ),
            ReplayWarning::Short { file, span_s, cycles } => write!(
                f,
                "{file}: the record spans {span_s:.6} s, {cycles:.3} cycles, fewer than {MIN_CYCLES}: the relay's one-cycle window has no settled phasor; the verdict is unreliable"
            ),
            ReplayWarning::BaseAuto { file, base_kv, measured_kv } => write!(
                f,
                "{file}: --base-kv auto: pre-fault voltage {measured_kv:.4} kV line to line; base_kv = {base_kv}"
            ),
        }
    }
}

/// One mapped channel.
#[derive(Debug, Clone, PartialEq)]
pub struct Mapped {
    /// Position in the record's analog channels (0-based).
    pub position: usize,
    /// Per-unit value of one unit of the channel's data: `to_primary × unit / base`, with
    /// the sign of `invert_currents`.
    pub to_pu: f64,
    pub unit: String,
}

fn channel_list(cfg: &Config) -> String {
    cfg.analog
        .iter()
        .map(|c| format!("#{} {:?} (ph {:?}, {:?})", c.index, c.id, c.phase, c.unit))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Find the six channels: an explicit map entry (`ch_id`, case and blanks ignored, or `#n`)
/// wins; the others are found by name ([`channels::propose`], rules M1–M9 of
/// docs/comtrade.md). Units that are not the standard's spellings (`volt`, `ampere`) or
/// blank are read with a warning (refused when `strict`). Two signals on one channel are
/// refused.
pub fn map_channels(
    cfg: &Config,
    map: &ChannelMap,
    file: &str,
    strict: bool,
) -> Result<([Mapped; 6], Vec<ReplayWarning>), StoreError> {
    let mapping = map_positions(cfg, map, file, None)?;
    Ok(positions_to_mapped(cfg, map, file, strict, &mapping)?)
}

/// Case- and blank-insensitive comparison of channel names.
fn same_name(a: &str, b: &str) -> bool {
    let squash = |s: &str| -> String {
        s.chars()
            .filter(|c| !c.is_whitespace())
            .flat_map(char::to_lowercase)
            .collect()
    };
    squash(a) == squash(b)
}

/// The record position of each of the six signals (explicit entries, then by name), or the
/// refusal listing the candidates per signal; `template` (if given) receives a channel map
/// to edit in both cases.
fn map_positions(
    cfg: &Config,
    map: &ChannelMap,
    file: &str,
    template: Option<&Path>,
) -> Result<[usize; 6], StoreError> {
    let mut explicit: [Option<usize>; 6] = [None; 6];
    for (k, target) in TARGETS.iter().enumerate() {
        let Some(want) = &map.channels[k] else {
            continue;
        };
        let w = want.trim();
        let by_number = w
            .strip_prefix('#')
            .and_then(|n| n.trim().parse::<u32>().ok());
        let found = match by_number {
            Some(n) => cfg.analog.iter().position(|c| c.index == n),
            None => cfg.analog.iter().position(|c| same_name(&c.id, w)),
        };
        explicit[k] = Some(found.ok_or_else(|| ReplayError::MapNamesNothing {
            map: map.source.clone(),
            target,
            want: want.clone(),
            file: file.to_string(),
            channels: channel_list(cfg),
        })?);
    }
    let taken: Vec<usize> = explicit.iter().flatten().copied().collect();
    let roles = channels::propose(cfg, &taken);
    let mut failed = Vec::new();
    let mut out = [0usize; 6];
    for (k, target) in TARGETS.iter().enumerate() {
        if let Some(p) = explicit[k] {
            out[k] = p;
            continue;
        }
        let (q, phase) = if k < 3 {
            ("voltage", k)
        } else {
            ("current", k - 3)
        };
        match &roles.proposals[k] {
            Proposal::Found(p) => out[k] = *p,
            Proposal::Missing => failed.push(format!(
                "{target}: no analog channel is recognisably {target} ({q} phase {})",
                ['A', 'B', 'C'][phase]
            )),
            Proposal::Ambiguous(c) => failed.push(format!(
                "{target}: {} candidates {}",
                c.len(),
                c.iter()
                    .filter_map(|&i| cfg.analog.get(i))
                    .map(|c| format!("#{} {:?}", c.index, c.id))
                    .collect::<Vec<_>>()
                    .join(", ")
            )),
        }
    }
    let mut written = String::new();
    if let Some(t) = template {
        atomic_write(
            t,
            channels_template(cfg, file, map, &explicit, &roles).as_bytes(),
        )?;
        written = format!("; a map to edit was written to {}", t.display());
    }
    if !failed.is_empty() {
        let hint = if template.is_none() {
            "; --channels-template FILE writes one to edit".to_string()
        } else {
            written
        };
        return Err(ReplayError::Mapping {
            file: file.to_string(),
            roles: failed.join("; "),
            template: hint,
            channels: channel_list(cfg),
        }
        .into());
    }
    for a in 0..6 {
        for b in a + 1..6 {
            if out[a] == out[b] {
                let c = &cfg.analog[out[a]];
                return Err(ReplayError::DuplicateRole {
                    map: map.source.clone(),
                    file: file.to_string(),
                    first: TARGETS[a],
                    second: TARGETS[b],
                    index: c.index,
                    id: c.id.clone(),
                }
                .into());
            }
        }
    }
    Ok(out)
}

/// A channel map to edit: the bases, each signal's channel (found, or the candidates as
/// comments), and every channel of the record with the role it was given.
pub fn channels_template(
    cfg: &Config,
    file: &str,
    map: &ChannelMap,
    explicit: &[Option<usize>; 6],
    roles: &RecordRoles,
) -> String {
    let esc = |s: &str| s.replace('\\', "\\\\").replace('"', "\\\"");
    let mut t = format!(
        "# Channel map for {file}: gfmswing replay RECORD --channels THIS_FILE (docs/comtrade.md §3).\n\
         # Lines marked TODO need a choice: uncomment one of the candidates.\n\
         base_kv = {}      # line-to-line kV of 1 pu (or --base-kv auto)\n\
         base_mva = {}\n\n",
        map.bases.base_kv, map.bases.base_mva
    );
    for (k, target) in TARGETS.iter().enumerate() {
        let name = |i: usize| {
            cfg.analog
                .get(i)
                .map_or(String::new(), |c| format!("#{} {:?}", c.index, c.id))
        };
        match (explicit[k], &roles.proposals[k]) {
            (Some(i), _) | (None, &Proposal::Found(i)) => {
                let c = &cfg.analog[i];
                t.push_str(&format!(
                    "{target} = \"#{}\"   # {}\n",
                    c.index,
                    esc(&name(i))
                ));
            }
            (None, Proposal::Ambiguous(c)) => {
                t.push_str(&format!(
                    "# TODO {target}: one of {}\n",
                    c.iter().map(|&i| name(i)).collect::<Vec<_>>().join(", ")
                ));
                for &i in c {
                    t.push_str(&format!("# {target} = \"#{}\"\n", cfg.analog[i].index));
                }
            }
            (None, Proposal::Missing) => {
                t.push_str(&format!("# TODO {target}: no channel recognised; name one of the channels below\n# {target} = \"#n\"\n"));
            }
        }
    }
    t.push_str("\n# voltage_unit = \"kV\"     # if the record's unit is missing or wrong\n# current_unit = \"A\"\n# invert_currents = false\n\n# The record's analog channels and what their names say:\n");
    for (i, c) in cfg.analog.iter().enumerate() {
        let cl = &roles.channels[i];
        let what = match (cl.quantity, &cl.role, roles.phase[i]) {
            (Some(q), _, Some(p)) => format!("{} phase {}", q.name(), ['A', 'B', 'C'][p as usize]),
            (q, r, _) => format!("{} {:?}", q.map_or("unknown", |q| q.name()), r).to_lowercase(),
        };
        t.push_str(&format!(
            "#   #{} {:?} ph {:?} ccbm {:?} unit {:?}: {what}\n",
            c.index, c.id, c.phase, c.ccbm, c.unit
        ));
    }
    t
}

fn positions_to_mapped(
    cfg: &Config,
    map: &ChannelMap,
    file: &str,
    strict: bool,
    positions: &[usize; 6],
) -> Result<([Mapped; 6], Vec<ReplayWarning>), ReplayError> {
    let mut out: Vec<Mapped> = Vec::with_capacity(6);
    let mut warnings = Vec::new();
    for (k, target) in TARGETS.iter().enumerate() {
        let voltage = k < 3;
        let position = positions[k];
        let Some(c) = cfg.analog.get(position) else {
            return Err(ReplayError::MissingChannel {
                file: file.to_string(),
                position,
            });
        };
        let given = if voltage {
            map.voltage_unit.clone()
        } else {
            map.current_unit.clone()
        };
        let unit = given.clone().unwrap_or_else(|| c.unit.clone());
        let unit_err = || ReplayError::Unit {
            file: file.to_string(),
            index: c.index,
            id: c.id.clone(),
            target,
            unit: unit.clone(),
            voltage,
        };
        let (factor, unit) = match unit_factor(&unit, voltage) {
            Some(f) if channels::standard_unit(&unit) || given.is_some() => (f, unit),
            Some(f) if !strict => {
                let assumed = if voltage { "V" } else { "A" };
                let scaled = match (f, voltage) {
                    (1e3, true) => "kV",
                    (1e3, false) => "kA",
                    (1e-3, true) => "mV",
                    (1e-3, false) => "mA",
                    (1e6, _) => "MV",
                    _ => assumed,
                };
                warnings.push(ReplayWarning::Unit {
                    file: file.to_string(),
                    index: c.index,
                    id: c.id.clone(),
                    unit: unit.clone(),
                    assumed: scaled,
                });
                (f, scaled.to_string())
            }
            None if !strict && unit.trim().is_empty() => {
                let assumed = if voltage { "V" } else { "A" };
                warnings.push(ReplayWarning::Unit {
                    file: file.to_string(),
                    index: c.index,
                    id: c.id.clone(),
                    unit: unit.clone(),
                    assumed,
                });
                (1.0, assumed.to_string())
            }
            _ => return Err(unit_err()),
        };
        let base = if voltage {
            map.bases.volts()
        } else {
            map.bases.amperes()
        };
        let sign = if !voltage && map.invert_currents {
            -1.0
        } else {
            1.0
        };
        let to_pu = sign * c.to_primary() * factor / base;
        if !to_pu.is_finite() || to_pu == 0.0 {
            return Err(ReplayError::NotPerUnit {
                file: file.to_string(),
                index: c.index,
                id: c.id.clone(),
                primary: c.primary,
                secondary: c.secondary,
                ps: c.scaling.letter(),
            });
        }
        out.push(Mapped {
            position,
            to_pu,
            unit,
        });
    }
    Ok((std::array::from_fn(|k| out[k].clone()), warnings))
}

/// A record read from disk.
#[derive(Debug, Clone)]
pub struct Record {
    /// The `.cfg` or `.cff` path as given.
    pub file: String,
    /// The `.dat` path (the `.cff` for a combined file).
    pub dat_file: String,
    pub cfg: Config,
    pub data: Data,
    /// What the lenient reader assumed.
    pub warnings: Vec<gfmswing_comtrade::Warning>,
}

/// An input record file: a `.cfg` with the settings-file limit, `.dat`/`.cff` with the data
/// limit; missing, not a regular file or too large is bad input (exit code 2).
fn read_bytes(path: &Path) -> Result<Vec<u8>, StoreError> {
    let limit = if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("cfg"))
    {
        gfmswing_params::TEXT_LIMIT
    } else {
        gfmswing_params::DATA_LIMIT
    };
    gfmswing_params::read_limited(path, limit).map_err(|source| StoreError::Input {
        path: path.to_path_buf(),
        source,
    })
}

/// The `.dat` next to a `.cfg`: the same stem, `dat` in the case of the `cfg` extension
/// (`REC.CFG` → `REC.DAT`), or the other case if only that exists.
fn dat_path(cfg: &Path) -> PathBuf {
    let upper = cfg
        .extension()
        .is_some_and(|e| e.to_string_lossy().chars().all(|c| c.is_ascii_uppercase()));
    let first = cfg.with_extension(if upper { "DAT" } else { "dat" });
    if first.exists() {
        return first;
    }
    let other = cfg.with_extension(if upper { "dat" } else { "DAT" });
    if other.exists() {
        other
    } else {
        first
    }
}

/// Read a `.cfg` (and its `.dat`) or a `.cff` as `parse` says (lenient unless strict),
/// decoding only the analog channels that `select` picks from the configuration (all if it
/// returns `None`).
pub fn read_record(
    path: &Path,
    parse: &ParseOptions,
    select: impl FnOnce(&Config) -> Result<Option<Vec<usize>>, StoreError>,
) -> Result<Record, StoreError> {
    let file = path.display().to_string();
    let bytes = read_bytes(path)?;
    if is_cff(path) {
        // The configuration is needed before the channels can be chosen; parse it twice
        // (it is small) rather than decode every channel.
        let probe = read_cff(
            &file,
            &bytes,
            &ReadOptions {
                analog: Some(Vec::new()),
                status: false,
            },
            parse,
        )?;
        let analog = select(&probe.value.cfg)?;
        let c = read_cff(
            &file,
            &bytes,
            &ReadOptions {
                analog,
                status: false,
            },
            parse,
        )?;
        return Ok(Record {
            dat_file: file.clone(),
            file,
            cfg: c.value.cfg,
            data: c.value.data,
            warnings: c.warnings,
        });
    }
    let cfg = read_cfg(&file, &bytes, parse)?;
    let analog = select(&cfg.value)?;
    let dat = dat_path(path);
    let dat_file = dat.display().to_string();
    let data = read_dat(
        &cfg.value,
        &dat_file,
        &read_bytes(&dat)?,
        &ReadOptions {
            analog,
            status: false,
        },
        parse,
    )?;
    let mut warnings = cfg.warnings;
    warnings.extend(data.warnings);
    Ok(Record {
        file,
        dat_file,
        cfg: cfg.value,
        data: data.value,
        warnings,
    })
}

fn is_cff(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("cff"))
}

/// Linear interpolation of samples taken at non-decreasing `times` onto the grid
/// `t0 + k·dt` over their span.
fn resample_times(times: &[f64], x: &[f64], t0: f64, dt: f64, count: usize) -> Vec<f64> {
    let mut out = Vec::with_capacity(count);
    let mut j = 0usize;
    let n = times.len().min(x.len());
    for k in 0..count {
        let t = t0 + k as f64 * dt;
        while j + 2 < n && times[j + 1] <= t {
            j += 1;
        }
        let (ta, tb) = (times[j], times[(j + 1).min(n - 1)]);
        let (xa, xb) = (x[j], x[(j + 1).min(n - 1)]);
        let s = if tb > ta {
            ((t - ta) / (tb - ta)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        out.push(xa + (xb - xa) * s);
    }
    out
}

/// The relay's per-unit samples of a record. A record at one sampling rate keeps its
/// samples (the relay resamples if its rate differs); a multi-rate or time-stamp-only
/// record is first interpolated onto a uniform grid at `relay_rate_hz`.
pub fn to_pu_samples(
    rec: Record,
    mapping: &[Mapped; 6],
    relay_rate_hz: f64,
) -> Result<(SampledRecord, bool), StoreError> {
    let Record {
        cfg,
        mut data,
        dat_file,
        ..
    } = rec;
    let n = data.len();
    if n == 0 {
        return Err(ReplayError::NoSamples { dat_file }.into());
    }
    let mut cols: Vec<Vec<f64>> = Vec::with_capacity(6);
    for (k, m) in mapping.iter().enumerate() {
        // Move the decoded column out unless a later target uses the same channel.
        let again = mapping[k + 1..].iter().any(|o| o.position == m.position);
        let mut col = match data.analog.get_mut(m.position) {
            Some(c) if again => c.clone(),
            Some(c) => std::mem::take(c),
            None => Vec::new(),
        };
        for x in &mut col {
            *x *= m.to_pu;
        }
        cols.push(col);
    }
    data.analog.clear();
    let (t0_s, dt_s, resampled) = match cfg.uniform_rate_hz() {
        Some(rate) => (0.0, 1.0 / rate, false),
        None => {
            let times = data.sample_times(&cfg, &dat_file)?;
            if let Some(k) = times.windows(2).position(|w| w[1] < w[0] || w[1].is_nan()) {
                return Err(ReplayError::TimeOrder {
                    dat_file,
                    k,
                    later: times[k + 1],
                    earlier: times[k],
                }
                .into());
            }
            let span = times.last().copied().unwrap_or(0.0) - times.first().copied().unwrap_or(0.0);
            let dt = 1.0 / relay_rate_hz;
            // As run_samples does: refuse to interpolate a record much coarser than the
            // relay, so a few samples with huge time stamps cannot demand gigabytes.
            let limit = MAX_UPSAMPLING * (n.saturating_sub(1) as f64) + 1.0;
            if !(span.is_finite() && span / dt <= limit) {
                return Err(ReplayError::TooCoarse {
                    dat_file,
                    n,
                    span,
                    dt,
                }
                .into());
            }
            let count = ((span / dt + 1e-9).floor() as usize + 1)
                .min(gfmswing_relay::frontend::MAX_SAMPLES);
            let t0 = times.first().copied().unwrap_or(0.0);
            for col in &mut cols {
                *col = resample_times(&times, col, t0, dt, count);
            }
            (t0, dt, true)
        }
    };
    let mut it = cols.into_iter();
    let mut next = || it.next().unwrap_or_default();
    Ok((
        SampledRecord {
            t0_s,
            dt_s,
            va: next(),
            vb: next(),
            vc: next(),
            ia: next(),
            ib: next(),
            ic: next(),
        },
        resampled,
    ))
}

/// Everything a replay produced.
#[derive(Debug, Clone)]
pub struct ReplayResult {
    pub cfg: Config,
    pub samples: usize,
    /// The relay with its own scheme (the first of `by_scheme`).
    pub relay: RelayOutcome,
    /// Every scheme replayed, the relay's own first.
    pub by_scheme: Vec<(SchemeKind, RelayOutcome)>,
    pub settings: RelaySettings,
    pub mapping: [Mapped; 6],
    /// What was assumed on the way, the record's deviations first.
    pub warnings: Vec<ReplayWarning>,
    /// False when a warning says the verdict cannot be trusted (implausible per-unit values,
    /// a cycle or more of missing samples).
    pub reliable: bool,
    pub summary: Value,
}

/// How the per-unit voltage base is chosen (`--base-kv`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BaseKv {
    /// From the pre-fault RMS voltage, rounded to the nearest standard nominal voltage.
    Auto,
    /// This many kV, line to line (overrides the channel map's `base_kv`).
    Kv(f64),
}

impl BaseKv {
    /// `auto` or a positive number of kV.
    pub fn parse(s: &str) -> Result<BaseKv, String> {
        if s.trim().eq_ignore_ascii_case("auto") {
            return Ok(BaseKv::Auto);
        }
        match s.trim().parse::<f64>() {
            Ok(v) if v.is_finite() && v > 0.0 && v <= 2000.0 => Ok(BaseKv::Kv(v)),
            _ => Err(format!(
                "{s:?} is neither `auto` nor a voltage in kV within (0, 2000]"
            )),
        }
    }
}

/// What a replay does beyond the files it is given.
#[derive(Debug, Clone, Default)]
pub struct ReplayOptions {
    /// Strict reading (`--strict`) and the names' encoding (`--encoding`).
    pub parse: ParseOptions,
    /// `--base-kv`; `None`: the channel map's (400 kV by default).
    pub base_kv: Option<BaseKv>,
    /// `--channels-template FILE`: write a channel map to edit there.
    pub channels_template: Option<PathBuf>,
}

/// Standard nominal voltages, kV line to line (IEC 60038 and North American practice).
pub const STANDARD_KV: [f64; 36] = [
    0.4, 0.69, 3.3, 6.0, 6.6, 10.0, 11.0, 13.2, 13.8, 15.0, 20.0, 22.0, 25.0, 33.0, 34.5, 35.0,
    66.0, 69.0, 110.0, 115.0, 132.0, 138.0, 150.0, 161.0, 220.0, 230.0, 275.0, 330.0, 345.0, 380.0,
    400.0, 500.0, 525.0, 735.0, 765.0, 1000.0,
];

/// The standard voltage nearest to `kv` (by ratio) if within 15 %, else `kv` to three
/// significant digits.
pub fn nominal_kv(kv: f64) -> f64 {
    let best = STANDARD_KV
        .iter()
        .copied()
        .min_by(|a, b| (kv / a).ln().abs().total_cmp(&(kv / b).ln().abs()))
        .unwrap_or(kv);
    if (kv / best).ln().abs() <= 0.15f64.ln_1p() {
        best
    } else {
        let mag = 10f64.powf(kv.abs().log10().floor() - 2.0);
        (kv / mag).round() * mag
    }
}

/// The plausible band of the pre-fault per-unit voltage (P1) and the highest plausible
/// pre-fault current (P2).
pub const PLAUSIBLE_V_PU: (f64, f64) = (0.5, 1.5);
pub const PLAUSIBLE_I_PU: f64 = 2.0;

/// Pre-fault RMS of the three voltages and currents (pu), and the window (samples): whole
/// cycles before the trigger, at least one and at most five.
fn prefault_rms(
    rec: &SampledRecord,
    per_cycle: usize,
    trigger_s: Option<f64>,
) -> (f64, f64, usize) {
    let n = rec.len();
    let cycles = trigger_s
        .map(|t| ((t - rec.t0_s) / (rec.dt_s * per_cycle as f64)).floor())
        .filter(|c| c.is_finite())
        .map_or(1.0, |c| c.clamp(1.0, 5.0)) as usize;
    let w = (cycles * per_cycle).min(n).max(1);
    let rms = |x: &[f64]| -> f64 {
        let (s, k) = x
            .iter()
            .take(w)
            .filter(|v| v.is_finite())
            .fold((0.0, 0usize), |(s, k), v| (s + v * v, k + 1));
        if k == 0 {
            f64::NAN
        } else {
            (s / k as f64).sqrt()
        }
    };
    let mean = |a: &[&Vec<f64>]| a.iter().map(|x| rms(x)).sum::<f64>() / a.len() as f64;
    (
        mean(&[&rec.va, &rec.vb, &rec.vc]),
        mean(&[&rec.ia, &rec.ib, &rec.ic]),
        w,
    )
}

/// Replace each missing (NaN) sample by the sample one cycle earlier (else one later, else
/// 0), so the relay sees the waveform continued rather than a step (no spurious events);
/// the count and the longest run of missing samples.
pub fn fill_missing(x: &mut [f64], per_cycle: usize) -> (usize, usize) {
    let n = x.len();
    let (mut count, mut run, mut longest) = (0, 0, 0);
    for v in x.iter() {
        if v.is_nan() {
            count += 1;
            run += 1;
            longest = longest.max(run);
        } else {
            run = 0;
        }
    }
    if count == 0 {
        return (0, 0);
    }
    let p = per_cycle.max(1);
    for k in p..n {
        if x[k].is_nan() && x[k - p].is_finite() {
            x[k] = x[k - p];
        }
    }
    for k in (0..n.saturating_sub(p)).rev() {
        if x[k].is_nan() && x[k + p].is_finite() {
            x[k] = x[k + p];
        }
    }
    for v in x.iter_mut() {
        if v.is_nan() {
            *v = 0.0;
        }
    }
    (count, longest)
}

/// Gaps in the time stamps where one sampling-rate segment ends and the next begins (rates
/// given, so the time stamps are not the clock; a jump of more than 1.5 steps).
fn segment_gaps(cfg: &Config, data: &Data, file: &str) -> Vec<ReplayWarning> {
    if cfg.timestamps_critical() || cfg.sample_rates.len() < 2 {
        return Vec::new();
    }
    let unit = cfg.time_base_s() * cfg.time_multiplier;
    cfg.sample_rates
        .windows(2)
        .filter_map(|w| {
            let e = usize::try_from(w[0].end_sample).ok()?;
            let a = *data.timestamps.get(e.checked_sub(1)?)?;
            let b = *data.timestamps.get(e)?;
            let gap = (b - a) * unit;
            let step = 1.0 / w[1].rate_hz;
            (a.is_finite() && b.is_finite() && gap > 1.5 * step).then(|| {
                ReplayWarning::SegmentGap {
                    file: file.to_string(),
                    after_sample: w[0].end_sample,
                    gap_s: gap,
                    step_s: step,
                }
            })
        })
        .collect()
}

/// The likely cause of an implausible pre-fault voltage.
fn voltage_cause(v_pu: f64, base_kv: f64) -> String {
    if !v_pu.is_finite() || v_pu == 0.0 {
        return format!("pre-fault voltage {v_pu} pu: the mapped voltage channels hold no voltage");
    }
    let kv_pn = v_pu * base_kv / 3f64.sqrt();
    let kv_ll = v_pu * base_kv;
    let guess = nominal_kv(kv_ll);
    let secondary = (0.09..=0.13).contains(&kv_ll);
    format!(
        "pre-fault voltage {v_pu:.3} pu: base_kv {base_kv} but the voltage is {} phase to neutral ({} line to line), outside {}–{} pu; {}",
        fmt_kv(kv_pn),
        fmt_kv(kv_ll),
        PLAUSIBLE_V_PU.0,
        PLAUSIBLE_V_PU.1,
        if secondary {
            format!("these look like VT secondary volts (set the VT ratio, or base_kv = {guess}); --base-kv auto derives the base")
        } else {
            format!("did you mean base_kv = {guess}? (--base-kv auto derives it)")
        }
    )
}

fn fmt_kv(kv: f64) -> String {
    if kv < 1.0 {
        format!("{:.1} V", kv * 1e3)
    } else {
        format!("{kv:.3} kV")
    }
}

/// Replay the record at `path` through the relay with `settings` (described by
/// `settings_source` in the summary) and channel map `map`, once per scheme in `schemes`
/// (empty: only `settings.scheme`; the first is the relay's own), reading leniently.
pub fn replay_record(
    path: &Path,
    settings: &RelaySettings,
    settings_source: &str,
    map: &ChannelMap,
    schemes: &[SchemeKind],
) -> Result<ReplayResult, StoreError> {
    replay_record_with(
        path,
        settings,
        settings_source,
        map,
        schemes,
        &ReplayOptions::default(),
        Vec::new(),
    )
}

/// [`replay_record`] with options, and warnings found before (the line frequency).
///
/// After reading (lenient unless strict) and mapping: T1 a placeholder trigger is warned of
/// and not reported; M missing samples are continued from the cycle before and counted; B
/// `--base-kv auto` derives the base from the pre-fault voltage; P1/P2 the pre-fault
/// voltage and current on the bases must be plausible, else the verdict is unreliable.
pub fn replay_record_with(
    path: &Path,
    settings: &RelaySettings,
    settings_source: &str,
    map: &ChannelMap,
    schemes: &[SchemeKind],
    opts: &ReplayOptions,
    earlier: Vec<ReplayWarning>,
) -> Result<ReplayResult, StoreError> {
    let file = path.display().to_string();
    let mut map = map.clone();
    let mut base_source = map.source.clone();
    if let Some(BaseKv::Kv(kv)) = opts.base_kv {
        map.bases.base_kv = kv;
        base_source = "--base-kv".into();
    }
    let mut mapping = None;
    let mut map_warnings = Vec::new();
    let rec = read_record(path, &opts.parse, |cfg| {
        let positions = map_positions(cfg, &map, &file, opts.channels_template.as_deref())?;
        let (m, w) = positions_to_mapped(cfg, &map, &file, opts.parse.strict, &positions)?;
        let wanted = m.iter().map(|m| m.position).collect();
        mapping = Some(m);
        map_warnings = w;
        Ok(Some(wanted))
    })?;
    let Some(mut mapping) = mapping else {
        unreachable!("read_record calls `select` before it returns a record")
    };
    let mut warnings: Vec<ReplayWarning> = rec
        .warnings
        .iter()
        .cloned()
        .map(ReplayWarning::Record)
        .collect();
    warnings.extend(earlier);
    warnings.extend(map_warnings);
    warnings.extend(segment_gaps(&rec.cfg, &rec.data, &file));
    let cfg = rec.cfg.clone();
    let samples = rec.data.len();
    // T1: a trigger more than an hour before the first sample or after the last is a
    // placeholder date (01/01/1970 and the like).
    let span_s = samples as f64 / cfg.uniform_rate_hz().unwrap_or(1.0);
    let trigger_s = cfg.trigger_s();
    let trigger_ok = trigger_s.is_finite() && trigger_s > -3600.0 && trigger_s < span_s + 3600.0;
    if !trigger_ok {
        warnings.push(ReplayWarning::Trigger {
            file: file.clone(),
            trigger: cfg.trigger.to_cfg(cfg.revision),
            trigger_s,
        });
    }
    let relay_rate = settings.f_nominal_hz * f64::from(settings.samples_per_cycle.max(4));
    // S1, S2: a record sampled too coarsely, or too short, to judge.
    let lowest = cfg
        .sample_rates
        .iter()
        .map(|r| r.rate_hz)
        .filter(|r| *r > 0.0 && r.is_finite())
        .fold(f64::INFINITY, f64::min);
    if lowest < relay_rate {
        warnings.push(ReplayWarning::Coarse {
            file: file.clone(),
            rate_hz: lowest,
            per_cycle: lowest / settings.f_nominal_hz,
            relay_per_cycle: settings.samples_per_cycle.max(4),
        });
    }
    let cycles = span_s * settings.f_nominal_hz;
    if cfg.uniform_rate_hz().is_some() && cycles < MIN_CYCLES {
        warnings.push(ReplayWarning::Short {
            file: file.clone(),
            span_s,
            cycles,
        });
    }
    let (mut pu, resampled) = to_pu_samples(rec, &mapping, relay_rate)?;
    let per_cycle = ((1.0 / pu.dt_s) / settings.f_nominal_hz).round().max(1.0) as usize;
    // Missing samples: continued from the cycle before, counted, warned.
    let mut missing = serde_json::Map::new();
    for (t, col) in TARGETS.iter().zip(pu.channels_mut()) {
        let (count, longest) = fill_missing(col, per_cycle);
        missing.insert(t.to_string(), json!(count));
        if count > 0 {
            warnings.push(ReplayWarning::Missing {
                file: file.clone(),
                target: t,
                count,
                longest,
                per_cycle,
            });
        }
    }
    let trig = trigger_ok.then_some(trigger_s);
    let (mut v_pu, mut i_pu, window) = prefault_rms(&pu, per_cycle, trig);
    if opts.base_kv == Some(BaseKv::Auto) && v_pu.is_finite() && v_pu > 0.0 {
        let measured = v_pu * map.bases.base_kv;
        let kv = nominal_kv(measured);
        let ratio = map.bases.base_kv / kv;
        for (k, col) in pu.channels_mut().into_iter().enumerate() {
            // Voltage in pu scales with 1/base_kv, current with base_kv.
            let f = if k < 3 { ratio } else { 1.0 / ratio };
            col.iter_mut().for_each(|x| *x *= f);
            mapping[k].to_pu *= f;
        }
        v_pu *= ratio;
        i_pu /= ratio;
        map.bases.base_kv = kv;
        base_source = "--base-kv auto".into();
        warnings.push(ReplayWarning::BaseAuto {
            file: file.clone(),
            base_kv: kv,
            measured_kv: measured,
        });
    }
    // P1, P2: plausible pre-fault values on the chosen bases.
    if !(PLAUSIBLE_V_PU.0..=PLAUSIBLE_V_PU.1).contains(&v_pu) {
        warnings.push(ReplayWarning::Implausible {
            file: file.clone(),
            message: voltage_cause(v_pu, map.bases.base_kv),
        });
    }
    if i_pu > PLAUSIBLE_I_PU {
        warnings.push(ReplayWarning::Implausible {
            file: file.clone(),
            message: format!(
                "pre-fault current {i_pu:.3} pu ({:.1} A) on {} MVA at {} kV ({:.1} A per pu), above {PLAUSIBLE_I_PU} pu before the trigger: check base_mva, the CT ratio or the current unit",
                i_pu * map.bases.amperes(),
                map.bases.base_mva,
                map.bases.base_kv,
                map.bases.amperes()
            ),
        });
    }
    let reliable = !warnings.iter().any(ReplayWarning::makes_unreliable);
    let kinds = if schemes.is_empty() {
        vec![settings.scheme]
    } else {
        schemes.to_vec()
    };
    let step = settings.sampled_interval_s();
    for &k in &kinds {
        if let Err((path, msg, allowed)) = settings.check_step(k, step) {
            return Err(ReplayError::Step {
                settings: settings_source.to_string(),
                path: path.to_string(),
                message: msg.to_string(),
                allowed: allowed.to_string(),
            }
            .into());
        }
    }
    let by_scheme: Vec<(SchemeKind, RelayOutcome)> = kinds
        .iter()
        .map(|&k| (k, run_samples(&settings.with_scheme(k), &pu)))
        .collect();
    let settings = &settings.with_scheme(kinds[0]);
    let relay = by_scheme[0].1.clone();
    let channels: serde_json::Map<String, Value> = TARGETS
        .iter()
        .zip(&mapping)
        .filter_map(|(t, m)| {
            let c = cfg.analog.get(m.position)?;
            Some((
                t.to_string(),
                json!({
                    "channel": c.index,
                    "id": c.id,
                    "phase": c.phase,
                    "unit": m.unit,
                    "ps": c.scaling.letter(),
                    "primary": c.primary,
                    "secondary": c.secondary,
                    "to_pu": m.to_pu,
                }),
            ))
        })
        .collect();
    let duration = pu.len().saturating_sub(1) as f64 * pu.dt_s;
    let mut relay_json = scheme_json(kinds[0], &relay, None);
    relay_json["settings"] = json!(settings_source);
    relay_json["f_nominal_hz"] = json!(settings.f_nominal_hz);
    relay_json["samples_per_cycle"] = json!(settings.samples_per_cycle);
    let finite = |x: f64| if x.is_finite() { json!(x) } else { Value::Null };
    let summary = json!({
        "record": file,
        "station_name": cfg.station_name,
        "rec_dev_id": cfg.rec_dev_id,
        "revision": cfg.revision.year(),
        "format": cfg.format.name(),
        "line_frequency_hz": cfg.line_frequency_hz,
        "samples": samples,
        "sample_rates": cfg.sample_rates.iter().map(|r| json!({"rate_hz": r.rate_hz, "end_sample": r.end_sample})).collect::<Vec<_>>(),
        "duration_s": duration,
        "start": cfg.start.to_cfg(cfg.revision),
        "trigger": cfg.trigger.to_cfg(cfg.revision),
        "trigger_s": if trigger_ok { finite(trigger_s) } else { Value::Null },
        "resampled_to_uniform": resampled,
        "channels": channels,
        "channel_map": map.source,
        "base_kv": map.bases.base_kv,
        "base_mva": map.bases.base_mva,
        "base_kv_source": base_source,
        "prefault": {
            "v_pu": finite(v_pu),
            "i_pu": finite(i_pu),
            "window_s": window as f64 * pu.dt_s,
            "plausible_v_pu": [PLAUSIBLE_V_PU.0, PLAUSIBLE_V_PU.1],
            "plausible_i_pu_max": PLAUSIBLE_I_PU,
        },
        "missing_samples": missing,
        "reliable": reliable,
        "warnings": warnings.iter().map(|w| w.to_string()).collect::<Vec<_>>(),
        "relay": relay_json,
        "schemes": by_scheme
            .iter()
            .map(|(k, o)| scheme_json(*k, o, None))
            .collect::<Vec<_>>(),
    });
    Ok(ReplayResult {
        cfg,
        samples,
        relay,
        by_scheme,
        settings: settings.clone(),
        mapping,
        warnings,
        reliable,
        summary,
    })
}

/// Two lines for a terminal: the record, then what the relay did.
pub fn describe(r: &ReplayResult) -> String {
    let s = &r.summary;
    let mapped: Vec<String> = TARGETS
        .iter()
        .map(|t| format!("{t}={}", s["channels"][t]["id"].as_str().unwrap_or("?")))
        .collect();
    format!(
        "{}: {} {} record, {} samples ({:.3} s), channels {}\n\
         relay: PSB {}, OST {} ({} pole slip{}), zone trips [{}], first trip {}{}",
        s["record"].as_str().unwrap_or(""),
        r.cfg.revision.year(),
        r.cfg.format.name(),
        r.samples,
        s["duration_s"].as_f64().unwrap_or(0.0),
        mapped.join(" "),
        if r.relay.psb { "yes" } else { "no" },
        if r.relay.ost { "yes" } else { "no" },
        r.relay.ost_count,
        if r.relay.ost_count == 1 { "" } else { "s" },
        r.relay
            .zone_trips
            .iter()
            .map(|z| z.name())
            .collect::<Vec<_>>()
            .join(", "),
        r.relay
            .first_trip_s
            .map_or("none".to_string(), |t| format!("{t:.4} s")),
        if r.reliable {
            String::new()
        } else {
            "\nverdict UNRELIABLE: see the warnings above (summary.json `warnings`)".to_string()
        },
    )
}

/// Relay settings for a replay: the file if given, else Table I at the record's line
/// frequency (when it is within the relay's range).
pub fn replay_settings(
    relay: Option<&Path>,
    line_frequency_hz: f64,
) -> Result<(RelaySettings, String), StoreError> {
    match relay {
        Some(p) => {
            let text = read_text(p)?;
            Ok((
                RelaySettings::from_toml(&p.display().to_string(), &text)?,
                p.display().to_string(),
            ))
        }
        None => {
            let mut s = RelaySettings::default();
            let source = if (10.0..=1000.0).contains(&line_frequency_hz) {
                s.f_nominal_hz = line_frequency_hz;
                format!("Table I defaults at the record's line frequency, {line_frequency_hz} Hz")
            } else {
                format!(
                    "Table I defaults ({} Hz; the record's line frequency {line_frequency_hz} Hz is out of range)",
                    s.f_nominal_hz
                )
            };
            Ok((s, source))
        }
    }
}

/// `gfmswing replay` before anything is written: read the channel map, the relay settings
/// (or Table I at the record's line frequency) and the record, and replay it (leniently).
pub fn replay_inputs(
    record: &Path,
    relay: Option<&Path>,
    channels: Option<&Path>,
    schemes: &[SchemeKind],
) -> Result<ReplayResult, StoreError> {
    replay_inputs_with(record, relay, channels, schemes, &ReplayOptions::default())
}

/// [`replay_inputs`] with the options of `--strict`, `--encoding`, `--base-kv` and
/// `--channels-template`.
pub fn replay_inputs_with(
    record: &Path,
    relay: Option<&Path>,
    channels: Option<&Path>,
    schemes: &[SchemeKind],
    opts: &ReplayOptions,
) -> Result<ReplayResult, StoreError> {
    let map = match channels {
        Some(p) => ChannelMap::from_toml(&p.display().to_string(), &read_text(p)?)?,
        None => ChannelMap::default(),
    };
    let mut earlier = Vec::new();
    // The line frequency comes from the configuration (cheap to read twice).
    let lf = if relay.is_none() {
        let bytes = read_bytes(record)?;
        let file = record.display().to_string();
        let lf = if is_cff(record) {
            read_cff(
                &file,
                &bytes,
                &ReadOptions {
                    analog: Some(Vec::new()),
                    status: false,
                },
                &opts.parse,
            )?
            .value
            .cfg
            .line_frequency_hz
        } else {
            read_cfg(&file, &bytes, &opts.parse)?
                .value
                .line_frequency_hz
        };
        if !(10.0..=1000.0).contains(&lf) {
            earlier.push(ReplayWarning::LineFrequency {
                file,
                found: lf,
                assumed: RelaySettings::default().f_nominal_hz,
            });
        }
        lf
    } else {
        0.0
    };
    let (settings, source) = replay_settings(relay, lf)?;
    replay_record_with(record, &settings, &source, &map, schemes, opts, earlier)
}

/// A replay's event logs (`events.csv`, `events_<scheme>.csv`) into `out`; the summary
/// (`summary.json`) is written last by [`write_replay_summary`], after the figure.
/// What the relay measured during a replay: one row per processing instant of its sampled
/// front end with a valid estimate — `t_s` (record time) and the relay columns of a run's
/// trace (`relay_r_pu`, `relay_x_pu`, `relay_region`, `relay_psb`, `relay_pickup`,
/// `relay_trips`; docs/outputs.md), the state after every event at or before the instant.
pub fn measurements_table(r: &ReplayResult) -> Table {
    let times: Vec<f64> = r.relay.estimated.iter().map(|(t, _)| *t).collect();
    let z: Vec<Option<Complex64>> = r.relay.estimated.iter().map(|(_, z)| Some(*z)).collect();
    let mut t = Table::default();
    t.push("t_s", Column::F64(times.clone()));
    crate::relay_columns::push_relay_columns(&mut t, &times, &[], &z, &r.relay.events);
    t
}

pub fn write_replay_data(r: &ReplayResult, out: &Path) -> Result<(), StoreError> {
    ensure_dir(out)?;
    crate::table::write_table(out, "measurements", &measurements_table(r), true, true)?;
    atomic_write(
        &out.join("events.csv"),
        events_csv(&r.relay.events).as_bytes(),
    )?;
    crate::events::write_scheme_events(
        out,
        &r.by_scheme.iter().map(|(k, o)| (*k, o)).collect::<Vec<_>>(),
    )
}

/// Every file a replay writes but its figure (`rx.*`, from the report).
pub fn replay_files() -> Vec<String> {
    let mut v: Vec<String> = vec![
        crate::folder::SUMMARY.into(),
        "events.csv".into(),
        "measurements.csv".into(),
        "measurements.parquet".into(),
    ];
    v.extend(
        SchemeKind::ALL
            .iter()
            .map(|&k| crate::events::scheme_events_file(k)),
    );
    v
}

/// A replay's `summary.json`: its last file.
pub fn write_replay_summary(r: &ReplayResult, out: &Path) -> Result<(), StoreError> {
    crate::write_json(&out.join("summary.json"), &r.summary)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bases_by_hand() {
        let b = Bases {
            base_kv: 400.0,
            base_mva: 100.0,
        };
        // 400 kV/√3 = 230 940.1 V; 100 MVA/(√3·400 kV) = 144.34 A.
        assert!((b.volts() - 230_940.107_675_850_3).abs() < 1e-6);
        assert!((b.amperes() - 144.337_567_297_406_4).abs() < 1e-9);
    }

    /// B: the nearest standard voltage within 15 %, else three significant digits.
    #[test]
    fn b_nominal_voltage_by_hand() {
        assert_eq!(nominal_kv(6.06), 6.0);
        assert_eq!(nominal_kv(238.0), 230.0);
        assert_eq!(nominal_kv(0.4 * 1.08), 0.4);
        assert_eq!(nominal_kv(1450.0), 1450.0);
        assert!(
            (nominal_kv(51.234) - 51.2).abs() < 1e-9,
            "{}",
            nominal_kv(51.234)
        );
        assert_eq!(BaseKv::parse(" AUTO "), Ok(BaseKv::Auto));
        assert_eq!(BaseKv::parse("6.6"), Ok(BaseKv::Kv(6.6)));
        assert!(BaseKv::parse("0").is_err() && BaseKv::parse("x").is_err());
    }

    /// MS: a missing sample takes the value one cycle earlier (or later at the start).
    #[test]
    fn ms_missing_samples_continue_the_waveform() {
        let n = 4;
        let wave: Vec<f64> = (0..12).map(|k| (k % n) as f64).collect();
        let mut x = wave.clone();
        x[1] = f64::NAN;
        x[6] = f64::NAN;
        x[7] = f64::NAN;
        assert_eq!(fill_missing(&mut x, n), (3, 2));
        assert_eq!(x, wave);
        let mut none = wave.clone();
        assert_eq!(fill_missing(&mut none, n), (0, 0));
        let mut all = vec![f64::NAN; 3];
        assert_eq!(fill_missing(&mut all, n), (3, 3));
        assert_eq!(all, [0.0; 3]);
    }

    /// P1: the cause names the voltage and a base; VT secondary values are named so.
    #[test]
    fn p1_cause_of_an_implausible_voltage() {
        let m = voltage_cause(6.0 / 400.0, 400.0);
        assert!(
            m.contains("3.464 kV phase to neutral (6.000 kV line to line)"),
            "{m}"
        );
        assert!(m.contains("did you mean base_kv = 6?"), "{m}");
        let m = voltage_cause(0.11 / 400.0, 400.0);
        assert!(m.contains("VT secondary"), "{m}");
        let m = voltage_cause(0.0, 400.0);
        assert!(m.contains("no voltage"), "{m}");
    }

    /// Map entries match names with case and blanks ignored.
    #[test]
    fn map_names_ignore_case_and_blanks() {
        assert!(same_name("LINE1 IA", "line 1 ia"));
        assert!(same_name(" Ua  ВЛ", "uaвл"));
        assert!(!same_name("IA", "IB"));
    }

    #[test]
    fn units() {
        assert_eq!(unit_factor("kV", true), Some(1e3));
        assert_eq!(unit_factor(" KA ", false), Some(1e3));
        assert_eq!(unit_factor("A", true), None);
        assert_eq!(unit_factor("Hz", false), None);
    }

    #[test]
    fn digital_states_follow_the_log() {
        let e = |t: f64, el: &str, ev: &str| RelayEvent::from_names(t, el, ev).unwrap();
        let events = vec![
            e(0.1, "OUT", "entered"),
            e(0.2, "PSB", "on"),
            e(0.2, "Z2", "pickup"),
            e(0.3, "Z2", "dropout"),
            e(0.4, "OST", "trip"),
            e(0.5, "PSB", "off"),
            e(0.6, "Z1", "pickup"),
            e(0.6, "Z1", "trip"),
            e(0.7, "Z1", "dropout"),
        ];
        let t = [0.0, 0.2, 0.25, 0.45, 0.55, 0.65, 0.75];
        let s = digital_states(&events, &t);
        let col = |c: usize| s[c].iter().map(|&b| u8::from(b)).collect::<Vec<_>>();
        assert_eq!(col(1), [0, 1, 1, 0, 0, 0, 0], "Z2 pickup");
        assert_eq!(col(6), [0, 1, 1, 1, 0, 0, 0], "PSB");
        assert_eq!(col(7), [0, 0, 0, 1, 1, 1, 1], "OST latched");
        assert_eq!(col(0), [0, 0, 0, 0, 0, 1, 0], "Z1 pickup");
        assert_eq!(col(3), [0, 0, 0, 0, 0, 1, 1], "Z1 trip latched");
        assert!(s[2].iter().chain(&s[4]).chain(&s[5]).all(|b| !b));
    }

    #[test]
    fn resampling_onto_a_grid() {
        let t = [0.0, 0.001, 0.003, 0.003, 0.004];
        let x = [0.0, 1.0, 3.0, 5.0, 6.0];
        let y = resample_times(&t, &x, 0.0, 0.0005, 9);
        assert_eq!(y.len(), 9);
        assert!((y[1] - 0.5).abs() < 1e-12 && (y[4] - 2.0).abs() < 1e-12);
        assert!((y[8] - 6.0).abs() < 1e-12);
    }
}
