//! Hostile input, generated from the parameter declarations themselves: for every declared
//! scenario field (and every field of every event kind) values just outside its allowed range,
//! of the wrong type, or not among its choices are given as `--set` overrides on a paper case.
//! Each must be refused with a `ConfigError` that names the field — never a panic, never
//! accepted. Counts are printed (`cargo test -p gfmswing-study --test reliability -- --nocapture`).

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

use gfmswing_params::{Kind, Param};
use gfmswing_study::scenario::{schema, Scenario};
use gfmswing_study::StudyError;

fn case(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../cases/paper")
        .join(name)
}

/// Values the declaration of `p` forbids.
fn bad_values(p: &Param) -> Vec<String> {
    match p.kind {
        Kind::Float {
            min,
            max,
            min_exclusive,
            max_exclusive,
        } => {
            let mut v = vec!["\"text\"".to_string(), "nan".to_string(), "inf".to_string()];
            if min.is_finite() {
                v.push(if min_exclusive {
                    format!("{min:?}")
                } else {
                    format!("{:?}", min - 1e-9 * min.abs().max(1.0))
                });
                v.push(format!("{:?}", min - 1e6 * min.abs().max(1.0)));
            }
            if max.is_finite() {
                v.push(if max_exclusive {
                    format!("{max:?}")
                } else {
                    format!("{:?}", max + 1e-9 * max.abs().max(1.0))
                });
                v.push(format!("{:?}", max + 1e6 * max.abs().max(1.0)));
            }
            v
        }
        Kind::Int { min, max } => vec![
            format!("{}", min.saturating_sub(1)),
            format!("{}", max.saturating_add(1)),
            "1.5".into(),
            "\"x\"".into(),
        ],
        Kind::Bool => vec!["1".into(), "\"yes\"".into()],
        Kind::Choice(names) => vec![format!("\"{}-not-a-choice\"", names[0]), "3".into()],
        Kind::Text | Kind::List => vec![],
    }
}

/// Try `path = value` on `file`; `Ok(true)` if refused naming the field, `Ok(false)` if
/// accepted, `Err` if it panicked.
fn attempt(file: &Path, path: &str, value: &str) -> Result<bool, String> {
    let sets = vec![(path.to_string(), value.to_string())];
    let r = catch_unwind(AssertUnwindSafe(|| Scenario::load(file, &sets)));
    match r {
        Err(p) => Err(p
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_default()),
        Ok(Ok(_)) => Ok(false),
        Ok(Err(StudyError::Config(e))) => {
            let msg = e.to_string();
            assert!(
                msg.contains(path),
                "{path}={value}: the error does not name the field: {msg}"
            );
            Ok(true)
        }
        Ok(Err(other)) => panic!("{path}={value}: not a configuration error: {other}"),
    }
}

#[test]
fn out_of_range_values_from_the_declarations_are_refused_by_name() {
    let s = schema();
    let mut refused = 0;
    let mut panics = Vec::new();
    let mut accepted = Vec::new();
    // Top-level fields, on Case A (a phase jump).
    let a = case("case-a-none.toml");
    for p in &s.params {
        for v in bad_values(p) {
            match attempt(&a, &p.path, &v) {
                Ok(true) => refused += 1,
                Ok(false) => accepted.push(format!("{}={v}", p.path)),
                Err(m) => panics.push(format!("{}={v}: {m}", p.path)),
            }
        }
    }
    // Event fields, on a case of each kind the paper uses.
    for (file, kind) in [
        ("case-a-none.toml", "phase_jump"),
        ("case-b-none.toml", "fault"),
        ("case-e1-none.toml", "p0_step"),
    ] {
        let spec = &s.arrays[0];
        let variant = spec.variants.iter().find(|v| v.name == kind).unwrap();
        for p in &variant.params {
            for v in bad_values(p) {
                let path = format!("{}.0.{}", spec.path, p.path);
                match attempt(&case(file), &path, &v) {
                    Ok(true) => refused += 1,
                    Ok(false) => accepted.push(format!("{path}={v}")),
                    Err(m) => panics.push(format!("{path}={v}: {m}")),
                }
            }
        }
    }
    println!(
        "reliability: {refused} hostile overrides refused by name, {} accepted, {} panics",
        accepted.len(),
        panics.len()
    );
    assert!(panics.is_empty(), "panics: {panics:#?}");
    assert!(accepted.is_empty(), "accepted: {accepted:#?}");
    assert!(refused > 300, "only {refused} cases generated");
}
