//! Each command: compute, write, draw, in that order.

use std::path::{Path, PathBuf};

use gfmswing_relay::SchemeKind;
use gfmswing_report::{html, replay_fig, run_figures, theory as theory_report};
use gfmswing_sim::SimError;
use gfmswing_store::comtrade_io::{self, ReplayOptions, ReplayResult};
use gfmswing_store::folder::OutputFolder;
use gfmswing_store::{reproduction, run_files};
use gfmswing_study::reproduce::{self, Reproduction};
use gfmswing_study::run::{run, RunResult};
use gfmswing_study::scenario::Scenario;
use gfmswing_study::theory::TheoryInputs;
use gfmswing_study::{Fidelity, Progress, StudyError};
use rayon::prelude::*;

use crate::Error;

/// `gfmswing run`: simulate, then write the tables, waveforms and event logs, the figures
/// (if `outputs.plots`), and `summary.json` last. The scenario was validated before this is
/// called, so bad input never leaves a partial folder.
///
/// A run the engine stopped as numerically unstable (`SimError::Unstable`) leaves its partial
/// trace (`trace.parquet`/`trace.csv` up to the detection) and `incomplete.json` (the error,
/// the time of detection, `"complete": false`), and no `summary.json`; the error is returned.
pub fn run_and_write(sc: &Scenario, out: &Path) -> Result<RunResult, Error> {
    match run(sc) {
        Ok(r) => {
            write_run(sc, &r, out)?;
            Ok(r)
        }
        Err(e @ StudyError::Sim(SimError::Unstable { .. })) => {
            if let StudyError::Sim(SimError::Unstable { t_s, partial, .. }) = &e {
                write_partial(sc, partial, *t_s, &e.to_string(), out)?;
            }
            Err(e.into())
        }
        Err(e) => Err(e.into()),
    }
}

/// Lock a run's folder and remove every output an earlier run may have left there.
fn claim_run_folder(out: &Path) -> Result<OutputFolder, Error> {
    let folder = OutputFolder::claim(out)?;
    let mut known = run_files::run_files();
    known.extend(run_figures::figure_files());
    known.push(INCOMPLETE.to_string());
    folder.clear(&known)?;
    Ok(folder)
}

/// The file that marks a run stopped before its end.
pub const INCOMPLETE: &str = "incomplete.json";

/// Write what a run stopped by the engine's instability check leaves (see
/// [`run_and_write`]): the partial trace and [`INCOMPLETE`], no summary.
pub fn write_partial(
    sc: &Scenario,
    partial: &gfmswing_sim::Trace,
    t_s: f64,
    error: &str,
    out: &Path,
) -> Result<(), Error> {
    let _folder = claim_run_folder(out)?;
    let o = &sc.outputs;
    run_files::write_table(
        out,
        "trace",
        &run_files::trace_table(partial),
        o.csv,
        o.parquet,
    )?;
    gfmswing_store::write_json(
        &out.join(INCOMPLETE),
        &serde_json::json!({
            "complete": false,
            "error": error,
            "detected_at_s": t_s,
            "rows": partial.len(),
            "scenario_file": sc.file,
        }),
    )?;
    Ok(())
}

/// Write one finished run into `out`: the folder is locked against other gfmswing processes
/// while it is written, and what an earlier run left there is removed first (its
/// `summary.json` first), so the folder holds this run's files only and has a summary only
/// when it is complete.
pub fn write_run(sc: &Scenario, r: &RunResult, out: &Path) -> Result<(), Error> {
    let _folder = claim_run_folder(out)?;
    run_files::write_run_data(sc, r, out)?;
    if sc.outputs.plots {
        run_figures::write_run_figures(sc, r, out)?;
    }
    run_files::write_summary(r, out)?;
    Ok(())
}

/// What `gfmswing reproduce` writes besides the page.
#[derive(Debug, Clone, Copy)]
pub struct ReproduceOutputs {
    /// Each case's δ(t), phase-portrait and R-X figures as files (the page inlines them
    /// either way).
    pub case_plots: bool,
    /// Each run's trace also as CSV (Parquet is always written).
    pub csv: bool,
    /// Keep the trace rows at multiples of this interval, both rows of every event
    /// instant and the first and last rows (`gfmswing_sim::Trace::decimated_rows`); `None`:
    /// every row. The summaries, figures and claims are computed from the full traces.
    pub trace_interval_s: Option<f64>,
}

