//! Observers (docs/network.md N25): a device on its own clock sees the bus voltages and the
//! branch-end currents — Kirchhoff's current law holds at a bus with nothing else on it, also
//! with a fault inside one of its lines; at an event instant it sees the network after the
//! event; a breaker it opens changes the network exactly at the breaker time.

use std::path::{Path, PathBuf};

use gfmswing_netsim::{Devices, Ends, FaultAt, NetEvent, Observer, Plant, RunOptions, Snapshot};
use gfmswing_network::{dyr, powerflow, raw, read_file, BranchId, Network};
use num_complex::Complex64 as C;

fn case(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../cases/networks")
        .join(name)
}

fn kundur() -> (Network, Plant) {
    let net = read_file(&case("kundur_v33.raw"), raw::parse)
        .unwrap()
        .network;
    let d = read_file(&case("kundur.dyr"), dyr::parse).unwrap();
    let devices = Devices::classical(&d.classical_machines(&net).unwrap());
    let pf = powerflow::solve(&net, &powerflow::Options::default()).unwrap();
    let plant = Plant::new(&net, &pf, &devices, 60.0).unwrap();
    (net, plant)
}

fn opts(t_end_s: f64) -> RunOptions {
    RunOptions::new(t_end_s, 0.01)
}

fn line(from: u32, to: u32, ckt: &str) -> BranchId {
    BranchId {
        from,
        to,
        ckt: ckt.into(),
    }
}

/// One instant as seen: time, bus voltages, branch-end currents, closed ends.
type Seen = (f64, Vec<C>, Vec<[C; 2]>, Vec<[bool; 2]>);

/// Records every instant; opens `trip` (both ends) `delay` after bus `watch` first drops
/// below 0.5 pu.
struct Recorder {
    dt: f64,
    seen: Vec<Seen>,
    watch: Option<(usize, BranchId, f64)>,
    tripped: Option<f64>,
}

impl Observer for Recorder {
    fn interval_s(&self) -> f64 {
        self.dt
    }
    fn observe(&mut self, s: &Snapshot<'_>) -> Vec<NetEvent> {
        let i: Vec<[C; 2]> = (0..s.closed.len())
            .map(|k| [s.i_branch(k, 0), s.i_branch(k, 1)])
            .collect();
        self.seen.push((s.t_s, s.v_buses(), i, s.closed.to_vec()));
        match &self.watch {
            Some((b, id, delay)) if self.tripped.is_none() && s.v_bus(*b).norm() < 0.5 => {
                self.tripped = Some(s.t_s);
                vec![NetEvent::Branch {
                    t_s: s.t_s + delay,
                    id: id.clone(),
                    ends: Ends::Both,
                    close: false,
                }]
            }
            _ => vec![],
        }
    }
}

fn recorder(dt: f64) -> Recorder {
    Recorder {
        dt,
        seen: vec![],
        watch: None,
        tripped: None,
    }
}

#[test]
fn branch_currents_obey_kcl_at_a_bare_bus_also_with_a_fault_inside_a_line() {
    let (net, plant) = kundur();
    let fault = NetEvent::Fault {
        t_s: 0.1,
        at: FaultAt::Branch {
            id: line(7, 8, "1"),
            m: 0.3,
        },
        z_f_pu: C::default(),
        duration_s: Some(0.1),
        clear: vec![],
    };
    let mut rec = recorder(0.001);
    plant
        .run_observed(&[fault], &opts(0.5), Some(&mut rec))
        .unwrap();
    // One instant a millisecond, 0 to 0.5 s inclusive.
    assert_eq!(rec.seen.len(), 501);
    for (k, s) in rec.seen.iter().enumerate() {
        assert!((s.0 - k as f64 * 0.001).abs() < 1e-12);
    }
    let idx = net.bus_index();
    let b8 = idx[&8];
    let (mut worst, mut faulted) = (0.0_f64, 0usize);
    for (t, v, i, _) in &rec.seen {
        // Bus 8 has no load, shunt or machine: the currents into its branches sum to zero.
        let mut sum = C::default();
        let mut scale = 0.0_f64;
        for (k, br) in net.branches.iter().enumerate() {
            for (end, bus) in [br.id.from, br.id.to].into_iter().enumerate() {
                if idx[&bus] == b8 {
                    sum += i[k][end];
                    scale = scale.max(i[k][end].norm());
                }
            }
        }
        worst = worst.max(sum.norm() / scale);
        assert!(sum.norm() < 1e-9 * scale, "t = {t}: Σ I = {sum}");
        // During the fault the two ends of the faulted line feed it from both sides.
        let k = net
            .branches
            .iter()
            .position(|b| b.id == line(7, 8, "1"))
            .unwrap();
        if *t >= 0.1 && *t < 0.2 {
            faulted += 1;
            let (a, b) = (i[k][0], i[k][1]);
            assert!(a.norm() > 5.0 && b.norm() > 2.0, "t = {t}: {a} {b}");
            // Both ends' currents flow into the line (towards the fault): the power at
            // each end flows into it.
            assert!((v[idx[&7]] * a.conj()).re > 0.0 && (v[b8] * b.conj()).re > 0.0);
        }
    }
    assert_eq!(
        faulted, 100,
        "the instant at 0.1 s sees the fault (after the event)"
    );
    println!("worst |Σ I|/max |I| at bus 8: {worst:.2e}");
}

