//! Overlays: several runs on one R-X plane (with the relay's characteristics and each run's
//! closed-form trajectory), one δ(t) plot and one phase portrait — the paper's Figs. 12–15
//! as a reader compares the strategies. Used by the report, by `reproduce` (files under
//! `overlays/`) and by `gfmswing compare`.

use std::path::Path;

use gfmswing_relay::{RelayEvent, RelaySettings};
use gfmswing_study::run::{theory_of, RunResult};
use gfmswing_study::scenario::Scenario;
use plotters::style::RGBColor;

use crate::figures::{event_marks, include_points, rx_figure, strategy_color, CATEGORY};
use crate::plot::{write_figure, Figure, Line, Marker};
use crate::ReportError;

/// One run as an overlay draws it: plain columns, so runs read back from files
/// (`gfmswing compare`) and runs in memory are drawn alike.
#[derive(Debug, Clone)]
pub struct OverlayRun {
    /// The legend name ("adaptive VI", or the run folder's name).
    pub label: String,
    pub color: RGBColor,
    pub t: Vec<f64>,
    pub delta_deg: Vec<f64>,
    /// Δω (pu).
    pub dw_pu: Vec<f64>,
    /// Apparent impedance at the relay (R, X in pu), one per row.
    pub z: Vec<(f64, f64)>,
    /// Rows inside a fault (left out of the R-X trajectory: the fault impedance is not a
    /// swing).
    pub faulted: Vec<bool>,
    pub events: Vec<RelayEvent>,
    /// The closed-form R-X trajectory of the run's strategy (eq. 13/22/24), if known.
    pub theory: Option<Vec<(f64, f64)>>,
}

/// The closed-form R-X trajectory of a scenario's strategy, δ over (0°, 360°) in 0.25° steps.
pub fn theory_curve(sc: &Scenario) -> Vec<(f64, f64)> {
    let th = theory_of(sc);
    (1..1440)
        .map(|k| {
            let z = th.point((k as f64 * 0.25).to_radians()).z_app;
            (z.re, z.im)
        })
        .collect()
}

impl OverlayRun {
    /// A run in memory, labelled with its strategy, in the strategy's colour.
    pub fn of(sc: &Scenario, r: &RunResult) -> OverlayRun {
        let tr = &r.trace;
        let theory = theory_curve(sc);
        OverlayRun {
            label: sc.strategy().label().to_string(),
            color: strategy_color(sc.strategy()),
            t: tr.t.clone(),
            delta_deg: tr.delta.iter().map(|d| d.to_degrees()).collect(),
            dw_pu: tr.dw.clone(),
            z: (0..tr.len())
                .map(|k| {
                    let z = tr.z_app(k);
                    (z.re, z.im)
                })
                .collect(),
            faulted: tr.faulted.clone(),
            events: r.relay.events.clone(),
            theory: Some(theory),
        }
    }
}

/// The overlay figures `rx`, `delta` and `phase` of `runs`, titled `title`, on the relay
/// characteristics of `relay`. Relay activity (PSB changes, trips) is marked on each R-X
/// trajectory with numbers listed in the figure's notes ("adaptive VI 2: 8.412 s PSB on").
pub fn overlay_figures(
    title: &str,
    relay: &RelaySettings,
    runs: &[OverlayRun],
) -> Vec<(&'static str, Figure)> {
    let mut rx = rx_figure(&format!("{title}: apparent impedance at bus B"), relay);
    let mut delta = Figure::new(format!("{title}: power angle"), "t (s)", "δ (deg)");
    let mut phase = Figure::new(format!("{title}: phase portrait"), "δ (deg)", "Δω (pu)");
    for run in runs {
        if let Some(th) = &run.theory {
            rx.lines.push(Line::plain(th.clone(), run.color, 1, true));
        }
        let rows: Vec<usize> = (0..run.z.len()).filter(|&k| !run.faulted[k]).collect();
        let sim: Vec<(f64, f64)> = rows.iter().map(|&k| run.z[k]).collect();
        include_points(&mut rx, &sim, 1.4);
        let label = match run.theory {
            Some(_) => format!("{} (its theory dashed)", run.label),
            None => run.label.clone(),
        };
        rx.lines.push(
            Line::new(label, sim, run.color).with_times(rows.iter().map(|&k| run.t[k]).collect()),
        );
        delta.lines.push(Line::new(
            run.label.clone(),
            run.t
                .iter()
                .copied()
                .zip(run.delta_deg.iter().copied())
                .collect(),
            run.color,
        ));
        phase.lines.push(
            Line::new(
                run.label.clone(),
                run.delta_deg
                    .iter()
                    .copied()
                    .zip(run.dw_pu.iter().copied())
                    .collect(),
                run.color,
            )
            .with_times(run.t.clone()),
        );
        for (n, (t, label)) in event_marks(&run.events).into_iter().take(6).enumerate() {
            let Some(k) = rows.iter().rposition(|&k| run.t[k] <= t) else {
                continue;
            };
            rx.markers.push(Marker {
                label: (n + 1).to_string(),
                at: run.z[rows[k]],
                color: run.color,
                dot: true,
            });
            rx.notes
                .push(format!("{} {}: {t:.3} s  {label}", run.label, n + 1));
        }
    }
    delta.fit_ranges(0.05);
    phase.fit_ranges(0.06);
    // A pole-slipping run runs off to the right: keep two turns in view.
    let d0 = runs
        .iter()
        .filter_map(|r| r.delta_deg.first())
        .fold(f64::INFINITY, |a, b| a.min(*b));
    if phase.x_range.1 > d0 + 720.0 {
        phase.x_range.1 = d0 + 720.0;
    }
    vec![("rx", rx), ("delta", delta), ("phase", phase)]
}

