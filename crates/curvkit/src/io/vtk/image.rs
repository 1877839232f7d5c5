//! VTK XML ImageData (`.vti`): a uniform grid of points with point data.

use std::path::Path;

use super::data::LazyValues;
use super::file::{VtkFile, Writer, read_bytes};
use super::{DataArray, VtkWriteOptions};
use crate::io::text::{excerpt, quote, quote_list};
use crate::surface::level_set::{DenseGrid2, DenseGrid3, DenseSlabs, SparseGrid3};
use crate::{Error, Result, Vec3};

const FORMAT: &str = "vti";

/// The contents of a `.vti` file, independent of curvkit's grid types.
///
/// Point `(i, j, k)` of the extent (`extent[0] ≤ i ≤ extent[1]`, …) sits at
/// `origin + (i·spacing[0], j·spacing[1], k·spacing[2])`, as in VTK: with a non-zero extent start
/// the first point is not at `origin`. Point data is stored x fastest:
/// index = `(i − i0) + nx·((j − j0) + ny·(k − k0))`.
#[derive(Debug, Clone, PartialEq)]
pub struct ImageData {
    /// `[i0, i1, j0, j1, k0, k1]`, inclusive (VTK's `WholeExtent`).
    pub extent: [i64; 6],
    /// World position of extent index (0, 0, 0).
    pub origin: Vec3,
    /// Point spacing per axis, world units.
    pub spacing: [f64; 3],
    /// Point data arrays, one tuple per point.
    pub point_data: Vec<DataArray>,
    /// The array VTK marks as active scalars (`<PointData Scalars="…">`), if any.
    pub active_scalars: Option<String>,
}

impl ImageData {
    /// Points per axis.
    pub fn dims(&self) -> [usize; 3] {
        let e = self.extent;
        [0, 1, 2].map(|a| usize::try_from(e[2 * a + 1] - e[2 * a] + 1).unwrap_or(0))
    }

    /// Number of points.
    pub fn point_count(&self) -> usize {
        self.dims().iter().product()
    }

    /// Number of points, an error when it overflows (extents reach 2⁴⁰ per axis).
    fn checked_point_count(&self) -> Result<usize> {
        self.dims()
            .iter()
            .try_fold(1usize, |acc, &n| acc.checked_mul(n))
            .ok_or_else(|| {
                let [nx, ny, nz] = self.dims();
                Error::Unsupported(format!(
                    "the image declares {nx}×{ny}×{nz} points, more than memory can address"
                ))
            })
    }

    /// World position of the first stored point (the extent's lower corner).
    pub fn first_point(&self) -> Vec3 {
        let e = self.extent;
        self.origin
            + Vec3::new(
                e[0] as f64 * self.spacing[0],
                e[2] as f64 * self.spacing[1],
                e[4] as f64 * self.spacing[2],
            )
    }

    /// The spacing when it is the same on every axis that has more than one point, as curvkit's
    /// grids need.
    pub fn uniform_spacing(&self) -> Result<f64> {
        let dims = self.dims();
        let used: Vec<f64> = (0..3)
            .filter(|&a| dims[a] > 1)
            .map(|a| self.spacing[a])
            .collect();
        let h = used.first().copied().unwrap_or(self.spacing[0]);
        if !(h.is_finite() && h > 0.0) {
            return Err(Error::InvalidInput(format!(
                "spacing {h} is not a positive finite number"
            )));
        }
        if used.iter().any(|&s| (s - h).abs() > 1e-9 * h) {
            return Err(Error::Unsupported(format!(
                "spacing {} {} {} is not uniform; curvkit's grids need the same spacing on every \
                 axis (resample the image first)",
                self.spacing[0], self.spacing[1], self.spacing[2]
            )));
        }
        Ok(h)
    }

