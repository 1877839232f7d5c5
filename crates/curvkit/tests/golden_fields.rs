//! Bit-for-bit regression of every estimator: the complete output field (positions, sample
//! positions, normals, H, K, κ1, κ2, principal directions, quality bits, extra columns and the
//! method name) of each estimator on the analytic shapes and the bundled examples is reduced to a
//! 64-bit FNV-1a digest of its bits and compared with the digest recorded in
//! `tests/data/golden_fields.txt`.
//!
//! Refactoring must leave every digest unchanged. A change that alters results on purpose
//! re-records them (`CURVKIT_RECORD_GOLDEN=1 cargo test -p curvkit --test golden_fields`) and
//! says in its commit message which cases changed and why.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use curvkit::convert::{
    ShapeGridParams, ShapeValues, dense_grid_from_curve, dense_grid_from_shape, redistance,
    sparse_grid_from_curve, sparse_grid_from_shape,
};
use curvkit::curvature::level_set::{self, LevelSetMethod, LevelSetParams};
use curvkit::curvature::mesh::{self as mesh_curvature, MeshMethod, MeshParams};
use curvkit::curvature::point_cloud::{
    self, NormalParams, Orientation, PointCloudCurvatureParams, estimate_multi_scale,
    estimate_normals,
};
use curvkit::io::mesh_formats::read_mesh;
use curvkit::io::point_formats::read_point_cloud;
use curvkit::io::stl::WeldTolerance;
use curvkit::io::vtk::read_image_data;
use curvkit::shapes::sample::{add_noise, irregular, irregular_2d, uniform};
use curvkit::shapes::{
    Circle, Cylinder, Ellipse, Ellipsoid, Plane, Saddle, Shape2, Shape3, Sphere, Torus, mesh,
};
use curvkit::spatial::Neighbourhood;
use curvkit::surface::mesh::TriMesh;
use curvkit::surface::point_cloud::PointCloud;
use curvkit::{CurvatureField, NoProgress, Vec2, Vec3};

const METHODS: [LevelSetMethod; 3] = [
    LevelSetMethod::General,
    LevelSetMethod::ShapeOperator,
    LevelSetMethod::VariationOfNormal,
];

/// FNV-1a, 64 bit: stable across Rust versions and platforms, unlike `DefaultHasher`.
struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
    fn bytes(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    fn f64s(&mut self, values: impl IntoIterator<Item = f64>) {
        for v in values {
            self.bytes(&v.to_bits().to_le_bytes());
        }
    }
    fn vec3s(&mut self, values: &[Vec3]) {
        self.f64s(values.iter().flat_map(|v| [v.x, v.y, v.z]));
    }
    fn tag(&mut self, name: &str) {
        self.bytes(name.as_bytes());
        self.bytes(&[0]);
    }
}

/// The digest of everything an estimator reports.
fn digest(field: &CurvatureField) -> String {
    let mut h = Fnv::new();
    h.bytes(&[field.dimension]);
    h.tag(&field.method);
    h.tag("positions");
    h.vec3s(&field.positions);
    if let Some(samples) = &field.sample_positions {
        h.tag("sample_positions");
        h.vec3s(samples);
    }
    h.tag("normals");
    h.vec3s(&field.normals);
    for (name, column) in [
        ("mean", &field.mean),
        ("gaussian", &field.gaussian),
        ("first", &field.principal_first),
        ("second", &field.principal_second),
    ] {
        h.tag(name);
        h.f64s(column.iter().copied());
    }
    if let Some(d) = &field.directions {
        h.tag("directions");
        h.vec3s(&d.first);
        h.vec3s(&d.second);
    }
    h.tag("quality");
    for q in &field.quality {
        h.bytes(&quality_bits(*q).to_le_bytes());
    }
    for extra in &field.extra {
        h.tag(&extra.name);
        h.f64s(extra.values.iter().copied());
    }
    format!("{:016x} {}", h.0, field.len())
}

fn quality_bits(q: curvkit::Quality) -> u32 {
    q.bits()
}

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/data")
        .join(name)
}

fn level_set_params(method: LevelSetMethod) -> LevelSetParams {
    LevelSetParams {
        method,
        ..LevelSetParams::default()
    }
}

