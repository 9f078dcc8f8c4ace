//! End-to-end behaviour of the relay on synthetic impedance trajectories, through the phasor
//! path and through the sampled path (phasors → samples → DFT/cosine → relay).
//!
//! Geometry used throughout (Table I defaults, blinder angle 84.94°, cot = 0.08856): on the
//! line X = x0 the right blinders are crossed at R = r_blinder + x0·cot; OUT, MID, INN right
//! blinders are 0.84, 0.61, 0.25, left ones their negatives.

mod common;

use common::*;
use gfmswing_relay::{
    blinder_resistance, phasors_to_samples, run_phasors, run_samples, PhasorFilter, RelayEvent,
    RelaySettings, TripOn, ZoneId,
};
use num_complex::Complex64;

#[test]
fn psb_exactly_when_out_to_mid_exceeds_delta_t_phasor_path() {
    let s = RelaySettings::default();
    for offset in [0.0, 0.13, 0.5, 0.77, 0.99] {
        for cycles in [1.9, 2.1] {
            let o = phasor_run(&s, &straight_into_mid(cycles, offset));
            assert!(o.entered_outer && o.entered_middle);
            assert_eq!(o.psb, cycles > 2.0, "T = {cycles} cycles, offset {offset}");
            // The measured OUT→MID time is within one step of the true one.
            let dt = times(&o, "MID", "entered")[0] - times(&o, "OUT", "entered")[0];
            assert!((dt - cycles * CYCLE).abs() < H + 1e-12, "{dt}");
        }
        // Within one processing interval (+0.01 cycle) of the threshold on either side.
        for cycles in [1.0, 1.5, 2.0 - 1.2 / 20.0, 2.0 + 1.2 / 20.0, 3.0, 10.0] {
            let o = phasor_run(&s, &straight_into_mid(cycles, offset));
            assert_eq!(o.psb, cycles > 2.0, "T = {cycles} cycles, offset {offset}");
        }
    }
}

#[test]
fn psb_threshold_sampled_path_both_filters() {
    // For a balanced set the images of the three phases cancel in the positive sequence, so
    // both filters act on V1 as a fixed linear filter of the phasor: on a straight line at
    // constant speed the estimate is the true trajectory delayed by a constant, and the
    // OUT→MID time is preserved to within one processing interval.
    for filter in [PhasorFilter::Dft, PhasorFilter::Cosine] {
        for interval in [1, 2] {
            let s = RelaySettings {
                filter,
                processing_interval_samples: interval,
                ..RelaySettings::default()
            };
            let step = interval as f64 * H;
            for offset in [0.0, 0.3, 0.6] {
                for cycles in [1.0, 1.9, 2.1, 4.0] {
                    let o = sampled_run(&s, &straight_into_mid(cycles, offset));
                    assert!(o.entered_middle);
                    assert_eq!(
                        o.psb,
                        cycles > 2.0,
                        "{filter:?} T = {cycles}, offset {offset}"
                    );
                    let dt = times(&o, "MID", "entered")[0] - times(&o, "OUT", "entered")[0];
                    assert!(
                        (dt - cycles * CYCLE).abs() < step + 1e-9,
                        "{filter:?} interval {interval}: {dt} vs {}",
                        cycles * CYCLE
                    );
                }
            }
        }
    }
}

fn fault_step() -> Vec<(f64, Complex64)> {
    let load = c(1.5, 0.3);
    let fault = Complex64::from_polar(0.3, 84.29f64.to_radians());
    vec![(0.0, load), (0.1, load), (0.1, fault), (0.3, fault)]
}

#[test]
fn step_into_zone1_trips_at_once_phasor_path() {
    let o = phasor_run(&RelaySettings::default(), &fault_step());
    assert_eq!(o.zone_trips, [ZoneId::Z1]);
    assert_eq!(times(&o, "Z1", "trip"), [0.1]);
    assert_eq!(times(&o, "Z1", "pickup"), [0.1]);
    assert!(!o.psb, "a jump is not a swing");
}

