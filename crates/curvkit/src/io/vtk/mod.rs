//! VTK XML: ImageData (`.vti`) read and write, PolyData (`.vtp`) write and read,
//! UnstructuredGrid (`.vtu`) write for refinement boxes and for the band points of a sparse level
//! set.
//!
//! curvkit reads what VTK and ParaView write by default (appended raw or base64 binary,
//! zlib-compressed or not, UInt32 or UInt64 headers, either byte order) as well as ascii and
//! inline base64, and writes appended raw zlib-compressed data with UInt64 headers unless told
//! otherwise ([`VtkWriteOptions`]); LZ4-compressed data (`vtkLZ4DataCompressor`) is read and
//! written too. The XML part is read by a small parser of our own
//! (`xml.rs`): VTK files are not XML past the `_` that opens the appended binary section, so a
//! general XML crate would need the file split first anyway, and no dependency is needed.
//!
//! All values are converted to `f64` on reading, whatever their stored type.

mod band;
mod cells;
mod data;
mod file;
mod image;
mod legacy;
mod poly;
mod unstructured;
mod xml;

pub use band::{BAND_ARRAY, BAND_INDEX_ARRAY, band_vtu, write_band_vtu};
pub use data::{Compressor, HeaderType, ScalarType};
pub(crate) use file::read_bytes;
pub(crate) use image::parse_image_band;
pub use image::{ImageData, MAX_VTK_VALUES, parse_image_data, read_image_data, write_image_data};
pub use legacy::{LegacyVtk, legacy_dataset, parse_legacy_vtk, read_legacy_vtk};
pub use poly::{
    PolyData, names, parse_poly_data, read_poly_data, write_normals_poly_data, write_poly_data,
};
pub use unstructured::{
    box_names, boxes_vtu, parse_unstructured_grid, read_unstructured_grid, write_boxes_vtu,
};

use crate::Vec3;

impl VtkWriteOptions {
    /// The compressor binary data is written with: none for ascii.
    pub(crate) fn compressor(&self) -> Compressor {
        match self.encoding {
            Encoding::Ascii => Compressor::None,
            Encoding::Base64 | Encoding::Appended => self.compression,
        }
    }
}

/// One named point-data array: `components` values per point, point after point.
#[derive(Debug, Clone, PartialEq)]
pub struct DataArray {
    /// The array's `Name` attribute.
    pub name: String,
    /// Values per point (1 for scalars, 3 for vectors).
    pub components: usize,
    /// `components × points` values, point after point.
    pub values: Vec<f64>,
}

impl DataArray {
    /// The values as one 3-vector per point, for arrays of three components (normals, points).
    pub fn vectors(&self) -> Vec<Vec3> {
        self.values
            .chunks_exact(3)
            .map(|c| Vec3::new(c[0], c[1], c[2]))
            .collect()
    }
}

/// How array data is stored in a written file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Encoding {
    /// Numbers as text inside each `<DataArray>`: large and slow, but readable.
    Ascii,
    /// Base64 inside each `<DataArray>` (`format="binary"`).
    Base64,
    /// Raw bytes in one `<AppendedData encoding="raw">` section: ParaView's default, the
    /// smallest and fastest.
    #[default]
    Appended,
}

/// Settings for the VTK writers. The default is what ParaView writes: appended raw data,
/// zlib-compressed, UInt64 headers, Float64 values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VtkWriteOptions {
    /// Where and how the array data is stored.
    pub encoding: Encoding,
    /// How binary data is compressed (32 KiB blocks; zlib at level 1); ignored for ascii.
    pub compression: Compressor,
    /// Width of the block-size headers of binary data.
    pub header_type: HeaderType,
    /// Store floating-point arrays as Float32 (half the size, ~7 significant digits). A value
    /// beyond the Float32 range (±3.4e38) makes the write fail, naming the array.
    pub float32: bool,
    /// Which point-data arrays of a curvature field the `.vtp` writers write (all by default):
    /// leaving out what a user does not need saves its conversion, compression and disk space.
    pub arrays: PointArrays,
    /// Subtracted from every point and sample position a `.vtp` writer writes, and stored in its
    /// field data as [`names::POSITION_OFFSET`], which curvkit's readers add back. Why:
    /// georeferenced coordinates (a UTM easting of 500 000 m) keep only centimetres in Float32;
    /// relative to an offset near the data they keep the scan's own precision. Zero by default.
    pub position_offset: Vec3,
}

bitflags::bitflags! {
    /// The point-data arrays of a curvature `.vtp` file, for [`VtkWriteOptions::arrays`]; the
    /// points and cells are always written.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub struct PointArrays: u32 {
        /// `MeanCurvature`.
        const MEAN = 1 << 0;
        /// `GaussianCurvature`.
        const GAUSSIAN = 1 << 1;
        /// `PrincipalCurvature1` and `PrincipalCurvature2`.
        const PRINCIPAL = 1 << 2;
        /// `PrincipalDirection1` and `PrincipalDirection2`, where the field has them.
        const DIRECTIONS = 1 << 3;
        /// `Normals`.
        const NORMALS = 1 << 4;
        /// `Quality`.
        const QUALITY = 1 << 5;
        /// `SamplePosition`, where the field has it.
        const SAMPLE_POSITION = 1 << 6;
        /// The field's extra columns (`VertexArea`, `LevelSetValue`, …).
        const EXTRA = 1 << 7;
        /// The field's label columns (`FeatureMarkers`, `RegionId`, …).
        const LABELS = 1 << 8;
    }
}

impl Default for PointArrays {
    fn default() -> Self {
        PointArrays::all()
    }
}

impl Default for VtkWriteOptions {
    fn default() -> Self {
        VtkWriteOptions {
            encoding: Encoding::Appended,
            compression: Compressor::Zlib,
            header_type: HeaderType::UInt64,
            float32: false,
            arrays: PointArrays::all(),
            position_offset: Vec3::zeros(),
        }
    }
}
