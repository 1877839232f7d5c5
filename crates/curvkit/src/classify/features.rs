//! Curvature feature flags (Lenz et al., J Sci Comput 2023): a sample is a feature when its
//! surface bends more than a threshold, with the threshold absolute, relative to the sample
//! spacing, or derived from the field.

use rayon::prelude::*;
use rustc_hash::FxHashMap;

use super::{no_valid_samples, sample_spacing};
use crate::adjacency::GridSamples;
use crate::{CurvatureField, Error, Quality, Result, SampleAdjacency};

/// The default of [`Threshold::Cells`]: a feature is where the smallest radius of curvature spans
/// fewer than 4 sample spacings. On a sharp edge the estimators report curvatures of order
/// 1/Δx, far above 1/(4Δx); a smooth surface is flagged only where it is under-resolved, where a
/// simulation would gain from a finer grid (docs/detection.md has the measurements behind it).
pub const DEFAULT_CELLS: f64 = 4.0;

/// Where the threshold comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Threshold {
    /// `t` in inverse world units, tested as Lenz et al. and ViennaLS's `DetectFeatures` do:
    /// `|H| > t` or `|K| > t²`.
    Absolute(f64),
    /// Resolution-relative: a sample is a feature where its smallest radius of curvature,
    /// `1/max(|κ1|, |κ2|)`, spans fewer than N sample spacings, `max(|κ1|, |κ2|) > t` with
    /// `t = 1/(N·Δx)`, and so is every sample next to one ([`extend_to_neighbours`]). The
    /// largest principal curvature contains the K test: where H ≈ 0 on a saddle,
    /// `max|κ| = √|K|`.
    Cells(f64),
    /// Derived from the field ([`auto_threshold`]), tested like [`Threshold::Absolute`] and
    /// extended to the neighbours of flagged samples like [`Threshold::Cells`].
    Auto,
}

impl Default for Threshold {
    fn default() -> Self {
        Threshold::Cells(DEFAULT_CELLS)
    }
}

/// Parameters of [`curvature_features`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FeatureParams {
    /// Default [`Threshold::Cells`]`(`[`DEFAULT_CELLS`]`)`.
    pub threshold: Threshold,
    /// Include the `|K| > t²` test (default `true`), which catches saddles where H ≈ 0; applies
    /// to absolute and automatic thresholds.
    pub gaussian_test: bool,
    /// The sample spacing Δx for [`Threshold::Cells`] and the automatic floor; `None` (default):
    /// the field's own ([`super::sample_spacing`]).
    pub spacing: Option<f64>,
}

impl Default for FeatureParams {
    fn default() -> Self {
        FeatureParams {
            threshold: Threshold::default(),
            gaussian_test: true,
            spacing: None,
        }
    }
}

/// Which test a set of flags came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FeatureRule {
    /// `|H| > t` or `|K| > t²` (only `|H| > t` without the Gaussian test).
    MeanOrGaussian {
        /// Whether the `|K| > t²` part was applied.
        gaussian_test: bool,
    },
    /// `max(|κ1|, |κ2|) > t`.
    LargestPrincipal,
    /// The normal-angle detector: a neighbour's normal differs by more than the angle.
    NormalAngle,
}

/// Per-sample feature flags and how they were made.
#[derive(Debug, Clone, PartialEq)]
pub struct FeatureFlags {
    /// `true` where the sample is a feature; always `false` for invalid samples.
    pub flags: Vec<bool>,
    /// The rule applied.
    pub rule: FeatureRule,
    /// The threshold: a curvature (inverse world units) for the curvature rules, an angle in
    /// degrees for the normal-angle detector.
    pub threshold: f64,
    /// The sample spacing used, when the rule needed one.
    pub spacing: Option<f64>,
    /// Number of flagged samples.
    pub flagged: usize,
}

impl FeatureFlags {
    pub(super) fn new(
        flags: Vec<bool>,
        rule: FeatureRule,
        threshold: f64,
        spacing: Option<f64>,
    ) -> Self {
        let flagged = flags.par_iter().filter(|&&f| f).count();
        FeatureFlags {
            flags,
            rule,
            threshold,
            spacing,
            flagged,
        }
    }

