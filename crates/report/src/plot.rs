//! Figures: a small declarative description rendered to SVG and PNG with plotters.

use std::path::Path;
use std::sync::Once;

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
}

impl Line {
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>, color: RGBColor) -> Line {
        Line {
            label: Some(label.into()),
            points,
            color,
            width: 2,
            dashed: false,
        }
    }
    /// An unlabelled line (no legend entry).
    pub fn plain(points: Vec<(f64, f64)>, color: RGBColor, width: u32, dashed: bool) -> Line {
        Line {
            label: None,
            points,
            color,
            width,
            dashed,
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
    pub size: (u32, u32),
    /// Lines of text under the caption, in red (a replay's warnings).
    pub notes: Vec<String>,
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
            size: (900, 700),
            notes: vec![],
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
const MARGIN: u32 = 20;
const X_LABEL_AREA: u32 = 55;
const Y_LABEL_AREA: u32 = 70;
const CAPTION: u32 = 40;

fn equalised(fig: &Figure) -> ((f64, f64), (f64, f64)) {
    let (xr, yr) = (fig.x_range, fig.y_range);
    if !fig.equal_aspect {
        return (xr, yr);
    }
    let w = (fig.size.0 - Y_LABEL_AREA - 2 * MARGIN) as f64;
    let h = (fig.size.1 - X_LABEL_AREA - CAPTION - 2 * MARGIN) as f64;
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

/// Lines longer than this are thinned before drawing (figures stay light; the data files keep
/// every point).
const MAX_POINTS: usize = 4000;

/// Every k-th point (and always the last), so that at most about `max` remain.
pub fn thin(pts: &[(f64, f64)], max: usize) -> Vec<(f64, f64)> {
    if pts.len() <= max {
        return pts.to_vec();
    }
    let k = pts.len().div_ceil(max);
    let mut out: Vec<(f64, f64)> = pts.iter().step_by(k).copied().collect();
    if let Some(last) = pts.last() {
        if out.last() != Some(last) {
            out.push(*last);
        }
    }
    out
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

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, fig: &Figure) -> Result<(), DrawError>
where
    DB::ErrorType: 'static,
{
    let e = |x: &dyn std::fmt::Display| DrawError(x.to_string());
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let (xr, yr) = equalised(fig);
    let mut chart = ChartBuilder::on(root)
        .caption(&fig.title, ("sans-serif", 22))
        .margin(MARGIN)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
        .map_err(|x| e(&x))?;
    chart
        .configure_mesh()
        .x_desc(&fig.x_label)
        .y_desc(&fig.y_label)
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .light_line_style(RGBColor(238, 238, 238))
        .bold_line_style(RGBColor(215, 215, 215))
        .draw()
        .map_err(|x| e(&x))?;
    for l in &fig.lines {
        let style = ShapeStyle {
            color: l.color.to_rgba(),
            filled: false,
            stroke_width: l.width,
        };
        let pieces = clip_polyline(&thin(&l.points, MAX_POINTS), xr, yr);
        let mut first = true;
        for piece in pieces {
            let anno = if l.dashed {
                chart
                    .draw_series(DashedLineSeries::new(piece, 8, 5, style))
                    .map_err(|x| e(&x))?
            } else {
                chart
                    .draw_series(LineSeries::new(piece, style))
                    .map_err(|x| e(&x))?
            };
            if first {
                if let Some(label) = &l.label {
                    let c = l.color;
                    anno.label(label.clone()).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 22, y)], c.stroke_width(3))
                    });
                }
                first = false;
            }
        }
    }
    for (n, v) in fig.vlines.iter().enumerate() {
        let row = (n % 4) as f64;
        let style = v.color.stroke_width(1);
        chart
            .draw_series(DashedLineSeries::new(
                vec![(v.x, yr.0), (v.x, yr.1)],
                4,
                4,
                style,
            ))
            .map_err(|x| e(&x))?;
        chart
            .draw_series(std::iter::once(Text::new(
                v.label.clone(),
                (v.x, yr.1 - (0.03 + 0.035 * row) * (yr.1 - yr.0)),
                ("sans-serif", 13).into_font().color(&v.color),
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
        chart
            .draw_series(std::iter::once(
                EmptyElement::at(m.at)
                    + Text::new(
                        m.label.clone(),
                        (8, -18),
                        ("sans-serif", 15).into_font().color(&c),
                    ),
            ))
            .map_err(|x| e(&x))?;
    }
    if fig.lines.iter().any(|l| l.label.is_some()) {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 15))
            .draw()
            .map_err(|x| e(&x))?;
    }
    root.present().map_err(|x| e(&x))?;
    let red = RGBColor(190, 20, 20);
    for (k, note) in fig.notes.iter().enumerate() {
        let text: String = if note.chars().count() > 130 {
            note.chars().take(129).chain(['…']).collect()
        } else {
            note.clone()
        };
        root.draw(&Text::new(
            text,
            (
                (MARGIN + Y_LABEL_AREA + 8) as i32,
                (MARGIN + CAPTION + 6 + 15 * k as u32) as i32,
            ),
            ("sans-serif", 12).into_font().color(&red),
        ))
        .map_err(|x| e(&x))?;
    }
    Ok(())
}

/// The figure as SVG text.
pub fn render_svg(fig: &Figure) -> Result<String, DrawError> {
    register_font();
    let mut s = String::new();
    {
        let root = SVGBackend::with_string(&mut s, fig.size).into_drawing_area();
        draw(&root, fig)?;
    }
    Ok(s)
}

/// Render the figure as a PNG file at `path` (plotters' bitmap encoder).
pub fn render_png_file(fig: &Figure, path: &Path) -> Result<(), DrawError> {
    register_font();
    let root = BitMapBackend::new(path, fig.size).into_drawing_area();
    draw(&root, fig)
}

/// Write `stem.svg` and `stem.png` into `dir`, each atomically.
pub fn write_figure(dir: &Path, stem: &str, fig: &Figure) -> Result<(), ReportError> {
    let (svg_path, png_path) = (
        dir.join(format!("{stem}.svg")),
        dir.join(format!("{stem}.png")),
    );
    let svg = render_svg(fig).map_err(|source| ReportError::Draw {
        path: svg_path.clone(),
        source,
    })?;
    atomic_write(&svg_path, svg.as_bytes())?;
    atomic_write_with(&png_path, |tmp| {
        render_png_file(fig, tmp).map_err(|source| ReportError::Draw {
            path: png_path.clone(),
            source,
        })
    })?;
    Ok(())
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
    }
}
