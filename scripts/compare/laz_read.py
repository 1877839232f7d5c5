"""Reading speed of a large LAZ file: laspy with lazrs against curvkit's reader.

    python3 scripts/compare/laz_read.py FILE.laz [POINTS] [REPEATS]

Writes FILE.laz (POINTS, default 10^7, with crates/curvkit/tests/python/scan_inputs.py) unless it
exists, then times `laspy.read` REPEATS times (default 3; lazrs decompresses, on one thread or
on all as laspy's default backend chooses) and builds nothing else; run the curvkit side with
`cargo run --release -p curvkit --example scan_read -- FILE.laz REPEATS`.
"""

import os
import subprocess
import sys
import time

import laspy
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def main():
    path = sys.argv[1]
    points = int(sys.argv[2]) if len(sys.argv) > 2 else 10_000_000
    repeats = int(sys.argv[3]) if len(sys.argv) > 3 else 3
    if not os.path.exists(path):
        script = os.path.join(ROOT, "crates/curvkit/tests/python/scan_inputs.py")
        subprocess.run([sys.executable, script, "big-laz", path, str(points)], check=True)
    for backend in [laspy.LazBackend.Lazrs, laspy.LazBackend.LazrsParallel]:
        for _ in range(repeats):
            start = time.perf_counter()
            las = laspy.read(path, laz_backend=backend)
            # The scaled f64 coordinates, as curvkit produces them (laspy scales lazily).
            xyz = (np.asarray(las.x), np.asarray(las.y), np.asarray(las.z))
            seconds = time.perf_counter() - start
            n = len(xyz[0])
            print(f"laspy {backend.name} {n} points in {seconds:.3f} s ({n / seconds / 1e6:.2f} M points/s)")


if __name__ == "__main__":
    main()
