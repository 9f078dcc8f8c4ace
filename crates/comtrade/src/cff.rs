//! The 2013 combined file format (`.cff`): the `.cfg`, `.inf`, `.hdr` and `.dat` in one
//! file, each after a section header line:
//!
//! ```text
//! --- file type: CFG ---
//! …configuration…
//! --- file type: INF ---
//! …
//! --- file type: HDR ---
//! …
//! --- file type: DAT ASCII ---          or   --- file type: DAT BINARY: <bytes> ---
//! …data…
//! ```
//!
//! Headers are matched without regard to case or the blanks around words. The reader takes
//! the data format from the configuration's `ft` (the header's word must agree about ASCII
//! versus binary; `BINARY` stands for any of the binary formats, as some writers use it),
//! bounds binary data by the byte count when one is given, and ignores sections of other
//! types. The DAT section comes last; an ASCII one ends at the next header, if any.

use super::cfg::{parse_cfg_at, write_cfg};
use super::dat::{parse_dat_at, write_dat};
use super::error::{quote, ComtradeError, Location, Result};
use super::text::{decode, TextEncoding};
use super::warning::{Lenience, ParseOptions, Parsed};
use super::{Config, Data, DataFormat, ReadOptions, Revision};

/// A combined file's contents.
#[derive(Debug, Clone, PartialEq)]
pub struct Cff {
    pub cfg: Config,
    pub data: Data,
    /// The `INF` section's text (empty if absent).
    pub inf: String,
    /// The `HDR` section's text (empty if absent).
    pub hdr: String,
}

#[derive(Debug, Clone, PartialEq)]
struct Header {
    kind: String,
    format: Option<String>,
    count: Option<u64>,
}

/// Parse `--- file type: KIND [FORMAT][: COUNT] ---`; `None` if the line is no header.
fn header(line: &[u8]) -> Option<std::result::Result<Header, String>> {
    let text = String::from_utf8_lossy(line);
    let t = text.trim();
    let inner = t.strip_prefix("---")?.strip_suffix("---")?.trim();
    let (key, rest) = inner.split_once(':')?;
    if !key
        .split_whitespace()
        .map(str::to_ascii_lowercase)
        .eq(["file", "type"])
    {
        return None;
    }
    let (words, count) = match rest.split_once(':') {
        Some((w, c)) => (w, Some(c.trim())),
        None => (rest, None),
    };
    let mut w = words.split_whitespace();
    let kind = w.next().unwrap_or("").to_ascii_uppercase();
    let format = w.next().map(str::to_ascii_uppercase);
    let count = match count {
        None => None,
        Some(c) => match c.parse::<u64>() {
            Ok(n) => Some(n),
            Err(_) => {
                return Some(Err(format!(
                    "byte count {} is not a whole number",
                    quote(c)
                )))
            }
        },
    };
    Some(Ok(Header {
        kind,
        format,
        count,
    }))
}

struct Section {
    header: Header,
    header_line: usize,
    /// Byte offset of the first content byte and of the line after the content.
    start: usize,
    end: usize,
}

/// Parse a combined file strictly (see [`read_cff`]). `file` names it in errors (lines and
/// byte offsets are those of the `.cff` itself).
pub fn parse_cff(file: &str, bytes: &[u8], opts: &ReadOptions) -> Result<Cff> {
    cff_at(
        file,
        bytes,
        opts,
        TextEncoding::Utf8,
        &mut Lenience::new(true),
    )
}

/// Read a combined file, leniently unless `parse.strict` (the deviations of
/// [`crate::read_cfg`] and [`crate::read_dat`]).
pub fn read_cff(
    file: &str,
    bytes: &[u8],
    opts: &ReadOptions,
    parse: &ParseOptions,
) -> Result<Parsed<Cff>> {
    let mut len = Lenience::new(parse.strict);
    let value = cff_at(file, bytes, opts, parse.encoding, &mut len)?;
    Ok(Parsed {
        value,
        warnings: len.warnings,
    })
}

