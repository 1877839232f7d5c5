"""Curvature of trimesh, Open3D and PyVista meshes and clouds: curvkit takes their NumPy arrays.
Each part runs when its library is installed (pip install trimesh open3d pyvista)."""

import numpy as np

import curvkit


def report(name, result):
    valid = (result.quality & curvkit.QUALITY_INVALID) == 0
    print(f"{name:24} {len(result):7} samples, median H = {np.median(result.mean_curvature[valid]):.4f}")


try:
    import trimesh

    mesh = trimesh.creation.icosphere(subdivisions=5, radius=2.0)
    report("trimesh icosphere", curvkit.curvature_mesh(mesh.vertices, mesh.faces))
except ImportError:
    print("trimesh not installed")

try:
    import open3d as o3d

    mesh = o3d.geometry.TriangleMesh.create_sphere(radius=2.0, resolution=60)
    report("Open3D sphere (mesh)", curvkit.curvature_mesh(np.asarray(mesh.vertices), np.asarray(mesh.triangles)))
    cloud = mesh.sample_points_uniformly(number_of_points=20000)
    report("Open3D sphere (points)", curvkit.curvature_points(np.asarray(cloud.points)))
except ImportError:
    print("open3d not installed")

try:
    import pyvista as pv

    sphere = pv.Sphere(radius=2.0, theta_resolution=120, phi_resolution=120).triangulate()
    faces = sphere.faces.reshape(-1, 4)[:, 1:]  # PyVista stores [3, a, b, c] per triangle
    report("PyVista sphere", curvkit.curvature_mesh(sphere.points, faces))
except ImportError:
    print("pyvista not installed")
