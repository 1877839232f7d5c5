//! A small software renderer for `curvkit render`: a perspective view of a mesh (shaded
//! triangles, z-buffered) or of points (shaded splats), coloured by a scalar field with a
//! diverging map centred on zero, feature markers and refinement boxes drawn over it. It needs
//! no display and no GPU, so the README, the docs and the reports can show curvature where
//! ParaView is not installed.

use curvkit::Vec3;

/// What to draw.
pub struct Scene {
    /// Vertex or point positions.
    pub positions: Vec<Vec3>,
    /// Triangles; empty for points, which are drawn as splats.
    pub triangles: Vec<[u32; 3]>,
    /// Per-point normals, if the file has them (splats are shaded by them; meshes compute
    /// their own from the triangles when absent).
    pub normals: Option<Vec<Vec3>>,
    /// The colouring field, one value per point; `None` draws a plain grey surface.
    pub values: Option<Vec<f64>>,
    /// Points drawn as dark dots on top (feature markers).
    pub markers: Vec<bool>,
    /// Boxes drawn as outlines on top.
    pub boxes: Vec<BoxCorners>,
}

/// A box's lower and upper corner, world units.
pub type BoxCorners = ([f64; 3], [f64; 3]);

/// Where the camera looks from: azimuth about z and elevation above the xy plane, degrees.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    pub azimuth: f64,
    pub elevation: f64,
}

/// Width of the image's right margin, which holds the colour bar.
pub const BAR_MARGIN: u32 = 170;

/// An RGB image, rows top to bottom.
pub struct Image {
    pub width: u32,
    pub height: u32,
    pub rgb: Vec<u8>,
}

/// The diverging map's control points (blue, light blue, grey, light red, red) at
/// t = −1, −½, 0, ½, 1: the ends of Moreland's cool–warm map.
const MAP: [[f64; 3]; 5] = [
    [59.0, 76.0, 192.0],
    [141.0, 176.0, 254.0],
    [221.0, 221.0, 221.0],
    [245.0, 156.0, 125.0],
    [180.0, 4.0, 38.0],
];

/// The map's colour at t ∈ [−1, 1] (clamped).
pub fn diverging(t: f64) -> [f64; 3] {
    let s = (t.clamp(-1.0, 1.0) + 1.0) * 2.0;
    let i = (s.floor() as usize).min(3);
    let f = s - i as f64;
    std::array::from_fn(|c| MAP[i][c] * (1.0 - f) + MAP[i + 1][c] * f)
}

/// The lower and upper corners of the box around `positions`.
fn bounding_box(positions: &[Vec3]) -> (Vec3, Vec3) {
    positions.iter().fold(
        (Vec3::repeat(f64::INFINITY), Vec3::repeat(f64::NEG_INFINITY)),
        |(lo, hi), p| (lo.inf(p), hi.sup(p)),
    )
}

/// A pinhole camera looking at the scene's bounding sphere.
struct Camera {
    eye: Vec3,
    right: Vec3,
    up: Vec3,
    forward: Vec3,
    focal: f64,
    centre: (f64, f64),
    near: f64,
}

