//! Triangle meshes with the connectivity the discrete operators need.
//!
//! A [`TriMesh`] holds flat vertex positions and triangle indices, plus connectivity built once in
//! linear time:
//!
//! - **vertex → incident faces** as a compressed (CSR) list, faces in ascending order, so every
//!   per-vertex gather visits faces in the same order regardless of thread count;
//! - **edges and their opposite angles** implicitly: an edge `(i, j)` is shared by at most two
//!   faces of the vertex fan of `i`, and its two opposite angles are the corners of those faces
//!   that are neither `i` nor `j`. The estimators evaluate each vertex's corners (cotangents,
//!   angles) through the vertex → face list, which is what Meyer et al. (2003) need and avoids an
//!   explicit edge table;
//! - per-vertex topology flags ([`Quality::BOUNDARY`], [`Quality::NON_MANIFOLD`],
//!   [`Quality::DEGENERATE`], [`Quality::TOO_FEW_NEIGHBOURS`]) and a [`MeshReport`] counting
//!   boundary edges, non-manifold edges and vertices, inconsistently oriented edges, isolated
//!   vertices, duplicate and degenerate faces.
//!
//! The per-vertex analysis walks each vertex's link (the ring of opposite edges of its incident
//! faces): a manifold vertex has a link that is one path (boundary vertex) or one cycle (interior
//! vertex). Anything else — an edge used by three faces, two fans touching at a vertex ("bow
//! tie"), two faces that disagree on orientation — marks the vertex non-manifold, and the
//! estimators report it invalid rather than computing a value that means nothing.
//!
//! [`TriMesh::orient_consistently`] repairs meshes whose faces are not consistently wound (the
//! flipped patches of scans and STL exports), reporting what it did in an
//! [`OrientationReport`].

mod orientation;
mod stamps;

pub use orientation::{NonOrientableComponent, OrientationReport};
pub(crate) use stamps::StampSet;

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};
use std::sync::Arc;

use rayon::prelude::*;

use crate::parts::split_by;
use crate::{Error, Quality, Result, Vec3};

/// Relative area below which a face counts as degenerate (zero area): `2·area ≤ DEGENERATE_RATIO
/// · (longest edge)²`, i.e. the triangle's smallest angle is below about 1e-12 rad. Such faces
/// have no well-defined normal or cotangents; their vertices are flagged
/// [`Quality::DEGENERATE`].
pub const DEGENERATE_RATIO: f64 = 1e-12;

/// What the connectivity build found. Counts, not errors: a mesh with boundary or non-manifold
/// parts is still usable, the affected vertices are flagged.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct MeshReport {
    /// Number of vertices.
    pub vertices: usize,
    /// Number of triangles.
    pub faces: usize,
    /// Number of distinct (undirected) edges.
    pub edges: usize,
    /// Edges used by exactly one face.
    pub boundary_edges: usize,
    /// Edges used by three or more faces.
    pub non_manifold_edges: usize,
    /// Edges used by two faces that traverse it in the same direction (inconsistent orientation).
    pub inconsistent_edges: usize,
    /// Vertices whose link is not a single path or cycle (includes the ends of non-manifold and
    /// inconsistent edges, and bow-tie vertices).
    pub non_manifold_vertices: usize,
    /// Vertices used by no face.
    pub isolated_vertices: usize,
    /// Faces with the same three vertices as an earlier face (either orientation).
    pub duplicate_faces: usize,
    /// Faces with a repeated vertex index or (near) zero area.
    pub degenerate_faces: usize,
    /// Vertices on a boundary edge.
    pub boundary_vertices: usize,
}

impl MeshReport {
    /// True when the mesh is a closed, consistently oriented 2-manifold without defects.
    pub fn is_closed_manifold(&self) -> bool {
        self.boundary_edges == 0 && self.is_clean()
    }

    /// True when no defect was found (boundaries allowed).
    pub fn is_clean(&self) -> bool {
        self.non_manifold_edges == 0
            && self.inconsistent_edges == 0
            && self.non_manifold_vertices == 0
            && self.isolated_vertices == 0
            && self.duplicate_faces == 0
            && self.degenerate_faces == 0
    }
}

/// A triangle mesh with vertex → face connectivity and per-vertex topology flags.
#[derive(Debug, Clone)]
pub struct TriMesh {
    positions: Vec<Vec3>,
    /// Shared with the curvature fields of the mesh (their adjacency).
    triangles: Arc<Vec<[u32; 3]>>,
    face_offsets: Vec<u32>,
    vertex_faces: Vec<u32>,
    vertex_flags: Vec<Quality>,
    face_degenerate: Vec<bool>,
    report: MeshReport,
}

