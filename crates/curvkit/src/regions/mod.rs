//! Refinement regions: what an adaptive simulator takes from a field's feature flags.
//!
//! [`find_regions`] turns per-sample feature flags (from the classifier) into
//!
//! 1. **regions**: connected components of the flagged samples over the field's adjacency
//!    (26-connected grid points, 8-connected in 2D; mesh edges; point-cloud neighbour lists),
//!    components smaller than [`RegionParams::min_region`] dropped, then grown by a world-unit
//!    [`RegionParams::margin`] and merged where they touch; every sample gets a [`RegionId`]
//!    (0 = in no region), regions are numbered from 1 in the order of their smallest sample
//!    index;
//! 2. per-region statistics ([`Region`]): counts, world bounding box, the largest curvatures,
//!    the spacing that resolves them (the radius of curvature spans [`RegionParams::cells`]
//!    sample spacings) and the number of refinement levels (factor 2 each) that reach it;
//! 3. **boxes** ([`RefinementBox`]) as block-structured AMR codes (AMReX, SAMRAI, Chombo) take
//!    them: the cells of the flagged samples clustered by the Berger–Rigoutsos algorithm
//!    (M. Berger and I. Rigoutsos, "An algorithm for point clustering and grid generation",
//!    *IEEE Transactions on Systems, Man, and Cybernetics* 21(5), 1278–1286, 1991) into
//!    disjoint axis-aligned boxes of the refined level that are efficient, no larger than
//!    [`BoxParams::max_box_size`] and aligned to [`BoxParams::blocking_factor`];
//! 4. for level sets, per-tile refinement flags ([`TileRefinement`]), the form an octree code
//!    takes.
//!
//! Everything is deterministic: the output does not depend on the number of threads.
//! `docs/regions.md` describes the conventions and the JSON file
//! ([`io::regions`](crate::io::regions)) that carries all of it.

mod boxes;
mod components;

use rayon::prelude::*;

use crate::adjacency::SampleAdjacency;
use crate::surface::level_set::TILE;
use crate::{CurvatureField, Error, Result, Vec3};

pub use boxes::{IndexBox, cluster_cells};

/// The resolution rule's default `N`, the classifier's: a feature is resolved when its radius of
/// curvature spans `N` sample spacings, so the spacing that resolves curvature κ is
/// `1/(N·|κ|)`.
pub use crate::classify::DEFAULT_CELLS;

/// The region number of a sample: 0 when the sample is in no region, else the 1-based index of
/// its [`Region`] in [`Regions::regions`].
pub type RegionId = u32;

/// How flagged cells are clustered into refinement boxes (AMReX's names and defaults).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoxParams {
    /// The least fraction of tagged cells a box may have (AMReX's `grid_eff`), in (0, 1];
    /// measured at the clustering level (the base level coarsened by
    /// `blocking_factor / ratio`). Default 0.7.
    pub efficiency: f64,
    /// The largest side of a box, in cells of the refined level; a positive multiple of
    /// `blocking_factor`. Default 64.
    pub max_box_size: u32,
    /// Every box's lower corner and size on the refined level are multiples of this; a multiple
    /// of `ratio`. Default 8.
    pub blocking_factor: u32,
    /// The refinement ratio between the base level and the level the boxes are given on, at
    /// least 2. Default 2.
    pub ratio: u32,
}

impl Default for BoxParams {
    fn default() -> Self {
        BoxParams {
            efficiency: 0.7,
            max_box_size: 64,
            blocking_factor: 8,
            ratio: 2,
        }
    }
}

/// Parameters of [`find_regions`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RegionParams {
    /// Components with fewer flagged samples are dropped (0 and 1 keep every component).
    /// Default 1.
    pub min_region: usize,
    /// World distance by which regions grow: every sample within this Euclidean distance of a
    /// flagged sample of a region, reached through the adjacency, joins it; regions that touch
    /// after growing merge. The boxes' tags grow by `ceil(margin/Δx)` cells. Default 0.
    pub margin: f64,
    /// `N` of the resolution rule: the suggested spacing of a region is `1/(N·max|κ|)`.
    /// Default [`DEFAULT_CELLS`].
    pub cells: f64,
    /// How boxes are clustered.
    pub boxes: BoxParams,
    /// The base spacing Δx of refinement levels and of the index space of meshes and point
    /// clouds; `None` takes the field's sample spacing ([`SampleAdjacency::spacing`]).
    /// For level sets the boxes always use the grid's own index space.
    pub base_spacing: Option<f64>,
}

