use gfmswing_sim::EarlyExit;
use gfmswing_study::run::{run_with, Detail};
use gfmswing_study::scenario::Scenario;
use std::path::Path;
fn main() {
    let name = std::env::args().nth(1).unwrap_or("none".into());
    let n: usize = std::env::args()
        .nth(2)
        .map(|s| s.parse().unwrap())
        .unwrap_or(200);
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../cases/paper")
        .join(format!("case-a-{name}.toml"));
    let sc = Scenario::load(&p, &[("solver.method".into(), "dopri5".into())]).unwrap();
    let t = std::time::Instant::now();
    for _ in 0..n {
        std::hint::black_box(run_with(&sc, Detail::Lean(EarlyExit::default())).unwrap());
    }
    eprintln!("{:.1} us/run", t.elapsed().as_secs_f64() * 1e6 / n as f64);
}
