//! Triangle-mesh curvature: discrete operators and curvature tensors.
//!
//! Four estimators behind one entry point, [`estimate`], chosen by [`MeshParams::method`], all
//! producing a [`CurvatureField`] with one sample per vertex:
//!
//! - [`MeshMethod::Auto`] (the default) — the operators where the vertex's 1-ring is well shaped,
//!   the fit where it is not: interior, no zero-area face, no angle below
//!   [`WELL_SHAPED_MIN_ANGLE_DEGREES`] around the vertex, and in a part of the mesh where at most
//!   [`IRREGULAR_COMPONENT_FRACTION`] of the vertices touch such a sliver (docs/mesh-robustness.md
//!   says why and has the measurements). On a well-shaped mesh it gives the operators' values bit for bit.
//! - [`MeshMethod::Operators`] — the discrete differential-geometry operators of Meyer, Desbrun,
//!   Schröder and Barr (2003), as in section 3.3 of the source chapter: the mixed Voronoi area
//!   (Algorithm 1), the cotangent Laplace–Beltrami operator for the mean curvature and the angle
//!   deficit for the Gaussian curvature; κ1, κ2 from H and K. Fast, no directions.
//! - [`MeshMethod::Fit`] — the point-cloud jet of Cazals and Pouget (2005) (chapter §3.2,
//!   [`crate::curvature::point_cloud::jet`]) over the vertex's rings ([`FitNeighbourhood`]) in
//!   the frame of its angle-weighted normal; κ1, κ2 **and principal directions**. Independent of
//!   the triangles' shapes (only their connectivity chooses the neighbours), so slivers and
//!   marching-cubes meshes do not hurt it; slower.
//! - [`MeshMethod::Tensor`] — Rusinkiewicz (2004), "Estimating curvatures and their derivatives on
//!   triangle meshes": a second fundamental form per face fitted to the change of the vertex
//!   normals along its edges, rotated into each vertex's tangent frame and averaged over a k-ring
//!   with mixed-area weights. Gives κ1, κ2 and principal directions.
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
//! ## Cotangents and slivers
//! An edge weight is `cot α + cot β` of the two opposite angles. The operators use the true
//! cotangents by default: only then is the Laplacian of the positions exactly zero on a plane and
//! the discrete mean-curvature normal on a smooth patch (linear precision). A sliver's cotangent
//! grows like 1/angle, and with it the operator's error on a curved surface; vertices whose
//! 1-ring has an angle below [`WELL_SHAPED_MIN_ANGLE_DEGREES`] are flagged
//! [`Quality::ILL_CONDITIONED`](crate::Quality::ILL_CONDITIONED) by the operators, and fitted by
//! `Auto`. [`MeshParams::min_angle_degrees`] clamps every cotangent to `±cot(min_angle)` as an
//! explicit option, at the cost of linear precision (a residual growing like 1/area at the
//! clamped vertices, which are flagged ill-conditioned). Faces of (near) zero area — see
//! [`DEGENERATE_RATIO`] — have no angles at all: the operators have no value at their vertices,
//! which take the fit. The mixed area is exact geometry (it only uses cotangents of non-obtuse
//! triangles, which are non-negative and weighted by the squared opposite edge) and is never
//! clamped.
//!
//! ## Boundaries
//! A boundary vertex has no closed 1-ring: its cotangent sum holds the boundary's conormal term
//! and its angle deficit the boundary's turning. The operators and `Auto` give it the fit over its
//! one-sided neighbourhood instead ([`Quality::FITTED`](crate::Quality::FITTED)), so a flat open
//! patch has H = K = 0 at every vertex and a hemisphere's rim is as accurate as its interior;
//! [`Quality::BOUNDARY`](crate::Quality::BOUNDARY) stays set as a warning (the neighbourhood is
//! one-sided). The tensor keeps its own one-sided average.
//!
//! ## Pointwise and integrated measures
//! `mean`, `gaussian`, `principal_*` are always **per unit area** (pointwise). With
//! [`MeshParams::integrated_measures`] the operators' field also carries the integrated values as
//! extra scalars: [`VERTEX_AREA`] (`A_mixed`), [`INTEGRATED_MEAN_CURVATURE`] (`H·A_mixed`) and
//! [`INTEGRATED_GAUSSIAN_CURVATURE`] (`K·A_mixed`, the angle deficit itself, which sums to
//! `2π·χ` over a closed mesh — Gauss–Bonnet — where every vertex takes the operators; `K·A` of
//! the fit at fitted vertices).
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
//! pass for it. A fitted vertex collects its rings by breadth-first search over the vertex → face
//! lists into per-worker buffers (no allocation once they have grown) and solves the quadric and
//! quartic jets from one set of moments.
//!
//! Every estimator hands the mesh's triangles to the field as its adjacency
//! ([`SampleAdjacency::Triangles`]), so writers and region growing need nothing beside the field.

