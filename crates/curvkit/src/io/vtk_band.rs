//! Narrow bands stored as VTK point sets: one vertex cell per defined grid point. Two writers
//! make such files, and both are read back as the sparse level set they list:
//!
//! - **ViennaLS** (`ToMesh` + `VTKWriter`, `.vtu` or `VTK_LEGACY` `.vtk`): points at
//!   `index · gridDelta` (its grids start at the origin), φ in grid units as the cell-data array
//!   `LSValues`, and whatever else the domain carried (`MeanCurvatures`, `Normals`,
//!   `SegmentID`, …) as further cell data. The grid delta is not in the file: it is the finest
//!   step between the points' coordinates, and every point must lie on that lattice. φ is
//!   multiplied by it into world units, as for `.lvst` ([`super::lvst`]). ViennaLS's other arrays
//!   are kept as [`BandFields`] named `ViennaLS:<name>`, so they sit beside curvkit's own
//!   `MeanCurvature` in the output without ever taking its name.
//! - **curvkit** ([`write_band_vtu`](super::vtk::write_band_vtu)): φ in world units as point
//!   data, with each point's integer grid index in [`BAND_INDEX_ARRAY`], from which spacing and
//!   origin are recovered.
//!
//! Only the listed points are defined. Inactive points of a tile take the side of the nearest
//! listed point ([`SparseGrid::from_points`]), and the estimators flag any sample whose stencil
//! leaves the band, so no curvature is computed from invented values.

use std::io::Read;
use std::path::Path;

use nalgebra::SVector;
use rustc_hash::FxHashMap;

use super::level_set_formats::SparseLevelSet;
use super::vtk::{self, BAND_INDEX_ARRAY, DataArray, PolyData};
use super::vtk_inputs::components;
use crate::surface::level_set::{IndexBox, SparseGrid};
use crate::{CurvatureField, Error, Result, ScalarField};

/// The cell-data array in which ViennaLS's `ToMesh` stores φ (grid units).
pub const VIENNALS_VALUES: &str = "LSValues";
/// The prefix of every array kept from a ViennaLS export.
pub const VIENNALS_PREFIX: &str = "ViennaLS:";
/// Bytes of a `.vtu` file's start that [`holds_band`] looks at: both writers name their marker
/// array first, before any data.
const PROBE_BYTES: u64 = 64 * 1024;
/// How far a coordinate may lie from its lattice point, in grid spacings: Float32 coordinates
/// of indices up to 10⁵ are this exact.
const LATTICE_TOLERANCE: f64 = 1e-2;

/// A narrow band read from a file, with the per-point values stored beside φ.
#[derive(Debug, Clone)]
pub struct BandFile {
    /// The defined points as a sparse grid.
    pub level_set: SparseLevelSet,
    /// Other per-point arrays of the file.
    pub fields: BandFields,
    /// The grid points that may be samples: the domain of a ViennaLS level set whose grid also
    /// holds ghost points beyond reflective or periodic sides, every point otherwise. Pass it as
    /// [`LevelSetParams::sample_box`](crate::curvature::level_set::LevelSetParams::sample_box).
    pub sample_box: IndexBox,
}

impl From<SparseLevelSet> for BandFile {
    fn from(level_set: SparseLevelSet) -> Self {
        BandFile {
            level_set,
            fields: BandFields::default(),
            sample_box: IndexBox::ALL,
        }
    }
}

/// Per-grid-point columns of a band file: one value per listed grid index.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BandFields {
    /// The grid index `(i, j, k)` of each row (`k = 0` in 2D).
    pub indices: Vec<[i64; 3]>,
    /// The columns, each with one value per row.
    pub columns: Vec<ScalarField>,
}