impl Default for RegionParams {
    fn default() -> Self {
        RegionParams {
            min_region: 1,
            margin: 0.0,
            cells: DEFAULT_CELLS,
            boxes: BoxParams::default(),
            base_spacing: None,
        }
    }
}

/// One region: a connected set of flagged samples and its margin.
#[derive(Debug, Clone, PartialEq)]
pub struct Region {
    /// The region's number, from 1, the value of [`Regions::region_id`] for its samples.
    pub id: RegionId,
    /// The smallest sample index in the region (regions are numbered in its order).
    pub first_sample: usize,
    /// Number of flagged samples in the region.
    pub flagged: usize,
    /// Number of samples in the region, margin included.
    pub members: usize,
    /// World lower corner of the members' sample positions (the grid points for level sets),
    /// less the margin in every axis (x and y only in 2D).
    pub lower: [f64; 3],
    /// World upper corner, likewise plus the margin.
    pub upper: [f64; 3],
    /// The largest |H| over the members.
    pub max_abs_mean: f64,
    /// The largest |K| over the members.
    pub max_abs_gaussian: f64,
    /// The largest max(|κ1|, |κ2|) over the members.
    pub max_abs_curvature: f64,
    /// The spacing that resolves the region, `1/(N·max|κ|)`; `None` when max|κ| = 0.
    pub suggested_spacing: Option<f64>,
    /// Levels of factor-2 refinement from the base spacing Δx that reach the suggested
    /// spacing: `ceil(log2(Δx/Δx_new))`, at least 0 (0 when there is no suggestion).
    pub level: u32,
}

/// One refinement box on the refined level's index space ([`IndexSpace`]).
#[derive(Debug, Clone, PartialEq)]
pub struct RefinementBox {
    /// The box's number, its position in [`Regions::boxes`] (from 0).
    pub id: u32,
    /// Lower corner, inclusive, in refined-level cell indices (`k = 0` in 2D).
    pub lower: [i64; 3],
    /// Upper corner, inclusive, in refined-level cell indices (`k = 0` in 2D).
    pub upper: [i64; 3],
    /// World position of the box's lower corner (the low faces of its lowest cells).
    pub world_lower: [f64; 3],
    /// World position of the box's upper corner (the high faces of its highest cells).
    pub world_upper: [f64; 3],
    /// Tagged base-level cells inside the box.
    pub tagged_cells: u64,
    /// `tagged_cells` over the box's volume in base-level cells.
    pub efficiency: f64,
    /// Tagged cells inside the box at the clustering level (base coarsened by
    /// `blocking_factor / ratio`), the count the acceptance test used.
    pub cluster_tagged_cells: u64,
    /// `cluster_tagged_cells` over the box's volume in clustering-level cells, at least
    /// [`BoxParams::efficiency`].
    pub cluster_efficiency: f64,
    /// The largest refinement [`Region::level`] of the regions in the box: how many levels a
    /// simulator should refine there in all (the box itself is on level 1).
    pub level: u32,
    /// The regions whose flagged samples lie in the box, ascending.
    pub regions: Vec<RegionId>,
}

/// Where the base index space comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IndexSource {
    /// A level set's own grid: base cell `(i, j, k)` is centred on grid point `(i, j, k)`.
    LevelSetGrid,
    /// A grid over the bounding box of the samples (meshes and point clouds): cell `(0, 0, 0)`
    /// has its lower corner at the lowest sample coordinates.
    SampleBounds,
}

