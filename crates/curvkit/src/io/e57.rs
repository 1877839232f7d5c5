//! ASTM E57 (E2807) 3D imaging files, read through the `e57` crate.
//!
//! An E57 file holds any number of scans (`data3D` in the XML section, ASTM E2807 §8.4), each
//! with its own points and a pose (§8.4.12: a rotation quaternion and a translation) taking the
//! scan's own coordinates to the file's. The `e57` crate's simple reader applies the pose and
//! turns spherical coordinates (range, azimuth, elevation) into Cartesian ones where a scan has
//! no Cartesian coordinates, in f64. Points whose coordinate state flag says invalid, or that
//! hold a direction without a range, are left out and counted.
//!
//! The pose's translation is where the scanner stood: the origin of the scan's own frame, from
//! which every one of its points was measured. [`read_e57_points`] merges the scans into one
//! cloud that remembers, through its [`Viewpoints`], which scanner saw each point, so normals
//! are turned toward their own scanner
//! ([`Orientation::TowardScanners`](crate::curvature::point_cloud::Orientation::TowardScanners));
//! [`read_e57_scans`] keeps them apart.
//!
//! Memory: the decoded positions (24 bytes a point) and 4 bytes a point for its scan, grown as
//! points decode, so a lying record count costs nothing before the points are there; the `e57`
//! crate reads the binary sections page by page.

use std::fs::File;
use std::io::{BufReader, Read, Seek};
use std::path::Path;

use e57::{CartesianCoordinate, E57Reader, PointCloud as E57PointCloud};

use crate::surface::point_cloud::{PointCloud, Viewpoints};
use crate::{Error, Progress, Result, Vec3};

const FORMAT: &str = "e57";

/// Points decoded between progress updates.
const PROGRESS_POINTS: u64 = 1 << 16;

/// One scan of an E57 file.
#[derive(Debug, Clone, PartialEq)]
pub struct E57Scan {
    /// The scan's `name`, when the file gives one.
    pub name: Option<String>,
    /// Its valid points in the file's coordinates, their viewpoint the scanner.
    pub cloud: PointCloud,
    /// Where the scanner stood: the pose's translation, the file's origin without a pose.
    pub scanner: Vec3,
    /// Points left out for an invalid coordinate state or a missing range.
    pub skipped_invalid: u64,
}

/// Reads every scan of an E57 file into one cloud, each point's scanner kept as its viewpoint
/// (see the module docs).
///
/// Errors: not an E57 file, a corrupt XML or binary section, no scan, no valid point.
pub fn read_e57_points(path: &Path, progress: &dyn Progress) -> Result<PointCloud> {
    merged(open(path)?, progress)
}

/// The merged cloud of E57 bytes, as [`read_e57_points`] reads a file.
pub fn parse_e57_points(bytes: &[u8], progress: &dyn Progress) -> Result<PointCloud> {
    let reader =
        E57Reader::new(std::io::Cursor::new(bytes)).map_err(|e| e57_error(e, "the file"))?;
    merged(reader, progress)
}

fn merged<T: Read + Seek>(mut reader: E57Reader<T>, progress: &dyn Progress) -> Result<PointCloud> {
    let scans = reader.pointclouds();
    let mut positions = Vec::new();
    let mut scan_of_point = Vec::new();
    let mut origins = Vec::with_capacity(scans.len());
    progress.start("reading points", total_records(&scans));
    for (index, scan) in scans.iter().enumerate() {
        decode_scan(&mut reader, scan, index, &mut positions, progress)?;
        let scan_index = u32::try_from(index).map_err(|_| too_many_scans(scans.len()))?;
        scan_of_point.resize(positions.len() / 3, scan_index);
        origins.push(scanner_of(scan));
    }
    progress.finish();
    if positions.is_empty() {
        return Err(no_points(scans.len()));
    }
    PointCloud::from_flat(3, positions)?.with_viewpoints(Viewpoints::new(origins, scan_of_point)?)
}

/// Reads every scan of an E57 file as its own cloud.
///
/// Errors: as [`read_e57_points`]; a scan without a valid point is an error naming it.
pub fn read_e57_scans(path: &Path, progress: &dyn Progress) -> Result<Vec<E57Scan>> {
    let mut reader = open(path)?;
    let scans = reader.pointclouds();
    if scans.is_empty() {
        return Err(no_points(0));
    }
    progress.start("reading points", total_records(&scans));
    let mut out = Vec::with_capacity(scans.len());
    for (index, scan) in scans.iter().enumerate() {
        let mut positions = Vec::new();
        let skipped = decode_scan(&mut reader, scan, index, &mut positions, progress)?;
        if positions.is_empty() {
            return Err(Error::Empty(format!(
                "{FORMAT}: scan {index} has no valid point"
            )));
        }
        let scanner = scanner_of(scan);
        let cloud = PointCloud::from_flat(3, positions)?;
        let points = cloud.len();
        let cloud = cloud.with_viewpoints(Viewpoints::single(scanner, points)?)?;
        out.push(E57Scan {
            name: scan.name.clone(),
            cloud,
            scanner,
            skipped_invalid: skipped,
        });
    }
    progress.finish();
    Ok(out)
}

fn open(path: &Path) -> Result<E57Reader<BufReader<File>>> {
    E57Reader::from_file(path).map_err(|e| match e {
        e57::Error::Read { .. } if !path.exists() => Error::io(
            path,
            std::io::Error::new(std::io::ErrorKind::NotFound, "no such file"),
        ),
        other => e57_error(other, "the file"),
    })
}

/// The E57 crate's message for `what`, as one line.
fn e57_error(error: e57::Error, what: &str) -> Error {
    let message = error.to_string();
    let line = message.split_whitespace().collect::<Vec<_>>().join(" ");
    Error::format(FORMAT, format!("cannot read {what}: {line}"))
}

fn total_records(scans: &[E57PointCloud]) -> u64 {
    scans.iter().map(|s| s.records).fold(0, u64::saturating_add)
}

/// The pose's translation, where the scanner stood (ASTM E2807 §8.4.12).
fn scanner_of(scan: &E57PointCloud) -> Vec3 {
    scan.transform.as_ref().map_or(Vec3::zeros(), |t| {
        Vec3::new(t.translation.x, t.translation.y, t.translation.z)
    })
}

/// Appends scan `index`'s valid points, posed, to `positions`; returns how many it left out.
fn decode_scan<T: Read + Seek>(
    reader: &mut E57Reader<T>,
    scan: &E57PointCloud,
    index: usize,
    positions: &mut Vec<f64>,
    progress: &dyn Progress,
) -> Result<u64> {
    let what = format!("scan {index}");
    let points = reader
        .pointcloud_simple(scan)
        .map_err(|e| e57_error(e, &what))?;
    let mut skipped = 0u64;
    let mut since_progress = 0u64;
    for point in points {
        let point = point.map_err(|e| e57_error(e, &what))?;
        match point.cartesian {
            CartesianCoordinate::Valid { x, y, z } => positions.extend_from_slice(&[x, y, z]),
            CartesianCoordinate::Direction { .. } | CartesianCoordinate::Invalid => skipped += 1,
        }
        since_progress += 1;
        if since_progress == PROGRESS_POINTS {
            progress.advance(since_progress);
            since_progress = 0;
        }
    }
    progress.advance(since_progress);
    Ok(skipped)
}

fn no_points(scans: usize) -> Error {
    Error::Empty(format!(
        "{FORMAT}: the file's {scans} scans hold no valid point"
    ))
}

fn too_many_scans(scans: usize) -> Error {
    Error::format(FORMAT, format!("{scans} scans are more than curvkit reads"))
}
