"""Curvature of point clouds, triangle meshes and level-set grids, from NumPy arrays.

A thin face over the curvkit library with the ``curvkit`` command's defaults: every function
takes arrays, runs the library with the GIL released (Ctrl-C stops it within half a second) and
returns a result whose columns are NumPy arrays named as the files name them, in snake_case.

>>> import numpy as np, curvkit
>>> x = np.linspace(-3, 3, 61)
>>> X, Y, Z = np.meshgrid(x, x, x, indexing="ij")
>>> phi = np.sqrt(X**2 + Y**2 + Z**2) - 2.0        # a sphere of radius 2, signed distance
>>> result = curvkit.curvature_grid(phi, spacing=0.1, origin=(-3, -3, -3))
>>> valid = (result.quality & curvkit.QUALITY_INVALID) == 0
>>> round(float(np.median(result.mean_curvature[valid])), 3)      # H = 1/R
0.5
>>> sorted(result.to_dict())[:3]
['gaussian_curvature', 'grid_index', 'level_set_value']

Conventions are the library's: normals point outward, a sphere of radius R has H = +1/R and
K = 1/R², curvatures are in inverse world units, and a sample whose values cannot be trusted
has zero values and a ``quality`` bit that says why (``result.quality_names``), never NaN.
"""

from __future__ import annotations

import dataclasses
import json
import os
from typing import Any, Callable, Dict, Optional, Sequence, Tuple, Union

import numpy as np

from . import _curvkit
from ._curvkit import CurvatureResult, NormalsResult, QUALITY_INVALID

__all__ = [
    "CurvatureResult",
    "Detection",
    "LevelSet",
    "Mesh",
    "NarrowBand",
    "NormalsResult",
    "PointCloud",
    "QUALITY_INVALID",
    "curvature_grid",
    "curvature_mesh",
    "curvature_points",
    "detect",
    "normals",
    "read",
    "write",
]

Progress = Optional[Callable[[str, int, int], Any]]


def _floats(array: Any, name: str, ndim: Optional[int] = None, columns: Sequence[int] = ()) -> np.ndarray:
    """``array`` as an aligned C-contiguous float64 array: the array itself when it is one
    already (no copy), otherwise a converted copy (an unaligned buffer, as a pickled array can
    arrive in a Dask worker, included). Refuses what is not a real number array, and shapes
    other than ``ndim`` axes with ``columns`` entries on the last, with a ValueError naming
    ``name``."""
    a = np.asarray(array)
    if a.dtype.kind not in "biuf":
        raise ValueError(f"{name} must hold real numbers, got dtype {a.dtype}")
    if ndim is not None and a.ndim != ndim:
        want = f"(n, {' or '.join(map(str, columns))})" if columns else f"{ndim} axes"
        raise ValueError(f"{name} must have shape {want}, got {a.shape}")
    if columns and a.shape[-1] not in columns:
        raise ValueError(f"{name} must have shape (n, {' or '.join(map(str, columns))}), got {a.shape}")
    return np.require(a, np.float64, ["C_CONTIGUOUS", "ALIGNED"])


def _indices(array: Any, name: str) -> np.ndarray:
    a = np.asarray(array)
    if a.dtype.kind not in "iu":
        raise ValueError(f"{name} must hold integer vertex indices, got dtype {a.dtype}")
    if a.ndim != 2 or a.shape[1] != 3:
        raise ValueError(f"{name} must have shape (m, 3), triangles over vertex indices, got {a.shape}")
    if a.dtype.kind == "u" and a.size and int(a.max()) > np.iinfo(np.int64).max:
        raise ValueError(f"{name} holds vertex index {int(a.max())}, beyond any mesh")
    return np.require(a, np.int64, ["C_CONTIGUOUS", "ALIGNED"])


def _origin(origin: Any, ndim: int) -> np.ndarray:
    if origin is None:
        raise ValueError(
            "origin is required: an array holds no coordinates, so give the world position of "
            "element [0, 0(, 0)] as origin=(x, y(, z))"
        )
    return _floats(origin, "origin", 1)


