//! The lenient reading rules (docs/comtrade.md §2, "Lenient reading", L1–L17): each
//! deviation is read with the stated assumption and a warning naming file, line and field,
//! and refused by a strict reading with the same file, line and field.

use gfmswing_comtrade::{
    parse_cfg, read_cfg, read_dat, Deviation, Location, ParseOptions, ReadOptions, Revision,
    Scaling, TextEncoding, Warning,
};

const CFG: &str = "SUB,REC,1999\n3,2A,1D\n1,VA,A,,kV,0.1,0,0,-999,999,1,1,P\n2,IA,A,,A,1,0,0,-999,999,1,1,P\n1,TRIP,,,0\n50\n1\n1000,3\n01/02/2003,04:05:06.000007\n01/02/2003,04:05:06.001007\nASCII\n1\n";
const DAT: &str = "1,0,10,5,0\n2,1000,20,6,1\n3,2000,30,7,0\n";

fn lenient() -> ParseOptions {
    ParseOptions::default()
}

/// The configuration with line `n` (1-based) replaced.
fn cfg_with(n: usize, line: &str) -> String {
    let mut l: Vec<&str> = CFG.lines().collect();
    l[n - 1] = line;
    l.join("\n") + "\n"
}

/// Read leniently: one warning, on `line`, for `field`; strictly: refused there.
fn one_warning(text: &str, line: usize, field: &str) -> (gfmswing_comtrade::Config, Warning) {
    let p = read_cfg("r.cfg", text.as_bytes(), &lenient()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(p.warnings.len(), 1, "{:?}", p.warnings);
    let w = p.warnings[0].clone();
    assert_eq!(
        (&w.location, &*w.field),
        (&Location::Line(line), field),
        "{w}"
    );
    assert!(
        w.to_string()
            .starts_with(&format!("r.cfg:{line}: field `{field}`")),
        "{w}"
    );
    let e = read_cfg("r.cfg", text.as_bytes(), &ParseOptions::strict()).unwrap_err();
    assert_eq!((e.line(), &*e.field), (Some(line), field), "{e}");
    assert_eq!(parse_cfg("r.cfg", text.as_bytes()).unwrap_err(), e);
    (p.value, w)
}

#[test]
fn l1_unknown_rev_year_is_read_as_the_nearest_revision() {
    for (year, rev) in [
        ("1997", Revision::R1999),
        ("2000", Revision::R1999),
        ("2001", Revision::R1999),
        ("2020", Revision::R2013),
    ] {
        let (c, w) = one_warning(&cfg_with(1, &format!("SUB,REC,{year}")), 1, "rev_year");
        assert_eq!(c.revision, rev);
        assert!(
            matches!(w.deviation, Deviation::UnknownRevision { assumed, .. } if assumed == rev)
        );
        // Dates stay dd/mm/yyyy: 1 February.
        assert_eq!((c.start.day, c.start.month), (1, 2));
    }
}

#[test]
fn l2_channel_total_that_does_not_add_up_trusts_the_counts() {
    let (c, _) = one_warning(&cfg_with(2, "4,2A,1D"), 2, "TT");
    assert_eq!((c.analog.len(), c.status.len()), (2, 1));
}

#[test]
fn l3_analog_line_of_11_or_12_fields() {
    let (c, w) = one_warning(
        &cfg_with(3, "1,VA,A,,kV,0.1,0,0,-999,999,4000"),
        3,
        "secondary (analog channel 1)",
    );
    assert_eq!(
        (c.analog[0].primary, c.analog[0].scaling),
        (1.0, Scaling::Primary)
    );
    assert_eq!(w.deviation, Deviation::AnalogFields { found: 11 });
    let (c, _) = one_warning(
        &cfg_with(3, "1,VA,A,,kV,0.1,0,0,-999,999,4000,1"),
        3,
        "PS (analog channel 1)",
    );
    assert_eq!(
        (c.analog[0].primary, c.analog[0].scaling),
        (4000.0, Scaling::Primary)
    );
}

#[test]
fn l4_unknown_ps_letter_is_primary() {
    let (c, _) = one_warning(
        &cfg_with(3, "1,VA,A,,kV,0.1,0,0,-999,999,4000,1,X"),
        3,
        "PS (analog channel 1)",
    );
    assert_eq!(c.analog[0].scaling, Scaling::Primary);
    assert_eq!(c.analog[0].to_primary(), 1.0);
}

#[test]
fn l5_secondary_values_with_a_zero_ratio_are_primary() {
    let (c, w) = one_warning(
        &cfg_with(4, "2,IA,A,,A,1,0,0,-999,999,0,1,S"),
        4,
        "primary (analog channel 2)",
    );
    assert_eq!(c.analog[1].to_primary(), 1.0);
    assert!(matches!(w.deviation, Deviation::Ratio { .. }));
}

#[test]
fn l6_unreadable_informational_numbers_are_zero() {
    let (c, _) = one_warning(
        &cfg_with(3, "1,VA,A,,kV,0.1,0,x,-999,999,1,1,P"),
        3,
        "skew (analog channel 1)",
    );
    assert_eq!(c.analog[0].skew_us, 0.0);
    let (c, _) = one_warning(
        &cfg_with(3, "1,VA,A,,kV,0.1,0,0,,999,1,1,P"),
        3,
        "min (analog channel 1)",
    );
    assert_eq!((c.analog[0].min, c.analog[0].max), (0.0, 999.0));
    // The multiplier `a` is not informational: still refused.
    let e = read_cfg(
        "r.cfg",
        cfg_with(3, "1,VA,A,,kV,x,0,0,-9,9,1,1,P").as_bytes(),
        &lenient(),
    )
    .unwrap_err();
    assert_eq!((e.line(), &*e.field), (Some(3), "a (analog channel 1)"));
}

#[test]
fn l7_status_line_of_4_fields_is_dn_id_ph_y() {
    let (c, w) = one_warning(&cfg_with(5, "1,TRIP,A,1"), 5, "y (status channel 1)");
    assert_eq!(
        (&*c.status[0].id, &*c.status[0].phase, &*c.status[0].ccbm),
        ("TRIP", "A", "")
    );
    assert!(c.status[0].normal);
    assert_eq!(w.deviation, Deviation::StatusFields { found: 4 });
}

#[test]
fn l8_normal_state_other_than_0_or_1_is_0() {
    let (c, _) = one_warning(&cfg_with(5, "1,TRIP,,,N"), 5, "y (status channel 1)");
    assert!(!c.status[0].normal);
}

#[test]
fn l9_unreadable_dates_fall_back() {
    let (c, _) = one_warning(&cfg_with(10, "99/99/2003,04:05:06"), 10, "trigger time");
    assert_eq!(c.trigger, c.start);
    assert_eq!(c.trigger_s(), 0.0);
}

#[test]
fn l10_non_positive_timemult_is_1() {
    let (c, w) = one_warning(&cfg_with(12, "0"), 12, "timemult");
    assert_eq!(c.time_multiplier, 1.0);
    assert_eq!(w.deviation, Deviation::TimeMultiplier { found: "0".into() });
}

#[test]
fn l11_2013_time_code_na_and_tmq_0000() {
    let t = CFG.replace("SUB,REC,1999", "SUB,REC,2013") + "NA,0\n0000,0\n";
    let p = read_cfg("r.cfg", t.as_bytes(), &lenient()).unwrap();
    let fields: Vec<(&Location, &str)> = p
        .warnings
        .iter()
        .map(|w| (&w.location, &*w.field))
        .collect();
    assert_eq!(
        fields,
        [
            (&Location::Line(13), "time_code"),
            (&Location::Line(14), "tmq_code")
        ]
    );
    let info = p.value.time_info.unwrap();
    assert_eq!((&*info.time_code, &*info.tmq_code), ("0", "0"));
    let t = CFG.replace("SUB,REC,1999", "SUB,REC,2013") + "0,0\nZZ,7\n";
    let p = read_cfg("r.cfg", t.as_bytes(), &lenient()).unwrap();
    let info = p.value.time_info.unwrap();
    assert_eq!(
        (&*info.tmq_code, info.leap_second),
        ("F", 0),
        "{:?}",
        p.warnings
    );
    assert_eq!(p.warnings.len(), 2);
    assert!(read_cfg("r.cfg", t.as_bytes(), &ParseOptions::strict()).is_err());
}

fn dat(text: &[u8]) -> (gfmswing_comtrade::Data, Vec<Warning>) {
    let c = parse_cfg("r.cfg", CFG.as_bytes()).unwrap();
    let p = read_dat(&c, "r.dat", text, &ReadOptions::default(), &lenient())
        .unwrap_or_else(|e| panic!("{e}"));
    let strict = read_dat(
        &c,
        "r.dat",
        text,
        &ReadOptions::default(),
        &ParseOptions::strict(),
    );
    assert!(
        strict.is_err() || p.warnings.is_empty(),
        "strict must refuse what warns"
    );
    (p.value, p.warnings)
}

#[test]
fn l12_record_count_off_by_one_reads_what_the_file_holds() {
    let (d, w) = dat(format!("0,0,0,0,0\n{DAT}").as_bytes());
    assert_eq!(d.len(), 4);
    assert_eq!(d.analog[0], [0.0, 1.0, 2.0, 3.0]);
    assert_eq!(w.len(), 1);
    assert_eq!(
        w[0].deviation,
        Deviation::SampleCount {
            declared: 3,
            found: 4
        }
    );
    assert!(w[0].to_string().contains("numbered from 0"), "{}", w[0]);
    let (d, w) = dat(b"1,0,10,5,0\n2,1000,20,6,1\n");
    assert_eq!((d.len(), w.len()), (2, 1));
}

#[test]
fn l13_dos_end_of_file_padding_is_ignored() {
    let (d, w) = dat(format!("{}\x1a\x1a", DAT.trim_end()).as_bytes());
    assert_eq!(d.analog[1], [5.0, 6.0, 7.0]);
    assert_eq!(w[0].deviation, Deviation::DosEof { bytes: 2 });
    // Binary: 16-bit BINARY, 3 records of 4 + 4 + 2·2 + 2 = 14 bytes, then 0x1A bytes.
    let c = parse_cfg("r.cfg", CFG.replace("ASCII", "BINARY").as_bytes()).unwrap();
    let mut bytes = Vec::new();
    for k in 0..3u32 {
        bytes.extend_from_slice(&(k + 1).to_le_bytes());
        bytes.extend_from_slice(&(k * 1000).to_le_bytes());
        bytes.extend_from_slice(&(10 * k as i16).to_le_bytes());
        bytes.extend_from_slice(&(k as i16).to_le_bytes());
        bytes.extend_from_slice(&0u16.to_le_bytes());
    }
    for pad in [1usize, 5, 14, 20] {
        let mut b = bytes.clone();
        b.extend(std::iter::repeat_n(0x1A, pad));
        let p = read_dat(&c, "r.dat", &b, &ReadOptions::default(), &lenient()).unwrap();
        assert_eq!(p.value.analog[1], [0.0, 1.0, 2.0]);
        assert_eq!(
            p.warnings[0].deviation,
            Deviation::DosEof { bytes: pad },
            "{pad}"
        );
        assert!(read_dat(
            &c,
            "r.dat",
            &b,
            &ReadOptions::default(),
            &ParseOptions::strict()
        )
        .is_err());
    }
    // An incomplete record of other bytes is dropped with its own warning.
    let mut b = bytes.clone();
    b.extend([1, 2, 3]);
    let p = read_dat(&c, "r.dat", &b, &ReadOptions::default(), &lenient()).unwrap();
    assert_eq!(p.value.len(), 3);
    assert_eq!(
        p.warnings[0].deviation,
        Deviation::PartialRecord {
            bytes: 3,
            record_bytes: 14
        }
    );
}

#[test]
fn l14_unusable_time_stamps_beside_sampling_rates_are_not_used() {
    let (d, w) = dat(b"1,-5,10,5,0\n2,x,20,6,1\n3,2000,30,7,0\n");
    assert!(d.timestamps[0].is_nan() && d.timestamps[1].is_nan());
    assert_eq!(w[0].location, Location::Line(1));
    assert_eq!(
        w[0].deviation,
        Deviation::UnusedTimestamps {
            count: 2,
            first: "-5".into()
        }
    );
    let c = parse_cfg("r.cfg", CFG.as_bytes()).unwrap();
    assert_eq!(d.sample_times(&c, "r.dat").unwrap(), [0.0, 0.001, 0.002]);
    // With no sampling rate the time stamps are critical: still refused.
    let c = parse_cfg(
        "r.cfg",
        CFG.replace("\n1\n1000,3\n", "\n0\n0,3\n").as_bytes(),
    )
    .unwrap();
    let e = read_dat(
        &c,
        "r.dat",
        b"1,-5,10,5,0\n2,1,20,6,1\n3,2,30,7,0\n",
        &ReadOptions::default(),
        &lenient(),
    )
    .unwrap_err();
    assert_eq!((e.line(), &*e.field), (Some(1), "timestamp"));
}

#[test]
fn l15_bad_values_are_missing_or_0_and_extra_fields_ignored() {
    let (d, w) = dat(b"1,0,x,5,2\n2,1000,20,6,1,9\n3,2000,30,7,0\n");
    assert!(d.analog[0][0].is_nan());
    assert_eq!(d.status[0], [false, true, false]);
    let kinds: Vec<String> = w.iter().map(|w| w.field.clone()).collect();
    assert_eq!(kinds, ["analog channel 1", "status channel", "record"]);
    assert_eq!(w[2].location, Location::Line(2));
}

#[test]
fn l16_names_in_other_encodings_are_decoded() {
    // cp1251 "Ua ВЛ" (overhead line) and GBK "A相电压" (phase A voltage).
    let mut cp = CFG.as_bytes().to_vec();
    let at = CFG.find("VA,A").unwrap();
    cp.splice(at..at + 2, b"Ua \xc2\xcb".iter().copied());
    let p = read_cfg("r.cfg", &cp, &lenient()).unwrap();
    assert_eq!(p.value.analog[0].id, "Ua ВЛ");
    assert_eq!(p.warnings.len(), 1);
    assert!(matches!(
        p.warnings[0].deviation,
        Deviation::TextEncoding {
            encoding: TextEncoding::Cp1251,
            detected: true
        }
    ));
    let mut gbk = CFG.as_bytes().to_vec();
    gbk.splice(at..at + 2, b"A\xcf\xe0\xb5\xe7\xd1\xb9".iter().copied());
    let p = read_cfg("r.cfg", &gbk, &lenient()).unwrap();
    assert_eq!(p.value.analog[0].id, "A相电压");
    let asked = ParseOptions {
        strict: false,
        encoding: TextEncoding::Latin1,
    };
    let p = read_cfg("r.cfg", &cp, &asked).unwrap();
    assert_eq!(p.value.analog[0].id, "Ua ÂË");
    assert!(p.warnings[0].to_string().contains("as asked"));
    // Strict reading decodes UTF-8 (replacing what is not) and warns of nothing.
    let p = read_cfg("r.cfg", &cp, &ParseOptions::strict()).unwrap();
    assert!(p.value.analog[0].id.contains('\u{FFFD}'));
}

#[test]
fn l17_a_standard_record_reads_without_warnings() {
    let c = read_cfg("r.cfg", CFG.as_bytes(), &lenient()).unwrap();
    assert!(c.warnings.is_empty());
    assert_eq!(c.value, parse_cfg("r.cfg", CFG.as_bytes()).unwrap());
    let (d, w) = dat(DAT.as_bytes());
    assert!(w.is_empty());
    assert_eq!(d.analog[0], [1.0, 2.0, 3.0]);
}
