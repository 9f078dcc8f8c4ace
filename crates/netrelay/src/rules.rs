//! Settings by rule (docs/network-relays.md §2): a relay's zones and blinders from the line
//! it protects, its neighbours and its load, as utilities set them. Each rule is named;
//! every value can be overridden per relay. The relay's other settings (delays, scheme,
//! clock) come from the `[relay]` defaults.
//!
//! Zones (directional mho along the line angle θ = arg Z_L; IEEE Std C37.113-2015, the
//! guide for protective relay applications to transmission lines, §5):
//! * `Z1 = 0.8·|Z_L|` — underreaching, instantaneous;
//! * `Z2 = 1.2·|Z_L|` — overreaching the remote bus;
//! * `Z3 = |Z_L| + 1.2·max |Z_adj|` over the lines leaving the remote bus (not those back to
//!   the relay's bus) — remote backup past the longest adjacent line; `2·|Z_L|` (the paper's
//!   Table I ratio) when the remote bus has no other line.
//!
//! Blinders of the three-step scheme (PSB from the OUT→MID travel time, OST at INN; IEEE
//! PSRC WG D6, *Power swing and out-of-step considerations on transmission lines*, 2005:
//! the inner boundary of the timing pair outside the largest zone to be blocked, the outer
//! one inside the minimum load impedance), all parallel to the line angle, symmetric:
//! * MID: 5 % outside Z3's circle, `R_MID = 1.05·(Z3/2)/sin θ`;
//! * OUT: 90 % of the R-axis intercept of the minimum load impedance through it,
//!   `|Z_load| = 0.85²/(1.5·|S0|)` at 30° (NERC PRC-023-4 loadability: 150 % of the load at
//!   0.85 pu voltage and a 30° load angle; `S0` the power-flow loading at the relay's end),
//!   at most `2·R_MID` (an unloaded line) and at least `1.1·R_MID` (else a warning: the load
//!   encroaches on the swing detector);
//! * INN: Table I's proportion to MID, `R_INN = (0.25/0.61)·R_MID`;
//! * forward and reverse reaches: Table I's proportions to the Z3 reach.
//!
//! ΔT_PSB (the OUT→MID timer; PSRC WG D6 2005: shorter than the time the fastest swing to
//! be detected takes from the outer to the inner blinder), on the two-source equivalent
//! `Z_T = Z_S + Z_L + Z_R` (`crate::sources`) with equal source voltages, whose swing locus
//! is the perpendicular bisector of `Z_T`, at `d_b = R_b·sin θ` from the centre where it
//! crosses a blinder of R intercept `R_b` (blinders parallel to the line angle):
//! * `δ_b = 180° − 2·atan(2·d_b/|Z_T|)`, the angle between the sources there (eq. P1);
//! * `ΔT = k·(δ_MID − δ_OUT)/(360°·f_slip,max)`, the OUT→MID crossing time at the largest
//!   slip frequency to be detected, `f_slip,max = 4 Hz` (the low end of the 4–7 Hz the
//!   literature gives for the fastest swings), times the safety factor `k = 0.8` (eq. P2);
//! * at least one nominal cycle and three processing intervals (a full-cycle phasor
//!   estimate takes a cycle to follow a fault: a shorter timer could take a fault for a
//!   swing); when the floor wins, a warning gives the fastest slip the timer still detects.

use gfmswing_network::{BranchKind, Network};
use gfmswing_relay::{BlinderSettings, RelaySettings, ZoneId};
use num_complex::Complex64;
use serde::Serialize;

use crate::placement::RelayAt;

/// The factors of the rules (module docs); `Default` is the documented set.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Rules {
    pub z1_of_line: f64,
    pub z2_of_line: f64,
    pub z3_of_adjacent: f64,
    pub z3_of_line_alone: f64,
    pub mid_outside_z3: f64,
    pub load_voltage_pu: f64,
    pub load_factor: f64,
    pub load_angle_deg: f64,
    pub out_of_load: f64,
    pub out_max_of_mid: f64,
    pub out_min_of_mid: f64,
    /// `f_slip,max` of eq. P2, Hz.
    pub slip_max_hz: f64,
    /// The safety factor `k` of eq. P2.
    pub psb_timer_safety: f64,
    /// The floor of ΔT_PSB: this many nominal cycles …
    pub psb_min_cycles: f64,
    /// … and this many processing intervals.
    pub psb_min_intervals: f64,
    /// The source reactance of a generator without one in its file (MATPOWER), pu on its
    /// `MBASE` (`crate::sources`).
    pub source_x_pu: f64,
}

