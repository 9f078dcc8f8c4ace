//! `gfmswing reproduce`: re-run the paper's Section V (every case file, both fidelities, the
//! stability margins) and judge each of its claims with numbers computed from the runs.

use std::path::{Path, PathBuf};

use gfmswing_model::{LimiterKind, Strategy};
use gfmswing_relay::{Element, EventKind, GroundTruth, Level, SchemeKind, Verdict, ZoneId};
use rayon::prelude::*;
use serde_json::{json, Value};

use crate::margin::{margin, MarginResult};
use crate::run::{narrowed, run, theory_of, trajectory_deviation, RunResult};
use crate::scenario::Scenario;
use crate::sweep::Sweep;
use crate::table::{Column, Table};
use crate::{Fidelity, MarginKind, Progress, StudyError};

/// The paper's case files, built into the program: `(stem, text)` of every
/// `cases/paper/*.toml`, so that `gfmswing reproduce` runs from any directory.
pub const PAPER_CASES: [(&str, &str); 16] = [
    (
        "case-a-adaptive",
        include_str!("../../../cases/paper/case-a-adaptive.toml"),
    ),
    (
        "case-a-none",
        include_str!("../../../cases/paper/case-a-none.toml"),
    ),
    (
        "case-a-variable",
        include_str!("../../../cases/paper/case-a-variable.toml"),
    ),
    (
        "case-b-adaptive",
        include_str!("../../../cases/paper/case-b-adaptive.toml"),
    ),
    (
        "case-b-none",
        include_str!("../../../cases/paper/case-b-none.toml"),
    ),
    (
        "case-b-variable",
        include_str!("../../../cases/paper/case-b-variable.toml"),
    ),
    ("case-c1", include_str!("../../../cases/paper/case-c1.toml")),
    ("case-c2", include_str!("../../../cases/paper/case-c2.toml")),
    ("case-c3", include_str!("../../../cases/paper/case-c3.toml")),
    ("case-d", include_str!("../../../cases/paper/case-d.toml")),
    (
        "case-e1-adaptive",
        include_str!("../../../cases/paper/case-e1-adaptive.toml"),
    ),
    (
        "case-e1-none",
        include_str!("../../../cases/paper/case-e1-none.toml"),
    ),
    (
        "case-e1-variable",
        include_str!("../../../cases/paper/case-e1-variable.toml"),
    ),
    (
        "case-e2-adaptive",
        include_str!("../../../cases/paper/case-e2-adaptive.toml"),
    ),
    (
        "case-e2-none",
        include_str!("../../../cases/paper/case-e2-none.toml"),
    ),
    (
        "case-e2-variable",
        include_str!("../../../cases/paper/case-e2-variable.toml"),
    ),
];

/// The name built-in cases carry in summaries and errors: the path they have in the
/// repository (so a reproduction from the built-in cases writes the same files as one from
/// `--cases cases/paper` at the repository root).
pub const PAPER_CASES_DIR: &str = "cases/paper";

/// One case file: its stem, the name it carries, its text and the folder its relative
/// paths are resolved from.
#[derive(Debug, Clone)]
pub struct CaseFile {
    pub stem: String,
    pub file: String,
    pub text: String,
    pub dir: Option<PathBuf>,
}

impl CaseFile {
    /// The validated scenario with `sets` applied.
    pub fn load(&self, sets: &[(String, String)]) -> Result<Scenario, StudyError> {
        Scenario::from_text(&self.file, &self.text, self.dir.as_deref(), sets)
    }
}

/// The case files of a reproduction: every `*.toml` of `dir` in name order, or the built-in
/// [`PAPER_CASES`] when `dir` is `None`.
pub fn case_files(dir: Option<&Path>) -> Result<Vec<CaseFile>, StudyError> {
    let Some(dir) = dir else {
        return Ok(PAPER_CASES
            .iter()
            .map(|(stem, text)| CaseFile {
                stem: stem.to_string(),
                file: format!("{PAPER_CASES_DIR}/{stem}.toml"),
                text: text.to_string(),
                dir: None,
            })
            .collect());
    };
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|source| StudyError::CaseDir {
            dir: dir.to_path_buf(),
            source,
        })?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(StudyError::NoCases {
            dir: dir.to_path_buf(),
        });
    }
    files
        .iter()
        .map(|f| {
            Ok(CaseFile {
                stem: f
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default(),
                file: f.display().to_string(),
                text: crate::read_text(f)?,
                dir: f.parent().map(Path::to_path_buf),
            })
        })
        .collect()
}

fn find<'a>(cases: &'a [CaseFile], stem: &str) -> Option<&'a CaseFile> {
    cases.iter().find(|c| c.stem == stem)
}

/// What to reproduce.
#[derive(Debug, Clone)]
pub struct Options {
    /// Folder of case files; `None`: the built-in paper cases ([`PAPER_CASES`]).
    pub cases_dir: Option<PathBuf>,
    pub fidelities: Vec<Fidelity>,
    /// Run the stability-margin bisections (the slowest part).
    pub margins: bool,
    /// Folder of the report's sweep files; when set, the verdict maps over (H, D_p) for Case A
    /// and over (Z_l, Z_g) for Case D are run per limiter (about 4 500 phasor runs).
    pub maps_dir: Option<PathBuf>,
    /// Folder of the network studies (`networks-*.toml` sweeps); when set, each is run and
    /// the paper's conclusions are judged on it (`crate::netreproduce`).
    pub networks_dir: Option<PathBuf>,
}

/// One simulation of the reproduction.
#[derive(Debug, Clone)]
pub struct Job {
    /// Case file stem, e.g. `case-a-none`; alternate readings add a suffix (`case-c1@none`).
    pub case: String,
    pub fidelity: Fidelity,
    pub scenario: Scenario,
}

/// A finished job.
#[derive(Debug, Clone)]
pub struct Done {
    pub case: String,
    pub fidelity: Fidelity,
    pub scenario: Scenario,
    pub result: Result<RunResult, String>,
}

