//! The `gfmswing` binary: parse, call the library, print. No physics or file formats here.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{CommandFactory, Parser, Subcommand, ValueEnum};

/// Print a line to stdout, ignoring a closed pipe (`gfmswing run … | head -1`): what a
/// command reports on stdout is a courtesy, its results are the files it writes, and a
/// reader that has seen enough must not turn the run into a panic (exit 101) before those
/// are written.
macro_rules! say {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout().lock(), $($t)*);
    }};
}
use gfmswing::commands;
use gfmswing::progress::{Mode, Reporter};
use gfmswing::Error;
use gfmswing_relay::{SchemeKind, ZoneId};
use gfmswing_report::heatmap as map;
use gfmswing_store::comtrade_io::{BaseKv, ReplayOptions};
use gfmswing_store::sweep_dir;
use gfmswing_study::margin::{self as study_margin, Criterion};
use gfmswing_study::scenario::{parse_sets, Scenario};
use gfmswing_study::sweep as study_sweep;
use gfmswing_study::theory::TheoryInputs;
use gfmswing_study::Fidelity;

/// `--fidelity` of `run`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum FidelityArg {
    /// Quasi-static phasor model.
    Phasor,
    /// Averaged EMT model.
    Emt,
}

impl From<FidelityArg> for Fidelity {
    fn from(f: FidelityArg) -> Fidelity {
        match f {
            FidelityArg::Phasor => Fidelity::Phasor,
            FidelityArg::Emt => Fidelity::Emt,
        }
    }
}

/// `--fidelity` of `reproduce`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum FidelitiesArg {
    Phasor,
    Emt,
    /// Both models.
    Both,
}

/// `--scheme` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
#[value(rename_all = "snake_case")]
enum SchemeArg {
    /// The paper's three-step blinders with ΔT_PSB timing.
    ThreeStep,
    /// Two-blinder concentric timing with a pole-slip counter.
    Concentric,
    /// Continuous impedance-trajectory supervision.
    Continuous,
    /// Swing-centre-voltage rate.
    Scv,
    /// Every scheme.
    All,
}

impl SchemeArg {
    fn kinds(self) -> Vec<SchemeKind> {
        match self {
            SchemeArg::ThreeStep => vec![SchemeKind::ThreeStep],
            SchemeArg::Concentric => vec![SchemeKind::Concentric],
            SchemeArg::Continuous => vec![SchemeKind::Continuous],
            SchemeArg::Scv => vec![SchemeKind::Scv],
            SchemeArg::All => SchemeKind::ALL.to_vec(),
        }
    }
}

/// `--encoding` of `replay`: the text encoding of the record's names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum EncodingArg {
    /// UTF-8 if valid, else detected among latin-1, cp1251 and GBK.
    Auto,
    #[value(name = "utf-8", alias = "utf8")]
    Utf8,
    /// ISO 8859-1 / windows-1252.
    #[value(name = "latin-1", alias = "latin1")]
    Latin1,
    /// windows-1251 (Cyrillic).
    Cp1251,
    /// GBK (Chinese).
    Gbk,
}

impl EncodingArg {
    fn encoding(self) -> gfmswing_store::comtrade_io::TextEncoding {
        use gfmswing_store::comtrade_io::TextEncoding as T;
        match self {
            EncodingArg::Auto => T::Auto,
            EncodingArg::Utf8 => T::Utf8,
            EncodingArg::Latin1 => T::Latin1,
            EncodingArg::Cp1251 => T::Cp1251,
            EncodingArg::Gbk => T::Gbk,
        }
    }
}

fn parse_base_kv(s: &str) -> Result<BaseKv, String> {
    BaseKv::parse(s)
}

/// `--criterion` of `margin`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
#[value(rename_all = "snake_case")]
enum CriterionArg {
    /// No pole slip and settled by the end of the run.
    Stable,
    /// Synchronism kept, however slowly it settles.
    NoPoleSlip,
}

impl From<CriterionArg> for Criterion {
    fn from(c: CriterionArg) -> Criterion {
        match c {
            CriterionArg::Stable => Criterion::Stable,
            CriterionArg::NoPoleSlip => Criterion::NoPoleSlip,
        }
    }
}

mod plan;

#[derive(Parser)]
#[command(
    name = "gfmswing",
    version = gfmswing_study::version(),
    about = "What a distance relay sees when a grid-forming inverter swings under a virtual-impedance current limiter"
)]
struct Cli {
    /// Print no progress (bars, per-10 % lines, the sweep announcement); results and
    /// errors are still printed.
    #[arg(long, short, global = true)]
    quiet: bool,
    #[command(subcommand)]
    command: Command,
}

