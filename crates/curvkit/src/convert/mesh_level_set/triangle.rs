//! The closest point of a triangle to a query point, with the feature (face, edge, vertex) it
//! lies on: the feature picks the pseudo-normal that signs the distance.
//!
//! The method is the Voronoi-region walk of Ericson, *Real-Time Collision Detection* (2005),
//! §5.1.5: the signs of six dot products locate the query in one of the seven regions (three
//! vertices, three edges, the face) and only that region's projection is computed. It needs no
//! normalisation and no division except in the chosen region, so it is exact where the answer
//! is a vertex and robust near edges.

use crate::Vec3;

/// The part of a triangle `(a, b, c)` a closest point lies on. Edge `k` joins corner `k` and
/// corner `(k + 1) % 3`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Feature {
    /// The interior of the face.
    Face,
    /// The interior of edge `k`.
    Edge(u8),
    /// Corner `k`.
    Vertex(u8),
}

/// The point of triangle `(a, b, c)` closest to `p`, and its feature.
///
/// A degenerate triangle (collinear or coincident corners) has no face region: its closest
/// point is the closest point of its three edges. For collinear corners Ericson's edge and
/// vertex tests already find it, and a query that reaches the face region (zero denominator)
/// takes the nearest of the three edges instead. Two coincident corners make an edge of zero
/// length, whose region test would divide zero by zero: such a triangle goes to the three
/// edges directly.
pub(crate) fn closest_point(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> (Vec3, Feature) {
    if a == b || b == c || c == a {
        return nearest_edge_point(p, [a, b, c]);
    }
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(&ap);
    let d2 = ac.dot(&ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, Feature::Vertex(0));
    }
    let bp = p - b;
    let d3 = ab.dot(&bp);
    let d4 = ac.dot(&bp);
    if d3 >= 0.0 && d4 <= d3 {
        return (b, Feature::Vertex(1));
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (a + ab * v, Feature::Edge(0));
    }
    let cp = p - c;
    let d5 = ab.dot(&cp);
    let d6 = ac.dot(&cp);
    if d6 >= 0.0 && d5 <= d6 {
        return (c, Feature::Vertex(2));
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (a + ac * w, Feature::Edge(2));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (b + (c - b) * w, Feature::Edge(1));
    }
    let denom = va + vb + vc;
    if denom > 0.0 && denom.is_finite() {
        let v = vb / denom;
        let w = vc / denom;
        return (a + ab * v + ac * w, Feature::Face);
    }
    nearest_edge_point(p, [a, b, c])
}

/// The closest point to `p` on the three edges of a (degenerate) triangle.
fn nearest_edge_point(p: Vec3, corners: [Vec3; 3]) -> (Vec3, Feature) {
    let mut best = (corners[0], Feature::Vertex(0));
    let mut best_d2 = f64::INFINITY;
    for k in 0..3 {
        let (s, e) = (corners[k], corners[(k + 1) % 3]);
        let (q, feature) = closest_on_segment(p, s, e, k as u8);
        let d2 = (p - q).norm_squared();
        if d2 < best_d2 {
            best_d2 = d2;
            best = (q, feature);
        }
    }
    best
}

/// The closest point to `p` on segment `s`–`e`, which is edge `k` of its triangle.
fn closest_on_segment(p: Vec3, s: Vec3, e: Vec3, k: u8) -> (Vec3, Feature) {
    let se = e - s;
    let len2 = se.norm_squared();
    let t = if len2 > 0.0 {
        (p - s).dot(&se) / len2
    } else {
        0.0
    };
    if t <= 0.0 {
        (s, Feature::Vertex(k))
    } else if t >= 1.0 {
        (e, Feature::Vertex((k + 1) % 3))
    } else {
        (s + se * t, Feature::Edge(k))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri() -> [Vec3; 3] {
        [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ]
    }

    #[test]
    fn each_region_gives_its_feature() {
        let [a, b, c] = tri();
        let cases = [
            (
                Vec3::new(0.5, 0.25, 3.0),
                Vec3::new(0.5, 0.25, 0.0),
                Feature::Face,
            ),
            (Vec3::new(-1.0, -1.0, 1.0), a, Feature::Vertex(0)),
            (Vec3::new(3.0, -0.5, 0.0), b, Feature::Vertex(1)),
            (Vec3::new(-0.1, 2.0, -1.0), c, Feature::Vertex(2)),
            (
                Vec3::new(1.0, -2.0, 0.5),
                Vec3::new(1.0, 0.0, 0.0),
                Feature::Edge(0),
            ),
            (
                Vec3::new(2.0, 2.0, 0.0),
                Vec3::new(1.2, 0.4, 0.0),
                Feature::Edge(1),
            ),
            (
                Vec3::new(-3.0, 0.5, 0.0),
                Vec3::new(0.0, 0.5, 0.0),
                Feature::Edge(2),
            ),
        ];
        for (p, expected, feature) in cases {
            let (q, f) = closest_point(p, a, b, c);
            assert!((q - expected).norm() < 1e-15, "{p:?}: {q:?}");
            assert_eq!(f, feature, "{p:?}");
        }
    }

    #[test]
    fn degenerate_triangles_act_as_segments_or_points() {
        let (a, b, c) = (
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(3.0, 0.0, 0.0),
        );
        for p in [
            Vec3::new(2.0, 1.0, 0.0),
            Vec3::new(0.5, 0.0, -2.0),
            Vec3::new(4.0, 1.0, 1.0),
            Vec3::new(-1.0, 0.0, 0.0),
        ] {
            let (q, _) = closest_point(p, a, b, c);
            let expected = Vec3::new(p.x.clamp(0.0, 3.0), 0.0, 0.0);
            assert!((q - expected).norm() < 1e-15, "{p:?}: {q:?}");
        }
        let z = Vec3::new(1.0, 2.0, 3.0);
        let (q, f) = closest_point(Vec3::zeros(), z, z, z);
        assert_eq!(q, z);
        assert!(matches!(f, Feature::Vertex(_)));
        // two coincident corners, in each position: the segment between the distinct ones
        for [a, b, c] in [[a, a, c], [a, c, a], [c, a, a]] {
            for p in [Vec3::new(2.0, 1.0, 0.0), Vec3::new(-1.0, 1.0, 0.0)] {
                let (q, _) = closest_point(p, a, b, c);
                let expected = Vec3::new(p.x.clamp(0.0, 3.0), 0.0, 0.0);
                assert!(
                    (q - expected).norm() < 1e-15,
                    "{p:?}: {q:?} for {a:?} {b:?} {c:?}"
                );
            }
        }
    }
}
