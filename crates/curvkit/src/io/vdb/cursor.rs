//! Checked little-endian reads over the bytes of a `.vdb` file: every read names what it was
//! reading, and every count the file declares is checked against the bytes left before anything
//! is allocated for it.

use crate::{Error, Result};

pub(super) const FORMAT: &str = "vdb";

/// A position in the file's bytes.
#[derive(Clone)]
pub(super) struct Cursor<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Cursor<'a> {
    pub(super) fn new(bytes: &'a [u8]) -> Self {
        Cursor { bytes, at: 0 }
    }

    /// The byte offset of the next read.
    pub(super) fn at(&self) -> usize {
        self.at
    }

    /// Bytes after the next read's offset.
    pub(super) fn left(&self) -> usize {
        self.bytes.len() - self.at
    }

    /// A cursor at byte offset `offset` (as a file stores it, signed), which must lie in the file.
    pub(super) fn seek(&self, offset: i64, what: &str) -> Result<Cursor<'a>> {
        match usize::try_from(offset) {
            Ok(at) if at <= self.bytes.len() => Ok(Cursor {
                bytes: self.bytes,
                at,
            }),
            _ => Err(self.error(format!(
                "the {what} offset {offset} lies outside the file ({} bytes)",
                self.bytes.len()
            ))),
        }
    }

    /// A format error located at the cursor.
    pub(super) fn error(&self, message: impl Into<String>) -> Error {
        Error::format_at(FORMAT, message, format!("byte {}", self.at))
    }

    pub(super) fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8]> {
        if n > self.left() {
            return Err(self.error(format!(
                "truncated in the {what}: {n} bytes needed, {} left",
                self.left()
            )));
        }
        let out = &self.bytes[self.at..self.at + n];
        self.at += n;
        Ok(out)
    }

    pub(super) fn array<const N: usize>(&mut self, what: &str) -> Result<[u8; N]> {
        let mut out = [0; N];
        out.copy_from_slice(self.take(N, what)?);
        Ok(out)
    }

    pub(super) fn u8(&mut self, what: &str) -> Result<u8> {
        Ok(self.array::<1>(what)?[0])
    }

    pub(super) fn u32(&mut self, what: &str) -> Result<u32> {
        self.array(what).map(u32::from_le_bytes)
    }

    pub(super) fn i32(&mut self, what: &str) -> Result<i32> {
        self.array(what).map(i32::from_le_bytes)
    }

    pub(super) fn i64(&mut self, what: &str) -> Result<i64> {
        self.array(what).map(i64::from_le_bytes)
    }

    pub(super) fn f64(&mut self, what: &str) -> Result<f64> {
        self.array(what).map(f64::from_le_bytes)
    }

    /// `N` doubles, as OpenVDB's `Vec3d::read` and `Mat4d::read` store them.
    pub(super) fn f64s<const N: usize>(&mut self, what: &str) -> Result<[f64; N]> {
        let mut out = [0.0; N];
        for v in &mut out {
            *v = self.f64(what)?;
        }
        Ok(out)
    }

    /// `N` little-endian 64-bit words: an OpenVDB `NodeMask` (`NodeMask::load`).
    pub(super) fn words<const N: usize>(&mut self, what: &str) -> Result<[u64; N]> {
        let bytes = self.take(N * 8, what)?;
        let mut out = [0; N];
        for (w, b) in out.iter_mut().zip(bytes.chunks_exact(8)) {
            let mut word = [0; 8];
            word.copy_from_slice(b);
            *w = u64::from_le_bytes(word);
        }
        Ok(out)
    }

    /// A string as OpenVDB's `readString` stores it: a u32 length, then the bytes (not
    /// terminated). Names are shown to users, so invalid UTF-8 is replaced rather than refused.
    pub(super) fn string(&mut self, what: &str) -> Result<String> {
        let len = self.u32(what)? as usize;
        Ok(String::from_utf8_lossy(self.take(len, what)?).into_owned())
    }

    /// Checks that `count` items of at least `size` bytes each fit in the rest of the file.
    pub(super) fn room(&self, count: usize, size: usize, what: &str) -> Result<()> {
        if count.checked_mul(size).is_none_or(|n| n > self.left()) {
            return Err(self.error(format!(
                "{count} {what} declared, but the file holds only {} more bytes",
                self.left()
            )));
        }
        Ok(())
    }
}
