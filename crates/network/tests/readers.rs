//! The readers on small hand-written files: version layouts, unit codes with hand-computed
//! conversions, three-winding star points, DYR records and refusals, inline TOML, and the
//! messages of bad records (file, line, record, field, allowed range).

use gfmswing_network::*;
use num_complex::Complex64;

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * (1.0 + b.abs())
}

/// A v32 file: bus and load layouts without v33's extra fields, a two-winding transformer
/// with its magnetising admittance as no-load loss and exciting current (CM = 2).
const V32: &str = "\
0, 100.0, 32, 0, 0, 50.0 / v32 case
title one
title two
1, 'ONE', 230.0, 3, 1, 1, 1, 1.02, 0.0
2, 'TWO', 115.0, 1, 1, 1, 1, 1.0, 0.0
0 / END OF BUS DATA, BEGIN LOAD DATA
2, 'L1', 1, 1, 1, 40.0, 10.0, 5.0, 2.0, 3.0, -1.0, 1, 1
0 / END OF LOAD DATA, BEGIN FIXED SHUNT DATA
0 / END OF FIXED SHUNT DATA, BEGIN GENERATOR DATA
1, '1', 50.0, 0.0, 80.0, -60.0, 1.02, 0, 200.0, 0.003, 0.3, 0.0, 0.0, 1.0, 1
0 / END OF GENERATOR DATA, BEGIN BRANCH DATA
0 / END OF BRANCH DATA, BEGIN TRANSFORMER DATA
1, 2, 0, 'T1', 1, 1, 2, 50000.0, 0.01, 2, 'XF', 1
0.001, 0.1, 100.0
1.05, 0.0, -30.0
1.0, 0.0
0 / END OF TRANSFORMER DATA, BEGIN AREA DATA
Q
";

#[test]
fn v32_layouts_and_magnetising_in_watts_and_exciting_current() {
    let r = raw::parse(V32, "v32.raw").unwrap();
    let n = &r.network;
    assert_eq!(n.sbase_mva, 100.0);
    assert_eq!(n.f_nominal_hz, Some(50.0));
    assert_eq!(n.buses[1].base_kv, 115.0);
    let l = &n.loads[0];
    assert_eq!(
        l.id,
        DeviceId {
            bus: 2,
            id: "L1".into()
        }
    );
    assert_eq!(
        (l.p_pu, l.q_pu, l.ip_pu, l.iq_pu, l.yp_pu, l.yq_pu),
        (0.4, 0.1, 0.05, 0.02, 0.03, 0.01)
    );
    let g = &n.generators[0];
    assert_eq!(
        (g.mbase_mva, g.q_max_pu, g.q_min_pu, g.v_set_pu),
        (200.0, 0.8, -0.6, 1.02)
    );
    assert_eq!(g.zsource_mbase, Some(Complex64::new(0.003, 0.3)));
    let t = &n.branches[0];
    assert_eq!(
        t.id,
        BranchId {
            from: 1,
            to: 2,
            ckt: "T1".into()
        }
    );
    assert_eq!((t.r_pu, t.x_pu, t.tap), (0.001, 0.1, 1.05));
    assert!(close(t.shift_rad, (-30f64).to_radians()));
    // CM = 2: G = 50 kW / 100 MVA = 5e-4 pu; |Y| = 0.01 pu; B = −√(|Y|² − G²); the bases
    // are the system's (SBASE1-2 = SBASE, NOMV1 = BASKV).
    assert!(close(t.y_from_pu.re, 5e-4));
    assert!(close(t.y_from_pu.im, -(1e-4f64 - 2.5e-7).sqrt()));
    // The area section is skipped (nothing in it), the file ends at Q.
    assert!(r.warnings.is_empty(), "{:?}", r.warnings);
}

