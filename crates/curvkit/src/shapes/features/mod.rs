//! Ground-truth geometries with sharp features, for testing feature detection: the shapes a
//! process engineer meets (a trench, a box, a step, a rounded trench, a via), each with its
//! exact feature set, as a level set ([`Shape3`]: exact signed distance), a conforming triangle
//! mesh ([`FeatureShape::mesh`]) or a point cloud ([`FeatureShape::points`]), rotated by any
//! angle.
//!
//! # Local frame
//!
//! Every shape but the box is a patch of a surface lying mostly in the plane `z = 0` with the
//! material below it (`z < 0`, where φ < 0); `half_extent` L bounds the patch to local
//! `x, y ∈ [−L, L]` (the via: the disc `r ≤ L`). The trench, the step and the rounded trench are
//! a profile in (x, z) swept along y; the via is a profile in (r, z) revolved around z. The
//! level set is the unbounded surface (the patch only bounds the mesh and
//! [`Shape3::bounds`]), so the signed distance is the exact 2D distance to the profile. The box
//! is closed and centred at the origin, the material inside.
//!
//! | shape | features ([`FeatureShape::features`]) |
//! |---|---|
//! | trench, width w, depth d | convex rim edges `x = ±w/2, z = 0`; concave floor edges `x = ±w/2, z = −d` |
//! | box, half sizes (a, b, c) | 12 convex edges, 8 corners |
//! | step, height s | convex top edge `x = 0, z = s`; concave bottom edge `x = 0, z = 0` |
//! | rounded trench, fillet r | no sharp edge: 2 convex rim fillets and 2 concave floor fillets of radius r |
//! | via, radius ρ, depth d | convex rim circle `r = ρ, z = 0`; concave floor circle `r = ρ, z = −d` |
//!
//! A rotation about the origin ([`FeatureShape::rotated`]) maps the local frame to the world.

mod mesh;
mod profile;
#[cfg(test)]
mod tests;

use std::f64::consts::{FRAC_PI_2, PI};

use nalgebra::{Rotation3, Unit};

use super::{Shape3, require_positive, tangent_frame};
use crate::surface::mesh::TriMesh;
use crate::{Error, Quality, Result, Sample, Vec2, Vec3};
pub use mesh::MAX_MESH_VERTICES;
use profile::{Piece, Profile};

/// Which shape, with its parameters (world units, local frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FeatureKind {
    /// The plane `z = 0` with a rectangular trench `|x| < width/2`, floor at `z = −depth`,
    /// running along y.
    Trench {
        /// Width w of the trench.
        width: f64,
        /// Depth d of the trench.
        depth: f64,
        /// Half side L of the square patch.
        half_extent: f64,
    },
    /// The closed box `|x| ≤ a, |y| ≤ b, |z| ≤ c`, material inside.
    SharpBox {
        /// Half sizes (a, b, c).
        half_sizes: Vec3,
    },
    /// `z = 0` for `x < 0`, `z = height` for `x > 0`, a vertical wall at `x = 0`.
    Step {
        /// Height s of the step.
        height: f64,
        /// Half side L of the square patch.
        half_extent: f64,
    },
    /// The trench with its four edges rounded by fillets of radius r: convex quarter-cylinders
    /// at the rims, concave ones at the floor.
    RoundedTrench {
        /// Width w of the trench (between its walls).
        width: f64,
        /// Depth d of the trench.
        depth: f64,
        /// Fillet radius r (2r ≤ d, r ≤ w/2).
        fillet_radius: f64,
        /// Half side L of the square patch.
        half_extent: f64,
    },
    /// The plane `z = 0` with a cylindrical hole `r < radius` around the z axis, floor at
    /// `z = −depth`.
    Via {
        /// Radius ρ of the hole.
        radius: f64,
        /// Depth d of the hole.
        depth: f64,
        /// Radius L of the disc-shaped patch (and half side of its bounding square).
        half_extent: f64,
    },
}

