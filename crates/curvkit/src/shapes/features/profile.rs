//! Planar profiles made of line segments and circular arcs: the cross-sections that the
//! extruded shapes (trench, step, rounded trench) sweep along local y and the via revolves
//! around local z.
//!
//! A profile is a chain traversed in the direction of increasing abscissa (x, or r for a
//! revolution), with the material on its right: the outward normal of a piece with unit tangent
//! `(tx, tz)` is its left normal `(−tz, tx)`.

use crate::Vec2;

/// One piece of a profile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Piece {
    /// The segment from `a` to `b`.
    Segment { a: Vec2, b: Vec2 },
    /// The arc of `radius` around `center` from angle `start` through `start + sweep` (radians,
    /// |sweep| ≤ π), from `a` to `b` (its end points, stored exactly). `sweep < 0` (clockwise) is convex with the material on
    /// the right, `sweep > 0` concave.
    Arc {
        center: Vec2,
        radius: f64,
        start: f64,
        sweep: f64,
        a: Vec2,
        b: Vec2,
    },
}

impl Piece {
    /// The arc from angle `start` through `start + sweep`, whose end points are given exactly
    /// (they must lie on the circle at those angles: the constructors know them in closed
    /// form, and neighbouring pieces must share them bit for bit).
    pub fn arc(center: Vec2, radius: f64, start: f64, sweep: f64, a: Vec2, b: Vec2) -> Piece {
        Piece::Arc {
            center,
            radius,
            start,
            sweep,
            a,
            b,
        }
    }

    /// Start point.
    pub fn a(&self) -> Vec2 {
        match *self {
            Piece::Segment { a, .. } | Piece::Arc { a, .. } => a,
        }
    }

    /// End point.
    pub fn b(&self) -> Vec2 {
        match *self {
            Piece::Segment { b, .. } | Piece::Arc { b, .. } => b,
        }
    }

    /// Arc length.
    pub fn length(&self) -> f64 {
        match *self {
            Piece::Segment { a, b } => (b - a).norm(),
            Piece::Arc { radius, sweep, .. } => radius * sweep.abs(),
        }
    }

    /// Signed curvature of the profile: `+1/r` on a convex arc, `−1/r` on a concave one, 0 on
    /// a segment.
    pub fn curvature(&self) -> f64 {
        match *self {
            Piece::Segment { .. } => 0.0,
            Piece::Arc { radius, sweep, .. } => -sweep.signum() / radius,
        }
    }

    /// The piece mirrored `x → −x` and traversed the other way, so that a chain mirrored piece
    /// by piece (in reverse order) still runs towards increasing x with the material on its
    /// right.
    pub fn mirrored(&self) -> Piece {
        let m = |p: Vec2| Vec2::new(-p.x, p.y);
        match *self {
            Piece::Segment { a, b } => Piece::Segment { a: m(b), b: m(a) },
            Piece::Arc {
                center,
                radius,
                start,
                sweep,
                a,
                b,
            } => Piece::Arc {
                center: m(center),
                radius,
                // The mirror maps angle θ to π − θ; reversing puts the old end first.
                start: std::f64::consts::PI - (start + sweep),
                sweep,
                a: m(b),
                b: m(a),
            },
        }
    }

    /// The point at fraction `t ∈ [0, 1]` of the arc length; exactly `a` at 0 and `b` at 1.
    pub fn point_at(&self, t: f64) -> Vec2 {
        if t <= 0.0 {
            return self.a();
        }
        if t >= 1.0 {
            return self.b();
        }
        match *self {
            Piece::Segment { a, b } => a + (b - a) * t,
            Piece::Arc {
                center,
                radius,
                start,
                sweep,
                ..
            } => {
                let angle = start + sweep * t;
                center + Vec2::new(angle.cos(), angle.sin()) * radius
            }
        }
    }