/// A stability margin of the report's table.
#[derive(Debug, Clone)]
pub struct MarginRow {
    pub strategy: LimiterKind,
    pub fidelity: Fidelity,
    pub kind: MarginKind,
    pub result: Result<MarginResult, String>,
}

/// One scheme's verdict in the scheme × limiter comparison.
#[derive(Debug, Clone, PartialEq)]
pub struct SchemeCell {
    pub scheme: SchemeKind,
    pub verdict: Verdict,
    pub psb: bool,
    pub ost: bool,
    pub zone_trips: Vec<ZoneId>,
}

/// One row of the scheme × limiter comparison: a paper case under one limiter.
#[derive(Debug, Clone)]
pub struct CompareRow {
    /// The case (`A`, `B`, `C-I`, …) and the file it comes from.
    pub case: &'static str,
    pub file: &'static str,
    /// A GFM limiter, or the synchronous-generator reference.
    pub limiter: Strategy,
    pub fidelity: Fidelity,
    /// Ground truth and every scheme's verdict, or the run's error.
    pub result: Result<(GroundTruth, Vec<SchemeCell>), String>,
}

/// The cases of the scheme × limiter comparison: `(label, case file)`; each is run under
/// every limiter (its `limiter.kind` overridden) and judged by every scheme.
pub const COMPARE_CASES: [(&str, &str); 8] = [
    ("A", "case-a-variable"),
    ("B", "case-b-variable"),
    ("C-I", "case-c1"),
    ("C-II", "case-c2"),
    ("C-III", "case-c3"),
    ("D", "case-d"),
    ("E-I", "case-e1-variable"),
    ("E-II", "case-e2-variable"),
];

/// Every limiter of the comparison: the model's kinds, then the SG reference.
pub fn compare_limiters() -> Vec<Strategy> {
    let mut v: Vec<Strategy> = LimiterKind::ALL.into_iter().map(Strategy::Gfm).collect();
    v.push(Strategy::Sg);
    v
}

/// The comparison's scenarios: `(case, file, limiter, fidelity, scenario)`.
type CompareJob = (&'static str, &'static str, Strategy, Fidelity, Scenario);

fn compare_jobs(
    cases: &[CaseFile],
    fidelities: &[Fidelity],
) -> Result<Vec<CompareJob>, StudyError> {
    let mut v = Vec::new();
    for &fid in fidelities {
        for (case, file) in COMPARE_CASES {
            let Some(cf) = find(cases, file) else {
                continue;
            };
            for lim in compare_limiters() {
                let mut sets = vec![("fidelity".to_string(), fid.name().to_string())];
                match lim {
                    Strategy::Sg => sets.push(("source.kind".into(), "sg".into())),
                    Strategy::Gfm(k) => sets.push(("limiter.kind".into(), k.name().into())),
                }
                let mut sc = cf.load(&sets)?;
                sc.set_schemes(&SchemeKind::ALL);
                v.push((case, file, lim, fid, sc));
            }
        }
    }
    Ok(v)
}

/// One comparison row, and the run itself when `keep` (a case's run it serves).
fn compare_one(job: CompareJob, keep: bool) -> (CompareRow, Option<Result<RunResult, String>>) {
    let (case, file, limiter, fidelity, sc) = job;
    let full = run(&sc).map_err(|e| e.to_string());
    let result = full
        .as_ref()
        .map(|r| {
            let cells = r
                .schemes
                .iter()
                .map(|x| SchemeCell {
                    scheme: x.scheme,
                    verdict: x.verdict,
                    psb: x.relay.psb,
                    ost: x.relay.ost,
                    zone_trips: x.relay.zone_trips.clone(),
                })
                .collect();
            (r.truth, cells)
        })
        .map_err(|e| e.clone());
    let row = CompareRow {
        case,
        file,
        limiter,
        fidelity,
        result,
    };
    (row, keep.then_some(full))
}

/// Everything the report shows.
#[derive(Debug, Clone)]
pub struct Reproduction {
    pub runs: Vec<Done>,
    pub margins: Vec<MarginRow>,
    pub claims: Vec<Claim>,
    /// Every scheme's verdict for every paper case under every limiter.
    pub comparison: Vec<CompareRow>,
    /// Verdict maps, with every scheme's tally.
    pub maps: Vec<VerdictMap>,
    /// The network studies and the statements judged on them.
    pub networks: Vec<crate::netreproduce::NetworkStudy>,
    pub network_claims: Vec<crate::netreproduce::NetClaim>,
}

/// One statement of the paper's Section V, judged per fidelity.
#[derive(Debug, Clone, PartialEq)]
pub struct Claim {
    pub id: &'static str,
    pub statement: &'static str,
    /// One per fidelity.
    pub verdicts: Vec<ClaimVerdict>,
}

/// How a claim fares in one model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    Reproduced,
    NotReproduced,
    /// The model cannot show what the claim is about (the reason says why).
    NotApplicable,
    /// The runs it needs failed or are missing.
    NotJudged,
}

impl Outcome {
    /// In `reproduction.json`.
    pub fn name(self) -> &'static str {
        match self {
            Outcome::Reproduced => "reproduced",
            Outcome::NotReproduced => "not_reproduced",
            Outcome::NotApplicable => "not_applicable",
            Outcome::NotJudged => "not_judged",
        }
    }
    /// As a person reads it.
    pub fn label(self) -> &'static str {
        match self {
            Outcome::Reproduced => "reproduced",
            Outcome::NotReproduced => "not reproduced",
            Outcome::NotApplicable => "not applicable in this model",
            Outcome::NotJudged => "not judged",
        }
    }
}

/// A claim's verdict in one model: the outcome, the numbers it rests on, and — unless
/// reproduced — a one-line reason computed from those numbers.
#[derive(Debug, Clone, PartialEq)]
pub struct ClaimVerdict {
    pub fidelity: Fidelity,
    pub outcome: Outcome,
    pub numbers: String,
    pub reason: Option<String>,
}

/// What a claim's test finds.
enum Judgement {
    Holds(String),
    Fails { numbers: String, reason: String },
    NotApplicable { numbers: String, reason: String },
}

