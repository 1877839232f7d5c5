//! Where the operators can be trusted, and where a vertex takes the local fit instead.
//!
//! The cotangent operators are exact on planes and consistent on smooth surfaces only when the
//! mesh samples the surface evenly around the vertex; `MeshMethod::Auto` keeps them there and
//! fits everywhere else. A vertex is **well shaped** when all of these hold:
//!
//! 1. it is an interior vertex of a manifold part (a boundary vertex has no closed 1-ring: its
//!    cotangent sum holds the boundary's turning, and its angle deficit is not a curvature);
//! 2. no face around it has zero area (the operators have no value there);
//! 3. every angle of every face around it is at least [`WELL_SHAPED_MIN_ANGLE_DEGREES`] (a
//!    sliver's cotangents grow like 1/angle, and the operator's error on a curved surface with
//!    them: on a 2,562-vertex sphere with split edges the vertices touching a sliver have errors
//!    up to 100%, those that do not 1.6e-6, as on the unsplit sphere);
//! 4. it lies in a connected component where at most [`IRREGULAR_COMPONENT_FRACTION`] of the
//!    vertices fail rule 3. Where slivers are common, the mesh was made by a process that does
//!    not sample the surface evenly — marching cubes puts its vertices on grid edges, CAD
//!    tessellators on chords — and there a 1-ring's own geometry departs from the surface by
//!    as much as it bends: on ViennaLS's marching-cubes sphere (46% of the vertices touch an
//!    angle below 10°) the vertices that pass rules 1–3 still have a median error of 19% and
//!    regular, sliver-free patches several rings wide have 50%, while the fit over four rings
//!    has a largest error of 1.6%. Such a component is fitted throughout.
//!
//! The rule holds everywhere on regular meshes (icospheres, UV spheres, tori, the bundled
//! bunny, whose smallest angle is above 10°) and fails on slivers and on marching-cubes meshes;
//! docs/mesh-robustness.md has the measurements. Rule 3 is evaluated inside the operators' own
//! pass (the three cotangents of each face are computed there anyway), so on a well-shaped mesh
//! the rule costs nothing; the components are only labelled, and the failing vertices refitted
//! in a second pass, when some vertex has a sliver.

use rayon::prelude::*;

use crate::Quality;
use crate::surface::mesh::TriMesh;

/// Smallest face angle, in degrees, of a well-shaped 1-ring (rule 3 of the module docs):
/// `|cot| ≤ 5.67`.
pub const WELL_SHAPED_MIN_ANGLE_DEGREES: f64 = 10.0;
/// Fraction of a component's vertices touching a sliver above which the whole component is
/// fitted (rule 4 of the module docs). Regular meshes have none; ViennaLS's marching-cubes
/// sphere has 46%, a sphere with a tenth of its edges split near an end 66%.
pub const IRREGULAR_COMPONENT_FRACTION: f64 = 0.1;
/// `cot` of [`WELL_SHAPED_MIN_ANGLE_DEGREES`]: an angle below it has a larger cotangent.
pub(super) const SLIVER_COT: f64 = 5.671_281_819_617_709;

/// Which vertices take the fit; an empty list means none.
#[derive(Debug, Clone, Default)]
pub(super) struct FitChoice {
    fit: Vec<bool>,
}

impl FitChoice {
    /// True when vertex `v` takes the fit.
    #[inline]
    pub(super) fn fits(&self, v: usize) -> bool {
        self.fit.get(v).copied().unwrap_or(false)
    }

    /// Number of vertices that fit.
    pub(super) fn count(&self) -> usize {
        self.fit.iter().filter(|&&f| f).count()
    }

    /// True when no vertex fits.
    pub(super) fn is_empty(&self) -> bool {
        self.fit.is_empty()
    }

    fn from_flags(fit: Vec<bool>) -> FitChoice {
        if fit.iter().any(|&f| f) {
            FitChoice { fit }
        } else {
            FitChoice::default()
        }
    }
}

