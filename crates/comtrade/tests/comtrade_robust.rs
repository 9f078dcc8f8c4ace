//! Malformed COMTRADE input never panics (the CI-run companion of the cargo-fuzz target in
//! `fuzz/`): random bytes, and valid records with flipped, inserted and deleted
//! bytes, dropped, repeated and swapped lines, garbled fields and truncations, go through
//! the `.cfg`, `.dat` and `.cff` parsers, which must return `Ok` or an error that names the
//! file — and, when it points into a text file, a line that exists. Valid records must
//! round-trip through the writer.

use gfmswing_comtrade::*;
use proptest::prelude::*;

/// One valid record per revision × format, as (cfg, dat) bytes.
fn templates() -> Vec<(Vec<u8>, Vec<u8>)> {
    let mut out = Vec::new();
    for (rev, format) in [
        (Revision::R1991, DataFormat::Ascii),
        (Revision::R1991, DataFormat::Binary),
        (Revision::R1999, DataFormat::Ascii),
        (Revision::R1999, DataFormat::Binary),
        (Revision::R2013, DataFormat::Ascii),
        (Revision::R2013, DataFormat::Binary),
        (Revision::R2013, DataFormat::Binary32),
        (Revision::R2013, DataFormat::Float32),
    ] {
        let (cfg, data) = sample(rev, format, 6, &[1.0, -2.0, 3.5, 0.0, -0.25, 7.0]);
        out.push((
            write_cfg(&cfg).unwrap().into_bytes(),
            write_dat(&cfg, &data).unwrap(),
        ));
    }
    out
}

fn sample(rev: Revision, format: DataFormat, n: usize, values: &[f64]) -> (Config, Data) {
    let col: Vec<f64> = (0..n)
        .map(|k| values.get(k % values.len().max(1)).copied().unwrap_or(0.0))
        .collect();
    let s = Scale::fit(&col, format);
    let cfg = Config {
        station_name: "S".into(),
        rec_dev_id: "D".into(),
        revision: rev,
        analog: vec![AnalogChannel {
            a: s.a,
            b: s.b,
            min: s.min,
            max: s.max,
            ..AnalogChannel::primary_values(1, "VA", "A", "kV")
        }],
        status: (1..=17)
            .map(|i| StatusChannel {
                index: i,
                id: format!("D{i}"),
                phase: String::new(),
                ccbm: String::new(),
                normal: false,
            })
            .collect(),
        line_frequency_hz: 50.0,
        sample_rates: vec![SampleRate {
            rate_hz: 1000.0,
            end_sample: n as u64,
        }],
        start: Timestamp::default(),
        trigger: Timestamp::default(),
        format,
        time_multiplier: 1.0,
        time_info: None,
    };
    let data = Data {
        timestamps: uniform_timestamps(n, 1000.0, 1e-6).0,
        analog: vec![col],
        status: (0..17)
            .map(|d| (0..n).map(|k| (k + d) % 3 == 0).collect())
            .collect(),
    };
    (cfg, data)
}

/// The parser either succeeds or names the file and a location inside the input.
fn check_error(e: &ComtradeError, file: &str, text: &[u8]) {
    assert_eq!(e.file, file);
    assert!(!e.field.is_empty(), "{e}");
    if let Location::Line(l) = e.location {
        let lines = text.split(|&b| b == b'\n').count();
        assert!(l >= 1 && l <= lines + 1, "{e}: line {l} of {lines}");
    }
    let _ = e.to_string();
}

