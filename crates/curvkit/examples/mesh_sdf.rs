//! Mesh → narrow-band signed distance, timed: the curvkit side of
//! `scripts/compare/mesh_sdf_openvdb.py` (until the command line has a `convert` command).
//!
//! ```text
//! cargo run --release -p curvkit --example mesh_sdf -- MESH SPACING BAND OUT_DIR
//! ```
//!
//! `MESH` is a mesh file (`.ply`, `.obj`, `.off`, `.stl`) or `icosphere:F` (unit geodesic
//! sphere of frequency F, 20·F² triangles). Writes to `OUT_DIR`: `vertices.npy` (n × 3),
//! `triangles.npy` (m × 3, as f64), `band.npy` (rows i, j, k, φ for up to 200 000 band points,
//! evenly strided) and `timing.json` (seconds, band points, band points per second: the best of
//! `REPEATS` timed runs, default 3, after one untimed warm-up).

use std::path::{Path, PathBuf};
use std::time::Instant;

use curvkit::convert::{MeshLevelSet, MeshLevelSetParams, mesh_to_level_set};
use curvkit::io::mesh_formats::read_mesh;
use curvkit::io::npy::write_npy;
use curvkit::io::stl::WeldTolerance;
use curvkit::shapes::mesh::icosphere;
use curvkit::surface::mesh::TriMesh;
use curvkit::{Error, Result, Vec3};

/// Band rows written for the comparison.
const SAMPLE: usize = 200_000;

fn load(spec: &str) -> Result<TriMesh> {
    match spec.strip_prefix("icosphere:") {
        Some(f) => {
            let frequency = f
                .parse()
                .map_err(|_| Error::parameter("frequency", format!("not a count: {f}")))?;
            icosphere(Vec3::zeros(), 1.0, frequency)
        }
        None => read_mesh(Path::new(spec), WeldTolerance::Exact)?.into_mesh(),
    }
}

fn number(s: &str, name: &'static str) -> Result<f64> {
    s.parse()
        .map_err(|_| Error::parameter(name, format!("not a number: {s}")))
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [mesh, spacing, band, out] = args.as_slice() else {
        return Err(Error::InvalidInput(
            "usage: mesh_sdf MESH SPACING BAND OUT_DIR".into(),
        ));
    };
    let mesh = load(mesh)?;
    let params = MeshLevelSetParams {
        spacing: Some(number(spacing, "spacing")?),
        band_half_width: number(band, "band")?,
        ..Default::default()
    };
    // one untimed run warms the allocator and the thread pool, as the criterion benchmark does;
    // then the best of REPEATS timed runs (default 3), as the OpenVDB script takes
    mesh_to_level_set(&mesh, &params)?;
    let repeats = std::env::var("REPEATS")
        .ok()
        .and_then(|r| r.parse::<usize>().ok())
        .unwrap_or(3)
        .max(1);
    let (result, mut seconds, mut cpu) = timed(&mesh, &params)?;
    for _ in 1..repeats {
        let (_, run_seconds, run_cpu) = timed(&mesh, &params)?;
        seconds = seconds.min(run_seconds);
        cpu = match (cpu, run_cpu) {
            (Some(best), Some(run)) => Some(best.min(run)),
            (best, run) => run.or(best),
        };
    }
    let points = result.report.band_points;
    println!(
        "{} triangles, spacing {}, band {}: {points} band points in {seconds:.3} s = {:.3e} \
         points/s, {:.2} CPU s ({} tiles, sign {})",
        mesh.face_count(),
        result.report.spacing,
        params.band_half_width,
        points as f64 / seconds,
        cpu.unwrap_or(f64::NAN),
        result.report.tiles,
        result.report.sign.name()
    );
    let out = PathBuf::from(out);
    std::fs::create_dir_all(&out).map_err(|e| Error::io(&out, e))?;
    let vertices: Vec<f64> = mesh
        .positions()
        .iter()
        .flat_map(|p| [p.x, p.y, p.z])
        .collect();
    write_npy(
        &out.join("vertices.npy"),
        &[mesh.vertex_count(), 3],
        &vertices,
    )?;
    let triangles: Vec<f64> = mesh
        .triangles()
        .iter()
        .flat_map(|t| t.map(f64::from))
        .collect();
    write_npy(
        &out.join("triangles.npy"),
        &[mesh.face_count(), 3],
        &triangles,
    )?;
    let rows = band_sample(&result.grid, points.div_ceil(SAMPLE).max(1));
    write_npy(&out.join("band.npy"), &[rows.len() / 4, 4], &rows)?;
    let timing = format!(
        "{{\"seconds\": {seconds}, \"cpu_seconds\": {}, \"band_points\": {points}, \
         \"points_per_second\": {}}}\n",
        cpu.unwrap_or(f64::NAN),
        points as f64 / seconds
    );
    let path = out.join("timing.json");
    std::fs::write(&path, timing).map_err(|e| Error::io(&path, e))
}

/// One conversion, with its wall and CPU seconds.
fn timed(mesh: &TriMesh, params: &MeshLevelSetParams) -> Result<(MeshLevelSet, f64, Option<f64>)> {
    let (start, cpu_start) = (Instant::now(), cpu_seconds());
    let result = mesh_to_level_set(mesh, params)?;
    let seconds = start.elapsed().as_secs_f64();
    let cpu = cpu_seconds().map(|end| end - cpu_start.unwrap_or(end));
    Ok((result, seconds, cpu))
}

/// CPU time of this process so far (all threads, user + system), from `/proc/self/stat` at
/// the usual 100 ticks per second; `None` off Linux. On a shared machine it says more than the
/// wall time.
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    let after_name = &stat[stat.rfind(')')? + 2..];
    let fields: Vec<&str> = after_name.split(' ').collect();
    let ticks = |i: usize| fields.get(i)?.parse::<f64>().ok();
    // utime and stime are fields 14 and 15 of the line, 12 and 13 after the name
    Some((ticks(11)? + ticks(12)?) / 100.0)
}

/// Every `stride`-th band point as rows (i, j, k, φ).
fn band_sample(grid: &curvkit::surface::level_set::SparseGrid3, stride: usize) -> Vec<f64> {
    grid.active_points()
        .step_by(stride)
        .flat_map(|(index, v)| [index[0] as f64, index[1] as f64, index[2] as f64, v])
        .collect()
}