/// Rules 1 and 2: the vertices where the operators have no value at all (boundary vertices and
/// vertices on a zero-area face) — what `MeshMethod::Operators` fits.
pub(super) fn fit_where_undefined(mesh: &TriMesh) -> FitChoice {
    FitChoice::from_flags(
        mesh.vertex_flags()
            .par_iter()
            .map(|&q| undefined(q))
            .collect(),
    )
}

/// Rules 3 and 4, after the operators have run: the vertices besides `fitted` that `Auto` fits,
/// given which vertices touch a sliver (`touches_sliver`, from the operators' own pass, so that a
/// well-shaped mesh costs nothing more than the operators). Empty when nothing is to be refitted.
pub(super) fn refit_where_ill_shaped(
    mesh: &TriMesh,
    touches_sliver: &[bool],
    fitted: &FitChoice,
) -> FitChoice {
    if !touches_sliver.iter().any(|&s| s) {
        return FitChoice::default();
    }
    let flags = mesh.vertex_flags();
    let mut refit: Vec<bool> = (0..mesh.vertex_count())
        .into_par_iter()
        .with_min_len(4096)
        .map(|v| touches_sliver[v] && fittable(flags[v]) && !fitted.fits(v))
        .collect();
    fit_irregular_components(mesh, touches_sliver, fitted, &mut refit);
    FitChoice::from_flags(refit)
}

/// A vertex whose operator value does not exist, but whose fit may: on a boundary or a zero-area
/// face, and not otherwise invalid (non-manifold and isolated vertices stay invalid).
fn undefined(q: Quality) -> bool {
    fittable(q) && q.intersects(Quality::BOUNDARY | Quality::DEGENERATE)
}

/// A vertex the fit can take: not non-manifold or isolated.
fn fittable(q: Quality) -> bool {
    !q.intersects(Quality::NON_MANIFOLD | Quality::TOO_FEW_NEIGHBOURS)
}

/// Rule 4: every vertex of a component in which more than [`IRREGULAR_COMPONENT_FRACTION`] of
/// the vertices touch a sliver takes the fit (marked in `refit` unless already `fitted`).
/// Components by union–find over the faces' edges.
fn fit_irregular_components(
    mesh: &TriMesh,
    touches_sliver: &[bool],
    fitted: &FitChoice,
    refit: &mut [bool],
) {
    let n = mesh.vertex_count();
    let mut parent: Vec<u32> = (0..n as u32).collect();
    for t in mesh.triangles() {
        union(&mut parent, t[0], t[1]);
        union(&mut parent, t[1], t[2]);
    }
    let mut vertices = vec![0u32; n];
    let mut slivers = vec![0u32; n];
    let roots: Vec<u32> = (0..n as u32).map(|v| find(&mut parent, v)).collect();
    for v in 0..n {
        if mesh.faces_of(v).is_empty() {
            continue;
        }
        let r = roots[v] as usize;
        vertices[r] += 1;
        slivers[r] += u32::from(touches_sliver[v]);
    }
    for v in 0..n {
        let r = roots[v] as usize;
        let irregular =
            f64::from(slivers[r]) > IRREGULAR_COMPONENT_FRACTION * f64::from(vertices[r]);
        if irregular && fittable(mesh.vertex_flags()[v]) && !fitted.fits(v) {
            refit[v] = true;
        }
    }
}

/// The root of `v`, halving the path on the way.
fn find(parent: &mut [u32], mut v: u32) -> u32 {
    while parent[v as usize] != v {
        let grandparent = parent[parent[v as usize] as usize];
        parent[v as usize] = grandparent;
        v = grandparent;
    }
    v
}

/// Joins the sets of `a` and `b` (the smaller root becomes the parent: deterministic).
fn union(parent: &mut [u32], a: u32, b: u32) {
    let (ra, rb) = (find(parent, a), find(parent, b));
    if ra != rb {
        let (low, high) = if ra < rb { (ra, rb) } else { (rb, ra) };
        parent[high as usize] = low;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sliver_cotangent_is_that_of_the_minimum_angle() {
        let cot = 1.0 / WELL_SHAPED_MIN_ANGLE_DEGREES.to_radians().tan();
        assert!((SLIVER_COT - cot).abs() < 1e-14, "{cot}");
    }
}
