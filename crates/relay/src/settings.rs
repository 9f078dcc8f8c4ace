//! Relay settings: every field declared once (path, unit, default, range, meaning).
//! Defaults are the paper's Table I (docs/equations.md §2.1; docs/relay.md §7).

use gfmswing_params::{Choice, ConfigError, Kind, Param, Resolved, Schema};
use serde::Serialize;

use crate::characteristic::{Characteristic, Polarisation, ReachReading};
use crate::event::{Level, ZoneId};

/// One distance zone (directional mho).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ZoneSettings {
    pub zone: ZoneId,
    pub enabled: bool,
    pub reach_pu: f64,
    pub angle_deg: f64,
    pub delay_s: f64,
    /// Blocked while PSB is asserted.
    pub blocked_by_psb: bool,
}

gfmswing_params::declare! {
    ZoneSettings at {
        enabled: Kind::Bool, "-", "zone in service";
        reach_pu: Kind::positive(100.0), "pu", "mho reach (circle diameter) along the characteristic angle; Table I: 80/120/200 % of Z_l";
        angle_deg: Kind::float(0.0, 90.0), "deg", "mho characteristic (maximum torque) angle; Table I: the line angle";
        delay_s: Kind::float(0.0, 100.0), "s", "zone time delay (TD1–TD3)";
        blocked_by_psb: Kind::Bool, "-", "PSB blocks this zone (the paper blocks all three)";
    }
}

gfmswing_params::declare! {
    BlinderSettings at {
        right_pu: Kind::float(-100.0, 100.0), "pu", "right blinder R-axis intercept (RGT)";
        left_pu: Kind::float(-100.0, 100.0), "pu", "left blinder R-axis intercept (LFT)";
        forward_pu: Kind::float(-100.0, 100.0), "pu", "forward reach (FWD)";
        reverse_pu: Kind::float(-100.0, 100.0), "pu", "reverse reach (REV)";
    }
}

impl BlinderSettings {
    /// A Table I blinder: symmetric about the X axis (left = −right).
    pub const fn table_one(right_pu: f64, forward_pu: f64, reverse_pu: f64) -> BlinderSettings {
        BlinderSettings {
            right_pu,
            left_pu: -right_pu,
            forward_pu,
            reverse_pu,
        }
    }
}

impl ZoneSettings {
    /// A Table I zone: in service, along the line angle, blocked by PSB.
    pub const fn table_one(zone: ZoneId, reach_pu: f64, delay_s: f64) -> ZoneSettings {
        ZoneSettings {
            zone,
            enabled: true,
            reach_pu,
            angle_deg: 84.29,
            delay_s,
            blocked_by_psb: true,
        }
    }

    pub fn characteristic(&self) -> Characteristic {
        Characteristic::mho(self.reach_pu, self.angle_deg)
    }
}

/// One blinder quadrilateral of the three-step scheme.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BlinderSettings {
    pub right_pu: f64,
    pub left_pu: f64,
    pub forward_pu: f64,
    pub reverse_pu: f64,
}

/// Which front end turns signals into impedance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PhasorFilter {
    /// Full-cycle DFT (recursive).
    Dft,
    /// Cosine filter (full-cycle cosine correlation, quarter-cycle delayed for quadrature).
    Cosine,
}

impl Choice for PhasorFilter {
    const NAMES: &'static [&'static str] = &["dft", "cosine"];
    fn name(self) -> &'static str {
        match self {
            PhasorFilter::Dft => "dft",
            PhasorFilter::Cosine => "cosine",
        }
    }
    fn parse(s: &str) -> Option<PhasorFilter> {
        [PhasorFilter::Dft, PhasorFilter::Cosine]
            .into_iter()
            .find(|f| f.name() == s)
    }
}

/// When the out-of-step trip is issued.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TripOn {
    /// After the trajectory leaves the inner blinder on the far side (default).
    WayOut,
    /// As soon as the trajectory crosses the blinder axis inside the inner blinder.
    WayIn,
}

impl Choice for TripOn {
    const NAMES: &'static [&'static str] = &["way_out", "way_in"];
    fn name(self) -> &'static str {
        match self {
            TripOn::WayOut => "way_out",
            TripOn::WayIn => "way_in",
        }
    }
    fn parse(s: &str) -> Option<TripOn> {
        [TripOn::WayOut, TripOn::WayIn]
            .into_iter()
            .find(|t| t.name() == s)
    }
}

impl TripOn {
    /// As a person reads it (`way out`).
    pub fn label(self) -> &'static str {
        match self {
            TripOn::WayOut => "way out",
            TripOn::WayIn => "way in",
        }
    }
}

