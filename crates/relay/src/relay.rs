//! The relay: swing scheme and zones stepped together, an event log, and the two drivers
//! [`run_phasors`] and [`run_samples`] (docs/relay.md §2–§4).
//!
//! At every step: the impedance is sanitised (non-finite → no measurement), the swing scheme
//! runs (region events, PSB, OST), then every enabled zone runs with the scheme's PSB output.
//! Steps whose time is not finite or earlier than the previous step are ignored; equal times
//! are processed (a trace may represent a step change by a repeated time stamp).

use num_complex::Complex64;
use serde::Serialize;

use crate::characteristic::Polarisation;
use crate::event::{Element, EventKind, Level, RelayEvent, ZoneId};
use crate::frontend::{impedance, sample_count, FrontEnd, SampledRecord};
use crate::scheme::TIME_EPS_S;
use crate::scheme::{Regions, SwingScheme};
use crate::settings::RelaySettings;
use crate::zones::{Operating, Zone};

/// The relay's behaviour over one record.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RelayOutcome {
    /// Every event, in time order.
    pub events: Vec<RelayEvent>,
    pub entered_outer: bool,
    pub entered_middle: bool,
    pub entered_inner: bool,
    /// PSB was ever asserted.
    pub psb: bool,
    /// OST ever tripped.
    pub ost: bool,
    /// Zones that tripped, in order of their trip (`Z1`, …).
    pub zone_trips: Vec<ZoneId>,
    /// First trip of any element (zone or OST).
    pub first_trip_s: Option<f64>,
    /// Pole slips detected by the OST element (one OST trip each).
    pub ost_count: u32,
    /// The impedance the sampled front end estimated, `(t_s, Z)` at each processing instant
    /// with a valid measurement. Empty for the phasor path (the input is the trajectory).
    /// Not serialised (it belongs in a trajectory file, not a summary).
    #[serde(skip)]
    pub estimated: Vec<(f64, Complex64)>,
}

fn has(events: &[RelayEvent], element: Element, event: EventKind) -> bool {
    events.iter().any(|e| e.is(element, event))
}

impl RelayOutcome {
    /// Summarise an event log.
    pub(crate) fn from_events(
        events: Vec<RelayEvent>,
        estimated: Vec<(f64, Complex64)>,
    ) -> RelayOutcome {
        let zone_trips = events.iter().filter_map(RelayEvent::zone_trip).collect();
        let ost_count = events
            .iter()
            .filter(|e| e.is(Element::Ost, EventKind::Trip))
            .count() as u32;
        let entered = |l: Level| has(&events, Element::Region(l), EventKind::Entered);
        RelayOutcome {
            entered_outer: entered(Level::Outer),
            entered_middle: entered(Level::Middle),
            entered_inner: entered(Level::Inner),
            psb: has(&events, Element::Psb, EventKind::On),
            ost: ost_count > 0,
            zone_trips,
            first_trip_s: events.iter().find(|e| e.is_trip()).map(|e| e.t_s),
            ost_count,
            events,
            estimated,
        }
    }
}

/// What a step on `(v, i)` sees: the impedance, and the phasors if finite.
#[inline]
fn sample(v: Complex64, i: Complex64) -> (Option<Complex64>, Option<(Complex64, Complex64)>) {
    let finite = v.re.is_finite() && v.im.is_finite() && i.re.is_finite() && i.im.is_finite();
    (impedance(v, i), finite.then_some((v, i)))
}

/// A distance relay with power-swing blocking and out-of-step tripping.
#[derive(Debug, Clone)]
pub struct Relay {
    regions: Regions,
    scheme: SwingScheme,
    zones: Vec<Zone>,
    events: Vec<RelayEvent>,
    last_t: f64,
    psb: bool,
    polarisation: Polarisation,
    memory_below_pu: f64,
    /// The last voltage at or above `memory_below_pu` (memory polarisation).
    memory: Option<Complex64>,
    /// How long the memory polarises after the voltage fell below the threshold, s.
    memory_s: f64,
    /// Since when the voltage has been below the threshold.
    low_since: Option<f64>,
}

