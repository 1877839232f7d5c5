//! The narrow band: which tiles to evaluate, and the distances and sides of one tile's points.
//!
//! A point closer than W·Δx to the mesh lies in the box of its nearest triangle widened by
//! W·Δx, so the tiles those widened boxes touch are the only candidates. Each candidate tile
//! asks the hierarchy once for the triangles whose box meets the tile's widened box, then
//! scatters each of them over the tile's points inside its own widened box, keeping the nearest
//! (an exact minimum over every triangle that can be within W·Δx). Points left without a
//! triangle are outside the band; their side is flood-filled inside the tile from the band
//! points, which is exact for W > 1 (see [`fill_sides`]).

use rayon::prelude::*;

use super::bvh::centroid;
use super::triangle::closest_point;
use super::{MeshDistance, MeshLevelSet, MeshLevelSetParams, MeshLevelSetReport, Nearest};
use crate::surface::level_set::{BandValue, SparseGrid3, TILE, spacing_problem};
use crate::surface::mesh::TriMesh;
use crate::{Error, Result, Vec3};

/// Points per tile.
const TILE_POINTS: usize = TILE * TILE * TILE;

/// Most (triangle, tile) pairs the candidate search may list before deduplication: 12 bytes
/// each, so at most 3 GiB; beyond it the band is refused as too fine for the mesh.
pub const MAX_TILE_ENTRIES: u64 = 1 << 28;

/// Most grid points in candidate tiles (8³ per tile): bounds the f32 values and masks of the
/// grid to about 9 GiB, so that a typo in the spacing gives an error instead of exhausting
/// memory.
pub const MAX_CANDIDATE_POINTS: u64 = 1 << 31;

/// Largest |index| (grid points from the origin) a mesh may reach: the sparse grid's tile
/// coordinates stay below 2²⁰ tiles per axis.
const MAX_INDEX: f64 = 8.0e6;

/// No triangle within the band.
const NONE: u32 = u32::MAX;

/// Grid spacing, band half-width and the index range helpers of one conversion.
#[derive(Debug, Clone, Copy)]
struct Lattice {
    spacing: f64,
    /// Band half-width in world units.
    width: f64,
}

impl Lattice {
    /// Indices `i` with `i·Δx` in `[lo − W·Δx, hi + W·Δx]` on one axis (empty when lo > hi).
    #[inline]
    fn index_range(&self, lo: f64, hi: f64) -> (i64, i64) {
        (
            ceil_index((lo - self.width) / self.spacing),
            floor_index((hi + self.width) / self.spacing),
        )
    }

    /// The widened box of a triangle as an inclusive index box per axis.
    fn triangle_range(&self, t: &[Vec3; 3]) -> [(i64, i64); 3] {
        std::array::from_fn(|a| {
            let lo = t[0][a].min(t[1][a]).min(t[2][a]);
            let hi = t[0][a].max(t[1][a]).max(t[2][a]);
            self.index_range(lo, hi)
        })
    }

    fn point(&self, index: [i64; 3]) -> Vec3 {
        Vec3::new(index[0] as f64, index[1] as f64, index[2] as f64) * self.spacing
    }
}

/// The spacing to use: the given one, or the mean edge length.
fn spacing_of(mesh: &TriMesh, given: Option<f64>) -> Result<f64> {
    let spacing = match given {
        Some(s) => s,
        None => {
            let p = mesh.positions();
            let total: f64 = mesh
                .triangles()
                .par_iter()
                .map(|t| {
                    let [a, b, c] = t.map(|v| p[v as usize]);
                    (b - a).norm() + (c - b).norm() + (a - c).norm()
                })
                .sum();
            total / (3 * mesh.face_count()) as f64
        }
    };
    match spacing_problem(spacing) {
        None => Ok(spacing),
        Some(problem) if given.is_some() => Err(Error::parameter("spacing", problem)),
        Some(problem) => Err(Error::InvalidInput(format!(
            "the mean edge length cannot serve as the default spacing: {problem}"
        ))),
    }
}

