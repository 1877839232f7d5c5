//! [`CurvatureField`]: the one result type every estimator produces.
//!
//! Struct of arrays, one entry per sample. Classification, regions and writers work on this type
//! alone and never know which representation the curvature came from.

use rayon::prelude::*;

use crate::adjacency::{GridFrame, GridSamples, SampleAdjacency};
use crate::{Error, Result, Vec3};

bitflags::bitflags! {
    /// Per-sample quality: empty is good, every bit says what is wrong or notable.
    ///
    /// Bits in [`Quality::INVALID`] mean the sample's curvature values are meaningless and have
    /// been set to zero (never NaN). The other bits are warnings: the values are computed but the
    /// reader should know something (a clamp was applied, the sample is on a mesh boundary, …).
    ///
    /// The numeric values ([`Quality::bits`]) are part of the file formats (`Quality` point
    /// data) and never change; new bits take the next free position.
    #[derive(Clone, Copy, Default, PartialEq, Eq, Hash)]
    pub struct Quality: u32 {
        /// Sample on an open boundary of the surface (mesh boundary vertex). Values use the
        /// boundary rule and must not raise features.
        const BOUNDARY = 1 << 0;
        /// Degenerate neighbourhood: zero-area faces, coincident points, a zero-length edge.
        const DEGENERATE = 1 << 1;
        /// `|∇φ|` too small to define a normal (level sets).
        const SMALL_GRADIENT = 1 << 2;
        /// The finite-difference stencil reaches outside the grid or the narrow band.
        const INCOMPLETE_STENCIL = 1 << 3;
        /// A curvature exceeded the largest value the discretization can represent (`1/Δx` on
        /// a grid); see the estimator's parameters for whether it was clamped.
        const BEYOND_RESOLUTION = 1 << 4;
        /// `H² − K` was negative and clamped to zero to get real principal curvatures.
        const CLAMPED_DISCRIMINANT = 1 << 5;
        /// Non-manifold edge or vertex in the neighbourhood.
        const NON_MANIFOLD = 1 << 6;
        /// Fewer neighbours than the fit or operator needs.
        const TOO_FEW_NEIGHBOURS = 1 << 7;
        /// The normal is ambiguous (flat or isotropic covariance) or its orientation is
        /// uncertain.
        const AMBIGUOUS_NORMAL = 1 << 8;
        /// The least-squares fit is ill-conditioned.
        const ILL_CONDITIONED = 1 << 9;
        /// A level-set value was off the zero set and the offset correction to the zero level
        /// set was not applied (φ is not a distance function there, or the correction would be
        /// unstable).
        const NOT_CORRECTED_TO_SURFACE = 1 << 10;
        /// The input held a non-finite value (NaN or ±∞) in this sample's neighbourhood.
        const NON_FINITE_INPUT = 1 << 11;
        /// The computation gave a non-finite value from finite input (overflow or a division by
        /// zero at extreme coordinate scales); the values were zeroed by the field writer
        /// ([`Rows::put`]).
        const NON_FINITE_RESULT = 1 << 12;
        /// Mesh vertex whose value is the local fit's, not the discrete operators' (a boundary
        /// vertex, a sliver 1-ring, an irregularly sampled part: see
        /// `curvature::mesh::MeshMethod::Auto`). Informational.
        const FITTED = 1 << 13;
    }
}

impl Quality {
    /// Nothing to report.
    pub const GOOD: Quality = Quality::empty();

    /// Bits that make the sample's curvature values meaningless.
    pub const INVALID: Quality = Quality::DEGENERATE
        .union(Quality::SMALL_GRADIENT)
        .union(Quality::INCOMPLETE_STENCIL)
        .union(Quality::NON_MANIFOLD)
        .union(Quality::TOO_FEW_NEIGHBOURS)
        .union(Quality::NON_FINITE_INPUT)
        .union(Quality::NON_FINITE_RESULT);

