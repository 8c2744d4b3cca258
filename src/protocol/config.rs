//! TOML configuration of the bulk tests (`fixtures/bulk/*.toml`). Every error names
//! the file, the dotted field, its line and the allowed range ([`CaseError`]). The
//! `[law.particle]` and `[law.wall]` tables use exactly the `[law]` schema of a case
//! file (`docs/case-format.md`) and are validated by the same code.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;

use crate::bulk::Species;
use crate::case::raw::RawLaw;
use crate::case::{line_of, parse_toml, read_text};
use crate::contact::{ContactLaw, Material};
use crate::error::CaseError;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMaterial {
    youngs_modulus_pa: Option<f64>,
    shear_modulus_pa: Option<f64>,
    poisson_ratio: f64,
    density_kg_m3: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawParticles {
    material: String,
    diameters_m: Vec<f64>,
    mass_fractions: Vec<f64>,
    aspect_ratio: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawWalls {
    material: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLaws {
    particle: RawLaw,
    wall: RawLaw,
}

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawSolver {
    time_step_s: Option<f64>,
    safety: Option<f64>,
    skin_m: Option<f64>,
    max_overlap_fraction: Option<f64>,
    settle_velocity_m_s: Option<f64>,
    max_settle_time_s: Option<f64>,
    insert_fraction: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCompression {
    inner_diameter_m: f64,
    height_m: f64,
    sample_height_m: f64,
    seating_stress_pa: f64,
    rate_m_s: f64,
    target_force_n: f64,
    record_every_s: Option<f64>,
    seating: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRepose {
    variant: String,
    funnel_height_m: Option<f64>,
    outlet_diameter_m: Option<f64>,
    top_diameter_m: Option<f64>,
    outlet_height_m: Option<f64>,
    fill_fraction: Option<f64>,
    funnel_stl: Option<String>,
    funnel_stl_unit_m: Option<f64>,
    cylinder_diameter_m: Option<f64>,
    cylinder_height_m: Option<f64>,
    fill_height_m: Option<f64>,
    lift_speed_m_s: Option<f64>,
    azimuths: Option<usize>,
    max_time_s: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawConfig {
    name: String,
    #[serde(default)]
    description: String,
    materials: BTreeMap<String, RawMaterial>,
    particles: RawParticles,
    walls: RawWalls,
    law: RawLaws,
    #[serde(default)]
    solver: RawSolver,
    compression: Option<RawCompression>,
    repose: Option<RawRepose>,
}

/// Numerical settings shared by the bulk tests.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SolverConfig {
    /// Requested time step [s]; `None` takes the limit.
    pub time_step_s: Option<f64>,
    /// Safety factor on the critical step of the stiffest branch.
    pub safety: f64,
    /// Verlet skin [m].
    pub skin_m: f64,
    /// Largest expected overlap as a fraction of R* (for the k2 tangent stiffness).
    pub max_overlap_fraction: f64,
    /// A bed counts as settled when the RMS particle speed is below this [m/s].
    pub settle_velocity_m_s: f64,
    /// Longest settling phase [s].
    pub max_settle_time_s: f64,
    /// Solid fraction of the random insertion.
    pub insert_fraction: f64,
    /// Progress line interval [s of wall time] (CLI only, not in the file).
    pub progress_every_s: Option<f64>,
}

/// Particles, walls and laws shared by the bulk tests.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct BulkCommon {
    /// Configuration name.
    pub name: String,
    /// Description.
    pub description: String,
    /// Particle species.
    pub species: Vec<Species>,
    /// Mass fraction of each species.
    pub mass_fractions: Vec<f64>,
    /// Wall material.
    pub wall_material: Material,
    /// Sphere–sphere law.
    pub particle_law: ContactLaw,
    /// Sphere–wall law.
    pub wall_law: ContactLaw,
    /// Numerics.
    pub solver: SolverConfig,
    /// Particle shape: `None` = spheres; a two-sphere rigid clump of the volume of
    /// each species' sphere (`particles.aspect_ratio`, length/width in (1, 2]).
    /// Left out of the serialised form when `None` (bed keys of sphere beds unchanged).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shape: Option<crate::bulk::clump::Dimer>,
}

/// The sealed uniaxial compression test (full-size geometry; `--scale` shrinks it).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CompressionConfig {
    /// Shared part.
    pub common: BulkCommon,
    /// Cylinder inner diameter [m] (paper: 0.08).
    pub inner_diameter_m: f64,
    /// Cylinder height [m] (paper: 0.2).
    pub height_m: f64,
    /// Approximate settled sample height [m].
    pub sample_height_m: f64,
    /// Axial stress at which h0 is read [Pa].
    pub seating_stress_pa: f64,
    /// Platen speed, loading and unloading [m/s] (paper: 0.032; also 0.008, 0.05).
    pub rate_m_s: f64,
    /// Platen force at which loading stops [N] (paper: 300).
    pub target_force_n: f64,
    /// Curve sampling interval [s].
    pub record_every_s: f64,
    /// Which crossing of the seating force gives h0 (left out of the serialised
    /// form at its default, so existing run keys stay).
    #[serde(skip_serializing_if = "Seating::is_first")]
    pub seating: Seating,
}

/// Which crossing of the seating force gives h0 (docs/bulk.md, "Observables").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Seating {
    /// The first moment the platen force reaches the seating force (the paper's
    /// reading of h0 as the platen's first contact with the sample).
    #[default]
    First,
    /// The last upward crossing before the target force: from h0 to the turning
    /// point the force stays at or above the seating force. A fast platen that
    /// strikes one top sphere (a force spike that falls back below the seating
    /// force) does not set h0 at the spike.
    Sustained,
}

impl Seating {
    /// `first` or `sustained` (the TOML spelling).
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "first" => Some(Self::First),
            "sustained" => Some(Self::Sustained),
            _ => None,
        }
    }

    fn is_first(&self) -> bool {
        *self == Self::First
    }
}

