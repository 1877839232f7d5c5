"""Level-set curvature over a ``dask.array``: each chunk, with a halo of exactly what a sample's
estimate reads (``STENCIL_HALO`` grid points: the surface-point rule's star neighbours, the
stencils' 3×3×3 cube, and φ at the point for the offset correction), is estimated by the
library on its own, and keeps the samples at the grid points it owns; every grid point is owned
by exactly one chunk, so every sample is computed once, from the same values the whole grid
would give it, and the merged result equals ``curvkit.curvature_grid`` on the whole array,
sample for sample and in the same order (positions to rounding: each block places its points
from its own origin).

>>> import dask.array as da, numpy as np, curvkit, curvkit.dask
>>> x = np.linspace(-3, 3, 61)
>>> X, Y, Z = np.meshgrid(x, x, x, indexing="ij")
>>> phi = np.sqrt(X**2 + Y**2 + Z**2) - 2.0
>>> lazy = curvkit.dask.curvature_grid(da.from_array(phi, chunks=16), 0.1, (-3, -3, -3))
>>> result = lazy.compute()
>>> whole = curvkit.curvature_grid(phi, 0.1, (-3, -3, -3))
>>> bool(np.array_equal(result.grid_index, whole.grid_index))
True
>>> float(np.abs(result.mean_curvature - whole.mean_curvature).max()) < 1e-12
True
"""

from __future__ import annotations

import itertools
from typing import Any, Dict, List, Optional, Sequence, Tuple

import dask
import dask.array as da
import numpy as np

from . import _curvkit, _floats, _origin
from ._curvkit import STENCIL_HALO, TILE

__all__ = ["GridResult", "LazyDetection", "LazyGridResult", "curvature_grid", "detect"]

# A chunk's block must have the 3 points per axis the stencil needs wherever it lies, and a
# chunk at the edge of the grid has a halo on one side only.
_MIN_CHUNK = 3 - STENCIL_HALO


class GridResult:
    """The merged result: the columns of ``curvkit.CurvatureResult`` (``names``, ``to_dict()``,
    ``result["mean_curvature"]``, ``result.mean_curvature``, ``quality_names``), as NumPy
    arrays, in the whole-grid call's order."""

    def __init__(self, columns: Dict[str, np.ndarray], method: str, dimension: int, quality_names: Dict[str, int]):
        self._columns = columns
        self.method = method
        self.dimension = dimension
        self.quality_names = quality_names

    @property
    def names(self) -> List[str]:
        return list(self._columns)

    @property
    def valid_count(self) -> int:
        return int(np.count_nonzero((self._columns["quality"] & _curvkit.QUALITY_INVALID) == 0))

    def to_dict(self) -> Dict[str, np.ndarray]:
        return dict(self._columns)

    def __len__(self) -> int:
        return len(self._columns["quality"])

    def __getitem__(self, name: str) -> np.ndarray:
        return self._columns[name]

    def __contains__(self, name: str) -> bool:
        return name in self._columns

    def __getattr__(self, name: str) -> np.ndarray:
        columns = self.__dict__.get("_columns", {})
        if name in columns:
            return columns[name]
        raise AttributeError(f"GridResult has no column `{name}`")

    def __repr__(self) -> str:
        return f"GridResult({len(self)} samples, {self.valid_count} valid, method {self.method!r})"


class _Lazy:
    """A delayed result: nothing is computed until ``compute()`` (or ``dask.compute``) runs it
    on the scheduler in use, a ``dask.distributed`` cluster included."""

    def __init__(self, delayed: Any):
        self._delayed = delayed

    def compute(self, **kwargs: Any) -> Any:
        return self._delayed.compute(**kwargs)

    def to_delayed(self) -> Any:
        return self._delayed

    def __dask_graph__(self) -> Any:
        return self._delayed.__dask_graph__()


class LazyGridResult(_Lazy):
    """What ``curvature_grid`` returns; ``compute()`` gives a ``GridResult``."""

    def __init__(self, delayed: Any, origin: np.ndarray, spacing: float):
        super().__init__(delayed)
        # the whole grid's frame, which `detect` gives the merged samples
        self.origin = origin
        self.spacing = spacing


def _merged_chunks(chunks: Tuple[int, ...]) -> Tuple[int, ...]:
    """``chunks`` with every chunk thinner than a block can be merged into its neighbour: the
    grid's points are the same, only the pieces are fewer."""
    out: List[int] = []
    for size in chunks:
        if out and (out[-1] < _MIN_CHUNK or size < _MIN_CHUNK):
            out[-1] += size
        else:
            out.append(size)
    if len(out) > 1 and out[-1] < _MIN_CHUNK:
        out[-2] += out.pop()
    return tuple(out)


