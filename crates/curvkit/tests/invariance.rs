//! Properties every mesh estimator must have whatever the mesh: its curvatures do not change
//! under a rigid motion (normals and directions turn with it), scale like 1/s (K like 1/s²)
//! under a uniform scaling by s, and follow the vertices under a renumbering of vertices and
//! faces.

use curvkit::curvature::mesh::{MeshMethod, MeshParams, estimate};
use curvkit::shapes::mesh::icosphere;
use curvkit::surface::mesh::TriMesh;
use curvkit::{CurvatureField, NoProgress, Vec3};
use nalgebra::{Rotation3, Unit};
use proptest::prelude::*;

const METHODS: [MeshMethod; 4] = [
    MeshMethod::Auto,
    MeshMethod::Operators,
    MeshMethod::Fit,
    MeshMethod::Tensor,
];

// A small seeded generator, so that every input is regenerated the same way.
use curvkit::shapes::sample::SplitMix64 as Rng;

/// An ellipsoid with semi-axes 1, 0.8 and 0.6 (curvatures that vary over the surface and
/// distinct principal directions almost everywhere), its vertices jittered by up to `jitter`.
fn ellipsoid(jitter: f64, seed: u64) -> TriMesh {
    let (positions, triangles) = icosphere(Vec3::zeros(), 1.0, 6).unwrap().into_parts();
    let mut rng = Rng(seed);
    let mut wiggle = || jitter * (rng.unit() - 0.5);
    let positions = positions
        .iter()
        .map(|p| Vec3::new(p.x + wiggle(), 0.8 * p.y + wiggle(), 0.6 * p.z + wiggle()))
        .collect();
    TriMesh::new(positions, triangles).unwrap()
}

fn run(mesh: &TriMesh, method: MeshMethod) -> CurvatureField {
    let params = MeshParams {
        method,
        ..Default::default()
    };
    estimate(mesh, &params, &NoProgress).unwrap()
}

fn mapped(mesh: &TriMesh, f: impl Fn(Vec3) -> Vec3) -> TriMesh {
    let (positions, triangles) = mesh.clone().into_parts();
    TriMesh::new(positions.into_iter().map(f).collect(), triangles).unwrap()
}

/// `a` and `b` agree to `tolerance` relative to the largest magnitude in `b`.
fn assert_close(a: &[f64], b: &[f64], tolerance: f64, what: &str) {
    let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(
            (x - y).abs() <= tolerance * scale,
            "{what} at {i}: {x} vs {y}"
        );
    }
}

fn assert_same_curvature(got: &CurvatureField, want: &CurvatureField, tolerance: f64, what: &str) {
    assert_eq!(got.quality, want.quality, "{what}: quality");
    assert_close(&got.mean, &want.mean, tolerance, &format!("{what} H"));
    assert_close(
        &got.gaussian,
        &want.gaussian,
        tolerance,
        &format!("{what} K"),
    );
    assert_close(
        &got.principal_first,
        &want.principal_first,
        tolerance,
        &format!("{what} κ1"),
    );
    assert_close(
        &got.principal_second,
        &want.principal_second,
        tolerance,
        &format!("{what} κ2"),
    );
}

