//! `curvkit curvature`: curvature of a surface file, written as a VTK PolyData file.
//!
//! The input's representation follows its extension in the library's format table
//! ([`InputKind::detect`]); each representation has its own module (an "arm") that reads the
//! file and runs its estimator, returning an [`Outcome`]. Writing and the summary are shared. To
//! add a representation: add a variant to [`InputKind`] for its [`Representation`], a module
//! with a `run` returning [`Outcome`], a match arm in [`run`], and its options as a flattened
//! `Args` struct in [`CurvatureArgs`].

pub mod batch;
mod hints;
pub mod level_set;
pub mod mesh;
pub mod plan;
pub mod point_cloud;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use clap::{Args, ValueEnum};
use curvkit::io::{Format, Representation};
use curvkit::{CurvatureField, Progress};

use crate::commands::convert::{self, ConversionArgs, Surface, Target};
use crate::failure::Failure;
use crate::formats;
use crate::output::{self, VtkArgs};
use crate::progress::BarProgress;
use crate::summary::Summary;

#[derive(Debug, Clone, Args)]
pub struct CurvatureArgs {
    /// Input surfaces (its help lists the readable formats of the library's table).
    #[arg(value_name = "INPUT", required = true, help = formats::curvature_input_help())]
    pub inputs: Vec<PathBuf>,
    /// Output file (its help lists the curvature formats of the library's table).
    #[arg(short, long, value_name = "FILE", help = formats::curvature_output_help(),
          required_unless_present = "output_dir", conflicts_with = "output_dir")]
    pub output: Option<PathBuf>,
    /// Output folder, for one input or several: each input's result is named after the input's
    /// full file name, `a.vti` → DIR/a.vti.vtp, so that no two collide.
    #[arg(short = 'O', long, value_name = "DIR")]
    pub output_dir: Option<PathBuf>,
    /// Read every input as this format whatever its extension (e.g. `xyz` for `scan.txt`).
    #[arg(long, value_name = "EXT")]
    pub input_format: Option<String>,
    /// Write a table of every input's run, one row each (input, representation, method,
    /// samples, valid samples, min/p1/p50/p99/max of H and K over the valid samples, flagged
    /// samples, time, status, error), as CSV or JSON by the file's extension.
    #[arg(long, value_name = "FILE")]
    pub summary: Option<PathBuf>,
    /// Curvature estimator [default: general for level sets, auto for meshes; point clouds have
    /// one, the jet fit].
    #[arg(long, value_enum, value_name = "METHOD")]
    pub method: Option<Method>,
    /// Convert the input before estimating and write the curvature of the converted surface:
    /// `level-set` (a mesh's narrow-band signed distance; --spacing, --band), `mesh` (marching
    /// cubes of a level set), `points` (a level set's surface samples or a mesh's vertices,
    /// with normals). Point clouds become nothing else.
    #[arg(long = "as", value_enum, value_name = "WHAT")]
    pub as_: Option<Target>,
    #[command(flatten)]
    pub conversion: ConversionArgs,
    #[command(flatten)]
    pub level_set: level_set::LevelSetArgs,
    #[command(flatten)]
    pub mesh: mesh::MeshArgs,
    #[command(flatten)]
    pub point_cloud: point_cloud::PointCloudArgs,
    #[command(flatten)]
    pub vtk: VtkArgs,
    /// E57 input: one output per scan, each scan's curvature from its own points, instead of
    /// the merged cloud's; named after -o with the scan's index before the extension
    /// (`-o out.vtp` → out-scan0.vtp, out-scan1.vtp, …).
    #[arg(long, requires = "output", conflicts_with = "summary")]
    pub per_scan: bool,
    /// Ids of the options typed on the command line (filled in by `main` from clap's matches),
    /// to refuse those that fit no input rather than ignore them; narrowed to those that fit
    /// [`input`](Self::input) for its run.
    #[arg(skip)]
    pub given: Vec<String>,
    /// The input of the run under way: one of [`inputs`](Self::inputs), set by
    /// [`plan::Job::args`] (the arms read it).
    #[arg(skip)]
    pub input: PathBuf,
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

