//! Level set → triangle mesh: marching cubes on a sparse grid with the asymptotic decider on
//! ambiguous faces (Lorensen and Cline 1987; Nielson and Hamann 1991), so that neighbouring
//! cells agree on every face and the surface has no cracks. The case table is generated from
//! the face rules (`cube_table`); docs/conversions.md describes the method and its guarantees.
//!
//! The grid is processed tile by tile in parallel. A cell belongs to the tile holding its lowest
//! corner and produces triangles only when all eight corners are active; a grid edge belongs to
//! the tile holding its lower end and carries one vertex when its ends have opposite signs and
//! one of the four cells around it produces triangles. So every vertex is made once, by its
//! owner, and shared by every cell around its edge, in whichever tile: the mesh is welded by
//! construction. Vertices are numbered tile after tile (Morton order) and, within a tile, by
//! edge; triangles likewise by cell: the output does not depend on the thread count.

use rayon::prelude::*;

use super::cube_table::{
    CubeTable, EDGES, FACES, MAX_CENTRES, cube_table, edge_corners, face_corners, negatives_connect,
};
use crate::parts::{prefix_sums, split_by};
use crate::surface::level_set::{BLOCK, Block, Grid, SparseGrid3, TILE};
use crate::surface::mesh::TriMesh;
use crate::{Error, Result, Vec3};

/// A vertex is kept at least this fraction of Δx away from the ends of its edge, so that a value
/// exactly at the iso value does not collapse triangles to zero area.
const END_GAP: f64 = 1e-6;

/// Slots for owned edges per tile: three axes per point.
const EDGE_SLOTS: usize = 3 * TILE * TILE * TILE;
/// Words of a tile's edge mask.
const EDGE_WORDS: usize = EDGE_SLOTS / 64;
/// Cells whose lowest corner lies in the block's first `BLOCK − 1` points on every axis.
const SPAN: usize = BLOCK - 1;

/// Settings of [`marching_cubes_with`].
#[derive(Debug, Clone, PartialEq)]
pub struct MarchingCubesParams {
    /// The level extracted, in world units (default 0: the surface). Points with φ < iso are
    /// inside.
    pub iso: f64,
}

impl Default for MarchingCubesParams {
    fn default() -> Self {
        MarchingCubesParams { iso: 0.0 }
    }
}

/// The grid edge a mesh vertex lies on: from grid index `lower` one step along `axis`, at
/// fraction `t` of the way.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EdgeVertex {
    /// Grid index of the edge's lower end.
    pub lower: [i64; 3],
    /// The edge's axis (0, 1, 2).
    pub axis: u8,
    /// Where on the edge the vertex sits, in `(0, 1)`.
    pub t: f64,
}

impl EdgeVertex {
    /// Grid index of the edge's upper end.
    pub fn upper(&self) -> [i64; 3] {
        let mut upper = self.lower;
        upper[usize::from(self.axis.min(2))] += 1;
        upper
    }
}

/// Where a mesh vertex comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum VertexSource {
    /// A crossing of a grid edge (almost every vertex).
    Edge(EdgeVertex),
    /// The centre of a polygon that no fan of its own vertices can triangulate without a
    /// diagonal in a cell face (rare configurations with two ambiguous faces): inside the cell
    /// with lowest corner `lower`, at `offset` ∈ (0, 1)³ in cell units.
    CellCentre {
        /// Grid index of the cell's lowest corner.
        lower: [i64; 3],
        /// Position inside the cell, in cell units.
        offset: [f64; 3],
    },
}

/// An extracted iso-surface: the mesh and where each vertex comes from (for interpolating grid
/// fields to the vertices, [`IsoSurface::interpolate`]).
#[derive(Debug, Clone)]
pub struct IsoSurface {
    /// The welded, consistently oriented mesh (normals toward φ > iso).
    pub mesh: TriMesh,
    /// The source of every vertex, in vertex order.
    pub sources: Vec<VertexSource>,
}

/// Per-vertex values interpolated from grid points; where they are not defined the value is 0
/// and `defined` is false.
#[derive(Debug, Clone, PartialEq)]
pub struct VertexValues {
    /// One value per vertex (0 where undefined).
    pub values: Vec<f64>,
    /// Whether the value is defined: both ends of the vertex's edge (all eight corners of a
    /// centre vertex's cell) had a value, or, where `one_sided` is set, one end had.
    pub defined: Vec<bool>,
    /// The value is that of the edge's only end with a value (nearest-sample, first-order
    /// accurate), not an interpolation: level-set estimators evaluate only the grid points
    /// within about half a cell of the surface, so often just one end of a crossing edge.
    pub one_sided: Vec<bool>,
}

