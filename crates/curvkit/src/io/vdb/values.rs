//! The values of one tree node as OpenVDB stores them (`readCompressedValues` and `readData` in
//! `openvdb/io/Compression.h`, `unzipFromStream` and `bloscFromStream` in
//! `openvdb/io/Compression.cc`).
//!
//! A node's values are a flag byte saying which inactive values it uses, those inactive values
//! (full precision, even in a half-float grid), a selection mask choosing between them, then
//! the values themselves: with active-mask compression only the active ones, else all. The
//! values are stored as they are, zlib-compressed or Blosc-compressed, the compressed ones
//! behind an i64 byte count (zero or negative: that many bytes stored as they are), as f32,
//! f64 or, for a grid saved as half float, f16.
//!
//! Locating a node's values ([`locate`]) only reads the small fields in front of them, so that
//! a grid's leaves can be found in one pass and decoded ([`NodeValues::decode`]) in parallel.

use super::cursor::Cursor;
use crate::{Error, Result};

use super::cursor::FORMAT;

/// `COMPRESS_ZIP` in `openvdb/io/Compression.h`.
pub(super) const COMPRESS_ZIP: u32 = 0x1;
/// `COMPRESS_ACTIVE_MASK`: only active values stored.
pub(super) const COMPRESS_ACTIVE_MASK: u32 = 0x2;
/// `COMPRESS_BLOSC`.
pub(super) const COMPRESS_BLOSC: u32 = 0x4;

/// The per-node flags of `openvdb/io/Compression.h`, in order: inactive values are +background
/// (0), −background (1), one other value (2), ±background by the selection mask (3), a value
/// or +background by the mask (4), two values by the mask (5); or all values are stored (6).
const ONE_INACTIVE_VALUE: u8 = 2;
const MASK_AND_NO_INACTIVE_VALUES: u8 = 3;
const MASK_AND_ONE_INACTIVE_VALUE: u8 = 4;
const MASK_AND_TWO_INACTIVE_VALUES: u8 = 5;
const ALL_VALUES: u8 = 6;

/// The value type of a grid's tree.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VdbValueType {
    /// `Tree_float_5_4_3`.
    Float,
    /// `Tree_double_5_4_3`.
    Double,
}

impl VdbValueType {
    /// The value type of a grid type name, for the two trees curvkit reads.
    pub(super) fn of(grid_type: &str) -> Option<Self> {
        match grid_type {
            "Tree_float_5_4_3" => Some(VdbValueType::Float),
            "Tree_double_5_4_3" => Some(VdbValueType::Double),
            _ => None,
        }
    }

    /// Bytes per value at full precision.
    pub(super) fn size(self) -> usize {
        match self {
            VdbValueType::Float => 4,
            VdbValueType::Double => 8,
        }
    }

    /// The value stored in `bytes` (of [`size`](Self::size)), as f32: curvkit's sparse grids
    /// hold f32 values.
    fn value(self, bytes: &[u8]) -> f32 {
        match self {
            VdbValueType::Float => <[u8; 4]>::try_from(bytes).map_or(f32::NAN, f32::from_le_bytes),
            VdbValueType::Double => {
                <[u8; 8]>::try_from(bytes).map_or(f32::NAN, |w| f64::from_le_bytes(w) as f32)
            }
        }
    }
}

/// How a grid stores its values.
#[derive(Debug, Clone, Copy)]
pub(super) struct Storage {
    /// The grid's compression flags (`COMPRESS_*`).
    pub compression: u32,
    pub value_type: VdbValueType,
    /// Values stored as f16 (the grid type carries `_HalfFloat`).
    pub half_float: bool,
    /// The tree's background value, which the inactive values of flags 0, 1 and 3 are.
    pub background: f32,
}

impl Storage {
    /// Reads one full-precision value (the background, tiles, inactive values).
    pub(super) fn read_value(&self, c: &mut Cursor<'_>, what: &str) -> Result<f32> {
        let size = self.value_type.size();
        Ok(self.value_type.value(c.take(size, what)?))
    }

    fn stored_size(&self) -> usize {
        if self.half_float {
            2
        } else {
            self.value_type.size()
        }
    }

    fn stored_value(&self, bytes: &[u8]) -> f32 {
        if self.half_float {
            <[u8; 2]>::try_from(bytes).map_or(f32::NAN, |w| half::f16::from_le_bytes(w).to_f32())
        } else {
            self.value_type.value(bytes)
        }
    }
}

