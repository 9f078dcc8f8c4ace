//! The relays of a network study as one observer of the engine (`gfmswing_netsim::Observer`,
//! docs/network.md N25): at each instant `k·processing_interval_s` every relay steps on its
//! end's bus voltage and the current into its branch (`Relay::step_vi`, the SMIB relay's
//! logic unchanged); a relay with `trips_breaker` that trips opens its end's breaker
//! `breaker_time_s` later, which the engine applies as a branch event. With `reclose_s` the
//! breaker recloses that long after opening, once: a trip after the reclosure opens it for
//! good.
//!
//! Event-driven evaluation (the default, [`Evaluation::EventDriven`]): a relay whose
//! impedance at an instant is within its margin of the impedance at the last instant it was
//! evaluated (`Relay::margin`: a lower bound on the distance to every boundary it tests),
//! with no timer running out before the instant (`Relay::next_deadline`), and, memory-
//! polarised, a voltage within its margin of the memory threshold (`Relay::voltage_margin`),
//! would change nothing there, so its logic is not run (its memory still sees the voltage); the result is the same event log as evaluating
//! every instant (tested), at a fraction of the cost.

use gfmswing_netsim::{Ends, Instants, NetEvent, Observer, Snapshot};
use gfmswing_network::{BranchEnd, Network};
use gfmswing_relay::{Evaluation, Relay, RelayEvent, RelayOutcome, RelaySettings};
use num_complex::Complex64;

use crate::placement::RelayAt;

/// The element name of breaker operations in `events.csv`.
pub const BREAKER: &str = "breaker";

/// One relay of a study: where, its settings, and whether it opens a breaker.
#[derive(Debug, Clone, PartialEq)]
pub struct NetRelay {
    pub at: RelayAt,
    pub settings: RelaySettings,
    pub trips_breaker: bool,
    pub breaker_time_s: f64,
    /// Dead time of a single-shot auto-reclosure (`None`: no reclosing).
    pub reclose_s: Option<f64>,
}

