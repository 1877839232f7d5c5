//! Mesh curvature on meshes that break the cotangent operators: slivers, re-triangulated and
//! marching-cubes spheres, open patches and noisy vertices. The default method (`Auto`: the
//! operators where the 1-ring is well shaped, the local fit elsewhere) against analytic H and K;
//! bounds are stated per test, a few times what was measured when it was written (noted).

use std::path::Path;

use curvkit::curvature::mesh::{FitNeighbourhood, MeshMethod, MeshParams, estimate};
use curvkit::io::mesh_formats::read_mesh;
use curvkit::io::stl::WeldTolerance;
use curvkit::shapes::mesh::{icosphere, interior_edges, split_edges, torus};
use curvkit::shapes::{Shape3, Sphere, Torus};
use curvkit::surface::mesh::TriMesh;
use curvkit::{CurvatureField, NoProgress, Quality, Vec3};

fn default_estimate(mesh: &TriMesh) -> CurvatureField {
    estimate(mesh, &MeshParams::default(), &NoProgress).unwrap()
}

/// A deterministic pseudo-random sequence (64-bit LCG, high bits).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        self.0 >> 33
    }

    fn unit(&mut self) -> f64 {
        self.next() as f64 / (1u64 << 31) as f64
    }
}

/// The sphere mesh with `count` random edge flips (each keeping the mesh manifold, no edge
/// doubled, and both new faces facing outward): a re-triangulation of the same vertices with
/// irregular valences.
fn flip_edges(mesh: &TriMesh, count: usize, seed: u64) -> TriMesh {
    let p = mesh.positions();
    let outward = |t: [u32; 3]| {
        let [a, b, c] = t.map(|v| p[v as usize]);
        (b - a).cross(&(c - a)).dot(&(a + b + c)) > 0.0
    };
    let mut triangles = mesh.triangles().to_vec();
    let mut rng = Lcg(seed);
    let mut done = 0;
    let mut tries = 0;
    while done < count && tries < 100 * count {
        tries += 1;
        let edges = interior_edges(&triangles);
        let existing: std::collections::BTreeSet<(u32, u32)> =
            edges.iter().map(|(e, _)| *e).collect();
        let ((a, b), [f, g]) = edges[rng.next() as usize % edges.len()];
        let apex = |t: [u32; 3]| *t.iter().find(|&&v| v != a && v != b).unwrap();
        let (c, d) = (apex(triangles[f]), apex(triangles[g]));
        if existing.contains(&(c.min(d), c.max(d))) {
            continue;
        }
        // Keep the winding: face f runs a → b (or b → a) with apex c.
        let f_runs_ab = (0..3).any(|k| triangles[f][k] == a && triangles[f][(k + 1) % 3] == b);
        let (a, b) = if f_runs_ab { (a, b) } else { (b, a) };
        if !(outward([c, a, d]) && outward([d, b, c])) {
            continue;
        }
        triangles[f] = [c, a, d];
        triangles[g] = [d, b, c];
        done += 1;
    }
    TriMesh::new(mesh.positions().to_vec(), triangles).unwrap()
}

/// The smallest face angle of the mesh, degrees.
fn smallest_angle(mesh: &TriMesh) -> f64 {
    let p = mesh.positions();
    mesh.triangles()
        .iter()
        .flat_map(|t| {
            (0..3).map(move |c| {
                let a = p[t[(c + 1) % 3] as usize] - p[t[c] as usize];
                let b = p[t[(c + 2) % 3] as usize] - p[t[c] as usize];
                a.cross(&b).norm().atan2(a.dot(&b)).to_degrees()
            })
        })
        .fold(180.0, f64::min)
}

/// (mean, max) of |value − exact(i)| over the valid vertices; panics if any vertex is invalid.
fn abs_errors(field: &CurvatureField, values: &[f64], exact: impl Fn(usize) -> f64) -> (f64, f64) {
    let mut sum = 0.0;
    let mut max: f64 = 0.0;
    for (i, v) in values.iter().enumerate() {
        assert!(
            field.quality[i].is_valid(),
            "vertex {i}: {:?}",
            field.quality[i]
        );
        let e = (v - exact(i)).abs();
        sum += e;
        max = max.max(e);
    }
    (sum / values.len() as f64, max)
}

