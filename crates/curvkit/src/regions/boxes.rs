//! Refinement boxes: tagged cells clustered by the Berger–Rigoutsos algorithm (M. Berger and
//! I. Rigoutsos, "An algorithm for point clustering and grid generation", IEEE Transactions on
//! Systems, Man, and Cybernetics 21(5), 1278–1286, 1991), the way AMReX does it: tags coarsened
//! by `blocking_factor / ratio`, clustered, and refined back so that every box's corner and size
//! on the refined level are multiples of the blocking factor.
//!
//! Tags travel as runs along x (`Run`): the margin dilates them axis by axis (a cube dilation is
//! the product of three interval dilations), and the coarse tags with their base-cell counts come
//! from the runs, so the work follows the number of runs, not the number of cells.

use std::ops::Range;

use rayon::prelude::*;

use super::{Geometry, IndexSource, IndexSpace, RefinementBox, RegionId, RegionParams};
use crate::{Error, Result};

/// An axis-aligned box of cells, bounds inclusive.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct IndexBox {
    /// Lowest cell index in each axis.
    pub lower: [i64; 3],
    /// Highest cell index in each axis (inclusive).
    pub upper: [i64; 3],
}

impl IndexBox {
    /// Cells per axis.
    pub fn size(&self) -> [u64; 3] {
        [0, 1, 2].map(|a| (self.upper[a] as i128 - self.lower[a] as i128 + 1) as u64)
    }

    /// Number of cells (saturating).
    pub fn volume(&self) -> u64 {
        self.size().iter().fold(1u64, |v, &s| v.saturating_mul(s))
    }

    /// True when `cell` lies in the box.
    pub fn contains(&self, cell: [i64; 3]) -> bool {
        (0..3).all(|a| self.lower[a] <= cell[a] && cell[a] <= self.upper[a])
    }

    /// True when the boxes share a cell.
    pub fn intersects(&self, other: &IndexBox) -> bool {
        (0..3).all(|a| self.lower[a] <= other.upper[a] && other.lower[a] <= self.upper[a])
    }
}

/// Clusters `cells` (tagged cell indices; duplicates allowed; `k = 0` for all cells clusters in
/// 2D) into disjoint boxes by the Berger–Rigoutsos algorithm (Berger & Rigoutsos, IEEE Trans.
/// Syst. Man Cybern. 21(5), 1991): a box is accepted when its fraction of tagged cells is at
/// least `efficiency` and no side exceeds `max_size` cells; otherwise it is cut at a hole of its
/// signatures (the tag counts per plane), else at the strongest inflection of a signature (the
/// largest jump of its second difference between neighbouring planes of opposite sign), else in
/// the middle of its longest side (at a multiple of `max_size` when it is too long), and each
/// part shrinks to the bounding box of its tags. Every tag ends in exactly one box. Boxes come
/// sorted by lower corner.
pub fn cluster_cells(cells: &[[i64; 3]], efficiency: f64, max_size: u32) -> Result<Vec<IndexBox>> {
    if !(efficiency > 0.0 && efficiency <= 1.0) {
        return Err(Error::parameter(
            "efficiency",
            format!("must be in (0, 1], got {efficiency}"),
        ));
    }
    if max_size == 0 {
        return Err(Error::parameter("max_size", "must be at least 1"));
    }
    let mut cells = cells.to_vec();
    cells.par_sort_unstable();
    cells.dedup();
    let mut tags: Vec<Tag> = cells
        .into_iter()
        .map(|cell| Tag { cell, weight: 1 })
        .collect();
    let mut boxes: Vec<IndexBox> = cluster(&mut tags, efficiency, i64::from(max_size))
        .into_iter()
        .map(|(b, _)| b)
        .collect();
    boxes.sort_unstable();
    Ok(boxes)
}

/// A tagged cell of the clustering level and the number of base-level tagged cells it holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
struct Tag {
    cell: [i64; 3],
    weight: u64,
}

