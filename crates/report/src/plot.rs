//! Figures: a small declarative description rendered to SVG and PNG with plotters.

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;

use gfmswing_store::{atomic_write, atomic_write_with};

use crate::{DrawError, ReportError};

static FONT: Once = Once::new();
const FONT_BYTES: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

pub(crate) fn register_font() {
    FONT.call_once(|| {
        // The bundled font is valid; a failure here would only lose text, never panic.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT_BYTES);
    });
}

/// A polyline.
#[derive(Debug, Clone)]
pub struct Line {
    pub label: Option<String>,
    pub points: Vec<(f64, f64)>,
    pub color: RGBColor,
    pub width: u32,
    pub dashed: bool,
    /// The time of each point of a trajectory: the line then carries a dot at every
    /// multiple of a round interval ([`time_mark_interval`], named in its legend entry)
    /// and an arrowhead at every fifth dot, in the direction of motion.
    pub times: Option<Vec<f64>>,
}

impl Line {
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>, color: RGBColor) -> Line {
        Line {
            label: Some(label.into()),
            points,
            color,
            width: 2,
            dashed: false,
            times: None,
        }
    }
    /// A trajectory with the time of each point (time marks and direction arrows).
    pub fn with_times(mut self, t: Vec<f64>) -> Line {
        if t.len() == self.points.len() {
            self.times = Some(t);
        }
        self
    }
    /// An unlabelled line (no legend entry).
    pub fn plain(points: Vec<(f64, f64)>, color: RGBColor, width: u32, dashed: bool) -> Line {
        Line {
            label: None,
            points,
            color,
            width,
            dashed,
            times: None,
        }
    }
}

/// A labelled point.
#[derive(Debug, Clone)]
pub struct Marker {
    pub label: String,
    pub at: (f64, f64),
    pub color: RGBColor,
    /// `true`: filled circle; `false`: cross.
    pub dot: bool,
}

/// A vertical line across the plot (an event in time), labelled at the top.
#[derive(Debug, Clone)]
pub struct VLine {
    pub x: f64,
    pub label: String,
    pub color: RGBColor,
}

/// A whole figure.
#[derive(Debug, Clone)]
pub struct Figure {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub x_range: (f64, f64),
    pub y_range: (f64, f64),
    /// Same scale on both axes (R-X plots).
    pub equal_aspect: bool,
    pub lines: Vec<Line>,
    pub markers: Vec<Marker>,
    pub vlines: Vec<VLine>,
    /// Lines of text under the plot (e.g. the numbered relay events that markers refer to).
    pub notes: Vec<String>,
    /// Legend entries for kinds of markers: (label, colour), drawn as a dot.
    pub marker_legend: Vec<(String, RGBColor)>,
    pub size: (u32, u32),
    /// Smaller text and margins, for a panel of a grid of small figures.
    pub compact: bool,
}

impl Figure {
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Figure {
        Figure {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            x_range: (0.0, 1.0),
            y_range: (0.0, 1.0),
            equal_aspect: false,
            lines: vec![],
            markers: vec![],
            vlines: vec![],
            notes: vec![],
            marker_legend: vec![],
            size: (900, 700),
            compact: false,
        }
    }