/// How a node's stored values are encoded.
enum Data<'a> {
    Stored(&'a [u8]),
    Zip(&'a [u8]),
    Blosc(&'a [u8]),
}

/// One node's values, located in the file but not decoded.
pub(super) struct NodeValues<'a> {
    /// The values of inactive points whose selection bit is off (0) and on (1).
    inactive: [f32; 2],
    /// The selection mask, one bit per point (bit *n* in byte *n*/8), if stored.
    selection: Option<&'a [u8]>,
    /// How many values are stored: the active ones, or all.
    stored: usize,
    data: Data<'a>,
}

fn bit(words: &[u64], n: usize) -> bool {
    words.get(n / 64).is_some_and(|w| w >> (n % 64) & 1 == 1)
}

/// Reads the fields in front of a node's values and finds the values: `value_mask` is the
/// node's active mask, one bit per point.
pub(super) fn locate<'a>(
    c: &mut Cursor<'a>,
    storage: &Storage,
    value_mask: &[u64],
) -> Result<NodeValues<'a>> {
    let points = value_mask.len() * 64;
    let flag = c.u8("node compression flag")?;
    if flag > ALL_VALUES {
        return Err(c.error(format!(
            "node compression flag {flag} is not one of OpenVDB's (0 to {ALL_VALUES})"
        )));
    }
    let background = storage.background;
    let mut inactive = [if flag == 0 { background } else { -background }, background];
    if matches!(
        flag,
        ONE_INACTIVE_VALUE | MASK_AND_ONE_INACTIVE_VALUE | MASK_AND_TWO_INACTIVE_VALUES
    ) {
        inactive[0] = storage.read_value(c, "inactive value")?;
        if flag == MASK_AND_TWO_INACTIVE_VALUES {
            inactive[1] = storage.read_value(c, "inactive value")?;
        }
    }
    let selection = match flag {
        MASK_AND_NO_INACTIVE_VALUES
        | MASK_AND_ONE_INACTIVE_VALUE
        | MASK_AND_TWO_INACTIVE_VALUES => Some(c.take(points / 8, "selection mask")?),
        _ => None,
    };
    let stored = if storage.compression & COMPRESS_ACTIVE_MASK != 0 && flag != ALL_VALUES {
        value_mask.iter().map(|w| w.count_ones() as usize).sum()
    } else {
        points
    };
    let bytes = stored * storage.stored_size();
    let data = if storage.half_float && stored == 0 {
        // OpenVDB's HalfReader reads nothing for no values
        Data::Stored(&[])
    } else if storage.compression & COMPRESS_BLOSC != 0 {
        chunk(c, bytes, Data::Blosc)?
    } else if storage.compression & COMPRESS_ZIP != 0 {
        chunk(c, bytes, Data::Zip)?
    } else {
        Data::Stored(c.take(bytes, "node values")?)
    };
    Ok(NodeValues {
        inactive,
        selection,
        stored,
        data,
    })
}

/// A compressed chunk: an i64 byte count, then the compressed bytes, or for a count of zero or
/// less the `bytes` values stored as they are.
fn chunk<'a>(
    c: &mut Cursor<'a>,
    bytes: usize,
    compressed: fn(&'a [u8]) -> Data<'a>,
) -> Result<Data<'a>> {
    let count = c.i64("compressed size")?;
    if count <= 0 {
        let stored = usize::try_from(count.unsigned_abs()).unwrap_or(usize::MAX);
        if stored != bytes {
            return Err(c.error(format!(
                "a chunk of {stored} stored bytes where the node's {bytes} are expected"
            )));
        }
        return Ok(Data::Stored(c.take(stored, "node values")?));
    }
    let len = usize::try_from(count).unwrap_or(usize::MAX);
    Ok(compressed(c.take(len, "compressed node values")?))
}

impl NodeValues<'_> {
    /// Decodes the values into `out`, one per point of the node (`value_mask` as given to
    /// [`locate`]), in OpenVDB's order (z fastest), inactive points restored from the flag's
    /// values and the selection mask.
    pub(super) fn decode(
        &self,
        storage: &Storage,
        value_mask: &[u64],
        out: &mut [f32],
    ) -> Result<()> {
        let bytes = self.stored * storage.stored_size();
        let unpacked;
        let raw: &[u8] = match self.data {
            Data::Stored(b) => b,
            Data::Zip(z) => {
                unpacked = inflate(z, bytes)?;
                &unpacked
            }
            Data::Blosc(b) => {
                let mut out = vec![0; bytes];
                super::blosc::decompress(b, &mut out)?;
                unpacked = out;
                &unpacked
            }
        };
        let mut values = raw
            .chunks_exact(storage.stored_size())
            .map(|b| storage.stored_value(b));
        if self.stored == out.len() {
            for (o, v) in out.iter_mut().zip(values) {
                *o = v;
            }
            return Ok(());
        }
        for (n, o) in out.iter_mut().enumerate() {
            *o = if bit(value_mask, n) {
                values.next().unwrap_or(f32::NAN)
            } else {
                let selected = self
                    .selection
                    .is_some_and(|s| s.get(n / 8).is_some_and(|b| b >> (n % 8) & 1 == 1));
                self.inactive[usize::from(selected)]
            };
        }
        Ok(())
    }
}

/// Inflates zlib data that must decode to exactly `bytes` bytes.
fn inflate(zipped: &[u8], bytes: usize) -> Result<Vec<u8>> {
    let mut out = vec![0; bytes];
    let mut inflater = flate2::Decompress::new(true);
    let status = inflater
        .decompress(zipped, &mut out, flate2::FlushDecompress::Finish)
        .map_err(|e| Error::format(FORMAT, format!("corrupt zlib data in node values: {e}")))?;
    if status != flate2::Status::StreamEnd || inflater.total_out() != bytes as u64 {
        return Err(Error::format(
            FORMAT,
            format!(
                "zlib data in node values does not decode to the node's {bytes} bytes ({} \
                 decoded)",
                inflater.total_out()
            ),
        ));
    }
    Ok(out)
}