/// [`TripOn::label`].
impl std::fmt::Display for TripOn {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.label())
    }
}

/// Which power-swing scheme runs (`psb.scheme`; docs/relay.md §4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SchemeKind {
    /// Three-step resistive blinders with ΔT_PSB timing (the paper's scheme).
    ThreeStep,
    /// Two concentric characteristics with blocking and tripping timers.
    Concentric,
    /// Continuous impedance-trajectory supervision inside a swing polygon.
    Continuous,
    /// Swing-centre-voltage rate of change.
    Scv,
}

impl SchemeKind {
    pub const ALL: [SchemeKind; 4] = [
        SchemeKind::ThreeStep,
        SchemeKind::Concentric,
        SchemeKind::Continuous,
        SchemeKind::Scv,
    ];
    pub fn name(self) -> &'static str {
        match self {
            SchemeKind::ThreeStep => "three_step",
            SchemeKind::Concentric => "concentric",
            SchemeKind::Continuous => "continuous",
            SchemeKind::Scv => "scv",
        }
    }
    pub fn parse(s: &str) -> Option<SchemeKind> {
        SchemeKind::ALL.into_iter().find(|k| k.name() == s)
    }
    /// As a person reads it (`three-step blinders`).
    pub fn label(self) -> &'static str {
        match self {
            SchemeKind::ThreeStep => "three-step blinders",
            SchemeKind::Concentric => "concentric blinders",
            SchemeKind::Continuous => "continuous supervision",
            SchemeKind::Scv => "swing-centre voltage",
        }
    }
}

impl Choice for SchemeKind {
    const NAMES: &'static [&'static str] = &["three_step", "concentric", "continuous", "scv"];
    fn name(self) -> &'static str {
        SchemeKind::name(self)
    }
    fn parse(s: &str) -> Option<SchemeKind> {
        SchemeKind::parse(s)
    }
}

/// Names of the blinder levels a scheme may use as a characteristic (index 0, 1, 2).
pub const LEVEL_CHOICES: &[&str] = <Level as Choice>::NAMES;

/// Where the SCV scheme's detectors run (`scv.region`): inside one blinder level, or
/// everywhere (`none`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ScvRegion {
    Inside(Level),
    Everywhere,
}

impl ScvRegion {
    /// The supervising blinder level (`None`: everywhere).
    pub fn level(self) -> Option<Level> {
        match self {
            ScvRegion::Inside(level) => Some(level),
            ScvRegion::Everywhere => None,
        }
    }
}

impl Choice for ScvRegion {
    const NAMES: &'static [&'static str] = &["outer", "middle", "inner", "none"];
    fn name(self) -> &'static str {
        match self {
            ScvRegion::Inside(level) => level.name(),
            ScvRegion::Everywhere => "none",
        }
    }
    fn parse(s: &str) -> Option<ScvRegion> {
        match s {
            "none" => Some(ScvRegion::Everywhere),
            _ => Level::parse(s).map(ScvRegion::Inside),
        }
    }
}

/// A blinder level serialized as its index (0 outer, 1 middle, 2 inner).
fn level_index<S: serde::Serializer>(level: &Level, s: S) -> Result<S::Ok, S::Error> {
    level.index().serialize(s)
}

/// An SCV region serialized as its level's index, or `null` (everywhere).
fn region_index<S: serde::Serializer>(region: &ScvRegion, s: S) -> Result<S::Ok, S::Error> {
    region.level().map(Level::index).serialize(s)
}

/// Two-blinder concentric timing scheme (docs/relay.md §4.2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ConcentricSettings {
    /// Outer characteristic: blinder level OUT, MID or INN (serialized as its index 0, 1, 2).
    #[serde(serialize_with = "level_index")]
    pub outer: Level,
    /// Inner characteristic (strictly inside the outer one).
    #[serde(serialize_with = "level_index")]
    pub inner: Level,
    /// Blocking timer: minimum dwell between the two characteristics that declares a swing.
    pub block_delay_cycles: f64,
    /// Tripping timer: minimum dwell that arms the out-of-step trip.
    pub trip_delay_cycles: f64,
    /// PSB drops when the trajectory has stayed inside the inner characteristic this long
    /// (0: never).
    pub unblock_s: f64,
    /// Pole slips counted before the out-of-step trip.
    pub slips_to_trip: u32,
    /// The slip count resets when the trajectory stays outside the outer characteristic this
    /// long.
    pub count_reset_s: f64,
}

impl ConcentricSettings {
    /// Its table in a settings file.
    pub const TABLE: &'static str = "concentric";
}

