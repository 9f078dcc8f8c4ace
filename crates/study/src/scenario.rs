//! Scenario files: one TOML file describes a whole study run. Every field is declared once in
//! [`schema`]; that declaration validates files and `--set` overrides and generates
//! `docs/scenario-reference.md`.

use std::path::{Path, PathBuf};

use gfmswing_model::emt::EmtParams;
use gfmswing_model::system::{limiter_settings, params as system_params, SourceTable};
use gfmswing_model::{Event, LimiterSettings, Strategy, System};
use gfmswing_params::{
    ArraySpec, ConfigError, Default as D, Kind, Origin, Param, Resolved, Schema,
};
use gfmswing_relay::{RelaySettings, SchemeKind};
use gfmswing_sim::{SettleCriteria, Solver};

use crate::{read_text, Fidelity, StudyError};

/// The scenario schema: system, limiter, controls, source, relay, events, solver, outputs.
pub fn schema() -> Schema {
    let mut s = Schema::new();
    s.extend([
        Param::new(
            NAME,
            Kind::Text,
            D::Unset,
            "-",
            "a label for reports (default: the file name)",
        ),
        Param::new(
            DESCRIPTION,
            Kind::Text,
            D::Unset,
            "-",
            "free text, copied into summary.json",
        ),
    ]);
    s.extend(ModelChoice::declare_at("", &ModelChoice::default()));
    s.extend(system_params());
    s.extend([Param::new(
        RELAY_FILE,
        Kind::Text,
        D::Unset,
        "-",
        "relay settings file, relative to the scenario file (then no other relay.* field may be set)",
    )]);
    s.extend(
        gfmswing_relay::settings::params()
            .into_iter()
            .map(|p| p.prefixed("relay")),
    );
    s.extend(Solver::params());
    s.extend(gfmswing_sim::Integration::params());
    s.extend(SettleCriteria::params());
    s.extend(Outputs::params());
    s.extend(crate::export::params());
    s.extend(EmtParams::params());
    s.extend(EmtStep::params());
    s.arrays.push(ArraySpec {
        path: "events".into(),
        discriminator: "kind",
        doc: "Disturbances, in any order; several may be given.",
        variants: Event::variants(),
    });
    s
}

/// The reference page generated from [`schema`].
pub fn reference_markdown() -> String {
    schema().markdown(
        "Scenario file reference",
        "Generated from the declarations in `crates/study/src/scenario.rs`, \
         `crates/model/src/system.rs`, `crates/model/src/events.rs` and \
         `crates/relay/src/settings.rs` (do not edit by hand; regenerate with \
         `GFMSWING_BLESS=1 cargo test -p gfmswing-study reference_page`).\n\n\
         Every field is optional unless marked *required*; unknown fields are errors. \
         Ranges: `[a, b]` inclusive, `(a, b]` excludes a. Any field can be overridden on the \
         command line with `--set path=value` (array elements by index: `events.0.t_s=5`). \
         A stand-alone relay settings file (`--relay FILE`, `relay.file`) uses the `[relay]` \
         fields without the `relay.` prefix; a stand-alone system file (`theory --system`) \
         uses the `system`, `limiter`, `controls` and `source` tables.",
    )
}

/// Scenario fields read as text (declared in [`schema`], read in [`Scenario::from_resolved`]).
const NAME: &str = "name";
const DESCRIPTION: &str = "description";
const RELAY_FILE: &str = "relay.file";

/// Which model runs (`fidelity`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct ModelChoice {
    fidelity: Fidelity,
}

impl Default for ModelChoice {
    fn default() -> Self {
        ModelChoice {
            fidelity: Fidelity::Phasor,
        }
    }
}

gfmswing_params::declare! {
    ModelChoice at {
        fidelity: Kind::Choice(Fidelity::NAMES), "-",
            "simulation model: phasor (quasi-static) or emt (averaged dq with inner loops and LC filter)";
    }
}

/// The EMT step, relative to the relay's sampling.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct EmtStep {
    substeps_per_sample: u32,
}

impl Default for EmtStep {
    fn default() -> Self {
        EmtStep {
            substeps_per_sample: 10,
        }
    }
}

gfmswing_params::declare! {
    EmtStep in "emt" {
        substeps_per_sample: Kind::Int { min: 1, max: 1000 }, "-",
            "integration steps per relay sample: step = 1/(f_n · relay samples_per_cycle · this)";
    }
}

