//! Relays in a network scenario (issue 19; docs/network-relays.md): `relays = "all_lines"`
//! or `[[relays]]`, the `[relay]` defaults (the SMIB relay's fields plus `trips_breaker`,
//! `breaker_time_s`, `reclose_s`, `by_rule`), placements checked against the network when
//! the scenario is read, settings by rule built from the power flow when it runs.

use gfmswing_netrelay::rules::{by_rule, Rules, SetBy, PSB_TIMER};
use gfmswing_netrelay::{
    all_lines, electrical_centre, end_power, net_verdict, FaultWindow, NetRelay, NetTruth,
    NetVerdict, RelayAt, RelayReport, Sources,
};
use gfmswing_netsim::{FaultAt, NetEvent, NetRun};
use gfmswing_network::{BranchEnd, BranchId, Network, Solution};
use gfmswing_params::{Choice, ConfigError, Default as D, Kind, Param, Resolved};

use gfmswing_relay::{Polarisation, RelaySettings, SchemeKind, ZoneId};
use serde_json::{json, Value as Json};

pub const RELAYS: &str = "relays";
/// Per-relay settings of the `all_lines` relays (TOML cannot have `relays = "all_lines"`
/// and `[[relays]]` both): the fields of a `[[relays]]` element.
pub const OVERRIDES: &str = "relay_overrides";
const TRIPS: &str = "relay.trips_breaker";
const BREAKER: &str = "relay.breaker_time_s";
const RECLOSE: &str = "relay.reclose_s";
const BY_RULE: &str = "relay.by_rule";
const F_NOMINAL: &str = "relay.f_nominal_hz";
const POLARISATION: &str = "relay.polarisation";

/// The `[[relays]]` fields overriding zone reaches and blinder R intercepts (the setting each
/// overrides: `setting_of`).
const REACH_FIELDS: [&str; 6] = [
    "z1_pu",
    "z2_pu",
    "z3_pu",
    "outer_pu",
    "middle_pu",
    "inner_pu",
];

/// The `[[relays]]` field overriding ΔT_PSB (seconds).
const DELTA_T_PSB: &str = "delta_t_psb_s";

/// The top-level and `[relay]` fields of a network scenario.
pub fn params() -> Vec<Param> {
    let mut v = vec![Param::new(
        RELAYS,
        Kind::Choice(&["all_lines"]),
        D::Unset,
        "-",
        "\"all_lines\": a relay at both ends of every line (transformers left out); or list them in [[relays]]",
    )];
    v.extend(
        gfmswing_relay::settings::params()
            .into_iter()
            .map(|p| p.prefixed("relay")),
    );
    v.extend([
        Param::new(TRIPS, Kind::Bool, D::Bool(false), "-",
            "a relay's trip opens its end's breaker after breaker_time_s (closed loop); false: the relays only observe"),
        Param::new(BREAKER, Kind::float(0.0, 10.0), D::Float(0.05), "s", "breaker operating time, trip to open"),
        Param::new(RECLOSE, Kind::positive(1000.0), D::Unset, "s",
            "single-shot auto-reclose dead time, open to close (unset: no reclosing); a trip after the reclosure opens for good"),
        Param::new(BY_RULE, Kind::Bool, D::Bool(true), "-",
            "zones and blinders set by rule from each relay's line, its neighbours and its load (docs/network-relays.md §2); false: the [relay] values for every relay"),
    ]);
    v
}

