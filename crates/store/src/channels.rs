//! Which analog channel of a record is which of the six signals the relay needs, from the
//! names, units and `ph`/`ccbm` fields that recorders, relays and EMT tools write
//! (docs/comtrade.md §3, "Mapping rules" M1–M9).
//!
//! A channel is classified on its own first ([`classify`]): its quantity (voltage or
//! current) from the unit, else from the name; its role from the name: a phase (A/B/C,
//! R/S/T, R/Y/B, L1/L2/L3 or 1/2/3, with or without an N/G/E suffix), phase to phase, a
//! neutral or residual quantity, a synchronising or bus voltage, or nothing known. Then the
//! record as a whole decides what the single channel cannot ([`propose`]): whether `S` is a
//! phase (only when R and T are there too) or SEL's synchronising voltage `VS`, whether `B`
//! is blue (R/Y/B naming), whether `ph` carries information (not when every channel has the
//! same), and, when there are several sets, which one (the set that is complete, and shared
//! by voltage and current).

use gfmswing_comtrade::{AnalogChannel, Config};

/// Voltage or current.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Quantity {
    Voltage,
    Current,
}

impl Quantity {
    pub fn name(self) -> &'static str {
        match self {
            Quantity::Voltage => "voltage",
            Quantity::Current => "current",
        }
    }
}

/// How a name spells a phase; the record decides what `S` and `B` mean.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PhaseName {
    /// A, B, C (or 1, 2, 3, L1, L2, L3): the phase itself, 0–2.
    Abc(u8),
    /// R, S, T: 0–2 (S may be SEL's synchronising voltage `VS`).
    Rst(u8),
    /// Y of R/Y/B: phase B.
    Yellow,
}

/// What a channel's name says it is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum NameRole {
    Phase(PhaseName),
    PhaseToPhase,
    /// Neutral, ground or residual (`IN`, `IG`, `3I0`, `VN`, `3V0`, `U0`, `IE`).
    Residual,
    /// Synchronising, bus-check or auxiliary voltage (`VSYNC`, `VBUS`, `VX`, `VAUX`, `VREF`).
    Sync,
    Unknown,
}

/// A channel as classified on its own.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Classified {
    pub quantity: Option<Quantity>,
    pub role: NameRole,
    /// The set the channel belongs to: its name without the signal (`LINE1` of `LINE1 IA`),
    /// a trailing set number (`IA2`), and its `ccbm`.
    pub group: String,
}

/// Volts or amperes per unit of `unit`, with the quantity: `V`, `kV`, `MV`, `mV`, `volt(s)`,
/// `kilovolt(s)`; `A`, `kA`, `mA`, `amp(s)`, `ampere(s)`, `kiloamp(s)`. Case is ignored but
/// for `mV`/`MV` and `mA` (milli); `None` if unknown or blank.
pub fn unit_factor(unit: &str) -> Option<(Quantity, f64)> {
    // Cyrillic spellings: В, кВ, А, кА.
    let cyr: String = unit
        .trim()
        .chars()
        .map(|c| match c {
            'В' => 'V',
            'А' => 'A',
            'к' => 'k',
            'м' => 'm',
            c => c,
        })
        .collect();
    let u = cyr.as_str();
    match u {
        "mV" => return Some((Quantity::Voltage, 1e-3)),
        "MV" => return Some((Quantity::Voltage, 1e6)),
        "mA" => return Some((Quantity::Current, 1e-3)),
        _ => {}
    }
    let l = u.to_ascii_lowercase();
    let l = l.strip_suffix("rms").unwrap_or(&l).trim();
    Some(match l {
        "v" | "volt" | "volts" => (Quantity::Voltage, 1.0),
        "kv" | "kilovolt" | "kilovolts" => (Quantity::Voltage, 1e3),
        "a" | "amp" | "amps" | "ampere" | "amperes" => (Quantity::Current, 1.0),
        "ka" | "kiloamp" | "kiloamps" | "kiloampere" | "kiloamperes" => (Quantity::Current, 1e3),
        _ => return None,
    })
}

/// Whether `unit` is one of the standard spellings (`V`, `kV`, `KV`, `MV`, `mV`, `A`, `kA`,
/// `KA`, `mA`); others that [`unit_factor`] reads get a warning.
pub fn standard_unit(unit: &str) -> bool {
    matches!(
        unit.trim(),
        "V" | "kV" | "KV" | "MV" | "mV" | "A" | "kA" | "KA" | "mA"
    )
}

