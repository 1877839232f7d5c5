//! The normal-angle ("intuitive") detector of the source chapter's §3.5: a sample is a feature
//! when a neighbour's normal differs from its own by more than an angle. It needs no curvature,
//! but its answer depends on the neighbourhood and on the angle; it is the baseline the
//! curvature rules are measured against.

use rayon::prelude::*;

use super::features::{FeatureFlags, FeatureRule};
use super::no_valid_samples;
use crate::adjacency::GridSamples;
use crate::{CurvatureField, Error, Result, Vec3};

/// Parameters of [`normal_angle_features`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NormalAngleParams {
    /// The largest angle between neighbouring normals that is not a feature, in degrees, in
    /// (0, 180). Default 30°: a sphere is flagged only where its radius is below about two
    /// sample spacings, every edge sharper than 150° dihedral is.
    pub angle_degrees: f64,
    /// Level sets: the edge of the box of grid points compared, 3 (the 27-point box of the
    /// chapter's figure 3.9) or 5 (the larger box the chapter suggests where the zero level set
    /// sits badly). Default 3. Meshes compare the 1-ring, point clouds the k neighbours the
    /// estimator used.
    pub box_size: usize,
}

impl Default for NormalAngleParams {
    fn default() -> Self {
        NormalAngleParams {
            angle_degrees: 30.0,
            box_size: 3,
        }
    }
}

/// Flags every valid sample that has a valid neighbour whose normal makes an angle of more than
/// `angle_degrees` with its own. Neighbours: grid samples within the box around the sample's
/// grid index (level sets), the samples sharing an edge (meshes), the neighbour lists (points).
///
/// Errors: an angle outside (0°, 180°) or a box other than 3 or 5; a field without adjacency or
/// without valid samples.
pub fn normal_angle_features(
    field: &CurvatureField,
    params: &NormalAngleParams,
) -> Result<FeatureFlags> {
    let angle = params.angle_degrees;
    if !(angle > 0.0 && angle < 180.0) {
        return Err(Error::parameter(
            "angle",
            format!("must be strictly between 0° and 180°, got {angle}"),
        ));
    }
    if !matches!(params.box_size, 3 | 5) {
        return Err(Error::parameter(
            "box",
            format!("must be 3 or 5, got {}", params.box_size),
        ));
    }
    if field.valid_count() == 0 {
        return Err(no_valid_samples(field));
    }
    let cos_limit = angle.to_radians().cos();
    let valid = |i: usize| field.quality[i].is_valid() && field.normals[i] != Vec3::zeros();
    let differs =
        |i: usize, j: usize| valid(j) && field.normals[i].dot(&field.normals[j]) < cos_limit;
    let flags: Vec<bool> = if let Some(grid) = field.adjacency.grid() {
        let reach = (params.box_size / 2) as i64;
        let box_neighbours = BoxNeighbours::new(grid, reach, field.dimension);
        (0..field.len())
            .into_par_iter()
            .map(|i| valid(i) && box_neighbours.any(i, |j| differs(i, j)))
            .collect()
    } else {
        let graph = field.adjacency.graph(field.len()).ok_or_else(|| {
            Error::InvalidInput(
                "the normal-angle detector needs to know which samples neighbour each other, \
                 and this field has no adjacency"
                    .into(),
            )
        })?;
        (0..field.len())
            .into_par_iter()
            .map(|i| valid(i) && graph.of(i).iter().any(|&j| differs(i, j as usize)))
            .collect()
    };
    Ok(FeatureFlags::new(
        flags,
        FeatureRule::NormalAngle,
        angle,
        None,
    ))
}

/// The grid samples within a box of half-edge `reach` around each sample, found by binary
/// search in the indices sorted once.
struct BoxNeighbours<'a> {
    indices: &'a [[i64; 3]],
    sorted: Vec<([i64; 3], u32)>,
    offsets: Vec<[i64; 3]>,
}

impl<'a> BoxNeighbours<'a> {
    fn new(grid: &'a GridSamples, reach: i64, dimension: u8) -> Self {
        let mut sorted: Vec<([i64; 3], u32)> = grid
            .indices
            .par_iter()
            .enumerate()
            .map(|(i, &ijk)| (ijk, i as u32))
            .collect();
        sorted.par_sort_unstable();
        let z_reach = if dimension == 2 { 0 } else { reach };
        let offsets = (-z_reach..=z_reach)
            .flat_map(|dz| {
                (-reach..=reach).flat_map(move |dy| (-reach..=reach).map(move |dx| [dx, dy, dz]))
            })
            .filter(|&d| d != [0, 0, 0])
            .collect();
        BoxNeighbours {
            indices: &grid.indices,
            sorted,
            offsets,
        }
    }

    /// Whether `test` holds for a sample in the box around sample `i`.
    fn any(&self, i: usize, mut test: impl FnMut(usize) -> bool) -> bool {
        let Some(&[x, y, z]) = self.indices.get(i) else {
            return false;
        };
        self.offsets.iter().any(|&[dx, dy, dz]| {
            let (Some(a), Some(b), Some(c)) =
                (x.checked_add(dx), y.checked_add(dy), z.checked_add(dz))
            else {
                return false;
            };
            self.sorted
                .binary_search_by(|(ijk, _)| ijk.cmp(&[a, b, c]))
                .is_ok_and(|at| test(self.sorted[at].1 as usize))
        })
    }
}