    /// Ranges covering every line point (with a margin), ignoring non-finite values.
    pub fn fit_ranges(&mut self, margin: f64) {
        let (mut x0, mut x1, mut y0, mut y1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for l in &self.lines {
            for &(x, y) in &l.points {
                if x.is_finite() && y.is_finite() {
                    x0 = x0.min(x);
                    x1 = x1.max(x);
                    y0 = y0.min(y);
                    y1 = y1.max(y);
                }
            }
        }
        if !x0.is_finite() {
            return;
        }
        let dx = (x1 - x0).max(1e-9) * margin;
        let dy = (y1 - y0).max(1e-9) * margin;
        self.x_range = (x0 - dx, x1 + dx);
        self.y_range = (y0 - dy, y1 + dy);
    }
}

// Layout constants shared by the aspect computation and the chart builder.
pub(crate) const MARGIN: u32 = 20;

/// The margins and text sizes of a figure's chart (px): a full figure's, or a compact
/// panel's ([`Figure::compact`]).
#[derive(Debug, Clone, Copy)]
struct Frame {
    margin: u32,
    x_label_area: u32,
    y_label_area: u32,
    caption: u32,
    title_px: u32,
    tick_px: u32,
    axis_px: u32,
}

const FULL: Frame = Frame {
    margin: MARGIN,
    x_label_area: 55,
    y_label_area: 70,
    caption: 40,
    title_px: TITLE_PX,
    tick_px: TICK_PX,
    axis_px: AXIS_PX,
};

const COMPACT: Frame = Frame {
    margin: 8,
    x_label_area: 40,
    y_label_area: 55,
    caption: 28,
    title_px: 17,
    tick_px: 13,
    axis_px: 14,
};

fn frame(fig: &Figure) -> Frame {
    if fig.compact {
        COMPACT
    } else {
        FULL
    }
}

fn equalised(fig: &Figure) -> ((f64, f64), (f64, f64)) {
    let (xr, yr) = (fig.x_range, fig.y_range);
    if !fig.equal_aspect {
        return (xr, yr);
    }
    let fr = frame(fig);
    let w = fig
        .size
        .0
        .saturating_sub(fr.y_label_area + 2 * fr.margin)
        .max(1) as f64;
    let h = fig
        .size
        .1
        .saturating_sub(fr.x_label_area + fr.caption + 2 * fr.margin)
        .max(1) as f64;
    let (sx, sy) = ((xr.1 - xr.0) / w, (yr.1 - yr.0) / h);
    if sx > sy {
        let c = 0.5 * (yr.0 + yr.1);
        let half = 0.5 * sx * h;
        (xr, (c - half, c + half))
    } else {
        let c = 0.5 * (xr.0 + xr.1);
        let half = 0.5 * sy * w;
        ((c - half, c + half), yr)
    }
}

/// How far (in pixels of the figure) a drawn line may depart from the data: lines are
/// simplified ([`simplify`]) to this tolerance before drawing, so a figure differs from the
/// full trace by less than a pixel while the files keep every point.
pub const SIMPLIFY_PX: f64 = 0.4;

/// Ramer–Douglas–Peucker simplification of a polyline in pixel space: keeps a subset of the
/// points (always the first and last) such that every dropped point lies within `tol_px`
/// of the kept polyline, where `scale` converts data units to pixels per axis.
pub fn simplify(pts: &[(f64, f64)], scale: (f64, f64), tol_px: f64) -> Vec<(f64, f64)> {
    if pts.len() <= 2 {
        return pts.to_vec();
    }
    let px: Vec<(f64, f64)> = pts.iter().map(|p| (p.0 * scale.0, p.1 * scale.1)).collect();
    let mut keep = vec![false; pts.len()];
    keep[0] = true;
    keep[pts.len() - 1] = true;
    let mut stack = vec![(0usize, pts.len() - 1)];
    while let Some((a, b)) = stack.pop() {
        if b <= a + 1 {
            continue;
        }
        let (pa, pb) = (px[a], px[b]);
        let (dx, dy) = (pb.0 - pa.0, pb.1 - pa.1);
        let len2 = dx * dx + dy * dy;
        let mut far = (0.0_f64, a);
        for (k, p) in px.iter().enumerate().take(b).skip(a + 1) {
            // Distance from p to the segment pa–pb.
            let t = if len2 > 0.0 {
                (((p.0 - pa.0) * dx + (p.1 - pa.1) * dy) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let (qx, qy) = (pa.0 + t * dx - p.0, pa.1 + t * dy - p.1);
            let d = (qx * qx + qy * qy).sqrt();
            if d > far.0 {
                far = (d, k);
            }
        }
        if far.0 > tol_px {
            keep[far.1] = true;
            stack.push((a, far.1));
            stack.push((far.1, b));
        }
    }
    pts.iter()
        .zip(&keep)
        .filter(|(_, k)| **k)
        .map(|(p, _)| *p)
        .collect()
}

/// Split a polyline at its sharp turns (more than 120°) for the bitmap backend, whose
/// mitred joins of wide lines turn a near reversal into a spike running far off the
/// trajectory (browsers cap miters in SVG; plotters' rasteriser does not).
pub fn split_sharp_turns(pts: &[(f64, f64)], scale: (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let dir = |a: (f64, f64), b: (f64, f64)| {
        let (dx, dy) = ((b.0 - a.0) * scale.0, (b.1 - a.1) * scale.1);
        let l = dx.hypot(dy);
        (l > 0.0).then(|| (dx / l, dy / l))
    };
    let mut out = vec![];
    let mut cur: Vec<(f64, f64)> = pts.first().copied().into_iter().collect();
    for k in 1..pts.len() {
        cur.push(pts[k]);
        if k + 1 < pts.len() {
            if let (Some(u), Some(v)) = (dir(pts[k - 1], pts[k]), dir(pts[k], pts[k + 1])) {
                if u.0 * v.0 + u.1 * v.1 < -0.5 {
                    out.push(std::mem::replace(&mut cur, vec![pts[k]]));
                }
            }
        }
    }
    if cur.len() > 1 {
        out.push(cur);
    }
    out
}

/// The round interval between time marks on a trajectory spanning `span` seconds: the
/// smallest of 10 ms … 10 s (1-2-5 steps) that gives at most 60 marks.
pub fn time_mark_interval(span: f64) -> f64 {
    const STEPS: [f64; 10] = [0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0];
    STEPS
        .iter()
        .copied()
        .find(|dt| span / dt <= 60.0)
        .unwrap_or(10.0)
}

/// A tick label with as many decimals as the axis step needs, and never "-0".
pub fn tick_label(v: f64, span: f64) -> String {
    let step = span / 8.0;
    let decimals = if step > 0.0 && step.is_finite() {
        (1.0 - step.log10().floor()).clamp(0.0, 6.0) as usize
    } else {
        2
    };
    let s = format!("{v:.decimals$}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s
    }
}

/// Split a polyline into the pieces inside the box, cutting each segment at the box edge
/// (Liang–Barsky), so off-scale parts of a trajectory are clipped, not distorted.
pub fn clip_polyline(pts: &[(f64, f64)], xr: (f64, f64), yr: (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = vec![];
    let mut cur: Vec<(f64, f64)> = vec![];
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        if !(a.0.is_finite() && a.1.is_finite() && b.0.is_finite() && b.1.is_finite()) {
            if cur.len() > 1 {
                out.push(std::mem::take(&mut cur));
            }
            cur.clear();
            continue;
        }
        // A segment whose both ends lie far outside the box (more than two box diagonals
        // apart) is a jump through infinity, like an apparent impedance passing |I| → 0 or
        // δ through 180°: not drawn (a straight chord across the plot would be false).
        let diag = (xr.1 - xr.0).hypot(yr.1 - yr.0);
        let outside =
            |p: (f64, f64)| !(xr.0..=xr.1).contains(&p.0) || !(yr.0..=yr.1).contains(&p.1);
        if outside(a) && outside(b) && (b.0 - a.0).hypot(b.1 - a.1) > 2.0 * diag {
            if cur.len() > 1 {
                out.push(std::mem::take(&mut cur));
            }
            cur.clear();
            continue;
        }
        match clip_segment(a, b, xr, yr) {
            Some((p, q, a_in, b_in)) => {
                if !a_in || cur.is_empty() {
                    if cur.len() > 1 {
                        out.push(std::mem::take(&mut cur));
                    }
                    cur = vec![p];
                }
                cur.push(q);
                if !b_in {
                    out.push(std::mem::take(&mut cur));
                }
            }
            None => {
                if cur.len() > 1 {
                    out.push(std::mem::take(&mut cur));
                }
                cur.clear();
            }
        }
    }
    if cur.len() > 1 {
        out.push(cur);
    }
    out
}

/// A clipped segment: its two ends and whether each is an original (unclipped) end.
type Clipped = ((f64, f64), (f64, f64), bool, bool);

fn clip_segment(a: (f64, f64), b: (f64, f64), xr: (f64, f64), yr: (f64, f64)) -> Option<Clipped> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
    for (p, q) in [
        (-dx, a.0 - xr.0),
        (dx, xr.1 - a.0),
        (-dy, a.1 - yr.0),
        (dy, yr.1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    if t0 > t1 {
        return None;
    }
    let at = |t: f64| (a.0 + t * dx, a.1 + t * dy);
    Some((at(t0), at(t1), t0 == 0.0, t1 == 1.0))
}

/// Dashed lines in SVG output: drawn as one polyline with a sentinel opacity that
/// [`render_svg`] turns into `stroke-dasharray` (plotters draws dashes as one polyline per
/// dash, thousands per figure). The bitmap backend draws real dashes.
const DASH_SENTINEL: [(f64, &str, &str); 2] = [
    (
        0.996,
        "opacity=\"0.996\"",
        "opacity=\"1\" stroke-dasharray=\"8 5\"",
    ),
    (
        0.997,
        "opacity=\"0.997\"",
        "opacity=\"1\" stroke-dasharray=\"4 4\"",
    ),
];

/// Font sizes (px at the figure's own size; the report shows figures at ≥ 0.78 of it (700 px of 900), so
/// the smallest text, 16 px, is ≥ 12 px on screen).
pub(crate) const TITLE_PX: u32 = 24;
const TICK_PX: u32 = 16;
const AXIS_PX: u32 = 18;
pub(crate) const LEGEND_PX: u32 = 16;
pub(crate) const NOTE_PX: u32 = 16;

/// The style of a dashed line: in SVG the sentinel opacity [`render_svg`] turns into a
/// dash array (`k` picks the pattern of [`DASH_SENTINEL`]); in a bitmap a plain style, to
/// draw with plotters' `DashedLineSeries`.
fn dash_style(c: RGBColor, width: u32, k: usize, svg: bool) -> ShapeStyle {
    ShapeStyle {
        color: if svg {
            c.mix(DASH_SENTINEL[k].0)
        } else {
            c.to_rgba()
        },
        filled: false,
        stroke_width: width,
    }
}

/// A line of data points on a chart, dashed (8 on, 5 off) or solid: the one way dashes
/// are drawn in both backends.
pub(crate) fn draw_line<DB: DrawingBackend>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    pts: Vec<(f64, f64)>,
    color: RGBColor,
    width: u32,
    dashed: bool,
    svg: bool,
) -> Result<(), DrawError>
where
    DB::ErrorType: 'static,
{
    let e = |x: &dyn std::fmt::Display| DrawError(x.to_string());
    if dashed && !svg {
        chart
            .draw_series(DashedLineSeries::new(
                pts,
                8,
                5,
                dash_style(color, width, 0, svg),
            ))
            .map_err(|x| e(&x))?;
    } else {
        let style = if dashed {
            dash_style(color, width, 0, svg)
        } else {
            color.stroke_width(width)
        };
        chart
            .draw_series(LineSeries::new(pts, style))
            .map_err(|x| e(&x))?;
    }
    Ok(())
}

/// The legend sample of a line (22 px from `(x, y)`), dashed as two strokes.
fn legend_sample(x: i32, y: i32, c: RGBColor, dashed: bool) -> PathElement<(i32, i32)> {
    let pts = if dashed {
        vec![(x, y), (x + 8, y), (x + 14, y), (x + 22, y)]
    } else {
        vec![(x, y), (x + 22, y)]
    };
    PathElement::new(pts, c.stroke_width(3))
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fig: &Figure,
    svg: bool,
) -> Result<(), DrawError>
where
    DB::ErrorType: 'static,
{
    let e = |x: &dyn std::fmt::Display| DrawError(x.to_string());
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let (plot_area, notes_area) = root.split_vertically(fig.size.1);
    draw_plot(&plot_area, fig, svg)?;
    draw_notes(&notes_area, &notes_of(fig))?;
    root.present().map_err(|x| e(&x))?;
    Ok(())
}

/// Lines of notes from the top left of `area`.
pub(crate) fn draw_notes<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    lines: &[String],
) -> Result<(), DrawError>
where
    DB::ErrorType: 'static,
{
    for (k, n) in lines.iter().enumerate() {
        area.draw(&Text::new(
            n.clone(),
            (MARGIN as i32 + 6, 4 + NOTE_LINE * k as i32),
            ("sans-serif", NOTE_PX).into_font(),
        ))
        .map_err(|x| DrawError(x.to_string()))?;
    }
    Ok(())
}

/// The figure's chart (caption, axes, lines, markers, event lines, legend) in `area`, of
/// the figure's [`Figure::size`]: the whole figure but its notes; a panel of a grid.
pub(crate) fn draw_plot<DB: DrawingBackend>(
    plot_area: &DrawingArea<DB, Shift>,
    fig: &Figure,
    svg: bool,
) -> Result<(), DrawError>
where
    DB::ErrorType: 'static,
{
    let e = |x: &dyn std::fmt::Display| DrawError(x.to_string());
    let (xr, yr) = equalised(fig);
    // Data beyond f64's range (an impedance of 1e308 pu seen through a huge reactance)
    // leaves no finite axis: the frame is drawn on a unit range rather than not at all.
    let usable = |r: (f64, f64)| r.0.is_finite() && r.1.is_finite() && r.0 < r.1;
    let (xr, yr) = if usable(xr) && usable(yr) {
        (xr, yr)
    } else {
        ((0.0, 1.0), (0.0, 1.0))
    };
    let fr = frame(fig);
    let mut chart = ChartBuilder::on(plot_area)
        .caption(&fig.title, ("sans-serif", fr.title_px))
        .margin(fr.margin)
        .x_label_area_size(fr.x_label_area)
        .y_label_area_size(fr.y_label_area)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
        .map_err(|x| e(&x))?;
    let (xs, ys) = (xr.1 - xr.0, yr.1 - yr.0);
    let x_fmt = move |v: &f64| tick_label(*v, xs);
    let y_fmt = move |v: &f64| tick_label(*v, ys);
    chart
        .configure_mesh()
        .x_labels(if fig.compact { 6 } else { 10 })
        .y_labels(if fig.compact { 7 } else { 10 })
        .x_desc(&fig.x_label)
        .y_desc(&fig.y_label)
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .label_style(("sans-serif", fr.tick_px))
        .axis_desc_style(("sans-serif", fr.axis_px))
        .max_light_lines(1)
        .light_line_style(RGBColor(242, 242, 242))
        .bold_line_style(RGBColor(215, 215, 215))
        .draw()
        .map_err(|x| e(&x))?;
    // Data units to pixels of the plotting area (an upper bound: the area is smaller than
    // the figure), for simplification and isotropic arrowheads.
    let (pw, ph) = chart.plotting_area().dim_in_pixel();
    let scale = (pw.max(1) as f64 / xs, ph.max(1) as f64 / ys);
    for l in &fig.lines {
        let pieces: Vec<Vec<(f64, f64)>> = clip_polyline(&l.points, xr, yr)
            .iter()
            .map(|p| simplify(p, scale, SIMPLIFY_PX))
            .flat_map(|p| {
                if svg {
                    vec![p]
                } else {
                    split_sharp_turns(&p, scale)
                }
            })
            .collect();
        let drawn = !pieces.is_empty();
        for piece in pieces {
            draw_line(&mut chart, piece, l.color, l.width, l.dashed, svg)?;
        }
        if let (Some(label), true) = (&l.label, drawn) {
            let (c, dashed) = (l.color, l.dashed);
            chart
                .draw_series(std::iter::empty::<Circle<(f64, f64), u32>>())
                .map_err(|x| e(&x))?
                .label(label.clone())
                .legend(move |(x, y)| legend_sample(x, y, c, dashed));
        }
        if let Some(t) = &l.times {
            for (k, (p, dir)) in time_marks(&l.points, t, scale).into_iter().enumerate() {
                if !(xr.0..=xr.1).contains(&p.0) || !(yr.0..=yr.1).contains(&p.1) {
                    continue;
                }
                if let (4, Some((ux, uy))) = (k % 5, dir) {
                    // An arrowhead 11 px long, 8 px wide, pointing along `dir` (pixels).
                    let at = |a: f64, b: f64| {
                        (
                            p.0 + (a * ux - b * uy) / scale.0,
                            p.1 + (a * uy + b * ux) / scale.1,
                        )
                    };
                    chart
                        .draw_series(std::iter::once(Polygon::new(
                            vec![at(6.0, 0.0), at(-5.0, 4.0), at(-5.0, -4.0)],
                            l.color.filled(),
                        )))
                        .map_err(|x| e(&x))?;
                } else {
                    chart
                        .draw_series(std::iter::once(Circle::new(p, 2, l.color.filled())))
                        .map_err(|x| e(&x))?;
                }
            }
        }
    }
    for (n, v) in fig.vlines.iter().enumerate() {
        let row = (n % 4) as f64;
        let style = v.color.stroke_width(1);
        if svg {
            chart
                .draw_series(LineSeries::new(
                    vec![(v.x, yr.0), (v.x, yr.1)],
                    dash_style(v.color, 1, 1, svg),
                ))
                .map_err(|x| e(&x))?;
        } else {
            chart
                .draw_series(DashedLineSeries::new(
                    vec![(v.x, yr.0), (v.x, yr.1)],
                    4,
                    4,
                    style,
                ))
                .map_err(|x| e(&x))?;
        }
        chart
            .draw_series(std::iter::once(Text::new(
                v.label.clone(),
                (v.x, yr.1 - (0.03 + 0.04 * row) * (yr.1 - yr.0)),
                ("sans-serif", NOTE_PX).into_font().color(&v.color),
            )))
            .map_err(|x| e(&x))?;
    }
    for m in &fig.markers {
        if !(xr.0..=xr.1).contains(&m.at.0) || !(yr.0..=yr.1).contains(&m.at.1) {
            continue;
        }
        let c = m.color;
        if m.dot {
            chart
                .draw_series(std::iter::once(Circle::new(m.at, 5, c.filled())))
                .map_err(|x| e(&x))?;
        } else {
            chart
                .draw_series(std::iter::once(Cross::new(m.at, 6, c.stroke_width(2))))
                .map_err(|x| e(&x))?;
        }
        if !m.label.is_empty() {
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at(m.at)
                        + Text::new(
                            m.label.clone(),
                            (7, -17),
                            ("sans-serif", LEGEND_PX).into_font().color(&c),
                        ),
                ))
                .map_err(|x| e(&x))?;
        }
    }
    for (label, c) in &fig.marker_legend {
        let c = *c;
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), u32>>())
            .map_err(|x| e(&x))?
            .label(label.clone())
            .legend(move |(x, y)| Circle::new((x + 11, y), 5, c.filled()));
    }
    if fig.lines.iter().any(|l| l.label.is_some()) || !fig.marker_legend.is_empty() {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", LEGEND_PX))
            .draw()
            .map_err(|x| e(&x))?;
    }
    Ok(())
}

