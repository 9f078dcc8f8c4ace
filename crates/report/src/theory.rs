//! `gfmswing theory`: the closed-form analysis of paper §III as tables (`trajectory.csv`,
//! `pdelta.csv`, `limiters.csv`, `critical.json`) and figures (`rx`, `pdelta`, `rx_limiters`).

use std::f64::consts::PI;
use std::fmt::Write as _;
use std::path::Path;

use crate::ReportError;
use gfmswing_model::{CurrentLimiter, LimiterKind, Strategy};
use gfmswing_store::table::CsvFloat as F;
use gfmswing_store::{atomic_write, ensure_dir, write_json};
use gfmswing_study::theory::{blinder_crossings, TheoryInputs};
use gfmswing_theory::{critical, equilibria, p_max, Trajectory};
use num_complex::Complex64;
use plotters::style::RGBColor;
use serde_json::{json, Value};

use crate::figures::{rx_figure, strategy_color, BLACK};
use crate::plot::{write_figure, Figure, Line, Marker};

const VARIABLE: Strategy = Strategy::Gfm(LimiterKind::Variable);
const ADAPTIVE: Strategy = Strategy::Gfm(LimiterKind::Adaptive);

/// Limited strategies are drawn first, so coinciding unlimited/SG segments stay visible.
fn draw_order(s: Strategy) -> u8 {
    match s {
        Strategy::Gfm(LimiterKind::Adaptive) => 0,
        Strategy::Gfm(LimiterKind::Variable) => 1,
        Strategy::Gfm(
            LimiterKind::SatCircular | LimiterKind::SatD | LimiterKind::SatQ | LimiterKind::Hybrid,
        ) => 2,
        Strategy::Gfm(LimiterKind::None) => 3,
        Strategy::Sg => 4,
    }
}

/// The closed-form R-X trajectories of `strategies` over the relay characteristics, with the
/// VI activation and release points M and N (at δ_th / δ_lim and 2π minus them), the arc
/// centre D and the relay location B marked (paper Figs. 5–8). Also returns the marked
/// points as JSON.
pub fn theory_rx(
    inp: &TheoryInputs,
    strategies: &[Strategy],
    title: &str,
) -> (Figure, serde_json::Map<String, Value>) {
    let sys = &inp.system;
    let var = inp.limiter(LimiterKind::Variable);
    let th = critical::delta_th(&sys.with_limiter(var));
    let lim = critical::delta_lim(&sys.with_limiter(var));
    let mut rx = rx_figure(title, &inp.relay);
    let mut order: Vec<Strategy> = strategies.to_vec();
    order.sort_by_key(|s| draw_order(*s));
    for s in order {
        let t = inp.trajectory(s);
        let line: Vec<(f64, f64)> = (1..2880)
            .map(|k| {
                let z = t.point((k as f64 * 0.125).to_radians()).z_app;
                (z.re, z.im)
            })
            .collect();
        let label = match s {
            Strategy::Gfm(LimiterKind::None) => "no limitation (eq. 13)".to_string(),
            Strategy::Gfm(LimiterKind::Variable) => "variable VI (eq. 22)".to_string(),
            Strategy::Gfm(LimiterKind::Adaptive) => "adaptive VI (eq. 24)".to_string(),
            Strategy::Gfm(k) => k.label().to_string(),
            Strategy::Sg => "synchronous generator".to_string(),
        };
        let mut l = Line::new(label, line, strategy_color(s));
        match s {
            // The SG's curve coincides with the unlimited GFM's (eq. 13): the latter is drawn
            // wide underneath, the SG dashed on top, so both stay visible.
            Strategy::Sg => l.dashed = true,
            Strategy::Gfm(LimiterKind::None) if strategies.contains(&Strategy::Sg) => l.width = 6,
            _ => {}
        }
        rx.lines.push(l);
    }
    let d_centre = sys.network.z_line_grid();
    let mut points = serde_json::Map::new();
    points.insert("D".into(), json!([d_centre.re, d_centre.im]));
    rx.markers.push(Marker {
        label: "D".into(),
        at: (d_centre.re, d_centre.im),
        color: BLACK,
        dot: false,
    });
    rx.markers.push(Marker {
        label: "B".into(),
        at: (0.0, 0.0),
        color: BLACK,
        dot: true,
    });
    for (s, ang) in [(VARIABLE, th), (ADAPTIVE, lim)] {
        if let Some(a) = ang {
            let t = inp.trajectory(s);
            for (tag, d) in [("M", a), ("N", 2.0 * PI - a)] {
                let z: Complex64 = t.point(d).z_app;
                points.insert(format!("{tag}_{}", s.name()), json!([z.re, z.im]));
                if strategies.contains(&s) {
                    // The colour tells the strategy (the note under the figure says so):
                    // labels naming it collided where M and N of both lie close.
                    rx.markers.push(Marker {
                        label: tag.to_string(),
                        at: (z.re, z.im),
                        color: strategy_color(s),
                        dot: true,
                    });
                }
            }
        }
    }
    let mn: Vec<&str> = [
        (VARIABLE, "red: variable VI at δ_th"),
        (ADAPTIVE, "green: adaptive VI at δ_lim"),
    ]
    .iter()
    .filter(|(s, _)| strategies.contains(s))
    .map(|(_, w)| *w)
    .collect();
    if !mn.is_empty() {
        rx.notes.push(format!(
            "M, N: the VI takes over and lets go ({}); D = Z_l + Z_g; B: the relay's bus.",
            mn.join(", ")
        ));
    }
    (rx, points)
}