impl BandFields {
    /// Appends every column to `field` as an extra column, each sample taking the value at its
    /// grid index (the field's [`Grid`](crate::SampleAdjacency::Grid) adjacency), NaN where the
    /// file has none. A field without grid indices is left as it is.
    pub fn attach(&self, field: &mut CurvatureField) {
        let Some(grid) = field.adjacency.grid() else {
            return;
        };
        if self.columns.is_empty() {
            return;
        }
        let rows: FxHashMap<[i64; 3], usize> = self
            .indices
            .iter()
            .enumerate()
            .map(|(row, &index)| (index, row))
            .collect();
        let lookup: Vec<Option<usize>> =
            grid.indices.iter().map(|i| rows.get(i).copied()).collect();
        for column in &self.columns {
            let values = lookup
                .iter()
                .map(|row| row.map_or(f64::NAN, |r| column.values[r]))
                .collect();
            field.extra.push(ScalarField {
                name: column.name.clone(),
                values,
            });
        }
    }
}

/// Whether the `.vtu` at `path` is a band (a ViennaLS export or curvkit's band file) rather
/// than a surface or point set, from its first bytes: ViennaLS's cell data starts with
/// `LSValues`, curvkit's point data with [`BAND_INDEX_ARRAY`]. `false` for anything
/// unreadable, which the chosen reader then reports.
pub fn vtu_holds_band(path: &Path) -> bool {
    let mut head = Vec::new();
    let read = std::fs::File::open(path).and_then(|f| f.take(PROBE_BYTES).read_to_end(&mut head));
    read.is_ok() && xml_names_band(&head)
}

/// Whether the legacy `.vtk` at `path` is a ViennaLS band export: an unstructured grid whose
/// cell data holds `LSValues`. The cell data follows the points and cells, so the whole file is
/// searched (without holding it).
pub fn legacy_holds_band(path: &Path) -> bool {
    let marker = format!("\nSCALARS {VIENNALS_VALUES} ");
    let Ok(mut file) = std::fs::File::open(path) else {
        return false;
    };
    let finder = memchr::memmem::Finder::new(marker.as_bytes());
    let mut buffer = vec![0u8; 1 << 20];
    let mut kept = 0;
    loop {
        let Ok(read) = file.read(&mut buffer[kept..]) else {
            return false;
        };
        let filled = kept + read;
        if finder.find(&buffer[..filled]).is_some() {
            return true;
        }
        if read == 0 {
            return false;
        }
        // keep the tail, in case the marker straddles two reads
        kept = marker.len().min(filled);
        buffer.copy_within(filled - kept..filled, 0);
    }
}

/// The marker test of [`vtu_holds_band`] on a file's first bytes.
fn xml_names_band(head: &[u8]) -> bool {
    let text = String::from_utf8_lossy(head);
    let first_array_of = |section: &str| {
        let start = text.find(&format!("<{section}"))?;
        let rest = &text[start..];
        let end = rest.find(&format!("</{section}>")).unwrap_or(rest.len());
        let array = rest[..end].find("<DataArray")?;
        let name_at = rest[array..].find("Name=\"")? + array + 6;
        let name_end = rest[name_at..].find('"')? + name_at;
        Some(rest[name_at..name_end].to_string())
    };
    first_array_of("CellData").as_deref() == Some(VIENNALS_VALUES)
        || first_array_of("PointData").as_deref() == Some(BAND_INDEX_ARRAY)
}

/// Reads a band `.vtu` (see the module documentation).
pub(super) fn read_vtu_band(path: &Path) -> Result<BandFile> {
    band_from_points(vtk::read_unstructured_grid(path)?, "vtu")
}

/// Reads a ViennaLS band exported as legacy `.vtk`.
pub(super) fn read_legacy_band(path: &Path) -> Result<BandFile> {
    match vtk::read_legacy_vtk(path)? {
        vtk::LegacyVtk::Poly(poly) => band_from_points(poly, "vtk"),
        vtk::LegacyVtk::Image(_) => Err(Error::InvalidInput(
            "the .vtk file holds STRUCTURED_POINTS, a grid, not a band of points".into(),
        )),
    }
}