impl Relay {
    pub fn new(settings: &RelaySettings) -> Relay {
        Relay {
            regions: Regions::new(settings),
            scheme: SwingScheme::new(settings),
            zones: settings.zones.iter().filter_map(Zone::new).collect(),
            events: Vec::new(),
            last_t: f64::NEG_INFINITY,
            psb: false,
            polarisation: settings.polarisation,
            memory_below_pu: settings.memory_below_pu,
            memory: None,
            memory_s: settings.memory_cycles / settings.f_nominal_hz,
            low_since: None,
        }
    }

    /// Run the scheme and the zones at time `t_s` with the measured impedance (`None`: no
    /// measurement, e.g. no current). Schemes that need the voltage and current phasors
    /// (the SCV scheme) see no measurement of them; use [`Relay::step_vi`] when they are known.
    #[inline]
    pub fn step(&mut self, t_s: f64, z: Option<Complex64>) {
        self.step_with(t_s, z, None);
    }

    /// Run the relay on the voltage and current phasors at time `t_s` (`Z = V/I`).
    #[inline]
    pub fn step_vi(&mut self, t_s: f64, v: Complex64, i: Complex64) {
        let (z, vi) = sample(v, i);
        self.step_with(t_s, z, vi);
    }

    #[inline]
    fn step_with(&mut self, t_s: f64, z: Option<Complex64>, vi: Option<(Complex64, Complex64)>) {
        if !t_s.is_finite() || t_s < self.last_t {
            return;
        }
        self.last_t = t_s;
        let z = z.filter(|z| z.re.is_finite() && z.im.is_finite());
        let obs = self.regions.observe(t_s, z, vi, &mut self.events);
        let out = self.scheme.step(&obs, &mut self.events);
        self.psb = out.psb;
        let op = self.operating(t_s, z, vi);
        for zone in &mut self.zones {
            zone.step_on(t_s, op, out.psb, &mut self.events);
        }
    }

    /// What the zones compare at step `t` (docs/relay.md §3.1): the impedance, unless
    /// memory-polarised with the voltage below the threshold: then the memory for
    /// `memory_cycles`, after which the zones hold their state. A healthy voltage refreshes
    /// the memory.
    fn operating(
        &mut self,
        t: f64,
        z: Option<Complex64>,
        vi: Option<(Complex64, Complex64)>,
    ) -> Operating {
        match (self.polarisation, vi) {
            (Polarisation::Memory, Some((v, i))) => {
                if v.norm_sqr() >= self.memory_below_pu * self.memory_below_pu {
                    self.memory = Some(v);
                    self.low_since = None;
                    Operating::Impedance(z)
                } else if t - *self.low_since.get_or_insert(t) <= self.memory_s + TIME_EPS_S {
                    Operating::Memory {
                        z,
                        v,
                        i,
                        v_pol: self.memory,
                    }
                } else {
                    Operating::Hold
                }
            }
            (Polarisation::Memory, None) | (Polarisation::SelfPolarised, _) => {
                Operating::Impedance(z)
            }
        }
    }

    /// Feed the memory a voltage seen at an instant the relay's logic was not run (the
    /// event-driven clock skipped it): the memory is then what evaluating every instant
    /// would hold. No effect unless memory-polarised.
    #[inline]
    pub fn remember(&mut self, v: Complex64) {
        if self.polarisation == Polarisation::Memory
            && v.re.is_finite()
            && v.im.is_finite()
            && v.norm_sqr() >= self.memory_below_pu * self.memory_below_pu
        {
            self.memory = Some(v);
            self.low_since = None;
        }
    }

