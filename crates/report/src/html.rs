//! The self-contained HTML report of `gfmswing reproduce`: inline SVG figures, inline CSS,
//! the interactive plots' own inline script ([`crate::interactive`]), no network.
//!
//! The page is built with [maud](https://maud.lambda.xyz): every text is escaped (`&`, `<`,
//! `>`, `"`, `'`) by the template; only the SVG the figure renderer produced and the fixed
//! style sheet are inserted raw ([`PreEscaped`]).

use std::path::Path;

use gfmswing_model::{LimiterKind, Strategy};
use gfmswing_relay::SchemeKind;
use gfmswing_store::atomic_write;
use gfmswing_study::reproduce::{Outcome, Reproduction, STRATEGIES};
use gfmswing_study::run::{DEVIATION_SKIP_S, SWING_THRESHOLD_DEG};
use gfmswing_study::theory::TheoryInputs;
use gfmswing_study::{Fidelity, MarginKind};
use maud::{html, Markup, PreEscaped, DOCTYPE};
use rayon::prelude::*;

use crate::figures::rx_figure;
use crate::interactive::{run_panel, SCRIPT};
use crate::overlay::{overlay_figures, paper_overlay, PAPER_OVERLAYS};
use crate::plot::{render_svg, Figure};
use crate::theory::{compute, theory_rx};
use crate::ReportError;

/// Report sections, in order (the test checks each is present).
pub const SECTIONS: [(&str, &str); 12] = [
    ("claims", "Claims of the paper's Section V"),
    ("theory", "Theoretical trajectories (paper Figs. 5–8)"),
    ("characteristics", "Zones and blinders (paper Fig. 11)"),
    ("case-a", "Case A: stable swing (paper Fig. 12)"),
    ("case-b", "Case B: unstable swing (paper Fig. 13)"),
    ("case-c", "Case C: control parameters (paper Fig. 14)"),
    (
        "case-d",
        "Case D: trajectory outside the detection area (paper Fig. 15)",
    ),
    ("pdelta", "P-δ curves with VI (paper Fig. 16)"),
    ("case-e", "Case E: stability with VI (paper Fig. 17)"),
    ("relay", "Relay behaviour"),
    ("margins", "Stability margins"),
    ("schemes", "Power-swing schemes × current limiters"),
];

/// A figure's SVG, or a note that it failed.
fn svg_of(fig: &Figure) -> Markup {
    match render_svg(fig) {
        Ok(svg) => PreEscaped(svg),
        Err(e) => html! { p { "figure failed: " (e) } },
    }
}

fn figure_svg(svg: Markup, caption: &str) -> Markup {
    html! { figure { (svg) figcaption { (caption) } } }
}

fn figure(fig: &Figure, caption: &str) -> Markup {
    figure_svg(svg_of(fig), caption)
}

/// The class of a verdict cell.
fn verdict_class(good: bool) -> &'static str {
    if good {
        "ok"
    } else {
        "bad"
    }
}

/// Each case's interactive panel (R-X, δ(t), Δω(t), |I|(t); [`crate::interactive`]), one
/// per fidelity. Static per-case figures are files (`reproduce --case-plots`).
fn case_panels(rep: &Reproduction, case: &str, fids: &[Fidelity], paper_fig: &str) -> Markup {
    html! {
        @for f in fids {
            @match rep.find(case, *f).map(|d| (d, &d.result)) {
                Some((d, Ok(r))) => {
                    h3 { (case) " — " (f.label()) " (cf. paper " (paper_fig) ")" }
                    (run_panel(&format!("{case}-{}", f.name()), &d.scenario, r))
                }
                Some((_, Err(e))) => p.bad { (case) " (" (f.name()) ") failed: " (e) },
                None => {}
            }
        }
    }
}

/// Write `index.html` into `out`.
pub fn write_report(rep: &Reproduction, fids: &[Fidelity], out: &Path) -> Result<(), ReportError> {
    let page = render(rep, fids)?;
    atomic_write(&out.join("index.html"), page.as_bytes()).map_err(ReportError::from)
}

