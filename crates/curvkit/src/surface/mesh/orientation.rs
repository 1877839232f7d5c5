//! Consistent face orientation.
//!
//! Scans and STL exports often carry patches of faces wound the other way. Vertex normals follow
//! the face winding, so across such a patch the normal turns inside out and the mean curvature
//! changes sign. [`TriMesh::orient_consistently`] repairs the winding before curvature is
//! estimated.

use std::cmp::Ordering;

use rayon::prelude::*;

use super::TriMesh;
use crate::{Result, Vec3};

/// What [`TriMesh::orient_consistently`] did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct OrientationReport {
    /// Connected components (faces joined across manifold edges, i.e. edges with exactly two
    /// faces). Faces with a repeated vertex index belong to none.
    pub components: usize,
    /// Components with no boundary edge (every edge of theirs has exactly two faces).
    pub closed_components: usize,
    /// Faces whose winding was reversed.
    pub faces_flipped: usize,
    /// Components that cannot be oriented consistently (Möbius strip, Klein bottle…), in the
    /// order of their lowest face index. Their faces are returned as they were given.
    pub non_orientable: Vec<NonOrientableComponent>,
}

/// A component that [`TriMesh::orient_consistently`] could not orient: propagating the
/// orientation around it came back to a face with the opposite winding.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NonOrientableComponent {
    /// The lowest face index in the component.
    pub first_face: u32,
    /// Number of faces in the component.
    pub faces: usize,
}

impl TriMesh {
    /// Reorients faces so that every manifold edge is traversed in opposite directions by its
    /// two faces, which is what makes vertex normals (and so the sign of the mean curvature)
    /// agree across a mesh whose patches were wound differently.
    ///
    /// The rules, in order:
    ///
    /// 1. **Propagation.** Faces are grouped into components by a breadth-first search across
    ///    manifold edges: edges with exactly two faces, not counting faces with a repeated vertex
    ///    index. An edge with three or more faces is not crossed (which of them would continue
    ///    the surface is unknowable), and faces with a repeated vertex index have no orientation:
    ///    they are left alone and belong to no component. Each component is seeded at its lowest
    ///    face index, keeping that face's winding, and every face reached gets the winding that
    ///    traverses the shared edge opposite to its neighbour.
    /// 2. **Non-orientable components.** When the search reaches a face from two sides that
    ///    disagree (a Möbius strip, a Klein bottle), no winding of the component is consistent.
    ///    The component is listed in [`OrientationReport::non_orientable`] and its faces are
    ///    returned as they were given, not half-propagated.
    /// 3. **Closed components point outward.** A component without boundary edges (every edge of
    ///    its faces has exactly two faces; an edge with three or more makes it open) encloses a
    ///    volume. Its signed volume, `Σ p0 · (p1 × p2) / 6` over its faces with the positions
    ///    taken relative to the component's vertex centroid, must be positive: when negative,
    ///    every face of the component is reversed. (On a closed surface the sum does not depend
    ///    on the reference point; the centroid keeps the products small, and so the sum
    ///    accurate, far from the origin.) Faces then run counter-clockwise seen from outside,
    ///    which gives outward normals and H > 0 on a sphere. A closed component of zero volume
    ///    (flat) falls back to rule 4.
    /// 4. **Open components keep their majority.** Without an inside there is no outward, so the
    ///    input decides: when more than half of the component's faces would be reversed, the
    ///    whole component is reversed the other way instead; on an exact tie the lowest-index
    ///    face keeps its winding. A patch flipped in an otherwise consistent open surface is
    ///    thus repaired as long as it is the smaller part, and a surface whose faces are all
    ///    reversed is returned as given.
    ///
    /// Time is linear in the number of faces times the vertex valence: the face across edge
    /// `(a, b)` is found by merging the sorted face lists of `a` and `b` (in parallel, one face
    /// at a time, into a table of 12 bytes per face), and the search itself is sequential, so the
    /// result does not depend on the thread count. When no face is reversed, `self` is returned
    /// as it is; otherwise the mesh is rebuilt with [`TriMesh::new`], so its flags and
    /// [`report`](TriMesh::report) describe the new winding.
    ///
    /// Errors: only those of [`TriMesh::new`] on the rebuilt mesh, which the valid input cannot
    /// cause.
    pub fn orient_consistently(self) -> Result<(TriMesh, OrientationReport)> {
        let (reversed, report) = self.plan_orientation();
        if report.faces_flipped == 0 {
            return Ok((self, report));
        }
        let triangles = self
            .triangles
            .iter()
            .zip(&reversed)
            .map(|(t, &r)| if r { [t[0], t[2], t[1]] } else { *t })
            .collect();
        Ok((TriMesh::new(self.positions, triangles)?, report))
    }