fn level_set_cases(out: &mut BTreeMap<String, String>) {
    let shapes: Vec<(&str, Box<dyn Shape3>, f64)> = vec![
        (
            "sphere",
            Box::new(Sphere::new(Vec3::new(0.011, -0.023, 0.017), 1.0).unwrap()),
            0.1,
        ),
        ("torus", Box::new(Torus::new(1.0, 0.4).unwrap()), 0.05),
        (
            "ellipsoid",
            Box::new(Ellipsoid::new(Vec3::new(1.0, 0.7, 0.5)).unwrap()),
            0.05,
        ),
        ("cylinder", Box::new(Cylinder::new(0.5, 1.0).unwrap()), 0.05),
        ("saddle", Box::new(Saddle::new(0.5, 1.0).unwrap()), 0.05),
        (
            "plane",
            Box::new(
                Plane::new(Vec3::new(0.0, 0.0, 0.013), Vec3::new(0.1, 0.2, 1.0), 1.0).unwrap(),
            ),
            0.1,
        ),
    ];
    for (name, shape, h) in &shapes {
        let sparse =
            sparse_grid_from_shape(shape.as_ref(), *h, &ShapeGridParams::default()).unwrap();
        for method in METHODS {
            let field =
                level_set::estimate(&sparse, &level_set_params(method), &NoProgress).unwrap();
            out.insert(
                format!("level-set/sparse/{name}/{}", method.name()),
                digest(&field),
            );
        }
    }
    let sphere = Sphere::new(Vec3::new(0.011, -0.023, 0.017), 1.0).unwrap();
    let dense = dense_grid_from_shape(&sphere, 0.1, &ShapeGridParams::default()).unwrap();
    let implicit_params = ShapeGridParams {
        values: ShapeValues::Implicit,
        ..ShapeGridParams::default()
    };
    let implicit = sparse_grid_from_shape(&sphere, 0.1, &implicit_params).unwrap();
    let redistanced = redistance(&implicit).unwrap();
    for method in METHODS {
        let params = level_set_params(method);
        let m = method.name();
        out.insert(
            format!("level-set/dense/sphere/{m}"),
            digest(&level_set::estimate(&dense, &params, &NoProgress).unwrap()),
        );
        out.insert(
            format!("level-set/implicit/sphere/{m}"),
            digest(&level_set::estimate(&implicit, &params, &NoProgress).unwrap()),
        );
        out.insert(
            format!("level-set/redistanced/sphere/{m}"),
            digest(&level_set::estimate(&redistanced, &params, &NoProgress).unwrap()),
        );
    }
    let options = [
        (
            "no-offset-correction",
            LevelSetParams {
                correct_offset: false,
                level_set_value: false,
                ..LevelSetParams::default()
            },
        ),
        (
            "clamped",
            LevelSetParams {
                clamp_to_resolution: true,
                ..LevelSetParams::default()
            },
        ),
    ];
    let coarse = sparse_grid_from_shape(
        &Torus::new(1.0, 0.3).unwrap(),
        0.25,
        &ShapeGridParams::default(),
    )
    .unwrap();
    for (name, params) in &options {
        out.insert(
            format!("level-set/options/coarse-torus/{name}"),
            digest(&level_set::estimate(&coarse, params, &NoProgress).unwrap()),
        );
    }
    let curves: Vec<(&str, Box<dyn Shape2>)> = vec![
        (
            "circle",
            Box::new(Circle::new(Vec2::new(0.013, -0.007), 1.0).unwrap()),
        ),
        (
            "ellipse",
            Box::new(Ellipse::new(Vec2::new(1.0, 0.5)).unwrap()),
        ),
    ];
    for (name, curve) in &curves {
        let sparse =
            sparse_grid_from_curve(curve.as_ref(), 0.02, &ShapeGridParams::default()).unwrap();
        let dense =
            dense_grid_from_curve(curve.as_ref(), 0.02, &ShapeGridParams::default()).unwrap();
        for method in METHODS {
            let params = level_set_params(method);
            let m = method.name();
            out.insert(
                format!("level-set-2d/sparse/{name}/{m}"),
                digest(&level_set::estimate(&sparse, &params, &NoProgress).unwrap()),
            );
            out.insert(
                format!("level-set-2d/dense/{name}/{m}"),
                digest(&level_set::estimate(&dense, &params, &NoProgress).unwrap()),
            );
        }
    }
    let torus = read_image_data(&data("torus.vti"))
        .unwrap()
        .to_dense_grid3(None)
        .unwrap();
    for method in METHODS {
        out.insert(
            format!("level-set/example/torus.vti/{}", method.name()),
            digest(&level_set::estimate(&torus, &level_set_params(method), &NoProgress).unwrap()),
        );
    }
}

