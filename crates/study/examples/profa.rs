use gfmswing_sim::EarlyExit;
use gfmswing_study::run::{run_with, Detail};
use gfmswing_study::scenario::Scenario;
use std::path::Path;
fn main() {
    let name = std::env::args().nth(1).unwrap_or("none".into());
    let n: usize = std::env::args()
        .nth(2)
        .map(|s| s.parse().unwrap())
        .unwrap_or(1);
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../cases/paper")
        .join(format!("case-a-{name}.toml"));
    let fid = std::env::var("FID").unwrap_or("phasor".into());
    let sc = Scenario::load(
        &p,
        &[
            ("solver.method".into(), "dopri5".into()),
            ("fidelity".into(), fid),
        ],
    )
    .unwrap();
    if n == 0 {
        use gfmswing_sim::phasor::{run_phasor_adaptive, AdaptiveOptions};
        let opts = AdaptiveOptions {
            tol: gfmswing_study::run::tolerances(&sc),
            rows_s: None,
            settle: sc.settle,
            exit: EarlyExit::default(),
            max_steps: gfmswing_sim::adaptive::MAX_STEPS,
        };
        let out =
            run_phasor_adaptive(&sc.system, &sc.events, &sc.solver, &opts, &mut |_| true).unwrap();
        println!("{:?}", out.stats);
        return;
    }
    for _ in 0..n {
        std::hint::black_box(run_with(&sc, Detail::Lean(EarlyExit::default())).unwrap());
    }
}
#[allow(dead_code)]
fn stats() {}
#[allow(dead_code)]
fn emt() {}
