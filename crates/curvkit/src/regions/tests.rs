use super::*;
use crate::adjacency::{GridFrame, GridSamples};
use crate::spatial::{NeighbourIndex, Neighbourhood};
use crate::surface::point_cloud::PointCloud;
use crate::{NoProgress, Quality};

/// A field over grid points `indices` (every value zero, every sample good).
fn grid_field(dimension: u8, indices: Vec<[i64; 3]>, spacing: f64) -> CurvatureField {
    let frame = GridFrame {
        origin: Vec3::new(1.0, 2.0, 3.0),
        spacing,
    };
    let positions = indices
        .iter()
        .map(|&[i, j, k]| frame.origin + Vec3::new(i as f64, j as f64, k as f64) * spacing)
        .collect();
    let mut field = with_positions(dimension, positions);
    field.adjacency = SampleAdjacency::Grid(GridSamples { frame, indices });
    field
}

fn with_positions(dimension: u8, positions: Vec<Vec3>) -> CurvatureField {
    let n = positions.len();
    CurvatureField {
        dimension,
        positions,
        normals: vec![Vec3::z(); n],
        mean: vec![0.0; n],
        gaussian: vec![0.0; n],
        principal_first: vec![0.0; n],
        principal_second: vec![0.0; n],
        quality: vec![Quality::GOOD; n],
        method: "test".into(),
        ..CurvatureField::default()
    }
}

fn set_curvature(field: &mut CurvatureField, i: usize, k1: f64, k2: f64) {
    field.principal_first[i] = k1;
    field.principal_second[i] = k2;
    field.mean[i] = (k1 + k2) / 2.0;
    field.gaussian[i] = k1 * k2;
}

fn flags_at(n: usize, at: &[usize]) -> Vec<bool> {
    let mut flags = vec![false; n];
    for &i in at {
        flags[i] = true;
    }
    flags
}

/// A row of grid points `(0..n, 0, 0)`.
fn row(n: i64) -> CurvatureField {
    grid_field(3, (0..n).map(|i| [i, 0, 0]).collect(), 1.0)
}

#[test]
fn grid_components_are_26_connected_and_numbered_by_smallest_sample() {
    // sample 0 alone far away, 1–2 touch at a corner (26-connected), 3 two cells from 2
    let field = grid_field(
        3,
        vec![[9, 9, 9], [0, 0, 0], [1, 1, 1], [3, 1, 1], [4, 2, 0]],
        1.0,
    );
    let found = find_regions(&field, &[true; 5], &RegionParams::default()).unwrap();
    assert_eq!(found.region_id, [1, 2, 2, 3, 3]);
    assert_eq!(found.regions.len(), 3);
    assert_eq!(found.regions[1].first_sample, 1);
    assert_eq!(found.regions[1].flagged, 2);
    assert_eq!(found.regions[2].members, 2);
    // in 2D the diagonal neighbour is an 8-neighbour; two apart is not
    let flat = grid_field(2, vec![[0, 0, 0], [1, 1, 0], [3, 1, 0]], 1.0);
    let found = find_regions(&flat, &[true; 3], &RegionParams::default()).unwrap();
    assert_eq!(found.region_id, [1, 1, 2]);
}

#[test]
fn small_components_are_dropped_and_invalid_samples_ignored() {
    let mut field = row(10);
    // flagged: 0–2 (three), 5 (one), 7–8 (two, but 8 is invalid)
    field.quality[8] = Quality::DEGENERATE;
    let flags = flags_at(10, &[0, 1, 2, 5, 7, 8]);
    let params = RegionParams {
        min_region: 2,
        ..Default::default()
    };
    let found = find_regions(&field, &flags, &params).unwrap();
    assert_eq!(found.region_id, [1, 1, 1, 0, 0, 0, 0, 0, 0, 0]);
    assert_eq!(
        found.summary.flagged_samples, 5,
        "the invalid sample is not counted"
    );
    assert_eq!(found.summary.region_flagged_samples, 3);
    let all = find_regions(&field, &flags, &RegionParams::default()).unwrap();
    assert_eq!(all.region_id, [1, 1, 1, 0, 0, 2, 0, 3, 0, 0]);
}

