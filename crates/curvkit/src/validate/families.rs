//! The families of the validation run: which shape, representation and method, at which
//! resolutions (docs/validation.md lists them and why each is there).

use crate::convert::{
    ReinitParams, ShapeGridParams, ShapeValues, marching_cubes, reinitialize,
    sparse_grid_from_shape,
};
use crate::curvature::level_set::{self, LevelSetMethod, LevelSetParams};
use crate::curvature::mesh::{self, MeshMethod, MeshParams};
use crate::curvature::point_cloud::{self, PointCloudCurvatureParams};
use crate::shapes::mesh::{
    ellipsoid as ellipsoid_mesh, icosphere, open_cylinder, saddle_patch, split_edges,
    torus as torus_mesh,
};
use crate::shapes::sample::{Parametric, add_noise, uniform};
use crate::shapes::{Cylinder, Ellipsoid, Plane, Saddle, Shape3, Sphere, Torus};
use crate::spatial::Neighbourhood;
use crate::surface::mesh::TriMesh;
use crate::surface::point_cloud::PointCloud;
use crate::{NoProgress, Result, Vec3};
use std::sync::Arc;

use super::{Estimated, Mode, timed};

/// One family: a shape, how it is represented, the method, and its rungs. `estimate` builds
/// the input of one level (a grid spacing, a mesh frequency or a point count) and runs the
/// method on it.
pub struct Family {
    /// The exact surface.
    pub shape: Arc<dyn Shape3>,
    /// How the shape is given to the method.
    pub representation: &'static str,
    /// The method and its settings.
    pub method: String,
    /// One level per rung, coarsest first.
    pub levels: Vec<f64>,
    /// Builds the input of a level and runs the method on it.
    pub estimate: Box<dyn Fn(f64) -> Result<Estimated>>,
}

impl Family {
    fn new(
        shape: Arc<dyn Shape3>,
        representation: &'static str,
        method: String,
        levels: Vec<f64>,
        estimate: impl Fn(f64) -> Result<Estimated> + 'static,
    ) -> Family {
        Family {
            shape,
            representation,
            method,
            levels,
            estimate: Box::new(estimate),
        }
    }

    /// `shape / representation / method`.
    pub fn name(&self) -> String {
        format!(
            "{} / {} / {}",
            self.shape.name(),
            self.representation,
            self.method
        )
    }
}

/// Centre of the unit sphere, off the grid's symmetry planes.
const CENTRE: Vec3 = Vec3::new(0.0123, -0.0311, 0.0217);

fn sphere() -> Sphere {
    Sphere {
        center: CENTRE,
        radius: 1.0,
    }
}

/// The torus of the meshes: around the z axis, major radius 1, minor radius 0.4.
fn torus() -> Torus {
    Torus {
        major: 1.0,
        minor: 0.4,
    }
}

/// The ellipsoid with semi-axes 1, 0.8, 0.6: three distinct curvatures, umbilics only at four
/// points, so principal directions are defined almost everywhere.
fn ellipsoid() -> Ellipsoid {
    Ellipsoid {
        semi_axes: Vec3::new(1.0, 0.8, 0.6),
    }
}

/// The open surfaces, where boundaries matter: a cylinder of radius 0.5 and length 2 around z,
/// the saddle z = (x² − y²)/2 over [−1, 1]², and a plane through the origin at an angle to
/// every grid axis.
fn cylinder() -> Cylinder {
    Cylinder {
        radius: 0.5,
        half_length: 1.0,
    }
}

fn saddle() -> Saddle {
    Saddle {
        c: 1.0,
        half_extent: 1.0,
    }
}

fn plane() -> Plane {
    Plane {
        point: Vec3::zeros(),
        normal: Vec3::new(1.0, 2.0, 3.0).normalize(),
        half_extent: 1.0,
    }
}

/// Rungs: the quick mode's three, or the full mode's five, each `ratio` finer than the last.
fn ladder(mode: Mode, coarsest: f64, ratio: f64) -> Vec<f64> {
    let n = match mode {
        Mode::Quick => 3,
        Mode::Full => 5,
    };
    (0..n).map(|i| coarsest * ratio.powi(i)).collect()
}

/// Every family of `mode`, in report order.
pub fn families(mode: Mode) -> Vec<Family> {
    let mut out = Vec::new();
    level_set_families(mode, &mut out);
    mesh_families(mode, &mut out);
    point_families(mode, &mut out);
    out
}

