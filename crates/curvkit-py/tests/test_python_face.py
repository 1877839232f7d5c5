"""What the Python face adds over the library: conversions, exceptions, array lifetimes, the
GIL, Ctrl-C, progress, files, doctests."""

import doctest
import gc
import os
import signal
import threading
import time

import numpy as np
import pytest

import curvkit
from conftest import sphere_grid, sphere_points


# -- bad input raises, with the message saying what to fix -------------------------------------

@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: curvkit.curvature_points(np.zeros((10, 4))), r"positions must have shape \(n, 2 or 3\)"),
        (lambda: curvkit.curvature_points(np.zeros(30)), r"positions must have shape"),
        (lambda: curvkit.curvature_points(np.array([["a", "b", "c"]] * 30)), "must hold real numbers"),
        (lambda: curvkit.curvature_points(np.ones((30, 3), dtype=complex)), "must hold real numbers"),
        (lambda: curvkit.curvature_points(np.zeros((0, 3))), "empty input: the point cloud has no points"),
        (lambda: curvkit.curvature_points(np.full((30, 3), np.nan)), "position of point 0"),
        (lambda: curvkit.curvature_points(sphere_points(100), k=200), "invalid parameter `k`"),
        (lambda: curvkit.curvature_points(sphere_points(100), degree=7), "degree"),
        (lambda: curvkit.curvature_points(sphere_points(100), k=-1), "k must not be negative"),
        (lambda: curvkit.curvature_points(sphere_points(100), orient="up"), "orient must be"),
        (lambda: curvkit.curvature_points(sphere_points(100), orient="viewpoint"), "needs viewpoint"),
        (lambda: curvkit.curvature_points(sphere_points(100), normals=np.zeros((100, 3))), "normal of point 0 is zero"),
        (lambda: curvkit.curvature_points(sphere_points(100), normals=np.ones((99, 3))), "normal components for 100 points"),
        (lambda: curvkit.curvature_mesh(np.zeros((3, 3)), [[0, 1, 3]]), r"face 0 has vertex index 3, outside 0\.\.3"),
        (lambda: curvkit.curvature_mesh(np.zeros((3, 3)), [[0, 1, -1]]), "face 0 has vertex index -1"),
        (lambda: curvkit.curvature_mesh(np.zeros((3, 3)), [[0.0, 1.0, 2.0]]), "integer vertex indices"),
        (lambda: curvkit.curvature_mesh(np.zeros((3, 3)), np.zeros((0, 3), int)), "empty input"),
        (lambda: curvkit.curvature_mesh(np.zeros((3, 2)), [[0, 1, 2]]), r"vertices must have shape \(n, 3\)"),
        (lambda: curvkit.curvature_mesh(np.full((3, 3), np.inf), [[0, 1, 2]]), "finite"),
        (lambda: curvkit.curvature_mesh(np.eye(3), [[0, 1, 2]], method="general"), "method must be"),
        (lambda: curvkit.curvature_grid(np.zeros((5, 5, 5, 5)), 0.1, (0, 0, 0)), "2D or 3D array"),
        (lambda: curvkit.curvature_grid(np.zeros((2, 5, 5)), 0.1, (0, 0, 0)), "too small for the curvature stencil"),
        (lambda: curvkit.curvature_grid(np.ones((5, 5, 5)), 0.1, (0, 0, 0)), "empty input"),
        (lambda: curvkit.curvature_grid(np.full((5, 5, 5), np.nan), 0.1, (0, 0, 0)), r"value at grid index \(0, 0, 0\) is NaN"),
        (lambda: curvkit.curvature_grid(np.zeros((5, 5, 5)), -1.0, (0, 0, 0)), "spacing"),
        (lambda: curvkit.curvature_grid(np.zeros((5, 5, 5)), 0.1, None), "origin is required"),
        (lambda: curvkit.curvature_grid(np.zeros((5, 5, 5)), 0.1, (0, 0)), "origin must have 3 coordinates"),
        (lambda: curvkit.curvature_grid(np.zeros((5, 5, 5)), 0.1, (0, 0, 0), axes="yxz"), "axes must be"),
        (lambda: curvkit.normals(np.zeros((10, 3)), k=3, jet_degree=9), "jet_degree"),
    ],
)
def test_bad_input_raises_value_error(call, message):
    with pytest.raises(ValueError, match=message):
        call()


