//! The marching-cubes case table, generated at first use from the rules of the cube's faces
//! instead of being typed in (docs/conversions.md, "Table generation").
//!
//! Corner `c` of a cell sits at offset `(c & 1, c >> 1 & 1, c >> 2 & 1)`. Edge `4a + o` runs along
//! axis `a` from the corner whose coordinates on the other two axes (in increasing order) are
//! the bits of `o`. Face `2a + s` is the face normal to axis `a` on side `s`.
//!
//! On every face the iso-line is a set of segments between the crossings of its edges. Walking
//! the face's boundary counter-clockwise as seen from outside the cell, a crossing from a
//! negative to a positive corner starts a segment and one from positive to negative ends it; a
//! segment keeps the negative side (φ < iso) on its left, seen from outside. A face with four
//! crossings (two diagonally opposite negative corners) is ambiguous and is resolved by the
//! asymptotic decider (Nielson and Hamann 1991): the bilinear interpolant's saddle value says
//! whether the negative corners connect across the face. The decider reads only the face's
//! four values, so the two cells sharing a face pair its crossings alike and the surface has no
//! cracks. Each crossing edge lies on two faces that walk it in opposite directions, so it
//! ends one segment and starts another: the segments close into loops, one polygon each, fanned
//! into triangles whose normals point toward φ > iso (the right-hand rule along the loop).

use std::sync::OnceLock;

/// Edges of a cube.
pub(crate) const EDGES: usize = 12;
/// Faces of a cube.
pub(crate) const FACES: usize = 6;

/// The two corners of edge `e`, lower first.
pub(crate) const fn edge_corners(e: usize) -> (usize, usize) {
    let (axis, other) = (e / 4, e % 4);
    let (u, v) = other_axes(axis);
    let lo = ((other & 1) << u) | ((other >> 1) << v);
    (lo, lo | 1 << axis)
}

/// The two axes other than `axis`, in increasing order.
const fn other_axes(axis: usize) -> (usize, usize) {
    match axis {
        0 => (1, 2),
        1 => (0, 2),
        _ => (0, 1),
    }
}

/// The edge between corners `a` and `b` (which differ in one bit).
const fn edge_between(a: usize, b: usize) -> usize {
    let axis = (a ^ b).trailing_zeros() as usize;
    let lo = a & b;
    let (u, v) = other_axes(axis);
    4 * axis + ((lo >> u) & 1) + 2 * ((lo >> v) & 1)
}

/// The corners of face `f` counter-clockwise as seen from outside the cell.
const fn face_ring(f: usize) -> [usize; 4] {
    let (axis, side) = (f / 2, f % 2);
    // (u, v, axis) is a right-handed frame
    let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
    let base = side << axis;
    let (du, dv) = (1 << u, 1 << v);
    if side == 1 {
        [base, base | du, base | du | dv, base | dv]
    } else {
        [base, base | dv, base | du | dv, base | du]
    }
}

/// The corners of face `f` in the fixed order `(0,0), (1,0), (0,1), (1,1)` of its two in-plane
/// axes: the order in which both cells sharing the face evaluate the decider, so that they
/// compute the same floating-point numbers.
pub(crate) const fn face_corners(f: usize) -> [usize; 4] {
    let (axis, side) = (f / 2, f % 2);
    let (u, v) = other_axes(axis);
    let base = side << axis;
    [base, base | 1 << u, base | 1 << v, base | 1 << u | 1 << v]
}

/// Whether the negative corners of a face with values `q` (relative to the iso value, in
/// [`face_corners`] order, diagonal corners 0–3 and 1–2 of one sign each) connect across the
/// face: the bilinear interpolant's saddle value `(q0 q3 − q1 q2) / (q0 + q3 − q1 − q2)` is
/// negative. The denominator has the sign of `q0`, so no division is needed; a zero saddle
/// counts as positive, like a zero corner.
#[inline]
pub(crate) fn negatives_connect(q: [f64; 4]) -> bool {
    let numerator = q[0] * q[3] - q[1] * q[2];
    (numerator < 0.0) == (q[0] >= 0.0) && numerator != 0.0
}

/// One cell configuration's triangles, as edge triples, for every choice of the ambiguous faces.
pub(crate) struct CubeTable {
    /// Per case, bit `f` set when face `f` is ambiguous.
    ambiguous: [u8; 256],
    /// Start of the triangles of `(case, faces)` at index `64·case + faces`, and one past the end.
    offsets: Vec<u16>,
    triangles: Vec<[u8; 3]>,
}

/// Centre vertices one cell may need, at most.
pub(crate) const MAX_CENTRES: usize = 4;

impl CubeTable {
    /// The most centre vertices any configuration uses.
    #[cfg(test)]
    fn max_centres(&self) -> usize {
        self.triangles
            .iter()
            .flatten()
            .map(|&e| usize::from(e) + 1)
            .max()
            .unwrap_or(0)
            .saturating_sub(EDGES)
    }

