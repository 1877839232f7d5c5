//! The point-cloud arm of `curvkit curvature` (and the reader and options `curvkit normals`
//! shares): XYZ / CSV / PTS text, and PLY vertices with `--points`.

use std::path::Path;
use std::time::Instant;

use clap::{Args, ValueEnum};
use curvkit::Vec3;
use curvkit::curvature::point_cloud::{Orientation, PointCloudCurvatureParams};
use curvkit::io::Format;
use curvkit::io::point_formats::read_point_cloud_with_progress;
use curvkit::spatial::Neighbourhood;
use curvkit::surface::point_cloud::PointCloud;

use super::{CurvatureArgs, Outcome};
use crate::commands::parse_vec3;
use crate::failure::{Failure, ForFile};
use crate::progress::BarProgress;

/// How normals get their sign.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum Orient {
    /// The input's normals when the file has them, else `scanners` when it knows them (E57),
    /// otherwise `mst`.
    #[default]
    Auto,
    /// Propagate over a minimum spanning tree of the neighbour graph (Hoppe 1992): outward on
    /// closed surfaces.
    Mst,
    /// Toward the point given by --viewpoint (the scanner position).
    Viewpoint,
    /// Agree with the normals in the input file.
    Input,
    /// Toward the scanner that saw each point: an E57 scan's pose translation.
    Scanners,
    /// Leave PCA's arbitrary signs (the sign of H and κ is then arbitrary too).
    None,
}

/// Point-cloud options (shared by `curvkit curvature` and `curvkit normals`).
#[derive(Debug, Clone, Args)]
pub struct PointCloudArgs {
    /// Point clouds: neighbours per point, the point itself included (default 20; with --radius,
    /// at most this many within the radius).
    #[arg(
        short = 'k',
        long = "neighbours",
        value_name = "K",
        help_heading = "Point-cloud options"
    )]
    pub k: Option<usize>,
    /// Point clouds: use every point within this distance (world units) instead of the k
    /// nearest. Meshes (fitted vertices): fit over the vertices within this distance reached
    /// along edges, instead of the default rings.
    #[arg(long, value_name = "R", help_heading = "Point-cloud options")]
    pub radius: Option<f64>,
    /// Point clouds: degree of the fitted jet, 2 to 4 (4 is most accurate on clean, dense
    /// scans; 2 is most robust to noise). Meshes (fitted vertices): the same, where the default
    /// is to fit 2 and 4 and keep 4 only where it explains the residual of 2.
    #[arg(
        long,
        default_value_t = 2,
        value_name = "D",
        help_heading = "Point-cloud options"
    )]
    pub degree: usize,
    /// Point clouds: how normals get their sign.
    #[arg(
        long,
        value_enum,
        default_value_t,
        value_name = "HOW",
        help_heading = "Point-cloud options"
    )]
    pub orient: Orient,
    /// Point clouds: viewpoint X,Y,Z for --orient viewpoint (implies it).
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_hyphen_values = true,
          help_heading = "Point-cloud options")]
    pub viewpoint: Option<Vec3>,
    /// Point clouds: read a .ply file's vertices as a point cloud (faces are ignored).
    #[arg(long, help_heading = "Point-cloud options")]
    pub points: bool,
}

impl PointCloudArgs {
    /// The neighbourhood the options describe.
    pub fn neighbourhood(&self) -> Result<Neighbourhood, Failure> {
        // The k of -k, 20 by default, bounds a --radius neighbourhood too (nearest first), so
        // that a radius spanning the cloud cannot ask for every pair of points.
        let k = self.k.unwrap_or(20);
        let hood = match self.radius {
            None => Neighbourhood::Nearest { k },
            Some(radius) => Neighbourhood::NearestWithin { k, radius },
        };
        hood.validate().map_err(Failure::usage)?;
        Ok(hood)
    }

