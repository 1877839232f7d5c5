//! A small XML reader for VTK's XML formats.
//!
//! VTK files are XML up to the `<AppendedData>` element and raw bytes after its `_` marker, so a
//! general XML parser cannot read them whole. This one reads elements, attributes, text,
//! comments, processing instructions and CDATA from bytes and stops at the `AppendedData` start
//! tag, recording where the binary section begins. It keeps no recursion (an explicit stack with
//! a depth limit), so hostile nesting cannot overflow the call stack.

use crate::io::text::quote;
use crate::{Error, Result};

/// Deeper nesting than any VTK file has; beyond it the input is rejected.
const MAX_DEPTH: usize = 64;

/// More attributes on one element than any VTK file has (its writers use fewer than 20); beyond
/// it the input is rejected, so lookups by name stay cheap.
const MAX_ATTRIBUTES: usize = 256;

/// One XML element with its attributes, children and concatenated text.
#[derive(Debug, Clone, Default)]
pub(crate) struct Element {
    pub name: String,
    pub attributes: Vec<(String, String)>,
    pub children: Vec<Element>,
    pub text: String,
    /// Byte offset of the start tag, for error messages.
    pub offset: usize,
}

impl Element {
    /// The value of attribute `name`, if present.
    pub fn attribute(&self, name: &str) -> Option<&str> {
        self.attributes
            .iter()
            .find(|(k, _)| k == name)
            .map(|(_, v)| v.as_str())
    }

    /// The one child called `name`, or `None` when there is none.
    pub fn child(&self, name: &str) -> Option<&Element> {
        self.children.iter().find(|c| c.name == name)
    }
}

/// Where the `<AppendedData>` section's bytes begin.
#[derive(Debug, Clone)]
pub(crate) struct Appended {
    /// The `encoding` attribute: `raw` or `base64`.
    pub encoding: String,
    /// Byte offset of the first byte after the `_` marker; array offsets count from here.
    pub start: usize,
}

/// The element tree of a VTK XML file and its appended section, if any.
#[derive(Debug, Clone)]
pub(crate) struct Document {
    pub root: Element,
    pub appended: Option<Appended>,
}

struct Parser<'a> {
    bytes: &'a [u8],
    pos: usize,
    format: &'static str,
}

/// Parses `bytes` as a VTK XML file; `format` names the file type in errors (`"vti"`, `"vtp"`).
pub(crate) fn parse(bytes: &[u8], format: &'static str) -> Result<Document> {
    Parser {
        bytes,
        pos: 0,
        format,
    }
    .document()
}

impl<'a> Parser<'a> {
    fn error(&self, message: impl Into<String>, at: usize) -> Error {
        Error::format_at(self.format, message, format!("byte {at}"))
    }

    fn starts_with(&self, prefix: &str) -> bool {
        self.bytes[self.pos..].starts_with(prefix.as_bytes())
    }

    /// Moves past the next occurrence of `end`, or fails with `what` not closed.
    fn skip_past(&mut self, end: &str, what: &str) -> Result<usize> {
        let start = self.pos;
        match find(&self.bytes[self.pos..], end.as_bytes()) {
            Some(i) => {
                self.pos += i + end.len();
                Ok(start + i)
            }
            None => Err(self.error(
                format!("truncated: {what} is not closed (no `{end}`)"),
                start,
            )),
        }
    }

    fn skip_whitespace(&mut self) {
        while self.pos < self.bytes.len() && self.bytes[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
    }

    fn str_at(&self, start: usize, end: usize) -> Result<&'a str> {
        std::str::from_utf8(&self.bytes[start..end])
            .map_err(|_| self.error("invalid UTF-8 in the XML part of the file", start))
    }

    fn name(&mut self) -> Result<String> {
        let start = self.pos;
        while self.pos < self.bytes.len() {
            let b = self.bytes[self.pos];
            if b.is_ascii_whitespace() || matches!(b, b'/' | b'>' | b'=' | b'<' | b'"' | b'\'') {
                break;
            }
            self.pos += 1;
        }
        if self.pos == start {
            return Err(self.error("malformed XML: expected a name", start));
        }
        Ok(self.str_at(start, self.pos)?.to_string())
    }

