//! `curvkit validate`: every estimator on analytic shapes at a ladder of resolutions, written as
//! `report.md` and `results.csv`, and checked against the stored bounds (docs/validation.md).
//! A broken bound fails the command (exit code 1), so CI catches an accuracy regression.

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Args;
use curvkit::io::atomic::write_atomically;
use curvkit::validate::{self, Bounds, Mode, Violation};

use crate::failure::{Failure, ForFile};

#[derive(Debug, Args)]
pub struct ValidateArgs {
    /// The quick ladder (three coarse rungs per family, seconds): what CI runs.
    #[arg(long)]
    pub quick: bool,
    /// Folder for report.md, results.csv and detection.csv (created when missing).
    #[arg(short, long, value_name = "DIR", default_value = "validation")]
    pub output: PathBuf,
    /// Bounds file to check against instead of the stored one (the format of
    /// crates/curvkit/src/validate/bounds.json).
    #[arg(long, value_name = "FILE")]
    pub bounds: Option<PathBuf>,
}

pub fn run(args: &ValidateArgs, quiet: bool) -> Result<(), Failure> {
    let mode = if args.quick { Mode::Quick } else { Mode::Full };
    let bounds = match &args.bounds {
        Some(path) => {
            let text = std::fs::read_to_string(path).for_file(path)?;
            Bounds::parse(&text).for_file(path)?
        }
        None => Bounds::stored().map_err(Failure::message)?,
    };
    std::fs::create_dir_all(&args.output).for_file(&args.output)?;
    let start = Instant::now();
    let report = validate::run(mode, |family| {
        if !quiet {
            let finest = family.rungs.last();
            eprintln!(
                "{}: mean |ΔH| {:.2e} at h = {:.4}{}",
                family.name,
                finest.map_or(f64::NAN, |r| r.mean_h),
                finest.map_or(f64::NAN, |r| r.h),
                family
                    .order
                    .map_or(String::new(), |o| format!(", order {o:.2}"))
            );
        }
    })
    .map_err(Failure::message)?;
    let violations = bounds.check(&report);
    let header = format!(
        "curvkit {}, {} families, {:.1} s with {} threads available.",
        env!("CARGO_PKG_VERSION"),
        report.families.len(),
        start.elapsed().as_secs_f64(),
        std::thread::available_parallelism().map_or(1, |n| n.get())
    );
    write(&args.output.join("results.csv"), report.csv().as_bytes())?;
    write(
        &args.output.join("detection.csv"),
        report.detection_csv().as_bytes(),
    )?;
    write(
        &args.output.join("report.md"),
        report.markdown(&violations, &header).as_bytes(),
    )?;
    let pictures = crate::plots::write_plots(&report, &args.output)?;
    if !quiet {
        println!(
            "{header} Wrote {}: report.md, results.csv, detection.csv, {}.",
            args.output.display(),
            pictures.join(", ")
        );
    }
    if violations.is_empty() {
        return Ok(());
    }
    for v in &violations {
        eprintln!("curvkit: out of bounds: {v}");
    }
    let checked = report.families.len() + report.detection.iter().filter(|r| r.default).count();
    Err(Failure::message(format!(
        "{} of {checked} families and detection rows out of their bounds",
        count_families(&violations),
    )))
}

fn count_families(violations: &[Violation]) -> usize {
    let mut names: Vec<&str> = violations.iter().map(|v| v.family.as_str()).collect();
    names.dedup();
    names.len()
}

fn write(path: &Path, bytes: &[u8]) -> Result<(), Failure> {
    write_atomically(path, bytes).for_file(path)
}
