//! A dense volume read slab by slab into the tiles near its surface
//! (`SparseGrid3::from_slabs`): the estimators give its samples what they give the dense grid,
//! whatever the storage order, the size (not a multiple of the tile) or the function (distance
//! or not, sharp edges, points exactly on the surface); only slabs of at most one layer are
//! asked for, in order; tiles far from the surface are never kept; bad values are errors.

use curvkit::curvature::level_set::{LevelSetMethod, LevelSetParams, Sampling, estimate};
use curvkit::io::npy::AxisOrder;
use curvkit::io::vtk::{Compressor, Encoding, VtkWriteOptions};
use curvkit::io::{
    LevelSetGrid, LevelSetReadOptions, LevelSetWriteOptions, SurfaceGrid, read_level_set,
    read_level_set_surface, write_level_set,
};
use curvkit::surface::level_set::{DenseGrid3, DenseSlabs, SparseGrid3, TILE};
use curvkit::{CurvatureField, Error, NoProgress, Quality, Vec3};

/// A dense grid served slab by slab in the storage order `axes` (grid axes of the slowest,
/// middle and fastest storage axis), recording what was asked for.
struct Slabs<'a> {
    grid: &'a DenseGrid3,
    axes: [usize; 3],
    asked: Vec<(usize, usize)>,
}

impl<'a> Slabs<'a> {
    fn new(grid: &'a DenseGrid3, axes: [usize; 3]) -> Self {
        Slabs {
            grid,
            axes,
            asked: Vec::new(),
        }
    }
}

impl DenseSlabs for Slabs<'_> {
    fn dims(&self) -> [usize; 3] {
        self.grid.dims()
    }

    fn storage_axes(&self) -> [usize; 3] {
        self.axes
    }

    fn read_slices(&mut self, first: usize, out: &mut [f64]) -> curvkit::Result<()> {
        let [_, nm, nf] = self.axes.map(|g| self.grid.dims()[g]);
        let n = out.len() / (nm * nf);
        assert_eq!(n * nm * nf, out.len(), "a slab is whole slices");
        self.asked.push((first, n));
        for s in 0..n {
            for m in 0..nm {
                for f in 0..nf {
                    let mut index = [0; 3];
                    index[self.axes[0]] = first + s;
                    index[self.axes[1]] = m;
                    index[self.axes[2]] = f;
                    out[(s * nm + m) * nf + f] = self.grid.value(index).unwrap();
                }
            }
        }
        Ok(())
    }
}

const Z_SLOWEST: [usize; 3] = [2, 1, 0];
const X_SLOWEST: [usize; 3] = [0, 1, 2];

fn grid(dims: [usize; 3], h: f64, f: impl Fn(Vec3) -> f64 + Sync) -> DenseGrid3 {
    DenseGrid3::from_fn(dims, Vec3::new(-1.3, -0.9, -1.1), h, f).unwrap()
}

fn sphere_sdf(p: Vec3) -> f64 {
    (p - Vec3::new(0.02, -0.01, 0.03)).norm() - 0.71
}

/// Samples sorted by their grid points, so two fields can be compared point by point.
fn by_position(field: &CurvatureField) -> Vec<usize> {
    let at = field.sample_positions.as_ref().unwrap();
    let mut order: Vec<usize> = (0..field.len()).collect();
    order.sort_by(|&a, &b| {
        let (p, q) = (at[a], at[b]);
        [p.z, p.y, p.x].partial_cmp(&[q.z, q.y, q.x]).unwrap()
    });
    order
}

