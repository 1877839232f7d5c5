use super::*;
use crate::convert::{ShapeGridParams, sparse_grid_from_shape};
use std::collections::HashSet;

const L: f64 = 2.0;

fn trench() -> FeatureShape {
    FeatureShape::trench(0.6, 0.4, L).unwrap()
}
fn sharp_box() -> FeatureShape {
    FeatureShape::sharp_box(Vec3::new(0.5, 0.4, 0.3)).unwrap()
}
fn step() -> FeatureShape {
    FeatureShape::step(0.35, L).unwrap()
}
fn rounded() -> FeatureShape {
    FeatureShape::rounded_trench(0.8, 0.5, 0.15, L).unwrap()
}
fn via() -> FeatureShape {
    FeatureShape::via(0.3, 0.5, L).unwrap()
}

fn all() -> Vec<FeatureShape> {
    vec![trench(), sharp_box(), step(), rounded(), via()]
}

/// Every shape, unrotated and under two rotations (one composed of two).
fn all_rotated() -> Vec<FeatureShape> {
    let mut shapes = all();
    for s in all() {
        shapes.push(s.clone().rotated(Vec3::new(1.0, 2.0, -0.5), 37.0).unwrap());
        shapes.push(
            s.rotated(Vec3::x(), 90.0)
                .unwrap()
                .rotated(Vec3::new(-0.3, 0.1, 1.0), -123.4)
                .unwrap(),
        );
    }
    shapes
}

/// Deterministic pseudo-random numbers in [0, 1).
fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut state = seed | 1;
    move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Random points in the local box where the brute-force mesh covers every nearest point.
fn test_points(shape: &FeatureShape, count: usize, seed: u64) -> Vec<Vec3> {
    let mut next = uniform(seed);
    let (lo, hi) = match shape.kind() {
        FeatureKind::SharpBox { .. } => (Vec3::repeat(-1.0), Vec3::repeat(1.0)),
        _ => (Vec3::new(-0.8, -0.8, -1.0), Vec3::new(0.8, 0.8, 0.7)),
    };
    (0..count)
        .map(|_| lo + (hi - lo).component_mul(&Vec3::new(next(), next(), next())))
        .collect()
}

/// Closest point on the triangle `abc` to `p` (Ericson, Real-Time Collision Detection, 5.1.5).
fn closest_on_triangle(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> Vec3 {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(&ap), ac.dot(&ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(&bp), ac.dot(&bp));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(&cp), ac.dot(&cp));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = 1.0 / (va + vb + vc);
    a + ab * (vb * denom) + ac * (vc * denom)
}

/// Unsigned distance from `p` to the mesh, by brute force over every triangle.
fn mesh_distance(mesh: &TriMesh, p: Vec3) -> f64 {
    let x = mesh.positions();
    mesh.triangles()
        .iter()
        .map(|t| {
            let q = closest_on_triangle(p, x[t[0] as usize], x[t[1] as usize], x[t[2] as usize]);
            (p - q).norm()
        })
        .fold(f64::INFINITY, f64::min)
}

/// Parity of the crossings of the upward vertical ray from `p` with the mesh: inside the
/// material (below the surface, inside the box) when odd. Vertical walls are never crossed.
fn below_surface(mesh: &TriMesh, p: Vec3) -> bool {
    let x = mesh.positions();
    let mut crossings = 0;
    for t in mesh.triangles() {
        let [a, b, c] = t.map(|i| x[i as usize]);
        let area = |u: Vec3, v: Vec3| (u.x - p.x) * (v.y - p.y) - (u.y - p.y) * (v.x - p.x);
        let (w0, w1, w2) = (area(b, c), area(c, a), area(a, b));
        let total = w0 + w1 + w2;
        if total == 0.0 {
            continue;
        }
        if (w0 >= 0.0 && w1 >= 0.0 && w2 >= 0.0) || (w0 <= 0.0 && w1 <= 0.0 && w2 <= 0.0) {
            let z = (w0 * a.z + w1 * b.z + w2 * c.z) / total;
            if z > p.z {
                crossings += 1;
            }
        }
    }
    crossings % 2 == 1
}

