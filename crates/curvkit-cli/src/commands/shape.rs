//! `curvkit shape`: an analytic shape written as a level-set grid (`.vti` or `.npy`); the shapes
//! with sharp features (trench, box, step, rounded trench, via) also as a triangle mesh or a
//! point cloud (`--as`).

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::{Args, Subcommand, ValueEnum};
use curvkit::ScalarField;
use curvkit::convert::{
    ShapeGridParams, ShapeValues, dense_grid_from_curve, dense_grid_from_shape,
    sparse_grid_from_curve, sparse_grid_from_shape,
};
use curvkit::io::point_formats::write_point_cloud;
use curvkit::io::{LevelSetGrid, LevelSetWriteOptions, write_level_set, write_mesh};
use curvkit::shapes::{
    Circle, Cylinder, Ellipse, Ellipsoid, FeatureShape, Plane, Saddle, Shape2, Shape3, Sphere,
    Torus,
};
use curvkit::surface::level_set::{DenseGrid2, DenseGrid3};
use curvkit::{Vec2, Vec3};

use super::{parse_vec2, parse_vec3};
use crate::failure::{Failure, ForFile};
use crate::formats;
use crate::output::VtkArgs;
use crate::summary::short;

/// Name of the level-set array in the files `curvkit shape` writes.
pub const ARRAY_NAME: &str = "phi";

#[derive(Debug, Args)]
pub struct ShapeArgs {
    #[command(subcommand)]
    pub shape: ShapeKind,
}

/// Options every shape takes.
#[derive(Debug, Clone, Args)]
pub struct GridArgs {
    /// Grid spacing Δx, world units (the same on every axis).
    #[arg(long, value_name = "DX", allow_negative_numbers = true)]
    pub spacing: f64,
    /// Output file (its help lists the level-set formats the library's table writes).
    #[arg(short, long, value_name = "FILE", help = formats::shape_output_help(ARRAY_NAME))]
    pub output: PathBuf,
    /// Narrow-band half-width in voxels: points within BAND·Δx of the surface hold the signed
    /// distance, the others ±BAND·Δx (what a narrow-band level set stores outside its band).
    /// The curvature stencils need at least 2.
    #[arg(long, default_value_t = 3, value_name = "VOXELS", allow_negative_numbers = true,
          value_parser = clap::value_parser!(u32).range(2..))]
    pub band: u32,
    /// Write the shape's implicit function (e.g. |x|² − R² for a sphere) instead of its signed
    /// distance, unclipped: a level set that is not a distance function, on which the
    /// shape-operator method is wrong.
    #[arg(long)]
    pub implicit: bool,
    #[command(flatten)]
    pub vtk: VtkArgs,
}

/// What `curvkit shape` writes of a shape with sharp features.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum OutputAs {
    /// The signed distance on a grid (.vti, .npy).
    LevelSet,
    /// A conforming triangle mesh with vertices on every sharp edge and corner (.ply, .off).
    Mesh,
    /// The mesh's vertices as a point cloud (.ply, .xyz, .csv, .vtp).
    Points,
}

impl OutputAs {
    fn noun(self) -> &'static str {
        match self {
            OutputAs::LevelSet => "level sets",
            OutputAs::Mesh => "meshes",
            OutputAs::Points => "point clouds",
        }
    }

    fn writable(self, format: &curvkit::io::Format) -> bool {
        match self {
            OutputAs::LevelSet => formats::level_set_writable(format),
            OutputAs::Mesh => formats::mesh_writable(format),
            OutputAs::Points => formats::points_writable(format),
        }
    }
}

/// Options of the shapes with sharp features: a rotation and the representation to write.
#[derive(Debug, Clone, Args)]
pub struct FeatureArgs {
    /// Rotate the shape by DEG degrees (right-handed) about --axis through the origin.
    #[arg(
        long,
        default_value_t = 0.0,
        value_name = "DEG",
        allow_negative_numbers = true
    )]
    pub rotate: f64,
    /// Rotation axis X,Y,Z (any non-zero vector).
    #[arg(long, default_value = "0,0,1", value_parser = parse_vec3, allow_hyphen_values = true)]
    pub axis: Vec3,
    /// What to write: `level-set` (the signed distance; .vti, .npy), `mesh` (a conforming
    /// triangle mesh with vertices on every sharp edge and corner, edges about --spacing long;
    /// .ply, .off) or `points` (the mesh's vertices, with exact normals — 0 0 0, "unknown", on
    /// sharp edges — and the distance to the feature set as `FeatureDistance` where the format
    /// holds fields; .ply, .xyz, .csv, .vtp). Default: by the output's extension, a level set
    /// where the format holds one, else a mesh, else points.
    #[arg(long = "as", value_enum, value_name = "WHAT")]
    pub representation: Option<OutputAs>,
    #[command(flatten)]
    pub grid: GridArgs,
}