impl Default for ConcentricSettings {
    fn default() -> Self {
        ConcentricSettings {
            outer: Level::Outer,
            inner: Level::Middle,
            block_delay_cycles: 2.0,
            trip_delay_cycles: 2.0,
            unblock_s: 1.0,
            slips_to_trip: 1,
            count_reset_s: 5.0,
        }
    }
}

gfmswing_params::declare! {
    ConcentricSettings at {
        outer: Kind::Choice(LEVEL_CHOICES), "-", "concentric scheme: blinder quadrilateral used as the outer characteristic";
        inner: Kind::Choice(LEVEL_CHOICES), "-", "concentric scheme: blinder quadrilateral used as the inner characteristic (inside the outer)";
        block_delay_cycles: Kind::positive(100.0), "cycles", "blocking timer: dwell between the characteristics that declares a swing (PSB)";
        trip_delay_cycles: Kind::positive(100.0), "cycles", "tripping timer: dwell between the characteristics that arms the out-of-step trip";
        unblock_s: Kind::float(0.0, 100.0), "s", "PSB drops after the trajectory has stayed this long inside the inner characteristic (0: never)";
        slips_to_trip: Kind::Int { min: 1, max: 20 }, "-", "pole slips counted before the out-of-step trip";
        count_reset_s: Kind::positive(1000.0), "s", "the slip count resets after the trajectory has stayed this long outside the outer characteristic";
    }
}

/// Continuous impedance-trajectory scheme (docs/relay.md §4.3).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ContinuousSettings {
    /// Swing polygon: blinder level OUT, MID or INN (serialized as its index 0, 1, 2).
    #[serde(serialize_with = "level_index")]
    pub polygon: Level,
    /// Window over which ΔZ/Δt is estimated.
    pub window_cycles: f64,
    /// Slowest |ΔZ/Δt| that counts as moving.
    pub min_rate_pu_s: f64,
    /// Fastest |ΔZ/Δt| a swing can have; above it the change is a jump (a fault).
    pub max_rate_pu_s: f64,
    /// Largest ratio between successive rates (smoothness); a larger change is a jump.
    pub smooth_ratio: f64,
    /// Continuity, monotony and smoothness must hold this long to declare a swing.
    pub detect_cycles: f64,
}

impl ContinuousSettings {
    /// Its table in a settings file.
    pub const TABLE: &'static str = "continuous";
}

impl Default for ContinuousSettings {
    fn default() -> Self {
        ContinuousSettings {
            polygon: Level::Outer,
            window_cycles: 0.25,
            min_rate_pu_s: 0.2,
            max_rate_pu_s: 20.0,
            smooth_ratio: 3.0,
            detect_cycles: 1.0,
        }
    }
}

gfmswing_params::declare! {
    ContinuousSettings at {
        polygon: Kind::Choice(LEVEL_CHOICES), "-", "continuous scheme: blinder quadrilateral used as the swing polygon";
        window_cycles: Kind::positive(10.0), "cycles", "window over which ΔZ/Δt is estimated";
        min_rate_pu_s: Kind::positive(1e3), "pu/s", "slowest |ΔZ/Δt| that counts as a moving trajectory";
        max_rate_pu_s: Kind::positive(1e5), "pu/s", "fastest |ΔZ/Δt| of a swing; faster is a jump (fault)";
        smooth_ratio: Kind::Float { min: 1.0, max: 100.0, min_exclusive: true, max_exclusive: false }, "-", "largest ratio of successive |ΔZ/Δt| (one window apart) of a smooth trajectory; larger is a jump";
        detect_cycles: Kind::positive(100.0), "cycles", "continuity, monotony and smoothness must hold this long inside the polygon to declare a swing";
    }
}

/// Swing-centre-voltage rate-of-change scheme (docs/relay.md §4.4).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ScvSettings {
    /// Supervising region: a blinder level, or everywhere (serialized as the level's index
    /// 0, 1, 2, or `null`).
    #[serde(serialize_with = "region_index")]
    pub region: ScvRegion,
    /// Window over which dSCV/dt is estimated.
    pub window_cycles: f64,
    pub slow_rate_pu_s: f64,
    pub slow_dwell_cycles: f64,
    pub fast_rate_pu_s: f64,
    pub fast_dwell_cycles: f64,
    /// Fastest |dSCV/dt| a swing can have; above it the change is a fault.
    pub max_rate_pu_s: f64,
    /// PSB drops when |dSCV/dt| has stayed below the slow threshold this long.
    pub reset_s: f64,
}

impl ScvSettings {
    /// Its table in a settings file.
    pub const TABLE: &'static str = "scv";
}