/// The index spaces of the boxes: base cell `(i, j, k)` spans `origin + (i, j, k)·spacing` to
/// `origin + (i + 1, j + 1, k + 1)·spacing`; refined cell `I` spans `origin + I·refined_spacing`
/// to `origin + (I + 1)·refined_spacing` (`refined_spacing = spacing / ratio`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IndexSpace {
    /// 2 (boxes are rectangles, `k = 0`, z = `origin[2]`) or 3.
    pub dimension: u8,
    /// Where the base cells come from.
    pub source: IndexSource,
    /// World position of the lower corner of base cell `(0, 0, 0)`.
    pub origin: [f64; 3],
    /// Base cell size Δx, world units.
    pub spacing: f64,
    /// Refinement ratio of the boxes' level.
    pub ratio: u32,
    /// Cell size of the boxes' level, `spacing / ratio`.
    pub refined_spacing: f64,
    /// Blocking factor on the refined level.
    pub blocking_factor: u32,
    /// Largest box side on the refined level.
    pub max_box_size: u32,
}

/// The refinement a tile of a level-set grid asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct TileRefinement {
    /// Tile coordinates: grid index `.div_euclid(8)` (`k = 0` in 2D).
    pub tile: [i64; 3],
    /// Levels to refine the tile by: the largest [`Region::level`] of the regions with flagged
    /// samples in it.
    pub levels: u32,
}

/// Totals over the field.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RegionSummary {
    /// Samples in the field.
    pub samples: usize,
    /// Samples with valid values.
    pub valid_samples: usize,
    /// Valid samples that are flagged (invalid ones are ignored).
    pub flagged_samples: usize,
    /// `flagged_samples / valid_samples` (0 when no sample is valid).
    pub flagged_fraction: f64,
    /// Flagged samples in regions (after dropping small components).
    pub region_flagged_samples: usize,
    /// Samples in regions, margin included.
    pub member_samples: usize,
    /// Tagged base-level cells, margin dilation included.
    pub tagged_cells: u64,
    /// Cells the boxes hold on the refined level.
    pub refined_cells: u64,
    /// The largest region level.
    pub max_level: u32,
}

/// What [`find_regions`] finds.
#[derive(Debug, Clone, PartialEq)]
pub struct Regions {
    /// Per sample: its region's number, 0 when in no region.
    pub region_id: Vec<RegionId>,
    /// The regions, `regions[id - 1]` for id ≥ 1.
    pub regions: Vec<Region>,
    /// Refinement boxes on the refined level, disjoint, sorted by lower corner (i, then j,
    /// then k).
    pub boxes: Vec<RefinementBox>,
    /// The index spaces of the boxes.
    pub index_space: IndexSpace,
    /// Per-tile refinement of level sets, sorted by tile; empty for meshes and point clouds.
    pub tiles: Vec<TileRefinement>,
    /// Totals.
    pub summary: RegionSummary,
    /// The parameters used.
    pub params: RegionParams,
}

impl BoxParams {
    /// Checks the documented ranges.
    pub fn validate(&self) -> Result<()> {
        if !(self.efficiency > 0.0 && self.efficiency <= 1.0) {
            return Err(Error::parameter(
                "efficiency",
                format!("must be in (0, 1], got {}", self.efficiency),
            ));
        }
        if self.ratio < 2 {
            return Err(Error::parameter(
                "ratio",
                format!("must be at least 2, got {}", self.ratio),
            ));
        }
        if self.blocking_factor == 0 || self.blocking_factor % self.ratio != 0 {
            return Err(Error::parameter(
                "blocking_factor",
                format!(
                    "must be a positive multiple of the ratio {}, got {}",
                    self.ratio, self.blocking_factor
                ),
            ));
        }
        if self.max_box_size == 0 || self.max_box_size % self.blocking_factor != 0 {
            return Err(Error::parameter(
                "max_box_size",
                format!(
                    "must be a positive multiple of the blocking factor {}, got {}",
                    self.blocking_factor, self.max_box_size
                ),
            ));
        }
        Ok(())
    }
}

