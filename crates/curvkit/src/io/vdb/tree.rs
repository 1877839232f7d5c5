//! The tree of a `Tree_float_5_4_3` or `Tree_double_5_4_3` grid: its topology
//! (`Tree::readTopology`, `RootNode::readTopology`, `InternalNode::readTopology`,
//! `LeafNode::readTopology` in `openvdb/tree/`) and then its leaf buffers
//! (`LeafNode::readBuffers`), in the order OpenVDB reads them.
//!
//! - Topology: an i32 buffer count (1), the root's background value, its tile and child counts
//!   (u32), each tile as its origin (three i32), value and active byte, then each child as its
//!   origin and an internal node of 32³ slots: its child mask and value (active) mask, one bit
//!   per slot with slot *n* = 1024·x + 32·y + z, its slot values (see [`super::values`]), then
//!   its children in slot order, internal nodes of 16³ slots holding 8³ leaves the same way;
//!   a leaf's topology is its value mask.
//! - Buffers: per leaf, in the root's order (children sorted by origin, x then y then z) and
//!   then slot order, its value mask again and its 512 values, voxel *n* = 64·x + 8·y + z.
//!
//! Active tiles — slots of an internal node (8³ or 128³ voxels) or root tiles (4096³) with one
//! active value — are kept as tiles here and expanded into voxels when the grid is built, up to
//! [`TILE_VOXEL_LIMIT`] voxels in all; inactive tiles are background and not kept.

use rayon::prelude::*;

use super::cursor::Cursor;
use super::values::{NodeValues, Storage, locate};
use crate::{Error, Result};

/// Voxels in a leaf, 8³.
pub(super) const LEAF_VOXELS: usize = 512;
/// Words of a leaf's value mask.
const LEAF_WORDS: usize = LEAF_VOXELS / 64;
/// Log2 of the edge, in slots, of the upper and lower internal nodes (the 5 and 4 of 5_4_3).
const UPPER_LOG2: u32 = 5;
const LOWER_LOG2: u32 = 4;
/// Log2 of the edge, in voxels, of a leaf, a lower node and an upper node (8, 128, 4096).
const LEAF_TOTAL: u32 = 3;
const LOWER_TOTAL: u32 = LOWER_LOG2 + LEAF_TOTAL;
const UPPER_TOTAL: u32 = UPPER_LOG2 + LOWER_TOTAL;

/// The most voxels that active tiles may expand to: 2²⁴ (64 MB of f32 values), more than the
/// band of a 10⁷-voxel level set. Level sets rarely have active tiles; a file claiming more is
/// refused rather than allowed to make curvkit allocate without bound.
pub const TILE_VOXEL_LIMIT: u64 = 1 << 24;

/// Bytes each leaf takes at the least in the buffers: its value mask and compression flag.
const LEAF_BUFFER_BYTES: usize = LEAF_WORDS * 8 + 1;

/// An active tile: a cube of `edge`³ voxels from `origin` holding one value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct ActiveTile {
    pub origin: [i32; 3],
    pub edge: u32,
    pub value: f32,
}

/// A grid's tree, decoded.
pub(super) struct Tree {
    /// The root's background value.
    pub background: f32,
    /// Every leaf's origin, in buffer order.
    pub leaves: Vec<[i32; 3]>,
    /// Every leaf's active mask (bit *n* of word *n*/64, *n* = 64·x + 8·y + z).
    pub masks: Vec<[u64; LEAF_WORDS]>,
    /// Every leaf's values, [`LEAF_VOXELS`] per leaf in OpenVDB's order.
    pub values: Vec<f32>,
    pub tiles: Vec<ActiveTile>,
}

/// Reads the topology and the buffers of a tree. `storage.background` is set from the root.
pub(super) fn read_tree(c: &mut Cursor<'_>, storage: &mut Storage) -> Result<Tree> {
    let mut topology = Topology::default();
    // the buffer count, 1 since 2013, which OpenVDB warns about and ignores otherwise
    c.i32("buffer count")?;
    storage.background = storage.read_value(c, "background value")?;
    let tiles = c.u32("root tile count")? as usize;
    let children = c.u32("root child count")? as usize;
    let size = storage.value_type.size();
    c.room(tiles, 12 + size + 1, "root tiles")?;
    for _ in 0..tiles {
        let origin = read_origin(c, "root tile origin")?;
        let value = storage.read_value(c, "root tile value")?;
        if c.u8("root tile state")? != 0 {
            topology.tile(c, origin, 1 << UPPER_TOTAL, value)?;
        }
    }
    // each child: its origin and two masks of 32³ bits
    c.room(
        children,
        12 + 2 * (1 << (3 * UPPER_LOG2)) / 8,
        "root children",
    )?;
    let mut roots = Vec::with_capacity(children);
    for _ in 0..children {
        let origin = read_origin(c, "root child origin")?;
        if origin.iter().any(|o| o % (1 << UPPER_TOTAL) != 0) {
            return Err(c.error(format!(
                "root child origin {origin:?} is not a multiple of {}",
                1 << UPPER_TOTAL
            )));
        }
        let first = topology.leaves.len();
        topology.internal::<{ (1 << (3 * UPPER_LOG2)) / 64 }>(c, storage, origin, UPPER_LOG2)?;
        roots.push((origin, first..topology.leaves.len()));
    }
    let leaves = buffer_order(c, roots, &topology.leaves)?;
    let (masks, values) = read_buffers(c, storage, leaves.len())?;
    Ok(Tree {
        background: storage.background,
        leaves,
        masks,
        values,
        tiles: topology.tiles,
    })
}