impl Default for Rules {
    fn default() -> Self {
        Rules {
            z1_of_line: 0.8,
            z2_of_line: 1.2,
            z3_of_adjacent: 1.2,
            z3_of_line_alone: 2.0,
            mid_outside_z3: 1.05,
            load_voltage_pu: 0.85,
            load_factor: 1.5,
            load_angle_deg: 30.0,
            out_of_load: 0.9,
            out_max_of_mid: 2.0,
            out_min_of_mid: 1.1,
            slip_max_hz: 4.0,
            psb_timer_safety: 0.8,
            psb_min_cycles: 1.0,
            psb_min_intervals: 3.0,
            source_x_pu: 0.3,
        }
    }
}

/// How a setting was obtained (written to `relays.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SetBy {
    /// The setting (`zones.Z3.reach_pu`, `blinders.outer.right_pu`).
    pub setting: String,
    pub value: f64,
    /// The rule and its inputs, in words.
    pub rule: String,
}

// Table I (the paper's relay), the proportions the rules keep.
const TABLE_ONE_Z3: f64 = 1.20;
const TABLE_ONE_INN_OF_MID: f64 = 0.25 / 0.61;
const TABLE_ONE_REACH: [(f64, f64); 3] = [(1.88, -0.56), (1.57, -0.47), (1.31, -0.39)];

/// The line's series impedance `r + jx` (pu, system base).
fn z_series(net: &Network, at: &RelayAt) -> Option<Complex64> {
    net.branches
        .iter()
        .find(|b| b.id == at.branch)
        .map(|b| Complex64::new(b.r_pu, b.x_pu))
}

/// The angle between the two sources where the swing locus of a two-source equivalent of
/// total impedance `|Z_T|` = `z_total` crosses a blinder `d` from the electrical centre:
/// `δ = 180° − 2·atan(2d/|Z_T|)` (eq. P1), radians.
pub fn swing_angle_at(d: f64, z_total: f64) -> f64 {
    std::f64::consts::PI - 2.0 * (2.0 * d / z_total).atan()
}

/// ΔT_PSB before its floor: `k·(δ_MID − δ_OUT)/(2π·f_slip,max)` (eq. P2) for blinders at
/// `d_mid < d_out` from the centre, seconds.
pub fn psb_crossing_timer(d_out: f64, d_mid: f64, z_total: f64, slip_hz: f64, k: f64) -> f64 {
    let dd = swing_angle_at(d_mid, z_total) - swing_angle_at(d_out, z_total);
    k * dd / (2.0 * std::f64::consts::PI * slip_hz)
}

