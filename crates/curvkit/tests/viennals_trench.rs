//! curvkit's curvature feature flags on level sets against ViennaLS's `DetectFeatures`, on
//! trenches that ViennaLS 5.10 built and evaluated itself (`tests/data/viennals/README.md`
//! says how; `scripts/viennals/make_trenches.py` made them).
//!
//! ViennaLS flags an active point (|φ| ≤ ½ in grid units) when |H| > T or |K| > T², with its
//! default T = 1 in world units and the General Formula on the 19-point stencil, without
//! carrying the curvature to the zero level set. curvkit does the same with
//! `correct_offset: false`, `Sampling::Band` and `Threshold::Absolute(1.0)`; this test
//! compares, over ViennaLS's active points, the sample sets, the mean and Gaussian curvatures
//! and the flags.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use curvkit::classify::{FeatureParams, Threshold, curvature_features, feature_strength};
use curvkit::curvature::level_set::{LevelSetParams, Sampling, estimate};
use curvkit::io::npy::read_npy;
use curvkit::io::{LevelSetGrid, LevelSetReadOptions, read_level_set};
use curvkit::shapes::FeatureShape;
use curvkit::surface::level_set::DenseGrid3;
use curvkit::{NoProgress, Vec3};

use curvkit::validate::{Score, score};

/// ViennaLS's default `DetectFeatures` threshold (world units).
const THRESHOLD: f64 = 1.0;
/// The sampling rule that reproduces ViennaLS's active points.
const SAMPLING: Sampling = Sampling::Band;
/// Mirrored grid points the exporter adds beyond each reflective x, y boundary.
const PAD: i64 = 2;

const CASES: [&str; 5] = [
    "trench_dx025",
    "trench_deposited_dx025",
    "trench_dx010",
    "trench_deposited_dx010",
    "trench_deposited_thick_dx010",
];

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/viennals")
        .join(name)
}

/// The numbers following `"key":` in the exporter's JSON (one, or a `[..]` list).
fn json_numbers(json: &str, key: &str) -> Vec<f64> {
    let at = json
        .find(&format!("\"{key}\":"))
        .unwrap_or_else(|| panic!("no {key}"));
    let rest = json[at + key.len() + 3..].trim_start();
    let text = match rest.strip_prefix('[') {
        Some(list) => &list[..list.find(']').unwrap()],
        None => &rest[..rest.find([',', '\n', '}']).unwrap()],
    };
    text.split(',')
        .map(|s| s.trim().parse::<f64>().unwrap())
        .collect()
}

/// The rows of a 2D `.npy` array.
fn rows(name: &str, columns: usize) -> Vec<Vec<f64>> {
    let array = read_npy(&data(name)).unwrap();
    assert_eq!(array.shape.len(), 2);
    assert_eq!(array.shape[1], columns);
    assert!(!array.fortran_order);
    array.values.chunks(columns).map(<[f64]>::to_vec).collect()
}

struct Comparison {
    viennals_active: usize,
    curvkit_samples: usize,
    only_viennals: usize,
    only_curvkit: usize,
    invalid_curvkit: usize,
    max_mean_error: f64,
    max_gaussian_error: f64,
    viennals_flagged: usize,
    curvkit_flagged: usize,
    both_flagged: usize,
    jaccard: f64,
    /// The smallest `|max(|H|, √|K|) − T|` over the compared points: how near a tie the
    /// closest call was.
    margin: f64,
}

impl Comparison {
    fn print(&self, name: &str) {
        eprintln!(
            "{name:>24}: active {} (curvkit {}, only ViennaLS {}, only curvkit {}, invalid {}), \
             max rel. error H {:.1e} K {:.1e}, flagged ViennaLS {} curvkit {} both {}, \
             Jaccard {:.4}, margin to threshold {:.2e}",
            self.viennals_active,
            self.curvkit_samples,
            self.only_viennals,
            self.only_curvkit,
            self.invalid_curvkit,
            self.max_mean_error,
            self.max_gaussian_error,
            self.viennals_flagged,
            self.curvkit_flagged,
            self.both_flagged,
            self.jaccard,
            self.margin,
        );
    }
}

