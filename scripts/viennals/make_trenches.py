#!/usr/bin/env python3
"""Builds trench level sets with ViennaLS and exports them for curvkit's comparison test.

Requirements (a virtual environment is enough):

    pip install viennals==5.10.0 numpy

Run from the repository root:

    python scripts/viennals/make_trenches.py [--out crates/curvkit/tests/data/viennals]

For every case it writes, under OUT:

* ``NAME.npy``          dense φ, float64, world units (φ_grid · Δx), axis 0 = x, negative
                        inside; grid points outside ViennaLS's band hold ±CLIP with the sign of
                        the region they lie in;
* ``NAME.json``         origin (world position of element [0, 0, 0]), spacing, the array's
                        index offset (grid index of element [0, 0, 0]) and provenance;
* ``NAME_features.npy`` int64 (n, 4): for every ViennaLS active point (|φ| ≤ 0.5 grid units),
                        its index (i, j, k) into the dense array and its ``FeatureMarkers``
                        value from ``DetectFeatures`` at the default threshold;
* ``NAME_curvatures.npy`` float64 (n, 2): ViennaLS's ``MeanCurvatures`` and
                        ``GaussianCurvatures`` at the same points, in the same order.

The cases are a rectangular trench cut into a plane (``BooleanOperation``, relative
complement), and the same trench after a short isotropic deposition (``Advect`` with a
constant scalar velocity), whose convex rim is rounded.
"""

import argparse
import json
import os

import numpy as np
import viennals
import viennals.d3 as vls

BAND = 5  # Expand width (layers of defined points)
PAD = 2  # mirrored grid points added beyond the reflective x, y boundaries


class ConstantVelocity(viennals.VelocityField):
    """Isotropic growth: the same normal speed everywhere."""

    def __init__(self, speed):
        super().__init__()
        self.speed = speed

    def getScalarVelocity(self, coord, material, normal, point_id):
        return self.speed

    def getVectorVelocity(self, coord, material, normal, point_id):
        return (0.0, 0.0, 0.0)


def trench(dx, extent, width, length, depth):
    """A plane z = 0 (normal +z) with a box of the given size removed, centred on x = y = 0."""
    bounds = (-extent, extent, -extent, extent, -extent, extent)
    bc = (
        viennals.BoundaryConditionEnum.REFLECTIVE_BOUNDARY,
        viennals.BoundaryConditionEnum.REFLECTIVE_BOUNDARY,
        viennals.BoundaryConditionEnum.INFINITE_BOUNDARY,
    )
    substrate = vls.Domain(bounds, bc, dx)
    vls.MakeGeometry(substrate, vls.Plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0))).apply()
    box = vls.Domain(bounds, bc, dx)
    lo = (-width / 2, -length / 2, -depth)
    hi = (width / 2, length / 2, 1.0)
    vls.MakeGeometry(box, vls.Box(lo, hi)).apply()
    vls.BooleanOperation(
        substrate, box, viennals.BooleanOperationEnum.RELATIVE_COMPLEMENT
    ).apply()
    return substrate


def deposit(level_set, time):
    """Isotropic deposition (speed 1) for `time`; returns the advected time."""
    # keep the Python velocity object alive while ViennaLS uses it: passed as a temporary it
    # is collected and the advection silently moves nothing
    velocity = ConstantVelocity(1.0)
    advect = vls.Advect()
    advect.insertNextLevelSet(level_set)
    advect.setVelocityField(velocity)
    advect.setAdvectionTime(time)
    advect.apply()
    del velocity
    return advect.getAdvectedTime()


def points(level_set, dx, only_active):
    """Grid indices, φ (grid units) and point data of the defined (or active) points."""
    mesh = viennals.Mesh()
    vls.ToMesh(level_set, mesh, True, only_active).apply()
    nodes = np.asarray(mesh.getNodes())
    index = np.rint(nodes / dx).astype(np.int64)
    assert np.allclose(index * dx, nodes, atol=1e-9 * dx)
    data = mesh.getCellData()
    arrays = {
        data.getScalarDataLabel(i): np.asarray(data.getScalarData(i))
        for i in range(data.getScalarDataSize())
    }
    return index, arrays


def undefined_runs(level_set, dx):
    """Start indices and signs of ViennaLS's undefined runs (checks the dense signs)."""
    mesh = viennals.Mesh()
    vls.ToMesh(level_set, mesh, False, False).apply()
    nodes = np.asarray(mesh.getNodes())
    values = np.asarray(mesh.getCellData().getScalarData("LSValues", True))
    runs = np.abs(values) == 1000
    return np.rint(nodes[runs] / dx).astype(np.int64), np.sign(values[runs])


