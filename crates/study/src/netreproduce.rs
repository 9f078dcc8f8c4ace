//! `reproduce --networks` (issue 19 item 6): the paper's question asked of real grids. The
//! network sweeps `networks-*.toml` of a folder (the repository's `sweeps/`) are run — IBR
//! share × current limiter × fault location × … with relays at every line end opening
//! breakers — and three statements are judged on each, with the numbers they rest on:
//!
//! * **N-1** (the paper's finding, Sections V-A/B/D): with VI current limiting the relays
//!   mis-operate more often than with unlimited GFMs — the share of points at which any relay
//!   mis-operates, among points with at least one GFM, is larger under some VI limiter
//!   (variable, adaptive, hybrid) than under `none`.
//! * **N-2** (Section V-E, claim E-3): VI limiting deteriorates stability, the variable VI
//!   most — among points with GFMs, the share that loses synchronism is ordered
//!   variable ≥ adaptive ≥ none with variable > none.
//! * **N-3** (the grid's own question): relays mis-operate more at the sweep's highest IBR
//!   share than with no GFM at all.
//!
//! Points that failed (the error column) are counted and left out of every share. A
//! statement whose points are missing (no `none` limiter, no GFM-free points) is not judged.
//! Each study also re-runs its most telling point — the most mis-operating relays, then the
//! most relays that saw the swing; ties to the lowest index — in full, for the report's
//! one-line diagram and R-X figures.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::network::{run_network, NetworkRunResult, NetworkScenario};
use crate::sweep::{run_sweep, Sweep};
use crate::table::{Column, Table};
use crate::{Progress, StudyError};

/// The prefix of network-study sweep files.
pub const PREFIX: &str = "networks-";

/// One network study of the reproduction.
#[derive(Debug, Clone)]
pub struct NetworkStudy {
    /// The sweep's name (`networks-kundur`).
    pub name: String,
    pub file: PathBuf,
    pub description: Option<String>,
    pub points: usize,
    pub results: Result<Table, String>,
    /// The re-run of its most telling point.
    pub showcase: Option<Showcase>,
}

/// A study's most telling point, run in full.
#[derive(Debug, Clone)]
pub struct Showcase {
    pub point: usize,
    /// The point's axis values, `field = value`.
    pub values: Vec<String>,
    pub scenario: Box<NetworkScenario>,
    pub result: Result<Box<NetworkRunResult>, String>,
}

/// Whether a paper's conclusion carries over to a grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    CarriesOver,
    DoesNotCarryOver,
    /// The points it needs are missing or failed (the reason says which).
    NotJudged,
}

impl Outcome {
    /// In `reproduction.json`.
    pub fn name(self) -> &'static str {
        match self {
            Outcome::CarriesOver => "carries_over",
            Outcome::DoesNotCarryOver => "does_not_carry_over",
            Outcome::NotJudged => "not_judged",
        }
    }
    /// As a person reads it.
    pub fn label(self) -> &'static str {
        match self {
            Outcome::CarriesOver => "carries over",
            Outcome::DoesNotCarryOver => "does not carry over",
            Outcome::NotJudged => "not judged",
        }
    }
}

/// One statement judged on one study.
#[derive(Debug, Clone, PartialEq)]
pub struct NetClaim {
    pub id: &'static str,
    pub statement: &'static str,
    pub study: String,
    pub outcome: Outcome,
    pub numbers: String,
    pub reason: Option<String>,
}

/// The statements (module docs).
pub const STATEMENTS: [(&str, &str); 3] = [
    ("N-1", "With VI current limiting the relays mis-operate more often than with unlimited GFMs (share of points with any mis-operating relay, points with GFMs)."),
    ("N-2", "VI limiting deteriorates stability, the variable VI most: share of points losing synchronism variable ≥ adaptive ≥ none, variable > none (points with GFMs)."),
    ("N-3", "Relays mis-operate more at the highest IBR share of the sweep than with no GFM."),
];

