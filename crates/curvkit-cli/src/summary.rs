//! The summary every `curvkit curvature` run prints: sample counts, min, percentiles 1/50/99,
//! max and mean of H and K over the valid samples, flagged samples by Quality bit, and timings. Shared by every
//! representation's arm, so all of them report alike.

use std::fmt::Write as _;
use std::time::Duration;

use curvkit::{CurvatureField, Quality};

/// Minimum, percentiles 1, 50 and 99, maximum and mean of a set of values: the percentiles
/// show where most samples lie when a few outliers stretch min and max.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stats {
    pub min: f64,
    pub p1: f64,
    pub p50: f64,
    pub p99: f64,
    pub max: f64,
    pub mean: f64,
}

impl Stats {
    /// `None` when there are no values. Percentiles are nearest-rank: the sorted value at
    /// index round(p/100 · (n − 1)), always one of the values.
    pub fn of(values: impl Iterator<Item = f64>) -> Option<Stats> {
        let mut values: Vec<f64> = values.collect();
        if values.is_empty() {
            return None;
        }
        let smaller = |a: f64, b: f64| if b.total_cmp(&a).is_lt() { b } else { a };
        let larger = |a: f64, b: f64| if b.total_cmp(&a).is_gt() { b } else { a };
        let min = values.iter().copied().fold(values[0], smaller);
        let max = values.iter().copied().fold(values[0], larger);
        // A running mean: a plain sum of values near f64::MAX would overflow to inf.
        let mut mean = 0.0;
        for (n, v) in values.iter().enumerate() {
            mean += (v - mean) / (n + 1) as f64;
        }
        // Selection, not a sort: the value at a rank of the order `total_cmp` gives is unique
        // (values it calls equal have the same bits), so these are the sorted array's values at
        // those ranks, in linear time. Sorting a million values took 60 ms per column, after
        // the write and outside the timings the summary prints.
        let rank = |p: f64| (p / 100.0 * (values.len() - 1) as f64).round() as usize;
        let (r1, r50, r99) = (rank(1.0), rank(50.0), rank(99.0));
        let (below, &mut p50, above) = values.select_nth_unstable_by(r50, f64::total_cmp);
        let p1 = if r1 < r50 {
            *below.select_nth_unstable_by(r1, f64::total_cmp).1
        } else {
            p50
        };
        let p99 = if r99 > r50 {
            *above
                .select_nth_unstable_by(r99 - r50 - 1, f64::total_cmp)
                .1
        } else {
            p50
        };
        Some(Stats {
            min,
            p1,
            p50,
            p99,
            max,
            mean,
        })
    }
}

/// `v` with six decimals where that shows it (1e-4 ≤ |v| < 1e9, or 0), otherwise in scientific
/// notation: curvatures of a mesh in metres or of a grid with Δx = 1e-300 would print as
/// `0.000000` or as hundreds of digits.
pub fn number(v: f64) -> String {
    if v == 0.0 {
        // never `-0.000000`
        "0.000000".into()
    } else if (1e-4..1e9).contains(&v.abs()) {
        format!("{v:.6}")
    } else {
        format!("{v:.6e}")
    }
}

