//! Point-cloud curvature: neighbourhoods, oriented normals, n-jet fitting (thesis §3.2).
//!
//! The pipeline for every point `p`:
//! 1. its neighbourhood ([`Neighbourhood`]: k nearest, a radius, or k within a radius) from one
//!    index ([`NeighbourIndex`]: a cell grid for k nearest, a k-d tree otherwise);
//! 2. a PCA normal ([`pca_normals`]) given a consistent sign ([`Orientation`]; outward on
//!    closed surfaces by default);
//! 3. a least-squares jet of degree 2–4 of the height function over the tangent plane
//!    ([`jet`]), whose fundamental forms give κ1, κ2 with directions, H and K, signed by the
//!    oriented normal: a sphere of radius R with outward normals has H = +1/R.
//!
//! In 2D the same steps fit a polynomial curve and give its curvature κ (stored as H and κ1,
//! with K = κ2 = 0, the [`CurvatureField`] convention for `dimension = 2`).
//!
//! ```
//! use curvkit::curvature::point_cloud::{curvature, PointCloudCurvatureParams};
//! use curvkit::shapes::{sample, Sphere};
//! use curvkit::surface::point_cloud::PointCloud;
//! use curvkit::{NoProgress, Vec3};
//!
//! let sphere = Sphere::new(Vec3::zeros(), 2.0)?;
//! let cloud = PointCloud::from_points(&sample::uniform(&sphere, 3000))?;
//! let field = curvature(&cloud, &PointCloudCurvatureParams::default(), &NoProgress)?;
//! let mean_h = field.mean.iter().sum::<f64>() / field.len() as f64;
//! assert!((mean_h - 0.5).abs() < 0.01); // H = +1/R with outward normals
//! # Ok::<(), curvkit::Error>(())
//! ```
//!
//! Besides the standard fields the result carries extra point data: `JetResidual` (RMS fit
//! residual, world units), `JetCondition` (condition estimate of the scaled Vandermonde matrix),
//! `NeighbourhoodRadius` (world units), `SurfaceVariation` (PCL's unitless "curvature", for
//! comparison), and every extra field of the input cloud unchanged.

pub mod eigen;
pub mod jet;
pub mod neighbours;
pub mod normals;

use rayon::prelude::*;

pub use neighbours::{NeighbourIndex, Neighbourhood, Neighbours};
pub use normals::{Orientation, PcaNormals, orient_normals, pca_normals};

use crate::surface::point_cloud::PointCloud;
use crate::{
    CurvatureField, Error, PrincipalDirections, Progress, Quality, Result, ScalarField, Vec3,
};

/// Parameters of [`curvature`] and [`curvature_multi_scale`].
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
    /// PCA ambiguity threshold on `λ₀/λ₁` (see [`pca_normals`]). Default 0.5.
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
    /// Default 0.5 (see [`pca_normals`]).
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
    pub quality: Vec<Quality>,
    /// Unitless surface variation λ₀/Σλ (see [`PcaNormals`]).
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

