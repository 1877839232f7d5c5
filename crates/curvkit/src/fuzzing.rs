//! The bodies of the fuzz targets (`fuzz/fuzz_targets/`), here so that the replay test
//! (`tests/fuzz_corpus.rs`) runs every committed corpus file and crash reproducer through the
//! very same code under `cargo test`, and no body exists twice.
//!
//! Each body takes the fuzzer's bytes and panics exactly when the property every input must
//! keep is broken: an error is fine, a panic inside the library, a non-finite number in an
//! `Ok` result or (in the fuzzer) a hang or an allocation past the memory limit is a bug.
//! Reader bodies run the whole path a file of that format takes to the estimators; estimator
//! bodies decode a small surface and parameters from the bytes with [`arbitrary`] and run the
//! estimator and then detection on its field.
//!
//! Not part of the public API: its signatures change with the targets.

use arbitrary::{Result as Draw, Unstructured};

use crate::curvature::level_set::{self, LevelSetMethod, LevelSetParams, Sampling};
use crate::curvature::mesh::{self, FitNeighbourhood, MAX_FIT_RINGS, MeshMethod, MeshParams};
use crate::curvature::point_cloud::{self, NormalParams, Orientation, PointCloudCurvatureParams};
use crate::detect::{DetectParams, detect};
use crate::io::mesh_formats::{
    MeshData, parse_obj_mesh, parse_off_mesh, parse_ply_mesh, parse_stl_mesh,
};
use crate::io::point_formats::{TextFormat, parse_ply_points, parse_points_text};
use crate::io::stl::WeldTolerance;
use crate::io::{
    LevelSetGrid, LevelSetReadOptions, SparseLevelSet, level_set_formats, lvst, vdb, vtk, vtk_band,
    vtk_inputs,
};
use crate::spatial::Neighbourhood;
use crate::surface::level_set::{DenseGrid, IndexBox, SparseGrid};
use crate::surface::mesh::TriMesh;
use crate::surface::point_cloud::PointCloud;
use crate::{CurvatureField, NoProgress, Vec3};

/// A target's body: runs the code on the fuzzer's bytes, panicking where a property breaks.
pub type Body = fn(&[u8]);

/// Every fuzz target by name, as `fuzz/fuzz_targets/<name>.rs` calls it and as the corpus and
/// regression folders are named.
pub const TARGETS: &[(&str, Body)] = &[
    ("vti", vti),
    ("vtp", vtp),
    ("vtu", vtu),
    ("vtk_legacy", vtk_legacy),
    ("lvst", lvst),
    ("vdb", vdb),
    ("npy", npy),
    ("ply", ply),
    ("obj", obj),
    ("off", off),
    ("stl", stl),
    ("points_text", points_text),
    ("las", las),
    ("e57", e57),
    ("pcd", pcd),
    ("mesh_estimators", mesh_estimators),
    ("point_cloud_estimators", point_cloud_estimators),
    ("level_set_estimators", level_set_estimators),
];

/// Panics naming the first non-finite value of `values`.
fn assert_finite(what: &str, values: impl IntoIterator<Item = f64>) {
    if let Some((i, v)) = values.into_iter().enumerate().find(|(_, v)| !v.is_finite()) {
        panic!("{what}[{i}] is {v} in an Ok result");
    }
}

fn vector_components(vectors: &[Vec3]) -> impl Iterator<Item = f64> + '_ {
    vectors.iter().flat_map(|v| v.iter().copied())
}

/// Every numeric column of a field must be finite, whatever the quality flags say.
fn assert_finite_field(field: &CurvatureField) {
    assert_finite("positions", vector_components(&field.positions));
    if let Some(samples) = &field.sample_positions {
        assert_finite("sample_positions", vector_components(samples));
    }
    assert_finite("normals", vector_components(&field.normals));
    assert_finite("mean", field.mean.iter().copied());
    assert_finite("gaussian", field.gaussian.iter().copied());
    assert_finite("principal_first", field.principal_first.iter().copied());
    assert_finite("principal_second", field.principal_second.iter().copied());
    if let Some(d) = &field.directions {
        assert_finite("direction_1", vector_components(&d.first));
        assert_finite("direction_2", vector_components(&d.second));
    }
    for extra in &field.extra {
        assert_finite(&extra.name, extra.values.iter().copied());
    }
    if let Err(e) = field.validate() {
        panic!("an estimator returned an invalid field: {e}");
    }
}