/// The band of `.vtu` bytes, as the format table reads a band `.vtu` file.
pub fn parse_vtu_band(bytes: &[u8]) -> Result<BandFile> {
    band_from_points(vtk::parse_unstructured_grid(bytes)?, "vtu")
}

/// The band a file of vertex cells lists: ViennaLS's when its cell data holds `LSValues`,
/// curvkit's when its point data holds [`BAND_INDEX_ARRAY`].
fn band_from_points(poly: PolyData, format: &'static str) -> Result<BandFile> {
    if !poly.triangles.is_empty() {
        return Err(Error::format(
            format,
            format!(
                "the file lists a level set's points but also holds {} triangles",
                poly.triangles.len()
            ),
        ));
    }
    if poly.points.is_empty() {
        return Err(Error::Empty(format!("the .{format} band has no points")));
    }
    if poly.cell_data.iter().any(|a| a.name == VIENNALS_VALUES) {
        viennals_band(poly, format)
    } else if poly.array(BAND_INDEX_ARRAY).is_some() {
        curvkit_band(poly, format)
    } else {
        Err(Error::format(
            format,
            format!(
                "not a level-set band: neither cell data `{VIENNALS_VALUES}` (ViennaLS) nor \
                 point data `{BAND_INDEX_ARRAY}` (curvkit)"
            ),
        ))
    }
}

/// ViennaLS's export: cell data per vertex cell, taken to the cell's points.
fn viennals_band(poly: PolyData, format: &'static str) -> Result<BandFile> {
    let n = poly.points.len();
    let mut cell_of = vec![u32::MAX; n];
    for &[cell, point] in &poly.vertex_points {
        let slot = &mut cell_of[point as usize];
        if *slot != u32::MAX {
            return Err(Error::format(
                format,
                format!("point {point} is in two vertex cells"),
            ));
        }
        *slot = cell;
    }
    if let Some(point) = cell_of.iter().position(|&c| c == u32::MAX) {
        return Err(Error::format(
            format,
            format!("point {point} is in no vertex cell, so it has no {VIENNALS_VALUES}"),
        ));
    }
    let dimension = if poly.points.iter().all(|p| p[2] == 0.0) {
        2
    } else {
        3
    };
    let spacing = lattice_spacing(&poly, dimension, format)?;
    let at_points = |array: &DataArray| -> Result<DataArray> {
        let c = array.components;
        let mut values = Vec::with_capacity(n * c);
        for &cell in &cell_of {
            let start = cell as usize * c;
            let tuple = array.values.get(start..start + c).ok_or_else(|| {
                Error::format(
                    format,
                    format!("cell data `{}` has no value for cell {cell}", array.name),
                )
            })?;
            values.extend_from_slice(tuple);
        }
        Ok(DataArray {
            name: array.name.clone(),
            components: c,
            values,
        })
    };
    let mut phi = Vec::new();
    let mut columns = Vec::new();
    for array in &poly.cell_data {
        let array = at_points(array)?;
        if array.name == VIENNALS_VALUES {
            if array.components != 1 {
                return Err(Error::format(
                    format,
                    format!("{VIENNALS_VALUES} has {} components", array.components),
                ));
            }
            phi = array.values.iter().map(|v| v * spacing).collect();
        } else {
            columns.extend(components(&array).into_iter().map(|c| ScalarField {
                name: format!("{VIENNALS_PREFIX}{}", c.name),
                values: c.values,
            }));
        }
    }
    let indices = poly
        .points
        .iter()
        .map(|p| lattice_index(p, spacing, format))
        .collect::<Result<Vec<_>>>()?;
    band_grid(
        dimension,
        SVector::zeros(),
        spacing,
        indices,
        &phi,
        columns,
        format,
    )
}

