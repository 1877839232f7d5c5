//! VTK cells turned into what curvkit reads: triangles (polygons, quads and pixels
//! fan-triangulated, strips unrolled) and a count of vertex cells. Shared by the XML PolyData and
//! UnstructuredGrid readers and the legacy reader, which store the same cell kinds in three
//! layouts.
//!
//! Cell type numbers are VTK's `VTKCellType` (`vtkCellType.h`, listed in the file-format
//! documentation <https://docs.vtk.org/en/latest/design_documents/VTKFileFormats.html>).

use crate::{Error, Result};

/// `VTK_VERTEX`.
pub(crate) const VERTEX: u8 = 1;
/// `VTK_POLY_VERTEX`.
pub(crate) const POLY_VERTEX: u8 = 2;
/// `VTK_TRIANGLE`.
pub(crate) const TRIANGLE: u8 = 5;
/// `VTK_TRIANGLE_STRIP`.
pub(crate) const TRIANGLE_STRIP: u8 = 6;
/// `VTK_POLYGON`.
pub(crate) const POLYGON: u8 = 7;
/// `VTK_PIXEL`: a quad whose corners are in x-then-y order, not around the boundary.
pub(crate) const PIXEL: u8 = 8;
/// `VTK_QUAD`.
pub(crate) const QUAD: u8 = 9;

/// Triangles and vertex cells collected from a file's cells.
#[derive(Debug, Default)]
pub(crate) struct Surface {
    pub triangles: Vec<[u32; 3]>,
    /// Polygons of more than three corners (quads and pixels included) split into a fan.
    pub triangulated_polygons: usize,
    /// Vertex and poly-vertex cells.
    pub vertex_cells: usize,
    /// `[cell, point]` for every point of a vertex or poly-vertex cell, `cell` numbering all
    /// cells added so far in order: how cell data of a file of vertex cells (ViennaLS's level-set
    /// export) reaches its points.
    pub vertex_points: Vec<[u32; 2]>,
    /// Cells added so far.
    cells: u32,
    points: usize,
    format: &'static str,
}

impl Surface {
    /// An empty surface over `points` points; `format` names the file kind in errors.
    pub fn new(points: usize, format: &'static str) -> Self {
        Surface {
            points,
            format,
            ..Surface::default()
        }
    }

    /// Adds one cell of VTK type `kind` over `corners` (point indices as stored, f64). Lines and
    /// volume cells are refused: a curve or a solid is not a surface curvkit measures, and
    /// taking only some cells of a file would measure a different shape than it holds.
    pub fn add(&mut self, kind: u8, corners: &[f64]) -> Result<()> {
        let corners = self.indices(corners)?;
        let cell = self.cells;
        self.cells = cell
            .checked_add(1)
            .ok_or_else(|| Error::format(self.format, "more than 2³² cells"))?;
        match kind {
            VERTEX | POLY_VERTEX => {
                self.vertex_cells += 1;
                self.vertex_points
                    .extend(corners.iter().map(|&p| [cell, p]));
            }
            TRIANGLE | POLYGON | QUAD => self.polygon(&corners)?,
            PIXEL => match corners.as_slice() {
                &[a, b, c, d] => self.polygon(&[a, b, d, c])?,
                _ => return Err(self.corner_count("pixel", corners.len())),
            },
            TRIANGLE_STRIP => self.strip(&corners)?,
            other => {
                return Err(Error::Unsupported(format!(
                    "{} cell type {other} ({}); curvkit reads vertices, triangles, polygons, \
                     quads, pixels and triangle strips",
                    self.format,
                    cell_name(other)
                )));
            }
        }
        Ok(())
    }

    /// A polygon as a fan around its first corner (VTK's own polygons are planar and convex
    /// where they come from meshing, which is what a fan assumes).
    pub fn polygon(&mut self, corners: &[u32]) -> Result<()> {
        if corners.len() < 3 {
            return Err(self.corner_count("polygon", corners.len()));
        }
        if corners.len() > 3 {
            self.triangulated_polygons += 1;
        }
        for w in corners[1..].windows(2) {
            self.triangles.push([corners[0], w[0], w[1]]);
        }
        Ok(())
    }

