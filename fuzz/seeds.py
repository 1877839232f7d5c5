#!/usr/bin/env python3
"""Writes the seed inputs of every fuzz target into SEEDS/<target>/ (default fuzz/seeds).

Seeds are small: the repository's own small test files where they exist (the VTK fixtures),
and otherwise tiny files of each format in its common variants (ASCII and binary, both byte
orders, comments, polygons, headers), so that the fuzzer starts from every branch a real file
takes. `scripts/fuzz.sh` merges them into fuzz/corpus/<target>/ with `cargo fuzz cmin`.
"""
import io
import pathlib
import random
import shutil
import struct
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
CUBE_V = [(x, y, z) for z in (0, 1) for y in (0, 1) for x in (0, 1)]
CUBE_QUADS = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
CUBE_TRIS = [t for q in CUBE_QUADS for t in ((q[0], q[1], q[2]), (q[0], q[2], q[3]))]


def write(folder, name, data):
    folder.mkdir(parents=True, exist_ok=True)
    (folder / name).write_bytes(data if isinstance(data, bytes) else data.encode())


def vti(out):
    for f in sorted((ROOT / "crates/curvkit/tests/data/vtk").glob("*.vti")):
        shutil.copy(f, out / f.name)
    values = " ".join(str(i / 13 - 1) for i in range(27))
    write(out, "ascii_2d.vti", f"""<?xml version="1.0"?>
<VTKFile type="ImageData" version="1.0" byte_order="LittleEndian">
<ImageData WholeExtent="0 8 0 2 0 0" Origin="0 0 0" Spacing="0.5 0.5 0.5">
<Piece Extent="0 8 0 2 0 0"><PointData Scalars="phi">
<DataArray type="Float32" Name="phi" format="ascii">{values}</DataArray>
</PointData></Piece></ImageData></VTKFile>
""")


def vtp(out):
    shutil.copy(ROOT / "crates/curvkit/tests/data/vtk/triangles.vtp", out / "triangles.vtp")


def npy_bytes(shape, dtype, values, fortran=False):
    """A version 1.0 .npy file (written by hand: the seeds need no NumPy)."""
    shape_text = "(" + "".join(f"{n}, " for n in shape).rstrip(" ") + ")"
    if len(shape) > 1:
        shape_text = shape_text.replace(",)", ")")
    header = f"{{'descr': '{dtype}', 'fortran_order': {fortran}, 'shape': {shape_text}, }}"
    header += " " * (63 - (len(header) + 10) % 64) + "\n"
    code = {"f8": "d", "f4": "f", "i2": "h", "u1": "B", "i8": "q"}[dtype[1:]]
    order = ">" if dtype[0] == ">" else "<"
    data = b"".join(struct.pack(order + code, v) for v in values)
    return b"\x93NUMPY\x01\x00" + struct.pack("<H", len(header)) + header.encode() + data


def npy(out):
    shape = (5, 5, 5)
    phi = [((i - 2) ** 2 + (j - 2) ** 2 + (k - 2) ** 2) ** 0.5 - 1.5
           for i in range(5) for j in range(5) for k in range(5)]
    for dtype in ("<f8", ">f4", "<i2", "|u1", "<i8"):
        values = phi if dtype[1] == "f" else [max(0, round(4 * v) + 4) for v in phi]
        name = f"grid3_{dtype[1:]}{'_be' if dtype[0] == '>' else ''}.npy"
        write(out, name, npy_bytes(shape, dtype, values))
    write(out, "grid2_fortran.npy", npy_bytes((5, 5), "<f8", phi[:25], fortran=True))


def ply_header(fmt, n_v, n_f, extra=""):
    return (f"ply\nformat {fmt} 1.0\ncomment seed\nelement vertex {n_v}\nproperty float x\n"
            f"property float y\nproperty float z\n{extra}element face {n_f}\n"
            "property list uchar int vertex_indices\nend_header\n")


def ply(out):
    text = ply_header("ascii", 8, 6) + "".join(f"{x} {y} {z}\n" for x, y, z in CUBE_V)
    text += "".join("4 " + " ".join(map(str, q)) + "\n" for q in CUBE_QUADS)
    write(out, "cube_ascii.ply", text)
    for fmt, e in (("binary_little_endian", "<"), ("binary_big_endian", ">")):
        body = b"".join(struct.pack(e + "3f", *v) for v in CUBE_V)
        body += b"".join(struct.pack(e + "B3i", 3, *t) for t in CUBE_TRIS)
        write(out, f"cube_{fmt}.ply", ply_header(fmt, 8, 12).encode() + body)
    normals = "property float nx\nproperty float ny\nproperty float nz\nproperty uchar red\n"
    text = ply_header("ascii", 8, 0, normals)
    text += "".join(f"{x} {y} {z} {x - .5} {y - .5} {z - .5} 200\n" for x, y, z in CUBE_V)
    write(out, "points_normals_ascii.ply", text)


