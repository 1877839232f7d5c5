//! Building a sparse grid straight from a dense volume read slab by slab, so that a dense file
//! becomes the tiles near its surface without ever being a dense grid in memory (peak memory
//! follows the surface, not the volume; docs/performance.md, "Dense input").
//!
//! **Which tiles are kept.** A tile is *on the surface* when the estimators could take a sample
//! in it: it holds values of both signs, a value within Δx of zero (a φ = 0 point, or one of
//! ViennaLS's |φ| ≤ Δx/2 points), or a point whose face neighbour in the next tile has the other
//! sign (a grid edge the surface crosses between two tiles, found from the tiles' face masks).
//! Every tile within one tile of a surface tile is kept, with all its values active: a sample's
//! stencil reads its tile and a one-point halo, so every value it reads is the file's own and the
//! estimate equals the dense grid's up to the `f32` storage of the values. Points past the far
//! edges of the volume are inactive with the side of the nearest point, as in
//! [`SparseGrid::from_dense`]. A finite value too large for `f32` (a far-field marker such as
//! 1e300) is inactive with its sign: a stencil that reads one is flagged incomplete-stencil
//! where the dense grid would compute with the marker.
//!
//! **Window.** Tiles are made one *layer* (8 slices along the storage's slowest axis) at a time,
//! in parallel over the layer's tiles. Whether a tile is on the surface needs the layers beside
//! it; whether it is kept needs the surface tiles of the layers beside it; so three layers of
//! tiles are held at once, besides the slices being read.

use std::collections::VecDeque;

use rayon::prelude::*;

use super::build::{check_coords, key, neighbours};
use super::{Masks, SparseGrid, SparseGrid3};
use crate::surface::level_set::DenseGrid3;
use crate::surface::level_set::dense::check_dims;
use crate::surface::level_set::{MaskCache, TILE, check_origin, check_spacing, tile_len};
use crate::{Error, Result, Vec3};

/// A dense 3D array of φ that can be read in consecutive slices along the axis slowest in its
/// storage: a `.vti` file (z slowest) or a `.npy` array (x slowest in C order).
pub trait DenseSlabs {
    /// Points per grid axis (x, y, z).
    fn dims(&self) -> [usize; 3];
    /// The grid axes (0 = x) of the storage's slowest, middle and fastest axes.
    fn storage_axes(&self) -> [usize; 3];
    /// Fills `out` with the slices `first..first + n` along the slowest axis in storage order
    /// (the fastest axis varying fastest), where `n = out.len() / (points per slice)`.
    fn read_slices(&mut self, first: usize, out: &mut [f64]) -> Result<()>;
}

/// A dense grid in memory, served as VTK stores it (z slowest): the path of dense inputs that
/// are read whole (legacy VTK files) to the same tiles as the files read slab by slab.
impl DenseSlabs for DenseGrid3 {
    fn dims(&self) -> [usize; 3] {
        DenseGrid3::dims(self)
    }

    fn storage_axes(&self) -> [usize; 3] {
        [2, 1, 0]
    }

    fn read_slices(&mut self, first: usize, out: &mut [f64]) -> Result<()> {
        let [nx, ny, _] = DenseGrid3::dims(self);
        let start = first * nx * ny;
        let values = self.values().get(start..start + out.len()).ok_or_else(|| {
            Error::InvalidInput(format!("slices from {first} on are beyond the grid"))
        })?;
        out.copy_from_slice(values);
        Ok(())
    }
}

/// The sign masks of one tile face: bit `u + 8v` for the point at coordinates (u, v) along the
/// other two grid axes, in axis order.
#[derive(Debug, Clone, Copy, Default)]
struct Face {
    active: u64,
    negative: u64,
}

impl Face {
    /// Whether a grid edge between this face and the facing one of the next tile changes sign.
    fn crosses(self, other: Face) -> bool {
        self.active & other.active & (self.negative ^ other.negative) != 0
    }
}

/// What a tile holds, for the surface test.
#[derive(Debug, Clone, Copy, Default)]
struct Summary {
    negative: bool,
    non_negative: bool,
    near_zero: bool,
    /// `faces[g][side]`: the face at the low (0) or high (1) end of grid axis `g`.
    faces: [[Face; 2]; 3],
}