#[test]
fn signed_distance_matches_brute_force_distance_to_a_fine_mesh() {
    for shape in all() {
        // The planar shapes' meshes are exact; the via's and the fillets' chords are within
        // s²/(8r) of the surface.
        let (spacing, tol) = match shape.kind() {
            FeatureKind::Via { .. } | FeatureKind::RoundedTrench { .. } => (0.02, 1e-3),
            _ => (0.1, 1e-12),
        };
        let mesh = shape.mesh(spacing).unwrap();
        for (i, p) in test_points(&shape, 150, 7).into_iter().enumerate() {
            let d = shape.signed_distance(p);
            let brute = mesh_distance(&mesh, p);
            assert!(
                (d.abs() - brute).abs() < tol,
                "{} point {i} {p:?}: |{d}| vs brute force {brute}",
                shape.name()
            );
            if brute > tol {
                assert_eq!(
                    d < 0.0,
                    below_surface(&mesh, p),
                    "{} point {i} {p:?}: sign of {d}",
                    shape.name()
                );
            }
            // The closest point is on the surface and realises the distance.
            let q = Shape3::closest_point(&shape, p);
            assert!(shape.signed_distance(q).abs() < 1e-12, "{}", shape.name());
            assert!(((p - q).norm() - d.abs()).abs() < 1e-12, "{}", shape.name());
        }
    }
}

#[test]
fn rotation_is_an_isometry_of_every_query() {
    let rotations = [
        (Vec3::new(1.0, 2.0, -0.5), 37.0),
        (Vec3::new(0.0, 0.0, -3.0), 90.0),
        (Vec3::new(1e-300, 0.0, 1e-300), -200.0),
    ];
    for shape in all() {
        for (axis, degrees) in rotations {
            let rotated = shape.clone().rotated(axis, degrees).unwrap();
            let r = Rotation3::from_axis_angle(
                &Unit::new_normalize(axis / axis.amax()),
                degrees.to_radians(),
            );
            for p in test_points(&shape, 60, 11) {
                let rp = r * p;
                let name = shape.name();
                assert!(
                    (rotated.signed_distance(rp) - shape.signed_distance(p)).abs() < 1e-12,
                    "{name}"
                );
                assert!(
                    (rotated.feature_distance(rp) - shape.feature_distance(p)).abs() < 1e-12,
                    "{name}"
                );
                let q = Shape3::closest_point(&shape, p);
                assert!(
                    (Shape3::closest_point(&rotated, rp) - r * q).norm() < 1e-12,
                    "{name}"
                );
                let (a, b) = (shape.curvature_at(q), rotated.curvature_at(r * q));
                // On a sharp edge either face's normal is right; rounding may pick the other.
                if shape.feature_distance(q) > 1e-9 || shape.fillet_radius().is_some() {
                    assert!((b.normal - r * a.normal).norm() < 1e-9, "{name}");
                    let same =
                        (b.mean - a.mean).abs() < 1e-12 && (b.gaussian - a.gaussian).abs() < 1e-12;
                    assert!(same, "{name} at {q:?}: {a:?} vs {b:?}");
                }
            }
            // The world box holds the rotated patch.
            let (lo, hi) = Shape3::bounds(&rotated);
            for v in rotated.points(0.25).unwrap() {
                assert!(
                    v.iter()
                        .zip(lo.iter().zip(hi.iter()))
                        .all(|(c, (l, h))| *l - 1e-12 <= *c && *c <= *h + 1e-12)
                );
            }
        }
    }
}

/// Points along every sharp feature at about `step` apart.
fn along(feature: &Feature, step: f64) -> Vec<Vec3> {
    match *feature {
        Feature::Edge { start, end, .. } => {
            let n = ((end - start).norm() / step).ceil() as usize;
            (0..=n)
                .map(|i| start + (end - start) * (i as f64 / n as f64))
                .collect()
        }
        Feature::Circle {
            center,
            axis,
            radius,
            ..
        } => {
            let (u, v) = tangent_frame(axis);
            let n = (std::f64::consts::TAU * radius / step).ceil() as usize;
            (0..n)
                .map(|i| {
                    let t = std::f64::consts::TAU * i as f64 / n as f64;
                    center + (u * t.cos() + v * t.sin()) * radius
                })
                .collect()
        }
        Feature::Corner { point } => vec![point],
        Feature::Fillet { .. } => Vec::new(),
    }
}

/// Distance from `p` to one sharp feature.
fn distance_to(feature: &Feature, p: Vec3) -> f64 {
    match *feature {
        Feature::Edge { start, end, .. } => {
            let e = end - start;
            let t = ((p - start).dot(&e) / e.norm_squared()).clamp(0.0, 1.0);
            (p - start - e * t).norm()
        }
        Feature::Circle {
            center,
            axis,
            radius,
            ..
        } => {
            let offset = p - center;
            let height = offset.dot(&axis);
            let planar = (offset - axis * height).norm();
            (planar - radius).hypot(height)
        }
        Feature::Corner { point } => (p - point).norm(),
        Feature::Fillet {
            start, end, radius, ..
        } => {
            let e = end - start;
            let t = ((p - start).dot(&e) / e.norm_squared()).clamp(0.0, 1.0);
            ((p - start - e * t).norm() - radius).abs()
        }
    }
}

