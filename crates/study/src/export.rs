//! What a scenario asks to export as a COMTRADE record (`outputs.comtrade*`, `comtrade.*`):
//! validated here with the rest of the scenario; `gfmswing-store` writes the record.

use gfmswing_comtrade::DataFormat;
use gfmswing_params::{Choice, ConfigError, Default as D, Kind, Param, Resolved};

/// `outputs.comtrade_format` values.
pub const FORMATS: &[&str] = &["ascii", "binary", "binary32", "float32"];

/// A COMTRADE data file type, by its `outputs.comtrade_format` name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ExportFormat(pub DataFormat);

impl Choice for ExportFormat {
    const NAMES: &'static [&'static str] = FORMATS;
    fn name(self) -> &'static str {
        match self.0 {
            DataFormat::Ascii => "ascii",
            DataFormat::Binary => "binary",
            DataFormat::Binary32 => "binary32",
            DataFormat::Float32 => "float32",
        }
    }
    fn parse(s: &str) -> Option<ExportFormat> {
        // The schema admits only `FORMATS` (lower case); the `ft` words are the same names.
        DataFormat::from_name(s).map(ExportFormat)
    }
}

/// The export switches in the `outputs` table.
#[derive(Debug, Clone, Copy, PartialEq)]
struct ExportSwitch {
    comtrade: bool,
    comtrade_format: ExportFormat,
    comtrade_rate_hz: f64,
}

impl Default for ExportSwitch {
    fn default() -> Self {
        ExportSwitch {
            comtrade: false,
            comtrade_format: ExportFormat(DataFormat::Binary32),
            comtrade_rate_hz: 4800.0,
        }
    }
}

gfmswing_params::declare! {
    ExportSwitch at {
        comtrade: Kind::Bool, "-",
            "write comtrade.cfg + comtrade.dat (IEEE C37.111-2013): bus-B voltages and currents in primary values and the relay's digital channels (docs/comtrade.md)";
        comtrade_format: Kind::Choice(FORMATS), "-", "COMTRADE data file type";
        comtrade_rate_hz: Kind::float(100.0, 100_000.0), "Hz",
            "COMTRADE sampling rate: a whole number of samples per cycle of system.f_nominal_hz (4800 Hz suits 50 and 60 Hz)";
    }
}

/// The numeric fields of the `comtrade` table.
#[derive(Debug, Clone, Copy, PartialEq)]
struct ComtradeTable {
    base_kv: f64,
    base_mva: f64,
    vt_ratio: f64,
    ct_ratio: f64,
}

impl Default for ComtradeTable {
    fn default() -> Self {
        ComtradeTable {
            base_kv: 400.0,
            base_mva: 100.0,
            vt_ratio: 4000.0,
            ct_ratio: 2000.0,
        }
    }
}

gfmswing_params::declare! {
    ComtradeTable in "comtrade" {
        base_kv: Kind::positive(2000.0), "kV", "base voltage (line-to-line RMS) that 1 pu stands for in the COMTRADE export";
        base_mva: Kind::positive(1e5), "MVA", "base power (three-phase); base current = S/(√3·V)";
        vt_ratio: Kind::positive(1e7), "-", "VT ratio, primary/secondary volts (written as primary = ratio, secondary = 1)";
        ct_ratio: Kind::positive(1e6), "-", "CT ratio, primary/secondary amperes (written as primary = ratio, secondary = 1)";
    }
}

const STATION_NAME: &str = "comtrade.station_name";
const DEVICE_ID: &str = "comtrade.device_id";

/// The export's fields: `outputs.comtrade*` and the `comtrade` table.
pub fn params() -> Vec<Param> {
    let mut v = ExportSwitch::declare_at("outputs", &ExportSwitch::default());
    v.extend(ComtradeTable::params());
    v.extend([
        Param::new(
            STATION_NAME,
            Kind::Text,
            D::Unset,
            "-",
            "station_name of the record (default: the scenario name); no commas, at most 64 characters",
        ),
        Param::new(
            DEVICE_ID,
            Kind::Text,
            D::Text("gfmswing"),
            "-",
            "rec_dev_id of the record (left at the default, the program version is added: `gfmswing 0.1.0 (git 1a2b3c4)`); no commas, at most 64 characters",
        ),
    ]);
    v
}

