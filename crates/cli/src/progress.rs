//! Progress on stderr: a bar with ETA when stderr is a terminal (and `CI` is not set), a
//! plain line per ~10 % otherwise (a log, a pipe, CI), nothing with `--quiet`.

use std::io::{IsTerminal, Write};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use gfmswing_study::Progress;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressState, ProgressStyle};

/// Should a progress bar be drawn? Only on a terminal, and not when `CI` is `true` (or `1`).
pub fn progress_wanted(stderr_is_terminal: bool, ci: Option<&str>) -> bool {
    stderr_is_terminal && !ci.is_some_and(|v| v.eq_ignore_ascii_case("true") || v == "1")
}

/// [`progress_wanted`] for this process.
pub fn progress_default() -> bool {
    progress_wanted(
        std::io::stderr().is_terminal(),
        std::env::var("CI").ok().as_deref(),
    )
}

/// How progress is shown.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// An indicatif bar with ETA.
    Bar,
    /// A line per ~10 % (see [`Lines`]).
    Lines,
    /// Nothing (`--quiet`).
    Quiet,
}

impl Mode {
    /// The mode for this process: `Quiet` if asked, a bar on a terminal, lines otherwise.
    pub fn for_process(quiet: bool) -> Mode {
        if quiet {
            Mode::Quiet
        } else if progress_default() {
            Mode::Bar
        } else {
            Mode::Lines
        }
    }
}

/// A terminal bar per stage (hidden when not wanted).
pub struct Bar {
    bar: ProgressBar,
    show: bool,
}

impl Bar {
    pub fn new(show: bool) -> Bar {
        Bar {
            bar: ProgressBar::hidden(),
            show,
        }
    }
}