fn median(mut values: Vec<f64>) -> f64 {
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

#[test]
fn sliver_sphere_beats_the_quadric_fit() {
    // An icosphere of radius 2 (2,562 vertices) with 669 edges split at 1.7e-4 of their length
    // from one end, the new vertices put back on the sphere: 3,231 vertices, the smallest angle
    // about 0.01°. libigl's quadric fit (principal_curvature) at its best radius: mean |H − 1/R|
    // 0.0022 (issue 14).
    let r = 2.0;
    let ico = icosphere(Vec3::zeros(), r, 16).unwrap();
    let mesh = split_edges(&ico, 669, 1.7e-4, 12345, |p| p * (r / p.norm())).unwrap();
    assert_eq!(mesh.vertex_count(), 3231);
    assert!(smallest_angle(&mesh) < 0.02, "{}", smallest_angle(&mesh));
    let f = default_estimate(&mesh);
    let (mean, max) = abs_errors(&f, &f.mean, |_| 1.0 / r);
    // Measured: mean 3.2e-4, max 8.1e-4; K the same.
    assert!(mean <= 0.0022 / 2.0, "mean |H − 1/R| {mean}");
    assert!(max <= 10.0 * mean, "max {max} against mean {mean}");
    let (k_mean, k_max) = abs_errors(&f, &f.gaussian, |_| 1.0 / (r * r));
    assert!(k_mean < 1e-3 && k_max < 3e-3, "K: {k_mean} {k_max}");
    // The plain operators on the same mesh: the slivers' vertices are far off.
    let operators = MeshParams {
        method: MeshMethod::Operators,
        ..MeshParams::default()
    };
    let o = estimate(&mesh, &operators, &NoProgress).unwrap();
    let (_, o_max) = abs_errors(&o, &o.mean, |_| 1.0 / r);
    assert!(o_max > 0.2, "{o_max}");
}

#[test]
fn sliver_torus_and_flipped_sphere_are_within_bounds() {
    let shape = Torus::new(2.0, 0.5).unwrap();
    let base = torus(2.0, 0.5, 192, 64).unwrap();
    let mesh = split_edges(&base, 6000, 2e-4, 7, |p| shape.closest_point(p)).unwrap();
    assert!(smallest_angle(&mesh) < 0.02);
    let f = default_estimate(&mesh);
    let exact: Vec<_> = mesh
        .positions()
        .iter()
        .map(|&p| shape.curvature_at(p))
        .collect();
    let (h_mean, h_max) = abs_errors(&f, &f.mean, |i| exact[i].mean);
    let (k_mean, k_max) = abs_errors(&f, &f.gaussian, |i| exact[i].gaussian);
    // |H| ≤ 1.33, |K| ≤ 0.67 on this torus. Measured: H 1.6e-3 / 6.2e-3, K 1.6e-3 / 7.2e-3.
    assert!(h_mean < 4e-3 && h_max < 1.5e-2, "H: {h_mean} {h_max}");
    assert!(k_mean < 4e-3 && k_max < 1.5e-2, "K: {k_mean} {k_max}");

    // A re-triangulated sphere: 1,500 random edge flips of a 2,562-vertex icosphere.
    let r = 2.0;
    let flipped = flip_edges(&icosphere(Vec3::zeros(), r, 16).unwrap(), 1500, 3);
    assert!(flipped.report().is_closed_manifold());
    let f = default_estimate(&flipped);
    let (h_mean, h_max) = abs_errors(&f, &f.mean, |_| 1.0 / r);
    let (k_mean, k_max) = abs_errors(&f, &f.gaussian, |_| 1.0 / (r * r));
    // H = 0.5, K = 0.25. Measured: H 1.4e-3 / 2.9e-2, K 1.4e-3 / 2.9e-2.
    assert!(h_mean < 3e-3 && h_max < 6e-2, "H: {h_mean} {h_max}");
    assert!(k_mean < 3e-3 && k_max < 6e-2, "K: {k_mean} {k_max}");
}

#[test]
fn marching_cubes_sphere_from_viennals_is_within_its_bounds() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/viennals/sphere_r10_dx025_surface.ply");
    let mesh = read_mesh(&path, WeldTolerance::Exact)
        .unwrap()
        .into_mesh()
        .unwrap();
    assert_eq!(mesh.vertex_count(), 29_670);
    let f = default_estimate(&mesh);
    let r = 10.0;
    let relative: Vec<f64> = f.mean.iter().map(|h| (h * r - 1.0).abs()).collect();
    let max = relative.iter().fold(0.0f64, |a, &b| a.max(b));
    let mid = median(relative);
    // Measured: median 0.27%, max 1.57%; libigl's quadric fit at radius 5: 0.89%, 2.6%; the
    // cotangent operators (curvkit's and libigl's): median 27%.
    assert!(mid <= 0.008, "median relative error of H {mid}");
    assert!(max <= 0.025, "max relative error of H {max}");
    // Every vertex takes the fit: the mesh is irregularly sampled throughout.
    assert!(f.quality.iter().all(|q| q.contains(Quality::FITTED)));
}

