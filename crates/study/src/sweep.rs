//! Parameter sweeps: one base scenario, axes over any scenario field, every point run in
//! parallel, one row per point (docs/sweeps.md).
//!
//! A sweep file has its own schema, declared once in [`schema`] with `crates/params`, so a bad
//! file fails with file, line, field and allowed range like a scenario does. Each axis value
//! is checked against the declaration of the scenario field it sets when the file is read;
//! what can only go wrong when a point runs (an invalid combination, no equilibrium,
//! divergence) is recorded in that point's `error` column instead.
//!
//! Determinism: a point's row is a pure function of the sweep and the point's index, rows are
//! kept in index order, and floats are written in shortest round-trip form, so the results do
//! not depend on the number of threads, on sharding or on interruptions.
//!
//! This module computes: [`Sweep::evaluate`] one point, [`run_points_in`] many, [`run_sweep`]
//! a whole sweep in memory. The sweep folder on disk (manifest, chunks, resume, merge) is
//! `gfmswing_store::sweep_dir`.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use gfmswing_params::{
    parse_override, ArraySpec, ConfigError, Default as D, Kind, Origin, Param, RawValue, Resolved,
    Schema, Value, Variant,
};
use gfmswing_relay::{GroundTruth, SchemeKind, Verdict, ZoneId};
use gfmswing_sim::Analysis;
use rayon::prelude::*;
use serde_json::{json, Value as Json};

use crate::margin::{self, MarginResult};
use crate::netsweep::{self, NetPoint};
use crate::network::{self, NetworkScenario};
use crate::run::{run_with, Detail};
use crate::scenario::{self, field_param_in, split_element_path, Scenario};
use crate::table::{Column, Table};
use crate::{read_text, Progress, StudyError};

/// The file's field names, each written once: its declarations and its reading use these.
mod keys {
    pub const BASE: &str = "base";
    pub const CHUNK_SIZE: &str = "chunk_size";
    pub const COMBINE: &str = "combine";
    pub const CRITERION: &str = "criterion";
    pub const DESCRIPTION: &str = "description";
    pub const DISTRIBUTION: &str = "distribution";
    pub const EARLY_EXIT: &str = "early_exit";
    pub const FIELD: &str = "field";
    pub const GROUP: &str = "group";
    pub const HI: &str = "hi";
    pub const LO: &str = "lo";
    pub const N: &str = "n";
    pub const NAME: &str = "name";
    pub const PARAM: &str = "param";
    pub const SEED: &str = "seed";
    pub const SET: &str = "set";
    pub const START: &str = "start";
    pub const TOL: &str = "tol";
    pub const VALUES: &str = "values";
}

/// The manifest's format tag.
pub const FORMAT: &str = "gfmswing-sweep/1";
/// Most points one sweep may have.
pub const MAX_POINTS: usize = 10_000_000;
/// Ways to combine axes.
pub const COMBINE: &[&str] = &["cartesian", "zip"];
/// When a point's run may stop early (docs/sweeps.md "Early exit").
pub const EARLY_EXITS: &[&str] = &["none", "first_slip", "first_slip_or_settled"];
/// Distributions of a random axis.
pub const DISTRIBUTIONS: &[&str] = &["uniform", "log_uniform"];

/// The sweep file's schema.
pub fn schema() -> Schema {
    let mut s = Schema::new();
    let finite = Kind::float(f64::NEG_INFINITY, f64::INFINITY);
    s.extend([
        Param::new(keys::NAME, Kind::Text, D::Unset, "-", "a label (default: the file name)"),
        Param::new(keys::DESCRIPTION, Kind::Text, D::Unset, "-", "free text, copied into sweep.json"),
        Param::new(
            keys::BASE,
            Kind::Text,
            D::Required,
            "-",
            "the base scenario file, relative to this file: a SMIB scenario, or a network scenario (a `[network]` table: a network sweep, docs/sweeps.md)",
        ),
        Param::new(
            keys::SET,
            Kind::List,
            D::Unset,
            "-",
            "fixed changes to the base, each `path=value` as for `--set` (e.g. `[\"solver.t_end_s=10\"]`)",
        ),
        Param::new(
            keys::COMBINE,
            Kind::Choice(COMBINE),
            D::Text("cartesian"),
            "-",
            "cartesian: every combination (axes sharing a `group` move together); zip: the k-th values of all axes form point k",
        ),
        Param::new(
            keys::EARLY_EXIT,
            Kind::Choice(EARLY_EXITS),
            D::Text("none"),
            "-",
            "stop each point's run (adaptive or EMT engine) at its first pole slip, or also once settled after the last event: for stability maps — the relay columns then describe the run up to the stop (docs/sweeps.md)",
        ),
        Param::new(
            keys::SEED,
            Kind::Int {
                min: 0,
                max: i64::MAX,
            },
            D::Int(0),
            "-",
            "seed of the random axes (each axis draws its own stream from the seed and its field)",
        ),
        Param::new(
            keys::CHUNK_SIZE,
            Kind::Int {
                min: 1,
                max: 1_000_000,
            },
            D::Int(64),
            "points",
            "points per results chunk (the unit of atomic writes and of resuming)",
        ),
    ]);
    let field = || {
        Param::new(
            keys::FIELD,
            Kind::Text,
            D::Required,
            "-",
            "the scenario field to vary, as for `--set` (array elements by index: `events.0.t_s`; every element with `*`: `network.gfm.*.limiter.kind`)",
        )
    };
    let group = || {
        Param::new(
            keys::GROUP,
            Kind::Text,
            D::Unset,
            "-",
            "cartesian only: axes with the same group are zipped (equal lengths) and vary together",
        )
    };
    let n = |what: &'static str| {
        Param::new(
            keys::N,
            Kind::Int {
                min: 1,
                max: MAX_POINTS as i64,
            },
            D::Required,
            "-",
            what,
        )
    };
    let range = |kind: &'static str, doc: &'static str, extra: Vec<Param>| {
        let mut params = vec![
            field(),
            Param::new(keys::START, finite.clone(), D::Required, "-", "first value"),
            Param::new(
                "stop",
                finite.clone(),
                D::Required,
                "-",
                "last value (included)",
            ),
            n("number of values"),
            group(),
        ];
        params.extend(extra);
        Variant {
            name: kind,
            doc,
            params,
        }
    };
    s.arrays.push(ArraySpec {
        path: "axes".into(),
        discriminator: "kind",
        doc: "The fields to vary, each with its values. Values are checked against the field's \
              declaration (docs/scenario-reference.md) when the file is read.",
        variants: vec![
            Variant {
                name: "list",
                doc: "Explicit values (numbers, strings or booleans).",
                params: vec![
                    field(),
                    Param::new(
                        keys::VALUES,
                        Kind::List,
                        D::Required,
                        "-",
                        "the values, in order",
                    ),
                    group(),
                ],
            },
            range(
                "linear",
                "n evenly spaced values from start to stop (a real-valued field).",
                vec![],
            ),
            range(
                "log",
                "n geometrically spaced values from start to stop, both > 0 (a real-valued field).",
                vec![],
            ),
            Variant {
                name: "random",
                doc:
                    "n seeded pseudo-random values in [lo, hi] (a real-valued field); reproducible \
                      from `seed` on any machine.",
                params: vec![
                    field(),
                    Param::new(keys::LO, finite.clone(), D::Required, "-", "lower bound"),
                    Param::new(keys::HI, finite.clone(), D::Required, "-", "upper bound"),
                    n("number of samples"),
                    Param::new(
                        keys::DISTRIBUTION,
                        Kind::Choice(DISTRIBUTIONS),
                        D::Text("uniform"),
                        "-",
                        "uniform in the value, or uniform in its logarithm (lo > 0)",
                    ),
                    group(),
                ],
            },
        ],
    });
    s.arrays.push(ArraySpec {
        path: "margins".into(),
        discriminator: "",
        doc: "Stability margins computed at every point by bisection (see `gfmswing margin`): \
              e.g. `margins = [{ param = \"events.0.dp_pu\", lo = 0, hi = 1, tol = 0.005 }]`. \
              Each adds the columns `margin.<param>` and `margin_status.<param>`.",
        variants: vec![Variant {
            name: "margin",
            doc: "One margin: the stability boundary of `param` in [lo, hi], assuming stability \
                  is monotone in it.",
            params: vec![
                Param::new(
                    keys::PARAM,
                    Kind::Text,
                    D::Required,
                    "-",
                    "the real-valued scenario field to bisect (not one of the axes)",
                ),
                Param::new(
                    keys::LO,
                    finite.clone(),
                    D::Required,
                    "-",
                    "lower end of the search",
                ),
                Param::new(keys::HI, finite, D::Required, "-", "upper end of the search"),
                Param::new(
                    keys::TOL,
                    Kind::positive(f64::INFINITY),
                    D::Unset,
                    "-",
                    "width of the final bracket (unset: (hi − lo)/1000)",
                ),
                Param::new(
                    keys::CRITERION,
                    Kind::Choice(margin::Criterion::NAMES),
                    D::Text("stable"),
                    "-",
                    "stable: no pole slip and settled by the end of the run; no_pole_slip: synchronism kept",
                ),
            ],
        }],
    });
    s
}

