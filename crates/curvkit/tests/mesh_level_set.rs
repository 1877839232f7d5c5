//! Mesh → narrow-band signed distance (docs/mesh-to-level-set.md): band values against a brute
//! force over every triangle, signs against analytic shapes, convergence on refined
//! icospheres, the sign policy on open and cracked meshes, and hostile parameters.

use std::path::Path;

use curvkit::convert::{
    MeshLevelSetParams, SignMethod, SignPolicy, distances_to_mesh, mesh_to_level_set,
    signed_distances_to_mesh,
};
use curvkit::io::mesh_formats::read_mesh;
use curvkit::io::stl::WeldTolerance;
use curvkit::shapes::mesh::{icosphere, open_cylinder, torus};
use curvkit::shapes::sample::SplitMix64;
use curvkit::surface::level_set::SparseGrid3;
use curvkit::surface::mesh::TriMesh;
use curvkit::{Error, Vec3};

/// Closest point on segment `s`–`e`.
fn on_segment(p: Vec3, s: Vec3, e: Vec3) -> Vec3 {
    let d = e - s;
    let len2 = d.norm_squared();
    if len2 == 0.0 {
        return s;
    }
    s + d * ((p - s).dot(&d) / len2).clamp(0.0, 1.0)
}

/// Distance from `p` to a triangle, computed differently from the library: the projection on
/// the plane when its barycentric coordinates are all non-negative, else the nearest edge.
fn triangle_distance(p: Vec3, [a, b, c]: [Vec3; 3]) -> f64 {
    let n = (b - a).cross(&(c - a));
    let n2 = n.norm_squared();
    if n2 > 0.0 {
        let q = p - n * (n.dot(&(p - a)) / n2);
        let u = (c - b).cross(&(q - b)).dot(&n);
        let v = (a - c).cross(&(q - c)).dot(&n);
        let w = (b - a).cross(&(q - a)).dot(&n);
        if u >= 0.0 && v >= 0.0 && w >= 0.0 {
            return (p - q).norm();
        }
    }
    [(a, b), (b, c), (c, a)]
        .iter()
        .map(|&(s, e)| (p - on_segment(p, s, e)).norm())
        .fold(f64::INFINITY, f64::min)
}

fn brute_distance(mesh: &TriMesh, p: Vec3) -> f64 {
    let x = mesh.positions();
    mesh.triangles()
        .iter()
        .map(|t| triangle_distance(p, t.map(|v| x[v as usize])))
        .fold(f64::INFINITY, f64::min)
}

fn diagonal(mesh: &TriMesh) -> f64 {
    let x = mesh.positions();
    let lo = x.iter().fold(Vec3::repeat(f64::INFINITY), |m, p| m.inf(p));
    let hi = x
        .iter()
        .fold(Vec3::repeat(f64::NEG_INFINITY), |m, p| m.sup(p));
    (hi - lo).norm()
}

/// Every active point of `grid`: grid index, world position, stored value.
fn active_points(grid: &SparseGrid3) -> Vec<([i64; 3], Vec3, f64)> {
    let h = grid.spacing();
    grid.active_points()
        .map(|(index, v)| {
            let p = Vec3::new(index[0] as f64, index[1] as f64, index[2] as f64) * h;
            (index, p, v)
        })
        .collect()
}

fn bunny() -> TriMesh {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/data/bunny.ply");
    read_mesh(&path, WeldTolerance::Exact)
        .unwrap()
        .into_mesh()
        .unwrap()
}

fn params(spacing: f64) -> MeshLevelSetParams {
    MeshLevelSetParams {
        spacing: Some(spacing),
        ..Default::default()
    }
}