/// `Holds(numbers)` if `ok`, else `Fails` with the reason `why()`.
fn judge(ok: bool, numbers: String, why: impl FnOnce() -> String) -> Judgement {
    if ok {
        Judgement::Holds(numbers)
    } else {
        Judgement::Fails {
            numbers,
            reason: why(),
        }
    }
}

/// Whether a stable equilibrium exists after the runs' last event: `P0` then against each
/// strategy's settled `P_max` (docs/equations.md §6.4; the EMT model's steady state is the
/// same): "P0 after the step 1.0 pu; P_max none 1.027 pu, … (no equilibrium: adaptive VI)".
fn after_step_equilibria(v: &[(&Done, &RunResult)]) -> String {
    let scenarios: Vec<&Scenario> = v.iter().map(|(d, _)| &d.scenario).collect();
    equilibria_after_events(&scenarios)
}

/// [`after_step_equilibria`] of the scenarios (the first one's events and P0).
fn equilibria_after_events(scenarios: &[&Scenario]) -> String {
    let Some(first) = scenarios.first() else {
        return String::new();
    };
    let sys = &first.system;
    let p0 = gfmswing_model::events::conditions_at(
        &first.events,
        f64::INFINITY,
        sys.initial_conditions().p0_pu,
        sys.network.v_grid,
    )
    .p0_pu;
    let maxima: Vec<(String, f64)> = scenarios
        .iter()
        .map(|sc| {
            let label = sc.strategy().label().to_string();
            (label, gfmswing_theory::p_max(&crate::run::theory_of(sc)).0)
        })
        .collect();
    let list: Vec<String> = maxima
        .iter()
        .map(|(l, m)| format!("{l} {}", fmt(*m)))
        .collect();
    let none: Vec<String> = maxima
        .iter()
        .filter(|(_, m)| *m < p0)
        .map(|(l, _)| l.clone())
        .collect();
    let mut out = format!(
        "P0 after the step {} pu; P_max {} pu",
        fmt(p0),
        list.join(", ")
    );
    if !none.is_empty() {
        out.push_str(&format!(
            " (no equilibrium after the step: {})",
            and_list(&none)
        ));
    }
    out
}

/// "a", "a and b", "a, b and c".
fn and_list(v: &[String]) -> String {
    match v {
        [] => String::new(),
        [a] => a.clone(),
        [rest @ .., last] => format!("{} and {last}", rest.join(", ")),
    }
}

/// The strategies of the limiter (the report's columns).
pub const STRATEGIES: [LimiterKind; 3] = LimiterKind::PAPER;

/// Every scenario of the reproduction: each `*.toml` in `cases_dir`, and Case C's second
/// reading (one strategy for all three of C-I/II/III; DESIGN §6), for each fidelity.
pub fn jobs(cases: &[CaseFile], fidelities: &[Fidelity]) -> Result<Vec<Job>, StudyError> {
    let mut out = Vec::new();
    for f in cases {
        let stem = f.stem.clone();
        for &fid in fidelities {
            let sets = vec![("fidelity".to_string(), fid.name().to_string())];
            out.push(Job {
                case: stem.clone(),
                fidelity: fid,
                scenario: f.load(&sets)?,
            });
            if stem.starts_with("case-c") {
                for s in STRATEGIES {
                    let mut sets = sets.clone();
                    sets.push(("limiter.kind".into(), s.name().into()));
                    let mut sc = f.load(&sets)?;
                    sc.name = format!("{stem}@{}", s.name());
                    out.push(Job {
                        case: format!("{stem}@{}", s.name()),
                        fidelity: fid,
                        scenario: sc,
                    });
                }
            }
        }
    }
    Ok(out)
}

/// One bisection to run: `(strategy, fidelity, kind, base scenario, field, lo, hi, tol)`.
type MarginSpec = (
    LimiterKind,
    Fidelity,
    MarginKind,
    Scenario,
    &'static str,
    f64,
    f64,
    f64,
);

/// The margin bisections: largest permanent P0 step (Case E-I base, 0.005 pu), largest grid
/// phase jump (Case A base, 0.01 rad) and the critical clearing time of Case B's fault
/// (1 ms), per strategy and fidelity.
fn margin_specs(
    cases: &[CaseFile],
    fidelities: &[Fidelity],
) -> Result<Vec<MarginSpec>, StudyError> {
    let mut v = Vec::new();
    for &fid in fidelities {
        for s in STRATEGIES {
            let s_name = s.name();
            let load = |stem: &str| match find(cases, stem) {
                Some(cf) => cf.load(&[
                    ("fidelity".into(), fid.name().to_string()),
                    ("outputs.plots".into(), "false".into()),
                ]),
                None => unreachable!("looked up before loading"),
            };
            if find(cases, &format!("case-e1-{s_name}")).is_some() {
                v.push((
                    s,
                    fid,
                    MarginKind::P0Step,
                    load(&format!("case-e1-{s_name}"))?,
                    "events.0.dp_pu",
                    0.0,
                    1.0,
                    0.005,
                ));
            }
            if find(cases, &format!("case-a-{s_name}")).is_some() {
                v.push((
                    s,
                    fid,
                    MarginKind::PhaseJump,
                    load(&format!("case-a-{s_name}"))?,
                    "events.0.jump_rad",
                    -3.1,
                    0.0,
                    0.01,
                ));
            }
            if find(cases, &format!("case-b-{s_name}")).is_some() {
                v.push((
                    s,
                    fid,
                    MarginKind::Cct,
                    load(&format!("case-b-{s_name}"))?,
                    "events.0.duration_s",
                    0.001,
                    1.0,
                    0.001,
                ));
            }
        }
    }
    Ok(v)
}

