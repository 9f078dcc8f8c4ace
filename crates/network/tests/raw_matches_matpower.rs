//! The same system in two formats gives the same power flow: IEEE 14 as MATPOWER's
//! `case14.m` and as PSS/E RAW v33 and v35 (`ieee14_v33.raw`, `ieee14_v35.raw`, written by
//! `cases/networks/make_cases.py` with its three transformers in three different unit
//! codes, one with a winding-2 ratio ≠ 1). Also the shipped DYR file's classical machines.

use std::path::{Path, PathBuf};

use gfmswing_network::{
    dyr, matpower, raw, read_file, solve, BranchKind, DeviceId, Options, WarningKind,
};

fn case(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../cases/networks")
        .join(name)
}

fn check_raw(name: &str) {
    let m = read_file(&case("case14.m"), matpower::parse).unwrap();
    let r = read_file(&case(name), raw::parse).unwrap_or_else(|e| panic!("{e}"));
    let (mn, rn) = (&m.network, &r.network);
    assert_eq!(rn.buses.len(), 14);
    assert_eq!(rn.loads.len(), 11);
    assert_eq!(rn.shunts.len(), 1);
    assert_eq!(rn.generators.len(), 5);
    let xf = |n: &gfmswing_network::Network| {
        n.branches
            .iter()
            .filter(|b| matches!(b.kind, BranchKind::Transformer { .. }))
            .count()
    };
    assert_eq!((rn.branches.len(), xf(rn)), (20, 3));
    assert_eq!(rn.buses[0].name, "BUS 1, HV");
    assert_eq!(rn.buses[7].name, "BUS 8/SYNC");
    // Every transformer is MATPOWER's branch after the unit conversions.
    for b in rn
        .branches
        .iter()
        .filter(|b| matches!(b.kind, BranchKind::Transformer { .. }))
    {
        let mb = mn
            .branches
            .iter()
            .find(|x| (x.id.from, x.id.to) == (b.id.from, b.id.to))
            .unwrap();
        assert!(
            (b.tap - mb.tap).abs() < 1e-14,
            "{}: tap {} vs {}",
            b.id,
            b.tap,
            mb.tap
        );
        assert!(
            (b.x_pu - mb.x_pu).abs() < 1e-14,
            "{}: x {} vs {}",
            b.id,
            b.x_pu,
            mb.x_pu
        );
        assert_eq!(b.r_pu, mb.r_pu);
    }
    // The area record is skipped, and said so.
    assert!(
        r.warnings.iter().any(|w| matches!(&w.kind,
        WarningKind::SkippedSection { section, lines: 1 } if section == "area interchange")),
        "{:?}",
        r.warnings
    );
    let opts = Options {
        flat_start: true,
        ..Options::default()
    };
    let sm = solve(mn, &opts).unwrap();
    let sr = solve(rn, &opts).unwrap();
    for i in 0..14 {
        assert_eq!(mn.buses[i].number, rn.buses[i].number);
        assert!(
            (sm.vm_pu[i] - sr.vm_pu[i]).abs() < 1e-12,
            "{name} bus {}",
            i + 1
        );
        assert!(
            (sm.va_rad[i] - sr.va_rad[i]).abs() < 1e-12,
            "{name} bus {}",
            i + 1
        );
    }
    for (g, h) in sm.gen_q_pu.iter().zip(&sr.gen_q_pu) {
        assert!((g - h).abs() < 1e-10);
    }
}

#[test]
fn raw_v33_gives_matpowers_power_flow() {
    check_raw("ieee14_v33.raw");
}

#[test]
fn raw_v35_gives_matpowers_power_flow() {
    check_raw("ieee14_v35.raw");
}

#[test]
fn shipped_dyr_gives_five_classical_machines() {
    let net = read_file(&case("ieee14_v33.raw"), raw::parse)
        .unwrap()
        .network;
    let d = read_file(&case("ieee14.dyr"), dyr::parse).unwrap();
    d.refuse_unsupported().unwrap();
    let m = d.classical_machines(&net).unwrap();
    assert_eq!(m.len(), 5);
    let g3 = m
        .iter()
        .find(|m| {
            m.machine
                == DeviceId {
                    bus: 3,
                    id: "1".into(),
                }
        })
        .unwrap();
    assert_eq!((g3.h_s, g3.d_pu, g3.x_d_prime_pu), (6.54, 0.0, 0.25));
    // The record spread over two lines starts on its first line.
    assert_eq!(
        d.gencls.iter().find(|g| g.machine.bus == 3).unwrap().line,
        4
    );
}