/// Render the verdict maps' heat maps.
fn map_svgs(rep: &Reproduction) -> Vec<Result<String, String>> {
    rep.maps
        .par_iter()
        .map(|m| {
            let t = m.results.as_ref().map_err(Clone::clone)?;
            let req = crate::heatmap::MapRequest {
                x: m.x.clone(),
                y: m.y.clone(),
                color: "verdict".into(),
                filters: vec![],
                title: Some(format!("{}: relay verdict", m.name)),
            };
            crate::heatmap::heat_map(t, &req)
                .map_err(|e| e.to_string())
                .and_then(|hm| crate::heatmap::render_svg(&hm).map_err(|e| e.to_string()))
        })
        .collect()
}

/// The whole report as HTML text.
pub fn render(rep: &Reproduction, fids: &[Fidelity]) -> Result<String, ReportError> {
    let inp = TheoryInputs::load(None, None)?;
    let th = compute(&inp);
    let groups = [
        (
            "case-a",
            SECTIONS[3].1,
            vec!["case-a-none", "case-a-variable", "case-a-adaptive"],
            "Fig. 12",
        ),
        (
            "case-b",
            SECTIONS[4].1,
            vec!["case-b-none", "case-b-variable", "case-b-adaptive"],
            "Fig. 13",
        ),
        (
            "case-c",
            SECTIONS[5].1,
            vec!["case-c1", "case-c2", "case-c3"],
            "Fig. 14",
        ),
        ("case-d", SECTIONS[6].1, vec!["case-d"], "Fig. 15"),
    ];
    let maps = map_svgs(rep);
    let theory_figs = [
        (
            vec![Strategy::Gfm(LimiterKind::None), Strategy::Sg],
            "No limitation and the synchronous generator (eq. 13): they coincide",
            "Fig. 5",
        ),
        (
            vec![Strategy::Gfm(LimiterKind::Variable)],
            "Variable VI (eq. 22): OM and NO′ follow eq. 13, MN is the VI-limited curve",
            "Fig. 7",
        ),
        (
            vec![Strategy::Gfm(LimiterKind::Adaptive)],
            "Adaptive VI (eq. 24): MN is an arc about D of radius V_g/I_max",
            "Fig. 8",
        ),
    ];
    let fid_names = fids
        .iter()
        .map(|f| f.label())
        .collect::<Vec<_>>()
        .join(" and ");
    let page = html! {
        (DOCTYPE)
        html lang="en" {
            head {
                meta charset="utf-8";
                title { "gfmswing — paper reproduction" }
                style { (PreEscaped(STYLE)) }
            }
            body {
                nav {
                    @for (id, title) in SECTIONS {
                        a href={ "#" (id) } { (title.split(':').next().unwrap_or(title)) }
                    }
                    @if !rep.networks.is_empty() { a href="#networks" { "Networks" } }
                }
                main {
                    h1 { "gfmswing — reproduction of “Power Swing Trajectory Influenced by Virtual Impedance-Based Current-Limiting Strategy”" }
                    p.lead {
                        "Every case of the paper's Section V re-run with the " (fid_names) " model"
                        @if fids.len() > 1 { "s" }
                        "; each claim judged with numbers computed from these runs. "
                        (rep.runs.len()) " runs, " (rep.margins.len()) " margin bisections. "
                        "Table I reading: Z_l = 0.6 pu, Z_g = 0.3 pu (zone-consistent)."
                    }
                    (claims_section(rep, fids))
                    section #theory {
                        h2 { (SECTIONS[1].1) }
                        div.row {
                            @for (strats, title, fig) in &theory_figs {
                                (figure(&theory_rx(&inp, strats, title).0,
                                    &format!("{title}; M and N mark VI activation and release, D = Z_l + Z_g (paper {fig}).")))
                            }
                        }
                    }
                    section #characteristics {
                        h2 { (SECTIONS[2].1) }
                        (figure(&rx_figure("Directional mho zones Z1–Z3 and the OUT/MID/INN blinders (Table I)", &inp.relay),
                            "Distance protection zones Z1–Z3 (80/120/200 % of Z_l along 84.29°) and the three-step resistive blinders at 84.94° (paper Fig. 11)."))
                    }
                    @for (id, title, cases, paper_fig) in &groups {
                        section id=(id) {
                            h2 { (title) }
                            (overlay_rows(rep, id, fids))
                            @for c in cases { (case_panels(rep, c, fids, paper_fig)) }
                        }
                    }
                    section #pdelta {
                        h2 { (SECTIONS[7].1) }
                        (figure(&th.pdelta, "P-δ curves of eq. 28–30 for no limitation, variable VI and adaptive VI, with Case A's P0 (paper Fig. 16)."))
                    }
                    (case_e_section(rep, fids))
                    (relay_section(rep))
                    (margins_section(rep, fids))
                    (schemes_section(rep, fids, &th.rx_limiters))
                    (maps_section(rep, &maps))
                    (networks_section(rep))
                    section #assumptions {
                        h2 { "Assumptions (choices the paper does not make)" }
                        table {
                            tr { th { "choice" } th { "value" } th { "why" } }
                            @for (what, value, why) in assumptions(rep) {
                                tr { td { (what) } td { (value) } td { (why) } }
                            }
                        }
                    }
                }
                footer { "gfmswing " (gfmswing_study::version()) }
                script { (PreEscaped(SCRIPT)) }
            }
        }
    };
    let mut s = page.into_string();
    s.push('\n');
    Ok(s)
}

