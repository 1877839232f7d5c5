"""How much longer the Python call takes than the same library work run by the `curvkit`
command, on a 1M-point cloud and a 1M-vertex mesh (issue 12: at most 10% longer).

The command's own timings (its summary's `time` line) give the Rust side without reading and
writing: for the cloud its `estimate` stage, for the mesh `connectivity` (building and orienting
the mesh, which `curvature_mesh` does too) plus `estimate`. Runs are interleaved, Python then
command, and the medians of RUNS each are compared. Build the command with the wheel's profile
so both run the same machine code:

    cargo build --profile wheel -p curvkit-cli
    python crates/curvkit-py/bench/overhead.py target/wheel/curvkit
"""

import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import curvkit

RUNS = 5


def command_seconds(binary, args, stages):
    out = subprocess.run([binary, *args], capture_output=True, text=True, check=True).stdout
    line = next(l for l in out.splitlines() if l.startswith("time "))
    found = dict((name, float(s)) for name, s in re.findall(r"(\w+) ([0-9.]+) s", line))
    return sum(found[s] for s in stages)


def compare(name, python_call, binary, args, stages):
    py, rust = [], []
    for _ in range(RUNS):
        start = time.perf_counter()
        python_call()
        py.append(time.perf_counter() - start)
        rust.append(command_seconds(binary, args, stages))
    p, r = statistics.median(py), statistics.median(rust)
    print(f"{name:8} python {p:.3f} s  rust {r:.3f} s  overhead {100 * (p / r - 1):+.1f}%  "
          f"(python runs {', '.join(f'{t:.3f}' for t in py)}; rust {', '.join(f'{t:.3f}' for t in rust)})")
    return p / r - 1


def main():
    binary = sys.argv[1] if len(sys.argv) > 1 else "curvkit"
    folder = Path(tempfile.mkdtemp())
    rng = np.random.default_rng(0)
    p = rng.normal(size=(1_000_000, 3))
    p /= np.linalg.norm(p, axis=1, keepdims=True)
    curvkit.write(folder / "cloud.ply", curvkit.PointCloud(p))
    cloud = curvkit.read(folder / "cloud.ply", points=True).positions
    # a sphere of about 1M vertices: marching cubes of a level set, as `curvkit convert` makes it
    subprocess.run([binary, "shape", "sphere", "--radius", "1", "--spacing", "0.00445", "-o", folder / "mesh.vti"],
                   check=True, capture_output=True)
    subprocess.run([binary, "convert", folder / "mesh.vti", "-o", folder / "mesh.ply"], check=True, capture_output=True)
    mesh = curvkit.read(folder / "mesh.ply")
    print(f"cloud {len(cloud)} points, mesh {len(mesh.vertices)} vertices")
    out = folder / "out.vtp"
    compare("cloud", lambda: curvkit.curvature_points(cloud), binary,
            ["curvature", folder / "cloud.ply", "--points", "-o", out], ["estimate"])
    compare("mesh", lambda: curvkit.curvature_mesh(mesh.vertices, mesh.faces), binary,
            ["curvature", folder / "mesh.ply", "-o", out], ["connectivity", "estimate"])


if __name__ == "__main__":
    main()
