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

/// Working memory of one thread: the triangles near the tile, the nearest squared distance
/// and triangle of each point, the flood-fill queue.
struct Scratch {
    near: Vec<u32>,
    best: Vec<f64>,
    triangle: Vec<u32>,
    queue: Vec<u16>,
}

impl Scratch {
    fn new() -> Scratch {
        Scratch {
            near: Vec::new(),
            best: vec![0.0; TILE_POINTS],
            triangle: vec![NONE; TILE_POINTS],
            queue: Vec::with_capacity(TILE_POINTS),
        }
    }
}

/// Local index of point `(x, y, z)` of a tile, x fastest.
#[inline]
fn local_index(x: usize, y: usize, z: usize) -> usize {
    x + TILE * (y + TILE * z)
}

/// Lowers `s.best` and sets `s.triangle` at every point of the tile at `base` that tree
/// triangle `i` is nearer to than the current best.
fn scatter_triangle(
    s: &mut Scratch,
    distance: &MeshDistance,
    lattice: &Lattice,
    base: [i64; 3],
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
    // two lower bounds of the distance to the triangle, the distance to its box and to its
    // plane, reject most points with a few flops: a point is near about 10² triangles' widened
    // boxes but only a few triangles are nearly as near as its nearest
    let n = (b - a).cross(&(c - a));
    let len = n.norm();
    let unit = if len > 0.0 { n / len } else { Vec3::zeros() };
    let box_lo = a.inf(&b).inf(&c);
    let box_hi = a.sup(&b).sup(&c);
    let gap = |v: f64, axis: usize| (box_lo[axis] - v).max(v - box_hi[axis]).max(0.0);
    let w2 = lattice.width * lattice.width;
    let h = lattice.spacing;
    let slab = Slab::new(&unit, &a, (box_lo.x, box_hi.x), lattice);
    for z in lo[2]..=hi[2] {
        let gz = gap(z as f64 * h, 2);
        for y in lo[1]..=hi[1] {
            let gy = gap(y as f64 * h, 1);
            let row = gy * gy + gz * gz;
            if row >= w2 {
                continue;
            }
            let Some((x0, x1)) = slab.span(y as f64 * h, z as f64 * h, w2 - row) else {
                continue;
            };
            for x in x0.max(lo[0])..=x1.min(hi[0]) {
                let l = local_index(
                    (x - base[0]) as usize,
                    (y - base[1]) as usize,
                    (z - base[2]) as usize,
                );
                let p = lattice.point([x, y, z]);
                let gx = gap(p.x, 0);
                let plane = unit.dot(&(p - a));
                if (gx * gx + row).max(plane * plane) >= s.best[l] {
                    continue;
                }
                let d2 = (p - closest_point(p, a, b, c).0).norm_squared();
                if d2 < s.best[l] {
                    s.best[l] = d2;
                    s.triangle[l] = i;
                }
            }
        }
    }
}

/// What [`Slab::span`] needs of one triangle: its x extent, and its plane as x as a function of
/// the offset from the plane (`None` for planes nearly parallel to the x axis).
struct Slab {
    box_x: (f64, f64),
    /// (1/n.x, n.y/n.x, n.z/n.x, a) for the unit normal n through corner a.
    plane: Option<(f64, f64, f64, Vec3)>,
    inverse_spacing: f64,
    width: f64,
}

impl Slab {
    fn new(unit: &Vec3, a: &Vec3, box_x: (f64, f64), lattice: &Lattice) -> Slab {
        Slab {
            box_x,
            plane: (unit.x.abs() > 1e-6).then(|| {
                let inv = 1.0 / unit.x;
                (inv, unit.y * inv, unit.z * inv, *a)
            }),
            inverse_spacing: 1.0 / lattice.spacing,
            width: lattice.width,
        }
    }

    /// The x indices of the row at world `(y, z)` that can be within the band: within
    /// `sqrt(room)` of the x extent (`room` = W²Δx² less the row's squared distance to the box
    /// in y and z) and within W·Δx of the plane. `None` when the span is empty.
    #[inline]
    fn span(&self, y: f64, z: f64, room: f64) -> Option<(i64, i64)> {
        let r = room.sqrt();
        let (mut lo, mut hi) = (self.box_x.0 - r, self.box_x.1 + r);
        if let Some((inv, ky, kz, a)) = self.plane {
            // n·(p − a) = ±W·Δx solved for x
            let centre = a.x - ky * (y - a.y) - kz * (z - a.z);
            let half = (self.width * inv).abs();
            lo = lo.max(centre - half);
            hi = hi.min(centre + half);
        }
        let (x0, x1) = (
            ceil_index(lo * self.inverse_spacing),
            floor_index(hi * self.inverse_spacing),
        );
        (x0 <= x1).then_some((x0, x1))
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
    let near = std::mem::take(&mut s.near);
    for &i in &near {
        scatter_triangle(s, distance, lattice, base, i);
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
    fill_sides(&mut s.queue, band);
}

/// Gives every point outside the band the side of a band point it connects to through
/// face-neighbours in the tile. Exact for W > 1: two face-neighbours on opposite sides have
/// distances summing to at most Δx, so both are in the band, and a band point next to a point
/// outside it has |φ| ≥ (W − 1)·Δx > 0 with that point's sign (φ is 1-Lipschitz).
fn fill_sides(queue: &mut Vec<u16>, band: &mut [BandValue]) {
    queue.clear();
    queue.extend(
        (0..band.len() as u16).filter(|&l| matches!(band[l as usize], BandValue::Active(_))),
    );
    let mut known = [false; TILE_POINTS];
    for &l in queue.iter() {
        known[l as usize] = true;
    }
    let mut head = 0;
    while let Some(&l) = queue.get(head) {
        head += 1;
        let l = l as usize;
        let inside = match band[l] {
            BandValue::Active(v) => v < 0.0,
            BandValue::Inside => true,
            BandValue::Outside => false,
        };
        let (x, y, z) = (l % TILE, (l / TILE) % TILE, l / (TILE * TILE));
        let neighbours = [
            (x > 0).then(|| l - 1),
            (x + 1 < TILE).then(|| l + 1),
            (y > 0).then(|| l - TILE),
            (y + 1 < TILE).then(|| l + TILE),
            (z > 0).then(|| l - TILE * TILE),
            (z + 1 < TILE).then(|| l + TILE * TILE),
        ];
        for m in neighbours.into_iter().flatten() {
            if !known[m] {
                known[m] = true;
                band[m] = if inside {
                    BandValue::Inside
                } else {
                    BandValue::Outside
                };
                queue.push(m as u16);
            }
        }
    }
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
