//! Point-cloud formats: XYZ, CSV and PTS text here, PLY vertices through [`crate::io::ply`].
//! [`read_point_cloud`] and [`write_point_cloud`] dispatch on the file extension through
//! [`FORMATS`](super::formats::FORMATS).
//!
//! One reader serves all three, because in practice they are the same thing: one point per line,
//! `x y z [nx ny nz] [extra columns]`, separated by whitespace or commas.
//!
//! - Blank lines and lines starting with `#` or `//` are comments.
//! - An optional header line names the columns (`x,y,z,nx,ny,nz,intensity`; case-insensitive,
//!   `normal_x`/`normal_y`/`normal_z` also accepted). With a header, `x` and `y` are required,
//!   `z` is optional (a 2D cloud without it), normals need all their components, and every other
//!   column becomes an extra field of that name.
//! - Without a header the column count decides: 2 → a 2D cloud, 3 → `x y z`, 6 → `x y z nx ny
//!   nz`, otherwise `x y z` (+ normals when there are more than 6) and the rest are extra fields
//!   `column3`, `column4`, …. PTS files (Leica, `.pts`) start with a point count and carry `x y z
//!   intensity [r g b]`, never normals; their extras are named `intensity`, `red`, `green`, `blue`.
//! - A leading UTF-8 byte-order mark (as Excel writes into CSV) is ignored.
//! - At most [`MAX_EXTRA_COLUMNS`] columns beyond coordinates and normals; each becomes a field.
//! - A normal of `0 0 0` means "unknown" (`curvkit normals` writes it for points it flagged).
//!   If any point has one, the whole normals column is dropped and the cloud is read without
//!   normals, so estimators recompute (and, where they cannot, flag) every normal: a
//!   [`PointCloud`] holds normals for all points or none, and half-given normals would mix two
//!   orientations. The same holds for `nx ny nz` in PLY.
//! - Every data line must have the header's (or the first line's) number of columns; a
//!   malformed line is reported with its 1-based line number.

use std::fs::File;
use std::io::{BufRead, BufReader, Write};
use std::path::Path;

use super::formats::format_for;
use super::text::quote;
use super::vtk::VtkWriteOptions;
use crate::surface::point_cloud::PointCloud;
use crate::{CurvatureField, Error, NoProgress, Progress, Quality, Result, ScalarField, Vec3};

/// The text dialect, which only changes how header-less columns are named.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TextFormat {
    /// `.xyz`, `.xyzn`, `.asc`, `.txt`: white-space separated columns.
    Xyz,
    /// `.csv`: comma-separated columns.
    Csv,
    /// `.pts`: a point count on the first line, then columns (Leica's export).
    Pts,
}

impl TextFormat {
    fn name(self) -> &'static str {
        match self {
            TextFormat::Xyz => "xyz",
            TextFormat::Csv => "csv",
            TextFormat::Pts => "pts",
        }
    }
}

/// Reads a point cloud, choosing the reader by extension through
/// [`FORMATS`](super::formats::FORMATS): `.ply` (vertices with optional `nx ny nz` and every
/// other scalar vertex property as an extra field; faces, if any, are ignored), the text
/// dialects (`.xyz`, `.csv`, `.pts` and their aliases), and XYZ text for any other extension, so
/// that a cloud under an unusual name still reads.
pub fn read_point_cloud(path: impl AsRef<Path>) -> Result<PointCloud> {
    read_point_cloud_with_progress(path, &NoProgress)
}

/// [`read_point_cloud`] reporting its progress: the scan readers (LAS, LAZ, E57, PCD) stream
/// their points in chunks and advance `progress` per chunk; the others read in one go.
pub fn read_point_cloud_with_progress(
    path: impl AsRef<Path>,
    progress: &dyn Progress,
) -> Result<PointCloud> {
    let path = path.as_ref();
    let reader = format_for(path).ok().and_then(|f| f.reader);
    match reader.and_then(|r| r.points()) {
        Some(read) => read(path, progress),
        None => read_points_text(path, TextFormat::Xyz),
    }
}

pub(super) fn read_ply_points(path: &Path, _: &dyn Progress) -> Result<PointCloud> {
    cloud_from_ply(crate::io::ply::read_ply(path)?, &path.display())
}

