//! Encoding and decoding of VTK XML `DataArray` contents.
//!
//! The layouts follow VTK's XML file format description ("VTK File Formats", section "XML File
//! Formats") and what `vtkXMLWriter` writes:
//! - `format="ascii"`: whitespace-separated numbers in the element text;
//! - `format="binary"`: base64 text inside the element;
//! - `format="appended"`: bytes at `offset` after the `_` of `<AppendedData>`, raw or base64.
//!
//! Binary data starts with a header of `header_type` words (UInt32 or UInt64). Uncompressed, the
//! header is one word, the byte count. Compressed with `vtkZLibDataCompressor` or
//! `vtkLZ4DataCompressor`, it is `[blocks, block size, last block size, compressed size of each
//! block…]` followed by the zlib streams (or raw LZ4 blocks) of the blocks; a last block size of
//! 0 means the last block is full. VTK base64-encodes a
//! compressed array's header and its blocks as separate streams (each with its own padding), so
//! the decoder below accepts padding in the middle of the text.

use std::cell::Cell;
use std::io::Read;
use std::ops::Range;

use base64::Engine;
use base64::engine::general_purpose::STANDARD;
use flate2::Compression;
use rayon::prelude::*;

use crate::io::text::quote;
use crate::{Error, Quality, Result, Vec3};

/// Uncompressed block size VTK uses; our writer uses the same so files look like VTK's.
pub(crate) const BLOCK_SIZE: usize = 1 << 15;

/// The numeric types of VTK's XML formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[allow(
    missing_docs,
    reason = "VTK's own type names, one per Rust primitive of that name"
)]
pub enum ScalarType {
    Int8,
    UInt8,
    Int16,
    UInt16,
    Int32,
    UInt32,
    Int64,
    UInt64,
    Float32,
    Float64,
}

impl ScalarType {
    /// Parses a `type` attribute (`Float64`, `UInt32`, …).
    pub fn from_name(name: &str) -> Option<ScalarType> {
        use ScalarType::*;
        Some(match name {
            "Int8" | "Char" => Int8,
            "UInt8" => UInt8,
            "Int16" => Int16,
            "UInt16" => UInt16,
            "Int32" => Int32,
            "UInt32" => UInt32,
            "Int64" => Int64,
            "UInt64" => UInt64,
            "Float32" => Float32,
            "Float64" => Float64,
            _ => return None,
        })
    }

    /// The `type` attribute value.
    pub fn name(self) -> &'static str {
        use ScalarType::*;
        match self {
            Int8 => "Int8",
            UInt8 => "UInt8",
            Int16 => "Int16",
            UInt16 => "UInt16",
            Int32 => "Int32",
            UInt32 => "UInt32",
            Int64 => "Int64",
            UInt64 => "UInt64",
            Float32 => "Float32",
            Float64 => "Float64",
        }
    }

    /// Bytes per value.
    pub fn size(self) -> usize {
        use ScalarType::*;
        match self {
            Int8 | UInt8 => 1,
            Int16 | UInt16 => 2,
            Int32 | UInt32 | Float32 => 4,
            Int64 | UInt64 | Float64 => 8,
        }
    }

    fn is_float(self) -> bool {
        matches!(self, ScalarType::Float32 | ScalarType::Float64)
    }
}

/// Byte order of binary data (`byte_order` attribute).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum ByteOrder {
    Little,
    Big,
}

/// Width of the size words in front of binary data (`header_type` attribute).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum HeaderType {
    /// 32-bit sizes: VTK before 6.3 and Python VTK's default; arrays up to 4 GiB.
    UInt32,
    /// 64-bit sizes: ParaView's default.
    #[default]
    UInt64,
}

impl HeaderType {
    pub(crate) fn size(self) -> usize {
        match self {
            HeaderType::UInt32 => 4,
            HeaderType::UInt64 => 8,
        }
    }

    pub(crate) fn name(self) -> &'static str {
        match self {
            HeaderType::UInt32 => "UInt32",
            HeaderType::UInt64 => "UInt64",
        }
    }
}

/// File-wide settings that decide how binary data is laid out.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Layout {
    pub byte_order: ByteOrder,
    pub header: HeaderType,
    pub compressor: Compressor,
}

