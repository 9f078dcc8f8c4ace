//! PSS/E RAW files, versions 32 to 35: case identification, bus, load, fixed shunt,
//! generator, non-transformer branch and transformer (two- and three-winding) data. Every
//! other section is skipped with a warning naming it.
//!
//! Layouts (0-based field positions that differ by version):
//! - bus `I, 'NAME', BASKV, IDE, AREA, ZONE, OWNER, VM, VA[, NVHI, NVLO, EVHI, EVLO]` (the
//!   voltage limits from v33 on; v31's `GL, BL` in the bus record are not accepted);
//! - load `I, ID, STATUS, AREA, ZONE, PL, QL, IP, IQ, YP, YQ, …` (later fields, which grow
//!   with the version, are not read);
//! - generator `I, ID, PG, QG, QT, QB, VS, IREG, [NREG (v35),] MBASE, ZR, ZX, RT, XT, GTAP,
//!   STAT, …`;
//! - branch `I, J, CKT, R, X, B, RATEA, RATEB, RATEC, GI, BI, GJ, BJ, ST, …` (v32, v33) or
//!   `I, J, CKT, R, X, B, 'NAME', RATE1…RATE12, GI, BI, GJ, BJ, ST, …` (v34, v35);
//! - transformer: four lines (two windings, `K` = 0) or five (three windings).
//!
//! A section ends with a line whose first field is `0` (`0 / END OF BUS DATA, BEGIN LOAD
//! DATA`); the next section is the one the comment names when it names one, else the next
//! in the version's order. `Q` ends the data. Lines starting `@!` (v35 field headers) are
//! comments; v35's system-wide data (after the case identification) is skipped.

use num_complex::Complex64;

use crate::model::*;
use crate::text::{comment, quotes_closed, tokens, Field};
use crate::{NetworkError, Read, RecordError, Warning, WarningKind};

/// The sections of a RAW file in order, as (name in messages, name in `BEGIN … DATA`).
fn sections(version: u32) -> Vec<&'static str> {
    let mut s = vec!["bus", "load", "fixed shunt", "generator", "branch"];
    if version >= 34 {
        s.push("system switching device");
    }
    s.extend([
        "transformer",
        "area interchange",
        "two-terminal dc",
        "vsc dc",
        "impedance correction",
        "multi-terminal dc",
        "multi-section line",
        "zone",
        "inter-area transfer",
        "owner",
        "facts device",
        "switched shunt",
        "gne device",
    ]);
    if version >= 33 {
        s.push("induction machine");
    }
    if version >= 34 {
        s.push("substation");
    }
    s
}

/// The section a terminator's comment (`END OF BUS DATA, BEGIN LOAD DATA`) names next.
fn named_next(comment: &str, version: u32) -> Option<usize> {
    let up = comment.to_ascii_uppercase();
    let begin = up.split("BEGIN").nth(1)?;
    let name = begin.split("DATA").next()?.trim().replace(['_'], " ");
    let list = sections(version);
    let key = |s: &str| {
        s.to_ascii_uppercase()
            .replace("INTERCHANGE", "")
            .replace(" DEVICE", "")
            .replace("SYSTEM ", "")
            .trim()
            .to_string()
    };
    let want = key(&name);
    list.iter().position(|s| key(s) == want)
}

/// One record (possibly several lines) with its fields.
struct Rec<'a> {
    file: &'a str,
    line: usize,
    record: String,
    f: Vec<Field>,
}

