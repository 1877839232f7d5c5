//! The `curvkit` command: curvature of level-set grids, triangle meshes and point clouds from
//! the command line.
//!
//! Layout: one module per subcommand under `commands/`, a shared summary printer (`summary`), a
//! progress-bar adapter for the library's `Progress` (`progress`), output writers by extension
//! (`output`), help texts and messages from the library's format table (`formats`) and the
//! one-line failure report (`failure`).

mod commands;
mod failure;
mod formats;
mod output;
mod plots;
mod progress;
mod raster;
mod summary;

use clap::parser::ValueSource;
use clap::{ArgMatches, CommandFactory, FromArgMatches, Parser, Subcommand, error::ErrorKind};

use commands::{convert, curvature, detect, normals, reinit, render, shape, validate};

const LONG_ABOUT: &str = "\
curvkit measures the curvature of discretized surfaces and writes one result type for all of
them: per surface sample the mean curvature H = (κ1 + κ2)/2, the Gaussian curvature K = κ1 κ2,
the principal curvatures κ1 ≥ κ2, the outward normal and a Quality flag (0 = good). Normals
point outward, so a sphere of radius R has H = +1/R and K = 1/R²; a concave pit has H < 0.
Curvatures are in inverse world units.

Level sets are negative inside the material, positive outside, the surface is φ = 0.

Examples:
  Make a signed-distance sphere of radius 10 on a grid of spacing 0.25:
    curvkit shape sphere --radius 10 --spacing 0.25 -o sphere.vti
  Its curvature, written for ParaView (expect H ≈ 0.1, K ≈ 0.01):
    curvkit curvature sphere.vti -o sphere.vtp
  The bundled example with another estimator:
    curvkit curvature examples/data/torus.vti --method variation-of-normal -o torus.vtp
  A NumPy array phi[i, j, k] sampled at (x0 + iΔx, y0 + jΔx, z0 + kΔx):
    curvkit curvature phi.npy --npy-origin -5,-5,-5 --npy-spacing 0.1 -o phi.vtp

Exit status: 0 on success, 2 on bad usage, 1 on bad input or failure (with one line on stderr
naming the file and the problem).";

