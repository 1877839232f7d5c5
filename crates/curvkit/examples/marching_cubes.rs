//! Times marching cubes on a sparse signed-distance sphere and writes the mesh as `.ply`, the
//! curvkit side of scripts/compare/marching_cubes_skimage.py.
//!
//! `cargo run --release -p curvkit --example marching_cubes -- [RADIUS] [SPACING] [OUT.ply]`
//! (defaults 50, 0.25, none). Prints one JSON line: band points, vertices, triangles, seconds
//! (best of 5) and the part of them the mesh's connectivity build takes, band points per second,
//! area and enclosed volume.

use std::time::Instant;

use curvkit::Vec3;
use curvkit::convert::{ShapeGridParams, marching_cubes, sparse_grid_from_shape};
use curvkit::shapes::Sphere;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let radius: f64 = args.first().map_or(Ok(50.0), |a| a.parse())?;
    let spacing: f64 = args.get(1).map_or(Ok(0.25), |a| a.parse())?;
    let sphere = Sphere::new(Vec3::zeros(), radius)?;
    let grid = sparse_grid_from_shape(&sphere, spacing, &ShapeGridParams::default())?;
    let mut best = f64::INFINITY;
    let mut mesh = marching_cubes(&grid)?;
    for _ in 0..5 {
        let start = Instant::now();
        mesh = marching_cubes(&grid)?;
        best = best.min(start.elapsed().as_secs_f64());
    }
    let (positions, triangles) = mesh.clone().into_parts();
    let start = Instant::now();
    let rebuilt = curvkit::surface::mesh::TriMesh::new(positions, triangles)?;
    let connectivity = start.elapsed().as_secs_f64();
    drop(rebuilt);
    let p = mesh.positions();
    let (area, volume) = mesh.triangles().iter().fold((0.0, 0.0), |(a, v), t| {
        let [x, y, z] = t.map(|i| p[i as usize]);
        (
            (y - x).cross(&(z - x)).norm() / 2.0 + a,
            x.dot(&y.cross(&z)) / 6.0 + v,
        )
    });
    if let Some(out) = args.get(2) {
        curvkit::io::write_mesh(std::path::Path::new(out), &mesh)?;
    }
    println!(
        "{{\"band_points\": {}, \"vertices\": {}, \"triangles\": {}, \"seconds\": {best:.5}, \"of_which_connectivity\": {connectivity:.5}, \
         \"band_points_per_second\": {:.4e}, \"area\": {area:.6}, \"volume\": {volume:.6}, \
         \"closed_manifold\": {}}}",
        grid.active_count(),
        mesh.vertex_count(),
        mesh.face_count(),
        grid.active_count() as f64 / best,
        mesh.report().is_closed_manifold()
    );
    Ok(())
}
