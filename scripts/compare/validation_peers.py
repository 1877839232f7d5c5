#!/usr/bin/env python3
"""The validation report's side-by-side (issue 11): the same inputs through the tools people use
today and through curvkit's Python package, with the error against the exact sphere and the
computation time of each, on one machine in one run. Writes a Markdown table.

Requirements (a virtual environment with the curvkit wheel installed):

    pip install libigl trimesh viennals==5.10.0 numpy
    python scripts/compare/validation_peers.py --out docs/validation/peers.md

Cases:

* an icosphere of radius 1 (trimesh's, 5 subdivisions, 10,242 vertices): curvkit's mesh
  methods against libigl's Meyer operator (cotmatrix + Voronoi massmatrix, H = |HN|/2),
  libigl's quadric fit (principal_curvature, default radius 5) and trimesh's normal-cycle
  measure (discrete_mean_curvature_measure over a ball of two mean edge lengths, divided by
  πr², the area a ball of radius r cuts from a smooth surface to leading order; trimesh also
  needs `pip install rtree`);
* the marching-cubes sphere ViennaLS itself makes (R = 10, grid delta 0.25, ToSurfaceMesh; the
  committed fixture crates/curvkit/tests/data/viennals/sphere_r10_dx025_surface.ply): the same
  methods;
* ViennaLS's level-set sphere (MakeGeometry R = 10, delta 0.25, Expand to 5 layers): ViennaLS's
  CalculateCurvatures against curvkit's General Formula on the same values, both at ViennaLS's
  active points (|φ| ≤ Δx/2, curvkit's sampling="viennals") and at curvkit's default samples;
* OpenVDB's level-set sphere (createLevelSetSphere R = 10, voxel 0.25, half-width 3: a true
  signed distance, stored in float): OpenVDB's math::CurvatureStencil at the voxels with
  |φ| ≤ Δx/2, through scripts/compare/openvdb_curvature.cpp (`--openvdb PATH`, skipped when
  absent; its time includes no file reading), against curvkit's General Formula on the same
  .vdb read with curvkit.read, at the same voxels (sampling="viennals");
* feature detection on ViennaLS's own trench (scripts/viennals/make_trenches.py's `trench`: a
  plane with a 3 × 6 × 2 box cut out, grid delta 0.05, reflective x, y boundaries, exported to a
  dense φ by that script's `export`): ViennaLS's DetectFeatures (curvature method and normals
  method, each at its default threshold 1) against `curvkit.detect` on the same values at the
  same active points (sampling="viennals", no offset correction): the same rule (|H| > 1 or
  |K| > 1), curvkit's default (a radius of curvature under 4 cells) and its normal-angle
  baseline. Scored as the validation report scores detection: recall over the active points
  within Δx of a box edge, precision counting a flag right within 3Δx of one; the Jaccard index
  against ViennaLS's curvature method's flags. ViennaLS's time is DetectFeatures alone on the
  expanded level set, curvkit's the curvature and the detection;
* a Fibonacci sphere of 100,000 points, radius 1: curvkit's jets (d = 2, k = 20) against CGAL's
  Monge_via_jet_fitting with the same k and degree, through scripts/compare/cgal_jets.cpp
  (built as its header says; `--cgal PATH`, skipped when absent). CGAL's time is the harness's
  own count of the neighbour search and the fits, on every core.

Errors are |H − 1/R| / (1/R) over all samples. Each method's sign is aligned to the outward
convention by the sign of its median (the tools differ in the normal's orientation). Times are
the best of three runs of the computation alone (no file reading), on every core.

Not run here, and why: Open3D has no curvature estimator.
"""

import argparse
import datetime
import json
from importlib.metadata import version
import os
import platform
import subprocess
import sys
import tempfile
import time

import curvkit
import igl
import numpy as np
import trimesh
import viennals
import viennals.d3 as vls

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(REPO, "scripts/viennals"))
import make_trenches  # noqa: E402

MC_SPHERE = os.path.join(REPO, "crates/curvkit/tests/data/viennals/sphere_r10_dx025_surface.ply")


