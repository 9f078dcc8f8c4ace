//! Heat maps of sweep results: one cell per (x, y) point, coloured by the relay's verdict,
//! a margin or any other results column, with a legend; SVG and PNG.
//!
//! The map is built in two steps so that it can be checked: [`heat_map`] turns a results
//! table into cells (pure data), [`write_map`] draws them. Axes whose values form a grid are
//! drawn as cells, one per distinct value (in index space, so log-spaced and irregular axes
//! get equal cells, labelled with their values); scattered samples (random axes) are drawn
//! as dots at their values.

use std::path::{Path, PathBuf};

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::coord::Shift;
use plotters::prelude::*;

use gfmswing_relay::Verdict;
use gfmswing_store::{atomic_write, atomic_write_with, ensure_dir, TableIo};
use gfmswing_study::scenario;
use gfmswing_study::table::{Column, Table};

use crate::plot::register_font;
use crate::{DrawError, ReportError};

/// A map that cannot be drawn as asked (exit code 2).
#[derive(Debug, thiserror::Error)]
pub enum MapError {
    #[error("{flag} `{name}` is not a column of the results; columns: {columns}")]
    NoColumn {
        flag: &'static str,
        name: String,
        columns: String,
    },
    #[error("--color margin: the results have no margin column (ask for one with `margins = [...]` in the sweep file)")]
    NoMarginColumn,
    #[error("--color margin: the results have several margins; name one of {names}")]
    SeveralMargins { names: String },
    #[error("--where {name}={want}: {reason}")]
    Filter {
        name: String,
        want: String,
        reason: String,
    },
    #[error("--where `{arg}`: expected COLUMN=VALUE")]
    FilterSyntax { arg: String },
    #[error("no results rows to draw (check --where)")]
    NoRows,
    #[error("rows {a} and {b} both fall in the cell {cell}; they differ in {differ}: keep one value with --where FIELD=VALUE")]
    CellClash {
        a: usize,
        b: usize,
        /// `x = value, y = value`.
        cell: String,
        differ: String,
    },
    #[error("--out {}: give a file name ending in .svg or .png (both are written)", out.display())]
    OutName { out: PathBuf },
    #[error("{}: cannot read results: {source}", path.display())]
    Unreadable {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: not a results file: {source}", path.display())]
    NotResults {
        path: PathBuf,
        #[source]
        source: gfmswing_store::ParquetError,
    },
}

/// What to draw.
#[derive(Debug, Clone, PartialEq)]
pub struct MapRequest {
    /// Results column on the horizontal axis (a swept field, e.g. `controls.h_s`).
    pub x: String,
    pub y: String,
    /// `verdict`, `margin` (the only `margin.*` column) or any results column.
    pub color: String,
    /// Keep only rows where each column equals the value (as written in results.csv).
    pub filters: Vec<(String, String)>,
    pub title: Option<String>,
}

/// A value on an axis.
#[derive(Debug, Clone, PartialEq)]
pub enum Key {
    Num(f64),
    Text(String),
}

impl std::fmt::Display for Key {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Key::Num(x) => write!(f, "{}", short(*x)),
            Key::Text(s) => f.write_str(s),
        }
    }
}

/// A compact label for a tick (4 significant digits).
fn short(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let e = x.abs().log10().floor() as i32;
    if (-3..5).contains(&e) {
        let decimals = (3 - e).max(0) as usize;
        let s = format!("{x:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        format!("{x:.3e}")
    }
}

/// What one cell shows.
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    /// No point of the sweep lies here.
    NoRun,
    /// The point's run failed (its `error` column is set).
    Failed,
    /// A category (index into [`Scale::Categories`]).
    Category(usize),
    /// A number on the continuous scale.
    Number(f64),
    /// The run worked but the colour column has no value (e.g. a margin outside the range).
    NoValue,
}

/// How colours map to values.
#[derive(Debug, Clone, PartialEq)]
pub enum Scale {
    Categories(Vec<(String, RGBColor)>),
    Continuous { min: f64, max: f64 },
}