    /// Every bit with its name as files and summaries spell it, in bit order.
    pub const NAMES: [(Quality, &'static str); 14] = [
        (Self::BOUNDARY, "boundary"),
        (Self::DEGENERATE, "degenerate"),
        (Self::SMALL_GRADIENT, "small-gradient"),
        (Self::INCOMPLETE_STENCIL, "incomplete-stencil"),
        (Self::BEYOND_RESOLUTION, "beyond-resolution"),
        (Self::CLAMPED_DISCRIMINANT, "clamped-discriminant"),
        (Self::NON_MANIFOLD, "non-manifold"),
        (Self::TOO_FEW_NEIGHBOURS, "too-few-neighbours"),
        (Self::AMBIGUOUS_NORMAL, "ambiguous-normal"),
        (Self::ILL_CONDITIONED, "ill-conditioned"),
        (Self::NOT_CORRECTED_TO_SURFACE, "not-corrected-to-surface"),
        (Self::NON_FINITE_INPUT, "non-finite-input"),
        (Self::NON_FINITE_RESULT, "non-finite-result"),
        (Self::FITTED, "fitted"),
    ];

    /// What each bit means for a reader of the output, in one sentence, in bit order (the
    /// table `curvkit curvature --help` and docs/cli.md print beside [`Quality::NAMES`]).
    pub const MEANINGS: [(Quality, &'static str); 14] = [
        (
            Self::BOUNDARY,
            "on an open boundary of the surface (mesh boundary vertex); the values come from the \
             one-sided fit and raise no features",
        ),
        (
            Self::DEGENERATE,
            "degenerate neighbourhood: zero-area faces, coincident points or a zero-length edge",
        ),
        (
            Self::SMALL_GRADIENT,
            "the gradient of phi is too small to define a normal (level sets)",
        ),
        (
            Self::INCOMPLETE_STENCIL,
            "the finite-difference stencil reaches outside the grid or the narrow band",
        ),
        (
            Self::BEYOND_RESOLUTION,
            "a curvature exceeded what the discretization can represent (1/dx on a grid)",
        ),
        (
            Self::CLAMPED_DISCRIMINANT,
            "H^2 - K was negative and clamped to zero, so k1 = k2 = H",
        ),
        (
            Self::NON_MANIFOLD,
            "a non-manifold edge or vertex in the neighbourhood",
        ),
        (
            Self::TOO_FEW_NEIGHBOURS,
            "fewer neighbours than the fit or operator needs",
        ),
        (
            Self::AMBIGUOUS_NORMAL,
            "the normal is ambiguous (flat or isotropic neighbourhood) or its orientation is \
             uncertain",
        ),
        (
            Self::ILL_CONDITIONED,
            "the least-squares fit is ill-conditioned; values are computed but less certain",
        ),
        (
            Self::NOT_CORRECTED_TO_SURFACE,
            "the level-set sample is off the zero set and was not corrected to it (phi is not a \
             distance there): values are the offset surface's",
        ),
        (
            Self::NON_FINITE_INPUT,
            "the input held NaN or infinity in this sample's neighbourhood",
        ),
        (
            Self::NON_FINITE_RESULT,
            "the computation overflowed from finite input (extreme coordinate scales)",
        ),
        (
            Self::FITTED,
            "mesh vertex whose values come from the local fit instead of the discrete operators \
             (boundary, sliver 1-ring, irregular part); informational",
        ),
    ];

    /// The one-sentence meaning of a single bit from [`Quality::MEANINGS`]; `None` for an
    /// empty or combined value.
    pub fn meaning(self) -> Option<&'static str> {
        Self::MEANINGS
            .into_iter()
            .find(|(bit, _)| *bit == self)
            .map(|(_, meaning)| meaning)
    }

    /// True when no bit is set.
    pub fn is_good(self) -> bool {
        self.is_empty()
    }

    /// True when the sample's values can be used (no bit of [`Quality::INVALID`] is set).
    pub fn is_valid(self) -> bool {
        !self.intersects(Self::INVALID)
    }

    /// The names of the set bits, in bit order.
    pub fn names(self) -> impl Iterator<Item = &'static str> {
        Self::NAMES
            .into_iter()
            .filter(move |(bit, _)| self.contains(*bit))
            .map(|(_, name)| name)
    }
}

impl std::fmt::Debug for Quality {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.is_good() {
            return write!(f, "Quality(good)");
        }
        let names: Vec<&str> = self.names().collect();
        write!(f, "Quality({})", names.join("|"))
    }
}

/// Unit principal directions, tangent to the surface: `first[i]` belongs to κ1, `second[i]` to κ2.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PrincipalDirections {
    /// Direction of κ1 at every sample.
    pub first: Vec<Vec3>,
    /// Direction of κ2 at every sample, `first × second = normal`.
    pub second: Vec<Vec3>,
}

/// An extra named per-sample scalar an estimator reports beside the standard fields (a vertex
/// area, an integrated curvature, a fit residual, a signed distance…). Writers emit it as point
/// data under `name`.
#[derive(Debug, Clone, PartialEq)]
pub struct ScalarField {
    /// The point-data name writers use (`"VertexArea"`, `"JetResidual"`, …).
    pub name: String,
    /// One value per sample.
    pub values: Vec<f64>,
}

/// A per-sample integer column with named values: what classification adds to a field
/// (`FeatureMarkers`, `RegionId`, `SurfaceType`). Writers store it as integers, with the names of
/// its values in the file's metadata (VTK field data, PLY header comments).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LabelField {
    /// The point-data name writers use.
    pub name: String,
    /// One value per sample.
    pub values: Vec<u32>,
    /// The names of the values, where they have names (`(1, "peak")`, …); empty for plain
    /// numbers such as region ids.
    pub classes: Vec<(u32, &'static str)>,
}