impl TriMesh {
    /// Builds a mesh and its connectivity in time linear in the mesh size (plus the squared
    /// vertex valence, which is bounded for real meshes).
    ///
    /// Errors: no vertices or no faces ([`Error::Empty`]), more than `u32::MAX` vertices, a face
    /// index out of range, or a non-finite coordinate ([`Error::InvalidInput`], naming the face or
    /// vertex). Repeated indices within a face are not an error: the face counts as degenerate.
    pub fn new(positions: Vec<Vec3>, triangles: Vec<[u32; 3]>) -> Result<TriMesh> {
        if positions.is_empty() {
            return Err(Error::Empty("mesh has no vertices".into()));
        }
        if triangles.is_empty() {
            return Err(Error::Empty("mesh has no faces".into()));
        }
        let n = positions.len();
        // Indices are u32, and the vertex → face list holds three entries per face.
        if n > u32::MAX as usize || triangles.len() > (u32::MAX / 3) as usize {
            return Err(Error::InvalidInput(format!(
                "mesh has {n} vertices and {} faces; at most {} vertices and {} faces are \
                 supported",
                triangles.len(),
                u32::MAX,
                u32::MAX / 3
            )));
        }
        // The checks run in parallel over chunks (a plain loop per chunk, which vectorises; an
        // item-wise parallel search was an eighth of the build); only when one fails is the
        // first offender searched for, in input order.
        const CHUNK: usize = 1 << 14;
        let finite = |p: &Vec3| p.x.is_finite() && p.y.is_finite() && p.z.is_finite();
        if !positions
            .par_chunks(CHUNK)
            .all(|c| c.iter().fold(true, |ok, p| ok & finite(p)))
        {
            let i = positions.iter().position(|p| !finite(p)).unwrap_or(0);
            let p = positions[i];
            return Err(Error::InvalidInput(format!(
                "vertex {i} has a non-finite coordinate ({}, {}, {})",
                p.x, p.y, p.z
            )));
        }
        let largest = triangles
            .par_chunks(CHUNK)
            .map(|c| c.iter().fold(0, |m, t| m.max(t[0]).max(t[1]).max(t[2])))
            .max()
            .unwrap_or(0);
        if largest as usize >= n {
            let f = triangles
                .iter()
                .position(|t| t.iter().any(|&v| v as usize >= n))
                .unwrap_or(0);
            return Err(Error::InvalidInput(format!(
                "face {f} refers to vertex {} but the mesh has {n} vertices (indices 0..{})",
                triangles[f].iter().copied().max().unwrap_or(0),
                n - 1
            )));
        }

        let (face_offsets, vertex_faces) = vertex_face_lists(n, &triangles);

        let face_degenerate: Vec<bool> = triangles
            .par_iter()
            .map(|t| face_is_degenerate(&positions, t))
            .collect();

        let mut mesh = TriMesh {
            positions,
            triangles: Arc::new(triangles),
            face_offsets,
            vertex_faces,
            vertex_flags: Vec::new(),
            face_degenerate,
            report: MeshReport::default(),
        };
        mesh.analyse();
        Ok(mesh)
    }

    /// Per-vertex link analysis and the report, in parallel chunks that write the flags and
    /// return their counts (integer sums, so deterministic regardless of thread count).
    fn analyse(&mut self) {
        const CHUNK: usize = 8192;
        let mut flags = vec![Quality::GOOD; self.positions.len()];
        let counts = flags
            .par_chunks_mut(CHUNK)
            .enumerate()
            .map_init(
                || (Vec::new(), NeighbourTable::default()),
                |(link, neighbours), (chunk, flags)| {
                    let mut counts = VertexStats::default();
                    let mut vertices = [0usize; 3];
                    for (k, q) in flags.iter_mut().enumerate() {
                        let v = (chunk * CHUNK + k) as u32;
                        let s = self.vertex_stats(v, link, neighbours);
                        counts.add_counts(&s);
                        for (count, flag) in vertices.iter_mut().zip([
                            Quality::NON_MANIFOLD,
                            Quality::TOO_FEW_NEIGHBOURS,
                            Quality::BOUNDARY,
                        ]) {
                            *count += usize::from(s.flags.contains(flag));
                        }
                        *q = s.flags;
                    }
                    (counts, vertices)
                },
            )
            .reduce(
                || (VertexStats::default(), [0usize; 3]),
                |(mut a, va), (b, vb)| {
                    a.add_counts(&b);
                    (a, [va[0] + vb[0], va[1] + vb[1], va[2] + vb[2]])
                },
            );
        let (s, [non_manifold, isolated, boundary]) = counts;
        self.report = MeshReport {
            vertices: self.positions.len(),
            faces: self.triangles.len(),
            edges: s.edges,
            boundary_edges: s.boundary_edges,
            non_manifold_edges: s.non_manifold_edges,
            inconsistent_edges: s.inconsistent_edges,
            non_manifold_vertices: non_manifold,
            isolated_vertices: isolated,
            duplicate_faces: s.duplicate_faces,
            degenerate_faces: self.face_degenerate.par_iter().filter(|&&d| d).count(),
            boundary_vertices: boundary,
        };
        self.vertex_flags = flags;
    }

