#!/usr/bin/env python3
"""Marching cubes: curvkit against scikit-image on the same signed-distance sphere.

Setup:  pip install scikit-image numpy
Run:    cargo build --release -p curvkit --example marching_cubes
        python3 scripts/compare/marching_cubes_skimage.py [RADIUS] [SPACING]

Builds the dense signed distance of a sphere of radius RADIUS (default 50) centred at the
origin on the grid x = i*SPACING (default 0.25) that curvkit's sparse sphere uses, runs
skimage.measure.marching_cubes (method='lewiner', level 0) on it (best of 3), and runs
curvkit's example on the sparse band of the same sphere. Throughput on both sides is counted
in curvkit's band (active) points per second, so the numbers compare the same surface: the
active count comes from the curvkit example. Prints both results and the ratio; area and
volume are compared with 4 pi R^2 and 4/3 pi R^3.

scikit-image works on the whole dense volume (it has no sparse input), which is part of what is
measured: that is the cost a user of it pays for the same surface.
"""
import json
import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from skimage import measure

ROOT = Path(__file__).resolve().parents[2]


def area_volume(verts, faces):
    a, b, c = verts[faces[:, 0]], verts[faces[:, 1]], verts[faces[:, 2]]
    cross = np.cross(b - a, c - a)
    area = 0.5 * np.linalg.norm(cross, axis=1).sum()
    volume = np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0
    return area, volume


def main():
    radius = float(sys.argv[1]) if len(sys.argv) > 1 else 50.0
    spacing = float(sys.argv[2]) if len(sys.argv) > 2 else 0.25
    example = ROOT / "target" / "release" / "examples" / "marching_cubes"
    if not example.exists():
        import os

        target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
        example = target / "release" / "examples" / "marching_cubes"
    curvkit = json.loads(
        subprocess.run([str(example), str(radius), str(spacing)], check=True,
                       capture_output=True, text=True).stdout)

    n = int(math.ceil((radius + 4 * spacing) / spacing))
    axis = np.arange(-n, n + 1) * spacing
    x, y, z = np.meshgrid(axis, axis, axis, indexing="ij", sparse=True)
    phi = (np.sqrt(x * x + y * y + z * z) - radius).astype(np.float32)
    best = math.inf
    for _ in range(3):
        start = time.perf_counter()
        verts, faces, _, _ = measure.marching_cubes(phi, level=0.0, spacing=(spacing,) * 3,
                                                    method="lewiner")
        best = min(best, time.perf_counter() - start)
    verts = verts + axis[0]
    area, volume = area_volume(verts, faces)
    # skimage orients its triangles toward decreasing values: flip the sign for the volume
    volume = abs(volume)
    exact_area, exact_volume = 4 * math.pi * radius ** 2, 4 / 3 * math.pi * radius ** 3
    band = curvkit["band_points"]
    skimage_rate = band / best
    print(json.dumps({
        "radius": radius, "spacing": spacing, "dense_points": int(phi.size), "band_points": band,
        "skimage": {"seconds": best, "band_points_per_second": skimage_rate,
                    "vertices": int(len(verts)), "triangles": int(len(faces)),
                    "area_error": area / exact_area - 1, "volume_error": volume / exact_volume - 1},
        "curvkit": {"seconds": curvkit["seconds"],
                    "band_points_per_second": curvkit["band_points_per_second"],
                    "vertices": curvkit["vertices"], "triangles": curvkit["triangles"],
                    "area_error": curvkit["area"] / exact_area - 1,
                    "volume_error": curvkit["volume"] / exact_volume - 1,
                    "closed_manifold": curvkit["closed_manifold"]},
        "speedup": curvkit["band_points_per_second"] / skimage_rate,
    }, indent=1))


if __name__ == "__main__":
    main()
