//! Closed-form trajectory evaluation throughput: δ-points per second for each strategy.
//! Run: `cargo bench -p gfmswing-theory`.

use divan::counter::ItemsCount;
use divan::Bencher;
use gfmswing_model::{LimiterSettings, LineReading, Network};
use gfmswing_theory::{Strategy, Trajectory};

fn main() {
    divan::main();
}

const N: usize = 100_000;

fn trajectory(s: Strategy) -> Trajectory {
    let n = Network::table_one(LineReading::ZoneConsistent);
    Trajectory::new(n, 1.0, s, &LimiterSettings::table_one(), 0.0)
}

#[divan::bench(args = ["none", "variable", "adaptive", "sg"])]
fn z_app_full_cycle(bencher: Bencher, name: &str) {
    let s = Strategy::parse(name).expect("known strategy");
    let t = trajectory(s);
    let deltas: Vec<f64> = (1..=N)
        .map(|k| k as f64 * std::f64::consts::TAU / (N + 1) as f64)
        .collect();
    bencher.counter(ItemsCount::new(N)).bench(|| {
        let mut acc = 0.0;
        for &d in &deltas {
            let p = t.point(divan::black_box(d));
            acc += p.z_app.re + p.z_app.im;
        }
        acc
    });
}
