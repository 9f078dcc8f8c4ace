//! End-to-end tests of `gfmswing run` on the paper's case files.

mod common;

use common::*;

#[test]
fn every_paper_case_file_exists_and_validates() {
    let names = [
        "case-a-none",
        "case-a-variable",
        "case-a-adaptive",
        "case-b-none",
        "case-b-variable",
        "case-b-adaptive",
        "case-c1",
        "case-c2",
        "case-c3",
        "case-d",
        "case-e1-none",
        "case-e1-variable",
        "case-e1-adaptive",
        "case-e2-none",
        "case-e2-variable",
        "case-e2-adaptive",
    ];
    for n in names {
        let p = case(&format!("{n}.toml"));
        gfmswing_study::scenario::Scenario::load(&p, &[]).unwrap_or_else(|e| panic!("{n}: {e}"));
    }
    let on_disk = std::fs::read_dir(case("")).unwrap().count();
    assert_eq!(
        on_disk,
        names.len(),
        "cases/paper holds exactly the paper's cases"
    );
}

#[test]
fn run_case_a_writes_outputs_and_summary() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("a");
    let st = bin()
        .arg("run")
        .arg(case("case-a-variable.toml"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    for f in [
        "trace.csv",
        "trace.parquet",
        "events.csv",
        "summary.json",
        "delta.svg",
        "delta.png",
        "phase.svg",
        "phase.png",
        "rx.svg",
        "rx.png",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let csv = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    assert!(
        csv.starts_with("t_s,delta_deg,omega_pu,p_pu,i_pu,r_pu,x_pu,vi_r_pu,vi_x_pu,"),
        "{}",
        &csv[..100]
    );
    assert_eq!(
        std::fs::read_to_string(out.join("events.csv"))
            .unwrap()
            .lines()
            .next(),
        Some("t_s,element,event")
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["stable"], true);
    assert_eq!(s["pole_slips"], 0);
    assert!((s["delta0_deg"].as_f64().unwrap() - 27.93).abs() < 0.005);
    // A −1.59 rad jump from 27.93° lands at 119.03°, the largest δ of the swing.
    assert!(
        (s["max_delta_deg"].as_f64().unwrap() - (27.928966 + 1.59f64.to_degrees())).abs() < 1e-3
    );
    assert_eq!(
        s["scenario"]["controls"]["h_s"], 7.0,
        "resolved scenario included"
    );
    assert_eq!(
        s["scenario"]["relay"]["zone2"]["delay_s"], 0.5,
        "defaults written out"
    );
    for k in [
        "entered_outer",
        "entered_middle",
        "entered_inner",
        "psb",
        "ost",
        "zone_trips",
        "first_trip_s",
        "verdict",
    ] {
        assert!(s["relay"].get(k).is_some(), "relay.{k} missing");
    }
}

#[test]
fn same_input_same_bytes() {
    let d = tempfile::tempdir().unwrap();
    let run = |o: &str| {
        let out = d.path().join(o);
        let st = bin()
            .arg("run")
            .arg(case("case-b-adaptive.toml"))
            .arg("--out")
            .arg(&out)
            .args(["--set", "outputs.plots=false"])
            .output()
            .unwrap();
        assert!(st.status.success());
        ["trace.csv", "trace.parquet", "events.csv"].map(|f| std::fs::read(out.join(f)).unwrap())
    };
    assert_eq!(run("x"), run("y"));
}

#[test]
fn bad_scenario_exits_2_and_leaves_output_untouched() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("keep.txt"), "earlier result").unwrap();
    let sc = d.path().join("bad.toml");
    for (text, sets, needle) in [
        (
            "[controls]\nh_s = 0\n",
            vec![],
            "bad.toml:2:7: field `controls.h_s`",
        ),
        (
            "[[events]]\nkind = 'fault'\nt_s = 1\n",
            vec![],
            "events.0.duration_s",
        ),
        ("[limiter]\ni_max_pu = 0.8\n", vec![], "limiter.i_max_pu"),
        (
            "",
            vec!["--set", "controls.p0_pu=1.5"],
            "no stable pre-disturbance equilibrium",
        ),
        (
            "",
            vec!["--set", "nonsense.x=1"],
            "unknown field `nonsense.x`",
        ),
        ("[solver\n", vec![], "TOML syntax error"),
    ] {
        std::fs::write(&sc, text).unwrap();
        let st = bin()
            .arg("run")
            .arg(&sc)
            .arg("--out")
            .arg(&out)
            .args(&sets)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&st.stderr);
        assert_eq!(st.status.code(), Some(2), "{text}: {err}");
        assert!(err.contains(needle), "{err}");
        let names: Vec<_> = std::fs::read_dir(&out)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(
            names,
            vec![std::ffi::OsString::from("keep.txt")],
            "nothing written"
        );
    }
}