fn assert_finite_cloud(cloud: &PointCloud) {
    assert_finite("cloud positions", cloud.positions_flat().iter().copied());
    if let Some(normals) = cloud.normals_flat() {
        assert_finite("cloud normals", normals.iter().copied());
    }
}

fn assert_finite_grid(grid: &LevelSetGrid) {
    match grid {
        LevelSetGrid::D2(g) => {
            assert_finite("grid values", g.values().iter().copied());
            assert_finite(
                "grid origin",
                g.origin().iter().copied().chain([g.spacing()]),
            );
        }
        LevelSetGrid::D3(g) => {
            assert_finite("grid values", g.values().iter().copied());
            assert_finite(
                "grid origin",
                g.origin().iter().copied().chain([g.spacing()]),
            );
        }
    }
}

/// A mesh file's data as the estimators get it: the [`TriMesh`] checks indices and coordinates.
fn check_mesh_data(data: crate::Result<MeshData>) {
    if let Ok(data) = data {
        if let Ok(mesh) = data.into_mesh() {
            assert_finite("mesh positions", vector_components(mesh.positions()));
        }
    }
}

/// `.vti` bytes to a grid, as `curvkit convert x.vti` reads them, and to the tiles near the
/// surface, as `curvkit curvature x.vti` reads them slab by slab: where the whole read gives a
/// volume, the slab read gives tiles holding exactly its values (as `f32`).
pub fn vti(data: &[u8]) {
    let whole = level_set_formats::parse_vti_grid(data, &LevelSetReadOptions::default());
    if let Ok(grid) = &whole {
        assert_finite_grid(grid);
    }
    let band = crate::io::vtk::parse_image_band(data, None);
    if let Ok(LevelSetGrid::D3(grid)) = &whole {
        let Ok(Some((band, dims))) = band else {
            panic!("the whole read gives a volume, the slab read {band:?}")
        };
        assert_eq!(dims, grid.dims(), "volume size");
        assert!(band.background().is_finite(), "background not finite");
        for (index, value) in band.active_points() {
            let at = index.map(|i| usize::try_from(i).unwrap_or(usize::MAX));
            let expected = grid.value(at).map(|v| f64::from(v as f32));
            assert_eq!(Some(value), expected, "value at {index:?}");
        }
    }
}

/// `.vtp` bytes (curvkit's own output, read back by tests and library users).
pub fn vtp(data: &[u8]) {
    if let Ok(poly) = vtk::parse_poly_data(data) {
        let n = poly.points.len();
        assert!(
            poly.triangles.iter().flatten().all(|&v| (v as usize) < n),
            "a triangle refers to a point the file does not have"
        );
    }
}

/// `.vtu` bytes read every way: as a mesh, as a point cloud and as a band of grid points, whose
/// listed points must all become active with one row of fields each.
pub fn vtu(data: &[u8]) {
    check_mesh_data(vtk_inputs::parse_vtu_mesh(data));
    if let Ok(cloud) = vtk_inputs::parse_vtu_points(data) {
        assert_finite_cloud(&cloud);
    }
    if let Ok(band) = vtk_band::parse_vtu_band(data) {
        let active = match &band.level_set {
            SparseLevelSet::D2(g) => g.active_count(),
            SparseLevelSet::D3(g) => g.active_count(),
        };
        assert_eq!(active, band.fields.indices.len(), "listed points lost");
        for column in &band.fields.columns {
            assert_eq!(column.values.len(), active, "a field lost its rows");
        }
    }
}