/// Height of one line of notes under a figure.
pub(crate) const NOTE_LINE: i32 = NOTE_PX as i32 + 5;

/// The lines under the plot: what the time marks mean (if a line has times), then the
/// figure's own notes.
fn notes_of(fig: &Figure) -> Vec<String> {
    let mut notes = Vec::new();
    if let Some(span) = fig
        .lines
        .iter()
        .filter_map(|l| l.times.as_ref().filter(|t| t.len() > 1))
        .map(|t| t[t.len() - 1] - t[0])
        .reduce(f64::max)
    {
        let dt = time_mark_interval(span);
        notes.push(format!(
            "Trajectories: a dot every {dt} s, an arrowhead every {} s (direction of motion).",
            tick_label(5.0 * dt, 10.0 * dt)
        ));
    }
    notes.extend(fig.notes.iter().cloned());
    wrap_notes(&notes, fig.size.0)
}

/// Notes wrapped to a drawing `width` px wide (DejaVu Sans averages about 0.55 em a
/// character).
pub(crate) fn wrap_notes(notes: &[String], width: u32) -> Vec<String> {
    let max = (width.saturating_sub(2 * MARGIN) as f64 / (NOTE_PX as f64 * 0.56)) as usize;
    notes.iter().flat_map(|n| wrap(n, max.max(20))).collect()
}

