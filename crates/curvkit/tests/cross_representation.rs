//! The same analytic surface as a level set, as the mesh marching cubes makes of it and as the
//! points projected from it: the three estimators must agree with the exact mean curvature, and
//! so with each other, within 2% at R = 40 Δx (issue 10; docs/conversions.md).
//!
//! The comparison is the median and the mean over each representation's valid samples of
//! |H − H_exact| relative to the shape's typical |H|, H_exact taken at the sample's closest
//! surface point. Measured (2-core machine, this test's output): medians 0.003–0.007% for the
//! General Formula, 0.14–0.24% for the mesh (auto) on the marching-cubes mesh, 0.06–0.09% for
//! the d = 2 jets (k = 30) on the projected points; means at most 0.33%.

use curvkit::convert::{
    MeshLevelSetParams, ShapeGridParams, level_set_points, marching_cubes, mesh_to_level_set,
    sparse_grid_from_shape,
};
use curvkit::curvature::level_set::{self, LevelSetParams};
use curvkit::curvature::mesh::{self, MeshParams};
use curvkit::curvature::point_cloud::{self, PointCloudCurvatureParams};
use curvkit::shapes::{Ellipsoid, Shape3, Sphere, Torus};
use curvkit::spatial::Neighbourhood;
use curvkit::{CurvatureField, NoProgress, Vec3};

/// Median and mean of |H − H_exact| over the valid samples, relative to `scale` (a typical |H|
/// of the shape).
fn relative_error(field: &CurvatureField, shape: &dyn Shape3, scale: f64) -> (f64, f64, usize) {
    let mut errors: Vec<f64> = (0..field.len())
        .filter(|&i| field.quality[i].is_valid())
        .map(|i| {
            let q = shape.closest_point(field.positions[i]);
            (field.mean[i] - shape.curvature_at(q).mean).abs() / scale
        })
        .collect();
    assert!(errors.len() > 100, "{} valid samples", errors.len());
    errors.sort_by(f64::total_cmp);
    let mean = errors.iter().sum::<f64>() / errors.len() as f64;
    (errors[errors.len() / 2], mean, errors.len())
}

/// The three estimates of one shape, on a grid of spacing `h`.
fn compare(shape: &dyn Shape3, h: f64, scale: f64) {
    let params = ShapeGridParams {
        band_half_width: 4.0,
        ..ShapeGridParams::default()
    };
    let grid = sparse_grid_from_shape(shape, h, &params).unwrap();
    let from_grid = level_set::estimate(&grid, &LevelSetParams::default(), &NoProgress).unwrap();
    let mesh = marching_cubes(&grid).unwrap();
    let from_mesh = mesh::estimate(&mesh, &MeshParams::default(), &NoProgress).unwrap();
    let cloud = level_set_points(&grid).unwrap();
    let jets = PointCloudCurvatureParams {
        neighbourhood: Neighbourhood::Nearest { k: 30 },
        ..PointCloudCurvatureParams::default()
    };
    let from_points = point_cloud::estimate(&cloud, &jets, &NoProgress).unwrap();
    for (what, field) in [
        ("level set", &from_grid),
        ("mesh", &from_mesh),
        ("points", &from_points),
    ] {
        let (median, mean, n) = relative_error(field, shape, scale);
        eprintln!(
            "{} {what}: median {:.3}% mean {:.3}% over {n} samples",
            shape.name(),
            100.0 * median,
            100.0 * mean
        );
        assert!(
            median < 0.02 && mean < 0.02,
            "{} {what}: median error {median}, mean {mean}",
            shape.name()
        );
    }
}

#[test]
fn a_sphere_agrees_across_representations_at_40_voxels_per_radius() {
    let r = 10.0;
    let shape = Sphere::new(Vec3::zeros(), r).unwrap();
    compare(&shape, r / 40.0, 1.0 / r);
}

#[test]
fn a_torus_agrees_across_representations() {
    // tube radius 40 Δx: the smallest radius of curvature the grid resolves
    let shape = Torus::new(20.0, 10.0).unwrap();
    compare(&shape, 10.0 / 40.0, 1.0 / 10.0);
}

#[test]
fn an_ellipsoid_agrees_across_representations() {
    // 40 Δx along the shortest semi-axis; the smallest radius of curvature, c²/a ≈ 5.3 at the
    // ends of the longest, is then 27 Δx
    let shape = Ellipsoid::new(Vec3::new(12.0, 10.0, 8.0)).unwrap();
    compare(&shape, 8.0 / 40.0, 1.0 / 8.0);
}

/// Level set → mesh → level set: marching cubes of a signed-distance sphere, then the mesh's
/// narrow-band signed distance on the same grid, gives back the starting values within 0.05 Δx
/// wherever both bands hold a value (both grids are anchored at the world origin).
#[test]
fn a_level_set_survives_the_round_trip_through_its_mesh() {
    let (r, h) = (10.0, 0.25);
    let shape = Sphere::new(Vec3::new(0.3, -0.2, 0.1), r).unwrap();
    let start = sparse_grid_from_shape(&shape, h, &ShapeGridParams::default()).unwrap();
    let mesh = marching_cubes(&start).unwrap();
    let params = MeshLevelSetParams {
        spacing: Some(h),
        ..MeshLevelSetParams::default()
    };
    let back = mesh_to_level_set(&mesh, &params).unwrap().grid;
    let (mut compared, mut worst) = (0usize, 0.0f64);
    for (index, a) in start.active_points() {
        if let Some(b) = back.probe(index) {
            compared += 1;
            worst = worst.max((a - b).abs());
        }
    }
    eprintln!(
        "round trip: {compared} points, worst |Δφ| = {:.4} Δx",
        worst / h
    );
    assert!(compared > 10_000, "{compared} points compared");
    assert!(worst < 0.05 * h, "worst |Δφ| = {} Δx", worst / h);
}