/// `completions` shells.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum ShellArg {
    Bash,
    Zsh,
    Fish,
    Elvish,
    Powershell,
}

#[derive(Subcommand)]
enum Command {
    /// Re-run the paper's Section V and write an HTML report judging each of its claims.
    ///
    /// Every case in cases/paper in both fidelities, the stability margins, one folder per run,
    /// reproduction.json and a self-contained index.html.
    Reproduce {
        /// Output folder (index.html and one folder per case).
        #[arg(long, default_value = "out/report")]
        out: PathBuf,
        /// Which models to run.
        #[arg(long, value_enum, default_value = "both")]
        fidelity: FidelitiesArg,
        /// Folder of case files (default: the paper's cases, built into the program; the
        /// same files as cases/paper in the repository).
        #[arg(long, value_name = "DIR")]
        cases: Option<PathBuf>,
        /// Skip the stability-margin bisections.
        #[arg(long)]
        no_margins: bool,
        /// Also write each case's δ(t), phase-portrait and R-X figures as SVG/PNG files (the
        /// report inlines them either way).
        #[arg(long)]
        case_plots: bool,
        /// Also write each run's trace as CSV (trace.parquet is always written).
        #[arg(long)]
        csv: bool,
        /// Keep every row of each run's trace (default: the rows at multiples of 5 ms, both
        /// rows of every event instant and the last row; `gfmswing run` always keeps all).
        #[arg(long)]
        full_traces: bool,
        /// Also run the report's verdict maps (the sweeps in this folder's case-a-h-dp-* and
        /// case-d-zl-zg-* files, one per current limiter; every point judged by every
        /// power-swing scheme; about 4 500 runs).
        #[arg(long, num_args = 0..=1, default_missing_value = "sweeps")]
        maps: Option<PathBuf>,
        /// Also run the network studies (the networks-*.toml sweeps in this folder: Kundur's
        /// two-area system and IEEE 39 with relays at every line end, IBR share × limiter ×
        /// fault location) and judge whether the paper's conclusions carry over to them.
        #[arg(long, num_args = 0..=1, default_missing_value = "sweeps")]
        networks: Option<PathBuf>,
    },
    /// Closed-form trajectories, critical angles and P-δ curves (paper §III) with figures.
    Theory {
        /// Scenario file (TOML, as for `run`): its system, limiter and relay settings (its
        /// events are not used).
        #[arg(conflicts_with = "system")]
        scenario: Option<PathBuf>,
        /// Output folder.
        #[arg(long, default_value = "out/theory")]
        out: PathBuf,
        /// System settings (TOML; tables system, limiter, controls, source; or a whole
        /// scenario file). Default: Table I.
        #[arg(long)]
        system: Option<PathBuf>,
        /// Relay settings (TOML). Default: Table I (or the scenario's).
        #[arg(long)]
        relay: Option<PathBuf>,
        /// Override any field first: `--set controls.p0_pu=0.6 --set limiter.i_max_pu=1.2`.
        #[arg(long = "set", value_name = "PATH=VALUE")]
        sets: Vec<String>,
    },
    /// Overlay finished runs (folders written by `run` or `reproduce`): one R-X figure with
    /// every run over the first run's zones and blinders and each run's closed-form
    /// trajectory, one δ(t) and one phase portrait (rx, delta, phase as SVG and PNG).
    Compare {
        /// Run folders (each with summary.json, trace.parquet and events.csv).
        #[arg(required = true)]
        runs: Vec<PathBuf>,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// Figure title (default: the runs' names joined with " vs ").
        #[arg(long)]
        title: Option<String>,
    },
    /// Simulate one scenario and run the relay at bus B: trace, events, summary, figures.
    Run {
        /// Scenario file (TOML); see docs/scenario-reference.md.
        scenario: PathBuf,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// Override any scenario field: `--set controls.h_s=3 --set events.0.t_s=5`.
        #[arg(long = "set", value_name = "PATH=VALUE")]
        sets: Vec<String>,
        /// Simulation fidelity (overrides the scenario's `fidelity`).
        #[arg(long, value_enum)]
        fidelity: Option<FidelityArg>,
        /// Also write a COMTRADE record, comtrade.cfg + comtrade.dat (sets outputs.comtrade;
        /// format, rate and bases from the scenario's outputs.comtrade_* and comtrade.*).
        #[arg(long)]
        comtrade: bool,
        /// Power-swing schemes to judge, the first being the relay's own (repeatable or
        /// comma-separated: three_step, concentric, continuous, scv, or all). With several,
        /// each scheme's log goes to events_<scheme>.csv and summary.json lists them all.
        #[arg(
            long = "scheme",
            value_name = "NAME",
            value_delimiter = ',',
            value_enum
        )]
        schemes: Vec<SchemeArg>,
    },
    /// Replay a COMTRADE record through the relay's sampled front end and logic.
    ///
    /// Revisions 1991/1999/2013; ASCII, BINARY, BINARY32, FLOAT32; .cfg + .dat or .cff
    /// (docs/comtrade.md).
    Replay {
        /// The record's .cfg (its .dat beside it) or .cff.
        record: PathBuf,
        /// Relay settings (TOML). Default: Table I at the record's line frequency.
        #[arg(long)]
        relay: Option<PathBuf>,
        /// Channel map and per-unit bases (TOML). Default: channels by name, 400 kV, 100 MVA.
        #[arg(long)]
        channels: Option<PathBuf>,
        /// Output folder: events.csv, summary.json, rx.svg, rx.png.
        #[arg(long)]
        out: PathBuf,
        /// Refuse every deviation from the standard that is otherwise read with a warning
        /// (docs/comtrade.md, "Lenient reading").
        #[arg(long)]
        strict: bool,
        /// Text encoding of the record's names.
        #[arg(long, value_enum, default_value = "auto")]
        encoding: EncodingArg,
        /// Per-unit voltage base, kV line to line (overrides the map's base_kv), or `auto`:
        /// from the pre-fault RMS voltage, rounded to a standard nominal voltage.
        #[arg(long, value_name = "auto|KV", value_parser = parse_base_kv)]
        base_kv: Option<BaseKv>,
        /// Write a channel map to edit to FILE (the channels found, the candidates where
        /// the mapping is ambiguous or incomplete, every channel of the record).
        #[arg(long, value_name = "FILE")]
        channels_template: Option<PathBuf>,
        /// Power-swing schemes to judge, the first being the relay's own (repeatable or
        /// comma-separated: three_step, concentric, continuous, scv, or all). With several,
        /// each scheme's log goes to events_<scheme>.csv and summary.json lists them all.
        #[arg(
            long = "scheme",
            value_name = "NAME",
            value_delimiter = ',',
            value_enum
        )]
        schemes: Vec<SchemeArg>,
    },
    /// Run a parameter sweep, one row per point in results.parquet and results.csv.
    ///
    /// Every point in parallel; shards and resume (docs/sweeps.md).
    Sweep {
        /// Sweep file (TOML); see docs/sweep-reference.md.
        sweep: PathBuf,
        /// Output folder.
        #[arg(long, required_unless_present = "plan")]
        out: Option<PathBuf>,
        /// Run nothing: print the point count, an estimated run time per shard (a few sample
        /// points timed) and a Slurm array script for N shards (docs/slurm/sweep-array.sbatch).
        #[arg(long, value_name = "N", conflicts_with_all = ["shard", "resume", "schemes", "sets", "fidelity"],
              value_parser = clap::value_parser!(u32).range(1..))]
        plan: Option<u32>,
        /// Start a sweep of more than a million points without asking (it is announced with
        /// its point count and an estimated time first; above that size it needs this, or a
        /// confirmation on a terminal).
        #[arg(long)]
        yes: bool,
        /// Override any field of the base scenario at every point (a swept field keeps its
        /// axis values): `--set solver.t_end_s=10`.
        #[arg(long = "set", value_name = "PATH=VALUE")]
        sets: Vec<String>,
        /// Simulation fidelity of every point (overrides the base scenario's `fidelity`).
        #[arg(long, value_enum)]
        fidelity: Option<FidelityArg>,
        /// Run only the K-th of N deterministic slices (a Slurm array task, a Kubernetes
        /// indexed-job pod); join the N outputs with `gfmswing merge`.
        #[arg(long, value_name = "K/N")]
        shard: Option<String>,
        /// Complete an interrupted run in OUT, keeping the chunks it finished.
        #[arg(long)]
        resume: bool,
        /// Worker threads (default or 0: RAYON_NUM_THREADS, else one per core).
        #[arg(long)]
        threads: Option<usize>,
        /// Extra power-swing schemes judged at every point (repeatable or comma-separated;
        /// `all` for every scheme): adds the columns verdict.<scheme>, psb.<scheme>,
        /// ost.<scheme>, zone_trip.<scheme> (map them with `gfmswing map --color
        /// verdict.<scheme>`).
        #[arg(
            long = "scheme",
            value_name = "NAME",
            value_delimiter = ',',
            value_enum
        )]
        schemes: Vec<SchemeArg>,
    },
    /// Join the N `sweep --shard K/N` folders into the results of an unsharded run.
    Merge {
        /// Shard output folders.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output folder (new or empty).
        #[arg(long)]
        out: PathBuf,
        /// Replace what the output folder holds.
        #[arg(long)]
        force: bool,
    },
    /// Heat map of sweep results over two fields (FILE.svg and FILE.png).
    Map {
        /// results.parquet (or the sweep output folder holding it).
        results: PathBuf,
        /// Column on the horizontal axis (a swept field, e.g. controls.h_s).
        #[arg(long)]
        x: String,
        /// Column on the vertical axis.
        #[arg(long)]
        y: String,
        /// verdict, margin (the only margin.* column), max_delta_deg or any other column.
        #[arg(long, default_value = "verdict")]
        color: String,
        /// Output file, .svg or .png (both are written).
        #[arg(long)]
        out: PathBuf,
        /// Keep only rows where a column has a value (repeatable): `--where limiter.kind=none`.
        #[arg(long = "where", value_name = "COLUMN=VALUE")]
        filters: Vec<String>,
        /// Title (default: the sweep's name and what is drawn).
        #[arg(long)]
        title: Option<String>,
    },
    /// Stability margin of one field by bisection: the largest value that stays stable.
    ///
    /// Or the smallest, if only the upper end is stable; stability is assumed monotone in
    /// the field.
    Margin {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// The real-valued field to vary, e.g. `events.0.dp_pu`.
        #[arg(long)]
        param: String,
        /// Lower end (default: the field's lower bound, if closed and finite).
        #[arg(long, allow_negative_numbers = true)]
        lo: Option<f64>,
        /// Upper end (default: the field's upper bound, if closed and finite).
        #[arg(long, allow_negative_numbers = true)]
        hi: Option<f64>,
        /// Width of the final bracket (default: (hi − lo)/1000).
        #[arg(long)]
        tol: Option<f64>,
        /// What counts as stable: `stable` (no pole slip and settled by the end of the run)
        /// or `no_pole_slip`.
        #[arg(long, value_enum, default_value = "stable")]
        criterion: CriterionArg,
        /// Override any scenario field first.
        #[arg(long = "set", value_name = "PATH=VALUE")]
        sets: Vec<String>,
        /// Also write the result as JSON to this file.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Print a shell completion script: `gfmswing completions bash > /etc/bash_completion.d/gfmswing`.
    Completions {
        /// The shell.
        #[arg(value_enum)]
        shell: ShellArg,
    },
    /// Print the man page (roff): `gfmswing man > gfmswing.1`.
    Man,
}

