//! The mesh arm of `curvkit curvature`: triangle meshes from `.ply`, `.obj`, `.stl` and `.off`,
//! by the discrete operators (Meyer et al. 2003, the default) or the curvature tensor
//! (Rusinkiewicz 2004, with principal directions).

use std::time::Instant;

use clap::Args;
use curvkit::Progress;
use curvkit::curvature::mesh::{MeshMethod, MeshParams, estimate};
use curvkit::io::Format;
use curvkit::io::mesh_formats::read_mesh;
use curvkit::io::stl::WeldTolerance;
use curvkit::surface::mesh::TriMesh;

use super::{CurvatureArgs, Method, Outcome};
use crate::failure::{Failure, ForFile};
use crate::progress::BarProgress;

/// Triangle-mesh options.
#[derive(Debug, Clone, Args)]
pub struct MeshArgs {
    /// Meshes, --method tensor: neighbourhood in edge rings (1 = the faces around each vertex;
    /// 2–4 average over wider rings, smoother but blurrier).
    #[arg(
        long,
        value_name = "N",
        default_value_t = 1,
        help_heading = "Mesh options",
        value_parser = clap::value_parser!(u64).range(1..=4)
    )]
    pub rings: u64,
    /// Meshes, --method operators: smallest angle in degrees whose cotangent enters the
    /// Laplacian unclamped (slivers below it are clamped and flagged ill-conditioned).
    #[arg(
        long,
        value_name = "DEG",
        default_value_t = 1.0,
        help_heading = "Mesh options"
    )]
    pub min_angle: f64,
    /// Meshes: also write the integrated measures per vertex — VertexArea (mixed area),
    /// IntegratedMeanCurvature (H·A) and IntegratedGaussianCurvature (K·A, the angle deficit;
    /// operators only). MeanCurvature and GaussianCurvature are always per unit area.
    #[arg(long, help_heading = "Mesh options")]
    pub integrated: bool,
    /// Meshes, .stl: merge corners closer than this fraction of the bounding-box diagonal into
    /// one vertex (0 = only identical coordinates).
    #[arg(
        long,
        value_name = "FRACTION",
        default_value_t = 1e-7,
        help_heading = "Mesh options"
    )]
    pub weld_tolerance: f64,
}

pub fn run(
    args: &CurvatureArgs,
    format: &Format,
    progress: &BarProgress,
) -> Result<Outcome, Failure> {
    let method = match args.method {
        None | Some(Method::Operators) => MeshMethod::Operators,
        Some(Method::Tensor) => MeshMethod::Tensor,
        Some(other) => {
            return Err(Failure::usage(format!(
                "--method {} is a level-set method; triangle meshes take `operators` (default) or \
                 `tensor`",
                clap::ValueEnum::to_possible_value(&other)
                    .map(|v| v.get_name().to_string())
                    .unwrap_or_default()
            )));
        }
    };
    let m = &args.mesh;
    if !(m.min_angle.is_finite() && m.min_angle > 0.0 && m.min_angle <= 45.0) {
        return Err(Failure::usage("--min-angle must be in (0, 45] degrees"));
    }
    if !(m.weld_tolerance.is_finite() && m.weld_tolerance >= 0.0) {
        return Err(Failure::usage(
            "--weld-tolerance must be a finite fraction ≥ 0",
        ));
    }
    let weld = if m.weld_tolerance == 0.0 {
        WeldTolerance::Exact
    } else {
        WeldTolerance::Relative(m.weld_tolerance)
    };
    let path = &args.input;
    let start = Instant::now();
    progress.spinner("reading");
    let data = read_mesh(path, weld).for_file(path)?;
    let polygons = data.triangulated_polygons;
    let corners = data.stl_corners;
    progress.finish();
    let read_time = start.elapsed();
    let start = Instant::now();
    progress.spinner("connectivity");
    let mesh = TriMesh::new(data.positions, data.faces).for_file(path)?;
    progress.finish();
    let connectivity_time = start.elapsed();
    let start = Instant::now();
    let params = MeshParams {
        method,
        min_angle_degrees: m.min_angle,
        rings: m.rings as usize,
        integrated_measures: m.integrated,
    };
    let field = estimate(&mesh, &params, progress).for_file(path)?;
    let estimate_time = start.elapsed();
    let r = mesh.report();
    let mut input = format!(
        "{} ({} mesh: {} vertices, {} triangles",
        path.display(),
        format.name,
        r.vertices,
        r.faces
    );
    if corners > 0 {
        input.push_str(&format!(", welded from {corners} corners"));
    }
    if polygons > 0 {
        input.push_str(&format!(", {polygons} polygons fan-triangulated"));
    }
    for (count, what) in [
        (r.boundary_vertices, "boundary vertices"),
        (r.non_manifold_vertices, "non-manifold vertices"),
        (r.inconsistent_edges, "inconsistently oriented edges"),
        (r.isolated_vertices, "isolated vertices"),
        (r.duplicate_faces, "duplicate faces"),
        (r.degenerate_faces, "degenerate faces"),
    ] {
        if count > 0 {
            input.push_str(&format!(", {count} {what}"));
        }
    }
    input.push(')');
    Ok(Outcome {
        field,
        input,
        timings: vec![
            ("read", read_time),
            ("connectivity", connectivity_time),
            ("estimate", estimate_time),
        ],
    })
}
