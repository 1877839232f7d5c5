//! A decoder for the Blosc 1 frames OpenVDB writes (`bloscToStream` in
//! `openvdb/io/Compression.cc`: C-Blosc 1's `blosc_compress_ctx` with the LZ4 codec, byte
//! shuffle and a type size of 4), after the frame layout C-Blosc 1.21 reads in
//! `blosc/blosc.c` (`blosc_run_decompression_with_context`, `blosc_d`) and unshuffles in
//! `blosc/shuffle-generic.h` (<https://github.com/Blosc/c-blosc>).
//!
//! The Blosc crates on crates.io that read these frames (`blosc`, `blosc-src`) bind or compile
//! C-Blosc, whose decoder is C code outside the fuzzing of curvkit's readers; this one is
//! safe Rust over `lz4_flex`. A frame is a 16-byte header
//! (format version, codec version, flags, type size, then u32 uncompressed size, block size and
//! frame size), then the u32 start of every block; each block is one stream, or one per byte
//! of the type size when split, each a u32 size and an LZ4 block (stored as is when its size
//! equals its decoded size); a shuffled block holds byte *j* of every element before byte
//! *j* + 1. Other codecs (BloscLZ, Snappy, zlib, Zstd), bit shuffle and delta coding are
//! refused by name.

use crate::{Error, Result};

use super::cursor::FORMAT;

/// The frame header's size, which is also C-Blosc's `BLOSC_MAX_OVERHEAD`.
const HEADER: usize = 16;
/// The only frame format version C-Blosc 1 reads (`BLOSC_VERSION_FORMAT`).
const FORMAT_VERSION: u8 = 2;

const SHUFFLE: u8 = 0x01;
const MEMCPYED: u8 = 0x02;
const BIT_SHUFFLE: u8 = 0x04;
const DELTA: u8 = 0x08;
const DONT_SPLIT: u8 = 0x10;
/// The codec number in the flags' top three bits for LZ4 (and LZ4HC, the same stream format).
const LZ4: u8 = 1;

/// Blocks are split into one stream per byte of the type when the type is at most this many
/// bytes (`MAX_SPLITS`) ...
const MAX_SPLITS: usize = 16;
/// ... and a block holds at least this many elements (`MIN_BUFFERSIZE`).
const MIN_SPLIT_ELEMENTS: usize = 128;

fn corrupt(what: impl std::fmt::Display) -> Error {
    Error::format(FORMAT, format!("corrupt Blosc data: {what}"))
}

fn u32_at(frame: &[u8], at: usize) -> Result<usize> {
    frame
        .get(at..at + 4)
        .and_then(|b| <[u8; 4]>::try_from(b).ok())
        .map(|w| u32::from_le_bytes(w) as usize)
        .ok_or_else(|| corrupt(format!("truncated at byte {at} of a frame")))
}

/// Decodes the Blosc frame `frame` into `out`, which it must fill exactly.
pub(super) fn decompress(frame: &[u8], out: &mut [u8]) -> Result<()> {
    if frame.len() < HEADER {
        return Err(corrupt(format!("a {}-byte frame", frame.len())));
    }
    let (version, flags, type_size) = (frame[0], frame[2], usize::from(frame[3]));
    let size = u32_at(frame, 4)?;
    let block_size = u32_at(frame, 8)?;
    let frame_size = u32_at(frame, 12)?;
    if version != FORMAT_VERSION {
        return Err(Error::Unsupported(format!(
            "Blosc frame format version {version}; curvkit reads version {FORMAT_VERSION} \
             (C-Blosc 1)"
        )));
    }
    if size != out.len() || frame_size > frame.len() || frame_size < HEADER {
        return Err(corrupt(format!(
            "a frame of {size} bytes in {frame_size} where {} bytes in {} are expected",
            out.len(),
            frame.len()
        )));
    }
    if size == 0 {
        return Ok(());
    }
    let frame = &frame[..frame_size];
    if flags & MEMCPYED != 0 {
        if frame_size != size + HEADER {
            return Err(corrupt("a stored frame whose size is not its data's"));
        }
        out.copy_from_slice(&frame[HEADER..]);
        return Ok(());
    }
    check_codec(flags)?;
    if block_size == 0 || type_size == 0 {
        return Err(corrupt("zero block or type size"));
    }
    let blocks = size.div_ceil(block_size);
    if blocks > (frame_size - HEADER) / 4 {
        return Err(corrupt(format!(
            "{blocks} blocks do not fit a {frame_size}-byte frame"
        )));
    }
    let mut scratch = vec![0; block_size.min(size)];
    for (b, dest) in out.chunks_mut(block_size).enumerate() {
        let start = u32_at(frame, HEADER + 4 * b)?;
        let leftover = dest.len() < block_size;
        let splits = if flags & DONT_SPLIT == 0
            && type_size <= MAX_SPLITS
            && dest.len() / type_size >= MIN_SPLIT_ELEMENTS
            && !leftover
        {
            type_size
        } else {
            1
        };
        let shuffled = flags & SHUFFLE != 0 && type_size > 1;
        let target = if shuffled {
            &mut scratch[..dest.len()]
        } else {
            &mut *dest
        };
        decode_block(frame, start, splits, target)?;
        if shuffled {
            unshuffle(type_size, &scratch[..dest.len()], dest);
        }
    }
    Ok(())
}

