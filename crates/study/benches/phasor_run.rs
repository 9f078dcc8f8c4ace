//! Engine speed on the paper's Case A (20 s, 1 ms step, event at 8 s), per strategy:
//! the simulation alone, and simulation plus the relay's phasor path.
//! Run: `cargo bench -p gfmswing-study --bench phasor_run`.

use std::path::Path;

use divan::Bencher;
use gfmswing_relay::run_phasors;
use gfmswing_sim::run_phasor;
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
        run_phasors(&sc.relay, &tr.t, &tr.v_b, &tr.i)
    });
}

/// The adaptive engine (`solver.method = "dopri5"`, rtol 1e-8, atol 1e-10, steps ≤ 16 ms)
/// on the same runs: the trace keeps the 1-ms rows, read off the dense output.
#[divan::bench(args = ["none", "variable", "adaptive"])]
fn case_a_20s_simulation_dopri5(bencher: Bencher, name: &str) {
    let sc = case(name);
    let tol = gfmswing_sim::adaptive::Tolerances {
        rtol: 1e-8,
        atol: 1e-10,
        h_max: 16.0 * sc.solver.step_s,
    };
    bencher.bench(|| {
        gfmswing_sim::run_phasor_adaptive(&sc.system, &sc.events, &sc.solver, &tol).expect("runs")
    });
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