    /// The scalar array to use as a level set: the one called `name`, else the active scalars,
    /// else the only single-component array. Fails when it has several components or holds NaN
    /// (±∞ pass: some tools store the background of a narrow band that way).
    pub fn scalars(&self, name: Option<&str>) -> Result<&DataArray> {
        let entries: Vec<(&str, usize)> = self
            .point_data
            .iter()
            .map(|a| (a.name.as_str(), a.components))
            .collect();
        let array = &self.point_data[pick_scalars(&entries, self.active_scalars.as_deref(), name)?];
        if let Some(at) = array.values.iter().position(|v| v.is_nan()) {
            let [nx, ny, _] = self.dims();
            let (e, nx, ny) = (self.extent, nx.max(1), ny.max(1));
            return Err(Error::InvalidInput(format!(
                "point data array {} holds NaN at point ({}, {}, {}); a level set needs a \
                 value everywhere",
                quote(&array.name),
                e[0] + (at % nx) as i64,
                e[2] + (at / nx % ny) as i64,
                e[4] + (at / (nx * ny)) as i64
            )));
        }
        Ok(array)
    }
}

/// Which of the arrays `entries` (name, components) holds the level set: the one called
/// `name`, else the active scalars `active`, else the only single-component array; it must have
/// one component.
fn pick_scalars(
    entries: &[(&str, usize)],
    active: Option<&str>,
    name: Option<&str>,
) -> Result<usize> {
    let names = || quote_list(entries.iter().map(|e| e.0));
    let at = if let Some(name) = name {
        entries.iter().position(|e| e.0 == name).ok_or_else(|| {
            Error::InvalidInput(format!(
                "no point data array {} (the file has {})",
                quote(name),
                names()
            ))
        })?
    } else if let Some(at) = active.and_then(|s| entries.iter().position(|e| e.0 == s)) {
        at
    } else {
        let scalars: Vec<usize> = (0..entries.len()).filter(|&i| entries[i].1 == 1).collect();
        match scalars.as_slice() {
            [only] => *only,
            [] => {
                return Err(Error::Empty(
                    "the file holds no single-component point data array".into(),
                ));
            }
            _ => {
                return Err(Error::InvalidInput(format!(
                    "several point data arrays ({}) and none marked active; name one",
                    names()
                )));
            }
        }
    };
    let (name, components) = entries[at];
    if components != 1 {
        return Err(Error::InvalidInput(format!(
            "point data array {} has {components} components, a level set needs 1",
            quote(name)
        )));
    }
    Ok(at)
}

/// Reads a `.vti` file.
pub fn read_image_data(path: &Path) -> Result<ImageData> {
    parse_image_data(&read_bytes(path)?)
}

fn numbers<const N: usize>(element: &super::xml::Element, name: &str) -> Result<Option<[f64; N]>> {
    let Some(text) = element.attribute(name) else {
        return Ok(None);
    };
    let values: Vec<f64> = text
        .split_ascii_whitespace()
        .map(|t| t.parse::<f64>())
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| {
            Error::format(
                FORMAT,
                format!("{name}=\"{}\" is not a list of numbers", excerpt(text)),
            )
        })?;
    let array: [f64; N] = values.try_into().map_err(|_| {
        Error::format(
            FORMAT,
            format!("{name}=\"{}\" does not hold {N} numbers", excerpt(text)),
        )
    })?;
    if array.iter().any(|v| !v.is_finite()) {
        return Err(Error::format(
            FORMAT,
            format!("{name}=\"{}\" is not finite", excerpt(text)),
        ));
    }
    Ok(Some(array))
}

fn extent(element: &super::xml::Element, name: &str) -> Result<Option<[i64; 6]>> {
    let Some(text) = element.attribute(name) else {
        return Ok(None);
    };
    let values: Vec<i64> = text
        .split_ascii_whitespace()
        .map(|t| t.parse::<i64>())
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| {
            Error::format(
                FORMAT,
                format!("{name}=\"{}\" is not six integers", excerpt(text)),
            )
        })?;
    let e: [i64; 6] = values.try_into().map_err(|_| {
        Error::format(
            FORMAT,
            format!("{name}=\"{}\" is not six integers", excerpt(text)),
        )
    })?;
    for a in 0..3 {
        if e[2 * a + 1] < e[2 * a] {
            return Err(Error::format(
                FORMAT,
                format!("{name}=\"{}\" holds no points", excerpt(text)),
            ));
        }
        if e[2 * a].abs() > 1 << 40 || e[2 * a + 1].abs() > 1 << 40 {
            return Err(Error::format(
                FORMAT,
                format!("{name}=\"{}\" is out of range", excerpt(text)),
            ));
        }
    }
    Ok(Some(e))
}