def _grid(phi: Any, axes: str) -> Tuple[np.ndarray, str]:
    """``phi`` as a C-contiguous float64 array and its axis order. A Fortran-ordered array (as
    ``read`` returns grids: a transposed view) goes in as its transpose with the axis order
    reversed, which is the same grid without a conversion."""
    a = np.asarray(phi)
    if a.dtype.kind not in "biuf":
        raise ValueError(f"phi must hold real numbers, got dtype {a.dtype}")
    if a.ndim not in (2, 3):
        raise ValueError(f"phi must be a 2D or 3D array, got shape {a.shape}")
    if (a.dtype == np.float64 and a.flags.aligned and not a.flags.c_contiguous and a.flags.f_contiguous
            and axes in ("xyz", "zyx")):
        return a.T, {"xyz": "zyx", "zyx": "xyz"}[axes]
    return np.require(a, np.float64, ["C_CONTIGUOUS", "ALIGNED"]), axes


def curvature_points(
    positions: Any,
    k: int = 20,
    degree: int = 2,
    normals: Any = None,
    *,
    radius: Optional[float] = None,
    orient: str = "auto",
    viewpoint: Optional[Sequence[float]] = None,
    progress: Progress = None,
) -> CurvatureResult:
    """Curvature of a point cloud: a least-squares jet of the height function per point over its
    ``k`` nearest neighbours (the point itself included), as ``curvkit curvature -k K --degree
    D`` computes it.

    positions: ``(n, 3)`` (or ``(n, 2)`` for a curve) coordinates. normals: optional ``(n, 3)``
    normals; with ``orient="auto"`` the result's normals are signed to agree with them,
    otherwise they are propagated outward over a minimum spanning tree. ``orient`` is one of
    ``"auto"``, ``"mst"``, ``"viewpoint"`` (toward ``viewpoint``), ``"input"``, ``"none"``.
    ``radius`` uses the neighbours within that distance, at most ``k`` of them. ``progress`` is
    called as ``progress(stage, done, total)`` from the calling thread.

    The result has ``principal_direction_1``/``_2``, ``jet_residual``, ``jet_condition``,
    ``neighbourhood_radius`` and ``surface_variation`` besides the curvatures.

    >>> import numpy as np, curvkit
    >>> rng = np.random.default_rng(1)
    >>> p = rng.normal(size=(4000, 3))
    >>> p *= 2.0 / np.linalg.norm(p, axis=1, keepdims=True)      # on a sphere of radius 2
    >>> r = curvkit.curvature_points(p, k=20)
    >>> round(float(np.median(r.mean_curvature)), 2), round(float(np.median(r.gaussian_curvature)), 2)
    (0.5, 0.25)
    """
    positions = _floats(positions, "positions", 2, (2, 3))
    if normals is not None:
        normals = _floats(normals, "normals", 2, (positions.shape[1],))
    return _curvkit.curvature_points(
        positions=positions,
        normals=normals,
        k=_count(k, "k"),
        radius=radius,
        degree=_count(degree, "degree"),
        orient=orient,
        viewpoint=_point(viewpoint),
        progress=progress,
    )


def normals(
    positions: Any,
    k: int = 20,
    normals: Any = None,
    *,
    radius: Optional[float] = None,
    orient: str = "auto",
    viewpoint: Optional[Sequence[float]] = None,
    jet_degree: Optional[int] = None,
    progress: Progress = None,
) -> NormalsResult:
    """Oriented normals of a point cloud alone (PCA of the ``k`` nearest neighbours, then the
    orientation), as ``curvkit normals`` computes them; ``jet_degree`` (1 to 4) refines each
    normal with a jet fit. The result has ``positions``, ``normals``, ``quality`` and
    ``surface_variation`` (PCL's unitless "curvature").

    >>> import numpy as np, curvkit
    >>> rng = np.random.default_rng(1)
    >>> p = rng.normal(size=(2000, 3))
    >>> p /= np.linalg.norm(p, axis=1, keepdims=True)
    >>> n = curvkit.normals(p)
    >>> bool(np.all(np.sum(n.normals * p, axis=1) > 0.99))        # outward on the unit sphere
    True
    """
    positions = _floats(positions, "positions", 2, (2, 3))
    if normals is not None:
        normals = _floats(normals, "normals", 2, (positions.shape[1],))
    return _curvkit.normals(
        positions=positions,
        normals=normals,
        k=_count(k, "k"),
        radius=radius,
        orient=orient,
        viewpoint=_point(viewpoint),
        jet_degree=None if jet_degree is None else _count(jet_degree, "jet_degree"),
        progress=progress,
    )