/// Upper-case ASCII words of a name: Cyrillic look-alike letters become Latin (А В С Е),
/// the common Cyrillic and Chinese words for voltage, current, phase, bus, line, zero
/// sequence and synchronising become English ones, every other character separates.
pub fn words(name: &str) -> Vec<String> {
    let mut s = name.to_uppercase();
    for (from, to) in [
        // Chinese (GB names of NR, Sifang, XJ records).
        ("电压", " VOLTAGE "),
        ("电流", " CURRENT "),
        ("零序", " ZERO "),
        ("同期", " SYNC "),
        ("母线", " BUS "),
        ("线路", " LINE "),
        ("开口三角", " ZERO "),
        ("相", " "),
        // Russian.
        ("НАПРЯЖЕНИЕ", " VOLTAGE "),
        ("НАПР", " VOLTAGE "),
        ("ТОК", " CURRENT "),
        ("ФАЗЫ", " "),
        ("ФАЗА", " "),
        ("ФАЗ", " "),
        ("НУЛЕВОЙ", " ZERO "),
        ("ШИН", " BUS "),
    ] {
        s = s.replace(from, to);
    }
    // Cyrillic letters that look like Latin ones count as Latin in a word with Latin letters
    // (`Uа`) or alone (the phase `А`); other non-ASCII letters (`ВЛ`, overhead line)
    // separate words.
    let latin = |c: char| match c {
        'А' => Some('A'),
        'В' => Some('B'),
        'С' => Some('C'),
        'Е' => Some('E'),
        'У' => Some('U'),
        c if c.is_ascii_alphanumeric() => Some(c),
        _ => None,
    };
    let mut out = Vec::new();
    for word in s.split(|c: char| !c.is_alphanumeric()) {
        if word.is_empty() {
            continue;
        }
        let has_ascii = word.chars().any(|c| c.is_ascii_alphanumeric());
        let single = word.chars().count() == 1;
        let mut cur = String::new();
        for c in word.chars() {
            match latin(c) {
                Some(l) if c.is_ascii() || has_ascii || single => cur.push(l),
                _ => {
                    if !cur.is_empty() {
                        out.push(std::mem::take(&mut cur));
                    }
                }
            }
        }
        if !cur.is_empty() {
            out.push(cur);
        }
    }
    out
}

fn quantity_letter(c: u8) -> Option<Quantity> {
    match c {
        b'V' | b'U' => Some(Quantity::Voltage),
        b'I' => Some(Quantity::Current),
        _ => None,
    }
}

fn phase_name(s: &str) -> Option<PhaseName> {
    Some(match s {
        "A" | "1" | "L1" | "PHA" => PhaseName::Abc(0),
        "B" | "2" | "L2" | "PHB" => PhaseName::Abc(1),
        "C" | "3" | "L3" | "PHC" => PhaseName::Abc(2),
        "R" => PhaseName::Rst(0),
        "S" => PhaseName::Rst(1),
        "T" => PhaseName::Rst(2),
        "Y" => PhaseName::Yellow,
        _ => return None,
    })
}