/// Run everything in parallel: every case, the scheme × limiter comparison, the margins
/// and (with `maps_dir`) the verdict maps, telling `progress` of each finished item. Writes
/// nothing: `gfmswing-store` writes each run's folder and `reproduction.json`,
/// `gfmswing-report` the page.
pub fn reproduce(opts: &Options, progress: &dyn Progress) -> Result<Reproduction, StudyError> {
    let cases = case_files(opts.cases_dir.as_deref())?;
    if let Some(dir) = &opts.maps_dir {
        if map_files(dir).is_empty() {
            // Refused before anything runs (e.g. `--maps` outside the repository).
            return Err(StudyError::NoMaps { dir: dir.clone() });
        }
    }
    if let Some(dir) = &opts.networks_dir {
        if crate::netreproduce::sweep_files(dir).is_empty() {
            return Err(StudyError::NoNetworks { dir: dir.clone() });
        }
    }
    let jobs = jobs(&cases, &opts.fidelities)?;
    let compare = compare_jobs(&cases, &opts.fidelities)?;
    let mut specs = if opts.margins {
        margin_specs(&cases, &opts.fidelities)?
    } else {
        vec![]
    };
    // Longest first (EMT before phasor) so the parallel bisections finish together; results
    // are looked up by key, so the order changes no output but the order of reproduction.json.
    specs.sort_by_key(|s| if s.1 == Fidelity::Emt { 0 } else { 1 });
    progress.start("runs", (jobs.len() + compare.len() + specs.len()) as u64, 0);
    // A run of the comparison that is also a case's run (the same file, fidelity and
    // source: the comparison only judges it by every scheme) serves both (`narrowed`).
    let key = |sc: &Scenario| (sc.file.clone(), sc.fidelity, sc.strategy());
    let serves: Vec<Option<usize>> = jobs
        .iter()
        .map(|j| compare.iter().position(|c| key(&c.4) == key(&j.scenario)))
        .collect();
    let kept: Vec<bool> = (0..compare.len())
        .map(|c| serves.contains(&Some(c)))
        .collect();
    let (comparison, shared): (Vec<CompareRow>, Vec<Option<Result<RunResult, String>>>) = compare
        .into_par_iter()
        .zip(kept)
        .map(|(j, keep)| {
            let (row, result) = compare_one(j, keep);
            progress.advance(1);
            (row, result)
        })
        .unzip();
    let runs: Vec<Done> = jobs
        .into_par_iter()
        .zip(serves)
        .map(|(j, serve)| {
            let result = match serve.and_then(|c| shared[c].as_ref()) {
                Some(Ok(wider)) => match narrowed(&j.scenario, wider) {
                    Some(r) => Ok(r),
                    None => run(&j.scenario).map_err(|e| e.to_string()),
                },
                Some(Err(e)) => Err(e.clone()),
                None => run(&j.scenario).map_err(|e| e.to_string()),
            };
            progress.advance(1);
            Done {
                case: j.case,
                fidelity: j.fidelity,
                scenario: j.scenario,
                result,
            }
        })
        .collect();
    let margins: Vec<MarginRow> = specs
        .into_par_iter()
        .map(|(strategy, fidelity, kind, sc, field, lo, hi, tol)| {
            let result = margin(&sc, field, lo, hi, tol).map_err(|e| e.to_string());
            progress.advance(1);
            MarginRow {
                strategy,
                fidelity,
                kind,
                result,
            }
        })
        .collect();
    progress.finish();
    let claims = claims(&runs, &margins, &opts.fidelities);
    let maps = match &opts.maps_dir {
        Some(dir) => verdict_maps(dir, progress),
        None => vec![],
    };
    let networks = match &opts.networks_dir {
        Some(dir) => crate::netreproduce::run_studies(dir, progress)?,
        None => vec![],
    };
    let network_claims = crate::netreproduce::claims(&networks);
    Ok(Reproduction {
        runs,
        margins,
        claims,
        comparison,
        maps,
        networks,
        network_claims,
    })
}

/// One map sweep's verdict counts per scheme: `(scheme, correct or nothing to judge,
/// points judged)`; failed points are not judged.
pub type MapTally = Vec<(SchemeKind, usize, usize)>;

/// A verdict map of the report: the sweep, its axes, its results (or the error), and every
/// scheme's tally over the same points.
#[derive(Debug, Clone)]
pub struct VerdictMap {
    /// The sweep file's stem, e.g. `case-a-h-dp-variable`.
    pub name: String,
    pub x: String,
    pub y: String,
    pub results: Result<Table, String>,
    pub tally: MapTally,
}

/// The report's verdict maps: per limiter, Case A over (H, D_p) and Case D over (Z_l, Z_g),
/// from the sweep files `case-a-h-dp-<limiter>.toml` and `case-d-zl-zg-<limiter>.toml` in
/// `dir` (a missing file is skipped), every point judged by every scheme.
/// The verdict-map sweep files present in `dir`: `(name, path, x, y)` in report order.
fn map_files(dir: &Path) -> Vec<(String, PathBuf, &'static str, &'static str)> {
    let mut v = Vec::new();
    for (stem, x, y) in [
        ("case-a-h-dp", "controls.h_s", "controls.d_p"),
        ("case-d-zl-zg", "system.z_line_pu", "system.z_grid_pu"),
    ] {
        for s in LimiterKind::ALL {
            let name = format!("{stem}-{}", s.name());
            let path = dir.join(format!("{name}.toml"));
            if path.exists() {
                v.push((name, path, x, y));
            }
        }
    }
    v
}

fn verdict_maps(dir: &Path, progress: &dyn Progress) -> Vec<VerdictMap> {
    let mut out = Vec::new();
    for (name, path, x, y) in map_files(dir) {
        let results = Sweep::load(&path)
            .and_then(|mut sw| {
                sw.schemes = SchemeKind::ALL.to_vec();
                crate::sweep::run_sweep(&sw, None, progress)
            })
            .map_err(|e| e.to_string());
        let tally = results.as_ref().map(tally_schemes).unwrap_or_default();
        out.push(VerdictMap {
            name,
            x: x.to_string(),
            y: y.to_string(),
            results,
            tally,
        });
    }
    out
}

/// Count, per scheme column `verdict.<scheme>`, the points judged correct (or with nothing
/// to judge) among those judged.
fn tally_schemes(t: &Table) -> MapTally {
    SchemeKind::ALL
        .iter()
        .filter_map(|k| {
            let col = t.column(&format!("verdict.{}", k.name()))?;
            let Column::Text(cells) = col else {
                return None;
            };
            let judged = cells.iter().filter(|c| !c.is_empty()).count();
            let good = cells
                .iter()
                .filter_map(|c| Verdict::parse(c))
                .filter(|v| v.is_good())
                .count();
            Some((*k, good, judged))
        })
        .collect()
}