/// The drawn points.
#[derive(Debug, Clone, PartialEq)]
pub enum Layout {
    /// `cells[iy][ix]` for the distinct values `xs`, `ys`.
    Grid {
        xs: Vec<Key>,
        ys: Vec<Key>,
        cells: Vec<Vec<Cell>>,
    },
    /// Each point at its (x, y) values.
    Points(Vec<(f64, f64, Cell)>),
}

/// A heat map ready to draw.
#[derive(Debug, Clone, PartialEq)]
pub struct HeatMap {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    /// The colour column.
    pub color: String,
    pub scale: Scale,
    pub layout: Layout,
}

impl HeatMap {
    /// The category label or number of a grid cell, as text (`None` off the grid).
    pub fn cell_text(&self, ix: usize, iy: usize) -> Option<String> {
        let Layout::Grid { cells, .. } = &self.layout else {
            return None;
        };
        Some(match cells.get(iy)?.get(ix)? {
            Cell::NoRun => "no run".into(),
            Cell::Failed => "run failed".into(),
            Cell::NoValue => "no value".into(),
            Cell::Number(x) => format!("{x}"),
            Cell::Category(k) => match &self.scale {
                Scale::Categories(c) => c[*k].0.clone(),
                Scale::Continuous { .. } => unreachable!("categories only on a categorical scale"),
            },
        })
    }
}

/// The colour of a verdict in every map.
pub fn verdict_color(v: Verdict) -> RGBColor {
    match v {
        Verdict::Correct => RGBColor(44, 160, 44),
        Verdict::NoSwing => RGBColor(186, 228, 179),
        Verdict::ZoneTripOnStableSwing => RGBColor(255, 127, 14),
        Verdict::FalseOst => RGBColor(214, 39, 40),
        Verdict::MissedOst => RGBColor(148, 103, 189),
        Verdict::ZoneTripBeforeOst => RGBColor(140, 86, 75),
        Verdict::NotDetected => RGBColor(227, 119, 194),
    }
}

/// The verdicts in the order of the map legend: the good ones first.
const VERDICT_ORDER: [Verdict; 7] = [
    Verdict::Correct,
    Verdict::NoSwing,
    Verdict::ZoneTripOnStableSwing,
    Verdict::FalseOst,
    Verdict::MissedOst,
    Verdict::ZoneTripBeforeOst,
    Verdict::NotDetected,
];
use crate::figures::CATEGORY as PALETTE;
const FAILED: RGBColor = RGBColor(70, 70, 70);
const NO_VALUE: RGBColor = RGBColor(200, 200, 200);
const NO_RUN: RGBColor = RGBColor(255, 255, 255);

