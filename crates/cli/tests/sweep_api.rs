//! Sweeps: point generation, validation of sweep files, per-point errors, determinism over
//! threads, shards and resumption, margins, and heat maps against single runs.
//! Runs are shortened (event at 1 s, 5–8 s, 5 ms step) to keep the suite quick.

use std::path::{Path, PathBuf};

use gfmswing_params::Value;
use gfmswing_report::heatmap::{heat_map, write_map, Cell, Layout, MapRequest, Scale};
use gfmswing_store::sweep_dir::{merge, run_to_dir, SweepOptions};
use gfmswing_store::TableIo;
use gfmswing_study::margin::{margin, margin_with, Criterion, MarginStatus};
use gfmswing_study::run::run;
use gfmswing_study::scenario::Scenario;
use gfmswing_study::sweep::{run_sweep, Shard, Sweep};
use gfmswing_study::table::{Column, Table};
use gfmswing_study::{StudyError, NO_PROGRESS};

fn case(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../cases/paper")
        .join(name)
}

/// Shortened runs of a paper case: the event at 1 s, `t_end` seconds in 5 ms steps.
const SHORT: &str =
    "set = [\"events.0.t_s=1\", \"solver.t_end_s=5\", \"solver.step_s=0.005\", \"solver.settle_window_s=1\"]\n";

fn sweep(case_file: &str, body: &str) -> Result<Sweep, StudyError> {
    let text = format!(
        "base = {:?}\n{SHORT}{body}",
        case(case_file).display().to_string()
    );
    Sweep::from_text("s.toml", &text, None)
}

fn floats(s: &Sweep, axis: usize) -> Vec<f64> {
    (0..s.len())
        .map(|i| match s.point(i)[axis] {
            Value::Float(x) => *x,
            other => panic!("{other:?}"),
        })
        .collect()
}

const H_LIST: &str = "[[axes]]\nkind = 'list'\nfield = 'controls.h_s'\nvalues = [2, 4.5]\n";

#[test]
fn points_follow_the_axes() {
    // Cartesian: the last axis varies fastest.
    let s = sweep(
        "case-c1.toml",
        &format!("{H_LIST}[[axes]]\nkind = 'list'\nfield = 'limiter.kind'\nvalues = ['none', 'variable', 'adaptive']\n"),
    )
    .unwrap();
    assert_eq!(s.len(), 6);
    assert_eq!(
        s.point(1),
        [&Value::Float(2.0), &Value::Text("variable".into())],
        "integers on a real field are read as reals"
    );
    assert_eq!(
        s.point(3),
        [&Value::Float(4.5), &Value::Text("none".into())]
    );
    assert_eq!(s.scenario_at(5).unwrap().strategy().name(), "adaptive");
    assert_eq!(s.scenario_at(5).unwrap().system.apcl.h_s, 4.5);

    // Linear and log ranges include both ends; log steps by a constant ratio.
    let s = sweep(
        "case-c1.toml",
        "combine = 'zip'\n[[axes]]\nkind = 'linear'\nfield = 'controls.h_s'\nstart = 1\nstop = 2\nn = 5\n\
         [[axes]]\nkind = 'log'\nfield = 'controls.d_p'\nstart = 0.01\nstop = 1\nn = 5\n",
    )
    .unwrap();
    assert_eq!(s.len(), 5, "zip: the k-th values form point k");
    assert_eq!(floats(&s, 0), [1.0, 1.25, 1.5, 1.75, 2.0]);
    let d = floats(&s, 1);
    assert_eq!((d[0], d[4]), (0.01, 1.0));
    for w in d.windows(2) {
        assert!((w[1] / w[0] - 10f64.sqrt()).abs() < 1e-12, "{d:?}");
    }

    // Groups: zipped inside, crossed with the rest.
    let s = sweep(
        "case-c1.toml",
        "[[axes]]\nkind = 'list'\nfield = 'system.z_line_pu'\nvalues = [0.3, 0.6]\ngroup = 'line'\n\
         [[axes]]\nkind = 'list'\nfield = 'controls.p0_pu'\nvalues = [0.1, 0.2, 0.3]\n\
         [[axes]]\nkind = 'list'\nfield = 'relay.zone1.reach_pu'\nvalues = [0.24, 0.48]\ngroup = 'line'\n",
    )
    .unwrap();
    assert_eq!(s.len(), 6);
    assert_eq!(s.groups, [vec![0, 2], vec![1]]);
    let p = s.point(4);
    assert_eq!(
        (p[0], p[1], p[2]),
        (&Value::Float(0.6), &Value::Float(0.2), &Value::Float(0.48))
    );

    // Random: reproducible from the seed, within bounds, one stream per field.
    let random = |seed: u64| {
        sweep(
            "case-c1.toml",
            &format!(
                "seed = {seed}\ncombine = 'zip'\n[[axes]]\nkind = 'random'\nfield = 'controls.h_s'\nlo = 1\nhi = 9\nn = 50\n\
                 [[axes]]\nkind = 'random'\nfield = 'controls.d_p'\nlo = 1\nhi = 9\nn = 50\n\
                 [[axes]]\nkind = 'random'\nfield = 'controls.p0_pu'\nlo = 0.01\nhi = 1\nn = 50\ndistribution = 'log_uniform'\n"
            ),
        )
        .unwrap()
    };
    let (a, b, c) = (random(7), random(7), random(8));
    assert_eq!(floats(&a, 0), floats(&b, 0));
    assert_ne!(floats(&a, 0), floats(&c, 0));
    assert_ne!(
        floats(&a, 0),
        floats(&a, 1),
        "same bounds, different fields"
    );
    assert!(floats(&a, 0).iter().all(|x| (1.0..=9.0).contains(x)));
    let logs = floats(&a, 2);
    assert!(logs.iter().all(|x| (0.01..=1.0).contains(x)));
    assert!(
        logs.iter().filter(|x| **x < 0.1).count() > 10,
        "log-uniform: about half below the geometric mean"
    );
    assert_ne!(a.fingerprint(), c.fingerprint());
    assert_eq!(a.fingerprint(), b.fingerprint());

    // No axis: the base alone.
    let s = sweep("case-c1.toml", "").unwrap();
    assert_eq!(s.len(), 1);
}

