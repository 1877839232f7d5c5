//! Triangle mesh → narrow-band signed distance on a sparse grid (docs/mesh-to-level-set.md).
//!
//! Distances are exact point–triangle distances (Ericson 2005, §5.1.5) found through a flat
//! bounding-volume hierarchy ([`bvh`]). The sign comes from angle-weighted pseudo-normals
//! (Bærentzen & Aanæs 2005) on closed, consistently oriented manifold meshes, or from the
//! generalized winding number (Jacobson et al. 2013, evaluated hierarchically as Barill et al.
//! 2018) when the caller accepts open or non-manifold meshes. φ < 0 inside, normals outward.

mod band;
mod bvh;
mod pseudo_normal;
mod triangle;

pub use band::{MAX_CANDIDATE_POINTS, MAX_TILE_ENTRIES, mesh_to_level_set};

use rayon::prelude::*;

use crate::surface::level_set::SparseGrid3;
use crate::surface::mesh::TriMesh;
use crate::{Error, Result, Vec3};
use bvh::{Bvh, Nearest, corners_of};
use pseudo_normal::PseudoNormals;

/// How [`mesh_to_level_set`] and [`MeshDistance`] decide the side of a point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SignPolicy {
    /// Pseudo-normals; a mesh that is not a closed, consistently oriented manifold (boundary,
    /// non-manifold or inconsistently oriented edges, non-manifold vertices) is an error,
    /// because its inside is not defined.
    #[default]
    RequireClosed,
    /// Pseudo-normals on a closed manifold mesh; on any other mesh the winding number, with a
    /// warning in the report.
    WindingNumberIfOpen,
    /// The winding number on every mesh (slower: a hierarchical sum per band point).
    WindingNumber,
}

/// The sign method a conversion used.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SignMethod {
    /// Angle-weighted pseudo-normal at the closest feature (Bærentzen & Aanæs 2005): exact for
    /// closed, consistently oriented manifold meshes.
    PseudoNormal,
    /// Generalized winding number ≥ ½ is inside (Jacobson et al. 2013): robust to small cracks,
    /// holes and non-manifold parts.
    WindingNumber,
}

impl SignMethod {
    /// Short name for reports.
    pub fn name(self) -> &'static str {
        match self {
            SignMethod::PseudoNormal => "pseudo-normal",
            SignMethod::WindingNumber => "winding-number",
        }
    }
}

/// How to convert a mesh to a narrow-band level set.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshLevelSetParams {
    /// Grid spacing Δx in world units. `None` (the default) takes the mesh's mean edge length,
    /// so that the grid resolves about what the mesh resolves.
    pub spacing: Option<f64>,
    /// Narrow-band half-width W in grid spacings: points closer than W·Δx to the surface hold
    /// the signed distance, the others read ±W·Δx. Default 3, like `curvkit shape --band` and
    /// OpenVDB; the curvature stencils need at least 2. Must exceed 1: inside a tile, the side
    /// of the points outside the band is filled from their neighbours in the band, which is
    /// only safe when two neighbours on opposite sides are both in the band.
    pub band_half_width: f64,
    /// Sign method and what to do with open meshes. Default [`SignPolicy::RequireClosed`].
    pub sign: SignPolicy,
}

impl Default for MeshLevelSetParams {
    fn default() -> Self {
        MeshLevelSetParams {
            spacing: None,
            band_half_width: 3.0,
            sign: SignPolicy::RequireClosed,
        }
    }
}

/// What a conversion did.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshLevelSetReport {
    /// The spacing used (given, or derived from the mesh).
    pub spacing: f64,
    /// Active (in-band) grid points.
    pub band_points: usize,
    /// Stored tiles.
    pub tiles: usize,
    /// Candidate tiles evaluated (those the triangles' boxes widened by the band touch).
    pub candidate_tiles: usize,
    /// The sign method used.
    pub sign: SignMethod,
    /// Things the caller should know: the winding number standing in for an open mesh, inward
    /// faces, degenerate faces.
    pub warnings: Vec<String>,
}