fn level_set_family(
    shape: Arc<dyn Shape3>,
    representation: &'static str,
    method: LevelSetMethod,
    values: ShapeValues,
    reinitialized: bool,
    levels: Vec<f64>,
) -> Family {
    let exact = Arc::clone(&shape);
    let estimate = move |h: f64| {
        let params = ShapeGridParams {
            values,
            ..Default::default()
        };
        let mut grid = sparse_grid_from_shape(exact.as_ref(), h, &params)?;
        if reinitialized {
            grid = reinitialize(&grid, &ReinitParams::default())?.0;
        }
        let params = LevelSetParams {
            method,
            ..Default::default()
        };
        timed(h, || level_set::estimate(&grid, &params, &NoProgress))
    };
    Family::new(
        shape,
        representation,
        method.name().to_string(),
        levels,
        estimate,
    )
}

fn level_set_families(mode: Mode, out: &mut Vec<Family>) {
    let spheres = ladder(mode, 0.2, 0.5);
    let signed_distance = "level set, signed distance";
    let implicit = "level set, |x|² − R²";
    // (method, values, reinitialized, representation) on the sphere
    use LevelSetMethod::{General, ShapeOperator, VariationOfNormal};
    use ShapeValues::{Implicit, SignedDistance};
    for (method, values, reinitialized, representation) in [
        (General, SignedDistance, false, signed_distance),
        (ShapeOperator, SignedDistance, false, signed_distance),
        (VariationOfNormal, SignedDistance, false, signed_distance),
        (General, Implicit, false, implicit),
        (ShapeOperator, Implicit, false, implicit),
        (
            ShapeOperator,
            Implicit,
            true,
            "level set, |x|² − R² reinitialized",
        ),
    ] {
        out.push(level_set_family(
            Arc::new(sphere()),
            representation,
            method,
            values,
            reinitialized,
            spheres.clone(),
        ));
    }
    // the other shapes' signed distances, each from the coarsest spacing that resolves it
    let others: [(Arc<dyn Shape3>, f64); 4] = [
        (Arc::new(torus()), 0.08),
        (Arc::new(ellipsoid()), 0.1),
        (Arc::new(cylinder()), 0.1),
        (Arc::new(saddle()), 0.1),
    ];
    for (shape, coarsest) in others {
        out.push(level_set_family(
            shape,
            signed_distance,
            General,
            SignedDistance,
            false,
            ladder(mode, coarsest, 0.5),
        ));
    }
}

/// Mean edge length of a mesh.
fn mean_edge_length(mesh: &TriMesh) -> f64 {
    let p = mesh.positions();
    let total: f64 = mesh
        .triangles()
        .iter()
        .map(|t| {
            (0..3)
                .map(|i| (p[t[i] as usize] - p[t[(i + 1) % 3] as usize]).norm())
                .sum::<f64>()
        })
        .sum();
    total / (3 * mesh.face_count()).max(1) as f64
}

fn mesh_family(
    shape: Arc<dyn Shape3>,
    representation: &'static str,
    method: MeshMethod,
    levels: Vec<f64>,
    build: impl Fn(f64) -> Result<TriMesh> + 'static,
) -> Family {
    let estimate = move |level: f64| {
        let mesh = build(level)?;
        let params = MeshParams {
            method,
            ..Default::default()
        };
        timed(mean_edge_length(&mesh), || {
            mesh::estimate(&mesh, &params, &NoProgress)
        })
    };
    Family::new(
        shape,
        representation,
        method.name().to_string(),
        levels,
        estimate,
    )
}

fn mesh_families(mode: Mode, out: &mut Vec<Family>) {
    let frequencies = ladder(mode, 6.0, 2.0);
    let s = sphere();
    let geodesic = move |f: f64| icosphere(CENTRE, 1.0, f as usize);
    for method in [
        MeshMethod::Operators,
        MeshMethod::Tensor,
        MeshMethod::Fit,
        MeshMethod::Auto,
    ] {
        out.push(mesh_family(
            Arc::new(s),
            "mesh, icosphere",
            method,
            frequencies.clone(),
            geodesic,
        ));
    }
    // a tenth of the faces' edges split at 1 % of their length, the new vertices on the sphere
    let slivers = move |f: f64| {
        let base = geodesic(f)?;
        let count = base.face_count() / 10;
        split_edges(&base, count, 0.01, 7, |p| s.closest_point(p))
    };
    for method in [MeshMethod::Operators, MeshMethod::Auto] {
        out.push(mesh_family(
            Arc::new(s),
            "mesh, icosphere with slivers",
            method,
            frequencies.clone(),
            slivers,
        ));
    }
    let e = ellipsoid();
    for method in [MeshMethod::Operators, MeshMethod::Fit, MeshMethod::Auto] {
        out.push(mesh_family(
            Arc::new(e),
            "mesh, scaled icosphere",
            method,
            frequencies.clone(),
            move |f: f64| ellipsoid_mesh(e.semi_axes, f as usize),
        ));
    }
    // open meshes: boundary vertices take the one-sided fit
    let c = cylinder();
    let cylinder_grid =
        move |n: f64| open_cylinder(c.radius, c.half_length, n as usize, n as usize);
    let sd = saddle();
    let saddle_grid = move |n: f64| saddle_patch(sd.c, sd.half_extent, n as usize);
    for method in [MeshMethod::Operators, MeshMethod::Auto] {
        let levels = ladder(mode, 16.0, 2.0);
        out.push(mesh_family(
            Arc::new(c),
            "mesh, open grid",
            method,
            levels.clone(),
            cylinder_grid,
        ));
        out.push(mesh_family(
            Arc::new(sd),
            "mesh, open grid",
            method,
            levels,
            saddle_grid,
        ));
    }
    // curvkit's own marching cubes of the exact signed distance, at grid spacing 1/level:
    // irregular sampling and slivers, the meshes that level-set simulators export
    let marched = move |cells: f64| {
        let grid = sparse_grid_from_shape(&s, 1.0 / cells, &ShapeGridParams::default())?;
        marching_cubes(&grid)
    };
    for method in [MeshMethod::Operators, MeshMethod::Auto] {
        out.push(mesh_family(
            Arc::new(s),
            "mesh, marching cubes",
            method,
            ladder(mode, 5.0, 2.0),
            marched,
        ));
    }
    let t = torus();
    for method in [
        MeshMethod::Operators,
        MeshMethod::Tensor,
        MeshMethod::Fit,
        MeshMethod::Auto,
    ] {
        out.push(mesh_family(
            Arc::new(t),
            "mesh, torus grid",
            method,
            ladder(mode, 24.0, 2.0),
            |n: f64| torus_mesh(1.0, 0.4, n as usize, (0.4 * n).round() as usize),
        ));
    }
}

