//! Tokens of PSS/E records (RAW and DYR): fields separated by commas or blanks, quoted
//! strings that may hold commas, blanks and slashes, and a comment after an unquoted `/`.

use crate::{NetworkError, RecordError};

/// One field of a record: `None` for an empty field (`1,,3`), which takes its default.
pub(crate) type Field = Option<String>;

/// The fields of one record line and whether a `/` ended it (DYR records end with one).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Tokens {
    pub fields: Vec<Field>,
    pub slash: bool,
    /// A quote that no quote closes (it runs to the end of the line, swallowing the
    /// fields after it): the readers refuse the record.
    pub unterminated: bool,
}

/// Split `line` into fields. Quotes (`'` or `"`) delimit strings; an unterminated quote
/// runs to the end of the line. Never panics.
pub(crate) fn tokens(line: &str) -> Tokens {
    let chars: Vec<char> = line.chars().collect();
    let mut fields = Vec::new();
    let mut i = 0;
    let mut expect_value = true;
    let mut slash = false;
    let mut unterminated = false;
    while i < chars.len() {
        let c = chars[i];
        if c.is_whitespace() {
            i += 1;
            continue;
        }
        if c == '/' {
            slash = true;
            break;
        }
        if c == ',' {
            if expect_value {
                fields.push(None);
            }
            expect_value = true;
            i += 1;
            continue;
        }
        if c == '\'' || c == '"' {
            let q = c;
            i += 1;
            let start = i;
            while i < chars.len() && chars[i] != q {
                i += 1;
            }
            unterminated |= i >= chars.len();
            fields.push(Some(chars[start..i].iter().collect()));
            i += 1;
        } else {
            let start = i;
            while i < chars.len() && !chars[i].is_whitespace() && chars[i] != ',' && chars[i] != '/'
            {
                i += 1;
            }
            fields.push(Some(chars[start..i].iter().collect()));
        }
        expect_value = false;
    }
    Tokens {
        fields,
        slash,
        unterminated,
    }
}

/// The comment after the first unquoted `/` (empty if none).
pub(crate) fn comment(line: &str) -> &str {
    let mut quote: Option<char> = None;
    for (i, c) in line.char_indices() {
        match quote {
            Some(q) if c == q => quote = None,
            Some(_) => {}
            None if c == '\'' || c == '"' => quote = Some(c),
            None if c == '/' => return line[i + 1..].trim(),
            None => {}
        }
    }
    ""
}

/// A quote left open runs to the end of its line and swallows the fields after it (a bus
/// type read as its default: a PV bus silently PQ): the record is refused, naming its line.
pub(crate) fn quotes_closed(
    file: &str,
    line: usize,
    record: &str,
    text: &str,
) -> Result<(), NetworkError> {
    if !tokens(text).unterminated {
        return Ok(());
    }
    Err(NetworkError::from(RecordError {
        file: file.into(),
        line,
        record: record.into(),
        field: "text".into(),
        value: text.trim().chars().take(40).collect(),
        message: "a quote is not closed (it would swallow the fields after it)".into(),
        allowed: "every ' or \" closed on its line".into(),
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn f(line: &str) -> Vec<Option<&str>> {
        // Leak-free view for comparisons.
        let t = tokens(line);
        t.fields
            .into_iter()
            .map(|x| x.map(|s| &*Box::leak(s.into_boxed_str())))
            .collect()
    }

    #[test]
    fn commas_blanks_quotes_and_comments() {
        assert_eq!(
            f("1,'BUS, ONE / A', 138.0 ,3 / comment, 'x'"),
            [Some("1"), Some("BUS, ONE / A"), Some("138.0"), Some("3")]
        );
        assert_eq!(f("1,,3"), [Some("1"), None, Some("3")]);
        assert_eq!(f(",2"), [None, Some("2")]);
        assert_eq!(f("  1   2 'A B'  "), [Some("1"), Some("2"), Some("A B")]);
        assert_eq!(f("1 'GENCLS' 1 3.0 0.0 /"), f("1,'GENCLS',1,3.0,0.0/"));
        assert!(tokens("1 2 /").slash);
        assert!(!tokens("1 2").slash);
        assert!(tokens("1,'BUS 1, 135.0, 2").unterminated);
        assert!(!tokens("1,'BUS 1', 135.0, 2").unterminated);
        assert!(!tokens("1,\"it's\", 2").unterminated);
        assert_eq!(f("'unterminated, quote"), [Some("unterminated, quote")]);
    }

    #[test]
    fn comment_after_unquoted_slash() {
        assert_eq!(
            comment("0 / END OF BUS DATA, BEGIN LOAD DATA"),
            "END OF BUS DATA, BEGIN LOAD DATA"
        );
        assert_eq!(comment("1,'A/B' / real"), "real");
        assert_eq!(comment("1,2"), "");
    }
}
