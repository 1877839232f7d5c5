"""Inputs of scripts/bench-cli.sh (issue 17): a 1M-vertex Fibonacci sphere mesh as binary PLY,
and the R = 50 sphere's full signed distance on a 433³ grid written by VTK's own XML writer
(Float64, zlib). The curvkit-written .vti comes from `curvkit shape` in the shell script.

Usage: python3 scripts/bench_cli_inputs.py DIR
"""

import os
import sys

import numpy as np


def fibonacci_sphere_ply(path, n=1_000_000, radius=1.0):
    """n points on the golden-angle spiral, triangulated by their convex hull (every point of a
    sphere is a hull vertex), written as little-endian binary PLY."""
    from scipy.spatial import ConvexHull

    i = np.arange(n, dtype=np.float64) + 0.5
    z = 1.0 - 2.0 * i / n
    r = np.sqrt(1.0 - z * z)
    theta = np.pi * (3.0 - np.sqrt(5.0)) * i
    points = np.column_stack((r * np.cos(theta), r * np.sin(theta), z)) * radius
    faces = ConvexHull(points).simplices.astype(np.int32)
    # The hull's triangles come in either orientation: make every one face outward.
    a, b, c = (points[faces[:, k]] for k in range(3))
    inward = np.einsum("ij,ij->i", np.cross(b - a, c - a), a) < 0
    faces[inward] = faces[inward][:, ::-1]
    header = (
        "ply\nformat binary_little_endian 1.0\n"
        f"element vertex {n}\nproperty double x\nproperty double y\nproperty double z\n"
        f"element face {len(faces)}\nproperty list uchar int vertex_indices\nend_header\n"
    )
    records = np.empty(len(faces), dtype=[("n", "u1"), ("v", "<i4", 3)])
    records["n"] = 3
    records["v"] = faces
    with open(path, "wb") as f:
        f.write(header.encode("ascii"))
        f.write(points.astype("<f8").tobytes())
        f.write(records.tobytes())


def vtk_sphere_vti(path, radius=50.0, spacing=0.25, points=433):
    """The full signed distance |x| − R on points³ grid points centred on the origin, written
    by vtkXMLImageDataWriter with its defaults (appended raw, zlib)."""
    import vtk
    from vtk.util.numpy_support import numpy_to_vtk

    half = (points - 1) / 2 * spacing
    axis = np.linspace(-half, half, points)
    z, y, x = np.meshgrid(axis, axis, axis, indexing="ij")
    phi = np.sqrt(x * x + y * y + z * z) - radius
    del x, y, z
    image = vtk.vtkImageData()
    image.SetDimensions(points, points, points)
    image.SetOrigin(-half, -half, -half)
    image.SetSpacing(spacing, spacing, spacing)
    array = numpy_to_vtk(phi.ravel(), deep=True, array_type=vtk.VTK_DOUBLE)
    array.SetName("phi")
    image.GetPointData().SetScalars(array)
    writer = vtk.vtkXMLImageDataWriter()
    writer.SetFileName(path)
    writer.SetInputData(image)
    writer.SetCompressorTypeToZLib()
    writer.Write()


def main():
    folder = sys.argv[1]
    os.makedirs(folder, exist_ok=True)
    ply = os.path.join(folder, "fibonacci-1m.ply")
    if not os.path.exists(ply):
        fibonacci_sphere_ply(ply)
    vti = os.path.join(folder, "sphere-vtk-433.vti")
    if not os.path.exists(vti):
        vtk_sphere_vti(vti)


if __name__ == "__main__":
    main()
