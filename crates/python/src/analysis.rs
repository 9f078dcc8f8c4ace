//! `gfmswing.theory` and `gfmswing.margin`: the closed forms and the bisection.

use gfmswing_model::{LimiterKind, Strategy};
use gfmswing_study::margin::{default_bounds, default_tol, margin_with, Criterion};
use gfmswing_study::table::{Column, Table};
use gfmswing_study::theory::{blinder_crossings, TheoryInputs};
use gfmswing_theory::{critical, equilibria, p_max};
use pyo3::prelude::*;
use pyo3::types::PyList;
use serde_json::json;

use crate::convert::{columns, json_to_py};
use crate::errors::{config_error, study_error};
use crate::scenario::{relay_characteristics, PyScenario};

/// δ grid of the tables: 0.5° steps over (0°, 360°), the singular ends left out (as
/// `gfmswing theory`'s `trajectory.csv`).
fn grid() -> impl Iterator<Item = f64> {
    (1..720).map(|k| k as f64 * 0.5)
}

fn bad_strategy(py: Python<'_>, name: &str) -> PyErr {
    let mut names: Vec<&str> = LimiterKind::ALL.iter().map(|k| k.name()).collect();
    names.push("sg");
    config_error(
        py,
        &gfmswing_params::ConfigError::OutOfRange {
            origin: gfmswing_params::Origin::Override,
            field: "strategies".into(),
            value: format!("\"{name}\""),
            allowed: format!("one of {}", names.join(", ")),
        },
        &[],
    )
}

/// The closed-form theory: `(trajectory columns, critical dict, relay characteristics)`.
/// The table has `strategy, delta_deg, i_pu, r_pu, x_pu, p_pu` on a 0.5° grid for each
/// strategy; the dict the critical angles and, per strategy, P_max, the equilibria at
/// `controls.p0_pu` and the blinder crossings.
#[pyfunction]
#[pyo3(signature = (scenario = None, strategies = None))]
pub fn theory_native(
    py: Python<'_>,
    scenario: Option<&PyScenario>,
    strategies: Option<Vec<String>>,
) -> PyResult<(Py<PyList>, PyObject, Py<PyList>)> {
    let inp = match scenario {
        Some(s) => TheoryInputs::from_scenario(&s.inner, None),
        None => TheoryInputs::load(None, None),
    }
    .map_err(|e| study_error(py, &e, &[]))?;
    let list: Vec<Strategy> = match strategies {
        None => Strategy::PAPER.to_vec(),
        Some(v) => v
            .iter()
            .map(|n| Strategy::parse(n).ok_or_else(|| bad_strategy(py, n)))
            .collect::<PyResult<_>>()?,
    };
    let sys = &inp.system;
    let p0 = sys.apcl.p0_pu;
    let var = inp.limiter(LimiterKind::Variable);
    let (mut names, mut ds, mut is, mut rs, mut xs, mut ps) =
        (vec![], vec![], vec![], vec![], vec![], vec![]);
    let mut per = serde_json::Map::new();
    for s in &list {
        let t = inp.trajectory(*s);
        for d in grid() {
            let p = t.point(d.to_radians());
            names.push(s.name().to_string());
            ds.push(d);
            is.push(p.i.norm());
            rs.push(p.z_app.re);
            xs.push(p.z_app.im);
            ps.push(p.p);
        }
        let (pm, dm) = p_max(&t);
        let eq = equilibria(&t, p0);
        let stable = eq.iter().find(|e| e.stable).map(|e| e.delta.to_degrees());
        per.insert(
            s.name().into(),
            json!({
                "p_max_pu": pm,
                "p_max_delta_deg": dm.to_degrees(),
                "stable_equilibrium_deg": stable,
                "equilibria": eq.iter().map(|e| json!({"delta_deg": e.delta.to_degrees(), "stable": e.stable})).collect::<Vec<_>>(),
                "blinder_crossings_deg": blinder_crossings(&t, &inp.relay),
            }),
        );
    }
    let critical = json!({
        "line_reading": sys.reading.name(),
        "relay_settings": inp.relay_source,
        "delta_th_deg": critical::delta_th(&sys.with_limiter(var)).map(f64::to_degrees),
        "delta_lim_deg": critical::delta_lim(&sys.with_limiter(var)).map(f64::to_degrees),
        "z_sigma_pu": sys.network.z_sigma().norm(),
        "phi_deg": sys.network.z_sigma().arg().to_degrees(),
        "e_ref_pu": sys.e_ref_pu,
        "v_grid_pu": sys.network.v_grid,
        "i_th_pu": inp.limiters.i_th,
        "i_max_pu": inp.limiters.i_max,
        "p0_pu": p0,
        "strategies": per,
    });
    let mut t = Table::default();
    t.push("strategy", Column::Text(names));
    t.push("delta_deg", Column::F64(ds));
    t.push("i_pu", Column::F64(is));
    t.push("r_pu", Column::F64(rs));
    t.push("x_pu", Column::F64(xs));
    t.push("p_pu", Column::F64(ps));
    Ok((
        columns(py, t)?,
        json_to_py(py, &critical)?,
        relay_characteristics(py, &inp.relay)?,
    ))
}

/// The stability margin of `field` on `scenario` by bisection (`gfmswing margin`): the
/// result as a dict (`MarginResult::to_json`).
#[pyfunction]
#[pyo3(signature = (scenario, field, lo = None, hi = None, tol = None, criterion = "stable"))]
pub fn margin_native(
    py: Python<'_>,
    scenario: &PyScenario,
    field: &str,
    lo: Option<f64>,
    hi: Option<f64>,
    tol: Option<f64>,
    criterion: &str,
) -> PyResult<PyObject> {
    let Some(crit) = Criterion::parse(criterion) else {
        return Err(config_error(
            py,
            &gfmswing_params::ConfigError::OutOfRange {
                origin: gfmswing_params::Origin::Override,
                field: "criterion".into(),
                value: format!("\"{criterion}\""),
                allowed: "one of stable, no_pole_slip".into(),
            },
            &[],
        ));
    };
    let sc = &scenario.inner;
    let m = py
        .allow_threads(|| {
            let (lo, hi) = default_bounds(sc, field, lo, hi)?;
            let tol = tol.unwrap_or_else(|| default_tol(lo, hi));
            margin_with(sc, field, lo, hi, tol, crit)
        })
        .map_err(|e| study_error(py, &e, &[]))?;
    json_to_py(py, &m.to_json())
}
