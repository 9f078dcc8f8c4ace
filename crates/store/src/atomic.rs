//! Output files are written atomically: to a temporary file in the same folder, then renamed
//! over the target, so a reader never sees a half-written file and an interrupted run leaves
//! the previous file intact.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::StoreError;

fn io_err(path: &Path, e: std::io::Error) -> StoreError {
    StoreError::io(path, e)
}

/// The temporary sibling of `path`; it keeps the extension so format-sniffing writers work.
fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let ext = path
        .extension()
        .map(|e| format!(".{}", e.to_string_lossy()))
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp-{}{ext}", std::process::id()))
}

/// Create `dir` (and parents). An existing file in its place (or in a parent's) is the
/// user's to fix: [`StoreError::NotAFolder`] (exit 2).
pub fn ensure_dir(dir: &Path) -> Result<(), StoreError> {
    if let Some(f) = dir.ancestors().find(|a| a.exists() && !a.is_dir()) {
        return Err(StoreError::NotAFolder {
            dir: dir.to_path_buf(),
            file: f.to_path_buf(),
        });
    }
    fs::create_dir_all(dir).map_err(|e| io_err(dir, e))
}

/// Make `path` writable as an output file before any work is done: a folder there is
/// [`StoreError::NotAFile`], a file in place of its parent [`StoreError::NotAFolder`]
/// (both exit 2); a missing parent is created.
pub fn ensure_file_target(path: &Path) -> Result<(), StoreError> {
    if path.is_dir() {
        return Err(StoreError::NotAFile {
            path: path.to_path_buf(),
        });
    }
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => ensure_dir(dir),
        _ => Ok(()),
    }
}

/// Write `bytes` to `path` atomically.
pub fn atomic_write(path: &Path, bytes: &[u8]) -> Result<(), StoreError> {
    atomic_write_with(path, |tmp| {
        let mut f = fs::File::create(tmp).map_err(|e| io_err(tmp, e))?;
        f.write_all(bytes).map_err(|e| io_err(tmp, e))?;
        f.sync_all().map_err(|e| io_err(tmp, e))
    })
}

/// Let `write` produce the file at a temporary path, then rename it to `path`. On failure
/// the temporary file is removed and `path` is untouched.
pub fn atomic_write_with<E: From<StoreError>>(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), E>,
) -> Result<(), E> {
    let tmp = temp_path(path);
    match write(&tmp) {
        Ok(()) => fs::rename(&tmp, path).map_err(|e| {
            let _ = fs::remove_file(&tmp);
            E::from(io_err(path, e))
        }),
        Err(e) => {
            let _ = fs::remove_file(&tmp);
            Err(e)
        }
    }
}

/// Serialise to pretty JSON and write atomically.
pub fn write_json(path: &Path, value: &serde_json::Value) -> Result<(), StoreError> {
    let mut s = serde_json::to_string_pretty(value).map_err(|source| StoreError::Json {
        path: path.to_path_buf(),
        source,
    })?;
    s.push('\n');
    atomic_write(path, s.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failed_write_leaves_old_file() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("a.txt");
        atomic_write(&p, b"old").unwrap();
        let r = atomic_write_with(&p, |tmp| {
            fs::write(tmp, b"half").unwrap();
            Err(StoreError::io(tmp, std::io::Error::other("boom")))
        });
        assert!(r.is_err());
        assert_eq!(fs::read(&p).unwrap(), b"old");
        assert_eq!(
            fs::read_dir(d.path()).unwrap().count(),
            1,
            "temporary file removed"
        );
    }

    /// `--out` naming a file, or a folder below one, is the user's to fix: exit 2 with both
    /// paths, and the file is left as it was.
    #[test]
    fn an_output_folder_where_a_file_is_is_refused_with_exit_2() {
        let d = tempfile::tempdir().unwrap();
        let f = d.path().join("afile");
        fs::write(&f, b"keep").unwrap();
        for dir in [f.clone(), f.join("sub")] {
            let e = ensure_dir(&dir).unwrap_err();
            assert_eq!(e.exit_code(), 2, "{e}");
            let msg = e.to_string();
            assert!(msg.contains("is a file") && msg.contains("--out"), "{msg}");
        }
        assert_eq!(fs::read(&f).unwrap(), b"keep");
        ensure_dir(&d.path().join("new/folder")).unwrap();
        assert!(d.path().join("new/folder").is_dir());
    }

    /// An output file named by a folder, or below a file, is refused before any work
    /// (exit 2, the path named); a missing parent folder is created.
    #[test]
    fn an_output_file_where_a_folder_is_is_refused_with_exit_2() {
        let d = tempfile::tempdir().unwrap();
        let e = ensure_file_target(d.path()).unwrap_err();
        assert_eq!(e.exit_code(), 2, "{e}");
        assert!(e.to_string().contains("is a folder"), "{e}");
        let f = d.path().join("afile");
        fs::write(&f, b"keep").unwrap();
        let e = ensure_file_target(&f.join("x.json")).unwrap_err();
        assert_eq!(e.exit_code(), 2, "{e}");
        assert_eq!(fs::read(&f).unwrap(), b"keep");
        ensure_file_target(&d.path().join("new/m.json")).unwrap();
        assert!(d.path().join("new").is_dir());
        ensure_file_target(Path::new("m.json")).unwrap();
    }
}