/// One element of a shape's exact feature set, in world coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Feature {
    /// A sharp edge along the segment `start`–`end`; convex where the material's dihedral angle
    /// is below 180°.
    Edge {
        /// One end.
        start: Vec3,
        /// The other end.
        end: Vec3,
        /// True for a convex edge (the rim of a trench), false for a concave one (its floor).
        convex: bool,
    },
    /// A sharp edge along a full circle.
    Circle {
        /// Centre of the circle.
        center: Vec3,
        /// Unit normal of the circle's plane.
        axis: Vec3,
        /// Radius.
        radius: f64,
        /// True for a convex edge.
        convex: bool,
    },
    /// A corner where three sharp edges meet.
    Corner {
        /// The corner point.
        point: Vec3,
    },
    /// A quarter-cylinder fillet of `radius` around the axis segment `start`–`end` (the
    /// fillet's centre line): curvature `1/radius` across it, 0 along it.
    Fillet {
        /// One end of the axis.
        start: Vec3,
        /// The other end of the axis.
        end: Vec3,
        /// Fillet radius.
        radius: f64,
        /// True for a convex fillet (κ1 = +1/r), false for a concave one (κ2 = −1/r).
        convex: bool,
    },
}

/// A shape with an exact feature set, optionally rotated about the origin.
#[derive(Debug, Clone, PartialEq)]
pub struct FeatureShape {
    kind: FeatureKind,
    /// Local → world.
    rotation: Rotation3<f64>,
    /// The profile of the extrusions (x, z) and of the via (r, z); `None` for the box.
    profile: Option<Profile>,
}

fn parameter_error(name: &'static str, message: String) -> Error {
    Error::parameter(name, message)
}

impl FeatureShape {
    fn new(kind: FeatureKind) -> FeatureShape {
        FeatureShape {
            kind,
            rotation: Rotation3::identity(),
            profile: profile_of(&kind),
        }
    }

    /// The trench: the plane `z = 0` with a rectangular trench of `width` and `depth` along y,
    /// on the patch `|x|, |y| ≤ half_extent`. Errors on a size that is not positive and finite
    /// (within 1e±100) or a trench not narrower than the patch (`width/2 < half_extent`).
    pub fn trench(width: f64, depth: f64, half_extent: f64) -> Result<Self> {
        let width = require_positive("width", width)?;
        let depth = require_positive("depth", depth)?;
        let half_extent = require_positive("half_extent", half_extent)?;
        if width / 2.0 >= half_extent {
            return Err(parameter_error(
                "width",
                format!(
                    "must be less than 2·half_extent = {}, got {width}",
                    2.0 * half_extent
                ),
            ));
        }
        Ok(Self::new(FeatureKind::Trench {
            width,
            depth,
            half_extent,
        }))
    }

    /// The closed box `|x| ≤ a, |y| ≤ b, |z| ≤ c` for `half_sizes = (a, b, c)`, material inside.
    /// Errors on a half size that is not positive and finite.
    pub fn sharp_box(half_sizes: Vec3) -> Result<Self> {
        for h in half_sizes.iter() {
            require_positive("half_sizes", *h)?;
        }
        Ok(Self::new(FeatureKind::SharpBox { half_sizes }))
    }

    /// The step: `z = 0` for `x < 0`, `z = height` for `x > 0`, on `|x|, |y| ≤ half_extent`.
    /// Errors on a size that is not positive and finite.
    pub fn step(height: f64, half_extent: f64) -> Result<Self> {
        Ok(Self::new(FeatureKind::Step {
            height: require_positive("height", height)?,
            half_extent: require_positive("half_extent", half_extent)?,
        }))
    }

    /// The trench with each of its four edges rounded by a fillet of `fillet_radius`. Errors on
    /// a size that is not positive and finite, `2·fillet_radius > depth`,
    /// `fillet_radius > width/2`, or fillets reaching the patch border
    /// (`width/2 + fillet_radius ≥ half_extent`).
    pub fn rounded_trench(
        width: f64,
        depth: f64,
        fillet_radius: f64,
        half_extent: f64,
    ) -> Result<Self> {
        let width = require_positive("width", width)?;
        let depth = require_positive("depth", depth)?;
        let r = require_positive("fillet_radius", fillet_radius)?;
        let half_extent = require_positive("half_extent", half_extent)?;
        if 2.0 * r > depth {
            return Err(parameter_error(
                "fillet_radius",
                format!("must be at most depth/2 = {}, got {r}", depth / 2.0),
            ));
        }
        if r > width / 2.0 {
            return Err(parameter_error(
                "fillet_radius",
                format!("must be at most width/2 = {}, got {r}", width / 2.0),
            ));
        }
        if width / 2.0 + r >= half_extent {
            return Err(parameter_error(
                "half_extent",
                format!(
                    "must exceed width/2 + fillet_radius = {}, got {half_extent}",
                    width / 2.0 + r
                ),
            ));
        }
        Ok(Self::new(FeatureKind::RoundedTrench {
            width,
            depth,
            fillet_radius: r,
            half_extent,
        }))
    }