/// Legacy `.vtk` bytes read every way: as a grid, a mesh and a point cloud.
pub fn vtk_legacy(data: &[u8]) {
    if let Ok(grid) = vtk_inputs::parse_legacy_grid(data, &LevelSetReadOptions::default()) {
        assert_finite_grid(&grid);
    }
    check_mesh_data(vtk_inputs::parse_legacy_mesh(data));
    if let Ok(cloud) = vtk_inputs::parse_legacy_points(data) {
        assert_finite_cloud(&cloud);
    }
}

/// `.lvst` bytes to a sparse grid: every defined point active and finite.
pub fn lvst(data: &[u8]) {
    fn check<const D: usize>(ls: &lvst::LvstLevelSet<D>) {
        assert_eq!(
            ls.grid.active_count(),
            ls.defined_points + ls.ghost_points,
            "active points miscounted"
        );
        let in_domain = ls
            .grid
            .active_points()
            .filter(|(index, _)| ls.domain.contains(index))
            .count();
        assert_eq!(
            in_domain, ls.defined_points,
            "defined points lost, or ghosts in the domain"
        );
        assert!(ls.grid.background().is_finite(), "background not finite");
    }
    match lvst::parse_lvst(data) {
        Ok(lvst::Lvst::D2(ls)) => check(&ls),
        Ok(lvst::Lvst::D3(ls)) => check(&ls),
        Err(_) => {}
    }
}

/// `.vdb` bytes to a sparse grid: every active voxel (and expanded tile voxel) active, their
/// values and the background finite.
pub fn vdb(data: &[u8]) {
    if let Ok(level_set) = vdb::parse_vdb(data, None) {
        assert_eq!(
            level_set.grid.active_count(),
            level_set.active_voxels,
            "active voxels lost"
        );
        assert!(
            level_set.grid.background().is_finite(),
            "background not finite"
        );
        assert_finite("vdb values", level_set.grid.active_points().map(|(_, v)| v));
    }
}

/// `.npy` bytes to a grid with unit spacing, as `curvkit curvature x.npy --npy-spacing 1`.
pub fn npy(data: &[u8]) {
    let options = LevelSetReadOptions {
        npy_spacing: Some(1.0),
        ..Default::default()
    };
    if let Ok(grid) = level_set_formats::parse_npy_grid(data, &options) {
        assert_finite_grid(&grid);
    }
}

/// `.ply` bytes read both ways: as a mesh and as a point cloud.
pub fn ply(data: &[u8]) {
    check_mesh_data(parse_ply_mesh(data));
    if let Ok(cloud) = parse_ply_points(data) {
        assert_finite_cloud(&cloud);
    }
}

/// `.obj` bytes to a mesh.
pub fn obj(data: &[u8]) {
    check_mesh_data(parse_obj_mesh(data));
}

/// `.off` bytes to a mesh.
pub fn off(data: &[u8]) {
    check_mesh_data(parse_off_mesh(data));
}

/// `.stl` bytes to a welded mesh; the first byte picks the weld tolerance (the default, none,
/// or a relative or absolute one), the rest is the file.
pub fn stl(data: &[u8]) {
    let Some((&pick, file)) = data.split_first() else {
        return;
    };
    let weld = match pick % 4 {
        0 => WeldTolerance::default(),
        1 => WeldTolerance::Relative(0.0),
        2 => WeldTolerance::Relative(1e-3),
        _ => WeldTolerance::Absolute(1e-6),
    };
    check_mesh_data(parse_stl_mesh(file, weld));
}

/// Point text: the first byte picks the dialect (xyz, csv, pts), the rest is the file.
pub fn points_text(data: &[u8]) {
    let Some((&pick, file)) = data.split_first() else {
        return;
    };
    let format = [TextFormat::Xyz, TextFormat::Csv, TextFormat::Pts][usize::from(pick % 3)];
    if let Ok(cloud) = parse_points_text(file, format) {
        assert_finite_cloud(&cloud);
    }
}