/// Curvature at a set of surface samples, struct of arrays.
///
/// Every `Vec` has one entry per sample. In 2D (curves in the z = 0 plane) `mean` and
/// `principal_first` hold the curve curvature κ, `gaussian` and `principal_second` are zero.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CurvatureField {
    /// 2 for curves, 3 for surfaces.
    pub dimension: u8,
    /// Where the values apply: on the surface (for level sets, the grid point projected onto
    /// φ = 0).
    pub positions: Vec<Vec3>,
    /// Where each sample was taken when that differs from `positions` (the grid point of a level
    /// set); `None` when samples lie on the surface already (mesh vertices, cloud points).
    pub sample_positions: Option<Vec<Vec3>>,
    /// Unit outward normals.
    pub normals: Vec<Vec3>,
    /// Mean curvature H = (κ1 + κ2)/2, per unit length.
    pub mean: Vec<f64>,
    /// Gaussian curvature K = κ1 κ2, per unit area.
    pub gaussian: Vec<f64>,
    /// κ1, the larger principal curvature.
    pub principal_first: Vec<f64>,
    /// κ2, the smaller principal curvature.
    pub principal_second: Vec<f64>,
    /// Principal directions, when the estimator gives them.
    pub directions: Option<PrincipalDirections>,
    /// Per-sample quality flags.
    pub quality: Vec<Quality>,
    /// Extra named per-sample values.
    pub extra: Vec<ScalarField>,
    /// Named integer columns added by classification (never by an estimator).
    pub labels: Vec<LabelField>,
    /// Which estimator made this field, for summaries and file metadata (e.g. `"level-set/general"`).
    pub method: String,
    /// How the samples connect (grid indices, triangles or neighbour lists), as the estimator
    /// knew it; [`SampleAdjacency::None`] when unknown.
    pub adjacency: SampleAdjacency,
}

