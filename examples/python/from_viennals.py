"""Curvature of a ViennaLS level set from its values as a NumPy grid, and from its own .lvst
file. Needs `pip install viennals==5.10.0`.

ViennaLS stores a narrow band of defined points; `ToMesh` lists them with their values (in grid
units). Widened to 7 points with `Expand`, the band holds every value the curvature stencils of
the surface points read, so the dense grid can give the points outside it any value of the right
sign: here the sphere's own, since the example knows its shape.
"""

import os
import tempfile

import numpy as np

import curvkit

try:
    import viennals
    import viennals.d3 as vls
except ImportError:
    raise SystemExit("viennals is not installed: pip install viennals==5.10.0")

dx, centre, radius = 0.25, np.array([0.1, 0.2, 0.05]), 2.0
domain = vls.Domain(dx)
vls.MakeGeometry(domain, vls.Sphere(centre.tolist(), radius)).apply()

# 1. ViennaLS's own file, read as the command line reads it (its narrow band)
path = os.path.join(tempfile.mkdtemp(), "sphere.lvst")
vls.Writer(domain, path).apply()
band = curvkit.read(path)
print(f"{os.path.basename(path)}: {len(band.values)} defined points")

# 2. its values as a dense NumPy grid: phi[i, j, k] at origin + (i, j, k) * dx, world units
vls.Expand(domain, 7).apply()
mesh = viennals.Mesh()
vls.ToMesh(domain, mesh, True, False).apply()
index = np.rint(np.asarray(mesh.getNodes()) / dx).astype(np.int64)
data = mesh.getCellData()
values = next(np.asarray(data.getScalarData(i)) for i in range(data.getScalarDataSize())
              if data.getScalarDataLabel(i) == "LSValues")
lo = index.min(axis=0) - 1
shape = index.max(axis=0) - lo + 2
points = (np.indices(shape).reshape(3, -1).T + lo) * dx
phi = np.sign(np.linalg.norm(points - centre, axis=1) - radius).reshape(shape) * 100.0
phi[tuple((index - lo).T)] = values * dx
result = curvkit.curvature_grid(phi, dx, tuple(lo * dx))
valid = (result.quality & curvkit.QUALITY_INVALID) == 0
print(f"dense grid {phi.shape}: {len(result)} samples, median H = "
      f"{np.median(result.mean_curvature[valid]):.4f} (1/R = {1 / radius})")