/// The band values of `mesh` at spacing `h` are the exact distances: the f64 signed distances
/// at the band points match the brute force within 1e-9 of the diagonal, the stored f32 values
/// match them to f32 rounding, and no point within the band is missing.
fn check_band_is_exact(mesh: &TriMesh, h: f64, stride: usize) {
    let out = mesh_to_level_set(mesh, &params(h)).unwrap();
    assert_eq!(out.report.sign, SignMethod::PseudoNormal);
    let w = 3.0 * h;
    let band = active_points(&out.grid);
    assert_eq!(band.len(), out.report.band_points);
    assert!(band.len() > 1000, "{}", band.len());
    let sample: Vec<_> = band.iter().step_by(stride).collect();
    let points: Vec<Vec3> = sample.iter().map(|s| s.1).collect();
    let (signed, _) = signed_distances_to_mesh(mesh, &points, SignPolicy::RequireClosed).unwrap();
    let unsigned = distances_to_mesh(mesh, &points).unwrap();
    let tolerance = 1e-9 * diagonal(mesh);
    for ((&&(index, p, stored), &s), &u) in sample.iter().zip(&signed).zip(&unsigned) {
        let exact = brute_distance(mesh, p);
        assert!(exact < w, "{index:?} is active at distance {exact}");
        assert!(
            (s.abs() - exact).abs() <= tolerance,
            "{index:?}: {s} vs {exact}"
        );
        assert_eq!(s.abs(), u);
        assert_eq!(stored, s as f32 as f64, "{index:?}");
    }
    // points of the box near the surface are all in the band
    let (lo, hi) = out.grid.index_bounds().unwrap();
    let mut rng = SplitMix64(7);
    let mut near = 0;
    for _ in 0..4000 {
        let index: [i64; 3] =
            std::array::from_fn(|a| lo[a] + (rng.unit() * (hi[a] - lo[a]) as f64) as i64);
        let p = Vec3::new(index[0] as f64, index[1] as f64, index[2] as f64) * h;
        let exact = brute_distance(mesh, p);
        match out.grid.probe(index) {
            Some(v) => assert!((v.abs() - exact).abs() <= 1e-6 * w, "{index:?}"),
            None => assert!(exact >= w * (1.0 - 1e-12), "{index:?} missing at {exact}"),
        }
        near += usize::from(exact < w);
    }
    assert!(near > 20, "{near}");
}

#[test]
fn band_values_are_exact_distances_on_the_bunny() {
    let mesh = bunny();
    check_band_is_exact(&mesh, diagonal(&mesh) / 80.0, 5);
}

#[test]
fn band_values_are_exact_distances_on_a_torus_and_a_sphere() {
    check_band_is_exact(&torus(1.0, 0.35, 48, 24).unwrap(), 0.04, 7);
    let sphere = icosphere(Vec3::new(0.013, -0.021, 0.007), 1.0, 10).unwrap();
    check_band_is_exact(&sphere, 0.05, 7);
}

/// The largest distance between the unit icosphere `mesh` (centre `c`) and its sphere: the
/// sagitta of its largest face.
fn chordal_error(mesh: &TriMesh, c: Vec3) -> f64 {
    let x = mesh.positions();
    mesh.triangles()
        .iter()
        .map(|t| {
            let [a, b, d] = t.map(|v| x[v as usize] - c);
            let n = (b - a).cross(&(d - a)).normalize();
            1.0 - n.dot(&a).abs()
        })
        .fold(0.0, f64::max)
}

#[test]
fn icosphere_converges_to_the_sphere_distance() {
    let c = Vec3::new(0.0123, -0.0311, 0.0217);
    let h = 0.04;
    let mut previous = f64::INFINITY;
    for frequency in [4, 8, 16, 32] {
        let mesh = icosphere(c, 1.0, frequency).unwrap();
        let chord = chordal_error(&mesh, c);
        let out = mesh_to_level_set(&mesh, &params(h)).unwrap();
        let error = active_points(&out.grid)
            .iter()
            .map(|(_, p, v)| (v - ((p - c).norm() - 1.0)).abs())
            .fold(0.0, f64::max);
        eprintln!("frequency {frequency}: max error {error:.3e}, chordal error {chord:.3e}");
        assert!(error <= chord * (1.0 + 1e-6) + 1e-6, "{error} > {chord}");
        assert!(error < previous / 3.0, "{error} vs {previous}");
        previous = error;
    }
}

/// The side of every point of the dense expansion of `grid` farther than `margin` from the
/// sphere (centre `c`, radius 1) and than `keep_out` from `crack`.
fn assert_sides(grid: &SparseGrid3, c: Vec3, margin: f64, crack: Option<(Vec3, f64)>) {
    let dense = grid.to_dense().unwrap();
    let [nx, ny, nz] = dense.dims();
    let mut checked = 0;
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let p = dense.origin() + Vec3::new(i as f64, j as f64, k as f64) * dense.spacing();
                let d = (p - c).norm() - 1.0;
                let far_from_crack = crack.is_none_or(|(at, r)| (p - at).norm() > r);
                if d.abs() > margin && far_from_crack {
                    let v = dense.value([i, j, k]).unwrap();
                    assert_eq!(v < 0.0, d < 0.0, "{p:?}: {v} vs {d}");
                    checked += 1;
                }
            }
        }
    }
    assert!(checked > 10000, "{checked}");
}

