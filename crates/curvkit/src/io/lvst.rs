//! ViennaLS's native level-set file (`.lvst`, written by `viennals.Writer`, read by
//! `viennals.Reader`) into a [`SparseGrid`]: only ViennaLS's defined points become active.
//!
//! The layout is ViennaLS's `Domain::serialize` around ViennaHRLE's `Grid::serialize` and
//! `Domain::serialize` (<https://github.com/ViennaTools/ViennaLS>,
//! <https://github.com/ViennaTools/ViennaHRLE>), all little-endian:
//!
//! - `lsDomain`, a format version byte (0, the only one ViennaLS 5.10 writes);
//! - `hrleGrid`, a byte *b*, then per dimension from the last to the first: the lowest and highest
//!   grid index (*b* bytes each, two's complement; 0 for an infinite side) and a boundary
//!   condition byte (0 reflective, 1 infinite, 2 periodic, 3 infinite on the positive side only,
//!   4 on the negative side only); then the grid spacing Δx as f64;
//! - `hrleDomain`, then per dimension from the last to the first the hierarchical run-length
//!   encoding: a 15-byte header (bytes per index, bits per run type, bytes per run break, and
//!   the u32 counts of start indices, run types and run breaks), the start indices (delta
//!   encoded, the leading 0 left out), the run types (bit-packed most significant first when
//!   they take 4 bits or fewer: 0 a defined run, *k* the (*k*−1)-th undefined value), the first
//!   point of each defined run (delta encoded) and the run breaks (sign-extended);
//! - the u32 counts of defined and undefined values, the defined values (φ in grid units, one
//!   per defined point in x-fastest order) and the undefined values (ViennaLS stores ±max of
//!   the value type for the outside and the inside);
//! - the u32 level-set width and a point-data flag (point data, which curvkit does not read,
//!   follows when it is 1).
//!
//! The file does not say its dimension or its value type: the dimension is the one whose grid
//! section is followed by `hrleDomain`, and the value type (f64 for viennals' Python domains,
//! f32 for a C++ `Domain<float, D>`) the one whose values end where the width and flag fit and
//! whose undefined values are ±max of the type.
//!
//! φ is multiplied by Δx on reading: curvkit's grids hold world units. Grid index *i* sits at
//! *i*·Δx, as in ViennaLS. ViennaLS keeps a band about two points wide by default, so the
//! 19-point stencils reach past it; the sparse grid flags such samples
//! (`Quality::INCOMPLETE_STENCIL`) and never reads background values as data. Widen the band in
//! ViennaLS (`Expand(domain, width)`) before writing to measure everywhere.
//!
//! Reflective and periodic boundaries are applied as ViennaHRLE applies them
//! (`Grid::globalIndex2LocalIndex`): beyond a reflective side, index `min − k` reads `min + k`
//! and `max + k` reads `max − k` (mirrored about the side's grid point); a periodic axis stores
//! `min..max` (its highest index is its lowest again) and index `max + k` reads `min + k`. The
//! grid gets these values as active ghost points, one stencil reach ([`STENCIL_HALO`]) deep, so
//! that a sample on a side reads what ViennaLS's stencils read there; [`LvstLevelSet::domain`]
//! is the box of the file's own points, which estimators sample in
//! (`LevelSetParams::sample_box`) so that no ghost is ever a sample. Tested against ViennaLS's
//! `CalculateCurvatures` on a trench touching two reflective sides and on a sphere through a
//! reflective and a periodic side (`tests/viennals_lvst.rs`).

use std::path::Path;

use nalgebra::SVector;
use rustc_hash::FxHashMap;

use crate::curvature::level_set::STENCIL_HALO;
use crate::surface::level_set::{BandValue, IndexBox, SparseGrid};
use crate::{Error, Result};

const FORMAT: &str = "lvst";

/// Index of a grid side with an infinite boundary: beyond every real index.
const INFINITE: i64 = i64::MAX / 4;

/// A ViennaHRLE boundary condition.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Boundary {
    /// Mirror symmetry at both grid sides.
    Reflective,
    /// Unbounded on both sides.
    Infinite,
    /// The grid repeats with the period of its extent.
    Periodic,
    /// Bounded below, unbounded above.
    PositiveInfinite,
    /// Unbounded below, bounded above.
    NegativeInfinite,
}