/// `waveforms.parquet` holds bus-B three-phase voltages and currents rebuilt from the trace:
/// balanced (va + vb + vc = 0), with the RMS of the phasor magnitude in the trace, and on the
/// waveform sample grid; `outputs.waveforms = false` writes none, `waveforms_csv` adds the CSV.
#[test]
fn waveforms_are_written_and_are_the_trace_in_three_phases() {
    use gfmswing_store::TableIo;
    use gfmswing_study::table::{Column, Table};
    let d = tempfile::tempdir().unwrap();
    for (fidelity, spc) in [("phasor", 40u32), ("emt", 20)] {
        let out = d.path().join(fidelity);
        ok(bin()
            .arg("run")
            .arg(case("case-a-none.toml"))
            .args(["--out"])
            .arg(&out)
            .args([
                "--fidelity",
                fidelity,
                "--set",
                "solver.t_end_s=0.5",
                "--set",
                "events.0.t_s=0.3",
            ])
            .args([
                "--set",
                "outputs.plots=false",
                "--set",
                "outputs.waveforms_csv=true",
            ])
            .args([
                "--set",
                &format!("outputs.waveform_samples_per_cycle={spc}"),
            ])
            .output()
            .unwrap());
        let w = Table::from_parquet(std::fs::read(out.join("waveforms.parquet")).unwrap()).unwrap();
        let names: Vec<&str> = w.columns.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(
            names,
            ["t_s", "va_pu", "vb_pu", "vc_pu", "ia_pu", "ib_pu", "ic_pu"]
        );
        assert!(out.join("waveforms.csv").exists());
        let col = |n: &str| match w.column(n) {
            Some(Column::F64(v)) => v.clone(),
            other => panic!("{n}: {other:?}"),
        };
        let (t, va, vb, vc, ia) = (
            col("t_s"),
            col("va_pu"),
            col("vb_pu"),
            col("vc_pu"),
            col("ia_pu"),
        );
        let dt = 1.0 / (50.0 * spc as f64);
        assert!(
            t.windows(2).all(|p| (p[1] - p[0] - dt).abs() < 1e-9),
            "uniform at {spc}/cycle"
        );
        assert!((t.last().unwrap() - 0.5).abs() <= dt, "spans the run");
        for k in 0..t.len() {
            assert!(
                (va[k] + vb[k] + vc[k]).abs() < 1e-9,
                "balanced at {} s",
                t[k]
            );
        }
        // Before the event the system sits at its equilibrium: the RMS over one cycle is the
        // trace's |V_B| and |I|.
        let trace = Table::from_parquet(std::fs::read(out.join("trace.parquet")).unwrap()).unwrap();
        let tcol = |n: &str| match trace.column(n) {
            Some(Column::F64(v)) => v[0],
            other => panic!("{n}: {other:?}"),
        };
        let vb_mag = tcol("vb_re_pu").hypot(tcol("vb_im_pu"));
        let i_mag = tcol("i_pu");
        let n = spc as usize;
        let rms = |x: &[f64]| (x[..n].iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt();
        assert!(
            (rms(&va) - vb_mag).abs() < 1e-6 * vb_mag,
            "{fidelity}: V rms {} vs |V_B| {vb_mag}",
            rms(&va)
        );
        assert!(
            (rms(&ia) - i_mag).abs() < 1e-6 * i_mag,
            "{fidelity}: I rms {} vs |I| {i_mag}",
            rms(&ia)
        );
    }
    let out = d.path().join("none");
    ok(bin()
        .arg("run")
        .arg(case("case-a-none.toml"))
        .arg("--out")
        .arg(&out)
        .args(["--set", "solver.t_end_s=0.5", "--set", "events.0.t_s=0.3"])
        .args([
            "--set",
            "outputs.plots=false",
            "--set",
            "outputs.waveforms=false",
        ])
        .output()
        .unwrap());
    assert!(!out.join("waveforms.parquet").exists());
    assert!(out.join("summary.json").exists());
}
