//! Writing results: the output format follows the file extension (through the library's format
//! table), the VTK options come from the command line.

use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};
use curvkit::io::atomic::check_writable;
use curvkit::io::formats::FieldWriter;
use curvkit::io::vtk::{Compressor, Encoding, HeaderType, PointArrays, VtkWriteOptions};
use curvkit::{CurvatureField, Vec3};

use crate::failure::{Failure, ForFile};
use crate::formats;

/// How VTK files store their arrays.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum EncodingArg {
    /// Raw binary in one appended section (ParaView's default; smallest, fastest).
    #[default]
    Appended,
    /// Base64 text inside each array.
    Base64,
    /// Numbers as text (large; for reading by eye).
    Ascii,
}

/// How VTK files compress their binary data.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum CompressArg {
    /// zlib at level 1 (`vtkZLibDataCompressor`): what every VTK reader takes.
    #[default]
    Zlib,
    /// LZ4 (`vtkLZ4DataCompressor`, read by VTK 8.1 and ParaView 5.5 on): faster to write and
    /// read, files somewhat larger (12 % on the bundled torus example).
    Lz4,
    /// No compression: the largest files, the fastest on a fast disk.
    None,
}

/// The point-data arrays `--fields` picks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FieldArg {
    /// MeanCurvature.
    Mean,
    /// GaussianCurvature.
    Gaussian,
    /// PrincipalCurvature1 and PrincipalCurvature2.
    Principal,
    /// PrincipalDirection1 and PrincipalDirection2 (where the estimator gives them).
    Directions,
    /// Normals.
    Normals,
    /// Quality.
    Quality,
    /// SamplePosition (level sets: the grid point of each sample).
    SamplePosition,
    /// The estimator's extra columns (VertexArea, LevelSetValue, …).
    Extra,
    /// Classification columns (FeatureMarkers, RegionId, SurfaceType).
    Labels,
}

impl FieldArg {
    fn arrays(self) -> PointArrays {
        match self {
            FieldArg::Mean => PointArrays::MEAN,
            FieldArg::Gaussian => PointArrays::GAUSSIAN,
            FieldArg::Principal => PointArrays::PRINCIPAL,
            FieldArg::Directions => PointArrays::DIRECTIONS,
            FieldArg::Normals => PointArrays::NORMALS,
            FieldArg::Quality => PointArrays::QUALITY,
            FieldArg::SamplePosition => PointArrays::SAMPLE_POSITION,
            FieldArg::Extra => PointArrays::EXTRA,
            FieldArg::Labels => PointArrays::LABELS,
        }
    }
}

/// Options of every VTK file curvkit writes.
#[derive(Debug, Clone, Args)]
pub struct VtkArgs {
    /// How arrays are stored in the written VTK file.
    #[arg(long, value_enum, default_value_t, value_name = "HOW")]
    pub encoding: EncodingArg,
    /// How binary data is compressed (ascii is never compressed).
    #[arg(long, value_enum, default_value_t, value_name = "HOW")]
    pub compress: CompressArg,
    /// Do not compress binary data: the same as --compress none.
    #[arg(long, conflicts_with = "compress")]
    pub no_compress: bool,
    /// Store floating-point arrays as Float32 instead of Float64 (half the size, ~7 digits).
    #[arg(long)]
    pub float32: bool,
    /// Write only these point-data arrays of a .vtp (comma-separated; default all): less to
    /// convert, compress and store. Points and cells are always written.
    #[arg(long, value_enum, value_delimiter = ',', value_name = "LIST")]
    pub fields: Vec<FieldArg>,
    /// Subtract X,Y,Z from every point and sample position written to a .vtp, and store it in
    /// the file's field data as PositionOffset (curvkit's readers add it back): with --float32,
    /// georeferenced coordinates keep the data's own precision instead of ~7 digits of the
    /// easting.
    #[arg(long, value_name = "X,Y,Z", value_parser = crate::commands::parse_vec3,
          allow_hyphen_values = true)]
    pub offset: Option<Vec3>,
}

impl VtkArgs {
    pub fn options(&self) -> VtkWriteOptions {
        VtkWriteOptions {
            encoding: match self.encoding {
                EncodingArg::Appended => Encoding::Appended,
                EncodingArg::Base64 => Encoding::Base64,
                EncodingArg::Ascii => Encoding::Ascii,
            },
            compression: match (self.no_compress, self.compress) {
                (true, _) | (false, CompressArg::None) => Compressor::None,
                (false, CompressArg::Zlib) => Compressor::Zlib,
                (false, CompressArg::Lz4) => Compressor::Lz4,
            },
            header_type: HeaderType::UInt64,
            float32: self.float32,
            arrays: if self.fields.is_empty() {
                PointArrays::all()
            } else {
                self.fields.iter().map(|f| f.arrays()).collect()
            },
            position_offset: self.offset.unwrap_or_else(Vec3::zeros),
        }
    }
}