/// The point cloud of PLY bytes (its vertices), as [`read_point_cloud`] reads a `.ply` file.
pub fn parse_ply_points(bytes: &[u8]) -> Result<PointCloud> {
    cloud_from_ply(crate::io::ply::parse_ply(bytes)?, &"PLY input")
}

/// `source` names the input in the message of a file without vertices.
fn cloud_from_ply(
    ply: crate::io::ply::PlyData,
    source: &dyn std::fmt::Display,
) -> Result<PointCloud> {
    if ply.positions.is_empty() {
        return Err(Error::Empty(format!(
            "{source}: the PLY file has no vertices"
        )));
    }
    let mut cloud = PointCloud::from_points(&ply.positions)?;
    // An all-zero normal is "unknown" (see the module docs): drop the normals entirely.
    if let Some(n) = ply.normals.as_ref().filter(|n| !n.contains(&Vec3::zeros())) {
        cloud = cloud.with_normals(n)?;
    }
    for f in ply.vertex_properties {
        cloud = cloud.with_field(f.name, f.values)?;
    }
    Ok(cloud)
}

pub(super) fn read_xyz_points(path: &Path, _: &dyn Progress) -> Result<PointCloud> {
    read_points_text(path, TextFormat::Xyz)
}

pub(super) fn read_csv_points(path: &Path, _: &dyn Progress) -> Result<PointCloud> {
    read_points_text(path, TextFormat::Csv)
}

pub(super) fn read_pts_points(path: &Path, _: &dyn Progress) -> Result<PointCloud> {
    read_points_text(path, TextFormat::Pts)
}

/// Points with their normals and no curvature, as a point-cloud writer of
/// [`FORMATS`](super::formats::FORMATS) takes them.
#[derive(Debug, Clone, Copy)]
pub struct OrientedPoints<'a> {
    /// Positions, world units.
    pub points: &'a [Vec3],
    /// One per point; `0 0 0` marks a point whose normal is unknown (see the module docs).
    pub normals: Option<&'a [Vec3]>,
    /// One per point, written where the format has room for it (`.vtp`).
    pub quality: Option<&'a [Quality]>,
    /// Per-point fields, written where the format has room for them (`.ply`, `.vtp`).
    pub fields: &'a [ScalarField],
    /// 2 or 3; text formats write only the first two coordinates of a 2D cloud.
    pub dimension: u8,
}

/// Writes points with optional normals and extra fields, choosing the writer by extension
/// through [`FORMATS`](super::formats::FORMATS): `.ply` (binary little endian, normals as
/// `nx ny nz`, fields as double properties), `.vtp` (normals required), `.xyz`/`.csv` text (see
/// [`write_points_text`]; extra fields are not written to text), and XYZ text for any other
/// extension, as [`read_point_cloud`] reads it.
pub fn write_point_cloud(
    path: impl AsRef<Path>,
    points: &[Vec3],
    normals: Option<&[Vec3]>,
    fields: &[ScalarField],
    dimension: u8,
) -> Result<()> {
    let path = path.as_ref();
    let cloud = OrientedPoints {
        points,
        normals,
        quality: None,
        fields,
        dimension,
    };
    match format_for(path).ok().and_then(|f| f.writers.points) {
        Some(write) => write(path, &cloud, &VtkWriteOptions::default()),
        None => write_points_text(path, TextFormat::Xyz, points, normals, dimension),
    }
}

pub(super) fn write_ply_points(
    path: &Path,
    cloud: &OrientedPoints<'_>,
    _: &VtkWriteOptions,
) -> Result<()> {
    let data = crate::io::ply::PlyData {
        positions: cloud.points.to_vec(),
        normals: cloud.normals.map(<[Vec3]>::to_vec),
        faces: Vec::new(),
        vertex_properties: cloud.fields.to_vec(),
        triangulated_polygons: 0,
        comments: Vec::new(),
    };
    crate::io::ply::write_ply(path, &data, crate::io::ply::PlyFormat::BinaryLittleEndian)
}

pub(super) fn write_xyz_points(
    path: &Path,
    cloud: &OrientedPoints<'_>,
    _: &VtkWriteOptions,
) -> Result<()> {
    write_points_text(
        path,
        TextFormat::Xyz,
        cloud.points,
        cloud.normals,
        cloud.dimension,
    )
}

