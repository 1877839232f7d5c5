//! Consistent face orientation.
//!
//! Scans and STL exports often carry patches of faces wound the other way. Vertex normals follow
//! the face winding, so across such a patch the normal turns inside out and the mean curvature
//! changes sign. [`TriMesh::orient_consistently`] repairs the winding before curvature is
//! estimated.

use std::cmp::Ordering;
use std::sync::atomic::{AtomicU32, Ordering as AtomicOrdering};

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
    ///    taken relative to a vertex of the component, must be positive: when negative, every
    ///    face of the component is reversed. (On a closed surface the sum does not depend on the
    ///    reference point; one on the component keeps the products small, and so the sum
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
    /// at a time, into a table of 4 bytes per face edge), and the search itself is sequential, so
    /// the result does not depend on the thread count. A mesh that [`report`](TriMesh::report)
    /// already shows closed, manifold and consistently wound skips the search: its components
    /// come from a union–find over the faces' vertices, a few times faster on large meshes, and
    /// only their volumes are checked. When no face is reversed, `self` is returned as it is;
    /// otherwise the mesh is rebuilt with [`TriMesh::new`], so its flags and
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
        let mut parts = if self.is_consistent_closed_manifold() {
            self.vertex_components()
        } else {
            self.search_components()
        };
        let volumes = self.signed_volumes(&parts);
        let mut report = OrientationReport {
            components: parts.closed.len(),
            closed_components: parts.closed.iter().filter(|&&c| c).count(),
            ..OrientationReport::default()
        };
        let sizes = self.component_sizes(&parts);
        let reverse_all: Vec<bool> = (0..parts.closed.len())
            .map(|c| {
                if !parts.orientable[c] {
                    report.non_orientable.push(NonOrientableComponent {
                        first_face: parts.seeds[c],
                        faces: sizes[c].0,
                    });
                    return false;
                }
                let volume_sign = if parts.closed[c] {
                    volumes[c].partial_cmp(&0.0)
                } else {
                    None
                };
                match volume_sign {
                    Some(Ordering::Less) => true,
                    Some(Ordering::Greater) => false,
                    _ => 2 * sizes[c].1 > sizes[c].0,
                }
            })
            .collect();
        parts
            .reversed
            .par_iter_mut()
            .zip(&parts.of_face)
            .for_each(|(r, &c)| {
                if c != NO_COMPONENT {
                    let c = c as usize;
                    // A non-orientable component is returned as given, not half-propagated.
                    *r = parts.orientable[c] && (*r ^ reverse_all[c]);
                }
            });
        report.faces_flipped = parts.reversed.par_iter().filter(|&&r| r).count();
        (parts.reversed, report)
    }

    /// Per component: its number of faces, and how many of them the propagation reversed.
    fn component_sizes(&self, parts: &Components) -> Vec<(usize, usize)> {
        let mut sizes = vec![(0, 0); parts.seeds.len()];
        for (&c, &r) in parts.of_face.iter().zip(&parts.reversed) {
            if c != NO_COMPONENT {
                let size = &mut sizes[c as usize];
                size.0 += 1;
                size.1 += usize::from(r);
            }
        }
        sizes
    }

    /// Whether rule 1's search can be skipped: every edge has exactly two faces traversing it in
    /// opposite directions, every vertex link is one cycle, and no face repeats a vertex. Then no
    /// face is reversed relative to its neighbours, every component is closed and orientable, and
    /// the components across edges are those across vertices (no bow tie joins two of them).
    fn is_consistent_closed_manifold(&self) -> bool {
        let r = &self.report;
        r.boundary_edges == 0
            && r.non_manifold_edges == 0
            && r.inconsistent_edges == 0
            && r.non_manifold_vertices == 0
            && !self.triangles.par_iter().any(has_repeated_index)
    }

    /// Rule 1 on a consistent closed manifold ([`is_consistent_closed_manifold`]): the
    /// components by a parallel union–find over the faces' vertices, numbered in the order of
    /// their lowest face as the search numbers them; no face reversed.
    ///
    /// [`is_consistent_closed_manifold`]: TriMesh::is_consistent_closed_manifold
    fn vertex_components(&self) -> Components {
        let parent: Vec<AtomicU32> = (0..self.positions.len() as u32)
            .into_par_iter()
            .map(AtomicU32::new)
            .collect();
        self.triangles.par_iter().for_each(|t| {
            unite(&parent, t[0], t[1]);
            unite(&parent, t[0], t[2]);
        });
        let roots: Vec<u32> = self
            .triangles
            .par_iter()
            .map(|t| find(&parent, t[0]))
            .collect();
        let mut number_of_root = vec![NO_COMPONENT; self.positions.len()];
        let mut parts = Components::with_faces(self.triangles.len());
        for (f, &root) in roots.iter().enumerate() {
            let number = &mut number_of_root[root as usize];
            if *number == NO_COMPONENT {
                *number = parts.add(f as u32);
            }
            parts.of_face[f] = *number;
        }
        parts.closed.fill(true);
        parts
    }

    /// Rule 1 and the detection of rule 2 in general: a breadth-first search across manifold
    /// edges from each component's lowest face, which finds the components, whether each is
    /// closed and orientable, and the winding every face needs relative to its seed.
    fn search_components(&self) -> Components {
        let faces = self.triangles.len();
        let mut parts = Components::with_faces(faces);
        // Faces in the order the search visits them; the part after `head` is the queue.
        let mut order: Vec<u32> = Vec::with_capacity(faces);
        let across = self.face_adjacency();
        for seed in 0..faces {
            if parts.of_face[seed] != NO_COMPONENT || has_repeated_index(&self.triangles[seed]) {
                continue;
            }
            let c = parts.add(seed as u32);
            let (mut closed, mut orientable) = (true, true);
            parts.of_face[seed] = c;
            order.clear();
            order.push(seed as u32);
            let mut head = 0;
            while let Some(&f) = order.get(head) {
                head += 1;
                let f = f as usize;
                let f_reversed = parts.reversed[f];
                for edge in across[f] {
                    let Some((g, same_direction)) = edge.get() else {
                        closed = false;
                        continue;
                    };
                    // g must traverse the edge opposite to f: when their input windings run
                    // opposite ways, g is reversed exactly when f is; when they run the same
                    // way, exactly when f is not.
                    let wanted = f_reversed ^ same_direction;
                    if parts.of_face[g] == NO_COMPONENT {
                        parts.of_face[g] = c;
                        parts.reversed[g] = wanted;
                        order.push(g as u32);
                    } else {
                        orientable &= parts.reversed[g] == wanted;
                    }
                }
            }
            parts.closed[c as usize] = closed;
            parts.orientable[c as usize] = orientable;
        }
        parts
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

    /// Rule 3's signed volume of every component, `Σ p0 · (p1 × p2)` over its faces with the
    /// windings `parts` gives them (six times the volume; only the sign is used). Positions are
    /// taken relative to the first vertex of the component's lowest face and scaled by a power
    /// of two that brings the component's reach near 1: the determinants cube the coordinates,
    /// and so neither overflow (a mesh at 1e155) nor underflow, and their signs stay exact; far
    /// from the origin the products stay small, and so the sum accurate. A single component (the
    /// usual case) is summed in parallel over fixed chunks of faces, several components in face
    /// order; either way the sum does not depend on the thread count.
    fn signed_volumes(&self, parts: &Components) -> Vec<f64> {
        const CHUNK: usize = 1 << 14;
        let reference: Vec<Vec3> = parts
            .seeds
            .iter()
            .map(|&f| self.positions[self.triangles[f as usize][0] as usize])
            .collect();
        let reach_of = |t: &[u32; 3], c: usize| {
            t.iter()
                .map(|&v| (self.positions[v as usize] - reference[c]).amax())
                .fold(0.0f64, f64::max)
        };
        let six_volume_of = |t: &[u32; 3], c: usize, unit: f64, reversed: bool| {
            let [p0, p1, p2] = t.map(|v| (self.positions[v as usize] - reference[c]) * unit);
            let det = p0.dot(&p1.cross(&p2));
            if reversed { -det } else { det }
        };
        if reference.len() == 1 {
            // faces of no component (a repeated index) count neither here nor in the sum
            let reach = self
                .triangles
                .par_iter()
                .zip(&parts.of_face)
                .filter(|(_, c)| **c != NO_COMPONENT)
                .map(|(t, _)| reach_of(t, 0))
                .reduce(|| 0.0, f64::max);
            let unit = crate::scale::normalising_power_of_two(reach);
            let chunk_sums: Vec<f64> = self
                .triangles
                .par_chunks(CHUNK)
                .zip(parts.reversed.par_chunks(CHUNK))
                .zip(parts.of_face.par_chunks(CHUNK))
                .map(|((triangles, reversed), of_face)| {
                    triangles
                        .iter()
                        .zip(reversed)
                        .zip(of_face)
                        .filter(|(_, c)| **c != NO_COMPONENT)
                        .map(|((t, &r), _)| six_volume_of(t, 0, unit, r))
                        .sum()
                })
                .collect();
            return vec![chunk_sums.iter().sum()];
        }
        let owned = || {
            self.triangles
                .iter()
                .zip(&parts.of_face)
                .zip(&parts.reversed)
                .filter(|((_, c), _)| **c != NO_COMPONENT)
                .map(|((t, &c), &r)| (t, c as usize, r))
        };
        let mut reach = vec![0.0f64; reference.len()];
        for (t, c, _) in owned() {
            reach[c] = reach[c].max(reach_of(t, c));
        }
        let unit: Vec<f64> = reach
            .iter()
            .map(|&r| crate::scale::normalising_power_of_two(r))
            .collect();
        let mut six_volume = vec![0.0f64; reference.len()];
        for (t, c, reversed) in owned() {
            six_volume[c] += six_volume_of(t, c, unit[c], reversed);
        }
        six_volume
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

/// Marks a face that belongs to no component (it repeats a vertex index).
const NO_COMPONENT: u32 = u32::MAX;

/// Rule 1's result: the components of the faces and the winding each face needs relative to its
/// component's seed.
struct Components {
    /// Per face: its component, or [`NO_COMPONENT`].
    of_face: Vec<u32>,
    /// Per face: whether its winding is reversed relative to the input to agree with its seed.
    reversed: Vec<bool>,
    /// Per component: its lowest face, which keeps its winding.
    seeds: Vec<u32>,
    /// Per component: no edge of it is a boundary or non-manifold edge.
    closed: Vec<bool>,
    /// Per component: the propagation never met a face from two disagreeing sides.
    orientable: Vec<bool>,
}

impl Components {
    fn with_faces(faces: usize) -> Components {
        Components {
            of_face: vec![NO_COMPONENT; faces],
            reversed: vec![false; faces],
            seeds: Vec::new(),
            closed: Vec::new(),
            orientable: Vec::new(),
        }
    }

    /// A new component seeded at face `seed`; returns its number.
    fn add(&mut self, seed: u32) -> u32 {
        self.seeds.push(seed);
        self.closed.push(false);
        self.orientable.push(true);
        (self.seeds.len() - 1) as u32
    }
}

/// The root of `v`'s set in a union–find forest shared between threads, halving the path on
/// the way. Every parent has a lower index than its child (see [`unite`]), and a parent is only
/// ever replaced by one of its ancestors, so a stale read still leads to the root: relaxed
/// ordering suffices, and the joins of the parallel loop publish the final forest.
fn find(parent: &[AtomicU32], mut v: u32) -> u32 {
    loop {
        let p = parent[v as usize].load(AtomicOrdering::Relaxed);
        if p == v {
            return v;
        }
        let grandparent = parent[p as usize].load(AtomicOrdering::Relaxed);
        if grandparent != p {
            // A lost race only means the halving is left to a later find.
            let _ = parent[v as usize].compare_exchange(
                p,
                grandparent,
                AtomicOrdering::Relaxed,
                AtomicOrdering::Relaxed,
            );
        }
        v = grandparent;
    }
}

/// Joins the sets of `a` and `b`: the higher root is linked below the lower one, by a
/// compare-and-swap that fails (and is retried from the new roots) when another thread linked
/// it first. A set's root is thus its lowest vertex, whatever the threads' interleaving.
fn unite(parent: &[AtomicU32], a: u32, b: u32) {
    loop {
        let (ra, rb) = (find(parent, a), find(parent, b));
        if ra == rb {
            return;
        }
        let (low, high) = (ra.min(rb), ra.max(rb));
        if parent[high as usize]
            .compare_exchange(high, low, AtomicOrdering::Relaxed, AtomicOrdering::Relaxed)
            .is_ok()
        {
            return;
        }
    }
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

    #[test]
    fn consistent_closed_manifold_skips_the_search_with_the_same_components() {
        // Three tetrahedra: the second inside out, the third shifted and listed between them, so
        // the components' numbering follows their lowest faces, not their vertices.
        let (p, t) = tetrahedron();
        let mut positions = Vec::new();
        let mut faces = Vec::new();
        for (k, shift) in [0.0, 3.0, 6.0].into_iter().enumerate() {
            let base = positions.len() as u32;
            positions.extend(p.iter().map(|q| q + Vec3::new(shift, 0.0, 0.0)));
            faces.extend(t.iter().map(|f| {
                let f = f.map(|v| v + base);
                if k == 1 { reversed(f) } else { f }
            }));
        }
        faces.swap(4, 8);
        let mesh = TriMesh::new(positions, faces.clone()).unwrap();
        assert!(mesh.is_consistent_closed_manifold());
        let (fast, searched) = (mesh.vertex_components(), mesh.search_components());
        assert_eq!(fast.of_face, searched.of_face);
        assert_eq!(fast.reversed, searched.reversed);
        assert_eq!(fast.seeds, searched.seeds);
        assert_eq!(fast.closed, searched.closed);
        assert_eq!(fast.orientable, searched.orientable);
        assert_eq!(fast.seeds, [0, 4, 5]);
        let (out, report) = mesh.orient_consistently().unwrap();
        assert_eq!((report.components, report.closed_components), (3, 3));
        assert_eq!(report.faces_flipped, 4);
        for (f, (given, oriented)) in faces.iter().zip(out.triangles()).enumerate() {
            let inverted = given.iter().all(|&v| (4..8).contains(&v));
            let expected = if inverted { reversed(*given) } else { *given };
            assert_eq!(*oriented, expected, "face {f}");
        }
    }
}
