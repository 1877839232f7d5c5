//! Point clouds in 2D and 3D: positions, optional normals and optional extra named fields.
//!
//! Positions are stored flat (`x y [z]` per point) so that readers can fill them without an
//! intermediate representation and 2D and 3D clouds share one type. Every constructor validates
//! its input once, so estimators can rely on a cloud being non-empty and finite.
//!
//! Duplicate points are **kept**: scanners and merged scans produce them and they carry no
//! error by themselves. Estimators cope with them (a neighbourhood made only of copies of one
//! point is flagged [`Quality::DEGENERATE`](crate::Quality::DEGENERATE), never a panic or a
//! NaN); [`PointCloud::deduplicated`] removes exact copies when a caller wants that.

use std::collections::HashMap;

use rayon::prelude::*;

use crate::{Error, Result, ScalarField, Vec3};

/// A set of points without connectivity, in 2D (curves, `dimension = 2`) or 3D (surfaces).
#[derive(Debug, Clone, PartialEq)]
pub struct PointCloud {
    dimension: u8,
    positions: Vec<f64>,
    normals: Option<Vec<f64>>,
    fields: Vec<ScalarField>,
    viewpoints: Option<Viewpoints>,
}

/// Where each point of a cloud was seen from: the scanner position of every scan a cloud
/// merges, and the scan of every point. A scanner sees the outside of what it scans, so a
/// normal turned toward the scanner that saw its point is oriented whatever the surface's shape
/// ([`Orientation::TowardScanners`](crate::curvature::point_cloud::Orientation::TowardScanners)),
/// where one viewpoint for a cloud merged from scans all around an object would turn half of
/// the normals inward. E57 scans carry their scanner position as their pose's translation
/// (ASTM E2807 §8.4.12, `pose`).
#[derive(Debug, Clone, PartialEq)]
pub struct Viewpoints {
    origins: Vec<Vec3>,
    scan_of_point: Vec<u32>,
}

impl Viewpoints {
    /// `origins[s]` is scan s's scanner position; `scan_of_point[i]` the scan of point i.
    ///
    /// Errors: no origins, a non-finite origin, a scan index without an origin.
    pub fn new(origins: Vec<Vec3>, scan_of_point: Vec<u32>) -> Result<Self> {
        if origins.is_empty() {
            return Err(Error::InvalidInput("viewpoints without any origin".into()));
        }
        check_finite(
            "viewpoint",
            3,
            &origins
                .iter()
                .flat_map(|o| [o.x, o.y, o.z])
                .collect::<Vec<_>>(),
        )?;
        if let Some(i) = scan_of_point
            .iter()
            .position(|&s| s as usize >= origins.len())
        {
            return Err(Error::InvalidInput(format!(
                "point {i} is of scan {}, but there are {} viewpoints",
                scan_of_point[i],
                origins.len()
            )));
        }
        Ok(Viewpoints {
            origins,
            scan_of_point,
        })
    }

    /// One viewpoint for every point of a cloud of `len` points.
    pub fn single(origin: Vec3, len: usize) -> Result<Self> {
        Self::new(vec![origin], vec![0; len])
    }

    /// The scanner positions, one per scan.
    pub fn origins(&self) -> &[Vec3] {
        &self.origins
    }

    /// The scan of every point.
    pub fn scan_of_point(&self) -> &[u32] {
        &self.scan_of_point
    }

    /// The position point `i` was seen from. Panics when `i` is out of range, like slice
    /// indexing.
    pub fn of_point(&self, i: usize) -> Vec3 {
        self.origins[self.scan_of_point[i] as usize]
    }
}

impl PointCloud {
    /// A cloud from flat coordinates, `dimension` (2 or 3) values per point.
    ///
    /// Errors: a dimension other than 2 or 3, a length that is not a multiple of it, no points,
    /// or a non-finite coordinate (the message names the first offending point).
    pub fn from_flat(dimension: u8, positions: Vec<f64>) -> Result<Self> {
        if dimension != 2 && dimension != 3 {
            return Err(Error::parameter(
                "dimension",
                format!("point clouds are 2D or 3D, got {dimension}"),
            ));
        }
        let dim = usize::from(dimension);
        if positions.len() % dim != 0 {
            return Err(Error::InvalidInput(format!(
                "{} coordinates do not make whole {dimension}D points",
                positions.len()
            )));
        }
        if positions.is_empty() {
            return Err(Error::Empty("the point cloud has no points".into()));
        }
        check_finite("position", dim, &positions)?;
        if positions.len() / dim > u32::MAX as usize {
            return Err(Error::InvalidInput(format!(
                "{} points exceed the supported maximum of {}",
                positions.len() / dim,
                u32::MAX
            )));
        }
        Ok(PointCloud {
            dimension,
            positions,
            normals: None,
            fields: Vec::new(),
            viewpoints: None,
        })
    }

    /// A 3D cloud from points.
    pub fn from_points(points: &[Vec3]) -> Result<Self> {
        let flat = points.iter().flat_map(|p| [p.x, p.y, p.z]).collect();
        Self::from_flat(3, flat)
    }

