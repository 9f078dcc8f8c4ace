//! The validation bounds of docs/equations.md §8.3–8.4 leave every paper case alone, and
//! refuse the inputs of issue 16 that used to give impossible results with exit 0.

use std::path::Path;

use gfmswing_study::run::run;
use gfmswing_study::scenario::Scenario;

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

#[test]
fn small_inertia_or_droop_is_refused_not_a_result() {
    for set in ["controls.h_s=0.0001", "controls.d_p=1e-6"] {
        let o = [
            (
                set.split('=').next().unwrap().to_string(),
                set.split('=').nth(1).unwrap().to_string(),
            ),
            ("solver.t_end_s".to_string(), "12".to_string()),
        ];
        let e = Scenario::load(&paper("case-a-none.toml"), &o).unwrap_err();
        assert_eq!(e.exit_code(), 2, "{e}");
        assert!(e.to_string().contains("RK4"), "{e}");
    }
}
