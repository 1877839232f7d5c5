//! The compiled half of the `curvkit` Python package (`curvkit._curvkit`): a thin face over the
//! library, as the command line is one. Every function here takes arrays the package's Python
//! half has already made C-contiguous with the right dtype, builds the library's input, runs the
//! library with the GIL released, and hands the result back without copying it.
//!
//! The Python half (`python/curvkit/__init__.py`) holds the signatures users see, the docstrings
//! and the dtype and shape conversions; it calls the functions below with keyword arguments only.

mod arrays;
mod errors;
mod field;
mod files;
mod run;

use curvkit::Vec3;
use curvkit::classify::Threshold;
use curvkit::curvature::level_set::{self, LevelSetMethod, LevelSetParams, Sampling};
use curvkit::curvature::mesh::{self, FitNeighbourhood, MeshMethod, MeshParams};
use curvkit::curvature::point_cloud::{self, NormalParams, Orientation, PointCloudCurvatureParams};
use curvkit::detect::DetectOptions;
use curvkit::io::LevelSetGrid;
use curvkit::io::npy::NpyArray;
use curvkit::io::regions::regions_json;
use curvkit::spatial::Neighbourhood;
use curvkit::surface::level_set::SparseGrid3;
use curvkit::surface::mesh::TriMesh;
use curvkit::surface::point_cloud::PointCloud;
use numpy::{PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::arrays::{contiguous, faces_u32, vec3s};
use crate::errors::to_py;
use crate::field::{Field, Normals};
use crate::run::run;

/// A neighbourhood as `curvkit curvature` builds it from `-k` and `--radius`: `k` bounds a
/// radius neighbourhood too, so a radius spanning the cloud cannot ask for every pair.
fn neighbourhood(k: usize, radius: Option<f64>) -> Neighbourhood {
    match radius {
        None => Neighbourhood::Nearest { k },
        Some(radius) => Neighbourhood::NearestWithin { k, radius },
    }
}

/// The orientation `orient` names, as `--orient` does.
fn orientation(
    orient: &str,
    viewpoint: Option<[f64; 3]>,
    has_normals: bool,
) -> PyResult<Orientation> {
    let viewpoint = viewpoint.map(Vec3::from);
    Ok(match (orient, viewpoint) {
        ("auto" | "viewpoint", Some(v)) => Orientation::TowardViewpoint(v),
        ("viewpoint", None) => {
            return Err(PyValueError::new_err(
                "orient=\"viewpoint\" needs viewpoint=(x, y, z)",
            ));
        }
        (_, Some(_)) => {
            return Err(PyValueError::new_err(
                "viewpoint only goes with orient=\"viewpoint\" (or \"auto\")",
            ));
        }
        ("auto", None) => Orientation::automatic(has_normals, false),
        ("mst", None) => Orientation::default(),
        ("input", None) => Orientation::AlignWithInput,
        ("none", None) => Orientation::Unoriented,
        (other, None) => {
            return Err(PyValueError::new_err(format!(
                "orient must be \"auto\", \"mst\", \"viewpoint\", \"input\" or \"none\", got {other:?}"
            )));
        }
    })
}

/// The cloud of an `(n, 3)` or `(n, 2)` array, with normals when given.
fn cloud(
    positions: &PyReadonlyArray2<'_, f64>,
    normals: Option<&PyReadonlyArray2<'_, f64>>,
) -> PyResult<PointCloud> {
    let dimension = positions.shape()[1] as u8;
    let cloud = PointCloud::from_flat(dimension, contiguous(positions)?.to_vec()).map_err(to_py)?;
    match normals {
        None => Ok(cloud),
        Some(n) => cloud
            .with_normals_flat(contiguous(n)?.to_vec())
            .map_err(to_py),
    }
}

#[pyfunction]
#[pyo3(signature = (*, positions, normals, k, radius, degree, orient, viewpoint, progress))]
#[allow(clippy::too_many_arguments)]
fn curvature_points(
    py: Python<'_>,
    positions: PyReadonlyArray2<'_, f64>,
    normals: Option<PyReadonlyArray2<'_, f64>>,
    k: usize,
    radius: Option<f64>,
    degree: usize,
    orient: &str,
    viewpoint: Option<[f64; 3]>,
    progress: Option<Bound<'_, PyAny>>,
) -> PyResult<Field> {
    let cloud = cloud(&positions, normals.as_ref())?;
    let params = PointCloudCurvatureParams {
        neighbourhood: neighbourhood(k, radius),
        degree,
        orientation: orientation(orient, viewpoint, normals.is_some())?,
        ..PointCloudCurvatureParams::default()
    };
    run(py, progress, |p| point_cloud::estimate(&cloud, &params, p)).map(Field::new)
}

#[pyfunction]
#[pyo3(signature = (*, positions, normals, k, radius, orient, viewpoint, jet_degree, progress))]
#[allow(clippy::too_many_arguments)]
fn normals(
    py: Python<'_>,
    positions: PyReadonlyArray2<'_, f64>,
    normals: Option<PyReadonlyArray2<'_, f64>>,
    k: usize,
    radius: Option<f64>,
    orient: &str,
    viewpoint: Option<[f64; 3]>,
    jet_degree: Option<usize>,
    progress: Option<Bound<'_, PyAny>>,
) -> PyResult<Normals> {
    let cloud = cloud(&positions, normals.as_ref())?;
    let params = NormalParams {
        neighbourhood: neighbourhood(k, radius),
        orientation: orientation(orient, viewpoint, normals.is_some())?,
        jet_degree,
        ..NormalParams::default()
    };
    let estimate = run(py, progress, |p| {
        point_cloud::estimate_normals(&cloud, &params, p)
    })?;
    Ok(Normals::new(cloud.points(), cloud.dimension(), estimate))
}

#[pyfunction]
#[pyo3(signature = (*, vertices, faces, method, rings, radius, degree, min_angle, integrated,
                    keep_orientation, progress))]