    /// A 2D cloud from points in the plane (`z` is ignored).
    pub fn from_points_2d(points: &[crate::Vec2]) -> Result<Self> {
        let flat = points.iter().flat_map(|p| [p.x, p.y]).collect();
        Self::from_flat(2, flat)
    }

    /// Attaches normals, flat, `dimension` values per point. They need not be unit length (they
    /// are normalised) but must be finite and non-zero.
    pub fn with_normals_flat(mut self, normals: Vec<f64>) -> Result<Self> {
        let dim = self.dim();
        if normals.len() != self.positions.len() {
            return Err(Error::InvalidInput(format!(
                "{} normal components for {} points of dimension {}",
                normals.len(),
                self.len(),
                self.dimension
            )));
        }
        check_finite("normal", dim, &normals)?;
        let mut normals = normals;
        for (i, n) in normals.chunks_exact_mut(dim).enumerate() {
            let norm = n.iter().map(|v| v * v).sum::<f64>().sqrt();
            if norm == 0.0 {
                return Err(Error::InvalidInput(format!("normal of point {i} is zero")));
            }
            n.iter_mut().for_each(|v| *v /= norm);
        }
        self.normals = Some(normals);
        Ok(self)
    }

    /// Attaches 3D normals (for a 2D cloud only `x` and `y` are used).
    pub fn with_normals(self, normals: &[Vec3]) -> Result<Self> {
        let dim = self.dim();
        let flat = normals
            .iter()
            .flat_map(|n| [n.x, n.y, n.z].into_iter().take(dim))
            .collect();
        self.with_normals_flat(flat)
    }

    /// Attaches an extra per-point scalar (intensity, colour channel, label…), kept through
    /// estimators and written beside the curvature.
    pub fn with_field(mut self, name: impl Into<String>, values: Vec<f64>) -> Result<Self> {
        let name = name.into();
        if values.len() != self.len() {
            return Err(Error::InvalidInput(format!(
                "field `{name}` has {} values for {} points",
                values.len(),
                self.len()
            )));
        }
        if self.fields.iter().any(|f| f.name == name) {
            return Err(Error::InvalidInput(format!("field `{name}` given twice")));
        }
        self.fields.push(ScalarField { name, values });
        Ok(self)
    }

    /// Attaches where each point was seen from (see [`Viewpoints`]); 3D clouds only.
    pub fn with_viewpoints(mut self, viewpoints: Viewpoints) -> Result<Self> {
        if viewpoints.scan_of_point.len() != self.len() {
            return Err(Error::InvalidInput(format!(
                "viewpoints for {} points given to a cloud of {}",
                viewpoints.scan_of_point.len(),
                self.len()
            )));
        }
        if self.dimension != 3 {
            return Err(Error::InvalidInput("viewpoints are for 3D clouds".into()));
        }
        self.viewpoints = Some(viewpoints);
        Ok(self)
    }

    /// Where each point was seen from, when the file said (E57 scans).
    pub fn viewpoints(&self) -> Option<&Viewpoints> {
        self.viewpoints.as_ref()
    }

    /// 2 or 3.
    pub fn dimension(&self) -> u8 {
        self.dimension
    }

    fn dim(&self) -> usize {
        usize::from(self.dimension)
    }

    /// Number of points (never zero).
    pub fn len(&self) -> usize {
        self.positions.len() / self.dim()
    }

    /// Always false: a cloud holds at least one point. Present for API symmetry.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// The flat coordinates, `dimension` values per point.
    pub fn positions_flat(&self) -> &[f64] {
        &self.positions
    }

    /// Point `i` as a 3D vector (`z = 0` in 2D). Panics when `i` is out of range, like slice
    /// indexing.
    pub fn position(&self, i: usize) -> Vec3 {
        let d = self.dim();
        let p = &self.positions[i * d..i * d + d];
        Vec3::new(p[0], p[1], if d == 3 { p[2] } else { 0.0 })
    }

    /// All points as 3D vectors (`z = 0` in 2D), converted in parallel (a large cloud's copy
    /// is a measurable part of its curvature pipeline).
    pub fn points(&self) -> Vec<Vec3> {
        let d = self.dim();
        self.positions
            .par_chunks_exact(d)
            .map(|p| Vec3::new(p[0], p[1], if d == 3 { p[2] } else { 0.0 }))
            .collect()
    }

    /// The unit normals given with the cloud, if any, flat.
    pub fn normals_flat(&self) -> Option<&[f64]> {
        self.normals.as_deref()
    }

    /// The unit normals given with the cloud as 3D vectors (`z = 0` in 2D).
    pub fn normals(&self) -> Option<Vec<Vec3>> {
        let d = self.dim();
        self.normals.as_ref().map(|n| {
            n.chunks_exact(d)
                .map(|c| Vec3::new(c[0], c[1], if d == 3 { c[2] } else { 0.0 }))
                .collect()
        })
    }

