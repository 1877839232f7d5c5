//! Marching cubes on sparse grids: closed, manifold, outward meshes whose area and volume
//! converge to the analytic values, welded across tiles, crack-free on ambiguous faces.

use std::f64::consts::PI;

use curvkit::convert::{
    MarchingCubesParams, ShapeGridParams, marching_cubes, marching_cubes_with,
    sparse_grid_from_shape,
};
use curvkit::shapes::sample::SplitMix64;
use curvkit::shapes::{Sphere, Torus};
use curvkit::surface::level_set::{BandValue, SparseGrid3};
use curvkit::surface::mesh::TriMesh;
use curvkit::{Error, Vec3};

fn area_and_volume(mesh: &TriMesh) -> (f64, f64) {
    let p = mesh.positions();
    mesh.triangles().iter().fold((0.0, 0.0), |(a, v), t| {
        let [x, y, z] = t.map(|i| p[i as usize]);
        let cross = (y - x).cross(&(z - x));
        (a + cross.norm() / 2.0, v + x.dot(&y.cross(&z)) / 6.0)
    })
}

fn sphere_grid(radius: f64, spacing: f64) -> SparseGrid3 {
    // an off-grid centre, so that no symmetry hides an error
    let sphere = Sphere::new(Vec3::new(0.31, -0.17, 0.23) * spacing, radius).unwrap();
    sparse_grid_from_shape(&sphere, spacing, &ShapeGridParams::default()).unwrap()
}

#[test]
fn sphere_is_closed_outward_and_converges_at_second_order() {
    let radius = 1.0;
    let mut errors = Vec::new();
    for cells_per_radius in [10.0, 20.0, 40.0] {
        let spacing = radius / cells_per_radius;
        let grid = sphere_grid(radius, spacing);
        let mesh = marching_cubes(&grid).unwrap();
        let report = mesh.report();
        assert!(report.is_closed_manifold(), "{report:?}");
        let euler = report.vertices as i64 - report.edges as i64 + report.faces as i64;
        assert_eq!(euler, 2);
        let (area, volume) = area_and_volume(&mesh);
        assert!(volume > 0.0, "outward orientation gives a positive volume");
        let area_error = (area / (4.0 * PI * radius * radius) - 1.0).abs();
        let volume_error = (volume / (4.0 / 3.0 * PI * radius.powi(3)) - 1.0).abs();
        eprintln!(
            "R = {cells_per_radius} Δx: area error {area_error:.2e}, volume error {volume_error:.2e}"
        );
        errors.push((area_error, volume_error));
    }
    let (area, volume) = errors[2];
    assert!(area < 5e-3 && volume < 5e-3, "{errors:?}");
    for k in 0..2 {
        let order_area = (errors[k].0 / errors[k + 1].0).log2();
        let order_volume = (errors[k].1 / errors[k + 1].1).log2();
        eprintln!("orders: area {order_area:.2}, volume {order_volume:.2}");
        assert!(order_area > 1.5 && order_volume > 1.5, "{errors:?}");
    }
}

#[test]
fn torus_has_euler_characteristic_zero() {
    let torus = Torus::new(1.0, 0.35).unwrap();
    let grid = sparse_grid_from_shape(&torus, 0.05, &ShapeGridParams::default()).unwrap();
    let mesh = marching_cubes(&grid).unwrap();
    let r = mesh.report();
    assert!(r.is_closed_manifold(), "{r:?}");
    assert_eq!(r.vertices as i64 - r.edges as i64 + r.faces as i64, 0);
    let (area, volume) = area_and_volume(&mesh);
    let exact_area = 4.0 * PI * PI * 1.0 * 0.35;
    assert!(
        (area / exact_area - 1.0).abs() < 0.01,
        "{area} vs {exact_area}"
    );
    assert!(volume > 0.0);
}

#[test]
fn sphere_across_many_tiles_has_no_crack() {
    let grid = sphere_grid(3.0, 0.07);
    assert!(grid.tile_count() > 500, "{} tiles", grid.tile_count());
    let mesh = marching_cubes(&grid).unwrap();
    assert!(mesh.report().is_closed_manifold(), "{:?}", mesh.report());
}