#[test]
fn bad_sweep_files_name_file_line_field_and_range() {
    let err = |body: &str| sweep("case-c1.toml", body).unwrap_err();
    let check = |body: &str, code: u8, want: &[&str]| {
        let e = err(body);
        assert_eq!(e.exit_code(), code, "{e}");
        let msg = e.to_string();
        for w in want {
            assert!(msg.contains(w), "`{msg}` lacks `{w}`");
        }
    };
    // The base path is line 1 and `set` line 2 of every file here.
    check(
        "bogus = 1\n",
        2,
        &["s.toml:3:1: unknown field `bogus`", "known fields"],
    );
    check(
        "[[axes]]\nkind = 'grid'\nfield = 'controls.h_s'\n",
        2,
        &[
            "s.toml:4:8",
            "axes.0.kind",
            "one of list, linear, log, random",
        ],
    );
    check(
        "[[axes]]\nkind = 'list'\nfield = 'controls.hs'\nvalues = [1]\n",
        2,
        &["s.toml:5:1: unknown field `controls.hs`", "h_s"],
    );
    check(
        "[[axes]]\nkind = 'list'\nfield = 'controls.h_s'\nvalues = [1,\n  -1]\n",
        2,
        &["s.toml:7:3: field `controls.h_s` = -1 is out of range; allowed: (0, 1000] s"],
    );
    check(
        "[[axes]]\nkind = 'linear'\nfield = 'controls.h_s'\nstart = -1\nstop = 2\nn = 3\n",
        2,
        &["s.toml:6:", "`controls.h_s` = -1 is out of range"],
    );
    check(
        "[[axes]]\nkind = 'log'\nfield = 'controls.p0_pu'\nstart = 0\nstop = 1\nn = 3\n",
        2,
        &["s.toml:6:", "(0, inf) for a log axis"],
    );
    check(
        "[[axes]]\nkind = 'linear'\nfield = 'limiter.kind'\nstart = 0\nstop = 1\nn = 3\n",
        2,
        &[
            "needs a real-valued field",
            "one of none, variable, adaptive",
        ],
    );
    check(
        "[[axes]]\nkind = 'linear'\nfield = 'controls.h_s'\nstart = 1\nstop = 2\nn = 0\n",
        2,
        &["s.toml:8:", "integer in [1, 10000000]"],
    );
    check(
        "[[axes]]\nkind = 'list'\nfield = 'events.0.kind'\nvalues = ['fault']\n",
        2,
        &["s.toml:5:1", "cannot be swept"],
    );
    check(
        "[[axes]]\nkind = 'list'\nfield = 'events.3.t_s'\nvalues = [1]\n",
        2,
        &["s.toml:5:1", "events.3.t_s", "1 elements in `events`"],
    );
    check(
        &format!("combine = 'zip'\n{H_LIST}[[axes]]\nkind = 'list'\nfield = 'controls.d_p'\nvalues = [0.1]\n"),
        2,
        &["s.toml:10:1", "equal lengths", "`controls.h_s` has 2 values"],
    );
    check(
        &format!("{H_LIST}[[axes]]\nkind = 'list'\nfield = 'controls.h_s'\nvalues = [3]\n"),
        2,
        &["s.toml:9:1", "already varied by axis 1"],
    );
    check(
        &format!("margins = [{{ param = 'controls.h_s', lo = 1, hi = 2 }}]\n{H_LIST}"),
        2,
        &["also an axis"],
    );
    check(
        "margins = [{ param = 'events.0.jump_rad', lo = -9, hi = 0 }]\n",
        2,
        &[
            "s.toml:3:",
            "`events.0.jump_rad` = -9 is out of range; allowed: [-6.3, 6.3] rad",
        ],
    );
    check(
        "margins = [{ param = 'limiter.kind', lo = 0, hi = 1 }]\n",
        2,
        &["needs a real-valued field"],
    );
    check(
        "margins = [{ param = 'controls.h_s', lo = 2, hi = 1 }]\n",
        2,
        &["is not above lo"],
    );
    let e = Sweep::from_text(
        "s.toml",
        &format!(
            "base = {:?}\nset = ['controls.h_s=0']\n",
            case("case-c1.toml").display().to_string()
        ),
        None,
    )
    .unwrap_err();
    assert!(
        e.to_string()
            .starts_with("s.toml:2:8: field `controls.h_s` = 0"),
        "{e}"
    );
    let e = Sweep::from_text("s.toml", "base = 'nowhere.toml'\n", None).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("s.toml:1:1: field `base`: cannot read nowhere.toml"),
        "{e}"
    );
    assert_eq!(e.exit_code(), 2);
}

