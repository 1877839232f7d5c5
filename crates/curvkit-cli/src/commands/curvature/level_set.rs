//! The level-set arm of `curvkit curvature`: `.vti` and `.npy` grids, 2D and 3D.

use std::path::Path;
use std::time::Instant;

use clap::{Args, ValueEnum};
use curvkit::curvature::level_set::{LevelSetMethod, LevelSetParams, Sampling, estimate};
use curvkit::io::formats::SparseLevelSetReader;
use curvkit::io::npy::AxisOrder;
use curvkit::io::{Format, LevelSetGrid, LevelSetReadOptions, SparseLevelSet, SurfaceGrid};
use curvkit::surface::level_set::{DenseGrid2, Grid};
use curvkit::{CurvatureField, Progress, Vec3};

use super::{CurvatureArgs, Method, Outcome};
use crate::commands::parse_vec3;
use crate::failure::{Failure, ForFile};
use crate::progress::BarProgress;
use crate::summary::short;

/// Axis order of `.npy` arrays.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum NpyAxes {
    /// `phi[i, j, k]`: axis 0 is x (as from `np.meshgrid(x, y, z, indexing="ij")`).
    #[default]
    Xyz,
    /// `phi[k, j, i]`: the last axis is x (image stacks).
    Zyx,
}

/// Which grid points are samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum SamplingArg {
    /// Points with φ = 0 and the nearer end of every grid edge the surface crosses.
    #[default]
    Crossing,
    /// ViennaLS's active points: every point with |φ| ≤ Δx/2.
    Viennals,
}

/// How a level-set file is read: the options of every command that reads one.
#[derive(Debug, Clone, Args)]
pub struct LevelSetInputArgs {
    /// Level sets: the point-data array of a .vti file holding φ (default: the active scalars,
    /// else the only scalar array).
    #[arg(long, value_name = "NAME", help_heading = "Level-set options")]
    pub array: Option<String>,
    /// Level sets: world position X,Y,Z of array element [0, 0, 0] of a .npy file.
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_hyphen_values = true,
          help_heading = "Level-set options")]
    pub npy_origin: Option<Vec3>,
    /// Level sets: grid spacing Δx of a .npy file, world units (required for .npy).
    #[arg(long, value_name = "DX", help_heading = "Level-set options")]
    pub npy_spacing: Option<f64>,
    /// Level sets: which .npy array axis is x.
    #[arg(
        long,
        value_enum,
        default_value_t,
        value_name = "ORDER",
        help_heading = "Level-set options"
    )]
    pub npy_axes: NpyAxes,
}

/// Level-set options.
#[derive(Debug, Clone, Args)]
pub struct LevelSetArgs {
    #[command(flatten)]
    pub input: LevelSetInputArgs,
    /// Level sets: clamp κ1, κ2 to ±1/Δx, the largest curvature the grid can represent (such
    /// samples are flagged beyond-resolution either way).
    #[arg(long, help_heading = "Level-set options")]
    pub clamp_to_resolution: bool,
    /// Level sets: report the curvature of the level set through each grid point instead of
    /// correcting it to the zero level set.
    #[arg(long, help_heading = "Level-set options")]
    pub no_offset_correction: bool,
    /// Level sets: which grid points are surface samples.
    #[arg(
        long,
        value_enum,
        default_value_t,
        value_name = "RULE",
        help_heading = "Level-set options"
    )]
    pub sampling: SamplingArg,
}

/// Reads the grid through the library. A bad `--npy-spacing` is bad usage (exit 2), reported
/// in the option's terms; everything else is a problem with the file.
pub fn read(path: &Path, format: &Format, ls: &LevelSetInputArgs) -> Result<LevelSetGrid, Failure> {
    let options = read_options(path, format, ls)?;
    let read = format
        .reader
        .and_then(|r| r.level_set())
        .ok_or_else(|| Failure::file(path, format!("{} holds no level set", format.name)))?;
    read(path, &options).map_err(|e| read_failure(e, path, ls))
}

