//! Relay settings: every field declared once (path, unit, default, range, meaning).
//! Defaults are the paper's Table I (docs/equations.md §2.1; docs/relay.md §7).

use gfmswing_params::{ConfigError, Default as D, Kind, Param, Resolved, Schema};
use serde::Serialize;

use crate::characteristic::{Characteristic, ReachReading};
use crate::event::ZoneId;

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

impl PhasorFilter {
    pub const NAMES: &'static [&'static str] = &["dft", "cosine"];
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
    pub const NAMES: &'static [&'static str] = &["three_step", "concentric", "continuous", "scv"];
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
}

/// Names of the blinder levels a scheme may use as a characteristic (index 0, 1, 2).
pub const LEVEL_CHOICES: &[&str] = &["outer", "middle", "inner"];

/// Two-blinder concentric timing scheme (docs/relay.md §4.2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ConcentricSettings {
    /// Outer characteristic: blinder level 0 (OUT), 1 (MID) or 2 (INN).
    pub outer: usize,
    /// Inner characteristic (strictly inside the outer one).
    pub inner: usize,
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

/// Continuous impedance-trajectory scheme (docs/relay.md §4.3).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ContinuousSettings {
    /// Swing polygon: blinder level 0, 1 or 2.
    pub polygon: usize,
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

/// Swing-centre-voltage rate-of-change scheme (docs/relay.md §4.4).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ScvSettings {
    /// Supervising region: blinder level 0, 1, 2, or `None` (everywhere).
    pub region: Option<usize>,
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
}

/// Table I: reach (pu) and delay (s) of each zone.
const ZONES: [(ZoneId, f64, f64); 3] = [
    (ZoneId::Z1, 0.48, 0.0),
    (ZoneId::Z2, 0.72, 0.5),
    (ZoneId::Z3, 1.20, 1.0),
];
/// Table I: the blinders' R-axis intercepts (left = −right), forward and reverse reaches.
const BLINDERS: [(&str, BlinderSettings); 3] = [
    ("outer", BlinderSettings::table_one(0.84, 1.88, -0.56)),
    ("middle", BlinderSettings::table_one(0.61, 1.57, -0.47)),
    ("inner", BlinderSettings::table_one(0.25, 1.31, -0.39)),
];

/// The relay's fields, relative to its table (a scenario puts them under `relay.`).
pub fn params() -> Vec<Param> {
    let mut v = vec![Param::new(
        "f_nominal_hz",
        Kind::float(10.0, 1000.0),
        D::Float(50.0),
        "Hz",
        "nominal frequency: sets the cycle for ΔT_PSB and the DFT window",
    )];
    for (zone, reach, delay) in ZONES {
        v.extend(ZoneSettings::declare_at(
            zone.table(),
            &ZoneSettings::table_one(zone, reach, delay),
        ));
    }
    v.push(Param::new(
        "blinders.angle_deg",
        Kind::Float {
            min: 1.0,
            max: 179.0,
            min_exclusive: false,
            max_exclusive: false,
        },
        D::Float(84.94),
        "deg",
        "δ_BLD: angle of the right and left blinders",
    ));
    v.push(Param::new(
        "blinders.reach_reading",
        Kind::Choice(ReachReading::NAMES),
        D::Text("reactance"),
        "-",
        "how FWD/REV reaches are read: reactance lines X = FWD, X = REV, or distances along the blinder angle",
    ));
    for (name, b) in BLINDERS {
        v.extend(BlinderSettings::declare_at(&format!("blinders.{name}"), &b));
    }
    v.extend([
        Param::new(
            "psb.scheme",
            Kind::Choice(SchemeKind::NAMES),
            D::Text("three_step"),
            "-",
            "power-swing scheme: three_step (the paper's), concentric, continuous, scv (docs/relay.md §4)",
        ),
        Param::new(
            "psb.delta_t_cycles",
            Kind::positive(100.0),
            D::Float(2.0),
            "cycles",
            "ΔT_PSB: OUT→MID travel time above which the event is a swing",
        ),
        Param::new(
            "psb.reset_delay_s",
            Kind::float(0.0, 10.0),
            D::Float(0.0),
            "s",
            "PSB drops this long after the trajectory leaves OUT",
        ),
        Param::new(
            "ost.enabled",
            Kind::Bool,
            D::Bool(true),
            "-",
            "out-of-step tripping in service",
        ),
        Param::new(
            "ost.trip_on",
            Kind::Choice(&["way_out", "way_in"]),
            D::Text("way_out"),
            "-",
            "trip when leaving INN on the far side, or on crossing the blinder axis inside INN",
        ),
        Param::new(
            "front_end.samples_per_cycle",
            Kind::Int { min: 16, max: 80 },
            D::Int(20),
            "-",
            "sampling rate of the sampled path, samples per nominal cycle",
        ),
        Param::new(
            "front_end.filter",
            Kind::Choice(PhasorFilter::NAMES),
            D::Text("dft"),
            "-",
            "phasor estimator of the sampled path",
        ),
        Param::new(
            "front_end.processing_interval_samples",
            Kind::Int { min: 1, max: 80 },
            D::Int(1),
            "samples",
            "the relay logic runs every this many samples",
        ),
    ]);
    v.extend(scheme_params());
    v
}