/// Where one array's data lives.
pub(crate) enum Source<'a> {
    /// Element text holding numbers.
    Ascii(&'a str),
    /// Base64 text: an element's, or the appended section from the array's offset to its end.
    Base64(&'a [u8]),
    /// Raw bytes from the array's offset to the end of the file.
    Raw(&'a [u8]),
}

/// Decodes `count` values of type `ty` from `source`, converting to f64. `format` and `what`
/// (e.g. ``DataArray `phi` ``) name the problem in errors. `budget` is how many values the file
/// may still decode ([`MAX_VTK_VALUES`](super::MAX_VTK_VALUES) for a whole file): it is spent
/// after the array is checked against what its stored bytes can hold and before its values are
/// allocated, so a mismatch is reported as such and no file can ask for more memory than the cap.
pub(crate) fn decode_within(
    source: Source<'_>,
    ty: ScalarType,
    count: usize,
    layout: Layout,
    budget: &Cell<usize>,
    format: &'static str,
    what: &str,
) -> Result<Vec<f64>> {
    let spend = || spend(budget, count, what);
    match source {
        Source::Ascii(text) => decode_ascii(text, ty, count, format, what, spend),
        Source::Base64(text) => {
            let complete = |decoded: &[u8]| {
                binary_length(decoded, layout).is_some_and(|needed| decoded.len() >= needed)
            };
            let bytes = decode_base64(text, complete)
                .map_err(|m| Error::format(format, format!("{what}: {m}")))?;
            decode_binary(&bytes, ty, count, layout, format, what, spend)
        }
        Source::Raw(bytes) => decode_binary(bytes, ty, count, layout, format, what, spend),
    }
}

/// [`decode_within`] with the budget of a whole file.
#[cfg(test)]
pub(crate) fn decode(
    source: Source<'_>,
    ty: ScalarType,
    count: usize,
    layout: Layout,
    format: &'static str,
    what: &str,
) -> Result<Vec<f64>> {
    let budget = Cell::new(super::MAX_VTK_VALUES);
    decode_within(source, ty, count, layout, &budget, format, what)
}

/// Takes `count` values from `budget`, or fails saying the file holds more than curvkit reads.
fn spend(budget: &Cell<usize>, count: usize, what: &str) -> Result<()> {
    let left = budget.get();
    if count > left {
        let max = super::MAX_VTK_VALUES;
        return Err(Error::Unsupported(format!(
            "{what} declares {count} values ({:.1} GiB as f64), more than the {left} left of the \
             {max} values (2 GiB as f64) curvkit reads from one VTK file",
            count as f64 * 8.0 / f64::from(1u32 << 30)
        )));
    }
    budget.set(left - count);
    Ok(())
}

fn decode_ascii(
    text: &str,
    ty: ScalarType,
    count: usize,
    format: &'static str,
    what: &str,
    spend: impl Fn() -> Result<()>,
) -> Result<Vec<f64>> {
    let mut values = Vec::with_capacity(count.min(text.len() / 2 + 1));
    for (index, token) in text.split_ascii_whitespace().enumerate() {
        let value = if ty.is_float() {
            token.parse::<f64>().ok()
        } else if let Ok(v) = token.parse::<i64>() {
            Some(v as f64)
        } else {
            token.parse::<u64>().ok().map(|v| v as f64)
        };
        match value {
            Some(v) => values.push(v),
            None => {
                return Err(Error::format(
                    format,
                    format!(
                        "{what}: value {index} {} is not a {} number",
                        quote(token),
                        ty.name()
                    ),
                ));
            }
        }
    }
    if values.len() != count {
        return Err(count_mismatch(format, what, values.len(), count));
    }
    spend()?;
    Ok(values)
}

fn count_mismatch(format: &'static str, what: &str, found: usize, expected: usize) -> Error {
    Error::format(
        format,
        format!("{what} holds {found} values but its dimensions need {expected}"),
    )
}

/// Base64 that may be several padded streams back to back, as VTK writes compressed arrays
/// (the header and the blocks are encoded separately), decoded stream by stream until
/// `complete` says the bytes decoded so far hold the array: in an appended section the text runs
/// on through every later array, and decoding those too made reading a file of n arrays cost n²/2
/// arrays. Whitespace is skipped (copied out only where there is some); each stream is decoded in
/// parallel, in chunks of whole quads.
pub(crate) fn decode_base64(
    text: &[u8],
    complete: impl Fn(&[u8]) -> bool,
) -> std::result::Result<Vec<u8>, String> {
    const CHUNK_QUADS: usize = 1 << 14;
    // The appended section ends in a line break and the closing tag's indentation.
    let text = text.trim_ascii();
    let spaced = text
        .par_chunks(1 << 16)
        .any(|c| c.iter().any(u8::is_ascii_whitespace));
    let clean: std::borrow::Cow<'_, [u8]> = if spaced {
        text.iter()
            .copied()
            .filter(|b| !b.is_ascii_whitespace())
            .collect::<Vec<u8>>()
            .into()
    } else {
        text.into()
    };
    let invalid = |e: &dyn std::fmt::Display| format!("invalid base64 data ({e})");
    let mut out = Vec::with_capacity(clean.len() / 4 * 3);
    let mut start = 0;
    while start < clean.len() {
        // A stream ends after the first quad that carries padding.
        let end = memchr::memchr(b'=', &clean[start..])
            .map_or(clean.len(), |i| (start + (i / 4 + 1) * 4).min(clean.len()));
        let stream = &clean[start..end];
        // Every quad but the last is unpadded and decodes to exactly three bytes.
        let body_quads = stream.len().saturating_sub(1) / 4;
        let (body, tail) = stream.split_at(body_quads * 4);
        let base = out.len();
        out.resize(base + body_quads * 3, 0);
        out[base..]
            .par_chunks_mut(CHUNK_QUADS * 3)
            .zip(body.par_chunks(CHUNK_QUADS * 4))
            .try_for_each(|(decoded, quads)| STANDARD.decode_slice(quads, decoded).map(|_| ()))
            .map_err(|e| invalid(&e))?;
        STANDARD
            .decode_vec(tail, &mut out)
            .map_err(|e| invalid(&e))?;
        start = end;
        if complete(&out) {
            break;
        }
    }
    Ok(out)
}

/// The bytes an array's binary data takes (its header included), once `bytes` holds enough of
/// the header to say: the byte count's word uncompressed, the block sizes compressed.
fn binary_length(bytes: &[u8], layout: Layout) -> Option<usize> {
    let h = layout.header.size();
    let word = |i: usize| {
        read_word(bytes, i.checked_mul(h)?, layout)
            .map(|v| usize::try_from(v).unwrap_or(usize::MAX))
    };
    if layout.compressor == Compressor::None {
        return Some(h.saturating_add(word(0)?));
    }
    let blocks = word(0)?;
    let header = blocks.checked_add(3)?.checked_mul(h)?;
    if bytes.len() < header {
        return None;
    }
    (0..blocks).try_fold(header, |total, i| Some(total.saturating_add(word(3 + i)?)))
}

fn read_word(bytes: &[u8], at: usize, layout: Layout) -> Option<u64> {
    let size = layout.header.size();
    let word = bytes.get(at..at.checked_add(size)?)?;
    Some(match (layout.header, layout.byte_order) {
        (HeaderType::UInt32, ByteOrder::Little) => u32::from_le_bytes(word.try_into().ok()?) as u64,
        (HeaderType::UInt32, ByteOrder::Big) => u32::from_be_bytes(word.try_into().ok()?) as u64,
        (HeaderType::UInt64, ByteOrder::Little) => u64::from_le_bytes(word.try_into().ok()?),
        (HeaderType::UInt64, ByteOrder::Big) => u64::from_be_bytes(word.try_into().ok()?),
    })
}

/// Where one binary array's values lie in its bytes, checked against its header.
pub(crate) enum Stored {
    /// Uncompressed: the byte range of the values.
    Plain(Range<usize>),
    /// Compressed: each block's byte range; every block inflates to `block_size` bytes but the
    /// last, which inflates to `last_len`.
    Blocks {
        block_size: usize,
        last_len: usize,
        blocks: Vec<Range<usize>>,
    },
}

/// Locates the `count` values of type `ty` in an array's binary `bytes` (header first), checking
/// the header against the count and against what the bytes can hold before anything is
/// allocated.
fn locate_binary(
    bytes: &[u8],
    ty: ScalarType,
    count: usize,
    layout: Layout,
    format: &'static str,
    what: &str,
) -> Result<Stored> {
    let truncated = |detail: &str| Error::format(format, format!("truncated: {what} {detail}"));
    let expected = count
        .checked_mul(ty.size())
        .ok_or_else(|| Error::format(format, format!("{what}: dimensions too large")))?;
    let h = layout.header.size();
    let to_usize = |v: u64| usize::try_from(v).unwrap_or(usize::MAX);
    if layout.compressor == Compressor::None {
        let nbytes =
            to_usize(read_word(bytes, 0, layout).ok_or_else(|| truncated("has no size header"))?);
        if nbytes != expected {
            return Err(count_mismatch(format, what, nbytes / ty.size(), count));
        }
        if bytes.len().saturating_sub(h) < nbytes {
            return Err(truncated(&format!(
                "needs {nbytes} bytes, the file holds {}",
                bytes.len().saturating_sub(h)
            )));
        }
        return Ok(Stored::Plain(h..h + nbytes));
    }
    let word = |i: usize| read_word(bytes, i * h, layout).map(to_usize);
    let header_missing = || truncated("has an incomplete compression header");
    let blocks = word(0).ok_or_else(header_missing)?;
    let block_size = word(1).ok_or_else(header_missing)?;
    let last_size = word(2).ok_or_else(header_missing)?;
    let last_len = if last_size == 0 {
        block_size
    } else {
        last_size
    };
    let total = match blocks {
        0 => 0,
        n => (n - 1)
            .checked_mul(block_size)
            .and_then(|t| t.checked_add(last_len))
            .unwrap_or(usize::MAX),
    };
    if total != expected {
        return Err(count_mismatch(format, what, total / ty.size(), count));
    }
    if blocks > 0 && (block_size == 0 || last_size > block_size) {
        return Err(Error::format(
            format,
            format!("{what}: inconsistent compression header"),
        ));
    }
    // Locate every block before allocating, so a forged header cannot make us reserve memory the
    // file could never fill: zlib inflates at most ~1032:1.
    let mut sizes = Vec::with_capacity(blocks.min(bytes.len() / h));
    for i in 0..blocks {
        sizes.push(word(3 + i).ok_or_else(header_missing)?);
    }
    // every size word was there, so the header's length fits in `bytes`
    let mut at = (3 + blocks) * h;
    let mut ranges = Vec::with_capacity(sizes.len());
    for (i, &size) in sizes.iter().enumerate() {
        if bytes.len().saturating_sub(at) < size {
            return Err(truncated(&format!("ends inside compressed block {i}")));
        }
        ranges.push(at..at + size);
        at += size;
    }
    let compressed_total = at - (3 + blocks) * h;
    if expected / 1032 > compressed_total + blocks {
        return Err(Error::format(
            format,
            format!("{what}: {compressed_total} compressed bytes cannot inflate to {expected}"),
        ));
    }
    Ok(Stored::Blocks {
        block_size,
        last_len,
        blocks: ranges,
    })
}

fn decode_binary(
    bytes: &[u8],
    ty: ScalarType,
    count: usize,
    layout: Layout,
    format: &'static str,
    what: &str,
    spend: impl Fn() -> Result<()>,
) -> Result<Vec<f64>> {
    let stored = locate_binary(bytes, ty, count, layout, format, what)?;
    spend()?;
    let expected = count * ty.size();
    if let Stored::Blocks {
        block_size, blocks, ..
    } = &stored
    {
        if expected > 0 && block_size % ty.size() != 0 {
            // Blocks that split values: inflate all bytes first, then convert (twice the memory).
            let mut out = vec![0u8; expected];
            out.par_chunks_mut(*block_size)
                .zip(blocks.par_iter())
                .enumerate()
                .try_for_each(|(i, (target, block))| {
                    inflate_block(
                        &bytes[block.clone()],
                        target,
                        layout.compressor,
                        i,
                        format,
                        what,
                    )
                })?;
            return Ok(convert(&out, ty, layout.byte_order));
        }
    }
    // Compressed blocks inflate independently, in parallel, each through a buffer of one block
    // straight into its values: peak memory is the f64 output plus a block per thread, never
    // the inflated bytes of the whole array beside it.
    let mut values = vec![0.0f64; count];
    stored.read_into(bytes, ty, layout, (format, what), 0, &mut values)?;
    Ok(values)
}

impl Stored {
    /// Fills `out` with the values `first..first + out.len()` of the array stored in `bytes`,
    /// converted from `ty`; compressed blocks must hold whole values. The blocks a range
    /// overlaps inflate in parallel, each through a buffer of one block straight into its part
    /// of `out` (a block on the boundary of two ranges is inflated for each). `(format, what)`
    /// name the file's format and the array in errors.
    fn read_into(
        &self,
        bytes: &[u8],
        ty: ScalarType,
        layout: Layout,
        (format, what): (&'static str, &str),
        first: usize,
        out: &mut [f64],
    ) -> Result<()> {
        let size = ty.size();
        let order = layout.byte_order;
        let (block_size, last_len, blocks) = match self {
            Stored::Plain(range) => {
                const CHUNK: usize = 1 << 14;
                let bytes = &bytes[range.start + first * size..][..out.len() * size];
                out.par_chunks_mut(CHUNK)
                    .zip(bytes.par_chunks(CHUNK * size))
                    .for_each(|(out, bytes)| convert_into(bytes, ty, order, out));
                return Ok(());
            }
            Stored::Blocks {
                block_size,
                last_len,
                blocks,
            } => (*block_size, *last_len, blocks),
        };
        let per_block = block_size / size;
        let mut pieces = Vec::new();
        let (mut rest, mut at) = (out, first);
        while !rest.is_empty() {
            let (block, skip) = (at / per_block, at % per_block);
            let (piece, tail) = rest.split_at_mut((per_block - skip).min(rest.len()));
            pieces.push((block, skip, piece));
            (rest, at) = (tail, at + per_block - skip);
        }
        pieces
            .into_par_iter()
            .try_for_each_init(Vec::new, |buffer, (block, skip, target)| {
                let len = if block + 1 == blocks.len() {
                    last_len
                } else {
                    block_size
                };
                buffer.resize(len, 0);
                let compressed = &bytes[blocks[block].clone()];
                inflate_block(compressed, buffer, layout.compressor, block, format, what)?;
                let wanted = &buffer[skip * size..(skip + target.len()) * size];
                convert_into(wanted, ty, order, target);
                Ok(())
            })
    }
}

/// One array's values, decoded range by range when asked for: a volume read slab by slab
/// never holds all of its values as f64. Compressed blocks overlapping a range are inflated in
/// parallel (a block on the boundary of two ranges is inflated for each); ascii text, and
/// compressed blocks that split values or are larger than [`WHOLE_DECODE_BLOCK`], are decoded
/// in full up front.
pub(crate) struct LazyValues<'a> {
    held: Held<'a>,
    ty: ScalarType,
    layout: Layout,
    count: usize,
    format: &'static str,
    what: String,
}

/// What a [`LazyValues`] reads from.
enum Held<'a> {
    /// Decoded up front.
    Decoded(Vec<f64>),
    /// The array's binary bytes (borrowed from the file, or decoded from base64) and where its
    /// values are in them.
    Stored {
        bytes: std::borrow::Cow<'a, [u8]>,
        stored: Stored,
    },
}

