"""Writes the OpenVDB inputs of tests/openvdb_vdb.rs with OpenVDB itself: Debian's
python3-openvdb (pyopenvdb, OpenVDB 10) and, for the compressions pyopenvdb cannot choose,
OpenVDB's vdb_tool (Debian's libopenvdb-tools). Run with Debian's /usr/bin/python3.

usage: openvdb_inputs.py DIR

Level sets of a sphere (createLevelSetSphere: radius 3, centre (0.3, -0.2, 0.1), voxel size
0.125, half width 3 voxels), as:
* blosc.vdb     pyopenvdb.write's default: Blosc and active-mask compression;
* half.vdb      the same grid saved as half floats;
* zip.vdb       zlib and active mask, by vdb_tool (OpenVDB does not zlib-compress grids of class
                `level set`, so this grid's class is `unknown`);
* none.vdb      no compression at all, by vdb_tool;
* tool.vdb      a sphere made and written (Blosc) by vdb_tool itself;
* translated.vdb  the sphere's values under an affine transform of scale 0.125 and a
                translation;
* narrow.vdb    the sphere with a band half width of 1.5 voxels, too narrow for the stencils;
* tiles.vdb     the sphere and an active cube of 16³ voxels of value 0.25, which OpenVDB stores
                as eight active tiles of 8³ voxels;
* two_grids.vdb a fog volume `density`, then the level set `sphere`;
* rotated.vdb, stretched.vdb  the sphere under a rotated and a non-uniform transform;
* vectors.vdb   a vector grid alone.

For each readable NAME.vdb, NAME_active.npy (n, 4): i, j, k and value of every active voxel as
pyopenvdb reads NAME.vdb back (tiles expanded). For the sphere also sphere_dense.npy, the
values of blosc.vdb's grid on its active bounding box grown by 2 voxels (axis 0 = x, inactive
voxels ±background), and sphere.json with that box's first index and the voxel size.
"""
import json
import os
import subprocess
import sys

import numpy as np
import pyopenvdb as vdb

out = sys.argv[1]
RADIUS, CENTRE, VOXEL, HALF_WIDTH = 3.0, (0.3, -0.2, 0.1), 0.125, 3.0


def path(name):
    return os.path.join(out, name)


def sphere(half_width=HALF_WIDTH):
    grid = vdb.createLevelSetSphere(
        radius=RADIUS, center=CENTRE, voxelSize=VOXEL, halfWidth=half_width
    )
    grid.name = "sphere"
    return grid


def vdb_tool(*args):
    subprocess.run(["vdb_tool", *args], check=True, capture_output=True)


def dump_active(name):
    grid = vdb.read(path(f"{name}.vdb"), "sphere")
    rows = []
    for item in grid.citerOnValues():
        lo, hi = item.min, item.max
        for i in range(lo[0], hi[0] + 1):
            for j in range(lo[1], hi[1] + 1):
                for k in range(lo[2], hi[2] + 1):
                    rows.append((i, j, k, item.value))
    np.save(path(f"{name}_active.npy"), np.array(rows, dtype=np.float64))


def dump_dense(grid):
    lo, hi = grid.evalActiveVoxelBoundingBox()
    first = [l - 2 for l in lo]
    shape = [h - l + 5 for l, h in zip(lo, hi)]
    dense = np.zeros(shape, dtype=np.float32)
    grid.copyToArray(dense, ijk=first)
    np.save(path("sphere_dense.npy"), dense)
    with open(path("sphere.json"), "w") as f:
        json.dump({"first_index": first, "spacing": VOXEL}, f)


def transformed(matrix, name):
    grid = sphere()
    grid.transform = vdb.createLinearTransform(matrix)
    vdb.write(path(f"{name}.vdb"), grids=[grid])


level_set = sphere()
vdb.write(path("blosc.vdb"), grids=[level_set])
dump_dense(level_set)

half = sphere()
half.saveFloatAsHalf = True
vdb.write(path("half.vdb"), grids=[half])

unknown = sphere()
unknown.gridClass = vdb.GridClass.UNKNOWN
vdb.write(path("unknown.vdb"), grids=[unknown])
vdb_tool("-read", path("unknown.vdb"), "-write", "codec=zip", path("zip.vdb"))
vdb_tool("-read", path("blosc.vdb"), "-write", "codec=none", path("none.vdb"))
vdb_tool(
    "-sphere", f"radius={RADIUS}", f"voxel={VOXEL}", "center=(0.3,-0.2,0.1)",
    "-write", "codec=blosc", path("tool.vdb"),
)

transformed(
    [[VOXEL, 0, 0, 0], [0, VOXEL, 0, 0], [0, 0, VOXEL, 0], [0.5, -0.25, 2.0, 1]], "translated"
)
c, s = np.cos(0.3), np.sin(0.3)
transformed(
    [[c * VOXEL, s * VOXEL, 0, 0], [-s * VOXEL, c * VOXEL, 0, 0], [0, 0, VOXEL, 0], [0, 0, 0, 1]],
    "rotated",
)
transformed(
    [[VOXEL, 0, 0, 0], [0, VOXEL, 0, 0], [0, 0, 2 * VOXEL, 0], [0, 0, 0, 1]], "stretched"
)

vdb.write(path("narrow.vdb"), grids=[sphere(half_width=1.5)])

tiles = sphere()
tiles.fill((64, 64, 64), (79, 79, 79), 0.25, True)
vdb.write(path("tiles.vdb"), grids=[tiles])

density = vdb.FloatGrid()
density.name = "density"
density.gridClass = vdb.GridClass.FOG_VOLUME
density.fill((0, 0, 0), (7, 7, 7), 0.5)
vdb.write(path("two_grids.vdb"), grids=[density, sphere()])

vectors = vdb.Vec3SGrid()
vectors.name = "velocity"
vectors.fill((0, 0, 0), (7, 7, 7), (1, 0, 0))
vdb.write(path("vectors.vdb"), grids=[vectors])

for name in ["blosc", "half", "zip", "none", "tool", "translated", "narrow", "tiles",
             "two_grids"]:
    dump_active(name)
print("ok:", out)