/// The reference page generated from [`schema`].
pub fn reference_markdown() -> String {
    schema().markdown(
        "Sweep file reference",
        "Generated from the declarations in `crates/study/src/sweep.rs` (do not edit by hand; \
         regenerate with `GFMSWING_BLESS=1 cargo test -p gfmswing-study sweep_reference`). \
         How to run sweeps, shard them and read the results: [sweeps.md](sweeps.md).\n\n\
         Unknown fields are errors. Ranges: `[a, b]` inclusive, `(a, b]` excludes a.",
    )
}

/// The value of `path` in `r` (array elements by index).
fn get_path<'a>(schema: &Schema, r: &'a Resolved, path: &str) -> Option<&'a Value> {
    if let Some(v) = r.get(path) {
        return Some(v);
    }
    let (spec, index, field) = split_element_path(schema, path)?;
    r.array(&spec.path).get(index)?.get(field)
}

/// The paths an axis field stands for: itself, or with `ARRAY.*.FIELD` the field of every
/// element of the array in the base (`network.gfm.*.limiter.kind`: every GFM's limiter).
fn expand_field(base: &Resolved, field: &str) -> Vec<String> {
    match field.split_once(".*.") {
        None => vec![field.to_string()],
        Some((array, rest)) => (0..base.array(array).len())
            .map(|k| format!("{array}.{k}.{rest}"))
            .collect(),
    }
}

/// Set axis value `raw` at `field` (every element for an `ARRAY.*.FIELD` field).
fn set_field(
    r: &mut Resolved,
    field: &str,
    raw: RawValue,
    origin: Origin,
) -> Result<(), ConfigError> {
    for path in expand_field(r, field) {
        r.set_checked(&path, raw.clone(), origin.clone())?;
    }
    Ok(())
}

fn raw_of(v: &Value) -> RawValue {
    match v {
        Value::Float(x) => RawValue::Float(*x),
        Value::Int(x) => RawValue::Int(*x),
        Value::Bool(x) => RawValue::Bool(*x),
        Value::Text(x) => RawValue::Text(x.clone()),
        Value::List(_) => RawValue::Other("a list"),
    }
}

/// One varied field and its values (already checked against the field's declaration).
#[derive(Debug, Clone)]
pub struct Axis {
    pub field: String,
    /// `list`, `linear`, `log` or `random`.
    pub kind: String,
    pub group: Option<String>,
    pub values: Vec<Value>,
    /// The field's declaration (its kind decides the column type, its unit labels maps).
    pub param: Param,
    /// Where each value was written (a list axis), or one place for a generated axis.
    origins: Vec<Origin>,
}

impl Axis {
    fn origin(&self, k: usize) -> &Origin {
        if self.origins.len() == 1 {
            &self.origins[0]
        } else {
            &self.origins[k]
        }
    }
}

/// One requested margin (checked when the file is read).
#[derive(Debug, Clone, PartialEq)]
pub struct MarginSpec {
    pub field: String,
    pub lo: f64,
    pub hi: f64,
    pub tol: f64,
    pub criterion: margin::Criterion,
}

/// What a sweep's points run: the SMIB, or a network scenario (docs/sweeps.md "Network
/// sweeps").
#[derive(Debug, Clone)]
enum Base {
    Smib(Box<Scenario>),
    Network {
        /// The base file's text (it holds any inline network tables).
        text: String,
        scenario: Box<NetworkScenario>,
    },
}

/// A validated sweep file.
#[derive(Debug, Clone)]
pub struct Sweep {
    pub file: String,
    pub name: String,
    pub description: Option<String>,
    /// The base scenario file as named (resolved against the sweep file's folder).
    pub base_file: PathBuf,
    /// The base scenario's values with the sweep's `set` applied.
    pub base: Resolved,
    base_dir: Option<PathBuf>,
    /// The base as a scenario (validated; its relay settings enter the fingerprint).
    base_scenario: Base,
    pub combine: String,
    pub axes: Vec<Axis>,
    /// Axis indices of each group, in the order the groups vary (first slowest).
    pub groups: Vec<Vec<usize>>,
    pub margins: Vec<MarginSpec>,
    pub chunk_size: usize,
    pub seed: u64,
    /// Extra power-swing schemes judged at every point (`sweep --scheme`): each adds the
    /// columns `verdict.<scheme>`, `psb.<scheme>`, `ost.<scheme>`, `zone_trip.<scheme>`.
    /// Empty: only the base relay's scheme (the `verdict` column).
    pub schemes: Vec<SchemeKind>,
    /// `early_exit`: when each point's run may stop.
    pub early_exit: gfmswing_sim::EarlyExit,
    len: usize,
}

