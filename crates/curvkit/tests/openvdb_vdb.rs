//! curvkit reads OpenVDB `.vdb` level sets written by OpenVDB itself in the test setup
//! (`tests/python/openvdb_inputs.py`, under Debian's Python for python3-openvdb, with vdb_tool
//! for the compressions pyopenvdb cannot choose): a sphere stored with Blosc, zlib, no
//! compression and as half floats, and one made by vdb_tool. The active voxels and their
//! values are exactly those pyopenvdb reads back; the General Formula on the `.vdb` agrees
//! with curvkit on the same values as a dense `.npy` and with 1/R; samples whose stencil leaves
//! the active voxels are flagged, never computed from background values. Rotated and
//! non-uniform transforms, grids that are not level sets and damaged files are one-line errors.
//! Double-precision grids, which neither Python nor vdb_tool writes, come from OpenVDB's C++
//! library through `tests/cpp/openvdb_double.cpp`, compiled in the test setup.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use curvkit::curvature::level_set::{LevelSetParams, estimate};
use curvkit::io::npy::read_npy;
use curvkit::io::vdb::{VdbLevelSet, parse_vdb, read_vdb};
use curvkit::io::{LevelSetGrid, LevelSetReadOptions, read_level_set};
use curvkit::surface::level_set::SparseGrid3;
use curvkit::{CurvatureField, NoProgress, Quality, Vec3};

mod grid_samples;
mod python_common;
use grid_samples::by_index;
use python_common::{
    debian_python, modules_available_in, program_available, run_script_with, temp_dir,
};

const RADIUS: f64 = 3.0;
const VOXEL: f64 = 0.125;
const INSTALL: &str = "apt-get install python3-openvdb libopenvdb-tools";

/// The inputs, written once per test binary run; `None` (after saying why) without OpenVDB.
fn inputs() -> Option<PathBuf> {
    static DIR: std::sync::OnceLock<Option<PathBuf>> = std::sync::OnceLock::new();
    DIR.get_or_init(|| {
        let python = debian_python();
        if !modules_available_in(&python, "pyopenvdb, numpy", INSTALL)
            || !program_available("vdb_tool", INSTALL)
        {
            return None;
        }
        let dir = temp_dir("openvdb");
        run_script_with(&python, "openvdb_inputs.py", &[dir.to_str().unwrap()]);
        Some(dir)
    })
    .clone()
}

/// The active voxels pyopenvdb read back, by index.
fn openvdb_active(dir: &Path, name: &str) -> HashMap<[i64; 3], f64> {
    let rows = read_npy(&dir.join(format!("{name}_active.npy"))).unwrap();
    rows.values
        .chunks(4)
        .map(|r| ([r[0] as i64, r[1] as i64, r[2] as i64], r[3]))
        .collect()
}

fn curvkit_active(grid: &SparseGrid3) -> HashMap<[i64; 3], f64> {
    grid.active_points().collect()
}

#[test]
fn every_compression_reads_the_voxels_openvdb_reads() {
    let Some(dir) = inputs() else { return };
    let names = [
        "blosc",
        "half",
        "zip",
        "none",
        "tool",
        "translated",
        "narrow",
        "tiles",
        "two_grids",
    ];
    for name in names {
        let vdb = read_vdb(&dir.join(format!("{name}.vdb")), None).unwrap();
        assert_eq!(vdb.name, "sphere", "{name}");
        assert_eq!(vdb.transform.voxel_size, VOXEL, "{name}");
        let half_width = if name == "narrow" { 1.5 } else { 3.0 };
        assert_eq!(vdb.background, half_width * VOXEL, "{name}");
        let theirs = openvdb_active(&dir, name);
        let ours = curvkit_active(&vdb.grid);
        assert_eq!(ours.len(), theirs.len(), "{name}: active voxel count");
        assert_eq!(vdb.active_voxels, theirs.len(), "{name}");
        for (index, value) in &theirs {
            assert_eq!(ours.get(index), Some(value), "{name}: voxel {index:?}");
        }
        let tiles = if name == "tiles" { 8 } else { 0 };
        assert_eq!(vdb.active_tiles, tiles, "{name}");
        println!(
            "{name}: {} active voxels as pyopenvdb reads them ({} active tiles), {:?}, \
             half {}",
            ours.len(),
            vdb.active_tiles,
            vdb.compression,
            vdb.half_float
        );
    }
    let compression = |name: &str| read_vdb(&dir.join(name), None).unwrap().compression;
    let blosc = compression("blosc.vdb");
    assert!(blosc.blosc && blosc.active_mask && !blosc.zip);
    let zip = compression("zip.vdb");
    assert!(zip.zip && zip.active_mask && !zip.blosc);
    let none = compression("none.vdb");
    assert!(!none.zip && !none.blosc && !none.active_mask);
    assert!(read_vdb(&dir.join("half.vdb"), None).unwrap().half_float);
    let translated = read_vdb(&dir.join("translated.vdb"), None).unwrap();
    assert_eq!(translated.grid.origin(), Vec3::new(0.5, -0.25, 2.0));
}