    /// The via: the plane `z = 0` with a cylindrical hole of `radius` and `depth` around the z
    /// axis, on the disc `r ≤ half_extent`. Errors on a size that is not positive and finite or
    /// `radius ≥ half_extent`.
    pub fn via(radius: f64, depth: f64, half_extent: f64) -> Result<Self> {
        let radius = require_positive("radius", radius)?;
        let depth = require_positive("depth", depth)?;
        let half_extent = require_positive("half_extent", half_extent)?;
        if radius >= half_extent {
            return Err(parameter_error(
                "radius",
                format!("must be less than half_extent = {half_extent}, got {radius}"),
            ));
        }
        Ok(Self::new(FeatureKind::Via {
            radius,
            depth,
            half_extent,
        }))
    }

    /// The shape rotated about `axis` (any finite non-zero vector) by `degrees` (right-handed),
    /// about the origin, after any earlier rotation. Errors on a zero or non-finite axis or a
    /// non-finite angle.
    pub fn rotated(self, axis: Vec3, degrees: f64) -> Result<Self> {
        if !axis.iter().all(|c| c.is_finite()) {
            return Err(parameter_error(
                "axis",
                format!("must be finite, got {:?}", axis.as_slice()),
            ));
        }
        // Scaled by its largest component first, so that neither overflow nor underflow of the
        // norm rejects a valid direction (as for the plane's normal).
        let largest = axis.amax();
        if largest == 0.0 {
            return Err(parameter_error(
                "axis",
                "must not be the zero vector".to_string(),
            ));
        }
        if !degrees.is_finite() {
            return Err(parameter_error(
                "degrees",
                format!("must be finite, got {degrees}"),
            ));
        }
        let axis = Unit::new_normalize(axis / largest);
        let rotation = Rotation3::from_axis_angle(&axis, degrees.to_radians()) * self.rotation;
        Ok(FeatureShape { rotation, ..self })
    }

    /// The shape and its parameters.
    pub fn kind(&self) -> &FeatureKind {
        &self.kind
    }

    /// The rotation from the local frame to the world.
    pub fn rotation(&self) -> &Rotation3<f64> {
        &self.rotation
    }

    /// A world point in the shape's local frame.
    pub fn to_local(&self, p: Vec3) -> Vec3 {
        self.rotation.inverse_transform_vector(&p)
    }

    /// A local point in the world frame.
    pub fn to_world(&self, p: Vec3) -> Vec3 {
        self.rotation * p
    }

    /// The fillet radius of the rounded trench, `None` for the other shapes.
    pub fn fillet_radius(&self) -> Option<f64> {
        match self.kind {
            FeatureKind::RoundedTrench { fillet_radius, .. } => Some(fillet_radius),
            _ => None,
        }
    }

    /// The exact signed distance (negative in the material), world frame.
    pub fn signed_distance(&self, p: Vec3) -> f64 {
        self.local_signed_distance(self.to_local(p))
    }

    /// The exact distance from `p` (world frame) to the feature set: the nearest sharp edge or
    /// corner (the edge lines of the extrusions taken unbounded along y, like the level set),
    /// or for the rounded trench the nearest fillet surface (0 on a fillet).
    pub fn feature_distance(&self, p: Vec3) -> f64 {
        let p = self.to_local(p);
        let corners = |q: Vec2, points: &[Vec2]| {
            points
                .iter()
                .map(|c| (q - c).norm())
                .fold(f64::INFINITY, f64::min)
        };
        match self.kind {
            FeatureKind::Trench { width, depth, .. } => {
                let h = width / 2.0;
                corners(
                    Vec2::new(p.x.abs(), p.z),
                    &[Vec2::new(h, 0.0), Vec2::new(h, -depth)],
                )
            }
            FeatureKind::Step { height, .. } => corners(
                Vec2::new(p.x, p.z),
                &[Vec2::zeros(), Vec2::new(0.0, height)],
            ),
            FeatureKind::Via { radius, depth, .. } => corners(
                Vec2::new(p.x.hypot(p.y), p.z),
                &[Vec2::new(radius, 0.0), Vec2::new(radius, -depth)],
            ),
            FeatureKind::RoundedTrench { .. } => {
                let q = Vec2::new(p.x, p.z);
                self.profile
                    .iter()
                    .flat_map(|profile| profile.pieces.iter())
                    .filter(|piece| matches!(piece, Piece::Arc { .. }))
                    .map(|piece| (q - piece.closest(q, false, false).0).norm())
                    .fold(f64::INFINITY, f64::min)
            }
            FeatureKind::SharpBox { half_sizes: h } => {
                let q = p.abs() - h;
                (0..3)
                    .map(|axis| {
                        let mut e = q;
                        e[axis] = e[axis].max(0.0);
                        e.norm()
                    })
                    .fold(f64::INFINITY, f64::min)
            }
        }
    }