    /// Walks the link of vertex `v`. Edge counts are attributed to the lower-index endpoint so
    /// that summing over vertices counts every edge once.
    ///
    /// The link's vertices (the neighbours of `v`) go into a small table with their half-edge
    /// counts, so that every count and every step of the walk is one table entry instead of a
    /// scan of the link (the scans made this quadratic in the valence and were the largest part
    /// of the connectivity build).
    fn vertex_stats(
        &self,
        v: u32,
        link: &mut Vec<LinkEdge>,
        neighbours: &mut NeighbourTable,
    ) -> VertexStats {
        let mut s = VertexStats::default();
        let faces = self.faces_of(v as usize);
        if faces.is_empty() {
            s.flags.insert(Quality::TOO_FEW_NEIGHBOURS);
            return s;
        }
        link.clear();
        neighbours.clear();
        for &f in faces {
            let t = self.triangles[f as usize];
            if self.face_degenerate[f as usize] {
                s.flags.insert(Quality::DEGENERATE);
            }
            if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
                continue;
            }
            // Rotate so that v comes first: the face (v, a, b) has half-edges v→a, a→b, b→v.
            let (a, b) = if t[0] == v {
                (t[1], t[2])
            } else if t[1] == v {
                (t[2], t[0])
            } else {
                (t[0], t[1])
            };
            // Duplicate faces: the same vertex set as an earlier face in this fan, counted at
            // the face's lowest vertex.
            if v < a && v < b && !neighbours.first_face_on((a.min(b), a.max(b))) {
                s.duplicate_faces += 1;
            }
            let edge = link.len() as u32;
            let ia = neighbours.find_or_insert(a);
            let na = &mut neighbours.entries[ia as usize];
            na.outgoing += 1;
            if na.outgoing == 1 {
                na.first_out = edge;
            }
            let ib = neighbours.find_or_insert(b);
            neighbours.entries[ib as usize].incoming += 1;
            link.push(LinkEdge { ia, ib });
        }
        if link.is_empty() {
            return s;
        }

        // Edge (v, w): `outgoing` counts half-edges v→w (w as `a`), `incoming` w→v (w as `b`).
        let mut manifold_edges = true;
        let mut boundary_here = false;
        for x in &neighbours.entries {
            let total = x.outgoing + x.incoming;
            let counted_here = v < x.w;
            if total == 1 {
                boundary_here = true;
                if counted_here {
                    s.boundary_edges += 1;
                }
            } else if total > 2 {
                manifold_edges = false;
                if counted_here {
                    s.non_manifold_edges += 1;
                }
            } else if x.outgoing != 1 {
                manifold_edges = false;
                if counted_here {
                    s.inconsistent_edges += 1;
                }
            }
            if counted_here {
                s.edges += 1;
            }
        }
        if boundary_here {
            s.flags.insert(Quality::BOUNDARY);
        }
        if !manifold_edges {
            s.flags.insert(Quality::NON_MANIFOLD);
            return s;
        }
        // All edges manifold and consistent: the link is a disjoint union of paths and cycles.
        // Walk one component from a path end (a link edge whose `a` is no other edge's `b`) or
        // from any edge; the vertex is manifold when the walk covers the whole link.
        let start = link
            .iter()
            .position(|e| neighbours.entries[e.ia as usize].incoming == 0)
            .unwrap_or(0);
        let mut visited = 1usize;
        let mut current = start;
        while visited < link.len() {
            let tail = &neighbours.entries[link[current].ib as usize];
            if tail.outgoing == 0 || tail.first_out as usize == start {
                break;
            }
            current = tail.first_out as usize;
            visited += 1;
        }
        if visited != link.len() {
            s.flags.insert(Quality::NON_MANIFOLD);
        }
        s
    }

    /// The same mesh with every coordinate multiplied by `factor` (its connectivity and flags
    /// rebuilt, which a power of two leaves as they are).
    pub(crate) fn scaled(&self, factor: f64) -> Result<TriMesh> {
        let positions = self.positions.par_iter().map(|p| p * factor).collect();
        TriMesh::new(positions, self.triangles.to_vec())
    }

    /// Vertex positions.
    pub fn positions(&self) -> &[Vec3] {
        &self.positions
    }

    /// Triangles as vertex indices, counter-clockwise seen from outside for outward normals.
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Number of triangles.
    pub fn face_count(&self) -> usize {
        self.triangles.len()
    }

    /// Faces incident to vertex `v`, ascending. Empty for an out-of-range `v`.
    pub fn faces_of(&self, v: usize) -> &[u32] {
        match (self.face_offsets.get(v), self.face_offsets.get(v + 1)) {
            (Some(&s), Some(&e)) => &self.vertex_faces[s as usize..e as usize],
            _ => &[],
        }
    }

    /// Topology flags of every vertex: [`Quality::BOUNDARY`], [`Quality::NON_MANIFOLD`],
    /// [`Quality::DEGENERATE`] (incident to a degenerate face), [`Quality::TOO_FEW_NEIGHBOURS`]
    /// (isolated vertex).
    pub fn vertex_flags(&self) -> &[Quality] {
        &self.vertex_flags
    }

    /// Per face: true when the face has a repeated vertex or (near) zero area
    /// (see [`DEGENERATE_RATIO`]).
    pub fn degenerate_faces(&self) -> &[bool] {
        &self.face_degenerate
    }

    /// What the connectivity build found.
    pub fn report(&self) -> &MeshReport {
        &self.report
    }

    /// The same mesh with every face's orientation reversed (normals flip).
    pub fn flipped(&self) -> Result<TriMesh> {
        let triangles = self.triangles.iter().map(|t| [t[0], t[2], t[1]]).collect();
        TriMesh::new(self.positions.clone(), triangles)
    }

    /// Consumes the mesh and returns its positions and triangles.
    pub fn into_parts(self) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let triangles = Arc::try_unwrap(self.triangles).unwrap_or_else(|shared| (*shared).clone());
        (self.positions, triangles)
    }

    /// The triangles as the shared array a curvature field's
    /// [`SampleAdjacency::Triangles`](crate::SampleAdjacency::Triangles) holds.
    pub fn shared_triangles(&self) -> Arc<Vec<[u32; 3]>> {
        Arc::clone(&self.triangles)
    }
}