/// Viridis, sampled at nine stops and interpolated linearly; `u` in [0, 1].
pub fn viridis(u: f64) -> RGBColor {
    const STOPS: [(u8, u8, u8); 9] = [
        (68, 1, 84),
        (71, 44, 122),
        (59, 81, 139),
        (44, 113, 142),
        (33, 144, 141),
        (39, 173, 129),
        (92, 200, 99),
        (170, 220, 50),
        (253, 231, 37),
    ];
    let u = if u.is_finite() {
        u.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = u * (STOPS.len() - 1) as f64;
    let k = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - k as f64;
    let mix = |a: u8, b: u8| (a as f64 + f * (b as f64 - a as f64)).round() as u8;
    let (a, b) = (STOPS[k], STOPS[k + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

fn names(t: &Table) -> String {
    t.columns
        .iter()
        .map(|(n, _)| n.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

fn column<'a>(t: &'a Table, name: &str, flag: &'static str) -> Result<&'a Column, MapError> {
    t.column(name).ok_or_else(|| MapError::NoColumn {
        flag,
        name: name.to_string(),
        columns: names(t),
    })
}

fn key_at(c: &Column, r: usize) -> Option<Key> {
    match c {
        Column::F64(v) => v[r].is_finite().then_some(Key::Num(v[r])),
        Column::I64(v) => v[r].map(|x| Key::Num(x as f64)),
        Column::Bool(v) => v[r].map(|b| Key::Text(b.to_string())),
        Column::Text(v) => Some(Key::Text(v[r].clone())),
    }
}

fn cell_text(c: &Column, r: usize) -> String {
    match c {
        Column::F64(v) => format!("{}", v[r]),
        Column::I64(v) => v[r].map(|x| x.to_string()).unwrap_or_default(),
        Column::Bool(v) => v[r].map(|b| b.to_string()).unwrap_or_default(),
        Column::Text(v) => v[r].clone(),
    }
}

/// Does row `r` of `c` equal `want` (as written in results.csv)?
fn matches(c: &Column, r: usize, want: &str) -> Result<bool, String> {
    Ok(match c {
        Column::F64(v) => {
            let w: f64 = want
                .parse()
                .map_err(|_| format!("`{want}` is not a number"))?;
            v[r] == w
        }
        Column::I64(v) => {
            let w: i64 = want
                .parse()
                .map_err(|_| format!("`{want}` is not an integer"))?;
            v[r] == Some(w)
        }
        Column::Bool(v) => {
            let w: bool = want
                .parse()
                .map_err(|_| format!("`{want}` is not true or false"))?;
            v[r] == Some(w)
        }
        Column::Text(v) => v[r] == want,
    })
}

/// Exact identity of a key (bits for numbers), for hashing.
fn ident(k: &Key) -> (u64, &str) {
    match k {
        Key::Num(x) => (x.to_bits(), ""),
        Key::Text(s) => (0, s.as_str()),
    }
}

/// The distinct keys of `c` over `rows` (numbers ascending, text in order of appearance) and
/// each row's index among them.
fn distinct(c: &Column, rows: &[usize]) -> (Vec<Key>, Vec<usize>) {
    let keys: Vec<Key> = rows
        .iter()
        .map(|&r| key_at(c, r).expect("rows without a key were dropped"))
        .collect();
    let mut out: Vec<Key> = Vec::new();
    {
        let mut seen = std::collections::HashSet::new();
        for k in &keys {
            if seen.insert(ident(k)) {
                out.push(k.clone());
            }
        }
    }
    if matches!(c, Column::F64(_) | Column::I64(_)) {
        out.sort_by(|a, b| match (a, b) {
            (Key::Num(x), Key::Num(y)) => x.total_cmp(y),
            _ => std::cmp::Ordering::Equal,
        });
    }
    let at: std::collections::HashMap<(u64, &str), usize> =
        out.iter().enumerate().map(|(i, k)| (ident(k), i)).collect();
    let index = keys.iter().map(|k| at[&ident(k)]).collect();
    (out, index)
}

/// The label of a field: its path and, if it has one, its unit from the scenario schema.
pub fn axis_label(field: &str) -> String {
    let schema = scenario::schema();
    let unit = schema.param(field).map(|p| p.unit).or_else(|| {
        // `events.K.name`: the unit of `name` in any event kind.
        let (array, rest) = field.split_once('.')?;
        let name = rest.split_once('.')?.1;
        schema
            .array(array)?
            .variants
            .iter()
            .flat_map(|v| &v.params)
            .find(|p| p.path == name)
            .map(|p| p.unit)
    });
    match unit {
        // `controls.h_s` already says "s"; `controls.d_p` gets "(pu)".
        Some(u) if !u.is_empty() && u != "-" && !field.ends_with(&format!("_{u}")) => {
            format!("{field} ({u})")
        }
        _ => field.to_string(),
    }
}

/// Turn results into a heat map (no drawing).
pub fn heat_map(t: &Table, req: &MapRequest) -> Result<HeatMap, MapError> {
    let xc = column(t, &req.x, "--x")?;
    let yc = column(t, &req.y, "--y")?;
    let color = match req.color.as_str() {
        "margin" => {
            let m: Vec<&str> = t
                .columns
                .iter()
                .map(|(n, _)| n.as_str())
                .filter(|n| n.starts_with("margin."))
                .collect();
            match m.as_slice() {
                [one] => one.to_string(),
                [] => return Err(MapError::NoMarginColumn),
                many => {
                    return Err(MapError::SeveralMargins {
                        names: many.join(", "),
                    })
                }
            }
        }
        other => other.to_string(),
    };
    let cc = column(t, &color, "--color")?;
    let errors: Option<&Vec<String>> = match t.column("error") {
        Some(Column::Text(v)) => Some(v),
        _ => None,
    };
    let mut rows: Vec<usize> = (0..t.rows()).collect();
    for (name, want) in &req.filters {
        let c = column(t, name, "--where")?;
        let mut kept = Vec::new();
        for &r in &rows {
            if matches(c, r, want).map_err(|reason| MapError::Filter {
                name: name.clone(),
                want: want.clone(),
                reason,
            })? {
                kept.push(r);
            }
        }
        rows = kept;
    }
    rows.retain(|&r| key_at(xc, r).is_some() && key_at(yc, r).is_some());
    if rows.is_empty() {
        return Err(MapError::NoRows);
    }
    let failed = |r: usize| errors.is_some_and(|e| !e[r].is_empty());
    let numeric = matches!(cc, Column::F64(_) | Column::I64(_));
    let scale = if numeric {
        let vals: Vec<f64> = rows
            .iter()
            .filter(|&&r| !failed(r))
            .filter_map(|&r| match key_at(cc, r) {
                Some(Key::Num(x)) => Some(x),
                _ => None,
            })
            .collect();
        let min = vals.iter().copied().fold(f64::INFINITY, f64::min);
        let max = vals.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Scale::Continuous {
            min: if min.is_finite() { min } else { 0.0 },
            max: if max.is_finite() { max } else { 1.0 },
        }
    } else {
        let mut cats: Vec<(String, RGBColor)> = Vec::new();
        if color == "verdict" || color.starts_with("verdict.") {
            for v in VERDICT_ORDER {
                if rows
                    .iter()
                    .any(|&r| !failed(r) && cell_text(cc, r) == v.as_str())
                {
                    cats.push((v.as_str().to_string(), verdict_color(v)));
                }
            }
            // A network sweep's verdicts, in the colours of the relay figures.
            for v in gfmswing_netrelay::NetVerdict::ALL {
                let name = v.as_str();
                if !cats.iter().any(|(n, _)| n == name)
                    && rows.iter().any(|&r| !failed(r) && cell_text(cc, r) == name)
                {
                    cats.push((name.to_string(), crate::netrelay::verdict_color(name)));
                }
            }
        }
        for &r in &rows {
            let s = cell_text(cc, r);
            if !failed(r) && !s.is_empty() && !cats.iter().any(|(n, _)| *n == s) {
                let c = PALETTE[cats.len() % PALETTE.len()];
                cats.push((s, c));
            }
        }
        Scale::Categories(cats)
    };
    let cell_of = |r: usize| -> Cell {
        if failed(r) {
            return Cell::Failed;
        }
        match &scale {
            Scale::Continuous { .. } => match key_at(cc, r) {
                Some(Key::Num(x)) => Cell::Number(x),
                _ => Cell::NoValue,
            },
            Scale::Categories(cats) => {
                let s = cell_text(cc, r);
                cats.iter()
                    .position(|(n, _)| *n == s)
                    .map(Cell::Category)
                    .unwrap_or(Cell::NoValue)
            }
        }
    };
    let (xs, x_index) = distinct(xc, &rows);
    let (ys, y_index) = distinct(yc, &rows);
    let both_numeric = matches!(xs[0], Key::Num(_)) && matches!(ys[0], Key::Num(_));
    let grid = !both_numeric || 2 * rows.len() >= xs.len() * ys.len();
    let layout = if grid {
        let mut cells = vec![vec![Cell::NoRun; xs.len()]; ys.len()];
        let mut owner: Vec<Vec<Option<usize>>> = vec![vec![None; xs.len()]; ys.len()];
        for (j, &r) in rows.iter().enumerate() {
            let (ix, iy) = (x_index[j], y_index[j]);
            if let Some(prev) = owner[iy][ix] {
                let differ: Vec<&str> = t
                    .columns
                    .iter()
                    .filter(|(n, c)| n != "point" && cell_text(c, prev) != cell_text(c, r))
                    .map(|(n, _)| n.as_str())
                    .take(4)
                    .collect();
                return Err(MapError::CellClash {
                    a: prev,
                    b: r,
                    cell: format!("{} = {}, {} = {}", req.x, xs[ix], req.y, ys[iy]),
                    differ: differ.join(", "),
                });
            }
            owner[iy][ix] = Some(r);
            cells[iy][ix] = cell_of(r);
        }
        Layout::Grid { xs, ys, cells }
    } else {
        Layout::Points(
            rows.iter()
                .map(|&r| {
                    let num = |c: &Column| match key_at(c, r) {
                        Some(Key::Num(x)) => x,
                        _ => f64::NAN,
                    };
                    (num(xc), num(yc), cell_of(r))
                })
                .collect(),
        )
    };
    let mut title = req
        .title
        .clone()
        .unwrap_or_else(|| format!("{color} over {} × {}", req.x, req.y));
    if !req.filters.is_empty() && req.title.is_none() {
        let f: Vec<String> = req
            .filters
            .iter()
            .map(|(k, v)| format!("{k} = {v}"))
            .collect();
        title.push_str(&format!(" ({})", f.join(", ")));
    }
    Ok(HeatMap {
        title,
        x_label: axis_label(&req.x),
        y_label: axis_label(&req.y),
        color,
        scale,
        layout,
    })
}

fn color_of(m: &HeatMap, c: &Cell) -> RGBColor {
    match c {
        Cell::NoRun => NO_RUN,
        Cell::Failed => FAILED,
        Cell::NoValue => NO_VALUE,
        Cell::Category(k) => match &m.scale {
            Scale::Categories(c) => c[*k].1,
            Scale::Continuous { .. } => NO_VALUE,
        },
        Cell::Number(x) => match m.scale {
            Scale::Continuous { min, max } => viridis(if max > min {
                (x - min) / (max - min)
            } else {
                0.5
            }),
            Scale::Categories(_) => NO_VALUE,
        },
    }
}

fn cells(m: &HeatMap) -> Vec<&Cell> {
    match &m.layout {
        Layout::Grid { cells, .. } => cells.iter().flatten().collect(),
        Layout::Points(p) => p.iter().map(|(_, _, c)| c).collect(),
    }
}

/// A grid axis of `n` cells: cell i spans [i − ½, i + ½], ticks at chosen centres.
struct CellAxis {
    n: usize,
    ticks: Vec<f64>,
}

impl Ranged for CellAxis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;
    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let f = (v + 0.5) / self.n as f64;
        limit.0 + (f * (limit.1 - limit.0) as f64).round() as i32
    }
    fn key_points<H: KeyPointHint>(&self, _hint: H) -> Vec<f64> {
        self.ticks.clone()
    }
    fn range(&self) -> std::ops::Range<f64> {
        -0.5..self.n as f64 - 0.5
    }
}

const SIZE: (u32, u32) = (1100, 780);
const LEGEND_W: u32 = 300;

type DrawResult = Result<(), DrawError>;

fn e<E: std::fmt::Display>(x: E) -> DrawError {
    DrawError(x.to_string())
}

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, m: &HeatMap) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(e)?;
    let (left, right) = root.split_horizontally(SIZE.0 - LEGEND_W);
    let font = |s: u32| ("sans-serif", s);
    match &m.layout {
        Layout::Grid { xs, ys, cells } => {
            // Cell i spans [i − ½, i + ½]; ticks sit at the centres of (at most ~12) cells.
            let ticks = |n: usize, most: usize| -> Vec<f64> {
                let step = n.div_ceil(most).max(1);
                (0..n).step_by(step).map(|i| i as f64).collect()
            };
            let axis = |n: usize, most: usize| CellAxis {
                n,
                ticks: ticks(n, most),
            };
            let mut chart = ChartBuilder::on(&left)
                .caption(&m.title, font(20))
                .margin(18)
                .x_label_area_size(60)
                .y_label_area_size(80)
                .build_cartesian_2d(axis(xs.len(), 12), axis(ys.len(), 16))
                .map_err(e)?;
            let label = |keys: &[Key], v: f64| {
                keys.get(v.round().max(0.0) as usize)
                    .map(|k| k.to_string())
                    .unwrap_or_default()
            };
            let xf = |v: &f64| label(xs, *v);
            let yf = |v: &f64| label(ys, *v);
            chart
                .configure_mesh()
                .disable_mesh()
                .x_desc(&m.x_label)
                .y_desc(&m.y_label)
                .x_label_formatter(&xf)
                .y_label_formatter(&yf)
                .label_style(font(14))
                .axis_desc_style(font(16))
                .draw()
                .map_err(e)?;
            let borders = xs.len() <= 40 && ys.len() <= 40;
            for (iy, row) in cells.iter().enumerate() {
                for (ix, c) in row.iter().enumerate() {
                    let (x, y) = (ix as f64, iy as f64);
                    let corners = [(x - 0.5, y - 0.5), (x + 0.5, y + 0.5)];
                    chart
                        .draw_series(std::iter::once(Rectangle::new(
                            corners,
                            color_of(m, c).filled(),
                        )))
                        .map_err(e)?;
                    if borders {
                        chart
                            .draw_series(std::iter::once(Rectangle::new(
                                corners,
                                WHITE.stroke_width(1),
                            )))
                            .map_err(e)?;
                    }
                }
            }
        }
        Layout::Points(points) => {
            let fin = |f: fn(&(f64, f64, Cell)) -> f64| {
                let v: Vec<f64> = points.iter().map(f).filter(|x| x.is_finite()).collect();
                let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                let pad = ((hi - lo).abs() * 0.04).max(1e-9);
                (lo - pad)..(hi + pad)
            };
            let mut chart = ChartBuilder::on(&left)
                .caption(&m.title, font(20))
                .margin(18)
                .x_label_area_size(60)
                .y_label_area_size(80)
                .build_cartesian_2d(fin(|p| p.0), fin(|p| p.1))
                .map_err(e)?;
            chart
                .configure_mesh()
                .x_desc(&m.x_label)
                .y_desc(&m.y_label)
                .label_style(font(14))
                .axis_desc_style(font(16))
                .light_line_style(RGBColor(240, 240, 240))
                .draw()
                .map_err(e)?;
            chart
                .draw_series(
                    points
                        .iter()
                        .map(|(x, y, c)| Circle::new((*x, *y), 5, color_of(m, c).filled())),
                )
                .map_err(e)?;
        }
    }
    draw_legend(&right, m)?;
    root.present().map_err(e)
}

fn draw_legend<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, m: &HeatMap) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let text = |s: &str, at: (i32, i32), size: u32| {
        area.draw(&Text::new(s.to_string(), at, ("sans-serif", size)))
            .map_err(e)
    };
    let all = cells(m);
    let count = |want: &dyn Fn(&Cell) -> bool| all.iter().filter(|c| want(c)).count();
    let mut y = 70;
    text(&m.color, (10, y - 28), 17)?;
    let entry = |y: i32, color: RGBColor, label: &str| -> DrawResult {
        area.draw(&Rectangle::new([(12, y), (32, y + 18)], color.filled()))
            .map_err(e)?;
        area.draw(&Rectangle::new(
            [(12, y), (32, y + 18)],
            BLACK.stroke_width(1),
        ))
        .map_err(e)?;
        text(label, (40, y + 2), 14)
    };
    match &m.scale {
        Scale::Categories(cats) => {
            for (k, (name, color)) in cats.iter().enumerate() {
                let n = count(&|c| *c == Cell::Category(k));
                // Verdicts and ground truths as a person reads them ("missed OST"), the
                // file's name otherwise.
                let shown = gfmswing_relay::Verdict::parse(name)
                    .map(|v| v.label())
                    .or_else(|| gfmswing_relay::GroundTruth::parse(name).map(|g| g.label()))
                    .unwrap_or(name);
                entry(y, *color, &format!("{shown} ({n})"))?;
                y += 26;
            }
        }
        Scale::Continuous { min, max } => {
            let (top, h) = (y, 300);
            for k in 0..h {
                let u = 1.0 - k as f64 / (h - 1) as f64;
                area.draw(&Rectangle::new(
                    [(12, top + k), (36, top + k + 1)],
                    viridis(u).filled(),
                ))
                .map_err(e)?;
            }
            area.draw(&Rectangle::new(
                [(12, top), (36, top + h)],
                BLACK.stroke_width(1),
            ))
            .map_err(e)?;
            let marks: Vec<(f64, f64)> = if max > min {
                vec![(1.0, *max), (0.5, 0.5 * (min + max)), (0.0, *min)]
            } else {
                vec![(0.5, *min)]
            };
            for (u, v) in marks {
                let yy = top + ((1.0 - u) * (h - 1) as f64) as i32;
                area.draw(&PathElement::new(vec![(36, yy), (42, yy)], BLACK))
                    .map_err(e)?;
                text(&short(v), (46, yy - 7), 14)?;
            }
            y = top + h + 20;
        }
    }
    for (cell, color, label) in [
        (Cell::Failed, FAILED, "run failed"),
        (Cell::NoValue, NO_VALUE, "no value"),
        (Cell::NoRun, NO_RUN, "no run"),
    ] {
        let n = count(&|c| *c == cell);
        if n > 0 {
            entry(y, color, &format!("{label} ({n})"))?;
            y += 26;
        }
    }
    Ok(())
}

