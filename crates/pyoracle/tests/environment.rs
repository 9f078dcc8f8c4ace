//! A bare environment (no packages, so no package index is needed) from several threads at
//! once: one is built, every thread gets the same interpreter, and it runs inside it.

use std::process::Command;

#[test]
fn one_environment_for_parallel_callers() {
    let paths: Vec<_> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..4)
            .map(|_| s.spawn(|| pyoracle::python(&[]).unwrap_or_else(|e| panic!("{e}"))))
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert!(paths.windows(2).all(|w| w[0] == w[1]), "{paths:?}");
    let py = &paths[0];
    assert!(py.is_absolute() && py.starts_with(pyoracle::target_dir().join("pyoracle")));
    let env_dir = py.parent().unwrap().parent().unwrap();
    assert!(env_dir.join("pyoracle.txt").is_file());
    let out = Command::new(py)
        .args(["-c", "import sys; print(sys.prefix != sys.base_prefix)"])
        .output()
        .unwrap();
    assert!(out.status.success());
    assert_eq!(String::from_utf8_lossy(&out.stdout).trim(), "True");
    // Asked again: the same environment, not rebuilt.
    assert_eq!(&pyoracle::python(&[]).unwrap(), py);
}