pub(super) fn write_csv_points(
    path: &Path,
    cloud: &OrientedPoints<'_>,
    _: &VtkWriteOptions,
) -> Result<()> {
    write_points_text(
        path,
        TextFormat::Csv,
        cloud.points,
        cloud.normals,
        cloud.dimension,
    )
}

/// A `.vtp` of normals, Quality and the fields, without curvature arrays (see
/// [`write_normals_poly_data`](super::vtk::write_normals_poly_data)). Normals are required:
/// the file exists to show them. Quality defaults to good for every point.
pub(super) fn write_vtp_points(
    path: &Path,
    cloud: &OrientedPoints<'_>,
    options: &VtkWriteOptions,
) -> Result<()> {
    let normals = cloud.normals.ok_or_else(|| {
        Error::InvalidInput(format!(
            "{}: a .vtp point cloud is written to show its normals, and none were given",
            path.display()
        ))
    })?;
    let n = cloud.points.len();
    // The curvature columns stay zero; the normals-only writer leaves them out.
    let mut field = CurvatureField::with_capacity(cloud.dimension, n, "point-cloud/normals");
    field.positions = cloud.points.to_vec();
    field.normals = normals.to_vec();
    field.mean = vec![0.0; n];
    field.gaussian = vec![0.0; n];
    field.principal_first = vec![0.0; n];
    field.principal_second = vec![0.0; n];
    field.quality = match cloud.quality {
        Some(q) => q.to_vec(),
        None => vec![Quality::default(); n],
    };
    field.extra = cloud.fields.to_vec();
    crate::io::vtk::write_normals_poly_data(path, &field, options)
}

/// Reads a point cloud from a text file in the given dialect, whatever its extension.
pub fn read_points_text(path: impl AsRef<Path>, format: TextFormat) -> Result<PointCloud> {
    let path = path.as_ref();
    let file = File::open(path).map_err(|e| Error::io(path, e))?;
    parse_points_text(BufReader::new(file), format)
}

/// Most extra (non-coordinate, non-normal) columns a text point cloud may have. Each becomes a
/// per-point field; a line of thousands of numbers is a matrix or a mis-split file, not a
/// cloud, and would otherwise be read as that many fields.
pub const MAX_EXTRA_COLUMNS: usize = 1024;