/// A ViennaLS level set as read from a `.lvst` file.
#[derive(Debug, Clone)]
pub struct LvstLevelSet<const D: usize> {
    /// The defined points, active, φ in world units; every other point inactive with its side.
    pub grid: SparseGrid<D>,
    /// The boundary condition of each axis.
    pub boundaries: [Boundary; D],
    /// The lowest and highest grid index of each axis (`None` on an infinite side).
    pub index_bounds: [(Option<i64>, Option<i64>); D],
    /// The domain's grid points (a periodic axis without its highest index, which is its lowest
    /// again): the box to sample in ([`LevelSetParams::sample_box`]), since `grid` also holds
    /// the ghost points beyond reflective and periodic sides.
    ///
    /// [`LevelSetParams::sample_box`]: crate::curvature::level_set::LevelSetParams::sample_box
    pub domain: IndexBox,
    /// Active points of `grid` beyond the domain: mirrored (reflective) or wrapped (periodic)
    /// copies of defined points, [`STENCIL_HALO`] layers deep, which the stencils read.
    pub ghost_points: usize,
    /// ViennaLS's level-set width (the band it maintains, in grid points).
    pub width: u32,
    /// Number of defined points (all active in `grid`).
    pub defined_points: usize,
}

/// A `.lvst` file, 2D or 3D as the file says.
#[derive(Debug, Clone)]
pub enum Lvst {
    /// A 2D level set.
    D2(LvstLevelSet<2>),
    /// A 3D level set.
    D3(LvstLevelSet<3>),
}

/// Reads a `.lvst` file.
pub fn read_lvst(path: &Path) -> Result<Lvst> {
    parse_lvst(&super::vtk::read_bytes(path)?)
}

/// Parses the bytes of a `.lvst` file.
pub fn parse_lvst(bytes: &[u8]) -> Result<Lvst> {
    let mut r = Bytes { bytes, at: 0 };
    r.magic(
        b"lsDomain",
        "not a ViennaLS level set: it does not start with `lsDomain`",
    )?;
    let version = r.take(1, "version")?[0];
    if version != 0 {
        return Err(Error::Unsupported(format!(
            "ViennaLS level-set format version {version}; curvkit reads version 0 (ViennaLS 5.x)"
        )));
    }
    r.magic(b"hrleGrid", "no `hrleGrid` after the header")?;
    let bound_bytes = usize::from(r.take(1, "grid")?[0]);
    if bound_bytes > 8 {
        return Err(Error::format(
            FORMAT,
            format!("grid bounds of {bound_bytes} bytes"),
        ));
    }
    let grid_end = |d: usize| r.at + d * (2 * bound_bytes + 1) + 8;
    let followed = |d: usize| bytes.get(grid_end(d)..grid_end(d) + 10) == Some(b"hrleDomain");
    match (followed(3), followed(2)) {
        (true, _) => parse_dimension::<3>(r, bound_bytes).map(Lvst::D3),
        (_, true) => parse_dimension::<2>(r, bound_bytes).map(Lvst::D2),
        _ => Err(Error::format(
            FORMAT,
            "truncated or corrupt: no `hrleDomain` after a 2D or 3D grid",
        )),
    }
}

/// A cursor over the file with checked reads.
struct Bytes<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Bytes<'a> {
    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8]> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.bytes.len());
        let Some(end) = end else {
            return Err(Error::format(
                FORMAT,
                format!(
                    "truncated in the {what} ({n} bytes needed at byte {})",
                    self.at
                ),
            ));
        };
        let out = &self.bytes[self.at..end];
        self.at = end;
        Ok(out)
    }

    fn magic(&mut self, magic: &[u8], message: &str) -> Result<()> {
        if self.bytes.get(self.at..self.at + magic.len()) == Some(magic) {
            self.at += magic.len();
            Ok(())
        } else {
            Err(Error::format(FORMAT, message))
        }
    }

    /// An `n`-byte little-endian integer, sign-extended when `signed`.
    fn int(&mut self, n: usize, signed: bool, what: &str) -> Result<i64> {
        let raw = self.take(n, what)?;
        let mut word = [0u8; 8];
        word[..n].copy_from_slice(raw);
        if signed && n > 0 && n < 8 && raw[n - 1] & 0x80 != 0 {
            word[n..].fill(0xff);
        }
        Ok(i64::from_le_bytes(word))
    }

    fn u32(&mut self, what: &str) -> Result<usize> {
        Ok(self.int(4, false, what)? as usize)
    }

    /// Checks that `count` items of at least `size` bytes each fit in the rest of the file,
    /// before anything is allocated for them.
    fn room(&self, count: usize, size: usize, what: &str) -> Result<()> {
        let left = self.bytes.len() - self.at;
        if count.checked_mul(size).is_none_or(|n| n > left) {
            return Err(Error::format(
                FORMAT,
                format!("truncated: {count} {what} declared, the file holds {left} more bytes"),
            ));
        }
        Ok(())
    }
}

