//! Network scenarios (issue 18): a scenario file with a `[network]` table runs the
//! multi-machine engine (`gfmswing-netsim`) instead of the SMIB. Every field is declared once
//! in [`schema`] (reference: `docs/network-scenario-reference.md`); files are relative to the
//! scenario file; inline `[[network.bus]]`… tables are read by `gfmswing-network`'s inline
//! reader (docs/network.md).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use gfmswing_model::apcl::Apcl;
use gfmswing_model::system::{limiter_settings, LimiterTable};
use gfmswing_netrelay::NetRelays;

use crate::netrelays::RelayRun;
use gfmswing_netsim::{
    DeviceKind, Devices, Ends, FaultAt, GfmLimiter, GfmSpec, InfiniteSpec, LoadModel, NetEvent,
    NetRun, Plant, RunOptions, SgSpec, ZipLoads,
};
use gfmswing_network::{
    dyr, inline, matpower, powerflow, raw, read_file, BranchId, BranchKind, DeviceId, Network,
    Solution, Warning,
};
use gfmswing_params::{
    ArraySpec, ConfigError, Default as D, Kind, Origin, Param, Resolved, Schema, Value, Variant,
};
use gfmswing_sim::adaptive::Tolerances;
use gfmswing_sim::{Integration, Method, Solver};
use num_complex::Complex64;
use serde_json::{json, Value as Json};

use crate::{read_text, Fidelity, StudyError};

const NAME: &str = "name";
const DESCRIPTION: &str = "description";
const FIDELITY: &str = "fidelity";
const RAW: &str = "network.raw";
const DYR: &str = "network.dyr";
const MATPOWER: &str = "network.matpower";
const LOAD_MODEL: &str = "network.load_model";
/// ZIP fractions: `network.zip.{p,q}_{z,i,p}`.
const ZIP_FRACTIONS: [[&str; 3]; 2] = [
    ["network.zip.p_z", "network.zip.p_i", "network.zip.p_p"],
    ["network.zip.q_z", "network.zip.q_i", "network.zip.q_p"],
];
const ZIP_BREAK: &str = "network.zip.v_break_pu";
const F_NOMINAL: &str = "network.f_nominal_hz";
const DEFAULT_MACHINE: &str = "network.default_machine";
const DEF_H: &str = "network.default_classical.h_s";
const GFM_COUNT: &str = "network.gfm_count";
const LAYOUT: &str = "network.layout";
const DEF_D: &str = "network.default_classical.d_pu";
const DEF_X: &str = "network.default_classical.x_d_prime_pu";
const DEF_MBASE: &str = "network.default_classical.mbase";
/// The loading of a default machine whose base follows its dispatch (`mbase = "dispatch"`).
const DISPATCH_LOADING: f64 = 0.8;
const PF_TOL: &str = "network.powerflow.tolerance_pu";
const PF_QLIM: &str = "network.powerflow.enforce_q_limits";
const TRACE_INTERVAL: &str = "outputs.trace_interval_s";

/// The inline network tables, read by `gfmswing_network::inline`.
const INLINE: [&str; 6] = [
    "network.sbase_mva",
    "network.bus",
    "network.load",
    "network.shunt",
    "network.gen",
    "network.branch",
];

/// Whether `text` is a network scenario (has a top-level `network` table).
pub fn is_network_scenario(text: &str) -> bool {
    toml::de::DeTable::parse(text)
        .map(|t| t.get_ref().get("network").is_some())
        .unwrap_or(false)
}

fn at(bus_doc: &'static str) -> [Param; 2] {
    [
        Param::new(
            "bus",
            Kind::Int {
                min: 1,
                max: 999_999,
            },
            D::Required,
            "-",
            bus_doc,
        ),
        Param::new(
            "id",
            Kind::Text,
            D::Text("1"),
            "-",
            "the generator's id at that bus (RAW `ID`)",
        ),
    ]
}

fn branch_params() -> [Param; 3] {
    [
        Param::new(
            "branch.from",
            Kind::Int {
                min: 1,
                max: 999_999,
            },
            D::Unset,
            "-",
            "branch: from bus",
        ),
        Param::new(
            "branch.to",
            Kind::Int {
                min: 1,
                max: 999_999,
            },
            D::Unset,
            "-",
            "branch: to bus",
        ),
        Param::new(
            "branch.ckt",
            Kind::Text,
            D::Text("1"),
            "-",
            "branch: circuit id",
        ),
    ]
}

fn t_param() -> Param {
    Param::new(
        "t_s",
        Kind::float(0.0, 1e5),
        D::Required,
        "s",
        "time of the event",
    )
}

