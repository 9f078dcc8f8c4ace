//! The figures of one run: δ(t) with the relay's decisions, the phase portrait, and the R-X
//! trajectory over the relay's characteristics and the closed-form theory.

use std::path::Path;

use crate::ReportError;
use gfmswing_relay::{Element, EventKind};
use gfmswing_study::run::RunResult;
use gfmswing_study::scenario::Scenario;
use num_complex::Complex64;

use crate::figures::{include_points, rx_figure, strategy_color, BLACK, ORANGE, PURPLE, RED, TEAL};
use crate::plot::{write_figure, Figure, Line, Marker, VLine};

/// The stems of a run's figures (each written as `.svg` and `.png`).
pub const FIGURES: [&str; 3] = ["delta", "phase", "rx"];

/// The file names of a run's figures.
pub fn figure_files() -> Vec<String> {
    FIGURES
        .iter()
        .flat_map(|s| [format!("{s}.svg"), format!("{s}.png")])
        .collect()
}

/// Write the run's figures (`delta`, `phase`, `rx` as SVG and PNG) into `out`.
pub fn write_run_figures(sc: &Scenario, r: &RunResult, out: &Path) -> Result<(), ReportError> {
    for (stem, fig) in figures(sc, r) {
        write_figure(out, stem, &fig)?;
    }
    Ok(())
}

/// The run's figures: δ(t), the phase portrait, and the R-X trajectory over theory.
pub fn figures(sc: &Scenario, r: &RunResult) -> Vec<(&'static str, Figure)> {
    let tr = &r.trace;
    let color = strategy_color(sc.strategy());
    let mut delta = Figure::new(format!("{}: power angle", sc.name), "t (s)", "δ (deg)");
    delta.lines.push(Line::new(
        "δ(t)",
        tr.t.iter()
            .zip(&tr.delta)
            .map(|(t, d)| (*t, d.to_degrees()))
            .collect(),
        color,
    ));
    delta.fit_ranges(0.05);
    let time_marks: Vec<(f64, String, plotters::style::RGBColor)> = r
        .relay
        .events
        .iter()
        .filter(|e| e.element == Element::Psb || e.event == EventKind::Trip)
        .map(|e| {
            (
                e.t_s,
                format!("{} {}", e.element, e.event.label()),
                match e.element {
                    Element::Ost => RED,
                    Element::Psb => PURPLE,
                    Element::Zone(_) | Element::Region(_) | Element::Psd => ORANGE,
                },
            )
        })
        .collect();
    for (t, label, c) in time_marks.iter().take(24) {
        delta.vlines.push(VLine {
            x: *t,
            label: label.clone(),
            color: *c,
        });
    }
    let mut phase = Figure::new(format!("{}: phase portrait", sc.name), "δ (deg)", "Δω (pu)");
    phase.lines.push(
        Line::new(
            "trajectory",
            tr.delta
                .iter()
                .zip(&tr.dw)
                .map(|(d, w)| (d.to_degrees(), *w))
                .collect(),
            color,
        )
        .with_times(tr.t.clone()),
    );
    phase.fit_ranges(0.08);
    if let Some(m) = tr.delta.first() {
        phase.markers.push(Marker {
            label: "start".into(),
            at: (m.to_degrees(), 0.0),
            color: BLACK,
            dot: true,
        });
    }
    let mut rx = rx_figure(
        &format!("{}: apparent impedance at bus B", sc.name),
        &sc.relay,
    );
    let pts = crate::overlay::theory_curve(sc);
    let mut tl = Line::new("quasi-static theory", pts, TEAL);
    tl.dashed = true;
    rx.lines.push(tl);
    let rows: Vec<usize> = (0..tr.len()).filter(|&k| !tr.faulted[k]).collect();
    let sim: Vec<(f64, f64)> = rows
        .iter()
        .map(|&k| tr.z_app(k))
        .map(|z: Complex64| (z.re, z.im))
        .collect();
    include_points(&mut rx, &sim, 1.4);
    rx.lines.push(
        Line::new(format!("simulated ({})", sc.fidelity.name()), sim, color)
            .with_times(rows.iter().map(|&k| tr.t[k]).collect()),
    );
    if !r.relay.estimated.is_empty() {
        let est: Vec<(f64, f64)> = r
            .relay
            .estimated
            .iter()
            .map(|(_, z)| (z.re, z.im))
            .collect();
        let mut l = Line::new("relay estimate (DFT)", est, ORANGE);
        l.width = 1;
        rx.lines.push(l);
    }
    // Blinder crossings and relay activity, at the simulated trajectory.
    crate::figures::mark_relay_events(&mut rx, &r.relay.events, |t| {
        let k = tr.t.iter().rposition(|x| *x <= t)?;
        let z = tr.z_app(k);
        Some((z.re, z.im))
    });
    vec![("delta", delta), ("phase", phase), ("rx", rx)]
}