def obj(out):
    text = "# cube\no cube\n" + "".join(f"v {x} {y} {z}\n" for x, y, z in CUBE_V)
    text += "vn 0 0 1\nvt 0 0\n"
    text += "".join("f " + " ".join(f"{i + 1}/1/1" for i in q) + "\n" for q in CUBE_QUADS)
    write(out, "cube_quads.obj", text)
    text = "".join(f"v {x} {y} {z}\n" for x, y, z in CUBE_V)
    text += "".join("f " + " ".join(str(i - 8) for i in t) + "\n" for t in CUBE_TRIS)
    write(out, "cube_negative.obj", text)


def off(out):
    text = "OFF\n# cube\n8 6 12\n" + "".join(f"{x} {y} {z}\n" for x, y, z in CUBE_V)
    text += "".join("4 " + " ".join(map(str, q)) + "\n" for q in CUBE_QUADS)
    write(out, "cube.off", text)
    text = "COFF\n8 12 0\n" + "".join(f"{x} {y} {z} 255 0 0 255\n" for x, y, z in CUBE_V)
    text += "".join("3 " + " ".join(map(str, t)) + "\n" for t in CUBE_TRIS)
    write(out, "cube_colour.off", text)


def stl(out):
    # the first byte picks the weld tolerance (see curvkit::fuzzing::stl)
    text = "solid cube\n"
    for t in CUBE_TRIS:
        text += " facet normal 0 0 0\n  outer loop\n"
        text += "".join("   vertex {} {} {}\n".format(*CUBE_V[i]) for i in t)
        text += "  endloop\n endfacet\n"
    text += "endsolid cube\n"
    write(out, "cube_ascii.stl", b"\x00" + text.encode())
    body = b"\0" * 80 + struct.pack("<I", len(CUBE_TRIS))
    for t in CUBE_TRIS:
        body += struct.pack("<3f", 0, 0, 0) + b"".join(struct.pack("<3f", *CUBE_V[i]) for i in t)
        body += b"\0\0"
    for pick in range(4):
        write(out, f"cube_binary_weld{pick}.stl", bytes([pick]) + body)


def points_text(out):
    # the first byte picks the dialect: 0 xyz, 1 csv, 2 pts (see curvkit::fuzzing::points_text)
    rng = random.Random(16)
    pts = [(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)) for _ in range(12)]
    write(out, "plain.xyz", b"\0" + "".join(f"{x} {y} {z}\n" for x, y, z in pts).encode())
    write(out, "normals.xyz", b"\0" + "# points\n".encode() + "".join(
        f"{x}\t{y}\t{z}\t0 0 1\n" for x, y, z in pts).encode())
    write(out, "plane.xyz", b"\0" + "".join(f"{x} {y}\n" for x, y, _ in pts).encode())
    write(out, "header.csv", b"\1" + "\ufeffx,y,z,nx,ny,nz,intensity\n".encode() + "".join(
        f"{x},{y},{z},0,0,1,{i}\n" for i, (x, y, z) in enumerate(pts)).encode())
    write(out, "leica.pts", b"\2" + f"{len(pts)}\n".encode() + "".join(
        f"{x} {y} {z} 12 200 100 50\n" for x, y, z in pts).encode())
    bunny = (ROOT / "examples/data/bunny.xyz").read_text().splitlines()[:40]
    write(out, "bunny_head.xyz", b"\0" + ("\n".join(bunny) + "\n").encode())


def structured(out, seed):
    # the estimator targets decode their input with `arbitrary`: random bytes of a few sizes
    rng = random.Random(seed)
    for size in (64, 256, 1024, 4096):
        write(out, f"random_{size}", bytes(rng.randrange(256) for _ in range(size)))


def main():
    seeds = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "fuzz/seeds"
    for name, make in [("vti", vti), ("vtp", vtp), ("npy", npy), ("ply", ply), ("obj", obj),
                       ("off", off), ("stl", stl), ("points_text", points_text)]:
        (seeds / name).mkdir(parents=True, exist_ok=True)
        make(seeds / name)
    for i, name in enumerate(["mesh_estimators", "point_cloud_estimators", "level_set_estimators"]):
        structured(seeds / name, i)


if __name__ == "__main__":
    main()