/// The network scenario schema.
pub fn schema() -> Schema {
    let mut s = Schema::new();
    s.extend([
        Param::new(NAME, Kind::Text, D::Unset, "-", "a label for reports (default: the file name)"),
        Param::new(DESCRIPTION, Kind::Text, D::Unset, "-", "free text, copied into summary.json"),
        Param::new(FIDELITY, Kind::Choice(Fidelity::NAMES), D::Text("phasor"), "-",
            "simulation model: only phasor on networks (emt is refused)"),
        Param::new(RAW, Kind::Text, D::Unset, "-", "PSS/E RAW file (v32–35), relative to the scenario file"),
        Param::new(DYR, Kind::Text, D::Unset, "-", "PSS/E DYR file: GENCLS records become classical machines"),
        Param::new(MATPOWER, Kind::Text, D::Unset, "-", "MATPOWER case file (instead of raw)"),
        Param::new(LOAD_MODEL, Kind::Choice(&["constant_impedance", "zip"]), D::Text("constant_impedance"), "-",
            "loads in the dynamics: constant impedance at the power-flow voltage, or zip (network.zip.*; docs/network.md N19a)"),
        Param::new(ZIP_FRACTIONS[0][0], Kind::float(-10.0, 10.0), D::Unset, "-",
            "zip: fraction of each load's P (at its power-flow voltage) that is constant impedance; p_z + p_i + p_p = 1 (unset: each load's own YP, IP, PL from the file)"),
        Param::new(ZIP_FRACTIONS[0][1], Kind::float(-10.0, 10.0), D::Unset, "-", "zip: fraction of P that is constant current"),
        Param::new(ZIP_FRACTIONS[0][2], Kind::float(-10.0, 10.0), D::Unset, "-", "zip: fraction of P that is constant power"),
        Param::new(ZIP_FRACTIONS[1][0], Kind::float(-10.0, 10.0), D::Unset, "-",
            "zip: fraction of each load's Q that is constant impedance; q_z + q_i + q_p = 1 (unset: the file's YQ, IQ, QL)"),
        Param::new(ZIP_FRACTIONS[1][1], Kind::float(-10.0, 10.0), D::Unset, "-", "zip: fraction of Q that is constant current"),
        Param::new(ZIP_FRACTIONS[1][2], Kind::float(-10.0, 10.0), D::Unset, "-", "zip: fraction of Q that is constant power"),
        Param::new(ZIP_BREAK, Kind::Float { min: 0.0, max: 1.5, min_exclusive: true, max_exclusive: true }, D::Float(0.7), "pu",
            "zip: below this voltage the current and power parts become the impedance drawing their power at it (PSS/E's PQBRAK default 0.7)"),
        Param::new(F_NOMINAL, Kind::float(1.0, 1000.0), D::Unset, "Hz",
            "nominal frequency (unset: the RAW file's BASFRQ, else 60 Hz)"),
        Param::new(DEFAULT_MACHINE, Kind::Choice(&["none", "classical"]), D::Text("none"), "-",
            "generators with no dynamic model: none (an error names them) or a classical machine with the default_classical values on the generator's MBASE"),
        Param::new(GFM_COUNT, Kind::Int { min: 0, max: 100_000 }, D::Unset, "-",
            "use only the first k [[network.gfm]] entries (the others keep the model the files or network.default_machine give them): sweeps over the IBR share (unset: all)"),
        Param::new(DEF_H, Kind::positive(1000.0), D::Float(5.0), "s", "default classical machine: H on its MBASE"),
        Param::new(DEF_MBASE, Kind::Choice(&["file", "dispatch"]), D::Text("file"), "-",
            "default classical machine's MVA base: the file's MBASE, or dispatch: at least its scheduled |P + jQ| / 0.8 (files such as MATPOWER's case39 give every generator 100 MVA, on which H and X′d describe a machine far too small for its dispatch)"),
        Param::new(DEF_D, Kind::float(0.0, 1000.0), D::Float(0.0), "pu", "default classical machine: D on its MBASE"),
        Param::new(DEF_X, Kind::positive(10.0), D::Float(0.3), "pu",
            "default classical machine: X′d on its MBASE when the generator has no ZSORCE"),
        Param::new(PF_TOL, Kind::Float { min: 1e-13, max: 1e-3, min_exclusive: false, max_exclusive: false }, D::Float(1e-10), "pu", "power flow: largest mismatch accepted"),
        Param::new(PF_QLIM, Kind::Bool, D::Bool(false), "-", "power flow: switch PV buses at their Q limits to PQ"),
        Param::new(TRACE_INTERVAL, Kind::Float { min: 1e-5, max: 10.0, min_exclusive: false, max_exclusive: false },
            D::Float(0.01), "s", "rows of machines.* and buses.* every this many seconds (plus both rows of every event instant)"),
    ]);
    s.extend(Solver::params());
    s.extend(Integration::params());
    s.extend(crate::netrelays::params());
    s.opaque.extend(INLINE.iter().map(|p| p.to_string()));
    let mut gfm =
        at("bus of the generator the GFM replaces (or where it is added, with p_mw)").to_vec();
    gfm.extend([
        Param::new("p_mw", Kind::float(-1e5, 1e5), D::Unset, "MW",
            "an added GFM (no generator BUS:ID in the network): its dispatch, a new generator of the power flow (the bus keeps its type; at a PQ bus P + jQ are injected as scheduled)"),
        Param::new("q_mvar", Kind::float(-1e5, 1e5), D::Float(0.0), "Mvar", "an added GFM: its reactive dispatch"),
        Param::new("mbase_mva", Kind::positive(1e6), D::Unset, "MVA", "the GFM's own base (unset: the generator's MBASE)"),
        Param::new("z_c_pu", Kind::float(0.0, 10.0), D::Float(0.16), "pu",
            "coupling impedance converter → bus, magnitude on the own base (Table I's Z_tr by default; 0 when the transformer is a branch)"),
        Param::new("z_c_deg", Kind::float(-90.0, 90.0), D::Float(88.57), "deg", "coupling impedance angle"),
    ]);
    gfm.extend(Apcl::params());
    gfm.extend(LimiterTable::params());
    let mut sg = at("bus of the generator").to_vec();
    sg.extend([
        Param::new(
            "mbase_mva",
            Kind::positive(1e6),
            D::Unset,
            "MVA",
            "machine base (unset: the generator's MBASE)",
        ),
        Param::new(
            "h_s",
            Kind::positive(1000.0),
            D::Required,
            "s",
            "inertia constant H on the machine base",
        ),
        Param::new(
            "d_pu",
            Kind::float(0.0, 1000.0),
            D::Float(0.0),
            "pu",
            "damping D (pu power per pu speed) on the machine base",
        ),
        Param::new(
            "x_d_prime_pu",
            Kind::positive(10.0),
            D::Unset,
            "pu",
            "X′d on the machine base (unset: the generator's ZSORCE)",
        ),
        Param::new(
            "r_a_pu",
            Kind::float(0.0, 10.0),
            D::Unset,
            "pu",
            "armature resistance (unset: ZSORCE's R, or 0)",
        ),
    ]);
    let mut inf = at("bus of the generator the infinite bus replaces").to_vec();
    inf.extend([
        Param::new(
            "r_pu",
            Kind::float(0.0, 10.0),
            D::Float(0.0),
            "pu",
            "EMF's series resistance, system base",
        ),
        Param::new(
            "x_pu",
            Kind::float(0.0, 10.0),
            D::Float(0.0),
            "pu",
            "EMF's series reactance, system base (r = x = 0: the bus voltage is held)",
        ),
    ]);
    let untagged = |path: &str, doc: &'static str, params: Vec<Param>| ArraySpec {
        path: path.into(),
        discriminator: "",
        doc,
        variants: vec![Variant {
            name: "",
            doc,
            params,
        }],
    };
    s.arrays.push(untagged(
        "network.gfm",
        "GFM inverters, each in place of a generator (its power-flow dispatch is its P0).",
        gfm,
    ));
    s.arrays.push(untagged(
        "network.sg",
        "Classical machines (in place of a DYR record or where there is none).",
        sg,
    ));
    s.arrays.push(untagged(
        LAYOUT,
        "Bus coordinates for the one-line diagram (oneline.svg, the report): buses given are drawn there (y up, any units, the same scale on both axes); buses left out go beside their neighbours. None: a deterministic layout.",
        vec![
            Param::new("bus", Kind::Int { min: 1, max: 999_999 }, D::Required, "-", "the bus"),
            Param::new("x", Kind::float(-1e9, 1e9), D::Required, "-", "its horizontal position"),
            Param::new("y", Kind::float(-1e9, 1e9), D::Required, "-", "its vertical position (up)"),
        ],
    ));
    s.arrays.push(untagged(
        "network.infinite",
        "Infinite buses, each in place of a generator.",
        inf,
    ));
    s.arrays.push(untagged(
        crate::netrelays::RELAYS,
        "Distance relays, each at one end of a branch (docs/network-relays.md).",
        crate::netrelays::element_params(),
    ));
    s.arrays.push(untagged(
        crate::netrelays::OVERRIDES,
        "With relays = \"all_lines\": settings of single relays, each entry naming its end like a [[relays]] entry.",
        crate::netrelays::element_params(),
    ));
    s.arrays.push(ArraySpec {
        path: "events".into(),
        discriminator: "kind",
        doc: "Network events, in any order.",
        variants: event_variants(),
    });
    s
}