def test_missing_unknown_and_malformed_files(tmp_path):
    missing = tmp_path / "missing.ply"
    with pytest.raises(FileNotFoundError) as e:
        curvkit.read(missing)
    assert e.value.strerror.startswith(f"{missing}: ")
    assert e.value.filename == str(missing)
    with pytest.raises(ValueError, match=r"unknown file format `\.dae` \(curvkit knows \.vti"):
        curvkit.read(tmp_path / "mesh.dae")
    (tmp_path / "bad.ply").write_bytes(b"ply\nformat binary_little_endian 1.0\nelement vertex 9\n")
    with pytest.raises(ValueError, match=r"bad\.ply: PLY: header has no `end_header` line"):
        curvkit.read(tmp_path / "bad.ply")
    with pytest.raises(ValueError, match="give the world position of element"):
        np.save(tmp_path / "phi.npy", np.zeros((4, 4, 4)))
        curvkit.read(tmp_path / "phi.npy", spacing=1.0)
    with pytest.raises(OSError):
        curvkit.write(tmp_path / "no" / "such" / "folder.vtp", curvkit.curvature_points(sphere_points(200)))
    with pytest.raises(ValueError, match=r"cannot write curvature results as `\.obj`"):
        curvkit.write(tmp_path / "out.obj", curvkit.curvature_points(sphere_points(200)))


def test_the_messages_are_the_commands(cli, tmp_path):
    (tmp_path / "bad.off").write_text("OFF\n3 1 0\n0 0 0\n1 0 0\n")
    done = cli("curvature", tmp_path / "bad.off", "-o", tmp_path / "out.vtp", check=False)
    with pytest.raises(ValueError) as e:
        curvkit.read(tmp_path / "bad.off")
    assert done.stderr.strip() == f"curvkit: {e.value}"


# -- arrays in and out --------------------------------------------------------------------------

def test_results_outlive_their_inputs_and_share_memory_with_the_result():
    phi, origin = sphere_grid(spacing=0.2)
    result = curvkit.curvature_grid(phi, 0.2, origin)
    expected = result.mean_curvature.copy()
    del phi
    gc.collect()
    mean = result.mean_curvature
    assert mean.base is result and not mean.flags.writeable
    with pytest.raises(ValueError):
        mean[0] = 1.0
    del result
    gc.collect()
    np.testing.assert_array_equal(mean, expected)  # the view keeps the result alive
    points = sphere_points(500)
    r = curvkit.curvature_points(points.copy())
    del points
    gc.collect()
    assert np.all(np.isfinite(r.positions)) and r.positions.shape == (500, 3)


def test_result_object_columns_dict_and_quality_names():
    r = curvkit.curvature_points(sphere_points(1000))
    d = r.to_dict()
    assert list(d) == r.names
    assert r.names[:7] == ["positions", "mean_curvature", "gaussian_curvature", "principal_curvature_1",
                           "principal_curvature_2", "normals", "quality"]
    assert r["jet_residual"] is not None and "jet_residual" in r
    assert r.quality.dtype == np.uint32 and r.normals.shape == (1000, 3)
    assert r.quality_names["boundary"] == 1 and r.quality_names["fitted"] == 8192
    assert curvkit.QUALITY_INVALID == 6350
    with pytest.raises(AttributeError, match="no column `nope`"):
        r.nope
    with pytest.raises(KeyError):
        r["nope"]
    assert len(r) == 1000 and "1000 samples" in repr(r)


def test_strided_and_other_dtypes_are_converted():
    p = sphere_points(2000)
    wide = np.hstack([p, np.zeros((2000, 1))])[:, :3]  # not contiguous
    a = curvkit.curvature_points(p)
    b = curvkit.curvature_points(wide)
    np.testing.assert_array_equal(a.mean_curvature, b.mean_curvature)
    c = curvkit.curvature_points(p.tolist())
    np.testing.assert_array_equal(a.mean_curvature, c.mean_curvature)


# -- GIL, Ctrl-C, progress ----------------------------------------------------------------------

def test_progress_reports_every_stage_from_the_calling_thread():
    seen = []
    caller = threading.get_ident()
    curvkit.curvature_points(sphere_points(20000), progress=lambda *e: seen.append((threading.get_ident(), *e)))
    assert {t for t, *_ in seen} == {caller}
    stages = [s for _, s, *_ in seen]
    assert {"neighbours", "normals", "jets"} <= set(stages)
    for _, stage, done, total in seen:
        assert 0 <= done <= total
    assert any(done == total for _, s, done, total in seen if s == "jets")


def test_an_exception_in_the_progress_callback_stops_the_work():
    def fail(stage, done, total):
        raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here"):
        curvkit.curvature_points(sphere_points(20000), progress=fail)


def test_the_gil_is_released_while_rust_works():
    ticks = []
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    counter = threading.Thread(target=count)
    points = sphere_points(300_000)
    counter.start()
    start = time.perf_counter()
    curvkit.curvature_points(points)
    elapsed = time.perf_counter() - start
    stop.set()
    counter.join()
    during = [t for t in ticks if start <= t <= start + elapsed]
    # with the GIL held the counter would not run at all until the call returned
    assert len(during) > 0.3 * elapsed / 0.001 * 0.1, (len(during), elapsed)


