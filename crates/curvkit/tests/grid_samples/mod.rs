//! Matching the samples of level-set curvature fields by grid point, for tests that compare one
//! level set read from two files (a band and its dense export, ViennaLS's values, OpenVDB's).

use std::collections::HashMap;

use curvkit::CurvatureField;

/// The samples of a field by their global grid index (the field's grid indices shifted by its
/// origin in spacings, so fields over different grid windows line up).
pub fn by_index(field: &CurvatureField) -> HashMap<[i64; 3], usize> {
    let samples = field.adjacency.grid().expect("grid samples");
    let offset = samples.frame.origin / samples.frame.spacing;
    let shift = [offset.x, offset.y, offset.z].map(|o| o.round() as i64);
    samples
        .indices
        .iter()
        .enumerate()
        .map(|(s, i)| ([0, 1, 2].map(|a| i[a] + shift[a]), s))
        .collect()
}