/// A compact signal name (no separators, upper case) such as `VA`, `IL3`, `UL1E`, `VAN`,
/// `EA`, `3I0`, `VAB`, `VSYNC`: its quantity, role and a trailing set number (`IA2`).
pub fn signal(s: &str) -> Option<(Quantity, NameRole, String)> {
    let b = s.as_bytes();
    // Residual with a leading 3: 3I0, 3V0, 3U0, 3IO.
    if let Some(rest) = s.strip_prefix('3') {
        let q = quantity_letter(*rest.as_bytes().first()?)?;
        return matches!(rest.get(1..)?, "0" | "O").then(|| (q, NameRole::Residual, String::new()));
    }
    let first = *b.first()?;
    let rest = s.get(1..)?;
    let q = match first {
        b'E' => {
            // PSCAD's Ea/Eb/Ec; a lone E or IE is earth.
            if matches!(rest, "A" | "B" | "C") {
                Quantity::Voltage
            } else {
                return None;
            }
        }
        c => quantity_letter(c)?,
    };
    let rest = rest.strip_prefix('_').unwrap_or(rest);
    if rest.is_empty() {
        return None;
    }
    match rest {
        "N" | "G" | "E" | "0" | "O" | "RES" | "RESID" | "EN" | "NE" | "GND" | "NEUT" | "P" => {
            return Some((q, NameRole::Residual, String::new()))
        }
        "SYNC" | "SYN" | "SY" | "BUS" | "B1" | "B2" | "X" | "AUX" | "REF" | "SYNCH" | "CHK" => {
            if q == Quantity::Voltage {
                return Some((q, NameRole::Sync, String::new()));
            }
            if rest == "X" || rest == "AUX" || rest == "REF" {
                return Some((q, NameRole::Unknown, String::new()));
            }
        }
        _ => {}
    }
    // Phase to phase: AB, BC, CA (either order), RS, ST, TR, L12, 12, 23, 31 ...
    let pp = rest.strip_prefix('L').unwrap_or(rest);
    if pp.len() == 2 {
        let (x, y) = (pp.as_bytes()[0], pp.as_bytes()[1]);
        let set = |a: &[u8]| a.contains(&x) && a.contains(&y) && x != y;
        if set(b"ABC") || set(b"RST") || set(b"123") {
            return Some((q, NameRole::PhaseToPhase, String::new()));
        }
    }
    // Phase: optional L or PH, the letter, optional N/G/E (to neutral), optional set digits.
    let body = rest
        .strip_prefix("PH")
        .filter(|r| !r.is_empty())
        .unwrap_or(rest);
    let (letter, tail) = if let Some(r) = body.strip_prefix('L') {
        // L1/L2/L3, or L before a letter (`ULA`: U of line-phase A).
        let d = r.get(..1)?;
        let letter = match d {
            "1" | "2" | "3" => format!("L{d}"),
            "A" | "B" | "C" | "R" | "S" | "T" => d.to_string(),
            _ => return None,
        };
        (letter, r.get(1..).unwrap_or(""))
    } else {
        (body.get(..1)?.to_string(), body.get(1..).unwrap_or(""))
    };
    let phase = phase_name(&letter)?;
    let tail = tail.strip_prefix(['N', 'G', 'E']).unwrap_or(tail);
    let numeric = letter.as_bytes()[0].is_ascii_digit() || letter.starts_with('L');
    if tail.is_empty() {
        return Some((q, NameRole::Phase(phase), String::new()));
    }
    // A set number after a letter phase: IA1, VA2 (not after 1/2/3 or L1: "I12" is phase to
    // phase, "IL12" too); or a terminal letter W/X/Y/Z with an optional number (SEL-411L and
    // -487: IAW, IAW1, VAY, VAZ).
    let digits = |t: &str| t.len() <= 2 && t.bytes().all(|c| c.is_ascii_digit());
    let terminal = tail.strip_prefix(['W', 'X', 'Y', 'Z']).is_some_and(digits);
    if !numeric && (digits(tail) || terminal) {
        return Some((q, NameRole::Phase(phase), tail.to_string()));
    }
    None
}

/// Quantity and phase from whole words: `PHASE A VOLTAGE`, `Tension L1`, `A CURRENT`,
/// `Neutral current`, `Bus voltage`.
fn from_words(w: &[String]) -> (Option<Quantity>, NameRole) {
    let has = |list: &[&str]| w.iter().any(|x| list.contains(&x.as_str()));
    let q = if has(&["VOLTAGE", "VOLT", "VOLTS", "TENSION", "SPANNUNG", "VOLTAJE"]) {
        Some(Quantity::Voltage)
    } else if has(&["CURRENT", "AMPS", "AMP", "STROM", "COURANT", "CORRIENTE"]) {
        Some(Quantity::Current)
    } else {
        None
    };
    if has(&["NEUTRAL", "RESIDUAL", "ZERO", "EARTH", "GROUND", "GND"]) {
        return (q, NameRole::Residual);
    }
    let phase = w.iter().find_map(|x| {
        phase_name(x)
            .filter(|p| !matches!(p, PhaseName::Rst(1)) || q.is_some())
            .or_else(|| x.strip_prefix("PH").and_then(phase_name))
    });
    match phase {
        Some(p) if q.is_some() || w.iter().any(|x| x == "PHASE" || x == "PH") => {
            (q, NameRole::Phase(p))
        }
        _ if has(&["SYNC", "SYNCH", "SYNCHRO", "SYNCHRONISING", "CHECK"])
            && q == Some(Quantity::Voltage) =>
        {
            (q, NameRole::Sync)
        }
        _ => (q, NameRole::Unknown),
    }
}

