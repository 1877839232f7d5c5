//! What to try when a run ends with no valid sample: a run that exits 0 with nothing usable
//! must say why and how to get something.

use curvkit::{CurvatureField, Quality, Vec3};

use super::{CurvatureArgs, InputKind};

/// Points whose k-th neighbour distance is measured for the radius hint: enough for a stable
/// median, few enough that the brute-force distances stay well under a second for 10⁶ points.
const PROBES: usize = 64;

/// A hint for `field` when none of its samples is valid, `None` otherwise.
pub fn no_valid_samples(
    args: &CurvatureArgs,
    kind: InputKind,
    field: &CurvatureField,
) -> Option<String> {
    if field.is_empty() || field.quality.iter().any(|q| q.is_valid()) {
        return None;
    }
    let k = args.point_cloud.k.unwrap_or(20);
    match (kind, args.point_cloud.radius) {
        (InputKind::PointCloud(_), Some(radius)) => {
            let suggested = radius_for_neighbours(&field.positions, k);
            Some(match suggested {
                Some(r) => format!(
                    "no valid samples: --radius {radius} holds too few neighbours for the fit; \
                     --radius {} would hold about {k} (estimated on {} points), or use -k {k}",
                    round_up(r),
                    PROBES.min(field.len())
                ),
                None => format!("no valid samples: --radius {radius} holds too few neighbours"),
            })
        }
        _ => {
            let (bit, most) = Quality::NAMES
                .iter()
                .max_by_key(|(bit, _)| field.quality.iter().filter(|q| q.contains(*bit)).count())
                .map_or((Quality::empty(), ""), |&(bit, name)| (bit, name));
            let band_too_narrow =
                matches!(kind, InputKind::LevelSet(_)) && bit == Quality::INCOMPLETE_STENCIL;
            Some(if band_too_narrow {
                format!(
                    "no valid samples; most are flagged {most}: the file's narrow band is thinner \
                     than the stencil; widen it first with `curvkit reinit {} -o wide.vtu`",
                    args.input.display()
                )
            } else {
                format!(
                    "no valid samples; most are flagged {most} (see the Quality bits in --help)"
                )
            })
        }
    }
}

/// The median over [`PROBES`] evenly spread points of the distance to their k-th nearest point
/// (the point itself counted, as `-k` counts it): a radius that holds about k neighbours.
fn radius_for_neighbours(points: &[Vec3], k: usize) -> Option<f64> {
    if points.len() < 2 {
        return None;
    }
    let k = k.clamp(2, points.len());
    let step = (points.len() / PROBES).max(1);
    let mut radii: Vec<f64> = points
        .iter()
        .step_by(step)
        .take(PROBES)
        .map(|p| {
            let mut distances: Vec<f64> = points.iter().map(|q| (q - p).norm()).collect();
            let (_, kth, _) = distances.select_nth_unstable_by(k - 1, f64::total_cmp);
            *kth
        })
        .collect();
    radii.sort_unstable_by(f64::total_cmp);
    let median = radii[radii.len() / 2];
    (median.is_finite() && median > 0.0).then_some(median)
}

/// `r` rounded up to two significant digits, so the suggestion reads cleanly and still holds k.
fn round_up(r: f64) -> String {
    let scale = 10f64.powi(r.log10().floor() as i32 - 1);
    let rounded = (r / scale).ceil() * scale;
    // through two-digit scientific text, which drops the product's last-bit noise
    let clean: f64 = format!("{rounded:.1e}").parse().unwrap_or(rounded);
    crate::summary::short(clean)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_radius_of_a_unit_grid_holds_its_neighbours() {
        let points: Vec<Vec3> = (0..400)
            .map(|i| Vec3::new((i % 20) as f64, (i / 20) as f64, 0.0))
            .collect();
        // the point, its 4 edge neighbours at 1: the 5th nearest is at distance 1
        assert_eq!(radius_for_neighbours(&points, 5), Some(1.0));
        assert_eq!(round_up(0.01234), "0.013");
        assert_eq!(round_up(1.0), "1");
    }
}
