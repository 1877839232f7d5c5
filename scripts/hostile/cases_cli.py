"""Hostile inputs of the CLI's part of issue 16, for scripts/hostile/run.py.

Each case writes its input into `tmp` and returns the curvkit arguments (without the binary).
"""

import pathlib

import numpy as np


def _sphere_cloud(path: pathlib.Path, n: int) -> None:
    """n points on the unit sphere, as XYZ text."""
    rng = np.random.default_rng(16)
    points = rng.normal(size=(n, 3))
    points /= np.linalg.norm(points, axis=1, keepdims=True)
    np.savetxt(path, points, fmt="%.17g")


def _sphere_npy(path: pathlib.Path, n: int) -> None:
    """A signed distance to a sphere on an n³ grid of spacing 1."""
    x = np.arange(n) - (n - 1) / 2
    gx, gy, gz = np.meshgrid(x, x, x, indexing="ij")
    np.save(path, np.sqrt(gx**2 + gy**2 + gz**2) - n / 3)


def missing_output_folder(tmp: pathlib.Path) -> list[str]:
    """A missing output folder is reported before the 100k-point estimate, not after it."""
    _sphere_cloud(tmp / "cloud.xyz", 100_000)
    return ["curvature", str(tmp / "cloud.xyz"), "-o", str(tmp / "no" / "such" / "out.vtp")]


def option_of_another_format(tmp: pathlib.Path) -> list[str]:
    """--array (an option of .vti files) on a .npy: exit 2 before reading."""
    _sphere_npy(tmp / "phi.npy", 64)
    return ["curvature", str(tmp / "phi.npy"), "--npy-origin", "0,0,0", "--npy-spacing", "1",
            "--array", "phi", "-o", str(tmp / "out.vtp")]


def npy_without_origin(tmp: pathlib.Path) -> list[str]:
    """.npy without --npy-origin: a usage error instead of a silent 0,0,0."""
    _sphere_npy(tmp / "phi.npy", 64)
    return ["curvature", str(tmp / "phi.npy"), "--npy-spacing", "1", "-o", str(tmp / "out.vtp")]


def wrong_output_extension(tmp: pathlib.Path) -> list[str]:
    """-o out.txt: exit 2 before the estimate."""
    _sphere_cloud(tmp / "cloud.xyz", 100_000)
    return ["curvature", str(tmp / "cloud.xyz"), "-o", str(tmp / "out.txt")]


def output_over_input(tmp: pathlib.Path) -> list[str]:
    """The output path is the input under another spelling: refused, the input untouched."""
    _sphere_cloud(tmp / "cloud.xyz", 10_000)
    (tmp / "sub").mkdir()
    return ["normals", str(tmp / "cloud.xyz"), "-o", str(tmp / "sub" / ".." / "cloud.xyz")]


def radius_without_neighbours(tmp: pathlib.Path) -> list[str]:
    """--radius holding no neighbours on a 100k cloud: 0 valid samples, with the radius hint."""
    _sphere_cloud(tmp / "cloud.xyz", 100_000)
    return ["curvature", str(tmp / "cloud.xyz"), "--radius", "1e-6", "-o", str(tmp / "out.vtp")]


def no_extension(tmp: pathlib.Path) -> list[str]:
    """An input without extension: named as such, with --input-format suggested."""
    _sphere_cloud(tmp / "cloud", 1_000)
    return ["curvature", str(tmp / "cloud"), "-o", str(tmp / "out.vtp")]


def batch_with_a_failure(tmp: pathlib.Path) -> list[str]:
    """Three inputs, one missing: the others written, the failure listed, a summary table."""
    _sphere_cloud(tmp / "a.xyz", 20_000)
    _sphere_npy(tmp / "b.npy", 48)
    return ["curvature", str(tmp / "a.xyz"), str(tmp / "missing.ply"), str(tmp / "b.npy"),
            "--npy-origin", "0,0,0", "--npy-spacing", "1", "-O", str(tmp),
            "--summary", str(tmp / "summary.csv")]


def cases():
    for make in [missing_output_folder, option_of_another_format, npy_without_origin,
                 wrong_output_extension, output_over_input, radius_without_neighbours,
                 no_extension, batch_with_a_failure]:
        yield make.__name__, make
