//! Cross-check against the Python `comtrade` package 0.2.0, which the test installs itself
//! into a virtual environment under the target directory (`pyoracle`; it needs `python3`
//! and access to the package index, and fails with what to install if either is missing):
//!
//! 1. records this crate writes — every revision and data format, `.cfg`+`.dat` and `.cff`,
//!    several sampling rates, critical time stamps with a time multiplier, nanosecond time
//!    stamps, missing values, more than 16 status channels — are read by the package with
//!    the same channel metadata, time stamps, sample times and values;
//! 2. records written independently by `tests/python/comtrade_check.py` (the package itself
//!    only reads, so the script writes them with `struct` and text) are read by this crate
//!    with the same metadata and values as the package reads.
//!
//! Values are compared bit for bit: both readers compute `a·x + b` and the sample times with
//! the same floating-point operations.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::process::Command;

use gfmswing_comtrade::*;
use serde_json::Value;

fn script() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python/comtrade_check.py")
}

/// The package the cross-check is written against.
const ORACLE: &str = "comtrade==0.2.0";

/// Run the helper with the environment's interpreter; fail clearly if it cannot be had.
fn python(args: &[&str]) -> String {
    let py = pyoracle::python(&[ORACLE]).unwrap_or_else(|e| panic!("{e}"));
    let out = Command::new(&py)
        .arg(script())
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("run {}: {e}", py.display()));
    assert!(
        out.status.success(),
        "comtrade_check.py {args:?} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("utf-8 JSON")
}

fn f(v: &Value) -> f64 {
    v.as_str()
        .unwrap_or_else(|| panic!("expected a float string, got {v}"))
        .parse()
        .unwrap()
}

fn same(a: f64, b: f64) -> bool {
    (a.is_nan() && b.is_nan()) || a.to_bits() == b.to_bits()
}

