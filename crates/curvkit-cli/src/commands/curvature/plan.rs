//! Checking a `curvkit curvature` or `curvkit detect` command line against its inputs and
//! outputs before any work: a typo in an option or an output path must not cost the whole
//! estimate (or the first inputs of a batch) before it is reported.
//!
//! The plan is one [`Job`] per input: the input's representation (or why it has none), and the
//! outputs it will write. Options are checked against the inputs they fit: given for one input,
//! one that does not fit it is refused (exit 2); given for several, one that fits none of them is
//! refused, and each input's run takes only those that fit it ([`Job::args`]).

use std::path::{Path, PathBuf};

use clap::{Args, Command};
use curvkit::io::{FORMATS, Format, Representation, format_for};

use super::{CurvatureArgs, InputKind, Method, level_set, mesh, point_cloud};
use crate::commands::convert::{LEVEL_SET_OPTIONS, Target};
use crate::failure::Failure;
use crate::{formats, output};

/// One input of the command line and what it will write.
pub struct Job {
    /// The input file as given.
    pub input: PathBuf,
    /// Its representation, or why it cannot be read (reported as this input's failure).
    pub kind: Result<InputKind, Failure>,
    /// Its output files, the curvature field first.
    pub outputs: Vec<PathBuf>,
}

impl Job {
    /// The options of this job's run: the input set, the options that do not fit it dropped
    /// (a `--method` of level sets is not applied to the meshes of the same batch).
    pub fn args(&self, args: &CurvatureArgs, kind: InputKind) -> CurvatureArgs {
        let mut own = args.clone();
        own.input = self.input.clone();
        own.given.retain(|id| option_fits(args, id, kind));
        if !option_fits(args, "method", kind) {
            own.method = None;
        }
        own
    }
}

/// The jobs of the command line, every check that needs no reading done: the number of inputs
/// against `-o`, each input's format (`--input-format` or its extension), the options against
/// the inputs, the output extensions, and the output paths (not an input, not given twice, in a
/// folder that exists and is writable). `outputs` names a job's outputs from its input.
pub fn plan(
    args: &CurvatureArgs,
    outputs: impl Fn(&Path) -> Vec<PathBuf>,
) -> Result<Vec<Job>, Failure> {
    if args.output.is_some() && args.inputs.len() > 1 {
        return Err(Failure::usage(format!(
            "-o names one output, but {} inputs are given; write them to a folder with -O DIR",
            args.inputs.len()
        )));
    }
    let forced = args.input_format.as_deref().map(format_named).transpose()?;
    let jobs: Vec<Job> = args
        .inputs
        .iter()
        .map(|input| Job {
            input: input.clone(),
            kind: input_kind(input, forced, args.point_cloud.points),
            outputs: outputs(input),
        })
        .collect();
    if let [job] = jobs.as_slice() {
        if let Err(failure) = &job.kind {
            return Err(failure.clone());
        }
    }
    check_options_fit(args, &jobs)?;
    for job in &jobs {
        output::field_writer(&job.outputs[0])?;
    }
    output::check_vtk_options(&args.given, jobs.iter().flat_map(|j| &j.outputs))?;
    if let Some(summary) = &args.summary {
        super::batch::check_summary_extension(summary)?;
    }
    let written: Vec<&Path> = jobs
        .iter()
        .flat_map(|j| j.outputs.iter().map(PathBuf::as_path))
        .chain(args.summary.as_deref())
        .collect();
    output::check_outputs(&args.inputs, &written)?;
    Ok(jobs)
}

/// The format `--input-format EXT` names (with or without the dot, any case).
fn format_named(extension: &str) -> Result<&'static Format, Failure> {
    let wanted = extension.trim_start_matches('.').to_ascii_lowercase();
    FORMATS
        .iter()
        .find(|f| f.reader.is_some() && f.extensions.contains(&wanted.as_str()))
        .ok_or_else(|| {
            Failure::usage(format!(
                "--input-format `{extension}` is not a format curvkit reads ({})",
                formats::list(formats::readable)
            ))
        })
}

/// The representation of one input file of any command: read as the format `--input-format`
/// names when given, else by its extension; PLY files as points with `--points`.
pub fn kind_of(
    input: &Path,
    input_format: Option<&str>,
    points: bool,
) -> Result<InputKind, Failure> {
    let forced = input_format.map(format_named).transpose()?;
    input_kind(input, forced, points)
}

/// The representation of `input`: read as `forced` when given, else by its extension.
fn input_kind(
    input: &Path,
    forced: Option<&'static Format>,
    points: bool,
) -> Result<InputKind, Failure> {
    let format = match forced {
        Some(format) => format,
        None => format_by_extension(input)?,
    };
    InputKind::of(input, format, points)
}

/// The format of `input`'s extension, or a message that says how to name it.
fn format_by_extension(input: &Path) -> Result<&'static Format, Failure> {
    let readable = || formats::list(formats::readable);
    if input.extension().is_none() {
        return Err(Failure::file(
            input,
            format!(
                "has no extension to tell its format (curvkit reads {}); rename it or give \
                 --input-format EXT",
                readable()
            ),
        ));
    }
    format_for(input).map_err(|unknown| {
        Failure::file(
            input,
            format!(
                "unknown input format `.{}` (curvkit reads {}; --input-format EXT reads it as \
                 one of them)",
                unknown.extension,
                readable()
            ),
        )
    })
}

