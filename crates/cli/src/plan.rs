//! `gfmswing sweep SWEEP --plan N`: what running a sweep as N shards would take, and the
//! Slurm array script to do it, without running the sweep.
//!
//! The script is docs/slurm/sweep-array.sbatch (the one docs/sweeps.md quotes and .ci/slurm
//! runs on a real Slurm) with its defaults filled in: the array size, CPUs per task, time
//! limit, sweep file and output folder. The run time is an estimate: a few sample points,
//! chosen deterministically, are run on one thread and timed, and their mean cost is
//! extrapolated to each shard's point count and thread count.

use std::path::Path;
use std::time::Duration;

use gfmswing_study::sweep::{time_samples, Shard, Sweep};
use gfmswing_study::StudyError;

/// The docs' job-array script, verbatim.
pub const ARRAY_SCRIPT: &str = include_str!("../../../docs/slurm/sweep-array.sbatch");

/// Points timed for the estimate, at most.
pub const MAX_SAMPLES: usize = 8;
/// Sampling stops once this much time went into it (after at least one point).
pub const SAMPLE_BUDGET: Duration = Duration::from_secs(10);
/// CPUs per task when `--threads` is not given (the docs' script's).
pub const DEFAULT_CPUS: usize = 4;

/// Seconds as a short human duration.
pub fn human(s: f64) -> String {
    if s < 0.001 {
        format!("{:.0} µs", s * 1e6)
    } else if s < 1.0 {
        format!("{:.1} ms", s * 1e3)
    } else if s < 60.0 {
        format!("{s:.1} s")
    } else if s < 3600.0 {
        format!("{} min {:02} s", (s / 60.0) as u64, (s % 60.0) as u64)
    } else {
        format!(
            "{} h {:02} min",
            (s / 3600.0) as u64,
            ((s % 3600.0) / 60.0) as u64
        )
    }
}

/// `n thing` or `n things`.
fn plural(n: usize, thing: &str) -> String {
    format!("{n} {thing}{}", if n == 1 { "" } else { "s" })
}

/// A Slurm time limit (`[D-]HH:MM:SS`) for a task estimated to take `estimate_s`: three
/// times the estimate rounded up to whole minutes, at least 10 minutes.
pub fn time_limit(estimate_s: f64) -> String {
    let min = ((3.0 * estimate_s / 60.0).ceil() as u64).max(10);
    let (d, h, m) = (min / 1440, (min % 1440) / 60, min % 60);
    if d > 0 {
        format!("{d}-{h:02}:{m:02}:00")
    } else {
        format!("{h:02}:{m:02}:00")
    }
}

/// `text` with the one line that starts with `prefix` replaced by `line`.
fn replace_line(text: &str, prefix: &str, line: &str) -> String {
    let hits = text.lines().filter(|l| l.starts_with(prefix)).count();
    assert_eq!(
        hits, 1,
        "docs/slurm/sweep-array.sbatch: expected one line starting with `{prefix}`"
    );
    let mut out = String::with_capacity(text.len() + line.len());
    for l in text.lines() {
        out.push_str(if l.starts_with(prefix) { line } else { l });
        out.push('\n');
    }
    out
}

/// What goes into the script: the values that replace the docs' defaults.
pub struct ScriptValues<'a> {
    pub shards: usize,
    pub cpus: usize,
    pub time_limit: &'a str,
    pub sweep: &'a str,
    pub out: &'a str,
    /// Comment lines put after the header (each starting with `# `).
    pub comment: &'a [String],
}

/// The docs' array script with its defaults replaced.
pub fn array_script(v: &ScriptValues) -> String {
    let q = |s: &str| {
        if s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "/._-+:,=@".contains(c))
        {
            s.to_string()
        } else {
            format!("'{}'", s.replace('\'', r"'\''"))
        }
    };
    let mut s = ARRAY_SCRIPT.to_string();
    s = replace_line(
        &s,
        "#SBATCH --array=",
        &format!("#SBATCH --array=1-{}", v.shards),
    );
    s = replace_line(
        &s,
        "#SBATCH --cpus-per-task=",
        &format!("#SBATCH --cpus-per-task={}", v.cpus),
    );
    s = replace_line(
        &s,
        "#SBATCH --time=",
        &format!("#SBATCH --time={}", v.time_limit),
    );
    s = replace_line(&s, "SWEEP=", &format!("SWEEP=${{1:-{}}}", q(v.sweep)));
    s = replace_line(&s, "OUT=", &format!("OUT=${{2:-{}}}", q(v.out)));
    // The comment goes before the first #SBATCH line (sbatch reads those up to the first
    // command, so comments there are harmless).
    let at = s.find("\n#SBATCH").map_or(s.len(), |i| i + 1);
    let mut c = String::new();
    for l in v.comment {
        c.push_str(l);
        c.push('\n');
    }
    s.insert_str(at, &c);
    s
}