/// `.las` / `.laz` bytes to a point cloud.
pub fn las(data: &[u8]) {
    if let Ok(cloud) = crate::io::las::parse_las_points(data, &NoProgress) {
        assert_finite_cloud(&cloud);
    }
}

/// `.e57` bytes to the merged cloud of their scans.
pub fn e57(data: &[u8]) {
    if let Ok(cloud) = crate::io::e57::parse_e57_points(data, &NoProgress) {
        assert_finite_cloud(&cloud);
    }
}

/// `.pcd` bytes to a point cloud.
pub fn pcd(data: &[u8]) {
    if let Ok(pcd) = crate::io::pcd::parse_pcd(data, &NoProgress) {
        assert_finite_cloud(&pcd.cloud);
    }
}

/// A coordinate: mostly a multiple of 1/4 in [-4, 4] (so that points coincide, lie on lines and
/// planes, and faces degenerate), sometimes any multiple of 2⁻¹⁶ in ±32768.
fn coordinate(u: &mut Unstructured<'_>) -> Draw<f64> {
    Ok(if u.ratio(7, 8)? {
        f64::from(u.int_in_range(-16i8..=16)?) / 4.0
    } else {
        f64::from(u.arbitrary::<i32>()?) / 65536.0
    })
}

/// A scale for a whole shape, 2^e with e in [-127, 127]: far beyond f32's range and deep into
/// subnormal products, short of the extremes where squares overflow f64 (1e155 and beyond,
/// issue 16's own hostile inputs, regenerated by their own tests).
fn scale(u: &mut Unstructured<'_>) -> Draw<f64> {
    Ok(if u.ratio(1, 2)? {
        1.0
    } else {
        2f64.powi(i32::from(u.arbitrary::<i8>()?))
    })
}

fn point(u: &mut Unstructured<'_>, scale: f64, dimension: u8) -> Draw<Vec3> {
    let x = coordinate(u)? * scale;
    let y = coordinate(u)? * scale;
    let z = if dimension == 3 {
        coordinate(u)? * scale
    } else {
        0.0
    };
    Ok(Vec3::new(x, y, z))
}

/// Up to 24 vertices and 48 triangles over them, any index pattern (repeated corners,
/// non-manifold edges, isolated vertices).
fn small_mesh(u: &mut Unstructured<'_>) -> Draw<Option<TriMesh>> {
    let s = scale(u)?;
    let n = u.int_in_range(3usize..=24)?;
    let positions = (0..n).map(|_| point(u, s, 3)).collect::<Draw<Vec<_>>>()?;
    let faces = u.int_in_range(1usize..=48)?;
    let mut triangles = Vec::with_capacity(faces);
    for _ in 0..faces {
        let corner = |u: &mut Unstructured<'_>| u.choose_index(n).map(|i| i as u32);
        triangles.push([corner(u)?, corner(u)?, corner(u)?]);
    }
    Ok(TriMesh::new(positions, triangles).ok())
}

fn mesh_params(u: &mut Unstructured<'_>) -> Draw<MeshParams> {
    let method = *u.choose(&[
        MeshMethod::Auto,
        MeshMethod::Operators,
        MeshMethod::Fit,
        MeshMethod::Tensor,
    ])?;
    let fit_neighbourhood = match u.int_in_range(0u8..=2)? {
        0 => FitNeighbourhood::Default,
        1 => FitNeighbourhood::Rings(u.int_in_range(1..=MAX_FIT_RINGS)?),
        _ => FitNeighbourhood::Radius(f64::from(u.int_in_range(1u8..=16)?) / 4.0),
    };
    Ok(MeshParams {
        method,
        min_angle_degrees: if u.arbitrary()? {
            Some(f64::from(u.int_in_range(1u8..=45)?))
        } else {
            None
        },
        rings: u.int_in_range(1..=4)?,
        fit_neighbourhood,
        degree: if u.arbitrary()? {
            Some(u.int_in_range(2..=4)?)
        } else {
            None
        },
        integrated_measures: u.arbitrary()?,
    })
}