impl CompressionConfig {
    /// The same test in a cylinder of inner diameter `d` [m] (full-size), at the
    /// same fill height and the same target stress: the target force scales with
    /// the cross-section, (d/D)². The Janssen arch and the wall layer change with
    /// D/H and D/d; the bulk response does not.
    /// The diameter must be positive and below the cylinder height; the error
    /// says so (the caller names the input).
    pub fn with_inner_diameter(mut self, d: f64) -> Result<Self, String> {
        if !(d.is_finite() && d > 0.0 && d < self.height_m) {
            return Err(format!(
                "the cell diameter must be positive and below the cylinder height ({} mm)",
                self.height_m * 1e3
            ));
        }
        self.target_force_n *= (d / self.inner_diameter_m).powi(2);
        self.inner_diameter_m = d;
        Ok(self)
    }
}

/// Which repose experiment.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub enum ReposeVariant {
    /// Fixed funnel, blocked outlet opened after filling (the paper's Fig. 4).
    Funnel {
        /// Funnel height [m] (0.205).
        height_m: f64,
        /// Outlet diameter [m] (0.025).
        outlet_diameter_m: f64,
        /// Top diameter [m] (0.24).
        top_diameter_m: f64,
        /// Outlet height above the plate [m] (0.095).
        outlet_height_m: f64,
        /// Filled fraction of the funnel height.
        fill_fraction: f64,
        /// Optional STL of the funnel (replaces the analytic cone), with its unit.
        stl: Option<(std::path::PathBuf, f64)>,
    },
    /// A cylinder filled on the plate and lifted.
    LiftingCylinder {
        /// Diameter [m].
        diameter_m: f64,
        /// Height [m].
        height_m: f64,
        /// Fill height [m].
        fill_height_m: f64,
        /// Lift speed [m/s].
        lift_speed_m_s: f64,
    },
}

/// The angle-of-repose test.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ReposeConfig {
    /// Shared part.
    pub common: BulkCommon,
    /// Experiment.
    pub variant: ReposeVariant,
    /// Number of azimuths of the slope reading (the paper's 5 protractor readings).
    pub azimuths: usize,
    /// Longest run after the release [s].
    pub max_time_s: f64,
}