/// The height the wrapped notes `lines` take under a drawing (0 for none).
pub(crate) fn notes_height(lines: &[String]) -> u32 {
    if lines.is_empty() {
        0
    } else {
        lines.len() as u32 * NOTE_LINE as u32 + 10
    }
}

/// Break `text` at blanks into lines of at most `max` characters (a longer word stays
/// whole); continuation lines are indented.
fn wrap(text: &str, max: usize) -> Vec<String> {
    let mut lines = Vec::new();
    let mut cur = String::new();
    for w in text.split(' ') {
        let len = cur.chars().count();
        if len > 0 && len + 1 + w.chars().count() > max {
            lines.push(std::mem::take(&mut cur));
            cur.push_str("    ");
        }
        if !cur.is_empty() && !cur.ends_with("    ") {
            cur.push(' ');
        }
        cur.push_str(w);
    }
    if !cur.trim().is_empty() {
        lines.push(cur);
    }
    lines
}

/// The size of the rendered figure: [`Figure::size`] plus the lines of notes under it.
pub fn total_size(fig: &Figure) -> (u32, u32) {
    (fig.size.0, fig.size.1 + notes_height(&notes_of(fig)))
}

/// A time mark: where (data coordinates) and the unit direction of motion (pixels).
pub type TimeMark = ((f64, f64), Option<(f64, f64)>);

