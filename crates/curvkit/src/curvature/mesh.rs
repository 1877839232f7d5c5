//! Triangle-mesh curvature: discrete operators and curvature tensors.
//!
//! Two estimators, both producing a [`CurvatureField`] with one sample per vertex:
//!
//! - [`operators`] — the discrete differential-geometry operators of Meyer, Desbrun, Schröder and
//!   Barr (2003), as in section 3.3 of the source chapter: the mixed Voronoi area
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
//! Vertex normals are angle-weighted averages of the face normals (Thürmer and Wüthrich; weights
//! to 1e-5 rad), so they follow the face orientation: counter-clockwise faces seen from outside give outward normals,
//! and then a sphere of radius R has `H = +1/R`. The cotangent operator gives the mean-curvature
//! vector `2H·n` whose length is `|2H|` (chapter eq. for `H_{x_i}`, magnitude only); its **sign**
//! comes from its direction against the vertex normal (docs/methods.md erratum 5). Reversing every face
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
//! A boundary vertex's angle deficit is `π − Σθ` (docs/methods.md erratum 6); its cotangent sum includes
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
//! One parallel pass over vertices: each vertex walks its incident faces (vertex → face list,
//! ascending) and evaluates only its own corner of each face — the two cotangents opposite its
//! edges, its share of the mixed area, its angle — writing straight into the output arrays. A
//! per-face precomputation pass is slower at the same number
//! of `atan2` calls: its buffer (about 150 bytes per face, 300 MB for a 1M-vertex mesh) costs more
//! memory traffic than the per-corner arithmetic it saves. `atan2` per corner would be most
//! of the run time, so the angle deficit sums the corner angles exactly with one `atan2` per vertex
//! (a complex product, see `AngleSum`), and the normal's angle weights use a polynomial accurate
//! to 1e-5 rad. Evaluating each face only once without a buffer (per block of consecutive
//! vertices, adding each corner's terms to its vertex) takes more CPU time: the per-vertex
//! sums then go through memory instead of registers. No
//! allocation inside the loop, and the result is bitwise independent of the number of threads.
//! The tensor estimator does need per-face data (the face's second fundamental form) and keeps a
//! per-face pass for it.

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

/// What one face contributes to one of its corners.
#[derive(Debug, Clone, Copy, Default)]
struct CornerTerms {
    /// `½ (cot_k (x_i − x_j) + cot_j (x_i − x_k))`: this face's part of the cotangent Laplacian
    /// (the chapter's `½ Σ (cot α_ij + cot β_ij)(x_i − x_j)`, split by face).
    laplacian: Vec3,
    /// This face's part of the mixed area (Algorithm 1).
    area: f64,
    /// `(cos θ, sin θ)·|a||b|` of the interior angle θ at the corner: `(a·b, |a × b|)`.
    angle_vector: (f64, f64),
    /// Unit face normal.
    normal: Vec3,
    /// A cotangent was clamped.
    clamped: bool,
}

/// Corner `i` of the (non-degenerate) triangle `(x_i, x_j, x_k)`. Always inlined: called out
/// of line (it has two callers), its 80-byte result went through the stack and the reload after
/// the call was the hottest instruction of the operators.
#[inline(always)]
fn corner_terms(xi: Vec3, xj: Vec3, xk: Vec3, cot_limit: f64) -> CornerTerms {
    let a = xj - xi;
    let b = xk - xi;
    let c = xk - xj;
    let n = a.cross(&b);
    let twice_area = n.norm();
    let dot_i = a.dot(&b);
    let dot_j = -a.dot(&c);
    let dot_k = b.dot(&c);
    // One division per corner: cotangents and the unit normal share the reciprocal.
    let inv = 1.0 / twice_area;
    let cot_j = dot_j * inv;
    let cot_k = dot_k * inv;
    let clamped = cot_j.abs() > cot_limit || cot_k.abs() > cot_limit;
    let (cj, ck) = (
        cot_j.clamp(-cot_limit, cot_limit),
        cot_k.clamp(-cot_limit, cot_limit),
    );
    let area = 0.5 * twice_area;
    let mixed = if dot_i < 0.0 {
        0.5 * area
    } else if dot_j < 0.0 || dot_k < 0.0 {
        0.25 * area
    } else {
        // Voronoi share of a non-obtuse triangle (chapter eq. 3.9 restricted to one face); exact
        // geometry, so the unclamped cotangents (both ≥ 0 here).
        0.125 * (cot_k * a.norm_squared() + cot_j * b.norm_squared())
    };
    CornerTerms {
        laplacian: -0.5 * (ck * a + cj * b),
        area: mixed,
        angle_vector: (dot_i, twice_area),
        normal: n * inv,
        clamped,
    }
}

