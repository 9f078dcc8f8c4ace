//! Regression inputs for the COMTRADE parsers: each hostile input below once was, or could
//! have been, a panic, a hang or an unbounded allocation. New crashes found by the fuzzer
//! (`fuzz/`, see the crate README) or by `comtrade_robust.rs` get a test here, with
//! the input's bytes, before they are fixed.
//!
//! Fuzzing so far (25 min and 2.8 million inputs up to 4 KiB, then 15 min and 7.5 million
//! inputs up to 8 KiB with `fuzz/comtrade.dict`, from `fuzz/seeds`) found no crash; the inputs
//! here are the cases the parsers guard against by construction, kept so a change that drops
//! a guard fails loudly.
//!
//! A parser that looped over a header's counts instead of the input would make these tests
//! hang rather than fail; how long the same hostile inputs take is measured by the
//! `hostile` benchmarks in `benches/parse.rs`, not asserted here.

use gfmswing_comtrade::*;

const HEAD: &str = "S,D,2013\n";

fn cfg_err(text: &[u8]) -> ComtradeError {
    parse_cfg("r.cfg", text).expect_err("must be refused")
}

#[test]
fn channel_counts_far_beyond_the_file() {
    // A billion channels declared, none given: the first missing line is reported.
    let e = cfg_err(format!("{HEAD}2000000000,1000000000A,1000000000D\n").as_bytes());
    assert_eq!(
        (e.line(), e.field.as_str()),
        (Some(3), "An (analog channel 1)")
    );
    // Counts that overflow when added.
    let e = cfg_err(format!("{HEAD}0,18446744073709551615A,1D\n").as_bytes());
    assert_eq!(e.field, "TT");
    let e = cfg_err(format!("{HEAD}1,99999999999999999999A,0D\n").as_bytes());
    assert_eq!(e.field, "##A");
}

#[test]
fn nrates_far_beyond_the_file() {
    let text =
        format!("{HEAD}1,1A,0D\n1,VA,A,,V,1,0,0,-1,1,1,1,P\n50\n18446744073709551615\n1000,1\n");
    let e = cfg_err(text.as_bytes());
    assert_eq!((e.line(), e.field.as_str()), (Some(7), "samp (rate 2)"));
}

fn cfg_with(end: &str, ft: &str, extra: &str) -> Config {
    let text = format!(
        "{HEAD}1,1A,0D\n1,VA,A,,V,1,0,0,-1,1,1,1,P\n50\n1\n1000,{end}\n\
         01/01/2000,00:00:00.000000\n01/01/2000,00:00:00.000000\n{ft}\n{extra}"
    );
    parse_cfg("r.cfg", text.as_bytes()).unwrap()
}

#[test]
fn endsamp_of_u64_max_over_a_few_bytes() {
    for ft in ["ASCII", "BINARY", "BINARY32", "FLOAT32"] {
        let c = cfg_with("18446744073709551615", ft, "1\n");
        let e = parse_dat(&c, "r.dat", b"1,0,1\n", &ReadOptions::default()).unwrap_err();
        // ASCII: one record for u64::MAX declared; binary: 6 bytes is not a record.
        assert!(
            matches!(e.field.as_str(), "endsamp" | "record"),
            "{ft}: {e}"
        );
    }
}

#[test]
fn binary_data_that_looks_like_cff_headers() {
    // Binary data may hold any bytes: the reader must not look for section headers in it.
    let mut c = cfg_with("3", "FLOAT32", "1\n0,0\n0,0\n");
    c.sample_rates[0].end_sample = 3;
    let text = write_cfg(&c).unwrap();
    let mut cff = [
        b"--- file type: CFG ---\n".as_slice(),
        text.as_bytes(),
        b"--- file type: DAT BINARY: 36 ---\n",
    ]
    .concat();
    let mut payload = b"\n--- file type: CFG ---\n".to_vec();
    payload.resize(36, b'-');
    cff.extend_from_slice(&payload);
    let r = parse_cff("r.cff", &cff, &ReadOptions::default()).unwrap();
    assert_eq!(r.data.len(), 3);
    assert_eq!(r.cfg, c);
}