fn point_family(
    shape: Arc<dyn SampledShape>,
    area: f64,
    degree: usize,
    k: usize,
    noise: f64,
    levels: Vec<f64>,
) -> Family {
    let sampled = Arc::clone(&shape);
    let estimate = move |n: f64| {
        let mut points = uniform(sampled.as_ref(), n as usize);
        let spacing = (area / points.len().max(1) as f64).sqrt();
        add_noise(&mut points, noise * spacing, 11);
        let cloud = PointCloud::from_points(&points)?;
        let params = PointCloudCurvatureParams {
            neighbourhood: Neighbourhood::Nearest { k },
            degree,
            ..Default::default()
        };
        timed(spacing, || {
            point_cloud::estimate(&cloud, &params, &NoProgress)
        })
    };
    let noisy = if noise > 0.0 {
        format!(", noise {noise}h")
    } else {
        String::new()
    };
    let method = format!("jet d = {degree}, k = {k}{noisy}");
    Family::new(shape.exact(), "points, uniform", method, levels, estimate)
}

fn point_families(mode: Mode, out: &mut Vec<Family>) {
    use std::f64::consts::PI;
    let counts = ladder(mode, 2000.0, 4.0);
    // on the sphere, the degree and k ladders, then noise of a tenth of the spacing
    for (degree, k, noise) in [
        (2, 10, 0.0),
        (2, 20, 0.0),
        (2, 40, 0.0),
        (3, 30, 0.0),
        (4, 40, 0.0),
        (2, 20, 0.1),
    ] {
        out.push(point_family(
            Arc::new(sphere()),
            4.0 * PI,
            degree,
            k,
            noise,
            counts.clone(),
        ));
    }
    // The areas set only the resolution h. The ellipsoid's is Knud Thomsen's approximation
    // (within about 1 %); the saddle's over [−1, 1]² is 4.93 (numerically).
    let [a, b, c] = [1.0f64, 0.8, 0.6];
    let p = 1.6075;
    let ellipsoid_area =
        4.0 * PI * (((a * b).powf(p) + (a * c).powf(p) + (b * c).powf(p)) / 3.0).powf(1.0 / p);
    let others: [(Arc<dyn SampledShape>, f64); 5] = [
        (Arc::new(ellipsoid()), ellipsoid_area),
        (Arc::new(cylinder()), 2.0 * PI),
        (Arc::new(saddle()), 4.93),
        (Arc::new(plane()), 4.0),
        (Arc::new(torus()), 4.0 * PI * PI * 0.4),
    ];
    for (shape, area) in others {
        out.push(point_family(shape, area, 2, 20, 0.0, counts.clone()));
    }
}

/// A shape the point families sample: its exact geometry and its parametrisation.
trait SampledShape: Shape3 + Parametric {
    /// The same shape as exact geometry alone: `Arc<dyn SampledShape>` does not coerce to
    /// `Arc<dyn Shape3>` before Rust 1.86, and the crate supports 1.85.
    fn exact(self: Arc<Self>) -> Arc<dyn Shape3>;
}

impl<S: Shape3 + Parametric + 'static> SampledShape for S {
    fn exact(self: Arc<Self>) -> Arc<dyn Shape3> {
        self
    }
}
