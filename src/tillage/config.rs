//! Tillage configuration (`fixtures/tillage/*.toml`). The soil (species, laws,
//! numerics) is not repeated: `soil` names a bulk configuration of
//! `fixtures/bulk/` (the paper's calibrated soil), read by
//! [`crate::protocol::config::load_compression`]; the `[tillage]` table holds the
//! soil bin, the tool and the measurements. Errors name the file, the dotted field
//! and its line ([`CaseError`]).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::compact::{Compaction, RANDOM_CLOSE_PACKING};
use super::tool::Tool;
use crate::error::CaseError;
use crate::protocol::config::{BulkCommon, Ctx};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    name: String,
    #[serde(default)]
    description: String,
    soil: String,
    tillage: RawTillage,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTillage {
    bin_length_m: f64,
    bin_width_m: f64,
    soil_depth_m: f64,
    full_bin_length_m: Option<f64>,
    tool_depth_m: f64,
    tool: Option<Tool>,
    tool_stl: Option<String>,
    tool_stl_unit_m: Option<f64>,
    measured_start: f64,
    measured_end: f64,
    lift_at: f64,
    speeds_kmh: Vec<f64>,
    settle_after_s: f64,
    settle_after_max_s: Option<f64>,
    ditch_threshold_m: f64,
    disturbed_threshold_m: Option<f64>,
    cross_sections: Option<usize>,
    steady_sections: Option<usize>,
    tracer_regions: Option<usize>,
    record_every_s: Option<f64>,
    coarse_graining: Option<f64>,
    bed_settle_time_s: Option<f64>,
    settle_velocity_m_s: Option<f64>,
    max_settle_time_s: Option<f64>,
    target_bulk_density_kg_m3: Option<f64>,
    compaction_tolerance: Option<f64>,
    platen_speed_m_s: Option<f64>,
}

/// The validated tillage configuration at full size (the run applies `scale`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TillageConfig {
    /// Name.
    pub name: String,
    /// Description.
    pub description: String,
    /// The soil file used.
    pub soil_file: PathBuf,
    /// Soil (species, laws, numerics) before coarse-graining.
    pub common: BulkCommon,
    /// Bin length of the default (shortened) bin [m].
    pub bin_length_m: f64,
    /// Bin width [m] (paper 0.3).
    pub bin_width_m: f64,
    /// Depth of soil [m] (paper 0.2).
    pub soil_depth_m: f64,
    /// The paper's bin length [m] (4.0), for the LIGGGHTS full configuration.
    pub full_bin_length_m: f64,
    /// Working depth of the tool tip below the undisturbed surface [m] (paper 0.06).
    pub tool_depth_m: f64,
    /// Parametric tool (used when no STL is given).
    pub tool: Tool,
    /// STL of the tool (tip at the origin, X travel, Z up) and its unit [m].
    pub tool_stl: Option<(PathBuf, f64)>,
    /// Start of the measured section as a fraction of the bin length.
    pub measured_start: f64,
    /// End of the measured section as a fraction of the bin length.
    pub measured_end: f64,
    /// Where the tool tip stops travelling and is lifted out (fraction of the length).
    pub lift_at: f64,
    /// Default speeds [km/h] (paper 12, 13, 14).
    pub speeds_kmh: Vec<f64>,
    /// Minimum settling time after the tool has left, before measuring [s]; the
    /// settling then goes on until the RMS particle speed is below the soil's
    /// `settle_velocity_m_s` (thrown soil has landed) or `settle_after_max_s`.
    pub settle_after_s: f64,
    /// Longest settling after the pass [s].
    pub settle_after_max_s: f64,
    /// Ditch threshold at full scale [m]: ditch = surface more than this below the
    /// undisturbed surface.
    pub ditch_threshold_m: f64,
    /// A particle counts as disturbed when it moved more than this [m].
    pub disturbed_threshold_m: f64,
    /// Random cross-sections for the ditch width (paper 5).
    pub cross_sections: usize,
    /// Stratified cross-sections of the steady-ditch check (default 20: the half
    /// means of the paper's 5 sections rest on 2 and 3 readings).
    pub steady_sections: usize,
    /// Tracer regions along the tool path (paper 10).
    pub tracer_regions: usize,
    /// Sampling interval of forces and tracer curves [s].
    pub record_every_s: f64,
    /// Coarse-graining factor K ≥ 1 (Thakur, Ooi & Ahmadian 2016).
    pub coarse_graining: f64,
    /// Minimum settling time of the bed [s].
    pub bed_settle_time_s: f64,
    /// Platen compaction of the settled bed (`target_bulk_density_kg_m3`); none when
    /// the bed is used as settled.
    pub compaction: Option<Compaction>,
}