impl IsoSurface {
    /// Interpolates a per-grid-point scalar to the vertices: linearly along each vertex's edge,
    /// `(1 − t)·value(lower) + t·value(upper)`, and trilinearly over the cell for a centre
    /// vertex. `value_at` returns `None` (or a non-finite value) where a grid point has none;
    /// an edge with one such end takes the other end's value (flagged `one_sided`), and
    /// vertices with no usable point are left undefined.
    pub fn interpolate(&self, value_at: impl Fn([i64; 3]) -> Option<f64> + Sync) -> VertexValues {
        let finite = |index| value_at(index).filter(|v: &f64| v.is_finite());
        let (values, flags): (Vec<f64>, Vec<(bool, bool)>) = self
            .sources
            .par_iter()
            .map(|source| {
                let value = match source {
                    VertexSource::Edge(e) => match (finite(e.lower), finite(e.upper())) {
                        (Some(a), Some(b)) => Some(((1.0 - e.t) * a + e.t * b, false)),
                        (Some(a), None) => Some((a, true)),
                        (None, Some(b)) => Some((b, true)),
                        (None, None) => None,
                    },
                    VertexSource::CellCentre { lower, offset } => (0..8)
                        .try_fold(0.0, |sum, c| {
                            let corner = [0, 1, 2].map(|a| (c >> a) & 1);
                            let index = [0, 1, 2].map(|a| lower[a] + corner[a] as i64);
                            let weight: f64 = (0..3)
                                .map(|a| {
                                    if corner[a] == 1 {
                                        offset[a]
                                    } else {
                                        1.0 - offset[a]
                                    }
                                })
                                .product();
                            finite(index).map(|v| sum + weight * v)
                        })
                        .map(|v| (v, false)),
                };
                value.map_or((0.0, (false, false)), |(v, one_sided)| {
                    (v, (true, one_sided))
                })
            })
            .unzip();
        let (defined, one_sided) = flags.into_iter().unzip();
        VertexValues {
            values,
            defined,
            one_sided,
        }
    }

    /// Interpolates one column of a level-set [`CurvatureField`](crate::CurvatureField) (its
    /// samples at grid points, [`SampleAdjacency::Grid`](crate::SampleAdjacency::Grid)), using
    /// only samples whose quality is valid.
    ///
    /// Errors: the field has no grid indices, or `values` is not one value per sample.
    pub fn interpolate_field(
        &self,
        field: &crate::CurvatureField,
        values: &[f64],
    ) -> Result<VertexValues> {
        let grid = field.adjacency.grid().ok_or_else(|| {
            Error::InvalidInput("the field has no grid indices (not from a level set)".into())
        })?;
        if values.len() != grid.indices.len() || field.quality.len() != grid.indices.len() {
            return Err(Error::InvalidInput(format!(
                "{} values for a field of {} samples",
                values.len(),
                grid.indices.len()
            )));
        }
        let at: rustc_hash::FxHashMap<[i64; 3], usize> = grid
            .indices
            .iter()
            .enumerate()
            .filter(|&(i, _)| field.quality[i].is_valid())
            .map(|(i, &index)| (index, i))
            .collect();
        Ok(self.interpolate(|index| at.get(&index).map(|&i| values[i])))
    }
}

/// The iso-surface φ = 0 of a sparse grid as a closed (where the band allows), welded,
/// outward-oriented triangle mesh. See [`marching_cubes_with`].
pub fn marching_cubes(grid: &SparseGrid3) -> Result<TriMesh> {
    let (mesh, _) = extract(grid, &MarchingCubesParams::default(), false)?;
    Ok(mesh)
}