fn text(t: &Table, name: &str) -> Vec<String> {
    match t.column(name) {
        Some(Column::Text(v)) => v.clone(),
        other => panic!("{name}: {other:?}"),
    }
}

fn f64s(t: &Table, name: &str) -> Vec<f64> {
    match t.column(name) {
        Some(Column::F64(v)) => v.clone(),
        other => panic!("{name}: {other:?}"),
    }
}

#[test]
fn failed_points_are_recorded_not_fatal() {
    let s = sweep(
        "case-c1.toml",
        "[[axes]]\nkind = 'list'\nfield = 'limiter.i_max_pu'\nvalues = [0.9, 1.2]\n\
         [[axes]]\nkind = 'list'\nfield = 'controls.p0_pu'\nvalues = [0.45, 1.9]\n",
    )
    .unwrap();
    let t = run_sweep(&s, Some(2), NO_PROGRESS).unwrap();
    let errors = text(&t, "error");
    assert!(
        errors[0].starts_with("s.toml:6:11:")
            && errors[0].contains("I_max = 0.9 must exceed I_th = 1"),
        "{}",
        errors[0]
    );
    assert!(errors[1].contains("must exceed"));
    assert_eq!(errors[2], "", "I_max = 1.2, P0 = 0.45 runs");
    assert!(
        errors[3].contains("no stable pre-disturbance equilibrium"),
        "{}",
        errors[3]
    );
    assert!(f64s(&t, "max_delta_deg")[0].is_nan());
    assert!(f64s(&t, "max_delta_deg")[2].is_finite());
    assert_eq!(text(&t, "verdict")[0], "");
    assert_ne!(text(&t, "verdict")[2], "");
    assert_eq!(
        t.column("pole_slips"),
        Some(&Column::I64(vec![None, None, Some(0), None]))
    );
    assert_eq!(t.rows(), 4);
    let csv = t.to_csv();
    assert!(
        csv.starts_with("point,limiter.i_max_pu,controls.p0_pu,stable,"),
        "{csv}"
    );
    assert!(
        csv.lines().next().unwrap().ends_with(",verdict,error"),
        "{csv}"
    );
}