/// What a run writes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outputs {
    pub csv: bool,
    pub parquet: bool,
    pub plots: bool,
    pub waveforms: bool,
    pub waveforms_csv: bool,
    pub waveform_samples_per_cycle: u32,
    /// Rows of the trace every this many seconds (plus both rows of every event instant).
    pub trace_interval_s: f64,
}

impl Default for Outputs {
    fn default() -> Self {
        Outputs {
            csv: true,
            parquet: true,
            plots: true,
            waveforms: true,
            waveforms_csv: false,
            waveform_samples_per_cycle: 40,
            trace_interval_s: 0.001,
        }
    }
}

gfmswing_params::declare! {
    Outputs in "outputs" {
        csv: Kind::Bool, "-", "write trace.csv";
        parquet: Kind::Bool, "-", "write trace.parquet";
        plots: Kind::Bool, "-", "write the δ(t), phase-portrait and R-X figures (SVG and PNG)";
        waveforms: Kind::Bool, "-", "write waveforms.parquet: three-phase instantaneous V_B and I_B (pu) rebuilt from the trace";
        waveforms_csv: Kind::Bool, "-", "also write waveforms.csv";
        waveform_samples_per_cycle: Kind::Int { min: 4, max: 1000 }, "-", "sampling rate of the waveform files, samples per nominal cycle";
        trace_interval_s: Kind::Float { min: 1e-5, max: 10.0, min_exclusive: false, max_exclusive: false }, "s", "rows of trace.csv/.parquet every this many seconds, read off the dense output (dopri5) or kept from the step grid (rk4, when longer than solver.step_s), plus both rows of every event instant; independent of the integrator's steps";
    }
}

/// A validated scenario.
#[derive(Debug, Clone)]
pub struct Scenario {
    pub file: String,
    pub name: String,
    pub resolved: Resolved,
    pub system: System,
    pub limiters: LimiterSettings,
    pub x_d_prime: f64,
    pub relay: RelaySettings,
    pub relay_source: String,
    /// The power-swing schemes to judge (`--scheme`); empty: only `relay.scheme`. The
    /// first one is the relay's own (its events go to events.csv).
    pub schemes: Vec<SchemeKind>,
    pub events: Vec<Event>,
    pub solver: Solver,
    /// The phasor engine's integration method and tolerances (`solver.method`, …).
    pub integration: gfmswing_sim::Integration,
    pub settle: SettleCriteria,
    pub outputs: Outputs,
    pub fidelity: Fidelity,
    pub emt: EmtParams,
    pub emt_substeps: usize,
    /// The COMTRADE export, if `outputs.comtrade` is set.
    pub comtrade: Option<crate::export::ExportSettings>,
}

impl Scenario {
    /// Read, validate and apply `--set` overrides.
    pub fn load(path: &Path, overrides: &[(String, String)]) -> Result<Scenario, StudyError> {
        let file = path.display().to_string();
        let text = read_text(path)?;
        Self::from_text(&file, &text, path.parent(), overrides)
    }

    /// Validate scenario text (`dir` resolves `relay.file`).
    pub fn from_text(
        file: &str,
        text: &str,
        dir: Option<&Path>,
        overrides: &[(String, String)],
    ) -> Result<Scenario, StudyError> {
        let mut r = Resolved::from_toml(&schema(), file, text)?;
        r.apply_overrides(overrides)?;
        Self::from_resolved(r, dir)
    }

