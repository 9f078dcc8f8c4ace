//! Network sweeps (issue 19 item 6): a sweep whose base is a network scenario — every point
//! a network run with its relays, one row each. Checked: rows equal single runs of the
//! point's scenario; `ARRAY.*.FIELD` axes set every element; `network.gfm_count` and the IBR
//! share; results independent of threads and shards (issue 19 item 8); what a network sweep
//! cannot take is refused with the field named.

use std::path::{Path, PathBuf};

use gfmswing_netrelay::NetVerdict;
use gfmswing_store::sweep_dir::{merge, run_to_dir, SweepOptions};
use gfmswing_store::TableIo;
use gfmswing_study::network::run_network;
use gfmswing_study::sweep::{run_sweep, Shard, Sweep};
use gfmswing_study::table::{Column, Table};
use gfmswing_study::{StudyError, NO_PROGRESS};

fn base() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/networks/kundur-gfm-relays.toml")
}

/// A sweep of Kundur's study base, runs shortened to 3 s.
fn sweep(body: &str) -> Result<Sweep, StudyError> {
    let text = format!(
        "base = {:?}\nset = [\"solver.t_end_s=3\"]\nchunk_size = 2\n{body}",
        base().display().to_string()
    );
    Sweep::from_text("s.toml", &text, None)
}

/// IBR share × limiter × two faulted places (grouped), 2 × 2 × 2 points.
const AXES: &str = "[[axes]]\nkind = 'list'\nfield = 'network.gfm_count'\nvalues = [1, 4]\n\
    [[axes]]\nkind = 'list'\nfield = 'network.gfm.*.limiter.kind'\nvalues = ['variable', 'sat_circular']\n\
    [[axes]]\nkind = 'list'\nfield = 'events.0.branch.ckt'\ngroup = 'f'\nvalues = ['1', '2']\n\
    [[axes]]\nkind = 'list'\nfield = 'events.0.m'\ngroup = 'f'\nvalues = [0.3, 0.9]\n";

fn col<'a>(t: &'a Table, name: &str) -> &'a Column {
    &t.columns
        .iter()
        .find(|(n, _)| n == name)
        .unwrap_or_else(|| panic!("no column {name}"))
        .1
}

fn ints(t: &Table, name: &str) -> Vec<i64> {
    match col(t, name) {
        Column::I64(v) => v.iter().map(|x| x.expect("a value")).collect(),
        other => panic!("{name}: {other:?}"),
    }
}

fn texts(t: &Table, name: &str) -> Vec<String> {
    match col(t, name) {
        Column::Text(v) => v.clone(),
        other => panic!("{name}: {other:?}"),
    }
}

fn floats(t: &Table, name: &str) -> Vec<f64> {
    match col(t, name) {
        Column::F64(v) => v.clone(),
        other => panic!("{name}: {other:?}"),
    }
}

#[test]
fn a_network_sweep_row_is_the_run_of_its_scenario() {
    let s = sweep(AXES).unwrap();
    assert!(s.is_network());
    assert_eq!(s.len(), 8);
    let t = run_sweep(&s, Some(2), NO_PROGRESS).unwrap();
    assert!(
        texts(&t, "error").iter().all(String::is_empty),
        "{:?}",
        texts(&t, "error")
    );
    for i in 0..s.len() {
        let sc = s.network_at(i).unwrap();
        // The wildcard axis set every GFM entry, whatever gfm_count keeps.
        let kinds: Vec<String> = sc
            .resolved
            .array("network.gfm")
            .iter()
            .map(|e| e.text("limiter.kind").to_string())
            .collect();
        assert_eq!(kinds.len(), 4);
        assert!(kinds.iter().all(|k| *k == kinds[0]), "{kinds:?}");
        assert_eq!(sc.devices.gfm.len(), [1, 4][i / 4]);
        let r = run_network(&sc).unwrap();
        let count = |v: NetVerdict| r.relays.iter().filter(|x| x.verdict == v).count() as i64;
        for v in NetVerdict::ALL {
            assert_eq!(
                ints(&t, &format!("relays.{}", v.as_str()))[i],
                count(v),
                "point {i} {v:?}"
            );
        }
        assert_eq!(ints(&t, "relays")[i], 16);
        let mis: Vec<&str> = r
            .relays
            .iter()
            .filter(|x| x.verdict != NetVerdict::Correct)
            .map(|x| x.report.id.as_str())
            .collect();
        assert_eq!(texts(&t, "misoperating")[i], mis.join(";"));
        assert_eq!(
            ints(&t, "breakers_opened")[i],
            r.relays
                .iter()
                .filter(|x| x.report.breaker_open_s.is_some())
                .count() as i64
        );
        assert_eq!(
            floats(&t, "ibr_share")[i],
            r.summary["ibr_share"].as_f64().unwrap()
        );
    }
    // The IBR share: one GFM at bus 2 (700 MW of the 2 800 MW scheduled, the slack's share
    // grows with the losses) and all four.
    let share = floats(&t, "ibr_share");
    assert!((0.23..0.25).contains(&share[0]), "{share:?}");
    assert_eq!(share[4], 1.0);
}

