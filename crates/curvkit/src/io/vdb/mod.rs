//! OpenVDB's `.vdb` files: a float or double level-set grid into a [`SparseGrid3`] whose active
//! points are exactly the grid's active voxels.
//!
//! The layout is OpenVDB's file format version 222 to 224 as OpenVDB 10 reads it
//! (<https://github.com/AcademySoftwareFoundation/openvdb>, files under `openvdb/openvdb/`),
//! all little-endian:
//!
//! - the header (`header`: `io/Archive.cc`): magic, file and library versions, a
//!   grid-offsets flag, the UUID; then the file's metadata and the grid count;
//! - per grid a descriptor (`io/GridDescriptor.cc`: name, type, instance parent, offsets), and
//!   at its offset the grid's compression flags (zlib, Blosc, active mask), its metadata (the
//!   class, `level set` for level sets), its transform (`transform`: `math/Maps.h`) and its
//!   tree (`tree`: `tree/RootNode.h`, `InternalNode.h`, `LeafNode.h`), whose node values
//!   are stored as `values` says (`io/Compression.h`), Blosc frames decoded by `blosc`.
//!
//! Which grid: the one named, else the first float or double grid of class `level set`, else
//! the first of class `unknown` (OpenVDB never zlib-compresses a level-set grid, so a
//! zlib-compressed signed distance is a grid of class `unknown`); other classes (fog volumes,
//! staggered grids), other value types and instances of other grids are not read, and the
//! error lists every grid of the file.
//!
//! The grid keeps OpenVDB's indices: voxel *i* is at translation + *i*·Δx, the voxel's centre
//! (OpenVDB's index space), Δx the uniform scale of the transform (a rotated or non-uniform
//! transform is refused). OpenVDB level sets hold signed distances in world units, negative
//! inside, as curvkit's grids do; values are kept as f32 (curvkit's sparse grids store f32, as
//! OpenVDB's float grids do; a double grid's values are rounded). Active voxels are the band;
//! an inactive voxel of a leaf keeps its side (the sign of its stored ±background) and is never
//! read as data: samples whose stencil needs it are flagged `INCOMPLETE_STENCIL`, as for any
//! sparse grid. Active tiles (constant regions of 8³ or 128³ voxels) are expanded into active
//! voxels of the tile's value, up to [`TILE_VOXEL_LIMIT`] voxels.
//!
//! Memory: every count the file declares is checked against the bytes left before anything is
//! allocated for it, and every node costs file bytes in proportion to what it decodes to: a
//! leaf's 2 KB of f32 values (with its 64-byte mask and where its values lie, about 2.2 KB)
//! at least its two 64-byte masks and a flag byte, an internal node's values at least its two
//! masks, so the decoded tree takes at most about 17 bytes per byte of the file, plus the
//! tiles' at most [`TILE_VOXEL_LIMIT`] voxels. Building the sparse grid holds the decoded
//! leaves and the grid (about as large) at once, with the file's bytes.

mod blosc;
mod cursor;
mod header;
mod transform;
mod tree;
mod values;

use std::path::Path;

use rustc_hash::FxHashMap;

use crate::surface::level_set::{BandValue, SparseGrid3, TILE};
use crate::{Error, Result};
use cursor::Cursor;
use header::{Descriptor, read_descriptor, read_header, read_metadata, string_metadata};
pub use transform::VdbTransform;
pub use tree::TILE_VOXEL_LIMIT;
use tree::{ActiveTile, LEAF_VOXELS, Tree, read_tree};
pub use values::VdbValueType;
use values::{COMPRESS_ACTIVE_MASK, COMPRESS_BLOSC, COMPRESS_ZIP, Storage};

/// The grid class OpenVDB gives level sets (`GridBase::META_GRID_CLASS` = `class`).
const LEVEL_SET: &str = "level set";
/// The class of a grid without one.
const UNKNOWN_CLASS: &str = "unknown";