impl Reproduction {
    pub fn find(&self, case: &str, fidelity: Fidelity) -> Option<&Done> {
        self.runs
            .iter()
            .find(|d| d.case == case && d.fidelity == fidelity)
    }
    /// Machine-readable summary: per run the summary.json, the margins and the claims.
    pub fn to_json(&self) -> Value {
        json!({
            "gfmswing_version": crate::version(),
            "runs": self.runs.iter().map(|d| json!({
                "case": d.case, "fidelity": d.fidelity,
                "summary": d.result.as_ref().map(|r| r.summary.clone()).unwrap_or_else(|e| json!({"error": e})),
            })).collect::<Vec<_>>(),
            "margins": self.margins.iter().map(|m| json!({
                "strategy": m.strategy.name(), "fidelity": m.fidelity, "kind": m.kind,
                "result": m.result.as_ref().map(|r| r.to_json()).unwrap_or_else(|e| json!({"error": e})),
            })).collect::<Vec<_>>(),
            "claims": self.claims.iter().map(|c| json!({
                "id": c.id, "statement": c.statement,
                "verdicts": c.verdicts.iter().map(|v| json!({
                    "fidelity": v.fidelity,
                    "outcome": v.outcome.name(),
                    "reproduced": match v.outcome {
                        Outcome::Reproduced => Some(true),
                        Outcome::NotReproduced => Some(false),
                        Outcome::NotApplicable | Outcome::NotJudged => None,
                    },
                    "numbers": v.numbers,
                    "reason": v.reason,
                })).collect::<Vec<_>>(),
            })).collect::<Vec<_>>(),
            "networks": self.networks.iter().map(|n| json!({
                "name": n.name,
                "sweep_file": n.file.display().to_string(),
                "points": n.points,
                "error": n.results.as_ref().err(),
                "showcase": n.showcase.as_ref().map(|s| json!({
                    "point": s.point,
                    "values": s.values,
                    "summary": s.result.as_ref().map(|r| r.summary.clone()).unwrap_or_else(|e| json!({"error": e})),
                })),
                "claims": self.network_claims.iter().filter(|c| c.study == n.name).map(|c| json!({
                    "id": c.id, "statement": c.statement,
                    "outcome": c.outcome.name(),
                    "carries_over": match c.outcome {
                        crate::netreproduce::Outcome::CarriesOver => Some(true),
                        crate::netreproduce::Outcome::DoesNotCarryOver => Some(false),
                        crate::netreproduce::Outcome::NotJudged => None,
                    },
                    "numbers": c.numbers,
                    "reason": c.reason,
                })).collect::<Vec<_>>(),
            })).collect::<Vec<_>>(),
            "scheme_comparison": self.comparison.iter().map(|c| json!({
                "case": c.case, "file": c.file, "limiter": c.limiter.name(), "fidelity": c.fidelity,
                "result": match &c.result {
                    Ok((truth, cells)) => json!({
                        "ground_truth": truth,
                        "schemes": cells.iter().map(|x| json!({
                            "scheme": x.scheme.name(), "verdict": x.verdict.as_str(),
                            "psb": x.psb, "ost": x.ost, "zone_trips": x.zone_trips,
                        })).collect::<Vec<_>>(),
                    }),
                    Err(e) => json!({"error": e}),
                },
            })).collect::<Vec<_>>(),
        })
    }
}

// ---- metrics the claims use (all computed from the traces) ----

fn after_first_event(d: &Done) -> f64 {
    d.scenario
        .events
        .iter()
        .map(|e| e.t_s())
        .fold(f64::INFINITY, f64::min)
}

/// Peak-to-peak δ (deg) after the first event.
pub fn swing_pp_deg(d: &Done, r: &RunResult) -> f64 {
    let t0 = after_first_event(d);
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (t, x) in r.trace.t.iter().zip(&r.trace.delta) {
        if *t > t0 {
            lo = lo.min(*x);
            hi = hi.max(*x);
        }
    }
    (hi - lo).to_degrees()
}

/// Length (pu) of the apparent-impedance path inside the relay's OUTER blinder after the
/// first event (fault rows excluded): how much of the swing the relay sees, and how far the
/// trajectory travels there (claim A-4; the paper: the adaptive trajectory "spans a longer
/// path"). Sums |Z_k − Z_{k−1}| over consecutive rows both inside.
pub fn rx_path_in_outer_pu(d: &Done, r: &RunResult) -> f64 {
    let t0 = after_first_event(d);
    let outer = d.scenario.relay.outer_char();
    let tr = &r.trace;
    let inside = |k: usize| !tr.faulted[k] && tr.t[k] > t0 && outer.contains(tr.z_app(k));
    (1..tr.len())
        .filter(|&k| inside(k - 1) && inside(k))
        .map(|k| (tr.z_app(k) - tr.z_app(k - 1)).norm())
        .sum()
}

/// What differs between the stabilities found and the ones a claim expects, per strategy.
fn stability_mismatch(found: &[bool], want: &[bool]) -> String {
    let word = |s: bool| if s { "stable" } else { "not stable" };
    let v: Vec<String> = found
        .iter()
        .zip(want)
        .zip(STRATEGIES)
        .filter(|((f, w), _)| f != w)
        .map(|((f, w), s)| format!("{} is {} (the claim: {})", s.label(), word(*f), word(*w)))
        .collect();
    and_list(&v)
}

/// Mean period (s) between upward zero crossings of Δω after the first event.
pub fn swing_period_s(d: &Done, r: &RunResult) -> Option<f64> {
    let t0 = after_first_event(d);
    let tr = &r.trace;
    let z: Vec<f64> = (1..tr.len())
        .filter(|&k| {
            tr.t[k - 1] > t0 && tr.dw[k - 1] < 0.0 && tr.dw[k] >= 0.0 && tr.t[k] > tr.t[k - 1]
        })
        .map(|k| {
            tr.t[k - 1] + (tr.t[k] - tr.t[k - 1]) * (-tr.dw[k - 1]) / (tr.dw[k] - tr.dw[k - 1])
        })
        .collect();
    (z.len() >= 2).then(|| (z[z.len() - 1] - z[0]) / (z.len() - 1) as f64)
}

