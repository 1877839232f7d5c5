"""The Dask face on a LocalCluster of worker processes: the same samples, in the same order,
with the same values as one call on the whole array, whatever the chunking."""

import numpy as np
import pytest

da = pytest.importorskip("dask.array")
distributed = pytest.importorskip("distributed")

import curvkit  # noqa: E402
import curvkit.dask  # noqa: E402
from conftest import sphere_grid  # noqa: E402


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       dashboard_address=None)
    with distributed.Client(cluster) as c:
        yield c
    cluster.close()


def assert_same(lazy, whole):
    result = lazy.compute()
    assert len(result) == len(whole) and result.names == whole.names
    for name in whole.names:
        if whole[name].dtype.kind == "f":
            # positions are origin + index·Δx summed from each block's own origin: equal to
            # rounding; every curvature reads the same values
            np.testing.assert_allclose(result[name], whole[name], rtol=0, atol=1e-12, err_msg=name)
        else:
            np.testing.assert_array_equal(result[name], whole[name], err_msg=name)


@pytest.mark.parametrize("chunks", [(16, 16, 16), (13, 20, 9), (30, 31, 61), (1, 61, 61), (61, 2, 7)])
def test_chunked_sphere_equals_the_whole_grid(client, chunks):
    phi, origin = sphere_grid(radius=2.0, spacing=0.1)  # 61³, centre on a chunk corner for 16 and 30
    darr = da.from_array(phi, chunks=chunks)
    assert darr.npartitions >= 4
    whole = curvkit.curvature_grid(phi, 0.1, origin)
    assert_same(curvkit.dask.curvature_grid(darr, 0.1, origin), whole)


def test_methods_2d_and_axis_order(client):
    phi, origin = sphere_grid(radius=1.3, spacing=0.1, half=2.0)
    darr = da.from_array(phi, chunks=(8, 11, 7))
    for method in ("shape-operator", "variation-of-normal"):
        whole = curvkit.curvature_grid(phi, 0.1, origin, method=method)
        assert_same(curvkit.dask.curvature_grid(darr, 0.1, origin, method=method), whole)
    zyx = np.ascontiguousarray(phi.transpose(2, 1, 0))
    assert_same(curvkit.dask.curvature_grid(da.from_array(zyx, chunks=9), 0.1, origin, axes="zyx"),
                curvkit.curvature_grid(phi, 0.1, origin))
    x = np.arange(-2, 2.001, 0.05)
    X, Y = np.meshgrid(x, x, indexing="ij")
    circle = np.hypot(X - 0.3, Y) - 1.0
    assert_same(curvkit.dask.curvature_grid(da.from_array(circle, chunks=(20, 17)), 0.05, (-2, -2)),
                curvkit.curvature_grid(circle, 0.05, (-2, -2)))


def test_no_surface_and_bad_input(client):
    with pytest.raises(ValueError, match="empty input"):
        curvkit.dask.curvature_grid(da.ones((20, 20, 20), chunks=10), 0.1, (0, 0, 0)).compute()
    with pytest.raises(ValueError, match="origin is required"):
        curvkit.dask.curvature_grid(da.ones((20, 20, 20), chunks=10), 0.1, None)


@pytest.mark.parametrize("chunks", [(16, 16, 16), (13, 20, 9), (61, 2, 7)])
def test_detect_across_chunks_equals_one_machine(client, chunks):
    """Edges and corners of a cube cross chunk borders and corners; the regions' components,
    the automatic threshold and the boxes come out as on the whole grid."""
    x = np.arange(-3, 3.001, 0.1)
    X, Y, Z = np.meshgrid(x, x, x, indexing="ij")
    cube = np.maximum(np.maximum(abs(X - 0.05), abs(Y)), abs(Z + 0.05)) - 2.0
    origin = (-3, -3, -3)
    lazy = curvkit.dask.curvature_grid(da.from_array(cube, chunks=chunks), 0.1, origin)
    whole = curvkit.curvature_grid(cube, 0.1, origin)
    for keywords in ({}, {"threshold": "auto", "margin": 0.3}, {"detector": "normal-angle"}):
        found = curvkit.dask.detect(lazy, **keywords).compute()
        one = curvkit.detect(whole, **keywords)
        assert found.regions == one.regions, keywords
        assert len(found.regions["regions"]) >= 1
        for name in ("feature_markers", "region_id", "surface_type"):
            np.testing.assert_array_equal(found.field[name], one.field[name], err_msg=name)
        for name in ("shape_index", "curvedness"):
            np.testing.assert_allclose(found.field[name], one.field[name], rtol=0, atol=1e-12, err_msg=name)


def test_detect_refuses_what_is_not_a_lazy_result_or_a_keyword(client):
    phi, origin = sphere_grid(radius=1.3, spacing=0.1, half=2.0)
    with pytest.raises(ValueError, match="curvature_grid"):
        curvkit.dask.detect(phi)
    lazy = curvkit.dask.curvature_grid(da.from_array(phi, chunks=9), 0.1, origin)
    with pytest.raises(ValueError, match="treshold"):
        curvkit.dask.detect(lazy, treshold=1.0)


def test_docstring_examples_run(client):
    import doctest

    failures, tried = doctest.testmod(curvkit.dask, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert tried >= 10 and failures == 0