/// Most values one VTK file may decode, over all its arrays (points × components each): 2²⁸,
/// 2 GiB as f64, a 645³ grid of one array.
///
/// Reading holds the file's bytes and one f64 per declared value (zlib blocks inflate through a
/// one-block buffer per thread straight into the values, and the level-set grid takes the
/// values without a copy), so peak memory is the file plus 8 bytes per value. Every array is
/// first checked against what its stored bytes can decode to (raw:
/// exactly its size; zlib: at most 1032 bytes per compressed byte, the deflate limit; ascii: a
/// value per two characters), but a small zlib file can legitimately inflate to ~8000 times its
/// size in f64 (Int8 data at deflate's limit): this cap, spent array by array before each is
/// allocated, keeps a 1 MB file from asking for 8 GB.
pub const MAX_VTK_VALUES: usize = 1 << 28;

/// A level set is φ at the grid points; an image with cell data only (φ per voxel) would
/// otherwise be reported as holding nothing, which hides that the data is there but attached to
/// cells (resample it to points, e.g. ParaView's "Cell Data to Point Data").
fn refuse_cell_data_only(piece: &super::xml::Element) -> Result<()> {
    let cell_arrays: Vec<&str> = piece
        .child("CellData")
        .map(|c| {
            c.children
                .iter()
                .filter(|a| a.name == "DataArray")
                .map(|a| a.attribute("Name").unwrap_or(""))
                .collect()
        })
        .unwrap_or_default();
    if cell_arrays.is_empty() {
        return Ok(());
    }
    Err(Error::InvalidInput(format!(
        "the file holds cell data {} but no point data; curvkit needs point data (the level \
         set at the grid points): convert the cell data to point data first",
        quote_list(cell_arrays.into_iter())
    )))
}

/// Parses the bytes of a `.vti` file.
pub fn parse_image_data(bytes: &[u8]) -> Result<ImageData> {
    let file = VtkFile::parse(bytes, FORMAT, "ImageData")?;
    let (mut result, piece) = geometry(&file)?;
    let points = result.checked_point_count()?;
    if let Some(point_data) = piece.child("PointData") {
        result.active_scalars = point_data.attribute("Scalars").map(str::to_string);
        for element in point_data.children.iter().filter(|c| c.name == "DataArray") {
            result.point_data.push(file.array(element, points)?);
        }
    }
    if result.point_data.is_empty() {
        refuse_cell_data_only(piece)?;
    }
    Ok(result)
}

/// The image of a parsed `.vti` file without its arrays, and its one `<Piece>`.
fn geometry<'f>(file: &'f VtkFile<'_>) -> Result<(ImageData, &'f super::xml::Element)> {
    let image = file.dataset("ImageData")?;
    let whole = extent(image, "WholeExtent")?
        .ok_or_else(|| Error::format(FORMAT, "<ImageData> has no WholeExtent"))?;
    let origin = numbers::<3>(image, "Origin")?.unwrap_or([0.0; 3]);
    let spacing = numbers::<3>(image, "Spacing")?.unwrap_or([1.0; 3]);
    if let Some(d) = numbers::<9>(image, "Direction")? {
        let identity = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        if d.iter().zip(identity).any(|(a, b)| (a - b).abs() > 1e-12) {
            return Err(Error::Unsupported(format!(
                "Direction=\"{}\" is not the identity; curvkit needs axis-aligned \
                 images (resample or reset the direction first)",
                excerpt(image.attribute("Direction").unwrap_or_default())
            )));
        }
    }
    let pieces: Vec<_> = image
        .children
        .iter()
        .filter(|c| c.name == "Piece")
        .collect();
    let piece = match pieces.as_slice() {
        [one] => *one,
        [] => return Err(Error::format(FORMAT, "<ImageData> has no <Piece>")),
        more => {
            return Err(Error::Unsupported(format!(
                "{} pieces; curvkit reads single-piece images (merge them in ParaView)",
                more.len()
            )));
        }
    };
    if let Some(e) = extent(piece, "Extent")? {
        if e != whole {
            return Err(Error::Unsupported(format!(
                "the piece covers {e:?}, not the whole extent {whole:?}"
            )));
        }
    }
    let result = ImageData {
        extent: whole,
        origin: Vec3::from(origin),
        spacing,
        point_data: Vec::new(),
        active_scalars: None,
    };
    Ok((result, piece))
}