#[test]
fn sphere_sides_inside_negative_outside_positive() {
    let c = Vec3::new(0.1, 0.0, -0.05);
    let mesh = icosphere(c, 1.0, 12).unwrap();
    let out = mesh_to_level_set(&mesh, &params(0.05)).unwrap();
    assert!(out.report.warnings.is_empty(), "{:?}", out.report.warnings);
    assert_sides(&out.grid, c, 0.01, None);
    let (d, method) = signed_distances_to_mesh(
        &mesh,
        &[
            c,
            c + Vec3::new(0.5, 0.2, 0.1),
            c + Vec3::new(3.0, 0.0, 0.0),
        ],
        SignPolicy::RequireClosed,
    )
    .unwrap();
    assert_eq!(method, SignMethod::PseudoNormal);
    assert!(d[0] < -0.99 && d[1] < 0.0 && d[2] > 1.99, "{d:?}");

    // inward faces: the same level set, with a warning
    let flipped = mesh_to_level_set(&mesh.flipped().unwrap(), &params(0.05)).unwrap();
    assert_eq!(
        flipped.report.warnings.len(),
        1,
        "{:?}",
        flipped.report.warnings
    );
    assert_eq!(flipped.report.band_points, out.report.band_points);
    assert_sides(&flipped.grid, c, 0.01, None);
}

#[test]
fn a_degenerate_face_in_a_closed_mesh_keeps_the_signs() {
    let c = Vec3::zeros();
    let (mut x, mut t) = icosphere(c, 1.0, 8).unwrap().into_parts();
    // split face 0 at the midpoint m of its edge (u, v) into (u, m, w) and (m, v, w), and close
    // the crack along (u, v) with the zero-area face (u, v, m)
    let [u, v, w] = t[0];
    let m = x.len() as u32;
    x.push((x[u as usize] + x[v as usize]) / 2.0);
    t[0] = [u, m, w];
    t.push([m, v, w]);
    t.push([u, v, m]);
    let mesh = TriMesh::new(x, t).unwrap();
    assert_eq!(mesh.report().degenerate_faces, 1);
    let out = mesh_to_level_set(&mesh, &params(0.05)).unwrap();
    assert_eq!(out.report.sign, SignMethod::PseudoNormal);
    assert!(out.report.warnings.iter().any(|w| w.contains("degenerate")));
    assert_sides(&out.grid, c, 0.01, None);
}

#[test]
fn open_meshes_need_the_winding_number() {
    let cylinder = open_cylinder(1.0, 1.0, 32, 8).unwrap();
    let err = mesh_to_level_set(&cylinder, &params(0.1)).unwrap_err();
    assert!(matches!(err, Error::InvalidInput(_)), "{err}");
    assert!(err.to_string().contains("boundary edges"), "{err}");

    let c = Vec3::new(0.02, 0.01, -0.03);
    let (x, mut t) = icosphere(c, 1.0, 16).unwrap().into_parts();
    // a crack: the faces around the vertex nearest the north pole
    let pole = (0..x.len())
        .max_by(|&a, &b| x[a].z.total_cmp(&x[b].z))
        .unwrap() as u32;
    let before = t.len();
    t.retain(|f| !f.contains(&pole));
    assert!(before - t.len() >= 5);
    let crack = x[pole as usize];
    let cracked = TriMesh::new(x, t).unwrap();
    let err = mesh_to_level_set(&cracked, &params(0.05)).unwrap_err();
    assert!(matches!(err, Error::InvalidInput(_)), "{err}");

    let winding = MeshLevelSetParams {
        sign: SignPolicy::WindingNumberIfOpen,
        ..params(0.05)
    };
    let out = mesh_to_level_set(&cracked, &winding).unwrap();
    assert_eq!(out.report.sign, SignMethod::WindingNumber);
    assert!(out.report.warnings[0].contains("winding"));
    assert_sides(&out.grid, c, 0.01, Some((crack, 0.3)));

    // on a closed mesh the winding number agrees with the pseudo-normals
    let closed = icosphere(c, 1.0, 8).unwrap();
    let a = mesh_to_level_set(&closed, &params(0.05)).unwrap();
    let b = mesh_to_level_set(
        &closed,
        &MeshLevelSetParams {
            sign: SignPolicy::WindingNumber,
            ..params(0.05)
        },
    )
    .unwrap();
    assert_eq!(b.report.sign, SignMethod::WindingNumber);
    let (pa, pb) = (active_points(&a.grid), active_points(&b.grid));
    assert_eq!(pa.len(), pb.len());
    let disagree = pa.iter().zip(&pb).filter(|(x, y)| x.2 != y.2).count();
    // only points on the surface to rounding may differ in sign
    assert!(pa.iter().zip(&pb).all(|(x, y)| x.2.abs() == y.2.abs()));
    assert!(disagree <= pa.len() / 1000, "{disagree}");
}