impl Progress for Bar {
    fn start(&self, stage: &str, total: u64, done: u64) {
        self.bar.set_draw_target(if self.show {
            ProgressDrawTarget::stderr()
        } else {
            ProgressDrawTarget::hidden()
        });
        self.bar.reset();
        self.bar.set_length(total);
        if let Ok(style) = ProgressStyle::with_template(
            "{msg} [{elapsed_precise}] {wide_bar} {pos}/{len} ({rate}, ETA {eta})",
        ) {
            self.bar.set_style(style.with_key(
                "rate",
                |s: &ProgressState, w: &mut dyn std::fmt::Write| {
                    let _ = write!(w, "{:.0}/s", s.per_sec());
                },
            ));
        }
        self.bar.set_message(stage.to_string());
        self.bar.set_position(done);
    }
    fn advance(&self, n: u64) {
        self.bar.inc(n);
    }
    fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

/// Seconds as a person reads them: `42 s`, `3 min 20 s`, `1 h 05 min`.
pub fn human_secs(s: f64) -> String {
    let s = s.max(0.0).round() as u64;
    if s < 60 {
        format!("{s} s")
    } else if s < 3600 {
        format!("{} min {:02} s", s / 60, s % 60)
    } else {
        format!("{} h {:02} min", s / 3600, (s % 3600) / 60)
    }
}

/// The line [`Lines`] writes when `done` of `total` items are finished after `elapsed_s`
/// seconds, `resumed` of them before this process started (they take no time, so the
/// rate is measured on the others).
pub fn progress_line(stage: &str, done: u64, total: u64, resumed: u64, elapsed_s: f64) -> String {
    let pct = (done * 100).checked_div(total).unwrap_or(100);
    let run = done.saturating_sub(resumed);
    let eta = if done >= total {
        "done".to_string()
    } else if run == 0 || elapsed_s <= 0.0 {
        "ETA unknown".to_string()
    } else {
        let rate = run as f64 / elapsed_s;
        format!("ETA {}", human_secs((total - done) as f64 / rate))
    };
    format!(
        "{stage}: {pct:>3} % ({done}/{total}), {} elapsed, {eta}",
        human_secs(elapsed_s)
    )
}

/// Plain progress lines, one each time another tenth of a stage is done (and at its end),
/// for stderr that is not a terminal.
pub struct Lines<W: Write + Send> {
    out: Mutex<W>,
    state: Mutex<(String, u64, u64, Instant, u64)>,
    done: AtomicU64,
}

impl<W: Write + Send> Lines<W> {
    pub fn new(out: W) -> Lines<W> {
        Lines {
            out: Mutex::new(out),
            state: Mutex::new((String::new(), 0, 0, Instant::now(), 0)),
            done: AtomicU64::new(0),
        }
    }
    /// The writer (for tests).
    pub fn into_inner(self) -> W {
        self.out.into_inner().unwrap_or_else(|e| e.into_inner())
    }
}

impl<W: Write + Send> Progress for Lines<W> {
    fn start(&self, stage: &str, total: u64, done: u64) {
        if let Ok(mut s) = self.state.lock() {
            // (stage, total, resumed, start, last decile printed)
            let decile = (done * 10).checked_div(total).unwrap_or(10);
            *s = (stage.to_string(), total, done, Instant::now(), decile);
        }
        self.done.store(done, Ordering::Relaxed);
    }
    fn advance(&self, n: u64) {
        let done = self.done.fetch_add(n, Ordering::Relaxed) + n;
        let Ok(mut s) = self.state.lock() else {
            return;
        };
        let total = s.1;
        if total == 0 {
            return;
        }
        let decile = (done.min(total) * 10 / total).min(10);
        if decile > s.4 {
            s.4 = decile;
            let line = progress_line(
                &s.0,
                done.min(total),
                total,
                s.2,
                s.3.elapsed().as_secs_f64(),
            );
            if let Ok(mut w) = self.out.lock() {
                let _ = writeln!(w, "{line}");
                let _ = w.flush();
            }
        }
    }
    fn finish(&self) {}
}

/// What a command reports progress to, by [`Mode`].
pub enum Reporter {
    Bar(Bar),
    Lines(Lines<std::io::Stderr>),
    Quiet,
}

impl Reporter {
    pub fn new(mode: Mode) -> Reporter {
        match mode {
            Mode::Bar => Reporter::Bar(Bar::new(true)),
            Mode::Lines => Reporter::Lines(Lines::new(std::io::stderr())),
            Mode::Quiet => Reporter::Quiet,
        }
    }
    pub fn progress(&self) -> &dyn Progress {
        match self {
            Reporter::Bar(b) => b,
            Reporter::Lines(l) => l,
            Reporter::Quiet => gfmswing_study::NO_PROGRESS,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn progress_only_on_a_terminal_outside_ci() {
        assert!(progress_wanted(true, None));
        assert!(progress_wanted(true, Some("false")));
        assert!(!progress_wanted(true, Some("true")));
        assert!(!progress_wanted(true, Some("TRUE")));
        assert!(!progress_wanted(true, Some("1")));
        assert!(!progress_wanted(false, None));
        assert_eq!(Mode::for_process(true), Mode::Quiet);
    }

    #[test]
    fn a_line_per_tenth_with_eta() {
        let l = Lines::new(Vec::new());
        l.start("points", 100, 0);
        for _ in 0..100 {
            l.advance(1);
        }
        l.finish();
        let text = String::from_utf8(l.into_inner()).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 10, "{text}");
        assert!(lines[0].starts_with("points:  10 % (10/100), "), "{text}");
        assert!(lines[0].contains("ETA "), "{text}");
        assert!(lines[9].starts_with("points: 100 % (100/100)") && lines[9].ends_with("done"));
        // Large steps print once per tenth crossed, not once per tenth skipped.
        let l = Lines::new(Vec::new());
        l.start("runs", 7, 2);
        l.advance(5);
        let text = String::from_utf8(l.into_inner()).unwrap();
        assert_eq!(text.lines().count(), 1, "{text}");
    }

    #[test]
    fn eta_from_the_rate_of_this_process() {
        assert_eq!(
            progress_line("points", 50, 100, 0, 10.0),
            "points:  50 % (50/100), 10 s elapsed, ETA 10 s"
        );
        // 40 resumed points took no time: 10 run in 10 s, 50 to go.
        assert_eq!(
            progress_line("points", 50, 100, 40, 10.0),
            "points:  50 % (50/100), 10 s elapsed, ETA 50 s"
        );
        assert_eq!(human_secs(200.0), "3 min 20 s");
        assert_eq!(human_secs(3900.0), "1 h 05 min");
    }
}
