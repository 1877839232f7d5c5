#!/usr/bin/env python3
"""Prototype (issue 10): exact surface points from grid-line distances, and what a local fit to
them does for the General Formula after reinitialization.

Setup:  pip install numpy scipy
Run:    python3 scripts/prototypes/gridline_interface.py [RADIUS_IN_SPACINGS]   (default 3.5)

Not part of the library or of CI; docs/reinitialization.md ("Known gaps") gives the numbers it
printed and what an implementation would still have to solve.

The unit sphere (centre off the grid) at spacing h = 0.04 in a band of 3h, with the values
ViennaLS's MakeGeometry writes: at each point, the distance to the sphere along the grid line
(axis) that reaches it first. The idea: on a sign-change edge (p, q) along axis a, the sum
|phi(p)| + |phi(q)| equals h exactly when both values are distances along a; the crossing
p + |phi(p)| e_a is then exactly on the surface. Any other edge is dropped. The script

1. counts such "consistent" edges and checks their crossings against the sphere;
2. fits, at every band point within 2.5h of the surface, a quadric height function
   w = a + b u + c v + d u^2 + e u v + f v^2 over the consistent crossings within RADIUS·h of
   the point's foot (Wendland weights, (1 - r)^4 (4 r + 1)), in the frame of the true normal,
   and takes phi = (height of the point) - a: the distance along the normal line;
3. evaluates the central-difference General Formula (mean curvature of the level set, with
   the offset correction H / (1 - phi H) that is exact on a sphere) at the points within h/2 of
   the surface, for the grid-line values, the exact distance and the fitted values.

The true normal and foot stand in for estimated ones: that part is not solved here.
"""
import sys

import numpy as np
from scipy.spatial import cKDTree

RADIUS = float(sys.argv[1]) if len(sys.argv) > 1 else 3.5
H_SPACING = 0.04
SPHERE = 1.0
CENTRE = np.array([0.013, -0.021, 0.007])
BAND = 3.0


def grid_line_distance(offset, distance):
    """Signed distance along the axis whose grid line reaches the sphere first."""
    squared = (offset**2).sum(-1)
    best = np.full(distance.shape, np.inf)
    for a in range(3):
        disc = SPHERE**2 - (squared - offset[..., a] ** 2)
        hits = disc >= 0
        along = np.abs(np.abs(offset[..., a]) - np.sqrt(np.where(hits, disc, 0)))
        best = np.where(hits, np.minimum(best, along), best)
    return np.where(np.isfinite(best), np.sign(distance) * best, distance)


def consistent_crossings(points, phi, band, h):
    crossings, consistent = [], []
    for a in range(3):
        lo = [slice(None)] * 3
        hi = [slice(None)] * 3
        lo[a], hi[a] = slice(0, -1), slice(1, None)
        lo, hi = tuple(lo), tuple(hi)
        changes = (np.sign(phi[lo]) != np.sign(phi[hi])) & band[lo] & band[hi]
        start = points[lo][changes].copy()
        start[:, a] += np.abs(phi[lo][changes])
        crossings.append(start)
        total = np.abs(phi[lo][changes]) + np.abs(phi[hi][changes])
        consistent.append(np.abs(total - h) < 1e-9 * h)
    return np.concatenate(crossings), np.concatenate(consistent)


def fitted_distances(points, distance, good, h):
    tree = cKDTree(good)
    normal = (points - CENTRE) / np.linalg.norm(points - CENTRE, axis=1)[:, None]
    foot = points - distance[:, None] * normal
    out = np.empty(len(points))
    for i in range(len(points)):
        near = good[tree.query_ball_point(foot[i], RADIUS * h)] - foot[i]
        n = normal[i]
        t1 = np.cross(n, [1.0, 0.0, 0.0])
        if np.linalg.norm(t1) < 0.5:
            t1 = np.cross(n, [0.0, 1.0, 0.0])
        t1 /= np.linalg.norm(t1)
        t2 = np.cross(n, t1)
        u, v, w = near @ t1, near @ t2, near @ n
        r = np.sqrt(u * u + v * v + w * w) / (RADIUS * h)
        weight = np.sqrt(np.clip(1 - r, 0, None) ** 4 * (4 * r + 1))
        design = np.stack([np.ones_like(u), u, v, u * u, u * v, v * v], 1)
        coef, *_ = np.linalg.lstsq(design * weight[:, None], w * weight, rcond=None)
        out[i] = distance[i] - coef[0]
    return out


def mean_curvature(f, h):
    def d1(a):
        return (np.roll(f, -1, a) - np.roll(f, 1, a)) / (2 * h)

    def d2(a):
        return (np.roll(f, -1, a) - 2 * f + np.roll(f, 1, a)) / h**2

    def mixed(a, b):
        up, down = np.roll(f, -1, a), np.roll(f, 1, a)
        return (np.roll(up, -1, b) - np.roll(up, 1, b) - np.roll(down, -1, b) + np.roll(down, 1, b)) / (
            4 * h * h
        )

    fx, fy, fz = d1(0), d1(1), d1(2)
    fxx, fyy, fzz = d2(0), d2(1), d2(2)
    top = (
        fx * fx * (fyy + fzz)
        + fy * fy * (fxx + fzz)
        + fz * fz * (fxx + fyy)
        - 2 * (fx * fy * mixed(0, 1) + fx * fz * mixed(0, 2) + fy * fz * mixed(1, 2))
    )
    return top / (2 * (fx * fx + fy * fy + fz * fz) ** 1.5)


def main():
    h = H_SPACING
    n = int(1.3 / h) + 2
    axis = np.arange(-n, n + 1)
    points = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), -1) * h
    offset = points - CENTRE
    distance = np.linalg.norm(offset, axis=-1) - SPHERE
    phi = grid_line_distance(offset, distance)
    band = np.abs(distance) <= BAND * h

    crossings, consistent = consistent_crossings(points, phi, band, h)
    error = np.abs(np.linalg.norm(crossings - CENTRE, axis=1) - SPHERE) / h
    print(f"sign-change edges {len(crossings)}, consistent {consistent.sum()} ({consistent.mean():.2f})")
    print(f"crossing error / h: consistent max {error[consistent].max():.2e}, others max {error[~consistent].max():.3f}")

    near = band & (np.abs(distance) < 2.5 * h)
    fitted = fitted_distances(points[near], distance[near], crossings[consistent], h)
    miss = np.abs(fitted - distance[near]) / h
    print(f"fitted distance error / h (fit radius {RADIUS} h): max {miss.max():.2e}, mean {miss.mean():.2e}")

    refitted = phi.copy()
    refitted[near] = fitted
    surface = np.abs(distance) <= 0.5 * h
    for name, f in [("grid-line", phi), ("exact", distance), ("fitted", refitted)]:
        curvature = mean_curvature(f, h)[surface]
        curvature = curvature / (1 - f[surface] * curvature)
        relative = np.abs(curvature * SPHERE - 1)
        print(f"General Formula, {name}: worst {relative.max():.4f}, more than 1 % off {(relative > 0.01).mean():.4f}")


if __name__ == "__main__":
    main()
