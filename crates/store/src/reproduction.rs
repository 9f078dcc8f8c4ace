//! The reproduction's files: each run's folder `<out>/<case>/<fidelity>/` and
//! `reproduction.json` (every summary, the margins, the claims and the scheme comparison).

use std::path::Path;

use gfmswing_study::reproduce::{Done, Reproduction};

use crate::{write_json, StoreError};

/// The folder of one run of the reproduction.
pub fn run_dir(out: &Path, d: &Done) -> std::path::PathBuf {
    out.join(&d.case).join(d.fidelity.name())
}

/// Write `reproduction.json` into `out`.
pub fn write_reproduction_json(rep: &Reproduction, out: &Path) -> Result<(), StoreError> {
    crate::ensure_dir(out)?;
    write_json(&out.join("reproduction.json"), &rep.to_json())
}
