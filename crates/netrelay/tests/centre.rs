//! The electrical centre (issue 19 item 8): on a two-machine system — a classical machine
//! behind X′d at bus 1, an EMF behind j0.2 at bus 4, lossless lines between — the centre of
//! a pole slip lies where the chord between the two EMFs crosses zero at δ = 180°: at the
//! fraction |E1|/(|E1| + |E4|) of the total reactance from E1. The line found from the bus
//! voltage angles of the run is the line that holds that point, for two placements.

use gfmswing_netrelay::electrical_centre;
use gfmswing_netsim::{Devices, FaultAt, InfiniteSpec, NetEvent, Plant, RunOptions, SgSpec};
use gfmswing_network::{matpower, powerflow, BranchId, DeviceId};
use num_complex::Complex64 as C;

/// Lines 1-2, 2-3, 3-4 of reactances `x`; returns the centre found and the one predicted.
fn centre(x: [f64; 3]) -> (Vec<BranchId>, BranchId) {
    let text = format!(
        "function mpc = two
mpc.baseMVA = 100;
mpc.bus = [
1 2 0 0 0 0 1 1.0 0 230 1 1.1 0.9;
2 1 0 0 0 0 1 1.0 0 230 1 1.1 0.9;
3 1 0 0 0 0 1 1.0 0 230 1 1.1 0.9;
4 3 0 0 0 0 1 1.0 0 230 1 1.1 0.9;
];
mpc.gen = [
1 90 0 999 -999 1.0 100 1 200 0;
4 0 0 999 -999 1.0 100 1 200 0;
];
mpc.branch = [
1 2 0 {} 0 0 0 0 0 0 1 -360 360;
2 3 0 {} 0 0 0 0 0 0 1 -360 360;
3 4 0 {} 0 0 0 0 0 0 1 -360 360;
];
",
        x[0], x[1], x[2]
    );
    let net = matpower::parse(&text, "two.m").unwrap().network;
    let pf = powerflow::solve(&net, &powerflow::Options::default()).unwrap();
    let id = |bus| DeviceId {
        bus,
        id: "1".into(),
    };
    let (xd, xg) = (0.2, 0.2);
    let devices = Devices {
        sg: vec![SgSpec {
            id: id(1),
            mbase_mva: 100.0,
            h_s: 3.0,
            d_pu: 0.0,
            r_a_pu: 0.0,
            x_d_prime_pu: xd,
        }],
        infinite: vec![InfiniteSpec {
            id: id(4),
            z_pu: C::new(0.0, xg),
            emf: None,
        }],
        ..Devices::default()
    };
    // The EMFs from the power flow: E = V + jX·I, I = conj(S/V).
    let idx = net.bus_index();
    let emf = |bus: u32, gi: usize, xs: f64| {
        let v = pf.voltage(idx[&bus]);
        let i = (C::new(pf.gen_p_pu[gi], pf.gen_q_pu[gi]) / v).conj();
        (v + C::new(0.0, xs) * i).norm()
    };
    let (a, b) = (emf(1, 0, xd), emf(4, 1, xg));
    let total = xd + x.iter().sum::<f64>() + xg;
    let at = a / (a + b) * total;
    // Which line holds the point `at` (measured from E1: X′d, then the lines).
    let mut edge = xd;
    let mut predicted = None;
    for (k, xk) in x.iter().enumerate() {
        if at > edge && at < edge + xk {
            predicted = Some(BranchId {
                from: k as u32 + 1,
                to: k as u32 + 2,
                ckt: "1".into(),
            });
        }
        edge += xk;
    }
    let plant = Plant::new(&net, &pf, &devices, 60.0).unwrap();
    // A bolted fault at bus 2 long enough for the machine to slip.
    let run = plant
        .run(
            &[NetEvent::Fault {
                t_s: 0.1,
                at: FaultAt::Bus(2),
                z_f_pu: C::default(),
                duration_s: Some(0.5),
                clear: vec![],
            }],
            &RunOptions::new(3.0, 0.002),
        )
        .unwrap();
    assert!(
        run.stability.lost_at_s[0].is_some(),
        "the machine slips: {:?}",
        run.stability
    );
    (
        electrical_centre(
            &net,
            &run.trace.buses,
            &run.trace.t,
            &run.trace.v,
            &|_, _| true,
        ),
        predicted.expect("the point is inside a line"),
    )
}

#[test]
fn the_centre_is_the_line_holding_the_zero_of_the_chord_between_the_emfs() {
    let (found, predicted) = centre([0.1, 0.3, 0.1]);
    assert_eq!(predicted.from, 2, "the middle line by the closed form");
    assert_eq!(found, [predicted]);
    let (found, predicted) = centre([0.1, 0.05, 0.35]);
    assert_eq!(predicted.from, 3, "the last line by the closed form");
    assert_eq!(found, [predicted]);
}

/// A line open at either end is no centre: two buses whose angle difference drifts through
/// 180° while the line between them is open (islands separating) give no centre; the same
/// drift with the line closed gives it; a reclosure restarts the angle's unwrapping from the
/// difference then (in (−180°, 180°]).
#[test]
fn an_open_line_is_not_a_centre_and_a_reclosure_restarts_the_angle() {
    let text = "function mpc = two
mpc.baseMVA = 100;
mpc.bus = [
1 3 0 0 0 0 1 1.0 0 230 1 1.1 0.9;
2 1 0 0 0 0 1 1.0 0 230 1 1.1 0.9;
];
mpc.gen = [
1 0 0 999 -999 1.0 100 1 200 0;
];
mpc.branch = [
1 2 0 0.1 0 0 0 0 0 0 1 -360 360;
];
";
    let net = matpower::parse(text, "two.m").unwrap().network;
    // Bus 2's angle falls 10° per row from 0 to −350° (rows at t = k): it passes −180° at row 18.
    let t: Vec<f64> = (0..36).map(f64::from).collect();
    let v: Vec<C> = t
        .iter()
        .flat_map(|&k| {
            [
                C::new(1.0, 0.0),
                C::from_polar(1.0, (-10.0 * k).to_radians()),
            ]
        })
        .collect();
    let line = BranchId {
        from: 1,
        to: 2,
        ckt: "1".into(),
    };
    let centre =
        |closed: &dyn Fn(&BranchId, f64) -> bool| electrical_centre(&net, &[1, 2], &t, &v, closed);
    assert_eq!(centre(&|_, _| true), std::slice::from_ref(&line));
    assert!(centre(&|_, _| false).is_empty());
    // Open over rows 10–20 (the crossing at 18 unseen), reclosed at 21 at −210° = +150°:
    // it falls 140° to +10°, never reaching ±180°.
    assert!(centre(&|_, tk| !(10.0..=20.0).contains(&tk)).is_empty());
    // Open over rows 2–4, reclosed at 5 at −50°: it reaches −180° at row 18.
    assert_eq!(centre(&|_, tk| !(2.0..=4.0).contains(&tk)), [line]);
}