/// The positions of a trajectory at every multiple of [`time_mark_interval`] (linear
/// interpolation between rows; at a repeated time stamp the later row), each with the unit
/// direction of motion there in pixel space (y up), `None` where the trajectory stands still.
pub fn time_marks(pts: &[(f64, f64)], t: &[f64], scale: (f64, f64)) -> Vec<TimeMark> {
    let n = pts.len().min(t.len());
    if n < 2 {
        return vec![];
    }
    let dt = time_mark_interval(t[n - 1] - t[0]);
    let mut out = Vec::new();
    let mut k = (t[0] / dt).ceil() as i64;
    let mut i = 0;
    loop {
        let tm = k as f64 * dt;
        if tm > t[n - 1] {
            break;
        }
        while i + 1 < n && t[i + 1] < tm {
            i += 1;
        }
        if i + 1 >= n {
            break;
        }
        let (a, b) = (pts[i], pts[i + 1]);
        let span = t[i + 1] - t[i];
        let s = if span > 0.0 { (tm - t[i]) / span } else { 1.0 };
        let p = (a.0 + s * (b.0 - a.0), a.1 + s * (b.1 - a.1));
        // Direction from a few rows around the mark, in pixels.
        let (j0, j1) = (i.saturating_sub(2), (i + 3).min(n - 1));
        let (dx, dy) = (
            (pts[j1].0 - pts[j0].0) * scale.0,
            (pts[j1].1 - pts[j0].1) * scale.1,
        );
        // No direction where the trajectory stands still (a steady state held, or moving
        // by rounding): less than half a pixel over those rows.
        let len = (dx * dx + dy * dy).sqrt();
        let dir = (len >= 0.5 && len.is_finite()).then(|| (dx / len, dy / len));
        if p.0.is_finite() && p.1.is_finite() {
            out.push((p, dir));
        }
        k += 1;
    }
    out
}