impl CurvatureField {
    /// An empty field of the given dimension, with room for `capacity` samples.
    pub fn with_capacity(dimension: u8, capacity: usize, method: impl Into<String>) -> Self {
        CurvatureField {
            dimension,
            positions: Vec::with_capacity(capacity),
            sample_positions: None,
            normals: Vec::with_capacity(capacity),
            mean: Vec::with_capacity(capacity),
            gaussian: Vec::with_capacity(capacity),
            principal_first: Vec::with_capacity(capacity),
            principal_second: Vec::with_capacity(capacity),
            directions: None,
            quality: Vec::with_capacity(capacity),
            extra: Vec::new(),
            labels: Vec::new(),
            method: method.into(),
            adjacency: SampleAdjacency::None,
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Number of samples whose values can be used.
    pub fn valid_count(&self) -> usize {
        self.quality.iter().filter(|q| q.is_valid()).count()
    }

    /// The extra field called `name`, if the estimator produced one.
    pub fn extra(&self, name: &str) -> Option<&[f64]> {
        self.extra
            .iter()
            .find(|f| f.name == name)
            .map(|f| f.values.as_slice())
    }

    /// A field shaped by `layout` for `len` samples, every value zero, ready for
    /// [`CurvatureField::par_fill`].
    pub fn with_layout(layout: &FieldLayout, len: usize) -> Self {
        let mut field = CurvatureField::default();
        field.reset(layout, len);
        field
    }

    /// Shapes the field for `len` samples as `layout` says, reusing its allocations: for
    /// estimators run again and again (every time step of a simulation), reuse saves allocating
    /// and first-touching the output, a large part of the cost on big grids. The values are
    /// unspecified until [`CurvatureField::par_fill`] writes them; the adjacency is reset to
    /// [`SampleAdjacency::None`], or to grid indices when the layout asks for them.
    pub fn reset(&mut self, layout: &FieldLayout, len: usize) {
        self.dimension = layout.dimension;
        self.method.clone_from(&layout.method);
        fit(&mut self.positions, len, Vec3::zeros());
        if layout.sample_positions {
            fit(
                self.sample_positions.get_or_insert_with(Vec::new),
                len,
                Vec3::zeros(),
            );
        } else {
            self.sample_positions = None;
        }
        fit(&mut self.normals, len, Vec3::zeros());
        fit_zeroed(&mut self.mean, len);
        fit_zeroed(&mut self.gaussian, len);
        fit_zeroed(&mut self.principal_first, len);
        fit_zeroed(&mut self.principal_second, len);
        fit(&mut self.quality, len, Quality::GOOD);
        if layout.directions {
            let directions = self.directions.get_or_insert_with(Default::default);
            fit(&mut directions.first, len, Vec3::zeros());
            fit(&mut directions.second, len, Vec3::zeros());
        } else {
            self.directions = None;
        }
        self.labels.clear();
        let mut previous = std::mem::take(&mut self.extra);
        self.extra = layout
            .extras
            .iter()
            .map(|&name| {
                let mut values = previous
                    .iter_mut()
                    .find(|e| e.name == name)
                    .map(|e| std::mem::take(&mut e.values))
                    .unwrap_or_default();
                fit_zeroed(&mut values, len);
                ScalarField {
                    name: name.into(),
                    values,
                }
            })
            .collect();
        self.adjacency = match layout.grid {
            Some(frame) => {
                let mut indices = match std::mem::take(&mut self.adjacency) {
                    SampleAdjacency::Grid(grid) => grid.indices,
                    _ => Vec::new(),
                };
                fit(&mut indices, len, [0; 3]);
                SampleAdjacency::Grid(GridSamples { frame, indices })
            }
            None => SampleAdjacency::None,
        };
    }

    /// Writes every row of the field in parallel: the rows are split into work items as `parts`
    /// says, and `fill(state, item, rows)` writes item `item`'s rows, with `state` made by `init`
    /// once per worker (scratch buffers). The one mechanism every estimator writes its output
    /// with; each row lands in its place whatever the number of threads, so the output is
    /// deterministic. Shape the field first ([`CurvatureField::reset`]).
    pub fn par_fill<S, I, F>(&mut self, parts: Parts<'_>, init: I, fill: F)
    where
        I: Fn() -> S + Sync + Send,
        F: Fn(&mut S, usize, &mut Rows<'_>) + Sync + Send,
    {
        let len = self.len();
        let mut all = self.rows();
        let items: Vec<(usize, Rows<'_>)> = match parts {
            Parts::Chunks(size) => {
                let size = size.max(1);
                (0..len.div_ceil(size))
                    .map(|item| (item, all.split_front(size)))
                    .collect()
            }
            Parts::Sizes(sizes) => {
                debug_assert_eq!(sizes.iter().sum::<usize>(), len);
                sizes
                    .iter()
                    .enumerate()
                    .map(|(item, &size)| (item, all.split_front(size)))
                    .filter(|(_, rows)| !rows.is_empty())
                    .collect()
            }
        };
        debug_assert!(all.is_empty(), "work items must cover every row");
        items
            .into_par_iter()
            .for_each_init(init, |state, (item, mut rows)| fill(state, item, &mut rows));
    }

    /// All rows as one item.
    fn rows(&mut self) -> Rows<'_> {
        let (first_directions, second_directions) = match &mut self.directions {
            Some(d) => (&mut d.first[..], &mut d.second[..]),
            None => (&mut [][..], &mut [][..]),
        };
        Rows {
            start: 0,
            positions: &mut self.positions,
            sample_positions: self.sample_positions.as_deref_mut().unwrap_or_default(),
            normals: &mut self.normals,
            mean: &mut self.mean,
            gaussian: &mut self.gaussian,
            first: &mut self.principal_first,
            second: &mut self.principal_second,
            first_directions,
            second_directions,
            quality: &mut self.quality,
            extras: self.extra.iter_mut().map(|e| &mut e.values[..]).collect(),
            grid_indices: match &mut self.adjacency {
                SampleAdjacency::Grid(grid) => &mut grid.indices[..],
                _ => &mut [][..],
            },
        }
    }

    /// Converts a field estimated on coordinates multiplied by `factor` (a power of two, see
    /// `crate::scale`) back to the units of `positions`, the surface's own: curvatures times
    /// `factor`, Gaussian curvature times `factor²`, sample positions divided by it, and each extra
    /// column divided by `factor` to the power `length_dimension(name)` (2 for an area). All of it
    /// exact, being a change of exponent; a sample whose value leaves the f64 range (a Gaussian
    /// curvature beyond 1e308) is zeroed and flagged [`Quality::NON_FINITE_RESULT`], as
    /// [`Rows::put`] does, and so is an extra value.
    pub(crate) fn undo_working_scale(
        &mut self,
        factor: f64,
        positions: &[Vec3],
        length_dimension: impl Fn(&str) -> u32,
    ) {
        self.positions.clone_from_slice(positions);
        if let Some(samples) = &mut self.sample_positions {
            samples.par_iter_mut().for_each(|p| *p /= factor);
        }
        let len = self.len();
        let mut directions = self.directions.as_mut();
        for i in 0..len {
            let mean = self.mean[i] * factor;
            let gaussian = self.gaussian[i] * factor * factor;
            let k1 = self.principal_first[i] * factor;
            let k2 = self.principal_second[i] * factor;
            if [mean, gaussian, k1, k2].iter().all(|v| v.is_finite()) {
                (self.mean[i], self.gaussian[i]) = (mean, gaussian);
                (self.principal_first[i], self.principal_second[i]) = (k1, k2);
            } else {
                (self.mean[i], self.gaussian[i]) = (0.0, 0.0);
                (self.principal_first[i], self.principal_second[i]) = (0.0, 0.0);
                self.normals[i] = Vec3::zeros();
                if let Some(d) = directions.as_deref_mut() {
                    d.first[i] = Vec3::zeros();
                    d.second[i] = Vec3::zeros();
                }
                self.quality[i] |= Quality::NON_FINITE_RESULT;
            }
        }
        for column in &mut self.extra {
            let power = length_dimension(&column.name);
            for (v, q) in column.values.iter_mut().zip(&mut self.quality) {
                let unscaled = (0..power).fold(*v, |v, _| v / factor);
                if unscaled.is_finite() {
                    *v = unscaled;
                } else {
                    *v = 0.0;
                    *q |= Quality::NON_FINITE_RESULT;
                }
            }
        }
    }

    /// Checks that every array has one entry per sample and that no position, normal, curvature
    /// or direction is NaN or infinite, so writers and classifiers can rely on the shape and on
    /// finite numbers. Fields filled through [`Rows::put`] meet the second condition by
    /// construction; an error here is an estimator's bug. Extra columns are not checked: those
    /// an estimator computes pass through [`Rows::put_extra`], and those copied from the input
    /// (a cloud's intensities) are the input's.
    pub fn validate(&self) -> Result<()> {
        let n = self.len();
        let lengths = [
            ("normals", self.normals.len()),
            ("mean", self.mean.len()),
            ("gaussian", self.gaussian.len()),
            ("principal_first", self.principal_first.len()),
            ("principal_second", self.principal_second.len()),
            ("quality", self.quality.len()),
        ];
        for (name, len) in lengths {
            if len != n {
                return Err(Error::InvalidInput(format!(
                    "curvature field has {n} positions but {len} {name}"
                )));
            }
        }
        if let Some(samples) = &self.sample_positions {
            if samples.len() != n {
                return Err(Error::InvalidInput(format!(
                    "curvature field has {n} positions but {} sample positions",
                    samples.len()
                )));
            }
        }
        if let Some(d) = &self.directions {
            if d.first.len() != n || d.second.len() != n {
                return Err(Error::InvalidInput(format!(
                    "curvature field has {n} positions but principal directions of length {}/{}",
                    d.first.len(),
                    d.second.len()
                )));
            }
        }
        let columns = self.extra.iter().map(|e| (e.values.len(), &e.name));
        let labels = self.labels.iter().map(|l| (l.values.len(), &l.name));
        for (len, name) in columns.chain(labels) {
            if len != n {
                return Err(Error::InvalidInput(format!(
                    "curvature field has {n} positions but {len} values of `{name}`"
                )));
            }
        }
        let scalars = [
            ("mean", &self.mean),
            ("gaussian", &self.gaussian),
            ("principal_first", &self.principal_first),
            ("principal_second", &self.principal_second),
        ];
        let vectors = [
            ("positions", Some(&self.positions)),
            ("normals", Some(&self.normals)),
            ("sample_positions", self.sample_positions.as_ref()),
            (
                "first directions",
                self.directions.as_ref().map(|d| &d.first),
            ),
            (
                "second directions",
                self.directions.as_ref().map(|d| &d.second),
            ),
        ];
        let first_non_finite = scalars
            .iter()
            .map(|(name, values)| (*name, values.par_iter().position_first(|v| !v.is_finite())))
            .chain(vectors.iter().filter_map(|(name, values)| {
                let finite = |p: &Vec3| p.iter().all(|c| c.is_finite());
                values.map(|v| (*name, v.par_iter().position_first(|p| !finite(p))))
            }))
            .find_map(|(name, found)| found.map(|i| (name, i)));
        if let Some((name, i)) = first_non_finite {
            return Err(Error::InvalidInput(format!(
                "curvature field holds a non-finite value (`{name}` of sample {i}); invalid \
                 samples must be flagged and zeroed"
            )));
        }
        Ok(())
    }
}

/// Everything an estimator reports for one sample, the row that [`Rows::put`] writes into a
/// [`CurvatureField`]. The analytic shapes report their exact values in the same type.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sample {
    /// Where the values apply, on the surface.
    pub position: Vec3,
    /// Unit outward normal.
    pub normal: Vec3,
    /// Mean curvature H = (κ1 + κ2)/2, per unit length.
    pub mean: f64,
    /// Gaussian curvature K = κ1 κ2, per unit area.
    pub gaussian: f64,
    /// κ1, the larger principal curvature.
    pub k1: f64,
    /// κ2, the smaller principal curvature.
    pub k2: f64,
    /// Unit principal direction of κ1, tangent; zero where the estimator gives none.
    pub d1: Vec3,
    /// Unit principal direction of κ2, tangent; zero where the estimator gives none.
    pub d2: Vec3,
    /// What is wrong or notable about the sample.
    pub quality: Quality,
}

impl Sample {
    /// An invalid sample at `position`: every value zero, `quality` says why.
    pub fn invalid(position: Vec3, quality: Quality) -> Sample {
        Sample {
            position,
            quality,
            ..Sample::default()
        }
    }

    /// True when every value a writer stores is finite: `x · 0` is ±0 for every finite `x` and
    /// NaN for NaN and ±∞, so one sum of such products tests all sixteen values without a branch
    /// per value (and cannot overflow, unlike a sum of the values themselves).
    #[inline(always)]
    fn is_finite(&self) -> bool {
        let vectors = self.normal * 0.0 + self.d1 * 0.0 + self.d2 * 0.0;
        let scalars = self.mean * 0.0 + self.gaussian * 0.0 + self.k1 * 0.0 + self.k2 * 0.0;
        vectors.x + vectors.y + vectors.z + scalars == 0.0
    }
}

/// Which columns a field holds besides the ones every field has, so that an estimator can shape
/// its output once and [`CurvatureField::par_fill`] can write it.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FieldLayout {
    /// 2 for curves, 3 for surfaces.
    pub dimension: u8,
    /// The estimator's name, [`CurvatureField::method`].
    pub method: String,
    /// Whether the field has [`CurvatureField::sample_positions`].
    pub sample_positions: bool,
    /// Whether the field has [`CurvatureField::directions`].
    pub directions: bool,
    /// Names of the extra columns, in the order [`Rows::put_extra`] numbers them.
    pub extras: Vec<&'static str>,
    /// For level sets, the grid the samples lie on: the field's adjacency is then
    /// [`SampleAdjacency::Grid`], its indices written row by row with [`Rows::put_grid_index`] in
    /// the same pass as the values.
    pub grid: Option<GridFrame>,
}

/// How [`CurvatureField::par_fill`] splits the rows into parallel work items.
#[derive(Debug, Clone, Copy)]
pub enum Parts<'a> {
    /// Items of this many consecutive rows (the last one shorter): for estimators with one row
    /// per input element (mesh vertices, cloud points).
    Chunks(usize),
    /// Item `i` has `sizes[i]` rows, in order: for estimators whose work items yield a varying
    /// number of samples (the surface points of a group of grid tiles). Items of size 0 are
    /// skipped.
    Sizes(&'a [usize]),
}

/// One work item's rows of a field, handed out by [`CurvatureField::par_fill`]. Row `n` of the
/// item is row [`Rows::start`] `+ n` of the field.
pub struct Rows<'a> {
    start: usize,
    positions: &'a mut [Vec3],
    sample_positions: &'a mut [Vec3],
    normals: &'a mut [Vec3],
    mean: &'a mut [f64],
    gaussian: &'a mut [f64],
    first: &'a mut [f64],
    second: &'a mut [f64],
    first_directions: &'a mut [Vec3],
    second_directions: &'a mut [Vec3],
    quality: &'a mut [Quality],
    extras: Vec<&'a mut [f64]>,
    grid_indices: &'a mut [[i64; 3]],
}

