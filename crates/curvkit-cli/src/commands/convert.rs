//! `curvkit convert`, and the conversions `curvkit curvature --as` and `curvkit detect --as`
//! share: a surface read in one representation and handed on in another, so that every method
//! runs on every input (docs/conversions.md).
//!
//! Level set → mesh is marching cubes, level set → points the grid's surface samples projected
//! onto the zero crossing, mesh → level set a narrow-band signed distance, mesh → points the
//! vertices with their normals. Points become a mesh or a level set nowhere: docs/conversions.md
//! says why.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use clap::{Args, ValueEnum};
use curvkit::convert::{
    MeshLevelSetParams, SignPolicy, dense_band, level_set_points, marching_cubes, mesh_points,
    mesh_to_level_set,
};
use curvkit::io::{LevelSetGrid, SparseLevelSet};
use curvkit::surface::level_set::{DenseGrid, IndexBox, SparseGrid, SparseGrid2, SparseGrid3};
use curvkit::surface::mesh::TriMesh;
use curvkit::surface::point_cloud::PointCloud;

use crate::commands::curvature::level_set::{self, LevelSetInputArgs};
use crate::commands::curvature::mesh::{self, MeshInputArgs};
use crate::commands::curvature::{InputKind, point_cloud};
use crate::failure::{Failure, ForFile};
use crate::formats;
use crate::output::{self, VtkArgs};
use crate::progress::BarProgress;
use crate::summary::short;

/// The representation a conversion makes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Target {
    /// A level-set grid: a narrow-band signed distance.
    LevelSet,
    /// A triangle mesh.
    Mesh,
    /// A point cloud with normals.
    Points,
}

impl Target {
    fn noun(self) -> &'static str {
        match self {
            Target::LevelSet => "level set",
            Target::Mesh => "mesh",
            Target::Points => "point cloud",
        }
    }

    /// The target an input of `kind` already is.
    pub fn of(kind: InputKind) -> Target {
        match kind {
            InputKind::LevelSet(_) => Target::LevelSet,
            InputKind::Mesh(_) => Target::Mesh,
            InputKind::PointCloud(_) => Target::Points,
        }
    }
}

/// The options of a conversion, for `curvkit convert` and for `--as` on `curvature` and
/// `detect`.
#[derive(Debug, Clone, Args)]
pub struct ConversionArgs {
    /// Mesh → level set: grid spacing Δx, world units [default: the mesh's mean edge length].
    #[arg(long, value_name = "DX", help_heading = "Conversion")]
    pub spacing: Option<f64>,
    /// Mesh → level set: narrow-band half-width in voxels; points within BAND·Δx of the surface
    /// hold the signed distance [default: 3; the curvature stencils need at least 2.5].
    #[arg(long, value_name = "VOXELS", help_heading = "Conversion")]
    pub band: Option<f64>,
    /// Mesh → level set: take the inside of an open or non-manifold mesh from its generalized
    /// winding number (robust to small cracks and holes) instead of refusing the mesh.
    #[arg(long, help_heading = "Conversion")]
    pub winding_number: bool,
}

/// The ids of [`ConversionArgs`]' options, to refuse them where no conversion to a level set
/// happens.
pub const LEVEL_SET_OPTIONS: [&str; 3] = ["spacing", "band", "winding_number"];

/// A surface in memory, in any representation.
pub enum Surface {
    /// A level set as read from a dense file.
    Dense(LevelSetGrid),
    /// A 3D narrow-band level set.
    Sparse3(SparseGrid3),
    /// A 2D narrow-band level set.
    Sparse2(SparseGrid2),
    /// A triangle mesh.
    Mesh(TriMesh),
    /// A point cloud.
    Points(PointCloud),
}

impl Surface {
    /// The representation the surface is in.
    pub fn target(&self) -> Target {
        match self {
            Surface::Dense(_) | Surface::Sparse3(_) | Surface::Sparse2(_) => Target::LevelSet,
            Surface::Mesh(_) => Target::Mesh,
            Surface::Points(_) => Target::Points,
        }
    }

    /// What the surface holds, for the summary line of a conversion.
    pub fn describe(&self) -> String {
        match self {
            Surface::Dense(LevelSetGrid::D3(g)) => {
                let [x, y, z] = g.dims();
                format!("{x}×{y}×{z} level-set grid, Δx = {}", short(g.spacing()))
            }
            Surface::Dense(LevelSetGrid::D2(g)) => {
                let [x, y] = g.dims();
                format!("{x}×{y} 2D level-set grid, Δx = {}", short(g.spacing()))
            }
            Surface::Sparse3(g) => band_description(g),
            Surface::Sparse2(g) => band_description(g),
            Surface::Mesh(m) => format!(
                "mesh of {} vertices, {} triangles",
                m.vertex_count(),
                m.face_count()
            ),
            Surface::Points(c) => format!("{} points with normals", c.len()),
        }
    }
}

