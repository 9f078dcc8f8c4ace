//! The full paper reproduction (every case, both fidelities, all 18 margin bisections, the
//! HTML report), wall time on all cores. Run: `cargo bench -p gfmswing-study --bench reproduce`.

use std::path::Path;

use gfmswing_study::report::render;
use gfmswing_study::reproduce::{reproduce, Options};

fn main() {
    divan::main();
}

#[divan::bench(sample_count = 3, sample_size = 1)]
fn full_reproduction_both_fidelities() -> usize {
    let out = std::env::temp_dir().join(format!("gfmswing-bench-{}", std::process::id()));
    let fids = vec!["phasor".to_string(), "emt".to_string()];
    let opts = Options {
        cases_dir: Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/paper"),
        out: out.clone(),
        fidelities: fids.clone(),
        margins: true,
        case_plots: false,
        maps_dir: None,
        progress: false,
    };
    let rep = reproduce(&opts).expect("reproduction runs");
    let html = render(&rep, &fids).expect("report renders");
    let _ = std::fs::remove_dir_all(&out);
    html.len()
}