/// A configuration file being validated: errors name the file, the field and its line.
pub(crate) struct Ctx<'a> {
    pub(crate) text: &'a str,
    pub(crate) file: &'a Path,
}

impl Ctx<'_> {
    pub(crate) fn err(
        &self,
        field: &str,
        message: impl Into<String>,
        allowed: impl Into<String>,
    ) -> CaseError {
        CaseError::Field {
            file: self.file.to_path_buf(),
            line: line_of(self.text, field),
            field: field.into(),
            message: message.into(),
            allowed: allowed.into(),
        }
    }

    pub(crate) fn positive(&self, field: &str, v: f64) -> Result<f64, CaseError> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(self.err(field, format!("{v} is not positive"), "> 0"))
        }
    }

    pub(crate) fn fraction(&self, field: &str, v: f64) -> Result<f64, CaseError> {
        if (0.0..=1.0).contains(&v) {
            Ok(v)
        } else {
            Err(self.err(field, format!("{v} is outside [0, 1]"), "0 <= f <= 1"))
        }
    }

    fn req(&self, field: &str, v: Option<f64>) -> Result<f64, CaseError> {
        self.positive(field, v.ok_or_else(|| self.err(field, "missing", "> 0"))?)
    }

    fn material(&self, name: &str, m: &RawMaterial) -> Result<Material, CaseError> {
        let f = |k: &str| format!("materials.{name}.{k}");
        if !(m.poisson_ratio > -1.0 && m.poisson_ratio <= 0.5) {
            return Err(self.err(
                &f("poisson_ratio"),
                format!("{} is outside the range", m.poisson_ratio),
                "-1 < ν <= 0.5",
            ));
        }
        let rho = self.positive(&f("density_kg_m3"), m.density_kg_m3)?;
        match (m.youngs_modulus_pa, m.shear_modulus_pa) {
            (Some(e), None) => Ok(Material {
                youngs_modulus_pa: self.positive(&f("youngs_modulus_pa"), e)?,
                poisson_ratio: m.poisson_ratio,
                density_kg_m3: rho,
            }),
            (None, Some(g)) => Ok(Material::from_shear_modulus(
                self.positive(&f("shear_modulus_pa"), g)?,
                m.poisson_ratio,
                rho,
            )),
            _ => Err(self.err(
                &f("shear_modulus_pa"),
                "give exactly one of youngs_modulus_pa and shear_modulus_pa",
                "one modulus [Pa] > 0",
            )),
        }
    }

    fn common(&self, raw: &RawConfig) -> Result<BulkCommon, CaseError> {
        let mats: BTreeMap<String, Material> = raw
            .materials
            .iter()
            .map(|(k, m)| Ok((k.clone(), self.material(k, m)?)))
            .collect::<Result<_, CaseError>>()?;
        let get = |field: &str, name: &str| {
            mats.get(name).copied().ok_or_else(|| {
                self.err(
                    field,
                    format!("no material \"{name}\""),
                    mats.keys().cloned().collect::<Vec<_>>().join(" | "),
                )
            })
        };
        let pm = get("particles.material", &raw.particles.material)?;
        let wm = get("walls.material", &raw.walls.material)?;
        let p = &raw.particles;
        if p.diameters_m.is_empty() || p.diameters_m.len() != p.mass_fractions.len() {
            return Err(self.err(
                "particles.mass_fractions",
                "needs one fraction per diameter",
                format!("{} values", p.diameters_m.len()),
            ));
        }
        for &d in &p.diameters_m {
            self.positive("particles.diameters_m", d)?;
        }
        let total: f64 = p.mass_fractions.iter().sum();
        if p.mass_fractions.iter().any(|f| f.is_nan() || *f < 0.0) || (total - 1.0).abs() > 1e-6 {
            return Err(self.err(
                "particles.mass_fractions",
                format!("fractions sum to {total}"),
                "non-negative, summing to 1",
            ));
        }
        let shape = match p.aspect_ratio {
            None => None,
            Some(1.0) => None,
            Some(a) if a > 1.0 && a <= 2.0 => Some(crate::bulk::clump::Dimer { aspect_ratio: a }),
            Some(a) => {
                return Err(self.err(
                    "particles.aspect_ratio",
                    format!("{a} is outside [1, 2]"),
                    "1 <= length/width <= 2 (two-sphere clump)",
                ));
            }
        };
        let s = &raw.solver;
        let d_min = p.diameters_m.iter().cloned().fold(f64::INFINITY, f64::min);
        let opt = |field: &str, v: Option<f64>, default: f64| -> Result<f64, CaseError> {
            v.map(|x| self.positive(field, x)).unwrap_or(Ok(default))
        };
        let solver = SolverConfig {
            time_step_s: s
                .time_step_s
                .map(|x| self.positive("solver.time_step_s", x))
                .transpose()?,
            safety: opt(
                "solver.safety",
                s.safety,
                crate::bulk::timestep::BULK_SAFETY,
            )?,
            skin_m: opt("solver.skin_m", s.skin_m, 0.2 * d_min)?,
            max_overlap_fraction: opt("solver.max_overlap_fraction", s.max_overlap_fraction, 0.05)?,
            settle_velocity_m_s: opt("solver.settle_velocity_m_s", s.settle_velocity_m_s, 0.005)?,
            max_settle_time_s: opt("solver.max_settle_time_s", s.max_settle_time_s, 2.0)?,
            insert_fraction: opt("solver.insert_fraction", s.insert_fraction, 0.3)?,
            progress_every_s: None,
        };
        if solver.safety > 1.0 {
            return Err(self.err(
                "solver.safety",
                format!("{} is above 1", solver.safety),
                "0 < safety <= 1",
            ));
        }
        if solver.insert_fraction > 0.45 {
            return Err(self.err(
                "solver.insert_fraction",
                format!(
                    "{} is too dense for random insertion",
                    solver.insert_fraction
                ),
                "0 < φ <= 0.45",
            ));
        }
        Ok(BulkCommon {
            name: raw.name.clone(),
            description: raw.description.clone(),
            species: p
                .diameters_m
                .iter()
                .map(|d| Species {
                    radius_m: d / 2.0,
                    material: pm,
                })
                .collect(),
            mass_fractions: p.mass_fractions.clone(),
            wall_material: wm,
            particle_law: crate::case::validate_law(
                self.text,
                self.file,
                "law.particle",
                &raw.law.particle,
            )?,
            wall_law: crate::case::validate_law(self.text, self.file, "law.wall", &raw.law.wall)?,
            solver,
            shape,
        })
    }
}