fn band_description<const D: usize>(g: &SparseGrid<D>) -> String {
    format!(
        "{}D narrow-band level set: {} band points in {} tiles, Δx = {}",
        D,
        g.active_count(),
        g.tile_count(),
        short(g.spacing())
    )
}

/// Reads `path`, of representation `kind`, as the surface it holds.
pub fn read(
    path: &Path,
    kind: InputKind,
    level_set_input: &LevelSetInputArgs,
    mesh_input: &MeshInputArgs,
    progress: &BarProgress,
) -> Result<(Surface, String), Failure> {
    match kind {
        InputKind::LevelSet(format) => {
            if let Some(read_band) = format.band_reader(path) {
                let band = read_band(path).for_file(path)?;
                let description = level_set::describe_band(path, &band.level_set);
                let domain = band.sample_box;
                let surface = match band.level_set {
                    SparseLevelSet::D3(g) => Surface::Sparse3(within(g, &domain).for_file(path)?),
                    SparseLevelSet::D2(g) => Surface::Sparse2(within(g, &domain).for_file(path)?),
                };
                return Ok((surface, description));
            }
            let grid = level_set::read(path, format, level_set_input)?;
            let description = level_set::describe(path, &grid);
            Ok((Surface::Dense(grid), description))
        }
        InputKind::Mesh(format) => {
            let (mesh, description, _) = mesh::read(path, format, mesh_input, progress)?;
            Ok((Surface::Mesh(mesh), description))
        }
        InputKind::PointCloud(format) => {
            let cloud = point_cloud::read(path, Some(format), progress)?;
            let description = point_cloud::describe(path, &cloud);
            Ok((Surface::Points(cloud), description))
        }
    }
}

/// `grid` without its active points outside `domain`: a ViennaLS level set's ghost points
/// beyond reflective and periodic sides, which serve its stencils and would add a layer of
/// surface beyond the domain to every conversion.
fn within<const D: usize>(
    grid: SparseGrid<D>,
    domain: &IndexBox,
) -> curvkit::Result<SparseGrid<D>> {
    if domain.is_all() {
        return Ok(grid);
    }
    let points: Vec<_> = grid
        .active_points()
        .filter(|(index, _)| domain.contains(index))
        .collect();
    SparseGrid::from_points(grid.origin(), grid.spacing(), grid.background(), &points)
}

/// The surface as `target`; `path` names the input in messages.
pub fn convert(
    surface: Surface,
    target: Target,
    options: &ConversionArgs,
    path: &Path,
) -> Result<Surface, Failure> {
    if surface.target() == target {
        return Ok(surface);
    }
    match (surface, target) {
        (Surface::Dense(LevelSetGrid::D3(g)), _) => {
            let band = dense_band(&g).for_file(path)?;
            convert(Surface::Sparse3(band), target, options, path)
        }
        (Surface::Dense(LevelSetGrid::D2(g)), _) => {
            let band = dense_band(&g).for_file(path)?;
            convert(Surface::Sparse2(band), target, options, path)
        }
        (Surface::Sparse3(g), Target::Mesh) => {
            Ok(Surface::Mesh(marching_cubes(&g).for_file(path)?))
        }
        (Surface::Sparse2(_), Target::Mesh) => Err(Failure::usage(format!(
            "{}: a 2D level set is a curve, not a surface: convert it to points (--to points)",
            path.display()
        ))),
        (Surface::Sparse3(g), Target::Points) => {
            Ok(Surface::Points(level_set_points(&g).for_file(path)?))
        }
        (Surface::Sparse2(g), Target::Points) => {
            Ok(Surface::Points(level_set_points(&g).for_file(path)?))
        }
        (Surface::Mesh(m), Target::Points) => Ok(Surface::Points(mesh_points(&m).for_file(path)?)),
        (Surface::Mesh(m), Target::LevelSet) => {
            let params = mesh_level_set_params(options)?;
            let converted = mesh_to_level_set(&m, &params).map_err(|e| match e {
                // a --spacing or --band the conversion cannot serve is bad usage
                curvkit::Error::InvalidParameter { .. } => {
                    Failure::usage(format!("{}: {e}", path.display()))
                }
                other => Failure::file(path, other),
            })?;
            for warning in &converted.report.warnings {
                eprintln!("curvkit: {}: warning: {warning}", path.display());
            }
            Ok(Surface::Sparse3(converted.grid))
        }
        (Surface::Points(_), target) => Err(points_become_nothing_else(path, target)),
        (surface, _) => Ok(surface),
    }
}

