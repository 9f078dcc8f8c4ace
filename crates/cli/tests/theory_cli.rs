//! End-to-end tests of `gfmswing theory`: outputs, and bad input → exit 2, nothing written.

mod common;

use common::*;

#[test]
fn theory_writes_every_output() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("th");
    let st = bin().args(["theory", "--out"]).arg(&out).output().unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    for f in [
        "trajectory.csv",
        "critical.json",
        "pdelta.csv",
        "rx.svg",
        "rx.png",
        "pdelta.svg",
        "pdelta.png",
        "limiters.csv",
        "rx_limiters.svg",
        "rx_limiters.png",
    ] {
        let m = std::fs::metadata(out.join(f)).unwrap_or_else(|_| panic!("{f} missing"));
        assert!(m.len() > 1000, "{f} is too small");
    }
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    assert_eq!(
        csv.lines().next(),
        Some("strategy,delta_deg,i_pu,r_pu,x_pu")
    );
    let svg = std::fs::read_to_string(out.join("rx.svg")).unwrap();
    assert!(svg.contains("R (pu)") && svg.contains("X (pu)") && svg.contains("adaptive VI"));
    let svg = std::fs::read_to_string(out.join("rx_limiters.svg")).unwrap();
    assert!(svg.contains("q-priority saturation") && svg.contains("hybrid VI + saturation"));
}

#[test]
fn bad_system_file_exits_2_and_writes_nothing() {
    let d = tempfile::tempdir().unwrap();
    let sys = d.path().join("sys.toml");
    let out = d.path().join("out");
    for (text, needle) in [
        (
            "[limiter]\ni_th_pu = 1.0\ni_max_pu = 0.9\n",
            "limiter.i_max_pu",
        ),
        ("[system]\nz_line_pu = -0.6\n", "allowed: (0, 100] pu"),
        ("[system]\nz_line_pu = nan\n", "system.z_line_pu"),
        (
            "[system]\nzline_pu = 0.6\n",
            "unknown field `system.zline_pu`",
        ),
    ] {
        std::fs::write(&sys, text).unwrap();
        let st = bin()
            .args(["theory", "--out"])
            .arg(&out)
            .arg("--system")
            .arg(&sys)
            .output()
            .unwrap();
        assert_eq!(st.status.code(), Some(2), "{text}");
        let err = String::from_utf8_lossy(&st.stderr);
        assert!(err.contains("sys.toml:") && err.contains(needle), "{err}");
        assert!(!out.exists(), "nothing may be written on bad input");
    }
    let st = bin()
        .args(["theory", "--out"])
        .arg(&out)
        .arg("--relay")
        .arg(d.path().join("missing.toml"))
        .output()
        .unwrap();
    assert_eq!(st.status.code(), Some(2));
}

/// A grid so weak that the current never reaches the limiter's threshold has no activation
/// angle: the console says so in words and critical.json holds null, never "NaN".
#[test]
fn a_system_without_an_activation_angle_says_none_not_nan() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("th");
    let st = bin()
        .args(["theory", "--set", "system.v_grid_pu=0.01", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&st.stdout);
    let stderr = String::from_utf8_lossy(&st.stderr);
    assert!(st.status.success(), "{stderr}");
    let said = format!("{stdout}{stderr}");
    assert!(
        said.contains("δ_th = none (no δ at which |I| crosses I_th)"),
        "{said}"
    );
    assert!(!said.contains("NaN"), "{said}");
    let c: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("critical.json")).unwrap()).unwrap();
    assert!(c["delta_th_deg"].is_null(), "{c}");
}