/// `base` with the zones and blinders set by `rules` for a relay `at` whose end carries
/// `s0` (the power-flow power into the branch there, pu), and ΔT_PSB from its source
/// impedances `sources = (Z_S, Z_R)` (`crate::sources::Sources::pair`; `None`: ΔT_PSB
/// stays `base`'s); returns the settings, what each rule gave, and warnings.
pub fn by_rule(
    net: &Network,
    at: &RelayAt,
    s0: Complex64,
    sources: Option<(Complex64, Complex64)>,
    base: &RelaySettings,
    rules: &Rules,
) -> Result<(RelaySettings, Vec<SetBy>, Vec<String>), String> {
    let id = at.id();
    let z_l = z_series(net, at).ok_or_else(|| format!("relay {id}: no branch {}", at.branch))?;
    let theta = z_l.arg();
    if !(z_l.norm() > 0.0 && theta > 0.0 && theta < std::f64::consts::FRAC_PI_2 + 1e-12) {
        return Err(format!(
            "relay {id}: the branch's impedance {z_l} pu has no angle in (0°, 90°]: its \
             zones cannot be set by rule (give them)"
        ));
    }
    let zl = z_l.norm();
    let (near, far) = (at.bus(), at.remote());
    let adjacent = net
        .branches
        .iter()
        .filter(|b| b.in_service && matches!(b.kind, BranchKind::Line))
        .filter(|b| b.id.from == far || b.id.to == far)
        .filter(|b| !(b.id.from == near || b.id.to == near))
        .map(|b| Complex64::new(b.r_pu, b.x_pu).norm())
        .fold(None, |m: Option<f64>, z| Some(m.map_or(z, |m| m.max(z))));
    let mut s = base.clone();
    let mut used = Vec::new();
    let mut warnings = Vec::new();
    let th_deg = theta.to_degrees();
    let reach = |z: ZoneId| -> (f64, String) {
        match z {
            ZoneId::Z1 => (
                rules.z1_of_line * zl,
                format!(
                    "{} × |Z_L| = {} × {zl:.5}",
                    rules.z1_of_line, rules.z1_of_line
                ),
            ),
            ZoneId::Z2 => (
                rules.z2_of_line * zl,
                format!(
                    "{} × |Z_L| = {} × {zl:.5}",
                    rules.z2_of_line, rules.z2_of_line
                ),
            ),
            ZoneId::Z3 => match adjacent {
                Some(a) => (
                    zl + rules.z3_of_adjacent * a,
                    format!(
                        "|Z_L| + {} × longest adjacent line at bus {far} = {zl:.5} + {} × {a:.5}",
                        rules.z3_of_adjacent, rules.z3_of_adjacent
                    ),
                ),
                None => (
                    rules.z3_of_line_alone * zl,
                    format!(
                        "{} × |Z_L| (no other line at bus {far}) = {} × {zl:.5}",
                        rules.z3_of_line_alone, rules.z3_of_line_alone
                    ),
                ),
            },
        }
    };
    let mut z3 = None;
    for zs in s.zones.iter_mut() {
        let (r, why) = reach(zs.zone);
        zs.reach_pu = r;
        zs.angle_deg = th_deg;
        used.push(SetBy {
            setting: format!("zones.{}.reach_pu", zs.zone.name()),
            value: r,
            rule: why,
        });
        used.push(SetBy {
            setting: format!("zones.{}.angle_deg", zs.zone.name()),
            value: th_deg,
            rule: "the line angle arg(Z_L)".into(),
        });
        if zs.zone == ZoneId::Z3 {
            z3 = Some(r);
        }
    }
    let z3 = z3.unwrap_or_else(|| reach(ZoneId::Z3).0);
    s.blinder_angle_deg = th_deg;
    used.push(SetBy {
        setting: "blinders.angle_deg".into(),
        value: th_deg,
        rule: "the line angle arg(Z_L)".into(),
    });
    let r_mid = rules.mid_outside_z3 * (z3 / 2.0) / theta.sin();
    let (lv, lf, la) = (
        rules.load_voltage_pu,
        rules.load_factor,
        rules.load_angle_deg.to_radians(),
    );
    let load = if s0.norm() > 0.0 {
        let zmin = lv * lv / (lf * s0.norm());
        zmin * (la.cos() - la.sin() / theta.tan())
    } else {
        f64::INFINITY
    };
    let mut r_out = rules.out_of_load * load;
    let out_why;
    if r_out > rules.out_max_of_mid * r_mid {
        r_out = rules.out_max_of_mid * r_mid;
        out_why = format!(
            "{} × R_MID (the load's limit {:.5} is farther)",
            rules.out_max_of_mid,
            rules.out_of_load * load
        );
    } else if r_out < rules.out_min_of_mid * r_mid {
        warnings.push(format!(
            "relay {id}: the minimum load impedance ({:.4} pu at {}°, from |S0| = {:.4} pu) \
             encroaches on the swing detector: OUT set at {} × R_MID = {:.4} pu instead of \
             {:.4} pu",
            lv * lv / (lf * s0.norm()),
            rules.load_angle_deg,
            s0.norm(),
            rules.out_min_of_mid,
            rules.out_min_of_mid * r_mid,
            r_out
        ));
        r_out = rules.out_min_of_mid * r_mid;
        out_why = format!("{} × R_MID (load encroaches)", rules.out_min_of_mid);
    } else {
        out_why = format!(
            "{} × the R-axis intercept of {lv}²/({lf} × |S0| = {:.5}) at {}°",
            rules.out_of_load,
            s0.norm(),
            rules.load_angle_deg
        );
    }
    let r_inn = TABLE_ONE_INN_OF_MID * r_mid;
    let k = z3 / TABLE_ONE_Z3;
    let levels = [
        (&mut s.outer, r_out, out_why, "outer", TABLE_ONE_REACH[0]),
        (
            &mut s.middle,
            r_mid,
            format!(
                "{} × (Z3/2)/sin θ: just outside Z3's circle",
                rules.mid_outside_z3
            ),
            "middle",
            TABLE_ONE_REACH[1],
        ),
        (
            &mut s.inner,
            r_inn,
            "Table I's INN/MID = 0.25/0.61 × R_MID".to_string(),
            "inner",
            TABLE_ONE_REACH[2],
        ),
    ];
    for (b, r, why, name, (fwd, rev)) in levels {
        *b = BlinderSettings {
            right_pu: r,
            left_pu: -r,
            forward_pu: fwd * k,
            reverse_pu: rev * k,
        };
        used.push(SetBy {
            setting: format!("blinders.{name}.right_pu"),
            value: r,
            rule: why,
        });
        used.push(SetBy {
            setting: format!("blinders.{name}.forward_pu"),
            value: fwd * k,
            rule: format!("Table I's {fwd}/1.20 × Z3"),
        });
        used.push(SetBy {
            setting: format!("blinders.{name}.reverse_pu"),
            value: rev * k,
            rule: format!("Table I's {rev}/1.20 × Z3"),
        });
    }
    if let Some((zs, zr)) = sources {
        let (dt, why) = psb_timer(r_out, r_mid, theta, zs + z_l + zr, &s, rules);
        if let Some(w) = why.1 {
            warnings.push(format!("relay {id}: {w}"));
        }
        s.psb_delta_t_cycles = dt * s.f_nominal_hz;
        used.push(SetBy {
            setting: PSB_TIMER.into(),
            value: dt,
            rule: why.0,
        });
    }
    Ok((s, used, warnings))
}