/// The dense grid ViennaLS exported as `name`, with its JSON description and the read options.
fn grid_of(name: &str) -> (DenseGrid3, String, LevelSetReadOptions) {
    let json = std::fs::read_to_string(data(&format!("{name}.json"))).unwrap();
    let origin = json_numbers(&json, "origin");
    let spacing = json_numbers(&json, "spacing")[0];
    let shape = json_numbers(&json, "shape");
    let options = LevelSetReadOptions {
        npy_origin: Vec3::new(origin[0], origin[1], origin[2]),
        npy_spacing: Some(spacing),
        ..Default::default()
    };
    let LevelSetGrid::D3(grid) = read_level_set(&data(&format!("{name}.npy")), &options).unwrap()
    else {
        panic!("{name}: not a 3D level set");
    };
    assert_eq!(
        grid.dims().map(|n| n as f64).to_vec(),
        shape,
        "{name}: dims"
    );
    (grid, json, options)
}

fn compare(name: &str, threshold: f64, sampling: Sampling) -> Comparison {
    let (grid, _, options) = grid_of(name);
    let spacing = grid.spacing();
    let params = LevelSetParams {
        correct_offset: false,
        sampling,
        ..Default::default()
    };
    let field = estimate(&grid, &params, &NoProgress).unwrap();
    let flags = curvature_features(
        &field,
        &FeatureParams {
            threshold: Threshold::Absolute(threshold),
            gaussian_test: true,
            spacing: None,
        },
    )
    .unwrap();
    let samples = field.adjacency.grid().unwrap();
    assert!((samples.frame.spacing - spacing).abs() < 1e-15);
    assert!((samples.frame.origin - options.npy_origin).norm() < 1e-12);

    // curvkit's samples inside ViennaLS's domain (the mirrored padding is not ViennaLS's)
    let dims = grid.dims();
    let in_domain =
        |p: &[i64; 3]| (0..2).all(|a| p[a] >= PAD && p[a] < dims[a] as i64 - PAD) && p[2] >= 0;
    let curvkit: HashMap<[i64; 3], usize> = samples
        .indices
        .iter()
        .enumerate()
        .filter(|(_, p)| in_domain(p))
        .map(|(i, p)| (*p, i))
        .collect();

    let features = rows(&format!("{name}_features.npy"), 4);
    let curvatures = rows(&format!("{name}_curvatures.npy"), 2);
    assert_eq!(features.len(), curvatures.len());
    let viennals: HashMap<[i64; 3], (bool, f64, f64)> = features
        .iter()
        .zip(&curvatures)
        .map(|(f, c)| {
            let index = [f[0] as i64, f[1] as i64, f[2] as i64];
            assert!(
                in_domain(&index),
                "{name}: ViennaLS point {index:?} outside"
            );
            (index, (f[3] == 1.0, c[0], c[1]))
        })
        .collect();
    assert_eq!(viennals.len(), features.len(), "{name}: repeated indices");

    let only_viennals = viennals
        .keys()
        .filter(|p| !curvkit.contains_key(*p))
        .count();
    let only_curvkit = curvkit
        .keys()
        .filter(|p| !viennals.contains_key(*p))
        .count();

    // curvatures where both have the point; the error relative to max(|value|, 1/Δx), the
    // curvature scale of the grid, so that rounding noise around a flat zero counts as such
    let (mut max_mean_error, mut max_gaussian_error, mut invalid_curvkit) = (0.0f64, 0.0f64, 0);
    let (mut viennals_flagged, mut curvkit_flagged, mut both_flagged) = (0, 0, 0);
    let mut margin = f64::INFINITY;
    for (p, &(v_flag, v_mean, v_gauss)) in &viennals {
        let c = curvkit.get(p).copied();
        let c_flag = c.is_some_and(|i| flags.flags[i]);
        viennals_flagged += usize::from(v_flag);
        curvkit_flagged += usize::from(c_flag);
        both_flagged += usize::from(v_flag && c_flag);
        let Some(i) = c else { continue };
        if !field.quality[i].is_valid() {
            invalid_curvkit += 1;
            continue;
        }
        margin = margin.min((feature_strength(&field, i, true) - threshold).abs());
        let mean_scale = v_mean.abs().max(1.0 / spacing);
        let gauss_scale = v_gauss.abs().max(1.0 / (spacing * spacing));
        max_mean_error = max_mean_error.max((field.mean[i] - v_mean).abs() / mean_scale);
        max_gaussian_error =
            max_gaussian_error.max((field.gaussian[i] - v_gauss).abs() / gauss_scale);
    }
    let union = viennals_flagged + curvkit_flagged - both_flagged;
    Comparison {
        viennals_active: viennals.len(),
        curvkit_samples: curvkit.len(),
        only_viennals,
        only_curvkit,
        invalid_curvkit,
        max_mean_error,
        max_gaussian_error,
        viennals_flagged,
        curvkit_flagged,
        both_flagged,
        jaccard: if union == 0 {
            1.0
        } else {
            both_flagged as f64 / union as f64
        },
        margin,
    }
}

