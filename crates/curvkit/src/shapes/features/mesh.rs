//! Conforming triangle meshes of the feature shapes, in their local frame: vertices on every
//! sharp edge and corner, edges of about the requested spacing, faces counter-clockwise seen
//! from outside (away from the material).

use std::f64::consts::TAU;

use super::profile::{Profile, segments};
use crate::surface::mesh::weld_vertices;
use crate::{Error, Result, Vec3};

/// The most vertices [`FeatureShape::mesh`](super::FeatureShape::mesh) builds.
pub const MAX_MESH_VERTICES: f64 = 5e7;

/// Positions and triangles of a mesh under construction.
pub(super) type Parts = (Vec<Vec3>, Vec<[u32; 3]>);

fn too_many(count: f64, spacing: f64) -> Error {
    Error::parameter(
        "spacing",
        format!(
            "spacing {spacing} would give about {count:.3e} mesh vertices, more than the limit \
             {MAX_MESH_VERTICES:.0e}; use a coarser spacing"
        ),
    )
}

fn check_count(count: f64, spacing: f64) -> Result<()> {
    if count.is_finite() && count <= MAX_MESH_VERTICES {
        Ok(())
    } else {
        Err(too_many(count, spacing))
    }
}

/// `n + 1` coordinates from `−h` to `h` in equal steps, the ends exact.
fn ticks(h: f64, n: usize) -> Vec<f64> {
    (0..=n)
        .map(|i| match i {
            0 => -h,
            i if i == n => h,
            i => -h + 2.0 * h * (i as f64 / n as f64),
        })
        .collect()
}

/// The profile (in x, z) swept along y over `[−half_extent, half_extent]`: vertex rows at the
/// profile's tessellation points, `ceil(2·half_extent / spacing)` segments along y, each quad
/// split along the diagonal from its (low x, low y) corner.
pub(super) fn extrusion(profile: &Profile, half_extent: f64, spacing: f64) -> Result<Parts> {
    let along = (2.0 * half_extent / spacing).ceil().max(1.0);
    check_count(profile.tessellated_count(spacing) * (along + 1.0), spacing)?;
    let xz = profile.tessellate(spacing);
    let ys = ticks(half_extent, along as usize);
    let ny = ys.len();
    let mut positions = Vec::with_capacity(xz.len() * ny);
    for q in &xz {
        positions.extend(ys.iter().map(|&y| Vec3::new(q.x, y, q.y)));
    }
    let mut triangles = Vec::with_capacity(2 * (xz.len() - 1) * (ny - 1));
    let at = |i: usize, j: usize| (i * ny + j) as u32;
    for i in 0..xz.len() - 1 {
        for j in 0..ny - 1 {
            // (x, y, z) with the profile tangent t along x: t × ŷ is the outward normal.
            triangles.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
            triangles.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
        }
    }
    Ok((positions, triangles))
}

/// Vertices on a ring of radius `r` at about `spacing` apart, at least 3.
fn ring_count(r: f64, spacing: f64) -> usize {
    ((TAU * r / spacing).ceil() as usize).max(3)
}

/// The profile (in r, z, starting on the axis) revolved around z: one vertex at the start, a ring
/// at every further tessellation point with a count proportional to its circumference (≥ 3),
/// the first ring fanned to the centre and consecutive rings zipped by angle.
pub(super) fn revolution(profile: &Profile, spacing: f64) -> Result<Parts> {
    let rings = profile.tessellated_count(spacing) - 1.0;
    check_count(3.0 * rings, spacing)?;
    // The exact count, ring by ring, before anything is allocated.
    let mut count = 1.0;
    for piece in &profile.pieces {
        let n = segments(piece.length(), spacing);
        for k in 1..=n {
            count += ring_count(piece.point_at(k as f64 / n as f64).x, spacing) as f64;
        }
    }
    check_count(count, spacing)?;
    let rz = profile.tessellate(spacing);
    let mut positions = Vec::with_capacity(count as usize);
    positions.push(Vec3::new(0.0, 0.0, rz[0].y));
    let mut previous: Option<(u32, usize)> = None;
    let mut triangles = Vec::new();
    for q in &rz[1..] {
        let m = ring_count(q.x, spacing);
        let first = positions.len() as u32;
        positions.extend((0..m).map(|i| {
            let angle = TAU * i as f64 / m as f64;
            Vec3::new(q.x * angle.cos(), q.x * angle.sin(), q.y)
        }));
        match previous {
            None => {
                for i in 0..m {
                    let next = (i + 1) % m;
                    triangles.push([0, first + i as u32, first + next as u32]);
                }
            }
            Some((inner, n)) => zip_rings(inner, n, first, m, &mut triangles),
        }
        previous = Some((first, m));
    }
    Ok((positions, triangles))
}

/// Triangles between an inner ring (`n` vertices from index `a`) and the next ring outwards
/// along the profile (`m` vertices from `b`), both starting at angle 0: walking around, the ring
/// whose next vertex comes first in angle advances (ties: the outer one).
fn zip_rings(a: u32, n: usize, b: u32, m: usize, triangles: &mut Vec<[u32; 3]>) {
    let (mut i, mut j) = (0usize, 0usize);
    let inner = |i: usize| a + (i % n) as u32;
    let outer = |j: usize| b + (j % m) as u32;
    while i < n || j < m {
        // Compare (i + 1)/n with (j + 1)/m exactly.
        let advance_inner = j == m || (i < n && (i + 1) * m < (j + 1) * n);
        if advance_inner {
            triangles.push([inner(i), outer(j), inner(i + 1)]);
            i += 1;
        } else {
            triangles.push([inner(i), outer(j), outer(j + 1)]);
            j += 1;
        }
    }
}

/// The closed box `[−h, h]`: each face an n×m grid with `ceil(side / spacing)` cells per side,
/// shared edges and corners welded (the grid coordinates agree bit for bit).
pub(super) fn sharp_box(h: Vec3, spacing: f64) -> Result<Parts> {
    let n = h.map(|s| (2.0 * s / spacing).ceil().max(1.0));
    let count = 2.0 * ((n.x + 1.0) * (n.y + 1.0) + (n.y + 1.0) * (n.z + 1.0))
        + 2.0 * (n.z + 1.0) * (n.x + 1.0);
    check_count(count, spacing)?;
    let axis_ticks = [
        ticks(h.x, n.x as usize),
        ticks(h.y, n.y as usize),
        ticks(h.z, n.z as usize),
    ];
    let mut positions = Vec::with_capacity(count as usize);
    let mut triangles = Vec::new();
    // (fixed axis, side, u axis, v axis) with û × v̂ pointing out of the box.
    let faces = [
        (0, 1.0, 1, 2),
        (0, -1.0, 2, 1),
        (1, 1.0, 2, 0),
        (1, -1.0, 0, 2),
        (2, 1.0, 0, 1),
        (2, -1.0, 1, 0),
    ];
    for (fixed, side, u, v) in faces {
        let first = positions.len() as u32;
        let (us, vs) = (&axis_ticks[u], &axis_ticks[v]);
        for &tu in us {
            for &tv in vs {
                let mut p = Vec3::zeros();
                p[fixed] = side * h[fixed];
                p[u] = tu;
                p[v] = tv;
                positions.push(p);
            }
        }
        let nv = vs.len();
        let at = |i: usize, j: usize| first + (i * nv + j) as u32;
        for i in 0..us.len() - 1 {
            for j in 0..nv - 1 {
                triangles.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
                triangles.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
            }
        }
    }
    weld_vertices(&positions, &triangles, 0.0)
}