/// The principal direction `d` of vertex `i` matches `want` (as an axis: its sign is free)
/// where κ1 and κ2 are distinct enough to define it.
fn same_axis(d: Vec3, want: Vec3) -> bool {
    (d.dot(&want).abs() - 1.0).abs() < 1e-6
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]

    #[test]
    fn rigid_motions_leave_curvature_unchanged(
        axis in (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0),
        angle in -3.1f64..3.1,
        shift in (-100.0f64..100.0, -100.0f64..100.0, -100.0f64..100.0),
        seed: u64,
    ) {
        let axis = Vec3::new(axis.0, axis.1, axis.2);
        prop_assume!(axis.norm() > 0.1);
        let rotation = Rotation3::from_axis_angle(&Unit::new_normalize(axis), angle);
        let shift = Vec3::new(shift.0, shift.1, shift.2);
        let mesh = ellipsoid(0.01, seed);
        let moved = mapped(&mesh, |p| rotation * p + shift);
        for method in METHODS {
            let want = run(&mesh, method);
            let got = run(&moved, method);
            let what = format!("{method:?}");
            assert_same_curvature(&got, &want, 1e-6, &what);
            for i in 0..got.len() {
                let turned = rotation * want.normals[i];
                prop_assert!((got.normals[i] - turned).norm() < 1e-6, "{what} normal {i}");
            }
            if let (Some(g), Some(w)) = (&got.directions, &want.directions) {
                for i in 0..got.len() {
                    let gap = want.principal_first[i] - want.principal_second[i];
                    if gap > 1e-2 * want.principal_first[i].abs() {
                        prop_assert!(same_axis(g.first[i], rotation * w.first[i]), "{what} d1 {i}");
                        prop_assert!(same_axis(g.second[i], rotation * w.second[i]), "{what} d2 {i}");
                    }
                }
            }
        }
    }

    #[test]
    fn uniform_scaling_scales_curvature_inversely(
        log_scale in -2.0f64..2.0,
        seed: u64,
    ) {
        let s = 10f64.powf(log_scale);
        let mesh = ellipsoid(0.01, seed);
        let scaled = mapped(&mesh, |p| p * s);
        for method in METHODS {
            let want = run(&mesh, method);
            let got = run(&scaled, method);
            let times = |v: &[f64], f: f64| v.iter().map(|x| x * f).collect::<Vec<_>>();
            let what = format!("{method:?} at scale {s}");
            prop_assert_eq!(&got.quality, &want.quality);
            assert_close(&times(&got.mean, s), &want.mean, 1e-9, &format!("{what} H·s"));
            assert_close(&times(&got.gaussian, s * s), &want.gaussian, 1e-9, &format!("{what} K·s²"));
            assert_close(&times(&got.principal_first, s), &want.principal_first, 1e-9, &what);
            assert_close(&times(&got.principal_second, s), &want.principal_second, 1e-9, &what);
        }
    }

    #[test]
    fn renumbering_vertices_and_faces_permutes_the_field(seed: u64, turns: u64) {
        let mesh = ellipsoid(0.01, seed);
        let (positions, triangles) = mesh.clone().into_parts();
        let n = positions.len();
        // A random permutation of the vertices (new index of old vertex v: order[v]) and of the
        // faces, each face's corners turned cyclically (its orientation kept).
        let mut rng = Rng(seed ^ 0x9e37);
        let mut order: Vec<usize> = (0..n).collect();
        let mut faces: Vec<[u32; 3]> = triangles.clone();
        for i in (1..n).rev() {
            order.swap(i, (rng.next_u64() % (i as u64 + 1)) as usize);
        }
        for i in (1..faces.len()).rev() {
            faces.swap(i, (rng.next_u64() % (i as u64 + 1)) as usize);
        }
        let mut new_positions = vec![Vec3::zeros(); n];
        for (v, &p) in positions.iter().enumerate() {
            new_positions[order[v]] = p;
        }
        let faces: Vec<[u32; 3]> = faces
            .iter()
            .enumerate()
            .map(|(f, t)| {
                let t = t.map(|v| order[v as usize] as u32);
                let r = ((turns >> (f % 32)) % 3) as usize;
                [t[r], t[(r + 1) % 3], t[(r + 2) % 3]]
            })
            .collect();
        let renumbered = TriMesh::new(new_positions, faces).unwrap();
        for method in METHODS {
            let want = run(&mesh, method);
            let got = run(&renumbered, method);
            let back = |values: &[f64]| (0..n).map(|v| values[order[v]]).collect::<Vec<_>>();
            let what = format!("{method:?}");
            let quality: Vec<_> = (0..n).map(|v| got.quality[order[v]]).collect();
            prop_assert_eq!(&quality, &want.quality);
            assert_close(&back(&got.mean), &want.mean, 1e-9, &format!("{what} H"));
            assert_close(&back(&got.gaussian), &want.gaussian, 1e-9, &format!("{what} K"));
            assert_close(&back(&got.principal_first), &want.principal_first, 1e-9, &what);
            assert_close(&back(&got.principal_second), &want.principal_second, 1e-9, &what);
            for (v, &new) in order.iter().enumerate() {
                prop_assert!((got.normals[new] - want.normals[v]).norm() < 1e-9, "{what} normal {v}");
            }
        }
    }
}