#[test]
fn margins_grow_regions_and_merge_those_that_touch() {
    let mut field = row(20);
    field.quality[16] = Quality::SMALL_GRADIENT;
    let flags = flags_at(20, &[2, 10]);
    let with_margin = |margin: f64| {
        let params = RegionParams {
            margin,
            ..Default::default()
        };
        find_regions(&field, &flags, &params).unwrap()
    };
    // 2 ± 3 = 0..=5, 10 ± 3 = 7..=13: 6 lies between them, two regions
    let apart = with_margin(3.0);
    let expected: Vec<u32> = (0..20)
        .map(|i| match i {
            0..=5 => 1,
            7..=13 => 2,
            _ => 0,
        })
        .collect();
    assert_eq!(apart.region_id, expected);
    assert_eq!((apart.regions[0].members, apart.regions[1].members), (6, 7));
    assert_eq!(apart.regions[1].flagged, 1);
    assert_eq!(
        apart.regions[0].lower[0],
        1.0 + 0.0 - 3.0,
        "grid point x = 1 + i, less M"
    );
    assert_eq!(apart.regions[1].upper[0], 1.0 + 13.0 + 3.0);
    // ± 4: 0..=6 and 6..=14 share sample 6 and merge; the invalid 16 is out of reach anyway
    let merged = with_margin(4.0);
    assert_eq!(merged.regions.len(), 1);
    assert_eq!(merged.regions[0].members, 15);
    assert_eq!(merged.regions[0].flagged, 2);
    // ± 7 would reach 17, but not through the invalid sample 16
    let blocked = with_margin(7.0);
    assert_eq!(blocked.region_id[16], 0);
    assert_eq!(blocked.region_id[17], 0);
    assert_eq!(blocked.region_id[15], 1);
}

#[test]
fn mesh_components_follow_edges() {
    // a 4 × 4 vertex grid of the plane split into triangles along one diagonal
    let n = 4;
    let positions: Vec<Vec3> = (0..n * n)
        .map(|v| Vec3::new((v % n) as f64, (v / n) as f64, 0.0))
        .collect();
    let mut triangles = Vec::new();
    for y in 0..n - 1 {
        for x in 0..n - 1 {
            let v = (y * n + x) as u32;
            let n = n as u32;
            triangles.push([v, v + 1, v + n + 1]);
            triangles.push([v, v + n + 1, v + n]);
        }
    }
    let mut field = with_positions(3, positions);
    field.adjacency = SampleAdjacency::Triangles(triangles.into());
    // 1 (1, 0) and 4 (0, 1) are on the diagonal no triangle has; 10 (2, 2) and 15 (3, 3)
    // share an edge
    let flags = flags_at(16, &[1, 4, 10, 15]);
    let found = find_regions(&field, &flags, &RegionParams::default()).unwrap();
    let ids: Vec<u32> = [1, 4, 10, 15].map(|i| found.region_id[i]).to_vec();
    assert_eq!(ids, [1, 2, 3, 3]);
    assert!(found.tiles.is_empty(), "tiles are for level sets");
    assert_eq!(found.index_space.source, IndexSource::SampleBounds);
    assert_eq!(found.index_space.origin, [0.0; 3]);
    assert_eq!(found.index_space.spacing, 1.0, "the median edge");
}

#[test]
fn point_cloud_components_follow_neighbour_lists() {
    // two clusters of points on a line, 1 apart within a cluster, 10 between
    let points: Vec<Vec3> = [0.0, 1.0, 2.0, 3.0, 13.0, 14.0, 15.0]
        .iter()
        .map(|&x| Vec3::new(x, 0.0, 0.0))
        .collect();
    let cloud = PointCloud::from_points(&points).unwrap();
    let lists = NeighbourIndex::build(&cloud)
        .unwrap()
        .query(&Neighbourhood::Nearest { k: 2 }, &NoProgress)
        .unwrap();
    let mut field = with_positions(3, points);
    field.adjacency = SampleAdjacency::Neighbours(lists);
    let found = find_regions(&field, &[true; 7], &RegionParams::default()).unwrap();
    assert_eq!(found.region_id, [1, 1, 1, 1, 2, 2, 2]);
    let flags = flags_at(7, &[0, 2, 5]);
    let found = find_regions(&field, &flags, &RegionParams::default()).unwrap();
    assert_eq!(found.region_id, [1, 0, 2, 0, 0, 3, 0], "1 is not flagged");
}

