//! Quasi-static sweep throughput: 20-s Case A scenarios (no limitation, phase jump at 8 s)
//! per second through the whole sweep path (point → scenario → phasor run → analysis →
//! relay → verdict → row), on a local rayon pool of 1 or 2 threads: the adaptive engine
//! (the default, `dopri5`, with and without early exit) and fixed-step RK4 at the paper's
//! 1 ms step and coarser ones. Files are not written (a chunk of 64 rows costs well under a
//! millisecond).
//! Run: `cargo bench -p gfmswing-study --bench sweep_throughput`.

use std::path::Path;

use divan::counter::ItemsCount;
use divan::Bencher;
use gfmswing_study::sweep::{run_points_in, Sweep};

fn main() {
    divan::main();
}

const POINTS: usize = 32;

fn sweep_with(set: &str, early_exit: &str) -> Sweep {
    let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/paper/case-a-none.toml");
    let text = format!(
        "base = {:?}\nset = [{set}]\nearly_exit = \"{early_exit}\"\n\
         [[axes]]\nkind = \"linear\"\nfield = \"controls.h_s\"\nstart = 1\nstop = 16\nn = {POINTS}\n",
        base.display().to_string()
    );
    Sweep::from_text("bench.toml", &text, None).expect("valid sweep")
}

fn sweep(step_s: f64) -> Sweep {
    sweep_with(
        &format!("\"solver.method=rk4\", \"solver.step_s={step_s}\""),
        "none",
    )
}

#[divan::bench(args = [0.001, 0.002, 0.005, 0.01], consts = [1, 2], sample_count = 10, sample_size = 1)]
fn case_a_20s_points<const THREADS: usize>(bencher: Bencher, step_s: f64) {
    all_points(bencher, &sweep(step_s), THREADS);
}

/// Every point of `s` on a pool of `threads`.
fn all_points(bencher: Bencher, s: &Sweep, threads: usize) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("pool");
    let indices: Vec<usize> = (0..POINTS).collect();
    bencher
        .counter(ItemsCount::new(POINTS))
        .bench(|| run_points_in(s, &indices, &pool, gfmswing_study::NO_PROGRESS));
}

/// The adaptive engine (the default) with the event-driven relay: without early exit, and
/// stopping at the first slip or once settled (`early_exit`).
#[divan::bench(args = ["none", "first_slip_or_settled"], consts = [1, 2], sample_count = 10, sample_size = 1)]
fn case_a_20s_points_dopri5<const THREADS: usize>(bencher: Bencher, early_exit: &str) {
    all_points(bencher, &sweep_with("", early_exit), THREADS);
}

/// The sweep's own cost per point: building the scenario from the base and the point's
/// values (no simulation).
#[divan::bench]
fn scenario_of_a_point(bencher: Bencher) {
    let s = sweep(0.001);
    bencher.bench(|| s.scenario_at(divan::black_box(7)).expect("valid point"));
}

/// One point on one thread, whole (`Sweep::evaluate`: scenario, `run::run` with analysis,
/// relay, verdict and summary, row), against the engine and relay alone on the same
/// scenario: the difference is what the sweep and `run` add per point.
#[divan::bench(args = ["evaluate", "engine_and_relay"], sample_count = 30)]
fn one_point_1ms(bencher: Bencher, what: &str) {
    let s = sweep(0.001);
    let sc = s.scenario_at(7).expect("valid point");
    match what {
        "evaluate" => bencher.bench(|| s.evaluate(divan::black_box(7))),
        _ => bencher.bench(|| {
            let tr = gfmswing_sim::run_phasor(&sc.system, &sc.events, &sc.solver).expect("runs");
            gfmswing_study::run::relay_on_trace(&sc.relay, sc.relay.processing_interval_s, &tr)
        }),
    }
}

/// The report's six verdict-map sweeps of issue 17 (1 908 points: Case A over (H, D_p) and
/// Case D over (Z_l, Z_g), each without limitation, with the variable and the adaptive VI;
/// `sweeps/case-a-h-dp-*.toml`, `sweeps/case-d-zl-zg-*.toml`), every point through the
/// sweep path as `gfmswing sweep` runs it (the sweep files' own settings: no early exit, the
/// relay's own scheme), files not written. The 234 points without a pre-fault equilibrium
/// are refused at once and count as points, as in the results table.
#[divan::bench(consts = [1, 2], sample_count = 5, sample_size = 1)]
fn report_sweeps_1908_points<const THREADS: usize>(bencher: Bencher) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../sweeps");
    let sweeps: Vec<Sweep> = ["case-a-h-dp", "case-d-zl-zg"]
        .iter()
        .flat_map(|m| ["none", "variable", "adaptive"].map(|l| format!("{m}-{l}.toml")))
        .map(|f| Sweep::load(&dir.join(f)).expect("sweep file"))
        .collect();
    let total: usize = sweeps.iter().map(Sweep::len).sum();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(THREADS)
        .build()
        .expect("pool");
    bencher.counter(ItemsCount::new(total)).bench(|| {
        sweeps
            .iter()
            .map(|s| {
                let indices: Vec<usize> = (0..s.len()).collect();
                run_points_in(s, &indices, &pool, gfmswing_study::NO_PROGRESS).len()
            })
            .sum::<usize>()
    });
}