/// One layer of tiles, `middle × fastest` tiles in storage order: its slices as read, and what
/// its tiles hold.
struct Layer {
    index: usize,
    slices: Vec<f64>,
    summaries: Vec<Summary>,
    /// Whether each tile is on the surface, once the layers beside it are known.
    surface: Vec<bool>,
}

/// The shape of the volume in storage order.
#[derive(Debug, Clone, Copy)]
struct Shape {
    /// Points along the slowest, middle and fastest storage axes.
    points: [usize; 3],
    /// Tiles along the same axes.
    tiles: [usize; 3],
    /// Grid axis of each storage axis.
    axes: [usize; 3],
    spacing: f64,
}

impl Shape {
    fn slice_len(&self) -> usize {
        self.points[1] * self.points[2]
    }

    fn layer_tiles(&self) -> usize {
        self.tiles[1] * self.tiles[2]
    }

    /// Grid tile coordinates of the tile at storage tile coordinates `t` (saturating, so that
    /// [`check_coords`] refuses a volume too large for them).
    fn grid_coords(&self, t: [usize; 3]) -> [i32; 3] {
        let mut c = [0i32; 3];
        for (s, &g) in self.axes.iter().enumerate() {
            c[g] = i32::try_from(t[s]).unwrap_or(i32::MAX);
        }
        c
    }
}

impl SparseGrid3 {
    /// The tiles of a dense volume near its surface (see the module documentation), read from
    /// `source` slab by slab. `origin` is the world position of point (0, 0, 0). The estimators
    /// give this grid's samples the values they give the dense grid's, up to `f32` rounding.
    ///
    /// Errors: fewer than 3 points on an axis, a spacing or origin the grids refuse, a value that
    /// is NaN or infinite (naming its grid index), and the source's own read errors.
    pub fn from_slabs(source: &mut dyn DenseSlabs, origin: Vec3, spacing: f64) -> Result<Self> {
        let dims = source.dims();
        check_dims(&dims)?;
        check_spacing(spacing)?;
        check_origin(&origin)?;
        let axes = source.storage_axes();
        if !(0..3).all(|g| axes.contains(&g)) {
            return Err(Error::parameter(
                "storage_axes",
                format!("{axes:?} is not an order of the grid axes 0, 1, 2"),
            ));
        }
        let points = axes.map(|g| dims[g]);
        let shape = Shape {
            points,
            tiles: points.map(|n| n.div_ceil(TILE)),
            axes,
            spacing,
        };
        check_coords(&[shape.grid_coords(shape.tiles)])?;
        let mut kept = Kept::default();
        let mut window: VecDeque<Layer> = VecDeque::with_capacity(4);
        // the slices of layers already taken, reused: a new buffer per layer is a page fault
        // per 4 KiB of it
        let mut spare: Vec<Vec<f64>> = Vec::new();
        for l in 0..shape.tiles[0] + 2 {
            if l < shape.tiles[0] {
                let mut slices = match spare.pop() {
                    Some(slices) => slices,
                    None => slab_buffer(&shape)?,
                };
                let n = TILE.min(points[0] - l * TILE);
                slices.resize(n * shape.slice_len(), 0.0);
                source.read_slices(l * TILE, &mut slices)?;
                window.push_back(layer(&shape, l, slices)?);
            }
            if let Some(at) = position(&window, l.wrapping_sub(1)) {
                let surface = surface_tiles(&shape, &window, at);
                window[at].surface = surface;
            }
            if let Some(at) = position(&window, l.wrapping_sub(2)) {
                kept.take(&shape, &window, at)?;
                spare.push(std::mem::take(&mut window[at].slices));
            }
            // layer l − 3 was taken at step l − 1; it was still needed above for its surface
            while window.front().is_some_and(|f| f.index + 3 <= l) {
                window.pop_front();
            }
        }
        Ok(kept.into_grid(origin, spacing))
    }
}

/// Where layer `index` is in the window.
fn position(window: &VecDeque<Layer>, index: usize) -> Option<usize> {
    window.iter().position(|layer| layer.index == index)
}

/// A buffer for the slices of one layer, an error when it cannot be had.
fn slab_buffer(shape: &Shape) -> Result<Vec<f64>> {
    let mut slices = Vec::new();
    slices
        .try_reserve_exact(TILE * shape.slice_len())
        .map_err(|_| {
            Error::Unsupported(format!(
                "a slab of {TILE} slices of {} points does not fit in memory",
                shape.slice_len()
            ))
        })?;
    Ok(slices)
}