#[allow(clippy::too_many_arguments)]
fn curvature_mesh(
    py: Python<'_>,
    vertices: PyReadonlyArray2<'_, f64>,
    faces: PyReadonlyArray2<'_, i64>,
    method: &str,
    rings: Option<usize>,
    radius: Option<f64>,
    degree: Option<usize>,
    min_angle: Option<f64>,
    integrated: bool,
    keep_orientation: bool,
    progress: Option<Bound<'_, PyAny>>,
) -> PyResult<Field> {
    let method = match method {
        "auto" => MeshMethod::Auto,
        "operators" => MeshMethod::Operators,
        "fit" => MeshMethod::Fit,
        "tensor" => MeshMethod::Tensor,
        other => {
            return Err(PyValueError::new_err(format!(
                "method must be \"auto\", \"operators\", \"fit\" or \"tensor\" for meshes, got \
                 {other:?}"
            )));
        }
    };
    if radius.is_some() && rings.is_some() {
        return Err(PyValueError::new_err(
            "give the fit's neighbourhood as rings or radius, not both",
        ));
    }
    let positions = vec3s(&vertices)?;
    let triangles = faces_u32(&faces, positions.len())?;
    let fit_neighbourhood = match (rings, radius) {
        (_, Some(r)) => FitNeighbourhood::Radius(r),
        (Some(r), None) if method != MeshMethod::Tensor => FitNeighbourhood::Rings(r),
        _ => FitNeighbourhood::Default,
    };
    let params = MeshParams {
        method,
        min_angle_degrees: min_angle,
        rings: match (method, rings) {
            (MeshMethod::Tensor, Some(r)) => r,
            _ => 1,
        },
        fit_neighbourhood,
        degree,
        integrated_measures: integrated,
    };
    run(py, progress, move |p| {
        let mesh = TriMesh::new(positions, triangles)?;
        let mesh = if keep_orientation {
            mesh
        } else {
            mesh.orient_consistently()?.0
        };
        mesh::estimate(&mesh, &params, p)
    })
    .map(Field::new)
}

/// The grid of a 2D or 3D array whose axes are `axes`, through the library's `.npy` reader, so
/// that an array in memory and the same array in a file give the same grid.
fn grid(
    phi: &PyReadonlyArrayDyn<'_, f64>,
    spacing: f64,
    origin: &[f64],
    axes: &str,
) -> PyResult<LevelSetGrid> {
    let axes = files::axis_order(axes)?;
    let d = phi.ndim();
    if origin.len() != d {
        return Err(PyValueError::new_err(format!(
            "origin must have {d} coordinates for a {d}D array, got {}",
            origin.len()
        )));
    }
    let array = NpyArray {
        shape: phi.shape().to_vec(),
        fortran_order: false,
        values: phi
            .as_slice()
            .map_err(|e| PyValueError::new_err(e.to_string()))?
            .to_vec(),
    };
    let result = if d == 2 {
        array
            .to_dense_grid2(curvkit::Vec2::new(origin[0], origin[1]), spacing, axes)
            .map(LevelSetGrid::D2)
    } else {
        array
            .to_dense_grid3(Vec3::new(origin[0], origin[1], origin[2]), spacing, axes)
            .map(LevelSetGrid::D3)
    };
    result.map_err(to_py)
}