/// Compressed blocks larger than this are decoded whole by [`lazy_values`]: a range inflates
/// every block it overlaps from its start, so a file written as one huge block (some writers do)
/// would be inflated once per slab. VTK writes 32 KiB blocks.
const WHOLE_DECODE_BLOCK: usize = 1 << 22;

/// The values of an array in `source` (see [`decode_within`]), to be decoded range by range;
/// the array's values count against [`MAX_VTK_VALUES`](super::MAX_VTK_VALUES) as a whole decode
/// would.
pub(crate) fn lazy_values<'a>(
    source: Source<'a>,
    ty: ScalarType,
    count: usize,
    layout: Layout,
    format: &'static str,
    what: &str,
) -> Result<LazyValues<'a>> {
    let budget = Cell::new(super::MAX_VTK_VALUES);
    let lazy = |held| LazyValues {
        held,
        ty,
        layout,
        count,
        format,
        what: what.to_string(),
    };
    let bytes: std::borrow::Cow<'a, [u8]> = match source {
        Source::Ascii(_) => {
            let values = decode_within(source, ty, count, layout, &budget, format, what)?;
            return Ok(lazy(Held::Decoded(values)));
        }
        Source::Base64(text) => {
            let complete = |decoded: &[u8]| {
                binary_length(decoded, layout).is_some_and(|needed| decoded.len() >= needed)
            };
            let bytes = decode_base64(text, complete)
                .map_err(|m| Error::format(format, format!("{what}: {m}")))?;
            bytes.into()
        }
        Source::Raw(bytes) => bytes.into(),
    };
    let stored = locate_binary(&bytes, ty, count, layout, format, what)?;
    // the cap on what one file may declare holds as for a whole decode: a small file must not
    // make the reader hold slabs and tiles for a volume it could never fill
    spend(&budget, count, what)?;
    if let Stored::Blocks { block_size, .. } = stored {
        if block_size % ty.size() != 0 || block_size > WHOLE_DECODE_BLOCK {
            let values = decode_binary(&bytes, ty, count, layout, format, what, || Ok(()))?;
            return Ok(lazy(Held::Decoded(values)));
        }
    }
    Ok(lazy(Held::Stored { bytes, stored }))
}

