//! curvkit reads ViennaLS's native `.lvst` level sets, written by viennals 5.10 itself in the
//! test setup (`tests/python/viennals_inputs.py`): a sphere (3D, infinite boundaries) and a
//! circle (2D, reflective in x). Only ViennaLS's defined points are active; the General Formula
//! on the `.lvst` agrees with curvkit on the same level set exported as a dense `.npy`, and with
//! ViennaLS's own `CalculateCurvatures`. On ViennaLS's default narrow band every sample whose
//! stencil leaves the band is flagged `INCOMPLETE_STENCIL`, never computed from background.

use std::collections::HashMap;
use std::path::Path;

use curvkit::curvature::level_set::{LevelSetParams, Sampling, estimate};
use curvkit::io::lvst::{Boundary, Lvst, LvstLevelSet, read_lvst};
use curvkit::io::npy::read_npy;
use curvkit::io::vtk_band::BandFile;
use curvkit::io::{LevelSetGrid, LevelSetReadOptions, SparseLevelSet, format_for, read_level_set};
use curvkit::surface::level_set::{IndexBox, SparseGrid};
use curvkit::{CurvatureField, NoProgress, Quality, Vec3};

mod grid_samples;
mod python_common;
use grid_samples::by_index;
use python_common::{python_modules_available, run_script, temp_dir};

/// ViennaLS's sampling and formula: active points (|φ| ≤ Δx/2), no offset correction.
fn params() -> LevelSetParams {
    LevelSetParams {
        correct_offset: false,
        sampling: Sampling::Band,
        ..LevelSetParams::default()
    }
}

fn json_numbers(json: &str, key: &str) -> Vec<f64> {
    let at = json.find(&format!("\"{key}\": ")).unwrap() + key.len() + 4;
    let rest = &json[at..];
    let text = match rest.strip_prefix('[') {
        Some(list) => &list[..list.find(']').unwrap()],
        None => &rest[..rest.find([',', '}']).unwrap()],
    };
    text.split(',').map(|s| s.trim().parse().unwrap()).collect()
}

/// The `.npy` export as curvkit's dense grid.
fn dense(dir: &Path, name: &str) -> LevelSetGrid {
    let json = std::fs::read_to_string(dir.join(format!("{name}.json"))).unwrap();
    let spacing = json_numbers(&json, "spacing")[0];
    let first = json_numbers(&json, "first_index");
    let origin = Vec3::new(first[0], first[1], first.get(2).copied().unwrap_or(0.0)) * spacing;
    let options = LevelSetReadOptions {
        npy_origin: origin,
        npy_spacing: Some(spacing),
        ..LevelSetReadOptions::default()
    };
    read_level_set(&dir.join(format!("{name}.npy")), &options).unwrap()
}

/// ViennaLS's H, K at its active points, by index.
fn viennals(dir: &Path, name: &str, dim: usize) -> HashMap<[i64; 3], (f64, f64)> {
    let rows = read_npy(&dir.join(format!("{name}_viennals.npy"))).unwrap();
    rows.values
        .chunks(dim + 2)
        .map(|r| {
            let index = [0, 1, 2].map(|a| if a < dim { r[a] as i64 } else { 0 });
            (index, (r[dim], r[dim + 1]))
        })
        .collect()
}

struct Agreement {
    samples: usize,
    /// Largest |H_lvst − H_npy| over samples valid in both.
    dense: f64,
    /// Largest |H_curvkit − H_ViennaLS|·Δx over ViennaLS's active points.
    viennals: f64,
    missing: usize,
}

fn compare<const D: usize>(
    grid: &SparseGrid<D>,
    dense: &CurvatureField,
    theirs: &HashMap<[i64; 3], (f64, f64)>,
    spacing: f64,
) -> Agreement {
    let field = estimate(grid, &params(), &NoProgress).unwrap();
    let (ours, reference) = (by_index(&field), by_index(dense));
    let mut agreement = Agreement {
        samples: ours.len(),
        dense: 0.0,
        viennals: 0.0,
        missing: 0,
    };
    for (index, &s) in &ours {
        let Some(&t) = reference.get(index) else {
            agreement.missing += 1;
            continue;
        };
        if field.quality[s].is_valid() && dense.quality[t].is_valid() {
            agreement.dense = agreement.dense.max((field.mean[s] - dense.mean[t]).abs());
        }
    }
    for (index, &(h, _)) in theirs {
        match ours.get(index) {
            Some(&s) if field.quality[s].is_valid() => {
                agreement.viennals = agreement.viennals.max((field.mean[s] - h).abs() * spacing);
            }
            _ => agreement.missing += 1,
        }
    }
    agreement
}

