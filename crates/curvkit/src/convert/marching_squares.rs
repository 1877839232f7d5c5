//! Level set → polylines in 2D: marching squares with the asymptotic decider on saddle cells
//! (Nielson and Hamann 1991), the 2D counterpart of `marching_cubes` (docs/conversions.md).
//!
//! Each cell whose four corners are active contributes the segments of its iso-line, walked
//! with the inside (φ < iso) on the left, so closed curves run counter-clockwise around the
//! material and the outward normal is the tangent turned clockwise. A saddle cell (diagonal
//! corners of one sign) connects its negative corners when the bilinear saddle value is
//! negative. Vertices sit on grid edges, one per crossing edge, and are shared by the segments
//! of both cells around it, so the segments chain into polylines without welding by distance.

use std::collections::BTreeMap;

use rayon::prelude::*;

use super::cube_table::negatives_connect;
use crate::surface::level_set::{BLOCK, Block, Grid, SparseGrid2, TILE};
use crate::{Error, Result, Vec2};

/// A vertex is kept at least this fraction of Δx away from the ends of its edge.
const END_GAP: f64 = 1e-6;

/// Curves as points and index lists.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Polylines {
    /// Vertex positions, each used by one polyline.
    pub points: Vec<Vec2>,
    /// The polylines: open chains first, then closed loops, each group in grid-edge order.
    pub lines: Vec<Polyline>,
}

/// One polyline over [`Polylines::points`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Polyline {
    /// Vertex numbers in walking order (the inside on the left).
    pub vertices: Vec<u32>,
    /// Whether the last vertex connects back to the first. Open polylines end where the band
    /// or the stored tiles end.
    pub closed: bool,
}

/// A grid edge: lower end's grid index and axis.
type EdgeKey = ([i64; 2], u8);

/// The iso-line φ = 0 of a 2D sparse grid as polylines: closed loops around each component,
/// open chains where the band ends. Only cells whose four corners are active contribute.
///
/// Errors: no cell crossing the zero level ([`Error::Empty`]), more than `u32::MAX` vertices.
pub fn marching_squares(grid: &SparseGrid2) -> Result<Polylines> {
    let per_tile: Vec<Vec<(EdgeKey, EdgeKey, [Vec2; 2])>> = (0..grid.tile_count())
        .into_par_iter()
        .map_init(
            || Box::new([0.0; BLOCK * BLOCK * BLOCK]),
            |block, tile| {
                grid.gather(tile, block);
                tile_segments(grid, tile, block)
            },
        )
        .collect();
    let mut next: BTreeMap<EdgeKey, EdgeKey> = BTreeMap::new();
    let mut position: BTreeMap<EdgeKey, Vec2> = BTreeMap::new();
    for (start, end, [p, q]) in per_tile.into_iter().flatten() {
        next.insert(start, end);
        position.insert(start, p);
        position.insert(end, q);
    }
    if next.is_empty() {
        return Err(Error::Empty(
            "no grid cell with all corners in the band crosses the zero level".into(),
        ));
    }
    if position.len() > u32::MAX as usize {
        return Err(Error::InvalidInput(format!(
            "{} curve vertices exceed {}",
            position.len(),
            u32::MAX
        )));
    }
    Ok(chain(&next, &position))
}

/// The segments `(start, end, positions)` of one tile's complete cells.
fn tile_segments(
    grid: &SparseGrid2,
    tile: usize,
    block: &Block,
) -> Vec<(EdgeKey, EdgeKey, [Vec2; 2])> {
    let origin = grid.tile_origin(tile);
    let mut segments = Vec::new();
    for l in 0..TILE * TILE {
        let (x, y) = (l % TILE, l / TILE);
        // corners counter-clockwise: (0,0), (1,0), (1,1), (0,1)
        let ring = [(0, 0), (1, 0), (1, 1), (0, 1)];
        let values = ring.map(|(dx, dy)| block[(x + 1 + dx) + BLOCK * (y + 1 + dy)]);
        if values.iter().any(|v| v.is_nan()) {
            continue;
        }
        let negative = values.map(|v| v < 0.0);
        let crossings = (0..4)
            .filter(|&k| negative[k] != negative[(k + 1) % 4])
            .count();
        let lower = [origin[0] + x as i64, origin[1] + y as i64];
        // the crossing on ring edge k (from corner k to corner k + 1)
        let vertex = |k: usize| -> (EdgeKey, Vec2) {
            let (a, b) = (ring[k], ring[(k + 1) % 4]);
            let (mut va, mut vb) = (values[k], values[(k + 1) % 4]);
            let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
            if a > b {
                std::mem::swap(&mut va, &mut vb);
            }
            // from the lower end, as the cell on the edge's other side computes it
            let t = (va / (va - vb)).clamp(END_GAP, 1.0 - END_GAP);
            let axis = u8::from(lo.1 != hi.1);
            let index = [lower[0] + lo.0 as i64, lower[1] + lo.1 as i64];
            let mut p = grid.world(index);
            p[usize::from(axis)] += t * grid.spacing();
            ((index, axis), p)
        };
        let mut push = |s: usize, e: usize| {
            let ((start, p), (end, q)) = (vertex(s), vertex(e));
            segments.push((start, end, [p, q]));
        };
        if crossings == 2 {
            let s = (0..4).find(|&k| negative[k] && !negative[(k + 1) % 4]);
            let e = (0..4).find(|&k| !negative[k] && negative[(k + 1) % 4]);
            if let (Some(s), Some(e)) = (s, e) {
                push(s, e);
            }
        } else if crossings == 4 {
            // decider in the order (0,0), (1,0), (0,1), (1,1)
            let connect = negatives_connect([values[0], values[1], values[3], values[2]]);
            for k in (0..4).filter(|&k| negative[k] != connect) {
                let (before, after) = ((k + 3) % 4, k);
                if negative[k] {
                    push(after, before);
                } else {
                    push(before, after);
                }
            }
        }
    }
    segments
}

/// Chains segments into polylines: open chains from their free starts first, then loops, each
/// from its smallest edge, so the output does not depend on the thread count.
fn chain(next: &BTreeMap<EdgeKey, EdgeKey>, position: &BTreeMap<EdgeKey, Vec2>) -> Polylines {
    let ends: std::collections::BTreeSet<&EdgeKey> = next.values().collect();
    let mut visited: std::collections::BTreeSet<EdgeKey> = std::collections::BTreeSet::new();
    let mut out = Polylines::default();
    let starts = next
        .keys()
        .filter(|k| !ends.contains(k))
        .chain(next.keys().filter(|k| ends.contains(k)));
    for &start in starts {
        if visited.contains(&start) {
            continue;
        }
        let mut line = Polyline::default();
        let mut at = Some(start);
        while let Some(key) = at {
            if !visited.insert(key) {
                line.closed = key == start;
                break;
            }
            line.vertices.push(out.points.len() as u32);
            out.points
                .push(position.get(&key).copied().unwrap_or_default());
            at = next.get(&key).copied();
        }
        out.lines.push(line);
    }
    out
}
