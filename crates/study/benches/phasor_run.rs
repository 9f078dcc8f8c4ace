//! Engine speed on the paper's Case A (20 s, event at 8 s), per strategy: fixed-step RK4
//! (1 ms) alone and with the relay on its clock; the adaptive engine with the event-driven
//! relay, without and with the 1-ms trace.
//! Run: `cargo bench -p gfmswing-study --bench phasor_run`.

use std::path::Path;

use divan::Bencher;
use gfmswing_sim::{run_phasor, EarlyExit};
use gfmswing_study::run::{relay_on_trace, run, run_with, Detail};
use gfmswing_study::scenario::Scenario;

fn main() {
    divan::main();
}

fn case(name: &str) -> Scenario {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../cases/paper")
        .join(format!("case-a-{name}.toml"));
    Scenario::load(&p, &[]).expect("case file")
}

#[divan::bench(args = ["none", "variable", "adaptive"])]
fn case_a_20s_simulation(bencher: Bencher, name: &str) {
    let sc = case(name);
    bencher.bench(|| run_phasor(&sc.system, &sc.events, &sc.solver).expect("runs"));
}

#[divan::bench(args = ["none", "variable", "adaptive"])]
fn case_a_20s_simulation_and_relay(bencher: Bencher, name: &str) {
    let sc = case(name);
    bencher.bench(|| {
        let tr = run_phasor(&sc.system, &sc.events, &sc.solver).expect("runs");
        relay_on_trace(&sc.relay, sc.relay.processing_interval_s, &tr)
    });
}

/// The adaptive engine (`solver.method = "dopri5"`, the defaults) with the event-driven
/// relay on its 1-ms clock, analysis and verdict: what a sweep point costs (no trace rows).
#[divan::bench(args = ["none", "variable", "adaptive"])]
fn case_a_20s_dopri5_engine_and_relay(bencher: Bencher, name: &str) {
    let sc = dopri5(name);
    bencher.bench(|| run_with(&sc, Detail::Lean(EarlyExit::default())).expect("runs"));
}

/// The same with the trace at `outputs.trace_interval_s` = 1 ms (20 000 rows read off the
/// dense output) and the summary: what `gfmswing run` computes before writing files.
#[divan::bench(args = ["none", "variable", "adaptive"])]
fn case_a_20s_dopri5_full_run(bencher: Bencher, name: &str) {
    let sc = dopri5(name);
    bencher.bench(|| run(&sc).expect("runs"));
}

fn dopri5(name: &str) -> Scenario {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../cases/paper")
        .join(format!("case-a-{name}.toml"));
    Scenario::load(&p, &[("solver.method".into(), "dopri5".into())]).expect("case file")
}

/// EMT: 10 s of Case A (event at 8 s) at the default 100 µs step (100 000 RK4 steps).
#[divan::bench(args = ["none", "variable", "adaptive"])]
fn case_a_10s_emt(bencher: Bencher, name: &str) {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../cases/paper")
        .join(format!("case-a-{name}.toml"));
    let sc = Scenario::load(
        &p,
        &[
            ("fidelity".into(), "emt".into()),
            ("solver.t_end_s".into(), "10".into()),
        ],
    )
    .expect("case file");
    let solver = gfmswing_sim::EmtSolver {
        step_s: sc.emt_step_s(),
        t_end_s: sc.solver.t_end_s,
        record_every: sc.emt_substeps,
    };
    bencher
        .bench(|| gfmswing_sim::run_emt(&sc.system, &sc.emt, &sc.events, &solver).expect("runs"));
}