fn yes_no(b: bool) -> &'static str {
    if b {
        "yes"
    } else {
        "no"
    }
}

fn zones(z: &[ZoneId]) -> String {
    z.iter().map(|z| z.name()).collect::<Vec<_>>().join(", ")
}

/// `gfmswing run` on a network scenario (a file with a `[network]` table).
fn run_network(
    scenario: &std::path::Path,
    out: &std::path::Path,
    sets: &[String],
    fidelity: Option<Fidelity>,
    comtrade: bool,
    schemes: &[SchemeArg],
    progress: &dyn gfmswing_study::Progress,
) -> Result<(), Error> {
    let file = scenario.display();
    if let Some(f) = fidelity.filter(|f| *f != Fidelity::Phasor) {
        return Err(Error::Usage(format!(
            "{file}: --fidelity {}: the EMT model does not run on networks yet; allowed: phasor",
            f.name()
        )));
    }
    if comtrade {
        return Err(Error::Usage(format!(
            "{file}: --comtrade: network scenarios have no relay record yet (a network run \
             writes machines.*, buses.*, summary.json and figures)"
        )));
    }
    if !schemes.is_empty() {
        return Err(Error::Usage(format!(
            "{file}: --scheme: give a network's relays their scheme in the scenario \
             ([relay] psb.scheme, or scheme in [[relays]])"
        )));
    }
    let sc = gfmswing_study::network::NetworkScenario::load(scenario, &parse_sets(sets)?)?;
    for w in &sc.warnings {
        eprintln!("warning: {w}");
    }
    let r = commands::run_network_and_write(&sc, out, progress)?;
    let st = &r.run.stability;
    let devices = &r.run.trace.devices;
    // Devices that lost synchronism, the first to go first (ties in device order).
    let mut lost: Vec<(f64, String)> = devices
        .iter()
        .zip(&st.lost_at_s)
        .filter_map(|((id, _), l)| l.map(|t| (t, format!("{id} at {t:.3} s"))))
        .collect();
    lost.sort_by(|a, b| a.0.total_cmp(&b.0));
    say!(
        "{}: {} buses, {} devices; power flow converged in {} iteration{}",
        sc.name,
        sc.network.buses.len(),
        devices.len(),
        r.powerflow.iterations,
        if r.powerflow.iterations == 1 { "" } else { "s" }
    );
    if lost.is_empty() {
        let far = devices
            .iter()
            .zip(&st.max_angle_deg)
            .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()));
        match far {
            Some(((id, _), a)) => say!(
                "stable: no device lost synchronism (relative to the {}); largest |δ − δ_ref| {:.1}° ({id})",
                st.reference,
                a.abs()
            ),
            None => say!("no device in service"),
        }
    } else {
        // A large grid may lose hundreds: the first few here, every one in summary.json.
        const SHOWN: usize = 8;
        let first: Vec<&str> = lost.iter().take(SHOWN).map(|l| l.1.as_str()).collect();
        let more = if lost.len() > SHOWN {
            format!(
                ", and {} more (every device's time: summary.json, stability.devices)",
                lost.len() - SHOWN
            )
        } else {
            String::new()
        };
        say!(
            "lost synchronism (relative to the {}): {} of {} devices, first {}{more}",
            st.reference,
            lost.len(),
            devices.len(),
            first.join(", ")
        );
    }
    if !r.relays.is_empty() {
        let mut tally: Vec<(&str, usize)> = Vec::new();
        for x in &r.relays {
            let v = x.verdict.as_str();
            match tally.iter_mut().find(|t| t.0 == v) {
                Some(t) => t.1 += 1,
                None => tally.push((v, 1)),
            }
        }
        let opened: Vec<String> = r
            .relays
            .iter()
            .filter_map(|x| {
                x.report
                    .breaker_open_s
                    .map(|t| format!("{} at {t:.3} s", x.report.id))
            })
            .collect();
        say!(
            "{} relays: {}; breakers opened: {}",
            r.relays.len(),
            tally
                .iter()
                .map(|(v, n)| format!("{n} {v}"))
                .collect::<Vec<_>>()
                .join(", "),
            if opened.is_empty() {
                "none".to_string()
            } else {
                opened.join(", ")
            }
        );
        for x in r.relays.iter().flat_map(|x| &x.built.warnings) {
            eprintln!("warning: {x}");
        }
    }
    say!("wrote {}", out.display());
    Ok(())
}