/// The representations curvkit reads, each with the format of the file.
#[derive(Debug, Clone, Copy)]
pub enum InputKind {
    /// A level-set grid.
    LevelSet(&'static Format),
    /// A triangle mesh.
    Mesh(&'static Format),
    /// A point cloud (text formats, or PLY vertices with `--points`).
    PointCloud(&'static Format),
}

impl InputKind {
    /// The representation of `path` read as `format` (its extension's, or `--input-format`'s),
    /// PLY's chosen by `--points`.
    pub fn of(path: &Path, format: &'static Format, points: bool) -> Result<InputKind, Failure> {
        if format.holds_level_set(path) {
            return Ok(InputKind::LevelSet(format));
        }
        match format.representation() {
            Some(Representation::LevelSet) => Ok(InputKind::LevelSet(format)),
            Some(Representation::MeshOrPoints) if points => Ok(InputKind::PointCloud(format)),
            Some(Representation::TriangleMesh | Representation::MeshOrPoints) => {
                Ok(InputKind::Mesh(format))
            }
            Some(Representation::PointCloud) => Ok(InputKind::PointCloud(format)),
            None => Err(Failure::file(
                path,
                format!(
                    "cannot read `.{}` ({}) files, curvkit only writes them (curvkit reads {})",
                    format.extensions[0],
                    format.name,
                    formats::list(formats::readable)
                ),
            )),
        }
    }

    /// The file format the input is read as.
    pub fn format(self) -> &'static Format {
        match self {
            InputKind::LevelSet(f) | InputKind::Mesh(f) | InputKind::PointCloud(f) => f,
        }
    }

    /// What the input is, for messages and the summary table.
    pub fn name(self) -> &'static str {
        match self {
            InputKind::LevelSet(_) => "level-set grid",
            InputKind::Mesh(_) => "triangle mesh",
            InputKind::PointCloud(_) => "point cloud",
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

/// Reads the job's input and runs the estimator its representation and options select: the
/// part of `curvkit curvature` that `curvkit detect` shares. Outputs and options were checked
/// by [`plan::plan`] before any work.
pub fn estimate(
    args: &CurvatureArgs,
    kind: InputKind,
    progress: &BarProgress,
) -> Result<Outcome, Failure> {
    match args.as_ {
        Some(target) if target != Target::of(kind) => estimate_as(args, kind, target, progress),
        _ => match kind {
            InputKind::LevelSet(format) => level_set::run(args, format, progress),
            InputKind::Mesh(format) => mesh::run(args, format, progress),
            InputKind::PointCloud(format) => point_cloud::run(args, format, progress),
        },
    }
}

/// `--as`: reads the input, converts it to `target` and runs the estimator of the converted
/// surface with the options of its representation.
fn estimate_as(
    args: &CurvatureArgs,
    kind: InputKind,
    target: Target,
    progress: &BarProgress,
) -> Result<Outcome, Failure> {
    let path = &args.input;
    let start = Instant::now();
    progress.spinner("reading");
    let (surface, input) = convert::read(
        path,
        kind,
        &args.level_set.input,
        &args.mesh.input,
        progress,
    )?;
    progress.finish();
    let read_time = start.elapsed();
    let start = Instant::now();
    progress.spinner("converting");
    let surface = convert::convert(surface, target, &args.conversion, path)?;
    progress.finish();
    let convert_time = start.elapsed();
    let start = Instant::now();
    let field = match &surface {
        Surface::Sparse3(g) => level_set::estimate_converted(args, g, progress)?,
        Surface::Sparse2(g) => level_set::estimate_converted(args, g, progress)?,
        Surface::Dense(curvkit::io::LevelSetGrid::D3(g)) => {
            level_set::estimate_converted(args, g, progress)?
        }
        Surface::Dense(curvkit::io::LevelSetGrid::D2(g)) => {
            level_set::estimate_converted(args, g, progress)?
        }
        Surface::Mesh(m) => mesh::estimate_converted(args, m, progress)?,
        Surface::Points(c) => {
            let params = point_cloud::params(&args.point_cloud)?;
            point_cloud::estimate_converted(args, c, &params, progress)?
        }
    };
    Ok(Outcome {
        field,
        input: format!("{input}, as {}", surface.describe()),
        timings: vec![
            ("read", read_time),
            ("convert", convert_time),
            ("estimate", start.elapsed()),
        ],
    })
}

/// The output of `input` in the folder `-O`: its full file name plus `suffix`, so that
/// `a.vti` and `a.ply` give `a.vti.vtp` and `a.ply.vtp`.
pub fn named_after(folder: &Path, input: &Path, suffix: &str) -> PathBuf {
    let mut name = input.file_name().unwrap_or_default().to_os_string();
    name.push(suffix);
    folder.join(name)
}

pub fn run(args: &CurvatureArgs, quiet: bool) -> Result<(), Failure> {
    let jobs = plan::plan(args, |input| match (&args.output, &args.output_dir) {
        (Some(file), _) => vec![file.clone()],
        (None, Some(folder)) => vec![named_after(folder, input, ".vtp")],
        (None, None) => Vec::new(),
    })?;
    batch::run_all(&jobs, args.summary.as_deref(), quiet, |job, kind| {
        run_one(args, job, kind, quiet)
    })
}

/// One input of `curvkit curvature`: estimate, write, print the summary.
fn run_one(
    args: &CurvatureArgs,
    job: &plan::Job,
    kind: InputKind,
    quiet: bool,
) -> Result<batch::RunStats, Failure> {
    let args = job.args(args, kind);
    let output = &job.outputs[0];
    if args.per_scan {
        return run_per_scan(&args, output, quiet);
    }
    let progress = BarProgress::new(!quiet);
    let outcome = estimate(&args, kind, &progress)?;
    progress.spinner("writing");
    let start = Instant::now();
    output::write_field(output, &outcome.field, &args.vtk)?;
    progress.finish();
    let write_time = start.elapsed();
    let run = batch::RunStats::of(&outcome.field);
    let mut summary = Summary::new(
        &outcome.field,
        run.stats(),
        outcome.input,
        output.display().to_string(),
    );
    summary.timings = outcome.timings;
    summary.timings.push(("write", write_time));
    summary.hint = hints::no_valid_samples(&args, kind, &outcome.field);
    if !quiet {
        print!("{}", summary.render());
    }
    Ok(run)
}

/// `--per-scan`: every scan of the E57 input estimated on its own points and written to `out`
/// with `-scanN` before the extension; every output path is checked before the first estimate.
fn run_per_scan(args: &CurvatureArgs, out: &Path, quiet: bool) -> Result<batch::RunStats, Failure> {
    let progress = BarProgress::new(!quiet);
    progress.spinner("reading");
    let scans = crate::commands::normals::read_scans(&args.input, out, &progress)?;
    progress.finish();
    let params = point_cloud::params(&args.point_cloud)?;
    // the run's stats feed only `--summary`, which `--per-scan` refuses: the last scan's
    let mut last = None;
    for (output, name, cloud) in &scans {
        let start = Instant::now();
        let field = point_cloud::estimate_converted(args, cloud, &params, &progress)?;
        let estimate_time = start.elapsed();
        progress.spinner("writing");
        let start = Instant::now();
        output::write_field(output, &field, &args.vtk)?;
        progress.finish();
        let write_time = start.elapsed();
        let input = point_cloud::describe(Path::new(name), cloud);
        let run = batch::RunStats::of(&field);
        let mut summary = Summary::new(&field, run.stats(), input, output.display().to_string());
        summary.timings = vec![("estimate", estimate_time), ("write", write_time)];
        if !quiet {
            print!("{}", summary.render());
        }
        last = Some(run);
    }
    last.ok_or_else(|| {
        Failure::message(format!("{}: the file holds no scan", args.input.display()))
    })
}
