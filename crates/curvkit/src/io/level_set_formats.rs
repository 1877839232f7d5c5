//! Level-set grid formats: VTK ImageData (`.vti`) and NumPy (`.npy`), read into and written
//! from one [`LevelSetGrid`], 2D or 3D as the file says.
//!
//! A `.vti` file carries its geometry; a `.npy` array holds values only, so its origin, spacing
//! and axis order come from [`LevelSetReadOptions`]. [`read_level_set`] and
//! [`write_level_set`] dispatch on the extension through [`FORMATS`](super::formats::FORMATS).

use std::path::Path;

use super::formats::{Format, format_for, not_a};
use super::npy::{self, AxisOrder};
use super::vtk::{self, VtkWriteOptions};
use super::vtk_band::BandFile;
use crate::surface::level_set::{DenseGrid2, DenseGrid3, SparseGrid2, SparseGrid3};
use crate::{Error, Result, Vec3};

/// A level-set grid read from a file: the dimension is the file's, not the caller's choice.
#[derive(Debug, Clone)]
pub enum LevelSetGrid {
    /// A one-layer image or a 2D array: a curve in the z = 0 plane.
    D2(DenseGrid2),
    /// A volume.
    D3(DenseGrid3),
}

/// A narrow-band level set read from a file that stores only its defined points.
#[derive(Debug, Clone)]
pub enum SparseLevelSet {
    /// A curve in the z = 0 plane.
    D2(SparseGrid2),
    /// A surface.
    D3(SparseGrid3),
}

/// Reads a ViennaLS `.lvst` file into its sparse grid ([`super::lvst`]); it stores φ alone.
/// Its ghost points beyond reflective and periodic sides are in the grid, and its domain is the
/// band's sample box.
pub(super) fn read_lvst_grid(path: &Path) -> Result<BandFile> {
    let (level_set, domain) = match super::lvst::read_lvst(path)? {
        super::lvst::Lvst::D2(l) => (SparseLevelSet::D2(l.grid), l.domain),
        super::lvst::Lvst::D3(l) => (SparseLevelSet::D3(l.grid), l.domain),
    };
    Ok(BandFile {
        sample_box: domain,
        ..level_set.into()
    })
}

/// Reads the first level-set grid of an OpenVDB `.vdb` file into its sparse grid
/// ([`super::vdb`]).
pub(super) fn read_vdb_grid(path: &Path) -> Result<BandFile> {
    Ok(SparseLevelSet::D3(super::vdb::read_vdb(path, None)?.grid).into())
}

/// How to read a level-set file; each option applies to the formats its name says.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LevelSetReadOptions {
    /// `.vti`: the point-data array holding φ (`None`: the active scalars, else the only scalar
    /// array).
    pub array: Option<String>,
    /// `.npy`: world position of element `[0, 0, 0]` (only x and y for a 2D array).
    pub npy_origin: Vec3,
    /// `.npy`: grid spacing, world units, the same on every axis. Required, since the file has
    /// no geometry; a missing or non-positive spacing is an [`Error::InvalidParameter`] named
    /// `npy_spacing`.
    pub npy_spacing: Option<f64>,
    /// `.npy`: which array axis is x.
    pub npy_axes: AxisOrder,
}

/// How to write a level-set file.
#[derive(Debug, Clone, PartialEq)]
pub struct LevelSetWriteOptions {
    /// `.vti`: the name of the point-data array holding φ (`.npy` arrays have no name).
    pub array: String,
    /// `.vti`: how the array is stored.
    pub vtk: VtkWriteOptions,
}

impl Default for LevelSetWriteOptions {
    fn default() -> Self {
        LevelSetWriteOptions {
            array: "phi".into(),
            vtk: VtkWriteOptions::default(),
        }
    }
}

/// Reads a level-set grid, choosing the reader by extension (`.vti`, `.npy`).
pub fn read_level_set(path: &Path, options: &LevelSetReadOptions) -> Result<LevelSetGrid> {
    match format_for(path)?.reader.and_then(|r| r.level_set()) {
        Some(read) => read(path, options),
        None => Err(not_a(path, "level-set", |f| {
            f.reader.and_then(|r| r.level_set()).is_some()
        })),
    }
}