#[test]
fn flags_match_viennals_detect_features() {
    for name in CASES {
        let c = compare(name, THRESHOLD, SAMPLING);
        c.print(name);
        assert_eq!(
            c.only_viennals, 0,
            "{name}: ViennaLS active points curvkit lacks"
        );
        assert_eq!(c.only_curvkit, 0, "{name}: curvkit samples ViennaLS lacks");
        assert_eq!(c.invalid_curvkit, 0, "{name}: invalid curvkit samples");
        assert!(c.max_mean_error < 1e-9, "{name}: mean curvature differs");
        assert!(
            c.max_gaussian_error < 1e-9,
            "{name}: Gaussian curvature differs"
        );
        assert!(c.viennals_flagged > 0, "{name}: nothing to compare");
        assert!(c.jaccard >= 0.95, "{name}: Jaccard {}", c.jaccard);
    }
}

/// The comparison has teeth: twice the threshold, or the crossing rule instead of ViennaLS's
/// band, fails it — though not on every case. On the sharp trenches every curvature is 0 or
/// at least 2 (of order 1/Δx), so T = 1 and T = 2 flag nearly the same points; and where the
/// walls lie on grid planes, the crossing rule picks the same layer as the band. The deposited
/// trenches separate the thresholds, the thick deposit (a rim rounded over several cells, with
/// oblique normals) the sampling rules.
#[test]
fn comparison_detects_wrong_threshold_and_sampling() {
    for name in CASES {
        let doubled = compare(name, 2.0 * THRESHOLD, SAMPLING);
        doubled.print(&format!("{name} (T = 2)"));
        if name.contains("deposited") {
            assert!(doubled.jaccard < 0.95, "{name}: T = 2 passes");
        }
        let crossing = compare(name, THRESHOLD, Sampling::Crossing);
        crossing.print(&format!("{name} (crossing)"));
        if name.contains("thick") {
            assert!(
                crossing.only_viennals + crossing.only_curvkit > 0,
                "{name}: the crossing rule gives ViennaLS's active set"
            );
        }
    }
}

/// The default detection — curvkit's own sampling, offset correction and resolution rule — on a
/// trench another tool wrote: ViennaLS's box-subtracted pit, whose band comes from its
/// Manhattan-style expansion rather than a true distance. Precision and recall against the
/// pit's twelve edges (those of the box `|x| ≤ w/2, |y| ≤ l/2, −d ≤ z ≤ 0`), as in
/// `tests/detection.rs`: recall over the valid samples within 1 Δx of an edge, precision
/// counting a flag within 3 Δx as right.
#[test]
fn default_detection_finds_the_edges_of_a_viennals_trench() {
    for name in ["trench_dx025", "trench_dx010"] {
        let (grid, json, _) = grid_of(name);
        let h = grid.spacing();
        let [w, l, d] = ["width", "length", "depth"].map(|key| json_numbers(&json, key)[0]);
        let pit = FeatureShape::sharp_box(Vec3::new(w / 2.0, l / 2.0, d / 2.0)).unwrap();
        let centre = Vec3::new(0.0, 0.0, -d / 2.0);
        let field = estimate(&grid, &LevelSetParams::default(), &NoProgress).unwrap();
        let flags = curvature_features(&field, &FeatureParams::default()).unwrap();
        let Score {
            precision, recall, ..
        } = score(&field, &flags.flags, h, |p| {
            pit.feature_distance(p - centre)
        })
        .expect("samples near the pit's edges");
        eprintln!(
            "{name}: precision {precision:.3}, recall {recall:.3} ({} flagged)",
            flags.flagged
        );
        assert!(
            precision >= 0.9 && recall >= 0.9,
            "{name}: P {precision}, R {recall}"
        );
    }
}