/// Marching cubes with the asymptotic decider on a sparse grid: one vertex per grid edge whose
/// ends straddle `iso` (linear interpolation of φ along the edge), shared by every cell around
/// that edge, triangles counter-clockwise seen from φ > iso. Only cells whose eight corners are
/// all active produce triangles: where the band is narrower than a cell the surface has a hole
/// (the mesh's [`MeshReport`](crate::surface::mesh::MeshReport) counts boundary edges). With a
/// signed distance and a band half-width above √3·Δx (the default is 3·Δx) every cell crossing a
/// closed surface is complete, and the mesh is closed and manifold.
///
/// Errors: `iso` not finite, no cell crossing `iso` ([`Error::Empty`]), more than `u32::MAX`
/// vertices.
pub fn marching_cubes_with(grid: &SparseGrid3, params: &MarchingCubesParams) -> Result<IsoSurface> {
    let (mesh, sources) = extract(grid, params, true)?;
    Ok(IsoSurface { mesh, sources })
}

/// The mesh of [`marching_cubes_with`], and its vertices' sources when `with_sources` is set
/// (empty otherwise: they are 48 bytes a vertex, more than the mesh itself, and most callers
/// want the mesh alone).
fn extract(
    grid: &SparseGrid3,
    params: &MarchingCubesParams,
    with_sources: bool,
) -> Result<(TriMesh, Vec<VertexSource>)> {
    if !params.iso.is_finite() {
        return Err(Error::parameter(
            "iso",
            format!("must be finite, got {}", params.iso),
        ));
    }
    let iso = params.iso;
    let tiles: Vec<TileMesh> = (0..grid.tile_count())
        .into_par_iter()
        .map_init(
            || Box::new([0.0; BLOCK * BLOCK * BLOCK]),
            |block, tile| march_tile(grid, tile, iso, with_sources, block),
        )
        .collect();
    let first_vertex = prefix_sums(tiles.iter().map(|t| t.positions.len()));
    let first_triangle = prefix_sums(tiles.iter().map(|t| t.triangles.len()));
    let total = first_vertex[tiles.len()];
    if total > u32::MAX as usize {
        return Err(Error::InvalidInput(format!(
            "the iso-surface has {total} vertices, more than {} a mesh holds",
            u32::MAX
        )));
    }
    if first_triangle[tiles.len()] == 0 {
        return Err(Error::Empty(format!(
            "no grid cell with all corners in the band crosses the iso value {iso}"
        )));
    }
    // Every tile writes its own slices of the final arrays, all tiles at once.
    let mut triangles = vec![[0u32; 3]; first_triangle[tiles.len()]];
    let mut positions = vec![Vec3::zeros(); total];
    split_by(&mut triangles, &first_triangle)
        .into_par_iter()
        .zip(split_by(&mut positions, &first_vertex))
        .enumerate()
        .try_for_each(|(tile, (triangles, positions))| {
            positions.copy_from_slice(&tiles[tile].positions);
            resolve_triangles(grid, &tiles, &first_vertex, tile, triangles)
        })?;
    let sources = if with_sources {
        let unset = VertexSource::CellCentre {
            lower: [0; 3],
            offset: [0.0; 3],
        };
        let mut sources = vec![unset; total];
        split_by(&mut sources, &first_vertex)
            .into_par_iter()
            .zip(&tiles)
            .for_each(|(sources, t)| sources.copy_from_slice(&t.sources));
        sources
    } else {
        Vec::new()
    };
    Ok((TriMesh::new(positions, triangles)?, sources))
}

/// What one tile contributes before vertices get their global numbers.
#[derive(Default)]
struct TileMesh {
    /// Bit `slot` set for every owned edge with a vertex (slot = 3·local point + axis).
    mask: [u64; EDGE_WORDS],
    /// Vertices with a lower mask bit, per mask word.
    rank: [u32; EDGE_WORDS],
    /// Edge vertices (in slot order), then centre vertices.
    positions: Vec<Vec3>,
    /// The vertices' sources, in the order of `positions`; empty unless `with_sources`.
    sources: Vec<VertexSource>,
    /// Whether the caller wants the sources.
    with_sources: bool,
    /// Edge vertices: the centre vertices' numbers start here.
    edge_vertices: u32,
    /// Triangles as vertex references ([`edge_ref`], or [`CENTRE`] | tile-local centre number).
    triangles: Vec<[u32; 3]>,
}

/// Flag of a triangle reference to a centre vertex of the tile.
const CENTRE: u32 = 1 << 15;

/// Block index of block point `(x, y, z)`.
#[inline(always)]
fn at(x: usize, y: usize, z: usize) -> usize {
    x + BLOCK * (y + BLOCK * z)
}