/// A picture drawn with plotters into one drawing area, written as SVG and PNG: a
/// [`Figure`], or a composition of figures.
pub(crate) trait Drawing {
    /// Width and height in pixels.
    fn pixels(&self) -> (u32, u32);
    /// Draw the whole picture on `root` (of [`Drawing::pixels`]) and present it; `svg`
    /// when the backend is the SVG one (dashes by sentinel, see [`DASH_SENTINEL`]).
    fn draw_on<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        svg: bool,
    ) -> Result<(), DrawError>
    where
        DB::ErrorType: 'static;
}

impl Drawing for Figure {
    fn pixels(&self) -> (u32, u32) {
        total_size(self)
    }
    fn draw_on<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        svg: bool,
    ) -> Result<(), DrawError>
    where
        DB::ErrorType: 'static,
    {
        draw(root, self, svg)
    }
}

/// A drawing as SVG text.
pub(crate) fn drawing_svg(d: &impl Drawing) -> Result<String, DrawError> {
    register_font();
    let mut s = String::new();
    {
        let root = SVGBackend::with_string(&mut s, d.pixels()).into_drawing_area();
        d.draw_on(&root, true)?;
    }
    for (_, sentinel, dash) in DASH_SENTINEL {
        s = s.replace(sentinel, dash);
    }
    Ok(s)
}

