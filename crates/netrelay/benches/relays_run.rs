//! Network runs with relays at every line end, one core:
//! `cargo bench -j 1 -p gfmswing-netrelay --bench relays_run`. IEEE 39 (MATPOWER case39,
//! every generator a classical machine: H = 5 s, X′d = 0.3 pu on max(PMAX, 100 MVA)), a
//! relay at both ends of its 34 lines set by rule (ΔT_PSB included, memory-polarised, as a
//! network scenario sets them), 20 s with a bolted fault at the first load bus cleared after
//! 0.1 s, relays every 1 ms, trace rows every 10 ms; and the same run with an observer on
//! the relays' clock that looks at nothing (the engine's cost of the instants). Reading the
//! file, the power flow, the settings and the initialisation are not timed.

use std::path::Path;

use gfmswing_netrelay::rules::{by_rule, Rules};
use gfmswing_netrelay::{all_lines, end_power, NetRelay, NetRelays, Sources};
use gfmswing_netsim::{Devices, FaultAt, NetEvent, Plant, RunOptions, SgSpec};
use gfmswing_network::{matpower, powerflow, read_file, Network};
use gfmswing_relay::{Polarisation, RelaySettings};
use num_complex::Complex64;

fn main() {
    divan::main();
}

struct Case {
    net: Network,
    plant: Plant,
    relays: Vec<NetRelay>,
    events: Vec<NetEvent>,
}

fn ieee39(trips: bool) -> Case {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/networks/case39.m");
    let net = read_file(&path, matpower::parse).unwrap().network;
    let pf = powerflow::solve(&net, &powerflow::Options::default()).unwrap();
    let mut d = Devices::default();
    for (gi, g) in net.generators.iter().enumerate() {
        if !g.in_service {
            continue;
        }
        let s = Complex64::new(pf.gen_p_pu[gi], pf.gen_q_pu[gi]).norm() * net.sbase_mva;
        d.sg.push(SgSpec {
            id: g.id.clone(),
            mbase_mva: g.mbase_mva.max(s).max(100.0),
            h_s: 5.0,
            d_pu: 0.0,
            r_a_pu: 0.0,
            x_d_prime_pu: 0.3,
        });
    }
    let plant = Plant::new(&net, &pf, &d, 60.0).unwrap();
    // As a network scenario sets them: memory-polarised, ΔT_PSB by rule.
    let base = RelaySettings {
        f_nominal_hz: 60.0,
        polarisation: Polarisation::Memory,
        ..RelaySettings::default()
    };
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
                reclose_s: None,
            }
        })
        .collect();
    let bus = net.loads.iter().find(|l| l.p_pu > 0.0).unwrap().id.bus;
    let events = vec![NetEvent::Fault {
        t_s: 1.0,
        at: FaultAt::Bus(bus),
        z_f_pu: Complex64::default(),
        duration_s: Some(0.1),
        clear: vec![],
    }];
    Case {
        net,
        plant,
        relays,
        events,
    }
}

fn opts() -> RunOptions {
    RunOptions::new(20.0, 0.01)
}

#[divan::bench(args = [false, true])]
fn ieee39_relays_at_every_line_end(bencher: divan::Bencher, trips_breaker: bool) {
    let c = ieee39(trips_breaker);
    bencher.bench(|| {
        let mut obs = NetRelays::new(&c.net, c.relays.clone(), 0.001, false).unwrap();
        let run = c
            .plant
            .run_observed(&c.events, &opts(), Some(&mut obs))
            .unwrap();
        (run, obs.finish())
    });
}

/// An observer on the relays' clock that looks at nothing: what the engine spends on the
/// instants themselves (the state at the instant, the network solution at the ports; node
/// voltages are computed only when an observer asks for them).
struct Null;

impl gfmswing_netsim::Observer for Null {
    fn interval_s(&self) -> f64 {
        0.001
    }
    fn observe(&mut self, _: &gfmswing_netsim::Snapshot<'_>) -> Vec<NetEvent> {
        Vec::new()
    }
}

#[divan::bench]
fn ieee39_observer_that_looks_at_nothing(bencher: divan::Bencher) {
    let c = ieee39(false);
    bencher.bench(|| {
        let mut obs = Null;
        c.plant
            .run_observed(&c.events, &opts(), Some(&mut obs))
            .unwrap()
    });
}

#[divan::bench]
fn ieee39_without_relays(bencher: divan::Bencher) {
    let c = ieee39(false);
    bencher.bench(|| c.plant.run(&c.events, &opts()).unwrap());
}