fn check_band(params: &MeshLevelSetParams, spacing: f64) -> Result<f64> {
    let w = params.band_half_width;
    let width = w * spacing;
    if !(w.is_finite() && w > 1.0 && width.is_finite()) {
        return Err(Error::parameter(
            "band_half_width",
            format!("must be finite and greater than 1 (grid spacings), got {w}"),
        ));
    }
    Ok(width)
}

/// Refuses meshes whose widened bounds reach indices the sparse grid cannot address.
fn check_extent(mesh: &TriMesh, lattice: &Lattice) -> Result<()> {
    let reach = mesh
        .positions()
        .par_iter()
        .map(|p| p.amax())
        .reduce(|| 0.0, f64::max);
    let index = (reach + lattice.width) / lattice.spacing;
    if index < MAX_INDEX {
        Ok(())
    } else {
        Err(Error::parameter(
            "spacing",
            format!(
                "spacing {:e} puts the mesh (coordinates up to {reach:e}) {index:.3e} grid \
                 points from the origin, more than the grid addresses ({MAX_INDEX:e}); use a \
                 coarser spacing",
                lattice.spacing
            ),
        ))
    }
}

fn too_large(what: String) -> Error {
    Error::parameter(
        "spacing",
        format!("{what}; use a coarser spacing or a narrower band"),
    )
}

/// The candidate tiles: those the widened box of some triangle touches, sorted, no repeats.
fn candidate_tiles(distance: &MeshDistance, lattice: &Lattice) -> Result<Vec<[i32; 3]>> {
    let corners = &distance.bvh;
    let triangles = corners.len();
    let tile_range = |i: u32| {
        lattice
            .triangle_range(corners.corners(i))
            .map(|(lo, hi)| (lo.div_euclid(TILE as i64), hi.div_euclid(TILE as i64)))
    };
    let entries: u64 = (0..triangles as u32)
        .into_par_iter()
        .map(|i| {
            tile_range(i)
                .iter()
                .map(|(lo, hi)| (hi - lo + 1).max(0) as u64)
                .product::<u64>()
        })
        .sum();
    if entries > MAX_TILE_ENTRIES {
        return Err(too_large(format!(
            "the band would touch {entries} (triangle, tile) pairs, more than the limit \
             {MAX_TILE_ENTRIES}"
        )));
    }
    // tile coordinates packed in 21 bits each (|tile| < 2²⁰ after `check_extent`): integer
    // keys sort faster than arrays
    let mut keys: Vec<u64> = (0..triangles as u32)
        .into_par_iter()
        .flat_map_iter(|i| {
            let [x, y, z] = tile_range(i);
            (z.0..=z.1).flat_map(move |k| {
                (y.0..=y.1).flat_map(move |j| (x.0..=x.1).map(move |i| pack([i, j, k])))
            })
        })
        .collect();
    keys.par_sort_unstable();
    keys.dedup();
    let tiles: Vec<[i32; 3]> = keys.par_iter().map(|&k| unpack(k)).collect();
    let points = tiles.len() as u64 * TILE_POINTS as u64;
    if points > MAX_CANDIDATE_POINTS {
        return Err(too_large(format!(
            "the band's {} candidate tiles hold {points} grid points, more than the limit \
             {MAX_CANDIDATE_POINTS}",
            tiles.len()
        )));
    }
    Ok(tiles)
}

const PACK_BIAS: i64 = 1 << 20;
const PACK_MASK: u64 = (1 << 21) - 1;

fn pack(t: [i64; 3]) -> u64 {
    t.iter().enumerate().fold(0, |k, (a, &c)| {
        k | ((c + PACK_BIAS) as u64 & PACK_MASK) << (21 * a)
    })
}

fn unpack(k: u64) -> [i32; 3] {
    std::array::from_fn(|a| (((k >> (21 * a)) & PACK_MASK) as i64 - PACK_BIAS) as i32)
}

/// Working memory of one thread: the triangles near the tile and their sort keys, the nearest
/// squared distance and triangle of each point.
struct Scratch {
    near: Vec<u32>,
    keys: Vec<u64>,
    best: Vec<f64>,
    triangle: Vec<u32>,
}