# the Quality bits that make a sample unusable (the library's Quality::INVALID)
INVALID = ["degenerate", "small-gradient", "incomplete-stencil", "non-manifold",
           "too-few-neighbours", "non-finite-input", "non-finite-result"]


def valid_mean(result):
    """The mean curvature of the usable samples of a curvkit result."""
    mask = sum(result.quality_names[name] for name in INVALID)
    return result.mean_curvature[(result.quality & mask) == 0]


def best_of(runs, f):
    """The result of `f` and its best wall time over `runs` calls."""
    best, out = float("inf"), None
    for _ in range(runs):
        start = time.perf_counter()
        out = f()
        best = min(best, time.perf_counter() - start)
    return out, best


def errors(h, exact):
    """Median, 99th percentile and max of |H − exact|/|exact|, the sign aligned first."""
    h = np.asarray(h, dtype=np.float64)
    h = h[np.isfinite(h)]
    if np.median(h) < 0:
        h = -h
    e = np.abs(h - exact) / abs(exact)
    return np.median(e), np.percentile(e, 99), e.max(), len(h)


def libigl_meyer(v, f):
    laplacian = igl.cotmatrix(v, f)
    mass = igl.massmatrix(v, f, igl.MASSMATRIX_TYPE_VORONOI)
    hn = -(laplacian @ v) / mass.diagonal()[:, None]
    return 0.5 * np.linalg.norm(hn, axis=1)


def libigl_quadric(v, f):
    _, _, k1, k2 = igl.principal_curvature(v, f)[:4]
    return 0.5 * (k1 + k2)


def mesh_rows(name, v, f, exact, runs):
    rows = []
    for method in ["auto", "operators", "fit"]:
        r, t = best_of(runs, lambda: curvkit.curvature_mesh(v, f, method=method))
        rows.append((name, f"curvkit {method}", *errors(valid_mean(r), exact), t))
    h, t = best_of(runs, lambda: libigl_meyer(v, f))
    rows.append((name, "libigl cotmatrix + massmatrix", *errors(h, exact), t))
    h, t = best_of(runs, lambda: libigl_quadric(v, f))
    rows.append((name, "libigl principal_curvature (radius 5)", *errors(h, exact), t))
    h, t = best_of(runs, lambda: trimesh_measure(v, f))
    rows.append((name, "trimesh discrete_mean_curvature_measure / πr²", *errors(h, exact), t))
    return rows


def trimesh_measure(v, f):
    mesh = trimesh.Trimesh(v, f, process=False)
    r = 2.0 * mesh.edges_unique_length.mean()
    return trimesh.curvature.discrete_mean_curvature_measure(mesh, v, r) / (np.pi * r * r)


def viennals_sphere(radius, dx):
    bounds = (-1.5 * radius, 1.5 * radius) * 3
    bc = [viennals.BoundaryConditionEnum.INFINITE_BOUNDARY] * 3
    domain = vls.Domain(bounds, bc, dx)
    vls.MakeGeometry(domain, vls.Sphere((0.0, 0.0, 0.0), radius)).apply()
    vls.Expand(domain, 5).apply()
    return domain


def viennals_points(domain, dx, only_active):
    mesh = viennals.Mesh()
    vls.ToMesh(domain, mesh, True, only_active).apply()
    nodes = np.asarray(mesh.getNodes())
    data = mesh.getCellData()
    arrays = {
        data.getScalarDataLabel(i): np.asarray(data.getScalarData(i))
        for i in range(data.getScalarDataSize())
    }
    return np.rint(nodes / dx).astype(np.int64), arrays


def dense_phi(index, values, dx, radius):
    """φ (world units) of ViennaLS's defined points in a dense array; the undefined points
    take ± the band's largest |φ| by their side of the sphere (outside the band the side is all
    a stencil needs)."""
    lo = index.min(axis=0) - 1
    shape = tuple(index.max(axis=0) - lo + 2)
    grid = np.indices(shape).reshape(3, -1).T + lo
    side = np.sign(np.linalg.norm(grid * dx, axis=1) - radius).reshape(shape)
    phi = side * np.abs(values).max() * dx
    local = index - lo
    phi[local[:, 0], local[:, 1], local[:, 2]] = values * dx
    return phi, lo * dx