fn parse_all(cfg: &[u8], dat: &[u8]) {
    match parse_cfg("f.cfg", cfg) {
        Ok(c) => {
            for opts in [
                ReadOptions::default(),
                ReadOptions {
                    analog: Some(vec![0, 99]),
                    status: false,
                },
            ] {
                if let Err(e) = parse_dat(&c, "f.dat", dat, &opts) {
                    check_error(&e, "f.dat", dat);
                } else if let Ok(d) = parse_dat(&c, "f.dat", dat, &opts) {
                    if let Err(e) = d.sample_times(&c, "f.dat") {
                        check_error(&e, "f.dat", dat);
                    }
                    // What was read can be written again (or is refused with an error).
                    let _ = write_cfg(&c).map(|_| ());
                    if opts.status {
                        let _ = write_dat(&c, &d);
                    }
                }
            }
        }
        Err(e) => check_error(&e, "f.cfg", cfg),
    }
    let mut cff = b"--- file type: CFG ---\r\n".to_vec();
    cff.extend_from_slice(cfg);
    cff.extend_from_slice(b"--- file type: DAT BINARY ---\r\n");
    cff.extend_from_slice(dat);
    if let Err(e) = parse_cff("f.cff", &cff, &ReadOptions::default()) {
        check_error(&e, "f.cff", &cff);
    }
    read_all_leniently(cfg, dat, &cff);
}

/// The lenient readers: no panic, errors name a line that exists, and every warning names
/// the file it is about (a line of it, when it has one, that exists).
fn read_all_leniently(cfg: &[u8], dat: &[u8], cff: &[u8]) {
    let lenient = ParseOptions::default();
    let check_warnings = |ws: &[Warning], text: &[u8]| {
        let lines = text.split(|&b| b == b'\n').count();
        for w in ws {
            assert!(w.file.starts_with("f."), "{w}");
            if let Location::Line(l) = w.location {
                assert!(l >= 1 && l <= lines + 1, "{w}: line {l} of {lines}");
            }
            let _ = w.to_string();
        }
    };
    match read_cfg("f.cfg", cfg, &lenient) {
        Ok(c) => {
            check_warnings(&c.warnings, cfg);
            match read_dat(&c.value, "f.dat", dat, &ReadOptions::default(), &lenient) {
                Ok(d) => {
                    check_warnings(&d.warnings, dat);
                    let _ = d.value.sample_times(&c.value, "f.dat");
                }
                Err(e) => check_error(&e, "f.dat", dat),
            }
        }
        Err(e) => check_error(&e, "f.cfg", cfg),
    }
    match read_cff("f.cff", cff, &ReadOptions::default(), &lenient) {
        Ok(c) => check_warnings(&c.warnings, cff),
        Err(e) => check_error(&e, "f.cff", cff),
    }
}

#[derive(Debug, Clone)]
enum Edit {
    Flip(usize, u8),
    Insert(usize, u8),
    Delete(usize, usize),
    Truncate(usize),
    DropLine(usize),
    RepeatLine(usize),
    SwapLines(usize, usize),
    Field(usize, usize, &'static str),
}

const GARBAGE: &[&str] = &[
    "",
    "-1",
    "0",
    "1e400",
    "-1e400",
    "NaN",
    "inf",
    "x",
    "99999",
    "18446744073709551616",
    "4294967295",
    "1000000000000000000",
    "1000000000A",
    "9999999999D",
    "2013",
    "1991",
    "32/13/2024,25:61:61.1234567890",
    "01/01/2000,00:00:00.000000",
    "FLOAT32",
    "ASCII",
    "--- file type: DAT BINARY: 7 ---",
    "\u{1a}",
    "\u{feff}",
    "é",
    ",,,,",
    "-0",
    "+5h30",
];

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Flip(i, b)),
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Insert(i, b)),
        (any::<usize>(), 1usize..40).prop_map(|(i, n)| Edit::Delete(i, n)),
        any::<usize>().prop_map(Edit::Truncate),
        any::<usize>().prop_map(Edit::DropLine),
        any::<usize>().prop_map(Edit::RepeatLine),
        (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Edit::SwapLines(a, b)),
        (
            any::<usize>(),
            0usize..14,
            proptest::sample::select(GARBAGE)
        )
            .prop_map(|(l, f, g)| Edit::Field(l, f, g)),
    ]
}

