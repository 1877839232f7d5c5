use curvkit::Vec3;
use curvkit::convert::{MeshDistance, MeshLevelSetParams, SignPolicy, mesh_to_level_set};
use curvkit::shapes::mesh::icosphere;
use std::time::Instant;
fn main() {
    let mesh = icosphere(Vec3::zeros(), 1.0, 100).unwrap();
    let t = Instant::now();
    let d = MeshDistance::new(&mesh, SignPolicy::RequireClosed).unwrap();
    println!("prepare {:.3}", t.elapsed().as_secs_f64());
    let t = Instant::now();
    let mut s = 0.0;
    for i in 0..200000 {
        let x = i as f64 / 200000.0;
        s += d.distance(Vec3::new(x, 0.3, 0.5)).unwrap();
    }
    println!("200k nearest {:.3} {s}", t.elapsed().as_secs_f64());
    for w in [3.0, 1.5] {
        let p = MeshLevelSetParams {
            spacing: Some(0.0087),
            band_half_width: w,
            ..Default::default()
        };
        let t = Instant::now();
        let r = mesh_to_level_set(&mesh, &p).unwrap();
        println!(
            "w {w} total {:.3} {:?}",
            t.elapsed().as_secs_f64(),
            r.report
        );
    }
}