fn claims_section(rep: &Reproduction, fids: &[Fidelity]) -> Markup {
    html! {
        section #claims {
            h2 { (SECTIONS[0].1) }
            table {
                tr {
                    th { "claim" } th { "statement" }
                    @for f in fids { th { (f.label()) } }
                }
                @for c in &rep.claims {
                    tr {
                        td { (c.id) }
                        td { (c.statement) }
                        @for v in &c.verdicts {
                            @let class = match v.outcome {
                                Outcome::Reproduced => "ok",
                                Outcome::NotReproduced => "bad",
                                Outcome::NotApplicable | Outcome::NotJudged => "na",
                            };
                            td class=(class) {
                                b { (v.outcome.label()) }
                                @if let Some(why) = &v.reason { br; span.why { (why) } }
                                br; small { (v.numbers) }
                            }
                        }
                    }
                }
            }
            p { small { "The phasor model solves the variable VI algebraically, so its VI-active trajectory coincides with theory by construction (A-3 is a claim about dynamics); the EMT model carries the loop dynamics that make it lag." } }
        }
    }
}

/// The overlays of the paper comparison `stem` ([`PAPER_OVERLAYS`]), one row per fidelity.
fn overlay_rows(rep: &Reproduction, stem: &str, fids: &[Fidelity]) -> Markup {
    let Some((_, title, cases)) = PAPER_OVERLAYS.iter().find(|(s, _, _)| *s == stem) else {
        return html! {};
    };
    html! {
        @for &f in fids {
            @if let Some((relay, runs)) = paper_overlay(rep, cases, f) {
                @let t = format!("{title}, {}", f.label());
                h3 { (t) ": the strategies overlaid" }
                div.row {
                    @for (kind, fig) in overlay_figures(&t, &relay, &runs) {
                        (figure(&fig, &match kind {
                            "rx" => format!("{t}: apparent impedance of each strategy (solid, dots at round times, arrows every fifth dot) over its closed-form trajectory (dashed, same colour), with zones and blinders; numbered dots are PSB changes and trips (listed under the figure)."),
                            "delta" => format!("{t}: power angle δ(t) of each strategy."),
                            _ => format!("{t}: phase portraits Δω–δ; a trajectory running off to the right slips poles."),
                        }))
                    }
                }
            }
        }
    }
}

fn case_e_section(rep: &Reproduction, fids: &[Fidelity]) -> Markup {
    html! {
        section #case-e {
            h2 { (SECTIONS[8].1) }
            p { "Case E-I (+0.4 pu) and E-II (+0.5 pu) P0 steps (paper Fig. 17)." }
            (overlay_rows(rep, "case-e1", fids))
            (overlay_rows(rep, "case-e2", fids))
        }
    }
}

fn zones(z: &[gfmswing_relay::ZoneId], sep: &str) -> String {
    if z.is_empty() {
        "—".to_string()
    } else {
        z.iter().map(|z| z.name()).collect::<Vec<_>>().join(sep)
    }
}