def curvature_mesh(
    vertices: Any,
    faces: Any,
    *,
    method: str = "auto",
    rings: Optional[int] = None,
    radius: Optional[float] = None,
    degree: Optional[int] = None,
    min_angle: Optional[float] = None,
    integrated: bool = False,
    keep_orientation: bool = False,
    progress: Progress = None,
) -> CurvatureResult:
    """Curvature at the vertices of a triangle mesh, as ``curvkit curvature mesh.ply`` computes
    it: the faces are first oriented consistently (each closed part outward; ``keep_orientation``
    keeps them as given), then ``method="auto"`` uses Meyer et al.'s discrete operators where a
    vertex's 1-ring is well shaped and a local fit elsewhere (those vertices carry the
    ``fitted`` quality bit); ``"operators"``, ``"fit"`` and ``"tensor"`` use one method alone.
    ``rings``, ``radius``, ``degree``, ``min_angle`` and ``integrated`` are the command's
    ``--rings``, ``--radius``, ``--degree``, ``--min-angle`` and ``--integrated``.

    vertices: ``(n, 3)`` floats; faces: ``(m, 3)`` integer vertex indices (trimesh's
    ``mesh.faces``, PyVista's ``mesh.faces.reshape(-1, 4)[:, 1:]`` for an all-triangle mesh).

    >>> import numpy as np, curvkit
    >>> t = (1 + 5 ** 0.5) / 2                                   # an icosahedron, radius √(1+t²)
    >>> v = np.array([[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t],
    ...               [0, -1, -t], [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]])
    >>> f = [[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4],
    ...      [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8],
    ...      [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]]
    >>> r = curvkit.curvature_mesh(v, f, method="operators", integrated=True)
    >>> round(float(r.integrated_gaussian_curvature.sum() / np.pi), 6)   # Gauss–Bonnet: 4π
    4.0
    """
    return _curvkit.curvature_mesh(
        vertices=_floats(vertices, "vertices", 2, (3,)),
        faces=_indices(faces, "faces"),
        method=method,
        rings=None if rings is None else _count(rings, "rings"),
        radius=radius,
        degree=None if degree is None else _count(degree, "degree"),
        min_angle=min_angle,
        integrated=bool(integrated),
        keep_orientation=bool(keep_orientation),
        progress=progress,
    )


def curvature_grid(
    phi: Any,
    spacing: float,
    origin: Sequence[float],
    axes: str = "xyz",
    *,
    method: str = "general",
    clamp_to_resolution: bool = False,
    offset_correction: bool = True,
    sampling: str = "crossing",
    progress: Progress = None,
) -> CurvatureResult:
    """Curvature of the zero level set of a 2D or 3D grid of φ (negative inside), as ``curvkit
    curvature phi.npy --npy-spacing DX --npy-origin X,Y,Z`` computes it.

    ``phi[i, j, k]`` is φ at ``origin + (i, j, k) * spacing`` (``np.meshgrid(..., indexing="ij")``);
    ``axes="zyx"`` for ``phi[k, j, i]`` (image stacks, ViennaLS's and VTK's x-fastest order
    read as C arrays). ``origin`` is required: an array holds no coordinates. ``method`` is
    ``"general"``, ``"shape-operator"`` or ``"variation-of-normal"``; ``sampling="viennals"``
    takes every point with |φ| ≤ Δx/2 as ViennaLS does; ``offset_correction=False`` reports the
    level set through each grid point instead of correcting it to φ = 0.

    The result's ``positions`` are on the surface, ``sample_position`` the grid points and
    ``level_set_value`` φ there. In 2D the curve's curvature is ``mean_curvature``.

    >>> import numpy as np, curvkit
    >>> x = np.linspace(-2, 2, 81)
    >>> X, Y = np.meshgrid(x, x, indexing="ij")
    >>> r = curvkit.curvature_grid(np.hypot(X, Y) - 1.0, spacing=0.05, origin=(-2, -2))
    >>> r.dimension, round(float(np.median(r.mean_curvature)), 3)    # a unit circle: κ = 1
    (2, 1.0)
    """
    phi, axes = _grid(phi, axes)
    return _curvkit.curvature_grid(
        phi=phi,
        spacing=float(spacing),
        origin=_origin(origin, phi.ndim),
        axes=axes,
        method=method,
        clamp_to_resolution=bool(clamp_to_resolution),
        offset_correction=bool(offset_correction),
        sampling=sampling,
        progress=progress,
    )


