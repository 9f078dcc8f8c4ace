//! The power-swing schemes other than the three-step blinder, on synthetic trajectories:
//! both sides of every threshold, a fault during a swing, pole slips (docs/relay.md §4).
//!
//! Geometry (Table I, blinder angle 84.94°, cot = 0.08856): on the line X = 0.3 the OUT,
//! MID, INN right blinders are crossed at R = r + 0.02657 (0.8666, 0.6366, 0.2766), the left
//! ones at R = −r + 0.02657. The test current is 0.9∠−0.35 pu, so with V = Z·I the
//! swing-centre voltage is SCV = |I|·R = 0.9·R.

mod common;

use common::*;
use gfmswing_relay::{
    run_phasors, Element, EventKind, Relay, RelayOutcome, RelaySettings, SchemeKind, TripOn, ZoneId,
};
use num_complex::Complex64;

const X_COT: f64 = 0.3 * 0.088_560_527_458_6;

fn scheme(kind: SchemeKind) -> RelaySettings {
    RelaySettings::default().with_scheme(kind)
}

/// Along X = 0.3 from R = `r0` at `v` pu/s (leftwards) until `t_end`.
fn ramp(r0: f64, v: f64, t_end: f64) -> Vec<(f64, Complex64)> {
    vec![(0.0, c(r0, 0.3)), (t_end, c(r0 - v * t_end, 0.3))]
}

/// Time at which the leftward ramp from `r0` at `v` crosses blinder resistance `rb`.
fn at(r0: f64, v: f64, rb: f64) -> f64 {
    (r0 - (rb + X_COT)) / v
}

fn near(t: f64, want: f64, tol: f64) -> bool {
    (t - want).abs() <= tol + 1e-9
}

/// P = 0.05 + j0.6 lies inside Z2 and Z3 (not Z1) and inside INN.
const P: Complex64 = Complex64::new(0.05, 0.6);

/// A slow swing into INN, then a bolted fault at P held for 3 s.
fn swing_then_fault(v: f64) -> Vec<(f64, Complex64)> {
    let t_f = (1.2 - 0.2) / v;
    vec![
        (0.0, c(1.2, 0.3)),
        (t_f, c(0.2, 0.3)),
        (t_f, P),
        (t_f + 3.0, P),
    ]
}

fn only_trips(o: &RelayOutcome) -> Vec<(String, f64)> {
    o.events
        .iter()
        .filter(|e| e.is_trip())
        .map(|e| (e.element.name().to_string(), e.t_s))
        .collect()
}

// ---------------------------------------------------------------- concentric ------------

#[test]
fn concentric_block_timer_threshold_both_paths() {
    let s = scheme(SchemeKind::Concentric);
    for offset in [0.0, 0.4, 0.8] {
        for cycles in [1.0, 1.9, 2.1, 3.0] {
            for o in [
                phasor_run(&s, &straight_into_mid(cycles, offset)),
                sampled_run(&s, &straight_into_mid(cycles, offset)),
            ] {
                assert!(o.entered_middle);
                assert_eq!(o.psb, cycles > 2.0, "{cycles} cycles, offset {offset}");
            }
        }
    }
}

#[test]
fn concentric_trip_timer_is_independent_of_the_block_timer() {
    // Block at 2 cycles, trip at 3: a pass-through taking 2.5 cycles in the band is blocked
    // but not tripped (the zones stay blocked); one taking 3.5 cycles trips.
    let mut s = scheme(SchemeKind::Concentric);
    s.concentric.trip_delay_cycles = 3.0;
    let through = |cycles: f64| {
        let v = 0.23 / (cycles * CYCLE);
        vec![(0.0, c(1.2, 0.3)), (2.4 / v, c(-1.2, 0.3))]
    };
    let o = phasor_run(&s, &through(2.5));
    assert!(o.psb && !o.ost && o.zone_trips.is_empty(), "{:?}", o.events);
    let o = phasor_run(&s, &through(3.5));
    assert!(o.psb && o.ost, "{:?}", o.events);
    // The trip is on leaving the *outer* characteristic (OUT) on the far side.
    let v = 0.23 / (3.5 * CYCLE);
    let t_exit = at(1.2, v, -0.84);
    assert!(
        near(times(&o, "OST", "trip")[0], t_exit, H),
        "{:?}",
        o.events
    );
    assert_eq!(times(&o, "OST", "trip"), times(&o, "OUT", "left"));
}

