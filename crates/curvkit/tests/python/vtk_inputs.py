"""Writes the VTK inputs of tests/vtk_inputs.rs with VTK's own writers, each beside the same
data in a format curvkit already reads (PLY from vtkPLYWriter, .vti from vtkXMLImageDataWriter,
XYZ text from numpy), so the test can compare what curvkit reads from both.

usage: vtk_inputs.py DIR
"""
import os
import sys

import numpy as np
import vtk
from vtk.util.numpy_support import numpy_to_vtk

out = sys.argv[1]


def path(name):
    return os.path.join(out, name)


def sphere_mesh():
    source = vtk.vtkSphereSource()
    source.SetRadius(3.0)
    source.SetThetaResolution(48)
    source.SetPhiResolution(32)
    normals = vtk.vtkPolyDataNormals()
    normals.SetInputConnection(source.GetOutputPort())
    normals.SplittingOff()
    normals.Update()
    return normals.GetOutput()


def quad_mesh():
    """A paraboloid patch of quads: polygons curvkit fan-triangulates."""
    plane = vtk.vtkPlaneSource()
    plane.SetOrigin(-1, -1, 0)
    plane.SetPoint1(1, -1, 0)
    plane.SetPoint2(-1, 1, 0)
    plane.SetResolution(24, 24)
    plane.Update()
    data = plane.GetOutput()
    points = data.GetPoints()
    for i in range(points.GetNumberOfPoints()):
        x, y, _ = points.GetPoint(i)
        points.SetPoint(i, x, y, 0.25 * (x * x + y * y))
    return data


def xml(writer, data, name, mode):
    writer.SetInputData(data)
    writer.SetFileName(path(name))
    if mode == "ascii":
        writer.SetDataModeToAscii()
    elif mode == "binary":
        writer.SetDataModeToBinary()
    else:
        writer.SetDataModeToAppended()
        writer.SetEncodeAppendedData(mode == "appended-base64")
    if mode.endswith("zlib"):
        writer.SetCompressorTypeToZLib()
    else:
        writer.SetCompressorTypeToNone()
    if mode.startswith("appended-raw-u64"):
        writer.SetHeaderTypeToUInt64()
    assert writer.Write() == 1, name


def legacy(writer, data, name, binary, version=None):
    writer.SetInputData(data)
    writer.SetFileName(path(name))
    if binary:
        writer.SetFileTypeToBinary()
    if version is not None:
        writer.SetFileVersion(version)
    assert writer.Write() == 1, name


def ply(data, name):
    writer = vtk.vtkPLYWriter()
    writer.SetInputData(data)
    writer.SetFileName(path(name))
    writer.SetFileTypeToBinary()
    assert writer.Write() == 1, name


def unstructured(data):
    append = vtk.vtkAppendFilter()
    append.SetInputData(data)
    append.Update()
    return append.GetOutput()


MODES = ["ascii", "binary", "appended-raw", "appended-raw-u64-zlib", "appended-base64", "binary-zlib"]

mesh = sphere_mesh()
ply(mesh, "sphere.ply")
for mode in MODES:
    xml(vtk.vtkXMLPolyDataWriter(), mesh, f"sphere-{mode}.vtp", mode)
    xml(vtk.vtkXMLUnstructuredGridWriter(), unstructured(mesh), f"sphere-{mode}.vtu", mode)
for binary in (False, True):
    kind = "binary" if binary else "ascii"
    legacy(vtk.vtkPolyDataWriter(), mesh, f"sphere-{kind}.vtk", binary)
    legacy(vtk.vtkPolyDataWriter(), mesh, f"sphere-{kind}-v42.vtk", binary, 42)
    legacy(vtk.vtkUnstructuredGridWriter(), unstructured(mesh), f"sphere-ug-{kind}.vtk", binary)

quads = quad_mesh()
ply(quads, "quads.ply")
xml(vtk.vtkXMLPolyDataWriter(), quads, "quads.vtp", "appended-raw-u64-zlib")
legacy(vtk.vtkPolyDataWriter(), quads, "quads.vtk", True)

# a point cloud with normals and an extra scalar, as vertex cells
rng = np.random.default_rng(7)
directions = rng.normal(size=(2000, 3))
directions /= np.linalg.norm(directions, axis=1)[:, None]
positions = 2.0 * directions
intensity = rng.uniform(size=2000)
np.savetxt(path("cloud.xyz"), np.hstack([positions, directions, intensity[:, None]]),
           header="x y z nx ny nz intensity", comments="", fmt="%.17g")
cloud = vtk.vtkPolyData()
points = vtk.vtkPoints()
points.SetData(numpy_to_vtk(positions, deep=True))
cloud.SetPoints(points)
normals = numpy_to_vtk(directions, deep=True)
normals.SetName("Normals")
cloud.GetPointData().SetNormals(normals)
values = numpy_to_vtk(intensity, deep=True)
values.SetName("intensity")
cloud.GetPointData().AddArray(values)
glyphs = vtk.vtkVertexGlyphFilter()
glyphs.SetInputData(cloud)
glyphs.Update()
cloud = glyphs.GetOutput()
xml(vtk.vtkXMLPolyDataWriter(), cloud, "cloud.vtp", "appended-raw")
xml(vtk.vtkXMLUnstructuredGridWriter(), unstructured(cloud), "cloud.vtu", "binary-zlib")
legacy(vtk.vtkPolyDataWriter(), cloud, "cloud-ascii.vtk", False)
legacy(vtk.vtkPolyDataWriter(), cloud, "cloud-binary.vtk", True)

# a signed distance to a sphere on a grid, as STRUCTURED_POINTS and as .vti
n, h = 40, 0.2
image = vtk.vtkImageData()
image.SetDimensions(n, n, n)
image.SetSpacing(h, h, h)
image.SetOrigin(-3.9, -3.9, -3.9)
axis = -3.9 + h * np.arange(n)
z, y, x = np.meshgrid(axis, axis, axis, indexing="ij")
phi = np.sqrt(x * x + y * y + z * z) - 2.5
array = numpy_to_vtk(phi.ravel(), deep=True)
array.SetName("phi")
image.GetPointData().SetScalars(array)
xml(vtk.vtkXMLImageDataWriter(), image, "grid.vti", "appended-raw")
for binary in (False, True):
    kind = "binary" if binary else "ascii"
    legacy(vtk.vtkStructuredPointsWriter(), image, f"grid-{kind}.vtk", binary)
print("ok: wrote", len(os.listdir(out)), "files")