/// The level-set estimator's parameters from the names `curvkit curvature` gives them.
pub(crate) fn level_set_params(
    method: &str,
    clamp_to_resolution: bool,
    offset_correction: bool,
    sampling: &str,
) -> PyResult<LevelSetParams> {
    let method = match method {
        "general" => LevelSetMethod::General,
        "shape-operator" => LevelSetMethod::ShapeOperator,
        "variation-of-normal" => LevelSetMethod::VariationOfNormal,
        other => {
            return Err(PyValueError::new_err(format!(
                "method must be \"general\", \"shape-operator\" or \"variation-of-normal\" for \
                 level sets, got {other:?}"
            )));
        }
    };
    let sampling = match sampling {
        "crossing" => Sampling::Crossing,
        "viennals" => Sampling::Band,
        other => {
            return Err(PyValueError::new_err(format!(
                "sampling must be \"crossing\" or \"viennals\", got {other:?}"
            )));
        }
    };
    Ok(LevelSetParams {
        method,
        clamp_to_resolution,
        correct_offset: offset_correction,
        sampling,
        ..LevelSetParams::default()
    })
}

#[pyfunction]
#[pyo3(signature = (*, phi, spacing, origin, axes, method, clamp_to_resolution,
                    offset_correction, sampling, progress, empty_ok = false))]
#[allow(clippy::too_many_arguments)]
fn curvature_grid(
    py: Python<'_>,
    phi: PyReadonlyArrayDyn<'_, f64>,
    spacing: f64,
    origin: PyReadonlyArray1<'_, f64>,
    axes: &str,
    method: &str,
    clamp_to_resolution: bool,
    offset_correction: bool,
    sampling: &str,
    progress: Option<Bound<'_, PyAny>>,
    empty_ok: bool,
) -> PyResult<Option<Field>> {
    let params = level_set_params(method, clamp_to_resolution, offset_correction, sampling)?;
    let grid = grid(&phi, spacing, contiguous(&origin)?, axes)?;
    let field = run(py, progress, move |p| {
        // a volume is estimated on its tiles near the surface, as `curvkit curvature` estimates
        // a volume file (docs/formats.md), so that both give the same numbers bit for bit
        let field = match grid {
            LevelSetGrid::D2(g) => level_set::estimate(&g, &params, p),
            LevelSetGrid::D3(mut g) => {
                let (origin, spacing) = (g.origin(), g.spacing());
                SparseGrid3::from_slabs(&mut g, origin, spacing)
                    .and_then(|band| level_set::estimate(&band, &params, p))
            }
        };
        match field {
            // A piece of a grid split for Dask may hold no surface; the whole grid decides.
            Err(curvkit::Error::Empty(_)) if empty_ok => Ok(None),
            other => other.map(Some),
        }
    })?;
    Ok(field.map(Field::new))
}

/// `curvkit detect` on a curvature result: the feature flags, surface types and refinement
/// regions, returned as a copy of the result with the detection's columns added and the regions
/// as the JSON the command writes with `--regions`.
#[pyfunction]
#[pyo3(signature = (*, field, normal_angle, threshold, auto_threshold, cells, gaussian_test,
                    angle, box_size, flat_tolerance, flat_cells, min_region, margin,
                    box_efficiency, max_box_size, blocking_factor, ratio, base_spacing, progress))]
#[allow(clippy::too_many_arguments)]
fn detect(
    py: Python<'_>,
    field: &Bound<'_, Field>,
    normal_angle: bool,
    threshold: Option<f64>,
    auto_threshold: bool,
    cells: Option<f64>,
    gaussian_test: bool,
    angle: Option<f64>,
    box_size: Option<usize>,
    flat_tolerance: Option<f64>,
    flat_cells: Option<f64>,
    min_region: usize,
    margin: f64,
    box_efficiency: f64,
    max_box_size: u32,
    blocking_factor: u32,
    ratio: u32,
    base_spacing: Option<f64>,
    progress: Option<Bound<'_, PyAny>>,
) -> PyResult<(Field, String)> {
    let threshold = match (threshold, auto_threshold) {
        (Some(t), false) => Some(Threshold::Absolute(t)),
        (None, true) => Some(Threshold::Auto),
        (None, false) => None,
        (Some(_), true) => {
            return Err(PyValueError::new_err(
                "threshold is a number or \"auto\", not both",
            ));
        }
    };
    let options = DetectOptions {
        normal_angle,
        threshold,
        cells,
        gaussian_test,
        angle,
        box_size,
        flat_tolerance,
        flat_cells,
        min_region,
        margin,
        box_efficiency,
        max_box_size,
        blocking_factor,
        ratio,
        base_spacing,
    };
    let params = options.params().map_err(to_py)?;
    let source = &field.get().field;
    let (labelled, regions) = run(py, progress, |_| {
        let detection = curvkit::detect::detect(source, &params)?;
        let mut labelled = source.clone();
        detection.label(&mut labelled);
        Ok((labelled, regions_json(&detection.regions)?))
    })?;
    Ok((Field::new(labelled), regions))
}

