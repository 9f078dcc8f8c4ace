//! COMTRADE glue (docs/comtrade.md): export a run's bus-B signals and relay decisions as a
//! record a test set can play into a real relay, and replay a record — exported, recorded in
//! the field or simulated elsewhere — through the relay's sampled front end and logic.
//!
//! The format itself lives in the `gfmswing-comtrade` crate; this module knows about traces,
//! per-unit bases, channel maps and output folders.

use std::path::{Path, PathBuf};

use gfmswing_comtrade::{
    parse_cff, parse_cfg, parse_dat, uniform_timestamps, write_cfg, write_dat, AnalogChannel,
    Config, Data, DataFormat, ReadOptions, Revision, SampleRate, Scale, StatusChannel, TimeInfo,
    Timestamp,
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

use crate::{atomic_write, ensure_dir, StoreError};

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
    #[error("{file}: no analog channel is recognisably {target} ({quantity} phase {phase}); name it in a channel map (--channels MAP.toml, `{target} = \"CH_ID\"` or `\"#n\"`). Channels: {channels}")]
    NoCandidate {
        file: String,
        target: &'static str,
        quantity: &'static str,
        phase: char,
        channels: String,
    },
    #[error("{file}: {count} analog channels could be {target}: {candidates}; choose one in a channel map (--channels MAP.toml, `{target} = \"CH_ID\"`)")]
    Ambiguous {
        file: String,
        count: usize,
        target: &'static str,
        candidates: String,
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

/// Volts or amperes per unit of `unit` (`V`, `kV`, `MV`, `mV`; `A`, `kA`, `mA`; `KV`,
/// `KA`, lower case accepted), `None` if unknown.
pub fn unit_factor(unit: &str, voltage: bool) -> Option<f64> {
    let u = unit.trim();
    if voltage {
        match u {
            "V" | "v" => Some(1.0),
            "kV" | "KV" | "kv" => Some(1e3),
            "MV" => Some(1e6),
            "mV" => Some(1e-3),
            _ => None,
        }
    } else {
        match u {
            "A" | "a" => Some(1.0),
            "kA" | "KA" | "ka" => Some(1e3),
            "mA" => Some(1e-3),
            _ => None,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Quantity {
    Voltage,
    Current,
}

fn phase_letter(s: &str) -> Option<char> {
    match s.trim().to_ascii_uppercase().as_str() {
        "A" | "R" | "1" | "L1" | "AN" | "AG" => Some('A'),
        "B" | "S" | "2" | "L2" | "BN" | "BG" => Some('B'),
        "C" | "T" | "3" | "L3" | "CN" | "CG" => Some('C'),
        _ => None,
    }
}

/// What a channel measures, from its unit, else from its name (`V…`/`U…` voltage, `I…`
/// current), and its phase, from `ph`, else from its name (`VA`, `IL1`, `V_B`, `UC`…).
fn classify(c: &AnalogChannel) -> (Option<Quantity>, Option<char>) {
    let token: String =
        c.id.split(|ch: char| !ch.is_ascii_alphanumeric())
            .filter(|t| !t.is_empty())
            .take(2)
            .collect::<Vec<_>>()
            .join("")
            .to_ascii_uppercase();
    let from_unit = if unit_factor(&c.unit, true).is_some() {
        Some(Quantity::Voltage)
    } else if unit_factor(&c.unit, false).is_some() {
        Some(Quantity::Current)
    } else {
        None
    };
    let first = c.id.trim().chars().next().map(|ch| ch.to_ascii_uppercase());
    let from_name = match first {
        Some('V') | Some('U') => Some(Quantity::Voltage),
        Some('I') => Some(Quantity::Current),
        _ => None,
    };
    let q = from_unit.or(from_name);
    let phase = phase_letter(&c.phase).or_else(|| {
        // The name's first token without its quantity letter: VA → A, IL1 → L1.
        let first_token: String =
            c.id.split(|ch: char| !ch.is_ascii_alphanumeric())
                .find(|t| !t.is_empty())
                .unwrap_or("")
                .to_ascii_uppercase();
        let rest = first_token.get(1..).unwrap_or("");
        let rest = if rest.is_empty() {
            // "V A", "I_B": the next token.
            token.get(1..).unwrap_or("")
        } else {
            rest
        };
        if from_name.is_some() {
            phase_letter(rest)
        } else {
            None
        }
    });
    (q, phase)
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
/// wins; otherwise the single channel whose quantity and phase match (see `classify`).
pub fn map_channels(
    cfg: &Config,
    map: &ChannelMap,
    file: &str,
) -> Result<[Mapped; 6], ReplayError> {
    let mut out: Vec<Mapped> = Vec::with_capacity(6);
    for (k, target) in TARGETS.iter().enumerate() {
        let voltage = k < 3;
        let position = match &map.channels[k] {
            Some(want) => {
                let w = want.trim();
                let by_number = w
                    .strip_prefix('#')
                    .and_then(|n| n.trim().parse::<u32>().ok());
                let found = match by_number {
                    Some(n) => cfg.analog.iter().position(|c| c.index == n),
                    None => cfg
                        .analog
                        .iter()
                        .position(|c| c.id.trim().eq_ignore_ascii_case(w)),
                };
                found.ok_or_else(|| ReplayError::MapNamesNothing {
                    map: map.source.clone(),
                    target,
                    want: want.clone(),
                    file: file.to_string(),
                    channels: channel_list(cfg),
                })?
            }
            None => {
                let q = if voltage {
                    Quantity::Voltage
                } else {
                    Quantity::Current
                };
                let phase = ['A', 'B', 'C'][k % 3];
                let hits: Vec<usize> = cfg
                    .analog
                    .iter()
                    .enumerate()
                    .filter(|(_, c)| classify(c) == (Some(q), Some(phase)))
                    .map(|(i, _)| i)
                    .collect();
                match hits.as_slice() {
                    [one] => *one,
                    [] => {
                        return Err(ReplayError::NoCandidate {
                            file: file.to_string(),
                            target,
                            quantity: if voltage { "voltage" } else { "current" },
                            phase,
                            channels: channel_list(cfg),
                        })
                    }
                    many => {
                        return Err(ReplayError::Ambiguous {
                            file: file.to_string(),
                            count: many.len(),
                            target,
                            candidates: many
                                .iter()
                                .filter_map(|&i| cfg.analog.get(i))
                                .map(|c| format!("#{} {:?}", c.index, c.id))
                                .collect::<Vec<_>>()
                                .join(", "),
                        })
                    }
                }
            }
        };
        let Some(c) = cfg.analog.get(position) else {
            return Err(ReplayError::MissingChannel {
                file: file.to_string(),
                position,
            });
        };
        let unit = if voltage {
            map.voltage_unit.clone()
        } else {
            map.current_unit.clone()
        }
        .unwrap_or_else(|| c.unit.clone());
        let factor = unit_factor(&unit, voltage).ok_or_else(|| ReplayError::Unit {
            file: file.to_string(),
            index: c.index,
            id: c.id.clone(),
            target,
            unit: unit.clone(),
            voltage,
        })?;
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
    Ok(std::array::from_fn(|k| out[k].clone()))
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

/// Read a `.cfg` (and its `.dat`) or a `.cff`, decoding only the analog channels that
/// `select` picks from the configuration (all if it returns `None`).
pub fn read_record(
    path: &Path,
    select: impl FnOnce(&Config) -> Result<Option<Vec<usize>>, StoreError>,
) -> Result<Record, StoreError> {
    let file = path.display().to_string();
    let bytes = read_bytes(path)?;
    let is_cff = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("cff"));
    if is_cff {
        // The configuration is needed before the channels can be chosen; parse it twice
        // (it is small) rather than decode every channel.
        let probe = parse_cff(
            &file,
            &bytes,
            &ReadOptions {
                analog: Some(Vec::new()),
                status: false,
            },
        )?;
        let analog = select(&probe.cfg)?;
        let c = parse_cff(
            &file,
            &bytes,
            &ReadOptions {
                analog,
                status: false,
            },
        )?;
        return Ok(Record {
            dat_file: file.clone(),
            file,
            cfg: c.cfg,
            data: c.data,
        });
    }
    let cfg = parse_cfg(&file, &bytes)?;
    let analog = select(&cfg)?;
    let dat = dat_path(path);
    let dat_file = dat.display().to_string();
    let data = parse_dat(
        &cfg,
        &dat_file,
        &read_bytes(&dat)?,
        &ReadOptions {
            analog,
            status: false,
        },
    )?;
    Ok(Record {
        file,
        dat_file,
        cfg,
        data,
    })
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
    pub summary: Value,
}

/// Replay the record at `path` through the relay with `settings` (described by
/// `settings_source` in the summary) and channel map `map`, once per scheme in `schemes`
/// (empty: only `settings.scheme`; the first is the relay's own).
pub fn replay_record(
    path: &Path,
    settings: &RelaySettings,
    settings_source: &str,
    map: &ChannelMap,
    schemes: &[SchemeKind],
) -> Result<ReplayResult, StoreError> {
    let file = path.display().to_string();
    let mut mapping = None;
    let rec = read_record(path, |cfg| {
        let m = map_channels(cfg, map, &file)?;
        let wanted = m.iter().map(|m| m.position).collect();
        mapping = Some(m);
        Ok(Some(wanted))
    })?;
    let Some(mapping) = mapping else {
        unreachable!("read_record calls `select` before it returns a record")
    };
    let cfg = rec.cfg.clone();
    let samples = rec.data.len();
    let relay_rate = settings.f_nominal_hz * f64::from(settings.samples_per_cycle.max(4));
    let (pu, resampled) = to_pu_samples(rec, &mapping, relay_rate)?;
    let kinds = if schemes.is_empty() {
        vec![settings.scheme]
    } else {
        schemes.to_vec()
    };
    let step = settings.processing_interval_s();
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
        "trigger_s": cfg.trigger_s(),
        "resampled_to_uniform": resampled,
        "channels": channels,
        "channel_map": map.source,
        "base_kv": map.bases.base_kv,
        "base_mva": map.bases.base_mva,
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
         relay: PSB {}, OST {} ({} pole slip{}), zone trips [{}], first trip {}",
        s["record"].as_str().unwrap_or(""),
        r.cfg.revision.year(),
        r.cfg.format.name(),
        r.samples,
        s["duration_s"].as_f64().unwrap_or(0.0),
        mapped.join(" "),
        r.relay.psb,
        r.relay.ost,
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
/// (or Table I at the record's line frequency) and the record, and replay it.
pub fn replay_inputs(
    record: &Path,
    relay: Option<&Path>,
    channels: Option<&Path>,
    schemes: &[SchemeKind],
) -> Result<ReplayResult, StoreError> {
    let map = match channels {
        Some(p) => ChannelMap::from_toml(&p.display().to_string(), &read_text(p)?)?,
        None => ChannelMap::default(),
    };
    // The line frequency comes from the configuration (cheap to read twice).
    let lf = if relay.is_none() {
        let bytes = read_bytes(record)?;
        let file = record.display().to_string();
        if record
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("cff"))
        {
            parse_cff(
                &file,
                &bytes,
                &ReadOptions {
                    analog: Some(Vec::new()),
                    status: false,
                },
            )?
            .cfg
            .line_frequency_hz
        } else {
            parse_cfg(&file, &bytes)?.line_frequency_hz
        }
    } else {
        0.0
    };
    let (settings, source) = replay_settings(relay, lf)?;
    replay_record(record, &settings, &source, &map, schemes)
}

/// A replay's event logs (`events.csv`, `events_<scheme>.csv`) into `out`; the summary
/// (`summary.json`) is written last by [`write_replay_summary`], after the figure.
pub fn write_replay_data(r: &ReplayResult, out: &Path) -> Result<(), StoreError> {
    ensure_dir(out)?;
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
    let mut v: Vec<String> = vec![crate::folder::SUMMARY.into(), "events.csv".into()];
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

    fn ch(id: &str, ph: &str, unit: &str) -> AnalogChannel {
        AnalogChannel::primary_values(1, id, ph, unit)
    }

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

    #[test]
    fn classification_by_unit_phase_and_name() {
        let q = |c: AnalogChannel| classify(&c);
        assert_eq!(q(ch("VA", "", "kV")), (Some(Quantity::Voltage), Some('A')));
        assert_eq!(q(ch("IL2", "", "A")), (Some(Quantity::Current), Some('B')));
        assert_eq!(
            q(ch("Bus volts", "C", "V")),
            (Some(Quantity::Voltage), Some('C'))
        );
        assert_eq!(q(ch("I_C", "", "")), (Some(Quantity::Current), Some('C')));
        assert_eq!(q(ch("UB", "", "")), (Some(Quantity::Voltage), Some('B')));
        assert_eq!(q(ch("VAB", "", "kV")), (Some(Quantity::Voltage), None));
        assert_eq!(q(ch("IN", "N", "A")), (Some(Quantity::Current), None));
        assert_eq!(q(ch("Frequency", "", "Hz")), (None, None));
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
