"""Shared helpers: the ``curvkit`` command as the reference the Python module must agree with,
and the analytic shapes the tests run on."""

import os
import pathlib
import shutil
import subprocess

import numpy as np
import pytest

import curvkit

REPO = pathlib.Path(__file__).resolve().parents[3]


def _cli_path():
    """The command built by ``cargo build -p curvkit-cli`` (``.ci/run`` builds it before the
    Python tests), or ``CURVKIT_BIN``."""
    if os.environ.get("CURVKIT_BIN"):
        return pathlib.Path(os.environ["CURVKIT_BIN"])
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    for profile in ("debug", "release"):
        candidate = target / profile / "curvkit"
        if candidate.exists():
            return candidate
    return shutil.which("curvkit")


@pytest.fixture(scope="session")
def cli():
    """Runs ``curvkit ARGS…`` and returns its completed process; fails on a non-zero exit."""
    path = _cli_path()
    if path is None:
        if os.environ.get("CI"):
            pytest.fail("the curvkit command is not built: cargo build -p curvkit-cli")
        pytest.skip("the curvkit command is not built (cargo build -p curvkit-cli)")

    def run(*args, check=True):
        done = subprocess.run([str(path), "--quiet", *map(str, args)], capture_output=True, text=True)
        if check and done.returncode != 0:
            raise AssertionError(f"curvkit {' '.join(map(str, args))}: {done.stderr}")
        return done

    return run


def cli_columns(path):
    """A ``.vtp`` written by ``curvkit curvature`` as the columns the Python result has, read
    through the library's point reader (every point-data array as a per-component field)."""
    cloud = curvkit.read(path, points=True)
    f = cloud.fields
    out = {
        "positions": cloud.positions,
        "mean_curvature": f["MeanCurvature"],
        "gaussian_curvature": f["GaussianCurvature"],
        "principal_curvature_1": f["PrincipalCurvature1"],
        "principal_curvature_2": f["PrincipalCurvature2"],
        "quality": f["Quality"],
    }
    if cloud.normals is not None:
        out["normals"] = cloud.normals
    return out


def assert_same_as_cli(result, vtp):
    """Every column of ``result`` equals the command's, bit for bit; normals to 1e-12, since
    the reader normalises them again."""
    reference = cli_columns(vtp)
    assert len(result) == len(reference["mean_curvature"])
    for name, expected in reference.items():
        actual = np.asarray(result[name], dtype=np.float64)
        if name == "normals":
            valid = np.linalg.norm(actual, axis=1) > 0
            np.testing.assert_allclose(actual[valid], expected[valid], rtol=0, atol=1e-12, err_msg=name)
        else:
            np.testing.assert_array_equal(actual, expected, err_msg=name)


def sphere_grid(radius=2.0, spacing=0.1, half=3.0):
    x = np.arange(-half, half + spacing / 2, spacing)
    X, Y, Z = np.meshgrid(x, x, x, indexing="ij")
    return np.sqrt(X**2 + Y**2 + Z**2) - radius, (-half, -half, -half)


def sphere_points(n=5000, radius=2.0, seed=7):
    p = np.random.default_rng(seed).normal(size=(n, 3))
    return radius * p / np.linalg.norm(p, axis=1, keepdims=True)