impl Scratch {
    fn new() -> Scratch {
        Scratch {
            near: Vec::new(),
            keys: Vec::new(),
            best: vec![0.0; TILE_POINTS],
            triangle: vec![NONE; TILE_POINTS],
        }
    }
}

/// Local index of point `(x, y, z)` of a tile, x fastest.
#[inline]
fn local_index(x: usize, y: usize, z: usize) -> usize {
    x + TILE * (y + TILE * z)
}

/// A plane `normal·p + offset`, with `slack` ≥ 0 covering how far the triangle's own corners
/// stray to the far side of it in floating point.
#[derive(Debug, Clone, Copy, Default)]
struct Plane {
    normal: Vec3,
    offset: f64,
    slack: f64,
}

impl Plane {
    /// The plane through `origin` with unit normal `normal`, its slack the largest of
    /// `reach(normal·(v − origin))` over the corners.
    fn new(normal: Vec3, origin: &Vec3, corners: &[Vec3; 3], reach: fn(f64) -> f64) -> Plane {
        let offset = -normal.dot(origin);
        let slack = corners
            .iter()
            .map(|v| reach(normal.dot(v) + offset))
            .fold(0.0, f64::max);
        Plane {
            normal,
            offset,
            slack,
        }
    }

    /// `offset` plus the y and z terms of the plane at a grid row: the x term is added per point.
    #[inline]
    fn at_row(&self, y: f64, z: f64) -> f64 {
        self.normal.y * y + self.normal.z * z + self.offset
    }
}

/// Lower bounds of the distance from a point to one triangle that cost a few flops, for
/// rejecting most candidate points before the exact distance.
///
/// Two bounds, the larger one used: the distance to the triangle's box, and the distance to the
/// infinite prism over the triangle, `√(s² + e²)`, where `s` is the distance to the triangle's
/// plane and `e` the largest distance outside its three edge lines, measured in the plane
/// (each edge's outward unit normal `(v₁ − v₀) × n̂` is orthogonal to `n̂`, so the projection
/// need not be formed). The prism bound is the exact distance wherever the closest point lies
/// on the face or an edge, and below it near a corner, since the triangle lies inside each edge's
/// half-plane. Each plane's slack makes the bound hold in floating point, also for slivers
/// whose computed normal is inaccurate; a triangle without a normal keeps the box bound alone.
#[derive(Debug, Clone, Copy)]
struct Bounds {
    box_lo: Vec3,
    box_hi: Vec3,
    face: Plane,
    edges: [Plane; 3],
}

impl Bounds {
    fn new(corners: &[Vec3; 3]) -> Bounds {
        let [a, b, c] = *corners;
        let normal = (b - a).cross(&(c - a));
        let len = normal.norm();
        let (face, edges) = if len > 0.0 && len.is_finite() {
            let unit = normal / len;
            let face = Plane::new(unit, &a, corners, f64::abs);
            let edges = std::array::from_fn(|k| {
                let (from, to) = (corners[k], corners[(k + 1) % 3]);
                let outward = (to - from).cross(&unit);
                let length = outward.norm();
                if length > 0.0 && length.is_finite() {
                    Plane::new(outward / length, &from, corners, |v| v.max(0.0))
                } else {
                    Plane::default()
                }
            });
            (face, edges)
        } else {
            (Plane::default(), [Plane::default(); 3])
        };
        Bounds {
            box_lo: a.inf(&b).inf(&c),
            box_hi: a.sup(&b).sup(&c),
            face,
            edges,
        }
    }

    /// The distance from `v` to `[lo, hi]` on one axis.
    #[inline]
    fn gap(v: f64, lo: f64, hi: f64) -> f64 {
        larger(larger(lo - v, v - hi), 0.0)
    }

