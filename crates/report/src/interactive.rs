//! Interactive plots of the report: each run's R-X trajectory (over the zones and
//! blinders), δ(t), Δω(t) and |I|(t) on canvases that zoom (wheel), pan (drag) and reset
//! (double click); hovering any of them shows t, R, X, |I|, δ, Δω and the relay's state at
//! that instant, marked on all four.
//!
//! No library: [`SCRIPT`] is ~200 lines of plain JavaScript written for these four plot
//! kinds (an R-X plane is a parametric curve with equal axis scales and characteristic
//! outlines, which general chart libraries draw poorly), so the page stays one
//! self-contained file with nothing vendored. Data are embedded per run as JSON, thinned
//! (Ramer–Douglas–Peucker, a quarter pixel at the plots' default frames, every event row
//! kept) and rounded to 5 significant digits.

use gfmswing_relay::state::states_at;
use gfmswing_relay::{RelayEvent, RelaySettings};
use gfmswing_study::run::RunResult;
use gfmswing_study::scenario::Scenario;
use maud::{html, Markup, PreEscaped};
use serde_json::{json, Value};

use crate::figures::{level_color, strategy_color};
use crate::plot::simplify;

/// Canvas size (CSS px) the thinning tolerance refers to.
const W: f64 = 560.0;
const H: f64 = 420.0;
/// Thinning tolerance at the default frame (px): zooming in 4× stays within a pixel.
const TOL_PX: f64 = 0.25;

fn hex(c: plotters::style::RGBColor) -> String {
    format!("#{:02x}{:02x}{:02x}", c.0, c.1, c.2)
}

/// 5 significant digits, as a JSON number (NaN/∞ as null).
fn round5(v: f64) -> Value {
    if !v.is_finite() {
        return Value::Null;
    }
    if v == 0.0 {
        return json!(0.0);
    }
    let p = 4 - v.abs().log10().floor() as i32;
    let f = 10f64.powi(p.clamp(-300, 300));
    json!((v * f).round() / f)
}

/// The relay's state at each row (`gfmswing_relay::state::states_at`; at an event
/// instant the first row is the state before the switching) as a sentence — "inside MID;
/// PSB on; Z2, Z3 picked up; Z1 tripped" — as an index into a table of distinct sentences.
fn relay_states(events: &[RelayEvent], t: &[f64]) -> (Vec<usize>, Vec<String>) {
    let before: Vec<bool> = (0..t.len())
        .map(|k| k + 1 < t.len() && t[k + 1] == t[k])
        .collect();
    let mut table: Vec<String> = Vec::new();
    let out = states_at(events, t, &before)
        .iter()
        .map(|st| {
            let mut parts = vec![
                match st.region {
                    None => "outside the blinders".to_string(),
                    Some(_) => format!("inside {}", st.region_name()),
                },
                if st.psb { "PSB on" } else { "PSB off" }.to_string(),
            ];
            let names = |v: Vec<&str>| v.join(", ");
            if !st.picked_up.is_empty() {
                parts.push(format!(
                    "{} picked up",
                    names(st.picked_up.iter().map(|z| z.name()).collect())
                ));
            }
            if !st.tripped.is_empty() {
                parts.push(format!(
                    "{} tripped",
                    names(st.tripped.iter().map(|e| e.name()).collect())
                ));
            }
            let s = parts.join("; ");
            match table.iter().position(|x| *x == s) {
                Some(i) => i,
                None => {
                    table.push(s);
                    table.len() - 1
                }
            }
        })
        .collect();
    (out, table)
}

/// Rows to embed: the union of the thinned R-X path and the three time series (each at its
/// default frame), plus every row at a repeated time stamp (event instants).
fn kept_rows(series: &[Vec<(f64, f64)>], t: &[f64]) -> Vec<usize> {
    let n = t.len();
    let mut keep = vec![false; n];
    for s in series {
        let finite: Vec<(usize, (f64, f64))> = s
            .iter()
            .copied()
            .enumerate()
            .filter(|(_, p)| p.0.is_finite() && p.1.is_finite())
            .collect();
        if finite.is_empty() {
            continue;
        }
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for (_, p) in &finite {
            x0 = x0.min(p.0);
            x1 = x1.max(p.0);
            y0 = y0.min(p.1);
            y1 = y1.max(p.1);
        }
        let scale = (W / (x1 - x0).max(1e-12), H / (y1 - y0).max(1e-12));
        // Tag each point with its row through an exact third coordinate: simplify works on
        // pairs, so run it on the points and map back by position.
        let pts: Vec<(f64, f64)> = finite.iter().map(|(_, p)| *p).collect();
        let kept = simplify(&pts, scale, TOL_PX);
        let mut j = 0;
        for q in kept {
            while j < pts.len() && pts[j] != q {
                j += 1;
            }
            if j < pts.len() {
                keep[finite[j].0] = true;
                j += 1;
            }
        }
    }
    for k in 0..n {
        if (k > 0 && t[k - 1] == t[k]) || (k + 1 < n && t[k + 1] == t[k]) {
            keep[k] = true;
        }
    }
    if n > 0 {
        keep[0] = true;
        keep[n - 1] = true;
    }
    (0..n).filter(|&k| keep[k]).collect()
}

