//! `curvkit detect`: curvature, feature flags, surface types and refinement regions of a surface
//! file, written as a `.vtp`/`.ply` with the per-sample results, a regions JSON and optionally a
//! `.vtu` of the refinement boxes.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::{Args, ValueEnum};
use curvkit::classify::{SurfaceType, Threshold};
use curvkit::detect::{DetectOptions, DetectParams, Detection, detect};
use curvkit::{CurvatureField, Progress};

use super::curvature::{self, CurvatureArgs, batch, plan};
use crate::failure::{Failure, ForFile};
use crate::output;
use crate::progress::BarProgress;
use crate::summary::{Summary, number, short};
use curvkit::io::atomic::temporary_path;

#[derive(Debug, Args)]
pub struct DetectArgs {
    #[command(flatten)]
    pub curvature: CurvatureArgs,
    /// Which detector flags features.
    #[arg(
        long,
        value_enum,
        default_value_t,
        value_name = "DETECTOR",
        help_heading = "Detection"
    )]
    pub detector: DetectorArg,
    /// Curvature detector: an absolute threshold T in inverse world units, flagging |H| > T or
    /// |K| > T² (ViennaLS's DetectFeatures rule), or `auto` for one derived from the field (see
    /// docs/detection.md).
    #[arg(long, value_name = "T|auto", value_parser = parse_threshold, conflicts_with = "cells",
          help_heading = "Detection")]
    pub threshold: Option<ThresholdArg>,
    /// Curvature detector: flag where the smallest radius of curvature spans fewer than N sample
    /// spacings, max(|κ1|, |κ2|) > 1/(N·Δx) (the default rule, N = 4). Δx is the grid spacing,
    /// the median mesh edge or the median nearest-neighbour distance. The regions' suggested
    /// spacing 1/(N·max|κ|) uses the same N.
    #[arg(long, value_name = "N", help_heading = "Detection")]
    pub cells: Option<f64>,
    /// Curvature detector with --threshold: test |H| > T only, without |K| > T².
    #[arg(long, help_heading = "Detection")]
    pub no_gaussian_test: bool,
    /// Normal-angle detector: the largest angle between neighbouring normals that is not a
    /// feature, degrees in (0, 180) [default: 30].
    #[arg(long, value_name = "DEG", help_heading = "Detection")]
    pub angle: Option<f64>,
    /// Normal-angle detector on level sets: the edge of the box of grid points compared, 3 or 5
    /// [default: 3].
    #[arg(long = "box", value_name = "EDGE", help_heading = "Detection")]
    pub box_size: Option<usize>,
    /// Surface types: |H| (and the smaller |κ| for K) at most this counts as zero, inverse world
    /// units [default: 1/(10⁴·Δx), see --flat-cells].
    #[arg(
        long,
        value_name = "EPS",
        conflicts_with = "flat_cells",
        help_heading = "Detection"
    )]
    pub flat_tolerance: Option<f64>,
    /// Surface types: a radius of curvature longer than N sample spacings counts as straight
    /// [default: 10000].
    #[arg(long, value_name = "N", help_heading = "Detection")]
    pub flat_cells: Option<f64>,
    /// Regions: drop components with fewer flagged samples than this.
    #[arg(
        long,
        default_value_t = 1,
        value_name = "SAMPLES",
        help_heading = "Regions"
    )]
    pub min_region: usize,
    /// Regions: grow every region by this distance, world units.
    #[arg(
        long,
        default_value_t = 0.0,
        value_name = "M",
        help_heading = "Regions"
    )]
    pub margin: f64,
    /// Boxes: the smallest fraction of tagged cells in a box.
    #[arg(
        long,
        default_value_t = 0.7,
        value_name = "FRACTION",
        help_heading = "Regions"
    )]
    pub box_efficiency: f64,
    /// Boxes: the largest box edge, in cells of the refined level (a multiple of the blocking
    /// factor).
    #[arg(
        long,
        default_value_t = 64,
        value_name = "CELLS",
        help_heading = "Regions"
    )]
    pub max_box_size: u32,
    /// Boxes: box corners and sizes on the refined level are multiples of this.
    #[arg(
        long,
        default_value_t = 8,
        value_name = "CELLS",
        help_heading = "Regions"
    )]
    pub blocking_factor: u32,
    /// Boxes: the refinement ratio between the base level and the refined one.
    #[arg(
        long,
        default_value_t = 2,
        value_name = "RATIO",
        help_heading = "Regions"
    )]
    pub ratio: u32,
    /// Boxes of meshes and point clouds: the cell size of the base index space, world units
    /// [default: the median sample spacing].
    #[arg(long, value_name = "DX", help_heading = "Regions")]
    pub base_spacing: Option<f64>,
    /// Where to write the regions, as JSON (schema: docs/regions.schema.json); with -O DIR,
    /// DIR/INPUT.regions.json.
    #[arg(
        long,
        value_name = "FILE",
        help_heading = "Regions",
        conflicts_with = "output_dir"
    )]
    pub regions: Option<PathBuf>,
    /// Where to write the refinement boxes as a VTK unstructured grid (.vtu) to overlay in
    /// ParaView; with -O DIR, always DIR/INPUT.boxes.vtu.
    #[arg(
        long,
        value_name = "FILE",
        help_heading = "Regions",
        conflicts_with = "output_dir"
    )]
    pub boxes: Option<PathBuf>,
}

