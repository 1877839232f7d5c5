"""Dask on a grid larger than one worker may hold (issue 12): a sphere's signed distance on N³
points (default 800³ = 5.1 × 10⁸ voxels, 4.1 GB as float64), made lazily chunk by chunk, its
curvature computed by `curvkit.dask.curvature_grid` on a `LocalCluster` of 2 worker processes,
each limited to MEMORY (default 2 GB, half the grid), then compared with one process's
`curvkit.curvature_grid` on the whole array (which needs the whole grid in memory, and more).

    python crates/curvkit-py/bench/dask_memory.py [N] [MEMORY] [--no-single]

Prints the time, the workers' peak resident memory (from each worker's own
`resource.getrusage`), the one process's time and peak, and whether the two results agree
sample for sample. The one-process run is skipped with --no-single (it needs about 5 times
the grid's size in memory).
"""

import resource
import sys
import time

import dask.array as da
import numpy as np
from distributed import Client, LocalCluster

import curvkit
import curvkit.dask

RADIUS_FRACTION = 0.4


def sphere_block(block_info=None, spacing=None, half=None, radius=None):
    """φ of the sphere on one chunk, from the chunk's position in the whole array."""
    (i0, i1), (j0, j1), (k0, k1) = block_info[None]["array-location"]
    x, y, z = (-half + spacing * np.arange(a, b) for a, b in ((i0, i1), (j0, j1), (k0, k1)))
    X, Y, Z = np.meshgrid(x, y, z, indexing="ij", sparse=True)
    return np.sqrt(X**2 + Y**2 + Z**2) - radius


def peak_mib():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    n = int(args[0]) if args else 800
    memory = args[1] if len(args) > 1 else "2GB"
    half, chunk = 1.0, 160
    spacing = 2 * half / (n - 1)
    origin = (-half, -half, -half)
    phi = da.map_blocks(sphere_block, dtype=np.float64,
                        chunks=tuple(tuple(min(chunk, n - s) for s in range(0, n, chunk)) for _ in range(3)),
                        spacing=spacing, half=half, radius=RADIUS_FRACTION * 2 * half)
    print(f"grid {n}³ = {n**3:.3g} voxels ({n**3 * 8 / 1e9:.2f} GB as float64), {phi.npartitions} chunks, "
          f"workers limited to {memory} each")
    with LocalCluster(n_workers=2, threads_per_worker=1, memory_limit=memory,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        start = time.perf_counter()
        result = curvkit.dask.curvature_grid(phi, spacing, origin).compute()
        seconds = time.perf_counter() - start
        peaks = client.run(peak_mib)
    print(f"dask, 2 workers: {seconds:.1f} s, {len(result)} samples, worker peaks "
          + ", ".join(f"{p:.0f} MiB" for p in peaks.values()))
    if "--no-single" in sys.argv:
        return
    start = time.perf_counter()
    whole = phi.compute(scheduler="threads")
    single = curvkit.curvature_grid(whole, spacing, origin)
    single_seconds = time.perf_counter() - start
    print(f"one process: {single_seconds:.1f} s (making the array included), peak {peak_mib():.0f} MiB")
    same = len(single) == len(result) and all(
        np.array_equal(np.asarray(single[name]), np.asarray(result[name]))
        for name in ("grid_index", "mean_curvature", "gaussian_curvature", "quality"))
    print(f"same samples and values: {same}")


if __name__ == "__main__":
    main()