    /// Applies rules 1–4 of [`orient_consistently`](TriMesh::orient_consistently): per face,
    /// whether its winding is to be reversed, and the report.
    fn plan_orientation(&self) -> (Vec<bool>, OrientationReport) {
        let faces = self.triangles.len();
        // Per face: None until the search reaches it, then whether it is reversed relative to
        // the input.
        let mut reversed: Vec<Option<bool>> = vec![None; faces];
        // Faces in the order the search visits them; each component is a contiguous run, and
        // the part after `head` is the queue.
        let mut order: Vec<u32> = Vec::with_capacity(faces);
        // The last component whose centroid counted the vertex (so each counts once).
        let mut vertex_seen = vec![u32::MAX; self.positions.len()];
        let mut report = OrientationReport::default();
        let across = self.face_adjacency();
        for seed in 0..faces {
            if reversed[seed].is_some() || has_repeated_index(&self.triangles[seed]) {
                continue;
            }
            let start = order.len();
            reversed[seed] = Some(false);
            order.push(seed as u32);
            let mut closed = true;
            let mut orientable = true;
            let mut head = start;
            while let Some(&f) = order.get(head) {
                head += 1;
                let f = f as usize;
                let f_reversed = reversed[f] == Some(true);
                for edge in across[f] {
                    let Some((g, same_direction)) = edge.get() else {
                        closed = false;
                        continue;
                    };
                    // g must traverse the edge opposite to f: when their input windings run
                    // opposite ways, g is reversed exactly when f is; when they run the same
                    // way, exactly when f is not.
                    let wanted = f_reversed ^ same_direction;
                    match reversed[g] {
                        None => {
                            reversed[g] = Some(wanted);
                            order.push(g as u32);
                        }
                        Some(r) => orientable &= r == wanted,
                    }
                }
            }
            let members = &order[start..];
            report.components += 1;
            report.closed_components += usize::from(closed);
            if !orientable {
                report.non_orientable.push(NonOrientableComponent {
                    first_face: seed as u32,
                    faces: members.len(),
                });
                for &f in members {
                    reversed[f as usize] = Some(false);
                }
                continue;
            }
            let volume_sign = if closed {
                let id = report.components as u32;
                self.signed_volume(members, &reversed, &mut vertex_seen, id)
                    .partial_cmp(&0.0)
            } else {
                None
            };
            let reverse_all = match volume_sign {
                Some(Ordering::Less) => true,
                Some(Ordering::Greater) => false,
                _ => {
                    let would_reverse = members
                        .iter()
                        .filter(|&&f| reversed[f as usize] == Some(true))
                        .count();
                    2 * would_reverse > members.len()
                }
            };
            if reverse_all {
                for &f in members {
                    let r = &mut reversed[f as usize];
                    *r = r.map(|x| !x);
                }
            }
        }
        let reversed: Vec<bool> = reversed.into_iter().map(|r| r == Some(true)).collect();
        report.faces_flipped = reversed.iter().filter(|&&r| r).count();
        (reversed, report)
    }

    /// Per face and edge (corner k to corner k + 1): the face across it, when the edge is
    /// manifold. The merges are independent per face, so they run in parallel; the search only
    /// reads the table.
    fn face_adjacency(&self) -> Vec<[Across; 3]> {
        self.triangles
            .par_iter()
            .enumerate()
            .map(|(f, t)| {
                if has_repeated_index(t) {
                    return [Across::NONE; 3];
                }
                [0, 1, 2].map(|k| {
                    self.across_edge(f, t[k], t[(k + 1) % 3])
                        .map_or(Across::NONE, |(g, same)| Across::new(g, same))
                })
            })
            .collect()
    }

