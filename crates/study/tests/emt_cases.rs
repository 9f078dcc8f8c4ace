//! The EMT model on the paper's Case A: its departure from the quasi-static theory once the
//! VI acts (the paper: "a slight delay" for variable VI, more for adaptive VI), and the
//! step-size evidence for the EMT default step.

use std::path::Path;

use gfmswing_study::run::run;
use gfmswing_study::scenario::Scenario;

fn load(name: &str, sets: &[(&str, &str)]) -> Scenario {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../cases/paper")
        .join(name);
    let mut s: Vec<(String, String)> = vec![("fidelity".into(), "emt".into())];
    s.extend(sets.iter().map(|(a, b)| (a.to_string(), b.to_string())));
    Scenario::load(&p, &s).unwrap()
}

#[test]
fn adaptive_vi_departs_from_theory_more_than_variable_vi() {
    let dev = |name: &str| {
        let r = run(&load(name, &[])).unwrap();
        assert!(r.analysis.stable, "{name} is a stable swing");
        r.summary["theory_deviation_pu"].as_f64().unwrap()
    };
    let (none, var, ada) = (
        dev("case-a-none.toml"),
        dev("case-a-variable.toml"),
        dev("case-a-adaptive.toml"),
    );
    eprintln!("Case A EMT theory_deviation_pu: none {none}, variable {var}, adaptive {ada}");
    assert_eq!(none, 0.0, "no VI, no VI-active rows");
    assert!(var > 0.0 && ada > var, "variable {var}, adaptive {ada}");
}

/// Halving the EMT step (10 → 20 substeps per 1 ms relay sample, i.e. 100 µs → 50 µs) moves
/// δ(t) by less than 0.01° and Z_app by less than 1e-3 pu (where |Z_app| < 10 pu) on Case A.
#[test]
fn emt_default_step_is_converged() {
    for name in ["case-a-variable.toml", "case-a-adaptive.toml"] {
        let a = run(&load(name, &[("solver.t_end_s", "11")])).unwrap().trace;
        let b = run(&load(
            name,
            &[("solver.t_end_s", "11"), ("emt.substeps_per_sample", "20")],
        ))
        .unwrap()
        .trace;
        assert_eq!(a.t, b.t, "both record at the relay's sampling instants");
        let (mut dd, mut dz) = (0.0_f64, 0.0_f64);
        for k in 0..a.len() {
            dd = dd.max((a.delta[k] - b.delta[k]).abs().to_degrees());
            let z = a.z_app(k);
            if z.norm() < 10.0 {
                dz = dz.max((z - b.z_app(k)).norm());
            }
        }
        eprintln!("{name}: 100 µs → 50 µs: |Δδ| ≤ {dd:.2e}°, |ΔZ| ≤ {dz:.2e} pu");
        assert!(dd < 0.01 && dz < 1e-3, "{name}: {dd}° {dz} pu");
    }
}

/// An EMT margin's probes stop at the first slip or hold a settled state (docs/equations.md
/// §8.6, §9 "Early exit"); whole runs judge its bracket the same: stable at the margin, not
/// stable one tolerance beyond.
#[test]
fn emt_margin_bracket_is_judged_the_same_by_whole_runs() {
    let sc = load(
        "case-a-none.toml",
        &[("events.0.t_s", "1"), ("solver.t_end_s", "13")],
    );
    let m = gfmswing_study::margin::margin(&sc, "events.0.jump_rad", -3.1, 0.0, 0.02).unwrap();
    let (good, bad) = (m.margin.unwrap(), m.unstable.unwrap());
    assert!(bad < good && good - bad <= 0.02, "{m:?}");
    let whole = |x: f64| {
        let x = format!("{x}");
        run(&load(
            "case-a-none.toml",
            &[
                ("events.0.t_s", "1"),
                ("solver.t_end_s", "13"),
                ("events.0.jump_rad", &x),
            ],
        ))
        .unwrap()
        .analysis
    };
    let (a_good, a_bad) = (whole(good), whole(bad));
    eprintln!("EMT Case A phase-jump margin {good} rad ({} runs)", m.runs);
    assert!(a_good.stable && !a_bad.stable, "{a_good:?} {a_bad:?}");
}
