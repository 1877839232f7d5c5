//! NumPy `.npy` import of dense 2D and 3D arrays, for level sets made in Python.
//!
//! A small reader of our own rather than `npyz`/`ndarray-npy`: the format is a magic string, a
//! version, a header length and a Python dict literal (`{'descr': '<f8', 'fortran_order': False,
//! 'shape': (64, 64, 64), }`) followed by the raw data (NumPy's "npy format" NEP 1 and
//! `numpy.lib.format`). Reading the three keys we need takes less code than adapting either
//! crate's array types, and adds no dependency. Versions 1.0, 2.0 and 3.0 are read; dtypes are
//! float, signed and unsigned integers of any byte order, converted to `f64`.
//!
//! **Axes.** `.npy` files carry no coordinates. curvkit takes array axis 0 as x, axis 1 as y and
//! axis 2 as z by default ([`AxisOrder::Xyz`]): `phi[i, j, k]` is φ at
//! `origin + (i, j, k)·spacing`, which is what `np.meshgrid(x, y, z, indexing="ij")` produces.
//! In C order (NumPy's default) the *last* axis is the fastest in memory, so the reader reorders
//! the values to the grid's x-fastest layout. Arrays indexed `phi[k, j, i]` (image stacks,
//! `indexing="xy"`-style volumes) use [`AxisOrder::Zyx`].

use std::io::{Read, Write};
use std::path::Path;

use super::text::quote;
use crate::surface::level_set::{DenseGrid2, DenseGrid3, DenseSlabs, SparseGrid3};
use crate::{Error, Result, Vec2, Vec3};

const FORMAT: &str = "npy";
const MAGIC: &[u8] = b"\x93NUMPY";

/// How the array's axes map to x, y, z.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AxisOrder {
    /// Axis 0 is x, axis 1 is y, axis 2 is z: `phi[i, j, k]`.
    #[default]
    Xyz,
    /// Axis 0 is z (or y in 2D), the last axis is x: `phi[k, j, i]`.
    Zyx,
}

/// An array read from a `.npy` file, values in file order.
#[derive(Debug, Clone, PartialEq)]
pub struct NpyArray {
    /// The array's shape, as NumPy reports it.
    pub shape: Vec<usize>,
    /// True when the data is stored first-axis fastest (`fortran_order: True`).
    pub fortran_order: bool,
    /// The values in file order, converted to f64.
    pub values: Vec<f64>,
}

impl NpyArray {
    /// Points per axis (x, y[, z]) and the values in x-fastest order
    /// (`index = i + nx·(j + ny·k)`), for a 2D or 3D array.
    pub fn to_x_fastest(&self, axes: AxisOrder) -> Result<(Vec<usize>, Vec<f64>)> {
        let d = self.shape.len();
        let count = level_set_count(&self.shape)?;
        if count != self.values.len() {
            return Err(Error::InvalidInput(format!(
                "npy array of shape {:?} holds {} values",
                self.shape,
                self.values.len()
            )));
        }
        // Memory strides of each array axis.
        let mut strides = vec![1usize; d];
        if self.fortran_order {
            for a in 1..d {
                strides[a] = strides[a - 1] * self.shape[a - 1];
            }
        } else {
            for a in (0..d - 1).rev() {
                strides[a] = strides[a + 1] * self.shape[a + 1];
            }
        }
        // Grid axis g (x = 0) is array axis `axis[g]`.
        let axis: Vec<usize> = match axes {
            AxisOrder::Xyz => (0..d).collect(),
            AxisOrder::Zyx => (0..d).rev().collect(),
        };
        let dims: Vec<usize> = axis.iter().map(|&a| self.shape[a]).collect();
        let stride: Vec<usize> = axis.iter().map(|&a| strides[a]).collect();
        let (nz, sz) = if d == 3 { (dims[2], stride[2]) } else { (1, 0) };
        let mut out = Vec::with_capacity(self.values.len());
        for k in 0..nz {
            for j in 0..dims[1] {
                let base = k * sz + j * stride[1];
                out.extend((0..dims[0]).map(|i| self.values[base + i * stride[0]]));
            }
        }
        Ok((dims, out))
    }
}

