//! Rust errors as the package's Python exceptions (`gfmswing._errors`): a bad field is a
//! `ConfigError` (a `ValueError`) with `field`, `value`, `allowed`, `file`, `line`; a failed
//! simulation a `SimulationError` with `t_s` (a network power flow that did not converge
//! too); other bad input an `InputError`.

use gfmswing_netsim::NetSimError;
use gfmswing_network::{NetworkError, RecordError};
use gfmswing_params::{ConfigError, Origin};
use gfmswing_sim::SimError;
use gfmswing_store::StoreError;
use gfmswing_study::margin::MarginError;
use gfmswing_study::StudyError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The label of scenarios built from a Python dict (its TOML text is generated, so its
/// lines mean nothing to the caller and are left out of errors).
pub const DICT_FILE: &str = "<dict>";

/// How `params` names an override's origin in messages (`Origin::Override`).
const OVERRIDE_ORIGIN: &str = "command line (--set): ";

/// Where a `ConfigError` points.
struct Place {
    file: Option<String>,
    line: Option<usize>,
    col: Option<usize>,
}

fn place(origin: &Origin) -> Place {
    match origin {
        Origin::File { file, line, col } => Place {
            file: Some(file.to_string()),
            line: Some(*line),
            col: Some(*col),
        },
        Origin::Override => Place {
            file: None,
            line: None,
            col: None,
        },
        Origin::Default { file } => Place {
            file: Some(file.to_string()),
            line: None,
            col: None,
        },
    }
}

fn raise(py: Python<'_>, class: &str, message: String, attrs: &Bound<'_, PyDict>) -> PyErr {
    let made = py
        .import("gfmswing._errors")
        .and_then(|m| m.getattr(class))
        .and_then(|c| c.call((message,), Some(attrs)));
    match made {
        Ok(e) => PyErr::from_value(e),
        Err(e) => e,
    }
}

/// `gfmswing.ConfigError` from a [`ConfigError`]. `overrides` are the keyword overrides the
/// scenario was built with: an error on one of them carries the value given.
pub fn config_error(py: Python<'_>, e: &ConfigError, overrides: &[(String, String)]) -> PyErr {
    let none = Place {
        file: None,
        line: None,
        col: None,
    };
    let (field, value, allowed, at): (Option<String>, Option<String>, Option<String>, Place) =
        match e {
            ConfigError::Io { file, .. } => (
                None,
                None,
                None,
                Place {
                    file: Some(file.to_string()),
                    ..none
                },
            ),
            ConfigError::Syntax {
                file, line, col, ..
            } => (
                None,
                None,
                None,
                Place {
                    file: Some(file.to_string()),
                    line: Some(*line),
                    col: Some(*col),
                },
            ),
            ConfigError::UnknownField {
                origin,
                field,
                hint,
            } => (
                Some(field.clone()),
                None,
                Some(
                    hint.trim()
                        .trim_start_matches('(')
                        .trim_end_matches(')')
                        .to_string(),
                )
                .filter(|h| !h.is_empty()),
                place(origin),
            ),
            ConfigError::WrongType {
                origin,
                field,
                expected,
                found,
            } => (
                Some(field.clone()),
                Some(found.clone()),
                Some(expected.clone()),
                place(origin),
            ),
            ConfigError::OutOfRange {
                origin,
                field,
                value,
                allowed,
            } => (
                Some(field.clone()),
                Some(value.clone()),
                Some(allowed.clone()),
                place(origin),
            ),
            ConfigError::Missing {
                file,
                field,
                meaning,
            } => (
                Some(field.clone()),
                None,
                Some(meaning.clone()),
                Place {
                    file: Some(file.to_string()),
                    ..none
                },
            ),
            ConfigError::Invalid {
                origin,
                field,
                allowed,
                ..
            } => (
                Some(field.clone()),
                None,
                Some(allowed.clone()),
                place(origin),
            ),
            ConfigError::BadOverride { text, .. } => (
                text.split_once('=').map(|(k, _)| k.trim().to_string()),
                text.split_once('=').map(|(_, v)| v.trim().to_string()),
                None,
                none,
            ),
        };
    let value = value.or_else(|| {
        let f = field.as_deref()?;
        overrides
            .iter()
            .find(|(k, _)| k == f)
            .map(|(_, v)| v.clone())
    });
    let mut message = e.to_string();
    let mut at = at;
    if at.file.as_deref() == Some(DICT_FILE) {
        // Generated text: its line numbers are not the caller's.
        if let (Some(l), Some(c)) = (at.line, at.col) {
            message = message.replacen(&format!("{DICT_FILE}:{l}:{c}"), DICT_FILE, 1);
        }
        at.line = None;
        at.col = None;
    }
    // An override here is a keyword argument, not the command line's `--set`.
    if let Some(rest) = message.strip_prefix(OVERRIDE_ORIGIN) {
        message = format!("keyword override: {rest}");
    }
    let attrs = PyDict::new(py);
    let set = || -> PyResult<()> {
        attrs.set_item("field", field)?;
        attrs.set_item("value", value)?;
        attrs.set_item("allowed", allowed)?;
        attrs.set_item("file", at.file)?;
        attrs.set_item("line", at.line)?;
        attrs.set_item("column", at.col)?;
        Ok(())
    };
    if let Err(e) = set() {
        return e;
    }
    raise(py, "ConfigError", message, &attrs)
}

/// `gfmswing.SimulationError` (the time of the failure when the engine knows it).
fn simulation_error(py: Python<'_>, e: &SimError, message: String) -> PyErr {
    let t_s = match e {
        SimError::Diverged { t_s, .. }
        | SimError::Unstable { t_s, .. }
        | SimError::TooManySteps { t_s, .. }
        | SimError::StepUnderflow { t_s } => Some(*t_s),
        SimError::NoEquilibrium { .. }
        | SimError::Unsupported { .. }
        | SimError::BadSolver { .. } => None,
    };
    simulation_at(py, t_s, message)
}

/// `gfmswing.SimulationError` with `t_s` (`None`: not known).
fn simulation_at(py: Python<'_>, t_s: Option<f64>, message: String) -> PyErr {
    let attrs = PyDict::new(py);
    if let Err(e) = attrs.set_item("t_s", t_s) {
        return e;
    }
    raise(py, "SimulationError", message, &attrs)
}

fn plain(py: Python<'_>, class: &str, message: String) -> PyErr {
    raise(py, class, message, &PyDict::new(py))
}

/// The Python exception of a [`StudyError`].
pub fn study_error(py: Python<'_>, e: &StudyError, overrides: &[(String, String)]) -> PyErr {
    match e {
        StudyError::Config(c) => config_error(py, c, overrides),
        StudyError::Sim(s) => simulation_error(py, s, e.to_string()),
        StudyError::Margin(MarginError::Field { source, .. }) => {
            config_error(py, source, overrides)
        }
        StudyError::Network(n) => match n.as_ref() {
            NetworkError::Config(c) => config_error(py, c, overrides),
            NetworkError::Record(r) => record_error(py, r),
            NetworkError::NotConverged { .. } => simulation_at(py, None, e.to_string()),
            other if other.exit_code() == 2 => plain(py, "InputError", other.to_string()),
            other => plain(py, "Error", other.to_string()),
        },
        StudyError::NetSim(n) => match n.as_ref() {
            NetSimError::Sim { t_s, .. } => simulation_at(py, Some(*t_s), e.to_string()),
            other => plain(py, "InputError", other.to_string()),
        },
        other if other.exit_code() == 2 => plain(py, "InputError", other.to_string()),
        other => plain(py, "Error", other.to_string()),
    }
}

/// The Python exception of a [`StoreError`] (reading a record for a replay).
pub fn store_error(py: Python<'_>, e: &StoreError) -> PyErr {
    match e {
        StoreError::Study(s) => study_error(py, s, &[]),
        StoreError::Config(c) => config_error(py, c, &[]),
        other if other.exit_code() == 2 => plain(py, "InputError", other.to_string()),
        other => plain(py, "Error", other.to_string()),
    }
}

/// `gfmswing.ConfigError` for a network scenario (a `[network]` table) given where a SMIB
/// scenario is expected: it names the class that reads it.
pub fn network_file_error(py: Python<'_>, file: &str) -> PyErr {
    let attrs = PyDict::new(py);
    let set = || -> PyResult<()> {
        attrs.set_item("field", "network")?;
        attrs.set_item("allowed", "a scenario without a [network] table; read network scenarios with gfmswing.NetworkScenario")?;
        attrs.set_item("file", file)?;
        Ok(())
    };
    if let Err(e) = set() {
        return e;
    }
    raise(
        py,
        "ConfigError",
        format!("{file}: a network scenario (it has a [network] table): read it with gfmswing.NetworkScenario.load"),
        &attrs,
    )
}

/// `gfmswing.ConfigError` for a bad record of a RAW, DYR or MATPOWER file: `field` in the
/// format's own spelling (`BASKV`, `BR_X`), the value found and what is allowed (`None`
/// when empty), the file and line.
fn record_error(py: Python<'_>, r: &RecordError) -> PyErr {
    let attrs = PyDict::new(py);
    let some = |s: &str| (!s.is_empty()).then(|| s.to_string());
    let set = || -> PyResult<()> {
        attrs.set_item("field", &r.field)?;
        attrs.set_item("value", some(&r.value))?;
        attrs.set_item("allowed", some(&r.allowed))?;
        attrs.set_item("file", &r.file)?;
        attrs.set_item("line", r.line)?;
        Ok(())
    };
    if let Err(e) = set() {
        return e;
    }
    raise(py, "ConfigError", r.to_string(), &attrs)
}
