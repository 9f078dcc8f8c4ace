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
    seen: usize,
    breaker_ops: Vec<(f64, &'static str)>,
    rearmed: bool,
    measurements: Vec<(f64, Option<Complex64>)>,
}

/// What the quiet test of one relay reads at every instant (module docs), kept apart from
/// the relay itself so the test runs over contiguous data.
#[derive(Debug, Clone, Copy)]
struct Quiet {
    bus: usize,
    branch: usize,
    end: usize,
    /// The end's current in the present topology: `y_self·V[node] + y_other·V[other]`
    /// (no admittance at an open end).
    node: usize,
    other: usize,
    y_self: Complex64,
    y_other: Complex64,
    /// Whether the last evaluation left a reference (`false`: evaluate the next instant).
    armed: bool,
    /// The measurement at the last evaluated instant, the square of its margin and the
    /// relay's next deadline then.
    z0: Option<Complex64>,
    margin2: f64,
    deadline: f64,
    /// The voltage magnitude at the last evaluated instant and its margin to the memory
    /// threshold (`Relay::voltage_margin`; `+∞` when self-polarised).
    v0: f64,
    v_margin: f64,
    /// When the reclosure rearms the relay (`+∞`: not pending).
    rearm_at: f64,
    /// The voltage of the last quiet instant, for the relay's memory: given to it before its
    /// next evaluation (the memory keeps the last healthy voltage, and a quiet instant's is
    /// healthy), as remembering every quiet instant would.
    pending: Option<Complex64>,
    /// The same test without a division or a root ([`Quiet::holds_fast`]), when it applies:
    /// the margin's square shrunk by a millionth, and the squares of the voltage
    /// magnitudes between which the memory threshold keeps its side.
    fast: bool,
    k2: f64,
    v_lo2: f64,
    v_hi2: f64,
    /// For the fast test: `z0` (0 without one), and the time before which it can hold
    /// (`min(rearm_at, deadline − 1e-9)`; `−∞` where it does not apply).
    z0_fast: Complex64,
    until: f64,
}

impl Quiet {
    /// After an evaluation: the reference `z` and margin `m`, the voltage magnitude `v0` and
    /// its margin, the deadline; and whether the fast test applies (a reference, a finite
    /// margin not below a millionth of `|z|` — the two forms differ by a few ulp of `|z|`,
    /// far inside the margin's shrink of 5e-7 — and the measurable range out of its reach).
    fn set_reference(
        &mut self,
        z: Option<Complex64>,
        m: f64,
        v0: f64,
        v_margin: f64,
        deadline: f64,
    ) {
        self.deadline = deadline;
        self.armed = deadline > f64::NEG_INFINITY;
        self.z0 = z;
        self.margin2 = m * m;
        self.v0 = v0;
        self.v_margin = v_margin;
        self.fast = self.armed
            && z.is_some_and(|z| {
                let a = z.norm_sqr().sqrt();
                m.is_finite()
                    && m > 1e-6 * a
                    && a + m < 0.5 * gfmswing_relay::impedance::MAX_IMPEDANCE
            });
        self.k2 = self.margin2 * (1.0 - 1e-6);
        if v_margin == f64::INFINITY {
            (self.v_lo2, self.v_hi2) = (f64::NEG_INFINITY, f64::INFINITY);
        } else {
            let shrink = 1e-9 * (v0 + v_margin);
            let (lo, hi) = (v0 - v_margin + shrink, v0 + v_margin - shrink);
            self.v_lo2 = if lo > 0.0 { lo * lo } else { f64::NEG_INFINITY };
            self.v_hi2 = if hi > lo { hi * hi } else { f64::NEG_INFINITY };
        }
        self.z0_fast = z.unwrap_or_default();
        self.set_until();
    }

    /// [`Quiet::until`] after the reference or the rearming time changed.
    fn set_until(&mut self) {
        let until = self.rearm_at.min(self.deadline - 1e-9);
        self.until = if self.fast && !until.is_nan() {
            until
        } else {
            f64::NEG_INFINITY
        };
    }

    /// The relay's voltage and the current into its branch from every node's voltage.
    #[inline]
    fn vi(&self, nodes: &[Complex64]) -> (Complex64, Complex64) {
        (
            nodes[self.bus],
            self.y_self * nodes[self.node] + self.y_other * nodes[self.other],
        )
    }

    /// The end's current coupling in a new topology (`None`: the end is open).
    fn couple(&mut self, c: Option<gfmswing_netsim::EndCurrent>) {
        (self.node, self.other, self.y_self, self.y_other) = match c {
            Some(c) => (c.node, c.other, c.y_self, c.y_other),
            None => (
                self.bus,
                self.bus,
                Complex64::default(),
                Complex64::default(),
            ),
        };
    }

    /// [`Quiet::holds`] without a division or a root, for a relay with `fast`: the
    /// impedance within the (shrunk) margin as `|V − z0·I|² < m²·|I|²`, the voltage
    /// magnitude between its bounds as squares. Never quiet where `holds` is not (the
    /// shrinking covers the rounding of either form).
    /// (Evaluated whole, without branches; false where `fast` does not apply.)
    #[inline]
    fn holds_fast(&self, t: f64, v: Complex64, i: Complex64) -> bool {
        let w = v - self.z0_fast * i;
        let v2 = v.norm_sqr();
        (t < self.until)
            & (w.norm_sqr() < self.k2 * i.norm_sqr())
            & (v2 > self.v_lo2)
            & (v2 < self.v_hi2)
    }

