//! The discrete operators of Meyer, Desbrun, Schröder and Barr (2003), chapter §3.3: the
//! cotangent Laplace–Beltrami operator gives the mean curvature, the angle deficit the Gaussian
//! curvature, both over the mixed Voronoi area; κ1, κ2 follow from H and K.

use std::f64::consts::PI;
use std::sync::atomic::{AtomicBool, Ordering};

use super::fit::{FitWorkspace, VertexFit, VertexLinks};
use super::normals::{VertexSums, gather, vertex_normal_only};
use super::well_shaped::{self, FitChoice};
use super::{
    CHUNK, INTEGRATED_GAUSSIAN_CURVATURE, INTEGRATED_MEAN_CURVATURE, VERTEX_AREA, layout,
    with_triangles,
};
use crate::curvature::principal_from_mean_gaussian;
use crate::surface::mesh::TriMesh;
use crate::{CurvatureField, Parts, Progress, Quality, Rows, Sample, Vec3};

/// Mean, Gaussian and principal curvatures at every vertex: the discrete operators of Meyer et
/// al. (2003), cotangents clamped to `±cot_limit` (infinite: unclamped), with the local `fit`
/// ([`Quality::FITTED`]) where they have no value (boundaries, zero-area faces) and, when
/// `refit_ill_shaped` (`MeshMethod::Auto`), also where the well-shaped rule rejects the vertex;
/// the vertex area and the integrated measures as extra columns when `integrated`. No
/// directions (the operators give none). The operators' pass records which vertices touch a
/// sliver, so a well-shaped mesh takes one pass and a scan of those flags.
pub(super) fn evaluate(
    mesh: &TriMesh,
    method: &str,
    cot_limit: f64,
    fit: VertexFit,
    refit_ill_shaped: bool,
    integrated: bool,
    progress: &dyn Progress,
) -> CurvatureField {
    let undefined = well_shaped::fit_where_undefined(mesh);
    let sliver: Vec<AtomicBool> = if refit_ill_shaped {
        (0..mesh.vertex_count())
            .map(|_| AtomicBool::new(false))
            .collect()
    } else {
        Vec::new()
    };
    let mut field = fill(mesh, method, false, integrated, progress, |v, ws| {
        let sums = gather(mesh, v, cot_limit);
        if let Some(flag) = sliver.get(v) {
            flag.store(sums.sliver, Ordering::Relaxed);
        }
        if undefined.fits(v) {
            fitted_sample(mesh, None, v, &sums, fit, ws)
        } else {
            operator_sample(mesh.positions()[v], &sums)
        }
    });
    if refit_ill_shaped {
        let sliver: Vec<bool> = sliver.into_iter().map(AtomicBool::into_inner).collect();
        let refit = well_shaped::refit_where_ill_shaped(mesh, &sliver, &undefined);
        refit_rows(&mut field, mesh, &refit, cot_limit, fit, integrated);
    }
    field
}

/// Rewrites the rows of the vertices `refit` names with the fit (nothing when it names none).
fn refit_rows(
    field: &mut CurvatureField,
    mesh: &TriMesh,
    refit: &FitChoice,
    cot_limit: f64,
    fit: VertexFit,
    integrated: bool,
) {
    if refit.is_empty() {
        return;
    }
    // The links cost about a tenth of the fits when every vertex is refitted.
    let links = (refit.count() >= mesh.vertex_count() / 16).then(|| VertexLinks::build(mesh));
    field.par_fill(
        Parts::Chunks(CHUNK),
        FitWorkspace::default,
        |ws, _, rows| {
            let base = rows.start();
            for k in 0..rows.len() {
                let v = base + k;
                if refit.fits(v) {
                    let sums = gather(mesh, v, cot_limit);
                    let row = fitted_sample(mesh, links.as_ref(), v, &sums, fit, ws);
                    put(rows, k, row, integrated);
                }
            }
        },
    );
}

/// The local fit at every vertex, with principal directions (`MeshMethod::Fit`).
pub(super) fn fit_everywhere(
    mesh: &TriMesh,
    fit: VertexFit,
    integrated: bool,
    progress: &dyn Progress,
) -> CurvatureField {
    let links = VertexLinks::build(mesh);
    fill(mesh, "mesh/fit", true, integrated, progress, |v, ws| {
        // Without the integrated measures the fit needs only the vertex normal of the 1-ring,
        // not the operators' cotangents, areas and angle sum (a seventh of the fit's time).
        let topology = mesh.vertex_flags()[v] - Quality::DEGENERATE;
        let normal = if integrated || !topology.is_valid() {
            None
        } else {
            vertex_normal_only(mesh, v)
        };
        if let Some(normal) = normal {
            return fit_at(mesh, Some(&links), v, normal, 0.0, topology, fit, ws);
        }
        let sums = gather(mesh, v, f64::INFINITY);
        fitted_sample(mesh, Some(&links), v, &sums, fit, ws)
    })
}