fn relay_section(rep: &Reproduction) -> Markup {
    html! {
        section #relay {
            h2 { (SECTIONS[9].1) }
            table {
                tr {
                    th { "case" } th { "fidelity" } th { "ground truth" } th { "stable" } th { "pole slips" }
                    th { "entered OUT/MID/INN" } th { "PSB" } th { "OST" } th { "zone trips" } th { "verdict" }
                }
                @for d in &rep.runs {
                    @match &d.result {
                        Ok(r) => tr {
                            td { (d.case) } td { (d.fidelity.label()) } td { (r.truth.label()) }
                            td { (r.analysis.stable) } td { (r.analysis.pole_slips) }
                            td { (r.relay.entered_outer) "/" (r.relay.entered_middle) "/" (r.relay.entered_inner) }
                            td { (r.relay.psb) } td { (r.relay.ost) } td { (zones(&r.relay.zone_trips, ", ")) }
                            td class=(verdict_class(r.verdict.is_good())) { (r.verdict.label()) }
                        },
                        Err(e) => tr {
                            td { (d.case) } td { (d.fidelity.label()) } td.bad colspan="8" { (e) }
                        },
                    }
                }
            }
            p { "Zone trips during the fault itself are the relay doing its job for the fault and do not count against it (docs/relay.md §5)." }
        }
    }
}

fn margins_section(rep: &Reproduction, fids: &[Fidelity]) -> Markup {
    let cell = |s: LimiterKind, f: Fidelity, kind: MarginKind| -> String {
        match rep
            .margins
            .iter()
            .find(|m| m.strategy == s && m.fidelity == f && m.kind == kind)
            .map(|m| &m.result)
        {
            Some(Ok(m)) => match (m.margin, kind) {
                (Some(x), MarginKind::PhaseJump) => {
                    format!("{:.2} rad ({:.1}°)", x.abs(), x.abs().to_degrees())
                }
                (Some(x), MarginKind::Cct) => format!("{:.0} ms", x * 1000.0),
                (Some(x), MarginKind::P0Step) => format!("{x:.3} pu"),
                (None, _) => m.status.as_str().replace('_', " "),
            },
            Some(Err(e)) => format!("failed: {e}"),
            None => "not run".into(),
        }
    };
    html! {
        section #margins {
            h2 { (SECTIONS[10].1) }
            table {
                tr {
                    th { "strategy" } th { "fidelity" }
                    th { "largest stable permanent P0 step (Case E-I base, ±0.005 pu)" }
                    th { "largest stable grid phase jump (Case A base, ±0.01 rad)" }
                    th { "critical clearing time of Case B's fault (±1 ms)" }
                }
                @for &f in fids {
                    @for s in STRATEGIES {
                        tr {
                            td { (s.label()) } td { (f.label()) }
                            td { (cell(s, f, MarginKind::P0Step)) }
                            td { (cell(s, f, MarginKind::PhaseJump)) }
                            td { (cell(s, f, MarginKind::Cct)) }
                        }
                    }
                }
            }
            p { "Bisection assumes stability is monotone in the varied field (one boundary); both ends are run first." }
        }
    }
}

fn maps_section(rep: &Reproduction, svgs: &[Result<String, String>]) -> Markup {
    html! {
        section #maps {
            h2 { "Verdict maps" }
            @if rep.maps.is_empty() {
                p { "Not run: " code { "gfmswing reproduce --maps" } " adds, per current limiter, the relay verdict over (H, D_p) for Case A's phase jump and over (Z_l, Z_g) for Case D's fault, every point judged by every scheme (sweeps/, about 4 500 phasor runs)." }
            } @else {
                div.row {
                    @for (m, svg) in rep.maps.iter().zip(svgs) {
                        @match svg {
                            Ok(svg) => (figure_svg(PreEscaped(svg.clone()), &format!("{}: the relay's verdict at each point of {} × {} (sweeps/{}.toml).", m.name, m.x, m.y, m.name))),
                            Err(e) => p.bad { (m.name) ": " (e) },
                        }
                    }
                }
                p { "Every power-swing scheme over the same points (correct or nothing to judge / points judged; map any of them with " code { "gfmswing sweep FILE --scheme all" } " then " code { "gfmswing map … --color verdict.<scheme>" } "):" }
                table {
                    tr { th { "sweep" } @for k in SchemeKind::ALL { th { (k.label()) } } }
                    @for m in &rep.maps {
                        tr {
                            td { (m.name) }
                            @for k in SchemeKind::ALL {
                                @match m.tally.iter().find(|(s, ..)| *s == k) {
                                    Some((_, good, n)) => td {
                                        (good) "/" (n) " ("
                                        (format!("{:.0}", if *n > 0 { 100.0 * *good as f64 / *n as f64 } else { 0.0 }))
                                        " %)"
                                    },
                                    None => td { "—" },
                                }
                            }
                        }
                    }
                }
            }
        }
    }
}