    /// Build from resolved values (sweeps call this after changing fields).
    pub fn from_resolved(r: Resolved, dir: Option<&Path>) -> Result<Scenario, StudyError> {
        let file = r.file.clone();
        // An override may have changed an element's kind and left its required fields unset.
        r.check_complete()?;
        let system = System::from_resolved(&r)?;
        let limiters = limiter_settings(&r)?;
        let (relay, relay_source) = match r.opt_text(RELAY_FILE) {
            Some(rel) => {
                let inline: Vec<String> = gfmswing_relay::settings::params()
                    .iter()
                    .map(|p| format!("relay.{}", p.path))
                    .filter(|p| r.is_given(p))
                    .collect();
                if let Some(first) = inline.first() {
                    return Err(r
                        .invalid(
                            first,
                            "relay settings are given both inline and by `relay.file`",
                            "either relay.file or inline relay.* fields",
                        )
                        .into());
                }
                let p: PathBuf = dir
                    .map(|d| d.join(rel))
                    .unwrap_or_else(|| PathBuf::from(rel));
                let text = read_text(&p)?;
                (
                    RelaySettings::from_toml(&p.display().to_string(), &text)?,
                    p.display().to_string(),
                )
            }
            None => (
                RelaySettings::from_resolved(&r, "relay")?,
                format!("{file} [relay] (Table I defaults where unset)"),
            ),
        };
        let mut events = Vec::new();
        for (k, e) in r.array("events").iter().enumerate() {
            events.push(Event::from_resolved(e).map_err(|e| e.under(&format!("events.{k}.")))?);
        }
        let solver = Solver::from_resolved(&r);
        let integration = gfmswing_sim::Integration::from_resolved(&r);
        if solver.step_s > solver.t_end_s {
            return Err(r
                .invalid(
                    "solver.step_s",
                    format!(
                        "step {} s exceeds the end time {} s",
                        solver.step_s, solver.t_end_s
                    ),
                    format!("[1e-6, {}] s", solver.t_end_s),
                )
                .into());
        }
        for (k, e) in events.iter().enumerate() {
            if e.t_s() >= solver.t_end_s {
                return Err(StudyError::Config(ConfigError::Invalid {
                    origin: r.array("events")[k].origin("t_s"),
                    field: format!("events.{k}.t_s"),
                    message: format!("event at {} s is not before the end of the run", e.t_s()),
                    allowed: format!("[0, {}) s (solver.t_end_s)", solver.t_end_s),
                }));
            }
        }
        for (k, e) in events.iter().enumerate() {
            let (Event::Fault {
                t_s, duration_s, ..
            }
            | Event::P0Pulse {
                t_s, duration_s, ..
            }) = *e
            else {
                continue;
            };
            if t_s + duration_s >= solver.t_end_s {
                let what = if matches!(e, Event::Fault { .. }) {
                    "fault is never cleared"
                } else {
                    "pulse never ends"
                };
                return Err(StudyError::Config(ConfigError::Invalid {
                    origin: r.array("events")[k].origin("duration_s"),
                    field: format!("events.{k}.duration_s"),
                    message: format!(
                        "the {what}: it lasts until {} s (t_s + duration_s), not before the end of the run",
                        t_s + duration_s
                    ),
                    allowed: format!(
                        "(0, {}) s (t_s + duration_s < solver.t_end_s = {} s)",
                        solver.t_end_s - t_s,
                        solver.t_end_s
                    ),
                }));
            }
        }
        let fidelity = ModelChoice::read_at(&r, "", ModelChoice::default()).fidelity;
        let emt_substeps = EmtStep::from_resolved(&r).substeps_per_sample as usize;
        let breakpoints = events.iter().map(|e| e.breakpoints().len()).sum();
        let (step, every) = match fidelity {
            // The adaptive engine allocates its rows, not a step grid.
            Fidelity::Phasor
                if gfmswing_sim::Integration::from_resolved(&r).method
                    == gfmswing_sim::Method::Dopri5 =>
            {
                (Outputs::from_resolved(&r).trace_interval_s, 1)
            }
            Fidelity::Phasor => (solver.step_s, 1),
            Fidelity::Emt => (
                1.0 / (relay.f_nominal_hz * relay.samples_per_cycle as f64 * emt_substeps as f64),
                emt_substeps,
            ),
        };
        check_memory(&r, step, solver.t_end_s, every, breakpoints, fidelity)?;
        let settle = SettleCriteria::from_resolved(&r);
        // Only a window that was given: the built-in 2 s default on a short run judges the
        // whole run, as before.
        if settle.window_s > solver.t_end_s && r.is_given("solver.settle_window_s") {
            return Err(r
                .invalid(
                    "solver.settle_window_s",
                    format!(
                        "the settling window {} s is longer than the run ({} s)",
                        settle.window_s, solver.t_end_s
                    ),
                    format!("(0, {}] s (solver.t_end_s)", solver.t_end_s),
                )
                .into());
        }
        if relay.f_nominal_hz != system.f_nominal_hz {
            // From `relay.file`: point at the line naming that file, and name it.
            let (origin, source) = if r.opt_text(RELAY_FILE).is_some() {
                (
                    r.origin(RELAY_FILE),
                    format!("the relay file {relay_source} is"),
                )
            } else {
                (r.origin("relay.f_nominal_hz"), "the relay is".to_string())
            };
            return Err(StudyError::Config(ConfigError::Invalid {
                origin,
                field: "relay.f_nominal_hz".into(),
                message: format!(
                    "{source} set for {} Hz but the system runs at {} Hz (system.f_nominal_hz)",
                    relay.f_nominal_hz, system.f_nominal_hz
                ),
                allowed: format!("{} Hz (system.f_nominal_hz)", system.f_nominal_hz),
            }));
        }
        let outputs = Outputs::from_resolved(&r);
        let name = r.opt_text(NAME).map(str::to_string).unwrap_or_else(|| {
            Path::new(&file)
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| file.clone())
        });
        let emt = EmtParams::from_resolved(&r);
        let comtrade =
            crate::export::ExportSettings::from_resolved(&r, system.f_nominal_hz, &name)?;
        Ok(Scenario {
            file,
            name,
            x_d_prime: SourceTable::from_resolved(&r).sg_x_d_prime_pu,
            resolved: r,
            system,
            limiters,
            relay,
            relay_source,
            schemes: Vec::new(),
            events,
            solver,
            settle,
            integration,
            outputs,
            fidelity,
            emt,
            emt_substeps,
            comtrade,
        })
    }

    /// The EMT integration step: the relay's sampling period divided into substeps, so every
    /// recorded row is a sampling instant.
    pub fn emt_step_s(&self) -> f64 {
        1.0 / (self.relay.f_nominal_hz
            * self.relay.samples_per_cycle as f64
            * self.emt_substeps as f64)
    }

    /// The schemes to run, the relay's own first.
    pub fn scheme_list(&self) -> Vec<SchemeKind> {
        if self.schemes.is_empty() {
            vec![self.relay.scheme]
        } else {
            self.schemes.clone()
        }
    }

    /// Judge the schemes `kinds` (the first becomes the relay's own; duplicates dropped).
    pub fn set_schemes(&mut self, kinds: &[SchemeKind]) {
        let mut v: Vec<SchemeKind> = Vec::new();
        for k in kinds {
            if !v.contains(k) {
                v.push(*k);
            }
        }
        if let Some(first) = v.first() {
            self.relay.scheme = *first;
        }
        self.schemes = v;
    }

    /// The strategy of this scenario's source (a GFM's limiter kind, or the SG).
    pub fn strategy(&self) -> Strategy {
        self.system.source.strategy()
    }
}