/// A 2D grid of `side²` points with pseudo-random flags and curvatures.
fn noisy_plane(side: i64, seed: u64) -> (CurvatureField, Vec<bool>) {
    let indices: Vec<[i64; 3]> = (0..side * side)
        .map(|v| [v % side - 7, v / side, 0])
        .collect();
    let mut field = grid_field(2, indices, 0.5);
    let mut state = seed;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let n = field.len();
    let mut flags = vec![false; n];
    for (i, flag) in flags.iter_mut().enumerate() {
        let r = next();
        *flag = r % 9 == 0;
        set_curvature(&mut field, i, (r % 1000) as f64 / 100.0, 0.0);
        if r % 97 == 0 {
            field.quality[i] = Quality::INCOMPLETE_STENCIL;
        }
    }
    (field, flags)
}

#[test]
fn output_does_not_depend_on_the_number_of_threads() {
    let (field, flags) = noisy_plane(150, 0x9e37_79b9_7f4a_7c15);
    for margin in [0.0, 1.2] {
        let params = RegionParams {
            margin,
            min_region: 2,
            ..Default::default()
        };
        let run = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| find_regions(&field, &flags, &params).unwrap())
        };
        let one = run(1);
        let three = run(3);
        assert!(one.regions.len() > 10 && !one.boxes.is_empty());
        assert_eq!(one, three, "margin {margin}");
    }
}

/// The invariants every set of boxes must meet: disjoint, efficient, small enough, and every
/// tag in exactly one box.
fn check_boxes(cells: &[[i64; 3]], boxes: &[IndexBox], efficiency: f64, max_size: u64) {
    for (a, bx) in boxes.iter().enumerate() {
        assert!(bx.size().iter().all(|&s| s <= max_size), "{bx:?} too large");
        let tagged = cells.iter().filter(|&&c| bx.contains(c)).count() as f64;
        assert!(tagged > 0.0);
        assert!(
            tagged / bx.volume() as f64 >= efficiency - 1e-9,
            "{bx:?}: efficiency {}",
            tagged / bx.volume() as f64
        );
        for other in &boxes[a + 1..] {
            assert!(!bx.intersects(other), "{bx:?} overlaps {other:?}");
        }
    }
    for &c in cells {
        assert_eq!(boxes.iter().filter(|b| b.contains(c)).count(), 1, "{c:?}");
    }
}

#[test]
fn two_separated_blobs_give_two_boxes() {
    let mut cells = Vec::new();
    for j in 0..4 {
        for i in 0..4 {
            cells.push([i, j, 0]);
            cells.push([i + 20, j + 3, 0]);
        }
    }
    let boxes = cluster_cells(&cells, 0.7, 64).unwrap();
    assert_eq!(
        boxes,
        [
            IndexBox {
                lower: [0, 0, 0],
                upper: [3, 3, 0]
            },
            IndexBox {
                lower: [20, 3, 0],
                upper: [23, 6, 0]
            }
        ]
    );
}

#[test]
fn an_l_shape_is_cut_at_its_corner() {
    // an L: a 12 × 3 bar along x and a 3 × 12 bar along y sharing the corner square
    let mut cells = Vec::new();
    for j in 0..12 {
        for i in 0..12 {
            if i < 3 || j < 3 {
                cells.push([i, j, 0]);
            }
        }
    }
    // 63 of 144 cells: inefficient as one box; the signature's inflection at 3 cuts it in two
    let boxes = cluster_cells(&cells, 0.7, 64).unwrap();
    assert_eq!(boxes.len(), 2, "{boxes:?}");
    check_boxes(&cells, &boxes, 0.7, 64);
    // a full square is one box unless it is too large
    let square: Vec<[i64; 3]> = (0..100).map(|v| [v % 10, v / 10, 0]).collect();
    assert_eq!(cluster_cells(&square, 1.0, 10).unwrap().len(), 1);
    let quarters = cluster_cells(&square, 1.0, 5).unwrap();
    assert_eq!(quarters.len(), 4);
    check_boxes(&square, &quarters, 1.0, 5);
}

