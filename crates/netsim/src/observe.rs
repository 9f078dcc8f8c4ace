//! Observers of a network run (docs/network.md N25): a device with its own clock — a relay,
//! a recorder — that looks at the network at `k·interval_s` and may schedule events (a
//! breaker opening after its operating time). The engine stops the integration at the
//! earliest scheduled event and goes on in the new topology, so an observer closes the loop.

use std::cell::{Cell, OnceCell};

use gfmswing_network::BranchId;
use num_complex::Complex64;

use crate::event::NetEvent;
use crate::grid::{EndCurrent, Reduced};

/// What an observer sees at one of its instants. The network's voltages are computed when
/// asked for (a node's from `Z_NP` alone when the reduction keeps it, else every node's at
/// once by one solve): an observer pays only for what it reads.
#[derive(Clone)]
pub struct Snapshot<'a> {
    pub t_s: f64,
    red: &'a Reduced,
    i_port: &'a [Complex64],
    n_bus: usize,
    /// Every node's voltage, once solved (networks whose `Z_NP` is not kept).
    solved: OnceCell<Vec<Complex64>>,
    /// Per branch, whether each end is closed.
    pub closed: &'a [[bool; 2]],
    /// The branch ids, in the network's order.
    pub branch_ids: &'a [BranchId],
    /// Bus index of each branch's `[from, to]` bus.
    pub branch_buses: &'a [[usize; 2]],
}

thread_local! {
    /// The node-voltage buffers of the last snapshot on this thread, reused by the next
    /// (an observer looks at every instant: one allocation per run, not per instant).
    static SPARE_NODES: Cell<Vec<Complex64>> = const { Cell::new(Vec::new()) };
    static SPARE_SCRATCH: Cell<Vec<f64>> = const { Cell::new(Vec::new()) };
}

impl Drop for Snapshot<'_> {
    fn drop(&mut self) {
        if let Some(v) = self.solved.take() {
            SPARE_NODES.set(v);
        }
    }
}

impl<'a> Snapshot<'a> {
    pub(crate) fn new(
        t_s: f64,
        red: &'a Reduced,
        i_port: &'a [Complex64],
        n_bus: usize,
        closed: &'a [[bool; 2]],
        branch_ids: &'a [BranchId],
        branch_buses: &'a [[usize; 2]],
    ) -> Snapshot<'a> {
        Snapshot {
            t_s,
            red,
            i_port,
            n_bus,
            solved: OnceCell::new(),
            closed,
            branch_ids,
            branch_buses,
        }
    }

    /// Node `n`'s voltage (buses first, in the network's order, then fault points and open
    /// ends), pu.
    #[inline]
    pub fn v_node(&self, n: usize) -> Complex64 {
        if let Some(v) = self.solved.get() {
            return v[n];
        }
        match self.red.node_voltage(n, self.i_port) {
            Some(v) => v,
            None => self.all_nodes()[n],
        }
    }

    /// Every node's voltage, solved once for this instant (cheaper than node by node when
    /// most nodes are wanted; the same values to the bit).
    pub fn all_nodes(&self) -> &[Complex64] {
        self.solved.get_or_init(|| {
            let mut v = SPARE_NODES.take();
            let mut scratch = SPARE_SCRATCH.take();
            self.red
                .node_voltages_into(self.i_port, &mut v, &mut scratch);
            SPARE_SCRATCH.set(scratch);
            v
        })
    }

    /// Bus `b`'s voltage (the network's bus order), pu.
    #[inline]
    pub fn v_bus(&self, b: usize) -> Complex64 {
        self.v_node(b)
    }

    /// Every bus voltage, in the network's order, pu.
    pub fn v_buses(&self) -> Vec<Complex64> {
        (0..self.n_bus).map(|b| self.v_node(b)).collect()
    }

    /// The current into branch `k` (the network's order) at end `end` (0: from, 1: to), pu
    /// on the system base; 0 at an open end (the breaker is on the branch side of the bus
    /// and its VT).
    #[inline]
    pub fn i_branch(&self, k: usize, end: usize) -> Complex64 {
        self.red.ends[k][end].map_or(Complex64::default(), |c| {
            c.y_self * self.v_node(c.node) + c.y_other * self.v_node(c.other)
        })
    }

    /// Which network solution this instant belongs to: the same between two instants of
    /// one segment of the run (no event between them), different after any event.
    #[inline]
    pub fn network_id(&self) -> u64 {
        self.red.id
    }

    /// How the current into branch `k` at end `end` follows from the node voltages
    /// (`None`: the end is open), fixed while [`Snapshot::network_id`] is.
    #[inline]
    pub fn end_current(&self, k: usize, end: usize) -> Option<EndCurrent> {
        self.red.ends[k][end]
    }
}

/// The observer's instants `range().0 .. range().1` within one step of the integration,
/// over which the network moves smoothly (no event inside): the engine solves the network at
/// an instant only when the observer looks at it.
pub trait Instants {
    /// The instants' indices on the observer's clock, `first..end`.
    fn range(&self) -> (u64, u64);
    /// The time of instant `k`, s.
    fn time(&self, k: u64) -> f64;
    /// Look at instant `k` of the range: `f` gets its snapshot. False (and `f` not called)
    /// outside the range or when the network cannot be solved there (the run stops).
    fn look(&mut self, k: u64, f: &mut dyn FnMut(&Snapshot<'_>)) -> bool;
}

/// A device that looks at the network at `k·interval_s` (k = 0, 1, …). At an instant that
/// coincides with an event the observer sees the network after the event.
pub trait Observer {
    /// The observer's clock, s (> 0).
    fn interval_s(&self) -> f64;
    /// Look at one instant; return the events to schedule, each at or after `snap.t_s`.
    fn observe(&mut self, snap: &Snapshot<'_>) -> Vec<NetEvent>;
    /// Take the instants of one integration step, in order, and return the first instant
    /// not taken and the events scheduled by the last one taken (an observer stops at the
    /// first instant that schedules events: the engine may have to cut the step there). An
    /// observer may take instants without looking at them when it can tell that nothing
    /// would change there. By default every instant is looked at with
    /// [`Observer::observe`].
    fn observe_span(&mut self, span: &mut dyn Instants) -> (u64, Vec<NetEvent>) {
        let (first, end) = span.range();
        for k in first..end {
            let mut ev = Vec::new();
            if !span.look(k, &mut |s| ev = self.observe(s)) {
                return (k, Vec::new());
            }
            if !ev.is_empty() {
                return (k + 1, ev);
            }
        }
        (end, Vec::new())
    }
}