#[test]
fn concentric_pole_slip_counter_and_its_reset() {
    let v = 1.0;
    // Two slips 1 s apart (jump back outside OUT on the right between them).
    let two = |gap: f64| {
        let t1 = 2.4 / v;
        vec![
            (0.0, c(1.2, 0.3)),
            (t1, c(-1.2, 0.3)),
            (t1 + gap, c(-1.2, 0.3)),
            (t1 + gap, c(1.2, 0.3)),
            (2.0 * t1 + gap, c(-1.2, 0.3)),
        ]
    };
    let mut s = scheme(SchemeKind::Concentric);
    s.concentric.slips_to_trip = 2;
    let o = phasor_run(&s, &two(0.5));
    let exits = times(&o, "OUT", "left");
    assert_eq!(exits.len(), 2);
    assert_eq!(times(&o, "OST", "trip"), [exits[1]], "{:?}", o.events);
    // With the second slip after the count has reset (outside OUT longer than 5 s): no trip.
    let o = phasor_run(&s, &two(6.0));
    assert!(!o.ost, "{:?}", o.events);
    // Way in with two slips: the second pass trips where it crosses the axis inside MID.
    s.ost_trip_on = TripOn::WayIn;
    let o = phasor_run(&s, &two(0.5));
    let t_axis = 2.4 / v + 0.5 + at(1.2, v, 0.0);
    assert_eq!(times(&o, "OST", "trip").len(), 1);
    assert!(
        near(times(&o, "OST", "trip")[0], t_axis, H),
        "{:?}",
        o.events
    );
    // One slip to trip (default): the first exit trips.
    let o = phasor_run(&scheme(SchemeKind::Concentric), &two(0.5));
    assert_eq!(times(&o, "OST", "trip"), exits);
}

#[test]
fn concentric_unblock_timer_lets_the_zones_clear_a_fault_during_a_swing() {
    let knots = swing_then_fault(1.0);
    let t_f = 1.0;
    // Three-step: PSB holds while inside OUT, the zones never trip.
    let o = phasor_run(&RelaySettings::default(), &knots);
    assert!(o.psb && o.zone_trips.is_empty(), "{:?}", o.events);
    // Concentric: the trajectory sits inside MID (and INN); after unblock_s = 1 s PSB
    // drops and Z2 (0.5 s) trips, its timer started afresh at the unblock.
    let o = phasor_run(&scheme(SchemeKind::Concentric), &knots);
    let t_mid = at(1.2, 1.0, 0.61);
    let off = times(&o, "PSB", "off");
    assert_eq!(off.len(), 1, "{:?}", o.events);
    assert!(near(off[0], t_mid + 1.0, H), "{off:?} vs {}", t_mid + 1.0);
    assert!(off[0] > t_f);
    assert!(near(times(&o, "Z2", "trip")[0], off[0] + 0.5, H));
    assert_eq!(o.zone_trips, [ZoneId::Z2, ZoneId::Z3]);
    // Unblock disabled: blocked to the end.
    let mut s = scheme(SchemeKind::Concentric);
    s.concentric.unblock_s = 0.0;
    assert!(phasor_run(&s, &knots).zone_trips.is_empty());
}

// ---------------------------------------------------------------- continuous ------------

#[test]
fn continuous_rate_thresholds_both_sides() {
    let s = scheme(SchemeKind::Continuous);
    // Moving at v pu/s through OUT: PSB iff min_rate (0.2) ≤ v ≤ max_rate (20).
    for (v, want) in [
        (0.15, false),
        (0.25, true),
        (1.0, true),
        (18.0, true),
        (22.0, false),
    ] {
        let t_end = (1.2 + 1.2) / v;
        let o = phasor_run(&s, &ramp(1.2, v, t_end));
        assert!(o.entered_outer);
        assert_eq!(o.psb, want, "v = {v}: {:?}", o.events);
        if want {
            // PSB one detect time (1 cycle) after OUT is entered, once a window (¼ cycle)
            // of history is in: within one window and a step of OUT + 1 cycle.
            let t_out = at(1.2, v, 0.84);
            let t_psb = times(&o, "PSB", "on")[0];
            assert!(
                t_psb >= t_out + CYCLE - 1e-9 && t_psb <= t_out + CYCLE + CYCLE / 4.0 + H,
                "v = {v}: PSB at {t_psb}, OUT at {t_out}"
            );
        }
    }
}