fn event_variants() -> Vec<Variant> {
    let dev = |doc: &'static str| {
        [
            Param::new(
                "bus",
                Kind::Int {
                    min: 1,
                    max: 999_999,
                },
                D::Required,
                "-",
                doc,
            ),
            Param::new("id", Kind::Text, D::Text("1"), "-", "device id at that bus"),
        ]
    };
    let mut fault = vec![
        t_param(),
        Param::new(
            "bus",
            Kind::Int {
                min: 1,
                max: 999_999,
            },
            D::Unset,
            "-",
            "faulted bus (or give branch)",
        ),
    ];
    fault.extend(branch_params());
    fault.extend([
        Param::new(
            "m",
            // Nearer an end than 1e-4 of the line the fault point's section admittance
            // swamps the network's (m = 1e-300 overflowed its factorisation): a bus fault.
            Kind::Float {
                min: 1e-4,
                max: 1.0 - 1e-4,
                min_exclusive: false,
                max_exclusive: false,
            },
            D::Float(0.5),
            "-",
            "branch fault: position from the from end (nearer an end: fault the bus)",
        ),
        Param::new(
            "r_f_pu",
            Kind::float(0.0, 1e3),
            D::Float(0.0),
            "pu",
            "fault resistance, system base",
        ),
        Param::new(
            "x_f_pu",
            Kind::float(0.0, 1e3),
            D::Float(0.0),
            "pu",
            "fault reactance, system base (r_f = x_f = 0: bolted)",
        ),
        Param::new(
            "duration_s",
            Kind::positive(1e5),
            D::Unset,
            "s",
            "removal of the fault after this time (unset: it stays)",
        ),
        Param::new(
            "open_from_s",
            Kind::float(0.0, 1e5),
            D::Unset,
            "s",
            "branch fault: open the branch's from end at this time",
        ),
        Param::new(
            "open_to_s",
            Kind::float(0.0, 1e5),
            D::Unset,
            "s",
            "branch fault: open the branch's to end at this time",
        ),
    ]);
    let branch_ev = || {
        let mut v = vec![t_param()];
        v.extend(branch_params());
        v.push(Param::new(
            "end",
            Kind::Choice(&["both", "from", "to"]),
            D::Text("both"),
            "-",
            "which end(s)",
        ));
        v
    };
    let with = |base: [Param; 2], extra: Vec<Param>| {
        let mut v = vec![t_param()];
        v.extend(base);
        v.extend(extra);
        v
    };
    vec![
        Variant {
            name: "fault",
            doc: "Three-phase fault at a bus or inside a line.",
            params: fault,
        },
        Variant {
            name: "branch_trip",
            doc: "Open a branch at one or both ends.",
            params: branch_ev(),
        },
        Variant {
            name: "branch_close",
            doc: "Close (reclose) a branch at one or both ends.",
            params: branch_ev(),
        },
        Variant {
            name: "generator_trip",
            doc: "Take a device (GFM, machine, infinite bus) out of service.",
            params: with(dev("bus of the device"), vec![]),
        },
        Variant {
            name: "load_step",
            doc: "Add P + jQ (drawn at 1 pu) to a load's admittance.",
            params: with(
                dev("bus of the load"),
                vec![
                    Param::new(
                        "dp_mw",
                        Kind::float(-1e5, 1e5),
                        D::Float(0.0),
                        "MW",
                        "active power step at 1 pu voltage",
                    ),
                    Param::new(
                        "dq_mvar",
                        Kind::float(-1e5, 1e5),
                        D::Float(0.0),
                        "Mvar",
                        "reactive power step at 1 pu voltage",
                    ),
                ],
            ),
        },
        Variant {
            name: "p0_step",
            doc: "Step a GFM's power set-point.",
            params: with(
                dev("bus of the GFM"),
                vec![Param::new(
                    "dp_pu",
                    Kind::float(-10.0, 10.0),
                    D::Required,
                    "pu",
                    "step of P0 on the GFM's own base",
                )],
            ),
        },
        Variant {
            name: "phase_jump",
            doc: "Jump a GFM's internal angle or an infinite bus's EMF angle.",
            params: with(
                dev("bus of the GFM or infinite bus"),
                vec![Param::new(
                    "jump_rad",
                    Kind::float(-6.3, 6.3),
                    D::Required,
                    "rad",
                    "angle jump",
                )],
            ),
        },
        Variant {
            name: "voltage_step",
            doc: "Step an infinite bus's EMF magnitude.",
            params: with(
                dev("bus of the infinite bus"),
                vec![Param::new(
                    "dv_pu",
                    Kind::float(-2.0, 2.0),
                    D::Required,
                    "pu",
                    "EMF magnitude step",
                )],
            ),
        },
    ]
}

/// Bus coordinates: bus number → (x, y).
pub type Coords = BTreeMap<u32, (f64, f64)>;

/// A validated network scenario.
#[derive(Debug, Clone)]
pub struct NetworkScenario {
    pub file: String,
    pub name: String,
    pub description: Option<String>,
    pub network: Network,
    /// What the readers skipped (sections, records).
    pub warnings: Vec<Warning>,
    /// Where the network came from.
    pub source: String,
    pub devices: Devices,
    pub events: Vec<NetEvent>,
    pub options: RunOptions,
    pub f_nominal_hz: f64,
    /// How loads behave in the dynamics (`network.load_model`, `network.zip.*`).
    pub loads: LoadModel,
    /// The relays (`relays`, `[[relays]]`, `[relay]`), if any.
    pub relays: Option<crate::netrelays::RelayPlan>,
    /// Bus coordinates for the one-line diagram (`[[network.layout]]`), if given.
    pub coords: Option<Coords>,
    pub powerflow: powerflow::Options,
    pub resolved: Resolved,
    /// The DYR file the classical machines were read from, if any (messages name its
    /// records).
    pub dyr: Option<PathBuf>,
}

/// A finished network run.
#[derive(Debug, Clone)]
pub struct NetworkRunResult {
    pub run: NetRun,
    /// Every relay as built and what it did, in the order placed (empty: no relays).
    pub relays: Vec<RelayRun>,
    /// The lines holding the electrical centre (computed with relays only).
    pub electrical_centre: Vec<BranchId>,
    pub powerflow: Solution,
    pub summary: Json,
}

fn opt_int(r: &Resolved, path: &str) -> Option<i64> {
    match r.get(path) {
        Some(Value::Int(i)) => Some(*i),
        _ => None,
    }
}

impl NetworkScenario {
    pub fn load(
        path: &Path,
        overrides: &[(String, String)],
    ) -> Result<NetworkScenario, StudyError> {
        let text = read_text(path)?;
        Self::from_text(&path.display().to_string(), &text, path.parent(), overrides)
    }

    /// Validate network scenario text; `dir` resolves the file paths.
    pub fn from_text(
        file: &str,
        text: &str,
        dir: Option<&Path>,
        overrides: &[(String, String)],
    ) -> Result<NetworkScenario, StudyError> {
        let mut r = Resolved::from_toml(&schema(), file, text)?;
        r.apply_overrides(overrides)?;
        Self::from_resolved(file, text, r, dir)
    }

    /// Validate a network scenario's values `r` (read from `text`, which holds any inline
    /// network tables; a sweep point is its base's values with the axes set); `dir`
    /// resolves the file paths.
    pub fn from_resolved(
        file: &str,
        text: &str,
        r: Resolved,
        dir: Option<&Path>,
    ) -> Result<NetworkScenario, StudyError> {
        r.check_complete()?;
        if r.text(FIDELITY) == "emt" {
            return Err(r
                .invalid(
                    FIDELITY,
                    "the EMT model does not run on networks yet",
                    "phasor",
                )
                .into());
        }
        let loads = load_model(&r)?;
        let path_of = |rel: &str| -> PathBuf {
            dir.map(|d| d.join(rel))
                .unwrap_or_else(|| PathBuf::from(rel))
        };
        let inline_given = INLINE[1..].iter().any(|k| {
            toml::de::DeTable::parse(text)
                .ok()
                .and_then(|t| {
                    t.get_ref().get("network").map(|n| match n.get_ref() {
                        toml::de::DeValue::Table(t) => {
                            t.get(k.trim_start_matches("network.")).is_some()
                        }
                        _ => false,
                    })
                })
                .unwrap_or(false)
        });
        let (read, source) = match (r.opt_text(RAW), r.opt_text(MATPOWER), inline_given) {
            (Some(_), Some(_), _) => {
                return Err(r.invalid(MATPOWER, "both network.raw and network.matpower are given", "one of them").into())
            }
            (Some(f), None, false) => {
                let p = path_of(f);
                (read_file(&p, raw::parse)?, p.display().to_string())
            }
            (None, Some(f), false) => {
                let p = path_of(f);
                (read_file(&p, matpower::parse)?, p.display().to_string())
            }
            (None, None, true) => (inline::parse(text, file)?, format!("{file} [network]")),
            (_, _, true) => {
                return Err(r
                    .invalid(
                        if r.opt_text(RAW).is_some() { RAW } else { MATPOWER },
                        "a network file and inline [[network.bus]]… tables are both given",
                        "a file or inline tables",
                    )
                    .into())
            }
            (None, None, false) => {
                return Err(ConfigError::Missing {
                    file: file.to_string(),
                    field: RAW.into(),
                    meaning: "the network: network.raw, network.matpower or inline [[network.bus]], [[network.branch]], … tables".into(),
                }
                .into())
            }
        };
        let mut network = read.network;
        check_gfms_left_out(&r, &network)?;
        add_gfms(&r, &mut network)?;
        let dyr = r.opt_text(DYR).map(path_of);
        let devices = devices(&r, &network, dyr.clone())?;
        let events = events(&r, &network, &devices)?;
        let solver = Solver::from_resolved(&r);
        // An event at or after the end would never happen: refused, as on the SMIB.
        for (k, e) in r.array("events").iter().enumerate() {
            let t_s = e.f64("t_s");
            if t_s >= solver.t_end_s {
                return Err(e
                    .invalid(
                        "t_s",
                        format!("event at {t_s} s is not before the end of the run"),
                        format!("[0, {}) s (solver.t_end_s)", solver.t_end_s),
                    )
                    .under(&format!("events.{k}."))
                    .into());
            }
        }
        let integration = Integration::from_resolved(&r);
        if integration.method == Method::Rk4 {
            return Err(r
                .invalid(
                    "solver.method",
                    "networks run on the adaptive engine only",
                    "dopri5",
                )
                .into());
        }
        let f_nominal_hz = r
            .opt_f64(F_NOMINAL)
            .or(network.f_nominal_hz)
            .unwrap_or(60.0);
        let relays = crate::netrelays::plan(&r, &network, f_nominal_hz)?;
        let coords = coordinates(&r, &network)?;
        check_memory(
            &r,
            solver.t_end_s,
            r.f64(TRACE_INTERVAL),
            devices.gfm.len() + devices.sg.len() + devices.infinite.len(),
            network.buses.len(),
            events.len(),
            relays
                .as_ref()
                .map(|p| (p.entries.len(), p.base.processing_interval_s)),
        )?;
        let name = r.opt_text(NAME).map(str::to_string).unwrap_or_else(|| {
            Path::new(file)
                .file_stem()
                .map_or(file.to_string(), |s| s.to_string_lossy().into_owned())
        });
        Ok(NetworkScenario {
            dyr,
            file: file.to_string(),
            name,
            description: r.opt_text(DESCRIPTION).map(str::to_string),
            options: RunOptions {
                t_end_s: solver.t_end_s,
                tol: Tolerances {
                    rtol: integration.rtol,
                    atol: integration.atol,
                    h_max: integration.h_max_s,
                    h_held_max: 16.0 * solver.step_s,
                },
                rows_s: r.f64(TRACE_INTERVAL),
                h_first_s: solver.step_s,
            },
            powerflow: powerflow::Options {
                tolerance_pu: r.f64(PF_TOL),
                enforce_q_limits: r.bool(PF_QLIM),
                ..powerflow::Options::default()
            },
            warnings: read.warnings,
            source,
            network,
            devices,
            events,
            f_nominal_hz,
            loads,
            relays,
            coords,
            resolved: r,
        })
    }
}