mod fit;
mod mixed_area;
mod normals;
mod operators;
mod tensor;
mod well_shaped;

pub use fit::{DEFAULT_FIT_VERTICES, MAX_FIT_RINGS, MAX_FIT_VERTICES};
pub use well_shaped::{IRREGULAR_COMPONENT_FRACTION, WELL_SHAPED_MIN_ANGLE_DEGREES};

use self::fit::VertexFit;
pub(crate) use self::normals::vertex_normal;
use crate::adjacency::SampleAdjacency;
use crate::curvature::point_cloud::jet::MAX_DEGREE;
pub use crate::surface::mesh::DEGENERATE_RATIO;
use crate::surface::mesh::TriMesh;
use crate::{CurvatureField, Error, FieldLayout, Progress, Result, Vec3};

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
    /// The operators where the vertex's 1-ring is well shaped, the fit where it is not (the
    /// module docs give the rule); the fitted vertices carry
    /// [`Quality::FITTED`](crate::Quality::FITTED). No directions. `method` of the field is
    /// `"mesh/auto"`.
    #[default]
    Auto,
    /// The discrete operators of Meyer et al. (2003): H from the cotangent Laplacian, K from the
    /// angle deficit, κ1, κ2 from H and K; no directions. Boundary vertices and vertices next to
    /// a zero-area face, where the operators have no value, take the fit
    /// ([`Quality::FITTED`](crate::Quality::FITTED)). `method` of the field is
    /// `"mesh/operators"`.
    Operators,
    /// The local fit at every vertex: the point-cloud jet over the vertex's neighbourhood
    /// ([`MeshParams::fit_neighbourhood`], [`MeshParams::degree`]) in the frame of its
    /// angle-weighted normal; κ1, κ2 **and principal directions**. `method` of the field is
    /// `"mesh/fit"`.
    Fit,
    /// The curvature tensor of Rusinkiewicz (2004): κ1, κ2 and principal directions, averaged
    /// over [`MeshParams::rings`] rings. `method` of the field is `"mesh/tensor"`.
    Tensor,
}

impl MeshMethod {
    /// The method's name, as in the field's `method` after `mesh/`.
    pub fn name(self) -> &'static str {
        match self {
            MeshMethod::Auto => "auto",
            MeshMethod::Operators => "operators",
            MeshMethod::Fit => "fit",
            MeshMethod::Tensor => "tensor",
        }
    }
}

/// The vertices the fit of a vertex takes, beside the vertex itself.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum FitNeighbourhood {
    /// Whole edge rings, added until they hold at least [`DEFAULT_FIT_VERTICES`] vertices
    /// (four rings of a regular mesh) or [`MAX_FIT_RINGS`] rings are taken.
    #[default]
    Default,
    /// The vertices within this many edges (1..=[`MAX_FIT_RINGS`]).
    Rings(usize),
    /// The vertices within this distance (world units) of the vertex that are reached along
    /// edges without leaving it.
    Radius(f64),
}