/// A sweep whose points differ in cost (a margin by bisection at each), so threads finish
/// out of order.
fn mixed_sweep() -> Sweep {
    sweep(
        "case-e1-none.toml",
        "chunk_size = 2\nmargins = [{ param = 'events.0.dp_pu', lo = 0, hi = 0.6, tol = 0.02 }]\n\
         [[axes]]\nkind = 'list'\nfield = 'limiter.kind'\nvalues = ['none', 'adaptive']\n\
         [[axes]]\nkind = 'linear'\nfield = 'controls.h_s'\nstart = 1\nstop = 7\nn = 4\n",
    )
    .unwrap()
}

#[test]
fn results_do_not_depend_on_threads() {
    let s = mixed_sweep();
    let one = run_sweep(&s, Some(1), NO_PROGRESS).unwrap();
    let two = run_sweep(&s, Some(2), NO_PROGRESS).unwrap();
    assert_eq!(one.rows(), 8);
    assert_eq!(one.to_csv(), two.to_csv());
    assert_eq!(one.to_parquet().unwrap(), two.to_parquet().unwrap());
    let m = f64s(&one, "margin.events.0.dp_pu");
    assert!(m.iter().all(|x| x.is_finite() && *x > 0.0), "{m:?}");
    assert_eq!(
        text(&one, "margin_status.events.0.dp_pu"),
        vec!["stable_below"; 8]
    );
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn three_shards_merge_to_the_single_run() {
    let s = mixed_sweep();
    let d = tempfile::tempdir().unwrap();
    let whole = d.path().join("whole");
    let o = run_to_dir(
        &s,
        &whole,
        &SweepOptions {
            threads: Some(2),
            ..Default::default()
        },
        NO_PROGRESS,
    )
    .unwrap();
    assert_eq!((o.computed, o.reused, o.table.rows()), (8, 0, 8));
    assert_eq!(
        o.table.to_csv(),
        run_sweep(&s, Some(1), NO_PROGRESS).unwrap().to_csv()
    );
    let mut dirs = Vec::new();
    for k in 1..=3 {
        let dir = d.path().join(format!("shard{k}"));
        let opts = SweepOptions {
            shard: Shard { k, n: 3 },
            threads: Some(1),
            ..Default::default()
        };
        let o = run_to_dir(&s, &dir, &opts, NO_PROGRESS).unwrap();
        assert_eq!(o.table.rows(), [3, 3, 2][k - 1]);
        dirs.push(dir);
    }
    let merged = d.path().join("merged");
    // Any order of the inputs.
    let o = merge(
        &[dirs[2].clone(), dirs[0].clone(), dirs[1].clone()],
        &merged,
        false,
    )
    .unwrap();
    assert_eq!(o.table.rows(), 8);
    for f in ["results.parquet", "results.csv", "sweep.json"] {
        assert!(read(&whole.join(f)) == read(&merged.join(f)), "{f} differs");
    }

    let usage = |r: Result<_, gfmswing_store::StoreError>| match r {
        Err(e @ gfmswing_store::StoreError::Sweep(_)) => {
            assert_eq!(e.exit_code(), 2);
            e.to_string()
        }
        Err(e) => panic!("not a sweep-folder error: {e}"),
        Ok(_) => panic!("accepted"),
    };
    let m = usage(merge(&dirs[..2], &d.path().join("m2"), false));
    assert!(m.contains("shard 3/3 missing"), "{m}");
    let m = usage(merge(
        &[dirs[0].clone(), dirs[0].clone(), dirs[1].clone()],
        &d.path().join("m3"),
        false,
    ));
    assert!(m.contains("both shard 1/3"), "{m}");
    let m = usage(merge(
        &[dirs[0].clone(), whole.clone()],
        &d.path().join("m4"),
        false,
    ));
    assert!(m.contains("is shard 1/1"), "{m}");
    let m = usage(merge(&dirs, &dirs[0], false));
    assert!(m.contains("is one of the inputs"), "{m}");
    let other = sweep("case-c1.toml", H_LIST).unwrap();
    let od = d.path().join("other");
    run_to_dir(&other, &od, &SweepOptions::default(), NO_PROGRESS).unwrap();
    let m = usage(merge(&[whole.clone(), od], &d.path().join("m5"), false));
    assert!(m.contains("hold different sweeps"), "{m}");
    // A damaged input (truncated results, garbled manifest) is bad input, named.
    let good = std::fs::read(dirs[2].join("results.parquet")).unwrap();
    std::fs::write(dirs[2].join("results.parquet"), &good[..good.len() / 2]).unwrap();
    let m = usage(merge(&dirs, &d.path().join("m7"), false));
    assert!(
        m.contains("results.parquet: cannot be read as a sweep's results"),
        "{m}"
    );
    std::fs::write(dirs[2].join("results.parquet"), &good).unwrap();
    let manifest = std::fs::read(dirs[2].join("sweep.json")).unwrap();
    std::fs::write(dirs[2].join("sweep.json"), b"{\"format\": ").unwrap();
    let m = usage(merge(&dirs, &d.path().join("m8"), false));
    assert!(
        m.contains("sweep.json: cannot be read as a sweep's manifest"),
        "{m}"
    );
    std::fs::write(dirs[2].join("sweep.json"), &manifest).unwrap();
    std::fs::remove_file(dirs[1].join("results.parquet")).unwrap();
    let m = usage(merge(&dirs, &d.path().join("m6"), false));
    assert!(m.contains("shard 2/3 is incomplete"), "{m}");
    assert!(
        !d.path().join("m6").exists(),
        "a refused merge writes nothing"
    );
    // `--out` must be new or empty: a merge onto a folder holding something is refused
    // (whatever it holds stays), and replaces it with `force`.
    let full = d.path().join("full");
    std::fs::create_dir_all(full.join("chunks")).unwrap();
    std::fs::write(full.join("chunks/000009.parquet"), b"other sweep").unwrap();
    std::fs::write(full.join("results.csv"), b"old").unwrap();
    let e = merge(std::slice::from_ref(&whole), &full, false).unwrap_err();
    assert!(
        matches!(e, gfmswing_store::StoreError::NotEmpty { .. }),
        "{e}"
    );
    assert_eq!(e.exit_code(), 2);
    assert_eq!(std::fs::read(full.join("results.csv")).unwrap(), b"old");
    merge(std::slice::from_ref(&whole), &full, true).unwrap();
    assert!(
        !full.join("chunks").exists(),
        "--force replaces what the folder held"
    );
    assert!(read(&full.join("results.csv")) == read(&whole.join("results.csv")));
}

#[test]
fn resume_reruns_only_missing_chunks() {
    let s = mixed_sweep();
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("o");
    run_to_dir(&s, &out, &SweepOptions::default(), NO_PROGRESS).unwrap();
    let csv = read(&out.join("results.csv"));
    let parquet = read(&out.join("results.parquet"));
    // What a killed run leaves: some chunks, a half-written temporary, no results.
    std::fs::remove_file(out.join("chunks/000001.parquet")).unwrap();
    std::fs::remove_file(out.join("chunks/000003.parquet")).unwrap();
    std::fs::write(
        out.join("chunks/.000003.parquet.tmp-99999.parquet"),
        b"PAR1 half",
    )
    .unwrap();
    std::fs::write(out.join("chunks/000002.parquet"), b"damaged").unwrap();
    std::fs::remove_file(out.join("results.parquet")).unwrap();
    std::fs::remove_file(out.join("results.csv")).unwrap();

    let e = run_to_dir(&s, &out, &SweepOptions::default(), NO_PROGRESS).unwrap_err();
    assert!(e.to_string().contains("--resume"), "{e}");
    assert_eq!(e.exit_code(), 2);
    let resume = SweepOptions {
        resume: true,
        ..Default::default()
    };
    let o = run_to_dir(&s, &out, &resume, NO_PROGRESS).unwrap();
    assert_eq!(
        (o.computed, o.reused),
        (6, 2),
        "chunks 1, 2 (damaged) and 3 rerun"
    );
    assert!(read(&out.join("results.csv")) == csv);
    assert!(read(&out.join("results.parquet")) == parquet);
    let left: Vec<String> = std::fs::read_dir(out.join("chunks"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains("tmp"))
        .collect();
    assert!(left.is_empty(), "temporaries removed: {left:?}");

    // Another sweep or shard cannot resume into this folder.
    let other = sweep("case-e1-none.toml", H_LIST).unwrap();
    let e = run_to_dir(&other, &out, &resume, NO_PROGRESS).unwrap_err();
    assert!(e.to_string().contains("cannot resume"), "{e}");
    let shard = SweepOptions {
        shard: Shard { k: 1, n: 2 },
        resume: true,
        ..Default::default()
    };
    let e = run_to_dir(&s, &out, &shard, NO_PROGRESS).unwrap_err();
    assert!(e.to_string().contains("shard"), "{e}");
    assert!(
        read(&out.join("results.csv")) == csv,
        "refusals change nothing"
    );
}

#[test]
fn margin_brackets_the_boundary_and_checks_both_ends() {
    // Case C-I (no limitation, H = 3): the phase jump it survives.
    let sc = Scenario::load(
        &case("case-c1.toml"),
        &[
            ("events.0.t_s".into(), "1".into()),
            ("solver.t_end_s".into(), "8".into()),
            ("solver.step_s".into(), "0.005".into()),
        ],
    )
    .unwrap();
    let stable = |x: f64| {
        let mut r = sc.resolved.clone();
        r.apply_overrides(&[("events.0.jump_rad".into(), format!("{x}"))])
            .unwrap();
        run(&Scenario::from_resolved(r, None).unwrap())
            .unwrap()
            .analysis
            .stable
    };
    let m = margin(&sc, "events.0.jump_rad", -3.0, 0.0, 0.01).unwrap();
    assert_eq!(m.status, MarginStatus::StableAbove, "{m:?}");
    let (good, bad) = (m.margin.unwrap(), m.unstable.unwrap());
    assert!(bad < good && good - bad <= 0.01, "{m:?}");
    assert!(
        stable(good) && !stable(bad),
        "the bracket straddles the boundary"
    );
    assert!(m.runs >= 2 + 8, "both ends, then bisection: {m:?}");
    // A heavier load is less stable: stable below.
    let m = margin(&sc, "controls.p0_pu", 0.1, 0.95, 0.01).unwrap();
    assert_eq!(m.status, MarginStatus::StableBelow, "{m:?}");
    assert!(m.margin.unwrap() < m.unstable.unwrap());
    let m = margin(&sc, "events.0.jump_rad", -0.5, 0.0, 0.01).unwrap();
    assert_eq!(
        (m.status, m.margin, m.runs),
        (MarginStatus::StableAtBothEnds, None, 2)
    );
    let m = margin(&sc, "events.0.jump_rad", -3.0, -2.8, 0.01).unwrap();
    assert_eq!(m.status, MarginStatus::UnstableAtBothEnds);
    // A run that cannot start counts as not stable, and says why.
    let m = margin(&sc, "controls.p0_pu", 0.5, 1.9, 0.05).unwrap();
    assert!(
        m.note
            .as_deref()
            .unwrap_or("")
            .contains("controls.p0_pu = 1.9"),
        "{m:?}"
    );

    // Synchronism only: settling within the (short) run is not asked for.
    let e = Scenario::load(
        &case("case-e1-none.toml"),
        &[
            ("events.0.t_s".into(), "1".into()),
            ("solver.t_end_s".into(), "5".into()),
            ("solver.step_s".into(), "0.005".into()),
        ],
    )
    .unwrap();
    let strict = margin(&e, "events.0.dp_pu", 0.0, 1.0, 0.01).unwrap();
    let sync = margin_with(&e, "events.0.dp_pu", 0.0, 1.0, 0.01, Criterion::NoPoleSlip).unwrap();
    assert_eq!(
        (strict.status, sync.status),
        (MarginStatus::StableBelow, MarginStatus::StableBelow)
    );
    assert!(
        sync.margin.unwrap() > strict.margin.unwrap() + 0.1,
        "{strict:?} {sync:?}"
    );
    let slips = |x: f64| {
        let mut r = e.resolved.clone();
        r.apply_overrides(&[("events.0.dp_pu".into(), format!("{x}"))])
            .unwrap();
        run(&Scenario::from_resolved(r, None).unwrap())
            .unwrap()
            .analysis
            .pole_slips
    };
    assert_eq!(slips(sync.margin.unwrap()), 0);
    assert!(slips(sync.unstable.unwrap()) > 0);

    for (field, lo, hi, tol, want) in [
        ("controls.hs", 0.0, 1.0, 0.1, "unknown field"),
        ("limiter.kind", 0.0, 1.0, 0.1, "real-valued"),
        ("controls.h_s", 2.0, 1.0, 0.1, "lo < hi"),
        ("controls.h_s", 1.0, 2.0, 0.0, "tol must be"),
        (
            "controls.h_s",
            -1.0,
            2.0,
            0.1,
            "outside the field's range (0, 1000] s",
        ),
    ] {
        let e = margin(&sc, field, lo, hi, tol).unwrap_err();
        assert!(
            matches!(e, StudyError::Margin(_)) && e.to_string().contains(want),
            "{e}"
        );
    }
}

#[test]
fn map_cells_equal_single_runs() {
    let s = sweep(
        "case-c1.toml",
        "[[axes]]\nkind = 'list'\nfield = 'controls.h_s'\nvalues = [1.5, 3]\n\
         [[axes]]\nkind = 'list'\nfield = 'events.0.jump_rad'\nvalues = [-0.3, -2.5, -1.5]\n",
    )
    .unwrap();
    let t = run_sweep(&s, None, NO_PROGRESS).unwrap();
    let req = MapRequest {
        x: "controls.h_s".into(),
        y: "events.0.jump_rad".into(),
        color: "verdict".into(),
        filters: vec![],
        title: None,
    };
    let m = heat_map(&t, &req).unwrap();
    let Layout::Grid { xs, ys, cells } = &m.layout else {
        panic!("a full grid is drawn as cells")
    };
    assert_eq!((xs.len(), ys.len()), (2, 3));
    assert_eq!(ys[0].to_string(), "-2.5", "numbers ascending");
    let mut verdicts = std::collections::BTreeSet::new();
    for (ix, x) in xs.iter().enumerate() {
        for (iy, y) in ys.iter().enumerate() {
            let sc = Scenario::from_text(
                "single.toml",
                &std::fs::read_to_string(case("case-c1.toml")).unwrap(),
                None,
                &[
                    ("events.0.t_s".into(), "1".into()),
                    ("solver.t_end_s".into(), "5".into()),
                    ("solver.step_s".into(), "0.005".into()),
                    ("solver.settle_window_s".into(), "1".into()),
                    ("controls.h_s".into(), x.to_string()),
                    ("events.0.jump_rad".into(), y.to_string()),
                ],
            )
            .unwrap();
            let v = run(&sc).unwrap().verdict.as_str();
            assert_eq!(m.cell_text(ix, iy).as_deref(), Some(v), "cell {x}, {y}");
            verdicts.insert(v);
        }
    }
    assert!(verdicts.len() > 1, "the map is not uniform: {verdicts:?}");
    let Scale::Categories(cats) = &m.scale else {
        panic!()
    };
    assert_eq!(
        cats.len(),
        verdicts.len(),
        "a legend entry per verdict present"
    );
    assert!(cells
        .iter()
        .flatten()
        .all(|c| matches!(c, Cell::Category(_))));

    // A continuous colour, a filter, and the files.
    let mut r = req.clone();
    r.color = "max_delta_deg".into();
    r.filters = vec![("controls.h_s".into(), "3".into())];
    let m = heat_map(&t, &r).unwrap();
    assert!(matches!(m.scale, Scale::Continuous { min, max } if min < max));
    let Layout::Grid { xs, .. } = &m.layout else {
        panic!()
    };
    assert_eq!(xs.len(), 1);
    let d = tempfile::tempdir().unwrap();
    let (svg, png) = write_map(&m, &d.path().join("maps/m.svg")).unwrap();
    assert!(std::fs::read_to_string(svg)
        .unwrap()
        .contains("max_delta_deg"));
    assert!(read(&png).starts_with(b"\x89PNG"));

    // Two rows in one cell: the sweep varies a third field.
    let mut r = req.clone();
    r.y = "stable".into();
    let e = heat_map(&t, &r).unwrap_err();
    assert!(e.to_string().contains("--where"), "{e}");
    let mut r = req.clone();
    r.color = "margin".into();
    assert!(heat_map(&t, &r)
        .unwrap_err()
        .to_string()
        .contains("no margin column"));
    r.color = "nope".into();
    assert!(heat_map(&t, &r)
        .unwrap_err()
        .to_string()
        .contains("columns: point,"));
}

#[test]
fn random_samples_are_drawn_as_points() {
    let s = sweep(
        "case-c1.toml",
        "combine = 'zip'\n[[axes]]\nkind = 'random'\nfield = 'controls.h_s'\nlo = 1\nhi = 9\nn = 6\n\
         [[axes]]\nkind = 'random'\nfield = 'controls.d_p'\nlo = 0.02\nhi = 0.2\nn = 6\n",
    )
    .unwrap();
    let t = run_sweep(&s, None, NO_PROGRESS).unwrap();
    let req = MapRequest {
        x: "controls.h_s".into(),
        y: "controls.d_p".into(),
        color: "stable".into(),
        filters: vec![],
        title: Some("t".into()),
    };
    let m = heat_map(&t, &req).unwrap();
    let Layout::Points(p) = &m.layout else {
        panic!("6 scattered samples on a 6 × 6 grid of distinct values")
    };
    assert_eq!(p.len(), 6);
    let d = tempfile::tempdir().unwrap();
    write_map(&m, &d.path().join("p.png")).unwrap();
    assert!(d.path().join("p.svg").exists() && d.path().join("p.png").exists());
}

#[test]
fn report_sweeps_exist_and_validate() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../sweeps");
    for s in ["none", "variable", "adaptive"] {
        let a = Sweep::load(&dir.join(format!("case-a-h-dp-{s}.toml"))).unwrap();
        assert_eq!(
            a.axes.iter().map(|x| x.field.as_str()).collect::<Vec<_>>(),
            ["controls.h_s", "controls.d_p"]
        );
        assert_eq!(a.scenario_at(0).unwrap().strategy().name(), s);
        let d = Sweep::load(&dir.join(format!("case-d-zl-zg-{s}.toml"))).unwrap();
        let sc = d.scenario_at(d.len() - 1).unwrap();
        assert_eq!(sc.strategy().name(), s);
        assert!(matches!(sc.events[0], gfmswing_model::Event::Fault { .. }));
        // The relay follows the line: zone 1 stays at 80 % of Z_l at every point.
        for i in [0, 7, d.len() - 1] {
            let sc = d.scenario_at(i).unwrap();
            let ratio = sc.relay.zones[0].reach_pu / sc.system.network.z_line.norm();
            assert!((ratio - 0.8).abs() < 1e-12, "point {i}: {ratio}");
        }
    }
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        Sweep::load(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    }
}

#[test]
fn axis_columns_take_the_type_of_their_field() {
    let s = sweep(
        "case-c1.toml",
        "[[axes]]\nkind = 'list'\nfield = 'relay.ost.enabled'\nvalues = [true, false]\n\
         [[axes]]\nkind = 'list'\nfield = 'relay.front_end.samples_per_cycle'\nvalues = [16]\n\
         [[axes]]\nkind = 'list'\nfield = 'limiter.kind'\nvalues = ['adaptive']\n",
    )
    .unwrap();
    let t = run_sweep(&s, Some(1), NO_PROGRESS).unwrap();
    assert_eq!(
        t.column("relay.ost.enabled"),
        Some(&Column::Bool(vec![Some(true), Some(false)]))
    );
    assert_eq!(
        t.column("relay.front_end.samples_per_cycle"),
        Some(&Column::I64(vec![Some(16), Some(16)]))
    );
    assert_eq!(
        t.column("limiter.kind"),
        Some(&Column::Text(vec!["adaptive".into(), "adaptive".into()]))
    );
    assert_eq!(
        t.column("point"),
        Some(&Column::I64(vec![Some(0), Some(1)]))
    );
    let back = Table::from_parquet(t.to_parquet().unwrap()).unwrap();
    assert_eq!(back.to_csv(), t.to_csv(), "types survive Parquet");
    assert_eq!(s.columns().len(), t.columns.len());
}