/// What a network statement's outcome says of the paper's conclusion.
fn carries(o: gfmswing_study::netreproduce::Outcome) -> (&'static str, &'static str) {
    use gfmswing_study::netreproduce::Outcome as O;
    let class = match o {
        O::CarriesOver => "ok",
        O::DoesNotCarryOver => "bad",
        O::NotJudged => "na",
    };
    (o.label(), class)
}

/// `reproduce --networks`: per network study its statements, the mis-operation tally per
/// limiter and IBR share, and its most telling point's one-line diagram and R-X figures.
fn networks_section(rep: &Reproduction) -> Markup {
    use gfmswing_study::netreproduce::tally;
    html! {
        section #networks {
            h2 { "The paper's question on real grids (network studies)" }
            @if rep.networks.is_empty() {
                p { "Not run: " code { "gfmswing reproduce --networks" } " adds Kundur's two-area system and IEEE 39 with k of their generators replaced by GFMs under each current limiter, a distance relay at both ends of every line opening breakers, faults on several lines (sweeps/networks-*.toml), and judges whether the paper's conclusions carry over." }
            } @else {
                p { "Each study is a network sweep (IBR share × current limiter × faulted line × breaker time); every relay is set by rule and opens its breaker, so a mis-operation changes the swing that follows. A relay mis-operates when its verdict is not " i { "correct" } " (docs/network-relays.md §5). Failed points (the engine's error, e.g. a GFM current solve that did not converge) are counted and left out of every share." }
                @for n in &rep.networks {
                    h3 { (n.name) }
                    @if let Some(d) = &n.description { p { (d) " — " (n.points) " points (" code { (n.file.display().to_string()) } ")." } }
                    table {
                        tr { th { "statement" } th { "" } th { "outcome" } }
                        @for c in rep.network_claims.iter().filter(|c| c.study == n.name) {
                            @let (label, class) = carries(c.outcome);
                            tr {
                                td { (c.id) }
                                td { (c.statement) }
                                td class=(class) {
                                    b { (label) }
                                    @if let Some(why) = &c.reason { br; span.why { (why) } }
                                    br; small { (c.numbers) }
                                }
                            }
                        }
                    }
                    @match &n.results {
                        Err(e) => p.bad { "the sweep failed: " (e) },
                        Ok(t) => {
                            @let cells = tally(t);
                            @let limiters: Vec<String> = { let mut v: Vec<String> = cells.keys().map(|k| k.0.clone()).collect(); v.dedup(); v };
                            @let gfms: Vec<i64> = { let mut v: Vec<i64> = cells.keys().map(|k| k.1).collect(); v.sort(); v.dedup(); v };
                            p { "Points with a mis-operating relay / points judged (mis-operating relays in all; points losing synchronism; failed points), per limiter and number of GFMs:" }
                            table {
                                tr { th { "limiter" } @for g in &gfms { th { (g) " GFMs" } } }
                                @for l in &limiters {
                                    tr {
                                        td { (if l.is_empty() { "(the base's)" } else { l.as_str() }) }
                                        @for g in &gfms {
                                            @match cells.get(&(l.clone(), *g)) {
                                                Some(c) => td class=(verdict_class(c.misop_points == 0)) {
                                                    (c.misop_points) "/" (c.judged)
                                                    br; small { (c.misop_relays) " relays; " (c.unstable) " unstable"
                                                        @if c.failed > 0 { "; " (c.failed) " failed" } }
                                                },
                                                None => td { "—" },
                                            }
                                        }
                                    }
                                }
                            }
                        }
                    }
                    @if let Some(s) = &n.showcase {
                        @match &s.result {
                            Err(e) => p.bad { "point " (s.point) " failed: " (e) },
                            Ok(r) => {
                                p { "The most telling point, " (s.point) " (" (s.values.join(", ")) "), run in full: "
                                    (r.relays.iter().filter(|x| x.verdict != gfmswing_netrelay::NetVerdict::Correct).count()) " of " (r.relays.len()) " relays mis-operate"
                                    @if !r.electrical_centre.is_empty() { "; electrical centre on " (r.electrical_centre.iter().map(|b| format!("{}-{}#{}", b.from, b.to, b.ckt)).collect::<Vec<_>>().join(", ")) }
                                    "." }
                                @let (rx, one) = crate::netrelay::relay_svgs(&format!("{} point {}", n.name, s.point), &s.scenario.network, &r.relays, &r.electrical_centre, s.scenario.coords.as_ref());
                                div.row {
                                    @match one {
                                        Ok(svg) => (figure_svg(PreEscaped(svg), "One-line diagram: each relay end coloured by its verdict, the electrical centre (the line across which the bus voltage angle difference passed 180°) drawn thick red.")),
                                        Err(e) => p.bad { "figure failed: " (e) },
                                    }
                                    @if let Some(rx) = rx {
                                        @match rx {
                                            Ok(svg) => (figure_svg(PreEscaped(svg), "R-X trajectories of the relays that saw the disturbance (mis-operations first), over their zones and blinders as set by rule.")),
                                            Err(e) => p.bad { "figure failed: " (e) },
                                        }
                                    }
                                }
                            }
                        }
                    }
                }
            }
        }
    }
}