    /// The exact feature set in world coordinates: edges of the extrusions span the patch
    /// (`|y| ≤ half_extent`); the rounded trench has fillets and no sharp edge.
    pub fn features(&self) -> Vec<Feature> {
        let world = |p: Vec3| self.to_world(p);
        let line = |x: f64, z: f64, l: f64, convex: bool| Feature::Edge {
            start: world(Vec3::new(x, -l, z)),
            end: world(Vec3::new(x, l, z)),
            convex,
        };
        match self.kind {
            FeatureKind::Trench {
                width,
                depth,
                half_extent: l,
            } => {
                let h = width / 2.0;
                vec![
                    line(-h, 0.0, l, true),
                    line(h, 0.0, l, true),
                    line(-h, -depth, l, false),
                    line(h, -depth, l, false),
                ]
            }
            FeatureKind::Step {
                height,
                half_extent: l,
            } => vec![line(0.0, height, l, true), line(0.0, 0.0, l, false)],
            FeatureKind::Via { radius, depth, .. } => {
                let circle = |z: f64, convex: bool| Feature::Circle {
                    center: world(Vec3::new(0.0, 0.0, z)),
                    axis: world(Vec3::z()),
                    radius,
                    convex,
                };
                vec![circle(0.0, true), circle(-depth, false)]
            }
            FeatureKind::RoundedTrench {
                width,
                depth,
                fillet_radius: r,
                half_extent: l,
            } => {
                let h = width / 2.0;
                let fillet = |x: f64, z: f64, convex: bool| Feature::Fillet {
                    start: world(Vec3::new(x, -l, z)),
                    end: world(Vec3::new(x, l, z)),
                    radius: r,
                    convex,
                };
                vec![
                    fillet(-(h + r), -r, true),
                    fillet(h + r, -r, true),
                    fillet(-(h - r), -depth + r, false),
                    fillet(h - r, -depth + r, false),
                ]
            }
            FeatureKind::SharpBox { half_sizes: h } => {
                let mut features = Vec::with_capacity(20);
                for axis in 0..3 {
                    let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
                    for (su, sv) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                        let mut start = Vec3::zeros();
                        start[u] = su * h[u];
                        start[v] = sv * h[v];
                        let mut end = start;
                        start[axis] = -h[axis];
                        end[axis] = h[axis];
                        features.push(Feature::Edge {
                            start: world(start),
                            end: world(end),
                            convex: true,
                        });
                    }
                }
                for corner in 0..8 {
                    let sign = |bit: usize| if corner >> bit & 1 == 1 { 1.0 } else { -1.0 };
                    let point = Vec3::new(sign(0) * h.x, sign(1) * h.y, sign(2) * h.z);
                    features.push(Feature::Corner {
                        point: world(point),
                    });
                }
                features
            }
        }
    }

    /// A conforming triangle mesh of the patch (the box: the closed box) with vertices exactly
    /// on every sharp edge and corner and edges of about `spacing`: each profile piece split
    /// into `ceil(length / spacing)` equal parts (a piece shorter than `spacing` is one part),
    /// the extrusions `ceil(2·half_extent / spacing)` parts along y; the via a vertex at the
    /// floor centre and rings at the profile vertices with `max(3, ceil(2πr / spacing))`
    /// vertices, consecutive rings zipped; the box an n×m grid per face, welded. Faces are
    /// counter-clockwise seen from outside (normals away from the material); the rotation is
    /// applied.
    ///
    /// Errors: `spacing` not positive and finite, or more than [`MAX_MESH_VERTICES`] vertices.
    pub fn mesh(&self, spacing: f64) -> Result<TriMesh> {
        let (positions, triangles) = self.local_mesh(spacing)?;
        let positions = positions.into_iter().map(|p| self.to_world(p)).collect();
        TriMesh::new(positions, triangles)
    }

    /// A point cloud on the surface at about `spacing` apart: the vertices of
    /// [`FeatureShape::mesh`] (the same errors).
    pub fn points(&self, spacing: f64) -> Result<Vec<Vec3>> {
        let (positions, _) = self.local_mesh(spacing)?;
        Ok(positions.into_iter().map(|p| self.to_world(p)).collect())
    }

    fn local_mesh(&self, spacing: f64) -> Result<mesh::Parts> {
        let spacing = require_positive("spacing", spacing)?;
        match (&self.kind, &self.profile) {
            (FeatureKind::SharpBox { half_sizes }, _) => mesh::sharp_box(*half_sizes, spacing),
            (FeatureKind::Via { .. }, Some(profile)) => mesh::revolution(profile, spacing),
            (
                FeatureKind::Trench { half_extent, .. }
                | FeatureKind::Step { half_extent, .. }
                | FeatureKind::RoundedTrench { half_extent, .. },
                Some(profile),
            ) => mesh::extrusion(profile, *half_extent, spacing),
            _ => Err(Error::InvalidInput(
                "feature shape without its profile".to_string(),
            )),
        }
    }

    /// The profile coordinates of a local point: (x, z) for the extrusions, (r, z) for the via.
    fn profile_point(&self, p: Vec3) -> Vec2 {
        match self.kind {
            FeatureKind::Via { .. } => Vec2::new(p.x.hypot(p.y), p.z),
            _ => Vec2::new(p.x, p.z),
        }
    }

    /// True when the local point is in the material (off the surface).
    fn inside(&self, p: Vec3) -> bool {
        match self.kind {
            FeatureKind::Trench { width, depth, .. } => {
                inside_trench(p.x.abs(), p.z, width / 2.0, depth)
            }
            FeatureKind::Via { radius, depth, .. } => {
                inside_trench(p.x.hypot(p.y), p.z, radius, depth)
            }
            FeatureKind::Step { height, .. } => {
                if p.x < 0.0 {
                    p.z < 0.0
                } else {
                    p.z < height
                }
            }
            FeatureKind::RoundedTrench {
                width,
                depth,
                fillet_radius: r,
                ..
            } => {
                let (u, z, h) = (p.x.abs(), p.z, width / 2.0);
                if z >= 0.0 {
                    false
                } else if u >= h {
                    // Below the top, beside the trench: material but for the rim fillet's
                    // rounded-off corner.
                    u >= h + r || z <= -r || (Vec2::new(u - h - r, z + r)).norm() <= r
                } else if z <= -depth {
                    true
                } else {
                    // Above the floor: void but for the floor fillet's filled-in corner.
                    u > h - r && z < -depth + r && (Vec2::new(u - h + r, z + depth - r)).norm() > r
                }
            }
            FeatureKind::SharpBox { half_sizes: h } => (p.abs() - h).max() < 0.0,
        }
    }

    fn local_signed_distance(&self, p: Vec3) -> f64 {
        let distance = match (&self.kind, &self.profile) {
            (FeatureKind::SharpBox { half_sizes: h }, _) => {
                let q = p.abs() - h;
                return q.map(|c| c.max(0.0)).norm() + q.max().min(0.0);
            }
            (_, Some(profile)) => profile.nearest(self.profile_point(p)).distance,
            (_, None) => f64::NAN,
        };
        if self.inside(p) { -distance } else { distance }
    }

    fn local_closest_point(&self, p: Vec3) -> Vec3 {
        match (&self.kind, &self.profile) {
            (FeatureKind::SharpBox { half_sizes: h }, _) => {
                let q = p.abs() - h;
                if q.max() > 0.0 {
                    p.zip_map(h, |c, s| c.clamp(-s, s))
                } else {
                    let axis = q.imax();
                    let mut c = p;
                    c[axis] = if p[axis] < 0.0 { -h[axis] } else { h[axis] };
                    c
                }
            }
            (FeatureKind::Via { .. }, Some(profile)) => {
                let q = profile.nearest(self.profile_point(p)).point;
                radial_point(p, q)
            }
            (_, Some(profile)) => {
                let q = profile.nearest(self.profile_point(p)).point;
                Vec3::new(q.x, p.y, q.y)
            }
            (_, None) => p,
        }
    }

    /// Exact geometry at the local surface point `q` (on a sharp edge: that of one of the
    /// faces meeting there).
    fn local_curvature(&self, q: Vec3) -> Sample {
        match (&self.kind, &self.profile) {
            (FeatureKind::SharpBox { half_sizes: h }, _) => {
                let gap = (q.abs() - h).map(f64::abs);
                let axis = gap.imin();
                let mut normal = Vec3::zeros();
                normal[axis] = if q[axis] < 0.0 { -1.0 } else { 1.0 };
                principal(
                    q,
                    normal,
                    (0.0, tangent_frame(normal).0),
                    (0.0, Vec3::zeros()),
                )
            }
            (FeatureKind::Via { .. }, Some(profile)) => {
                let rz = self.profile_point(q);
                let nearest = profile.nearest(rz);
                let kappa = profile.pieces[nearest.piece].curvature();
                let (n, t) = (
                    nearest.normal,
                    Vec2::new(nearest.normal.y, -nearest.normal.x),
                );
                let radial = radial_direction(q);
                let normal = radial * n.x + Vec3::z() * n.y;
                let along = radial * t.x + Vec3::z() * t.y;
                // The azimuthal normal curvature of a surface of revolution: n_r / r.
                let around = if rz.x > 0.0 { n.x / rz.x } else { kappa };
                principal(
                    q,
                    normal,
                    (kappa, along),
                    (around, Vec3::z().cross(&radial)),
                )
            }
            (_, Some(profile)) => {
                let nearest = profile.nearest(self.profile_point(q));
                let kappa = profile.pieces[nearest.piece].curvature();
                let (n, t) = (
                    nearest.normal,
                    Vec2::new(nearest.normal.y, -nearest.normal.x),
                );
                let normal = Vec3::new(n.x, 0.0, n.y);
                principal(
                    q,
                    normal,
                    (kappa, Vec3::new(t.x, 0.0, t.y)),
                    (0.0, Vec3::y()),
                )
            }
            (_, None) => principal(q, Vec3::z(), (0.0, Vec3::x()), (0.0, Vec3::y())),
        }
    }
}