def export(level_set, name, dx, extent, out, provenance):
    vls.Expand(level_set, BAND).apply()
    vls.CalculateCurvatures(
        level_set, viennals.CurvatureEnum.MEAN_AND_GAUSSIAN_CURVATURE
    ).apply()
    vls.DetectFeatures(level_set).apply()  # default: threshold 1, curvature method

    index, arrays = points(level_set, dx, only_active=False)
    phi = arrays["LSValues"]
    clip = float(np.abs(phi).max())
    # x, y: the whole (reflective) domain plus PAD mirrored points; z: the band plus one point
    n_xy = int(round(extent / dx))
    lo = np.array([-n_xy - PAD, -n_xy - PAD, index[:, 2].min() - 1])
    hi = np.array([n_xy + PAD, n_xy + PAD, index[:, 2].max() + 1])
    shape = tuple(hi - lo + 1)
    dense = np.full(shape, np.nan)
    local = index - lo
    dense[local[:, 0], local[:, 1], local[:, 2]] = phi

    # fill the undefined points of every z column from its nearest defined point (in this
    # geometry every column inside the domain crosses the surface once, so a gap between two
    # defined points never changes sign)
    for i in range(PAD, PAD + 2 * n_xy + 1):
        for j in range(PAD, PAD + 2 * n_xy + 1):
            col = dense[i, j]
            known = np.flatnonzero(~np.isnan(col))
            assert known.size > 0, "column without defined points"
            nearest = known[np.abs(np.arange(col.size)[:, None] - known[None, :]).argmin(1)]
            gaps = np.isnan(col)
            col[gaps] = np.sign(col[nearest[gaps]]) * clip
    # reflective boundaries: the point beyond the boundary mirrors the one inside it
    # (index -n-1 ↔ -n+1), as ViennaHRLE's reflective boundary does
    for p in range(1, PAD + 1):
        dense[PAD - p] = dense[PAD + p]
        dense[PAD + 2 * n_xy + p] = dense[PAD + 2 * n_xy - p]
        dense[:, PAD - p] = dense[:, PAD + p]
        dense[:, PAD + 2 * n_xy + p] = dense[:, PAD + 2 * n_xy - p]
    assert not np.isnan(dense).any()

    # check the filled signs against the starts of ViennaLS's undefined runs
    run_index, run_sign = undefined_runs(level_set, dx)
    inside = np.all((run_index >= lo) & (run_index <= hi), axis=1)
    r = run_index[inside] - lo
    assert np.all(np.sign(dense[r[:, 0], r[:, 1], r[:, 2]]) == run_sign[inside])

    active_index, active = points(level_set, dx, only_active=True)
    assert np.all(np.abs(active["LSValues"]) <= 0.5)
    a = active_index - lo
    features = np.column_stack([a, np.rint(active["FeatureMarkers"]).astype(np.int64)])
    curvatures = np.column_stack([active["MeanCurvatures"], active["GaussianCurvatures"]])

    np.save(os.path.join(out, name + ".npy"), dense * dx)
    np.save(os.path.join(out, name + "_features.npy"), features.astype(np.int64))
    np.save(os.path.join(out, name + "_curvatures.npy"), curvatures)
    meta = {
        "origin": [float(c) for c in lo * dx],
        "spacing": dx,
        "index_of_element_0": [int(c) for c in lo],
        "shape": [int(s) for s in shape],
        "clip_world": clip * dx,
        "band_width": BAND,
        "active_points": int(len(features)),
        "flagged_points": int(features[:, 3].sum()),
        "viennals_version": viennals.version,
        **provenance,
    }
    with open(os.path.join(out, name + ".json"), "w") as f:
        json.dump(meta, f, indent=2)
        f.write("\n")
    print(f"{name}: shape {list(map(int, shape))}, {len(features)} active, {features[:, 3].sum()} flagged")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", default="crates/curvkit/tests/data/viennals")
    args = parser.parse_args()
    os.makedirs(args.out, exist_ok=True)
    viennals.setNumThreads(1)
    viennals.Logger.setLogLevel(viennals.LogLevel.ERROR)

    # (grid delta, half-width of the x, y domain, trench size, deposition times with their
    # names): small domains keep each dense array under ~0.5 MB. A deposition of time t (speed
    # 1) rounds the rim to radius t: 0.3 gives H ≈ 1/(2·0.3) > 1 on the rim's cylinder, 0.7
    # gives H ≈ 0.7 < 1 there (only its corners and the bottom edges are features) and oblique
    # normals over several cells, where the band and crossing rules differ.
    cases = [
        (0.25, 5.0, dict(width=3.0, length=6.0, depth=2.0), [(0.3, "deposited")]),
        (
            0.1,
            2.5,
            dict(width=2.0, length=3.0, depth=1.0),
            [(0.3, "deposited"), (0.7, "deposited_thick")],
        ),
    ]
    for dx, extent, geometry, depositions in cases:
        tag = f"dx{int(round(dx * 100)):03d}"
        info = {"extent": extent, **geometry}
        ls = trench(dx, extent, **geometry)
        export(ls, f"trench_{tag}", dx, extent, args.out, {"case": "trench", **info})
        for time, label in depositions:
            ls = trench(dx, extent, **geometry)
            t = deposit(ls, time)
            case = {"case": "trench + isotropic deposition", "deposition_time": t, **info}
            export(ls, f"trench_{label}_{tag}", dx, extent, args.out, case)


if __name__ == "__main__":
    main()
