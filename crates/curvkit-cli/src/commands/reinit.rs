//! `curvkit reinit`: a level set made a signed-distance function in a narrow band, its zero
//! level set kept where it is (docs/reinitialization.md). The Shape Operator needs one, and
//! level sets from simulators (ViennaLS's grid-line distances, an implicit function) are not.

use std::path::PathBuf;
use std::time::Instant;

use clap::{Args, ValueEnum};
use curvkit::convert::{
    EikonalError, ReinitMethod, ReinitOrder, ReinitParams, ReinitReport, dense_band, reinitialize,
};
use curvkit::io::LevelSetGrid;
use curvkit::surface::level_set::SparseGrid;

use crate::commands::convert::{self, Surface};
use crate::commands::curvature::InputKind;
use crate::commands::curvature::level_set::LevelSetInputArgs;
use crate::commands::curvature::mesh::MeshInputArgs;
use crate::failure::{Failure, ForFile};
use crate::formats;
use crate::output::{self, VtkArgs};
use crate::progress::BarProgress;
use crate::summary::short;

/// How the distances are computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum MethodArg {
    /// Fast marching with second-order upwind differences from sub-cell interface distances.
    #[default]
    FastMarching,
    /// Fast marching with first-order upwind differences.
    FastMarchingFirstOrder,
    /// The local Taylor root along each point's normal line: fast, for a band that is already
    /// nearly a distance (3D only); the band only shrinks.
    Local,
}

#[derive(Debug, Args)]
pub struct ReinitArgs {
    /// Input level set.
    #[arg(value_name = "INPUT")]
    pub input: PathBuf,
    /// Output level set: .vti or .npy (dense, where the band's box fits), .vtu (the band's points).
    #[arg(short, long, value_name = "FILE")]
    pub output: PathBuf,
    /// Narrow-band half-width of the result in voxels: points within BAND·Δx of the surface
    /// hold the distance.
    #[arg(long, value_name = "VOXELS", default_value_t = 3.0)]
    pub band: f64,
    /// How the distances are computed.
    #[arg(long, value_enum, default_value_t, value_name = "METHOD")]
    pub method: MethodArg,
    /// Read the input as this format whatever its extension.
    #[arg(long, value_name = "EXT")]
    pub input_format: Option<String>,
    #[command(flatten)]
    pub level_set: LevelSetInputArgs,
    #[command(flatten)]
    pub vtk: VtkArgs,
}

pub fn run(args: &ReinitArgs, quiet: bool) -> Result<(), Failure> {
    let kind = crate::commands::curvature::plan::kind_of(
        &args.input,
        args.input_format.as_deref(),
        false,
    )?;
    let InputKind::LevelSet(_) = kind else {
        return Err(Failure::usage(format!(
            "{} is a {}; curvkit reinit takes a level set ({})",
            args.input.display(),
            kind.name(),
            formats::list(formats::reads_as(curvkit::io::Representation::LevelSet))
        )));
    };
    if !convert::writes_level_set(&args.output) {
        return Err(Failure::usage(format!(
            "{}: cannot write `.{}` level sets; use {} or .vtu",
            args.output.display(),
            curvkit::io::extension(&args.output),
            formats::list(formats::level_set_writable)
        )));
    }
    if !(args.band.is_finite() && (1.0..=64.0).contains(&args.band)) {
        return Err(Failure::usage(format!(
            "--band must be in 1..=64 voxels, got {}",
            short(args.band)
        )));
    }
    output::check_outputs(std::slice::from_ref(&args.input), &[args.output.as_path()])?;
    let params = ReinitParams {
        method: match args.method {
            MethodArg::FastMarching => ReinitMethod::FastMarching(ReinitOrder::Second),
            MethodArg::FastMarchingFirstOrder => ReinitMethod::FastMarching(ReinitOrder::First),
            MethodArg::Local => ReinitMethod::Local,
        },
        band_half_width: args.band,
    };
    let progress = BarProgress::new(!quiet);
    let start = Instant::now();
    progress.spinner("reading");
    let no_mesh_options = MeshInputArgs {
        keep_orientation: false,
        weld_tolerance: 0.0,
    };
    let (input_surface, input) = convert::read(
        &args.input,
        kind,
        &args.level_set,
        &no_mesh_options,
        &progress,
    )?;
    curvkit::Progress::finish(&progress);
    let read_time = start.elapsed();
    let start = Instant::now();
    progress.spinner("reinitializing");
    let path = &args.input;
    let (surface, report) = match input_surface {
        Surface::Dense(LevelSetGrid::D3(g)) => {
            let band = dense_band(&g).for_file(path)?;
            reinit(&band, &params, path, Surface::Sparse3)?
        }
        Surface::Dense(LevelSetGrid::D2(g)) => {
            let band = dense_band(&g).for_file(path)?;
            reinit(&band, &params, path, Surface::Sparse2)?
        }
        Surface::Sparse3(band) => reinit(&band, &params, path, Surface::Sparse3)?,
        Surface::Sparse2(band) => reinit(&band, &params, path, Surface::Sparse2)?,
        Surface::Mesh(_) | Surface::Points(_) => {
            return Err(Failure::usage(format!(
                "{} holds no level set",
                path.display()
            )));
        }
    };
    curvkit::Progress::finish(&progress);
    let reinit_time = start.elapsed();
    let start = Instant::now();
    progress.spinner("writing");
    convert::write(&surface, &args.output, &args.vtk)?;
    curvkit::Progress::finish(&progress);
    if !quiet {
        println!("input      {input}");
        print_report(&report);
        println!(
            "output     {} ({})",
            args.output.display(),
            surface.describe()
        );
        println!(
            "time       read {:.3} s, reinitialize {:.3} s, write {:.3} s",
            read_time.as_secs_f64(),
            reinit_time.as_secs_f64(),
            start.elapsed().as_secs_f64()
        );
    }
    Ok(())
}

/// Reinitializes `band` and wraps the result as a surface.
fn reinit<const D: usize>(
    band: &SparseGrid<D>,
    params: &ReinitParams,
    path: &std::path::Path,
    wrap: impl Fn(SparseGrid<D>) -> Surface,
) -> Result<(Surface, ReinitReport), Failure> {
    let (out, report) = reinitialize(band, params).map_err(|e| reinit_failure(path, e))?;
    Ok((wrap(out), report))
}

/// A parameter the library refuses is bad usage; anything else is the input's problem.
fn reinit_failure(path: &std::path::Path, error: curvkit::Error) -> Failure {
    match error {
        curvkit::Error::InvalidParameter { .. } => Failure::usage(error),
        other => Failure::file(path, other),
    }
}

fn print_report(report: &ReinitReport) {
    let line = |what: &str, e: &EikonalError, points: usize| {
        println!(
            "{what} {points} band points, ||∇φ| − 1| max {} mean {} (over {} points)",
            short(e.max),
            short(e.mean),
            e.points
        );
    };
    line("before    ", &report.before, report.band_points_before);
    line("after     ", &report.after, report.band_points_after);
}
