//! The local fit of a mesh vertex: the point-cloud jet ([`crate::curvature::point_cloud::jet`])
//! over the vertex's k-ring or over the vertices within a radius reached along edges, in the
//! frame of the vertex's angle-weighted normal.
//!
//! The neighbourhood is collected by breadth-first search over the vertex → face lists, so it
//! follows the surface (two sheets of a thin part never mix) and is one-sided at a boundary,
//! where the fit then gives a real value instead of the operators' boundary rule. Generation
//! stamps per vertex mark the visited ones, so collecting is linear in the neighbourhood and
//! nothing is cleared between vertices.

use rayon::prelude::*;

use super::FitNeighbourhood;
use crate::curvature::point_cloud::jet::{
    FitSettings, JetDiagnostics, Workspace, fit_point, fit_point_selecting_degree,
};
use crate::surface::mesh::{StampSet, TriMesh};
use crate::{Sample, Vec3};

/// Vertices the default neighbourhood grows to, ring by ring: four rings of a regular mesh
/// (1 + 6 + 12 + 18 + 24 = 61). Fewer (three rings, 37) let a marching-cubes mesh's position
/// errors through (max error of H 4% against 1.6% on ViennaLS's sphere, docs/mesh-robustness.md).
pub const DEFAULT_FIT_VERTICES: usize = 60;
/// Rings the default neighbourhood grows to at most, however few vertices they hold.
pub const MAX_FIT_RINGS: usize = 8;
/// Most vertices the default neighbourhood's search collects; a last ring that takes the list
/// beyond twice [`DEFAULT_FIT_VERTICES`] is cut to its nearest vertices. Why: around a vertex of
/// very high valence (a fan, a cone's apex) the next ring is the whole fan, and a fit of a
/// thousand vertices per rim vertex made a 300k-triangle fan take 70 s.
const DEFAULT_SEARCH_VERTICES: usize = 4 * DEFAULT_FIT_VERTICES;
/// Most vertices a fit takes (the nearest rings first): bounds the work and memory of a vertex
/// whatever `--radius` says.
pub const MAX_FIT_VERTICES: usize = 1024;

/// One worker's buffers: the neighbour list, the visited set and the jet workspace.
#[derive(Debug, Default)]
pub(super) struct FitWorkspace {
    list: Vec<u32>,
    /// Distances and vertices of a last ring being cut to its nearest ([`collect`]).
    ranked: Vec<(f64, u32)>,
    visited: StampSet,
    jet: Workspace,
}

/// Every vertex's neighbours (the other vertices of its faces, in the order its faces first list
/// them), as a compressed list: the breadth-first search of a fit then reads about 6 entries per
/// vertex instead of 18 face corners. Built when many vertices are fitted; the search over the
/// faces visits the same vertices in the same order, so both give bitwise the same fit.
#[derive(Debug, Default)]
pub(super) struct VertexLinks {
    offsets: Vec<u32>,
    neighbours: Vec<u32>,
}

