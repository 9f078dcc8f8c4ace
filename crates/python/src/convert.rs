//! Values between Rust and Python: tables as columns (NumPy arrays handed over without a
//! copy), JSON as Python objects, Python values as TOML (scenario dicts, overrides).

use gfmswing_store::relay_columns::{DictText, TraceColumn};
use gfmswing_study::table::{Column, Table};
use numpy::PyArray1;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use serde_json::Value as Json;

/// A table as a list of `(name, kind, values, extra)`: `kind` is `f64`, `i64`, `bool` or
/// `str`; `values` a NumPy array (the column's own buffer, moved, not copied; for `str`, the
/// `int32` codes into `extra`, the list of distinct texts, `-1` for an empty text, which is
/// missing as in the Parquet files); for the other kinds `extra` is a boolean NumPy array
/// (true where the value is missing) for integer and boolean columns with missing values,
/// else `None`. The Python side (`gfmswing._frames`) turns this into a DataFrame or an
/// Arrow table.
pub fn columns(py: Python<'_>, table: Table) -> PyResult<Py<PyList>> {
    trace_columns(
        py,
        table
            .columns
            .into_iter()
            .map(|(n, c)| (n, TraceColumn::Plain(c)))
            .collect(),
    )
}

/// [`columns`] of columns whose text may come dictionary-encoded already (a run's trace,
/// `gfmswing_store::run_files::run_trace_columns`): those go across as they are.
pub fn trace_columns(py: Python<'_>, cols: Vec<(String, TraceColumn)>) -> PyResult<Py<PyList>> {
    let out = PyList::empty(py);
    for (name, col) in cols {
        let item: Bound<'_, PyTuple> = match col {
            // Dictionary-encoded: few distinct texts (regions, sides, verdicts), so Python
            // makes one object per distinct text, not one per row.
            TraceColumn::Dict(d) => {
                (name, "str", PyArray1::from_vec(py, d.codes), d.cats).into_pyobject(py)?
            }
            TraceColumn::Plain(Column::Text(v)) => {
                let d = DictText::from_keys(&v, String::clone);
                (name, "str", PyArray1::from_vec(py, d.codes), d.cats).into_pyobject(py)?
            }
            TraceColumn::Plain(Column::F64(v)) => {
                (name, "f64", PyArray1::from_vec(py, v), py.None()).into_pyobject(py)?
            }
            TraceColumn::Plain(Column::I64(v)) => {
                let mask = v.iter().any(Option::is_none).then(|| {
                    PyArray1::from_vec(py, v.iter().map(Option::is_none).collect::<Vec<bool>>())
                });
                let vals: Vec<i64> = v.into_iter().map(|x| x.unwrap_or(0)).collect();
                (name, "i64", PyArray1::from_vec(py, vals), mask).into_pyobject(py)?
            }
            TraceColumn::Plain(Column::Bool(v)) => {
                let mask = v.iter().any(Option::is_none).then(|| {
                    PyArray1::from_vec(py, v.iter().map(Option::is_none).collect::<Vec<bool>>())
                });
                let vals: Vec<bool> = v.into_iter().map(|x| x.unwrap_or(false)).collect();
                (name, "bool", PyArray1::from_vec(py, vals), mask).into_pyobject(py)?
            }
        };
        out.append(item)?;
    }
    Ok(out.unbind())
}

