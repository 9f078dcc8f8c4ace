//! Text encodings of the `.cfg`'s names (station, device, channel ids, phases, circuits,
//! units). The standard says ASCII; records from the field carry UTF-8, latin-1
//! (ISO 8859-1 / windows-1252), cp1251 (Cyrillic) and GBK (Chinese) names.
//!
//! [`TextEncoding::Auto`] decides from the bytes: valid UTF-8 is UTF-8; otherwise the runs of
//! bytes ≥ 0x80 tell. GBK writes every character as two bytes ≥ 0x81 with the second in
//! 0x40–0xFE, so a text whose runs are all of even length and valid GBK pairs, with some
//! byte below 0xC0 (common in GBK, where the second byte of a hanzi is 0xA1–0xFE; rare in
//! cp1251, whose Cyrillic letters are 0xC0–0xFF), is GBK. Otherwise a text where most such
//! bytes stand in runs of two or more (words of Cyrillic letters) is cp1251, and one where
//! they stand alone (an accented letter in a Latin word) is latin-1.

/// An encoding of the text fields.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum TextEncoding {
    /// UTF-8 if valid, else detected among latin-1, cp1251 and GBK.
    #[default]
    Auto,
    Utf8,
    /// ISO 8859-1 (windows-1252 with the `encodings` feature).
    Latin1,
    /// windows-1251, Cyrillic (needs the `encodings` feature).
    Cp1251,
    /// GBK, Chinese (needs the `encodings` feature).
    Gbk,
}

impl TextEncoding {
    pub const ALL: [TextEncoding; 5] = [
        TextEncoding::Auto,
        TextEncoding::Utf8,
        TextEncoding::Latin1,
        TextEncoding::Cp1251,
        TextEncoding::Gbk,
    ];

    /// `auto`, `utf-8`, `latin-1`, `cp1251`, `gbk`.
    pub fn name(self) -> &'static str {
        match self {
            TextEncoding::Auto => "auto",
            TextEncoding::Utf8 => "utf-8",
            TextEncoding::Latin1 => "latin-1",
            TextEncoding::Cp1251 => "cp1251",
            TextEncoding::Gbk => "gbk",
        }
    }

    /// Parse a name, ignoring case, `-` and `_` (`UTF8`, `latin1`, `windows-1251`, `GB2312`
    /// accepted).
    pub fn from_name(s: &str) -> Option<TextEncoding> {
        let k: String = s
            .trim()
            .chars()
            .filter(|c| !matches!(c, '-' | '_' | ' '))
            .collect::<String>()
            .to_ascii_lowercase();
        Some(match k.as_str() {
            "auto" => TextEncoding::Auto,
            "utf8" => TextEncoding::Utf8,
            "latin1" | "iso88591" | "windows1252" | "cp1252" => TextEncoding::Latin1,
            "cp1251" | "windows1251" => TextEncoding::Cp1251,
            "gbk" | "gb2312" | "cp936" | "gb18030" => TextEncoding::Gbk,
            _ => return None,
        })
    }
}

/// The encoding [`TextEncoding::Auto`] picks for `bytes` (never `Auto`).
pub fn detect(bytes: &[u8]) -> TextEncoding {
    if std::str::from_utf8(bytes).is_ok() {
        return TextEncoding::Utf8;
    }
    // Runs of bytes >= 0x80, and whether each stands inside a Latin word (an ASCII letter
    // right before or after it).
    let mut runs: Vec<(&[u8], bool)> = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] >= 0x80 {
            let start = i;
            while i < bytes.len() && bytes[i] >= 0x80 {
                i += 1;
            }
            let letter = |k: Option<usize>| {
                k.and_then(|k| bytes.get(k))
                    .is_some_and(|b| b.is_ascii_alphabetic())
            };
            let inside = letter(start.checked_sub(1)) || letter(Some(i));
            runs.push((&bytes[start..i], inside));
        } else {
            i += 1;
        }
    }
    let high: usize = runs.iter().map(|r| r.0.len()).sum();
    let gbk_pairs = runs.iter().all(|(r, _)| {
        r.len() % 2 == 0
            && r.chunks_exact(2)
                .all(|p| (0x81..=0xFE).contains(&p[0]) && (0x40..=0xFE).contains(&p[1]))
    });
    let below_c0 = runs.iter().flat_map(|r| r.0.iter()).any(|&b| b < 0xC0);
    if gbk_pairs && below_c0 {
        return TextEncoding::Gbk;
    }
    // Cyrillic words are runs of their own; latin-1 accents sit inside Latin words.
    let words: usize = runs
        .iter()
        .filter(|(r, inside)| r.len() >= 2 && !inside)
        .map(|r| r.0.len())
        .sum();
    if 2 * words > high {
        TextEncoding::Cp1251
    } else {
        TextEncoding::Latin1
    }
}