#[test]
fn well_shaped_meshes_keep_the_operators_values() {
    // The values of the operators as they were (clamped at 1°, which touched no vertex here).
    let previous = MeshParams {
        method: MeshMethod::Operators,
        min_angle_degrees: Some(1.0),
        ..MeshParams::default()
    };
    let bunny_path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/data/bunny.ply");
    let bunny = read_mesh(&bunny_path, WeldTolerance::Exact)
        .unwrap()
        .into_mesh()
        .unwrap();
    for (name, mesh) in [
        ("icosphere", icosphere(Vec3::zeros(), 1.0, 32).unwrap()),
        ("bunny", bunny),
    ] {
        let auto = default_estimate(&mesh);
        let old = estimate(&mesh, &previous, &NoProgress).unwrap();
        let mut compared = 0;
        for i in 0..mesh.vertex_count() {
            if old.quality[i].contains(Quality::ILL_CONDITIONED)
                || mesh.vertex_flags()[i].contains(Quality::BOUNDARY)
            {
                continue;
            }
            assert!(!auto.quality[i].contains(Quality::FITTED), "{name} {i}");
            for (a, b) in [
                (auto.mean[i], old.mean[i]),
                (auto.gaussian[i], old.gaussian[i]),
            ] {
                assert!(
                    (a - b).abs() <= 1e-12 * b.abs().max(1.0),
                    "{name} {i}: {a} {b}"
                );
            }
            compared += 1;
        }
        assert!(
            compared > mesh.vertex_count() * 9 / 10,
            "{name}: {compared}"
        );
    }
}