/// The streamed grid's estimate equals the dense grid's: the same samples with the same flags,
/// and values within the rounding of `f32` storage (relative 6·10⁻⁸ of φ ≈ Δx, divided by Δx
/// once for H and twice for K in the stencils).
fn assert_same_estimate(dense: &DenseGrid3, axes: [usize; 3], params: &LevelSetParams) {
    let mut source = Slabs::new(dense, axes);
    let band = SparseGrid3::from_slabs(&mut source, dense.origin(), dense.spacing()).unwrap();
    let a = estimate(dense, params, &NoProgress).unwrap();
    let b = estimate(&band, params, &NoProgress).unwrap();
    assert_eq!(a.len(), b.len(), "sample count, {params:?}");
    assert!(!a.is_empty());
    let h = dense.spacing();
    // Whether H² − K came out a rounding below zero is a rounding decision too.
    let decided = !Quality::CLAMPED_DISCRIMINANT;
    for (&i, &j) in by_position(&a).iter().zip(&by_position(&b)) {
        // the offset correction moves samples by φ/|∇φ|, rounded as φ is
        assert_eq!(
            a.sample_positions.as_ref().unwrap()[i],
            b.sample_positions.as_ref().unwrap()[j]
        );
        assert!(
            (a.positions[i] - b.positions[j]).norm() < 1e-6 * h,
            "{:?} vs {:?}",
            a.positions[i],
            b.positions[j]
        );
        assert_eq!(
            a.quality[i] & decided,
            b.quality[j] & decided,
            "at {:?}",
            a.positions[i]
        );
        let close = |x: f64, y: f64, scale: f64| {
            (x.is_nan() && y.is_nan()) || (x - y).abs() <= 1e-4 * scale
        };
        assert!(
            close(a.mean[i], b.mean[j], 1.0 / h),
            "H {} vs {} at {:?}",
            a.mean[i],
            b.mean[j],
            a.positions[i]
        );
        assert!(
            close(a.gaussian[i], b.gaussian[j], 1.0 / (h * h)),
            "K {} vs {} at {:?}",
            a.gaussian[i],
            b.gaussian[j],
            a.positions[i]
        );
    }
    // One layer of slices at a time, in order, every slice once.
    let mut next = 0;
    for &(first, n) in &source.asked {
        assert_eq!(first, next);
        assert!((1..=TILE).contains(&n));
        next += n;
    }
    assert_eq!(next, dense.dims()[axes[0]]);
}

fn every_method() -> Vec<LevelSetParams> {
    let mut all = Vec::new();
    for method in [
        LevelSetMethod::General,
        LevelSetMethod::ShapeOperator,
        LevelSetMethod::VariationOfNormal,
    ] {
        for sampling in [Sampling::Crossing, Sampling::Band] {
            all.push(LevelSetParams {
                method,
                sampling,
                ..LevelSetParams::default()
            });
        }
    }
    all
}

#[test]
fn a_sphere_distance_gives_the_dense_estimate_in_either_storage_order() {
    // 37 × 29 × 45: no axis a multiple of the tile, so the far tiles are partial
    let dense = grid([37, 29, 45], 0.05, sphere_sdf);
    for params in every_method() {
        for axes in [Z_SLOWEST, X_SLOWEST] {
            assert_same_estimate(&dense, axes, &params);
        }
    }
}

#[test]
fn a_function_that_is_no_distance_gives_the_dense_estimate() {
    // |x|² − R²: steep far from the origin, so no band of φ values would select the surface
    let dense = grid([40, 40, 40], 0.06, |p| 40.0 * (p.norm_squared() - 0.5));
    for params in every_method() {
        assert_same_estimate(&dense, Z_SLOWEST, &params);
    }
}

#[test]
fn sharp_edges_and_points_on_the_surface_give_the_dense_estimate() {
    // a box (the distance's maximum of planes) whose faces pass through grid points (φ = 0)
    let h = 0.05;
    let dense = grid([33, 34, 35], h, |p| {
        let q = p - Vec3::new(0.0, 0.0, -0.1);
        (q.x.abs() - 0.6).max(q.y.abs() - 0.4).max(q.z.abs() - 0.5)
    });
    for params in every_method() {
        assert_same_estimate(&dense, X_SLOWEST, &params);
    }
}

#[test]
fn a_surface_on_a_tile_boundary_is_found_from_the_face_masks() {
    // The plane z = z0 between slices 7 and 8 (the first two tile layers): no tile holds both
    // signs or a value near zero, yet the grid edges between the tiles cross the surface.
    let h = 0.1;
    let origin_z = -1.1;
    let z0 = origin_z + 7.4 * h;
    let dense = grid([20, 20, 20], h, |p| 3.0 * (p.z - z0));
    let mut source = Slabs::new(&dense, Z_SLOWEST);
    let band = SparseGrid3::from_slabs(&mut source, dense.origin(), h).unwrap();
    let field = estimate(&band, &LevelSetParams::default(), &NoProgress).unwrap();
    assert_eq!(field.len(), 20 * 20);
    let valid: Vec<f64> = (0..field.len())
        .filter(|&i| field.quality[i].is_valid())
        .map(|i| field.mean[i])
        .collect();
    // all but the samples on the grid's sides, whose stencils leave it
    assert_eq!(valid.len(), 18 * 18);
    assert!(valid.iter().all(|m| m.abs() < 1e-4));
    assert_same_estimate(&dense, Z_SLOWEST, &LevelSetParams::default());
}

