//! Finite-difference stencils and operators on a gathered block (NaN = no value), in the spirit
//! of OpenVDB's `math/Stencils.h` and `math/Operators.h`: the 7-point (5-point in 2D) star with
//! central first and second differences (eqs. 3.19–3.20), the 19-point (9-point) plane stencil
//! with the mixed second differences (eq. 3.21), forward/backward differences and the normal at
//! the half-points (eqs. 3.25–3.26), and the curvature stencil of the three level-set formulas
//! (chapter §3.4), which returns the field's [`Sample`]. Whole-grid algorithms (the curvature
//! driver, redistancing) gather blocks and call these per point.
//!
//! Every operator is written once for `D` = 2 and 3; arrays are padded to three axes, the axes at
//! and beyond `D` holding zero and never read.

use super::{LevelSetMethod, Setup, finish_curve, finish_surface};
use crate::surface::level_set::{Block, STRIDE};
use crate::{Quality, Sample, Vec3};

/// The axis pairs of the mixed second derivatives: xy, xz, yz (xy only in 2D).
pub(crate) const PAIRS: [(usize, usize); 3] = [(0, 1), (0, 2), (1, 2)];

/// Number of axis pairs in `D` dimensions.
const fn pairs(d: usize) -> usize {
    if d == 3 { 3 } else { 1 }
}

/// The star stencil: the centre and its neighbours ±1 along each axis.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Star {
    /// φ at the centre.
    pub centre: f64,
    /// φ at +1 along each axis.
    pub plus: [f64; 3],
    /// φ at −1 along each axis.
    pub minus: [f64; 3],
}

impl Star {
    /// The star around block index `c`.
    #[inline(always)]
    pub fn read<const D: usize>(b: &Block, c: usize) -> Star {
        let mut star = Star {
            centre: b[c],
            plus: [0.0; 3],
            minus: [0.0; 3],
        };
        for a in 0..D {
            star.plus[a] = b[c + STRIDE[a]];
            star.minus[a] = b[c - STRIDE[a]];
        }
        star
    }

    /// Whether every neighbour holds a value.
    #[inline(always)]
    pub fn is_complete<const D: usize>(&self) -> bool {
        let mut sum = self.plus[0] + self.minus[0];
        for a in 1..D {
            sum = sum + self.plus[a] + self.minus[a];
        }
        sum.is_finite()
    }

    /// Central differences ∂φ/∂xₐ, `i2h` = 1/(2Δx) (eq. 3.19).
    #[inline(always)]
    pub fn gradient<const D: usize>(&self, i2h: f64) -> [f64; 3] {
        let mut g = [0.0; 3];
        for (a, g) in g.iter_mut().enumerate().take(D) {
            *g = (self.plus[a] - self.minus[a]) * i2h;
        }
        g
    }

    /// Central second differences ∂²φ/∂xₐ², `ih2` = 1/Δx² (eq. 3.20).
    #[inline(always)]
    pub fn second<const D: usize>(&self, ih2: f64) -> [f64; 3] {
        let mut d = [0.0; 3];
        for (a, d) in d.iter_mut().enumerate().take(D) {
            *d = (self.plus[a] - 2.0 * self.centre + self.minus[a]) * ih2;
        }
        d
    }

    /// Forward difference along axis `a`, `ih` = 1/Δx (eq. 3.25).
    #[inline(always)]
    pub fn forward(&self, a: usize, ih: f64) -> f64 {
        (self.plus[a] - self.centre) * ih
    }

    /// Backward difference along axis `a`, `ih` = 1/Δx (eq. 3.26).
    #[inline(always)]
    pub fn backward(&self, a: usize, ih: f64) -> f64 {
        (self.centre - self.minus[a]) * ih
    }
}

/// |g|² of a padded gradient.
#[inline(always)]
pub(crate) fn norm_squared<const D: usize>(g: &[f64; 3]) -> f64 {
    let mut s = g[0] * g[0];
    for v in &g[1..D] {
        s += v * v;
    }
    s
}

/// The diagonal neighbours of the plane stencil: for each axis pair `(a, t)` of [`PAIRS`], φ at
/// (+a +t, +a −t, −a +t, −a −t).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Plane {
    /// Per axis pair, the four diagonal values.
    pub diagonals: [[f64; 4]; 3],
}