fn mesh_cases(out: &mut BTreeMap<String, String>) {
    let meshes: Vec<(&str, TriMesh)> = vec![
        (
            "icosphere",
            mesh::icosphere(Vec3::new(0.1, 0.0, -0.2), 1.0, 12).unwrap(),
        ),
        (
            "uv-sphere",
            mesh::uv_sphere(Vec3::zeros(), 1.0, 48, 24).unwrap(),
        ),
        (
            "obtuse-sphere",
            mesh::obtuse_sphere(Vec3::zeros(), 1.0, 40, 20).unwrap(),
        ),
        (
            "jittered-sphere",
            mesh::jittered_sphere(Vec3::zeros(), 1.0, 10, 0.3, 7).unwrap(),
        ),
        (
            "ellipsoid",
            mesh::ellipsoid(Vec3::new(1.0, 0.7, 0.5), 10).unwrap(),
        ),
        ("torus", mesh::torus(1.0, 0.4, 60, 30).unwrap()),
        (
            "open-cylinder",
            mesh::open_cylinder(0.5, 1.0, 40, 20).unwrap(),
        ),
        ("saddle", mesh::saddle_patch(0.5, 1.0, 30).unwrap()),
        ("bunny.ply", example_mesh("bunny.ply")),
    ];
    let operators = MeshParams {
        method: MeshMethod::Operators,
        ..MeshParams::default()
    };
    let integrated = MeshParams {
        integrated_measures: true,
        ..operators.clone()
    };
    let clamped = MeshParams {
        min_angle_degrees: Some(1.0),
        ..operators.clone()
    };
    let fit = MeshParams {
        method: MeshMethod::Fit,
        ..MeshParams::default()
    };
    for (name, m) in &meshes {
        for (variant, params) in [
            ("auto", &MeshParams::default()),
            ("operators", &operators),
            ("operators-integrated", &integrated),
            ("operators-clamped", &clamped),
            ("fit", &fit),
        ] {
            out.insert(
                format!("mesh/{name}/{variant}"),
                digest(&mesh_curvature::estimate(m, params, &NoProgress).unwrap()),
            );
        }
        for rings in [1, 2] {
            let params = MeshParams {
                method: MeshMethod::Tensor,
                rings,
                integrated_measures: rings == 2,
                ..MeshParams::default()
            };
            out.insert(
                format!("mesh/{name}/tensor-rings-{rings}"),
                digest(&mesh_curvature::estimate(m, &params, &NoProgress).unwrap()),
            );
        }
    }
}

fn example_mesh(name: &str) -> TriMesh {
    let data = read_mesh(&data(name), WeldTolerance::default()).unwrap();
    TriMesh::new(data.positions, data.faces).unwrap()
}

fn cloud_params(neighbourhood: Neighbourhood, degree: usize) -> PointCloudCurvatureParams {
    PointCloudCurvatureParams {
        neighbourhood,
        degree,
        ..PointCloudCurvatureParams::default()
    }
}

