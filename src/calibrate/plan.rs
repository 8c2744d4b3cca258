//! Calibration plan (TOML): factors with ranges, the designs, the targets.
//!
//! ```toml
//! [plan]
//! name = "paper"
//! simulator = "native"          # native | surrogate
//! [plan.configs]                # native: bulk configuration per test (relative to the plan)
//! repose = "../bulk/repose_cylinder.toml"
//! compression = "../bulk/compression.toml"
//! scale = 1.0                   # geometry/particle-count scale of the bulk tests
//! seeds = [1]                   # seeds per design point
//! [[factors]]
//! name = "dgamma"
//! path = "law.normal.surface_energy_j_m2"
//! low = 4.0                     # screening levels -1 / +1 (natural units)
//! high = 20.0
//! rsm_low = 8.0                 # optional: response-surface levels -1 / +1
//! rsm_high = 16.0
//! [screening]
//! runs = 12                     # Plackett–Burman runs (8, 12, 16, 20, 24)
//! centre_points = 1
//! keep = 2                      # factors carried to the response surface (smallest P)
//! [rsm]
//! design = "ccd"                # ccd | bbd
//! alpha = "rotatable"           # rotatable | face | inscribed (ccd)
//! centre_points = 5
//! [[targets]]
//! test = "repose"
//! response = "angle_of_repose_deg"
//! value = 37.74
//! importance = 3                # 1..5 ("+" .. "+++++")
//! [verification]
//! repeats = 3
//! ```

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::case::line_of;
use crate::error::CaseError;

/// One factor of the plan.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Factor {
    /// Short name.
    pub name: String,
    /// Field path in the simulated configuration.
    pub path: String,
    /// Screening level −1 (natural units).
    pub low: f64,
    /// Screening level +1 (natural units).
    pub high: f64,
    /// Response-surface level −1 (default `low`).
    pub rsm_low: Option<f64>,
    /// Response-surface level +1 (default `high`).
    pub rsm_high: Option<f64>,
}

impl Factor {
    /// Centre of the screening range.
    pub fn centre(&self) -> f64 {
        0.5 * (self.low + self.high)
    }

    /// (centre, step) of the response-surface coding: natural = centre + step·coded.
    pub fn rsm_coding(&self) -> (f64, f64) {
        let (lo, hi) = (
            self.rsm_low.unwrap_or(self.low),
            self.rsm_high.unwrap_or(self.high),
        );
        (0.5 * (lo + hi), 0.5 * (hi - lo))
    }
}

/// `[plan]` table.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Meta {
    /// Campaign name.
    pub name: String,
    /// `native` or `surrogate`.
    #[serde(default = "native")]
    pub simulator: String,
    /// Bulk configuration per test (native simulator), relative to the plan file.
    #[serde(default)]
    pub configs: std::collections::BTreeMap<String, PathBuf>,
    /// Scale of the bulk tests.
    #[serde(default = "one")]
    pub scale: f64,
    /// Seeds per design point.
    #[serde(default = "seed1")]
    pub seeds: Vec<u64>,
    /// Noise of the surrogate simulator.
    #[serde(default)]
    pub surrogate_noise: f64,
}

fn native() -> String {
    "native".into()
}
fn one() -> f64 {
    1.0
}
fn seed1() -> Vec<u64> {
    vec![1]
}

/// `[screening]` table.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Screening {
    /// Plackett–Burman runs.
    #[serde(default = "twelve")]
    pub runs: usize,
    /// Centre points.
    #[serde(default = "one_usize")]
    pub centre_points: usize,
    /// Factors carried to the response surface.
    pub keep: usize,
}
fn twelve() -> usize {
    12
}
fn one_usize() -> usize {
    1
}

/// `[rsm]` table.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rsm {
    /// `ccd` or `bbd`.
    #[serde(default = "ccd")]
    pub design: String,
    /// CCD axial distance.
    #[serde(default = "rotatable")]
    pub alpha: String,
    /// Centre points.
    #[serde(default = "five")]
    pub centre_points: usize,
}
fn ccd() -> String {
    "ccd".into()
}
fn rotatable() -> String {
    "rotatable".into()
}
fn five() -> usize {
    5
}

