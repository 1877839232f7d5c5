//! Point-cloud curvature: neighbourhoods, oriented normals, n-jet fitting (thesis §3.2).
//!
//! The pipeline for every point `p`:
//! 1. its neighbourhood ([`Neighbourhood`]: k nearest, a radius, or k within a radius) from one
//!    index ([`NeighbourIndex`]: a cell grid for k nearest, a k-d tree otherwise), both in
//!    [`crate::spatial`];
//! 2. a PCA normal (thesis §3.2; the covariance's smallest eigenvector) given a consistent sign
//!    ([`Orientation`]; outward on closed surfaces by default);
//! 3. a least-squares jet of degree 2–4 of the height function over the tangent plane (Cazals &
//!    Pouget 2005), whose fundamental forms give κ1, κ2 with directions, H and K, signed by the
//!    oriented normal: a sphere of radius R with outward normals has H = +1/R.
//!
//! In 2D the same steps fit a polynomial curve and give its curvature κ (stored as H and κ1,
//! with K = κ2 = 0, the [`CurvatureField`] convention for `dimension = 2`).
//!
//! ```
//! use curvkit::curvature::point_cloud::{estimate, PointCloudCurvatureParams};
//! use curvkit::shapes::{sample, Sphere};
//! use curvkit::surface::point_cloud::PointCloud;
//! use curvkit::{NoProgress, Vec3};
//!
//! let sphere = Sphere::new(Vec3::zeros(), 2.0)?;
//! let cloud = PointCloud::from_points(&sample::uniform(&sphere, 3000))?;
//! let field = estimate(&cloud, &PointCloudCurvatureParams::default(), &NoProgress)?;
//! let mean_h = field.mean.iter().sum::<f64>() / field.len() as f64;
//! assert!((mean_h - 0.5).abs() < 0.01); // H = +1/R with outward normals
//! # Ok::<(), curvkit::Error>(())
//! ```
//!
//! Besides the standard fields the result carries extra point data: `JetResidual` (RMS fit
//! residual, world units), `JetCondition` (condition estimate of the scaled Vandermonde matrix),
//! `NeighbourhoodRadius` (world units), `SurfaceVariation` (PCL's unitless "curvature", for
//! comparison), and every extra field of the input cloud unchanged. Its
//! [`adjacency`](CurvatureField::adjacency) is [`SampleAdjacency::Neighbours`], the lists the
//! fit used.

pub(crate) mod eigen;
#[doc(hidden)]
pub mod jet;
mod normals;

use rayon::prelude::*;

pub use normals::Orientation;
#[doc(hidden)]
pub use normals::{OrientationInputs, PcaNormals, orient_normals, pca_normals};

use crate::spatial::{NeighbourIndex, Neighbourhood, Neighbours};
use crate::surface::point_cloud::PointCloud;
use crate::{
    CurvatureField, Error, FieldLayout, Parts, Progress, Quality, Result, Sample, SampleAdjacency,
    Vec3,
};

/// Parameters of [`estimate`] and [`estimate_multi_scale`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointCloudCurvatureParams {
    /// Neighbourhood of the normal estimate and of the jet fit. Default `Nearest { k: 20 }`.
    pub neighbourhood: Neighbourhood,
    /// Jet degree, 2 to 4. Default 2: on clean data d = 3 or 4 converge faster (see the tests),
    /// but they need more neighbours (10 and 15 unknowns) and amplify noise.
    pub degree: usize,
    /// How normals get their sign. Default [`Orientation::MinimumSpanningTree`] (outward on
    /// closed surfaces).
    pub orientation: Orientation,
    /// PCA ambiguity threshold on `λ₀/λ₁`: a normal is [`Quality::AMBIGUOUS_NORMAL`] where the
    /// two smallest covariance eigenvalues are closer than that. Default 0.5.
    pub ambiguity_ratio: f64,
    /// Condition estimate of the scaled fit above which a point is flagged
    /// [`Quality::ILL_CONDITIONED`]. Default 10⁶: a well spread neighbourhood gives 10–10³.
    pub max_condition: f64,
}