fn run(cli: Cli) -> Result<(), Error> {
    let quiet = cli.quiet;
    let reporter = Reporter::new(Mode::for_process(quiet));
    let progress = reporter.progress();
    match cli.command {
        Command::Reproduce {
            out,
            fidelity,
            cases,
            no_margins,
            case_plots,
            csv,
            full_traces,
            maps,
            networks,
        } => {
            let fidelities = commands::fidelities(match fidelity {
                FidelitiesArg::Phasor => Some(Fidelity::Phasor),
                FidelitiesArg::Emt => Some(Fidelity::Emt),
                FidelitiesArg::Both => None,
            });
            let opts = gfmswing_study::reproduce::Options {
                cases_dir: cases,
                fidelities,
                margins: !no_margins,
                maps_dir: maps,
                networks_dir: networks,
            };
            let t0 = std::time::Instant::now();
            let rep = commands::reproduce_and_write(
                &opts,
                commands::ReproduceOutputs {
                    case_plots,
                    csv,
                    trace_interval_s: (!full_traces)
                        .then_some(commands::REPRODUCE_TRACE_INTERVAL_S),
                },
                &out,
                progress,
            )?;
            for c in &rep.claims {
                let v: Vec<String> = c
                    .verdicts
                    .iter()
                    .map(|v| match &v.reason {
                        Some(why) => {
                            format!("{}: {} ({why})", v.fidelity.label(), v.outcome.label())
                        }
                        None => format!("{}: {}", v.fidelity.label(), v.outcome.label()),
                    })
                    .collect();
                say!("{:4} {}", c.id, v.join(", "));
            }
            for c in &rep.network_claims {
                let outcome = c.outcome.label();
                match &c.reason {
                    Some(why) => say!("{:4} {}: {outcome} ({why})", c.id, c.study),
                    None => say!("{:4} {}: {outcome}", c.id, c.study),
                }
            }
            say!(
                "wrote {}/index.html ({} runs, {} margins, {:.1} s)",
                out.display(),
                rep.runs.len(),
                rep.margins.len(),
                t0.elapsed().as_secs_f64()
            );
            Ok(())
        }
        Command::Compare { runs, out, title } => {
            let n = runs.len();
            commands::compare_and_write(&runs, title.as_deref(), &out)?;
            say!(
                "overlaid {n} runs; wrote {}/{{rx, delta, phase}}.{{svg, png}}",
                out.display()
            );
            Ok(())
        }
        Command::Theory {
            scenario,
            out,
            system,
            relay,
            sets,
        } => {
            let sets = parse_sets(&sets)?;
            let inp = match scenario {
                Some(p) => {
                    TheoryInputs::from_scenario(&Scenario::load(&p, &sets)?, relay.as_deref())?
                }
                None => TheoryInputs::load_with(system.as_deref(), relay.as_deref(), &sets)?,
            };
            let o = commands::theory_and_write(&inp, &out)?;
            let c = &o.critical;
            // No activation angle (|I| never reaches the threshold on this system): said
            // in words, as critical.json says it with null.
            let angle = |key: &str, level: &str| match c[key].as_f64() {
                Some(d) => format!("{d:.2}°"),
                None => format!("none (no δ at which |I| crosses {level})"),
            };
            say!(
                "theory: δ_th = {}, δ_lim = {}, k_VI = {:.4}, |Z_Σ| = {:.4} pu, φ = {:.2}°",
                angle("delta_th_deg", "I_th"),
                angle("delta_lim_deg", "I_max"),
                c["k_vi"].as_f64().unwrap_or(f64::NAN),
                c["z_sigma_pu"].as_f64().unwrap_or(f64::NAN),
                c["phi_deg"].as_f64().unwrap_or(f64::NAN),
            );
            say!("wrote {}/{{trajectory.csv, pdelta.csv, critical.json, rx.svg, rx.png, pdelta.svg, pdelta.png, limiters.csv, rx_limiters.svg, rx_limiters.png}}", out.display());
            Ok(())
        }
        Command::Run {
            scenario,
            out,
            mut sets,
            fidelity,
            comtrade,
            schemes,
        } => {
            // The checked reader (regular files under the size limit only: a FIFO or
            // /dev/zero must not block or fill memory); an unreadable file goes on to the
            // SMIB path, which reports it.
            let network = gfmswing_study::read_text(&scenario)
                .map(|t| gfmswing_study::network::is_network_scenario(&t))
                .unwrap_or(false);
            if network {
                let fidelity = fidelity.map(Fidelity::from);
                return run_network(
                    &scenario, &out, &sets, fidelity, comtrade, &schemes, progress,
                );
            }
            if let Some(f) = fidelity {
                sets.push(format!("fidelity={}", Fidelity::from(f).name()));
            }
            if comtrade {
                sets.push("outputs.comtrade=true".into());
            }
            let mut sc = Scenario::load(&scenario, &parse_sets(&sets)?)?;
            if !schemes.is_empty() {
                sc.set_schemes(&scheme_kinds(&schemes));
            }
            let r = commands::run_and_write(&sc, &out)?;
            let a = &r.analysis;
            say!(
                "{}: {} ({} pole slip{}), δ max {:.2}°, final {:.2}°, I max {:.3} pu",
                sc.name,
                if a.stable { "stable" } else { "not stable" },
                a.pole_slips,
                if a.pole_slips == 1 { "" } else { "s" },
                a.max_delta_deg,
                a.final_delta_deg,
                a.max_i_pu
            );
            say!(
                "relay ({}): PSB {}, OST {}, zone trips [{}], verdict: {} (ground truth: {})",
                r.schemes[0].scheme.label(),
                yes_no(r.relay.psb),
                yes_no(r.relay.ost),
                zones(&r.relay.zone_trips),
                r.verdict,
                r.truth
            );
            if r.schemes.len() > 1 {
                for s in &r.schemes {
                    say!(
                        "  {:<22} PSB {}, OST {}, zone trips [{}], verdict: {}",
                        s.scheme.label(),
                        yes_no(s.relay.psb),
                        yes_no(s.relay.ost),
                        zones(&s.relay.zone_trips),
                        s.verdict
                    );
                }
            }
            if let Some(ex) = &sc.comtrade {
                say!(
                    "COMTRADE: comtrade.cfg + comtrade.dat ({}, {} Hz)",
                    ex.format.name(),
                    ex.rate_hz
                );
            }
            say!("wrote {}", out.display());
            Ok(())
        }
        Command::Replay {
            record,
            relay,
            channels,
            out,
            schemes,
            strict,
            encoding,
            base_kv,
            channels_template,
        } => {
            let opts = ReplayOptions {
                parse: gfmswing_store::comtrade_io::ParseOptions {
                    strict,
                    encoding: encoding.encoding(),
                },
                base_kv,
                channels_template,
            };
            let r = commands::replay_and_write_with(
                &record,
                relay.as_deref(),
                channels.as_deref(),
                &out,
                &scheme_kinds(&schemes),
                &opts,
            )?;
            for w in &r.warnings {
                eprintln!("warning: {w}");
            }
            if let Some(t) = &opts.channels_template {
                say!("channel map to edit: {}", t.display());
            }
            say!("{}", gfmswing_store::comtrade_io::describe(&r));
            if r.by_scheme.len() > 1 {
                for (k, o) in &r.by_scheme {
                    say!(
                        "  {:<24} PSB {}, OST {} ({}), zone trips [{}]",
                        k.label(),
                        if o.psb { "yes" } else { "no" },
                        if o.ost { "yes" } else { "no" },
                        o.ost_count,
                        zones(&o.zone_trips)
                    );
                }
            }
            say!(
                "wrote {}/{{measurements.parquet, measurements.csv, events.csv, summary.json, rx.svg, rx.png}}",
                out.display()
            );
            Ok(())
        }
        Command::Sweep {
            sweep,
            out,
            threads,
            plan: Some(n),
            ..
        } => Ok(plan::print_plan(
            &sweep,
            n as usize,
            out.as_deref(),
            threads,
        )?),
        Command::Sweep {
            sweep,
            out,
            shard,
            resume,
            threads,
            schemes,
            plan: None,
            yes,
            mut sets,
            fidelity,
        } => {
            if let Some(f) = fidelity {
                sets.push(format!("fidelity={}", Fidelity::from(f).name()));
            }
            cmd_sweep(
                &SweepArgs {
                    file: &sweep,
                    out: &out.unwrap_or_default(), // clap requires --out without --plan
                    shard: shard.as_deref(),
                    resume,
                    threads,
                    schemes: &scheme_kinds(&schemes),
                    yes,
                    sets: &parse_sets(&sets)?,
                    quiet,
                },
                progress,
            )
        }
        Command::Merge { dirs, out, force } => {
            let o = sweep_dir::merge(&dirs, &out, force)?;
            say!(
                "merged {} shard folders: {} points ({} failed); wrote {}/{{results.parquet, results.csv, sweep.json}}",
                dirs.len(),
                o.table.rows(),
                o.failed,
                out.display()
            );
            Ok(())
        }
        Command::Map {
            results,
            x,
            y,
            color,
            out,
            filters,
            title,
        } => {
            let req = map::MapRequest {
                x,
                y,
                color,
                filters: map::parse_filters(&filters)
                    .map_err(gfmswing_report::ReportError::from)?,
                title,
            };
            let (_, svg, png) = map::map_file(&results, &req, &out)?;
            say!("wrote {} and {}", svg.display(), png.display());
            Ok(())
        }
        Command::Margin {
            scenario,
            param,
            lo,
            hi,
            tol,
            criterion,
            sets,
            out,
        } => {
            let sc = Scenario::load(&scenario, &parse_sets(&sets)?)?;
            // The output file's place is checked before the bisection's runs.
            if let Some(p) = &out {
                gfmswing_store::ensure_file_target(p)?;
            }
            let (lo, hi) = study_margin::default_bounds(&sc, &param, lo, hi)?;
            let tol = tol.unwrap_or_else(|| study_margin::default_tol(lo, hi));
            let m = study_margin::margin_with_progress(
                &sc,
                &param,
                lo,
                hi,
                tol,
                criterion.into(),
                progress,
            )?;
            say!("{}", study_margin::describe(&m));
            if let Some(p) = out {
                gfmswing_store::write_json(&p, &m.to_json())?;
                say!("wrote {}", p.display());
            }
            Ok(())
        }
        Command::Completions { shell } => {
            let mut cmd = Cli::command();
            let mut out = std::io::stdout().lock();
            use clap_complete::Shell;
            let shell = match shell {
                ShellArg::Bash => Shell::Bash,
                ShellArg::Zsh => Shell::Zsh,
                ShellArg::Fish => Shell::Fish,
                ShellArg::Elvish => Shell::Elvish,
                ShellArg::Powershell => Shell::PowerShell,
            };
            clap_complete::generate(shell, &mut cmd, "gfmswing", &mut out);
            Ok(())
        }
        Command::Man => {
            // A closed pipe (`gfmswing man | head`) is not an error.
            let _ = clap_mangen::Man::new(Cli::command()).render(&mut std::io::stdout().lock());
            Ok(())
        }
    }
}