/// On the narrow band: every sample whose 19-point (9-point) stencil reaches a point that is not
/// active is flagged, and every flagged one does.
fn check_narrow_band<const D: usize>(level_set: &LvstLevelSet<D>, name: &str) {
    let grid = &level_set.grid;
    assert_eq!(grid.active_count(), level_set.defined_points, "{name}");
    let field = estimate(grid, &params(), &NoProgress).unwrap();
    let samples = field.adjacency.grid().unwrap();
    let mut flagged = 0;
    for (s, index) in samples.indices.iter().enumerate() {
        let mut complete = true;
        for offset in stencil(D) {
            let at = std::array::from_fn(|a| index[a] + offset[a]);
            complete &= grid.probe(at).is_some();
        }
        let incomplete = field.quality[s].contains(Quality::INCOMPLETE_STENCIL);
        assert_eq!(incomplete, !complete, "{name}: sample {index:?}");
        flagged += usize::from(incomplete);
    }
    println!(
        "{name}: width {}, {} defined points, {} samples, {flagged} flagged INCOMPLETE_STENCIL",
        level_set.width,
        level_set.defined_points,
        samples.indices.len()
    );
    assert!(flagged > 0, "{name}: the default band should be too narrow");
}

/// The offsets of the plane stencil: the centre, faces and edges.
fn stencil(dim: usize) -> Vec<[i64; 3]> {
    let range = |a: usize| if a < dim { -1..=1 } else { 0..=0 };
    let mut out = Vec::new();
    for k in range(2) {
        for j in range(1) {
            for i in range(0) {
                let o = [i, j, k];
                if o.iter().map(|v: &i64| v.abs()).sum::<i64>() <= 2 {
                    out.push(o);
                }
            }
        }
    }
    out
}

