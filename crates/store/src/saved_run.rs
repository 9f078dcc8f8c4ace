//! A finished run read back from its folder (`summary.json`, `trace.parquet` or
//! `trace.csv`, `events.csv`), for `gfmswing compare`: the scenario it ran (rebuilt from the
//! summary's `scenario`, every value it used) and the columns an overlay draws.

use std::path::{Path, PathBuf};

use gfmswing_relay::RelayEvent;
use gfmswing_study::scenario::Scenario;
use gfmswing_study::table::{Column, Table};

use crate::{StoreError, TableIo};

/// What a run folder holds, as an overlay needs it.
#[derive(Debug, Clone)]
pub struct SavedRun {
    pub dir: PathBuf,
    pub scenario: Scenario,
    pub t: Vec<f64>,
    pub delta_deg: Vec<f64>,
    /// ω − ω0 (pu).
    pub dw_pu: Vec<f64>,
    pub r_pu: Vec<f64>,
    pub x_pu: Vec<f64>,
    pub faulted: Vec<bool>,
    pub events: Vec<RelayEvent>,
}

/// A run folder's file that is missing or not what `gfmswing run` writes: bad input.
fn bad(path: &Path, why: impl Into<String>) -> StoreError {
    StoreError::Input {
        path: path.to_path_buf(),
        source: std::io::Error::new(std::io::ErrorKind::InvalidData, why.into()),
    }
}

fn f64_col(t: &Table, name: &str, path: &Path) -> Result<Vec<f64>, StoreError> {
    match t.column(name) {
        Some(Column::F64(v)) => Ok(v.clone()),
        _ => Err(bad(path, format!("no float column `{name}`"))),
    }
}

/// Read the run in `dir` (written by `gfmswing run` or `reproduce`).
pub fn read_run(dir: &Path) -> Result<SavedRun, StoreError> {
    let sp = dir.join("summary.json");
    let text = gfmswing_params::read_text_limited(&sp).map_err(|source| StoreError::Input {
        path: sp.clone(),
        source,
    })?;
    let summary: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| bad(&sp, format!("not a run summary: {e}")))?;
    let sc_json = summary
        .get("scenario")
        .ok_or_else(|| bad(&sp, "no `scenario` (not written by gfmswing run)"))?;
    let toml_text =
        toml::to_string(sc_json).map_err(|e| bad(&sp, format!("scenario not readable: {e}")))?;
    let scenario = Scenario::from_text(&sp.display().to_string(), &toml_text, Some(dir), &[])
        .map_err(|e| bad(&sp, format!("scenario not valid: {e}")))?;
    let (pq, csv) = (dir.join("trace.parquet"), dir.join("trace.csv"));
    let (tp, table) = if pq.exists() {
        let bytes =
            gfmswing_params::read_limited(&pq, gfmswing_params::DATA_LIMIT).map_err(|source| {
                StoreError::Input {
                    path: pq.clone(),
                    source,
                }
            })?;
        let t = Table::from_parquet(bytes).map_err(|e| bad(&pq, e.to_string()))?;
        (pq, t)
    } else {
        return Err(bad(
            &pq,
            format!(
                "missing (a run folder has trace.parquet{})",
                if csv.exists() {
                    "; trace.csv alone is not read back"
                } else {
                    ""
                }
            ),
        ));
    };
    let omega0 = scenario.system.apcl.omega0_pu;
    let faulted = match table.column("faulted") {
        Some(Column::Bool(v)) => v.iter().map(|b| b.unwrap_or(false)).collect(),
        _ => return Err(bad(&tp, "no bool column `faulted`")),
    };
    let ep = dir.join("events.csv");
    let ev_text = gfmswing_params::read_text_limited(&ep).map_err(|source| StoreError::Input {
        path: ep.clone(),
        source,
    })?;
    let mut events = Vec::new();
    for (k, line) in ev_text.lines().enumerate().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let e = match f.as_slice() {
            [t, el, ev] => t
                .parse::<f64>()
                .ok()
                .and_then(|t| RelayEvent::from_names(t, el, ev)),
            _ => None,
        };
        events.push(e.ok_or_else(|| {
            bad(
                &ep,
                format!("line {}: not `t_s,element,event`: {line}", k + 1),
            )
        })?);
    }
    Ok(SavedRun {
        dir: dir.to_path_buf(),
        t: f64_col(&table, "t_s", &tp)?,
        delta_deg: f64_col(&table, "delta_deg", &tp)?,
        dw_pu: f64_col(&table, "omega_pu", &tp)?
            .into_iter()
            .map(|w| w - omega0)
            .collect(),
        r_pu: f64_col(&table, "r_pu", &tp)?,
        x_pu: f64_col(&table, "x_pu", &tp)?,
        faulted,
        events,
        scenario,
    })
}