/// Parses a compression configuration.
pub fn parse_compression(text: &str, file: &Path) -> Result<CompressionConfig, CaseError> {
    let raw: RawConfig = parse_toml(text, file)?;
    let c = Ctx { text, file };
    let common = c.common(&raw)?;
    let r = raw.compression.as_ref().ok_or_else(|| {
        c.err(
            "compression",
            "missing [compression] table",
            "a [compression] table",
        )
    })?;
    let cfg = CompressionConfig {
        common,
        inner_diameter_m: c.positive("compression.inner_diameter_m", r.inner_diameter_m)?,
        height_m: c.positive("compression.height_m", r.height_m)?,
        sample_height_m: c.positive("compression.sample_height_m", r.sample_height_m)?,
        seating_stress_pa: c.positive("compression.seating_stress_pa", r.seating_stress_pa)?,
        rate_m_s: c.positive("compression.rate_m_s", r.rate_m_s)?,
        target_force_n: c.positive("compression.target_force_n", r.target_force_n)?,
        record_every_s: r
            .record_every_s
            .map(|x| c.positive("compression.record_every_s", x))
            .transpose()?
            .unwrap_or(1e-3),
        seating: match r.seating.as_deref() {
            None => Seating::First,
            Some(v) => Seating::parse(v).ok_or_else(|| {
                c.err(
                    "compression.seating",
                    format!("`{v}` is not a seating rule"),
                    "\"first\" or \"sustained\"",
                )
            })?,
        },
    };
    if cfg.sample_height_m >= cfg.height_m {
        return Err(c.err(
            "compression.sample_height_m",
            format!(
                "{} is not below the cylinder height {}",
                cfg.sample_height_m, cfg.height_m
            ),
            "< compression.height_m",
        ));
    }
    let seating = cfg.seating_stress_pa * std::f64::consts::PI * cfg.inner_diameter_m.powi(2) / 4.0;
    if seating >= cfg.target_force_n {
        return Err(c.err(
            "compression.seating_stress_pa",
            format!("seating force {seating:.3} N is not below the target force"),
            "seating stress × area < target_force_n",
        ));
    }
    Ok(cfg)
}