def level_set_rows(radius, dx, runs):
    name = f"ViennaLS level-set sphere R = {radius:g}, Δx = {dx:g}"
    exact = 1.0 / radius
    domain = viennals_sphere(radius, dx)
    index, arrays = viennals_points(domain, dx, only_active=False)
    phi, origin = dense_phi(index, arrays["LSValues"], dx, radius)

    def viennals_curvature():
        d = viennals_sphere(radius, dx)
        start = time.perf_counter()
        vls.CalculateCurvatures(d, viennals.CurvatureEnum.MEAN_CURVATURE).apply()
        return d, time.perf_counter() - start

    timings = [viennals_curvature() for _ in range(runs)]
    d = timings[-1][0]
    _, active = viennals_points(d, dx, only_active=True)
    rows = [(name, "ViennaLS CalculateCurvatures", *errors(active["MeanCurvatures"], exact),
             min(t for _, t in timings))]
    for sampling in ["viennals", "crossing"]:
        r, t = best_of(runs, lambda: curvkit.curvature_grid(phi, dx, origin, sampling=sampling))
        label = f"curvkit General Formula, sampling={sampling}"
        rows.append((name, label, *errors(valid_mean(r), exact), t))
    return rows


def openvdb_rows(radius, dx, harness, runs):
    name = f"OpenVDB level-set sphere R = {radius:g}, voxel {dx:g}"
    if not (harness and os.path.exists(harness)):
        print(f"OpenVDB harness not found ({harness}): its rows are left out")
        return []
    exact = 1.0 / radius
    with tempfile.TemporaryDirectory() as folder:
        vdb, out = os.path.join(folder, "sphere.vdb"), os.path.join(folder, "h.txt")
        subprocess.run([harness, "write", vdb, str(radius), str(dx)], check=True)
        run = subprocess.run([harness, "time", vdb, str(runs), out], check=True,
                             capture_output=True, text=True)
        # "... CurvatureStencil T s (...)": the stencil's time, best of runs
        stencil_time = float(run.stdout.split("CurvatureStencil ")[1].split()[0])
        openvdb_h = np.loadtxt(out)[:, 3]
        band = curvkit.read(vdb)
        if isinstance(band, curvkit.NarrowBand):
            phi, origin = dense_phi(band.indices, band.values / dx, dx, radius)
            origin = origin + np.asarray(band.origin)
        else:
            phi, origin = band.phi, band.origin
    rows = [(name, "OpenVDB math::CurvatureStencil", *errors(openvdb_h, exact), stencil_time)]
    r, t = best_of(runs, lambda: curvkit.curvature_grid(phi, dx, origin, sampling="viennals"))
    rows.append((name, "curvkit General Formula, sampling=viennals", *errors(valid_mean(r), exact),
                 t))
    return rows


def box_edge_distance(p, width, length, depth):
    """Distance of points `p` (n, 3) from the nearest edge of the trench box: its rim (z = 0),
    its bottom (z = −depth) and its four vertical edges."""
    hx, hy = width / 2, length / 2
    best = np.full(len(p), np.inf)

    def segment(a, b):
        a, b = np.asarray(a, float), np.asarray(b, float)
        t = np.clip((p - a) @ (b - a) / np.dot(b - a, b - a), 0.0, 1.0)
        return np.linalg.norm(p - (a + t[:, None] * (b - a)), axis=1)

    corners = [(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)]
    for z in (0.0, -depth):
        for (x0, y0), (x1, y1) in zip(corners, corners[1:] + corners[:1]):
            best = np.minimum(best, segment((x0, y0, z), (x1, y1, z)))
    for x, y in corners:
        best = np.minimum(best, segment((x, y, 0.0), (x, y, -depth)))
    return best


