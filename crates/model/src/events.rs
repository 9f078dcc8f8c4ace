//! Disturbances (docs/equations.md §7) and the network state they imply at any instant.

use gfmswing_params::{ConfigError, Default as D, Kind, Param, Resolved, Variant};

/// The field and kind names of `[[events]]` elements, each written once: the declarations
/// ([`Event::variants`]) and the reading ([`Event::from_resolved`]) both use these.
mod names {
    pub const KIND: &str = "kind";
    pub const T_S: &str = "t_s";
    pub const JUMP_RAD: &str = "jump_rad";
    pub const DURATION_S: &str = "duration_s";
    pub const LOCATION: &str = "location";
    pub const LINE: &str = "line";
    pub const PCC: &str = "pcc";
    pub const M: &str = "m";
    pub const R_F_PU: &str = "r_f_pu";
    pub const DP_PU: &str = "dp_pu";
    pub const DV_PU: &str = "dv_pu";
    pub const PHASE_JUMP: &str = "phase_jump";
    pub const FAULT: &str = "fault";
    pub const P0_STEP: &str = "p0_step";
    pub const P0_PULSE: &str = "p0_pulse";
    pub const GRID_VOLTAGE_STEP: &str = "grid_voltage_step";
}
use names::*;

/// Where a three-phase fault is applied.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FaultSite {
    /// On line BC at fraction `m` of its length from bus B.
    Line { m: f64 },
    /// At the PCC (the inverter's terminals, before Z_tr); the relay at B then sees the
    /// grid's contribution only.
    Pcc,
}

/// A number as a person reads it: at most nine decimals, no float noise (`0.3 * 100` is
/// `30`, not `30.000000000000004`).
fn num(x: f64) -> String {
    let r = (x * 1e9).round() / 1e9;
    if r == 0.0 {
        "0".to_string()
    } else {
        format!("{r}")
    }
}

/// With its sign (`+0.4`, `-1.59`).
fn signed(x: f64) -> String {
    if x > 0.0 {
        format!("+{}", num(x))
    } else {
        num(x)
    }
}

/// `line B–C at 50 %`, `the PCC`.
impl std::fmt::Display for FaultSite {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            FaultSite::Line { m } => write!(f, "line B–C at {} %", num(m * 100.0)),
            FaultSite::Pcc => f.write_str("the PCC"),
        }
    }
}

/// As a person reads it: `P0 step +0.4 pu at 8 s`, `fault on line B–C at 50 % at 1 s for
/// 0.25 s`, `grid phase jump -1.59 rad at 8 s`.
impl std::fmt::Display for Event {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Event::PhaseJump { t_s, jump_rad } => {
                write!(
                    f,
                    "grid phase jump {} rad at {} s",
                    signed(jump_rad),
                    num(t_s)
                )
            }
            Event::Fault {
                t_s,
                duration_s,
                site,
                r_f_pu,
            } => {
                write!(
                    f,
                    "fault on {site} at {} s for {} s",
                    num(t_s),
                    num(duration_s)
                )?;
                if r_f_pu > 0.0 {
                    write!(f, " through R_f = {} pu", num(r_f_pu))?;
                }
                Ok(())
            }
            Event::P0Step { t_s, dp_pu } => {
                write!(f, "P0 step {} pu at {} s", signed(dp_pu), num(t_s))
            }
            Event::P0Pulse {
                t_s,
                dp_pu,
                duration_s,
            } => write!(
                f,
                "P0 pulse {} pu at {} s for {} s",
                signed(dp_pu),
                num(t_s),
                num(duration_s)
            ),
            Event::GridVoltageStep { t_s, dv_pu } => write!(
                f,
                "grid voltage step {} pu at {} s",
                signed(dv_pu),
                num(t_s)
            ),
        }
    }
}

/// A fault in force.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fault {
    pub site: FaultSite,
    pub r_f_pu: f64,
}

/// One scheduled disturbance. Every match on it lives in this module.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Event {
    /// The grid source's phase jumps by `jump_rad` at `t_s`: δ = θ − θ_g falls by `jump_rad`
    /// (a jump of −1.59 rad raises δ by 1.59 rad).
    PhaseJump { t_s: f64, jump_rad: f64 },
    /// Three-phase fault at `site` through `r_f_pu`, applied at `t_s` and cleared
    /// `duration_s` later (clearing restores the healthy network).
    Fault {
        t_s: f64,
        duration_s: f64,
        site: FaultSite,
        r_f_pu: f64,
    },
    /// Permanent step of the active-power set-point.
    P0Step { t_s: f64, dp_pu: f64 },
    /// Step of P0 that is removed after `duration_s`.
    P0Pulse {
        t_s: f64,
        dp_pu: f64,
        duration_s: f64,
    },
    /// Permanent step of the grid EMF magnitude.
    GridVoltageStep { t_s: f64, dv_pu: f64 },
}

