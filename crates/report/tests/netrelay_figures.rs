//! The figures of relays at a network's line ends (issue 19): R-X small multiples and the
//! one-line diagram are written as SVG and PNG with real content, for Kundur's two-area
//! system and IEEE 39 with relays set by rule at every line end; the layout is
//! deterministic and keeps buses apart; user coordinates are honoured; panels are capped.
//! `GFMSWING_KEEP_FIGURES=DIR` keeps the pictures in DIR to look at.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use gfmswing_netrelay::rules::{by_rule, Rules};
use gfmswing_netrelay::{all_lines, end_power, NetVerdict, RelayAt};
use gfmswing_network::{
    matpower, powerflow, raw, read_file, Branch, BranchEnd, BranchId, BranchKind, Bus, BusKind,
    Network,
};
use gfmswing_relay::RelaySettings;
use gfmswing_report::netrelay::{
    layout, oneline_figure, rx_multiples_figure, write_oneline, write_rx_multiples, RxPanel,
    PANELS_MAX, TITLE_STRIP, VERDICT_COLORS,
};
use num_complex::Complex64 as C;

fn case(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../cases/networks")
        .join(name)
}

fn kundur() -> Network {
    read_file(&case("kundur_v33.raw"), raw::parse)
        .unwrap()
        .network
}

fn ieee39() -> Network {
    read_file(&case("case39.m"), matpower::parse)
        .unwrap()
        .network
}

/// A made-up meshed network of 100 buses: a 10 × 10 grid with a fifth of its lines left
/// out (a fixed pattern) and a transformer at every tenth bus.
fn grid100() -> Network {
    let bus = |number: u32| Bus {
        number,
        name: format!("B{number}"),
        kind: if number == 1 {
            BusKind::Slack
        } else {
            BusKind::Pq
        },
        base_kv: 230.0,
        area: 1,
        vm_pu: 1.0,
        va_rad: 0.0,
    };
    let branch = |from: u32, to: u32, transformer: bool| Branch {
        id: BranchId {
            from,
            to,
            ckt: "1".into(),
        },
        kind: if transformer {
            BranchKind::Transformer {
                three_winding: None,
            }
        } else {
            BranchKind::Line
        },
        in_service: true,
        r_pu: 0.01,
        x_pu: 0.1,
        b_pu: 0.0,
        tap: 1.0,
        shift_rad: 0.0,
        y_from_pu: C::default(),
        y_to_pu: C::default(),
    };
    let id = |r: u32, c: u32| 1 + 10 * r + c;
    let mut branches = vec![];
    for r in 0..10 {
        for c in 0..10 {
            if c < 9 && (r * 7 + c * 3) % 5 != 0 {
                branches.push(branch(id(r, c), id(r, c + 1), false));
            }
            if r < 9 && (r * 3 + c * 7) % 5 != 1 {
                branches.push(branch(id(r, c), id(r + 1, c), (r + c) % 10 == 0));
            }
        }
    }
    Network {
        sbase_mva: 100.0,
        buses: (0..10)
            .flat_map(|r| (0..10).map(move |c| bus(id(r, c))))
            .collect(),
        branches,
        ..Network::default()
    }
}

/// Every line end's relay, set by rule.
fn relays(net: &Network) -> Vec<(RelayAt, RelaySettings)> {
    let pf = powerflow::solve(net, &powerflow::Options::default()).unwrap();
    all_lines(net)
        .into_iter()
        .map(|at| {
            let s = by_rule(
                net,
                &at,
                end_power(net, &pf, &at),
                None,
                &RelaySettings::default(),
                &Rules::default(),
            )
            .unwrap()
            .0;
            (at, s)
        })
        .collect()
}

const VERDICTS: [&str; 7] = [
    "correct",
    "trip_on_stable_swing",
    "correct",
    "ost_away_from_centre",
    "missed_ost_at_centre",
    "missed_fault",
    "trip_on_fault_elsewhere",
];