impl Plane {
    /// The diagonals around block index `c`.
    #[inline(always)]
    pub fn read<const D: usize>(b: &Block, c: usize) -> Plane {
        let mut diagonals = [[0.0; 4]; 3];
        for (p, d) in diagonals.iter_mut().enumerate().take(pairs(D)) {
            let (sa, st) = (STRIDE[PAIRS[p].0], STRIDE[PAIRS[p].1]);
            *d = [
                b[c + sa + st],
                b[c + sa - st],
                b[c - sa + st],
                b[c - sa - st],
            ];
        }
        Plane { diagonals }
    }

    /// Whether every diagonal holds a value.
    #[inline(always)]
    pub fn is_complete<const D: usize>(&self) -> bool {
        let mut sum = 0.0;
        for (p, [pp, pm, mp, mm]) in self.diagonals.iter().enumerate().take(pairs(D)) {
            sum = if p == 0 { pp + pm } else { sum + pp + pm } + mp + mm;
        }
        sum.is_finite()
    }

    /// Mixed second differences ∂²φ/∂xₐ∂xₜ for the pairs xy, xz, yz, `i4h2` = 1/(4Δx²)
    /// (eq. 3.21).
    #[inline(always)]
    pub fn mixed<const D: usize>(&self, i4h2: f64) -> [f64; 3] {
        let mut m = [0.0; 3];
        for (p, [pp, pm, mp, mm]) in self.diagonals.iter().enumerate().take(pairs(D)) {
            m[p] = (pp - mp - pm + mm) * i4h2;
        }
        m
    }
}

/// The Hessian of φ from the star and plane stencils: diagonal and mixed (xy, xz, yz) entries.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Hessian {
    pub diagonal: [f64; 3],
    pub mixed: [f64; 3],
}

impl Hessian {
    /// Central-difference Hessian, `ih2` = 1/Δx².
    #[inline(always)]
    pub fn of<const D: usize>(star: &Star, plane: &Plane, ih2: f64) -> Hessian {
        Hessian {
            diagonal: star.second::<D>(ih2),
            mixed: plane.mixed::<D>(0.25 * ih2),
        }
    }
}

/// The normal component along axis `a` at the half-point on side `forward` of block index `c`
/// (eqs. 3.24–3.27): the one-sided difference along `a` over the length of the gradient whose
/// tangential components average the central differences at the centre and at the neighbour;
/// `None` where that gradient is below `min_gradient`.
#[inline(always)]
fn half_point_normal<const D: usize>(
    b: &Block,
    c: usize,
    star: &Star,
    g: &[f64; 3],
    a: usize,
    forward: bool,
    setup: &Setup,
) -> Option<f64> {
    let (along, n) = if forward {
        (star.forward(a, setup.ih), c + STRIDE[a])
    } else {
        (star.backward(a, setup.ih), c - STRIDE[a])
    };
    let mut tangential = [0.0; 2];
    for (k, t) in (0..D).filter(|&t| t != a).enumerate() {
        tangential[k] = 0.5 * (g[t] + (b[n + STRIDE[t]] - b[n - STRIDE[t]]) * setup.i2h);
    }
    let norm = if D == 2 {
        along.hypot(tangential[0])
    } else {
        (along * along + tangential[0] * tangential[0] + tangential[1] * tangential[1]).sqrt()
    };
    (norm >= setup.min_gradient && norm > 0.0).then(|| along / norm)
}

/// Curvature stencil at block index `c` of grid point `at` (see the module docs of
/// [`super`] for the methods, projection and flags).
#[inline]
pub(crate) fn evaluate<const D: usize>(b: &Block, c: usize, setup: &Setup, at: Vec3) -> Sample {
    let invalid = |quality, normal, displacement: Vec3| Sample {
        position: at + displacement,
        normal,
        quality,
        ..Sample::default()
    };
    let star = Star::read::<D>(b, c);
    if !star.is_complete::<D>() {
        return invalid(Quality::INCOMPLETE_STENCIL, Vec3::zeros(), Vec3::zeros());
    }
    let v = star.centre;
    let g = star.gradient::<D>(setup.i2h);
    let g2 = norm_squared::<D>(&g);
    let gn = g2.sqrt();
    if !(gn >= setup.min_gradient && gn > 0.0) {
        return invalid(Quality::SMALL_GRADIENT, Vec3::zeros(), Vec3::zeros());
    }
    let grad = Vec3::from(g);
    let (normal, displacement) = if D == 3 {
        let inv_g = 1.0 / gn;
        (grad * inv_g, grad * (-v * (inv_g * inv_g)))
    } else {
        (Vec3::new(g[0] / gn, g[1] / gn, 0.0), grad * (-v / g2))
    };
    let plane = Plane::read::<D>(b, c);
    if !plane.is_complete::<D>() {
        return invalid(Quality::INCOMPLETE_STENCIL, normal, displacement);
    }
    let hess = Hessian::of::<D>(&star, &plane, setup.ih2);
    let divergence = || {
        let mut sum = 0.0;
        for a in 0..D {
            let f = half_point_normal::<D>(b, c, &star, &g, a, true, setup)?;
            let bw = half_point_normal::<D>(b, c, &star, &g, a, false, setup)?;
            sum = if a == 0 { f - bw } else { sum + (f - bw) };
        }
        Some(sum)
    };
    let distance = (gn - 1.0).abs() <= setup.tolerance
        && parallel_level_sets::<D>(&star, &plane, &hess, &g, gn, setup.ih);
    let values = if D == 3 {
        surface(&g, &hess, gn, setup, divergence)
            .map(|(h, k)| finish_surface(h, k, v, distance, setup))
    } else {
        curve(&g, &hess, g2, gn, setup, divergence)
            .map(|kappa| finish_curve(kappa, v, distance, setup))
    };
    match values {
        Some(s) => Sample {
            position: at + displacement,
            normal,
            ..s
        },
        None => invalid(Quality::SMALL_GRADIENT, normal, displacement),
    }
}