/// A hash map for the welding grid with a fast multiplicative hash (the keys are cell
/// coordinates or coordinate bits, not attacker-chosen strings, so SipHash's DoS resistance is not
/// needed and its cost would dominate welding).
type CellMap<K, V> = HashMap<K, V, BuildHasherDefault<CellHasher>>;

#[derive(Default)]
struct CellHasher(u64);

impl Hasher for CellHasher {
    fn write(&mut self, bytes: &[u8]) {
        for chunk in bytes.chunks(8) {
            let mut word = [0u8; 8];
            word[..chunk.len()].copy_from_slice(chunk);
            self.write_u64(u64::from_le_bytes(word));
        }
    }

    fn write_u64(&mut self, v: u64) {
        self.0 = (self.0.rotate_left(5) ^ v).wrapping_mul(0x517c_c1b7_2722_0a95);
    }

    fn write_usize(&mut self, v: usize) {
        self.write_u64(v as u64);
    }

    fn finish(&self) -> u64 {
        // Mix the high bits down: hashbrown uses the top 7 bits and the low bits.
        self.0 ^ (self.0 >> 29)
    }
}

/// One edge of a vertex link: the face `(v, a, b)` seen from `v`, as the positions of `a` and
/// `b` in the neighbour table.
#[derive(Debug, Clone, Copy)]
struct LinkEdge {
    ia: u32,
    ib: u32,
}

/// One neighbour `w` of a vertex `v`: how many of `v`'s faces hold the half-edge v→w
/// (`outgoing`) and w→v (`incoming`), and the first link edge starting at `w` (`first_out`).
#[derive(Debug, Clone, Copy)]
struct Neighbour {
    w: u32,
    outgoing: u32,
    incoming: u32,
    first_out: u32,
}

/// Links up to this long are searched by a scan (a vertex has a handful of neighbours, for which
/// a scan beats any map); longer ones (the hub of a fan) through hash maps, so that the walk stays
/// linear in the valence.
const SCANNED_LINK: usize = 16;

/// The neighbours of one vertex and the vertex pairs of its faces seen so far.
#[derive(Debug, Default)]
struct NeighbourTable {
    entries: Vec<Neighbour>,
    /// Position in `entries` of every neighbour, filled once the link outgrows [`SCANNED_LINK`].
    positions: CellMap<u32, u32>,
    /// The (sorted) opposite edge of every face seen whose lowest vertex is the link's centre.
    faces: Vec<(u32, u32)>,
    /// `faces` as a set, filled once it outgrows [`SCANNED_LINK`].
    face_set: CellMap<(u32, u32), ()>,
}

impl NeighbourTable {
    fn clear(&mut self) {
        self.entries.clear();
        self.positions.clear();
        self.faces.clear();
        self.face_set.clear();
    }

    /// Index of `w` in the table, appending it when new.
    #[inline]
    fn find_or_insert(&mut self, w: u32) -> u32 {
        let found = if self.entries.len() <= SCANNED_LINK {
            self.entries.iter().position(|x| x.w == w).map(|i| i as u32)
        } else {
            if self.positions.is_empty() {
                self.positions.extend(
                    self.entries
                        .iter()
                        .enumerate()
                        .map(|(i, x)| (x.w, i as u32)),
                );
            }
            self.positions.get(&w).copied()
        };
        found.unwrap_or_else(|| {
            let index = self.entries.len() as u32;
            self.entries.push(Neighbour {
                w,
                outgoing: 0,
                incoming: 0,
                first_out: 0,
            });
            if !self.positions.is_empty() {
                self.positions.insert(w, index);
            }
            index
        })
    }

