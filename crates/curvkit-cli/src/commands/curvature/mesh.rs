//! The mesh arm of `curvkit curvature`: triangle meshes from `.ply`, `.obj`, `.stl` and `.off`,
//! by the discrete operators (Meyer et al. 2003) where the mesh is well shaped and the local fit
//! elsewhere (the default), the operators, the fit or the curvature tensor (Rusinkiewicz 2004)
//! alone.

use std::path::Path;
use std::time::{Duration, Instant};

use clap::Args;
use curvkit::Progress;
use curvkit::curvature::mesh::{FitNeighbourhood, MeshMethod, MeshParams, estimate};
use curvkit::io::Format;
use curvkit::io::stl::WeldTolerance;
use curvkit::surface::mesh::TriMesh;

use super::{CurvatureArgs, Method, Outcome};
use crate::failure::{Failure, ForFile};
use crate::progress::BarProgress;

/// The point-cloud options that meshes take too, for their fitted vertices.
pub const FIT_OPTIONS: [&str; 2] = ["radius", "degree"];

/// How a mesh file is read into a mesh: the options of every command that reads one.
#[derive(Debug, Clone, Args)]
pub struct MeshInputArgs {
    /// Meshes: keep the faces' winding as given instead of reorienting them consistently
    /// (each closed part outward, each open part as most of its faces).
    #[arg(long, help_heading = "Mesh options")]
    pub keep_orientation: bool,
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

/// Triangle-mesh options.
#[derive(Debug, Clone, Args)]
pub struct MeshArgs {
    /// Meshes: neighbourhood in edge rings. --method tensor: the rings the tensor averages over
    /// (1–4, default 1). Fitted vertices (fit, auto, boundaries): the rings the fit takes (1–8;
    /// default: rings until at least 60 vertices, four on a regular mesh). More rings average
    /// out scan noise at the cost of resolution.
    #[arg(
        long,
        value_name = "N",
        help_heading = "Mesh options",
        value_parser = clap::value_parser!(u64).range(1..=8)
    )]
    pub rings: Option<u64>,
    /// Meshes, operators: clamp cotangents to ±cot(DEG) and flag the clamped vertices
    /// ill-conditioned. Off by default: a clamp breaks the operator's exactness on planes and
    /// smooth patches.
    #[arg(long, value_name = "DEG", help_heading = "Mesh options")]
    pub min_angle: Option<f64>,
    /// Meshes: also write the integrated measures per vertex — VertexArea (mixed area),
    /// IntegratedMeanCurvature (H·A) and IntegratedGaussianCurvature (K·A; the angle deficit
    /// at the operators' vertices). MeanCurvature and GaussianCurvature are always per unit
    /// area.
    #[arg(long, help_heading = "Mesh options")]
    pub integrated: bool,
    #[command(flatten)]
    pub input: MeshInputArgs,
}

pub fn run(
    args: &CurvatureArgs,
    format: &Format,
    progress: &BarProgress,
) -> Result<Outcome, Failure> {
    let params = mesh_params(args)?;
    let (mesh, input, mut timings) = read(&args.input, format, &args.mesh.input, progress)?;
    let start = Instant::now();
    let field = estimate(&mesh, &params, progress).for_file(&args.input)?;
    timings.push(("estimate", start.elapsed()));
    Ok(Outcome {
        field,
        input,
        timings,
    })
}

/// Curvature of a mesh made from the input by a conversion (`--as mesh`), with the mesh
/// options of the command line.
pub fn estimate_converted(
    args: &CurvatureArgs,
    mesh: &TriMesh,
    progress: &BarProgress,
) -> Result<curvkit::CurvatureField, Failure> {
    let params = mesh_params(args)?;
    estimate(mesh, &params, progress).for_file(&args.input)
}