/// Refuse a network run whose rows (`outputs.trace_interval_s`: time, five numbers per
/// device, a complex voltage per bus) and, with relays, whose recorded measurements (one
/// `(t, Z)` per relay per processing instant, 32 B) would exceed the memory limit of a
/// run's trace ([`crate::scenario::max_trace_mb`], `GFMSWING_MAX_TRACE_MB`): it would grow
/// until the machine runs out of memory (docs/equations.md §8.4).
fn check_memory(
    r: &Resolved,
    t_end_s: f64,
    rows_s: f64,
    devices: usize,
    buses: usize,
    events: usize,
    relays: Option<(usize, f64)>,
) -> Result<(), StudyError> {
    let limit_mb = crate::scenario::max_trace_mb()?;
    let rows = t_end_s / rows_s + 2.0 * events as f64 + 2.0;
    let row_bytes = 8.0 + 40.0 * devices as f64 + 16.0 * buses as f64;
    let (n_relays, interval) = relays.unwrap_or((0, f64::INFINITY));
    let measurements = (t_end_s / interval + 1.0) * n_relays as f64 * 32.0;
    let mb = (rows * row_bytes + measurements) / (1024.0 * 1024.0);
    if mb <= limit_mb {
        return Ok(());
    }
    let field = [TRACE_INTERVAL, "relay.processing_interval_s"]
        .into_iter()
        .find(|f| matches!(r.origin(f), Origin::Override))
        .unwrap_or("solver.t_end_s");
    Err(r
        .invalid(
            field,
            format!(
                "solver.t_end_s = {t_end_s} s with a row every {rows_s} s ({devices} devices, \
                 {buses} buses) and {n_relays} relays measuring every {interval} s needs about \
                 {mb:.0} MB for the rows and the relays' measurements, above the limit of \
                 {limit_mb} MB ({})",
                crate::scenario::MAX_TRACE_MB_VAR
            ),
            format!(
                "a shorter solver.t_end_s or longer intervals (about {:.0}× less), or raise {}",
                (mb / limit_mb).ceil(),
                crate::scenario::MAX_TRACE_MB_VAR
            ),
        )
        .into())
}

/// `network.load_model` and `network.zip.*` (N19, N19a): the ZIP fields only with `zip`,
/// each set of fractions given whole and summing to 1.
fn load_model(r: &Resolved) -> Result<LoadModel, StudyError> {
    let zip_fields = ZIP_FRACTIONS.iter().flatten().chain([&ZIP_BREAK]);
    if r.text(LOAD_MODEL) != "zip" {
        if let Some(f) = zip_fields.into_iter().find(|f| r.is_given(f)) {
            return Err(r
                .invalid(
                    f,
                    "ZIP settings apply only to network.load_model = \"zip\"",
                    "unset",
                )
                .into());
        }
        return Ok(LoadModel::ConstantImpedance);
    }
    let mut fr = [None, None];
    for (k, set) in ZIP_FRACTIONS.iter().enumerate() {
        let vals: Vec<Option<f64>> = set.iter().map(|f| r.opt_f64(f)).collect();
        if vals.iter().all(Option::is_none) {
            continue;
        }
        if let Some(i) = vals.iter().position(Option::is_none) {
            return Err(r
                .invalid(
                    set[i],
                    format!("missing: give all of {} or none", set.join(", ")),
                    "a number",
                )
                .into());
        }
        let c = [
            vals[0].unwrap_or(0.0),
            vals[1].unwrap_or(0.0),
            vals[2].unwrap_or(0.0),
        ];
        let sum: f64 = c.iter().sum();
        if (sum - 1.0).abs() > 1e-9 {
            return Err(r
                .invalid(
                    set[2],
                    format!("the fractions {} sum to {sum}", set.join(" + ")),
                    "fractions summing to 1",
                )
                .into());
        }
        fr[k] = Some(c);
    }
    Ok(LoadModel::Zip(ZipLoads {
        p: fr[0],
        q: fr[1],
        v_break_pu: r.f64(ZIP_BREAK),
    }))
}

/// `[[network.layout]]`: each bus of the network at most once.
fn coordinates(r: &Resolved, net: &Network) -> Result<Option<Coords>, StudyError> {
    let entries = r.array(LAYOUT);
    if entries.is_empty() {
        return Ok(None);
    }
    let mut out = BTreeMap::new();
    for (k, e) in entries.iter().enumerate() {
        let bus = e.int("bus") as u32;
        let under = |x: ConfigError| x.under(&format!("{LAYOUT}.{k}."));
        if !net.buses.iter().any(|b| b.number == bus) {
            return Err(under(e.invalid(
                "bus",
                format!("no bus {bus} in the network"),
                "a bus of the network",
            ))
            .into());
        }
        if out.insert(bus, (e.f64("x"), e.f64("y"))).is_some() {
            return Err(under(e.invalid(
                "bus",
                format!("bus {bus} is placed twice"),
                "each bus once",
            ))
            .into());
        }
    }
    Ok(Some(out))
}

/// The `[[network.gfm]]` entries in use: the first `network.gfm_count` of them.
fn gfm_entries(r: &Resolved) -> Result<&[Resolved], StudyError> {
    let all = r.array("network.gfm");
    match opt_int(r, GFM_COUNT) {
        None => Ok(all),
        Some(k) if k as usize <= all.len() => Ok(&all[..k as usize]),
        Some(k) => Err(r
            .invalid(
                GFM_COUNT,
                format!(
                    "{k} GFMs asked for, {} [[network.gfm]] entries given",
                    all.len()
                ),
                format!("[0, {}]", all.len()),
            )
            .into()),
    }
}