/// The fields of one `[[relays]]` element.
pub fn element_params() -> Vec<Param> {
    let bus = |name: &'static str, doc: &'static str| {
        Param::new(
            name,
            Kind::Int {
                min: 1,
                max: 999_999,
            },
            D::Required,
            "-",
            doc,
        )
    };
    let mut v = vec![
        bus(
            "from",
            "the relay's bus (it looks into the branch towards `to`)",
        ),
        bus("to", "the branch's other bus"),
        Param::new(
            "ckt",
            Kind::Text,
            D::Text("1"),
            "-",
            "the branch's circuit id",
        ),
        Param::new(
            "scheme",
            Kind::Choice(SchemeKind::NAMES),
            D::Unset,
            "-",
            "power-swing scheme (unset: relay.psb.scheme)",
        ),
        Param::new(
            "trips_breaker",
            Kind::Bool,
            D::Unset,
            "-",
            "unset: relay.trips_breaker",
        ),
        Param::new(
            "breaker_time_s",
            Kind::float(0.0, 10.0),
            D::Unset,
            "s",
            "unset: relay.breaker_time_s",
        ),
        Param::new(
            "reclose_s",
            Kind::positive(1000.0),
            D::Unset,
            "s",
            "unset: relay.reclose_s",
        ),
        Param::new("by_rule", Kind::Bool, D::Unset, "-", "unset: relay.by_rule"),
        Param::new(
            DELTA_T_PSB,
            Kind::positive(10.0),
            D::Unset,
            "s",
            "ΔT_PSB, the OUT→MID timer (unset: by rule from the fastest swing, or relay.psb.delta_t_cycles)",
        ),
    ];
    let docs = [
        "zone 1 reach (unset: by rule or [relay])",
        "zone 2 reach",
        "zone 3 reach",
        "outer blinder's R intercept (left = −right)",
        "middle blinder's R intercept",
        "inner blinder's R intercept",
    ];
    for (f, d) in REACH_FIELDS.iter().zip(docs) {
        v.push(Param::new(*f, Kind::positive(100.0), D::Unset, "pu", d));
    }
    v
}

/// One relay of the plan: where, and how it is set.
#[derive(Debug, Clone, PartialEq)]
pub struct RelayEntry {
    pub at: RelayAt,
    pub scheme: Option<SchemeKind>,
    pub trips_breaker: bool,
    pub breaker_time_s: f64,
    pub reclose_s: Option<f64>,
    pub by_rule: bool,
    /// Overrides, `(field of REACH_FIELDS, value)`.
    pub overrides: Vec<(&'static str, f64)>,
    /// ΔT_PSB given, seconds.
    pub delta_t_psb_s: Option<f64>,
}

/// The relays of a scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct RelayPlan {
    /// The `[relay]` settings (at the network's nominal frequency unless given).
    pub base: RelaySettings,
    pub rules: Rules,
    pub entries: Vec<RelayEntry>,
}

/// A relay as built for a run: its settings and how they were obtained.
#[derive(Debug, Clone, PartialEq)]
pub struct BuiltRelay {
    pub relay: NetRelay,
    pub set_by: Vec<SetBy>,
    pub warnings: Vec<String>,
}

