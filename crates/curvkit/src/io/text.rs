//! Line-by-line decoding of text formats that are not guaranteed to be UTF-8.
//!
//! Exporters write comments, group and material names in Latin-1 or other legacy encodings; one
//! such byte must not reject a whole mesh. Numbers are ASCII, so a non-UTF-8 byte is only an
//! error where the reader needs the text: in a data line, before any `#` comment.

use crate::{Error, Result};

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
    fn latin1_comments_decode_and_data_bytes_fail_with_the_line() {
        let s = decode_lines(b"# caf\xe9\nv 1 2 3 # \xff\n", "X", |_| true).unwrap();
        assert!(s.starts_with("# caf\u{fffd}\nv 1 2 3"), "{s}");
        let e = decode_lines(b"v 0 0 0\nv 1 \xe9 0\n", "X", |_| true).unwrap_err();
        assert!(e.to_string().contains("line 2"), "{e}");
        assert!(decode_lines(b"g caf\xe9\n", "X", |l| l.starts_with('v')).is_ok());
    }
}