/// SplitMix64: a small, portable, seedable generator (the same numbers on every machine).
/// SplitMix64: a small portable generator (the same numbers on every machine).
pub struct SplitMix(pub u64);

impl SplitMix {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1), 53 bits.
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// FNV-1a, 64 bit: the fingerprint hash (stable across platforms and releases).
struct Fnv(u64);

impl Fnv {
    fn new() -> Fnv {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
    fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 ^= u64::from(*b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    fn text(&mut self, s: &str) {
        self.write(&(s.len() as u64).to_le_bytes());
        self.write(s.as_bytes());
    }
    fn value(&mut self, v: &Value) {
        match v {
            Value::Float(x) => {
                self.write(b"f");
                self.write(&x.to_bits().to_le_bytes());
            }
            Value::Int(x) => {
                self.write(b"i");
                self.write(&x.to_le_bytes());
            }
            Value::Bool(x) => self.write(if *x { b"T" } else { b"F" }),
            Value::Text(x) => {
                self.write(b"s");
                self.text(x);
            }
            Value::List(_) => self.write(b"l"),
        }
    }
}

fn invalid(origin: &Origin, field: &str, message: String, allowed: &str) -> StudyError {
    StudyError::Config(ConfigError::Invalid {
        origin: origin.clone(),
        field: field.to_string(),
        message,
        allowed: allowed.to_string(),
    })
}

impl Sweep {
    /// Read and validate a sweep file.
    pub fn load(path: &Path) -> Result<Sweep, StudyError> {
        Self::load_with(path, &[])
    }

    /// Read and validate a sweep file, then apply `--set` overrides to its base scenario
    /// (after the file's own `set` list; `sweep --fidelity` is `fidelity=…`).
    pub fn load_with(path: &Path, overrides: &[(String, String)]) -> Result<Sweep, StudyError> {
        let text = read_text(path)?;
        Self::from_text_with(&path.display().to_string(), &text, path.parent(), overrides)
    }

    /// Validate sweep text; `dir` resolves `base`.
    pub fn from_text(file: &str, text: &str, dir: Option<&Path>) -> Result<Sweep, StudyError> {
        Self::from_text_with(file, text, dir, &[])
    }

    /// [`Sweep::from_text`] with `--set` overrides of the base scenario.
    pub fn from_text_with(
        file: &str,
        text: &str,
        dir: Option<&Path>,
        overrides: &[(String, String)],
    ) -> Result<Sweep, StudyError> {
        let r = Resolved::from_toml(&schema(), file, text)?;
        let rel = r.text(keys::BASE);
        let base_file = dir
            .map(|d| d.join(rel))
            .unwrap_or_else(|| PathBuf::from(rel));
        let base_text = read_text(&base_file).map_err(|e| match e {
            ConfigError::Io { message, .. } => invalid(
                &r.origin(keys::BASE),
                "base",
                format!("cannot read {}: {message}", base_file.display()),
                "a scenario file, relative to the sweep file",
            ),
            other => other.into(),
        })?;
        let is_net = network::is_network_scenario(&base_text);
        let schema = if is_net {
            network::schema()
        } else {
            scenario::schema()
        };
        let base = Resolved::from_toml(&schema, &base_file.display().to_string(), &base_text)?;
        let net_text = is_net.then_some(base_text);
        let base_dir = base_file.parent().map(Path::to_path_buf);
        Self::from_resolved_with(file, r, base, base_file, base_dir, net_text, overrides)
    }

    /// A sweep on a base scenario given as values, not as a file (the Python package's
    /// `sweep({...})` over a `Scenario`): `text` is the sweep file's text, whose `base` only
    /// labels `base`; `dir` resolves the base's relative paths (`relay.file`). The sweep's
    /// own `set` list and then `overrides` are applied to `base`, as for a file.
    pub fn from_text_on(
        file: &str,
        text: &str,
        base: &Scenario,
        dir: Option<&Path>,
        overrides: &[(String, String)],
    ) -> Result<Sweep, StudyError> {
        let r = Resolved::from_toml(&schema(), file, text)?;
        let base_file = PathBuf::from(&base.file);
        Self::from_resolved_with(
            file,
            r,
            base.resolved.clone(),
            base_file,
            dir.map(Path::to_path_buf),
            None,
            overrides,
        )
    }

    /// The checks and the axes of a sweep whose file (`r`) and base values are read.
    fn from_resolved_with(
        file: &str,
        r: Resolved,
        mut base: Resolved,
        base_file: PathBuf,
        base_dir: Option<PathBuf>,
        net_text: Option<String>,
        overrides: &[(String, String)],
    ) -> Result<Sweep, StudyError> {
        for (raw, origin) in r.list(keys::SET) {
            let RawValue::Text(s) = raw else {
                return Err(invalid(
                    origin,
                    "set",
                    "each entry must be a string `path=value`".into(),
                    "strings like \"solver.t_end_s=10\"",
                ));
            };
            let Some((path, value)) = s.split_once('=') else {
                return Err(invalid(
                    origin,
                    "set",
                    format!("`{s}` is not `path=value`"),
                    "strings like \"solver.t_end_s=10\"",
                ));
            };
            base.set_checked(path.trim(), parse_override(value.trim()), origin.clone())?;
        }
        base.apply_overrides(overrides)?;
        let base_scenario = match net_text {
            None => Base::Smib(Box::new(Scenario::from_resolved(
                base.clone(),
                base_dir.as_deref(),
            )?)),
            Some(text) => Base::Network {
                scenario: Box::new(NetworkScenario::from_resolved(
                    &base_file.display().to_string(),
                    &text,
                    base.clone(),
                    base_dir.as_deref(),
                )?),
                text,
            },
        };
        let schema = match base_scenario {
            Base::Smib(_) => scenario::schema(),
            Base::Network { .. } => network::schema(),
        };
        let seed = r.int(keys::SEED) as u64;
        let mut axes: Vec<Axis> = Vec::new();
        for (k, elem) in r.array("axes").iter().enumerate() {
            let axis = read_axis(&schema, &base, elem, k, seed)?;
            if let Some(k) = axes.iter().position(|a| a.field == axis.field) {
                return Err(invalid(
                    &elem.origin(keys::FIELD),
                    &axis.field,
                    format!("the field is already varied by axis {}", k + 1),
                    "each field in one axis",
                ));
            }
            axes.push(axis);
        }
        let early = r.text(keys::EARLY_EXIT);
        let early_exit = gfmswing_sim::EarlyExit {
            at_first_slip: early != "none",
            when_settled: early == "first_slip_or_settled",
        };
        let combine = r.text(keys::COMBINE).to_string();
        let groups = group_axes(&r, &axes, &combine)?;
        let mut len: usize = 1;
        for g in &groups {
            len = len
                .checked_mul(axes[g[0]].values.len())
                .filter(|n| *n <= MAX_POINTS)
                .ok_or_else(|| {
                    invalid(
                        &r.origin(keys::COMBINE),
                        "combine",
                        "the sweep has too many points".into(),
                        &format!("at most {MAX_POINTS} points"),
                    )
                })?;
        }
        let mut margins = Vec::new();
        if let (Some(m), Base::Network { .. }) = (r.array("margins").first(), &base_scenario) {
            return Err(invalid(
                &m.origin(keys::PARAM),
                "margins",
                "margins are not computed in network sweeps yet".into(),
                "no [[margins]] with a network base scenario",
            ));
        }
        for (k, m) in r.array("margins").iter().enumerate() {
            let spec = read_margin(&base, m, k)?;
            let origin = m.origin(keys::PARAM);
            if axes.iter().any(|a| a.field == spec.field) {
                return Err(invalid(
                    &origin,
                    &spec.field,
                    "the field is also an axis".into(),
                    "a field that is not varied by an axis",
                ));
            }
            if margins.iter().any(|x: &MarginSpec| x.field == spec.field) {
                return Err(invalid(
                    &origin,
                    &spec.field,
                    "a margin over this field is already asked for".into(),
                    "each field once",
                ));
            }
            margins.push(spec);
        }
        let name = r
            .opt_text(keys::NAME)
            .map(str::to_string)
            .unwrap_or_else(|| {
                Path::new(file)
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_else(|| file.to_string())
            });
        Ok(Sweep {
            file: file.to_string(),
            name,
            description: r.opt_text(keys::DESCRIPTION).map(str::to_string),
            base_file,
            base,
            base_dir,
            base_scenario,
            combine,
            axes,
            groups,
            margins,
            chunk_size: r.int(keys::CHUNK_SIZE) as usize,
            schemes: Vec::new(),
            early_exit,
            seed,
            len,
        })
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.len
    }
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// For point `index`, the index into each axis's values.
    pub fn value_indices(&self, index: usize) -> Vec<usize> {
        let mut per_axis = vec![0; self.axes.len()];
        let mut rest = index;
        for g in self.groups.iter().rev() {
            let n = self.axes[g[0]].values.len();
            for &a in g {
                per_axis[a] = rest % n;
            }
            rest /= n;
        }
        per_axis
    }

    /// The values of point `index`, one per axis.
    pub fn point(&self, index: usize) -> Vec<&Value> {
        self.value_indices(index)
            .into_iter()
            .zip(&self.axes)
            .map(|(k, a)| &a.values[k])
            .collect()
    }

    /// Whether the points are network scenarios.
    pub fn is_network(&self) -> bool {
        matches!(self.base_scenario, Base::Network { .. })
    }

    /// The base values with point `index`'s axis values set.
    fn values_at(&self, index: usize) -> Result<Resolved, StudyError> {
        let mut r = self.base.clone();
        for (a, k) in self.axes.iter().zip(self.value_indices(index)) {
            set_field(&mut r, &a.field, raw_of(&a.values[k]), a.origin(k).clone())?;
        }
        Ok(r)
    }

    /// The network scenario of point `index` of a network sweep.
    pub fn network_at(&self, index: usize) -> Result<NetworkScenario, StudyError> {
        let Base::Network { text, .. } = &self.base_scenario else {
            return Err(StudyError::Unsupported(format!(
                "sweep {}: its base is a SMIB scenario (use scenario_at)",
                self.name
            )));
        };
        NetworkScenario::from_resolved(
            &self.base_file.display().to_string(),
            text,
            self.values_at(index)?,
            self.base_dir.as_deref(),
        )
    }

    /// The scenario of point `index` (fails on an invalid combination of values).
    pub fn scenario_at(&self, index: usize) -> Result<Scenario, StudyError> {
        if self.is_network() {
            return Err(StudyError::Unsupported(format!(
                "sweep {}: its base is a network scenario (use network_at)",
                self.name
            )));
        }
        let r = self.values_at(index)?;
        let mut sc = Scenario::from_resolved(r, self.base_dir.as_deref())?;
        if !self.schemes.is_empty() {
            let mut kinds = vec![sc.relay.scheme];
            kinds.extend(&self.schemes);
            sc.set_schemes(&kinds);
        }
        Ok(sc)
    }

    /// Run point `index`: the scenario, then each margin. Never fails: what goes wrong is
    /// the row's `error`.
    pub fn evaluate(&self, index: usize) -> PointResult {
        let caught = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            if self.is_network() {
                let sc = self.network_at(index).map_err(|e| e.to_string())?;
                return Ok((Outcome::Network(Box::new(netsweep::evaluate(&sc)?)), vec![]));
            }
            let sc = self.scenario_at(index).map_err(|e| e.to_string())?;
            let r = run_with(&sc, Detail::Lean(self.early_exit)).map_err(|e| e.to_string())?;
            let margins = self
                .margins
                .iter()
                .map(|m| {
                    margin::bisect(
                        &sc,
                        &m.field,
                        m.lo,
                        m.hi,
                        m.tol,
                        m.criterion,
                        crate::NO_PROGRESS,
                    )
                })
                .collect();
            Ok((
                Outcome::Smib(Box::new(PointOutcome {
                    analysis: r.analysis,
                    truth: r.truth,
                    verdict: r.verdict,
                    entered_outer: r.relay.entered_outer,
                    entered_middle: r.relay.entered_middle,
                    entered_inner: r.relay.entered_inner,
                    psb: r.relay.psb,
                    ost: r.relay.ost,
                    ost_count: r.relay.ost_count,
                    zone_trips: r.relay.zone_trips.clone(),
                    first_trip_s: r.relay.first_trip_s,
                    by_scheme: r
                        .schemes
                        .iter()
                        .map(|x| SchemeCells {
                            scheme: x.scheme,
                            verdict: x.verdict,
                            psb: x.relay.psb,
                            ost: x.relay.ost,
                            zone_trip: !x.relay.zone_trips.is_empty(),
                        })
                        .collect(),
                })),
                margins,
            ))
        }));
        let (outcome, margins) = match caught {
            Ok(Ok((o, m))) => (Ok(o), m),
            Ok(Err(e)) => (Err(e), vec![]),
            Err(panic) => {
                let msg = panic
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| panic.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "unknown panic".into());
                (Err(format!("internal error: {msg}")), vec![])
            }
        };
        PointResult {
            index,
            outcome,
            margins,
        }
    }

    /// A hash of everything that decides the rows: program version, base values and relay
    /// settings, axes and their values, combination, margins. Shards merge, and a run
    /// resumes, only with the same fingerprint.
    pub fn fingerprint(&self) -> String {
        let mut h = Fnv::new();
        h.text(env!("CARGO_PKG_VERSION"));
        h.text(&self.base.to_json().to_string());
        match &self.base_scenario {
            Base::Smib(sc) => h.text(&format!("{:?}", sc.relay)),
            Base::Network { scenario, .. } => h.text(&format!("{:?}", scenario.relays)),
        }
        h.text(&self.combine);
        if self.early_exit != gfmswing_sim::EarlyExit::default() {
            h.text(&format!("{:?}", self.early_exit));
        }
        for k in &self.schemes {
            h.text(k.name());
        }
        for g in &self.groups {
            h.text(&format!("{g:?}"));
        }
        for a in &self.axes {
            h.text(&a.field);
            h.write(&(a.values.len() as u64).to_le_bytes());
            for v in &a.values {
                h.value(v);
            }
        }
        for m in &self.margins {
            h.text(&m.field);
            h.text(m.criterion.as_str());
            for x in [m.lo, m.hi, m.tol] {
                h.write(&x.to_bits().to_le_bytes());
            }
        }
        format!("{:016x}", h.0)
    }

    /// Column names of the results, in order.
    pub fn columns(&self) -> Vec<String> {
        self.table(&[])
            .columns
            .into_iter()
            .map(|(n, _)| n)
            .collect()
    }

    /// The results table of `results` (in the order given).
    pub fn table(&self, results: &[PointResult]) -> Table {
        let mut t = Table::default();
        t.push(
            "point",
            Column::I64(results.iter().map(|r| Some(r.index as i64)).collect()),
        );
        let idx: Vec<Vec<usize>> = results
            .iter()
            .map(|r| self.value_indices(r.index))
            .collect();
        for (j, a) in self.axes.iter().enumerate() {
            let vals = idx.iter().map(|k| &a.values[k[j]]);
            let col = match a.param.kind {
                Kind::Float { .. } => Column::F64(
                    vals.map(|v| match v {
                        Value::Float(x) => *x,
                        Value::Int(x) => *x as f64,
                        _ => f64::NAN,
                    })
                    .collect(),
                ),
                Kind::Int { .. } => Column::I64(
                    vals.map(|v| match v {
                        Value::Int(x) => Some(*x),
                        _ => None,
                    })
                    .collect(),
                ),
                Kind::Bool => Column::Bool(
                    vals.map(|v| match v {
                        Value::Bool(b) => Some(*b),
                        _ => None,
                    })
                    .collect(),
                ),
                _ => Column::Text(
                    vals.map(|v| match v {
                        Value::Text(s) => s.clone(),
                        other => format!("{other:?}"),
                    })
                    .collect(),
                ),
            };
            t.push(&a.field, col);
        }
        if self.is_network() {
            let ok: Vec<Option<&NetPoint>> = results
                .iter()
                .map(|r| match &r.outcome {
                    Ok(Outcome::Network(p)) => Some(&**p),
                    _ => None,
                })
                .collect();
            netsweep::push_columns(&mut t, &ok);
            push_error(&mut t, results);
            return t;
        }
        let ok: Vec<Option<&PointOutcome>> = results
            .iter()
            .map(|r| match &r.outcome {
                Ok(Outcome::Smib(p)) => Some(&**p),
                _ => None,
            })
            .collect();
        let f = |g: &dyn Fn(&PointOutcome) -> f64| {
            Column::F64(ok.iter().map(|o| o.map_or(f64::NAN, g)).collect())
        };
        let b =
            |g: &dyn Fn(&PointOutcome) -> bool| Column::Bool(ok.iter().map(|o| o.map(g)).collect());
        let s = |g: &dyn Fn(&PointOutcome) -> String| {
            Column::Text(ok.iter().map(|o| o.map(g).unwrap_or_default()).collect())
        };
        let i =
            |g: &dyn Fn(&PointOutcome) -> i64| Column::I64(ok.iter().map(|o| o.map(g)).collect());
        t.push("stable", b(&|o| o.analysis.stable));
        t.push("settled", b(&|o| o.analysis.settled));
        t.push("pole_slips", i(&|o| i64::from(o.analysis.pole_slips)));
        t.push(
            "first_slip_s",
            f(&|o| o.analysis.first_slip_s.unwrap_or(f64::NAN)),
        );
        t.push("max_delta_deg", f(&|o| o.analysis.max_delta_deg));
        t.push("min_delta_deg", f(&|o| o.analysis.min_delta_deg));
        t.push("final_delta_deg", f(&|o| o.analysis.final_delta_deg));
        t.push("max_i_pu", f(&|o| o.analysis.max_i_pu));
        t.push("ground_truth", s(&|o| o.truth.as_str().to_string()));
        t.push("entered_outer", b(&|o| o.entered_outer));
        t.push("entered_middle", b(&|o| o.entered_middle));
        t.push("entered_inner", b(&|o| o.entered_inner));
        t.push("psb", b(&|o| o.psb));
        t.push("ost", b(&|o| o.ost));
        t.push("ost_count", i(&|o| i64::from(o.ost_count)));
        t.push("zone_trip", b(&|o| !o.zone_trips.is_empty()));
        t.push(
            "zone_trips",
            s(&|o| {
                o.zone_trips
                    .iter()
                    .map(|z| z.name())
                    .collect::<Vec<_>>()
                    .join(";")
            }),
        );
        t.push("first_trip_s", f(&|o| o.first_trip_s.unwrap_or(f64::NAN)));
        t.push("verdict", s(&|o| o.verdict.as_str().to_string()));
        for k in &self.schemes {
            let cell = |o: &PointOutcome| o.by_scheme.iter().find(|c| c.scheme == *k).copied();
            let name = k.name();
            t.push(
                &format!("verdict.{name}"),
                s(&|o| cell(o).map_or(String::new(), |c| c.verdict.as_str().to_string())),
            );
            t.push(
                &format!("psb.{name}"),
                b(&|o| cell(o).is_some_and(|c| c.psb)),
            );
            t.push(
                &format!("ost.{name}"),
                b(&|o| cell(o).is_some_and(|c| c.ost)),
            );
            t.push(
                &format!("zone_trip.{name}"),
                b(&|o| cell(o).is_some_and(|c| c.zone_trip)),
            );
        }
        for (j, m) in self.margins.iter().enumerate() {
            fn get(r: &PointResult, j: usize) -> Option<&MarginResult> {
                r.margins.get(j)
            }
            t.push(
                &format!("margin.{}", m.field),
                Column::F64(
                    results
                        .iter()
                        .map(|r| get(r, j).and_then(|x| x.margin).unwrap_or(f64::NAN))
                        .collect(),
                ),
            );
            t.push(
                &format!("margin_status.{}", m.field),
                Column::Text(
                    results
                        .iter()
                        .map(|r| {
                            get(r, j)
                                .map(|x| x.status.as_str().to_string())
                                .unwrap_or_default()
                        })
                        .collect(),
                ),
            );
        }
        push_error(&mut t, results);
        t
    }

    /// The manifest written as `sweep.json` for shard `shard`.
    pub fn manifest(&self, shard: Shard) -> Json {
        json!({
            "format": FORMAT,
            "gfmswing_version": crate::version(),
            "name": self.name,
            "description": self.description,
            "sweep_file": self.file,
            "base_file": self.base_file.display().to_string(),
            "fingerprint": self.fingerprint(),
            "points": self.len,
            "combine": self.combine,
            "axes": self.axes.iter().map(|a| json!({
                "field": a.field,
                "kind": a.kind,
                "group": a.group,
                "values": a.values.len(),
            })).collect::<Vec<_>>(),
            "margins": self.margins.iter().map(|m| json!({
                "param": m.field, "lo": m.lo, "hi": m.hi, "tol": m.tol,
                "criterion": m.criterion.as_str(),
            })).collect::<Vec<_>>(),
            "schemes": self.schemes.iter().map(|k| k.name()).collect::<Vec<_>>(),
            "columns": self.columns(),
            "chunk_size": self.chunk_size,
            "shard": { "k": shard.k, "n": shard.n },
            "shard_points": shard.count(self.len),
            "base_scenario": self.base.to_json(),
        })
    }
}