    /// Closest point of the piece to `p` and its outward unit normal there. `open_start` and
    /// `open_end` extend a segment to a ray beyond that end (the profile's unbounded ends).
    pub fn closest(&self, p: Vec2, open_start: bool, open_end: bool) -> (Vec2, Vec2) {
        match *self {
            Piece::Segment { a, b } => {
                let ab = b - a;
                let tangent = ab / ab.norm();
                let mut t = (p - a).dot(&ab) / ab.norm_squared();
                if !open_start {
                    t = t.max(0.0);
                }
                if !open_end {
                    t = t.min(1.0);
                }
                let q = if t == 0.0 {
                    a
                } else if t == 1.0 {
                    b
                } else {
                    a + ab * t
                };
                (q, left_normal(tangent))
            }
            Piece::Arc {
                center,
                radius,
                start,
                sweep,
                a,
                b,
            } => {
                let offset = p - center;
                let angle = offset.y.atan2(offset.x);
                let rel = wrap_angle(angle - start);
                let fraction = rel / sweep;
                let q = if offset.norm_squared() > 0.0 && (0.0..=1.0).contains(&fraction) {
                    center + offset * (radius / offset.norm())
                } else if offset.norm_squared() == 0.0 || (p - a).norm() <= (p - b).norm() {
                    a
                } else {
                    b
                };
                let radial = (q - center) / radius;
                // Convex (clockwise) arcs point away from the centre, concave ones towards it.
                let normal = if sweep < 0.0 { radial } else { -radial };
                (q, normal)
            }
        }
    }
}

/// The left normal `(−tz, tx)` of a unit tangent: the outward normal of the profile.
pub fn left_normal(t: Vec2) -> Vec2 {
    Vec2::new(-t.y, t.x)
}

/// `angle` brought into `[−π, π)`.
fn wrap_angle(angle: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let a = (angle + PI).rem_euclid(TAU) - PI;
    if a >= PI { a - TAU } else { a }
}

/// A chain of pieces with optionally unbounded ends.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Profile {
    pub pieces: Vec<Piece>,
    /// The first piece (a segment) continues beyond its start as a ray.
    pub open_start: bool,
    /// The last piece (a segment) continues beyond its end as a ray.
    pub open_end: bool,
}

/// What [`Profile::nearest`] found.
#[derive(Debug, Clone, Copy)]
pub(super) struct Nearest {
    /// Index of the piece.
    pub piece: usize,
    /// The closest profile point.
    pub point: Vec2,
    /// Outward unit normal of that piece at the point.
    pub normal: Vec2,
    /// Distance from the query point.
    pub distance: f64,
}

impl Profile {
    /// A profile from pieces, dropping those of zero length and merging consecutive collinear
    /// segments (the two halves of a mirrored floor).
    pub fn new(pieces: Vec<Piece>, open_start: bool, open_end: bool) -> Profile {
        let mut kept: Vec<Piece> = Vec::with_capacity(pieces.len());
        for piece in pieces.into_iter().filter(|p| p.length() > 0.0) {
            if let (Some(Piece::Segment { a, b }), Piece::Segment { a: c, b: d }) =
                (kept.last().copied(), piece)
            {
                let (u, v) = (b - a, d - c);
                if b == c && u.perp(&v) == 0.0 && u.dot(&v) > 0.0 {
                    kept.pop();
                    kept.push(Piece::Segment { a, b: d });
                    continue;
                }
            }
            kept.push(piece);
        }
        Profile {
            pieces: kept,
            open_start,
            open_end,
        }
    }

    /// The piece and point of the profile nearest to `p` (the first piece on ties).
    pub fn nearest(&self, p: Vec2) -> Nearest {
        let last = self.pieces.len() - 1;
        let mut best = Nearest {
            piece: 0,
            point: p,
            normal: Vec2::y(),
            distance: f64::INFINITY,
        };
        for (i, piece) in self.pieces.iter().enumerate() {
            let open_start = self.open_start && i == 0;
            let open_end = self.open_end && i == last;
            let (q, normal) = piece.closest(p, open_start, open_end);
            let distance = (p - q).norm();
            if distance < best.distance {
                best = Nearest {
                    piece: i,
                    point: q,
                    normal,
                    distance,
                };
            }
        }
        best
    }

    /// The profile's vertices at about `spacing` apart: each piece split into
    /// `ceil(length / spacing)` parts of equal arc length, piece end points exact (and shared
    /// by the neighbouring pieces).
    pub fn tessellate(&self, spacing: f64) -> Vec<Vec2> {
        let mut points = vec![self.pieces[0].a()];
        for piece in &self.pieces {
            let n = segments(piece.length(), spacing);
            for k in 1..=n {
                points.push(piece.point_at(k as f64 / n as f64));
            }
        }
        points
    }

    /// How many points [`Profile::tessellate`] gives, as f64 (it may be huge).
    pub fn tessellated_count(&self, spacing: f64) -> f64 {
        1.0 + self
            .pieces
            .iter()
            .map(|p| (p.length() / spacing).ceil().max(1.0))
            .sum::<f64>()
    }
}

/// `ceil(length / spacing)`, at least 1, for a length already checked to give a small count.
pub(super) fn segments(length: f64, spacing: f64) -> usize {
    (length / spacing).ceil().max(1.0) as usize
}