/// What one relay did.
#[derive(Debug, Clone, PartialEq)]
pub struct RelayReport {
    pub id: String,
    pub at: RelayAt,
    pub outcome: RelayOutcome,
    /// When its breaker first opened (the trip plus the breaker time), if it did.
    pub breaker_open_s: Option<f64>,
    /// Every breaker operation: `(t, "open" | "close")`, in time order.
    pub breaker_ops: Vec<(f64, &'static str)>,
    /// `(t, Z)` at each instant with a measurement, when recorded.
    pub measurements: Vec<(f64, Option<Complex64>)>,
}

struct Live {
    relay: Relay,
    branch: usize,
    end: usize,
    bus: usize,
    seen: usize,
    breaker_ops: Vec<(f64, &'static str)>,
    rearmed: bool,
    /// The measurement at the last evaluated instant, its margin and the relay's next
    /// deadline then (`None`: evaluate the next instant).
    reference: Option<(Option<Complex64>, f64, f64)>,
    /// The voltage at the last evaluated instant and its margin to the memory threshold
    /// (`Relay::voltage_margin`; `+∞` when self-polarised).
    v_reference: (Complex64, f64),
    measurements: Vec<(f64, Option<Complex64>)>,
}

/// The relays of a study on one clock.
pub struct NetRelays {
    spec: Vec<NetRelay>,
    live: Vec<Live>,
    interval_s: f64,
    record: bool,
    mode: Evaluation,
    evaluated: u64,
    skipped: u64,
    /// Each relay's `(V, I)` at the instant being processed.
    vi: Vec<(Complex64, Complex64)>,
    /// … and at the probes of a run (`PROBES` per relay).
    probe_vi: Vec<(Complex64, Complex64)>,
    /// The relays certified quiet over the step being processed.
    certified: Vec<bool>,
    /// Instants at which the network was looked at.
    looked: u64,
}

/// The probes of a step (`NetRelays::observe_span`).
const PROBES: usize = 5;
/// The fewest instants of a step for which the relays are certified from probes.
const MIN_RUN: u64 = 4;

impl NetRelays {
    /// The relays on `net`, looking every `interval_s`; `record`: keep every relay's
    /// measured impedance at every instant.
    pub fn new(
        net: &Network,
        relays: Vec<NetRelay>,
        interval_s: f64,
        record: bool,
    ) -> Result<NetRelays, String> {
        if !(interval_s > 0.0 && interval_s.is_finite()) {
            return Err(format!(
                "relay processing interval {interval_s} s must be > 0"
            ));
        }
        let bus_of = net.bus_index();
        let mut live = Vec::with_capacity(relays.len());
        for (n, r) in relays.iter().enumerate() {
            let id = r.at.id();
            if relays[..n].iter().any(|o| o.at == r.at) {
                return Err(format!("relay {id} is placed twice"));
            }
            let branch = net
                .branches
                .iter()
                .position(|b| b.id == r.at.branch)
                .ok_or_else(|| format!("relay {id}: no branch {} in the network", r.at.branch))?;
            if !(r.breaker_time_s >= 0.0 && r.breaker_time_s.is_finite()) {
                return Err(format!(
                    "relay {id}: breaker time {} s must be ≥ 0",
                    r.breaker_time_s
                ));
            }
            if let Some(d) = r.reclose_s.filter(|d| !(*d > 0.0 && d.is_finite())) {
                return Err(format!("relay {id}: reclose dead time {d} s must be > 0"));
            }
            live.push(Live {
                relay: Relay::new(&r.settings),
                branch,
                end: r.at.end_index(),
                bus: bus_of[&r.at.bus()],
                seen: 0,
                breaker_ops: Vec::new(),
                rearmed: false,
                reference: None,
                v_reference: (Complex64::default(), f64::INFINITY),
                measurements: Vec::new(),
            });
        }
        let relays_len = relays.len();
        Ok(NetRelays {
            spec: relays,
            live,
            interval_s,
            record,
            mode: Evaluation::EventDriven,
            evaluated: 0,
            skipped: 0,
            vi: vec![(Complex64::default(), Complex64::default()); relays_len],
            probe_vi: vec![(Complex64::default(), Complex64::default()); PROBES * relays_len],
            certified: vec![false; relays_len],
            looked: 0,
        })
    }

    /// Evaluate every instant, or only those at which something can change (the default).
    pub fn with_mode(mut self, mode: Evaluation) -> NetRelays {
        self.mode = mode;
        self
    }

    /// Relay steps run and skipped so far.
    pub fn counts(&self) -> (u64, u64) {
        (self.evaluated, self.skipped)
    }

    /// Instants at which the network was solved for the relays so far.
    pub fn instants_looked_at(&self) -> u64 {
        self.looked
    }

    /// Every relay's report, in the order placed.
    pub fn finish(self) -> Vec<RelayReport> {
        self.spec
            .into_iter()
            .zip(self.live)
            .map(|(s, l)| RelayReport {
                id: s.at.id(),
                at: s.at,
                outcome: l.relay.finish(),
                breaker_open_s: l.breaker_ops.iter().find(|o| o.1 == "open").map(|o| o.0),
                breaker_ops: l.breaker_ops,
                measurements: l.measurements,
            })
            .collect()
    }
}

impl Observer for NetRelays {
    fn interval_s(&self) -> f64 {
        self.interval_s
    }

    fn observe(&mut self, s: &Snapshot<'_>) -> Vec<NetEvent> {
        gather(&self.live, &mut self.vi, s);
        self.looked += 1;
        self.certified.fill(false);
        self.step_instant(s.t_s)
    }