/// The detectors `--detector` selects.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum DetectorArg {
    /// Curvature rule (Lenz et al. 2023): large |H| or |K|, or a radius of curvature below
    /// --cells sample spacings.
    #[default]
    Curvature,
    /// The normal-angle baseline (chapter §3.5): a neighbour's normal differs by more than
    /// --angle.
    NormalAngle,
}

/// A parsed `--threshold`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ThresholdArg {
    Value(f64),
    Auto,
}

fn parse_threshold(text: &str) -> Result<ThresholdArg, String> {
    if text.eq_ignore_ascii_case("auto") {
        return Ok(ThresholdArg::Auto);
    }
    let t: f64 = text
        .parse()
        .map_err(|_| format!("`{text}` is neither a number nor `auto`"))?;
    if t.is_finite() && t > 0.0 {
        Ok(ThresholdArg::Value(t))
    } else {
        Err(format!("must be a positive curvature, got {text}"))
    }
}

impl DetectArgs {
    /// The library's parameters, checked by [`DetectOptions::params`] (which the Python module
    /// shares); a refused combination is a usage error.
    fn params(&self) -> Result<DetectParams, Failure> {
        let options = DetectOptions {
            normal_angle: self.detector == DetectorArg::NormalAngle,
            threshold: self.threshold.map(|t| match t {
                ThresholdArg::Value(t) => Threshold::Absolute(t),
                ThresholdArg::Auto => Threshold::Auto,
            }),
            cells: self.cells,
            gaussian_test: !self.no_gaussian_test,
            angle: self.angle,
            box_size: self.box_size,
            flat_tolerance: self.flat_tolerance,
            flat_cells: self.flat_cells,
            min_region: self.min_region,
            margin: self.margin,
            box_efficiency: self.box_efficiency,
            max_box_size: self.max_box_size,
            blocking_factor: self.blocking_factor,
            ratio: self.ratio,
            base_spacing: self.base_spacing,
        };
        options.params().map_err(|e| match e {
            curvkit::Error::InvalidParameter { name, message } => {
                let flag = match name {
                    "gaussian_test" => "no-gaussian-test".to_string(),
                    other => other.replace('_', "-"),
                };
                Failure::usage(format!("--{flag}: {message}"))
            }
            other => Failure::usage(other),
        })
    }
}

/// An output file written under its temporary name (`.NAME.curvkit-PID.tmp`, which a later run
/// recognises and removes if this one is killed) and renamed into place only when every output
/// of the run has been written, so that a failure leaves nothing half-written.
struct Staged {
    target: PathBuf,
    partial: PathBuf,
}

impl Staged {
    fn new(target: &Path) -> Result<Staged, Failure> {
        let partial = temporary_path(target, std::process::id()).for_file(target)?;
        Ok(Staged {
            target: target.to_path_buf(),
            partial,
        })
    }
}