#[test]
fn network_sweep_results_do_not_depend_on_threads_or_shards() {
    let s = sweep(AXES).unwrap();
    let one = run_sweep(&s, Some(1), NO_PROGRESS).unwrap();
    let two = run_sweep(&s, Some(2), NO_PROGRESS).unwrap();
    assert_eq!(one.to_parquet().unwrap(), two.to_parquet().unwrap());
    let d = tempfile::tempdir().unwrap();
    let whole = d.path().join("whole");
    run_to_dir(&s, &whole, &SweepOptions::default(), NO_PROGRESS).unwrap();
    let mut dirs = Vec::new();
    for k in 1..=3 {
        let dir = d.path().join(format!("shard{k}"));
        let opts = SweepOptions {
            shard: Shard { k, n: 3 },
            threads: Some(1),
            ..Default::default()
        };
        run_to_dir(&s, &dir, &opts, NO_PROGRESS).unwrap();
        dirs.push(dir);
    }
    let merged = d.path().join("merged");
    merge(&dirs, &merged, false).unwrap();
    for f in ["results.parquet", "results.csv", "sweep.json"] {
        assert!(
            std::fs::read(whole.join(f)).unwrap() == std::fs::read(merged.join(f)).unwrap(),
            "{f} differs"
        );
    }
    assert_eq!(
        std::fs::read(whole.join("results.csv")).unwrap(),
        one.to_csv().into_bytes()
    );
}

#[test]
fn what_a_network_sweep_cannot_take_is_refused_by_field() {
    let e = sweep("margins = [{ param = 'events.0.m', lo = 0.1, hi = 0.9 }]\n").unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert!(
        e.to_string()
            .contains("margins are not computed in network sweeps"),
        "{e}"
    );
    // gfm_count beyond the entries: at the point, named.
    let s =
        sweep("[[axes]]\nkind = 'list'\nfield = 'network.gfm_count'\nvalues = [2, 5]\n").unwrap();
    let t = run_sweep(&s, Some(1), NO_PROGRESS).unwrap();
    let err = texts(&t, "error");
    assert!(err[0].is_empty(), "{}", err[0]);
    assert!(
        err[1].contains("network.gfm_count") && err[1].contains("[0, 4]"),
        "{}",
        err[1]
    );
    // A wildcard over an array the base has no entries in.
    let e =
        sweep("[[axes]]\nkind = 'list'\nfield = 'network.sg.*.h_s'\nvalues = [3.0]\n").unwrap_err();
    assert!(e.to_string().contains("no elements in this array"), "{e}");
    // A value out of the field's range fails when the file is read.
    let e = sweep(
        "[[axes]]\nkind = 'list'\nfield = 'network.gfm.*.limiter.kind'\nvalues = ['bogus']\n",
    )
    .unwrap_err();
    assert!(e.to_string().contains("limiter.kind"), "{e}");
    // A SMIB-only accessor says why.
    let s = sweep(AXES).unwrap();
    assert!(s
        .scenario_at(0)
        .unwrap_err()
        .to_string()
        .contains("network scenario"));
}