/// The scheme × limiter comparison: per fidelity, one row per paper case and limiter, one
/// column per scheme, and the count of correct verdicts per scheme and limiter.
fn schemes_section(rep: &Reproduction, fids: &[Fidelity], rx_limiters: &Figure) -> Markup {
    let schemes = SchemeKind::ALL;
    html! {
        section #schemes {
            h2 { (SECTIONS[11].1) }
            p {
                "Every paper case re-run under every current limiter (its " code { "limiter.kind" }
                " overridden; " code { "sg" } ": the synchronous-generator reference), judged by every power-swing scheme on the same trajectory (docs/relay.md §4–5). "
                "Cells: the verdict, then PSB / OST / zone trips. In the EMT model the q-priority saturation does not settle on a strongly inductive faulted network (a bounded limit cycle of a few hundred Hz; docs/equations.md M42), so its EMT rows describe that oscillation."
            }
            (figure(rx_limiters, "The limiters beyond the paper's, in closed form (docs/equations.md M46–M49): every saturated point lies on the circle of radius V_g/I_max about D, like the adaptive VI's arc, but each limiter moves along it differently with δ (`gfmswing theory` writes limiters.csv)."))
            @for &f in fids {
                @let rows: Vec<_> = rep.comparison.iter().filter(|c| c.fidelity == f).collect();
                @if !rows.is_empty() {
                    h3 { (f.label()) }
                    table {
                        tr { th { "case" } th { "limiter" } th { "ground truth" } @for k in schemes { th { (k.label()) } } }
                        @for c in &rows {
                            tr {
                                td { (c.case) } td { (c.limiter.label()) }
                                @match &c.result {
                                    Ok((truth, cells)) => {
                                        td { (truth.label()) }
                                        @for k in schemes {
                                            @match cells.iter().find(|x| x.scheme == k) {
                                                Some(x) => td class=(verdict_class(x.verdict.is_good())) {
                                                    (x.verdict.label()) br;
                                                    small {
                                                        (if x.psb { "PSB" } else { "·" }) " / "
                                                        (if x.ost { "OST" } else { "·" }) " / "
                                                        (zones(&x.zone_trips, " "))
                                                    }
                                                },
                                                None => td { "—" },
                                            }
                                        }
                                    },
                                    Err(e) => td.bad colspan=(schemes.len() + 1) { (e) },
                                }
                            }
                        }
                    }
                    p { "Correct (or nothing to judge) out of the cases run:" }
                    table {
                        tr { th { "limiter" } @for k in schemes { th { (k.label()) } } }
                        @for lim in limiters_of(&rows) {
                            tr {
                                td { (lim.label()) }
                                @for k in schemes {
                                    @let (good, n) = tally(&rows, lim, k);
                                    td class=(verdict_class(good == n)) { (good) "/" (n) }
                                }
                            }
                        }
                    }
                }
            }
        }
    }
}