/// A flat grid of `n × n` squares of side `h` in the plane z = 0, each split into two triangles;
/// interior vertices moved in the plane by up to `jitter · h`.
fn plane_grid(n: usize, h: f64, jitter: f64, seed: u64) -> TriMesh {
    let mut rng = Lcg(seed);
    let mut positions = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let interior = i > 0 && j > 0 && i < n && j < n;
            let (dx, dy) = if interior {
                (jitter * (rng.unit() - 0.5), jitter * (rng.unit() - 0.5))
            } else {
                (0.0, 0.0)
            };
            positions.push(Vec3::new((i as f64 + dx) * h, (j as f64 + dy) * h, 0.0));
        }
    }
    let id = |i: usize, j: usize| (j * (n + 1) + i) as u32;
    let mut triangles = Vec::new();
    for j in 0..n {
        for i in 0..n {
            triangles.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            triangles.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    TriMesh::new(positions, triangles).unwrap()
}

fn assert_flat(name: &str, mesh: &TriMesh, field: &CurvatureField) {
    let mut edges: Vec<f64> = mesh
        .triangles()
        .iter()
        .flat_map(|t| (0..3).map(move |c| (t[c], t[(c + 1) % 3])))
        .map(|(a, b)| (mesh.positions()[a as usize] - mesh.positions()[b as usize]).norm())
        .collect();
    edges.sort_by(f64::total_cmp);
    let l = edges[edges.len() / 2];
    for i in 0..mesh.vertex_count() {
        assert!(
            field.quality[i].is_valid(),
            "{name} {i}: {:?}",
            field.quality[i]
        );
        assert!(
            field.mean[i].abs() * l < 1e-9,
            "{name} {i}: H {}",
            field.mean[i]
        );
        assert!(
            field.gaussian[i].abs() * l * l < 1e-9,
            "{name} {i}: K {}",
            field.gaussian[i]
        );
    }
}

#[test]
fn open_planes_are_flat_at_every_vertex_boundary_included() {
    let regular = plane_grid(20, 0.05, 0.0, 1);
    let irregular = plane_grid(20, 0.05, 0.6, 2);
    let slivers = split_edges(&regular, 150, 1.7e-4, 5, |p| p).unwrap();
    assert!(smallest_angle(&slivers) < 0.02);
    for (name, mesh) in [
        ("regular", &regular),
        ("irregular", &irregular),
        ("slivers", &slivers),
    ] {
        let f = default_estimate(mesh);
        assert_flat(name, mesh, &f);
        assert!(
            (0..mesh.vertex_count())
                .filter(|&i| mesh.vertex_flags()[i].contains(Quality::BOUNDARY))
                .all(|i| f.quality[i].contains(Quality::FITTED | Quality::BOUNDARY)),
            "{name}"
        );
        // The operators alone, unclamped, are exact on a plane too (linear precision).
        let operators = MeshParams {
            method: MeshMethod::Operators,
            ..MeshParams::default()
        };
        assert_flat(
            name,
            mesh,
            &estimate(mesh, &operators, &NoProgress).unwrap(),
        );
    }
}

#[test]
fn hemisphere_rim_is_as_accurate_as_its_interior() {
    let r = 2.0;
    let sphere = icosphere(Vec3::zeros(), r, 24).unwrap();
    let upper: Vec<[u32; 3]> = sphere
        .triangles()
        .iter()
        .filter(|t| {
            t.iter()
                .map(|&v| sphere.positions()[v as usize].z)
                .sum::<f64>()
                > 0.0
        })
        .copied()
        .collect();
    let mesh = TriMesh::new(sphere.positions().to_vec(), upper).unwrap();
    let f = default_estimate(&mesh);
    let (mut rim, mut interior) = (0.0f64, 0.0f64);
    for i in 0..mesh.vertex_count() {
        if mesh.faces_of(i).is_empty() {
            continue;
        }
        let e = (f.mean[i] * r - 1.0)
            .abs()
            .max((f.gaussian[i] * r * r - 1.0).abs());
        if mesh.vertex_flags()[i].contains(Quality::BOUNDARY) {
            rim = rim.max(e);
        } else {
            interior = interior.max(e);
        }
    }
    // One bound for both. Measured: rim 8.0e-4, interior 6.3e-4 (relative).
    assert!(
        rim < 1e-2 && interior < 1e-2,
        "rim {rim}, interior {interior}"
    );
}

#[test]
fn wider_fits_trade_resolution_for_noise() {
    // A 10,242-vertex unit sphere with every vertex moved along its radius by up to ±0.1% of the
    // radius (a thirtieth of the edge length, but a fifth of a 1-ring's height): the fit's error
    // falls as its neighbourhood grows.
    let mesh = icosphere(Vec3::zeros(), 1.0, 32).unwrap();
    let mut rng = Lcg(11);
    let noisy: Vec<Vec3> = mesh
        .positions()
        .iter()
        .map(|&p| p * (1.0 + 2e-3 * (rng.unit() - 0.5)))
        .collect();
    let mesh = TriMesh::new(noisy, mesh.triangles().to_vec()).unwrap();
    let sphere = Sphere::new(Vec3::zeros(), 1.0).unwrap();
    let mut previous = f64::INFINITY;
    for rings in [2, 4, 6] {
        let params = MeshParams {
            method: MeshMethod::Fit,
            fit_neighbourhood: FitNeighbourhood::Rings(rings),
            ..MeshParams::default()
        };
        let f = estimate(&mesh, &params, &NoProgress).unwrap();
        let (mean, _) = abs_errors(&f, &f.mean, |i| {
            sphere
                .curvature_at(sphere.closest_point(mesh.positions()[i]))
                .mean
        });
        assert!(mean < previous, "{rings} rings: {mean} after {previous}");
        previous = mean;
    }
    // Measured: 0.34, 0.019, 0.013 at 2, 4, 6 rings.
    assert!(previous < 0.02, "{previous}");
}

#[test]
fn fit_gives_principal_directions_of_the_torus() {
    let shape = Torus::new(2.0, 0.5).unwrap();
    let mesh = torus(2.0, 0.5, 128, 48).unwrap();
    let params = MeshParams {
        method: MeshMethod::Fit,
        ..MeshParams::default()
    };
    let f = estimate(&mesh, &params, &NoProgress).unwrap();
    let dirs = f.directions.as_ref().unwrap();
    let mut worst_k: f64 = 0.0;
    let mut worst_dir: f64 = 0.0;
    for (i, &p) in mesh.positions().iter().enumerate() {
        let exact = shape.curvature_at(p);
        worst_k = worst_k
            .max((f.principal_first[i] - exact.k1).abs())
            .max((f.principal_second[i] - exact.k2).abs());
        // κ1 = 2 around the tube, κ2 = cos θ/(R + r cos θ) around the axis: distinct everywhere.
        worst_dir = worst_dir.max(1.0 - dirs.first[i].dot(&exact.d1).abs());
        assert!(dirs.first[i].dot(&f.normals[i]).abs() < 1e-9);
    }
    // Measured: 1.2e-2 (κ1 = 2: 0.6%) and 6.7e-6.
    assert!(worst_k < 2.5e-2, "{worst_k}");
    assert!(worst_dir < 1e-4, "{worst_dir}");
}