/// The `error` column: what went wrong at each point (empty: nothing).
fn push_error(t: &mut Table, results: &[PointResult]) {
    t.push(
        "error",
        Column::Text(
            results
                .iter()
                .map(|r| r.outcome.as_ref().err().cloned().unwrap_or_default())
                .collect(),
        ),
    );
}

/// Axis `index` of the sweep file (its own fields are named `axes.{index}.…`).
fn read_axis(
    schema: &Schema,
    base: &Resolved,
    elem: &Resolved,
    index: usize,
    seed: u64,
) -> Result<Axis, StudyError> {
    let field = elem.text(keys::FIELD).to_string();
    let field_origin = elem.origin(keys::FIELD);
    let kind = elem.text("kind").to_string();
    let mut probe = base.clone();
    let paths = expand_field(base, &field);
    let Some(first) = paths.first() else {
        return Err(invalid(
            &field_origin,
            &field,
            "the base scenario has no elements in this array".into(),
            "ARRAY.*.FIELD over an array the base scenario has entries in",
        ));
    };
    // Unknown paths fail with the known fields as a hint, whatever the value.
    if let Err(e @ ConfigError::UnknownField { .. }) =
        probe.set_checked(first, RawValue::Float(f64::NAN), field_origin.clone())
    {
        return Err(e.into());
    }
    let Some(param) = field_param_in(schema, base, first) else {
        return Err(invalid(
            &field_origin,
            &field,
            "the kind of an array element cannot be swept (write one sweep per kind)".into(),
            "any other scenario field",
        ));
    };
    let real = matches!(param.kind, Kind::Float { .. });
    if kind != "list" && !real {
        return Err(invalid(
            &field_origin,
            &field,
            format!(
                "a {kind} axis needs a real-valued field; this one is {}",
                param.kind.allowed(param.unit)
            ),
            "a list axis for this field",
        ));
    }
    let f = |k: &str| elem.f64(k);
    let n = if kind == "list" {
        0
    } else {
        elem.int(keys::N) as usize
    };
    let (raws, origins): (Vec<RawValue>, Vec<Origin>) = match kind.as_str() {
        "list" => {
            let items = elem.list(keys::VALUES);
            if items.is_empty() {
                return Err(invalid(
                    &elem.origin(keys::VALUES),
                    &field,
                    "a list axis needs at least one value".into(),
                    "a non-empty array",
                ));
            }
            items.iter().cloned().unzip()
        }
        "linear" | "log" => {
            let (a, b) = (f("start"), f("stop"));
            if kind == "log" {
                for key in ["start", "stop"] {
                    if f(key) <= 0.0 {
                        return Err(StudyError::Config(ConfigError::OutOfRange {
                            origin: elem.origin(key),
                            field: format!("axes.{index}.{key}"),
                            value: format!("{}", f(key)),
                            allowed: "(0, inf) for a log axis".into(),
                        }));
                    }
                }
            }
            let (la, lb) = (a.ln(), b.ln());
            let vals = (0..n)
                .map(|k| {
                    if n == 1 || k == 0 {
                        a
                    } else if k == n - 1 {
                        b
                    } else {
                        let s = k as f64 / (n - 1) as f64;
                        if kind == "log" {
                            (la + (lb - la) * s).exp()
                        } else {
                            a + (b - a) * s
                        }
                    }
                })
                .map(RawValue::Float)
                .collect();
            (vals, vec![elem.origin(keys::START)])
        }
        _ => {
            let (lo, hi) = (f("lo"), f("hi"));
            if lo > hi {
                return Err(invalid(
                    &elem.origin(keys::HI),
                    &format!("axes.{index}.hi"),
                    format!("hi = {hi} is below lo = {lo}"),
                    &format!("[{lo}, inf)"),
                ));
            }
            let log = elem.text(keys::DISTRIBUTION) == "log_uniform";
            if log && lo <= 0.0 {
                return Err(StudyError::Config(ConfigError::OutOfRange {
                    origin: elem.origin(keys::LO),
                    field: format!("axes.{index}.lo"),
                    value: format!("{lo}"),
                    allowed: "(0, inf) for distribution = \"log_uniform\"".into(),
                }));
            }
            let mut h = Fnv::new();
            h.text(&field);
            let mut rng = SplitMix(seed ^ h.0);
            let vals = (0..n)
                .map(|_| {
                    let u = rng.unit();
                    let x = if log {
                        (lo.ln() + u * (hi.ln() - lo.ln())).exp()
                    } else {
                        lo + u * (hi - lo)
                    };
                    RawValue::Float(x.clamp(lo, hi))
                })
                .collect();
            (vals, vec![elem.origin(keys::LO)])
        }
    };
    let mut values = Vec::with_capacity(raws.len());
    for (k, raw) in raws.into_iter().enumerate() {
        let origin = if origins.len() == 1 {
            &origins[0]
        } else {
            &origins[k]
        };
        set_field(&mut probe, &field, raw, origin.clone())?;
        values.push(
            get_path(schema, &probe, first)
                .cloned()
                .expect("a value that was just set"),
        );
    }
    Ok(Axis {
        field,
        kind,
        group: elem.opt_text(keys::GROUP).map(str::to_string),
        values,
        param,
        origins,
    })
}