/// Parameters of [`estimate`].
#[derive(Debug, Clone, PartialEq)]
pub struct MeshParams {
    /// Which estimator runs. Default [`MeshMethod::Auto`].
    pub method: MeshMethod,
    /// Operators: limit the cotangents to `±cot(min_angle_degrees)`, flagging the vertices where
    /// a limit was applied [`Quality::ILL_CONDITIONED`](crate::Quality::ILL_CONDITIONED).
    /// Default `None`: **no limit**, because clamping breaks the operator's linear precision —
    /// with the true cotangents the Laplacian of the positions is exactly zero on a plane and
    /// exactly the mean-curvature normal's discrete value on a smooth surface, with a clamped one
    /// it keeps a residual of the order of the clamped weight's error times the edge, which
    /// grows like 1/area (on the Stanford dragon, correlation of H with libigl 0.525 clamped at
    /// 1°, 0.9996 unclamped). When given, in (0°, 45°].
    pub min_angle_degrees: Option<f64>,
    /// Tensor: neighbourhood scale in edge rings: the vertex tensor averages the face tensors of
    /// all faces touching a vertex within `rings − 1` edges of it (1 = the incident faces, as in
    /// Rusinkiewicz 2004). Larger rings smooth noise at the cost of resolution. Default 1; must
    /// be in 1..=4.
    pub rings: usize,
    /// Fit (and the fitted vertices of the other methods): the vertices each fit takes. Wider
    /// neighbourhoods average out measurement noise (the curvature error from position noise σ
    /// falls like σ/(h²·√n) for radius h and n vertices) at the cost of resolution (features
    /// narrower than h are smoothed). Default [`FitNeighbourhood::Default`].
    pub fit_neighbourhood: FitNeighbourhood,
    /// Fit: degree of the jet, 2..=4; `None` (the default) fits degree 2 and 4 and keeps the
    /// quartic where it explains the quadric's residual
    /// ([`fit_point_selecting_degree`](crate::curvature::point_cloud::jet::fit_point_selecting_degree)).
    pub degree: Option<usize>,
    /// Also report the vertex area as an extra field ([`VERTEX_AREA`]) and, except for the
    /// tensor, the integrated measures ([`INTEGRATED_MEAN_CURVATURE`],
    /// [`INTEGRATED_GAUSSIAN_CURVATURE`]). Default false.
    pub integrated_measures: bool,
}

impl Default for MeshParams {
    fn default() -> Self {
        MeshParams {
            method: MeshMethod::Auto,
            min_angle_degrees: None,
            rings: 1,
            fit_neighbourhood: FitNeighbourhood::Default,
            degree: None,
            integrated_measures: false,
        }
    }
}

impl MeshParams {
    /// The operators' cotangent limit (infinite when unclamped), after checking every parameter
    /// (whichever method runs, so that a bad value is never silently ignored).
    fn validated_cot_limit(&self) -> Result<f64> {
        if !(1..=4).contains(&self.rings) {
            return Err(Error::parameter(
                "rings",
                format!("must be in 1..=4, got {}", self.rings),
            ));
        }
        match self.fit_neighbourhood {
            FitNeighbourhood::Default => {}
            FitNeighbourhood::Rings(r) => {
                if !(1..=MAX_FIT_RINGS).contains(&r) {
                    return Err(Error::parameter(
                        "fit_neighbourhood",
                        format!("rings must be in 1..={MAX_FIT_RINGS}, got {r}"),
                    ));
                }
            }
            FitNeighbourhood::Radius(r) => {
                if !(r.is_finite() && r > 0.0) {
                    return Err(Error::parameter(
                        "fit_neighbourhood",
                        format!("radius must be finite and > 0, got {r}"),
                    ));
                }
            }
        }
        if let Some(d) = self.degree {
            if !(2..=MAX_DEGREE).contains(&d) {
                return Err(Error::parameter(
                    "degree",
                    format!("must be in 2..={MAX_DEGREE}, got {d}"),
                ));
            }
        }
        match self.min_angle_degrees {
            None => Ok(f64::INFINITY),
            Some(a) if a.is_finite() && a > 0.0 && a <= 45.0 => Ok(1.0 / a.to_radians().tan()),
            Some(a) => Err(Error::parameter(
                "min_angle_degrees",
                format!("must be in (0, 45], got {a}"),
            )),
        }
    }

    fn vertex_fit(&self) -> VertexFit {
        VertexFit {
            neighbourhood: self.fit_neighbourhood,
            degree: self.degree,
            max_condition: FIT_MAX_CONDITION,
        }
    }
}

/// Condition estimate of the fit above which a fitted vertex is flagged
/// [`Quality::ILL_CONDITIONED`](crate::Quality::ILL_CONDITIONED), as for point clouds.
const FIT_MAX_CONDITION: f64 = 1e6;