    /// Parses a start tag after its `<`; returns the element and whether it closed itself (`/>`).
    fn start_tag(&mut self, offset: usize) -> Result<(Element, bool)> {
        let name = self.name()?;
        let mut element = Element {
            name,
            offset,
            ..Element::default()
        };
        // A hash set keeps the duplicate check linear in the number of attributes.
        let mut seen = std::collections::HashSet::new();
        loop {
            self.skip_whitespace();
            if self.pos >= self.bytes.len() {
                return Err(self.error(
                    format!(
                        "truncated: start tag {} is not closed",
                        quote(&element.name)
                    ),
                    offset,
                ));
            }
            if self.starts_with("/>") {
                self.pos += 2;
                return Ok((element, true));
            }
            if self.starts_with(">") {
                self.pos += 1;
                return Ok((element, false));
            }
            let key_at = self.pos;
            let key = self.name()?;
            self.skip_whitespace();
            if !self.starts_with("=") {
                return Err(self.error(
                    format!("malformed XML: attribute {} has no value", quote(&key)),
                    key_at,
                ));
            }
            self.pos += 1;
            self.skip_whitespace();
            let delimiter = match self.bytes.get(self.pos) {
                Some(&q @ (b'"' | b'\'')) => q,
                Some(_) => {
                    return Err(self.error(
                        format!(
                            "malformed XML: value of attribute {} is not quoted",
                            quote(&key)
                        ),
                        self.pos,
                    ));
                }
                None => {
                    return Err(self.error(
                        format!("truncated: attribute {} has no value", quote(&key)),
                        key_at,
                    ));
                }
            };
            self.pos += 1;
            let value_at = self.pos;
            let Some(len) = self.bytes[self.pos..].iter().position(|&b| b == delimiter) else {
                return Err(self.error(
                    format!(
                        "truncated: value of attribute {} is not closed",
                        quote(&key)
                    ),
                    value_at,
                ));
            };
            let raw = self.str_at(value_at, value_at + len)?;
            self.pos = value_at + len + 1;
            let value = unescape(raw).map_err(|m| self.error(m, value_at))?;
            if element.attributes.len() >= MAX_ATTRIBUTES {
                return Err(self.error(
                    format!(
                        "element {} has more than {MAX_ATTRIBUTES} attributes (VTK writes fewer \
                         than 20)",
                        quote(&element.name)
                    ),
                    offset,
                ));
            }
            if !seen.insert(key.clone()) {
                return Err(self.error(
                    format!("malformed XML: attribute {} appears twice", quote(&key)),
                    key_at,
                ));
            }
            element.attributes.push((key, value));
        }
    }