/// Layer `l` from its slices, each tile summarised in parallel.
fn layer(shape: &Shape, l: usize, slices: Vec<f64>) -> Result<Layer> {
    let summaries = (0..shape.layer_tiles())
        .into_par_iter()
        .map_init(
            || vec![0.0f32; tile_len(3)],
            |scratch, t| {
                let tile = [l, t / shape.tiles[2], t % shape.tiles[2]];
                match uniform_summary(shape, tile, &slices) {
                    Some(summary) => Ok(summary),
                    None => fill_tile(shape, tile, &slices, scratch).map(|(_, summary)| summary),
                }
            },
        )
        .collect::<Result<_>>()?;
    Ok(Layer {
        index: l,
        slices,
        summaries,
        surface: Vec::new(),
    })
}

/// The summary of a tile whose values all have one sign, are finite, fit `f32` and are farther
/// than Δx from zero (with a margin for the rounding to `f32`): the most tiles of a volume, told
/// from one pass of comparisons over their values. `None` for any other tile, which
/// [`fill_tile`] summarises point by point.
fn uniform_summary(shape: &Shape, tile: [usize; 3], slices: &[f64]) -> Option<Summary> {
    let [_, nm, nf] = shape.points;
    let count = [0, 1, 2].map(|a| TILE.min(shape.points[a] - tile[a] * TILE));
    // per-lane extremes, so that full rows of 8 compare as vectors; `v · 0` is 0 for a finite
    // value and NaN for NaN and ±∞, so `spoilt` stays 0 only when every value is finite
    let mut lo = [f64::INFINITY; TILE];
    let mut hi = [f64::NEG_INFINITY; TILE];
    let mut smallest = [f64::INFINITY; TILE];
    let mut spoilt = [0.0f64; TILE];
    let mut lane = |x: usize, v: f64| {
        lo[x] = if v < lo[x] { v } else { lo[x] };
        hi[x] = if v > hi[x] { v } else { hi[x] };
        smallest[x] = if v.abs() < smallest[x] {
            v.abs()
        } else {
            smallest[x]
        };
        spoilt[x] += v * 0.0;
    };
    for s in 0..count[0] {
        for m in 0..count[1] {
            let start = (s * nm + tile[1] * TILE + m) * nf + tile[2] * TILE;
            let row = &slices[start..start + count[2]];
            if let Ok(full) = <&[f64; TILE]>::try_from(row) {
                for (x, &v) in full.iter().enumerate() {
                    lane(x, v);
                }
            } else {
                for (x, &v) in row.iter().enumerate() {
                    lane(x, v);
                }
            }
        }
    }
    let nan = spoilt.iter().any(|&d| d != 0.0);
    let lo = lo.iter().fold(f64::INFINITY, |a, &b| a.min(b));
    let hi = hi.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b));
    let smallest = smallest.iter().fold(f64::INFINITY, |a, &b| a.min(b));
    let far = (shape.spacing * (1.0 + 1e-6)).max(1e-30);
    let fits = lo >= -f64::from(f32::MAX) && hi <= f64::from(f32::MAX);
    if nan || !fits || smallest <= far || (lo < 0.0 && hi >= 0.0) {
        return None;
    }
    let negative = hi < 0.0;
    // points per grid axis in the volume, and each face's points
    let mut points = [0; 3];
    for (s, &g) in shape.axes.iter().enumerate() {
        points[g] = count[s];
    }
    let faces = [0, 1, 2].map(|g| {
        let (u, v) = match g {
            0 => (points[1], points[2]),
            1 => (points[0], points[2]),
            _ => (points[0], points[1]),
        };
        let all = (0..v).fold(0u64, |f, row| f | ((1u64 << u) - 1) << (TILE * row));
        let face = Face {
            active: all,
            negative: if negative { all } else { 0 },
        };
        [
            face,
            if points[g] == TILE {
                face
            } else {
                Face::default()
            },
        ]
    });
    Some(Summary {
        negative,
        non_negative: !negative,
        near_zero: false,
        faces,
    })
}

