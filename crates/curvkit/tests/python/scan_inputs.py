"""Writes the scan files of tests/scan_formats.rs with each format's own library, and beside
each the points it holds as XYZ text (17 significant digits), which curvkit already reads.

    scan_inputs.py las OUT.las VERSION POINT_FORMAT [N]  laspy: LAS 1.2 / 1.4, LAZ by lazrs (.laz)
    scan_inputs.py e57 OUT.e57 [N]                       pye57: two posed scans of one sphere
    scan_inputs.py pcd OUT.pcd ENCODING [WIDTH]          PCL's documented layout, LZF by python-lzf;
                                                         WIDTH given: WIDTH × 2 points
    scan_inputs.py big-laz OUT.laz POINTS                a large LAZ for the reading-speed note

The optional sizes make the small files of the fuzz corpora (fuzz/corpus/{las,e57,pcd}).

The sphere is a Fibonacci sample of radius RADIUS about CENTRE; LAS files store it with the
scale 0.001 and a georeferenced offset, so the text holds the quantised coordinates laspy reads
back. Prints `ok:` and what it wrote.
"""

import math
import struct
import sys

import numpy as np

RADIUS = 10.0
CENTRE = np.array([500000.0, 4000000.0, 300.0])
SCALE = 0.001


def sphere(n, centre, radius):
    """A Fibonacci-spiral sample of the sphere and its outward normals."""
    i = np.arange(n) + 0.5
    polar = np.arccos(1.0 - 2.0 * i / n)
    azimuth = math.pi * (1.0 + 5.0**0.5) * i
    normals = np.stack(
        [np.cos(azimuth) * np.sin(polar), np.sin(azimuth) * np.sin(polar), np.cos(polar)], axis=1
    )
    return centre + radius * normals, normals


def write_xyz(path, points, normals=None):
    columns = points if normals is None else np.hstack([points, normals])
    np.savetxt(path, columns, fmt="%.17g")


def write_las(path, version, point_format, n=8000):
    import laspy

    points, _ = sphere(n, CENTRE, RADIUS)
    header = laspy.LasHeader(point_format=point_format, version=version)
    header.scales = np.array([SCALE, SCALE, SCALE])
    header.offsets = np.floor(CENTRE)
    las = laspy.LasData(header)
    las.x, las.y, las.z = points[:, 0], points[:, 1], points[:, 2]
    las.intensity = np.arange(n, dtype=np.uint16)
    las.write(path)
    back = laspy.read(path)
    stored = np.stack([np.asarray(back.x), np.asarray(back.y), np.asarray(back.z)], axis=1)
    write_xyz(path + ".xyz", stored)
    print(f"ok: {path} LAS {version} format {point_format}, {n} points")


def write_big_laz(path, n):
    import laspy

    rng = np.random.default_rng(7)
    header = laspy.LasHeader(point_format=1, version="1.2")
    header.scales = np.array([SCALE, SCALE, SCALE])
    header.offsets = np.floor(CENTRE)
    las = laspy.LasData(header)
    las.x = CENTRE[0] + rng.uniform(-500, 500, n)
    las.y = CENTRE[1] + rng.uniform(-500, 500, n)
    las.z = CENTRE[2] + rng.uniform(0, 50, n)
    las.intensity = rng.integers(0, 4000, n, dtype=np.uint16)
    las.write(path)
    print(f"ok: {path} {n} points")


def quaternion(axis, angle):
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    return np.concatenate([[math.cos(angle / 2)], math.sin(angle / 2) * axis])


def rotation_matrix(q):
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def write_e57(path, n=12000):
    """Two scanners 40 units from the sphere's centre on opposite sides, each posed by a rotation
    and its position, each seeing the cap of the sphere that faces it, its points
    stored in its own frame; every tenth point of the second scan is marked invalid."""
    import pye57

    centre = np.array([100.0, 200.0, 50.0])
    points, normals = sphere(n, centre, RADIUS)
    scanners = [
        (centre + np.array([40.0, 0.0, 5.0]), quaternion([0, 0, 1], 0.7)),
        (centre + np.array([-40.0, 3.0, -5.0]), quaternion([1, 2, 3], 2.1)),
    ]
    e57 = pye57.E57(path, mode="w")
    kept, views = [], []
    for index, (position, q) in enumerate(scanners):
        facing = np.einsum("ij,ij->i", normals, position - points) > 0.0
        world = points[facing]
        # pye57 stores coordinates as single-precision floats: the expected points are the
        # stored ones, posed.
        local = ((world - position) @ rotation_matrix(q)).astype(np.float32).astype(np.float64)
        world = local @ rotation_matrix(q).T + position
        data = {
            "cartesianX": local[:, 0].copy(),
            "cartesianY": local[:, 1].copy(),
            "cartesianZ": local[:, 2].copy(),
        }
        if index == 1:
            invalid = np.zeros(len(world), dtype=np.int8)
            invalid[::10] = 1
            data["cartesianInvalidState"] = invalid
            world = world[invalid == 0]
        e57.write_scan_raw(data, name=f"scan{index}", rotation=q, translation=position)
        kept.append(world)
        views.append(np.repeat(position[None, :], len(world), axis=0))
    e57.close()
    write_xyz(path + ".xyz", np.vstack(kept))
    write_xyz(path + ".views.xyz", np.vstack(views))
    print(f"ok: {path} two scans, {sum(len(k) for k in kept)} valid points")