/// v34 branch layout: NAME and twelve ratings before GI, BI, GJ, BJ, ST; a switching
/// device section in between; a skipped section with records is named.
const V34: &str = "\
0, 100.0, 34, 0, 0, 60.0
t1
t2
1, 'A', 230.0, 3
2, 'B', 230.0, 1
0 / END OF BUS DATA, BEGIN LOAD DATA
0 / END OF LOAD DATA, BEGIN FIXED SHUNT DATA
0 / END OF FIXED SHUNT DATA, BEGIN GENERATOR DATA
0 / END OF GENERATOR DATA, BEGIN BRANCH DATA
1, -2, 'A1', 0.01, 0.1, 0.2, 'LINE, NAMED', 1,2,3,4,5,6,7,8,9,10,11,12, 0.001, 0.002, 0.003, 0.004, 0
0 / END OF BRANCH DATA, BEGIN SYSTEM SWITCHING DEVICE DATA
1, 2, '1', 0.0001, 1, 1, 0
0 / END OF SYSTEM SWITCHING DEVICE DATA, BEGIN TRANSFORMER DATA
0 / END OF TRANSFORMER DATA, BEGIN AREA DATA
0 / END OF AREA DATA, BEGIN TWO-TERMINAL DC DATA
0 / END OF TWO-TERMINAL DC DATA, BEGIN VSC DC LINE DATA
0 / END OF VSC DC LINE DATA, BEGIN IMPEDANCE CORRECTION DATA
0 / END OF IMPEDANCE CORRECTION DATA, BEGIN MULTI-TERMINAL DC DATA
0 / END OF MULTI-TERMINAL DC DATA, BEGIN MULTI-SECTION LINE DATA
0 / END OF MULTI-SECTION LINE DATA, BEGIN ZONE DATA
0 / END OF ZONE DATA, BEGIN INTER-AREA TRANSFER DATA
0 / END OF INTER-AREA TRANSFER DATA, BEGIN OWNER DATA
0 / END OF OWNER DATA, BEGIN FACTS DEVICE DATA
0 / END OF FACTS DEVICE DATA, BEGIN SWITCHED SHUNT DATA
2, 1, 0, 1, 1.05, 0.95, 0, 100.0, '', 25.0, 1, 25.0
0 / END OF SWITCHED SHUNT DATA, BEGIN GNE DATA
Q
";

#[test]
fn v34_branch_layout_and_skipped_sections() {
    let r = raw::parse(V34, "v34.raw").unwrap();
    let b = &r.network.branches[0];
    assert_eq!(
        b.id,
        BranchId {
            from: 1,
            to: 2,
            ckt: "A1".into()
        }
    );
    assert_eq!((b.r_pu, b.x_pu, b.b_pu), (0.01, 0.1, 0.2));
    assert_eq!(
        (b.y_from_pu, b.y_to_pu),
        (Complex64::new(0.001, 0.002), Complex64::new(0.003, 0.004))
    );
    assert!(!b.in_service);
    let skipped: Vec<(&str, usize, usize)> = r
        .warnings
        .iter()
        .map(|w| match &w.kind {
            WarningKind::SkippedSection { section, lines } => (section.as_str(), *lines, w.line),
            k => panic!("{k:?}"),
        })
        .collect();
    assert_eq!(
        skipped,
        [
            ("system switching device", 1, 12),
            ("switched shunt", 1, 25)
        ]
    );
    assert_eq!(
        r.warnings[1].to_string(),
        "v34.raw:25: switched shunt data not read (1 line): not modelled"
    );
}

/// v35: system-wide data, `@!` header lines, the generator's NREG field before MBASE.
#[test]
fn v35_system_wide_data_and_generator_layout() {
    let text = "\
0, 100.0, 35, 0, 0, 60.0
t1
t2
GENERAL, THRSHZ=0.0001
0 / END OF SYSTEM-WIDE DATA, BEGIN BUS DATA
@! I, 'NAME', BASKV
1, 'A', 230.0, 3
0 / END OF BUS DATA, BEGIN LOAD DATA
0 / END OF LOAD DATA, BEGIN FIXED SHUNT DATA
0 / END OF FIXED SHUNT DATA, BEGIN GENERATOR DATA
1, '1', 50.0, 0.0, 80.0, -60.0, 1.02, 0, 0, 200.0, 0.0, 0.25, 0.0, 0.0, 1.0, 0
0 / END OF GENERATOR DATA
Q
";
    let r = raw::parse(text, "v35.raw").unwrap();
    let g = &r.network.generators[0];
    assert_eq!(
        (g.mbase_mva, g.zsource_mbase, g.in_service),
        (200.0, Some(Complex64::new(0.0, 0.25)), false)
    );
    assert!(
        matches!(&r.warnings[0].kind, WarningKind::SkippedSection { section, lines: 1 } if section == "system-wide")
    );
}

