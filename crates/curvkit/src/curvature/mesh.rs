//! Triangle-mesh curvature: discrete operators and curvature tensors.
//!
//! Two estimators, both producing a [`CurvatureField`] with one sample per vertex:
//!
//! - [`operators`] — the discrete differential-geometry operators of Meyer, Desbrun, Schröder and
//!   Barr (2003), as in section 3.3 of the method reference: the mixed Voronoi area
//!   (Algorithm 1), the cotangent Laplace–Beltrami operator for the mean curvature and the angle
//!   deficit for the Gaussian curvature; κ1, κ2 from H and K. Fast, no directions.
//! - [`curvature_tensor`] — Rusinkiewicz (2004), "Estimating curvatures and their derivatives on
//!   triangle meshes": a second fundamental form per face fitted to the change of the vertex
//!   normals along its edges, rotated into each vertex's tangent frame and averaged over a k-ring
//!   with mixed-area weights. Gives κ1, κ2 **and principal directions**. Chosen over a local
//!   quadric fit because it needs no least-squares system per vertex (3 unknowns per face), works
//!   on a 1-ring with any valence and at boundaries, and its scale is set by the ring count.
//!
//! ## Sign and orientation
//! Vertex normals are angle-weighted averages of the face normals (Thürmer and Wüthrich), so they
//! follow the face orientation: counter-clockwise faces seen from outside give outward normals,
//! and then a sphere of radius R has `H = +1/R`. The cotangent operator gives the mean-curvature
//! vector `2H·n` whose length is `|2H|` (chapter eq. for `H_{x_i}`, magnitude only); its **sign**
//! comes from its direction against the vertex normal (NOTES.md, item 5). Reversing every face
//! flips the normals, the sign of H and swaps κ1 ↔ −κ2; K does not change.
//!
//! ## Robust cotangents
//! An edge weight is `cot α + cot β` of the two opposite angles. In a sliver a cotangent grows
//! like 1/angle and lets one bad triangle dominate the vertex sum. [`MeshOperatorParams`] clamps
//! every cotangent to `±cot(min_angle)` (default 1°, `|cot| ≤ 57.3`); vertices where a clamp was
//! applied get [`Quality::ILL_CONDITIONED`] (a warning: the value is computed, from a bounded
//! operator). Faces of (near) zero area — see [`DEGENERATE_RATIO`] — have no angles at all:
//! their vertices are flagged [`Quality::DEGENERATE`] and get zero values, never NaN. The mixed
//! area is exact geometry (it only uses cotangents of non-obtuse triangles, which are
//! non-negative and weighted by the squared opposite edge) and is not clamped.
//!
//! ## Boundaries
//! A boundary vertex's angle deficit is `π − Σθ` (NOTES.md, item 6); its cotangent sum includes
//! the boundary's geodesic curvature and is not the surface's mean curvature. Boundary vertices
//! are flagged [`Quality::BOUNDARY`] so classification does not raise features there.
//!
//! ## Pointwise and integrated measures
//! `mean`, `gaussian`, `principal_*` are always **per unit area** (pointwise). With
//! [`MeshOperatorParams::integrated_measures`] the field also carries the integrated values as
//! extra scalars: [`VERTEX_AREA`] (`A_mixed`), [`INTEGRATED_MEAN_CURVATURE`] (`H·A_mixed`) and
//! [`INTEGRATED_GAUSSIAN_CURVATURE`] (`K·A_mixed`, the angle deficit itself, which sums to
//! `2π·χ` over a closed mesh — Gauss–Bonnet).
//!
//! ## Evaluation
//! One parallel pass over faces computes per-corner terms (Laplacian contribution, mixed area,
//! angle) into a flat buffer; one parallel pass over vertices gathers them through the
//! vertex → face list in ascending face order. No allocation inside either loop, and the result
//! is bitwise independent of the number of threads.

use std::f64::consts::PI;

use rayon::prelude::*;