/// Block offsets of the eight corners of a cell, in corner order.
const CORNER_OFFSETS: [usize; 8] = {
    let mut o = [0; 8];
    let mut c = 0;
    while c < 8 {
        o[c] = (c & 1) + BLOCK * ((c >> 1 & 1) + BLOCK * (c >> 2 & 1));
        c += 1;
    }
    o
};

/// A reference to the edge along `axis` from tile-local point `p` (each coordinate in `0..=8`;
/// 8 means the first point of the next tile on that axis): bits 0–10 the slot in the owner
/// tile, bits 12–14 which neighbour (bit `a` set for +1 on axis `a`).
#[inline]
fn edge_ref(p: [usize; 3], axis: usize) -> u32 {
    let mut owner = 0;
    let mut local = 0;
    for a in (0..3).rev() {
        owner |= u32::from(p[a] >= TILE) << a;
        local = local * TILE + p[a] % TILE;
    }
    owner << 12 | (3 * local + axis) as u32
}

/// Extracts the vertices and triangles of one tile from its gathered block.
fn march_tile(
    grid: &SparseGrid3,
    tile: usize,
    iso: f64,
    with_sources: bool,
    block: &mut Block,
) -> TileMesh {
    let mut out = TileMesh {
        with_sources,
        ..TileMesh::default()
    };
    if !tile_has_crossing(grid, tile, iso) {
        return out;
    }
    grid.gather(tile, block);
    for v in block.iter_mut() {
        *v -= iso;
    }
    let rows = RowMasks::of(block);
    make_vertices(grid, tile, block, &rows, &mut out);
    make_triangles(grid, tile, block, &rows, &mut out);
    out
}

/// Whether the tile or the neighbours its cells reach might hold a sign change: skips tiles deep
/// in the band's flat parts cheaply. Conservative: false only when every stored value of the
/// tile and of its +x, +y, +z neighbours lies on one side of `iso`.
fn tile_has_crossing(grid: &SparseGrid3, tile: usize, iso: f64) -> bool {
    let mut below = false;
    let mut above = false;
    // regions dx + 3dy + 9dz with d ∈ {1, 2}: the tile and the neighbours its cells reach
    for region in [13, 14, 16, 17, 22, 23, 25, 26] {
        let source = if region == 13 {
            Some(tile)
        } else {
            grid.neighbour_tile(tile, region)
        };
        let Some(signs) = source.and_then(|t| grid.tile_signs(t)) else {
            continue;
        };
        if iso == 0.0 {
            for (a, n) in signs.active.iter().zip(signs.negative) {
                below |= *n != 0;
                above |= (a & !n) != 0;
            }
        } else {
            for &v in signs.values {
                below |= f64::from(v) < iso;
                above |= f64::from(v) >= iso;
            }
        }
        if below && above {
            return true;
        }
    }
    false
}

/// The block's signs and cells as bit rows along x (bit `x` of row `[z][y]`), so that finding the
/// few crossing cells and edges of a tile is a handful of word operations per row instead of a
/// test per cell and edge (most of a tile's cells do not cross).
struct RowMasks {
    /// The block point has a value (is not NaN).
    has: [[u16; BLOCK]; BLOCK],
    /// The block point's value is negative (below the iso value).
    negative: [[u16; BLOCK]; BLOCK],
    /// The cell with lowest block corner `(x, y, z)` ∈ `0..SPAN`³ has all eight corners.
    complete: [[u16; SPAN]; SPAN],
}

impl RowMasks {
    fn of(block: &Block) -> RowMasks {
        let mut has = [[0u16; BLOCK]; BLOCK];
        let mut negative = [[0u16; BLOCK]; BLOCK];
        for z in 0..BLOCK {
            for y in 0..BLOCK {
                for x in 0..BLOCK {
                    let v = block[at(x, y, z)];
                    has[z][y] |= u16::from(!v.is_nan()) << x;
                    negative[z][y] |= u16::from(v < 0.0) << x;
                }
            }
        }
        let mut complete = [[0u16; SPAN]; SPAN];
        for z in 0..SPAN {
            for y in 0..SPAN {
                let four = has[z][y] & has[z][y + 1] & has[z + 1][y] & has[z + 1][y + 1];
                complete[z][y] = four & four >> 1 & CELL_BITS;
            }
        }
        RowMasks {
            has,
            negative,
            complete,
        }
    }