impl NpyArray {
    /// The 3D level-set grid of a 3D array whose element `[0, 0, 0]` sits at `origin`, with
    /// spacing `spacing` on every axis (world units).
    pub fn to_dense_grid3(
        &self,
        origin: Vec3,
        spacing: f64,
        axes: AxisOrder,
    ) -> Result<DenseGrid3> {
        if self.shape.len() != 3 {
            return Err(Error::InvalidInput(format!(
                "npy array has shape {:?}; a 3D level set needs 3 axes",
                self.shape
            )));
        }
        let (dims, values) = self.to_x_fastest(axes)?;
        DenseGrid3::new([dims[0], dims[1], dims[2]], origin, spacing, values)
    }

    /// The 2D level-set grid of a 2D array.
    pub fn to_dense_grid2(
        &self,
        origin: Vec2,
        spacing: f64,
        axes: AxisOrder,
    ) -> Result<DenseGrid2> {
        if self.shape.len() != 2 {
            return Err(Error::InvalidInput(format!(
                "npy array has shape {:?}; a 2D level set needs 2 axes",
                self.shape
            )));
        }
        let (dims, values) = self.to_x_fastest(axes)?;
        DenseGrid2::new([dims[0], dims[1]], origin, spacing, values)
    }
}

/// Reads a `.npy` file.
pub fn read_npy(path: &Path) -> Result<NpyArray> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    parse_npy(&bytes)
}

/// The value of `key` in the header dict: the text after `'key':` up to the next top-level `,`
/// or `}`.
fn dict_value<'a>(header: &'a str, key: &str) -> Result<&'a str> {
    let quoted = [format!("'{key}'"), format!("\"{key}\"")];
    let start = quoted
        .iter()
        .find_map(|q| header.find(q.as_str()).map(|i| i + q.len()))
        .ok_or_else(|| Error::format(FORMAT, format!("header has no '{key}'")))?;
    let rest = header[start..].trim_start();
    let rest = rest
        .strip_prefix(':')
        .ok_or_else(|| Error::format(FORMAT, format!("header: '{key}' has no value")))?
        .trim_start();
    let mut depth = 0i32;
    for (i, c) in rest.char_indices() {
        match c {
            '(' | '[' => depth += 1,
            ')' | ']' => depth -= 1,
            ',' | '}' if depth == 0 => return Ok(rest[..i].trim()),
            _ => {}
        }
    }
    Err(Error::format(
        FORMAT,
        format!("header: value of '{key}' is not closed"),
    ))
}

#[derive(Debug, Clone, Copy)]
enum Kind {
    Float,
    Int,
    UInt,
}

/// The number of elements of `shape`. A zero axis makes the array empty, but the other axes must
/// still multiply without overflow: `(0, 2⁶⁴−1, 2⁶⁴−1)` is a forged shape, not an empty array,
/// and a loop over its axes would never end.
fn element_count(shape: &[usize]) -> Result<usize> {
    let nonzero = shape
        .iter()
        .try_fold(1usize, |acc, &d| acc.checked_mul(d.max(1)));
    match nonzero {
        None => Err(Error::format(
            FORMAT,
            format!("shape {shape:?} is too large: more elements than memory can address"),
        )),
        Some(_) if shape.contains(&0) => Ok(0),
        Some(n) => Ok(n),
    }
}

/// The element type of a `.npy` array.
#[derive(Debug, Clone, Copy)]
struct Dtype {
    kind: Kind,
    size: usize,
    big_endian: bool,
}

impl Dtype {
    /// The values of `data` (whole elements) as f64, into `out`, in parallel.
    fn convert_into(self, data: &[u8], out: &mut [f64]) {
        use rayon::prelude::*;
        const CHUNK: usize = 1 << 14;
        out.par_chunks_mut(CHUNK)
            .zip(data.par_chunks(CHUNK * self.size))
            .for_each(|(out, data)| {
                for (slot, c) in out.iter_mut().zip(data.chunks_exact(self.size)) {
                    *slot = self.value(c);
                }
            });
    }

    fn value(self, c: &[u8]) -> f64 {
        let size = self.size;
        let mut b = [0u8; 8];
        if self.big_endian {
            b[8 - size..].copy_from_slice(c);
            b.reverse();
        } else {
            b[..size].copy_from_slice(c);
        }
        let bits = u64::from_le_bytes(b);
        match (self.kind, size) {
            (Kind::Float, 4) => f32::from_bits(bits as u32) as f64,
            (Kind::Float, _) => f64::from_bits(bits),
            (Kind::UInt, _) => bits as f64,
            (Kind::Int, s) => {
                // Sign-extend from `s` bytes.
                let shift = 64 - 8 * s as u32;
                (((bits << shift) as i64) >> shift) as f64
            }
        }
    }
}