    /// The extra per-point fields.
    pub fn fields(&self) -> &[ScalarField] {
        &self.fields
    }

    /// The extra field called `name`.
    pub fn field(&self, name: &str) -> Option<&[f64]> {
        self.fields
            .iter()
            .find(|f| f.name == name)
            .map(|f| f.values.as_slice())
    }

    /// Axis-aligned bounds `(min, max)` (`z = 0` in 2D).
    pub fn bounds(&self) -> (Vec3, Vec3) {
        let mut lo = Vec3::repeat(f64::INFINITY);
        let mut hi = Vec3::repeat(f64::NEG_INFINITY);
        for i in 0..self.len() {
            let p = self.position(i);
            lo = lo.inf(&p);
            hi = hi.sup(&p);
        }
        (lo, hi)
    }

    /// A copy without exact duplicate positions (the first occurrence is kept, with its normal
    /// and field values), and for every original point the index of the point that represents
    /// it in the copy.
    pub fn deduplicated(&self) -> (PointCloud, Vec<usize>) {
        let d = self.dim();
        let mut first: HashMap<Vec<u64>, usize> = HashMap::with_capacity(self.len());
        let mut keep = Vec::with_capacity(self.len());
        let mut map = Vec::with_capacity(self.len());
        for (i, p) in self.positions.chunks_exact(d).enumerate() {
            // +0.0 and -0.0 are the same point.
            let key: Vec<u64> = p.iter().map(|v| (v + 0.0).to_bits()).collect();
            let next = keep.len();
            let idx = *first.entry(key).or_insert_with(|| {
                keep.push(i);
                next
            });
            map.push(idx);
        }
        let pick = |values: &[f64], width: usize| -> Vec<f64> {
            keep.iter()
                .flat_map(|&i| values[i * width..i * width + width].iter().copied())
                .collect()
        };
        let cloud = PointCloud {
            dimension: self.dimension,
            positions: pick(&self.positions, d),
            normals: self.normals.as_deref().map(|n| pick(n, d)),
            fields: self
                .fields
                .iter()
                .map(|f| ScalarField {
                    name: f.name.clone(),
                    values: pick(&f.values, 1),
                })
                .collect(),
            viewpoints: self.viewpoints.as_ref().map(|v| Viewpoints {
                origins: v.origins.clone(),
                scan_of_point: keep.iter().map(|&i| v.scan_of_point[i]).collect(),
            }),
        };
        (cloud, map)
    }
}

fn check_finite(what: &str, dim: usize, values: &[f64]) -> Result<()> {
    if let Some(pos) = values.iter().position(|v| !v.is_finite()) {
        return Err(Error::InvalidInput(format!(
            "{what} of point {} is not finite ({})",
            pos / dim,
            values[pos]
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validation_rejects_empty_nan_and_ragged_input() {
        assert!(matches!(
            PointCloud::from_flat(3, vec![]),
            Err(Error::Empty(_))
        ));
        let err = PointCloud::from_flat(3, vec![0.0, 1.0, 2.0, 3.0, f64::NAN, 5.0]).unwrap_err();
        assert!(err.to_string().contains("point 1"), "{err}");
        assert!(PointCloud::from_flat(3, vec![0.0; 4]).is_err());
        assert!(PointCloud::from_flat(4, vec![0.0; 4]).is_err());
        let cloud = PointCloud::from_flat(2, vec![0.0; 4]).unwrap();
        assert!(
            cloud
                .clone()
                .with_normals_flat(vec![1.0, 0.0, 0.0, 0.0])
                .is_err()
        );
        assert!(cloud.clone().with_field("a", vec![1.0]).is_err());
        let cloud = cloud.with_field("a", vec![1.0, 2.0]).unwrap();
        assert!(cloud.with_field("a", vec![1.0, 2.0]).is_err());
    }

    #[test]
    fn normals_are_normalised_and_2d_points_lift_to_z_zero() {
        let cloud = PointCloud::from_flat(2, vec![1.0, 2.0, 3.0, 4.0])
            .unwrap()
            .with_normals_flat(vec![3.0, 4.0, 0.0, -2.0])
            .unwrap();
        assert_eq!(cloud.len(), 2);
        assert_eq!(cloud.position(1), Vec3::new(3.0, 4.0, 0.0));
        let n = cloud.normals().unwrap();
        assert!((n[0] - Vec3::new(0.6, 0.8, 0.0)).norm() < 1e-15);
        assert_eq!(n[1], Vec3::new(0.0, -1.0, 0.0));
    }

    #[test]
    fn deduplication_keeps_first_occurrence_and_maps_every_point() {
        let cloud = PointCloud::from_flat(3, vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0, -0.0, 0.0, 0.0])
            .unwrap()
            .with_field("i", vec![10.0, 11.0, 12.0])
            .unwrap();
        let (dedup, map) = cloud.deduplicated();
        assert_eq!(dedup.len(), 2);
        assert_eq!(map, [0, 1, 0]);
        assert_eq!(dedup.field("i").unwrap(), [10.0, 11.0]);
    }
}
