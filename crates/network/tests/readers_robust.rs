//! No input makes a reader (or the power flow after it) panic: the shipped files and an
//! inline TOML network, truncated, with lines deleted or repeated, and with characters
//! replaced by ones that matter to the formats (digits, signs, separators, quotes, `/`,
//! `%`, `;`, `[`, `]`, `Q`, `0`, newlines). Every result is a network or an error.

use std::path::Path;

use gfmswing_network::{dyr, inline, matpower, raw, solve, NetworkError, Options, Read};
use proptest::prelude::*;

fn shipped(name: &str) -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../cases/networks")
            .join(name),
    )
    .unwrap()
}

const TOML: &str = r#"
[network]
sbase_mva = 100.0
[[network.bus]]
number = 1
type = "slack"
[[network.bus]]
number = 2
type = "pv"
[[network.gen]]
bus = 1
[[network.gen]]
bus = 2
p_mw = 20.0
q_max_mvar = 5.0
[[network.load]]
bus = 2
p_mw = 50.0
[[network.branch]]
from = 1
to = 2
x_pu = 0.1
tap = 1.02
"#;

#[derive(Debug, Clone)]
enum Mutation {
    Truncate(usize),
    DeleteLine(usize),
    RepeatLine(usize),
    Replace(usize, char),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let chars = prop::sample::select(vec![
        '0', '1', '9', '-', '.', 'e', ',', ' ', '\'', '"', '/', '%', ';', '[', ']', '{', '}', 'Q',
        '\n', '=', '@', 'é',
    ]);
    prop_oneof![
        any::<usize>().prop_map(Mutation::Truncate),
        any::<usize>().prop_map(Mutation::DeleteLine),
        any::<usize>().prop_map(Mutation::RepeatLine),
        (any::<usize>(), chars).prop_map(|(i, c)| Mutation::Replace(i, c)),
    ]
}

fn apply(text: &str, muts: &[Mutation]) -> String {
    let mut s = text.to_string();
    for m in muts {
        match *m {
            Mutation::Truncate(i) => {
                let cut = s
                    .char_indices()
                    .nth(i % (s.chars().count() + 1))
                    .map_or(s.len(), |(b, _)| b);
                s.truncate(cut);
            }
            Mutation::DeleteLine(i) | Mutation::RepeatLine(i) => {
                let mut lines: Vec<&str> = s.lines().collect();
                if lines.is_empty() {
                    continue;
                }
                let k = i % lines.len();
                if matches!(m, Mutation::DeleteLine(_)) {
                    lines.remove(k);
                } else {
                    lines.insert(k, lines[k]);
                }
                s = lines.join("\n");
            }
            Mutation::Replace(i, c) => {
                let n = s.chars().count();
                if n == 0 {
                    continue;
                }
                let k = i % n;
                s = s
                    .chars()
                    .enumerate()
                    .map(|(j, x)| if j == k { c } else { x })
                    .collect();
            }
        }
    }
    s
}

/// A read network's power flow runs to a solution or an error (a few iterations).
fn solve_or_fail(r: Result<Read, NetworkError>) {
    if let Ok(r) = r {
        let _ = solve(
            &r.network,
            &Options {
                max_iterations: 8,
                ..Options::default()
            },
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    #[test]
    fn raw_v33_mutated(muts in prop::collection::vec(mutation(), 1..6)) {
        solve_or_fail(raw::parse(&apply(&shipped("ieee14_v33.raw"), &muts), "m.raw"));
    }

    #[test]
    fn raw_v35_mutated(muts in prop::collection::vec(mutation(), 1..6)) {
        solve_or_fail(raw::parse(&apply(&shipped("ieee14_v35.raw"), &muts), "m.raw"));
    }

    #[test]
    fn matpower_mutated(muts in prop::collection::vec(mutation(), 1..6)) {
        solve_or_fail(matpower::parse(&apply(&shipped("case14.m"), &muts), "m.m"));
    }

    #[test]
    fn dyr_mutated(muts in prop::collection::vec(mutation(), 1..6)) {
        let net = raw::parse(&shipped("ieee14_v33.raw"), "x.raw").unwrap().network;
        if let Ok(d) = dyr::parse(&apply(&shipped("ieee14.dyr"), &muts), "m.dyr") {
            let _ = d.refuse_unsupported();
            let _ = d.classical_machines(&net);
        }
    }

    #[test]
    fn toml_mutated(muts in prop::collection::vec(mutation(), 1..6)) {
        solve_or_fail(inline::parse(&apply(TOML, &muts), "m.toml"));
    }

    #[test]
    fn arbitrary_text(text in "\\PC{0,400}") {
        solve_or_fail(raw::parse(&text, "a.raw"));
        solve_or_fail(matpower::parse(&text, "a.m"));
        solve_or_fail(inline::parse(&text, "a.toml"));
        let _ = dyr::parse(&text, "a.dyr");
    }
}

/// Every truncation of the small files, at every line.
#[test]
fn every_line_truncation() {
    for (name, parse) in [
        (
            "ieee14_v33.raw",
            raw::parse as fn(&str, &str) -> Result<Read, NetworkError>,
        ),
        ("ieee14_v35.raw", raw::parse),
        ("case14.m", matpower::parse),
    ] {
        let text = shipped(name);
        let lines: Vec<&str> = text.lines().collect();
        for k in 0..lines.len() {
            solve_or_fail(parse(&lines[..k].join("\n"), name));
        }
    }
}
