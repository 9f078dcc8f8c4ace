//! ΔT_PSB by rule (docs/network-relays.md §2, eqs. P1–P2): on a constructed two-bus case
//! whose two-source equivalent is known by hand, the timer is the OUT→MID crossing time of
//! the fastest swing to be detected times the safety factor, floored at one cycle; a slower
//! slip gives a proportionally longer timer; Kundur's relays get the rule's record.

use std::path::Path;

use gfmswing_netrelay::rules::{by_rule, psb_crossing_timer, swing_angle_at, Rules, PSB_TIMER};
use gfmswing_netrelay::{all_lines, end_power, RelayAt, Sources};
use gfmswing_network::{matpower, powerflow, raw, read_file, BranchEnd, BranchId, Network};
use gfmswing_relay::RelaySettings;
use num_complex::Complex64 as C;

/// Two buses, each with a generator of 100 MVA (no source impedance in a MATPOWER file:
/// `Rules::source_x_pu` = 0.3 pu on it), joined by two lines of j0.1 and j0.2 pu, no load and
/// no transfer: the relay on the j0.1 line sees Z_S = Z_R = j0.3 (the j0.2 line is the
/// parallel path the equivalent leaves out), Z_T = j0.7.
const TWO_BUS: &str = "function mpc = two_bus
mpc.version = '2';
mpc.baseMVA = 100;
mpc.bus = [
	1	3	0	0	0	0	1	1	0	345	1	1.1	0.9;
	2	2	0	0	0	0	1	1	0	345	1	1.1	0.9;
];
mpc.gen = [
	1	0	0	300	-300	1	100	1	250	0	0	0	0	0	0	0	0	0	0	0	0;
	2	0	0	300	-300	1	100	1	250	0	0	0	0	0	0	0	0	0	0	0	0;
];
mpc.branch = [
	1	2	0	0.1	0	250	250	250	0	0	1	-360	360;
	1	2	0	0.2	0	250	250	250	0	0	1	-360	360;
];
";

fn two_bus() -> Network {
    matpower::parse(TWO_BUS, "two_bus.m").unwrap().network
}

fn relay_on_short_line(net: &Network) -> RelayAt {
    let b = net
        .branches
        .iter()
        .find(|b| (b.x_pu - 0.1).abs() < 1e-12)
        .unwrap();
    RelayAt {
        branch: b.id.clone(),
        end: BranchEnd::From,
    }
}

fn base() -> RelaySettings {
    RelaySettings {
        f_nominal_hz: 60.0,
        ..RelaySettings::default()
    }
}

#[test]
fn the_two_source_equivalent_of_the_constructed_case_is_j0_3_at_both_ends() {
    let net = two_bus();
    let pf = powerflow::solve(&net, &powerflow::Options::default()).unwrap();
    let src = Sources::new(&net, &pf, 0.3).unwrap();
    let (zs, zr) = src.pair(&net, &relay_on_short_line(&net)).unwrap();
    assert!((zs - C::new(0.0, 0.3)).norm() < 1e-9, "{zs}");
    assert!((zr - C::new(0.0, 0.3)).norm() < 1e-9, "{zr}");
    // A generator with a source impedance of its own (RAW ZSORCE) uses it: j0.5 on a 50-MVA
    // base is j1.0 on the system's 100 MVA.
    let mut net2 = net.clone();
    net2.generators[1].zsource_mbase = Some(C::new(0.0, 0.5));
    net2.generators[1].mbase_mva = 50.0;
    let src = Sources::new(&net2, &pf, 0.3).unwrap();
    let (_, zr) = src.pair(&net2, &relay_on_short_line(&net2)).unwrap();
    assert!((zr - C::new(0.0, 1.0)).norm() < 1e-9, "{zr}");
}

