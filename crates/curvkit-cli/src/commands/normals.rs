//! `curvkit normals`: estimate oriented normals of a point cloud and write them alone.

use std::path::PathBuf;
use std::time::Instant;

use clap::Args;
use curvkit::curvature::point_cloud::{NormalParams, estimate_normals};
use curvkit::io::point_formats::write_point_cloud;
use curvkit::{CurvatureField, ScalarField};

use crate::commands::curvature::point_cloud::{self, PointCloudArgs};
use crate::failure::{Failure, ForFile};
use crate::output::{self, VtkArgs};
use crate::progress::BarProgress;

#[derive(Debug, Args)]
pub struct NormalsArgs {
    /// Input point cloud (.xyz, .txt, .asc, .csv, .pts; .ply vertices with --points).
    #[arg(value_name = "INPUT")]
    pub input: PathBuf,
    /// Output: .xyz / .csv (x y z nx ny nz), .ply (binary, with SurfaceVariation), .vtp (point
    /// data Normals, Quality, SurfaceVariation).
    #[arg(short, long, value_name = "FILE")]
    pub output: PathBuf,
    /// Fit a jet of this degree (1 to 4) in the PCA frame and take its normal: more accurate
    /// on curved surfaces than plain PCA.
    #[arg(long, value_name = "D")]
    pub jet_degree: Option<usize>,
    #[command(flatten)]
    pub point_cloud: PointCloudArgs,
    #[command(flatten)]
    pub vtk: VtkArgs,
}

pub fn run(args: &NormalsArgs, quiet: bool) -> Result<(), Failure> {
    let out = &args.output;
    let ext = output::extension(out);
    if !["xyz", "txt", "csv", "ply", "vtp"].contains(&ext.as_str()) {
        return Err(Failure::file(
            out,
            format!("cannot write `.{ext}` normals; curvkit writes .xyz, .txt, .csv, .ply, .vtp"),
        ));
    }
    let hood = args.point_cloud.neighbourhood()?;
    let progress = BarProgress::new(!quiet);
    let start = Instant::now();
    progress.spinner("reading");
    let cloud = point_cloud::read(&args.input)?;
    curvkit::Progress::finish(&progress);
    let params = NormalParams {
        neighbourhood: hood,
        orientation: args.point_cloud.orientation(&cloud, &args.input)?,
        jet_degree: args.jet_degree,
        ..NormalParams::default()
    };
    let est = estimate_normals(&cloud, &params, &progress).map_err(|e| match e {
        curvkit::Error::InvalidParameter { .. } => Failure::usage(e),
        other => Failure::file(&args.input, other),
    })?;
    let points = cloud.points();
    let variation = ScalarField {
        name: "SurfaceVariation".into(),
        values: est.surface_variation.clone(),
    };
    progress.spinner("writing");
    if ext == "vtp" {
        // The field's curvature columns stay zero and are not written.
        let n = points.len();
        let mut field = CurvatureField::with_capacity(cloud.dimension(), n, "point-cloud/normals");
        field.positions = points;
        field.normals = est.normals.clone();
        field.mean = vec![0.0; n];
        field.gaussian = vec![0.0; n];
        field.principal_first = vec![0.0; n];
        field.principal_second = vec![0.0; n];
        field.quality = est.quality.clone();
        field.extra.push(variation);
        curvkit::io::vtk::write_normals_poly_data(out, &field, &args.vtk.options())
            .for_file(out)?;
    } else {
        // Flagged points keep the estimator's `0 0 0` normal: it marks "unknown" rather than
        // inventing a direction, and the point-cloud readers treat any zero normal as a file
        // without normals (see `curvkit::io::point_formats`), so `curvkit curvature` on this
        // output recomputes them all instead of failing.
        write_point_cloud(
            out,
            &points,
            Some(&est.normals),
            std::slice::from_ref(&variation),
            cloud.dimension(),
        )
        .for_file(out)?;
    }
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