/// The `[[network.gfm]]` entries that `network.gfm_count` leaves out must still name a
/// generator of the network (or, with `p_mw`, a bus to add one at): a sweep over the count
/// would otherwise meet the mistake only at its larger counts, as failed rows.
fn check_gfms_left_out(r: &Resolved, net: &Network) -> Result<(), StudyError> {
    let all = r.array("network.gfm");
    let used = gfm_entries(r)?.len();
    for (k, e) in all.iter().enumerate().skip(used) {
        let id = DeviceId {
            bus: e.int("bus") as u32,
            id: e.text("id").to_string(),
        };
        let known = if e.opt_f64("p_mw").is_some() {
            net.buses.iter().any(|b| b.number == id.bus)
        } else {
            net.generator(&id).is_some()
        };
        if !known {
            return Err(e
                .invalid(
                    "bus",
                    format!(
                        "there is no generator {id} in the network (this entry is past \
                         network.gfm_count = {used}, but a count that includes it would fail)"
                    ),
                    "the BUS and ID of a generator of the network (or p_mw and a bus)",
                )
                .under(&format!("network.gfm.{k}."))
                .into());
        }
    }
    Ok(())
}

/// GFMs with `p_mw` are added as new generators (issue 18 item 2: "replacing the generator
/// there or added").
fn add_gfms(r: &Resolved, net: &mut Network) -> Result<(), StudyError> {
    for (k, e) in gfm_entries(r)?.iter().enumerate() {
        let under = |x: ConfigError| x.under(&format!("network.gfm.{k}."));
        let Some(p_mw) = e.opt_f64("p_mw") else {
            continue;
        };
        let id = DeviceId {
            bus: e.int("bus") as u32,
            id: e.text("id").to_string(),
        };
        if net.generator(&id).is_some() {
            return Err(under(e.invalid(
                "p_mw",
                format!("generator {id} exists: a GFM in its place takes its dispatch"),
                "unset, or a new BUS:ID",
            ))
            .into());
        }
        let Some(bus) = net.buses.iter().find(|b| b.number == id.bus) else {
            return Err(under(e.invalid(
                "bus",
                format!("no bus {} in the network", id.bus),
                "a bus of the network",
            ))
            .into());
        };
        let Some(mbase) = e.opt_f64("mbase_mva") else {
            return Err(ConfigError::Missing {
                file: r.file.clone(),
                field: format!("network.gfm.{k}.mbase_mva"),
                meaning: "the added GFM's MVA base; allowed: (0, 1000000] MVA".into(),
            }
            .into());
        };
        net.generators.push(gfmswing_network::Generator {
            id,
            in_service: true,
            p_pu: p_mw / net.sbase_mva,
            q_pu: e.f64("q_mvar") / net.sbase_mva,
            q_max_pu: f64::INFINITY,
            q_min_pu: f64::NEG_INFINITY,
            v_set_pu: bus.vm_pu,
            mbase_mva: mbase,
            zsource_mbase: None,
        });
    }
    Ok(())
}

/// The devices: `[[network.gfm]]`, `[[network.sg]]`, `[[network.infinite]]`, then the DYR's
/// GENCLS records for generators not given one, then the default machine.
fn devices(r: &Resolved, net: &Network, dyr_path: Option<PathBuf>) -> Result<Devices, StudyError> {
    let mut d = Devices::default();
    let mut taken: Vec<(DeviceId, String)> = Vec::new();
    let gen_at = |e: &Resolved,
                  array: &str,
                  k: usize|
     -> Result<(DeviceId, &gfmswing_network::Generator), ConfigError> {
        let id = DeviceId {
            bus: e.int("bus") as u32,
            id: e.text("id").to_string(),
        };
        match net.generator(&id) {
            Some(g) if g.in_service => Ok((id, g)),
            Some(_) => Err(e
                .invalid(
                    "bus",
                    format!("generator {id} is out of service"),
                    "an in-service generator",
                )
                .under(&format!("{array}.{k}."))),
            None => Err(e
                .invalid(
                    "bus",
                    format!("there is no generator {id} in the network"),
                    "the BUS and ID of a generator of the network",
                )
                .under(&format!("{array}.{k}."))),
        }
    };
    let mut claim =
        |id: &DeviceId, e: &Resolved, array: &str, k: usize| -> Result<(), ConfigError> {
            if let Some((_, by)) = taken.iter().find(|(t, _)| t == id) {
                return Err(e
                    .invalid(
                        "bus",
                        format!("generator {id} already has a model ({by})"),
                        "one model per generator",
                    )
                    .under(&format!("{array}.{k}.")));
            }
            taken.push((id.clone(), format!("{array}.{k}")));
            Ok(())
        };
    for (k, e) in gfm_entries(r)?.iter().enumerate() {
        let (id, g) = gen_at(e, "network.gfm", k)?;
        claim(&id, e, "network.gfm", k)?;
        if e.is_given("controls.p0_pu") {
            return Err(e
                .invalid(
                    "controls.p0_pu",
                    "a GFM's P0 is its generator's power-flow dispatch",
                    "unset (set the generator's P)",
                )
                .under(&format!("network.gfm.{k}."))
                .into());
        }
        let settings = limiter_settings(e).map_err(|x| x.under(&format!("network.gfm.{k}.")))?;
        let kind = LimiterTable::from_resolved(e).kind;
        d.gfm.push(GfmSpec {
            id,
            mbase_mva: e.opt_f64("mbase_mva").unwrap_or(g.mbase_mva),
            apcl: Apcl::from_resolved(e),
            limiter: GfmLimiter::Settings { kind, settings },
            z_c_pu: Complex64::from_polar(e.f64("z_c_pu"), e.f64("z_c_deg").to_radians()),
        });
    }
    for (k, e) in r.array("network.sg").iter().enumerate() {
        let (id, g) = gen_at(e, "network.sg", k)?;
        claim(&id, e, "network.sg", k)?;
        let zs = g.zsource_mbase;
        let x = match (e.opt_f64("x_d_prime_pu"), zs) {
            (Some(x), _) => x,
            (None, Some(z)) if z.im > 0.0 => z.im,
            _ => {
                return Err(ConfigError::Missing {
                    file: r.file.clone(),
                    field: format!("network.sg.{k}.x_d_prime_pu"),
                    meaning: format!(
                        "X′d of {id} (its generator has no ZSORCE reactance); allowed: (0, 10] pu"
                    ),
                }
                .into())
            }
        };
        d.sg.push(SgSpec {
            id,
            mbase_mva: e.opt_f64("mbase_mva").unwrap_or(g.mbase_mva),
            h_s: e.f64("h_s"),
            d_pu: e.f64("d_pu"),
            r_a_pu: e
                .opt_f64("r_a_pu")
                .unwrap_or_else(|| zs.map_or(0.0, |z| z.re)),
            x_d_prime_pu: x,
        });
    }
    for (k, e) in r.array("network.infinite").iter().enumerate() {
        let (id, _) = gen_at(e, "network.infinite", k)?;
        claim(&id, e, "network.infinite", k)?;
        d.infinite.push(InfiniteSpec {
            id,
            z_pu: Complex64::new(e.f64("r_pu"), e.f64("x_pu")),
            emf: None,
        });
    }
    if let Some(p) = dyr_path {
        let dy = read_file(&p, dyr::parse)?;
        dy.refuse_unsupported()?;
        for m in dy.classical_machines(net)? {
            if !taken.iter().any(|(t, _)| *t == m.machine) {
                taken.push((m.machine.clone(), "the DYR file".into()));
                if m.h_s == 0.0 {
                    // PSS/E's reading of H = 0: an infinite bus, its EMF behind the
                    // generator's ZSORCE (N13).
                    let (_, _, r_a, x) = m.on_system_base(net.sbase_mva);
                    d.infinite.push(InfiniteSpec {
                        id: m.machine.clone(),
                        z_pu: Complex64::new(r_a, x),
                        emf: None,
                    });
                } else {
                    d.sg.push(SgSpec::from(&m));
                }
            }
        }
    }
    if r.text(DEFAULT_MACHINE) == "classical" {
        for g in net.generators.iter().filter(|g| g.in_service) {
            if !taken.iter().any(|(t, _)| *t == g.id) {
                let dispatch = Complex64::new(g.p_pu, g.q_pu).norm() * net.sbase_mva;
                let mbase_mva = match r.text(DEF_MBASE) {
                    "dispatch" => g.mbase_mva.max(dispatch / DISPATCH_LOADING),
                    _ => g.mbase_mva,
                };
                d.sg.push(SgSpec {
                    id: g.id.clone(),
                    mbase_mva,
                    h_s: r.f64(DEF_H),
                    d_pu: r.f64(DEF_D),
                    r_a_pu: g.zsource_mbase.map_or(0.0, |z| z.re),
                    x_d_prime_pu: g
                        .zsource_mbase
                        .filter(|z| z.im > 0.0)
                        .map_or(r.f64(DEF_X), |z| z.im),
                });
            }
        }
    }
    Ok(d)
}