impl LazyValues<'_> {
    /// Fills `out` with the values `first..first + out.len()`.
    ///
    /// Errors: a range beyond the array, a corrupt compressed block.
    pub fn read(&self, first: usize, out: &mut [f64]) -> Result<()> {
        if first
            .checked_add(out.len())
            .is_none_or(|end| end > self.count)
        {
            return Err(Error::InvalidInput(format!(
                "{}: values {first}.. are beyond its {} values",
                self.what, self.count
            )));
        }
        match &self.held {
            Held::Decoded(values) => {
                out.copy_from_slice(&values[first..first + out.len()]);
                Ok(())
            }
            Held::Stored { bytes, stored } => {
                let named = (self.format, self.what.as_str());
                stored.read_into(bytes, self.ty, self.layout, named, first, out)
            }
        }
    }
}

/// Inflates block `index`, compressed by `compressor`, into exactly `target.len()` bytes.
fn inflate_block(
    block: &[u8],
    target: &mut [u8],
    compressor: Compressor,
    index: usize,
    format: &'static str,
    what: &str,
) -> Result<()> {
    let name = match compressor {
        Compressor::Lz4 => "LZ4",
        Compressor::Zlib | Compressor::None => "zlib",
    };
    let bad = |e: &dyn std::fmt::Display| {
        Error::format(
            format,
            format!("{what}: {name} block {index} is corrupt ({e})"),
        )
    };
    if compressor == Compressor::Lz4 {
        let written = lz4_flex::block::decompress_into(block, target).map_err(|e| bad(&e))?;
        if written != target.len() {
            return Err(bad(&"it inflates to less than its header says"));
        }
        return Ok(());
    }
    let mut decoder = flate2::read::ZlibDecoder::new(block);
    decoder.read_exact(target).map_err(|e| bad(&e))?;
    let mut probe = [0u8; 1];
    if decoder.read(&mut probe).map_err(|e| bad(&e))? != 0 {
        return Err(bad(&"it inflates to more than its header says"));
    }
    Ok(())
}

/// [`convert`] into an existing slice of `data.len() / ty.size()` values, one loop per type (a
/// boxed iterator over the types cost a call per value, a tenth of a second on a 416³ volume).
fn convert_into(data: &[u8], ty: ScalarType, order: ByteOrder, target: &mut [f64]) {
    macro_rules! each {
        ($t:ty, $n:expr) => {
            for (slot, c) in target.iter_mut().zip(data.chunks_exact($n)) {
                let mut b = [0u8; $n];
                b.copy_from_slice(c);
                *slot = (match order {
                    ByteOrder::Little => <$t>::from_le_bytes(b),
                    ByteOrder::Big => <$t>::from_be_bytes(b),
                }) as f64;
            }
        };
    }
    match ty {
        ScalarType::Int8 => each!(i8, 1),
        ScalarType::UInt8 => each!(u8, 1),
        ScalarType::Int16 => each!(i16, 2),
        ScalarType::UInt16 => each!(u16, 2),
        ScalarType::Int32 => each!(i32, 4),
        ScalarType::UInt32 => each!(u32, 4),
        ScalarType::Int64 => each!(i64, 8),
        ScalarType::UInt64 => each!(u64, 8),
        ScalarType::Float32 => each!(f32, 4),
        ScalarType::Float64 => each!(f64, 8),
    }
}