    /// The flags as the 0/1 markers files store (`FeatureMarkers`, ViennaLS's name).
    pub fn markers(&self) -> Vec<u32> {
        self.flags.par_iter().map(|&f| u32::from(f)).collect()
    }
}

/// The curvature the Lenz test compares with `t` at sample `i`: `max(|H|, √|K|)` (so that
/// `|H| > t or |K| > t²` is `strength > t`), or `|H|` without the Gaussian test. A boundary
/// sample's K is left out: at a mesh boundary the angle deficit holds the boundary's own
/// turning (docs/methods.md, erratum 6), not the surface's bending. Curves: `|κ|`.
#[inline]
pub fn feature_strength(field: &CurvatureField, i: usize, gaussian_test: bool) -> f64 {
    let mean = field.mean[i].abs();
    let boundary = field.quality[i].contains(Quality::BOUNDARY);
    if gaussian_test && field.dimension == 3 && !boundary {
        mean.max(field.gaussian[i].abs().sqrt())
    } else {
        mean
    }
}

/// The largest principal curvature magnitude at sample `i` (`|κ|` on curves).
#[inline]
fn largest_principal(field: &CurvatureField, i: usize) -> f64 {
    if field.dimension == 2 {
        field.mean[i].abs()
    } else {
        field.principal_first[i]
            .abs()
            .max(field.principal_second[i].abs())
    }
}

/// Flags the samples of `field` whose curvature exceeds the threshold (see [`Threshold`]).
/// Invalid samples are never flagged, and a sample is flagged only by its own curvature, never
/// for lying on a boundary.
///
/// Errors: a threshold or N that is not a positive finite number; a resolution-relative or
/// automatic threshold on a field whose spacing is unknown; `gaussian_test = false` with
/// [`Threshold::Cells`] (whose rule has no separate K test); a field without valid samples.
pub fn curvature_features(field: &CurvatureField, params: &FeatureParams) -> Result<FeatureFlags> {
    if field.valid_count() == 0 {
        return Err(no_valid_samples(field));
    }
    let valid = |i: usize| field.quality[i].is_valid();
    match params.threshold {
        Threshold::Absolute(t) => {
            require_positive("threshold", t)?;
            Ok(FeatureFlags::new(
                above(field, t, params.gaussian_test),
                FeatureRule::MeanOrGaussian {
                    gaussian_test: params.gaussian_test,
                },
                t,
                None,
            ))
        }
        Threshold::Auto => {
            let h = sample_spacing(field, params.spacing)?;
            let t = auto_threshold(field, params.gaussian_test, h)?;
            let flags = extend_to_neighbours(field, &above(field, t, params.gaussian_test), h);
            Ok(FeatureFlags::new(
                flags,
                FeatureRule::MeanOrGaussian {
                    gaussian_test: params.gaussian_test,
                },
                t,
                Some(h),
            ))
        }
        Threshold::Cells(n) => {
            require_positive("cells", n)?;
            if !params.gaussian_test {
                return Err(Error::parameter(
                    "gaussian_test",
                    "the resolution rule (cells) tests the largest principal curvature, which \
                     has no separate Gaussian test; switch it off only with an absolute or \
                     automatic threshold",
                ));
            }
            let h = sample_spacing(field, params.spacing)?;
            let t = 1.0 / (n * h);
            require_positive("threshold", t)?;
            let flags: Vec<bool> = (0..field.len())
                .into_par_iter()
                .map(|i| valid(i) && largest_principal(field, i) > t)
                .collect();
            let flags = extend_to_neighbours(field, &flags, h);
            Ok(FeatureFlags::new(
                flags,
                FeatureRule::LargestPrincipal,
                t,
                Some(h),
            ))
        }
    }
}

