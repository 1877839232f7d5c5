//! NumPy arrays in: the borrowed slices the library's constructors copy from.

use curvkit::Vec3;
use numpy::{Element, PyReadonlyArray, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// The array's elements in memory order. The Python half passes C-contiguous arrays only, so a
/// failure here means it was bypassed; it is still an exception, never a crash.
pub fn contiguous<'a, T: Element, D: numpy::ndarray::Dimension>(
    array: &'a PyReadonlyArray<'_, T, D>,
) -> PyResult<&'a [T]> {
    array
        .as_slice()
        .map_err(|_| PyValueError::new_err("expected a C-contiguous array"))
}

/// The rows of an `(n, 3)` array as points.
pub fn vec3s(array: &PyReadonlyArray2<'_, f64>) -> PyResult<Vec<Vec3>> {
    if array.shape()[1] != 3 {
        return Err(PyValueError::new_err(format!(
            "vertices must have shape (n, 3), got {:?}",
            array.shape()
        )));
    }
    Ok(contiguous(array)?
        .chunks_exact(3)
        .map(|p| Vec3::new(p[0], p[1], p[2]))
        .collect())
}

/// The rows of an `(m, 3)` integer array as triangles over `vertices` vertices, every index
/// checked: the message names the first face out of range.
pub fn faces_u32(array: &PyReadonlyArray2<'_, i64>, vertices: usize) -> PyResult<Vec<[u32; 3]>> {
    if array.shape()[1] != 3 {
        return Err(PyValueError::new_err(format!(
            "faces must have shape (m, 3), triangles over vertex indices, got {:?}",
            array.shape()
        )));
    }
    contiguous(array)?
        .chunks_exact(3)
        .enumerate()
        .map(|(f, corners)| {
            let mut face = [0u32; 3];
            for (slot, &v) in face.iter_mut().zip(corners) {
                *slot = u32::try_from(v)
                    .ok()
                    .filter(|&v| (v as usize) < vertices)
                    .ok_or_else(|| {
                        PyValueError::new_err(format!(
                            "face {f} has vertex index {v}, outside 0..{vertices}"
                        ))
                    })?;
            }
            Ok(face)
        })
        .collect()
}
