//! `curvkit curvature`: curvature of a surface file, written as a VTK PolyData file.
//!
//! The input's representation follows its extension in the library's format table
//! ([`InputKind::detect`]); each representation has its own module (an "arm") that reads the
//! file and runs its estimator, returning an [`Outcome`]. Writing and the summary are shared. To
//! add a representation: add a variant to [`InputKind`] for its [`Representation`], a module
//! with a `run` returning [`Outcome`], a match arm in [`run`], and its options as a flattened
//! `Args` struct in [`CurvatureArgs`].

mod level_set;
mod mesh;
pub mod point_cloud;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use clap::{Args, Command, ValueEnum};
use curvkit::io::{Format, Representation};
use curvkit::{CurvatureField, Progress};

use crate::failure::Failure;
use crate::formats;
use crate::output::{self, VtkArgs};
use crate::progress::BarProgress;
use crate::summary::Summary;

#[derive(Debug, Args)]
pub struct CurvatureArgs {
    /// Input surface (its help lists the readable formats of the library's table).
    #[arg(value_name = "INPUT", help = formats::curvature_input_help())]
    pub input: PathBuf,
    /// Output file (its help lists the curvature formats of the library's table).
    #[arg(short, long, value_name = "FILE", help = formats::curvature_output_help())]
    pub output: PathBuf,
    /// Curvature estimator [default: general for level sets, auto for meshes].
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
    /// Meshes: the operators where the vertex's 1-ring is well shaped, the local fit where it
    /// is not (slivers, boundaries, marching-cubes meshes); fitted vertices carry the `fitted`
    /// Quality bit. The default for meshes.
    Auto,
    /// Meshes: discrete operators (Meyer et al. 2003) — mixed Voronoi area, cotangent
    /// Laplace–Beltrami H signed by the vertex normal, angle-deficit K; no directions. Fast.
    /// Boundary vertices take the fit.
    Operators,
    /// Meshes: least-squares jet (as for point clouds) over each vertex's rings (--rings,
    /// --radius, --degree) in the frame of its normal; κ1, κ2 with principal directions.
    Fit,
    /// Meshes: curvature tensor (Rusinkiewicz 2004) averaged over --rings; κ1, κ2 with principal
    /// directions (PrincipalDirection1, PrincipalDirection2).
    Tensor,
}

/// The representations curvkit reads, by file extension.
#[derive(Debug, Clone, Copy)]
pub enum InputKind {
    /// A level-set grid.
    LevelSet,
    /// A triangle mesh in the given format.
    Mesh(&'static Format),
    /// A point cloud (text formats, or PLY vertices with `--points`).
    PointCloud,
}

impl InputKind {
    /// The representation of `path` as the library's format table says, PLY's chosen by
    /// `--points`.
    pub fn detect(path: &Path, points: bool) -> Result<InputKind, Failure> {
        let readable = || formats::list(formats::readable);
        let format = curvkit::io::format_for(path).map_err(|unknown| {
            Failure::file(
                path,
                format!(
                    "unknown input format `.{}` (curvkit reads {})",
                    unknown.extension,
                    readable()
                ),
            )
        })?;
        match format.representation() {
            Some(Representation::LevelSet) => Ok(InputKind::LevelSet),
            Some(Representation::MeshOrPoints) if points => Ok(InputKind::PointCloud),
            Some(Representation::TriangleMesh | Representation::MeshOrPoints) => {
                Ok(InputKind::Mesh(format))
            }
            Some(Representation::PointCloud) => Ok(InputKind::PointCloud),
            None => Err(Failure::file(
                path,
                format!(
                    "cannot read `.{}` ({}) files, curvkit only writes them (curvkit reads {})",
                    curvkit::io::extension(path),
                    format.name,
                    readable()
                ),
            )),
        }
    }
}

/// What an arm hands back: the field (with the triangles as its adjacency when the samples are
/// mesh vertices), a one-line description of the input for the summary, and its timed stages.
pub struct Outcome {
    pub field: CurvatureField,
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
        InputKind::LevelSet => ("level-set", "a level-set grid"),
        InputKind::Mesh(_) => ("mesh", "a triangle mesh"),
        InputKind::PointCloud => ("point-cloud", "a point cloud"),
    };
    for (group, options) in groups.iter().filter(|(group, _)| *group != own) {
        if let Some(option) = options.get_arguments().find(|option| {
            let id = option.get_id().as_str();
            let shared = own == "mesh" && mesh::FIT_OPTIONS.contains(&id);
            !shared && args.given.iter().any(|given| given == id)
        }) {
            return Err(Failure::usage(format!(
                "--{} is a {group} option, but {} is {input}",
                option.get_long().unwrap_or(option.get_id().as_str()),
                args.input.display(),
            )));
        }
    }
    Ok(())
}

/// Reads `args.input` and runs the estimator its representation and options select: the part of
/// `curvkit curvature` that `curvkit detect` shares. Checks `-o` first, so that a typo there does
/// not cost the whole estimate.
pub fn estimate(args: &CurvatureArgs, progress: &BarProgress) -> Result<Outcome, Failure> {
    let kind = InputKind::detect(&args.input, args.point_cloud.points)?;
    check_options_apply(args, kind)?;
    output::field_writer(&args.output)?;
    match kind {
        InputKind::LevelSet => level_set::run(args, progress),
        InputKind::Mesh(format) => mesh::run(args, format, progress),
        InputKind::PointCloud => point_cloud::run(args, progress),
    }
}

pub fn run(args: &CurvatureArgs, quiet: bool) -> Result<(), Failure> {
    let progress = BarProgress::new(!quiet);
    let outcome = estimate(args, &progress)?;
    progress.spinner("writing");
    let start = Instant::now();
    output::write_field(&args.output, &outcome.field, &args.vtk)?;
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