/// δ grid of the tables: 0.5° steps, singular ends omitted.
fn grid() -> impl Iterator<Item = f64> {
    (1..720).map(|k| k as f64 * 0.5)
}

/// What the theory command computed (also returned to callers such as the report).
#[derive(Debug, Clone)]
pub struct TheoryOutput {
    pub critical: Value,
    pub trajectory_csv: String,
    pub pdelta_csv: String,
    pub rx: Figure,
    pub pdelta: Figure,
    /// The extra limiters' closed-form trajectories (`limiters.csv`) and their R-X figure.
    pub limiters_csv: String,
    pub rx_limiters: Figure,
}

/// The extra limiters' closed forms (docs/equations.md M46–M49) on the δ grid: the CSV
/// `limiter,delta_deg,i_pu,theta_i_deg,r_pu,x_pu,p_pu`, the R-X figure over the relay's
/// characteristics with the circle |Z − D| = V_g/I_max on which every saturated point lies,
/// and per limiter P_max, equilibria and blinder crossings (from the circuit).
fn extra_limiters(inp: &TheoryInputs) -> (String, Figure, serde_json::Map<String, Value>) {
    let sys = &inp.system;
    let n = sys.network;
    let e = sys.e_ref_pu;
    let mut csv = String::from("limiter,delta_deg,i_pu,theta_i_deg,r_pu,x_pu,p_pu\n");
    let mut rx = rx_figure(
        "Apparent impedance at bus B: current-reference saturation and hybrid limiters (theory)",
        &inp.relay,
    );
    let mut per = serde_json::Map::new();
    // Colours apart from the blinders' (purple, brown, pink) and the paper strategies'.
    let styles = [
        ("circular saturation (M46)", RGBColor(23, 190, 207)),
        ("d-priority saturation (M47)", RGBColor(255, 127, 14)),
        ("q-priority saturation (M48)", RGBColor(188, 189, 34)),
        ("hybrid VI + saturation (M49)", RGBColor(31, 60, 140)),
    ];
    // The circle first, so the circular saturation drawn on it stays visible.
    let d = n.z_line_grid();
    let r = n.v_grid / inp.limiters.i_max;
    let circle: Vec<(f64, f64)> = (0..=720)
        .map(|k| {
            let a = k as f64 * PI / 360.0;
            (d.re + r * a.cos(), d.im + r * a.sin())
        })
        .collect();
    let mut c = Line::new("|Z − D| = V_g/I_max", circle, BLACK);
    c.dashed = true;
    c.width = 1;
    rx.lines.push(c);
    for ((name, lim), (label, color)) in inp.extra_limiters().into_iter().zip(styles) {
        let t = Trajectory::of_limiter(n, e, lim);
        let mut line = Vec::new();
        for d in grid() {
            let dr = d.to_radians();
            let p = t.point(dr);
            // The closed form where it exists (the hybrid one needs α = tan φ), else the
            // circuit's quasi-static solution.
            let (i, z) = match (
                gfmswing_theory::trajectory::current_closed_form(&n, e, &lim, dr),
                gfmswing_theory::trajectory::z_app_closed_form(&n, e, &lim, dr),
            ) {
                (Some(i), Some(z)) => (i, z),
                _ => (p.i, p.z_app),
            };
            let _ = writeln!(
                csv,
                "{},{},{},{},{},{},{}",
                name.name(),
                F(d),
                F(i.norm()),
                F(i.arg().to_degrees()),
                F(z.re),
                F(z.im),
                F(p.p)
            );
        }
        // The d/q-priority rest point can jump between branches (M42): break the line there
        // rather than draw a chord (a current step above 0.1 pu in 0.125° of δ).
        let mut last: Option<Complex64> = None;
        for k in 1..2880 {
            let q = t.point((k as f64 * 0.125).to_radians());
            if last.is_some_and(|i| (q.i - i).norm() > 0.1) {
                line.push((f64::NAN, f64::NAN));
            }
            last = Some(q.i);
            line.push((q.z_app.re, q.z_app.im));
        }
        let mut l = Line::new(label, line, color);
        if name == LimiterKind::SatCircular {
            // Drawn first and wide: q-priority and hybrid run along parts of its arc.
            l.width = 6;
        }
        rx.lines.push(l);
        let p0 = sys.apcl.p0_pu;
        let (pm, dm) = p_max(&t);
        let eq = equilibria(&t, p0);
        per.insert(
            name.name().into(),
            json!({
                "p_max_pu": pm,
                "p_max_delta_deg": dm.to_degrees(),
                "equilibria": eq.iter().map(|e| json!({"delta_deg": e.delta.to_degrees(), "stable": e.stable})).collect::<Vec<_>>(),
                "blinder_crossings_deg": blinder_crossings(&t, &inp.relay),
            }),
        );
    }
    rx.markers.push(Marker {
        label: "D".into(),
        at: (d.re, d.im),
        color: BLACK,
        dot: false,
    });
    (csv, rx, per)
}

