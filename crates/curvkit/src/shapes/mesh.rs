//! Triangle meshes of analytic surfaces, for tests and benchmarks of the mesh estimators.
//!
//! Every builder returns a [`TriMesh`] with faces oriented counter-clockwise seen from the
//! outside (outward normals), vertices exactly on the analytic surface, and rejects non-finite or
//! non-positive sizes and too-coarse resolutions with [`Error::InvalidParameter`].
//!
//! The sphere comes in several triangulations on purpose: the discrete operators behave
//! differently on regular (geodesic icosphere), anisotropic (UV sphere, with its pole fans),
//! randomly irregular (jittered icosphere) and obtuse (staggered lat-long strips) meshes.

use std::f64::consts::PI;

use crate::surface::mesh::{TriMesh, weld_vertices};
use crate::{Error, Result, Vec3};

fn positive(name: &'static str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(Error::parameter(
            name,
            format!("must be finite and > 0, got {v}"),
        ))
    }
}

fn at_least(name: &'static str, v: usize, min: usize) -> Result<()> {
    if v >= min {
        Ok(())
    } else {
        Err(Error::parameter(name, format!("must be ≥ {min}, got {v}")))
    }
}

/// Geodesic sphere: each face of an icosahedron split into `frequency²` triangles, vertices
/// projected onto the sphere. `10·frequency² + 2` vertices, `20·frequency²` faces; all triangles
/// nearly equilateral (valence 6 except 12 vertices of valence 5).
pub fn icosphere(center: Vec3, radius: f64, frequency: usize) -> Result<TriMesh> {
    positive("radius", radius)?;
    at_least("frequency", frequency, 1)?;
    let (p, t) = unit_icosphere(frequency)?;
    let p = p.into_iter().map(|q| center + q * radius).collect();
    TriMesh::new(p, t)
}

