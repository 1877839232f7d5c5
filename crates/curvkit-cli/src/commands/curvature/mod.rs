//! `curvkit curvature`: curvature of a surface file, written as a VTK PolyData file.
//!
//! The input's representation follows its extension ([`InputKind::detect`]); each
//! representation has its own module (an "arm") that reads the file and runs its estimator,
//! returning an [`Outcome`]. Writing and the summary are shared. To add a representation: add a
//! variant to [`InputKind`] with its extensions, a module with a `run` returning [`Outcome`], a
//! match arm in [`run`], and its options as a flattened `Args` struct in [`CurvatureArgs`].

mod level_set;
mod mesh;
pub mod point_cloud;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use clap::{Args, Command, ValueEnum};
use curvkit::{CurvatureField, Progress};

use crate::failure::Failure;
use crate::output::{self, VtkArgs};
use crate::progress::BarProgress;
use crate::summary::Summary;

#[derive(Debug, Args)]
pub struct CurvatureArgs {
    /// Input surface: a level-set grid (.vti VTK ImageData, .npy NumPy array), a triangle
    /// mesh (.ply, .obj, .stl, .off) or a point cloud (.xyz, .txt, .asc, .csv, .pts text; .ply
    /// vertices with --points).
    #[arg(value_name = "INPUT")]
    pub input: PathBuf,
    /// Output file (.vtp VTK PolyData: one point per surface sample with every curvature field
    /// as point data, and the triangles for mesh input; or .ply: vertices with the curvature
    /// fields as vertex properties, and the triangles for mesh input).
    #[arg(short, long, value_name = "FILE")]
    pub output: PathBuf,
    /// Curvature estimator [default: general for level sets, operators for meshes].
    #[arg(long, value_enum, value_name = "METHOD")]
    pub method: Option<Method>,
    #[command(flatten)]
    pub level_set: level_set::LevelSetArgs,
    #[command(flatten)]
    pub mesh: mesh::MeshArgs,
    #[command(flatten)]
    pub point_cloud: point_cloud::PointCloudArgs,
    #[command(flatten)]
    pub vtk: VtkArgs,
    /// Ids of the options typed on the command line (filled in by `main` from clap's matches),
    /// to refuse those of another representation rather than ignore them.
    #[arg(skip)]
    pub given: Vec<String>,
}

/// The estimators `--method` selects; each applies to the representations its doc names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum Method {
    /// Level sets: General Formula (eqs. 3.18, 3.22), any level-set function.
    #[default]
    General,
    /// Level sets: Shape Operator, H = tr(Hess φ)/2 (eq. 3.23); right only on signed-distance
    /// level sets.
    ShapeOperator,
    /// Level sets: Variation of Normal (eqs. 3.24–3.27), H from the change of the normal between
    /// half-points.
    VariationOfNormal,
    /// Meshes: discrete operators (Meyer et al. 2003) — mixed Voronoi area, cotangent
    /// Laplace–Beltrami H signed by the vertex normal, angle-deficit K; no directions. Fast.
    Operators,
    /// Meshes: curvature tensor (Rusinkiewicz 2004) averaged over --rings; κ1, κ2 with principal
    /// directions (PrincipalDirection1, PrincipalDirection2).
    Tensor,
}

/// The representations curvkit reads, by file extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputKind {
    /// A level-set grid in the given format.
    LevelSet(level_set::GridFormat),
    /// A triangle mesh in the given format.
    Mesh(curvkit::io::mesh_formats::MeshFormat),
    /// A point cloud (text formats, or PLY vertices with `--points`).
    PointCloud,
}

/// Every extension [`InputKind::detect`] knows, for messages.
pub const INPUT_EXTENSIONS: &str =
    ".vti, .npy, .ply, .obj, .stl, .off, .xyz, .txt, .asc, .csv, .pts";

impl InputKind {
    pub fn detect(path: &Path, points: bool) -> Result<InputKind, Failure> {
        match output::extension(path).as_str() {
            "vti" => Ok(InputKind::LevelSet(level_set::GridFormat::Vti)),
            "npy" => Ok(InputKind::LevelSet(level_set::GridFormat::Npy)),
            "ply" if points => Ok(InputKind::PointCloud),
            "ply" | "obj" | "stl" | "off" => curvkit::io::mesh_formats::MeshFormat::from_path(path)
                .map(InputKind::Mesh)
                .ok_or_else(|| Failure::file(path, "not a mesh file extension")),
            ext if point_cloud::EXTENSIONS.contains(&ext) => Ok(InputKind::PointCloud),
            other => Err(Failure::file(
                path,
                format!("unknown input format `.{other}` (curvkit reads {INPUT_EXTENSIONS})"),
            )),
        }
    }
}

/// What an arm hands back: the field, triangles when the samples are mesh vertices, a one-line
/// description of the input for the summary, and its timed stages.
pub struct Outcome {
    pub field: CurvatureField,
    pub triangles: Option<Vec<[u32; 3]>>,
    pub input: String,
    pub timings: Vec<(&'static str, Duration)>,
}

/// An option of one representation given for an input of another is a usage error: silently
/// ignoring `-k 30` on a level set would let the user believe it took effect.
fn check_options_apply(args: &CurvatureArgs, kind: InputKind) -> Result<(), Failure> {
    let groups = [
        (
            "level-set",
            level_set::LevelSetArgs::augment_args(Command::new("level-set")),
        ),
        ("mesh", mesh::MeshArgs::augment_args(Command::new("mesh"))),
        (
            "point-cloud",
            point_cloud::PointCloudArgs::augment_args(Command::new("points")),
        ),
    ];
    let (own, input) = match kind {
        InputKind::LevelSet(_) => ("level-set", "a level-set grid"),
        InputKind::Mesh(_) => ("mesh", "a triangle mesh"),
        InputKind::PointCloud => ("point-cloud", "a point cloud"),
    };
    for (group, options) in groups.iter().filter(|(group, _)| *group != own) {
        if let Some(option) = options
            .get_arguments()
            .find(|option| args.given.iter().any(|id| id == option.get_id().as_str()))
        {
            return Err(Failure::usage(format!(
                "--{} is a {group} option, but {} is {input}",
                option.get_long().unwrap_or(option.get_id().as_str()),
                args.input.display(),
            )));
        }
    }
    Ok(())
}

pub fn run(args: &CurvatureArgs, quiet: bool) -> Result<(), Failure> {
    let kind = InputKind::detect(&args.input, args.point_cloud.points)?;
    check_options_apply(args, kind)?;
    output::field_format(&args.output)?;
    let progress = BarProgress::new(!quiet);
    let outcome = match kind {
        InputKind::LevelSet(format) => level_set::run(args, format, &progress)?,
        InputKind::Mesh(format) => mesh::run(args, format, &progress)?,
        InputKind::PointCloud => point_cloud::run(args, &progress)?,
    };
    progress.spinner("writing");
    let start = Instant::now();
    output::write_field(
        &args.output,
        &outcome.field,
        outcome.triangles.as_deref(),
        &args.vtk,
    )?;
    progress.finish();
    let mut summary = Summary::new(
        &outcome.field,
        outcome.input,
        args.output.display().to_string(),
    );
    summary.timings = outcome.timings;
    summary.timings.push(("write", start.elapsed()));
    if !quiet {
        print!("{}", summary.render());
    }
    Ok(())
}