/// A drawing as a PNG file at `path` (plotters' bitmap encoder).
pub(crate) fn drawing_png_file(d: &impl Drawing, path: &Path) -> Result<(), DrawError> {
    register_font();
    let root = BitMapBackend::new(path, d.pixels()).into_drawing_area();
    d.draw_on(&root, false)
}

/// Write a drawing as `stem.svg` and `stem.png` into `dir`, each atomically; returns the
/// two paths.
pub(crate) fn write_drawing(
    dir: &Path,
    stem: &str,
    d: &impl Drawing,
) -> Result<Vec<PathBuf>, ReportError> {
    let (svg_path, png_path) = (
        dir.join(format!("{stem}.svg")),
        dir.join(format!("{stem}.png")),
    );
    let svg = drawing_svg(d).map_err(|source| ReportError::Draw {
        path: svg_path.clone(),
        source,
    })?;
    atomic_write(&svg_path, svg.as_bytes())?;
    atomic_write_with(&png_path, |tmp| {
        drawing_png_file(d, tmp).map_err(|source| ReportError::Draw {
            path: png_path.clone(),
            source,
        })
    })?;
    Ok(vec![svg_path, png_path])
}

/// The figure as SVG text.
pub fn render_svg(fig: &Figure) -> Result<String, DrawError> {
    drawing_svg(fig)
}

/// Render the figure as a PNG file at `path` (plotters' bitmap encoder).
pub fn render_png_file(fig: &Figure, path: &Path) -> Result<(), DrawError> {
    drawing_png_file(fig, path)
}

