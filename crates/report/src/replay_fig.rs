//! The R-X figure of a COMTRADE replay.

use std::path::Path;

use gfmswing_store::comtrade_io::ReplayResult;

use crate::figures::{include_points, rx_figure, BLUE};
use crate::plot::{Figure, Line};

/// At most this many trajectory points are drawn (a long record is thinned first by
/// distance, then by stride).
pub const MAX_PLOT_POINTS: usize = 40_000;

/// Keep a point when it lies at least `min_step` from the last kept one; then, if still too
/// many, every k-th.
fn thin(points: &[(f64, f64)], min_step: f64) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::new();
    for &p in points {
        match out.last() {
            Some(&q) if ((p.0 - q.0).powi(2) + (p.1 - q.1).powi(2)).sqrt() < min_step => {}
            _ => out.push(p),
        }
    }
    if out.len() > MAX_PLOT_POINTS {
        let k = out.len().div_ceil(MAX_PLOT_POINTS);
        out = out.into_iter().step_by(k).collect();
    }
    out
}

/// The R-X plane of a replay: the relay's characteristics, the impedance its front end
/// estimated, blinder crossings, and PSB/trip instants labelled.
pub fn replay_rx_figure(record: &Path, r: &ReplayResult) -> Figure {
    let name = record
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let mut rx = rx_figure(&format!("{name}: impedance seen by the relay"), &r.settings);
    let pts: Vec<(f64, f64)> = r
        .relay
        .estimated
        .iter()
        .filter(|(_, z)| z.re.is_finite() && z.im.is_finite())
        .map(|(_, z)| (z.re, z.im))
        .collect();
    include_points(&mut rx, &pts, 1.4);
    let span = (rx.x_range.1 - rx.x_range.0).hypot(rx.y_range.1 - rx.y_range.0);
    let drawn = thin(&pts, span * 1e-3);
    rx.lines
        .push(Line::new("relay estimate (replay)", drawn, BLUE));
    let at = |t: f64| -> Option<(f64, f64)> {
        let k = r.relay.estimated.partition_point(|(te, _)| *te <= t + 1e-9);
        r.relay
            .estimated
            .get(k.checked_sub(1)?)
            .map(|(_, z)| (z.re, z.im))
    };
    crate::figures::mark_relay_events(&mut rx, &r.relay.events, at);
    rx.notes = replay_notes(r);
    rx
}

/// At most this many warnings are written into the figure (all are in summary.json).
pub const MAX_NOTES: usize = 6;

/// The figure's notes: the verdict's reliability, then the warnings.
pub fn replay_notes(r: &ReplayResult) -> Vec<String> {
    let mut notes = Vec::new();
    if r.warnings.is_empty() {
        return notes;
    }
    notes.push(format!(
        "{}{} warning{} (summary.json lists them):",
        if r.reliable {
            ""
        } else {
            "VERDICT UNRELIABLE. "
        },
        r.warnings.len(),
        if r.warnings.len() == 1 { "" } else { "s" }
    ));
    // The file is the figure's own: leave its path out.
    let short = |w: String| -> String {
        let file = r.summary["record"].as_str().unwrap_or("");
        w.strip_prefix(file)
            .map_or(w.clone(), |x| x.trim_start_matches(':').trim().to_string())
    };
    let mut ws: Vec<_> = r.warnings.iter().collect();
    ws.sort_by_key(|w| !w.makes_unreliable());
    for w in ws.iter().take(MAX_NOTES) {
        notes.push(short(w.to_string()));
    }
    if r.warnings.len() > MAX_NOTES {
        notes.push(format!("… and {} more", r.warnings.len() - MAX_NOTES));
    }
    notes
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The figure says when the verdict is unreliable, and why, without the record's path.
    #[test]
    fn notes_carry_the_warnings() {
        let rec =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../comtrade/tests/corpus/gen_6kv.cfg");
        let r = gfmswing_store::comtrade_io::replay_inputs(&rec, None, None, &[]).unwrap();
        let notes = replay_notes(&r);
        assert!(
            notes[0].starts_with("VERDICT UNRELIABLE. 2 warnings"),
            "{notes:?}"
        );
        assert!(
            notes[1].starts_with("pre-fault voltage 0.015 pu"),
            "{notes:?}"
        );
        assert!(notes[1].contains("did you mean base_kv = 6?"), "{notes:?}");
        assert_eq!(replay_rx_figure(&rec, &r).notes, notes);
        let ok =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../comtrade/tests/corpus/hv_bus_rst.cfg");
        let opts = gfmswing_store::comtrade_io::ReplayOptions {
            base_kv: Some(gfmswing_store::comtrade_io::BaseKv::Kv(220.0)),
            ..Default::default()
        };
        let r =
            gfmswing_store::comtrade_io::replay_inputs_with(&ok, None, None, &[], &opts).unwrap();
        assert!(replay_notes(&r).is_empty());
    }

    #[test]
    fn thinning_keeps_ends_and_bounds_count() {
        let pts: Vec<(f64, f64)> = (0..200_000).map(|k| (k as f64 * 1e-3, 0.0)).collect();
        let t = thin(&pts, 0.0015);
        assert!(t.len() <= MAX_PLOT_POINTS);
        assert_eq!(t[0], (0.0, 0.0));
        let t = thin(&pts, 10.0);
        assert_eq!(t.len(), 20);
    }
}