/// The values of `data`, stored as `ty` in byte order `order`, as f64.
pub(crate) fn convert(data: &[u8], ty: ScalarType, order: ByteOrder) -> Vec<f64> {
    let mut values = vec![0.0; data.len() / ty.size()];
    convert_into(data, ty, order, &mut values);
    values
}

/// Values to write, in the type they are written as, borrowed from the field where they live:
/// the writer converts them block by block inside the parallel compression, so no serial pass
/// copies, flattens or narrows a whole column before it is compressed.
pub(crate) enum Values<'a> {
    /// Float64 values.
    F64(&'a [f64]),
    /// Values stored as Float32 (checked to fit by [`Writer::floats`](super::file::Writer::floats)).
    F32(&'a [f64]),
    /// Vectors, three Float64 components each.
    Vectors(&'a [Vec3]),
    /// Vectors stored as three Float32 components each.
    Vectors32(&'a [Vec3]),
    /// UInt32 values.
    U32(Vec<u32>),
    /// Quality bits as UInt32.
    Quality(&'a [Quality]),
    /// Label values as UInt32.
    Labels(&'a [u32]),
    /// Triangle corners, three per triangle, as Int32 when `wide` is false, else Int64.
    Triangles {
        triangles: &'a [[u32; 3]],
        wide: bool,
    },
    /// `first + step · i` for `i` in `0..count`: the connectivity and offsets of cells with a
    /// fixed number of corners, never materialised; Int32 when `wide` is false, else Int64.
    Steps {
        first: u64,
        step: u64,
        count: usize,
        wide: bool,
    },
    /// Int64 values.
    I64(Vec<i64>),
    /// UInt8 values.
    U8(Vec<u8>),
}

/// One value on its way to a file: its stored type decides the variant.
#[derive(Clone, Copy)]
enum Number {
    Double(f64),
    Single(f32),
    Int(i64),
    Int32(i32),
    Unsigned(u32),
    Byte(u8),
}

/// Whether integers up to `max` need Int64: VTK reads either width for connectivity and offsets,
/// and Int32 halves those arrays (the largest of a mesh's `.vtp`) wherever the counts fit.
fn needs_wide(max: u64) -> bool {
    max > i32::MAX as u64
}

impl<'a> Values<'a> {
    /// The corners of `triangles` over `points` points (every index below it), as Int32
    /// where every index fits.
    pub fn triangles(triangles: &'a [[u32; 3]], points: usize) -> Values<'a> {
        let wide = needs_wide(points.saturating_sub(1) as u64);
        Values::Triangles { triangles, wide }
    }

    /// `first, first + step, …` (`count` values), as Int32 where the last one fits.
    pub fn steps(first: u64, step: u64, count: usize) -> Values<'a> {
        let last = first.saturating_add(step.saturating_mul(count as u64));
        Values::Steps {
            first,
            step,
            count,
            wide: needs_wide(last),
        }
    }

    pub fn scalar_type(&self) -> ScalarType {
        match self {
            Values::F64(_) | Values::Vectors(_) => ScalarType::Float64,
            Values::F32(_) | Values::Vectors32(_) => ScalarType::Float32,
            Values::U32(_) | Values::Quality(_) | Values::Labels(_) => ScalarType::UInt32,
            Values::Triangles { wide, .. } | Values::Steps { wide, .. } => {
                if *wide {
                    ScalarType::Int64
                } else {
                    ScalarType::Int32
                }
            }
            Values::I64(_) => ScalarType::Int64,
            Values::U8(_) => ScalarType::UInt8,
        }
    }

    /// Number of stored values (components count one each).
    fn len(&self) -> usize {
        match self {
            Values::F64(v) | Values::F32(v) => v.len(),
            Values::Vectors(v) | Values::Vectors32(v) => 3 * v.len(),
            Values::U32(v) => v.len(),
            Values::Quality(v) => v.len(),
            Values::Labels(v) => v.len(),
            Values::Triangles { triangles, .. } => 3 * triangles.len(),
            Values::Steps { count, .. } => *count,
            Values::I64(v) => v.len(),
            Values::U8(v) => v.len(),
        }
    }

    /// Calls `f` with stored values `range` in order. Each arm is one loop of one kind of
    /// number, so once `f` is inlined the per-value match folds away.
    #[inline(always)]
    fn for_each(&self, range: Range<usize>, mut f: impl FnMut(Number)) {
        fn components(v: &[Vec3], range: Range<usize>) -> impl Iterator<Item = f64> + '_ {
            let (skip, take) = (range.start % 3, range.len());
            v[range.start / 3..range.end.div_ceil(3)]
                .iter()
                .flat_map(|p| [p.x, p.y, p.z])
                .skip(skip)
                .take(take)
        }
        // `Values::triangles` and `Values::steps` chose Int32 only where every value fits.
        let int = |wide: bool, i: u64| {
            if wide {
                Number::Int(i as i64)
            } else {
                Number::Int32(i as i32)
            }
        };
        match self {
            Values::F64(v) => v[range].iter().for_each(|&x| f(Number::Double(x))),
            Values::F32(v) => v[range].iter().for_each(|&x| f(Number::Single(x as f32))),
            Values::Vectors(v) => components(v, range).for_each(|x| f(Number::Double(x))),
            Values::Vectors32(v) => {
                components(v, range).for_each(|x| f(Number::Single(x as f32)));
            }
            Values::U32(v) => v[range].iter().for_each(|&x| f(Number::Unsigned(x))),
            Values::Quality(v) => v[range].iter().for_each(|q| f(Number::Unsigned(q.bits()))),
            Values::Labels(v) => v[range].iter().for_each(|&x| f(Number::Unsigned(x))),
            Values::Triangles { triangles, wide } => triangles.as_flattened()[range]
                .iter()
                .for_each(|&i| f(int(*wide, u64::from(i)))),
            Values::Steps {
                first, step, wide, ..
            } => range.for_each(|i| f(int(*wide, first + step * i as u64))),
            Values::I64(v) => v[range].iter().for_each(|&x| f(Number::Int(x))),
            Values::U8(v) => v[range].iter().for_each(|&x| f(Number::Byte(x))),
        }
    }

    /// Appends the little-endian bytes of stored values `range` to `out`.
    fn write_le(&self, range: Range<usize>, out: &mut Vec<u8>) {
        out.reserve(range.len() * self.scalar_type().size());
        self.for_each(range, |n| match n {
            Number::Double(x) => out.extend_from_slice(&x.to_le_bytes()),
            Number::Single(x) => out.extend_from_slice(&x.to_le_bytes()),
            Number::Int(x) => out.extend_from_slice(&x.to_le_bytes()),
            Number::Int32(x) => out.extend_from_slice(&x.to_le_bytes()),
            Number::Unsigned(x) => out.extend_from_slice(&x.to_le_bytes()),
            Number::Byte(x) => out.push(x),
        });
    }

    /// The `RangeMin`/`RangeMax` VTK puts on arrays so ParaView can colour without a pass;
    /// folded over blocks in parallel.
    pub fn range(&self) -> Option<(f64, f64)> {
        let (lo, hi) = self
            .blocks(RANGE_CHUNK)
            .into_par_iter()
            .map(|range| {
                let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
                self.for_each(range, |n| {
                    let v = n.as_f64();
                    if v.is_finite() {
                        (lo, hi) = (lo.min(v), hi.max(v));
                    }
                });
                (lo, hi)
            })
            .reduce(
                || (f64::INFINITY, f64::NEG_INFINITY),
                |a, b| (a.0.min(b.0), a.1.max(b.1)),
            );
        (lo <= hi).then_some((lo, hi))
    }

    /// The stored values cut into consecutive runs of `per` values (the last one shorter).
    fn blocks(&self, per: usize) -> Vec<Range<usize>> {
        let n = self.len();
        (0..n.div_ceil(per))
            .map(|b| b * per..((b + 1) * per).min(n))
            .collect()
    }

    /// Numbers as text, six to a line; runs of lines are formatted in parallel.
    fn ascii(&self) -> String {
        use std::fmt::Write as _;
        self.blocks(6 * RANGE_CHUNK)
            .into_par_iter()
            .map(|range| {
                let mut out = String::with_capacity(range.len() * 8);
                let start = range.start;
                let mut i = start;
                self.for_each(range, |n| {
                    let sep = if i == 0 {
                        ""
                    } else if i % 6 == 0 {
                        "\n"
                    } else {
                        " "
                    };
                    i += 1;
                    // Writing to a String cannot fail.
                    let _ = match n {
                        Number::Double(x) => write!(out, "{sep}{x}"),
                        Number::Single(x) => write!(out, "{sep}{x}"),
                        Number::Int(x) => write!(out, "{sep}{x}"),
                        Number::Int32(x) => write!(out, "{sep}{x}"),
                        Number::Unsigned(x) => write!(out, "{sep}{x}"),
                        Number::Byte(x) => write!(out, "{sep}{x}"),
                    };
                });
                out
            })
            .collect::<Vec<String>>()
            .concat()
    }
}

/// Values per parallel work item of the range and ascii passes.
const RANGE_CHUNK: usize = 1 << 14;

impl Number {
    fn as_f64(self) -> f64 {
        match self {
            Number::Double(x) => x,
            Number::Single(x) => f64::from(x),
            Number::Int(x) => x as f64,
            Number::Int32(x) => f64::from(x),
            Number::Unsigned(x) => f64::from(x),
            Number::Byte(x) => f64::from(x),
        }
    }
}

/// The compressors of VTK's XML formats that curvkit reads and writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Compressor {
    /// No compression.
    None,
    /// `vtkZLibDataCompressor`, written at level 1.
    #[default]
    Zlib,
    /// `vtkLZ4DataCompressor`: LZ4 blocks, which VTK and ParaView read; LZ4 is built for
    /// speed over ratio, so files are somewhat larger than zlib's.
    Lz4,
}

impl Compressor {
    /// The `compressor` attribute of `<VTKFile>`, `None` for uncompressed data.
    pub(crate) fn attribute(self) -> Option<&'static str> {
        match self {
            Compressor::None => None,
            Compressor::Zlib => Some("vtkZLibDataCompressor"),
            Compressor::Lz4 => Some("vtkLZ4DataCompressor"),
        }
    }
}

/// The binary form of an array: header plus its data in blocks (compressed ones when the
/// layout compresses), kept as separate byte strings so that the writer streams them to the
/// file without joining them, and inline base64 encodes the header as its own stream like VTK.
pub(crate) struct Encoded {
    pub header: Vec<u8>,
    pub blocks: Vec<Vec<u8>>,
}

impl Encoded {
    /// Bytes of the header and the blocks together.
    pub fn len(&self) -> usize {
        self.header.len() + self.blocks.iter().map(Vec::len).sum::<usize>()
    }
}

fn push_word(out: &mut Vec<u8>, header: HeaderType, value: usize) -> Result<()> {
    match header {
        HeaderType::UInt32 => {
            let v = u32::try_from(value).map_err(|_| {
                Error::Unsupported("array larger than 4 GiB needs the UInt64 header type".into())
            })?;
            out.extend_from_slice(&v.to_le_bytes());
        }
        HeaderType::UInt64 => out.extend_from_slice(&(value as u64).to_le_bytes()),
    }
    Ok(())
}

/// Header and data of `values` in VTK's binary layout, compressed in 32 KiB blocks by
/// `compressor`. Each block converts its values to bytes in a per-thread buffer and compresses
/// them there, all blocks in parallel (the output does not depend on the thread count).
///
/// zlib level 1: on curvature output it is several times faster than the default level 6 for
/// files a few percent larger, and writing is the slowest stage of `curvkit curvature`.
pub(crate) fn encode_binary(
    values: &Values<'_>,
    header: HeaderType,
    compressor: Compressor,
) -> Result<Encoded> {
    let size = values.scalar_type().size();
    let bytes = values.len() * size;
    let blocks = values.blocks(BLOCK_SIZE / size);
    let mut head = Vec::new();
    if compressor == Compressor::None {
        push_word(&mut head, header, bytes)?;
        let blocks = blocks
            .into_par_iter()
            .map(|range| {
                let mut out = Vec::new();
                values.write_le(range, &mut out);
                out
            })
            .collect();
        return Ok(Encoded {
            header: head,
            blocks,
        });
    }
    let blocks: Vec<Vec<u8>> = blocks
        .into_par_iter()
        .map_init(
            || (Vec::new(), None),
            |(raw, zlib), range| {
                raw.clear();
                values.write_le(range, raw);
                compress_block(raw, compressor, zlib)
            },
        )
        .collect::<Result<_>>()?;
    push_word(&mut head, header, blocks.len())?;
    push_word(&mut head, header, BLOCK_SIZE)?;
    push_word(&mut head, header, bytes % BLOCK_SIZE)?;
    for block in &blocks {
        push_word(&mut head, header, block.len())?;
    }
    Ok(Encoded {
        header: head,
        blocks,
    })
}

/// One block compressed by `compressor` (not [`Compressor::None`]). A zlib block is one
/// complete zlib stream, made by the thread's own compressor (`zlib`, created on first use),
/// reset between blocks: a new compressor per block zeroed its state (hundreds of kilobytes)
/// each time, a tenth of the compression's instructions.
fn compress_block(
    raw: &[u8],
    compressor: Compressor,
    zlib: &mut Option<flate2::Compress>,
) -> Result<Vec<u8>> {
    if compressor == Compressor::Lz4 {
        return Ok(lz4_flex::block::compress(raw));
    }
    let zlib = zlib.get_or_insert_with(|| flate2::Compress::new(Compression::fast(), true));
    zlib.reset();
    let failed =
        |e: &dyn std::fmt::Display| Error::Unsupported(format!("zlib compression failed: {e}"));
    // Deflate's worst case is the input plus 5 bytes per 16 KiB stored block, plus the zlib
    // header and checksum; the loop only grows the buffer should a backend need more.
    let mut out = Vec::with_capacity(raw.len() + raw.len() / 1024 + 64);
    loop {
        let (consumed, produced) = (zlib.total_in() as usize, zlib.total_out());
        let status = zlib
            .compress_vec(&raw[consumed..], &mut out, flate2::FlushCompress::Finish)
            .map_err(|e| failed(&e))?;
        match status {
            flate2::Status::StreamEnd => return Ok(out),
            flate2::Status::Ok | flate2::Status::BufError => {
                if out.len() == out.capacity() {
                    out.reserve(out.capacity() / 2 + 64);
                } else if zlib.total_in() as usize == consumed && zlib.total_out() == produced {
                    return Err(failed(&"the compressor made no progress"));
                }
            }
        }
    }
}

/// The element text of an inline array: numbers for ascii, base64 otherwise.
pub(crate) fn inline_text(
    values: &Values<'_>,
    binary: Option<(HeaderType, Compressor)>,
) -> Result<String> {
    match binary {
        None => Ok(values.ascii()),
        Some((header, compressor)) => {
            let encoded = encode_binary(values, header, compressor)?;
            let data = encoded.blocks.concat();
            Ok(if compressor == Compressor::None {
                let mut all = encoded.header;
                all.extend_from_slice(&data);
                STANDARD.encode(all)
            } else {
                let mut text = STANDARD.encode(&encoded.header);
                text.push_str(&STANDARD.encode(&data));
                text
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn layout(header: HeaderType, compressor: Compressor) -> Layout {
        Layout {
            byte_order: ByteOrder::Little,
            header,
            compressor,
        }
    }

    #[test]
    fn binary_round_trips_every_header_and_compression() {
        let values: Vec<f64> = (0..20_000).map(|i| (i as f64 * 0.37).sin()).collect();
        for header in [HeaderType::UInt32, HeaderType::UInt64] {
            for compress in [Compressor::None, Compressor::Zlib, Compressor::Lz4] {
                let e = encode_binary(&Values::F64(&values), header, compress).unwrap();
                let mut bytes = e.header;
                bytes.extend_from_slice(&e.blocks.concat());
                let back = decode(
                    Source::Raw(&bytes),
                    ScalarType::Float64,
                    values.len(),
                    layout(header, compress),
                    "t",
                    "a",
                )
                .unwrap();
                assert_eq!(back, values);
                let text = inline_text(&Values::F64(&values), Some((header, compress))).unwrap();
                let back = decode(
                    Source::Base64(text.as_bytes()),
                    ScalarType::Float64,
                    values.len(),
                    layout(header, compress),
                    "t",
                    "a",
                )
                .unwrap();
                assert_eq!(back, values);
            }
        }
    }

    /// VTK's appended base64: each array's header and blocks are separate padded streams, and an
    /// array's text runs on through the arrays after it. Long enough for several parallel chunks,
    /// with line breaks in one copy.
    #[test]
    fn appended_base64_streams_decode_up_to_the_array_and_no_further() {
        use base64::Engine;
        let first: Vec<f64> = (0..150_000).map(|i| (i as f64 * 0.011).cos()).collect();
        let second: Vec<f64> = (0..1_000).map(|i| i as f64).collect();
        for compress in [Compressor::None, Compressor::Zlib] {
            let streams = |values: &[f64]| {
                let e = encode_binary(&Values::F64(values), HeaderType::UInt64, compress).unwrap();
                let data = STANDARD.encode(e.blocks.concat());
                let header = STANDARD.encode(&e.header);
                assert!(header.ends_with('=') || compress == Compressor::None);
                header + &data
            };
            let text = streams(&first) + &streams(&second);
            let wrapped: String = text
                .as_bytes()
                .chunks(76)
                .map(|line| format!("{}\n", std::str::from_utf8(line).unwrap()))
                .collect();
            for text in [text, wrapped] {
                let complete = |decoded: &[u8]| {
                    binary_length(decoded, layout(HeaderType::UInt64, compress))
                        .is_some_and(|n| decoded.len() >= n)
                };
                let decoded = decode_base64(text.as_bytes(), complete).unwrap();
                let needed = binary_length(&decoded, layout(HeaderType::UInt64, compress)).unwrap();
                // An unpadded stream runs into the next one (nothing marks its end), so a few
                // bytes of the next array's header may come along, but never its values.
                assert!(
                    (needed..needed + 64).contains(&decoded.len()),
                    "{compress:?}: {} bytes decoded for {needed}",
                    decoded.len()
                );
                let back = decode(
                    Source::Base64(text.as_bytes()),
                    ScalarType::Float64,
                    first.len(),
                    layout(HeaderType::UInt64, compress),
                    "t",
                    "a",
                )
                .unwrap();
                assert_eq!(back, first);
            }
        }
    }

    #[test]
    fn empty_arrays_round_trip_compressed() {
        let e = encode_binary(&Values::F64(&[]), HeaderType::UInt64, Compressor::Zlib).unwrap();
        let back = decode(
            Source::Raw(&e.header),
            ScalarType::Float64,
            0,
            layout(HeaderType::UInt64, Compressor::Zlib),
            "t",
            "a",
        )
        .unwrap();
        assert!(back.is_empty());
    }

    #[test]
    fn big_endian_and_integer_types_convert() {
        let mut bytes = 8u32.to_be_bytes().to_vec();
        bytes.extend_from_slice(&(-3i32).to_be_bytes());
        bytes.extend_from_slice(&7i32.to_be_bytes());
        let big = Layout {
            byte_order: ByteOrder::Big,
            header: HeaderType::UInt32,
            compressor: Compressor::None,
        };
        assert_eq!(
            decode(Source::Raw(&bytes), ScalarType::Int32, 2, big, "t", "a").unwrap(),
            [-3.0, 7.0]
        );
        assert_eq!(
            decode(
                Source::Ascii(" 1 -2\n 3 "),
                ScalarType::Int16,
                3,
                big,
                "t",
                "a"
            )
            .unwrap(),
            [1.0, -2.0, 3.0]
        );
    }

    #[test]
    fn bad_data_gives_reasons() {
        let l = layout(HeaderType::UInt32, Compressor::None);
        let err = |s: Source<'_>, ty, n, l| {
            decode(s, ty, n, l, "t", "DataArray `a`")
                .unwrap_err()
                .to_string()
        };
        assert!(
            err(Source::Ascii("1 2"), ScalarType::Float64, 3, l)
                .contains("holds 2 values but its dimensions need 3")
        );
        assert!(
            err(Source::Ascii("1 x 3"), ScalarType::Float64, 3, l).contains("`x` is not a Float64")
        );
        assert!(err(Source::Ascii("1.5"), ScalarType::Int32, 1, l).contains("not a Int32"));
        assert!(err(Source::Base64(b"@@@@"), ScalarType::Float64, 1, l).contains("invalid base64"));
        assert!(err(Source::Raw(&[1, 0]), ScalarType::Float64, 1, l).contains("truncated"));
        let mut short = 16u32.to_le_bytes().to_vec();
        short.extend_from_slice(&[0; 8]);
        assert!(err(Source::Raw(&short), ScalarType::Float64, 2, l).contains("truncated"));
        let values = [1.0, 2.0];
        let e = encode_binary(&Values::F64(&values), HeaderType::UInt32, Compressor::Zlib).unwrap();
        let data = e.blocks.concat();
        let mut bytes = e.header.clone();
        bytes.extend_from_slice(&data[..data.len() - 3]);
        let lz = layout(HeaderType::UInt32, Compressor::Zlib);
        assert!(err(Source::Raw(&bytes), ScalarType::Float64, 2, lz).contains("truncated"));
        let mut corrupt = e.header.clone();
        corrupt.extend(data.iter().map(|b| b ^ 0x5a));
        assert!(err(Source::Raw(&corrupt), ScalarType::Float64, 2, lz).contains("corrupt"));
        assert!(err(Source::Raw(&bytes), ScalarType::Float64, 3, lz).contains("need 3"));
        let e = encode_binary(&Values::F64(&values), HeaderType::UInt32, Compressor::Lz4).unwrap();
        let mut corrupt = e.header.clone();
        corrupt.extend(e.blocks.concat().iter().map(|b| b ^ 0x5a));
        let l4 = layout(HeaderType::UInt32, Compressor::Lz4);
        assert!(err(Source::Raw(&corrupt), ScalarType::Float64, 2, l4).contains("LZ4 block 0"));
    }

    /// The lazily converted columns write what the old copies did: vectors flattened across
    /// block boundaries, Float32 narrowed, connectivity as Int32 where it fits.
    #[test]
    fn borrowed_columns_write_their_values() {
        let vectors: Vec<Vec3> = (0..5000)
            .map(|i| Vec3::new(i as f64, 0.5 * i as f64, -(i as f64)))
            .collect();
        let flat: Vec<f64> = vectors.iter().flat_map(|v| [v.x, v.y, v.z]).collect();
        for compress in [Compressor::None, Compressor::Zlib] {
            let e =
                encode_binary(&Values::Vectors(&vectors), HeaderType::UInt64, compress).unwrap();
            let mut bytes = e.header;
            bytes.extend_from_slice(&e.blocks.concat());
            let l = layout(HeaderType::UInt64, compress);
            let back = decode(
                Source::Raw(&bytes),
                ScalarType::Float64,
                flat.len(),
                l,
                "t",
                "a",
            );
            assert_eq!(back.unwrap(), flat);
        }
        let steps = Values::steps(3, 3, 4);
        assert_eq!(steps.scalar_type(), ScalarType::Int32);
        assert_eq!(steps.ascii(), "3 6 9 12");
        assert_eq!(
            Values::steps(0, 1 << 31, 2).scalar_type(),
            ScalarType::Int64
        );
        let triangles = [[0, 1, 2], [2, 1, u32::MAX]];
        let wide = Values::triangles(&triangles, u32::MAX as usize + 1);
        assert_eq!(wide.scalar_type(), ScalarType::Int64);
        let narrow = Values::triangles(&triangles[..1], 3);
        assert_eq!(narrow.scalar_type(), ScalarType::Int32);
        assert_eq!(narrow.range(), Some((0.0, 2.0)));
        let text = Values::F32(&flat[..8]).ascii();
        assert_eq!(text, "0 0 -0 1 0.5 -1\n2 1");
    }
}