    /// The instants of one step of the integration (docs/network-relays.md §6). Event-driven,
    /// the network is first looked at five probes spread over the step (its first and last
    /// instant and three between); a relay certified quiet over the whole step from them
    /// (`certify`) takes its instants without being stepped; the others are processed at
    /// every instant as by `observe`, on the probes' measurements where there is one. When
    /// every relay is certified the network is solved at the five probes only.
    fn observe_span(&mut self, span: &mut dyn Instants) -> (u64, Vec<NetEvent>) {
        let (first, end) = span.range();
        let nr = self.live.len();
        let mut probes = [u64::MAX; PROBES];
        self.certified.fill(false);
        if self.mode == Evaluation::EventDriven && !self.record && end >= first + MIN_RUN {
            let (a, b) = (first, end - 1);
            let n = b - a;
            probes = [a, a + n / 4, a + n / 2, a + 3 * n / 4, b];
            for (p, &k) in probes.iter().enumerate() {
                let (live, vi) = (&self.live, &mut self.probe_vi[p * nr..(p + 1) * nr]);
                if !span.look(k, &mut |s| gather(live, vi, s)) {
                    return (first, Vec::new());
                }
                self.looked += 1;
            }
            let t_b = span.time(b);
            for r in 0..nr {
                self.certified[r] = self.certify(r, t_b);
            }
            if self.certified.iter().all(|&c| c) {
                self.take_certified(end - first, PROBES - 1);
                return (end, Vec::new());
            }
        }
        for k in first..end {
            match probes.iter().position(|&p| p == k) {
                Some(p) => self
                    .vi
                    .copy_from_slice(&self.probe_vi[p * nr..(p + 1) * nr]),
                None => {
                    let (live, vi) = (&self.live, &mut self.vi);
                    if !span.look(k, &mut |s| gather(live, vi, s)) {
                        return (k, Vec::new());
                    }
                    self.looked += 1;
                }
            }
            let ev = self.step_instant(span.time(k));
            if !ev.is_empty() || k + 1 == end {
                // The certified relays took the instants up to this one; `vi` is its.
                self.probe_vi[..nr].copy_from_slice(&self.vi);
                self.take_certified(k + 1 - first, 0);
                return (k + 1, ev);
            }
        }
        (end, Vec::new())
    }
}

/// Each relay's `(V, I)` in `s`: its bus voltage and the current into its branch end.
fn gather(live: &[Live], vi: &mut [(Complex64, Complex64)], s: &Snapshot<'_>) {
    for (l, x) in live.iter().zip(vi.iter_mut()) {
        *x = (s.v_bus[l.bus], s.i_branch(l.branch, l.end));
    }
}

/// `Z = V/I` as the relays take it (non-finite: no measurement).
#[inline]
fn measured(v: Complex64, i: Complex64) -> Option<Complex64> {
    gfmswing_relay::impedance(v, i).filter(|z| z.re.is_finite() && z.im.is_finite())
}

/// The largest distance of the points `xs` from `x0` plus the largest between consecutive
/// ones (from `x0`): the certificate's `far + gap`.
fn far_plus_gap(x0: Complex64, xs: impl Iterator<Item = Complex64>) -> f64 {
    let (mut far, mut gap, mut prev) = (0.0_f64, 0.0_f64, x0);
    for x in xs {
        far = far.max((x - x0).norm());
        gap = gap.max((x - prev).norm());
        prev = x;
    }
    far + gap
}

impl NetRelays {
    /// Is relay `r` quiet at every instant of the step whose probes are in `probe_vi` and
    /// whose last instant is at `t_b`? It has a reference, no deadline and no reclosure
    /// falls in the step, and at the probes its impedance and, memory-polarised, its
    /// voltage keep `far + gap < margin` from the reference (the certificate of
    /// `gfmswing_relay::ClockedRelay`: `far` the largest distance of a probe from the
    /// reference, `gap` the largest between consecutive probes, the margin the relay's
    /// distance to its nearest boundary, or its voltage's to the memory threshold).
    fn certify(&self, r: usize, t_b: f64) -> bool {
        let l = &self.live[r];
        let nr = self.live.len();
        let rearm = match l.breaker_ops.as_slice() {
            [_, (t_close, "close")] => !l.rearmed && t_b >= *t_close,
            _ => false,
        };
        let Some((z_ref, margin, deadline)) = l.reference else {
            return false;
        };
        if rearm || t_b >= deadline - 1e-9 {
            return false;
        }
        let at = |p: usize| self.probe_vi[p * nr + r];
        let z_ok = match z_ref {
            None => (0..PROBES).all(|p| measured(at(p).0, at(p).1).is_none()),
            Some(zr) => {
                let mut zs = [Complex64::default(); PROBES];
                let all = zs
                    .iter_mut()
                    .enumerate()
                    .all(|(p, z)| measured(at(p).0, at(p).1).map(|m| *z = m).is_some());
                all && far_plus_gap(zr, zs.into_iter()) < margin
            }
        };
        let (v_ref, v_margin) = l.v_reference;
        z_ok && (v_margin == f64::INFINITY
            || far_plus_gap(v_ref, (0..PROBES).map(|p| at(p).0)) < v_margin)
    }