/// The estimator's field, then detection with its default rule on that field, labelled as the
/// writers get it.
fn check_estimate_and_detection(field: crate::Result<CurvatureField>) {
    let Ok(mut field) = field else {
        return;
    };
    assert_finite_field(&field);
    if let Ok(detection) = detect(&field, &DetectParams::default()) {
        detection.label(&mut field);
        assert_finite_field(&field);
        for region in &detection.regions.regions {
            let numbers = [
                region.max_abs_mean,
                region.max_abs_gaussian,
                region.max_abs_curvature,
            ];
            let corners = region.lower.iter().chain(&region.upper).copied();
            let spacing = region.suggested_spacing.into_iter();
            assert_finite("region", numbers.into_iter().chain(corners).chain(spacing));
        }
    }
}

/// A small arbitrary mesh through one mesh method with arbitrary parameters, then detection.
pub fn mesh_estimators(data: &[u8]) {
    let mut u = Unstructured::new(data);
    let (Ok(Some(mesh)), Ok(params)) = (small_mesh(&mut u), mesh_params(&mut u)) else {
        return;
    };
    check_estimate_and_detection(mesh::estimate(&mesh, &params, &NoProgress));
}

fn neighbourhood(u: &mut Unstructured<'_>, points: usize, scale: f64) -> Draw<Neighbourhood> {
    let k = u.int_in_range(1..=points + 2)?;
    let radius = f64::from(u.int_in_range(1u8..=32)?) / 4.0 * scale;
    Ok(match u.int_in_range(0u8..=2)? {
        0 => Neighbourhood::Nearest { k },
        1 => Neighbourhood::Radius { radius },
        _ => Neighbourhood::NearestWithin { k, radius },
    })
}

fn orientation(u: &mut Unstructured<'_>, scale: f64) -> Draw<Orientation> {
    Ok(match u.int_in_range(0u8..=3)? {
        0 => Orientation::Unoriented,
        1 => Orientation::AlignWithInput,
        2 => Orientation::TowardViewpoint(point(u, scale, 3)?),
        _ => Orientation::MinimumSpanningTree {
            graph_k: u.int_in_range(2..=8)?,
        },
    })
}

/// Up to 40 points in 2D or 3D, with or without (possibly zero) input normals.
fn small_cloud(u: &mut Unstructured<'_>, scale: f64) -> Draw<Option<PointCloud>> {
    let dimension = if u.arbitrary()? { 3 } else { 2 };
    let n = u.int_in_range(1usize..=40)?;
    let points = (0..n)
        .map(|_| point(u, scale, dimension))
        .collect::<Draw<Vec<_>>>()?;
    let cloud = if dimension == 3 {
        PointCloud::from_points(&points)
    } else {
        let flat: Vec<_> = points.iter().map(|p| p.xy()).collect();
        PointCloud::from_points_2d(&flat)
    };
    let Ok(cloud) = cloud else {
        return Ok(None);
    };
    if !u.arbitrary::<bool>()? {
        return Ok(Some(cloud));
    }
    let normals = (0..n)
        .map(|_| point(u, 1.0, dimension))
        .collect::<Draw<Vec<_>>>()?;
    Ok(cloud.with_normals(&normals).ok())
}

/// A small arbitrary cloud through the normal estimate and the jet fit, then detection.
pub fn point_cloud_estimators(data: &[u8]) {
    let mut u = Unstructured::new(data);
    let Ok(s) = scale(&mut u) else {
        return;
    };
    let Ok(Some(cloud)) = small_cloud(&mut u, s) else {
        return;
    };
    let Ok(hood) = neighbourhood(&mut u, cloud.len(), s) else {
        return;
    };
    let Ok(orientation) = orientation(&mut u, s) else {
        return;
    };
    let jet_degree = u.int_in_range(0..=4).ok().filter(|&d| d > 0);
    let normal_params = NormalParams {
        neighbourhood: hood,
        orientation,
        jet_degree,
        ..Default::default()
    };
    if let Ok(estimate) = point_cloud::estimate_normals(&cloud, &normal_params, &NoProgress) {
        assert_finite("normals", vector_components(&estimate.normals));
        assert_finite("surface_variation", estimate.surface_variation);
    }
    let params = PointCloudCurvatureParams {
        neighbourhood: hood,
        degree: u.int_in_range(2..=4).unwrap_or(2),
        orientation,
        ..Default::default()
    };
    check_estimate_and_detection(point_cloud::estimate(&cloud, &params, &NoProgress));
}