/// Compute everything (no files).
pub fn compute(inp: &TheoryInputs) -> TheoryOutput {
    let sys = &inp.system;
    let (var, ada) = (
        inp.limiter(LimiterKind::Variable),
        inp.limiter(LimiterKind::Adaptive),
    );
    let th = critical::delta_th(&sys.with_limiter(var));
    let lim = critical::delta_lim(&sys.with_limiter(var));
    let CurrentLimiter::VariableVi { k_vi, alpha, .. } = var else {
        unreachable!("built as variable")
    };
    let p0 = sys.apcl.p0_pu;

    let mut traj_csv = String::from("strategy,delta_deg,i_pu,r_pu,x_pu\n");
    let mut p_csv = String::from("strategy,delta_deg,p_pu\n");
    let mut per = serde_json::Map::new();
    let mut pd = Figure::new(
        "P-δ curves with and without virtual impedance",
        "δ (deg)",
        "P (pu)",
    );
    pd.x_range = (0.0, 360.0);
    let mut drawn = Vec::new();
    for s in Strategy::PAPER {
        let t = inp.trajectory(s);
        let mut pl = Vec::new();
        for d in grid() {
            let p = t.point(d.to_radians());
            let _ = writeln!(
                traj_csv,
                "{},{},{},{},{}",
                s.name(),
                F(d),
                F(p.i.norm()),
                F(p.z_app.re),
                F(p.z_app.im)
            );
        }
        for k in 0..=720 {
            let d = k as f64 * 0.5;
            let p = t.point(d.to_radians());
            let _ = writeln!(p_csv, "{},{},{}", s.name(), F(d), F(p.p));
            pl.push((d, p.p));
        }
        let (pm, dm) = p_max(&t);
        let eq = equilibria(&t, p0);
        let stable = eq.iter().find(|e| e.stable).map(|e| e.delta.to_degrees());
        let unstable = eq
            .iter()
            .find(|e| !e.stable && Some(e.delta.to_degrees()) > stable)
            .map(|e| e.delta.to_degrees());
        per.insert(
            s.name().into(),
            json!({
                "p_max_pu": pm,
                "p_max_delta_deg": dm.to_degrees(),
                "stable_equilibrium_deg": stable,
                "unstable_equilibrium_deg": unstable,
                "equilibria": eq.iter().map(|e| json!({"delta_deg": e.delta.to_degrees(), "stable": e.stable})).collect::<Vec<_>>(),
                "blinder_crossings_deg": blinder_crossings(&t, &inp.relay),
            }),
        );
        let mut lp = Line::new(s.label(), pl, strategy_color(s));
        if s == Strategy::Sg {
            lp.dashed = true;
            lp.width = 1;
        }
        drawn.push((s, lp));
    }
    drawn.sort_by_key(|(s, _)| draw_order(*s));
    for (_, lp) in drawn {
        pd.lines.push(lp);
    }
    let (rx, points) = theory_rx(
        inp,
        &Strategy::PAPER,
        "Apparent impedance at bus B over a full swing cycle (quasi-static theory)",
    );
    let d_centre = sys.network.z_line_grid();
    pd.fit_ranges(0.05);
    pd.x_range = (0.0, 360.0);
    pd.lines
        .push(Line::plain(vec![(0.0, p0), (360.0, p0)], BLACK, 1, true));
    pd.markers.push(Marker {
        label: format!("P0 = {p0} pu"),
        at: (10.0, p0),
        color: BLACK,
        dot: false,
    });

    let critical = json!({
        "line_reading": sys.reading.name(),
        "relay_settings": inp.relay_source,
        "delta_th_deg": th.map(f64::to_degrees),
        "delta_lim_deg": lim.map(f64::to_degrees),
        "k_vi": k_vi,
        "alpha_vi": alpha,
        "z_sigma_pu": sys.network.z_sigma().norm(),
        "phi_deg": sys.network.z_sigma().arg().to_degrees(),
        "e_ref_pu": sys.e_ref_pu,
        "v_grid_pu": sys.network.v_grid,
        "i_th_pu": inp.limiters.i_th,
        "i_max_pu": inp.limiters.i_max,
        "adaptive_arc": {"centre": [d_centre.re, d_centre.im], "radius_pu": sys.network.v_grid / inp.limiters.i_max},
        "p0_pu": p0,
        "points": points,
        "strategies": per,
        "adaptive_pi": {"kp": inp.limiters.pi.kp, "ki": inp.limiters.pi.ki, "dv_max_pu": inp.limiters.pi.dv_max},
        "limiter_alpha_source": if inp.limiters.alpha.is_some() { "file" } else { "tan(phi)" },
        "adaptive_uses": format!("{:?}", ada.thresholds()),
    });
    let (limiters_csv, rx_limiters, extra) = extra_limiters(inp);
    let mut critical = critical;
    critical["limiters"] = Value::Object(extra);
    TheoryOutput {
        critical,
        trajectory_csv: traj_csv,
        pdelta_csv: p_csv,
        rx,
        pdelta: pd,
        limiters_csv,
        rx_limiters,
    }
}

