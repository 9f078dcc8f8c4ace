//! Power flows solved by hand: two-bus systems whose solutions have closed forms, each
//! with its derivation beside it (eqs. N4–N6 of docs/network.md).

use gfmswing_network::*;
use num_complex::Complex64;

fn bus(number: u32, kind: BusKind) -> Bus {
    Bus {
        number,
        name: String::new(),
        kind,
        base_kv: 100.0,
        area: 1,
        vm_pu: 1.0,
        va_rad: 0.0,
    }
}

fn line(from: u32, to: u32, r: f64, x: f64) -> Branch {
    Branch {
        id: BranchId {
            from,
            to,
            ckt: "1".into(),
        },
        kind: BranchKind::Line,
        in_service: true,
        r_pu: r,
        x_pu: x,
        b_pu: 0.0,
        tap: 1.0,
        shift_rad: 0.0,
        y_from_pu: Complex64::default(),
        y_to_pu: Complex64::default(),
    }
}

fn load(bus: u32, p: f64, q: f64) -> Load {
    Load {
        id: DeviceId {
            bus,
            id: "1".into(),
        },
        in_service: true,
        p_pu: p,
        q_pu: q,
        ip_pu: 0.0,
        iq_pu: 0.0,
        yp_pu: 0.0,
        yq_pu: 0.0,
    }
}

fn gen(bus: u32, p: f64, v: f64, q_min: f64, q_max: f64) -> Generator {
    Generator {
        id: DeviceId {
            bus,
            id: "1".into(),
        },
        in_service: true,
        p_pu: p,
        q_pu: 0.0,
        q_max_pu: q_max,
        q_min_pu: q_min,
        v_set_pu: v,
        mbase_mva: 100.0,
        zsource_mbase: None,
    }
}

/// A flat start and a mismatch tolerance of 1e-13 pu, so that the solution is within
/// 1e-12 of the closed forms.
fn tight() -> Options {
    Options {
        flat_start: true,
        tolerance_pu: 1e-13,
        ..Options::default()
    }
}

/// Slack 1 at 1∠0 through jX to bus 2.
fn two_bus(kind2: BusKind) -> Network {
    Network {
        sbase_mva: 100.0,
        buses: vec![bus(1, BusKind::Slack), bus(2, kind2)],
        generators: vec![gen(1, 0.0, 1.0, -9.0, 9.0)],
        branches: vec![line(1, 2, 0.0, 0.1)],
        ..Default::default()
    }
}

/// A load P at bus 2, Q = 0, over a lossless jX: the reactive power received is
/// (V₂ cos θ − V₂²)/X = 0, so V₂ = cos θ, and P = V₂ sin θ / X = sin 2θ / (2X), with θ the
/// angle of bus 1 over bus 2.
#[test]
fn pq_load_over_a_reactance() {
    let mut net = two_bus(BusKind::Pq);
    net.loads.push(load(2, 0.5, 0.0));
    let s = solve(&net, &tight()).unwrap();
    let theta = (2.0 * 0.1 * 0.5f64).asin() / 2.0;
    assert!((s.va_rad[1] + theta).abs() < 1e-12, "{}", s.va_rad[1]);
    assert!(
        (s.vm_pu[1] - theta.cos()).abs() < 1e-12,
        "{} vs {}",
        s.vm_pu[1],
        theta.cos()
    );
    // The slack supplies the load (no losses) and the line's reactive power.
    assert!((s.gen_p_pu[0] - 0.5).abs() < 1e-12);
    let q1 = (1.0 - theta.cos() * theta.cos()) / 0.1;
    assert!(
        (s.gen_q_pu[0] - q1).abs() < 1e-10,
        "{} vs {q1}",
        s.gen_q_pu[0]
    );
    // Branch flows: what enters at bus 1 leaves at bus 2 (no losses in P).
    assert!((s.flow_from_pu[0].re - 0.5).abs() < 1e-12);
    assert!((s.flow_to_pu[0].re + 0.5).abs() < 1e-12);
    assert!(s.flow_to_pu[0].im.abs() < 1e-12);
    assert!(s.iterations >= 2 && s.iterations <= 6, "{}", s.iterations);
}

/// A constant-current load (PSS/E IP: P = IP·V₂) with Q = 0: V₂ = cos θ as above and
/// V₂ sin θ / X = IP·V₂, so sin θ = IP·X.
#[test]
fn constant_current_load() {
    let mut net = two_bus(BusKind::Pq);
    let mut l = load(2, 0.0, 0.0);
    l.ip_pu = 1.0;
    net.loads.push(l);
    let s = solve(&net, &tight()).unwrap();
    let theta = (1.0f64 * 0.1).asin();
    assert!((s.va_rad[1] + theta).abs() < 1e-12);
    assert!((s.vm_pu[1] - theta.cos()).abs() < 1e-12);
}

/// A constant-admittance load (YP, YQ at 1 pu) is a shunt: with YP = 0 and YQ = −B (a
/// capacitor of B pu) and no other load, the current is jB·V₂ through jX, so
/// V₂ = 1/(1 − XB) in phase with bus 1.
#[test]
fn constant_admittance_load_is_a_shunt() {
    let mut net = two_bus(BusKind::Pq);
    let mut l = load(2, 0.0, 0.0);
    l.yq_pu = -0.5;
    net.loads.push(l);
    let s = solve(&net, &tight()).unwrap();
    assert!((s.vm_pu[1] - 1.0 / (1.0 - 0.1 * 0.5)).abs() < 1e-12);
    assert!(s.va_rad[1].abs() < 1e-12);
    // The same through a fixed shunt.
    let mut net2 = two_bus(BusKind::Pq);
    net2.shunts.push(Shunt {
        id: DeviceId {
            bus: 2,
            id: "1".into(),
        },
        in_service: true,
        g_pu: 0.0,
        b_pu: 0.5,
    });
    let s2 = solve(&net2, &tight()).unwrap();
    assert!((s2.vm_pu[1] - s.vm_pu[1]).abs() < 1e-14);
}

