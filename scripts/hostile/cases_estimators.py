"""Hostile inputs of issue 16 that reach the estimators and the writers' value handling.

Each case is `(name, make)`: `make(tmp)` writes its input into `tmp` and returns the curvkit
arguments (without the binary). The runner, `scripts/hostile/run.py`, times them with the
release build under `/usr/bin/time -v`. Standard library only, so that the script runs wherever
Python 3 does.
"""

import math
import pathlib
import random


def write_xyz(path: pathlib.Path, points) -> None:
    """One `x y z` line per point, in Python's shortest round-trip notation."""
    with path.open("w") as out:
        for x, y, z in points:
            out.write(f"{x!r} {y!r} {z!r}\n")


def write_off(path: pathlib.Path, vertices, triangles) -> None:
    with path.open("w") as out:
        out.write(f"OFF\n{len(vertices)} {len(triangles)} 0\n")
        for x, y, z in vertices:
            out.write(f"{x!r} {y!r} {z!r}\n")
        for a, b, c in triangles:
            out.write(f"3 {a} {b} {c}\n")


def sphere_points(count: int, radius: float, seed: int):
    """`count` points uniformly on a sphere of `radius` about the origin (fixed seed)."""
    rng = random.Random(seed)
    for _ in range(count):
        z = rng.uniform(-1.0, 1.0)
        phi = rng.uniform(0.0, 2.0 * math.pi)
        r = math.sqrt(1.0 - z * z)
        yield (radius * r * math.cos(phi), radius * r * math.sin(phi), radius * z)


def unit_cube_points(count: int, seed: int):
    rng = random.Random(seed)
    for _ in range(count):
        yield (rng.random(), rng.random(), rng.random())


def icosphere(subdivisions: int, radius: float):
    """An icosahedron subdivided `subdivisions` times, projected onto a sphere of `radius`."""
    t = (1.0 + math.sqrt(5.0)) / 2.0
    vertices = [
        (-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0),
        (0, -1, t), (0, 1, t), (0, -1, -t), (0, 1, -t),
        (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1),
    ]
    vertices = [tuple(c / math.sqrt(1 + t * t) for c in v) for v in vertices]
    faces = [
        (0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11),
        (1, 5, 9), (5, 11, 4), (11, 10, 2), (10, 7, 6), (7, 1, 8),
        (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9),
        (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1),
    ]
    for _ in range(subdivisions):
        midpoints = {}

        def midpoint(a, b):
            key = (min(a, b), max(a, b))
            if key not in midpoints:
                m = [(p + q) / 2 for p, q in zip(vertices[a], vertices[b])]
                norm = math.sqrt(sum(c * c for c in m))
                vertices.append(tuple(c / norm for c in m))
                midpoints[key] = len(vertices) - 1
            return midpoints[key]

        refined = []
        for a, b, c in faces:
            ab, bc, ca = midpoint(a, b), midpoint(b, c), midpoint(c, a)
            refined += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        faces = refined
    return [tuple(radius * c for c in v) for v in vertices], faces


def fan(triangles: int):
    """A closed disc of `triangles` triangles around vertex 0 (valence `triangles`)."""
    rim = [
        (math.cos(2 * math.pi * i / triangles), math.sin(2 * math.pi * i / triangles), 0.0)
        for i in range(triangles)
    ]
    faces = [(0, 1 + i, 1 + (i + 1) % triangles) for i in range(triangles)]
    return [(0.0, 0.0, 0.0)] + rim, faces


def strip(quads: int):
    """A long strip two vertices wide, `2 * quads` triangles, gently bent."""
    vertices = []
    for i in range(quads + 1):
        x = i * 0.01
        vertices += [(x, 0.0, 0.1 * math.sin(x)), (x, 0.01, 0.1 * math.sin(x))]
    faces = []
    for i in range(quads):
        a, b, c, d = 2 * i, 2 * i + 1, 2 * i + 2, 2 * i + 3
        faces += [(a, c, b), (b, c, d)]
    return vertices, faces


def cloud_k_equals_count(tmp: pathlib.Path) -> list[str]:
    path = tmp / "cloud100k.xyz"
    write_xyz(path, unit_cube_points(100_000, 1))
    return ["curvature", str(path), "-k", "100000", "-o", str(tmp / "out.vtp")]


def normals_k_equals_count(tmp: pathlib.Path) -> list[str]:
    path = tmp / "cloud100k.xyz"
    write_xyz(path, unit_cube_points(100_000, 1))
    return ["normals", str(path), "-k", "100000", "-o", str(tmp / "out.vtp")]


def identical_points(tmp: pathlib.Path) -> list[str]:
    path = tmp / "identical.xyz"
    write_xyz(path, ((0.5, 0.25, 0.125) for _ in range(200_000)))
    return ["curvature", str(path), "-o", str(tmp / "out.vtp")]


def high_valence_fan(tmp: pathlib.Path) -> list[str]:
    path = tmp / "fan.off"
    write_off(path, *fan(300_000))
    return ["curvature", str(path), "-o", str(tmp / "out.vtp")]


def high_valence_fan_fit(tmp: pathlib.Path) -> list[str]:
    path = tmp / "fan.off"
    write_off(path, *fan(300_000))
    return ["curvature", str(path), "--method", "fit", "-o", str(tmp / "out.vtp")]


def tensor_four_rings_on_a_strip(tmp: pathlib.Path) -> list[str]:
    path = tmp / "strip.off"
    write_off(path, *strip(150_000))
    return [
        "curvature", str(path), "--method", "tensor", "--rings", "4",
        "-o", str(tmp / "out.vtp"),
    ]


def radius_covering_the_cloud(tmp: pathlib.Path) -> list[str]:
    path = tmp / "cloud100k.xyz"
    write_xyz(path, unit_cube_points(100_000, 2))
    return ["curvature", str(path), "--radius", "10", "-o", str(tmp / "out.vtp")]


def huge_icosphere_integrated(tmp: pathlib.Path) -> list[str]:
    path = tmp / "ico1e155.off"
    write_off(path, *icosphere(4, 1e155))
    return ["curvature", str(path), "--integrated", "-o", str(tmp / "out.vtp")]


def tiny_sphere_cloud(tmp: pathlib.Path) -> list[str]:
    path = tmp / "sphere1e-155.xyz"
    write_xyz(path, sphere_points(20_000, 1e-155, 3))
    return ["curvature", str(path), "-o", str(tmp / "out.vtp")]


def float32_beyond_range(tmp: pathlib.Path) -> list[str]:
    # H = 1/R = 1e40 on a sphere of radius 1e-40: beyond f32's 3.4e38.
    path = tmp / "sphere1e-40.xyz"
    write_xyz(path, sphere_points(20_000, 1e-40, 4))
    return ["curvature", str(path), "--float32", "-o", str(tmp / "out.vtp")]


def cases():
    yield "k equal to the point count (curvature)", cloud_k_equals_count
    yield "k equal to the point count (normals)", normals_k_equals_count
    yield "200k identical points", identical_points
    yield "fan of 300k triangles", high_valence_fan
    yield "fan of 300k triangles, --method fit", high_valence_fan_fit
    yield "--method tensor --rings 4 on a 300k-triangle strip", tensor_four_rings_on_a_strip
    yield "--radius 10 on a unit 100k cloud", radius_covering_the_cloud
    yield "icosphere at 1e155 with --integrated", huge_icosphere_integrated
    yield "sphere cloud at 1e-155", tiny_sphere_cloud
    yield "--float32 beyond f32 range", float32_beyond_range
