//! gfmswing-netrelay: distance relays at the ends of a network's branches (issue 19;
//! docs/network-relays.md).
//!
//! * [`placement`] — where a relay sits ([`RelayAt`]: one end of a branch, looking into
//!   it), its id `FROM-TO#CKT`, and `all_lines`.
//! * [`rules`] — settings by rule from the protected line and its neighbours (zone reaches,
//!   blinders, ΔT_PSB), each rule named, overridable.
//! * [`sources`] — the two-source equivalent behind a relay's line (Thevenin impedances at
//!   its ends from the network with its loads and generators), for ΔT_PSB.
//! * [`observer`] — the relays as one observer of the network engine
//!   (`gfmswing_netsim::Observer`): each looks at its end's bus voltage and the current into
//!   the branch on its own clock, and a trip opens that end's breaker after the breaker time.
//! * [`verdict`] — ground truth per relay (own-line fault, fault elsewhere, stable swing,
//!   loss of synchronism with the electrical centre) and the numbered verdict rules.

pub mod observer;
pub mod placement;
pub mod rules;
pub mod sources;
pub mod verdict;

pub use observer::{NetRelay, NetRelays, RelayReport, BREAKER};
pub use placement::{all_lines, end_power, RelayAt};
pub use rules::{Rules, SetBy};
pub use sources::Sources;
pub use verdict::{electrical_centre, net_verdict, FaultWindow, NetTruth, NetVerdict};
