//! `curvkit render`: a PNG picture of a curvkit output (`.vtp` mesh or points, `.ply` mesh)
//! coloured by one of its fields, with a labelled colour bar, feature markers and, from a
//! `--regions` file, the refinement boxes; headless (crate::raster).

use std::path::{Path, PathBuf};

use clap::Args;
use curvkit::io::atomic::write_atomically;
use curvkit::io::mesh_formats::read_mesh;
use curvkit::io::vtk::{DataArray, read_poly_data};
use curvkit::{Vec3, detect};
use plotters::prelude::*;

use crate::failure::{Failure, ForFile};
use crate::raster::{BAR_MARGIN, BoxCorners, Image, Scene, View, diverging, render};

#[derive(Debug, Args)]
pub struct RenderArgs {
    /// A curvkit output: .vtp (mesh or points) or .ply (mesh).
    #[arg(value_name = "INPUT")]
    pub input: PathBuf,
    /// The picture, .png.
    #[arg(short, long, value_name = "FILE")]
    pub output: PathBuf,
    /// The point-data array that colours the surface. Default MeanCurvature when the file
    /// has it, else a plain grey surface.
    #[arg(long, value_name = "NAME")]
    pub field: Option<String>,
    /// Where the camera looks from: iso, x, y, z (from the positive axis) or AZ,EL in degrees
    /// (azimuth about z from +x, elevation above the xy plane).
    #[arg(long, default_value = "iso", value_name = "VIEW")]
    pub view: String,
    /// Image size in pixels, WxH (the colour bar takes the right 170 pixels).
    #[arg(long, default_value = "1000x700", value_name = "WxH")]
    pub size: String,
    /// The colour map's ends are ±LIMIT. Default the field's largest |value|, so the bar spans
    /// its whole range; give a smaller one to see detail next to large outliers.
    #[arg(long, value_name = "LIMIT")]
    pub range: Option<f64>,
    /// A regions JSON of `curvkit detect --regions`: its boxes are drawn as outlines.
    #[arg(long, value_name = "FILE")]
    pub regions: Option<PathBuf>,
}

/// A parsed `--view`.
fn parse_view(text: &str) -> Result<View, Failure> {
    let view = |azimuth, elevation| View { azimuth, elevation };
    match text {
        "iso" => Ok(view(-60.0, 30.0)),
        "x" => Ok(view(0.0, 0.0)),
        "y" => Ok(view(90.0, 0.0)),
        "z" => Ok(view(-90.0, 90.0)),
        _ => {
            let v = crate::commands::parse_vec2(text)
                .map_err(|e| Failure::usage(format!("--view: {e} (or iso, x, y, z)")))?;
            if !(-90.0..=90.0).contains(&v[1]) {
                return Err(Failure::usage(
                    "--view: elevation must be in [-90, 90] degrees",
                ));
            }
            Ok(view(v[0], v[1]))
        }
    }
}

/// A parsed `--size`.
fn parse_size(text: &str) -> Result<(u32, u32), Failure> {
    let bad = || Failure::usage(format!("--size: expected WxH in pixels, got `{text}`"));
    let (w, h) = text.split_once(['x', 'X']).ok_or_else(bad)?;
    let (w, h): (u32, u32) = (
        w.trim().parse().map_err(|_| bad())?,
        h.trim().parse().map_err(|_| bad())?,
    );
    if !(BAR_MARGIN + 100..=8192).contains(&w) || !(100..=8192).contains(&h) {
        return Err(Failure::usage(format!(
            "--size: width must be in {}..=8192 and height in 100..=8192 pixels",
            BAR_MARGIN + 100
        )));
    }
    Ok((w, h))
}

/// What a file gives the scene: points, triangles, normals and its scalar point-data arrays.
struct Loaded {
    positions: Vec<Vec3>,
    triangles: Vec<[u32; 3]>,
    normals: Option<Vec<Vec3>>,
    arrays: Vec<(String, Vec<f64>)>,
}