/// One parallel pass writing `sample(v)` (the sample, its area and its integrated Gaussian
/// curvature) at every vertex.
fn fill(
    mesh: &TriMesh,
    method: &str,
    directions: bool,
    integrated: bool,
    progress: &dyn Progress,
    sample: impl Fn(usize, &mut FitWorkspace) -> (Sample, f64, f64) + Sync,
) -> CurvatureField {
    let extras = if integrated {
        vec![
            VERTEX_AREA,
            INTEGRATED_MEAN_CURVATURE,
            INTEGRATED_GAUSSIAN_CURVATURE,
        ]
    } else {
        Vec::new()
    };
    let n = mesh.vertex_count();
    let mut field = CurvatureField::with_layout(&layout(method, directions, extras), n);
    progress.start("mesh: curvature", n as u64);
    field.par_fill(
        Parts::Chunks(CHUNK),
        FitWorkspace::default,
        |ws, _, rows| {
            if progress.cancelled() {
                return;
            }
            let base = rows.start();
            for k in 0..rows.len() {
                put(rows, k, sample(base + k, ws), integrated);
            }
            progress.advance(rows.len() as u64);
        },
    );
    progress.finish();
    with_triangles(field, mesh)
}

/// Writes row `k`: the sample and, when `integrated`, its area, `H·A` and integrated `K`.
#[inline(always)]
fn put(rows: &mut Rows<'_>, k: usize, row: (Sample, f64, f64), integrated: bool) {
    let (sample, area, integrated_gaussian) = row;
    rows.put(k, &sample);
    if integrated {
        rows.put_extra(0, k, area);
        rows.put_extra(1, k, sample.mean * area);
        rows.put_extra(2, k, integrated_gaussian);
    }
}

/// The fit's sample at vertex `v` (neighbours through `links` when given) in the frame of its
/// angle-weighted normal, flagged
/// [`Quality::FITTED`], with the vertex's mixed area and `K·A`. The operators' own flags that do
/// not concern the fit (a zero-area face, a clamped or sliver 1-ring) are dropped; a vertex
/// without a normal, or whose fit fails, stays invalid.
fn fitted_sample(
    mesh: &TriMesh,
    links: Option<&VertexLinks>,
    v: usize,
    sums: &VertexSums,
    fit: VertexFit,
    ws: &mut FitWorkspace,
) -> (Sample, f64, f64) {
    let position = mesh.positions()[v];
    let topology = mesh.vertex_flags()[v] - Quality::DEGENERATE;
    let normal_undefined = sums.normal == Vec3::zeros();
    if !topology.is_valid() || normal_undefined {
        let (sample, _, _) = operator_sample(position, sums);
        return (sample, 0.0, 0.0);
    }
    fit_at(mesh, links, v, sums.normal, sums.area, topology, fit, ws)
}

/// The fit's sample at vertex `v` in the frame of its unit `normal`, with the vertex's
/// `topology` flags and [`Quality::FITTED`], its mixed area (0 when unknown or not positive) and
/// `K·A`.
#[allow(
    clippy::too_many_arguments,
    reason = "the parts of one vertex's fit, each used once"
)]
fn fit_at(
    mesh: &TriMesh,
    links: Option<&VertexLinks>,
    v: usize,
    normal: Vec3,
    area: f64,
    topology: Quality,
    fit: VertexFit,
    ws: &mut FitWorkspace,
) -> (Sample, f64, f64) {
    let (mut sample, _) = fit.fit(mesh, links, v, normal, ws);
    sample.quality |= topology | Quality::FITTED;
    let area = if area > 0.0 && area.is_finite() {
        area
    } else {
        0.0
    };
    let integrated_gaussian = sample.gaussian * area;
    (sample, area, integrated_gaussian)
}

/// The operators' sample at a vertex, with its mixed area and angle deficit (zero where the
/// sample is invalid). A 1-ring with a sliver ([`VertexSums::sliver`]) is flagged
/// [`Quality::ILL_CONDITIONED`]: the value is computed with the true cotangents (exact on a
/// plane), but on a curved surface its error grows like the sliver's cotangent.
fn operator_sample(position: Vec3, s: &VertexSums) -> (Sample, f64, f64) {
    let mut q = s.flags;
    let mut sample = Sample {
        position,
        normal: s.normal,
        quality: q,
        ..Sample::default()
    };
    if !q.is_valid() {
        return (sample, 0.0, 0.0);
    }
    if s.sliver {
        q.insert(Quality::ILL_CONDITIONED);
    }
    // Boundary vertices are fitted (`well_shaped`), so the 1-ring is closed here.
    let deficit = 2.0 * PI - s.angle;
    // ½ Σ (cot α + cot β)(x_i − x_j) = 2H·n·A; its length gives |H|, its direction the sign.
    let magnitude = s.laplacian.norm() / (2.0 * s.area);
    let mean = if s.laplacian.dot(&s.normal) < 0.0 {
        -magnitude
    } else {
        magnitude
    };
    let gaussian = deficit / s.area;
    if !(mean.is_finite() && gaussian.is_finite()) {
        sample.quality.insert(Quality::DEGENERATE);
        return (sample, 0.0, 0.0);
    }
    let (k1, k2, clamped) = principal_from_mean_gaussian(mean, gaussian);
    if clamped {
        q.insert(Quality::CLAMPED_DISCRIMINANT);
    }
    sample.mean = mean;
    sample.gaussian = gaussian;
    sample.k1 = k1;
    sample.k2 = k2;
    sample.quality = q;
    (sample, s.area, deficit)
}
