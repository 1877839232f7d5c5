//! Connected components of the flagged samples, small ones dropped, grown by the margin.

use std::collections::VecDeque;

use rayon::prelude::*;
use rustc_hash::FxHashSet;

use super::{Geometry, RegionId, RegionParams};
use crate::{CurvatureField, Error, Result, SampleGraph};

/// The regions as sample sets.
pub(super) struct Found {
    /// Per sample: region number from 1, 0 = none.
    pub region_id: Vec<RegionId>,
    /// Every sample in a region, ascending.
    pub members: Vec<u32>,
    /// The smallest sample of each region, `first[id - 1]`, ascending.
    pub first: Vec<u32>,
}

/// Components of `selected` (flagged valid samples), those under `min_region` dropped, grown by
/// the margin and merged where they touch, numbered in the order of their smallest sample.
pub(super) fn regions(
    field: &CurvatureField,
    geometry: &Geometry<'_>,
    selected: &[bool],
    params: &RegionParams,
    spacing: f64,
) -> Result<Found> {
    let n = field.len();
    if u32::try_from(n).is_err() {
        return Err(Error::InvalidInput(format!(
            "{n} samples; regions handle at most 2³² − 1"
        )));
    }
    let flagged: Vec<u32> = (0..n as u32)
        .into_par_iter()
        .filter(|&i| selected[i as usize])
        .collect();
    if flagged.is_empty() {
        return Ok(Found {
            region_id: vec![0; n],
            members: Vec::new(),
            first: Vec::new(),
        });
    }
    let graph = field
        .adjacency
        .subgraph(n, Some(selected))
        .ok_or_else(|| Error::InvalidInput("the curvature field has no adjacency".into()))?;
    let mut label = vec![0 as RegionId; n];
    let (sizes, first) = label_components(&graph, &flagged, &mut label, |_| true);
    // keep the components with enough flagged samples, renumbered in order
    let mut renumber = vec![0 as RegionId; sizes.len() + 1];
    let mut next = 0;
    for (c, &size) in sizes.iter().enumerate() {
        if size >= params.min_region.max(1) {
            next += 1;
            renumber[c + 1] = next;
        }
    }
    let kept: Vec<u32> = flagged
        .iter()
        .copied()
        .filter(|&i| renumber[label[i as usize] as usize] != 0)
        .collect();
    if params.margin == 0.0 {
        for &i in &flagged {
            label[i as usize] = renumber[label[i as usize] as usize];
        }
        let first = (0..sizes.len())
            .filter(|&c| renumber[c + 1] != 0)
            .map(|c| first[c])
            .collect();
        return Ok(Found {
            region_id: label,
            members: kept,
            first,
        });
    }
    drop(label);
    grow(field, geometry, &kept, params.margin, spacing)
}

/// Labels the components of `graph` over the samples `seeds` (ascending) that `member`
/// admits, from 1 in the order of their smallest sample; returns each component's size and its
/// smallest sample.
fn label_components(
    graph: &SampleGraph,
    seeds: &[u32],
    label: &mut [RegionId],
    member: impl Fn(usize) -> bool,
) -> (Vec<usize>, Vec<u32>) {
    let mut sizes = Vec::new();
    let mut first = Vec::new();
    let mut stack: Vec<u32> = Vec::new();
    for &s in seeds {
        if label[s as usize] != 0 {
            continue;
        }
        let id = sizes.len() as RegionId + 1;
        label[s as usize] = id;
        stack.push(s);
        let mut size = 0;
        while let Some(i) = stack.pop() {
            size += 1;
            for &j in graph.of(i as usize) {
                let j = j as usize;
                if label[j] == 0 && member(j) {
                    label[j] = id;
                    stack.push(j as u32);
                }
            }
        }
        sizes.push(size);
        first.push(s);
    }
    (sizes, first)
}

type Buckets = FxHashSet<(i64, i64, i64)>;

/// The margin: every valid sample within `margin` of a seed (a flagged sample of a kept
/// component), reached through the adjacency among the candidates, joins; the members' components
/// are the regions.
///
/// Candidates are the valid samples in the world buckets (side ≥ margin) next to a seed's
/// bucket, found in one pass over the samples; the graph is built among them only. Each reached
/// sample carries its nearest seed found so far (a multi-source search that re-visits a sample
/// when a nearer seed arrives).
fn grow(
    field: &CurvatureField,
    geometry: &Geometry<'_>,
    seeds: &[u32],
    margin: f64,
    spacing: f64,
) -> Result<Found> {
    let n = field.len();
    let side = margin.max(spacing);
    let bucket = |i: usize| {
        let p = geometry.position(i) / side;
        (p.x.floor() as i64, p.y.floor() as i64, p.z.floor() as i64)
    };
    let flat = geometry.dimension == 2;
    let mut near: Vec<(i64, i64, i64)> = seeds.par_iter().map(|&s| bucket(s as usize)).collect();
    near.par_sort_unstable();
    near.dedup();
    let mut buckets = Buckets::default();
    let dz = if flat { 0 } else { 1 };
    for &(x, y, z) in &near {
        for k in -dz..=dz {
            for j in -1..=1 {
                for i in -1..=1 {
                    buckets.insert((
                        x.saturating_add(i),
                        y.saturating_add(j),
                        z.saturating_add(k),
                    ));
                }
            }
        }
    }
    let candidates: Vec<bool> = (0..n)
        .into_par_iter()
        .map(|i| field.quality[i].is_valid() && buckets.contains(&bucket(i)))
        .collect();
    let graph = field
        .adjacency
        .subgraph(n, Some(&candidates))
        .ok_or_else(|| Error::InvalidInput("the curvature field has no adjacency".into()))?;
    // nearest[i] = 1 + the nearest seed reached so far, 0 = not reached
    let mut nearest = vec![0u32; n];
    let mut reached: Vec<u32> = seeds.to_vec();
    let mut queue: VecDeque<u32> = seeds.iter().copied().collect();
    for &s in seeds {
        nearest[s as usize] = s + 1;
    }
    let limit = margin * margin;
    while let Some(i) = queue.pop_front() {
        let seed = nearest[i as usize] - 1;
        let origin = geometry.position(seed as usize);
        for &j in graph.of(i as usize) {
            let ju = j as usize;
            let d = (geometry.position(ju) - origin).norm_squared();
            if d > limit {
                continue;
            }
            let current = nearest[ju];
            let closer = current == 0
                || (current != seed + 1
                    && d < (geometry.position(ju) - geometry.position(current as usize - 1))
                        .norm_squared());
            if closer {
                if current == 0 {
                    reached.push(j);
                }
                nearest[ju] = seed + 1;
                queue.push_back(j);
            }
        }
    }
    reached.par_sort_unstable();
    let mut region_id = vec![0 as RegionId; n];
    let (_, first) = label_components(&graph, &reached, &mut region_id, |j| nearest[j] != 0);
    Ok(Found {
        region_id,
        members: reached,
        first,
    })
}
