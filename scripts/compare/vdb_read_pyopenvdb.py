#!/usr/bin/python3
"""Reading .vdb level sets: curvkit against OpenVDB's own reader (pyopenvdb.read) on the same
files.

Needs Debian's OpenVDB bindings for the system Python and vdb_tool
(`apt-get install -y python3-openvdb libopenvdb-tools`, then run with /usr/bin/python3):

    cargo build --release -p curvkit --example vdb_read
    /usr/bin/python3 scripts/compare/vdb_read_pyopenvdb.py DIR [RADIUS]

Writes into DIR (when missing) a level-set sphere of RADIUS voxels (default 364: about 10^7
active voxels at OpenVDB's half width of 3 voxels) with pyopenvdb, as Blosc (pyopenvdb's
default), half floats, zlib (vdb_tool; class `unknown`, since OpenVDB does not zlib-compress
level sets) and uncompressed (vdb_tool), then times, per file, the best of REPEATS reads
(environment variable, default 5) by pyopenvdb.read and by curvkit's example (file read and
parse into the sparse grid), and prints both and their ratio. pyopenvdb.read loads leaf
buffers lazily (OpenVDB's delayed loading), so it is also timed followed by grid.evalMinMax(),
which touches every value and so loads every leaf, less the time evalMinMax takes on a loaded
grid: that is the time to have the values in memory, as curvkit has them.
"""

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pyopenvdb as vdb

ROOT = Path(__file__).resolve().parents[2]
REPEATS = int(os.environ.get("REPEATS", "5"))


def write_inputs(out, radius):
    grid = vdb.createLevelSetSphere(radius=radius, center=(0, 0, 0), voxelSize=1.0, halfWidth=3.0)
    grid.name = "sphere"
    vdb.write(str(out / "blosc.vdb"), grids=[grid])
    half = grid.deepCopy()
    half.saveFloatAsHalf = True
    vdb.write(str(out / "half.vdb"), grids=[half])
    unknown = grid.deepCopy()
    unknown.gridClass = vdb.GridClass.UNKNOWN
    vdb.write(str(out / "unknown.vdb"), grids=[unknown])
    for codec, source in (("zip", "unknown"), ("none", "blosc")):
        subprocess.run(
            ["vdb_tool", "-read", str(out / f"{source}.vdb"), "-write", f"codec={codec}",
             str(out / f"{codec}.vdb")],
            check=True, capture_output=True,
        )


def pyopenvdb_seconds(path):
    """Best read time, best time to have every value loaded, the active voxel count."""
    read = loaded = float("inf")
    for _ in range(REPEATS):
        start = time.perf_counter()
        grid = vdb.read(str(path), "sphere")
        opened = time.perf_counter()
        grid.evalMinMax()
        touched = time.perf_counter()
        grid.evalMinMax()
        again = time.perf_counter()
        read = min(read, opened - start)
        loaded = min(loaded, (touched - start) - (again - touched))
    return read, loaded, grid.activeVoxelCount()


def main():
    out = Path(sys.argv[1])
    radius = float(sys.argv[2]) if len(sys.argv) > 2 else 364.0
    out.mkdir(parents=True, exist_ok=True)
    names = ["blosc", "half", "zip", "none"]
    if not all((out / f"{n}.vdb").exists() for n in names):
        write_inputs(out, radius)
    example = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target")) / "release/examples/vdb_read"
    for name in names:
        path = out / f"{name}.vdb"
        read, theirs, active = pyopenvdb_seconds(path)
        ours = json.loads(
            subprocess.run([str(example), str(path)], check=True, capture_output=True, text=True)
            .stdout
        )
        assert ours["active_voxels"] == active, (ours, active)
        print(
            f"{name}: {active} active voxels, {path.stat().st_size / 1e6:.1f} MB; "
            f"pyopenvdb.read {read:.3f} s, with every leaf loaded {theirs:.3f} s; "
            f"curvkit {ours['seconds']:.3f} s "
            f"(parse {ours['parse_seconds']:.3f} s); pyopenvdb / curvkit = {theirs / ours['seconds']:.2f}"
        )


main()