/// A power swing as the relay at a line of impedance `z_l` sees it (the relay a line's
/// length from the sending end, three lines in all, the sources' magnitudes 1.15:1 or
/// 0.9:1): `δ` from 20° through 180° to 300° for a pole slip (`k` odd), out and back to
/// 140° for a stable swing; a gap of no measurement in the middle, and a few points at huge
/// impedance (|I| → 0).
fn swing(z_l: C, k: usize) -> Vec<(f64, Option<C>)> {
    let zt = 3.0 * z_l;
    let slip = k % 2 == 1;
    let ratio = if k % 4 < 2 { 1.15 } else { 0.9 };
    (0..=400)
        .map(|i| {
            let t = i as f64 * 0.005;
            let s = t / 2.0;
            let d = if slip {
                20.0 + 280.0 * s
            } else {
                20.0 + 120.0 * (std::f64::consts::PI * s).sin()
            };
            let z = -z_l + zt / (1.0 - C::from_polar(1.0 / ratio, -d.to_radians()));
            let z = if (100..103).contains(&i) { z * 1e5 } else { z };
            (t, (!(180..200).contains(&i)).then_some(z))
        })
        .collect()
}

fn panels(net: &Network) -> Vec<RxPanel> {
    relays(net)
        .into_iter()
        .enumerate()
        .map(|(k, (at, settings))| {
            let b = net.branch(&at.branch).unwrap();
            RxPanel {
                id: at.id(),
                z: swing(C::new(b.r_pu, b.x_pu), k),
                settings,
                verdict: VERDICTS[k % VERDICTS.len()].to_string(),
            }
        })
        .collect()
}

/// Decode a PNG: (width, height, distinct colours, share of non-white pixels).
fn png_content(path: &Path) -> (u32, u32, usize, f64) {
    let img = image::open(path).unwrap().to_rgb8();
    let (w, h) = img.dimensions();
    let mut colours = std::collections::HashSet::new();
    let mut ink = 0usize;
    for p in img.pixels() {
        colours.insert(p.0);
        if p.0 != [255, 255, 255] {
            ink += 1;
        }
    }
    (w, h, colours.len(), ink as f64 / (w * h) as f64)
}

fn out_dir(tag: &str) -> (Option<tempfile::TempDir>, PathBuf) {
    match std::env::var_os("GFMSWING_KEEP_FIGURES") {
        Some(d) => {
            let p = PathBuf::from(d).join(tag);
            std::fs::create_dir_all(&p).unwrap();
            (None, p)
        }
        None => {
            let t = tempfile::tempdir().unwrap();
            let p = t.path().to_path_buf();
            (Some(t), p)
        }
    }
}

fn check_written(dir: &Path, stem: &str, written: &[PathBuf], min: (u32, u32), min_ink: f64) {
    assert_eq!(
        written,
        [
            dir.join(format!("{stem}.svg")),
            dir.join(format!("{stem}.png"))
        ]
    );
    for p in written {
        assert!(
            std::fs::metadata(p).unwrap().len() > 5_000,
            "{}",
            p.display()
        );
    }
    let (w, h, colours, ink) = png_content(&written[1]);
    assert!(w >= min.0 && h >= min.1, "{stem}: {w}×{h}");
    assert!(colours > 20, "{stem}: {colours} colours");
    assert!(
        ink > min_ink && ink < 0.6,
        "{stem}: {ink} of the pixels drawn"
    );
}

#[test]
fn kundur_rx_multiples() {
    let net = kundur();
    let panels = panels(&net);
    assert_eq!(panels.len(), 16, "eight lines, two ends each");
    let (_keep, dir) = out_dir("netrelay_kundur");
    let written = write_rx_multiples(&dir, "rx_relays", "Kundur: every line end", &panels).unwrap();
    check_written(&dir, "rx_relays", &written, (1700, 1600), 0.02);
    let m = rx_multiples_figure("x", &panels);
    assert_eq!((m.panels.len(), m.columns), (16, 4));
    assert_eq!(
        m.panels[1].title,
        format!("{} — trip_on_stable_swing", panels[1].id)
    );
    let svg = std::fs::read_to_string(&written[0]).unwrap();
    assert!(svg.contains("7-8#1 — ") && svg.contains("OUTER blinder"));
    // The axes fit the characteristics, not the huge start of the trajectory.
    for (f, p) in m.panels.iter().zip(&panels) {
        let outer = p.settings.outer_char().corners();
        let w = outer.iter().map(|z| z.re).fold(f64::MIN, f64::max)
            - outer.iter().map(|z| z.re).fold(f64::MAX, f64::min);
        assert!(
            f.x_range.1 - f.x_range.0 < 6.0 * w,
            "{}: {:?} for a blinder {w} pu wide",
            p.id,
            f.x_range
        );
        assert!(f.compact && f.lines.iter().all(|l| l.label.is_none()));
    }
}