/// Per grid axis of a tile: the offset in the layer's slices of each of its 8 points (clamped to
/// the volume's last point) and whether the point is in the volume.
type AxisSteps = ([usize; TILE], [bool; TILE]);

/// Fills `out` (grid slot order, x fastest) with the tile at storage tile coordinates `tile`,
/// whose layer's slices are `slices`; its masks and summary. One pass over the points sets the
/// values and the words of the masks; the summary and the face masks then come from the words.
fn fill_tile(
    shape: &Shape,
    tile: [usize; 3],
    slices: &[f64],
    out: &mut [f32],
) -> Result<(Masks, Summary)> {
    let [_, nm, nf] = shape.points;
    let storage_stride = [nm * nf, nf, 1];
    // the layer's slices start at the tile's first slice, so its offset along axis 0 is 0
    let start = [0, tile[1] * TILE, tile[2] * TILE];
    let mut steps = [([0; TILE], [false; TILE]); 3];
    let mut base = 0;
    for (s, &g) in shape.axes.iter().enumerate() {
        let first = tile[s] * TILE;
        let last = shape.points[s] - 1 - first;
        base += start[s] * storage_stride[s];
        for i in 0..TILE {
            steps[g].0[i] = i.min(last) * storage_stride[s];
            steps[g].1[i] = i <= last;
        }
    }
    let near = shape.spacing;
    let [(xo, xin), (yo, yin), (zo, zin)] = steps;
    let full = [xin, yin, zin].iter().all(|inside| inside[TILE - 1]);
    if full && shape.axes[2] == 0 {
        if let Some(filled) = fill_full_tile(slices, base, (&yo, &zo), near, out) {
            return Ok(filled);
        }
    }
    let mut masks = Masks::default();
    let (mut near_zero, mut bad) = (false, false);
    for z in 0..TILE {
        for y in 0..TILE {
            let row = base + zo[z] + yo[y];
            let row_in = zin[z] && yin[y];
            let (mut active, mut negative, mut inside) = (0u64, 0u64, 0u64);
            for x in 0..TILE {
                let v = slices[row + xo[x]];
                let in_volume = row_in && xin[x];
                bad |= in_volume && !v.is_finite();
                let stored = v as f32;
                let ok = in_volume && stored.is_finite();
                out[x + TILE * (y + TILE * z)] = if ok { stored } else { f32::NAN };
                active |= u64::from(ok) << x;
                negative |= u64::from(ok && stored < 0.0) << x;
                inside |= u64::from(!ok && v < 0.0) << x;
                near_zero |= ok && f64::from(stored.abs()) <= near;
            }
            masks.active[z] |= active << (TILE * y);
            masks.negative[z] |= negative << (TILE * y);
            masks.inside[z] |= inside << (TILE * y);
        }
    }
    if bad {
        return Err(first_not_finite(shape, tile, slices, &steps));
    }
    Ok((masks, summarise(&masks, near_zero)))
}

/// The summary of a tile from its masks.
fn summarise(masks: &Masks, near_zero: bool) -> Summary {
    Summary {
        negative: masks.negative.iter().any(|&w| w != 0),
        non_negative: masks
            .active
            .iter()
            .zip(&masks.negative)
            .any(|(a, n)| a & !n != 0),
        near_zero,
        faces: [0, 1, 2].map(|g| [0, TILE - 1].map(|at| face(masks, g, at))),
    }
}

/// [`fill_tile`] for a tile wholly inside the volume whose grid x is the storage's fastest
/// axis, so that each row of 8 points is 8 consecutive values (row `(y, z)` at
/// `base + yo[y] + zo[z]`): rows convert and compare as vectors. `None` when a value is not
/// finite or beyond `f32`, which the general path handles.
fn fill_full_tile(
    slices: &[f64],
    base: usize,
    (yo, zo): (&[usize; TILE], &[usize; TILE]),
    near: f64,
    out: &mut [f32],
) -> Option<(Masks, Summary)> {
    let mut masks = Masks::default();
    let mut near_zero = false;
    for z in 0..TILE {
        for y in 0..TILE {
            let start = base + zo[z] + yo[y];
            let row = <&[f64; TILE]>::try_from(&slices[start..start + TILE]).ok()?;
            let target = &mut out[TILE * (y + TILE * z)..][..TILE];
            let (mut negative, mut fits, mut small) = (0u64, true, false);
            for (x, (&v, slot)) in row.iter().zip(target.iter_mut()).enumerate() {
                let stored = v as f32;
                *slot = stored;
                negative |= u64::from(stored < 0.0) << x;
                fits &= stored.abs() <= f32::MAX;
                small |= f64::from(stored.abs()) <= near;
            }
            if !fits {
                return None;
            }
            near_zero |= small;
            masks.negative[z] |= negative << (TILE * y);
        }
    }
    masks.active = [u64::MAX; TILE];
    Some((masks, summarise(&masks, near_zero)))
}

