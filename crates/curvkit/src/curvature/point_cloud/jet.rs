//! Least-squares n-jets of the height function and the curvature they give (thesis §3.2;
//! Cazals & Pouget, "Estimating differential quantities using polynomial fitting of osculating
//! jets", CAGD 22(2), 2005).
//!
//! In the local PCA frame of a point `p` (tangents `t1`, `t2`, normal `n`, origin `p`) the
//! surface near `p` is a height function `z = f(x, y)`. Its degree-`d` Taylor polynomial
//!
//! `J = B00 + B10 x + B01 y + ½(B20 x² + 2 B11 x y + B02 y²) + …`
//!
//! is fitted to the neighbourhood in the least-squares sense. The Vandermonde matrix has its
//! columns scaled by `h^(i+j)` (`h` the neighbourhood radius), i.e. it is built in `x/h`, `y/h`:
//! this keeps its condition number independent of the world scale.
//!
//! The fit has at most 15 unknowns, so it is solved on fixed-size stack matrices: the normal
//! equations `AᵀA c = Aᵀz` are accumulated in one pass over the neighbours (for the default
//! d = 2 from the 15 distinct moments `Σ u^a v^b`) and solved by an `L D Lᵀ` Cholesky
//! factorisation, followed by one step of iterative refinement on the residual (the corrected
//! semi-normal equations, Björck, "Numerical Methods for Least Squares Problems", SIAM 1996,
//! §2.9.3). That takes clearly less time than
//! Householder QR of the heap-allocated Vandermonde matrix, whose column reductions are long
//! dependency chains. The normal equations square the condition number, so this path is only
//! taken when the factor's diagonal says the scaled matrix is well conditioned (below
//! `NORMAL_EQUATIONS_LIMIT`; one refinement step then leaves an error near the QR's) and the
//! refinement step is small; every other neighbourhood is solved by Householder QR as before.
//! The Cholesky factor of `AᵀA` is the QR's `R` up to signs, so both give the same condition
//! estimate.
//!
//! The curvature comes from the first and second fundamental forms of the graph at the origin
//! with the corrected coefficients of docs/methods.md erratum 4 (the printed table of §3.2 is wrong):
//! `E = 1 + B10²`, `F = B10 B01`, `G = 1 + B01²`, `e = B20/W`, `f = B11/W`, `g = B02/W`,
//! `W = sqrt(1 + B10² + B01²)`. The Weingarten map `I⁻¹ II` (thesis eq. 3.2) is made symmetric
//! through the Cholesky factor of `I`, and its eigenpairs give κ1, κ2 and the directions. `e, f,
//! g` are taken with respect to the graph normal `(−B10, −B01, 1)/W`, which points along the
//! oriented normal `n`; a surface bending away from its outward normal (a sphere) then has
//! negative `e`, and curvkit's convention (H = +1/R on a sphere with outward normals) is the
//! negative of the Weingarten eigenvalues.

use crate::{Quality, Sample, Vec3};

/// Number of coefficients of a bivariate polynomial of degree `d`: `(d+1)(d+2)/2`.
pub const fn surface_terms(degree: usize) -> usize {
    (degree + 1) * (degree + 2) / 2
}

/// Largest supported degree.
pub const MAX_DEGREE: usize = 4;
const MAX_TERMS: usize = surface_terms(MAX_DEGREE);

/// What a fit says about itself, beside the curvature it gives (a [`Sample`]): the
/// `JetResidual`, `JetCondition` and `NeighbourhoodRadius` columns of the field. Zero where the
/// point could not be fitted.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JetDiagnostics {
    /// Root-mean-square residual of the fit, world units.
    pub residual: f64,
    /// Condition estimate `max |rᵢᵢ| / min |rᵢᵢ|` of the scaled Vandermonde matrix's R factor,
    /// equivalently of the Cholesky factor of its normal equations (a lower bound of its 2-norm
    /// condition number; large values mean a badly spread neighbourhood).
    pub condition: f64,
    /// The neighbourhood radius `h`.
    pub radius: f64,
}

/// Condition estimate up to which the normal equations are trusted (see the module docs):
/// their error before refinement is about `cond² · ε ≈ 10⁻⁸`, after one step near `cond · ε`.
const NORMAL_EQUATIONS_LIMIT: f64 = 1e4;

/// Reusable buffers for one worker: the neighbours' tangent coordinates and heights, and the
/// Vandermonde matrix (column-major) and right-hand side of the QR fallback.
#[derive(Debug, Default)]
pub struct Workspace {
    /// `(u, v, z)` of each neighbour in the frame, unscaled.
    local: Vec<[f64; 3]>,
    /// `local` scaled and regrouped for [`quartic_moments`].
    groups: Vec<LaneGroup>,
    a: Vec<f64>,
    z: Vec<f64>,
}

/// Fit settings shared by all points.
#[derive(Debug, Clone, Copy)]
pub struct FitSettings {
    pub degree: usize,
    pub dimension: u8,
    /// Condition estimate above which [`Quality::ILL_CONDITIONED`] is set.
    pub max_condition: f64,
}

impl FitSettings {
    /// Unknowns of the fit.
    pub fn terms(&self) -> usize {
        if self.dimension == 2 {
            self.degree + 1
        } else {
            surface_terms(self.degree)
        }
    }
}

/// Fits the jet of point `list[0]` over `list` in the frame with unit normal `normal` and
/// returns its curvature at that point (the sample's normal is the jet's, on the side of
/// `normal`; its directions are zero in 2D) with the fit's diagnostics. `normal` must be
/// non-zero.
pub fn fit_point(
    points: &[Vec3],
    list: &[u32],
    normal: Vec3,
    settings: &FitSettings,
    ws: &mut Workspace,
) -> (Sample, JetDiagnostics) {
    let frame = match Frame::fill(
        points,
        list,
        normal,
        settings.dimension,
        settings.terms(),
        ws,
    ) {
        Ok(frame) => frame,
        Err(quality) => return invalid_at(points, list, quality),
    };
    match solve(ws, frame.inv_h, settings) {
        Some(fit) => frame.sample(&fit, settings),
        None => frame.invalid(Quality::DEGENERATE),
    }
}

/// Residual ratio below which [`fit_point_selecting_degree`] takes the quartic jet: the quartic
/// terms then explain at least half of the quadric's residual, which noise cannot do (nine more
/// unknowns lower a noise-dominated residual by the factor `√((n − 15)/(n − 6))`, 0.93 for
/// n = 60 neighbours), whereas the quartic part of a smooth surface does.
pub const QUARTIC_RESIDUAL_RATIO: f64 = 0.5;

