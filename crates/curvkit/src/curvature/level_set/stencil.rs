//! The per-point stencils: surface-point test and the three curvature formulas, on a gathered
//! block (NaN = no value). Central differences as eqs. 3.19–3.21, forward/backward differences as
//! eqs. 3.25–3.26.

use super::{LevelSetMethod, Setup, finish, finish2};
use crate::surface::level_set::{BLOCK, Block2, Block3};
use crate::{Quality, Vec3};

const X: usize = 1;
const Y: usize = BLOCK;
const Z: usize = BLOCK * BLOCK;

/// One evaluated sample; `displacement` moves the grid point onto φ = 0.
#[derive(Debug, Clone, Copy)]
pub(super) struct Sample {
    pub normal: Vec3,
    pub displacement: Vec3,
    pub mean: f64,
    pub gaussian: f64,
    pub k1: f64,
    pub k2: f64,
    pub quality: Quality,
}

impl Sample {
    fn invalid(quality: Quality, normal: Vec3, displacement: Vec3) -> Sample {
        Sample {
            normal,
            displacement,
            mean: 0.0,
            gaussian: 0.0,
            k1: 0.0,
            k2: 0.0,
            quality,
        }
    }
}

/// Curvature at block index `c` of a 3D block.
#[inline]
pub(super) fn evaluate3(b: &Block3, c: usize, setup: &Setup) -> Sample {
    let v = b[c];
    let (xp, xm, yp, ym, zp, zm) = (b[c + X], b[c - X], b[c + Y], b[c - Y], b[c + Z], b[c - Z]);
    if !(xp + xm + yp + ym + zp + zm).is_finite() {
        return Sample::invalid(Quality::INCOMPLETE_STENCIL, Vec3::zeros(), Vec3::zeros());
    }
    let i2h = setup.i2h;
    let (gx, gy, gz) = ((xp - xm) * i2h, (yp - ym) * i2h, (zp - zm) * i2h);
    let g2 = gx * gx + gy * gy + gz * gz;
    let g = g2.sqrt();
    if !(g >= setup.min_gradient && g > 0.0) {
        return Sample::invalid(Quality::SMALL_GRADIENT, Vec3::zeros(), Vec3::zeros());
    }
    let grad = Vec3::new(gx, gy, gz);
    let inv_g = 1.0 / g;
    let inv_g2 = inv_g * inv_g;
    let normal = grad * inv_g;
    let displacement = grad * (-v * inv_g2);
    let (xpyp, xpym, xmyp, xmym) = (b[c + X + Y], b[c + X - Y], b[c - X + Y], b[c - X - Y]);
    let (xpzp, xpzm, xmzp, xmzm) = (b[c + X + Z], b[c + X - Z], b[c - X + Z], b[c - X - Z]);
    let (ypzp, ypzm, ymzp, ymzm) = (b[c + Y + Z], b[c + Y - Z], b[c - Y + Z], b[c - Y - Z]);
    let edges = xpyp + xpym + xmyp + xmym + xpzp + xpzm + xmzp + xmzm + ypzp + ypzm + ymzp + ymzm;
    if !edges.is_finite() {
        return Sample::invalid(Quality::INCOMPLETE_STENCIL, normal, displacement);
    }
    let ih2 = setup.ih2;
    let dxx = (xp - 2.0 * v + xm) * ih2;
    let dyy = (yp - 2.0 * v + ym) * ih2;
    let dzz = (zp - 2.0 * v + zm) * ih2;
    let i4h2 = 0.25 * ih2;
    let dxy = (xpyp - xmyp - xpym + xmym) * i4h2;
    let dxz = (xpzp - xmzp - xpzm + xmzm) * i4h2;
    let dyz = (ypzp - ymzp - ypzm + ymzm) * i4h2;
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
        // eqs. 3.24–3.27
        LevelSetMethod::VariationOfNormal => {
            let half = 0.5;
            // D_y, D_z at x±1; D_x, D_z at y±1; D_x, D_y at z±1 (all ·2h)
            let flux = |forward: f64, t1: f64, t2: f64| {
                let n = (forward * forward + t1 * t1 + t2 * t2).sqrt();
                if n >= setup.min_gradient && n > 0.0 {
                    Some(forward / n)
                } else {
                    None
                }
            };
            let ih = setup.ih;
            let fx = flux(
                (xp - v) * ih,
                half * (gy + (xpyp - xpym) * i2h),
                half * (gz + (xpzp - xpzm) * i2h),
            );
            let bx = flux(
                (v - xm) * ih,
                half * (gy + (xmyp - xmym) * i2h),
                half * (gz + (xmzp - xmzm) * i2h),
            );
            let fy = flux(
                (yp - v) * ih,
                half * (gx + (xpyp - xmyp) * i2h),
                half * (gz + (ypzp - ypzm) * i2h),
            );
            let by = flux(
                (v - ym) * ih,
                half * (gx + (xpym - xmym) * i2h),
                half * (gz + (ymzp - ymzm) * i2h),
            );
            let fz = flux(
                (zp - v) * ih,
                half * (gx + (xpzp - xmzp) * i2h),
                half * (gy + (ypzp - ymzp) * i2h),
            );
            let bz = flux(
                (v - zm) * ih,
                half * (gx + (xpzm - xmzm) * i2h),
                half * (gy + (ypzm - ymzm) * i2h),
            );
            match (fx, bx, fy, by, fz, bz) {
                (Some(fx), Some(bx), Some(fy), Some(by), Some(fz), Some(bz)) => {
                    i2h * ((fx - bx) + (fy - by) + (fz - bz))
                }
                _ => return Sample::invalid(Quality::SMALL_GRADIENT, normal, displacement),
            }
        }
    };
    if !(mean.is_finite() && gaussian.is_finite()) {
        return Sample::invalid(Quality::SMALL_GRADIENT, normal, displacement);
    }
    Sample {
        normal,
        displacement,
        ..finish(mean, gaussian, v, g, setup)
    }
}