/// Renames every staged file into place, or removes them all when `written` failed.
fn commit(staged: &[Staged], written: Result<(), Failure>) -> Result<(), Failure> {
    let result = written.and_then(|()| {
        staged.iter().try_for_each(|s| {
            std::fs::rename(&s.partial, &s.target).map_err(|e| Failure::file(&s.target, e))
        })
    });
    if result.is_err() {
        for s in staged {
            let _ = std::fs::remove_file(&s.partial);
        }
    }
    result
}

/// The outputs of one input: the field, the regions and, if asked for, the boxes. With `-O DIR`
/// they are named after the input: `a.vti.vtp`, `a.vti.regions.json`, `a.vti.boxes.vtu`.
fn outputs_of(args: &DetectArgs, input: &Path) -> Vec<PathBuf> {
    let c = &args.curvature;
    match (&c.output, &c.output_dir) {
        (Some(field), _) => [
            Some(field.clone()),
            args.regions.clone(),
            args.boxes.clone(),
        ]
        .into_iter()
        .flatten()
        .collect(),
        (None, Some(folder)) => [".vtp", ".regions.json", ".boxes.vtu"]
            .iter()
            .map(|suffix| curvature::named_after(folder, input, suffix))
            .collect(),
        (None, None) => Vec::new(),
    }
}

pub fn run(args: &DetectArgs, quiet: bool) -> Result<(), Failure> {
    let params = args.params()?;
    if args.curvature.output.is_some() && args.regions.is_none() {
        return Err(Failure::usage(
            "-o needs --regions FILE too (or write everything to a folder with -O DIR)",
        ));
    }
    if let Some(path) = &args.boxes {
        if !curvkit::io::extension(path).eq_ignore_ascii_case("vtu") {
            return Err(Failure::usage(format!(
                "{}: refinement boxes are written as a VTK unstructured grid: name it .vtu",
                path.display()
            )));
        }
    }
    let jobs = plan::plan(&args.curvature, |input| outputs_of(args, input))?;
    batch::run_all(
        &jobs,
        args.curvature.summary.as_deref(),
        quiet,
        |job, kind| run_one(args, &params, job, kind, quiet),
    )
}

/// One input of `curvkit detect`: estimate, detect, write every output or none, print.
fn run_one(
    args: &DetectArgs,
    params: &DetectParams,
    job: &plan::Job,
    kind: curvature::InputKind,
    quiet: bool,
) -> Result<batch::RunStats, Failure> {
    let curvature_args = job.args(&args.curvature, kind);
    let staged: Vec<Staged> = job
        .outputs
        .iter()
        .map(|o| Staged::new(o))
        .collect::<Result<_, _>>()?;
    let progress = BarProgress::new(!quiet);
    let outcome = curvature::estimate(&curvature_args, kind, &progress)?;
    let input = &job.input;
    progress.spinner("detecting");
    let start = Instant::now();
    // a parameter the library refuses (a margin of −1, an efficiency of 2) is bad usage
    let detection = detect(&outcome.field, params).map_err(|e| match e {
        curvkit::Error::InvalidParameter { .. } => Failure::usage(e),
        other => Failure::file(input, other),
    })?;
    let detect_time = start.elapsed();
    progress.finish();
    let mut field = outcome.field;
    detection.label(&mut field);
    progress.spinner("writing");
    let start = Instant::now();
    let vtk = curvature_args.vtk.options();
    let written = (|| {
        let field_out = &staged[0];
        output::field_writer(&field_out.target)?(&field_out.partial, &field, &vtk)
            .for_file(&field_out.target)?;
        let regions_out = &staged[1];
        curvkit::io::regions::write_regions_json(&regions_out.partial, &detection.regions)
            .for_file(&regions_out.target)?;
        if let Some(boxes) = staged.get(2) {
            curvkit::io::vtk::write_boxes_vtu(&boxes.partial, &detection.regions, &vtk)
                .for_file(&boxes.target)?;
        }
        Ok(())
    })();
    commit(&staged, written)?;
    progress.finish();
    let write_time = start.elapsed();
    let run = batch::RunStats::of(&field);
    if !quiet {
        let mut summary = Summary::new(
            &field,
            run.stats(),
            outcome.input,
            staged[0].target.display().to_string(),
        );
        summary.timings = outcome.timings;
        summary.timings.push(("detect", detect_time));
        summary.timings.push(("write", write_time));
        print!("{}", summary.render());
        print!(
            "{}",
            render_detection(&field, &detection, args, &job.outputs)
        );
    }
    Ok(run)
}

