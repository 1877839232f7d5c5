//! `curvkit normals`: estimate oriented normals of a point cloud and write them alone.

use std::path::PathBuf;
use std::time::Instant;

use clap::Args;
use curvkit::ScalarField;
use curvkit::curvature::point_cloud::{NormalParams, estimate_normals};
use curvkit::io::e57::read_e57_scans;
use curvkit::io::formats::PointsWriter;
use curvkit::io::point_formats::OrientedPoints;
use curvkit::spatial::Neighbourhood;
use curvkit::surface::point_cloud::PointCloud;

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
    /// E57 input: one output per scan instead of the merged cloud, named after -o with the
    /// scan's index before the extension (`-o out.vtp` → out-scan0.vtp, out-scan1.vtp, …).
    #[arg(long)]
    pub per_scan: bool,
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
    if args.per_scan && curvkit::io::extension(&args.input) != "e57" {
        return Err(Failure::usage(
            "--per-scan splits an .e57 file into its scans; other formats hold one",
        ));
    }
    output::check_outputs(std::slice::from_ref(&args.input), &[out.as_path()])?;
    let hood = args.point_cloud.neighbourhood()?;
    let progress = BarProgress::new(!quiet);
    progress.spinner("reading");
    let clouds = if args.per_scan {
        read_scans(&args.input, &args.output, &progress)?
    } else {
        let cloud = point_cloud::read(&args.input, None, &progress)?;
        vec![(out.clone(), args.input.display().to_string(), cloud)]
    };
    curvkit::Progress::finish(&progress);
    for (out, name, cloud) in &clouds {
        let job = Job {
            cloud,
            name,
            out,
            write,
            hood,
        };
        job.run(args, &progress, quiet)?;
    }
    Ok(())
}

/// Every scan of the E57 file `input` with its output, `out` with `-scanN` before the
/// extension (every path checked before any is written), and its name in the summary: for
/// `normals --per-scan` and `curvature --per-scan`.
pub fn read_scans(
    input: &std::path::Path,
    out: &std::path::Path,
    progress: &BarProgress,
) -> Result<Vec<(PathBuf, String, PointCloud)>, Failure> {
    let scans = read_e57_scans(input, progress).for_file(input)?;
    let outputs: Vec<PathBuf> = (0..scans.len()).map(|i| scan_output(out, i)).collect();
    let refs: Vec<&std::path::Path> = outputs.iter().map(PathBuf::as_path).collect();
    output::check_outputs(&[input.to_path_buf()], &refs)?;
    Ok(scans
        .into_iter()
        .zip(outputs)
        .enumerate()
        .map(|(i, (scan, out))| {
            let name = format!(
                "{} scan {i}{}",
                input.display(),
                scan.name.map(|n| format!(" ({n})")).unwrap_or_default()
            );
            (out, name, scan.cloud)
        })
        .collect())
}

/// `out` with `-scan{index}` before its extension: `normals.vtp` → `normals-scan0.vtp`.
pub fn scan_output(out: &std::path::Path, index: usize) -> PathBuf {
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let name = match out.extension() {
        Some(ext) => format!("{stem}-scan{index}.{}", ext.to_string_lossy()),
        None => format!("{stem}-scan{index}"),
    };
    out.with_file_name(name)
}

/// One cloud's normals and the file they go to.
struct Job<'a> {
    cloud: &'a PointCloud,
    name: &'a str,
    out: &'a PathBuf,
    write: PointsWriter,
    hood: Neighbourhood,
}

impl Job<'_> {
    fn run(&self, args: &NormalsArgs, progress: &BarProgress, quiet: bool) -> Result<(), Failure> {
        let (cloud, out) = (self.cloud, self.out);
        let start = Instant::now();
        let params = NormalParams {
            neighbourhood: self.hood,
            orientation: args.point_cloud.orientation(cloud, &args.input)?,
            jet_degree: args.jet_degree,
            ..NormalParams::default()
        };
        let est = estimate_normals(cloud, &params, progress)
            .map_err(|e| args.point_cloud.estimate_failure(&args.input, e))?;
        let points = cloud.points();
        let variation = ScalarField {
            name: "SurfaceVariation".into(),
            values: est.surface_variation.clone(),
        };
        progress.spinner("writing");
        // Flagged points keep the estimator's `0 0 0` normal: it marks "unknown" rather than
        // inventing a direction, and the point-cloud readers treat any zero normal as a file
        // without normals (see `curvkit::io::point_formats`), so `curvkit curvature` on this
        // output recomputes them all instead of failing.
        let oriented = OrientedPoints {
            points: &points,
            normals: Some(&est.normals),
            quality: Some(&est.quality),
            fields: std::slice::from_ref(&variation),
            dimension: cloud.dimension(),
        };
        (self.write)(out, &oriented, &args.vtk.options()).for_file(out)?;
        curvkit::Progress::finish(progress);
        if !quiet {
            let flagged = est.quality.iter().filter(|q| !q.is_good()).count();
            println!(
                "input      {}",
                point_cloud::describe(std::path::Path::new(self.name), cloud)
            );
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
}