/// Points are not made a mesh or a level set: the refusal, as usage.
fn points_become_nothing_else(path: &Path, target: Target) -> Failure {
    Failure::usage(format!(
        "{}: curvkit does not make a {} from a point cloud (a signed distance or a surface from \
         scattered points needs a reconstruction curvkit does not do; see docs/conversions.md)",
        path.display(),
        target.noun()
    ))
}

/// The parameters of mesh → level set from the options, checked as usage.
fn mesh_level_set_params(options: &ConversionArgs) -> Result<MeshLevelSetParams, Failure> {
    let defaults = MeshLevelSetParams::default();
    if let Some(dx) = options.spacing {
        if !(dx.is_finite() && dx > 0.0) {
            return Err(Failure::usage(format!(
                "--spacing must be a positive length, got {}",
                short(dx)
            )));
        }
    }
    let band = match options.band {
        Some(w) if w.is_finite() && w > 1.0 && w <= 64.0 => w,
        Some(w) => {
            return Err(Failure::usage(format!(
                "--band must be more than 1 and at most 64 voxels, got {}",
                short(w)
            )));
        }
        None => defaults.band_half_width,
    };
    Ok(MeshLevelSetParams {
        spacing: options.spacing,
        band_half_width: band,
        sign: if options.winding_number {
            SignPolicy::WindingNumberIfOpen
        } else {
            SignPolicy::RequireClosed
        },
    })
}

/// Writes `surface` to `path` by its extension; the caller checked the extension fits.
pub fn write(surface: &Surface, path: &Path, vtk: &VtkArgs) -> Result<(), Failure> {
    match surface {
        Surface::Dense(grid) => write_dense(grid, path, vtk),
        Surface::Sparse3(g) => write_band(g, path, vtk, LevelSetGrid::D3),
        Surface::Sparse2(g) => write_band(g, path, vtk, LevelSetGrid::D2),
        Surface::Mesh(m) => match curvkit::io::format_for(path)
            .ok()
            .and_then(|f| f.writers.mesh)
        {
            Some(write) => write(path, m).for_file(path),
            None => Err(unwritable(path, Target::Mesh)),
        },
        Surface::Points(c) => {
            let points = c.points();
            let normals = c.normals();
            curvkit::io::point_formats::write_point_cloud(
                path,
                &points,
                normals.as_deref(),
                c.fields(),
                c.dimension(),
            )
            .for_file(path)
        }
    }
}

fn write_dense(grid: &LevelSetGrid, path: &Path, vtk: &VtkArgs) -> Result<(), Failure> {
    let options = curvkit::io::LevelSetWriteOptions {
        vtk: vtk.options(),
        ..Default::default()
    };
    curvkit::io::write_level_set(path, grid, &options).for_file(path)
}

/// Whether a level set is written to `path` as its band points (`.vtu`) rather than dense.
fn is_band_file(path: &Path) -> bool {
    curvkit::io::extension(path) == "vtu"
}

/// Whether `path`'s extension takes a level set: a dense level-set format, or `.vtu` for the
/// band's points.
pub fn writes_level_set(path: &Path) -> bool {
    is_band_file(path) || curvkit::io::format_for(path).is_ok_and(|f| f.writers.level_set.is_some())
}

/// The most points of a dense file written from a narrow band: 2²⁸, 2 GiB of f64 in memory; a
/// larger grid is written as its band (`.vtu`).
const MAX_DENSE_POINTS: u64 = 1 << 28;

fn write_band<const D: usize>(
    grid: &SparseGrid<D>,
    path: &Path,
    vtk: &VtkArgs,
    wrap: impl Fn(DenseGrid<D>) -> LevelSetGrid,
) -> Result<(), Failure> {
    if is_band_file(path) {
        return curvkit::io::vtk::write_band_vtu(path, grid, "phi", &vtk.options()).for_file(path);
    }
    let points = grid
        .index_bounds()
        .map(|(lo, hi)| (0..D).map(|a| (hi[a] - lo[a] + 1) as u64).product::<u64>())
        .unwrap_or(0);
    if points > MAX_DENSE_POINTS {
        return Err(Failure::file(
            path,
            format!(
                "the band's bounding box holds {points} grid points, more than the {} a dense \
                 file is written with; write the band as .vtu",
                MAX_DENSE_POINTS
            ),
        ));
    }
    let dense = grid.to_dense().for_file(path)?;
    write_dense(&wrap(dense), path, vtk)
}

fn unwritable(path: &Path, target: Target) -> Failure {
    Failure::usage(format!(
        "{}: cannot write `.{}` {}s; use {}",
        path.display(),
        curvkit::io::extension(path),
        target.noun(),
        formats::list(match target {
            Target::LevelSet => formats::level_set_writable,
            Target::Mesh => formats::mesh_writable,
            Target::Points => formats::points_writable,
        })
    ))
}