/// `reproduce`'s default trace interval: a quarter cycle at 50 Hz, far finer than a swing
/// (≈ 1 Hz) and the figures' resolution; the folder stays under 30 MB.
pub const REPRODUCE_TRACE_INTERVAL_S: f64 = 0.005;

/// `gfmswing reproduce`: run everything, write every run's folder
/// (`out/<case>/<fidelity>/`, without waveforms: `gfmswing run` writes those),
/// `reproduction.json` and `index.html`.
pub fn reproduce_and_write(
    opts: &reproduce::Options,
    outputs: ReproduceOutputs,
    out: &Path,
    progress: &dyn Progress,
) -> Result<Reproduction, Error> {
    let rep = reproduce::reproduce(opts, progress)?;
    let folder = OutputFolder::claim(out)?;
    folder.clear(&["index.html", "reproduction.json"])?;
    rep.runs
        .par_iter()
        .filter_map(|d| d.result.as_ref().ok().map(|r| (d, r)))
        .try_for_each(|(d, r)| {
            let mut sc = d.scenario.clone();
            sc.outputs.plots = outputs.case_plots;
            sc.outputs.waveforms = false;
            sc.outputs.csv = outputs.csv;
            match outputs.trace_interval_s {
                None => write_run(&sc, r, &reproduction::run_dir(out, d)),
                Some(dt) => {
                    let mut kept = r.clone();
                    kept.trace = r.trace.select(&r.trace.decimated_rows(dt));
                    write_run(&sc, &kept, &reproduction::run_dir(out, d))
                }
            }
        })?;
    write_paper_overlays(&rep, &opts.fidelities, &out.join(OVERLAYS))?;
    reproduction::write_reproduction_json(&rep, out)?;
    html::write_report(&rep, &opts.fidelities, out)?;
    Ok(rep)
}

/// The folder of `reproduce`'s overlay figures.
pub const OVERLAYS: &str = "overlays";

/// `overlays/<case>-<fidelity>-{rx,delta,phase}.{svg,png}`: the paper's comparisons
/// (`gfmswing_report::overlay::PAPER_OVERLAYS`). What an earlier reproduction left there is
/// replaced (the folder is ours: `reproduce` holds the output folder's lock).
fn write_paper_overlays(rep: &Reproduction, fids: &[Fidelity], dir: &Path) -> Result<(), Error> {
    use gfmswing_report::overlay::{paper_overlay, write_overlay, PAPER_OVERLAYS};
    if dir.exists() {
        std::fs::remove_dir_all(dir).map_err(|e| gfmswing_store::StoreError::Io {
            path: dir.to_path_buf(),
            source: e,
        })?;
    }
    std::fs::create_dir_all(dir).map_err(|e| gfmswing_store::StoreError::Io {
        path: dir.to_path_buf(),
        source: e,
    })?;
    let jobs: Vec<(&str, &str, &[&str; 3], Fidelity)> = PAPER_OVERLAYS
        .iter()
        .flat_map(|(stem, title, cases)| fids.iter().map(move |f| (*stem, *title, cases, *f)))
        .collect();
    jobs.par_iter().try_for_each(|(stem, title, cases, f)| {
        match paper_overlay(rep, &cases[..], *f) {
            Some((relay, runs)) => Ok(write_overlay(
                dir,
                &format!("{stem}-{}", f.name()),
                &format!("{title}, {}", f.label()),
                &relay,
                &runs,
            )?),
            None => Ok::<(), Error>(()),
        }
    })
}

/// `gfmswing compare`: read the runs (bad or missing files are reported before the output
/// folder is touched), then write the overlay figures `rx`, `delta`, `phase`.
pub fn compare_and_write(runs: &[PathBuf], title: Option<&str>, out: &Path) -> Result<(), Error> {
    use gfmswing_report::overlay::{distinct_colors, from_saved, overlay_figures};
    let saved = runs
        .iter()
        .map(|d| gfmswing_store::saved_run::read_run(d).map_err(Error::from))
        .collect::<Result<Vec<_>, _>>()?;
    let mut overlay: Vec<_> = saved.iter().map(from_saved).collect();
    distinct_colors(&mut overlay);
    let title = title.map(str::to_string).unwrap_or_else(|| {
        saved
            .iter()
            .map(|s| s.scenario.name.clone())
            .collect::<Vec<_>>()
            .join(" vs ")
    });
    let folder = OutputFolder::claim(out)?;
    let files: Vec<String> = ["rx", "delta", "phase"]
        .iter()
        .flat_map(|s| [format!("{s}.svg"), format!("{s}.png")])
        .collect();
    folder.clear(&files)?;
    for (stem, fig) in overlay_figures(&title, &saved[0].scenario.relay, &overlay) {
        gfmswing_report::plot::write_figure(out, stem, &fig)?;
    }
    Ok(())
}