impl Default for PointCloudCurvatureParams {
    fn default() -> Self {
        PointCloudCurvatureParams {
            neighbourhood: Neighbourhood::default(),
            degree: 2,
            orientation: Orientation::default(),
            ambiguity_ratio: 0.5,
            max_condition: 1e6,
        }
    }
}

impl PointCloudCurvatureParams {
    fn fit_settings(&self, dimension: u8) -> jet::FitSettings {
        jet::FitSettings {
            degree: self.degree,
            dimension,
            max_condition: self.max_condition,
        }
    }
}

/// Parameters of [`estimate_normals`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NormalParams {
    /// Default `Nearest { k: 20 }`.
    pub neighbourhood: Neighbourhood,
    /// Default [`Orientation::MinimumSpanningTree`].
    pub orientation: Orientation,
    /// Default 0.5 (see [`PointCloudCurvatureParams::ambiguity_ratio`]).
    pub ambiguity_ratio: f64,
    /// `None` (default): PCA normals. `Some(d)`, d = 1…4: the normal of a degree-d jet fitted
    /// in the PCA frame, more accurate on curved surfaces (Cazals & Pouget 2005).
    pub jet_degree: Option<usize>,
}

impl Default for NormalParams {
    fn default() -> Self {
        NormalParams {
            neighbourhood: Neighbourhood::default(),
            orientation: Orientation::default(),
            ambiguity_ratio: 0.5,
            jet_degree: None,
        }
    }
}

/// Oriented normals of a cloud.
#[derive(Debug, Clone, PartialEq)]
pub struct NormalEstimate {
    /// Unit normals (z = 0 in 2D), zero where the quality is invalid.
    pub normals: Vec<Vec3>,
    /// Per-point quality: PCA ambiguity, too few neighbours, orientation doubts.
    pub quality: Vec<Quality>,
    /// Unitless surface variation λ₀/Σλ (Pauly et al. 2002; PCL's "curvature").
    pub surface_variation: Vec<f64>,
}

fn check_ambiguity(ratio: f64) -> Result<()> {
    if ratio > 0.0 && ratio <= 1.0 {
        Ok(())
    } else {
        Err(Error::parameter(
            "ambiguity_ratio",
            format!("must lie in (0, 1], got {ratio}"),
        ))
    }
}

/// A neighbourhood of `k` points on a cloud of no more than `k` points is every point, for every
/// point: a parameter that cannot be served, refused before the `n × k` lists are allocated
/// (the bound [`MAX_NEIGHBOURS`](crate::spatial::MAX_NEIGHBOURS) is checked by
/// [`Neighbourhood::validate`]).
fn check_size(cloud: &PointCloud, hood: &Neighbourhood) -> Result<()> {
    hood.validate()?;
    if let Neighbourhood::Nearest { k } | Neighbourhood::NearestWithin { k, .. } = *hood {
        if k >= cloud.len() {
            return Err(Error::parameter(
                "k",
                format!(
                    "must be below the cloud's {} points, got k = {k}",
                    cloud.len()
                ),
            ));
        }
    }
    Ok(())
}

