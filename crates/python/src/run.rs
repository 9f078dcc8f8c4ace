//! `gfmswing.run`: one simulation, its relay and verdict; the tables built on demand.

use std::time::Instant;

use gfmswing_relay::impedance;
use gfmswing_store::relay_columns::push_relay_columns;
use gfmswing_store::run_files::{pre_switching, run_trace_columns, run_trace_table};
use gfmswing_study::run::{run, RunResult};
use gfmswing_study::scenario::Scenario;
use gfmswing_study::table::{Column, Table};
use gfmswing_study::Fidelity;
use pyo3::prelude::*;
use pyo3::types::PyList;

use crate::convert::{columns, json_to_py};
use crate::errors::study_error;
use crate::scenario::{relay_characteristics, PyScenario};

/// A finished run (the Python `gfmswing.Result` wraps it). It keeps the scenario that ran
/// by reference (scenarios are immutable), so a run costs no copy of it.
#[pyclass(module = "gfmswing._native", name = "RunOutput", frozen)]
pub struct PyRun {
    scenario: Py<PyScenario>,
    result: RunResult,
}

impl PyRun {
    fn scenario(&self) -> &Scenario {
        &self.scenario.get().inner
    }
}

/// The relay's event log as a table: `t_s`, `element`, `event` (events.csv).
pub fn events_table(events: &[gfmswing_relay::RelayEvent]) -> Table {
    let mut t = Table::default();
    t.push("t_s", Column::F64(events.iter().map(|e| e.t_s).collect()));
    t.push(
        "element",
        Column::Text(
            events
                .iter()
                .map(|e| e.element.name().to_string())
                .collect(),
        ),
    );
    t.push(
        "event",
        Column::Text(events.iter().map(|e| e.event.name().to_string()).collect()),
    );
    t
}

/// What the relay measured: the phasor path, the impedance V_B/I at every trace row (the
/// relay's input); EMT, the DFT front end's estimate at each processing instant with a
/// valid one. Then the relay's state columns, as a replay's `measurements` table.
fn measurements(sc: &Scenario, r: &RunResult) -> Table {
    let tr = &r.trace;
    let (times, pre, z) = match sc.fidelity {
        Fidelity::Phasor => (
            tr.t.clone(),
            pre_switching(&tr.t),
            (0..tr.len())
                .map(|k| impedance(tr.v_b[k], tr.i_line[k]))
                .collect::<Vec<_>>(),
        ),
        Fidelity::Emt => (
            r.relay.estimated.iter().map(|(t, _)| *t).collect(),
            Vec::new(),
            r.relay.estimated.iter().map(|(_, z)| Some(*z)).collect(),
        ),
    };
    let mut t = Table::default();
    t.push("t_s", Column::F64(times.clone()));
    push_relay_columns(&mut t, &times, &pre, &z, &r.relay.events);
    t
}

#[pymethods]
impl PyRun {
    fn summary(&self, py: Python<'_>) -> PyResult<PyObject> {
        json_to_py(py, &self.result.summary)
    }

    #[getter]
    fn verdict(&self) -> &'static str {
        self.result.verdict.as_str()
    }

    #[getter]
    fn ground_truth(&self) -> &'static str {
        self.result.truth.as_str()
    }

    #[getter]
    fn name(&self) -> &str {
        &self.scenario().name
    }

    #[getter]
    fn strategy(&self) -> &'static str {
        self.scenario().strategy().name()
    }

    #[getter]
    fn fidelity(&self) -> &'static str {
        self.scenario().fidelity.name()
    }

    fn trace_columns(&self, py: Python<'_>) -> PyResult<Py<PyList>> {
        let t = py.allow_threads(|| run_trace_columns(self.scenario(), &self.result));
        crate::convert::trace_columns(py, t)
    }

    fn events_columns(&self, py: Python<'_>) -> PyResult<Py<PyList>> {
        columns(py, events_table(&self.result.relay.events))
    }

    /// Every scheme judged: `(scheme, verdict, events columns)`, the relay's own first.
    fn schemes(&self, py: Python<'_>) -> PyResult<Py<PyList>> {
        let out = PyList::empty(py);
        for s in &self.result.schemes {
            out.append((
                s.scheme.name(),
                s.verdict.as_str(),
                columns(py, events_table(&s.relay.events))?,
            ))?;
        }
        Ok(out.unbind())
    }

    fn measurement_columns(&self, py: Python<'_>) -> PyResult<Py<PyList>> {
        let t = py.allow_threads(|| measurements(self.scenario(), &self.result));
        columns(py, t)
    }

    fn relay_characteristics(&self, py: Python<'_>) -> PyResult<Py<PyList>> {
        relay_characteristics(py, &self.scenario().relay)
    }
}

/// Run `scenario` (the GIL released while it runs).
#[pyfunction]
pub fn run_scenario(py: Python<'_>, scenario: Py<PyScenario>) -> PyResult<PyRun> {
    let sc = scenario.get();
    let result = py
        .allow_threads(|| run(&sc.inner))
        .map_err(|e| study_error(py, &e, &sc.overrides))?;
    Ok(PyRun { scenario, result })
}

/// For the overhead benchmark (`bench/overhead.py`): the seconds of each of `repeats` calls
/// of the Rust API `gfmswing_study::run::run` on `scenario`, timed in Rust (no Python in
/// the loop), and the same with `run_trace_table` (the work `Result.trace` adds). What was
/// built is dropped after the clock stops, as the benchmark's Python side does.
#[pyfunction]
pub fn rust_run_seconds(
    py: Python<'_>,
    scenario: &PyScenario,
    repeats: usize,
) -> PyResult<(Vec<f64>, Vec<f64>)> {
    let sc = &scenario.inner;
    py.allow_threads(|| {
        let mut plain = Vec::with_capacity(repeats);
        let mut with_table = Vec::with_capacity(repeats);
        for _ in 0..repeats {
            let t0 = Instant::now();
            let r = run(sc)?;
            plain.push(t0.elapsed().as_secs_f64());
            drop(r);
            let t0 = Instant::now();
            let r = run(sc)?;
            let table = run_trace_table(sc, &r);
            with_table.push(t0.elapsed().as_secs_f64());
            drop((table, r));
        }
        Ok((plain, with_table))
    })
    .map_err(|e| study_error(py, &e, &scenario.overrides))
}

/// The phasor engine alone, without the study's validation (`check_fixed_step` refuses
/// every input known to make the engine stop): the number of trace rows. For the tests of
/// the `SimulationError` path, which a validated run cannot reach (as
/// `crates/cli/tests/folders.rs` runs the engine directly for `incomplete.json`).
#[pyfunction]
pub fn engine_rows_unchecked(py: Python<'_>, scenario: &PyScenario) -> PyResult<usize> {
    let sc = &scenario.inner;
    py.allow_threads(|| gfmswing_sim::run_phasor(&sc.system, &sc.events, &sc.solver))
        .map(|t| t.len())
        .map_err(|e| study_error(py, &gfmswing_study::StudyError::Sim(e), &[]))
}