    /// Bit `x` set for the cells with lowest block corner `(x, y, z)` that are complete and
    /// whose corners are not all on one side.
    fn crossing_cells(&self, y: usize, z: usize) -> u16 {
        let n = &self.negative;
        let all = n[z][y] & n[z][y + 1] & n[z + 1][y] & n[z + 1][y + 1];
        let any = n[z][y] | n[z][y + 1] | n[z + 1][y] | n[z + 1][y + 1];
        self.complete[z][y] & (any | any >> 1) & !(all & all >> 1)
    }

    /// Bit `x` set for the edges from block point `(x, y, z)` one step along `axis` whose ends
    /// both have values on opposite sides and that border a complete cell.
    fn vertex_edges(&self, y: usize, z: usize, axis: usize) -> u16 {
        let (h, n, c) = (&self.has, &self.negative, &self.complete);
        // the other end's row, and the cells around the edge: lowest corners at the point
        // less 0 or 1 along each of the other two axes
        let (far_has, far_negative, cells) = match axis {
            0 => (
                h[z][y] >> 1,
                n[z][y] >> 1,
                c[z][y] | c[z][y - 1] | c[z - 1][y] | c[z - 1][y - 1],
            ),
            1 => {
                let c = c[z][y] | c[z - 1][y];
                (h[z][y + 1], n[z][y + 1], c | c << 1)
            }
            _ => {
                let c = c[z][y] | c[z][y - 1];
                (h[z + 1][y], n[z + 1][y], c | c << 1)
            }
        };
        h[z][y] & far_has & (n[z][y] ^ far_negative) & cells
    }
}

/// Row bits of the block's cells, `x` ∈ `0..SPAN`.
const CELL_BITS: u16 = (1 << SPAN) - 1;

/// Row bits of the tile's own points (block `x` ∈ `1..=TILE`).
const TILE_BITS: u16 = ((1 << TILE) - 1) << 1;

/// Creates a vertex on every owned edge that crosses and borders a complete cell: first the
/// edge mask, then the vertices into storage of their exact number (grown push by push, the
/// per-tile vectors cost about a third of the extraction in reallocations and page faults).
fn make_vertices(
    grid: &SparseGrid3,
    tile: usize,
    block: &Block,
    rows: &RowMasks,
    out: &mut TileMesh,
) {
    mark_vertex_edges(rows, &mut out.mask);
    let mut running = 0;
    for (rank, word) in out.rank.iter_mut().zip(&out.mask) {
        *rank = running;
        running += word.count_ones();
    }
    out.edge_vertices = running;
    // a closed surface has about two triangles per vertex; centre vertices are rare
    out.positions.reserve_exact(running as usize + MAX_CENTRES);
    if out.with_sources {
        out.sources.reserve_exact(running as usize + MAX_CENTRES);
    }
    out.triangles.reserve(2 * running as usize + 8);
    let origin = grid.tile_origin(tile);
    let spacing = grid.spacing();
    for (w, &word) in out.mask.iter().enumerate() {
        let mut bits = word;
        while bits != 0 {
            let slot = 64 * w + bits.trailing_zeros() as usize;
            bits &= bits - 1;
            let (l, axis) = (slot / 3, slot % 3);
            let p = [l % TILE, (l / TILE) % TILE, l / (TILE * TILE)];
            let [x, y, z] = p.map(|c| c + 1);
            let a = block[at(x, y, z)];
            let b = block[at(x, y, z) + AXIS_STRIDE[axis]];
            let t = (a / (a - b)).clamp(END_GAP, 1.0 - END_GAP);
            let lower = std::array::from_fn(|k| origin[k] + p[k] as i64);
            let mut position = grid.world(lower);
            position[axis] += t * spacing;
            out.positions.push(position);
            if out.with_sources {
                out.sources.push(VertexSource::Edge(EdgeVertex {
                    lower,
                    axis: axis as u8,
                    t,
                }));
            }
        }
    }
}

/// Block strides of one step along x, y, z.
const AXIS_STRIDE: [usize; 3] = [1, BLOCK, BLOCK * BLOCK];