/// Settings of the schemes other than the three-step blinder (docs/relay.md §4.2–4.4).
fn scheme_params() -> Vec<Param> {
    let f = |path: &str, kind: Kind, d: f64, unit: &'static str, help: &'static str| {
        Param::new(path, kind, D::Float(d), unit, help)
    };
    vec![
        Param::new("concentric.outer", Kind::Choice(LEVEL_CHOICES), D::Text("outer"), "-",
            "concentric scheme: blinder quadrilateral used as the outer characteristic"),
        Param::new("concentric.inner", Kind::Choice(LEVEL_CHOICES), D::Text("middle"), "-",
            "concentric scheme: blinder quadrilateral used as the inner characteristic (inside the outer)"),
        f("concentric.block_delay_cycles", Kind::positive(100.0), 2.0, "cycles",
            "blocking timer: dwell between the characteristics that declares a swing (PSB)"),
        f("concentric.trip_delay_cycles", Kind::positive(100.0), 2.0, "cycles",
            "tripping timer: dwell between the characteristics that arms the out-of-step trip"),
        f("concentric.unblock_s", Kind::float(0.0, 100.0), 1.0, "s",
            "PSB drops after the trajectory has stayed this long inside the inner characteristic (0: never)"),
        Param::new("concentric.slips_to_trip", Kind::Int { min: 1, max: 20 }, D::Int(1), "-",
            "pole slips counted before the out-of-step trip"),
        f("concentric.count_reset_s", Kind::positive(1000.0), 5.0, "s",
            "the slip count resets after the trajectory has stayed this long outside the outer characteristic"),
        Param::new("continuous.polygon", Kind::Choice(LEVEL_CHOICES), D::Text("outer"), "-",
            "continuous scheme: blinder quadrilateral used as the swing polygon"),
        f("continuous.window_cycles", Kind::positive(10.0), 0.25, "cycles",
            "window over which ΔZ/Δt is estimated"),
        f("continuous.min_rate_pu_s", Kind::positive(1e3), 0.2, "pu/s",
            "slowest |ΔZ/Δt| that counts as a moving trajectory"),
        f("continuous.max_rate_pu_s", Kind::positive(1e5), 20.0, "pu/s",
            "fastest |ΔZ/Δt| of a swing; faster is a jump (fault)"),
        f("continuous.smooth_ratio", Kind::Float { min: 1.0, max: 100.0, min_exclusive: true, max_exclusive: false }, 3.0, "-",
            "largest ratio of successive |ΔZ/Δt| (one window apart) of a smooth trajectory; larger is a jump"),
        f("continuous.detect_cycles", Kind::positive(100.0), 1.0, "cycles",
            "continuity, monotony and smoothness must hold this long inside the polygon to declare a swing"),
        Param::new("scv.region", Kind::Choice(&["outer", "middle", "inner", "none"]), D::Text("outer"), "-",
            "scv scheme: blinder quadrilateral that supervises the detectors (none: everywhere)"),
        f("scv.window_cycles", Kind::positive(10.0), 1.0, "cycles", "window over which dSCV/dt is estimated"),
        f("scv.slow_rate_pu_s", Kind::positive(1e3), 0.1, "pu/s", "slow detector: |dSCV/dt| threshold"),
        f("scv.slow_dwell_cycles", Kind::positive(1000.0), 5.0, "cycles", "slow detector: dwell time above its threshold"),
        f("scv.fast_rate_pu_s", Kind::positive(1e3), 0.5, "pu/s", "fast detector: |dSCV/dt| threshold (above the slow one)"),
        f("scv.fast_dwell_cycles", Kind::positive(1000.0), 2.0, "cycles", "fast detector: dwell time above its threshold"),
        f("scv.max_rate_pu_s", Kind::positive(1e5), 10.0, "pu/s", "fastest |dSCV/dt| of a swing; faster is a fault"),
        f("scv.reset_s", Kind::positive(100.0), 0.5, "s", "PSB drops after |dSCV/dt| has stayed below the slow threshold this long"),
    ]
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
        let r =
            Resolved::defaults(&schema(), "built-in relay settings").expect("defaults are valid");
        RelaySettings::from_resolved(&r, "").expect("defaults are consistent")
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
        let zones = ZONES
            .iter()
            .map(|&(zone, reach, delay)| {
                ZoneSettings::read_at(
                    r,
                    &p(zone.table()),
                    ZoneSettings::table_one(zone, reach, delay),
                )
            })
            .collect();
        let bl = |k: usize| {
            let (name, b) = BLINDERS[k];
            BlinderSettings::read_at(r, &p(&format!("blinders.{name}")), b)
        };
        let (outer, middle, inner) = (bl(0), bl(1), bl(2));
        for (name, b) in [("outer", outer), ("middle", middle), ("inner", inner)] {
            if b.left_pu >= b.right_pu {
                return Err(r.invalid(
                    &p(&format!("blinders.{name}.left_pu")),
                    format!(
                        "left blinder {} is not left of right blinder {}",
                        b.left_pu, b.right_pu
                    ),
                    format!("< {}", b.right_pu),
                ));
            }
            if b.reverse_pu >= b.forward_pu {
                return Err(r.invalid(
                    &p(&format!("blinders.{name}.reverse_pu")),
                    format!(
                        "reverse reach {} is not below forward reach {}",
                        b.reverse_pu, b.forward_pu
                    ),
                    format!("< {}", b.forward_pu),
                ));
            }
        }
        for ((iname, i), (oname, o)) in [
            (("inner", inner), ("middle", middle)),
            (("middle", middle), ("outer", outer)),
        ] {
            let nested = i.right_pu < o.right_pu
                && i.left_pu > o.left_pu
                && i.forward_pu < o.forward_pu
                && i.reverse_pu > o.reverse_pu;
            if !nested {
                return Err(r.invalid(
                    &p(&format!("blinders.{iname}.right_pu")),
                    format!("the {iname} blinder quadrilateral must lie strictly inside the {oname} one"),
                    format!("right < {}, left > {}, forward < {}, reverse > {}", o.right_pu, o.left_pu, o.forward_pu, o.reverse_pu),
                ));
            }
        }
        let reach_reading =
            ReachReading::parse(r.text(&p("blinders.reach_reading"))).expect("checked by schema");
        let filter = match r.text(&p("front_end.filter")) {
            "cosine" => PhasorFilter::Cosine,
            _ => PhasorFilter::Dft,
        };
        let ost_trip_on = match r.text(&p("ost.trip_on")) {
            "way_in" => TripOn::WayIn,
            _ => TripOn::WayOut,
        };
        let samples_per_cycle = r.int(&p("front_end.samples_per_cycle")) as u32;
        let processing_interval_samples = r.int(&p("front_end.processing_interval_samples")) as u32;
        if processing_interval_samples > samples_per_cycle {
            return Err(r.invalid(
                &p("front_end.processing_interval_samples"),
                "processing interval longer than one cycle",
                format!("[1, {samples_per_cycle}] (samples_per_cycle)"),
            ));
        }
        let level = |k: &str| {
            LEVEL_CHOICES
                .iter()
                .position(|n| *n == r.text(&p(k)))
                .expect("checked by schema")
        };
        let concentric = ConcentricSettings {
            outer: level("concentric.outer"),
            inner: level("concentric.inner"),
            block_delay_cycles: r.f64(&p("concentric.block_delay_cycles")),
            trip_delay_cycles: r.f64(&p("concentric.trip_delay_cycles")),
            unblock_s: r.f64(&p("concentric.unblock_s")),
            slips_to_trip: r.int(&p("concentric.slips_to_trip")) as u32,
            count_reset_s: r.f64(&p("concentric.count_reset_s")),
        };
        if concentric.outer == LEVEL_CHOICES.len() - 1 {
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
                    LEVEL_CHOICES[concentric.inner], LEVEL_CHOICES[concentric.outer]
                ),
                format!(
                    "a level inside `{}`: {}",
                    LEVEL_CHOICES[concentric.outer],
                    LEVEL_CHOICES[concentric.outer + 1..].join(", ")
                ),
            ));
        }
        let continuous = ContinuousSettings {
            polygon: level("continuous.polygon"),
            window_cycles: r.f64(&p("continuous.window_cycles")),
            min_rate_pu_s: r.f64(&p("continuous.min_rate_pu_s")),
            max_rate_pu_s: r.f64(&p("continuous.max_rate_pu_s")),
            smooth_ratio: r.f64(&p("continuous.smooth_ratio")),
            detect_cycles: r.f64(&p("continuous.detect_cycles")),
        };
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
        let scv = ScvSettings {
            region: LEVEL_CHOICES
                .iter()
                .position(|n| *n == r.text(&p("scv.region"))),
            window_cycles: r.f64(&p("scv.window_cycles")),
            slow_rate_pu_s: r.f64(&p("scv.slow_rate_pu_s")),
            slow_dwell_cycles: r.f64(&p("scv.slow_dwell_cycles")),
            fast_rate_pu_s: r.f64(&p("scv.fast_rate_pu_s")),
            fast_dwell_cycles: r.f64(&p("scv.fast_dwell_cycles")),
            max_rate_pu_s: r.f64(&p("scv.max_rate_pu_s")),
            reset_s: r.f64(&p("scv.reset_s")),
        };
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
        if scv.region.is_none() && r.bool(&p("ost.enabled")) {
            return Err(r.invalid(
                &p("scv.region"),
                "`none` leaves the SCV scheme no boundary to leave, so its out-of-step element cannot tell a slip (set ost.enabled = false to use it)",
                "outer, middle, inner; or none with ost.enabled = false",
            ));
        }
        Ok(RelaySettings {
            scheme: SchemeKind::parse(r.text(&p("psb.scheme"))).expect("checked by schema"),
            concentric,
            continuous,
            scv,
            f_nominal_hz: r.f64(&p("f_nominal_hz")),
            zones,
            blinder_angle_deg: r.f64(&p("blinders.angle_deg")),
            reach_reading,
            outer,
            middle,
            inner,
            psb_delta_t_cycles: r.f64(&p("psb.delta_t_cycles")),
            psb_reset_delay_s: r.f64(&p("psb.reset_delay_s")),
            ost_trip_on,
            ost_enabled: r.bool(&p("ost.enabled")),
            samples_per_cycle,
            filter,
            processing_interval_samples,
        })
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
    pub fn processing_interval_s(&self) -> f64 {
        f64::from(self.processing_interval_samples)
            / (self.f_nominal_hz * f64::from(self.samples_per_cycle))
    }

    /// ΔT_PSB in seconds.
    pub fn psb_delta_t_s(&self) -> f64 {
        self.psb_delta_t_cycles / self.f_nominal_hz
    }

    /// The quadrilateral of one blinder set.
    pub fn blinder(&self, b: &BlinderSettings) -> Characteristic {
        Characteristic::Quad {
            r_right: b.right_pu,
            r_left: b.left_pu,
            x_fwd: b.forward_pu,
            x_rev: b.reverse_pu,
            angle_rad: self.blinder_angle_deg.to_radians(),
            reading: self.reach_reading,
        }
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
