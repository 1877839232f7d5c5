"""Peak memory of `curvkit curvature` on a dense volume far larger than its surface (issue 17):
a sphere's signed distance on an N³ float64 grid (default 1024³, 8 GiB), written slab by slab
through a NumPy memory map so that this script never holds it either, then estimated by
curvkit, which reads the file slab by slab into the tiles near the surface
(docs/performance.md, "Dense input"). Prints the file size, curvkit's summary with its
`--verbose` peak resident memory, and the wall time.

Not run by CI (it writes N³·8 bytes to DIR and takes about a minute at 1024³).

Usage: python3 scripts/dense_npy_memory.py CURVKIT_BINARY DIR [N]
"""

import os
import subprocess
import sys
import time

import numpy as np


def write_sphere(path, n, spacing, radius):
    """φ = |x| − R on n³ points centred on the origin, C order, axis 0 = x."""
    phi = np.lib.format.open_memmap(path, mode="w+", dtype=np.float64, shape=(n, n, n))
    coords = (np.arange(n) - (n - 1) / 2) * spacing
    y, z = np.meshgrid(coords, coords, indexing="ij")
    yz = y * y + z * z
    for i, x in enumerate(coords):
        phi[i] = np.sqrt(x * x + yz) - radius
    phi.flush()
    del phi
    return -(n - 1) / 2 * spacing


def main():
    binary, folder = sys.argv[1], sys.argv[2]
    n = int(sys.argv[3]) if len(sys.argv) > 3 else 1024
    spacing = 0.25
    radius = 0.4 * n * spacing
    os.makedirs(folder, exist_ok=True)
    path = os.path.join(folder, f"sphere-{n}.npy")
    start = time.perf_counter()
    origin = write_sphere(path, n, spacing, radius)
    print(f"wrote {path}: {os.path.getsize(path) / 2**30:.2f} GiB in "
          f"{time.perf_counter() - start:.1f} s (R = {radius}, Δx = {spacing})")
    command = [
        binary, "curvature", path,
        "--npy-spacing", str(spacing),
        "--npy-origin", f"{origin},{origin},{origin}",
        "-o", os.path.join(folder, f"sphere-{n}.vtp"),
        "--verbose",
    ]
    start = time.perf_counter()
    result = subprocess.run(command, capture_output=True, text=True, check=True)
    wall = time.perf_counter() - start
    print(result.stdout, end="")
    print("\n".join(line for line in result.stderr.splitlines() if "peak" in line))
    print(f"wall {wall:.1f} s")


if __name__ == "__main__":
    main()
