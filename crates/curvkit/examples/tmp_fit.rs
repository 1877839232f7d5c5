use curvkit::curvature::mesh::{MeshMethod, MeshParams, estimate};
use curvkit::shapes::mesh::icosphere;
use curvkit::{NoProgress, Vec3};
fn main() {
    let freq: usize = std::env::args().nth(1).unwrap().parse().unwrap();
    let mesh = icosphere(Vec3::zeros(), 1.0, freq).unwrap();
    let fit = MeshParams {
        method: MeshMethod::Fit,
        ..MeshParams::default()
    };
    let n = mesh.vertex_count();
    let reps = (4_000_000 / n).max(1);
    let _ = estimate(&mesh, &fit, &NoProgress).unwrap();
    let t = std::time::Instant::now();
    for _ in 0..reps {
        std::hint::black_box(estimate(&mesh, &fit, &NoProgress).unwrap());
    }
    let dt = t.elapsed().as_secs_f64() / reps as f64;
    println!(
        "freq {freq} n {n}: {:.3} us/vertex, {:.3e} v/s",
        dt * 1e6 / n as f64,
        n as f64 / dt
    );
}