/// The network-study sweep files in `dir`, by name.
pub fn sweep_files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|rd| {
            rd.filter_map(Result::ok)
                .map(|e| e.path())
                .filter(|p| {
                    p.extension().is_some_and(|x| x == "toml")
                        && p.file_name()
                            .and_then(|n| n.to_str())
                            .is_some_and(|n| n.starts_with(PREFIX))
                })
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

/// Run every network study of `dir` (refused before anything runs when there is none).
pub fn run_studies(dir: &Path, progress: &dyn Progress) -> Result<Vec<NetworkStudy>, StudyError> {
    let files = sweep_files(dir);
    if files.is_empty() {
        return Err(StudyError::NoNetworks {
            dir: dir.to_path_buf(),
        });
    }
    let mut out = Vec::new();
    for file in files {
        let sw = Sweep::load(&file)?;
        if !sw.is_network() {
            return Err(StudyError::Unsupported(format!(
                "{}: a {PREFIX}* sweep must have a network base scenario",
                file.display()
            )));
        }
        let results = run_sweep(&sw, None, progress).map_err(|e| e.to_string());
        let showcase = results.as_ref().ok().and_then(|t| showcase(&sw, t));
        out.push(NetworkStudy {
            name: sw.name.clone(),
            file,
            description: sw.description.clone(),
            points: sw.len(),
            results,
            showcase,
        });
    }
    Ok(out)
}

fn ints(t: &Table, name: &str) -> Vec<Option<i64>> {
    match t.column(name) {
        Some(Column::I64(v)) => v.clone(),
        _ => vec![None; t.rows()],
    }
}

fn texts(t: &Table, name: &str) -> Vec<String> {
    match t.column(name) {
        Some(Column::Text(v)) => v.clone(),
        _ => vec![String::new(); t.rows()],
    }
}

fn bools(t: &Table, name: &str) -> Vec<Option<bool>> {
    match t.column(name) {
        Some(Column::Bool(v)) => v.clone(),
        _ => vec![None; t.rows()],
    }
}

/// The column holding every GFM's limiter (an axis over `network.gfm.*.limiter.kind`, or
/// one over a single GFM's), if the sweep varies it.
fn limiter_column(t: &Table) -> Option<&str> {
    t.columns
        .iter()
        .map(|(n, _)| n.as_str())
        .find(|n| n.starts_with("network.gfm.") && n.ends_with(".limiter.kind"))
}

fn showcase(sw: &Sweep, t: &Table) -> Option<Showcase> {
    let mis = ints(t, "misoperations");
    let saw: Vec<i64> = ["psb_relays", "ost_relays", "zone_trip_relays"]
        .iter()
        .map(|c| ints(t, c))
        .fold(vec![0; t.rows()], |acc, c| {
            acc.iter().zip(c).map(|(a, b)| a + b.unwrap_or(0)).collect()
        });
    let point_col = ints(t, "point");
    let row = (0..t.rows())
        .filter(|&k| mis[k].is_some())
        .max_by(|&a, &b| (mis[a], saw[a]).cmp(&(mis[b], saw[b])).then(b.cmp(&a)))?;
    let point = point_col[row]? as usize;
    let scenario = sw.network_at(point).ok()?;
    let values = sw
        .axes
        .iter()
        .zip(sw.point(point))
        .map(|(a, v)| format!("{} = {}", a.field, v.describe()))
        .collect();
    let result = run_network(&scenario)
        .map(Box::new)
        .map_err(|e| e.to_string());
    Some(Showcase {
        point,
        values,
        scenario: Box::new(scenario),
        result,
    })
}

/// The tally of one (limiter, number of GFMs) cell of a study.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Tally {
    /// Points run without error.
    pub judged: usize,
    pub failed: usize,
    /// Points with at least one mis-operating relay, and the mis-operating relays in all.
    pub misop_points: usize,
    pub misop_relays: usize,
    /// Points that lost synchronism.
    pub unstable: usize,
}

impl Tally {
    fn add(&mut self, o: &Tally) {
        self.judged += o.judged;
        self.failed += o.failed;
        self.misop_points += o.misop_points;
        self.misop_relays += o.misop_relays;
        self.unstable += o.unstable;
    }
    fn misop_share(&self) -> Option<f64> {
        (self.judged > 0).then(|| self.misop_points as f64 / self.judged as f64)
    }
    fn unstable_share(&self) -> Option<f64> {
        (self.judged > 0).then(|| self.unstable as f64 / self.judged as f64)
    }
}