impl RegionParams {
    /// Checks the documented ranges.
    pub fn validate(&self) -> Result<()> {
        if !(self.margin.is_finite() && self.margin >= 0.0) {
            return Err(Error::parameter(
                "margin",
                format!("must be finite and at least 0, got {}", self.margin),
            ));
        }
        if !(self.cells.is_finite() && self.cells > 0.0) {
            return Err(Error::parameter(
                "cells",
                format!("must be finite and positive, got {}", self.cells),
            ));
        }
        if let Some(h) = self.base_spacing {
            if !(h.is_finite() && h > 0.0) {
                return Err(Error::parameter(
                    "base_spacing",
                    format!("must be finite and positive, got {h}"),
                ));
            }
        }
        self.boxes.validate()
    }
}

/// Finds the refinement regions, boxes and tiles of the samples `flags` marks (true = feature).
///
/// Invalid samples (`!quality.is_valid()`) are never in a region, flagged or not. See the
/// [module documentation](self) for what each part holds; Berger & Rigoutsos (IEEE Trans. Syst.
/// Man Cybern. 21(5), 1991) is the clustering algorithm of the boxes.
///
/// Errors: parameters outside their ranges, `flags` of another length than the field, a field
/// without adjacency ([`SampleAdjacency::None`]) or whose arrays disagree in length, a field
/// whose spacing cannot be determined (give [`RegionParams::base_spacing`]), or indices that
/// overflow on the refined level.
pub fn find_regions(
    field: &CurvatureField,
    flags: &[bool],
    params: &RegionParams,
) -> Result<Regions> {
    params.validate()?;
    let n = field.len();
    if flags.len() != n {
        return Err(Error::InvalidInput(format!(
            "{} feature flags for a field of {n} samples",
            flags.len()
        )));
    }
    check_shape(field)?;
    let geometry = Geometry::of(field)?;
    let spacing = match params.base_spacing {
        Some(h) => h,
        None => field.adjacency.spacing(&field.positions).ok_or_else(|| {
            Error::InvalidInput(
                "the field's sample spacing cannot be determined (no two distinct neighbouring \
                 samples); give a base spacing"
                    .into(),
            )
        })?,
    };
    let selected: Vec<bool> = flags
        .par_iter()
        .zip(field.quality.par_iter())
        .map(|(&f, q)| f && q.is_valid())
        .collect();
    let valid_samples = field.valid_count();
    let found = components::regions(field, &geometry, &selected, params, spacing)?;
    let mut regions = region_stats(field, &geometry, &selected, &found, params, spacing);
    let index_space = index_space(field, &geometry, spacing, params)?;
    let flagged_members: Vec<u32> = found
        .members
        .par_iter()
        .copied()
        .filter(|&i| selected[i as usize])
        .collect();
    let levels: Vec<u32> = regions.iter().map(|r| r.level).collect();
    let boxes = boxes::refinement_boxes(
        &geometry,
        &index_space,
        &flagged_members,
        &found.region_id,
        &levels,
        params,
    )?;
    let tiles = match &field.adjacency {
        SampleAdjacency::Grid(grid) => {
            tiles(&grid.indices, &flagged_members, &found.region_id, &levels)
        }
        _ => Vec::new(),
    };
    regions.shrink_to_fit();
    let flagged_samples = selected.par_iter().filter(|&&s| s).count();
    let summary = RegionSummary {
        samples: n,
        valid_samples,
        flagged_samples,
        flagged_fraction: if valid_samples == 0 {
            0.0
        } else {
            flagged_samples as f64 / valid_samples as f64
        },
        region_flagged_samples: flagged_members.len(),
        member_samples: found.members.len(),
        tagged_cells: boxes.tagged_cells,
        refined_cells: boxes.refined_cells,
        max_level: regions.iter().map(|r| r.level).max().unwrap_or(0),
    };
    Ok(Regions {
        region_id: found.region_id,
        regions,
        boxes: boxes.boxes,
        index_space,
        tiles,
        summary,
        params: *params,
    })
}