/// Oriented normals of every point of `cloud`.
pub fn estimate_normals(
    cloud: &PointCloud,
    params: &NormalParams,
    progress: &dyn Progress,
) -> Result<NormalEstimate> {
    check_size(cloud, &params.neighbourhood)?;
    check_ambiguity(params.ambiguity_ratio)?;
    if let Some(d) = params.jet_degree {
        if !(1..=jet::MAX_DEGREE).contains(&d) {
            return Err(Error::parameter(
                "jet_degree",
                format!("must be 1 to 4, got {d}"),
            ));
        }
    }
    let index = NeighbourIndex::build(cloud)?;
    let nb = index.query(&params.neighbourhood, progress)?;
    let points = cloud.points();
    let mut pca = pca_normals(
        &points,
        cloud.dimension(),
        &nb,
        params.ambiguity_ratio,
        progress,
    );
    crate::progress::checkpoint(progress)?;
    if let Some(degree) = params.jet_degree {
        let settings = jet::FitSettings {
            degree,
            dimension: cloud.dimension(),
            max_condition: f64::INFINITY,
        };
        let jets = fit_jets(
            &points,
            &nb,
            &pca.normals,
            &pca.quality,
            &settings,
            progress,
        );
        for (i, jc) in jets.iter().enumerate() {
            if jc.quality.is_valid() && pca.quality[i].is_valid() {
                pca.normals[i] = jc.normal;
            }
        }
        crate::progress::checkpoint(progress)?;
    }
    let input = cloud.normals();
    let inputs = OrientationInputs {
        normals: input.as_deref(),
        viewpoints: cloud.viewpoints(),
    };
    orient_normals(
        &points,
        &mut pca.normals,
        &mut pca.quality,
        &nb,
        params.orientation,
        inputs,
        progress,
    )?;
    Ok(NormalEstimate {
        normals: pca.normals,
        quality: pca.quality,
        surface_variation: pca.surface_variation,
    })
}

/// Curvature of every point of `cloud` from degree-`params.degree` jets.
///
/// Errors: parameters out of range, a `k` not below the cloud's number of points or above
/// [`MAX_NEIGHBOURS`](crate::spatial::MAX_NEIGHBOURS), a `k` below
/// the `(d+1)(d+2)/2` points a degree-`d` jet needs (`d + 1` in 2D), or orientation from input
/// normals on a cloud without them. Points whose neighbourhood is too small (radius queries) or
/// degenerate are flagged and zeroed, never NaN.
///
/// ```
/// use curvkit::curvature::point_cloud::{PointCloudCurvatureParams, estimate};
/// use curvkit::shapes::{Torus, sample};
/// use curvkit::spatial::Neighbourhood;
/// use curvkit::surface::point_cloud::PointCloud;
/// use curvkit::NoProgress;
///
/// // points on a torus: κ1 = 1/minor = 2.5 around the tube, normals oriented outward
/// let torus = Torus::new(1.0, 0.4)?;
/// let cloud = PointCloud::from_points(&sample::uniform(&torus, 5000))?;
/// let params = PointCloudCurvatureParams {
///     neighbourhood: Neighbourhood::Nearest { k: 20 },
///     ..Default::default()
/// };
/// let field = estimate(&cloud, &params, &NoProgress)?;
/// let good = (0..field.len()).filter(|&i| (field.principal_first[i] - 2.5).abs() < 0.1);
/// assert!(good.count() > field.len() * 9 / 10);
/// # Ok::<(), curvkit::Error>(())
/// ```
pub fn estimate(
    cloud: &PointCloud,
    params: &PointCloudCurvatureParams,
    progress: &dyn Progress,
) -> Result<CurvatureField> {
    let mut fields = estimate_multi_scale(cloud, params, &[params.neighbourhood], progress)?;
    Ok(fields.remove(0))
}

