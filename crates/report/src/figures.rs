//! The figures protection engineers expect: R-X planes with relay characteristics, P-δ
//! curves, δ(t) and phase portraits. Built on [`crate::plot`].

use gfmswing_model::{LimiterKind, Strategy};
use gfmswing_relay::{Element, EventKind, Level, RelayEvent, RelaySettings};
use num_complex::Complex64;
use plotters::style::RGBColor;

use crate::plot::{Figure, Line, Marker};

pub const BLUE: RGBColor = RGBColor(31, 119, 180);
pub const RED: RGBColor = RGBColor(214, 39, 40);
pub const GREEN: RGBColor = RGBColor(44, 160, 44);
pub const BLACK: RGBColor = RGBColor(0, 0, 0);
pub const GREY: RGBColor = RGBColor(110, 110, 110);
pub const PURPLE: RGBColor = RGBColor(148, 103, 189);
pub const BROWN: RGBColor = RGBColor(140, 86, 75);
pub const PINK: RGBColor = RGBColor(227, 119, 194);
pub const ORANGE: RGBColor = RGBColor(255, 127, 14);
/// Colours for categories (heat-map classes, overlaid runs that share a strategy).
pub const CATEGORY: [RGBColor; 9] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];
/// Closed-form theory curves: a colour no characteristic or strategy uses.
pub const TEAL: RGBColor = RGBColor(0, 150, 160);

/// The colour a strategy is drawn in, everywhere.
pub fn strategy_color(s: Strategy) -> RGBColor {
    match s {
        Strategy::Gfm(LimiterKind::None) => BLUE,
        Strategy::Gfm(LimiterKind::Variable) => RED,
        Strategy::Gfm(LimiterKind::Adaptive) => GREEN,
        Strategy::Sg => BLACK,
        Strategy::Gfm(
            LimiterKind::SatCircular | LimiterKind::SatD | LimiterKind::SatQ | LimiterKind::Hybrid,
        ) => ORANGE,
    }
}

fn pts(z: &[Complex64]) -> Vec<(f64, f64)> {
    z.iter().map(|z| (z.re, z.im)).collect()
}

/// An R-X figure with the relay's Z1–Z3 mho circles and OUT/MID/INN blinder quadrilaterals,
/// equal axis scaling, framed around the detection area.
pub fn rx_figure(title: &str, relay: &RelaySettings) -> Figure {
    let mut f = Figure::new(title, "R (pu)", "X (pu)");
    f.equal_aspect = true;
    f.size = (900, 800);
    let outer = relay.outer_char().corners();
    let (mut r0, mut r1, mut x0, mut x1) = (0.0_f64, 0.0_f64, 0.0_f64, 0.0_f64);
    for z in outer.iter().chain(
        relay
            .zones
            .iter()
            .flat_map(|z| z.characteristic().corners())
            .collect::<Vec<_>>()
            .iter(),
    ) {
        r0 = r0.min(z.re);
        r1 = r1.max(z.re);
        x0 = x0.min(z.im);
        x1 = x1.max(z.im);
    }
    let (dr, dx) = (0.45 * (r1 - r0), 0.2 * (x1 - x0));
    f.x_range = (r0 - dr, r1 + dr);
    f.y_range = (x0 - dx, x1 + dx);
    let shades = [GREY, RGBColor(150, 150, 150), RGBColor(185, 185, 185)];
    for (z, c) in relay.zones.iter().zip(shades) {
        if z.enabled {
            let mut l = Line::new(
                format!("{} mho {:.2} pu", z.zone.name(), z.reach_pu),
                pts(&z.characteristic().outline(180)),
                c,
            );
            l.width = 1;
            f.lines.push(l);
        }
    }
    for ((name, ch), c) in relay
        .blinder_levels()
        .into_iter()
        .zip([PURPLE, BROWN, PINK])
    {
        let mut l = Line::new(
            format!("{} blinder", name.to_uppercase()),
            pts(&ch.outline(4)),
            c,
        );
        l.width = 1;
        l.dashed = true;
        f.lines.push(l);
    }
    f
}