/// One grid of a file, as its descriptor and metadata describe it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct VdbGridInfo {
    /// The grid's name.
    pub name: String,
    /// Its tree type, as `Tree_float_5_4_3`.
    pub grid_type: String,
    /// Its class: `level set`, `fog volume`, `staggered` or `unknown`.
    pub class: String,
    /// Whether its values are stored as half floats.
    pub half_float: bool,
    /// The grid whose tree it shares, for an instance.
    pub instance_of: Option<String>,
}

impl VdbGridInfo {
    /// Whether curvkit reads this grid's values.
    fn readable(&self) -> bool {
        VdbValueType::of(&self.grid_type).is_some() && self.instance_of.is_none()
    }
}

impl std::fmt::Display for VdbGridInfo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "`{}` ({}, {}", self.name, self.grid_type, self.class)?;
        if let Some(parent) = &self.instance_of {
            write!(f, ", an instance of `{parent}`")?;
        }
        write!(f, ")")
    }
}

/// How the read grid's values were stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct VdbCompression {
    /// zlib.
    pub zip: bool,
    /// Blosc (LZ4, byte shuffle).
    pub blosc: bool,
    /// Only the active values of each node stored.
    pub active_mask: bool,
}

/// A level-set grid read from a `.vdb` file.
#[derive(Debug, Clone)]
pub struct VdbLevelSet {
    /// The active voxels with their values (world units), every other voxel of a leaf inactive
    /// with its side.
    pub grid: SparseGrid3,
    /// The grid's name.
    pub name: String,
    /// The tree's value type.
    pub value_type: VdbValueType,
    /// Whether the values were stored as half floats.
    pub half_float: bool,
    /// How the values were stored.
    pub compression: VdbCompression,
    /// The grid's transform.
    pub transform: VdbTransform,
    /// The tree's background value as the file stores it.
    pub background: f64,
    /// Active voxels read: those of the leaves and those the active tiles expand to.
    pub active_voxels: usize,
    /// Active tiles expanded into voxels.
    pub active_tiles: usize,
    /// Every grid of the file, the one read among them.
    pub grids: Vec<VdbGridInfo>,
    /// The file format version.
    pub file_version: u32,
    /// Major and minor version of the OpenVDB library that wrote the file.
    pub library_version: (u32, u32),
}

/// Reads grid `grid` of a `.vdb` file, or with `None` its first level set (see the module's
/// documentation for the rule).
pub fn read_vdb(path: &Path, grid: Option<&str>) -> Result<VdbLevelSet> {
    parse_vdb(&super::vtk::read_bytes(path)?, grid)
}

/// Parses the bytes of a `.vdb` file as [`read_vdb`] reads a file.
pub fn parse_vdb(bytes: &[u8], grid: Option<&str>) -> Result<VdbLevelSet> {
    let mut c = Cursor::new(bytes);
    let header = read_header(&mut c)?;
    read_metadata(&mut c)?;
    let count = c.i32("grid count")?;
    let count = usize::try_from(count).map_err(|_| c.error(format!("grid count {count}")))?;
    // each descriptor: three string lengths and three offsets
    c.room(count, 36, "grid descriptors")?;
    let mut grids = Vec::with_capacity(count);
    let mut bodies = Vec::with_capacity(count);
    for _ in 0..count {
        let descriptor = read_descriptor(&mut c)?;
        let mut body = c.seek(descriptor.grid_pos, "grid")?;
        let compression = body.u32("grid compression flags")?;
        let class = string_metadata(&read_metadata(&mut body)?, "class")
            .unwrap_or_else(|| UNKNOWN_CLASS.into());
        if descriptor.end_pos <= c.at() as i64 {
            return Err(c.error(format!(
                "grid `{}` ends at byte {}, before its descriptor does",
                descriptor.name, descriptor.end_pos
            )));
        }
        c = c.seek(descriptor.end_pos, "grid end")?;
        grids.push(info(&descriptor, class));
        bodies.push((body, compression, descriptor));
    }
    let chosen = choose(&grids, grid)?;
    let (mut body, compression, descriptor) = bodies.swap_remove(chosen);
    let value_type = VdbValueType::of(&descriptor.grid_type)
        .ok_or_else(|| Error::Unsupported(format!("grid type {}", descriptor.grid_type)))?;
    read_grid(&mut body, compression, value_type, &descriptor).map(|(grid, read)| VdbLevelSet {
        grid,
        name: descriptor.name,
        value_type,
        half_float: descriptor.half_float,
        compression: VdbCompression {
            zip: compression & COMPRESS_ZIP != 0,
            blosc: compression & COMPRESS_BLOSC != 0,
            active_mask: compression & COMPRESS_ACTIVE_MASK != 0,
        },
        transform: read.transform,
        background: read.background,
        active_voxels: read.active_voxels,
        active_tiles: read.active_tiles,
        grids,
        file_version: header.version,
        library_version: header.library,
    })
}