/// Fits the quadric (d = 2) and the quartic (d = 4) jet of `list[0]` over `list` on one frame
/// and keeps the quartic when its residual is below [`QUARTIC_RESIDUAL_RATIO`] times the
/// quadric's, the quadric otherwise; returns the degree kept beside the sample.
///
/// Why: the quadric's curvature is biased by the surface's fourth-order terms, by a relative
/// amount of order `(h/R)²` for a neighbourhood radius `h` on a sphere of radius `R` (0.6% at two
/// rings of a 2,562-vertex sphere), while the quartic fit amplifies position noise far more (on
/// a marching-cubes mesh, max error 12% against 1.6% for the quadric over the same 60 vertices).
/// The residuals say which of the two dominates at each vertex. `settings.degree` is ignored.
pub fn fit_point_selecting_degree(
    points: &[Vec3],
    list: &[u32],
    normal: Vec3,
    settings: &FitSettings,
    ws: &mut Workspace,
) -> (Sample, JetDiagnostics, usize) {
    let quadric = FitSettings {
        degree: 2,
        ..*settings
    };
    let quartic = FitSettings {
        degree: 4,
        ..*settings
    };
    let frame = match Frame::fill(
        points,
        list,
        normal,
        settings.dimension,
        quadric.terms(),
        ws,
    ) {
        Ok(frame) => frame,
        Err(quality) => {
            let (sample, diagnostics) = invalid_at(points, list, quality);
            return (sample, diagnostics, 2);
        }
    };
    let inv_h = frame.inv_h;
    let quartic_possible = settings.dimension == 3 && list.len() >= quartic.terms();
    let (g, rhs, zz) = quartic_moments(ws, inv_h);
    let rows = list.len();
    let (low, high) = if settings.dimension == 3 {
        nested_fits(g, rhs, zz, rows, quartic_possible)
    } else {
        (None, None)
    };
    // The quadric's normal matrix is the quartic's leading block: where it is not positive
    // definite the quartic is not posed either, and its least-squares fallback is not tried.
    let quadric_posed = low.is_some();
    let Some(low) = low.or_else(|| solve(ws, inv_h, &quadric)) else {
        let (sample, diagnostics) = frame.invalid(Quality::DEGENERATE);
        return (sample, diagnostics, 2);
    };
    if quartic_possible && quadric_posed {
        let high = high.or_else(|| solve(ws, inv_h, &quartic));
        if let Some(high) = high {
            if high.condition <= settings.max_condition
                && high.residual < QUARTIC_RESIDUAL_RATIO * low.residual
            {
                let (sample, diagnostics) = frame.sample(&high, &quartic);
                return (sample, diagnostics, 4);
            }
        }
    }
    let (sample, diagnostics) = frame.sample(&low, &quadric);
    (sample, diagnostics, 2)
}

/// Exponents `(a, b)` of the quartic basis `u^a v^b`, in the order of [`monomials`].
const QUARTIC_BASIS: [(usize, usize); 15] = [
    (0, 0),
    (1, 0),
    (0, 1),
    (2, 0),
    (1, 1),
    (0, 2),
    (3, 0),
    (2, 1),
    (1, 2),
    (0, 3),
    (4, 0),
    (3, 1),
    (2, 2),
    (1, 3),
    (0, 4),
];

/// Neighbours [`quartic_moments`] takes at once, one per lane of its accumulators.
const LANES: usize = 4;
type Lanes = [f64; LANES];

/// [`LANES`] neighbours in scaled coordinates, lane by lane: `u`, `v`, the height `z`, and `ua`,
/// the weight (1, or 0 for padding) times `u^a` for the power `a` being accumulated.
#[derive(Debug, Clone, Copy, Default)]
struct LaneGroup {
    u: Lanes,
    v: Lanes,
    z: Lanes,
    ua: Lanes,
}

/// The lane arithmetic [`power_pass`] needs: elementwise sum and product of [`LANES`] values,
/// and the sum of the lanes in a fixed order, so that every instruction set gives the same bits.
trait LaneOps: Copy {
    fn zero() -> Self;
    fn load(lanes: &Lanes) -> Self;
    fn store(self, lanes: &mut Lanes);
    fn add(self, other: Self) -> Self;
    fn mul(self, other: Self) -> Self;
    fn sum(self) -> f64;
}

impl LaneOps for Lanes {
    #[inline(always)]
    fn zero() -> Self {
        [0.0; LANES]
    }
    #[inline(always)]
    fn load(lanes: &Lanes) -> Self {
        *lanes
    }
    #[inline(always)]
    fn store(self, lanes: &mut Lanes) {
        *lanes = self;
    }
    #[inline(always)]
    fn add(mut self, other: Self) -> Self {
        for l in 0..LANES {
            self[l] += other[l];
        }
        self
    }
    #[inline(always)]
    fn mul(mut self, other: Self) -> Self {
        for l in 0..LANES {
            self[l] *= other[l];
        }
        self
    }
    #[inline(always)]
    fn sum(self) -> f64 {
        (self[0] + self[1]) + (self[2] + self[3])
    }
}

/// Four lanes in one AVX register. Made only inside [`moment_passes_avx2`], which runs only
/// where the CPU has AVX2.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
struct Avx(std::arch::x86_64::__m256d);

#[cfg(target_arch = "x86_64")]
impl LaneOps for Avx {
    #[inline(always)]
    fn zero() -> Self {
        // SAFETY (here and below): an `Avx` exists only in code that checked for AVX2.
        Avx(unsafe { std::arch::x86_64::_mm256_setzero_pd() })
    }
    #[inline(always)]
    fn load(lanes: &Lanes) -> Self {
        // SAFETY: see `zero`; the unaligned load reads the four values of `lanes`.
        Avx(unsafe { std::arch::x86_64::_mm256_loadu_pd(lanes.as_ptr()) })
    }
    #[inline(always)]
    fn store(self, lanes: &mut Lanes) {
        // SAFETY: see `zero`; the unaligned store writes the four values of `lanes`.
        unsafe { std::arch::x86_64::_mm256_storeu_pd(lanes.as_mut_ptr(), self.0) }
    }
    #[inline(always)]
    fn add(self, other: Self) -> Self {
        // SAFETY: see `zero`.
        Avx(unsafe { std::arch::x86_64::_mm256_add_pd(self.0, other.0) })
    }
    #[inline(always)]
    fn mul(self, other: Self) -> Self {
        // SAFETY: see `zero`.
        Avx(unsafe { std::arch::x86_64::_mm256_mul_pd(self.0, other.0) })
    }
    #[inline(always)]
    fn sum(self) -> f64 {
        let mut lanes = [0.0; LANES];
        self.store(&mut lanes);
        lanes.sum()
    }
}