impl Default for ScvSettings {
    fn default() -> Self {
        ScvSettings {
            region: ScvRegion::Inside(Level::Outer),
            window_cycles: 1.0,
            slow_rate_pu_s: 0.1,
            slow_dwell_cycles: 5.0,
            fast_rate_pu_s: 0.5,
            fast_dwell_cycles: 2.0,
            max_rate_pu_s: 10.0,
            reset_s: 0.5,
        }
    }
}

gfmswing_params::declare! {
    ScvSettings at {
        region: Kind::Choice(ScvRegion::NAMES), "-", "scv scheme: blinder quadrilateral that supervises the detectors (none: everywhere)";
        window_cycles: Kind::positive(10.0), "cycles", "window over which dSCV/dt is estimated";
        slow_rate_pu_s: Kind::positive(1e3), "pu/s", "slow detector: |dSCV/dt| threshold";
        slow_dwell_cycles: Kind::positive(1000.0), "cycles", "slow detector: dwell time above its threshold";
        fast_rate_pu_s: Kind::positive(1e3), "pu/s", "fast detector: |dSCV/dt| threshold (above the slow one)";
        fast_dwell_cycles: Kind::positive(1000.0), "cycles", "fast detector: dwell time above its threshold";
        max_rate_pu_s: Kind::positive(1e5), "pu/s", "fastest |dSCV/dt| of a swing; faster is a fault";
        reset_s: Kind::positive(100.0), "s", "PSB drops after |dSCV/dt| has stayed below the slow threshold this long";
    }
}

/// All relay settings.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RelaySettings {
    /// The power-swing scheme in force.
    pub scheme: SchemeKind,
    pub concentric: ConcentricSettings,
    pub continuous: ContinuousSettings,
    pub scv: ScvSettings,
    pub f_nominal_hz: f64,
    pub zones: Vec<ZoneSettings>,
    pub blinder_angle_deg: f64,
    pub reach_reading: ReachReading,
    pub outer: BlinderSettings,
    pub middle: BlinderSettings,
    pub inner: BlinderSettings,
    /// ΔT_PSB: minimum OUT→MID travel time that declares a swing.
    pub psb_delta_t_cycles: f64,
    /// PSB stays asserted this long after the trajectory leaves OUT.
    pub psb_reset_delay_s: f64,
    pub ost_trip_on: TripOn,
    /// Enable the out-of-step trip.
    pub ost_enabled: bool,
    pub samples_per_cycle: u32,
    pub filter: PhasorFilter,
    /// The logic runs every this many samples (sampled path).
    pub processing_interval_samples: u32,
    /// The phasor path's clock: the relay looks at `k·processing_interval_s`, fed the
    /// engine's dense output (docs/relay.md §2.5).
    pub processing_interval_s: f64,
    /// How the mho zones are polarised (docs/relay.md §3.1).
    pub polarisation: Polarisation,
    /// Memory polarisation takes over below this positive-sequence voltage, pu …
    pub memory_below_pu: f64,
    /// … for this long, after which the zones hold their state while the voltage stays low.
    pub memory_cycles: f64,
}