/// `curvkit convert IN -o OUT`.
#[derive(Debug, Args)]
pub struct ConvertArgs {
    /// Input surface: a level set, a mesh or a point cloud.
    #[arg(value_name = "INPUT", help = formats::curvature_input_help())]
    pub input: PathBuf,
    /// Output file; its extension says what to make where it is clear (.vti, .npy, .vtu: a
    /// level set; .stl, .obj, .off: a mesh; .xyz, .csv: points; .ply and .vtp: a mesh from a
    /// level set or a mesh, points from points; --to decides otherwise).
    #[arg(short, long, value_name = "FILE")]
    pub output: PathBuf,
    /// What to make (default: from the output's extension).
    #[arg(long, value_enum, value_name = "WHAT")]
    pub to: Option<Target>,
    /// Read every input as this format whatever its extension.
    #[arg(long, value_name = "EXT")]
    pub input_format: Option<String>,
    /// Read a .ply file's vertices as a point cloud (faces are ignored).
    #[arg(long)]
    pub points: bool,
    #[command(flatten)]
    pub conversion: ConversionArgs,
    #[command(flatten)]
    pub level_set: LevelSetInputArgs,
    #[command(flatten)]
    pub mesh: MeshInputArgs,
    #[command(flatten)]
    pub vtk: VtkArgs,
}

/// What `--to` or the output's extension asks for, given the input's representation.
fn target_of(args: &ConvertArgs, input: Target) -> Result<Target, Failure> {
    let path = &args.output;
    let format = curvkit::io::format_for(path).map_err(|_| {
        Failure::usage(format!(
            "{}: unknown output format `.{}`",
            path.display(),
            curvkit::io::extension(path)
        ))
    })?;
    let can = |t: Target| match t {
        Target::LevelSet => writes_level_set(path),
        Target::Mesh => format.writers.mesh.is_some(),
        Target::Points => format.writers.points.is_some(),
    };
    let target = match args.to {
        Some(t) => t,
        None => {
            let possible: Vec<Target> = [Target::LevelSet, Target::Mesh, Target::Points]
                .into_iter()
                .filter(|t| can(*t))
                .collect();
            match possible.as_slice() {
                [] => {
                    return Err(Failure::usage(format!(
                        "{}: curvkit cannot convert to `.{}` files",
                        path.display(),
                        curvkit::io::extension(path)
                    )));
                }
                [only] => *only,
                several if several.contains(&input) && input == Target::Points => input,
                several if several.contains(&Target::Mesh) => Target::Mesh,
                several => several[0],
            }
        }
    };
    if can(target) {
        Ok(target)
    } else {
        Err(unwritable(path, target))
    }
}

pub fn run(args: &ConvertArgs, quiet: bool) -> Result<(), Failure> {
    let kind = crate::commands::curvature::plan::kind_of(
        &args.input,
        args.input_format.as_deref(),
        args.points,
    )?;
    let target = target_of(args, Target::of(kind))?;
    if Target::of(kind) == Target::Points && target != Target::Points {
        return Err(points_become_nothing_else(&args.input, target));
    }
    let given_level_set_options = args.conversion.spacing.is_some()
        || args.conversion.band.is_some()
        || args.conversion.winding_number;
    if given_level_set_options && !(target == Target::LevelSet && Target::of(kind) == Target::Mesh)
    {
        return Err(Failure::usage(
            "--spacing, --band and --winding-number set how a mesh becomes a level set",
        ));
    }
    output::check_outputs(std::slice::from_ref(&args.input), &[args.output.as_path()])?;
    let progress = BarProgress::new(!quiet);
    let start = Instant::now();
    progress.spinner("reading");
    let (surface, input) = read(&args.input, kind, &args.level_set, &args.mesh, &progress)?;
    curvkit::Progress::finish(&progress);
    let read_time = start.elapsed();
    let start = Instant::now();
    progress.spinner("converting");
    let converted = convert(surface, target, &args.conversion, &args.input)?;
    curvkit::Progress::finish(&progress);
    let convert_time = start.elapsed();
    let start = Instant::now();
    progress.spinner("writing");
    write(&converted, &args.output, &args.vtk)?;
    curvkit::Progress::finish(&progress);
    if !quiet {
        print_summary(
            &input,
            &converted,
            &args.output,
            [read_time, convert_time, start.elapsed()],
        );
    }
    Ok(())
}

fn print_summary(input: &str, converted: &Surface, output: &Path, times: [Duration; 3]) {
    println!("input      {input}");
    println!("output     {} ({})", output.display(), converted.describe());
    let [read, convert, write] = times.map(|t| t.as_secs_f64());
    println!("time       read {read:.3} s, convert {convert:.3} s, write {write:.3} s");
}