/// Decode `bytes` as `enc` (`Auto`: detected); returns the text and the encoding used.
/// Invalid sequences become U+FFFD.
pub fn decode(bytes: &[u8], enc: TextEncoding) -> (String, TextEncoding) {
    let enc = match enc {
        TextEncoding::Auto => detect(bytes),
        e => e,
    };
    let text = match enc {
        TextEncoding::Auto | TextEncoding::Utf8 => String::from_utf8_lossy(bytes).into_owned(),
        TextEncoding::Latin1 => decode_table(bytes, enc),
        TextEncoding::Cp1251 | TextEncoding::Gbk => decode_table(bytes, enc),
    };
    (text, enc)
}

#[cfg(feature = "encodings")]
fn decode_table(bytes: &[u8], enc: TextEncoding) -> String {
    let e = match enc {
        TextEncoding::Cp1251 => encoding_rs::WINDOWS_1251,
        TextEncoding::Gbk => encoding_rs::GBK,
        _ => encoding_rs::WINDOWS_1252,
    };
    e.decode_without_bom_handling(bytes).0.into_owned()
}

#[cfg(not(feature = "encodings"))]
fn decode_table(bytes: &[u8], enc: TextEncoding) -> String {
    match enc {
        // ISO 8859-1 maps each byte to the code point of the same number.
        TextEncoding::Latin1 => bytes.iter().map(|&b| char::from(b)).collect(),
        _ => String::from_utf8_lossy(bytes).into_owned(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn detection_by_byte_runs() {
        assert_eq!(detect("Напряжение фазы А".as_bytes()), TextEncoding::Utf8);
        assert_eq!(detect(b"VA,Tension phase \xe9"), TextEncoding::Latin1);
        assert_eq!(
            detect(b"Gr\xf6\xdfe U L1, Spannung \xc4"),
            TextEncoding::Latin1
        );
        // cp1251 "Напряжение фазы А" and "ТН А".
        let cp = b"\xcd\xe0\xef\xf0\xff\xe6\xe5\xed\xe8\xe5 \xf4\xe0\xe7\xfb \xc0,\xd2\xcd \xc0";
        assert_eq!(detect(cp), TextEncoding::Cp1251);
        // GBK "A相电压" (phase A voltage), "线路电流" (line current).
        let gbk = b"A\xcf\xe0\xb5\xe7\xd1\xb9,\xcf\xdf\xc2\xb7\xb5\xe7\xc1\xf7";
        assert_eq!(detect(gbk), TextEncoding::Gbk);
    }

    #[test]
    #[cfg(feature = "encodings")]
    fn decodes_each_encoding() {
        let cp = b"\xcd\xe0\xef\xf0\xff\xe6\xe5\xed\xe8\xe5 \xf4\xe0\xe7\xfb \xc0";
        assert_eq!(
            decode(cp, TextEncoding::Auto),
            ("Напряжение фазы А".to_string(), TextEncoding::Cp1251)
        );
        let gbk = b"A\xcf\xe0\xb5\xe7\xd1\xb9";
        assert_eq!(decode(gbk, TextEncoding::Gbk).0, "A相电压");
        assert_eq!(decode(b"Tension \xe9", TextEncoding::Latin1).0, "Tension é");
        assert_eq!(
            decode("UL1 ä".as_bytes(), TextEncoding::Auto).1,
            TextEncoding::Utf8
        );
    }

    #[test]
    fn names() {
        for e in TextEncoding::ALL {
            assert_eq!(TextEncoding::from_name(e.name()), Some(e));
        }
        assert_eq!(
            TextEncoding::from_name("Windows-1251"),
            Some(TextEncoding::Cp1251)
        );
        assert_eq!(TextEncoding::from_name("GB2312"), Some(TextEncoding::Gbk));
        assert_eq!(TextEncoding::from_name("ebcdic"), None);
    }
}