    /// Whether nothing can change at this instant: no rearming, no deadline, the
    /// measurement within the margin of the reference, the voltage magnitude on its side.
    #[inline]
    fn holds(&self, t: f64, z: Option<Complex64>, v: Complex64) -> bool {
        self.armed
            && t < self.rearm_at
            && t < self.deadline - 1e-9
            && match (self.z0, z) {
                (None, None) => true,
                (Some(a), Some(b)) => (b - a).norm_sqr() < self.margin2,
                _ => false,
            }
            && (self.v_margin == f64::INFINITY
                || (v.norm_sqr().sqrt() - self.v0).abs() < self.v_margin)
    }
}

/// The relays of a study on one clock.
pub struct NetRelays {
    spec: Vec<NetRelay>,
    live: Vec<Live>,
    quiet: Vec<Quiet>,
    interval_s: f64,
    record: bool,
    mode: Evaluation,
    evaluated: u64,
    skipped: u64,
    /// The topology the relays' couplings are of (`Snapshot::network_id`).
    topology: Option<u64>,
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
        let mut quiet = Vec::with_capacity(relays.len());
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
                seen: 0,
                breaker_ops: Vec::new(),
                rearmed: false,
                measurements: Vec::new(),
            });
            let bus = bus_of[&r.at.bus()];
            quiet.push(Quiet {
                bus,
                branch,
                end: r.at.end_index(),
                node: bus,
                other: bus,
                y_self: Complex64::default(),
                y_other: Complex64::default(),
                armed: false,
                z0: None,
                margin2: 0.0,
                deadline: f64::NEG_INFINITY,
                v0: 0.0,
                v_margin: f64::INFINITY,
                rearm_at: f64::INFINITY,
                pending: None,
                fast: false,
                k2: 0.0,
                v_lo2: 0.0,
                v_hi2: 0.0,
                z0_fast: Complex64::default(),
                until: f64::NEG_INFINITY,
            });
        }
        Ok(NetRelays {
            spec: relays,
            live,
            quiet,
            interval_s,
            record,
            mode: Evaluation::EventDriven,
            evaluated: 0,
            skipped: 0,
            topology: None,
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

impl NetRelays {
    /// Evaluate relay `r` at `s` on its `v`, `i`; the breaker events it schedules go to
    /// `out`. (Kept out of the quiet tests' loop.)
    #[inline(never)]
    fn evaluate(
        &mut self,
        r: usize,
        s: &Snapshot<'_>,
        v: Complex64,
        i: Complex64,
        out: &mut Vec<NetEvent>,
    ) {
        let q = &mut self.quiet[r];
        let z = measured(v, i);
        self.evaluated += 1;
        let (spec, l) = (&self.spec[r], &mut self.live[r]);
        // The reclosure rearms the relay: its zones' trip latches reset.
        if let [_, (t_close, "close")] = l.breaker_ops.as_slice() {
            if !l.rearmed && s.t_s >= *t_close {
                l.relay.reset_trip_latches();
                l.rearmed = true;
                q.rearm_at = f64::INFINITY;
            }
        }
        // The memory has seen every quiet instant's voltage, as when every instant is
        // evaluated.
        if let Some(vq) = q.pending.take() {
            l.relay.remember(vq);
        }
        l.relay.step_vi(s.t_s, v, i);
        q.set_reference(
            z,
            z.map_or(f64::INFINITY, |z| l.relay.margin(z)),
            v.norm_sqr().sqrt(),
            l.relay.voltage_margin(v),
            l.relay.next_deadline(),
        );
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
                q.rearm_at = t_open + dead;
                q.set_until();
            }
        }
    }
}

impl Observer for NetRelays {
    fn interval_s(&self) -> f64 {
        self.interval_s
    }

    fn observe(&mut self, s: &Snapshot<'_>) -> Vec<NetEvent> {
        let mut out = Vec::new();
        let event_driven = self.mode == Evaluation::EventDriven;
        let nodes = s.all_nodes();
        if self.topology != Some(s.network_id()) {
            for q in &mut self.quiet {
                q.couple(s.end_current(q.branch, q.end));
            }
            self.topology = Some(s.network_id());
        }
        let t = s.t_s;
        for r in 0..self.quiet.len() {
            let q = &mut self.quiet[r];
            let (v, i) = q.vi(nodes);
            if self.record {
                self.live[r].measurements.push((t, measured(v, i)));
            }
            if event_driven && (q.holds_fast(t, v, i) || (!q.fast && q.holds(t, measured(v, i), v)))
            {
                q.pending = Some(v);
                self.skipped += 1;
                continue;
            }
            self.evaluate(r, s, v, i, &mut out);
        }
        out
    }
}

/// The apparent impedance, when it is finite.
#[inline]
fn measured(v: Complex64, i: Complex64) -> Option<Complex64> {
    gfmswing_relay::impedance(v, i).filter(|z| z.re.is_finite() && z.im.is_finite())
}
