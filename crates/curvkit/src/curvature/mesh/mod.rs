//! Triangle-mesh curvature: discrete operators and curvature tensors.
//!
//! Two estimators behind one entry point, [`estimate`], chosen by [`MeshParams::method`], both
//! producing a [`CurvatureField`] with one sample per vertex:
//!
//! - [`MeshMethod::Operators`] (the default) — the discrete differential-geometry operators of
//!   Meyer, Desbrun, Schröder and Barr (2003), as in section 3.3 of the source chapter: the mixed
//!   Voronoi area (Algorithm 1), the cotangent Laplace–Beltrami operator for the mean curvature
//!   and the angle deficit for the Gaussian curvature; κ1, κ2 from H and K. Fast, no directions.
//! - [`MeshMethod::Tensor`] — Rusinkiewicz (2004), "Estimating curvatures and their derivatives on
//!   triangle meshes": a second fundamental form per face fitted to the change of the vertex
//!   normals along its edges, rotated into each vertex's tangent frame and averaged over a k-ring
//!   with mixed-area weights. Gives κ1, κ2 **and principal directions**. Chosen over a local
//!   quadric fit because it needs no least-squares system per vertex (3 unknowns per face), works
//!   on a 1-ring with any valence and at boundaries, and its scale is set by the ring count.
//!
//! ## Sign and orientation
//! Vertex normals are angle-weighted averages of the face normals (Thürmer and Wüthrich; weights
//! to 1e-5 rad), so they follow the face orientation: counter-clockwise faces seen from outside
//! give outward normals, and then a sphere of radius R has `H = +1/R`. The cotangent operator
//! gives the mean-curvature vector `2H·n` whose length is `|2H|` (chapter eq. for `H_{x_i}`,
//! magnitude only); its **sign** comes from its direction against the vertex normal
//! (docs/methods.md erratum 5). Reversing every face flips the normals, the sign of H and swaps
//! κ1 ↔ −κ2; K does not change.
//!
//! ## Robust cotangents
//! An edge weight is `cot α + cot β` of the two opposite angles. In a sliver a cotangent grows
//! like 1/angle and lets one bad triangle dominate the vertex sum. The operators clamp every
//! cotangent to `±cot(min_angle)` ([`MeshParams::min_angle_degrees`], default 1°,
//! `|cot| ≤ 57.3`); vertices where a clamp was applied get
//! [`Quality::ILL_CONDITIONED`](crate::Quality::ILL_CONDITIONED) (a warning: the value is
//! computed, from a bounded operator). Faces of (near) zero area — see [`DEGENERATE_RATIO`] — have
//! no angles at all: their vertices are flagged [`Quality::DEGENERATE`](crate::Quality::DEGENERATE)
//! and get zero values, never NaN. The mixed area is exact geometry (it only uses cotangents of
//! non-obtuse triangles, which are non-negative and weighted by the squared opposite edge) and is
//! not clamped.
//!
//! ## Boundaries
//! A boundary vertex's angle deficit is `π − Σθ` (docs/methods.md erratum 6), which holds the
//! boundary's own turning as well as the surface's bending. Its cotangent sum holds, besides
//! `2H·n·A`, the boundary's conormal term, a vector in the tangent plane: the operators take H
//! from the sum's component along the vertex normal there (on a flat patch exactly zero, where
//! the length of the sum would report the boundary's turning as bending). Boundary vertices are
//! flagged [`Quality::BOUNDARY`](crate::Quality::BOUNDARY), and classification leaves their K out,
//! so a boundary raises no feature.
//!
//! ## Pointwise and integrated measures
//! `mean`, `gaussian`, `principal_*` are always **per unit area** (pointwise). With
//! [`MeshParams::integrated_measures`] the operators' field also carries the integrated values as
//! extra scalars: [`VERTEX_AREA`] (`A_mixed`), [`INTEGRATED_MEAN_CURVATURE`] (`H·A_mixed`) and
//! [`INTEGRATED_GAUSSIAN_CURVATURE`] (`K·A_mixed`, the angle deficit itself, which sums to
//! `2π·χ` over a closed mesh — Gauss–Bonnet).
//!
//! ## Evaluation
//! One parallel pass over vertices: each vertex walks its incident faces (vertex → face list,
//! ascending) and evaluates only its own corner of each face — the two cotangents opposite its
//! edges, its share of the mixed area, its angle (`mixed_area`) — summing them in registers
//! (`normals`) and writing its [`Sample`](crate::Sample) through the field's one parallel writer
//! ([`CurvatureField::par_fill`]). The angle deficit sums the corner angles exactly with one
//! `atan2` per vertex (a complex product), and the normal's angle weights use a polynomial
//! accurate to 1e-5 rad; docs/performance.md says why no per-face buffer is used. No allocation
//! inside the loop, and the result is bitwise independent of the number of threads. The tensor
//! estimator does need per-face data (the face's second fundamental form) and keeps a per-face
//! pass for it.
//!
//! Both estimators hand the mesh's triangles to the field as its adjacency
//! ([`SampleAdjacency::Triangles`]), so writers and region growing need nothing beside the field.