    fn document(mut self) -> Result<Document> {
        let mut stack: Vec<Element> = Vec::new();
        let mut root: Option<Element> = None;
        let mut appended = None;
        while self.pos < self.bytes.len() {
            let at = self.pos;
            if self.starts_with("<?") {
                self.skip_past("?>", "processing instruction")?;
            } else if self.starts_with("<!--") {
                self.skip_past("-->", "comment")?;
            } else if self.starts_with("<![CDATA[") {
                self.pos += "<![CDATA[".len();
                let start = self.pos;
                let end = self.skip_past("]]>", "CDATA section")?;
                let text = self.str_at(start, end)?;
                match stack.last_mut() {
                    Some(top) => top.text.push_str(text),
                    None => return Err(self.error("malformed XML: CDATA outside any element", at)),
                }
            } else if self.starts_with("<!") {
                self.skip_past(">", "declaration")?;
            } else if self.starts_with("</") {
                self.pos += 2;
                let name = self.name()?;
                self.skip_whitespace();
                if !self.starts_with(">") {
                    return Err(self.error(
                        format!("malformed XML: end tag {} is not closed", quote(&name)),
                        at,
                    ));
                }
                self.pos += 1;
                let Some(element) = stack.pop() else {
                    return Err(self.error(
                        format!(
                            "malformed XML: end tag {} without a start tag",
                            quote(&name)
                        ),
                        at,
                    ));
                };
                if element.name != name {
                    return Err(self.error(
                        format!(
                            "malformed XML: element {} is closed by end tag {}",
                            quote(&element.name),
                            quote(&name)
                        ),
                        at,
                    ));
                }
                self.attach(element, &mut stack, &mut root, at)?;
            } else if self.starts_with("<") {
                self.pos += 1;
                let (element, closed) = self.start_tag(at)?;
                if element.name == "AppendedData" {
                    appended = Some(self.appended_start(&element)?);
                    // The rest of the file is binary; close the open elements implicitly.
                    self.attach(element, &mut stack, &mut root, at)?;
                    while let Some(open) = stack.pop() {
                        self.attach(open, &mut stack, &mut root, at)?;
                    }
                    break;
                }
                if closed {
                    self.attach(element, &mut stack, &mut root, at)?;
                } else {
                    if stack.len() >= MAX_DEPTH {
                        return Err(
                            self.error(format!("elements nested deeper than {MAX_DEPTH}"), at)
                        );
                    }
                    stack.push(element);
                }
            } else {
                let end = self.bytes[self.pos..]
                    .iter()
                    .position(|&b| b == b'<')
                    .map_or(self.bytes.len(), |i| self.pos + i);
                if stack.is_empty() {
                    if self.bytes[self.pos..end]
                        .iter()
                        .all(u8::is_ascii_whitespace)
                    {
                        self.pos = end;
                        continue;
                    }
                    let message = if root.is_none() {
                        "not an XML file (it does not start with an element)"
                    } else {
                        "malformed XML: text after the root element"
                    };
                    return Err(self.error(message, at));
                }
                let raw = self.str_at(self.pos, end)?;
                self.pos = end;
                let text = unescape(raw).map_err(|m| self.error(m, at))?;
                if let Some(top) = stack.last_mut() {
                    top.text.push_str(&text);
                }
            }
        }
        if let Some(open) = stack.last() {
            return Err(self.error(
                format!("truncated: element {} is not closed", quote(&open.name)),
                open.offset,
            ));
        }
        match root {
            Some(root) => Ok(Document { root, appended }),
            None => Err(Error::format(
                self.format,
                "no XML element found (empty or not an XML file)",
            )),
        }
    }

    fn attach(
        &self,
        element: Element,
        stack: &mut [Element],
        root: &mut Option<Element>,
        at: usize,
    ) -> Result<()> {
        match stack.last_mut() {
            Some(parent) => parent.children.push(element),
            None if root.is_none() => *root = Some(element),
            None => return Err(self.error("malformed XML: more than one root element", at)),
        }
        Ok(())
    }

    /// After `<AppendedData ...>`: skips whitespace up to the `_` marker and returns where the
    /// data begins.
    fn appended_start(&mut self, element: &Element) -> Result<Appended> {
        let encoding = element.attribute("encoding").unwrap_or("raw").to_string();
        self.skip_whitespace();
        match self.bytes.get(self.pos) {
            Some(b'_') => Ok(Appended {
                encoding,
                start: self.pos + 1,
            }),
            Some(_) => Err(self.error("AppendedData does not start with `_`", self.pos)),
            None => Err(self.error("truncated: AppendedData holds no data", self.pos)),
        }
    }
}

/// Position of `needle` in `haystack`.
pub(crate) fn find(haystack: &[u8], needle: &[u8]) -> Option<usize> {
    if needle.is_empty() || haystack.len() < needle.len() {
        return None;
    }
    haystack.windows(needle.len()).position(|w| w == needle)
}

/// Replaces the five predefined entities and numeric character references.
fn unescape(raw: &str) -> std::result::Result<String, String> {
    if !raw.contains('&') {
        return Ok(raw.to_string());
    }
    let mut out = String::with_capacity(raw.len());
    let mut rest = raw;
    while let Some(amp) = rest.find('&') {
        out.push_str(&rest[..amp]);
        let after = &rest[amp + 1..];
        let Some(semi) = after.find(';') else {
            return Err("malformed XML: `&` without a closing `;`".into());
        };
        let entity = &after[..semi];
        let c = match entity {
            "lt" => '<',
            "gt" => '>',
            "amp" => '&',
            "quot" => '"',
            "apos" => '\'',
            _ => {
                let code = if let Some(hex) = entity.strip_prefix("#x") {
                    u32::from_str_radix(hex, 16).ok()
                } else if let Some(dec) = entity.strip_prefix('#') {
                    dec.parse().ok()
                } else {
                    None
                };
                code.and_then(char::from_u32)
                    .ok_or_else(|| format!("malformed XML: unknown entity `&{entity};`"))?
            }
        };
        out.push(c);
        rest = &after[semi + 1..];
    }
    out.push_str(rest);
    Ok(out)
}