@dataclasses.dataclass(frozen=True)
class Detection:
    """What ``detect`` found: ``field``, the curvature result with the detection's columns
    added (``feature_markers`` 0/1, ``region_id`` from 1, 0 for none, ``surface_type``,
    ``shape_index``, ``curvedness``), which ``write`` writes as ``curvkit detect -o`` does; and
    ``regions``, the refinement regions and boxes as the dict the command's ``--regions`` JSON
    holds (schema: docs/regions.schema.json)."""

    field: CurvatureResult
    regions: Dict[str, Any]


def detect(
    result: CurvatureResult,
    *,
    detector: str = "curvature",
    threshold: Union[float, str, None] = None,
    cells: Optional[float] = None,
    gaussian_test: bool = True,
    angle: Optional[float] = None,
    box: Optional[int] = None,
    flat_tolerance: Optional[float] = None,
    flat_cells: Optional[float] = None,
    min_region: int = 1,
    margin: float = 0.0,
    box_efficiency: float = 0.7,
    max_box_size: int = 64,
    blocking_factor: int = 8,
    ratio: int = 2,
    base_spacing: Optional[float] = None,
    progress: Progress = None,
) -> Detection:
    """Feature flags, surface types and refinement regions of a curvature result, as ``curvkit
    detect`` finds them. ``detector`` is ``"curvature"`` (the default rule: a radius of
    curvature below ``cells`` sample spacings, 4 by default, or with ``threshold=T`` |H| > T or
    |K| > T², ``threshold="auto"`` for one derived from the field) or ``"normal-angle"`` (the
    baseline: a neighbour's normal more than ``angle`` degrees off, in a ``box`` of 3 or 5).
    The other keywords are the command's options of the same names (``gaussian_test=False`` is
    ``--no-gaussian-test``); options of the other detector raise ``ValueError``.

    >>> import numpy as np, curvkit
    >>> x = np.linspace(-3, 3, 61)
    >>> X, Y, Z = np.meshgrid(x, x, x, indexing="ij")
    >>> cube = np.maximum(np.maximum(abs(X), abs(Y)), abs(Z)) - 2.0   # edges and corners
    >>> found = curvkit.detect(curvkit.curvature_grid(cube, spacing=0.1, origin=(-3, -3, -3)))
    >>> flagged = found.field.feature_markers == 1
    >>> bool(flagged.any()), bool(flagged.all())
    (True, False)
    >>> found.regions["regions"][0]["id"]
    1
    """
    if not isinstance(result, CurvatureResult):
        raise ValueError(f"detect takes a CurvatureResult, got {type(result).__name__}")
    if detector not in ("curvature", "normal-angle"):
        raise ValueError(f'detector must be "curvature" or "normal-angle", got {detector!r}')
    auto = isinstance(threshold, str)
    if auto and threshold != "auto":
        raise ValueError(f'threshold must be a number or "auto", got {threshold!r}')
    optional = lambda v: None if v is None else float(v)  # noqa: E731
    field, regions = _curvkit.detect(
        field=result,
        normal_angle=detector == "normal-angle",
        threshold=None if auto else optional(threshold),
        auto_threshold=auto,
        cells=optional(cells),
        gaussian_test=bool(gaussian_test),
        angle=optional(angle),
        box_size=None if box is None else _count(box, "box"),
        flat_tolerance=optional(flat_tolerance),
        flat_cells=optional(flat_cells),
        min_region=_count(min_region, "min_region"),
        margin=float(margin),
        box_efficiency=float(box_efficiency),
        max_box_size=_count(max_box_size, "max_box_size"),
        blocking_factor=_count(blocking_factor, "blocking_factor"),
        ratio=_count(ratio, "ratio"),
        base_spacing=optional(base_spacing),
        progress=progress,
    )
    return Detection(field, json.loads(regions))