/// Curvature at every vertex of `mesh` by the estimator [`MeshParams::method`] names; see the
/// module docs for sign, clamping, boundary and integrated-measure rules.
///
/// Quality per vertex: the mesh's topology flags ([`TriMesh::vertex_flags`]) plus
/// [`Quality::DEGENERATE`](crate::Quality::DEGENERATE) (no value could be computed: a zero-area
/// incident face for the operators, no defined normal, a failed fit),
/// [`Quality::FITTED`](crate::Quality::FITTED) (the value is the local fit's),
/// [`Quality::ILL_CONDITIONED`](crate::Quality::ILL_CONDITIONED) (operators: the 1-ring has an
/// angle below [`WELL_SHAPED_MIN_ANGLE_DEGREES`] or a cotangent was clamped; fit: a badly spread
/// neighbourhood) and [`Quality::CLAMPED_DISCRIMINANT`](crate::Quality::CLAMPED_DISCRIMINANT).
/// Invalid vertices have zero curvature. The field's adjacency is the mesh's triangles
/// ([`SampleAdjacency::Triangles`]).
///
/// ```
/// use curvkit::curvature::mesh::{MeshMethod, MeshParams, estimate};
/// use curvkit::shapes::mesh::icosphere;
/// use curvkit::{NoProgress, Vec3};
///
/// // a unit icosphere: H ≈ 1, K ≈ 1, and the fit adds principal directions
/// let sphere = icosphere(Vec3::zeros(), 1.0, 16)?;
/// let params = MeshParams { method: MeshMethod::Fit, ..Default::default() };
/// let field = estimate(&sphere, &params, &NoProgress)?;
/// let worst = field.mean.iter().map(|h| (h - 1.0).abs()).fold(0.0, f64::max);
/// assert!(worst < 2e-3, "{worst}");
/// assert!(field.directions.is_some());
/// # Ok::<(), curvkit::Error>(())
/// ```
pub fn estimate(
    mesh: &TriMesh,
    params: &MeshParams,
    progress: &dyn Progress,
) -> Result<CurvatureField> {
    params.validated_cot_limit()?;
    let factor = crate::scale::working_scale(extent(mesh.positions()));
    if factor == 1.0 {
        return estimate_in_units(mesh, params, progress);
    }
    // Areas, cotangents and the fit's moments square the coordinates: a mesh near 1e155 or
    // 1e-155 units is estimated at unit size and its field scaled back exactly.
    let scaled = mesh.scaled(factor)?;
    let mut params = params.clone();
    if let FitNeighbourhood::Radius(r) = &mut params.fit_neighbourhood {
        *r *= factor;
    }
    let mut field = estimate_in_units(&scaled, &params, progress)?;
    field.undo_working_scale(factor, mesh.positions(), |name| match name {
        VERTEX_AREA => 2,
        INTEGRATED_MEAN_CURVATURE => 1,
        _ => 0,
    });
    Ok(field)
}

/// The largest side of the bounding box of `points`.
fn extent(points: &[Vec3]) -> f64 {
    let (lo, hi) = points.iter().fold(
        (Vec3::repeat(f64::INFINITY), Vec3::repeat(f64::NEG_INFINITY)),
        |(lo, hi), p| (lo.inf(p), hi.sup(p)),
    );
    (hi - lo).max()
}

/// [`estimate`] in the mesh's own units.
fn estimate_in_units(
    mesh: &TriMesh,
    params: &MeshParams,
    progress: &dyn Progress,
) -> Result<CurvatureField> {
    let cot_limit = params.validated_cot_limit()?;
    let fit = params.vertex_fit();
    let integrated = params.integrated_measures;
    let field = match params.method {
        MeshMethod::Auto => operators::evaluate(
            mesh,
            "mesh/auto",
            cot_limit,
            fit,
            true,
            integrated,
            progress,
        ),
        MeshMethod::Operators => operators::evaluate(
            mesh,
            "mesh/operators",
            cot_limit,
            fit,
            false,
            integrated,
            progress,
        ),
        MeshMethod::Fit => operators::fit_everywhere(mesh, fit, integrated, progress),
        MeshMethod::Tensor => tensor::curvature_tensor(mesh, params.rings, integrated, progress),
    };
    crate::progress::checkpoint(progress)?;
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