PCD_FIELDS = [
    ("x", "F", 4),
    ("y", "F", 4),
    ("z", "F", 4),
    ("normal_x", "F", 4),
    ("normal_y", "F", 4),
    ("normal_z", "F", 4),
    ("intensity", "U", 2),
]


def pcd_header(width, height, data, fields):
    return (
        "# .PCD v0.7 - Point Cloud Data file format\n"
        "VERSION 0.7\n"
        f"FIELDS {' '.join(f[0] for f in fields)}\n"
        f"SIZE {' '.join(str(f[2]) for f in fields)}\n"
        f"TYPE {' '.join(f[1] for f in fields)}\n"
        f"COUNT {' '.join('1' for _ in fields)}\n"
        f"WIDTH {width}\n"
        f"HEIGHT {height}\n"
        "VIEWPOINT 0 0 0 1 0 0 0\n"
        f"POINTS {width * height}\n"
        f"DATA {data}\n"
    ).encode()


def write_pcd(path, encoding, width=100, height=60):
    """An organised cloud (HEIGHT > 1) of a sphere, as PCL's documentation lays out each DATA
    encoding; every seventh point is NaN, PCL's marker of a missing return. `binary` stores x y z
    as F 8 to cover double fields; ascii and binary_compressed as F 4."""
    import lzf

    n = width * height
    points, normals = sphere(n, np.array([1.0, -2.0, 3.0]), 2.0)
    points[::7] = np.nan
    fields = list(PCD_FIELDS)
    if encoding == "binary":
        fields[:3] = [("x", "F", 8), ("y", "F", 8), ("z", "F", 8)]
    dtype = np.dtype([(name, {"F": "<f", "U": "<u"}[t] + str(size)) for name, t, size in fields])
    records = np.zeros(n, dtype=dtype)
    for c, name in enumerate(["x", "y", "z"]):
        records[name] = points[:, c]
        records["normal_" + name] = normals[:, c]
    records["intensity"] = np.arange(n) % 1000
    header = pcd_header(width, height, encoding, fields)
    if encoding == "ascii":
        lines = [
            " ".join(
                "nan" if math.isnan(v) else repr(float(np.float32(v))) for v in list(r)[:6]
            )
            + f" {r[6]}"
            for r in records
        ]
        body = ("\n".join(lines) + "\n").encode()
    elif encoding == "binary":
        body = records.tobytes()
    else:
        columns = b"".join(records[name].tobytes() for name, _, _ in fields)
        compressed = lzf.compress(columns)
        body = struct.pack("<II", len(compressed), len(columns)) + compressed
    with open(path, "wb") as f:
        f.write(header + body)
    finite = ~np.isnan(points[:, 0])
    stored = np.stack([records[c].astype(np.float64) for c in ["x", "y", "z"]], axis=1)
    stored_normals = np.stack(
        [records["normal_" + c].astype(np.float64) for c in ["x", "y", "z"]], axis=1
    )
    write_xyz(path + ".xyz", stored[finite], stored_normals[finite])
    print(f"ok: {path} {encoding}, {n} points, {n - finite.sum()} NaN")


def main():
    kind, out = sys.argv[1], sys.argv[2]
    if kind == "las":
        if len(sys.argv) > 5:
            write_las(out, sys.argv[3], int(sys.argv[4]), n=int(sys.argv[5]))
        else:
            write_las(out, sys.argv[3], int(sys.argv[4]))
    elif kind == "big-laz":
        write_big_laz(out, int(sys.argv[3]))
    elif kind == "e57":
        if len(sys.argv) > 3:
            write_e57(out, n=int(sys.argv[3]))
        else:
            write_e57(out)
    elif kind == "pcd":
        if len(sys.argv) > 4:
            write_pcd(out, sys.argv[3], width=int(sys.argv[4]), height=2)
        else:
            write_pcd(out, sys.argv[3])
    else:
        sys.exit(f"unknown kind {kind}")


if __name__ == "__main__":
    main()