#[test]
fn hostile_inputs_are_typed_errors() {
    assert!(matches!(
        TriMesh::new(Vec::new(), Vec::new()),
        Err(Error::Empty(_))
    ));
    let nan = TriMesh::new(
        vec![Vec3::zeros(), Vec3::x(), Vec3::new(f64::NAN, 0.0, 0.0)],
        vec![[0, 1, 2]],
    );
    assert!(matches!(nan, Err(Error::InvalidInput(_))));

    let sphere = icosphere(Vec3::zeros(), 1.0, 4).unwrap();
    let bad = distances_to_mesh(&sphere, &[Vec3::zeros(), Vec3::new(0.0, f64::NAN, 0.0)]);
    assert!(
        matches!(&bad, Err(Error::InvalidInput(m)) if m.contains("point 1")),
        "{bad:?}"
    );

    for spacing in [0.0, -0.1, f64::NAN, f64::INFINITY, 1e300, 1e-200] {
        let err = mesh_to_level_set(&sphere, &params(spacing)).unwrap_err();
        assert!(
            matches!(
                err,
                Error::InvalidParameter {
                    name: "spacing",
                    ..
                }
            ),
            "{spacing}: {err}"
        );
    }
    for band in [1.0, 0.5, -3.0, f64::NAN, f64::INFINITY] {
        let p = MeshLevelSetParams {
            band_half_width: band,
            ..params(0.1)
        };
        let err = mesh_to_level_set(&sphere, &p).unwrap_err();
        assert!(
            matches!(
                err,
                Error::InvalidParameter {
                    name: "band_half_width",
                    ..
                }
            ),
            "{band}: {err}"
        );
    }
    // a spacing the grid can address but whose band is far too large
    let err = mesh_to_level_set(&sphere, &params(1e-5)).unwrap_err();
    assert!(err.to_string().contains("coarser spacing"), "{err}");
    // a huge spacing is legal: every point is in the band
    let huge = mesh_to_level_set(&sphere, &params(100.0)).unwrap();
    assert!(huge.report.band_points > 0);
}

#[test]
fn degenerate_only_and_default_spacing() {
    // a single collinear "triangle" is a segment: open, but distances are defined
    let segment = TriMesh::new(
        vec![Vec3::zeros(), Vec3::x(), Vec3::new(3.0, 0.0, 0.0)],
        vec![[0, 1, 2]],
    )
    .unwrap();
    let d = distances_to_mesh(
        &segment,
        &[Vec3::new(2.0, 1.0, 0.0), Vec3::new(-1.0, 0.0, 0.0)],
    )
    .unwrap();
    assert_eq!(d, vec![1.0, 1.0]);
    assert!(mesh_to_level_set(&segment, &params(0.1)).is_err());

    // the default spacing is the mean edge length
    let sphere = icosphere(Vec3::zeros(), 1.0, 8).unwrap();
    let out = mesh_to_level_set(&sphere, &MeshLevelSetParams::default()).unwrap();
    let x = sphere.positions();
    let mean = sphere
        .triangles()
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| x[v as usize]);
            (b - a).norm() + (c - b).norm() + (a - c).norm()
        })
        .sum::<f64>()
        / (3 * sphere.face_count()) as f64;
    assert!((out.report.spacing - mean).abs() < 1e-12 * mean);
    assert_eq!(out.grid.spacing(), out.report.spacing);
    assert_eq!(out.grid.background(), 3.0 * out.report.spacing);
}
