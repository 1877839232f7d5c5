"""Writes the small VTK files curvkit's reader tests use, with VTK's own Python writers.

Run from this folder: python3 make_fixtures.py (needs `pip install vtk`). The grid is 5 x 4 x 3
points, extent starting at (-2, 1, 0), origin (0.5, -1, 2), spacing 0.25; point (i, j, k) of the
extent holds phi = i + 10 j + 100 k (Float64, active scalars), f32 = phi / 4 (Float32),
i32 = -phi (Int32) and vec = (i, j, k) (3 components).
"""
import vtk

def image(spacing=(0.25, 0.25, 0.25)):
    img = vtk.vtkImageData()
    img.SetExtent(-2, 2, 1, 4, 0, 2)
    img.SetOrigin(0.5, -1.0, 2.0)
    img.SetSpacing(*spacing)
    n = img.GetNumberOfPoints()
    phi, f32, i32, vec = vtk.vtkDoubleArray(), vtk.vtkFloatArray(), vtk.vtkIntArray(), vtk.vtkDoubleArray()
    for a, name in [(phi, "phi"), (f32, "f32"), (i32, "i32"), (vec, "vec")]:
        a.SetName(name)
    vec.SetNumberOfComponents(3)
    for k in range(0, 3):
        for j in range(1, 5):
            for i in range(-2, 3):
                v = i + 10 * j + 100 * k
                phi.InsertNextValue(v)
                f32.InsertNextValue(v / 4)
                i32.InsertNextValue(-v)
                vec.InsertNextTuple3(i, j, k)
    assert phi.GetNumberOfTuples() == n
    img.GetPointData().SetScalars(phi)
    for a in (f32, i32, vec):
        img.GetPointData().AddArray(a)
    return img

def write(img, name, configure=lambda w: None):
    w = vtk.vtkXMLImageDataWriter()
    w.SetInputData(img)
    w.SetFileName(name)
    configure(w)
    assert w.Write() == 1

write(image(), "default.vti")  # appended, base64, zlib, UInt32 header
def raw64(w):
    w.SetEncodeAppendedData(False); w.SetHeaderTypeToUInt64()
write(image(), "appended_raw_zlib_uint64.vti", raw64)
def raw32(w):
    w.SetEncodeAppendedData(False); w.SetCompressorTypeToNone()
write(image(), "appended_raw_uint32.vti", raw32)
def binary(w):
    w.SetDataModeToBinary(); w.SetCompressorTypeToNone(); w.SetHeaderTypeToUInt64()
write(image(), "inline_base64_uint64.vti", binary)
def binary_zlib(w):
    w.SetDataModeToBinary()
write(image(), "inline_base64_zlib_uint32.vti", binary_zlib)
write(image(), "ascii.vti", lambda w: w.SetDataModeToAscii())
def big(w):
    w.SetEncodeAppendedData(False); w.SetByteOrderToBigEndian()
write(image(), "appended_raw_zlib_bigendian.vti", big)
write(image((0.25, 0.25, 0.5)), "nonuniform_spacing.vti")
rotated = image()
rotated.SetDirectionMatrix(0, -1, 0, 1, 0, 0, 0, 0, 1)
write(rotated, "rotated.vti")

# Two triangles with a point array, for the PolyData reader.
poly = vtk.vtkPolyData()
points = vtk.vtkPoints()
for p in [(0, 0, 0), (1, 0, 0), (0, 1, 0), (1, 1, 0.5)]:
    points.InsertNextPoint(*p)
poly.SetPoints(points)
cells = vtk.vtkCellArray()
for tri in [(0, 1, 2), (1, 3, 2)]:
    cells.InsertNextCell(3, tri)
poly.SetPolys(cells)
h = vtk.vtkDoubleArray()
h.SetName("MeanCurvature")
for v in [0.0, 0.5, 1.0, 1.5]:
    h.InsertNextValue(v)
poly.GetPointData().AddArray(h)
w = vtk.vtkXMLPolyDataWriter()
w.SetInputData(poly)
w.SetFileName("triangles.vtp")
w.SetEncodeAppendedData(False)
assert w.Write() == 1
