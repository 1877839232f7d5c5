//! Writing a validation run: `results.csv` (one row per rung) and `report.md` (a table per
//! representation, the orders, the bounds' verdict).

use std::fmt::Write as _;

use super::{Report, Violation};

/// Header of `results.csv`.
const CSV_HEADER: &str = "family,shape,representation,method,h,samples,invalid,mean_h,max_h,\
mean_k,max_k,max_k1,max_k2,mean_direction_degrees,order,seconds,samples_per_second";

impl Report {
    /// One CSV row per rung (the family's order repeated on each of its rows).
    pub fn csv(&self) -> String {
        let mut out = String::from(CSV_HEADER);
        out.push('\n');
        for f in &self.families {
            for r in &f.rungs {
                let _ = writeln!(
                    out,
                    "{},{},{},{},{},{},{},{:e},{:e},{:e},{:e},{:e},{:e},{},{},{:.6},{:.1}",
                    quote(&f.name),
                    quote(f.shape),
                    quote(f.representation),
                    quote(&f.method),
                    r.h,
                    r.samples,
                    r.invalid,
                    r.mean_h,
                    r.max_h,
                    r.mean_k,
                    r.max_k,
                    r.max_k1,
                    r.max_k2,
                    optional(r.mean_direction_degrees, 4, ""),
                    optional(f.order, 3, ""),
                    r.seconds,
                    r.samples_per_second(),
                );
            }
        }
        out
    }

    /// The feature-detection table, one CSV row per shape, representation and detector.
    pub fn detection_csv(&self) -> String {
        let mut out = String::from(
            "shape,representation,detector,default,precision,recall,flagged_fraction\n",
        );
        for r in &self.detection {
            let _ = writeln!(
                out,
                "{},{},{},{},{:.4},{:.4},{:.4}",
                quote(&r.shape),
                quote(r.representation),
                quote(&r.detector),
                r.default,
                r.score.precision,
                r.score.recall,
                r.score.flagged_fraction
            );
        }
        out
    }

    /// The detection section of the report: per shape and representation, precision / recall
    /// of each detector.
    fn detection_markdown(&self, out: &mut String) {
        let mut detectors: Vec<&str> = Vec::new();
        for r in &self.detection {
            if !detectors.contains(&r.detector.as_str()) {
                detectors.push(&r.detector);
            }
        }
        let _ = writeln!(
            out,
            "\n## Feature detection\n\nPrecision / recall of each detector at spacing h = {} \
             (recall: valid samples within h of an exact edge or corner that are flagged; \
             precision: flagged samples within 3h of one; docs/detection.md). The defaults are \
             the curvature rule with N = 4 and the normal angle 30°.\n",
            super::DETECTION_SPACING
        );
        let _ = writeln!(
            out,
            "| shape | representation | {} |",
            detectors.join(" | ")
        );
        let _ = writeln!(out, "|---|---|{}", "---|".repeat(detectors.len()));
        let mut keys: Vec<(&str, &str)> = Vec::new();
        for r in &self.detection {
            if !keys.contains(&(r.shape.as_str(), r.representation)) {
                keys.push((&r.shape, r.representation));
            }
        }
        for (shape, representation) in keys {
            let cells: Vec<String> = detectors
                .iter()
                .map(|d| {
                    self.detection
                        .iter()
                        .find(|r| {
                            r.shape == shape
                                && r.representation == representation
                                && r.detector == *d
                        })
                        .map_or("–".into(), |r| {
                            format!("{:.2} / {:.2}", r.score.precision, r.score.recall)
                        })
                })
                .collect();
            let _ = writeln!(
                out,
                "| {shape} | {representation} | {} |",
                cells.join(" | ")
            );
        }
    }

    /// The Markdown report: per family its rungs, order and speed, then the verdict of the
    /// bounds (`violations`, empty when every bound holds).
    pub fn markdown(&self, violations: &[Violation], header: &str) -> String {
        let mut out = String::new();
        let _ = writeln!(out, "# curvkit validation ({} mode)\n", self.mode.name());
        if !header.is_empty() {
            let _ = writeln!(out, "{header}\n");
        }
        let _ = writeln!(
            out,
            "Errors are absolute against the exact curvature at the closest surface point; the \
             shapes have unit size (sphere R = 1, torus 1 / 0.4). h is the grid spacing, the mean \
             edge length or the mean point spacing. The order is the slope of log(mean |ΔH|) \
             against log(h). Times are the estimator's alone.\n"
        );
        let _ = writeln!(
            out,
            "| family | h | samples | mean \\|ΔH\\| | max \\|ΔH\\| | mean \\|ΔK\\| | max \\|ΔK\\| | \
             direction (°) | samples/s |"
        );
        let _ = writeln!(out, "|---|---|---|---|---|---|---|---|---|");
        for f in &self.families {
            for (i, r) in f.rungs.iter().enumerate() {
                let name = if i == 0 {
                    format!(
                        "**{}**{}",
                        f.name,
                        f.order
                            .map_or(String::new(), |o| format!(" (order {o:.2})"))
                    )
                } else {
                    String::new()
                };
                let _ = writeln!(
                    out,
                    "| {name} | {:.4} | {} | {:.2e} | {:.2e} | {:.2e} | {:.2e} | {} | {:.2e} |",
                    r.h,
                    r.samples - r.invalid,
                    r.mean_h,
                    r.max_h,
                    r.mean_k,
                    r.max_k,
                    optional(r.mean_direction_degrees, 2, "–"),
                    r.samples_per_second(),
                );
            }
        }
        self.detection_markdown(&mut out);
        let _ = writeln!(out, "\n## Bounds\n");
        if violations.is_empty() {
            let _ = writeln!(out, "Every family is within its stored bounds.");
        } else {
            for v in violations {
                let _ = writeln!(out, "- **out of bounds:** {v}");
            }
        }
        out
    }
}

/// `value` with `digits` decimals, or `missing` (blank in the CSV, a dash in Markdown).
fn optional(value: Option<f64>, digits: usize, missing: &str) -> String {
    value.map_or_else(|| missing.to_string(), |v| format!("{v:.digits$}"))
}

/// A CSV field, quoted when it holds a comma or a quote.
fn quote(text: &str) -> String {
    if text.contains([',', '"']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}