impl Camera {
    fn new(positions: &[Vec3], view: View, plot: (u32, u32)) -> Camera {
        let (lo, hi) = bounding_box(positions);
        let centre = (lo + hi) * 0.5;
        let radius = ((hi - lo).norm() * 0.5).max(1e-12);
        let (az, el) = (view.azimuth.to_radians(), view.elevation.to_radians());
        let towards_eye = Vec3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin());
        // a 30° field of view; the focal length is then set by `frame`
        let half_fov = 15f64.to_radians();
        let distance = radius / half_fov.sin() * 1.05;
        let eye = centre + towards_eye * distance;
        let forward = -towards_eye;
        let world_up = if forward.z.abs() > 0.99 {
            Vec3::y()
        } else {
            Vec3::z()
        };
        let right = forward.cross(&world_up).normalize();
        let up = right.cross(&forward);
        let mut camera = Camera {
            eye,
            right,
            up,
            forward,
            focal: 1.0,
            centre: (0.0, 0.0),
            near: (distance - radius) * 0.5,
        };
        camera.frame(positions, plot);
        camera
    }

    /// Sets the focal length and image centre so that the projected points fill 90 % of the
    /// plot area, centred (the bounding sphere alone leaves a flat or long shape small).
    fn frame(&mut self, positions: &[Vec3], plot: (u32, u32)) {
        let (mut lo, mut hi) = (
            (f64::INFINITY, f64::INFINITY),
            (f64::NEG_INFINITY, f64::NEG_INFINITY),
        );
        for &p in positions {
            if let Some((u, v, _)) = self.project(p) {
                lo = (lo.0.min(u), lo.1.min(v));
                hi = (hi.0.max(u), hi.1.max(v));
            }
        }
        let (w, h) = (f64::from(plot.0), f64::from(plot.1));
        let span = ((hi.0 - lo.0).max(1e-12), (hi.1 - lo.1).max(1e-12));
        if !(span.0.is_finite() && span.1.is_finite()) {
            return;
        }
        self.focal = 0.9 * (w / span.0).min(h / span.1);
        self.centre = (
            0.5 * w - self.focal * 0.5 * (lo.0 + hi.0),
            0.5 * h - self.focal * 0.5 * (lo.1 + hi.1),
        );
    }

    /// Screen position and depth of `p`; `None` behind the near plane or for a non-finite
    /// point.
    fn project(&self, p: Vec3) -> Option<(f64, f64, f64)> {
        let q = p - self.eye;
        let z = q.dot(&self.forward);
        if z.is_nan() || z < self.near {
            return None;
        }
        let (x, y) = (
            self.centre.0 + q.dot(&self.right) / z * self.focal,
            self.centre.1 - q.dot(&self.up) / z * self.focal,
        );
        (x.is_finite() && y.is_finite()).then_some((x, y, z))
    }
}

/// Per-pixel results of the surface pass.
struct Frame {
    width: usize,
    depth: Vec<f64>,
    colour: Vec<[f64; 3]>,
}

impl Frame {
    fn new(width: usize, height: usize) -> Frame {
        Frame {
            width,
            depth: vec![f64::INFINITY; width * height],
            colour: vec![[255.0; 3]; width * height],
        }
    }

    fn put(&mut self, x: usize, y: usize, z: f64, colour: [f64; 3]) {
        let i = x + self.width * y;
        if z < self.depth[i] {
            self.depth[i] = z;
            self.colour[i] = colour;
        }
    }
}

/// The colour of a sample: the map's colour of its value (grey without a field), shaded by
/// the two-sided headlight term of its normal.
fn shade(value: Option<f64>, limit: f64, normal: Vec3, light: Vec3) -> [f64; 3] {
    let base = match value {
        Some(v) if v.is_finite() => diverging(v / limit),
        Some(_) => [40.0, 40.0, 40.0],
        None => [200.0, 200.0, 200.0],
    };
    let lambert = normal.dot(&light).abs();
    let intensity = 0.3 + 0.7 * if lambert.is_finite() { lambert } else { 1.0 };
    base.map(|c| c * intensity)
}

/// Area-weighted vertex normals of a triangle mesh.
fn vertex_normals(positions: &[Vec3], triangles: &[[u32; 3]]) -> Vec<Vec3> {
    let mut normals = vec![Vec3::zeros(); positions.len()];
    for t in triangles {
        let [a, b, c] = t.map(|i| positions[i as usize]);
        let n = (b - a).cross(&(c - a));
        for &i in t {
            normals[i as usize] += n;
        }
    }
    normals
        .into_iter()
        .map(|n| n.try_normalize(0.0).unwrap_or(Vec3::z()))
        .collect()
}