#[test]
fn continuous_fault_is_a_jump_not_a_swing() {
    let s = scheme(SchemeKind::Continuous);
    let load = c(1.5, 0.3);
    let knots = vec![(0.0, load), (0.1, load), (0.1, P), (1.5, P)];
    for o in [phasor_run(&s, &knots), sampled_run(&s, &knots)] {
        assert!(!o.psb && o.entered_inner, "{:?}", o.events);
        assert_eq!(times(&o, "PSD", "fault_detected").len(), 1);
        assert_eq!(o.zone_trips, [ZoneId::Z2, ZoneId::Z3]);
    }
}

#[test]
fn continuous_fault_during_swing_unblocks_at_once() {
    let knots = swing_then_fault(1.0);
    let o = phasor_run(&scheme(SchemeKind::Continuous), &knots);
    let t_f = 1.0;
    assert!(o.psb);
    assert_eq!(times(&o, "PSD", "fault_detected"), [t_f], "{:?}", o.events);
    assert_eq!(times(&o, "PSB", "off"), [t_f]);
    // Z2 was picked up under the block; its timer restarts at the unblock.
    // (The zone timer is held reset at every blocked step, so it restarts from the last
    // blocked step, one step before the unblock.)
    assert!(
        near(times(&o, "Z2", "trip")[0], t_f + 0.5, H),
        "{:?}",
        o.events
    );
    assert!(!o.ost);
    // Sampled path: the jump is seen within a cycle of the fault.
    let o = sampled_run(&scheme(SchemeKind::Continuous), &knots);
    let fd = times(&o, "PSD", "fault_detected");
    assert!(
        !fd.is_empty() && fd[0] >= t_f && fd[0] < t_f + CYCLE,
        "{:?}",
        o.events
    );
    assert!(o.zone_trips.contains(&ZoneId::Z2));
}

#[test]
fn continuous_smoothness_separates_acceleration_from_a_jump() {
    // 1 pu/s then, from R = 0.7 (inside OUT, after PSB), k pu/s: ratio k > 3 is a jump.
    for (k, jump) in [(2.0, false), (2.8, false), (3.5, true), (6.0, true)] {
        let t1 = 0.5;
        let knots = vec![
            (0.0, c(1.2, 0.3)),
            (t1, c(0.7, 0.3)),
            (t1 + 1.9 / k, c(0.7 - 1.9, 0.3)),
        ];
        let o = phasor_run(&scheme(SchemeKind::Continuous), &knots);
        assert!(o.psb);
        let fd = times(&o, "PSD", "fault_detected");
        assert_eq!(!fd.is_empty(), jump, "k = {k}: {:?}", o.events);
        if jump {
            assert!(fd[0] > t1 && fd[0] <= t1 + CYCLE / 4.0 + 1e-9, "{fd:?}");
        }
    }
}

#[test]
fn continuous_ost_on_pass_through_not_on_return() {
    let s = scheme(SchemeKind::Continuous);
    let o = phasor_run(&s, &ramp(1.2, 1.0, 2.4));
    assert!(o.psb && o.ost && o.zone_trips.is_empty(), "{:?}", o.events);
    assert!(near(times(&o, "OST", "trip")[0], at(1.2, 1.0, -0.84), H));
    // Turning back at R = 0.1 (inside INN): no slip.
    let back = vec![(0.0, c(1.2, 0.3)), (1.1, c(0.1, 0.3)), (2.2, c(1.2, 0.3))];
    let o = phasor_run(&s, &back);
    assert!(o.psb && !o.ost, "{:?}", o.events);
    // Way in: trips where the axis is crossed.
    let mut w = scheme(SchemeKind::Continuous);
    w.ost_trip_on = TripOn::WayIn;
    let o = phasor_run(&w, &ramp(1.2, 1.0, 2.4));
    assert!(near(times(&o, "OST", "trip")[0], at(1.2, 1.0, 0.0), H));
    // And the sampled path sees the same swing.
    let o = sampled_run(&s, &ramp(1.2, 1.0, 2.4));
    assert!(o.psb && o.ost && o.zone_trips.is_empty(), "{:?}", o.events);
}

// ---------------------------------------------------------------- SCV -------------------