fn cff_at(
    file: &str,
    bytes: &[u8],
    opts: &ReadOptions,
    enc: TextEncoding,
    len: &mut Lenience,
) -> Result<Cff> {
    let mut pos = if bytes.starts_with(b"\xEF\xBB\xBF") {
        3
    } else {
        0
    };
    let mut line_no = 1usize;
    let mut sections: Vec<Section> = Vec::new();
    let mut in_binary_dat = false;
    while pos < bytes.len() && !in_binary_dat {
        let rest = bytes.get(pos..).unwrap_or(&[]);
        let len = rest.iter().position(|&b| b == b'\n');
        let line = &rest[..len.unwrap_or(rest.len())];
        let line = line.strip_suffix(b"\r").unwrap_or(line);
        let next = len.map_or(bytes.len(), |l| pos + l + 1);
        if let Some(h) = header(line) {
            let h = h.map_err(|m| {
                ComtradeError::new(file, Location::Line(line_no), "section header", m)
            })?;
            if let Some(prev) = sections.last_mut() {
                prev.end = pos;
            }
            let is_dat = h.kind == "DAT";
            let binary = is_dat && h.format.as_deref() != Some("ASCII");
            sections.push(Section {
                header: h,
                header_line: line_no,
                start: next,
                end: bytes.len(),
            });
            // Binary data may hold any bytes, "---" included: stop looking for headers.
            in_binary_dat = binary;
        }
        pos = next;
        line_no += 1;
    }
    let find = |kind: &str| sections.iter().find(|s| s.header.kind == kind);
    let text = |s: Option<&Section>| {
        s.map(|s| {
            decode(bytes.get(s.start..s.end).unwrap_or(&[]), enc)
                .0
                .replace('\r', "")
        })
        .unwrap_or_default()
    };
    let cfg_sec = find("CFG").ok_or_else(|| {
        ComtradeError::new(
            file,
            Location::File,
            "CFG section",
            "missing: a .cff starts with `--- file type: CFG ---`",
        )
    })?;
    let cfg = parse_cfg_at(
        file,
        bytes.get(cfg_sec.start..cfg_sec.end).unwrap_or(&[]),
        cfg_sec.header_line + 1,
        enc,
        len,
    )?;
    let dat = find("DAT").ok_or_else(|| {
        ComtradeError::new(
            file,
            Location::File,
            "DAT section",
            "missing: no `--- file type: DAT … ---` header",
        )
    })?;
    let header_ascii = match dat.header.format.as_deref() {
        None => cfg.format == DataFormat::Ascii,
        Some("ASCII") => true,
        Some(f) if DataFormat::from_name(f).is_some() => false,
        Some(f) => {
            return Err(ComtradeError::new(
                file,
                Location::Line(dat.header_line),
                "DAT section",
                format!("{} is not a data file type", quote(f)),
            ))
        }
    };
    if header_ascii != (cfg.format == DataFormat::Ascii) {
        return Err(ComtradeError::new(
            file,
            Location::Line(dat.header_line),
            "DAT section",
            format!(
                "the header says {}, the configuration's ft says {}",
                dat.header.format.as_deref().unwrap_or("(none)"),
                cfg.format.name()
            ),
        ));
    }
    let mut end = dat.end;
    if cfg.format != DataFormat::Ascii {
        if let Some(n) = dat.header.count {
            let available = (dat.end - dat.start) as u64;
            if n > available {
                return Err(ComtradeError::new(
                    file,
                    Location::Line(dat.header_line),
                    "DAT section",
                    format!("the header announces {n} bytes, the file holds {available} after it"),
                ));
            }
            end = dat.start + n as usize;
        }
    }
    let data = parse_dat_at(
        &cfg,
        file,
        bytes.get(dat.start..end).unwrap_or(&[]),
        opts,
        dat.header_line + 1,
        dat.start as u64,
        len,
    )?;
    Ok(Cff {
        inf: text(find("INF")),
        hdr: text(find("HDR")),
        cfg,
        data,
    })
}

