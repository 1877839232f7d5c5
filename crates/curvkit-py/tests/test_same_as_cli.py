"""Every function gives the numbers the library gives through the ``curvkit`` command, on
analytic shapes: bit for bit, since both run the same Rust code on the same values."""

import numpy as np

import curvkit
from conftest import assert_same_as_cli, sphere_grid, sphere_points


def test_grid_sphere_3d_both_axis_orders(cli, tmp_path):
    phi, origin = sphere_grid()
    np.save(tmp_path / "phi.npy", phi)
    cli("curvature", tmp_path / "phi.npy", "--npy-origin", "-3,-3,-3", "--npy-spacing", "0.1", "-o", tmp_path / "ref.vtp")
    result = curvkit.curvature_grid(phi, 0.1, origin)
    assert_same_as_cli(result, tmp_path / "ref.vtp")
    assert result.method == "level-set/general"
    # the same grid stored with the last axis as x
    again = curvkit.curvature_grid(np.ascontiguousarray(phi.transpose(2, 1, 0)), 0.1, origin, axes="zyx")
    assert_same_as_cli(again, tmp_path / "ref.vtp")
    # a Fortran-ordered view goes in without conversion and still means phi[i, j, k]
    assert_same_as_cli(curvkit.curvature_grid(np.asfortranarray(phi), 0.1, origin), tmp_path / "ref.vtp")


def test_grid_methods_and_options(cli, tmp_path):
    phi, origin = sphere_grid(radius=1.5, spacing=0.125, half=2.5)
    np.save(tmp_path / "phi.npy", phi)
    for method, extra in [("shape-operator", []), ("variation-of-normal", ["--no-offset-correction"])]:
        out = tmp_path / f"{method}.vtp"
        cli("curvature", tmp_path / "phi.npy", "--npy-origin", "-2.5,-2.5,-2.5", "--npy-spacing", "0.125",
            "--method", method, *extra, "-o", out)
        result = curvkit.curvature_grid(phi, 0.125, origin, method=method, offset_correction=not extra)
        assert_same_as_cli(result, out)


def test_grid_circle_2d_and_integer_input(cli, tmp_path):
    x = np.arange(-2, 2.001, 0.05)
    X, Y = np.meshgrid(x, x, indexing="ij")
    phi = np.hypot(X, Y) - 1.0
    np.save(tmp_path / "phi.npy", phi)
    cli("curvature", tmp_path / "phi.npy", "--npy-origin", "-2,-2,0", "--npy-spacing", "0.05", "-o", tmp_path / "ref.vtp")
    result = curvkit.curvature_grid(phi, 0.05, (-2, -2))
    assert result.dimension == 2
    assert_same_as_cli(result, tmp_path / "ref.vtp")
    # integers are converted as the .npy reader converts them
    ints = np.round(phi * 20).astype(np.int32)
    np.save(tmp_path / "ints.npy", ints)
    cli("curvature", tmp_path / "ints.npy", "--npy-origin", "-2,-2,0", "--npy-spacing", "0.05", "-o", tmp_path / "ints.vtp")
    assert_same_as_cli(curvkit.curvature_grid(ints, 0.05, (-2, -2)), tmp_path / "ints.vtp")


def test_grid_torus_from_a_vti_the_command_wrote(cli, tmp_path):
    cli("shape", "torus", "--major", "3", "--minor", "1", "--spacing", "0.1", "-o", tmp_path / "torus.vti")
    cli("curvature", tmp_path / "torus.vti", "-o", tmp_path / "ref.vtp")
    grid = curvkit.read(tmp_path / "torus.vti")
    assert_same_as_cli(curvkit.curvature_grid(grid.phi, grid.spacing, grid.origin), tmp_path / "ref.vtp")


def test_points_sphere_with_and_without_normals(cli, tmp_path):
    p = sphere_points()
    np.savetxt(tmp_path / "cloud.xyz", p, fmt="%.17g")
    cli("curvature", tmp_path / "cloud.xyz", "-o", tmp_path / "ref.vtp")
    result = curvkit.curvature_points(p)
    assert_same_as_cli(result, tmp_path / "ref.vtp")
    assert result.method.startswith("point-cloud/jet-d2")
    assert {"principal_direction_1", "jet_residual", "surface_variation"} <= set(result.names)

    cli("curvature", tmp_path / "cloud.xyz", "-k", "30", "--degree", "3", "--viewpoint", "0,0,0",
        "-o", tmp_path / "inward.vtp")
    assert_same_as_cli(curvkit.curvature_points(p, k=30, degree=3, viewpoint=(0, 0, 0)), tmp_path / "inward.vtp")

    n = p / 2.0
    np.savetxt(tmp_path / "oriented.xyz", np.hstack([p, n]), fmt="%.17g")
    cli("curvature", tmp_path / "oriented.xyz", "-o", tmp_path / "oriented.vtp")
    assert_same_as_cli(curvkit.curvature_points(p, normals=n), tmp_path / "oriented.vtp")


def test_points_float32_input_is_converted_exactly(cli, tmp_path):
    p = sphere_points(3000).astype(np.float32)
    np.savetxt(tmp_path / "cloud.xyz", p.astype(np.float64), fmt="%.17g")
    cli("curvature", tmp_path / "cloud.xyz", "--radius", "0.5", "-o", tmp_path / "ref.vtp")
    assert_same_as_cli(curvkit.curvature_points(p, radius=0.5), tmp_path / "ref.vtp")


