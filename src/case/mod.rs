//! Case files: parse (TOML), then validate into plain data. Every error names
//! the file, the dotted field path, the line and the allowed range.
//!
//! All quantities are SI; the unit is part of each key name (`radius_m`,
//! `time_step_s`, `surface_energy_j_m2`, …). See `docs/case-format.md`.

mod input;
mod locate;
pub(crate) mod raw;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

use crate::contact::normal::{
    Adhesion, ContactRadius, Eepa, EepaVariant, Hertz, LinearSpring, Luding, Stiffness,
};
use crate::contact::{
    Body, Capillary, ContactLaw, Damping, DampingLaw, FrictionLimit, Material, NormalLaw,
    PairParams, ParallelBond, Rolling, RollingModel, Tangential, TangentialModel, TangentialSpring,
};
use crate::error::CaseError;
pub use input::{parse_toml, read_text};
pub use locate::line_of;
use raw::*;

/// Safety factor on the central-difference stability limit of the time step.
pub const TIME_STEP_SAFETY: f64 = 0.1;

/// A prescribed piecewise-linear overlap path (the motion of LIGGGHTS `fix move
/// linear` and of the YADE PyRunner driver).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PathDriver {
    /// Overlaps of the turning points [m]; negative values are gaps.
    pub waypoints_m: Vec<f64>,
    /// Relative speed [m/s].
    pub speed_m_s: f64,
    /// Time step [s].
    pub time_step_s: f64,
    /// Output interval [steps].
    pub output_every: u64,
}

/// A free two-body (or body–wall) collision.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ImpactDriver {
    /// Normal approach speed of i relative to j [m/s].
    pub normal_speed_m_s: f64,
    /// Tangential speed of i relative to j [m/s].
    pub tangential_speed_m_s: f64,
    /// Initial spin of body i about the axis normal to the impact plane [rad/s].
    pub angular_velocity_rad_s: f64,
    /// Initial surface gap [m].
    pub initial_gap_m: f64,
    /// Time step [s].
    pub time_step_s: f64,
    /// Output interval [steps].
    pub output_every: u64,
    /// Give up after this simulated time [s].
    pub max_time_s: f64,
}

/// How the two bodies are moved.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub enum Driver {
    /// Prescribed overlap path.
    Path(PathDriver),
    /// Free collision.
    Impact(ImpactDriver),
}

/// Where an expected value comes from.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub enum Expected {
    /// A published or engine-measured number.
    Value(f64),
    /// A closed form evaluated from the case parameters (`verify::closed_form`).
    ClosedForm(String),
}

/// One check of a case.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Expect {
    /// Quantity name (see `verify::quantity`).
    pub quantity: String,
    /// Expected value.
    pub expected: Expected,
    /// Relative tolerance.
    pub rel_tol: f64,
    /// Absolute tolerance (in the quantity's SI unit).
    pub abs_tol: f64,
    /// Overlap argument [m] of quantities that need one.
    pub at_m: Option<f64>,
    /// Path segment (0-based) the quantity refers to.
    pub segment: Option<usize>,
    /// Branch filter.
    pub branch: Option<String>,
    /// Other case (by name) for comparisons.
    pub case: Option<String>,
    /// Closed-form curve (`verify::closed_form::curve_deviation`) for deviations.
    pub curve: Option<String>,
    /// Source of the expected value.
    pub source: String,
}

/// A validated two-body case.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Case {
    /// Case name (unique in the catalogue).
    pub name: String,
    /// One-line description.
    pub description: String,
    /// File it came from.
    pub file: PathBuf,
    /// sha256 of the file bytes (hex).
    pub sha256: String,
    /// Material names of i and j.
    pub material_names: (String, String),
    /// Body i (always a sphere).
    pub body_i: Body,
    /// Body j (sphere or wall).
    pub body_j: Body,
    /// Contact law.
    pub law: ContactLaw,
    /// Driver.
    pub driver: Driver,
    /// Checks.
    pub expect: Vec<Expect>,
}

impl Case {
    /// Pair constants of the two bodies.
    pub fn pair(&self) -> PairParams {
        PairParams::mix(&self.body_i, &self.body_j)
    }

