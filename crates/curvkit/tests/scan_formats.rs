//! curvkit reads the scan formats from files their own libraries write
//! (`tests/python/scan_inputs.py`): LAS 1.2 and 1.4 and LAZ by laspy with lazrs, E57 with two
//! posed scans by pye57, PCD ascii, binary and binary_compressed in PCL's documented layout with
//! python-lzf's LZF. Each file's points equal the ones the writer stored (written beside it as
//! XYZ text, which curvkit already reads), its curvature equals the text's, and H ≈ 1/R on the
//! sphere each holds. Then each format's hostile variants: truncated, wrong signature, wrong
//! version, lying counts, unsupported compression — one error line each, nothing allocated for
//! what the file claims but cannot hold.

use std::path::{Path, PathBuf};

use curvkit::curvature::point_cloud::{Orientation, PointCloudCurvatureParams, estimate};
use curvkit::io::e57::read_e57_scans;
use curvkit::io::pcd::read_pcd;
use curvkit::io::point_formats::{read_point_cloud, read_point_cloud_with_progress};
use curvkit::surface::point_cloud::PointCloud;
use curvkit::{CurvatureField, NoProgress, Progress, Vec3};

mod python_common;
use python_common::{python_modules_available, run_script, temp_dir};

const LAS_MODULES: &str = "laspy, lazrs";
const LAS_INSTALL: &str = "laspy lazrs";

