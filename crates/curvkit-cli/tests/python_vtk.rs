//! Independent check of curvkit's VTK files with VTK's own Python package (`pip install vtk`,
//! which `.ci/run` does): VTK reads the `.vti` of `curvkit shape` and the `.vtp` of
//! `curvkit curvature` (sphere and the bundled torus) with every field and the right values,
//! and curvkit reads `.vti` files VTK writes with its own settings.
//!
//! Without Python VTK the test prints why and passes, unless the environment variable `CI` is
//! set: then it fails, so CI cannot skip it silently. `CURVKIT_PYTHON` picks the interpreter
//! (default `python3`).

use std::path::{Path, PathBuf};
use std::process::Command;

use curvkit::io::vtk::{self, names};

mod common;
use common::{python, python_modules_available};
fn script(args: &[&str]) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python/vtk_check.py");
    let out = Command::new(python())
        .arg(&path)
        .args(args)
        .output()
        .expect("run python");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "vtk_check.py {args:?} failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("ok:"),
        "vtk_check.py {args:?} checked nothing:\n{stdout}"
    );
}

fn curvkit(args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_curvkit"))
        .args(args)
        .arg("--quiet")
        .output()
        .expect("run curvkit");
    assert!(
        out.status.success(),
        "curvkit {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn temp_dir() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("curvkit-python-vtk-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn python_vtk_reads_what_curvkit_writes_and_curvkit_reads_what_vtk_writes() {
    if !python_modules_available("vtkmodules.vtkIOXML, numpy", "vtk numpy") {
        return;
    }
    let dir = temp_dir();
    let p = |name: &str| dir.join(name).to_str().unwrap().to_string();

    // curvkit shape → VTK: the level set itself; curvkit curvature → VTK: every field, H = 1/R;
    // and the README's main command on the bundled example, in ParaView's encoding and in
    // ascii Float32.
    curvkit(&[
        "shape",
        "sphere",
        "--radius",
        "4",
        "--spacing",
        "0.2",
        "--band",
        "3",
        "-o",
        &p("sphere.vti"),
    ]);
    curvkit(&[
        "shape",
        "sphere",
        "--radius",
        "4",
        "--spacing",
        "0.2",
        "--band",
        "3",
        "-o",
        &p("sphere.npy"),
    ]);
    curvkit(&["curvature", &p("sphere.vti"), "-o", &p("sphere.vtp")]);
    let example = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/data/torus.vti");
    let example = example.to_str().unwrap();
    curvkit(&["curvature", example, "-o", &p("torus.vtp")]);
    curvkit(&[
        "curvature",
        example,
        "--encoding",
        "ascii",
        "--float32",
        "-o",
        &p("torus-ascii.vtp"),
    ]);
    // Every compression decodes in VTK to the same arrays, LZ4 included, for points (Verts)
    // and for a mesh (Polys, whose connectivity is Int32).
    let bunny = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/data/bunny.ply");
    let bunny = bunny.to_str().unwrap();
    for compress in ["lz4", "none"] {
        let torus = p(&format!("torus-{compress}.vtp"));
        curvkit(&["curvature", example, "--compress", compress, "-o", &torus]);
        let mesh = p(&format!("bunny-{compress}.vtp"));
        curvkit(&["curvature", bunny, "--compress", compress, "-o", &mesh]);
    }
    curvkit(&["curvature", bunny, "-o", &p("bunny-zlib.vtp")]);
    // VTK → curvkit: files written with VTK's defaults and ParaView's; numpy → curvkit.
    let dir_name = dir.to_str().unwrap();
    let (vti, npy, sphere, torus, torus_ascii) = (
        p("sphere.vti"),
        p("sphere.npy"),
        p("sphere.vtp"),
        p("torus.vtp"),
        p("torus-ascii.vtp"),
    );
    let (torus_lz4, torus_none) = (p("torus-lz4.vtp"), p("torus-none.vtp"));
    let (bunny_zlib, bunny_lz4, bunny_none) =
        (p("bunny-zlib.vtp"), p("bunny-lz4.vtp"), p("bunny-none.vtp"));
    let commands: [&[&str]; 10] = [
        &["check-vti", &vti, "4", "0.2", "3"],
        &["check-npy", &npy, &vti],
        &["check-sphere", &sphere, "4"],
        &["check-torus", &torus, "6", "2"],
        &["check-torus", &torus_ascii, "6", "2"],
        &["same-arrays", &torus, &torus_lz4],
        &["same-arrays", &torus, &torus_none],
        &["same-arrays", &bunny_zlib, &bunny_lz4],
        &["same-arrays", &bunny_zlib, &bunny_none],
        &["write", dir_name],
    ];
    script(&commands.join(&"+"));
    let center = curvkit::Vec3::new(0.3, -0.2, 0.1);
    for name in ["vtk-default", "paraview-default", "inline-binary", "ascii"] {
        let path = dir.join(format!("{name}.vti"));
        let image = vtk::read_image_data(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(image.extent, [-32, 31, -32, 31, -32, 31], "{name}");
        let grid = image.to_dense_grid3(Some("distance")).unwrap();
        let [nx, ny, nz] = grid.dims();
        let mut worst: f64 = 0.0;
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let exact = (grid.position([i, j, k]) - center).norm() - 3.0;
                    worst = worst.max((grid.value([i, j, k]).unwrap() - exact).abs());
                }
            }
        }
        // ascii holds VTK's printed digits; binary is exact.
        assert!(
            worst < 1e-5,
            "{name}: values differ from the sphere by {worst}"
        );
        let out = dir.join(format!("{name}.vtp"));
        curvkit(&[
            "curvature",
            path.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ]);
        check_sphere_h(&out, center, name);
    }
    for (name, axes) in [
        ("xyz-f4", "xyz"),
        ("xyz-fortran-be", "xyz"),
        ("zyx-f8", "zyx"),
    ] {
        let path = dir.join(format!("{name}.npy"));
        let out = dir.join(format!("{name}.vtp"));
        curvkit(&[
            "curvature",
            path.to_str().unwrap(),
            "--npy-origin",
            "-4.8,-4.8,-4.8",
            "--npy-spacing",
            "0.15",
            "--npy-axes",
            axes,
            "-o",
            out.to_str().unwrap(),
        ]);
        check_sphere_h(&out, center, name);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The valid samples of a curvature file of the sphere R = 3 about `center` have H = 1/3 and
/// lie on the sphere.
fn check_sphere_h(out: &Path, center: curvkit::Vec3, name: &str) {
    let poly = vtk::read_poly_data(out).unwrap();
    let h = &poly.array(names::MEAN).unwrap().values;
    let q = &poly.array(names::QUALITY).unwrap().values;
    let valid: Vec<usize> = (0..h.len())
        .filter(|&i| (q[i] as u32) & curvkit::Quality::INVALID.bits() == 0)
        .collect();
    assert!(valid.len() > 1000, "{name}: {} valid samples", valid.len());
    let err = valid
        .iter()
        .map(|&i| (h[i] * 3.0 - 1.0).abs())
        .fold(0.0, f64::max);
    assert!(err < 0.01, "{name}: H·R − 1 up to {err}");
    let off = valid
        .iter()
        .map(|&i| ((poly.points[i] - center).norm() - 3.0).abs())
        .fold(0.0, f64::max);
    assert!(
        off < 0.01,
        "{name}: samples up to {off} off the sphere (axes mixed up?)"
    );
}