#[test]
fn step_into_zone1_trips_within_one_and_a_half_cycles_sampled_path() {
    for filter in [PhasorFilter::Dft, PhasorFilter::Cosine] {
        for spc in [16, 20, 80] {
            let s = RelaySettings {
                filter,
                samples_per_cycle: spc,
                ..RelaySettings::default()
            };
            let o = sampled_run(&s, &fault_step());
            let t = times(&o, "Z1", "trip");
            assert_eq!(t.len(), 1, "{filter:?} {spc}: {:?}", o.events);
            let delay = t[0] - 0.1;
            assert!(
                delay > 0.0 && delay <= 1.5 * CYCLE,
                "{filter:?} N={spc}: {delay}"
            );
            // The full-cycle DFT sees only fault samples after one cycle.
            if filter == PhasorFilter::Dft {
                assert!(delay <= CYCLE + 1e-9, "{delay}");
            }
            assert!(!o.psb);
        }
    }
}

/// Horizontal swing at X = 0.3 from R = 1.2 to `r_turn` and back (or on to R = −1.2), at
/// 1 pu/s: OUT→MID takes 0.23 s, a slow swing.
fn swing(r_turn: f64, through: bool) -> Vec<(f64, Complex64)> {
    let a = c(1.2, 0.3);
    let t1 = 1.2 - r_turn;
    if through {
        vec![(0.0, a), (2.4, c(-1.2, 0.3)), (2.6, c(-1.2, 0.3))]
    } else {
        vec![
            (0.0, a),
            (t1, c(r_turn, 0.3)),
            (2.0 * t1, a),
            (2.0 * t1 + 0.2, a),
        ]
    }
}

#[test]
fn ost_on_pass_through_not_on_return() {
    let s = RelaySettings::default();
    let x_cot = 0.3 * cot();
    // Pass through: way_out trips on leaving INN on the left.
    let o = phasor_run(&s, &swing(0.0, true));
    assert!(o.psb && o.ost && o.zone_trips.is_empty(), "{:?}", o.events);
    assert_eq!(o.ost_count, 1);
    let t_exit = 1.2 - (-0.25 + x_cot);
    let t_trip = times(&o, "OST", "trip")[0];
    assert!(
        t_trip >= t_exit - 1e-9 && t_trip < t_exit + H + 1e-9,
        "{t_trip} vs {t_exit}"
    );
    assert_eq!(times(&o, "INN", "left"), [t_trip]);
    // PSB drops when the trajectory leaves OUT on the far side.
    let t_out_left = times(&o, "OUT", "left")[0];
    assert_eq!(times(&o, "PSB", "off"), [t_out_left]);
    // Return on the same side: swing detected, no OST, no trip.
    let o = phasor_run(&s, &swing(0.1, false));
    assert!(o.entered_inner && o.psb && !o.ost && o.zone_trips.is_empty());
    assert_eq!(o.ost_count, 0);
    // The same through the sampled path.
    let o = sampled_run(&s, &swing(0.0, true));
    assert!(o.psb && o.ost && o.zone_trips.is_empty());
    assert!((times(&o, "OST", "trip")[0] - t_exit).abs() < CYCLE);
    let o = sampled_run(&s, &swing(0.1, false));
    assert!(o.psb && !o.ost && o.zone_trips.is_empty());
}

#[test]
fn way_in_trips_at_the_axis_way_out_on_exit() {
    let x_cot = 0.3 * cot();
    let way_in = RelaySettings {
        ost_trip_on: TripOn::WayIn,
        ..RelaySettings::default()
    };
    let way_out = RelaySettings::default();
    let o_in = phasor_run(&way_in, &swing(0.0, true));
    let o_out = phasor_run(&way_out, &swing(0.0, true));
    let t_axis = 1.2 - x_cot;
    let t_exit = 1.2 - (-0.25 + x_cot);
    let ti = times(&o_in, "OST", "trip")[0];
    let to = times(&o_out, "OST", "trip")[0];
    assert!(
        ti > t_axis - 1e-9 && ti < t_axis + H + 1e-9,
        "{ti} vs {t_axis}"
    );
    assert!(
        to > t_exit - 1e-9 && to < t_exit + H + 1e-9,
        "{to} vs {t_exit}"
    );
    assert!((to - ti - 0.25).abs() < H + 1e-9);
    // A trajectory that crosses the axis inside INN and comes back: way_in trips (it has
    // no way to know), way_out does not.
    let back = swing(-0.1, false);
    assert_eq!(phasor_run(&way_in, &back).ost_count, 1);
    assert_eq!(phasor_run(&way_out, &back).ost_count, 0);
    // OST out of service: no OST at all.
    let off = RelaySettings {
        ost_enabled: false,
        ..RelaySettings::default()
    };
    let o = phasor_run(&off, &swing(0.0, true));
    assert!(o.psb && !o.ost && o.ost_count == 0);
}