mod mixed_area;
mod normals;
mod operators;
mod tensor;

use crate::adjacency::SampleAdjacency;
pub use crate::surface::mesh::DEGENERATE_RATIO;
use crate::surface::mesh::TriMesh;
use crate::{CurvatureField, Error, FieldLayout, Progress, Result};

/// Extra field: mixed Voronoi area of each vertex (world units²).
pub const VERTEX_AREA: &str = "VertexArea";
/// Extra field: mean curvature integrated over the vertex's mixed area, `H·A` (world units).
pub const INTEGRATED_MEAN_CURVATURE: &str = "IntegratedMeanCurvature";
/// Extra field: Gaussian curvature integrated over the vertex's mixed area, `K·A` — the angle
/// deficit (dimensionless, radians).
pub const INTEGRATED_GAUSSIAN_CURVATURE: &str = "IntegratedGaussianCurvature";

/// Vertices per progress report and per parallel work unit.
const CHUNK: usize = 8192;

/// Which estimator [`estimate`] runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MeshMethod {
    /// The discrete operators of Meyer et al. (2003): H from the cotangent Laplacian, K from the
    /// angle deficit, κ1, κ2 from H and K; no directions. `method` of the field is
    /// `"mesh/operators"`.
    #[default]
    Operators,
    /// The curvature tensor of Rusinkiewicz (2004): κ1, κ2 and principal directions, averaged
    /// over [`MeshParams::rings`] rings. `method` of the field is `"mesh/tensor"`.
    Tensor,
}

impl MeshMethod {
    /// The method's name, as in the field's `method` after `mesh/`.
    pub fn name(self) -> &'static str {
        match self {
            MeshMethod::Operators => "operators",
            MeshMethod::Tensor => "tensor",
        }
    }
}

/// Parameters of [`estimate`].
#[derive(Debug, Clone, PartialEq)]
pub struct MeshParams {
    /// Which estimator runs. Default [`MeshMethod::Operators`].
    pub method: MeshMethod,
    /// Operators: smallest angle, in degrees, whose cotangent enters the Laplacian unclamped;
    /// cotangents are limited to `±cot(min_angle_degrees)`. Default 1° (`|cot| ≤ 57.3`): low
    /// enough not to touch reasonable meshes (a 256-segment UV sphere's pole triangles have
    /// 1.4°), high enough that a single sliver cannot dominate a vertex sum. Must be in
    /// (0°, 45°].
    pub min_angle_degrees: f64,
    /// Tensor: neighbourhood scale in edge rings: the vertex tensor averages the face tensors of
    /// all faces touching a vertex within `rings − 1` edges of it (1 = the incident faces, as in
    /// Rusinkiewicz 2004). Larger rings smooth noise at the cost of resolution. Default 1; must
    /// be in 1..=4.
    pub rings: usize,
    /// Also report the vertex area as an extra field ([`VERTEX_AREA`]) and, for the operators,
    /// the integrated measures ([`INTEGRATED_MEAN_CURVATURE`],
    /// [`INTEGRATED_GAUSSIAN_CURVATURE`]). Default false.
    pub integrated_measures: bool,
}