    /// Bit `f` set when face `f` of `case` has four crossings.
    #[inline]
    pub(crate) fn ambiguous_faces(&self, case: usize) -> u8 {
        self.ambiguous[case & 255]
    }

    /// The triangles (edge triples) of `case` (bit `c` set when corner `c` is negative) when
    /// the negative corners connect across exactly the ambiguous faces set in `connected`.
    #[inline]
    pub(crate) fn triangles(&self, case: usize, connected: u8) -> &[[u8; 3]] {
        let at = 64 * (case & 255) + usize::from(connected & 63);
        match (self.offsets.get(at), self.offsets.get(at + 1)) {
            (Some(&lo), Some(&hi)) => self.triangles.get(lo as usize..hi as usize).unwrap_or(&[]),
            _ => &[],
        }
    }
}

/// The table, built once.
pub(crate) fn cube_table() -> &'static CubeTable {
    static TABLE: OnceLock<CubeTable> = OnceLock::new();
    TABLE.get_or_init(build)
}

fn build() -> CubeTable {
    let mut ambiguous = [0u8; 256];
    let mut offsets = Vec::with_capacity(256 * 64 + 1);
    let mut triangles = Vec::new();
    for (case, ambiguous) in ambiguous.iter_mut().enumerate() {
        for f in 0..FACES {
            if face_segments(case, f, true).len() == 2 {
                *ambiguous |= 1 << f;
            }
        }
        for connected in 0..64u8 {
            offsets.push(triangles.len() as u16);
            cell_triangles(case, connected, &mut triangles);
        }
    }
    offsets.push(triangles.len() as u16);
    CubeTable {
        ambiguous,
        offsets,
        triangles,
    }
}

/// The directed segments `(start edge, end edge)` of face `f` in `case`; `connect` says, for an
/// ambiguous face, whether the negative corners connect (the segments cut off the positive
/// corners) or not (they cut off the negative ones).
fn face_segments(case: usize, f: usize, connect: bool) -> Vec<(usize, usize)> {
    let ring = face_ring(f);
    let negative = |k: usize| case >> ring[k % 4] & 1 == 1;
    let edge = |k: usize| edge_between(ring[k % 4], ring[(k + 1) % 4]);
    let crossings = (0..4).filter(|&k| negative(k) != negative(k + 1)).count();
    if crossings == 4 {
        // cut off each corner whose sign is not the connected one: a segment enters the
        // corner's edges on the one side and leaves on the other
        (0..4)
            .filter(|&k| negative(k) != connect)
            .map(|k| {
                let (before, after) = (edge(k + 3), edge(k));
                if negative(k) {
                    (after, before)
                } else {
                    (before, after)
                }
            })
            .collect()
    } else {
        let start = (0..4).find(|&k| negative(k) && !negative(k + 1));
        let end = (0..4).find(|&k| !negative(k) && negative(k + 1));
        match (start, end) {
            (Some(s), Some(e)) => vec![(edge(s), edge(e))],
            _ => Vec::new(),
        }
    }
}

/// Appends the fanned loops of `case` with ambiguous faces decided by `connected`.
fn cell_triangles(case: usize, connected: u8, out: &mut Vec<[u8; 3]>) {
    let mut next = [usize::MAX; EDGES];
    for f in 0..FACES {
        for (start, end) in face_segments(case, f, connected >> f & 1 == 1) {
            next[start] = end;
        }
    }
    let mut centres = 0;
    for first in 0..EDGES {
        if next[first] == usize::MAX {
            continue;
        }
        let mut ring = vec![first];
        let mut at = std::mem::replace(&mut next[first], usize::MAX);
        while at != first && at != usize::MAX {
            ring.push(at);
            at = std::mem::replace(&mut next[at], usize::MAX);
        }
        let n = ring.len();
        match fan_apex(&ring) {
            Some(apex) => {
                for k in 1..n.saturating_sub(1) {
                    let v = |i: usize| ring[(apex + i) % n] as u8;
                    out.push([v(0), v(k + 1), v(k)]);
                }
            }
            None => {
                let centre = (EDGES + centres) as u8;
                centres += 1;
                for k in 0..n {
                    out.push([centre, ring[(k + 1) % n] as u8, ring[k] as u8]);
                }
            }
        }
    }
}

/// The two faces that edge `e` lies on.
const fn edge_faces(e: usize) -> [usize; 2] {
    let (axis, other) = (e / 4, e % 4);
    let (u, v) = other_axes(axis);
    [2 * u + (other & 1), 2 * v + (other >> 1)]
}

/// Whether edges `a` and `b` lie on a common face.
fn share_face(a: usize, b: usize) -> bool {
    let (fa, fb) = (edge_faces(a), edge_faces(b));
    fa.iter().any(|f| fb.contains(f))
}