    /// The orientation the options describe for `cloud`.
    pub fn orientation(&self, cloud: &PointCloud, file: &Path) -> Result<Orientation, Failure> {
        let mst = Orientation::default();
        Ok(match (self.orient, self.viewpoint) {
            (Orient::Auto | Orient::Viewpoint, Some(v)) => Orientation::TowardViewpoint(v),
            (Orient::Viewpoint, None) => {
                return Err(Failure::usage("--orient viewpoint needs --viewpoint X,Y,Z"));
            }
            (_, Some(_)) => {
                return Err(Failure::usage(
                    "--viewpoint only goes with --orient viewpoint (or auto)",
                ));
            }
            (Orient::Auto, None) => {
                Orientation::automatic(cloud.normals_flat().is_some(), cloud.viewpoints().is_some())
            }
            (Orient::Scanners, None) => {
                if cloud.viewpoints().is_none() {
                    return Err(Failure::file(
                        file,
                        "--orient scanners needs scanner positions in the file (E57 scans)",
                    ));
                }
                Orientation::TowardScanners
            }
            (Orient::Mst, None) => mst,
            (Orient::Input, None) => {
                if cloud.normals_flat().is_none() {
                    return Err(Failure::file(
                        file,
                        "--orient input needs normals in the file (nx ny nz columns)",
                    ));
                }
                Orientation::AlignWithInput
            }
            (Orient::None, None) => Orientation::Unoriented,
        })
    }
}

impl PointCloudArgs {
    /// A failed estimate as the command reports it: a parameter the user gave out of range is bad
    /// usage (exit 2); a cloud too small for the default k is a problem of the input (exit 1,
    /// naming the file), since the user asked for nothing it cannot serve.
    pub fn estimate_failure(&self, path: &Path, error: curvkit::Error) -> Failure {
        match error {
            curvkit::Error::InvalidParameter { name: "k", .. } if self.k.is_none() => {
                Failure::file(
                    path,
                    format!("too few points for the default -k 20: {error}"),
                )
            }
            curvkit::Error::InvalidParameter { .. } => Failure::usage(error),
            other => Failure::file(path, other),
        }
    }
}

/// Reads a point cloud as `format` (text, PLY vertices, scans), or by its extension when `None`;
/// the scan readers show their progress in chunks of points.
pub fn read(
    path: &Path,
    format: Option<&Format>,
    progress: &BarProgress,
) -> Result<PointCloud, Failure> {
    match format.and_then(|f| f.reader).and_then(|r| r.points()) {
        Some(read) => read(path, progress),
        None => read_point_cloud_with_progress(path, progress),
    }
    .for_file(path)
}

/// A one-line description of the cloud for summaries.
pub fn describe(path: &Path, cloud: &PointCloud) -> String {
    format!(
        "{} ({} points, {}D{})",
        path.display(),
        cloud.len(),
        cloud.dimension(),
        if cloud.normals_flat().is_some() {
            ", with normals"
        } else {
            ""
        }
    )
}

pub fn run(
    args: &CurvatureArgs,
    format: &Format,
    progress: &BarProgress,
) -> Result<Outcome, Failure> {
    let params = params(&args.point_cloud)?;
    let path = &args.input;
    let start = Instant::now();
    progress.spinner("reading");
    let cloud = read(path, Some(format), progress)?;
    curvkit::Progress::finish(progress);
    let read_time = start.elapsed();
    let start = Instant::now();
    let field = estimate_converted(args, &cloud, &params, progress)?;
    Ok(Outcome {
        field,
        input: describe(path, &cloud),
        timings: vec![("read", read_time), ("estimate", start.elapsed())],
    })
}

/// The jet's parameters from the options, the orientation left to [`estimate_converted`].
pub fn params(pc: &PointCloudArgs) -> Result<PointCloudCurvatureParams, Failure> {
    let hood = pc.neighbourhood()?;
    if !(2..=4).contains(&pc.degree) {
        return Err(Failure::usage(format!(
            "--degree must be 2, 3 or 4, got {}",
            pc.degree
        )));
    }
    Ok(PointCloudCurvatureParams {
        neighbourhood: hood,
        degree: pc.degree,
        ..PointCloudCurvatureParams::default()
    })
}

/// Curvature of `cloud`, the input or points made from it by a conversion (`--as points`),
/// oriented as the options say.
pub fn estimate_converted(
    args: &CurvatureArgs,
    cloud: &PointCloud,
    params: &PointCloudCurvatureParams,
    progress: &BarProgress,
) -> Result<curvkit::CurvatureField, Failure> {
    let pc = &args.point_cloud;
    let params = PointCloudCurvatureParams {
        orientation: pc.orientation(cloud, &args.input)?,
        ..*params
    };
    curvkit::curvature::point_cloud::estimate(cloud, &params, progress)
        .map_err(|e| pc.estimate_failure(&args.input, e))
}