    /// The squared lower bound at the points `(xs[i], y, z)` of one tile row, `row` being the
    /// squared box distance in y and z.
    #[inline]
    fn row(&self, xs: &[f64; TILE], y: f64, z: f64, row: f64) -> [f64; TILE] {
        let face = self.face.at_row(y, z);
        let edges = self.edges.map(|e| e.at_row(y, z));
        std::array::from_fn(|i| {
            let x = xs[i];
            let gx = Bounds::gap(x, self.box_lo.x, self.box_hi.x);
            let s = larger((face + self.face.normal.x * x).abs() - self.face.slack, 0.0);
            let e = (0..3).fold(0.0, |e, k| {
                let edge = &self.edges[k];
                larger(e, edges[k] + edge.normal.x * x - edge.slack)
            });
            larger(gx * gx + row, s * s + e * e)
        })
    }
}

/// `max(a, b)` for values known not to be NaN: a plain comparison, which vectorises where
/// `f64::max`'s NaN handling costs extra instructions.
#[inline]
fn larger(a: f64, b: f64) -> f64 {
    if a > b { a } else { b }
}

/// Lowers `s.best` and sets `s.triangle` at every point of the tile at `base` that tree
/// triangle `i` is nearer to than the current best.
///
/// The tile is walked row by row (x fastest) over the triangle's widened box; each row's eight
/// lower bounds are computed together (branch-free, so they vectorise) and only the points
/// whose bound is below their current best get the exact distance. A point is within the
/// widened boxes of about 10² triangles, but only a few are nearly as near as its nearest.
fn scatter_triangle(
    s: &mut Scratch,
    distance: &MeshDistance,
    lattice: &Lattice,
    base: [i64; 3],
    xs: &[f64; TILE],
    i: u32,
) {
    let t = distance.bvh.corners(i);
    let range = lattice.triangle_range(t);
    let lo: [i64; 3] = std::array::from_fn(|a| range[a].0.max(base[a]));
    let hi: [i64; 3] = std::array::from_fn(|a| range[a].1.min(base[a] + TILE as i64 - 1));
    if (0..3).any(|a| lo[a] > hi[a]) {
        return;
    }
    let [a, b, c] = *t;
    let bounds = Bounds::new(t);
    let w2 = lattice.width * lattice.width;
    let h = lattice.spacing;
    for z in lo[2]..=hi[2] {
        let pz = z as f64 * h;
        let gz = Bounds::gap(pz, bounds.box_lo.z, bounds.box_hi.z);
        for y in lo[1]..=hi[1] {
            let py = y as f64 * h;
            let gy = Bounds::gap(py, bounds.box_lo.y, bounds.box_hi.y);
            let row = gy * gy + gz * gz;
            if row >= w2 {
                continue;
            }
            let first = local_index(0, (y - base[1]) as usize, (z - base[2]) as usize);
            let best = &mut s.best[first..first + TILE];
            let bound = bounds.row(xs, py, pz, row);
            // points outside the widened box in x have bounds ≥ W²Δx² ≥ their best
            let mut candidates =
                (0..TILE).fold(0u32, |m, k| m | u32::from(bound[k] < best[k]) << k);
            while candidates != 0 {
                let k = candidates.trailing_zeros() as usize;
                candidates &= candidates - 1;
                let p = Vec3::new(xs[k], py, pz);
                let d2 = (p - closest_point(p, a, b, c).0).norm_squared();
                if d2 < best[k] {
                    best[k] = d2;
                    s.triangle[first + k] = i;
                }
            }
        }
    }
}

/// ⌈v⌉ as an index, inlined (`f64::ceil` is a library call on baseline x86-64); `v` is within
/// the grid's index range, checked before.
#[inline]
fn ceil_index(v: f64) -> i64 {
    let t = v as i64;
    t + i64::from((t as f64) < v)
}

/// ⌊v⌋ as an index; see [`ceil_index`].
#[inline]
fn floor_index(v: f64) -> i64 {
    let t = v as i64;
    t - i64::from((t as f64) > v)
}