#[test]
fn repeated_pole_slips_are_counted() {
    // Two slips: through, jump back to the right outside OUT, through again.
    let knots = vec![
        (0.0, c(1.2, 0.3)),
        (2.4, c(-1.2, 0.3)),
        (2.4, c(1.2, 0.3)),
        (4.8, c(-1.2, 0.3)),
        (5.0, c(-1.2, 0.3)),
    ];
    let o = phasor_run(&RelaySettings::default(), &knots);
    assert_eq!(o.ost_count, 2);
    assert_eq!(times(&o, "PSB", "on").len(), 2);
    assert_eq!(o.first_trip_s, Some(times(&o, "OST", "trip")[0]));
}

/// P = 0.05 + j0.6 lies inside Z2 and Z3 (not Z1) and inside INN.
const P: Complex64 = Complex64::new(0.05, 0.6);

#[test]
fn jump_into_mid_is_not_a_swing_and_zone_timers_run() {
    let load = c(1.5, 0.3);
    let knots = vec![(0.0, load), (0.1, load), (0.1, P), (1.5, P)];
    for o in [
        phasor_run(&RelaySettings::default(), &knots),
        sampled_run(&RelaySettings::default(), &knots),
    ] {
        assert!(o.entered_middle && !o.psb && !o.ost);
        assert_eq!(o.zone_trips, [ZoneId::Z2, ZoneId::Z3]);
        let pick = times(&o, "Z2", "pickup")[0];
        let trip = times(&o, "Z2", "trip")[0];
        assert!((trip - pick - 0.5).abs() < H + 1e-9, "{pick} {trip}");
        let trip3 = times(&o, "Z3", "trip")[0];
        assert!((trip3 - times(&o, "Z3", "pickup")[0] - 1.0).abs() < H + 1e-9);
    }
    // Appearing inside MID, then drifting slowly right through INN without leaving MID:
    // never a swing, so no PSB and no OST.
    let knots = vec![
        (0.0, load),
        (0.1, load),
        (0.1, c(0.45, 0.3)),
        (2.0, c(-0.45, 0.3)),
    ];
    let o = phasor_run(&RelaySettings::default(), &knots);
    assert!(o.entered_inner && !o.psb && !o.ost, "{:?}", o.events);
}

#[test]
fn swing_or_fault_is_decided_by_the_dwell_in_the_out_mid_band() {
    let s = RelaySettings::default();
    let load = c(1.5, 0.3);
    let fault = Complex64::from_polar(0.3, 84.29f64.to_radians());
    // Fault for 100 ms, cleared onto a post-fault point in the band (R = 0.75: r_b = 0.72),
    // then a slow swing into MID: a swing, in both paths (the sampled path passes through
    // the band in about a cycle at inception, which is a fault, not a swing).
    let knots = vec![
        (0.0, load),
        (0.1, load),
        (0.1, fault),
        (0.2, fault),
        (0.2, c(0.75, 0.3)),
        (0.3, c(0.75, 0.3)),
        (0.6, c(0.45, 0.3)),
        (0.8, c(0.45, 0.3)),
    ];
    for o in [phasor_run(&s, &knots), sampled_run(&s, &knots)] {
        assert_eq!(o.zone_trips, [ZoneId::Z1], "{:?}", o.events);
        let t_z1 = times(&o, "Z1", "trip")[0];
        assert!((0.1..0.1 + 1.5 * CYCLE).contains(&t_z1));
        let on = times(&o, "PSB", "on");
        assert_eq!(on.len(), 1, "{:?}", o.events);
        // MID (r_b = 0.61) is reached at R ≈ 0.637 on the way in, 0.113 s after 0.3 s.
        assert!((on[0] - 0.413).abs() < CYCLE, "{}", on[0]);
    }
    // A short excursion from MID into the band and straight back (30 ms < ΔT_PSB = 40 ms)
    // is not a swing; a 60 ms one is.
    for (dwell, swing) in [(0.03, false), (0.06, true)] {
        let knots = vec![
            (0.0, load),
            (0.1, load),
            (0.1, c(0.45, 0.3)),
            (0.2, c(0.45, 0.3)),
            (0.2, c(0.75, 0.3)),
            (0.2 + dwell, c(0.75, 0.3)),
            (0.2 + dwell, c(0.45, 0.3)),
            (0.4, c(0.45, 0.3)),
        ];
        let o = phasor_run(&s, &knots);
        assert_eq!(o.psb, swing, "dwell {dwell}: {:?}", o.events);
    }
}

