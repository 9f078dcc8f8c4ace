//! `gfmswing.replay`: a COMTRADE record through the relay (`gfmswing replay`, no files).

use std::path::PathBuf;

use gfmswing_relay::SchemeKind;
use gfmswing_store::comtrade_io::{
    measurements_table, replay_inputs_with, ReplayOptions, ReplayResult,
};
use pyo3::prelude::*;
use pyo3::types::PyList;

use crate::convert::{columns, json_to_py};
use crate::errors::{config_error, store_error};
use crate::run::events_table;
use crate::scenario::relay_characteristics;

/// A replayed record (the Python `gfmswing.ReplayResult` wraps it).
#[pyclass(module = "gfmswing._native", name = "ReplayOutput", frozen)]
pub struct PyReplay {
    result: ReplayResult,
}

#[pymethods]
impl PyReplay {
    fn summary(&self, py: Python<'_>) -> PyResult<PyObject> {
        json_to_py(py, &self.result.summary)
    }
    fn measurement_columns(&self, py: Python<'_>) -> PyResult<Py<PyList>> {
        columns(py, measurements_table(&self.result))
    }
    fn events_columns(&self, py: Python<'_>) -> PyResult<Py<PyList>> {
        columns(py, events_table(&self.result.relay.events))
    }
    fn relay_characteristics(&self, py: Python<'_>) -> PyResult<Py<PyList>> {
        relay_characteristics(py, &self.result.settings)
    }
    #[getter]
    fn reliable(&self) -> bool {
        self.result.reliable
    }
}

/// Replay `record` (`.cfg` or `.cff`) through the relay: `relay` settings file (default:
/// Table I at the record's line frequency), `channels` map file, extra `schemes`.
#[pyfunction]
#[pyo3(signature = (record, relay = None, channels = None, schemes = None))]
pub fn replay_native(
    py: Python<'_>,
    record: PathBuf,
    relay: Option<PathBuf>,
    channels: Option<PathBuf>,
    schemes: Option<Vec<String>>,
) -> PyResult<PyReplay> {
    let kinds = schemes
        .unwrap_or_default()
        .iter()
        .map(|s| {
            SchemeKind::parse(s).ok_or_else(|| {
                let names: Vec<&str> = SchemeKind::ALL.iter().map(|k| k.name()).collect();
                config_error(
                    py,
                    &gfmswing_params::ConfigError::OutOfRange {
                        origin: gfmswing_params::Origin::Override,
                        field: "schemes".into(),
                        value: format!("\"{s}\""),
                        allowed: format!("one of {}", names.join(", ")),
                    },
                    &[],
                )
            })
        })
        .collect::<PyResult<Vec<_>>>()?;
    let result = py
        .allow_threads(|| {
            replay_inputs_with(
                &record,
                relay.as_deref(),
                channels.as_deref(),
                &kinds,
                &ReplayOptions::default(),
            )
            .map_err(Box::new)
        })
        .map_err(|e| store_error(py, &e))?;
    Ok(PyReplay { result })
}
