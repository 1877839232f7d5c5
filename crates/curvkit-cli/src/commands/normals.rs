//! `curvkit normals`: estimate oriented normals of a point cloud and write them alone.

use std::path::PathBuf;
use std::time::Instant;

use clap::Args;
use curvkit::ScalarField;
use curvkit::curvature::point_cloud::{NormalParams, estimate_normals};
use curvkit::io::point_formats::OrientedPoints;

use crate::commands::curvature::point_cloud::{self, PointCloudArgs};
use crate::failure::{Failure, ForFile};
use crate::formats;
use crate::output::{self, VtkArgs};
use crate::progress::BarProgress;

#[derive(Debug, Args)]
pub struct NormalsArgs {
    /// Input point cloud (its help lists the point formats of the library's table).
    #[arg(value_name = "INPUT", help = formats::normals_input_help())]
    pub input: PathBuf,
    /// Output file (its help lists the point formats the library's table writes).
    #[arg(short, long, value_name = "FILE", help = formats::normals_output_help())]
    pub output: PathBuf,
    /// Fit a jet of this degree (1 to 4) in the PCA frame and take its normal: more accurate
    /// on curved surfaces than plain PCA.
    #[arg(long, value_name = "D")]
    pub jet_degree: Option<usize>,
    #[command(flatten)]
    pub point_cloud: PointCloudArgs,
    #[command(flatten)]
    pub vtk: VtkArgs,
    /// Ids of the options typed on the command line (filled in by `main`), to refuse those that
    /// do not apply to normals.
    #[arg(skip)]
    pub given: Vec<String>,
}

/// Refuses the point-cloud options of `curvkit curvature` that normals do not take, and the
/// VTK options when the output is no VTK file.
fn check_options_apply(args: &NormalsArgs) -> Result<(), Failure> {
    let given = |id: &str| args.given.iter().any(|g| g == id);
    if given("degree") {
        return Err(Failure::usage(
            "--degree is the curvature jet's; curvkit normals takes --jet-degree",
        ));
    }
    let ply = curvkit::io::format_for(&args.input)
        .is_ok_and(|f| f.representation() == Some(curvkit::io::Representation::MeshOrPoints));
    if given("points") && !ply {
        return Err(Failure::usage(
            "--points reads a .ply file's vertices; other point formats are points already",
        ));
    }
    output::check_vtk_options(&args.given, [&args.output])
}

pub fn run(args: &NormalsArgs, quiet: bool) -> Result<(), Failure> {
    let out = &args.output;
    let write = curvkit::io::format_for(out)
        .ok()
        .and_then(|f| f.writers.points)
        .ok_or_else(|| {
            Failure::usage(format!(
                "{}: cannot write `.{}` normals; curvkit writes {}",
                out.display(),
                curvkit::io::extension(out),
                formats::list(formats::points_writable)
            ))
        })?;
    check_options_apply(args)?;
    output::check_outputs(std::slice::from_ref(&args.input), &[out.as_path()])?;
    let hood = args.point_cloud.neighbourhood()?;
    let progress = BarProgress::new(!quiet);
    let start = Instant::now();
    progress.spinner("reading");
    let cloud = point_cloud::read(&args.input, None)?;
    curvkit::Progress::finish(&progress);
    let params = NormalParams {
        neighbourhood: hood,
        orientation: args.point_cloud.orientation(&cloud, &args.input)?,
        jet_degree: args.jet_degree,
        ..NormalParams::default()
    };
    let est = estimate_normals(&cloud, &params, &progress)
        .map_err(|e| args.point_cloud.estimate_failure(&args.input, e))?;
    let points = cloud.points();
    let variation = ScalarField {
        name: "SurfaceVariation".into(),
        values: est.surface_variation.clone(),
    };
    progress.spinner("writing");
    // Flagged points keep the estimator's `0 0 0` normal: it marks "unknown" rather than
    // inventing a direction, and the point-cloud readers treat any zero normal as a file without
    // normals (see `curvkit::io::point_formats`), so `curvkit curvature` on this output
    // recomputes them all instead of failing.
    let oriented = OrientedPoints {
        points: &points,
        normals: Some(&est.normals),
        quality: Some(&est.quality),
        fields: std::slice::from_ref(&variation),
        dimension: cloud.dimension(),
    };
    write(out, &oriented, &args.vtk.options()).for_file(out)?;
    curvkit::Progress::finish(&progress);
    if !quiet {
        let flagged = est.quality.iter().filter(|q| !q.is_good()).count();
        println!("input      {}", point_cloud::describe(&args.input, &cloud));
        println!("normals    {} ({flagged} flagged)", est.normals.len());
        for (bit, name) in curvkit::Quality::NAMES {
            let count = est.quality.iter().filter(|q| q.contains(bit)).count();
            if count > 0 {
                println!("  {name:<26} {count:>9}");
            }
        }
        println!("time       {:.3} s", start.elapsed().as_secs_f64());
        println!("output     {}", out.display());
    }
    Ok(())
}
