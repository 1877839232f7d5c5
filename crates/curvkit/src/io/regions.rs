//! Refinement regions as JSON (`curvkit-regions/1`): the regions, boxes, tiles and totals of
//! [`Regions`], in the schema `docs/regions.schema.json` defines and `docs/regions.md`
//! explains. The per-sample region numbers are not in the file (they belong with the samples,
//! as point data).

use std::path::Path;

use serde::Serialize;

use crate::regions::{IndexSource, Regions};
use crate::{Error, Result};

/// The value of the file's `"schema"` key: the format's name and major version. A reader should
/// refuse a file whose schema it does not know.
pub const REGIONS_SCHEMA: &str = "curvkit-regions/1";

#[derive(Serialize)]
struct Document<'a> {
    schema: &'static str,
    dimension: u8,
    parameters: Parameters,
    base: Base,
    regions: Vec<Region>,
    boxes: Vec<Box<'a>>,
    tiles: Tiles,
    summary: Summary,
}

#[derive(Serialize)]
struct Parameters {
    min_region: usize,
    margin: f64,
    cells: f64,
    base_spacing: Option<f64>,
    efficiency: f64,
    max_box_size: u32,
    blocking_factor: u32,
    ratio: u32,
}

#[derive(Serialize)]
struct Base {
    source: &'static str,
    origin: [f64; 3],
    spacing: f64,
    ratio: u32,
    refined_spacing: f64,
    blocking_factor: u32,
    max_box_size: u32,
}

#[derive(Serialize)]
struct Region {
    id: u32,
    first_sample: usize,
    flagged: usize,
    members: usize,
    lower: [f64; 3],
    upper: [f64; 3],
    max_abs_mean: f64,
    max_abs_gaussian: f64,
    max_abs_curvature: f64,
    suggested_spacing: Option<f64>,
    level: u32,
}

#[derive(Serialize)]
struct Box<'a> {
    id: u32,
    lower: [i64; 3],
    upper: [i64; 3],
    world_lower: [f64; 3],
    world_upper: [f64; 3],
    tagged_cells: u64,
    efficiency: f64,
    cluster_tagged_cells: u64,
    cluster_efficiency: f64,
    level: u32,
    regions: &'a [u32],
}

#[derive(Serialize)]
struct Tiles {
    size: usize,
    entries: Vec<Tile>,
}

#[derive(Serialize)]
struct Tile {
    tile: [i64; 3],
    levels: u32,
}

#[derive(Serialize)]
struct Summary {
    samples: usize,
    valid_samples: usize,
    flagged_samples: usize,
    flagged_fraction: f64,
    region_flagged_samples: usize,
    member_samples: usize,
    region_count: usize,
    box_count: usize,
    tile_count: usize,
    tagged_cells: u64,
    refined_cells: u64,
    max_level: u32,
}

/// The JSON text of `regions` (pretty-printed, keys in schema order).
pub fn regions_json(regions: &Regions) -> Result<String> {
    let p = &regions.params;
    let space = &regions.index_space;
    let s = &regions.summary;
    let document = Document {
        schema: REGIONS_SCHEMA,
        dimension: space.dimension,
        parameters: Parameters {
            min_region: p.min_region,
            margin: p.margin,
            cells: p.cells,
            base_spacing: p.base_spacing,
            efficiency: p.boxes.efficiency,
            max_box_size: p.boxes.max_box_size,
            blocking_factor: p.boxes.blocking_factor,
            ratio: p.boxes.ratio,
        },
        base: Base {
            source: match space.source {
                IndexSource::LevelSetGrid => "level-set-grid",
                IndexSource::SampleBounds => "sample-bounds",
            },
            origin: space.origin,
            spacing: space.spacing,
            ratio: space.ratio,
            refined_spacing: space.refined_spacing,
            blocking_factor: space.blocking_factor,
            max_box_size: space.max_box_size,
        },
        regions: regions
            .regions
            .iter()
            .map(|r| Region {
                id: r.id,
                first_sample: r.first_sample,
                flagged: r.flagged,
                members: r.members,
                lower: r.lower,
                upper: r.upper,
                max_abs_mean: r.max_abs_mean,
                max_abs_gaussian: r.max_abs_gaussian,
                max_abs_curvature: r.max_abs_curvature,
                suggested_spacing: r.suggested_spacing,
                level: r.level,
            })
            .collect(),
        boxes: regions
            .boxes
            .iter()
            .map(|b| Box {
                id: b.id,
                lower: b.lower,
                upper: b.upper,
                world_lower: b.world_lower,
                world_upper: b.world_upper,
                tagged_cells: b.tagged_cells,
                efficiency: b.efficiency,
                cluster_tagged_cells: b.cluster_tagged_cells,
                cluster_efficiency: b.cluster_efficiency,
                level: b.level,
                regions: &b.regions,
            })
            .collect(),
        tiles: Tiles {
            size: crate::surface::level_set::TILE,
            entries: regions
                .tiles
                .iter()
                .map(|t| Tile {
                    tile: t.tile,
                    levels: t.levels,
                })
                .collect(),
        },
        summary: Summary {
            samples: s.samples,
            valid_samples: s.valid_samples,
            flagged_samples: s.flagged_samples,
            flagged_fraction: s.flagged_fraction,
            region_flagged_samples: s.region_flagged_samples,
            member_samples: s.member_samples,
            region_count: regions.regions.len(),
            box_count: regions.boxes.len(),
            tile_count: regions.tiles.len(),
            tagged_cells: s.tagged_cells,
            refined_cells: s.refined_cells,
            max_level: s.max_level,
        },
    };
    let mut text = serde_json::to_string_pretty(&document)
        .map_err(|e| Error::InvalidInput(format!("regions cannot be written as JSON: {e}")))?;
    text.push('\n');
    Ok(text)
}

/// Writes `regions` as JSON ([`regions_json`]) to `path`, through a temporary sibling renamed
/// into place, so that no reader sees half a file.
pub fn write_regions_json(path: &Path, regions: &Regions) -> Result<()> {
    let text = regions_json(regions)?;
    super::atomic::write_atomically(path, text.as_bytes())
}