/// A `.vti` volume whose level-set array is decoded slab by slab ([`DenseSlabs`]): VTK stores
/// x fastest, so slabs are ranges of z.
struct ImageSlabs<'a> {
    dims: [usize; 3],
    values: LazyValues<'a>,
}

impl DenseSlabs for ImageSlabs<'_> {
    fn dims(&self) -> [usize; 3] {
        self.dims
    }

    fn storage_axes(&self) -> [usize; 3] {
        [2, 1, 0]
    }

    fn read_slices(&mut self, first: usize, out: &mut [f64]) -> Result<()> {
        self.values.read(first * self.dims[0] * self.dims[1], out)
    }
}

/// The level set of a 3D `.vti` file's bytes as the tiles near its surface
/// ([`SparseGrid3::from_slabs`]), its array chosen as [`ImageData::scalars`] chooses it and
/// decoded slab by slab, with the image's points per axis; `None` for a one-layer (2D) image,
/// which is read whole.
pub(crate) fn parse_image_band(
    bytes: &[u8],
    name: Option<&str>,
) -> Result<Option<(SparseGrid3, [usize; 3])>> {
    let file = VtkFile::parse(bytes, FORMAT, "ImageData")?;
    let (image, piece) = geometry(&file)?;
    let dims = image.dims();
    if dims[2] == 1 {
        return Ok(None);
    }
    let points = image.checked_point_count()?;
    let elements: Vec<&super::xml::Element> = piece
        .child("PointData")
        .map(|p| {
            p.children
                .iter()
                .filter(|c| c.name == "DataArray")
                .collect()
        })
        .unwrap_or_default();
    if elements.is_empty() {
        refuse_cell_data_only(piece)?;
    }
    let entries = elements
        .iter()
        .map(|e| {
            let what = e.attribute("Name").unwrap_or("");
            Ok((what, file.components(e, what)?))
        })
        .collect::<Result<Vec<_>>>()?;
    let active = piece
        .child("PointData")
        .and_then(|p| p.attribute("Scalars"));
    let chosen = elements[pick_scalars(&entries, active, name)?];
    let spacing = image.uniform_spacing()?;
    let (_, _, values) = file.lazy_array(chosen, points)?;
    let mut slabs = ImageSlabs { dims, values };
    let grid = SparseGrid3::from_slabs(&mut slabs, image.first_point(), spacing)?;
    Ok(Some((grid, dims)))
}

/// Writes `image` as a `.vti` file, the point data in the encoding `options` chooses.
pub fn write_image_data(path: &Path, image: &ImageData, options: &VtkWriteOptions) -> Result<()> {
    let points = image.point_count();
    for array in &image.point_data {
        if array.components == 0 || array.values.len() != points * array.components {
            return Err(Error::InvalidInput(format!(
                "array `{}` has {} values, {points} points × {} components need {}",
                array.name,
                array.values.len(),
                array.components,
                points * array.components
            )));
        }
    }
    if image
        .origin
        .iter()
        .chain(&image.spacing)
        .any(|v| !v.is_finite())
    {
        return Err(Error::InvalidInput(
            "origin and spacing must be finite".into(),
        ));
    }
    let e = image.extent;
    let extent = format!("{} {} {} {} {} {}", e[0], e[1], e[2], e[3], e[4], e[5]);
    let mut w = Writer::new("ImageData", options, "written by curvkit");
    let (o, s) = (image.origin, image.spacing);
    w.xml.push_str(&format!(
        "  <ImageData WholeExtent=\"{extent}\" Origin=\"{} {} {}\" Spacing=\"{} {} {}\" \
         Direction=\"1 0 0 0 1 0 0 0 1\">\n    <Piece Extent=\"{extent}\">\n",
        o.x, o.y, o.z, s[0], s[1], s[2]
    ));
    let active = image
        .active_scalars
        .as_deref()
        .map(|s| format!(" Scalars=\"{}\"", super::xml::escape(s)))
        .unwrap_or_default();
    w.xml.push_str(&format!("      <PointData{active}>\n"));
    for array in &image.point_data {
        let values = w.floats(&array.name, &array.values)?;
        w.array("DataArray", 8, &array.name, array.components, &values, "")?;
    }
    w.xml.push_str(
        "      </PointData>\n      <CellData>\n      </CellData>\n    </Piece>\n  </ImageData>\n",
    );
    w.finish(path)
}

