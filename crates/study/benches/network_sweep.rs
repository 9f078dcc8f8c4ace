//! Network sweep throughput (issue 19 item 7: "a 1 000-point network sweep in ≤ 30 s on 2
//! cores"): IEEE 39 with a distance relay at both ends of every line (68, set by rule,
//! opening breakers), 10-s phasor runs, 1 000 points — GFM count (0–9 of the ten entries of
//! `cases/networks/ieee39-gfm-study.toml`) × limiter (none, variable VI, adaptive VI,
//! sat_circular, sat_q) × faulted line (5) × breaker time (4) — through the whole sweep path
//! (point → network scenario → power flow → run with the relays → verdicts → row) on 1 and 2
//! threads; and Kundur's 360-point study sweep (`sweeps/networks-kundur.toml`, 10-s runs, 16
//! relays). Files are not written.
//! Run: `cargo bench -p gfmswing-study --bench network_sweep`.

use std::path::Path;

use divan::counter::ItemsCount;
use divan::Bencher;
use gfmswing_study::sweep::{run_points_in, Sweep};

fn main() {
    divan::main();
}

fn repo(p: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(p)
        .display()
        .to_string()
}

fn ieee39_1000() -> Sweep {
    let text = format!(
        "base = {:?}\n\
         [[axes]]\nkind = 'list'\nfield = 'network.gfm_count'\nvalues = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]\n\
         [[axes]]\nkind = 'list'\nfield = 'network.gfm.*.limiter.kind'\nvalues = ['none', 'variable', 'adaptive', 'sat_circular', 'sat_q']\n\
         [[axes]]\nkind = 'list'\nfield = 'events.0.branch.from'\ngroup = 'f'\nvalues = [16, 21, 26, 2, 4]\n\
         [[axes]]\nkind = 'list'\nfield = 'events.0.branch.to'\ngroup = 'f'\nvalues = [17, 22, 29, 3, 5]\n\
         [[axes]]\nkind = 'list'\nfield = 'relay.breaker_time_s'\nvalues = [0.05, 0.1, 0.15, 0.25]\n",
        repo("cases/networks/ieee39-gfm-study.toml")
    );
    let s = Sweep::from_text("bench.toml", &text, None).expect("valid sweep");
    assert_eq!(s.len(), 1000);
    s
}

fn all_points(bencher: Bencher, s: &Sweep, threads: usize) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("pool");
    let indices: Vec<usize> = (0..s.len()).collect();
    bencher
        .counter(ItemsCount::new(s.len()))
        .bench(|| run_points_in(s, &indices, &pool, gfmswing_study::NO_PROGRESS));
}

#[divan::bench(consts = [1, 2], sample_count = 1, sample_size = 1)]
fn ieee39_relays_1000_points<const THREADS: usize>(bencher: Bencher) {
    all_points(bencher, &ieee39_1000(), THREADS);
}

#[divan::bench(consts = [2], sample_count = 3, sample_size = 1)]
fn kundur_study_360_points<const THREADS: usize>(bencher: Bencher) {
    let s = Sweep::load(Path::new(&repo("sweeps/networks-kundur.toml"))).expect("valid sweep");
    all_points(bencher, &s, THREADS);
}

/// One shipped IEEE 39 study run (`cases/networks/ieee39-gfm-relays.toml`: three GFMs under
/// the variable VI, seven classical machines, 68 relays set by rule opening breakers, a
/// bolted fault inside line 16–17 cleared by its relays), 20 s instead of the case's 10 s,
/// through the sweep's path (power flow, plant, relays, run, verdicts; no per-instant relay
/// measurements, no files), one core. The relays-run bench in gfmswing-netrelay is the
/// undamped all-classical stress case.
#[divan::bench(args = ["ieee39-gfm-relays.toml", "ieee39-gfm-study.toml"])]
fn ieee39_shipped_case_20_s(bencher: Bencher, case: &str) {
    let sc = gfmswing_study::network::NetworkScenario::load(
        Path::new(&repo(&format!("cases/networks/{case}"))),
        &[("solver.t_end_s".into(), "20".into())],
    )
    .expect("valid scenario");
    bencher.bench(|| gfmswing_study::network::run_network_with(&sc, false).expect("runs"));
}