    /// The face across edge `(a, b)` of face `f`, when the edge is manifold (exactly two faces
    /// without a repeated vertex index), and whether its input winding traverses the edge in the
    /// same direction (`a → b`) as `f`'s. The common faces of `a` and `b` are those of the shorter
    /// of their sorted face lists found in the longer by binary search: linear in the shorter
    /// list, so that the edges of a hub vertex (a fan of many faces) do not each walk its whole
    /// list.
    fn across_edge(&self, f: usize, a: u32, b: u32) -> Option<(usize, bool)> {
        let (fa, fb) = (self.faces_of(a as usize), self.faces_of(b as usize));
        let (short, long) = if fa.len() <= fb.len() {
            (fa, fb)
        } else {
            (fb, fa)
        };
        let mut other = None;
        for &g in short {
            let g = g as usize;
            if g != f
                && long.binary_search(&(g as u32)).is_ok()
                && !has_repeated_index(&self.triangles[g])
            {
                if other.is_some() {
                    return None;
                }
                other = Some(g);
            }
        }
        other.map(|g| {
            let t = self.triangles[g];
            (g, (0..3).any(|k| t[k] == a && t[(k + 1) % 3] == b))
        })
    }

    /// Signed volume of a closed component, in units of a power of two of its size (only its sign
    /// is used), with the windings `reversed` gives its faces, relative to the centroid of its
    /// vertices. `vertex_seen` marks the vertices already counted
    /// for component `id`.
    fn signed_volume(
        &self,
        members: &[u32],
        reversed: &[Option<bool>],
        vertex_seen: &mut [u32],
        id: u32,
    ) -> f64 {
        let mut sum = Vec3::zeros();
        let mut count = 0usize;
        for &f in members {
            for &v in &self.triangles[f as usize] {
                let seen = &mut vertex_seen[v as usize];
                if *seen != id {
                    *seen = id;
                    sum += self.positions[v as usize];
                    count += 1;
                }
            }
        }
        let centroid = sum / count as f64;
        // The determinants cube the coordinates: brought near 1 by a power of two, which keeps
        // their signs exactly, they neither overflow (a mesh at 1e155) nor underflow.
        let reach = members
            .iter()
            .flat_map(|&f| self.triangles[f as usize])
            .map(|v| (self.positions[v as usize] - centroid).amax())
            .fold(0.0f64, f64::max);
        let unit = crate::scale::normalising_power_of_two(reach);
        let six_volume: f64 = members
            .iter()
            .map(|&f| {
                let [p0, p1, p2] = self.triangles[f as usize]
                    .map(|v| (self.positions[v as usize] - centroid) * unit);
                let det = p0.dot(&p1.cross(&p2));
                if reversed[f as usize] == Some(true) {
                    -det
                } else {
                    det
                }
            })
            .sum();
        six_volume / 6.0
    }
}

/// The face across one edge of a face and whether its input winding traverses the edge in the
/// same direction, packed into 32 bits (face indices stay below 2³¹ since a mesh has at most
/// `u32::MAX / 3` faces): four bytes per edge instead of eight for the face-adjacency table of a
/// large mesh.
#[derive(Debug, Clone, Copy)]
struct Across(u32);

impl Across {
    const SAME_DIRECTION: u32 = 1 << 31;
    /// No face across: a boundary or non-manifold edge.
    const NONE: Across = Across(u32::MAX);

    fn new(face: usize, same_direction: bool) -> Across {
        Across(
            face as u32
                | if same_direction {
                    Self::SAME_DIRECTION
                } else {
                    0
                },
        )
    }

    fn get(self) -> Option<(usize, bool)> {
        (self.0 != Self::NONE.0).then_some((
            (self.0 & !Self::SAME_DIRECTION) as usize,
            self.0 & Self::SAME_DIRECTION != 0,
        ))
    }
}