use crate::curvature::principal_from_mean_gaussian;
pub use crate::surface::mesh::DEGENERATE_RATIO;
use crate::surface::mesh::TriMesh;
use crate::{
    CurvatureField, Error, PrincipalDirections, Progress, Quality, Result, ScalarField, Vec3,
};

/// Extra field: mixed Voronoi area of each vertex (world units²).
pub const VERTEX_AREA: &str = "VertexArea";
/// Extra field: mean curvature integrated over the vertex's mixed area, `H·A` (world units).
pub const INTEGRATED_MEAN_CURVATURE: &str = "IntegratedMeanCurvature";
/// Extra field: Gaussian curvature integrated over the vertex's mixed area, `K·A` — the angle
/// deficit (dimensionless, radians).
pub const INTEGRATED_GAUSSIAN_CURVATURE: &str = "IntegratedGaussianCurvature";

/// Vertices per progress report and per parallel work unit.
const CHUNK: usize = 8192;

/// Parameters of the discrete operators ([`operators`]).
#[derive(Debug, Clone, PartialEq)]
pub struct MeshOperatorParams {
    /// Smallest angle, in degrees, whose cotangent enters the Laplacian unclamped; cotangents
    /// are limited to `±cot(min_angle_degrees)`. Default 1° (`|cot| ≤ 57.3`): low enough not to
    /// touch reasonable meshes (a 256-segment UV sphere's pole triangles have 1.4°), high enough
    /// that a single sliver cannot dominate a vertex sum. Must be in (0°, 45°].
    pub min_angle_degrees: f64,
    /// Also report the integrated measures and the vertex area as extra fields
    /// ([`VERTEX_AREA`], [`INTEGRATED_MEAN_CURVATURE`], [`INTEGRATED_GAUSSIAN_CURVATURE`]).
    /// Default false.
    pub integrated_measures: bool,
}

impl Default for MeshOperatorParams {
    fn default() -> Self {
        MeshOperatorParams {
            min_angle_degrees: 1.0,
            integrated_measures: false,
        }
    }
}

impl MeshOperatorParams {
    fn cot_limit(&self) -> Result<f64> {
        let a = self.min_angle_degrees;
        if !(a.is_finite() && a > 0.0 && a <= 45.0) {
            return Err(Error::parameter(
                "min_angle_degrees",
                format!("must be in (0, 45], got {a}"),
            ));
        }
        Ok(1.0 / a.to_radians().tan())
    }
}

/// Parameters of the curvature-tensor estimator ([`curvature_tensor`]).
#[derive(Debug, Clone, PartialEq)]
pub struct MeshTensorParams {
    /// Neighbourhood scale in edge rings: the vertex tensor averages the face tensors of all
    /// faces touching a vertex within `rings − 1` edges of it (1 = the incident faces, as in
    /// Rusinkiewicz 2004). Larger rings smooth noise at the cost of resolution. Default 1; must be
    /// in 1..=4.
    pub rings: usize,
    /// Also report [`VERTEX_AREA`] as an extra field. Default false.
    pub integrated_measures: bool,
}

impl Default for MeshTensorParams {
    fn default() -> Self {
        MeshTensorParams {
            rings: 1,
            integrated_measures: false,
        }
    }
}

/// One face corner's contribution to its vertex.
#[derive(Debug, Clone, Copy, Default)]
struct Corner {
    /// `½ (cot_k (x_i − x_j) + cot_j (x_i − x_k))`: this face's part of the cotangent Laplacian.
    laplacian: Vec3,
    /// This face's part of the mixed area (Algorithm 1).
    area: f64,
    /// Interior angle at the corner.
    angle: f64,
}

/// Per-face terms: unit normal, corners, and whether the face is degenerate or was clamped.
#[derive(Debug, Clone, Copy, Default)]
struct FaceTerms {
    normal: Vec3,
    corners: [Corner; 3],
    area: f64,
    degenerate: bool,
    clamped: bool,
}