/// `curvkit curvature --help` before its list of input formats.
const CURVATURE_ABOUT_HEAD: &str = "\
Estimate curvature at the surface samples of INPUT and write them to a .vtp file with point
data MeanCurvature, GaussianCurvature, PrincipalCurvature1, PrincipalCurvature2, Normals,
Quality (bit flags; their names are in the file's field data and header comment), and for level
sets SamplePosition (the grid point) and LevelSetValue (φ there). Points sit on the surface
(grid points projected onto φ = 0). Prints a summary: samples, min/mean/max of H and K over the
valid samples, flagged samples by Quality bit, and time.

";

/// `curvkit curvature --help` after its list of input formats.
const CURVATURE_ABOUT_TAIL: &str = "\
A point-cloud sample is each point: a degree-2 (--degree up to 4) jet fitted to its k nearest
neighbours (-k, default 20) or those within --radius, in its PCA frame, gives κ1, κ2 with
directions, H and K; extra point data JetResidual, JetCondition, NeighbourhoodRadius,
SurfaceVariation. Normals are oriented by --orient (default: the file's normals, else outward
over a minimum spanning tree).

A mesh sample is each vertex: by default the discrete operators (mixed Voronoi area, cotangent
Laplace-Beltrami H, angle-deficit K), or with --method tensor a curvature tensor with
principal directions; the triangles are written too.

A level-set sample is a grid point where φ = 0 or next to a sign change of φ (the nearer end of
each crossed grid edge); --sampling viennals takes every point with |φ| ≤ Δx/2 instead, as
ViennaLS does. Samples whose stencil leaves the grid are flagged incomplete-stencil, with zero
values.

Examples:
  curvkit curvature examples/data/torus.vti -o torus.vtp
  curvkit curvature sphere.vti --method shape-operator -o sphere.vtp
  curvkit curvature phi.npy --npy-origin 0,0,0 --npy-spacing 0.5 -o phi.vtp
  curvkit curvature examples/data/bunny.ply -o bunny-mesh.vtp
  curvkit curvature examples/data/bunny.xyz -k 20 --degree 2 -o bunny.vtp
  curvkit curvature scan.pts --radius 0.05 --viewpoint 0,0,2 -o scan.vtp";

/// `curvkit curvature --help` on several inputs and safe writing.
const BATCH_ABOUT: &str = "\
Several inputs: `curvkit curvature a.vti b.ply c.xyz -O DIR` writes DIR/a.vti.vtp, DIR/b.ply.vtp,
DIR/c.xyz.vtp (detect: also INPUT.regions.json and INPUT.boxes.vtu). Every input is tried; the
failures are listed at the end (exit 1). An option applies to the inputs it fits and is refused
(exit 2) only when it fits none; --summary FILE.csv or FILE.json gets one row per input.

Outputs are written to .NAME.curvkit-PID.tmp beside them and renamed into place when complete;
such a file left by a killed run is removed by the next run writing to that folder once its
process is gone (or after 24 hours). An output that is one of the inputs is refused.";

/// `curvkit detect --help`.
const DETECT_ABOUT: &str = "\
Find the parts of a surface that need a finer resolution. INPUT is read and its curvature
estimated exactly as `curvkit curvature` does (same formats and estimator options); then every
sample is classified and flagged, and the flagged samples are grouped into refinement regions
and boxes an adaptive simulator can take as they are.

Written: -o FILE (.vtp or .ply) with the curvature point data plus FeatureMarkers (0/1),
RegionId (0 = in no region), SurfaceType (0 invalid, 1 peak, 2 ridge, 3 saddle-ridge, 4 flat,
5 minimal, 6 saddle-valley, 7 valley, 8 pit; names in the file's field data), ShapeIndex and
Curvedness; --regions FILE, JSON with every region (bounding box, sample counts, max |H| and
|K|, suggested spacing and refinement level), the Berger-Rigoutsos boxes of the refined level
and, for level sets, the 8³ tiles to refine (schema in docs/regions.schema.json); --boxes
FILE.vtu, the boxes as hexahedra for ParaView. Nothing is written unless everything is.

Detectors: --detector curvature (default) flags, by default, samples whose smallest radius of
curvature spans fewer than --cells N = 4 sample spacings (Δx: the grid spacing, the median mesh
edge or the median nearest-neighbour distance); --threshold T flags |H| > T or |K| > T² instead
(Lenz et al. 2023, ViennaLS's DetectFeatures; --no-gaussian-test drops the K test), and
--threshold auto derives T from the field. --detector normal-angle flags samples with a
neighbour whose normal differs by more than --angle degrees (level sets: the 3×3×3 box of grid
points, --box 5 for 5×5×5; meshes: the 1-ring; point clouds: the k neighbours).

Examples:
  curvkit detect examples/data/trench.vti -o trench.vtp --regions trench.json --boxes trench.vtu
  curvkit detect phi.npy --npy-origin 0,0,0 --npy-spacing 0.25 --threshold 1 \\
      --sampling viennals -o phi.vtp --regions phi.json
  curvkit detect part.stl --detector normal-angle --angle 20 -o part.vtp --regions part.json";

/// The long help of `curvkit curvature`, its input formats listed from the library's table.
fn curvature_long_about() -> String {
    format!(
        "{CURVATURE_ABOUT_HEAD}{}\n{CURVATURE_ABOUT_TAIL}\n\n{}\n{BATCH_ABOUT}",
        formats::input_formats_block(),
        formats::quality_bits_block()
    )
}

#[derive(Parser)]
#[command(
    name = "curvkit",
    version,
    about = "Curvature of level-set grids, triangle meshes and point clouds, written for ParaView",
    long_about = LONG_ABOUT
)]
struct Cli {
    /// Print nothing but errors: no progress bars, no summary.
    #[arg(short, long, global = true)]
    quiet: bool,
    /// Print the process's peak resident memory on stderr when the command ends (Linux: the
    /// kernel's high-water mark, VmHWM), to size machines for big inputs.
    #[arg(short, long, global = true)]
    verbose: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Write an analytic shape as a level-set grid (formats listed from the library's table).
    #[command(about = formats::shape_about(), long_about = "\
Write an analytic shape as a level-set grid: its signed distance (negative inside) sampled on a
uniform grid that covers the shape plus a margin, clipped to a narrow band, or with --implicit
its implicit function. The shapes with sharp features (trench, box, step, rounded-trench, via)
can be rotated (--rotate, --axis) and also written as a conforming mesh or a point cloud (--as;
by default what the output's extension holds, a level set first). Lengths are world units.

Examples:
  curvkit shape sphere --radius 10 --spacing 0.25 -o sphere.vti
  curvkit shape torus --major 6 --minor 2 --spacing 0.2 -o torus.vti
  curvkit shape sphere --radius 10 --spacing 0.25 --implicit -o sphere-implicit.vti
  curvkit shape circle --radius 5 --spacing 0.1 -o circle.vti
  curvkit shape trench --spacing 0.1 -o trench.vti
  curvkit shape via --radius 0.5 --rotate 30 --axis 1,0,0 --spacing 0.05 -o via.ply
  curvkit shape box --half-sizes 1,0.5,0.5 --spacing 0.1 --as points -o box.xyz")]
    Shape(shape::ShapeArgs),
    /// Estimate curvature at the surface samples of a file and write them as VTK PolyData.
    // Negative numbers are values, so `--radius -1` reports a bad radius rather than an
    // unknown option `-1`.
    #[command(
        allow_negative_numbers = true,
        long_about = curvature_long_about()
    )]
    Curvature(curvature::CurvatureArgs),
    /// Find the parts of a surface that need a finer resolution: feature flags, surface types
    /// and refinement regions with AMR boxes.
    #[command(
        allow_negative_numbers = true,
        long_about = DETECT_ABOUT
    )]
    Detect(detect::DetectArgs),
    /// Estimate oriented normals of a point cloud and write them (formats listed from the
    /// library's table).
    #[command(
        about = formats::normals_about(),
        allow_negative_numbers = true,
        long_about = "\
Estimate a normal per point of a point cloud: principal component analysis of its k nearest
neighbours (or those within --radius), optionally refined by a jet fit (--jet-degree), given a
consistent sign (--orient: the file's normals if it has them, else a minimum spanning tree
that makes closed surfaces point outward). Points with an ambiguous normal (isotropic or
collinear neighbourhood, or a sign reached across a sharp edge) are flagged ambiguous-normal.

