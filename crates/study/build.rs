//! The program version with the git commit when built from a checkout: `GFMSWING_VERSION` is
//! `0.1.0 (git 1a2b3c4)`, or `0.1.0` without git (a crate tarball, no `git` program).
//! Rebuilt when the checkout's HEAD or the branch it names moves.

use std::path::Path;
use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    if !out.status.success() {
        return None;
    }
    let s = String::from_utf8(out.stdout).ok()?.trim().to_string();
    (!s.is_empty()).then_some(s)
}

fn watch(path: &str) {
    // Cargo treats a missing file as always changed: watch only files that exist.
    if Path::new(path).exists() {
        println!("cargo:rerun-if-changed={path}");
    }
}

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    let version = env!("CARGO_PKG_VERSION");
    let full = match git(&["rev-parse", "--short=7", "HEAD"]) {
        Some(commit) => {
            // `--git-path` resolves worktrees (whose HEAD is not under `.git/`).
            for p in ["HEAD", "packed-refs"] {
                if let Some(path) = git(&["rev-parse", "--git-path", p]) {
                    watch(&path);
                }
            }
            if let Some(r) = git(&["rev-parse", "--symbolic-full-name", "HEAD"]) {
                if let Some(path) = git(&["rev-parse", "--git-path", &r]) {
                    watch(&path);
                }
            }
            format!("{version} (git {commit})")
        }
        None => version.to_string(),
    };
    println!("cargo:rustc-env=GFMSWING_VERSION={full}");
}