def test_ctrl_c_stops_the_work_within_half_a_second():
    # The interrupt comes once the estimate is inside its parallel stages (the neighbour index
    # that precedes them is built in one piece and is not interruptible; docs/python.md).
    points = sphere_points(3_000_000)
    sent = []

    def progress(stage, done, total):
        if not sent and stage in ("normals", "jets"):
            sent.append(time.perf_counter())
            os.kill(os.getpid(), signal.SIGINT)

    # A process started in the background by a shell without job control inherits SIGINT
    # ignored, and Python then installs no KeyboardInterrupt handler: install it here.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            curvkit.curvature_points(points, progress=progress)
    finally:
        signal.signal(signal.SIGINT, previous)
    stopped = time.perf_counter()
    assert sent, "the work ended before the interrupt"
    assert stopped - sent[0] < 0.5, stopped - sent[0]


# -- files --------------------------------------------------------------------------------------

def test_every_writable_format_reads_back(tmp_path):
    p = sphere_points(500)
    cloud = curvkit.PointCloud(p, p / 2, {"intensity": np.arange(500.0)})
    for ext in ("xyz", "csv", "ply", "vtp"):
        path = tmp_path / f"cloud.{ext}"
        curvkit.write(path, cloud)
        back = curvkit.read(path, points=True)
        np.testing.assert_allclose(back.positions, p, rtol=1e-15, atol=0)
        np.testing.assert_allclose(back.normals, p / 2, atol=1e-15)
    t = (1 + 5**0.5) / 2
    v = np.array([[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t],
                  [0, -1, -t], [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]])
    f = np.array([[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4],
                  [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8],
                  [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]])
    for ext in ("ply", "obj", "off", "stl"):
        path = tmp_path / f"ico.{ext}"
        curvkit.write(path, curvkit.Mesh(v, f))
        back = curvkit.read(path)
        assert back.faces.shape == (20, 3) and back.vertices.shape == (12, 3)
        atol = 1e-6 if ext == "stl" else 0  # STL stores float32
        np.testing.assert_allclose(np.sort(back.vertices, axis=0), np.sort(v, axis=0), atol=atol)
    phi, origin = sphere_grid(spacing=0.25)
    for ext in ("vti", "npy"):
        path = tmp_path / f"phi.{ext}"
        curvkit.write(path, curvkit.LevelSet(phi, 0.25, origin))
        back = curvkit.read(path, origin=origin, spacing=0.25)
        np.testing.assert_array_equal(back.phi, phi)
        assert back.spacing == 0.25 and back.origin == origin
    normals = curvkit.normals(p)
    curvkit.write(tmp_path / "normals.xyz", normals)
    np.testing.assert_allclose(curvkit.read(tmp_path / "normals.xyz").normals, normals.normals, atol=1e-15)


def test_a_viennals_band_reads_as_its_defined_points(tmp_path):
    lvst = next(iter(sorted((curvkit_root() / "crates").rglob("*.lvst"))), None)
    if lvst is None:
        pytest.skip("no .lvst file in the repository")
    band = curvkit.read(lvst)
    assert isinstance(band, curvkit.NarrowBand)
    assert band.indices.shape[0] == band.values.shape[0] > 0


def curvkit_root():
    import pathlib

    return pathlib.Path(__file__).resolve().parents[3]


def test_docstring_examples_run():
    failures, tried = doctest.testmod(curvkit, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert tried > 5 and failures == 0


def test_column_names_are_the_file_names_in_snake_case():
    t = (1 + 5**0.5) / 2
    v = np.array([[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t],
                  [0, -1, -t], [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]])
    f = [[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4],
         [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8],
         [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]]
    mesh = curvkit.curvature_mesh(v, f, method="tensor", integrated=True)
    assert {"principal_direction_1", "principal_direction_2", "vertex_area"} <= set(mesh.names)
    fitted = curvkit.curvature_mesh(v, f, method="fit", integrated=True)
    assert {"integrated_mean_curvature", "integrated_gaussian_curvature"} <= set(fitted.names)
    phi, origin = sphere_grid(spacing=0.25)
    grid = curvkit.curvature_grid(phi, 0.25, origin)
    assert {"sample_position", "grid_index", "level_set_value"} <= set(grid.names)
    assert grid.grid_index.dtype == np.int64


def test_detect_refuses_options_of_the_other_detector_and_bad_values():
    phi, origin = sphere_grid(radius=1.5, spacing=0.125, half=2.5)
    result = curvkit.curvature_grid(phi, 0.125, origin)
    for keywords, words in [
        ({"angle": 20}, "normal-angle detector"),
        ({"detector": "normal-angle", "cells": 4}, "curvature detector"),
        ({"threshold": 1.0, "cells": 4}, "not both"),
        ({"threshold": -1.0}, "positive"),
        ({"threshold": "high"}, "auto"),
        ({"detector": "normal-angle", "angle": 200}, "between 0 and 180"),
        ({"detector": "normal-angle", "box": 4}, "3 or 5"),
        ({"gaussian_test": False}, "threshold"),
        ({"detector": "sobel"}, "detector"),
        ({"min_region": -1}, "negative"),
    ]:
        with pytest.raises(ValueError, match=words):
            curvkit.detect(result, **keywords)
    with pytest.raises(ValueError, match="CurvatureResult"):
        curvkit.detect(phi)
    # the source result is left as it was
    assert "feature_markers" not in result.names
