//! Figures of relays at a network's line ends (issue 19, docs/network-relays.md):
//!
//! * R-X small multiples ([`rx_multiples_figure`], [`write_rx_multiples`]): a grid of
//!   compact R-X panels, each the SMIB R-X figure of one relay ([`rx_figure`]: its Z1–Z3
//!   mho circles and OUT/MID/INN blinders) with the impedance it measured and its verdict in
//!   the panel's title;
//! * the one-line diagram ([`write_oneline`]): buses, branches (transformers dashed), a
//!   marker per relay at its bus's end of its branch coloured by verdict, the electrical
//!   centre highlighted. Buses go where the caller says, or where a deterministic stress
//!   layout of the graph distances puts them ([`layout`]).

use std::collections::{BTreeMap, HashMap, VecDeque};
use std::path::{Path, PathBuf};

use gfmswing_network::{BranchEnd, BranchId, BranchKind, Network};
use gfmswing_relay::RelaySettings;
use num_complex::Complex64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::figures::{include_points, rx_figure, BLACK, BLUE, BROWN, GREEN, GREY, ORANGE, RED};
use crate::plot::{
    clip_polyline, draw_line, draw_notes, draw_plot, drawing_svg, notes_height, wrap_notes,
    write_drawing, Drawing, Figure, Line, Marker, LEGEND_PX, MARGIN, TITLE_PX,
};
use crate::{DrawError, ReportError};

fn de(x: impl std::fmt::Display) -> DrawError {
    DrawError(x.to_string())
}

// ---------------------------------------------------------------------------------------
// Legends drawn outside the plots.

/// How a legend entry is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Swatch {
    /// A line sample, dashed or solid, of a width (px).
    Line {
        dashed: bool,
        width: u32,
    },
    Dot,
    Square,
}

/// One legend entry.
#[derive(Debug, Clone, PartialEq)]
pub struct LegendEntry {
    pub label: String,
    pub color: RGBColor,
    pub swatch: Swatch,
}

impl LegendEntry {
    fn new(label: impl Into<String>, color: RGBColor, swatch: Swatch) -> LegendEntry {
        LegendEntry {
            label: label.into(),
            color,
            swatch,
        }
    }
}

const LEGEND_ROW: i32 = LEGEND_PX as i32 + 10;

/// The width of an entry: swatch, gap, text (DejaVu Sans ≈ 0.56 em a character).
fn entry_width(e: &LegendEntry) -> i32 {
    34 + (e.label.chars().count() as f64 * LEGEND_PX as f64 * 0.56) as i32
}

/// Entries laid out left to right from `(x0, y0)` (the first row's centre line), wrapping
/// at `width`: their positions, and the height taken.
fn flow(entries: &[LegendEntry], x0: i32, y0: i32, width: i32) -> (Vec<(i32, i32)>, i32) {
    let (mut x, mut y) = (x0, y0);
    let mut at = Vec::new();
    for e in entries {
        let w = entry_width(e);
        if x > x0 && x + w > x0 + width {
            x = x0;
            y += LEGEND_ROW;
        }
        at.push((x, y));
        x += w + 22;
    }
    let h = if entries.is_empty() {
        0
    } else {
        y - y0 + LEGEND_ROW
    };
    (at, h)
}

fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
    x0: i32,
    y0: i32,
    width: i32,
) -> Result<(), DrawError>
where
    DB::ErrorType: 'static,
{
    let (at, _) = flow(entries, x0, y0, width);
    let font = TextStyle::from(("sans-serif", LEGEND_PX).into_font())
        .pos(Pos::new(HPos::Left, VPos::Center));
    for (e, &(x, y)) in entries.iter().zip(&at) {
        match e.swatch {
            Swatch::Line { dashed, width } => {
                let style = e.color.stroke_width(width.max(3));
                let pieces: &[(i32, i32)] = if dashed {
                    &[(0, 8), (14, 22)]
                } else {
                    &[(0, 22)]
                };
                for &(a, b) in pieces {
                    area.draw(&PathElement::new(vec![(x + a, y), (x + b, y)], style))
                        .map_err(de)?;
                }
            }
            Swatch::Dot => area
                .draw(&Circle::new((x + 11, y), 5, e.color.filled()))
                .map_err(de)?,
            Swatch::Square => {
                area.draw(&Rectangle::new(
                    [(x + 6, y - 5), (x + 16, y + 5)],
                    e.color.filled(),
                ))
                .map_err(de)?;
                area.draw(&Rectangle::new(
                    [(x + 6, y - 5), (x + 16, y + 5)],
                    BLACK.stroke_width(1),
                ))
                .map_err(de)?;
            }
        }
        area.draw(&Text::new(e.label.clone(), (x + 30, y), font.clone()))
            .map_err(de)?;
    }
    Ok(())
}

/// Height of a figure's title strip.
pub const TITLE_STRIP: u32 = 44;

fn draw_title<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    width: u32,
) -> Result<(), DrawError>
where
    DB::ErrorType: 'static,
{
    area.draw(&Text::new(
        title.to_string(),
        ((width / 2) as i32, (TITLE_STRIP / 2) as i32 + 2),
        TextStyle::from(("sans-serif", TITLE_PX).into_font())
            .pos(Pos::new(HPos::Center, VPos::Center)),
    ))
    .map_err(de)
}

