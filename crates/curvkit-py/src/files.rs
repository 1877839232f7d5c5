//! `curvkit.read` and `curvkit.write`: every format of the library's one table
//! (`curvkit::io::FORMATS`), dispatched by extension as the command line dispatches.

use std::path::{Path, PathBuf};

use curvkit::io::point_formats::OrientedPoints;
use curvkit::io::stl::WeldTolerance;
use curvkit::io::vtk::{Compressor, Encoding, VtkWriteOptions};
use curvkit::io::{
    Format, LevelSetGrid, LevelSetReadOptions, LevelSetWriteOptions, SparseLevelSet, format_for,
};
use curvkit::surface::mesh::TriMesh;
use curvkit::{Vec3, io::npy::AxisOrder};
use numpy::{
    IntoPyArray, PyArray1, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArrayDyn,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::arrays::{contiguous, faces_u32, vec3s};
use crate::errors::exception;
use crate::field::{Field, Normals};

/// A library result about `path` as an exception worded as `curvkit` words it.
fn for_file<T>(path: &Path, result: curvkit::Result<T>) -> PyResult<T> {
    result.map_err(|e| exception(Some(path), e))
}

fn format(path: &Path) -> PyResult<&'static Format> {
    format_for(path).map_err(|e| exception(None, e.into()))
}

/// `(n, 3)` float64 array of points, moved into NumPy without a copy.
fn points_array(py: Python<'_>, points: Vec<Vec3>) -> PyResult<Bound<'_, PyAny>> {
    let n = points.len();
    let flat: Vec<f64> = points.into_iter().flat_map(|p| [p.x, p.y, p.z]).collect();
    Ok(flat.into_pyarray(py).reshape([n, 3])?.into_any())
}

/// A dense grid's values as `phi[i, j, k]` (axis 0 is x): the library's x-fastest vector,
/// moved into NumPy as a C-order `[k, j, i]` array and transposed, which is a view, not a copy.
fn grid_array<'py, const D: usize>(
    py: Python<'py>,
    dims: [usize; D],
    values: Vec<f64>,
) -> PyResult<Bound<'py, PyAny>> {
    let reversed: Vec<usize> = dims.iter().rev().copied().collect();
    let array = values.into_pyarray(py).reshape(reversed)?;
    array.call_method0("transpose")
}

/// Reads `path` as the command line would: `("points", positions, normals, fields, dimension)`,
/// `("mesh", vertices, faces)`, `("grid", phi, spacing, origin)` or, for a narrow band
/// (`.lvst`), `("band", indices, values, spacing, origin)`.
#[pyfunction]
#[pyo3(signature = (*, path, points, array, origin, spacing, axes, weld_tolerance))]
#[allow(clippy::too_many_arguments)]
fn read<'py>(
    py: Python<'py>,
    path: PathBuf,
    points: bool,
    array: Option<String>,
    origin: Option<Vec<f64>>,
    spacing: Option<f64>,
    axes: &str,
    weld_tolerance: f64,
) -> PyResult<Bound<'py, PyTuple>> {
    let format = format(&path)?;
    let reader = format.reader.ok_or_else(|| {
        PyValueError::new_err(format!(
            "{}: {} files are written, not read",
            path.display(),
            format.name
        ))
    })?;
    if let Some(read) = format.band_reader(&path).filter(|_| !points) {
        let band = py.detach(|| for_file(&path, read(&path)))?;
        // the file's own points, without the ghosts beyond reflective and periodic sides
        let domain = band.sample_box;
        return match band.level_set {
            SparseLevelSet::D3(g) => band_tuple(
                py,
                g.active_points()
                    .filter(|(i, _)| domain.contains(i))
                    .collect(),
                g.spacing(),
                g.origin().as_slice(),
            ),
            SparseLevelSet::D2(g) => band_tuple(
                py,
                g.active_points()
                    .filter(|(i, _)| domain.contains(i))
                    .collect(),
                g.spacing(),
                g.origin().as_slice(),
            ),
        };
    }
    if format.holds_level_set(&path) && !points {
        let read = reader.level_set().ok_or_else(|| {
            PyValueError::new_err(format!("{}: holds no level set", path.display()))
        })?;
        let is_npy = format.extensions.contains(&"npy");
        let npy_origin = match (origin, is_npy) {
            (Some(o), _) => Vec3::new(o[0], o[1], *o.get(2).unwrap_or(&0.0)),
            (None, true) => {
                return Err(PyValueError::new_err(format!(
                    "{} is a .npy array, which holds no coordinates: give the world position of \
                     element [0, 0, 0] as origin=(x, y, z) (and the spacing as spacing=dx)",
                    path.display()
                )));
            }
            (None, false) => Vec3::zeros(),
        };
        let options = LevelSetReadOptions {
            array,
            npy_origin,
            npy_spacing: spacing,
            npy_axes: axis_order(axes)?,
        };
        let grid = py.detach(|| for_file(&path, read(&path, &options)))?;
        return match grid {
            LevelSetGrid::D3(g) => {
                let (dims, spacing, origin) = (g.dims(), g.spacing(), g.origin());
                let phi = grid_array(py, dims, g.into_values())?;
                ("grid", phi, spacing, origin.as_slice().to_vec()).into_pyobject(py)
            }
            LevelSetGrid::D2(g) => {
                let (dims, spacing, origin) = (g.dims(), g.spacing(), g.origin());
                let phi = grid_array(py, dims, g.into_values())?;
                ("grid", phi, spacing, origin.as_slice().to_vec()).into_pyobject(py)
            }
        };
    }
    match (reader.mesh(), reader.points()) {
        (Some(read), reader_points) if !points || reader_points.is_none() => {
            if points {
                return Err(PyValueError::new_err(format!(
                    "{}: points=True reads a file's vertices as points; {} files are meshes only",
                    path.display(),
                    format.name
                )));
            }
            let weld = weld(weld_tolerance)?;
            let data = py.detach(|| for_file(&path, read(&path, weld)))?;
            let n = data.faces.len();
            let faces: Vec<i64> = data.faces.iter().flatten().map(|&v| i64::from(v)).collect();
            let faces = faces.into_pyarray(py).reshape([n, 3])?;
            ("mesh", points_array(py, data.positions)?, faces).into_pyobject(py)
        }
        (_, Some(read)) => {
            let cloud = py.detach(|| for_file(&path, read(&path, &curvkit::NoProgress)))?;
            let fields = PyDict::new(py);
            for field in cloud.fields() {
                fields.set_item(&field.name, PyArray1::from_slice(py, &field.values))?;
            }
            let normals = cloud.normals().map(|n| points_array(py, n)).transpose()?;
            let dimension = cloud.dimension();
            (
                "points",
                points_array(py, cloud.points())?,
                normals,
                fields,
                dimension,
            )
                .into_pyobject(py)
        }
        _ => Err(PyValueError::new_err(format!(
            "{}: {} holds no surface",
            path.display(),
            format.name
        ))),
    }
}