    /// How far the voltage at `v` is from the memory threshold, as a bound for skipping
    /// instants (a voltage whose magnitude is closer than this to `|v|` keeps the zones'
    /// polarisation): `+∞`
    /// when self-polarised; `0` below the threshold (memory in use: evaluate every instant).
    pub fn voltage_margin(&self, v: Complex64) -> f64 {
        match self.polarisation {
            Polarisation::SelfPolarised => f64::INFINITY,
            Polarisation::Memory => {
                let m = v.norm_sqr().sqrt() - self.memory_below_pu;
                if m > 0.0 {
                    m
                } else {
                    0.0
                }
            }
        }
    }

    /// The earliest time at which a step could change the relay's state while no
    /// membership changes (a scheme timer or a zone delay running out; `+∞`: none, `−∞`: the
    /// scheme reads every sample). Used by the network relays' event-driven observer; the
    /// clock (`ClockedRelay`), which can replay a rate scheme's samples, uses
    /// [`Relay::next_deadline_replaying`].
    pub fn next_deadline(&self) -> f64 {
        self.deadline_with(self.scheme.deadline())
    }

    /// [`Relay::next_deadline`] for a caller that, before any step [`Relay::reads_history`]
    /// at, replays the samples of the instants it skipped within [`Relay::history_s`]
    /// ([`Relay::replay_vi`]): a rate scheme (continuous, SCV) outside its supervised region
    /// with nothing pending then has only its reset timer as a deadline (docs/relay.md §5.1).
    pub fn next_deadline_replaying(&self) -> f64 {
        self.deadline_with(self.scheme.deadline_replaying())
    }

    fn deadline_with(&self, scheme: f64) -> f64 {
        // A scheme that looks at every instant (−∞) decides alone, the zones unasked.
        if scheme == f64::NEG_INFINITY {
            return scheme;
        }
        self.zones.iter().map(Zone::deadline).fold(scheme, f64::min)
    }

    /// How far before a step the scheme's rate estimates reach back, s (0: the scheme keeps
    /// no rate history).
    pub fn history_s(&self) -> f64 {
        self.scheme.history_s()
    }

    /// Would a step on `(v, i)` read the scheme's rate history (inside its supervised
    /// region, or not quiet)? Before such a step, a caller using
    /// [`Relay::next_deadline_replaying`] that skipped instants within [`Relay::history_s`]
    /// replays them.
    pub fn reads_history(&self, v: Complex64, i: Complex64) -> bool {
        let (z, _) = sample(v, i);
        self.scheme.reads_history(&self.regions.classify(z).1)
    }

    /// Rebuild the scheme's rate history from the samples `(t, V, I)` of the instants
    /// before the next step, in time order and covering [`Relay::history_s`]: the history is
    /// then the one stepping at every instant would hold (the rates reach no further back);
    /// nothing else changes.
    pub fn replay_vi(&mut self, samples: impl Iterator<Item = (f64, Complex64, Complex64)>) {
        self.scheme.replay(samples.map(|(t, v, i)| {
            let (z, vi) = sample(v, i);
            (t, z, vi)
        }));
    }

    /// A lower bound on the distance from `z` to every boundary the relay tests (blinder
    /// quadrilaterals, the blinder axis, the zones' circles): a measurement that stays within
    /// it of `z` changes no membership and no side.
    pub fn margin(&self, z: Complex64) -> f64 {
        self.zones
            .iter()
            .map(|zone| zone.margin(z))
            .fold(self.regions.margin(z), f64::min)
    }

    /// Reset the zones' latched trips, as a reclosing breaker does (its current was gone, so
    /// every zone has dropped out): each zone can trip again, after its full delay from its
    /// next pickup. The event log is kept.
    pub fn reset_trip_latches(&mut self) {
        for z in &mut self.zones {
            z.reset_trip();
        }
    }

    /// Is PSB asserted after the last step?
    pub fn psb(&self) -> bool {
        self.psb
    }

    /// The events so far.
    pub fn events(&self) -> &[RelayEvent] {
        &self.events
    }

    /// The outcome (with an empty `estimated` trajectory).
    pub fn finish(self) -> RelayOutcome {
        RelayOutcome::from_events(self.events, Vec::new())
    }
}