/// Escapes text for an attribute value or element content.
pub(crate) fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '&' => out.push_str("&amp;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            _ => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_elements_attributes_text_and_skips_prolog_and_comments() {
        let doc = parse(
            br#"<?xml version="1.0"?>
<!-- a comment with <tags> -->
<A x="1" y='two &amp; three'>
  <B/>
  <C>hello &lt;world&gt; &#65;&#x42;<![CDATA[<raw>]]></C>
</A>
"#,
            "test",
        )
        .unwrap();
        assert_eq!(doc.root.name, "A");
        assert_eq!(doc.root.attribute("y"), Some("two & three"));
        assert_eq!(doc.root.children.len(), 2);
        assert_eq!(doc.root.child("C").unwrap().text, "hello <world> AB<raw>");
        assert!(doc.appended.is_none());
    }

    #[test]
    fn stops_at_appended_data_and_records_its_start() {
        let bytes = b"<V><P/><AppendedData encoding=\"raw\">\n  _\x00<\xff</AppendedData></V>";
        let doc = parse(bytes, "test").unwrap();
        let appended = doc.appended.unwrap();
        assert_eq!(appended.encoding, "raw");
        assert_eq!(bytes[appended.start], 0);
        assert_eq!(doc.root.children.len(), 2);
    }

    #[test]
    fn rejects_malformed_and_truncated_xml_with_a_reason() {
        let cases: [(&[u8], &str); 10] = [
            (b"", "no XML element"),
            (b"<A><B></A>", "closed by"),
            (b"<A x=1/>", "not quoted"),
            (b"<A x=\"1/>", "not closed"),
            (b"<A>", "not closed"),
            (b"<A></A><B/>", "more than one root"),
            (b"<A>&bogus;</A>", "unknown entity"),
            (b"<A x=\"1\" x=\"2\"/>", "twice"),
            (b"<A><AppendedData>xyz", "does not start with `_`"),
            (b"<!-- open", "not closed"),
        ];
        for (input, expected) in cases {
            let message = parse(input, "test").unwrap_err().to_string();
            assert!(message.contains(expected), "{message:?} lacks {expected:?}");
        }
    }

    #[test]
    fn many_attributes_are_refused_quickly_and_duplicates_found() {
        let attributes: String = (0..200_000).map(|i| format!(" a{i}=\"{i}\"")).collect();
        let input = format!("<A{attributes}/>");
        let message = parse(input.as_bytes(), "test").unwrap_err().to_string();
        assert!(message.contains("more than 256 attributes"), "{message}");
        let distinct: String = (0..MAX_ATTRIBUTES)
            .map(|i| format!(" a{i}=\"{i}\""))
            .collect();
        let doc = parse(format!("<A{distinct}/>").as_bytes(), "test").unwrap();
        assert_eq!(doc.root.attributes.len(), MAX_ATTRIBUTES);
        let twice = format!("<A{} a7=\"x\"/>", &distinct[..distinct.len() / 2]);
        let message = parse(twice.as_bytes(), "test").unwrap_err().to_string();
        assert!(message.contains("`a7` appears twice"), "{message}");
    }

    #[test]
    fn deep_nesting_is_rejected_not_overflowed() {
        let input = "<a>".repeat(100_000);
        let message = parse(input.as_bytes(), "test").unwrap_err().to_string();
        assert!(message.contains("nested deeper"), "{message}");
    }

    #[test]
    fn escape_round_trips_through_unescape() {
        let text = r#"a<b>&"c'"#;
        assert_eq!(unescape(&escape(text)).unwrap(), text);
    }
}