/// One dimension's run-length encoding: `run_types[r]` is `Ok(first)` for a defined run whose
/// first point is `first` (a line of the next dimension, or a value), `Err(k)` for a run of
/// undefined value `k`.
struct Level {
    starts: Vec<usize>,
    run_types: Vec<std::result::Result<usize, usize>>,
    breaks: Vec<i64>,
}

impl Level {
    fn read(r: &mut Bytes<'_>) -> Result<Level> {
        let header = r.take(3, "run-length header")?;
        let (index_bytes, type_bits, break_bytes) = (
            usize::from(header[0]),
            usize::from(header[1]),
            usize::from(header[2]),
        );
        if index_bytes > 8 || break_bytes > 8 || type_bits == 0 || type_bits > 64 {
            return Err(Error::format(
                FORMAT,
                format!("run-length header {header:?} is not ViennaHRLE's"),
            ));
        }
        let (n_starts, n_types, n_breaks) = (
            r.u32("start index count")?,
            r.u32("run type count")?,
            r.u32("run break count")?,
        );
        // Every line has a run and a line's breaks are one fewer than its runs, so neither the
        // starts nor the breaks outnumber the run types, which take at least a bit each. Why:
        // indices and breaks may be stored in 0 bytes, and a 341-byte file declaring 2³² of
        // them took 15 GB and 38 s before its truncation showed.
        if n_starts > n_types || n_breaks > n_types {
            return Err(Error::format(
                FORMAT,
                format!(
                    "corrupt run-length header: {n_starts} lines and {n_breaks} run breaks for \
                     {n_types} runs"
                ),
            ));
        }
        r.room(n_types.div_ceil(8), 1, "run types")?;
        let starts = read_starts(r, n_starts, index_bytes)?;
        let packed = read_run_types(r, n_types, type_bits)?;
        let mut run_types = Vec::with_capacity(n_types);
        let mut first = 0i64;
        for t in packed {
            run_types.push(if t == 0 {
                first = first.saturating_add(r.int(index_bytes, false, "defined run ids")?);
                Ok(usize::try_from(first).unwrap_or(usize::MAX))
            } else {
                Err(t - 1)
            });
        }
        r.room(n_breaks, break_bytes, "run breaks")?;
        let breaks = (0..n_breaks)
            .map(|_| r.int(break_bytes, true, "run breaks"))
            .collect::<Result<_>>()?;
        Ok(Level {
            starts,
            run_types,
            breaks,
        })
    }

    /// The first run of line `line` and the end of its runs.
    fn runs(&self, line: usize) -> Option<(usize, usize)> {
        let start = *self.starts.get(line)?;
        let end = self
            .starts
            .get(line + 1)
            .copied()
            .unwrap_or(self.run_types.len());
        (start <= end && end <= self.run_types.len()).then_some((start, end))
    }

    /// The run breaks of line `line` (one fewer than its runs).
    fn line_breaks(&self, line: usize, (start, end): (usize, usize)) -> Option<&[i64]> {
        if start == end {
            return Some(&[]);
        }
        self.breaks
            .get(start.checked_sub(line)?..(end - 1).checked_sub(line)?)
    }
}

fn read_starts(r: &mut Bytes<'_>, n: usize, index_bytes: usize) -> Result<Vec<usize>> {
    r.room(n.saturating_sub(1), index_bytes, "start indices")?;
    let mut starts = Vec::with_capacity(n);
    let mut sum = 0usize;
    for i in 0..n {
        if i > 0 {
            let delta = r.int(index_bytes, false, "start indices")?;
            sum = sum.saturating_add(usize::try_from(delta).unwrap_or(usize::MAX));
        }
        starts.push(sum);
    }
    Ok(starts)
}

/// The stored run types: 0 for defined, k ≥ 1 for undefined value k − 1.
fn read_run_types(r: &mut Bytes<'_>, n: usize, bits: usize) -> Result<Vec<usize>> {
    if bits > 4 {
        let size = (bits - 1) / 8 + 1;
        r.room(n, size, "run types")?;
        return (0..n)
            .map(|_| Ok(r.int(size, false, "run types")? as usize))
            .collect();
    }
    let per_byte = 8 / bits;
    let bytes = r.take(n.div_ceil(per_byte), "run types")?;
    let mask = (1u8 << bits) - 1;
    Ok((0..n)
        .map(|i| {
            let shift = 8 - bits * (i % per_byte + 1);
            usize::from((bytes[i / per_byte] >> shift) & mask)
        })
        .collect())
}