/// A fully active n³ grid of random values, positive on its outer layer.
fn random_grid(seed: u64, n: i64) -> SparseGrid3 {
    let mut rng = SplitMix64(seed);
    let values: Vec<f64> = (0..n * n * n).map(|_| rng.unit() * 2.0 - 1.0).collect();
    let tiles = (0..8).map(|t| [t & 1, t >> 1 & 1, t >> 2 & 1]).collect();
    SparseGrid3::from_fn(Vec3::zeros(), 1.0, 10.0, tiles, |p| {
        if p.iter().any(|&c| c >= n) {
            return BandValue::Outside;
        }
        let boundary = p.iter().any(|&c| c == 0 || c == n - 1);
        let v = values[(p[0] + n * (p[1] + n * p[2])) as usize];
        BandValue::Active(if boundary { v.abs() + 0.01 } else { v })
    })
    .unwrap()
}

#[test]
fn random_ambiguous_fields_give_closed_manifolds() {
    let mut ambiguous_seen = 0;
    for seed in 0..300 {
        // 10 points per axis: spans two tiles per axis, so faces between tiles are tested too
        let grid = random_grid(seed, 10);
        match marching_cubes(&grid) {
            Ok(mesh) => {
                let r = mesh.report();
                assert!(r.is_closed_manifold(), "seed {seed}: {r:?}");
                let (_, volume) = area_and_volume(&mesh);
                // the negative region is inside: the outward mesh encloses positive volume
                assert!(volume > 0.0, "seed {seed}");
                ambiguous_seen += 1;
            }
            Err(Error::Empty(_)) => {}
            Err(e) => panic!("seed {seed}: {e}"),
        }
    }
    assert!(ambiguous_seen > 250);
}

#[test]
fn iso_value_moves_the_surface() {
    let grid = sphere_grid(1.0, 0.05);
    let params = MarchingCubesParams { iso: 0.05 };
    let surface = marching_cubes_with(&grid, &params).unwrap();
    let (area, _) = area_and_volume(&surface.mesh);
    let exact = 4.0 * PI * 1.05 * 1.05;
    assert!((area / exact - 1.0).abs() < 5e-3, "{area} vs {exact}");
    // φ interpolated to the vertices is the iso value
    let phi = surface.interpolate(|index| grid.probe(index));
    assert!(phi.defined.iter().all(|&d| d));
    let worst = phi
        .values
        .iter()
        .map(|v| (v - 0.05).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-6, "{worst}");
}

#[test]
fn bad_iso_and_empty_surfaces_are_errors() {
    let grid = sphere_grid(1.0, 0.1);
    let nan = MarchingCubesParams { iso: f64::NAN };
    assert!(matches!(
        marching_cubes_with(&grid, &nan),
        Err(Error::InvalidParameter { .. })
    ));
    let far = MarchingCubesParams { iso: 10.0 };
    assert!(matches!(
        marching_cubes_with(&grid, &far),
        Err(Error::Empty(_))
    ));
    // a band one point wide: no cell has all its corners active
    let thin = SparseGrid3::from_fn(Vec3::zeros(), 1.0, 1.0, vec![[0, 0, 0]], |p| {
        if p[0] == 3 {
            BandValue::Active(0.0)
        } else if p[0] < 3 {
            BandValue::Inside
        } else {
            BandValue::Outside
        }
    })
    .unwrap();
    assert!(matches!(marching_cubes(&thin), Err(Error::Empty(_))));
}

#[test]
fn level_set_points_lie_on_the_sphere_with_its_normals() {
    use curvkit::convert::level_set_points;
    let (radius, spacing) = (1.0, 0.05);
    let centre = Vec3::new(0.31, -0.17, 0.23) * spacing;
    let grid = sphere_grid(radius, spacing);
    let cloud = level_set_points(&grid).unwrap();
    let normals = cloud.normals().unwrap();
    assert!(cloud.len() > 1000);
    let (mut worst_distance, mut worst_angle) = (0.0f64, 0.0f64);
    for (p, n) in cloud.points().iter().zip(&normals) {
        let r = p - centre;
        worst_distance = worst_distance.max((r.norm() - radius).abs());
        worst_angle = worst_angle.max(n.angle(&r));
    }
    eprintln!(
        "points: worst distance {:.2e} Δx, worst normal angle {worst_angle:.2e} rad",
        worst_distance / spacing
    );
    // one Newton step on a signed distance: error of order Δx³κ², far below Δx
    assert!(worst_distance < 1e-2 * spacing, "{worst_distance}");
    assert!(worst_angle < 1e-2, "{worst_angle}");
}