fn level_set_params(u: &mut Unstructured<'_>) -> Draw<LevelSetParams> {
    Ok(LevelSetParams {
        method: *u.choose(&[
            LevelSetMethod::General,
            LevelSetMethod::ShapeOperator,
            LevelSetMethod::VariationOfNormal,
        ])?,
        min_gradient: *u.choose(&[0.0, 1e-6, 0.5])?,
        clamp_to_resolution: u.arbitrary()?,
        correct_offset: u.arbitrary()?,
        distance_tolerance: *u.choose(&[0.0, 0.05, 0.5])?,
        level_set_value: u.arbitrary()?,
        sampling: *u.choose(&[Sampling::Crossing, Sampling::Band])?,
        sample_box: if u.arbitrary()? {
            let mut corner = || u.int_in_range(-2i64..=14);
            IndexBox {
                lower: [corner()?, corner()?, corner()?],
                upper: [corner()?, corner()?, corner()?],
            }
        } else {
            IndexBox::ALL
        },
    })
}

/// A grid value: a multiple of 1/4 in [-4, 4] times the spacing, so that the zero set runs
/// through grid points, between them, or (all one sign) nowhere.
fn grid_values(u: &mut Unstructured<'_>, len: usize, spacing: f64) -> Draw<Vec<f64>> {
    (0..len).map(|_| Ok(coordinate(u)? * spacing)).collect()
}

/// The estimate of a dense grid and of its sparse band version, each then through detection.
fn estimate_dense_and_sparse<const D: usize>(
    u: &mut Unstructured<'_>,
    dims: [usize; D],
    origin: nalgebra::SVector<f64, D>,
    spacing: f64,
) {
    let len = dims.iter().product();
    let (Ok(values), Ok(params)) = (grid_values(u, len, spacing), level_set_params(u)) else {
        return;
    };
    let Ok(dense) = DenseGrid::new(dims, origin, spacing, values) else {
        return;
    };
    check_estimate_and_detection(level_set::estimate(&dense, &params, &NoProgress));
    let band = f64::from(u.int_in_range(1u8..=8).unwrap_or(2)) * spacing;
    if let Ok(sparse) = SparseGrid::from_dense(&dense, band) {
        check_estimate_and_detection(level_set::estimate(&sparse, &params, &NoProgress));
    }
}

/// A small arbitrary grid, 2D (up to 12 × 12) or 3D (up to 6 × 6 × 6), through one level-set
/// method with arbitrary parameters, dense and sparse, then detection.
pub fn level_set_estimators(data: &[u8]) {
    let mut u = Unstructured::new(data);
    let draw = |u: &mut Unstructured<'_>| -> Draw<(bool, f64, Vec3)> {
        let three_d = u.arbitrary()?;
        let spacing = scale(u)? / 4.0;
        Ok((three_d, spacing, point(u, spacing, 3)?))
    };
    let Ok((three_d, spacing, origin)) = draw(&mut u) else {
        return;
    };
    let mut axis = |max| u.int_in_range(3..=max).unwrap_or(3);
    if three_d {
        let dims = [axis(6), axis(6), axis(6)];
        estimate_dense_and_sparse::<3>(&mut u, dims, origin, spacing);
    } else {
        let dims = [axis(12), axis(12)];
        estimate_dense_and_sparse::<2>(&mut u, dims, origin.xy(), spacing);
    }
}
