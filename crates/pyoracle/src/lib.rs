//! pyoracle: a Python interpreter with pinned packages, for tests that check Rust code against
//! a Python reference implementation (the "oracle"), so the tests need nothing installed but
//! `python3` itself.
//!
//! ```no_run
//! let py = pyoracle::python(&["comtrade==0.2.0"]).unwrap_or_else(|e| panic!("{e}"));
//! let out = std::process::Command::new(py)
//!     .args(["-c", "import comtrade; print(comtrade.__version__)"])
//!     .output()
//!     .unwrap();
//! assert_eq!(String::from_utf8_lossy(&out.stdout).trim(), "0.2.0");
//! ```
//!
//! [`python`] returns the interpreter of a virtual environment that holds the requirements
//! (pip requirement specifiers), creating it on first use:
//!
//! * **Where.** `<target dir>/pyoracle/<hash>/`, `<hash>` being 16 hex digits of a stable
//!   hash (FNV-1a) of the sorted requirement list and the base interpreter's name: one
//!   environment per list, shared by every test and crate that asks for the same list, and
//!   removed by `cargo clean`. The target directory is `CARGO_TARGET_DIR` if that is an
//!   absolute path, else the nearest ancestor of the running executable that holds cargo's
//!   `CACHEDIR.TAG`, else the system's temporary directory.
//! * **How.** `python3 -m venv DIR`, `DIR/bin/python -m pip install
//!   --disable-pip-version-check --no-input REQS`, then a check that every requirement's
//!   distribution is installed, at the pinned version for `name==version`; only then is the
//!   marker `DIR/pyoracle.txt` (the requirements, one a line) written. A directory without
//!   the marker is a build that did not finish, and is built again.
//! * **Once.** All of this runs holding an exclusive lock on `<target dir>/pyoracle/<hash>.lock`
//!   ([`std::fs::File::lock`], an OS file lock that ends with the process however it ends), so
//!   parallel test threads and processes (`cargo test`, `cargo nextest`) build one environment
//!   and the others wait for it. An existing environment is checked again, once per process,
//!   and rebuilt if the check fails (for example when its base interpreter was upgraded away).
//! * **Errors** are messages that say what is missing and what to install: Python 3, its
//!   `venv` module, or the packages (with pip's own message; the packages come from the
//!   package index, PyPI unless `PIP_INDEX_URL`, `PIP_FIND_LINKS` etc. say otherwise).
//!   Callers should fail the test with them, not skip it.
//!
//! The base interpreter is `python3` (`python` on Windows) from `PATH`, or the program named by
//! the environment variable `PYORACLE_PYTHON`.

use std::collections::HashMap;
use std::fs::{self, File};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::{Mutex, OnceLock};

/// Written into a finished environment, last.
const MARKER: &str = "pyoracle.txt";

/// Bumped when the layout or the build steps change, so old environments are not reused.
const LAYOUT: &str = "pyoracle 1";

/// The Python interpreter (an absolute path) of a virtual environment holding
/// `requirements`, e.g. `&["comtrade==0.2.0"]`; created on first use under the target
/// directory and reused afterwards (see the crate docs). An empty list gives a bare
/// environment without pip.
pub fn python(requirements: &[&str]) -> Result<PathBuf, String> {
    let base = std::env::var("PYORACLE_PYTHON")
        .ok()
        .filter(|s| !s.trim().is_empty())
        .unwrap_or_else(|| default_interpreter().to_string());
    python_in(&target_dir().join("pyoracle"), &base, requirements)
}

fn default_interpreter() -> &'static str {
    if cfg!(windows) {
        "python"
    } else {
        "python3"
    }
}

/// `CARGO_TARGET_DIR` if absolute, else the nearest ancestor of the running executable with
/// cargo's `CACHEDIR.TAG` (test executables live in `<target>/<profile>/deps/`), else the
/// temporary directory.
pub fn target_dir() -> PathBuf {
    if let Some(dir) = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .filter(|p| p.is_absolute())
    {
        return dir;
    }
    std::env::current_exe()
        .ok()
        .and_then(|exe| {
            exe.ancestors()
                .skip(1)
                .find(|d| d.join("CACHEDIR.TAG").is_file())
                .map(Path::to_path_buf)
        })
        .unwrap_or_else(std::env::temp_dir)
}