/// Which axes vary together: one group per axis (cartesian) unless they share a `group`
/// name; one group of all axes (zip). Zipped axes need equal lengths.
fn group_axes(r: &Resolved, axes: &[Axis], combine: &str) -> Result<Vec<Vec<usize>>, StudyError> {
    let mut groups: Vec<(Option<String>, Vec<usize>)> = Vec::new();
    for (k, a) in axes.iter().enumerate() {
        if combine == "zip" {
            if let Some(g) = &a.group {
                return Err(invalid(
                    &r.array("axes")[k].origin(keys::GROUP),
                    &format!("axes.{k}.group"),
                    format!("group `{g}` has no meaning with combine = \"zip\" (all axes move together)"),
                    "no group, or combine = \"cartesian\"",
                ));
            }
            if groups.is_empty() {
                groups.push((None, vec![]));
            }
            groups[0].1.push(k);
            continue;
        }
        match groups
            .iter_mut()
            .find(|(name, _)| name.is_some() && *name == a.group)
        {
            Some((_, members)) => members.push(k),
            None => groups.push((a.group.clone(), vec![k])),
        }
    }
    for (name, members) in &groups {
        let first = &axes[members[0]];
        for &m in &members[1..] {
            let a = &axes[m];
            if a.values.len() != first.values.len() {
                let how = match name {
                    Some(g) => format!("axes of group `{g}`"),
                    None => "zipped axes".into(),
                };
                return Err(invalid(
                    &r.array("axes")[m].origin(keys::FIELD),
                    &a.field,
                    format!(
                        "{how} need equal lengths: `{}` has {} values, `{}` has {}",
                        first.field,
                        first.values.len(),
                        a.field,
                        a.values.len()
                    ),
                    &format!("{} values", first.values.len()),
                ));
            }
        }
    }
    Ok(groups.into_iter().map(|(_, m)| m).collect())
}