#[test]
fn panels_are_capped() {
    let net = ieee39();
    let panels = panels(&net);
    assert!(panels.len() > PANELS_MAX, "{} relays", panels.len());
    let m = rx_multiples_figure("x", &panels);
    assert_eq!(m.panels.len(), PANELS_MAX);
    assert!(
        m.notes
            .iter()
            .any(|n| n.contains(&format!("{} relays given: the first 16", panels.len()))),
        "{:?}",
        m.notes
    );
    let (_keep, dir) = out_dir("netrelay_ieee39");
    let written =
        write_rx_multiples(&dir, "rx_relays", "IEEE 39: the first relays", &panels).unwrap();
    check_written(&dir, "rx_relays", &written, (1700, 1600), 0.02);
    // Three panels: one row of three.
    let m = rx_multiples_figure("x", &panels[..3]);
    assert_eq!((m.panels.len(), m.columns), (3, 3));
    let written =
        write_rx_multiples(&dir, "rx_three", "IEEE 39: three relays", &panels[..3]).unwrap();
    check_written(&dir, "rx_three", &written, (1300, 400), 0.02);
}

/// The smallest distance between two buses over the diagonal of their bounding box.
fn separation(pos: &BTreeMap<u32, (f64, f64)>) -> f64 {
    let p: Vec<(f64, f64)> = pos.values().copied().collect();
    let mut min = f64::INFINITY;
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            min = min.min((p[i].0 - p[j].0).hypot(p[i].1 - p[j].1));
        }
    }
    let (x0, x1) = p
        .iter()
        .fold((f64::MAX, f64::MIN), |a, q| (a.0.min(q.0), a.1.max(q.0)));
    let (y0, y1) = p
        .iter()
        .fold((f64::MAX, f64::MIN), |a, q| (a.0.min(q.1), a.1.max(q.1)));
    min / (x1 - x0).hypot(y1 - y0)
}

#[test]
fn the_layout_is_deterministic_and_keeps_buses_apart() {
    for (name, net, min) in [
        ("kundur", kundur(), 0.05),
        ("ieee39", ieee39(), 0.02),
        ("grid100", grid100(), 0.01),
    ] {
        let a = layout(&net);
        assert_eq!(a, layout(&net), "{name}");
        assert_eq!(a.len(), net.buses.len());
        let s = separation(&a);
        assert!(s > min, "{name}: closest buses {s} of the diagonal apart");
        // Neighbours are closer than the average pair.
        let avg_edge = net
            .branches
            .iter()
            .map(|b| {
                let (p, q) = (a[&b.id.from], a[&b.id.to]);
                (p.0 - q.0).hypot(p.1 - q.1)
            })
            .sum::<f64>()
            / net.branches.len() as f64;
        assert!(
            avg_edge < 1.6,
            "{name}: a branch is {avg_edge} hops long on average"
        );
    }
}

/// Relay ends of every line with made-up verdicts, and an electrical centre.
fn ends(net: &Network) -> Vec<(BranchId, BranchEnd, String)> {
    all_lines(net)
        .into_iter()
        .enumerate()
        .map(|(k, at)| {
            let v = if k % 5 == 0 {
                VERDICTS[1 + (k / 5) % 6]
            } else if k == 7 {
                "not_judged"
            } else {
                "correct"
            };
            (at.branch, at.end, v.to_string())
        })
        .collect()
}

fn id(from: u32, to: u32, ckt: &str) -> BranchId {
    BranchId {
        from,
        to,
        ckt: ckt.into(),
    }
}

/// No two bus labels overlap.
fn labels_apart(o: &gfmswing_report::netrelay::Oneline) -> usize {
    let mut n = 0;
    for (i, a) in o.labels.iter().enumerate() {
        for b in &o.labels[i + 1..] {
            if (a.at.0 - b.at.0).abs() < a.half.0 + b.half.0
                && (a.at.1 - b.at.1).abs() < a.half.1 + b.half.1
            {
                n += 1;
            }
        }
    }
    n
}