/// Run the relay on a positive-sequence phasor trace: one step per trace point with
/// `Z = V/I` ([`impedance`]). Lengths are truncated to the shortest slice.
pub fn run_phasors(
    settings: &RelaySettings,
    t: &[f64],
    v: &[Complex64],
    i: &[Complex64],
) -> RelayOutcome {
    let mut relay = Relay::new(settings);
    for ((&t, &v), &i) in t.iter().zip(v).zip(i) {
        relay.step_vi(t, v, i);
    }
    relay.finish()
}

/// Run the sampled front end and the relay on three-phase samples.
///
/// The front end expects `settings.samples_per_cycle` samples per nominal cycle; a record at
/// another rate is first resampled by linear interpolation (no anti-aliasing; at most
/// [`MAX_SAMPLES`](crate::frontend::MAX_SAMPLES) samples; a record more than
/// [`MAX_UPSAMPLING`] times coarser than the relay's rate gives an empty outcome). The relay
/// steps at every processing instant; the estimated impedance trajectory is returned in
/// [`RelayOutcome::estimated`].
pub fn run_samples(settings: &RelaySettings, rec: &SampledRecord) -> RelayOutcome {
    let mut fe = FrontEnd::new(settings, rec.t0_s);
    let dt = fe.dt_s();
    let resampled;
    let rec = if (rec.dt_s - dt).abs() <= 1e-9 * dt {
        rec
    } else {
        resampled = resample(rec, dt);
        &resampled
    };
    let n = rec.len();
    let (va, vb, vc) = (&rec.va[..n], &rec.vb[..n], &rec.vc[..n]);
    let (ia, ib, ic) = (&rec.ia[..n], &rec.ib[..n], &rec.ic[..n]);
    let interval = settings.processing_interval_samples.max(1) as usize;
    let mut estimated = Vec::with_capacity(n / interval + 1);
    let mut relay = Relay::new(settings);
    for k in 0..n {
        if let Some(m) = fe.push([va[k], vb[k], vc[k]], [ia[k], ib[k], ic[k]]) {
            let z = m.impedance();
            relay.step_vi(m.t_s, m.v1, m.i1);
            if let Some(z) = z {
                estimated.push((m.t_s, z));
            }
        }
    }
    RelayOutcome::from_events(relay.events, estimated)
}

/// `run_samples` refuses to interpolate a record more than this many times coarser than the
/// relay's sampling interval.
pub const MAX_UPSAMPLING: f64 = 1000.0;