#[test]
fn feature_distance_is_zero_on_the_features_and_exact_at_known_points() {
    for shape in all_rotated() {
        let features = shape.features();
        let expected = match shape.kind() {
            FeatureKind::SharpBox { .. } => 20,
            FeatureKind::Step { .. } | FeatureKind::Via { .. } => 2,
            _ => 4,
        };
        assert_eq!(features.len(), expected, "{}", shape.name());
        for f in &features {
            for p in along(f, 0.05) {
                assert!(
                    shape.feature_distance(p) < 1e-12,
                    "{} {f:?} at {p:?}",
                    shape.name()
                );
                assert!(shape.signed_distance(p).abs() < 1e-12, "{}", shape.name());
            }
        }
        // The feature set lies on the surface: no point is nearer to it than to the surface;
        // and within the patch feature_distance is the distance to the listed features.
        for p in test_points(&shape, 100, 3)
            .into_iter()
            .map(|p| shape.to_world(p))
        {
            let fd = shape.feature_distance(p);
            assert!(
                fd >= shape.signed_distance(p).abs() - 1e-12,
                "{}",
                shape.name()
            );
            if shape.fillet_radius().is_none() {
                let listed = features
                    .iter()
                    .map(|f| distance_to(f, p))
                    .fold(f64::INFINITY, f64::min);
                assert!(
                    (fd - listed).abs() < 1e-12,
                    "{}: {fd} vs {listed}",
                    shape.name()
                );
            }
        }
    }
    let at = |s: &FeatureShape, x: f64, y: f64, z: f64| s.feature_distance(Vec3::new(x, y, z));
    assert!((at(&trench(), 0.0, 5.0, 1.0) - 0.3f64.hypot(1.0)).abs() < 1e-15);
    assert!((at(&trench(), 0.3, 0.0, -0.2) - 0.2).abs() < 1e-15);
    assert!((at(&sharp_box(), 0.0, 0.0, 0.0) - 0.5).abs() < 1e-15);
    assert!((at(&sharp_box(), 1.5, 1.4, 1.3) - 3f64.sqrt()).abs() < 1e-15);
    assert!((at(&step(), -1.0, 0.0, 0.0) - 1.0).abs() < 1e-15);
    assert!((at(&via(), 0.0, 0.0, 0.0) - 0.3).abs() < 1e-15);
    assert!((at(&via(), 0.0, -0.3, -0.25) - 0.25).abs() < 1e-15);
    // Rounded trench: 0 on a fillet, the distance to the nearest fillet end on a flat part.
    let r = rounded();
    let mid = Vec3::new(0.55, 0.0, -0.15) + Vec3::new(-1.0, 0.0, 1.0) * (0.15 / 2f64.sqrt());
    assert!(at(&r, mid.x, 0.3, mid.z) < 1e-15 && r.signed_distance(mid).abs() < 1e-15);
    assert!((at(&r, 1.5, 0.0, 0.0) - 0.95).abs() < 1e-15);
    assert!((at(&r, 0.0, 0.0, -0.5) - 0.25).abs() < 1e-15);
    assert!(
        (at(&r, 0.55, 0.0, -0.15) - 0.15).abs() < 1e-15,
        "on the fillet's axis"
    );
}