/// `Nearest { k }` with more neighbours than points is bad input, not a per-point flag.
fn check_size(cloud: &PointCloud, hood: &Neighbourhood) -> Result<()> {
    hood.validate()?;
    if let Neighbourhood::Nearest { k } = *hood {
        if k > cloud.len() {
            return Err(Error::InvalidInput(format!(
                "the cloud has {} points, fewer than k = {k} neighbours",
                cloud.len()
            )));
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
    }
    let input = cloud.normals();
    orient_normals(
        &points,
        &mut pca.normals,
        &mut pca.quality,
        &nb,
        params.orientation,
        input.as_deref(),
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
/// Errors: parameters out of range, `Nearest { k }` with `k` larger than the cloud, a `k` below
/// the `(d+1)(d+2)/2` points a degree-`d` jet needs (`d + 1` in 2D), or orientation from input
/// normals on a cloud without them. Points whose neighbourhood is too small (radius queries) or
/// degenerate are flagged and zeroed, never NaN.
pub fn curvature(
    cloud: &PointCloud,
    params: &PointCloudCurvatureParams,
    progress: &dyn Progress,
) -> Result<CurvatureField> {
    let mut fields = curvature_multi_scale(cloud, params, &[params.neighbourhood], progress)?;
    Ok(fields.remove(0))
}

/// Curvature at several neighbourhood sizes in one call: one k-d tree, one set of oriented
/// normals (from `params.neighbourhood`), one jet fit per point and scale; all k-nearest
/// scales share one query (the smaller lists are prefixes of the largest). Returns one field per
/// entry of `scales`, in that order; each field's `method` names its scale.
///
/// The orientation runs alongside the jet fits and reports no progress stage of its own.
pub fn curvature_multi_scale(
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
    params.orientation.check(cloud.normals_flat().is_some())?;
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

    let mut points = cloud.points();
    let index = match params.neighbourhood {
        Neighbourhood::Nearest { k } => NeighbourIndex::build_for(cloud, k)?,
        _ => NeighbourIndex::build(cloud)?,
    };
    let base = index.query(&params.neighbourhood, progress)?;
    let mut pca = pca_normals(
        &points,
        cloud.dimension(),
        &base,
        params.ambiguity_ratio,
        progress,
    );
    let input = cloud.normals();
    // A jet does not depend on the sign of its frame's normal (flipping it flips the heights,
    // so H, κ1, κ2 and the normal change sign and K does not), so the jets are fitted in the
    // frames of the unoriented PCA normals while the orientation — sequential for a spanning
    // tree — runs beside them, and each field is re-signed afterwards. The orientation reports
    // no progress: one bar at a time, and the fits take longer.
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
                input.as_deref(),
                &crate::NoProgress,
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
    let flipped: Vec<bool> = pca
        .normals
        .par_iter()
        .zip(&oriented)
        .map(|(raw, oriented)| raw.dot(oriented) < 0.0)
        .collect();
    let mut variation = std::mem::take(&mut pca.surface_variation);
    let count = fields.len();
    for (s, field) in fields.iter_mut().enumerate() {
        reorient(field, &flipped, &oriented_quality);
        // The last field takes the points and the surface variation instead of copies.
        let (positions, values) = if s + 1 == count {
            (std::mem::take(&mut points), std::mem::take(&mut variation))
        } else {
            (points.clone(), variation.clone())
        };
        field.positions = positions;
        field.extra.push(ScalarField {
            name: "SurfaceVariation".into(),
            values,
        });
        field.extra.extend(cloud.fields().iter().cloned());
        field.validate()?;
    }
    Ok(fields)
}

/// The fields of every scale of [`curvature_multi_scale`], in the frames of the (unoriented)
/// `pca` normals, without positions, surface variation or the input's fields.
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
    let widest = match largest_k {
        Some(k) if scales.iter().any(|h| *h != params.neighbourhood) => {
            if params.neighbourhood == (Neighbourhood::Nearest { k }) {
                None
            } else {
                Some(index.query(&Neighbourhood::Nearest { k }, progress)?)
            }
        }
        _ => None,
    };
    let mut out = Vec::with_capacity(scales.len());
    for hood in scales {
        let owned;
        let nb = if *hood == params.neighbourhood {
            base
        } else if let Neighbourhood::Nearest { k } = *hood {
            owned = widest.as_ref().unwrap_or(base).truncated(k);
            &owned
        } else {
            owned = index.query(hood, progress)?;
            &owned
        };
        out.push(fit_into_field(
            cloud, points, nb, pca, &settings, hood, progress,
        ));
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
/// building block of [`curvature`], public for callers that bring their own neighbourhoods or
/// normals.
pub fn fit_jets(
    points: &[Vec3],
    nb: &Neighbours,
    normals: &[Vec3],
    normal_quality: &[Quality],
    settings: &jet::FitSettings,
    progress: &dyn Progress,
) -> Vec<jet::JetCurvature> {
    const CHUNK: usize = 2048;
    let n = points.len();
    progress.start("jets", n as u64);
    let mut out = vec![jet::JetCurvature::default(); n];
    out.par_chunks_mut(CHUNK).enumerate().for_each_init(
        jet::Workspace::default,
        |ws, (c, chunk)| {
            for (j, slot) in chunk.iter_mut().enumerate() {
                let i = c * CHUNK + j;
                *slot = fit_or_skip(points, nb, normals, normal_quality, i, settings, ws);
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
) -> jet::JetCurvature {
    if normal_quality[i].is_valid() {
        jet::fit_point(points, nb.of(i), normals[i], settings, ws)
    } else {
        jet::JetCurvature {
            quality: normal_quality[i],
            ..Default::default()
        }
    }
}

/// One chunk of the output columns of [`fit_into_field`].
struct Rows<'a> {
    normal: &'a mut [Vec3],
    mean: &'a mut [f64],
    gaussian: &'a mut [f64],
    k1: &'a mut [f64],
    k2: &'a mut [f64],
    d1: &'a mut [Vec3],
    d2: &'a mut [Vec3],
    quality: &'a mut [Quality],
    residual: &'a mut [f64],
    condition: &'a mut [f64],
    radius: &'a mut [f64],
}

/// The jets of every point (as [`fit_jets`]) written straight into the columns of a
/// [`CurvatureField`], in parallel chunks: no per-point intermediate (136 bytes a point) and no
/// serial assembly pass. Positions, the surface variation and the input's fields are left to
/// the caller, which can move rather than copy them.
fn fit_into_field(
    cloud: &PointCloud,
    points: &[Vec3],
    nb: &Neighbours,
    pca: &PcaNormals,
    settings: &jet::FitSettings,
    hood: &Neighbourhood,
    progress: &dyn Progress,
) -> CurvatureField {
    const CHUNK: usize = 2048;
    let n = points.len();
    let dim = cloud.dimension();
    progress.start("jets", n as u64);
    let method = format!("point-cloud/jet-d{}/{}", settings.degree, hood.label());
    let mut field = CurvatureField::with_capacity(dim, 0, method);
    let zeros = || vec![0.0; n];
    let vectors = |len: usize| vec![Vec3::zeros(); len];
    field.normals = vectors(n);
    field.mean = zeros();
    field.gaussian = zeros();
    field.principal_first = zeros();
    field.principal_second = zeros();
    field.quality = vec![Quality::GOOD; n];
    let directions = if dim == 3 { n } else { 0 };
    let (mut first, mut second) = (vectors(directions), vectors(directions));
    let (mut residual, mut condition, mut radius) = (zeros(), zeros(), zeros());
    let mut tasks = Vec::with_capacity(n.div_ceil(CHUNK));
    {
        let mut d1 = first.chunks_mut(CHUNK);
        let mut d2 = second.chunks_mut(CHUNK);
        let columns = field
            .normals
            .chunks_mut(CHUNK)
            .zip(field.mean.chunks_mut(CHUNK))
            .zip(field.gaussian.chunks_mut(CHUNK))
            .zip(field.principal_first.chunks_mut(CHUNK))
            .zip(field.principal_second.chunks_mut(CHUNK))
            .zip(field.quality.chunks_mut(CHUNK))
            .zip(residual.chunks_mut(CHUNK))
            .zip(condition.chunks_mut(CHUNK))
            .zip(radius.chunks_mut(CHUNK));
        for (c, ((((((((normal, mean), gaussian), k1), k2), quality), res), cond), rad)) in
            columns.enumerate()
        {
            let rows = Rows {
                normal,
                mean,
                gaussian,
                k1,
                k2,
                d1: d1.next().unwrap_or_default(),
                d2: d2.next().unwrap_or_default(),
                quality,
                residual: res,
                condition: cond,
                radius: rad,
            };
            tasks.push((c * CHUNK, rows));
        }
    }
    tasks
        .into_par_iter()
        .for_each_init(jet::Workspace::default, |ws, (start, rows)| {
            for j in 0..rows.mean.len() {
                let i = start + j;
                let jc = fit_or_skip(points, nb, &pca.normals, &pca.quality, i, settings, ws);
                let q = jc.quality | pca.quality[i];
                let ok = q.is_valid();
                let pick = |v: f64| if ok { v } else { 0.0 };
                rows.normal[j] = if ok { jc.normal } else { pca.normals[i] };
                rows.mean[j] = pick(jc.mean);
                rows.gaussian[j] = pick(jc.gaussian);
                rows.k1[j] = pick(jc.k1);
                rows.k2[j] = pick(jc.k2);
                if let (Some(d1), Some(d2)) = (rows.d1.get_mut(j), rows.d2.get_mut(j)) {
                    *d1 = if ok { jc.d1 } else { Vec3::zeros() };
                    *d2 = if ok { jc.d2 } else { Vec3::zeros() };
                }
                rows.quality[j] = q;
                rows.residual[j] = pick(jc.residual);
                rows.condition[j] = pick(jc.condition);
                rows.radius[j] = jc.radius;
            }
            progress.advance(rows.mean.len() as u64);
        });
    progress.finish();
    if dim == 3 {
        field.directions = Some(PrincipalDirections { first, second });
    }
    let named = |name: &str, values: Vec<f64>| ScalarField {
        name: name.into(),
        values,
    };
    field.extra.push(named("JetResidual", residual));
    field.extra.push(named("JetCondition", condition));
    field.extra.push(named("NeighbourhoodRadius", radius));
    field
}