/// Named stages of a run and their times, as the summary prints them.
pub type Timings = Vec<(&'static str, Duration)>;

/// Reads the input mesh and builds its connectivity, reoriented unless `--keep-orientation`:
/// the mesh, its one-line description for the summary, and the timed stages.
pub fn read(
    path: &Path,
    format: &Format,
    m: &MeshInputArgs,
    progress: &BarProgress,
) -> Result<(TriMesh, String, Timings), Failure> {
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
    let start = Instant::now();
    progress.spinner("reading");
    let read = format
        .reader
        .and_then(|r| r.mesh())
        .ok_or_else(|| Failure::file(path, format!("{} holds no mesh", format.name)))?;
    let data = read(path, weld).for_file(path)?;
    let polygons = data.triangulated_polygons;
    let corners = data.stl_corners;
    progress.finish();
    let read_time = start.elapsed();
    let start = Instant::now();
    progress.spinner("connectivity");
    let mesh = TriMesh::new(data.positions, data.faces).for_file(path)?;
    let (mesh, orientation) = if m.keep_orientation {
        (mesh, None)
    } else {
        let (mesh, report) = mesh.orient_consistently().for_file(path)?;
        (mesh, Some(report))
    };
    progress.finish();
    let connectivity_time = start.elapsed();
    let mut input = describe(path, format.name, &mesh);
    input.pop();
    if corners > 0 {
        input.push_str(&format!(", welded from {corners} corners"));
    }
    if polygons > 0 {
        input.push_str(&format!(", {polygons} polygons fan-triangulated"));
    }
    if let Some(o) = &orientation {
        if o.faces_flipped > 0 {
            input.push_str(&format!(", {} faces reoriented", o.faces_flipped));
        }
        for c in &o.non_orientable {
            input.push_str(&format!(
                ", warning: non-orientable part of {} faces from face {} (left as given)",
                c.faces, c.first_face
            ));
        }
    }
    input.push(')');
    Ok((
        mesh,
        input,
        vec![("read", read_time), ("connectivity", connectivity_time)],
    ))
}

/// A one-line description of a mesh for summaries: its size and what is unusual about it.
pub fn describe(path: &Path, kind: &str, mesh: &TriMesh) -> String {
    let r = mesh.report();
    let mut input = format!(
        "{} ({kind} mesh: {} vertices, {} triangles",
        path.display(),
        r.vertices,
        r.faces
    );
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
    input
}

/// The estimator's parameters from the options, refusing those that do not fit the method.
fn mesh_params(args: &CurvatureArgs) -> Result<MeshParams, Failure> {
    let method = match args.method {
        None | Some(Method::Auto) => MeshMethod::Auto,
        Some(Method::Operators) => MeshMethod::Operators,
        Some(Method::Fit) => MeshMethod::Fit,
        Some(Method::Tensor) => MeshMethod::Tensor,
        Some(other) => {
            return Err(Failure::usage(format!(
                "--method {} is a level-set method; triangle meshes take `auto` (default), \
                 `operators`, `fit` or `tensor`",
                clap::ValueEnum::to_possible_value(&other)
                    .map(|v| v.get_name().to_string())
                    .unwrap_or_default()
            )));
        }
    };
    let m = &args.mesh;
    let given = |id: &str| args.given.iter().any(|g| g == id);
    if let Some(a) = m.min_angle {
        if !(a.is_finite() && a > 0.0 && a <= 45.0) {
            return Err(Failure::usage("--min-angle must be in (0, 45] degrees"));
        }
        if matches!(method, MeshMethod::Fit | MeshMethod::Tensor) {
            return Err(Failure::usage(
                "--min-angle clamps the operators' cotangents; --method fit and tensor use none",
            ));
        }
    }
    let radius = args.point_cloud.radius;
    if let Some(r) = radius {
        if !(r.is_finite() && r > 0.0) {
            return Err(Failure::usage("--radius must be a positive distance"));
        }
        if method == MeshMethod::Tensor {
            return Err(Failure::usage(
                "--radius sets the fit's neighbourhood; --method tensor takes --rings",
            ));
        }
        if m.rings.is_some() {
            return Err(Failure::usage(
                "give the fit's neighbourhood as --rings or --radius",
            ));
        }
    }
    let degree = given("degree").then_some(args.point_cloud.degree);
    if let Some(d) = degree {
        if !(2..=4).contains(&d) {
            return Err(Failure::usage("--degree must be 2, 3 or 4"));
        }
        if method == MeshMethod::Tensor {
            return Err(Failure::usage(
                "--degree is the fit's; --method tensor fits no jet",
            ));
        }
    }
    let rings = m.rings.map(|r| r as usize);
    if method == MeshMethod::Tensor && rings.is_some_and(|r| r > 4) {
        return Err(Failure::usage("--method tensor takes --rings 1 to 4"));
    }
    let fit_neighbourhood = match (rings, radius) {
        (_, Some(r)) => FitNeighbourhood::Radius(r),
        (Some(r), None) if method != MeshMethod::Tensor => FitNeighbourhood::Rings(r),
        _ => FitNeighbourhood::Default,
    };
    Ok(MeshParams {
        method,
        min_angle_degrees: m.min_angle,
        rings: if method == MeshMethod::Tensor {
            rings.unwrap_or(1)
        } else {
            1
        },
        fit_neighbourhood,
        degree,
        integrated_measures: m.integrated,
    })
}