/// Sets the mask bit (slot `3·local point + axis`) of every owned edge whose ends have values on
/// opposite sides and that borders a complete cell.
fn mark_vertex_edges(rows: &RowMasks, mask: &mut [u64; EDGE_WORDS]) {
    for z in 1..=TILE {
        for y in 1..=TILE {
            for axis in 0..3 {
                let mut bits = rows.vertex_edges(y, z, axis) & TILE_BITS;
                while bits != 0 {
                    let x = bits.trailing_zeros() as usize;
                    bits &= bits - 1;
                    let l = (x - 1) + TILE * ((y - 1) + TILE * (z - 1));
                    let slot = 3 * l + axis;
                    mask[slot / 64] |= 1 << (slot % 64);
                }
            }
        }
    }
}

/// Appends the triangles (as vertex references) of the tile's complete cells, and the centre
/// vertices they need.
fn make_triangles(
    grid: &SparseGrid3,
    tile: usize,
    block: &Block,
    rows: &RowMasks,
    out: &mut TileMesh,
) {
    let origin = grid.tile_origin(tile);
    let table = cube_table();
    let cells = (1..=TILE).flat_map(|z| (1..=TILE).map(move |y| (y, z)));
    for (y, z) in cells {
        let mut bits = rows.crossing_cells(y, z) & TILE_BITS;
        while bits != 0 {
            let x = bits.trailing_zeros() as usize;
            bits &= bits - 1;
            march_cell(grid, origin, table, block, [x, y, z], out);
        }
    }
}

/// Appends the triangles of the crossing cell with lowest block corner `[x, y, z]`.
fn march_cell(
    grid: &SparseGrid3,
    origin: [i64; 3],
    table: &CubeTable,
    block: &Block,
    [x, y, z]: [usize; 3],
    out: &mut TileMesh,
) {
    let p = [x - 1, y - 1, z - 1];
    let base = at(x, y, z);
    let values: [f64; 8] = std::array::from_fn(|c| block[base + CORNER_OFFSETS[c]]);
    let case = (0..8).fold(0, |case, c| case | usize::from(values[c] < 0.0) << c);
    let ambiguous = table.ambiguous_faces(case);
    let mut connected = 0u8;
    for f in (0..FACES).filter(|f| ambiguous >> f & 1 == 1) {
        let q = face_corners(f).map(|c| values[c]);
        connected |= u8::from(negatives_connect(q)) << f;
    }
    let refs: [u32; EDGES] = std::array::from_fn(|e| {
        let (lo, _) = edge_corners(e);
        let corner = [p[0] + (lo & 1), p[1] + (lo >> 1 & 1), p[2] + (lo >> 2 & 1)];
        edge_ref(corner, e / 4)
    });
    let triangles = table.triangles(case, connected);
    let mut centre_refs = [0u32; MAX_CENTRES];
    for (k, centre_ref) in centre_refs.iter_mut().enumerate() {
        let Some(offset) = centre_offset(&values, triangles, EDGES + k) else {
            break;
        };
        let lower = std::array::from_fn(|a| origin[a] + p[a] as i64);
        let position = grid.world(lower) + Vec3::from(offset) * grid.spacing();
        *centre_ref = CENTRE | (out.positions.len() as u32 - out.edge_vertices);
        out.positions.push(position);
        if out.with_sources {
            out.sources.push(VertexSource::CellCentre { lower, offset });
        }
    }
    for tri in triangles {
        out.triangles.push(tri.map(|e| match usize::from(e) {
            e if e < EDGES => refs[e],
            e => centre_refs[(e - EDGES).min(MAX_CENTRES - 1)],
        }));
    }
}

/// Where on edge `e` of a cell with corner values `values` (relative to the iso value) the
/// vertex sits, in cell units.
fn edge_point(values: &[f64; 8], e: usize) -> [f64; 3] {
    let (lo, hi) = edge_corners(e);
    let (a, b) = (values[lo], values[hi]);
    let t = (a / (a - b)).clamp(END_GAP, 1.0 - END_GAP);
    let mut point = [0, 1, 2].map(|k| ((lo >> k) & 1) as f64);
    point[e / 4] = t;
    point
}

/// The centre (mean of the loop's edge vertices, in cell units) of the loop fanned from centre
/// number `centre` (an edge number ≥ [`EDGES`]), `None` when no triangle uses it.
fn centre_offset(values: &[f64; 8], triangles: &[[u8; 3]], centre: usize) -> Option<[f64; 3]> {
    let mut sum = [0.0; 3];
    let mut count = 0;
    for tri in triangles.iter().filter(|t| usize::from(t[0]) == centre) {
        // the fan around a centre visits each loop vertex once as the triangle's last corner
        let point = edge_point(values, usize::from(tri[2]));
        for a in 0..3 {
            sum[a] += point[a];
        }
        count += 1;
    }
    (count > 0).then(|| sum.map(|s| s / count as f64))
}