/// Our reading of a record on disk.
fn read_ours(path: &Path) -> (Config, Data) {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).unwrap();
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("cff"))
    {
        let c = parse_cff(&name, &bytes, &ReadOptions::default()).unwrap_or_else(|e| panic!("{e}"));
        return (c.cfg, c.data);
    }
    let cfg = parse_cfg(&name, &bytes).unwrap_or_else(|e| panic!("{e}"));
    let dat = path.with_extension("dat");
    let data = parse_dat(
        &cfg,
        &dat.display().to_string(),
        &std::fs::read(&dat).unwrap(),
        &ReadOptions::default(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    (cfg, data)
}

/// Everything the package reports equals what we read.
fn compare(name: &str, cfg: &Config, data: &Data, py: &Value) {
    let ctx = |what: &str| format!("{name}: {what}");
    assert_eq!(
        py["station_name"],
        cfg.station_name,
        "{}",
        ctx("station_name")
    );
    assert_eq!(py["rec_dev_id"], cfg.rec_dev_id, "{}", ctx("rec_dev_id"));
    assert_eq!(py["rev_year"], cfg.revision.year(), "{}", ctx("rev_year"));
    assert_eq!(py["ft"], cfg.format.name(), "{}", ctx("ft"));
    assert_eq!(f(&py["frequency"]), cfg.line_frequency_hz, "{}", ctx("lf"));
    assert_eq!(
        f(&py["timemult"]),
        cfg.time_multiplier,
        "{}",
        ctx("timemult")
    );
    let rates: Vec<(f64, u64)> = py["sample_rates"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| (f(&r[0]), r[1].as_u64().unwrap()))
        .collect();
    let ours: Vec<(f64, u64)> = cfg
        .sample_rates
        .iter()
        .map(|r| (r.rate_hz, r.end_sample))
        .collect();
    assert_eq!(rates, ours, "{}", ctx("samp,endsamp"));
    for (key, t) in [("start", &cfg.start), ("trigger", &cfg.trigger)] {
        let want = [
            i64::from(t.year),
            i64::from(t.month),
            i64::from(t.day),
            i64::from(t.hour),
            i64::from(t.minute),
            i64::from(t.second),
            i64::from(t.nanos / 1000),
        ];
        let got: Vec<i64> = py[key]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_i64().unwrap())
            .collect();
        assert_eq!(got, want, "{}", ctx(key));
    }
    // Python's datetime holds microseconds: nanosecond stamps are truncated there.
    let tol = if cfg.time_base_s() < 1e-6 { 1e-6 } else { 1e-9 };
    assert!(
        (f(&py["trigger_time"]) - cfg.trigger_s()).abs() < tol,
        "{}",
        ctx("trigger time")
    );
    if let Some(info) = &cfg.time_info {
        assert_eq!(py["time_code"], info.time_code, "{}", ctx("time_code"));
        assert_eq!(py["local_code"], info.local_code, "{}", ctx("local_code"));
        assert_eq!(py["tmq_code"], info.tmq_code, "{}", ctx("tmq_code"));
        assert_eq!(
            py["leap_second"],
            info.leap_second.to_string(),
            "{}",
            ctx("leapsec")
        );
    }
    let pa = py["analog_channels"].as_array().unwrap();
    assert_eq!(pa.len(), cfg.analog.len(), "{}", ctx("##A"));
    for (p, c) in pa.iter().zip(&cfg.analog) {
        let cx = ctx(&format!("analog channel {}", c.index));
        assert_eq!(p["n"], c.index, "{cx}");
        assert_eq!(p["name"], c.id, "{cx}");
        assert_eq!(p["ph"], c.phase, "{cx}");
        assert_eq!(p["ccbm"], c.ccbm, "{cx}");
        assert_eq!(p["uu"], c.unit, "{cx}");
        assert_eq!(
            [
                f(&p["a"]),
                f(&p["b"]),
                f(&p["skew"]),
                f(&p["cmin"]),
                f(&p["cmax"])
            ],
            [c.a, c.b, c.skew_us, c.min, c.max],
            "{cx}"
        );
        // comtrade 0.2.0 pads 1991's 10-field lines with "0" (we read primary = secondary = 1, P).
        if cfg.revision >= Revision::R1999 {
            assert_eq!(
                [f(&p["primary"]), f(&p["secondary"])],
                [c.primary, c.secondary],
                "{cx}"
            );
            assert_eq!(p["pors"], c.scaling.letter(), "{cx}");
        }
    }
    let ps = py["status_channels"].as_array().unwrap();
    assert_eq!(ps.len(), cfg.status.len(), "{}", ctx("##D"));
    for (p, c) in ps.iter().zip(&cfg.status) {
        let cx = ctx(&format!("status channel {}", c.index));
        assert_eq!(p["n"], c.index, "{cx}");
        assert_eq!(p["name"], c.id, "{cx}");
        // comtrade 0.2.0 reads 1991's 3-field lines as if they had five.
        if cfg.revision >= Revision::R1999 {
            assert_eq!(p["ph"], c.phase, "{cx}");
            assert_eq!(p["ccbm"], c.ccbm, "{cx}");
            assert_eq!(p["y"], u8::from(c.normal), "{cx}");
        }
    }
    assert_eq!(py["total_samples"], data.len(), "{}", ctx("samples"));
    let times = data.sample_times(cfg, name).unwrap();
    let pt: Vec<f64> = py["time"].as_array().unwrap().iter().map(f).collect();
    assert_eq!(pt.len(), times.len());
    for (k, (a, b)) in pt.iter().zip(&times).enumerate() {
        assert!(
            same(*a, *b),
            "{}: {a} vs {b}",
            ctx(&format!("time of sample {}", k + 1))
        );
    }
    for (c, (pcol, ocol)) in py["analog"]
        .as_array()
        .unwrap()
        .iter()
        .zip(&data.analog)
        .enumerate()
    {
        let pcol = pcol.as_array().unwrap();
        assert_eq!(pcol.len(), ocol.len());
        for (k, (p, o)) in pcol.iter().zip(ocol).enumerate() {
            let p = if p.is_null() { f64::NAN } else { f(p) };
            assert!(
                same(p, *o),
                "{}: python {p}, ours {o}",
                ctx(&format!("analog channel {} sample {}", c + 1, k + 1))
            );
        }
    }
    for (d, (pcol, ocol)) in py["status"]
        .as_array()
        .unwrap()
        .iter()
        .zip(&data.status)
        .enumerate()
    {
        let pcol: Vec<bool> = pcol
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_u64() == Some(1))
            .collect();
        assert_eq!(&pcol, ocol, "{}", ctx(&format!("status channel {}", d + 1)));
    }
}