/// The writer of a curvature field to `path`, by its extension; checked before any work is
/// done, so that a typo in `-o` does not cost the whole estimate.
pub fn field_writer(path: &Path) -> Result<FieldWriter, Failure> {
    curvkit::io::format_for(path)
        .ok()
        .and_then(|f| f.writers.field)
        .ok_or_else(|| {
            unwritable(
                path,
                format!(
                    "cannot write `.{}` files; curvkit writes curvature to {}",
                    curvkit::io::extension(path),
                    formats::list(formats::field_writable)
                ),
            )
        })
}

/// A wrong output extension is bad usage (exit 2), reported before any work.
fn unwritable(path: &Path, message: String) -> Failure {
    Failure::usage(format!("{}: {message}", path.display()))
}

/// Checks the output paths of a run before any work: none is one of the inputs (also through
/// another spelling of the same file: `./a.ply`, a symbolic link, a hard link), none is given
/// twice (bad usage, exit 2), and each can be created in its folder (exit 1 otherwise).
pub fn check_outputs(inputs: &[PathBuf], outputs: &[&Path]) -> Result<(), Failure> {
    let inputs: Vec<FileIdentity> = inputs.iter().map(|i| FileIdentity::of(i)).collect();
    let mut seen: Vec<FileIdentity> = Vec::new();
    for output in outputs {
        let identity = FileIdentity::of(output);
        if inputs.iter().any(|i| i.same(&identity)) {
            return Err(Failure::usage(format!(
                "{} is an input; writing a result over it would destroy it",
                output.display()
            )));
        }
        if seen.iter().any(|s| s.same(&identity)) {
            return Err(Failure::usage(format!(
                "{} is given for two outputs; give each its own file",
                output.display()
            )));
        }
        seen.push(identity);
    }
    for output in outputs {
        check_writable(output).map_err(|e| Failure::file(output, e))?;
    }
    Ok(())
}

/// What makes two paths the same file: the canonical path (the folder's, for a file that does
/// not exist yet), and on Unix the device and inode of an existing file, which hard links share.
struct FileIdentity {
    path: PathBuf,
    inode: Option<(u64, u64)>,
}

impl FileIdentity {
    fn of(path: &Path) -> FileIdentity {
        let canonical = std::fs::canonicalize(path).unwrap_or_else(|_| {
            let folder = match path.parent() {
                Some(p) if !p.as_os_str().is_empty() => p,
                _ => Path::new("."),
            };
            let folder = std::fs::canonicalize(folder).unwrap_or_else(|_| folder.to_path_buf());
            folder.join(path.file_name().unwrap_or_default())
        });
        FileIdentity {
            path: canonical,
            inode: inode(path),
        }
    }

    fn same(&self, other: &FileIdentity) -> bool {
        self.path == other.path || (self.inode.is_some() && self.inode == other.inode)
    }
}

#[cfg(unix)]
fn inode(path: &Path) -> Option<(u64, u64)> {
    use std::os::unix::fs::MetadataExt;
    std::fs::metadata(path).ok().map(|m| (m.dev(), m.ino()))
}

#[cfg(not(unix))]
fn inode(_: &Path) -> Option<(u64, u64)> {
    None
}

/// `--encoding`, `--compress`, `--no-compress`, `--float32`, `--fields` and `--offset` shape VTK
/// files only: refused when no output is one.
pub fn check_vtk_options<'a>(
    given: &[String],
    outputs: impl IntoIterator<Item = &'a PathBuf>,
) -> Result<(), Failure> {
    let vtk_option = [
        "encoding",
        "compress",
        "no_compress",
        "float32",
        "fields",
        "offset",
    ]
    .into_iter()
    .find(|id| given.iter().any(|g| g == id));
    let Some(id) = vtk_option else {
        return Ok(());
    };
    let any_vtk = outputs.into_iter().any(|o| {
        let extension = curvkit::io::extension(o);
        extension.len() == 3 && extension.starts_with("vt")
    });
    if any_vtk {
        return Ok(());
    }
    Err(Failure::usage(format!(
        "--{} shapes VTK files (.vtp, .vtu), and no output is one",
        id.replace('_', "-")
    )))
}

/// Writes `field` to `path`, with its triangles when the samples are mesh vertices.
pub fn write_field(path: &Path, field: &CurvatureField, vtk_args: &VtkArgs) -> Result<(), Failure> {
    field_writer(path)?(path, field, &vtk_args.options()).for_file(path)
}
