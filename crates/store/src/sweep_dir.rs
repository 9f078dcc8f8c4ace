//! A sweep folder (docs/sweeps.md): `sweep.json` (the manifest, written first),
//! `chunks/NNNNNN.parquet` (each written atomically once all its points are done; a resumed
//! run keeps them) and, when every chunk is there, `results.parquet` and `results.csv`; and
//! the merge of the folders of a sharded sweep into one.

use std::path::{Path, PathBuf};

use gfmswing_study::sweep::{thread_pool, PointResult, Shard, Sweep, FORMAT};
use gfmswing_study::table::{Column, Table};
use gfmswing_study::Progress;
use rayon::prelude::*;
use serde_json::{json, Value as Json};

use crate::folder::OutputFolder;
use crate::{atomic_write, ensure_dir, write_json, StoreError, TableIo};

/// A sweep folder that cannot be used as asked (exit code 2).
#[derive(Debug, thiserror::Error)]
pub enum SweepDirError {
    #[error("{}: not a sweep output folder ({}: {source})", dir.display(), dir.join("sweep.json").display())]
    NotASweep {
        dir: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{} already holds sweep results ({}); pass --resume to complete them, or choose another --out", dir.display(), dir.join("sweep.json").display())]
    Occupied { dir: PathBuf },
    #[error("{}: cannot resume: it holds a different sweep or shard ({key} {there} there, {now} now); use a new --out", dir.display())]
    OtherSweep {
        dir: PathBuf,
        key: &'static str,
        there: String,
        now: String,
    },
    #[error("{} has a chunks/ folder but no sweep.json: not written by `gfmswing sweep`; choose another --out", dir.display())]
    StrayChunks { dir: PathBuf },
    #[error("{}: chunk missing or damaged after the run (another process writing here?)", path.display())]
    ChunkDamaged { path: PathBuf },
    #[error("{}: {source}", path.display())]
    Columns {
        path: PathBuf,
        #[source]
        source: gfmswing_study::table::TableError,
    },
    #[error("merge: no input folders")]
    NoInputs,
    /// An input of `merge` that exists but cannot be read as what it should be (a damaged
    /// results.parquet or sweep.json): bad input, exit 2.
    #[error("{}: cannot be read as a sweep's {what} ({why}); re-run that shard with --resume", path.display())]
    Damaged {
        path: PathBuf,
        what: &'static str,
        why: String,
    },
    #[error("merge: --out {} is one of the inputs; choose a new folder", dir.display())]
    OutIsInput { dir: PathBuf },
    #[error("{}: sweep.json has format {found} (expected {FORMAT})", dir.display())]
    Format { dir: PathBuf, found: String },
    #[error("merge: {} and {} hold different sweeps (fingerprints {fa} and {fb})", a.display(), b.display())]
    DifferentSweeps {
        a: PathBuf,
        b: PathBuf,
        fa: String,
        fb: String,
    },
    #[error("merge: {} is shard {k}/{nk}, the others are of {n} shards", dir.display())]
    ShardCount {
        dir: PathBuf,
        k: usize,
        nk: usize,
        n: usize,
    },
    #[error("merge: {} and {} are both shard {k}/{n}", a.display(), b.display())]
    DuplicateShard {
        a: PathBuf,
        b: PathBuf,
        k: usize,
        n: usize,
    },
    #[error("merge: shard{} {} missing", if missing.len() > 1 { "s" } else { "" }, missing.join(", "))]
    MissingShards { missing: Vec<String> },
    #[error("{}: shard {k}/{n} is incomplete (no results.parquet); rerun it with --resume", dir.display())]
    Incomplete { dir: PathBuf, k: String, n: usize },
    #[error("{}: these results were not written by the sweep its sweep.json describes (fingerprint differs or missing); rerun that shard", path.display())]
    ForeignResults { path: PathBuf },
    #[error("merge: the results have no `point` column")]
    NoPointColumn,
    #[error("merge: the shards hold {rows} rows, not exactly the points 0..{total} once each")]
    Rows { rows: usize, total: usize },
}

/// How to run a sweep into a folder.
#[derive(Debug, Clone)]
pub struct SweepOptions {
    pub shard: Shard,
    /// Keep the chunks an earlier (interrupted) run of the same sweep left.
    pub resume: bool,
    pub threads: Option<usize>,
}

impl Default for SweepOptions {
    fn default() -> Self {
        SweepOptions {
            shard: Shard::WHOLE,
            resume: false,
            threads: None,
        }
    }
}

/// What [`run_to_dir`] or [`merge`] did.
#[derive(Debug, Clone)]
pub struct SweepOutcome {
    /// The results (this shard's rows).
    pub table: Table,
    /// Points run now.
    pub computed: usize,
    /// Points taken from chunks of an earlier run.
    pub reused: usize,
    /// Rows with an error.
    pub failed: usize,
}

/// Read a results or chunk file.
pub fn read_table(path: &Path) -> Result<Table, StoreError> {
    let bytes = gfmswing_params::read_limited(path, gfmswing_params::DATA_LIMIT)
        .map_err(|e| StoreError::io(path, e))?;
    Table::from_parquet(bytes).map_err(|e| StoreError::parquet(path, e))
}

fn read_manifest(dir: &Path) -> Result<Json, StoreError> {
    let p = dir.join("sweep.json");
    let text =
        gfmswing_params::read_text_limited(&p).map_err(|source| SweepDirError::NotASweep {
            dir: dir.to_path_buf(),
            source,
        })?;
    serde_json::from_str(&text).map_err(|e| {
        SweepDirError::Damaged {
            path: p,
            what: "manifest (sweep.json)",
            why: e.to_string(),
        }
        .into()
    })
}

/// A results file given to `merge`: any failure to read it is the input's fault (exit 2).
fn input_table(path: &Path) -> Result<(Option<String>, Table), StoreError> {
    let damaged = |e: StoreError| -> StoreError {
        SweepDirError::Damaged {
            path: path.to_path_buf(),
            what: "results (results.parquet)",
            why: match e {
                StoreError::Io { source, .. } | StoreError::Input { source, .. } => {
                    source.to_string()
                }
                StoreError::Parquet { source, .. } => source.to_string(),
                other => other.to_string(),
            },
        }
        .into()
    };
    let fp = fingerprint_of(path).map_err(damaged)?;
    Ok((fp, read_table(path).map_err(damaged)?))
}

/// The Parquet metadata key that ties chunks and results to their sweep.
pub const FINGERPRINT_TAG: &str = "gfmswing.sweep.fingerprint";

/// The sweep fingerprint a chunk or results file carries, if any.
pub fn fingerprint_of(path: &Path) -> Result<Option<String>, StoreError> {
    let bytes = gfmswing_params::read_limited(path, gfmswing_params::DATA_LIMIT)
        .map_err(|e| StoreError::io(path, e))?;
    let tags = crate::table::parquet_tags(&bytes).map_err(|e| StoreError::parquet(path, e))?;
    Ok(tags
        .into_iter()
        .find(|(k, _)| k == FINGERPRINT_TAG)
        .map(|(_, v)| v))
}

/// The fingerprint text of a manifest.
fn fingerprint(manifest: &Json) -> String {
    manifest["fingerprint"]
        .as_str()
        .map_or_else(|| manifest["fingerprint"].to_string(), str::to_string)
}

fn write_results(dir: &Path, t: &Table, fp: &str) -> Result<(), StoreError> {
    let p = dir.join("results.parquet");
    let bytes = t
        .to_parquet_tagged(&[(FINGERPRINT_TAG, fp)])
        .map_err(|e| StoreError::parquet(&p, e))?;
    atomic_write(&p, &bytes)?;
    atomic_write(&dir.join("results.csv"), t.to_csv().as_bytes())
}

fn failed_rows(t: &Table) -> usize {
    match t.column("error") {
        Some(Column::Text(v)) => v.iter().filter(|e| !e.is_empty()).count(),
        _ => 0,
    }
}

/// The chunks of a shard: its point indices cut into runs of `chunk_size`.
fn chunks(sweep: &Sweep, shard: Shard) -> Vec<Vec<usize>> {
    let all: Vec<usize> = shard.indices(sweep.len()).collect();
    all.chunks(sweep.chunk_size)
        .map(<[usize]>::to_vec)
        .collect()
}

fn chunk_path(dir: &Path, j: usize) -> PathBuf {
    dir.join("chunks").join(format!("{j:06}.parquet"))
}

/// A chunk left by an earlier run, if it is whole, was written by this sweep (its
/// fingerprint) and holds exactly the expected points.
fn valid_chunk(path: &Path, names: &[String], points: &[usize], fp: &str) -> Option<Table> {
    if fingerprint_of(path).ok()?.as_deref() != Some(fp) {
        return None;
    }
    let t = read_table(path).ok()?;
    let have: Vec<&String> = t.columns.iter().map(|(n, _)| n).collect();
    if have.len() != names.len() || have.iter().zip(names).any(|(a, b)| *a != b) {
        return None;
    }
    match t.column("point") {
        Some(Column::I64(p))
            if p.len() == points.len()
                && p.iter().zip(points).all(|(a, b)| *a == Some(*b as i64)) =>
        {
            Some(t)
        }
        _ => None,
    }
}

/// Run a sweep (or one shard of it) into `out`: manifest, chunks, then `results.parquet`
/// and `results.csv`. With `resume`, chunks of an earlier run of the same sweep and shard
/// are kept and only the missing ones run; without it, a folder that already holds a sweep
/// is refused. Everything is checked before anything is written.
pub fn run_to_dir(
    sweep: &Sweep,
    out: &Path,
    opts: &SweepOptions,
    progress: &dyn Progress,
) -> Result<SweepOutcome, StoreError> {
    // One writer per folder: the lock is held until the results are written, so two sweeps
    // started into one folder cannot both pass the checks below.
    let _folder = OutputFolder::claim(out)?;
    let manifest = sweep.manifest(opts.shard);
    let fp = fingerprint(&manifest);
    let manifest_path = out.join("sweep.json");
    let chunk_dir = out.join("chunks");
    if manifest_path.exists() {
        if !opts.resume {
            return Err(SweepDirError::Occupied {
                dir: out.to_path_buf(),
            }
            .into());
        }
        let old = read_manifest(out)?;
        for key in ["fingerprint", "shard", "chunk_size", "points"] {
            if old[key] != manifest[key] {
                return Err(SweepDirError::OtherSweep {
                    dir: out.to_path_buf(),
                    key,
                    there: old[key].to_string(),
                    now: manifest[key].to_string(),
                }
                .into());
            }
        }
    } else if chunk_dir.exists() {
        return Err(SweepDirError::StrayChunks {
            dir: out.to_path_buf(),
        }
        .into());
    }
    let pool = thread_pool(opts.threads)?;
    ensure_dir(&chunk_dir)?;
    if !manifest_path.exists() {
        write_json(&manifest_path, &manifest)?;
    }
    // Temporary files of a killed run (atomic writes that never got renamed).
    if let Ok(entries) = std::fs::read_dir(&chunk_dir) {
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if name.starts_with('.') && name.contains(".tmp-") {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
    let names = sweep.columns();
    let plan = chunks(sweep, opts.shard);
    let pending: Vec<usize> = (0..plan.len())
        .filter(|&j| valid_chunk(&chunk_path(out, j), &names, &plan[j], &fp).is_none())
        .collect();
    let total: usize = plan.iter().map(Vec::len).sum();
    let computed: usize = pending.iter().map(|&j| plan[j].len()).sum();
    progress.start(&sweep.name, total as u64, (total - computed) as u64);
    pool.install(|| {
        pending
            .par_iter()
            .try_for_each(|&j| -> Result<(), StoreError> {
                let rows: Vec<PointResult> = plan[j]
                    .par_iter()
                    .map(|&i| {
                        let r = sweep.evaluate(i);
                        progress.advance(1);
                        r
                    })
                    .collect();
                let p = chunk_path(out, j);
                let bytes = sweep
                    .table(&rows)
                    .to_parquet_tagged(&[(FINGERPRINT_TAG, fp.as_str())])
                    .map_err(|e| StoreError::parquet(&p, e))?;
                atomic_write(&p, &bytes)
            })
    })?;
    progress.finish();
    let mut table = sweep.table(&[]);
    for (j, points) in plan.iter().enumerate() {
        let p = chunk_path(out, j);
        let t = valid_chunk(&p, &names, points, &fp)
            .ok_or_else(|| SweepDirError::ChunkDamaged { path: p.clone() })?;
        table
            .append(&t)
            .map_err(|source| SweepDirError::Columns { path: p, source })?;
    }
    write_results(out, &table, &fp)?;
    Ok(SweepOutcome {
        failed: failed_rows(&table),
        computed,
        reused: total - computed,
        table,
    })
}

/// Join the outputs of the N shards of one sweep into `out`: the same `results.parquet`,
/// `results.csv` and `sweep.json` a single unsharded run writes.
pub fn merge(dirs: &[PathBuf], out: &Path, force: bool) -> Result<SweepOutcome, StoreError> {
    if dirs.is_empty() {
        return Err(SweepDirError::NoInputs.into());
    }
    let canon = |p: &Path| std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
    let mut manifests = Vec::new();
    for d in dirs {
        if canon(d) == canon(out) {
            return Err(SweepDirError::OutIsInput {
                dir: out.to_path_buf(),
            }
            .into());
        }
        let m = read_manifest(d)?;
        if m["format"] != FORMAT {
            return Err(SweepDirError::Format {
                dir: d.clone(),
                found: m["format"].to_string(),
            }
            .into());
        }
        manifests.push(m);
    }
    let first = &manifests[0];
    let n = first["shard"]["n"].as_u64().unwrap_or(0) as usize;
    let mut seen = vec![None::<&Path>; n + 1];
    for (d, m) in dirs.iter().zip(&manifests) {
        if m["fingerprint"] != first["fingerprint"] {
            return Err(SweepDirError::DifferentSweeps {
                a: dirs[0].clone(),
                b: d.clone(),
                fa: first["fingerprint"].to_string(),
                fb: m["fingerprint"].to_string(),
            }
            .into());
        }
        let (k, nk) = (
            m["shard"]["k"].as_u64().unwrap_or(0) as usize,
            m["shard"]["n"].as_u64().unwrap_or(0) as usize,
        );
        if nk != n || k == 0 || k > n {
            return Err(SweepDirError::ShardCount {
                dir: d.clone(),
                k,
                nk,
                n,
            }
            .into());
        }
        if let Some(other) = seen[k] {
            return Err(SweepDirError::DuplicateShard {
                a: other.to_path_buf(),
                b: d.clone(),
                k,
                n,
            }
            .into());
        }
        seen[k] = Some(d);
    }
    let missing: Vec<String> = (1..=n)
        .filter(|k| seen[*k].is_none())
        .map(|k| format!("{k}/{n}"))
        .collect();
    if !missing.is_empty() {
        return Err(SweepDirError::MissingShards { missing }.into());
    }
    let mut table: Option<Table> = None;
    for (d, m) in dirs.iter().zip(&manifests) {
        let p = d.join("results.parquet");
        if !p.exists() || !d.join("results.csv").exists() {
            return Err(SweepDirError::Incomplete {
                dir: d.clone(),
                k: m["shard"]["k"].to_string(),
                n,
            }
            .into());
        }
        let (fp, t) = input_table(&p)?;
        if fp.as_deref() != Some(fingerprint(m).as_str()) {
            return Err(SweepDirError::ForeignResults { path: p }.into());
        }
        match table.as_mut() {
            None => table = Some(t),
            Some(all) => all
                .append(&t)
                .map_err(|source| SweepDirError::Columns { path: p, source })?,
        }
    }
    let table = table.expect("at least one input");
    let points: Vec<i64> = match table.column("point") {
        Some(Column::I64(p)) => p.iter().map(|x| x.unwrap_or(-1)).collect(),
        _ => return Err(SweepDirError::NoPointColumn.into()),
    };
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by_key(|&r| points[r]);
    let total = first["points"].as_u64().unwrap_or(0) as usize;
    if order.len() != total
        || order
            .iter()
            .enumerate()
            .any(|(i, &r)| points[r] != i as i64)
    {
        return Err(SweepDirError::Rows {
            rows: order.len(),
            total,
        }
        .into());
    }
    let table = table.take_rows(&order);
    let mut manifest = first.clone();
    manifest["shard"] = json!({ "k": 1, "n": 1 });
    manifest["shard_points"] = json!(total);
    // `--out` must be new or empty (or `force`): a merge never mixes with what a folder held.
    if out.exists() && !force {
        let occupied = std::fs::read_dir(out)
            .map_err(|e| StoreError::io(out, e))?
            .filter_map(|e| e.ok())
            .any(|e| e.file_name() != crate::folder::LOCK_FILE);
        if occupied {
            return Err(StoreError::NotEmpty {
                dir: out.to_path_buf(),
            });
        }
    }
    let folder = OutputFolder::claim(out)?;
    folder.clear(&["sweep.json", "results.parquet", "results.csv"])?;
    if force {
        let chunks = out.join("chunks");
        if chunks.is_dir() {
            std::fs::remove_dir_all(&chunks).map_err(|e| StoreError::io(&chunks, e))?;
        }
    }
    write_results(out, &table, &fingerprint(first))?;
    write_json(&out.join("sweep.json"), &manifest)?;
    Ok(SweepOutcome {
        failed: failed_rows(&table),
        computed: 0,
        reused: total,
        table,
    })
}