/// The relays of a resolved network scenario, placements checked against `net`; `None`
/// when the scenario has none.
pub fn plan(
    r: &Resolved,
    net: &Network,
    f_nominal_hz: f64,
) -> Result<Option<RelayPlan>, ConfigError> {
    let all = r.opt_text(RELAYS).is_some();
    let overrides = r.array(OVERRIDES);
    if !all && !overrides.is_empty() {
        return Err(r.array(OVERRIDES)[0]
            .invalid(
                "from",
                "relay_overrides apply to relays = \"all_lines\"; with [[relays]] give the fields there",
                "relays = \"all_lines\"",
            )
            .under(&format!("{OVERRIDES}.0.")));
    }
    let (listed, list_path) = if all {
        (overrides, OVERRIDES)
    } else {
        (r.array(RELAYS), RELAYS)
    };
    if !all && listed.is_empty() {
        if let Some(p) = params()
            .iter()
            .find(|p| p.path != RELAYS && r.is_given(&p.path))
        {
            return Err(r.invalid(
                &p.path,
                "relay settings are given but the scenario places no relay",
                "relays = \"all_lines\" or [[relays]] entries",
            ));
        }
        return Ok(None);
    }
    let mut base = RelaySettings::from_resolved(r, "relay")?;
    // Network relays are memory-polarised unless the scenario says otherwise
    // (docs/network-relays.md §3): a bolted fault at a relay's own bus has V = 0.
    if !r.is_given(POLARISATION) {
        base.polarisation = Polarisation::Memory;
    }
    if r.is_given(F_NOMINAL) {
        if base.f_nominal_hz != f_nominal_hz {
            return Err(r.invalid(
                F_NOMINAL,
                format!(
                    "the relays' nominal frequency {} Hz is not the network's {} Hz",
                    base.f_nominal_hz, f_nominal_hz
                ),
                format!("{f_nominal_hz} (or unset)"),
            ));
        }
    } else {
        base.f_nominal_hz = f_nominal_hz;
    }
    let default = |at: RelayAt| RelayEntry {
        at,
        scheme: None,
        trips_breaker: r.bool(TRIPS),
        breaker_time_s: r.f64(BREAKER),
        reclose_s: r.opt_f64(RECLOSE),
        by_rule: r.bool(BY_RULE),
        overrides: Vec::new(),
        delta_t_psb_s: None,
    };
    let mut entries: Vec<RelayEntry> = if all {
        all_lines(net).into_iter().map(default).collect()
    } else {
        Vec::new()
    };
    let mut overridden: Vec<usize> = Vec::new();
    for (k, e) in listed.iter().enumerate() {
        let under = |x: ConfigError| x.under(&format!("{list_path}.{k}."));
        let (from, to, ckt) = (
            e.int("from") as u32,
            e.int("to") as u32,
            e.text("ckt").to_string(),
        );
        let straight = BranchId {
            from,
            to,
            ckt: ckt.clone(),
        };
        let reversed = BranchId {
            from: to,
            to: from,
            ckt,
        };
        let at = if net.branch(&straight).is_some() {
            RelayAt {
                branch: straight,
                end: BranchEnd::From,
            }
        } else if net.branch(&reversed).is_some() {
            RelayAt {
                branch: reversed,
                end: BranchEnd::To,
            }
        } else {
            return Err(under(e.invalid(
                "from",
                format!("no branch {from}-{to} '{}' in the network", e.text("ckt")),
                "the buses and circuit of a branch of the network, `from` the relay's bus",
            )));
        };
        let mut entry = default(at.clone());
        if let Some(s) = e.opt_text("scheme") {
            entry.scheme = SchemeKind::parse(s);
        }
        if e.get("trips_breaker").is_some() {
            entry.trips_breaker = e.bool("trips_breaker");
        }
        if let Some(t) = e.opt_f64("breaker_time_s") {
            entry.breaker_time_s = t;
        }
        if let Some(t) = e.opt_f64("reclose_s") {
            entry.reclose_s = Some(t);
        }
        if e.get("by_rule").is_some() {
            entry.by_rule = e.bool("by_rule");
        }
        entry.overrides = REACH_FIELDS
            .iter()
            .filter_map(|f| e.opt_f64(f).map(|v| (*f, v)))
            .collect();
        entry.delta_t_psb_s = e.opt_f64(DELTA_T_PSB);
        // An override replaces the all_lines relay at the same place.
        match entries.iter().position(|x| x.at == at) {
            Some(i) if all && !overridden.contains(&i) => {
                entries[i] = entry;
                overridden.push(i);
            }
            Some(_) => {
                return Err(under(e.invalid(
                    "from",
                    format!("relay {} is listed twice", at.id()),
                    "one entry per branch end",
                )))
            }
            None if all => {
                return Err(under(e.invalid(
                    "from",
                    format!(
                    "relays = \"all_lines\" places no relay {} (only lines in service get relays)",
                    at.id()
                ),
                    "a line end",
                )))
            }
            None => entries.push(entry),
        }
    }
    Ok(Some(RelayPlan {
        base,
        rules: Rules::default(),
        entries,
    }))
}