def detection_score(flags, distance, dx, reference):
    """Precision, recall and flagged fraction as the validation report counts them, and the
    Jaccard index against `reference`."""
    near = distance <= dx
    precision = (flags & (distance <= 3 * dx)).sum() / max(flags.sum(), 1)
    recall = (flags & near).sum() / near.sum()
    union = (flags | reference).sum()
    jaccard = (flags & reference).sum() / union if union else 1.0
    return precision, recall, flags.mean(), jaccard


def detection_rows(dx, runs):
    extent, geometry = 5.0, dict(width=3.0, length=6.0, depth=2.0)
    level_set = make_trenches.trench(dx, extent, **geometry)
    with tempfile.TemporaryDirectory() as out:
        make_trenches.export(level_set, "trench", dx, extent, out, {"case": "trench"})
        phi = np.load(os.path.join(out, "trench.npy"))
        features = np.load(os.path.join(out, "trench_features.npy"))
        with open(os.path.join(out, "trench.json")) as f:
            meta = json.load(f)
    origin = np.asarray(meta["origin"])
    index = features[:, :3]
    position = origin + index * dx
    distance = box_edge_distance(position, **geometry)
    viennals_flags = {}
    for label, method in [("curvature", viennals.FeatureDetectionEnum.CURVATURE),
                          ("normals", viennals.FeatureDetectionEnum.NORMALS_ANGLE)]:
        d = make_trenches.trench(dx, extent, **geometry)
        vls.Expand(d, make_trenches.BAND).apply()
        detector = vls.DetectFeatures(d, 1.0, method)
        _, t = best_of(runs, detector.apply)
        active_index, active = make_trenches.points(d, dx, only_active=True)
        by_index = {tuple(i): m for i, m in zip(active_index - meta["index_of_element_0"],
                                                active["FeatureMarkers"])}
        flags = np.array([by_index[tuple(i)] > 0.5 for i in index])
        viennals_flags[label] = (flags, t)
    reference = viennals_flags["curvature"][0]
    name = f"ViennaLS trench, Δx = {dx:g} ({len(index)} active points)"
    rows = []
    for label in ["curvature", "normals"]:
        flags, t = viennals_flags[label]
        method = f"ViennaLS DetectFeatures, {label} method, threshold 1"
        rows.append((name, method, *detection_score(flags, distance, dx, reference), t))

    def curvkit_flags(**options):
        result = curvkit.curvature_grid(phi, dx, origin, sampling="viennals",
                                        offset_correction=False)
        return result, curvkit.detect(result, **options).field

    wanted = {tuple(i) for i in index}
    for label, options in [("threshold 1 (ViennaLS's rule)", dict(threshold=1.0)),
                           ("default (radius of curvature < 4 cells)", {}),
                           ("normal-angle baseline", dict(detector="normal-angle"))]:
        (result, field), t = best_of(runs, lambda: curvkit_flags(**options))
        grid = np.rint((np.asarray(field.sample_position) - origin) / dx).astype(np.int64)
        marked = {tuple(g): m for g, m in zip(grid, field.feature_markers) if tuple(g) in wanted}
        missing = len(wanted) - len(marked)
        assert missing == 0, f"{missing} of ViennaLS's active points are not curvkit samples"
        flags = np.array([marked[tuple(i)] == 1 for i in index])
        rows.append((name, f"curvkit detect, {label}",
                     *detection_score(flags, distance, dx, reference), t))
    return rows


def fibonacci_sphere(n):
    """n points spread evenly over the unit sphere."""
    i = np.arange(n) + 0.5
    z = 1.0 - 2.0 * i / n
    r = np.sqrt(1.0 - z * z)
    phi = np.pi * (3.0 - np.sqrt(5.0)) * i
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


