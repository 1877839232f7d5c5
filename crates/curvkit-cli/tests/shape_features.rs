//! `curvkit shape` for the shapes with sharp features: each written as a level set, a mesh and
//! a point cloud, read back and checked against the library's exact shape.

use curvkit::io::mesh_formats::read_mesh;
use curvkit::io::point_formats::read_point_cloud;
use curvkit::io::stl::WeldTolerance;
use curvkit::io::vtk;
use curvkit::shapes::FeatureShape;
use curvkit::{Vec3, io::ply};

mod common;
use common::{curvkit, ok, s, temp_dir};

#[test]
fn trench_as_level_set_mesh_and_points_with_the_defaults() {
    let dir = temp_dir("trench");
    let shape = FeatureShape::trench(1.0, 0.5, 2.0).unwrap();
    let vti = dir.join("t.vti");
    let stdout = ok(&curvkit(&[
        "shape",
        "trench",
        "--spacing",
        "0.1",
        "-o",
        s(&vti),
    ]));
    assert!(stdout.contains("trench, signed distance"), "{stdout}");
    let grid = vtk::read_image_data(&vti)
        .unwrap()
        .to_dense_grid3(None)
        .unwrap();
    let [nx, ny, nz] = grid.dims();
    let mut inside = 0;
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let p = grid.origin() + Vec3::new(i as f64, j as f64, k as f64) * 0.1;
                let d = shape.signed_distance(p);
                let v = grid.value([i, j, k]).unwrap();
                if d.abs() < 0.29 {
                    assert!((v - d).abs() < 1e-5, "{p:?}: {v} vs {d}");
                }
                if d < -1e-6 {
                    assert!(v < 0.0);
                    inside += 1;
                }
            }
        }
    }
    assert!(inside > 1000);

    let mesh_path = dir.join("t.ply");
    let stdout = ok(&curvkit(&[
        "shape",
        "trench",
        "--spacing",
        "0.1",
        "--as",
        "mesh",
        "-o",
        s(&mesh_path),
    ]));
    assert!(stdout.contains("mesh of"), "{stdout}");
    let mesh = read_mesh(&mesh_path, WeldTolerance::default())
        .unwrap()
        .into_mesh()
        .unwrap();
    let exact = shape.mesh(0.1).unwrap();
    assert_eq!(mesh.positions(), exact.positions());
    assert_eq!(mesh.triangles(), exact.triangles());
    assert!(mesh.report().is_clean());

    let xyz = dir.join("t.xyz");
    let stdout = ok(&curvkit(&[
        "shape",
        "trench",
        "--spacing",
        "0.1",
        "--as",
        "points",
        "-o",
        s(&xyz),
    ]));
    assert!(
        stdout.contains(&format!("{} points", exact.vertex_count())),
        "{stdout}"
    );
    let cloud = read_point_cloud(&xyz).unwrap();
    assert_eq!(cloud.len(), exact.vertex_count());
    // Points on the sharp edges carry the "unknown" normal, so the reader drops the column.
    assert!(cloud.normals().is_none());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_rotated_via_by_extension_defaults() {
    let dir = temp_dir("via");
    let shape = FeatureShape::via(0.4, 0.6, 1.5)
        .unwrap()
        .rotated(Vec3::new(1.0, 1.0, 0.0), 30.0)
        .unwrap();
    let common = [
        "shape",
        "via",
        "--radius",
        "0.4",
        "--depth",
        "0.6",
        "--half-extent",
        "1.5",
        "--rotate",
        "30",
        "--axis",
        "1,1,0",
        "--spacing",
        "0.1",
    ];
    let run = |out: &std::path::Path| {
        let mut args = common.to_vec();
        args.extend(["-o", s(out)]);
        ok(&curvkit(&args))
    };
    // .off is a mesh by default.
    let off = dir.join("v.off");
    let stdout = run(&off);
    assert!(
        stdout.contains("via, mesh of") && stdout.contains("rotated 30°"),
        "{stdout}"
    );
    let mesh = read_mesh(&off, WeldTolerance::default())
        .unwrap()
        .into_mesh()
        .unwrap();
    assert!(mesh.report().is_clean(), "{:?}", mesh.report());
    for v in mesh.positions() {
        assert!(shape.signed_distance(*v).abs() < 1e-9, "{v:?}");
    }
    // .ply is a mesh by default too; --as points gives the vertices with the feature distance.
    let ply_path = dir.join("v.ply");
    let mut args = common.to_vec();
    args.extend(["--as", "points", "-o", s(&ply_path)]);
    ok(&curvkit(&args));
    let data = ply::read_ply(&ply_path).unwrap();
    assert!(data.faces.is_empty());
    let distance = data.property("FeatureDistance").unwrap();
    let normals = data.normals.as_ref().unwrap();
    let mut on_rims = 0;
    for ((p, d), n) in data.positions.iter().zip(distance).zip(normals) {
        assert!((shape.feature_distance(*p) - d).abs() < 1e-12);
        if *d < 1e-9 {
            on_rims += 1;
            assert_eq!(*n, Vec3::zeros());
        } else {
            assert!((n.norm() - 1.0).abs() < 1e-12);
        }
    }
    // Two rings of ceil(2π·0.4/0.1) = 26 vertices.
    assert_eq!(on_rims, 52);
    // The level set of the rotated via.
    let npy_grid = dir.join("v.vti");
    run(&npy_grid);
    let grid = vtk::read_image_data(&npy_grid)
        .unwrap()
        .to_dense_grid3(None)
        .unwrap();
    let centre_floor = shape.to_world(Vec3::new(0.0, 0.0, -0.6));
    let probe = centre_floor + shape.to_world(Vec3::new(0.0, 0.0, -0.15));
    let index = ((probe - grid.origin()) / 0.1).map(|c| c.round() as usize);
    let p = grid.origin() + index.map(|i| i as f64) * 0.1;
    let v = grid.value([index.x, index.y, index.z]).unwrap();
    assert!(
        v < 0.0 && (v - shape.signed_distance(p)).abs() < 1e-5,
        "{v}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn box_step_and_rounded_trench_write_every_representation() {
    let dir = temp_dir("others");
    for (shape, extra) in [
        ("box", vec!["--half-sizes", "0.5,0.4,0.3"]),
        ("step", vec!["--height", "0.3"]),
        ("rounded-trench", vec!["--fillet", "0.1"]),
    ] {
        for (name, what) in [
            ("a.vti", "level-set"),
            ("a.ply", "mesh"),
            ("a.csv", "points"),
        ] {
            let out = dir.join(format!("{shape}-{name}"));
            let mut args = vec!["shape", shape];
            args.extend(extra.iter().copied());
            args.extend(["--spacing", "0.1", "--as", what, "-o", s(&out)]);
            ok(&curvkit(&args));
            assert!(std::fs::metadata(&out).unwrap().len() > 100);
        }
    }
    let mesh = read_mesh(&dir.join("box-a.ply"), WeldTolerance::default())
        .unwrap()
        .into_mesh()
        .unwrap();
    assert!(mesh.report().is_closed_manifold(), "{:?}", mesh.report());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_parameters_are_usage_errors_and_bad_outputs_name_the_file() {
    let dir = temp_dir("errors");
    let out = dir.join("x.ply");
    for args in [
        vec!["shape", "trench", "--width", "5", "--spacing", "0.1"],
        vec![
            "shape",
            "rounded-trench",
            "--fillet",
            "0.3",
            "--spacing",
            "0.1",
        ],
        vec!["shape", "via", "--radius", "-1", "--spacing", "0.1"],
        vec!["shape", "box", "--half-sizes", "1,0,1", "--spacing", "0.1"],
        vec![
            "shape",
            "step",
            "--axis",
            "0,0,0",
            "--rotate",
            "10",
            "--spacing",
            "0.1",
        ],
        vec!["shape", "step", "--spacing", "0"],
        vec!["shape", "step", "--spacing", "1e-6", "--as", "mesh"],
        vec!["shape", "step", "--spacing", "0.1", "--as", "volume"],
    ] {
        let mut args = args;
        args.extend(["-o", s(&out)]);
        let output = curvkit(&args);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(!out.exists(), "{args:?}");
    }
    for (name, what, needle) in [
        ("x.vti", "mesh", "cannot write `.vti` meshes"),
        ("x.xyz", "level-set", "cannot write `.xyz` level sets"),
        ("x.pts", "", "cannot write `.pts` files"),
    ] {
        let path = dir.join(name);
        let mut args = vec!["shape", "trench", "--spacing", "0.1", "-o", s(&path)];
        if !what.is_empty() {
            args.extend(["--as", what]);
        }
        let output = curvkit(&args);
        let stderr = String::from_utf8_lossy(&output.stderr);
        // a wrong output extension is bad usage, found before any work
        assert_eq!(output.status.code(), Some(2), "{stderr}");
        assert_eq!(stderr.lines().count(), 1, "{stderr}");
        let prefix = format!("curvkit: {}", s(&path));
        assert!(
            stderr.starts_with(&prefix) && stderr.contains(needle),
            "{stderr}"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn box_meshes_written_as_stl_obj_off_and_ply_read_back_alike() {
    let dir = temp_dir("box-mesh-formats");
    let mut meshes = Vec::new();
    for ext in ["ply", "stl", "obj", "off"] {
        let path = dir.join(format!("box.{ext}"));
        ok(&curvkit(&[
            "shape",
            "box",
            "--spacing",
            "0.25",
            "--as",
            "mesh",
            "-o",
            s(&path),
        ]));
        let mesh = read_mesh(&path, WeldTolerance::default())
            .unwrap()
            .into_mesh()
            .unwrap();
        assert!(mesh.report().is_closed_manifold(), "{ext}");
        meshes.push((ext, mesh));
    }
    let (_, reference) = &meshes[0];
    for (ext, mesh) in &meshes[1..] {
        assert_eq!(mesh.face_count(), reference.face_count(), "{ext}");
        assert_eq!(mesh.vertex_count(), reference.vertex_count(), "{ext}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