#[test]
fn tiles_far_from_the_surface_are_not_kept() {
    let n = 96;
    let h = 2.6 / n as f64;
    let dense = grid([n; 3], h, |p| (p - Vec3::new(0.0, 0.0, 0.0)).norm() - 0.3);
    let band =
        SparseGrid3::from_slabs(&mut Slabs::new(&dense, Z_SLOWEST), dense.origin(), h).unwrap();
    let all_tiles = (n / TILE).pow(3);
    // the sphere's surface tiles and one tile around them, not the volume
    assert!(
        band.tile_count() * 6 < all_tiles,
        "{} of {all_tiles} tiles kept",
        band.tile_count()
    );
    assert!(band.memory_bytes() * 4 < n * n * n * 8);
    assert_same_estimate(&dense, Z_SLOWEST, &LevelSetParams::default());
}

#[test]
fn a_volume_without_a_surface_gives_no_tiles_and_no_samples() {
    let dense = grid([17, 18, 19], 0.1, |p| p.norm() + 5.0);
    let band =
        SparseGrid3::from_slabs(&mut Slabs::new(&dense, Z_SLOWEST), dense.origin(), 0.1).unwrap();
    assert_eq!(band.tile_count(), 0);
    // the same error as the dense grid's
    let params = LevelSetParams::default();
    assert!(matches!(
        estimate(&dense, &params, &NoProgress),
        Err(Error::Empty(_))
    ));
    assert!(matches!(
        estimate(&band, &params, &NoProgress),
        Err(Error::Empty(_))
    ));
}

/// A source whose values are the dense grid's but for one point.
struct Spoiled<'a> {
    inner: Slabs<'a>,
    at: [usize; 3],
    value: f64,
}

impl DenseSlabs for Spoiled<'_> {
    fn dims(&self) -> [usize; 3] {
        self.inner.dims()
    }

    fn storage_axes(&self) -> [usize; 3] {
        self.inner.axes
    }

    fn read_slices(&mut self, first: usize, out: &mut [f64]) -> curvkit::Result<()> {
        self.inner.read_slices(first, out)?;
        let [ns, nm, nf] = self.inner.axes.map(|g| self.at[g]);
        let [_, pm, pf] = self.inner.axes.map(|g| self.inner.grid.dims()[g]);
        if (first..first + out.len() / (pm * pf)).contains(&ns) {
            out[((ns - first) * pm + nm) * pf + nf] = self.value;
        }
        Ok(())
    }
}

#[test]
fn a_value_that_is_not_finite_is_an_error_naming_its_index_even_far_from_the_surface() {
    let dense = grid([30, 31, 32], 0.05, sphere_sdf);
    for value in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut source = Spoiled {
            inner: Slabs::new(&dense, X_SLOWEST),
            at: [29, 0, 31],
            value,
        };
        match SparseGrid3::from_slabs(&mut source, dense.origin(), 0.05) {
            Err(Error::InvalidInput(m)) => assert!(m.contains("(29, 0, 31)"), "{m}"),
            other => panic!("{value}: {other:?}"),
        }
    }
}

#[test]
fn a_value_beyond_f32_is_far_field_not_an_error() {
    let dense = grid([30, 31, 32], 0.05, sphere_sdf);
    let mut source = Spoiled {
        inner: Slabs::new(&dense, X_SLOWEST),
        at: [29, 0, 31],
        value: 1e300,
    };
    let band = SparseGrid3::from_slabs(&mut source, dense.origin(), 0.05).unwrap();
    assert!(band.probe([29, 0, 31]).is_none_or(|v| v > 0.0));
    let field = estimate(&band, &LevelSetParams::default(), &NoProgress).unwrap();
    assert!(field.valid_count() > 0);
}

/// A source of two points along x, which no stencil can use.
struct Thin;

impl DenseSlabs for Thin {
    fn dims(&self) -> [usize; 3] {
        [2, 10, 10]
    }

    fn storage_axes(&self) -> [usize; 3] {
        Z_SLOWEST
    }

    fn read_slices(&mut self, _: usize, _: &mut [f64]) -> curvkit::Result<()> {
        panic!("a source too thin for the stencil is never read")
    }
}