// ---------------------------------------------------------------------------------------
// R-X small multiples.

/// One relay's panel: its id (`7-8#1`), settings, the impedance it measured at each instant
/// (`(t_s, Z)`; `None`: no measurement then, e.g. its breaker open — a gap in the line) and
/// its verdict (`trip_on_stable_swing`).
#[derive(Debug, Clone)]
pub struct RxPanel {
    pub id: String,
    pub settings: RelaySettings,
    pub z: Vec<(f64, Option<Complex64>)>,
    pub verdict: String,
}

/// At most this many panels are drawn (the first ones given; a note says how many were left
/// out).
pub const PANELS_MAX: usize = 16;
/// At most this many panels side by side.
pub const PANEL_COLUMNS: usize = 4;
/// The size of one panel (px).
pub const PANEL_SIZE: (u32, u32) = (440, 400);
/// A trajectory point further than this many times the relay-centred frame's half-size
/// from its centre does not widen a panel's axes (the line is clipped at the frame):
/// [`include_points`]'s cap, as on a SMIB run's R-X figure.
pub const PANEL_ZOOM_CAP: f64 = 1.4;

/// The R-X small multiples: compact panels in a grid, one legend under the grid, notes.
#[derive(Debug, Clone)]
pub struct RxMultiples {
    pub title: String,
    /// One compact [`Figure`] per drawn relay, in the order given, of [`PANEL_SIZE`].
    pub panels: Vec<Figure>,
    pub columns: usize,
    pub legend: Vec<LegendEntry>,
    pub notes: Vec<String>,
}

fn panel_points(p: &RxPanel) -> Vec<(f64, f64)> {
    p.z.iter()
        .map(|(_, z)| z.map_or((f64::NAN, f64::NAN), |z| (z.re, z.im)))
        .collect()
}

/// A relay's panel: [`rx_figure`] (unlabelled: the legend is shared) with the trajectory
/// and its start.
fn panel_figure(p: &RxPanel) -> Figure {
    let mut f = rx_figure(&format!("{} — {}", p.id, p.verdict), &p.settings);
    f.compact = true;
    f.size = PANEL_SIZE;
    let pts = panel_points(p);
    include_points(&mut f, &pts, PANEL_ZOOM_CAP);
    for l in &mut f.lines {
        l.label = None;
    }
    if let Some(&start) = pts.iter().find(|q| q.0.is_finite() && q.1.is_finite()) {
        f.markers.push(Marker {
            label: String::new(),
            at: start,
            color: BLACK,
            dot: true,
        });
    }
    f.lines.push(Line::plain(pts, BLUE, 2, false));
    f
}

/// The small multiples of `panels` (at most [`PANELS_MAX`], [`PANEL_COLUMNS`] a row).
pub fn rx_multiples_figure(title: &str, panels: &[RxPanel]) -> RxMultiples {
    let shown = &panels[..panels.len().min(PANELS_MAX)];
    let columns = shown.len().clamp(1, PANEL_COLUMNS);
    let mut legend: Vec<LegendEntry> = Vec::new();
    if let Some(p) = shown.first() {
        // The characteristics' legend entries of the SMIB R-X figure, without the reach
        // (each relay has its own).
        for l in rx_figure("", &p.settings).lines {
            if let Some(label) = l.label {
                let label = match label.find(" mho") {
                    Some(i) => label[..i + 4].to_string(),
                    None => label,
                };
                legend.push(LegendEntry::new(
                    label,
                    l.color,
                    Swatch::Line {
                        dashed: l.dashed,
                        width: l.width,
                    },
                ));
            }
        }
        legend.push(LegendEntry::new(
            "apparent impedance (gap: no measurement)",
            BLUE,
            Swatch::Line {
                dashed: false,
                width: 2,
            },
        ));
        legend.push(LegendEntry::new("start", BLACK, Swatch::Dot));
    }
    let mut notes = vec![format!(
        "Each panel: the relay's zones and blinders, the apparent impedance Z = V/I it measured, \
         its verdict in the title. Axes fit the relay's characteristics; impedance farther than \
         {PANEL_ZOOM_CAP}× their frame is clipped."
    )];
    if panels.is_empty() {
        notes.push("No relays.".into());
    }
    if panels.len() > shown.len() {
        notes.push(format!(
            "{} relays given: the first {} are drawn.",
            panels.len(),
            shown.len()
        ));
    }
    RxMultiples {
        title: title.to_string(),
        panels: shown.iter().map(panel_figure).collect(),
        columns,
        legend,
        notes,
    }
}

impl RxMultiples {
    fn rows(&self) -> usize {
        self.panels.len().div_ceil(self.columns).max(1)
    }
    fn width(&self) -> u32 {
        PANEL_SIZE.0 * self.columns.max(2) as u32
    }
    fn legend_height(&self) -> u32 {
        flow(&self.legend, 0, 0, self.width() as i32 - 2 * MARGIN as i32).1 as u32 + 8
    }
    fn note_lines(&self) -> Vec<String> {
        wrap_notes(&self.notes, self.width())
    }
}