def point_rows(n, k, degree, cgal, runs):
    name = f"Fibonacci sphere R = 1 ({n} points)"
    points = fibonacci_sphere(n)
    r, t = best_of(runs, lambda: curvkit.curvature_points(points, k=k, degree=degree))
    rows = [(name, f"curvkit jet d = {degree}, k = {k}", *errors(valid_mean(r), 1.0), t)]
    if not (cgal and os.path.exists(cgal)):
        print(f"CGAL harness not found ({cgal}): its row is left out")
        return rows
    with tempfile.TemporaryDirectory() as folder:
        xyz, out = os.path.join(folder, "in.xyz"), os.path.join(folder, "out.txt")
        np.savetxt(xyz, points, fmt="%.17g")
        times = []
        for _ in range(runs):
            run = subprocess.run([cgal, xyz, out, str(k), str(degree)], check=True,
                                 capture_output=True, text=True)
            times.append(float(run.stdout.split()[-1]))
        k1k2 = np.loadtxt(out)
    # the Monge form's normal is the unoriented PCA normal, so its sign is arbitrary per point:
    # compared unsigned (a user orients it separately, as curvkit does for its own)
    h = np.abs(0.5 * (k1k2[:, 0] + k1k2[:, 1]))
    label = f"CGAL Monge_via_jet_fitting d = {degree}, k = {k} (unsigned)"
    rows.append((name, label, *errors(h, 1.0), min(times)))
    return rows


def cpu_model():
    """The processor's model name as Linux reports it, or "unknown processor"."""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return "unknown processor"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="peers.md")
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--cgal", default="/tmp/cgal_jets",
                        help="the built scripts/compare/cgal_jets.cpp")
    parser.add_argument("--openvdb", default="/tmp/openvdb_curvature",
                        help="the built scripts/compare/openvdb_curvature.cpp")
    args = parser.parse_args()
    rows = []
    ico = trimesh.creation.icosphere(subdivisions=5, radius=1.0)
    v = np.ascontiguousarray(ico.vertices, dtype=np.float64)
    f = np.ascontiguousarray(ico.faces, dtype=np.int64)
    rows += mesh_rows(f"icosphere R = 1 ({len(v)} vertices)", v, f, 1.0, args.runs)
    mc = trimesh.load(MC_SPHERE, process=False)
    v = np.ascontiguousarray(mc.vertices, dtype=np.float64)
    f = np.ascontiguousarray(mc.faces, dtype=np.int64)
    rows += mesh_rows(f"ViennaLS marching-cubes sphere R = 10 ({len(v)} vertices)", v, f, 0.1,
                      args.runs)
    rows += level_set_rows(10.0, 0.25, args.runs)
    rows += openvdb_rows(10.0, 0.25, args.openvdb, args.runs)
    rows += point_rows(100_000, 20, 2, args.cgal, args.runs)
    detection = detection_rows(0.05, args.runs)

    lines = [
        "# curvkit beside the tools people use today",
        "",
        f"Run on {datetime.date.today().isoformat()} on {cpu_model()}, {platform.machine()} "
        f"({os.cpu_count()} cores), Python {platform.python_version()}, libigl "
        f"{version('libigl')}, trimesh {version('trimesh')}, ViennaLS "
        f"{version('viennals')}, by `scripts/compare/validation_peers.py` "
        "(its docstring says what each case is and what was not run).",
        "",
        "| input | method | samples | median rel. error of H | 99th pct | max | seconds |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, method, median, p99, worst, n, t in rows:
        lines.append(f"| {name} | {method} | {n} | {median:.2e} | {p99:.2e} | {worst:.2e} | "
                     f"{t:.4f} |")
    lines += [
        "",
        "Feature detection (precision: flags within 3Δx of a box edge; recall: over the points "
        "within Δx of one; Jaccard: against ViennaLS's curvature method):",
        "",
        "| input | detector | precision | recall | flagged | Jaccard | seconds |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, method, precision, recall, flagged, jaccard, t in detection:
        lines.append(f"| {name} | {method} | {precision:.3f} | {recall:.3f} | {flagged:.3f} | "
                     f"{jaccard:.3f} | {t:.4f} |")
    text = "\n".join(lines) + "\n"
    with open(args.out, "w") as out:
        out.write(text)
    print(text)


if __name__ == "__main__":
    main()