impl ImageData {
    /// A one-array image of a 3D grid, the array marked as active scalars.
    pub fn from_dense_grid3(grid: &DenseGrid3, name: &str) -> ImageData {
        let [nx, ny, nz] = grid.dims().map(|n| n as i64 - 1);
        ImageData {
            extent: [0, nx, 0, ny, 0, nz],
            origin: grid.origin(),
            spacing: [grid.spacing(); 3],
            point_data: vec![DataArray {
                name: name.to_string(),
                components: 1,
                values: grid.values().to_vec(),
            }],
            active_scalars: Some(name.to_string()),
        }
    }

    /// A one-layer image (z extent `0 0`, origin z = 0) of a 2D grid.
    pub fn from_dense_grid2(grid: &DenseGrid2, name: &str) -> ImageData {
        let [nx, ny] = grid.dims().map(|n| n as i64 - 1);
        let o = grid.origin();
        ImageData {
            extent: [0, nx, 0, ny, 0, 0],
            origin: Vec3::new(o.x, o.y, 0.0),
            spacing: [grid.spacing(); 3],
            point_data: vec![DataArray {
                name: name.to_string(),
                components: 1,
                values: grid.values().to_vec(),
            }],
            active_scalars: Some(name.to_string()),
        }
    }

    /// The 3D level-set grid of array `name` (see [`ImageData::scalars`] for the default). The
    /// grid's origin is the image's first point, so world positions are kept.
    ///
    /// Errors: no suitable array, NaN values, non-uniform spacing, and the grid's own checks
    /// (at least 3 points per axis, finite values).
    pub fn to_dense_grid3(&self, name: Option<&str>) -> Result<DenseGrid3> {
        let array = self.scalars(name)?;
        let spacing = self.uniform_spacing()?;
        DenseGrid3::new(
            self.dims(),
            self.first_point(),
            spacing,
            array.values.clone(),
        )
    }

    /// [`ImageData::to_dense_grid3`], moving the array's values into the grid instead of
    /// copying them (half the peak memory on a large image).
    pub fn into_dense_grid3(mut self, name: Option<&str>) -> Result<DenseGrid3> {
        let spacing = self.uniform_spacing()?;
        let values = self.take_scalars(name)?;
        DenseGrid3::new(self.dims(), self.first_point(), spacing, values)
    }

    /// [`ImageData::to_dense_grid2`], moving the array's values into the grid.
    pub fn into_dense_grid2(mut self, name: Option<&str>) -> Result<DenseGrid2> {
        let [nx, ny, nz] = self.dims();
        if nz != 1 {
            return Err(not_2d([nx, ny, nz]));
        }
        let spacing = self.uniform_spacing()?;
        let values = self.take_scalars(name)?;
        DenseGrid2::new([nx, ny], self.first_point().xy(), spacing, values)
    }

    /// The values of [`ImageData::scalars`], taken out of the image.
    fn take_scalars(&mut self, name: Option<&str>) -> Result<Vec<f64>> {
        let chosen = self.scalars(name)?.name.clone();
        let array = self
            .point_data
            .iter_mut()
            .find(|a| a.name == chosen)
            .map(|a| std::mem::take(&mut a.values));
        Ok(array.unwrap_or_default())
    }

    /// The 2D level-set grid of a one-layer image (z extent of one point).
    pub fn to_dense_grid2(&self, name: Option<&str>) -> Result<DenseGrid2> {
        let [nx, ny, nz] = self.dims();
        if nz != 1 {
            return Err(not_2d([nx, ny, nz]));
        }
        let array = self.scalars(name)?;
        let spacing = self.uniform_spacing()?;
        DenseGrid2::new(
            [nx, ny],
            self.first_point().xy(),
            spacing,
            array.values.clone(),
        )
    }
}

fn not_2d([nx, ny, nz]: [usize; 3]) -> Error {
    Error::InvalidInput(format!(
        "image of {nx}×{ny}×{nz} points is not 2D (a 2D level set has one z layer)"
    ))
}