fn push_text(out: &mut Vec<u8>, text: &str) {
    for line in text.lines() {
        out.extend_from_slice(line.as_bytes());
        out.extend_from_slice(b"\r\n");
    }
}

/// A combined file (revision 2013 only): CFG, INF, HDR and DAT sections, CR/LF line ends,
/// `--- file type: DAT ASCII ---` or `--- file type: DAT BINARY: <bytes> ---` (for all
/// three binary formats; the configuration's `ft` tells which).
pub fn write_cff(cfg: &Config, data: &Data, inf: &str, hdr: &str) -> Result<Vec<u8>> {
    if cfg.revision != Revision::R2013 {
        return Err(ComtradeError::new(
            "(writing .cff)",
            Location::File,
            "rev_year",
            format!(
                "the combined format is defined from 2013 on, not in {}",
                cfg.revision.year()
            ),
        ));
    }
    let cfg_text = write_cfg(cfg)?;
    let dat = write_dat(cfg, data)?;
    let mut out = Vec::with_capacity(cfg_text.len() + dat.len() + inf.len() + hdr.len() + 128);
    out.extend_from_slice(b"--- file type: CFG ---\r\n");
    out.extend_from_slice(cfg_text.as_bytes());
    out.extend_from_slice(b"--- file type: INF ---\r\n");
    push_text(&mut out, inf);
    out.extend_from_slice(b"--- file type: HDR ---\r\n");
    push_text(&mut out, hdr);
    if cfg.format == DataFormat::Ascii {
        out.extend_from_slice(b"--- file type: DAT ASCII ---\r\n");
    } else {
        out.extend_from_slice(
            format!("--- file type: DAT BINARY: {} ---\r\n", dat.len()).as_bytes(),
        );
    }
    out.extend_from_slice(&dat);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::parse_cfg;

    const CFG: &str = "S,D,2013\r\n2,1A,1D\r\n1,VA,A,,V,0.5,0,0,-10,10,1,1,P\r\n1,TRIP,,,0\r\n50\r\n1\r\n1000,2\r\n\
                       01/01/2000,00:00:00.000000\r\n01/01/2000,00:00:00.000000\r\n{FT}\r\n1\r\n0,0\r\n0,0\r\n";

    fn cfg(ft: &str) -> Config {
        parse_cfg("x.cfg", CFG.replace("{FT}", ft).as_bytes()).unwrap()
    }

    fn data() -> Data {
        Data {
            timestamps: vec![0.0, 1000.0],
            analog: vec![vec![1.0, -2.5]],
            status: vec![vec![false, true]],
        }
    }

    #[test]
    fn round_trip_every_format_with_sections() {
        for ft in ["ASCII", "BINARY", "BINARY32", "FLOAT32"] {
            let c = cfg(ft);
            let bytes = write_cff(&c, &data(), "inf line", "header one\nheader two").unwrap();
            let text = String::from_utf8_lossy(&bytes);
            assert!(
                text.starts_with("--- file type: CFG ---\r\nS,D,2013\r\n"),
                "{ft}"
            );
            let r = parse_cff("x.cff", &bytes, &ReadOptions::default()).unwrap();
            assert_eq!(r.cfg, c);
            assert_eq!(r.data, data(), "{ft}");
            assert_eq!(r.inf, "inf line\n");
            assert_eq!(r.hdr, "header one\nheader two\n");
        }
        let c = cfg("BINARY32");
        let bytes = write_cff(&c, &data(), "", "").unwrap();
        let rec = c.record_bytes();
        let head = format!("--- file type: DAT BINARY: {} ---\r\n", 2 * rec);
        let at = bytes
            .windows(head.len())
            .position(|w| w == head.as_bytes())
            .unwrap();
        assert_eq!(bytes.len(), at + head.len() + 2 * rec);
    }

    #[test]
    fn tolerant_headers_and_counts() {
        let c = CFG.replace("{FT}", "BINARY32");
        let dat = write_dat(&cfg("BINARY32"), &data()).unwrap();
        // Another writer's spelling: upper case, the exact format word, trailing bytes after
        // the announced count, an unknown section skipped.
        let mut b = format!("--- FILE TYPE: CFG ---\n{c}---   File Type :  XYZ ---\nstuff\n--- file type: dat binary32: {} ---\n", dat.len()).into_bytes();
        b.extend_from_slice(&dat);
        b.extend_from_slice(b"\r\n");
        let r = parse_cff("x.cff", &b, &ReadOptions::default()).unwrap();
        assert_eq!(r.data, data());
        // No count: the rest of the file.
        let mut b =
            format!("--- file type: CFG ---\n{c}--- file type: DAT BINARY ---\n").into_bytes();
        b.extend_from_slice(&dat);
        assert_eq!(
            parse_cff("x.cff", &b, &ReadOptions::default())
                .unwrap()
                .data,
            data()
        );
        // An ASCII DAT section ends at the next header.
        let a = CFG.replace("{FT}", "ASCII");
        let b = format!("--- file type: CFG ---\r\n{a}--- file type: DAT ASCII: 2 ---\r\n1,0,2,0\r\n2,1000,-5,1\r\n--- file type: END ---\r\n");
        assert_eq!(
            parse_cff("x.cff", b.as_bytes(), &ReadOptions::default())
                .unwrap()
                .data,
            data()
        );
    }

    #[test]
    fn errors_name_the_cff_line() {
        let e = parse_cff("x.cff", b"S,D,2013\n", &ReadOptions::default()).unwrap_err();
        assert_eq!(e.field, "CFG section");
        let c = CFG.replace("{FT}", "ASCII");
        let e = parse_cff(
            "x.cff",
            format!("--- file type: CFG ---\n{c}").as_bytes(),
            &ReadOptions::default(),
        )
        .unwrap_err();
        assert_eq!(e.field, "DAT section");
        // The configuration's own error, at its line in the .cff (line 1 is the header).
        let bad = c.replace("1000,2", "1000,x");
        let e = parse_cff(
            "x.cff",
            format!("--- file type: CFG ---\n{bad}--- file type: DAT ASCII ---\n").as_bytes(),
            &ReadOptions::default(),
        )
        .unwrap_err();
        assert_eq!((e.line(), &*e.field), (Some(8), "endsamp"));
        // A data error, at its line in the .cff.
        let e = parse_cff(
            "x.cff",
            format!("--- file type: CFG ---\n{c}--- file type: DAT ASCII ---\n1,0,2,0\n2,0,x,0\n")
                .as_bytes(),
            &ReadOptions::default(),
        )
        .unwrap_err();
        assert_eq!((e.line(), &*e.field), (Some(17), "analog channel 1"));
        let e = parse_cff(
            "x.cff",
            format!("--- file type: CFG ---\n{c}--- file type: DAT BINARY: 5 ---\n").as_bytes(),
            &ReadOptions::default(),
        )
        .unwrap_err();
        assert_eq!((e.line(), &*e.field), (Some(15), "DAT section"));
        let b32 = CFG.replace("{FT}", "BINARY32");
        let e = parse_cff(
            "x.cff",
            format!("--- file type: CFG ---\n{b32}--- file type: DAT BINARY: 99 ---\nab")
                .as_bytes(),
            &ReadOptions::default(),
        )
        .unwrap_err();
        assert_eq!((e.line(), &*e.field), (Some(15), "DAT section"));
        let e = parse_cff(
            "x.cff",
            format!("--- file type: CFG ---\n{b32}--- file type: DAT BINARY: x ---\n").as_bytes(),
            &ReadOptions::default(),
        )
        .unwrap_err();
        assert_eq!((e.line(), &*e.field), (Some(15), "section header"));
        let mut old = cfg("ASCII");
        old.revision = Revision::R1999;
        assert_eq!(
            write_cff(&old, &data(), "", "").unwrap_err().field,
            "rev_year"
        );
    }
}