/// Classify one channel by its `ch_id`, `ccbm` and unit (M1–M4; `ph` is the record's
/// business, see [`propose`]).
pub fn classify(c: &AnalogChannel) -> Classified {
    let unit_q = unit_factor(&c.unit).map(|(q, _)| q);
    let w = words(&c.id);
    let mut found: Option<(Quantity, NameRole, String, usize)> = None;
    // The signal is in the last words (prefixes name the bay): try the last word, the last
    // two joined (`V A`, `I L1`), three (`U L1 E`), then suffixes of each word (`LINE1IA`).
    'search: for end in (1..=w.len()).rev() {
        for n in 1..=3.min(end) {
            let joined: String = w[end - n..end].concat();
            if let Some((q, role, set)) = signal(&joined) {
                found = Some((q, role, set, end - n));
                break 'search;
            }
        }
        let word = &w[end - 1];
        for k in 1..word.len().saturating_sub(1) {
            let Some(suffix) = word.get(k..) else {
                continue;
            };
            if let Some((q, role, set)) = signal(suffix) {
                // Only where the prefix ends a word-like part: a digit or a known bay word.
                let prefix = &word[..k];
                let ok = prefix.ends_with(|ch: char| ch.is_ascii_digit())
                    || [
                        "LINE", "BUS", "BAY", "FDR", "FEEDER", "HV", "LV", "MV", "GEN",
                    ]
                    .iter()
                    .any(|p| prefix.ends_with(p));
                if ok && unit_q.is_none_or(|u| u == q) {
                    let mut group: Vec<String> = w[..end - 1].to_vec();
                    group.push(prefix.to_string());
                    let set = format!("{}{set}", group.join(" "));
                    return Classified {
                        quantity: unit_q.or(Some(q)),
                        role,
                        group: with_ccbm(set, &c.ccbm),
                    };
                }
            }
        }
    }
    if let Some((q, role, set, at)) = found {
        // A name's quantity letter that the unit contradicts (an `IA` in volts) is not a
        // signal name.
        if unit_q.is_none_or(|u| u == q) {
            let mut rest: Vec<String> = w[..at].to_vec();
            let tail_start = w.len().min(at + 1);
            rest.extend(w[tail_start..].iter().cloned());
            if !set.is_empty() {
                rest.push(set);
            }
            return Classified {
                quantity: Some(q),
                role,
                group: with_ccbm(rest.join(" "), &c.ccbm),
            };
        }
    }
    let (wq, role) = from_words(&w);
    let (cq, crole) = from_words(&words(&c.ccbm));
    let mut role = if role == NameRole::Unknown {
        crole
    } else {
        role
    };
    // A unit that tells the quantity and one lone phase word (`L2 V` in kV).
    if role == NameRole::Unknown && unit_q.is_some() {
        let phases: Vec<PhaseName> = w
            .iter()
            .filter(|x| !x.bytes().all(|b| b.is_ascii_digit()))
            .filter_map(|x| phase_name(x))
            .collect();
        if let [p] = phases.as_slice() {
            role = NameRole::Phase(*p);
        }
    }
    Classified {
        quantity: unit_q.or(wq).or(cq),
        role,
        group: with_ccbm(String::new(), &c.ccbm),
    }
}

fn with_ccbm(group: String, ccbm: &str) -> String {
    let c = words(ccbm).join(" ");
    match (group.is_empty(), c.is_empty()) {
        (_, true) => group,
        (true, false) => c,
        (false, false) => format!("{group} | {c}"),
    }
}

/// One of the six signals.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Proposal {
    /// The one channel (position in the record's analog channels).
    Found(usize),
    /// Several channels fit equally well.
    Ambiguous(Vec<usize>),
    /// None fits.
    Missing,
}

/// The role of every channel after the record-level rules (M5–M8), and a proposal for each
/// of va, vb, vc, ia, ib, ic (M9).
#[derive(Debug, Clone)]
pub struct RecordRoles {
    pub channels: Vec<Classified>,
    /// Per channel: the phase (0–2) it stands for, if it is a phase channel.
    pub phase: Vec<Option<u8>>,
    pub proposals: [Proposal; 6],
}