#[test]
fn oneline_diagrams() {
    for (tag, net, centre) in [
        (
            "netrelay_kundur",
            kundur(),
            vec![id(7, 8, "1"), id(7, 8, "2")],
        ),
        ("netrelay_ieee39", ieee39(), vec![id(16, 17, "1")]),
        ("netrelay_grid100", grid100(), vec![id(44, 45, "1")]),
    ] {
        let (_keep, dir) = out_dir(tag);
        let ends = ends(&net);
        let written = write_oneline(&dir, "oneline", tag, &net, None, &ends, &centre).unwrap();
        check_written(&dir, "oneline", &written, (1000, 400), 0.01);
        let o = oneline_figure(tag, &net, None, &ends, &centre);
        assert_eq!(o.relays.len(), ends.len());
        assert_eq!(labels_apart(&o), 0, "{tag}: overlapping bus labels");
        assert!(o
            .legend
            .iter()
            .any(|e| e.label.starts_with("electrical centre: ")));
        assert!(
            o.legend.iter().any(|e| e.label == "other verdict (1)"),
            "{tag}"
        );
        let svg = std::fs::read_to_string(&written[0]).unwrap();
        assert!(svg.contains("trip_on_stable_swing ("), "{tag}");
    }
}

#[test]
fn user_coordinates_are_honoured() {
    let net = kundur();
    // Kundur's usual drawing: the two areas left and right, generators 2 and 4 below.
    let coords: BTreeMap<u32, (f64, f64)> = [
        (1, (0.0, 1.0)),
        (5, (1.0, 1.0)),
        (2, (2.0, 0.0)),
        (6, (2.0, 1.0)),
        (7, (3.0, 1.0)),
        (8, (4.5, 1.0)),
        (9, (6.0, 1.0)),
        (10, (7.0, 1.0)),
        (4, (7.0, 0.0)),
        (11, (8.0, 1.0)),
        (3, (9.0, 1.0)),
    ]
    .into_iter()
    .collect();
    assert!(net.buses.iter().all(|b| coords.contains_key(&b.number)));
    let ends = ends(&net);
    let o = oneline_figure("Kundur", &net, Some(&coords), &ends, &[id(8, 9, "1")]);
    // Positions are the coordinates scaled (one scale on both axes) and shifted.
    let p: BTreeMap<u32, (f64, f64)> = o.buses.iter().copied().collect();
    let s = (p[&3].0 - p[&1].0) / 9.0;
    assert!(s > 50.0, "{s} px a unit");
    for (b, c) in &coords {
        let (x, y) = (p[&1].0 + s * c.0, p[&1].1 + s * (c.1 - 1.0));
        assert!(
            (p[b].0 - x).abs() < 1e-6 && (p[b].1 - y).abs() < 1e-6,
            "bus {b}"
        );
    }
    // And the PNG has a bus dot there.
    let (_keep, dir) = out_dir("netrelay_kundur_coords");
    let written = write_oneline(
        &dir,
        "oneline",
        "Kundur, user coordinates",
        &net,
        Some(&coords),
        &ends,
        &[id(8, 9, "1")],
    )
    .unwrap();
    let img = image::open(&written[1]).unwrap().to_rgb8();
    for (b, q) in &p {
        let (x, y) = (
            q.0.round() as u32,
            TITLE_STRIP + o.plot.1 - q.1.round() as u32,
        );
        let px = img.get_pixel(x, y).0;
        assert!(px.iter().all(|&c| c < 60), "bus {b} at ({x}, {y}): {px:?}");
    }
    // A bus without coordinates goes beside its neighbours, said in a note.
    let mut partial = coords.clone();
    partial.remove(&2);
    let o = oneline_figure("Kundur", &net, Some(&partial), &ends, &[]);
    assert!(o
        .notes
        .iter()
        .any(|n| n.contains("No coordinates for bus 2")));
}

#[test]
fn every_verdict_has_a_colour_of_its_own() {
    for v in NetVerdict::ALL {
        assert!(
            VERDICT_COLORS.iter().any(|c| c.0 == v.as_str()),
            "{} is drawn as \"other verdict\"",
            v.as_str()
        );
    }
    for (k, a) in VERDICT_COLORS.iter().enumerate() {
        assert!(
            VERDICT_COLORS[..k].iter().all(|b| b.1 != a.1),
            "{} repeats a colour",
            a.0
        );
    }
}