/// A mesh converted to a narrow-band level set.
#[derive(Debug, Clone)]
pub struct MeshLevelSet {
    /// The signed distance on the band; grid index 0 at the world origin.
    pub grid: SparseGrid3,
    /// What the conversion did.
    pub report: MeshLevelSetReport,
}

/// How [`MeshDistance`] signs distances.
#[derive(Debug)]
enum Signer {
    PseudoNormal(PseudoNormals),
    WindingNumber,
}

/// Exact distances and signed distances to a triangle mesh, for many queries: the hierarchy
/// and the pseudo-normals are built once. All values are `f64`; a sparse grid stores them as
/// `f32`.
#[derive(Debug)]
pub struct MeshDistance {
    bvh: Bvh,
    signer: Signer,
    /// −1 when the faces point inward (negative signed volume), so that φ < 0 stays inside.
    orientation: f64,
    warnings: Vec<String>,
}

/// Signed volume of a mesh (divergence theorem): positive when its faces point outward.
fn signed_volume(mesh: &TriMesh) -> f64 {
    let p = mesh.positions();
    mesh.triangles()
        .par_iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| p[v as usize]);
            a.dot(&b.cross(&c)) / 6.0
        })
        .sum()
}

/// Why a mesh has no well-defined inside for pseudo-normals, or `None` when it has one.
fn openness(mesh: &TriMesh) -> Option<String> {
    let r = mesh.report();
    let closed = r.boundary_edges == 0
        && r.non_manifold_edges == 0
        && r.inconsistent_edges == 0
        && r.non_manifold_vertices == 0;
    (!closed).then(|| {
        format!(
            "the mesh is not a closed, consistently oriented manifold ({} boundary edges, {} \
             non-manifold edges, {} inconsistently oriented edges, {} non-manifold vertices)",
            r.boundary_edges, r.non_manifold_edges, r.inconsistent_edges, r.non_manifold_vertices
        )
    })
}

impl MeshDistance {
    /// Prepares distance queries on `mesh`, choosing the sign method by `sign`.
    ///
    /// Errors: [`Error::InvalidInput`] for a mesh that is not a closed, consistently oriented
    /// manifold under [`SignPolicy::RequireClosed`] (the message counts the defects).
    pub fn new(mesh: &TriMesh, sign: SignPolicy) -> Result<MeshDistance> {
        let mut warnings = Vec::new();
        let open = openness(mesh);
        let method = match (sign, &open) {
            (SignPolicy::WindingNumber, _) => SignMethod::WindingNumber,
            (SignPolicy::RequireClosed, None) | (SignPolicy::WindingNumberIfOpen, None) => {
                SignMethod::PseudoNormal
            }
            (SignPolicy::RequireClosed, Some(why)) => {
                return Err(Error::InvalidInput(format!(
                    "{why}: its inside is not defined for the pseudo-normal sign; repair it, or \
                     accept the winding-number sign (SignPolicy::WindingNumberIfOpen)"
                )));
            }
            (SignPolicy::WindingNumberIfOpen, Some(why)) => {
                warnings.push(format!("{why}: signed by the generalized winding number"));
                SignMethod::WindingNumber
            }
        };
        let degenerate = mesh.report().degenerate_faces;
        if degenerate > 0 {
            warnings.push(format!(
                "{degenerate} degenerate faces: their distances are those of their edges"
            ));
        }
        let volume = signed_volume(mesh);
        let orientation = if volume < 0.0 {
            warnings.push(format!(
                "the faces point inward (signed volume {volume:.6e}): signs are flipped so that \
                 φ < 0 inside"
            ));
            -1.0
        } else {
            1.0
        };
        let corners = corners_of(mesh.positions(), mesh.triangles());
        let winding = method == SignMethod::WindingNumber;
        let (bvh, signer) = if winding {
            (Bvh::new(corners, true), Signer::WindingNumber)
        } else {
            rayon::join(
                || Bvh::new(corners, false),
                || Signer::PseudoNormal(PseudoNormals::new(mesh)),
            )
        };
        Ok(MeshDistance {
            bvh,
            signer,
            orientation,
            warnings,
        })
    }

