//! `TriMesh::orient_consistently`: flipped patches repaired, closed components turned outward,
//! open ones kept at their majority, non-orientable and non-manifold input survived.

use std::f64::consts::PI;
use std::path::Path;
use std::sync::Arc;

use curvkit::curvature::mesh::{MeshMethod, MeshParams, estimate};
use curvkit::io::mesh_formats::read_mesh;
use curvkit::io::stl::WeldTolerance;
use curvkit::shapes::mesh::icosphere;
use curvkit::surface::mesh::{NonOrientableComponent, OrientationReport, TriMesh};
use curvkit::{NoProgress, Vec3};

/// A fixed-seed linear congruential generator (Knuth's MMIX constants): pseudo-random face
/// choices without a dependency.
struct Lcg(u64);

impl Lcg {
    fn coin(&mut self) -> bool {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        self.0 >> 63 == 1
    }
}

fn reversed(t: [u32; 3]) -> [u32; 3] {
    [t[0], t[2], t[1]]
}

/// The triangle's vertices in its winding, starting at the smallest index: equal for two
/// triangles exactly when they are the same face with the same orientation.
fn cyclic(t: [u32; 3]) -> [u32; 3] {
    let k = (0..3).min_by_key(|&k| t[k]).unwrap_or(0);
    [t[k], t[(k + 1) % 3], t[(k + 2) % 3]]
}

fn assert_same_windings(got: &[[u32; 3]], want: &[[u32; 3]]) {
    assert_eq!(got.len(), want.len());
    let differ = got
        .iter()
        .zip(want)
        .filter(|(g, w)| cyclic(**g) != cyclic(**w))
        .count();
    assert_eq!(differ, 0, "{differ} faces differ in winding");
}

/// Reverses the faces `pick` selects; returns the new triangles and how many were reversed.
fn reverse_where(
    triangles: &[[u32; 3]],
    mut pick: impl FnMut(usize, [u32; 3]) -> bool,
) -> (Vec<[u32; 3]>, usize) {
    let mut count = 0;
    let out = triangles
        .iter()
        .enumerate()
        .map(|(f, &t)| {
            if pick(f, t) {
                count += 1;
                reversed(t)
            } else {
                t
            }
        })
        .collect();
    (out, count)
}

fn centroid(positions: &[Vec3], t: [u32; 3]) -> Vec3 {
    (positions[t[0] as usize] + positions[t[1] as usize] + positions[t[2] as usize]) / 3.0
}

fn signed_volume(positions: &[Vec3], triangles: &[[u32; 3]]) -> f64 {
    let c = positions.iter().sum::<Vec3>() / positions.len() as f64;
    triangles
        .iter()
        .map(|t| {
            let [p0, p1, p2] = t.map(|v| positions[v as usize] - c);
            p0.dot(&p1.cross(&p2)) / 6.0
        })
        .sum()
}

fn mean_curvature(mesh: &TriMesh) -> Vec<f64> {
    let params = MeshParams {
        method: MeshMethod::Operators,
        ..MeshParams::default()
    };
    estimate(mesh, &params, &NoProgress).unwrap().mean
}

fn orient(positions: Vec<Vec3>, triangles: Vec<[u32; 3]>) -> (TriMesh, OrientationReport) {
    TriMesh::new(positions, triangles)
        .unwrap()
        .orient_consistently()
        .unwrap()
}

#[test]
fn randomly_flipped_icosphere_is_repaired_and_h_is_positive_everywhere() {
    let sphere = icosphere(Vec3::zeros(), 1.0, 16).unwrap();
    let (positions, original) = sphere.into_parts();
    let mut lcg = Lcg(0x5eed);
    let (given, flipped) = reverse_where(&original, |_, _| lcg.coin());
    assert!(
        flipped > original.len() / 3 && flipped < 2 * original.len() / 3,
        "{flipped} of {}",
        original.len()
    );
    let before = TriMesh::new(positions.clone(), given.clone()).unwrap();
    assert!(before.report().inconsistent_edges > 0);
    assert!(mean_curvature(&before).iter().any(|&h| h <= 0.0));

    let (mesh, report) = before.orient_consistently().unwrap();
    assert_same_windings(mesh.triangles(), &original);
    assert_eq!(
        report,
        OrientationReport {
            components: 1,
            closed_components: 1,
            faces_flipped: flipped,
            non_orientable: vec![],
        }
    );
    assert!(mesh.report().is_closed_manifold(), "{:?}", mesh.report());
    let h = mean_curvature(&mesh);
    let lowest = h.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(lowest > 0.0, "lowest H {lowest}");
}