/// Margin `index` of the sweep file (its own fields are named `margins.{index}.…`).
fn read_margin(base: &Resolved, m: &Resolved, index: usize) -> Result<MarginSpec, StudyError> {
    let field = m.text(keys::PARAM).to_string();
    margin::check_field(base, &field, &m.origin(keys::PARAM))?;
    let (lo, hi) = (m.f64(keys::LO), m.f64(keys::HI));
    let mut probe = base.clone();
    for key in ["lo", "hi"] {
        probe.set_checked(&field, RawValue::Float(m.f64(key)), m.origin(key))?;
    }
    if lo >= hi {
        return Err(invalid(
            &m.origin(keys::HI),
            &format!("margins.{index}.hi"),
            format!("hi = {hi} is not above lo = {lo}"),
            &format!("({lo}, inf)"),
        ));
    }
    Ok(MarginSpec {
        tol: m
            .opt_f64(keys::TOL)
            .unwrap_or_else(|| margin::default_tol(lo, hi)),
        criterion: margin::Criterion::parse(m.text(keys::CRITERION))
            .expect("checked by the schema"),
        field,
        lo,
        hi,
    })
}

/// What one point's run gave (the parts that go into its row).
#[derive(Debug, Clone, PartialEq)]
pub struct PointOutcome {
    pub analysis: Analysis,
    pub truth: GroundTruth,
    pub verdict: Verdict,
    pub entered_outer: bool,
    pub entered_middle: bool,
    pub entered_inner: bool,
    pub psb: bool,
    pub ost: bool,
    pub ost_count: u32,
    pub zone_trips: Vec<ZoneId>,
    pub first_trip_s: Option<f64>,
    /// Every scheme judged at this point, the base relay's first.
    pub by_scheme: Vec<SchemeCells>,
}

