//! The one table of file formats: which extensions curvkit knows, what each yields when read and
//! what it can be written with, and the functions that do it.
//!
//! Every dispatch on a file name goes through [`format_for`] and [`FORMATS`] — the library's
//! [`read_mesh`](super::mesh_formats::read_mesh),
//! [`read_point_cloud`](super::point_formats::read_point_cloud),
//! [`read_level_set`](super::level_set_formats::read_level_set) and writers as much as the
//! command line's detection, help texts and messages — so that an extension added here is
//! accepted, listed and described everywhere at once, and no two lists can disagree.

use std::fmt;
use std::path::{Path, PathBuf};

use super::e57::read_e57_points;
use super::las::read_las_points;
use super::level_set_formats::{
    LevelSetGrid, LevelSetReadOptions, LevelSetWriteOptions, read_lvst_grid, read_npy_grid,
    read_vdb_grid, read_vti_grid, write_npy_grid, write_vti_grid,
};
use super::mesh_formats::{
    MeshData, read_obj_mesh, read_off_mesh, read_ply_mesh, read_stl_mesh, write_obj_mesh,
    write_off_mesh, write_ply_mesh, write_stl_mesh,
};
use super::pcd::read_pcd_points;
use super::point_formats::{
    OrientedPoints, read_csv_points, read_ply_points, read_pts_points, read_xyz_points,
    write_csv_points, write_ply_points, write_vtp_points, write_xyz_points,
};
use super::stl::WeldTolerance;
use super::vtk::{VtkWriteOptions, write_poly_data};
use super::vtk_band::{
    BandFile, legacy_holds_band, read_legacy_band, read_vtu_band, vtu_holds_band,
};
use super::vtk_inputs::{
    read_legacy_grid, read_legacy_mesh, read_legacy_points, read_vtp_mesh, read_vtp_points,
    read_vtu_mesh, read_vtu_points,
};
use crate::surface::mesh::TriMesh;
use crate::surface::point_cloud::PointCloud;
use crate::{CurvatureField, Error, Progress, Result};

/// Reads a point cloud, advancing the progress as it goes where the format is read in chunks.
pub type PointCloudReader = fn(&Path, &dyn Progress) -> Result<PointCloud>;
/// Reads a triangle mesh; STL corners are welded with the tolerance, the others ignore it.
pub type MeshReader = fn(&Path, WeldTolerance) -> Result<MeshData>;
/// Reads a level-set grid, 2D or 3D as the file says.
pub type LevelSetReader = fn(&Path, &LevelSetReadOptions) -> Result<LevelSetGrid>;
/// Reads a narrow-band level set stored as its defined points only, 2D or 3D as the file says,
/// with the other per-point values the file stores.
pub type SparseLevelSetReader = fn(&Path) -> Result<BandFile>;
/// Tells from a file's contents whether it lists a narrow band (see [`Reader::MeshOrPoints`]).
pub type BandProbe = fn(&Path) -> bool;
/// Writes a curvature field: one point per sample, and the triangles when the samples are mesh
/// vertices ([`SampleAdjacency::Triangles`](crate::SampleAdjacency::Triangles) in the field's
/// adjacency). The VTK options apply to VTK files only.
pub type FieldWriter = fn(&Path, &CurvatureField, &VtkWriteOptions) -> Result<()>;
/// Writes a point cloud with normals and no curvature. The VTK options apply to VTK files only.
pub type PointsWriter = fn(&Path, &OrientedPoints<'_>, &VtkWriteOptions) -> Result<()>;
/// Writes a triangle mesh: its vertices and faces, nothing else.
pub type MeshWriter = fn(&Path, &TriMesh) -> Result<()>;
/// Writes a level-set grid.
pub type LevelSetWriter = fn(&Path, &LevelSetGrid, &LevelSetWriteOptions) -> Result<()>;

/// What a file of a format holds once read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Representation {
    /// Points, optionally with normals and per-point fields.
    PointCloud,
    /// Vertices and triangles.
    TriangleMesh,
    /// Either, at the caller's choice: a PLY file holds vertices and, optionally, faces, and only
    /// the caller knows whether the faces mean a surface or the vertices are scan points.
    MeshOrPoints,
    /// Values on a uniform grid, 2D or 3D as the file says.
    LevelSet,
}