/// The `[[events]]` of a network scenario, each checked against the network and devices.
fn events(r: &Resolved, net: &Network, dev: &Devices) -> Result<Vec<NetEvent>, StudyError> {
    let ids = dev.ids();
    let mut out = Vec::new();
    // The branch faults so far: (event index, start, (branch, end)).
    let mut on_branch_faults: Vec<(usize, f64, (BranchId, f64))> = Vec::new();
    for (k, e) in r.array("events").iter().enumerate() {
        let under = |x: ConfigError| x.under(&format!("events.{k}."));
        let kind = e.text("kind").to_string();
        let t_s = e.f64("t_s");
        let device = |e: &Resolved| -> Result<DeviceId, ConfigError> {
            let id = DeviceId {
                bus: e.int("bus") as u32,
                id: e.text("id").to_string(),
            };
            if ids.iter().any(|(d, _)| *d == id) {
                Ok(id)
            } else {
                Err(under(e.invalid(
                    "bus",
                    format!("no device {id} in the study"),
                    "a GFM, machine or infinite bus of the study",
                )))
            }
        };
        // The event's device, which must be of one of `kinds` (`not`: what it is otherwise).
        let device_of = |e: &Resolved,
                         kinds: &[DeviceKind],
                         not: &str,
                         allowed: &str|
         -> Result<DeviceId, ConfigError> {
            let d = device(e)?;
            if ids.iter().any(|(i, k)| *i == d && kinds.contains(k)) {
                Ok(d)
            } else {
                Err(under(e.invalid(
                    "bus",
                    format!("{d} {not}"),
                    format!("{allowed} of the study"),
                )))
            }
        };
        let branch = |e: &Resolved| -> Result<BranchId, ConfigError> {
            let (Some(from), Some(to)) = (opt_int(e, "branch.from"), opt_int(e, "branch.to"))
            else {
                return Err(under(e.invalid(
                    "branch.from",
                    "the branch is not given",
                    "branch = { from = BUS, to = BUS, ckt = \"1\" }",
                )));
            };
            let id = BranchId {
                from: from as u32,
                to: to as u32,
                ckt: e.text("branch.ckt").to_string(),
            };
            if net.branch(&id).is_none() {
                return Err(under(e.invalid(
                    "branch.from",
                    format!("no branch {id} in the network"),
                    "a branch of the network (from, to, ckt as in the file)",
                )));
            }
            Ok(id)
        };
        let ends = |e: &Resolved| match e.text("end") {
            "from" => Ends::From,
            "to" => Ends::To,
            _ => Ends::Both,
        };
        let ev = match kind.as_str() {
            "fault" => {
                let bus = opt_int(e, "bus");
                let on_branch =
                    opt_int(e, "branch.from").is_some() || opt_int(e, "branch.to").is_some();
                let at = match (bus, on_branch) {
                    (Some(b), false) => {
                        if !net.buses.iter().any(|x| x.number == b as u32) {
                            return Err(under(e.invalid(
                                "bus",
                                format!("no bus {b} in the network"),
                                "a bus of the network",
                            ))
                            .into());
                        }
                        if e.is_given("open_from_s") || e.is_given("open_to_s") {
                            return Err(under(e.invalid(
                                "open_from_s",
                                "a bus fault has no branch ends to open",
                                "a branch fault, or duration_s",
                            ))
                            .into());
                        }
                        FaultAt::Bus(b as u32)
                    }
                    (None, true) => {
                        let id = branch(e)?;
                        if net
                            .branches
                            .iter()
                            .any(|b| b.id == id && !matches!(b.kind, BranchKind::Line))
                        {
                            return Err(under(e.invalid(
                                "branch.from",
                                format!("{id} is a transformer: a fault inside it is not modelled"),
                                "a line, or one of the transformer's buses (bus = N)",
                            ))
                            .into());
                        }
                        // A fault without a duration stays (until its breakers isolate
                        // it): a second fault on the branch while one is on is not modelled.
                        let until = t_s + e.opt_f64("duration_s").unwrap_or(f64::INFINITY);
                        if let Some((k0, t0, _)) = on_branch_faults
                            .iter()
                            .find(|(_, t0, (b, t1))| *b == id && t_s < *t1 && *t0 < until)
                        {
                            return Err(under(e.invalid(
                                "t_s",
                                format!(
                                    "{id} already has a fault from t = {t0} s (events.{k0}) at \
                                     this time: two faults on one branch at once are not modelled"
                                ),
                                "a time after the first fault is cleared (its duration_s), or \
                                 another branch",
                            ))
                            .into());
                        }
                        on_branch_faults.push((k, t_s, (id.clone(), until)));
                        FaultAt::Branch { id, m: e.f64("m") }
                    }
                    (Some(_), true) => {
                        return Err(under(e.invalid(
                            "bus",
                            "both bus and branch are given",
                            "one of them",
                        ))
                        .into())
                    }
                    (None, false) => {
                        return Err(under(e.invalid(
                            "bus",
                            "the fault's place is not given",
                            "bus = N or branch = { from, to, ckt }",
                        ))
                        .into())
                    }
                };
                let mut clear = Vec::new();
                if let FaultAt::Branch { id, .. } = &at {
                    for (key, end) in [("open_from_s", Ends::From), ("open_to_s", Ends::To)] {
                        if let Some(t) = e.opt_f64(key) {
                            if t < t_s {
                                return Err(under(e.invalid(
                                    key,
                                    format!("opening at {t} s, before the fault at {t_s} s"),
                                    format!("[{t_s}, …) s"),
                                ))
                                .into());
                            }
                            clear.push((id.clone(), end, t));
                        }
                    }
                }
                NetEvent::Fault {
                    t_s,
                    at,
                    z_f_pu: Complex64::new(e.f64("r_f_pu"), e.f64("x_f_pu")),
                    duration_s: e.opt_f64("duration_s"),
                    clear,
                }
            }
            "branch_trip" | "branch_close" => NetEvent::Branch {
                t_s,
                id: branch(e)?,
                ends: ends(e),
                close: kind == "branch_close",
            },
            "generator_trip" => NetEvent::Trip {
                t_s,
                device: device(e)?,
            },
            "load_step" => {
                let id = DeviceId {
                    bus: e.int("bus") as u32,
                    id: e.text("id").to_string(),
                };
                if !net.loads.iter().any(|l| l.id == id) {
                    return Err(under(e.invalid(
                        "bus",
                        format!("no load {id} in the network"),
                        "a load of the network",
                    ))
                    .into());
                }
                NetEvent::LoadStep {
                    t_s,
                    load: id,
                    dp_pu: e.f64("dp_mw") / net.sbase_mva,
                    dq_pu: e.f64("dq_mvar") / net.sbase_mva,
                }
            }
            "p0_step" => NetEvent::P0Step {
                t_s,
                device: device_of(e, &[DeviceKind::Gfm], "is not a GFM", "a GFM")?,
                dp_pu: e.f64("dp_pu"),
            },
            "phase_jump" => NetEvent::PhaseJump {
                t_s,
                device: device_of(
                    e,
                    &[DeviceKind::Gfm, DeviceKind::Infinite],
                    "is a machine: its rotor angle cannot jump",
                    "a GFM or an infinite bus",
                )?,
                jump_rad: e.f64("jump_rad"),
            },
            "voltage_step" => NetEvent::VoltageStep {
                t_s,
                device: device_of(
                    e,
                    &[DeviceKind::Infinite],
                    "is not an infinite bus",
                    "an infinite bus",
                )?,
                dv_pu: e.f64("dv_pu"),
            },
            other => unreachable!("schema bug: event kind {other} declared but not read"),
        };
        out.push(ev);
    }
    Ok(out)
}