    /// The same case with i and j exchanged (both must be spheres).
    pub fn swapped(&self) -> Option<Case> {
        matches!(self.body_j, Body::Sphere { .. }).then(|| {
            let mut c = self.clone();
            std::mem::swap(&mut c.body_i, &mut c.body_j);
            c.material_names = (self.material_names.1.clone(), self.material_names.0.clone());
            c
        })
    }
}

/// Reads and validates a case file.
pub fn load(path: &Path) -> Result<Case, CaseError> {
    let bytes = std::fs::read(path).map_err(|e| CaseError::Io {
        file: path.to_path_buf(),
        message: e.to_string(),
    })?;
    let text = String::from_utf8_lossy(&bytes).into_owned();
    parse(&text, path, &hex(&Sha256::digest(&bytes)))
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// sha256 of a byte string, hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    hex(&Sha256::digest(bytes))
}

/// Parses and validates case text (`file` is used in messages).
pub fn parse(text: &str, file: &Path, sha256: &str) -> Result<Case, CaseError> {
    let raw: RawCase = parse_toml(text, file)?;
    Validator {
        text,
        file,
        law_prefix: "law",
    }
    .case(raw, sha256)
}

/// Validates a table with the `[law]` schema of a case file that sits at the dotted
/// path `prefix` of `text` (e.g. `law.particle` in a bulk configuration); errors name
/// `prefix.normal.lambda_p` and its line.
pub(crate) fn validate_law(
    text: &str,
    file: &Path,
    prefix: &str,
    raw: &RawLaw,
) -> Result<ContactLaw, CaseError> {
    let v = Validator {
        text,
        file,
        law_prefix: prefix,
    };
    Ok(ContactLaw {
        normal: v.normal(&raw.normal)?,
        damping: v.damping(raw.damping.as_ref())?,
        tangential: v.tangential(raw.tangential.as_ref())?,
        rolling: v.rolling(raw.rolling.as_ref())?,
        capillary: v.capillary(raw.capillary.as_ref())?,
        bond: v.bond(raw.bond.as_ref())?,
    })
}

struct Validator<'a> {
    text: &'a str,
    file: &'a Path,
    /// Where the `[law]` table sits (`law` in a case file).
    law_prefix: &'a str,
}

type V<T> = Result<T, CaseError>;

