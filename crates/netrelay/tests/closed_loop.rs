//! Relays that open breakers (issue 19 item 3): on Kundur's two-area system with a relay at
//! both ends of every line, set by rule, a bolted fault inside line 7-8 #1 that nothing else
//! removes is cleared by that line's own relays — zone 1 at both ends at the fault's first
//! instant, both breakers open one breaker time later — and no other relay's breaker opens.
//! The rules give the hand-computed reaches.

use std::path::{Path, PathBuf};

use gfmswing_netrelay::rules::{by_rule, Rules};
use gfmswing_netrelay::{all_lines, end_power, NetRelay, NetRelays, RelayAt, Sources};
use gfmswing_netsim::{Devices, FaultAt, NetEvent, Plant, RunOptions};
use gfmswing_network::{dyr, powerflow, raw, read_file, BranchEnd, BranchId, Network};
use gfmswing_relay::{EventKind, RelaySettings, ZoneId};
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
    let devices = Devices::classical(&d.classical_machines(&net).unwrap());
    (net, devices)
}

fn line(from: u32, to: u32, ckt: &str) -> BranchId {
    BranchId {
        from,
        to,
        ckt: ckt.into(),
    }
}

#[test]
fn a_fault_inside_a_line_is_cleared_by_its_own_relays_and_no_other_breaker_opens() {
    let (reports, t, stable) = kundur_closed_loop(None, None, 3.0);
    assert_eq!(
        reports.len(),
        2 * 8,
        "Kundur has 8 lines (its 4 transformers are left out)"
    );
    for r in &reports {
        let own = r.id == "7-8#1" || r.id == "8-7#1";
        if own {
            assert_eq!(r.outcome.zone_trips.first(), Some(&ZoneId::Z1), "{}", r.id);
            assert_eq!(r.outcome.first_trip_s, Some(0.2), "{}", r.id);
            assert_eq!(r.breaker_open_s, Some(0.25), "{}", r.id);
        } else {
            assert_eq!(
                r.breaker_open_s, None,
                "{} opened: {:?}",
                r.id, r.outcome.events
            );
            assert!(
                !r.outcome.events.iter().any(|e| e.event == EventKind::Trip),
                "{}",
                r.id
            );
        }
    }
    // After both ends opened the machines ride through: no loss of synchronism.
    assert!(stable);
    // The trace has the two openings at 0.25 s (one action, both rows).
    assert_eq!(t.iter().filter(|&&x| x == 0.25).count(), 2);
}

#[test]
fn zone_reaches_by_rule_match_the_hand_computed_values() {
    let (net, _) = kundur();
    // Relay at bus 6 on line 6-7: Z_L = 0.001 + j0.01; the lines leaving bus 7 other than
    // back to 6 are the two 7-8 lines, 0.011 + j0.11 each (|Z| = 0.1105486).
    let at = RelayAt {
        branch: line(6, 7, "1"),
        end: BranchEnd::From,
    };
    let (s, used, warnings) = by_rule(
        &net,
        &at,
        C::new(0.0, 0.0),
        None,
        &RelaySettings::default(),
        &Rules::default(),
    )
    .unwrap();
    let zl = 0.010_049_876;
    let reach = |z: ZoneId| s.zones.iter().find(|x| x.zone == z).unwrap().reach_pu;
    assert!((reach(ZoneId::Z1) - 0.8 * zl).abs() < 1e-8);
    assert!((reach(ZoneId::Z2) - 1.2 * zl).abs() < 1e-8);
    assert!((reach(ZoneId::Z3) - (zl + 1.2 * 0.110_548_6)).abs() < 1e-7);
    assert!((s.zones[0].angle_deg - 84.289_407).abs() < 1e-5);
    // MID 5 % outside Z3's circle; an unloaded line: OUT at 2 × MID.
    let r_mid = 1.05 * (reach(ZoneId::Z3) / 2.0) / 84.289_407f64.to_radians().sin();
    assert!((s.middle.right_pu - r_mid).abs() < 1e-9);
    assert!((s.outer.right_pu - 2.0 * r_mid).abs() < 1e-9);
    assert!(s.inner.right_pu < s.middle.right_pu);
    assert!(warnings.is_empty());
    assert!(used
        .iter()
        .any(|u| u.setting == "zones.Z3.reach_pu"
            && u.rule.contains("longest adjacent line at bus 7")));
    // A loaded end: |S0| = 4 pu puts the load at 0.85²/(1.5·4) = 0.1204167 pu at 30°, whose
    // R-axis intercept along the line angle (tan θ = 10) is 0.1204167·(cos 30° − sin 30°/10)
    // = 0.0982630 pu: OUT at 90 % of it, 0.0884367 pu.
    let (s, _, warnings) = by_rule(
        &net,
        &at,
        C::new(4.0, 0.0),
        None,
        &RelaySettings::default(),
        &Rules::default(),
    )
    .unwrap();
    assert!(
        (s.outer.right_pu - 0.088_436_7).abs() < 1e-7,
        "{}",
        s.outer.right_pu
    );
    assert!(warnings.is_empty());
    // |S0| = 5 pu: 90 % of 0.078611 is 0.070750 pu, inside 1.1 × MID (0.0828): the load
    // encroaches, OUT is held at 1.1 × MID and a warning says so.
    let (s, _, warnings) = by_rule(
        &net,
        &at,
        C::new(3.0, 4.0),
        None,
        &RelaySettings::default(),
        &Rules::default(),
    )
    .unwrap();
    assert!((s.outer.right_pu - 1.1 * r_mid).abs() < 1e-9);
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert!(warnings[0].contains("encroaches"));
}