/// The limiters of `rows`, in order of first appearance.
fn limiters_of(rows: &[&gfmswing_study::reproduce::CompareRow]) -> Vec<Strategy> {
    let mut v: Vec<Strategy> = Vec::new();
    for c in rows {
        if !v.contains(&c.limiter) {
            v.push(c.limiter);
        }
    }
    v
}

/// `(correct or nothing to judge, judged)` for scheme `k` under limiter `lim`.
fn tally(
    rows: &[&gfmswing_study::reproduce::CompareRow],
    lim: Strategy,
    k: SchemeKind,
) -> (usize, usize) {
    let (mut good, mut n) = (0, 0);
    for c in rows.iter().filter(|c| c.limiter == lim) {
        if let Ok((_, cells)) = &c.result {
            if let Some(x) = cells.iter().find(|x| x.scheme == k) {
                n += 1;
                if x.verdict.is_good() {
                    good += 1;
                }
            }
        }
    }
    (good, n)
}

/// Every choice the paper leaves open, with the value the runs used (read from the scenarios).
pub fn assumptions(rep: &Reproduction) -> Vec<(String, String, String)> {
    let sc = |case: &str| {
        rep.runs
            .iter()
            .find(|d| d.case == case)
            .map(|d| &d.scenario)
    };
    let mut v = vec![(
        "Z_l / Z_g reading of Table I".to_string(),
        "Z_l = 0.6∠84.29°, Z_g = 0.3∠84.29°".to_string(),
        "the zone reaches (80/120/200 % of Z_l) fit only Z_l = 0.6; Z_Σ is the same either way"
            .to_string(),
    )];
    if let Some(s) = sc("case-b-none") {
        if let Some(gfmswing_model::Event::Fault { site, r_f_pu, .. }) = s.events.first() {
            v.push((
                "Case B/D fault location and resistance".into(),
                format!("{site}, R_f = {r_f_pu} pu"),
                "not stated: mid-line, bolted (three-phase to ground)".into(),
            ));
        }
    }
    if let Some(s) = sc("case-a-adaptive") {
        let pi = s.limiters.pi;
        v.push((
            "Adaptive-VI PI gains (Fig. 3 lost)".into(),
            format!(
                "k_p = {}, k_i = {} pu/(pu·s), ΔV ∈ [0, {}] pu",
                pi.kp, pi.ki, pi.dv_max
            ),
            "≈31 ms loop time constant: slower than the variable VI, faster than the swing".into(),
        ));
        v.push((
            "Adaptive-VI anti-windup".into(),
            "integrator state clamped to [0, ΔV_max]".into(),
            "ΔV is non-zero only while I has exceeded I_max, as the paper states".into(),
        ));
        v.push((
            "P measurement filter".into(),
            format!("T_p = {} s", s.system.apcl.p_filter_s),
            "none shown in the paper".into(),
        ));
        v.push((
            "α_VI".into(),
            format!("tan φ = {:.3}", s.system.alpha()),
            "the paper sets the VI angle to φ".into(),
        ));
        v.push((
            "Phasor step".into(),
            format!("{} ms", s.solver.step_s * 1e3),
            "halving it moves δ by < 1e-3°, Z_app by < 1e-5 pu".into(),
        ));
        v.push((
            "EMT step".into(),
            format!(
                "{:.0} µs ({} per relay sample)",
                s.emt_step_s() * 1e6,
                s.emt_substeps
            ),
            "halving it moves δ by < 0.01°, Z_app by < 1e-3 pu".into(),
        ));
        v.push(("EMT inner loops and filter".into(), format!("D'Arco–Suul–Fosso 2015: l_f = {}, c_f = {}, k_pv = {}, k_iv = {}, k_pc = {}, k_ic = {}", s.emt.lf_pu, s.emt.cf_pu, s.emt.kpv, s.emt.kiv, s.emt.kpc, s.emt.kic), "a published GFM parameter set on the converter base".into()));
        v.push(("EMT virtual impedance".into(), if s.emt.dynamic_vi { "inductive (R i + jX i + (X/ω_n) di/dt)".into() } else { "quasi-static".to_string() }, "the quasi-static VI with X_VI of 2–3 pu destabilises the voltage loop (docs/equations.md M21)".into()));
        v.push((
            "Relay front end (EMT)".into(),
            format!(
                "full-cycle DFT, {} samples/cycle",
                s.relay.samples_per_cycle
            ),
            "a common numerical-relay design".into(),
        ));
        v.push((
            "Blinder forward/reverse reach".into(),
            s.relay.reach_reading.label().to_string(),
            "Table I gives reaches without saying how they are drawn".into(),
        ));
        v.push((
            "PSB reset delay".into(),
            format!("{} s", s.relay.psb_reset_delay_s),
            "not stated".into(),
        ));
        v.push((
            "OST trip".into(),
            s.relay.ost_trip_on.label().to_string(),
            "trip on the way out of INN".into(),
        ));
        v.push((
            "Settled criterion".into(),
            format!(
                "last {} s: |Δω| < {} pu, δ within {}°",
                s.settle.window_s, s.settle.dw_tol_pu, s.settle.delta_tol_deg
            ),
            "stable = no pole slip and settled".into(),
        ));
    }
    if let Some(s) = sc("case-e1-none") {
        if let Some(e) = s.events.first() {
            v.push((
                "Case E step".into(),
                e.to_string(),
                "read as permanent: the paper gives no end".into(),
            ));
        }
        v.push((
            "Case E end time".into(),
            format!("{} s", s.solver.t_end_s),
            "long enough to settle or to show repeated slips".into(),
        ));
    }
    v.push((
        "Swing threshold".into(),
        format!("{SWING_THRESHOLD_DEG}°"),
        "a smaller post-event δ excursion is 'no swing'".into(),
    ));
    v.push((
        "Theory-deviation window".into(),
        format!(
            "{} ms after each switching excluded",
            DEVIATION_SKIP_S * 1e3
        ),
        "the electromagnetic transient and PI step response are not quasi-static".into(),
    ));
    v.push((
        "Case C readings".into(),
        "as printed (C-I none, C-II variable, C-III adaptive) and one strategy for all three"
            .into(),
        "the bullets pair strategies with the cases, the text compares only H and D_p".into(),
    ));
    v
}

