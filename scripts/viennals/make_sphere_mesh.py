#!/usr/bin/env python3
"""Builds the marching-cubes sphere of curvkit's mesh-robustness test with ViennaLS.

Requirements (a virtual environment is enough):

    pip install viennals==5.10.0 numpy

Run from the repository root:

    python scripts/viennals/make_sphere_mesh.py [--out crates/curvkit/tests/data/viennals]

It makes a sphere of radius 10 centred at the origin on a grid of spacing 0.25 with
``MakeGeometry``, turns it into a triangle mesh with ``ToSurfaceMesh`` (ViennaLS's marching
cubes) and writes the mesh as ``sphere_r10_dx025_surface.ply``: binary little-endian PLY with
float32 vertex coordinates — the precision ViennaLS's own ``VTKWriter`` stores them in — and
the triangles in ViennaLS's order and winding.
"""

import argparse
import os

import numpy as np
import viennals
import viennals.d3 as vls

RADIUS = 10.0
SPACING = 0.25
EXTENT = 15.0


def sphere_mesh():
    bounds = (-EXTENT, EXTENT) * 3
    bc = [viennals.BoundaryConditionEnum.INFINITE_BOUNDARY] * 3
    domain = vls.Domain(bounds, bc, SPACING)
    vls.MakeGeometry(domain, vls.Sphere((0.0, 0.0, 0.0), RADIUS)).apply()
    mesh = viennals.Mesh()
    vls.ToSurfaceMesh(domain, mesh).apply()
    return np.asarray(mesh.getNodes(), dtype="<f4"), np.asarray(mesh.getTriangles(), dtype="<i4")


def write_ply(path, nodes, triangles):
    header = (
        "ply\nformat binary_little_endian 1.0\n"
        "comment ViennaLS 5.10.0 ToSurfaceMesh of MakeGeometry Sphere R = 10, grid delta 0.25\n"
        f"element vertex {len(nodes)}\nproperty float x\nproperty float y\nproperty float z\n"
        f"element face {len(triangles)}\nproperty list uchar int vertex_indices\nend_header\n"
    )
    faces = np.zeros(len(triangles), dtype=[("count", "u1"), ("index", "<i4", (3,))])
    faces["count"] = 3
    faces["index"] = triangles
    with open(path, "wb") as f:
        f.write(header.encode())
        f.write(nodes.tobytes())
        f.write(faces.tobytes())


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="crates/curvkit/tests/data/viennals")
    args = parser.parse_args()
    nodes, triangles = sphere_mesh()
    path = os.path.join(args.out, "sphere_r10_dx025_surface.ply")
    write_ply(path, nodes, triangles)
    radii = np.linalg.norm(nodes.astype(np.float64), axis=1)
    print(f"{path}: {len(nodes)} vertices, {len(triangles)} triangles, "
          f"|x| in [{radii.min():.6f}, {radii.max():.6f}]")


if __name__ == "__main__":
    main()