#[derive(Debug, Subcommand)]
pub enum ShapeKind {
    /// Sphere |x − c| = R: H = 1/R, K = 1/R² everywhere.
    Sphere {
        /// Radius R, world units.
        #[arg(long, allow_negative_numbers = true)]
        radius: f64,
        /// Centre X,Y,Z.
        #[arg(long, default_value = "0,0,0", value_parser = parse_vec3, allow_hyphen_values = true)]
        center: Vec3,
        #[command(flatten)]
        grid: GridArgs,
    },
    /// Plane through a point with a normal, as a square patch: H = K = 0.
    Plane {
        /// A point on the plane X,Y,Z.
        #[arg(long, default_value = "0,0,0", value_parser = parse_vec3, allow_hyphen_values = true)]
        point: Vec3,
        /// Outward normal X,Y,Z (normalised; φ > 0 on its side).
        #[arg(long, default_value = "0,0,1", value_parser = parse_vec3, allow_hyphen_values = true)]
        normal: Vec3,
        /// Half the side of the patch (and of the grid box), world units.
        #[arg(long, allow_negative_numbers = true)]
        half_extent: f64,
        #[command(flatten)]
        grid: GridArgs,
    },
    /// Cylinder of radius R around the z axis, |z| ≤ half-length: H = 1/(2R), K = 0.
    Cylinder {
        /// Radius R, world units.
        #[arg(long, allow_negative_numbers = true)]
        radius: f64,
        /// Half the length of the piece in the grid, world units (the surface is infinite: it
        /// meets the grid's ends, where samples are flagged incomplete-stencil).
        #[arg(long, allow_negative_numbers = true)]
        half_length: f64,
        #[command(flatten)]
        grid: GridArgs,
    },
    /// Torus around the z axis: tube of radius r whose centre circle has radius R (R > r);
    /// K < 0 on the inner side.
    Torus {
        /// Radius R of the tube's centre circle, world units.
        #[arg(long, allow_negative_numbers = true)]
        major: f64,
        /// Radius r of the tube, world units.
        #[arg(long, allow_negative_numbers = true)]
        minor: f64,
        #[command(flatten)]
        grid: GridArgs,
    },
    /// Axis-aligned ellipsoid (x/a)² + (y/b)² + (z/c)² = 1.
    Ellipsoid {
        /// Semi-axes A,B,C, world units.
        #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
        semi_axes: Vec3,
        #[command(flatten)]
        grid: GridArgs,
    },
    /// Saddle z = c(x² − y²)/2 on |x|, |y| ≤ half-extent: at the origin κ1 = c, κ2 = −c, H = 0,
    /// K = −c².
    Saddle {
        /// Curvature c at the origin, inverse world units (non-zero).
        #[arg(long, allow_hyphen_values = true)]
        c: f64,
        /// Half the side of the patch, world units.
        #[arg(long, allow_negative_numbers = true)]
        half_extent: f64,
        #[command(flatten)]
        grid: GridArgs,
    },
    /// Plane z = 0 with a rectangular trench |x| < W/2, floor at z = −D, along y, material
    /// below: sharp convex rim edges (x = ±W/2, z = 0) and concave floor edges (z = −D).
    Trench {
        /// Width W of the trench, world units.
        #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
        width: f64,
        /// Depth D of the trench, world units.
        #[arg(long, default_value_t = 0.5, allow_negative_numbers = true)]
        depth: f64,
        /// Half side L of the square patch |x|, |y| ≤ L, world units (W/2 < L).
        #[arg(long, default_value_t = 2.0, allow_negative_numbers = true)]
        half_extent: f64,
        #[command(flatten)]
        feature: FeatureArgs,
    },
    /// Closed box |x| ≤ A, |y| ≤ B, |z| ≤ C, material inside: 12 sharp edges, 8 corners.
    #[command(name = "box")]
    SharpBox {
        /// Half sizes A,B,C, world units.
        #[arg(long, default_value = "1,0.75,0.5", value_parser = parse_vec3, allow_hyphen_values = true)]
        half_sizes: Vec3,
        #[command(flatten)]
        feature: FeatureArgs,
    },
    /// Step: z = 0 for x < 0, z = H for x > 0, material below: a convex top edge (x = 0,
    /// z = H) and a concave bottom edge (x = 0, z = 0).
    Step {
        /// Height H of the step, world units.
        #[arg(long, default_value_t = 0.5, allow_negative_numbers = true)]
        height: f64,
        /// Half side L of the square patch, world units.
        #[arg(long, default_value_t = 2.0, allow_negative_numbers = true)]
        half_extent: f64,
        #[command(flatten)]
        feature: FeatureArgs,
    },
    /// The trench with its four edges rounded by fillets of radius R (2R ≤ D, R ≤ W/2): no sharp
    /// edge; curvature 1/R on the convex rim fillets and −1/R on the concave floor fillets.
    RoundedTrench {
        /// Width W of the trench, world units.
        #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
        width: f64,
        /// Depth D of the trench, world units.
        #[arg(long, default_value_t = 0.5, allow_negative_numbers = true)]
        depth: f64,
        /// Fillet radius R, world units.
        #[arg(long, default_value_t = 0.2, allow_negative_numbers = true)]
        fillet: f64,
        /// Half side L of the square patch, world units (W/2 + R < L).
        #[arg(long, default_value_t = 2.0, allow_negative_numbers = true)]
        half_extent: f64,
        #[command(flatten)]
        feature: FeatureArgs,
    },
    /// Via: plane z = 0 with a cylindrical hole of radius ρ and depth D around the z axis,
    /// material below: a convex rim circle (z = 0) and a concave floor circle (z = −D); the
    /// wall has H = −1/(2ρ).
    Via {
        /// Radius ρ of the hole, world units.
        #[arg(long, default_value_t = 0.5, allow_negative_numbers = true)]
        radius: f64,
        /// Depth D of the hole, world units.
        #[arg(long, default_value_t = 0.5, allow_negative_numbers = true)]
        depth: f64,
        /// Radius L of the disc-shaped patch r ≤ L (its mesh), half side of the grid's box,
        /// world units (ρ < L).
        #[arg(long, default_value_t = 2.0, allow_negative_numbers = true)]
        half_extent: f64,
        #[command(flatten)]
        feature: FeatureArgs,
    },
    /// Circle |x − c| = R in 2D: κ = 1/R (written as a one-layer 2D image).
    Circle {
        /// Radius R, world units.
        #[arg(long, allow_negative_numbers = true)]
        radius: f64,
        /// Centre X,Y.
        #[arg(long, default_value = "0,0", value_parser = parse_vec2, allow_hyphen_values = true)]
        center: [f64; 2],
        #[command(flatten)]
        grid: GridArgs,
    },
    /// Axis-aligned ellipse (x/a)² + (y/b)² = 1 in 2D.
    Ellipse {
        /// Semi-axes A,B, world units.
        #[arg(long, value_parser = parse_vec2, allow_hyphen_values = true)]
        semi_axes: [f64; 2],
        #[command(flatten)]
        grid: GridArgs,
    },
}