#[test]
fn clustering_invariants_hold_on_random_tags() {
    let mut state = 0x2545_f491_4f6c_dd1d_u64;
    let mut next = |m: u64| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state % m) as i64
    };
    for round in 0..20 {
        let dims = if round % 2 == 0 { 2 } else { 3 };
        let mut cells = Vec::new();
        // a few blobs and a sprinkle of strays, one far away
        for _ in 0..4 {
            let c = [
                next(60) - 30,
                next(60) - 30,
                if dims == 3 { next(60) - 30 } else { 0 },
            ];
            let r = 1 + next(6);
            for _ in 0..200 {
                let mut p = c;
                for c in p.iter_mut().take(dims) {
                    *c += next(2 * r as u64 + 1) - r;
                }
                cells.push(p);
            }
        }
        cells.push([1_000_000, -5, 0]);
        let efficiency = [0.5, 0.7, 0.9][round % 3];
        let max_size = [4, 8, 16][(round / 3) % 3];
        let boxes = cluster_cells(&cells, efficiency, max_size).unwrap();
        check_boxes(&cells, &boxes, efficiency, max_size as u64);
    }
}

#[test]
fn boxes_are_aligned_refined_and_cover_every_flagged_cell() {
    let (field, flags) = noisy_plane(120, 7);
    for (margin, blocking_factor, ratio, max_box_size) in
        [(0.0, 8, 2, 64), (0.9, 4, 2, 16), (0.0, 12, 4, 24)]
    {
        let params = RegionParams {
            margin,
            boxes: BoxParams {
                efficiency: 0.7,
                max_box_size,
                blocking_factor,
                ratio,
            },
            ..Default::default()
        };
        let found = find_regions(&field, &flags, &params).unwrap();
        let space = &found.index_space;
        assert_eq!(space.dimension, 2);
        assert_eq!(space.refined_spacing, 0.5 / ratio as f64);
        // cell (0, 0) is centred on grid point (0, 0) at (1, 2)
        assert_eq!(space.origin, [0.75, 1.75, 3.0]);
        let bf = blocking_factor as i64;
        let boxes: Vec<IndexBox> = found
            .boxes
            .iter()
            .map(|b| {
                for a in 0..2 {
                    assert_eq!(b.lower[a].rem_euclid(bf), 0, "{b:?}");
                    assert_eq!((b.upper[a] + 1).rem_euclid(bf), 0, "{b:?}");
                    assert!(b.upper[a] - b.lower[a] < max_box_size as i64);
                    let h = space.refined_spacing;
                    let lo = space.origin[a] + b.lower[a] as f64 * h;
                    assert!((b.world_lower[a] - lo).abs() < 1e-12);
                    let hi = space.origin[a] + (b.upper[a] + 1) as f64 * h;
                    assert!((b.world_upper[a] - hi).abs() < 1e-12);
                }
                assert_eq!((b.lower[2], b.upper[2]), (0, 0));
                assert!(b.cluster_efficiency >= 0.7 - 1e-9);
                assert!(b.efficiency > 0.0 && b.efficiency <= 1.0);
                assert!(!b.regions.is_empty());
                IndexBox {
                    lower: b.lower,
                    upper: b.upper,
                }
            })
            .collect();
        for (a, bx) in boxes.iter().enumerate() {
            for other in &boxes[a + 1..] {
                assert!(!bx.intersects(other));
            }
        }
        // every flagged member's cell, refined, is in exactly one box holding its region
        let grid = field.adjacency.grid().unwrap();
        let r = ratio as i64;
        for (i, &flag) in flags.iter().enumerate() {
            let id = found.region_id[i];
            if id == 0 || !flag {
                continue;
            }
            let [x, y, _] = grid.indices[i];
            let cell = [x * r, y * r, 0];
            let holding: Vec<&RefinementBox> = found
                .boxes
                .iter()
                .filter(|b| boxes[b.id as usize].contains(cell))
                .collect();
            assert_eq!(holding.len(), 1, "sample {i}");
            assert!(holding[0].regions.contains(&id));
            assert!(holding[0].level >= found.regions[id as usize - 1].level);
        }
        let tagged: u64 = found.boxes.iter().map(|b| b.tagged_cells).sum();
        assert_eq!(tagged, found.summary.tagged_cells);
        if margin == 0.0 {
            let mut cells: Vec<[i64; 3]> = (0..field.len())
                .filter(|&i| found.region_id[i] != 0 && flags[i])
                .map(|i| grid.indices[i])
                .collect();
            cells.sort_unstable();
            cells.dedup();
            assert_eq!(tagged, cells.len() as u64);
        }
    }
}