fn load_vtp(path: &Path) -> Result<Loaded, Failure> {
    let data = read_poly_data(path).for_file(path)?;
    let normals = data.normals().map(DataArray::vectors);
    let arrays = data
        .point_data
        .iter()
        .filter(|a| a.components == 1)
        .map(|a| (a.name.clone(), a.values.clone()))
        .collect();
    Ok(Loaded {
        positions: data.points,
        triangles: data.triangles,
        normals,
        arrays,
    })
}

fn load_ply(path: &Path) -> Result<Loaded, Failure> {
    let mesh = read_mesh(path, Default::default()).for_file(path)?;
    let arrays = mesh
        .vertex_properties
        .iter()
        .map(|f| (f.name.clone(), f.values.clone()))
        .collect();
    Ok(Loaded {
        positions: mesh.positions,
        triangles: mesh.faces,
        normals: mesh.normals,
        arrays,
    })
}

/// The scene of a curvkit output file and the name of its colouring field.
fn read_scene(path: &Path, field: Option<&str>) -> Result<(Scene, Option<String>), Failure> {
    let wanted = field.unwrap_or(curvkit::io::vtk::names::MEAN);
    let Loaded {
        positions,
        triangles,
        normals,
        arrays,
    } = match curvkit::io::extension(path).as_str() {
        "vtp" => load_vtp(path)?,
        "ply" => load_ply(path)?,
        _ => {
            return Err(Failure::usage(format!(
                "{}: render reads curvkit's .vtp and .ply outputs",
                path.display()
            )));
        }
    };
    if positions.is_empty() {
        return Err(Failure::file(path, "holds no point to draw"));
    }
    let n = positions.len();
    if triangles.iter().flatten().any(|&i| i as usize >= n) {
        return Err(Failure::file(
            path,
            "a triangle names a point the file does not have",
        ));
    }
    if let Some((name, _)) = arrays.iter().find(|(_, v)| v.len() != n) {
        return Err(Failure::file(
            path,
            format!("the point-data array `{name}` does not have one value per point"),
        ));
    }
    let normals = normals.filter(|v| v.len() == n);
    let find = |name: &str| {
        arrays
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.clone())
    };
    let values = find(wanted);
    if values.is_none() && field.is_some() {
        let names: Vec<&str> = arrays.iter().map(|(n, _)| n.as_str()).collect();
        return Err(Failure::file(
            path,
            format!(
                "has no point-data array `{wanted}` (it has: {})",
                names.join(", ")
            ),
        ));
    }
    let markers = find(detect::FEATURE_MARKERS)
        .map(|m| m.iter().map(|&v| v > 0.5).collect())
        .unwrap_or_default();
    let name = values.as_ref().map(|_| wanted.to_string());
    Ok((
        Scene {
            positions,
            triangles,
            normals,
            values,
            markers,
            boxes: Vec::new(),
        },
        name,
    ))
}

/// The boxes of a regions JSON (`boxes[].world_lower`, `world_upper`).
fn read_boxes(path: &Path) -> Result<Vec<BoxCorners>, Failure> {
    let text = std::fs::read_to_string(path).for_file(path)?;
    let json: serde_json::Value = serde_json::from_str(&text).for_file(path)?;
    let corner = |b: &serde_json::Value, key: &str| -> Option<[f64; 3]> {
        let c = b.get(key)?.as_array()?;
        let v: Vec<f64> = c.iter().filter_map(|x| x.as_f64()).collect();
        (v.len() == 3).then(|| [v[0], v[1], v[2]])
    };
    let boxes = json
        .get("boxes")
        .and_then(|b| b.as_array())
        .ok_or_else(|| Failure::file(path, "is no regions file: it has no `boxes` array"))?;
    boxes
        .iter()
        .map(|b| {
            Ok((
                corner(b, "world_lower")
                    .ok_or_else(|| Failure::file(path, "a box has no world_lower"))?,
                corner(b, "world_upper")
                    .ok_or_else(|| Failure::file(path, "a box has no world_upper"))?,
            ))
        })
        .collect()
}