/// Kundur with relays at both ends of every line (by rule, breakers 50 ms, reclosing after
/// `reclose`), a bolted fault at 30 % of line 7-8 #1 from 0.2 s for `duration` (None: until
/// isolated); returns the reports and whether every machine stayed in synchronism.
fn kundur_closed_loop(
    duration: Option<f64>,
    reclose: Option<f64>,
    t_end_s: f64,
) -> (Vec<gfmswing_netrelay::RelayReport>, Vec<f64>, bool) {
    let (net, devices) = kundur();
    let pf = powerflow::solve(&net, &powerflow::Options::default()).unwrap();
    let plant = Plant::new(&net, &pf, &devices, 60.0).unwrap();
    let base = RelaySettings {
        f_nominal_hz: 60.0,
        ..RelaySettings::default()
    };
    let sources = Sources::new(&net, &pf, Rules::default().source_x_pu).unwrap();
    let relays: Vec<NetRelay> = all_lines(&net)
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
                trips_breaker: true,
                breaker_time_s: 0.05,
                reclose_s: reclose,
            }
        })
        .collect();
    let mut obs = NetRelays::new(&net, relays, 0.001, false).unwrap();
    let fault = NetEvent::Fault {
        t_s: 0.2,
        at: FaultAt::Branch {
            id: line(7, 8, "1"),
            m: 0.3,
        },
        z_f_pu: C::default(),
        duration_s: duration,
        clear: vec![],
    };
    let run = plant
        .run_observed(&[fault], &RunOptions::new(t_end_s, 0.01), Some(&mut obs))
        .unwrap();
    let stable = run.stability.lost_at_s.iter().all(Option::is_none);
    (obs.finish(), run.trace.t, stable)
}

#[test]
fn a_reclosure_onto_a_cleared_fault_holds_and_onto_a_persisting_one_trips_for_good() {
    // The fault is gone at 0.5 s; the breakers open at 0.25 s and reclose at 0.75 s.
    let (reports, _, stable) = kundur_closed_loop(Some(0.3), Some(0.5), 2.0);
    for r in reports
        .iter()
        .filter(|r| r.id == "7-8#1" || r.id == "8-7#1")
    {
        assert_eq!(r.breaker_ops, [(0.25, "open"), (0.75, "close")], "{}", r.id);
    }
    assert!(stable);
    // A fault that stays: the reclosure at 0.75 s meets it, zone 1 trips at once and the
    // breakers open at 0.80 s for good.
    let (reports, t, _) = kundur_closed_loop(None, Some(0.5), 2.0);
    for r in reports
        .iter()
        .filter(|r| r.id == "7-8#1" || r.id == "8-7#1")
    {
        assert_eq!(
            r.breaker_ops,
            [(0.25, "open"), (0.75, "close"), (0.8, "open")],
            "{}",
            r.id
        );
        assert_eq!(r.outcome.zone_trips, [ZoneId::Z1, ZoneId::Z1], "{}", r.id);
    }
    for r in reports
        .iter()
        .filter(|r| r.id != "7-8#1" && r.id != "8-7#1")
    {
        assert!(r.breaker_ops.is_empty(), "{}: {:?}", r.id, r.breaker_ops);
    }
    assert_eq!(t.iter().filter(|&&x| x == 0.8).count(), 2);
}
