//! What a scenario asks to export as a COMTRADE record (`outputs.comtrade*`, `comtrade.*`):
//! validated here with the rest of the scenario; `gfmswing-store` writes the record.

use gfmswing_comtrade::DataFormat;
use gfmswing_params::{ConfigError, Resolved};

/// `outputs.comtrade_format` values.
pub const FORMATS: &[&str] = &["ascii", "binary", "binary32", "float32"];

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

fn format_of(name: &str) -> DataFormat {
    match name {
        "ascii" => DataFormat::Ascii,
        "binary" => DataFormat::Binary,
        "float32" => DataFormat::Float32,
        _ => DataFormat::Binary32,
    }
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
        if !r.bool("outputs.comtrade") {
            return Ok(None);
        }
        let rate_hz = r.f64("outputs.comtrade_rate_hz");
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
        let station_name = match r.opt_text("comtrade.station_name") {
            Some(s) => {
                check_name(r, "comtrade.station_name", s)?;
                s.to_string()
            }
            None => scenario_name
                .replace([',', '\r', '\n'], " ")
                .chars()
                .take(64)
                .collect(),
        };
        let device_id = r.text("comtrade.device_id").to_string();
        check_name(r, "comtrade.device_id", &device_id)?;
        Ok(Some(ExportSettings {
            format: format_of(r.text("outputs.comtrade_format")),
            rate_hz,
            samples_per_cycle: n.round() as u32,
            bases: Bases {
                base_kv: r.f64("comtrade.base_kv"),
                base_mva: r.f64("comtrade.base_mva"),
            },
            vt_ratio: r.f64("comtrade.vt_ratio"),
            ct_ratio: r.f64("comtrade.ct_ratio"),
            station_name,
            device_id,
        }))
    }
}