/// The piecewise-constant conditions in force between event times.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Conditions {
    pub fault: Option<Fault>,
    pub p0_pu: f64,
    pub v_grid_pu: f64,
}

impl Event {
    /// Kinds as written in scenario files.
    pub const KINDS: &'static [&'static str] =
        &[PHASE_JUMP, FAULT, P0_STEP, P0_PULSE, GRID_VOLTAGE_STEP];

    pub fn t_s(&self) -> f64 {
        match *self {
            Event::PhaseJump { t_s, .. }
            | Event::Fault { t_s, .. }
            | Event::P0Step { t_s, .. }
            | Event::P0Pulse { t_s, .. }
            | Event::GridVoltageStep { t_s, .. } => t_s,
        }
    }

    /// Instants at which this event switches something (onset and, if any, removal).
    pub fn breakpoints(&self) -> Vec<f64> {
        match *self {
            Event::Fault {
                t_s, duration_s, ..
            }
            | Event::P0Pulse {
                t_s, duration_s, ..
            } => vec![t_s, t_s + duration_s],
            _ => vec![self.t_s()],
        }
    }

    /// The jump in δ this event causes at its onset (only phase jumps have one).
    pub fn delta_jump(&self) -> f64 {
        match *self {
            Event::PhaseJump { jump_rad, .. } => -jump_rad,
            _ => 0.0,
        }
    }

    /// The declared fields of every kind, for scenario files.
    pub fn variants() -> Vec<Variant> {
        let t = || {
            Param::new(
                T_S,
                Kind::float(0.0, 1e5),
                D::Required,
                "s",
                "time of the event",
            )
        };
        vec![
            Variant {
                name: PHASE_JUMP,
                doc: "Grid phase jump: δ rises by −jump_rad.",
                params: vec![
                    t(),
                    Param::new(
                        JUMP_RAD,
                        Kind::float(-6.3, 6.3),
                        D::Required,
                        "rad",
                        "jump of the grid source angle θ_g",
                    ),
                ],
            },
            Variant {
                name: FAULT,
                doc: "Three-phase fault on line BC, cleared without tripping the line.",
                params: vec![
                    t(),
                    Param::new(
                        DURATION_S,
                        Kind::positive(100.0),
                        D::Required,
                        "s",
                        "time until clearing",
                    ),
                    Param::new(
                        LOCATION,
                        Kind::Choice(&[LINE, PCC]),
                        D::Text(LINE),
                        "-",
                        "on line BC (at m), or at the PCC (the inverter's terminals)",
                    ),
                    Param::new(
                        M,
                        Kind::float(0.0, 1.0),
                        D::Float(0.5),
                        "-",
                        "fault location as a fraction of BC from bus B (location = line)",
                    ),
                    Param::new(
                        R_F_PU,
                        Kind::float(0.0, 100.0),
                        D::Float(0.0),
                        "pu",
                        "fault resistance (0: bolted)",
                    ),
                ],
            },
            Variant {
                name: P0_STEP,
                doc: "Permanent step of the APCL set-point P0.",
                params: vec![
                    t(),
                    Param::new(
                        DP_PU,
                        Kind::float(-3.0, 3.0),
                        D::Required,
                        "pu",
                        "size of the step",
                    ),
                ],
            },
            Variant {
                name: P0_PULSE,
                doc: "Step of P0 removed after duration_s.",
                params: vec![
                    t(),
                    Param::new(
                        DP_PU,
                        Kind::float(-3.0, 3.0),
                        D::Required,
                        "pu",
                        "size of the step",
                    ),
                    Param::new(
                        DURATION_S,
                        Kind::positive(1e4),
                        D::Required,
                        "s",
                        "how long the step lasts",
                    ),
                ],
            },
            Variant {
                name: GRID_VOLTAGE_STEP,
                doc: "Permanent step of the grid EMF magnitude |V_g|.",
                params: vec![
                    t(),
                    Param::new(
                        DV_PU,
                        Kind::float(-0.99, 1.0),
                        D::Required,
                        "pu",
                        "size of the step",
                    ),
                ],
            },
        ]
    }

    /// Build from a resolved `[[events]]` element.
    pub fn from_resolved(r: &Resolved) -> Result<Event, ConfigError> {
        let t_s = r.f64(T_S);
        Ok(match r.text(KIND) {
            PHASE_JUMP => Event::PhaseJump {
                t_s,
                jump_rad: r.f64(JUMP_RAD),
            },
            FAULT => Event::Fault {
                t_s,
                duration_s: r.f64(DURATION_S),
                site: match r.text(LOCATION) {
                    PCC => FaultSite::Pcc,
                    _ => FaultSite::Line { m: r.f64(M) },
                },
                r_f_pu: r.f64(R_F_PU),
            },
            P0_STEP => Event::P0Step {
                t_s,
                dp_pu: r.f64(DP_PU),
            },
            P0_PULSE => Event::P0Pulse {
                t_s,
                dp_pu: r.f64(DP_PU),
                duration_s: r.f64(DURATION_S),
            },
            GRID_VOLTAGE_STEP => Event::GridVoltageStep {
                t_s,
                dv_pu: r.f64(DV_PU),
            },
            other => {
                return Err(r.invalid(
                    KIND,
                    format!("unknown event kind `{other}`"),
                    Event::KINDS.join(", "),
                ))
            }
        })
    }

    /// Apply this event's effect on the conditions in force at time `t` (just after any
    /// switching at `t`).
    fn apply(&self, t: f64, c: &mut Conditions) {
        match *self {
            Event::PhaseJump { .. } => {}
            Event::Fault {
                t_s,
                duration_s,
                site,
                r_f_pu,
            } => {
                if t >= t_s && t < t_s + duration_s {
                    c.fault = Some(Fault { site, r_f_pu });
                }
            }
            Event::P0Step { t_s, dp_pu } => {
                if t >= t_s {
                    c.p0_pu += dp_pu;
                }
            }
            Event::P0Pulse {
                t_s,
                dp_pu,
                duration_s,
            } => {
                if t >= t_s && t < t_s + duration_s {
                    c.p0_pu += dp_pu;
                }
            }
            Event::GridVoltageStep { t_s, dv_pu } => {
                if t >= t_s {
                    c.v_grid_pu += dv_pu;
                }
            }
        }
    }
}