/// Classify every channel of `cfg` and propose one per signal, leaving out the channels in
/// `taken` (mapped explicitly).
pub fn propose(cfg: &Config, taken: &[usize]) -> RecordRoles {
    let mut channels: Vec<Classified> = cfg.analog.iter().map(classify).collect();
    // M6: `ph` counts when it tells channels of one quantity apart.
    for q in [Quantity::Voltage, Quantity::Current] {
        let phs: Vec<(usize, &str)> = cfg
            .analog
            .iter()
            .enumerate()
            .filter(|(i, _)| channels[*i].quantity == Some(q))
            .map(|(i, c)| (i, c.phase.trim()))
            .collect();
        let mut distinct: Vec<&str> = phs.iter().map(|p| p.1).collect();
        distinct.sort_unstable();
        distinct.dedup();
        if distinct.len() < 2 {
            continue;
        }
        for (i, ph) in phs {
            let up = ph.to_ascii_uppercase();
            let ph_role = match up.as_str() {
                "N" | "G" | "E" | "0" => Some(NameRole::Residual),
                "AB" | "BC" | "CA" | "BA" | "CB" | "AC" => Some(NameRole::PhaseToPhase),
                _ => phase_name(up.trim_end_matches(['N', 'G']))
                    .or_else(|| phase_name(&up))
                    .map(NameRole::Phase),
            };
            if channels[i].role == NameRole::Unknown {
                if let Some(r) = ph_role {
                    channels[i].role = r;
                }
            }
        }
    }
    // M5: per quantity, R/S/T only when R and T are there too (else S is VS, the
    // synchronising voltage); R/Y/B when Y is there (then B is blue, phase C).
    let mut phase: Vec<Option<u8>> = vec![None; channels.len()];
    for q in [Quantity::Voltage, Quantity::Current] {
        let here = |p: PhaseName| {
            channels
                .iter()
                .any(|c| c.quantity == Some(q) && c.role == NameRole::Phase(p))
        };
        let rst = here(PhaseName::Rst(0)) && here(PhaseName::Rst(2));
        let ryb = here(PhaseName::Yellow);
        for (i, c) in channels.iter_mut().enumerate() {
            if c.quantity != Some(q) {
                continue;
            }
            let NameRole::Phase(p) = c.role else { continue };
            phase[i] = match p {
                PhaseName::Abc(1) if ryb => Some(2),
                PhaseName::Abc(k) => Some(k),
                PhaseName::Rst(1) if !rst => {
                    c.role = if q == Quantity::Voltage {
                        NameRole::Sync
                    } else {
                        NameRole::Unknown
                    };
                    None
                }
                PhaseName::Rst(k) => Some(k),
                PhaseName::Yellow => Some(1),
            };
        }
    }
    // M9: the candidates of each signal; among several, the complete set (one channel per
    // phase) — the one voltage and current share, if they share one.
    let candidates = |q: Quantity, k: u8| -> Vec<usize> {
        (0..channels.len())
            .filter(|i| !taken.contains(i))
            .filter(|&i| channels[i].quantity == Some(q) && phase[i] == Some(k))
            .collect()
    };
    let complete_groups = |q: Quantity| -> Vec<String> {
        let mut groups: Vec<String> = (0..3u8)
            .flat_map(|k| candidates(q, k))
            .map(|i| channels[i].group.clone())
            .collect();
        groups.sort();
        groups.dedup();
        groups
            .into_iter()
            .filter(|g| {
                (0..3u8).all(|k| {
                    candidates(q, k)
                        .iter()
                        .filter(|&&i| &channels[i].group == g)
                        .count()
                        == 1
                })
            })
            .collect()
    };
    let gv = complete_groups(Quantity::Voltage);
    let gi = complete_groups(Quantity::Current);
    let choose = |own: &[String], other: &[String]| -> Option<String> {
        match own {
            [one] => Some(one.clone()),
            [] => None,
            many => {
                let shared: Vec<&String> = many.iter().filter(|g| other.contains(g)).collect();
                if let [one] = shared.as_slice() {
                    return Some((*one).clone());
                }
                // A line set and bus sets: the line's (a distance relay's own VT).
                let has = |g: &str, w: &str| g.split([' ', '|']).any(|x| x.starts_with(w));
                let line: Vec<&String> = many.iter().filter(|g| has(g, "LINE")).collect();
                let bus = many.iter().filter(|g| has(g, "BUS")).count();
                match line.as_slice() {
                    [one] if bus + 1 == many.len() => Some((*one).clone()),
                    _ => None,
                }
            }
        }
    };
    let pick_v = choose(&gv, &gi);
    let pick_i = choose(&gi, &gv);
    let proposals: [Proposal; 6] = std::array::from_fn(|t| {
        let (q, k, pick) = if t < 3 {
            (Quantity::Voltage, t as u8, &pick_v)
        } else {
            (Quantity::Current, (t - 3) as u8, &pick_i)
        };
        let c = candidates(q, k);
        match c.as_slice() {
            [] => Proposal::Missing,
            [one] => Proposal::Found(*one),
            many => match pick
                .as_ref()
                .and_then(|g| many.iter().find(|&&i| &channels[i].group == g))
            {
                Some(&i) => Proposal::Found(i),
                None => Proposal::Ambiguous(many.to_vec()),
            },
        }
    });
    RecordRoles {
        channels,
        phase,
        proposals,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn role(id: &str, unit: &str) -> (Option<Quantity>, NameRole) {
        let c = classify(&AnalogChannel::primary_values(1, id, "", unit));
        (c.quantity, c.role)
    }

    const V: Option<Quantity> = Some(Quantity::Voltage);
    const I: Option<Quantity> = Some(Quantity::Current);
    const A: NameRole = NameRole::Phase(PhaseName::Abc(0));
    const B: NameRole = NameRole::Phase(PhaseName::Abc(1));
    const C: NameRole = NameRole::Phase(PhaseName::Abc(2));

    /// Real-world channel names (vendor and tool conventions) and the role each must get.
    #[test]
    fn m1_to_m4_real_world_names() {
        use NameRole::*;
        let table: &[(&str, &str, Option<Quantity>, NameRole)] = &[
            // SEL (311, 411L, 421, 487): VA VB VC VS, IA IB IC IN IG, IAW1, VAY.
            ("VA", "kV", V, A),
            ("VB", "kV", V, B),
            ("IC", "A", I, C),
            ("IN", "A", I, Residual),
            ("IG", "A", I, Residual),
            ("IP", "A", I, Residual),
            ("VS", "kV", V, NameRole::Phase(PhaseName::Rst(1))),
            // GE UR / D60: "F1 VA", "F5 IA", "Ia", "Vx".
            ("F1 VA", "V", V, A),
            ("F5 Ib", "A", I, B),
            ("Vx", "V", V, Sync),
            // ABB REL/RED670, Siemens 7SA: UL1 IL1, UL1E, IL3, IE, UEN, U0, UL12.
            ("UL1", "kV", V, A),
            ("UL2E", "kV", V, B),
            ("IL3", "kA", I, C),
            ("IE", "A", I, Residual),
            ("UEN", "V", V, Residual),
            ("U0", "V", V, Residual),
            ("UL12", "kV", V, PhaseToPhase),
            ("3I0", "A", I, Residual),
            ("3U0", "V", V, Residual),
            // Bay and line prefixes.
            ("LINE ULA", "kV", V, A),
            ("LINE_UL1", "kV", V, A),
            ("LINE1IA", "A", I, A),
            ("HV Bus VR", "kV", V, NameRole::Phase(PhaseName::Rst(0))),
            ("BUS1 VC", "kV", V, C),
            ("Feeder 3 I_B", "A", I, B),
            // Sepam: V1 V2 V3, I1 I2 I3, I0, U21.
            ("V1", "V", V, A),
            ("I3", "A", I, C),
            ("I0", "A", I, Residual),
            ("U21", "V", V, PhaseToPhase),
            // NR / NARI (Chinese names, GBK decoded), Russian (cp1251 decoded).
            ("Ua", "kV", V, A),
            ("线路A相电流", "A", I, A),
            ("Ⅰ母C相电压", "kV", V, C),
            ("零序电流", "A", I, Residual),
            ("Напряжение фазы В", "кВ", V, B),
            ("Ток фазы С", "", I, C),
            // RTDS / PSCAD / ATP.
            ("BUS2VA", "kV", V, A),
            ("Ea", "kV", V, A),
            ("N3 IA", "kA", I, A),
            ("Vabc_1", "kV", V, Unknown),
            ("Ua ВЛ", "kV", V, A),
            ("3I0 ВЛ", "A", I, Residual),
            ("Uс", "kV", V, C),
            // Words.
            ("Phase A voltage", "V", V, A),
            ("Tension L2", "V", V, B),
            ("Neutral current", "A", I, Residual),
            ("Bus volts", "V", V, Unknown),
            ("VSYNC", "V", V, Sync),
            ("VBUS", "kV", V, Sync),
            ("V_BUS", "kV", V, Sync),
            ("VAB", "kV", V, PhaseToPhase),
            ("V AN", "V", V, A),
            ("VA-N", "V", V, A),
            ("IA2", "A", I, A),
            ("IAW1", "A", I, A),
            ("VCZ", "kV", V, C),
            ("L2 V", "kV", V, B),
            ("Ia (A)", "A", I, A),
            ("U_L1-N", "kV", V, A),
            ("Frequency", "Hz", None, Unknown),
            ("TRIP A", "", None, Unknown),
        ];
        let mut wrong = Vec::new();
        for (id, unit, q, r) in table {
            let got = role(id, unit);
            if got != (*q, r.clone()) {
                wrong.push(format!("{id:?} ({unit}): got {got:?}, want {:?}", (q, r)));
            }
        }
        assert!(wrong.is_empty(), "{}", wrong.join("\n"));
    }

    #[test]
    fn units_in_every_spelling() {
        assert_eq!(unit_factor("kV"), Some((Quantity::Voltage, 1e3)));
        assert_eq!(unit_factor("volt"), Some((Quantity::Voltage, 1.0)));
        assert_eq!(unit_factor("Volts"), Some((Quantity::Voltage, 1.0)));
        assert_eq!(unit_factor("ampere"), Some((Quantity::Current, 1.0)));
        assert_eq!(unit_factor(" KA "), Some((Quantity::Current, 1e3)));
        assert_eq!(unit_factor("mA"), Some((Quantity::Current, 1e-3)));
        assert_eq!(unit_factor("MV"), Some((Quantity::Voltage, 1e6)));
        assert_eq!(unit_factor("Vrms"), Some((Quantity::Voltage, 1.0)));
        assert_eq!(unit_factor(""), None);
        assert_eq!(unit_factor("Hz"), None);
        assert!(standard_unit("kV") && !standard_unit("volt"));
    }

    fn cfg(chs: &[(&str, &str, &str, &str)]) -> Config {
        let mut c = gfmswing_comtrade::parse_cfg(
            "r.cfg",
            b"S,D,1999\n0,0A,0D\n50\n1\n1000,1\n01/01/2000,00:00:00\n01/01/2000,00:00:00\nASCII\n1\n",
        )
        .unwrap();
        c.analog = chs
            .iter()
            .enumerate()
            .map(|(k, (id, ph, ccbm, unit))| {
                let mut a = AnalogChannel::primary_values(k as u32 + 1, id, ph, unit);
                a.ccbm = ccbm.to_string();
                a
            })
            .collect();
        c
    }

    fn found(r: &RecordRoles) -> Vec<Option<usize>> {
        r.proposals
            .iter()
            .map(|p| match p {
                Proposal::Found(i) => Some(*i),
                _ => None,
            })
            .collect()
    }

    #[test]
    fn m5_s_is_a_phase_only_beside_r_and_t() {
        // SEL: VS is the synchronising voltage, not phase B.
        let r = propose(
            &cfg(&[
                ("VA", "", "", "kV"),
                ("VS", "", "", "kV"),
                ("VB", "", "", "kV"),
                ("VC", "", "", "kV"),
            ]),
            &[],
        );
        assert_eq!(found(&r)[..3], [Some(0), Some(2), Some(3)]);
        assert_eq!(r.channels[1].role, NameRole::Sync);
        let r = propose(
            &cfg(&[
                ("UR", "", "", "V"),
                ("US", "", "", "V"),
                ("UT", "", "", "V"),
            ]),
            &[],
        );
        assert_eq!(found(&r)[..3], [Some(0), Some(1), Some(2)]);
        // R/Y/B: B is blue, phase C.
        let r = propose(
            &cfg(&[
                ("VR", "", "", "V"),
                ("VY", "", "", "V"),
                ("VB", "", "", "V"),
            ]),
            &[],
        );
        assert_eq!(found(&r)[..3], [Some(0), Some(1), Some(2)]);
    }

    #[test]
    fn m6_ph_counts_only_when_it_tells_channels_apart() {
        // ph "1" on every channel: ignored; the names tell.
        let r = propose(
            &cfg(&[
                ("LINE UL1", "1", "", "kV"),
                ("LINE UL2", "1", "", "kV"),
                ("LINE UL3", "1", "", "kV"),
            ]),
            &[],
        );
        assert_eq!(found(&r)[..3], [Some(0), Some(1), Some(2)]);
        // Names without a phase, ph A/B/C: ph tells.
        let r = propose(
            &cfg(&[
                ("Bus volts", "A", "", "V"),
                ("Bus volts", "B", "", "V"),
                ("Bus volts", "C", "", "V"),
            ]),
            &[],
        );
        assert_eq!(found(&r)[..3], [Some(0), Some(1), Some(2)]);
    }

    #[test]
    fn m7_residual_sync_and_phase_to_phase_are_never_phases() {
        let r = propose(
            &cfg(&[
                ("IN", "N", "", "A"),
                ("3I0", "", "", "A"),
                ("VN", "", "", "V"),
                ("VBUS", "", "", "V"),
                ("VAB", "", "", "V"),
            ]),
            &[],
        );
        assert!(
            r.proposals.iter().all(|p| *p == Proposal::Missing),
            "{:?}",
            r.proposals
        );
    }

    #[test]
    fn m8_two_sets_choose_the_complete_shared_one_or_list_both() {
        // Line 1 and line 2 currents, one set of voltages: ambiguous currents.
        let two = [
            ("VA", "", "", "kV"),
            ("VB", "", "", "kV"),
            ("VC", "", "", "kV"),
            ("LINE1 IA", "", "", "A"),
            ("LINE1 IB", "", "", "A"),
            ("LINE1 IC", "", "", "A"),
            ("LINE2 IA", "", "", "A"),
            ("LINE2 IB", "", "", "A"),
            ("LINE2 IC", "", "", "A"),
        ];
        let r = propose(&cfg(&two), &[]);
        assert_eq!(found(&r)[..3], [Some(0), Some(1), Some(2)]);
        assert_eq!(r.proposals[3], Proposal::Ambiguous(vec![3, 6]));
        // ccbm names the bay; the voltages share one with line 2's currents.
        let bays = [
            ("VA", "", "BAY 2", "kV"),
            ("VB", "", "BAY 2", "kV"),
            ("VC", "", "BAY 2", "kV"),
            ("IA", "", "BAY 1", "A"),
            ("IB", "", "BAY 1", "A"),
            ("IC", "", "BAY 1", "A"),
            ("IA", "", "BAY 2", "A"),
            ("IB", "", "BAY 2", "A"),
            ("IC", "", "BAY 2", "A"),
        ];
        let r = propose(&cfg(&bays), &[]);
        assert_eq!(
            found(&r),
            [Some(0), Some(1), Some(2), Some(6), Some(7), Some(8)]
        );
        // An incomplete second set does not confuse the first.
        let r = propose(
            &cfg(&[
                ("IA", "", "", "A"),
                ("IB", "", "", "A"),
                ("IC", "", "", "A"),
                ("IA2", "", "", "A"),
            ]),
            &[],
        );
        assert_eq!(found(&r)[3..], [Some(0), Some(1), Some(2)]);
        // A line and a bus set of voltages, one set of currents: the line's.
        let lb = [
            ("BUS VA", "", "", "kV"),
            ("BUS VB", "", "", "kV"),
            ("BUS VC", "", "", "kV"),
            ("LINE VA", "", "", "kV"),
            ("LINE VB", "", "", "kV"),
            ("LINE VC", "", "", "kV"),
            ("IA", "", "", "A"),
            ("IB", "", "", "A"),
            ("IC", "", "", "A"),
        ];
        let r = propose(&cfg(&lb), &[]);
        assert_eq!(
            found(&r),
            [Some(3), Some(4), Some(5), Some(6), Some(7), Some(8)]
        );
        // Explicitly mapped channels are left out.
        let r = propose(&cfg(&two), &[3, 4, 5]);
        assert_eq!(found(&r)[3..], [Some(6), Some(7), Some(8)]);
    }
}
