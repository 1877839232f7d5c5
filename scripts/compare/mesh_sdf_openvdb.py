#!/usr/bin/python3
"""Mesh -> narrow-band signed distance: curvkit against OpenVDB's createLevelSetFromPolygons.

Needs Debian's OpenVDB bindings for the system Python (`apt-get install -y python3-openvdb`,
then run with /usr/bin/python3) and numpy. First run the curvkit side, which times the
conversion and writes the mesh and a sample of its band:

    cargo run --release -p curvkit --example mesh_sdf -- icosphere:100 0.0087 3 /tmp/sdf
    /usr/bin/python3 scripts/compare/mesh_sdf_openvdb.py /tmp/sdf 0.0087 3

The script converts the same mesh (vertices.npy, triangles.npy) with OpenVDB at the same voxel
size and half-width (index (i, j, k) at world (i, j, k) * voxel size in both), takes the best
of REPEATS runs (environment variable, default 3), and prints both throughputs in band points
per second (curvkit's from timing.json) and in CPU seconds (all threads; a shared machine
distorts them less than wall time), and how the distances differ at curvkit's sampled band
points (band.npy) where OpenVDB's narrow band holds them. OpenVDB stores float32 and, outside the first voxel shell,
distances to the primitive its band dilation carried along, not always to the nearest one.
"""

import json
import os
import sys
import time
from pathlib import Path

import numpy as np
import pyopenvdb as vdb

REPEATS = int(os.environ.get("REPEATS", "3"))


def main() -> None:
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    out, voxel, half_width = Path(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3])
    points = np.load(out / "vertices.npy").astype(np.float32)
    triangles = np.load(out / "triangles.npy").astype(np.int32)
    transform = vdb.createLinearTransform(voxelSize=voxel)
    best, best_cpu = float("inf"), float("inf")
    for _ in range(REPEATS):
        start, cpu = time.perf_counter(), time.process_time()
        grid = vdb.FloatGrid.createLevelSetFromPolygons(
            points, triangles=triangles, transform=transform, halfWidth=half_width
        )
        best = min(best, time.perf_counter() - start)
        best_cpu = min(best_cpu, time.process_time() - cpu)
    active = grid.activeVoxelCount()
    curvkit = json.loads((out / "timing.json").read_text())
    print(f"mesh: {len(points)} vertices, {len(triangles)} triangles; voxel {voxel}, band {half_width}")
    print(
        f"OpenVDB: {active} active voxels in {best:.3f} s = {active / best:.3e} points/s, "
        f"{best_cpu:.2f} CPU s"
    )
    print(
        f"curvkit: {curvkit['band_points']} band points in {curvkit['seconds']:.3f} s = "
        f"{curvkit['points_per_second']:.3e} points/s, {curvkit['cpu_seconds']:.2f} CPU s"
    )
    print(
        f"speed-up curvkit / OpenVDB: wall {curvkit['points_per_second'] / (active / best):.2f}, "
        f"CPU per band point {(best_cpu / active) / (curvkit['cpu_seconds'] / curvkit['band_points']):.2f}"
    )

    band = np.load(out / "band.npy")
    accessor = grid.getConstAccessor()
    diffs, missing = [], 0
    for i, j, k, value in band:
        v, on = accessor.probeValue((int(i), int(j), int(k)))
        if on:
            diffs.append(v - value)
        else:
            missing += 1
    diffs = np.abs(np.array(diffs)) / voxel
    print(
        f"at {len(band)} sampled curvkit band points: {missing} not active in OpenVDB; "
        f"|difference| / voxel: median {np.median(diffs):.2e}, 99% {np.quantile(diffs, 0.99):.2e}, "
        f"max {diffs.max():.2e}"
    )


if __name__ == "__main__":
    main()
