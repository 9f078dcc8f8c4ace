//! Power flow (Newton–Raphson, sparse LU) on the shipped IEEE 39 and PEGASE 2869 cases, one
//! core: `cargo bench -j 1 -p gfmswing-network --bench powerflow`. Reading the file is not
//! timed.

use std::path::Path;

use gfmswing_network::{matpower, read_file, solve, Network, Options};

fn main() {
    divan::main();
}

fn load(name: &str) -> Network {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../cases/networks")
        .join(name);
    read_file(&path, matpower::parse).unwrap().network
}

#[divan::bench(args = ["case39.m", "case2869pegase.m"])]
fn newton_raphson_flat_start(bencher: divan::Bencher, case: &str) {
    let net = load(case);
    let opts = Options {
        flat_start: true,
        ..Options::default()
    };
    bencher.bench(|| solve(divan::black_box(&net), &opts).unwrap());
}