/// Orders the tree triangles `near` by the distance of their centroids from `centre`, so that
/// the tile's points meet their nearest triangles early and the bounds reject more of the
/// rest (a fifth fewer exact distances on an icosphere). The order changes neither a point's
/// distance (equally near triangles give the same one) nor its side: the pseudo-normal at any
/// closest point of a closed mesh gives the true side (Bærentzen and Aanæs 2005), and the
/// winding number does not depend on the triangle.
fn nearest_first(near: &mut Vec<u32>, keys: &mut Vec<u64>, distance: &MeshDistance, centre: Vec3) {
    keys.clear();
    keys.extend(near.iter().map(|&i| {
        let d2 = (centroid(distance.bvh.corners(i)) - centre).norm_squared() as f32;
        // non-negative floats order as their bits: the key sorts by distance, then index
        (d2.to_bits() as u64) << 32 | i as u64
    }));
    keys.sort_unstable();
    near.clear();
    near.extend(keys.iter().map(|&k| k as u32));
}

/// Fills one candidate tile: distances and signs of its band points, sides of the others.
fn fill_tile(
    s: &mut Scratch,
    distance: &MeshDistance,
    lattice: &Lattice,
    c: &[i32; 3],
    band: &mut [BandValue],
) {
    let base = c.map(|t| t as i64 * TILE as i64);
    let lo = lattice.point(base).map(|v| v - lattice.width);
    let hi = lattice
        .point(base.map(|b| b + TILE as i64 - 1))
        .map(|v| v + lattice.width);
    s.near.clear();
    distance
        .bvh
        .overlapping(&lo.into(), &hi.into(), &mut s.near);
    s.best.fill(lattice.width * lattice.width);
    s.triangle.fill(NONE);
    let xs: [f64; TILE] = std::array::from_fn(|k| (base[0] + k as i64) as f64 * lattice.spacing);
    nearest_first(&mut s.near, &mut s.keys, distance, (lo + hi) * 0.5);
    let near = std::mem::take(&mut s.near);
    for &i in &near {
        scatter_triangle(s, distance, lattice, base, &xs, i);
    }
    s.near = near;
    for (l, value) in band.iter_mut().enumerate() {
        let i = s.triangle[l];
        if i == NONE {
            continue;
        }
        let index = [
            base[0] + (l % TILE) as i64,
            base[1] + ((l / TILE) % TILE) as i64,
            base[2] + (l / (TILE * TILE)) as i64,
        ];
        let p = lattice.point(index);
        let [a, b, c] = *distance.bvh.corners(i);
        let (point, feature) = closest_point(p, a, b, c);
        let nearest = Nearest {
            face: distance.bvh.face(i),
            distance_squared: s.best[l],
            point,
            feature,
        };
        *value = BandValue::Active(distance.side(p, &nearest) * s.best[l].sqrt());
    }
    fill_sides(band);
}

/// Gives every point outside the band the side of a band point it connects to through
/// face-neighbours in the tile. Exact for W > 1: two face-neighbours on opposite sides have
/// distances summing to at most Δx, so both are in the band, and a band point next to a point
/// outside it has |φ| ≥ (W − 1)·Δx > 0 with that point's sign (φ is 1-Lipschitz). So every
/// connected set of points outside the band has one side: the inside is found by flooding it
/// from the negative band points, and every other point is outside.
///
/// The flood runs on bit sets, one 64-bit word per z slice of the tile (bit `x + 8y`, the
/// layout of the sparse grid's masks): a step to all six neighbours is a few shifts per word.
fn fill_sides(band: &mut [BandValue]) {
    const _: () = assert!(TILE * TILE == 64 && TILE_POINTS == 64 * TILE);
    let mut active = [0u64; TILE];
    let mut inside = [0u64; TILE];
    for (l, value) in band.iter().enumerate() {
        if let BandValue::Active(v) = value {
            active[l / 64] |= 1 << (l % 64);
            if *v < 0.0 {
                inside[l / 64] |= 1 << (l % 64);
            }
        }
    }
    loop {
        let grown: [u64; TILE] = std::array::from_fn(|z| {
            let step = face_neighbours(&inside, z);
            inside[z] | (step & !active[z])
        });
        if grown == inside {
            break;
        }
        inside = grown;
    }
    for (l, value) in band.iter_mut().enumerate() {
        if !matches!(value, BandValue::Active(_)) {
            *value = if inside[l / 64] >> (l % 64) & 1 == 1 {
                BandValue::Inside
            } else {
                BandValue::Outside
            };
        }
    }
}