/// The map as SVG text.
pub fn render_svg(m: &HeatMap) -> Result<String, DrawError> {
    register_font();
    let mut s = String::new();
    {
        let root = SVGBackend::with_string(&mut s, SIZE).into_drawing_area();
        draw(&root, m)?;
    }
    Ok(s)
}

/// The SVG and PNG paths for `--out FILE.svg` (or `FILE.png`): both, same stem.
pub fn out_paths(out: &Path) -> Result<(PathBuf, PathBuf), MapError> {
    match out.extension().and_then(|x| x.to_str()) {
        Some("svg") | Some("png") => Ok((out.with_extension("svg"), out.with_extension("png"))),
        _ => Err(MapError::OutName {
            out: out.to_path_buf(),
        }),
    }
}

/// Draw `m` to `FILE.svg` and `FILE.png` (each atomically).
pub fn write_map(m: &HeatMap, out: &Path) -> Result<(PathBuf, PathBuf), ReportError> {
    let (svg, png) = out_paths(out)?;
    if let Some(dir) = svg.parent().filter(|d| !d.as_os_str().is_empty()) {
        ensure_dir(dir)?;
    }
    let fail = |p: &Path, source: DrawError| ReportError::Draw {
        path: p.to_path_buf(),
        source,
    };
    let text = render_svg(m).map_err(|x| fail(&svg, x))?;
    atomic_write(&svg, text.as_bytes())?;
    atomic_write_with(&png, |tmp| {
        register_font();
        let root = BitMapBackend::new(tmp, SIZE).into_drawing_area();
        draw(&root, m).map_err(|source| ReportError::Draw {
            path: png.clone(),
            source,
        })
    })?;
    Ok((svg, png))
}

