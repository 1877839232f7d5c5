//! The curvature tensor of Rusinkiewicz (2004), "Estimating curvatures and their derivatives on
//! triangle meshes": a second fundamental form per face fitted to the change of the vertex
//! normals along its edges, rotated into each vertex's tangent frame and averaged over a k-ring
//! with mixed-area weights.

use rayon::prelude::*;

use super::mixed_area::{corner_terms, rotate_to};
use super::normals::{VertexSums, gather};
use super::{CHUNK, VERTEX_AREA, layout, with_triangles};
use crate::surface::mesh::{StampSet, TriMesh};
use crate::{CurvatureField, Parts, Progress, Quality, Sample, Vec3};

/// A face's second fundamental form in its own frame `(u, v)`, `n = u × v`.
#[derive(Debug, Clone, Copy, Default)]
struct FaceTensor {
    u: Vec3,
    n: Vec3,
    /// `[e, f, g]` of `II = [[e, f], [f, g]]`.
    ii: [f64; 3],
    valid: bool,
}

/// Rusinkiewicz (2004), section 3: fit `II` so that `II·(e·u, e·v) = (Δn·u, Δn·v)` for the three
/// edges `e` and the differences `Δn` of the vertex normals at their ends (least squares, 6
/// equations, 3 unknowns).
fn face_tensor(p: [Vec3; 3], normals: [Vec3; 3]) -> FaceTensor {
    if normals.iter().any(|n| n.norm_squared() == 0.0) {
        return FaceTensor::default();
    }
    let e = [p[2] - p[1], p[0] - p[2], p[1] - p[0]];
    let dn = [
        normals[2] - normals[1],
        normals[0] - normals[2],
        normals[1] - normals[0],
    ];
    let face_normal = e[2].cross(&(-e[1]));
    let u = e[0].normalize();
    let n = face_normal.normalize();
    let v = n.cross(&u);
    // Normal equations AᵀA x = Aᵀb of the rows (eu, ev, 0)·x = Δn·u and (0, eu, ev)·x = Δn·v.
    let mut m = nalgebra::Matrix3::<f64>::zeros();
    let mut rhs = nalgebra::Vector3::<f64>::zeros();
    for i in 0..3 {
        let (eu, ev) = (e[i].dot(&u), e[i].dot(&v));
        let (du, dv) = (dn[i].dot(&u), dn[i].dot(&v));
        let r1 = nalgebra::Vector3::new(eu, ev, 0.0);
        let r2 = nalgebra::Vector3::new(0.0, eu, ev);
        m += r1 * r1.transpose() + r2 * r2.transpose();
        rhs += r1 * du + r2 * dv;
    }
    match m.cholesky() {
        Some(ch) => {
            let x = ch.solve(&rhs);
            if x.iter().all(|c| c.is_finite()) {
                FaceTensor {
                    u,
                    n,
                    ii: [x[0], x[1], x[2]],
                    valid: true,
                }
            } else {
                FaceTensor::default()
            }
        }
        None => FaceTensor::default(),
    }
}

/// Rotates `x` by the rotation that takes unit vector `from` onto unit vector `to` (Rodrigues);
/// for opposite vectors, the reflection `−x` (as Rusinkiewicz does for flipped frames).
#[inline]
fn rotate_onto(x: Vec3, from: Vec3, to: Vec3) -> Vec3 {
    let c = from.dot(&to);
    if c <= -1.0 + 1e-12 {
        return -x;
    }
    let w = from.cross(&to);
    x * c + w.cross(&x) + w * (w.dot(&x) / (1.0 + c))
}

/// A tangent frame `(u, v)` at unit normal `n`, right-handed with `u × v = n`.
fn tangent_frame(n: Vec3) -> (Vec3, Vec3) {
    let helper = if n.x.abs() < 0.6 {
        Vec3::x()
    } else if n.y.abs() < 0.6 {
        Vec3::y()
    } else {
        Vec3::z()
    };
    let u = (helper - n * n.dot(&helper)).normalize();
    (u, n.cross(&u))
}

/// κ1, κ2, their principal directions and H, K at every vertex by the curvature tensor of
/// Rusinkiewicz (2004), averaged over `rings` rings with mixed-area weights (the corner's mixed
/// area for incident faces, a third of the face area for faces further out); the vertex area as
/// an extra column when `integrated`.
///
/// Normals are the angle-weighted vertex normals, as in the operators. Directions are unit,
/// tangent, `d1 × d2 = n`, `d1` belonging to κ1. Quality as in the operators (without the
/// cotangent clamp, which this estimator does not use); boundary vertices get a regular value
/// (one-sided average) and [`Quality::BOUNDARY`]. Near a boundary the vertex normals are
/// one-sided, and the vertices one or two rings in inherit that error (on the saddle test patch,
/// κ errors of up to 0.18 for |κ| ≈ 1 there, against 5e-4 inside).
pub(super) fn curvature_tensor(
    mesh: &TriMesh,
    rings: usize,
    integrated: bool,
    progress: &dyn Progress,
) -> CurvatureField {
    let n = mesh.vertex_count();
    let positions = mesh.positions();
    let triangles = mesh.triangles();
    let degenerate = mesh.degenerate_faces();
    // Vertex normals, mixed areas and flags, as in the operators (the cotangent clamp plays no
    // role in this estimator, so it is not applied or reported).
    progress.start("mesh: vertex normals", n as u64);
    let sums: Vec<VertexSums> = (0..n)
        .into_par_iter()
        .with_min_len(CHUNK)
        .map(|v| gather(mesh, v, f64::INFINITY))
        .collect();
    progress.advance(n as u64);
    progress.finish();
    progress.start("mesh: face tensors", triangles.len() as u64);
    let tensors: Vec<FaceTensor> = triangles
        .par_iter()
        .enumerate()
        .with_min_len(CHUNK)
        .map(|(f, t)| {
            if degenerate[f] {
                FaceTensor::default()
            } else {
                face_tensor(
                    t.map(|v| positions[v as usize]),
                    t.map(|v| sums[v as usize].normal),
                )
            }
        })
        .collect();
    progress.advance(triangles.len() as u64);
    progress.finish();

    let extras = if integrated {
        vec![VERTEX_AREA]
    } else {
        Vec::new()
    };
    let mut field = CurvatureField::with_layout(&layout("mesh/tensor", true, extras), n);
    progress.start("mesh: curvature tensor", n as u64);
    field.par_fill(
        Parts::Chunks(CHUNK),
        RingSearch::default,
        |search, _, rows| {
            if progress.cancelled() {
                return;
            }
            let base = rows.start();
            for k in 0..rows.len() {
                let v = base + k;
                let faces: &[u32] = if rings == 1 {
                    mesh.faces_of(v)
                } else {
                    k_ring_faces(mesh, v, rings, search);
                    &search.faces
                };
                rows.put(k, &tensor_sample(mesh, &tensors, &sums[v], v, faces));
                if integrated {
                    rows.put_extra(0, k, sums[v].area);
                }
            }
            progress.advance(rows.len() as u64);
        },
    );
    progress.finish();
    with_triangles(field, mesh)
}