// The relay's own fields (the zones, blinder levels and schemes have their own tables). Their
// rows on the reference page follow this order, with the zones after the top-level fields and
// the blinder levels after `[blinders]` (see `params`).
gfmswing_params::declare! {
    RelaySettings at {
        f_nominal_hz: Kind::float(10.0, 1000.0), "Hz", "nominal frequency: sets the cycle for ΔT_PSB and the DFT window";
        processing_interval_s: Kind::Float { min: 1e-5, max: 0.02, min_exclusive: false, max_exclusive: false }, "s", "phasor path: the relay's own clock, it looks at k·processing_interval_s whatever the integrator's steps (default 1 ms = 1/20 cycle at 50 Hz: the paper's relay rate and the sampled path's default; numerical relays process every 1/4–1/20 cycle; docs/relay.md §2.5)";
        polarisation: Kind::Choice(Polarisation::NAMES), "-", "mho zones polarised by the measured voltage (self: a bolted fault at the bus is on every zone's circle) or by the pre-fault memory voltage while the voltage is below memory_below_pu (memory; docs/relay.md §3.1)";
        memory_below_pu: Kind::Float { min: 0.0, max: 1.0, min_exclusive: false, max_exclusive: false }, "pu", "memory polarisation: the zones use the last voltage at or above this while the measured one is below it";
        memory_cycles: Kind::positive(1000.0), "cycles", "memory polarisation: how long the memory polarises after the voltage fell below memory_below_pu; then the zones hold their state until it recovers (GE UR-series 'memory duration', default 10 cycles)";
        blinder_angle_deg = "blinders.angle_deg": Kind::Float { min: 1.0, max: 179.0, min_exclusive: false, max_exclusive: false }, "deg", "δ_BLD: angle of the right and left blinders";
        reach_reading = "blinders.reach_reading": Kind::Choice(ReachReading::NAMES), "-", "how FWD/REV reaches are read: reactance lines X = FWD, X = REV, or distances along the blinder angle";
        scheme = "psb.scheme": Kind::Choice(SchemeKind::NAMES), "-", "power-swing scheme: three_step (the paper's), concentric, continuous, scv (docs/relay.md §4)";
        psb_delta_t_cycles = "psb.delta_t_cycles": Kind::positive(100.0), "cycles", "ΔT_PSB: OUT→MID travel time above which the event is a swing";
        psb_reset_delay_s = "psb.reset_delay_s": Kind::float(0.0, 10.0), "s", "PSB drops this long after the trajectory leaves OUT";
        ost_enabled = "ost.enabled": Kind::Bool, "-", "out-of-step tripping in service";
        ost_trip_on = "ost.trip_on": Kind::Choice(TripOn::NAMES), "-", "trip when leaving INN on the far side, or on crossing the blinder axis inside INN";
        samples_per_cycle = "front_end.samples_per_cycle": Kind::Int { min: 16, max: 80 }, "-", "sampling rate of the sampled path, samples per nominal cycle";
        filter = "front_end.filter": Kind::Choice(PhasorFilter::NAMES), "-", "phasor estimator of the sampled path";
        processing_interval_samples = "front_end.processing_interval_samples": Kind::Int { min: 1, max: 80 }, "samples", "the relay logic runs every this many samples";
    }
}

/// The table holding the blinders' shared fields, and each level's table under it.
const BLINDERS_TABLE: &str = "blinders";

/// The table of one blinder level (`blinders.outer`).
fn blinder_table(level: Level) -> String {
    format!("{BLINDERS_TABLE}.{}", level.table())
}

/// The table a field's path is in (`""`: the top level).
fn table_of(path: &str) -> &str {
    path.rsplit_once('.').map_or("", |(table, _)| table)
}

/// The relay's fields, relative to its table (a scenario puts them under `relay.`), in the
/// reference page's order: the top-level fields and the zones; `[blinders]` and its levels;
/// `[psb]`, `[ost]`, `[front_end]`; the other schemes' tables.
pub fn params() -> Vec<Param> {
    let d = RelaySettings::default();
    let mut own = RelaySettings::declare_at("", &d).into_iter().peekable();
    // The leading declarations of `table`.
    let mut take = |table: &str| -> Vec<Param> {
        std::iter::from_fn(|| own.next_if(|p| table_of(&p.path) == table)).collect()
    };
    let mut v = take("");
    for z in &d.zones {
        v.extend(ZoneSettings::declare_at(z.zone.table(), z));
    }
    v.extend(take(BLINDERS_TABLE));
    for (level, b) in d.blinder_sets() {
        v.extend(BlinderSettings::declare_at(&blinder_table(level), &b));
    }
    v.extend(own);
    v.extend(ConcentricSettings::declare_at(
        ConcentricSettings::TABLE,
        &d.concentric,
    ));
    v.extend(ContinuousSettings::declare_at(
        ContinuousSettings::TABLE,
        &d.continuous,
    ));
    v.extend(ScvSettings::declare_at(ScvSettings::TABLE, &d.scv));
    v
}

/// The schema of a stand-alone relay settings file.
pub fn schema() -> Schema {
    let mut s = Schema::new();
    s.extend(params());
    s
}

impl Default for RelaySettings {
    /// Table I.
    fn default() -> Self {
        RelaySettings {
            scheme: SchemeKind::ThreeStep,
            concentric: ConcentricSettings::default(),
            continuous: ContinuousSettings::default(),
            scv: ScvSettings::default(),
            f_nominal_hz: 50.0,
            // Reach (pu) and delay (s) of each zone.
            zones: vec![
                ZoneSettings::table_one(ZoneId::Z1, 0.48, 0.0),
                ZoneSettings::table_one(ZoneId::Z2, 0.72, 0.5),
                ZoneSettings::table_one(ZoneId::Z3, 1.20, 1.0),
            ],
            blinder_angle_deg: 84.94,
            reach_reading: ReachReading::Reactance,
            // R-axis intercepts (left = −right), forward and reverse reaches.
            outer: BlinderSettings::table_one(0.84, 1.88, -0.56),
            middle: BlinderSettings::table_one(0.61, 1.57, -0.47),
            inner: BlinderSettings::table_one(0.25, 1.31, -0.39),
            psb_delta_t_cycles: 2.0,
            psb_reset_delay_s: 0.0,
            ost_trip_on: TripOn::WayOut,
            ost_enabled: true,
            samples_per_cycle: 20,
            filter: PhasorFilter::Dft,
            processing_interval_samples: 1,
            processing_interval_s: 0.001,
            polarisation: Polarisation::SelfPolarised,
            memory_below_pu: 0.1,
            memory_cycles: 10.0,
        }
    }
}