/// Curvature at several neighbourhood sizes in one call: one k-d tree, one set of oriented
/// normals (from `params.neighbourhood`), one jet fit per point and scale; all k-nearest
/// scales share one query (the smaller lists are prefixes of the largest). Returns one field per
/// entry of `scales`, in that order; each field's `method` names its scale and its adjacency
/// holds that scale's lists.
///
/// The orientation runs alongside the jet fits and reports no progress stage of its own.
pub fn estimate_multi_scale(
    cloud: &PointCloud,
    params: &PointCloudCurvatureParams,
    scales: &[Neighbourhood],
    progress: &dyn Progress,
) -> Result<Vec<CurvatureField>> {
    if !(2..=jet::MAX_DEGREE).contains(&params.degree) {
        return Err(Error::parameter(
            "degree",
            format!(
                "curvature needs a jet of degree 2 to 4, got {}",
                params.degree
            ),
        ));
    }
    check_ambiguity(params.ambiguity_ratio)?;
    params
        .orientation
        .check(cloud.normals_flat().is_some(), cloud.viewpoints().is_some())?;
    if params.max_condition.is_nan() || params.max_condition <= 1.0 {
        return Err(Error::parameter("max_condition", "must be above 1"));
    }
    if scales.is_empty() {
        return Err(Error::parameter(
            "scales",
            "give at least one neighbourhood",
        ));
    }
    let needed = params.fit_settings(cloud.dimension()).terms();
    for hood in std::iter::once(&params.neighbourhood).chain(scales) {
        check_size(cloud, hood)?;
        if let Neighbourhood::Nearest { k } | Neighbourhood::NearestWithin { k, .. } = *hood {
            if k < needed {
                return Err(Error::parameter(
                    "k",
                    format!(
                        "a degree-{} jet needs at least {needed} neighbours, got k = {k}",
                        params.degree
                    ),
                ));
            }
        }
    }

    let points = cloud.points();
    let index = match params.neighbourhood {
        Neighbourhood::Nearest { k } => NeighbourIndex::build_for(cloud, k)?,
        _ => NeighbourIndex::build(cloud)?,
    };
    let base = index.query(&params.neighbourhood, progress)?;
    let pca = pca_normals(
        &points,
        cloud.dimension(),
        &base,
        params.ambiguity_ratio,
        progress,
    );
    crate::progress::checkpoint(progress)?;
    let input = cloud.normals();
    // A jet does not depend on the sign of its frame's normal (flipping it flips the heights,
    // so H, κ1, κ2 and the normal change sign and K does not), so the jets are fitted in the
    // frames of the unoriented PCA normals while the orientation — sequential for a spanning
    // tree — runs beside them, and each field is re-signed afterwards. The orientation reports
    // no progress (one bar at a time, and the fits take longer) but stops when cancelled.
    let mut oriented = pca.normals.clone();
    let mut oriented_quality = pca.quality.clone();
    let (orientation, fitted) = rayon::join(
        || {
            orient_normals(
                &points,
                &mut oriented,
                &mut oriented_quality,
                &base,
                params.orientation,
                OrientationInputs {
                    normals: input.as_deref(),
                    viewpoints: cloud.viewpoints(),
                },
                &crate::progress::CancelOnly(progress),
            )
        },
        || {
            fit_scales(
                cloud, &points, &index, &base, &pca, params, scales, progress,
            )
        },
    );
    orientation?;
    let mut fields = fitted?;
    crate::progress::checkpoint(progress)?;
    let flipped: Vec<bool> = pca
        .normals
        .par_iter()
        .zip(&oriented)
        .map(|(raw, oriented)| raw.dot(oriented) < 0.0)
        .collect();
    // The fields of the base neighbourhood share its lists: the last takes them, any other a copy.
    let mut base = Some(base);
    let last_base = scales.iter().rposition(|h| *h == params.neighbourhood);
    for (s, field) in fields.iter_mut().enumerate() {
        reorient(field, &flipped, &oriented_quality);
        field.extra.extend(cloud.fields().iter().cloned());
        if scales[s] == params.neighbourhood {
            let lists = if Some(s) == last_base {
                base.take()
            } else {
                base.clone()
            };
            field.adjacency = lists.map_or(SampleAdjacency::None, SampleAdjacency::Neighbours);
        }
        field.validate()?;
    }
    Ok(fields)
}

