//! The paper's claims judged from in-memory runs (no files): the claims table reacts to a
//! deliberately altered case, and a claim whose runs are missing is not judged.

use std::path::{Path, PathBuf};

use gfmswing_study::reproduce::{reproduce, Options, Outcome, Reproduction};
use gfmswing_study::{Fidelity, NO_PROGRESS};

fn cases() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/paper")
}

fn opts(cases_dir: PathBuf) -> Options {
    Options {
        cases_dir: Some(cases_dir),
        fidelities: vec![Fidelity::Phasor],
        margins: false,
        maps_dir: None,
        networks_dir: None,
    }
}

#[test]
fn claims_follow_an_altered_case() {
    let d = tempfile::tempdir().unwrap();
    let altered = d.path().join("cases");
    std::fs::create_dir_all(&altered).unwrap();
    for name in [
        "case-a-none.toml",
        "case-a-variable.toml",
        "case-a-adaptive.toml",
    ] {
        let mut text = std::fs::read_to_string(cases().join(name)).unwrap();
        if name == "case-a-variable.toml" {
            // A phase jump so large that the variable-VI GFM slips a pole.
            text = text.replace("jump_rad = -1.59", "jump_rad = -3.0");
        }
        std::fs::write(altered.join(name), text).unwrap();
    }
    let normal = reproduce(&opts(cases()), NO_PROGRESS).unwrap();
    let changed = reproduce(&opts(altered), NO_PROGRESS).unwrap();
    let a1 =
        |r: &Reproduction| r.claims.iter().find(|c| c.id == "A-1").unwrap().verdicts[0].clone();
    assert_eq!(a1(&normal).outcome, Outcome::Reproduced);
    assert_eq!(a1(&normal).reason, None);
    let v = a1(&changed);
    assert_eq!(v.outcome, Outcome::NotReproduced, "{}", v.numbers);
    assert!(v.numbers.contains("variable: not stable"), "{}", v.numbers);
    // The reason is computed from the run: the strategy that failed, with its slips.
    let why = v.reason.unwrap();
    assert!(
        why.starts_with("not stable: variable VI (") && why.contains("slip(s)"),
        "{why}"
    );
    // Claims whose cases are absent are not judged (not silently passed).
    let b1 = changed.claims.iter().find(|c| c.id == "B-1").unwrap();
    assert_eq!(b1.verdicts[0].outcome, Outcome::NotJudged);
}