fn face_terms(p: [Vec3; 3], degenerate: bool, cot_limit: f64) -> FaceTerms {
    if degenerate {
        return FaceTerms {
            degenerate: true,
            ..FaceTerms::default()
        };
    }
    let n = (p[1] - p[0]).cross(&(p[2] - p[0]));
    let twice_area = n.norm();
    let mut cot = [0.0; 3];
    let mut dots = [0.0; 3];
    let mut angles = [0.0; 3];
    for i in 0..3 {
        let a = p[(i + 1) % 3] - p[i];
        let b = p[(i + 2) % 3] - p[i];
        dots[i] = a.dot(&b);
        cot[i] = dots[i] / twice_area;
        angles[i] = twice_area.atan2(dots[i]);
    }
    let mut clamped = false;
    let clamped_cot = cot.map(|c| {
        if c.abs() > cot_limit {
            clamped = true;
            c.clamp(-cot_limit, cot_limit)
        } else {
            c
        }
    });
    let area = 0.5 * twice_area;
    let obtuse = dots.iter().position(|&d| d < 0.0);
    let mut corners = [Corner::default(); 3];
    for i in 0..3 {
        let j = (i + 1) % 3;
        let k = (i + 2) % 3;
        let eij = p[i] - p[j];
        let eik = p[i] - p[k];
        // cot at corner k is opposite edge ij, cot at corner j is opposite edge ik.
        let laplacian = 0.5 * (clamped_cot[k] * eij + clamped_cot[j] * eik);
        let mixed = match obtuse {
            None => 0.125 * (cot[k] * eij.norm_squared() + cot[j] * eik.norm_squared()),
            Some(o) if o == i => 0.5 * area,
            Some(_) => 0.25 * area,
        };
        corners[i] = Corner {
            laplacian,
            area: mixed,
            angle: angles[i],
        };
    }
    FaceTerms {
        normal: n / twice_area,
        corners,
        area,
        degenerate: false,
        clamped,
    }
}

fn all_face_terms(mesh: &TriMesh, cot_limit: f64, progress: &dyn Progress) -> Vec<FaceTerms> {
    let positions = mesh.positions();
    let triangles = mesh.triangles();
    let degenerate = mesh.degenerate_faces();
    let mut terms = vec![FaceTerms::default(); triangles.len()];
    progress.start("mesh: face terms", triangles.len() as u64);
    terms
        .par_chunks_mut(CHUNK)
        .enumerate()
        .for_each(|(c, chunk)| {
            let base = c * CHUNK;
            for (k, out) in chunk.iter_mut().enumerate() {
                let f = base + k;
                let t = triangles[f];
                let p = t.map(|v| positions[v as usize]);
                *out = face_terms(p, degenerate[f], cot_limit);
            }
            progress.advance(chunk.len() as u64);
        });
    progress.finish();
    terms
}

/// Sums of a vertex's corner terms over its incident faces.
#[derive(Debug, Clone, Copy, Default)]
struct VertexSums {
    laplacian: Vec3,
    area: f64,
    angle: f64,
    normal: Vec3,
    flags: Quality,
}

fn gather(mesh: &TriMesh, terms: &[FaceTerms], v: usize) -> VertexSums {
    let triangles = mesh.triangles();
    let mut s = VertexSums {
        flags: mesh.vertex_flags()[v],
        ..VertexSums::default()
    };
    for &f in mesh.faces_of(v) {
        let t = &terms[f as usize];
        if t.degenerate {
            s.flags.insert(Quality::DEGENERATE);
            continue;
        }
        if t.clamped {
            s.flags.insert(Quality::ILL_CONDITIONED);
        }
        let tri = triangles[f as usize];
        let i = if tri[0] as usize == v {
            0
        } else if tri[1] as usize == v {
            1
        } else {
            2
        };
        let c = &t.corners[i];
        s.laplacian += c.laplacian;
        s.area += c.area;
        s.angle += c.angle;
        s.normal += c.angle * t.normal;
    }
    let len = s.normal.norm();
    if len > 1e-12 * s.angle.max(f64::MIN_POSITIVE) && len.is_finite() {
        s.normal /= len;
    } else {
        s.normal = Vec3::zeros();
        s.flags
            .insert(Quality::DEGENERATE | Quality::AMBIGUOUS_NORMAL);
    }
    if !(s.area > 0.0 && s.area.is_finite()) {
        s.flags.insert(Quality::DEGENERATE);
    }
    s
}

