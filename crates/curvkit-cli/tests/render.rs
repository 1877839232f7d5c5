//! `curvkit render`: pictures of curvkit's own outputs, headless. The picture is not blank,
//! the colour bar runs the diverging map from −L to +L with L the field's largest |value|
//! (so it spans the field's range), and bad options or fields are clear errors.

mod common;

use common::{curvkit, example, ok, s, temp_dir};
use curvkit::io::vtk::read_poly_data;

/// Width, height and RGB bytes of a PNG.
fn decode(path: &std::path::Path) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(std::fs::File::open(path).unwrap());
    let mut reader = decoder.read_info().unwrap();
    let mut buffer = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buffer).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buffer.truncate(info.buffer_size());
    (info.width, info.height, buffer)
}

fn pixel(rgb: &[u8], width: u32, x: u32, y: u32) -> [u8; 3] {
    let i = 3 * (x + width * y) as usize;
    [rgb[i], rgb[i + 1], rgb[i + 2]]
}

/// Pixels of the plot area (left of the colour bar's margin) that are not background.
fn covered(rgb: &[u8], w: u32, h: u32) -> usize {
    (0..h)
        .flat_map(|y| (0..w - 170).map(move |x| (x, y)))
        .filter(|&(x, y)| pixel(rgb, w, x, y) != [255, 255, 255])
        .count()
}

/// `curvkit curvature` of a bundled example into `dir`, as .vtp.
fn curvature_of(example_name: &str, dir: &std::path::Path) -> std::path::PathBuf {
    let vtp = dir.join(format!("{example_name}.vtp"));
    ok(&curvkit(&[
        "curvature",
        s(&example(example_name)),
        "-o",
        s(&vtp),
        "-q",
    ]));
    vtp
}

/// The largest |value| of a point-data array of a .vtp file.
fn largest(path: &std::path::Path, name: &str) -> f64 {
    let data = read_poly_data(path).unwrap();
    let array = data.array(name).unwrap();
    array.values.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

#[test]
fn a_mesh_picture_shows_the_surface_and_a_colour_bar_over_the_field_range() {
    let dir = temp_dir("mesh");
    let vtp = curvature_of("bunny.ply", &dir);
    let png = dir.join("bunny.png");
    let out = ok(&curvkit(&[
        "render",
        s(&vtp),
        "-o",
        s(&png),
        "--size",
        "800x600",
        "--view",
        "iso",
    ]));
    let (w, h, rgb) = decode(&png);
    assert_eq!((w, h), (800, 600));
    // not blank: the surface covers a good part of the plot area
    let drawn = covered(&rgb, w, h);
    assert!(drawn > 630 * 600 / 20, "{drawn} pixels drawn");
    // the bar: red at the top (+L), blue at the bottom (−L), grey in the middle
    let bar_x = w - 170 + 35;
    let [r, g, b] = pixel(&rgb, w, bar_x, 61);
    assert!(r > 150 && g < 60 && b < 80, "top {r} {g} {b}");
    let [r, g, b] = pixel(&rgb, w, bar_x, h - 71);
    assert!(b > 150 && r < 100, "bottom {r} {g} {b}");
    let [r, g, b] = pixel(&rgb, w, bar_x, (60 + h - 70) / 2);
    assert!(r > 200 && g > 200 && b > 200, "middle {r} {g} {b}");
    // L is the field's largest |value|, reported on stdout
    let limit: f64 = out
        .split("colour bar ±")
        .nth(1)
        .and_then(|t| t.split_whitespace().next())
        .unwrap()
        .parse()
        .unwrap();
    let expected = largest(&vtp, "MeanCurvature");
    assert!(
        (limit - expected).abs() <= 1e-6 * expected,
        "{limit} vs {expected}"
    );
}

#[test]
fn points_become_splats_and_views_and_ranges_are_honoured() {
    let dir = temp_dir("points");
    let vtp = curvature_of("bunny.xyz", &dir);
    for view in ["x", "y", "z", "20,-30"] {
        let png = dir.join(format!("cloud-{view}.png"));
        let out = ok(&curvkit(&[
            "render",
            s(&vtp),
            "-o",
            s(&png),
            "--view",
            view,
            "--field",
            "GaussianCurvature",
            "--range",
            "2",
        ]));
        assert!(
            out.contains("points") && out.contains("colour bar ±2.0"),
            "{out}"
        );
        let (w, h, rgb) = decode(&png);
        let drawn = covered(&rgb, w, h);
        assert!(drawn > 10_000, "{view}: {drawn}");
    }
}

#[test]
fn bad_options_and_missing_fields_are_clear_errors() {
    let dir = temp_dir("bad");
    let vtp = curvature_of("bunny.ply", &dir);
    let png = dir.join("x.png");
    let run = |extra: &[&str]| {
        let mut args = vec!["render", s(&vtp), "-o", s(&png)];
        args.extend_from_slice(extra);
        curvkit(&args)
    };
    let stderr = |o: &std::process::Output| String::from_utf8_lossy(&o.stderr).into_owned();
    let o = run(&["--field", "Nope"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("no point-data array `Nope`"),
        "{}",
        stderr(&o)
    );
    for bad in [["--size", "10x10"], ["--view", "0,100"], ["--range", "-1"]] {
        let o = run(&bad);
        assert_eq!(o.status.code(), Some(2), "{bad:?}: {}", stderr(&o));
    }
    let o = curvkit(&["render", s(&example("torus.vti")), "-o", s(&png)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!png.exists());
}
