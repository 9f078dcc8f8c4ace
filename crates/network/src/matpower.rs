//! MATPOWER case files (format version 2): `mpc.baseMVA`, `mpc.bus`, `mpc.gen`,
//! `mpc.branch`. `%` starts a comment, `;` or a line end ends a row, `...` continues a row
//! on the next line. Other `mpc.*` fields (`gencost`, `bus_name`...) are skipped with a
//! warning.
//!
//! Readings: loads `PD + jQD` (MW, MVAr) become one constant-power load `BUS:1` per bus;
//! `GS + jBS` (MW, MVAr at 1 pu) one shunt `BUS:1`; generators get ids `1`, `2`… in file
//! order per bus, parallel branches circuits `1`, `2`… in file order per (from, to); a
//! branch with `TAP` ≠ 0 or `SHIFT` ≠ 0 is a transformer, `TAP` = 0 means 1; angles are in
//! degrees; generators have no source impedance (DYR GENCLS needs a RAW file).

use std::collections::HashMap;

use num_complex::Complex64;

use crate::model::*;
use crate::{NetworkError, Read, RecordError, Warning, WarningKind};

const BUS_COLS: [&str; 13] = [
    "BUS_I", "BUS_TYPE", "PD", "QD", "GS", "BS", "BUS_AREA", "VM", "VA", "BASE_KV", "ZONE", "VMAX",
    "VMIN",
];
const GEN_COLS: [&str; 10] = [
    "GEN_BUS",
    "PG",
    "QG",
    "QMAX",
    "QMIN",
    "VG",
    "MBASE",
    "GEN_STATUS",
    "PMAX",
    "PMIN",
];
const BRANCH_COLS: [&str; 13] = [
    "F_BUS",
    "T_BUS",
    "BR_R",
    "BR_X",
    "BR_B",
    "RATE_A",
    "RATE_B",
    "RATE_C",
    "TAP",
    "SHIFT",
    "BR_STATUS",
    "ANGMIN",
    "ANGMAX",
];

/// A matrix of the file: rows with the line each starts on.
struct Matrix {
    line: usize,
    rows: Vec<(usize, Vec<String>)>,
}

/// Strip a `%` comment (outside single quotes).
fn strip(line: &str) -> &str {
    let mut quote = false;
    for (i, c) in line.char_indices() {
        match c {
            '\'' => quote = !quote,
            '%' if !quote => return &line[..i],
            _ => {}
        }
    }
    line
}

/// The largest power a bus or generator row may hold, MW or MVAr: ten times the largest
/// interconnection's peak load (≈ 1e6 MW).
const MAX_POWER: f64 = 1e7;