/// `v` in its shortest form that reads back exactly (Rust's), positional where that is short
/// (1e-4 ≤ |v| < 1e9, or 0), otherwise in scientific notation; never `-0`: for spacings and
/// coordinates in one-line descriptions and the cells of the summary table.
pub fn short(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if (1e-4..1e9).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// The counts and the H and K statistics of a field over its valid samples, computed once for
/// the printed summary and the `--summary` table (each computed them, a sort of every column
/// twice).
pub struct FieldStats {
    pub valid: usize,
    pub mean: Option<Stats>,
    pub gaussian: Option<Stats>,
    pub flagged: usize,
}

impl FieldStats {
    pub fn of(field: &CurvatureField) -> FieldStats {
        let valid: Vec<usize> = (0..field.len())
            .filter(|&i| field.quality[i].is_valid())
            .collect();
        let column = |values: &[f64]| Stats::of(valid.iter().map(|&i| values[i]));
        let (mean, gaussian) = rayon::join(|| column(&field.mean), || column(&field.gaussian));
        FieldStats {
            valid: valid.len(),
            mean,
            gaussian,
            flagged: field.quality.iter().filter(|q| !q.is_good()).count(),
        }
    }
}

/// What a run did, ready to print.
pub struct Summary<'a> {
    field: &'a CurvatureField,
    stats: &'a FieldStats,
    /// What was read, e.g. `sphere.vti (88×88×88 dense grid, Δx = 0.25)`.
    pub input: String,
    /// Where the result went.
    pub output: String,
    /// Named stages and how long each took.
    pub timings: Vec<(&'static str, Duration)>,
    /// What to try when no sample is valid.
    pub hint: Option<String>,
}

impl<'a> Summary<'a> {
    pub fn new(
        field: &'a CurvatureField,
        stats: &'a FieldStats,
        input: String,
        output: String,
    ) -> Self {
        Summary {
            field,
            stats,
            input,
            output,
            timings: Vec::new(),
            hint: None,
        }
    }

    /// The summary as text, one fact per line.
    pub fn render(&self) -> String {
        let f = self.field;
        let stats = self.stats;
        let mut out = String::new();
        // Writing to a String cannot fail.
        let _ = writeln!(out, "input      {}", self.input);
        let _ = writeln!(out, "method     {}", f.method);
        let _ = writeln!(
            out,
            "samples    {} ({} valid, {} invalid)",
            f.len(),
            stats.valid,
            f.len() - stats.valid
        );
        let row = |out: &mut String, label: &str, stats: &Option<Stats>| match stats {
            Some(s) => {
                let _ = writeln!(
                    out,
                    "{label:<10} min {:<14} p1 {:<14} p50 {:<14} p99 {:<14} max {:<14} mean {}",
                    number(s.min),
                    number(s.p1),
                    number(s.p50),
                    number(s.p99),
                    number(s.max),
                    number(s.mean)
                );
            }
            None => {
                let _ = writeln!(out, "{label:<10} no valid samples");
            }
        };
        if f.dimension == 2 {
            row(&mut out, "κ", &stats.mean);
        } else {
            row(&mut out, "H", &stats.mean);
            row(&mut out, "K", &stats.gaussian);
        }
        let _ = writeln!(out, "flagged    {}", stats.flagged);
        for (bit, name) in Quality::NAMES {
            let count = f.quality.iter().filter(|q| q.contains(bit)).count();
            if count > 0 {
                let kind = if Quality::INVALID.contains(bit) {
                    "invalid"
                } else {
                    "warning"
                };
                let _ = writeln!(out, "  {name:<26} {count:>9}  ({kind})");
            }
        }
        if let Some(hint) = &self.hint {
            let _ = writeln!(out, "hint       {hint}");
        }
        let total: Duration = self.timings.iter().map(|(_, d)| *d).sum();
        let parts: Vec<String> = self
            .timings
            .iter()
            .map(|(stage, d)| format!("{stage} {:.3} s", d.as_secs_f64()))
            .collect();
        let _ = writeln!(
            out,
            "time       {:.3} s ({})",
            total.as_secs_f64(),
            parts.join(", ")
        );
        let _ = writeln!(out, "output     {}", self.output);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use curvkit::Vec3;

    #[test]
    fn summary_counts_flags_and_uses_only_valid_samples() {
        let mut field = CurvatureField::with_capacity(3, 3, "level-set/general");
        for (h, q) in [
            (1.0, Quality::GOOD),
            (3.0, Quality::BOUNDARY),
            (0.0, Quality::INCOMPLETE_STENCIL),
        ] {
            field.positions.push(Vec3::zeros());
            field.normals.push(Vec3::z());
            field.mean.push(h);
            field.gaussian.push(h * h);
            field.principal_first.push(h);
            field.principal_second.push(h);
            field.quality.push(q);
        }
        let stats = FieldStats::of(&field);
        let mut summary = Summary::new(&field, &stats, "in.vti".into(), "out.vtp".into());
        summary
            .timings
            .push(("estimate", Duration::from_millis(1500)));
        let text = summary.render();
        assert!(text.contains("samples    3 (2 valid, 1 invalid)"), "{text}");
        assert!(
            text.contains(
                "H          min 1.000000       p1 1.000000       p50 3.000000       \
                 p99 3.000000       max 3.000000       mean 2.000000"
            ),
            "{text}"
        );
        assert!(
            text.contains("K          min 1.000000 ") && text.contains("mean 5.000000"),
            "{text}"
        );
        assert!(text.contains("flagged    2"), "{text}");
        assert!(
            text.contains("boundary") && text.contains("(warning)"),
            "{text}"
        );
        assert!(
            text.contains("incomplete-stencil") && text.contains("(invalid)"),
            "{text}"
        );
        assert!(
            text.contains("time       1.500 s (estimate 1.500 s)"),
            "{text}"
        );
    }

    #[test]
    fn percentiles_are_the_sorted_values_at_their_ranks() {
        let mut state = 7u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            // few distinct values, both zeros among them: ties and -0 < +0 under total_cmp
            ((state >> 33) % 41) as f64 - 20.0
        };
        for n in [1, 2, 3, 7, 100, 101, 1000] {
            let mut values: Vec<f64> = (0..n).map(|_| next()).collect();
            values.extend([-0.0, 0.0]);
            let stats = Stats::of(values.iter().copied()).expect("values");
            let mut sorted = values.clone();
            sorted.sort_by(f64::total_cmp);
            let at = |p: f64| sorted[(p / 100.0 * (sorted.len() - 1) as f64).round() as usize];
            let bits = |v: f64| v.to_bits();
            assert_eq!(bits(stats.min), bits(sorted[0]), "{n}");
            assert_eq!(bits(stats.max), bits(sorted[sorted.len() - 1]), "{n}");
            for (p, got) in [(1.0, stats.p1), (50.0, stats.p50), (99.0, stats.p99)] {
                assert_eq!(bits(got), bits(at(p)), "p{p} of {n}");
            }
            let mean = values.iter().sum::<f64>() / values.len() as f64;
            assert!((stats.mean - mean).abs() < 1e-12, "{n}");
        }
    }

    #[test]
    fn extreme_values_print_in_scientific_notation() {
        assert_eq!(number(0.5), "0.500000");
        assert_eq!(number(0.0), "0.000000");
        assert_eq!(number(1e-38), "1.000000e-38");
        assert_eq!(number(-2.5e40), "-2.500000e40");
        assert_eq!(short(0.25), "0.25");
        assert_eq!(short(1e-300), "1e-300");
        let s = Stats::of([f64::MAX, f64::MAX].into_iter()).unwrap();
        assert_eq!(s.mean, f64::MAX);
    }

    #[test]
    fn percentiles_are_nearest_rank_and_zero_has_no_sign() {
        let s = Stats::of((0..=100).rev().map(f64::from)).unwrap();
        assert_eq!(
            (s.min, s.p1, s.p50, s.p99, s.max),
            (0.0, 1.0, 50.0, 99.0, 100.0)
        );
        assert_eq!(number(-0.0), "0.000000");
        assert_eq!(short(-0.0), "0");
        assert_eq!(short(0.1 + 0.2), "0.30000000000000004");
        assert_eq!(short(2.5e-7), "2.5e-7");
    }

    #[test]
    fn stats_of_nothing_is_none() {
        assert_eq!(Stats::of(std::iter::empty()), None);
    }
}