/// Everything of the file but the grid: the encoding, the values and the trailer.
struct Hrle<const D: usize> {
    min: [i64; D],
    max: [i64; D],
    /// What lies beyond each axis's sides (see [`Beyond`]).
    beyond: [Beyond; D],
    levels: Vec<Level>,
    defined: Vec<f64>,
    /// Whether each undefined value is negative (inside).
    undefined_inside: Vec<bool>,
}

fn parse_dimension<const D: usize>(
    mut r: Bytes<'_>,
    bound_bytes: usize,
) -> Result<LvstLevelSet<D>> {
    let (mut min, mut max) = ([0i64; D], [0i64; D]);
    let mut boundaries = [Boundary::Infinite; D];
    for d in (0..D).rev() {
        min[d] = r.int(bound_bytes, true, "grid bounds")?;
        max[d] = r.int(bound_bytes, true, "grid bounds")?;
        boundaries[d] = match r.take(1, "grid bounds")?[0] {
            0 => Boundary::Reflective,
            1 => Boundary::Infinite,
            2 => Boundary::Periodic,
            3 => Boundary::PositiveInfinite,
            4 => Boundary::NegativeInfinite,
            other => {
                return Err(Error::format(
                    FORMAT,
                    format!("boundary condition {other} of axis {d} is not ViennaHRLE's"),
                ));
            }
        };
    }
    let delta = f64::from_le_bytes(
        r.take(8, "grid spacing")?
            .try_into()
            .map_err(|_| Error::format(FORMAT, "grid spacing"))?,
    );
    let index_bounds = std::array::from_fn(|d| side_bounds(boundaries[d], min[d], max[d]));
    for d in 0..D {
        let (lo, hi) = index_bounds[d];
        min[d] = lo.unwrap_or(-INFINITE);
        // periodic: the highest index is the lowest again
        let top = if boundaries[d] == Boundary::Periodic {
            1
        } else {
            0
        };
        max[d] = hi.map_or(INFINITE, |h| h.saturating_sub(top));
        if min[d] > max[d] {
            return Err(Error::format(
                FORMAT,
                format!(
                    "the grid bounds of axis {d} hold no point (lowest index {}, highest {})",
                    min[d], max[d]
                ),
            ));
        }
    }
    r.magic(b"hrleDomain", "no `hrleDomain` after the grid")?;
    let levels = (0..D)
        .map(|_| Level::read(&mut r))
        .collect::<Result<Vec<_>>>()?;
    let (defined, undefined_inside, width) = read_values(&mut r)?;
    let beyond = boundaries.map(|b| match b {
        Boundary::Reflective => Beyond::Mirror,
        Boundary::Periodic => Beyond::Wrap,
        _ => Beyond::Side,
    });
    let hrle = Hrle {
        min,
        max,
        beyond,
        // stored from the last dimension to the first
        levels: levels.into_iter().rev().collect(),
        defined,
        undefined_inside,
    };
    let points = hrle.defined_points()?;
    let domain = hrle.domain();
    let grid = hrle.into_grid(delta, &points)?;
    Ok(LvstLevelSet {
        ghost_points: grid.active_count().saturating_sub(points.len()),
        grid,
        boundaries,
        index_bounds,
        domain,
        width,
        defined_points: points.len(),
    })
}

/// What a grid point beyond one side of an axis reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Beyond {
    /// The side of the nearest domain point (infinite sides never end).
    Side,
    /// The value at its mirror image about the side's grid point (reflective): ViennaHRLE's
    /// `globalIndex2LocalIndex` maps index `min − k` to `min + k` and `max + k` to `max − k`.
    Mirror,
    /// The value one period away (periodic): index `max + 1` is index `min` again.
    Wrap,
}

/// Largest |grid index| of a defined point: the sparse grid's tiles are counted in i32, and its
/// ghost and neighbour tiles lie one further out.
const MAX_INDEX: i64 = 8 * (i32::MAX as i64 / 2);

/// Ghost layers mirrored or wrapped beyond a reflective or periodic side: what the stencils read
/// beyond a sample ([`STENCIL_HALO`]).
const GHOST_LAYERS: i64 = STENCIL_HALO as i64;