fn band_tuple<'py, const D: usize>(
    py: Python<'py>,
    active: Vec<([i64; D], f64)>,
    spacing: f64,
    origin: &[f64],
) -> PyResult<Bound<'py, PyTuple>> {
    let n = active.len();
    let indices: Vec<i64> = active.iter().flat_map(|(i, _)| *i).collect();
    let values: Vec<f64> = active.iter().map(|(_, v)| *v).collect();
    let indices = indices.into_pyarray(py).reshape([n, D])?;
    (
        "band",
        indices,
        values.into_pyarray(py),
        spacing,
        origin.to_vec(),
    )
        .into_pyobject(py)
}

pub fn axis_order(axes: &str) -> PyResult<AxisOrder> {
    match axes {
        "xyz" => Ok(AxisOrder::Xyz),
        "zyx" => Ok(AxisOrder::Zyx),
        other => Err(PyValueError::new_err(format!(
            "axes must be \"xyz\" (phi[i, j, k], axis 0 is x) or \"zyx\" (phi[k, j, i]), got {other:?}"
        ))),
    }
}

/// STL welding as `--weld-tolerance` takes it: a fraction of the bounding-box diagonal, 0 for
/// identical coordinates only.
fn weld(tolerance: f64) -> PyResult<WeldTolerance> {
    if !(tolerance.is_finite() && tolerance >= 0.0) {
        return Err(PyValueError::new_err(
            "weld_tolerance must be a finite fraction ≥ 0",
        ));
    }
    Ok(if tolerance == 0.0 {
        WeldTolerance::Exact
    } else {
        WeldTolerance::Relative(tolerance)
    })
}

/// `.vtp` storage as `--encoding`, `--no-compress` and `--float32` choose it.
fn vtk_options(encoding: &str, compress: bool, float32: bool) -> PyResult<VtkWriteOptions> {
    let encoding = match encoding {
        "appended" => Encoding::Appended,
        "base64" => Encoding::Base64,
        "ascii" => Encoding::Ascii,
        other => {
            return Err(PyValueError::new_err(format!(
                "encoding must be \"appended\", \"base64\" or \"ascii\", got {other:?}"
            )));
        }
    };
    Ok(VtkWriteOptions {
        encoding,
        compression: if compress {
            Compressor::Zlib
        } else {
            Compressor::None
        },
        float32,
        ..VtkWriteOptions::default()
    })
}

/// The error of an output extension that cannot take `what`, naming those that can.
fn cannot_write(path: &Path, what: &str, keep: impl Fn(&Format) -> bool) -> PyErr {
    PyValueError::new_err(format!(
        "{}: cannot write {what} as `.{}`; curvkit writes them as {}",
        path.display(),
        curvkit::io::extension(path),
        curvkit::io::formats::extension_list(&curvkit::io::formats::extensions(keep))
    ))
}

