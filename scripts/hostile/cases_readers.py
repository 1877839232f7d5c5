"""Hostile inputs of issue 16 for the readers (see run.py for the contract).

Each case regenerates its input at the size the issue names and returns the `curvkit`
arguments that read it.
"""

import math
import struct
import zlib

BLOCK = 1 << 15


def _curvature(tmp, name, *extra):
    return ["curvature", str(tmp / name), "-o", str(tmp / "out.vtp"), *extra]


def _vti(extent, arrays_xml, appended=b"", compressed=False, spacing="1 1 1", attributes=""):
    ext = " ".join(str(e) for e in extent)
    compressor = ' compressor="vtkZLibDataCompressor"' if compressed else ""
    head = (
        '<?xml version="1.0"?>\n'
        f'<VTKFile type="ImageData" version="1.0" byte_order="LittleEndian" '
        f'header_type="UInt64"{compressor}{attributes}>\n'
        f'<ImageData WholeExtent="{ext}" Origin="0 0 0" Spacing="{spacing}">\n'
        f'<Piece Extent="{ext}">\n{arrays_xml}</Piece></ImageData>\n'
    ).encode()
    if appended:
        return head + b'<AppendedData encoding="raw">\n_' + appended + b"\n</AppendedData>\n</VTKFile>\n"
    return head + b"</VTKFile>\n"


def vti_int8_zlib_950k(tmp):
    # 820³ Int8 zeros in 32 KiB zlib blocks: a ~950 KB file that declares 551 M values
    # (4.4 GB as f64).
    n = 820
    total = n**3
    blocks = math.ceil(total / BLOCK)
    last = total - (blocks - 1) * BLOCK
    full = zlib.compress(bytes(BLOCK), 9)
    tail = zlib.compress(bytes(last), 9)
    header = struct.pack("<3Q", blocks, BLOCK, 0 if last == BLOCK else last)
    header += struct.pack(f"<{blocks}Q", *([len(full)] * (blocks - 1) + [len(tail)]))
    data = header + full * (blocks - 1) + tail
    arrays = (
        '<PointData Scalars="phi"><DataArray type="Int8" Name="phi" format="appended" '
        'offset="0"/></PointData>\n'
    )
    (tmp / "int8.vti").write_bytes(_vti([0, n - 1] * 3, arrays, data, compressed=True))
    return _curvature(tmp, "int8.vti")


def npy_zero_by_huge_shape(tmp):
    top = 2**64 - 1
    header = f"{{'descr': '<f8', 'fortran_order': False, 'shape': (0, {top}, {top}), }}"
    header += " " * ((64 - (10 + len(header) + 1) % 64) % 64) + "\n"
    data = b"\x93NUMPY\x01\x00" + struct.pack("<H", len(header)) + header.encode()
    (tmp / "huge.npy").write_bytes(data)
    return _curvature(tmp, "huge.npy", "--npy-spacing", "1", "--npy-origin", "0,0,0")


def ply_ascii_element_without_properties(tmp):
    text = (
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
        f"property float z\nelement nothing {2**64 - 1}\nend_header\n0 0 0\n1 0 0\n0 1 0\n"
    )
    (tmp / "count.ply").write_text(text)
    return _curvature(tmp, "count.ply")


def vti_200k_attributes(tmp):
    attributes = "".join(f' a{i}="{i}"' for i in range(200_000))
    arrays = '<PointData><DataArray type="Float64" Name="phi">0</DataArray></PointData>\n'
    (tmp / "attrs.vti").write_bytes(_vti([0, 0, 0, 0, 0, 0], arrays, attributes=attributes))
    return _curvature(tmp, "attrs.vti")


def _sphere_triangles(rings, segments, radius=1.0, centre=(0.0, 0.0, 0.0)):
    """A UV sphere as a triangle list (corner coordinates), counter-clockwise from outside."""
    def point(i, j):
        theta = math.pi * i / rings
        phi = 2 * math.pi * j / segments
        return (
            centre[0] + radius * math.sin(theta) * math.cos(phi),
            centre[1] + radius * math.sin(theta) * math.sin(phi),
            centre[2] + radius * math.cos(theta),
        )

    triangles = []
    for i in range(rings):
        for j in range(segments):
            a, b = point(i, j), point(i + 1, j)
            c, d = point(i + 1, j + 1), point(i, j + 1)
            if i > 0:
                triangles.append((a, b, d))
            if i < rings - 1:
                triangles.append((b, c, d))
    return triangles


def _binary_stl(triangles):
    out = bytearray(80) + struct.pack("<I", len(triangles))
    for tri in triangles:
        out += struct.pack("<3f", 0, 0, 0)
        for corner in tri:
            out += struct.pack("<3f", *corner)
        out += b"\0\0"
    return bytes(out)


def stl_weld_tolerance_1e300(tmp):
    (tmp / "sphere.stl").write_bytes(_binary_stl(_sphere_triangles(100, 101)))
    return _curvature(tmp, "sphere.stl", "--weld-tolerance", "1e-300")