/// Conditions in force at `t` (right-continuous: an event at exactly `t` has acted).
pub fn conditions_at(events: &[Event], t: f64, p0_pu: f64, v_grid_pu: f64) -> Conditions {
    let mut c = Conditions {
        fault: None,
        p0_pu,
        v_grid_pu,
    };
    for e in events {
        e.apply(t, &mut c);
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn events_read_as_a_person_writes_them() {
        let fault = Event::Fault {
            t_s: 1.0,
            duration_s: 0.25,
            site: FaultSite::Line { m: 0.5 },
            r_f_pu: 0.0,
        };
        assert_eq!(
            fault.to_string(),
            "fault on line B–C at 50 % at 1 s for 0.25 s"
        );
        let far = Event::Fault {
            t_s: 2.0,
            duration_s: 0.1,
            site: FaultSite::Line { m: 0.3 },
            r_f_pu: 0.05,
        };
        assert_eq!(
            far.to_string(),
            "fault on line B–C at 30 % at 2 s for 0.1 s through R_f = 0.05 pu"
        );
        assert_eq!(FaultSite::Pcc.to_string(), "the PCC");
        let step = Event::P0Step {
            t_s: 8.0,
            dp_pu: 0.4,
        };
        assert_eq!(step.to_string(), "P0 step +0.4 pu at 8 s");
        let jump = Event::PhaseJump {
            t_s: 8.0,
            jump_rad: -1.59,
        };
        assert_eq!(jump.to_string(), "grid phase jump -1.59 rad at 8 s");
        let pulse = Event::P0Pulse {
            t_s: 8.0,
            dp_pu: -0.2,
            duration_s: 0.5,
        };
        assert_eq!(pulse.to_string(), "P0 pulse -0.2 pu at 8 s for 0.5 s");
        let v = Event::GridVoltageStep {
            t_s: 3.0,
            dv_pu: 0.1,
        };
        assert_eq!(v.to_string(), "grid voltage step +0.1 pu at 3 s");
    }

    #[test]
    fn conditions_switch_at_event_times() {
        let ev = [
            Event::Fault {
                t_s: 4.0,
                duration_s: 0.25,
                site: FaultSite::Line { m: 0.5 },
                r_f_pu: 0.0,
            },
            Event::P0Pulse {
                t_s: 1.0,
                dp_pu: 0.2,
                duration_s: 1.0,
            },
            Event::P0Step {
                t_s: 3.0,
                dp_pu: 0.1,
            },
            Event::GridVoltageStep {
                t_s: 5.0,
                dv_pu: -0.1,
            },
        ];
        let c = |t| conditions_at(&ev, t, 0.5, 1.0);
        assert_eq!(c(0.99).p0_pu, 0.5);
        assert!((c(1.0).p0_pu - 0.7).abs() < 1e-15);
        assert_eq!(c(2.0).p0_pu, 0.5);
        assert!((c(3.0).p0_pu - 0.6).abs() < 1e-15);
        assert_eq!(c(3.99).fault, None);
        assert_eq!(
            c(4.0).fault,
            Some(Fault {
                site: FaultSite::Line { m: 0.5 },
                r_f_pu: 0.0
            })
        );
        assert_eq!(c(4.25).fault, None);
        assert!((c(5.0).v_grid_pu - 0.9).abs() < 1e-15);
        assert_eq!(ev[0].breakpoints(), vec![4.0, 4.25]);
        assert_eq!(
            Event::PhaseJump {
                t_s: 8.0,
                jump_rad: -1.59
            }
            .delta_jump(),
            1.59
        );
    }
}