impl Drawing for RxMultiples {
    fn pixels(&self) -> (u32, u32) {
        (
            self.width(),
            TITLE_STRIP
                + PANEL_SIZE.1 * self.rows() as u32
                + self.legend_height()
                + notes_height(&self.note_lines()),
        )
    }

    fn draw_on<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        svg: bool,
    ) -> Result<(), DrawError>
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE).map_err(de)?;
        let (w, _) = self.pixels();
        let (top, rest) = root.split_vertically(TITLE_STRIP);
        draw_title(&top, &self.title, w)?;
        let grid_w = PANEL_SIZE.0 * self.columns as u32;
        let (grid, rest) = rest.split_vertically(PANEL_SIZE.1 * self.rows() as u32);
        let (grid, _) = grid.split_horizontally(grid_w);
        let cells = grid.split_evenly((self.rows(), self.columns));
        for (fig, cell) in self.panels.iter().zip(&cells) {
            draw_plot(cell, fig, svg)?;
        }
        let (legend, notes) = rest.split_vertically(self.legend_height());
        draw_legend(
            &legend,
            &self.legend,
            MARGIN as i32,
            LEGEND_ROW / 2 + 4,
            w as i32 - 2 * MARGIN as i32,
        )?;
        draw_notes(&notes, &self.note_lines())?;
        root.present().map_err(de)
    }
}

/// Write the small multiples as `{stem}.svg` and `{stem}.png` in `dir` (each atomically);
/// returns the two paths.
pub fn write_rx_multiples(
    dir: &Path,
    stem: &str,
    title: &str,
    panels: &[RxPanel],
) -> Result<Vec<PathBuf>, ReportError> {
    write_drawing(dir, stem, &rx_multiples_figure(title, panels))
}

// ---------------------------------------------------------------------------------------
// Layout of the one-line diagram.

/// Graph distances (hops over in-service branches) between the buses, in `net.buses`
/// order; pairs in different islands get one more than the largest distance.
fn hop_distances(net: &Network) -> Vec<Vec<f64>> {
    let n = net.buses.len();
    let idx = net.bus_index();
    let mut adj: Vec<Vec<usize>> = vec![vec![]; n];
    for b in net.branches.iter().filter(|b| b.in_service) {
        if let (Some(&i), Some(&j)) = (idx.get(&b.id.from), idx.get(&b.id.to)) {
            if i != j && !adj[i].contains(&j) {
                adj[i].push(j);
                adj[j].push(i);
            }
        }
    }
    let mut d = vec![vec![f64::INFINITY; n]; n];
    for (s, row) in d.iter_mut().enumerate() {
        row[s] = 0.0;
        let mut q = VecDeque::from([s]);
        while let Some(u) = q.pop_front() {
            for &v in &adj[u] {
                if row[v].is_infinite() {
                    row[v] = row[u] + 1.0;
                    q.push_back(v);
                }
            }
        }
    }
    let far = d
        .iter()
        .flatten()
        .filter(|x| x.is_finite())
        .fold(0.0_f64, |a, &b| a.max(b))
        + 1.0;
    for x in d.iter_mut().flatten() {
        if x.is_infinite() {
            *x = far;
        }
    }
    d
}