    /// Records a face by its sorted opposite edge; false when a face with the same vertices was
    /// recorded before (a duplicate face).
    #[inline]
    fn first_face_on(&mut self, edge: (u32, u32)) -> bool {
        if self.faces.len() <= SCANNED_LINK {
            if self.faces.contains(&edge) {
                return false;
            }
        } else {
            if self.face_set.is_empty() {
                self.face_set.extend(self.faces.iter().map(|&e| (e, ())));
            }
            if self.face_set.insert(edge, ()).is_some() {
                return false;
            }
        }
        self.faces.push(edge);
        true
    }
}

#[derive(Debug, Default, Clone, Copy)]
struct VertexStats {
    flags: Quality,
    edges: usize,
    boundary_edges: usize,
    non_manifold_edges: usize,
    inconsistent_edges: usize,
    duplicate_faces: usize,
}

impl VertexStats {
    /// Adds `other`'s edge and face counts (not its flags) to these.
    fn add_counts(&mut self, other: &VertexStats) {
        self.edges += other.edges;
        self.boundary_edges += other.boundary_edges;
        self.non_manifold_edges += other.non_manifold_edges;
        self.inconsistent_edges += other.inconsistent_edges;
        self.duplicate_faces += other.duplicate_faces;
    }
}

#[inline]
fn face_is_degenerate(positions: &[Vec3], t: &[u32; 3]) -> bool {
    if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
        return true;
    }
    let [p0, p1, p2] = t.map(|v| positions[v as usize]);
    let (e0, e1, e2) = (p1 - p0, p2 - p0, p2 - p1);
    let longest = e0
        .norm_squared()
        .max(e1.norm_squared())
        .max(e2.norm_squared());
    // Squared lengths overflow for edges near 1e155 and underflow near 1e-155. Within
    // 2^±200 neither happens, nor can an underflowed product move the comparison, so the test
    // runs on the coordinates as they are; outside it the edges are first brought near 1 by a
    // power of two (an exact scaling, which leaves the outcome as it would be unscaled).
    const SAFE: std::ops::RangeInclusive<f64> =
        f64::from_bits((1023 - 400) << 52)..=f64::from_bits((1023 + 400) << 52);
    if SAFE.contains(&longest) {
        return e0.cross(&e1).norm() <= DEGENERATE_RATIO * longest;
    }
    let edge_scale = [e0.amax(), e1.amax()].into_iter().fold(0.0f64, f64::max);
    if edge_scale == 0.0 {
        return true;
    }
    let unit = crate::scale::normalising_power_of_two(edge_scale);
    let (e0, e1, e2) = (e0 * unit, e1 * unit, e2 * unit);
    let longest = e0
        .norm_squared()
        .max(e1.norm_squared())
        .max(e2.norm_squared());
    longest == 0.0 || e0.cross(&e1).norm() <= DEGENERATE_RATIO * longest
}

/// Finest weld tolerance the hash grid resolves for `positions`: 2⁻⁴⁶ of the largest coordinate
/// magnitude. Below it, cell indices (coordinate / (2·tolerance)) would exceed what an f64 holds
/// exactly and saturate the i64 cell keys, putting every vertex in one cell and making the weld
/// quadratic; distances that small are at the rounding level of the coordinates anyway, so such
/// tolerances weld bit-identical positions only.
fn resolvable_tolerance(positions: &[Vec3]) -> f64 {
    let largest = positions.iter().map(|p| p.amax()).fold(0.0f64, f64::max);
    largest * (64.0 * f64::EPSILON)
}