/// Renders `scene` at `size` (the colour bar's margin included) with the field scaled so that
/// ±`limit` are the map's ends.
pub fn render(scene: &Scene, view: View, size: (u32, u32), limit: f64) -> Image {
    let plot = (size.0.saturating_sub(BAR_MARGIN).max(1), size.1);
    let camera = Camera::new(&scene.positions, view, plot);
    // a headlight a little above and left of the eye
    let light = (-camera.forward + camera.up * 0.3 - camera.right * 0.2).normalize();
    let mut frame = Frame::new(size.0 as usize, size.1 as usize);
    let projected: Vec<Option<(f64, f64, f64)>> =
        scene.positions.iter().map(|&p| camera.project(p)).collect();
    let value = |i: usize| scene.values.as_ref().map(|v| v[i]);
    if scene.triangles.is_empty() {
        draw_splats(scene, &camera, &projected, limit, light, &mut frame, plot);
    } else {
        let computed;
        let normals = match &scene.normals {
            Some(n) => n,
            None => {
                computed = vertex_normals(&scene.positions, &scene.triangles);
                &computed
            }
        };
        for t in &scene.triangles {
            let Some(corners) = t
                .iter()
                .map(|&i| projected[i as usize])
                .collect::<Option<Vec<_>>>()
            else {
                continue;
            };
            let [a, b, c] = [corners[0], corners[1], corners[2]];
            let area = (b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0);
            if area.abs() < 1e-12 {
                continue;
            }
            let x0 = a.0.min(b.0).min(c.0).floor().max(0.0) as usize;
            let x1 = a.0.max(b.0).max(c.0).ceil().min(f64::from(plot.0) - 1.0);
            let y0 = a.1.min(b.1).min(c.1).floor().max(0.0) as usize;
            let y1 = a.1.max(b.1).max(c.1).ceil().min(f64::from(plot.1) - 1.0);
            if x1 < 0.0 || y1 < 0.0 {
                continue;
            }
            let (x1, y1) = (x1 as usize, y1 as usize);
            for y in y0..=y1 {
                for x in x0..=x1 {
                    let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                    let wa = ((b.0 - px) * (c.1 - py) - (b.1 - py) * (c.0 - px)) / area;
                    let wb = ((c.0 - px) * (a.1 - py) - (c.1 - py) * (a.0 - px)) / area;
                    let wc = 1.0 - wa - wb;
                    if wa < 0.0 || wb < 0.0 || wc < 0.0 {
                        continue;
                    }
                    let z = wa * a.2 + wb * b.2 + wc * c.2;
                    let [i, j, k] = t.map(|v| v as usize);
                    let n = normals[i] * wa + normals[j] * wb + normals[k] * wc;
                    let v = value(i).map(|vi| {
                        vi * wa + value(j).unwrap_or(vi) * wb + value(k).unwrap_or(vi) * wc
                    });
                    let n = n.try_normalize(0.0).unwrap_or(-camera.forward);
                    frame.put(x, y, z, shade(v, limit, n, light));
                }
            }
        }
    }
    draw_markers(scene, &projected, &mut frame, plot);
    draw_boxes(scene, &camera, &mut frame, plot);
    Image {
        width: size.0,
        height: size.1,
        rgb: frame
            .colour
            .iter()
            .flat_map(|c| c.map(|v| v.round().clamp(0.0, 255.0) as u8))
            .collect(),
    }
}

/// Points as shaded discs about 0.7 of the mean point spacing across.
fn draw_splats(
    scene: &Scene,
    camera: &Camera,
    projected: &[Option<(f64, f64, f64)>],
    limit: f64,
    light: Vec3,
    frame: &mut Frame,
    plot: (u32, u32),
) {
    let n = scene.positions.len().max(1) as f64;
    let (lo, hi) = bounding_box(&scene.positions);
    let e = hi - lo;
    // a surface filling its box has about the box's surface area
    let area = 2.0 * (e.x * e.y + e.y * e.z + e.z * e.x);
    let radius = 0.7 * (area / n).sqrt();
    for (i, p) in projected.iter().enumerate() {
        let Some((sx, sy, z)) = *p else { continue };
        let r = (radius * camera.focal / z).max(1.0);
        let normal = scene
            .normals
            .as_ref()
            .map_or(-camera.forward, |normals| normals[i]);
        let colour = shade(scene.values.as_ref().map(|v| v[i]), limit, normal, light);
        for_disc(sx, sy, r, plot, |x, y| frame.put(x, y, z, colour));
    }
}

