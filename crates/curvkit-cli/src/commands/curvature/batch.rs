//! Several inputs in one call: every input is tried even when one fails, the failures are listed
//! at the end, and `--summary FILE` gets one row per run as CSV or JSON.

use std::path::Path;
use std::time::{Duration, Instant};

use curvkit::CurvatureField;
use curvkit::io::atomic::write_atomically;
use serde_json::{Value, json};

use super::InputKind;
use super::plan::Job;
use crate::failure::{Failure, ForFile};
use crate::summary::{FieldStats, Stats, short};

/// What the summary table keeps of a successful run.
pub struct RunStats {
    method: String,
    samples: usize,
    stats: FieldStats,
}

impl RunStats {
    /// The counts and statistics of `field` (H and K over its valid samples).
    pub fn of(field: &CurvatureField) -> RunStats {
        RunStats {
            method: field.method.clone(),
            samples: field.len(),
            stats: FieldStats::of(field),
        }
    }

    /// The statistics, for the printed summary.
    pub fn stats(&self) -> &FieldStats {
        &self.stats
    }
}

/// One row of the table: a run that succeeded or the failure of one that did not.
struct Row {
    input: String,
    representation: Option<&'static str>,
    seconds: f64,
    result: Result<RunStats, Failure>,
}

/// The columns of the summary table, in order.
const COLUMNS: [&str; 19] = [
    "input",
    "representation",
    "method",
    "samples",
    "valid_samples",
    "h_min",
    "h_p1",
    "h_p50",
    "h_p99",
    "h_max",
    "k_min",
    "k_p1",
    "k_p50",
    "k_p99",
    "k_max",
    "flagged",
    "seconds",
    "status",
    "error",
];

/// Runs every job in order with `run` (a job whose input could not be planned records its
/// failure without running), then writes the summary and reports as [`Table::finish`] does.
pub fn run_all(
    jobs: &[Job],
    summary: Option<&Path>,
    quiet: bool,
    mut run: impl FnMut(&Job, InputKind) -> Result<RunStats, Failure>,
) -> Result<(), Failure> {
    let mut table = Table::new(jobs.len());
    for job in jobs {
        let started = Instant::now();
        let result = job.kind.clone().and_then(|kind| run(job, kind));
        table.record(job, result, started.elapsed());
    }
    table.finish(summary, quiet)
}

/// The runs of one call, in input order.
struct Table {
    rows: Vec<Row>,
}

impl Table {
    fn new(inputs: usize) -> Table {
        Table {
            rows: Vec::with_capacity(inputs),
        }
    }

    /// Records the run of `job`.
    fn record(&mut self, job: &Job, result: Result<RunStats, Failure>, time: Duration) {
        self.rows.push(Row {
            input: job.input.display().to_string(),
            representation: job.kind.as_ref().ok().map(|k: &InputKind| k.name()),
            seconds: time.as_secs_f64(),
            result,
        });
    }

    /// Writes the summary table if asked for, then reports: a single input's failure as it is;
    /// for several, each failure on its own stderr line and one failure that counts them (exit
    /// 2 if one of them was bad usage, 1 otherwise).
    fn finish(self, summary: Option<&Path>, quiet: bool) -> Result<(), Failure> {
        if let Some(path) = summary {
            self.write(path)?;
            if !quiet {
                println!("summary    {}", path.display());
            }
        }
        let total = self.rows.len();
        let mut failures: Vec<Failure> = self
            .rows
            .into_iter()
            .filter_map(|r| r.result.err())
            .collect();
        if total == 1 {
            return failures.pop().map_or(Ok(()), Err);
        }
        if failures.is_empty() {
            return Ok(());
        }
        for failure in &failures {
            eprintln!("curvkit: {failure}");
        }
        let message = format!("{} of {total} inputs failed", failures.len());
        Err(if failures.iter().any(Failure::is_usage) {
            Failure::usage(message)
        } else {
            Failure::message(message)
        })
    }

    /// The table as CSV or JSON by `path`'s extension, written through a temporary file.
    fn write(&self, path: &Path) -> Result<(), Failure> {
        let text = if curvkit::io::extension(path) == "json" {
            let rows: Vec<Value> = self.rows.iter().map(Row::json).collect();
            let mut text = serde_json::to_string_pretty(&rows).for_file(path)?;
            text.push('\n');
            text
        } else {
            let mut text = COLUMNS.join(",");
            text.push('\n');
            for row in &self.rows {
                let cells: Vec<String> = row.cells().iter().map(|c| csv_cell(c)).collect();
                text.push_str(&cells.join(","));
                text.push('\n');
            }
            text
        };
        write_atomically(path, text.as_bytes()).for_file(path)
    }
}