Examples:
  curvkit normals examples/data/bunny.xyz -o bunny-normals.xyz
  curvkit normals scan.pts --viewpoint 0,0,1.5 -o scan-normals.ply
  curvkit normals cloud.csv -k 30 --jet-degree 2 -o cloud-normals.vtp"
    )]
    Normals(normals::NormalsArgs),
    /// Convert a surface to another representation: a level set to a mesh or points, a mesh
    /// to a level set or points, or to another file format.
    #[command(
        allow_negative_numbers = true,
        long_about = "\
Convert a surface to another representation, so that every method runs on every input:
  level set → mesh     marching cubes with the asymptotic decider (closed, welded, outward)
  level set → points   surface samples projected onto the zero crossing, with normals
  mesh → level set     narrow-band signed distance (--spacing, --band; --winding-number for
                       open or cracked meshes)
  mesh → points        the vertices with their normals
What to make follows the output's extension (.vti .npy .vtu: level set; .stl .obj .off: mesh;
.xyz .csv: points; .ply .vtp: a mesh, or points from points) or --to. Converting within one
representation changes the file format. Point clouds become no mesh or level set: that is a
surface reconstruction (docs/conversions.md).

Examples:
  curvkit convert sphere.vti -o sphere.ply
  curvkit convert examples/data/bunny.ply --spacing 0.1 -o bunny.vti
  curvkit convert sphere.vti --to points -o sphere.xyz"
    )]
    Convert(convert::ConvertArgs),
    /// Reinitialize a level set to a signed-distance function in a narrow band.
    #[command(long_about = "\
Make a level set a signed-distance function (|∇φ| = 1) in a narrow band of --band voxels,
keeping its zero level set where it is: fast marching (second order by default) from sub-cell
distances at the interface (docs/reinitialization.md). The Shape Operator needs a distance
function, and level sets from simulators or implicit functions often are not one. Prints
||∇φ| − 1| over the band before and after.

Examples:
  curvkit shape sphere --radius 10 --spacing 0.25 --implicit -o implicit.vti
  curvkit reinit implicit.vti -o sphere.vti
  curvkit reinit big.vti --band 5 -o big-band.vtu")]
    Reinit(reinit::ReinitArgs),
    /// Measure every estimator against analytic shapes and check the stored accuracy bounds.
    #[command(long_about = "\
Run every estimator (level set: General Formula, Shape Operator, Variation of Normal, on
signed distances, on |x|² − R² and after reinitialization; mesh: operators, tensor, fit and auto
on regular, sliver and torus meshes; points: jets of degree 2–4, with and without noise) on
analytic shapes at a ladder of resolutions. Writes DIR/report.md and DIR/results.csv: mean and
max errors of H, K, κ1, κ2, principal-direction angle, the convergence order and the speed.
Exits 1 when an error or order leaves the bounds stored with this version
(docs/validation.md).

Examples:
  curvkit validate --quick -o validation
  curvkit validate -o docs/validation")]
    Validate(validate::ValidateArgs),
    /// Draw a curvkit output as a PNG, coloured by a field, without ParaView.
    #[command(long_about = "\
Draw a curvkit output (.vtp mesh or points, .ply mesh) as a PNG: a perspective, shaded view,
coloured by a point-data field (default MeanCurvature) with a diverging map centred on zero and
a labelled colour bar; FeatureMarkers drawn as dark dots, and with --regions the refinement
boxes of `curvkit detect --regions` as outlines. Meshes are shaded triangles, points (and
level-set samples) shaded splats. Runs headless.