#[test]
fn margin_dilates_the_tags_by_whole_cells() {
    // one flagged grid point; margin 1.5 cells → a 5 × 5 × 5 cube of tags
    let mut field = grid_field(3, vec![[0, 0, 0], [1, 0, 0]], 1.0);
    set_curvature(&mut field, 0, 1.0, 1.0);
    let params = RegionParams {
        margin: 1.5,
        boxes: BoxParams {
            blocking_factor: 2,
            ..Default::default()
        },
        ..Default::default()
    };
    let found = find_regions(&field, &[true, false], &params).unwrap();
    assert_eq!(found.summary.tagged_cells, 125);
    assert_eq!(
        found.regions[0].members, 2,
        "the neighbour is within the margin"
    );
    assert_eq!(found.boxes.len(), 1);
    let b = &found.boxes[0];
    // base cells −2..=2 are coarse cells (factor 1) −2..=2, refined −4..=5
    assert_eq!((b.lower, b.upper), ([-4; 3], [5; 3]));
    assert_eq!(b.tagged_cells, 125);
    assert_eq!(b.efficiency, 1.0);
}

#[test]
fn tiles_take_the_largest_level_of_their_regions() {
    // tile (0, 0, 0) holds samples of a level-1 and a level-3 region; tile (−1, 0, 0) one of
    // level 1; tile (1, 0, 0) holds only an unflagged sample
    let mut field = grid_field(
        3,
        vec![[-1, 0, 0], [0, 0, 0], [5, 5, 5], [6, 6, 6], [9, 0, 0]],
        1.0,
    );
    for i in 0..2 {
        set_curvature(&mut field, i, 0.5, 0.0); // Δx·N·κ = 2: level 1
    }
    set_curvature(&mut field, 2, 2.0, 0.0); // 8: level 3
    set_curvature(&mut field, 3, 2.0, 0.0);
    let flags = [true, true, true, true, false];
    let found = find_regions(&field, &flags, &RegionParams::default()).unwrap();
    assert_eq!(found.regions.len(), 2);
    assert_eq!(
        found.tiles,
        [
            TileRefinement {
                tile: [-1, 0, 0],
                levels: 1
            },
            TileRefinement {
                tile: [0, 0, 0],
                levels: 3
            },
        ]
    );
}