#[test]
fn zone2_never_trips_while_psb_blocks() {
    // Slow approach (OUT→MID ≈ 0.23 s) to P and dwell for 3 s.
    let knots = vec![(0.0, c(1.5, 0.6)), (1.45, P), (4.5, P)];
    for o in [
        phasor_run(&RelaySettings::default(), &knots),
        sampled_run(&RelaySettings::default(), &knots),
    ] {
        assert!(o.psb);
        assert!(!times(&o, "Z2", "pickup").is_empty());
        assert!(o.zone_trips.is_empty(), "{:?}", o.events);
        assert!(times(&o, "PSB", "off").is_empty());
    }
    // Zones not blocked by PSB trip on the same trajectory.
    let mut s = RelaySettings::default();
    for z in &mut s.zones {
        z.blocked_by_psb = false;
    }
    let o = phasor_run(&s, &knots);
    assert_eq!(o.zone_trips, [ZoneId::Z2, ZoneId::Z3]);
    let trip = times(&o, "Z2", "trip")[0];
    assert!((trip - times(&o, "Z2", "pickup")[0] - 0.5).abs() < H + 1e-9);
}

#[test]
fn psb_reset_delay() {
    // In to MID slowly, out of OUT at ≈1.267 s, briefly back in at ≈1.31 s, out again at
    // ≈1.867 s and stay out.
    let knots = vec![
        (0.0, c(1.2, 0.3)),
        (0.8, c(0.4, 0.3)),
        (1.3, c(0.9, 0.3)),
        (1.33, c(0.8, 0.3)),
        (1.8, c(0.8, 0.3)),
        (2.2, c(1.2, 0.3)),
        (3.0, c(1.2, 0.3)),
    ];
    let zero = RelaySettings::default();
    let o = phasor_run(&zero, &knots);
    let left = times(&o, "OUT", "left");
    assert_eq!(left.len(), 2);
    // Delay 0: drops at the first step outside OUT, and the re-entry (which never reaches
    // MID) does not re-assert it.
    assert_eq!(times(&o, "PSB", "off"), [left[0]]);
    assert_eq!(times(&o, "PSB", "on").len(), 1);
    // Delay 0.1 s: the 40 ms excursion does not reset PSB; the final exit does, 0.1 s later.
    let delayed = RelaySettings {
        psb_reset_delay_s: 0.1,
        ..RelaySettings::default()
    };
    let o = phasor_run(&delayed, &knots);
    let off = times(&o, "PSB", "off");
    assert_eq!(off.len(), 1, "{:?}", o.events);
    assert!(
        (off[0] - left[1] - 0.1).abs() < H + 1e-9,
        "{} {}",
        off[0],
        left[1]
    );
    // Delay 0.02 s: the excursion (≈43 ms) is long enough.
    let short = RelaySettings {
        psb_reset_delay_s: 0.02,
        ..RelaySettings::default()
    };
    let o = phasor_run(&short, &knots);
    let off = times(&o, "PSB", "off");
    assert_eq!(off.len(), 1);
    assert!((off[0] - left[0] - 0.02).abs() < H + 1e-9);
}