/// The fields of every scale of [`estimate_multi_scale`], in the frames of the (unoriented)
/// `pca` normals, without the input's fields. Each field's adjacency holds the lists its scale
/// was fitted on, except for the scales of `base`, which the caller still needs.
#[allow(clippy::too_many_arguments)]
fn fit_scales(
    cloud: &PointCloud,
    points: &[Vec3],
    index: &NeighbourIndex,
    base: &Neighbours,
    pca: &PcaNormals,
    params: &PointCloudCurvatureParams,
    scales: &[Neighbourhood],
    progress: &dyn Progress,
) -> Result<Vec<CurvatureField>> {
    let settings = params.fit_settings(cloud.dimension());
    // k-nearest scales are prefixes of the largest k-nearest list (lists are sorted by
    // distance), so one query serves all of them.
    let largest_k = std::iter::once(&params.neighbourhood)
        .chain(scales)
        .filter_map(|h| match *h {
            Neighbourhood::Nearest { k } => Some(k),
            _ => None,
        })
        .max();
    let mut widest = match largest_k {
        Some(k) if scales.iter().any(|h| *h != params.neighbourhood) => {
            if params.neighbourhood == (Neighbourhood::Nearest { k }) {
                None
            } else {
                Some(index.query(&Neighbourhood::Nearest { k }, progress)?)
            }
        }
        _ => None,
    };
    // The last scale cut from the widest list takes it whole when it keeps every entry.
    let from_widest = |h: &Neighbourhood| {
        *h != params.neighbourhood && matches!(h, Neighbourhood::Nearest { .. })
    };
    let last_from_widest = scales.iter().rposition(from_widest);
    let mut out = Vec::with_capacity(scales.len());
    for (s, hood) in scales.iter().enumerate() {
        let lists = if *hood == params.neighbourhood {
            None
        } else if let Neighbourhood::Nearest { k } = *hood {
            match widest.take_if(|w| Some(s) == last_from_widest && k >= w.max_len()) {
                Some(whole) => Some(whole),
                None => Some(widest.as_ref().unwrap_or(base).truncated(k)),
            }
        } else {
            Some(index.query(hood, progress)?)
        };
        let mut field = fit_into_field(
            points,
            lists.as_ref().unwrap_or(base),
            pca,
            &settings,
            hood,
            progress,
        );
        field.adjacency = lists.map_or(SampleAdjacency::None, SampleAdjacency::Neighbours);
        out.push(field);
    }
    Ok(out)
}

/// Re-signs a field fitted in the frames of the unoriented PCA normals where orientation
/// `flipped` the normal: its normal, H and principal curvatures change sign and K does not; in
/// 3D κ1 and κ2 also trade places with their directions (the larger of −κ1 and −κ2 is −κ2),
/// which keeps `d2 = n × d1`. Only valid samples carry values to re-sign. The orientation's
/// flags (`quality`, the PCA flags and what orientation added) join the field's.
fn reorient(field: &mut CurvatureField, flipped: &[bool], quality: &[Quality]) {
    field
        .quality
        .par_iter_mut()
        .zip(quality)
        .for_each(|(q, &oriented)| *q |= oriented);
    let flips = |q: &Quality, &f: &bool| f && q.is_valid();
    field
        .normals
        .par_iter_mut()
        .zip(flipped)
        .for_each(|(n, &f)| {
            if f {
                *n = -*n;
            }
        });
    let surface = field.dimension == 3;
    field
        .mean
        .par_iter_mut()
        .zip(field.principal_first.par_iter_mut())
        .zip(field.principal_second.par_iter_mut())
        .zip(field.quality.par_iter().zip(flipped))
        .for_each(|(((h, k1), k2), (q, f))| {
            if flips(q, f) {
                *h = -*h;
                if surface {
                    (*k1, *k2) = (-*k2, -*k1);
                } else {
                    *k1 = -*k1;
                }
            }
        });
    if let Some(d) = field.directions.as_mut() {
        d.first
            .par_iter_mut()
            .zip(d.second.par_iter_mut())
            .zip(field.quality.par_iter().zip(flipped))
            .for_each(|((d1, d2), (q, f))| {
                if flips(q, f) {
                    std::mem::swap(d1, d2);
                }
            });
    }
}