/// Time (s) from the first event until δ stays within 0.5° of its final value.
pub fn settling_s(d: &Done, r: &RunResult) -> Option<f64> {
    let t0 = after_first_event(d);
    let tr = &r.trace;
    let fin = *tr.delta.last()?;
    let k = tr
        .delta
        .iter()
        .rposition(|x| (x - fin).abs().to_degrees() > 0.5)?;
    Some(tr.t[k] - t0)
}

/// Did the trajectory enter the outer blinder after the fault was cleared (plus one cycle
/// for the DFT window)?
pub fn entered_outer_after_clearing(d: &Done, r: &RunResult) -> bool {
    let clear = d
        .scenario
        .events
        .iter()
        .filter_map(|e| match *e {
            gfmswing_model::Event::Fault {
                t_s, duration_s, ..
            } => Some(t_s + duration_s),
            _ => None,
        })
        .fold(f64::NEG_INFINITY, f64::max);
    let guard = 1.0 / d.scenario.relay.f_nominal_hz;
    r.relay
        .events
        .iter()
        .any(|e| e.is(Element::Region(Level::Outer), EventKind::Entered) && e.t_s > clear + guard)
}

fn fmt(x: f64) -> String {
    if x.abs() >= 100.0 {
        format!("{x:.1}")
    } else if x.abs() >= 1.0 {
        format!("{x:.3}")
    } else {
        format!("{x:.4}")
    }
}

