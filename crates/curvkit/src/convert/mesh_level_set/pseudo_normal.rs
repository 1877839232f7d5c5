//! Angle-weighted pseudo-normals (Bærentzen & Aanæs, "Signed distance computation using the
//! angle weighted pseudonormal", IEEE TVCG 11(3), 2005).
//!
//! For a closed, consistently oriented 2-manifold mesh, the sign of `(p − q)·n` is the side of
//! `p`, where `q` is a closest point of the mesh to `p` and `n` the pseudo-normal of the feature
//! `q` lies on: the face normal inside a face, the sum of the two face normals on an edge, and
//! the sum of the incident face normals weighted by their angle at the vertex on a vertex. The
//! plain face normal is not enough: at an edge or a vertex the closest point is shared by
//! several faces whose normals can disagree about the side.

use rayon::prelude::*;

use super::triangle::Feature;
use crate::Vec3;
use crate::surface::mesh::TriMesh;

/// No face across an edge (a boundary edge).
const NO_FACE: u32 = u32::MAX;

/// The pseudo-normals of a mesh: unit face normals, the face across each edge, and the
/// angle-weighted vertex normals.
#[derive(Debug)]
pub(crate) struct PseudoNormals {
    triangles: Vec<[u32; 3]>,
    faces: Vec<Vec3>,
    across: Vec<[u32; 3]>,
    vertices: Vec<Vec3>,
}

/// The unit normal of triangle `t`, zero for a degenerate one (it then adds nothing to the
/// edge and vertex pseudo-normals it takes part in; see [`PseudoNormals::around`] for its
/// own interior).
fn unit_normal(p: &[Vec3], t: &[u32; 3]) -> Vec3 {
    let [a, b, c] = t.map(|v| p[v as usize]);
    let n = (b - a).cross(&(c - a));
    let len = n.norm();
    if len > 0.0 && len.is_finite() {
        n / len
    } else {
        Vec3::zeros()
    }
}

/// The interior angle of triangle `t` at its corner `k`.
fn corner_angle(p: &[Vec3], t: &[u32; 3], k: usize) -> f64 {
    let o = p[t[k] as usize];
    let u = p[t[(k + 1) % 3] as usize] - o;
    let v = p[t[(k + 2) % 3] as usize] - o;
    u.cross(&v).norm().atan2(u.dot(&v))
}

impl PseudoNormals {
    pub(crate) fn new(mesh: &TriMesh) -> PseudoNormals {
        let p = mesh.positions();
        let triangles = mesh.triangles().to_vec();
        let degenerate = mesh.degenerate_faces();
        let faces: Vec<Vec3> = triangles
            .par_iter()
            .zip(degenerate)
            .map(|(t, &d)| if d { Vec3::zeros() } else { unit_normal(p, t) })
            .collect();
        let across = (0..triangles.len())
            .into_par_iter()
            .map(|f| {
                let t = triangles[f];
                std::array::from_fn(|k| {
                    let (u, v) = (t[k], t[(k + 1) % 3]);
                    mesh.faces_of(u as usize)
                        .iter()
                        .copied()
                        .find(|&g| g as usize != f && triangles[g as usize].contains(&v))
                        .unwrap_or(NO_FACE)
                })
            })
            .collect();
        let vertices = (0..mesh.vertex_count())
            .into_par_iter()
            .map(|v| {
                mesh.faces_of(v)
                    .iter()
                    .map(|&g| {
                        let t = &triangles[g as usize];
                        let k = t.iter().position(|&c| c as usize == v).unwrap_or(0);
                        faces[g as usize] * corner_angle(p, t, k)
                    })
                    .sum()
            })
            .collect();
        PseudoNormals {
            triangles,
            faces,
            across,
            vertices,
        }
    }

    /// The pseudo-normal of `feature` of face `face` (not normalised: only its direction is
    /// used).
    #[inline]
    pub(crate) fn at(&self, face: u32, feature: Feature) -> Vec3 {
        let f = face as usize;
        match feature {
            Feature::Face => {
                let n = self.faces[f];
                if n == Vec3::zeros() {
                    self.around(f)
                } else {
                    n
                }
            }
            Feature::Edge(k) => {
                let other = self.across[f][k as usize];
                let n = self.faces[f];
                match self.faces.get(other as usize) {
                    Some(m) => n + m,
                    None => n,
                }
            }
            Feature::Vertex(k) => self.vertices[self.triangles[f][k as usize] as usize],
        }
    }

    /// The normals of the faces across the three edges of face `f`: what stands in for the
    /// normal of a degenerate face, whose "interior" is a segment or a point shared with them.
    fn around(&self, f: usize) -> Vec3 {
        self.across[f]
            .iter()
            .filter_map(|&g| self.faces.get(g as usize))
            .sum()
    }
}