impl VertexLinks {
    /// The links of every vertex of `mesh`, in parallel chunks concatenated in order; visit
    /// stamps keep each vertex's list free of repeats in time linear in its valence (a scan of
    /// the list made the hub of a fan quadratic).
    pub(super) fn build(mesh: &TriMesh) -> VertexLinks {
        const CHUNK: usize = 8192;
        let n = mesh.vertex_count();
        let triangles = mesh.triangles();
        let chunks: Vec<(Vec<u32>, Vec<u32>)> = (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map_init(StampSet::default, |seen, c| {
                let mut counts = Vec::with_capacity(CHUNK);
                let mut list = Vec::with_capacity(CHUNK * 7);
                for v in c * CHUNK..((c + 1) * CHUNK).min(n) {
                    let start = list.len();
                    seen.next_generation(n);
                    seen.insert(v as u32);
                    for &f in mesh.faces_of(v) {
                        for &w in &triangles[f as usize] {
                            if seen.insert(w) {
                                list.push(w);
                            }
                        }
                    }
                    counts.push((list.len() - start) as u32);
                }
                (counts, list)
            })
            .collect();
        let mut offsets = Vec::with_capacity(n + 1);
        offsets.push(0u32);
        let mut neighbours = Vec::with_capacity(chunks.iter().map(|c| c.1.len()).sum());
        for (counts, list) in chunks {
            for count in counts {
                let last = offsets[offsets.len() - 1];
                offsets.push(last + count);
            }
            neighbours.extend_from_slice(&list);
        }
        VertexLinks {
            offsets,
            neighbours,
        }
    }

    #[inline]
    fn of(&self, v: usize) -> &[u32] {
        &self.neighbours[self.offsets[v] as usize..self.offsets[v + 1] as usize]
    }
}

/// How a vertex is fitted: the neighbourhood and the jet's degree (`None`: 2 or 4 by residual).
#[derive(Debug, Clone, Copy)]
pub(super) struct VertexFit {
    pub(super) neighbourhood: FitNeighbourhood,
    pub(super) degree: Option<usize>,
    pub(super) max_condition: f64,
}

impl VertexFit {
    /// The jet of vertex `v` in the frame of unit normal `normal` (non-zero), with its
    /// diagnostics. The sample's normal is the jet's, on the side of `normal`.
    pub(super) fn fit(
        &self,
        mesh: &TriMesh,
        links: Option<&VertexLinks>,
        v: usize,
        normal: Vec3,
        ws: &mut FitWorkspace,
    ) -> (Sample, JetDiagnostics) {
        collect(mesh, links, v, self.neighbourhood, ws);
        let settings = FitSettings {
            degree: self.degree.unwrap_or(2),
            dimension: 3,
            max_condition: self.max_condition,
        };
        let positions = mesh.positions();
        match self.degree {
            Some(_) => fit_point(positions, &ws.list, normal, &settings, &mut ws.jet),
            None => {
                let (sample, diagnostics, _) =
                    fit_point_selecting_degree(positions, &ws.list, normal, &settings, &mut ws.jet);
                (sample, diagnostics)
            }
        }
    }
}

/// Fills `ws.list` with `v` first, then its neighbourhood ring by ring (each ring in the order
/// the faces list it), at most [`MAX_FIT_VERTICES`]; through `links` when given, through the
/// faces otherwise (the same list).
fn collect(
    mesh: &TriMesh,
    links: Option<&VertexLinks>,
    v: usize,
    neighbourhood: FitNeighbourhood,
    ws: &mut FitWorkspace,
) {
    let list = &mut ws.list;
    let visited = &mut ws.visited;
    visited.next_generation(mesh.vertex_count());
    list.clear();
    list.push(v as u32);
    visited.insert(v as u32);
    let positions = mesh.positions();
    let triangles = mesh.triangles();
    let centre = positions[v];
    let (rings, min_vertices, radius2, cap) = match neighbourhood {
        FitNeighbourhood::Default => (
            MAX_FIT_RINGS,
            DEFAULT_FIT_VERTICES,
            f64::INFINITY,
            DEFAULT_SEARCH_VERTICES,
        ),
        FitNeighbourhood::Rings(r) => (r, usize::MAX, f64::INFINITY, MAX_FIT_VERTICES),
        FitNeighbourhood::Radius(r) => (usize::MAX, usize::MAX, r * r, MAX_FIT_VERTICES),
    };
    let mut frontier = 0..1;
    let mut ring = 0;
    while ring < rings && list.len() < min_vertices && !frontier.is_empty() {
        let end = list.len();
        // The visited test first: most candidates were seen before, and their positions (a
        // random memory access each) are only read for a radius, once per vertex. A vertex
        // outside the radius stays visited and out of the list.
        let mut add = |w: u32, list: &mut Vec<u32>| {
            if visited.insert(w)
                && (radius2 == f64::INFINITY
                    || (positions[w as usize] - centre).norm_squared() <= radius2)
            {
                list.push(w);
            }
            list.len() == cap
        };
        'ring: for i in frontier {
            let u = list[i] as usize;
            match links {
                Some(links) => {
                    for &w in links.of(u) {
                        if add(w, list) {
                            break 'ring;
                        }
                    }
                }
                None => {
                    for &f in mesh.faces_of(u) {
                        for &w in &triangles[f as usize] {
                            if add(w, list) {
                                break 'ring;
                            }
                        }
                    }
                }
            }
        }
        frontier = end..list.len();
        ring += 1;
        if list.len() == cap {
            break;
        }
    }
    if min_vertices != usize::MAX && list.len() > 2 * min_vertices {
        let ranked = &mut ws.ranked;
        keep_nearest_of_last_ring(
            list,
            ranked,
            frontier.start,
            min_vertices,
            positions,
            centre,
        );
    }
}