#[test]
fn a_breaker_the_observer_opens_changes_the_network_exactly_at_the_breaker_time() {
    let (net, plant) = kundur();
    let fault = NetEvent::Fault {
        t_s: 0.2,
        at: FaultAt::Bus(8),
        z_f_pu: C::new(0.0, 0.01),
        duration_s: Some(0.3),
        clear: vec![],
    };
    let k = net
        .branches
        .iter()
        .position(|b| b.id == line(8, 9, "1"))
        .unwrap();
    let mut rec = recorder(0.001);
    rec.watch = Some((net.bus_index()[&8], line(8, 9, "1"), 0.05));
    let run = plant
        .run_observed(&[fault], &opts(1.0), Some(&mut rec))
        .unwrap();
    // The fault starts at 0.2 s: the instant at 0.2 s sees bus 8 below 0.5 pu.
    assert_eq!(rec.tripped, Some(0.2));
    for (t, _, i, closed) in &rec.seen {
        if *t < 0.25 - 1e-9 {
            assert_eq!(closed[k], [true, true], "t = {t}");
            assert!(i[k][0].norm() > 0.1, "t = {t}");
        } else {
            assert_eq!(closed[k], [false, false], "t = {t}");
            assert_eq!(i[k], [C::default(); 2], "t = {t}");
        }
    }
    // The trace has both rows of the opening at 0.25 s.
    let at: Vec<usize> = (0..run.trace.t.len())
        .filter(|&r| (run.trace.t[r] - 0.25).abs() < 1e-12)
        .collect();
    assert_eq!(at.len(), 2, "{:?}", &run.trace.t[20..30]);
    // The same run with the opening given as an event: the same trace.
    let fault = NetEvent::Fault {
        t_s: 0.2,
        at: FaultAt::Bus(8),
        z_f_pu: C::new(0.0, 0.01),
        duration_s: Some(0.3),
        clear: vec![],
    };
    let open = NetEvent::Branch {
        t_s: 0.25,
        id: line(8, 9, "1"),
        ends: Ends::Both,
        close: false,
    };
    let given = plant.run(&[fault, open], &opts(1.0)).unwrap();
    assert_eq!(given.trace.t, run.trace.t);
    let gap = given
        .trace
        .delta_rad
        .iter()
        .zip(&run.trace.delta_rad)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(gap < 1e-9, "{gap:e}");
}

#[test]
fn without_an_observer_the_run_is_unchanged() {
    let (_, plant) = kundur();
    let fault = NetEvent::Fault {
        t_s: 0.2,
        at: FaultAt::Bus(7),
        z_f_pu: C::default(),
        duration_s: Some(0.1),
        clear: vec![],
    };
    let a = plant.run(std::slice::from_ref(&fault), &opts(2.0)).unwrap();
    let mut rec = recorder(0.004);
    let b = plant
        .run_observed(&[fault], &opts(2.0), Some(&mut rec))
        .unwrap();
    assert_eq!(a.trace.t, b.trace.t);
    assert_eq!(a.trace.delta_rad, b.trace.delta_rad);
    assert_eq!(rec.seen.len(), 501);
}
