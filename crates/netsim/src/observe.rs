//! Observers of a network run (docs/network.md N25): a device with its own clock — a relay,
//! a recorder — that looks at the network at `k·interval_s` and may schedule events (a
//! breaker opening after its operating time). The engine stops the integration at the
//! earliest scheduled event and goes on in the new topology, so an observer closes the loop.

use gfmswing_network::BranchId;
use num_complex::Complex64;

use crate::event::NetEvent;

/// What an observer sees at one of its instants.
#[derive(Debug, Clone, Copy)]
pub struct Snapshot<'a> {
    pub t_s: f64,
    /// Bus voltages (the network's bus order), pu.
    pub v_bus: &'a [Complex64],
    /// Every node's voltage (buses first, then fault points and open ends).
    pub(crate) v_node: &'a [Complex64],
    /// How each branch end's current follows from the node voltages.
    pub(crate) ends: &'a [[Option<crate::grid::EndCurrent>; 2]],
    /// Per branch, whether each end is closed.
    pub closed: &'a [[bool; 2]],
    /// The branch ids, in the network's order.
    pub branch_ids: &'a [BranchId],
    /// Bus index of each branch's `[from, to]` bus.
    pub branch_buses: &'a [[usize; 2]],
}

impl Snapshot<'_> {
    /// The current into branch `k` (the network's order) at end `end` (0: from, 1: to), pu
    /// on the system base; 0 at an open end (the breaker is on the branch side of the bus
    /// and its VT).
    #[inline]
    pub fn i_branch(&self, k: usize, end: usize) -> Complex64 {
        self.ends[k][end].map_or(Complex64::default(), |c| c.current(self.v_node))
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