/// How a format is read; the variant is the representation it yields.
#[derive(Debug, Clone, Copy)]
pub enum Reader {
    /// A point cloud (text columns, PLY vertices).
    PointCloud(PointCloudReader),
    /// A triangle mesh, polygons fan-triangulated.
    Mesh(MeshReader),
    /// Both readers of a file that may be taken as a mesh or as points.
    MeshOrPoints {
        /// The file's faces over its vertices.
        mesh: MeshReader,
        /// The file's vertices alone.
        points: PointCloudReader,
        /// For a format whose files hold either a surface or a grid (legacy `.vtk`), the grid's
        /// reader; which one a file holds is in its header
        /// ([`legacy_holds_grid`](super::vtk_inputs::legacy_holds_grid)).
        level_set: Option<LevelSetReader>,
        /// For a format whose files may also list a narrow band point by point (`.vtu`, legacy
        /// `.vtk`: ViennaLS's exports and curvkit's band files), the band's reader and the test
        /// that tells such a file from a surface ([`super::vtk_band`]).
        band: Option<(SparseLevelSetReader, BandProbe)>,
    },
    /// A level-set grid, 2D or 3D as the file says.
    LevelSet(LevelSetReader),
    /// A narrow band of defined points (ViennaLS `.lvst`, OpenVDB `.vdb`): read into a sparse grid, since the
    /// values outside the band are not in the file and a dense grid would invent them.
    SparseLevelSet(SparseLevelSetReader),
}

impl Reader {
    /// The representation this reader yields.
    pub fn representation(&self) -> Representation {
        match self {
            Reader::PointCloud(_) => Representation::PointCloud,
            Reader::Mesh(_) => Representation::TriangleMesh,
            Reader::MeshOrPoints { .. } => Representation::MeshOrPoints,
            Reader::LevelSet(_) | Reader::SparseLevelSet(_) => Representation::LevelSet,
        }
    }

    /// The mesh reader, if the format can be read as a mesh.
    pub fn mesh(&self) -> Option<MeshReader> {
        match *self {
            Reader::Mesh(read) | Reader::MeshOrPoints { mesh: read, .. } => Some(read),
            _ => None,
        }
    }

    /// The point-cloud reader, if the format can be read as points.
    pub fn points(&self) -> Option<PointCloudReader> {
        match *self {
            Reader::PointCloud(read) | Reader::MeshOrPoints { points: read, .. } => Some(read),
            _ => None,
        }
    }

    /// The level-set reader, if the format holds a grid.
    pub fn level_set(&self) -> Option<LevelSetReader> {
        match *self {
            Reader::LevelSet(read) => Some(read),
            Reader::MeshOrPoints { level_set, .. } => level_set,
            _ => None,
        }
    }

    /// The sparse level-set reader, if the format stores a band of defined points.
    pub fn sparse_level_set(&self) -> Option<SparseLevelSetReader> {
        match *self {
            Reader::SparseLevelSet(read) => Some(read),
            _ => None,
        }
    }
}

/// What a format can be written with: each kind of output it takes, by its writer.
#[derive(Debug, Clone, Copy, Default)]
pub struct Writers {
    /// Curvature fields (every curvature array, and triangles for meshes).
    pub field: Option<FieldWriter>,
    /// Point clouds with normals only (what `curvkit normals` writes).
    pub points: Option<PointsWriter>,
    /// Level-set grids.
    pub level_set: Option<LevelSetWriter>,
    /// Triangle meshes without fields (what `curvkit shape --as mesh` writes).
    pub mesh: Option<MeshWriter>,
}

/// One file format: its extensions, what reading yields and what it can be written with.
#[derive(Debug, Clone, Copy)]
pub struct Format {
    /// Short name, as in "PLY mesh".
    pub name: &'static str,
    /// Lower-case extensions without the dot; the first is the usual one.
    pub extensions: &'static [&'static str],
    /// What of the format is read (and written), for help texts: a phrase, no final stop.
    pub description: &'static str,
    /// How the format is read, or `None` for output-only formats.
    pub reader: Option<Reader>,
    /// What the format can be written with.
    pub writers: Writers,
}

impl Format {
    /// The representation the format yields when read, `None` for output-only formats.
    pub fn representation(&self) -> Option<Representation> {
        self.reader.as_ref().map(Reader::representation)
    }