/// JSON as plain Python objects (dict, list, float, int, str, bool, None).
pub fn json_to_py(py: Python<'_>, v: &Json) -> PyResult<PyObject> {
    Ok(match v {
        Json::Null => py.None(),
        Json::Bool(b) => PyBool::new(py, *b).to_owned().into_any().unbind(),
        Json::Number(n) => match (n.as_i64(), n.as_u64()) {
            (Some(i), _) => i.into_pyobject(py)?.into_any().unbind(),
            (None, Some(u)) => u.into_pyobject(py)?.into_any().unbind(),
            _ => PyFloat::new(py, n.as_f64().unwrap_or(f64::NAN))
                .into_any()
                .unbind(),
        },
        Json::String(s) => PyString::new(py, s).into_any().unbind(),
        Json::Array(a) => {
            let l = PyList::empty(py);
            for x in a {
                l.append(json_to_py(py, x)?)?;
            }
            l.into_any().unbind()
        }
        Json::Object(m) => {
            let d = PyDict::new(py);
            for (k, x) in m {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any().unbind()
        }
    })
}

/// A Python value as TOML: bool, int, float (and NumPy scalars), str, lists and tuples,
/// dicts (a dotted key `"limiter.kind"` is the nested table `limiter` → `kind`).
pub fn py_to_toml(obj: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    if let Ok(b) = obj.downcast::<PyBool>() {
        return Ok(toml::Value::Boolean(b.is_true()));
    }
    if obj.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(obj.extract::<i64>()?));
    }
    if let Ok(f) = obj.downcast::<PyFloat>() {
        return Ok(toml::Value::Float(f.value()));
    }
    if let Ok(s) = obj.downcast::<PyString>() {
        return Ok(toml::Value::String(s.to_cow()?.into_owned()));
    }
    if let Ok(d) = obj.downcast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, v) in d.iter() {
            let key: String = k.extract().map_err(|_| {
                PyTypeError::new_err(format!("a key must be a string, found {k:?}"))
            })?;
            insert_dotted(&mut t, &key, py_to_toml(&v)?)?;
        }
        return Ok(toml::Value::Table(t));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let items: Vec<Bound<'_, PyAny>> = obj.try_iter()?.collect::<PyResult<_>>()?;
        return Ok(toml::Value::Array(
            items.iter().map(py_to_toml).collect::<PyResult<_>>()?,
        ));
    }
    // NumPy scalars and other numbers: integers through __index__, reals through __float__.
    if obj.hasattr("__index__")? {
        return Ok(toml::Value::Integer(obj.extract::<i64>()?));
    }
    if let Ok(x) = obj.extract::<f64>() {
        return Ok(toml::Value::Float(x));
    }
    Err(PyTypeError::new_err(format!(
        "cannot use {} as a setting (bool, int, float, str, list or dict)",
        obj.get_type().name()?
    )))
}

fn insert_dotted(t: &mut toml::Table, key: &str, v: toml::Value) -> PyResult<()> {
    match key.split_once('.') {
        None => {
            match (t.get_mut(key), v) {
                (Some(toml::Value::Table(have)), toml::Value::Table(add)) => {
                    for (k, x) in add {
                        insert_dotted(have, &k, x)?;
                    }
                }
                (_, v) => {
                    t.insert(key.to_string(), v);
                }
            }
            Ok(())
        }
        Some((head, rest)) => {
            let e = t
                .entry(head.to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            match e {
                toml::Value::Table(inner) => insert_dotted(inner, rest, v),
                _ => Err(PyTypeError::new_err(format!(
                    "`{key}`: `{head}` is given both as a value and as a table"
                ))),
            }
        }
    }
}

/// A dict as TOML text.
pub fn dict_to_toml_text(d: &Bound<'_, PyDict>) -> PyResult<String> {
    match py_to_toml(d.as_any())? {
        toml::Value::Table(t) => toml::to_string(&t)
            .map_err(|e| PyTypeError::new_err(format!("cannot write the settings as TOML: {e}"))),
        _ => unreachable!("a dict is a table"),
    }
}

/// Keyword overrides as `--set path=value` pairs: the value in TOML syntax (a string
/// quoted), so it reads back exactly as the command line's `--set path=value` would.
pub fn overrides(kw: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<(String, String)>> {
    let Some(kw) = kw else {
        return Ok(Vec::new());
    };
    kw.iter()
        .map(|(k, v)| {
            let key: String = k.extract()?;
            let text = match py_to_toml(&v)? {
                toml::Value::Float(x) => float_text(x),
                other => other.to_string(),
            };
            Ok((key, text))
        })
        .collect()
}

/// A float in TOML syntax that reads back to the same bits (Rust's shortest round trip).
fn float_text(x: f64) -> String {
    if x.is_nan() {
        "nan".into()
    } else if x.is_infinite() {
        if x > 0.0 { "inf" } else { "-inf" }.into()
    } else {
        let s = format!("{x:?}");
        if s.contains(['.', 'e', 'E']) {
            s
        } else {
            format!("{s}.0")
        }
    }
}