/// The arrays [`find_regions`] reads must have one entry per sample.
fn check_shape(field: &CurvatureField) -> Result<()> {
    let n = field.len();
    if field.dimension != 2 && field.dimension != 3 {
        return Err(Error::InvalidInput(format!(
            "curvature field of dimension {}; regions need 2 or 3",
            field.dimension
        )));
    }
    let lengths = [
        ("mean", field.mean.len()),
        ("gaussian", field.gaussian.len()),
        ("principal_first", field.principal_first.len()),
        ("principal_second", field.principal_second.len()),
        ("quality", field.quality.len()),
    ];
    for (name, len) in lengths {
        if len != n {
            return Err(Error::InvalidInput(format!(
                "curvature field has {n} positions but {len} {name}"
            )));
        }
    }
    match &field.adjacency {
        SampleAdjacency::None => Err(Error::InvalidInput(
            "the curvature field has no adjacency (grid indices, triangles or neighbour lists); \
             regions need to know how its samples connect"
                .into(),
        )),
        SampleAdjacency::Grid(grid) if grid.indices.len() != n => {
            Err(Error::InvalidInput(format!(
                "curvature field has {n} positions but {} grid indices",
                grid.indices.len()
            )))
        }
        SampleAdjacency::Grid(grid)
            if !(grid.frame.spacing > 0.0 && grid.frame.spacing.is_finite()) =>
        {
            Err(Error::InvalidInput(format!(
                "grid spacing {} is not positive and finite",
                grid.frame.spacing
            )))
        }
        _ => Ok(()),
    }
}

/// Where samples are in the world for regions: the grid points of a level set (its
/// `origin + index·Δx`), the positions of anything else.
pub(crate) struct Geometry<'a> {
    positions: &'a [Vec3],
    grid: Option<(&'a [[i64; 3]], Vec3, f64)>,
    dimension: u8,
}

impl<'a> Geometry<'a> {
    fn of(field: &'a CurvatureField) -> Result<Self> {
        let grid = field
            .adjacency
            .grid()
            .map(|g| (&g.indices[..], g.frame.origin, g.frame.spacing));
        Ok(Geometry {
            positions: &field.positions,
            grid,
            dimension: field.dimension,
        })
    }

    /// World position of sample `i`.
    #[inline]
    pub(crate) fn position(&self, i: usize) -> Vec3 {
        match self.grid {
            Some((indices, origin, h)) => {
                let [x, y, z] = indices[i];
                origin + Vec3::new(x as f64, y as f64, z as f64) * h
            }
            None => self.positions[i],
        }
    }
}

/// Statistics of every region.
fn region_stats(
    field: &CurvatureField,
    geometry: &Geometry<'_>,
    selected: &[bool],
    found: &components::Found,
    params: &RegionParams,
    spacing: f64,
) -> Vec<Region> {
    let mut regions: Vec<Region> = found
        .first
        .iter()
        .enumerate()
        .map(|(r, &first)| Region {
            id: r as u32 + 1,
            first_sample: first as usize,
            flagged: 0,
            members: 0,
            lower: [f64::INFINITY; 3],
            upper: [f64::NEG_INFINITY; 3],
            max_abs_mean: 0.0,
            max_abs_gaussian: 0.0,
            max_abs_curvature: 0.0,
            suggested_spacing: None,
            level: 0,
        })
        .collect();
    for &i in &found.members {
        let i = i as usize;
        let region = &mut regions[found.region_id[i] as usize - 1];
        region.members += 1;
        region.flagged += usize::from(selected[i]);
        let p = geometry.position(i);
        for axis in 0..3 {
            region.lower[axis] = region.lower[axis].min(p[axis]);
            region.upper[axis] = region.upper[axis].max(p[axis]);
        }
        region.max_abs_mean = region.max_abs_mean.max(field.mean[i].abs());
        region.max_abs_gaussian = region.max_abs_gaussian.max(field.gaussian[i].abs());
        let kappa = field.principal_first[i]
            .abs()
            .max(field.principal_second[i].abs());
        region.max_abs_curvature = region.max_abs_curvature.max(kappa);
    }
    let grown_axes = if geometry.dimension == 2 { 2 } else { 3 };
    for region in &mut regions {
        for axis in 0..grown_axes {
            region.lower[axis] -= params.margin;
            region.upper[axis] += params.margin;
        }
        (region.suggested_spacing, region.level) =
            suggestion(region.max_abs_curvature, params.cells, spacing);
    }
    regions
}