impl Row {
    /// The row's values in [`COLUMNS`] order, as text (empty where there is none).
    fn cells(&self) -> Vec<String> {
        let number = |v: Option<f64>| v.map(short).unwrap_or_default();
        let mut cells = vec![
            self.input.clone(),
            self.representation.unwrap_or_default().to_string(),
        ];
        match &self.result {
            Ok(s) => {
                cells.push(s.method.clone());
                cells.push(s.samples.to_string());
                cells.push(s.stats.valid.to_string());
                for stats in [s.stats.mean, s.stats.gaussian] {
                    cells.extend(quantiles(stats).map(number));
                }
                cells.push(s.stats.flagged.to_string());
            }
            Err(_) => cells.extend(std::iter::repeat_n(String::new(), 14)),
        }
        cells.push(format!("{:.3}", self.seconds));
        match &self.result {
            Ok(_) => cells.extend(["ok".to_string(), String::new()]),
            Err(failure) => cells.extend(["failed".to_string(), failure.to_string()]),
        }
        cells
    }

    /// The row as a JSON object keyed by [`COLUMNS`], numbers as numbers, `null` where there is
    /// none.
    fn json(&self) -> Value {
        let mut object = serde_json::Map::new();
        object.insert("input".into(), json!(self.input));
        object.insert("representation".into(), json!(self.representation));
        let stats = self.result.as_ref().ok();
        object.insert("method".into(), json!(stats.map(|s| &s.method)));
        object.insert("samples".into(), json!(stats.map(|s| s.samples)));
        object.insert("valid_samples".into(), json!(stats.map(|s| s.stats.valid)));
        for (prefix, values) in [
            ("h", stats.and_then(|s| s.stats.mean)),
            ("k", stats.and_then(|s| s.stats.gaussian)),
        ] {
            for (name, value) in ["min", "p1", "p50", "p99", "max"]
                .iter()
                .zip(quantiles(values))
            {
                object.insert(format!("{prefix}_{name}"), json!(value));
            }
        }
        object.insert("flagged".into(), json!(stats.map(|s| s.stats.flagged)));
        object.insert("seconds".into(), json!(self.seconds));
        object.insert(
            "status".into(),
            json!(if stats.is_some() { "ok" } else { "failed" }),
        );
        object.insert(
            "error".into(),
            json!(self.result.as_ref().err().map(ToString::to_string)),
        );
        Value::Object(object)
    }
}

/// min, p1, p50, p99, max, or five `None`s.
fn quantiles(stats: Option<Stats>) -> [Option<f64>; 5] {
    match stats {
        Some(s) => [s.min, s.p1, s.p50, s.p99, s.max].map(Some),
        None => [None; 5],
    }
}

/// A CSV field, quoted when it holds a comma, a quote or a line break (RFC 4180).
fn csv_cell(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

/// `--summary` must end in `.csv` or `.json`: refused before any work otherwise.
pub fn check_summary_extension(path: &Path) -> Result<(), Failure> {
    match curvkit::io::extension(path).as_str() {
        "csv" | "json" => Ok(()),
        other => Err(Failure::usage(format!(
            "--summary {}: the table is written as .csv or .json, not `.{other}`",
            path.display()
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_cells_are_quoted_only_when_needed() {
        assert_eq!(csv_cell("a.vti"), "a.vti");
        assert_eq!(csv_cell("x, y"), "\"x, y\"");
        assert_eq!(csv_cell("say \"no\""), "\"say \"\"no\"\"\"");
    }

    #[test]
    fn every_row_has_a_cell_per_column() {
        let failed = Row {
            input: "a.vti".into(),
            representation: None,
            seconds: 0.5,
            result: Err(Failure::message("broken")),
        };
        let cells = failed.cells();
        assert_eq!(cells.len(), COLUMNS.len());
        assert_eq!(cells[COLUMNS.len() - 2], "failed");
        assert_eq!(failed.json().as_object().unwrap().len(), COLUMNS.len());
    }
}