/// Mean, Gaussian and principal curvatures at every vertex by the discrete operators of Meyer et
/// al. (2003). See the module docs for sign, clamping and boundary rules.
///
/// Quality per vertex: the mesh's topology flags ([`TriMesh::vertex_flags`]) plus
/// [`Quality::DEGENERATE`] (a zero-area incident face, zero mixed area or no defined normal),
/// [`Quality::ILL_CONDITIONED`] (a cotangent was clamped) and
/// [`Quality::CLAMPED_DISCRIMINANT`]. Invalid vertices have zero curvature.
///
/// `method` of the result is `"mesh/operators"`.
pub fn operators(
    mesh: &TriMesh,
    params: &MeshOperatorParams,
    progress: &dyn Progress,
) -> Result<CurvatureField> {
    let cot_limit = params.cot_limit()?;
    let terms = all_face_terms(mesh, cot_limit, progress);
    let n = mesh.vertex_count();
    let mut out = vec![VertexResult::default(); n];
    progress.start("mesh: curvature", n as u64);
    out.par_chunks_mut(CHUNK)
        .enumerate()
        .for_each(|(c, chunk)| {
            let base = c * CHUNK;
            for (k, r) in chunk.iter_mut().enumerate() {
                let s = gather(mesh, &terms, base + k);
                *r = operator_result(&s);
            }
            progress.advance(chunk.len() as u64);
        });
    progress.finish();
    let field = assemble(
        mesh,
        &out,
        false,
        params.integrated_measures,
        "mesh/operators",
    );
    field.validate()?;
    Ok(field)
}

/// Per-vertex result before splitting into the struct of arrays.
#[derive(Debug, Clone, Copy, Default)]
struct VertexResult {
    normal: Vec3,
    mean: f64,
    gaussian: f64,
    k1: f64,
    k2: f64,
    area: f64,
    angle_deficit: f64,
    quality: Quality,
    d1: Vec3,
    d2: Vec3,
}

fn operator_result(s: &VertexSums) -> VertexResult {
    let mut q = s.flags;
    let boundary = q.contains(Quality::BOUNDARY);
    let deficit = if boundary { PI } else { 2.0 * PI } - s.angle;
    let mut r = VertexResult {
        normal: s.normal,
        area: s.area,
        quality: q,
        ..VertexResult::default()
    };
    if !q.is_valid() {
        return r;
    }
    // ½ Σ (cot α + cot β)(x_i − x_j) = 2H·n·A; its length gives |H|, its direction the sign.
    let magnitude = s.laplacian.norm() / (2.0 * s.area);
    let mean = if s.laplacian.dot(&s.normal) < 0.0 {
        -magnitude
    } else {
        magnitude
    };
    let gaussian = deficit / s.area;
    let (k1, k2, clamped) = principal_from_mean_gaussian(mean, gaussian);
    if clamped {
        q.insert(Quality::CLAMPED_DISCRIMINANT);
    }
    if !(mean.is_finite() && gaussian.is_finite()) {
        q.insert(Quality::DEGENERATE);
        r.quality = q;
        return r;
    }
    r.mean = mean;
    r.gaussian = gaussian;
    r.k1 = k1;
    r.k2 = k2;
    r.angle_deficit = deficit;
    r.quality = q;
    r
}