    /// Whether the file at `path`, of this format, is a level set: always for a
    /// [`Representation::LevelSet`] format, and for a legacy `.vtk` file when its header says
    /// `STRUCTURED_POINTS` or a `.vtu` or `.vtk` file lists a band
    /// ([`band_reader`](Self::band_reader)), since the extension alone does not tell a level
    /// set from a surface.
    pub fn holds_level_set(&self, path: &Path) -> bool {
        match self.reader {
            Some(Reader::LevelSet(_) | Reader::SparseLevelSet(_)) => true,
            Some(Reader::MeshOrPoints { level_set, .. }) => {
                self.band_reader(path).is_some()
                    || (level_set.is_some() && super::vtk_inputs::legacy_holds_grid(path))
            }
            _ => false,
        }
    }

    /// The reader of the file at `path` as a narrow band of defined points: always for a
    /// [`Reader::SparseLevelSet`] format (`.lvst`, `.vdb`), and for a `.vtu` or legacy `.vtk` file
    /// whose contents list a band; `None` otherwise.
    pub fn band_reader(&self, path: &Path) -> Option<SparseLevelSetReader> {
        match self.reader? {
            Reader::SparseLevelSet(read) => Some(read),
            Reader::MeshOrPoints {
                band: Some((read, holds)),
                ..
            } if holds(path) => Some(read),
            _ => None,
        }
    }
}

/// What an input-only format is written with: nothing.
const NO_WRITERS: Writers = Writers {
    field: None,
    points: None,
    level_set: None,
    mesh: None,
};

