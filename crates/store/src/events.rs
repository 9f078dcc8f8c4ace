//! The relay's event logs: `events.csv` (the relay's own scheme) and, when several schemes
//! are judged, one `events_<scheme>.csv` each.

use std::path::Path;

use gfmswing_relay::{events_csv, RelayOutcome, SchemeKind};

use crate::{atomic_write, StoreError};

/// The event-log file of a scheme when several are judged: `events_<scheme>.csv`.
pub fn scheme_events_file(scheme: SchemeKind) -> String {
    format!("events_{}.csv", scheme.name())
}

/// With several schemes, each one's `events_<scheme>.csv`; the files of schemes not judged
/// now (left by an earlier run into the same folder) are removed, so the folder agrees with
/// `summary.json`.
pub fn write_scheme_events(
    out: &Path,
    runs: &[(SchemeKind, &RelayOutcome)],
) -> Result<(), StoreError> {
    for k in SchemeKind::ALL {
        let path = out.join(scheme_events_file(k));
        match runs.iter().find(|(s, _)| *s == k) {
            Some((_, o)) if runs.len() > 1 => {
                atomic_write(&path, events_csv(&o.events).as_bytes())?;
            }
            _ if path.exists() => {
                std::fs::remove_file(&path).map_err(|e| StoreError::io(&path, e))?;
            }
            _ => {}
        }
    }
    Ok(())
}