#[test]
fn scv_fast_and_slow_detectors_with_their_dwells() {
    let s = scheme(SchemeKind::Scv);
    // dSCV/dt = 0.9 v. Fast (≥ 0.5 pu/s, 2 cycles), slow (≥ 0.1 pu/s, 5 cycles), max 10.
    for (v, dwell) in [
        (0.1, None),       // 0.09 pu/s: below the slow threshold
        (0.12, Some(5.0)), // 0.108: slow detector
        (0.5, Some(5.0)),  // 0.45: slow only
        (0.6, Some(2.0)),  // 0.54: fast
        (10.0, Some(2.0)), // 9.0: fast
        (12.0, None),      // 10.8: a fault, not a swing
    ] {
        let t_out = at(1.2, v, 0.84);
        let o = phasor_run(&s, &ramp(1.2, v, t_out + 0.2));
        assert!(o.entered_outer);
        match dwell {
            None => assert!(!o.psb, "v = {v}: {:?}", o.events),
            Some(cycles) => {
                let t = times(&o, "PSB", "on");
                assert!(!t.is_empty(), "v = {v}: {:?}", o.events);
                assert!(
                    near(t[0], t_out + cycles * CYCLE, H),
                    "v = {v}: {t:?}, OUT at {t_out}"
                );
            }
        }
        let fd = !times(&o, "PSD", "fault_detected").is_empty();
        assert_eq!(fd, v > 11.0, "v = {v}");
    }
}

#[test]
fn scv_fault_during_swing_unblocks_and_quiet_reset() {
    // A fault at R = 0.6 (SCV 0.54 → 0.045: 25 pu/s over the 1-cycle window, above the
    // 10 pu/s of a swing): detected at once, PSB drops, Z2 trips 0.5 s later.
    let t_f = 0.6;
    let knots = vec![
        (0.0, c(1.2, 0.3)),
        (t_f, c(0.6, 0.3)),
        (t_f, P),
        (t_f + 2.0, P),
    ];
    let o = phasor_run(&scheme(SchemeKind::Scv), &knots);
    assert!(o.psb);
    assert_eq!(times(&o, "PSD", "fault_detected"), [t_f], "{:?}", o.events);
    assert_eq!(times(&o, "PSB", "off"), [t_f]);
    assert!(near(times(&o, "Z2", "trip")[0], t_f + 0.5, H));
    // A fault near the electrical centre (R = 0.2 → 0.05: SCV changes by only 0.135 pu, 6.8
    // pu/s) looks like a fast swing: no fault detection. The scheme's known blind spot;
    // the quiet reset unblocks once dSCV/dt has stayed below 0.1 pu/s for 0.5 s, i.e.
    // about one window plus 0.5 s after the fault.
    let o = phasor_run(&scheme(SchemeKind::Scv), &swing_then_fault(1.0));
    assert!(o.psb && times(&o, "PSD", "fault_detected").is_empty());
    let off = times(&o, "PSB", "off");
    assert!(
        off.len() == 1 && off[0] > 1.5 && off[0] <= 1.5 + CYCLE + H,
        "{:?}",
        o.events
    );
    assert!(near(times(&o, "Z2", "trip")[0], off[0] + 0.5, H));
    // A swing that stops inside OUT: PSB drops reset_s after the rate fell below the slow
    // threshold.
    let stop = vec![(0.0, c(1.2, 0.3)), (0.5, c(0.7, 0.3)), (3.0, c(0.7, 0.3))];
    let o = phasor_run(&scheme(SchemeKind::Scv), &stop);
    let off = times(&o, "PSB", "off");
    assert_eq!(off.len(), 1, "{:?}", o.events);
    assert!(
        off[0] > 0.5 + 0.5 && off[0] < 0.5 + 0.5 + CYCLE + H,
        "{off:?}"
    );
}

#[test]
fn scv_ost_at_the_sign_change() {
    // SCV = 0.9 R changes sign at R = 0 (inside OUT).
    let mut s = scheme(SchemeKind::Scv);
    s.ost_trip_on = TripOn::WayIn;
    let o = phasor_run(&s, &ramp(1.2, 1.0, 2.4));
    assert!(o.ost && o.zone_trips.is_empty(), "{:?}", o.events);
    assert!(near(times(&o, "OST", "trip")[0], 1.2, H));
    let o = phasor_run(&scheme(SchemeKind::Scv), &ramp(1.2, 1.0, 2.4));
    assert!(near(times(&o, "OST", "trip")[0], at(1.2, 1.0, -0.84), H));
    let back = vec![(0.0, c(1.2, 0.3)), (1.1, c(0.1, 0.3)), (2.2, c(1.2, 0.3))];
    assert!(!phasor_run(&scheme(SchemeKind::Scv), &back).ost);
}