/// A level-set curvature result rebuilt from the columns of its samples and the grid's frame,
/// for `curvkit.dask.detect`: the merged chunks' samples are those of the whole grid, and their
/// grid indices with the frame give the adjacency that detection's flags, components and boxes
/// need. The field is checked as the library checks its own.
#[pyfunction]
#[pyo3(signature = (*, method, dimension, origin, spacing, positions, normals, mean, gaussian,
                    first, second, quality, grid_index, directions, sample_positions))]
#[allow(clippy::too_many_arguments)]
fn grid_field(
    method: String,
    dimension: u8,
    origin: [f64; 3],
    spacing: f64,
    positions: PyReadonlyArray2<'_, f64>,
    normals: PyReadonlyArray2<'_, f64>,
    mean: PyReadonlyArray1<'_, f64>,
    gaussian: PyReadonlyArray1<'_, f64>,
    first: PyReadonlyArray1<'_, f64>,
    second: PyReadonlyArray1<'_, f64>,
    quality: PyReadonlyArray1<'_, u32>,
    grid_index: PyReadonlyArray2<'_, i64>,
    directions: Option<(PyReadonlyArray2<'_, f64>, PyReadonlyArray2<'_, f64>)>,
    sample_positions: Option<PyReadonlyArray2<'_, f64>>,
) -> PyResult<Field> {
    if !(dimension == 2 || dimension == 3) {
        return Err(PyValueError::new_err(format!(
            "dimension must be 2 or 3, got {dimension}"
        )));
    }
    if grid_index.shape()[1] != 3 {
        return Err(PyValueError::new_err(format!(
            "grid_index must have shape (n, 3), got {:?}",
            grid_index.shape()
        )));
    }
    let directions = match directions {
        Some((d1, d2)) => Some(curvkit::field::PrincipalDirections {
            first: vec3s(&d1)?,
            second: vec3s(&d2)?,
        }),
        None => None,
    };
    let field = curvkit::CurvatureField {
        dimension,
        positions: vec3s(&positions)?,
        sample_positions: sample_positions.as_ref().map(vec3s).transpose()?,
        normals: vec3s(&normals)?,
        mean: contiguous(&mean)?.to_vec(),
        gaussian: contiguous(&gaussian)?.to_vec(),
        principal_first: contiguous(&first)?.to_vec(),
        principal_second: contiguous(&second)?.to_vec(),
        directions,
        quality: contiguous(&quality)?
            .iter()
            .map(|&q| curvkit::Quality::from_bits_retain(q))
            .collect(),
        extra: Vec::new(),
        labels: Vec::new(),
        method,
        adjacency: curvkit::SampleAdjacency::Grid(curvkit::adjacency::GridSamples {
            frame: curvkit::adjacency::GridFrame {
                origin: Vec3::from(origin),
                spacing,
            },
            indices: contiguous(&grid_index)?
                .chunks_exact(3)
                .map(|i| [i[0], i[1], i[2]])
                .collect(),
        }),
    };
    field.validate().map_err(to_py)?;
    Ok(Field::new(field))
}

/// The compiled module; `curvkit/__init__.py` re-exports it with signatures and docstrings.
#[pymodule]
fn _curvkit(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Field>()?;
    m.add_class::<Normals>()?;
    m.add_function(wrap_pyfunction!(curvature_points, m)?)?;
    m.add_function(wrap_pyfunction!(curvature_mesh, m)?)?;
    m.add_function(wrap_pyfunction!(curvature_grid, m)?)?;
    m.add_function(wrap_pyfunction!(normals, m)?)?;
    m.add_function(wrap_pyfunction!(detect, m)?)?;
    m.add_function(wrap_pyfunction!(grid_field, m)?)?;
    files::register(m)?;
    m.add("QUALITY_INVALID", curvkit::Quality::INVALID.bits())?;
    m.add("STENCIL_HALO", level_set::STENCIL_HALO)?;
    m.add("TILE", curvkit::surface::level_set::TILE)?;
    Ok(())
}