/// The finest step between the points' distinct coordinates on any axis: ViennaLS's grid
/// delta, since a band at least two points thick has neighbours one step apart. Refined by
/// least squares over every coordinate, so Float32 rounding of the first step does not carry.
fn lattice_spacing(poly: &PolyData, dimension: usize, format: &'static str) -> Result<f64> {
    let mut step = f64::INFINITY;
    for axis in 0..dimension {
        let mut c: Vec<f64> = poly.points.iter().map(|p| p[axis]).collect();
        if c.iter().any(|v| !v.is_finite()) {
            return Err(Error::format(format, "a point coordinate is not finite"));
        }
        c.sort_unstable_by(f64::total_cmp);
        c.dedup();
        step = c.windows(2).map(|w| w[1] - w[0]).fold(step, f64::min);
    }
    if !(step.is_finite() && step > 0.0) {
        return Err(Error::format(
            format,
            "the points do not span a grid: no two differ along an axis",
        ));
    }
    let (mut xi, mut ii) = (0.0, 0.0);
    for p in &poly.points {
        for axis in 0..dimension {
            let i = (p[axis] / step).round();
            xi += p[axis] * i;
            ii += i * i;
        }
    }
    Ok(if ii > 0.0 { xi / ii } else { step })
}

/// The grid index of a point at `index · spacing`, or an error naming a point off the lattice.
fn lattice_index(p: &crate::Vec3, spacing: f64, format: &'static str) -> Result<[i64; 3]> {
    let mut index = [0i64; 3];
    for (axis, slot) in index.iter_mut().enumerate() {
        let exact = p[axis] / spacing;
        let i = exact.round();
        if (exact - i).abs() > LATTICE_TOLERANCE || i.abs() > 1e15 {
            return Err(Error::format(
                format,
                format!(
                    "point ({}, {}, {}) is not on the grid of spacing {spacing} that the other \
                     points span",
                    p[0], p[1], p[2]
                ),
            ));
        }
        *slot = i as i64;
    }
    Ok(index)
}

/// curvkit's band file: φ in the one scalar point array besides the grid index (or `phi`),
/// spacing and origin fitted to the grid indices.
fn curvkit_band(poly: PolyData, format: &'static str) -> Result<BandFile> {
    let index_array = poly
        .array(BAND_INDEX_ARRAY)
        .filter(|a| a.components == 3)
        .ok_or_else(|| {
            Error::format(format, format!("{BAND_INDEX_ARRAY} must have 3 components"))
        })?;
    let indices = index_array
        .values
        .chunks_exact(3)
        .map(|c| {
            let whole = c.iter().all(|v| v.fract() == 0.0 && v.abs() < 1e15);
            whole
                .then(|| [c[0] as i64, c[1] as i64, c[2] as i64])
                .ok_or_else(|| Error::format(format, format!("grid index {c:?} is not integer")))
        })
        .collect::<Result<Vec<_>>>()?;
    let scalars: Vec<&DataArray> = poly
        .point_data
        .iter()
        .filter(|a| a.name != BAND_INDEX_ARRAY && a.components == 1)
        .collect();
    let phi = match scalars.as_slice() {
        [only] => *only,
        _ => poly.array(vtk::BAND_ARRAY).ok_or_else(|| {
            Error::format(
                format,
                format!(
                    "which point-data array holds φ? none is called `{}` and there are {}",
                    vtk::BAND_ARRAY,
                    scalars.len()
                ),
            )
        })?,
    };
    let dimension = if indices.iter().all(|i| i[2] == 0) && poly.points.iter().all(|p| p[2] == 0.0)
    {
        2
    } else {
        3
    };
    let (origin, spacing) = fit_frame(&poly.points, &indices, dimension, format)?;
    let columns = poly
        .point_data
        .iter()
        .filter(|a| a.name != BAND_INDEX_ARRAY && a.name != phi.name)
        .flat_map(components)
        .collect();
    band_grid(
        dimension,
        origin,
        spacing,
        indices,
        &phi.values,
        columns,
        format,
    )
}