/// The local point at profile coordinates `q = (r, z)` in the half-plane of `p` around z.
fn radial_point(p: Vec3, q: Vec2) -> Vec3 {
    let radial = radial_direction(p);
    Vec3::new(radial.x * q.x, radial.y * q.x, q.y)
}

/// The unit radial direction of `p` around z (x̂ on the axis).
fn radial_direction(p: Vec3) -> Vec3 {
    let r = p.x.hypot(p.y);
    if r > 0.0 {
        Vec3::new(p.x / r, p.y / r, 0.0)
    } else {
        Vec3::x()
    }
}

/// In the material of a trench (or via) of half width `h` and `depth`, at lateral distance `u`
/// from its centre and height `z`.
fn inside_trench(u: f64, z: f64, h: f64, depth: f64) -> bool {
    z < 0.0 && !(u < h && z > -depth)
}

/// The [`Sample`] with principal curvatures `a.0`, `b.0` along the tangent directions `a.1`,
/// `b.1` (sorted so that κ1 ≥ κ2, `d2 = n × d1`).
fn principal(position: Vec3, normal: Vec3, a: (f64, Vec3), b: (f64, Vec3)) -> Sample {
    let ((k1, d1), (k2, _)) = if a.0 >= b.0 { (a, b) } else { (b, a) };
    Sample {
        position,
        normal,
        mean: 0.5 * (k1 + k2),
        gaussian: k1 * k2,
        k1,
        k2,
        d1,
        d2: normal.cross(&d1),
        quality: Quality::GOOD,
    }
}

