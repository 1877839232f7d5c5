"""Level-set curvature of a chunked grid on a local Dask cluster of worker processes: the
result equals one call on the whole array. Needs `pip install dask distributed`."""

import dask.array as da
import numpy as np
from distributed import Client, LocalCluster

import curvkit
import curvkit.dask

if __name__ == "__main__":
    with LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as cluster, Client(cluster):
        x = np.arange(-4, 4.01, 0.05)
        X, Y, Z = np.meshgrid(x, x, x, indexing="ij")
        phi = da.from_array(np.sqrt(X**2 + Y**2 + Z**2) - 3.0, chunks=40)
        lazy = curvkit.dask.curvature_grid(phi, 0.05, (-4, -4, -4))
        result = lazy.compute()
        valid = (result.quality & curvkit.QUALITY_INVALID) == 0
        print(f"{phi.npartitions} chunks, {len(result)} samples, median H = "
              f"{np.median(result.mean_curvature[valid]):.4f} (1/R = {1 / 3:.4f})")
