//! `gfmswing sweep --plan N`, and the scheduler files that docs/sweeps.md quotes: the
//! Slurm scripts .ci/slurm runs and the Kubernetes manifest .ci/kubernetes validates.

mod common;

use common::*;
use std::path::{Path, PathBuf};

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(p)
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn plan_prints_points_estimate_and_the_docs_script_without_running() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("never");
    let sweep = repo("sweeps/ci-slurm.toml");
    let o = bin()
        .arg("sweep")
        .arg(&sweep)
        .args(["--plan", "4", "--threads", "2", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let script = ok(&o);
    let said = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(!out.exists(), "--plan runs nothing and writes nothing");

    // The summary (standard error).
    assert!(
        said.contains("sweep ci-slurm: 48 points (3 axes, cartesian), chunk size 2"),
        "{said}"
    );
    assert!(
        said.contains("4 shards of 12 points (6 chunks each)"),
        "{said}"
    );
    // 8 samples unless they take over 10 s; always the same points, in the same order.
    assert!(
        said.contains("timed ") && said.contains(" on 1 thread"),
        "{said}"
    );
    assert!(said.contains("; points 24"), "{said}");
    if said.contains("timed 8 sample points") {
        assert!(
            said.contains("points 24, 5, 35, 16, 46, 28, 9, 39"),
            "{said}"
        );
        assert!(said.contains("1 of them failed quickly"), "{said}");
    }
    assert!(
        said.contains("estimate (extrapolated from the samples, assuming 2 threads run 2 times as fast as one): "),
        "{said}"
    );
    assert!(said.contains(" per shard at --threads 2"), "{said}");

    // The script (standard output): the docs' script with its defaults filled in.
    assert!(script.starts_with("#!/bin/bash\n"), "{script}");
    for l in [
        "#SBATCH --array=1-4",
        "#SBATCH --cpus-per-task=2",
        "#SBATCH --time=00:10:00",
        &format!("SWEEP=${{1:-{}}}", sweep.display()),
        &format!("OUT=${{2:-{}}}", out.display()),
    ] {
        assert!(script.lines().any(|x| x == l), "{l}\n{script}");
    }
    let docs = read(&repo("docs/slurm/sweep-array.sbatch"));
    let kept: Vec<&str> = docs
        .lines()
        .filter(|l| {
            ![
                "#SBATCH --array=",
                "#SBATCH --cpus-per-task=",
                "#SBATCH --time=",
            ]
            .iter()
            .any(|p| l.starts_with(p))
                && !l.starts_with("SWEEP=")
                && !l.starts_with("OUT=")
        })
        .collect();
    let mut at = 0;
    let lines: Vec<&str> = script.lines().collect();
    for l in &kept {
        at += lines[at..]
            .iter()
            .position(|x| x == l)
            .unwrap_or_else(|| panic!("docs line `{l}` missing (in order) from\n{script}"));
    }
    assert!(
        script.contains("# Plan (gfmswing sweep ") && script.contains("# estimated "),
        "{script}"
    );

    // Without --out: out/<name>; 0 shards and --plan with --resume are usage errors.
    let o = bin()
        .arg("sweep")
        .arg(&sweep)
        .args(["--plan", "64"])
        .output()
        .unwrap();
    let script = ok(&o);
    assert!(
        script.lines().any(|l| l == "OUT=${2:-out/ci-slurm}"),
        "{script}"
    );
    assert!(script.lines().any(|l| l == "#SBATCH --cpus-per-task=4"));
    assert!(String::from_utf8_lossy(&o.stderr).contains("shards 49..64 are empty"));
    for bad in [&["--plan", "0"][..], &["--plan", "2", "--resume"]] {
        let o = bin().arg("sweep").arg(&sweep).args(bad).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{bad:?}");
    }
    let msg = fails_with_2(bin().arg("sweep").arg(&sweep).output().unwrap());
    assert!(msg.contains("--out"), "{msg}");
}

/// The code block that follows `<!-- verbatim: PATH -->` in `md`.
fn quoted(md: &str, path: &str) -> String {
    let marker = format!("<!-- verbatim: {path} -->");
    let at = md
        .find(&marker)
        .unwrap_or_else(|| panic!("docs/sweeps.md has no {marker}"));
    let rest = &md[at + marker.len()..];
    let open = rest.find("```").expect("a code block after the marker");
    let body = &rest[open..];
    let start = body.find('\n').unwrap() + 1;
    let end = body[start..].find("\n```").expect("closing fence") + start + 1;
    body[start..end].to_string()
}

#[test]
fn docs_quote_the_scheduler_files_verbatim() {
    let md = read(&repo("docs/sweeps.md"));
    for f in [
        "docs/slurm/sweep-array.sbatch",
        "docs/slurm/merge.sbatch",
        "docs/kubernetes/sweep-job.yaml",
    ] {
        assert!(
            quoted(&md, f) == read(&repo(f)),
            "docs/sweeps.md quotes {f} differently from the file: copy the file into the block"
        );
    }
    // .ci/slurm submits these very files, and .ci/run calls it.
    let ci = read(&repo(".ci/slurm"));
    assert!(ci.contains("\"$REPO/docs/slurm/sweep-array.sbatch\""));
    assert!(ci.contains("\"$REPO/docs/slurm/merge.sbatch\""));
    assert!(read(&repo(".ci/run")).contains(".ci/slurm"));
}