Examples:
  curvkit curvature examples/data/bunny.ply -o bunny.vtp
  curvkit render bunny.vtp -o bunny.png
  curvkit detect examples/data/trench.vti -o trench.vtp --regions trench.json
  curvkit render trench.vtp --regions trench.json --view 30,40 -o trench.png")]
    Render(render::RenderArgs),
}

/// Lets a closed stdout end the process as Unix tools end (`curvkit … | head`): Rust ignores
/// SIGPIPE, so the next summary line would fail to print and panic instead.
fn die_quietly_on_closed_pipe() {
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of one signal before any thread is started.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

fn main() {
    die_quietly_on_closed_pipe();
    let matches = Cli::command()
        .try_get_matches()
        .unwrap_or_else(|error| usage_exit(error));
    let mut cli = Cli::from_arg_matches(&matches).unwrap_or_else(|error| usage_exit(error));
    match (&mut cli.command, matches.subcommand()) {
        (Command::Curvature(args), Some((_, sub))) => args.given = given_on_command_line(sub),
        (Command::Detect(args), Some((_, sub))) => {
            args.curvature.given = given_on_command_line(sub);
        }
        (Command::Normals(args), Some((_, sub))) => args.given = given_on_command_line(sub),
        _ => {}
    }
    let result = match &cli.command {
        Command::Shape(args) => shape::run(args, cli.quiet),
        Command::Curvature(args) => curvature::run(args, cli.quiet),
        Command::Detect(args) => detect::run(args, cli.quiet),
        Command::Normals(args) => normals::run(args, cli.quiet),
        Command::Convert(args) => convert::run(args, cli.quiet),
        Command::Reinit(args) => reinit::run(args, cli.quiet),
        Command::Validate(args) => validate::run(args, cli.quiet),
        Command::Render(args) => render::run(args, cli.quiet),
    };
    if cli.verbose {
        match peak_memory() {
            Some(bytes) => eprintln!(
                "curvkit: peak resident memory {:.1} MiB",
                bytes as f64 / f64::from(1u32 << 20)
            ),
            None => eprintln!("curvkit: peak resident memory not known on this system"),
        }
    }
    if let Err(failure) = result {
        if failure.is_usage() {
            eprintln!("curvkit: {failure} (see --help)");
            std::process::exit(2);
        }
        eprintln!("curvkit: {failure}");
        std::process::exit(1);
    }
}

/// The process's peak resident set size in bytes, from the `VmHWM` line of
/// `/proc/self/status` (Linux); `None` where there is no such file.
fn peak_memory() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find_map(|l| l.strip_prefix("VmHWM:"))?;
    let kib: u64 = line.trim().strip_suffix("kB")?.trim().parse().ok()?;
    Some(kib * 1024)
}

/// The ids of the options the user typed (not those left at their defaults), so that a command
/// can refuse options that do not apply to its input instead of ignoring them.
fn given_on_command_line(matches: &ArgMatches) -> Vec<String> {
    matches
        .ids()
        .filter(|id| {
            matches!(
                matches.try_get_raw(id.as_str()),
                Ok(Some(_)) if matches.value_source(id.as_str()) == Some(ValueSource::CommandLine)
            )
        })
        .map(|id| id.to_string())
        .collect()
}

/// Help and version go to stdout as clap prints them; a usage error becomes the one stderr
/// line every curvkit failure is (scripts and CI logs grep it), exit code 2.
fn usage_exit(error: clap::Error) -> ! {
    if matches!(
        error.kind(),
        ErrorKind::DisplayHelp
            | ErrorKind::DisplayVersion
            | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
    ) {
        error.exit();
    }
    eprintln!("curvkit: {}", one_line(&error.render().to_string()));
    std::process::exit(2);
}

/// clap's message on one line: its first line without the `error: ` prefix, then what it lists
/// below (missing arguments, possible values) and its tip, if any; the usage block and the
/// pointer to --help after them are dropped (the line ends with its own).
fn one_line(rendered: &str) -> String {
    let mut lines = rendered
        .lines()
        .map(str::trim)
        .take_while(|l| !l.starts_with("Usage:") && !l.starts_with("For more information"))
        .filter(|l| !l.is_empty());
    let first = lines.next().unwrap_or("bad usage");
    let mut line = first.strip_prefix("error: ").unwrap_or(first).to_string();
    let mut listed = 0;
    for more in lines {
        if let Some(tip) = more.strip_prefix("tip: ") {
            line.push_str("; ");
            line.push_str(tip);
        } else {
            line.push_str(if listed == 0 { " " } else { ", " });
            line.push_str(more);
            listed += 1;
        }
    }
    line.push_str(" (see --help)");
    line
}