def _piece(block: np.ndarray, start: Sequence[int], owned: Sequence[Tuple[int, int]], spacing: float,
           origin: np.ndarray, options: Dict[str, Any]) -> Optional[Dict[str, np.ndarray]]:
    """The samples of one overlapped block at the grid points it owns, with their grid indices
    in the whole grid; ``None`` when it has none."""
    block_origin = origin + np.asarray(start, dtype=np.float64) * spacing
    result = _curvkit.curvature_grid(
        phi=np.require(block, np.float64, ["C_CONTIGUOUS", "ALIGNED"]),
        spacing=spacing,
        origin=block_origin,
        axes="xyz",
        progress=None,
        empty_ok=True,
        **options,
    )
    if result is None:
        return None
    columns = result.to_dict()
    index = columns["grid_index"]
    keep = np.ones(len(index), dtype=bool)
    for axis, (lo, hi) in enumerate(owned):
        keep &= (index[:, axis] >= lo) & (index[:, axis] < hi)
    out = {name: np.array(values[keep]) for name, values in columns.items()}
    shift = np.zeros(3, dtype=np.int64)
    shift[: len(start)] = start
    out["grid_index"] = out["grid_index"] + shift
    return {"columns": out, "method": result.method, "dimension": result.dimension,
            "quality_names": result.quality_names}


def _spread3(v: np.ndarray) -> np.ndarray:
    """The low 21 bits of ``v`` spread to every third bit (the library's Morton key)."""
    x = v.astype(np.uint64) & np.uint64(0x1F_FFFF)
    for shift, mask in ((32, 0x001F_0000_0000_FFFF), (16, 0x001F_0000_FF00_00FF),
                        (8, 0x100F_00F0_0F00_F00F), (4, 0x10C3_0C30_C30C_30C3),
                        (2, 0x1249_2492_4924_9249)):
        x = (x | (x << np.uint64(shift))) & np.uint64(mask)
    return x