/// Merges vertices closer than `tolerance` (world units) and rewrites the triangles to use the
/// merged indices. STL stores every triangle with its own three corners, so without welding there
/// is no connectivity at all.
///
/// Uses a hash grid with cells of size `2·tolerance`: a vertex can be within `tolerance` of only
/// one neighbouring cell per axis, so it is compared with the representatives of 8 cells, and the
/// work is linear for any input that is not pathologically clustered. The first vertex (in input
/// order) of a cluster becomes its representative, so the result is deterministic.
/// `tolerance == 0`, and any tolerance below 2⁻⁴⁶ of the largest coordinate magnitude (finer
/// than the coordinates resolve, where cell indices would overflow), merges only bit-identical
/// positions, also in linear time. Returns the welded positions and
/// triangles; faces that collapse (two corners merged) are kept and later reported as degenerate
/// by [`TriMesh::new`].
pub fn weld_vertices(
    positions: &[Vec3],
    triangles: &[[u32; 3]],
    tolerance: f64,
) -> Result<(Vec<Vec3>, Vec<[u32; 3]>)> {
    if !(tolerance.is_finite() && tolerance >= 0.0) {
        return Err(Error::parameter(
            "weld_tolerance",
            format!("must be finite and ≥ 0, got {tolerance}"),
        ));
    }
    if let Some(i) = positions
        .iter()
        .position(|p| !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite()))
    {
        return Err(Error::InvalidInput(format!(
            "vertex {i} has a non-finite coordinate"
        )));
    }
    let mut remap = vec![0u32; positions.len()];
    let mut welded: Vec<Vec3> = Vec::new();
    if tolerance <= resolvable_tolerance(positions) {
        let mut seen: CellMap<[u64; 3], u32> =
            CellMap::with_capacity_and_hasher(positions.len() / 4, Default::default());
        for (i, p) in positions.iter().enumerate() {
            // +0.0 and −0.0 are the same point.
            let key = [p.x + 0.0, p.y + 0.0, p.z + 0.0].map(f64::to_bits);
            let id = *seen.entry(key).or_insert_with(|| {
                welded.push(*p);
                (welded.len() - 1) as u32
            });
            remap[i] = id;
        }
    } else {
        let cell_size = 2.0 * tolerance;
        let tol2 = tolerance * tolerance;
        // Cell → latest representative in it; `chain[r]` is the previous one in the same cell.
        let mut head: CellMap<[i64; 3], u32> =
            CellMap::with_capacity_and_hasher(positions.len() / 4, Default::default());
        let mut chain: Vec<u32> = Vec::new();
        for (i, p) in positions.iter().enumerate() {
            let scaled = [p.x / cell_size, p.y / cell_size, p.z / cell_size];
            let cell = scaled.map(|c| c.floor() as i64);
            // The neighbouring cell per axis that lies within `tolerance`: below or above.
            let side = [0, 1, 2].map(|k| {
                if scaled[k] - (cell[k] as f64) < 0.5 {
                    -1
                } else {
                    1
                }
            });
            let mut found: Option<u32> = None;
            for corner in 0..8 {
                // saturating: a coordinate beyond i64::MAX cells has saturated to the last cell
                let key = [0, 1, 2].map(|k| {
                    cell[k].saturating_add(if corner >> k & 1 == 1 { side[k] } else { 0 })
                });
                let mut r = head.get(&key).copied();
                while let Some(id) = r {
                    if (welded[id as usize] - p).norm_squared() <= tol2 {
                        found = Some(found.map_or(id, |f| f.min(id)));
                    }
                    r = Some(chain[id as usize]).filter(|&c| c != u32::MAX);
                }
            }
            let id = match found {
                Some(id) => id,
                None => {
                    welded.push(*p);
                    let id = (welded.len() - 1) as u32;
                    let previous = head.insert(cell, id).unwrap_or(u32::MAX);
                    chain.push(previous);
                    id
                }
            };
            remap[i] = id;
        }
    }
    let mut out = Vec::with_capacity(triangles.len());
    for (f, t) in triangles.iter().enumerate() {
        let mut w = [0u32; 3];
        for (k, &v) in t.iter().enumerate() {
            w[k] = *remap.get(v as usize).ok_or_else(|| {
                Error::InvalidInput(format!(
                    "face {f} refers to vertex {v} but there are {} vertices",
                    positions.len()
                ))
            })?;
        }
        out.push(w);
    }
    Ok((welded, out))
}

/// The vertex → face lists (CSR offsets and entries) of `triangles` over `n` vertices, faces in
/// ascending order in every list; a face with a repeated index lists itself once per distinct
/// vertex. A counting sort made parallel by splitting the vertices, not the faces: each worker
/// owns a contiguous range of vertices, scans every face and counts, then scatters, only the
/// corners in its range. Reading the faces once per worker is cheap next to what it replaces
/// (an atomic increment per corner in each pass, then a sort of every list to undo the scatter's
/// arbitrary order): a worker scatters in face order, so its lists come out ascending, and its
/// entries form one contiguous slice of the result that it alone writes.
fn vertex_face_lists(n: usize, triangles: &[[u32; 3]]) -> (Vec<u32>, Vec<u32>) {
    /// Fewer vertices than this per worker are not worth another scan of the faces.
    const MIN_RANGE: usize = 1 << 14;
    let workers = rayon::current_num_threads().clamp(1, n.div_ceil(MIN_RANGE).max(1));
    let ranges: Vec<std::ops::Range<usize>> = (0..workers)
        .map(|k| k * n / workers..(k + 1) * n / workers)
        .collect();
    let counts: Vec<Vec<u32>> = ranges
        .par_iter()
        .map(|range| corner_counts(range.clone(), triangles))
        .collect();
    let mut face_offsets = Vec::with_capacity(n + 1);
    let mut total = 0u32;
    face_offsets.push(0);
    for c in counts.iter().flatten() {
        total += c;
        face_offsets.push(total);
    }
    let mut vertex_faces = vec![0u32; total as usize];
    let starts: Vec<usize> = std::iter::once(0)
        .chain(ranges.iter().map(|r| face_offsets[r.end] as usize))
        .collect();
    let pieces = split_by(&mut vertex_faces, &starts);
    ranges
        .into_par_iter()
        .zip(pieces)
        .for_each(|(range, piece)| {
            let base = face_offsets[range.start];
            let mut cursors: Vec<u32> = face_offsets[range.clone()]
                .iter()
                .map(|&o| o - base)
                .collect();
            for_owned_corners(range, triangles, |local, f| {
                piece[cursors[local] as usize] = f;
                cursors[local] += 1;
            });
        });
    (face_offsets, vertex_faces)
}