fn check_grid_args(grid: &GridArgs) -> Result<(), Failure> {
    if !(grid.spacing.is_finite() && grid.spacing > 0.0) {
        return Err(Failure::usage(format!(
            "--spacing must be a positive number, got {}",
            grid.spacing
        )));
    }
    let writable =
        curvkit::io::format_for(&grid.output).is_ok_and(|f| f.writers.level_set.is_some());
    if writable {
        return crate::output::check_outputs(&[], &[grid.output.as_path()]);
    }
    Err(Failure::usage(format!(
        "{}: cannot write `.{}` level sets; use {}",
        grid.output.display(),
        curvkit::io::extension(&grid.output),
        formats::list(formats::level_set_writable)
    )))
}

/// Writes `dense` to the grid's output, in the format its extension names (checked by
/// [`check_grid_args`]).
fn write_grid(dense: LevelSetGrid, grid: &GridArgs) -> Result<(), Failure> {
    let options = LevelSetWriteOptions {
        array: ARRAY_NAME.into(),
        vtk: grid.vtk.options(),
    };
    write_level_set(&grid.output, &dense, &options).for_file(&grid.output)
}

fn params(grid: &GridArgs) -> ShapeGridParams {
    ShapeGridParams {
        band_half_width: f64::from(grid.band),
        values: if grid.implicit {
            ShapeValues::Implicit
        } else {
            ShapeValues::SignedDistance
        },
    }
}