/// The normal equations `AᵀA`, `Aᵀz` (and `zᵀz`) of the quartic jet from the 45 distinct moments
/// `Σ u^a v^b`, `a + b ≤ 8`, instead of the 120 products of the upper triangle per neighbour (as
/// [`quadric_moments`] does for the quadric). The basis is ordered by total degree, so the
/// quadric's system is the leading 6 × 6 block.
///
/// Why this shape: the moments are this fit's hottest loop (a third of a mesh fit's time).
/// Accumulated neighbour by neighbour, the 45 sums do not fit in registers and every update is
/// a load and a store; here one pass per power `a` of `u` keeps its at most 9 + 5 sums (of
/// `u^a v^b` and `u^a v^b z`) in registers, [`LANES`] neighbours at a time, so that the compiler
/// vectorizes them. With AVX2 (detected at run time) the same lane operations run 4 wide; no
/// fused multiply–add is used and the lanes are summed in a fixed order, so the result is
/// bitwise the same with and without it.
fn quartic_moments(ws: &mut Workspace, inv_h: f64) -> ([[f64; 15]; 15], [f64; 15], f64) {
    let zz = fill_lane_groups(ws, inv_h);
    let (moments, rhs) = moment_passes(&mut ws.groups);
    let g = std::array::from_fn(|i| {
        std::array::from_fn(|j| {
            let ((a1, b1), (a2, b2)) = (QUARTIC_BASIS[i], QUARTIC_BASIS[j]);
            moments[(a1 + a2) * 9 + b1 + b2]
        })
    });
    let rhs = std::array::from_fn(|k| {
        let (a, b) = QUARTIC_BASIS[k];
        rhs[a * 5 + b]
    });
    (g, rhs, zz)
}

/// Fills `ws.groups` with the neighbours of `ws.local`, scaled by `inv_h`, the last group padded
/// with zero weights; returns `zᵀz`.
fn fill_lane_groups(ws: &mut Workspace, inv_h: f64) -> f64 {
    ws.groups.clear();
    let mut zz = 0.0f64;
    for chunk in ws.local.chunks(LANES) {
        let mut group = LaneGroup::default();
        for (l, &[u, v, z]) in chunk.iter().enumerate() {
            zz += z * z;
            group.u[l] = u * inv_h;
            group.v[l] = v * inv_h;
            group.z[l] = z;
            group.ua[l] = 1.0;
        }
        ws.groups.push(group);
    }
    zz
}

/// The moments `Σ u^a v^b` (at `a·9 + b`) and `Σ u^a v^b z` (at `a·5 + b`, `a + b ≤ 4`) of
/// `groups`, through AVX2 where the CPU has it (see [`quartic_moments`]).
fn moment_passes(groups: &mut [LaneGroup]) -> ([f64; 81], [f64; 25]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU was just found to support AVX2, all the function requires.
        return unsafe { moment_passes_avx2(groups) };
    }
    all_power_passes::<Lanes>(groups)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn moment_passes_avx2(groups: &mut [LaneGroup]) -> ([f64; 81], [f64; 25]) {
    all_power_passes::<Avx>(groups)
}

#[inline(always)]
fn all_power_passes<V: LaneOps>(groups: &mut [LaneGroup]) -> ([f64; 81], [f64; 25]) {
    let mut moments = [0.0f64; 81];
    let mut rhs = [0.0f64; 25];
    power_pass::<V, 0>(groups, &mut moments, &mut rhs);
    power_pass::<V, 1>(groups, &mut moments, &mut rhs);
    power_pass::<V, 2>(groups, &mut moments, &mut rhs);
    power_pass::<V, 3>(groups, &mut moments, &mut rhs);
    power_pass::<V, 4>(groups, &mut moments, &mut rhs);
    power_pass::<V, 5>(groups, &mut moments, &mut rhs);
    power_pass::<V, 6>(groups, &mut moments, &mut rhs);
    power_pass::<V, 7>(groups, &mut moments, &mut rhs);
    power_pass::<V, 8>(groups, &mut moments, &mut rhs);
    (moments, rhs)
}

/// One power `A` of `u`: the moments `Σ u^A v^b`, `b ≤ 8 − A`, and `Σ u^A v^b z`, `b ≤ 4 − A`;
/// then each group's `ua` advances to `u^(A+1)`. `A` is a constant so that the loops over `b`
/// unroll and their sums stay in registers.
#[inline(always)]
fn power_pass<V: LaneOps, const A: usize>(
    groups: &mut [LaneGroup],
    moments: &mut [f64; 81],
    rhs: &mut [f64; 25],
) {
    let mut sums = [V::zero(); 9];
    let mut z_sums = [V::zero(); 5];
    for group in groups.iter_mut() {
        let ua = V::load(&group.ua);
        let v = V::load(&group.v);
        if A <= 4 {
            let mut tz = ua.mul(V::load(&group.z));
            for z_sum in z_sums.iter_mut().take(5 - A) {
                *z_sum = z_sum.add(tz);
                tz = tz.mul(v);
            }
        }
        let mut t = ua;
        for sum in sums.iter_mut().take(9 - A) {
            *sum = sum.add(t);
            t = t.mul(v);
        }
        ua.mul(V::load(&group.u)).store(&mut group.ua);
    }
    for (b, sum) in sums.iter().enumerate().take(9 - A) {
        moments[A * 9 + b] = sum.sum();
    }
    if A <= 4 {
        for (b, z_sum) in z_sums.iter().enumerate().take(5 - A) {
            rhs[A * 5 + b] = z_sum.sum();
        }
    }
}

/// The least-squares jet of `settings`' degree over the neighbours in `ws`: the normal equations
/// when they are well conditioned, Householder QR otherwise; `None` when rank deficient.
fn solve(ws: &mut Workspace, inv_h: f64, settings: &FitSettings) -> Option<Fit> {
    match fit_by_normal_equations(ws, inv_h, settings) {
        Some(fit) => Some(fit),
        None => {
            fill_vandermonde(ws, inv_h, settings);
            least_squares(&mut ws.a, &mut ws.z, ws.local.len(), settings.terms())
        }
    }
}