/// Build every relay of `plan` on `net` with its power flow `pf`: settings by rule (or the
/// base), the scheme and the overrides applied, the blinders' nesting checked.
pub fn build(plan: &RelayPlan, net: &Network, pf: &Solution) -> Result<Vec<BuiltRelay>, String> {
    // The source impedances for ΔT_PSB by rule, once for every relay.
    let sources = if plan.entries.iter().any(|e| e.by_rule) {
        Some(Sources::new(net, pf, plan.rules.source_x_pu)?)
    } else {
        None
    };
    plan.entries
        .iter()
        .map(|e| {
            let id = e.at.id();
            let (mut s, mut set_by, mut warnings) = if e.by_rule {
                let pair = sources.as_ref().and_then(|x| x.pair(net, &e.at));
                let mut w = Vec::new();
                if pair.is_none() {
                    w.push(format!(
                        "relay {id}: no source behind an end of its line: ΔT_PSB is the \
                         [relay] value"
                    ));
                }
                let (s, u, mut w2) = by_rule(
                    net,
                    &e.at,
                    end_power(net, pf, &e.at),
                    pair,
                    &plan.base,
                    &plan.rules,
                )?;
                w.append(&mut w2);
                (s, u, w)
            } else {
                (plan.base.clone(), Vec::new(), Vec::new())
            };
            if let Some(k) = e.scheme {
                s = s.with_scheme(k);
            }
            for &(f, v) in &e.overrides {
                let zone = |z: ZoneId, s: &mut RelaySettings| {
                    if let Some(x) = s.zones.iter_mut().find(|x| x.zone == z) {
                        x.reach_pu = v;
                    }
                };
                match f {
                    "z1_pu" => zone(ZoneId::Z1, &mut s),
                    "z2_pu" => zone(ZoneId::Z2, &mut s),
                    "z3_pu" => zone(ZoneId::Z3, &mut s),
                    "outer_pu" => (s.outer.right_pu, s.outer.left_pu) = (v, -v),
                    "middle_pu" => (s.middle.right_pu, s.middle.left_pu) = (v, -v),
                    _ => (s.inner.right_pu, s.inner.left_pu) = (v, -v),
                }
                set_by.retain(|u| u.setting != setting_of(f));
                set_by.push(SetBy {
                    setting: setting_of(f),
                    value: v,
                    rule: "given ([[relays]])".into(),
                });
            }
            if let Some(v) = e.delta_t_psb_s {
                s.psb_delta_t_cycles = v * s.f_nominal_hz;
                set_by.retain(|u| u.setting != PSB_TIMER);
                set_by.push(SetBy {
                    setting: PSB_TIMER.into(),
                    value: v,
                    rule: "given ([[relays]])".into(),
                });
                warnings.retain(|w| !w.contains("ΔT_PSB"));
            }
            let (i, m, o) = (s.inner.right_pu, s.middle.right_pu, s.outer.right_pu);
            if !(i < m && m < o) {
                return Err(format!(
                    "relay {id}: its blinders must nest, INN < MID < OUT (R intercepts {i:.4}, \
                     {m:.4}, {o:.4} pu)"
                ));
            }
            Ok(BuiltRelay {
                relay: NetRelay {
                    at: e.at.clone(),
                    settings: s,
                    trips_breaker: e.trips_breaker,
                    breaker_time_s: e.breaker_time_s,
                    reclose_s: e.reclose_s,
                },
                set_by,
                warnings,
            })
        })
        .collect()
}

fn setting_of(f: &str) -> String {
    match f {
        "z1_pu" => "zones.Z1.reach_pu".into(),
        "z2_pu" => "zones.Z2.reach_pu".into(),
        "z3_pu" => "zones.Z3.reach_pu".into(),
        "outer_pu" => "blinders.outer.right_pu".into(),
        "middle_pu" => "blinders.middle.right_pu".into(),
        _ => "blinders.inner.right_pu".into(),
    }
}

/// One relay of a finished run: as built, what it did, and its verdict.
#[derive(Debug, Clone)]
pub struct RelayRun {
    pub built: BuiltRelay,
    pub report: RelayReport,
    pub verdict: NetVerdict,
}

