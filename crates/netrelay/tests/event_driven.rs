//! The relays evaluated event-driven give the event logs and breaker operations of the
//! relays evaluated at every instant, closed loop (trips change the network, so any
//! difference would also change the run), on Kundur with a fault cleared by its own relays
//! and reclosed onto, on a large swing, and on a bolted fault at the relays' own bus, under
//! the three-step, concentric and continuous schemes, self- and memory-polarised.

use std::path::{Path, PathBuf};

use gfmswing_netrelay::rules::{by_rule, Rules};
use gfmswing_netrelay::{all_lines, end_power, NetRelay, NetRelays, RelayReport, Sources};
use gfmswing_netsim::{Devices, FaultAt, NetEvent, Plant, RunOptions, SgSpec};
use gfmswing_network::{dyr, powerflow, raw, read_file, BranchId, Network};
use gfmswing_relay::{Evaluation, Polarisation, RelaySettings, SchemeKind};
use num_complex::Complex64 as C;

fn case(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../cases/networks")
        .join(name)
}

fn kundur() -> (Network, Devices) {
    let net = read_file(&case("kundur_v33.raw"), raw::parse)
        .unwrap()
        .network;
    let d = read_file(&case("kundur.dyr"), dyr::parse).unwrap();
    let sg = d
        .classical_machines(&net)
        .unwrap()
        .iter()
        .map(SgSpec::from)
        .collect();
    (
        net,
        Devices {
            sg,
            ..Devices::default()
        },
    )
}

fn run(
    scheme: SchemeKind,
    polarisation: Polarisation,
    fault: NetEvent,
    trips: bool,
    mode: Evaluation,
) -> (Vec<RelayReport>, Vec<f64>, (u64, u64)) {
    let (net, devices) = kundur();
    let pf = powerflow::solve(&net, &powerflow::Options::default()).unwrap();
    let plant = Plant::new(&net, &pf, &devices, 60.0).unwrap();
    let base = RelaySettings {
        f_nominal_hz: 60.0,
        polarisation,
        ..RelaySettings::default()
    }
    .with_scheme(scheme);
    let sources = Sources::new(&net, &pf, Rules::default().source_x_pu).unwrap();
    let relays = all_lines(&net)
        .into_iter()
        .map(|at| {
            let (settings, _, _) = by_rule(
                &net,
                &at,
                end_power(&net, &pf, &at),
                sources.pair(&net, &at),
                &base,
                &Rules::default(),
            )
            .unwrap();
            NetRelay {
                at,
                settings,
                trips_breaker: trips,
                breaker_time_s: 0.05,
                reclose_s: Some(0.4),
            }
        })
        .collect();
    let mut obs = NetRelays::new(&net, relays, 0.001, false)
        .unwrap()
        .with_mode(mode);
    let r = plant
        .run_observed(&[fault], &RunOptions::new(4.0, 0.01), Some(&mut obs))
        .unwrap();
    let counts = obs.counts();
    (obs.finish(), r.trace.delta_rad, counts)
}

fn same(a: &[RelayReport], b: &[RelayReport], what: &str) {
    for (x, y) in a.iter().zip(b) {
        assert_eq!(x.outcome.events, y.outcome.events, "{what}: {}", x.id);
        assert_eq!(x.breaker_ops, y.breaker_ops, "{what}: {}", x.id);
    }
}

#[test]
fn event_driven_relays_give_every_instants_logs_closed_loop() {
    let line = BranchId {
        from: 7,
        to: 8,
        ckt: "1".into(),
    };
    let faults = [
        // A persisting fault inside a line: tripped, reclosed onto, tripped for good.
        NetEvent::Fault {
            t_s: 0.2,
            at: FaultAt::Branch { id: line, m: 0.3 },
            z_f_pu: C::default(),
            duration_s: None,
            clear: vec![],
        },
        // A long bus fault in the middle of the tie: a large swing between the areas.
        NetEvent::Fault {
            t_s: 0.2,
            at: FaultAt::Bus(8),
            z_f_pu: C::new(0.0, 0.005),
            duration_s: Some(0.35),
            clear: vec![],
        },
        // A bolted fault at bus 7, the relays' own bus there: V = 0, the memory polarises.
        NetEvent::Fault {
            t_s: 0.2,
            at: FaultAt::Bus(7),
            z_f_pu: C::default(),
            duration_s: Some(0.25),
            clear: vec![],
        },
    ];
    let mut total = (0, 0);
    for scheme in [
        SchemeKind::ThreeStep,
        SchemeKind::Concentric,
        SchemeKind::Continuous,
    ] {
        for (k, f) in faults.iter().enumerate() {
            for trips in [false, true] {
                for pol in [Polarisation::SelfPolarised, Polarisation::Memory] {
                    let what = format!("{scheme:?}, fault {k}, trips {trips}, {pol:?}");
                    let (a, da, _) = run(scheme, pol, f.clone(), trips, Evaluation::EveryInstant);
                    let (b, db, c) = run(scheme, pol, f.clone(), trips, Evaluation::EventDriven);
                    same(&a, &b, &what);
                    assert_eq!(da, db, "{what}: the runs");
                    total.0 += c.0;
                    total.1 += c.1;
                }
            }
        }
    }
    println!("evaluated {} relay steps, skipped {}", total.0, total.1);
    assert!(total.1 > total.0, "most steps are skipped: {total:?}");
}