/// Origin and spacing with `point = origin + index · spacing`, from the two points farthest
/// apart in index along some axis, checked against every point.
fn fit_frame(
    points: &[crate::Vec3],
    indices: &[[i64; 3]],
    dimension: usize,
    format: &'static str,
) -> Result<(crate::Vec3, f64)> {
    let mut best: Option<(i64, f64)> = None;
    for axis in 0..dimension {
        let lowest = (0..indices.len()).min_by_key(|&r| indices[r][axis]);
        let highest = (0..indices.len()).max_by_key(|&r| indices[r][axis]);
        if let (Some(lo), Some(hi)) = (lowest, highest) {
            let span = indices[hi][axis] - indices[lo][axis];
            if span > best.map_or(0, |b| b.0) {
                best = Some((span, (points[hi][axis] - points[lo][axis]) / span as f64));
            }
        }
    }
    let spacing = match best {
        Some((_, h)) if h.is_finite() && h > 0.0 => h,
        _ => {
            return Err(Error::format(
                format,
                "the grid indices do not give a positive spacing",
            ));
        }
    };
    let index_vector = |i: &[i64; 3]| crate::Vec3::new(i[0] as f64, i[1] as f64, i[2] as f64);
    let origin = points[0] - index_vector(&indices[0]) * spacing;
    if let Some(r) = (0..points.len()).find(|&r| {
        let off = points[r] - origin - index_vector(&indices[r]) * spacing;
        off.amax() > LATTICE_TOLERANCE * spacing
    }) {
        return Err(Error::format(
            format,
            format!(
                "point {r} does not sit at its grid index {:?} (spacing {spacing})",
                indices[r]
            ),
        ));
    }
    Ok((origin, spacing))
}