/// The suggested spacing `1/(N·κ)` and the levels `ceil(log2(Δx/Δx_new))` (≥ 0) that reach it
/// from `spacing`; a ratio within 10⁻⁹ of a power of two counts as that power.
fn suggestion(kappa: f64, cells: f64, spacing: f64) -> (Option<f64>, u32) {
    if kappa.is_nan() || kappa <= 0.0 || !kappa.is_finite() {
        return (None, 0);
    }
    let suggested = 1.0 / (cells * kappa);
    let ratio = spacing * cells * kappa;
    let level = if ratio > 1.0 {
        (ratio.log2() - 1e-9).ceil().max(0.0) as u32
    } else {
        0
    };
    (Some(suggested), level)
}

/// The base index space: a level set's grid (cells centred on the grid points) or a grid of
/// cells of the base spacing over the bounding box of the valid samples.
fn index_space(
    field: &CurvatureField,
    geometry: &Geometry<'_>,
    spacing: f64,
    params: &RegionParams,
) -> Result<IndexSpace> {
    let b = params.boxes;
    let dimension = field.dimension;
    let (source, origin, spacing) = match geometry.grid {
        Some((_, origin, h)) => {
            let half = if dimension == 2 {
                Vec3::new(h / 2.0, h / 2.0, 0.0)
            } else {
                Vec3::from_element(h / 2.0)
            };
            (IndexSource::LevelSetGrid, origin - half, h)
        }
        None => {
            let lower = (0..field.len())
                .into_par_iter()
                .filter(|&i| field.quality[i].is_valid())
                .map(|i| field.positions[i])
                .filter(|p| p.iter().all(|c| c.is_finite()))
                .reduce(
                    || Vec3::from_element(f64::INFINITY),
                    |a, b| a.zip_map(&b, f64::min),
                );
            let lower = lower.map(|c| if c.is_finite() { c } else { 0.0 });
            let lower = if dimension == 2 {
                Vec3::new(lower.x, lower.y, 0.0)
            } else {
                lower
            };
            (IndexSource::SampleBounds, lower, spacing)
        }
    };
    Ok(IndexSpace {
        dimension,
        source,
        origin: [origin.x, origin.y, origin.z],
        spacing,
        ratio: b.ratio,
        refined_spacing: spacing / f64::from(b.ratio),
        blocking_factor: b.blocking_factor,
        max_box_size: b.max_box_size,
    })
}

/// Per-tile levels: the largest level of the regions with flagged samples in each tile.
fn tiles(
    indices: &[[i64; 3]],
    flagged_members: &[u32],
    region_id: &[RegionId],
    levels: &[u32],
) -> Vec<TileRefinement> {
    let tile = TILE as i64;
    let level_of = |i: usize| levels[region_id[i] as usize - 1];
    // Samples of one tile are mostly consecutive (estimators emit tile by tile): merge runs
    // before sorting.
    let mut runs: Vec<TileRefinement> = flagged_members
        .par_chunks(4096)
        .flat_map_iter(|chunk| {
            let mut out: Vec<TileRefinement> = Vec::new();
            for &i in chunk {
                let i = i as usize;
                let t = indices[i].map(|c| c.div_euclid(tile));
                let levels = level_of(i);
                match out.last_mut() {
                    Some(last) if last.tile == t => last.levels = last.levels.max(levels),
                    _ => out.push(TileRefinement { tile: t, levels }),
                }
            }
            out
        })
        .collect();
    runs.par_sort_unstable();
    // sorted by tile, then levels: the last of each tile has the largest level
    let mut tiles: Vec<TileRefinement> = Vec::with_capacity(runs.len());
    for run in runs {
        match tiles.last_mut() {
            Some(last) if last.tile == run.tile => last.levels = run.levels,
            _ => tiles.push(run),
        }
    }
    tiles
}

#[cfg(test)]
mod tests;