/// Read a MATPOWER case from `text` (named `file` in messages).
pub fn parse(text: &str, file: &str) -> Result<Read, NetworkError> {
    let mut warnings = Vec::new();
    let mut scalars: HashMap<String, (usize, String)> = HashMap::new();
    let mut matrices: HashMap<String, Matrix> = HashMap::new();
    // (name, matrix) being read, the row being built and whether the previous line ended
    // with `...`.
    let mut open: Option<(String, Matrix)> = None;
    let mut row: Vec<String> = Vec::new();
    let mut row_line = 0;
    let mut skipping_cell: Option<usize> = None;
    let err = |line: usize, record: &str, field: &str, value: &str, message: &str| {
        NetworkError::from(RecordError {
            file: file.to_string(),
            line,
            record: record.to_string(),
            field: field.to_string(),
            value: value.to_string(),
            message: message.to_string(),
            allowed: String::new(),
        })
    };
    for (k, raw_line) in text.lines().enumerate() {
        let ln = k + 1;
        let mut line = strip(raw_line).trim().to_string();
        if let Some(depth) = skipping_cell {
            // Inside a cell array `{ ... }`: skip to its closing brace.
            let d =
                depth as i64 + line.matches('{').count() as i64 - line.matches('}').count() as i64;
            skipping_cell = if d > 0 { Some(d as usize) } else { None };
            continue;
        }
        if open.is_none() {
            let Some(rest) = line.strip_prefix("mpc.") else {
                continue;
            };
            let Some((name, rhs)) = rest.split_once('=') else {
                continue;
            };
            let name = name.trim().to_string();
            let rhs = rhs.trim();
            if let Some(body) = rhs.strip_prefix('[') {
                open = Some((
                    name,
                    Matrix {
                        line: ln,
                        rows: Vec::new(),
                    },
                ));
                row_line = ln;
                line = body.to_string();
            } else if rhs.starts_with('{') {
                let d = rhs.matches('{').count() as i64 - rhs.matches('}').count() as i64;
                if d > 0 {
                    skipping_cell = Some(d as usize);
                }
                warnings.push(Warning {
                    file: file.to_string(),
                    line: ln,
                    kind: WarningKind::SkippedField {
                        field: format!("mpc.{name}"),
                    },
                });
                continue;
            } else {
                let v = rhs
                    .trim_end_matches(';')
                    .trim()
                    .trim_matches('\'')
                    .to_string();
                scalars.insert(name, (ln, v));
                continue;
            }
        }
        // Inside a matrix.
        let (continued, body) = match line.find("...") {
            Some(i) => (true, line[..i].to_string()),
            None => (false, line.clone()),
        };
        let (body, closes) = match body.find(']') {
            Some(i) => (body[..i].to_string(), true),
            None => (body, false),
        };
        let mut parts = body.split(';').peekable();
        while let Some(part) = parts.next() {
            if row.is_empty() {
                row_line = ln;
            }
            row.extend(
                part.split(|c: char| c.is_whitespace() || c == ',')
                    .filter(|s| !s.is_empty())
                    .map(str::to_string),
            );
            let row_ends = parts.peek().is_some() || (!continued);
            if row_ends && !row.is_empty() {
                if let Some((_, m)) = open.as_mut() {
                    m.rows.push((row_line, std::mem::take(&mut row)));
                }
            }
        }
        if closes {
            if let Some((name, m)) = open.take() {
                if !row.is_empty() {
                    return Err(err(
                        ln,
                        &format!("mpc.{name}"),
                        "",
                        "",
                        "row continued past `]`",
                    ));
                }
                matrices.insert(name, m);
            }
        }
    }
    if let Some((name, m)) = open {
        return Err(err(
            m.line,
            &format!("mpc.{name}"),
            "",
            "",
            "matrix not closed with `];`",
        ));
    }
    if let Some((ln, v)) = scalars.get("version") {
        if v != "2" {
            return Err(NetworkError::from(RecordError {
                file: file.into(),
                line: *ln,
                record: "mpc.version".into(),
                field: "version".into(),
                value: v.clone(),
                message: "unsupported MATPOWER case format".into(),
                allowed: "'2'".into(),
            }));
        }
    }
    let (base_line, base) = scalars.get("baseMVA").cloned().ok_or_else(|| {
        err(
            1,
            "mpc.baseMVA",
            "baseMVA",
            "",
            "missing: the system base (MVA) is required",
        )
    })?;
    let sbase: f64 = base
        .parse()
        .ok()
        .filter(|v: &f64| v.is_finite() && *v > 0.0)
        .ok_or_else(|| {
            NetworkError::from(RecordError {
                file: file.into(),
                line: base_line,
                record: "mpc.baseMVA".into(),
                field: "baseMVA".into(),
                value: base.clone(),
                message: "not a positive number".into(),
                allowed: "> 0".into(),
            })
        })?;
    for (name, m) in &matrices {
        if !matches!(name.as_str(), "bus" | "gen" | "branch") {
            warnings.push(Warning {
                file: file.into(),
                line: m.line,
                kind: WarningKind::SkippedField {
                    field: format!("mpc.{name}"),
                },
            });
        }
    }
    for name in scalars.keys() {
        if !matches!(name.as_str(), "version" | "baseMVA") {
            let line = scalars[name].0;
            warnings.push(Warning {
                file: file.into(),
                line,
                kind: WarningKind::SkippedField {
                    field: format!("mpc.{name}"),
                },
            });
        }
    }
    warnings.sort_by_key(|w| w.line);

    let get = |name: &str| {
        matrices
            .get(name)
            .ok_or_else(|| err(1, &format!("mpc.{name}"), name, "", "missing matrix"))
    };
    let mut net = Network {
        sbase_mva: sbase,
        ..Default::default()
    };

    // A cell of a row, by column, as a number.
    struct Cells<'a> {
        file: &'a str,
        what: &'a str,
        cols: &'a [&'a str],
        index: usize,
        line: usize,
        row: &'a [String],
    }
    impl Cells<'_> {
        fn record(&self) -> String {
            format!("mpc.{} row {}", self.what, self.index + 1)
        }
        fn num(&self, c: usize) -> Result<f64, NetworkError> {
            let field = self.cols[c];
            let s = self.row.get(c).ok_or_else(|| {
                NetworkError::from(RecordError {
                    file: self.file.into(),
                    line: self.line,
                    record: self.record(),
                    field: field.into(),
                    value: String::new(),
                    message: format!("missing: the row has {} columns", self.row.len()),
                    allowed: format!("at least {} columns", c + 1),
                })
            })?;
            s.parse::<f64>().map_err(|_| {
                NetworkError::from(RecordError {
                    file: self.file.into(),
                    line: self.line,
                    record: self.record(),
                    field: field.into(),
                    value: s.clone(),
                    message: "not a number".into(),
                    allowed: String::new(),
                })
            })
        }
        fn finite(&self, c: usize) -> Result<f64, NetworkError> {
            let v = self.num(c)?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(self.range(c, v, "finite"))
            }
        }
        /// A power (MW, MVAr) no grid holds is a typing slip (1e308 overflowed the power
        /// flow's mismatch to inf, reported as non-convergence).
        fn power(&self, c: usize) -> Result<f64, NetworkError> {
            let v = self.finite(c)?;
            if v.abs() <= MAX_POWER {
                Ok(v)
            } else {
                Err(self.range(c, v, "|value| <= 1e7 (MW or MVAr)"))
            }
        }
        fn range(&self, c: usize, v: f64, allowed: &str) -> NetworkError {
            NetworkError::from(RecordError {
                file: self.file.into(),
                line: self.line,
                record: self.record(),
                field: self.cols[c].into(),
                value: v.to_string(),
                message: "out of range".into(),
                allowed: allowed.into(),
            })
        }
        fn bus(&self, c: usize) -> Result<u32, NetworkError> {
            let v = self.num(c)?;
            if v.fract() == 0.0 && v >= 1.0 && v <= u32::MAX as f64 {
                Ok(v as u32)
            } else {
                Err(self.range(c, v, "a positive integer bus number"))
            }
        }
    }

    let bus_m = get("bus")?;
    for (index, (line, row)) in bus_m.rows.iter().enumerate() {
        let c = Cells {
            file,
            what: "bus",
            cols: &BUS_COLS,
            index,
            line: *line,
            row,
        };
        let number = c.bus(0)?;
        let code = c.num(1)?;
        let kind = BusKind::from_code(code as i64)
            .filter(|_| code.fract() == 0.0)
            .ok_or_else(|| c.range(1, code, "1 (PQ), 2 (PV), 3 (slack), 4 (isolated)"))?;
        let (pd, qd, gs, bs) = (c.power(2)?, c.power(3)?, c.power(4)?, c.power(5)?);
        let area = c.num(6)?;
        let vm = c.finite(7)?;
        if vm < 0.0 {
            return Err(c.range(7, vm, ">= 0"));
        }
        let va = c.finite(8)?;
        let base_kv = c.finite(9)?;
        if base_kv < 0.0 {
            return Err(c.range(9, base_kv, ">= 0"));
        }
        net.buses.push(Bus {
            number,
            name: String::new(),
            kind,
            base_kv,
            area: if area.is_finite() && area >= 0.0 {
                area as u32
            } else {
                0
            },
            vm_pu: vm,
            va_rad: va.to_radians(),
        });
        let id = DeviceId {
            bus: number,
            id: "1".into(),
        };
        if pd != 0.0 || qd != 0.0 {
            net.loads.push(Load {
                id: id.clone(),
                in_service: true,
                p_pu: pd / sbase,
                q_pu: qd / sbase,
                ip_pu: 0.0,
                iq_pu: 0.0,
                yp_pu: 0.0,
                yq_pu: 0.0,
            });
        }
        if gs != 0.0 || bs != 0.0 {
            net.shunts.push(Shunt {
                id,
                in_service: true,
                g_pu: gs / sbase,
                b_pu: bs / sbase,
            });
        }
    }
    let known: std::collections::HashSet<u32> = net.buses.iter().map(|b| b.number).collect();
    let check_bus = |c: &Cells, col: usize, b: u32| {
        if known.contains(&b) {
            Ok(())
        } else {
            Err(NetworkError::from(RecordError {
                file: file.into(),
                line: c.line,
                record: c.record(),
                field: c.cols[col].into(),
                value: b.to_string(),
                message: "no such bus in mpc.bus".into(),
                allowed: String::new(),
            }))
        }
    };

    let mut per_bus: HashMap<u32, usize> = HashMap::new();
    for (index, (line, row)) in get("gen")?.rows.iter().enumerate() {
        let c = Cells {
            file,
            what: "gen",
            cols: &GEN_COLS,
            index,
            line: *line,
            row,
        };
        let bus = c.bus(0)?;
        check_bus(&c, 0, bus)?;
        let (pg, qg) = (c.power(1)?, c.power(2)?);
        let (qmax, qmin) = (c.num(3)?, c.num(4)?);
        if qmax.is_nan() || qmin.is_nan() || qmin > qmax {
            return Err(c.range(4, qmin, "QMIN <= QMAX (either may be ±Inf)"));
        }
        let vg = c.finite(5)?;
        if vg <= 0.0 {
            return Err(c.range(5, vg, "> 0"));
        }
        let mbase = c.finite(6)?;
        let status = c.finite(7)?;
        let n = per_bus.entry(bus).or_default();
        *n += 1;
        net.generators.push(Generator {
            id: DeviceId {
                bus,
                id: n.to_string(),
            },
            in_service: status > 0.0,
            p_pu: pg / sbase,
            q_pu: qg / sbase,
            q_max_pu: qmax / sbase,
            q_min_pu: qmin / sbase,
            v_set_pu: vg,
            mbase_mva: if mbase > 0.0 { mbase } else { sbase },
            zsource_mbase: None,
        });
    }

    let mut per_pair: HashMap<(u32, u32), usize> = HashMap::new();
    for (index, (line, row)) in get("branch")?.rows.iter().enumerate() {
        let c = Cells {
            file,
            what: "branch",
            cols: &BRANCH_COLS,
            index,
            line: *line,
            row,
        };
        let (from, to) = (c.bus(0)?, c.bus(1)?);
        check_bus(&c, 0, from)?;
        check_bus(&c, 1, to)?;
        if from == to {
            return Err(c.range(1, to as f64, "a bus other than F_BUS"));
        }
        let (r, x, b) = (c.finite(2)?, c.finite(3)?, c.finite(4)?);
        if r == 0.0 && x == 0.0 {
            return Err(c.range(3, x, "BR_R and BR_X not both 0"));
        }
        let tap = c.finite(8)?;
        if tap != 0.0 && !(0.1..=10.0).contains(&tap) {
            return Err(c.range(8, tap, "0 (means 1) or 0.1 to 10"));
        }
        let shift = c.finite(9)?;
        let status = c.finite(10)?;
        // MATPOWER's branch status is 1 (in service) or 0 (out); a generator's is > 0 or not.
        if status != 0.0 && status != 1.0 {
            return Err(c.range(10, status, "0 (out of service) or 1 (in service)"));
        }
        let n = per_pair.entry((from, to)).or_default();
        *n += 1;
        net.branches.push(Branch {
            id: BranchId {
                from,
                to,
                ckt: n.to_string(),
            },
            kind: if tap != 0.0 || shift != 0.0 {
                BranchKind::Transformer {
                    three_winding: None,
                }
            } else {
                BranchKind::Line
            },
            in_service: status > 0.0,
            r_pu: r,
            x_pu: x,
            b_pu: b,
            tap: if tap == 0.0 { 1.0 } else { tap },
            shift_rad: shift.to_radians(),
            y_from_pu: Complex64::default(),
            y_to_pu: Complex64::default(),
        });
    }
    net.check().map_err(|e| match e {
        NetworkError::Topology(m) => NetworkError::Topology(format!("{file}: {m}")),
        e => e,
    })?;
    Ok(Read {
        network: net,
        warnings,
    })
}