#[test]
fn statistics_give_the_spacing_and_level_that_resolve_each_region() {
    // four isolated grid points, Δx = 0.5, N = 4: Δx_new = 1/(4κ), level ceil(log2(2κ))
    let mut field = grid_field(3, vec![[0, 0, 0], [5, 0, 0], [10, 0, 0], [15, 0, 0]], 0.5);
    set_curvature(&mut field, 0, 1.0, -0.25); // Δx_new = 0.25, Δx/Δx_new = 2: level 1
    set_curvature(&mut field, 1, 0.0, -3.0); // max |κ| = 3: 1/12, ratio 6: level 3
    set_curvature(&mut field, 2, 0.2, 0.1); // 1.25 > Δx: level 0
    let found = find_regions(&field, &[true; 4], &RegionParams::default()).unwrap();
    let r = &found.regions;
    assert_eq!(r[0].max_abs_curvature, 1.0);
    assert_eq!(r[0].max_abs_mean, 0.375);
    assert_eq!(r[0].max_abs_gaussian, 0.25);
    assert_eq!(r[0].suggested_spacing, Some(0.25));
    assert_eq!(r[0].level, 1);
    assert_eq!(r[1].max_abs_curvature, 3.0);
    assert!((r[1].suggested_spacing.unwrap() - 1.0 / 12.0).abs() < 1e-15);
    assert_eq!(r[1].level, 3);
    assert_eq!(r[2].suggested_spacing, Some(1.25));
    assert_eq!(r[2].level, 0);
    assert_eq!(r[3].suggested_spacing, None, "flat: no suggestion");
    assert_eq!(r[3].level, 0);
    assert_eq!(found.summary.max_level, 3);
    assert_eq!(r[1].lower, [1.0 + 2.5, 2.0, 3.0]);
    // a base spacing of 2 asks for two more levels
    let params = RegionParams {
        base_spacing: Some(2.0),
        cells: 2.0,
        ..Default::default()
    };
    let found = find_regions(&field, &[true; 4], &params).unwrap();
    // 1/(2·1) = 0.5, 2/0.5 = 4: level 2
    assert_eq!(found.regions[0].suggested_spacing, Some(0.5));
    assert_eq!(found.regions[0].level, 2);
    assert_eq!(found.index_space.spacing, 0.5, "level sets keep their grid");
}

#[test]
fn parameters_and_inputs_are_checked() {
    let field = row(4);
    let flags = [true; 4];
    let expect = |params: RegionParams, name: &str| {
        let error = find_regions(&field, &flags, &params).unwrap_err();
        assert!(
            matches!(&error, Error::InvalidParameter { name: n, .. } if *n == name),
            "{error}"
        );
    };
    let boxes = |b: BoxParams| RegionParams {
        boxes: b,
        ..Default::default()
    };
    let d = BoxParams::default();
    for efficiency in [0.0, -1.0, 1.5, f64::NAN] {
        expect(boxes(BoxParams { efficiency, ..d }), "efficiency");
    }
    expect(boxes(BoxParams { ratio: 1, ..d }), "ratio");
    expect(
        boxes(BoxParams {
            ratio: 3,
            blocking_factor: 8,
            ..d
        }),
        "blocking_factor",
    );
    expect(
        boxes(BoxParams {
            blocking_factor: 0,
            ..d
        }),
        "blocking_factor",
    );
    for max_box_size in [0, 12, 4] {
        expect(boxes(BoxParams { max_box_size, ..d }), "max_box_size");
    }
    for margin in [-1.0, f64::INFINITY, f64::NAN] {
        expect(
            RegionParams {
                margin,
                ..Default::default()
            },
            "margin",
        );
    }
    expect(
        RegionParams {
            cells: 0.0,
            ..Default::default()
        },
        "cells",
    );
    expect(
        RegionParams {
            base_spacing: Some(-1.0),
            ..Default::default()
        },
        "base_spacing",
    );
    let p = RegionParams::default();
    let message = find_regions(&field, &[true; 3], &p)
        .unwrap_err()
        .to_string();
    assert!(message.contains("3 feature flags"), "{message}");
    let mut bare = field.clone();
    bare.adjacency = SampleAdjacency::None;
    let message = find_regions(&bare, &flags, &p).unwrap_err().to_string();
    assert!(message.contains("no adjacency"), "{message}");
    let mut short = field.clone();
    short.quality.pop();
    assert!(find_regions(&short, &flags, &p).is_err());
    assert!(cluster_cells(&[[0; 3]], 0.0, 4).is_err());
    assert!(cluster_cells(&[[0; 3]], 0.5, 0).is_err());
    // nothing flagged is no error
    let none = find_regions(&field, &[false; 4], &p).unwrap();
    assert!(none.regions.is_empty() && none.boxes.is_empty() && none.tiles.is_empty());
    assert_eq!(none.region_id, [0; 4]);
}

#[test]
fn extreme_grid_indices_are_an_error_not_an_overflow() {
    let field = grid_field(3, vec![[i64::MAX / 2, 0, 0]], 1.0);
    let error = find_regions(&field, &[true], &RegionParams::default()).unwrap_err();
    assert!(error.to_string().contains("overflow"), "{error}");
}
