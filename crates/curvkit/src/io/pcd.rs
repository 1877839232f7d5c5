//! Point Cloud Library PCD files, versions 0.6 and 0.7, as PCL's "The PCD (Point Cloud Data)
//! file format" documentation lays them out: a text header of `VERSION`, `FIELDS`, `SIZE`,
//! `TYPE`, `COUNT`, `WIDTH`, `HEIGHT`, `VIEWPOINT`, `POINTS` and `DATA` lines, then the points
//! as `ascii` (one point per line), `binary` (packed records, row after row) or
//! `binary_compressed` (a little-endian `u32` compressed size and `u32` decompressed size, then
//! LZF data decompressing to each field's values for all points in turn, field after field).
//!
//! What is kept: `x y z` (any numeric type) as positions, `normal_x normal_y normal_z` as
//! normals, and every other one-element field as a per-point field of its name. Packed colours
//! (`rgb`, `rgba`: four bytes stored in a float), padding (`_`) and multi-element fields
//! (descriptors such as `fpfh`) are skipped, since none is one number per point. Points with a
//! non-finite coordinate — PCL's marker of "no return" in organised clouds, `HEIGHT` > 1 — are
//! left out and counted in [`PcdCloud::skipped_non_finite`]; a non-finite normal on a kept point
//! drops the normals of the whole file, as a zero normal does in the other readers (a
//! [`PointCloud`] has normals for all points or none).
//!
//! No crate was used: `pcd-rs` (0.13) reads all three encodings but sizes its buffers from the
//! header's counts without checking them against the file, and the `lzf` crate is deprecated.
//! Before allocating, the header's point count is checked against the data the file holds:
//! `binary` exactly (`POINTS` × record size bytes), `ascii` at two characters a value, and for
//! `binary_compressed` the decompressed size must be `POINTS` × record size and at most
//! [`LZF_MAX_RATIO`] times the compressed bytes. Memory is the file, the decompressed records
//! and 8 bytes per kept value.

use std::path::Path;

use crate::surface::point_cloud::PointCloud;
use crate::{Error, Progress, Result};

const FORMAT: &str = "pcd";

/// The most an LZF stream can grow on decompression: a three-byte back reference copies at most
/// 264 bytes (liblzf's `lzf_d.c`: length 7 + 255 + 2), so 88 bytes out per byte in.
pub const LZF_MAX_RATIO: u64 = 88;

/// Longest header PCL writes is a few hundred bytes; a file without `DATA` within this many is
/// not a PCD file.
pub const MAX_HEADER_BYTES: usize = 1 << 16;

/// A PCD file's points, with the count of points left out for a non-finite coordinate.
#[derive(Debug, Clone, PartialEq)]
pub struct PcdCloud {
    /// The finite points, their normals and one-element fields.
    pub cloud: PointCloud,
    /// Points of the file left out because a coordinate was NaN or infinite.
    pub skipped_non_finite: usize,
}

/// Reads a `.pcd` file as [`read_pcd`] does, keeping the cloud alone (the format table's
/// reader).
pub(super) fn read_pcd_points(path: &Path, progress: &dyn Progress) -> Result<PointCloud> {
    read_pcd(path, progress).map(|pcd| pcd.cloud)
}

/// Reads a `.pcd` file (see the module docs).
///
/// Errors: no `VERSION`/`FIELDS`/…/`DATA` header, another version, inconsistent `SIZE`, `TYPE`
/// and `COUNT` lists, `WIDTH` × `HEIGHT` ≠ `POINTS`, a count the data cannot hold, a corrupt
/// LZF stream, no finite point.
pub fn read_pcd(path: &Path, progress: &dyn Progress) -> Result<PcdCloud> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    parse_pcd(&bytes, progress)
}