#[test]
fn exact_curvature_on_planes_fillets_and_the_via_wall() {
    let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
    let planar = trench().curvature_at(Vec3::new(1.0, 0.2, 0.0));
    assert!(planar.mean == 0.0 && planar.gaussian == 0.0);
    assert!((planar.normal - Vec3::z()).norm() < 1e-15);
    let wall = trench().curvature_at(Vec3::new(-0.3, 0.0, -0.2));
    assert!(
        (wall.normal - Vec3::x()).norm() < 1e-15,
        "the left wall faces +x"
    );
    let r = rounded();
    let rim = Vec3::new(0.55, 0.0, -0.15) + Vec3::new(-1.0, 0.0, 1.0) * (0.15 / 2f64.sqrt());
    let s = r.curvature_at(rim);
    assert!(close(s.k1, 1.0 / 0.15) && close(s.k2, 0.0) && close(s.mean, 0.5 / 0.15));
    assert!((s.normal - Vec3::new(-1.0, 0.0, 1.0).normalize()).norm() < 1e-12);
    assert!(
        s.d2.dot(&Vec3::y()).abs() > 1.0 - 1e-12,
        "κ2 = 0 along the fillet"
    );
    let floor = Vec3::new(-0.25, 1.0, -0.35) + Vec3::new(-1.0, 0.0, -1.0) * (0.15 / 2f64.sqrt());
    let s = r.curvature_at(floor);
    assert!(close(s.k1, 0.0) && close(s.k2, -1.0 / 0.15) && s.mean < 0.0);
    assert!((s.normal - Vec3::new(1.0, 0.0, 1.0).normalize()).norm() < 1e-12);
    let s = via().curvature_at(Vec3::new(0.0, 0.3, -0.2));
    assert!(close(s.mean, -0.5 / 0.3) && close(s.k2, -1.0 / 0.3) && close(s.k1, 0.0));
    assert!(
        (s.normal + Vec3::y()).norm() < 1e-15,
        "the wall faces the axis"
    );
    let s = sharp_box().curvature_at(Vec3::new(0.1, -0.4, 0.2));
    assert!(s.mean == 0.0 && (s.normal + Vec3::y()).norm() < 1e-15);
    // Normals are the gradient of the signed distance off the edges, in any rotation.
    for shape in all_rotated() {
        for v in shape.points(0.15).unwrap() {
            if shape.fillet_radius().is_none() && shape.feature_distance(v) < 0.05 {
                continue;
            }
            let s = shape.curvature_at(v);
            let h = 1e-6;
            let g = Vec3::from_fn(|a, _| {
                let e = Vec3::ith(a, h);
                (shape.signed_distance(v + e) - shape.signed_distance(v - e)) / (2.0 * h)
            });
            // Central differences are off by O(h/r) where the surface curves.
            assert!((g - s.normal).norm() < 1e-5, "{} at {v:?}", shape.name());
            assert!((s.d1.norm() - 1.0).abs() < 1e-12 && s.d1.dot(&s.normal).abs() < 1e-12);
        }
    }
}

/// The undirected edges of a mesh.
fn edges(mesh: &TriMesh) -> HashSet<(u32, u32)> {
    mesh.triangles()
        .iter()
        .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
        .map(|(a, b)| (a.min(b), a.max(b)))
        .collect()
}

/// Smallest corner angle of a triangle, degrees.
fn smallest_angle(a: Vec3, b: Vec3, c: Vec3) -> f64 {
    let angle = |p: Vec3, q: Vec3, r: Vec3| (q - p).angle(&(r - p)).to_degrees();
    angle(a, b, c).min(angle(b, c, a)).min(angle(c, a, b))
}

#[test]
fn meshes_are_conforming_oriented_on_the_surface_and_of_the_asked_spacing() {
    let spacing = 0.1;
    for shape in all_rotated() {
        let name = shape.name();
        let mesh = shape.mesh(spacing).unwrap();
        let report = *mesh.report();
        assert!(report.is_clean(), "{name}: {report:?}");
        let x = mesh.positions();
        for v in x {
            assert!(
                shape.signed_distance(*v).abs() < 1e-9 * L,
                "{name}: {v:?} off the surface"
            );
        }
        // Boundary only at the patch border (the box: none).
        let border = |v: Vec3| {
            let p = shape.to_local(v);
            match shape.kind() {
                FeatureKind::SharpBox { .. } => false,
                FeatureKind::Via { .. } => (p.x.hypot(p.y) - L).abs() < 1e-9,
                _ => (p.x.abs() - L).abs() < 1e-9 || (p.y.abs() - L).abs() < 1e-9,
            }
        };
        if matches!(shape.kind(), FeatureKind::SharpBox { .. }) {
            assert!(report.is_closed_manifold(), "{name}: {report:?}");
        } else {
            assert!(report.boundary_edges > 0);
            for (i, flags) in mesh.vertex_flags().iter().enumerate() {
                assert_eq!(
                    flags.contains(Quality::BOUNDARY),
                    border(x[i]),
                    "{name}: vertex {i}"
                );
            }
        }
        let mut volume = 0.0;
        for t in mesh.triangles() {
            let [a, b, c] = t.map(|i| x[i as usize]);
            for (p, q) in [(a, b), (b, c), (c, a)] {
                let length = (p - q).norm();
                assert!(
                    (0.3 * spacing..=2.0 * spacing).contains(&length),
                    "{name}: edge {length}"
                );
            }
            assert!(
                smallest_angle(a, b, c) > 20.0,
                "{name}: sliver {a:?} {b:?} {c:?}"
            );
            // Outward: the face normal agrees with the exact normal at the centroid's closest
            // point (the centroid lies inside one face of the shape).
            let normal = (b - a).cross(&(c - a)).normalize();
            let centroid = (a + b + c) / 3.0;
            let exact = shape
                .curvature_at(Shape3::closest_point(&shape, centroid))
                .normal;
            assert!(
                normal.dot(&exact) > 0.9,
                "{name}: face {t:?} points {normal:?}, not {exact:?}"
            );
            volume += a.dot(&b.cross(&c)) / 6.0;
        }
        if let FeatureKind::SharpBox { half_sizes: h } = shape.kind() {
            assert!((volume - 8.0 * h.x * h.y * h.z).abs() < 1e-12, "{volume}");
        }
        assert_eq!(shape.points(spacing).unwrap(), x.to_vec());
    }
}

