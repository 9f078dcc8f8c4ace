//! Hostile input, generated from the parameter declarations themselves: for every declared
//! scenario field (and every field of every event kind) values just outside its allowed range,
//! of the wrong type, or not among its choices are given as `--set` overrides on a paper case.
//! Each must be refused with a `ConfigError` that names the field — never a panic, never
//! accepted. Counts are printed (`cargo test -p gfmswing-study --test reliability -- --nocapture`).

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

use gfmswing_params::{Kind, Param};
use gfmswing_study::scenario::{schema, Scenario};
use gfmswing_study::sweep::SplitMix;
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

/// Log-uniform in [lo, hi] from the sweep's portable generator.
fn log_uniform(rng: &mut SplitMix, lo: f64, hi: f64) -> f64 {
    (lo.ln() + rng.unit() * (hi.ln() - lo.ln())).exp()
}

/// What one run at step `h` says: `Err(exit code)` if refused (2) or stopped as
/// numerically unstable (1), else (stable, pole slips, max δ and final δ in degrees, the
/// largest |Δω| in the last 2 s in pu).
type Answer = (bool, u32, f64, f64, f64);
type Outcome = Result<Answer, u8>;

/// Two answers agree: the same stability and slips, δ within 0.05° and the late |Δω|
/// within 1e-4 pu (1 % of its limit). RK4 at 1 ms is within ~1e-3° of the fine step on
/// these dynamics; a numerically unstable run is off by degrees in δ, or its Δω saws
/// between the ±Δω_max clamps while δ, which averages it, looks plausible.
fn agree(a: &Answer, b: &Answer) -> bool {
    a.0 == b.0
        && a.1 == b.1
        && (a.2 - b.2).abs() < 0.05
        && (a.3 - b.3).abs() < 0.05
        && (a.4 - b.4).abs() < 1e-4
}

fn outcome(file: &Path, sets: &[(String, String)], h: f64) -> Result<Outcome, String> {
    let mut sets = sets.to_vec();
    // The fixed-step engine's exact step check is what this samples.
    sets.push(("solver.method".into(), "rk4".into()));
    sets.push(("solver.step_s".into(), format!("{h:e}")));
    let r = catch_unwind(AssertUnwindSafe(|| {
        Scenario::load(file, &sets).and_then(|sc| gfmswing_study::run::run(&sc))
    }));
    match r {
        Err(_) => Err(format!("panic at {sets:?}")),
        Ok(Ok(res)) => {
            let a = &res.analysis;
            let (t, dw) = (&res.trace.t, &res.trace.dw);
            let t_late = t.last().copied().unwrap_or(0.0) - 2.0;
            let late_dw = t
                .iter()
                .zip(dw)
                .filter(|(t, _)| **t >= t_late)
                .fold(0.0_f64, |m, (_, w)| m.max(w.abs()));
            Ok(Ok((
                a.stable,
                a.pole_slips,
                a.max_delta_deg,
                a.final_delta_deg,
                late_dw,
            )))
        }
        Ok(Err(e)) => match e.exit_code() {
            // Refused before the first step (exit 2) or stopped by the per-step invariant
            // (exit 1): an error, not an answer.
            c @ (1 | 2) => Ok(Err(c)),
            c => Err(format!("exit code {c} at {sets:?}: {e}")),
        },
    }
}

/// No in-range input gives an answer with impossible physics. Inertia, droop and P filter
/// are drawn log-uniformly over (most of) their declared ranges on Case A (20 s, the phase
/// jump at 8 s) and run at the paper's 1 ms step. An answer is possible only if it is the
/// converged one: runs at a half and a quarter of the step (which agree with each other,
/// else the point sits on a stability boundary and is skipped) must give the same
/// stability, pole slips, max and final δ and late |Δω| ([`agree`]).
/// Every 1-ms run must be either an error or that converged answer (issue 16, item 1).
#[test]
fn in_range_inputs_give_converged_answers_or_errors() {
    let a = case("case-a-none.toml");
    let mut rng = SplitMix(16);
    const N: usize = 60;
    let (mut answers, mut refused, mut stopped, mut borderline) = (0, 0, 0, 0);
    let mut impossible = Vec::new();
    for _ in 0..N {
        let h_s = log_uniform(&mut rng, 1e-3, 20.0);
        let d_p = log_uniform(&mut rng, 1e-4, 1.0);
        let p_filter = if rng.unit() < 0.5 {
            0.0
        } else {
            log_uniform(&mut rng, 1e-4, 0.5)
        };
        let sets = vec![
            ("controls.h_s".to_string(), format!("{h_s:e}")),
            ("controls.d_p".to_string(), format!("{d_p:e}")),
            ("controls.p_filter_s".to_string(), format!("{p_filter:e}")),
        ];
        let answer = match outcome(&a, &sets, 1e-3).unwrap() {
            Ok(answer) => answer,
            Err(2) => {
                refused += 1;
                continue;
            }
            Err(_) => {
                stopped += 1;
                continue;
            }
        };
        let (Ok(r2), Ok(r4)) = (
            outcome(&a, &sets, 5e-4).unwrap(),
            outcome(&a, &sets, 2.5e-4).unwrap(),
        ) else {
            borderline += 1;
            continue;
        };
        if !agree(&r2, &r4) {
            borderline += 1;
            continue;
        }
        answers += 1;
        if !agree(&answer, &r4) {
            impossible.push(format!("{sets:?}: 1 ms gives {answer:?}, 0.25 ms {r4:?}"));
        }
    }
    println!(
        "reliability: {N} sampled in-range (H, D_p, P filter) points at 1 ms: {answers} converged \
         answers, {refused} refused (exit 2), {stopped} stopped as unstable (exit 1), \
         {borderline} on a boundary (skipped), {} impossible answers",
        impossible.len()
    );
    assert!(impossible.is_empty(), "{impossible:#?}");
    assert!(
        answers >= 15 && refused >= 10,
        "the sample must exercise both sides"
    );
}