fn assemble(
    mesh: &TriMesh,
    out: &[VertexResult],
    with_directions: bool,
    integrated: bool,
    method: &str,
) -> CurvatureField {
    let n = out.len();
    let mut field = CurvatureField::with_capacity(3, n, method);
    field.positions.extend_from_slice(mesh.positions());
    field.normals.extend(out.iter().map(|r| r.normal));
    field.mean.extend(out.iter().map(|r| r.mean));
    field.gaussian.extend(out.iter().map(|r| r.gaussian));
    field.principal_first.extend(out.iter().map(|r| r.k1));
    field.principal_second.extend(out.iter().map(|r| r.k2));
    field.quality.extend(out.iter().map(|r| r.quality));
    if with_directions {
        field.directions = Some(PrincipalDirections {
            first: out.iter().map(|r| r.d1).collect(),
            second: out.iter().map(|r| r.d2).collect(),
        });
    }
    if integrated {
        field.extra.push(ScalarField {
            name: VERTEX_AREA.into(),
            values: out.iter().map(|r| r.area).collect(),
        });
        if !with_directions {
            field.extra.push(ScalarField {
                name: INTEGRATED_MEAN_CURVATURE.into(),
                values: out.iter().map(|r| r.mean * r.area).collect(),
            });
            field.extra.push(ScalarField {
                name: INTEGRATED_GAUSSIAN_CURVATURE.into(),
                values: out.iter().map(|r| r.angle_deficit).collect(),
            });
        }
    }
    field
}

/// A face's second fundamental form in its own frame `(u, v)`, `n = u × v`.
#[derive(Debug, Clone, Copy, Default)]
struct FaceTensor {
    u: Vec3,
    v: Vec3,
    n: Vec3,
    /// `[e, f, g]` of `II = [[e, f], [f, g]]`.
    ii: [f64; 3],
    valid: bool,
}

/// Rusinkiewicz (2004), section 3: fit `II` so that `II·(e·u, e·v) = (Δn·u, Δn·v)` for the three
/// edges `e` and the differences `Δn` of the vertex normals at their ends (least squares, 6
/// equations, 3 unknowns).
fn face_tensor(p: [Vec3; 3], normals: [Vec3; 3], face: &FaceTerms) -> FaceTensor {
    if face.degenerate || normals.iter().any(|n| n.norm_squared() == 0.0) {
        return FaceTensor::default();
    }
    let e = [p[2] - p[1], p[0] - p[2], p[1] - p[0]];
    let dn = [
        normals[2] - normals[1],
        normals[0] - normals[2],
        normals[1] - normals[0],
    ];
    let u = e[0].normalize();
    let n = face.normal;
    let v = n.cross(&u);
    // Normal equations AᵀA x = Aᵀb of the rows (eu, ev, 0)·x = Δn·u and (0, eu, ev)·x = Δn·v.
    let mut m = nalgebra::Matrix3::<f64>::zeros();
    let mut rhs = nalgebra::Vector3::<f64>::zeros();
    for i in 0..3 {
        let (eu, ev) = (e[i].dot(&u), e[i].dot(&v));
        let (du, dv) = (dn[i].dot(&u), dn[i].dot(&v));
        let r1 = nalgebra::Vector3::new(eu, ev, 0.0);
        let r2 = nalgebra::Vector3::new(0.0, eu, ev);
        m += r1 * r1.transpose() + r2 * r2.transpose();
        rhs += r1 * du + r2 * dv;
    }
    match m.cholesky() {
        Some(ch) => {
            let x = ch.solve(&rhs);
            if x.iter().all(|c| c.is_finite()) {
                FaceTensor {
                    u,
                    v,
                    n,
                    ii: [x[0], x[1], x[2]],
                    valid: true,
                }
            } else {
                FaceTensor::default()
            }
        }
        None => FaceTensor::default(),
    }
}