/// Per (limiter, GFMs) the tally of a study's results (limiter `""` when the sweep does not
/// vary it), in order.
pub fn tally(t: &Table) -> BTreeMap<(String, i64), Tally> {
    let lim = limiter_column(t).map(|c| texts(t, c));
    let gfms = ints(t, "gfms");
    let mis = ints(t, "misoperations");
    let stable = bools(t, "stable");
    let err = texts(t, "error");
    // A failed point has no gfms cell: its count is the axis value when the sweep varies it.
    let gfm_axis = ints(t, "network.gfm_count");
    let mut out: BTreeMap<(String, i64), Tally> = BTreeMap::new();
    for k in 0..t.rows() {
        let l = lim.as_ref().map_or(String::new(), |v| v[k].clone());
        let Some(g) = gfms[k].or(gfm_axis[k]) else {
            continue;
        };
        let c = out.entry((l, g)).or_default();
        if !err[k].is_empty() {
            c.failed += 1;
            continue;
        }
        c.judged += 1;
        let m = mis[k].unwrap_or(0) as usize;
        c.misop_relays += m;
        c.misop_points += usize::from(m > 0);
        c.unstable += usize::from(stable[k] == Some(false));
    }
    out
}

/// The tallies of `cells` summed per limiter over GFM counts satisfying `keep`.
fn by_limiter(
    cells: &BTreeMap<(String, i64), Tally>,
    keep: impl Fn(i64) -> bool,
) -> BTreeMap<String, Tally> {
    let mut out: BTreeMap<String, Tally> = BTreeMap::new();
    for ((l, g), c) in cells {
        if keep(*g) {
            out.entry(l.clone()).or_default().add(c);
        }
    }
    out
}

fn pct(x: Option<f64>) -> String {
    x.map_or("—".into(), |v| format!("{:.0} %", 100.0 * v))
}

fn describe(name: &str, c: &Tally, what: &dyn Fn(&Tally) -> (usize, Option<f64>)) -> String {
    let (n, share) = what(c);
    let failed = if c.failed > 0 {
        format!(", {} failed", c.failed)
    } else {
        String::new()
    };
    format!("{name} {n}/{} ({}){failed}", c.judged, pct(share))
}

const VI: [&str; 3] = ["variable", "adaptive", "hybrid"];