/// How many faces list each vertex of `range` (distinct corners only).
fn corner_counts(range: std::ops::Range<usize>, triangles: &[[u32; 3]]) -> Vec<u32> {
    let mut counts = vec![0u32; range.len()];
    for_owned_corners(range, triangles, |local, _| counts[local] += 1);
    counts
}

/// Calls `visit(v − range.start, f)` for every distinct corner `v` in `range` of every face `f`,
/// in face order.
#[inline(always)]
fn for_owned_corners(
    range: std::ops::Range<usize>,
    triangles: &[[u32; 3]],
    mut visit: impl FnMut(usize, u32),
) {
    let (start, len) = (range.start, range.len());
    for (f, t) in triangles.iter().enumerate() {
        for c in 0..3 {
            let local = (t[c] as usize).wrapping_sub(start);
            if local < len && !t[..c].contains(&t[c]) {
                visit(local, f as u32);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A regular tetrahedron, faces counter-clockwise seen from outside (shared with the
    /// orientation tests).
    pub(super) fn tetrahedron() -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let p = vec![
            Vec3::new(1.0, 1.0, 1.0),
            Vec3::new(1.0, -1.0, -1.0),
            Vec3::new(-1.0, 1.0, -1.0),
            Vec3::new(-1.0, -1.0, 1.0),
        ];
        let t = vec![[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]];
        (p, t)
    }

    #[test]
    fn closed_tetrahedron_is_a_clean_manifold() {
        let (p, t) = tetrahedron();
        let m = TriMesh::new(p, t).unwrap();
        let r = m.report();
        assert!(r.is_closed_manifold(), "{r:?}");
        assert_eq!(r.edges, 6);
        assert!(m.vertex_flags().iter().all(|q| q.is_good()));
        assert_eq!(m.faces_of(0), &[0, 1, 2]);
    }

    #[test]
    fn open_fan_has_boundary_and_isolated_vertex_is_reported() {
        let (mut p, mut t) = tetrahedron();
        t.pop();
        p.push(Vec3::new(5.0, 5.0, 5.0));
        let m = TriMesh::new(p, t).unwrap();
        let r = m.report();
        assert_eq!(r.boundary_edges, 3);
        assert_eq!(r.boundary_vertices, 3);
        assert_eq!(r.isolated_vertices, 1);
        assert!(m.vertex_flags()[0].is_good());
        assert!(m.vertex_flags()[1].contains(Quality::BOUNDARY));
        assert!(m.vertex_flags()[4].contains(Quality::TOO_FEW_NEIGHBOURS));
    }

    #[test]
    fn non_manifold_edge_duplicate_and_degenerate_faces_are_counted() {
        let (mut p, mut t) = tetrahedron();
        // A third face on edge (0, 1), a duplicate of face 0 reversed, and a collapsed face.
        p.push(Vec3::new(3.0, 0.0, 0.0));
        t.push([0, 1, 4]);
        t.push([0, 2, 1]);
        t.push([2, 2, 3]);
        let m = TriMesh::new(p, t).unwrap();
        let r = m.report();
        assert!(r.non_manifold_edges >= 1, "{r:?}");
        assert_eq!(r.duplicate_faces, 1, "{r:?}");
        assert_eq!(r.degenerate_faces, 1, "{r:?}");
        assert!(m.vertex_flags()[0].contains(Quality::NON_MANIFOLD));
        assert!(m.vertex_flags()[2].contains(Quality::DEGENERATE));
    }

    #[test]
    fn bow_tie_vertex_is_non_manifold() {
        // Two tetrahedra sharing only vertex 0.
        let (mut p, mut t) = tetrahedron();
        for i in 1..4 {
            p.push(p[0] * 2.0 - p[i]);
        }
        for tri in tetrahedron().1 {
            t.push(tri.map(|v| if v == 0 { 0 } else { v + 3 }));
        }
        let m = TriMesh::new(p, t).unwrap();
        assert!(m.vertex_flags()[0].contains(Quality::NON_MANIFOLD));
        assert!(m.vertex_flags()[1].is_good());
    }

    #[test]
    fn inconsistent_orientation_is_reported() {
        let (p, mut t) = tetrahedron();
        t[0] = [0, 2, 1];
        let m = TriMesh::new(p, t).unwrap();
        assert_eq!(m.report().inconsistent_edges, 3);
    }

    #[test]
    fn bad_input_is_a_clear_error() {
        let (p, t) = tetrahedron();
        let e = TriMesh::new(p.clone(), vec![[0, 1, 7]]).unwrap_err();
        assert!(e.to_string().contains("face 0 refers to vertex 7"), "{e}");
        let mut q = p.clone();
        q[2].y = f64::NAN;
        let e = TriMesh::new(q, t.clone()).unwrap_err();
        assert!(e.to_string().contains("vertex 2"), "{e}");
        assert!(matches!(TriMesh::new(vec![], t), Err(Error::Empty(_))));
        assert!(matches!(TriMesh::new(p, vec![]), Err(Error::Empty(_))));
    }

    #[test]
    fn welding_merges_close_duplicates_only() {
        let p = vec![
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(1.0 + 1e-9, 0.0, 0.0),
            Vec3::new(0.0, 1.0, -0.0),
            Vec3::new(1.0, 1.0, 0.0),
        ];
        let t = vec![[0, 1, 2], [3, 5, 4]];
        let (w, wt) = weld_vertices(&p, &t, 1e-6).unwrap();
        assert_eq!(w.len(), 4);
        assert_eq!(wt, vec![[0, 1, 2], [1, 3, 2]]);
        let (w0, wt0) = weld_vertices(&p, &t, 0.0).unwrap();
        assert_eq!(w0.len(), 5);
        assert_eq!(wt0[1], [3, 4, 2]);
        assert!(weld_vertices(&p, &t, f64::NAN).is_err());
    }

    /// The lists split across workers must be what one pass over the faces in order gives, at
    /// every thread count: the same faces, ascending, a repeated corner listed once.
    #[test]
    fn vertex_face_lists_are_a_plain_count_at_every_thread_count() {
        let n = 40_000;
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = |m: usize| {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1);
            ((state >> 33) as usize % m) as u32
        };
        let triangles: Vec<[u32; 3]> = (0..100_000)
            .map(|f| {
                let t = [next(n), next(n), next(n)];
                // every 97th face repeats a corner
                if f % 97 == 0 { [t[0], t[1], t[0]] } else { t }
            })
            .collect();
        let mut expected = vec![Vec::new(); n];
        for (f, t) in triangles.iter().enumerate() {
            for (c, &v) in t.iter().enumerate() {
                if !t[..c].contains(&v) {
                    expected[v as usize].push(f as u32);
                }
            }
        }
        for threads in [1, 2, 3, 5] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let (offsets, entries) = pool.install(|| vertex_face_lists(n, &triangles));
            assert_eq!(offsets.len(), n + 1);
            for (v, list) in expected.iter().enumerate() {
                let got = &entries[offsets[v] as usize..offsets[v + 1] as usize];
                assert_eq!(got, &list[..], "vertex {v} at {threads} threads");
            }
        }
    }

    /// Whether a face is degenerate is a property of its shape: scaling it by a power of two
    /// (exact) never changes the verdict, on either side of the range where the test runs on
    /// the coordinates unscaled.
    #[test]
    fn degenerate_verdicts_do_not_depend_on_the_scale() {
        let shapes = [
            (Vec3::new(0.5, 0.8, 0.0), false),
            (Vec3::new(0.5, 2e-12, 0.0), false),
            (Vec3::new(0.5, 0.5e-12, 0.0), true),
            (Vec3::new(0.3, 0.0, 0.0), true),
            (Vec3::new(0.0, 0.0, 0.0), true),
            (Vec3::new(1.0, 0.0, 0.0), true),
        ];
        for (apex, degenerate) in shapes {
            for k in [
                -700, -401, -400, -399, -200, -1, 0, 1, 200, 399, 400, 401, 700,
            ] {
                let s = 2f64.powi(k);
                let p = [Vec3::zeros(), Vec3::new(1.0, 0.0, 0.0), apex].map(|q| q * s);
                let offset = Vec3::new(3.0, -5.0, 7.0) * s;
                let shifted = p.map(|q| q + offset);
                assert_eq!(
                    face_is_degenerate(&p, &[0, 1, 2]),
                    degenerate,
                    "{apex:?} scaled by 2^{k}"
                );
                assert_eq!(
                    face_is_degenerate(&shifted, &[2, 0, 1]),
                    degenerate,
                    "{apex:?} scaled by 2^{k}, shifted"
                );
            }
        }
        assert!(face_is_degenerate(&[Vec3::zeros(); 3], &[0, 1, 1]));
    }
}