/// Cuts `list[start..]` (the last ring) to the vertices nearest `centre` (ties by index, kept
/// in that order) so that `list` holds `target` vertices; the earlier rings stay whole. The
/// distances are computed once into `ranked` (one position read per vertex, not per comparison).
fn keep_nearest_of_last_ring(
    list: &mut Vec<u32>,
    ranked: &mut Vec<(f64, u32)>,
    start: usize,
    target: usize,
    positions: &[Vec3],
    centre: Vec3,
) {
    let keep = target.saturating_sub(start).max(1);
    ranked.clear();
    ranked.extend(
        list[start..]
            .iter()
            .map(|&w| ((positions[w as usize] - centre).norm_squared(), w)),
    );
    let order = |a: &(f64, u32), b: &(f64, u32)| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1));
    if keep < ranked.len() {
        ranked.select_nth_unstable_by(keep - 1, order);
        ranked.truncate(keep);
    }
    ranked.sort_unstable_by(order);
    list.truncate(start);
    list.extend(ranked.iter().map(|&(_, w)| w));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes::mesh::icosphere;

    #[test]
    fn rings_of_a_regular_mesh_have_the_hexagonal_counts() {
        let mesh = icosphere(Vec3::zeros(), 1.0, 32).unwrap();
        // The vertex farthest from the twelve of valence 5.
        let fives: Vec<Vec3> = (0..mesh.vertex_count())
            .filter(|&w| mesh.faces_of(w).len() == 5)
            .map(|w| mesh.positions()[w])
            .collect();
        let clearance = |p: &Vec3| {
            fives
                .iter()
                .map(|q| (p - q).norm())
                .fold(f64::INFINITY, f64::min)
        };
        let v = (0..mesh.vertex_count())
            .max_by(|&a, &b| {
                clearance(&mesh.positions()[a]).total_cmp(&clearance(&mesh.positions()[b]))
            })
            .unwrap();
        let mut ws = FitWorkspace::default();
        for (rings, count) in [(1, 7), (2, 19), (3, 37), (4, 61)] {
            collect(&mesh, None, v, FitNeighbourhood::Rings(rings), &mut ws);
            assert_eq!(ws.list.len(), count, "{rings} rings");
            assert_eq!(ws.list[0] as usize, v);
            let mut sorted = ws.list.clone();
            sorted.sort_unstable();
            sorted.dedup();
            assert_eq!(sorted.len(), count, "no vertex twice");
        }
        collect(&mesh, None, v, FitNeighbourhood::Default, &mut ws);
        assert_eq!(ws.list.len(), 61);
        // The links give the same list as the faces.
        let links = VertexLinks::build(&mesh);
        let by_faces = ws.list.clone();
        collect(&mesh, Some(&links), v, FitNeighbourhood::Default, &mut ws);
        assert_eq!(ws.list, by_faces);
    }

    #[test]
    fn a_high_valence_ring_is_cut_to_its_nearest_vertices() {
        // A flat fan of 2,000 triangles: ring 2 of a rim vertex is the whole rim.
        let n = 2000u32;
        let mut positions = vec![Vec3::zeros()];
        positions.extend((0..n).map(|i| {
            let a = std::f64::consts::TAU * f64::from(i) / f64::from(n);
            Vec3::new(a.cos(), a.sin(), 0.0)
        }));
        let triangles = (0..n).map(|i| [0, 1 + i, 1 + (i + 1) % n]).collect();
        let mesh = TriMesh::new(positions, triangles).unwrap();
        let mut ws = FitWorkspace::default();
        collect(&mesh, None, 1, FitNeighbourhood::Default, &mut ws);
        assert_eq!(ws.list.len(), DEFAULT_FIT_VERTICES);
        assert_eq!(
            &ws.list[..3],
            &[1, 0, 2],
            "ring 1 (centre and its rim neighbours) kept"
        );
        // The rest are the nearest rim vertices among those searched, nearest first.
        let distance = |w: u32| (mesh.positions()[w as usize] - mesh.positions()[1]).norm();
        assert!(
            ws.list[3..]
                .windows(2)
                .all(|p| distance(p[0]) <= distance(p[1]))
        );
        // Rings and radii are taken whole, as asked.
        collect(&mesh, None, 1, FitNeighbourhood::Rings(2), &mut ws);
        assert_eq!(ws.list.len(), MAX_FIT_VERTICES);
    }

    #[test]
    fn radius_keeps_the_vertices_within_it_and_the_cap_holds() {
        let mesh = icosphere(Vec3::zeros(), 1.0, 32).unwrap();
        let v = mesh.vertex_count() - 1;
        let centre = mesh.positions()[v];
        let mut ws = FitWorkspace::default();
        collect(&mesh, None, v, FitNeighbourhood::Radius(0.2), &mut ws);
        let inside = mesh
            .positions()
            .iter()
            .filter(|p| (*p - centre).norm() <= 0.2)
            .count();
        assert_eq!(ws.list.len(), inside);
        collect(&mesh, None, v, FitNeighbourhood::Radius(10.0), &mut ws);
        assert_eq!(ws.list.len(), MAX_FIT_VERTICES);
    }
}