pub fn run(args: &RenderArgs, quiet: bool) -> Result<(), Failure> {
    let view = parse_view(&args.view)?;
    let size = parse_size(&args.size)?;
    if let Some(r) = args.range
        && !(r.is_finite() && r > 0.0)
    {
        return Err(Failure::usage("--range: must be a positive number"));
    }
    let (mut scene, field) = read_scene(&args.input, args.field.as_deref())?;
    if let Some(regions) = &args.regions {
        scene.boxes = read_boxes(regions)?;
    }
    let (min, max) = scene.values.as_ref().map_or((0.0, 0.0), |v| {
        v.iter()
            .filter(|x| x.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
                (lo.min(x), hi.max(x))
            })
    });
    let largest = min.abs().max(max.abs());
    let limit = args
        .range
        .unwrap_or(if largest.is_finite() && largest > 0.0 {
            largest
        } else {
            1.0
        });
    crate::plots::register_shipped_font()?;
    let mut image = render(&scene, view, size, limit);
    if let Some(name) = &field {
        colour_bar(&mut image, name, limit, (min, max))
            .map_err(|e| Failure::file(&args.output, e))?;
    }
    let png = encode_png(&image).map_err(|e| Failure::file(&args.output, e))?;
    write_atomically(&args.output, &png).for_file(&args.output)?;
    if !quiet {
        let what = if scene.triangles.is_empty() {
            format!("{} points", scene.positions.len())
        } else {
            format!("{} triangles", scene.triangles.len())
        };
        match &field {
            Some(name) => println!(
                "rendered {what}, {name} in [{min:.6e}, {max:.6e}], colour bar ±{limit:.6e} → {}",
                args.output.display()
            ),
            None => println!("rendered {what}, no field → {}", args.output.display()),
        }
    }
    Ok(())
}

/// The colour bar in the right margin: the map from −limit (bottom) to +limit (top), the
/// field's name, the ends and zero labelled, and the field's own range beneath.
fn colour_bar(
    image: &mut Image,
    name: &str,
    limit: f64,
    range: (f64, f64),
) -> Result<(), Box<dyn std::error::Error>> {
    let (w, h) = (image.width, image.height);
    let (x0, x1) = (w - BAR_MARGIN + 20, w - BAR_MARGIN + 50);
    let (y0, y1) = (60u32, h - 70);
    for y in y0..=y1 {
        let t = 1.0 - 2.0 * f64::from(y - y0) / f64::from(y1 - y0);
        let c = diverging(t).map(|v| v.round() as u8);
        for x in x0..=x1 {
            let i = 3 * (x + w * y) as usize;
            image.rgb[i..i + 3].copy_from_slice(&c);
        }
    }
    let root = BitMapBackend::with_buffer(&mut image.rgb, (w, h)).into_drawing_area();
    let style = ("sans-serif", 16).into_font().color(&BLACK);
    let label_x = (x1 + 6) as i32;
    root.draw_text(
        name,
        &("sans-serif", 17).into_font().color(&BLACK),
        ((w - BAR_MARGIN + 10) as i32, 25),
    )?;
    for (value, y) in [(limit, y0), (0.0, (y0 + y1) / 2), (-limit, y1)] {
        root.draw_text(&format!("{value:.3e}"), &style, (label_x, y as i32 - 8))?;
    }
    let small = ("sans-serif", 13).into_font().color(&BLACK);
    root.draw_text(
        &format!("min {:.3e}", range.0),
        &small,
        ((w - BAR_MARGIN + 10) as i32, (h - 50) as i32),
    )?;
    root.draw_text(
        &format!("max {:.3e}", range.1),
        &small,
        ((w - BAR_MARGIN + 10) as i32, (h - 32) as i32),
    )?;
    root.present()?;
    Ok(())
}

fn encode_png(image: &Image) -> Result<Vec<u8>, png::EncodingError> {
    let mut bytes = Vec::new();
    let mut encoder = png::Encoder::new(&mut bytes, image.width, image.height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.write_header()?.write_image_data(&image.rgb)?;
    Ok(bytes)
}