/// The environment variable that sets the memory limit of one run's trace (MB).
pub const MAX_TRACE_MB_VAR: &str = "GFMSWING_MAX_TRACE_MB";
/// The limit when [`MAX_TRACE_MB_VAR`] is unset.
pub const DEFAULT_MAX_TRACE_MB: f64 = 2048.0;

/// The memory limit of one run's time grid and trace, in MB (docs/equations.md §8.4).
pub fn max_trace_mb() -> Result<f64, StudyError> {
    match std::env::var(MAX_TRACE_MB_VAR) {
        Err(_) => Ok(DEFAULT_MAX_TRACE_MB),
        Ok(v) => match v.trim().parse::<f64>() {
            Ok(x) if x > 0.0 && x.is_finite() => Ok(x),
            _ => Err(StudyError::Env {
                var: MAX_TRACE_MB_VAR,
                value: v,
                allowed: "a positive number of MB",
            }),
        },
    }
}

/// Refuse a run whose time grid and trace ([`gfmswing_sim::Trace::estimate_bytes`]) would
/// exceed [`max_trace_mb`]: it would abort allocating (docs/equations.md §8.4).
fn check_memory(
    r: &Resolved,
    step_s: f64,
    t_end_s: f64,
    record_every: usize,
    breakpoints: usize,
    fidelity: Fidelity,
) -> Result<(), StudyError> {
    let limit_mb = max_trace_mb()?;
    let mb = gfmswing_sim::Trace::estimate_bytes(step_s, t_end_s, record_every, breakpoints)
        / (1024.0 * 1024.0);
    if mb <= limit_mb {
        return Ok(());
    }
    let field = [
        "solver.step_s",
        "outputs.trace_interval_s",
        "emt.substeps_per_sample",
    ]
    .iter()
    .find(|f| matches!(r.origin(f), Origin::Override))
    .copied()
    .unwrap_or("solver.t_end_s");
    let step = match fidelity {
        Fidelity::Phasor => format!(
            "a row every {step_s} s (solver.step_s, or outputs.trace_interval_s with dopri5)"
        ),
        Fidelity::Emt => format!(
            "the EMT step {step_s:e} s (relay sampling / emt.substeps_per_sample), a row every {record_every} steps"
        ),
    };
    Err(r
        .invalid(
            field,
            format!(
                "solver.t_end_s = {t_end_s} s with {step} needs about {mb:.0} MB for the time grid \
                 and the trace, above the limit of {limit_mb} MB ({MAX_TRACE_MB_VAR})"
            ),
            format!(
                "a shorter solver.t_end_s or a longer step (about {:.0}× fewer steps), or raise {MAX_TRACE_MB_VAR}",
                (mb / limit_mb).ceil()
            ),
        )
        .into())
}