/// The profile of an extruded or revolved shape, `None` for the box.
fn profile_of(kind: &FeatureKind) -> Option<Profile> {
    let segment = |ax: f64, az: f64, bx: f64, bz: f64| Piece::Segment {
        a: Vec2::new(ax, az),
        b: Vec2::new(bx, bz),
    };
    // A half profile from the axis x = 0 outwards, mirrored to the full one.
    let symmetric = |half: Vec<Piece>| {
        let mut pieces: Vec<Piece> = half.iter().rev().map(Piece::mirrored).collect();
        pieces.extend(half);
        Profile::new(pieces, true, true)
    };
    match *kind {
        FeatureKind::SharpBox { .. } => None,
        FeatureKind::Trench {
            width,
            depth,
            half_extent: l,
        } => {
            let h = width / 2.0;
            Some(symmetric(vec![
                segment(0.0, -depth, h, -depth),
                segment(h, -depth, h, 0.0),
                segment(h, 0.0, l, 0.0),
            ]))
        }
        FeatureKind::Via {
            radius,
            depth,
            half_extent: l,
        } => Some(Profile::new(
            vec![
                segment(0.0, -depth, radius, -depth),
                segment(radius, -depth, radius, 0.0),
                segment(radius, 0.0, l, 0.0),
            ],
            false,
            true,
        )),
        FeatureKind::Step {
            height,
            half_extent: l,
        } => Some(Profile::new(
            vec![
                segment(-l, 0.0, 0.0, 0.0),
                segment(0.0, 0.0, 0.0, height),
                segment(0.0, height, l, height),
            ],
            true,
            true,
        )),
        FeatureKind::RoundedTrench {
            width,
            depth,
            fillet_radius: r,
            half_extent: l,
        } => {
            let h = width / 2.0;
            Some(symmetric(vec![
                segment(0.0, -depth, h - r, -depth),
                // Concave floor fillet, counter-clockwise from the floor up to the wall.
                Piece::arc(
                    Vec2::new(h - r, -depth + r),
                    r,
                    -FRAC_PI_2,
                    FRAC_PI_2,
                    Vec2::new(h - r, -depth),
                    Vec2::new(h, -depth + r),
                ),
                segment(h, -depth + r, h, -r),
                // Convex rim fillet, clockwise from the wall over to the top.
                Piece::arc(
                    Vec2::new(h + r, -r),
                    r,
                    PI,
                    -FRAC_PI_2,
                    Vec2::new(h, -r),
                    Vec2::new(h + r, 0.0),
                ),
                segment(h + r, 0.0, l, 0.0),
            ]))
        }
    }
}