/// Writes a level-set grid, choosing the writer by extension (`.vti`, `.npy`).
pub fn write_level_set(
    path: &Path,
    grid: &LevelSetGrid,
    options: &LevelSetWriteOptions,
) -> Result<()> {
    match format_for(path)?.writers.level_set {
        Some(write) => write(path, grid, options),
        None => Err(not_a(path, "level-set", |f| f.writers.level_set.is_some())),
    }
}

/// A level set read for estimating: a 3D one as the tiles near its surface, a 2D one whole.
#[derive(Debug, Clone)]
pub enum SurfaceGrid {
    /// The tiles of a volume near its surface ([`SparseGrid3::from_slabs`]), with the volume's
    /// points per axis.
    D3 {
        /// The kept tiles.
        grid: SparseGrid3,
        /// Points per axis of the volume in the file.
        dims: [usize; 3],
    },
    /// A one-layer image or a 2D array.
    D2(DenseGrid2),
}

/// Reads a level-set grid (`.vti`, `.npy`, legacy VTK `STRUCTURED_POINTS`) for estimating: a
/// volume becomes the tiles near its surface ([`SparseGrid3::from_slabs`]), so that the
/// estimators visit only those and memory follows the surface. A `.npy` file is read from disk
/// slab by slab and never held whole; a `.vti` array stored binary (raw or base64, compressed or
/// not) is decoded slab by slab, so its values are never all in memory as f64 (the file's bytes
/// are, and base64 text is decoded to bytes first; ascii arrays, and compressed blocks that
/// split values or exceed 4 MiB, are decoded whole). The estimate equals that of the dense grid
/// [`read_level_set`] reads, up to the `f32` storage of the values. The format is chosen by
/// extension, as [`read_level_set`] chooses it.
///
/// Errors: as [`read_level_set`].
pub fn read_level_set_surface(path: &Path, options: &LevelSetReadOptions) -> Result<SurfaceGrid> {
    read_level_set_surface_as(path, format_for(path)?, options)
}

/// [`read_level_set_surface`] reading the file as `format`, whatever its extension (a
/// command line's `--input-format`).
///
/// Errors: as [`read_level_set`], and a format that holds no level set.
pub fn read_level_set_surface_as(
    path: &Path,
    format: &Format,
    options: &LevelSetReadOptions,
) -> Result<SurfaceGrid> {
    let is = |extension: &str| format.extensions.contains(&extension);
    let band = if is("vti") {
        let bytes = vtk::read_bytes(path)?;
        match vtk::parse_image_band(&bytes, options.array.as_deref())? {
            Some(band) => Some(band),
            None => return surface_of(grid_from_image(vtk::parse_image_data(&bytes)?, options)?),
        }
    } else if is("npy") {
        let spacing = npy_spacing(options)?;
        npy::read_npy_band(path, options.npy_origin, spacing, options.npy_axes)?
    } else {
        None
    };
    if let Some((grid, dims)) = band {
        return Ok(SurfaceGrid::D3 { grid, dims });
    }
    match format.reader.and_then(|r| r.level_set()) {
        Some(read) => surface_of(read(path, options)?),
        None => Err(Error::InvalidInput(format!(
            "{} holds no level set",
            format.name
        ))),
    }
}

fn surface_of(grid: LevelSetGrid) -> Result<SurfaceGrid> {
    match grid {
        LevelSetGrid::D2(g) => Ok(SurfaceGrid::D2(g)),
        LevelSetGrid::D3(mut g) => {
            let dims = g.dims();
            let (origin, spacing) = (g.origin(), g.spacing());
            let grid = SparseGrid3::from_slabs(&mut g, origin, spacing)?;
            Ok(SurfaceGrid::D3 { grid, dims })
        }
    }
}

pub(super) fn read_vti_grid(path: &Path, options: &LevelSetReadOptions) -> Result<LevelSetGrid> {
    grid_from_image(vtk::read_image_data(path)?, options)
}