/// The points of PCD bytes, as [`read_pcd`] reads a file.
pub fn parse_pcd(bytes: &[u8], progress: &dyn Progress) -> Result<PcdCloud> {
    let (header, body) = parse_header(bytes)?;
    progress.start("reading points", header.points as u64);
    let columns = match header.data {
        Encoding::Ascii => ascii_columns(&header, body)?,
        Encoding::Binary => binary_columns(&header, body, Layout::RowMajor)?,
        Encoding::BinaryCompressed => {
            let records = decompress_body(&header, body)?;
            binary_columns(&header, &records, Layout::ColumnMajor)?
        }
    };
    progress.advance(header.points as u64);
    progress.finish();
    assemble(&header, columns)
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Signed,
    Unsigned,
    Float,
}

#[derive(Debug, Clone)]
struct Field {
    name: String,
    size: usize,
    kind: Kind,
    count: usize,
}

impl Field {
    fn bytes(&self) -> usize {
        self.size * self.count
    }

    /// A field that becomes a column of the cloud: one number per point, not a packed colour or
    /// padding.
    fn is_kept(&self) -> bool {
        self.count == 1 && !matches!(self.name.as_str(), "_" | "rgb" | "rgba")
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Encoding {
    Ascii,
    Binary,
    BinaryCompressed,
}

#[derive(Debug, Clone)]
struct Header {
    fields: Vec<Field>,
    points: usize,
    data: Encoding,
}

impl Header {
    fn record_bytes(&self) -> usize {
        self.fields.iter().map(Field::bytes).sum()
    }

    fn values_per_point(&self) -> usize {
        self.fields.iter().map(|f| f.count).sum()
    }
}

/// The header's lines by keyword, in order, and the bytes after the `DATA` line.
fn parse_header(bytes: &[u8]) -> Result<(Header, &[u8])> {
    let mut lines = HeaderLines::default();
    let mut at = 0;
    loop {
        if at >= bytes.len().min(MAX_HEADER_BYTES) {
            return Err(Error::format(
                FORMAT,
                format!(
                    "not a PCD file: no DATA line in its first {} bytes",
                    bytes.len().min(MAX_HEADER_BYTES)
                ),
            ));
        }
        let rest = &bytes[at..];
        let end = rest.iter().position(|&b| b == b'\n').unwrap_or(rest.len());
        let line = std::str::from_utf8(&rest[..end])
            .map_err(|_| Error::format(FORMAT, "not a PCD file: its header is not text"))?
            .trim();
        at += (end + 1).min(rest.len());
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let (keyword, values) = line.split_once(char::is_whitespace).unwrap_or((line, ""));
        if lines.take(keyword, values.trim())? {
            break;
        }
    }
    Ok((lines.finish()?, &bytes[at.min(bytes.len())..]))
}

#[derive(Debug, Default)]
struct HeaderLines {
    version: Option<String>,
    fields: Option<Vec<String>>,
    size: Option<Vec<String>>,
    kind: Option<Vec<String>>,
    count: Option<Vec<String>>,
    width: Option<String>,
    height: Option<String>,
    points: Option<String>,
    data: Option<String>,
}

impl HeaderLines {
    /// Records one header line; true at `DATA`, the last.
    fn take(&mut self, keyword: &str, values: &str) -> Result<bool> {
        let words = || values.split_whitespace().map(str::to_string).collect();
        match keyword {
            "VERSION" => self.version = Some(values.to_string()),
            "FIELDS" => self.fields = Some(words()),
            "SIZE" => self.size = Some(words()),
            "TYPE" => self.kind = Some(words()),
            "COUNT" => self.count = Some(words()),
            "WIDTH" => self.width = Some(values.to_string()),
            "HEIGHT" => self.height = Some(values.to_string()),
            "VIEWPOINT" => {}
            "POINTS" => self.points = Some(values.to_string()),
            "DATA" => {
                self.data = Some(values.to_string());
                return Ok(true);
            }
            other if self.version.is_none() => {
                return Err(Error::format(
                    FORMAT,
                    format!(
                        "not a PCD file: it starts with {} rather than VERSION",
                        super::text::quote(other)
                    ),
                ));
            }
            other => {
                return Err(Error::format(
                    FORMAT,
                    format!("unknown header line {}", super::text::quote(other)),
                ));
            }
        }
        Ok(false)
    }

    fn finish(self) -> Result<Header> {
        let version = required(self.version, "VERSION")?;
        if !matches!(version.as_str(), "0.7" | ".7" | "0.6" | ".6") {
            return Err(Error::format(
                FORMAT,
                format!(
                    "VERSION {} is not read (PCD 0.6 and 0.7 are)",
                    super::text::quote(&version)
                ),
            ));
        }
        let names = required(self.fields, "FIELDS")?;
        let sizes = required(self.size, "SIZE")?;
        let kinds = required(self.kind, "TYPE")?;
        // COUNT is optional in 0.6 files: one element per field.
        let counts = self
            .count
            .unwrap_or_else(|| vec!["1".to_string(); names.len()]);
        let fields = fields(names, &sizes, &kinds, &counts)?;
        let width = number(&required(self.width, "WIDTH")?, "WIDTH")?;
        let height = number(&required(self.height, "HEIGHT")?, "HEIGHT")?;
        let points = match self.points {
            Some(p) => number(&p, "POINTS")?,
            None => width.saturating_mul(height),
        };
        if width.checked_mul(height) != Some(points) {
            return Err(Error::format(
                FORMAT,
                format!("WIDTH {width} × HEIGHT {height} is not POINTS {points}"),
            ));
        }
        let data = match required(self.data, "DATA")?.as_str() {
            "ascii" => Encoding::Ascii,
            "binary" => Encoding::Binary,
            "binary_compressed" => Encoding::BinaryCompressed,
            other => {
                return Err(Error::format(
                    FORMAT,
                    format!(
                        "DATA {} is not read (ascii, binary and binary_compressed are)",
                        super::text::quote(other)
                    ),
                ));
            }
        };
        Ok(Header {
            fields,
            points,
            data,
        })
    }
}

fn required<T>(value: Option<T>, keyword: &str) -> Result<T> {
    value.ok_or_else(|| Error::format(FORMAT, format!("the header has no {keyword} line")))
}

fn number(text: &str, keyword: &str) -> Result<usize> {
    text.parse().map_err(|_| {
        Error::format(
            FORMAT,
            format!("{keyword} {} is not a count", super::text::quote(text)),
        )
    })
}

fn fields(
    names: Vec<String>,
    sizes: &[String],
    kinds: &[String],
    counts: &[String],
) -> Result<Vec<Field>> {
    if names.is_empty() || sizes.len() != names.len() || kinds.len() != names.len() {
        return Err(Error::format(
            FORMAT,
            format!(
                "FIELDS names {} fields, SIZE gives {} sizes and TYPE {} types",
                names.len(),
                sizes.len(),
                kinds.len()
            ),
        ));
    }
    if counts.len() != names.len() {
        return Err(Error::format(
            FORMAT,
            format!(
                "FIELDS names {} fields, COUNT gives {} counts",
                names.len(),
                counts.len()
            ),
        ));
    }
    let mut fields = Vec::with_capacity(names.len());
    for (((name, size), kind), count) in names.into_iter().zip(sizes).zip(kinds).zip(counts) {
        let size = number(size, "SIZE")?;
        let count = number(count, "COUNT")?;
        let kind = match (kind.as_str(), size) {
            ("F", 4 | 8) => Kind::Float,
            ("I", 1 | 2 | 4 | 8) => Kind::Signed,
            ("U", 1 | 2 | 4 | 8) => Kind::Unsigned,
            _ => {
                return Err(Error::format(
                    FORMAT,
                    format!(
                        "field {} has TYPE {} of SIZE {size}, not a PCD type (F 4 or 8, I or U \
                         1, 2, 4 or 8)",
                        super::text::quote(&name),
                        super::text::quote(kind)
                    ),
                ));
            }
        };
        if count == 0 || count > 1 << 20 {
            return Err(Error::format(
                FORMAT,
                format!("field {} has COUNT {count}", super::text::quote(&name)),
            ));
        }
        fields.push(Field {
            name,
            size,
            kind,
            count,
        });
    }
    for xyz in ["x", "y", "z"] {
        if !fields.iter().any(|f| f.name == xyz && f.count == 1) {
            return Err(Error::format(
                FORMAT,
                format!("FIELDS has no one-element `{xyz}`"),
            ));
        }
    }
    Ok(fields)
}

/// The kept fields' values, one vector per field of the header (empty for the others).
type Columns = Vec<Vec<f64>>;

fn empty_columns(header: &Header) -> Columns {
    header
        .fields
        .iter()
        .map(|f| {
            if f.is_kept() {
                Vec::with_capacity(header.points)
            } else {
                Vec::new()
            }
        })
        .collect()
}

fn ascii_columns(header: &Header, body: &[u8]) -> Result<Columns> {
    let values = header.values_per_point();
    // Every value is at least one character and a separator.
    if header.points.saturating_mul(values) > body.len() / 2 + 1 {
        return Err(lying_count(header, body.len()));
    }
    let text = std::str::from_utf8(body)
        .map_err(|_| Error::format(FORMAT, "DATA ascii holds bytes that are not text"))?;
    let mut columns = empty_columns(header);
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    for point in 0..header.points {
        let line = lines.next().ok_or_else(|| {
            Error::format(
                FORMAT,
                format!(
                    "POINTS says {}, the data ends after {point} (truncated)",
                    header.points
                ),
            )
        })?;
        ascii_point(header, line, &mut columns)
            .map_err(|message| Error::format_at(FORMAT, message, format!("point {point}")))?;
    }
    Ok(columns)
}

fn ascii_point(
    header: &Header,
    line: &str,
    columns: &mut Columns,
) -> std::result::Result<(), String> {
    let mut tokens = line.split_whitespace();
    for (field, column) in header.fields.iter().zip(columns.iter_mut()) {
        for element in 0..field.count {
            let token = tokens
                .next()
                .ok_or_else(|| format!("expected {} values", header.values_per_point()))?;
            if field.is_kept() && element == 0 {
                column.push(ascii_value(token)?);
            }
        }
    }
    match tokens.next() {
        Some(_) => Err(format!(
            "more than the {} values FIELDS and COUNT describe",
            header.values_per_point()
        )),
        None => Ok(()),
    }
}

/// A value as PCL's ascii writer prints it; `nan` (any case) is its missing value.
fn ascii_value(token: &str) -> std::result::Result<f64, String> {
    token
        .parse::<f64>()
        .map_err(|_| format!("{} is not a number", super::text::quote(token)))
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Layout {
    /// `binary`: each point's fields together.
    RowMajor,
    /// `binary_compressed` once decompressed: each field's values for all points together.
    ColumnMajor,
}

fn binary_columns(header: &Header, records: &[u8], layout: Layout) -> Result<Columns> {
    let record = header.record_bytes();
    let needed = header
        .points
        .checked_mul(record)
        .ok_or_else(|| lying_count(header, records.len()))?;
    if records.len() < needed {
        return Err(lying_count(header, records.len()));
    }
    let mut columns = empty_columns(header);
    let mut offset = 0;
    for (field, column) in header.fields.iter().zip(columns.iter_mut()) {
        if field.is_kept() {
            for point in 0..header.points {
                let at = match layout {
                    Layout::RowMajor => point * record + offset,
                    Layout::ColumnMajor => offset * header.points + point * field.size,
                };
                column.push(binary_value(field, &records[at..at + field.size]));
            }
        }
        offset += field.bytes();
    }
    Ok(columns)
}

/// One little-endian value (PCL writes the host's order, little-endian on every platform it
/// supports).
fn binary_value(field: &Field, bytes: &[u8]) -> f64 {
    let mut buffer = [0u8; 8];
    buffer[..bytes.len()].copy_from_slice(bytes);
    let bits = u64::from_le_bytes(buffer);
    match (field.kind, field.size) {
        (Kind::Float, 4) => f64::from(f32::from_bits(bits as u32)),
        (Kind::Float, _) => f64::from_bits(bits),
        (Kind::Unsigned, _) => bits as f64,
        (Kind::Signed, size) => {
            let shift = 64 - 8 * size as u32;
            (((bits << shift) as i64) >> shift) as f64
        }
    }
}

fn lying_count(header: &Header, bytes: usize) -> Error {
    Error::format(
        FORMAT,
        format!(
            "POINTS {} of {} bytes is more than the {bytes} bytes of data hold (truncated, or a \
             lying count)",
            header.points,
            header.record_bytes()
        ),
    )
}

/// The decompressed records of a `binary_compressed` body, sizes checked before allocating.
fn decompress_body(header: &Header, body: &[u8]) -> Result<Vec<u8>> {
    let size = |at: usize| -> Result<u64> {
        body.get(at..at + 4)
            .and_then(|b| b.try_into().ok())
            .map(|b| u64::from(u32::from_le_bytes(b)))
            .ok_or_else(|| {
                Error::format(
                    FORMAT,
                    "DATA binary_compressed ends before its two sizes (truncated)",
                )
            })
    };
    let compressed = size(0)?;
    let decompressed = size(4)?;
    let expected = (header.points as u64).saturating_mul(header.record_bytes() as u64);
    if decompressed != expected {
        return Err(Error::format(
            FORMAT,
            format!(
                "the compressed data decompresses to {decompressed} bytes, POINTS {} × {} bytes \
                 is {expected}",
                header.points,
                header.record_bytes()
            ),
        ));
    }
    let stream = body
        .get(8..)
        .and_then(|rest| rest.get(..usize::try_from(compressed).ok()?))
        .ok_or_else(|| {
            Error::format(
                FORMAT,
                format!(
                    "the compressed data should be {compressed} bytes, the file holds {} \
                     (truncated)",
                    body.len().saturating_sub(8)
                ),
            )
        })?;
    if decompressed > compressed.saturating_mul(LZF_MAX_RATIO) {
        return Err(Error::format(
            FORMAT,
            format!(
                "{compressed} bytes of LZF cannot decompress to {decompressed} (at most \
                 {LZF_MAX_RATIO} times as many)"
            ),
        ));
    }
    lzf_decompress(stream, expected as usize)
}

/// Decompresses an LZF stream (liblzf's format, as `lzf_d.c` decodes it) of exactly `length`
/// bytes. A control byte below 32 starts a run of that many plus one literal bytes; any other
/// holds a length (its top three bits, 7 meaning "add the next byte") and the high bits of an
/// offset, the next byte the low bits: copy length + 2 bytes from offset + 1 bytes back.
pub fn lzf_decompress(input: &[u8], length: usize) -> Result<Vec<u8>> {
    let corrupt = |at: usize, what: &str| {
        Error::format_at(
            FORMAT,
            format!("corrupt LZF data: {what}"),
            format!("compressed byte {at}"),
        )
    };
    let mut out = Vec::with_capacity(length);
    let mut at = 0;
    while let Some(&control) = input.get(at) {
        at += 1;
        if control < 32 {
            let run = usize::from(control) + 1;
            let literal = input
                .get(at..at + run)
                .ok_or_else(|| corrupt(at, "a literal run past the end"))?;
            if out.len() + run > length {
                return Err(corrupt(at, "more bytes than the stated size"));
            }
            out.extend_from_slice(literal);
            at += run;
            continue;
        }
        let mut run = usize::from(control >> 5);
        if run == 7 {
            run += usize::from(*input.get(at).ok_or_else(|| corrupt(at, "cut short"))?);
            at += 1;
        }
        let low = usize::from(*input.get(at).ok_or_else(|| corrupt(at, "cut short"))?);
        at += 1;
        let back = ((usize::from(control & 0x1f) << 8) | low) + 1;
        let run = run + 2;
        let start = out
            .len()
            .checked_sub(back)
            .ok_or_else(|| corrupt(at, "a reference before the start"))?;
        if out.len() + run > length {
            return Err(corrupt(at, "more bytes than the stated size"));
        }
        for i in start..start + run {
            out.push(out[i]);
        }
    }
    if out.len() != length {
        return Err(corrupt(
            at,
            &format!("{} bytes decompressed, {length} stated", out.len()),
        ));
    }
    Ok(out)
}

/// The cloud of the kept columns, non-finite points left out.
fn assemble(header: &Header, mut columns: Columns) -> Result<PcdCloud> {
    let index = |name: &str| header.fields.iter().position(|f| f.name == name);
    // a field that is not kept (a COUNT other than 1, a type not read) has no column: a
    // normal_x of COUNT 0 once indexed an empty one
    let column = |i: Option<usize>| {
        i.and_then(|i| columns.get(i))
            .filter(|c| c.len() == header.points)
            .map(Vec::as_slice)
    };
    let (x, y, z) = (index("x"), index("y"), index("z"));
    let normal = [index("normal_x"), index("normal_y"), index("normal_z")];
    let finite: Vec<bool> = match (column(x), column(y), column(z)) {
        (Some(x), Some(y), Some(z)) => (0..header.points)
            .map(|i| x[i].is_finite() && y[i].is_finite() && z[i].is_finite())
            .collect(),
        _ => return Err(Error::format(FORMAT, "FIELDS has no x, y and z")),
    };
    let kept = finite.iter().filter(|&&f| f).count();
    if kept == 0 {
        return Err(Error::Empty(format!(
            "{FORMAT}: none of the {} points has finite coordinates",
            header.points
        )));
    }
    let pick = |values: &[f64]| -> Vec<f64> {
        values
            .iter()
            .zip(&finite)
            .filter(|(_, f)| **f)
            .map(|(v, _)| *v)
            .collect()
    };
    let interleave = |parts: [Option<usize>; 3]| -> Option<Vec<f64>> {
        let [a, b, c] = parts.map(|p| column(p).map(pick));
        let (a, b, c) = (a?, b?, c?);
        Some((0..kept).flat_map(|i| [a[i], b[i], c[i]]).collect())
    };
    let positions = interleave([x, y, z]).unwrap_or_default();
    let normals = interleave(normal).filter(|n| n.iter().all(|v| v.is_finite()));
    let mut cloud = PointCloud::from_flat(3, positions)?;
    if let Some(n) = normals {
        cloud = cloud.with_normals_flat(n)?;
    }
    let coordinates = [x, y, z, normal[0], normal[1], normal[2]];
    for (i, field) in header.fields.iter().enumerate() {
        if field.is_kept() && !coordinates.contains(&Some(i)) {
            let values = pick(&std::mem::take(&mut columns[i]));
            cloud = cloud.with_field(field.name.clone(), values)?;
        }
    }
    Ok(PcdCloud {
        cloud,
        skipped_non_finite: header.points - kept,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::NoProgress;

    fn field_names(cloud: &PointCloud) -> Vec<&str> {
        cloud.fields().iter().map(|f| f.name.as_str()).collect()
    }

    fn header(data: &str, points: usize) -> String {
        format!(
            "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z intensity\nSIZE 4 4 8 2\nTYPE F F F U\n\
             COUNT 1 1 1 1\nWIDTH {points}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {points}\n\
             DATA {data}\n"
        )
    }

    fn record(x: f32, y: f32, z: f64, intensity: u16) -> Vec<u8> {
        [
            x.to_le_bytes().to_vec(),
            y.to_le_bytes().to_vec(),
            z.to_le_bytes().to_vec(),
            intensity.to_le_bytes().to_vec(),
        ]
        .concat()
    }

    #[test]
    fn ascii_with_a_nan_point() {
        let text = header("ascii", 3) + "1 2 3 7\nnan nan nan 0\n4 5 6 9\n";
        let pcd = parse_pcd(text.as_bytes(), &NoProgress).unwrap();
        assert_eq!(pcd.skipped_non_finite, 1);
        assert_eq!(pcd.cloud.positions_flat(), [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        assert_eq!(pcd.cloud.field("intensity").unwrap(), [7.0, 9.0]);
        assert_eq!(field_names(&pcd.cloud), ["intensity"]);
    }

    #[test]
    fn binary_and_compressed_agree() {
        let mut body = record(1.0, 2.0, 3.0, 7);
        body.extend(record(4.0, 5.0, 6.0, 9));
        let binary = [header("binary", 2).into_bytes(), body].concat();
        let a = parse_pcd(&binary, &NoProgress).unwrap();
        // Column-major: x x, y y, z z, intensity intensity, stored as literal LZF runs.
        let columns: Vec<u8> = [
            1f32.to_le_bytes().to_vec(),
            4f32.to_le_bytes().to_vec(),
            2f32.to_le_bytes().to_vec(),
            5f32.to_le_bytes().to_vec(),
            3f64.to_le_bytes().to_vec(),
            6f64.to_le_bytes().to_vec(),
            7u16.to_le_bytes().to_vec(),
            9u16.to_le_bytes().to_vec(),
        ]
        .concat();
        let mut lzf = Vec::new();
        for run in columns.chunks(32) {
            lzf.push(run.len() as u8 - 1);
            lzf.extend_from_slice(run);
        }
        let mut compressed = header("binary_compressed", 2).into_bytes();
        compressed.extend((lzf.len() as u32).to_le_bytes());
        compressed.extend((columns.len() as u32).to_le_bytes());
        compressed.extend(lzf);
        let b = parse_pcd(&compressed, &NoProgress).unwrap();
        assert_eq!(a, b);
        assert_eq!(a.cloud.positions_flat(), [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
    }

    #[test]
    fn lzf_back_references_overlap() {
        // "ab" then a back reference of length 4 at distance 2: "ababab".
        let stream = [1, b'a', b'b', 0b010_00000, 1];
        assert_eq!(lzf_decompress(&stream, 6).unwrap(), b"ababab");
        assert!(lzf_decompress(&stream, 5).is_err());
        assert!(lzf_decompress(&[0b001_00000, 9], 3).is_err());
        assert!(lzf_decompress(&[5, b'a'], 6).is_err());
    }

    #[test]
    fn bad_headers_say_what_is_wrong() {
        let bad = |text: String, expect: &str| {
            let e = parse_pcd(text.as_bytes(), &NoProgress)
                .unwrap_err()
                .to_string();
            assert!(e.contains(expect), "{e} lacks {expect}");
        };
        bad(
            header("ascii", 2).replace("VERSION 0.7", "VERSION 0.9"),
            "VERSION `0.9`",
        );
        bad("ply\nformat ascii 1.0\n".into(), "not a PCD file");
        bad(header("lzma", 1) + "1 2 3 4\n", "DATA `lzma`");
        bad(header("ascii", 2) + "1 2 3 4\n", "truncated");
        bad(header("binary", 1_000_000) + "abcd", "lying count");
        bad(
            header("ascii", 1).replace("SIZE 4 4 8 2", "SIZE 4 4 8"),
            "SIZE gives 3",
        );
        bad(
            header("ascii", 1).replace("TYPE F F F U", "TYPE F F F F"),
            "TYPE `F` of SIZE 2",
        );
        bad(
            header("ascii", 1).replace("WIDTH 1", "WIDTH 2"),
            "WIDTH 2 × HEIGHT 1",
        );
        let mut lying = header("binary_compressed", 1000).into_bytes();
        lying.extend(4u32.to_le_bytes());
        lying.extend(18_000u32.to_le_bytes());
        lying.extend([3, 0, 0, 0]);
        let e = parse_pcd(&lying, &NoProgress).unwrap_err().to_string();
        assert!(e.contains("at most 88 times"), "{e}");
    }
}