/// A three-winding transformer becomes three branches to a star bus: Z₁ = (Z₁₂ + Z₃₁ −
/// Z₂₃)/2 etc. (eq. N12), numbered after the next power of ten above the largest bus.
#[test]
fn three_winding_star_point() {
    let text = "\
0, 100.0, 33, 0, 0, 60.0
t1
t2
1, 'A', 230.0, 3
2, 'B', 115.0, 1
3, 'C', 13.8, 1
0 / END OF BUS DATA, BEGIN LOAD DATA
0 / END OF LOAD DATA, BEGIN FIXED SHUNT DATA
0 / END OF FIXED SHUNT DATA, BEGIN GENERATOR DATA
0 / END OF GENERATOR DATA, BEGIN BRANCH DATA
0 / END OF BRANCH DATA, BEGIN TRANSFORMER DATA
1, 2, 3, '1', 1, 1, 1, 0.0, -0.002, 2, 'T3', 2
0.0, 0.3, 100.0, 0.0, 0.4, 100.0, 0.0, 0.5, 100.0, 0.99, -5.0
1.02, 0.0, 0.0
0.98, 0.0, 30.0
1.0, 0.0, 0.0
0 / END OF TRANSFORMER DATA
Q
";
    let r = raw::parse(text, "t3.raw").unwrap();
    let n = &r.network;
    assert_eq!(n.buses.len(), 4);
    let star = &n.buses[3];
    assert_eq!(
        (star.number, star.kind, star.vm_pu),
        (11, BusKind::Pq, 0.99)
    );
    assert!(close(star.va_rad, (-5f64).to_radians()));
    let x: Vec<(u32, u32, f64, bool)> = n
        .branches
        .iter()
        .map(|b| (b.id.from, b.id.to, b.tap, b.in_service))
        .collect();
    // STAT = 2: winding 2 out of service.
    assert_eq!(
        x,
        [
            (1, 11, 1.02, true),
            (2, 11, 0.98, false),
            (3, 11, 1.0, true)
        ]
    );
    for (b, want) in n.branches.iter().zip([0.2, 0.1, 0.3]) {
        assert!(close(b.x_pu, want) && b.r_pu == 0.0, "{}: {}", b.id, b.x_pu);
    }
    assert!(close(n.branches[1].shift_rad, 30f64.to_radians()));
    assert_eq!(n.branches[0].y_from_pu, Complex64::new(0.0, -0.002));
    // It solves (winding 2's bus is then an island without a slack: de-energised).
    let s = solve(
        n,
        &Options {
            islands: IslandPolicy::DeEnergise,
            ..Options::default()
        },
    )
    .unwrap();
    assert!(!s.energised[1] && s.energised[2]);
}

fn record_error(text: &str) -> (usize, String, String, String) {
    match raw::parse(text, "bad.raw").unwrap_err() {
        NetworkError::Record(r) => (r.line, r.record, r.field, r.allowed),
        e => panic!("{e}"),
    }
}

#[test]
fn bad_raw_records_are_named() {
    let head = "0, 100.0, 33, 0, 0, 60.0\nt1\nt2\n";
    let (line, record, field, allowed) = record_error(&format!("{head}1, 'A', 230.0, 7\n"));
    assert_eq!(
        (line, record.as_str(), field.as_str(), allowed.as_str()),
        (4, "bus 1", "IDE", "1, 2, 3, 4")
    );
    let e = raw::parse(&format!("{head}1, 'A', 230.0, 7\n"), "bad.raw")
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        "bad.raw:4: bus 1: field `IDE` = 7: out of range; allowed: 1, 2, 3, 4"
    );
    assert_eq!(e.len(), e.trim().len());

    let (line, record, field, _) = record_error("0, 100.0, 31, 0, 0, 60.0\nt\nt\n");
    assert_eq!(
        (line, record.as_str(), field.as_str()),
        (1, "case identification", "REV")
    );
    // A quote left open swallowed the rest of the record: a PV bus (IDE 2) was read as PQ.
    let (line, record, field, _) = record_error(&format!("{head}1, 'A, 230.0, 2\n"));
    assert_eq!(
        (line, record.as_str(), field.as_str()),
        (4, "bus record", "text")
    );
    let e = gfmswing_network::dyr::parse("1 'GENCLS 1 6.5 4.0 /\n", "g.dyr").unwrap_err();
    assert!(
        e.to_string()
            .starts_with("g.dyr:1: DYR record: field `text`")
            && e.to_string().contains("quote is not closed"),
        "{e}"
    );
    // A negative base frequency was read as unset (the scenario's 50 or 60 Hz).
    let (line, record, field, allowed) = record_error("0, 100.0, 33, 0, 0, -60.0\nt\nt\n");
    assert_eq!(
        (line, record.as_str(), field.as_str(), allowed.as_str()),
        (
            1,
            "case identification",
            "BASFRQ",
            "0 (unset) or (0, 1000] Hz"
        )
    );

    let (line, record, field, _) = record_error(&format!(
        "{head}1, 'A', 230.0, 3\n0 /\n2, '1', 1, 1, 1, abc\n"
    ));
    assert_eq!(
        (line, record.as_str(), field.as_str()),
        (6, "load 2:1", "PL")
    );

    let (_, record, field, _) = record_error(&format!(
        "{head}1,'A',230.0,3\n2,'B',230.0\n0 /\n0 /\n0 /\n0 /\n0 /\n1, 2, 0, '1', 1, 1, 1\n0.0, 0.1\n"
    ));
    assert_eq!(
        (record.as_str(), field.as_str()),
        ("transformer 1-2 '1'", "line 3")
    );

    // A load at a bus that does not exist.
    let e = raw::parse(
        &format!("{head}1,'A',230.0,3\n0 /\n5,'1',1,1,1,1.0,0.0\n"),
        "bad.raw",
    )
    .unwrap_err();
    assert!(
        e.to_string()
            .contains("load 5:1 is at bus 5, which does not exist"),
        "{e}"
    );
    assert_eq!(e.exit_code(), 2);
}