/// The flags extended to the valid samples next to a flagged one: the 26 (8 in 2D) grid
/// neighbours of a level-set sample, the vertices sharing a triangle with a mesh vertex, the
/// listed neighbours of a point within two sample spacings `spacing`. A field without
/// adjacency keeps its flags.
///
/// Why the resolution rules extend: a discretized sharp edge spreads its curvature over the
/// width of the estimator's stencil, and the samples at its tails — often the ones a cell from
/// the edge — get values below any threshold that keeps smooth surfaces unflagged, down to
/// exactly zero where the stencil's terms that see the edge are multiplied by a zero gradient
/// component (a grid-aligned trench) or a mesh vertex's ring lies in one face. Those samples are
/// as close to the edge as the flagged ones; flagging the neighbours puts the whole band of the
/// edge, and nothing more than a spacing beyond it, in the flags (docs/detection.md has the
/// measurements).
pub fn extend_to_neighbours(field: &CurvatureField, flags: &[bool], spacing: f64) -> Vec<bool> {
    let valid = |i: usize| field.quality[i].is_valid();
    let mut out = flags.to_vec();
    match &field.adjacency {
        SampleAdjacency::None => {}
        SampleAdjacency::Grid(grid) => {
            let near = GridMarks::around_flagged(grid, field.dimension, flags);
            const CHUNK: usize = 4096;
            out.par_chunks_mut(CHUNK)
                .zip(grid.indices.par_chunks(CHUNK))
                .enumerate()
                .for_each(|(c, (flags, indices))| {
                    // samples come tile by tile: one map lookup per run of the same tile
                    let mut last: Option<([i64; 3], Option<&[u64; 8]>)> = None;
                    for (k, (f, &index)) in flags.iter_mut().zip(indices).enumerate() {
                        if *f || !valid(c * CHUNK + k) {
                            continue;
                        }
                        let (tile, word, bit) = GridMarks::split(index);
                        let bits = match last {
                            Some((t, bits)) if t == tile => bits,
                            _ => {
                                let bits = near.tiles.get(&tile);
                                last = Some((tile, bits));
                                bits
                            }
                        };
                        *f = bits.is_some_and(|b| b[word] & bit != 0);
                    }
                });
        }
        SampleAdjacency::Triangles(triangles) => {
            let touched: Vec<u32> = triangles
                .par_iter()
                .filter(|t| {
                    t.iter()
                        .any(|&v| flags.get(v as usize).copied().unwrap_or(false))
                })
                .flat_map_iter(|t| t.iter().copied())
                .collect();
            for v in touched {
                if let Some(f) = out.get_mut(v as usize) {
                    *f = *f || valid(v as usize);
                }
            }
        }
        SampleAdjacency::Neighbours(lists) => {
            let reach = 2.0 * spacing;
            let close =
                |i: usize, j: usize| (field.positions[i] - field.positions[j]).norm() <= reach;
            let n = lists.len().min(field.len());
            let listed: Vec<u32> = (0..n)
                .into_par_iter()
                .filter(|&i| flags[i])
                .flat_map_iter(|i| {
                    lists
                        .of(i)
                        .iter()
                        .copied()
                        .filter(move |&j| (j as usize) < flags.len() && close(i, j as usize))
                })
                .collect();
            out[..n].par_iter_mut().enumerate().for_each(|(i, f)| {
                *f = *f
                    || (valid(i)
                        && lists.of(i).iter().any(|&j| {
                            flags.get(j as usize).copied().unwrap_or(false) && close(i, j as usize)
                        }));
            });
            for j in listed {
                out[j as usize] = out[j as usize] || valid(j as usize);
            }
        }
    }
    out
}

/// The grid indices within one step (in every axis) of a flagged sample, as bits of 8³ tiles
/// (8² in 2D) in a map from tile to its bits: the flagged samples are a few percent of a field
/// and lie in runs of the same tile, so this costs in proportion to them, and the test of every
/// sample one bit test in the tile it shares with its predecessors.
struct GridMarks {
    tiles: FxHashMap<[i64; 3], [u64; 8]>,
}

impl GridMarks {
    const EDGE: i64 = 8;

    fn split(index: [i64; 3]) -> ([i64; 3], usize, u64) {
        let tile = index.map(|c| c.div_euclid(Self::EDGE));
        let local = index.map(|c| c.rem_euclid(Self::EDGE) as usize);
        (tile, local[2], 1u64 << (local[0] + 8 * local[1]))
    }

