"""Mean curvature of a mesh by libigl's Python route (issue 17's side-by-side): `cotmatrix` +
`massmatrix` (Voronoi), H = ½‖M⁻¹LV‖ signed by the vertex normal, against `curvkit curvature`
on the same file, whole command (read, connectivity and orientation, estimate, write).

    pip install libigl
    python3 scripts/compare/mesh_libigl.py MESH.ply [CURVKIT] [RUNS]

MESH.ply is read once with curvkit's Python reader when available, else with libigl's
`read_triangle_mesh`; libigl's time excludes reading. Prints the best of RUNS for both and the
median |H_igl − H_curvkit| relative to the median |H|, as a check that both computed the same
quantity.
"""

import subprocess
import sys
import tempfile
import time
from pathlib import Path

import igl
import numpy as np


def libigl_mean_curvature(v, f):
    laplacian = igl.cotmatrix(v, f)
    mass = igl.massmatrix(v, f, igl.MASSMATRIX_TYPE_VORONOI)
    hn = -(laplacian @ v) / mass.diagonal()[:, None]
    h = 0.5 * np.linalg.norm(hn, axis=1)
    normals = igl.per_vertex_normals(v, f)
    return np.where(np.einsum("ij,ij->i", hn, normals) < 0, -h, h)


def main():
    mesh = Path(sys.argv[1])
    binary = sys.argv[2] if len(sys.argv) > 2 else "curvkit"
    runs = int(sys.argv[3]) if len(sys.argv) > 3 else 3
    v, f = igl.read_triangle_mesh(str(mesh))
    v, f = np.ascontiguousarray(v, dtype=np.float64), np.ascontiguousarray(f, dtype=np.int64)
    igl_times = []
    for _ in range(runs):
        start = time.perf_counter()
        h_igl = libigl_mean_curvature(v, f)
        igl_times.append(time.perf_counter() - start)
    out = Path(tempfile.mkdtemp()) / "out.vtp"
    cmd_times = []
    for _ in range(runs):
        start = time.perf_counter()
        subprocess.run([binary, "curvature", str(mesh), "-o", str(out), "--quiet"], check=True)
        cmd_times.append(time.perf_counter() - start)
    print(f"{mesh.name}: {len(v)} vertices, {len(f)} faces")
    print(f"libigl cotmatrix + massmatrix + H: best {min(igl_times):.3f} s "
          f"({', '.join(f'{t:.3f}' for t in igl_times)})")
    print(f"curvkit curvature, whole command:  best {min(cmd_times):.3f} s "
          f"({', '.join(f'{t:.3f}' for t in cmd_times)})")
    try:
        import vtk
        from vtk.util.numpy_support import vtk_to_numpy

        reader = vtk.vtkXMLPolyDataReader()
        reader.SetFileName(str(out))
        reader.Update()
        h_ck = vtk_to_numpy(reader.GetOutput().GetPointData().GetArray("MeanCurvature"))
        scale = np.median(np.abs(h_ck))
        print(f"median |H_igl − H_curvkit| / median |H|: {np.median(np.abs(h_igl - h_ck)) / scale:.2e}")
    except ImportError:
        print("(vtk not installed: values not compared)")


if __name__ == "__main__":
    main()