/// `gfmswing sweep FILE --plan N [--threads T] [--out DIR]`: the summary on standard error,
/// the script on standard output (so `> sweep.sbatch` keeps only the script).
pub fn print_plan(
    file: &Path,
    shards: usize,
    out: Option<&Path>,
    threads: Option<usize>,
) -> Result<(), StudyError> {
    let sw = Sweep::load(file)?;
    let cpus = threads.filter(|&t| t > 0).unwrap_or(DEFAULT_CPUS);
    let len = sw.len();
    let sizes: Vec<usize> = (1..=shards)
        .map(|k| Shard { k, n: shards }.count(len))
        .collect();
    let (most, least) = (
        sizes.iter().copied().max().unwrap_or(0),
        sizes.iter().copied().min().unwrap_or(0),
    );
    let chunks = most.div_ceil(sw.chunk_size);

    // Time the samples on this thread, one after the other.
    let samples = time_samples(&sw, MAX_SAMPLES, SAMPLE_BUDGET);
    let timed: Vec<usize> = samples.iter().map(|s| s.0).collect();
    let times: Vec<f64> = samples.iter().map(|s| s.1).collect();
    let failed = samples.iter().filter(|s| s.2).count();
    let mean = if times.is_empty() {
        0.0
    } else {
        times.iter().sum::<f64>() / times.len() as f64
    };
    let (lo, hi) = times
        .iter()
        .fold((f64::INFINITY, 0f64), |(a, b), &x| (a.min(x), b.max(x)));
    let shard_s = most as f64 * mean / cpus as f64;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let out_dir = out.map_or_else(|| format!("out/{}", sw.name), |p| p.display().to_string());
    let limit = time_limit(shard_s);

    let mut summary = vec![
        format!(
            "sweep {}: {len} points ({} axes, {}), chunk size {}",
            sw.name,
            sw.axes.len(),
            sw.combine,
            sw.chunk_size
        ),
        if most == least {
            format!(
                "{shards} shards of {most} points ({} each)",
                plural(chunks, "chunk")
            )
        } else {
            format!(
                "{shards} shards of {least}-{most} points (at most {} each)",
                plural(chunks, "chunk")
            )
        },
    ];
    if shards > len {
        summary.push(format!(
            "note: {shards} shards for {len} points: shards {}..{shards} are empty",
            len + 1
        ));
    }
    if times.is_empty() {
        summary.push("no point to time: the sweep is empty".into());
    } else {
        let list: Vec<String> = timed.iter().map(usize::to_string).collect();
        summary.push(format!(
            "timed {} on 1 thread of this machine ({}): mean {} per point (from {} to {}){}; points {}",
            plural(times.len(), "sample point"),
            plural(cores, "core"),
            human(mean),
            human(lo),
            human(hi),
            if failed > 0 {
                format!(", {failed} of them failed quickly (error rows)")
            } else {
                String::new()
            },
            list.join(", ")
        ));
    }
    summary.push(format!(
        "estimate (extrapolated from the samples{}): {} per shard at --threads {cpus}; the whole sweep on one thread: {}",
        if cpus > 1 {
            format!(", assuming {cpus} threads run {cpus} times as fast as one")
        } else {
            String::new()
        },
        human(shard_s),
        human(len as f64 * mean),
    ));
    summary.push(format!(
        "script: docs/slurm/sweep-array.sbatch for {shards} tasks of {}, time limit {limit} (3 x the estimate, at least 10 min)",
        plural(cpus, "CPU")
    ));
    summary.push(format!(
        "save the script (standard output) as sweep.sbatch and submit it from this folder: mkdir -p logs && jid=$(sbatch --parsable sweep.sbatch) && sbatch --dependency=afterok:$jid docs/slurm/merge.sbatch {out_dir}"
    ));
    let comment = vec![
        format!(
            "# Plan (gfmswing sweep {} --plan {shards}): {len} points, {shards} shards of at most {most};",
            file.display()
        ),
        format!(
            "# estimated {} per task at {cpus} threads (an estimate from {} timed sample points).",
            human(shard_s),
            times.len()
        ),
    ];
    let script = array_script(&ScriptValues {
        shards,
        cpus,
        time_limit: &limit,
        sweep: &file.display().to_string(),
        out: &out_dir,
        comment: &comment,
    });
    for l in &summary {
        eprintln!("{l}");
    }
    print!("{script}");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_limits_and_durations() {
        assert_eq!(time_limit(1.0), "00:10:00");
        assert_eq!(time_limit(600.0), "00:30:00");
        assert_eq!(time_limit(2.0 * 86400.0), "6-00:00:00");
        assert_eq!(human(0.25), "250.0 ms");
        assert_eq!(human(2.5e-5), "25 µs");
        assert_eq!(human(2.25), "2.2 s");
        assert_eq!(human(200.0), "3 min 20 s");
        assert_eq!(human(7500.0), "2 h 05 min");
    }

    #[test]
    fn the_script_is_the_docs_script_with_its_defaults_replaced() {
        let s = array_script(&ScriptValues {
            shards: 16,
            cpus: 2,
            time_limit: "01:00:00",
            sweep: "sweeps/x y.toml",
            out: "out/x",
            comment: &["# hello".into()],
        });
        assert!(s.starts_with("#!/bin/bash\n"));
        for l in [
            "#SBATCH --array=1-16",
            "#SBATCH --cpus-per-task=2",
            "#SBATCH --time=01:00:00",
            "SWEEP=${1:-'sweeps/x y.toml'}",
            "OUT=${2:-out/x}",
            "# hello",
        ] {
            assert!(s.lines().any(|x| x == l), "{l}\n{s}");
        }
        assert!(s.find("# hello").unwrap() < s.find("#SBATCH").unwrap());
        // Everything else is the docs' script, line for line.
        let changed = [
            "#SBATCH --array=",
            "#SBATCH --cpus-per-task=",
            "#SBATCH --time=",
        ];
        let keep = |l: &&str| {
            !changed.iter().any(|p| l.starts_with(p))
                && !l.starts_with("SWEEP=")
                && !l.starts_with("OUT=")
                && *l != "# hello"
        };
        let a: Vec<&str> = s.lines().filter(keep).collect();
        let b: Vec<&str> = ARRAY_SCRIPT.lines().filter(keep).collect();
        assert_eq!(a, b);
    }
}