/// What a `.npy` header says: the array's shape, order and element type, and where its data
/// starts.
#[derive(Debug, Clone)]
struct Header {
    shape: Vec<usize>,
    fortran_order: bool,
    dtype: Dtype,
    /// Byte offset of the data in the file.
    data_start: usize,
    /// Bytes of data the shape and dtype need.
    data_len: usize,
}

impl Header {
    /// Fails unless the file's data after the header is exactly what the shape needs.
    fn check_data_len(&self, available: u64) -> Result<()> {
        let needed = self.data_len as u64;
        if available == needed {
            return Ok(());
        }
        let prefix = if available < needed {
            "truncated: "
        } else {
            ""
        };
        Err(Error::format(
            FORMAT,
            format!(
                "{prefix}shape {:?} needs {needed} bytes of data, the file holds {available}",
                self.shape
            ),
        ))
    }
}

/// Bytes before the header dict: enough to read the header's length in every version.
const PREAMBLE: usize = 12;

/// Longest header read from a file. NumPy pads headers to a multiple of 64 bytes and writes a
/// few hundred; a length field of gigabytes is a forged or broken file.
const MAX_HEADER: usize = 1 << 24;

/// Reads the header of an open `.npy` file of `file_len` bytes, and checks the data's length.
fn read_header(file: &mut std::fs::File, file_len: u64, path: &Path) -> Result<Header> {
    let io = |e| Error::io(path, e);
    let mut bytes = vec![0u8; PREAMBLE.min(usize::try_from(file_len).unwrap_or(PREAMBLE))];
    file.read_exact(&mut bytes).map_err(io)?;
    if !bytes.starts_with(MAGIC) {
        return parse_header(&bytes);
    }
    let (len, start) = header_extent(&bytes)?;
    if len > MAX_HEADER {
        return Err(Error::format(
            FORMAT,
            format!("the header claims {len} bytes, more than any .npy writer puts there"),
        ));
    }
    let end = (start + len).min(usize::try_from(file_len).unwrap_or(usize::MAX));
    if end > bytes.len() {
        let read = bytes.len();
        bytes.resize(end, 0);
        file.read_exact(&mut bytes[read..]).map_err(io)?;
    }
    let header = parse_header(&bytes)?;
    header.check_data_len(file_len - header.data_start as u64)?;
    Ok(header)
}

/// A 3D `.npy` file read slab by slab ([`DenseSlabs`]): a slab is a run of whole slices along
/// the array's slowest axis in memory (axis 0 in C order, the last in Fortran order), read from
/// the file when asked for.
struct NpySlabs<'p> {
    file: std::fs::File,
    path: &'p Path,
    header: Header,
    dims: [usize; 3],
    axes: [usize; 3],
    bytes: Vec<u8>,
}

impl DenseSlabs for NpySlabs<'_> {
    fn dims(&self) -> [usize; 3] {
        self.dims
    }

    fn storage_axes(&self) -> [usize; 3] {
        self.axes
    }

    fn read_slices(&mut self, first: usize, out: &mut [f64]) -> Result<()> {
        use std::io::{Seek, SeekFrom};
        let size = self.header.dtype.size;
        let start = self.header.data_start as u64
            + first as u64 * (self.dims[self.axes[1]] * self.dims[self.axes[2]] * size) as u64;
        self.bytes.resize(out.len() * size, 0);
        let io = |e| Error::io(self.path, e);
        self.file.seek(SeekFrom::Start(start)).map_err(io)?;
        self.file.read_exact(&mut self.bytes).map_err(io)?;
        self.header.dtype.convert_into(&self.bytes, out);
        Ok(())
    }
}

/// Reads a 3D `.npy` file into the tiles near its surface ([`SparseGrid3::from_slabs`]), slab by
/// slab from the file, so that the whole array is never in memory; element `[0, 0, 0]` sits at
/// `origin`, with the grid's points per axis. `None` for a 2D array, which is read whole.
///
/// Errors: as [`parse_npy`] and [`NpyArray::to_dense_grid3`], and reading the file.
pub(crate) fn read_npy_band(
    path: &Path,
    origin: Vec3,
    spacing: f64,
    axes: AxisOrder,
) -> Result<Option<(SparseGrid3, [usize; 3])>> {
    let mut file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let file_len = file.metadata().map_err(|e| Error::io(path, e))?.len();
    let header = read_header(&mut file, file_len, path)?;
    level_set_count(&header.shape)?;
    if header.shape.len() == 2 {
        return Ok(None);
    }
    // Grid axis of array axis a, and the array axes from slowest to fastest in memory.
    let grid_axis = |a: usize| match axes {
        AxisOrder::Xyz => a,
        AxisOrder::Zyx => 2 - a,
    };
    let memory_order = if header.fortran_order {
        [2, 1, 0]
    } else {
        [0, 1, 2]
    };
    let mut dims = [0; 3];
    for a in 0..3 {
        dims[grid_axis(a)] = header.shape[a];
    }
    let mut slabs = NpySlabs {
        file,
        path,
        header,
        dims,
        axes: memory_order.map(grid_axis),
        bytes: Vec::new(),
    };
    let grid = SparseGrid3::from_slabs(&mut slabs, origin, spacing)?;
    Ok(Some((grid, dims)))
}