#[test]
fn inverted_icosphere_turns_outward() {
    let (positions, original) = icosphere(Vec3::new(3.0, -2.0, 1.0), 0.5, 8)
        .unwrap()
        .into_parts();
    let (given, flipped) = reverse_where(&original, |_, _| true);
    assert!(signed_volume(&positions, &given) < 0.0);
    let (mesh, report) = orient(positions.clone(), given);
    assert_same_windings(mesh.triangles(), &original);
    assert_eq!(report.faces_flipped, flipped);
    let volume = signed_volume(&positions, mesh.triangles());
    let exact = 4.0 / 3.0 * PI * 0.5f64.powi(3);
    assert!(volume > 0.99 * exact && volume < exact, "volume {volume}");
    assert!(mean_curvature(&mesh).iter().all(|&h| h > 0.0));
}

#[test]
fn bunny_with_a_flipped_patch_is_repaired() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/data/bunny.ply");
    let bunny = read_mesh(&path, WeldTolerance::Exact)
        .unwrap()
        .into_mesh()
        .unwrap();
    // The bundled bunny is closed (its scan holes were filled), so the volume rule applies and
    // the patch may be any size; it is taken around a corner of face 0, so the search starts
    // inside the patch and the whole bunny comes out inverted before the volume rule turns it.
    assert!(bunny.report().is_closed_manifold(), "{:?}", bunny.report());
    let (positions, original) = bunny.into_parts();
    let centre = positions[original[0][0] as usize];
    let (given, flipped) = reverse_where(&original, |_, t| {
        (centroid(&positions, t) - centre).norm() < 1.0
    });
    // 57 faces when written.
    assert!(flipped > 40 && flipped < original.len() / 10, "{flipped}");
    assert_ne!(given[0], original[0]);
    let (mesh, report) = orient(positions, given);
    assert_eq!(mesh.triangles(), &original[..]);
    assert_eq!(report.faces_flipped, flipped);
    assert_eq!((report.components, report.closed_components), (1, 1));
    assert!(mesh.report().is_closed_manifold());
}

/// The faces of a unit icosphere whose centroid has z > 0 (the other vertices stay, unused).
fn hemisphere() -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let (positions, triangles) = icosphere(Vec3::zeros(), 1.0, 16).unwrap().into_parts();
    let upper = triangles
        .into_iter()
        .filter(|&t| centroid(&positions, t).z > 0.0)
        .collect();
    (positions, upper)
}

#[test]
fn hemisphere_keeps_the_orientation_of_its_majority() {
    let (positions, original) = hemisphere();
    let top = Vec3::new(0.0, 0.0, 1.0);

    // A cap around the pole, a minority: repaired to the rest.
    let (given, flipped) = reverse_where(&original, |_, t| {
        (centroid(&positions, t) - top).norm() < 0.5
    });
    assert!(flipped > 100 && 2 * flipped < original.len(), "{flipped}");
    let (mesh, report) = orient(positions.clone(), given);
    assert_same_windings(mesh.triangles(), &original);
    assert_eq!(report.faces_flipped, flipped);
    assert_eq!((report.components, report.closed_components), (1, 0));

    // Everything but a band near the rim flipped: the flipped faces are the majority, so the
    // band follows them.
    let (given, flipped) = reverse_where(&original, |_, t| centroid(&positions, t).z > 0.2);
    assert!(2 * flipped > original.len(), "{flipped}");
    let (mesh, report) = orient(positions.clone(), given);
    let inverted: Vec<[u32; 3]> = original.iter().map(|&t| reversed(t)).collect();
    assert_same_windings(mesh.triangles(), &inverted);
    assert_eq!(report.faces_flipped, original.len() - flipped);

    // All faces flipped: an open surface has no outside, the input is its own majority and comes
    // back as given (the same mesh, not a rebuilt one).
    let given = TriMesh::new(positions, inverted.clone()).unwrap();
    let shared = given.shared_triangles();
    let (mesh, report) = given.orient_consistently().unwrap();
    assert!(Arc::ptr_eq(&shared, &mesh.shared_triangles()));
    assert_eq!(report.faces_flipped, 0);
}