/// Unit geodesic sphere at the origin: positions and triangles.
fn unit_icosphere(frequency: usize) -> Result<(Vec<Vec3>, Vec<[u32; 3]>)> {
    let g = (1.0 + 5f64.sqrt()) / 2.0;
    let base = [
        Vec3::new(-1.0, g, 0.0),
        Vec3::new(1.0, g, 0.0),
        Vec3::new(-1.0, -g, 0.0),
        Vec3::new(1.0, -g, 0.0),
        Vec3::new(0.0, -1.0, g),
        Vec3::new(0.0, 1.0, g),
        Vec3::new(0.0, -1.0, -g),
        Vec3::new(0.0, 1.0, -g),
        Vec3::new(g, 0.0, -1.0),
        Vec3::new(g, 0.0, 1.0),
        Vec3::new(-g, 0.0, -1.0),
        Vec3::new(-g, 0.0, 1.0),
    ];
    let faces: [[usize; 3]; 20] = [
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    let n = frequency;
    let per_face = (n + 1) * (n + 2) / 2;
    let mut pos = Vec::with_capacity(20 * per_face);
    let mut tri = Vec::with_capacity(20 * n * n);
    for f in faces {
        let (a, b, c) = (base[f[0]], base[f[1]], base[f[2]]);
        // Row i (0..=n) holds n − i + 1 points.
        let mut row_start = Vec::with_capacity(n + 1);
        for i in 0..=n {
            row_start.push(pos.len() as u32);
            for j in 0..=(n - i) {
                let u = i as f64 / n as f64;
                let v = j as f64 / n as f64;
                pos.push(a + (b - a) * v + (c - a) * u);
            }
        }
        for i in 0..n {
            for j in 0..(n - i) {
                let p00 = row_start[i] + j as u32;
                let p01 = p00 + 1;
                let p10 = row_start[i + 1] + j as u32;
                tri.push([p00, p01, p10]);
                if j + 1 < n - i {
                    let p11 = p10 + 1;
                    tri.push([p01, p11, p10]);
                }
            }
        }
    }
    // Shared edges were generated once per face; weld them (the coordinates agree to rounding).
    let (pos, tri) = weld_vertices(&pos, &tri, 1e-9)?;
    let pos = pos.into_iter().map(|p| p.normalize()).collect();
    Ok((pos, tri))
}

/// Latitude–longitude sphere with `n_lon` segments around and `n_lat` bands from pole to pole
/// (two pole vertices with fans). Triangles shrink and grow thin towards the poles.
pub fn uv_sphere(center: Vec3, radius: f64, n_lon: usize, n_lat: usize) -> Result<TriMesh> {
    positive("radius", radius)?;
    at_least("n_lon", n_lon, 3)?;
    at_least("n_lat", n_lat, 2)?;
    lat_long_sphere(center, radius, n_lon, n_lat, false)
}

/// A sphere triangulated in staggered latitude strips: every other ring is rotated by half a
/// segment, so each strip is a row of isosceles triangles. With `n_lat` much larger than `n_lon`
/// the bands are flat and wide and most triangles are **obtuse** (apex angle up to
/// `2·atan(n_lat / n_lon)`), which exercises the obtuse rule of the mixed area.
pub fn obtuse_sphere(center: Vec3, radius: f64, n_lon: usize, n_lat: usize) -> Result<TriMesh> {
    positive("radius", radius)?;
    at_least("n_lon", n_lon, 3)?;
    at_least("n_lat", n_lat, 2)?;
    lat_long_sphere(center, radius, n_lon, n_lat, true)
}

fn lat_long_sphere(
    center: Vec3,
    radius: f64,
    n_lon: usize,
    n_lat: usize,
    staggered: bool,
) -> Result<TriMesh> {
    let mut pos = vec![center + Vec3::new(0.0, 0.0, radius)];
    for r in 1..n_lat {
        let theta = PI * r as f64 / n_lat as f64;
        let shift = if staggered && r % 2 == 1 { 0.5 } else { 0.0 };
        for s in 0..n_lon {
            let phi = 2.0 * PI * (s as f64 + shift) / n_lon as f64;
            pos.push(
                center
                    + radius
                        * Vec3::new(
                            theta.sin() * phi.cos(),
                            theta.sin() * phi.sin(),
                            theta.cos(),
                        ),
            );
        }
    }
    pos.push(center - Vec3::new(0.0, 0.0, radius));
    let south = (pos.len() - 1) as u32;
    let ring = |r: usize, s: usize| (1 + (r - 1) * n_lon + s % n_lon) as u32;
    let mut tri = Vec::with_capacity(2 * n_lon * n_lat);
    for s in 0..n_lon {
        tri.push([0, ring(1, s), ring(1, s + 1)]);
    }
    for r in 1..n_lat - 1 {
        let upper_shifted = staggered && r % 2 == 1;
        for s in 0..n_lon {
            let (a, b) = (ring(r, s), ring(r, s + 1));
            let (c, d) = (ring(r + 1, s), ring(r + 1, s + 1));
            if !staggered {
                tri.push([a, c, d]);
                tri.push([a, d, b]);
            } else if upper_shifted {
                // Upper point s sits above the middle of lower edge (s, s+1).
                tri.push([a, c, d]);
                tri.push([a, d, b]);
            } else {
                // Lower point s sits below the middle of upper edge (s, s+1).
                tri.push([a, c, b]);
                tri.push([b, c, d]);
            }
        }
    }
    for s in 0..n_lon {
        tri.push([south, ring(n_lat - 1, s + 1), ring(n_lat - 1, s)]);
    }
    TriMesh::new(pos, tri)
}

/// Icosphere whose vertices are moved tangentially by a random fraction (up to `jitter`, in
/// units of the mean edge length, `0 ≤ jitter < 0.5`) and projected back onto the sphere: an
/// irregular triangulation with varying valence-6 shapes. Deterministic for a given `seed`.
pub fn jittered_sphere(
    center: Vec3,
    radius: f64,
    frequency: usize,
    jitter: f64,
    seed: u64,
) -> Result<TriMesh> {
    positive("radius", radius)?;
    at_least("frequency", frequency, 1)?;
    if !(jitter.is_finite() && (0.0..0.5).contains(&jitter)) {
        return Err(Error::parameter(
            "jitter",
            format!("must be in [0, 0.5), got {jitter}"),
        ));
    }
    let (p, t) = unit_icosphere(frequency)?;
    // Mean edge length of the unit geodesic sphere: area 4π over 20 n² near-equilateral faces.
    let edge = (4.0 * PI / (20.0 * (frequency * frequency) as f64) * 4.0 / 3f64.sqrt()).sqrt();
    let mut rng = SplitMix64(seed);
    let p = p
        .into_iter()
        .map(|q| {
            let helper = if q.x.abs() < 0.9 {
                Vec3::x()
            } else {
                Vec3::y()
            };
            let u = q.cross(&helper).normalize();
            let v = q.cross(&u);
            let a = rng.next_f64() * 2.0 * PI;
            let r = rng.next_f64() * jitter * edge;
            center + (q + (u * a.cos() + v * a.sin()) * r).normalize() * radius
        })
        .collect();
    TriMesh::new(p, t)
}

/// The edges used by exactly two faces, as `(low, high)` vertex pairs in ascending order, each
/// with its two faces (in face order): the edges a split or a flip can change.
pub fn interior_edges(triangles: &[[u32; 3]]) -> Vec<((u32, u32), [usize; 2])> {
    let mut faces_of_edge = std::collections::BTreeMap::<(u32, u32), Vec<usize>>::new();
    for (f, t) in triangles.iter().enumerate() {
        for c in 0..3 {
            let (a, b) = (t[c], t[(c + 1) % 3]);
            faces_of_edge
                .entry((a.min(b), a.max(b)))
                .or_default()
                .push(f);
        }
    }
    faces_of_edge
        .into_iter()
        .filter(|(_, f)| f.len() == 2)
        .map(|(e, f)| (e, [f[0], f[1]]))
        .collect()
}

/// `mesh` with `count` of its interior edges (chosen at random, no two on one face) split at the
/// fraction `fraction` of their length from a random end, each new vertex moved by `place` (onto
/// the surface the mesh approximates, e.g. `|p| shape.closest_point(p)`; the identity for a
/// plane). Each split edge's two faces become four, two of them slivers whose smallest angle is
/// about `fraction` times the original angle: the meshes scans and CAD exports contain, for
/// testing estimators against slivers. Deterministic for a given `seed`.
///
/// Errors: `fraction` outside (0, 0.5], or more splits asked than the mesh has edges with
/// untouched faces (about a third of its edges).
pub fn split_edges(
    mesh: &TriMesh,
    count: usize,
    fraction: f64,
    seed: u64,
    place: impl Fn(Vec3) -> Vec3,
) -> Result<TriMesh> {
    if !(fraction > 0.0 && fraction <= 0.5) {
        return Err(Error::parameter(
            "fraction",
            format!("must be in (0, 0.5], got {fraction}"),
        ));
    }
    let mut positions = mesh.positions().to_vec();
    let triangles = mesh.triangles();
    let mut candidates = interior_edges(triangles);
    let mut rng = SplitMix64(seed);
    // A random order of the candidates (Fisher–Yates), taken in turn.
    for i in (1..candidates.len()).rev() {
        let j = (rng.next_f64() * (i + 1) as f64) as usize;
        candidates.swap(i, j.min(i));
    }
    let mut used = vec![false; triangles.len()];
    let mut added = Vec::with_capacity(4 * count);
    let mut done = 0;
    for ((a, b), faces) in candidates {
        if done == count {
            break;
        }
        if faces.iter().any(|&f| used[f]) {
            continue;
        }
        let (from, to) = if rng.next_f64() < 0.5 { (a, b) } else { (b, a) };
        let p = positions[from as usize]
            + (positions[to as usize] - positions[from as usize]) * fraction;
        let m = positions.len() as u32;
        positions.push(place(p));
        for f in faces {
            used[f] = true;
            let t = triangles[f];
            // Rotate the face so that the split edge is its first, (x, y), opposite z.
            let c = (0..3).find(|&c| t[c] != a && t[c] != b).unwrap_or(0);
            let (x, y, z) = (t[(c + 1) % 3], t[(c + 2) % 3], t[c]);
            added.push([x, m, z]);
            added.push([m, y, z]);
        }
        done += 1;
    }
    if done < count {
        return Err(Error::parameter(
            "count",
            format!("only {done} edges could be split, {count} asked"),
        ));
    }
    let mut out: Vec<[u32; 3]> = triangles
        .iter()
        .zip(&used)
        .filter(|(_, u)| !**u)
        .map(|(t, _)| *t)
        .collect();
    out.extend(added);
    TriMesh::new(positions, out)
}

/// Ellipsoid `x²/a² + y²/b² + z²/c² = 1`: a geodesic sphere scaled by the semi-axes.
pub fn ellipsoid(semi_axes: Vec3, frequency: usize) -> Result<TriMesh> {
    positive("semi_axes.x", semi_axes.x)?;
    positive("semi_axes.y", semi_axes.y)?;
    positive("semi_axes.z", semi_axes.z)?;
    at_least("frequency", frequency, 1)?;
    let (p, t) = unit_icosphere(frequency)?;
    let p = p.into_iter().map(|q| q.component_mul(&semi_axes)).collect();
    TriMesh::new(p, t)
}

/// Torus around the z axis, centred at the origin: `n_major` segments around the axis,
/// `n_minor` around the tube. Closed, genus 1 (total angle deficit 0).
pub fn torus(major: f64, minor: f64, n_major: usize, n_minor: usize) -> Result<TriMesh> {
    positive("major", major)?;
    positive("minor", minor)?;
    if minor >= major {
        return Err(Error::parameter(
            "minor",
            format!("must be < major ({major}) for a ring torus, got {minor}"),
        ));
    }
    at_least("n_major", n_major, 3)?;
    at_least("n_minor", n_minor, 3)?;
    let mut pos = Vec::with_capacity(n_major * n_minor);
    for i in 0..n_major {
        let u = 2.0 * PI * i as f64 / n_major as f64;
        for j in 0..n_minor {
            let v = 2.0 * PI * j as f64 / n_minor as f64;
            let r = major + minor * v.cos();
            pos.push(Vec3::new(r * u.cos(), r * u.sin(), minor * v.sin()));
        }
    }
    let id = |i: usize, j: usize| ((i % n_major) * n_minor + j % n_minor) as u32;
    let mut tri = Vec::with_capacity(2 * n_major * n_minor);
    for i in 0..n_major {
        for j in 0..n_minor {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            tri.push([a, b, c]);
            tri.push([a, c, d]);
        }
    }
    TriMesh::new(pos, tri)
}

/// Open cylinder of radius `radius` around the z axis, `|z| ≤ half_length`, `n_around` segments
/// and `n_along` bands; the two end rings are boundary. Alternating diagonals keep the
/// triangulation symmetric.
pub fn open_cylinder(
    radius: f64,
    half_length: f64,
    n_around: usize,
    n_along: usize,
) -> Result<TriMesh> {
    positive("radius", radius)?;
    positive("half_length", half_length)?;
    at_least("n_around", n_around, 3)?;
    at_least("n_along", n_along, 1)?;
    let mut pos = Vec::with_capacity(n_around * (n_along + 1));
    for k in 0..=n_along {
        let z = -half_length + 2.0 * half_length * k as f64 / n_along as f64;
        for s in 0..n_around {
            let phi = 2.0 * PI * s as f64 / n_around as f64;
            pos.push(Vec3::new(radius * phi.cos(), radius * phi.sin(), z));
        }
    }
    let id = |k: usize, s: usize| (k * n_around + s % n_around) as u32;
    let mut tri = Vec::with_capacity(2 * n_around * n_along);
    for k in 0..n_along {
        for s in 0..n_around {
            let (a, b, c, d) = (id(k, s), id(k, s + 1), id(k + 1, s + 1), id(k + 1, s));
            if (k + s) % 2 == 0 {
                tri.push([a, b, c]);
                tri.push([a, c, d]);
            } else {
                tri.push([a, b, d]);
                tri.push([b, c, d]);
            }
        }
    }
    TriMesh::new(pos, tri)
}

/// The saddle `z = c (x² − y²) / 2` over the square `|x|, |y| ≤ half_extent`, an `n × n` grid of
/// quads with alternating diagonals, oriented with the normal on the +z side. At the origin
/// `κ1 = |c|`, `κ2 = −|c|`, `K = −c²`.
pub fn saddle_patch(c: f64, half_extent: f64, n: usize) -> Result<TriMesh> {
    if !c.is_finite() {
        return Err(Error::parameter("c", format!("must be finite, got {c}")));
    }
    positive("half_extent", half_extent)?;
    at_least("n", n, 2)?;
    let mut pos = Vec::with_capacity((n + 1) * (n + 1));
    for j in 0..=n {
        let y = -half_extent + 2.0 * half_extent * j as f64 / n as f64;
        for i in 0..=n {
            let x = -half_extent + 2.0 * half_extent * i as f64 / n as f64;
            pos.push(Vec3::new(x, y, c * (x * x - y * y) / 2.0));
        }
    }
    let id = |i: usize, j: usize| (j * (n + 1) + i) as u32;
    let mut tri = Vec::with_capacity(2 * n * n);
    for j in 0..n {
        for i in 0..n {
            let (a, b, cc, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            if (i + j) % 2 == 0 {
                tri.push([a, b, cc]);
                tri.push([a, cc, d]);
            } else {
                tri.push([a, b, d]);
                tri.push([b, cc, d]);
            }
        }
    }
    TriMesh::new(pos, tri)
}

/// A tiny deterministic generator (SplitMix64) so builders need no RNG dependency.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Signed volume by the divergence theorem: positive for outward-oriented closed meshes.
    fn signed_volume(m: &TriMesh) -> f64 {
        let p = m.positions();
        m.triangles()
            .iter()
            .map(|t| {
                let (a, b, c) = (p[t[0] as usize], p[t[1] as usize], p[t[2] as usize]);
                a.dot(&b.cross(&c)) / 6.0
            })
            .sum()
    }

    #[test]
    fn closed_builders_are_outward_clean_manifolds() {
        let cases = [
            (
                "icosphere",
                icosphere(Vec3::zeros(), 1.0, 6).unwrap(),
                4.0 * PI / 3.0,
            ),
            (
                "uv",
                uv_sphere(Vec3::zeros(), 1.0, 24, 12).unwrap(),
                4.0 * PI / 3.0,
            ),
            (
                "obtuse",
                obtuse_sphere(Vec3::zeros(), 1.0, 16, 40).unwrap(),
                4.0 * PI / 3.0,
            ),
            (
                "jittered",
                jittered_sphere(Vec3::zeros(), 1.0, 6, 0.3, 7).unwrap(),
                4.0 * PI / 3.0,
            ),
            (
                "torus",
                torus(2.0, 0.5, 48, 24).unwrap(),
                2.0 * PI * PI * 2.0 * 0.25,
            ),
            (
                "ellipsoid",
                ellipsoid(Vec3::new(1.0, 2.0, 3.0), 8).unwrap(),
                4.0 * PI / 3.0 * 6.0,
            ),
        ];
        for (name, m, volume) in cases {
            assert!(m.report().is_closed_manifold(), "{name}: {:?}", m.report());
            let v = signed_volume(&m);
            assert!(
                v > 0.0 && (v - volume).abs() < 0.05 * volume,
                "{name}: volume {v} vs {volume}"
            );
        }
        assert_eq!(
            icosphere(Vec3::zeros(), 1.0, 4).unwrap().vertex_count(),
            162
        );
    }

    #[test]
    fn open_builders_have_the_expected_boundary() {
        let c = open_cylinder(1.0, 1.0, 16, 4).unwrap();
        assert!(c.report().is_clean(), "{:?}", c.report());
        assert_eq!(c.report().boundary_vertices, 32);
        let s = saddle_patch(1.0, 1.0, 6).unwrap();
        assert!(s.report().is_clean(), "{:?}", s.report());
        assert_eq!(s.report().boundary_vertices, 24);
    }

    #[test]
    fn obtuse_sphere_is_mostly_obtuse() {
        let m = obtuse_sphere(Vec3::zeros(), 1.0, 16, 40).unwrap();
        let p = m.positions();
        let obtuse = m
            .triangles()
            .iter()
            .filter(|t| {
                (0..3).any(|k| {
                    let a = p[t[k] as usize];
                    let b = p[t[(k + 1) % 3] as usize];
                    let c = p[t[(k + 2) % 3] as usize];
                    (b - a).dot(&(c - a)) < 0.0
                })
            })
            .count();
        assert!(
            obtuse * 2 > m.face_count(),
            "{obtuse} of {}",
            m.face_count()
        );
    }

    #[test]
    fn builders_reject_bad_sizes() {
        assert!(icosphere(Vec3::zeros(), -1.0, 2).is_err());
        assert!(icosphere(Vec3::zeros(), f64::NAN, 2).is_err());
        assert!(uv_sphere(Vec3::zeros(), 1.0, 2, 2).is_err());
        assert!(torus(1.0, 2.0, 8, 8).is_err());
        assert!(jittered_sphere(Vec3::zeros(), 1.0, 2, 0.7, 0).is_err());
        assert!(saddle_patch(f64::INFINITY, 1.0, 4).is_err());
    }
}