impl RelaySettings {
    /// Read a stand-alone settings file.
    pub fn from_toml(file: &str, text: &str) -> Result<RelaySettings, ConfigError> {
        let r = Resolved::from_toml(&schema(), file, text)?;
        RelaySettings::from_resolved(&r, "")
    }

    /// Build from resolved values under `prefix` (`""` or `"relay"`), checking the
    /// cross-field rules: each blinder's left < right and reverse < forward, and
    /// INN ⊂ MID ⊂ OUT.
    pub fn from_resolved(r: &Resolved, prefix: &str) -> Result<RelaySettings, ConfigError> {
        let p = |k: &str| {
            if prefix.is_empty() {
                k.to_string()
            } else {
                format!("{prefix}.{k}")
            }
        };
        let d = RelaySettings::default();
        let zones = d
            .zones
            .iter()
            .map(|z| ZoneSettings::read_at(r, &p(z.zone.table()), z.clone()))
            .collect();
        let [outer, middle, inner] = d
            .blinder_sets()
            .map(|(level, b)| BlinderSettings::read_at(r, &p(&blinder_table(level)), b));
        let s = RelaySettings::read_at(
            r,
            prefix,
            RelaySettings {
                zones,
                outer,
                middle,
                inner,
                concentric: ConcentricSettings::read_at(
                    r,
                    &p(ConcentricSettings::TABLE),
                    d.concentric,
                ),
                continuous: ContinuousSettings::read_at(
                    r,
                    &p(ContinuousSettings::TABLE),
                    d.continuous,
                ),
                scv: ScvSettings::read_at(r, &p(ScvSettings::TABLE), d.scv),
                ..d
            },
        );
        s.check(r, &p)?;
        Ok(s)
    }

    /// The cross-field rules; `p` puts a path under the settings' prefix.
    fn check(&self, r: &Resolved, p: &dyn Fn(&str) -> String) -> Result<(), ConfigError> {
        for (level, b) in self.blinder_sets() {
            let table = blinder_table(level);
            if b.left_pu >= b.right_pu {
                return Err(r.invalid(
                    &p(&format!("{table}.left_pu")),
                    format!(
                        "left blinder {} is not left of right blinder {}",
                        b.left_pu, b.right_pu
                    ),
                    format!("< {}", b.right_pu),
                ));
            }
            if b.reverse_pu >= b.forward_pu {
                return Err(r.invalid(
                    &p(&format!("{table}.reverse_pu")),
                    format!(
                        "reverse reach {} is not below forward reach {}",
                        b.reverse_pu, b.forward_pu
                    ),
                    format!("< {}", b.forward_pu),
                ));
            }
        }
        let [outer, middle, inner] = self.blinder_sets();
        for ((ilevel, i), (olevel, o)) in [(inner, middle), (middle, outer)] {
            let nested = i.right_pu < o.right_pu
                && i.left_pu > o.left_pu
                && i.forward_pu < o.forward_pu
                && i.reverse_pu > o.reverse_pu;
            if !nested {
                let (iname, oname) = (ilevel.table(), olevel.table());
                return Err(r.invalid(
                    &p(&format!("{}.right_pu", blinder_table(ilevel))),
                    format!("the {iname} blinder quadrilateral must lie strictly inside the {oname} one"),
                    format!("right < {}, left > {}, forward < {}, reverse > {}", o.right_pu, o.left_pu, o.forward_pu, o.reverse_pu),
                ));
            }
        }
        if self.processing_interval_samples > self.samples_per_cycle {
            return Err(r.invalid(
                &p("front_end.processing_interval_samples"),
                "processing interval longer than one cycle",
                format!("[1, {}] (samples_per_cycle)", self.samples_per_cycle),
            ));
        }
        let concentric = &self.concentric;
        if concentric.outer == Level::Inner {
            return Err(r.invalid(
                &p("concentric.outer"),
                "the innermost blinder leaves no level inside it for the inner characteristic",
                "outer or middle",
            ));
        }
        if concentric.inner <= concentric.outer {
            return Err(r.invalid(
                &p("concentric.inner"),
                format!(
                    "the inner characteristic `{}` is not inside the outer one `{}`",
                    concentric.inner.name(),
                    concentric.outer.name()
                ),
                format!(
                    "a level inside `{}`: {}",
                    concentric.outer.name(),
                    LEVEL_CHOICES[concentric.outer.index() + 1..].join(", ")
                ),
            ));
        }
        let continuous = &self.continuous;
        if continuous.max_rate_pu_s <= continuous.min_rate_pu_s {
            return Err(r.invalid(
                &p("continuous.max_rate_pu_s"),
                format!(
                    "the jump rate {} is not above the moving rate {}",
                    continuous.max_rate_pu_s, continuous.min_rate_pu_s
                ),
                format!(
                    "> {} pu/s (continuous.min_rate_pu_s)",
                    continuous.min_rate_pu_s
                ),
            ));
        }
        let scv = &self.scv;
        if !(scv.slow_rate_pu_s < scv.fast_rate_pu_s && scv.fast_rate_pu_s < scv.max_rate_pu_s) {
            return Err(r.invalid(
                &p("scv.fast_rate_pu_s"),
                format!(
                    "thresholds must rise: slow {} < fast {} < max {}",
                    scv.slow_rate_pu_s, scv.fast_rate_pu_s, scv.max_rate_pu_s
                ),
                format!("({}, {}) pu/s", scv.slow_rate_pu_s, scv.max_rate_pu_s),
            ));
        }
        if scv.region == ScvRegion::Everywhere && self.ost_enabled {
            return Err(r.invalid(
                &p("scv.region"),
                "`none` leaves the SCV scheme no boundary to leave, so its out-of-step element cannot tell a slip (set ost.enabled = false to use it)",
                "outer, middle, inner; or none with ost.enabled = false",
            ));
        }
        Ok(())
    }