/// The points of z slice `z` that have a face-neighbour in `set` (bit `x + 8y` of word `z`).
#[inline]
fn face_neighbours(set: &[u64; TILE], z: usize) -> u64 {
    /// Bits with x > 0, and with x < 7: where a shift along x lands without wrapping rows.
    const NOT_FIRST_X: u64 = 0xFEFE_FEFE_FEFE_FEFE;
    const NOT_LAST_X: u64 = 0x7F7F_7F7F_7F7F_7F7F;
    let w = set[z];
    let below = if z > 0 { set[z - 1] } else { 0 };
    let above = if z + 1 < TILE { set[z + 1] } else { 0 };
    ((w << 1) & NOT_FIRST_X) | ((w >> 1) & NOT_LAST_X) | (w << TILE) | (w >> TILE) | below | above
}

/// Converts a closed, oriented triangle mesh to a narrow-band signed distance on a sparse grid
/// (grid index 0 at the world origin, so grids of one spacing line up whatever they were built
/// from). Band points hold the exact distance to the mesh, rounded to `f32`, negative inside;
/// the points of stored tiles outside the band read ±W·Δx with their side; points outside every
/// stored tile carry no side (as for every sparse grid: [`SparseGrid3::to_dense`] fills it in).
///
/// Errors: a spacing or band width out of range ([`Error::InvalidParameter`]); a band needing
/// more than [`MAX_TILE_ENTRIES`] pairs or [`MAX_CANDIDATE_POINTS`] points; a mesh that is not a
/// closed, consistently oriented manifold under [`SignPolicy::RequireClosed`]
/// ([`Error::InvalidInput`]).
///
/// [`SignPolicy::RequireClosed`]: super::SignPolicy::RequireClosed
pub fn mesh_to_level_set(mesh: &TriMesh, params: &MeshLevelSetParams) -> Result<MeshLevelSet> {
    let spacing = spacing_of(mesh, params.spacing)?;
    let width = check_band(params, spacing)?;
    let lattice = Lattice { spacing, width };
    check_extent(mesh, &lattice)?;
    let distance = MeshDistance::new(mesh, params.sign)?;
    let candidates = candidate_tiles(&distance, &lattice)?;
    let candidate_tiles = candidates.len();
    let grid = SparseGrid3::from_tile_fn(
        Vec3::zeros(),
        spacing,
        width,
        candidates,
        Scratch::new,
        |s, c, band| fill_tile(s, &distance, &lattice, c, band),
    )?;
    let report = MeshLevelSetReport {
        spacing,
        band_points: grid.active_count(),
        tiles: grid.tile_count(),
        candidate_tiles,
        sign: distance.sign_method(),
        warnings: distance.warnings,
    };
    Ok(MeshLevelSet { grid, report })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small deterministic generator (xorshift64*), uniform in [−1, 1).
    struct Noise(u64);

    impl Noise {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            let bits = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11;
            bits as f64 / (1u64 << 52) as f64 - 1.0
        }

        fn point(&mut self, scale: f64) -> Vec3 {
            Vec3::new(self.next(), self.next(), self.next()) * scale
        }
    }

    /// Triangles of every shape the bounds must survive: ordinary ones, slivers whose third
    /// corner sits 10⁻⁴ to 10⁻¹⁸ of their length off the line of the others (where the computed
    /// normal is inaccurate), and corners that are collinear or coincide.
    fn triangles(noise: &mut Noise) -> Vec<[Vec3; 3]> {
        let mut out = Vec::new();
        for _ in 0..200 {
            let (a, b) = (noise.point(1.0), noise.point(1.0));
            out.push([a, b, noise.point(1.0)]);
            for exponent in [4, 8, 12, 15, 16, 17, 18] {
                let t = 0.5 * (noise.next() + 1.0);
                let off = noise.point(10f64.powi(-exponent) * (b - a).norm());
                out.push([a, b, a + (b - a) * t + off]);
            }
            out.push([a, b, a + (b - a) * 0.3]);
            out.push([a, a, b]);
            out.push([a, a, a]);
        }
        out
    }

    #[test]
    fn row_bounds_never_exceed_the_exact_distance() {
        let mut noise = Noise(0x9E37_79B9_7F4A_7C15);
        let mut tight = 0usize;
        let mut total = 0usize;
        for t in triangles(&mut noise) {
            let bounds = Bounds::new(&t);
            for _ in 0..20 {
                let spacing = 10f64.powi(-(noise.next().abs() * 3.0) as i32) * 0.2;
                let start = noise.point(1.5);
                let xs: [f64; TILE] = std::array::from_fn(|k| start.x + k as f64 * spacing);
                let gy = Bounds::gap(start.y, bounds.box_lo.y, bounds.box_hi.y);
                let gz = Bounds::gap(start.z, bounds.box_lo.z, bounds.box_hi.z);
                let row = bounds.row(&xs, start.y, start.z, gy * gy + gz * gz);
                for (k, &bound) in row.iter().enumerate() {
                    let p = Vec3::new(xs[k], start.y, start.z);
                    let exact = (p - closest_point(p, t[0], t[1], t[2]).0).norm_squared();
                    assert!(
                        bound <= exact * (1.0 + 1e-12) + 1e-300,
                        "bound {bound:e} above the exact {exact:e} at {p:?} for {t:?}"
                    );
                    total += 1;
                    tight += usize::from(bound >= exact * (1.0 - 1e-9));
                }
            }
        }
        // the prism bound is exact over the face and edge regions: a bound that was always
        // zero would pass the check above
        assert!(tight * 4 > total, "{tight} of {total} bounds exact");
    }

    /// A tile crossed by a sphere of radius 3 (in points) about its centre: the points within
    /// 1.2 of it are band points with the sign of `r − 3`.
    fn shell_tile(centre: [f64; 3]) -> (Vec<BandValue>, Vec<f64>) {
        let radius: Vec<f64> = (0..TILE_POINTS)
            .map(|l| {
                let p = [l % TILE, (l / TILE) % TILE, l / (TILE * TILE)];
                (0..3)
                    .map(|a| (p[a] as f64 - centre[a]).powi(2))
                    .sum::<f64>()
                    .sqrt()
                    - 3.0
            })
            .collect();
        let band = radius
            .iter()
            .map(|&d| {
                if d.abs() < 1.2 {
                    BandValue::Active(d)
                } else {
                    BandValue::Outside
                }
            })
            .collect();
        (band, radius)
    }

    #[test]
    fn sides_outside_the_band_follow_the_shell() {
        // centred, and pushed against a corner so the shell leaves the tile
        for centre in [[3.5, 3.5, 3.5], [1.0, 6.0, 0.5], [7.0, 7.0, 7.0]] {
            let (mut band, radius) = shell_tile(centre);
            fill_sides(&mut band);
            for (l, (value, &d)) in band.iter().zip(&radius).enumerate() {
                let expected = match d {
                    d if d.abs() < 1.2 => BandValue::Active(d),
                    d if d < 0.0 => BandValue::Inside,
                    _ => BandValue::Outside,
                };
                assert_eq!(*value, expected, "point {l} at centre {centre:?}");
            }
        }
    }

    #[test]
    fn band_points_wall_the_flood_in() {
        // slice z = 1 is a wall of positive band points; one negative band point in slice 4
        let slice = |l: usize| l / (TILE * TILE);
        let mut band: Vec<BandValue> = (0..TILE_POINTS)
            .map(|l| match slice(l) {
                1 => BandValue::Active(0.5),
                _ => BandValue::Outside,
            })
            .collect();
        band[4 * TILE * TILE + 9] = BandValue::Active(-0.5);
        fill_sides(&mut band);
        for (l, value) in band.iter().enumerate() {
            let expected = match slice(l) {
                _ if l == 4 * TILE * TILE + 9 => BandValue::Active(-0.5),
                0 => BandValue::Outside,
                1 => BandValue::Active(0.5),
                _ => BandValue::Inside,
            };
            assert_eq!(*value, expected, "point {l}");
        }
    }
}