fn relative(file: &Path, p: &str) -> PathBuf {
    let p = PathBuf::from(p);
    if p.is_relative() {
        file.parent().unwrap_or(Path::new(".")).join(p)
    } else {
        p
    }
}

/// Parses a tillage configuration (`file` resolves the relative `soil` and STL paths).
pub fn parse(text: &str, file: &Path) -> Result<TillageConfig, CaseError> {
    let raw: RawFile = crate::case::parse_toml(text, file)?;
    let c = Ctx { text, file };
    let soil_file = relative(file, &raw.soil);
    let mut common = crate::protocol::config::load_compression(&soil_file)?.common;
    let t = &raw.tillage;
    let f = |k: &str| format!("tillage.{k}");
    // Overrides of the soil file's settling numerics (CI beds).
    if let Some(v) = t.settle_velocity_m_s {
        common.solver.settle_velocity_m_s = c.positive(&f("settle_velocity_m_s"), v)?;
    }
    if let Some(v) = t.max_settle_time_s {
        common.solver.max_settle_time_s = c.positive(&f("max_settle_time_s"), v)?;
    }
    let cfg = TillageConfig {
        name: raw.name.clone(),
        description: raw.description.clone(),
        soil_file,
        common,
        bin_length_m: c.positive(&f("bin_length_m"), t.bin_length_m)?,
        bin_width_m: c.positive(&f("bin_width_m"), t.bin_width_m)?,
        soil_depth_m: c.positive(&f("soil_depth_m"), t.soil_depth_m)?,
        full_bin_length_m: c
            .positive(&f("full_bin_length_m"), t.full_bin_length_m.unwrap_or(4.0))?,
        tool_depth_m: c.positive(&f("tool_depth_m"), t.tool_depth_m)?,
        tool: t.tool.unwrap_or_default(),
        tool_stl: t
            .tool_stl
            .as_ref()
            .map(|p| (relative(file, p), t.tool_stl_unit_m.unwrap_or(1.0))),
        measured_start: c.fraction(&f("measured_start"), t.measured_start)?,
        measured_end: c.fraction(&f("measured_end"), t.measured_end)?,
        lift_at: c.fraction(&f("lift_at"), t.lift_at)?,
        speeds_kmh: t
            .speeds_kmh
            .iter()
            .map(|&v| c.positive(&f("speeds_kmh"), v))
            .collect::<Result<_, _>>()?,
        settle_after_s: c.positive(&f("settle_after_s"), t.settle_after_s)?,
        settle_after_max_s: c.positive(
            &f("settle_after_max_s"),
            t.settle_after_max_s
                .unwrap_or((10.0 * t.settle_after_s).max(t.settle_after_s)),
        )?,
        ditch_threshold_m: c.positive(&f("ditch_threshold_m"), t.ditch_threshold_m)?,
        disturbed_threshold_m: c.positive(
            &f("disturbed_threshold_m"),
            t.disturbed_threshold_m.unwrap_or(0.005),
        )?,
        cross_sections: t.cross_sections.unwrap_or(5),
        steady_sections: t.steady_sections.unwrap_or(20),
        tracer_regions: t.tracer_regions.unwrap_or(10),
        record_every_s: c.positive(&f("record_every_s"), t.record_every_s.unwrap_or(5e-4))?,
        coarse_graining: c.positive(&f("coarse_graining"), t.coarse_graining.unwrap_or(1.0))?,
        bed_settle_time_s: c
            .positive(&f("bed_settle_time_s"), t.bed_settle_time_s.unwrap_or(0.2))?,
        compaction: None,
    };
    let cfg = TillageConfig {
        compaction: compaction(&c, t, &cfg.common)?,
        ..cfg
    };
    if !(cfg.measured_start < cfg.measured_end && cfg.measured_end < cfg.lift_at) {
        return Err(c.err(
            &f("measured_end"),
            format!(
                "need measured_start {} < measured_end {} < lift_at {}",
                cfg.measured_start, cfg.measured_end, cfg.lift_at
            ),
            "measured_start < measured_end < lift_at <= 1",
        ));
    }
    if cfg.settle_after_max_s < cfg.settle_after_s {
        return Err(c.err(
            &f("settle_after_max_s"),
            format!("{} is below settle_after_s", cfg.settle_after_max_s),
            ">= tillage.settle_after_s",
        ));
    }
    if cfg.tool_depth_m >= cfg.soil_depth_m {
        return Err(c.err(
            &f("tool_depth_m"),
            format!("{} is not above the floor", cfg.tool_depth_m),
            "< tillage.soil_depth_m",
        ));
    }
    if cfg.coarse_graining < 1.0 {
        return Err(c.err(
            &f("coarse_graining"),
            format!("{} is below 1", cfg.coarse_graining),
            ">= 1",
        ));
    }
    if cfg.cross_sections == 0 || cfg.tracer_regions == 0 || cfg.speeds_kmh.is_empty() {
        return Err(c.err(
            &f("cross_sections"),
            "cross_sections, tracer_regions and speeds_kmh must not be empty",
            ">= 1",
        ));
    }
    if cfg.steady_sections < 2 {
        return Err(c.err(
            &f("steady_sections"),
            format!(
                "{} leaves a half of the measured section empty",
                cfg.steady_sections
            ),
            ">= 2",
        ));
    }
    Ok(cfg)
}

