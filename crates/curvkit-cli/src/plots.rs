//! PNG plots of a validation run (docs/validation.md): the error of H against the resolution on
//! log–log axes, one picture per representation, with each family's fitted order in its legend,
//! and the estimators' run time against their sample count. Text is set in DejaVu Sans, shipped
//! in `assets/fonts` (Bitstream Vera licence beside it), since a fresh machine may have no font.

use std::path::Path;
use std::sync::OnceLock;

use curvkit::validate::{FamilyResult, Report};
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};

use crate::failure::Failure;

const FONT: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");
const SIZE: (u32, u32) = (1000, 700);

/// Registers the shipped font as "sans-serif" once per process; every call reports whether
/// that worked (a `Once` told only its first caller).
pub fn register_shipped_font() -> Result<(), Failure> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let registered =
        *REGISTERED.get_or_init(|| register_font("sans-serif", FontStyle::Normal, FONT).is_ok());
    if registered {
        Ok(())
    } else {
        Err(Failure::message(
            "the shipped font DejaVuSans.ttf could not be read",
        ))
    }
}

/// The picture files of `report` written into `folder`, with their file names.
pub fn write_plots(report: &Report, folder: &Path) -> Result<Vec<String>, Failure> {
    register_shipped_font()?;
    let mut written = Vec::new();
    for (prefix, file, title) in [
        ("level set", "errors-level-set.png", "Level sets"),
        ("mesh", "errors-mesh.png", "Meshes"),
        ("points", "errors-points.png", "Point clouds"),
    ] {
        let families: Vec<&FamilyResult> = report
            .families
            .iter()
            .filter(|f| f.representation.starts_with(prefix))
            .collect();
        if families.is_empty() {
            continue;
        }
        let path = folder.join(file);
        error_plot(&families, title, &path).map_err(|e| Failure::file(&path, e))?;
        written.push(file.to_string());
    }
    let path = folder.join("timing.png");
    let all: Vec<&FamilyResult> = report.families.iter().collect();
    timing_plot(&all, &path).map_err(|e| Failure::file(&path, e))?;
    written.push("timing.png".into());
    Ok(written)
}

type Plotted = Result<(), Box<dyn std::error::Error>>;

/// The positive (x, y) pairs of a series: log axes cannot show the others.
fn positive(points: impl Iterator<Item = (f64, f64)>) -> Vec<(f64, f64)> {
    points
        .filter(|&(x, y)| x > 0.0 && y > 0.0 && x.is_finite() && y.is_finite())
        .collect()
}

/// A log axis range covering `values`, widened by a quarter decade each side.
fn log_range(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (lo, hi) = values.fold((f64::INFINITY, 0.0f64), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if !(lo.is_finite() && hi > 0.0) {
        return 1e-3..1.0;
    }
    let pad = 10f64.powf(0.25);
    lo / pad..hi * pad
}

fn error_plot(families: &[&FamilyResult], title: &str, path: &Path) -> Plotted {
    let series: Vec<(String, Vec<(f64, f64)>)> = families
        .iter()
        .map(|f| {
            let order = f
                .order
                .map_or(String::new(), |o| format!(" (order {o:.2})"));
            let method = format!("{}, {}{order}", f.representation, f.method);
            let label = format!("{}: {method}", f.shape);
            (label, positive(f.rungs.iter().map(|r| (r.h, r.mean_h))))
        })
        .collect();
    let axes = (
        "h (grid spacing, mean edge length, point spacing)",
        "mean |ΔH|",
    );
    let caption = format!("{title}: mean |ΔH| against resolution");
    log_log_chart(path, SIZE, &caption, axes, &series)
}

fn timing_plot(families: &[&FamilyResult], path: &Path) -> Plotted {
    let series: Vec<(String, Vec<(f64, f64)>)> = families
        .iter()
        .map(|f| {
            let points = f.rungs.iter().map(|r| (r.samples as f64, r.seconds));
            let label = format!("{}: {}, {}", f.shape, f.representation, f.method);
            (label, positive(points))
        })
        .collect();
    let caption = "Estimator run time against sample count";
    log_log_chart(
        path,
        (SIZE.0, SIZE.1 + 300),
        caption,
        ("samples", "seconds"),
        &series,
    )
}

/// A log–log chart of `series` (label, points) written to `path`: axes fitted to the points,
/// a grid, one coloured line with markers per series and the legend.
fn log_log_chart(
    path: &Path,
    size: (u32, u32),
    caption: &str,
    (x_desc, y_desc): (&str, &str),
    series: &[(String, Vec<(f64, f64)>)],
) -> Plotted {
    let xs = log_range(series.iter().flat_map(|s| s.1.iter().map(|p| p.0)));
    let ys = log_range(series.iter().flat_map(|s| s.1.iter().map(|p| p.1)));
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(caption, ("sans-serif", 24))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(75)
        .build_cartesian_2d(xs.log_scale(), ys.log_scale())?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style(("sans-serif", 15))
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .draw()?;
    draw_series(&mut chart, series)?;
    root.present()?;
    Ok(())
}

/// A tick label: plain for 0.01 ≤ |v| < 10⁴ (trailing zeros dropped), else in e-notation.
fn tick(v: f64) -> String {
    if (0.01..1e4).contains(&v.abs()) {
        let text = format!("{v:.3}");
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        format!("{v:.0e}")
    }
}

/// Lines with markers, one colour per series, and the legend.
fn draw_series<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<
        'a,
        DB,
        Cartesian2d<
            plotters::coord::combinators::LogCoord<f64>,
            plotters::coord::combinators::LogCoord<f64>,
        >,
    >,
    series: &[(String, Vec<(f64, f64)>)],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    for (i, (label, points)) in series.iter().enumerate() {
        if points.is_empty() {
            continue;
        }
        let colour = Palette99::pick(i).to_rgba();
        chart
            .draw_series(LineSeries::new(
                points.iter().copied(),
                colour.stroke_width(2),
            ))?
            .label(label.as_str())
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(2)));
        chart.draw_series(
            points
                .iter()
                .map(|&p| plotters::element::Circle::new(p, 4, colour.filled())),
        )?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .label_font(("sans-serif", 13))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
}