/// Rotates `x` by the rotation that takes unit vector `from` onto unit vector `to` (Rodrigues);
/// for opposite vectors, the reflection `−x` (as Rusinkiewicz does for flipped frames).
#[inline]
fn rotate_onto(x: Vec3, from: Vec3, to: Vec3) -> Vec3 {
    let c = from.dot(&to);
    if c <= -1.0 + 1e-12 {
        return -x;
    }
    let w = from.cross(&to);
    x * c + w.cross(&x) + w * (w.dot(&x) / (1.0 + c))
}

/// A tangent frame `(u, v)` at unit normal `n`, right-handed with `u × v = n`.
fn tangent_frame(n: Vec3) -> (Vec3, Vec3) {
    let helper = if n.x.abs() < 0.6 {
        Vec3::x()
    } else if n.y.abs() < 0.6 {
        Vec3::y()
    } else {
        Vec3::z()
    };
    let u = (helper - n * n.dot(&helper)).normalize();
    (u, n.cross(&u))
}

/// κ1, κ2, their principal directions and H, K at every vertex by the curvature tensor of
/// Rusinkiewicz (2004), averaged over [`MeshTensorParams::rings`] rings with mixed-area weights
/// (the corner's mixed area for incident faces, a third of the face area for faces further out).
///
/// Normals are the angle-weighted vertex normals, as in [`operators`]. Directions are unit,
/// tangent, `d1 × d2 = n`, `d1` belonging to κ1. Quality as in [`operators`] (without the
/// cotangent clamp, which this estimator does not use); boundary vertices get a regular value
/// (one-sided average) and [`Quality::BOUNDARY`].
///
/// `method` of the result is `"mesh/tensor"`.
pub fn curvature_tensor(
    mesh: &TriMesh,
    params: &MeshTensorParams,
    progress: &dyn Progress,
) -> Result<CurvatureField> {
    if !(1..=4).contains(&params.rings) {
        return Err(Error::parameter(
            "rings",
            format!("must be in 1..=4, got {}", params.rings),
        ));
    }
    // Only the mixed areas and normals are needed; the clamp does not matter here.
    let terms = all_face_terms(mesh, f64::INFINITY, progress);
    let n = mesh.vertex_count();
    let mut sums = vec![VertexSums::default(); n];
    sums.par_chunks_mut(CHUNK)
        .enumerate()
        .for_each(|(c, chunk)| {
            let base = c * CHUNK;
            for (k, s) in chunk.iter_mut().enumerate() {
                *s = gather(mesh, &terms, base + k);
                // Clamping is irrelevant to the tensor estimator; do not report it.
                s.flags = Quality(s.flags.0 & !Quality::ILL_CONDITIONED.0);
            }
        });
    let positions = mesh.positions();
    let triangles = mesh.triangles();
    let mut tensors = vec![FaceTensor::default(); triangles.len()];
    progress.start("mesh: face tensors", triangles.len() as u64);
    tensors
        .par_chunks_mut(CHUNK)
        .enumerate()
        .for_each(|(c, chunk)| {
            let base = c * CHUNK;
            for (k, out) in chunk.iter_mut().enumerate() {
                let f = base + k;
                let t = triangles[f];
                *out = face_tensor(
                    t.map(|v| positions[v as usize]),
                    t.map(|v| sums[v as usize].normal),
                    &terms[f],
                );
            }
            progress.advance(chunk.len() as u64);
        });
    progress.finish();

    let mut out = vec![VertexResult::default(); n];
    progress.start("mesh: curvature tensor", n as u64);
    let rings = params.rings;
    out.par_chunks_mut(CHUNK).enumerate().for_each_init(
        || (Vec::<u32>::new(), Vec::<u32>::new()),
        |(ring_vertices, ring_faces), (c, chunk)| {
            let base = c * CHUNK;
            for (k, r) in chunk.iter_mut().enumerate() {
                let v = base + k;
                let faces: &[u32] = if rings == 1 {
                    mesh.faces_of(v)
                } else {
                    k_ring_faces(mesh, v, rings, ring_vertices, ring_faces);
                    ring_faces
                };
                *r = tensor_result(mesh, &terms, &tensors, &sums[v], v, faces);
            }
            progress.advance(chunk.len() as u64);
        },
    );
    progress.finish();
    let field = assemble(mesh, &out, true, params.integrated_measures, "mesh/tensor");
    field.validate()?;
    Ok(field)
}