/// The dense export of `blosc.vdb`'s grid as curvkit's dense grid.
fn dense_sphere(dir: &Path) -> LevelSetGrid {
    let json = std::fs::read_to_string(dir.join("sphere.json")).unwrap();
    let start = json.find('[').unwrap() + 1;
    let first: Vec<f64> = json[start..start + json[start..].find(']').unwrap()]
        .split(',')
        .map(|s| s.trim().parse().unwrap())
        .collect();
    let options = LevelSetReadOptions {
        npy_origin: Vec3::new(first[0], first[1], first[2]) * VOXEL,
        npy_spacing: Some(VOXEL),
        ..LevelSetReadOptions::default()
    };
    read_level_set(&dir.join("sphere_dense.npy"), &options).unwrap()
}

/// The largest |H − 1/R|·R over the valid samples.
fn sphere_error(field: &CurvatureField) -> f64 {
    (0..field.len())
        .filter(|&s| field.quality[s].is_valid())
        .map(|s| (field.mean[s] * RADIUS - 1.0).abs())
        .fold(0.0, f64::max)
}

#[test]
fn curvature_of_the_vdb_is_that_of_the_same_values_as_a_dense_npy() {
    let Some(dir) = inputs() else { return };
    let params = LevelSetParams::default();
    let vdb = read_vdb(&dir.join("blosc.vdb"), None).unwrap();
    let field = estimate(&vdb.grid, &params, &NoProgress).unwrap();
    let LevelSetGrid::D3(dense) = dense_sphere(&dir) else {
        panic!("sphere_dense.npy is not 3D");
    };
    let reference = estimate(&dense, &params, &NoProgress).unwrap();
    let (ours, theirs) = (by_index(&field), by_index(&reference));
    assert_eq!(ours.len(), theirs.len(), "sample counts");
    let mut largest = 0.0f64;
    for (index, &s) in &ours {
        let t = theirs[index];
        assert!(field.quality[s].is_valid(), "sample {index:?} flagged");
        largest = largest.max((field.mean[s] - reference.mean[t]).abs());
    }
    let error = sphere_error(&field);
    println!(
        "{} samples; |H(.vdb) − H(.npy)| ≤ {largest:.1e}; |H·R − 1| ≤ {error:.1e}",
        ours.len()
    );
    assert!(largest < 1e-9, ".vdb and .npy differ by {largest}");
    assert!(error < 2e-3, "H·R off by {error}");
    let half = read_vdb(&dir.join("half.vdb"), None).unwrap();
    let half_error = sphere_error(&estimate(&half.grid, &params, &NoProgress).unwrap());
    println!("half floats: |H·R − 1| ≤ {half_error:.1e}");
    assert!(half_error < 0.03, "half floats: H·R off by {half_error}");
}

const INSTALL_DEV: &str = "apt-get install libopenvdb-dev libboost-dev g++";

/// `tests/cpp/openvdb_double.cpp` compiled against OpenVDB's own library, once per test binary
/// run; `None` (after saying why) without the compiler or OpenVDB's headers.
fn double_writer() -> Option<PathBuf> {
    static WRITER: std::sync::OnceLock<Option<PathBuf>> = std::sync::OnceLock::new();
    WRITER
        .get_or_init(|| {
            if !program_available("c++", INSTALL_DEV) {
                return None;
            }
            let source = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/cpp/openvdb_double.cpp");
            let binary = temp_dir("openvdb-double-writer").join("openvdb_double");
            let built = std::process::Command::new("c++")
                .args(["-std=c++17", "-O1"])
                .arg(&source)
                .args(["-lopenvdb", "-ltbb", "-lImath-3_1", "-o"])
                .arg(&binary)
                .output()
                .unwrap();
            if !built.status.success() {
                let reason = String::from_utf8_lossy(&built.stderr);
                let first = reason.lines().find(|l| l.contains("error")).unwrap_or("");
                assert!(
                    std::env::var_os("CI").is_none(),
                    "CI is set but openvdb_double.cpp does not build ({first}); .ci/run does \
                     `{INSTALL_DEV}`"
                );
                eprintln!("skipping the double-grid check: {first} ({INSTALL_DEV})");
                return None;
            }
            Some(binary)
        })
        .clone()
}