/// A record to write: three analog channels (one secondary), 18 status channels.
fn record(rev: Revision, format: DataFormat, n: usize) -> (Config, Data) {
    let va: Vec<f64> = (0..n)
        .map(|k| 326_598.6 * (2.0 * PI * 50.0 * k as f64 / 1000.0 + 0.3).cos() + 17.0)
        .collect();
    let ia: Vec<f64> = (0..n)
        .map(|k| 0.94 * (2.0 * PI * 50.0 * k as f64 / 1000.0 - 0.5).cos())
        .collect();
    let mut i_n: Vec<f64> = (0..n).map(|k| ((k * 7919) % 101) as f64 - 50.0).collect();
    let missing_ok = !(rev == Revision::R1991 && format == DataFormat::Binary);
    if missing_ok {
        i_n[5] = f64::NAN;
    }
    let mut analog = vec![va, ia, i_n];
    let chans = [
        ("VA", "A", "V", 4000.0, 1.0, Scaling::Primary),
        ("IA", "A", "A", 2000.0, 1.0, Scaling::Secondary),
        ("IN", "N", "A", 2000.0, 1.0, Scaling::Primary),
    ];
    let mut channels = Vec::new();
    for (c, (id, ph, unit, primary, secondary, scaling)) in chans.into_iter().enumerate() {
        let s = Scale::fit(&analog[c], format);
        if !missing_ok {
            // comtrade 0.2.0 reads raw 0xFFFF (−1) as missing in 1991 BINARY files: avoid it.
            for x in &mut analog[c] {
                if ((*x - s.b) / s.a).round() == -1.0 {
                    *x = s.b;
                }
            }
        }
        channels.push(AnalogChannel {
            index: c as u32 + 1,
            id: id.into(),
            phase: ph.into(),
            ccbm: "LINE 1".into(),
            unit: unit.into(),
            a: s.a,
            b: s.b,
            skew_us: if c == 1 { 12.5 } else { 0.0 },
            min: s.min,
            max: s.max,
            primary,
            secondary,
            scaling,
        });
    }
    let names = [
        "Z1 PICKUP",
        "Z2 PICKUP",
        "Z3 PICKUP",
        "Z1 TRIP",
        "Z2 TRIP",
        "Z3 TRIP",
        "PSB",
        "OST TRIP",
    ];
    let status = (0..18)
        .map(|d| StatusChannel {
            index: d + 1,
            id: names
                .get(d as usize)
                .map_or(format!("SPARE {d}"), |s| s.to_string()),
            phase: String::new(),
            ccbm: "RELAY".into(),
            normal: rev >= Revision::R1999 && d == 17,
        })
        .collect();
    let status_data: Vec<Vec<bool>> = (0..18)
        .map(|d| (0..n).map(|k| (k / (d + 1)) % 2 == 1).collect())
        .collect();
    let (timestamps, timemult) = uniform_timestamps(n, 1000.0, 1e-6);
    let start = Timestamp {
        year: 1999,
        month: 7,
        day: 13,
        hour: 10,
        minute: 20,
        second: 30,
        nanos: 123_456_000,
        nanosecond_resolution: false,
    };
    let cfg = Config {
        station_name: "GFMSWING TEST".into(),
        rec_dev_id: "RELAY 1".into(),
        revision: rev,
        analog: channels,
        status,
        line_frequency_hz: 50.0,
        sample_rates: vec![SampleRate {
            rate_hz: 1000.0,
            end_sample: n as u64,
        }],
        start,
        trigger: start.plus_seconds(0.0125),
        format,
        time_multiplier: timemult,
        time_info: (rev == Revision::R2013).then(|| TimeInfo {
            time_code: "+5h30".into(),
            local_code: "x".into(),
            tmq_code: "B".into(),
            leap_second: 1,
        }),
    };
    (
        cfg,
        Data {
            timestamps,
            analog,
            status: status_data,
        },
    )
}

fn write_pair(dir: &Path, name: &str, cfg: &Config, data: &Data) {
    std::fs::write(dir.join(format!("{name}.cfg")), write_cfg(cfg).unwrap()).unwrap();
    std::fs::write(
        dir.join(format!("{name}.dat")),
        write_dat(cfg, data).unwrap(),
    )
    .unwrap();
}