fn cloud(path: &Path) -> PointCloud {
    read_point_cloud(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn curvature(cloud: &PointCloud, orientation: Orientation) -> CurvatureField {
    let params = PointCloudCurvatureParams {
        orientation,
        ..PointCloudCurvatureParams::default()
    };
    estimate(cloud, &params, &NoProgress).unwrap()
}

fn max_difference(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// The median of H over the valid samples.
fn median_mean_curvature(field: &CurvatureField) -> f64 {
    let mut h: Vec<f64> = field
        .mean
        .iter()
        .zip(&field.quality)
        .filter(|(_, q)| q.is_valid())
        .map(|(h, _)| *h)
        .collect();
    assert!(h.len() * 10 > field.len() * 9, "fewer than 90 % valid");
    h.sort_by(f64::total_cmp);
    h[h.len() / 2]
}

/// The file's cloud against the XYZ text of the points its writer stored: the same coordinates
/// to `tolerance`, the same curvature with the orientations given (the text knows no scanners),
/// and H within 2 % of `1 / radius`.
fn same_as_text(
    file: &Path,
    [orientation, text_orientation]: [Orientation; 2],
    radius: f64,
    tolerance: f64,
) -> PointCloud {
    let scan = cloud(file);
    let text = cloud(&PathBuf::from(format!("{}.xyz", file.display())));
    let moved = max_difference(scan.positions_flat(), text.positions_flat());
    assert!(
        moved <= tolerance,
        "{}: points moved by {moved}",
        file.display()
    );
    let a = curvature(&scan, orientation);
    let b = curvature(&text, text_orientation);
    let dh = max_difference(&a.mean, &b.mean);
    assert!(
        dh <= 1e-6,
        "{}: H differs from the text's by {dh}",
        file.display()
    );
    let h = median_mean_curvature(&a);
    assert!(
        (h * radius - 1.0).abs() < 0.02,
        "{}: median H {h}, 1/R = {}",
        file.display(),
        1.0 / radius
    );
    scan
}

/// A LAS/LAZ file of `n` points on a sphere written by laspy.
fn write_las_points(dir: &Path, name: &str, version: &str, format: &str, n: usize) -> PathBuf {
    let path = dir.join(name);
    run_script(
        "scan_inputs.py",
        &[
            "las",
            path.to_str().unwrap(),
            version,
            format,
            &n.to_string(),
        ],
    );
    path
}

fn write_las(dir: &Path, name: &str, version: &str, format: &str) -> PathBuf {
    let path = dir.join(name);
    run_script(
        "scan_inputs.py",
        &["las", path.to_str().unwrap(), version, format],
    );
    path
}

#[test]
fn las_and_laz_written_by_laspy() {
    if !python_modules_available(LAS_MODULES, LAS_INSTALL) {
        return;
    }
    let dir = temp_dir("las");
    for (name, version, format) in [
        ("sphere12.las", "1.2", "1"),
        ("sphere14.las", "1.4", "6"),
        ("sphere12.laz", "1.2", "1"),
        ("sphere14.laz", "1.4", "6"),
    ] {
        let path = write_las(&dir, name, version, format);
        // Georeferenced: the centre is (500000, 4000000, 300), the scale 0.001, and the text
        // holds laspy's f64 of each quantised coordinate, which curvkit must match exactly.
        let scan = same_as_text(&path, [Orientation::default(); 2], 10.0, 0.0);
        assert_eq!(scan.len(), 8000, "{name}");
        let (lo, _) = scan.bounds();
        assert!(lo.x > 499_989.0 && lo.y > 3_999_989.0, "{name}: {lo}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// Counts the points the readers report, to see that they stream in chunks.
#[derive(Default)]
struct Count {
    starts: std::sync::atomic::AtomicU64,
    advances: std::sync::atomic::AtomicU64,
    done: std::sync::atomic::AtomicU64,
}

impl Progress for Count {
    fn start(&self, _: &str, _: u64) {
        self.starts
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    }
    fn advance(&self, done: u64) {
        self.advances
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        self.done
            .fetch_add(done, std::sync::atomic::Ordering::Relaxed);
    }
    fn finish(&self) {}
}

#[test]
fn las_reports_progress_per_chunk() {
    if !python_modules_available(LAS_MODULES, LAS_INSTALL) {
        return;
    }
    let dir = temp_dir("las-progress");
    let path = dir.join("big.laz");
    run_script(
        "scan_inputs.py",
        &["big-laz", path.to_str().unwrap(), "100000"],
    );
    let count = Count::default();
    let scan = read_point_cloud_with_progress(&path, &count).unwrap();
    assert_eq!(scan.len(), 100_000);
    let load = |a: &std::sync::atomic::AtomicU64| a.load(std::sync::atomic::Ordering::Relaxed);
    assert_eq!(load(&count.starts), 1);
    assert_eq!(load(&count.done), 100_000);
    assert!(
        load(&count.advances) >= 3,
        "{} advances",
        load(&count.advances)
    );
    std::fs::remove_dir_all(&dir).ok();
}

fn read_vec3s(path: &Path) -> Vec<Vec3> {
    cloud(path).points()
}

#[test]
fn e57_with_two_posed_scans_written_by_pye57() {
    if !python_modules_available("pye57", "pye57") {
        return;
    }
    let dir = temp_dir("e57");
    let path = dir.join("two_scans.e57");
    run_script("scan_inputs.py", &["e57", path.to_str().unwrap()]);
    // The merged cloud, normals toward each point's own scanner, against the text's points with
    // the spanning tree's outward normals: the same sphere, the same H.
    let merged = same_as_text(
        &path,
        [Orientation::TowardScanners, Orientation::default()],
        10.0,
        1e-9,
    );
    let views = read_vec3s(&PathBuf::from(format!("{}.views.xyz", path.display())));
    let viewpoints = merged.viewpoints().expect("scanner positions");
    assert_eq!(viewpoints.origins().len(), 2);
    for (i, view) in views.iter().enumerate() {
        assert!((viewpoints.of_point(i) - view).norm() < 1e-9, "point {i}");
    }
    let field = curvature(&merged, Orientation::TowardScanners);
    let inward = field.mean.iter().filter(|h| **h < 0.0).count();
    assert!(
        inward * 100 < field.len(),
        "{inward} normals turned away from their scanner"
    );
    let scans = read_e57_scans(&path, &NoProgress).unwrap();
    assert_eq!(scans.len(), 2);
    assert_eq!(scans[0].skipped_invalid, 0);
    assert!(scans[1].skipped_invalid > 0);
    assert_eq!(scans[0].name.as_deref(), Some("scan0"));
    assert_eq!(
        scans.iter().map(|s| s.cloud.len()).sum::<usize>(),
        merged.len()
    );
    for (scan, origin) in scans.iter().zip(viewpoints.origins()) {
        assert_eq!(scan.scanner, *origin);
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn pcd_ascii_binary_and_compressed() {
    if !python_modules_available("lzf, numpy", "python-lzf numpy") {
        return;
    }
    let dir = temp_dir("pcd");
    for encoding in ["ascii", "binary", "binary_compressed"] {
        let path = dir.join(format!("sphere_{encoding}.pcd"));
        run_script("scan_inputs.py", &["pcd", path.to_str().unwrap(), encoding]);
        // The file's normals, like the text's, orient the fits.
        let scan = same_as_text(&path, [Orientation::AlignWithInput; 2], 2.0, 0.0);
        let text = cloud(&PathBuf::from(format!("{}.xyz", path.display())));
        let normals = max_difference(scan.normals_flat().unwrap(), text.normals_flat().unwrap());
        assert_eq!(normals, 0.0, "{encoding}");
        let pcd = read_pcd(&path, &NoProgress).unwrap();
        assert_eq!(
            pcd.skipped_non_finite, 858,
            "{encoding}: every 7th of 6000 is NaN"
        );
        let intensity = pcd.cloud.field("intensity").unwrap();
        assert_eq!(intensity[..3], [1.0, 2.0, 3.0], "{encoding}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// The error of reading `bytes` as `name`; the reader must neither panic nor succeed.
fn refused(dir: &Path, name: &str, bytes: &[u8]) -> String {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    match read_point_cloud(&path) {
        Ok(c) => panic!("{name}: read {} points from a bad file", c.len()),
        Err(e) => {
            let message = e.to_string();
            assert!(!message.contains('\n'), "{name}: {message}");
            message
        }
    }
}

fn expect(message: &str, words: &[&str]) {
    assert!(
        words.iter().any(|w| message.contains(w)),
        "`{message}` says none of {words:?}"
    );
}

fn patched(bytes: &[u8], at: usize, with: &[u8]) -> Vec<u8> {
    let mut out = bytes.to_vec();
    out[at..at + with.len()].copy_from_slice(with);
    out
}

#[test]
fn bad_las_and_laz_files() {
    if !python_modules_available(LAS_MODULES, LAS_INSTALL) {
        return;
    }
    let dir = temp_dir("bad-las");
    let las = std::fs::read(write_las(&dir, "ok12.las", "1.2", "1")).unwrap();
    let las14 = std::fs::read(write_las(&dir, "ok14.las", "1.4", "6")).unwrap();
    let laz = std::fs::read(write_las(&dir, "ok.laz", "1.2", "1")).unwrap();
    let e = refused(&dir, "truncated.las", &las[..las.len() / 2]);
    expect(&e, &["truncated", "hold"]);
    let e = refused(&dir, "truncated.laz", &laz[..laz.len() / 2]);
    expect(&e, &["las:"]);
    let e = refused(&dir, "magic.las", &patched(&las, 0, b"LASX"));
    expect(&e, &["not a LAS file"]);
    // Version minor at byte 25 (LAS 1.4 R15 Table 2).
    let e = refused(&dir, "version.las", &patched(&las, 24, &[9, 9]));
    expect(&e, &["version", "Version"]);
    // Legacy number of point records at byte 107 (u32): 4·10⁹ points of 28 bytes, 112 GB.
    let e = refused(
        &dir,
        "count.las",
        &patched(&las, 107, &u32::MAX.to_le_bytes()),
    );
    expect(&e, &["more than the file"]);
    // LAS 1.4's 64-bit count at byte 247: 2⁶² points.
    let huge = (1u64 << 62).to_le_bytes();
    let e = refused(&dir, "count14.las", &patched(&las14, 247, &huge));
    expect(&e, &["more than the file", "count"]);
    // The compression bit (bit 7 of the point format id, byte 104) without a LASzip VLR.
    let e = refused(&dir, "compression.las", &patched(&las, 104, &[1 | 0x80]));
    expect(&e, &["las:"]);
    // A LAS 1.4 LAZ of three chunks (120,000 points, LASzip's 50,000 per chunk) with the first
    // layer of its second chunk stated as 2³¹ bytes: `laz` would allocate it before reading.
    let layered =
        std::fs::read(write_las_points(&dir, "layered.laz", "1.4", "6", 120_000)).unwrap();
    let second = second_layered_chunk(&layered);
    let e = refused(
        &dir,
        "layer.laz",
        &patched(&layered, second, &(1u32 << 31).to_le_bytes()),
    );
    expect(&e, &["LAZ chunk", "layers", "more than the file"]);
    std::fs::remove_dir_all(&dir).ok();
}

/// Where the first layer size of the second chunk of a LAZ file of LAS point format 6 (nine
/// layers, a 30-byte first point, no extra bytes) sits: chunk 0 starts after the chunk table's
/// 8-byte offset at the start of the point data; a chunk is the raw first point, its point
/// count, nine layer sizes and the layers.
fn second_layered_chunk(bytes: &[u8]) -> usize {
    let u32_at = |at: usize| u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
    let point_data = u32_at(96);
    let first_chunk = point_data + 8;
    let sizes_at = |chunk: usize| chunk + 30 + 4;
    let layers: usize = (0..9).map(|l| u32_at(sizes_at(first_chunk) + 4 * l)).sum();
    sizes_at(first_chunk + 30 + 4 + 36 + layers)
}

#[test]
fn bad_e57_files() {
    if !python_modules_available("pye57", "pye57") {
        return;
    }
    let dir = temp_dir("bad-e57");
    let path = dir.join("ok.e57");
    run_script("scan_inputs.py", &["e57", path.to_str().unwrap()]);
    let e57 = std::fs::read(&path).unwrap();
    let e = refused(&dir, "truncated.e57", &e57[..e57.len() / 2]);
    expect(&e, &["e57:"]);
    let e = refused(&dir, "magic.e57", &patched(&e57, 0, b"ASTM-E58"));
    expect(&e, &["e57:"]);
    // The major version, a u32 at byte 8 (ASTM E2807 §7.2.1).
    let e = refused(&dir, "version.e57", &patched(&e57, 8, &7u32.to_le_bytes()));
    expect(&e, &["e57:"]);
    // The physical length at byte 16, far beyond the file.
    let e = refused(
        &dir,
        "length.e57",
        &patched(&e57, 16, &(1u64 << 50).to_le_bytes()),
    );
    expect(&e, &["e57:"]);
    // A page's bytes changed: the page checksum no longer matches.
    let middle = e57.len() / 2;
    let e = refused(&dir, "corrupt.e57", &patched(&e57, middle, b"XXXXXXXX"));
    expect(&e, &["e57:"]);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_pcd_files() {
    if !python_modules_available("lzf, numpy", "python-lzf numpy") {
        return;
    }
    let dir = temp_dir("bad-pcd");
    let write = |encoding: &str| {
        let path = dir.join(format!("ok_{encoding}.pcd"));
        run_script("scan_inputs.py", &["pcd", path.to_str().unwrap(), encoding]);
        std::fs::read(path).unwrap()
    };
    let binary = write("binary");
    let compressed = write("binary_compressed");
    let text = |bytes: &[u8], from: &str, to: &str| {
        let data = bytes.windows(5).position(|w| w == b"DATA ").unwrap();
        let line_end = data + bytes[data..].iter().position(|&b| b == b'\n').unwrap();
        let (head, body) = bytes.split_at(line_end);
        let head = String::from_utf8(head.to_vec()).unwrap().replace(from, to);
        [head.as_bytes(), body].concat()
    };
    let e = refused(&dir, "truncated.pcd", &binary[..binary.len() - 100]);
    expect(&e, &["truncated"]);
    let e = refused(
        &dir,
        "truncated_lzf.pcd",
        &compressed[..compressed.len() - 100],
    );
    expect(&e, &["truncated"]);
    let e = refused(
        &dir,
        "magic.pcd",
        &text(&binary, "VERSION 0.7", "VERSON 0.7"),
    );
    expect(&e, &["not a PCD file"]);
    let e = refused(
        &dir,
        "version.pcd",
        &text(&binary, "VERSION 0.7", "VERSION 0.8"),
    );
    expect(&e, &["VERSION `0.8`"]);
    let e = refused(
        &dir,
        "count.pcd",
        &text(&binary, "POINTS 6000", "POINTS 6000000000"),
    );
    expect(&e, &["WIDTH"]);
    let lying = text(
        &text(&binary, "POINTS 6000", "POINTS 60000000"),
        "WIDTH 100",
        "WIDTH 1000000",
    );
    let e = refused(&dir, "lying.pcd", &lying);
    expect(&e, &["lying count"]);
    let data_compressed = text(&binary, "DATA binary", "DATA binary_lz4");
    let e = refused(&dir, "compression.pcd", &data_compressed);
    expect(&e, &["DATA `binary_lz4`"]);
    let mut corrupt = compressed.clone();
    let end = corrupt.len();
    corrupt[end - 40..].fill(0xff);
    let e = refused(&dir, "corrupt_lzf.pcd", &corrupt);
    expect(&e, &["LZF"]);
    std::fs::remove_dir_all(&dir).ok();
}