impl Rec<'_> {
    fn err(&self, field: &str, value: &str, message: &str, allowed: &str) -> NetworkError {
        NetworkError::from(RecordError {
            file: self.file.into(),
            line: self.line,
            record: self.record.clone(),
            field: field.into(),
            value: value.into(),
            message: message.into(),
            allowed: allowed.into(),
        })
    }

    fn text(&self, i: usize) -> Option<&str> {
        self.f.get(i).and_then(|x| x.as_deref()).map(str::trim)
    }

    fn real_or(&self, i: usize, name: &str, default: f64) -> Result<f64, NetworkError> {
        match self.text(i) {
            None | Some("") => Ok(default),
            Some(s) => s
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| self.err(name, s, "not a finite number", "")),
        }
    }

    fn real(&self, i: usize, name: &str) -> Result<f64, NetworkError> {
        match self.text(i) {
            None | Some("") => Err(self.err(name, "", "missing", "a number")),
            Some(_) => self.real_or(i, name, 0.0),
        }
    }

    fn int_or(
        &self,
        i: usize,
        name: &str,
        default: i64,
        allowed: &str,
    ) -> Result<i64, NetworkError> {
        match self.text(i) {
            None | Some("") => Ok(default),
            Some(s) => s
                .parse::<i64>()
                .ok()
                .or_else(|| {
                    // Some writers put integers as `1.0`.
                    s.parse::<f64>()
                        .ok()
                        .filter(|v| v.fract() == 0.0 && v.abs() < 1e15)
                        .map(|v| v as i64)
                })
                .ok_or_else(|| self.err(name, s, "not an integer", allowed)),
        }
    }

    fn choice(
        &self,
        i: usize,
        name: &str,
        default: i64,
        allowed: &[i64],
    ) -> Result<i64, NetworkError> {
        let list = allowed
            .iter()
            .map(i64::to_string)
            .collect::<Vec<_>>()
            .join(", ");
        let v = self.int_or(i, name, default, &list)?;
        if allowed.contains(&v) {
            Ok(v)
        } else {
            Err(self.err(name, &v.to_string(), "out of range", &list))
        }
    }

    /// A bus number field (1 to 999 997); `J` of a branch may be negative (metered end).
    fn bus(&self, i: usize, name: &str, signed: bool) -> Result<u32, NetworkError> {
        let allowed = "1 to 999997";
        match self.text(i) {
            None | Some("") => Err(self.err(name, "", "missing", allowed)),
            Some(_) => {
                let v = self.int_or(i, name, 0, allowed)?;
                let v = if signed { v.abs() } else { v };
                if (1..=999_997).contains(&v) {
                    Ok(v as u32)
                } else {
                    Err(self.err(name, &v.to_string(), "out of range", allowed))
                }
            }
        }
    }

    fn id(&self, i: usize, default: &str) -> String {
        match self.text(i) {
            None | Some("") => default.into(),
            Some(s) => s.to_string(),
        }
    }
}

/// Lines of the file with their numbers, without `@!` comments.
struct Cursor<'a> {
    lines: Vec<(usize, &'a str)>,
    pos: usize,
}

impl<'a> Cursor<'a> {
    fn next(&mut self) -> Option<(usize, &'a str)> {
        let l = self.lines.get(self.pos).copied();
        self.pos += 1;
        l
    }
    /// The next line that is not blank.
    fn next_data(&mut self) -> Option<(usize, &'a str)> {
        loop {
            let (n, l) = self.next()?;
            if !l.trim().is_empty() {
                return Some((n, l));
            }
        }
    }
}

fn is_end_of_section(line: &str) -> bool {
    matches!(tokens(line).fields.first(), Some(Some(s)) if s == "0")
}

fn is_end_of_data(line: &str) -> bool {
    matches!(tokens(line).fields.first(), Some(Some(s)) if s.eq_ignore_ascii_case("Q"))
}