/// The image of coordinate `c` inside `min..=max` under `beyond` (`Side`: `c` itself), in
/// 128-bit arithmetic, since a file's bounds may be any 64-bit value.
fn image(c: i64, min: i64, max: i64, beyond: Beyond) -> i64 {
    let (x, lo, hi) = (i128::from(c), i128::from(min), i128::from(max));
    let extent = hi - lo;
    let inside = match beyond {
        Beyond::Side => x,
        // a side past the other (a corrupt file) mirrors and wraps nothing
        _ if extent < 0 => x,
        Beyond::Mirror if extent == 0 => lo,
        Beyond::Mirror => {
            let r = (x - lo).rem_euclid(2 * extent);
            lo + if r <= extent { r } else { 2 * extent - r }
        }
        Beyond::Wrap => lo + (x - lo).rem_euclid(extent + 1),
    };
    // inside `min..=max`, or `c` itself, so always an i64
    i64::try_from(inside).unwrap_or(c)
}

/// The ghost coordinates of domain coordinate `c` on one axis: its images within
/// [`GHOST_LAYERS`] beyond a mirrored or wrapped side.
fn ghosts(c: i64, min: i64, max: i64, beyond: Beyond) -> impl Iterator<Item = i64> {
    let (c, lo, hi) = (i128::from(c), i128::from(min), i128::from(max));
    let layers = i128::from(GHOST_LAYERS);
    let candidates = match beyond {
        _ if hi < lo => [None, None],
        Beyond::Side => [None, None],
        Beyond::Mirror => [
            (c > lo && c - lo <= layers).then(|| 2 * lo - c),
            (c < hi && hi - c <= layers).then(|| 2 * hi - c),
        ],
        Beyond::Wrap => [
            (c - lo < layers).then(|| c + (hi - lo + 1)),
            (hi - c < layers).then(|| c - (hi - lo + 1)),
        ],
    };
    candidates
        .into_iter()
        .flatten()
        .filter_map(|g| i64::try_from(g).ok())
}

fn side_bounds(boundary: Boundary, min: i64, max: i64) -> (Option<i64>, Option<i64>) {
    match boundary {
        Boundary::Reflective | Boundary::Periodic => (Some(min), Some(max)),
        Boundary::Infinite => (None, None),
        Boundary::PositiveInfinite => (Some(min), None),
        Boundary::NegativeInfinite => (None, Some(max)),
    }
}

/// The defined and undefined values (φ in grid units), as f64 or f32, and the width.
fn read_values(r: &mut Bytes<'_>) -> Result<(Vec<f64>, Vec<bool>, u32)> {
    let defined = r.u32("value counts")?;
    let undefined = r.u32("value counts")?;
    let total = defined.saturating_add(undefined);
    let left = r.bytes.len() - r.at;
    // The width (u32) and the point-data flag follow the values, and flag 0 ends the file;
    // ViennaLS's undefined values are ±the largest value of the type (its POS_VALUE and
    // NEG_VALUE), which no truncated or mistyped reading reproduces by chance.
    let fits = |size: usize| {
        let end = total.checked_mul(size)?.checked_add(4)?;
        let ends = match r.bytes.get(r.at + end) {
            Some(0) => end + 1 == left,
            Some(1) => true,
            _ => false,
        };
        let tail = r.bytes.get(r.at + defined * size..r.at + total * size)?;
        let extreme = |b: &[u8]| {
            if size == 8 {
                <[u8; 8]>::try_from(b).is_ok_and(|w| f64::from_le_bytes(w).abs() == f64::MAX)
            } else {
                <[u8; 4]>::try_from(b).is_ok_and(|w| f32::from_le_bytes(w).abs() == f32::MAX)
            }
        };
        (ends && tail.chunks_exact(size).all(extreme)).then_some(size)
    };
    let size = fits(8).or_else(|| fits(4)).ok_or_else(|| {
        Error::format(
            FORMAT,
            format!(
                "truncated or corrupt: {defined} defined and {undefined} undefined values (±max) \
                 do not fit the {left} bytes left as f64 or f32"
            ),
        )
    })?;
    let value = |b: &[u8]| {
        if size == 8 {
            <[u8; 8]>::try_from(b).map(f64::from_le_bytes)
        } else {
            <[u8; 4]>::try_from(b).map(|w| f64::from(f32::from_le_bytes(w)))
        }
        .unwrap_or(f64::NAN)
    };
    let values = r.take(total * size, "values")?;
    let mut all = values.chunks_exact(size).map(value);
    let defined: Vec<f64> = all.by_ref().take(defined).collect();
    let inside = all.map(|v| v < 0.0).collect();
    if let Some(at) = defined.iter().position(|v| !v.is_finite()) {
        return Err(Error::InvalidInput(format!(
            "defined value {at} is {}, not a finite level-set value",
            defined[at]
        )));
    }
    let width = r.int(4, false, "level-set width")? as u32;
    Ok((defined, inside, width))
}