impl Validator<'_> {
    fn err(
        &self,
        field: &str,
        message: impl Into<String>,
        allowed: impl Into<String>,
    ) -> CaseError {
        let remapped;
        let field = match field.strip_prefix("law.") {
            Some(rest) if self.law_prefix != "law" => {
                remapped = format!("{}.{rest}", self.law_prefix);
                remapped.as_str()
            }
            _ => field,
        };
        CaseError::Field {
            file: self.file.to_path_buf(),
            line: line_of(self.text, field),
            field: field.to_string(),
            message: message.into(),
            allowed: allowed.into(),
        }
    }

    fn positive(&self, field: &str, v: f64) -> V<f64> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(self.err(field, format!("{v} is not positive"), "> 0"))
        }
    }

    fn non_negative(&self, field: &str, v: f64) -> V<f64> {
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            Err(self.err(field, format!("{v} is negative"), ">= 0"))
        }
    }

    fn required<T>(&self, field: &str, v: Option<T>, allowed: &str) -> V<T> {
        v.ok_or_else(|| self.err(field, "missing", allowed))
    }

    fn choice<T: Copy>(&self, field: &str, v: &str, options: &[(&str, T)]) -> V<T> {
        options
            .iter()
            .find(|(k, _)| *k == v)
            .map(|(_, t)| *t)
            .ok_or_else(|| {
                let names: Vec<_> = options.iter().map(|(k, _)| *k).collect();
                self.err(field, format!("unknown value \"{v}\""), names.join(" | "))
            })
    }

    fn case(&self, raw: RawCase, sha256: &str) -> V<Case> {
        let materials = self.materials(&raw.materials)?;
        let (body_i, name_i) = self.body("bodies.i", &raw.bodies.i, &materials)?;
        let (body_j, name_j) = self.body("bodies.j", &raw.bodies.j, &materials)?;
        if matches!(body_i, Body::Wall { .. }) {
            return Err(self.err(
                "bodies.i.wall",
                "body i must be a sphere",
                "a wall only as body j",
            ));
        }
        let law = ContactLaw {
            normal: self.normal(&raw.law.normal)?,
            damping: self.damping(raw.law.damping.as_ref())?,
            tangential: self.tangential(raw.law.tangential.as_ref())?,
            rolling: self.rolling(raw.law.rolling.as_ref())?,
            capillary: self.capillary(raw.law.capillary.as_ref())?,
            bond: self.bond(raw.law.bond.as_ref())?,
        };
        let pair = PairParams::mix(&body_i, &body_j);
        let driver = self.driver(&raw.driver)?;
        self.stability(&law, &pair, &driver)?;
        let expect = raw
            .expect
            .iter()
            .enumerate()
            .map(|(i, e)| self.expect(i, e))
            .collect::<V<_>>()?;
        if raw.case.name.is_empty() {
            return Err(self.err("case.name", "empty", "a non-empty name"));
        }
        Ok(Case {
            name: raw.case.name,
            description: raw.case.description,
            file: self.file.to_path_buf(),
            sha256: sha256.to_string(),
            material_names: (name_i, name_j),
            body_i,
            body_j,
            law,
            driver,
            expect,
        })
    }

    fn materials(&self, raw: &BTreeMap<String, RawMaterial>) -> V<BTreeMap<String, Material>> {
        raw.iter()
            .map(|(name, m)| {
                let f = |k: &str| format!("materials.{name}.{k}");
                let nu = m.poisson_ratio;
                if !(nu > -1.0 && nu <= 0.5) {
                    return Err(self.err(
                        &f("poisson_ratio"),
                        format!("{nu} is outside the range"),
                        "-1 < ν <= 0.5",
                    ));
                }
                let rho = self.positive(&f("density_kg_m3"), m.density_kg_m3)?;
                let mat = match (m.youngs_modulus_pa, m.shear_modulus_pa) {
                    (Some(e), None) => Material {
                        youngs_modulus_pa: self.positive(&f("youngs_modulus_pa"), e)?,
                        poisson_ratio: nu,
                        density_kg_m3: rho,
                    },
                    (None, Some(g)) => Material::from_shear_modulus(
                        self.positive(&f("shear_modulus_pa"), g)?,
                        nu,
                        rho,
                    ),
                    _ => {
                        return Err(self.err(
                            &f("youngs_modulus_pa"),
                            "give exactly one of youngs_modulus_pa and shear_modulus_pa",
                            "one modulus [Pa] > 0",
                        ));
                    }
                };
                Ok((name.clone(), mat))
            })
            .collect()
    }

    fn body(
        &self,
        field: &str,
        b: &RawBody,
        mats: &BTreeMap<String, Material>,
    ) -> V<(Body, String)> {
        let material = *mats.get(&b.material).ok_or_else(|| {
            self.err(
                &format!("{field}.material"),
                format!("no material \"{}\"", b.material),
                mats.keys().cloned().collect::<Vec<_>>().join(" | "),
            )
        })?;
        let body = match (b.wall, b.radius_m) {
            (true, None) => Body::Wall { material },
            (true, Some(_)) => {
                return Err(self.err(
                    &format!("{field}.radius_m"),
                    "a wall has no radius",
                    "omit radius_m for a wall",
                ));
            }
            (false, r) => {
                let r = self.required(&format!("{field}.radius_m"), r, "radius [m] > 0")?;
                Body::Sphere {
                    radius_m: self.positive(&format!("{field}.radius_m"), r)?,
                    material,
                }
            }
        };
        Ok((body, b.material.clone()))
    }

    /// Rejects keys the chosen model does not read, so that nothing is silently ignored.
    fn only(&self, n: &RawNormal, model: &str, allowed: &[&str]) -> V<()> {
        let present = [
            ("variant", n.variant.is_some()),
            ("k1", n.k1.is_some()),
            ("k2", n.k2.is_some()),
            ("k", n.k.is_some()),
            ("lambda_p", n.lambda_p.is_some()),
            ("n", n.n.is_some()),
            ("x", n.x.is_some()),
            ("f0_n", n.f0_n.is_some()),
            ("surface_energy_j_m2", n.surface_energy_j_m2.is_some()),
            ("k_adh", n.k_adh.is_some()),
            ("contact_radius", n.contact_radius.is_some()),
            ("plasticity_depth", n.plasticity_depth.is_some()),
        ];
        for (key, is) in present {
            if is && !allowed.contains(&key) {
                return Err(self.err(
                    &format!("law.normal.{key}"),
                    format!("not a parameter of model \"{model}\""),
                    allowed.join(", "),
                ));
            }
        }
        Ok(())
    }

    fn normal(&self, n: &RawNormal) -> V<NormalLaw> {
        let f = |k: &str| format!("law.normal.{k}");
        let stiffness = |v: Option<f64>| -> V<Stiffness> {
            Ok(match v {
                Some(k) => Stiffness::Given(self.positive(&f("k1"), k)?),
                None => Stiffness::FromModulus,
            })
        };
        Ok(match n.model.as_str() {
            "eepa" => {
                self.only(
                    n,
                    "eepa",
                    &[
                        "variant",
                        "k1",
                        "lambda_p",
                        "n",
                        "x",
                        "f0_n",
                        "surface_energy_j_m2",
                        "k_adh",
                        "contact_radius",
                    ],
                )?;
                let variant = self.choice(
                    &f("variant"),
                    n.variant.as_deref().unwrap_or("liggghts"),
                    &[
                        ("liggghts", EepaVariant::Liggghts),
                        ("thakur", EepaVariant::Thakur),
                    ],
                )?;
                let lambda_p = self.required(&f("lambda_p"), n.lambda_p, "0 <= λp < 1")?;
                if !(0.0..1.0).contains(&lambda_p) {
                    return Err(self.err(
                        &f("lambda_p"),
                        format!("{lambda_p} is outside the range"),
                        "0 <= λp < 1",
                    ));
                }
                let exponent = |k: &str, v: Option<f64>| -> V<f64> {
                    let v = self.required(&f(k), v, "> 0")?;
                    self.positive(&f(k), v)
                };
                let adhesion = match (n.surface_energy_j_m2, n.k_adh) {
                    (Some(_), Some(_)) => {
                        return Err(self.err(
                            &f("k_adh"),
                            "give surface_energy_j_m2 or k_adh, not both",
                            "one adhesion source",
                        ));
                    }
                    (Some(g), None) => {
                        Adhesion::SurfaceEnergy(self.non_negative(&f("surface_energy_j_m2"), g)?)
                    }
                    (None, Some(k)) => Adhesion::Fixed(self.non_negative(&f("k_adh"), k)?),
                    (None, None) => Adhesion::SurfaceEnergy(0.0),
                };
                let contact_radius = self.choice(
                    &f("contact_radius"),
                    n.contact_radius.as_deref().unwrap_or("geometric"),
                    &[
                        ("geometric", ContactRadius::Geometric),
                        ("hertz", ContactRadius::Hertz),
                    ],
                )?;
                if variant == EepaVariant::Liggghts && contact_radius != ContactRadius::Geometric {
                    return Err(self.err(
                        &f("contact_radius"),
                        "the liggghts variant always uses the geometric radius",
                        "geometric (or variant = \"thakur\")",
                    ));
                }
                let f0_n = n.f0_n.unwrap_or(0.0);
                if !f0_n.is_finite() {
                    return Err(self.err(&f("f0_n"), "not finite", "a force [N]"));
                }
                NormalLaw::Eepa(Eepa {
                    variant,
                    k1: stiffness(n.k1)?,
                    lambda_p,
                    n: exponent("n", n.n)?,
                    x: exponent("x", n.x)?,
                    f0_n,
                    adhesion,
                    contact_radius,
                })
            }
            "hertz" => {
                self.only(n, "hertz", &["k1"])?;
                NormalLaw::Hertz(Hertz {
                    k1: stiffness(n.k1)?,
                })
            }
            "luding" => {
                self.only(
                    n,
                    "luding",
                    &["k1", "k2", "lambda_p", "k_adh", "plasticity_depth"],
                )?;
                let k1 = self.positive(&f("k1"), self.required(&f("k1"), n.k1, "k1 [N/m] > 0")?)?;
                let k2 = match (n.k2, n.lambda_p) {
                    (Some(k2), None) => k2,
                    (None, Some(l)) if (0.0..1.0).contains(&l) => k1 / (1.0 - l),
                    (None, Some(l)) => {
                        return Err(self.err(
                            &f("lambda_p"),
                            format!("{l} is outside the range"),
                            "0 <= λp < 1",
                        ));
                    }
                    _ => {
                        return Err(self.err(
                            &f("k2"),
                            "give exactly one of k2 and lambda_p",
                            "k2 > k1 [N/m]",
                        ));
                    }
                };
                if k2.is_nan() || k2 <= k1 {
                    return Err(self.err(
                        &f("k2"),
                        format!("{k2} is not above k1 = {k1}"),
                        "k2 > k1 (YADE: \"k1 have to be less as kp\")",
                    ));
                }
                let k_adh = self.non_negative(&f("k_adh"), n.k_adh.unwrap_or(0.0))?;
                let plasticity_depth = n
                    .plasticity_depth
                    .map(|p| self.positive(&f("plasticity_depth"), p))
                    .transpose()?;
                NormalLaw::Luding(Luding {
                    k1,
                    k2,
                    k_adh,
                    plasticity_depth,
                })
            }
            "linear" => {
                self.only(n, "linear", &["k"])?;
                NormalLaw::Linear(LinearSpring {
                    k: self.positive(&f("k"), self.required(&f("k"), n.k, "k [N/m] > 0")?)?,
                })
            }
            other => {
                return Err(self.err(
                    &f("model"),
                    format!("unknown model \"{other}\""),
                    "eepa | hertz | luding | linear",
                ));
            }
        })
    }

    fn damping_law(&self, field: &str, v: Option<&str>) -> V<DampingLaw> {
        self.choice(
            field,
            v.unwrap_or("none"),
            &[
                ("none", DampingLaw::None),
                ("linear_k1", DampingLaw::LinearK1),
                ("hertz_tsuji", DampingLaw::HertzTsuji),
                ("viscous", DampingLaw::Viscous),
            ],
        )
    }

    fn damping(&self, d: Option<&RawDamping>) -> V<Damping> {
        let Some(d) = d else {
            return Ok(Damping::default());
        };
        let restitution = d.restitution.unwrap_or(1.0);
        if !(restitution > 0.0 && restitution <= 1.0) {
            return Err(self.err(
                "law.damping.restitution",
                format!("{restitution} is outside the range"),
                "0 < e <= 1",
            ));
        }
        Ok(Damping {
            normal: self.damping_law("law.damping.normal", d.normal.as_deref())?,
            tangential: self.damping_law("law.damping.tangential", d.tangential.as_deref())?,
            restitution,
            coefficient_ns_m: self.non_negative(
                "law.damping.coefficient_ns_m",
                d.coefficient_ns_m.unwrap_or(0.0),
            )?,
            limit_force: d.limit_force.unwrap_or(true),
        })
    }

    fn tangential(&self, t: Option<&RawTangential>) -> V<Tangential> {
        let Some(t) = t else {
            return Ok(Tangential::default());
        };
        Ok(Tangential {
            model: self.choice(
                "law.tangential.model",
                &t.model,
                &[
                    ("none", TangentialModel::None),
                    ("mindlin", TangentialModel::Mindlin),
                    ("linear", TangentialModel::Linear),
                ],
            )?,
            friction: self.non_negative("law.tangential.friction", t.friction.unwrap_or(0.0))?,
            stiffness_factor: self.non_negative(
                "law.tangential.stiffness_factor",
                t.stiffness_factor.unwrap_or(2.0 / 7.0),
            )?,
            friction_limit: self.choice(
                "law.tangential.friction_limit",
                t.friction_limit.as_deref().unwrap_or("total_normal"),
                &[
                    ("total_normal", FrictionLimit::TotalNormal),
                    ("thakur", FrictionLimit::Thakur),
                ],
            )?,
            spring: self.choice(
                "law.tangential.spring",
                t.spring.as_deref().unwrap_or("incremental"),
                &[
                    ("incremental", TangentialSpring::Incremental),
                    ("total_displacement", TangentialSpring::TotalDisplacement),
                ],
            )?,
        })
    }

    fn rolling(&self, r: Option<&RawRolling>) -> V<Rolling> {
        let Some(r) = r else {
            return Ok(Rolling::default());
        };
        Ok(Rolling {
            model: self.choice(
                "law.rolling.model",
                &r.model,
                &[
                    ("none", RollingModel::None),
                    ("cdt", RollingModel::Cdt),
                    ("cdt_kn_delta", RollingModel::CdtKnDelta),
                    ("epsd2", RollingModel::Epsd2),
                ],
            )?,
            friction: self.non_negative("law.rolling.friction", r.friction.unwrap_or(0.0))?,
        })
    }

    /// `[law.capillary]`: γ defaults to water (0.072 N/m), θ to 0 (perfect wetting).
    fn capillary(&self, r: Option<&RawCapillary>) -> V<Option<Capillary>> {
        let Some(r) = r else {
            return Ok(None);
        };
        let c = Capillary {
            volume_m3: self.required("law.capillary.volume_m3", r.volume_m3, "> 0 m³")?,
            surface_tension_n_m: r
                .surface_tension_n_m
                .unwrap_or(crate::contact::capillary::WATER_SURFACE_TENSION_N_M),
            contact_angle_rad: r.contact_angle_rad.unwrap_or(0.0),
        };
        c.validate()
            .map_err(|(f, m, a)| self.err(&format!("law.capillary.{f}"), m, a))?;
        Ok(Some(c))
    }

    /// `[law.bond]`: λ̄ defaults to 1, the formation gap to 0 (touching pairs).
    fn bond(&self, r: Option<&RawBond>) -> V<Option<ParallelBond>> {
        let Some(r) = r else {
            return Ok(None);
        };
        let req = |k: &str, v: Option<f64>| self.required(&format!("law.bond.{k}"), v, "> 0");
        let b = ParallelBond {
            normal_stiffness_pa_m: req("normal_stiffness_pa_m", r.normal_stiffness_pa_m)?,
            shear_stiffness_pa_m: req("shear_stiffness_pa_m", r.shear_stiffness_pa_m)?,
            radius_multiplier: r.radius_multiplier.unwrap_or(1.0),
            tensile_strength_pa: req("tensile_strength_pa", r.tensile_strength_pa)?,
            shear_strength_pa: req("shear_strength_pa", r.shear_strength_pa)?,
            formation_gap_m: r.formation_gap_m.unwrap_or(0.0),
        };
        b.validate()
            .map_err(|(f, m, a)| self.err(&format!("law.bond.{f}"), m, a))?;
        Ok(Some(b))
    }

    fn driver(&self, d: &RawDriver) -> V<Driver> {
        let dt = self.positive("driver.time_step_s", d.time_step_s)?;
        if d.output_every == 0 {
            return Err(self.err("driver.output_every", "0", ">= 1 step"));
        }
        match d.kind.as_str() {
            "path" => {
                let w = self.required(
                    "driver.waypoints_m",
                    d.waypoints_m.clone(),
                    "at least two overlaps [m]",
                )?;
                if w.len() < 2 || w.iter().any(|x| !x.is_finite()) {
                    return Err(self.err(
                        "driver.waypoints_m",
                        "needs at least two finite overlaps",
                        "[δ0, δ1, …] in m",
                    ));
                }
                if w.iter().all(|&x| x <= 0.0) {
                    return Err(self.err(
                        "driver.waypoints_m",
                        "the path never makes contact (no positive overlap)",
                        "at least one waypoint > 0 m",
                    ));
                }
                if w.windows(2).any(|p| p[0] == p[1]) {
                    return Err(self.err(
                        "driver.waypoints_m",
                        "two equal consecutive waypoints",
                        "each segment moves",
                    ));
                }
                let speed = self.positive(
                    "driver.speed_m_s",
                    self.required("driver.speed_m_s", d.speed_m_s, "> 0 m/s")?,
                )?;
                Ok(Driver::Path(PathDriver {
                    waypoints_m: w,
                    speed_m_s: speed,
                    time_step_s: dt,
                    output_every: d.output_every,
                }))
            }
            "impact" => {
                let v = self.required("driver.normal_speed_m_s", d.normal_speed_m_s, "> 0 m/s")?;
                Ok(Driver::Impact(ImpactDriver {
                    normal_speed_m_s: self.positive("driver.normal_speed_m_s", v)?,
                    tangential_speed_m_s: d.tangential_speed_m_s.unwrap_or(0.0),
                    angular_velocity_rad_s: d.angular_velocity_rad_s.unwrap_or(0.0),
                    initial_gap_m: self
                        .non_negative("driver.initial_gap_m", d.initial_gap_m.unwrap_or(0.0))?,
                    time_step_s: dt,
                    output_every: d.output_every,
                    max_time_s: self.positive("driver.max_time_s", d.max_time_s.unwrap_or(1.0))?,
                }))
            }
            other => Err(self.err(
                "driver.kind",
                format!("unknown driver \"{other}\""),
                "path | impact",
            )),
        }
    }

    /// Rejects a time step above the stability limit of the stiffest branch.
    fn stability(&self, law: &ContactLaw, pair: &PairParams, driver: &Driver) -> V<()> {
        let k = law.normal.constants(pair);
        let (dt, max_overlap) = match driver {
            Driver::Path(p) => (
                p.time_step_s,
                p.waypoints_m.iter().cloned().fold(0.0, f64::max),
            ),
            Driver::Impact(i) => {
                // Peak overlap of the virgin curve from ½m*v² = k1 δ^(n+1)/(n+1), +50 %.
                let v2 = i.normal_speed_m_s.powi(2) + i.tangential_speed_m_s.powi(2);
                (
                    i.time_step_s,
                    1.5 * ((k.n + 1.0) * pair.m_star * v2 / (2.0 * k.k1)).powf(1.0 / (k.n + 1.0)),
                )
            }
        };
        let limit = stable_time_step(law, pair, max_overlap);
        if dt > limit {
            return Err(self.err(
                "driver.time_step_s",
                format!("{dt:e} s is above the stability limit {limit:.3e} s of the stiffest branch (k2 at δ = {max_overlap:.3e} m, safety factor {TIME_STEP_SAFETY})"),
                format!("<= {limit:.3e} s"),
            ));
        }
        Ok(())
    }

    fn expect(&self, i: usize, e: &RawExpect) -> V<Expect> {
        let field = format!("expect[{i}].quantity");
        let expected = match (e.value, &e.closed_form) {
            (Some(v), None) => Expected::Value(v),
            (None, Some(c)) => Expected::ClosedForm(c.clone()),
            _ => {
                return Err(self.err(
                    &field,
                    format!(
                        "check \"{}\" needs exactly one of value and closed_form",
                        e.quantity
                    ),
                    "value = … or closed_form = \"…\"",
                ));
            }
        };
        if e.rel_tol.is_none() && e.abs_tol.is_none() {
            return Err(self.err(
                &field,
                format!("check \"{}\" has no tolerance", e.quantity),
                "rel_tol and/or abs_tol",
            ));
        }
        Ok(Expect {
            quantity: e.quantity.clone(),
            expected,
            rel_tol: e.rel_tol.unwrap_or(0.0),
            abs_tol: e.abs_tol.unwrap_or(0.0),
            at_m: e.at_m,
            segment: e.segment,
            branch: e.branch.clone(),
            case: e.case.clone(),
            curve: e.curve.clone(),
            source: e.source.clone(),
        })
    }
}

/// Largest stable time step [s]: the central-difference limit of a damped linear
/// oscillator, Δt_c = (2/ω)(√(1+ζ²) − ζ) (Belytschko et al., *Nonlinear Finite
/// Elements*, §6.3), with ω² = k/m* for the stiffest tangent k (k2 branch at the
/// largest overlap), times [`TIME_STEP_SAFETY`].
pub fn stable_time_step(law: &ContactLaw, pair: &PairParams, max_overlap: f64) -> f64 {
    let k = law.normal.constants(pair);
    let stiff = law
        .normal
        .stiffest_tangent(&k, max_overlap.max(1e-12))
        .max(1e-300);
    let gamma = law
        .damping
        .normal
        .coefficient(&law.damping, pair.m_star, k.k1, stiff);
    let omega = (stiff / pair.m_star).sqrt();
    let zeta = gamma / (2.0 * (pair.m_star * stiff).sqrt());
    TIME_STEP_SAFETY * 2.0 / omega * ((1.0 + zeta * zeta).sqrt() - zeta)
}