    fn around_flagged(grid: &GridSamples, dimension: u8, flags: &[bool]) -> GridMarks {
        let z_reach = if dimension == 2 { 0 } else { 1 };
        let mut tiles: FxHashMap<[i64; 3], [u64; 8]> = FxHashMap::default();
        for (&[x, y, z], _) in grid.indices.iter().zip(flags).filter(|(_, f)| **f) {
            for dz in -z_reach..=z_reach {
                for dy in -1..=1 {
                    for dx in -1..=1 {
                        let (Some(a), Some(b), Some(c)) =
                            (x.checked_add(dx), y.checked_add(dy), z.checked_add(dz))
                        else {
                            continue;
                        };
                        let (tile, word, bit) = Self::split([a, b, c]);
                        tiles.entry(tile).or_insert([0; 8])[word] |= bit;
                    }
                }
            }
        }
        GridMarks { tiles }
    }
}

/// Whether each sample is valid with a [`feature_strength`] above `t`.
fn above(field: &CurvatureField, t: f64, gaussian_test: bool) -> Vec<bool> {
    (0..field.len())
        .into_par_iter()
        .map(|i| field.quality[i].is_valid() && feature_strength(field, i, gaussian_test) > t)
        .collect()
}

fn require_positive(name: &'static str, value: f64) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(Error::parameter(
            name,
            format!("must be a positive finite number, got {value}"),
        ))
    }
}

/// Robust spread: how many scaled median absolute deviations above the median a feature must
/// lie (the scale 1.4826 makes the MAD estimate the standard deviation of Gaussian noise).
const NOISE_DEVIATIONS: f64 = 8.0;
/// A feature must also bend at least twice as much as the typical sample.
const TYPICAL_FACTOR: f64 = 2.0;
/// And its radius of curvature must be below this many sample spacings.
const FLOOR_CELLS: f64 = 100.0;

/// The automatic threshold of [`Threshold::Auto`] on the strengths `s` of the valid samples
/// ([`feature_strength`]): `t = max(m + 8·1.4826·MAD, 2m, 1/(100·Δx))`, with `m` the median
/// of `s` and MAD its median absolute deviation.
///
/// Why it separates discretization noise from features: features are a minority of the
/// samples (edges and corners are one-dimensional on a two-dimensional surface), so the median
/// and the MAD describe the smooth rest, and its noise stays within a few MADs of the median.
/// A sphere (or any smooth surface bending evenly) has a narrow distribution around 1/R:
/// nothing is twice the typical curvature, so nothing is flagged, at any radius. A trench's
/// flats have `m ≈ 0` and MAD ≈ 0 (exact zeros, or rounding noise): the floor
/// `1/(100·Δx)` — a radius of a hundred sample spacings — keeps that noise unflagged while the
/// edges, with curvatures of order 1/Δx, stand a hundred times above it.
pub fn auto_threshold(field: &CurvatureField, gaussian_test: bool, spacing: f64) -> Result<f64> {
    require_positive("spacing", spacing)?;
    let mut strengths: Vec<f64> = (0..field.len())
        .into_par_iter()
        .filter(|&i| field.quality[i].is_valid())
        .map(|i| feature_strength(field, i, gaussian_test))
        .collect();
    if strengths.is_empty() {
        return Err(no_valid_samples(field));
    }
    let median = median_of(&mut strengths);
    strengths
        .par_iter_mut()
        .for_each(|s| *s = (*s - median).abs());
    let mad = median_of(&mut strengths);
    let t = (median + NOISE_DEVIATIONS * 1.4826 * mad)
        .max(TYPICAL_FACTOR * median)
        .max(1.0 / (FLOOR_CELLS * spacing));
    require_positive("threshold", t)?;
    Ok(t)
}

/// The median of `values` (reordered), which must not be empty.
fn median_of(values: &mut [f64]) -> f64 {
    let middle = values.len() / 2;
    *values.select_nth_unstable_by(middle, f64::total_cmp).1
}