/// Jets of every point over its neighbour list, in parallel, in the frame of its (oriented)
/// normal; points whose normal quality is invalid are not fitted and keep that quality. The
/// jet stage of [`estimate`] alone, for benchmarks and tests.
#[doc(hidden)]
pub fn fit_jets(
    points: &[Vec3],
    nb: &Neighbours,
    normals: &[Vec3],
    normal_quality: &[Quality],
    settings: &jet::FitSettings,
    progress: &dyn Progress,
) -> Vec<Sample> {
    const CHUNK: usize = 2048;
    let n = points.len();
    progress.start("jets", n as u64);
    let mut out = vec![Sample::default(); n];
    out.par_chunks_mut(CHUNK).enumerate().for_each_init(
        jet::Workspace::default,
        |ws, (c, chunk)| {
            if progress.cancelled() {
                return;
            }
            for (j, slot) in chunk.iter_mut().enumerate() {
                let i = c * CHUNK + j;
                *slot = fit_or_skip(points, nb, normals, normal_quality, i, settings, ws).0;
            }
            progress.advance(chunk.len() as u64);
        },
    );
    progress.finish();
    out
}

/// The jet of point `i`, or, when its normal's quality is invalid, no fit and that quality.
#[inline]
fn fit_or_skip(
    points: &[Vec3],
    nb: &Neighbours,
    normals: &[Vec3],
    normal_quality: &[Quality],
    i: usize,
    settings: &jet::FitSettings,
    ws: &mut jet::Workspace,
) -> (Sample, jet::JetDiagnostics) {
    if normal_quality[i].is_valid() {
        jet::fit_point(points, nb.of(i), normals[i], settings, ws)
    } else {
        (
            Sample::invalid(points[i], normal_quality[i]),
            jet::JetDiagnostics::default(),
        )
    }
}

/// Extra columns of every field, in [`crate::Rows::put_extra`]'s numbering; the input cloud's
/// own fields follow them.
const EXTRAS: [&str; 4] = [
    "JetResidual",
    "JetCondition",
    "NeighbourhoodRadius",
    "SurfaceVariation",
];

/// The jets of every point (as [`fit_jets`]) written straight into a [`CurvatureField`] by
/// the field's one writer ([`CurvatureField::par_fill`]): no per-point intermediate and no
/// serial assembly pass. Invalid points keep their PCA normal and zero values. The input's
/// fields and the adjacency are left to the caller.
fn fit_into_field(
    points: &[Vec3],
    nb: &Neighbours,
    pca: &PcaNormals,
    settings: &jet::FitSettings,
    hood: &Neighbourhood,
    progress: &dyn Progress,
) -> CurvatureField {
    const CHUNK: usize = 2048;
    let n = points.len();
    progress.start("jets", n as u64);
    let layout = FieldLayout {
        dimension: settings.dimension,
        method: format!("point-cloud/jet-d{}/{}", settings.degree, hood.label()),
        sample_positions: false,
        directions: settings.dimension == 3,
        extras: EXTRAS.to_vec(),
        grid: None,
    };
    let mut field = CurvatureField::with_layout(&layout, n);
    field.par_fill(
        Parts::Chunks(CHUNK),
        jet::Workspace::default,
        |ws, _, rows| {
            if progress.cancelled() {
                return;
            }
            for j in 0..rows.len() {
                let i = rows.start() + j;
                let (jet, diagnostics) =
                    fit_or_skip(points, nb, &pca.normals, &pca.quality, i, settings, ws);
                let quality = jet.quality | pca.quality[i];
                let (sample, diagnostics) = if quality.is_valid() {
                    (Sample { quality, ..jet }, diagnostics)
                } else {
                    let sample = Sample {
                        normal: pca.normals[i],
                        ..Sample::invalid(points[i], quality)
                    };
                    (sample, jet::JetDiagnostics::default())
                };
                rows.put(j, &sample);
                rows.put_extra(0, j, diagnostics.residual);
                rows.put_extra(1, j, diagnostics.condition);
                rows.put_extra(2, j, diagnostics.radius);
                rows.put_extra(3, j, pca.surface_variation[i]);
            }
            progress.advance(rows.len() as u64);
        },
    );
    progress.finish();
    field
}