/// Read a results file (`results.parquet`, or a folder holding one).
pub fn load_results(path: &Path) -> Result<Table, MapError> {
    let file = if path.is_dir() {
        path.join("results.parquet")
    } else {
        path.to_path_buf()
    };
    let bytes =
        gfmswing_study::read_limited(&file, gfmswing_study::DATA_LIMIT).map_err(|source| {
            MapError::Unreadable {
                path: file.clone(),
                source,
            }
        })?;
    Table::from_parquet(bytes).map_err(|source| MapError::NotResults { path: file, source })
}

/// The `map` command: read results, build the map (titled with the sweep's name from the
/// `sweep.json` beside them, if any), write SVG and PNG.
pub fn map_file(
    results: &Path,
    req: &MapRequest,
    out: &Path,
) -> Result<(HeatMap, PathBuf, PathBuf), ReportError> {
    out_paths(out)?;
    let t = load_results(results)?;
    let mut m = heat_map(&t, req)?;
    if req.title.is_none() {
        let dir = if results.is_dir() {
            Some(results)
        } else {
            results.parent()
        };
        let name = dir
            .and_then(|d| gfmswing_study::read_text_limited(&d.join("sweep.json")).ok())
            .and_then(|s| serde_json::from_str::<serde_json::Value>(&s).ok())
            .and_then(|j| j["name"].as_str().map(str::to_string));
        if let Some(n) = name {
            m.title = format!("{n}: {}", m.title);
        }
    }
    let (svg, png) = write_map(&m, out)?;
    Ok((m, svg, png))
}

/// Parse `--where COLUMN=VALUE` arguments.
pub fn parse_filters(args: &[String]) -> Result<Vec<(String, String)>, MapError> {
    args.iter()
        .map(|a| {
            a.split_once('=')
                .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
                .ok_or_else(|| MapError::FilterSyntax { arg: a.clone() })
        })
        .collect()
}