/// The triangles of tile `tile` with global vertex numbers.
fn resolve_triangles(
    grid: &SparseGrid3,
    tiles: &[TileMesh],
    first_vertex: &[usize],
    tile: usize,
    out: &mut [[u32; 3]],
) -> Result<()> {
    let mesh = &tiles[tile];
    // the tile's +x, +y, +z neighbours by owner bits
    let owners: [Option<usize>; 8] = std::array::from_fn(|bits| {
        if bits == 0 {
            return Some(tile);
        }
        let region = (1 + (bits & 1)) + 3 * (1 + (bits >> 1 & 1)) + 9 * (1 + (bits >> 2 & 1));
        grid.neighbour_tile(tile, region)
    });
    let vertex = |r: u32| -> Result<u32> {
        if r & CENTRE != 0 {
            let v = first_vertex[tile] + (mesh.edge_vertices + (r & !CENTRE)) as usize;
            return Ok(v as u32);
        }
        let slot = (r & 0xfff) as usize;
        let owner = owners[(r >> 12) as usize & 7];
        let found = owner.and_then(|o| {
            let m = tiles.get(o)?;
            let (word, bit) = (slot / 64, slot % 64);
            let mask = *m.mask.get(word)?;
            (mask >> bit & 1 == 1).then(|| {
                first_vertex[o]
                    + (m.rank[word] + (mask & ((1u64 << bit) - 1)).count_ones()) as usize
            })
        });
        found.map(|v| v as u32).ok_or_else(|| {
            Error::InvalidInput(format!(
                "marching cubes: tile {tile} refers to an edge without a vertex (internal \
                 inconsistency)"
            ))
        })
    };
    for (o, t) in out.iter_mut().zip(&mesh.triangles) {
        *o = [vertex(t[0])?, vertex(t[1])?, vertex(t[2])?];
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The row masks must name exactly the cells and edges the per-cell definitions do, on
    /// blocks with values missing (NaN) and values exactly at the iso value.
    #[test]
    fn row_masks_find_the_cells_and_edges_a_test_per_cell_finds() {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for missing in [0.0, 0.05, 0.3] {
            let mut block: Block = [0.0; BLOCK * BLOCK * BLOCK];
            for v in block.iter_mut() {
                let r = next();
                *v = if r < missing {
                    f64::NAN
                } else if r < missing + 0.05 {
                    0.0
                } else {
                    next() - 0.5
                };
            }
            let rows = RowMasks::of(&block);
            let value = |x: usize, y: usize, z: usize| block[at(x, y, z)];
            let complete = |x: usize, y: usize, z: usize| {
                CORNER_OFFSETS
                    .iter()
                    .all(|&o| !block[at(x, y, z) + o].is_nan())
            };
            for z in 1..=TILE {
                for y in 1..=TILE {
                    let cells = rows.crossing_cells(y, z);
                    for x in 1..=TILE {
                        let negatives = CORNER_OFFSETS
                            .iter()
                            .filter(|&&o| block[at(x, y, z) + o] < 0.0)
                            .count();
                        let crossing = complete(x, y, z) && negatives % 8 != 0;
                        assert_eq!(cells >> x & 1 == 1, crossing, "cell {x} {y} {z}");
                    }
                    for (axis, stride) in AXIS_STRIDE.iter().enumerate() {
                        let edges = rows.vertex_edges(y, z, axis);
                        for x in 1..=TILE {
                            let (a, b) = (value(x, y, z), block[at(x, y, z) + stride]);
                            let sides = !a.is_nan() && !b.is_nan() && (a < 0.0) != (b < 0.0);
                            let mut p = [x, y, z];
                            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
                            let bordered =
                                [(0, 0), (1, 0), (0, 1), (1, 1)].iter().any(|&(i, j)| {
                                    p = [x, y, z];
                                    p[u] -= i;
                                    p[v] -= j;
                                    complete(p[0], p[1], p[2])
                                });
                            assert_eq!(
                                edges >> x & 1 == 1,
                                sides && bordered,
                                "edge {x} {y} {z} axis {axis}"
                            );
                        }
                    }
                }
            }
        }
    }
}