#[test]
fn dyr_records_span_lines_and_unsupported_models_are_named() {
    let text = "\
/ a comment line
1 'GENCLS' 1 3.0
   0.5 /
2 'GENROU' 'G2' 8.0 0.03 0.4 0.05 6.5 0.0 1.8 1.7 0.3 0.55 0.25 0.2 0.1 0.3 /
";
    let d = dyr::parse(text, "g.dyr").unwrap();
    assert_eq!(d.gencls.len(), 1);
    assert_eq!(
        (d.gencls[0].h_s, d.gencls[0].d_pu, d.gencls[0].line),
        (3.0, 0.5, 2)
    );
    assert_eq!(d.unsupported[0].model, "GENROU");
    let e = d.refuse_unsupported().unwrap_err().to_string();
    assert_eq!(
        e,
        "g.dyr:4: 'GENROU' record of machine 2:G2: dynamic model GENROU is not supported (supported: GENCLS)"
    );

    // X'd from ZSORCE, converted to the system base with H (eq. N14).
    let net = raw::parse(V32, "v32.raw").unwrap().network;
    let m = d.classical_machines(&net).unwrap();
    assert_eq!((m[0].x_d_prime_pu, m[0].mbase_mva), (0.3, 200.0));
    let (h, dd, ra, xd) = m[0].on_system_base(100.0);
    assert_eq!((h, dd, ra, xd), (6.0, 1.0, 0.0015, 0.15));

    // A machine without a generator, an unterminated record, a missing field.
    let e = dyr::parse("9 'GENCLS' 1 3.0 0.0 /\n", "g.dyr")
        .unwrap()
        .classical_machines(&net)
        .unwrap_err();
    assert!(
        e.to_string().contains("g.dyr:1:") && e.to_string().contains("no generator 9:1"),
        "{e}"
    );
    let e = dyr::parse("1 'GENCLS' 1 3.0 0.0\n", "g.dyr").unwrap_err();
    assert!(e.to_string().starts_with("g.dyr:1: dynamic record"), "{e}");
    let e = dyr::parse("\n\n1 'GENCLS' 1 3.0 /\n", "g.dyr").unwrap_err();
    assert_eq!(
        e.to_string(),
        "g.dyr:3: 'GENCLS' record of machine 1:1: field `D`: missing; allowed: a number"
    );
}

