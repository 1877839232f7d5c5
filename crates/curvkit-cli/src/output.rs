//! Writing results: the output format follows the file extension (through the library's format
//! table), the VTK options come from the command line.

use std::path::Path;

use clap::{Args, ValueEnum};
use curvkit::CurvatureField;
use curvkit::io::formats::FieldWriter;
use curvkit::io::vtk::{Encoding, HeaderType, VtkWriteOptions};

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

/// Options of every VTK file curvkit writes.
#[derive(Debug, Clone, Args)]
pub struct VtkArgs {
    /// How arrays are stored in the written VTK file.
    #[arg(long, value_enum, default_value_t, value_name = "HOW")]
    pub encoding: EncodingArg,
    /// Do not zlib-compress binary data (compression is on by default; ascii is never compressed).
    #[arg(long)]
    pub no_compress: bool,
    /// Store floating-point arrays as Float32 instead of Float64 (half the size, ~7 digits).
    #[arg(long)]
    pub float32: bool,
}

impl VtkArgs {
    pub fn options(&self) -> VtkWriteOptions {
        VtkWriteOptions {
            encoding: match self.encoding {
                EncodingArg::Appended => Encoding::Appended,
                EncodingArg::Base64 => Encoding::Base64,
                EncodingArg::Ascii => Encoding::Ascii,
            },
            compress: !self.no_compress,
            header_type: HeaderType::UInt64,
            float32: self.float32,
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
            Failure::file(
                path,
                format!(
                    "cannot write `.{}` files; curvkit writes curvature to {}",
                    curvkit::io::extension(path),
                    formats::list(formats::field_writable)
                ),
            )
        })
}

/// Writes `field` to `path`, with its triangles when the samples are mesh vertices.
pub fn write_field(path: &Path, field: &CurvatureField, vtk_args: &VtkArgs) -> Result<(), Failure> {
    field_writer(path)?(path, field, &vtk_args.options()).for_file(path)
}