/// `gfmswing theory`: the closed-form tables and figures.
pub fn theory_and_write(
    inp: &TheoryInputs,
    out: &Path,
) -> Result<theory_report::TheoryOutput, Error> {
    let _folder = OutputFolder::claim(out)?;
    Ok(theory_report::write(inp, out)?)
}

/// `gfmswing replay`: read and replay the record (bad input is reported before the folder
/// is touched), then write the event logs, the R-X figure and `summary.json` last.
pub fn replay_and_write(
    record: &Path,
    relay: Option<&Path>,
    channels: Option<&Path>,
    out: &Path,
    schemes: &[SchemeKind],
) -> Result<ReplayResult, Error> {
    replay_and_write_with(
        record,
        relay,
        channels,
        out,
        schemes,
        &ReplayOptions::default(),
    )
}

/// [`replay_and_write`] with `--strict`, `--encoding`, `--base-kv` and
/// `--channels-template` (the template is written even when the mapping is refused).
pub fn replay_and_write_with(
    record: &Path,
    relay: Option<&Path>,
    channels: Option<&Path>,
    out: &Path,
    schemes: &[SchemeKind],
    opts: &ReplayOptions,
) -> Result<ReplayResult, Error> {
    let r = comtrade_io::replay_inputs_with(record, relay, channels, schemes, opts)?;
    let folder = OutputFolder::claim(out)?;
    let mut known = comtrade_io::replay_files();
    known.extend(["rx.svg".to_string(), "rx.png".to_string()]);
    folder.clear(&known)?;
    comtrade_io::write_replay_data(&r, out)?;
    gfmswing_report::plot::write_figure(out, "rx", &replay_fig::replay_rx_figure(record, &r))?;
    comtrade_io::write_replay_summary(&r, out)?;
    Ok(r)
}

/// Both fidelities, or the one named.
pub fn fidelities(one: Option<Fidelity>) -> Vec<Fidelity> {
    match one {
        Some(f) => vec![f],
        None => Fidelity::ALL.to_vec(),
    }
}

/// `gfmswing run` on a network scenario: run it, then write the folder as a SMIB run's is
/// written (locked, stale outputs removed first): `machines.*`, `buses.*`, with relays
/// `events.csv`, `relays.json`, `relays.*`, `relay_measurements.parquet`, the figures
/// (`delta_coi`, `bus_voltages`), and `summary.json` last.
pub fn run_network_and_write(
    sc: &gfmswing_study::network::NetworkScenario,
    out: &Path,
    progress: &dyn gfmswing_study::Progress,
) -> Result<gfmswing_study::network::NetworkRunResult, Error> {
    use gfmswing_report::network as fig;
    use gfmswing_store::network as files;
    let r = gfmswing_study::network::run_network_progress(sc, true, progress)?;
    let folder = OutputFolder::claim(out)?;
    let mut known = files::network_run_files();
    known.extend(fig::network_figure_files());
    known.extend(run_files::run_files());
    known.extend(run_figures::figure_files());
    known.extend(gfmswing_store::netrelay_files::relay_files());
    known.extend(
        gfmswing_report::netrelay::RELAY_FIGURES
            .iter()
            .flat_map(|f| [format!("{f}.svg"), format!("{f}.png")]),
    );
    known.push(INCOMPLETE.to_string());
    folder.clear(&known)?;
    files::write_network_data(out, &r.run)?;
    if !r.relays.is_empty() {
        gfmswing_store::netrelay_files::write_relay_files(out, &r.relays)?;
    }
    let marks = gfmswing_netsim::event::marks(&sc.events);
    fig::write_network_figures(out, &sc.name, &r.run, &marks)?;
    if !r.relays.is_empty() {
        gfmswing_report::netrelay::write_relay_figures(
            out,
            &sc.name,
            &sc.network,
            &r.relays,
            &r.electrical_centre,
            sc.coords.as_ref(),
        )?;
    }
    files::write_network_summary(out, &r.summary)?;
    Ok(r)
}