/// The local frame of one point: its position, tangents `t1`, `t2`, oriented normal, and the
/// reciprocal of the neighbourhood radius `h`.
struct Frame {
    p: Vec3,
    t1: Vec3,
    t2: Vec3,
    normal: Vec3,
    h: f64,
    inv_h: f64,
}

type Invalid = (Sample, JetDiagnostics);

/// The invalid result of point `list[0]` with `quality`.
fn invalid_at(points: &[Vec3], list: &[u32], quality: Quality) -> Invalid {
    let p = list.first().map_or(Vec3::zeros(), |&i| points[i as usize]);
    (Sample::invalid(p, quality), JetDiagnostics::default())
}

impl Frame {
    /// The frame at `list[0]` with normal `normal`, and the neighbours' tangent coordinates and
    /// heights in `ws` (one pass). `Err` with the invalid sample's quality when fewer than
    /// `terms` neighbours are listed or they all coincide with the point.
    fn fill(
        points: &[Vec3],
        list: &[u32],
        normal: Vec3,
        dimension: u8,
        terms: usize,
        ws: &mut Workspace,
    ) -> Result<Frame, Quality> {
        let p = list.first().map_or(Vec3::zeros(), |&i| points[i as usize]);
        if list.len() < terms {
            return Err(Quality::TOO_FEW_NEIGHBOURS);
        }
        let (t1, t2) = if dimension == 2 {
            (Vec3::new(normal.y, -normal.x, 0.0), Vec3::zeros())
        } else {
            super::eigen::tangent_basis(normal)
        };
        ws.local.clear();
        let mut h2 = 0.0f64;
        for &j in list {
            let d = points[j as usize] - p;
            h2 = h2.max(d.norm_squared());
            ws.local.push([d.dot(&t1), d.dot(&t2), d.dot(&normal)]);
        }
        let h = h2.sqrt();
        if h == 0.0 || !h.is_finite() {
            return Err(Quality::DEGENERATE);
        }
        Ok(Frame {
            p,
            t1,
            t2,
            normal,
            h,
            inv_h: 1.0 / h,
        })
    }

    fn invalid(&self, quality: Quality) -> Invalid {
        (Sample::invalid(self.p, quality), JetDiagnostics::default())
    }

    /// The curvature of the fitted jet at the frame's origin (see the module docs).
    fn sample(&self, fit: &Fit, settings: &FitSettings) -> (Sample, JetDiagnostics) {
        let (p, t1, t2, normal, inv_h) = (self.p, self.t1, self.t2, self.normal, self.inv_h);
        let c = &fit.coefficients;
        let mut quality = Quality::GOOD;
        if fit.condition > settings.max_condition {
            quality.insert(Quality::ILL_CONDITIONED);
        }
        let diagnostics = JetDiagnostics {
            residual: fit.residual,
            condition: fit.condition,
            radius: self.h,
        };
        if settings.dimension == 2 {
            // y = f(x) along the tangent; κ = −f'' / (1 + f'²)^{3/2} (see the module docs for the
            // sign), the normal of the graph is (−f', 1)/√(1 + f'²) in the (t, n) frame.
            let f1 = c[1] * inv_h;
            let f2 = if settings.degree >= 2 {
                2.0 * c[2] * inv_h * inv_h
            } else {
                0.0
            };
            let w = (1.0 + f1 * f1).sqrt();
            let kappa = -f2 / (w * w * w);
            let nrm = (normal - t1 * f1) / w;
            let sample = Sample {
                position: p,
                normal: nrm,
                mean: kappa,
                gaussian: 0.0,
                k1: kappa,
                k2: 0.0,
                d1: Vec3::zeros(),
                d2: Vec3::zeros(),
                quality,
            };
            return (sample, diagnostics);
        }
        let b10 = c[1] * inv_h;
        let b01 = c[2] * inv_h;
        let w = (1.0 + b10 * b10 + b01 * b01).sqrt();
        let jet_normal = (normal - t1 * b10 - t2 * b01) / w;
        if settings.degree < 2 {
            let sample = Sample {
                position: p,
                normal: jet_normal,
                quality,
                ..Sample::default()
            };
            return (sample, diagnostics);
        }
        let inv_h2 = inv_h * inv_h;
        let b20 = 2.0 * c[3] * inv_h2;
        let b11 = c[4] * inv_h2;
        let b02 = 2.0 * c[5] * inv_h2;
        // Fundamental forms (docs/methods.md erratum 4).
        let (ee, ff, gg) = (1.0 + b10 * b10, b10 * b01, 1.0 + b01 * b01);
        let (e, f, g) = (b20 / w, b11 / w, b02 / w);
        // I = L Lᵀ; S = L⁻¹ II L⁻ᵀ is symmetric and similar to I⁻¹ II.
        let l11 = ee.sqrt();
        let l21 = ff / l11;
        let l22 = (gg - l21 * l21).sqrt();
        // L⁻¹ = [[i11, 0], [i21, i22]].
        let (i11, i21, i22) = (1.0 / l11, -l21 / (l11 * l22), 1.0 / l22);
        let s00 = i11 * i11 * e;
        let s01 = i11 * (i21 * e + i22 * f);
        let s11 = i21 * i21 * e + 2.0 * i21 * i22 * f + i22 * i22 * g;
        let mean_s = 0.5 * (s00 + s11);
        let half = 0.5 * (s00 - s11);
        let disc = (half * half + s01 * s01).sqrt();
        // Weingarten eigenvalues λ = mean_s ± disc; κ = −λ, so κ1 = −(mean_s − disc).
        let k1 = disc - mean_s;
        let k2 = -disc - mean_s;
        // Eigenvector of the smaller λ (κ1) of S, from the better conditioned of the two rows of
        // S − λI (no trigonometry), then back to the parameter plane: w = L⁻ᵀ y.
        let lambda = mean_s - disc;
        let (a, b) = (s01, lambda - s00);
        let (c, d) = (lambda - s11, s01);
        let y = if disc == 0.0 {
            (1.0, 0.0)
        } else if a * a + b * b >= c * c + d * d {
            (a, b)
        } else {
            (c, d)
        };
        let wv = (i11 * y.0 + i21 * y.1, i22 * y.1);
        let tangent = t1 * wv.0 + t2 * wv.1 + normal * (wv.0 * b10 + wv.1 * b01);
        let d1 = tangent.normalize();
        let d2 = jet_normal.cross(&d1);
        let sample = Sample {
            position: p,
            normal: jet_normal,
            mean: 0.5 * (k1 + k2),
            gaussian: k1 * k2,
            k1,
            k2,
            d1,
            d2,
            quality,
        };
        (sample, diagnostics)
    }
}