/// One scheme's cells of a row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SchemeCells {
    pub scheme: SchemeKind,
    pub verdict: Verdict,
    pub psb: bool,
    pub ost: bool,
    pub zone_trip: bool,
}

/// What one point gave: a SMIB run's cells, or a network run's.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    Smib(Box<PointOutcome>),
    Network(Box<NetPoint>),
}

/// One point: its outcome (or the error text) and its margins.
#[derive(Debug, Clone, PartialEq)]
pub struct PointResult {
    pub index: usize,
    pub outcome: Result<Outcome, String>,
    pub margins: Vec<MarginResult>,
}

/// The K-th of N deterministic slices of a sweep (1 ≤ K ≤ N): the points whose index is
/// K − 1 modulo N, so neighbouring points (of similar cost) spread over the shards.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub k: usize,
    pub n: usize,
}

impl Shard {
    /// The whole sweep.
    pub const WHOLE: Shard = Shard { k: 1, n: 1 };

    /// Parse `K/N`.
    pub fn parse(text: &str) -> Result<Shard, StudyError> {
        let bad = || StudyError::Shard {
            text: text.to_string(),
        };
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let (k, n): (usize, usize) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if k == 0 || k > n {
            return Err(bad());
        }
        Ok(Shard { k, n })
    }
    /// The point indices of this shard, ascending.
    pub fn indices(&self, total: usize) -> impl Iterator<Item = usize> {
        (self.k - 1..total).step_by(self.n)
    }
    pub fn count(&self, total: usize) -> usize {
        if total < self.k {
            0
        } else {
            (total - self.k) / self.n + 1
        }
    }
}

/// At most this many worker threads per core: more only costs memory and start-up time
/// (creating 100 000 threads took 33 s) and cannot run faster.
pub const MAX_THREADS_PER_CORE: usize = 4;

/// A pool of `threads` workers (`None`: rayon's default, `RAYON_NUM_THREADS` or one per core),
/// at most [`MAX_THREADS_PER_CORE`] per core.
pub fn thread_pool(threads: Option<usize>) -> Result<rayon::ThreadPool, StudyError> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let max = MAX_THREADS_PER_CORE * cores;
    if let Some(asked) = threads.filter(|&n| n > max) {
        return Err(StudyError::Threads { asked, max, cores });
    }
    Ok(rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()?)
}

/// Run `indices` on `pool` (rows in the order given, whatever the scheduling), telling
/// `progress` of each finished point.
pub fn run_points_in(
    sweep: &Sweep,
    indices: &[usize],
    pool: &rayon::ThreadPool,
    progress: &dyn Progress,
) -> Vec<PointResult> {
    pool.install(|| {
        indices
            .par_iter()
            .map(|&i| {
                let r = sweep.evaluate(i);
                progress.advance(1);
                r
            })
            .collect()
    })
}

