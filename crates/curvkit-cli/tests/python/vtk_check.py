"""Independent reader for curvkit's VTK output, using VTK's own Python package.

Called by tests/python_vtk.rs with one or more commands separated by `+` (VTK's import is slow,
so one interpreter runs them all):
  check-vti FILE RADIUS SPACING BAND   sphere level set written by `curvkit shape`
  check-sphere FILE RADIUS             `curvkit curvature` of that sphere
  check-torus FILE MAJOR MINOR         `curvkit curvature` of the bundled torus
  check-npy NPY VTI                    `curvkit shape` .npy equals its .vti, phi[i, j, k] at x, y, z
  write DIR                            .vti files written with VTK's writers and .npy with numpy
  same-arrays A B                      two .vtp files decode to the same arrays, points and cells
                                       (whatever their compression and integer widths)
Prints one line per check; exits non-zero with a reason on the first failure.
"""
import sys

import commands  # the scripts' shared command line, beside them

import numpy as np
from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy
from vtkmodules.vtkCommonDataModel import vtkImageData
from vtkmodules.vtkIOXML import (vtkXMLImageDataReader, vtkXMLImageDataWriter,
                                 vtkXMLPolyDataReader)

# What curvkit promises (README.md's output names, Quality bits of field.rs).
POINT_ARRAYS = {"MeanCurvature": 1, "GaussianCurvature": 1, "PrincipalCurvature1": 1,
                "PrincipalCurvature2": 1, "Normals": 3, "Quality": 1, "SamplePosition": 3,
                "LevelSetValue": 1}
QUALITY_BITS = ["boundary", "degenerate", "small-gradient", "incomplete-stencil",
                "beyond-resolution", "clamped-discriminant", "non-manifold",
                "too-few-neighbours", "ambiguous-normal", "ill-conditioned",
                "not-corrected-to-surface", "non-finite-input", "non-finite-result",
                "fitted"]
INVALID = 2 | 4 | 8 | 64 | 128 | 2048 | 4096


def expect(ok, message):
    if not ok:
        sys.exit("FAILED: " + message)
    print("ok:", message)


def grid_points(image):
    """World positions of an image's points, x fastest (VTK's order)."""
    e, o, h = image.GetExtent(), image.GetOrigin(), image.GetSpacing()
    axes = [o[a] + h[a] * np.arange(e[2 * a], e[2 * a + 1] + 1) for a in range(3)]
    z, y, x = np.meshgrid(axes[2], axes[1], axes[0], indexing="ij")
    return np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1)


def read(reader_type, path):
    reader = reader_type()
    reader.SetFileName(path)
    reader.Update()
    expect(reader.GetErrorCode() == 0, f"VTK reads {path} without error")
    return reader.GetOutput()


def check_vti(path, radius, spacing, band):
    image = read(vtkXMLImageDataReader, path)
    dims = image.GetDimensions()
    expect(all(d > 2 * radius / spacing for d in dims), f"grid {dims} covers the sphere")
    expect(np.allclose(image.GetSpacing(), spacing), f"spacing {image.GetSpacing()}")
    scalars = image.GetPointData().GetScalars()
    expect(scalars is not None and scalars.GetName() == "phi", "active scalars are `phi`")
    phi = vtk_to_numpy(scalars)
    points = grid_points(image)
    expect(np.allclose(points[-1], image.GetPoint(image.GetNumberOfPoints() - 1)), "point order")
    exact = np.clip(np.linalg.norm(points, axis=1) - radius, -band * spacing, band * spacing)
    err = np.abs(phi - exact).max()
    # curvkit builds the band in f32 (as OpenVDB stores it): |φ| ≤ 0.6 rounds by < 4e-8.
    expect(err < 1e-6, f"phi is the clipped signed distance at every point (max error {err:.2e})")


def check_npy(npy_path, vti_path):
    phi = np.load(npy_path)
    image = read(vtkXMLImageDataReader, vti_path)
    nx, ny, nz = image.GetDimensions()
    expect(phi.shape == (nx, ny, nz), f"npy shape {phi.shape} is (nx, ny, nz)")
    # VTK stores x fastest: reshape to [k, j, i] and transpose to [i, j, k].
    vti = vtk_to_numpy(image.GetPointData().GetScalars()).reshape(nz, ny, nx).transpose(2, 1, 0)
    expect(np.array_equal(phi, vti), "npy phi[i, j, k] equals the .vti value at point (i, j, k)")