/// The compaction settings: the target must lie below random close packing of the
/// densest species (a platen cannot pack spheres denser without crushing them); the
/// tolerance (relative, default 2 %) in (0, 0.5]; the platen speed (default
/// 0.05 m/s) positive.
fn compaction(
    c: &Ctx,
    t: &RawTillage,
    common: &BulkCommon,
) -> Result<Option<Compaction>, CaseError> {
    let f = |k: &str| format!("tillage.{k}");
    let Some(target) = t.target_bulk_density_kg_m3 else {
        if t.compaction_tolerance.is_some() || t.platen_speed_m_s.is_some() {
            let k = if t.compaction_tolerance.is_some() {
                "compaction_tolerance"
            } else {
                "platen_speed_m_s"
            };
            return Err(c.err(
                &f(k),
                "set without tillage.target_bulk_density_kg_m3",
                "only with a compaction target",
            ));
        }
        return Ok(None);
    };
    let target = c.positive(&f("target_bulk_density_kg_m3"), target)?;
    let rho_p = common
        .species
        .iter()
        .map(|s| s.material.density_kg_m3)
        .fold(0.0, f64::max);
    let limit = RANDOM_CLOSE_PACKING * rho_p;
    if target > limit {
        return Err(c.err(
            &f("target_bulk_density_kg_m3"),
            format!(
                "{target} kg/m³ cannot be reached: random close packing of spheres of the \
                 soil's particle density {rho_p} kg/m³ is {RANDOM_CLOSE_PACKING} × {rho_p} = \
                 {limit:.0} kg/m³"
            ),
            format!("<= {limit:.0} kg/m³"),
        ));
    }
    let tolerance = t.compaction_tolerance.unwrap_or(0.02);
    if !(tolerance > 0.0 && tolerance <= 0.5) {
        return Err(c.err(
            &f("compaction_tolerance"),
            format!("{tolerance} is outside (0, 0.5]"),
            "0 < tolerance <= 0.5 (relative)",
        ));
    }
    Ok(Some(Compaction {
        target_bulk_density_kg_m3: target,
        tolerance,
        platen_speed_m_s: c.positive(&f("platen_speed_m_s"), t.platen_speed_m_s.unwrap_or(0.05))?,
    }))
}

/// Loads a tillage configuration file.
pub fn load(path: &Path) -> Result<TillageConfig, CaseError> {
    let text = crate::case::read_text(path)?;
    parse(&text, path)
}