def test_mesh_sphere_and_torus_every_method(cli, tmp_path):
    # marching-cubes meshes of analytic level sets, as `curvkit convert` makes them
    cli("shape", "sphere", "--radius", "2", "--spacing", "0.2", "-o", tmp_path / "sphere.vti")
    cli("convert", tmp_path / "sphere.vti", "-o", tmp_path / "sphere.ply")
    cli("shape", "torus", "--major", "3", "--minor", "1", "--spacing", "0.2", "-o", tmp_path / "torus.vti")
    cli("convert", tmp_path / "torus.vti", "-o", tmp_path / "torus.off")
    for name in ("sphere.ply", "torus.off"):
        mesh = curvkit.read(tmp_path / name)
        for method in ("auto", "operators", "fit", "tensor"):
            out = tmp_path / f"{name}.{method}.vtp"
            cli("curvature", tmp_path / name, "--method", method, "-o", out)
            result = curvkit.curvature_mesh(mesh.vertices, mesh.faces, method=method)
            assert_same_as_cli(result, out)
            assert result.triangles.shape == mesh.faces.shape
    cli("curvature", tmp_path / "sphere.ply", "--integrated", "--rings", "2", "--method", "fit", "-o", tmp_path / "int.vtp")
    mesh = curvkit.read(tmp_path / "sphere.ply")
    result = curvkit.curvature_mesh(mesh.vertices, mesh.faces.astype(np.uint32), integrated=True, rings=2, method="fit")
    assert_same_as_cli(result, tmp_path / "int.vtp")
    np.testing.assert_array_equal(result.vertex_area, curvkit.read(tmp_path / "int.vtp", points=True).fields["VertexArea"])


def test_normals_match_the_normals_command(cli, tmp_path):
    p = sphere_points(4000)
    np.savetxt(tmp_path / "cloud.xyz", p, fmt="%.17g")
    cli("normals", tmp_path / "cloud.xyz", "--jet-degree", "2", "-o", tmp_path / "ref.vtp")
    result = curvkit.normals(p, jet_degree=2)
    ref = curvkit.read(tmp_path / "ref.vtp", points=True)
    np.testing.assert_allclose(result.normals, ref.normals, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(result.surface_variation, ref.fields["SurfaceVariation"])
    np.testing.assert_array_equal(result.quality, ref.fields["Quality"])
    assert np.all(np.sum(result.normals * p, axis=1) > 0)


def test_written_results_are_the_commands_files(cli, tmp_path):
    phi, origin = sphere_grid(spacing=0.2)
    np.save(tmp_path / "phi.npy", phi)
    for ext in ("vtp", "ply"):
        cli("curvature", tmp_path / "phi.npy", "--npy-origin", "-3,-3,-3", "--npy-spacing", "0.2", "-o", tmp_path / f"ref.{ext}")
        curvkit.write(tmp_path / f"py.{ext}", curvkit.curvature_grid(phi, 0.2, origin))
        assert (tmp_path / f"py.{ext}").read_bytes() == (tmp_path / f"ref.{ext}").read_bytes()


def cube_grid(spacing=0.1, half=3.0, edge=2.0):
    x = np.arange(-half, half + spacing / 2, spacing)
    X, Y, Z = np.meshgrid(x, x, x, indexing="ij")
    return np.maximum(np.maximum(abs(X), abs(Y)), abs(Z)) - edge, (-half, -half, -half)


def test_detect_grid_and_points_as_the_command_detects(cli, tmp_path):
    import json

    phi, origin = cube_grid()
    np.save(tmp_path / "cube.npy", phi)
    grid = ["--npy-origin", "-3,-3,-3", "--npy-spacing", "0.1"]
    cases = [
        ([], {}),
        (["--threshold", "auto"], {"threshold": "auto"}),
        (["--threshold", "2", "--no-gaussian-test", "--margin", "0.2"],
         {"threshold": 2.0, "gaussian_test": False, "margin": 0.2}),
        (["--detector", "normal-angle", "--angle", "20", "--box", "5"],
         {"detector": "normal-angle", "angle": 20, "box": 5}),
    ]
    for k, (flags, keywords) in enumerate(cases):
        out, regions = tmp_path / f"ref{k}.vtp", tmp_path / f"ref{k}.json"
        cli("detect", tmp_path / "cube.npy", *grid, *flags, "-o", out, "--regions", regions)
        found = curvkit.detect(curvkit.curvature_grid(phi, 0.1, origin), **keywords)
        assert_same_as_cli(found.field, out)
        assert found.regions == json.loads(regions.read_text()), flags
        assert {"feature_markers", "region_id", "surface_type", "shape_index", "curvedness"} <= set(found.field.names)

    p = sphere_points()
    np.savetxt(tmp_path / "cloud.xyz", p, fmt="%.17g")
    cli("detect", tmp_path / "cloud.xyz", "--cells", "8", "-o", tmp_path / "cloud.vtp", "--regions", tmp_path / "cloud.json")
    found = curvkit.detect(curvkit.curvature_points(p), cells=8)
    assert_same_as_cli(found.field, tmp_path / "cloud.vtp")
    assert found.regions == json.loads((tmp_path / "cloud.json").read_text())
    # the written detection reads back as the command's file
    curvkit.write(tmp_path / "again.vtp", found.field)
    assert_same_as_cli(found.field, tmp_path / "again.vtp")