/// The definition of loss of synchronism written into summaries (N23).
pub const STABILITY_DEFINITION: &str = "a device has lost synchronism when its internal-voltage angle relative to the reference (the infinite bus's EMF angle if the study has one, else the centre of inertia Σ H_i S_i δ_i / Σ H_i S_i of the devices in service) passes ±180°, checked on every trace row";

/// Run a network scenario: power flow, initialisation, dynamics, summary.
pub fn run_network(sc: &NetworkScenario) -> Result<NetworkRunResult, StudyError> {
    run_network_with(sc, true)
}

/// Why a network run failed to integrate (`NetSimError::Sim`: its steps underflowed or
/// exceeded their budget), when a device explains it: the fastest of every machine's own
/// modes ([`SgSpec::own_rate`], [`GfmSpec::own_rates`]) would need more steps than the
/// budget at DOPRI5's stability limit (`sim::adaptive::REAL_AXIS_LIMIT`). Then the
/// input is refused (exit 2) naming where that machine's parameter comes from: its DYR
/// record (file, line, `H`), or the scenario field. Otherwise the run's own error stands
/// (exit 1).
fn stiff_device(sc: &NetworkScenario, e: gfmswing_netsim::NetSimError) -> StudyError {
    use gfmswing_sim::adaptive::{MAX_STEPS, REAL_AXIS_LIMIT as DOPRI5_REACH};
    let gfmswing_netsim::NetSimError::Sim { t_s, what } = &e else {
        return e.into();
    };
    let t_end = sc.options.t_end_s;
    // The fastest mode a run of `MAX_STEPS` steps can follow.
    let reach = DOPRI5_REACH * MAX_STEPS as f64 / t_end;
    let wn = 2.0 * std::f64::consts::PI * sc.f_nominal_hz;
    let failed = format!("the network simulation failed at t = {t_s} s ({what})");
    // Parameters as read (1e-12, not 0.000000000001).
    let num = |v: f64| {
        if v != 0.0 && (v.abs() < 1e-3 || v.abs() >= 1e6) {
            format!("{v:e}")
        } else {
            v.to_string()
        }
    };
    let needs = |rate: f64| {
        format!(
            "a mode of ≈ {rate:.3e} 1/s, which needs steps below ≈ {:.3e} s: ≈ {:.2e} steps \
             for the {t_end} s run, more than the {MAX_STEPS} it may take",
            DOPRI5_REACH / rate,
            rate * t_end / DOPRI5_REACH
        )
    };
    // The stiffest classical machine and the stiffest GFM: (index, rate).
    let worst = |v: Vec<f64>| {
        v.into_iter()
            .enumerate()
            .filter(|(_, r)| !r.is_nan())
            .max_by(|a, b| a.1.total_cmp(&b.1))
    };
    let sg = worst(sc.devices.sg.iter().map(|g| g.own_rate(wn)).collect());
    let gfm = worst(
        sc.devices
            .gfm
            .iter()
            .map(|g| {
                let (a, f) = g.own_rates();
                a.max(f)
            })
            .collect(),
    );
    let r = &sc.resolved;
    match (sg, gfm) {
        (Some((k, rate)), g) if rate > reach && g.is_none_or(|(_, gr)| gr <= rate) => {
            let m = &sc.devices.sg[k];
            let h_min = m.h_for_rate(wn, reach);
            let why = format!(
                "{failed}: classical machine {} (H = {} s, X′d = {} pu, D = {}) has {}",
                m.id,
                num(m.h_s),
                num(m.x_d_prime_pu),
                num(m.d_pu),
                needs(rate)
            );
            let allowed = format!(
                "H ≥ {h_min:.3e} s for this machine (classical machines have 1–10 s), or a \
                 shorter solver.t_end_s"
            );
            // Where its H comes from: a [[network.sg]] entry, the DYR file, or the default.
            let entry = r
                .array("network.sg")
                .iter()
                .position(|e| e.int("bus") as u32 == m.id.bus && e.text("id") == m.id.id);
            if let Some(j) = entry {
                return StudyError::Config(
                    r.array("network.sg")[j]
                        .invalid("h_s", why, allowed)
                        .under(&format!("network.sg.{j}.")),
                );
            }
            let record = sc.dyr.as_ref().and_then(|p| {
                let dy = read_file(p, dyr::parse).ok()?;
                let g = dy.gencls.iter().find(|g| g.machine == m.id)?;
                Some((p.display().to_string(), g.line))
            });
            match record {
                Some((file, line)) => {
                    gfmswing_network::NetworkError::from(gfmswing_network::RecordError {
                        file,
                        line,
                        record: format!("'GENCLS' record of machine {}", m.id),
                        field: "H".into(),
                        value: num(m.h_s),
                        message: why,
                        allowed,
                    })
                    .into()
                }
                None => StudyError::Config(r.invalid(DEF_H, why, allowed)),
            }
        }
        (_, Some((k, rate))) if rate > reach => {
            let a = &sc.devices.gfm[k].apcl;
            let (apcl, filter) = sc.devices.gfm[k].own_rates();
            let field = if filter > apcl {
                "controls.p_filter_s"
            } else if a.h_s / Apcl::default().h_s <= a.d_p / Apcl::default().d_p {
                "controls.h_s"
            } else {
                "controls.d_p"
            };
            let why = format!(
                "{failed}: GFM {} (H = {} s, D_p = {}, T_f = {} s) has {}",
                sc.devices.gfm[k].id,
                num(a.h_s),
                num(a.d_p),
                num(a.p_filter_s),
                needs(rate)
            );
            let allowed = format!(
                "an inertia, droop constant and P-filter time constant with \
                 1/(2·H·D_p) and 1/T_f below ≈ {reach:.3e} 1/s, or a shorter solver.t_end_s"
            );
            match gfm_entries(r) {
                Ok(entries) if k < entries.len() => StudyError::Config(
                    entries[k]
                        .invalid(field, why, allowed)
                        .under(&format!("network.gfm.{k}.")),
                ),
                _ => e.into(),
            }
        }
        _ => e.into(),
    }
}

/// How much of a run its progress counts (thousandths of `t_end`).
const PROGRESS_STEPS: u64 = 1000;

/// An observer that reports the simulated time to a [`crate::Progress`] (in thousandths of
/// the run) around another observer (the relays), or alone on a clock of `t_end/1000`
/// whose instants it takes without looking at the network (so it costs nothing and
/// schedules nothing: the run is the one without it, tested).
struct Timed<'a> {
    inner: Option<&'a mut dyn gfmswing_netsim::Observer>,
    progress: &'a dyn crate::Progress,
    t_end: f64,
    done: u64,
}

impl Timed<'_> {
    fn reached(&mut self, t: f64) {
        let now = ((t / self.t_end).clamp(0.0, 1.0) * PROGRESS_STEPS as f64) as u64;
        if now > self.done {
            self.progress.advance(now - self.done);
            self.done = now;
        }
    }
}

impl gfmswing_netsim::Observer for Timed<'_> {
    fn interval_s(&self) -> f64 {
        self.inner
            .as_ref()
            .map_or(self.t_end / PROGRESS_STEPS as f64, |o| o.interval_s())
    }

    fn observe(&mut self, snap: &gfmswing_netsim::Snapshot<'_>) -> Vec<NetEvent> {
        self.reached(snap.t_s);
        match self.inner.as_deref_mut() {
            Some(o) => o.observe(snap),
            None => Vec::new(),
        }
    }

    fn observe_span(&mut self, span: &mut dyn gfmswing_netsim::Instants) -> (u64, Vec<NetEvent>) {
        let (first, end) = span.range();
        let taken = match self.inner.as_deref_mut() {
            Some(o) => o.observe_span(span),
            None => (end, Vec::new()),
        };
        if taken.0 > first {
            self.reached(span.time(taken.0 - 1));
        }
        taken
    }
}