/// Largest n² of an axis that the parallel-level-set test reads (see [`parallel_level_sets`]).
const TANGENTIAL_AXIS: f64 = 0.0025;

/// Largest Riccati residual, as a fraction of tr(Hess²)/|∇φ|, of a function whose level sets
/// are parallel.
const RICCATI_TOLERANCE: f64 = 0.25;

/// Largest |Hess·n| as a fraction of |Hess| (Frobenius) of a distance function: its
/// central-difference error is about (κΔx)², against the |∇|∇φ|| a grid-line distance has off
/// the axes (0.15|Hess| where the normal is 0.2 rad from one).
const GRADIENT_TOLERANCE: f64 = 0.05;

/// Residuals always accepted, in units of 1/Δx (|Hess·n|) and 1/Δx² (Riccati): the `f32`
/// rounding of the values (≈ 2·10⁻⁷ of 3Δx) in second and third differences, with a margin.
/// Nearly flat surfaces, whose correction is nil anyway, pass.
const RICCATI_FLOOR: f64 = 1e-5;

/// Whether the level sets of φ near the point are parallel surfaces, as the offset correction
/// assumes — |∇φ| ≈ 1 at the point alone does not tell: ViennaLS's distances along grid lines,
/// φ = d/maxₐ|nₐ|, have |∇φ| → 1 where the normal nears an axis, yet their level sets are not
/// parallel (|∇φ| varies along them to second order) and correcting them doubles the offset
/// bias. Along the normal lines of a distance function the Hessian obeys the Riccati equation
/// ∂ₙ Hess = −Hess² (the shape operator of parallel surfaces; Gray, *Tubes*, ch. 3); for φ = s·d
/// with constant s, ∂ₙ Hess(φ) = −Hess(φ)²/s. Its diagonal entry for axis a,
/// Σ_c n_c ∂ₐ∂ₐ∂_c φ, is available from the 19-point stencil except the term n_a ∂ₐ³φ, which is
/// small where n_a is: the test checks the residual on every axis with n_a² ≤ 1/12 against a
/// quarter of tr(Hess²)/|∇φ| (a distance function's residual there is about 1.5 n_a² of it, a
/// grid-line distance's near an axis about a half). Where no axis is that tangential (normals
/// far from every axis) it passes; `ih` = 1/Δx.
#[inline(always)]
fn parallel_level_sets<const D: usize>(
    star: &Star,
    plane: &Plane,
    hess: &Hessian,
    g: &[f64; 3],
    gn: f64,
    ih: f64,
) -> bool {
    let ih3 = 0.5 * ih * ih * ih;
    // H as a full symmetric matrix, and the third derivatives ∂ₐ∂ₐ∂ₜ φ (a ≠ t)
    let mut m = [[0.0; 3]; 3];
    let mut third = [[0.0; 3]; 3];
    for (a, row) in m.iter_mut().enumerate().take(D) {
        row[a] = hess.diagonal[a];
    }
    for (p, &(a, t)) in PAIRS.iter().enumerate().take(pairs(D)) {
        m[a][t] = hess.mixed[p];
        m[t][a] = hess.mixed[p];
        let [pp, pm, mp, mm] = plane.diagonals[p];
        third[a][t] = ((pp - 2.0 * star.plus[t] + mp) - (pm - 2.0 * star.minus[t] + mm)) * ih3;
        third[t][a] = ((pp - 2.0 * star.plus[a] + pm) - (mp - 2.0 * star.minus[a] + mm)) * ih3;
    }
    let mut trace2 = 0.0;
    for row in m.iter().take(D) {
        for v in row.iter().take(D) {
            trace2 += v * v;
        }
    }
    // first order: ∇|∇φ|² = 2 Hess ∇φ vanishes along a distance function's level sets
    let mut hn2 = 0.0;
    for row in m.iter().take(D) {
        let hn: f64 = (0..D).map(|b| row[b] * g[b]).sum::<f64>() / gn;
        hn2 += hn * hn;
    }
    let floor = RICCATI_FLOOR * ih;
    if hn2 > GRADIENT_TOLERANCE * GRADIENT_TOLERANCE * trace2 + floor * floor {
        return false;
    }
    let bound = RICCATI_TOLERANCE * trace2 / gn + RICCATI_FLOOR * ih * ih;
    (0..D).all(|a| {
        let na = g[a] / gn;
        if na * na > TANGENTIAL_AXIS {
            return true;
        }
        let mut residual = 0.0;
        for c in (0..D).filter(|&c| c != a) {
            residual += g[c] / gn * third[a][c];
        }
        let square: f64 = (0..D).map(|b| m[a][b] * m[a][b]).sum();
        (residual + square / gn).abs() <= bound
    })
}