    /// The three blinder sets by level, outermost first.
    fn blinder_sets(&self) -> [(Level, BlinderSettings); 3] {
        [
            (Level::Outer, self.outer),
            (Level::Middle, self.middle),
            (Level::Inner, self.inner),
        ]
    }

    /// One nominal cycle in seconds.
    pub fn cycle_s(&self) -> f64 {
        1.0 / self.f_nominal_hz
    }

    /// The same settings with another power-swing scheme.
    pub fn with_scheme(&self, scheme: SchemeKind) -> RelaySettings {
        RelaySettings {
            scheme,
            ..self.clone()
        }
    }

    /// The rate window of `scheme` and its setting's path, if the scheme estimates a rate
    /// (continuous: ΔZ/Δt; SCV: dSCV/dt).
    pub fn rate_window(&self, scheme: SchemeKind) -> Option<(&'static str, f64)> {
        match scheme {
            SchemeKind::Continuous => Some((
                "continuous.window_cycles",
                self.continuous.window_cycles * self.cycle_s(),
            )),
            SchemeKind::Scv => Some(("scv.window_cycles", self.scv.window_cycles * self.cycle_s())),
            SchemeKind::ThreeStep | SchemeKind::Concentric => None,
        }
    }

    /// Can `scheme` run on steps of `step_s`? A rate window must span at least two steps,
    /// or the scheme would never have an estimate (and see neither swings nor faults).
    /// `Err((setting path, message, allowed))`.
    pub fn check_step(
        &self,
        scheme: SchemeKind,
        step_s: f64,
    ) -> Result<(), (&'static str, String, String)> {
        match self.rate_window(scheme) {
            Some((path, w)) if w < 2.0 * step_s - 1e-12 => Err((
                path,
                format!(
                    "the {} scheme's rate window ({:.3} ms) is shorter than two steps of {:.3} ms",
                    scheme.name(),
                    w * 1e3,
                    step_s * 1e3
                ),
                format!("≥ {:.4} cycles", 2.0 * step_s / self.cycle_s()),
            )),
            _ => Ok(()),
        }
    }

    /// The sampled path's processing interval in seconds.
    pub fn sampled_interval_s(&self) -> f64 {
        f64::from(self.processing_interval_samples)
            / (self.f_nominal_hz * f64::from(self.samples_per_cycle))
    }

    /// ΔT_PSB in seconds.
    pub fn psb_delta_t_s(&self) -> f64 {
        self.psb_delta_t_cycles / self.f_nominal_hz
    }