/// The declaration of scenario field `path` as `base` has it (array elements by index:
/// `events.0.t_s` is looked up in the variant of the base's first event). `None` for an
/// unknown path and for an element's `kind`.
pub fn field_param(base: &Resolved, path: &str) -> Option<Param> {
    field_param_in(&schema(), base, path)
}

/// [`field_param`] in the scenario schema `schema` (a network scenario's, for network
/// sweeps).
pub fn field_param_in(
    schema: &gfmswing_params::Schema,
    base: &Resolved,
    path: &str,
) -> Option<Param> {
    if let Some(p) = schema.param(path) {
        return Some(p.clone());
    }
    let (spec, index, field) = split_element_path(schema, path)?;
    let elem = base.array(&spec.path).get(index)?;
    let variant = if spec.discriminator.is_empty() {
        spec.variants.first()?
    } else {
        let name = elem.opt_text(spec.discriminator)?;
        spec.variants.iter().find(|v| v.name == name)?
    };
    variant.params.iter().find(|p| p.path == field).cloned()
}

/// An array element's field path `ARRAY.K.FIELD` (the array's path may hold dots:
/// `network.gfm.0.limiter.kind`): the array, K and the field.
pub fn split_element_path<'s, 'p>(
    schema: &'s gfmswing_params::Schema,
    path: &'p str,
) -> Option<(&'s gfmswing_params::ArraySpec, usize, &'p str)> {
    schema.arrays.iter().find_map(|spec| {
        let rest = path.strip_prefix(spec.path.as_str())?.strip_prefix('.')?;
        let (index, field) = rest.split_once('.')?;
        Some((spec, index.parse().ok()?, field))
    })
}