struct Fit {
    coefficients: [f64; MAX_TERMS],
    residual: f64,
    condition: f64,
}

/// The monomials `u^a v^b` of the scaled coordinates by total degree (1, u, v, u², uv, v², u³,
/// …; 1, u, u², … for a curve), the row of the Vandermonde matrix.
#[inline(always)]
fn monomials<const M: usize>(u: f64, v: f64, degree: usize, curve: bool) -> [f64; M] {
    let mut upow = [1.0f64; MAX_DEGREE + 1];
    let mut vpow = [1.0f64; MAX_DEGREE + 1];
    for e in 1..=degree {
        upow[e] = upow[e - 1] * u;
        vpow[e] = vpow[e - 1] * v;
    }
    let mut row = [0.0f64; M];
    let mut col = 0;
    for total in 0..=degree {
        if curve {
            row[col] = upow[total];
            col += 1;
        } else {
            for b in 0..=total {
                row[col] = upow[total - b] * vpow[b];
                col += 1;
            }
        }
    }
    row
}

/// The fast path of the fit: the normal equations of `settings`' basis, sized at compile time
/// (the quadric jet through its moments). `None` sends the caller to [`least_squares`].
fn fit_by_normal_equations(ws: &Workspace, inv_h: f64, settings: &FitSettings) -> Option<Fit> {
    match (settings.dimension, settings.degree) {
        (2, 1) => normal_equations::<2>(ws, inv_h, 1, true),
        (2, 2) => normal_equations::<3>(ws, inv_h, 2, true),
        (2, 3) => normal_equations::<4>(ws, inv_h, 3, true),
        (2, 4) => normal_equations::<5>(ws, inv_h, 4, true),
        (_, 1) => normal_equations::<3>(ws, inv_h, 1, false),
        (_, 2) => {
            let (g, rhs) = quadric_moments(ws, inv_h);
            solve_normal_equations(g, rhs, ws, |u, v| {
                let (u, v) = (u * inv_h, v * inv_h);
                [1.0, u, v, u * u, u * v, v * v]
            })
        }
        (_, 3) => normal_equations::<10>(ws, inv_h, 3, false),
        (_, 4) => normal_equations::<15>(ws, inv_h, 4, false),
        _ => None,
    }
}

/// The scaled Vandermonde matrix (column-major) and the heights, for [`least_squares`].
fn fill_vandermonde(ws: &mut Workspace, inv_h: f64, settings: &FitSettings) {
    let rows = ws.local.len();
    let m = settings.terms();
    ws.a.clear();
    ws.a.resize(rows * m, 0.0);
    ws.z.clear();
    ws.z.extend(ws.local.iter().map(|l| l[2]));
    let curve = settings.dimension == 2;
    for (r, &[u, v, _]) in ws.local.iter().enumerate() {
        let row: [f64; MAX_TERMS] = monomials(u * inv_h, v * inv_h, settings.degree, curve);
        for (col, value) in row[..m].iter().enumerate() {
            ws.a[col * rows + r] = *value;
        }
    }
}

/// `AᵀA` (upper triangle) and `Aᵀz` of the `M` scaled monomials, one row at a time.
#[inline(always)]
fn normal_equations<const M: usize>(
    ws: &Workspace,
    inv_h: f64,
    degree: usize,
    curve: bool,
) -> Option<Fit> {
    let mut g = [[0.0f64; M]; M];
    let mut rhs = [0.0f64; M];
    for &[u, v, z] in &ws.local {
        let row: [f64; M] = monomials(u * inv_h, v * inv_h, degree, curve);
        for (a, (ga, ra)) in g.iter_mut().zip(rhs.iter_mut()).enumerate() {
            *ra += row[a] * z;
            for (gab, rb) in ga[a..].iter_mut().zip(&row[a..]) {
                *gab += row[a] * rb;
            }
        }
    }
    solve_normal_equations(g, rhs, ws, |u, v| {
        monomials(u * inv_h, v * inv_h, degree, curve)
    })
}

/// Index into the moments of [`quadric_moments`] of the product of basis functions `a` and `b`
/// (basis 1, u, v, u², uv, v²; moments Σ 1, u, v, u², uv, v², u³, u²v, uv², v³, u⁴, u³v, u²v²,
/// uv³, v⁴).
const QUADRIC_PRODUCT: [[usize; 6]; 6] = [
    [0, 1, 2, 3, 4, 5],
    [1, 3, 4, 6, 7, 8],
    [2, 4, 5, 7, 8, 9],
    [3, 6, 7, 10, 11, 12],
    [4, 7, 8, 11, 12, 13],
    [5, 8, 9, 12, 13, 14],
];

/// The normal equations of the quadric jet (the default fit) from the 15 distinct moments
/// `Σ u^a v^b`, `a + b ≤ 4`, instead of the 21 entries of `AᵀA`: fewer operations per
/// neighbour and independent sums that the processor can overlap.
#[inline(always)]
fn quadric_moments(ws: &Workspace, inv_h: f64) -> ([[f64; 6]; 6], [f64; 6]) {
    let mut moments = [0.0f64; 15];
    let mut rhs = [0.0f64; 6];
    for &[u, v, z] in &ws.local {
        let (u, v) = (u * inv_h, v * inv_h);
        let (uu, uv, vv) = (u * u, u * v, v * v);
        let terms = [
            1.0,
            u,
            v,
            uu,
            uv,
            vv,
            uu * u,
            uu * v,
            u * vv,
            vv * v,
            uu * uu,
            uu * uv,
            uu * vv,
            uv * vv,
            vv * vv,
        ];
        for (m, t) in moments.iter_mut().zip(terms) {
            *m += t;
        }
        for (r, t) in rhs.iter_mut().zip(&terms[..6]) {
            *r += t * z;
        }
    }
    let g = QUADRIC_PRODUCT.map(|row| row.map(|k| moments[k]));
    (g, rhs)
}