/// Bits 0, 8, …, 56 of `w` as bits 0..8.
fn column_bits(w: u64) -> u64 {
    ((w & 0x0101_0101_0101_0101).wrapping_mul(0x0102_0408_1020_4080)) >> 56
}

/// The face of a tile at coordinate `at` of grid axis `g`, from its mask words (bit `x + 8y` of
/// word `z`): bit `u + 8v` for the point at (u, v) along the other two grid axes.
fn face(masks: &Masks, g: usize, at: usize) -> Face {
    let of = |words: &[u64; TILE]| -> u64 {
        match g {
            0 => (0..TILE).fold(0, |f, z| f | column_bits(words[z] >> at) << (TILE * z)),
            1 => (0..TILE).fold(0, |f, z| {
                f | ((words[z] >> (TILE * at)) & 0xff) << (TILE * z)
            }),
            _ => words[at],
        }
    };
    Face {
        active: of(&masks.active),
        negative: of(&masks.negative),
    }
}

/// The error for the first value of a tile that is not finite (the slow path of [`fill_tile`]).
fn first_not_finite(
    shape: &Shape,
    tile: [usize; 3],
    slices: &[f64],
    steps: &[AxisSteps; 3],
) -> Error {
    let [_, nm, nf] = shape.points;
    for z in 0..TILE {
        for y in 0..TILE {
            for x in 0..TILE {
                let p = [x, y, z];
                if !(0..3).all(|g| steps[g].1[p[g]]) {
                    continue;
                }
                let mut d = [0; 3];
                for (s, &g) in shape.axes.iter().enumerate() {
                    d[s] = p[g];
                }
                let at = [
                    tile[0] * TILE + d[0],
                    tile[1] * TILE + d[1],
                    tile[2] * TILE + d[2],
                ];
                let v = slices[(d[0] * nm + at[1]) * nf + at[2]];
                if !v.is_finite() {
                    return not_finite(shape, at, v);
                }
            }
        }
    }
    Error::InvalidInput("a level-set value is not finite".into())
}

fn not_finite(shape: &Shape, at: [usize; 3], v: f64) -> Error {
    let mut index = [0usize; 3];
    for (s, &g) in shape.axes.iter().enumerate() {
        index[g] = at[s];
    }
    Error::InvalidInput(format!(
        "level-set value at grid index ({}, {}, {}) is {v} (values must be finite)",
        index[0], index[1], index[2]
    ))
}

/// Whether each tile of layer `window[at]` is on the surface, from its summary and those of
/// its six face neighbours (the layers before and after it where the window holds them).
fn surface_tiles(shape: &Shape, window: &VecDeque<Layer>, at: usize) -> Vec<bool> {
    let layer = &window[at];
    let before = position(window, layer.index.wrapping_sub(1)).map(|i| &window[i]);
    let after = position(window, layer.index + 1).map(|i| &window[i]);
    let [_, tm, tf] = shape.tiles;
    (0..shape.layer_tiles())
        .into_par_iter()
        .map(|t| {
            let s = &layer.summaries[t];
            if (s.negative && s.non_negative) || s.near_zero {
                return true;
            }
            let (m, f) = (t / tf, t % tf);
            // the neighbour along storage axis `axis` faces this tile across grid axis axes[axis]
            let across = |other: Option<&Summary>, axis: usize, side: usize| {
                let g = shape.axes[axis];
                other.is_some_and(|o| s.faces[g][side].crosses(o.faces[g][1 - side]))
            };
            across(before.map(|b| &b.summaries[t]), 0, 0)
                || across(after.map(|a| &a.summaries[t]), 0, 1)
                || across(m.checked_sub(1).map(|m| &layer.summaries[m * tf + f]), 1, 0)
                || across((m + 1 < tm).then(|| &layer.summaries[t + tf]), 1, 1)
                || across(f.checked_sub(1).map(|_| &layer.summaries[t - 1]), 2, 0)
                || across((f + 1 < tf).then(|| &layer.summaries[t + 1]), 2, 1)
        })
        .collect()
}