/// The environment for `requirements` built from `base` under `root`.
fn python_in(root: &Path, base: &str, requirements: &[&str]) -> Result<PathBuf, String> {
    let reqs = normalise(requirements)?;
    let key = format!("{:016x}", fnv1a(&hash_input(base, &reqs)));
    let dir = root.join(&key);
    let py = venv_python(&dir);

    // Checked already by this process.
    static CHECKED: OnceLock<Mutex<HashMap<PathBuf, PathBuf>>> = OnceLock::new();
    let checked = CHECKED.get_or_init(Default::default);
    if let Some(p) = checked.lock().unwrap_or_else(|e| e.into_inner()).get(&dir) {
        return Ok(p.clone());
    }

    fs::create_dir_all(root)
        .map_err(|e| format!("pyoracle: cannot create {}: {e}", root.display()))?;
    let lock_path = root.join(format!("{key}.lock"));
    let lock = File::options()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&lock_path)
        .map_err(|e| format!("pyoracle: cannot open {}: {e}", lock_path.display()))?;
    lock.lock()
        .map_err(|e| format!("pyoracle: cannot lock {}: {e}", lock_path.display()))?;

    if !(dir.join(MARKER).is_file() && check(&py, &reqs).is_ok()) {
        if dir.exists() {
            fs::remove_dir_all(&dir)
                .map_err(|e| format!("pyoracle: cannot remove {}: {e}", dir.display()))?;
        }
        build(base, &dir, &py, &reqs)?;
        check(&py, &reqs).map_err(|e| {
            format!(
                "pyoracle: after installing {} into {}, the check failed: {e}",
                show(&reqs),
                dir.display()
            )
        })?;
        let list: String = reqs.iter().map(|r| format!("{r}\n")).collect();
        fs::write(dir.join(MARKER), list)
            .map_err(|e| format!("pyoracle: cannot write into {}: {e}", dir.display()))?;
    }
    drop(lock);
    checked
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .insert(dir, py.clone());
    Ok(py)
}

/// Trimmed, sorted, without repeats; no empty entries or pip options.
fn normalise(requirements: &[&str]) -> Result<Vec<String>, String> {
    let mut out = Vec::with_capacity(requirements.len());
    for r in requirements {
        let r = r.trim();
        if r.is_empty() || r.starts_with('-') {
            return Err(format!(
                "pyoracle: {r:?} is not a requirement (expected e.g. \"comtrade==0.2.0\")"
            ));
        }
        out.push(r.to_string());
    }
    out.sort();
    out.dedup();
    Ok(out)
}

fn hash_input(base: &str, reqs: &[String]) -> String {
    let mut s = format!("{LAYOUT}\n{base}\n");
    for r in reqs {
        s.push_str(r);
        s.push('\n');
    }
    s
}