#[test]
fn matpower_rows_comments_and_continuations() {
    let text = "\
function mpc = tiny
mpc.version = '2';
mpc.baseMVA = 100;  % MVA
mpc.bus = [
\t1\t3\t0\t0\t0\t0\t1\t1.0\t0\t230\t1\t1.1\t0.9;
\t2\t1\t50\t10\t0\t5\t1\t1.0\t0\t230\t1\t1.1\t0.9 % a load
];
mpc.gen = [ 1 40 0 Inf -Inf 1.0 100 1 100 0; ];
mpc.branch = [
\t1\t2\t0.01\t0.1\t0.02\t0\t0\t0\t0\t0\t1\t-360\t360;
\t1\t2\t0.01\t0.1 ...
\t0.02\t0\t0\t0\t0.95\t5\t1\t-360\t360;
];
mpc.bus_name = {
\t'A';
\t'B';
};
mpc.gencost = [ 2 0 0 3 0.1 20 0; ];
";
    let r = matpower::parse(text, "tiny.m").unwrap();
    let n = &r.network;
    assert_eq!(
        (
            n.buses.len(),
            n.loads.len(),
            n.shunts.len(),
            n.generators.len()
        ),
        (2, 1, 1, 1)
    );
    assert_eq!((n.loads[0].p_pu, n.shunts[0].b_pu), (0.5, 0.05));
    assert_eq!(n.generators[0].q_max_pu, f64::INFINITY);
    let b = &n.branches;
    assert_eq!((b[0].tap, b[0].kind.clone()), (1.0, BranchKind::Line));
    assert_eq!((b[1].id.ckt.as_str(), b[1].tap), ("2", 0.95));
    assert!(close(b[1].shift_rad, 5f64.to_radians()));
    let skipped: Vec<String> = r
        .warnings
        .iter()
        .map(|w| match &w.kind {
            WarningKind::SkippedField { field } => field.clone(),
            k => panic!("{k:?}"),
        })
        .collect();
    assert_eq!(skipped, ["mpc.bus_name", "mpc.gencost"]);

    let bad = text.replace("\t2\t1\t50", "\t2\t7\t50");
    let e = matpower::parse(&bad, "tiny.m").unwrap_err().to_string();
    assert_eq!(
        e,
        "tiny.m:6: mpc.bus row 2: field `BUS_TYPE` = 7: out of range; allowed: 1 (PQ), 2 (PV), 3 (slack), 4 (isolated)"
    );
    let bad = text.replace("1 40 0 Inf", "3 40 0 Inf");
    let e = matpower::parse(&bad, "tiny.m").unwrap_err().to_string();
    assert!(
        e.starts_with("tiny.m:8: mpc.gen row 1: field `GEN_BUS` = 3: no such bus"),
        "{e}"
    );
    // A branch status other than 0 or 1, or a tap no transformer has, was read as in
    // service (2, 0.5) or gave NaN voltages later (1e-300): named where it is.
    for (from, to, want) in [
        (
            "0\t0\t1\t-360\t360;\n\t1\t2",
            "0\t0\t2\t-360\t360;\n\t1\t2",
            "tiny.m:10: mpc.branch row 1: field `BR_STATUS` = 2: out of range; allowed: 0 (out of service) or 1 (in service)",
        ),
        (
            "0\t0\t1\t-360\t360;\n\t1\t2",
            "0\t0\t-1\t-360\t360;\n\t1\t2",
            "tiny.m:10: mpc.branch row 1: field `BR_STATUS` = -1: out of range; allowed: 0 (out of service) or 1 (in service)",
        ),
        (
            "\t2\t1\t50\t10",
            "\t2\t1\t1e308\t10",
            "tiny.m:6: mpc.bus row 2: field `PD` = 1000000000000000000000",
        ),
        (
            "\t0.95\t5",
            "\t1e-300\t5",
            "tiny.m:11: mpc.branch row 2: field `TAP` = 0.000",
        ),
    ] {
        let bad = text.replace(from, to);
        assert_ne!(bad, text, "{to}");
        let e = matpower::parse(&bad, "tiny.m").unwrap_err();
        assert_eq!(e.exit_code(), 2);
        let e = e.to_string();
        assert!(e.starts_with(&want[..want.len().min(60)]), "{e}");
        assert!(e.contains("allowed"), "{e}");
    }
}

const TOML: &str = r#"
title = "a scenario with an inline network"

[network]
sbase_mva = 100.0
load_model = "constant_impedance"

[[network.bus]]
number = 1
type = "slack"

[[network.bus]]
number = 2

[[network.gen]]
bus = 1
x_source_pu = 0.3

[[network.load]]
bus = 2
p_mw = 50.0

[[network.branch]]
from = 1
to = 2
x_pu = 0.1
"#;