/// Read a RAW file from `text` (named `file` in messages).
pub fn parse(text: &str, file: &str) -> Result<Read, NetworkError> {
    let mut cur = Cursor {
        lines: text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l))
            .filter(|(_, l)| !l.trim_start().starts_with("@!"))
            .collect(),
        pos: 0,
    };
    let mut warnings = Vec::new();

    // Case identification: IC, SBASE, REV, XFRRAT, NXFRAT, BASFRQ, then two title lines.
    let (ln, first) = cur.next_data().ok_or_else(|| {
        NetworkError::from(RecordError {
            file: file.into(),
            line: 1,
            record: "case identification".into(),
            field: "SBASE".into(),
            value: String::new(),
            message: "the file is empty".into(),
            allowed: String::new(),
        })
    })?;
    quotes_closed(file, ln, "case identification", first)?;
    let id = Rec {
        file,
        line: ln,
        record: "case identification".into(),
        f: tokens(first).fields,
    };
    id.choice(0, "IC", 0, &[0, 1])?;
    let sbase = id.real_or(1, "SBASE", 100.0)?;
    if sbase <= 0.0 {
        return Err(id.err("SBASE", &sbase.to_string(), "out of range", "> 0"));
    }
    let version = id.int_or(2, "REV", 0, "32, 33, 34, 35")?;
    if !(32..=35).contains(&version) {
        return Err(id.err(
            "REV",
            id.text(2).unwrap_or(""),
            "unsupported RAW version (or missing)",
            "32, 33, 34, 35",
        ));
    }
    let version = version as u32;
    let basfrq = id.real_or(5, "BASFRQ", 0.0)?;
    if !(basfrq == 0.0 || (basfrq > 0.0 && basfrq <= 1000.0)) {
        return Err(id.err(
            "BASFRQ",
            &basfrq.to_string(),
            "out of range",
            "0 (unset) or (0, 1000] Hz",
        ));
    }
    cur.next();
    cur.next();

    let mut net = Network {
        sbase_mva: sbase,
        f_nominal_hz: (basfrq > 0.0).then_some(basfrq),
        ..Default::default()
    };
    let list = sections(version);

    // v35: system-wide data (GENERAL, GAUSS, NEWTON, ... lines) before the buses.
    if version >= 35 {
        let save = cur.pos;
        if let Some((ln, l)) = cur.next_data() {
            let word = l
                .trim_start()
                .chars()
                .next()
                .is_some_and(|c| c.is_ascii_alphabetic());
            if word && !is_end_of_data(l) {
                let mut n = 1;
                while let Some((_, l)) = cur.next_data() {
                    if is_end_of_section(l) {
                        break;
                    }
                    n += 1;
                }
                warnings.push(Warning {
                    file: file.into(),
                    line: ln,
                    kind: WarningKind::SkippedSection {
                        section: "system-wide".into(),
                        lines: n,
                    },
                });
            } else if !(is_end_of_section(l)
                && comment(l).to_ascii_uppercase().contains("SYSTEM-WIDE"))
            {
                // No system-wide data (not even an empty section): the buses start here.
                cur.pos = save;
            }
        }
    }

    let mut section = 0usize;
    let mut star_next = 0u32;
    let mut three_winding: Vec<(Rec, [Rec; 4])> = Vec::new();
    let (mut switched, mut switched_line) = (0usize, 0usize);
    'sections: while section < list.len() {
        let name = list[section];
        let mut start_line = 0;
        let mut skipped = 0usize;
        loop {
            let Some((ln, l)) = cur.next_data() else {
                break 'sections;
            };
            if is_end_of_data(l) {
                if skipped > 0 {
                    warnings.push(skip_warning(file, start_line, name, skipped));
                }
                break 'sections;
            }
            if is_end_of_section(l) {
                if skipped > 0 {
                    warnings.push(skip_warning(file, start_line, name, skipped));
                }
                section = match named_next(comment(l), version) {
                    Some(k) if k > section => k,
                    _ => section + 1,
                };
                continue 'sections;
            }
            quotes_closed(file, ln, &format!("{name} record"), l)?;
            let rec = |record: String| Rec {
                file,
                line: ln,
                record,
                f: tokens(l).fields,
            };
            match name {
                "bus" => net.buses.push(bus(&rec("bus record".into()))?),
                "load" => net.loads.push(load(&rec("load record".into()), sbase)?),
                "fixed shunt" => net
                    .shunts
                    .push(shunt(&rec("fixed shunt record".into()), sbase)?),
                "generator" => {
                    let r = rec("generator record".into());
                    let (g, ignored) = generator(&r, sbase, version)?;
                    if let Some(m) = ignored {
                        warnings.push(Warning {
                            file: file.into(),
                            line: ln,
                            kind: WarningKind::Ignored {
                                record: format!("generator {}", g.id),
                                message: m,
                            },
                        });
                    }
                    net.generators.push(g);
                }
                "branch" => net
                    .branches
                    .push(line_branch(&rec("branch record".into()), version)?),
                "transformer" => {
                    let r1 = rec("transformer record".into());
                    let i = r1.bus(0, "I", false)?;
                    let j = r1.bus(1, "J", true)?;
                    let k = r1.int_or(2, "K", 0, "0 or a bus number")?.unsigned_abs() as u32;
                    let ckt = r1.id(3, "1");
                    let what = if k == 0 {
                        format!("transformer {i}-{j} '{ckt}'")
                    } else {
                        format!("three-winding transformer {i}-{j}-{k} '{ckt}'")
                    };
                    let lines = if k == 0 { 3 } else { 4 };
                    let r1 = Rec {
                        record: what.clone(),
                        ..r1
                    };
                    let mut more: Vec<Rec> = Vec::new();
                    for n in 0..lines {
                        let Some((ln2, l2)) = cur.next() else {
                            return Err(r1.err(
                                &format!("line {}", n + 2),
                                "",
                                &format!("the file ends inside {what}"),
                                &format!("{} lines per record", lines + 1),
                            ));
                        };
                        let record = format!("{what}, line {}", n + 2);
                        quotes_closed(file, ln2, &record, l2)?;
                        more.push(Rec {
                            file,
                            line: ln2,
                            record,
                            f: tokens(l2).fields,
                        });
                    }
                    if k == 0 {
                        let more: [Rec; 3] = more.try_into().unwrap_or_else(|_| unreachable!());
                        net.branches.push(two_winding(&r1, &more, &net, sbase)?);
                    } else {
                        let more: [Rec; 4] = more.try_into().unwrap_or_else(|_| unreachable!());
                        three_winding.push((r1, more));
                    }
                }
                "switched shunt" if version != 34 => {
                    let r = rec("switched shunt record".into());
                    let sh = switched_shunt(&r, sbase, version)?;
                    if switched == 0 {
                        switched_line = ln;
                    }
                    switched += 1;
                    net.shunts.push(sh);
                }
                _ => {
                    if skipped == 0 {
                        start_line = ln;
                    }
                    skipped += 1;
                }
            }
        }
    }
    if switched > 0 {
        warnings.push(Warning {
            file: file.into(),
            line: switched_line,
            kind: WarningKind::Ignored {
                record: format!("{switched} switched shunt{}", if switched == 1 { "" } else { "s" }),
                message: "held at their initial susceptance BINIT: their voltage control (MODSW) is not modelled".into(),
            },
        });
    }
    // Three-winding transformers need every bus (and the largest number) first.
    let max_bus = net.buses.iter().map(|b| b.number).max().unwrap_or(0);
    let star_base = 10u32
        .pow((max_bus as f64 + 1.0).log10().ceil() as u32)
        .max(10);
    for (r1, more) in &three_winding {
        star_next += 1;
        let star = star_base
            .checked_add(star_next)
            .ok_or_else(|| r1.err("K", "", "no bus number left for the star point", ""))?;
        three(r1, more, &mut net, sbase, star)?;
    }
    // Bus references.
    let idx = net.bus_index();
    if idx.len() != net.buses.len() {
        let mut seen = std::collections::HashSet::new();
        let b = net
            .buses
            .iter()
            .find(|b| !seen.insert(b.number))
            .map(|b| b.number)
            .unwrap_or(0);
        return Err(NetworkError::Topology(format!(
            "{file}: bus {b} is defined twice"
        )));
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

fn skip_warning(file: &str, line: usize, section: &str, lines: usize) -> Warning {
    Warning {
        file: file.into(),
        line,
        kind: WarningKind::SkippedSection {
            section: section.into(),
            lines,
        },
    }
}

fn bus(r: &Rec) -> Result<Bus, NetworkError> {
    let number = r.bus(0, "I", false)?;
    let r = Rec {
        record: format!("bus {number}"),
        f: r.f.clone(),
        ..*r
    };
    let base_kv = r.real_or(2, "BASKV", 0.0)?;
    if base_kv < 0.0 {
        return Err(r.err("BASKV", &base_kv.to_string(), "out of range", ">= 0"));
    }
    let kind = BusKind::from_code(r.choice(3, "IDE", 1, &[1, 2, 3, 4])?).expect("checked");
    let area = r.int_or(4, "AREA", 1, "1 to 9999")?;
    let vm = r.real_or(7, "VM", 1.0)?;
    if vm < 0.0 {
        return Err(r.err("VM", &vm.to_string(), "out of range", ">= 0"));
    }
    let va = r.real_or(8, "VA", 0.0)?;
    Ok(Bus {
        number,
        name: r.id(1, ""),
        kind,
        base_kv,
        area: area.clamp(0, u32::MAX as i64) as u32,
        vm_pu: vm,
        va_rad: va.to_radians(),
    })
}

fn load(r: &Rec, sbase: f64) -> Result<Load, NetworkError> {
    let bus = r.bus(0, "I", false)?;
    let id = DeviceId {
        bus,
        id: r.id(1, "1"),
    };
    let r = Rec {
        record: format!("load {id}"),
        f: r.f.clone(),
        ..*r
    };
    let status = r.choice(2, "STATUS", 1, &[0, 1])?;
    Ok(Load {
        in_service: status == 1,
        p_pu: r.real_or(5, "PL", 0.0)? / sbase,
        q_pu: r.real_or(6, "QL", 0.0)? / sbase,
        ip_pu: r.real_or(7, "IP", 0.0)? / sbase,
        iq_pu: r.real_or(8, "IQ", 0.0)? / sbase,
        yp_pu: r.real_or(9, "YP", 0.0)? / sbase,
        // PSS/E: YQ < 0 for an inductive load (it is a susceptance); the model's yq is the
        // reactive power drawn at 1 pu (> 0 inductive), as for QL and IQ.
        yq_pu: -r.real_or(10, "YQ", 0.0)? / sbase,
        id,
    })
}

fn shunt(r: &Rec, sbase: f64) -> Result<Shunt, NetworkError> {
    let bus = r.bus(0, "I", false)?;
    let id = DeviceId {
        bus,
        id: r.id(1, "1"),
    };
    let r = Rec {
        record: format!("fixed shunt {id}"),
        f: r.f.clone(),
        ..*r
    };
    let status = r.choice(2, "STATUS", 1, &[0, 1])?;
    Ok(Shunt {
        in_service: status == 1,
        g_pu: r.real_or(3, "GL", 0.0)? / sbase,
        b_pu: r.real_or(4, "BL", 0.0)? / sbase,
        id,
    })
}

/// A generator and, when the record has something not modelled, what.
fn generator(
    r: &Rec,
    sbase: f64,
    version: u32,
) -> Result<(Generator, Option<String>), NetworkError> {
    let bus = r.bus(0, "I", false)?;
    let id = DeviceId {
        bus,
        id: r.id(1, "1"),
    };
    let r = Rec {
        record: format!("generator {id}"),
        f: r.f.clone(),
        ..*r
    };
    let o = usize::from(version >= 35); // NREG
    let pg = r.real_or(2, "PG", 0.0)?;
    let qg = r.real_or(3, "QG", 0.0)?;
    let qt = r.real_or(4, "QT", 9999.0)?;
    let qb = r.real_or(5, "QB", -9999.0)?;
    if qb > qt {
        return Err(r.err("QB", &qb.to_string(), "above QT", &format!("<= QT = {qt}")));
    }
    let vs = r.real_or(6, "VS", 1.0)?;
    if vs <= 0.0 {
        return Err(r.err("VS", &vs.to_string(), "out of range", "> 0"));
    }
    let ireg = r.int_or(7, "IREG", 0, "0 or a bus number")?;
    let mbase = r.real_or(8 + o, "MBASE", sbase)?;
    if mbase <= 0.0 {
        return Err(r.err("MBASE", &mbase.to_string(), "out of range", "> 0"));
    }
    let zr = r.real_or(9 + o, "ZR", 0.0)?;
    let zx = r.real_or(10 + o, "ZX", 1.0)?;
    let rt = r.real_or(11 + o, "RT", 0.0)?;
    let xt = r.real_or(12 + o, "XT", 0.0)?;
    let stat = r.choice(14 + o, "STAT", 1, &[0, 1])?;
    let mut ignored = Vec::new();
    if ireg != 0 && ireg != bus as i64 {
        ignored.push(format!(
            "remote voltage control of bus {ireg} (IREG) not modelled: it holds its own bus"
        ));
    }
    if rt != 0.0 || xt != 0.0 {
        ignored.push("step-up transformer in the generator record (RT, XT) not modelled".into());
    }
    Ok((
        Generator {
            id,
            in_service: stat == 1,
            p_pu: pg / sbase,
            q_pu: qg / sbase,
            q_max_pu: qt / sbase,
            q_min_pu: qb / sbase,
            v_set_pu: vs,
            mbase_mva: mbase,
            zsource_mbase: Some(Complex64::new(zr, zx)),
        },
        (!ignored.is_empty()).then(|| ignored.join("; ")),
    ))
}

/// A switched shunt held at `BINIT` (MVAr at 1 pu) as a fixed shunt `BUS:switched ID`:
/// v32 and v33 `I, MODSW, ADJM, STAT, VSWHI, VSWLO, SWREM, RMPCT, RMIDNT, BINIT, N1, B1, …`,
/// v35 `I, ID, MODSW, ADJM, STAT, VSWHI, VSWLO, SWREG, NREG, RMPCT, RMIDNT, BINIT, S1, …`.
/// (v34 switched shunts are skipped with a warning: their layout is not checked.)
fn switched_shunt(r: &Rec, sbase: f64, version: u32) -> Result<Shunt, NetworkError> {
    let bus = r.bus(0, "I", false)?;
    let v35 = version >= 35;
    let name = if v35 { r.id(1, "1") } else { "1".into() };
    let id = DeviceId {
        bus,
        id: format!("switched {name}"),
    };
    let r = Rec {
        record: format!("switched shunt {bus}:{name}"),
        f: r.f.clone(),
        ..*r
    };
    let stat = r.choice(if v35 { 4 } else { 3 }, "STAT", 1, &[0, 1])?;
    let binit = r.real_or(if v35 { 11 } else { 9 }, "BINIT", 0.0)?;
    Ok(Shunt {
        id,
        in_service: stat == 1,
        g_pu: 0.0,
        b_pu: binit / sbase,
    })
}

fn line_branch(r: &Rec, version: u32) -> Result<Branch, NetworkError> {
    let from = r.bus(0, "I", false)?;
    let to = r.bus(1, "J", true)?;
    let id = BranchId {
        from,
        to,
        ckt: r.id(2, "1"),
    };
    let r = Rec {
        record: format!("branch {id}"),
        f: r.f.clone(),
        ..*r
    };
    let rr = r.real_or(3, "R", 0.0)?;
    let x = r.real(4, "X")?;
    if rr == 0.0 && x == 0.0 {
        return Err(r.err(
            "X",
            "0",
            "R and X both zero (a zero-impedance line is not supported)",
            "R or X non-zero",
        ));
    }
    let b = r.real_or(5, "B", 0.0)?;
    let s = if version >= 34 { 19 } else { 9 };
    let (gi, bi) = (r.real_or(s, "GI", 0.0)?, r.real_or(s + 1, "BI", 0.0)?);
    let (gj, bj) = (r.real_or(s + 2, "GJ", 0.0)?, r.real_or(s + 3, "BJ", 0.0)?);
    let st = r.choice(s + 4, "ST", 1, &[0, 1])?;
    Ok(Branch {
        id,
        kind: BranchKind::Line,
        in_service: st == 1,
        r_pu: rr,
        x_pu: x,
        b_pu: b,
        tap: 1.0,
        shift_rad: 0.0,
        y_from_pu: Complex64::new(gi, bi),
        y_to_pu: Complex64::new(gj, bj),
    })
}

/// Base kV of a bus of the network read so far.
fn base_kv(net: &Network, r: &Rec, field: &str, bus: u32) -> Result<f64, NetworkError> {
    net.buses
        .iter()
        .find(|b| b.number == bus)
        .map(|b| b.base_kv)
        .ok_or_else(|| r.err(field, &bus.to_string(), "no such bus in the bus data", ""))
}

/// Units of a transformer record.
struct Codes {
    cw: i64,
    cz: i64,
    cm: i64,
}

/// Winding `w`'s off-nominal ratio in pu of its bus base (eq. N9): `WINDV` as is (CW = 1),
/// `WINDV/BASKV` (CW = 2), `WINDV·NOMV/BASKV` (CW = 3; NOMV = 0 means BASKV).
fn ratio(
    r: &Rec,
    c: &Codes,
    windv: f64,
    nomv: f64,
    bus_kv: f64,
    w: usize,
) -> Result<f64, NetworkError> {
    let t = match c.cw {
        1 => windv,
        _ => {
            if bus_kv <= 0.0 {
                return Err(r.err(
                    &format!("WINDV{w}"),
                    &windv.to_string(),
                    &format!(
                        "CW = {} needs the winding's bus base voltage (BASKV), which is 0",
                        c.cw
                    ),
                    "a bus with BASKV > 0, or CW = 1",
                ));
            }
            let nom = if c.cw == 3 {
                if nomv > 0.0 {
                    nomv
                } else {
                    bus_kv
                }
            } else {
                1.0
            };
            windv * nom / bus_kv
        }
    };
    if t > 0.0 && t.is_finite() {
        Ok(t)
    } else {
        Err(r.err(
            &format!("WINDV{w}"),
            &windv.to_string(),
            "the ratio must be > 0",
            "> 0",
        ))
    }
}

/// `R + jX` of a winding pair on the system base (eq. N10): as is (CZ = 1); on `SBASEij`
/// and the winding voltage `NOMV` (CZ = 2); load loss in W and |Z| (CZ = 3).
#[allow(clippy::too_many_arguments)]
fn impedance(
    r: &Rec,
    c: &Codes,
    (rr, x, sb): (f64, f64, f64),
    nomv: f64,
    bus_kv: f64,
    sbase: f64,
    pair: &str,
) -> Result<Complex64, NetworkError> {
    if c.cz == 1 {
        return Ok(Complex64::new(rr, x));
    }
    if sb <= 0.0 {
        return Err(r.err(
            &format!("SBASE{pair}"),
            &sb.to_string(),
            "out of range",
            "> 0",
        ));
    }
    let (rr, x) = if c.cz == 3 {
        let rw = rr * 1e-6 / sb;
        if x < rw {
            return Err(r.err(
                &format!("X{pair}"),
                &x.to_string(),
                "|Z| below the resistance from the load loss",
                &format!(">= {rw}"),
            ));
        }
        (rw, (x * x - rw * rw).sqrt())
    } else {
        (rr, x)
    };
    if bus_kv <= 0.0 {
        return Err(r.err(
            &format!("R{pair}"),
            &rr.to_string(),
            &format!(
                "CZ = {} needs the bus base voltage (BASKV), which is 0",
                c.cz
            ),
            "a bus with BASKV > 0, or CZ = 1",
        ));
    }
    let nom = if nomv > 0.0 { nomv } else { bus_kv };
    let k = (nom * nom / sb) / (bus_kv * bus_kv / sbase);
    Ok(Complex64::new(rr * k, x * k))
}

/// The magnetising admittance on the system base at winding 1's bus (eq. N11).
fn magnetising(
    r: &Rec,
    c: &Codes,
    sb12: f64,
    nomv1: f64,
    bus_kv: f64,
    sbase: f64,
) -> Result<Complex64, NetworkError> {
    let (m1, m2) = (r.real_or(7, "MAG1", 0.0)?, r.real_or(8, "MAG2", 0.0)?);
    if c.cm == 1 {
        return Ok(Complex64::new(m1, m2));
    }
    if m1 == 0.0 && m2 == 0.0 {
        return Ok(Complex64::default());
    }
    if sb12 <= 0.0 || bus_kv <= 0.0 {
        return Err(r.err(
            "MAG1",
            &m1.to_string(),
            "CM = 2 needs SBASE1-2 > 0 and the bus base voltage",
            "CM = 1, or SBASE1-2 and BASKV > 0",
        ));
    }
    let g = m1 * 1e-6 / sb12;
    if m2 < g {
        return Err(r.err(
            "MAG2",
            &m2.to_string(),
            "exciting current below the no-load loss",
            &format!(">= {g}"),
        ));
    }
    let b = -(m2 * m2 - g * g).sqrt();
    let nom = if nomv1 > 0.0 { nomv1 } else { bus_kv };
    // Admittance: the inverse of the impedance conversion.
    let k = (bus_kv * bus_kv / sbase) / (nom * nom / sb12);
    Ok(Complex64::new(g * k, b * k))
}

fn codes(r: &Rec) -> Result<Codes, NetworkError> {
    Ok(Codes {
        cw: r.choice(4, "CW", 1, &[1, 2, 3])?,
        cz: r.choice(5, "CZ", 1, &[1, 2, 3])?,
        cm: r.choice(6, "CM", 1, &[1, 2])?,
    })
}

/// A two-winding transformer as a π branch (eqs. N2, N9–N11): ratio `t1/t2` at winding 1,
/// impedance `z/t2²` (the impedance sits between the two ideal windings).
fn two_winding(
    r1: &Rec,
    more: &[Rec; 3],
    net: &Network,
    sbase: f64,
) -> Result<Branch, NetworkError> {
    let from = r1.bus(0, "I", false)?;
    let to = r1.bus(1, "J", true)?;
    let c = codes(r1)?;
    let stat = r1.choice(11, "STAT", 1, &[0, 1, 2, 3, 4])?;
    let [l2, l3, l4] = more;
    let kv_i = base_kv(net, r1, "I", from)?;
    let kv_j = base_kv(net, r1, "J", to)?;
    let default_windv = |kv: f64| if c.cw == 2 { kv } else { 1.0 };
    let windv1 = l3.real_or(0, "WINDV1", default_windv(kv_i))?;
    let nomv1 = l3.real_or(1, "NOMV1", 0.0)?;
    let ang1 = l3.real_or(2, "ANG1", 0.0)?;
    let windv2 = l4.real_or(0, "WINDV2", default_windv(kv_j))?;
    let nomv2 = l4.real_or(1, "NOMV2", 0.0)?;
    let t1 = ratio(l3, &c, windv1, nomv1, kv_i, 1)?;
    let t2 = ratio(l4, &c, windv2, nomv2, kv_j, 2)?;
    let rr = l2.real_or(0, "R1-2", 0.0)?;
    let x = l2.real(1, "X1-2")?;
    let sb = l2.real_or(2, "SBASE1-2", sbase)?;
    let z = impedance(l2, &c, (rr, x, sb), nomv1, kv_i, sbase, "1-2")?;
    if z.norm() == 0.0 {
        return Err(l2.err(
            "X1-2",
            "0",
            "zero impedance is not supported",
            "R1-2 or X1-2 non-zero",
        ));
    }
    let z = z / (t2 * t2);
    let ym = magnetising(r1, &c, sb, nomv1, kv_i, sbase)?;
    Ok(Branch {
        id: BranchId {
            from,
            to,
            ckt: r1.id(3, "1"),
        },
        kind: BranchKind::Transformer {
            three_winding: None,
        },
        in_service: stat != 0,
        r_pu: z.re,
        x_pu: z.im,
        b_pu: 0.0,
        tap: t1 / t2,
        shift_rad: ang1.to_radians(),
        y_from_pu: ym,
        y_to_pu: Complex64::default(),
    })
}

/// A three-winding transformer as three π branches to a new star-point bus numbered
/// `star` (eq. N12).
fn three(
    r1: &Rec,
    more: &[Rec; 4],
    net: &mut Network,
    sbase: f64,
    star: u32,
) -> Result<(), NetworkError> {
    let buses = [
        r1.bus(0, "I", false)?,
        r1.bus(1, "J", true)?,
        r1.bus(2, "K", true)?,
    ];
    let ckt = r1.id(3, "1");
    let c = codes(r1)?;
    let stat = r1.choice(11, "STAT", 1, &[0, 1, 2, 3, 4])?;
    let [l2, w1, w2, w3] = more;
    let kv = [
        base_kv(net, r1, "I", buses[0])?,
        base_kv(net, r1, "J", buses[1])?,
        base_kv(net, r1, "K", buses[2])?,
    ];
    let mut t = [0.0; 3];
    let mut ang = [0.0; 3];
    let mut nomv = [0.0; 3];
    for (w, l) in [w1, w2, w3].into_iter().enumerate() {
        let n = w + 1;
        let windv = l.real_or(0, &format!("WINDV{n}"), if c.cw == 2 { kv[w] } else { 1.0 })?;
        nomv[w] = l.real_or(1, &format!("NOMV{n}"), 0.0)?;
        ang[w] = l.real_or(2, &format!("ANG{n}"), 0.0)?;
        t[w] = ratio(l, &c, windv, nomv[w], kv[w], n)?;
    }
    let pair = |k: usize, name: &str, w: usize| -> Result<Complex64, NetworkError> {
        let rr = l2.real_or(3 * k, &format!("R{name}"), 0.0)?;
        let x = l2.real(3 * k + 1, &format!("X{name}"))?;
        let sb = l2.real_or(3 * k + 2, &format!("SBASE{name}"), sbase)?;
        impedance(l2, &c, (rr, x, sb), nomv[w], kv[w], sbase, name)
    };
    let z12 = pair(0, "1-2", 0)?;
    let z23 = pair(1, "2-3", 1)?;
    let z31 = pair(2, "3-1", 2)?;
    let z = [
        (z12 + z31 - z23) / 2.0,
        (z12 + z23 - z31) / 2.0,
        (z31 + z23 - z12) / 2.0,
    ];
    let vmstar = l2.real_or(9, "VMSTAR", 1.0)?;
    let anstar = l2.real_or(10, "ANSTAR", 0.0)?;
    let sb12 = l2.real_or(2, "SBASE1-2", sbase)?;
    let ym = magnetising(r1, &c, sb12, nomv[0], kv[0], sbase)?;
    let area = net
        .buses
        .iter()
        .find(|b| b.number == buses[0])
        .map_or(0, |b| b.area);
    net.buses.push(Bus {
        number: star,
        name: format!("star {}-{}-{} '{ckt}'", buses[0], buses[1], buses[2]),
        kind: if stat == 0 {
            BusKind::Isolated
        } else {
            BusKind::Pq
        },
        base_kv: 1.0,
        area,
        vm_pu: if vmstar > 0.0 { vmstar } else { 1.0 },
        va_rad: anstar.to_radians(),
    });
    // A star impedance that cancels to rounding (z12 + z31 = z23, as in some test files)
    // is a zero-impedance branch, which the power flow cannot take.
    let scale = z12.norm() + z23.norm() + z31.norm();
    for w in 0..3 {
        if z[w].norm() <= 1e-9 * scale {
            return Err(l2.err(
                "X1-2",
                &format!("{:.3e}", z[w].norm()),
                &format!(
                    "winding {} has zero impedance in the star model (eq. N12: the pair \
                     impedances cancel)",
                    w + 1
                ),
                "pair impedances whose star impedances are not 0 (zero-impedance branches \
                 are not supported)",
            ));
        }
        let out = matches!((stat, w), (0, _) | (4, 0) | (2, 1) | (3, 2));
        net.branches.push(Branch {
            id: BranchId {
                from: buses[w],
                to: star,
                ckt: ckt.clone(),
            },
            kind: BranchKind::Transformer {
                three_winding: Some(ThreeWindingId {
                    buses,
                    ckt: ckt.clone(),
                    winding: w as u8 + 1,
                }),
            },
            in_service: !out,
            r_pu: z[w].re,
            x_pu: z[w].im,
            b_pu: 0.0,
            tap: t[w],
            shift_rad: ang[w].to_radians(),
            y_from_pu: if w == 0 { ym } else { Complex64::default() },
            y_to_pu: Complex64::default(),
        });
    }
    Ok(())
}