#[test]
fn scv_needs_voltage_and_current() {
    // Impedance-only input carries no SCV: the detectors never pick up.
    let mut r = Relay::new(&scheme(SchemeKind::Scv));
    for k in 0..2400 {
        let t = k as f64 * 0.001;
        r.step(t, Some(c(1.2 - t, 0.3)));
    }
    assert!(!r.psb());
    assert!(r.events().iter().all(|e| e.element != Element::Psb));
    // Zero current: no measurement at all, and no panic.
    let o = run_phasors(
        &scheme(SchemeKind::Scv),
        &[0.0, 0.001, 0.002],
        &[c(1.0, 0.0); 3],
        &[c(0.0, 0.0); 3],
    );
    assert!(o.events.is_empty());
}

// ---------------------------------------------------------------- all ----------------

#[test]
fn every_scheme_reports_a_slow_pass_through_as_a_swing_and_a_slip() {
    for kind in SchemeKind::ALL {
        let path = ramp(1.2, 1.0, 2.4);
        for o in [
            phasor_run(&scheme(kind), &path),
            sampled_run(&scheme(kind), &path),
        ] {
            assert!(
                o.psb && o.ost_count == 1 && o.zone_trips.is_empty(),
                "{kind:?}: {:?}",
                o.events
            );
            let trips = only_trips(&o);
            assert_eq!(trips.len(), 1);
            assert!(times(&o, "PSD", "fault_detected").is_empty(), "{kind:?}");
        }
    }
}

#[test]
fn every_scheme_counts_a_second_slip_before_psb_has_reset() {
    // Two slips; the first leaves OUT at t = 2.013 s, the second re-enters it 0.82 s later
    // (0.39 s to the far end, 0.1 s there, 0.33 s back in from the right): PSB is still
    // asserted (reset delay 1 s), and every scheme must arm and count the second pass too.
    let v = 1.0;
    let t1 = 2.4 / v;
    let knots = vec![
        (0.0, c(1.2, 0.3)),
        (t1, c(-1.2, 0.3)),
        (t1 + 0.1, c(-1.2, 0.3)),
        (t1 + 0.1, c(1.2, 0.3)),
        (2.0 * t1 + 0.1, c(-1.2, 0.3)),
    ];
    for kind in SchemeKind::ALL {
        let mut s = scheme(kind);
        s.psb_reset_delay_s = 1.0;
        // (The concentric unblock timer would otherwise drop PSB 1 s into MID, which this
        // 1 pu/s pass crosses in 1.22 s; tested on its own above.)
        s.concentric.unblock_s = 0.0;
        let o = phasor_run(&s, &knots);
        assert_eq!(o.ost_count, 2, "{kind:?}: {:?}", o.events);
        assert_eq!(
            times(&o, "PSB", "on").len(),
            1,
            "{kind:?}: one assertion held across both"
        );
    }
}