/// What the encoding says about one grid point.
enum Point {
    Defined(f64),
    Undefined(bool),
}

impl<const D: usize> Hrle<D> {
    /// Every defined point with its value, walking the runs from the last dimension down and
    /// checking each defined run against the lines or values it claims: the file may claim
    /// anything, but no more points come out than it holds values.
    fn defined_points(&self) -> Result<Vec<([i64; D], f64)>> {
        let mut out = Vec::with_capacity(self.defined.len());
        let mut visits = [0; D];
        self.walk(D - 1, 0, [0; D], &mut visits, &mut out)?;
        Ok(out)
    }

    /// Walks line `line` of dimension `d`. `visits` counts the lines walked per dimension: a
    /// valid encoding walks each once, and the count keeps a file whose runs all name the same
    /// lines from costing more than its size.
    fn walk(
        &self,
        d: usize,
        line: usize,
        mut index: [i64; D],
        visits: &mut [usize; D],
        out: &mut Vec<([i64; D], f64)>,
    ) -> Result<()> {
        let level = &self.levels[d];
        let corrupt =
            |what: &str| Error::format(FORMAT, format!("corrupt run-length data: {what}"));
        visits[d] += 1;
        if visits[d] > level.starts.len() {
            return Err(corrupt("lines walked more than once"));
        }
        let runs = level
            .runs(line)
            .ok_or_else(|| corrupt("a line past the start indices"))?;
        let breaks = level
            .line_breaks(line, runs)
            .ok_or_else(|| corrupt("a line past the run breaks"))?;
        for (k, r) in (runs.0..runs.1).enumerate() {
            let Ok(first) = level.run_types[r] else {
                continue;
            };
            let start = if k == 0 { self.min[d] } else { breaks[k - 1] };
            let end = breaks.get(k).map_or(self.max[d], |b| b - 1);
            if start.abs() >= INFINITE || end.abs() >= INFINITE || end < start {
                return Err(corrupt("a defined run reaches an infinite boundary"));
            }
            if start < self.min[d] || end > self.max[d] {
                return Err(corrupt("a defined run lies outside the grid bounds"));
            }
            for (offset, c) in (start..=end).enumerate() {
                index[d] = c;
                let child = first.saturating_add(offset);
                if d > 0 {
                    if child >= self.levels[d - 1].starts.len() {
                        return Err(corrupt("a defined run past the lines it refers to"));
                    }
                    self.walk(d - 1, child, index, visits, out)?;
                } else {
                    let value = *self
                        .defined
                        .get(child)
                        .ok_or_else(|| corrupt("a defined run past the values"))?;
                    if out.len() == self.defined.len() {
                        return Err(corrupt("more defined points than values"));
                    }
                    out.push((index, value));
                }
            }
        }
        Ok(())
    }

    /// The encoding's answer for grid point `index`, `None` outside the grid (or where the
    /// encoding, already walked, would not say).
    fn lookup(&self, index: [i64; D]) -> Option<Point> {
        let mut line = 0;
        for d in (0..D).rev() {
            let c = index[d];
            if c < self.min[d] || c > self.max[d] {
                return None;
            }
            let level = &self.levels[d];
            let runs = level.runs(line)?;
            let breaks = level.line_breaks(line, runs)?;
            let k = breaks.partition_point(|&b| b <= c);
            let start = if k == 0 { self.min[d] } else { breaks[k - 1] };
            match *level.run_types.get(runs.0 + k)? {
                Err(u) => return Some(Point::Undefined(*self.undefined_inside.get(u)?)),
                Ok(first) => {
                    let child = first.checked_add(usize::try_from(c - start).ok()?)?;
                    if d == 0 {
                        return self.defined.get(child).map(|&v| Point::Defined(v));
                    }
                    line = child;
                }
            }
        }
        None
    }

    /// The sparse grid of the defined points: their tiles, φ·Δx where defined, the side of the
    /// undefined runs elsewhere (outside the grid: the side of the nearest grid point).
    /// The domain's grid points: the samples' box.
    fn domain(&self) -> IndexBox {
        let mut domain = IndexBox::ALL;
        for d in 0..D {
            if self.min[d] > -INFINITE {
                domain.lower[d] = self.min[d];
            }
            if self.max[d] < INFINITE {
                domain.upper[d] = self.max[d];
            }
        }
        domain
    }