/// Reads the grid for estimating: a volume as the tiles near its surface, read slab by slab
/// ([`curvkit::io::read_level_set_surface`]); errors as [`read`].
fn read_surface(
    path: &Path,
    format: &Format,
    ls: &LevelSetInputArgs,
) -> Result<SurfaceGrid, Failure> {
    let options = read_options(path, format, ls)?;
    curvkit::io::read_level_set_surface_as(path, format, &options)
        .map_err(|e| read_failure(e, path, ls))
}

/// The library's read options from the command line's.
fn read_options(
    path: &Path,
    format: &Format,
    ls: &LevelSetInputArgs,
) -> Result<LevelSetReadOptions, Failure> {
    let is_npy = format.extensions.contains(&"npy");
    // A .npy array has no coordinates: a silent origin of 0,0,0 would put the surface wherever
    // the user did not mean it.
    let npy_origin = match ls.npy_origin {
        Some(origin) => origin,
        None if is_npy => {
            return Err(Failure::usage(format!(
                "{} is a .npy array, which holds no coordinates: give the world position of \
                 element [0, 0, 0] as --npy-origin X,Y,Z (and the spacing as --npy-spacing DX)",
                path.display()
            )));
        }
        None => Vec3::zeros(),
    };
    Ok(LevelSetReadOptions {
        array: ls.array.clone(),
        npy_origin,
        npy_spacing: ls.npy_spacing,
        npy_axes: match ls.npy_axes {
            NpyAxes::Xyz => AxisOrder::Xyz,
            NpyAxes::Zyx => AxisOrder::Zyx,
        },
    })
}

/// A read error in the command line's terms: a bad or missing `--npy-spacing` is bad usage.
fn read_failure(e: curvkit::Error, path: &Path, ls: &LevelSetInputArgs) -> Failure {
    match (e, ls.npy_spacing) {
        (
            curvkit::Error::InvalidParameter {
                name: "npy_spacing",
                ..
            },
            None,
        ) => Failure::usage("a .npy input needs --npy-spacing (and --npy-origin)"),
        (
            curvkit::Error::InvalidParameter {
                name: "npy_spacing",
                ..
            },
            Some(spacing),
        ) => Failure::usage(format!(
            "--npy-spacing must be a positive number in [{}, {}], got {}",
            short(curvkit::surface::level_set::MIN_SPACING),
            short(curvkit::surface::level_set::MAX_SPACING),
            short(spacing)
        )),
        (other, _) => Failure::file(path, other),
    }
}

/// The level-set estimator's parameters from the options.
fn params(args: &CurvatureArgs) -> Result<LevelSetParams, Failure> {
    let method = match args.method.unwrap_or_default() {
        Method::General => LevelSetMethod::General,
        Method::ShapeOperator => LevelSetMethod::ShapeOperator,
        Method::VariationOfNormal => LevelSetMethod::VariationOfNormal,
        Method::Auto | Method::Operators | Method::Fit | Method::Tensor => {
            return Err(Failure::usage(
                "--method auto, operators, fit and tensor are for triangle meshes; level sets \
                 take general (default), shape-operator or variation-of-normal",
            ));
        }
    };
    Ok(LevelSetParams {
        method,
        clamp_to_resolution: args.level_set.clamp_to_resolution,
        correct_offset: !args.level_set.no_offset_correction,
        sampling: match args.level_set.sampling {
            SamplingArg::Crossing => Sampling::Crossing,
            SamplingArg::Viennals => Sampling::Band,
        },
        ..LevelSetParams::default()
    })
}

/// Curvature of a level set made from the input by a conversion (`--as level-set`), with the
/// level-set options of the command line.
pub fn estimate_converted<const D: usize, G: Grid<D>>(
    args: &CurvatureArgs,
    grid: &G,
    progress: &BarProgress,
) -> Result<CurvatureField, Failure> {
    let params = params(args)?;
    estimate(grid, &params, progress).for_file(&args.input)
}