/// Berger–Rigoutsos on `tags` (distinct cells): the accepted boxes, each with the range of
/// `tags` it holds (the tags are reordered so that every box's tags are contiguous).
fn cluster(tags: &mut [Tag], efficiency: f64, max_side: i64) -> Vec<(IndexBox, Range<usize>)> {
    let mut accepted = Vec::new();
    let mut stack: Vec<Range<usize>> = Vec::new();
    if !tags.is_empty() {
        stack.push(0..tags.len());
    }
    let mut signature: Vec<u64> = Vec::new();
    let mut laplacian: Vec<i64> = Vec::new();
    let mut coordinates: Vec<i64> = Vec::new();
    while let Some(range) = stack.pop() {
        let part = &mut tags[range.clone()];
        let bounds = bounding_box(part);
        let size = bounds.size();
        let count = part.len() as f64;
        let volume = size.iter().map(|&s| s as f64).product::<f64>();
        let small = size.iter().all(|&s| s as i128 <= max_side as i128);
        if small && count >= efficiency * volume * (1.0 - 1e-12) {
            accepted.push((bounds, range));
            continue;
        }
        // axes from the longest down (ties: lower axis first)
        let mut axes = [0usize, 1, 2];
        axes.sort_by_key(|&a| std::cmp::Reverse(size[a]));
        let cut = hole(part, &bounds, &axes, &mut signature, &mut coordinates)
            .or_else(|| inflection(part, &bounds, &axes, &mut signature, &mut laplacian))
            .unwrap_or_else(|| bisection(&bounds, axes[0], max_side));
        let (axis, last_left) = cut;
        let middle = partition(part, |t| t.cell[axis] <= last_left);
        debug_assert!(
            middle > 0 && middle < part.len(),
            "a cut leaves tags on both sides"
        );
        let split = range.start + middle;
        stack.push(split..range.end);
        stack.push(range.start..split);
    }
    accepted
}

fn bounding_box(tags: &[Tag]) -> IndexBox {
    let mut lower = [i64::MAX; 3];
    let mut upper = [i64::MIN; 3];
    for t in tags {
        for a in 0..3 {
            lower[a] = lower[a].min(t.cell[a]);
            upper[a] = upper[a].max(t.cell[a]);
        }
    }
    IndexBox { lower, upper }
}

/// Signatures longer than this many times the tags (plus a constant) are not built densely:
/// such an axis surely has holes, found by sorting the coordinates instead.
fn dense(side: u64, count: usize) -> bool {
    side <= 4 * count as u64 + 64
}

/// The tag count of every plane of `axis` across the box.
fn fill_signature(tags: &[Tag], bounds: &IndexBox, axis: usize, signature: &mut Vec<u64>) {
    let side = bounds.size()[axis] as usize;
    signature.clear();
    signature.resize(side, 0);
    for t in tags {
        signature[(t.cell[axis] - bounds.lower[axis]) as usize] += 1;
    }
}

/// A cut at an empty plane: on the longest axis that has one, the empty plane nearest the
/// middle. Returns `(axis, last coordinate of the left part)`.
fn hole(
    tags: &[Tag],
    bounds: &IndexBox,
    axes: &[usize; 3],
    signature: &mut Vec<u64>,
    coordinates: &mut Vec<i64>,
) -> Option<(usize, i64)> {
    let size = bounds.size();
    for &axis in axes {
        if size[axis] < 3 {
            continue;
        }
        let lo = bounds.lower[axis] as i128;
        let middle2 = 2 * lo + size[axis] as i128 - 1; // twice the middle coordinate
        let closer = |best: Option<(i128, i64)>, empty: i64| {
            let distance = (2 * empty as i128 - middle2).abs();
            match best {
                Some((d, _)) if d <= distance => best,
                _ => Some((distance, empty)),
            }
        };
        let mut best: Option<(i128, i64)> = None;
        if dense(size[axis], tags.len()) {
            fill_signature(tags, bounds, axis, signature);
            for (x, &s) in signature.iter().enumerate() {
                if s == 0 {
                    best = closer(best, bounds.lower[axis] + x as i64);
                }
            }
        } else {
            coordinates.clear();
            coordinates.extend(tags.iter().map(|t| t.cell[axis]));
            coordinates.sort_unstable();
            coordinates.dedup();
            for w in coordinates.windows(2) {
                if w[1] - w[0] > 1 {
                    // the empty planes w[0] + 1 ..= w[1] − 1: the one nearest the middle
                    let m = (middle2 / 2).clamp(w[0] as i128 + 1, w[1] as i128 - 1) as i64;
                    best = closer(best, m);
                }
            }
        }
        if let Some((_, empty)) = best {
            return Some((axis, empty - 1));
        }
    }
    None
}