fn too_many_extra(n: usize) -> String {
    format!("{n} extra columns; at most {MAX_EXTRA_COLUMNS} are supported (is this a point cloud?)")
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Role {
    X,
    Y,
    Z,
    Nx,
    Ny,
    Nz,
    Extra(usize),
}

fn split(line: &str) -> impl Iterator<Item = &str> {
    line.split(|c: char| c == ',' || c == ';' || c.is_whitespace())
        .filter(|t| !t.is_empty())
}

fn is_comment(line: &str) -> bool {
    let t = line.trim_start();
    t.is_empty() || t.starts_with('#') || t.starts_with("//")
}

/// Parses a point cloud from text (see the module docs for the accepted layout).
pub fn parse_points_text(reader: impl BufRead, format: TextFormat) -> Result<PointCloud> {
    let fmt = format.name();
    let mut roles: Option<Vec<Role>> = None;
    let mut extra_names: Vec<String> = Vec::new();
    let mut positions = Vec::new();
    let mut normals = Vec::new();
    let mut extras: Vec<Vec<f64>> = Vec::new();
    let mut dimension = 3u8;
    let mut has_normals = false;
    let mut zero_normal = false;
    let mut first_data = true;
    let mut values = Vec::with_capacity(16);
    for (number, line) in reader.lines().enumerate() {
        let number = number + 1;
        let mut line =
            line.map_err(|e| Error::format_at(fmt, e.to_string(), format!("line {number}")))?;
        if number == 1 && line.starts_with('\u{feff}') {
            line.drain(..'\u{feff}'.len_utf8());
        }
        if is_comment(&line) {
            continue;
        }
        let at = || format!("line {number}");
        values.clear();
        let mut bad_token = None;
        for token in split(&line) {
            match token.parse::<f64>() {
                Ok(v) => values.push(v),
                Err(_) => {
                    bad_token = Some(token.to_string());
                    break;
                }
            }
        }
        if first_data {
            if format == TextFormat::Pts && values.len() == 1 && bad_token.is_none() {
                // The point count line of a PTS file.
                continue;
            }
            first_data = false;
            if let Some(_word) = &bad_token {
                // A header line: column names.
                let names: Vec<String> = split(&line).map(|t| t.to_ascii_lowercase()).collect();
                let (r, d, n, ex) =
                    header_roles(&names, &line).map_err(|m| Error::format_at(fmt, m, at()))?;
                roles = Some(r);
                dimension = d;
                has_normals = n;
                extra_names = ex;
                extras = vec![Vec::new(); extra_names.len()];
                continue;
            }
            let (r, d, n, ex) = positional_roles(values.len(), format)
                .map_err(|m| Error::format_at(fmt, m, at()))?;
            roles = Some(r);
            dimension = d;
            has_normals = n;
            extra_names = ex;
            extras = vec![Vec::new(); extra_names.len()];
        }
        if let Some(token) = bad_token {
            return Err(Error::format_at(
                fmt,
                format!("{} is not a number", quote(&token)),
                at(),
            ));
        }
        let Some(roles) = roles.as_ref() else {
            continue;
        };
        if values.len() != roles.len() {
            return Err(Error::format_at(
                fmt,
                format!("expected {} values, found {}", roles.len(), values.len()),
                at(),
            ));
        }
        if let Some(v) = values.iter().find(|v| !v.is_finite()) {
            return Err(Error::format_at(fmt, format!("non-finite value {v}"), at()));
        }
        let mut p = [0.0; 3];
        let mut nrm = [0.0; 3];
        for (role, &v) in roles.iter().zip(values.iter()) {
            match *role {
                Role::X => p[0] = v,
                Role::Y => p[1] = v,
                Role::Z => p[2] = v,
                Role::Nx => nrm[0] = v,
                Role::Ny => nrm[1] = v,
                Role::Nz => nrm[2] = v,
                Role::Extra(e) => extras[e].push(v),
            }
        }
        let d = usize::from(dimension);
        positions.extend_from_slice(&p[..d]);
        if has_normals {
            zero_normal |= nrm[..d].iter().all(|&c| c == 0.0);
            normals.extend_from_slice(&nrm[..d]);
        }
    }
    if positions.is_empty() {
        return Err(Error::Empty(format!("{fmt}: the file holds no points")));
    }
    let mut cloud = PointCloud::from_flat(dimension, positions)?;
    if has_normals && !zero_normal {
        cloud = cloud.with_normals_flat(normals)?;
    }
    for (name, values) in extra_names.into_iter().zip(extras) {
        cloud = cloud.with_field(name, values)?;
    }
    Ok(cloud)
}

type Layout = (Vec<Role>, u8, bool, Vec<String>);

/// The roles of the columns a header line names; `line` is quoted in errors.
fn header_roles(names: &[String], line: &str) -> std::result::Result<Layout, String> {
    let mut roles = Vec::with_capacity(names.len());
    let mut extra = Vec::new();
    let mut seen = std::collections::HashSet::new();
    for name in names {
        if !seen.insert(name.as_str()) {
            return Err(format!("header names column {} twice", quote(name)));
        }
        let role = match name.as_str() {
            "x" => Role::X,
            "y" => Role::Y,
            "z" => Role::Z,
            "nx" | "normal_x" => Role::Nx,
            "ny" | "normal_y" => Role::Ny,
            "nz" | "normal_z" => Role::Nz,
            other => {
                extra.push(other.to_string());
                Role::Extra(extra.len() - 1)
            }
        };
        if !matches!(role, Role::Extra(_)) && roles.contains(&role) {
            return Err(format!("header names column {} twice", quote(name)));
        }
        roles.push(role);
    }
    if extra.len() > MAX_EXTRA_COLUMNS {
        return Err(too_many_extra(extra.len()));
    }
    let has = |r: Role| roles.contains(&r);
    if !has(Role::X) || !has(Role::Y) {
        return Err(format!(
            "{} is neither numbers nor a header naming x and y columns (is this a point \
             cloud?)",
            quote(line.trim())
        ));
    }
    let dimension = if has(Role::Z) { 3 } else { 2 };
    let normal_parts = [Role::Nx, Role::Ny, Role::Nz][..usize::from(dimension)]
        .iter()
        .filter(|r| has(**r))
        .count();
    if normal_parts != 0 && normal_parts != usize::from(dimension) {
        return Err("header names only some normal components".into());
    }
    if dimension == 2 && has(Role::Nz) {
        return Err("header has nz but no z".into());
    }
    Ok((roles, dimension, normal_parts != 0, extra))
}

fn positional_roles(columns: usize, format: TextFormat) -> std::result::Result<Layout, String> {
    match columns {
        0 | 1 => Err(format!("expected at least 2 coordinates, found {columns}")),
        2 => Ok((vec![Role::X, Role::Y], 2, false, Vec::new())),
        _ => {
            let mut roles = vec![Role::X, Role::Y, Role::Z];
            let normals = format != TextFormat::Pts && columns >= 6;
            if normals {
                roles.extend([Role::Nx, Role::Ny, Role::Nz]);
            }
            if columns - roles.len() > MAX_EXTRA_COLUMNS {
                return Err(too_many_extra(columns - roles.len()));
            }
            let mut extra = Vec::new();
            for c in roles.len()..columns {
                let name = match (format, c) {
                    (TextFormat::Pts, 3) => "intensity".to_string(),
                    (TextFormat::Pts, 4) => "red".to_string(),
                    (TextFormat::Pts, 5) => "green".to_string(),
                    (TextFormat::Pts, 6) => "blue".to_string(),
                    _ => format!("column{c}"),
                };
                extra.push(name);
                roles.push(Role::Extra(extra.len() - 1));
            }
            Ok((roles, 3, normals, extra))
        }
    }
}

/// Writes points with optional normals as text: `x y z [nx ny nz]` (`x y [nx ny]` in 2D), one
/// point per line, in the given dialect whatever the extension: CSV gets a header line and
/// commas, XYZ (and PTS) a `#` comment header. Values are written with 17 significant digits, so
/// they read back exactly.
pub fn write_points_text(
    path: impl AsRef<Path>,
    format: TextFormat,
    points: &[Vec3],
    normals: Option<&[Vec3]>,
    dimension: u8,
) -> Result<()> {
    let path = path.as_ref();
    if let Some(n) = normals {
        if n.len() != points.len() {
            return Err(Error::InvalidInput(format!(
                "{} normals for {} points",
                n.len(),
                points.len()
            )));
        }
    }
    let csv = format == TextFormat::Csv;
    let sep = if csv { "," } else { " " };
    let d = if dimension == 2 { 2 } else { 3 };
    let mut names: Vec<&str> = ["x", "y", "z"][..d].to_vec();
    if normals.is_some() {
        names.extend(&["nx", "ny", "nz"][..d]);
    }
    super::atomic::write_streaming(path, |w| {
        if csv {
            writeln!(w, "{}", names.join(sep))?;
        } else {
            writeln!(w, "# {}", names.join(sep))?;
        }
        for (i, p) in points.iter().enumerate() {
            for c in 0..d {
                if c > 0 {
                    w.write_all(sep.as_bytes())?;
                }
                write!(w, "{:e}", p[c])?;
            }
            if let Some(n) = normals {
                for v in n[i].iter().take(d) {
                    write!(w, "{sep}{v:e}")?;
                }
            }
            w.write_all(b"\n")?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str, format: TextFormat) -> Result<PointCloud> {
        parse_points_text(text.as_bytes(), format)
    }

    #[test]
    fn header_less_layouts() {
        let c = parse("0 0 0\n1,2,3\n", TextFormat::Xyz).unwrap();
        assert_eq!((c.len(), c.dimension()), (2, 3));
        assert!(c.normals().is_none());
        let c = parse("# comment\n0 0 0 0 0 2\n1 1 1 1 0 0\n", TextFormat::Xyz).unwrap();
        assert_eq!(c.normals().unwrap()[0], Vec3::z());
        let c = parse("1 2\n3 4\n", TextFormat::Csv).unwrap();
        assert_eq!(c.dimension(), 2);
        let c = parse("2\n0 0 0 10 1 2 3\n1 1 1 20 4 5 6\n", TextFormat::Pts).unwrap();
        assert_eq!(c.field("intensity").unwrap(), [10.0, 20.0]);
        assert_eq!(c.field("blue").unwrap(), [3.0, 6.0]);
        let c = parse("0 0 0 7\n1 1 1 8\n", TextFormat::Xyz).unwrap();
        assert_eq!(c.field("column3").unwrap(), [7.0, 8.0]);
    }

    #[test]
    fn header_names_columns() {
        let c = parse("X,Y,Z,intensity,nx,ny,nz\n0,0,0,5,0,0,1\n", TextFormat::Csv).unwrap();
        assert_eq!(c.field("intensity").unwrap(), [5.0]);
        assert_eq!(c.normals().unwrap()[0], Vec3::z());
        let c = parse("y x\n1 2\n", TextFormat::Csv).unwrap();
        assert_eq!(c.position(0), Vec3::new(2.0, 1.0, 0.0));
        assert!(parse("x z\n1 2\n", TextFormat::Csv).is_err());
        assert!(parse("x y z nx\n1 2 3 4\n", TextFormat::Csv).is_err());
    }

    #[test]
    fn malformed_lines_name_their_line() {
        let err = parse("0 0 0\n1 1 1\n\n2 2\n", TextFormat::Xyz).unwrap_err();
        assert!(err.to_string().contains("line 4"), "{err}");
        assert!(
            err.to_string().contains("expected 3 values, found 2"),
            "{err}"
        );
        let err = parse("0 0 0\n1 abc 1\n", TextFormat::Xyz).unwrap_err();
        assert!(err.to_string().contains("line 2") && err.to_string().contains("abc"));
        let err = parse("0 0 0\n1 nan 1\n", TextFormat::Xyz).unwrap_err();
        assert!(err.to_string().contains("line 2"), "{err}");
        let err = parse("x y z\n", TextFormat::Csv).unwrap_err();
        assert!(matches!(err, Error::Empty(_)));
        let err = parse("\n# nothing\n", TextFormat::Xyz).unwrap_err();
        assert!(matches!(err, Error::Empty(_)));
        assert!(parse("5\n", TextFormat::Xyz).is_err());
    }

    #[test]
    fn excel_bom_is_ignored() {
        let c = parse("\u{feff}x,y,z\n0,0,0\n1,2,3\n", TextFormat::Csv).unwrap();
        assert_eq!(c.position(1), Vec3::new(1.0, 2.0, 3.0));
        let c = parse("\u{feff}1,2,3\n", TextFormat::Csv).unwrap();
        assert_eq!(c.position(0), Vec3::new(1.0, 2.0, 3.0));
    }

    #[test]
    fn extra_columns_are_capped_and_checked_in_linear_time() {
        let wide = vec!["1"; 6 + MAX_EXTRA_COLUMNS + 1].join(" ");
        let e = parse(&wide, TextFormat::Xyz).unwrap_err().to_string();
        assert!(e.contains("extra columns") && e.contains("line 1"), "{e}");
        let ok = vec!["1"; 6 + MAX_EXTRA_COLUMNS].join(" ");
        assert_eq!(
            parse(&ok, TextFormat::Xyz).unwrap().fields().len(),
            MAX_EXTRA_COLUMNS
        );
        let start = std::time::Instant::now();
        let huge = vec!["1"; 100_000].join(" ");
        assert!(parse(&huge, TextFormat::Xyz).is_err());
        assert!(start.elapsed().as_secs_f64() < 1.0);
        let names: Vec<String> = (0..MAX_EXTRA_COLUMNS + 1)
            .map(|i| format!("c{i}"))
            .collect();
        let e = parse(&format!("x y z {}\n", names.join(" ")), TextFormat::Csv).unwrap_err();
        assert!(e.to_string().contains("extra columns"), "{e}");
        let e = parse("x y z a b a\n0 0 0 1 2 3\n", TextFormat::Csv).unwrap_err();
        assert!(e.to_string().contains("`a` twice"), "{e}");
    }

    #[test]
    fn a_zero_normal_drops_the_normals_column() {
        let c = parse("0 0 0 0 0 1\n1 0 0 0 0 0\n", TextFormat::Xyz).unwrap();
        assert_eq!(c.len(), 2);
        assert!(c.normals().is_none());
    }
}