    /// The quadrilateral of one blinder set.
    pub fn blinder(&self, b: &BlinderSettings) -> Characteristic {
        Characteristic::quad(
            (b.left_pu, b.right_pu),
            (b.reverse_pu, b.forward_pu),
            self.blinder_angle_deg.to_radians(),
            self.reach_reading,
        )
    }
    pub fn outer_char(&self) -> Characteristic {
        self.blinder(&self.outer)
    }
    pub fn middle_char(&self) -> Characteristic {
        self.blinder(&self.middle)
    }
    pub fn inner_char(&self) -> Characteristic {
        self.blinder(&self.inner)
    }
    /// The three blinder levels by name, outermost first.
    pub fn blinder_levels(&self) -> [(&'static str, Characteristic); 3] {
        [
            ("outer", self.outer_char()),
            ("middle", self.middle_char()),
            ("inner", self.inner_char()),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_table_one() {
        let s = RelaySettings::default();
        let reaches: Vec<f64> = s.zones.iter().map(|z| z.reach_pu).collect();
        assert_eq!(reaches, vec![0.48, 0.72, 1.20]);
        let delays: Vec<f64> = s.zones.iter().map(|z| z.delay_s).collect();
        assert_eq!(delays, vec![0.0, 0.5, 1.0]);
        assert_eq!(
            s.outer,
            BlinderSettings {
                right_pu: 0.84,
                left_pu: -0.84,
                forward_pu: 1.88,
                reverse_pu: -0.56
            }
        );
        assert_eq!(s.inner.forward_pu, 1.31);
        assert_eq!(s.blinder_angle_deg, 84.94);
        assert!((s.psb_delta_t_s() - 0.04).abs() < 1e-15);
    }

    #[test]
    fn declared_defaults_are_the_default() {
        let r = Resolved::defaults(&schema(), "built-in relay settings").unwrap();
        assert_eq!(
            RelaySettings::from_resolved(&r, "").unwrap(),
            RelaySettings::default()
        );
    }

    /// Every name parses back to a value with that name, and every value's name is listed.
    fn names_round_trip<T: Choice + PartialEq + std::fmt::Debug>(all: &[T]) {
        for n in T::NAMES {
            assert_eq!(T::parse(n).map(T::name), Some(*n));
        }
        for &x in all {
            assert!(T::NAMES.contains(&x.name()), "{x:?}");
        }
        assert_eq!(T::NAMES.len(), all.len());
        assert_eq!(T::parse("nonsense"), None);
    }

    #[test]
    fn choices_round_trip() {
        names_round_trip(&SchemeKind::ALL);
        names_round_trip(&[TripOn::WayOut, TripOn::WayIn]);
        names_round_trip(&[PhasorFilter::Dft, PhasorFilter::Cosine]);
        names_round_trip(&[ReachReading::Reactance, ReachReading::AlongAngle]);
        names_round_trip(&[Polarisation::SelfPolarised, Polarisation::Memory]);
        names_round_trip(&Level::ALL);
        let regions = Level::ALL.map(ScvRegion::Inside);
        names_round_trip(&[regions[0], regions[1], regions[2], ScvRegion::Everywhere]);
        for k in SchemeKind::ALL {
            assert_eq!(<SchemeKind as Choice>::name(k), k.name());
        }
    }

    #[test]
    fn levels_serialize_as_indices() {
        let mut s = RelaySettings::default();
        s.concentric.inner = Level::Inner;
        s.scv.region = ScvRegion::Everywhere;
        let json = serde_json::to_value(&s).unwrap();
        assert_eq!(json["concentric"]["outer"], 0);
        assert_eq!(json["concentric"]["inner"], 2);
        assert_eq!(json["continuous"]["polygon"], 0);
        assert!(json["scv"]["region"].is_null());
        s.scv.region = ScvRegion::Inside(Level::Middle);
        assert_eq!(serde_json::to_value(&s).unwrap()["scv"]["region"], 1);
    }

    #[test]
    fn nested_blinders_enforced() {
        let e =
            RelaySettings::from_toml("r.toml", "[blinders.inner]\nright_pu = 0.7\n").unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("r.toml:2:1") && msg.contains("blinders.inner.right_pu"),
            "{msg}"
        );
        assert!(msg.contains("inside the middle"), "{msg}");
        let e = RelaySettings::from_toml("r.toml", "[zone2]\nreach_pu = 0\n").unwrap_err();
        assert!(e.to_string().contains("allowed: (0, 100] pu"), "{e}");
        let e = RelaySettings::from_toml("r.toml", "[zone2]\nreech_pu = 1\n").unwrap_err();
        assert!(
            e.to_string().contains("unknown field `zone2.reech_pu`"),
            "{e}"
        );
    }
}