/// The setting name of ΔT_PSB in `SetBy` records (seconds).
pub const PSB_TIMER: &str = "psb.delta_t_s";

/// ΔT_PSB by eqs. P1–P2 and its floor (module docs) for OUT and MID at `r_out`, `r_mid`
/// (R intercepts along `theta`) and the two-source total `z_t`: seconds, the rule in words,
/// and a warning when the floor wins.
fn psb_timer(
    r_out: f64,
    r_mid: f64,
    theta: f64,
    z_t: Complex64,
    s: &RelaySettings,
    rules: &Rules,
) -> (f64, (String, Option<String>)) {
    let (d_out, d_mid) = (r_out * theta.sin(), r_mid * theta.sin());
    let (zt, f, k) = (z_t.norm(), rules.slip_max_hz, rules.psb_timer_safety);
    let crossing = psb_crossing_timer(d_out, d_mid, zt, f, k);
    let floor = (rules.psb_min_cycles / s.f_nominal_hz)
        .max(rules.psb_min_intervals * s.processing_interval_s);
    let (d1, d2) = (
        swing_angle_at(d_out, zt).to_degrees(),
        swing_angle_at(d_mid, zt).to_degrees(),
    );
    let why = format!(
        "{k} × (δ_MID − δ_OUT)/(360° × {f} Hz) = {k} × ({d2:.2}° − {d1:.2}°)/(360° × {f}) with δ = 180° − 2·atan(2·R·sin θ/|Z_S + Z_L + Z_R| = {zt:.5})"
    );
    if crossing.is_finite() && crossing >= floor {
        (crossing, (why, None))
    } else {
        // The fastest slip a timer at the floor still detects: eq. P2 solved for f_slip.
        let f_max = if floor > 0.0 && crossing.is_finite() {
            f * crossing / floor
        } else {
            0.0
        };
        let warn = format!(
            "the fastest swing to be detected ({f} Hz) crosses OUT→MID in {:.1} ms × {k}, under the timer's floor {:.1} ms: ΔT_PSB at the floor detects slips up to {f_max:.2} Hz (widen OUT to detect faster ones)",
            1e3 * crossing / k,
            1e3 * floor
        );
        (
            floor,
            (
                format!(
                    "the floor max({} cycle, {} × processing interval); {why}",
                    rules.psb_min_cycles, rules.psb_min_intervals
                ),
                Some(warn),
            ),
        )
    }
}
