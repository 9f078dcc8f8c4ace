//! Progress on the terminal: a bar with ETA on stderr when it is a terminal (and `CI` is not
//! set), nothing otherwise.

use std::io::IsTerminal;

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
    }
}
