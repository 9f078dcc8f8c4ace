//! The corpus of field-style records (`tests/corpus/`, README.md there): every record is
//! read leniently, with the warnings its README entry states; strict reading refuses those
//! with deviations; and every record the Python `comtrade` package 0.2.0 reads, this crate
//! reads too, with the same channels and values (bit for bit on the samples both hold).
//! The replay of the corpus (mapping, plausibility) is `crates/store/tests/comtrade_corpus.rs`.

use std::path::{Path, PathBuf};
use std::process::Command;

use gfmswing_comtrade::*;
use serde_json::Value;

fn corpus() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/corpus")
}

/// (file, revision, format, samples, analog channels, fields or texts each warning list
/// must hold (empty: none), strict reading refuses it).
type Expected = (
    &'static str,
    &'static str,
    &'static str,
    usize,
    usize,
    &'static [&'static str],
    bool,
);

const RECORDS: &[Expected] = &[
    (
        "abb_rel670_iec.cfg",
        "2013",
        "BINARY32",
        200,
        7,
        &["time_code", "local_code", "tmq_code"],
        true,
    ),
    ("atp_1991_prefix.cfg", "1991", "ASCII", 600, 6, &[], false),
    (
        "dfr_bad_timestamps.cfg",
        "1999",
        "ASCII",
        288,
        6,
        &["288 time stamps are negative"],
        true,
    ),
    (
        "ge_d60_rev2001.cfg",
        "1999",
        "BINARY",
        384,
        8,
        &["\"2001\" is not 1991, 1999 or 2013"],
        true,
    ),
    ("gen_6kv.cfg", "1999", "BINARY", 200, 6, &[], false),
    ("hv_bus_rst.cfg", "2013", "BINARY", 200, 6, &[], false),
    ("lf0_trigger1970.cfg", "1999", "ASCII", 200, 6, &[], false),
    ("missing_99999.cfg", "1999", "ASCII", 200, 6, &[], false),
    ("multirate_gap.cfg", "1999", "ASCII", 200, 6, &[], false),
    (
        "nr_pcs931_gbk.cfg",
        "1999",
        "BINARY",
        240,
        8,
        &["decoded as gbk", "3 DOS end-of-file bytes"],
        true,
    ),
    ("pscad_ea_ka.cfg", "1999", "ASCII", 400, 6, &[], false),
    ("pyct_sample_ascii.cff", "2013", "ASCII", 40, 4, &[], false),
    (
        "pyct_sample_iso8859-1.cfg",
        "2013",
        "ASCII",
        40,
        4,
        &["decoded as latin-1"],
        false,
    ),
    (
        "rtds_float32_from0.cfg",
        "2013",
        "FLOAT32",
        769,
        6,
        &["samples numbered from 0"],
        true,
    ),
    (
        "ru_terminal_cp1251.cfg",
        "1999",
        "ASCII",
        200,
        7,
        &["\"1997\"", "decoded as cp1251"],
        true,
    ),
    ("secondary_van.cfg", "1999", "BINARY", 192, 6, &[], false),
    ("sel_311c_vs.cfg", "1999", "ASCII", 192, 8, &[], false),
    (
        "sepam_ph1_rev2000.cfg",
        "1999",
        "ASCII",
        160,
        7,
        &["\"2000\""],
        true,
    ),
    (
        "siemens_7sa_status4.cfg",
        "1999",
        "ASCII",
        200,
        8,
        &["status line has 4 fields"],
        true,
    ),
    (
        "two_lines_ambiguous.cfg",
        "1999",
        "ASCII",
        100,
        9,
        &[],
        false,
    ),
    ("units_spelled.cfg", "1999", "ASCII", 200, 6, &[], false),
];

fn read(path: &Path, opts: &ParseOptions) -> Result<(Config, Data, Vec<Warning>), ComtradeError> {
    let name = path.file_name().unwrap().to_string_lossy().into_owned();
    let bytes = std::fs::read(path).unwrap();
    if name.ends_with(".cff") {
        let c = read_cff(&name, &bytes, &ReadOptions::default(), opts)?;
        return Ok((c.value.cfg, c.value.data, c.warnings));
    }
    let c = read_cfg(&name, &bytes, opts)?;
    let dat = path.with_extension("dat");
    let d = read_dat(
        &c.value,
        &name.replace(".cfg", ".dat"),
        &std::fs::read(dat).unwrap(),
        &ReadOptions::default(),
        opts,
    )?;
    let mut w = c.warnings;
    w.extend(d.warnings);
    Ok((c.value, d.value, w))
}