/// The statements judged on each study (module docs).
pub fn claims(studies: &[NetworkStudy]) -> Vec<NetClaim> {
    let mut out = Vec::new();
    for s in studies {
        let mk = |k: usize, outcome: Outcome, numbers: String, reason: Option<String>| NetClaim {
            id: STATEMENTS[k].0,
            statement: STATEMENTS[k].1,
            study: s.name.clone(),
            outcome,
            numbers,
            reason,
        };
        let Ok(t) = &s.results else {
            for k in 0..STATEMENTS.len() {
                out.push(mk(
                    k,
                    Outcome::NotJudged,
                    String::new(),
                    Some("the sweep failed".into()),
                ));
            }
            continue;
        };
        let cells = tally(t);
        let with_gfm = by_limiter(&cells, |g| g > 0);
        let misop = |c: &Tally| (c.misop_points, c.misop_share());
        let unstable = |c: &Tally| (c.unstable, c.unstable_share());
        let list = |what: &dyn Fn(&Tally) -> (usize, Option<f64>)| {
            with_gfm
                .iter()
                .map(|(l, c)| describe(l, c, what))
                .collect::<Vec<_>>()
                .join("; ")
        };
        // N-1
        let none = with_gfm.get("none").and_then(Tally::misop_share);
        let vi: Vec<(&str, f64)> = VI
            .iter()
            .filter_map(|l| Some((*l, with_gfm.get(*l)?.misop_share()?)))
            .collect();
        let numbers = format!("points with a mis-operating relay: {}", list(&misop));
        out.push(match (none, vi.iter().map(|x| x.1).reduce(f64::max)) {
            (Some(n), Some(v)) => {
                if v > n {
                    mk(0, Outcome::CarriesOver, numbers, None)
                } else if v == 0.0 && n == 0.0 {
                    mk(
                        0,
                        Outcome::DoesNotCarryOver,
                        numbers,
                        Some("no relay mis-operates at any point with GFMs, limited or not".into()),
                    )
                } else {
                    mk(
                        0,
                        Outcome::DoesNotCarryOver,
                        numbers,
                        Some(format!(
                            "no VI limiter mis-operates more often than none ({} ≤ {})",
                            pct(Some(v)),
                            pct(Some(n))
                        )),
                    )
                }
            }
            _ => mk(
                0,
                Outcome::NotJudged,
                numbers,
                Some("the sweep needs points with GFMs under none and under a VI limiter".into()),
            ),
        });
        // N-2
        let share = |l: &str| with_gfm.get(l).and_then(Tally::unstable_share);
        let numbers = format!("points losing synchronism: {}", list(&unstable));
        out.push(match (share("variable"), share("adaptive"), share("none")) {
            (Some(v), Some(a), Some(n)) => {
                if v >= a && a >= n && v > n {
                    mk(1, Outcome::CarriesOver, numbers, None)
                } else {
                    mk(
                        1,
                        Outcome::DoesNotCarryOver,
                        numbers,
                        Some(format!(
                            "variable {}, adaptive {}, none {}: not ordered variable ≥ adaptive ≥ none with variable > none",
                            pct(Some(v)),
                            pct(Some(a)),
                            pct(Some(n))
                        )),
                    )
                }
            }
            _ => mk(
                1,
                Outcome::NotJudged,
                numbers,
                Some("the sweep needs points with GFMs under variable, adaptive and none".into()),
            ),
        });
        // N-3
        // The highest GFM count with a judged point (a count whose points all failed says
        // nothing of the relays).
        let max_g = cells
            .iter()
            .filter(|(_, c)| c.judged > 0)
            .map(|(k, _)| k.1)
            .max()
            .unwrap_or(0);
        let all = |g: i64| {
            let mut c = Tally::default();
            for ((_, h), x) in &cells {
                if *h == g {
                    c.add(x);
                }
            }
            c
        };
        let (zero, top) = (all(0), all(max_g));
        let numbers = format!(
            "points with a mis-operating relay: {}; {}",
            describe("no GFM", &zero, &misop),
            describe(&format!("{max_g} GFMs"), &top, &misop)
        );
        out.push(match (zero.misop_share(), top.misop_share(), max_g > 0) {
            (Some(z), Some(h), true) => {
                if h > z {
                    mk(2, Outcome::CarriesOver, numbers, None)
                } else {
                    mk(
                        2,
                        Outcome::DoesNotCarryOver,
                        numbers,
                        Some(format!(
                            "{} at {max_g} GFMs ≤ {} with none",
                            pct(Some(h)),
                            pct(Some(z))
                        )),
                    )
                }
            }
            _ => mk(
                2,
                Outcome::NotJudged,
                numbers,
                Some("the sweep needs judged points with no GFM and with GFMs".into()),
            ),
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A results table of (limiter, gfms, misoperations, stable, error) rows.
    fn table(rows: &[(&str, i64, i64, bool, &str)]) -> Table {
        let mut t = Table::default();
        t.push(
            "point",
            Column::I64((0..rows.len() as i64).map(Some).collect()),
        );
        t.push(
            "network.gfm.*.limiter.kind",
            Column::Text(rows.iter().map(|r| r.0.to_string()).collect()),
        );
        t.push(
            "network.gfm_count",
            Column::I64(rows.iter().map(|r| Some(r.1)).collect()),
        );
        let ok = |r: &(&str, i64, i64, bool, &str)| r.4.is_empty();
        t.push(
            "gfms",
            Column::I64(rows.iter().map(|r| ok(r).then_some(r.1)).collect()),
        );
        t.push(
            "misoperations",
            Column::I64(rows.iter().map(|r| ok(r).then_some(r.2)).collect()),
        );
        t.push(
            "stable",
            Column::Bool(rows.iter().map(|r| ok(r).then_some(r.3)).collect()),
        );
        t.push(
            "error",
            Column::Text(rows.iter().map(|r| r.4.to_string()).collect()),
        );
        t
    }

    fn study(t: Table) -> NetworkStudy {
        NetworkStudy {
            name: "s".into(),
            file: PathBuf::from("s.toml"),
            description: None,
            points: t.rows(),
            results: Ok(t),
            showcase: None,
        }
    }

    fn outcomes(rows: &[(&str, i64, i64, bool, &str)]) -> Vec<Outcome> {
        claims(&[study(table(rows))])
            .into_iter()
            .map(|c| c.outcome)
            .collect()
    }

    /// N-1: a VI limiter's mis-operating share above none's carries the finding over; equal
    /// shares do not; GFM-free points and failed points do not count.
    #[test]
    fn n1_compares_mis_operating_shares_of_points_with_gfms() {
        let base = [
            ("none", 0, 3, true, ""),
            ("variable", 0, 3, true, ""),
            ("none", 2, 0, true, ""),
            ("none", 2, 1, true, ""),
            ("variable", 2, 2, true, ""),
            ("variable", 2, 1, true, ""),
            ("adaptive", 2, 0, true, ""),
            ("adaptive", 2, 0, true, "diverged"),
        ];
        assert_eq!(outcomes(&base)[0], Outcome::CarriesOver);
        let c = &claims(&[study(table(&base))])[0];
        assert!(c.numbers.contains("none 1/2 (50 %)"), "{}", c.numbers);
        assert!(c.numbers.contains("variable 2/2 (100 %)"), "{}", c.numbers);
        assert!(
            c.numbers.contains("adaptive 0/1 (0 %), 1 failed"),
            "{}",
            c.numbers
        );
        let mut same = base;
        same[5].2 = 0;
        assert_eq!(outcomes(&same)[0], Outcome::DoesNotCarryOver);
        // No unlimited GFM points: not judged.
        let no_none: Vec<_> = base.iter().copied().filter(|r| r.0 != "none").collect();
        assert_eq!(outcomes(&no_none)[0], Outcome::NotJudged);
    }

    /// N-2: losses of synchronism ordered variable ≥ adaptive ≥ none, variable > none.
    #[test]
    fn n2_orders_losses_of_synchronism_by_limiter() {
        let rows = |v: bool, a: bool, n: bool| {
            vec![
                ("variable", 1, 0, v, ""),
                ("adaptive", 1, 0, a, ""),
                ("none", 1, 0, n, ""),
            ]
        };
        // stable = false is a loss.
        assert_eq!(outcomes(&rows(false, true, true))[1], Outcome::CarriesOver);
        assert_eq!(outcomes(&rows(false, false, true))[1], Outcome::CarriesOver);
        assert_eq!(
            outcomes(&rows(true, false, true))[1],
            Outcome::DoesNotCarryOver
        );
        assert_eq!(
            outcomes(&rows(false, false, false))[1],
            Outcome::DoesNotCarryOver
        );
        assert_eq!(
            outcomes(&rows(true, true, true))[1],
            Outcome::DoesNotCarryOver
        );
    }

    /// N-3: the highest GFM count's mis-operating share against the GFM-free points'.
    #[test]
    fn n3_compares_the_highest_ibr_share_with_none() {
        let rows = [
            ("none", 0, 0, true, ""),
            ("none", 0, 1, true, ""),
            ("none", 4, 1, true, ""),
            ("none", 4, 2, true, ""),
        ];
        assert_eq!(outcomes(&rows)[2], Outcome::CarriesOver);
        let c = &claims(&[study(table(&rows))])[2];
        assert!(
            c.numbers.contains("no GFM 1/2 (50 %)") && c.numbers.contains("4 GFMs 2/2 (100 %)"),
            "{}",
            c.numbers
        );
        let mut r = rows;
        r[3].2 = 0;
        assert_eq!(outcomes(&r)[2], Outcome::DoesNotCarryOver);
        let only_zero = [("none", 0, 0, true, "")];
        assert_eq!(outcomes(&only_zero)[2], Outcome::NotJudged);
        // A count whose points all failed is passed over for the next one down.
        let mut f = rows.to_vec();
        f.push(("none", 6, 0, true, "diverged"));
        let c = &claims(&[study(table(&f))])[2];
        assert_eq!(c.outcome, Outcome::CarriesOver);
        assert!(c.numbers.contains("4 GFMs 2/2"), "{}", c.numbers);
    }
}
