//! Mesh files end to end: every format read from disk into a TriMesh, curvature written back as
//! PLY vertex properties and as a `.vtp` with faces, the bundled real mesh, and bad input.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use curvkit::curvature::mesh::{INTEGRATED_GAUSSIAN_CURVATURE, MeshMethod, MeshParams, estimate};
use curvkit::io::mesh_formats::read_mesh;
use curvkit::io::off::write_off;
use curvkit::io::ply::{PlyData, PlyFormat, read_ply, write_ply};
use curvkit::io::stl::WeldTolerance;
use curvkit::io::vtk::{VtkWriteOptions, read_poly_data, write_poly_data};
use curvkit::shapes::mesh::icosphere;
use curvkit::{Error, NoProgress, Vec3};

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("curvkit-mesh-io-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn bunny() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/data/bunny.ply")
}

/// The curvature tensor with default parameters.
fn tensor() -> MeshParams {
    MeshParams {
        method: MeshMethod::Tensor,
        ..MeshParams::default()
    }
}

#[test]
fn every_format_reads_the_same_sphere() {
    let dir = temp_dir("formats");
    let m = icosphere(Vec3::zeros(), 1.0, 6).unwrap();
    let (p, t) = (m.positions(), m.triangles());
    let ply = dir.join("s.ply");
    write_ply(
        &ply,
        &PlyData {
            positions: p.to_vec(),
            faces: t.to_vec(),
            ..PlyData::default()
        },
        PlyFormat::BinaryBigEndian,
    )
    .unwrap();
    let off = dir.join("s.off");
    write_off(&off, p, t).unwrap();
    let mut obj = String::new();
    for v in p {
        obj.push_str(&format!("v {} {} {}\n", v.x, v.y, v.z));
    }
    for f in t {
        obj.push_str(&format!("f {} {} {}\n", f[0] + 1, f[1] + 1, f[2] + 1));
    }
    std::fs::write(dir.join("s.obj"), obj).unwrap();
    let mut stl = vec![0u8; 80];
    stl.extend_from_slice(&(t.len() as u32).to_le_bytes());
    for f in t {
        stl.extend_from_slice(&[0; 12]);
        for &v in f {
            for c in p[v as usize].iter() {
                stl.extend_from_slice(&(*c as f32).to_le_bytes());
            }
        }
        stl.extend_from_slice(&[0; 2]);
    }
    std::fs::write(dir.join("S.STL"), stl).unwrap();

    let reference = estimate(&m, &MeshParams::default(), &NoProgress).unwrap();
    for name in ["s.ply", "s.off", "s.obj", "S.STL"] {
        let data = read_mesh(&dir.join(name), WeldTolerance::default()).unwrap();
        let mesh = data.into_mesh().unwrap();
        assert!(
            mesh.report().is_closed_manifold(),
            "{name}: {:?}",
            mesh.report()
        );
        assert_eq!(mesh.vertex_count(), m.vertex_count(), "{name}");
        let f = estimate(&mesh, &MeshParams::default(), &NoProgress).unwrap();
        // STL stores f32: curvature agrees to f32 rounding, the others exactly.
        let tol = if name.ends_with("STL") { 1e-4 } else { 1e-12 };
        for (a, b) in f.mean.iter().zip(&reference.mean) {
            assert!((a - b).abs() < tol, "{name}: {a} vs {b}");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn curvature_round_trips_through_ply_properties_and_vtp_faces() {
    let dir = temp_dir("write");
    let m = icosphere(Vec3::zeros(), 2.0, 4).unwrap();
    let field = estimate(&m, &tensor(), &NoProgress).unwrap();
    let ply = dir.join("c.ply");
    write_ply(
        &ply,
        &PlyData::from_field(&field),
        PlyFormat::BinaryLittleEndian,
    )
    .unwrap();
    let back = read_ply(&ply).unwrap();
    assert_eq!(back.faces, m.triangles());
    assert_eq!(
        back.property("MeanCurvature").unwrap(),
        field.mean.as_slice()
    );
    assert_eq!(
        back.property("PrincipalCurvature2").unwrap(),
        field.principal_second.as_slice()
    );
    let d1x: Vec<f64> = field
        .directions
        .as_ref()
        .unwrap()
        .first
        .iter()
        .map(|d| d.x)
        .collect();
    assert_eq!(
        back.property("PrincipalDirection1_x").unwrap(),
        d1x.as_slice()
    );
    assert_eq!(back.normals.as_ref().unwrap(), &field.normals);

    let vtp = dir.join("c.vtp");
    write_poly_data(&vtp, &field, &VtkWriteOptions::default()).unwrap();
    let poly = read_poly_data(&vtp).unwrap();
    assert_eq!(poly.triangles, m.triangles());
    assert_eq!(poly.points.len(), m.vertex_count());
    assert!(poly.array("PrincipalDirection1").is_some());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bundled_bunny_runs_through_both_estimators() {
    let data = read_mesh(&bunny(), WeldTolerance::default()).unwrap();
    let mesh = data.into_mesh().unwrap();
    let r = *mesh.report();
    // The low-resolution Stanford bunny of the npm package: 1839 vertices, 3674 faces, a closed
    // genus-0 manifold (its scan holes were filled), so Gauss–Bonnet gives 4π.
    assert_eq!((r.vertices, r.faces), (1839, 3674));
    assert!(r.is_closed_manifold(), "{r:?}");
    let params = MeshParams {
        integrated_measures: true,
        ..MeshParams::default()
    };
    let f = estimate(&mesh, &params, &NoProgress).unwrap();
    f.validate().unwrap();
    let total: f64 = f.extra(INTEGRATED_GAUSSIAN_CURVATURE).unwrap().iter().sum();
    assert!(
        (total - 4.0 * PI).abs() < 1e-9,
        "total angle deficit {total}"
    );
    assert!(f.quality.iter().all(|q| q.is_valid()));
    // Mostly convex: the median interior H is positive with outward normals.
    let mut h: Vec<f64> = (0..f.len())
        .filter(|&i| f.quality[i].is_good())
        .map(|i| f.mean[i])
        .collect();
    h.sort_by(f64::total_cmp);
    assert!(h[h.len() / 2] > 0.0, "median H {}", h[h.len() / 2]);
    let t = estimate(&mesh, &tensor(), &NoProgress).unwrap();
    t.validate().unwrap();
}

#[test]
fn bad_mesh_files_are_clear_errors() {
    let dir = temp_dir("bad");
    let write = |name: &str, bytes: &[u8]| {
        let p = dir.join(name);
        std::fs::write(&p, bytes).unwrap();
        p
    };
    let read = |p: &Path| read_mesh(p, WeldTolerance::default()).and_then(|d| d.into_mesh());

    // Truncated binary PLY (the bundled bunny, cut inside the face list).
    let bytes = std::fs::read(bunny()).unwrap();
    let e = read(&write("cut.ply", &bytes[..bytes.len() - 100])).unwrap_err();
    assert!(e.to_string().contains("truncated"), "{e}");
    let e = read(&write("cut2.ply", &bytes[..400])).unwrap_err();
    assert!(e.to_string().contains("truncated"), "{e}");

    // Wrong face index.
    let e = read(&write(
        "idx.off",
        b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n",
    ))
    .unwrap_err();
    assert!(e.to_string().contains("vertex 3"), "{e}");
    let e = read(&write("idx.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n")).unwrap_err();
    assert!(e.to_string().contains("vertex 4"), "{e}");

    // NaN coordinates: readers keep the value, building the mesh names the vertex.
    let e = read(&write(
        "nan.off",
        b"OFF\n3 1 0\n0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n",
    ))
    .unwrap_err();
    assert!(
        matches!(e, Error::InvalidInput(_)) && e.to_string().contains("vertex 1"),
        "{e}"
    );

    // Empty meshes.
    let e = read(&write("empty.off", b"OFF\n0 0 0\n")).unwrap_err();
    assert!(matches!(e, Error::Empty(_)), "{e}");
    let e = read(&write(
        "points.ply",
        b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n\
property float z\nend_header\n0 0 0\n",
    ))
    .unwrap_err();
    assert!(
        matches!(e, Error::Empty(_)) && e.to_string().contains("no faces"),
        "{e}"
    );
    let e = read(&write("empty.stl", b"solid e\nendsolid e\n")).unwrap_err();
    assert!(matches!(e, Error::Empty(_)), "{e}");

    // Polygon faces are fan-triangulated and counted.
    let quad = write(
        "quad.obj",
        b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n",
    );
    let d = read_mesh(&quad, WeldTolerance::default()).unwrap();
    assert_eq!((d.faces.len(), d.triangulated_polygons), (2, 1));

    // Unknown extension and missing file.
    assert!(matches!(
        read(&write("x.dae", b"")),
        Err(Error::Unsupported(_))
    ));
    assert!(matches!(
        read(&dir.join("missing.ply")),
        Err(Error::Io { .. })
    ));
    let _ = std::fs::remove_dir_all(&dir);
}
