//! Every subcommand has its own one-line description, and the README's command table lists
//! every subcommand.

mod common;

use common::*;

/// `(name, first line of its description)` from `gfmswing --help`.
fn commands() -> Vec<(String, String)> {
    let out = ok(bin().arg("--help").output().unwrap());
    out.lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter(|l| !l.starts_with("   "))
        .filter_map(|l| {
            let l = l.trim();
            let (name, about) = l.split_once(' ')?;
            Some((name.to_string(), about.trim().to_string()))
        })
        .filter(|(n, _)| n != "help")
        .collect()
}

#[test]
fn every_subcommand_has_its_own_description() {
    let cmds = commands();
    let names: Vec<&str> = cmds.iter().map(|(n, _)| n.as_str()).collect();
    for want in [
        "reproduce",
        "theory",
        "run",
        "replay",
        "sweep",
        "merge",
        "map",
        "margin",
    ] {
        assert!(
            names.contains(&want),
            "{want} missing from --help: {names:?}"
        );
    }
    for (i, (n, about)) in cmds.iter().enumerate() {
        assert!(!about.is_empty(), "{n} has no description");
        assert!(
            about.len() <= 90,
            "{n}: the one-line description is too long: {about}"
        );
        for (m, other) in &cmds[i + 1..] {
            assert_ne!(about, other, "{n} and {m} share a description");
        }
        // The subcommand's own --help opens with the same sentence.
        let own = ok(bin().args([n.as_str(), "--help"]).output().unwrap());
        assert!(
            own.starts_with(about.trim_end_matches('.').trim_end_matches("...")),
            "{n} --help starts {:?}, the list says {about:?}",
            own.lines().next()
        );
    }
    let theory = &cmds.iter().find(|(n, _)| n == "theory").unwrap().1;
    assert!(theory.contains("Closed-form"), "{theory}");
    let reproduce = &cmds.iter().find(|(n, _)| n == "reproduce").unwrap().1;
    assert!(reproduce.contains("paper's Section V"), "{reproduce}");
}

#[test]
fn readme_lists_every_subcommand() {
    let readme = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../README.md"),
    )
    .unwrap();
    for (n, _) in commands() {
        assert!(
            readme.contains(&format!("`gfmswing {n}")),
            "README's command table does not list `gfmswing {n}`"
        );
    }
}

#[test]
fn choices_are_checked_by_the_parser() {
    for args in [
        &["run", "x.toml", "--out", "o", "--fidelity", "quasi"][..],
        &["reproduce", "--fidelity", "all"],
        &["run", "x.toml", "--out", "o", "--scheme", "fancy"],
        &[
            "margin",
            "x.toml",
            "--param",
            "controls.h_s",
            "--criterion",
            "maybe",
        ],
    ] {
        let o = bin().args(args).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("possible values"), "{args:?}: {err}");
    }
}