/// Widen an R-X figure's view to include `pts` (finite ones), but never beyond `cap` times
/// the relay-centred frame, so a trajectory running off to infinity does not shrink the
/// characteristics to a dot.
pub fn include_points(f: &mut Figure, pts: &[(f64, f64)], cap: f64) {
    let (x0, x1) = f.x_range;
    let (y0, y1) = f.y_range;
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let (hx, hy) = (0.5 * (x1 - x0) * cap, 0.5 * (y1 - y0) * cap);
    let (mut a, mut b, mut c, mut d) = (x0, x1, y0, y1);
    for &(x, y) in pts {
        if x.is_finite() && y.is_finite() && (x - cx).abs() <= hx && (y - cy).abs() <= hy {
            a = a.min(x);
            b = b.max(x);
            c = c.min(y);
            d = d.max(y);
        }
    }
    let (mx, my) = (0.04 * (b - a), 0.04 * (d - c));
    f.x_range = (
        a.min(x0) - if a < x0 { mx } else { 0.0 },
        b.max(x1) + if b > x1 { mx } else { 0.0 },
    );
    f.y_range = (
        c.min(y0) - if c < y0 { my } else { 0.0 },
        d.max(y1) + if d > y1 { my } else { 0.0 },
    );
}

/// One label per instant with relay activity (PSB changes and trips), listing everything that
/// happened then: `(t_s, "PSB on, Z1 trip")`.
pub fn event_marks(events: &[RelayEvent]) -> Vec<(f64, String)> {
    let mut marks: Vec<(f64, String)> = Vec::new();
    for e in events
        .iter()
        .filter(|e| e.element == Element::Psb || e.event == EventKind::Trip)
    {
        let text = format!("{} {}", e.element, e.event.label());
        match marks.last_mut() {
            Some((t, label)) if (*t - e.t_s).abs() < 1e-9 => {
                label.push_str(", ");
                label.push_str(&text);
            }
            _ => marks.push((e.t_s, text)),
        }
    }
    marks
}

/// Mark the relay's activity on an R-X figure: every blinder crossing (at most 400) as a
/// dot in the blinder's colour (one legend entry per blinder level that was crossed), so
/// the scheme's timing can be read off the figure, and every instant with PSB or trip
/// events (at most 12, [`event_marks`]) as a black dot numbered 1, 2, … with the numbered
/// list in the figure's notes box (labels at the trajectory would overlap). `at(t)` is the
/// figure's impedance at time `t`, if it has one.
pub fn mark_relay_events(
    rx: &mut Figure,
    events: &[RelayEvent],
    at: impl Fn(f64) -> Option<(f64, f64)>,
) {
    let level = |e: &RelayEvent| match e.element {
        Element::Region(l) => Some(l),
        Element::Psb | Element::Psd | Element::Ost | Element::Zone(_) => None,
    };
    let mut crossed: Vec<Level> = Vec::new();
    for (e, l) in events.iter().filter_map(|e| Some((e, level(e)?))).take(400) {
        if let Some(p) = at(e.t_s) {
            rx.markers.push(Marker {
                label: String::new(),
                at: p,
                color: level_color(l),
                dot: true,
            });
            if !crossed.contains(&l) {
                crossed.push(l);
            }
        }
    }
    crossed.sort_by_key(|l| match l {
        Level::Outer => 0,
        Level::Middle => 1,
        Level::Inner => 2,
    });
    for l in crossed {
        rx.marker_legend
            .push((format!("{} blinder crossed", level_name(l)), level_color(l)));
    }
    let mut n = 0;
    for (t, label) in event_marks(events).into_iter().take(12) {
        if let Some(p) = at(t) {
            n += 1;
            rx.markers.push(Marker {
                label: n.to_string(),
                at: p,
                color: BLACK,
                dot: true,
            });
            rx.notes.push(format!("{n}: {t:.3} s  {label}"));
        }
    }
}

/// The colour of a blinder level's line and crossing dots.
pub fn level_color(l: Level) -> RGBColor {
    match l {
        Level::Outer => PURPLE,
        Level::Middle => BROWN,
        Level::Inner => PINK,
    }
}

fn level_name(l: Level) -> &'static str {
    match l {
        Level::Outer => "OUTER",
        Level::Middle => "MIDDLE",
        Level::Inner => "INNER",
    }
}