/// One calibration target.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Target {
    /// Test that produces the response (`repose`, `compression`).
    pub test: String,
    /// Response name.
    pub response: String,
    /// Measured value.
    pub value: f64,
    /// Importance 1..5.
    #[serde(default = "three")]
    pub importance: u8,
}
fn three() -> u8 {
    3
}

/// `[verification]` table.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Verification {
    /// Repeats at the optimum (seeds 1001, 1002, …).
    pub repeats: usize,
}

/// A validated plan.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Plan {
    /// Metadata.
    pub plan: Meta,
    /// Factors.
    pub factors: Vec<Factor>,
    /// Screening stage.
    pub screening: Screening,
    /// Response-surface stage.
    pub rsm: Rsm,
    /// Targets.
    pub targets: Vec<Target>,
    /// Verification repeats.
    pub verification: Verification,
    /// Directory of the plan file (for relative paths).
    #[serde(skip)]
    pub dir: PathBuf,
}

impl Plan {
    /// Reads and validates a plan file.
    pub fn load(path: &Path) -> Result<Plan, CaseError> {
        let text = crate::case::read_text(path)?;
        let mut p: Plan = crate::case::parse_toml(&text, path)?;
        p.dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let err = |field: &str, message: String, allowed: &str| CaseError::Field {
            file: path.to_path_buf(),
            line: line_of(&text, field),
            field: field.to_string(),
            message,
            allowed: allowed.to_string(),
        };
        for (i, f) in p.factors.iter().enumerate() {
            if f.low >= f.high || !f.low.is_finite() || !f.high.is_finite() {
                return Err(err(
                    &format!("factors[{i}].high"),
                    format!(
                        "factor {}: low {} is not below high {}",
                        f.name, f.low, f.high
                    ),
                    "low < high",
                ));
            }
        }
        if p.factors.is_empty() {
            return Err(err(
                "factors",
                "no factors".into(),
                "at least one [[factors]]",
            ));
        }
        if p.screening.keep == 0 || p.screening.keep > p.factors.len() {
            return Err(err(
                "screening.keep",
                format!("{} factors kept of {}", p.screening.keep, p.factors.len()),
                "1 ..= number of factors",
            ));
        }
        if !["native", "surrogate"].contains(&p.plan.simulator.as_str()) {
            return Err(err(
                "plan.simulator",
                format!("unknown simulator \"{}\"", p.plan.simulator),
                "native | surrogate",
            ));
        }
        let missing = p
            .tests()
            .into_iter()
            .find(|t| !p.plan.configs.contains_key(t));
        if let (true, Some(t)) = (p.plan.simulator == "native", missing) {
            return Err(err(
                "plan.configs",
                format!("no bulk configuration for test \"{t}\""),
                "[plan.configs] test = \"path.toml\"",
            ));
        }
        if !(p.plan.scale > 0.0 && p.plan.scale <= 1.0) {
            return Err(err(
                "plan.scale",
                format!("{} is outside the range", p.plan.scale),
                "0 < scale <= 1",
            ));
        }
        if !["ccd", "bbd"].contains(&p.rsm.design.as_str()) {
            return Err(err(
                "rsm.design",
                format!("unknown design \"{}\"", p.rsm.design),
                "ccd | bbd",
            ));
        }
        if !["rotatable", "face", "inscribed"].contains(&p.rsm.alpha.as_str()) {
            return Err(err(
                "rsm.alpha",
                format!("unknown alpha \"{}\"", p.rsm.alpha),
                "rotatable | face | inscribed",
            ));
        }
        if p.targets.is_empty() {
            return Err(err(
                "targets",
                "no targets".into(),
                "at least one [[targets]]",
            ));
        }
        if let Some(t) = p.targets.iter().find(|t| !(1..=5).contains(&t.importance)) {
            return Err(err(
                "targets.importance",
                format!("{} for {}", t.importance, t.response),
                "1 ..= 5",
            ));
        }
        if p.plan.seeds.is_empty() {
            return Err(err("plan.seeds", "no seeds".into(), "at least one seed"));
        }
        Ok(p)
    }

    /// Distinct tests named by the targets, in order of first appearance.
    pub fn tests(&self) -> Vec<String> {
        let mut t: Vec<String> = Vec::new();
        for x in &self.targets {
            if !t.contains(&x.test) {
                t.push(x.test.clone());
            }
        }
        t
    }
}