def curvature_output(path):
    poly = read(vtkXMLPolyDataReader, path)
    n = poly.GetNumberOfPoints()
    expect(n > 100, f"{n} points")
    expect(poly.GetNumberOfVerts() == n, "one vertex cell per point")
    pd = poly.GetPointData()
    names = {pd.GetArrayName(i): pd.GetArray(i) for i in range(pd.GetNumberOfArrays())}
    for name, components in POINT_ARRAYS.items():
        expect(name in names, f"point data `{name}` present")
        expect(names[name].GetNumberOfComponents() == components, f"`{name}` has {components} components")
        expect(names[name].GetNumberOfTuples() == n, f"`{name}` has one tuple per point")
    expect(pd.GetScalars().GetName() == "MeanCurvature", "active scalars are MeanCurvature")
    expect(pd.GetNormals().GetName() == "Normals", "active normals are Normals")
    fd = poly.GetFieldData()
    bits = {fd.GetArrayName(i): int(vtk_to_numpy(fd.GetArray(i))[0])
            for i in range(fd.GetNumberOfArrays()) if fd.GetArrayName(i).startswith("Quality:")}
    expect(bits == {f"Quality:{name}": 1 << i for i, name in enumerate(QUALITY_BITS)},
           "field data names every Quality bit")
    method = bytes(vtk_to_numpy(fd.GetArray("CurvatureMethod")).astype(np.uint8)).decode()
    expect(method.startswith("level-set/"), f"CurvatureMethod is `{method}`")
    data = {name: vtk_to_numpy(array) for name, array in names.items()}
    quality = data["Quality"].astype(np.int64)
    valid = (quality & INVALID) == 0
    expect(valid.sum() > 0.9 * n, f"{valid.sum()} of {n} samples valid")
    invalid_values = np.abs(data["MeanCurvature"][~valid]).max(initial=0)
    expect(invalid_values == 0, "invalid samples have zero curvature")
    for name in ["MeanCurvature", "GaussianCurvature", "PrincipalCurvature1", "PrincipalCurvature2"]:
        expect(np.isfinite(data[name]).all(), f"`{name}` has no NaN")
    expect((data["PrincipalCurvature1"] >= data["PrincipalCurvature2"]).all(), "κ1 ≥ κ2")
    points = vtk_to_numpy(poly.GetPoints().GetData()).astype(np.float64)
    return points, data, valid


def check_sphere(path, radius):
    points, data, valid = curvature_output(path)
    r = np.linalg.norm(points, axis=1)
    expect(np.abs(r - radius).max() < 0.01 * radius, "points lie on the sphere")
    h = data["MeanCurvature"][valid]
    expect(np.abs(h * radius - 1).max() < 0.01, f"H = 1/R within 1% (mean {h.mean():.6f})")
    k = data["GaussianCurvature"][valid]
    expect(np.abs(k * radius**2 - 1).max() < 0.02, f"K = 1/R² within 2% (mean {k.mean():.6f})")
    for name in ["PrincipalCurvature1", "PrincipalCurvature2"]:
        expect(np.abs(data[name][valid] * radius - 1).max() < 0.02, f"{name} = 1/R within 2%")
    normals = data["Normals"][valid]
    outward = points[valid] / r[valid, None]
    expect((normals * outward).sum(axis=1).min() > 0.999, "normals point outward")
    samples = data["SamplePosition"][valid]
    distance = np.linalg.norm(samples, axis=1) - radius
    expect(np.abs(distance - data["LevelSetValue"][valid]).max() < 1e-3,
           "LevelSetValue is φ at SamplePosition")


def check_torus(path, major, minor):
    points, data, valid = curvature_output(path)
    rho = np.hypot(points[:, 0], points[:, 1])
    tube = np.hypot(rho - major, points[:, 2])
    expect(np.abs(tube - minor).max() < 0.01 * minor, "points lie on the torus")
    cos_v = (rho - major) / minor
    h = 0.5 * (1 / minor + cos_v / (major + minor * cos_v))
    k = cos_v / (minor * (major + minor * cos_v))
    err_h = np.abs(data["MeanCurvature"] - h)[valid].max()
    err_k = np.abs(data["GaussianCurvature"] - k)[valid].max()
    expect(err_h < 0.01 / minor, f"H matches the torus (max error {err_h:.2e})")
    expect(err_k < 0.01 / minor**2, f"K matches the torus (max error {err_k:.2e})")
    expect(data["GaussianCurvature"][valid].min() < -0.9 / (minor * (major - minor)),
           "K < 0 on the inner side")