const STYLE: &str = r#"
body{font-family:system-ui,-apple-system,"Segoe UI",sans-serif;margin:0;color:#1b1f24;background:#fafafa}
nav{position:sticky;top:0;background:#1f3b57;padding:6px 12px;z-index:2}
nav a{color:#fff;margin-right:14px;font-size:14px;text-decoration:none}
main{max-width:1500px;margin:0 auto;padding:8px 24px 48px}
h1{font-size:26px;margin:18px 0 6px}h2{border-bottom:2px solid #1f3b57;padding-bottom:4px;margin-top:36px}
p.lead{font-size:16px;color:#444}
table{border-collapse:collapse;width:100%;background:#fff;font-size:14px}
th,td{border:1px solid #d0d7de;padding:5px 8px;vertical-align:top;text-align:left}
th{background:#eef2f6}
td.ok{background:#e6f4ea}td.bad{background:#fde8e8}td.na{background:#f3f3f3}
p.bad{color:#a00}
.row{display:flex;flex-wrap:wrap;gap:12px}
figure{margin:0;background:#fff;border:1px solid #d0d7de;padding:6px;flex:1 1 700px;max-width:900px}
figure svg{width:100%;height:auto}
.iplot{background:#fff;border:1px solid #d0d7de;padding:6px;margin-bottom:12px}
.iplots{display:grid;grid-template-columns:repeat(2,minmax(0,1fr));gap:8px;max-width:1200px}
.iplots canvas{width:100%;display:block;border:1px solid #eee;cursor:crosshair}
.readout{font:13px ui-monospace,monospace;color:#222;margin-top:4px;min-height:1.4em}
figcaption{font-size:13px;color:#444;margin-top:4px}
small{color:#333}
span.why{font-size:13px;color:#222}
"#;