/// A cut at the strongest inflection of a signature: where the second difference changes sign
/// between neighbouring planes, the largest jump; ties go to the cut nearer the middle, then to
/// the longer axis. Returns `(axis, last coordinate of the left part)`.
fn inflection(
    tags: &[Tag],
    bounds: &IndexBox,
    axes: &[usize; 3],
    signature: &mut Vec<u64>,
    laplacian: &mut Vec<i64>,
) -> Option<(usize, i64)> {
    let size = bounds.size();
    // (strength, −distance from the middle, −rank of the axis) → the largest wins
    type Best = Option<((i64, i128, i64), (usize, i64))>;
    let mut best: Best = None;
    for (rank, &axis) in axes.iter().enumerate() {
        let side = size[axis] as usize;
        if side < 4 || !dense(size[axis], tags.len()) {
            continue;
        }
        fill_signature(tags, bounds, axis, signature);
        laplacian.clear();
        laplacian.push(0);
        laplacian.extend(
            signature
                .windows(3)
                .map(|w| w[0] as i64 - 2 * w[1] as i64 + w[2] as i64),
        );
        // laplacian[x] is the second difference at plane x, for x in 1..side − 1
        for x in 1..side - 2 {
            let (a, b) = (laplacian[x], laplacian[x + 1]);
            if (a < 0 && b > 0) || (a > 0 && b < 0) {
                let strength = (b - a).abs();
                let middle2 = side as i128 - 1;
                let key = (
                    strength,
                    -(2 * x as i128 + 1 - middle2).abs(),
                    -(rank as i64),
                );
                if best.is_none_or(|(k, _)| key > k) {
                    best = Some((key, (axis, bounds.lower[axis] + x as i64)));
                }
            }
        }
    }
    best.map(|(_, cut)| cut)
}

/// The fallback cut across `axis` (the longest): at a multiple of `max_side` from the low end
/// when the side is too long (so the parts need no further cuts than necessary), else in the
/// middle.
fn bisection(bounds: &IndexBox, axis: usize, max_side: i64) -> (usize, i64) {
    let side = bounds.size()[axis] as i128;
    let max_side = max_side as i128;
    let left = if side > max_side {
        let blocks = (side + max_side - 1) / max_side;
        max_side * (blocks / 2).max(1)
    } else {
        side / 2
    };
    (axis, (bounds.lower[axis] as i128 + left - 1) as i64)
}

/// Moves the tags for which `left` holds to the front; returns how many there are.
fn partition(tags: &mut [Tag], left: impl Fn(&Tag) -> bool) -> usize {
    let mut middle = 0;
    for i in 0..tags.len() {
        if left(&tags[i]) {
            tags.swap(i, middle);
            middle += 1;
        }
    }
    middle
}

/// A run of tagged base cells `x0..=x1` at `(y, z)` for one region (region 0: all regions).
/// Ordered by region, z, y, then x.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
struct Run {
    region: RegionId,
    z: i64,
    y: i64,
    x0: i64,
    x1: i64,
}

/// Sorts runs and merges those of one line that overlap or touch.
fn merge_runs(mut runs: Vec<Run>) -> Vec<Run> {
    runs.par_sort_unstable();
    let mut out: Vec<Run> = Vec::with_capacity(runs.len());
    for run in runs {
        match out.last_mut() {
            Some(last)
                if (last.region, last.z, last.y) == (run.region, run.z, run.y)
                    && run.x0 <= last.x1.saturating_add(1) =>
            {
                last.x1 = last.x1.max(run.x1);
            }
            _ => out.push(run),
        }
    }
    out
}

/// Runs dilated by `d` cells in every axis (a cube of side `2d + 1`), one axis after the other.
fn dilate(runs: Vec<Run>, d: i64, dimension: u8) -> Result<Vec<Run>> {
    let overflow = || Error::InvalidInput("cell indices overflow when growing the tags".into());
    let mut runs: Vec<Run> = runs
        .into_iter()
        .map(|r| {
            Ok(Run {
                x0: r.x0.checked_sub(d).ok_or_else(overflow)?,
                x1: r.x1.checked_add(d).ok_or_else(overflow)?,
                ..r
            })
        })
        .collect::<Result<_>>()?;
    runs = merge_runs(runs);
    let copies = 2 * d as usize + 1;
    let limit: usize = 1 << 28;
    let axes: &[bool] = if dimension == 2 {
        &[true]
    } else {
        &[true, false]
    };
    for &along_y in axes {
        if runs.len().saturating_mul(copies) > limit {
            return Err(Error::InvalidInput(format!(
                "the margin grows the tags by {d} cells, which makes more than {limit} runs; \
                 use a smaller margin or a coarser base spacing"
            )));
        }
        let grown: Vec<Run> = runs
            .par_iter()
            .flat_map_iter(|r| {
                (-d..=d).filter_map(move |o| {
                    let mut r = *r;
                    if along_y {
                        r.y = r.y.checked_add(o)?;
                    } else {
                        r.z = r.z.checked_add(o)?;
                    }
                    Some(r)
                })
            })
            .collect();
        runs = merge_runs(grown);
    }
    Ok(runs)
}