/// Per-unit bases of the primary values: `1 pu` voltage is the phase-to-neutral RMS voltage
/// `V_base/√3`, `1 pu` current is `S_base/(√3·V_base)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bases {
    pub base_kv: f64,
    pub base_mva: f64,
}

impl Bases {
    /// Volts (phase to neutral, RMS) per pu.
    pub fn volts(&self) -> f64 {
        self.base_kv * 1e3 / 3f64.sqrt()
    }
    /// Amperes (RMS) per pu.
    pub fn amperes(&self) -> f64 {
        self.base_mva * 1e6 / (3f64.sqrt() * self.base_kv * 1e3)
    }
}

/// What `outputs.comtrade*` and `comtrade.*` ask for.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportSettings {
    pub format: DataFormat,
    pub rate_hz: f64,
    /// Samples per nominal cycle (`rate_hz / f_n`, a whole number).
    pub samples_per_cycle: u32,
    pub bases: Bases,
    pub vt_ratio: f64,
    pub ct_ratio: f64,
    pub station_name: String,
    pub device_id: String,
}

/// The `rec_dev_id` of an exported record unless `comtrade.device_id` is set: the program
/// and its version (the `.cfg` has no free-text field; `rec_dev_id` travels inside every
/// `.cfg` and `.cff`, where a `.hdr` beside it is easily lost).
pub fn default_device_id() -> String {
    format!("gfmswing {}", crate::version())
}

/// A text field of the `.cfg`: commas and line breaks are not allowed, 64 characters at most.
fn check_name(r: &Resolved, path: &str, s: &str) -> Result<(), ConfigError> {
    if s.contains([',', '\r', '\n']) || s.chars().count() > 64 {
        return Err(r.invalid(
            path,
            format!("{s:?} cannot be written into a COMTRADE .cfg"),
            "text without commas or line breaks, at most 64 characters",
        ));
    }
    Ok(())
}

impl ExportSettings {
    /// The export of a scenario with nominal frequency `f_nominal_hz`, or `None` if
    /// `outputs.comtrade` is off. `scenario_name` is the default station name (commas
    /// become blanks, cut to 64 characters).
    pub fn from_resolved(
        r: &Resolved,
        f_nominal_hz: f64,
        scenario_name: &str,
    ) -> Result<Option<ExportSettings>, ConfigError> {
        let sw = ExportSwitch::read_at(r, "outputs", ExportSwitch::default());
        if !sw.comtrade {
            return Ok(None);
        }
        let rate_hz = sw.comtrade_rate_hz;
        let n = rate_hz / f_nominal_hz;
        if (n - n.round()).abs() > 1e-9 * n || n.round() < 1.0 {
            return Err(r.invalid(
                "outputs.comtrade_rate_hz",
                format!(
                    "{rate_hz} Hz is not a whole number of samples per cycle of {f_nominal_hz} Hz"
                ),
                format!("a multiple of system.f_nominal_hz = {f_nominal_hz} Hz"),
            ));
        }
        let station_name = match r.opt_text(STATION_NAME) {
            Some(s) => {
                check_name(r, STATION_NAME, s)?;
                s.to_string()
            }
            None => scenario_name
                .replace([',', '\r', '\n'], " ")
                .chars()
                .take(64)
                .collect(),
        };
        let device_id = match r.origin(DEVICE_ID) {
            gfmswing_params::Origin::Default { .. } => default_device_id(),
            _ => {
                let s = r.text(DEVICE_ID);
                check_name(r, DEVICE_ID, s)?;
                s.to_string()
            }
        };
        let ct = ComtradeTable::from_resolved(r);
        Ok(Some(ExportSettings {
            format: sw.comtrade_format.0,
            rate_hz,
            samples_per_cycle: n.round() as u32,
            bases: Bases {
                base_kv: ct.base_kv,
                base_mva: ct.base_mva,
            },
            vt_ratio: ct.vt_ratio,
            ct_ratio: ct.ct_ratio,
            station_name,
            device_id,
        }))
    }
}