def _count(value: Any, name: str) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name} must be a whole number, got {value!r}")
    if value < 0:
        raise ValueError(f"{name} must not be negative, got {value}")
    return int(value)


def _point(point: Optional[Sequence[float]]) -> Optional[Tuple[float, float, float]]:
    if point is None:
        return None
    p = _floats(point, "viewpoint", 1)
    if p.shape != (3,):
        raise ValueError(f"viewpoint must be (x, y, z), got {point!r}")
    return (float(p[0]), float(p[1]), float(p[2]))


@dataclasses.dataclass(frozen=True)
class PointCloud:
    """A point cloud as ``read`` returns it: ``(n, 3)`` positions (z = 0 in 2D), optional
    ``(n, 3)`` normals, the file's other per-point columns by name, and the dimension."""

    positions: np.ndarray
    normals: Optional[np.ndarray] = None
    fields: Dict[str, np.ndarray] = dataclasses.field(default_factory=dict)
    dimension: int = 3


@dataclasses.dataclass(frozen=True)
class Mesh:
    """A triangle mesh as ``read`` returns it: ``(n, 3)`` vertices and ``(m, 3)`` int64 faces
    (polygons fan-triangulated, STL corners welded)."""

    vertices: np.ndarray
    faces: np.ndarray


@dataclasses.dataclass(frozen=True)
class LevelSet:
    """A level-set grid as ``read`` returns it: ``phi[i, j, k]`` (axis 0 is x) at
    ``origin + (i, j, k) * spacing``; ``curvature_grid(g.phi, g.spacing, g.origin)`` takes it."""

    phi: np.ndarray
    spacing: float
    origin: Tuple[float, ...]


@dataclasses.dataclass(frozen=True)
class NarrowBand:
    """A ViennaLS ``.lvst`` file's defined points: ``(n, D)`` integer grid indices and their φ in
    world units, on a grid of ``spacing`` whose index 0 sits at ``origin``."""

    indices: np.ndarray
    values: np.ndarray
    spacing: float
    origin: Tuple[float, ...]


PathLike = Union[str, "os.PathLike[str]"]


