//! Output folders a command owns while it writes them.
//!
//! * **One writer**: [`OutputFolder::claim`] creates the folder and takes an exclusive
//!   advisory lock on `.gfmswing.lock` inside it for as long as the value lives. A second
//!   gfmswing process writing into the same folder is refused with a clear message. The lock
//!   is the operating system's (`flock`), so it is released when the process ends, even by a
//!   crash or SIGKILL: a lock file left behind is never stale.
//! * **One run per folder**: [`OutputFolder::clear`] removes every file of the command's
//!   known outputs that is there (from an earlier run), `summary.json` first. A command then
//!   writes its files and its summary last, so a folder without `summary.json` is incomplete
//!   (a failed or interrupted run), and a folder with one holds exactly one run's files.
//!   Files the tool does not know are left alone.

use std::fs::{File, OpenOptions, TryLockError};
use std::path::{Path, PathBuf};

use crate::{ensure_dir, StoreError};

/// The lock file inside an output folder.
pub const LOCK_FILE: &str = ".gfmswing.lock";

/// The file that says a folder is complete; removed first, written last.
pub const SUMMARY: &str = "summary.json";

/// An output folder held by this process.
#[derive(Debug)]
pub struct OutputFolder {
    dir: PathBuf,
    _lock: File,
}

impl OutputFolder {
    /// Create `dir` if needed and lock it; refused if another process holds the lock.
    pub fn claim(dir: &Path) -> Result<OutputFolder, StoreError> {
        ensure_dir(dir)?;
        let path = dir.join(LOCK_FILE);
        let file = OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&path)
            .map_err(|e| StoreError::io(&path, e))?;
        match file.try_lock() {
            Ok(()) => Ok(OutputFolder {
                dir: dir.to_path_buf(),
                _lock: file,
            }),
            Err(TryLockError::WouldBlock) => Err(StoreError::Busy {
                dir: dir.to_path_buf(),
            }),
            Err(TryLockError::Error(e)) => Err(StoreError::io(&path, e)),
        }
    }

    /// Remove the files named in `known` that exist, `summary.json` first.
    pub fn clear<S: AsRef<str>>(&self, known: &[S]) -> Result<(), StoreError> {
        let mut names: Vec<&str> = known.iter().map(AsRef::as_ref).collect();
        names.sort_by_key(|n| *n != SUMMARY);
        for name in names {
            let p = self.dir.join(name);
            match std::fs::remove_file(&p) {
                Ok(()) => {}
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                Err(e) => return Err(StoreError::io(&p, e)),
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_claim_is_refused_until_the_first_is_dropped() {
        let d = tempfile::tempdir().unwrap();
        let a = OutputFolder::claim(d.path()).unwrap();
        let e = OutputFolder::claim(d.path()).unwrap_err();
        assert!(matches!(e, StoreError::Busy { .. }), "{e}");
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().contains("another gfmswing"), "{e}");
        drop(a);
        OutputFolder::claim(d.path()).unwrap();
    }

    #[test]
    fn clear_removes_known_files_only() {
        let d = tempfile::tempdir().unwrap();
        for f in ["summary.json", "trace.csv", "notes.txt"] {
            std::fs::write(d.path().join(f), b"x").unwrap();
        }
        let o = OutputFolder::claim(d.path()).unwrap();
        o.clear(&["trace.csv", "summary.json", "rx.svg"]).unwrap();
        assert!(!d.path().join("summary.json").exists());
        assert!(!d.path().join("trace.csv").exists());
        assert!(d.path().join("notes.txt").exists(), "unknown files stay");
    }
}
