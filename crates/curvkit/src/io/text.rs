//! Line-by-line decoding of text formats that are not guaranteed to be UTF-8.
//!
//! Exporters write comments, group and material names in Latin-1 or other legacy encodings; one
//! such byte must not reject a whole mesh. Numbers are ASCII, so a non-UTF-8 byte is only an
//! error where the reader needs the text: in a data line, before any `#` comment.

use crate::{Error, Result};

/// Longest excerpt of a file's contents an error message quotes, in characters: enough to
/// recognise a token or line, short enough that a message stays one short line whatever the
/// file holds.
pub(crate) const EXCERPT_CHARS: usize = 40;

/// `text` as an error message quotes it: in backticks, at most [`EXCERPT_CHARS`] characters
/// of quoted text (`…` marks a cut), control and other non-printable characters escaped (`\0`,
/// `\u{7f}`, counted as the characters they take), so a binary or huge input cannot flood or
/// garble the terminal.
pub(crate) fn quote(text: &str) -> String {
    format!("`{}`", excerpt(text))
}

/// [`quote`] without the backticks, for messages that show a value in its own delimiters
/// (`Direction="…"`).
pub(crate) fn excerpt(text: &str) -> String {
    let mut out = String::with_capacity(EXCERPT_CHARS + 8);
    let mut written = 0;
    for c in text.chars() {
        let escaped: String = match c {
            '\0' => "\\0".into(),
            c if c.is_control() || c == '\u{feff}' || c == '\u{fffd}' => {
                c.escape_default().collect()
            }
            c => c.into(),
        };
        let len = escaped.chars().count();
        if written + len > EXCERPT_CHARS {
            out.push('…');
            break;
        }
        written += len;
        out.push_str(&escaped);
    }
    out
}

/// Most names a message lists; the rest are counted.
const LISTED_NAMES: usize = 8;

/// Names from a file as a message lists them: each [`quote`]d, at most a few, then how many
/// there are in all.
pub(crate) fn quote_list<'a>(names: impl ExactSizeIterator<Item = &'a str>) -> String {
    let total = names.len();
    let mut listed: Vec<String> = names.take(LISTED_NAMES).map(quote).collect();
    if total > LISTED_NAMES {
        listed.push(format!("… ({total} in all)"));
    }
    listed.join(", ")
}

/// Decodes `bytes` into UTF-8 text, line by line. A line that is not valid UTF-8 is decoded
/// lossily (U+FFFD) when its invalid bytes all lie in a `#` comment or `is_data` says the line
/// carries nothing the reader parses; otherwise it is an error naming the line.
pub(crate) fn decode_lines(
    bytes: &[u8],
    format: &'static str,
    is_data: impl Fn(&str) -> bool,
) -> Result<String> {
    if let Ok(s) = std::str::from_utf8(bytes) {
        return Ok(s.to_owned());
    }
    let mut out = String::with_capacity(bytes.len());
    for (n, line) in bytes.split(|&b| b == b'\n').enumerate() {
        if n > 0 {
            out.push('\n');
        }
        if let Ok(s) = std::str::from_utf8(line) {
            out.push_str(s);
            continue;
        }
        let hash = line.iter().position(|&b| b == b'#').unwrap_or(line.len());
        let head_ok = std::str::from_utf8(&line[..hash]).is_ok();
        let lossy = String::from_utf8_lossy(line);
        if head_ok || !is_data(&lossy) {
            out.push_str(&lossy);
        } else {
            return Err(Error::format_at(
                format,
                "non-UTF-8 byte in a data line",
                format!("line {}", n + 1),
            ));
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quotes_are_short_single_lines_with_escapes() {
        assert_eq!(quote("abc"), "`abc`");
        let nul = quote(&"\0".repeat(10_000_000));
        assert!(
            nul.len() < 200 && nul.ends_with("…`") && nul.starts_with("`\\0\\0"),
            "{nul}"
        );
        assert!(!quote("a\nb\rc\td").contains(['\n', '\r', '\t']));
    }

    #[test]
    fn latin1_comments_decode_and_data_bytes_fail_with_the_line() {
        let s = decode_lines(b"# caf\xe9\nv 1 2 3 # \xff\n", "X", |_| true).unwrap();
        assert!(s.starts_with("# caf\u{fffd}\nv 1 2 3"), "{s}");
        let e = decode_lines(b"v 0 0 0\nv 1 \xe9 0\n", "X", |_| true).unwrap_err();
        assert!(e.to_string().contains("line 2"), "{e}");
        assert!(decode_lines(b"g caf\xe9\n", "X", |l| l.starts_with('v')).is_ok());
    }
}
