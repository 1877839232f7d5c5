//! A sparse level set as its band points: a VTK XML UnstructuredGrid (`.vtu`) with one vertex
//! cell (VTK_VERTEX) per active grid point and φ as point data, for grids too large for a dense
//! `.vti`. This is the layout ViennaLS writes with `ToMesh` + `VTKWriter` (one point per
//! defined grid point, its values in `LSValues`); curvkit names the array like its `.vti`
//! writer, [`BAND_ARRAY`], unless told otherwise.

use std::path::Path;

use super::VtkWriteOptions;
use super::data::Values;
use super::file::Writer;
use crate::surface::level_set::{Grid, SparseGrid};
use crate::{Error, Result};

/// VTK's cell type of a single vertex.
const VTK_VERTEX: u8 = 1;

/// Default name of the φ array ([`LevelSetWriteOptions`](crate::io::LevelSetWriteOptions)
/// writes `.vti` files with the same name).
pub const BAND_ARRAY: &str = "phi";
/// Name of the point-data array holding each point's grid index.
pub const BAND_INDEX_ARRAY: &str = "GridIndex";

/// The `.vtu` bytes of the band of `grid`: points at the active grid points (z = 0 in 2D) in the
/// grid's tile order, point data `array` (φ) and [`BAND_INDEX_ARRAY`] (the integer grid index,
/// three components), one VTK_VERTEX cell per point.
///
/// Errors: the grid has no active point ([`Error::Empty`]), a value beyond Float32 when
/// `options.float32` is set.
pub fn band_vtu<const D: usize>(
    grid: &SparseGrid<D>,
    array: &str,
    options: &VtkWriteOptions,
) -> Result<Vec<u8>> {
    let mut points = Vec::new();
    let mut phi = Vec::new();
    let mut indices = Vec::new();
    for (index, v) in grid.active_points() {
        let world = grid.world(index);
        for a in 0..3 {
            points.push(if a < D { world[a] } else { 0.0 });
            indices.push(if a < D { index[a] } else { 0 });
        }
        phi.push(v);
    }
    let n = phi.len();
    if n == 0 {
        return Err(Error::Empty("the level set has no active point".into()));
    }
    let comment = format!(
        "written by curvkit: the {n} active points of a {D}D sparse level set (spacing {}, \
         background {}), point data {array} and {BAND_INDEX_ARRAY}",
        grid.spacing(),
        grid.background()
    );
    let mut w = Writer::new("UnstructuredGrid", options, &comment);
    w.xml.push_str(&format!(
        "  <UnstructuredGrid>\n    <Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">\n      \
         <PointData Scalars=\"{}\">\n",
        super::xml::escape(array)
    ));
    // the index array first: readers tell a band from a point set by the first array's name
    w.array(
        "DataArray",
        8,
        BAND_INDEX_ARRAY,
        3,
        &Values::I64(indices),
        "",
    )?;
    let values = w.floats(array, &phi)?;
    w.array("DataArray", 8, array, 1, &values, "")?;
    w.xml.push_str("      </PointData>\n      <Points>\n");
    let values = w.floats("Points", &points)?;
    w.array("DataArray", 8, "Points", 3, &values, "")?;
    w.xml.push_str("      </Points>\n      <Cells>\n");
    let connectivity = Values::steps(0, 1, n);
    w.array("DataArray", 8, "connectivity", 1, &connectivity, "")?;
    let offsets = Values::steps(1, 1, n);
    w.array("DataArray", 8, "offsets", 1, &offsets, "")?;
    w.array(
        "DataArray",
        8,
        "types",
        1,
        &Values::U8(vec![VTK_VERTEX; n]),
        "",
    )?;
    w.xml
        .push_str("      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n");
    Ok(w.into_bytes())
}

/// Writes the band of `grid` as a `.vtu` file ([`band_vtu`]) through a temporary sibling
/// renamed into place, so an interrupted write never leaves a truncated file.
pub fn write_band_vtu<const D: usize>(
    path: &Path,
    grid: &SparseGrid<D>,
    array: &str,
    options: &VtkWriteOptions,
) -> Result<()> {
    let bytes = band_vtu(grid, array, options)?;
    crate::io::atomic::write_atomically(path, &bytes)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Vec3;
    use crate::convert::{ShapeGridParams, sparse_grid_from_shape};
    use crate::io::vtk::Encoding;
    use crate::io::vtk::file::VtkFile;
    use crate::shapes::Sphere;

    #[test]
    fn band_round_trips_through_the_vtu_reader() {
        let sphere = Sphere::new(Vec3::zeros(), 1.0).unwrap();
        let grid = sparse_grid_from_shape(&sphere, 0.2, &ShapeGridParams::default()).unwrap();
        for encoding in [Encoding::Appended, Encoding::Base64, Encoding::Ascii] {
            let options = VtkWriteOptions {
                encoding,
                ..VtkWriteOptions::default()
            };
            let bytes = band_vtu(&grid, "LSValues", &options).unwrap();
            let file = VtkFile::parse(&bytes, "vtu", "UnstructuredGrid").unwrap();
            let piece = file
                .dataset("UnstructuredGrid")
                .unwrap()
                .child("Piece")
                .unwrap();
            let n = grid.active_count();
            let data = piece.child("PointData").unwrap();
            let arrays: Vec<_> = data
                .children
                .iter()
                .map(|e| file.array(e, n).unwrap())
                .collect();
            assert_eq!(arrays[0].name, BAND_INDEX_ARRAY);
            assert_eq!(arrays[1].name, "LSValues");
            let back = match crate::io::vtk_band::parse_vtu_band(&bytes)
                .unwrap()
                .level_set
            {
                crate::io::SparseLevelSet::D3(g) => g,
                crate::io::SparseLevelSet::D2(_) => panic!("a sphere's band is 3D"),
            };
            assert_eq!(back.active_count(), grid.active_count());
            assert!((back.spacing() - 0.2).abs() < 1e-12);
            assert!((back.origin() - grid.origin()).amax() < 1e-12);
            for (index, v) in grid.active_points() {
                assert_eq!(back.probe(index), Some(v));
            }
            let points = file
                .array(
                    piece.child("Points").unwrap().child("DataArray").unwrap(),
                    n,
                )
                .unwrap();
            for i in 0..n {
                let index: [i64; 3] = std::array::from_fn(|a| arrays[0].values[3 * i + a] as i64);
                assert_eq!(grid.probe(index), Some(arrays[1].values[i]));
                for (a, &at) in index.iter().enumerate() {
                    let expected = at as f64 * 0.2;
                    assert!((points.values[3 * i + a] - expected).abs() < 1e-12);
                }
            }
        }
    }

    #[test]
    fn an_empty_band_is_an_error() {
        let grid = crate::surface::level_set::SparseGrid2::from_fn(
            nalgebra::Vector2::zeros(),
            1.0,
            1.0,
            Vec::new(),
            |_| crate::surface::level_set::BandValue::Outside,
        )
        .unwrap();
        let options = VtkWriteOptions::default();
        assert!(matches!(
            band_vtu(&grid, BAND_ARRAY, &options),
            Err(Error::Empty(_))
        ));
    }
}
