//! gfmswing-relay: a numerical distance relay with power-swing detection.
//!
//! The relay depends on no model or simulation crate: it consumes time-stamped impedance
//! phasors or three-phase samples and a settings file, so the same code runs on quasi-static
//! traces, EMT waveforms and COMTRADE records. The equations and rules are collected in
//! `docs/relay.md`.
//!
//! * [`frontend`] — phasor convention, `Z = V/I`, recursive full-cycle DFT and cosine filter,
//!   positive sequence, and [`phasors_to_samples`] to synthesise three-phase samples.
//! * [`characteristic`] — mho and quadrilateral/blinder regions of the R-X plane.
//! * [`scheme`] — the power-swing schemes ([`SwingScheme`], chosen by `psb.scheme`): the
//!   paper's three-step blinders with ΔT_PSB timing, two-blinder concentric timing,
//!   continuous impedance-trajectory supervision, swing-centre-voltage rate; PSB and OST.
//! * zones (private) — directional mho zones with definite-time delays, blocked by PSB.
//! * [`event`] — the typed event log ([`Element`], [`EventKind`], [`RelayEvent`]).
//! * [`mod@relay`] — [`Relay`] steps scheme and zones and logs [`RelayEvent`]s;
//!   [`run_phasors`] and [`run_samples`] drive it over a record.
//! * [`clock`] — the relay as a device with its own clock ([`ClockedRelay`]): it looks at
//!   `k·relay.processing_interval_s`, fed by a continuous signal (the phasor engine's dense
//!   output), and skips the instants at which nothing can change (event-driven).
//! * [`mod@verdict`] — judge a [`RelayOutcome`] against the simulation's [`GroundTruth`].
//!
//! ```
//! use gfmswing_relay::{run_phasors, RelaySettings};
//! use num_complex::Complex64;
//!
//! // A bolted fault at 0.1 s, 0.3 pu along the line angle: inside zone 1.
//! let t = [0.0, 0.1, 0.1, 0.2];
//! let i = [Complex64::new(1.0, 0.0); 4];
//! let (load, fault) = (Complex64::new(1.5, 0.3), Complex64::from_polar(0.3, 84.29f64.to_radians()));
//! let v = [load, load, fault, fault];
//! let out = run_phasors(&RelaySettings::default(), &t, &v, &i);
//! assert_eq!(out.zone_trips, [gfmswing_relay::ZoneId::Z1]);
//! assert_eq!(out.first_trip_s, Some(0.1));
//! assert!(!out.psb);
//! ```

pub mod characteristic;
pub mod clock;
pub mod event;
pub mod frontend;
pub mod impedance;
pub mod relay;
pub mod scheme;
pub mod settings;
pub mod state;
pub mod verdict;
mod zones;

pub use characteristic::{
    blinder_resistance, mho_operates, Characteristic, Polarisation, ReachReading,
};
pub use clock::{ClockedRelay, Evaluation};
pub use event::{events_csv, Element, EventKind, Level, RelayEvent, ZoneId};
pub use frontend::{
    impedance, phasors_to_samples, positive_sequence, FrontEnd, Measurement, PhasorEstimator,
    SampledRecord,
};
pub use relay::{run_phasors, run_samples, Relay, RelayOutcome};
pub use scheme::{
    Concentric, Continuous, Obs, Regions, SchemeOutput, ScvRate, SwingScheme, ThreeStepBlinder,
};
pub use settings::{
    BlinderSettings, ConcentricSettings, ContinuousSettings, PhasorFilter, RelaySettings,
    SchemeKind, ScvRegion, ScvSettings, TripOn, ZoneSettings,
};
pub use state::{held_at, states_at, RelayState};
pub use verdict::{verdict, GroundTruth, Verdict};