#[test]
fn scheme_settings_are_validated() {
    let e = RelaySettings::from_toml("r.toml", "psb.scheme = 'zigzag'\n").unwrap_err();
    assert!(
        e.to_string().contains("r.toml:1:") && e.to_string().contains("concentric"),
        "{e}"
    );
    let e = RelaySettings::from_toml(
        "r.toml",
        "[concentric]\nouter = 'middle'\ninner = 'outer'\n",
    )
    .unwrap_err();
    let m = e.to_string();
    assert!(
        m.contains("r.toml:3:1") && m.contains("concentric.inner") && m.contains("inner"),
        "{m}"
    );
    let e = RelaySettings::from_toml("r.toml", "[scv]\nfast_rate_pu_s = 0.05\n").unwrap_err();
    assert!(e.to_string().contains("scv.fast_rate_pu_s"), "{e}");
    let e = RelaySettings::from_toml("r.toml", "[continuous]\nmax_rate_pu_s = 0.1\n").unwrap_err();
    assert!(e.to_string().contains("continuous.max_rate_pu_s"), "{e}");
    // No region: no boundary to leave, so no OST with it.
    let e = RelaySettings::from_toml("r.toml", "[psb]\nscheme = 'scv'\n[scv]\nregion = 'none'\n")
        .unwrap_err();
    let m = e.to_string();
    assert!(m.contains("r.toml:4:1") && m.contains("scv.region"), "{m}");
    let ok = RelaySettings::from_toml(
        "r.toml",
        "[psb]\nscheme = 'scv'\n[scv]\nregion = 'none'\n[ost]\nenabled = false\n",
    )
    .unwrap();
    assert_eq!(ok.scheme, SchemeKind::Scv);
    assert_eq!(ok.scv.region.level(), None);
    let e = RelaySettings::from_toml("r.toml", "[concentric]\nouter = 'inner'\n").unwrap_err();
    let m = e.to_string();
    assert!(
        m.contains("concentric.outer") && m.contains("outer or middle"),
        "{m}"
    );
    // A rate window must span two relay steps.
    let s = RelaySettings::default();
    assert!(s.check_step(SchemeKind::Continuous, 0.001).is_ok());
    let (path, msg, _) = s.check_step(SchemeKind::Continuous, 0.004).unwrap_err();
    assert_eq!(path, "continuous.window_cycles");
    assert!(
        msg.contains("5.000 ms") && msg.contains("4.000 ms"),
        "{msg}"
    );
    assert!(s.check_step(SchemeKind::Scv, 0.010).is_ok());
    assert!(s.check_step(SchemeKind::Scv, 0.011).is_err());
    assert!(s.check_step(SchemeKind::ThreeStep, 0.1).is_ok());
}

mod robustness {
    use super::*;
    use gfmswing_relay::Relay;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        /// Any trajectory — jumps, repeated and backwards time stamps, lost measurements, zero
        /// current, huge values — through every scheme: no panic, events in time order, PSB
        /// strictly alternating on/off, and no OST trip before PSB first asserted.
        #[test]
        fn schemes_are_sound_on_arbitrary_input(
            knots in proptest::collection::vec((-3.0f64..3.0, -3.0f64..3.0, 0u8..10), 2..12),
            way_in in proptest::bool::ANY,
            delay in 0.0f64..0.5,
        ) {
            for kind in SchemeKind::ALL {
                let mut s = scheme(kind);
                s.psb_reset_delay_s = delay;
                if way_in {
                    s.ost_trip_on = TripOn::WayIn;
                }
                let mut r = Relay::new(&s);
                let mut t = 0.0;
                for w in knots.windows(2) {
                    let ((r0, x0, code), (r1, x1, _)) = (w[0], w[1]);
                    let steps = 50 + 40 * usize::from(code);
                    for k in 0..steps {
                        let f = k as f64 / steps as f64;
                        let z = c(r0 + (r1 - r0) * f, x0 + (x1 - x0) * f);
                        let i = match code {
                            0 if k % 7 == 0 => c(0.0, 0.0),
                            1 if k % 5 == 0 => c(f64::NAN, 0.0),
                            _ => current(),
                        };
                        r.step_vi(t, z * i, i);
                        if code == 2 && k == 3 {
                            r.step_vi(t, z * i * 1e9, i); // a repeated time stamp, absurd value
                        }
                        if code == 3 && k == 4 {
                            r.step_vi(t - 0.5, z * i, i); // backwards: ignored
                        }
                        t += 0.001;
                    }
                }
                let ev = r.events();
                prop_assert!(ev.windows(2).all(|w| w[0].t_s <= w[1].t_s), "{kind:?}: order");
                let psb: Vec<&str> = ev.iter().filter(|e| e.element == Element::Psb).map(|e| e.event.name()).collect();
                for (k, e) in psb.iter().enumerate() {
                    prop_assert_eq!(*e, if k % 2 == 0 { "on" } else { "off" }, "{:?}: {:?}", kind, psb);
                }
                let first_on = ev.iter().find(|e| e.is(Element::Psb, EventKind::On)).map(|e| e.t_s);
                for e in ev.iter().filter(|e| e.element == Element::Ost) {
                    prop_assert!(first_on.is_some_and(|t0| e.t_s >= t0), "{:?}: OST before PSB", kind);
                }
            }
        }
    }
}
