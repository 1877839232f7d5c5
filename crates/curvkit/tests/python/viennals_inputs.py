"""Writes the ViennaLS inputs of tests/viennals_lvst.rs with ViennaLS itself (viennals 5.10):
native `.lvst` level sets, the same level sets as dense `.npy` grids, and ViennaLS's own
curvatures.

usage: viennals_inputs.py DIR

Cases: a sphere (3D, infinite boundaries), a circle (2D, reflective in x), a trench (3D,
reflective in x and y, which the surface touches), and a sphere cut by the side of a domain
reflective in x (mirror_sphere) and of one periodic in x (periodic_sphere). For each case NAME:
* NAME_narrow.lvst  the level set as MakeGeometry leaves it (ViennaLS's default width);
* NAME.lvst         after Expand(WIDTH) and CalculateCurvatures (so it carries point data);
* NAME.vtu, NAME.vtk the same level set as ViennaLS exports it for ParaView (ToMesh +
                    VTKWriter, XML and VTK_LEGACY): every defined point as a vertex cell, φ in
                    the cell data LSValues beside MeanCurvatures and GaussianCurvatures;
* NAME.npy          φ·Δx of every defined point of NAME.lvst in a dense array (axis 0 = x)
                    spanning the defined points ±1, other points ±CLIP with the side of the
                    exact shape (they lie far outside the band);
* NAME.json         the dense array's first grid index, Δx, the defined-point count;
* NAME_viennals.npy (n, D + 2): index of each active point (|φ| ≤ ½), ViennaLS's
                    MeanCurvatures and GaussianCurvatures (K only in 3D, else 0) there.
"""
import json
import os
import sys

import numpy as np
import viennals
import viennals.d2 as d2
import viennals.d3 as d3

out = sys.argv[1]
WIDTH = 7
CLIP = 100.0
BC = viennals.BoundaryConditionEnum


def defined(vls, domain, dx, only_active):
    mesh = viennals.Mesh()
    vls.ToMesh(domain, mesh, True, only_active).apply()
    nodes = np.asarray(mesh.getNodes())
    dim = 3 if vls is d3 else 2
    index = np.rint(nodes[:, :dim] / dx).astype(np.int64)
    data = mesh.getCellData()
    arrays = {
        data.getScalarDataLabel(i): np.asarray(data.getScalarData(i))
        for i in range(data.getScalarDataSize())
    }
    return index, arrays


def export(vls, domain, name, dx, exact):
    vls.Writer(domain, os.path.join(out, f"{name}_narrow.lvst")).apply()
    vls.Expand(domain, WIDTH).apply()
    vls.CalculateCurvatures(domain, viennals.CurvatureEnum.MEAN_AND_GAUSSIAN_CURVATURE).apply()
    vls.Writer(domain, os.path.join(out, f"{name}.lvst")).apply()
    mesh = viennals.Mesh()
    vls.ToMesh(domain, mesh).apply()
    viennals.VTKWriter(mesh, os.path.join(out, f"{name}.vtu")).apply()
    legacy = viennals.FileFormatEnum.VTK_LEGACY
    viennals.VTKWriter(mesh, legacy, os.path.join(out, f"{name}.vtk")).apply()
    index, arrays = defined(vls, domain, dx, only_active=False)
    lo = index.min(axis=0) - 1
    hi = index.max(axis=0) + 1
    axes = [dx * np.arange(l, h + 1) for l, h in zip(lo, hi)]
    grids = np.meshgrid(*axes, indexing="ij")
    dense = np.sign(exact(*grids)) * CLIP
    local = index - lo
    dense[tuple(local.T)] = arrays["LSValues"] * dx
    np.save(os.path.join(out, f"{name}.npy"), dense)
    active, values = defined(vls, domain, dx, only_active=True)
    gauss = values.get("GaussianCurvatures", np.zeros(len(active)))
    rows = np.column_stack([active, values["MeanCurvatures"], gauss])
    np.save(os.path.join(out, f"{name}_viennals.npy"), rows)
    info = {"first_index": lo.tolist(), "spacing": dx, "defined": int(len(index))}
    with open(os.path.join(out, f"{name}.json"), "w") as f:
        json.dump(info, f)


dx = 0.25
center, radius = (0.1, 0.2, 0.05), 2.0
sphere = d3.Domain(dx)
d3.MakeGeometry(sphere, d3.Sphere(center, radius)).apply()
export(d3, sphere, "sphere", dx,
       lambda x, y, z: np.sqrt((x - center[0]) ** 2 + (y - center[1]) ** 2
                               + (z - center[2]) ** 2) - radius)

# a circle in a box reflective in x (touching neither side), infinite in y
circle = d2.Domain([-3.0, 3.0, -3.0, 3.0], [BC.REFLECTIVE_BOUNDARY, BC.INFINITE_BOUNDARY], dx)
d2.MakeGeometry(circle, d2.Sphere((0.0, 0.1), 1.5)).apply()
export(d2, circle, "circle", dx, lambda x, y: np.sqrt(x * x + (y - 0.1) ** 2) - 1.5)
# a trench as process simulation makes one: a plane at z = 0 minus a box 2.1 wide and 1.55
# deep, running through the domain in y; reflective in x and y (the trench and the plane touch
# both), infinite in z
bounds = [-3.0, 3.0, -2.0, 2.0, -3.0, 3.0]
walls = [BC.REFLECTIVE_BOUNDARY, BC.REFLECTIVE_BOUNDARY, BC.INFINITE_BOUNDARY]
half_width, depth = 1.05, 1.55
substrate = d3.Domain(bounds, walls, dx)
d3.MakeGeometry(substrate, d3.Plane([0.0, 0.0, 0.0], [0.0, 0.0, 1.0])).apply()
cut = d3.Domain(bounds, walls, dx)
d3.MakeGeometry(cut, d3.Box([-half_width, -4.0, -depth], [half_width, 4.0, 1.0])).apply()
d3.BooleanOperation(substrate, cut, viennals.BooleanOperationEnum.RELATIVE_COMPLEMENT).apply()
export(d3, substrate, "trench", dx,
       lambda x, y, z: np.where((z > 0) | ((np.abs(x) < half_width) & (z > -depth)), 1.0, -1.0))
# a sphere through the side x = 3 of a domain reflective in x, and the same sphere in a domain
# periodic in x: ViennaLS's stencils there read mirrored and wrapped ghost values
ball_center, ball_radius = (2.35, 0.1, 0.05), 1.2
for name, side in [("mirror_sphere", BC.REFLECTIVE_BOUNDARY),
                   ("periodic_sphere", BC.PERIODIC_BOUNDARY)]:
    ball = d3.Domain([-3.0, 3.0, -3.0, 3.0, -3.0, 3.0],
                     [side, BC.INFINITE_BOUNDARY, BC.INFINITE_BOUNDARY], dx)
    d3.MakeGeometry(ball, d3.Sphere(ball_center, ball_radius)).apply()
    export(d3, ball, name, dx,
           lambda x, y, z: np.sqrt((x - ball_center[0]) ** 2 + (y - ball_center[1]) ** 2
                                   + (z - ball_center[2]) ** 2) - ball_radius)
print("ok: wrote", len(os.listdir(out)), "files")