#[test]
fn sharp_features_are_chains_of_mesh_edges() {
    let spacing = 0.1;
    for shape in all_rotated() {
        let name = shape.name();
        let mesh = shape.mesh(spacing).unwrap();
        let edges = edges(&mesh);
        let x = mesh.positions();
        for feature in shape.features() {
            if let Feature::Fillet { .. } = feature {
                continue;
            }
            let on: Vec<u32> = (0..x.len() as u32)
                .filter(|&i| distance_to(&feature, x[i as usize]) < 1e-9)
                .collect();
            // Every point of the feature is within half a spacing of a vertex on it.
            for p in along(&feature, spacing / 4.0) {
                let nearest = on
                    .iter()
                    .map(|&i| (x[i as usize] - p).norm())
                    .fold(f64::INFINITY, f64::min);
                assert!(
                    nearest <= 0.5 * spacing + 1e-12,
                    "{name}: {feature:?} uncovered at {p:?}"
                );
            }
            // Consecutive vertices along it are joined by mesh edges.
            let key = |i: u32| match feature {
                Feature::Edge { start, end, .. } => (x[i as usize] - start).dot(&(end - start)),
                Feature::Circle { center, axis, .. } => {
                    let (u, v) = tangent_frame(axis);
                    let o = x[i as usize] - center;
                    o.dot(&v).atan2(o.dot(&u))
                }
                _ => 0.0,
            };
            let mut sorted = on.clone();
            sorted.sort_by(|&a, &b| key(a).total_cmp(&key(b)));
            let mut pairs: Vec<(u32, u32)> = sorted.windows(2).map(|w| (w[0], w[1])).collect();
            if let (Feature::Circle { .. }, Some(&first), Some(&last)) =
                (feature, sorted.first(), sorted.last())
            {
                pairs.push((last, first));
            }
            for (a, b) in pairs {
                assert!(
                    edges.contains(&(a.min(b), a.max(b))),
                    "{name}: {feature:?} not an edge chain"
                );
            }
        }
    }
}

#[test]
fn mesh_sizes_are_as_documented() {
    // Trench: 17 + 4 + 6 + 4 + 17 profile segments by 40 along y.
    let m = trench().mesh(0.1).unwrap();
    assert_eq!((m.vertex_count(), m.face_count()), (49 * 41, 2 * 48 * 40));
    // Box: faces of 10×8, 8×6 and 6×10 cells, shared edges welded: 2·(80 + 48 + 60) + 2 quads
    // make 2·188 cells, V = F/2 + 2 for a closed triangulated sphere.
    let m = sharp_box().mesh(0.1).unwrap();
    assert_eq!(m.face_count(), 4 * 188);
    assert_eq!(m.vertex_count(), 2 * 188 + 2);
    // Via: floor 3 rings, wall 5, top 17 (ring at r = 0.3 counted once per profile vertex).
    let m = via().mesh(0.1).unwrap();
    let floor: usize = [0.1f64, 0.2, 0.3]
        .iter()
        .map(|r| ((std::f64::consts::TAU * r / 0.1).ceil() as usize).max(3))
        .sum();
    let wall = 5 * 19;
    let top: usize = (1..=17)
        .map(|k| (std::f64::consts::TAU * (0.3 + 0.1 * k as f64) / 0.1).ceil() as usize)
        .sum();
    assert_eq!(m.vertex_count(), 1 + floor + wall + top);
}

