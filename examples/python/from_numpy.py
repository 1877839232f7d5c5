"""Curvature of a sphere given as NumPy arrays, as a level-set grid and as a point cloud
(from_mesh_libraries.py has meshes). Run: python examples/python/from_numpy.py"""

import numpy as np

import curvkit

R = 2.0
x = np.arange(-3, 3.05, 0.1)
X, Y, Z = np.meshgrid(x, x, x, indexing="ij")  # phi[i, j, k] is phi at origin + (i, j, k) * dx
grid = curvkit.curvature_grid(np.sqrt(X**2 + Y**2 + Z**2) - R, spacing=0.1, origin=(-3, -3, -3))

rng = np.random.default_rng(0)
p = rng.normal(size=(20000, 3))
p *= R / np.linalg.norm(p, axis=1, keepdims=True)
cloud = curvkit.curvature_points(p, k=20)

for name, result in [("grid", grid), ("cloud", cloud)]:
    valid = (result.quality & curvkit.QUALITY_INVALID) == 0
    print(f"{name:6} {len(result):6} samples  median H = {np.median(result.mean_curvature[valid]):.4f}"
          f"  (1/R = {1 / R})  median K = {np.median(result.gaussian_curvature[valid]):.4f}")
curvkit.write("sphere-curvature.vtp", grid)  # for ParaView: colour by MeanCurvature
print("wrote sphere-curvature.vtp;", "columns:", ", ".join(grid.names))