def write(directory):
    """A sphere R = 3 centred at (0.3, -0.2, 0.1), extent starting at -32, spacing 0.15."""
    image = vtkImageData()
    image.SetExtent(-32, 31, -32, 31, -32, 31)
    image.SetOrigin(0.0, 0.0, 0.0)
    image.SetSpacing(0.15, 0.15, 0.15)
    points = grid_points(image)
    phi = np.linalg.norm(points - [0.3, -0.2, 0.1], axis=1) - 3.0
    array = numpy_to_vtk(phi, deep=True)
    array.SetName("distance")
    image.GetPointData().SetScalars(array)
    noise = numpy_to_vtk(np.sin(points[:, 0]).astype(np.float32), deep=True)
    noise.SetName("other")
    image.GetPointData().AddArray(noise)
    settings = {
        "vtk-default": lambda w: None,
        "paraview-default": lambda w: (w.SetEncodeAppendedData(False), w.SetHeaderTypeToUInt64()),
        "inline-binary": lambda w: w.SetDataModeToBinary(),
        "ascii": lambda w: w.SetDataModeToAscii(),
    }
    for name, configure in settings.items():
        writer = vtkXMLImageDataWriter()
        writer.SetInputData(image)
        writer.SetFileName(f"{directory}/{name}.vti")
        configure(writer)
        expect(writer.Write() == 1, f"VTK wrote {name}.vti")
    # The same sphere as numpy arrays: phi[i, j, k] at (-4.8, -4.8, -4.8) + (i, j, k)·0.15.
    axis = -4.8 + 0.15 * np.arange(64)
    x, y, z = np.meshgrid(axis, axis, axis, indexing="ij")
    phi = np.sqrt((x - 0.3) ** 2 + (y + 0.2) ** 2 + (z - 0.1) ** 2) - 3.0
    np.save(f"{directory}/xyz-f4.npy", phi.astype("<f4"))
    np.save(f"{directory}/xyz-fortran-be.npy", np.asfortranarray(phi.astype(">f8")))
    np.save(f"{directory}/zyx-f8.npy", np.ascontiguousarray(phi.transpose(2, 1, 0)))
    print("ok: numpy wrote xyz-f4.npy, xyz-fortran-be.npy, zyx-f8.npy")


def arrays_of(data):
    """Every array of a PolyData as numpy, by a name that says where it lives."""
    out = {"Points": vtk_to_numpy(data.GetPoints().GetData())}
    for where, attributes in (("point", data.GetPointData()), ("field", data.GetFieldData())):
        for i in range(attributes.GetNumberOfArrays()):
            array = attributes.GetAbstractArray(i)
            out[f"{where}:{array.GetName()}"] = vtk_to_numpy(array)
    for name, cells in (("Verts", data.GetVerts()), ("Polys", data.GetPolys())):
        out[f"{name}:connectivity"] = vtk_to_numpy(cells.GetConnectivityArray())
        out[f"{name}:offsets"] = vtk_to_numpy(cells.GetOffsetsArray())
    return out


def same_arrays(path_a, path_b):
    a = arrays_of(read(vtkXMLPolyDataReader, path_a))
    b = arrays_of(read(vtkXMLPolyDataReader, path_b))
    expect(sorted(a) == sorted(b), f"{path_a} and {path_b} hold the same arrays: {sorted(a)}")
    for name in sorted(a):
        expect(a[name].shape == b[name].shape and np.array_equal(a[name], b[name]),
               f"{name} decodes to the same {a[name].shape} values")


def same_samples(path_a, path_b):
    """Two level-set outputs hold the same samples, matched by their grid points
    (`SamplePosition`) whatever their order, with the same flags (but for whether H² − K
    rounded below zero) and values equal to a relative 10⁻⁴ of each array's largest: what
    estimating a dense volume on its tiles near the surface (f32 storage) must give against
    the dense grid."""
    a = arrays_of(read(vtkXMLPolyDataReader, path_a))
    b = arrays_of(read(vtkXMLPolyDataReader, path_b))
    expect(sorted(a) == sorted(b), f"{path_a} and {path_b} hold the same arrays")
    order_a = np.lexsort(a["point:SamplePosition"].T)
    order_b = np.lexsort(b["point:SamplePosition"].T)
    expect(np.array_equal(a["point:SamplePosition"][order_a], b["point:SamplePosition"][order_b]),
           f"the same {len(order_a)} grid points are samples")
    for name in sorted(a):
        x, y = a[name], b[name]
        if name.startswith(("field:", "Verts:", "Polys:")):
            expect(np.array_equal(x, y), f"{name} is the same")
            continue
        x, y = x[order_a], y[order_b]
        if name == "point:Quality":
            rounding = np.uint32(1 << 5)
            expect(np.array_equal(x & ~rounding, y & ~rounding), f"{name} is the same")
            continue
        scale = max(float(np.max(np.abs(x))), 1e-300)
        worst = float(np.max(np.abs(x - y))) / scale
        expect(worst <= 1e-4, f"{name} agrees to {worst:.1e} of its largest value")
    print(f"ok: {path_a} and {path_b} hold the same samples")


COMMANDS = {
    "same-arrays": same_arrays,
    "same-samples": same_samples,
    "check-vti": lambda f, r, h, b: check_vti(f, float(r), float(h), float(b)),
    "check-sphere": lambda f, r: check_sphere(f, float(r)),
    "check-torus": lambda f, major, minor: check_torus(f, float(major), float(minor)),
    "check-npy": check_npy,
    "write": write,
}

if __name__ == "__main__":
    commands.run(COMMANDS)