/// The characteristics drawn on the R-X canvas: zone circles and blinder outlines.
fn characteristics(relay: &RelaySettings) -> Vec<Value> {
    let pts = |z: Vec<num_complex::Complex64>| -> Value {
        Value::Array(
            z.iter()
                .map(|z| json!([round5(z.re), round5(z.im)]))
                .collect(),
        )
    };
    let mut v = Vec::new();
    for (z, c) in relay.zones.iter().zip(["#6e6e6e", "#969696", "#b9b9b9"]) {
        if z.enabled {
            v.push(json!({"name": z.zone.name(), "color": c, "dash": false,
                "pts": pts(z.characteristic().outline(90))}));
        }
    }
    for ((name, ch), l) in relay.blinder_levels().into_iter().zip([
        gfmswing_relay::Level::Outer,
        gfmswing_relay::Level::Middle,
        gfmswing_relay::Level::Inner,
    ]) {
        v.push(
            json!({"name": name.to_uppercase(), "color": hex(level_color(l)), "dash": true,
            "pts": pts(ch.outline(4))}),
        );
    }
    v
}

/// One run's data for [`SCRIPT`].
pub fn run_data(sc: &Scenario, r: &RunResult) -> Value {
    let tr = &r.trace;
    let z: Vec<(f64, f64)> = (0..tr.len())
        .map(|k| {
            let z = tr.z_app(k);
            if tr.faulted[k] {
                (f64::NAN, f64::NAN)
            } else {
                (z.re, z.im)
            }
        })
        .collect();
    let d: Vec<f64> = tr.delta.iter().map(|d| d.to_degrees()).collect();
    let i: Vec<f64> = tr.i_line.iter().map(|i| i.norm()).collect();
    let series = [
        z.clone(),
        tr.t.iter().copied().zip(d.iter().copied()).collect(),
        tr.t.iter().copied().zip(tr.dw.iter().copied()).collect(),
        tr.t.iter().copied().zip(i.iter().copied()).collect(),
    ];
    let rows = kept_rows(&series, &tr.t);
    let t: Vec<f64> = rows.iter().map(|&k| tr.t[k]).collect();
    let (state, states) = relay_states(&r.relay.events, &t);
    let col = |v: &dyn Fn(usize) -> f64| -> Value {
        Value::Array(rows.iter().map(|&k| round5(v(k))).collect())
    };
    json!({
        "title": sc.name,
        "color": hex(strategy_color(sc.strategy())),
        "t": Value::Array(t.iter().map(|v| round5(*v)).collect()),
        "r": col(&|k| z[k].0),
        "x": col(&|k| z[k].1),
        "i": col(&|k| i[k]),
        "d": col(&|k| d[k]),
        "w": col(&|k| tr.dw[k]),
        "s": state,
        "states": states,
        "chars": characteristics(&sc.relay),
    })
}

/// A run's interactive panel: its data (JSON, with `</` escaped so it cannot close the
/// script element) and four canvases that [`SCRIPT`] fills.
pub fn run_panel(id: &str, sc: &Scenario, r: &RunResult) -> Markup {
    let data = run_data(sc, r).to_string().replace("</", "<\\/");
    html! {
        div.iplot data-id=(id) {
            script type="application/json" id={ "data-" (id) } { (PreEscaped(data)) }
            div.iplots {
                canvas data-kind="rx" {}
                canvas data-kind="d" {}
                canvas data-kind="w" {}
                canvas data-kind="i" {}
            }
            div.readout { "Hover a plot to read t, R, X, |I|, δ, Δω and the relay state; wheel to zoom, drag to pan, double-click to reset." }
        }
    }
}

/// The page's script: draws every `div.iplot` (see the module doc). Each canvas gets
/// `data-rendered="1"` once drawn (the browser test checks it).
pub const SCRIPT: &str = include_str!("../assets/interactive.js");

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_keep_five_significant_digits() {
        assert_eq!(round5(0.123456789), json!(0.12346));
        assert_eq!(round5(-1234.5678), json!(-1234.6));
        assert_eq!(round5(6.0221e23), json!(6.0221e23));
        assert_eq!(round5(f64::NAN), Value::Null);
    }

    /// The state after each instant follows the event log: regions entered and left, PSB,
    /// trips latched.
    #[test]
    fn relay_state_follows_the_events() {
        let ev = |t, el: &str, k: &str| RelayEvent::from_names(t, el, k).unwrap();
        let events = [
            ev(1.0, "OUT", "entered"),
            ev(1.2, "PSB", "on"),
            ev(1.5, "OUT", "left"),
            ev(2.0, "OST", "trip"),
        ];
        // 2.0 appears twice: the row before the trip, then the row after it.
        let (s, table) = relay_states(&events, &[0.5, 1.0, 1.3, 1.6, 2.0, 2.0]);
        let got: Vec<&str> = s.iter().map(|&i| table[i].as_str()).collect();
        assert_eq!(
            got,
            [
                "outside the blinders; PSB off",
                "inside OUT; PSB off",
                "inside OUT; PSB on",
                "outside the blinders; PSB on",
                "outside the blinders; PSB on",
                "outside the blinders; PSB on; OST tripped",
            ]
        );
    }
}