/// Write `stem.svg` and `stem.png` into `dir`, each atomically.
pub fn write_figure(dir: &Path, stem: &str, fig: &Figure) -> Result<(), ReportError> {
    write_drawing(dir, stem, fig).map(|_| ())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping_cuts_at_the_box() {
        let pts = vec![(-2.0, 0.0), (0.0, 0.0), (2.0, 0.0), (2.0, 5.0), (0.0, 0.5)];
        let pieces = clip_polyline(&pts, (-1.0, 1.0), (-1.0, 1.0));
        assert_eq!(pieces.len(), 2);
        assert_eq!(pieces[0], vec![(-1.0, 0.0), (0.0, 0.0), (1.0, 0.0)]);
        assert_eq!(pieces[1].last(), Some(&(0.0, 0.5)));
        // A jump through infinity (far right to far left) is not drawn as a chord.
        let jump = vec![
            (0.0, 0.0),
            (0.5, 0.0),
            (40.0, 0.1),
            (-40.0, 0.1),
            (-0.5, 0.0),
        ];
        let pieces = clip_polyline(&jump, (-1.0, 1.0), (-1.0, 1.0));
        assert_eq!(pieces.len(), 2, "{pieces:?}");
        assert!(pieces.iter().all(|p| p.iter().all(|q| q.0.abs() <= 1.0)));
    }

    /// Every dropped point lies within the tolerance of the simplified line (the figure
    /// differs from the data by < 1 px), measured independently as the distance to the
    /// nearest kept segment.
    #[test]
    fn simplification_stays_within_the_tolerance() {
        let pts: Vec<(f64, f64)> = (0..5000)
            .map(|k| {
                let t = k as f64 * 1e-3;
                (t.cos() * (1.0 + 0.3 * (7.0 * t).sin()), (1.3 * t).sin())
            })
            .collect();
        let scale = (300.0, 250.0);
        let kept = simplify(&pts, scale, 0.4);
        assert!(kept.len() < pts.len() / 10, "{} kept", kept.len());
        assert_eq!((kept[0], *kept.last().unwrap()), (pts[0], pts[4999]));
        let px = |p: (f64, f64)| (p.0 * scale.0, p.1 * scale.1);
        for p in &pts {
            let q = px(*p);
            let d = kept
                .windows(2)
                .map(|w| {
                    let (a, b) = (px(w[0]), px(w[1]));
                    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
                    let l2 = dx * dx + dy * dy;
                    let t = if l2 > 0.0 {
                        (((q.0 - a.0) * dx + (q.1 - a.1) * dy) / l2).clamp(0.0, 1.0)
                    } else {
                        0.0
                    };
                    (a.0 + t * dx - q.0).hypot(a.1 + t * dy - q.1)
                })
                .fold(f64::INFINITY, f64::min);
            assert!(d <= 0.4 + 1e-9, "{p:?} is {d} px from the drawn line");
        }
    }

    #[test]
    fn notes_wrap_at_blanks() {
        let w = wrap("aa bb cc dd", 5);
        assert_eq!(w, ["aa bb", "    cc", "    dd"]);
        assert!(wrap(&"word ".repeat(100), 40)
            .iter()
            .all(|l| l.chars().count() <= 40));
    }

    #[test]
    fn sharp_turns_split_the_polyline() {
        let p = vec![(0.0, 0.0), (1.0, 0.0), (0.2, 0.05), (0.2, 1.0)];
        let parts = split_sharp_turns(&p, (1.0, 1.0));
        assert_eq!(parts, vec![p[..2].to_vec(), p[1..].to_vec()]);
        let smooth = vec![(0.0, 0.0), (1.0, 0.0), (2.0, 0.5)];
        assert_eq!(split_sharp_turns(&smooth, (1.0, 1.0)), vec![smooth.clone()]);
    }

    #[test]
    fn tick_labels_have_the_step_s_decimals_and_no_negative_zero() {
        assert_eq!(tick_label(-0.0, 2.0), "0.00");
        assert_eq!(tick_label(-1e-17, 2.0), "0.00");
        assert_eq!(tick_label(0.5, 2.0), "0.50");
        assert_eq!(tick_label(-120.0, 400.0), "-120");
        assert_eq!(tick_label(0.015, 0.08), "0.015");
    }

    /// Time marks fall at multiples of the interval, on the trajectory, pointing along it.
    #[test]
    fn time_marks_are_interpolated_and_point_forward() {
        let t: Vec<f64> = (0..=100).map(|k| k as f64 * 0.01).collect();
        let pts: Vec<(f64, f64)> = t.iter().map(|t| (2.0 * t, -t)).collect();
        assert_eq!(time_mark_interval(1.0), 0.02);
        let m = time_marks(&pts, &t, (500.0, 500.0));
        assert_eq!(m.len(), 51);
        let (p, d) = m[10];
        assert!(
            (p.0 - 0.4).abs() < 1e-12 && (p.1 + 0.2).abs() < 1e-12,
            "{p:?}"
        );
        let s5 = 5f64.sqrt();
        let d = d.expect("a direction");
        assert!(
            (d.0 - 2.0 / s5).abs() < 1e-12 && (d.1 + 1.0 / s5).abs() < 1e-12,
            "{d:?}"
        );
    }

    /// A trajectory standing still (a held steady state) has no direction at its marks (a
    /// dot, not an arrowhead pointing anywhere), and one that moves by less than half a
    /// pixel over the rows around a mark neither.
    #[test]
    fn time_marks_of_a_standing_trajectory_have_no_direction() {
        let t: Vec<f64> = (0..=100).map(|k| k as f64 * 0.01).collect();
        let still: Vec<(f64, f64)> = t.iter().map(|_| (0.3, 0.4)).collect();
        let m = time_marks(&still, &t, (500.0, 500.0));
        assert!(!m.is_empty() && m.iter().all(|(_, d)| d.is_none()));
        let creep: Vec<(f64, f64)> = t.iter().map(|t| (0.3 + 1e-13 * t, 0.4)).collect();
        assert!(time_marks(&creep, &t, (500.0, 500.0))
            .iter()
            .all(|(_, d)| d.is_none()));
    }
}
