//! Results out: the library's own vectors, shown to NumPy as read-only arrays whose memory stays
//! the result object's, so nothing is copied and nothing can outlive it.

use curvkit::curvature::point_cloud::NormalEstimate;
use curvkit::{CurvatureField, Quality, SampleAdjacency, Vec3};
use numpy::ndarray::{ArrayView1, ArrayView2};
use numpy::{Element, PyArray1, PyArray2, PyArrayMethods};
use pyo3::exceptions::{PyAttributeError, PyKeyError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The snake_case spelling of a point-data name (`PrincipalCurvature1` →
/// `principal_curvature_1`): the result's column names are the files' names as Python spells
/// names, so that a column and its array in a `.vtp` file are found by the same word.
pub fn snake_case(name: &str) -> String {
    let mut out = String::with_capacity(name.len() + 4);
    let mut previous: Option<char> = None;
    for c in name.chars() {
        if let Some(p) = previous {
            let starts_word = (c.is_ascii_uppercase()
                && (p.is_ascii_lowercase() || p.is_ascii_digit()))
                || (c.is_ascii_digit() && p.is_ascii_alphabetic());
            if starts_word {
                out.push('_');
            }
        }
        out.push(c.to_ascii_lowercase());
        previous = Some(c);
    }
    out
}

/// A read-only NumPy view of `values`, kept alive by `owner`.
///
/// # Safety
/// `values` must live inside `owner`'s Rust value and never be moved or changed while `owner`
/// lives: true of the frozen result classes below, which never change after construction.
unsafe fn view1<'py, T: Element>(values: &[T], owner: &Bound<'py, PyAny>) -> Bound<'py, PyAny> {
    let view = ArrayView1::from(values);
    // SAFETY: as the function's contract says.
    let array = unsafe { PyArray1::borrow_from_array(&view, owner.clone()) };
    array.readwrite().make_nonwriteable();
    array.into_any()
}

/// A read-only `(n, 3)` NumPy view of `vectors`, kept alive by `owner`.
///
/// # Safety
/// As [`view1`].
unsafe fn view3<'py>(vectors: &[Vec3], owner: &Bound<'py, PyAny>) -> Bound<'py, PyAny> {
    // nalgebra's Vector3<f64> is `#[repr(C)]` over `[[f64; 3]; 1]`: three f64 in a row, with
    // f64's alignment, so a slice of them is a slice of `[f64; 3]`.
    const _: () = assert!(size_of::<Vec3>() == size_of::<[f64; 3]>());
    const _: () = assert!(align_of::<Vec3>() == align_of::<[f64; 3]>());
    // SAFETY: the layout asserted above; the pointer is the slice's, valid for n rows.
    let rows =
        unsafe { std::slice::from_raw_parts(vectors.as_ptr().cast::<[f64; 3]>(), vectors.len()) };
    // SAFETY: as the function's contract says.
    unsafe { view_rows(rows, owner) }
}

/// A read-only `(n, 3)` NumPy view of `rows`, kept alive by `owner`.
///
/// # Safety
/// As [`view1`].
unsafe fn view_rows<'py, T: Element>(
    rows: &[[T; 3]],
    owner: &Bound<'py, PyAny>,
) -> Bound<'py, PyAny> {
    let flat = rows.as_flattened();
    let view = ArrayView2::from_shape((rows.len(), 3), flat).expect("3n values make n rows");
    // SAFETY: as the function's contract says.
    let array = unsafe { PyArray2::borrow_from_array(&view, owner.clone()) };
    array.readwrite().make_nonwriteable();
    array.into_any()
}

/// The quality bits as unsigned integers, a view of the same memory.
fn quality_bits(quality: &[Quality]) -> &[u32] {
    // `Quality` is a bitflags type: `#[repr(transparent)]` over u32.
    const _: () = assert!(size_of::<Quality>() == size_of::<u32>());
    // SAFETY: the transparent layout asserted above.
    unsafe { std::slice::from_raw_parts(quality.as_ptr().cast::<u32>(), quality.len()) }
}

