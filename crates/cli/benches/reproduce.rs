//! The full paper reproduction (every case, both fidelities, all 18 margin bisections, every
//! run's folder and the HTML report), wall time on all cores.
//! Run: `cargo bench -p gfmswing --bench reproduce`.

use std::path::Path;

use gfmswing::commands::{reproduce_and_write, ReproduceOutputs};
use gfmswing_study::reproduce::Options;
use gfmswing_study::{Fidelity, NO_PROGRESS};

fn main() {
    divan::main();
}

#[divan::bench(sample_count = 3, sample_size = 1)]
fn full_reproduction_both_fidelities() -> usize {
    let out = std::env::temp_dir().join(format!("gfmswing-bench-{}", std::process::id()));
    let opts = Options {
        cases_dir: Some(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/paper")),
        fidelities: Fidelity::ALL.to_vec(),
        margins: true,
        maps_dir: None,
        networks_dir: None,
    };
    let outputs = ReproduceOutputs {
        case_plots: false,
        csv: false,
        trace_interval_s: Some(gfmswing::commands::REPRODUCE_TRACE_INTERVAL_S),
    };
    let rep = reproduce_and_write(&opts, outputs, &out, NO_PROGRESS).expect("reproduction runs");
    let _ = std::fs::remove_dir_all(&out);
    rep.runs.len()
}