/// The loop position to fan from: one whose diagonals join no two vertices on a common face.
/// A loop that holds both segments of an ambiguous face has four vertices on that face; a
/// diagonal between two of them would lie in the face, where the neighbouring cell may draw it
/// too, making a non-manifold edge. Loops of up to five vertices never hold both segments, so
/// any apex does; for longer ones the first apex that avoids such diagonals is taken, and where
/// none does (`None`) the loop is fanned from a vertex at its centre, inside the cell.
fn fan_apex(ring: &[usize]) -> Option<usize> {
    let n = ring.len();
    (0..n).find(|&apex| {
        (2..n.saturating_sub(1)).all(|k| !share_face(ring[apex], ring[(apex + k) % n]))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edges_and_faces_are_consistent() {
        for e in 0..EDGES {
            let (a, b) = edge_corners(e);
            assert_eq!((a ^ b).count_ones(), 1);
            assert_eq!(edge_between(a, b), e);
            assert_eq!(edge_between(b, a), e);
        }
        // every edge lies on two faces that walk it in opposite directions
        for e in 0..EDGES {
            let (a, b) = edge_corners(e);
            let mut forward = 0;
            let mut backward = 0;
            for f in 0..FACES {
                let ring = face_ring(f);
                for k in 0..4 {
                    let (p, q) = (ring[k], ring[(k + 1) % 4]);
                    forward += usize::from((p, q) == (a, b));
                    backward += usize::from((p, q) == (b, a));
                }
            }
            assert_eq!((forward, backward), (1, 1), "edge {e}");
        }
    }

    #[test]
    fn every_crossing_edge_is_used_once_per_loop() {
        let table = cube_table();
        for case in 0..256 {
            let crossing: Vec<usize> = (0..EDGES)
                .filter(|&e| {
                    let (a, b) = edge_corners(e);
                    (case >> a & 1) != (case >> b & 1)
                })
                .collect();
            for connected in 0..64 {
                let tris = table.triangles(case, connected);
                // a loop of n edges gives n − 2 triangles, each loop at least 3 edges
                let used: std::collections::BTreeSet<usize> = tris
                    .iter()
                    .flatten()
                    .map(|&e| usize::from(e))
                    .filter(|&e| e < EDGES)
                    .collect();
                assert_eq!(used.into_iter().collect::<Vec<_>>(), crossing);
                assert!(tris.len() <= crossing.len());
            }
        }
        assert!(table.triangles(0, 0).is_empty() && table.triangles(255, 0).is_empty());
        assert_eq!(table.triangles(1, 0).len(), 1);
        assert!(table.max_centres() <= MAX_CENTRES);
    }

    #[test]
    fn no_diagonal_lies_in_a_face() {
        // every loop of every configuration has an apex whose diagonals leave the faces
        for case in 0..256 {
            for connected in 0..64u8 {
                let mut next = [usize::MAX; EDGES];
                for f in 0..FACES {
                    for (start, end) in face_segments(case, f, connected >> f & 1 == 1) {
                        next[start] = end;
                    }
                }
                let mut tris = Vec::new();
                cell_triangles(case, connected, &mut tris);
                for t in &tris {
                    let t = t.map(usize::from);
                    if t.iter().any(|&e| e >= EDGES) {
                        continue;
                    }
                    for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                        let segment = next[a] == b || next[b] == a;
                        assert!(
                            segment || !share_face(a, b),
                            "case {case} {connected}: {t:?}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn complementary_cases_have_reversed_triangles() {
        let table = cube_table();
        // one negative corner: the triangle's normal points away from it
        let tri = table.triangles(1, 0)[0];
        let mid = |e: u8| {
            let (a, b) = edge_corners(usize::from(e));
            let p = |c: usize| [c & 1, c >> 1 & 1, c >> 2 & 1].map(|x| x as f64);
            let (pa, pb) = (p(a), p(b));
            [0, 1, 2].map(|i| (pa[i] + pb[i]) / 2.0)
        };
        let [p, q, r] = tri.map(mid);
        let u = [q[0] - p[0], q[1] - p[1], q[2] - p[2]];
        let v = [r[0] - p[0], r[1] - p[1], r[2] - p[2]];
        let n = [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ];
        assert!(n.iter().all(|&c| c > 0.0), "{n:?}");
    }

    #[test]
    fn decider_matches_the_saddle_value() {
        let saddle = |q: [f64; 4]| (q[0] * q[3] - q[1] * q[2]) / (q[0] + q[3] - q[1] - q[2]);
        for q in [
            [-1.0, 1.0, 1.0, -1.0],
            [-1.0, 2.0, 2.0, -1.0],
            [-3.0, 1.0, 1.0, -3.0],
            [1.0, -2.0, -3.0, 0.5],
            [2.0, -0.1, -0.2, 3.0],
        ] {
            assert_eq!(negatives_connect(q), saddle(q) < 0.0, "{q:?}");
        }
    }
}