/// The first `n` entries of `rest` (all of it when shorter: optional columns are empty), leaving
/// the others in `rest`.
fn split_front<'a, T>(rest: &mut &'a mut [T], n: usize) -> &'a mut [T] {
    let at = n.min(rest.len());
    let (head, tail) = std::mem::take(rest).split_at_mut(at);
    *rest = tail;
    head
}

impl<'a> Rows<'a> {
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.quality.len()
    }

    /// True when the item has no rows.
    pub fn is_empty(&self) -> bool {
        self.quality.is_empty()
    }

    /// Index in the field of the item's first row.
    pub fn start(&self) -> usize {
        self.start
    }

    /// Writes `sample` as row `n`. The field's one policy on non-finite values lives here: a
    /// sample with a NaN or infinite curvature, normal or direction is stored as invalid, its
    /// values zero and [`Quality::NON_FINITE_RESULT`] set, so no estimator can leak NaN into a
    /// file. Principal directions are stored only in fields that have them.
    #[inline(always)]
    pub fn put(&mut self, n: usize, sample: &Sample) {
        if sample.is_finite() {
            self.store(n, sample);
        } else {
            let invalid =
                Sample::invalid(sample.position, sample.quality | Quality::NON_FINITE_RESULT);
            self.store(n, &invalid);
        }
    }

    #[inline(always)]
    fn store(&mut self, n: usize, sample: &Sample) {
        self.positions[n] = sample.position;
        self.normals[n] = sample.normal;
        self.mean[n] = sample.mean;
        self.gaussian[n] = sample.gaussian;
        self.first[n] = sample.k1;
        self.second[n] = sample.k2;
        self.quality[n] = sample.quality;
        if !self.first_directions.is_empty() {
            self.first_directions[n] = sample.d1;
            self.second_directions[n] = sample.d2;
        }
    }

    /// Writes where row `n` was sampled, in fields that have sample positions.
    #[inline]
    pub fn put_sample_position(&mut self, n: usize, position: Vec3) {
        if !self.sample_positions.is_empty() {
            self.sample_positions[n] = position;
        }
    }

    /// Writes the grid index of row `n`, in fields whose layout has grid indices.
    #[inline]
    pub fn put_grid_index(&mut self, n: usize, index: [i64; 3]) {
        if !self.grid_indices.is_empty() {
            self.grid_indices[n] = index;
        }
    }

    /// Writes `value` into extra column `column` (numbered as in [`FieldLayout::extras`]) of
    /// row `n`. Call it after [`Rows::put`]: a non-finite value is stored as zero and marks the
    /// row [`Quality::NON_FINITE_RESULT`].
    #[inline]
    pub fn put_extra(&mut self, column: usize, n: usize, value: f64) {
        if value.is_finite() {
            self.extras[column][n] = value;
        } else {
            self.extras[column][n] = 0.0;
            self.quality[n] |= Quality::NON_FINITE_RESULT;
        }
    }

    /// Splits off the first `n` rows as an item of their own.
    fn split_front(&mut self, n: usize) -> Rows<'a> {
        let start = self.start;
        self.start += n;
        Rows {
            start,
            positions: split_front(&mut self.positions, n),
            sample_positions: split_front(&mut self.sample_positions, n),
            normals: split_front(&mut self.normals, n),
            mean: split_front(&mut self.mean, n),
            gaussian: split_front(&mut self.gaussian, n),
            first: split_front(&mut self.first, n),
            second: split_front(&mut self.second, n),
            first_directions: split_front(&mut self.first_directions, n),
            second_directions: split_front(&mut self.second_directions, n),
            quality: split_front(&mut self.quality, n),
            extras: self.extras.iter_mut().map(|e| split_front(e, n)).collect(),
            grid_indices: split_front(&mut self.grid_indices, n),
        }
    }
}