#[pyfunction]
#[pyo3(signature = (*, path, result, encoding, compress, float32))]
fn write_result(
    py: Python<'_>,
    path: PathBuf,
    result: &Bound<'_, PyAny>,
    encoding: &str,
    compress: bool,
    float32: bool,
) -> PyResult<()> {
    let options = vtk_options(encoding, compress, float32)?;
    let format = format(&path)?;
    if let Ok(field) = result.cast::<Field>() {
        let write = format.writers.field.ok_or_else(|| {
            cannot_write(&path, "curvature results", |f| f.writers.field.is_some())
        })?;
        let field = &field.get().field;
        return py.detach(|| for_file(&path, write(&path, field, &options)));
    }
    let normals = result.cast::<Normals>()?;
    let write = format
        .writers
        .points
        .ok_or_else(|| cannot_write(&path, "normals", |f| f.writers.points.is_some()))?;
    let n = normals.get();
    let variation = curvkit::ScalarField {
        name: "SurfaceVariation".into(),
        values: n.estimate.surface_variation.clone(),
    };
    let oriented = OrientedPoints {
        points: &n.points,
        normals: Some(&n.estimate.normals),
        quality: Some(&n.estimate.quality),
        fields: std::slice::from_ref(&variation),
        dimension: n.dimension,
    };
    py.detach(|| for_file(&path, write(&path, &oriented, &options)))
}

#[pyfunction]
#[pyo3(signature = (*, path, positions, normals, fields, encoding, compress, float32))]
#[allow(clippy::too_many_arguments)]
fn write_points(
    py: Python<'_>,
    path: PathBuf,
    positions: PyReadonlyArray2<'_, f64>,
    normals: Option<PyReadonlyArray2<'_, f64>>,
    fields: Vec<(String, PyReadonlyArray1<'_, f64>)>,
    encoding: &str,
    compress: bool,
    float32: bool,
) -> PyResult<()> {
    let options = vtk_options(encoding, compress, float32)?;
    let write = format(&path)?
        .writers
        .points
        .ok_or_else(|| cannot_write(&path, "point clouds", |f| f.writers.points.is_some()))?;
    let dimension = positions.shape()[1] as u8;
    let mut cloud = curvkit::surface::point_cloud::PointCloud::from_flat(
        dimension,
        contiguous(&positions)?.to_vec(),
    )
    .map_err(crate::errors::to_py)?;
    if let Some(n) = &normals {
        cloud = cloud
            .with_normals_flat(contiguous(n)?.to_vec())
            .map_err(crate::errors::to_py)?;
    }
    for (name, values) in &fields {
        cloud = cloud
            .with_field(name.clone(), contiguous(values)?.to_vec())
            .map_err(crate::errors::to_py)?;
    }
    let points = cloud.points();
    let normals = cloud.normals();
    let oriented = OrientedPoints {
        points: &points,
        normals: normals.as_deref(),
        quality: None,
        fields: cloud.fields(),
        dimension,
    };
    py.detach(|| for_file(&path, write(&path, &oriented, &options)))
}

#[pyfunction]
#[pyo3(signature = (*, path, vertices, faces))]
fn write_mesh(
    py: Python<'_>,
    path: PathBuf,
    vertices: PyReadonlyArray2<'_, f64>,
    faces: PyReadonlyArray2<'_, i64>,
) -> PyResult<()> {
    let write = format(&path)?
        .writers
        .mesh
        .ok_or_else(|| cannot_write(&path, "meshes", |f| f.writers.mesh.is_some()))?;
    let positions = vec3s(&vertices)?;
    let triangles = faces_u32(&faces, positions.len())?;
    py.detach(|| {
        let mesh = for_file(&path, TriMesh::new(positions, triangles))?;
        for_file(&path, write(&path, &mesh))
    })
}

#[pyfunction]
#[pyo3(signature = (*, path, phi, spacing, origin, axes, array, encoding, compress, float32))]
#[allow(clippy::too_many_arguments)]
fn write_grid(
    py: Python<'_>,
    path: PathBuf,
    phi: PyReadonlyArrayDyn<'_, f64>,
    spacing: f64,
    origin: PyReadonlyArray1<'_, f64>,
    axes: &str,
    array: String,
    encoding: &str,
    compress: bool,
    float32: bool,
) -> PyResult<()> {
    let vtk = vtk_options(encoding, compress, float32)?;
    let write = format(&path)?
        .writers
        .level_set
        .ok_or_else(|| cannot_write(&path, "level sets", |f| f.writers.level_set.is_some()))?;
    let grid = crate::grid(&phi, spacing, contiguous(&origin)?, axes)?;
    let options = LevelSetWriteOptions { array, vtk };
    py.detach(|| for_file(&path, write(&path, &grid, &options)))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(read, m)?)?;
    m.add_function(wrap_pyfunction!(write_result, m)?)?;
    m.add_function(wrap_pyfunction!(write_points, m)?)?;
    m.add_function(wrap_pyfunction!(write_mesh, m)?)?;
    m.add_function(wrap_pyfunction!(write_grid, m)?)?;
    Ok(())
}