#[test]
fn sampled_estimate_tracks_the_true_trajectory() {
    let s = RelaySettings::default();
    let knots = swing(0.0, true);
    let o = sampled_run(&s, &knots);
    assert!(!o.estimated.is_empty());
    assert!(
        (o.estimated[0].0 - (CYCLE - H)).abs() < 1e-12,
        "first at window full"
    );
    // On a straight line at constant speed the full-cycle DFT of a balanced set is the
    // window average of the phasor: the true trajectory delayed by (N−1)/2 samples, exactly.
    let lag = 9.5 * H;
    for &(t, z) in o.estimated.iter().filter(|(t, _)| *t <= 2.4) {
        assert!((z - eval(&knots, t - lag)).norm() < 1e-9, "t={t}: {z}");
    }
    // A record at another rate is resampled: 40 samples/cycle onto the relay's 20 gives the
    // very same estimates (every other sample coincides).
    let t: Vec<f64> = knots.iter().map(|k| k.0).collect();
    let v: Vec<Complex64> = knots.iter().map(|k| k.1 * current()).collect();
    let rec40 = phasors_to_samples(&t, &v, &vec![current(); t.len()], F, 40);
    let o40 = run_samples(&s, &rec40);
    assert_eq!(o40.estimated.len(), o.estimated.len());
    for (a, b) in o40.estimated.iter().zip(&o.estimated) {
        assert!((a.0 - b.0).abs() < 1e-12 && (a.1 - b.1).norm() < 1e-9);
    }
    assert_eq!(o40.events, o.events);
}

#[test]
fn garbage_does_not_panic() {
    let s = RelaySettings::default();
    let nan = Complex64::new(f64::NAN, f64::NAN);
    let zero = Complex64::new(0.0, 0.0);
    let t = [0.0, f64::NAN, 0.02, 0.01, 0.03, f64::INFINITY];
    let v = [
        nan,
        c(1.0, 0.0),
        c(f64::INFINITY, 0.0),
        zero,
        c(0.1, 0.3),
        c(1.0, 0.0),
    ];
    let i = [
        c(1.0, 0.0),
        zero,
        c(1.0, 0.0),
        c(1.0, 0.0),
        c(1.0, 0.0),
        nan,
    ];
    let o = run_phasors(&s, &t, &v, &i);
    // Only t = 0 (no measurement), 0.02 (no measurement) and 0.03 are processed.
    assert_eq!(o.zone_trips, [ZoneId::Z1]);
    let mut rec = phasors_to_samples(&[0.0, 0.1], &[c(1.0, 0.0); 2], &[c(0.2, 0.0); 2], F, 20);
    for k in (0..rec.len()).step_by(7) {
        rec.va[k] = f64::NAN;
        rec.ib[k] = f64::INFINITY;
    }
    let o = run_samples(&s, &rec);
    assert!(o
        .estimated
        .iter()
        .all(|(_, z)| z.re.is_finite() && z.im.is_finite()));
    rec.dt_s = f64::NAN;
    let _ = run_samples(&s, &rec);
    rec.dt_s = -1.0;
    let _ = run_samples(&s, &rec);
    let _ = run_samples(&s, &Default::default());
    // Far too coarse to interpolate: refused, not allocated.
    let coarse = gfmswing_relay::SampledRecord {
        t0_s: 0.0,
        dt_s: 1e300,
        va: vec![0.0; 2],
        vb: vec![0.0; 2],
        vc: vec![0.0; 2],
        ia: vec![0.0; 2],
        ib: vec![0.0; 2],
        ic: vec![0.0; 2],
    };
    assert!(run_samples(&s, &coarse).events.is_empty());

    let _ = run_phasors(&s, &[], &[], &[]);
}

#[test]
fn events_csv_header() {
    let o = phasor_run(&RelaySettings::default(), &swing(0.0, true));
    let csv = gfmswing_relay::events_csv(&o.events);
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("t_s,element,event"));
    assert_eq!(lines.count(), o.events.len());
    let first: &RelayEvent = &o.events[0];
    assert_eq!(
        (first.element.name(), first.event.name()),
        ("OUT", "entered")
    );
    // blinder_resistance at the OUT entry is just inside 0.84.
    let z = eval(&swing(0.0, true), first.t_s);
    assert!(blinder_resistance(z, 84.94f64.to_radians()) <= 0.84);
}