#[test]
fn level_set_points_in_2d_lie_on_the_circle() {
    use curvkit::convert::{level_set_points, sparse_grid_from_curve};
    use curvkit::shapes::Circle;
    let circle = Circle::new(curvkit::Vec2::new(0.013, -0.021), 1.0).unwrap();
    let grid = sparse_grid_from_curve(&circle, 0.05, &ShapeGridParams::default()).unwrap();
    let cloud = level_set_points(&grid).unwrap();
    assert_eq!(cloud.dimension(), 2);
    let worst = cloud
        .points()
        .iter()
        .map(|p| ((p.xy() - curvkit::Vec2::new(0.013, -0.021)).norm() - 1.0).abs())
        .fold(0.0, f64::max);
    assert!(worst < 5e-4, "{worst}");
}

#[test]
fn mesh_points_carry_outward_vertex_normals() {
    use curvkit::convert::{SOURCE_VERTEX, mesh_points};
    let mesh = curvkit::shapes::mesh::icosphere(Vec3::zeros(), 2.0, 8).unwrap();
    let cloud = mesh_points(&mesh).unwrap();
    assert_eq!(cloud.len(), mesh.vertex_count());
    let normals = cloud.normals().unwrap();
    for (p, n) in cloud.points().iter().zip(&normals) {
        assert!(n.angle(p) < 0.05, "{p} {n}");
    }
    let source = cloud.field(SOURCE_VERTEX).unwrap();
    assert!(source.iter().enumerate().all(|(i, &v)| v == i as f64));
}

fn length_and_area(lines: &curvkit::convert::Polylines) -> (f64, f64) {
    let mut length = 0.0;
    let mut area = 0.0;
    for line in &lines.lines {
        let v = &line.vertices;
        let n = if line.closed { v.len() } else { v.len() - 1 };
        for k in 0..n {
            let (p, q) = (
                lines.points[v[k] as usize],
                lines.points[v[(k + 1) % v.len()] as usize],
            );
            length += (q - p).norm();
            area += (p.x * q.y - p.y * q.x) / 2.0;
        }
    }
    (length, area)
}

#[test]
fn circle_polyline_is_closed_counter_clockwise_and_converges() {
    use curvkit::convert::{marching_squares, sparse_grid_from_curve};
    use curvkit::shapes::Circle;
    let radius = 1.0;
    let mut errors = Vec::new();
    for cells in [10.0, 20.0, 40.0] {
        let spacing = radius / cells;
        let centre = curvkit::Vec2::new(0.31, -0.17) * spacing;
        let circle = Circle::new(centre, radius).unwrap();
        let grid = sparse_grid_from_curve(&circle, spacing, &ShapeGridParams::default()).unwrap();
        let lines = marching_squares(&grid).unwrap();
        assert_eq!(lines.lines.len(), 1);
        assert!(lines.lines[0].closed);
        let translated = curvkit::convert::Polylines {
            points: lines.points.iter().map(|p| p - centre).collect(),
            lines: lines.lines.clone(),
        };
        let (length, area) = length_and_area(&translated);
        assert!(area > 0.0, "counter-clockwise around the inside");
        let e = (
            (length / (2.0 * PI * radius) - 1.0).abs(),
            (area / (PI * radius * radius) - 1.0).abs(),
        );
        eprintln!(
            "circle R = {cells} Δx: length error {:.2e}, area error {:.2e}",
            e.0, e.1
        );
        errors.push(e);
    }
    for k in 0..2 {
        let orders = (
            (errors[k].0 / errors[k + 1].0).log2(),
            (errors[k].1 / errors[k + 1].1).log2(),
        );
        eprintln!(
            "circle orders: length {:.2}, area {:.2}",
            orders.0, orders.1
        );
        assert!(orders.0 > 1.5 && orders.1 > 1.5, "{errors:?}");
    }
    assert!(errors[2].0 < 1e-3 && errors[2].1 < 1e-3, "{errors:?}");
}