/// Parses a repose configuration.
pub fn parse_repose(text: &str, file: &Path) -> Result<ReposeConfig, CaseError> {
    let raw: RawConfig = parse_toml(text, file)?;
    let c = Ctx { text, file };
    let common = c.common(&raw)?;
    let r = raw
        .repose
        .as_ref()
        .ok_or_else(|| c.err("repose", "missing [repose] table", "a [repose] table"))?;
    let variant = match r.variant.as_str() {
        "funnel" => {
            let (h, d_out, d_top) = (
                c.req("repose.funnel_height_m", r.funnel_height_m)?,
                c.req("repose.outlet_diameter_m", r.outlet_diameter_m)?,
                c.req("repose.top_diameter_m", r.top_diameter_m)?,
            );
            if d_top <= d_out {
                return Err(c.err(
                    "repose.top_diameter_m",
                    "not above the outlet diameter",
                    "> outlet_diameter_m",
                ));
            }
            let fill = r.fill_fraction.unwrap_or(0.6);
            if !(fill > 0.0 && fill <= 1.0) {
                return Err(c.err(
                    "repose.fill_fraction",
                    format!("{fill} is outside the range"),
                    "0 < f <= 1",
                ));
            }
            let stl = r.funnel_stl.as_ref().map(|p| {
                let p = std::path::PathBuf::from(p);
                let p = if p.is_relative() {
                    file.parent().unwrap_or(Path::new(".")).join(p)
                } else {
                    p
                };
                (p, r.funnel_stl_unit_m.unwrap_or(1.0))
            });
            ReposeVariant::Funnel {
                height_m: h,
                outlet_diameter_m: d_out,
                top_diameter_m: d_top,
                outlet_height_m: c.req("repose.outlet_height_m", r.outlet_height_m)?,
                fill_fraction: fill,
                stl,
            }
        }
        "lifting_cylinder" => ReposeVariant::LiftingCylinder {
            diameter_m: c.req("repose.cylinder_diameter_m", r.cylinder_diameter_m)?,
            height_m: c.req("repose.cylinder_height_m", r.cylinder_height_m)?,
            fill_height_m: c.req("repose.fill_height_m", r.fill_height_m)?,
            lift_speed_m_s: c.req("repose.lift_speed_m_s", r.lift_speed_m_s)?,
        },
        other => {
            return Err(c.err(
                "repose.variant",
                format!("unknown variant \"{other}\""),
                "funnel | lifting_cylinder",
            ));
        }
    };
    let azimuths = r.azimuths.unwrap_or(5);
    if azimuths == 0 {
        return Err(c.err("repose.azimuths", "0", ">= 1"));
    }
    Ok(ReposeConfig {
        common,
        variant,
        azimuths,
        max_time_s: r
            .max_time_s
            .map(|x| c.positive("repose.max_time_s", x))
            .transpose()?
            .unwrap_or(3.0),
    })
}

/// Loads a compression configuration file.
pub fn load_compression(path: &Path) -> Result<CompressionConfig, CaseError> {
    parse_compression(&read_text(path)?, path)
}

/// Loads a repose configuration file.
pub fn load_repose(path: &Path) -> Result<ReposeConfig, CaseError> {
    parse_repose(&read_text(path)?, path)
}
