//! The stored bounds of the validation run: per mode and family, the largest mean and max
//! |ΔH| allowed at the finest rung and the range its convergence order must stay in. A bound
//! may also require an error to stay *large*, so that a documented failure (the Shape Operator
//! on a level set that is no distance) is still reproduced.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::{FamilyResult, Mode, Report};
use crate::{Error, Result};

/// The bounds of one family; every field is optional.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bound {
    /// Largest mean |ΔH| allowed at the finest rung.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_mean_h: Option<f64>,
    /// Largest max |ΔH| allowed at the finest rung.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_max_h: Option<f64>,
    /// Smallest mean |ΔH| allowed at the finest rung (a failure that must stay visible).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_mean_h: Option<f64>,
    /// Smallest convergence order allowed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_order: Option<f64>,
    /// Largest convergence order allowed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_order: Option<f64>,
}

/// The bounds of one feature-detection row (a shape, representation and default detector).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DetectionBound {
    /// Smallest precision allowed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_precision: Option<f64>,
    /// Smallest recall allowed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_recall: Option<f64>,
}

/// Bounds per mode (`"quick"`, `"full"`): of each family by name, and of each detection row
/// of a default detector by `shape / representation / detector`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bounds {
    /// Family bounds per mode.
    #[serde(default)]
    pub families: BTreeMap<String, BTreeMap<String, Bound>>,
    /// Detection bounds per mode.
    #[serde(default)]
    pub detection: BTreeMap<String, BTreeMap<String, DetectionBound>>,
}

/// The bounds stored in the repository beside this module.
const STORED: &str = include_str!("bounds.json");

impl Bounds {
    /// The bounds stored with this version.
    pub fn stored() -> Result<Bounds> {
        Bounds::parse(STORED)
    }

    /// Bounds from JSON text (the format of `bounds.json`).
    pub fn parse(text: &str) -> Result<Bounds> {
        serde_json::from_str(text)
            .map_err(|e| Error::parameter("bounds", format!("not a valid bounds file: {e}")))
    }

    /// The broken bounds of `report`, and the families and default-detector rows of the
    /// report that have no bound (so nothing new goes unchecked).
    pub fn check(&self, report: &Report) -> Vec<Violation> {
        let mode = report.mode.name();
        let no_bound = |name: String| Violation {
            family: name,
            what: format!("has no bound in mode {mode}"),
        };
        let mut out = Vec::new();
        let families = self.families.get(mode);
        for family in &report.families {
            match families.and_then(|b| b.get(&family.name)) {
                Some(bound) => out.extend(broken(bound, family)),
                None => out.push(no_bound(family.name.clone())),
            }
        }
        let detection = self.detection.get(mode);
        for row in report.detection.iter().filter(|r| r.default) {
            let name = row.name();
            let Some(bound) = detection.and_then(|b| b.get(&name)) else {
                out.push(no_bound(name));
                continue;
            };
            for (what, value, limit) in [
                ("precision", row.score.precision, bound.min_precision),
                ("recall", row.score.recall, bound.min_recall),
            ] {
                if let Some(limit) = limit.filter(|&l| value < l || value.is_nan()) {
                    out.push(Violation {
                        family: name.clone(),
                        what: format!("{what} {value:.3} is below its bound {limit:.3}"),
                    });
                }
            }
        }
        out
    }
}

/// A broken bound: the family and what is out of bounds.
#[derive(Debug, Clone, PartialEq)]
pub struct Violation {
    /// The family's name.
    pub family: String,
    /// What is out of bounds, with the value and the bound.
    pub what: String,
}

impl std::fmt::Display for Violation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.family, self.what)
    }
}

fn broken(bound: &Bound, family: &FamilyResult) -> Vec<Violation> {
    let mut out = Vec::new();
    let mut fail = |what: String| {
        out.push(Violation {
            family: family.name.clone(),
            what,
        })
    };
    let Some(finest) = family.rungs.last() else {
        fail("has no rung".into());
        return out;
    };
    if finest.samples == finest.invalid {
        fail(format!("no valid sample at h = {:.4}", finest.h));
    }
    let checks = [
        ("mean |ΔH|", finest.mean_h, bound.max_mean_h, true),
        ("max |ΔH|", finest.max_h, bound.max_max_h, true),
        ("mean |ΔH|", finest.mean_h, bound.min_mean_h, false),
    ];
    for (name, value, limit, upper) in checks {
        if let Some(limit) = limit {
            let ok = if upper {
                value <= limit
            } else {
                value >= limit
            };
            if !ok || value.is_nan() {
                let relation = if upper { "above" } else { "below" };
                fail(format!(
                    "{name} {value:.3e} at h = {:.4} is {relation} its bound {limit:.3e}",
                    finest.h
                ));
            }
        }
    }
    for (limit, low) in [(bound.min_order, true), (bound.max_order, false)] {
        let Some(limit) = limit else { continue };
        match family.order {
            Some(order) if (low && order >= limit) || (!low && order <= limit) => {}
            Some(order) => fail(format!(
                "convergence order {order:.2} is {} its bound {limit:.2}",
                if low { "below" } else { "above" }
            )),
            None => fail("has no measurable convergence order".into()),
        }
    }
    out
}

impl Mode {
    /// The mode of a bounds-file key.
    pub fn from_name(name: &str) -> Option<Mode> {
        match name {
            "quick" => Some(Mode::Quick),
            "full" => Some(Mode::Full),
            _ => None,
        }
    }
}