impl Shape3 for FeatureShape {
    fn name(&self) -> &'static str {
        match self.kind {
            FeatureKind::Trench { .. } => "trench",
            FeatureKind::SharpBox { .. } => "box",
            FeatureKind::Step { .. } => "step",
            FeatureKind::RoundedTrench { .. } => "rounded-trench",
            FeatureKind::Via { .. } => "via",
        }
    }
    /// The exact signed distance.
    fn implicit(&self, p: Vec3) -> f64 {
        FeatureShape::signed_distance(self, p)
    }
    fn signed_distance(&self, p: Vec3) -> f64 {
        FeatureShape::signed_distance(self, p)
    }
    fn closest_point(&self, p: Vec3) -> Vec3 {
        self.to_world(self.local_closest_point(self.to_local(p)))
    }
    /// Exact geometry: 0 on the planes, `±1/r` across the fillets (κ1 = +1/r convex, κ2 = −1/r
    /// concave), `−1/ρ` around the via's wall (concave seen from outside, H = −1/(2ρ)). On a
    /// sharp edge or corner the geometry of one of the faces meeting there.
    fn curvature_at(&self, q: Vec3) -> Sample {
        let local = self.local_curvature(self.to_local(q));
        Sample {
            position: q,
            normal: self.to_world(local.normal),
            d1: self.to_world(local.d1),
            d2: self.to_world(local.d2),
            ..local
        }
    }
    /// The world bounding box of the rotated patch (the box: of the box).
    fn bounds(&self) -> (Vec3, Vec3) {
        let (lo, hi) = match self.kind {
            FeatureKind::SharpBox { half_sizes } => (-half_sizes, half_sizes),
            FeatureKind::Trench {
                depth,
                half_extent: l,
                ..
            }
            | FeatureKind::RoundedTrench {
                depth,
                half_extent: l,
                ..
            }
            | FeatureKind::Via {
                depth,
                half_extent: l,
                ..
            } => (Vec3::new(-l, -l, -depth), Vec3::new(l, l, 0.0)),
            FeatureKind::Step {
                height,
                half_extent: l,
            } => (Vec3::new(-l, -l, 0.0), Vec3::new(l, l, height)),
        };
        let mut min = Vec3::repeat(f64::INFINITY);
        let mut max = Vec3::repeat(f64::NEG_INFINITY);
        for corner in 0..8 {
            let pick = |bit: usize, a: usize| if corner >> bit & 1 == 1 { hi[a] } else { lo[a] };
            let p = self.to_world(Vec3::new(pick(0, 0), pick(1, 1), pick(2, 2)));
            min = min.inf(&p);
            max = max.sup(&p);
        }
        (min, max)
    }
}