/// Curvature at block index `c` of a 2D block.
#[inline]
pub(super) fn evaluate2(b: &Block2, c: usize, setup: &Setup) -> Sample {
    let v = b[c];
    let (xp, xm, yp, ym) = (b[c + X], b[c - X], b[c + Y], b[c - Y]);
    if !(xp + xm + yp + ym).is_finite() {
        return Sample::invalid(Quality::INCOMPLETE_STENCIL, Vec3::zeros(), Vec3::zeros());
    }
    let i2h = setup.i2h;
    let (gx, gy) = ((xp - xm) * i2h, (yp - ym) * i2h);
    let g2 = gx * gx + gy * gy;
    let g = g2.sqrt();
    if !(g >= setup.min_gradient && g > 0.0) {
        return Sample::invalid(Quality::SMALL_GRADIENT, Vec3::zeros(), Vec3::zeros());
    }
    let normal = Vec3::new(gx / g, gy / g, 0.0);
    let displacement = Vec3::new(gx, gy, 0.0) * (-v / g2);
    let (pp, pm, mp, mm) = (b[c + X + Y], b[c + X - Y], b[c - X + Y], b[c - X - Y]);
    if !(pp + pm + mp + mm).is_finite() {
        return Sample::invalid(Quality::INCOMPLETE_STENCIL, normal, displacement);
    }
    let ih2 = setup.ih2;
    let dxx = (xp - 2.0 * v + xm) * ih2;
    let dyy = (yp - 2.0 * v + ym) * ih2;
    let dxy = (pp - mp - pm + mm) * 0.25 * ih2;
    let kappa = match setup.method {
        // eq. 3.28
        LevelSetMethod::General => (gy * gy * dxx - 2.0 * gx * gy * dxy + gx * gx * dyy) / (g2 * g),
        // κ = ∇·n = tr Hess where |∇φ| = 1
        LevelSetMethod::ShapeOperator => dxx + dyy,
        // κ = ∇·n from fluxes at the half-points (2D form of eqs. 3.24–3.27)
        LevelSetMethod::VariationOfNormal => {
            let flux = |forward: f64, t: f64| {
                let n = forward.hypot(t);
                if n >= setup.min_gradient && n > 0.0 {
                    Some(forward / n)
                } else {
                    None
                }
            };
            let ih = setup.ih;
            let fx = flux((xp - v) * ih, 0.5 * (gy + (pp - pm) * i2h));
            let bx = flux((v - xm) * ih, 0.5 * (gy + (mp - mm) * i2h));
            let fy = flux((yp - v) * ih, 0.5 * (gx + (pp - mp) * i2h));
            let by = flux((v - ym) * ih, 0.5 * (gx + (pm - mm) * i2h));
            match (fx, bx, fy, by) {
                (Some(fx), Some(bx), Some(fy), Some(by)) => ih * ((fx - bx) + (fy - by)),
                _ => return Sample::invalid(Quality::SMALL_GRADIENT, normal, displacement),
            }
        }
    };
    if !kappa.is_finite() {
        return Sample::invalid(Quality::SMALL_GRADIENT, normal, displacement);
    }
    Sample {
        normal,
        displacement,
        ..finish2(kappa, v, g, setup)
    }
}