/// The grid of a surface: the signed distance built as a narrow band (only points near the
/// surface are evaluated; stored as f32 like OpenVDB) and written dense with ±BAND·Δx outside
/// the band, or the implicit function in f64 on a box BAND + 1 voxels larger than the shape.
fn grid3(shape: &dyn Shape3, grid: &GridArgs) -> curvkit::Result<DenseGrid3> {
    let p = params(grid);
    if grid.implicit {
        dense_grid_from_shape(shape, grid.spacing, &p)
    } else {
        sparse_grid_from_shape(shape, grid.spacing, &p)?.to_dense()
    }
}

fn grid2(shape: &dyn Shape2, grid: &GridArgs) -> curvkit::Result<DenseGrid2> {
    let p = params(grid);
    if grid.implicit {
        dense_grid_from_curve(shape, grid.spacing, &p)
    } else {
        sparse_grid_from_curve(shape, grid.spacing, &p)?.to_dense()
    }
}

/// Bad parameters are usage errors (exit 2); anything else is a failure (exit 1) of the grid
/// meant for `output`, named so the one stderr line says which run failed.
fn generation_failure(output: &Path, error: curvkit::Error) -> Failure {
    match error {
        curvkit::Error::InvalidParameter { .. } => Failure::usage(error),
        other => Failure::file(output, other),
    }
}

/// The most grid points `curvkit shape` writes: 2²⁸ (645³), 2 GiB of f64 in memory and about as
/// much on disk — ample for test shapes. The library's own limit (2³² cells) is for sparse grids; this command always
/// writes the dense grid, and past this size an allocation failure would abort the process
/// instead of explaining.
const MAX_WRITTEN_POINTS: f64 = (1u64 << 28) as f64;

/// Refuses a grid over the box `min`–`max` that would exceed [`MAX_WRITTEN_POINTS`], counting
/// the band margin and tile rounding the generator adds, before anything is allocated.
fn check_written_size(min: &[f64], max: &[f64], grid: &GridArgs) -> Result<(), Failure> {
    let margin = 2.0 * (f64::from(grid.band) + 2.0) + 8.0;
    let per_axis: Vec<f64> = min
        .iter()
        .zip(max)
        .map(|(lo, hi)| ((hi - lo) / grid.spacing).ceil() + margin)
        .collect();
    let points: f64 = per_axis.iter().product();
    if points.is_finite() && points <= MAX_WRITTEN_POINTS {
        return Ok(());
    }
    let sides: Vec<String> = per_axis.iter().map(|n| summary_count(*n)).collect();
    Err(Failure::usage(format!(
        "--spacing {} makes a grid of about {} points ({} GiB), more than the {} points \
         (2 GiB) curvkit shape writes; use a coarser spacing",
        short(grid.spacing),
        sides.join("×"),
        summary_count(points * 8.0 / f64::from(1u32 << 30)),
        summary_count(MAX_WRITTEN_POINTS)
    )))
}

/// A count for a message: whole numbers as such, huge ones in scientific notation.
fn summary_count(n: f64) -> String {
    if n < 1e15 {
        format!("{n:.0}")
    } else {
        format!("{n:.1e}")
    }
}

/// How the level set is described in the summary line.
fn level_set_what(grid: &GridArgs) -> String {
    if grid.implicit {
        "implicit function".to_string()
    } else {
        format!("signed distance clipped to ±{} voxels", grid.band)
    }
}

fn write3(shape: &dyn Shape3, grid: &GridArgs) -> Result<String, Failure> {
    let (min, max) = shape.bounds();
    check_written_size(min.as_slice(), max.as_slice(), grid)?;
    let dense = grid3(shape, grid).map_err(|e| generation_failure(&grid.output, e))?;
    let dims = dense.dims();
    let origin = dense.origin();
    write_grid(LevelSetGrid::D3(dense), grid)?;
    Ok(format!(
        "{}, {}×{}×{} points from ({}, {}, {})",
        level_set_what(grid),
        dims[0],
        dims[1],
        dims[2],
        short(origin.x),
        short(origin.y),
        short(origin.z)
    ))
}