def stl_bbox_of_a_few_hundred_ulps(tmp):
    # ASCII coordinates parse as f64: a 20k-triangle sphere of radius 100 f64 ulps around 1.
    ulp = 2.0**-52
    triangles = _sphere_triangles(100, 101, radius=100 * ulp, centre=(1.0, 1.0, 1.0))
    lines = ["solid tiny"]
    for tri in triangles:
        lines += ["facet normal 0 0 0", "outer loop"]
        lines += ["vertex %r %r %r" % corner for corner in tri]
        lines += ["endloop", "endfacet"]
    lines.append("endsolid tiny\n")
    (tmp / "tiny.stl").write_text("\n".join(lines))
    return _curvature(tmp, "tiny.stl")


def stl_inf_coordinate(tmp):
    triangles = _sphere_triangles(10, 10)
    triangles[5] = ((math.inf, 0.0, 0.0),) + triangles[5][1:]
    (tmp / "inf.stl").write_bytes(_binary_stl(triangles))
    return _curvature(tmp, "inf.stl")


def nul_bytes_10mb_xyz(tmp):
    (tmp / "nul.xyz").write_bytes(bytes(10 << 20))
    return _curvature(tmp, "nul.xyz")


def nul_bytes_10mb_obj(tmp):
    (tmp / "nul.obj").write_bytes(bytes(10 << 20))
    return _curvature(tmp, "nul.obj")


def ply_header_over_1mib(tmp):
    comments = "comment " + "x" * 70 + "\n"
    text = "ply\nformat ascii 1.0\n" + comments * (1 + (1 << 20) // len(comments))
    text += "element vertex 0\nend_header\n"
    (tmp / "long.ply").write_text(text)
    return _curvature(tmp, "long.ply")


def text_renamed_obj(tmp):
    (tmp / "letter.obj").write_text("Dear reader,\nthis is a letter, not a mesh.\n")
    return _curvature(tmp, "letter.obj")


def off_without_header(tmp):
    (tmp / "headless.off").write_text("3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")
    return _curvature(tmp, "headless.off")


def xyz_with_a_word(tmp):
    lines = [f"{math.cos(i)} {math.sin(i)} {i * 0.01}" for i in range(1000)]
    lines[500] = "0.5 0.5 zero"
    (tmp / "word.xyz").write_text("\n".join(lines) + "\n")
    return _curvature(tmp, "word.xyz")


def vti_cell_data_only(tmp):
    values = " ".join("0.5" for _ in range(27))
    arrays = (
        "<PointData/>\n<CellData Scalars=\"phi\"><DataArray type=\"Float64\" Name=\"phi\" "
        f'format="ascii">{values}</DataArray></CellData>\n'
    )
    (tmp / "cells.vti").write_bytes(_vti([0, 3] * 3, arrays))
    return _curvature(tmp, "cells.vti")


def _sphere_vti(tmp, name, spacing):
    n = 16
    c = (n - 1) / 2
    values = " ".join(
        repr((math.sqrt((i - c) ** 2 + (j - c) ** 2 + (k - c) ** 2) - 5) * spacing)
        for k in range(n)
        for j in range(n)
        for i in range(n)
    )
    arrays = (
        '<PointData Scalars="phi"><DataArray type="Float64" Name="phi" format="ascii">'
        f"{values}</DataArray></PointData>\n"
    )
    s = repr(spacing)
    (tmp / name).write_bytes(_vti([0, n - 1] * 3, arrays, spacing=f"{s} {s} {s}"))


def spacing_subnormal_vti(tmp):
    _sphere_vti(tmp, "sub.vti", 1e-310)
    return _curvature(tmp, "sub.vti")


def spacing_subnormal_vti_to_ply(tmp):
    _sphere_vti(tmp, "sub.vti", 1e-310)
    return ["curvature", str(tmp / "sub.vti"), "-o", str(tmp / "out.ply")]


def spacing_subnormal_npy(tmp):
    header = "{'descr': '<f8', 'fortran_order': False, 'shape': (8, 8, 8), }"
    header += " " * ((64 - (10 + len(header) + 1) % 64) % 64) + "\n"
    data = struct.pack("<512d", *[(abs(i % 8 - 3.5) - 2) for i in range(512)])
    (tmp / "sub.npy").write_bytes(
        b"\x93NUMPY\x01\x00" + struct.pack("<H", len(header)) + header.encode() + data
    )
    return _curvature(tmp, "sub.npy", "--npy-spacing", "1e-310", "--npy-origin", "0,0,0")


def cases():
    for make in [
        vti_int8_zlib_950k,
        npy_zero_by_huge_shape,
        ply_ascii_element_without_properties,
        vti_200k_attributes,
        stl_weld_tolerance_1e300,
        stl_bbox_of_a_few_hundred_ulps,
        stl_inf_coordinate,
        nul_bytes_10mb_xyz,
        nul_bytes_10mb_obj,
        ply_header_over_1mib,
        text_renamed_obj,
        off_without_header,
        xyz_with_a_word,
        vti_cell_data_only,
        spacing_subnormal_vti,
        spacing_subnormal_vti_to_ply,
        spacing_subnormal_npy,
    ]:
        yield make.__name__, make