/// A face with a repeated vertex index has no orientation.
fn has_repeated_index(t: &[u32; 3]) -> bool {
    t[0] == t[1] || t[1] == t[2] || t[0] == t[2]
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use super::super::tests::tetrahedron;
    use super::*;

    /// Three triangles in a row in the plane z = 0, all counter-clockwise seen from +z.
    fn strip() -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let p = vec![
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(2.0, 0.0, 0.0),
        ];
        let t = vec![[0, 1, 2], [1, 3, 2], [1, 4, 3]];
        (p, t)
    }

    fn reversed(t: [u32; 3]) -> [u32; 3] {
        [t[0], t[2], t[1]]
    }

    #[test]
    fn consistent_mesh_comes_back_as_the_same_mesh() {
        let (p, t) = tetrahedron();
        let mesh = TriMesh::new(p, t).unwrap();
        let triangles = mesh.shared_triangles();
        let (out, report) = mesh.orient_consistently().unwrap();
        assert!(Arc::ptr_eq(&triangles, &out.shared_triangles()));
        assert_eq!(
            report,
            OrientationReport {
                components: 1,
                closed_components: 1,
                ..OrientationReport::default()
            }
        );
    }

    #[test]
    fn flipped_face_of_a_tetrahedron_is_repaired_and_the_report_rebuilt() {
        let (p, t) = tetrahedron();
        for f in 0..4 {
            let mut given = t.clone();
            given[f] = reversed(given[f]);
            let mesh = TriMesh::new(p.clone(), given).unwrap();
            assert_eq!(mesh.report().inconsistent_edges, 3);
            let (out, report) = mesh.orient_consistently().unwrap();
            assert_eq!(out.triangles(), &t[..], "face {f} flipped");
            assert_eq!(report.faces_flipped, 1);
            assert!(out.report().is_closed_manifold());
        }
    }

    #[test]
    fn open_strip_keeps_the_majority_and_a_tie_keeps_the_first_face() {
        let (p, t) = strip();
        let mut given = t.clone();
        given[0] = reversed(given[0]);
        let (out, report) = TriMesh::new(p.clone(), given)
            .unwrap()
            .orient_consistently()
            .unwrap();
        assert_eq!(out.triangles(), &t[..]);
        assert_eq!((report.components, report.closed_components), (1, 0));
        assert_eq!(report.faces_flipped, 1);

        // Two faces disagreeing: face 0 wins.
        let given = vec![t[0], reversed(t[1])];
        let (out, report) = TriMesh::new(p, given)
            .unwrap()
            .orient_consistently()
            .unwrap();
        assert_eq!(out.triangles(), &t[..2]);
        assert_eq!(report.faces_flipped, 1);
    }

    #[test]
    fn face_with_a_repeated_index_is_left_alone_and_not_crossed() {
        let (p, mut t) = strip();
        // Face 0 is degenerate and shares edge (1, 2) with face 1; without it, faces 1 and 2
        // form the component and face 1 (the lowest) keeps its winding.
        t[0] = [2, 1, 1];
        t[2] = reversed(t[2]);
        let (out, report) = TriMesh::new(p, t.clone())
            .unwrap()
            .orient_consistently()
            .unwrap();
        assert_eq!(out.triangles(), &[t[0], t[1], reversed(t[2])]);
        assert_eq!(report.components, 1);
        assert_eq!(report.faces_flipped, 1);
    }

    #[test]
    fn inverted_tetrahedron_far_from_the_origin_turns_outward() {
        let (p, t) = tetrahedron();
        let far: Vec<Vec3> = p
            .iter()
            .map(|q| q * 1e-3 + Vec3::new(1e7, -1e7, 1e7))
            .collect();
        let inverted = t.iter().map(|&f| reversed(f)).collect();
        let (out, report) = TriMesh::new(far, inverted)
            .unwrap()
            .orient_consistently()
            .unwrap();
        assert_eq!(out.triangles(), &t[..]);
        assert_eq!(report.faces_flipped, 4);
    }
}