/// Every point in memory, no files: the results table (for reports and tests). `threads`:
/// `None` for rayon's default (`RAYON_NUM_THREADS` or one per core).
pub fn run_sweep(
    sweep: &Sweep,
    threads: Option<usize>,
    progress: &dyn Progress,
) -> Result<Table, StudyError> {
    let indices: Vec<usize> = (0..sweep.len()).collect();
    progress.start(&sweep.name, indices.len() as u64, 0);
    let rows = run_points_in(sweep, &indices, &thread_pool(threads)?, progress);
    progress.finish();
    Ok(sweep.table(&rows))
}

/// Read a sweep file and run it in memory: the results table (what `gfmswing sweep` writes
/// as `results.parquet`).
pub fn run_sweep_file(path: &Path) -> Result<Table, StudyError> {
    run_sweep(&Sweep::load(path)?, None, crate::NO_PROGRESS)
}

/// The sample points of a sweep of `len` points: up to `k` distinct indices at golden-ratio
/// spacing over the index (a low-discrepancy sequence, so every region of the sweep and
/// every axis's fast-varying values are visited), in the order they are run. The same on
/// every machine.
pub fn sample_indices(len: usize, k: usize) -> Vec<usize> {
    if len <= k {
        return (0..len).collect();
    }
    let phi = (5f64.sqrt() - 1.0) / 2.0;
    let mut out = Vec::with_capacity(k);
    let mut j = 0u64;
    while out.len() < k {
        let x = (0.5 + j as f64 * phi).fract();
        let i = ((x * len as f64) as usize).min(len - 1);
        if !out.contains(&i) {
            out.push(i);
        }
        j += 1;
    }
    out
}

/// Up to `max` sample points ([`sample_indices`]) run one after the other on this thread
/// until `budget` is spent (after at least one): `(point, seconds, failed)` each.
pub fn time_samples(sw: &Sweep, max: usize, budget: Duration) -> Vec<(usize, f64, bool)> {
    let t0 = Instant::now();
    let mut out = Vec::new();
    for i in sample_indices(sw.len(), max) {
        let t = Instant::now();
        let failed = sw.evaluate(i).outcome.is_err();
        out.push((i, t.elapsed().as_secs_f64(), failed));
        if t0.elapsed() > budget {
            break;
        }
    }
    out
}

/// The mean time of one point on one thread, from [`time_samples`].
pub fn point_cost_s(sw: &Sweep, max: usize, budget: Duration) -> Option<f64> {
    let s = time_samples(sw, max, budget);
    (!s.is_empty()).then(|| s.iter().map(|x| x.1).sum::<f64>() / s.len() as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Errors about an axis's or a margin's own fields name the indexed path
    /// (`axes.1.hi`), like errors about event fields (`events.0.duration_s`).
    #[test]
    fn axis_and_margin_errors_name_the_indexed_path() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/paper");
        let head = "base = \"case-a-none.toml\"\n[[axes]]\nkind = \"list\"\nfield = \"controls.d_p\"\nvalues = [0.05]\n";
        for (body, field) in [
            ("[[axes]]\nkind = \"random\"\nfield = \"controls.h_s\"\nlo = 2.0\nhi = 1.0\nn = 3\n", "axes.1.hi"),
            ("[[axes]]\nkind = \"log\"\nfield = \"controls.h_s\"\nstart = 0.0\nstop = 1.0\nn = 3\n", "axes.1.start"),
            ("[[axes]]\nkind = \"random\"\ndistribution = \"log_uniform\"\nfield = \"controls.h_s\"\nlo = 0.0\nhi = 1.0\nn = 3\n", "axes.1.lo"),
            ("[[margins]]\nparam = \"events.0.jump_rad\"\nlo = -1.0\nhi = -2.0\n", "margins.0.hi"),
        ] {
            let text = format!("{head}{body}");
            let e = Sweep::from_text("s.toml", &text, Some(&dir)).expect_err(body);
            assert!(e.to_string().contains(&format!("`{field}`")), "{field}: {e}");
        }
    }

    #[test]
    fn samples_are_distinct_deterministic_and_spread() {
        assert_eq!(sample_indices(3, 8), [0, 1, 2]);
        let s = sample_indices(48, 8);
        assert_eq!(s, sample_indices(48, 8));
        assert_eq!(s.len(), 8);
        let mut d = s.clone();
        d.sort_unstable();
        d.dedup();
        assert_eq!(d.len(), 8, "{s:?}");
        // Every quarter of the index, and all four values of a fastest axis of 4.
        for q in 0..4 {
            assert!(s.iter().any(|&i| i * 4 / 48 == q), "{s:?}");
            assert!(s.iter().any(|&i| i % 4 == q), "{s:?}");
        }
        assert_eq!(sample_indices(1_000_000, 8).len(), 8);
    }

    #[test]
    fn sweep_reference_is_current() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/sweep-reference.md");
        let want = reference_markdown();
        if std::env::var_os("GFMSWING_BLESS").is_some() {
            std::fs::write(&path, &want).unwrap();
        }
        let have = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(
            have == want,
            "docs/sweep-reference.md is stale: run GFMSWING_BLESS=1 cargo test -p gfmswing-study sweep_reference"
        );
    }

    #[test]
    fn shards_partition_the_points() {
        assert_eq!(Shard::parse("2/3").unwrap(), Shard { k: 2, n: 3 });
        for bad in ["0/3", "4/3", "3", "a/b", "1/0", ""] {
            assert!(
                matches!(Shard::parse(bad), Err(StudyError::Shard { .. })),
                "{bad}"
            );
        }
        for total in [0, 1, 2, 7, 10] {
            let mut seen = vec![0; total];
            for k in 1..=3 {
                let s = Shard { k, n: 3 };
                let idx: Vec<usize> = s.indices(total).collect();
                assert_eq!(idx.len(), s.count(total), "count of {k}/3 of {total}");
                assert!(idx.windows(2).all(|w| w[0] < w[1]));
                for i in idx {
                    seen[i] += 1;
                }
            }
            assert!(
                seen.iter().all(|&c| c == 1),
                "every point in exactly one shard"
            );
        }
        assert_eq!(Shard::WHOLE.indices(4).collect::<Vec<_>>(), [0, 1, 2, 3]);
    }

    #[test]
    fn random_numbers_are_portable() {
        // SplitMix64's published first outputs for seed 0: the same on every machine.
        let mut r = SplitMix(0);
        assert_eq!(r.next_u64(), 0xe220_a839_7b1d_cdaf);
        assert_eq!(r.next_u64(), 0x6e78_9e6a_a1b9_65f4);
        let mut h = Fnv::new();
        h.write(b"a");
        assert_eq!(h.0, 0xaf63_dc4c_8601_ec8c, "FNV-1a 64 of \"a\"");
    }
}