def read(
    path: PathLike,
    *,
    points: bool = False,
    array: Optional[str] = None,
    origin: Optional[Sequence[float]] = None,
    spacing: Optional[float] = None,
    axes: str = "xyz",
    weld_tolerance: float = 1e-7,
) -> Union[PointCloud, Mesh, LevelSet, NarrowBand]:
    """Reads any file ``curvkit`` reads, by its extension: a ``PointCloud`` (``.xyz``, ``.csv``,
    ``.pts``, or the vertices of a ``.ply``/``.vtp``/``.vtu``/``.vtk`` with ``points=True``), a
    ``Mesh`` (``.ply``, ``.obj``, ``.stl``, ``.off``, ``.vtp``, ``.vtu``, ``.vtk``), a ``LevelSet``
    (``.vti``, ``.npy``, a legacy ``.vtk`` image) or a ``NarrowBand`` (``.lvst``). The options are
    the command's: ``array`` (``--array``), ``origin``/``spacing``/``axes`` for ``.npy``
    (``--npy-origin``, ``--npy-spacing``, ``--npy-axes``; origin required) and
    ``weld_tolerance`` for ``.stl``. A missing file raises ``FileNotFoundError``, a malformed
    one ``ValueError``, both with the command's message.

    >>> import curvkit, numpy as np, os, tempfile
    >>> folder = tempfile.mkdtemp()
    >>> phi = np.fromfunction(lambda i, j, k: np.sqrt((i-10.)**2 + (j-10.)**2 + (k-10.)**2) / 4 - 2, (21, 21, 21))
    >>> curvkit.write(os.path.join(folder, "sphere.vti"), curvkit.LevelSet(phi, 0.25, (0, 0, 0)))
    >>> g = curvkit.read(os.path.join(folder, "sphere.vti"))
    >>> g.phi.shape, g.spacing, bool(np.array_equal(g.phi, phi))
    ((21, 21, 21), 0.25, True)
    """
    kind, *parts = _curvkit.read(
        path=os.fspath(path),
        points=bool(points),
        array=array,
        origin=None if origin is None else [float(v) for v in origin],
        spacing=None if spacing is None else float(spacing),
        axes=axes,
        weld_tolerance=float(weld_tolerance),
    )
    if kind == "points":
        positions, normals_, fields, dimension = parts
        return PointCloud(positions, normals_, dict(fields), dimension)
    if kind == "mesh":
        return Mesh(*parts)
    if kind == "grid":
        phi, spacing_, origin_ = parts
        return LevelSet(phi, spacing_, tuple(origin_))
    indices, values, spacing_, origin_ = parts
    return NarrowBand(indices, values, spacing_, tuple(origin_))


def write(
    path: PathLike,
    result: Union[CurvatureResult, NormalsResult, PointCloud, Mesh, LevelSet],
    *,
    encoding: str = "appended",
    compress: bool = True,
    float32: bool = False,
    array: str = "phi",
) -> None:
    """Writes ``result`` as ``curvkit`` writes it, by the extension of ``path``: a curvature
    result as ``.vtp`` (every column as point data, the Quality bit names as field data, a
    mesh's triangles) or ``.ply``; a normals result or ``PointCloud`` as ``.xyz``, ``.csv``,
    ``.ply`` or ``.vtp``; a ``Mesh`` as ``.ply``, ``.obj``, ``.stl`` or ``.off``; a ``LevelSet``
    as ``.vti`` (``array`` names its point data) or ``.npy``. ``encoding``, ``compress`` and
    ``float32`` shape VTK files as ``--encoding``, ``--no-compress`` and ``--float32`` do. The
    file appears complete or not at all.
    """
    path = os.fspath(path)
    options = dict(encoding=encoding, compress=bool(compress), float32=bool(float32))
    if isinstance(result, (CurvatureResult, NormalsResult)):
        _curvkit.write_result(path=path, result=result, **options)
    elif isinstance(result, PointCloud):
        positions = _floats(result.positions, "positions", 2, (2, 3))
        if result.dimension == 2 and positions.shape[1] == 3:
            positions = np.ascontiguousarray(positions[:, :2])
        normals_ = None
        if result.normals is not None:
            normals_ = np.ascontiguousarray(
                _floats(result.normals, "normals", 2, (2, 3))[:, : positions.shape[1]]
            )
        fields = [(name, _floats(v, name, 1)) for name, v in result.fields.items()]
        _curvkit.write_points(path=path, positions=positions, normals=normals_, fields=fields, **options)
    elif isinstance(result, Mesh):
        _curvkit.write_mesh(
            path=path,
            vertices=_floats(result.vertices, "vertices", 2, (3,)),
            faces=_indices(result.faces, "faces"),
        )
    elif isinstance(result, LevelSet):
        phi, axes = _grid(result.phi, "xyz")
        _curvkit.write_grid(
            path=path,
            phi=phi,
            spacing=float(result.spacing),
            origin=_origin(result.origin, phi.ndim),
            axes=axes,
            array=array,
            **options,
        )
    else:
        raise ValueError(
            "write takes a CurvatureResult, NormalsResult, PointCloud, Mesh or LevelSet, got "
            f"{type(result).__name__}"
        )