#[test]
fn swing_angles_at_the_blinders_match_the_hand_values() {
    // Eq. P1 with |Z_T| = 0.7: d = 0.105 → 180° − 2·atan(0.3) = 146.6015°,
    // d = 0.21 → 180° − 2·atan(0.6) = 118.0725°; at the centre, 180°.
    assert!((swing_angle_at(0.105, 0.7).to_degrees() - 146.601_512).abs() < 1e-5);
    assert!((swing_angle_at(0.21, 0.7).to_degrees() - 118.072_487).abs() < 1e-5);
    assert!((swing_angle_at(0.0, 0.7).to_degrees() - 180.0).abs() < 1e-12);
    // Eq. P2: 0.8 × 28.529025°/(360° × 2 Hz) = 31.699 ms.
    let t = psb_crossing_timer(0.21, 0.105, 0.7, 2.0, 0.8);
    assert!((t - 0.031_698_92).abs() < 1e-8, "{t}");
}

#[test]
fn delta_t_psb_by_rule_on_the_constructed_case_and_its_floor() {
    let net = two_bus();
    let pf = powerflow::solve(&net, &powerflow::Options::default()).unwrap();
    let at = relay_on_short_line(&net);
    let pair = Sources::new(&net, &pf, 0.3).unwrap().pair(&net, &at);
    let timer = |slip_hz: f64| {
        let rules = Rules {
            slip_max_hz: slip_hz,
            ..Rules::default()
        };
        let (s, used, w) =
            by_rule(&net, &at, end_power(&net, &pf, &at), pair, &base(), &rules).unwrap();
        // Z3 = 2 × 0.1 (no other line at bus 2), θ = 90°: MID at 1.05 × 0.1 = 0.105 pu and,
        // unloaded, OUT at 2 × MID = 0.21 pu.
        assert!((s.middle.right_pu - 0.105).abs() < 1e-12);
        assert!((s.outer.right_pu - 0.21).abs() < 1e-12);
        let rec = used.iter().find(|u| u.setting == PSB_TIMER).unwrap();
        assert!((rec.value * 60.0 - s.psb_delta_t_cycles).abs() < 1e-12);
        assert!(rec.rule.contains("δ_MID − δ_OUT"), "{}", rec.rule);
        (s.psb_delta_t_s(), w)
    };
    // 2 Hz and 1 Hz: 31.699 ms and 63.398 ms, above the floor (1 cycle = 16.667 ms).
    let (t2, w2) = timer(2.0);
    assert!((t2 - 0.031_698_92).abs() < 1e-8, "{t2}");
    assert!(w2.is_empty(), "{w2:?}");
    let (t1, _) = timer(1.0);
    assert!((t1 - 0.063_397_83).abs() < 1e-8, "{t1}");
    // The default 4 Hz crosses in 0.8 × 19.81 ms = 15.85 ms < 1 cycle: the floor, and a
    // warning with the fastest slip the floor still detects (4 × 15.849/16.667 = 3.80 Hz).
    let (t4, w4) = timer(4.0);
    assert!((t4 - 1.0 / 60.0).abs() < 1e-12, "{t4}");
    assert_eq!(w4.len(), 1, "{w4:?}");
    assert!(w4[0].contains("3.80 Hz"), "{}", w4[0]);
}

#[test]
fn a_slower_slip_gives_a_longer_timer_on_kundur() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/networks");
    let net = read_file(&dir.join("kundur_v33.raw"), raw::parse)
        .unwrap()
        .network;
    let pf = powerflow::solve(&net, &powerflow::Options::default()).unwrap();
    let src = Sources::new(&net, &pf, 0.3).unwrap();
    let at = RelayAt {
        branch: BranchId {
            from: 7,
            to: 8,
            ckt: "1".into(),
        },
        end: BranchEnd::From,
    };
    assert!(all_lines(&net).contains(&at));
    let pair = src.pair(&net, &at).unwrap();
    let timer = |slip_hz: f64| {
        let rules = Rules {
            slip_max_hz: slip_hz,
            ..Rules::default()
        };
        by_rule(
            &net,
            &at,
            end_power(&net, &pf, &at),
            Some(pair),
            &base(),
            &rules,
        )
        .unwrap()
        .0
        .psb_delta_t_s()
    };
    // Above the floor the timer is inversely proportional to the slip (eq. P2).
    let (slow, fast) = (timer(0.5), timer(1.0));
    assert!(fast > 1.0 / 60.0, "{fast}");
    assert!((slow - 2.0 * fast).abs() < 1e-12, "{slow} {fast}");
}
