//! The reproduction end to end (reduced: phasor model, no margins): every run's folder,
//! reproduction.json and a self-contained page whose text is escaped.

use std::path::{Path, PathBuf};

use gfmswing::commands::{reproduce_and_write, ReproduceOutputs};
use gfmswing_report::html::{render, SECTIONS};
use gfmswing_study::reproduce::Options;
use gfmswing_study::{Fidelity, NO_PROGRESS};

fn cases() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/paper")
}

fn opts(cases_dir: PathBuf) -> Options {
    Options {
        cases_dir: Some(cases_dir),
        fidelities: vec![Fidelity::Phasor],
        margins: false,
        maps_dir: None,
        networks_dir: None,
    }
}

const OUTPUTS: ReproduceOutputs = ReproduceOutputs {
    case_plots: false,
    csv: false,
    trace_interval_s: Some(gfmswing::commands::REPRODUCE_TRACE_INTERVAL_S),
};

#[test]
fn reduced_reproduction_has_every_section() {
    let d = tempfile::tempdir().unwrap();
    let rep =
        reproduce_and_write(&opts(cases()), OUTPUTS, &d.path().join("rep"), NO_PROGRESS).unwrap();
    assert_eq!(
        rep.runs.len(),
        16 + 9,
        "16 case files and Case C's one-strategy reading"
    );
    assert!(rep.runs.iter().all(|r| r.result.is_ok()));
    let html = render(&rep, &[Fidelity::Phasor]).unwrap();
    assert_eq!(
        std::fs::read_to_string(d.path().join("rep/index.html")).unwrap(),
        html
    );
    for (id, title) in SECTIONS {
        assert!(
            html.contains(&format!("id=\"{id}\"")),
            "section {id} missing"
        );
        assert!(html.contains(title), "title of {id} missing");
    }
    assert!(html.contains("id=\"assumptions\""));
    // Self-contained: one inline script (the interactive plots), no linked resources (SVG's
    // xmlns URI is a name, not a fetch).
    assert_eq!(html.matches("<script>").count(), 1, "one inline script");
    assert!(html.matches("<canvas").count() >= 40, "interactive plots");
    for bad in [
        "<script src",
        "<link",
        "@import",
        "src=\"http",
        "href=\"http",
        "url(http",
    ] {
        assert!(!html.contains(bad), "report contains {bad}");
    }
    // Static figures (the overlays, 5 comparisons × 3, and the theory figures) are inline SVG.
    assert!(html.matches("<svg").count() >= 20, "figures are inline SVG");
    // Each case's outputs are written.
    assert!(d
        .path()
        .join("rep/case-a-none/phasor/summary.json")
        .exists());
    assert!(d.path().join("rep/reproduction.json").exists());
    // Overlays of the paper's comparisons, as files.
    for stem in ["case-a", "case-b", "case-c", "case-e1", "case-e2"] {
        for kind in ["rx", "delta", "phase"] {
            for ext in ["svg", "png"] {
                let f = d
                    .path()
                    .join(format!("rep/overlays/{stem}-phasor-{kind}.{ext}"));
                assert!(f.exists(), "{} missing", f.display());
            }
        }
    }
    // Compact by default: no CSV copies; traces keep the 5-ms rows and both rows of each
    // event instant; the page stays under 2 MB.
    let run = d.path().join("rep/case-b-none/phasor");
    assert!(!run.join("trace.csv").exists());
    let t = gfmswing_store::sweep_dir::read_table(&run.join("trace.parquet")).unwrap();
    let ts = match t.column("t_s") {
        Some(gfmswing_study::table::Column::F64(v)) => v.clone(),
        _ => panic!("no t_s column"),
    };
    let fault = 4.0; // Case B's fault instant: both rows kept.
    assert_eq!(ts.iter().filter(|t| **t == fault).count(), 2);
    for (k, t) in ts.iter().enumerate() {
        let grid = ((t / 0.005) - (t / 0.005).round()).abs() < 1e-6;
        let pair = ts.get(k + 1) == Some(t) || (k > 0 && ts[k - 1] == *t);
        assert!(grid || pair || k + 1 == ts.len(), "row {k} at {t} s");
    }
    let page = std::fs::metadata(d.path().join("rep/index.html"))
        .unwrap()
        .len();
    assert!(page < 2_000_000, "index.html is {page} bytes");
    // Claims are judged from the runs: A-1 holds (all three stable) under the phasor model.
    let a1 = rep.claims.iter().find(|c| c.id == "A-1").unwrap();
    assert_eq!(
        a1.verdicts[0].outcome,
        gfmswing_study::reproduce::Outcome::Reproduced,
        "{:?}",
        a1.verdicts
    );
}

/// Names from files reach the page as text: a case file whose name holds markup and quotes
/// is shown escaped, never interpreted.
#[test]
fn case_names_are_escaped() {
    let d = tempfile::tempdir().unwrap();
    let cases_dir = d.path().join("cases");
    std::fs::create_dir_all(&cases_dir).unwrap();
    let text = std::fs::read_to_string(cases().join("case-a-none.toml")).unwrap();
    let name = "case-x<b onmouseover=\"alert('x')\">&";
    std::fs::write(cases_dir.join(format!("{name}.toml")), text).unwrap();
    let rep = reproduce_and_write(
        &opts(cases_dir),
        OUTPUTS,
        &d.path().join("rep"),
        NO_PROGRESS,
    )
    .unwrap();
    assert_eq!(rep.runs.len(), 1);
    let html = render(&rep, &[Fidelity::Phasor]).unwrap();
    assert!(
        !html.contains("<b onmouseover"),
        "markup from a file name reached the page"
    );
    assert!(
        html.contains("case-x&lt;b onmouseover=&quot;alert(&#39;x&#39;)&quot;&gt;&amp;")
            || html.contains("case-x&lt;b onmouseover=&quot;alert('x')&quot;&gt;&amp;"),
        "the name is shown escaped"
    );
}