/// What [`refinement_boxes`] makes.
pub(super) struct Boxes {
    pub boxes: Vec<RefinementBox>,
    pub tagged_cells: u64,
    pub refined_cells: u64,
}

/// The base cell of sample `i`.
fn base_cell(geometry: &Geometry<'_>, space: &IndexSpace, i: usize) -> Result<[i64; 3]> {
    let flat = space.dimension == 2;
    let cell = match (space.source, geometry.grid) {
        (IndexSource::LevelSetGrid, Some((indices, _, _))) => indices[i],
        _ => {
            let p = geometry.position(i);
            let mut cell = [0i64; 3];
            for (a, c) in cell.iter_mut().enumerate() {
                let x = ((p[a] - space.origin[a]) / space.spacing).floor();
                // far below i64's range: the refined level multiplies by the blocking factor
                if x.is_nan() || x.abs() >= 2f64.powi(52) {
                    return Err(Error::InvalidInput(format!(
                        "sample {i} lies {x} base cells from the origin; the base spacing {} \
                         is too small for the extent of the samples",
                        space.spacing
                    )));
                }
                *c = x as i64;
            }
            cell
        }
    };
    Ok(if flat { [cell[0], cell[1], 0] } else { cell })
}

/// Boxes of the refined level around the cells of the flagged region members (and their
/// margin).
pub(super) fn refinement_boxes(
    geometry: &Geometry<'_>,
    space: &IndexSpace,
    flagged_members: &[u32],
    region_id: &[RegionId],
    levels: &[u32],
    params: &RegionParams,
) -> Result<Boxes> {
    let b = params.boxes;
    let coarsen = i64::from(b.blocking_factor / b.ratio);
    let blocking = i64::from(b.blocking_factor);
    let max_side = i64::from(b.max_box_size / b.blocking_factor);
    let dimension = space.dimension;
    // region runs of single cells, merged within chunks first (samples of a line are mostly
    // consecutive), then sorted and merged
    let runs: Vec<Run> = flagged_members
        .par_chunks(4096)
        .map(|chunk| {
            let mut out: Vec<Run> = Vec::new();
            for &i in chunk {
                let [x, y, z] = base_cell(geometry, space, i as usize)?;
                let region = region_id[i as usize];
                match out.last_mut() {
                    Some(l)
                        if (l.region, l.z, l.y) == (region, z, y)
                            && l.x0 <= x.saturating_add(1)
                            && x <= l.x1.saturating_add(1) =>
                    {
                        l.x0 = l.x0.min(x);
                        l.x1 = l.x1.max(x);
                    }
                    _ => out.push(Run {
                        region,
                        z,
                        y,
                        x0: x,
                        x1: x,
                    }),
                }
            }
            Ok(out)
        })
        .collect::<Result<Vec<_>>>()?
        .concat();
    let mut runs = merge_runs(runs);
    let grow = (params.margin / space.spacing).ceil();
    if grow > 0.0 {
        if grow >= 2f64.powi(31) {
            return Err(Error::InvalidInput(format!(
                "a margin of {} is {grow} base cells; use a smaller margin",
                params.margin
            )));
        }
        runs = dilate(runs, grow as i64, dimension)?;
    }
    let union = merge_runs(runs.par_iter().map(|r| Run { region: 0, ..*r }).collect());
    let tagged_cells: u64 = union.iter().map(|r| (r.x1 - r.x0 + 1) as u64).sum();
    let coarse = |r: &Run| {
        (
            r.y.div_euclid(coarsen),
            r.z.div_euclid(coarsen),
            r.x0.div_euclid(coarsen),
            r.x1.div_euclid(coarsen),
        )
    };
    // coarse tags and the base cells each holds
    let mut weighted: Vec<Tag> = union
        .par_iter()
        .flat_map_iter(|r| {
            let (y, z, x0, x1) = coarse(r);
            (x0..=x1).map(move |x| {
                let lo = r.x0.max(x * coarsen);
                let hi = r.x1.min(x * coarsen + coarsen - 1);
                Tag {
                    cell: [x, y, z],
                    weight: (hi - lo + 1) as u64,
                }
            })
        })
        .collect();
    weighted.par_sort_unstable_by_key(|t| t.cell);
    let mut tags: Vec<Tag> = Vec::with_capacity(weighted.len());
    for t in weighted {
        match tags.last_mut() {
            Some(last) if last.cell == t.cell => last.weight += t.weight,
            _ => tags.push(t),
        }
    }
    let mut clusters = cluster(&mut tags, b.efficiency, max_side);
    clusters.sort_unstable_by_key(|(bx, _)| *bx);
    // which box each coarse tag is in, by cell
    let mut box_of: Vec<([i64; 3], u32)> = clusters
        .iter()
        .enumerate()
        .flat_map(|(id, (_, range))| tags[range.clone()].iter().map(move |t| (t.cell, id as u32)))
        .collect();
    box_of.par_sort_unstable();
    let find = |cell: [i64; 3]| {
        box_of
            .binary_search_by(|(c, _)| c.cmp(&cell))
            .ok()
            .map(|at| box_of[at].1)
    };
    let mut pairs: Vec<(u32, RegionId)> = runs
        .par_iter()
        .flat_map_iter(|r| {
            let (y, z, x0, x1) = coarse(r);
            (x0..=x1).filter_map(move |x| Some((find([x, y, z])?, r.region)))
        })
        .collect();
    pairs.par_sort_unstable();
    pairs.dedup();
    let refine = |c: i64| -> Result<i64> {
        c.checked_mul(blocking).ok_or_else(|| {
            Error::InvalidInput(format!(
                "cell index {c} overflows on the refined level (× {blocking})"
            ))
        })
    };
    let h = space.refined_spacing;
    let axes = if dimension == 2 { 2 } else { 3 };
    let mut boxes = Vec::with_capacity(clusters.len());
    let mut refined_cells = 0u64;
    let mut next_pair = 0;
    for (id, (bx, range)) in clusters.iter().enumerate() {
        let mut lower = [0i64; 3];
        let mut upper = [0i64; 3];
        let mut world_lower = space.origin;
        let mut world_upper = space.origin;
        let mut base_volume = 1u64;
        let mut refined_volume = 1u64;
        for a in 0..axes {
            lower[a] = refine(bx.lower[a])?;
            upper[a] = refine(bx.upper[a].checked_add(1).ok_or_else(|| {
                Error::InvalidInput("cell index overflows on the refined level".into())
            })?)?
                - 1;
            world_lower[a] = space.origin[a] + lower[a] as f64 * h;
            world_upper[a] = space.origin[a] + (upper[a] as f64 + 1.0) * h;
            let side = bx.size()[a];
            base_volume = base_volume.saturating_mul(side.saturating_mul(coarsen as u64));
            refined_volume = refined_volume.saturating_mul(side.saturating_mul(blocking as u64));
        }
        refined_cells = refined_cells.saturating_add(refined_volume);
        let held = &tags[range.clone()];
        let tagged: u64 = held.iter().map(|t| t.weight).sum();
        let cluster_volume = bx.volume();
        let mut regions = Vec::new();
        while next_pair < pairs.len() && pairs[next_pair].0 == id as u32 {
            regions.push(pairs[next_pair].1);
            next_pair += 1;
        }
        let level = regions
            .iter()
            .map(|&r| levels[r as usize - 1])
            .max()
            .unwrap_or(0);
        boxes.push(RefinementBox {
            id: id as u32,
            lower,
            upper,
            world_lower,
            world_upper,
            tagged_cells: tagged,
            efficiency: tagged as f64 / base_volume as f64,
            cluster_tagged_cells: held.len() as u64,
            cluster_efficiency: held.len() as f64 / cluster_volume as f64,
            level,
            regions,
        });
    }
    Ok(Boxes {
        boxes,
        tagged_cells,
        refined_cells,
    })
}