fn write2(shape: &dyn Shape2, grid: &GridArgs) -> Result<String, Failure> {
    let (min, max) = shape.bounds();
    check_written_size(min.as_slice(), max.as_slice(), grid)?;
    let dense = grid2(shape, grid).map_err(|e| generation_failure(&grid.output, e))?;
    let dims = dense.dims();
    let origin = dense.origin();
    write_grid(LevelSetGrid::D2(dense), grid)?;
    Ok(format!(
        "{}, {}×{} points from ({}, {})",
        level_set_what(grid),
        dims[0],
        dims[1],
        short(origin.x),
        short(origin.y)
    ))
}

/// The representation `--as` asks for, or the output's extension implies, checked against what
/// the format can write.
fn output_as(feature: &FeatureArgs) -> Result<OutputAs, Failure> {
    let output = &feature.grid.output;
    let format = curvkit::io::format_for(output).ok();
    let chosen = feature.representation.or_else(|| {
        let format = format?;
        [OutputAs::LevelSet, OutputAs::Mesh, OutputAs::Points]
            .into_iter()
            .find(|r| r.writable(format))
    });
    let ext = curvkit::io::extension(output);
    match chosen {
        Some(r) if format.is_some_and(|f| r.writable(f)) => {
            crate::output::check_outputs(&[], &[output.as_path()])?;
            Ok(r)
        }
        Some(r) => Err(Failure::usage(format!(
            "{}: cannot write `.{ext}` {}; use {}",
            output.display(),
            r.noun(),
            formats::list(|f| r.writable(f))
        ))),
        None => Err(Failure::usage(format!(
            "{}: cannot write `.{ext}` files; use {} (level sets), {} (meshes) or {} (point \
             clouds)",
            output.display(),
            formats::list(formats::level_set_writable),
            formats::list(formats::mesh_writable),
            formats::list(formats::points_writable)
        ))),
    }
}

/// Writes a shape with sharp features, rotated as asked, in the representation [`output_as`]
/// picks; returns the summary line's description.
fn write_feature(shape: FeatureShape, feature: &FeatureArgs) -> Result<String, Failure> {
    let grid = &feature.grid;
    let representation = output_as(feature)?;
    if representation == OutputAs::LevelSet {
        check_grid_args(grid)?;
    } else if !(grid.spacing.is_finite() && grid.spacing > 0.0) {
        return Err(Failure::usage(format!(
            "--spacing must be a positive number, got {}",
            grid.spacing
        )));
    }
    let shape = shape
        .rotated(feature.axis, feature.rotate)
        .map_err(Failure::usage)?;
    let rotated = if feature.rotate == 0.0 {
        String::new()
    } else {
        let a = feature.axis;
        format!(
            ", rotated {}° about ({}, {}, {})",
            short(feature.rotate),
            short(a.x),
            short(a.y),
            short(a.z)
        )
    };
    let output = &grid.output;
    let described = match representation {
        OutputAs::LevelSet => write3(&shape, grid)?,
        OutputAs::Mesh => {
            let mesh = shape
                .mesh(grid.spacing)
                .map_err(|e| generation_failure(output, e))?;
            write_mesh(output, &mesh).for_file(output)?;
            format!(
                "mesh of {} vertices and {} triangles",
                mesh.vertex_count(),
                mesh.face_count()
            )
        }
        OutputAs::Points => {
            let points = shape
                .points(grid.spacing)
                .map_err(|e| generation_failure(output, e))?;
            let distance: Vec<f64> = points.iter().map(|p| shape.feature_distance(*p)).collect();
            let (lo, hi) = Shape3::bounds(&shape);
            let on_edge = 1e-9 * (hi - lo).amax();
            let sharp = shape.fillet_radius().is_none();
            // A sharp edge has no normal: 0 0 0 marks it unknown, as `curvkit normals` does.
            let normals: Vec<Vec3> = points
                .iter()
                .zip(&distance)
                .map(|(p, d)| {
                    if sharp && *d <= on_edge {
                        Vec3::zeros()
                    } else {
                        shape.curvature_at(*p).normal
                    }
                })
                .collect();
            let fields = [ScalarField {
                name: "FeatureDistance".into(),
                values: distance,
            }];
            write_point_cloud(output, &points, Some(&normals), &fields, 3).for_file(output)?;
            format!("{} points", points.len())
        }
    };
    Ok(format!("{described}{rotated}"))
}