/// A coordinate or length for the summary: four significant decimals, without trailing zeros
/// (0.1 rather than 0.10000000000000003), or scientific notation outside 10⁻³ … 10⁶.
fn coordinate(v: f64) -> String {
    if v == 0.0 || (1e-3..1e6).contains(&v.abs()) {
        let text = format!("{v:.4}");
        let text = text.trim_end_matches('0').trim_end_matches('.');
        if text == "-0" {
            "0".into()
        } else {
            text.into()
        }
    } else {
        format!("{v:.3e}")
    }
}

/// The detection part of the summary: flagged fraction, surface types, regions and boxes.
fn render_detection(
    field: &CurvatureField,
    detection: &Detection,
    args: &DetectArgs,
    outputs: &[PathBuf],
) -> String {
    let mut out = String::new();
    let features = &detection.features;
    let rule = match (&features.rule, features.spacing) {
        (curvkit::classify::FeatureRule::LargestPrincipal, Some(h)) => format!(
            "max(|κ1|, |κ2|) > {} = 1/(N·Δx), Δx = {}",
            number(features.threshold),
            short(h)
        ),
        (curvkit::classify::FeatureRule::MeanOrGaussian { gaussian_test }, _) => format!(
            "|H| > {t}{}",
            if *gaussian_test {
                format!(" or |K| > {}²", number(features.threshold))
            } else {
                String::new()
            },
            t = number(features.threshold)
        ),
        (curvkit::classify::FeatureRule::NormalAngle, _) => {
            format!(
                "a neighbour's normal more than {}° away",
                short(features.threshold)
            )
        }
        (_, None) => format!("threshold {}", number(features.threshold)),
    };
    let detector = match args.detector {
        DetectorArg::Curvature => "curvature",
        DetectorArg::NormalAngle => "normal-angle",
    };
    let _ = writeln!(out, "detector   {detector}: {rule}");
    let n = field.len().max(1);
    let _ = writeln!(
        out,
        "features   {} of {} samples ({:.2} %)",
        features.flagged,
        field.len(),
        100.0 * features.flagged as f64 / n as f64
    );
    let counts = detection.types.counts();
    let types: Vec<String> = SurfaceType::NAMES
        .iter()
        .zip(counts)
        .filter(|(_, c)| *c > 0)
        .map(|((_, name), c)| format!("{name} {c}"))
        .collect();
    let _ = writeln!(out, "types      {}", types.join(", "));
    let regions = &detection.regions;
    let _ = writeln!(out, "regions    {}", regions.regions.len());
    const SHOWN: usize = 20;
    for r in regions.regions.iter().take(SHOWN) {
        let spacing = r.suggested_spacing.map_or("none".to_string(), |s| {
            format!("{} (+{} levels)", coordinate(s), r.level)
        });
        let _ = writeln!(
            out,
            "  #{:<4} {:>8} flagged  [{}, {}, {}]–[{}, {}, {}]  max|H| {}  max|K| {}  spacing {spacing}",
            r.id,
            r.flagged,
            coordinate(r.lower[0]),
            coordinate(r.lower[1]),
            coordinate(r.lower[2]),
            coordinate(r.upper[0]),
            coordinate(r.upper[1]),
            coordinate(r.upper[2]),
            number(r.max_abs_mean),
            number(r.max_abs_gaussian),
        );
    }
    if regions.regions.len() > SHOWN {
        let _ = writeln!(
            out,
            "  … {} more in {}",
            regions.regions.len() - SHOWN,
            outputs[1].display()
        );
    }
    let _ = writeln!(
        out,
        "boxes      {} on the refined level (ratio {}, blocking factor {}, efficiency ≥ {})",
        regions.boxes.len(),
        args.ratio,
        args.blocking_factor,
        args.box_efficiency
    );
    if !regions.tiles.is_empty() {
        let _ = writeln!(out, "tiles      {} of 8³ to refine", regions.tiles.len());
    }
    let _ = writeln!(out, "regions to {}", outputs[1].display());
    if let Some(boxes) = outputs.get(2) {
        let _ = writeln!(out, "boxes to   {}", boxes.display());
    }
    out
}