/// Double-precision grids, which Debian's pyopenvdb and vdb_tool cannot write: a sphere made by
/// OpenVDB's own C++ library (`createLevelSetSphere<DoubleGrid>`, `io::File`), uncompressed,
/// zip and Blosc. Every active voxel is read with OpenVDB's value (to the f32 that curvkit's
/// grids store), and H is 1/R as on the float files.
#[test]
fn double_grids_read_the_voxels_openvdb_wrote() {
    let Some(writer) = double_writer() else {
        return;
    };
    let dir = temp_dir("openvdb-double");
    for codec in ["none", "zip", "blosc"] {
        let path = dir.join(format!("double_{codec}.vdb"));
        let made = std::process::Command::new(&writer)
            .arg(&path)
            .args([&RADIUS.to_string(), &VOXEL.to_string(), codec])
            .output()
            .unwrap();
        assert!(
            made.status.success(),
            "{}",
            String::from_utf8_lossy(&made.stderr)
        );
        let listed = std::fs::read_to_string(format!("{}.active.txt", path.display())).unwrap();
        let theirs: HashMap<[i64; 3], f64> = listed
            .lines()
            .map(|line| {
                let v: Vec<f64> = line.split(' ').map(|x| x.parse().unwrap()).collect();
                ([v[0] as i64, v[1] as i64, v[2] as i64], v[3])
            })
            .collect();
        let vdb = read_vdb(&path, None).unwrap();
        assert_eq!(
            vdb.value_type,
            curvkit::io::vdb::VdbValueType::Double,
            "{codec}"
        );
        let ours = curvkit_active(&vdb.grid);
        assert_eq!(ours.len(), theirs.len(), "{codec}: active voxels");
        for (index, v) in &theirs {
            let w = ours
                .get(index)
                .unwrap_or_else(|| panic!("{codec}: voxel {index:?} missing"));
            assert!(
                (w - v).abs() <= 1e-7 * v.abs().max(VOXEL),
                "{codec}: {index:?} {w} {v}"
            );
        }
        let error =
            sphere_error(&estimate(&vdb.grid, &LevelSetParams::default(), &NoProgress).unwrap());
        println!(
            "double, {codec}: {} active voxels; |H·R − 1| ≤ {error:.1e}",
            ours.len()
        );
        assert!(error < 2e-3, "{codec}: H·R off by {error}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn samples_whose_stencil_leaves_the_band_are_flagged() {
    let Some(dir) = inputs() else { return };
    let vdb = read_vdb(&dir.join("narrow.vdb"), None).unwrap();
    let params = LevelSetParams {
        sampling: curvkit::curvature::level_set::Sampling::Band,
        ..LevelSetParams::default()
    };
    let field = estimate(&vdb.grid, &params, &NoProgress).unwrap();
    let samples = field.adjacency.grid().unwrap();
    let mut flagged = 0;
    for (s, index) in samples.indices.iter().enumerate() {
        let complete = stencil().iter().all(|o| {
            let at = std::array::from_fn(|a| index[a] + o[a]);
            vdb.grid.probe(at).is_some()
        });
        let incomplete = field.quality[s].contains(Quality::INCOMPLETE_STENCIL);
        assert_eq!(incomplete, !complete, "sample {index:?}");
        flagged += usize::from(incomplete);
    }
    println!(
        "{flagged} of {} band samples flagged",
        samples.indices.len()
    );
    assert!(flagged > 0);
}

/// The 19-point stencil: the centre, faces and edges.
fn stencil() -> Vec<[i64; 3]> {
    let mut out = Vec::new();
    for k in -1..=1i64 {
        for j in -1..=1i64 {
            for i in -1..=1i64 {
                if i.abs() + j.abs() + k.abs() <= 2 {
                    out.push([i, j, k]);
                }
            }
        }
    }
    out
}

fn error_of(dir: &Path, name: &str, grid: Option<&str>) -> String {
    let e = read_vdb(&dir.join(name), grid).unwrap_err().to_string();
    assert!(!e.contains('\n'), "{e}");
    e
}

#[test]
fn transforms_and_grids_curvkit_cannot_hold_are_named() {
    let Some(dir) = inputs() else { return };
    let rotated = error_of(&dir, "rotated.vdb", None);
    assert!(rotated.contains("rotation"), "{rotated}");
    let stretched = error_of(&dir, "stretched.vdb", None);
    assert!(stretched.contains("differs between axes"), "{stretched}");
    let vectors = error_of(&dir, "vectors.vdb", None);
    assert!(
        vectors.contains("`velocity` (Tree_vec3s_5_4_3"),
        "{vectors}"
    );
    let fog = error_of(&dir, "two_grids.vdb", Some("density"));
    assert!(fog.contains("fog volume"), "{fog}");
    let missing = error_of(&dir, "two_grids.vdb", Some("phi"));
    assert!(
        missing.contains("`density`") && missing.contains("`sphere`"),
        "{missing}"
    );
    let named = read_vdb(&dir.join("two_grids.vdb"), Some("sphere")).unwrap();
    assert_eq!(named.grids.len(), 2);
}

/// Offset of the first occurrence of `needle` in `bytes`.
fn find(bytes: &[u8], needle: &[u8]) -> usize {
    bytes
        .windows(needle.len())
        .position(|w| w == needle)
        .unwrap()
}

#[track_caller]
fn parse_error(bytes: &[u8]) -> String {
    let e = match parse_vdb(bytes, None) {
        Ok(_) => panic!("{} bytes read without an error", bytes.len()),
        Err(e) => e.to_string(),
    };
    assert!(!e.contains('\n'), "{e}");
    e
}

fn patched(good: &[u8], at: usize, with: &[u8]) -> Vec<u8> {
    let mut bytes = good.to_vec();
    bytes[at..at + with.len()].copy_from_slice(with);
    bytes
}

/// The offset of the grid's compression flags: the descriptor's grid offset, which follows the
/// type name and the (empty) instance parent.
fn grid_offset(good: &[u8]) -> usize {
    let at = find(good, b"Tree_float_5_4_3") + 16 + 4;
    i64::from_le_bytes(good[at..at + 8].try_into().unwrap()) as usize
}

#[test]
fn damaged_files_are_one_line_errors_without_panics() {
    let Some(dir) = inputs() else { return };
    for name in ["blosc.vdb", "zip.vdb", "half.vdb", "none.vdb"] {
        let good = std::fs::read(dir.join(name)).unwrap();
        let step = (good.len() / 400).max(1);
        for end in (0..good.len()).step_by(step).chain(0..300) {
            parse_error(&good[..end]);
        }
    }
    let good = std::fs::read(dir.join("blosc.vdb")).unwrap();
    assert!(parse_error(&patched(&good, 0, b"x")).contains("magic"));
    for version in [221u32, 225] {
        let e = parse_error(&patched(&good, 8, &version.to_le_bytes()));
        assert!(e.contains(&format!("version {version}")), "{e}");
    }
    let grid = grid_offset(&good);
    let e = parse_error(&patched(&good, grid, &0x8u32.to_le_bytes()));
    assert!(e.contains("compression flags 0x8"), "{e}");
    // the grid count (after the 57-byte header and the file's empty metadata)
    let e = parse_error(&patched(&good, 61, &i32::MAX.to_le_bytes()));
    assert!(e.contains("declared"), "{e}");
    // the root's child count: after the map name, its 15 doubles, the buffer count, the
    // background and the tile count
    let children = find(&good, b"UniformScaleMap") + 15 + 120 + 4 + 4 + 4;
    let e = parse_error(&patched(&good, children, &u32::MAX.to_le_bytes()));
    assert!(e.contains("root children declared"), "{e}");
    // the first compressed Blosc frame (internal nodes without active tiles store empty ones,
    // short buffers are stored as they are): format 2, LZ4 format 1, flags with the LZ4 codec
    // and without "stored" (0x2), a size (bytes 4 to 7) above zero and its own
    // size (bytes 12 to 15) the i64 in front of it
    let u32_at = |i: usize| u32::from_le_bytes(good[i..i + 4].try_into().unwrap());
    let frame = (8..good.len() - 16)
        .find(|&i| {
            let size = i64::from_le_bytes(good[i - 8..i].try_into().unwrap());
            good[i..i + 2] == [2, 1]
                && good[i + 2] >> 5 == 1
                && good[i + 2] & 0x2 == 0
                && u32_at(i + 4) > 0
                && size == i64::from(u32_at(i + 12))
        })
        .unwrap();
    let e = parse_error(&patched(
        &good,
        frame + 2,
        &[good[frame + 2] & 0x1f | 4 << 5],
    ));
    assert!(e.contains("Zstd"), "{e}");
    let e = parse_error(&patched(&good, frame - 8, &i64::MAX.to_le_bytes()));
    assert!(e.contains("truncated"), "{e}");
    let e = parse_error(&patched(&good, frame + 4, &u32::MAX.to_le_bytes()));
    assert!(e.contains("Blosc"), "{e}");
}

#[test]
fn the_format_table_reads_a_vdb_as_a_sparse_level_set() {
    let Some(dir) = inputs() else { return };
    let path = dir.join("blosc.vdb");
    let reader = curvkit::io::format_for(&path)
        .unwrap()
        .reader
        .and_then(|r| r.sparse_level_set())
        .unwrap();
    let curvkit::io::SparseLevelSet::D3(grid) = reader(&path).unwrap().level_set else {
        panic!("a .vdb is 3D");
    };
    let direct: VdbLevelSet = read_vdb(&path, None).unwrap();
    assert_eq!(grid.active_count(), direct.grid.active_count());
}