/// An unloaded transformer of ratio a·e^{jφ} at bus 1: no current flows, so
/// V₂ = V₁ / (a e^{jφ}) (eq. N2): |V₂| = 1/a, θ₂ = −φ.
#[test]
fn unloaded_transformer_divides_by_its_ratio() {
    let mut net = two_bus(BusKind::Pq);
    net.branches[0].kind = BranchKind::Transformer {
        three_winding: None,
    };
    net.branches[0].tap = 1.05;
    net.branches[0].shift_rad = 10f64.to_radians();
    let s = solve(&net, &tight()).unwrap();
    assert!((s.vm_pu[1] - 1.0 / 1.05).abs() < 1e-12);
    assert!((s.va_rad[1] + 10f64.to_radians()).abs() < 1e-12);
}

/// A PV bus with P = 0, V = 1.05 over jX: without limits θ = 0 and its generator gives
/// Q = (V₂² − V₂)/X = 0.525. With Q ≤ 0.1 it becomes PQ at Q = 0.1:
/// V₂² − V₂ = 0.1·X, V₂ = (1 + √(1 + 0.4 X))/2.
#[test]
fn pv_bus_switches_to_pq_at_its_q_limit() {
    let mut net = two_bus(BusKind::Pv);
    net.generators.push(gen(2, 0.0, 1.05, -0.1, 0.1));
    let free = solve(&net, &tight()).unwrap();
    assert!((free.vm_pu[1] - 1.05).abs() < 1e-14);
    assert!(
        (free.gen_q_pu[1] - 0.525).abs() < 1e-10,
        "{}",
        free.gen_q_pu[1]
    );
    assert!(free.switched_to_pq.is_empty());

    let s = solve(
        &net,
        &Options {
            enforce_q_limits: true,
            ..tight()
        },
    )
    .unwrap();
    assert_eq!(s.switched_to_pq, [2]);
    assert_eq!(s.kind[1], BusKind::Pq);
    assert!((s.vm_pu[1] - (1.0 + (1.0f64 + 0.4 * 0.1).sqrt()) / 2.0).abs() < 1e-12);
    assert_eq!(s.gen_q_pu[1], 0.1);
}

/// More load than the line can carry (P ≤ 1/(2X) = 5 pu at unity power factor): no
/// solution, and the error says so instead of returning one.
#[test]
fn too_much_load_does_not_converge() {
    let mut net = two_bus(BusKind::Pq);
    net.loads.push(load(2, 6.0, 0.0));
    let e = solve(&net, &Options::default()).unwrap_err();
    assert!(
        matches!(e, NetworkError::NotConverged { iterations: 30, .. }),
        "{e}"
    );
    assert_eq!(e.exit_code(), 1);
    assert!(e.to_string().contains("did not converge"), "{e}");
}

/// Bus 3 hangs on an open branch: an island without a slack is refused by name, or
/// de-energised on request; an isolated bus (type 4) is left out.
#[test]
fn islands_without_a_slack() {
    let mut net = two_bus(BusKind::Pq);
    net.loads.push(load(2, 0.5, 0.0));
    net.buses.push(bus(3, BusKind::Pq));
    net.loads.push(load(3, 0.1, 0.0));
    let e = solve(&net, &Options::default()).unwrap_err();
    assert!(
        e.to_string()
            .contains("island without a slack bus (buses 3)"),
        "{e}"
    );
    let s = solve(
        &net,
        &Options {
            islands: IslandPolicy::DeEnergise,
            ..tight()
        },
    )
    .unwrap();
    assert_eq!(
        (s.vm_pu[2], s.energised[2], s.kind[2]),
        (0.0, false, BusKind::Isolated)
    );
    let theta = (2.0 * 0.1 * 0.5f64).asin() / 2.0;
    assert!((s.vm_pu[1] - theta.cos()).abs() < 1e-12);

    net.buses[2].kind = BusKind::Isolated;
    net.branches.push(line(2, 3, 0.0, 0.1));
    let s = solve(&net, &tight()).unwrap();
    assert!(!s.energised[2]);
    assert_eq!(s.flow_from_pu[1], Complex64::default());
    assert!((s.vm_pu[1] - theta.cos()).abs() < 1e-12);
}

/// Two slack buses in one island both hold their voltage; the flow between them over jX
/// is V₁V₂ sin(θ₁ − θ₂)/X.
#[test]
fn two_slack_buses() {
    let mut net = two_bus(BusKind::Slack);
    net.buses[1].va_rad = -0.1;
    net.generators.push(gen(2, 0.0, 1.0, -9.0, 9.0));
    let s = solve(&net, &tight()).unwrap();
    assert_eq!(s.iterations, 0);
    assert!((s.flow_from_pu[0].re - 0.1f64.sin() / 0.1).abs() < 1e-12);
    assert!((s.gen_p_pu[1] + 0.1f64.sin() / 0.1).abs() < 1e-12);
}