#[test]
fn sparse_level_sets_have_the_right_sign_and_values() {
    for shape in all_rotated() {
        let spacing = 0.1;
        let grid = sparse_grid_from_shape(&shape, spacing, &ShapeGridParams::default()).unwrap();
        assert!(grid.active_count() > 100, "{}", shape.name());
        let dense = grid.to_dense().unwrap();
        let [nx, ny, nz] = dense.dims();
        let origin = dense.origin();
        let mut checked = 0;
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let p = origin + Vec3::new(i as f64, j as f64, k as f64) * spacing;
                    let d = shape.signed_distance(p);
                    let v = dense.value([i, j, k]).unwrap();
                    if d.abs() > 1e-6 {
                        assert_eq!(v < 0.0, d < 0.0, "{} at {p:?}: {v} vs {d}", shape.name());
                        checked += 1;
                    }
                    if d.abs() < 3.0 * spacing {
                        assert!(
                            (v - d).abs() < 1e-6,
                            "{} at {p:?}: {v} vs {d}",
                            shape.name()
                        );
                    }
                }
            }
        }
        assert!(checked > 1000);
    }
}

#[test]
fn invalid_parameters_are_errors() {
    let bad = [0.0, -1.0, f64::NAN, f64::INFINITY, 1e200, 1e-200];
    for b in bad {
        assert!(FeatureShape::trench(b, 0.4, L).is_err());
        assert!(FeatureShape::trench(0.6, b, L).is_err());
        assert!(FeatureShape::trench(0.6, 0.4, b).is_err());
        assert!(FeatureShape::sharp_box(Vec3::new(1.0, b, 1.0)).is_err());
        assert!(FeatureShape::step(b, L).is_err());
        assert!(FeatureShape::step(0.3, b).is_err());
        assert!(FeatureShape::rounded_trench(0.8, 0.5, b, L).is_err());
        assert!(FeatureShape::via(b, 0.5, L).is_err());
        assert!(FeatureShape::via(0.3, b, L).is_err());
        for shape in all() {
            assert!(shape.mesh(b).is_err());
            assert!(shape.points(b).is_err());
        }
    }
    assert!(
        FeatureShape::trench(4.0, 0.4, L).is_err(),
        "as wide as the patch"
    );
    assert!(
        FeatureShape::rounded_trench(0.8, 0.5, 0.26, L).is_err(),
        "2r > depth"
    );
    assert!(
        FeatureShape::rounded_trench(0.8, 1.0, 0.41, L).is_err(),
        "r > w/2"
    );
    assert!(
        FeatureShape::rounded_trench(0.8, 1.0, 0.4, 0.8).is_err(),
        "fillet past the border"
    );
    assert!(
        FeatureShape::rounded_trench(0.8, 0.5, 0.25, L).is_ok(),
        "2r = d: no straight wall"
    );
    assert!(
        FeatureShape::rounded_trench(0.5, 0.5, 0.25, L).is_ok(),
        "r = w/2: no flat floor"
    );
    assert!(
        FeatureShape::via(2.0, 0.5, L).is_err(),
        "as wide as the patch"
    );
    for (axis, degrees) in [
        (Vec3::zeros(), 10.0),
        (Vec3::new(f64::NAN, 0.0, 1.0), 10.0),
        (Vec3::new(f64::INFINITY, 0.0, 1.0), 10.0),
        (Vec3::z(), f64::NAN),
        (Vec3::z(), f64::INFINITY),
    ] {
        let e = trench().rotated(axis, degrees).unwrap_err();
        assert!(matches!(e, Error::InvalidParameter { .. }), "{e}");
    }
    // Too many vertices is refused before anything is allocated.
    for shape in all() {
        let e = shape.mesh(1e-5).unwrap_err();
        assert!(
            matches!(
                e,
                Error::InvalidParameter {
                    name: "spacing",
                    ..
                }
            ),
            "{e}"
        );
    }
}

#[test]
fn degenerate_profiles_still_mesh_cleanly() {
    // 2r = d and r = w/2: the fillets meet, no straight wall or floor remains.
    for shape in [
        FeatureShape::rounded_trench(0.8, 0.5, 0.25, L).unwrap(),
        FeatureShape::rounded_trench(0.5, 0.5, 0.25, L).unwrap(),
    ] {
        let mesh = shape.mesh(0.05).unwrap();
        assert!(mesh.report().is_clean(), "{:?}", mesh.report());
        for v in mesh.positions() {
            assert!(shape.signed_distance(*v).abs() < 1e-9);
        }
    }
}