#[test]
fn python_comtrade_reads_what_we_write() {
    let dir = tempfile::tempdir().unwrap();
    let mut written: Vec<(String, Config, Data)> = Vec::new();
    let combos = [
        (Revision::R1991, DataFormat::Ascii),
        (Revision::R1991, DataFormat::Binary),
        (Revision::R1999, DataFormat::Ascii),
        (Revision::R1999, DataFormat::Binary),
        (Revision::R2013, DataFormat::Ascii),
        (Revision::R2013, DataFormat::Binary),
        (Revision::R2013, DataFormat::Binary32),
        (Revision::R2013, DataFormat::Float32),
    ];
    for (rev, format) in combos {
        let (cfg, data) = record(rev, format, 60);
        let name = format!("we{}{}", rev.year(), format.name().to_lowercase());
        write_pair(dir.path(), &name, &cfg, &data);
        written.push((format!("{name}.cfg"), cfg.clone(), data.clone()));
        if rev == Revision::R2013 {
            let cff = format!("{name}.cff");
            std::fs::write(
                dir.path().join(&cff),
                write_cff(&cfg, &data, "inf", "hdr").unwrap(),
            )
            .unwrap();
            written.push((cff, cfg, data));
        }
    }
    // Two sampling rates.
    let (mut cfg, data) = record(Revision::R2013, DataFormat::Binary32, 60);
    cfg.sample_rates = vec![
        SampleRate {
            rate_hz: 4000.0,
            end_sample: 20,
        },
        SampleRate {
            rate_hz: 1000.0,
            end_sample: 60,
        },
    ];
    write_pair(dir.path(), "wemultirate", &cfg, &data);
    written.push(("wemultirate.cfg".into(), cfg, data));
    // Time stamps only (nrates = 0), timemult 2.5.
    let (mut cfg, mut data) = record(Revision::R2013, DataFormat::Binary32, 60);
    cfg.sample_rates = vec![SampleRate {
        rate_hz: 0.0,
        end_sample: 60,
    }];
    cfg.time_multiplier = 2.5;
    data.timestamps = (0..60).map(|k| (k * 400 + k % 3) as f64).collect();
    write_pair(dir.path(), "wecritical", &cfg, &data);
    written.push(("wecritical.cfg".into(), cfg, data));
    // Nanosecond .cfg time stamps: a 1 ns time base.
    let (mut cfg, mut data) = record(Revision::R2013, DataFormat::Float32, 60);
    cfg.start.nanosecond_resolution = true;
    cfg.start.nanos = 123_456_789;
    cfg.trigger = cfg.start.plus_seconds(0.010000001);
    cfg.sample_rates = vec![SampleRate {
        rate_hz: 0.0,
        end_sample: 60,
    }];
    data.timestamps = (0..60).map(|k| (k * 1_000_000 + 7) as f64).collect();
    write_pair(dir.path(), "wenanos", &cfg, &data);
    written.push(("wenanos.cfg".into(), cfg, data));

    let json: Value =
        serde_json::from_str(&python(&["read", &dir.path().display().to_string()])).unwrap();
    assert_eq!(
        json.as_object().unwrap().len(),
        written.len(),
        "the package read every file"
    );
    for (name, cfg, data) in &written {
        let py = &json[name.as_str()];
        let (rcfg, rdata) = read_ours(&dir.path().join(name));
        compare(name, &rcfg, &rdata, py);
        // And what both read is what we wrote: metadata exactly (a 1991 year keeps two
        // digits), values to within half a quantisation step.
        let mut want = cfg.clone();
        if cfg.revision == Revision::R1991 {
            want.start.year %= 100;
            want.trigger.year %= 100;
            want.time_multiplier = 1.0;
            for s in &mut want.status {
                s.phase.clear();
                s.ccbm.clear();
            }
            // 1991 has no ratio or P/S fields.
            for c in &mut want.analog {
                (c.primary, c.secondary, c.scaling) = (1.0, 1.0, Scaling::Primary);
            }
        }
        if cfg.format == DataFormat::Float32 {
            for (c, col) in want.analog.iter_mut().zip(&data.analog) {
                // The range is written as the shortest text of the f32 value.
                let s = Scale::fit(col, DataFormat::Float32);
                let text = |x: f64| format!("{}", x as f32).parse::<f64>().unwrap();
                (c.min, c.max) = (text(s.min), text(s.max));
            }
        }
        assert_eq!(rcfg, want, "{name}");
        for (c, (w, r)) in data.analog.iter().zip(&rdata.analog).enumerate() {
            let step = if cfg.format == DataFormat::Float32 {
                w.iter().fold(0.0f64, |m, x| m.max(x.abs())) * 1.2e-7
            } else {
                cfg.analog[c].a * 0.5 + 1e-9
            };
            for (x, y) in w.iter().zip(r) {
                assert!(
                    (x.is_nan() && y.is_nan()) || (x - y).abs() <= step,
                    "{name} channel {}: {x} vs {y}",
                    c + 1
                );
            }
        }
        assert_eq!(rdata.status, data.status, "{name}");
        let same_stamps = data
            .timestamps
            .iter()
            .zip(&rdata.timestamps)
            .all(|(a, b)| same(*a, *b));
        assert!(same_stamps, "{name}: time stamps");
    }
}

#[test]
fn we_read_what_python_writes() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().display().to_string();
    python(&["write", &path]);
    let json: Value = serde_json::from_str(&python(&["read", &path])).unwrap();
    let files = json.as_object().unwrap();
    assert_eq!(files.len(), 10, "the script writes ten records");
    let mut seen = std::collections::BTreeSet::new();
    for (name, py) in files {
        let (cfg, data) = read_ours(&dir.path().join(name));
        compare(name, &cfg, &data, py);
        seen.insert((cfg.revision, cfg.format.name(), name.ends_with(".cff")));
    }
    // Every revision and format was covered, and both .cff flavours.
    for want in [
        (Revision::R1991, "ASCII", false),
        (Revision::R1991, "BINARY", false),
        (Revision::R1999, "ASCII", false),
        (Revision::R1999, "BINARY", false),
        (Revision::R2013, "ASCII", false),
        (Revision::R2013, "BINARY", false),
        (Revision::R2013, "BINARY32", false),
        (Revision::R2013, "FLOAT32", false),
        (Revision::R2013, "ASCII", true),
        (Revision::R2013, "BINARY32", true),
    ] {
        assert!(seen.contains(&want), "{want:?} not covered");
    }
}