/// [`run_network`], with each relay's impedance at every instant recorded
/// (`relay_measurements`, the R-X figures) only if `measurements` (a sweep point needs none:
/// 68 relays over 10 s are 680 000 samples).
pub fn run_network_with(
    sc: &NetworkScenario,
    measurements: bool,
) -> Result<NetworkRunResult, StudyError> {
    run_network_progress(sc, measurements, crate::NO_PROGRESS)
}

/// [`run_network_with`], reporting the simulated time to `progress` (one stage named after
/// the scenario, in thousandths of the run).
pub fn run_network_progress(
    sc: &NetworkScenario,
    measurements: bool,
    progress: &dyn crate::Progress,
) -> Result<NetworkRunResult, StudyError> {
    let pf = powerflow::solve(&sc.network, &sc.powerflow)?;
    let plant = Plant::with_loads(&sc.network, &pf, &sc.devices, sc.f_nominal_hz, sc.loads)?;
    progress.start(&sc.name, PROGRESS_STEPS, 0);
    let timed = |inner| Timed {
        inner,
        progress,
        t_end: sc.options.t_end_s,
        done: 0,
    };
    let (run, relays) = match &sc.relays {
        None => (
            plant
                .run_observed(&sc.events, &sc.options, Some(&mut timed(None)))
                .map_err(|e| stiff_device(sc, e))?,
            None,
        ),
        Some(plan) => {
            let built = crate::netrelays::build(plan, &sc.network, &pf).map_err(|m| {
                StudyError::NetSim(Box::new(gfmswing_netsim::NetSimError::Device(m)))
            })?;
            let mut obs = NetRelays::new(
                &sc.network,
                built.iter().map(|b| b.relay.clone()).collect(),
                plan.base.processing_interval_s,
                measurements,
            )
            .map_err(|m| StudyError::NetSim(Box::new(gfmswing_netsim::NetSimError::Device(m))))?;
            let run = plant
                .run_observed(&sc.events, &sc.options, Some(&mut timed(Some(&mut obs))))
                .map_err(|e| stiff_device(sc, e))?;
            let reports = obs.finish();
            let truth = crate::netrelays::truth(
                &sc.network,
                &sc.events,
                &run,
                &reports,
                sc.options.t_end_s,
            );
            let relays = crate::netrelays::verdicts(built, reports, &truth);
            (run, Some((relays, truth)))
        }
    };
    progress.finish();
    let st = &run.stability;
    let devices: Vec<Json> = run
        .trace
        .devices
        .iter()
        .enumerate()
        .map(|(i, (id, kind))| {
            json!({
                "device": id.to_string(),
                "kind": kind.name(),
                "lost_synchronism": st.lost_at_s[i].is_some(),
                "lost_at_s": st.lost_at_s[i],
                "max_angle_deg": st.max_angle_deg[i],
            })
        })
        .collect();
    let share = ibr_share(&sc.network, &pf, &sc.devices);
    let summary = json!({
        "gfmswing_version": crate::version(),
        "scenario_file": sc.file,
        "name": sc.name,
        "description": sc.description,
        "kind": "network",
        "fidelity": "phasor",
        "network": {
            "source": sc.source,
            "buses": sc.network.buses.len(),
            "branches": sc.network.branches.len(),
            "generators": sc.network.generators.len(),
            "loads": sc.network.loads.len(),
            "sbase_mva": sc.network.sbase_mva,
            "f_nominal_hz": sc.f_nominal_hz,
            "load_model": match &sc.loads {
                LoadModel::ConstantImpedance => json!({"kind": "constant_impedance"}),
                LoadModel::Zip(z) => json!({
                    "kind": "zip",
                    "p_fractions_zip": z.p,
                    "q_fractions_zip": z.q,
                    "v_break_pu": z.v_break_pu,
                }),
            },
            "warnings": sc.warnings.iter().map(|w| w.to_string()).collect::<Vec<_>>(),
        },
        "powerflow": { "iterations": pf.iterations, "mismatch_pu": pf.mismatch_pu },
        "gfms": sc.devices.gfm.len(),
        "ibr_share": share,
        "solver": {
            "method": "dopri5",
            "rtol": sc.options.tol.rtol,
            "atol": sc.options.tol.atol,
            "h_max_s": sc.options.tol.h_max,
            "accepted_steps": run.stats.accepted,
            "rejected_steps": run.stats.rejected,
            "evaluations": run.stats.evaluations,
        },
        "stability": {
            "definition": STABILITY_DEFINITION,
            "reference": st.reference,
            "stable": st.lost_at_s.iter().all(|l| l.is_none()),
            "devices": devices,
        },
        "rows": run.trace.t.len(),
        "relays": relays.as_ref().map_or(Vec::new(), |(r, _)| r.iter().map(crate::netrelays::relay_json).collect::<Vec<_>>()),
        "electrical_centre": relays.as_ref().map(|(_, t)| t.centre.iter().map(|b| b.to_string()).collect::<Vec<_>>()),
        "fault_windows": relays.as_ref().map(|(_, t)| t.faults.iter().map(|w| json!({"branch": w.branch.as_ref().map(|b| b.to_string()), "start_s": w.start_s, "end_s": w.end_s})).collect::<Vec<_>>()),
        "scenario": sc.resolved.to_json(),
    });
    Ok(NetworkRunResult {
        run,
        electrical_centre: relays
            .as_ref()
            .map_or(Vec::new(), |(_, t)| t.centre.clone()),
        relays: relays.map_or(Vec::new(), |(r, _)| r),
        powerflow: pf,
        summary,
    })
}

/// The IBR share of the generation: the GFMs' power-flow output over the output of every
/// generator producing (P > 0: machines, GFMs and infinite buses alike); 0 when nothing
/// produces.
pub fn ibr_share(net: &Network, pf: &Solution, devices: &Devices) -> f64 {
    let mut gfm = 0.0;
    let mut all = 0.0;
    for (g, p) in net.generators.iter().zip(&pf.gen_p_pu) {
        if *p <= 0.0 {
            continue;
        }
        all += p;
        if devices.gfm.iter().any(|d| d.id == g.id) {
            gfm += p;
        }
    }
    if all > 0.0 {
        gfm / all
    } else {
        0.0
    }
}

/// The reference page generated from [`schema`].
pub fn reference_markdown() -> String {
    schema().markdown(
        "Network scenario file reference",
        "Generated from the declarations in `crates/study/src/network.rs` (and, for a GFM's \
         `controls.*` and `limiter.*`, `crates/model/src/apcl.rs` and \
         `crates/model/src/system.rs`); do not edit by hand; regenerate with \
         `GFMSWING_BLESS=1 cargo test -p gfmswing-study network_reference`.\n\n\
         A scenario with a `[network]` table runs the multi-machine engine \
         (docs/network.md N16–N24). The network comes from `network.raw` (+ `network.dyr`), \
         `network.matpower`, or inline `[[network.bus]]`, `[[network.load]]`, \
         `[[network.shunt]]`, `[[network.gen]]`, `[[network.branch]]` tables and \
         `network.sbase_mva` (their fields: docs/network.md, inline TOML). File paths are \
         relative to the scenario file. Every field is optional unless marked *required*; \
         unknown fields are errors; `--set path=value` overrides any field \
         (`network.gfm.0.limiter.kind=adaptive`, `events.0.t_s=2`).",
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn network_reference_page_is_current() {
        let path =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/network-scenario-reference.md");
        let want = reference_markdown();
        if std::env::var_os("GFMSWING_BLESS").is_some() {
            std::fs::write(&path, &want).unwrap();
        }
        let have = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(
            have == want,
            "docs/network-scenario-reference.md is stale: run GFMSWING_BLESS=1 cargo test -p gfmswing-study network_reference"
        );
    }
}