/// Parses the header at the start of `bytes`, which must hold at least the whole header.
fn parse_header(bytes: &[u8]) -> Result<Header> {
    if !bytes.starts_with(MAGIC) {
        return Err(Error::format(
            FORMAT,
            "not a .npy file (no \\x93NUMPY magic)",
        ));
    }
    let (header_len, header_start) = header_extent(bytes)?;
    let truncated = || Error::format(FORMAT, "truncated: the file ends inside its header");
    let header_bytes = bytes
        .get(header_start..header_start.saturating_add(header_len))
        .ok_or_else(truncated)?;
    // Version 3 allows UTF-8; 1 and 2 are latin-1, whose ASCII subset is all a valid header uses.
    let header = std::str::from_utf8(header_bytes)
        .map_err(|_| Error::format(FORMAT, "header is not text"))?;
    let descr = dict_value(header, "descr")?.trim_matches(|c| c == '\'' || c == '"');
    let fortran_order = match dict_value(header, "fortran_order")? {
        "True" => true,
        "False" => false,
        other => {
            return Err(Error::format(
                FORMAT,
                format!("fortran_order is {}", quote(other)),
            ));
        }
    };
    let shape = parse_shape(dict_value(header, "shape")?)?;
    let dtype = parse_dtype(descr)?;
    let data_len = element_count(&shape)?
        .checked_mul(dtype.size)
        .ok_or_else(|| Error::format(FORMAT, "shape too large"))?;
    Ok(Header {
        shape,
        fortran_order,
        dtype,
        data_start: header_start + header_len,
        data_len,
    })
}

/// The header dict's length and start, from the version and length fields.
fn header_extent(bytes: &[u8]) -> Result<(usize, usize)> {
    let truncated = || Error::format(FORMAT, "truncated: the file ends inside its header");
    let major = *bytes.get(6).ok_or_else(truncated)?;
    let (len_bytes, header_start): (usize, usize) = match major {
        1 => (2, 10),
        2 | 3 => (4, 12),
        v => {
            return Err(Error::Unsupported(format!("npy format version {v}")));
        }
    };
    let len_field = bytes.get(8..8 + len_bytes).ok_or_else(truncated)?;
    let header_len = if len_bytes == 2 {
        u16::from_le_bytes([len_field[0], len_field[1]]) as usize
    } else {
        u32::from_le_bytes([len_field[0], len_field[1], len_field[2], len_field[3]]) as usize
    };
    Ok((header_len, header_start))
}

fn parse_shape(shape_text: &str) -> Result<Vec<usize>> {
    let inner = shape_text
        .strip_prefix('(')
        .and_then(|s| s.strip_suffix(')'))
        .ok_or_else(|| {
            Error::format(
                FORMAT,
                format!("shape {} is not a tuple", quote(shape_text)),
            )
        })?;
    inner
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.trim_end_matches('L').parse::<usize>())
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| {
            Error::format(
                FORMAT,
                format!("shape {} is not a tuple of sizes", quote(shape_text)),
            )
        })
}

fn parse_dtype(descr: &str) -> Result<Dtype> {
    let mut chars = descr.chars();
    let order = chars.next().unwrap_or(' ');
    let kind = chars.next().unwrap_or(' ');
    let size: usize = chars.as_str().parse().unwrap_or(0);
    let big_endian = match order {
        '<' | '|' | '=' => false,
        '>' => true,
        _ => return Err(Error::Unsupported(format!("npy dtype {}", quote(descr)))),
    };
    let kind = match (kind, size) {
        ('f', 4 | 8) => Kind::Float,
        ('i', 1 | 2 | 4 | 8) => Kind::Int,
        ('u', 1 | 2 | 4 | 8) => Kind::UInt,
        _ => {
            return Err(Error::Unsupported(format!(
                "npy dtype {}; curvkit reads float32/64 and integer arrays",
                quote(descr)
            )));
        }
    };
    Ok(Dtype {
        kind,
        size,
        big_endian,
    })
}

