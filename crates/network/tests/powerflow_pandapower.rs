//! Power flow against pandapower 3.5.6 (the oracle), on the shipped MATPOWER cases IEEE 9,
//! 14, 39 (also with reactive limits) and PEGASE 2869: pandapower reads the same `.m` file through its MATPOWER
//! converter (`tests/python/pp_powerflow.py`); |V| must agree within 1e-6 pu and angles
//! within 1e-4° at every bus. The packages are installed by the test itself (`pyoracle`).

use std::path::{Path, PathBuf};
use std::process::Command;

use gfmswing_network::{matpower, read_file, solve, Options};
use serde_json::Value;

/// Pinned: pandapower and what its converter and solver use.
const ORACLE: &[&str] = &[
    "pandapower==3.5.6",
    "matpowercaseframes==2.1.1",
    "numpy==2.4.6",
    "scipy==1.17.1",
    "pandas==2.3.3",
    "networkx==3.6.1",
];

fn case(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../cases/networks")
        .join(name)
}

fn pandapower(path: &Path, q_limits: bool) -> Value {
    let py = pyoracle::python(ORACLE).unwrap_or_else(|e| panic!("{e}"));
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python/pp_powerflow.py");
    let out = Command::new(&py)
        .arg(script)
        .arg(path)
        .args(q_limits.then_some("--q-limits"))
        .output()
        .unwrap_or_else(|e| panic!("run {}: {e}", py.display()));
    assert!(
        out.status.success(),
        "pp_powerflow.py {} failed:\n{}",
        path.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("JSON from pp_powerflow.py")
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn agree(name: &str, q_limits: bool) -> usize {
    let path = case(name);
    let read = read_file(&path, matpower::parse).unwrap_or_else(|e| panic!("{e}"));
    let net = read.network;
    let sol = solve(
        &net,
        &Options {
            flat_start: true,
            enforce_q_limits: q_limits,
            ..Options::default()
        },
    )
    .unwrap_or_else(|e| panic!("{name}: {e}"));
    let pp = pandapower(&path, q_limits);
    let buses: Vec<u64> = pp["bus"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| b.as_u64().unwrap())
        .collect();
    let (vm, va) = (floats(&pp["vm_pu"]), floats(&pp["va_deg"]));
    assert_eq!(buses.len(), net.buses.len(), "{name}: bus count");
    let idx = net.bus_index();
    let (mut dv, mut da) = (0.0f64, 0.0f64);
    for (k, &b) in buses.iter().enumerate() {
        let i = idx[&(b as u32)];
        dv = dv.max((sol.vm_pu[i] - vm[k]).abs());
        da = da.max((sol.va_rad[i].to_degrees() - va[k]).abs());
    }
    eprintln!(
        "{name}{}: {} buses, {} iterations (pandapower {}), {} switched to PQ, max |ΔV| = {dv:.2e} pu, max |Δθ| = {da:.2e}°",
        if q_limits { " with Q limits" } else { "" },
        net.buses.len(),
        sol.iterations,
        pp["iterations"],
        sol.switched_to_pq.len(),
    );
    assert!(dv <= 1e-6, "{name}: max |ΔV| = {dv:e} pu");
    assert!(da <= 1e-4, "{name}: max |Δθ| = {da:e}°");
    sol.switched_to_pq.len()
}

#[test]
fn ieee9_agrees_with_pandapower() {
    agree("case9.m", false);
}

#[test]
fn ieee14_agrees_with_pandapower() {
    agree("case14.m", false);
}

#[test]
fn ieee39_agrees_with_pandapower() {
    agree("case39.m", false);
}

#[test]
fn pegase2869_agrees_with_pandapower() {
    agree("case2869pegase.m", false);
}

/// With reactive limits: IEEE 39's generator at bus 37 (Q min = 0; the file's solved QG is
/// −1.4 MVAr) is held at its limit by both (bus 37 switched to PQ), and the solutions agree. (PEGASE 2869
/// with Q limits does not converge in pandapower 3.5.6, so it is not compared.)
#[test]
fn ieee39_with_q_limits_agrees_with_pandapower() {
    assert_eq!(
        agree("case39.m", true),
        1,
        "the case must exercise the limits"
    );
}