/// The options of each representation, by clap id, read from their `Args` structs so that a new
/// option is covered without a list to keep.
fn group_of(id: &str) -> Option<Group> {
    let has = |command: Command| command.get_arguments().any(|a| a.get_id().as_str() == id);
    if has(level_set::LevelSetArgs::augment_args(Command::new(
        "level-set",
    ))) {
        Some(Group::LevelSet)
    } else if has(mesh::MeshArgs::augment_args(Command::new("mesh"))) {
        Some(Group::Mesh)
    } else if has(point_cloud::PointCloudArgs::augment_args(Command::new(
        "points",
    ))) {
        Some(Group::PointCloud)
    } else {
        None
    }
}

/// The representation an option group belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Group {
    LevelSet,
    Mesh,
    PointCloud,
}

/// True for the level-set methods, false for the mesh ones.
fn is_level_set_method(method: Method) -> bool {
    matches!(
        method,
        Method::General | Method::ShapeOperator | Method::VariationOfNormal
    )
}

/// Whether the option with clap id `id` takes effect for an input of `kind`.
///
/// With `--as`, the options that read the file fit the input's representation and those of
/// the estimator fit the representation it is converted to.
fn option_fits(args: &CurvatureArgs, id: &str, kind: InputKind) -> bool {
    let format = kind.format();
    let is = |extension: &str| format.extensions.contains(&extension);
    let estimated = args.as_.unwrap_or(Target::of(kind));
    match (id, kind) {
        ("method", _) => match (args.method, estimated) {
            (None, _) => true,
            (Some(m), Target::LevelSet) => is_level_set_method(m),
            (Some(m), Target::Mesh) => !is_level_set_method(m),
            (Some(_), Target::Points) => false,
        },
        ("as_", _) => true,
        (id, _) if LEVEL_SET_OPTIONS.contains(&id) => {
            estimated == Target::LevelSet && Target::of(kind) == Target::Mesh
        }
        ("keep_orientation", _) => matches!(kind, InputKind::Mesh(_)),
        ("per_scan", _) => is("e57") && estimated == Target::Points,
        ("npy_origin" | "npy_spacing" | "npy_axes", _) => {
            matches!(kind, InputKind::LevelSet(_)) && is("npy")
        }
        ("array", _) => matches!(kind, InputKind::LevelSet(_)) && is("vti"),
        ("weld_tolerance", _) => matches!(kind, InputKind::Mesh(_)) && is("stl"),
        ("points", _) => {
            matches!(kind, InputKind::PointCloud(_))
                && format.representation() == Some(Representation::MeshOrPoints)
        }
        (id, _) if estimated == Target::Mesh && mesh::FIT_OPTIONS.contains(&id) => true,
        (id, _) => match group_of(id) {
            None => true,
            Some(group) => {
                group
                    == match estimated {
                        Target::LevelSet => Group::LevelSet,
                        Target::Mesh => Group::Mesh,
                        Target::Points => Group::PointCloud,
                    }
            }
        },
    }
}

/// What an option fits, for messages: "level-set grids", ".npy level sets", ….
fn scope(args: &CurvatureArgs, id: &str) -> &'static str {
    match id {
        "method" if args.method.is_some_and(is_level_set_method) => "level-set grids",
        "method" => "triangle meshes",
        "npy_origin" | "npy_spacing" | "npy_axes" => ".npy level sets",
        "array" => ".vti level sets",
        "weld_tolerance" => ".stl meshes",
        "keep_orientation" => "triangle meshes",
        "per_scan" => ".e57 scans read as points",
        id if LEVEL_SET_OPTIONS.contains(&id) => "meshes converted with --as level-set",
        "points" => ".ply files",
        id if mesh::FIT_OPTIONS.contains(&id) => "point clouds and triangle meshes",
        id => match group_of(id) {
            Some(Group::LevelSet) => "level-set grids",
            Some(Group::Mesh) => "triangle meshes",
            _ => "point clouds",
        },
    }
}

/// The option as typed: `--npy-spacing`, `-k/--neighbours`.
fn spelled(id: &str) -> String {
    let command = CurvatureArgs::augment_args(Command::new("curvature"));
    let long = command
        .get_arguments()
        .find(|a| a.get_id().as_str() == id)
        .and_then(|a| a.get_long())
        .unwrap_or(id);
    format!("--{long}")
}

/// Refuses every option that fits none of the inputs that could be recognised (for a single
/// input: that does not fit it), naming what it fits.
fn check_options_fit(args: &CurvatureArgs, jobs: &[Job]) -> Result<(), Failure> {
    let kinds: Vec<(&Path, InputKind)> = jobs
        .iter()
        .filter_map(|j| j.kind.as_ref().ok().map(|k| (j.input.as_path(), *k)))
        .collect();
    if kinds.is_empty() {
        return Ok(());
    }
    for id in &args.given {
        if kinds.iter().any(|(_, kind)| option_fits(args, id, *kind)) {
            continue;
        }
        let option = match (id.as_str(), args.method) {
            ("method", Some(m)) => format!(
                "--method {}",
                clap::ValueEnum::to_possible_value(&m)
                    .map(|v| v.get_name().to_string())
                    .unwrap_or_default()
            ),
            _ => spelled(id),
        };
        let what = scope(args, id);
        return Err(Failure::usage(match kinds.as_slice() {
            [(input, kind)] => format!(
                "{option} applies to {what}, but {} is a {} (.{})",
                input.display(),
                kind.name(),
                kind.format().extensions[0]
            ),
            _ => format!(
                "{option} applies to {what}, and none of the {} inputs is one",
                jobs.len()
            ),
        }));
    }
    Ok(())
}