/// Faces touching a vertex within `rings − 1` edges of `v`, sorted and unique (deterministic).
fn k_ring_faces(
    mesh: &TriMesh,
    v: usize,
    rings: usize,
    vertices: &mut Vec<u32>,
    faces: &mut Vec<u32>,
) {
    let triangles = mesh.triangles();
    vertices.clear();
    vertices.push(v as u32);
    let mut frontier = 0..1;
    for _ in 1..rings {
        let end = vertices.len();
        for i in frontier.clone() {
            let w = vertices[i] as usize;
            for &f in mesh.faces_of(w) {
                for &x in &triangles[f as usize] {
                    if !vertices.contains(&x) {
                        vertices.push(x);
                    }
                }
            }
        }
        frontier = end..vertices.len();
    }
    faces.clear();
    for &w in vertices.iter() {
        faces.extend_from_slice(mesh.faces_of(w as usize));
    }
    faces.sort_unstable();
    faces.dedup();
}

fn tensor_result(
    mesh: &TriMesh,
    terms: &[FaceTerms],
    tensors: &[FaceTensor],
    s: &VertexSums,
    v: usize,
    faces: &[u32],
) -> VertexResult {
    let mut q = s.flags;
    let mut r = VertexResult {
        normal: s.normal,
        area: s.area,
        quality: q,
        ..VertexResult::default()
    };
    if !q.is_valid() {
        return r;
    }
    let np = s.normal;
    let (up, vp) = tangent_frame(np);
    let triangles = mesh.triangles();
    let (mut e, mut f, mut g, mut wsum) = (0.0, 0.0, 0.0, 0.0);
    for &face in faces {
        let t = &tensors[face as usize];
        if !t.valid {
            continue;
        }
        let tri = triangles[face as usize];
        let weight = match tri.iter().position(|&x| x as usize == v) {
            Some(i) => terms[face as usize].corners[i].area,
            None => terms[face as usize].area / 3.0,
        };
        // Rotate the vertex frame into the face plane, then express II_face in it.
        let u2 = rotate_onto(up, np, t.n);
        let v2 = rotate_onto(vp, np, t.n);
        let a = (u2.dot(&t.u), u2.dot(&t.v));
        let b = (v2.dot(&t.u), v2.dot(&t.v));
        let [te, tf, tg] = t.ii;
        let form = |x: (f64, f64), y: (f64, f64)| {
            x.0 * (te * y.0 + tf * y.1) + x.1 * (tf * y.0 + tg * y.1)
        };
        e += weight * form(a, a);
        f += weight * form(a, b);
        g += weight * form(b, b);
        wsum += weight;
    }
    if wsum.is_nan() || wsum <= 0.0 {
        q.insert(Quality::DEGENERATE);
        r.quality = q;
        return r;
    }
    let (e, f, g) = (e / wsum, f / wsum, g / wsum);
    let half_trace = 0.5 * (e + g);
    let root = (0.25 * (e - g) * (e - g) + f * f).sqrt();
    let k1 = half_trace + root;
    let k2 = half_trace - root;
    let theta = 0.5 * (2.0 * f).atan2(e - g);
    let d1 = up * theta.cos() + vp * theta.sin();
    let d2 = np.cross(&d1);
    if !(k1.is_finite() && k2.is_finite()) {
        q.insert(Quality::DEGENERATE);
        r.quality = q;
        return r;
    }
    r.k1 = k1;
    r.k2 = k2;
    r.mean = half_trace;
    r.gaussian = k1 * k2;
    r.d1 = d1;
    r.d2 = d2;
    r.quality = q;
    r
}