/// Refuses what this decoder does not implement, by name.
fn check_codec(flags: u8) -> Result<()> {
    if flags & (BIT_SHUFFLE | DELTA) != 0 {
        return Err(Error::Unsupported(
            "Blosc bit shuffle or delta coding; OpenVDB writes byte-shuffled LZ4".into(),
        ));
    }
    match flags >> 5 {
        LZ4 => Ok(()),
        code => {
            let name = match code {
                0 => "BloscLZ",
                2 => "Snappy",
                3 => "zlib",
                4 => "Zstd",
                _ => "an unknown codec",
            };
            Err(Error::Unsupported(format!(
                "Blosc data compressed with {name}; curvkit reads Blosc's LZ4, which OpenVDB \
                 writes"
            )))
        }
    }
}

/// Decodes one block, starting at byte `start` of the frame, as `splits` streams that fill
/// `out` in equal parts.
fn decode_block(frame: &[u8], mut start: usize, splits: usize, out: &mut [u8]) -> Result<()> {
    let part = out.len() / splits;
    if part * splits != out.len() {
        return Err(corrupt("a block that does not split evenly"));
    }
    for dest in out.chunks_mut(part) {
        let len = u32_at(frame, start)?;
        start += 4;
        let stream = frame
            .get(start..start.saturating_add(len))
            .ok_or_else(|| corrupt("a stream past the end of its frame"))?;
        start += len;
        if len == part {
            dest.copy_from_slice(stream);
            continue;
        }
        match lz4_flex::block::decompress_into(stream, dest) {
            Ok(n) if n == part => {}
            Ok(n) => return Err(corrupt(format!("an LZ4 stream of {n} bytes, not {part}"))),
            Err(e) => return Err(corrupt(format!("LZ4: {e}"))),
        }
    }
    Ok(())
}

/// Undoes the byte shuffle: element *i*'s byte *j* is byte *j*·n + *i* of the shuffled block
/// of n whole elements; the bytes past the last whole element are stored as they are.
fn unshuffle(type_size: usize, shuffled: &[u8], out: &mut [u8]) {
    let n = out.len() / type_size;
    for (i, element) in out.chunks_exact_mut(type_size).enumerate() {
        for (j, byte) in element.iter_mut().enumerate() {
            *byte = shuffled[j * n + i];
        }
    }
    let whole = n * type_size;
    out[whole..].copy_from_slice(&shuffled[whole..]);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unshuffle_puts_each_elements_bytes_back_together() {
        // two 4-byte elements and one trailing byte
        let shuffled = [1, 5, 2, 6, 3, 7, 4, 8, 9];
        let mut out = [0; 9];
        unshuffle(4, &shuffled, &mut out);
        assert_eq!(out, [1, 2, 3, 4, 5, 6, 7, 8, 9]);
    }

    #[test]
    fn frames_of_other_codecs_and_lying_sizes_are_errors() {
        let mut frame = vec![2, 1, SHUFFLE | LZ4 << 5, 4];
        for v in [64u32, 64, 16 + 4 + 4 + 64] {
            frame.extend_from_slice(&v.to_le_bytes());
        }
        frame.extend_from_slice(&(HEADER as u32 + 4).to_le_bytes());
        frame.extend_from_slice(&64u32.to_le_bytes());
        frame.extend((0..64).map(|i| i as u8));
        let mut out = [0u8; 64];
        decompress(&frame, &mut out).unwrap();
        assert_eq!(out[..8], [0, 16, 32, 48, 1, 17, 33, 49]);
        let mut zstd = frame.clone();
        zstd[2] = SHUFFLE | 4 << 5;
        let message = decompress(&zstd, &mut out).unwrap_err().to_string();
        assert!(message.contains("Zstd"), "{message}");
        assert!(decompress(&frame, &mut [0u8; 63]).is_err());
        assert!(decompress(&frame[..40], &mut out).is_err());
        let mut past = frame.clone();
        past[HEADER..HEADER + 4].copy_from_slice(&u32::MAX.to_le_bytes());
        assert!(decompress(&past, &mut out).is_err());
    }
}