    /// The certified relays take `count` instants; the last one's voltage (at probe slot
    /// `p` of `probe_vi`) refreshes their memory, as when each is looked at.
    fn take_certified(&mut self, count: u64, p: usize) {
        let nr = self.live.len();
        for (r, l) in self.live.iter_mut().enumerate() {
            if self.certified[r] {
                l.relay.remember(self.probe_vi[p * nr + r].0);
                self.skipped += count;
            }
        }
    }

    /// Every relay at instant `t` on its measurements in `vi`; the events to schedule.
    fn step_instant(&mut self, t: f64) -> Vec<NetEvent> {
        let s_t = t;
        let mut out = Vec::new();
        for (((spec, l), &(v, i)), &certified) in self
            .spec
            .iter()
            .zip(self.live.iter_mut())
            .zip(&self.vi)
            .zip(&self.certified)
        {
            if certified {
                continue;
            }
            // The reclosure rearms the relay: its zones' trip latches reset.
            if let [_, (t_close, "close")] = l.breaker_ops.as_slice() {
                if !l.rearmed && s_t >= *t_close {
                    l.relay.reset_trip_latches();
                    l.rearmed = true;
                    l.reference = None;
                }
            }
            let z = measured(v, i);
            if self.record {
                l.measurements.push((s_t, z));
            }
            let quiet = self.mode == Evaluation::EventDriven
                && l.reference.is_some_and(|(z0, margin, deadline)| {
                    s_t < deadline - 1e-9
                        && match (z0, z) {
                            (None, None) => true,
                            (Some(a), Some(b)) => (b - a).norm_sqr() < margin * margin,
                            _ => false,
                        }
                        && (l.v_reference.1 == f64::INFINITY
                            || (v - l.v_reference.0).norm_sqr() < l.v_reference.1 * l.v_reference.1)
                });
            if quiet {
                // The memory sees every instant's voltage, as when every instant is evaluated.
                l.relay.remember(v);
                self.skipped += 1;
                continue;
            }
            self.evaluated += 1;
            l.relay.step_vi(s_t, v, i);
            l.v_reference = (v, l.relay.voltage_margin(v));
            let deadline = l.relay.next_deadline();
            l.reference = (deadline > f64::NEG_INFINITY)
                .then(|| (z, z.map_or(f64::INFINITY, |z| l.relay.margin(z)), deadline));
            let events: &[RelayEvent] = l.relay.events();
            let tripped = events[l.seen..].iter().any(RelayEvent::is_trip);
            l.seen = events.len();
            // A trip opens the breaker if it is closed and will stay so: before any
            // operation, or after the reclosure (whose time has come).
            let ops = &l.breaker_ops;
            let may_open = match ops.as_slice() {
                [] => true,
                [_, (t_close, "close")] => s_t >= *t_close,
                _ => false,
            };
            if tripped && spec.trips_breaker && may_open {
                let ends = match spec.at.end {
                    BranchEnd::From => Ends::From,
                    BranchEnd::To => Ends::To,
                };
                let t_open = s_t + spec.breaker_time_s;
                out.push(NetEvent::Branch {
                    t_s: t_open,
                    id: spec.at.branch.clone(),
                    ends,
                    close: false,
                });
                l.breaker_ops.push((t_open, "open"));
                if let (Some(dead), true) = (spec.reclose_s, l.breaker_ops.len() == 1) {
                    out.push(NetEvent::Branch {
                        t_s: t_open + dead,
                        id: spec.at.branch.clone(),
                        ends,
                        close: true,
                    });
                    l.breaker_ops.push((t_open + dead, "close"));
                }
            }
        }
        out
    }
}
