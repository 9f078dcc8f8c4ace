use gfmswing_relay::{ClockedRelay, Evaluation};
use gfmswing_sim::{run_phasor_adaptive, EarlyExit};
use gfmswing_study::scenario::Scenario;
use std::path::Path;
fn main() {
    let names: Vec<String> = std::env::args().skip(1).collect();
    for name in names {
        let p = Path::new("cases/paper").join(format!("case-a-{name}.toml"));
        let sc = Scenario::load(&p, &[]).unwrap();
        let tol = gfmswing_study::run::tolerances(&sc);
        let mut best = f64::INFINITY; let mut best_e = f64::INFINITY;
        let mut info = String::new();
        for _ in 0..100 {
            let mut r = ClockedRelay::new(&sc.relay, 0.001, Evaluation::EventDriven);
            let t0 = std::time::Instant::now();
            let out = run_phasor_adaptive(&sc.system, &sc.events, &sc.solver, &tol, None, &sc.settle, EarlyExit::default(), &mut |v| { r.advance(v.t1, v.is_last, &mut |t| v.phasors(t)); true }).unwrap();
            best = best.min(t0.elapsed().as_secs_f64());
            let t1 = std::time::Instant::now();
            let _ = run_phasor_adaptive(&sc.system, &sc.events, &sc.solver, &tol, None, &sc.settle, EarlyExit::default(), &mut |_| true).unwrap();
            best_e = best_e.min(t1.elapsed().as_secs_f64());
            info = format!("{:?} {:?}", out.stats, r.stats());
        }
        println!("{name}: best {:.1} µs engine-only {:.1} µs {info}", best*1e6, best_e*1e6);
    }
}