#[test]
fn every_record_reads_with_its_stated_warnings() {
    let mut listed: Vec<&str> = RECORDS.iter().map(|r| r.0).collect();
    listed.sort_unstable();
    let mut on_disk: Vec<String> = std::fs::read_dir(corpus())
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.ends_with(".cfg") || n.ends_with(".cff"))
        .collect();
    on_disk.sort();
    assert_eq!(
        listed, on_disk,
        "every record of the corpus has its expectation here"
    );
    for &(file, rev, ft, samples, analog, warns, strict_refuses) in RECORDS {
        let path = corpus().join(file);
        let (cfg, data, w) =
            read(&path, &ParseOptions::default()).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            (cfg.revision.year(), cfg.format.name()),
            (rev, ft),
            "{file}"
        );
        assert_eq!((data.len(), cfg.analog.len()), (samples, analog), "{file}");
        let text: Vec<String> = w.iter().map(|w| w.to_string()).collect();
        for want in warns {
            assert!(
                text.iter().any(|t| t.contains(want)),
                "{file}: no warning with {want:?}: {text:?}"
            );
        }
        if warns.is_empty() {
            assert!(text.is_empty(), "{file}: {text:?}");
        }
        for t in &text {
            assert!(
                t.starts_with(&file[..file.len() - 4]),
                "{file}: the warning names the file: {t}"
            );
        }
        assert_eq!(
            read(&path, &ParseOptions::strict()).is_err(),
            strict_refuses,
            "{file}: strict"
        );
        assert!(data.sample_times(&cfg, file).is_ok(), "{file}");
    }
    // Names decoded: GBK, cp1251, latin-1.
    let (c, ..) = read(
        &corpus().join("nr_pcs931_gbk.cfg"),
        &ParseOptions::default(),
    )
    .unwrap();
    assert_eq!(
        (&*c.station_name, &*c.analog[0].id),
        ("500kV变电站", "线路A相电压")
    );
    let (c, ..) = read(
        &corpus().join("ru_terminal_cp1251.cfg"),
        &ParseOptions::default(),
    )
    .unwrap();
    assert_eq!(
        (&*c.station_name, &*c.analog[0].id),
        ("ПС Северная", "Ua ВЛ")
    );
    let (c, ..) = read(
        &corpus().join("pyct_sample_iso8859-1.cfg"),
        &ParseOptions::default(),
    )
    .unwrap();
    assert_eq!(c.station_name, "Estação de Medição");
}

fn same(a: f64, b: f64) -> bool {
    (a.is_nan() && b.is_nan()) || a.to_bits() == b.to_bits()
}

#[test]
fn every_record_python_comtrade_reads_is_read_alike() {
    let py = pyoracle::python(&["comtrade==0.2.0"]).unwrap_or_else(|e| panic!("{e}"));
    let out = Command::new(&py)
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python/comtrade_check.py"))
        .arg("probe")
        .arg(corpus())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let probe: Value = serde_json::from_slice(&out.stdout).unwrap();
    let mut read_by_python = 0;
    for (name, p) in probe.as_object().unwrap() {
        if p["ok"] != true {
            continue;
        }
        read_by_python += 1;
        let (cfg, data, _) = read(&corpus().join(name), &ParseOptions::default())
            .unwrap_or_else(|e| panic!("{name}: Python reads it, we refuse: {e}"));
        let py_analog = p["analog"].as_array().unwrap();
        assert_eq!(py_analog.len(), cfg.analog.len(), "{name}");
        for (k, (col, ours)) in py_analog.iter().zip(&data.analog).enumerate() {
            let col = col.as_array().unwrap();
            // The package reads endsamp records; we read what the file holds (off by one).
            let n = col.len().min(ours.len());
            assert!(
                col.len().abs_diff(ours.len()) <= 1,
                "{name}: {} vs {}",
                col.len(),
                ours.len()
            );
            for (j, (v, o)) in col.iter().zip(ours).take(n).enumerate() {
                let v = v.as_str().map_or(f64::NAN, |s| s.parse().unwrap());
                assert!(
                    same(v, *o),
                    "{name}: channel {} sample {j}: Python {v}, we {o}",
                    k + 1
                );
            }
            assert_eq!(p["analog_channels"][k]["name"], cfg.analog[k].id, "{name}");
        }
    }
    // The package refuses the records whose names are not UTF-8 (it decodes them so);
    // everything else it reads.
    assert!(
        read_by_python >= 18,
        "{read_by_python} records read by the package"
    );
}