/// What the network did, for the verdicts: each fault's window (to its removal, or to the
/// instant its line was open at both ends — by its own clearing times or by breakers —,
/// else the end of the run), loss of synchronism, the electrical centre.
pub fn truth(
    net: &Network,
    events: &[NetEvent],
    run: &NetRun,
    reports: &[RelayReport],
    t_end_s: f64,
) -> NetTruth {
    let mut faults = Vec::new();
    for e in events {
        let NetEvent::Fault {
            t_s,
            at,
            duration_s,
            clear,
            ..
        } = e
        else {
            continue;
        };
        let branch = match at {
            FaultAt::Branch { id, .. } => Some(id.clone()),
            FaultAt::Bus(_) => None,
        };
        let mut end = duration_s.map_or(t_end_s, |d| t_s + d);
        if let Some(b) = &branch {
            // Each end's first opening at or after the fault: its own clearing or a breaker.
            let mut opened = [f64::INFINITY; 2];
            for (id, ends, t) in clear {
                if id == b {
                    for (k, on) in ends.mask().into_iter().enumerate() {
                        if on && *t >= *t_s {
                            opened[k] = opened[k].min(*t);
                        }
                    }
                }
            }
            for r in reports.iter().filter(|r| &r.at.branch == b) {
                if let Some(t) = r.breaker_ops.iter().find(|o| o.1 == "open" && o.0 >= *t_s) {
                    let k = r.at.end_index();
                    opened[k] = opened[k].min(t.0);
                }
            }
            end = end.min(opened[0].max(opened[1]));
        }
        faults.push(FaultWindow {
            branch,
            start_s: *t_s,
            end_s: end,
        });
    }
    // Every opening and closing of a line end, from events, clearing and breakers.
    let mut switching: Vec<(&BranchId, usize, f64, bool)> = Vec::new();
    for e in events {
        match e {
            NetEvent::Fault { clear, .. } => {
                for (id, ends, t) in clear {
                    for (k, on) in ends.mask().into_iter().enumerate() {
                        if on {
                            switching.push((id, k, *t, false));
                        }
                    }
                }
            }
            NetEvent::Branch {
                t_s,
                id,
                ends,
                close,
            } => {
                for (k, on) in ends.mask().into_iter().enumerate() {
                    if on {
                        switching.push((id, k, *t_s, *close));
                    }
                }
            }
            _ => {}
        }
    }
    for r in reports {
        for (t, op) in &r.breaker_ops {
            switching.push((&r.at.branch, r.at.end_index(), *t, *op == "close"));
        }
    }
    switching.sort_by(|a, b| a.2.total_cmp(&b.2));
    let closed = |id: &BranchId, t: f64| -> bool {
        let mut ends = [true, true];
        for (b, k, ts, close) in &switching {
            if *ts > t {
                break;
            }
            if *b == id {
                ends[*k] = *close;
            }
        }
        ends[0] && ends[1]
    };
    NetTruth {
        faults,
        lost_synchronism: run.stability.lost_at_s.iter().any(Option::is_some),
        centre: electrical_centre(net, &run.trace.buses, &run.trace.t, &run.trace.v, &closed),
    }
}

/// Each relay's verdict against `truth`.
pub fn verdicts(
    built: Vec<BuiltRelay>,
    reports: Vec<RelayReport>,
    truth: &NetTruth,
) -> Vec<RelayRun> {
    built
        .into_iter()
        .zip(reports)
        .map(|(built, report)| {
            let z2 = built
                .relay
                .settings
                .zones
                .iter()
                .find(|z| z.zone == ZoneId::Z2)
                .map_or(f64::INFINITY, |z| z.delay_s);
            let verdict = net_verdict(&report.at.branch, &report.outcome, z2, truth);
            RelayRun {
                built,
                report,
                verdict,
            }
        })
        .collect()
}

/// A relay's entry in `summary.json`'s `relays`.
pub fn relay_json(r: &RelayRun) -> Json {
    let o = &r.report.outcome;
    let at = &r.report.at;
    json!({
        "id": r.report.id,
        "bus": at.bus(),
        "remote_bus": at.remote(),
        "branch": { "from": at.branch.from, "to": at.branch.to, "ckt": at.branch.ckt },
        "verdict": r.verdict.as_str(),
        "scheme": r.built.relay.settings.scheme.name(),
        "trips_breaker": r.built.relay.trips_breaker,
        "psb": o.psb,
        "ost": o.ost,
        "ost_count": o.ost_count,
        "zone_trips": o.zone_trips,
        "first_trip_s": o.first_trip_s,
        "entered_outer": o.entered_outer,
        "entered_middle": o.entered_middle,
        "entered_inner": o.entered_inner,
        "breaker_open_s": r.report.breaker_open_s,
        "breaker_ops": r.report.breaker_ops.iter().map(|(t, op)| json!({"t_s": t, "op": op})).collect::<Vec<_>>(),
        "warnings": r.built.warnings,
    })
}