/// The leading eigenvector of the symmetric `m` orthogonal to `against` (power iteration
/// from a fixed start, shifted so the largest eigenvalue dominates), with its eigenvalue.
fn leading_eigen(m: &[Vec<f64>], against: &[Vec<f64>], seed: f64) -> (Vec<f64>, f64) {
    let n = m.len();
    let shift = m
        .iter()
        .map(|r| r.iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let mut v: Vec<f64> = (0..n)
        .map(|i| ((i as f64 + 1.0) * seed).sin() + 0.01 * i as f64)
        .collect();
    let ortho = |v: &mut Vec<f64>| {
        for a in against {
            let d: f64 = v.iter().zip(a).map(|(x, y)| x * y).sum();
            for (x, y) in v.iter_mut().zip(a) {
                *x -= d * y;
            }
        }
        let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        if norm > 0.0 {
            v.iter_mut().for_each(|x| *x /= norm);
        }
    };
    ortho(&mut v);
    for _ in 0..500 {
        let mut w: Vec<f64> = (0..n)
            .map(|i| m[i].iter().zip(&v).map(|(a, b)| a * b).sum::<f64>() + shift * v[i])
            .collect();
        ortho(&mut w);
        v = w;
    }
    let lambda: f64 = (0..n)
        .map(|i| v[i] * m[i].iter().zip(&v).map(|(a, b)| a * b).sum::<f64>())
        .sum();
    (v, lambda)
}

/// A deterministic layout of the buses (bus number → position, in units of one hop):
/// stress majorisation (Gansner, Koren and North 2004: weights 1/d², localised updates) of
/// the graph distances over in-service branches, started from their classical
/// multidimensional scaling (the two leading eigenvectors of the double-centred squared
/// distances, by power iteration from a fixed vector), then rotated so its long axis is
/// horizontal. No randomness: one network always gives one picture.
pub fn layout(net: &Network) -> BTreeMap<u32, (f64, f64)> {
    let n = net.buses.len();
    let d = hop_distances(net);
    let mut x: Vec<(f64, f64)> = match n {
        0 => vec![],
        1 => vec![(0.0, 0.0)],
        _ => {
            // Classical MDS: B = −½ J D² J.
            let d2: Vec<Vec<f64>> = d
                .iter()
                .map(|r| r.iter().map(|x| x * x).collect())
                .collect();
            let row: Vec<f64> = d2
                .iter()
                .map(|r| r.iter().sum::<f64>() / n as f64)
                .collect();
            let all = row.iter().sum::<f64>() / n as f64;
            let b: Vec<Vec<f64>> = (0..n)
                .map(|i| {
                    (0..n)
                        .map(|j| -0.5 * (d2[i][j] - row[i] - row[j] + all))
                        .collect()
                })
                .collect();
            let (v1, l1) = leading_eigen(&b, &[], 0.7);
            let (v2, l2) = leading_eigen(&b, std::slice::from_ref(&v1), 1.3);
            let (s1, s2) = (l1.max(1e-9).sqrt(), l2.max(1e-9).sqrt());
            (0..n).map(|i| (v1[i] * s1, v2[i] * s2)).collect()
        }
    };
    // Stress majorisation, node by node.
    for _ in 0..600 {
        let mut moved = 0.0_f64;
        for i in 0..n {
            let (mut sx, mut sy, mut sw) = (0.0, 0.0, 0.0);
            for j in (0..n).filter(|&j| j != i) {
                let dij = d[i][j];
                let w = 1.0 / (dij * dij);
                let (mut ex, mut ey) = (x[i].0 - x[j].0, x[i].1 - x[j].1);
                let mut len = ex.hypot(ey);
                if len < 1e-9 {
                    // Coincident: part them along a fixed direction per pair.
                    let a = (i * 31 + j * 17) as f64;
                    (ex, ey, len) = (a.cos() * 1e-3, a.sin() * 1e-3, 1e-3);
                }
                sx += w * (x[j].0 + dij * ex / len);
                sy += w * (x[j].1 + dij * ey / len);
                sw += w;
            }
            if sw > 0.0 {
                let new = (sx / sw, sy / sw);
                moved = moved.max((new.0 - x[i].0).hypot(new.1 - x[i].1));
                x[i] = new;
            }
        }
        if moved < 1e-6 {
            break;
        }
    }
    // Centre, and turn the principal axis horizontal (a landscape picture).
    if n > 0 {
        let (mx, my) = (
            x.iter().map(|p| p.0).sum::<f64>() / n as f64,
            x.iter().map(|p| p.1).sum::<f64>() / n as f64,
        );
        let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
        for p in &mut x {
            *p = (p.0 - mx, p.1 - my);
            sxx += p.0 * p.0;
            syy += p.1 * p.1;
            sxy += p.0 * p.1;
        }
        let a = 0.5 * (2.0 * sxy).atan2(sxx - syy);
        let (c, s) = (a.cos(), a.sin());
        for p in &mut x {
            *p = (c * p.0 + s * p.1, -s * p.0 + c * p.1);
        }
    }
    net.buses.iter().map(|b| b.number).zip(x).collect()
}

// ---------------------------------------------------------------------------------------
// The one-line diagram.

/// The verdicts with a colour of their own ("correct" green, the mis-operations warm): every
/// `gfmswing_netrelay::NetVerdict` (tested); anything else is grey.
pub const VERDICT_COLORS: [(&str, RGBColor); 7] = [
    ("correct", GREEN),
    ("trip_on_stable_swing", ORANGE),
    ("zone_trip_on_out_of_step", RGBColor(117, 112, 179)),
    ("ost_away_from_centre", RGBColor(230, 171, 2)),
    ("missed_ost_at_centre", RGBColor(197, 27, 125)),
    ("missed_fault", RGBColor(128, 0, 0)),
    ("trip_on_fault_elsewhere", BROWN),
];

/// The colour a verdict is drawn in.
pub fn verdict_color(v: &str) -> RGBColor {
    VERDICT_COLORS
        .iter()
        .find(|(name, _)| *name == v)
        .map_or(GREY, |c| c.1)
}

const LINE_COLOR: RGBColor = RGBColor(70, 70, 70);
const LEGEND_STRIP: u32 = 330;

fn branch_name(id: &BranchId) -> String {
    format!("{}-{}#{}", id.from, id.to, id.ckt)
}

/// A drawn branch, in the plot's pixels (origin bottom left, y up): its ends, offset
/// sideways for parallel circuits.
#[derive(Debug, Clone)]
pub struct DrawnBranch {
    pub id: BranchId,
    pub a: (f64, f64),
    pub b: (f64, f64),
    pub transformer: bool,
    pub centre: bool,
}

/// A bus's number where it is drawn: the text's centre and its box's half width and height.
#[derive(Debug, Clone, PartialEq)]
pub struct BusLabel {
    pub text: String,
    pub at: (f64, f64),
    pub half: (f64, f64),
}

/// The one-line diagram, laid out: every position in the plot's pixels (origin at the
/// plot's bottom left, y up; the plot sits under the title strip, left of the legend).
#[derive(Debug, Clone)]
pub struct Oneline {
    pub title: String,
    /// The whole picture (px).
    pub size: (u32, u32),
    /// The plot (px), at `(0, TITLE_STRIP)` from the picture's top left.
    pub plot: (u32, u32),
    pub bus_r: u32,
    pub label_px: u32,
    /// Bus number and position.
    pub buses: Vec<(u32, (f64, f64))>,
    pub branches: Vec<DrawnBranch>,
    /// Relay markers: position and colour.
    pub relays: Vec<((f64, f64), RGBColor)>,
    pub labels: Vec<BusLabel>,
    pub legend: Vec<LegendEntry>,
    pub notes: Vec<String>,
}

/// The pixel size of the diagram's plot (without the legend strip) for `n` buses at
/// `pos`: wider for more buses, as tall as the positions' aspect needs (within limits).
fn plot_size(n: usize, pos: &[(f64, f64)], pad: f64) -> (u32, u32) {
    let w = (900 + 8 * n as u32).min(1700);
    let (x0, x1) = pos
        .iter()
        .fold((f64::MAX, f64::MIN), |a, p| (a.0.min(p.0), a.1.max(p.0)));
    let (y0, y1) = pos
        .iter()
        .fold((f64::MAX, f64::MIN), |a, p| (a.0.min(p.1), a.1.max(p.1)));
    let aspect = if n > 1 {
        (y1 - y0) / (x1 - x0).max(1e-9)
    } else {
        1.0
    };
    let h = (aspect * (w as f64 - 2.0 * pad) + 2.0 * pad).clamp(0.45 * w as f64, 0.85 * w as f64);
    (w, h as u32)
}

/// Map positions into a `(w, h)` box with `pad` px on every side, one scale on both axes,
/// centred.
fn fit(pos: &[(f64, f64)], w: f64, h: f64, pad: f64) -> Vec<(f64, f64)> {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for p in pos {
        x0 = x0.min(p.0);
        x1 = x1.max(p.0);
        y0 = y0.min(p.1);
        y1 = y1.max(p.1);
    }
    let (sx, sy) = ((x1 - x0).max(1e-9), (y1 - y0).max(1e-9));
    let s = ((w - 2.0 * pad) / sx).min((h - 2.0 * pad) / sy);
    let (ox, oy) = (
        0.5 * (w - s * (x1 - x0)) - s * x0,
        0.5 * (h - s * (y1 - y0)) - s * y0,
    );
    pos.iter().map(|p| (ox + s * p.0, oy + s * p.1)).collect()
}

/// A text box (centre, half-width, half-height) against a point: overlap area.
fn box_overlap(a: ((f64, f64), f64, f64), b: ((f64, f64), f64, f64)) -> f64 {
    let ox = (a.1 + b.1 - (a.0 .0 - b.0 .0).abs()).max(0.0);
    let oy = (a.2 + b.2 - (a.0 .1 - b.0 .1).abs()).max(0.0);
    ox * oy
}

/// The one-line diagram of [`write_oneline`], laid out.
pub fn oneline_figure(
    title: &str,
    net: &Network,
    coords: Option<&BTreeMap<u32, (f64, f64)>>,
    ends: &[(BranchId, BranchEnd, String)],
    centre: &[BranchId],
) -> Oneline {
    let n = net.buses.len();
    let (bus_r, label_px) = if n <= 50 { (5, 15) } else { (4, 12) };
    let mut notes = Vec::new();
    // Positions in the caller's or the layout's units.
    let auto;
    let pos_of: Vec<(f64, f64)> = match coords {
        Some(c) => {
            let missing: Vec<u32> = net
                .buses
                .iter()
                .map(|b| b.number)
                .filter(|b| !c.contains_key(b))
                .collect();
            let mut pos: Vec<Option<(f64, f64)>> = net
                .buses
                .iter()
                .map(|b| c.get(&b.number).copied())
                .collect();
            if !missing.is_empty() {
                // At the mean of their placed neighbours, else in a row under the rest.
                let idx = net.bus_index();
                let ymin = pos.iter().flatten().map(|p| p.1).fold(0.0_f64, f64::min);
                let mut row = 0.0;
                for _ in 0..n {
                    for i in 0..n {
                        if pos[i].is_some() {
                            continue;
                        }
                        let nb: Vec<(f64, f64)> = net
                            .branches
                            .iter()
                            .filter(|b| b.in_service)
                            .filter_map(|b| {
                                let k = if idx.get(&b.id.from) == Some(&i) {
                                    idx.get(&b.id.to)
                                } else if idx.get(&b.id.to) == Some(&i) {
                                    idx.get(&b.id.from)
                                } else {
                                    None
                                }?;
                                pos[*k]
                            })
                            .collect();
                        if !nb.is_empty() {
                            let m = nb.len() as f64;
                            let (sx, sy) =
                                nb.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
                            pos[i] = Some((sx / m + 0.1, sy / m - 0.1));
                        }
                    }
                }
                for p in pos.iter_mut().filter(|p| p.is_none()) {
                    *p = Some((row, ymin - 1.0));
                    row += 1.0;
                }
                notes.push(format!(
                    "No coordinates for bus{} {}: placed beside {}.",
                    if missing.len() == 1 { "" } else { "es" },
                    missing
                        .iter()
                        .take(12)
                        .map(u32::to_string)
                        .collect::<Vec<_>>()
                        .join(", "),
                    if missing.len() == 1 {
                        "its neighbours"
                    } else {
                        "their neighbours"
                    }
                ));
            }
            pos.into_iter().map(|p| p.unwrap_or((0.0, 0.0))).collect()
        }
        None => {
            auto = layout(net);
            net.buses.iter().map(|b| auto[&b.number]).collect()
        }
    };
    let pad = 28.0 + 2.5 * label_px as f64;
    let plot = plot_size(n, &pos_of, pad);
    let px = fit(&pos_of, plot.0 as f64, plot.1 as f64, pad);
    let at: HashMap<u32, (f64, f64)> = net
        .buses
        .iter()
        .map(|b| b.number)
        .zip(px.iter().copied())
        .collect();
    // Branches, parallel circuits side by side.
    let mut groups: BTreeMap<(u32, u32), Vec<usize>> = BTreeMap::new();
    for (k, b) in net.branches.iter().enumerate() {
        if b.in_service
            && at.contains_key(&b.id.from)
            && at.contains_key(&b.id.to)
            && b.id.from != b.id.to
        {
            let key = (b.id.from.min(b.id.to), b.id.from.max(b.id.to));
            groups.entry(key).or_default().push(k);
        }
    }
    let mut branches = Vec::new();
    for ((lo, hi), ks) in &groups {
        let (a, b) = (at[lo], at[hi]);
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let len = dx.hypot(dy).max(1e-9);
        let (nx, ny) = (-dy / len, dx / len);
        let m = ks.len() as f64;
        for (j, &k) in ks.iter().enumerate() {
            let off = 7.0 * (j as f64 - 0.5 * (m - 1.0));
            let br = &net.branches[k];
            let (p, q) = (
                (a.0 + off * nx, a.1 + off * ny),
                (b.0 + off * nx, b.1 + off * ny),
            );
            let (p, q) = if br.id.from == *lo { (p, q) } else { (q, p) };
            branches.push(DrawnBranch {
                id: br.id.clone(),
                a: p,
                b: q,
                transformer: matches!(br.kind, BranchKind::Transformer { .. }),
                centre: centre.contains(&br.id),
            });
        }
    }
    // Relay markers near their bus's end.
    let mut relays = Vec::new();
    let mut unknown = 0;
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    for (id, end, verdict) in ends {
        let Some(br) = branches.iter().find(|b| &b.id == id) else {
            unknown += 1;
            continue;
        };
        let (p, q) = match end {
            BranchEnd::From => (br.a, br.b),
            BranchEnd::To => (br.b, br.a),
        };
        let len = (q.0 - p.0).hypot(q.1 - p.1).max(1e-9);
        let s = (bus_r as f64 + 14.0).min(0.3 * len) / len;
        relays.push((
            (p.0 + s * (q.0 - p.0), p.1 + s * (q.1 - p.1)),
            verdict_color(verdict),
        ));
        let key: String = if VERDICT_COLORS.iter().any(|c| c.0 == verdict) {
            verdict.to_string()
        } else {
            "other".to_string()
        };
        *counts.entry(key).or_default() += 1;
    }
    // Labels: each bus's number where it covers the least (other labels, buses, branches,
    // relay markers), preferring the widest gap between its branches.
    let est = |s: &str| {
        (
            0.5 * s.chars().count() as f64 * 0.64 * label_px as f64,
            0.5 * label_px as f64 * 0.9,
        )
    };
    let mut labels: Vec<BusLabel> = Vec::new();
    let mut boxes: Vec<((f64, f64), f64, f64)> = Vec::new();
    for b in &net.buses {
        let p = at[&b.number];
        let text = b.number.to_string();
        let (hw, hh) = est(&text);
        let dirs: Vec<f64> = branches
            .iter()
            .filter_map(|br| {
                let (s, o) = if (br.a.0 - p.0).hypot(br.a.1 - p.1) < 12.0 {
                    (br.a, br.b)
                } else if (br.b.0 - p.0).hypot(br.b.1 - p.1) < 12.0 {
                    (br.b, br.a)
                } else {
                    return None;
                };
                Some((o.1 - s.1).atan2(o.0 - s.0))
            })
            .collect();
        let mut best: Option<(f64, (f64, f64))> = None;
        for k in 0..16 {
            let th = std::f64::consts::FRAC_PI_4 + k as f64 * std::f64::consts::PI / 8.0;
            let (ux, uy) = (th.cos(), th.sin());
            // The box's support in direction u: its nearest side clears the dot.
            let r = bus_r as f64 + 3.0 + ux.abs() * hw + uy.abs() * hh;
            let c = (p.0 + r * ux, p.1 + r * uy);
            let bx = (c, hw + 2.0, hh + 1.0);
            let gap = dirs
                .iter()
                .map(|d| {
                    let a = (th - d).rem_euclid(std::f64::consts::TAU);
                    a.min(std::f64::consts::TAU - a)
                })
                .fold(std::f64::consts::PI, f64::min);
            let xr = (c.0 - bx.1, c.0 + bx.1);
            let yr = (c.1 - bx.2, c.1 + bx.2);
            let crossed = branches
                .iter()
                .filter(|br| !clip_polyline(&[br.a, br.b], xr, yr).is_empty())
                .count() as f64;
            let dots = px
                .iter()
                .chain(relays.iter().map(|r| &r.0))
                .filter(|q| box_overlap(bx, (**q, bus_r as f64 + 2.0, bus_r as f64 + 2.0)) > 0.0)
                .count() as f64;
            let over: f64 = boxes.iter().map(|o| box_overlap(bx, *o)).sum();
            let outside = if c.0 - hw < 0.0
                || c.0 + hw > plot.0 as f64
                || c.1 - hh < 0.0
                || c.1 + hh > plot.1 as f64
            {
                1.0
            } else {
                0.0
            };
            let cost = 10.0 * over + 400.0 * crossed + 300.0 * dots + 1000.0 * outside - 40.0 * gap
                + k as f64 * 0.01;
            if best.is_none_or(|b| cost < b.0) {
                best = Some((cost, c));
            }
        }
        let c = best.map_or(p, |b| b.1);
        boxes.push((c, hw + 2.0, hh + 1.0));
        labels.push(BusLabel {
            text,
            at: c,
            half: (hw, hh),
        });
    }
    // Legend.
    let solid = |width| Swatch::Line {
        dashed: false,
        width,
    };
    let mut legend = vec![
        LegendEntry::new(format!("bus ({n})"), BLACK, Swatch::Dot),
        LegendEntry::new("line", LINE_COLOR, solid(2)),
    ];
    if branches.iter().any(|b| b.transformer) {
        legend.push(LegendEntry::new(
            "transformer",
            LINE_COLOR,
            Swatch::Line {
                dashed: true,
                width: 2,
            },
        ));
    }
    let centres: Vec<String> = centre.iter().map(branch_name).collect();
    if !centres.is_empty() {
        let more = centres.len().saturating_sub(3);
        legend.push(LegendEntry::new(
            format!(
                "electrical centre: {}{}",
                centres[..centres.len().min(3)].join(", "),
                if more > 0 {
                    format!(" +{more}")
                } else {
                    String::new()
                }
            ),
            RED,
            solid(7),
        ));
    }
    for (name, c) in VERDICT_COLORS {
        if let Some(k) = counts.get(name) {
            legend.push(LegendEntry::new(format!("{name} ({k})"), c, Swatch::Square));
        }
    }
    if let Some(k) = counts.get("other") {
        legend.push(LegendEntry::new(
            format!("other verdict ({k})"),
            GREY,
            Swatch::Square,
        ));
    }
    notes.insert(
        0,
        format!(
            "{} relays, each a square at its bus's end of its branch, coloured by verdict. Buses placed {}.",
            relays.len(),
            if coords.is_some() {
                "by the given coordinates"
            } else {
                "by a stress layout of the graph distances"
            }
        ),
    );
    if unknown > 0 {
        notes.push(format!(
            "{unknown} relay{} on branches not in service or not in the network not drawn.",
            if unknown == 1 { "" } else { "s" }
        ));
    }
    let missing_centre: Vec<&String> = centres
        .iter()
        .zip(centre)
        .filter(|(_, id)| !branches.iter().any(|b| &&b.id == id))
        .map(|(s, _)| s)
        .collect();
    if !missing_centre.is_empty() {
        notes.push(format!(
            "Electrical centre not drawn (no such branch in service): {}.",
            missing_centre
                .iter()
                .map(|s| s.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    let width = plot.0 + LEGEND_STRIP;
    let note_h = notes_height(&wrap_notes(&notes, width));
    Oneline {
        title: title.to_string(),
        size: (width, TITLE_STRIP + plot.1 + note_h),
        plot,
        bus_r,
        label_px,
        buses: net
            .buses
            .iter()
            .map(|b| (b.number, at[&b.number]))
            .collect(),
        branches,
        relays,
        labels,
        legend,
        notes,
    }
}

impl Drawing for Oneline {
    fn pixels(&self) -> (u32, u32) {
        self.size
    }

    fn draw_on<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        svg: bool,
    ) -> Result<(), DrawError>
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE).map_err(de)?;
        let (top, rest) = root.split_vertically(TITLE_STRIP);
        draw_title(&top, &self.title, self.size.0)?;
        let (body, notes) = rest.split_vertically(self.plot.1);
        let (plot, side) = body.split_horizontally(self.plot.0);
        let mut chart = ChartBuilder::on(&plot)
            .build_cartesian_2d(0.0..self.plot.0 as f64, 0.0..self.plot.1 as f64)
            .map_err(de)?;
        for b in self.branches.iter().filter(|b| b.centre) {
            chart
                .draw_series(LineSeries::new(
                    vec![b.a, b.b],
                    RED.mix(0.55).stroke_width(8),
                ))
                .map_err(de)?;
        }
        for b in &self.branches {
            draw_line(
                &mut chart,
                vec![b.a, b.b],
                LINE_COLOR,
                2,
                b.transformer,
                svg,
            )?;
        }
        for &(p, c) in &self.relays {
            let r = 5.0;
            let sq = [(p.0 - r, p.1 - r), (p.0 + r, p.1 + r)];
            chart
                .draw_series([
                    Rectangle::new(sq, c.filled()),
                    Rectangle::new(sq, BLACK.stroke_width(1)),
                ])
                .map_err(de)?;
        }
        chart
            .draw_series(
                self.buses
                    .iter()
                    .map(|(_, p)| Circle::new(*p, self.bus_r, BLACK.filled())),
            )
            .map_err(de)?;
        let font = TextStyle::from(("sans-serif", self.label_px).into_font())
            .pos(Pos::new(HPos::Center, VPos::Center));
        chart
            .draw_series(
                self.labels
                    .iter()
                    .map(|l| Text::new(l.text.clone(), l.at, font.clone())),
            )
            .map_err(de)?;
        // One entry a row.
        draw_legend(&side, &self.legend, 10, 20, 0)?;
        draw_notes(&notes, &wrap_notes(&self.notes, self.size.0))?;
        root.present().map_err(de)
    }
}

/// Write the one-line diagram of `net` as `{stem}.svg` and `{stem}.png` in `dir` (each
/// atomically); returns the two paths. Buses (dots, numbered) sit at `coords` (bus number →
/// (x, y), y up, any units; buses missing from it beside their neighbours) or, without
/// `coords`, where [`layout`] puts them; in-service branches are lines (transformers
/// dashed, parallel circuits side by side); each of `ends` (branch, end, verdict) is a
/// square at that end, coloured by [`verdict_color`]; the `centre` branches are drawn
/// thick red and named in the legend.
pub fn write_oneline(
    dir: &Path,
    stem: &str,
    title: &str,
    net: &Network,
    coords: Option<&BTreeMap<u32, (f64, f64)>>,
    ends: &[(BranchId, BranchEnd, String)],
    centre: &[BranchId],
) -> Result<Vec<PathBuf>, ReportError> {
    write_drawing(dir, stem, &oneline_figure(title, net, coords, ends, centre))
}

/// The relay figures of a network run, each `.svg` and `.png`.
pub const RELAY_FIGURES: [&str; 2] = ["relays_rx", "oneline"];

/// A network run's relay drawings: `relays_rx`, the R-X small multiples of the relays that
/// saw the disturbance (entered OUT or picked up a zone), mis-operations first, each group in
/// the relays' order (`None` when no relay saw anything); and `oneline`, every relay end
/// coloured by verdict with the electrical `centre`, buses at `coords` when given.
pub fn relay_drawings(
    name: &str,
    net: &Network,
    relays: &[gfmswing_study::netrelays::RelayRun],
    centre: &[BranchId],
    coords: Option<&BTreeMap<u32, (f64, f64)>>,
) -> (Option<RxMultiples>, Oneline) {
    let saw = |x: &&gfmswing_study::netrelays::RelayRun| {
        let o = &x.report.outcome;
        o.entered_outer
            || o.events
                .iter()
                .any(|e| e.event == gfmswing_relay::EventKind::Pickup)
    };
    let mut shown: Vec<&gfmswing_study::netrelays::RelayRun> = relays.iter().filter(saw).collect();
    shown.sort_by_key(|x| x.verdict == gfmswing_netrelay::NetVerdict::Correct);
    let panels: Vec<RxPanel> = shown
        .iter()
        .map(|x| RxPanel {
            id: x.report.id.clone(),
            settings: x.built.relay.settings.clone(),
            z: x.report.measurements.clone(),
            verdict: x.verdict.as_str().to_string(),
        })
        .collect();
    let rx = (!panels.is_empty())
        .then(|| rx_multiples_figure(&format!("{name}: relays that saw the disturbance"), &panels));
    let ends: Vec<(BranchId, BranchEnd, String)> = relays
        .iter()
        .map(|x| {
            (
                x.report.at.branch.clone(),
                x.report.at.end,
                x.verdict.as_str().to_string(),
            )
        })
        .collect();
    let oneline = oneline_figure(
        &format!("{name}: relays by verdict"),
        net,
        coords,
        &ends,
        centre,
    );
    (rx, oneline)
}

/// [`relay_drawings`] as SVG text (for the report): the R-X multiples, if any, and the
/// one-line diagram.
pub fn relay_svgs(
    name: &str,
    net: &Network,
    relays: &[gfmswing_study::netrelays::RelayRun],
    centre: &[BranchId],
    coords: Option<&BTreeMap<u32, (f64, f64)>>,
) -> (Option<Result<String, String>>, Result<String, String>) {
    let (rx, one) = relay_drawings(name, net, relays, centre, coords);
    (
        rx.map(|d| drawing_svg(&d).map_err(|e| e.to_string())),
        drawing_svg(&one).map_err(|e| e.to_string()),
    )
}

/// Write a network run's relay figures ([`relay_drawings`]) into `dir`, each `.svg` and
/// `.png`.
pub fn write_relay_figures(
    dir: &Path,
    name: &str,
    net: &Network,
    relays: &[gfmswing_study::netrelays::RelayRun],
    centre: &[BranchId],
    coords: Option<&BTreeMap<u32, (f64, f64)>>,
) -> Result<Vec<PathBuf>, ReportError> {
    let (rx, one) = relay_drawings(name, net, relays, centre, coords);
    let mut written = Vec::new();
    if let Some(rx) = rx {
        written.extend(write_drawing(dir, RELAY_FIGURES[0], &rx)?);
    }
    written.extend(write_drawing(dir, RELAY_FIGURES[1], &one)?);
    Ok(written)
}