/// A sweep of more points than this asks for `--yes` (or a confirmation on a terminal):
/// about an hour on two cores at the paper's 1 ms step.
const CONFIRM_POINTS: usize = 1_000_000;

/// Say how big the sweep is and how long it should take (one sample point timed, on one
/// thread, scaled to the threads); ask for confirmation above [`CONFIRM_POINTS`].
fn announce_sweep(
    sw: &study_sweep::Sweep,
    shard: study_sweep::Shard,
    threads: Option<usize>,
    yes: bool,
    quiet: bool,
) -> Result<(), Error> {
    use std::io::IsTerminal;
    let points = shard.count(sw.len());
    let workers =
        threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let estimate = match study_sweep::point_cost_s(sw, 1, std::time::Duration::from_secs(2)) {
        Some(c) => format!(
            "about {} on {workers} thread{} (estimate from one sample point)",
            plan::human(c * points as f64 / workers.max(1) as f64),
            if workers == 1 { "" } else { "s" }
        ),
        None => "nothing to run".to_string(),
    };
    if !quiet {
        eprintln!(
            "sweep {} (shard {}/{}): {points} points; {estimate}",
            sw.name, shard.k, shard.n
        );
    }
    if points <= CONFIRM_POINTS || yes {
        return Ok(());
    }
    if std::io::stdin().is_terminal() && std::io::stderr().is_terminal() {
        eprint!("start it? [y/N] ");
        let mut answer = String::new();
        let _ = std::io::stdin().read_line(&mut answer);
        return match answer.trim() {
            "y" | "Y" | "yes" => Ok(()),
            _ => Err(Error::Declined),
        };
    }
    Err(Error::NeedsYes {
        points,
        limit: CONFIRM_POINTS,
        estimate,
    })
}