/// Judge the paper's Section V claims (DESIGN §6) from the runs and margins. Every number
/// in the evidence strings is computed here; nothing is typed in.
pub fn claims(runs: &[Done], margins: &[MarginRow], fidelities: &[Fidelity]) -> Vec<Claim> {
    let get = |case: &str, fid: Fidelity| {
        runs.iter()
            .find(|d| d.case == case && d.fidelity == fid)
            .and_then(|d| d.result.as_ref().ok().map(|r| (d, r)))
    };
    let mut out = Vec::new();
    let mut claim =
        |id: &'static str, statement: &'static str, f: &dyn Fn(Fidelity) -> Option<Judgement>| {
            let verdicts = fidelities
                .iter()
                .map(|&fidelity| {
                    let (outcome, numbers, reason) = match f(fidelity) {
                        Some(Judgement::Holds(n)) => (Outcome::Reproduced, n, None),
                        Some(Judgement::Fails { numbers, reason }) => {
                            (Outcome::NotReproduced, numbers, Some(reason))
                        }
                        Some(Judgement::NotApplicable { numbers, reason }) => {
                            (Outcome::NotApplicable, numbers, Some(reason))
                        }
                        None => (
                            Outcome::NotJudged,
                            "runs missing or failed".into(),
                            Some("a run this claim needs is missing or failed".into()),
                        ),
                    };
                    ClaimVerdict {
                        fidelity,
                        outcome,
                        numbers,
                        reason,
                    }
                })
                .collect();
            out.push(Claim {
                id,
                statement,
                verdicts,
            });
        };
    let strat3 = |prefix: &str, fid: Fidelity| -> Option<Vec<(&Done, &RunResult)>> {
        STRATEGIES
            .iter()
            .map(|s| get(&format!("{prefix}-{}", s.name()), fid))
            .collect()
    };

    claim(
        "A-1",
        "Case A (−1.59 rad phase jump, P0 = 0.45): the swing is stable under all three strategies.",
        &|fid| {
            let v = strat3("case-a", fid)?;
            let ok = v.iter().all(|(_, r)| r.analysis.stable);
            let unstable: Vec<String> = v
                .iter()
                .zip(STRATEGIES)
                .filter(|((_, r), _)| !r.analysis.stable)
                .map(|((_, r), s)| {
                    format!(
                        "{} ({} slip(s), settled: {})",
                        s.label(),
                        r.analysis.pole_slips,
                        r.analysis.settled
                    )
                })
                .collect();
            Some(judge(
                ok,
                v.iter()
                    .zip(STRATEGIES)
                    .map(|((_, r), s)| {
                        format!(
                            "{}: {}",
                            s.name(),
                            if r.analysis.stable {
                                "stable"
                            } else {
                                "not stable"
                            }
                        )
                    })
                    .collect::<Vec<_>>()
                    .join("; "),
                || format!("not stable: {}", and_list(&unstable)),
            ))
        },
    );
    claim("A-2", "Case A without limitation: the simulated trajectory matches the theoretical one (largest distance < 0.05 pu).", &|fid| {
        let (d, r) = get("case-a-none", fid)?;
        let dev = trajectory_deviation(&r.trace, &theory_of(&d.scenario), &d.scenario.events, false);
        Some(judge(dev < 0.05, format!("largest |Z_sim − Z_theory| = {} pu", fmt(dev)), || {
            format!("the simulated trajectory departs {} pu from eq. 13, beyond 0.05 pu{}", fmt(dev),
                if fid == Fidelity::Emt { " (the inner loops and LC filter the closed form leaves out)" } else { "" })
        }))
    });
    claim("A-3", "Case A: once the VI acts the simulated trajectory departs from theory, more for the adaptive VI than for the variable VI.", &|fid| {
        let (_, rv) = get("case-a-variable", fid)?;
        let (_, ra) = get("case-a-adaptive", fid)?;
        let (v, a) = (rv.summary["theory_deviation_pu"].as_f64()?, ra.summary["theory_deviation_pu"].as_f64()?);
        let numbers = format!("theory_deviation_pu: variable {}, adaptive {}", fmt(v), fmt(a));
        if fid == Fidelity::Phasor {
            return Some(Judgement::NotApplicable { numbers, reason: format!(
                "the phasor model solves the variable VI algebraically, so its VI-active trajectory is the theory's by construction (deviation {} pu): a lag needs the EMT model's loop dynamics", fmt(v)) });
        }
        Some(judge(v > 0.0 && a > v, numbers, || {
            if v <= 0.0 { "the variable VI does not depart from theory at all".to_string() }
            else { format!("the adaptive VI departs less ({} pu) than the variable VI ({} pu)", fmt(a), fmt(v)) }
        }))
    });
    claim(
        "A-4",
        "Case A: the adaptive VI swings widest: its R-X trajectory spans the longest path (measured as the path length inside the OUTER blinder after the phase jump, where the relay looks; peak-to-peak δ as a second measure).",
        &|fid| {
            let v = strat3("case-a", fid)?;
            let len: Vec<f64> = v.iter().map(|(d, r)| rx_path_in_outer_pu(d, r)).collect();
            let pp: Vec<f64> = v.iter().map(|(d, r)| swing_pp_deg(d, r)).collect();
            let numbers = format!(
                "R-X path inside OUTER: none {} pu, variable {} pu, adaptive {} pu; peak-to-peak δ: none {}°, variable {}°, adaptive {}°",
                fmt(len[0]), fmt(len[1]), fmt(len[2]), fmt(pp[0]), fmt(pp[1]), fmt(pp[2])
            );
            Some(judge(len[2] > len[0] && len[2] > len[1], numbers, || {
                let longer: Vec<String> = (0..2)
                    .filter(|&k| len[k] >= len[2])
                    .map(|k| format!("{} ({} pu)", STRATEGIES[k].label(), fmt(len[k])))
                    .collect();
                format!("the adaptive VI's path ({} pu) is not the longest: {} at least as long", fmt(len[2]), and_list(&longer))
            }))
        },
    );
    claim(
        "A-5",
        "Case A: Δω saturates at the ±0.01 pu limit in all three cases.",
        &|fid| {
            let v = strat3("case-a", fid)?;
            let m: Vec<f64> = v
                .iter()
                .map(|(_, r)| r.trace.dw.iter().fold(0.0_f64, |a, w| a.max(w.abs())))
                .collect();
            let below: Vec<String> = m
                .iter()
                .zip(STRATEGIES)
                .filter(|(x, _)| (**x - 0.01).abs() >= 1e-9)
                .map(|(x, s)| format!("{} peaks at {} pu", s.label(), fmt(*x)))
                .collect();
            Some(judge(
                m.iter().all(|x| (x - 0.01).abs() < 1e-9),
                format!(
                    "max |Δω|: {}",
                    m.iter().map(|x| fmt(*x)).collect::<Vec<_>>().join(", ")
                ),
                || format!("not at the limit: {}", and_list(&below)),
            ))
        },
    );
    claim("B-1", "Case B (fault on BC, cleared after 0.25 s, P0 = 0.7): all three strategies slip a pole (full-cycle trajectories).", &|fid| {
        let v = strat3("case-b", fid)?;
        let ok = v.iter().all(|(_, r)| r.analysis.pole_slips > 0);
        let held: Vec<String> = v.iter().zip(STRATEGIES).filter(|((_, r), _)| r.analysis.pole_slips == 0)
            .map(|((_, r), s)| format!("{} (max δ {}° < 180°)", s.label(), fmt(r.analysis.max_delta_deg))).collect();
        Some(judge(ok, v.iter().zip(STRATEGIES).map(|((_, r), s)| format!("{}: {} slip(s), max δ {}°", s.name(), r.analysis.pole_slips, fmt(r.analysis.max_delta_deg))).collect::<Vec<_>>().join("; "),
            || format!("no pole slip for {}", and_list(&held))))
    });
    claim("B-2", "Case B: the simulated trajectories match the theoretical ones (largest distance < 0.05 pu away from switching).", &|fid| {
        let v = strat3("case-b", fid)?;
        let devs: Vec<f64> = v.iter().map(|(d, r)| trajectory_deviation(&r.trace, &theory_of(&d.scenario), &d.scenario.events, false)).collect();
        let off: Vec<String> = devs.iter().zip(STRATEGIES).filter(|(x, _)| **x >= 0.05).map(|(x, s)| format!("{} ({} pu)", s.label(), fmt(*x))).collect();
        Some(judge(devs.iter().all(|x| *x < 0.05), format!("largest distance: none {}, variable {}, adaptive {} pu", fmt(devs[0]), fmt(devs[1]), fmt(devs[2])),
            || format!("beyond 0.05 pu from theory: {}{}", and_list(&off), if fid == Fidelity::Emt { " (the EMT model's loop dynamics)" } else { "" })))
    });
    claim("C-1", "Case C: a larger H (C-II, H = 9, vs C-I, H = 3) slows the swing (longer period). Judged as printed and with one strategy for all three.", &|fid| {
        let per = |c: &str| get(c, fid).and_then(|(d, r)| swing_period_s(d, r));
        let mut bad = vec![];
        let mut txt = vec![];
        for (a, b, label) in [("case-c1", "case-c2", "as printed"), ("case-c1@none", "case-c2@none", "none"), ("case-c1@variable", "case-c2@variable", "variable"), ("case-c1@adaptive", "case-c2@adaptive", "adaptive")] {
            let (p1, p2) = (per(a)?, per(b)?);
            if p2 <= p1 { bad.push(format!("{label} ({} s → {} s)", fmt(p1), fmt(p2))); }
            txt.push(format!("{label}: {} s → {} s", fmt(p1), fmt(p2)));
        }
        Some(judge(bad.is_empty(), txt.join("; "), || format!("the period does not lengthen: {}", and_list(&bad))))
    });
    claim("C-2", "Case C: a larger D_p (C-III, D_p = 0.15, vs C-I) decays more slowly (longer settling to within 0.5°).", &|fid| {
        let st = |c: &str| get(c, fid).and_then(|(d, r)| settling_s(d, r));
        let mut bad = vec![];
        let mut txt = vec![];
        for (a, b, label) in [("case-c1", "case-c3", "as printed"), ("case-c1@none", "case-c3@none", "none"), ("case-c1@variable", "case-c3@variable", "variable"), ("case-c1@adaptive", "case-c3@adaptive", "adaptive")] {
            let (s1, s3) = (st(a)?, st(b)?);
            if s3 <= s1 { bad.push(format!("{label} ({} s → {} s)", fmt(s1), fmt(s3))); }
            txt.push(format!("{label}: {} s → {} s", fmt(s1), fmt(s3)));
        }
        Some(judge(bad.is_empty(), txt.join("; "), || format!("settling does not lengthen: {}", and_list(&bad))))
    });
    claim("D-1", "Case D (Z_l = 0.2, settings scaled): after clearing, the trajectory stays outside the detection area, so PSB and OST cannot act.", &|fid| {
        let (d, r) = get("case-d", fid)?;
        let entered = entered_outer_after_clearing(d, r);
        let acted: Vec<String> = [(entered, "the trajectory entered OUT after clearing"), (r.relay.psb, "PSB asserted"), (r.relay.ost, "OST tripped")]
            .iter().filter(|(x, _)| *x).map(|(_, w)| w.to_string()).collect();
        Some(judge(!entered && !r.relay.psb && !r.relay.ost, format!("entered OUT after clearing: {entered}; PSB: {}; OST: {}; pole slips: {}", r.relay.psb, r.relay.ost, r.analysis.pole_slips),
            || and_list(&acted)))
    });
    claim("E-1", "Case E-I (+0.4 pu step of P0): unlimited and adaptive VI return to a stable equilibrium, the variable VI loses stability.", &|fid| {
        let v = strat3("case-e1", fid)?;
        let st: Vec<bool> = v.iter().map(|(_, r)| r.analysis.stable).collect();
        let eq = after_step_equilibria(&v);
        Some(judge(st == [true, false, true], format!("stable: none {}, variable {}, adaptive {}; {eq}", st[0], st[1], st[2]), || stability_mismatch(&st, &[true, false, true])))
    });
    claim("E-2", "Case E-II (+0.5 pu step): both VI strategies lose stability, only the unlimited GFM returns to a stable state.", &|fid| {
        let v = strat3("case-e2", fid)?;
        let st: Vec<bool> = v.iter().map(|(_, r)| r.analysis.stable).collect();
        let eq = after_step_equilibria(&v);
        Some(judge(st == [true, false, false], format!("stable: none {}, variable {}, adaptive {}; {eq}", st[0], st[1], st[2]), || stability_mismatch(&st, &[true, false, false])))
    });
    claim("E-3", "VI deteriorates stability, the variable VI most: largest stable permanent P0 step none > adaptive > variable.", &|fid| {
        let m = |s: LimiterKind| margins.iter().find(|m| m.strategy == s && m.fidelity == fid && m.kind == MarginKind::P0Step).and_then(|m| m.result.as_ref().ok()).and_then(|r| r.margin);
        let (n, v, a) = (m(LimiterKind::None)?, m(LimiterKind::Variable)?, m(LimiterKind::Adaptive)?);
        Some(judge(n > a && a > v, format!("largest stable ΔP0: none {} pu, adaptive {} pu, variable {} pu", fmt(n), fmt(a), fmt(v)),
            || format!("the order is not none > adaptive > variable: {} pu, {} pu, {} pu", fmt(n), fmt(a), fmt(v))))
    });
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn built_in_cases_are_the_repository_files() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/paper");
        let on_disk = case_files(Some(&dir)).unwrap();
        let built_in = case_files(None).unwrap();
        let stems = |v: &[CaseFile]| v.iter().map(|c| c.stem.clone()).collect::<Vec<_>>();
        assert_eq!(
            stems(&built_in),
            stems(&on_disk),
            "a case file was added or removed: update PAPER_CASES"
        );
        for (b, d) in built_in.iter().zip(&on_disk) {
            assert_eq!(b.text, d.text, "{}", b.stem);
            assert_eq!(b.file, format!("cases/paper/{}.toml", b.stem));
            let sc = b.load(&[]).unwrap();
            assert_eq!(sc.file, b.file);
        }
    }

    /// Case E's steps against the P-δ maxima: unlimited, `P_max = E(E cos φ + V)/|Z_Σ|`
    /// (eq. 28 at δ = π − φ; E = V = 1: 1.0270 pu); after E-I's step (P0 = 1.0 pu) the VIs
    /// have no equilibrium, after E-II's (1.1 pu) no strategy has one — which is why the
    /// paper's "returns to a stable equilibrium" of those cases is not reproduced.
    #[test]
    fn case_e_steps_leave_no_equilibrium_where_p0_exceeds_p_max() {
        let load = |stem: &str| -> Scenario {
            case_files(None)
                .unwrap()
                .into_iter()
                .find(|c| c.stem == stem)
                .unwrap()
                .load(&[])
                .unwrap()
        };
        let e1: Vec<Scenario> = ["none", "variable", "adaptive"]
            .iter()
            .map(|s| load(&format!("case-e1-{s}")))
            .collect();
        let e2: Vec<Scenario> = ["none", "variable", "adaptive"]
            .iter()
            .map(|s| load(&format!("case-e2-{s}")))
            .collect();
        let z = e1[0].system.network.z_sigma();
        let closed = (z.re / z.norm() + 1.0) / z.norm();
        let numeric = gfmswing_theory::p_max(&crate::run::theory_of(&e1[0])).0;
        assert!((numeric - closed).abs() < 1e-9, "{numeric} vs {closed}");
        assert!((closed - 1.0270).abs() < 1e-4, "{closed}");
        let text = equilibria_after_events(&e1.iter().collect::<Vec<_>>());
        assert!(
            text.starts_with("P0 after the step 1.000 pu; P_max no limitation 1.027"),
            "{text}"
        );
        assert!(
            text.ends_with("(no equilibrium after the step: variable VI and adaptive VI)"),
            "{text}"
        );
        let text = equilibria_after_events(&e2.iter().collect::<Vec<_>>());
        assert!(text.starts_with("P0 after the step 1.100 pu"), "{text}");
        assert!(
            text.ends_with(
                "(no equilibrium after the step: no limitation, variable VI and adaptive VI)"
            ),
            "{text}"
        );
    }
}