fn apply(bytes: &[u8], e: &Edit) -> Vec<u8> {
    let mut b = bytes.to_vec();
    let n = b.len().max(1);
    let lines =
        |b: &[u8]| -> Vec<Vec<u8>> { b.split(|&c| c == b'\n').map(<[u8]>::to_vec).collect() };
    match *e {
        Edit::Flip(i, x) => {
            if !b.is_empty() {
                let i = i % n;
                b[i] ^= x | 1;
            }
        }
        Edit::Insert(i, x) => b.insert(i % (b.len() + 1), x),
        Edit::Delete(i, k) => {
            let i = i % n;
            let j = (i + k).min(b.len());
            if i < j {
                b.drain(i..j);
            }
        }
        Edit::Truncate(i) => b.truncate(i % n),
        Edit::DropLine(i) => {
            let mut l = lines(&b);
            let i = i % l.len();
            l.remove(i);
            b = l.join(&b'\n');
        }
        Edit::RepeatLine(i) => {
            let mut l = lines(&b);
            let i = i % l.len();
            let dup = l[i].clone();
            l.insert(i, dup);
            b = l.join(&b'\n');
        }
        Edit::SwapLines(i, j) => {
            let mut l = lines(&b);
            let (i, j) = (i % l.len(), j % l.len());
            l.swap(i, j);
            b = l.join(&b'\n');
        }
        Edit::Field(i, f, g) => {
            let mut l = lines(&b);
            let i = i % l.len();
            let text = String::from_utf8_lossy(&l[i]).into_owned();
            let mut fields: Vec<String> = text.split(',').map(str::to_string).collect();
            let f = f % fields.len();
            fields[f] = g.to_string();
            l[i] = fields.join(",").into_bytes();
            b = l.join(&b'\n');
        }
    }
    b
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    #[test]
    fn random_bytes_never_panic(cfg in proptest::collection::vec(any::<u8>(), 0..400),
                                dat in proptest::collection::vec(any::<u8>(), 0..400)) {
        parse_all(&cfg, &dat);
        if let Err(e) = parse_cff("r.cff", &cfg, &ReadOptions::default()) {
            check_error(&e, "r.cff", &cfg);
        }
    }

    #[test]
    fn mutated_records_never_panic(t in 0usize..8,
                                   cfg_edits in proptest::collection::vec(edit(), 0..4),
                                   dat_edits in proptest::collection::vec(edit(), 0..3)) {
        let (cfg, dat) = templates().swap_remove(t);
        let cfg = cfg_edits.iter().fold(cfg, |b, e| apply(&b, e));
        let dat = dat_edits.iter().fold(dat, |b, e| apply(&b, e));
        parse_all(&cfg, &dat);
    }

    #[test]
    fn garbled_header_counts_are_cheap(tt in any::<u64>(), na in any::<u64>(), nd in any::<u64>(),
                                       nrates in any::<u64>(), end in any::<u64>()) {
        let text = format!(
            "S,D,2013\n{tt},{na}A,{nd}D\n1,VA,A,,V,1,0,0,-1,1,1,1,P\n50\n{nrates}\n1000,{end}\n\
             01/01/2000,00:00:00.000000\n01/01/2000,00:00:00.000000\nBINARY32\n1\n"
        );
        parse_all(text.as_bytes(), &[0u8; 64]);
    }

    /// Whatever the values, writing then reading gives them back to within half a raw step
    /// (FLOAT32: to f32 precision), in every format.
    #[test]
    fn write_read_round_trip(values in proptest::collection::vec(-1e7f64..1e7, 1..40), f in 0usize..4) {
        let format = DataFormat::ALL[f];
        let (cfg, data) = sample(Revision::R2013, format, values.len(), &values);
        let cfg_text = write_cfg(&cfg).unwrap();
        let dat = write_dat(&cfg, &data).unwrap();
        let c = parse_cfg("w.cfg", cfg_text.as_bytes()).unwrap();
        let d = parse_dat(&c, "w.dat", &dat, &ReadOptions::default()).unwrap();
        let step = if format == DataFormat::Float32 { 1e7 * 1.2e-7 } else { cfg.analog[0].a * 0.5 * (1.0 + 1e-9) };
        for (x, y) in data.analog[0].iter().zip(&d.analog[0]) {
            prop_assert!((x - y).abs() <= step, "{format:?}: {x} vs {y}");
        }
        prop_assert_eq!(&d.status, &data.status);
        let cff = write_cff(&cfg, &data, "", "").unwrap();
        let r = parse_cff("w.cff", &cff, &ReadOptions::default()).unwrap();
        prop_assert_eq!(r.data, d);
    }
}