#[test]
fn a_line_in_a_bounded_band_is_one_open_chain_with_the_inside_on_its_left() {
    use curvkit::convert::marching_squares;
    use curvkit::surface::level_set::SparseGrid2;
    let grid = SparseGrid2::from_fn(
        curvkit::Vec2::zeros(),
        1.0,
        5.0,
        vec![[0, 0], [1, 0]],
        |p| BandValue::Active(p[1] as f64 - 3.3 + 0.01 * p[0] as f64),
    )
    .unwrap();
    let lines = marching_squares(&grid).unwrap();
    assert_eq!(lines.lines.len(), 1);
    let line = &lines.lines[0];
    assert!(!line.closed);
    assert_eq!(line.vertices.len(), 16);
    let first = lines.points[line.vertices[0] as usize];
    let last = lines.points[*line.vertices.last().unwrap() as usize];
    // φ < 0 below the line: walking with it on the left runs toward −x
    assert!(first.x > last.x, "{first} → {last}");
}

#[test]
fn saddles_in_random_2d_fields_give_closed_loops() {
    use curvkit::convert::marching_squares;
    use curvkit::surface::level_set::SparseGrid2;
    for seed in 0..200 {
        let mut rng = SplitMix64(seed);
        let n = 12i64;
        let values: Vec<f64> = (0..n * n).map(|_| rng.unit() * 2.0 - 1.0).collect();
        let tiles = vec![[0, 0], [1, 0], [0, 1], [1, 1]];
        let grid = SparseGrid2::from_fn(curvkit::Vec2::zeros(), 1.0, 5.0, tiles, |p| {
            if p.iter().any(|&c| c >= n) {
                return BandValue::Outside;
            }
            let v = values[(p[0] + n * p[1]) as usize];
            let boundary = p.iter().any(|&c| c == 0 || c == n - 1);
            BandValue::Active(if boundary { v.abs() + 0.01 } else { v })
        })
        .unwrap();
        match marching_squares(&grid) {
            Ok(lines) => {
                assert!(
                    lines
                        .lines
                        .iter()
                        .all(|l| l.closed && l.vertices.len() >= 3),
                    "seed {seed}"
                );
            }
            Err(Error::Empty(_)) => {}
            Err(e) => panic!("seed {seed}: {e}"),
        }
    }
}

#[test]
fn level_set_curvature_interpolates_to_the_vertices() {
    use curvkit::curvature::level_set;
    let grid = sphere_grid(1.0, 0.05);
    let field = level_set::estimate(&grid, &Default::default(), &curvkit::NoProgress).unwrap();
    let surface = marching_cubes_with(&grid, &MarchingCubesParams::default()).unwrap();
    let mean = surface.interpolate_field(&field, &field.mean).unwrap();
    assert_eq!(mean.values.len(), surface.mesh.vertex_count());
    let n = mean.values.len();
    let defined = mean.defined.iter().filter(|&&d| d).count();
    let interpolated = (0..n)
        .filter(|&i| mean.defined[i] && !mean.one_sided[i])
        .count();
    eprintln!("curvature at vertices: {defined} of {n} defined, {interpolated} from both ends");
    assert!(defined * 100 >= 99 * n, "{defined} of {n}");
    assert!(interpolated > 0);
    for (i, v) in mean.values.iter().enumerate() {
        if mean.defined[i] {
            assert!((v - 1.0).abs() < 0.02, "H = {v}");
        } else {
            assert_eq!(*v, 0.0);
        }
    }
    // φ is defined at every grid point of the band: every vertex interpolates from both ends
    let phi = surface.interpolate(|index| grid.probe(index));
    assert!(phi.one_sided.iter().all(|&o| !o));
    // a column of the wrong length is an error
    assert!(surface.interpolate_field(&field, &field.mean[1..]).is_err());
}
