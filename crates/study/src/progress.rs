//! Progress of long work (sweeps, margins, the reproduction), reported to the caller, who
//! decides how to show it (a terminal bar, a log line, a notebook widget, nothing).

/// What long work tells its caller. Called from worker threads, hence `Sync`.
pub trait Progress: Sync {
    /// A stage of `total` items begins, `done` of them already finished (e.g. on resume).
    fn start(&self, stage: &str, total: u64, done: u64);
    /// `n` more items of the current stage finished.
    fn advance(&self, n: u64);
    /// The current stage ended.
    fn finish(&self);
}

/// Reports nothing.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoProgress;

impl Progress for NoProgress {
    fn start(&self, _: &str, _: u64, _: u64) {}
    fn advance(&self, _: u64) {}
    fn finish(&self) {}
}

/// A [`Progress`] that reports nothing.
pub const NO_PROGRESS: &NoProgress = &NoProgress;

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicU64, Ordering};

    /// Counts what it is told, as a caller's bar would.
    struct Count(AtomicU64, AtomicU64);

    impl Progress for Count {
        fn start(&self, _: &str, total: u64, done: u64) {
            self.0.store(total, Ordering::Relaxed);
            self.1.store(done, Ordering::Relaxed);
        }
        fn advance(&self, n: u64) {
            self.1.fetch_add(n, Ordering::Relaxed);
        }
        fn finish(&self) {}
    }

    #[test]
    fn progress_is_object_safe_and_shared_across_threads() {
        let c = Count(AtomicU64::new(0), AtomicU64::new(0));
        let p: &dyn Progress = &c;
        p.start("points", 10, 2);
        std::thread::scope(|s| {
            for _ in 0..4 {
                s.spawn(|| p.advance(2));
            }
        });
        p.finish();
        assert_eq!(c.0.load(Ordering::Relaxed), 10);
        assert_eq!(c.1.load(Ordering::Relaxed), 10);
        NO_PROGRESS.start("x", 1, 0);
    }
}