impl Default for MeshParams {
    fn default() -> Self {
        MeshParams {
            method: MeshMethod::Operators,
            min_angle_degrees: 1.0,
            rings: 1,
            integrated_measures: false,
        }
    }
}

impl MeshParams {
    /// `cot(min_angle_degrees)`, the operators' cotangent limit, after checking every parameter
    /// (whichever method runs, so that a bad value is never silently ignored).
    fn validated_cot_limit(&self) -> Result<f64> {
        let a = self.min_angle_degrees;
        if !(a.is_finite() && a > 0.0 && a <= 45.0) {
            return Err(Error::parameter(
                "min_angle_degrees",
                format!("must be in (0, 45], got {a}"),
            ));
        }
        if !(1..=4).contains(&self.rings) {
            return Err(Error::parameter(
                "rings",
                format!("must be in 1..=4, got {}", self.rings),
            ));
        }
        Ok(1.0 / a.to_radians().tan())
    }
}

/// Curvature at every vertex of `mesh` by the estimator [`MeshParams::method`] names; see the
/// module docs for sign, clamping, boundary and integrated-measure rules.
///
/// Quality per vertex: the mesh's topology flags ([`TriMesh::vertex_flags`]) plus
/// [`Quality::DEGENERATE`](crate::Quality::DEGENERATE) (a zero-area incident face, zero mixed
/// area or no defined normal), for the operators
/// [`Quality::ILL_CONDITIONED`](crate::Quality::ILL_CONDITIONED) (a cotangent was clamped) and
/// [`Quality::CLAMPED_DISCRIMINANT`](crate::Quality::CLAMPED_DISCRIMINANT). Invalid vertices
/// have zero curvature. The field's adjacency is the mesh's triangles
/// ([`SampleAdjacency::Triangles`]).
///
/// ```
/// use curvkit::curvature::mesh::{MeshMethod, MeshParams, estimate};
/// use curvkit::shapes::mesh::icosphere;
/// use curvkit::{NoProgress, Vec3};
///
/// // a unit icosphere: H ≈ 1, K ≈ 1, and the tensor method adds principal directions
/// let sphere = icosphere(Vec3::zeros(), 1.0, 16)?;
/// let params = MeshParams { method: MeshMethod::Tensor, ..Default::default() };
/// let field = estimate(&sphere, &params, &NoProgress)?;
/// let worst = field.mean.iter().map(|h| (h - 1.0).abs()).fold(0.0, f64::max);
/// assert!(worst < 0.05, "{worst}");
/// assert!(field.directions.is_some());
/// # Ok::<(), curvkit::Error>(())
/// ```
pub fn estimate(
    mesh: &TriMesh,
    params: &MeshParams,
    progress: &dyn Progress,
) -> Result<CurvatureField> {
    let cot_limit = params.validated_cot_limit()?;
    let field = match params.method {
        MeshMethod::Operators => {
            operators::operators(mesh, cot_limit, params.integrated_measures, progress)
        }
        MeshMethod::Tensor => {
            tensor::curvature_tensor(mesh, params.rings, params.integrated_measures, progress)
        }
    };
    Ok(field)
}

/// The columns of a mesh field: vertex positions, no sample positions, directions when the
/// estimator gives them, and the named extra columns.
fn layout(method: &str, directions: bool, extras: Vec<&'static str>) -> FieldLayout {
    FieldLayout {
        dimension: 3,
        method: method.into(),
        sample_positions: false,
        directions,
        extras,
        grid: None,
    }
}

/// `field` with the mesh's triangles as its adjacency: the samples are the mesh's vertices, in
/// order. The copy is parallel, so that its first-touch page faults are spread over the threads.
fn with_triangles(mut field: CurvatureField, mesh: &TriMesh) -> CurvatureField {
    field.adjacency = SampleAdjacency::Triangles(mesh.shared_triangles());
    debug_assert!(field.validate().is_ok());
    field
}