#[test]
fn a_volume_too_thin_for_the_stencil_or_a_bad_spacing_is_refused() {
    let mut thin = Thin;
    assert!(matches!(
        SparseGrid3::from_slabs(&mut thin, Vec3::zeros(), 0.1),
        Err(Error::InvalidInput(_))
    ));
    let dense = grid([10, 10, 10], 0.1, sphere_sdf);
    for spacing in [0.0, -1.0, f64::NAN] {
        let mut source = Slabs::new(&dense, Z_SLOWEST);
        assert!(SparseGrid3::from_slabs(&mut source, dense.origin(), spacing).is_err());
    }
}

fn temp_dir(tag: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("curvkit-slabs-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The dense grid's estimate and that of the file read for estimating agree (see
/// [`assert_same_estimate`]; the file's grid is compared through the same dense grid).
fn assert_file_estimate(dense: &DenseGrid3, path: &std::path::Path, options: &LevelSetReadOptions) {
    let params = LevelSetParams::default();
    let SurfaceGrid::D3 { grid, dims } = read_level_set_surface(path, options).unwrap() else {
        panic!("{}: a volume reads as tiles", path.display())
    };
    assert_eq!(dims, dense.dims());
    assert_eq!(grid.origin(), dense.origin());
    let a = estimate(dense, &params, &NoProgress).unwrap();
    let b = estimate(&grid, &params, &NoProgress).unwrap();
    assert_eq!(a.len(), b.len(), "{}", path.display());
    let (oa, ob) = (by_position(&a), by_position(&b));
    let h = dense.spacing();
    for (&i, &j) in oa.iter().zip(&ob) {
        assert_eq!(
            a.sample_positions.as_ref().unwrap()[i],
            b.sample_positions.as_ref().unwrap()[j]
        );
        assert!(
            (a.mean[i] - b.mean[j]).abs() <= 1e-4 / h,
            "{}",
            path.display()
        );
    }
}

#[test]
fn vti_files_in_every_encoding_read_slab_by_slab_give_the_dense_estimate() {
    // 41 × 38 × 47 Float64 values: 73 KB a slab of 8 slices of 1,558 points, so slabs and the
    // 32 KiB compressed blocks cut each other at odd places
    let dense = grid([41, 38, 47], 0.04, sphere_sdf);
    let dir = temp_dir("vti");
    let cases = [
        (Encoding::Appended, Compressor::Zlib),
        (Encoding::Appended, Compressor::Lz4),
        (Encoding::Appended, Compressor::None),
        (Encoding::Base64, Compressor::Zlib),
        (Encoding::Base64, Compressor::None),
        (Encoding::Ascii, Compressor::None),
    ];
    for (encoding, compression) in cases {
        let path = dir.join(format!("{encoding:?}-{compression:?}.vti"));
        let options = LevelSetWriteOptions {
            vtk: VtkWriteOptions {
                encoding,
                compression,
                ..VtkWriteOptions::default()
            },
            ..LevelSetWriteOptions::default()
        };
        write_level_set(&path, &LevelSetGrid::D3(dense.clone()), &options).unwrap();
        assert_file_estimate(&dense, &path, &LevelSetReadOptions::default());
    }
    std::fs::remove_dir_all(dir).ok();
}

fn write_npy(dense: &DenseGrid3, path: &std::path::Path) {
    let grid = LevelSetGrid::D3(dense.clone());
    write_level_set(path, &grid, &LevelSetWriteOptions::default()).unwrap();
}

#[test]
fn npy_files_read_slab_by_slab_give_the_dense_estimate_in_both_axis_orders() {
    let dense = grid([33, 30, 36], 0.05, sphere_sdf);
    let dir = temp_dir("npy");
    let path = dir.join("phi.npy");
    write_npy(&dense, &path);
    let options = LevelSetReadOptions {
        npy_origin: dense.origin(),
        npy_spacing: Some(dense.spacing()),
        ..LevelSetReadOptions::default()
    };
    assert_file_estimate(&dense, &path, &options);
    // the same bytes read as phi[k, j, i]: the grid transposed
    let zyx = LevelSetReadOptions {
        npy_axes: AxisOrder::Zyx,
        ..options.clone()
    };
    let LevelSetGrid::D3(transposed) = read_level_set(&path, &zyx).unwrap() else {
        panic!("3D")
    };
    assert_file_estimate(&transposed, &path, &zyx);
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn a_truncated_npy_file_is_an_error_before_anything_is_read() {
    let dense = grid([20, 21, 22], 0.1, sphere_sdf);
    let dir = temp_dir("npy-bad");
    let path = dir.join("phi.npy");
    write_npy(&dense, &path);
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() - 8]).unwrap();
    let options = LevelSetReadOptions {
        npy_spacing: Some(0.1),
        ..LevelSetReadOptions::default()
    };
    match read_level_set_surface(&path, &options) {
        Err(Error::Format { message, .. }) => assert!(message.contains("truncated"), "{message}"),
        other => panic!("{other:?}"),
    }
    std::fs::write(&path, &bytes[..5]).unwrap();
    assert!(read_level_set_surface(&path, &options).is_err());
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn a_file_read_as_a_named_format_ignores_its_extension() {
    let dense = grid([20, 21, 22], 0.1, sphere_sdf);
    let dir = temp_dir("named");
    let path = dir.join("phi.npy");
    write_npy(&dense, &path);
    let renamed = dir.join("phi.dat");
    std::fs::rename(&path, &renamed).unwrap();
    let options = LevelSetReadOptions {
        npy_origin: dense.origin(),
        npy_spacing: Some(0.1),
        ..LevelSetReadOptions::default()
    };
    let npy = curvkit::io::format_for(&path).unwrap();
    let read = curvkit::io::read_level_set_surface_as(&renamed, npy, &options).unwrap();
    assert!(matches!(
        read,
        SurfaceGrid::D3 {
            dims: [20, 21, 22],
            ..
        }
    ));
    assert!(read_level_set_surface(&renamed, &options).is_err());
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn a_storage_order_that_is_not_a_permutation_is_refused() {
    struct Twice;
    impl DenseSlabs for Twice {
        fn dims(&self) -> [usize; 3] {
            [10, 10, 10]
        }
        fn storage_axes(&self) -> [usize; 3] {
            [0, 0, 1]
        }
        fn read_slices(&mut self, _: usize, _: &mut [f64]) -> curvkit::Result<()> {
            panic!("never read")
        }
    }
    assert!(matches!(
        SparseGrid3::from_slabs(&mut Twice, Vec3::zeros(), 0.1),
        Err(Error::InvalidParameter { .. })
    ));
}

#[test]
fn a_vti_file_declaring_more_values_than_the_cap_is_refused_before_any_slab_is_read() {
    // a zlib .vti whose header declares 1024 × 1024 × 512 Int8 points (2²⁹, twice the cap) in
    // blocks that are all the same few bytes: the reader must refuse it, not hold slabs of it
    let dir = temp_dir("cap");
    let path = dir.join("bomb.vti");
    let block = {
        use std::io::Write;
        let mut e = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::best());
        e.write_all(&vec![1u8; 1 << 15]).unwrap();
        e.finish().unwrap()
    };
    let blocks: u64 = (1 << 29) / (1 << 15);
    let mut data = Vec::new();
    for word in [blocks, 1 << 15, 1 << 15] {
        data.extend_from_slice(&word.to_le_bytes());
    }
    for _ in 0..blocks {
        data.extend_from_slice(&(block.len() as u64).to_le_bytes());
    }
    for _ in 0..blocks {
        data.extend_from_slice(&block);
    }
    let mut file = "<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\" version=\"1.0\" \
         byte_order=\"LittleEndian\" header_type=\"UInt64\" \
         compressor=\"vtkZLibDataCompressor\">\n<ImageData WholeExtent=\"0 1023 0 1023 0 511\" \
         Origin=\"0 0 0\" Spacing=\"1 1 1\">\n<Piece Extent=\"0 1023 0 1023 0 511\">\n\
         <PointData Scalars=\"phi\">\n<DataArray type=\"Int8\" Name=\"phi\" format=\"appended\" \
         offset=\"0\"/>\n</PointData>\n</Piece>\n</ImageData>\n<AppendedData encoding=\"raw\">\n_"
        .as_bytes()
        .to_vec();
    file.extend_from_slice(&data);
    file.extend_from_slice(b"\n</AppendedData>\n</VTKFile>\n");
    std::fs::write(&path, &file).unwrap();
    match read_level_set_surface(&path, &LevelSetReadOptions::default()) {
        Err(e) => assert!(e.to_string().contains("more"), "{e}"),
        Ok(_) => panic!("a file over the cap was read"),
    }
    std::fs::remove_dir_all(dir).ok();
}