    /// The tiles of the defined points and of their ghosts beyond mirrored and wrapped sides.
    fn tiles(&self, points: &[([i64; D], f64)]) -> Vec<[i32; D]> {
        let tile = |i: i64| i32::try_from(i.div_euclid(8)).unwrap_or(i32::MAX);
        let mut tiles: Vec<[i32; D]> = points.iter().map(|(i, _)| i.map(tile)).collect();
        if self.beyond.iter().all(|&b| b == Beyond::Side) {
            return tiles;
        }
        for (index, _) in points {
            // every combination of the point's coordinate and its ghosts on each axis
            let options: [Vec<i64>; D] = std::array::from_fn(|d| {
                let mut axis = vec![index[d]];
                axis.extend(ghosts(index[d], self.min[d], self.max[d], self.beyond[d]));
                axis
            });
            if options.iter().all(|o| o.len() == 1) {
                continue;
            }
            let count: usize = options.iter().map(Vec::len).product();
            for combination in 1..count {
                let mut rest = combination;
                let ghost: [i64; D] = std::array::from_fn(|d| {
                    let pick = options[d][rest % options[d].len()];
                    rest /= options[d].len();
                    pick
                });
                tiles.push(ghost.map(tile));
            }
        }
        tiles
    }

    fn into_grid(self, delta: f64, points: &[([i64; D], f64)]) -> Result<SparseGrid<D>> {
        if points.is_empty() {
            return Err(Error::Empty(
                "the ViennaLS level set has no defined points".into(),
            ));
        }
        // the walked points are the defined ones: the values come from them, not from a
        // lookup, which a corrupt encoding (unsorted breaks) can make disagree with the walk
        let values: FxHashMap<[i64; D], f64> = points.iter().copied().collect();
        if values.len() != points.len() {
            return Err(Error::format(
                FORMAT,
                "corrupt run-length data: a grid point is defined twice",
            ));
        }
        if let Some((index, _)) = points
            .iter()
            .find(|(i, _)| i.iter().any(|c| c.abs() >= MAX_INDEX))
        {
            return Err(Error::format(
                FORMAT,
                format!("grid index {index:?} is beyond what curvkit's grids hold"),
            ));
        }
        let tiles = self.tiles(points);
        let largest = points.iter().map(|(_, v)| v.abs()).fold(0.0, f64::max);
        // one spacing past the largest defined |φ|: no background point reads nearer the
        // surface than a defined one
        let background = (largest + 1.0) * delta;
        SparseGrid::from_fn(SVector::zeros(), delta, background, tiles, |index| {
            // mirrored and wrapped into the domain, then clamped to it on the other sides
            let image: [i64; D] =
                std::array::from_fn(|d| image(index[d], self.min[d], self.max[d], self.beyond[d]));
            let clamped = std::array::from_fn(|d| image[d].clamp(self.min[d], self.max[d]));
            // ghosts [`GHOST_LAYERS`] deep hold values; points further out only their side
            let ghost_depth = (0..D)
                .map(|d| {
                    let below = self.min[d].saturating_sub(index[d]);
                    below.max(index[d].saturating_sub(self.max[d]))
                })
                .max()
                .unwrap_or(0);
            if clamped == image && ghost_depth <= GHOST_LAYERS {
                if let Some(&v) = values.get(&image) {
                    return BandValue::Active(v * delta);
                }
            }
            match self.lookup(clamped) {
                Some(Point::Defined(v)) if v < 0.0 => BandValue::Inside,
                Some(Point::Undefined(true)) => BandValue::Inside,
                _ => BandValue::Outside,
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 2D level set by hand: defined points x, y ∈ {−1, 0}, infinite boundaries, Δx = 0.5.
    fn square() -> Vec<u8> {
        let mut b = b"lsDomain\0hrleGrid\0".to_vec();
        b.extend_from_slice(&[1, 1]); // y then x: no bound bytes, infinite
        b.extend_from_slice(&0.5f64.to_le_bytes());
        b.extend_from_slice(b"hrleDomain");
        let header = |b: &mut Vec<u8>, counts: [u32; 3]| {
            b.extend_from_slice(&[1, 4, 1]);
            for c in counts {
                b.extend_from_slice(&c.to_le_bytes());
            }
        };
        // y: one line of runs outside, defined from −1, outside from 1
        header(&mut b, [1, 3, 2]);
        b.extend_from_slice(&[0x10, 0x10, 0, 0xff, 0x01]);
        // x: two lines, each outside, defined from −1, outside from 1
        header(&mut b, [2, 6, 4]);
        b.extend_from_slice(&[3, 0x10, 0x11, 0x01, 0, 2, 0xff, 0x01, 0xff, 0x01]);
        b.extend_from_slice(&4u32.to_le_bytes());
        b.extend_from_slice(&2u32.to_le_bytes());
        for v in [-1.0, 0.25, 0.25, 1.0, f64::MAX, f64::MIN] {
            b.extend_from_slice(&f64::to_le_bytes(v));
        }
        b.extend_from_slice(&2u32.to_le_bytes());
        b.push(0);
        b
    }

    #[test]
    fn a_hand_made_file_reads_with_its_points_and_units() {
        let Ok(Lvst::D2(ls)) = parse_lvst(&square()) else {
            panic!("not read as 2D");
        };
        assert_eq!((ls.defined_points, ls.width), (4, 2));
        assert_eq!(ls.boundaries, [Boundary::Infinite; 2]);
        assert_eq!(ls.grid.probe([-1, -1]), Some(-0.5));
        assert_eq!(ls.grid.probe([0, 0]), Some(0.5));
        assert_eq!(ls.grid.probe([1, 0]), None);
    }

    #[test]
    fn images_mirror_about_the_side_points_and_wrap_by_the_period() {
        // reflective on 0..=10: ViennaHRLE's −k ↦ k and 10 + k ↦ 10 − k
        let mirror = |c| image(c, 0, 10, Beyond::Mirror);
        assert_eq!(
            [mirror(-1), mirror(-3), mirror(0), mirror(11), mirror(10)],
            [1, 3, 0, 9, 10]
        );
        assert_eq!([mirror(21), mirror(-20), mirror(5)], [1, 0, 5]);
        // periodic with stored indices 0..=9 (the file's highest index 10 is 0 again)
        let wrap = |c| image(c, 0, 9, Beyond::Wrap);
        assert_eq!([wrap(10), wrap(-1), wrap(-10), wrap(25)], [0, 9, 0, 5]);
        assert_eq!(image(-7, 0, 9, Beyond::Side), -7);
        // a corrupt file's sides: no panic, nothing mirrored, and far bounds do not overflow
        assert_eq!(image(4, 5, 3, Beyond::Mirror), 4);
        assert_eq!(image(4, 5, 3, Beyond::Wrap), 4);
        assert_eq!(
            image(i64::MAX, i64::MIN, i64::MAX, Beyond::Mirror),
            i64::MAX
        );
        assert_eq!(image(i64::MIN, 0, i64::MAX, Beyond::Wrap), 0);
        // ghosts: one layer beyond each side, none where the point is the side itself
        let g = |c, beyond| ghosts(c, 0, 10, beyond).collect::<Vec<_>>();
        assert_eq!(g(1, Beyond::Mirror), vec![-1]);
        assert_eq!(g(0, Beyond::Mirror), Vec::<i64>::new());
        assert_eq!(g(9, Beyond::Mirror), vec![11]);
        assert_eq!(g(0, Beyond::Wrap), vec![11]);
        assert_eq!(g(10, Beyond::Wrap), vec![-1]);
        assert_eq!(g(5, Beyond::Wrap), Vec::<i64>::new());
        assert_eq!(g(1, Beyond::Side), Vec::<i64>::new());
        assert_eq!(ghosts(4, 5, 3, Beyond::Mirror).count(), 0);
    }

    #[test]
    fn hostile_files_are_one_line_errors() {
        let good = square();
        for end in 0..good.len() {
            let message = parse_lvst(&good[..end]).unwrap_err().to_string();
            assert!(!message.contains('\n'), "{message}");
        }
        let mut wrong = good.clone();
        wrong[0] = b'x';
        assert!(
            parse_lvst(&wrong)
                .unwrap_err()
                .to_string()
                .contains("lsDomain")
        );
        let mut version = good.clone();
        version[8] = 3;
        assert!(
            parse_lvst(&version)
                .unwrap_err()
                .to_string()
                .contains("version 3")
        );
        // run types of y claim 2³² − 1 entries
        let mut lying = good.clone();
        let at = good.windows(10).position(|w| w == b"hrleDomain").unwrap() + 10 + 7;
        lying[at..at + 4].copy_from_slice(&u32::MAX.to_le_bytes());
        assert!(
            parse_lvst(&lying)
                .unwrap_err()
                .to_string()
                .contains("truncated")
        );
        // the first x line's defined run points past the values
        let mut past = good.clone();
        let ids = good.len() - 6 * 8 - 8 - 5 - 4 - 2;
        past[ids] = 9;
        let message = parse_lvst(&past).unwrap_err().to_string();
        assert!(message.contains("corrupt"), "{message}");
    }
}