/// `AᵀA = L D Lᵀ` (square-root-free Cholesky) of a normal-equations matrix, on the stack, as far
/// as its pivots are positive: the leading `k × k` block of the factor is the factor of the
/// matrix's leading block, so one factor serves nested models (the quadric inside the quartic).
struct Ldlt<const M: usize> {
    /// Unit lower triangular `L` (`l[j][k]`, k < j).
    l: [[f64; M]; M],
    d: [f64; M],
    inv_d: [f64; M],
    /// Leading pivots that are positive (`M` when the whole matrix was factored).
    pivots: usize,
}

impl<const M: usize> Ldlt<M> {
    /// Factors `g` (upper triangle used) until a pivot is not positive. Right-looking: once
    /// pivot k is known, the updates of the trailing upper triangle are independent of each
    /// other, so the dependency chain is one division and a multiply–subtract per pivot, not a
    /// dot product per entry as row by row.
    #[inline(always)]
    fn factor(g: [[f64; M]; M]) -> Self {
        let mut a = g;
        let mut l = [[0.0f64; M]; M];
        let mut d = [0.0f64; M];
        let mut inv_d = [0.0f64; M];
        let mut pivots = 0;
        for k in 0..M {
            let dk = a[k][k];
            if dk.is_nan() || dk <= 0.0 {
                break;
            }
            d[k] = dk;
            inv_d[k] = 1.0 / dk;
            for j in k + 1..M {
                l[j][k] = a[k][j] * inv_d[k];
            }
            for i in k + 1..M {
                // Indexed rather than zipped rows (which needs a split borrow of `a`): the
                // zipped form is slower over the whole fit.
                #[allow(clippy::needless_range_loop)]
                for j in i..M {
                    a[i][j] -= l[i][k] * a[k][j];
                }
            }
            pivots += 1;
        }
        Ldlt {
            l,
            d,
            inv_d,
            pivots,
        }
    }

    /// The condition estimate `sqrt(max D / min D)` of the leading `terms` × `terms` block (that
    /// of its scaled Vandermonde matrix); `None` when that block has a pivot that is not positive
    /// or the estimate is above [`NORMAL_EQUATIONS_LIMIT`], so that the caller falls back to QR.
    fn condition(&self, terms: usize) -> Option<f64> {
        if self.pivots < terms {
            return None;
        }
        let largest = self.d[..terms].iter().fold(0.0f64, |a, &b| a.max(b));
        let smallest = self.d[..terms].iter().fold(f64::INFINITY, |a, &b| a.min(b));
        let condition = (largest / smallest).sqrt();
        (!condition.is_nan() && condition <= NORMAL_EQUATIONS_LIMIT).then_some(condition)
    }

    /// `w` with `L w = b` over the factored pivots (the rest of `b` unchanged).
    #[inline(always)]
    fn forward(&self, b: [f64; M]) -> [f64; M] {
        let mut w = b;
        for i in 0..self.pivots {
            w[i] -= dot(&self.l[i][..i], &w[..i]);
        }
        w
    }

    /// Solves `Lᵀ x = y` in place over the leading `terms` entries.
    #[inline(always)]
    fn back(&self, y: &mut [f64; M], terms: usize) {
        for i in (0..terms).rev() {
            let s: f64 = (i + 1..terms).map(|k| self.l[k][i] * y[k]).sum();
            y[i] -= s;
        }
    }

    /// `x` with `L D Lᵀ x = b` (the whole matrix factored).
    #[inline(always)]
    fn solve(&self, b: [f64; M]) -> [f64; M] {
        let mut y = self.forward(b);
        for (yi, inv) in y.iter_mut().zip(&self.inv_d) {
            *yi *= inv;
        }
        self.back(&mut y, M);
        y
    }
}

#[inline(always)]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>()
}

/// Least squares from the normal equations `g c = rhs` (upper triangle of `g` used), solved by
/// LDLᵀ on the stack with one refinement step; `basis` gives a neighbour's row of the scaled
/// Vandermonde matrix from its unscaled `(u, v)`. `None` when the factor's diagonal puts the
/// condition estimate above [`NORMAL_EQUATIONS_LIMIT`] or the refinement step is not small, so
/// that the caller falls back to QR.
#[inline(always)]
fn solve_normal_equations<const M: usize>(
    g: [[f64; M]; M],
    rhs: [f64; M],
    ws: &Workspace,
    basis: impl Fn(f64, f64) -> [f64; M],
) -> Option<Fit> {
    let ldlt = Ldlt::factor(g);
    let condition = ldlt.condition(M)?;
    let mut c = ldlt.solve(rhs);
    // Residual of this solution and its projection Aᵀr, for the refinement step.
    let mut atr = [0.0f64; M];
    let mut rss = 0.0f64;
    let mut zmax = 0.0f64;
    for &[u, v, z] in &ws.local {
        let row = basis(u, v);
        let res = z - dot(&row, &c);
        zmax = zmax.max(z.abs());
        rss += res * res;
        for (t, x) in atr.iter_mut().zip(&row) {
            *t += x * res;
        }
    }
    let delta = ldlt.solve(atr);
    let mut cmax = 0.0f64;
    let mut dmax = 0.0f64;
    for (ca, da) in c.iter_mut().zip(&delta) {
        *ca += da;
        cmax = cmax.max(ca.abs());
        dmax = dmax.max(da.abs());
    }
    if dmax.is_nan() || dmax > 1e-6 * cmax.max(zmax) {
        return None;
    }
    let mut coefficients = [0.0f64; MAX_TERMS];
    coefficients[..M].copy_from_slice(&c);
    Some(Fit {
        coefficients,
        residual: (rss / ws.local.len() as f64).sqrt(),
        condition,
    })
}

