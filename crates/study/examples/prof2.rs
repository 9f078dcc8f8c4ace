use gfmswing_study::sweep::{run_points_in, Sweep};
use std::path::Path;
fn main() {
    let only = std::env::args().nth(1);
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../sweeps");
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    for m in ["case-a-h-dp", "case-d-zl-zg"] {
        for l in ["none", "variable", "adaptive"] {
            let f = format!("{m}-{l}.toml");
            if let Some(o) = &only {
                if !f.contains(o.as_str()) {
                    continue;
                }
            }
            let mut s = Sweep::load(&dir.join(&f)).unwrap();
            if std::env::var("ALL").is_ok() {
                s.schemes = gfmswing_relay::SchemeKind::ALL.to_vec();
            }
            let idx: Vec<usize> = match std::env::var("PT") {
                Ok(p) => vec![p.parse().unwrap()],
                _ => (0..s.len()).collect(),
            };
            let t = std::time::Instant::now();
            let r = run_points_in(&s, &idx, &pool, gfmswing_study::NO_PROGRESS);
            let n = r.len();
            if let Ok(d) = std::env::var("DUMP") {
                std::fs::write(format!("{d}/{f}.txt"), format!("{r:#?}")).unwrap();
            }
            eprintln!(
                "{f}: {n} pts {:.3} s  {:.1} us/pt",
                t.elapsed().as_secs_f64(),
                t.elapsed().as_secs_f64() * 1e6 / n as f64
            );
        }
    }
}