fn info(descriptor: &Descriptor, class: String) -> VdbGridInfo {
    VdbGridInfo {
        name: descriptor.name.clone(),
        grid_type: descriptor.grid_type.clone(),
        class,
        half_float: descriptor.half_float,
        instance_of: (!descriptor.instance_of.is_empty()).then(|| descriptor.instance_of.clone()),
    }
}

/// The index of the grid to read: the one named, else the first readable level set, else the
/// first readable grid of class `unknown`.
fn choose(grids: &[VdbGridInfo], name: Option<&str>) -> Result<usize> {
    let listing = || {
        let all: Vec<String> = grids.iter().map(|g| g.to_string()).collect();
        if all.is_empty() {
            "the file holds no grids".to_string()
        } else {
            format!("the file holds {}", all.join(", "))
        }
    };
    let level_set_like = |g: &VdbGridInfo| g.class == LEVEL_SET || g.class == UNKNOWN_CLASS;
    if let Some(name) = name {
        return match grids.iter().position(|g| g.name == name) {
            Some(at) if grids[at].readable() && level_set_like(&grids[at]) => Ok(at),
            Some(at) => Err(Error::Unsupported(format!(
                "OpenVDB grid {} is not a float or double level set: {}",
                grids[at],
                listing()
            ))),
            None => Err(Error::InvalidInput(format!(
                "no OpenVDB grid named `{name}`: {}",
                listing()
            ))),
        };
    }
    let first = |class: &str| grids.iter().position(|g| g.readable() && g.class == class);
    first(LEVEL_SET)
        .or_else(|| first(UNKNOWN_CLASS))
        .ok_or_else(|| {
            Error::Unsupported(format!(
                "no float or double level-set grid (Tree_float_5_4_3 or Tree_double_5_4_3 of \
                 class `level set` or `unknown`): {}",
                listing()
            ))
        })
}

/// What reading a grid yields besides the sparse grid.
struct GridRead {
    transform: VdbTransform,
    background: f64,
    active_voxels: usize,
    active_tiles: usize,
}

/// Reads the transform and tree that follow a grid's metadata and builds the sparse grid.
fn read_grid(
    c: &mut Cursor<'_>,
    compression: u32,
    value_type: VdbValueType,
    descriptor: &Descriptor,
) -> Result<(SparseGrid3, GridRead)> {
    let known = COMPRESS_ZIP | COMPRESS_BLOSC | COMPRESS_ACTIVE_MASK;
    if compression & !known != 0 {
        return Err(Error::Unsupported(format!(
            "OpenVDB compression flags {compression:#x} of grid `{}`; curvkit reads zlib \
             (0x1), active mask (0x2) and Blosc (0x4)",
            descriptor.name
        )));
    }
    let transform = transform::read_transform(c)?;
    let mut storage = Storage {
        compression,
        value_type,
        half_float: descriptor.half_float,
        background: 0.0,
    };
    let tree = read_tree(c, &mut storage)?;
    let active_voxels = count_active(&tree);
    if active_voxels == 0 {
        return Err(Error::Empty(format!(
            "OpenVDB grid `{}` has no active voxels",
            descriptor.name
        )));
    }
    let grid = build_grid(&tree, &transform)?;
    Ok((
        grid,
        GridRead {
            transform,
            background: f64::from(tree.background),
            active_voxels,
            active_tiles: tree.tiles.len(),
        },
    ))
}