#[test]
fn inline_toml_network() {
    let r = inline::parse(TOML, "s.toml").unwrap();
    let n = &r.network;
    assert_eq!(n.buses[0].kind, BusKind::Slack);
    assert_eq!(n.loads[0].p_pu, 0.5);
    assert_eq!(
        n.generators[0].zsource_mbase,
        Some(Complex64::new(0.0, 0.3))
    );
    let s = solve(
        n,
        &Options {
            tolerance_pu: 1e-13,
            ..Options::default()
        },
    )
    .unwrap();
    let theta = (2.0 * 0.1 * 0.5f64).asin() / 2.0;
    assert!((s.va_rad[1] + theta).abs() < 1e-12);

    let e = inline::parse(&TOML.replace("x_pu = 0.1", "x_pu = 0.0"), "s.toml").unwrap_err();
    assert_eq!(
        e.to_string(),
        "s.toml:26:8: field `network.branch.0.x_pu` = 0 is out of range; allowed: r_pu and x_pu not both 0"
    );
    let e = inline::parse(&TOML.replace("p_mw = 50.0", "pmw = 50.0"), "s.toml").unwrap_err();
    assert!(
        e.to_string()
            .starts_with("s.toml:21:1: unknown field `network.load.0.pmw`"),
        "{e}"
    );
    let e = inline::parse(
        &TOML.replace("type = \"slack\"", "type = \"swing\""),
        "s.toml",
    )
    .unwrap_err();
    assert!(e.to_string().contains("network.bus.0.type"), "{e}");
    let e = inline::parse(&TOML.replace("bus = 2\np_mw", "bus = 3\np_mw"), "s.toml").unwrap_err();
    assert!(
        e.to_string()
            .contains("load 3:1 is at bus 3, which does not exist"),
        "{e}"
    );
}

/// v33 and v35 switched shunts are held at BINIT (a warning says their control is not
/// modelled); the solution equals that of a fixed shunt of the same susceptance.
#[test]
fn switched_shunts_at_their_initial_susceptance() {
    let body = |ver: u32, sw: &str| {
        format!(
            "0, 100.0, {ver}, 0, 0, 60.0\nt1\nt2\n{}1, 'A', 230.0, 3\n2, 'B', 230.0, 1\n0 / END OF BUS DATA, BEGIN LOAD DATA\n\
             2, '1', 1, 1, 1, 50.0, 20.0\n0 / END OF LOAD DATA, BEGIN FIXED SHUNT DATA\n{}\
             0 / END OF FIXED SHUNT DATA, BEGIN GENERATOR DATA\n1, '1', 0.0, 0.0, 99.0, -99.0, 1.0\n\
             0 / END OF GENERATOR DATA, BEGIN BRANCH DATA\n1, 2, '1', 0.01, 0.1, 0.0\n\
             0 / END OF BRANCH DATA, BEGIN SWITCHED SHUNT DATA\n{sw}\n0 / END OF SWITCHED SHUNT DATA\nQ\n",
            if ver >= 35 { "0 / END OF SYSTEM-WIDE DATA\n" } else { "" },
            if sw.is_empty() { "2, 'F', 1, 0.0, 30.0\n" } else { "" },
        )
    };
    let fixed = raw::parse(&body(33, ""), "f.raw").unwrap();
    let v33 = raw::parse(
        &body(33, "2, 1, 0, 1, 1.05, 0.95, 0, 100.0, '', 30.0, 2, 15.0"),
        "s.raw",
    )
    .unwrap();
    let v35 = raw::parse(
        &body(
            35,
            "2, 'S1', 1, 0, 1, 1.05, 0.95, 0, 0, 100.0, '', 30.0, 1, 2, 15.0",
        ),
        "s.raw",
    )
    .unwrap();
    assert_eq!(v33.network.shunts[0].id.id, "switched 1");
    assert_eq!(v35.network.shunts[0].id.id, "switched S1");
    assert_eq!(v35.network.shunts[0].b_pu, 0.3);
    assert!(
        matches!(&v33.warnings[0].kind, WarningKind::Ignored { record, .. } if record == "1 switched shunt")
    );
    let opts = Options {
        tolerance_pu: 1e-13,
        ..Options::default()
    };
    let a = solve(&fixed.network, &opts).unwrap();
    for r in [&v33, &v35] {
        let b = solve(&r.network, &opts).unwrap();
        assert_eq!((a.vm_pu[1], a.va_rad[1]), (b.vm_pu[1], b.va_rad[1]));
    }
}