#[test]
fn byte_count_beyond_the_file_and_section_markers_without_content() {
    let c = cfg_with("1", "BINARY", "1\n0,0\n0,0\n");
    let cfg = write_cfg(&c).unwrap();
    let cff = format!(
        "--- file type: CFG ---\n{cfg}--- file type: DAT BINARY: 18446744073709551615 ---\nxx"
    );
    let e = parse_cff("r.cff", cff.as_bytes(), &ReadOptions::default()).unwrap_err();
    assert_eq!(e.field, "DAT section");
    for text in [
        "------",
        "--- file type: ---",
        "--- file type: DAT",
        "--- file type:: ---",
        "---:---",
    ] {
        let e = parse_cff("r.cff", text.as_bytes(), &ReadOptions::default()).unwrap_err();
        assert!(!e.field.is_empty(), "{text}: {e}");
    }
    // A header as the file's very last bytes, with no line end.
    let e = parse_cff(
        "r.cff",
        format!("--- file type: CFG ---\n{cfg}--- file type: DAT BINARY ---").as_bytes(),
        &ReadOptions::default(),
    )
    .unwrap_err();
    assert_eq!(e.field, "endsamp");
}

#[test]
fn extreme_time_fields() {
    // timemult 1e308 with time stamps near 2³²: times overflow to infinity, not a panic.
    let text = format!(
        "{HEAD}1,1A,0D\n1,VA,A,,V,1,0,0,-1,1,1,1,P\n50\n0\n0,2\n\
         31/12/9999,23:59:60.999999999\n01/01/0000,00:00:00.000000000\nBINARY\n1e308\n"
    );
    let c = parse_cfg("r.cfg", text.as_bytes()).unwrap();
    let mut dat = vec![1, 0, 0, 0, 0, 0, 0, 0, 1, 0];
    dat.extend_from_slice(&[2, 0, 0, 0, 0xFE, 0xFF, 0xFF, 0xFF, 1, 0]);
    let d = parse_dat(&c, "r.dat", &dat, &ReadOptions::default()).unwrap();
    let t = d.sample_times(&c, "r.dat").unwrap();
    assert!(t[1].is_infinite());
    // Trigger ten thousand years before the start; arithmetic far out of range.
    assert!(c.trigger_s() < -3.1e11);
    let far = c.start.plus_seconds(1e300);
    assert!(far.year <= 9999);
    let _ = c.start.plus_seconds(f64::NAN);
    let _ = c.start.plus_seconds(-1e300);
}

#[test]
fn zero_and_tiny_scaling() {
    // a = 0 reads fine (every value is b) and cannot be written back.
    let text = format!(
        "{HEAD}1,1A,0D\n1,VA,A,,V,0,5,0,-1,1,1,1,P\n50\n1\n1000,1\n\
         01/01/2000,00:00:00.000000\n01/01/2000,00:00:00.000000\nASCII\n1\n"
    );
    let c = parse_cfg("r.cfg", text.as_bytes()).unwrap();
    let d = parse_dat(&c, "r.dat", b"1,0,123\n", &ReadOptions::default()).unwrap();
    assert_eq!(d.analog[0], [5.0]);
    assert_eq!(write_dat(&c, &d).unwrap_err().field, "analog channel 1");
    // Values near the f64 limits: a finite scale, no overflow to NaN.
    let s = Scale::fit(&[-1.7e308, 1.7e308], DataFormat::Binary32);
    assert!(s.a.is_finite() && s.b == 0.0);
    let s = Scale::fit(&[1e-320, 2e-320], DataFormat::Binary);
    assert_eq!(s.a, 1.0);
}

#[test]
fn huge_lines_and_garbage_text() {
    // One line of a megabyte of commas, then invalid UTF-8 and NULs.
    let mut b = vec![b','; 1 << 20];
    b.extend_from_slice(b"\n\xff\xfe\x00\x00,2A,0D\n");
    // Line 1 reads as a 1991 header (no third field); line 2 is no count.
    let e = cfg_err(&b);
    assert_eq!((e.line(), e.field.as_str()), (Some(2), "TT"));
    let e = cfg_err(b"\xff\xfe,\x00\n\xff,\x00A,0D\n");
    assert_eq!((e.line(), e.field.as_str()), (Some(2), "TT"));
    // ASCII data with a megabyte-long field.
    let c = cfg_with("1", "ASCII", "1\n");
    let mut dat = b"1,0,".to_vec();
    dat.extend(std::iter::repeat_n(b'9', 1 << 20));
    let e = parse_dat(&c, "r.dat", &dat, &ReadOptions::default()).unwrap_err();
    assert_eq!(e.field, "analog channel 1");
}