    /// The sign method in use.
    pub fn sign_method(&self) -> SignMethod {
        match self.signer {
            Signer::PseudoNormal(_) => SignMethod::PseudoNormal,
            Signer::WindingNumber => SignMethod::WindingNumber,
        }
    }

    /// Warnings found while preparing (see [`MeshLevelSetReport::warnings`]).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// The exact (unsigned) distance from `p` to the mesh.
    ///
    /// Errors: [`Error::InvalidInput`] for a non-finite `p`.
    pub fn distance(&self, p: Vec3) -> Result<f64> {
        Ok(self.nearest(p)?.distance_squared.sqrt())
    }

    /// The signed distance from `p` to the mesh, negative inside.
    ///
    /// Errors: [`Error::InvalidInput`] for a non-finite `p`.
    pub fn signed_distance(&self, p: Vec3) -> Result<f64> {
        let nearest = self.nearest(p)?;
        Ok(self.side(p, &nearest) * nearest.distance_squared.sqrt())
    }

    fn nearest(&self, p: Vec3) -> Result<Nearest> {
        nearest(&self.bvh, p)
    }

    /// −1 when `p` is inside, +1 outside, given its nearest triangle.
    #[inline]
    fn side(&self, p: Vec3, nearest: &Nearest) -> f64 {
        let inside = match &self.signer {
            Signer::PseudoNormal(normals) => {
                let n = normals.at(nearest.face, nearest.feature);
                self.orientation * (p - nearest.point).dot(&n) < 0.0
            }
            Signer::WindingNumber => self.orientation * self.bvh.winding_number(p) > 0.5,
        };
        if inside { -1.0 } else { 1.0 }
    }
}

/// The triangle of `bvh` nearest to a finite `p`.
fn nearest(bvh: &Bvh, p: Vec3) -> Result<Nearest> {
    if !p.iter().all(|c| c.is_finite()) {
        return Err(Error::InvalidInput(format!(
            "query point ({}, {}, {}) is not finite",
            p.x, p.y, p.z
        )));
    }
    bvh.nearest(p, f64::INFINITY)
        .ok_or_else(|| Error::Empty("mesh has no triangles".into()))
}

/// Exact distances from each of `points` to `mesh`, in parallel (no sign, so any mesh).
///
/// Errors: a non-finite point ([`Error::InvalidInput`], naming its index).
pub fn distances_to_mesh(mesh: &TriMesh, points: &[Vec3]) -> Result<Vec<f64>> {
    let bvh = Bvh::new(corners_of(mesh.positions(), mesh.triangles()), false);
    per_point(points, |p| {
        nearest(&bvh, p).map(|n| n.distance_squared.sqrt())
    })
}

/// Exact signed distances (negative inside) from each of `points` to `mesh`, signed as `sign`
/// says; also the method used.
///
/// Errors: as [`MeshDistance::new`]; a non-finite point.
pub fn signed_distances_to_mesh(
    mesh: &TriMesh,
    points: &[Vec3],
    sign: SignPolicy,
) -> Result<(Vec<f64>, SignMethod)> {
    let distance = MeshDistance::new(mesh, sign)?;
    let values = per_point(points, |p| distance.signed_distance(p))?;
    Ok((values, distance.sign_method()))
}

fn per_point(points: &[Vec3], f: impl Fn(Vec3) -> Result<f64> + Sync) -> Result<Vec<f64>> {
    points
        .par_iter()
        .enumerate()
        .map(|(i, &p)| {
            f(p).map_err(|e| match e {
                Error::InvalidInput(m) => Error::InvalidInput(format!("point {i}: {m}")),
                other => other,
            })
        })
        .collect()
}