/// The number of elements of an array of `shape` that can be a level set: 2 or 3 axes, and not
/// empty.
fn level_set_count(shape: &[usize]) -> Result<usize> {
    if !(shape.len() == 2 || shape.len() == 3) {
        return Err(Error::InvalidInput(format!(
            "npy array has shape {shape:?}; a level set needs 2 or 3 axes"
        )));
    }
    match element_count(shape)? {
        0 => Err(Error::Empty(format!(
            "npy array of shape {shape:?} holds no values"
        ))),
        count => Ok(count),
    }
}

/// Parses the bytes of a `.npy` file.
pub fn parse_npy(bytes: &[u8]) -> Result<NpyArray> {
    let header = parse_header(bytes)?;
    let data = &bytes[header.data_start..];
    header.check_data_len(data.len() as u64)?;
    let mut values = vec![0.0; data.len() / header.dtype.size];
    header.dtype.convert_into(data, &mut values);
    Ok(NpyArray {
        shape: header.shape,
        fortran_order: header.fortran_order,
        values,
    })
}

/// Writes `values` (C order, last axis fastest) with `shape` as a version 1.0 `<f8` `.npy` file.
pub fn write_npy(path: &Path, shape: &[usize], values: &[f64]) -> Result<()> {
    let count: usize = shape.iter().product();
    if count != values.len() {
        return Err(Error::InvalidInput(format!(
            "shape {shape:?} needs {count} values, got {}",
            values.len()
        )));
    }
    let dims: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
    let tuple = if dims.len() == 1 {
        format!("({},)", dims[0])
    } else {
        format!("({})", dims.join(", "))
    };
    let mut header = format!("{{'descr': '<f8', 'fortran_order': False, 'shape': {tuple}, }}");
    // Pad so the data starts on a 64-byte boundary, ending the header with '\n'.
    let unpadded = MAGIC.len() + 4 + header.len() + 1;
    header.push_str(&" ".repeat((64 - unpadded % 64) % 64));
    header.push('\n');
    let len = u16::try_from(header.len())
        .map_err(|_| Error::InvalidInput("npy header too long".into()))?;
    // streamed: a second copy of a grid of 2²⁸ values would be another 2 GiB
    crate::io::atomic::write_streaming(path, |file| {
        file.write_all(MAGIC)?;
        file.write_all(&[1, 0])?;
        file.write_all(&len.to_le_bytes())?;
        file.write_all(header.as_bytes())?;
        for v in values {
            file.write_all(&v.to_le_bytes())?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A hand-built file: `version`, `descr`, order and shape, `data` as given.
    fn npy(version: u8, descr: &str, fortran: bool, shape: &str, data: &[u8]) -> Vec<u8> {
        let f = if fortran { "True" } else { "False" };
        let header = format!("{{'descr': '{descr}', 'fortran_order': {f}, 'shape': {shape}, }}\n");
        let mut out = MAGIC.to_vec();
        out.extend_from_slice(&[version, 0]);
        if version == 1 {
            out.extend_from_slice(&(header.len() as u16).to_le_bytes());
        } else {
            out.extend_from_slice(&(header.len() as u32).to_le_bytes());
        }
        out.extend_from_slice(header.as_bytes());
        out.extend_from_slice(data);
        out
    }

    /// φ(i, j, k) = 100 i + 10 j + k identifies each point's (i, j, k).
    fn ijk(i: usize, j: usize, k: usize) -> f64 {
        (100 * i + 10 * j + k) as f64
    }

    #[test]
    fn c_and_fortran_order_and_axis_orders_give_x_fastest_grids() {
        let (nx, ny, nz) = (4, 3, 2);
        let mut c_order = Vec::new();
        for i in 0..nx {
            for j in 0..ny {
                for k in 0..nz {
                    c_order.extend_from_slice(&ijk(i, j, k).to_le_bytes());
                }
            }
        }
        let mut f_order = Vec::new();
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    f_order.extend_from_slice(&ijk(i, j, k).to_le_bytes());
                }
            }
        }
        let expected: Vec<f64> = (0..nz)
            .flat_map(|k| (0..ny).flat_map(move |j| (0..nx).map(move |i| ijk(i, j, k))))
            .collect();
        for (version, fortran, data) in [
            (1, false, &c_order),
            (2, true, &f_order),
            (3, false, &c_order),
        ] {
            let a = parse_npy(&npy(version, "<f8", fortran, "(4, 3, 2)", data)).unwrap();
            assert_eq!(a.shape, [4, 3, 2]);
            let (dims, values) = a.to_x_fastest(AxisOrder::Xyz).unwrap();
            assert_eq!(dims, [4, 3, 2]);
            assert_eq!(values, expected);
        }
        // The same bytes read as phi[k, j, i] (shape (nz, ny, nx)): Fortran bytes in C order.
        let a = parse_npy(&npy(1, "<f8", false, "(2, 3, 4)", &f_order)).unwrap();
        let (dims, values) = a.to_x_fastest(AxisOrder::Zyx).unwrap();
        assert_eq!(dims, [4, 3, 2]);
        assert_eq!(values, expected);
    }

    #[test]
    fn dtypes_and_byte_orders_convert() {
        let f4: Vec<u8> = [1.5f32, -2.0]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        let be: Vec<u8> = [1.5f64, -2.0]
            .iter()
            .flat_map(|v| v.to_be_bytes())
            .collect();
        let i2: Vec<u8> = [-3i16, 4].iter().flat_map(|v| v.to_le_bytes()).collect();
        for (descr, data) in [("<f4", &f4), (">f8", &be), ("<i2", &i2)] {
            let a = parse_npy(&npy(1, descr, false, "(1, 2)", data)).unwrap();
            let expected = if descr == "<i2" {
                [-3.0, 4.0]
            } else {
                [1.5, -2.0]
            };
            assert_eq!(a.values, expected, "{descr}");
        }
        let a = parse_npy(&npy(
            1,
            ">i4",
            false,
            "(2, 1)",
            &[0xff, 0xff, 0xff, 0xfe, 0, 0, 0, 7],
        ))
        .unwrap();
        assert_eq!(a.values, [-2.0, 7.0]);
        let (dims, _) = a.to_x_fastest(AxisOrder::Xyz).unwrap();
        assert_eq!(dims, [2, 1]);
    }

    #[test]
    fn writer_round_trips() {
        let dir = std::env::temp_dir().join(format!("curvkit-npy-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("a.npy");
        let values: Vec<f64> = (0..24).map(|v| v as f64 * 0.5).collect();
        write_npy(&path, &[2, 3, 4], &values).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!((bytes.len() - values.len() * 8) % 64, 0);
        let a = read_npy(&path).unwrap();
        assert_eq!(
            (a.shape.as_slice(), a.values.as_slice()),
            ([2, 3, 4].as_slice(), values.as_slice())
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn bad_files_give_reasons() {
        let eight = [0u8; 8];
        let cases: Vec<(Vec<u8>, &str)> = vec![
            (b"PK\x03\x04".to_vec(), "magic"),
            (MAGIC.to_vec(), "truncated"),
            (npy(1, "<f8", false, "(2, 2)", &eight), "truncated"),
            (npy(1, "<f8", false, "(1,)", &[0; 16]), "needs 8 bytes"),
            (npy(1, "<c16", false, "(1,)", &[0; 16]), "dtype"),
            (npy(1, "|O", false, "(1,)", &eight), "dtype"),
            (npy(1, "<f8", false, "[1]", &eight), "not a tuple"),
            (npy(1, "<f8", false, "(a,)", &eight), "tuple of sizes"),
            (npy(9, "<f8", false, "(1,)", &eight), "version 9"),
            (
                npy(1, "<f8", false, "(18446744073709551615, 3)", &eight),
                "too large",
            ),
        ];
        for (bytes, expected) in cases {
            let message = parse_npy(&bytes).unwrap_err().to_string();
            assert!(message.contains(expected), "{message:?} lacks {expected:?}");
        }
        let ragged = NpyArray {
            shape: vec![2, 2],
            fortran_order: false,
            values: vec![0.0; 3],
        };
        let message = ragged.to_x_fastest(AxisOrder::Xyz).unwrap_err().to_string();
        assert!(message.contains("holds 3 values"), "{message}");
        let one_axis = parse_npy(&npy(1, "<f8", false, "(1,)", &eight)).unwrap();
        assert!(
            one_axis
                .to_x_fastest(AxisOrder::Xyz)
                .unwrap_err()
                .to_string()
                .contains("2 or 3 axes")
        );
    }
}