def _merge(pieces: List[Optional[Dict[str, Any]]], shape: Tuple[int, ...]) -> GridResult:
    """The pieces' samples in the library's order: tiles of ``TILE`` points per axis, a volume's
    in Morton order of their tile coordinates (x in the lowest bit), as the sparse grid a volume
    is estimated on keeps them, a 2D grid's in grid order (x fastest); points x fastest within a
    tile."""
    found = [p for p in pieces if p is not None]
    if not found:
        raise ValueError("empty input: no surface point in the grid (phi changes sign nowhere and is zero nowhere)")
    names = found[0]["columns"].keys()
    columns = {n: np.concatenate([p["columns"][n] for p in found]) for n in names}
    index = columns["grid_index"][:, : len(shape)]
    tile = index // TILE
    local_key = np.zeros(len(index), dtype=np.int64)
    for axis in reversed(range(len(shape))):
        local_key = local_key * TILE + index[:, axis] % TILE
    if len(shape) == 3:
        tile_key = _spread3(tile[:, 0]) | (_spread3(tile[:, 1]) << np.uint64(1)) | (_spread3(tile[:, 2]) << np.uint64(2))
    else:
        tile_key = tile[:, 1] * -(-shape[0] // TILE) + tile[:, 0]
    order = np.lexsort((local_key, tile_key))
    columns = {n: v[order] for n, v in columns.items()}
    first = found[0]
    return GridResult(columns, first["method"], first["dimension"], first["quality_names"])


def curvature_grid(
    darr: Any,
    spacing: float,
    origin: Sequence[float],
    axes: str = "xyz",
    *,
    method: str = "general",
    clamp_to_resolution: bool = False,
    offset_correction: bool = True,
    sampling: str = "crossing",
) -> LazyGridResult:
    """``curvkit.curvature_grid`` over a 2D or 3D ``dask.array`` of φ, lazily, with the same
    arguments. Chunks thinner than a block along an axis are merged with their neighbour
    first (the answer does not depend on the chunking)."""
    if not isinstance(darr, da.Array):
        darr = da.asarray(darr)
    if darr.ndim not in (2, 3):
        raise ValueError(f"phi must be a 2D or 3D array, got shape {darr.shape}")
    if darr.dtype.kind not in "biuf":
        raise ValueError(f"phi must hold real numbers, got dtype {darr.dtype}")
    if axes == "zyx":
        darr = darr.transpose()
    elif axes != "xyz":
        raise ValueError(f'axes must be "xyz" (phi[i, j, k], axis 0 is x) or "zyx" (phi[k, j, i]), got {axes!r}')
    origin = _origin(origin, darr.ndim)
    if origin.shape != (darr.ndim,):
        raise ValueError(f"origin must have {darr.ndim} coordinates for a {darr.ndim}D array, got {origin.shape[0]}")
    spacing = float(spacing)
    darr = darr.rechunk(tuple(_merged_chunks(c) for c in darr.chunks))
    options = dict(method=method, clamp_to_resolution=bool(clamp_to_resolution),
                   offset_correction=bool(offset_correction), sampling=sampling)
    halo = STENCIL_HALO
    overlapped = da.overlap.overlap(darr, depth={a: halo for a in range(darr.ndim)},
                                    boundary={a: "none" for a in range(darr.ndim)})
    starts = [np.concatenate([[0], np.cumsum(c)[:-1]]) for c in darr.chunks]
    blocks = overlapped.to_delayed()
    piece = dask.delayed(_piece, pure=True)
    pieces = []
    for block_index in itertools.product(*(range(len(c)) for c in darr.chunks)):
        start, owned = [], []
        for axis, b in enumerate(block_index):
            chunk_start = int(starts[axis][b])
            size = darr.chunks[axis][b]
            block_start = max(chunk_start - halo, 0)
            start.append(block_start)
            owned.append((chunk_start - block_start, chunk_start - block_start + size))
        pieces.append(piece(blocks[block_index], start, owned, spacing, origin, options))
    merged = dask.delayed(_merge, pure=True)(pieces, tuple(darr.shape))
    return LazyGridResult(merged, origin, spacing)


class LazyDetection(_Lazy):
    """What ``detect`` returns: ``compute()`` gives a ``curvkit.Detection`` whose ``field`` is
    the merged ``GridResult`` with the detection's columns added."""


_DETECTION_COLUMNS = ("feature_markers", "region_id", "surface_type", "shape_index", "curvedness")


def _detect(result: GridResult, origin: np.ndarray, spacing: float, keywords: Dict[str, Any]) -> Any:
    """The reduce step of ``detect``: the library's detection on the merged samples."""
    from . import Detection, detect as detect_one

    c = {name: np.ascontiguousarray(values) for name, values in result.to_dict().items()}
    directions = None
    if "principal_direction_1" in c:
        directions = (c["principal_direction_1"], c["principal_direction_2"])
    frame = np.zeros(3)
    frame[: len(origin)] = origin
    field = _curvkit.grid_field(
        method=result.method, dimension=result.dimension, origin=tuple(float(v) for v in frame),
        spacing=float(spacing), positions=c["positions"], normals=c["normals"],
        mean=c["mean_curvature"], gaussian=c["gaussian_curvature"], first=c["principal_curvature_1"],
        second=c["principal_curvature_2"], quality=c["quality"].astype(np.uint32),
        grid_index=c["grid_index"].astype(np.int64), directions=directions,
        sample_positions=c.get("sample_position"))
    found = detect_one(field, **keywords)
    columns = result.to_dict()
    for name in _DETECTION_COLUMNS:
        columns[name] = np.array(found.field[name])
    return Detection(GridResult(columns, result.method, result.dimension, result.quality_names), found.regions)


def detect(lazy: LazyGridResult, **keywords: Any) -> LazyDetection:
    """``curvkit.detect`` on the result of ``curvature_grid``, with the same keywords.

    The curvature runs chunk by chunk on the workers as ``curvature_grid`` runs it; detection
    then runs once, in a reduce step, on the merged samples with the whole grid's frame. Those
    samples are the whole grid's, value for value, so the flags, the automatic threshold's
    statistic, the regions' components across chunk borders and the boxes are one machine's:
    the reduce holds the surface's samples (about 120 bytes each), never the volume.

    >>> import dask.array as da, numpy as np, curvkit, curvkit.dask
    >>> x = np.linspace(-3, 3, 61)
    >>> X, Y, Z = np.meshgrid(x, x, x, indexing="ij")
    >>> cube = np.maximum(np.maximum(abs(X), abs(Y)), abs(Z)) - 2.0
    >>> lazy = curvkit.dask.curvature_grid(da.from_array(cube, chunks=16), 0.1, (-3, -3, -3))
    >>> found = curvkit.dask.detect(lazy).compute()
    >>> one = curvkit.detect(curvkit.curvature_grid(cube, 0.1, (-3, -3, -3)))
    >>> bool(np.array_equal(found.field.region_id, one.field.region_id)), found.regions == one.regions
    (True, True)
    """
    if not isinstance(lazy, LazyGridResult):
        raise ValueError(f"detect takes what curvkit.dask.curvature_grid returns, got {type(lazy).__name__}")
    import inspect

    from . import detect as detect_one

    try:
        inspect.signature(detect_one).bind(None, **keywords)
    except TypeError as error:
        raise ValueError(f"detect: {error}") from None
    reduced = dask.delayed(_detect, pure=True)(lazy.to_delayed(), lazy.origin, lazy.spacing, keywords)
    return LazyDetection(reduced)