/// The kept tiles so far, in the order they were made; their values one block per layer (a
/// single growing vector was copied at every reallocation).
#[derive(Default)]
struct Kept {
    coords: Vec<[i32; 3]>,
    values: Vec<Vec<f32>>,
    masks: Vec<Masks>,
}

impl Kept {
    /// Keeps the tiles of layer `window[at]` that are within one tile of a surface tile, their
    /// values and masks made from the layer's slices in parallel.
    fn take(&mut self, shape: &Shape, window: &VecDeque<Layer>, at: usize) -> Result<()> {
        let layer = &window[at];
        let beside: Vec<&Layer> = [layer.index.wrapping_sub(1), layer.index, layer.index + 1]
            .into_iter()
            .filter_map(|i| position(window, i).map(|p| &window[p]))
            .collect();
        let [_, tm, tf] = shape.tiles;
        let keep: Vec<usize> = (0..shape.layer_tiles())
            .into_par_iter()
            .filter(|&t| {
                let (m, f) = (t / tf, t % tf);
                let ms = m.saturating_sub(1)..=(m + 1).min(tm - 1);
                beside.iter().any(|other| {
                    ms.clone().any(|m| {
                        let fs = f.saturating_sub(1)..=(f + 1).min(tf - 1);
                        fs.into_iter().any(|f| other.surface[m * tf + f])
                    })
                })
            })
            .collect();
        let len = tile_len(3);
        let mut values = vec![f32::NAN; keep.len() * len];
        let masks = values
            .par_chunks_mut(len)
            .zip(keep.par_iter())
            .map(|(out, &t)| {
                let tile = [layer.index, t / tf, t % tf];
                fill_tile(shape, tile, &layer.slices, out).map(|(masks, _)| masks)
            })
            .collect::<Result<Vec<Masks>>>()?;
        self.masks.extend(masks);
        self.values.push(values);
        self.coords.extend(
            keep.iter()
                .map(|&t| shape.grid_coords([layer.index, t / tf, t % tf])),
        );
        Ok(())
    }

    /// The grid of the kept tiles, in Morton order, its background beyond its largest value.
    fn into_grid(self, origin: Vec3, spacing: f64) -> SparseGrid3 {
        let len = tile_len(3);
        let mut order: Vec<usize> = (0..self.coords.len()).collect();
        order.par_sort_unstable_by_key(|&t| key(&self.coords[t]));
        let coords: Vec<[i32; 3]> = order.iter().map(|&t| self.coords[t]).collect();
        let masks = order.iter().map(|&t| self.masks[t]).collect();
        // the tiles' values where they were made: block b (a layer) holds tiles
        // starts[b]..starts[b + 1]
        let starts: Vec<usize> = self
            .values
            .iter()
            .scan(0, |start, block| {
                let first = *start;
                *start += block.len() / len;
                Some(first)
            })
            .collect();
        let mut values = vec![0.0f32; self.coords.len() * len];
        values
            .par_chunks_mut(len)
            .zip(order.par_iter())
            .for_each(|(out, &t)| {
                let block = starts.partition_point(|&first| first <= t) - 1;
                let i = t - starts[block];
                out.copy_from_slice(&self.values[block][i * len..(i + 1) * len]);
            });
        drop(self.values);
        // NaN (an inactive point) compares false and is passed over; plain loops over chunks
        // compare as vectors, an iterator chain with a filter did not
        let largest = values
            .par_chunks(1 << 16)
            .map(|chunk| {
                chunk
                    .iter()
                    .fold(0.0f32, |m, v| if v.abs() > m { v.abs() } else { m })
            })
            .reduce(|| 0.0, f32::max);
        let neighbours = neighbours(&coords);
        SparseGrid {
            origin,
            spacing,
            background: f64::from(largest) + spacing,
            coords,
            values,
            masks,
            neighbours,
            cache: MaskCache::default(),
        }
    }
}