fn point_cloud_cases(out: &mut BTreeMap<String, String>) {
    let k20 = Neighbourhood::Nearest { k: 20 };
    let sphere = Sphere::new(Vec3::new(0.1, -0.2, 0.05), 1.0).unwrap();
    let torus = Torus::new(1.0, 0.4).unwrap();
    let ellipsoid = Ellipsoid::new(Vec3::new(1.0, 0.7, 0.5)).unwrap();
    let saddle = Saddle::new(0.5, 1.0).unwrap();
    let mut noisy_sphere = irregular(&sphere, 3000, 11);
    add_noise(&mut noisy_sphere, 0.003, 5);
    let clouds: Vec<(&str, PointCloud)> = vec![
        (
            "sphere-uniform",
            PointCloud::from_points(&uniform(&sphere, 3000)).unwrap(),
        ),
        (
            "sphere-noisy",
            PointCloud::from_points(&noisy_sphere).unwrap(),
        ),
        (
            "torus",
            PointCloud::from_points(&irregular(&torus, 4000, 3)).unwrap(),
        ),
        (
            "ellipsoid",
            PointCloud::from_points(&uniform(&ellipsoid, 3000)).unwrap(),
        ),
        (
            "saddle",
            PointCloud::from_points(&uniform(&saddle, 2000)).unwrap(),
        ),
        ("bunny.xyz", read_point_cloud(data("bunny.xyz")).unwrap()),
    ];
    for (name, cloud) in &clouds {
        for degree in [2, 3, 4] {
            let k = if degree == 4 { 30 } else { 20 };
            let field = point_cloud::estimate(
                cloud,
                &cloud_params(Neighbourhood::Nearest { k }, degree),
                &NoProgress,
            )
            .unwrap();
            out.insert(format!("points/{name}/jet-{degree}-k{k}"), digest(&field));
        }
    }
    let torus_cloud = &clouds[2].1;
    let neighbourhoods = [
        ("radius", Neighbourhood::Radius { radius: 0.15 }),
        (
            "nearest-within",
            Neighbourhood::NearestWithin {
                k: 20,
                radius: 0.12,
            },
        ),
    ];
    for (name, neighbourhood) in neighbourhoods {
        let field =
            point_cloud::estimate(torus_cloud, &cloud_params(neighbourhood, 2), &NoProgress)
                .unwrap();
        out.insert(format!("points/torus/{name}"), digest(&field));
    }
    let viewpoint = PointCloudCurvatureParams {
        orientation: Orientation::TowardViewpoint(Vec3::new(0.3, 0.2, 5.0)),
        ..cloud_params(k20, 2)
    };
    out.insert(
        "points/torus/viewpoint".into(),
        digest(&point_cloud::estimate(torus_cloud, &viewpoint, &NoProgress).unwrap()),
    );
    let points = uniform(&sphere, 2000);
    let exact_normals: Vec<Vec3> = points
        .iter()
        .map(|p| (p - sphere_center()).normalize())
        .collect();
    let with_normals = PointCloud::from_points(&points)
        .unwrap()
        .with_normals(&exact_normals)
        .unwrap();
    let aligned = PointCloudCurvatureParams {
        orientation: Orientation::AlignWithInput,
        ..cloud_params(k20, 2)
    };
    out.insert(
        "points/sphere/align-with-input".into(),
        digest(&point_cloud::estimate(&with_normals, &aligned, &NoProgress).unwrap()),
    );
    let scales = [
        Neighbourhood::Nearest { k: 12 },
        Neighbourhood::Nearest { k: 20 },
        Neighbourhood::Nearest { k: 40 },
    ];
    let fields =
        estimate_multi_scale(torus_cloud, &cloud_params(k20, 2), &scales, &NoProgress).unwrap();
    for (scale, field) in fields.iter().enumerate() {
        out.insert(format!("points/torus/multi-scale-{scale}"), digest(field));
    }
    let circle = Circle::new(Vec2::new(0.0, 0.1), 1.0).unwrap();
    let circle_cloud = PointCloud::from_points_2d(&irregular_2d(&circle, 500, 9)).unwrap();
    for degree in [2, 3] {
        let field = point_cloud::estimate(
            &circle_cloud,
            &cloud_params(Neighbourhood::Nearest { k: 10 }, degree),
            &NoProgress,
        )
        .unwrap();
        out.insert(format!("points-2d/circle/jet-{degree}"), digest(&field));
    }
    for (name, jet_degree) in [("pca", None), ("jet-2", Some(2))] {
        let params = NormalParams {
            jet_degree,
            ..NormalParams::default()
        };
        let estimate = estimate_normals(&clouds[5].1, &params, &NoProgress).unwrap();
        let mut h = Fnv::new();
        h.vec3s(&estimate.normals);
        for q in &estimate.quality {
            h.bytes(&quality_bits(*q).to_le_bytes());
        }
        h.f64s(estimate.surface_variation.iter().copied());
        out.insert(
            format!("normals/bunny.xyz/{name}"),
            format!("{:016x} {}", h.0, estimate.normals.len()),
        );
    }
}

fn sphere_center() -> Vec3 {
    Vec3::new(0.1, -0.2, 0.05)
}

fn recorded_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/golden_fields.txt")
}

fn render(cases: &BTreeMap<String, String>) -> String {
    let mut text = String::from(
        "# Digests of every estimator's output (tests/golden_fields.rs): case, FNV-1a of the field's bits, samples\n",
    );
    for (case, value) in cases {
        writeln!(text, "{case} {value}").unwrap();
    }
    text
}

#[test]
fn every_estimator_reproduces_its_recorded_output_bit_for_bit() {
    let mut cases = BTreeMap::new();
    level_set_cases(&mut cases);
    mesh_cases(&mut cases);
    point_cloud_cases(&mut cases);
    let path = recorded_path();
    if std::env::var_os("CURVKIT_RECORD_GOLDEN").is_some() {
        std::fs::write(&path, render(&cases)).unwrap();
        return;
    }
    let recorded = std::fs::read_to_string(&path).unwrap();
    let recorded: BTreeMap<&str, &str> = recorded
        .lines()
        .filter(|l| !l.starts_with('#'))
        .filter_map(|l| l.split_once(' '))
        .collect();
    let mut differences = Vec::new();
    for (case, value) in &cases {
        match recorded.get(case.as_str()) {
            Some(expected) if expected == value => {}
            Some(expected) => differences.push(format!("{case}: recorded {expected}, now {value}")),
            None => differences.push(format!("{case}: not recorded")),
        }
    }
    for case in recorded.keys() {
        if !cases.contains_key(*case) {
            differences.push(format!("{case}: recorded but no longer computed"));
        }
    }
    assert!(
        differences.is_empty(),
        "{} of {} cases differ:\n{}",
        differences.len(),
        cases.len(),
        differences.join("\n")
    );
}