/// Every format curvkit reads or writes, in the order help texts list them.
pub static FORMATS: &[Format] = &[
    Format {
        name: "VTK ImageData",
        extensions: &["vti"],
        description: "VTK XML ImageData as VTK and ParaView write it (ascii, base64 or appended \
                      raw binary, optionally zlib-compressed); uniform spacing, no rotation; a \
                      one-layer image is 2D",
        reader: Some(Reader::LevelSet(read_vti_grid)),
        writers: Writers {
            field: None,
            points: None,
            level_set: Some(write_vti_grid),
            mesh: None,
        },
    },
    Format {
        name: "NumPy",
        extensions: &["npy"],
        description: "NumPy array, 2D or 3D, float or integer; it holds values only, so its \
                      origin, spacing and axis order are given when reading",
        reader: Some(Reader::LevelSet(read_npy_grid)),
        writers: Writers {
            field: None,
            points: None,
            level_set: Some(write_npy_grid),
            mesh: None,
        },
    },
    Format {
        name: "PLY",
        extensions: &["ply"],
        description: "PLY, ASCII or binary: faces (polygons fan-triangulated) or, as points, \
                      the vertices with nx ny nz and their other properties",
        reader: Some(Reader::MeshOrPoints {
            mesh: read_ply_mesh,
            points: read_ply_points,
            level_set: None,
            band: None,
        }),
        writers: Writers {
            field: Some(write_ply_field),
            points: Some(write_ply_points),
            level_set: None,
            mesh: Some(write_ply_mesh),
        },
    },
    Format {
        name: "OBJ",
        extensions: &["obj"],
        description: "Wavefront OBJ vertices and faces (polygons fan-triangulated)",
        reader: Some(Reader::Mesh(read_obj_mesh)),
        writers: Writers {
            field: None,
            points: None,
            level_set: None,
            mesh: Some(write_obj_mesh),
        },
    },
    Format {
        name: "STL",
        extensions: &["stl"],
        description: "STL, ASCII or binary; corners are welded into shared vertices",
        reader: Some(Reader::Mesh(read_stl_mesh)),
        writers: Writers {
            field: None,
            points: None,
            level_set: None,
            mesh: Some(write_stl_mesh),
        },
    },
    Format {
        name: "OFF",
        extensions: &["off"],
        description: "Object File Format, ASCII (polygons fan-triangulated)",
        reader: Some(Reader::Mesh(read_off_mesh)),
        writers: Writers {
            field: None,
            points: None,
            level_set: None,
            mesh: Some(write_off_mesh),
        },
    },
    Format {
        name: "XYZ",
        extensions: &["xyz", "txt", "asc", "xyzn"],
        description: "XYZ text, one point per line: x y z [nx ny nz] [extra columns], comma or \
                      whitespace separated, optional header line naming the columns; x y alone \
                      is 2D",
        reader: Some(Reader::PointCloud(read_xyz_points)),
        writers: Writers {
            field: None,
            points: Some(write_xyz_points),
            level_set: None,
            mesh: None,
        },
    },
    Format {
        name: "CSV",
        extensions: &["csv"],
        description: "comma-separated XYZ text, written with a header line",
        reader: Some(Reader::PointCloud(read_csv_points)),
        writers: Writers {
            field: None,
            points: Some(write_csv_points),
            level_set: None,
            mesh: None,
        },
    },
    Format {
        name: "PTS",
        extensions: &["pts"],
        description: "Leica PTS text: a point count, then x y z intensity [r g b]",
        reader: Some(Reader::PointCloud(read_pts_points)),
        writers: Writers {
            field: None,
            points: None,
            level_set: None,
            mesh: None,
        },
    },
    Format {
        name: "LAS",
        extensions: &["las", "laz"],
        description: "ASPRS LAS 1.0–1.4 lidar points, point formats 0–10, and LAZ (LASzip) \
                      compressed: positions with the header's scale and offset applied in f64; \
                      the other per-point attributes are not read",
        reader: Some(Reader::PointCloud(read_las_points)),
        writers: NO_WRITERS,
    },
    Format {
        name: "E57",
        extensions: &["e57"],
        description: "ASTM E57 scans, Cartesian or spherical, merged into one cloud with each \
                      scan's pose applied; each point remembers its scanner (the pose's \
                      translation) for orienting normals; invalid points left out",
        reader: Some(Reader::PointCloud(read_e57_points)),
        writers: NO_WRITERS,
    },
    Format {
        name: "PCD",
        extensions: &["pcd"],
        description: "Point Cloud Library PCD 0.6/0.7, ascii, binary or binary_compressed (LZF): \
                      x y z, normal_x normal_y normal_z as normals, other one-element fields \
                      kept; points with NaN coordinates (organised clouds) left out",
        reader: Some(Reader::PointCloud(read_pcd_points)),
        writers: NO_WRITERS,
    },
    Format {
        name: "VTK PolyData",
        extensions: &["vtp"],
        description: "VTK XML PolyData (ascii, base64 or appended binary, optionally \
                      zlib-compressed): polygons and strips triangulated, or as points every \
                      point with its Normals and other point data; written for ParaView with \
                      every field as point data, and the triangles of meshes",
        reader: Some(Reader::MeshOrPoints {
            mesh: read_vtp_mesh,
            points: read_vtp_points,
            level_set: None,
            band: None,
        }),
        writers: Writers {
            field: Some(write_poly_data),
            points: Some(write_vtp_points),
            level_set: None,
            mesh: None,
        },
    },
    Format {
        name: "VTK UnstructuredGrid",
        extensions: &["vtu"],
        description: "VTK XML UnstructuredGrid of surface cells (triangles, polygons, quads, \
                      strips) or, as points, every point with its point data; lines and volume \
                      cells are refused; a narrow band of vertex cells (ViennaLS's ToMesh \
                      export, curvkit's band files) is read as a level set, ViennaLS's arrays \
                      kept as ViennaLS:<name>",
        reader: Some(Reader::MeshOrPoints {
            mesh: read_vtu_mesh,
            points: read_vtu_points,
            level_set: None,
            band: Some((read_vtu_band, vtu_holds_band)),
        }),
        writers: NO_WRITERS,
    },
    Format {
        name: "legacy VTK",
        extensions: &["vtk"],
        description: "legacy VTK, ASCII or binary (big-endian), versions to 5.1: \
                      STRUCTURED_POINTS as a level-set grid, POLYDATA and UNSTRUCTURED_GRID \
                      surfaces (polygons triangulated) or, as points, every point with its \
                      point data; ViennaLS's VTK_LEGACY band export as a level set",
        reader: Some(Reader::MeshOrPoints {
            mesh: read_legacy_mesh,
            points: read_legacy_points,
            level_set: Some(read_legacy_grid),
            band: Some((read_legacy_band, legacy_holds_band)),
        }),
        writers: NO_WRITERS,
    },
    Format {
        name: "ViennaLS level set",
        extensions: &["lvst"],
        description: "ViennaLS's native level-set file as viennals 5.10 writes it, 2D or 3D: \
                      only its defined points hold values (φ in grid units, converted to world \
                      units), so samples whose stencil leaves ViennaLS's narrow band are \
                      flagged incomplete-stencil (curvkit reinit widens the band)",
        reader: Some(Reader::SparseLevelSet(read_lvst_grid)),
        writers: NO_WRITERS,
    },
    Format {
        name: "OpenVDB",
        extensions: &["vdb"],
        description: "OpenVDB file (format 222 to 224, as OpenVDB 10 writes it): the first float \
                      or double level-set grid, zlib or Blosc compressed, half floats, active \
                      tiles expanded; only its active voxels hold values, so samples whose \
                      stencil leaves the band are flagged incomplete-stencil; the transform \
                      must be a uniform scale and a translation",
        reader: Some(Reader::SparseLevelSet(read_vdb_grid)),
        writers: NO_WRITERS,
    },
];