/// The quadric's and (when `quartic`) the quartic's least squares from one LDLᵀ of the quartic's
/// normal equations `g`, `rhs` (the quadric's are their leading 6 × 6 block, whose factor is the
/// leading block of the whole factor), for [`fit_point_selecting_degree`]. With `L w = rhs`, the
/// residual sum of squares of the model of the first `m` terms is `zᵀz − Σ_{k<m} w_k²/d_k`
/// (exact at the least-squares solution), so neither residual needs a pass over the neighbours,
/// and only the back substitution is done per model. No refinement step: below the condition
/// limit the coefficients' relative error is about `cond² · ε ≤ 10⁻⁸`, far below any curvature
/// tolerance; a residual loses digits only where it is tiny against the heights, where both
/// degrees fit alike. A model is `None` when a pivot of its block is not positive or its
/// condition estimate is above [`NORMAL_EQUATIONS_LIMIT`] (the caller falls back to QR).
#[inline(always)]
fn nested_fits(
    g: [[f64; 15]; 15],
    rhs: [f64; 15],
    zz: f64,
    rows: usize,
    quartic: bool,
) -> (Option<Fit>, Option<Fit>) {
    let ldlt = if quartic {
        Ldlt::factor(g)
    } else {
        // Only the quadric's leading block: the zero pivot after it stops the factor there.
        let leading = std::array::from_fn(|i| {
            std::array::from_fn(|j| if i < 6 && j < 6 { g[i][j] } else { 0.0 })
        });
        Ldlt::factor(leading)
    };
    let w = ldlt.forward(rhs);
    let y: [f64; 15] = std::array::from_fn(|k| {
        if k < ldlt.pivots {
            w[k] / ldlt.d[k]
        } else {
            0.0
        }
    });
    let model = |terms: usize| -> Option<Fit> {
        let condition = ldlt.condition(terms)?;
        let mut c = [0.0f64; MAX_TERMS];
        c[..terms].copy_from_slice(&y[..terms]);
        ldlt.back(&mut c, terms);
        let rss = (zz - dot(&w[..terms], &y[..terms])).max(0.0);
        Some(Fit {
            coefficients: c,
            residual: (rss / rows as f64).sqrt(),
            condition,
        })
    };
    (model(6), if quartic { model(15) } else { None })
}