/// The grid of `.vti` bytes, as [`read_level_set`] reads a `.vti` file.
pub fn parse_vti_grid(bytes: &[u8], options: &LevelSetReadOptions) -> Result<LevelSetGrid> {
    grid_from_image(vtk::parse_image_data(bytes)?, options)
}

pub(super) fn grid_from_image(
    image: vtk::ImageData,
    options: &LevelSetReadOptions,
) -> Result<LevelSetGrid> {
    let array = options.array.as_deref();
    if image.dims()[2] == 1 {
        image.into_dense_grid2(array).map(LevelSetGrid::D2)
    } else {
        image.into_dense_grid3(array).map(LevelSetGrid::D3)
    }
}

/// Checks the options before the file is opened, so that a forgotten spacing is reported as
/// such rather than after reading a large array.
pub(super) fn read_npy_grid(path: &Path, options: &LevelSetReadOptions) -> Result<LevelSetGrid> {
    let spacing = npy_spacing(options)?;
    grid_from_npy(npy::read_npy(path)?, spacing, options)
}

/// The grid of `.npy` bytes, as [`read_level_set`] reads a `.npy` file.
pub fn parse_npy_grid(bytes: &[u8], options: &LevelSetReadOptions) -> Result<LevelSetGrid> {
    let spacing = npy_spacing(options)?;
    grid_from_npy(npy::parse_npy(bytes)?, spacing, options)
}

fn npy_spacing(options: &LevelSetReadOptions) -> Result<f64> {
    let spacing = options.npy_spacing.ok_or_else(|| {
        Error::parameter(
            "npy_spacing",
            "a .npy array holds values only: give its grid spacing (and usually its origin)",
        )
    })?;
    if let Some(problem) = crate::surface::level_set::spacing_problem(spacing) {
        return Err(Error::parameter("npy_spacing", problem));
    }
    Ok(spacing)
}

fn grid_from_npy(
    array: npy::NpyArray,
    spacing: f64,
    options: &LevelSetReadOptions,
) -> Result<LevelSetGrid> {
    let (origin, axes) = (options.npy_origin, options.npy_axes);
    if array.shape.len() == 2 {
        array
            .to_dense_grid2(origin.xy(), spacing, axes)
            .map(LevelSetGrid::D2)
    } else {
        array
            .to_dense_grid3(origin, spacing, axes)
            .map(LevelSetGrid::D3)
    }
}

pub(super) fn write_vti_grid(
    path: &Path,
    grid: &LevelSetGrid,
    options: &LevelSetWriteOptions,
) -> Result<()> {
    let image = match grid {
        LevelSetGrid::D2(g) => vtk::ImageData::from_dense_grid2(g, &options.array),
        LevelSetGrid::D3(g) => vtk::ImageData::from_dense_grid3(g, &options.array),
    };
    vtk::write_image_data(path, &image, &options.vtk)
}

/// Writes C order with axis 0 = x (index `(i, j, k)` at `k + nz·(j + ny·i)`), the layout
/// [`AxisOrder::Xyz`] reads back, from the grid's x-fastest values.
pub(super) fn write_npy_grid(
    path: &Path,
    grid: &LevelSetGrid,
    _: &LevelSetWriteOptions,
) -> Result<()> {
    match grid {
        LevelSetGrid::D3(g) => {
            let [nx, ny, nz] = g.dims();
            let v = g.values();
            let mut c_order = Vec::with_capacity(v.len());
            for i in 0..nx {
                for j in 0..ny {
                    c_order.extend((0..nz).map(|k| v[i + nx * (j + ny * k)]));
                }
            }
            npy::write_npy(path, &[nx, ny, nz], &c_order)
        }
        LevelSetGrid::D2(g) => {
            let [nx, ny] = g.dims();
            let v = g.values();
            let c_order: Vec<f64> = (0..nx)
                .flat_map(|i| (0..ny).map(move |j| v[i + nx * j]))
                .collect();
            npy::write_npy(path, &[nx, ny], &c_order)
        }
    }
}