/// 64-bit FNV-1a: stable across Rust releases and platforms, unlike `DefaultHasher`.
fn fnv1a(s: &str) -> u64 {
    s.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

fn venv_python(dir: &Path) -> PathBuf {
    if cfg!(windows) {
        dir.join("Scripts").join("python.exe")
    } else {
        dir.join("bin").join("python")
    }
}

fn show(reqs: &[String]) -> String {
    if reqs.is_empty() {
        "no packages".into()
    } else {
        reqs.join(" ")
    }
}

/// The last `n` lines of a process's output.
fn tail(bytes: &[u8], n: usize) -> String {
    let text = String::from_utf8_lossy(bytes);
    let lines: Vec<&str> = text.trim_end().lines().collect();
    lines[lines.len().saturating_sub(n)..].join("\n")
}

fn build(base: &str, dir: &Path, py: &Path, reqs: &[String]) -> Result<(), String> {
    let needs = format!(
        "it is needed for a Python environment with {} (tests that check against a Python package)",
        show(reqs)
    );
    eprintln!(
        "pyoracle: creating a Python environment with {} in {}",
        show(reqs),
        dir.display()
    );
    let mut venv = Command::new(base);
    venv.args(["-m", "venv"]);
    if reqs.is_empty() {
        venv.arg("--without-pip");
    }
    match venv.arg(dir).output() {
        Err(e) => {
            return Err(format!(
                "pyoracle: the Python interpreter `{base}` could not be run ({e}); {needs}. \
                 Install Python 3 with its venv module (Debian/Ubuntu: `apt-get install python3 \
                 python3-venv`), or set PYORACLE_PYTHON to an interpreter."
            ))
        }
        Ok(o) if !o.status.success() => {
            return Err(format!(
                "pyoracle: `{base} -m venv {}` failed; {needs}. Python's venv module (with \
                 ensurepip) is probably missing: install it (Debian/Ubuntu: `apt-get install \
                 python3-venv`).\n{}",
                dir.display(),
                tail(&o.stderr, 20)
            ))
        }
        Ok(_) => {}
    }
    if reqs.is_empty() {
        return Ok(());
    }
    let pip = Command::new(py)
        .args([
            "-m",
            "pip",
            "install",
            "--disable-pip-version-check",
            "--no-input",
        ])
        .args(reqs)
        .output()
        .map_err(|e| format!("pyoracle: {} could not be run: {e}", py.display()))?;
    if !pip.status.success() {
        return Err(format!(
            "pyoracle: pip could not install {} into {}. The packages come from the Python \
             package index (PyPI, or what PIP_INDEX_URL / PIP_FIND_LINKS name): check that it \
             can be reached. pip said:\n{}",
            show(reqs),
            dir.display(),
            tail(&pip.stderr, 30)
        ));
    }
    Ok(())
}

/// The distribution name of a requirement and the version it pins with `==` (empty if it
/// pins none, or the name if the requirement is a URL or path).
fn pin(req: &str) -> (String, String) {
    let name_end = req
        .find(|c: char| !(c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-')))
        .unwrap_or(req.len());
    let name = &req[..name_end];
    let mut rest = req[name_end..].trim_start();
    if rest.starts_with('[') {
        rest = rest.find(']').map_or("", |i| rest[i + 1..].trim_start());
    }
    let version = rest
        .strip_prefix("==")
        .map(str::trim)
        .filter(|v| !v.is_empty() && !v.contains(['*', ',', ';', ' ', '=']))
        .unwrap_or("");
    (name.to_string(), version.to_string())
}

/// Ask the environment's interpreter whether every requirement is installed (and at its
/// pinned version).
fn check(py: &Path, reqs: &[String]) -> Result<(), String> {
    const SCRIPT: &str = r#"
import sys
from importlib.metadata import version, PackageNotFoundError

def norm(v):
    parts = v.lower().split(".")
    while len(parts) > 1 and parts[-1] == "0":
        parts.pop()
    return ".".join(parts)

bad = []
args = sys.argv[1:]
for name, want in zip(args[::2], args[1::2]):
    try:
        got = version(name)
    except PackageNotFoundError:
        bad.append(name + " is not installed")
        continue
    if want and norm(got) != norm(want):
        bad.append(name + " is " + got + ", not " + want)
if bad:
    sys.exit("; ".join(bad))
"#;
    let mut cmd = Command::new(py);
    cmd.args(["-I", "-c", SCRIPT]);
    for r in reqs {
        let (name, version) = pin(r);
        if !name.is_empty() {
            cmd.args([name, version]);
        }
    }
    let out = cmd
        .output()
        .map_err(|e| format!("{} could not be run: {e}", py.display()))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(tail(&out.stderr, 10))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a_reference_values() {
        assert_eq!(fnv1a(""), 0xcbf29ce484222325);
        assert_eq!(fnv1a("a"), 0xaf63dc4c8601ec8c);
        assert_eq!(fnv1a("foobar"), 0x85944171f73967e8);
    }

    #[test]
    fn requirement_lists_are_normalised() {
        let a = normalise(&["b==1", " a ", "b==1"]).unwrap();
        assert_eq!(a, ["a", "b==1"]);
        let b = normalise(&["a", "b==1"]).unwrap();
        assert_eq!(hash_input("python3", &a), hash_input("python3", &b));
        assert_ne!(hash_input("python3", &a), hash_input("python3.12", &a));
        assert!(normalise(&[""]).is_err());
        assert!(normalise(&["--index-url=x"]).is_err());
    }

    #[test]
    fn pins() {
        let p = |r: &str| {
            let (n, v) = pin(r);
            (n, v)
        };
        assert_eq!(p("comtrade==0.2.0"), ("comtrade".into(), "0.2.0".into()));
        assert_eq!(
            p("pandapower == 2.14.6"),
            ("pandapower".into(), "2.14.6".into())
        );
        assert_eq!(p("andes[dev]==1.9.3"), ("andes".into(), "1.9.3".into()));
        assert_eq!(p("numpy>=1.26"), ("numpy".into(), String::new()));
        assert_eq!(p("numpy==1.*"), ("numpy".into(), String::new()));
        assert_eq!(p("numpy==1.26,!=1.26.1"), ("numpy".into(), String::new()));
        assert_eq!(p("scipy"), ("scipy".into(), String::new()));
        assert_eq!(p("./wheels/x.whl").0, ".");
    }

    #[test]
    fn target_dir_is_cargos() {
        let dir = target_dir();
        assert!(
            dir.join("CACHEDIR.TAG").is_file() || std::env::var_os("CARGO_TARGET_DIR").is_some(),
            "{}",
            dir.display()
        );
    }

    #[test]
    fn a_missing_interpreter_says_what_to_install() {
        let root = std::env::temp_dir().join(format!("pyoracle-test-{}", std::process::id()));
        let e = python_in(&root, "pyoracle-no-such-python", &["comtrade==0.2.0"]).unwrap_err();
        let _ = fs::remove_dir_all(&root);
        assert!(
            e.contains("`pyoracle-no-such-python` could not be run"),
            "{e}"
        );
        assert!(e.contains("Install Python 3"), "{e}");
        assert!(e.contains("comtrade==0.2.0"), "{e}");
    }
}