fn write_ply_field(path: &Path, field: &CurvatureField, _: &VtkWriteOptions) -> Result<()> {
    super::ply::write_ply(
        path,
        &super::ply::PlyData::from_field(field),
        super::ply::PlyFormat::BinaryLittleEndian,
    )
}

/// The lower-case extension of `path` without the dot, empty when it has none (or one that is
/// not UTF-8, which no format uses): the one normalisation every lookup shares.
pub fn extension(path: &Path) -> String {
    path.extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase()
}

/// The format of `path` by its extension, case-insensitively.
pub fn format_for(path: &Path) -> Result<&'static Format, UnknownFormat> {
    let ext = extension(path);
    FORMATS
        .iter()
        .find(|f| f.extensions.contains(&ext.as_str()))
        .ok_or_else(|| UnknownFormat {
            path: path.to_path_buf(),
            extension: ext,
        })
}

/// The extensions of the formats `keep` selects, in table order, for messages and help texts.
pub fn extensions(keep: impl Fn(&Format) -> bool) -> Vec<&'static str> {
    FORMATS
        .iter()
        .filter(|f| keep(f))
        .flat_map(|f| f.extensions.iter().copied())
        .collect()
}

/// Extensions as a message lists them: `.a, .b, .c`.
pub fn extension_list(extensions: &[&str]) -> String {
    extensions
        .iter()
        .map(|e| format!(".{e}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A path whose extension is in no entry of [`FORMATS`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UnknownFormat {
    /// The path as given.
    pub path: PathBuf,
    /// The path's extension, lower-case, empty when it has none.
    pub extension: String,
}

impl UnknownFormat {
    /// Every extension of the table, which is what the path could have had.
    pub fn supported(&self) -> Vec<&'static str> {
        extensions(|_| true)
    }
}

impl fmt::Display for UnknownFormat {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}: unknown file format `.{}` (curvkit knows {})",
            self.path.display(),
            self.extension,
            extension_list(&self.supported())
        )
    }
}

impl std::error::Error for UnknownFormat {}

impl From<UnknownFormat> for Error {
    fn from(unknown: UnknownFormat) -> Error {
        Error::Unsupported(unknown.to_string())
    }
}

/// The error of a known format that `what` (a "mesh", "point cloud writer"...) does not apply
/// to, naming the extensions that would have done.
pub(super) fn not_a(path: &Path, what: &str, keep: impl Fn(&Format) -> bool) -> Error {
    Error::Unsupported(format!(
        "{}: not a {what} file extension (expected {})",
        path.display(),
        extension_list(&extensions(keep))
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extensions_are_lower_case_and_in_one_entry_each() {
        let all = extensions(|_| true);
        for (i, ext) in all.iter().enumerate() {
            assert_eq!(*ext, ext.to_ascii_lowercase());
            assert!(!all[i + 1..].contains(ext), "`.{ext}` in two entries");
        }
    }

    #[test]
    fn every_extension_finds_its_entry_in_any_case() {
        for format in FORMATS {
            assert!(format.reader.is_some() || format.writers.field.is_some());
            if format.writers.mesh.is_some() {
                assert!(
                    format.reader.and_then(|r| r.mesh()).is_some(),
                    "{}",
                    format.name
                );
            }
            for ext in format.extensions {
                for name in [
                    format!("a.{ext}"),
                    format!("a.{}", ext.to_ascii_uppercase()),
                ] {
                    let found = format_for(Path::new(&name)).map(|f| f.name);
                    assert_eq!(found, Ok(format.name), "{name}");
                }
            }
        }
    }

    #[test]
    fn an_unknown_extension_lists_every_extension() {
        let e = format_for(Path::new("in.dae")).unwrap_err();
        assert_eq!(e.extension, "dae");
        let message = e.to_string();
        for ext in extensions(|_| true) {
            assert!(message.contains(&format!(".{ext}")), "{message}");
        }
        assert!(matches!(Error::from(e), Error::Unsupported(_)));
        assert_eq!(format_for(Path::new("noext")).unwrap_err().extension, "");
    }
}
