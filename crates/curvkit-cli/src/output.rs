//! Writing results: the output format follows the file extension, the VTK options come from
//! the command line.

use std::path::Path;

use clap::{Args, ValueEnum};
use curvkit::CurvatureField;
use curvkit::io::ply;
use curvkit::io::vtk::{self, Encoding, HeaderType, VtkWriteOptions};

use crate::failure::{Failure, ForFile};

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

/// Formats a curvature field can be written in, by extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FieldFormat {
    /// VTK XML PolyData.
    Vtp,
    /// PLY, binary little endian: curvature fields as vertex properties.
    Ply,
}

/// Extensions [`field_format`] knows, for messages.
pub const FIELD_EXTENSIONS: &str = ".vtp, .ply";

/// The lower-case extension of `path`, without the dot.
pub fn extension(path: &Path) -> String {
    path.extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase()
}

/// The format to write a curvature field to `path` in; checked before any work is done.
pub fn field_format(path: &Path) -> Result<FieldFormat, Failure> {
    match extension(path).as_str() {
        "vtp" => Ok(FieldFormat::Vtp),
        "ply" => Ok(FieldFormat::Ply),
        other => Err(Failure::file(
            path,
            format!(
                "cannot write `.{other}` files; curvkit writes curvature to {FIELD_EXTENSIONS}"
            ),
        )),
    }
}

/// Writes `field` to `path` (triangles for meshes, `None` for point samples).
pub fn write_field(
    path: &Path,
    field: &CurvatureField,
    triangles: Option<&[[u32; 3]]>,
    vtk_args: &VtkArgs,
) -> Result<(), Failure> {
    match field_format(path)? {
        FieldFormat::Vtp => {
            vtk::write_poly_data(path, field, triangles, &vtk_args.options()).for_file(path)
        }
        FieldFormat::Ply => ply::write_ply(
            path,
            &ply::PlyData::from_field(field, triangles),
            ply::PlyFormat::BinaryLittleEndian,
        )
        .for_file(path),
    }
}
