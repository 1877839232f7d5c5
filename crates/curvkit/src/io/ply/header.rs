//! The PLY header: format line, elements and their properties.

use super::{FMT, PlyFormat};
use crate::io::text::quote;
use crate::{Error, Result};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(name: &str) -> Option<Scalar> {
        Some(match name {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }

    pub(super) fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    /// Decodes one value from the start of `b` (which holds at least `size()` bytes).
    #[inline]
    pub(super) fn decode(self, b: &[u8], big: bool) -> f64 {
        macro_rules! get {
            ($t:ty, $n:expr) => {{
                let mut a = [0u8; $n];
                a.copy_from_slice(&b[..$n]);
                if big {
                    <$t>::from_be_bytes(a) as f64
                } else {
                    <$t>::from_le_bytes(a) as f64
                }
            }};
        }
        match self {
            Scalar::I8 => b[0] as i8 as f64,
            Scalar::U8 => b[0] as f64,
            Scalar::I16 => get!(i16, 2),
            Scalar::U16 => get!(u16, 2),
            Scalar::I32 => get!(i32, 4),
            Scalar::U32 => get!(u32, 4),
            Scalar::F32 => get!(f32, 4),
            Scalar::F64 => get!(f64, 8),
        }
    }

    pub(super) fn is_integer(self) -> bool {
        !matches!(self, Scalar::F32 | Scalar::F64)
    }
}

#[derive(Debug, Clone)]
pub(super) enum PropertyKind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

#[derive(Debug, Clone)]
pub(super) struct Property {
    pub(super) name: String,
    pub(super) kind: PropertyKind,
}

#[derive(Debug, Clone)]
pub(super) struct Element {
    pub(super) name: String,
    pub(super) count: usize,
    pub(super) properties: Vec<Property>,
}

impl Element {
    /// Byte size of one item when every property is scalar.
    pub(super) fn fixed_stride(&self) -> Option<usize> {
        self.properties
            .iter()
            .map(|p| match p.kind {
                PropertyKind::Scalar(s) => Some(s.size()),
                PropertyKind::List { .. } => None,
            })
            .sum()
    }

    /// Fewest bytes one binary item takes: its scalars and the counts of its (empty) lists.
    pub(super) fn min_record_size(&self) -> usize {
        self.properties
            .iter()
            .map(|p| match p.kind {
                PropertyKind::Scalar(s) => s.size(),
                PropertyKind::List { count, .. } => count.size(),
            })
            .sum()
    }
}

pub(super) struct Header {
    pub(super) format: PlyFormat,
    pub(super) elements: Vec<Element>,
    pub(super) body_start: usize,
}

pub(super) fn parse_header(bytes: &[u8]) -> Result<Header> {
    if !bytes.starts_with(b"ply") {
        return Err(Error::format(
            FMT,
            "not a PLY file (does not start with `ply`)",
        ));
    }
    let end = find(bytes, b"end_header").ok_or_else(|| {
        if bytes.len() > MAX_HEADER_BYTES {
            Error::format(
                FMT,
                format!(
                    "no `end_header` in the first {} MiB: the header is longer than the {} MiB \
                     curvkit accepts, or the file is not PLY",
                    MAX_HEADER_BYTES >> 20,
                    MAX_HEADER_BYTES >> 20
                ),
            )
        } else {
            Error::format(FMT, "header has no `end_header` line")
        }
    })?;
    let mut body_start = end + b"end_header".len();
    // The header ends with `end_header` and a single line break (LF or CRLF).
    if bytes.get(body_start) == Some(&b'\r') {
        body_start += 1;
    }
    if bytes.get(body_start) == Some(&b'\n') {
        body_start += 1;
    }
    let text = std::str::from_utf8(&bytes[..end])
        .map_err(|_| Error::format(FMT, "header is not valid text"))?;
    let mut format = None;
    let mut elements: Vec<Element> = Vec::new();
    let mut seen_properties: std::collections::HashSet<(usize, String)> =
        std::collections::HashSet::new();
    for (n, line) in text.lines().enumerate().skip(1) {
        let at = || format!("header line {}", n + 1);
        let mut words = line.split_ascii_whitespace();
        match words.next() {
            None | Some("comment") | Some("obj_info") => {}
            Some("format") => {
                let f = match (words.next(), words.next()) {
                    (Some("ascii"), _) => PlyFormat::Ascii,
                    (Some("binary_little_endian"), _) => PlyFormat::BinaryLittleEndian,
                    (Some("binary_big_endian"), _) => PlyFormat::BinaryBigEndian,
                    (other, _) => {
                        return Err(Error::format_at(
                            FMT,
                            format!("unknown format {}", quote(other.unwrap_or(""))),
                            at(),
                        ));
                    }
                };
                format = Some(f);
            }
            Some("element") => {
                let name = words
                    .next()
                    .ok_or_else(|| Error::format_at(FMT, "element without a name", at()))?;
                let count = words
                    .next()
                    .and_then(|c| c.parse::<usize>().ok())
                    .ok_or_else(|| {
                        Error::format_at(
                            FMT,
                            format!("element {} has no valid count", quote(name)),
                            at(),
                        )
                    })?;
                elements.push(Element {
                    name: name.to_string(),
                    count,
                    properties: Vec::new(),
                });
            }
            Some("property") => {
                let element_index = elements.len();
                let element = elements
                    .last_mut()
                    .ok_or_else(|| Error::format_at(FMT, "property before any element", at()))?;
                let ty = words.next().unwrap_or("");
                let bad_type = |t: &str| {
                    Error::format_at(FMT, format!("unknown property type {}", quote(t)), at())
                };
                let kind = if ty == "list" {
                    let c = words.next().unwrap_or("");
                    let i = words.next().unwrap_or("");
                    let count = Scalar::parse(c).ok_or_else(|| bad_type(c))?;
                    let item = Scalar::parse(i).ok_or_else(|| bad_type(i))?;
                    if !count.is_integer() {
                        return Err(Error::format_at(
                            FMT,
                            "list count type must be an integer",
                            at(),
                        ));
                    }
                    PropertyKind::List { count, item }
                } else {
                    PropertyKind::Scalar(Scalar::parse(ty).ok_or_else(|| bad_type(ty))?)
                };
                let name = words
                    .next()
                    .ok_or_else(|| Error::format_at(FMT, "property without a name", at()))?;
                // A repeated name would make one column shadow the other silently.
                if !seen_properties.insert((element_index, name.to_string())) {
                    return Err(Error::format_at(
                        FMT,
                        format!(
                            "property {} is declared twice in element {}",
                            quote(name),
                            quote(&element.name)
                        ),
                        at(),
                    ));
                }
                element.properties.push(Property {
                    name: name.to_string(),
                    kind,
                });
            }
            Some(other) => {
                return Err(Error::format_at(
                    FMT,
                    format!("unexpected header keyword {}", quote(other)),
                    at(),
                ));
            }
        }
    }
    let format = format.ok_or_else(|| Error::format(FMT, "header has no `format` line"))?;
    check_counts_fit(&elements, format, &bytes[body_start.min(bytes.len())..])?;
    Ok(Header {
        format,
        elements,
        body_start,
    })
}

/// Refuses element counts the body cannot hold, before any loop runs over them: a count is a
/// number in the header, and an element without properties (or a huge count) would otherwise
/// make the reader spin through 2⁶⁴ items that consume no input. In ASCII every item takes at
/// least one line; in binary, every item takes at least its scalars and list counts.
fn check_counts_fit(elements: &[Element], format: PlyFormat, body: &[u8]) -> Result<()> {
    let too_many = |el: &Element, room: String| {
        Error::format_at(
            FMT,
            format!(
                "element {} declares {} items but {room}",
                quote(&el.name),
                el.count
            ),
            format!("element {}", quote(&el.name)),
        )
    };
    if format == PlyFormat::Ascii {
        let lines = body.iter().filter(|&&b| b == b'\n').count() + 1;
        let mut used = 0usize;
        for el in elements {
            used = used.saturating_add(el.count);
            if used > lines {
                return Err(too_many(
                    el,
                    format!(
                        "the ASCII body has only {lines} lines (one item per line): the file is \
                         truncated or its header is wrong"
                    ),
                ));
            }
        }
        return Ok(());
    }
    let mut used = 0usize;
    for el in elements {
        let needed = el.min_record_size().checked_mul(el.count);
        used = needed
            .and_then(|n| used.checked_add(n))
            .unwrap_or(usize::MAX);
        if used > body.len() {
            return Err(too_many(
                el,
                format!(
                    "the binary body of {} bytes cannot hold them (at least {} bytes each): \
                     the file is truncated or its header is wrong",
                    body.len(),
                    el.min_record_size()
                ),
            ));
        }
    }
    Ok(())
}

/// The most header bytes the reader looks through for `end_header`.
const MAX_HEADER_BYTES: usize = 1 << 20;

fn find(haystack: &[u8], needle: &[u8]) -> Option<usize> {
    // The header is short; search only its plausible range so a binary body is not scanned.
    let limit = haystack.len().min(MAX_HEADER_BYTES);
    haystack[..limit]
        .windows(needle.len())
        .position(|w| w == needle)
}