#[test]
fn lvst_level_sets_read_as_viennals_wrote_them() {
    if !python_modules_available("viennals, numpy", "viennals==5.10.0 numpy") {
        return;
    }
    let dir = temp_dir("viennals-lvst");
    run_script("viennals_inputs.py", &[dir.to_str().unwrap()]);
    let spacing = 0.25;

    let Lvst::D3(narrow) = read_lvst(&dir.join("sphere_narrow.lvst")).unwrap() else {
        panic!("sphere_narrow.lvst is not 3D");
    };
    assert_eq!(narrow.boundaries, [Boundary::Infinite; 3]);
    check_narrow_band(&narrow, "sphere_narrow");
    let Lvst::D3(sphere) = read_lvst(&dir.join("sphere.lvst")).unwrap() else {
        panic!("sphere.lvst is not 3D");
    };
    assert_eq!(sphere.width, 7);
    let LevelSetGrid::D3(dense_sphere) = dense(&dir, "sphere") else {
        panic!("sphere.npy is not 3D");
    };
    let reference = estimate(&dense_sphere, &params(), &NoProgress).unwrap();
    let a = compare(
        &sphere.grid,
        &reference,
        &viennals(&dir, "sphere", 3),
        spacing,
    );
    println!(
        "sphere: {} samples; |H(.lvst) − H(.npy)| ≤ {:.1e}; |H − H_ViennaLS|·Δx ≤ {:.1e}",
        a.samples, a.dense, a.viennals
    );
    assert_eq!(a.missing, 0);
    // the sparse grid stores f32: φ to 6·10⁻⁸ relative, H to about that over Δx
    assert!(
        a.dense < 1e-5,
        "sphere: .lvst and .npy differ by {}",
        a.dense
    );
    assert!(
        a.viennals < 1e-5,
        "sphere: curvkit and ViennaLS differ by {}",
        a.viennals
    );

    let Lvst::D2(narrow) = read_lvst(&dir.join("circle_narrow.lvst")).unwrap() else {
        panic!("circle_narrow.lvst is not 2D");
    };
    assert_eq!(
        narrow.boundaries,
        [Boundary::Reflective, Boundary::Infinite]
    );
    assert_eq!(narrow.index_bounds[0], (Some(-12), Some(12)));
    check_narrow_band(&narrow, "circle_narrow");
    let Lvst::D2(circle) = read_lvst(&dir.join("circle.lvst")).unwrap() else {
        panic!("circle.lvst is not 2D");
    };
    let LevelSetGrid::D2(dense_circle) = dense(&dir, "circle") else {
        panic!("circle.npy is not 2D");
    };
    let reference = estimate(&dense_circle, &params(), &NoProgress).unwrap();
    let a = compare(
        &circle.grid,
        &reference,
        &viennals(&dir, "circle", 2),
        spacing,
    );
    println!(
        "circle: {} samples; |κ(.lvst) − κ(.npy)| ≤ {:.1e}; |κ − H_ViennaLS|·Δx ≤ {:.1e}",
        a.samples, a.dense, a.viennals
    );
    assert_eq!(a.missing, 0);
    assert!(
        a.dense < 1e-5,
        "circle: .lvst and .npy differ by {}",
        a.dense
    );
    assert!(
        a.viennals < 1e-5,
        "circle: curvkit and ViennaLS differ by {}",
        a.viennals
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The band a VTK export lists, read through the format table as the command line reads it.
fn band_file(path: &Path) -> BandFile {
    let format = format_for(path).unwrap();
    assert!(format.holds_level_set(path), "{}", path.display());
    let read = format.band_reader(path).expect("a band reader");
    read(path).unwrap()
}

/// ViennaLS's VTK exports of the same level sets (`ToMesh` + `VTKWriter`, `.vtu` and
/// `VTK_LEGACY` `.vtk`) are the `.lvst`'s band: the same defined points and values (ViennaLS
/// writes them as Float32), the same curvature, and ViennaLS's own arrays beside it under the
/// `ViennaLS:` prefix, its MeanCurvatures equal to curvkit's H where ViennaLS's formula applies.
#[test]
fn viennals_vtk_exports_read_as_their_band() {
    if !python_modules_available("viennals, numpy", "viennals==5.10.0 numpy") {
        return;
    }
    let dir = temp_dir("viennals-vtk");
    run_script("viennals_inputs.py", &[dir.to_str().unwrap()]);
    let spacing = 0.25;
    for name in ["sphere", "circle"] {
        let lvst = read_lvst(&dir.join(format!("{name}.lvst"))).unwrap();
        let theirs = viennals(&dir, name, if name == "sphere" { 3 } else { 2 });
        // XML stores Float32 (7 digits), VTK_LEGACY prints 6
        for (ext, digits) in [("vtu", 6), ("vtk", 5)] {
            let label = format!("{name}.{ext}");
            let band = band_file(&dir.join(&label));
            let (field, active) = match (&lvst, &band.level_set) {
                (Lvst::D3(l), SparseLevelSet::D3(g)) => (
                    estimate(g, &params(), &NoProgress).unwrap(),
                    same_points(&l.grid, &l.domain, g, digits, &label),
                ),
                (Lvst::D2(l), SparseLevelSet::D2(g)) => (
                    estimate(g, &params(), &NoProgress).unwrap(),
                    same_points(&l.grid, &l.domain, g, digits, &label),
                ),
                _ => panic!("{label}: not the dimension of the .lvst"),
            };
            let mut field = field;
            band.fields.attach(&mut field);
            let column = |n: &str| {
                field
                    .extra
                    .iter()
                    .find(|c| c.name == n)
                    .unwrap_or_else(|| panic!("{label}: no {n}"))
            };
            let mean = column("ViennaLS:MeanCurvatures");
            let mut largest: f64 = 0.0;
            for (index, &s) in &by_index(&field) {
                if let Some(&(h, _)) = theirs.get(index) {
                    let tolerance = 10f64.powi(-digits) * h.abs().max(1.0);
                    assert!((mean.values[s] - h).abs() < tolerance, "{label}: {index:?}");
                    if field.quality[s].is_valid() {
                        largest = largest.max((field.mean[s] - h).abs() * spacing);
                    }
                }
            }
            println!("{label}: {active} points; |H − ViennaLS:MeanCurvatures|·Δx ≤ {largest:.1e}");
            assert!(largest < 10f64.powi(1 - digits), "{label}: {largest}");
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Asserts that the active points of `a` in `domain` (a `.lvst`'s, without its ghosts) are
/// those of `b`, with values equal to `digits` significant digits, and returns how many there
/// are.
fn same_points<const D: usize>(
    a: &SparseGrid<D>,
    domain: &IndexBox,
    b: &SparseGrid<D>,
    digits: i32,
    label: &str,
) -> usize {
    let own: Vec<_> = a
        .active_points()
        .filter(|(i, _)| domain.contains(i))
        .collect();
    assert_eq!(own.len(), b.active_count(), "{label}");
    assert_eq!(a.spacing(), b.spacing(), "{label}");
    let count = own.len();
    for (index, v) in own {
        let w = b
            .probe(index)
            .unwrap_or_else(|| panic!("{label}: {index:?} missing"));
        let tolerance = 10f64.powi(-digits) * v.abs().max(a.spacing());
        assert!((v - w).abs() <= tolerance, "{label}: {index:?} {v} {w}");
    }
    count
}

/// Level sets whose surface crosses reflective or periodic sides, as ViennaLS made and evaluated
/// them: a trench (a plane minus a box, reflective in x and y, touching both), a sphere through
/// the side of a domain reflective in x, and the same sphere in a domain periodic in x. Read with
/// the ghost points ViennaLS's stencils read beyond those sides (mirrored, wrapped) and sampled
/// in the domain only, curvkit gives ViennaLS's `CalculateCurvatures` at every one of its active
/// points, those on the sides included, and no sample beyond the domain.
#[test]
fn reflective_and_periodic_sides_read_the_ghosts_viennals_reads() {
    if !python_modules_available("viennals, numpy", "viennals==5.10.0 numpy") {
        return;
    }
    let dir = temp_dir("viennals-sides");
    run_script("viennals_inputs.py", &[dir.to_str().unwrap()]);
    let spacing = 0.25;
    let cases = [
        ("trench", [Boundary::Reflective, Boundary::Reflective]),
        ("mirror_sphere", [Boundary::Reflective, Boundary::Infinite]),
        ("periodic_sphere", [Boundary::Periodic, Boundary::Infinite]),
    ];
    for (name, sides) in cases {
        let Lvst::D3(ls) = read_lvst(&dir.join(format!("{name}.lvst"))).unwrap() else {
            panic!("{name}.lvst is not 3D");
        };
        assert_eq!(ls.boundaries[..2], sides, "{name}");
        assert!(ls.ghost_points > 0, "{name}: no ghost points");
        let in_domain = LevelSetParams {
            sample_box: ls.domain,
            ..params()
        };
        let field = estimate(&ls.grid, &in_domain, &NoProgress).unwrap();
        let everywhere = estimate(&ls.grid, &params(), &NoProgress).unwrap();
        assert!(
            everywhere.len() > field.len(),
            "{name}: the ghosts hold surface points, which must not be samples"
        );
        let ours = by_index(&field);
        assert!(ours.keys().all(|i| ls.domain.contains(i)), "{name}");
        let theirs = viennals(&dir, name, 3);
        let on_sides = |index: &[i64; 3]| {
            (0..2).any(|a| {
                let (lo, hi) = ls.index_bounds[a];
                lo.is_some_and(|l| index[a] <= l + 1) || hi.is_some_and(|h| index[a] >= h - 2)
            })
        };
        let (mut h_gap, mut k_gap, mut beside_sides): (f64, f64, usize) = (0.0, 0.0, 0);
        for (index, &(h, k)) in &theirs {
            let s = *ours
                .get(index)
                .unwrap_or_else(|| panic!("{name}: ViennaLS point {index:?} is no sample"));
            assert!(
                field.quality[s].is_valid(),
                "{name}: {index:?} flagged {:?}",
                field.quality[s]
            );
            beside_sides += usize::from(on_sides(index));
            h_gap = h_gap.max((field.mean[s] - h).abs() * spacing);
            k_gap = k_gap.max((field.gaussian[s] - k).abs() * spacing * spacing);
        }
        println!(
            "{name}: {} samples, {} ViennaLS points ({beside_sides} next to a reflective or \
             periodic side), {} ghost points; |H − H_ViennaLS|·Δx ≤ {h_gap:.1e}, \
             |K − K_ViennaLS|·Δx² ≤ {k_gap:.1e}",
            field.len(),
            theirs.len(),
            ls.ghost_points
        );
        assert_eq!(field.len(), theirs.len(), "{name}: the same active points");
        assert!(beside_sides > 0, "{name}: nothing next to the sides");
        assert!(h_gap < 1e-5, "{name}: H differs from ViennaLS's by {h_gap}");
        assert!(k_gap < 1e-5, "{name}: K differs from ViennaLS's by {k_gap}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