/// Linear resampling of every channel to interval `dt` over the record's span.
fn resample(rec: &SampledRecord, dt: f64) -> SampledRecord {
    let n = rec.len();
    let mut out = SampledRecord {
        t0_s: rec.t0_s,
        dt_s: dt,
        ..SampledRecord::default()
    };
    let rates_ok = rec.dt_s.is_finite()
        && rec.dt_s > 0.0
        && dt.is_finite()
        && dt > 0.0
        && rec.dt_s / dt <= MAX_UPSAMPLING;
    if n == 0 || !rates_ok {
        return out;
    }
    let count = sample_count((n - 1) as f64 * rec.dt_s / dt);
    for (s, d) in rec.channels().into_iter().zip(out.channels_mut()) {
        d.reserve_exact(count);
        for k in 0..count {
            let x = k as f64 * dt / rec.dt_s;
            let j = (x.floor() as usize).min(n - 1);
            let f = x - j as f64;
            let next = s[(j + 1).min(n - 1)];
            d.push(s[j] + (next - s[j]) * f);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_reset_latch_lets_zone_1_trip_again_after_the_current_was_gone() {
        let s = RelaySettings::default();
        let fault = Complex64::from_polar(0.3, 84.29f64.to_radians());
        let run = |reset: bool| {
            let mut r = Relay::new(&s);
            r.step(0.0, Some(Complex64::new(1.5, 0.3)));
            r.step(0.1, Some(fault));
            r.step(0.15, None); // the breaker open: no current
            if reset {
                r.reset_trip_latches();
            }
            r.step(0.6, Some(fault)); // reclosed onto the fault
            r.finish().zone_trips
        };
        assert_eq!(run(false), [ZoneId::Z1]);
        assert_eq!(run(true), [ZoneId::Z1, ZoneId::Z1]);
    }

    #[test]
    fn memory_polarised_zone_1_trips_on_a_forward_bolted_fault_at_the_bus_only() {
        // Load at V = 1, I = 0.8∠−10°, then a bolted fault at the bus (V = 0) with the
        // current into the line (forward, lagging the memory by ~85°) or out of it.
        let loaded = |polarisation| {
            let mut r = Relay::new(&RelaySettings {
                polarisation,
                ..RelaySettings::default()
            });
            r.step_vi(
                0.0,
                Complex64::new(1.0, 0.0),
                Complex64::from_polar(0.8, -0.17),
            );
            r
        };
        let run = |polarisation, i_fault: Complex64| {
            let mut r = loaded(polarisation);
            r.step_vi(0.1, Complex64::default(), i_fault);
            r.step_vi(0.101, Complex64::new(0.0, 1e-4), i_fault);
            r.finish().zone_trips
        };
        let fwd = Complex64::from_polar(4.0, -85f64.to_radians());
        let rev = -fwd;
        assert_eq!(run(Polarisation::Memory, fwd), [ZoneId::Z1]);
        assert!(run(Polarisation::Memory, rev).is_empty());
        assert_eq!(run(Polarisation::SelfPolarised, rev), [ZoneId::Z1]);
        // After 10 cycles (0.2 s at 50 Hz) of low voltage the memory has expired: the zones
        // hold their state, so a reverse fault whose current has turned forward since (the
        // frozen memory no longer tells the direction) picks up nothing.
        let mut r = loaded(Polarisation::Memory);
        r.step_vi(0.1, Complex64::default(), rev);
        r.step_vi(0.299, Complex64::default(), rev);
        r.step_vi(0.301, Complex64::default(), fwd);
        let zone_events = r
            .events()
            .iter()
            .filter(|e| matches!(e.element, Element::Zone(_)))
            .count();
        assert_eq!(zone_events, 0, "{:?}", r.events());
        // Within the memory the same turn would have picked up zone 1.
        let mut r = loaded(Polarisation::Memory);
        r.step_vi(0.1, Complex64::default(), rev);
        r.step_vi(0.299, Complex64::default(), fwd);
        assert_eq!(r.finish().zone_trips, [ZoneId::Z1]);
        // No healthy voltage seen yet: no memory, no operation.
        let mut r = Relay::new(&RelaySettings {
            polarisation: Polarisation::Memory,
            ..RelaySettings::default()
        });
        r.step_vi(0.0, Complex64::default(), fwd);
        assert!(r.finish().zone_trips.is_empty());
    }

    #[test]
    fn outcome_summarises_events() {
        let e = |t: f64, el: &str, ev: &str| RelayEvent::from_names(t, el, ev).unwrap();
        let o = RelayOutcome::from_events(
            vec![
                e(0.1, "OUT", "entered"),
                e(0.2, "MID", "entered"),
                e(0.2, "PSB", "on"),
                e(0.3, "INN", "entered"),
                e(0.4, "OST", "trip"),
                e(0.5, "Z3", "trip"),
                e(0.6, "OST", "trip"),
            ],
            Vec::new(),
        );
        assert!(o.entered_outer && o.entered_middle && o.entered_inner && o.psb && o.ost);
        assert_eq!(o.ost_count, 2);
        assert_eq!(o.zone_trips, vec![ZoneId::Z3]);
        assert_eq!(o.first_trip_s, Some(0.4));
        let json = serde_json::to_value(&o).unwrap();
        assert!(json.get("estimated").is_none());
        assert_eq!(json["zone_trips"], serde_json::json!(["Z3"]));
        assert_eq!(json["events"][4]["element"], "OST");
    }
}