/// `{name: bit}` for every Quality bit, in bit order, as `.vtp` files list them.
pub fn quality_names(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let names = PyDict::new(py);
    for (bit, name) in Quality::NAMES {
        names.set_item(name, bit.bits())?;
    }
    Ok(names)
}

/// Curvature at the surface samples, one row per sample: `curvkit.curvature_points`,
/// `curvature_mesh` and `curvature_grid` return it, `curvkit.write` writes it.
#[pyclass(frozen, module = "curvkit", name = "CurvatureResult")]
pub struct Field {
    pub field: CurvatureField,
}

impl Field {
    pub fn new(field: CurvatureField) -> Self {
        Field { field }
    }

    /// Every column's name and a view of it, in the order files store them.
    fn columns<'py>(slf: &Bound<'py, Self>) -> Vec<(String, Bound<'py, PyAny>)> {
        let f = &slf.get().field;
        let owner = slf.as_any();
        // SAFETY (every view below): the field lives in the frozen object `owner` and is never
        // changed after construction.
        let mut out = unsafe {
            vec![
                ("positions".to_string(), view3(&f.positions, owner)),
                ("mean_curvature".to_string(), view1(&f.mean, owner)),
                ("gaussian_curvature".to_string(), view1(&f.gaussian, owner)),
                (
                    "principal_curvature_1".to_string(),
                    view1(&f.principal_first, owner),
                ),
                (
                    "principal_curvature_2".to_string(),
                    view1(&f.principal_second, owner),
                ),
                ("normals".to_string(), view3(&f.normals, owner)),
                (
                    "quality".to_string(),
                    view1(quality_bits(&f.quality), owner),
                ),
            ]
        };
        unsafe {
            if let Some(d) = &f.directions {
                out.push(("principal_direction_1".into(), view3(&d.first, owner)));
                out.push(("principal_direction_2".into(), view3(&d.second, owner)));
            }
            if let Some(p) = &f.sample_positions {
                out.push(("sample_position".into(), view3(p, owner)));
            }
            if let SampleAdjacency::Grid(grid) = &f.adjacency {
                out.push(("grid_index".into(), view_rows(&grid.indices, owner)));
            }
            for extra in &f.extra {
                out.push((snake_case(&extra.name), view1(&extra.values, owner)));
            }
            for label in &f.labels {
                out.push((snake_case(&label.name), view1(&label.values, owner)));
            }
        }
        out
    }

    fn column<'py>(slf: &Bound<'py, Self>, name: &str) -> Option<Bound<'py, PyAny>> {
        Self::columns(slf)
            .into_iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v)
    }
}

#[pymethods]
impl Field {
    /// Number of samples.
    fn __len__(&self) -> usize {
        self.field.len()
    }

    /// The estimator that made the result, as files record it (`"level-set/general"`, …).
    #[getter]
    fn method(&self) -> &str {
        &self.field.method
    }

    /// 2 for curves (level sets of 2D grids, 2D clouds), 3 for surfaces.
    #[getter]
    fn dimension(&self) -> u8 {
        self.field.dimension
    }

    /// Number of samples whose values can be used (no invalid Quality bit).
    #[getter]
    fn valid_count(&self) -> usize {
        self.field.valid_count()
    }