pub fn run(args: &ShapeArgs, quiet: bool) -> Result<(), Failure> {
    let start = Instant::now();
    let bad = |e: curvkit::Error| Failure::usage(e);
    let (name, grid, described) = match &args.shape {
        ShapeKind::Sphere {
            radius,
            center,
            grid,
        } => {
            check_grid_args(grid)?;
            let shape = Sphere::new(*center, *radius).map_err(bad)?;
            ("sphere", grid, write3(&shape, grid)?)
        }
        ShapeKind::Plane {
            point,
            normal,
            half_extent,
            grid,
        } => {
            check_grid_args(grid)?;
            let shape = Plane::new(*point, *normal, *half_extent).map_err(bad)?;
            ("plane", grid, write3(&shape, grid)?)
        }
        ShapeKind::Cylinder {
            radius,
            half_length,
            grid,
        } => {
            check_grid_args(grid)?;
            let shape = Cylinder::new(*radius, *half_length).map_err(bad)?;
            ("cylinder", grid, write3(&shape, grid)?)
        }
        ShapeKind::Torus { major, minor, grid } => {
            check_grid_args(grid)?;
            let shape = Torus::new(*major, *minor).map_err(bad)?;
            ("torus", grid, write3(&shape, grid)?)
        }
        ShapeKind::Ellipsoid { semi_axes, grid } => {
            check_grid_args(grid)?;
            let shape = Ellipsoid::new(*semi_axes).map_err(bad)?;
            ("ellipsoid", grid, write3(&shape, grid)?)
        }
        ShapeKind::Saddle {
            c,
            half_extent,
            grid,
        } => {
            check_grid_args(grid)?;
            let shape = Saddle::new(*c, *half_extent).map_err(bad)?;
            ("saddle", grid, write3(&shape, grid)?)
        }
        ShapeKind::Trench {
            width,
            depth,
            half_extent,
            feature,
        } => {
            let shape = FeatureShape::trench(*width, *depth, *half_extent).map_err(bad)?;
            ("trench", &feature.grid, write_feature(shape, feature)?)
        }
        ShapeKind::SharpBox {
            half_sizes,
            feature,
        } => {
            let shape = FeatureShape::sharp_box(*half_sizes).map_err(bad)?;
            ("box", &feature.grid, write_feature(shape, feature)?)
        }
        ShapeKind::Step {
            height,
            half_extent,
            feature,
        } => {
            let shape = FeatureShape::step(*height, *half_extent).map_err(bad)?;
            ("step", &feature.grid, write_feature(shape, feature)?)
        }
        ShapeKind::RoundedTrench {
            width,
            depth,
            fillet,
            half_extent,
            feature,
        } => {
            let shape =
                FeatureShape::rounded_trench(*width, *depth, *fillet, *half_extent).map_err(bad)?;
            (
                "rounded trench",
                &feature.grid,
                write_feature(shape, feature)?,
            )
        }
        ShapeKind::Via {
            radius,
            depth,
            half_extent,
            feature,
        } => {
            let shape = FeatureShape::via(*radius, *depth, *half_extent).map_err(bad)?;
            ("via", &feature.grid, write_feature(shape, feature)?)
        }
        ShapeKind::Circle {
            radius,
            center,
            grid,
        } => {
            check_grid_args(grid)?;
            let shape = Circle::new(Vec2::from(*center), *radius).map_err(bad)?;
            ("circle", grid, write2(&shape, grid)?)
        }
        ShapeKind::Ellipse { semi_axes, grid } => {
            check_grid_args(grid)?;
            let shape = Ellipse::new(Vec2::from(*semi_axes)).map_err(bad)?;
            ("ellipse", grid, write2(&shape, grid)?)
        }
    };
    if !quiet {
        println!(
            "wrote {}: {name}, {described}, Δx = {} ({:.3} s)",
            display(&grid.output),
            short(grid.spacing),
            start.elapsed().as_secs_f64()
        );
    }
    Ok(())
}

fn display(path: &Path) -> String {
    path.display().to_string()
}
