//! The discrete operators of Meyer, Desbrun, Schröder and Barr (2003), chapter §3.3: the
//! cotangent Laplace–Beltrami operator gives the mean curvature, the angle deficit the Gaussian
//! curvature, both over the mixed Voronoi area; κ1, κ2 follow from H and K.

use std::f64::consts::PI;

use super::normals::{VertexSums, gather};
use super::{
    CHUNK, INTEGRATED_GAUSSIAN_CURVATURE, INTEGRATED_MEAN_CURVATURE, VERTEX_AREA, layout,
    with_triangles,
};
use crate::curvature::principal_from_mean_gaussian;
use crate::surface::mesh::TriMesh;
use crate::{CurvatureField, Parts, Progress, Quality, Sample, Vec3};

/// Mean, Gaussian and principal curvatures at every vertex by the discrete operators of Meyer et
/// al. (2003), cotangents clamped to `±cot_limit`; the vertex area and the integrated measures
/// as extra columns when `integrated`.
pub(super) fn operators(
    mesh: &TriMesh,
    cot_limit: f64,
    integrated: bool,
    progress: &dyn Progress,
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
    let mut field = CurvatureField::with_layout(&layout("mesh/operators", false, extras), n);
    let positions = mesh.positions();
    progress.start("mesh: curvature", n as u64);
    field.par_fill(
        Parts::Chunks(CHUNK),
        || (),
        |_, _, rows| {
            let base = rows.start();
            for k in 0..rows.len() {
                let v = base + k;
                let sums = gather(mesh, v, cot_limit);
                let (sample, deficit) = operator_sample(positions[v], &sums);
                rows.put(k, &sample);
                if integrated {
                    rows.put_extra(0, k, sums.area);
                    rows.put_extra(1, k, sample.mean * sums.area);
                    rows.put_extra(2, k, deficit);
                }
            }
            progress.advance(rows.len() as u64);
        },
    );
    progress.finish();
    with_triangles(field, mesh)
}

/// The vertex's sample and its angle deficit (zero where the sample is invalid).
fn operator_sample(position: Vec3, s: &VertexSums) -> (Sample, f64) {
    let mut q = s.flags;
    let mut sample = Sample {
        position,
        normal: s.normal,
        quality: q,
        ..Sample::default()
    };
    if !q.is_valid() {
        return (sample, 0.0);
    }
    let boundary = q.contains(Quality::BOUNDARY);
    let deficit = if boundary { PI } else { 2.0 * PI } - s.angle;
    // ½ Σ (cot α + cot β)(x_i − x_j) = 2H·n·A; its length gives |H|, its direction the sign.
    // At a boundary vertex the sum also holds the boundary's conormal term, which lies in the
    // tangent plane: only its normal component is the surface's bending.
    let mean = if boundary {
        s.laplacian.dot(&s.normal) / (2.0 * s.area)
    } else {
        let magnitude = s.laplacian.norm() / (2.0 * s.area);
        if s.laplacian.dot(&s.normal) < 0.0 {
            -magnitude
        } else {
            magnitude
        }
    };
    let gaussian = deficit / s.area;
    if !(mean.is_finite() && gaussian.is_finite()) {
        sample.quality.insert(Quality::DEGENERATE);
        return (sample, 0.0);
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
    (sample, deficit)
}
