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

/// A small network study (Kundur, 4 points of 2 s) in its own `networks-*.toml` file.
fn network_study(dir: &Path) {
    let base =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/networks/kundur-gfm-relays.toml");
    std::fs::create_dir_all(dir).unwrap();
    std::fs::write(
        dir.join("networks-tiny.toml"),
        format!(
            "base = {:?}\nset = [\"solver.t_end_s=2\"]\n\
             [[axes]]\nkind = 'list'\nfield = 'network.gfm_count'\nvalues = [0, 2]\n\
             [[axes]]\nkind = 'list'\nfield = 'network.gfm.*.limiter.kind'\nvalues = ['none', 'variable']\n",
            base.display().to_string()
        ),
    )
    .unwrap();
}

#[test]
fn reduced_reproduction_has_every_section() {
    let d = tempfile::tempdir().unwrap();
    let nets = d.path().join("nets");
    network_study(&nets);
    let mut o = opts(cases());
    o.networks_dir = Some(nets);
    let rep = reproduce_and_write(&o, OUTPUTS, &d.path().join("rep"), NO_PROGRESS).unwrap();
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
    // The network study: its three statements judged, its section with the showcase's
    // one-line diagram, its entry in reproduction.json.
    assert_eq!(rep.networks.len(), 1);
    let ids: Vec<&str> = rep.network_claims.iter().map(|c| c.id).collect();
    assert_eq!(ids, ["N-1", "N-2", "N-3"]);
    assert!(rep.network_claims.iter().all(|c| !c.numbers.is_empty()));
    let sc = rep.networks[0].showcase.as_ref().expect("a showcase point");
    assert!(sc.result.is_ok());
    let net = &html[html.find("id=\"networks\"").expect("networks section")..];
    assert!(net.contains("networks-tiny") && net.contains("N-3"));
    assert!(net.contains("<svg"), "the one-line diagram is inline");
    let j: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(d.path().join("rep/reproduction.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(j["networks"][0]["points"], 4);
    assert_eq!(j["networks"][0]["claims"].as_array().unwrap().len(), 3);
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

/// `--networks` on a folder without network studies is refused before anything runs.
#[test]
fn networks_without_studies_is_refused() {
    let d = tempfile::tempdir().unwrap();
    let mut o = opts(cases());
    o.networks_dir = Some(d.path().to_path_buf());
    let out = d.path().join("rep");
    let e = reproduce_and_write(&o, OUTPUTS, &out, NO_PROGRESS).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert!(e.to_string().contains("networks-*.toml"), "{e}");
    assert!(!out.exists(), "nothing written");
}