/// The sparse grid of listed points, with the band half-width one spacing past the largest
/// |φ| (as for `.lvst`), so no background value reads nearer the surface than a listed one.
fn band_grid(
    dimension: usize,
    origin: crate::Vec3,
    spacing: f64,
    indices: Vec<[i64; 3]>,
    phi: &[f64],
    columns: Vec<ScalarField>,
    format: &'static str,
) -> Result<BandFile> {
    if phi.len() != indices.len() {
        return Err(Error::format(
            format,
            format!("{} points but {} values of φ", indices.len(), phi.len()),
        ));
    }
    if let Some(v) = phi.iter().find(|v| !v.is_finite()) {
        return Err(Error::format(format, format!("a value of φ is {v}")));
    }
    let largest = phi.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let background = largest + spacing;
    let level_set = if dimension == 2 {
        let points: Vec<([i64; 2], f64)> = indices
            .iter()
            .zip(phi)
            .map(|(i, &v)| ([i[0], i[1]], v))
            .collect();
        SparseLevelSet::D2(SparseGrid::from_points(
            origin.xy(),
            spacing,
            background,
            &points,
        )?)
    } else {
        let points: Vec<([i64; 3], f64)> = indices.iter().zip(phi).map(|(i, &v)| (*i, v)).collect();
        SparseLevelSet::D3(SparseGrid::from_points(
            origin, spacing, background, &points,
        )?)
    };
    Ok(BandFile {
        level_set,
        fields: BandFields { indices, columns },
        sample_box: IndexBox::ALL,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn viennals_vtu(points: &[[f64; 3]], values: &[f64]) -> String {
        let n = points.len();
        let list = |v: &mut dyn Iterator<Item = String>| v.collect::<Vec<_>>().join(" ");
        format!(
            "<VTKFile type=\"UnstructuredGrid\"><UnstructuredGrid><Piece NumberOfPoints=\"{n}\" \
             NumberOfCells=\"{n}\"><PointData></PointData><CellData><DataArray type=\"Float32\" \
             Name=\"LSValues\" format=\"ascii\">{}</DataArray><DataArray type=\"Float32\" \
             Name=\"MeanCurvatures\" format=\"ascii\">{}</DataArray></CellData><Points>\
             <DataArray type=\"Float32\" NumberOfComponents=\"3\" format=\"ascii\">{}\
             </DataArray></Points><Cells><DataArray type=\"Int64\" Name=\"connectivity\" \
             format=\"ascii\">{}</DataArray><DataArray type=\"Int64\" Name=\"offsets\" \
             format=\"ascii\">{}</DataArray><DataArray type=\"UInt8\" Name=\"types\" \
             format=\"ascii\">{}</DataArray></Cells></Piece></UnstructuredGrid></VTKFile>",
            list(&mut values.iter().rev().map(|v| v.to_string())),
            list(&mut (0..n).map(|i| (i as f64 / 10.0).to_string())),
            list(&mut points.iter().flatten().map(|v| v.to_string())),
            list(&mut (0..n).rev().map(|i| i.to_string())),
            list(&mut (1..=n).map(|i| i.to_string())),
            list(&mut (0..n).map(|_| "1".to_string())),
        )
    }

    /// A 2D band across the line x = 0.25 at spacing 0.5: x ∈ {−0.5, 0, 0.5, 1}, y ∈ {0, 0.5}.
    fn line_band() -> (Vec<[f64; 3]>, Vec<f64>) {
        let mut points = Vec::new();
        let mut values = Vec::new();
        for j in 0..2 {
            for i in -1..3 {
                points.push([i as f64 * 0.5, j as f64 * 0.5, 0.0]);
                values.push((i as f64 * 0.5 - 0.25) / 0.5);
            }
        }
        (points, values)
    }

    #[test]
    fn a_viennals_export_becomes_its_band_in_world_units() {
        let (points, values) = line_band();
        let text = viennals_vtu(&points, &values);
        assert!(xml_names_band(text.as_bytes()));
        let band = parse_vtu_band(text.as_bytes()).unwrap();
        let SparseLevelSet::D2(grid) = &band.level_set else {
            panic!("a flat band is 2D");
        };
        assert_eq!((grid.active_count(), grid.spacing()), (8, 0.5));
        assert!((grid.probe([2, 1]).unwrap() - 0.75).abs() < 1e-6);
        assert!((grid.probe([-1, 0]).unwrap() + 0.75).abs() < 1e-6);
        // cells are listed in reverse, so cell data reaches points through the cells
        let mean = &band.fields.columns[0];
        assert_eq!(mean.name, "ViennaLS:MeanCurvatures");
        assert!((mean.values[0] - 0.7).abs() < 1e-6);
        assert_eq!(band.fields.indices[0], [-1, 0, 0]);
    }

    #[test]
    fn points_off_the_lattice_and_surfaces_are_refused() {
        let (mut points, values) = line_band();
        points[3][0] = 0.8;
        let message = parse_vtu_band(viennals_vtu(&points, &values).as_bytes())
            .unwrap_err()
            .to_string();
        assert!(message.contains("not on the grid"), "{message}");
        let (points, values) = line_band();
        let short = viennals_vtu(&points, &values[..7]);
        assert!(parse_vtu_band(short.as_bytes()).is_err());
        let plain = "<VTKFile type=\"UnstructuredGrid\"><UnstructuredGrid><Piece \
                     NumberOfPoints=\"1\" NumberOfCells=\"0\"><Points><DataArray \
                     type=\"Float32\" NumberOfComponents=\"3\" format=\"ascii\">0 0 0\
                     </DataArray></Points></Piece></UnstructuredGrid></VTKFile>";
        assert!(!xml_names_band(plain.as_bytes()));
        let message = parse_vtu_band(plain.as_bytes()).unwrap_err().to_string();
        assert!(message.contains("not a level-set band"), "{message}");
    }
}