/// Compute and write `trajectory.csv`, `critical.json`, `pdelta.csv`, `rx.{svg,png}`,
/// `pdelta.{svg,png}`, `limiters.csv` and `rx_limiters.{svg,png}` into `out`.
pub fn write(inp: &TheoryInputs, out: &Path) -> Result<TheoryOutput, ReportError> {
    let o = compute(inp);
    ensure_dir(out)?;
    atomic_write(&out.join("trajectory.csv"), o.trajectory_csv.as_bytes())?;
    atomic_write(&out.join("pdelta.csv"), o.pdelta_csv.as_bytes())?;
    write_json(&out.join("critical.json"), &o.critical)?;
    write_figure(out, "rx", &o.rx)?;
    write_figure(out, "pdelta", &o.pdelta)?;
    atomic_write(&out.join("limiters.csv"), o.limiters_csv.as_bytes())?;
    write_figure(out, "rx_limiters", &o.rx_limiters)?;
    Ok(o)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inputs() -> TheoryInputs {
        TheoryInputs::load(None, None).unwrap()
    }

    /// limiters.csv: every saturated row lies on the circle |Z − D| = V_g/I_max, its angle is
    /// eq. 22's with the listed current, and it equals the circuit's quasi-static solution.
    #[test]
    fn extra_limiters_csv_on_its_closed_form() {
        let inp = inputs();
        let o = compute(&inp);
        let n = inp.system.network;
        let d = n.z_line_grid();
        let mut lines = o.limiters_csv.lines();
        assert_eq!(
            lines.next(),
            Some("limiter,delta_deg,i_pu,theta_i_deg,r_pu,x_pu,p_pu")
        );
        let lims: std::collections::HashMap<&str, CurrentLimiter> = inp
            .extra_limiters()
            .into_iter()
            .map(|(k, l)| (k.name(), l))
            .collect();
        let (mut rows, mut on_circle) = (0, 0);
        for l in lines {
            let f: Vec<&str> = l.split(',').collect();
            let v: Vec<f64> = f[1..].iter().map(|x| x.parse().unwrap()).collect();
            let (delta, i, th, z) = (
                v[0].to_radians(),
                v[1],
                v[2].to_radians(),
                Complex64::new(v[3], v[4]),
            );
            let want = n.z_line_grid() + Complex64::from_polar(n.v_grid / i, -delta - th);
            assert!((z - want).norm() < 1e-9, "{l}: eq. 22");
            let q = Trajectory::of_limiter(n, inp.system.e_ref_pu, lims[f[0]]).point(delta);
            assert!((q.z_app - z).norm() < 1e-9, "{l}: circuit {:?}", q.z_app);
            if (i - inp.limiters.i_max).abs() < 1e-9 {
                assert!(
                    ((z - d).norm() - n.v_grid / inp.limiters.i_max).abs() < 1e-9,
                    "{l}"
                );
                on_circle += 1;
            }
            rows += 1;
        }
        assert_eq!(rows, 4 * 719);
        assert!(on_circle > 3 * 200, "{on_circle} saturated rows");
        for kind in gfmswing_study::theory::EXTRA_LIMITERS {
            assert!(
                o.critical["limiters"][kind.name()]["p_max_pu"]
                    .as_f64()
                    .unwrap()
                    > 0.0
            );
        }
    }

    #[test]
    fn critical_json_has_table_one_values() {
        let o = compute(&inputs());
        let c = &o.critical;
        assert!((c["delta_th_deg"].as_f64().unwrap() - 63.99).abs() < 0.005);
        assert!((c["delta_lim_deg"].as_f64().unwrap() - 78.95).abs() < 0.005);
        assert!((c["k_vi"].as_f64().unwrap() - 0.3678).abs() < 5e-4);
        let st = c["strategies"]["none"]["stable_equilibrium_deg"]
            .as_f64()
            .unwrap();
        assert!((st - 27.93).abs() < 0.005, "{st}");
        assert_eq!(
            o.trajectory_csv.lines().next(),
            Some("strategy,delta_deg,i_pu,r_pu,x_pu")
        );
        assert_eq!(o.trajectory_csv.lines().count(), 1 + 4 * 719);
    }
}