/// Faces touching a vertex within `rings − 1` edges of `v`, sorted and unique (deterministic).
/// Visit stamps keep the search linear in the ring's size (a scan of the ring made it quadratic).
fn k_ring_faces(mesh: &TriMesh, v: usize, rings: usize, search: &mut RingSearch) {
    let triangles = mesh.triangles();
    let RingSearch {
        seen,
        vertices,
        faces,
    } = search;
    seen.next_generation(mesh.vertex_count());
    vertices.clear();
    vertices.push(v as u32);
    seen.insert(v as u32);
    let mut frontier = 0..1;
    for _ in 1..rings {
        let end = vertices.len();
        for i in frontier.clone() {
            let w = vertices[i] as usize;
            for &f in mesh.faces_of(w) {
                for &x in &triangles[f as usize] {
                    if seen.insert(x) {
                        vertices.push(x);
                    }
                }
            }
        }
        frontier = end..vertices.len();
    }
    faces.clear();
    for &w in vertices.iter() {
        faces.extend_from_slice(mesh.faces_of(w as usize));
    }
    faces.sort_unstable();
    faces.dedup();
}

/// One worker's buffers for [`k_ring_faces`].
#[derive(Debug, Default)]
struct RingSearch {
    seen: StampSet,
    vertices: Vec<u32>,
    faces: Vec<u32>,
}

/// Vertex `v`'s sample: the face tensors of `faces` averaged in its tangent frame.
fn tensor_sample(
    mesh: &TriMesh,
    tensors: &[FaceTensor],
    s: &VertexSums,
    v: usize,
    faces: &[u32],
) -> Sample {
    let mut sample = Sample {
        position: mesh.positions()[v],
        normal: s.normal,
        quality: s.flags,
        ..Sample::default()
    };
    if !sample.quality.is_valid() {
        return sample;
    }
    let np = s.normal;
    let (up, vp) = tangent_frame(np);
    let triangles = mesh.triangles();
    let positions = mesh.positions();
    let (mut e, mut f, mut g, mut wsum) = (0.0, 0.0, 0.0, 0.0);
    for &face in faces {
        let t = &tensors[face as usize];
        if !t.valid {
            continue;
        }
        let tri = triangles[face as usize];
        let weight = if tri.contains(&(v as u32)) {
            let (_, [i, j, k]) = rotate_to(tri, v as u32);
            corner_terms(
                positions[i as usize],
                positions[j as usize],
                positions[k as usize],
                f64::INFINITY,
            )
            .area
        } else {
            let [a, b, c] = tri.map(|x| positions[x as usize]);
            0.5 * (b - a).cross(&(c - a)).norm() / 3.0
        };
        // Rotate the vertex frame into the face plane, then express II_face in it.
        let u2 = rotate_onto(up, np, t.n);
        let v2 = rotate_onto(vp, np, t.n);
        let tv = t.n.cross(&t.u);
        let a = (u2.dot(&t.u), u2.dot(&tv));
        let b = (v2.dot(&t.u), v2.dot(&tv));
        let [te, tf, tg] = t.ii;
        let form = |x: (f64, f64), y: (f64, f64)| {
            x.0 * (te * y.0 + tf * y.1) + x.1 * (tf * y.0 + tg * y.1)
        };
        e += weight * form(a, a);
        f += weight * form(a, b);
        g += weight * form(b, b);
        wsum += weight;
    }
    if wsum.is_nan() || wsum <= 0.0 {
        sample.quality.insert(Quality::DEGENERATE);
        return sample;
    }
    let (e, f, g) = (e / wsum, f / wsum, g / wsum);
    let half_trace = 0.5 * (e + g);
    let root = (0.25 * (e - g) * (e - g) + f * f).sqrt();
    let k1 = half_trace + root;
    let k2 = half_trace - root;
    if !(k1.is_finite() && k2.is_finite()) {
        sample.quality.insert(Quality::DEGENERATE);
        return sample;
    }
    let theta = 0.5 * (2.0 * f).atan2(e - g);
    let d1 = up * theta.cos() + vp * theta.sin();
    sample.k1 = k1;
    sample.k2 = k2;
    sample.mean = half_trace;
    sample.gaussian = k1 * k2;
    sample.d1 = d1;
    sample.d2 = np.cross(&d1);
    sample
}
