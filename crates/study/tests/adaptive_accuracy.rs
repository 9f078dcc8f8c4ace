//! The adaptive phasor engine (`solver.method = "dopri5"`) against a fine fixed-step
//! reference (RK4 at 0.05 ms) on every paper case: the same trajectory on the trace's 1-ms
//! rows, the same pole slips and max δ within 0.01°, and the relay verdicts of RK4 at 1 ms
//! on the same rows (issue 17's accuracy requirement, for the engine; the event-driven relay
//! is not built yet). Counts are printed
//! (`cargo test -p gfmswing-study --test adaptive_accuracy -- --nocapture`).

use std::path::{Path, PathBuf};

use gfmswing_study::run::run;
use gfmswing_study::scenario::Scenario;

fn paper_cases() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/paper");
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    v
}

fn load(f: &Path, pairs: &[(&str, &str)]) -> Scenario {
    let sets: Vec<(String, String)> = pairs
        .iter()
        .map(|(a, b)| (a.to_string(), b.to_string()))
        .collect();
    Scenario::load(f, &sets).unwrap()
}

#[test]
fn dopri5_matches_a_fine_rk4_reference_on_every_paper_case() {
    let mut worst = (0.0_f64, String::new());
    let mut table = Vec::new();
    let mut bad: Vec<String> = Vec::new();
    for f in paper_cases() {
        let name = f.file_stem().unwrap().to_string_lossy().into_owned();
        let ad = load(
            &f,
            &[
                ("fidelity", "phasor"),
                ("solver.method", "dopri5"),
                ("solver.rtol", "1e-9"),
                ("solver.atol", "1e-11"),
            ],
        );
        let fine = load(&f, &[("fidelity", "phasor"), ("solver.step_s", "5e-5")]);
        let coarse = load(&f, &[("fidelity", "phasor")]);
        let (ra, rf, rc) = (
            run(&ad).unwrap(),
            run(&fine).unwrap(),
            run(&coarse).unwrap(),
        );
        // The same rows as RK4 at 1 ms.
        assert_eq!(ra.trace.t, rc.trace.t, "{name}: rows");
        // δ on those rows against the fine reference's rows at the same instants (at an
        // event instant both have the pre- and post-switching rows, in that order).
        let reference: Vec<f64> = rf
            .trace
            .decimated_rows(1e-3)
            .into_iter()
            .map(|k| rf.trace.delta[k])
            .collect();
        assert_eq!(reference.len(), ra.trace.len(), "{name}: reference rows");
        let mut case_worst = 0.0_f64;
        for (d, r) in ra.trace.delta.iter().zip(&reference) {
            case_worst = case_worst.max((d - r).to_degrees().abs());
        }
        let coarse_worst = rc
            .trace
            .delta
            .iter()
            .zip(&reference)
            .map(|(d, r)| (d - r).to_degrees().abs())
            .fold(0.0_f64, f64::max);
        table.push(format!(
            "{name}: |Δδ| dopri5 {case_worst:.1e}°, rk4 1 ms {coarse_worst:.1e}°; slips {} / {} / {} (dopri5 / rk4 1 ms / fine)",
            ra.analysis.pole_slips, rc.analysis.pole_slips, rf.analysis.pole_slips
        ));
        if case_worst > worst.0 {
            worst = (case_worst, name.clone());
        }
        // The relay sees the same 1-ms rows as with RK4 at 1 ms: the same verdict.
        if ra.verdict != rc.verdict {
            bad.push(format!(
                "{name}: verdict {:?} vs {:?}",
                ra.verdict, rc.verdict
            ));
        }
        if ra.analysis.pole_slips != rf.analysis.pole_slips {
            bad.push(format!("{name}: slips"));
        }
        if (ra.analysis.max_delta_deg - rf.analysis.max_delta_deg).abs() >= 0.01 {
            bad.push(format!(
                "{name}: max δ {} vs {}",
                ra.analysis.max_delta_deg, rf.analysis.max_delta_deg
            ));
        }
    }
    println!("{}", table.join("\n"));
    assert!(bad.is_empty(), "{bad:#?}");
    assert!(worst.0 < 0.01, "{worst:?}");
}