    /// A triangle strip: triangle `i` is corners `i, i+1, i+2`, every second one flipped so that
    /// all keep the strip's orientation (VTK's `vtkTriangleStrip`).
    pub fn strip(&mut self, corners: &[u32]) -> Result<()> {
        if corners.len() < 3 {
            return Err(self.corner_count("triangle strip", corners.len()));
        }
        for (i, w) in corners.windows(3).enumerate() {
            self.triangles.push(if i % 2 == 0 {
                [w[0], w[1], w[2]]
            } else {
                [w[1], w[0], w[2]]
            });
        }
        Ok(())
    }

    /// Point indices checked to be whole numbers naming a point.
    pub fn indices(&self, corners: &[f64]) -> Result<Vec<u32>> {
        corners
            .iter()
            .map(|&i| {
                if i.fract() == 0.0 && (0.0..self.points as f64).contains(&i) {
                    Ok(i as u32)
                } else {
                    Err(Error::format(
                        self.format,
                        format!(
                            "cell corner {i} is not a point index (the file has {} points)",
                            self.points
                        ),
                    ))
                }
            })
            .collect()
    }

    fn corner_count(&self, what: &str, corners: usize) -> Error {
        Error::format(self.format, format!("a {what} with {corners} corners"))
    }
}

/// Splits `connectivity` at XML-style `offsets` (the end of each cell, no leading 0), checking
/// that they rise and stay within it, and calls `each(cell, corners)`.
pub(crate) fn for_each_cell(
    connectivity: &[f64],
    offsets: &[f64],
    format: &'static str,
    mut each: impl FnMut(usize, &[f64]) -> Result<()>,
) -> Result<()> {
    let mut start = 0usize;
    for (cell, &end) in offsets.iter().enumerate() {
        let valid = end.fract() == 0.0 && end >= start as f64 && end <= connectivity.len() as f64;
        if !valid {
            return Err(Error::format(
                format,
                format!(
                    "cell {cell} ends at offset {end}, outside {start}..={} (offsets must rise \
                     within the connectivity)",
                    connectivity.len()
                ),
            ));
        }
        let end = end as usize;
        each(cell, &connectivity[start..end])?;
        start = end;
    }
    Ok(())
}

/// A cell type's VTK name, for messages.
fn cell_name(kind: u8) -> &'static str {
    match kind {
        0 => "empty cell",
        3 => "line",
        4 => "poly-line",
        10 => "tetrahedron",
        11 => "voxel",
        12 => "hexahedron",
        13 => "wedge",
        14 => "pyramid",
        21..=29 => "quadratic cell",
        _ => "not a surface cell",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polygons_fan_and_strips_keep_their_orientation() {
        let mut s = Surface::new(5, "vtu");
        s.add(QUAD, &[0.0, 1.0, 2.0, 3.0]).unwrap();
        s.add(TRIANGLE_STRIP, &[0.0, 1.0, 2.0, 3.0]).unwrap();
        s.add(PIXEL, &[0.0, 1.0, 2.0, 3.0]).unwrap();
        s.add(VERTEX, &[4.0]).unwrap();
        assert_eq!(
            s.triangles,
            [
                [0, 1, 2],
                [0, 2, 3],
                [0, 1, 2],
                [2, 1, 3],
                [0, 1, 3],
                [0, 3, 2]
            ]
        );
        assert_eq!((s.triangulated_polygons, s.vertex_cells), (2, 1));
        assert_eq!(s.vertex_points, [[3, 4]]);
    }

    #[test]
    fn bad_cells_are_refused() {
        let mut s = Surface::new(3, "vtu");
        assert!(s.add(TRIANGLE, &[0.0, 1.0, 3.0]).is_err());
        assert!(s.add(TRIANGLE, &[0.0, 1.5, 2.0]).is_err());
        assert!(s.add(POLYGON, &[0.0, 1.0]).is_err());
        let message = s.add(10, &[0.0, 1.0, 2.0, 0.0]).unwrap_err().to_string();
        assert!(message.contains("tetrahedron"), "{message}");
        let offsets_fall = for_each_cell(&[0.0, 1.0, 2.0], &[3.0, 2.0], "vtu", |_, _| Ok(()));
        assert!(offsets_fall.is_err());
        assert!(for_each_cell(&[0.0], &[2.0], "vtu", |_, _| Ok(())).is_err());
    }
}