/// H and K of the level set through the point of a 3D grid; `None` where they are not finite or
/// a half-point gradient of the Variation of Normal vanishes.
#[inline(always)]
fn surface(
    g: &[f64; 3],
    hess: &Hessian,
    gn: f64,
    setup: &Setup,
    divergence: impl FnOnce() -> Option<f64>,
) -> Option<(f64, f64)> {
    let [gx, gy, gz] = *g;
    let [dxx, dyy, dzz] = hess.diagonal;
    let [dxy, dxz, dyz] = hess.mixed;
    let inv_g = 1.0 / gn;
    let inv_g2 = inv_g * inv_g;
    // eq. 3.22: K = ∇φ adj(Hess) ∇φᵀ / |∇φ|⁴
    let gaussian = (gx * gx * (dyy * dzz - dyz * dyz)
        + gy * gy * (dxx * dzz - dxz * dxz)
        + gz * gz * (dxx * dyy - dxy * dxy)
        + 2.0 * gx * gy * (dxz * dyz - dxy * dzz)
        + 2.0 * gx * gz * (dxy * dyz - dxz * dyy)
        + 2.0 * gy * gz * (dxy * dxz - dyz * dxx))
        * (inv_g2 * inv_g2);
    let mean = match setup.method {
        // eq. 3.18: H = (|∇φ|² tr Hess − ∇φ Hess ∇φᵀ) / (2|∇φ|³)
        LevelSetMethod::General => {
            (gx * gx * (dyy + dzz) + gy * gy * (dxx + dzz) + gz * gz * (dxx + dyy)
                - 2.0 * (gx * gy * dxy + gy * gz * dyz + gz * gx * dxz))
                * (0.5 * inv_g2 * inv_g)
        }
        // eq. 3.23
        LevelSetMethod::ShapeOperator => 0.5 * (dxx + dyy + dzz),
        // eqs. 3.24–3.27: the 1/(2Δx) carries the ½ of H = ½∇·n
        LevelSetMethod::VariationOfNormal => setup.i2h * divergence()?,
    };
    (mean.is_finite() && gaussian.is_finite()).then_some((mean, gaussian))
}

/// κ of the level set through the point of a 2D grid; `None` where it is not finite or a
/// half-point gradient of the Variation of Normal vanishes.
#[inline(always)]
fn curve(
    g: &[f64; 3],
    hess: &Hessian,
    g2: f64,
    gn: f64,
    setup: &Setup,
    divergence: impl FnOnce() -> Option<f64>,
) -> Option<f64> {
    let [gx, gy, _] = *g;
    let [dxx, dyy, _] = hess.diagonal;
    let dxy = hess.mixed[0];
    let kappa = match setup.method {
        // eq. 3.28
        LevelSetMethod::General => {
            (gy * gy * dxx - 2.0 * gx * gy * dxy + gx * gx * dyy) / (g2 * gn)
        }
        // κ = ∇·n = tr Hess where |∇φ| = 1
        LevelSetMethod::ShapeOperator => dxx + dyy,
        // κ = ∇·n from the normals at the half-points (2D form of eqs. 3.24–3.27)
        LevelSetMethod::VariationOfNormal => setup.ih * divergence()?,
    };
    kappa.is_finite().then_some(kappa)
}