/// What `gfmswing sweep` was asked (without `--plan`).
struct SweepArgs<'a> {
    file: &'a std::path::Path,
    out: &'a std::path::Path,
    shard: Option<&'a str>,
    resume: bool,
    threads: Option<usize>,
    schemes: &'a [SchemeKind],
    yes: bool,
    sets: &'a [(String, String)],
    quiet: bool,
}

fn cmd_sweep(a: &SweepArgs, progress: &dyn gfmswing_study::Progress) -> Result<(), Error> {
    let SweepArgs {
        file,
        out,
        shard,
        resume,
        threads,
        schemes,
        yes,
        sets,
        quiet,
    } = *a;
    let mut sw = study_sweep::Sweep::load_with(file, sets)?;
    if sw.is_network() && !schemes.is_empty() {
        return Err(Error::Usage(format!(
            "{}: --scheme judges one SMIB run under several schemes; a network sweep's relays open breakers, so each scheme is its own run: vary `relay.psb.scheme` with an axis instead",
            file.display()
        )));
    }
    sw.schemes = schemes.to_vec();
    let opts = sweep_dir::SweepOptions {
        shard: shard
            .map(study_sweep::Shard::parse)
            .transpose()?
            .unwrap_or(study_sweep::Shard::WHOLE),
        resume,
        threads: threads.filter(|&n| n > 0),
    };
    // Refuse an impossible thread count before timing anything.
    drop(study_sweep::thread_pool(opts.threads)?);
    announce_sweep(&sw, opts.shard, opts.threads, yes, quiet)?;
    let o = sweep_dir::run_to_dir(&sw, out, &opts, progress)?;
    say!(
        "sweep {} (shard {}/{}): {} points, {} run now, {} from an earlier run, {} failed (see the error column)",
        sw.name,
        opts.shard.k,
        opts.shard.n,
        o.table.rows(),
        o.computed,
        o.reused,
        o.failed
    );
    say!(
        "wrote {}/{{results.parquet, results.csv, sweep.json}}",
        out.display()
    );
    Ok(())
}

/// The schemes named on the command line (`all` expands to every scheme), in order, once each.
fn scheme_kinds(names: &[SchemeArg]) -> Vec<SchemeKind> {
    let mut v: Vec<SchemeKind> = Vec::new();
    for k in names.iter().flat_map(|n| n.kinds()) {
        if !v.contains(&k) {
            v.push(k);
        }
    }
    v
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