/// A one-line description of a dense grid for summaries.
pub fn describe(path: &Path, grid: &LevelSetGrid) -> String {
    match grid {
        LevelSetGrid::D3(g) => {
            let [nx, ny, nz] = g.dims();
            format!(
                "{} ({nx}×{ny}×{nz} grid, Δx = {})",
                path.display(),
                short(g.spacing())
            )
        }
        LevelSetGrid::D2(g) => describe_2d(path, g),
    }
}

fn describe_2d(path: &Path, grid: &DenseGrid2) -> String {
    let [nx, ny] = grid.dims();
    format!(
        "{} ({nx}×{ny} 2D grid, Δx = {})",
        path.display(),
        short(grid.spacing())
    )
}

pub fn run(
    args: &CurvatureArgs,
    format: &Format,
    progress: &BarProgress,
) -> Result<Outcome, Failure> {
    let params = params(args)?;
    if let Some(read_band) = format.band_reader(&args.input) {
        return run_band(args, read_band, &params, progress);
    }
    let start = Instant::now();
    progress.spinner("reading");
    let surface = read_surface(&args.input, format, &args.level_set.input)?;
    progress.finish();
    let read_time = start.elapsed();
    let start = Instant::now();
    let path = &args.input;
    let field = match &surface {
        SurfaceGrid::D3 { grid, .. } => estimate(grid, &params, progress),
        SurfaceGrid::D2(g) => estimate(g, &params, progress),
    }
    .for_file(path)?;
    Ok(Outcome {
        field,
        input: describe_surface(path, &surface),
        timings: vec![("read", read_time), ("estimate", start.elapsed())],
    })
}

/// A one-line description of a grid read for estimating, for summaries.
fn describe_surface(path: &Path, surface: &SurfaceGrid) -> String {
    match surface {
        SurfaceGrid::D3 { grid, dims } => {
            let [nx, ny, nz] = dims;
            format!(
                "{} ({nx}×{ny}×{nz} grid, Δx = {}; {} tiles near the surface)",
                path.display(),
                short(grid.spacing()),
                grid.tile_count()
            )
        }
        SurfaceGrid::D2(g) => describe_2d(path, g),
    }
}

/// The level-set arm for files that store a narrow band of defined points (`.lvst`, `.vdb`,
/// ViennaLS's and curvkit's band `.vtu`): the estimator runs on the band itself, so a sample
/// whose stencil leaves it is flagged incomplete-stencil instead of reading invented values.
/// The file's other per-point arrays (ViennaLS's own curvatures) go to the output beside
/// curvkit's.
fn run_band(
    args: &CurvatureArgs,
    read_band: SparseLevelSetReader,
    params: &LevelSetParams,
    progress: &BarProgress,
) -> Result<Outcome, Failure> {
    let path = &args.input;
    let start = Instant::now();
    progress.spinner("reading");
    let band = read_band(path).for_file(path)?;
    progress.finish();
    let read_time = start.elapsed();
    let start = Instant::now();
    let params = &LevelSetParams {
        sample_box: band.sample_box,
        ..params.clone()
    };
    let mut field = match &band.level_set {
        SparseLevelSet::D3(g) => estimate(g, params, progress),
        SparseLevelSet::D2(g) => estimate(g, params, progress),
    }
    .for_file(path)?;
    band.fields.attach(&mut field);
    Ok(Outcome {
        field,
        input: describe_band(path, &band.level_set),
        timings: vec![("read", read_time), ("estimate", start.elapsed())],
    })
}

/// A one-line description of a band file for summaries.
pub fn describe_band(path: &Path, band: &SparseLevelSet) -> String {
    let (dimension, points, spacing) = match band {
        SparseLevelSet::D3(g) => (3, g.active_count(), g.spacing()),
        SparseLevelSet::D2(g) => (2, g.active_count(), g.spacing()),
    };
    format!(
        "{} ({dimension}D narrow band of {points} defined points, Δx = {})",
        path.display(),
        short(spacing)
    )
}