/// The corner of triangle `t` at vertex `v` and the two vertices after it in face order.
#[inline]
fn rotate_to(t: [u32; 3], v: u32) -> (usize, [u32; 3]) {
    if t[0] == v {
        (0, t)
    } else if t[1] == v {
        (1, [t[1], t[2], t[0]])
    } else {
        (2, [t[2], t[0], t[1]])
    }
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

fn gather(mesh: &TriMesh, v: usize, cot_limit: f64) -> VertexSums {
    let triangles = mesh.triangles();
    let positions = mesh.positions();
    let degenerate = mesh.degenerate_faces();
    let mut s = VertexSums {
        flags: mesh.vertex_flags()[v],
        ..VertexSums::default()
    };
    let mut angles = AngleSum::default();
    for &f in mesh.faces_of(v) {
        if degenerate[f as usize] {
            s.flags.insert(Quality::DEGENERATE);
            continue;
        }
        let (_, [i, j, k]) = rotate_to(triangles[f as usize], v as u32);
        let c = corner_terms(
            positions[i as usize],
            positions[j as usize],
            positions[k as usize],
            cot_limit,
        );
        if c.clamped {
            s.flags.insert(Quality::ILL_CONDITIONED);
        }
        s.laplacian += c.laplacian;
        s.area += c.area;
        angles.add(c.angle_vector);
        s.normal += approx_angle(c.angle_vector) * c.normal;
    }
    s.angle = angles.total();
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

/// The exact sum of a vertex's corner angles with one `atan2` per vertex instead of one per
/// corner (the `atan2` calls dominated the run time): the angles are multiplied as complex
/// numbers `a·b + i|a × b|`, each with argument in (0, π), and the full turns are counted as they
/// happen. The product is rescaled when its magnitude nears the ends of the f64 range; rounding is
/// a few ulps per corner, so Gauss–Bonnet holds to rounding.
#[derive(Debug, Clone, Copy)]
struct AngleSum {
    re: f64,
    im: f64,
    turns: u32,
}

impl Default for AngleSum {
    fn default() -> Self {
        AngleSum {
            re: 1.0,
            im: 0.0,
            turns: 0,
        }
    }
}

impl AngleSum {
    /// Argument in [0, π) ("upper"): `im > 0`, or on the positive real axis. Non-short-circuit
    /// `|`/`&`, so that it compiles to flag arithmetic: near a half or full turn the sign of
    /// `im` is a coin flip and a branch on it mispredicts.
    #[inline]
    fn upper(re: f64, im: f64) -> bool {
        (im > 0.0) | ((im == 0.0) & (re > 0.0))
    }

    /// Adds the angle `atan2(y, x)` with `y > 0`, given as `(x, y)`.
    #[inline]
    fn add(&mut self, (x, y): (f64, f64)) {
        let mut re = self.re * x - self.im * y;
        let mut im = self.re * y + self.im * x;
        // Only the argument matters; rescale (rarely) before the magnitude leaves f64's range.
        let size = re.abs() + im.abs();
        if !(1e-150..=1e150).contains(&size) {
            let scale = 1.0 / size;
            re *= scale;
            im *= scale;
        }
        // Each added angle is below π, so the running argument wraps past 2π exactly when it
        // moves from the lower half-plane into the upper one.
        self.turns += u32::from(!Self::upper(self.re, self.im) & Self::upper(re, im));
        self.re = re;
        self.im = im;
    }

    /// The sum of the added angles.
    #[inline]
    fn total(&self) -> f64 {
        let mut arg = self.im.atan2(self.re);
        if arg < 0.0 {
            arg += 2.0 * PI;
        }
        2.0 * PI * f64::from(self.turns) + arg
    }
}

/// `atan2(y, x)` for `y > 0` to about 1e-5 rad (Abramowitz and Stegun 4.4.47), used only as the
/// weight of the angle-weighted normal, where that accuracy is far more than enough (a relative
/// weight error of 1e-5 tilts a normal by at most 1e-5 of the spread of the face normals); the
/// angle deficit uses the exact [`AngleSum`].
#[inline]
fn approx_angle((x, y): (f64, f64)) -> f64 {
    // Reduce to t = min/max in [0, 1], then fold back into (0, π).
    let (ax, ay) = (x.abs(), y.abs());
    let (t, swapped) = if ay > ax {
        (ax / ay, true)
    } else {
        (ay / ax, false)
    };
    let t2 = t * t;
    let p = 0.999_866_0
        + t2 * (-0.330_299_5 + t2 * (0.180_141_0 + t2 * (-0.085_133_0 + t2 * 0.020_835_1)));
    let a = t * p;
    let a = if swapped { 0.5 * PI - a } else { a };
    if x < 0.0 { PI - a } else { a }
}

/// Per-vertex output columns, filled in parallel chunks.
struct Columns {
    normals: Vec<Vec3>,
    mean: Vec<f64>,
    gaussian: Vec<f64>,
    k1: Vec<f64>,
    k2: Vec<f64>,
    quality: Vec<Quality>,
    area: Vec<f64>,
    /// Angle deficit (operators) or unused (tensor).
    deficit: Vec<f64>,
    d1: Vec<Vec3>,
    d2: Vec<Vec3>,
}

/// One vertex's values.
#[derive(Debug, Clone, Copy, Default)]
struct VertexResult {
    normal: Vec3,
    mean: f64,
    gaussian: f64,
    k1: f64,
    k2: f64,
    quality: Quality,
    area: f64,
    deficit: f64,
    d1: Vec3,
    d2: Vec3,
}

impl Columns {
    /// Evaluates `per_vertex` for every vertex in parallel chunks, writing straight into the
    /// columns. `init` makes per-thread scratch state; directions are stored only when
    /// `directions` is true, area and deficit only when `integrated` is true.
    ///
    /// The output is about 100 bytes per vertex of fresh memory, and the page faults of its
    /// first touch are a large part of the operators' time: the `f64` columns are
    /// zero-allocated (the zero pages are faulted in by the parallel writers), the others are
    /// initialised in parallel, and columns that are not asked for are not allocated at all.
    fn fill<S, I, F>(
        n: usize,
        directions: bool,
        integrated: bool,
        progress: &dyn Progress,
        init: I,
        per_vertex: F,
    ) -> Columns
    where
        I: Fn() -> S + Sync + Send,
        F: Fn(&mut S, usize) -> VertexResult + Sync + Send,
    {
        let vectors =
            |len: usize| -> Vec<Vec3> { (0..len).into_par_iter().map(|_| Vec3::zeros()).collect() };
        let dn = if directions { n } else { 0 };
        let en = if integrated { n } else { 0 };
        let mut c = Columns {
            normals: vectors(n),
            mean: vec![0.0; n],
            gaussian: vec![0.0; n],
            k1: vec![0.0; n],
            k2: vec![0.0; n],
            quality: (0..n).into_par_iter().map(|_| Quality::GOOD).collect(),
            area: vec![0.0; en],
            deficit: vec![0.0; en],
            d1: vectors(dn),
            d2: vectors(dn),
        };
        // Optional columns exist only when asked for; otherwise each chunk gets empty slices.
        let chunks = n.div_ceil(CHUNK);
        let mut dirs: Vec<(&mut [Vec3], &mut [Vec3])> =
            c.d1.chunks_mut(CHUNK).zip(c.d2.chunks_mut(CHUNK)).collect();
        dirs.resize_with(chunks, Default::default);
        let mut extras: Vec<(&mut [f64], &mut [f64])> = c
            .area
            .chunks_mut(CHUNK)
            .zip(c.deficit.chunks_mut(CHUNK))
            .collect();
        extras.resize_with(chunks, Default::default);
        (
            c.normals.par_chunks_mut(CHUNK),
            c.mean.par_chunks_mut(CHUNK),
            c.gaussian.par_chunks_mut(CHUNK),
            c.k1.par_chunks_mut(CHUNK),
            c.k2.par_chunks_mut(CHUNK),
            c.quality.par_chunks_mut(CHUNK),
            extras.par_iter_mut(),
            dirs.par_iter_mut(),
        )
            .into_par_iter()
            .enumerate()
            .for_each_init(
                &init,
                |state, (chunk, (normals, mean, gaussian, k1, k2, quality, extras, dirs))| {
                    let base = chunk * CHUNK;
                    for k in 0..normals.len() {
                        let r = per_vertex(state, base + k);
                        normals[k] = r.normal;
                        mean[k] = r.mean;
                        gaussian[k] = r.gaussian;
                        k1[k] = r.k1;
                        k2[k] = r.k2;
                        quality[k] = r.quality;
                        if integrated {
                            extras.0[k] = r.area;
                            extras.1[k] = r.deficit;
                        }
                        if directions {
                            dirs.0[k] = r.d1;
                            dirs.1[k] = r.d2;
                        }
                    }
                    progress.advance(normals.len() as u64);
                },
            );
        c
    }

    fn into_field(
        self,
        mesh: &TriMesh,
        directions: bool,
        integrated: bool,
        method: &str,
    ) -> CurvatureField {
        let mut field = CurvatureField::with_capacity(3, 0, method);
        // A parallel copy: 24 bytes per vertex of fresh memory, faulted in by both threads.
        field.positions = mesh.positions().par_iter().copied().collect();
        field.normals = self.normals;
        field.principal_first = self.k1;
        field.principal_second = self.k2;
        field.quality = self.quality;
        if directions {
            field.directions = Some(PrincipalDirections {
                first: self.d1,
                second: self.d2,
            });
        }
        if integrated {
            let integrated_mean = self
                .mean
                .iter()
                .zip(&self.area)
                .map(|(h, a)| h * a)
                .collect();
            field.extra.push(ScalarField {
                name: VERTEX_AREA.into(),
                values: self.area,
            });
            if !directions {
                field.extra.push(ScalarField {
                    name: INTEGRATED_MEAN_CURVATURE.into(),
                    values: integrated_mean,
                });
                field.extra.push(ScalarField {
                    name: INTEGRATED_GAUSSIAN_CURVATURE.into(),
                    values: self.deficit,
                });
            }
        }
        field.mean = self.mean;
        field.gaussian = self.gaussian;
        field
    }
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
    let n = mesh.vertex_count();
    progress.start("mesh: curvature", n as u64);
    let columns = Columns::fill(
        n,
        false,
        params.integrated_measures,
        progress,
        || (),
        |_, v| operator_result(&gather(mesh, v, cot_limit)),
    );
    progress.finish();
    let field = columns.into_field(mesh, false, params.integrated_measures, "mesh/operators");
    field.validate()?;
    Ok(field)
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
    if !(mean.is_finite() && gaussian.is_finite()) {
        q.insert(Quality::DEGENERATE);
        r.quality = q;
        return r;
    }
    let (k1, k2, clamped) = principal_from_mean_gaussian(mean, gaussian);
    if clamped {
        q.insert(Quality::CLAMPED_DISCRIMINANT);
    }
    r.mean = mean;
    r.gaussian = gaussian;
    r.k1 = k1;
    r.k2 = k2;
    r.deficit = deficit;
    r.quality = q;
    r
}

/// A face's second fundamental form in its own frame `(u, v)`, `n = u × v`.
#[derive(Debug, Clone, Copy, Default)]
struct FaceTensor {
    u: Vec3,
    n: Vec3,
    /// `[e, f, g]` of `II = [[e, f], [f, g]]`.
    ii: [f64; 3],
    valid: bool,
}

/// Rusinkiewicz (2004), section 3: fit `II` so that `II·(e·u, e·v) = (Δn·u, Δn·v)` for the three
/// edges `e` and the differences `Δn` of the vertex normals at their ends (least squares, 6
/// equations, 3 unknowns).
fn face_tensor(p: [Vec3; 3], normals: [Vec3; 3]) -> FaceTensor {
    if normals.iter().any(|n| n.norm_squared() == 0.0) {
        return FaceTensor::default();
    }
    let e = [p[2] - p[1], p[0] - p[2], p[1] - p[0]];
    let dn = [
        normals[2] - normals[1],
        normals[0] - normals[2],
        normals[1] - normals[0],
    ];
    let face_normal = e[2].cross(&(-e[1]));
    let u = e[0].normalize();
    let n = face_normal.normalize();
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
/// (one-sided average) and [`Quality::BOUNDARY`]. Near a boundary the vertex normals are
/// one-sided, and the vertices one or two rings in inherit that error (on the saddle test patch,
/// κ errors of up to 0.18 for |κ| ≈ 1 there, against 5e-4 inside).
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
    let n = mesh.vertex_count();
    let positions = mesh.positions();
    let triangles = mesh.triangles();
    let degenerate = mesh.degenerate_faces();
    // Vertex normals, mixed areas and flags, as in the operators (the cotangent clamp plays no
    // role in this estimator, so it is not applied or reported).
    progress.start("mesh: vertex normals", n as u64);
    let sums: Vec<VertexSums> = (0..n)
        .into_par_iter()
        .with_min_len(CHUNK)
        .map(|v| gather(mesh, v, f64::INFINITY))
        .collect();
    progress.advance(n as u64);
    progress.finish();
    progress.start("mesh: face tensors", triangles.len() as u64);
    let tensors: Vec<FaceTensor> = triangles
        .par_iter()
        .enumerate()
        .with_min_len(CHUNK)
        .map(|(f, t)| {
            if degenerate[f] {
                FaceTensor::default()
            } else {
                face_tensor(
                    t.map(|v| positions[v as usize]),
                    t.map(|v| sums[v as usize].normal),
                )
            }
        })
        .collect();
    progress.advance(triangles.len() as u64);
    progress.finish();

    progress.start("mesh: curvature tensor", n as u64);
    let rings = params.rings;
    let columns = Columns::fill(
        n,
        true,
        params.integrated_measures,
        progress,
        || (Vec::<u32>::new(), Vec::<u32>::new()),
        |(ring_vertices, ring_faces), v| {
            let faces: &[u32] = if rings == 1 {
                mesh.faces_of(v)
            } else {
                k_ring_faces(mesh, v, rings, ring_vertices, ring_faces);
                ring_faces
            };
            tensor_result(mesh, &tensors, &sums[v], v, faces)
        },
    );
    progress.finish();
    let field = columns.into_field(mesh, true, params.integrated_measures, "mesh/tensor");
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
    let positions = mesh.positions();
    let (mut e, mut f, mut g, mut wsum) = (0.0, 0.0, 0.0, 0.0);
    for &face in faces {
        let t = &tensors[face as usize];
        if !t.valid {
            continue;
        }
        let tri = triangles[face as usize];
        let weight = if tri.contains(&(v as u32)) {
            let (_, [i, j, k]) = rotate_to(tri, v as u32);
            corner_terms(
                positions[i as usize],
                positions[j as usize],
                positions[k as usize],
                f64::INFINITY,
            )
            .area
        } else {
            let [a, b, c] = tri.map(|x| positions[x as usize]);
            0.5 * (b - a).cross(&(c - a)).norm() / 3.0
        };
        // Rotate the vertex frame into the face plane, then express II_face in it.
        let u2 = rotate_onto(up, np, t.n);
        let v2 = rotate_onto(vp, np, t.n);
        let tv = t.n.cross(&t.u);
        let a = (u2.dot(&t.u), u2.dot(&tv));
        let b = (v2.dot(&t.u), v2.dot(&tv));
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angle_sum_is_exact_past_full_turns() {
        let angles: [f64; 8] = [3.0, 2.5, 0.1, 3.1, 1e-9, 2.9, 1.0, PI - 1e-7];
        let mut s = AngleSum::default();
        let mut exact = 0.0;
        for (i, &a) in angles.iter().enumerate() {
            let r = 1.0 + i as f64;
            s.add((r * a.cos(), r * a.sin()));
            exact += a;
            assert!(
                (s.total() - exact).abs() < 1e-14 * exact.max(1.0),
                "{} vs {exact}",
                s.total()
            );
        }
        // Exactly π/2 steps land on the axes.
        let mut q = AngleSum::default();
        for k in 1..=9 {
            q.add((0.0, 2.0));
            assert!((q.total() - k as f64 * PI / 2.0).abs() < 1e-14);
        }
    }

    #[test]
    fn approximate_angle_is_within_its_bound() {
        for i in 1..2000 {
            let a = PI * i as f64 / 2000.0;
            let got = approx_angle((3.0 * a.cos(), 3.0 * a.sin()));
            assert!((got - a).abs() < 1.2e-5, "{a}: {got}");
        }
    }
}