/// Sets `v` to length `n`. Memory that is large enough is reused (the estimator overwrites the
/// contents); otherwise a new vector is filled in parallel, so that the first-touch page faults of
/// large outputs are spread over the threads.
fn fit<T: Copy + Send + Sync>(v: &mut Vec<T>, n: usize, zero: T) {
    if v.capacity() >= n {
        v.truncate(n);
        v.resize(n, zero);
    } else {
        *v = (0..n).into_par_iter().map(|_| zero).collect();
    }
}

/// [`fit`] for `f64` columns: a new vector comes zeroed from the allocator (for large sizes as
/// fresh pages the OS zeroes on first touch), so no pass writes it before the estimator does.
fn fit_zeroed(v: &mut Vec<f64>, n: usize) {
    if v.capacity() >= n {
        fit(v, n, 0.0);
    } else {
        *v = vec![0.0; n];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quality_bits_compose_and_name_themselves() {
        let q = Quality::BOUNDARY | Quality::CLAMPED_DISCRIMINANT;
        assert!(q.is_valid());
        assert!(!q.is_good());
        assert_eq!(
            q.names().collect::<Vec<_>>(),
            ["boundary", "clamped-discriminant"]
        );
        assert!(!(q | Quality::SMALL_GRADIENT).is_valid());
        assert_eq!(format!("{:?}", Quality::GOOD), "Quality(good)");
    }

    /// docs/cli.md's table of bits is the one users read: it must say what the code says.
    #[test]
    fn the_cli_docs_list_every_bit_as_the_code_does() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/cli.md");
        let docs = std::fs::read_to_string(path).unwrap();
        let rows: Vec<&str> = docs.lines().filter(|l| l.starts_with("| `")).collect();
        let bit_rows: Vec<&str> = rows
            .into_iter()
            .filter(|l| {
                Quality::NAMES
                    .iter()
                    .any(|(_, n)| l.starts_with(&format!("| `{n}` |")))
            })
            .collect();
        assert_eq!(bit_rows.len(), Quality::NAMES.len());
        for (row, ((bit, name), (_, meaning))) in bit_rows
            .iter()
            .zip(Quality::NAMES.iter().zip(Quality::MEANINGS))
        {
            let kind = if Quality::INVALID.contains(*bit) {
                "invalid"
            } else {
                "warning"
            };
            let expected = format!("| `{name}` | {} | {kind} | {meaning} |", bit.bits());
            assert_eq!(*row, expected);
        }
        let mask = format!("(quality & {}) == 0", Quality::INVALID.bits());
        assert!(
            docs.contains(&mask),
            "docs/cli.md: the invalid mask is {mask}"
        );
    }

    #[test]
    fn every_bit_has_a_meaning_in_bit_order() {
        for ((named, _), (described, meaning)) in Quality::NAMES.iter().zip(Quality::MEANINGS) {
            assert_eq!(*named, described);
            assert_eq!(named.meaning(), Some(meaning));
            assert!(!meaning.is_empty() && !meaning.ends_with('.') && !meaning.contains('|'));
        }
        assert_eq!(Quality::GOOD.meaning(), None);
        assert_eq!((Quality::BOUNDARY | Quality::FITTED).meaning(), None);
    }

    #[test]
    fn quality_bit_names_are_unique_and_cover_all_bits() {
        let mut all = 0u32;
        for (bit, _) in Quality::NAMES {
            assert_eq!(bit.bits().count_ones(), 1);
            assert_eq!(all & bit.bits(), 0);
            all |= bit.bits();
        }
        assert_eq!(all & Quality::INVALID.bits(), Quality::INVALID.bits());
        assert_eq!(all, Quality::all().bits());
    }

    #[test]
    fn validate_catches_ragged_arrays_and_nan() {
        let mut field = CurvatureField::with_capacity(3, 1, "test");
        field.positions.push(Vec3::zeros());
        assert!(field.validate().is_err());
        field.normals.push(Vec3::z());
        field.mean.push(1.0);
        field.gaussian.push(1.0);
        field.principal_first.push(1.0);
        field.principal_second.push(1.0);
        field.quality.push(Quality::GOOD);
        assert!(field.validate().is_ok());
        field.mean[0] = f64::NAN;
        assert!(field.validate().is_err());
        field.mean[0] = 1.0;
        field.gaussian[0] = f64::INFINITY;
        assert!(field.validate().is_err());
        field.gaussian[0] = 1.0;
        field.normals[0] = Vec3::new(0.0, f64::NEG_INFINITY, 0.0);
        let e = field.validate().unwrap_err();
        assert!(e.to_string().contains("`normals` of sample 0"), "{e}");
        field.normals[0] = Vec3::z();
        field.positions[0].x = f64::NAN;
        assert!(field.validate().is_err());
    }

    #[test]
    fn undoing_a_working_scale_is_exact_and_flags_what_leaves_the_range() {
        let mut field = CurvatureField::with_layout(&layout(true, vec!["Area"]), 2);
        let positions = [Vec3::new(1e300, 0.0, 0.0), Vec3::new(-1e300, 0.0, 0.0)];
        field.mean = vec![3.0, 2f64.powi(800)];
        field.gaussian = vec![9.0, 1.0];
        field.principal_first = vec![3.0, 2f64.powi(800)];
        field.principal_second = vec![3.0, 2f64.powi(800)];
        field.normals = vec![Vec3::x(), Vec3::y()];
        field.extra[0].values = vec![5.0, 6.0];
        let factor = 2f64.powi(300);
        field.undo_working_scale(factor, &positions, |_| 2);
        assert_eq!(field.positions, positions);
        assert_eq!(field.mean[0], 3.0 * factor);
        assert_eq!(field.gaussian[0], 9.0 * 2f64.powi(600));
        assert_eq!(field.extra[0].values[0], 5.0 / factor / factor);
        assert!(field.quality[0].is_valid());
        // 2^800 · 2^300 is past f64: zeroed and flagged, as Rows::put does.
        assert_eq!(field.mean[1], 0.0);
        assert_eq!(field.normals[1], Vec3::zeros());
        assert!(field.quality[1].contains(Quality::NON_FINITE_RESULT));
        field.validate().unwrap();
    }

    fn layout(directions: bool, extras: Vec<&'static str>) -> FieldLayout {
        FieldLayout {
            dimension: 3,
            method: "test".into(),
            sample_positions: true,
            directions,
            extras,
            grid: None,
        }
    }

    fn sample(i: usize) -> Sample {
        let x = i as f64;
        Sample {
            position: Vec3::new(x, 0.0, 0.0),
            normal: Vec3::z(),
            mean: x,
            gaussian: x * x,
            k1: x,
            k2: x,
            d1: Vec3::x(),
            d2: Vec3::y(),
            quality: Quality::GOOD,
        }
    }

    #[test]
    fn par_fill_puts_every_row_in_its_place_with_chunks_and_sizes() {
        let mut field = CurvatureField::with_layout(&layout(true, vec!["Extra"]), 1000);
        field.par_fill(
            Parts::Chunks(7),
            || (),
            |_, item, rows| {
                assert_eq!(rows.start(), item * 7);
                for n in 0..rows.len() {
                    let i = rows.start() + n;
                    rows.put(n, &sample(i));
                    rows.put_sample_position(n, Vec3::new(0.0, i as f64, 0.0));
                    rows.put_extra(0, n, -(i as f64));
                }
            },
        );
        assert!(field.validate().is_ok());
        for i in 0..1000 {
            assert_eq!(field.mean[i], i as f64);
            assert_eq!(field.positions[i].x, i as f64);
            assert_eq!(field.sample_positions.as_ref().unwrap()[i].y, i as f64);
            assert_eq!(field.extra("Extra").unwrap()[i], -(i as f64));
            assert_eq!(field.directions.as_ref().unwrap().second[i], Vec3::y());
        }
        // items of given sizes, empty ones skipped; rows follow item order
        let sizes = [3, 0, 5, 2];
        let mut field = CurvatureField::with_layout(&layout(false, vec![]), 10);
        field.par_fill(
            Parts::Sizes(&sizes),
            || (),
            |_, item, rows| {
                assert_ne!(item, 1);
                assert_eq!(rows.len(), sizes[item]);
                for n in 0..rows.len() {
                    rows.put(n, &sample(100 * item + n));
                }
            },
        );
        assert_eq!(
            field.mean,
            [
                0.0, 1.0, 2.0, 200.0, 201.0, 202.0, 203.0, 204.0, 300.0, 301.0
            ]
        );
        assert!(field.directions.is_none());
    }

    #[test]
    fn non_finite_values_are_stored_as_flagged_zeros() {
        let mut field = CurvatureField::with_layout(&layout(true, vec!["Extra"]), 3);
        field.par_fill(
            Parts::Chunks(8),
            || (),
            |_, _, rows| {
                let mut nan = sample(1);
                nan.gaussian = f64::NAN;
                rows.put(0, &nan);
                let mut infinite = sample(2);
                infinite.d2 = Vec3::new(f64::INFINITY, 0.0, 0.0);
                infinite.quality = Quality::BOUNDARY;
                rows.put(1, &infinite);
                rows.put(2, &sample(3));
                rows.put_extra(0, 2, f64::NEG_INFINITY);
            },
        );
        assert!(field.validate().is_ok());
        for i in 0..3 {
            assert!(field.quality[i].contains(Quality::NON_FINITE_RESULT));
            assert!(!field.quality[i].is_valid());
        }
        assert_eq!(
            field.quality[1],
            Quality::BOUNDARY | Quality::NON_FINITE_RESULT
        );
        assert_eq!(
            (field.mean[0], field.gaussian[0], field.normals[0]),
            (0.0, 0.0, Vec3::zeros())
        );
        assert_eq!(field.positions[1].x, 2.0, "the position is kept");
        assert_eq!(field.extra("Extra").unwrap()[2], 0.0);
        assert_eq!(
            field.mean[2], 3.0,
            "a bad extra value does not erase the curvature"
        );
    }

    #[test]
    fn reset_reuses_memory_and_keeps_only_the_layout_columns() {
        let mut field = CurvatureField::with_layout(&layout(true, vec!["A", "B"]), 100);
        let mean = field.mean.as_ptr();
        let b = field.extra("B").unwrap().as_ptr();
        field.adjacency = SampleAdjacency::Triangles(vec![[0, 1, 2]].into());
        field.reset(&layout(false, vec!["B"]), 50);
        assert_eq!(field.len(), 50);
        assert_eq!(field.mean.as_ptr(), mean);
        assert_eq!(field.extra("B").unwrap().as_ptr(), b);
        assert!(field.extra("A").is_none() && field.directions.is_none());
        assert_eq!(field.adjacency, SampleAdjacency::None);
        assert!(field.validate().is_ok());
    }

    #[test]
    fn validate_rejects_infinite_curvature() {
        let mut field = CurvatureField::with_layout(&layout(false, vec![]), 2);
        field.principal_second[1] = f64::INFINITY;
        assert!(field.validate().is_err());
    }
}