fn read_origin(c: &mut Cursor<'_>, what: &str) -> Result<[i32; 3]> {
    Ok([c.i32(what)?, c.i32(what)?, c.i32(what)?])
}

/// The leaves in the order their buffers follow: OpenVDB keeps the root's children in a map
/// sorted by origin and reads their buffers in that order, whatever order the topology had.
fn buffer_order(
    c: &Cursor<'_>,
    mut roots: Vec<([i32; 3], std::ops::Range<usize>)>,
    leaves: &[[i32; 3]],
) -> Result<Vec<[i32; 3]>> {
    roots.sort_by_key(|(origin, _)| *origin);
    if let Some(w) = roots.windows(2).find(|w| w[0].0 == w[1].0) {
        return Err(c.error(format!("two root children at origin {:?}", w[0].0)));
    }
    Ok(roots
        .into_iter()
        .flat_map(|(_, range)| leaves[range].iter().copied())
        .collect())
}

/// The leaves' masks and values, located one after the other and decoded in parallel.
fn read_buffers(
    c: &mut Cursor<'_>,
    storage: &Storage,
    leaves: usize,
) -> Result<(Vec<[u64; LEAF_WORDS]>, Vec<f32>)> {
    c.room(leaves, LEAF_BUFFER_BYTES, "leaf buffers")?;
    let mut masks = Vec::with_capacity(leaves);
    let mut located: Vec<NodeValues<'_>> = Vec::with_capacity(leaves);
    for _ in 0..leaves {
        let mask = c.words::<LEAF_WORDS>("leaf value mask")?;
        located.push(locate(c, storage, &mask)?);
        masks.push(mask);
    }
    let mut values = vec![0.0f32; leaves * LEAF_VOXELS];
    values
        .par_chunks_mut(LEAF_VOXELS)
        .zip(located.par_iter().zip(masks.par_iter()))
        .try_for_each(|(out, (node, mask))| node.decode(storage, mask, out))?;
    Ok((masks, values))
}

/// Leaves and active tiles as the topology lists them.
#[derive(Default)]
struct Topology {
    leaves: Vec<[i32; 3]>,
    tiles: Vec<ActiveTile>,
    tile_voxels: u64,
}

impl Topology {
    /// Keeps an active tile, refusing it when the tiles would expand past [`TILE_VOXEL_LIMIT`].
    fn tile(&mut self, c: &Cursor<'_>, origin: [i32; 3], edge: u32, value: f32) -> Result<()> {
        self.tile_voxels += u64::from(edge).pow(3);
        if self.tile_voxels > TILE_VOXEL_LIMIT {
            return Err(Error::Unsupported(format!(
                "active tiles of the grid cover more than {TILE_VOXEL_LIMIT} voxels (at byte {}), \
                 which curvkit would expand into voxels; make the tiles inactive or the grid \
                 smaller",
                c.at()
            )));
        }
        self.tiles.push(ActiveTile {
            origin,
            edge,
            value,
        });
        Ok(())
    }

    /// Reads an internal node of `2^log2`³ slots (`WORDS` mask words) at `origin`, then its
    /// children: lower internal nodes under an upper one, leaves under a lower one.
    fn internal<const WORDS: usize>(
        &mut self,
        c: &mut Cursor<'_>,
        storage: &Storage,
        origin: [i32; 3],
        log2: u32,
    ) -> Result<()> {
        let child_mask = c.words::<WORDS>("internal node child mask")?;
        let value_mask = c.words::<WORDS>("internal node value mask")?;
        let mut values = vec![0.0f32; WORDS * 64];
        locate(c, storage, &value_mask)?.decode(storage, &value_mask, &mut values)?;
        let child_total = if log2 == UPPER_LOG2 {
            LOWER_TOTAL
        } else {
            LEAF_TOTAL
        };
        let slot_origin = |n: usize| {
            let n = n as u32;
            let mask = (1 << log2) - 1;
            let local = [n >> (2 * log2), (n >> log2) & mask, n & mask];
            std::array::from_fn(|a| origin[a] + ((local[a] << child_total) as i32))
        };
        for n in set_bits(&value_mask).filter(|&n| !is_set(&child_mask, n)) {
            self.tile(c, slot_origin(n), 1 << child_total, values[n])?;
        }
        for n in set_bits(&child_mask) {
            if log2 == UPPER_LOG2 {
                self.internal::<{ (1 << (3 * LOWER_LOG2)) / 64 }>(
                    c,
                    storage,
                    slot_origin(n),
                    LOWER_LOG2,
                )?;
            } else {
                // the leaf's topology: its value mask, which the buffers store again
                c.take(LEAF_WORDS * 8, "leaf value mask")?;
                self.leaves.push(slot_origin(n));
            }
        }
        Ok(())
    }
}

fn is_set(words: &[u64], n: usize) -> bool {
    words[n / 64] >> (n % 64) & 1 == 1
}

/// The indices of the set bits of a mask, in increasing order.
fn set_bits(words: &[u64]) -> impl Iterator<Item = usize> + '_ {
    words.iter().enumerate().flat_map(|(w, &word)| {
        let mut rest = word;
        std::iter::from_fn(move || {
            (rest != 0).then(|| {
                let bit = rest.trailing_zeros() as usize;
                rest &= rest - 1;
                w * 64 + bit
            })
        })
    })
}