/// Write the overlay figures into `dir` as `{stem}-rx`, `{stem}-delta`, `{stem}-phase`
/// (`.svg` and `.png`).
pub fn write_overlay(
    dir: &Path,
    stem: &str,
    title: &str,
    relay: &RelaySettings,
    runs: &[OverlayRun],
) -> Result<(), ReportError> {
    for (kind, fig) in overlay_figures(title, relay, runs) {
        write_figure(dir, &format!("{stem}-{kind}"), &fig)?;
    }
    Ok(())
}

/// The paper's comparisons: (file stem, title, cases), one overlay per fidelity.
pub const PAPER_OVERLAYS: [(&str, &str, [&str; 3]); 5] = [
    (
        "case-a",
        "Case A",
        ["case-a-none", "case-a-variable", "case-a-adaptive"],
    ),
    (
        "case-b",
        "Case B",
        ["case-b-none", "case-b-variable", "case-b-adaptive"],
    ),
    ("case-c", "Case C", ["case-c1", "case-c2", "case-c3"]),
    (
        "case-e1",
        "Case E-I",
        ["case-e1-none", "case-e1-variable", "case-e1-adaptive"],
    ),
    (
        "case-e2",
        "Case E-II",
        ["case-e2-none", "case-e2-variable", "case-e2-adaptive"],
    ),
];

/// The overlay runs of `cases` at `fidelity` from a reproduction (runs that failed are left
/// out), with the relay settings of the first. Case C's runs differ in H and D_p as well as
/// in strategy, so their labels name the case too.
pub fn paper_overlay(
    rep: &gfmswing_study::reproduce::Reproduction,
    cases: &[&str],
    fidelity: gfmswing_study::Fidelity,
) -> Option<(RelaySettings, Vec<OverlayRun>)> {
    let mut relay = None;
    let mut runs = Vec::new();
    for c in cases {
        let Some(done) = rep.find(c, fidelity) else {
            continue;
        };
        let Ok(r) = &done.result else {
            continue;
        };
        relay.get_or_insert_with(|| done.scenario.relay.clone());
        let mut o = OverlayRun::of(&done.scenario, r);
        if c.starts_with("case-c") {
            o.label = format!(
                "{} ({})",
                c.trim_start_matches("case-").to_uppercase(),
                o.label
            );
        }
        runs.push(o);
    }
    Some((relay?, runs))
}

/// A run read back from its folder (`gfmswing compare`), labelled `name (strategy)`.
pub fn from_saved(s: &gfmswing_store::saved_run::SavedRun) -> OverlayRun {
    let sc = &s.scenario;
    OverlayRun {
        label: format!("{} ({})", sc.name, sc.strategy().label()),
        color: strategy_color(sc.strategy()),
        t: s.t.clone(),
        delta_deg: s.delta_deg.clone(),
        dw_pu: s.dw_pu.clone(),
        z: s.r_pu.iter().copied().zip(s.x_pu.iter().copied()).collect(),
        faulted: s.faulted.clone(),
        events: s.events.clone(),
        theory: Some(theory_curve(sc)),
    }
}

/// Give runs that would share a colour distinct ones (in order), so every run can be told
/// apart.
pub fn distinct_colors(runs: &mut [OverlayRun]) {
    let mut used: Vec<RGBColor> = Vec::new();
    for r in runs.iter_mut() {
        if used.contains(&r.color) {
            if let Some(c) = CATEGORY.iter().find(|c| !used.contains(c)) {
                r.color = *c;
            }
        }
        used.push(r.color);
    }
}