/// Calls `f` at every pixel of the disc of radius `r` about (`x`, `y`) inside the plot area.
fn for_disc(x: f64, y: f64, r: f64, plot: (u32, u32), mut f: impl FnMut(usize, usize)) {
    let (x0, x1) = (
        (x - r).floor().max(0.0),
        (x + r).ceil().min(f64::from(plot.0) - 1.0),
    );
    let (y0, y1) = (
        (y - r).floor().max(0.0),
        (y + r).ceil().min(f64::from(plot.1) - 1.0),
    );
    if x1 < x0 || y1 < y0 {
        return;
    }
    for py in y0 as usize..=y1 as usize {
        for px in x0 as usize..=x1 as usize {
            let (dx, dy) = (px as f64 + 0.5 - x, py as f64 + 0.5 - y);
            if dx * dx + dy * dy <= r * r {
                f(px, py);
            }
        }
    }
}

/// Feature markers: a dark dot at each visible marked point.
fn draw_markers(
    scene: &Scene,
    projected: &[Option<(f64, f64, f64)>],
    frame: &mut Frame,
    plot: (u32, u32),
) {
    let mut dots = Vec::new();
    for (i, p) in projected.iter().enumerate() {
        let (true, Some((sx, sy, z))) = (scene.markers.get(i).copied().unwrap_or(false), *p) else {
            continue;
        };
        let (x, y) = (sx.floor(), sy.floor());
        if x < 0.0 || y < 0.0 || x >= f64::from(plot.0) || y >= f64::from(plot.1) {
            continue;
        }
        let depth = frame.depth[x as usize + frame.width * y as usize];
        // visible: not behind the surface drawn there (1 % of the depth as tolerance)
        if z <= depth * 1.01 {
            dots.push((sx, sy));
        }
    }
    for (sx, sy) in dots {
        for_disc(sx, sy, 1.6, plot, |x, y| {
            frame.colour[x + frame.width * y] = [20.0, 20.0, 20.0];
        });
    }
}

/// Refinement boxes: their twelve edges as dark green lines over everything.
fn draw_boxes(scene: &Scene, camera: &Camera, frame: &mut Frame, plot: (u32, u32)) {
    for (lo, hi) in &scene.boxes {
        let corner = |k: usize| {
            Vec3::new(
                if k & 1 == 0 { lo[0] } else { hi[0] },
                if k & 2 == 0 { lo[1] } else { hi[1] },
                if k & 4 == 0 { lo[2] } else { hi[2] },
            )
        };
        for a in 0..8 {
            for bit in [1, 2, 4] {
                if a & bit != 0 {
                    continue;
                }
                let (Some(p), Some(q)) =
                    (camera.project(corner(a)), camera.project(corner(a | bit)))
                else {
                    continue;
                };
                let steps =
                    ((q.0 - p.0).abs().max((q.1 - p.1).abs()).ceil() as usize).clamp(1, 20_000);
                for s in 0..=steps {
                    let t = s as f64 / steps as f64;
                    let (x, y) = (p.0 + (q.0 - p.0) * t, p.1 + (q.1 - p.1) * t);
                    if x >= 0.0 && y >= 0.0 && x < f64::from(plot.0) && y < f64::from(plot.1) {
                        frame.colour[x as usize + frame.width * y as usize] = [0.0, 110.0, 40.0];
                    }
                }
            }
        }
    }
}
