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
//! polarised, a voltage magnitude within its margin of the one there
//! (`Relay::voltage_margin`: the threshold is on the magnitude, so a phasor that turns as the
//! network's frequency drifts keeps its side), would change nothing there, so its logic is
//! not run (its memory still sees the voltage); the result is the same event log as
//! evaluating every instant (tested), at a fraction of the cost.

use gfmswing_netsim::{Ends, NetEvent, Observer, Snapshot};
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
}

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
        Ok(NetRelays {
            spec: relays,
            live,
            interval_s,
            record,
            mode: Evaluation::EventDriven,
            evaluated: 0,
            skipped: 0,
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
        let mut out = Vec::new();
        for (spec, l) in self.spec.iter().zip(self.live.iter_mut()) {
            // The reclosure rearms the relay: its zones' trip latches reset.
            if let [_, (t_close, "close")] = l.breaker_ops.as_slice() {
                if !l.rearmed && s.t_s >= *t_close {
                    l.relay.reset_trip_latches();
                    l.rearmed = true;
                    l.reference = None;
                }
            }
            let v = s.v_bus[l.bus];
            let i = s.i_branch(l.branch, l.end);
            let z =
                gfmswing_relay::impedance(v, i).filter(|z| z.re.is_finite() && z.im.is_finite());
            if self.record {
                l.measurements.push((s.t_s, z));
            }
            let quiet = self.mode == Evaluation::EventDriven
                && l.reference.is_some_and(|(z0, margin, deadline)| {
                    s.t_s < deadline - 1e-9
                        && match (z0, z) {
                            (None, None) => true,
                            (Some(a), Some(b)) => (b - a).norm_sqr() < margin * margin,
                            _ => false,
                        }
                        && (l.v_reference.1 == f64::INFINITY
                            || (v.norm_sqr().sqrt() - l.v_reference.0.norm_sqr().sqrt()).abs()
                                < l.v_reference.1)
                });
            if quiet {
                // The memory sees every instant's voltage, as when every instant is evaluated.
                l.relay.remember(v);
                self.skipped += 1;
                continue;
            }
            self.evaluated += 1;
            l.relay.step_vi(s.t_s, v, i);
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
                [_, (t_close, "close")] => s.t_s >= *t_close,
                _ => false,
            };
            if tripped && spec.trips_breaker && may_open {
                let ends = match spec.at.end {
                    BranchEnd::From => Ends::From,
                    BranchEnd::To => Ends::To,
                };
                let t_open = s.t_s + spec.breaker_time_s;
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