/// Parse `--set path=value` arguments.
pub fn parse_sets(sets: &[String]) -> Result<Vec<(String, String)>, StudyError> {
    sets.iter()
        .map(|s| {
            s.split_once('=')
                .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
                .ok_or_else(|| {
                    StudyError::Config(ConfigError::BadOverride {
                        text: s.clone(),
                        message: "expected path=value".into(),
                    })
                })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use gfmswing_params::RawValue;

    #[test]
    fn reference_page_is_current() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/scenario-reference.md");
        let want = reference_markdown();
        if std::env::var_os("GFMSWING_BLESS").is_some() {
            std::fs::write(&path, &want).unwrap();
        }
        let have = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(have == want, "docs/scenario-reference.md is stale: run GFMSWING_BLESS=1 cargo test -p gfmswing-study reference_page");
    }

    #[test]
    fn errors_name_file_line_field_and_range() {
        let e = Scenario::from_text("s.toml", "[controls]\nh_s = -1\n", None, &[]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "s.toml:2:7: field `controls.h_s` = -1 is out of range; allowed: (0, 1000] s"
        );
        let e = Scenario::from_text("s.toml", "[[events]]\nkind = 'fault'\nt_s = 4\n", None, &[])
            .unwrap_err();
        assert!(e.to_string().contains("`events.0.duration_s`"), "{e}");
        let e = Scenario::from_text(
            "s.toml",
            "[[events]]\nkind = 'phase_jump'\nt_s = 30\njump_rad = 1\n",
            None,
            &[],
        )
        .unwrap_err();
        assert!(
            e.to_string().contains("s.toml:3:") && e.to_string().contains("not before the end"),
            "{e}"
        );
        let e = Scenario::from_text("s.toml", "", None, &[("controls.h_s".into(), "0".into())])
            .unwrap_err();
        assert!(
            e.to_string()
                .starts_with("command line (--set): field `controls.h_s`"),
            "{e}"
        );
        let e = Scenario::from_text(
            "s.toml",
            "[relay]\nfile = 'r.toml'\n[relay.zone1]\nreach_pu = 0.5\n",
            None,
            &[],
        )
        .unwrap_err();
        assert!(e.to_string().contains("both inline"), "{e}");
        let e =
            Scenario::from_text("s.toml", "[limiter]\nkind = 'fancy'\n", None, &[]).unwrap_err();
        assert!(
            e.to_string().contains("one of none, variable, adaptive"),
            "{e}"
        );
    }

    #[test]
    fn questionable_combinations_are_refused() {
        let fault = "[solver]\nt_end_s = 10\n[[events]]\nkind = 'fault'\nt_s = 4\nduration_s = 6\n";
        let e = Scenario::from_text("s.toml", fault, None, &[]).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.starts_with("s.toml:6:")
                && msg.contains("`events.0.duration_s`")
                && msg.contains("never cleared")
                && msg.contains("(0, 6) s"),
            "{msg}"
        );
        let ok = fault.replace("duration_s = 6", "duration_s = 5.9");
        Scenario::from_text("s.toml", &ok, None, &[]).unwrap();
        let pulse = "[solver]\nt_end_s = 10\n[[events]]\nkind = 'p0_pulse'\nt_s = 4\ndp_pu = 0.1\nduration_s = 7\n";
        let e = Scenario::from_text("s.toml", pulse, None, &[]).unwrap_err();
        assert!(e.to_string().contains("`events.0.duration_s`"), "{e}");
        let e = Scenario::from_text(
            "s.toml",
            "[solver]\nt_end_s = 10\nsettle_window_s = 12\n",
            None,
            &[],
        )
        .unwrap_err();
        assert!(
            e.to_string().starts_with("s.toml:3:")
                && e.to_string().contains("`solver.settle_window_s`")
                && e.to_string().contains("(0, 10] s"),
            "{e}"
        );
        let e =
            Scenario::from_text("s.toml", "[relay]\nf_nominal_hz = 60\n", None, &[]).unwrap_err();
        assert!(
            e.to_string().starts_with("s.toml:2:")
                && e.to_string().contains("`relay.f_nominal_hz`")
                && e.to_string().contains("allowed: 50 Hz"),
            "{e}"
        );
        Scenario::from_text(
            "s.toml",
            "[system]\nf_nominal_hz = 60\n[relay]\nf_nominal_hz = 60\n",
            None,
            &[],
        )
        .unwrap();
    }

    #[test]
    fn a_changed_event_kind_is_checked_not_a_panic() {
        let text = "[[events]]\nkind = 'p0_step'\nt_s = 4\ndp_pu = 0.1\n";
        let sets = parse_sets(&["events.0.kind=fault".into()]).unwrap();
        let e = Scenario::from_text("s.toml", text, None, &sets).unwrap_err();
        assert!(e.to_string().contains("`events.0.dp_pu`"), "{e}");
        let text = "[[events]]\nkind = 'phase_jump'\nt_s = 4\njump_rad = 0.1\n";
        let sets = parse_sets(&["events.0.kind=p0_step".into()]).unwrap();
        let e = Scenario::from_text("s.toml", text, None, &sets).unwrap_err();
        assert!(e.to_string().contains("`events.0.jump_rad`"), "{e}");
        let text = "[[events]]\nkind = 'p0_step'\nt_s = 4\n";
        let text = format!("{text}dp_pu = 0.1\n");
        let mut r = Resolved::from_toml(&schema(), "s.toml", &text).unwrap();
        r.set_checked(
            "events.0.kind",
            RawValue::Text("p0_pulse".into()),
            Origin::Override,
        )
        .unwrap();
        let e = Scenario::from_resolved(r, None).unwrap_err();
        assert!(
            matches!(&e, StudyError::Config(ConfigError::Missing { field, .. })
                if field == "events.0.duration_s"),
            "{e}"
        );
    }

    #[test]
    fn overrides_reach_events_and_relay() {
        let text = "[[events]]\nkind = 'phase_jump'\nt_s = 8\njump_rad = -1.59\n";
        let sets =
            parse_sets(&["events.0.t_s=2.5".into(), "relay.zone2.delay_s=0.3".into()]).unwrap();
        let s = Scenario::from_text("s.toml", text, None, &sets).unwrap();
        assert_eq!(s.events[0].t_s(), 2.5);
        assert_eq!(s.relay.zones[1].delay_s, 0.3);
    }
}