/// A strip of `n` quads around a circle, two triangles each; `twist` joins the ends with a half
/// twist (a Möbius strip), otherwise it is a band (an open cylinder).
fn strip(n: u32, twist: bool) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let mut positions = Vec::new();
    for i in 0..n {
        let theta = 2.0 * PI * f64::from(i) / f64::from(n);
        let (radial, up) = (Vec3::new(theta.cos(), theta.sin(), 0.0), Vec3::z());
        let across = if twist {
            radial * (theta / 2.0).cos() + up * (theta / 2.0).sin()
        } else {
            up
        };
        for side in [-0.3, 0.3] {
            positions.push(radial * 2.0 + across * side);
        }
    }
    let mut triangles = Vec::new();
    for i in 0..n {
        let (a, b) = (2 * i, 2 * i + 1);
        let (c, d) = match (i + 1 == n, twist) {
            (true, true) => (1, 0),
            (true, false) => (0, 1),
            _ => (2 * i + 2, 2 * i + 3),
        };
        triangles.push([a, c, b]);
        triangles.push([b, c, d]);
    }
    (positions, triangles)
}

#[test]
fn moebius_strip_is_reported_and_left_as_given() {
    let (positions, band) = strip(40, false);
    let mut lcg = Lcg(7);
    let (given, flipped) = reverse_where(&band, |_, _| lcg.coin());
    let (mesh, report) = orient(positions, given);
    assert!(report.non_orientable.is_empty());
    assert_eq!((report.components, report.closed_components), (1, 0));
    assert_eq!(report.faces_flipped, flipped.min(band.len() - flipped));
    assert_eq!(mesh.report().inconsistent_edges, 0);

    let (positions, moebius) = strip(40, true);
    let (given, _) = reverse_where(&moebius, |_, _| lcg.coin());
    let (mesh, report) = orient(positions, given.clone());
    assert_eq!(
        report,
        OrientationReport {
            components: 1,
            closed_components: 0,
            faces_flipped: 0,
            non_orientable: vec![NonOrientableComponent {
                first_face: 0,
                faces: 80,
            }],
        }
    );
    assert_eq!(mesh.triangles(), &given[..]);
}

#[test]
fn two_spheres_one_inverted_both_come_out_outward() {
    // Far from the origin, where the volume is taken relative to each sphere's centroid.
    let far = Vec3::new(1e6, -1e6, 1e6);
    let (mut positions, mut triangles) = icosphere(far, 1.0, 8).unwrap().into_parts();
    let first = triangles.len();
    let (p2, t2) = icosphere(far + Vec3::new(3.0, 0.0, 0.0), 1.0, 8)
        .unwrap()
        .into_parts();
    let offset = positions.len() as u32;
    positions.extend(p2);
    triangles.extend(t2.iter().map(|&t| reversed(t.map(|v| v + offset))));
    let (mesh, report) = orient(positions.clone(), triangles.clone());
    assert_eq!((report.components, report.closed_components), (2, 2));
    assert_eq!(report.faces_flipped, triangles.len() - first);
    let (a, b) = mesh.triangles().split_at(first);
    assert_same_windings(a, &triangles[..first]);
    for part in [a, b] {
        let vertices: Vec<u32> = part.iter().flatten().copied().collect();
        let lo = *vertices.iter().min().unwrap();
        let hi = *vertices.iter().max().unwrap();
        let local: Vec<[u32; 3]> = part.iter().map(|t| t.map(|v| v - lo)).collect();
        let v = signed_volume(&positions[lo as usize..=hi as usize], &local);
        assert!(v > 4.0, "volume {v}");
    }
    assert!(mean_curvature(&mesh).iter().all(|&h| h > 0.0));
}

#[test]
fn non_manifold_edge_is_not_crossed() {
    let (mut positions, original) = icosphere(Vec3::zeros(), 1.0, 8).unwrap().into_parts();
    // A fin on the edge (a, b) of face 0, wound the same way as face 0 along it: were the edge
    // crossed, the fin would be reversed to match face 0.
    let [a, b, _] = original[0];
    positions.push(Vec3::new(0.0, 0.0, 3.0));
    let fin = [a, b, (positions.len() - 1) as u32];
    let mut lcg = Lcg(11);
    let (mut given, flipped) = reverse_where(&original, |_, _| lcg.coin() && lcg.coin());
    given.push(fin);
    let before = TriMesh::new(positions.clone(), given).unwrap();
    assert_eq!(before.report().non_manifold_edges, 1);
    let (mesh, report) = before.orient_consistently().unwrap();
    // The sphere has an edge with three faces, so it is not closed: its majority decides.
    assert_eq!((report.components, report.closed_components), (2, 0));
    assert!(report.non_orientable.is_empty());
    assert_eq!(report.faces_flipped, flipped);
    let (sphere, rest) = mesh.triangles().split_at(original.len());
    assert_same_windings(sphere, &original);
    assert_eq!(rest, &[fin]);
}