    /// `{name: bit}` of every Quality bit.
    #[getter]
    fn quality_names<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        quality_names(py)
    }

    /// The column names, in the order files store them.
    #[getter]
    fn names(slf: &Bound<'_, Self>) -> Vec<String> {
        Self::columns(slf).into_iter().map(|(n, _)| n).collect()
    }

    /// The triangles of a mesh result, `(m, 3)` vertex indices; `None` for other results.
    #[getter]
    fn triangles<'py>(slf: &Bound<'py, Self>) -> PyResult<Option<Bound<'py, PyAny>>> {
        let SampleAdjacency::Triangles(t) = &slf.get().field.adjacency else {
            return Ok(None);
        };
        let flat: Vec<u32> = t.iter().flatten().copied().collect();
        let array = PyArray1::from_vec(slf.py(), flat).reshape([t.len(), 3])?;
        Ok(Some(array.into_any()))
    }

    /// Every column by name, as a `dict` of read-only NumPy arrays sharing the result's memory.
    fn to_dict<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyDict>> {
        let dict = PyDict::new(slf.py());
        for (name, array) in Self::columns(slf) {
            dict.set_item(name, array)?;
        }
        Ok(dict)
    }

    fn __getitem__<'py>(slf: &Bound<'py, Self>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        Self::column(slf, name).ok_or_else(|| PyKeyError::new_err(name.to_string()))
    }

    fn __contains__(slf: &Bound<'_, Self>, name: &str) -> bool {
        Self::column(slf, name).is_some()
    }

    /// Columns as attributes: `result.mean_curvature`, `result.jet_residual`, …
    fn __getattr__<'py>(slf: &Bound<'py, Self>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        Self::column(slf, name).ok_or_else(|| {
            PyAttributeError::new_err(format!(
                "CurvatureResult has no column `{name}` (it has {})",
                Self::names(slf).join(", ")
            ))
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "CurvatureResult({} samples, {} valid, method {:?})",
            self.field.len(),
            self.field.valid_count(),
            self.field.method
        )
    }
}

/// Oriented normals of a point cloud: `curvkit.normals` returns it, `curvkit.write` writes it.
#[pyclass(frozen, module = "curvkit", name = "NormalsResult")]
pub struct Normals {
    pub points: Vec<Vec3>,
    pub dimension: u8,
    pub estimate: NormalEstimate,
}

impl Normals {
    pub fn new(points: Vec<Vec3>, dimension: u8, estimate: NormalEstimate) -> Self {
        Normals {
            points,
            dimension,
            estimate,
        }
    }

    fn columns<'py>(slf: &Bound<'py, Self>) -> Vec<(String, Bound<'py, PyAny>)> {
        let n = slf.get();
        let owner = slf.as_any();
        // SAFETY: the vectors live in the frozen object `owner`, never changed.
        unsafe {
            vec![
                ("positions".into(), view3(&n.points, owner)),
                ("normals".into(), view3(&n.estimate.normals, owner)),
                (
                    "quality".into(),
                    view1(quality_bits(&n.estimate.quality), owner),
                ),
                (
                    "surface_variation".into(),
                    view1(&n.estimate.surface_variation, owner),
                ),
            ]
        }
    }
}

#[pymethods]
impl Normals {
    fn __len__(&self) -> usize {
        self.points.len()
    }

    /// 2 or 3, as the input cloud.
    #[getter]
    fn dimension(&self) -> u8 {
        self.dimension
    }

    /// `{name: bit}` of every Quality bit.
    #[getter]
    fn quality_names<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        quality_names(py)
    }

    /// The column names.
    #[getter]
    fn names(slf: &Bound<'_, Self>) -> Vec<String> {
        Self::columns(slf).into_iter().map(|(n, _)| n).collect()
    }

    /// Every column by name, as a `dict` of read-only NumPy arrays sharing the result's memory.
    fn to_dict<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyDict>> {
        let dict = PyDict::new(slf.py());
        for (name, array) in Self::columns(slf) {
            dict.set_item(name, array)?;
        }
        Ok(dict)
    }

    fn __getitem__<'py>(slf: &Bound<'py, Self>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        Self::columns(slf)
            .into_iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v)
            .ok_or_else(|| PyKeyError::new_err(name.to_string()))
    }

    fn __getattr__<'py>(slf: &Bound<'py, Self>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        Self::__getitem__(slf, name)
            .map_err(|_| PyAttributeError::new_err(format!("NormalsResult has no column `{name}`")))
    }

    fn __repr__(&self) -> String {
        let flagged = self
            .estimate
            .quality
            .iter()
            .filter(|q| !q.is_good())
            .count();
        format!(
            "NormalsResult({} points, {flagged} flagged)",
            self.points.len()
        )
    }
}
