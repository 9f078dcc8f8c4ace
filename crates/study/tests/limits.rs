//! The validation bounds of docs/equations.md §8.3–8.4 leave every paper case alone, and
//! refuse the inputs of issue 16 that used to give impossible results with exit 0.

use std::path::Path;

use gfmswing_study::run::run;
use gfmswing_study::scenario::Scenario;
use gfmswing_study::Fidelity;

fn paper(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../cases/paper")
        .join(name)
}

#[test]
fn all_sixteen_paper_cases_run_without_error() {
    let mut files: Vec<_> = std::fs::read_dir(paper(""))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert_eq!(files.len(), 16);
    for f in files {
        let sc = Scenario::load(&f, &[]).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        run(&sc).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
    }
}

/// Inside the declared ranges, inputs for which fixed-step RK4 amplifies a mode the model
/// damps are refused before a step is taken (docs/equations.md §8.3), naming the field that
/// was changed. H = 0.0025 s gives the swing loop a fast root near −1/(2 H D_p) = −4000 s⁻¹,
/// h·λ ≈ −4 beyond RK4's −2.785: before the exact check it ran to exit 0 with a trace that
/// oscillated inside the Δω clamp. A P filter of 0.2 ms has λ = −5000 s⁻¹ (a third state).
#[test]
fn small_inertia_droop_or_filter_is_refused_not_a_result() {
    for (set, fidelity) in [
        ("controls.h_s=0.0001", Fidelity::Phasor),
        ("controls.d_p=1e-6", Fidelity::Phasor),
        ("controls.h_s=0.0025", Fidelity::Phasor),
        ("controls.p_filter_s=0.0002", Fidelity::Phasor),
        ("controls.h_s=0.000001", Fidelity::Emt),
    ] {
        let (field, value) = set.split_once('=').unwrap();
        let o = [
            (field.to_string(), value.to_string()),
            ("solver.t_end_s".to_string(), "12".to_string()),
            ("solver.method".to_string(), "rk4".to_string()),
        ];
        let mut sc = Scenario::load(&paper("case-a-none.toml"), &o).unwrap();
        sc.fidelity = fidelity;
        let e = run(&sc).err().unwrap_or_else(|| panic!("{set}: a result"));
        assert_eq!(e.exit_code(), 2, "{set}: {e}");
        let msg = e.to_string();
        assert!(
            msg.contains("RK4") && msg.contains(&format!("`{field}`")),
            "{set}: {msg}"
        );
    }
}

/// Issue 17 item 6: the adaptive engine (the default) runs the inputs fixed-step RK4 must
/// refuse, with small steps chosen by its error control, and gets the answer of RK4 at a
/// step small enough to be stable (a tenth of its largest stable step): the same pole slips,
/// max δ within 0.01°.
#[test]
fn the_adaptive_engine_runs_small_inertia_and_droop_correctly() {
    for (set, step) in [
        ("controls.h_s=0.0001", "2e-5"),
        ("controls.d_p=1e-6", "2e-5"),
        ("controls.h_s=0.0025", "2e-4"),
    ] {
        let (field, value) = set.split_once('=').unwrap();
        let load = |extra: &[(&str, &str)]| {
            let mut o = vec![
                (field.to_string(), value.to_string()),
                ("solver.t_end_s".to_string(), "10".to_string()),
            ];
            o.extend(extra.iter().map(|(a, b)| (a.to_string(), b.to_string())));
            Scenario::load(&paper("case-a-none.toml"), &o).unwrap()
        };
        let ad = run(&load(&[])).unwrap_or_else(|e| panic!("{set}: {e}"));
        let fine = run(&load(&[("solver.method", "rk4"), ("solver.step_s", step)]))
            .unwrap_or_else(|e| panic!("{set} at {step}: {e}"));
        assert_eq!(ad.analysis.pole_slips, fine.analysis.pole_slips, "{set}");
        assert!(
            (ad.analysis.max_delta_deg - fine.analysis.max_delta_deg).abs() < 0.01,
            "{set}: max δ {} vs {}",
            ad.analysis.max_delta_deg,
            fine.analysis.max_delta_deg
        );
    }
}

/// Inputs inside the declared ranges at which the adaptive engine's steps are held to its
/// stability limit by a mode far faster than the run (H = 1e-6 s: 6e7 steps, 83 s of CPU;
/// D_p = 1e-9: 4e8 steps, hours) are refused with exit 2 before a step is taken, naming the
/// field and the steps it would need; the file's own line when the field is set there.
/// H = 1e-4 (6e5 steps) still runs (`the_adaptive_engine_runs_small_inertia_and_droop_correctly`).
#[test]
fn inputs_the_adaptive_engine_could_not_finish_are_refused() {
    for (set, needs) in [
        ("controls.h_s=0.000001", 6.04e7),
        ("controls.d_p=1e-9", 4.31e8),
    ] {
        let (field, value) = set.split_once('=').unwrap();
        let o = [(field.to_string(), value.to_string())];
        let sc = Scenario::load(&paper("case-a-none.toml"), &o).unwrap();
        let e = run(&sc).err().unwrap_or_else(|| panic!("{set}: a result"));
        assert_eq!(e.exit_code(), 2, "{set}: {e}");
        let msg = e.to_string();
        assert!(
            msg.contains("stiff") && msg.contains(&format!("`{field}`")),
            "{set}: {msg}"
        );
        assert!(msg.contains(&format!("{needs:.2e} steps")), "{set}: {msg}");
    }
    // Set in a file: the file and line are named (the APCL's 2·H·D_p is the fast mode).
    let dir = std::env::temp_dir().join(format!("gfmswing-stiff-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("stiff.toml");
    let text = std::fs::read_to_string(paper("case-a-none.toml"))
        .unwrap()
        .replace("h_s = 7.0", "h_s = 1e-6");
    std::fs::write(&f, text).unwrap();
    let Err(e) = run(&Scenario::load(&f, &[]).unwrap()) else {
        panic!("H = 1e-6 in a file: a result");
    };
    let msg = e.to_string();
    assert!(
        msg.contains("stiff.toml:") && msg.contains("`controls.h_s`"),
        "{msg}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// An inertia at the bottom of its range (1e-300 s) overflows the linearised model's rates:
/// both engines refuse it naming the field (the spectral radius of an overflowed step
/// matrix was read as 0, and the adaptive engine returned a four-row trace frozen at the
/// phase jump, "stable").
#[test]
fn an_inertia_whose_rates_overflow_is_refused() {
    for method in ["rk4", "dopri5"] {
        let o = [
            ("controls.h_s".to_string(), "1e-300".to_string()),
            ("solver.method".to_string(), method.to_string()),
        ];
        let sc = Scenario::load(&paper("case-a-none.toml"), &o).unwrap();
        let e = run(&sc)
            .err()
            .unwrap_or_else(|| panic!("{method}: a result"));
        assert_eq!(e.exit_code(), 2, "{method}: {e}");
        let msg = e.to_string();
        assert!(msg.contains("`controls.h_s`"), "{method}: {msg}");
        assert!(
            msg.contains("overflow") || msg.contains("stiff"),
            "{method}: {msg}"
        );
    }
}