fn count_active(tree: &Tree) -> usize {
    let leaves: usize = tree
        .masks
        .iter()
        .flatten()
        .map(|w| w.count_ones() as usize)
        .sum();
    let tiles: usize = tree.tiles.iter().map(|t| (t.edge as usize).pow(3)).sum();
    leaves + tiles
}

/// Where the values of one sparse-grid tile come from.
#[derive(Clone, Copy)]
enum Source {
    /// Leaf number `n` of the tree.
    Leaf(usize),
    /// An active tile's value.
    Tile(f32),
}

/// The sparse grid of a tree: one tile per leaf and per 8³ block of every active tile, at the
/// transform's voxel size with the translation as origin. The background is the tree's, or
/// where that is not a positive distance (a grid of class `unknown` may have any) one voxel
/// past the largest active |φ|, so that no inactive point reads nearer the surface than an
/// active one.
fn build_grid(tree: &Tree, transform: &VdbTransform) -> Result<SparseGrid3> {
    let mut sources = FxHashMap::default();
    for (n, origin) in tree.leaves.iter().enumerate() {
        sources.insert(tile_of(origin), Source::Leaf(n));
    }
    for tile in &tree.tiles {
        for block in blocks(tile) {
            sources.insert(block, Source::Tile(tile.value));
        }
    }
    let background = f64::from(tree.background).abs();
    let background = if background.is_finite() && background > 0.0 {
        background
    } else {
        let largest = tree.values.iter().fold(0.0f32, |m, v| m.max(v.abs()));
        f64::from(largest) + transform.voxel_size
    };
    let candidates = sources.keys().copied().collect();
    SparseGrid3::from_tile_fn(
        transform.translation,
        transform.voxel_size,
        background,
        candidates,
        || (),
        |_, coords, band| match sources.get(coords) {
            Some(Source::Leaf(n)) => fill_from_leaf(tree, *n, band),
            Some(Source::Tile(value)) => band.fill(BandValue::Active(f64::from(*value))),
            None => {}
        },
    )
}

/// The sparse-grid tile coordinates of the leaf at voxel `origin` (a multiple of 8).
fn tile_of(origin: &[i32; 3]) -> [i32; 3] {
    origin.map(|o| o.div_euclid(TILE as i32))
}

/// The 8³ blocks an active tile covers, by sparse-grid tile coordinates.
fn blocks(tile: &ActiveTile) -> impl Iterator<Item = [i32; 3]> + '_ {
    let per_axis = (tile.edge as usize / TILE).max(1) as i32;
    let first = tile_of(&tile.origin);
    (0..per_axis.pow(3)).map(move |b| {
        let local = [
            b / (per_axis * per_axis),
            (b / per_axis) % per_axis,
            b % per_axis,
        ];
        std::array::from_fn(|a| first[a] + local[a])
    })
}

/// Fills a sparse-grid tile (x fastest) from leaf `n` (OpenVDB's order, z fastest).
fn fill_from_leaf(tree: &Tree, n: usize, band: &mut [BandValue]) {
    let (Some(mask), Some(values)) = (
        tree.masks.get(n),
        tree.values.get(n * LEAF_VOXELS..(n + 1) * LEAF_VOXELS),
    ) else {
        return;
    };
    for (l, slot) in band.iter_mut().enumerate() {
        let (x, y, z) = (l % TILE, (l / TILE) % TILE, l / (TILE * TILE));
        let voxel = (x * TILE + y) * TILE + z;
        let value = values[voxel];
        *slot = if mask[voxel / 64] >> (voxel % 64) & 1 == 1 {
            BandValue::Active(f64::from(value))
        } else if value < 0.0 {
            BandValue::Inside
        } else {
            BandValue::Outside
        };
    }
}