/// Householder QR least squares of the column-major `rows × m` matrix `a` against `z`, both
/// overwritten. `None` when the matrix is rank deficient (a zero or negligible pivot).
fn least_squares(a: &mut [f64], z: &mut [f64], rows: usize, m: usize) -> Option<Fit> {
    let mut diag = [0.0f64; MAX_TERMS];
    for j in 0..m {
        let (left, right) = a.split_at_mut((j + 1) * rows);
        let col = &mut left[j * rows + j..(j + 1) * rows];
        let norm = col.iter().map(|v| v * v).sum::<f64>().sqrt();
        if norm == 0.0 {
            return None;
        }
        let alpha = if col[0] > 0.0 { -norm } else { norm };
        // v = x − α e₁, stored in place of the column; vᵀv = 2(‖x‖² − α x₀).
        col[0] -= alpha;
        let vtv = 2.0 * (norm * norm - alpha * (col[0] + alpha));
        diag[j] = alpha;
        if vtv == 0.0 {
            continue;
        }
        let scale = 2.0 / vtv;
        for c in 0..m - j - 1 {
            let other = &mut right[c * rows + j..(c + 1) * rows];
            let s = scale
                * col
                    .iter()
                    .zip(other.iter())
                    .map(|(x, y)| x * y)
                    .sum::<f64>();
            other
                .iter_mut()
                .zip(col.iter())
                .for_each(|(o, v)| *o -= s * v);
        }
        let zt = &mut z[j..];
        let s = scale * col.iter().zip(zt.iter()).map(|(x, y)| x * y).sum::<f64>();
        zt.iter_mut().zip(col.iter()).for_each(|(o, v)| *o -= s * v);
    }
    let largest = diag[..m].iter().fold(0.0f64, |acc, d| acc.max(d.abs()));
    let smallest = diag[..m]
        .iter()
        .fold(f64::INFINITY, |acc, d| acc.min(d.abs()));
    if smallest <= 1e-12 * largest {
        return None;
    }
    // Back substitution R c = Qᵀ z, R's strict upper part in columns above the diagonal.
    let mut coefficients = [0.0f64; MAX_TERMS];
    for j in (0..m).rev() {
        let mut s = z[j];
        for c in j + 1..m {
            s -= a[c * rows + j] * coefficients[c];
        }
        coefficients[j] = s / diag[j];
    }
    let residual = (z[m..].iter().map(|v| v * v).sum::<f64>() / rows as f64).sqrt();
    Some(Fit {
        coefficients,
        residual,
        condition: largest / smallest,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings(degree: usize) -> FitSettings {
        FitSettings {
            degree,
            dimension: 3,
            max_condition: 1e6,
        }
    }

    /// Points on an exact quadric z = ½(a x² + 2 b x y + c y²) + linear tilt.
    fn quadric(a: f64, b: f64, c: f64, tilt: (f64, f64)) -> Vec<Vec3> {
        let mut pts = vec![Vec3::zeros()];
        for i in -3i32..=3 {
            for j in -3i32..=3 {
                if i == 0 && j == 0 {
                    continue;
                }
                let (x, y) = (
                    0.01 * f64::from(i) + 0.001 * f64::from(j),
                    0.01 * f64::from(j),
                );
                let z = tilt.0 * x + tilt.1 * y + 0.5 * (a * x * x + 2.0 * b * x * y + c * y * y);
                pts.push(Vec3::new(x, y, z));
            }
        }
        pts
    }

    #[test]
    fn exact_quadric_in_monge_frame_gives_negated_hessian_eigenvalues() {
        // z = −(x² + y²)/(2R): a sphere cap seen from outside, H = +1/R.
        let pts = quadric(-0.5, 0.0, -0.5, (0.0, 0.0));
        let list: Vec<u32> = (0..pts.len() as u32).collect();
        let mut ws = Workspace::default();
        let (jc, fit) = fit_point(&pts, &list, Vec3::z(), &settings(2), &mut ws);
        assert!(jc.quality.is_good(), "{:?}", jc.quality);
        assert!((jc.mean - 0.5).abs() < 1e-9, "{jc:?}");
        assert!((jc.gaussian - 0.25).abs() < 1e-9);
        assert!(fit.residual < 1e-12);
        // A saddle with a twist: Hessian [[2, 1], [1, −3]], κ = −eig.
        let pts = quadric(2.0, 1.0, -3.0, (0.0, 0.0));
        let (jc, _) = fit_point(&pts, &list, Vec3::z(), &settings(2), &mut ws);
        let l = [-0.5 - (6.25f64 + 1.0).sqrt(), -0.5 + (6.25f64 + 1.0).sqrt()];
        assert!(
            (jc.k1 + l[0]).abs() < 1e-8 && (jc.k2 + l[1]).abs() < 1e-8,
            "{jc:?}"
        );
        // d1 is the Hessian eigenvector of its smallest eigenvalue.
        let hess = nalgebra::Matrix2::new(2.0, 1.0, 1.0, -3.0);
        let v = nalgebra::Vector2::new(jc.d1.x, jc.d1.y);
        assert!((hess * v - l[0] * v).norm() < 1e-6);
    }

    #[test]
    fn tilted_frame_uses_the_fundamental_forms() {
        // Plane z = 0.3 x + 0.2 y fitted in a frame whose z is not its normal: zero curvature,
        // and the jet normal is the plane's.
        let pts = quadric(0.0, 0.0, 0.0, (0.3, 0.2));
        let list: Vec<u32> = (0..pts.len() as u32).collect();
        let mut ws = Workspace::default();
        let (jc, _) = fit_point(&pts, &list, Vec3::z(), &settings(3), &mut ws);
        assert!(jc.mean.abs() < 1e-9 && jc.gaussian.abs() < 1e-9, "{jc:?}");
        let n = Vec3::new(-0.3, -0.2, 1.0).normalize();
        assert!((jc.normal - n).norm() < 1e-12);
    }

    #[test]
    fn moments_are_the_sums_they_name_and_the_same_bits_with_or_without_avx2() {
        let mut rng = crate::shapes::sample::SplitMix64(11);
        // 61 neighbours: the last group is padded.
        let local: Vec<[f64; 3]> = (0..61)
            .map(|_| [rng.unit() - 0.5, rng.unit() - 0.5, rng.unit() - 0.5])
            .collect();
        let inv_h = 1.7;
        let mut ws = Workspace {
            local: local.clone(),
            ..Default::default()
        };
        let (g, rhs, zz) = quartic_moments(&mut ws, inv_h);
        let moment = |a: i32, b: i32, with_z: bool| -> f64 {
            local
                .iter()
                .map(|&[u, v, z]| {
                    (u * inv_h).powi(a) * (v * inv_h).powi(b) * if with_z { z } else { 1.0 }
                })
                .sum()
        };
        for (i, &(a1, b1)) in QUARTIC_BASIS.iter().enumerate() {
            let expected = moment(a1 as i32, b1 as i32, true);
            assert!((rhs[i] - expected).abs() < 1e-12 * (1.0 + expected.abs()));
            for (j, &(a2, b2)) in QUARTIC_BASIS.iter().enumerate() {
                let expected = moment((a1 + a2) as i32, (b1 + b2) as i32, false);
                assert!((g[i][j] - expected).abs() < 1e-12 * (1.0 + expected.abs()));
            }
        }
        assert!((zz - local.iter().map(|l| l[2] * l[2]).sum::<f64>()).abs() < 1e-12);
        // The portable lanes and the dispatched (AVX2 where the CPU has it) give the same bits.
        fill_lane_groups(&mut ws, inv_h);
        let mut again = ws.groups.clone();
        let portable = all_power_passes::<Lanes>(&mut ws.groups);
        let dispatched = moment_passes(&mut again);
        let bits = |m: &([f64; 81], [f64; 25])| {
            m.0.iter()
                .chain(&m.1)
                .map(|x| x.to_bits())
                .collect::<Vec<_>>()
        };
        assert_eq!(bits(&portable), bits(&dispatched));
    }

    #[test]
    fn normal_equations_agree_with_householder_qr() {
        // A noisy, unevenly spread patch: the fast path and the QR fallback solve the same
        // least-squares problem and must agree to round-off, condition estimate included.
        let mut rng = crate::shapes::sample::SplitMix64(5);
        let local: Vec<[f64; 3]> = (0..25)
            .map(|_| {
                let (u, v) = (0.3 * rng.unit() - 0.1, 0.2 * rng.unit() - 0.1);
                let z = 0.4 * u * u - 0.7 * u * v + 0.1 * v + 1e-3 * rng.gaussian();
                [u, v, z]
            })
            .collect();
        let inv_h = 1.0 / 0.25;
        for (dimension, degree) in [(3u8, 2usize), (3, 1), (3, 3), (3, 4), (2, 2), (2, 4)] {
            let settings = FitSettings {
                degree,
                dimension,
                max_condition: 1e6,
            };
            let mut ws = Workspace {
                local: local.clone(),
                ..Default::default()
            };
            let fast = fit_by_normal_equations(&ws, inv_h, &settings).expect("well conditioned");
            fill_vandermonde(&mut ws, inv_h, &settings);
            let rows = local.len();
            let qr = least_squares(&mut ws.a, &mut ws.z, rows, settings.terms()).unwrap();
            let scale = qr.coefficients.iter().fold(0.0f64, |a, c| a.max(c.abs()));
            for (f, q) in fast.coefficients.iter().zip(&qr.coefficients) {
                assert!((f - q).abs() < 1e-10 * scale, "{dimension}D d={degree}");
            }
            assert!((fast.residual - qr.residual).abs() < 1e-10 * qr.residual);
            assert!((fast.condition - qr.condition).abs() < 1e-10 * qr.condition);
        }
    }

    #[test]
    fn too_few_or_coincident_points_are_flagged() {
        let pts = vec![Vec3::zeros(); 10];
        let list: Vec<u32> = (0..10).collect();
        let mut ws = Workspace::default();
        let (jc, _) = fit_point(&pts, &list[..5], Vec3::z(), &settings(2), &mut ws);
        assert_eq!(jc.quality, Quality::TOO_FEW_NEIGHBOURS);
        let (jc, _) = fit_point(&pts, &list, Vec3::z(), &settings(2), &mut ws);
        assert_eq!(jc.quality, Quality::DEGENERATE);
        // Collinear points: rank deficient.
        let line: Vec<Vec3> = (0..10).map(|i| Vec3::new(f64::from(i), 0.0, 0.0)).collect();
        let (jc, _) = fit_point(&line, &list, Vec3::z(), &settings(2), &mut ws);
        assert_eq!(jc.quality, Quality::DEGENERATE);
        // A strip 10⁻⁴ wide: solvable but badly conditioned, flagged and still finite.
        let strip: Vec<Vec3> = (0..10)
            .map(|i| Vec3::new(f64::from(i), 1e-4 * f64::from(i % 3), 0.0))
            .collect();
        let (jc, fit) = fit_point(&strip, &list, Vec3::z(), &settings(2), &mut ws);
        assert!(jc.quality.contains(Quality::ILL_CONDITIONED), "{jc:?}");
        assert!(jc.mean.is_finite() && fit.condition > 1e6);
    }
}
