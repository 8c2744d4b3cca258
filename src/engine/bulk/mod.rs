//! Bulk tests on the external engines (issue 5): the same configuration file as the
//! native protocols (`fixtures/bulk/*.toml`) becomes a complete LIGGGHTS deck or YADE
//! script: the same apparatus (scaled), the same inserted particles (written by
//! [`crate::protocol::export`] from the native insertion with the same seed), the same
//! contact law and parameters, the same protocol (settling criterion, platen speed,
//! seating stress, target force, unloading until the platen leaves the sample), and the
//! same observables, written as `XCHECK` lines (format in [`parse`] and
//! `docs/engines.md`, "Bulk").
//!
//! Implemented: sealed compression (LIGGGHTS `edinburgh`/`hertz`, YADE Hertz–Mindlin
//! and YADE Luding in native mode),
//! the settle case (LIGGGHTS `hertz`, YADE Hertz–Mindlin) and the angle of repose,
//! lifting cylinder and funnel (both engines; the final bed is read by the native heap
//! reading; the funnel is recorded in the Hertz limit only: the paper's soil jams the
//! native funnel, docs/bulk.md).

pub mod liggghts;
pub mod parse;
pub mod yade;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::engine::{Deck, EngineKind};
use crate::error::{Error, Result};
use crate::protocol::config::{self, CompressionConfig};

/// Who produced a set of bulk metrics.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Producer {
    /// The native solver (`src/bulk/`).
    Rust,
    /// An external engine.
    Engine(EngineKind),
}

impl Producer {
    /// `rust`, `liggghts`, `yade`.
    pub fn name(self) -> &'static str {
        match self {
            Producer::Rust => "rust",
            Producer::Engine(k) => k.name(),
        }
    }

    /// Parses `rust`, `liggghts`, `yade`.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "rust" | "native" => Some(Producer::Rust),
            other => EngineKind::parse(other).map(Producer::Engine),
        }
    }
}

/// The bulk metrics of one run (one seed, one producer). Units SI; names:
/// `axial_strain` [-], `peak_stress_pa` [Pa], `solid_fraction` [-] (at h0),
/// `coordination` [-] (after settling, sphere–sphere contacts only),
/// `angle_of_repose_deg`, `discharged_mass_kg`, `z_cm_m`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BulkMetrics {
    /// `rust`, `liggghts`, `yade`.
    pub producer: String,
    /// Test (`compression`).
    pub test: String,
    /// Configuration name.
    pub config: String,
    /// Seed of the insertion.
    pub seed: u64,
    /// Geometry scale.
    pub scale: f64,
    /// Particles at the start.
    pub particles: usize,
    /// Time step [s].
    pub time_step_s: f64,
    /// Metrics by name.
    pub metrics: BTreeMap<String, f64>,
    /// Loading branch of the stress–strain curve (strain [-], stress [Pa]), decimated.
    #[serde(default)]
    pub curve: Vec<(f64, f64)>,
}

/// What a configuration file is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ConfigInfo {
    /// `name` of the file.
    pub name: String,
    /// `compression`, `repose` or `settle`.
    pub test: String,
    /// A one-line description of the particle law (`eepa liggghts n = 1.5 …`).
    pub law: String,
}

/// The bulk test tables recognised at the top level of a configuration.
pub const BULK_TABLES: [&str; 3] = ["compression", "repose", "settle"];

/// True when `path` is a bulk configuration: a TOML file with a top-level
/// `[compression]`, `[repose]` or `[settle]` table (two-particle cases have `[driver]`).
pub fn is_bulk_config(path: &Path) -> bool {
    let Ok(text) = std::fs::read_to_string(path) else {
        return false;
    };
    let Ok(v) = text.parse::<toml::Table>() else {
        return false;
    };
    BULK_TABLES
        .iter()
        .any(|k| v.get(*k).is_some_and(|t| t.is_table()))
}

fn test_of(path: &Path) -> Result<String> {
    let text = crate::case::read_text(path)?;
    let v: toml::Table = crate::case::parse_toml(&text, path)?;
    BULK_TABLES
        .iter()
        .find(|k| v.get(**k).is_some_and(|t| t.is_table()))
        .map(|k| k.to_string())
        .ok_or_else(|| {
            Error::Case(crate::error::CaseError::Field {
                file: path.to_path_buf(),
                line: 0,
                field: "compression".into(),
                message: "no bulk test table".into(),
                allowed: "[compression] | [repose] | [settle]".into(),
            })
        })
}

fn law_text(l: &crate::contact::ContactLaw) -> String {
    use crate::contact::NormalLaw;
    let normal = match l.normal {
        NormalLaw::Eepa(e) => format!(
            "EEPA ({:?} variant) n = {}, X = {}, λp = {}, {:?}",
            e.variant, e.n, e.x, e.lambda_p, e.adhesion
        ),
        NormalLaw::Hertz(_) => "Hertz".into(),
        NormalLaw::Luding(x) => match x.plasticity_depth {
            Some(phi) => format!(
                "Luding k1 = {}, kp = {}, kc = {}, PhiF = {phi} (YADE native mode: k2 interpolated with the previous step's δmax, δp capped at PhiF·a*; walls elastic with kp, G1)",
                x.k1, x.k2, x.k_adh
            ),
            None => format!(
                "Luding k1 = {}, kp = {}, kc = {} (overridden mode: EEPA n = X = 1)",
                x.k1, x.k2, x.k_adh
            ),
        },
        NormalLaw::Linear(_) => "linear".into(),
    };
    format!(
        "{normal}; damping {:?}/{:?} e = {}; tangential {:?} μ = {}; rolling {:?} μr = {}",
        l.damping.normal,
        l.damping.tangential,
        if l.damping.normal == crate::contact::DampingLaw::Viscous {
            format!(
                "{} (c = {} N·s/m)",
                l.damping.restitution, l.damping.coefficient_ns_m
            )
        } else {
            l.damping.restitution.to_string()
        },
        l.tangential.model,
        l.tangential.friction,
        l.rolling.model,
        l.rolling.friction
    )
}

/// Name, test and law of a bulk configuration.
pub fn describe(path: &Path) -> Result<ConfigInfo> {
    let test = test_of(path)?;
    let (name, law) = match test.as_str() {
        "compression" => {
            let c = config::load_compression(path)?;
            (c.common.name.clone(), law_text(&c.common.particle_law))
        }
        "repose" => {
            let c = config::load_repose(path)?;
            (c.common.name.clone(), law_text(&c.common.particle_law))
        }
        "settle" => (
            load_settle(path, 1)?.0,
            "Hertz; damping HertzTsuji/HertzTsuji e = 0.4; tangential Mindlin μ = 0.55; rolling None (perf-settle CASE.md)".into(),
        ),
        _ => (
            path.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default(),
            String::new(),
        ),
    };
    Ok(ConfigInfo { name, test, law })
}

/// What a producer runs for a configuration (the report's "laws compared").
pub fn law_label(p: Producer, info: &ConfigInfo) -> String {
    match p {
        Producer::Rust => format!("native: {}", info.law),
        Producer::Engine(EngineKind::Liggghts) => {
            format!(
                "LIGGGHTS 3.8.0 {} (same parameters; differences: docs/engines.md, Bulk)",
                if info.law.starts_with("EEPA") {
                    "`edinburgh` + `rolling_friction` (cdt/epsd2)"
                } else {
                    "`hertz tangential history`"
                }
            )
        }
        Producer::Engine(EngineKind::Yade) => {
            if info.law.starts_with("Hertz") {
                "YADE 2023.02a Law2_ScGeom_MindlinPhys_Mindlin (Hertz–Mindlin, βn = √(5/6)|β(e)|, walls hertzian=True, NewtonIntegrator damping 0)".into()
            } else if info.law.starts_with("Luding") && info.law.contains("PhiF") {
                "YADE 2023.02a Law2_ScGeom_LudingPhys_Basic, native mode (LudingMat k1, kp, kc, ks, PhiF, G0, frictionAngle; every constant mixed as 2ab/(a+b); one-step k2 lag; walls and facets elastic with kp, G1; dt set by hand; NewtonIntegrator damping 0)".into()
            } else {
                "YADE 2023.02a: no counterpart for this law".into()
            }
        }
    }
}

/// The particle law of a compression or repose configuration (`None` for settle).
fn particle_law_of(path: &Path) -> Result<Option<crate::contact::ContactLaw>> {
    Ok(match test_of(path)?.as_str() {
        "compression" => Some(config::load_compression(path)?.common.particle_law),
        "repose" => Some(config::load_repose(path)?.common.particle_law),
        _ => None,
    })
}

/// What differs between two producers on a configuration beyond the laws themselves
/// (the report's "per pair" notes): the tangential spring of the Mindlin laws (B8/B12:
/// native incremental or total displacement, LIGGGHTS total displacement, YADE
/// incremental) and, for Luding, what the native twin of YADE's law does not copy.
pub fn pair_notes(path: &Path, producers: &[Producer]) -> Result<Vec<String>> {
    use crate::contact::{NormalLaw, TangentialModel, TangentialSpring};
    let Some(law) = particle_law_of(path)? else {
        return Ok(vec![]);
    };
    let luding = matches!(law.normal, NormalLaw::Luding(_));
    let mindlin = law.tangential.model == TangentialModel::Mindlin;
    let native_spring = law.tangential.spring;
    let spring = |p: Producer| match p {
        Producer::Rust => native_spring,
        Producer::Engine(EngineKind::Liggghts) => TangentialSpring::TotalDisplacement,
        Producer::Engine(EngineKind::Yade) => TangentialSpring::Incremental,
    };
    let name = |s: TangentialSpring| match s {
        TangentialSpring::Incremental => "incremental",
        TangentialSpring::TotalDisplacement => "total displacement",
    };
    let mut notes = Vec::new();
    for (i, &a) in producers.iter().enumerate() {
        for &b in &producers[i + 1..] {
            let pair = format!("{}–{}", a.name(), b.name());
            if luding {
                if matches!(b, Producer::Engine(EngineKind::Yade))
                    || matches!(a, Producer::Engine(EngineKind::Yade))
                {
                    notes.push(format!(
                        "{pair}: the same Luding law in YADE's native mode on both sides (k2 interpolated with the previous step's δmax, δp capped at PhiF·a*, walls and facets elastic with kp after a zero first step: G1), the same harmonic-mean constants, a constant ks (so the spring kind is immaterial; both cap only its spring part); not copied: the torque lever (native R, YADE the contact point at R − δ/2) and YADE's first-order rotation of the shear force (docs/engines.md, Bulk, B9)"
                    ));
                }
                continue;
            }
            if !mindlin {
                continue;
            }
            let (sa, sb) = (spring(a), spring(b));
            if sa == sb {
                notes.push(format!(
                    "{pair}: the same tangential spring ({}; B8)",
                    name(sa)
                ));
            } else {
                let twin = if a == Producer::Rust && sa == TangentialSpring::Incremental {
                    " — the configuration matched to LIGGGHTS is the total-displacement twin (`[law.*.tangential] spring = \"total_displacement\"`, e.g. fixtures/bulk/ci/compression_eepa_total_displacement.toml)"
                } else {
                    ""
                };
                let tie = if matches!(b, Producer::Engine(EngineKind::Liggghts)) {
                    twin
                } else {
                    ""
                };
                notes.push(format!(
                    "{pair}: the tangential spring differs: {} {} vs {} {} (Mindlin's varying k_t makes the spring path dependent; in bulk the total-displacement bed settles looser: solid fraction −0.02, coordination −0.4 on compression_eepa, finding B12){tie}",
                    a.name(),
                    name(sa),
                    b.name(),
                    name(sb)
                ));
            }
        }
    }
    Ok(notes)
}

fn unsupported(test: &str, what: &str) -> Error {
    Error::Invalid(format!(
        "bulk {test}: {what} is not implemented (issue 5: compression, settle and repose only; see docs/engines.md §9)"
    ))
}

fn config_sha(path: &Path) -> String {
    crate::case::sha256_hex(&std::fs::read(path).unwrap_or_default())
}

/// Writes the deck of a bulk configuration for an engine (not run).
pub fn deck_bulk(kind: EngineKind, path: &Path, seed: u64, scale: f64) -> Result<Deck> {
    let test = test_of(path)?;
    match test.as_str() {
        "settle" => {
            let (name, c) = load_settle(path, seed)?;
            if scale != 1.0 {
                return Err(Error::Invalid(format!(
                    "{}: the settle case has no apparatus to scale (--scale {scale}); set settle.n_side",
                    path.display()
                )));
            }
            let sha = config_sha(path);
            Ok(match kind {
                EngineKind::Liggghts => liggghts::settle_deck(&name, &c, &sha),
                EngineKind::Yade => yade::settle_deck(&name, &c, &sha),
            })
        }
        "compression" => {
            let cfg = config::load_compression(path)?;
            Ok(compression_deck(kind, &cfg, &config_sha(path), seed, scale)?.0)
        }
        "repose" => {
            let cfg = config::load_repose(path)?;
            let (packing, app) = crate::protocol::export::repose_packing(&cfg, seed, scale)?;
            let sha = config_sha(path);
            match kind {
                EngineKind::Liggghts => {
                    liggghts::repose_deck(&cfg, &packing, &app, seed, scale, &sha)
                }
                EngineKind::Yade => yade::repose_deck(&cfg, &packing, &app, seed, scale, &sha),
            }
        }
        t => Err(unsupported(t, &format!("the {kind} deck"))),
    }
}

/// The compression deck of an in-memory configuration (`sha`: the sha256 the deck
/// header names, normally the configuration file's) with the native insertion at
/// this seed and scale as its particles; returns the deck and that packing.
pub fn compression_deck(
    kind: EngineKind,
    cfg: &CompressionConfig,
    sha: &str,
    seed: u64,
    scale: f64,
) -> Result<(Deck, crate::protocol::export::Packing)> {
    let packing = crate::protocol::export::compression_packing(cfg, seed, scale)?;
    let deck = match kind {
        EngineKind::Liggghts => liggghts::compression_deck(cfg, &packing, seed, scale, sha),
        EngineKind::Yade => yade::compression_deck(cfg, &packing, seed, scale, sha),
    }?;
    Ok((deck, packing))
}

/// Runs an in-memory compression configuration on an engine in `out` (deck of
/// [`compression_deck`]) and parses the metrics (SI: `axial_strain` [-],
/// `solid_fraction` [-] at h0, `peak_stress_pa`, `coordination`); returns the deck
/// run and the metrics. Missing engine, crash, timeout or a log without the
/// `XCHECK` lines → an error naming the deck.
pub fn run_compression(
    kind: EngineKind,
    cfg: &CompressionConfig,
    sha: &str,
    seed: u64,
    scale: f64,
    out: &Path,
) -> Result<(Deck, BulkMetrics)> {
    let (deck, packing) = compression_deck(kind, cfg, sha, seed, scale)?;
    deck.write(out)?;
    let exe = crate::engine::process::find_engine(kind)?;
    let text = run_engine(&exe, &deck, out)?;
    let m = parse::compression_metrics(
        &text,
        &CompressionGeometry::of(cfg, scale),
        packing.volume_m3(),
    )
    .map_err(|e| fail(&deck, out, &e))?;
    let metrics = BulkMetrics {
        producer: kind.name().into(),
        test: "compression".into(),
        config: cfg.common.name.clone(),
        seed,
        scale,
        particles: packing.bodies(),
        time_step_s: deck_time_step(&deck).unwrap_or(packing.time_step_s),
        metrics: m.metrics,
        curve: m.curve,
    };
    Ok((deck, metrics))
}

/// `[settle]` table of a settle configuration (defaults: the perf-settle CASE.md).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSettle {
    n_side: Option<usize>,
    spacing_m: Option<f64>,
    radius_m: Option<f64>,
    jitter_m: Option<f64>,
    steps: Option<u64>,
    time_step_s: Option<f64>,
    skin_m: Option<f64>,
}

#[derive(Debug, Deserialize)]
struct RawSettleFile {
    name: String,
    #[serde(default)]
    #[allow(dead_code)]
    description: String,
    settle: RawSettle,
}

/// Loads a settle configuration: the perf-settle case (`protocol::settle`) with the
/// `[settle]` overrides; `seed` replaces the jitter seed. `scale` must be 1 (the
/// case has no apparatus to scale; use `n_side`).
pub fn load_settle(
    path: &Path,
    seed: u64,
) -> Result<(String, crate::protocol::settle::SettleCase)> {
    let text = crate::case::read_text(path)?;
    let raw: RawSettleFile = crate::case::parse_toml(&text, path)?;
    let d = crate::protocol::settle::SettleCase::default();
    let r = raw.settle;
    let c = crate::protocol::settle::SettleCase {
        n_side: r.n_side.unwrap_or(d.n_side),
        spacing_m: r.spacing_m.unwrap_or(d.spacing_m),
        radius_m: r.radius_m.unwrap_or(d.radius_m),
        jitter_m: r.jitter_m.unwrap_or(d.jitter_m),
        seed,
        steps: r.steps.unwrap_or(d.steps),
        time_step_s: r.time_step_s.unwrap_or(d.time_step_s),
        skin_m: r.skin_m.unwrap_or(d.skin_m),
        spring: d.spring,
    };
    let bad = |field: &str, msg: String| {
        Error::Case(crate::error::CaseError::Field {
            file: path.to_path_buf(),
            line: crate::case::line_of(&text, field),
            field: field.into(),
            message: msg,
            allowed: "> 0; 2·radius + 2·jitter < spacing".into(),
        })
    };
    if c.n_side == 0
        || c.steps == 0
        || c.time_step_s.is_nan()
        || c.time_step_s <= 0.0
        || c.radius_m.is_nan()
        || c.radius_m <= 0.0
    {
        return Err(bad(
            "settle",
            "n_side, steps, time_step_s, radius_m must be positive".into(),
        ));
    }
    if 2.0 * (c.radius_m + c.jitter_m) >= c.spacing_m {
        return Err(bad(
            "settle.spacing_m",
            format!("{} m lets jittered spheres overlap", c.spacing_m),
        ));
    }
    Ok((raw.name, c))
}

/// Scaled constants of a compression run (shared by the decks and the parser).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CompressionGeometry {
    /// Cylinder radius [m].
    pub radius_m: f64,
    /// Cylinder height [m].
    pub height_m: f64,
    /// Cross-section [m²].
    pub area_m2: f64,
    /// Seating force [N].
    pub seating_n: f64,
    /// Target force [N] (scale²).
    pub target_n: f64,
    /// Which crossing of the seating force gives h0.
    pub seating: crate::protocol::config::Seating,
}

impl CompressionGeometry {
    /// From the configuration and scale, as [`crate::protocol::compression::run`].
    pub fn of(cfg: &CompressionConfig, scale: f64) -> Self {
        let r = 0.5 * cfg.inner_diameter_m * scale;
        let area = std::f64::consts::PI * r * r;
        Self {
            radius_m: r,
            height_m: cfg.height_m * scale,
            area_m2: area,
            seating_n: cfg.seating_stress_pa * area,
            target_n: cfg.target_force_n * scale * scale,
            seating: cfg.seating,
        }
    }
}

/// Writes the deck into `out`, runs the engine and parses the metrics
/// (`out/metrics.json`, written atomically).
pub fn run_bulk(
    kind: EngineKind,
    path: &Path,
    seed: u64,
    scale: f64,
    out: &Path,
) -> Result<BulkMetrics> {
    let test = test_of(path)?;
    if test == "compression" {
        let cfg = config::load_compression(path)?;
        let (_, metrics) = run_compression(kind, &cfg, &config_sha(path), seed, scale, out)?;
        return write_metrics(out, metrics);
    }
    let deck = deck_bulk(kind, path, seed, scale)?;
    deck.write(out)?;
    let exe = crate::engine::process::find_engine(kind)?;
    let text = run_engine(&exe, &deck, out)?;
    let metrics = match test.as_str() {
        "settle" => {
            let (name, c) = load_settle(path, seed)?;
            BulkMetrics {
                producer: kind.name().into(),
                test: "settle".into(),
                config: name,
                seed,
                scale,
                particles: c.n_side.pow(3),
                time_step_s: c.time_step_s,
                metrics: parse::settle_metrics(&text).map_err(|e| fail(&deck, out, &e))?,
                curve: vec![],
            }
        }
        _ => repose_engine_metrics(kind, path, seed, scale, &deck, &text, out)?,
    };
    write_metrics(out, metrics)
}

/// Writes `out/metrics.json` (atomically) and returns the metrics.
fn write_metrics(out: &Path, metrics: BulkMetrics) -> Result<BulkMetrics> {
    let json = serde_json::to_string_pretty(&metrics).map_err(|e| Error::Invalid(e.to_string()))?;
    crate::io::write_atomic(&out.join("metrics.json"), json.as_bytes())?;
    Ok(metrics)
}

/// The repose metrics of an engine run: `XCHECK SETTLED` and `DONE` from the log,
/// the final bed from `final.particles`, read by the native heap reading.
fn repose_engine_metrics(
    kind: EngineKind,
    path: &Path,
    seed: u64,
    scale: f64,
    deck: &Deck,
    text: &str,
    out: &Path,
) -> Result<BulkMetrics> {
    let cfg = config::load_repose(path)?;
    let (packing, app) = crate::protocol::export::repose_packing(&cfg, seed, scale)?;
    let o = parse::parse(text).map_err(|e| fail(deck, out, &e))?;
    if o.settled.is_none() || o.done.is_none() {
        return Err(fail(
            deck,
            out,
            "no `XCHECK SETTLED` or `XCHECK DONE` line: the run stopped early",
        ));
    }
    let file = out.join("final.particles");
    let bed_text = std::fs::read_to_string(&file)
        .map_err(|e| fail(deck, out, &format!("{}: {e}", file.display())))?;
    let bed = parse::final_bed(&bed_text)
        .map_err(|e| fail(deck, out, &format!("{}: {e}", file.display())))?;
    let mut h = crate::protocol::repose::read_heap(
        &bed.bed(),
        cfg.azimuths,
        &app,
        crate::protocol::repose::d_max(&cfg.common),
    );
    // Spheres that rolled out of the LIGGGHTS box are lost (`thermo_modify lost
    // ignore`); they left the funnel first, so the discharged mass is the packing's mass
    // minus what is still above the outlet.
    if let Some(z_out) = app.outlet_height_m() {
        let total: f64 = (0..packing.len())
            .map(|i| {
                packing.density[i] * 4.0 / 3.0 * std::f64::consts::PI * packing.radius[i].powi(3)
            })
            .sum();
        let above: f64 = (0..bed.mass.len())
            .filter(|&i| bed.position[i].z >= z_out)
            .map(|i| bed.mass[i])
            .sum();
        h.discharged_mass_kg = total - above;
        let n_above = bed.position.iter().filter(|x| x.z >= z_out).count();
        h.discharged_fraction = 1.0 - n_above as f64 / packing.len().max(1) as f64;
    }
    let metrics = parse::repose_metrics(&h, app.outlet_height_m().is_some())
        .map_err(|e| fail(deck, out, &e))?;
    Ok(BulkMetrics {
        producer: kind.name().into(),
        test: "repose".into(),
        config: cfg.common.name.clone(),
        seed,
        scale,
        particles: packing.bodies(),
        time_step_s: deck_time_step(deck).unwrap_or(packing.time_step_s),
        metrics,
        curve: vec![],
    })
}

/// The `# time_step_s <dt>` header line of a bulk deck.
pub fn deck_time_step(deck: &Deck) -> Option<f64> {
    deck.files[0]
        .1
        .lines()
        .find_map(|l| l.strip_prefix("# time_step_s "))
        .and_then(|v| v.trim().parse().ok())
}

/// Runs the native protocol with the same seed and scale.
pub fn run_native(path: &Path, seed: u64, scale: f64) -> Result<BulkMetrics> {
    let test = test_of(path)?;
    if test == "settle" {
        let (name, c) = load_settle(path, seed)?;
        let r = crate::protocol::settle::run_native(&c, 1, false)?;
        let mut metrics = BTreeMap::new();
        metrics.insert("z_cm_m".into(), r.z_cm_m);
        metrics.insert("coordination".into(), r.coordination);
        return Ok(BulkMetrics {
            producer: "rust".into(),
            test,
            config: name,
            seed,
            scale,
            particles: r.particles,
            time_step_s: c.time_step_s,
            metrics,
            curve: vec![],
        });
    }
    if test == "repose" {
        let cfg = config::load_repose(path)?;
        let r = crate::protocol::repose::run(&cfg, seed, scale)?;
        let funnel = matches!(cfg.variant, config::ReposeVariant::Funnel { .. });
        let metrics = parse::repose_metrics(&r.reading(), funnel)
            .map_err(|e| Error::Invalid(format!("{}: seed {seed}: {e}", path.display())))?;
        return Ok(BulkMetrics {
            producer: "rust".into(),
            test,
            config: cfg.common.name.clone(),
            seed,
            scale,
            particles: r.particles,
            time_step_s: r.time_step_s,
            metrics,
            curve: vec![],
        });
    }
    if test != "compression" {
        return Err(unsupported(&test, "the statistical comparison"));
    }
    let cfg = config::load_compression(path)?;
    let r = crate::protocol::compression::run(&cfg, seed, scale)?;
    let g = CompressionGeometry::of(&cfg, scale);
    let mut metrics = BTreeMap::new();
    metrics.insert("axial_strain".into(), r.axial_strain);
    metrics.insert("peak_stress_pa".into(), r.peak_force_n / g.area_m2);
    metrics.insert("solid_fraction".into(), r.solid_fraction_h0);
    metrics.insert("coordination".into(), r.coordination_settled);
    let loading: Vec<(f64, f64)> = r
        .curve
        .iter()
        .filter(|p| p.phase == 1 && p.strain.is_finite())
        .map(|p| (p.strain, p.stress_pa))
        .collect();
    Ok(BulkMetrics {
        producer: "rust".into(),
        test,
        config: cfg.common.name.clone(),
        seed,
        scale,
        particles: r.particles,
        time_step_s: r.time_step_s,
        metrics,
        curve: parse::decimate(&loading, 60),
    })
}

/// Runs a producer; engine runs go to `dir`.
pub fn run_producer(
    p: Producer,
    path: &Path,
    seed: u64,
    scale: f64,
    dir: &Path,
) -> Result<BulkMetrics> {
    match p {
        Producer::Rust => run_native(path, seed, scale),
        Producer::Engine(k) => run_bulk(k, path, seed, scale, dir),
    }
}

/// Runs a written deck with its timeout; returns the text of its output file.
/// Crash, non-zero exit, timeout → an error with the tail of the logs.
pub fn run_engine(exe: &Path, deck: &Deck, dir: &Path) -> Result<String> {
    crate::engine::process::run_to_text(exe, deck, dir, &launcher(deck.engine))
}

/// `mpirun --allow-run-as-root -np N` when `XCHECK_MPI_RANKS` = N > 1 and the engine
/// is LIGGGHTS (one rank otherwise). Several ranks bring back LIGGGHTS's history
/// sign flip under re-neighbouring (docs/engines.md §9, B4).
pub fn launcher(kind: EngineKind) -> Vec<String> {
    match std::env::var("XCHECK_MPI_RANKS")
        .ok()
        .and_then(|v| v.parse::<u32>().ok())
    {
        Some(n) if n > 1 && kind == EngineKind::Liggghts => {
            vec![
                "mpirun".into(),
                "--allow-run-as-root".into(),
                "-np".into(),
                n.to_string(),
            ]
        }
        _ => vec![],
    }
}

/// An engine error naming the deck, with the tail of its logs.
pub fn fail(deck: &Deck, dir: &Path, what: &str) -> Error {
    let mut log = String::new();
    for name in [deck.output.as_str(), "engine.stdout", "engine.stderr"] {
        let t = std::fs::read(dir.join(name))
            .map(|b| String::from_utf8_lossy(&b).into_owned())
            .unwrap_or_default();
        if !t.trim().is_empty() {
            log += &format!(
                "--- {name} (tail) ---\n{}\n",
                crate::engine::process::tail(&t, 20)
            );
        }
    }
    Error::Engine(format!(
        "{} failed on bulk config `{}`: {what}\n  deck: {}\n{log}",
        deck.engine,
        deck.case,
        dir.join(deck.main_file()).display()
    ))
}

/// Recorded engine metrics: `reference/<engine label>/bulk/<config>.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RecordedBulk {
    /// Engine label (`liggghts-3.8.0`).
    pub engine: String,
    /// Engine version string.
    pub version: String,
    /// Configuration file (relative to the repository).
    pub config_file: String,
    /// sha256 of the configuration file.
    pub config_sha256: String,
    /// Scale.
    pub scale: f64,
    /// Command line per seed.
    pub command: String,
    /// Runs (one per seed).
    pub runs: Vec<BulkMetrics>,
}

/// Reference folder of an engine's bulk metrics.
pub fn reference_dir(root: &Path, kind: EngineKind) -> PathBuf {
    root.join(kind.label()).join("bulk")
}

/// Loads `reference/<label>/bulk/<stem>.json`.
pub fn load_recorded(root: &Path, kind: EngineKind, stem: &str) -> Result<RecordedBulk> {
    let p = reference_dir(root, kind).join(format!("{stem}.json"));
    let text = std::fs::read_to_string(&p).map_err(|e| Error::Output {
        path: p.clone(),
        message: e.to_string(),
    })?;
    serde_json::from_str(&text).map_err(|e| Error::Invalid(format!("{}: {e}", p.display())))
}

/// One line of `reference/<label>/bulk/manifest.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BulkManifestEntry {
    /// Record file name.
    pub file: String,
    /// Configuration file.
    pub config_file: String,
    /// sha256 of the configuration file.
    pub config_sha256: String,
    /// Scale.
    pub scale: f64,
    /// Seeds recorded.
    pub seeds: usize,
    /// Command line (seed 1).
    pub command: String,
    /// Engine version string.
    pub version: String,
}

/// Writes `root/<label>/bulk/<stem>.json` and updates its `manifest.json`.
pub fn write_record(
    root: &Path,
    kind: EngineKind,
    config: &Path,
    scale: f64,
    command: &str,
    runs: &[BulkMetrics],
) -> Result<()> {
    let exe = crate::engine::process::find_engine(kind)?;
    let version = crate::engine::process::version(kind, &exe).unwrap_or_default();
    let sha = crate::case::sha256_hex(&std::fs::read(config).unwrap_or_default());
    let stem = config
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let rec = RecordedBulk {
        engine: kind.label().into(),
        version: version.clone(),
        config_file: config.display().to_string(),
        config_sha256: sha.clone(),
        scale,
        command: command.into(),
        runs: runs.to_vec(),
    };
    let dir = reference_dir(root, kind);
    let file = format!("{stem}.json");
    let json = |v: &dyn erased::Ser| v.json();
    crate::io::write_atomic(&dir.join(&file), json(&rec)?.as_bytes())?;
    let mpath = dir.join("manifest.json");
    let mut entries: Vec<BulkManifestEntry> = std::fs::read_to_string(&mpath)
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or_default();
    entries.retain(|e| e.file != file);
    entries.push(BulkManifestEntry {
        file,
        config_file: rec.config_file.clone(),
        config_sha256: sha,
        scale,
        seeds: runs.len(),
        command: command.into(),
        version,
    });
    entries.sort_by(|a, b| a.file.cmp(&b.file));
    crate::io::write_atomic(&mpath, json(&entries)?.as_bytes())
}

mod erased {
    /// Pretty JSON of any serialisable value.
    pub trait Ser {
        fn json(&self) -> crate::error::Result<String>;
    }
    impl<T: serde::Serialize> Ser for T {
        fn json(&self) -> crate::error::Result<String> {
            serde_json::to_string_pretty(self)
                .map_err(|e| crate::error::Error::Invalid(e.to_string()))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn root() -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
    }

    #[test]
    fn bulk_configs_are_recognised_by_their_tables() {
        assert!(is_bulk_config(
            &root().join("fixtures/bulk/compression.toml")
        ));
        assert!(is_bulk_config(&root().join("fixtures/bulk/repose.toml")));
        assert!(!is_bulk_config(
            &root().join("fixtures/cases/eepa_pp_cycle.toml")
        ));
        assert!(!is_bulk_config(&root().join("no/such/file.toml")));
    }

    #[test]
    fn the_report_names_the_laws_and_the_spring_of_each_pair() {
        let lud = root().join("fixtures/bulk/ci/compression_luding.toml");
        let info = describe(&lud).unwrap();
        let native = law_label(Producer::Rust, &info);
        assert!(
            native.starts_with(
                "native: Luding k1 = 3930, kp = 8600, kc = 200, PhiF = 0.05 (YADE native mode"
            ),
            "{native}"
        );
        let yade = law_label(Producer::Engine(EngineKind::Yade), &info);
        assert!(
            yade.contains("Law2_ScGeom_LudingPhys_Basic, native mode"),
            "{yade}"
        );
        let notes =
            pair_notes(&lud, &[Producer::Rust, Producer::Engine(EngineKind::Yade)]).unwrap();
        assert_eq!(notes.len(), 1);
        assert!(
            notes[0].starts_with("rust–yade: the same Luding law"),
            "{notes:?}"
        );
        let producers = [
            Producer::Rust,
            Producer::Engine(EngineKind::Liggghts),
            Producer::Engine(EngineKind::Yade),
        ];
        let eepa = root().join("fixtures/bulk/ci/compression_eepa.toml");
        let notes = pair_notes(&eepa, &producers[..2]).unwrap();
        assert!(
            notes[0].contains("rust incremental vs liggghts total displacement")
                && notes[0].contains("compression_eepa_total_displacement.toml"),
            "{notes:?}"
        );
        let twin = root().join("fixtures/bulk/ci/compression_eepa_total_displacement.toml");
        let notes = pair_notes(&twin, &producers[..2]).unwrap();
        assert_eq!(
            notes,
            ["rust–liggghts: the same tangential spring (total displacement; B8)"]
        );
        let hertz = root().join("fixtures/bulk/ci/compression_hertz.toml");
        let notes = pair_notes(&hertz, &producers).unwrap();
        assert_eq!(notes.len(), 3, "{notes:?}");
        assert!(notes[1].starts_with("rust–yade: the same tangential spring (incremental"));
        assert!(notes[2].contains("liggghts total displacement vs yade incremental"));
    }

    #[test]
    fn repose_decks_carry_the_apparatus_and_its_release() {
        let cyl = root().join("fixtures/bulk/ci/repose_cylinder_eepa.toml");
        let d = deck_bulk(EngineKind::Liggghts, &cyl, 1, 0.25).unwrap();
        let text = &d.files[0].1;
        assert!(
            text.contains("move/mesh mesh app linear 0.0 0.0 5e-2"),
            "{text}"
        );
        // 48 facets tangent to R = 0.05·0.25 m: vertices at R/cos(π/48) = 0.0125268 m.
        let stl = &d.files.iter().find(|f| f.0 == "apparatus.stl").unwrap().1;
        let tris = crate::bulk::stl::parse(stl.as_bytes(), 1.0).unwrap();
        assert_eq!(tris.len(), 96);
        let rho = tris[0][0].truncate().length();
        assert!((rho - 0.012_526_8).abs() < 1e-7, "{rho}");
        let y = deck_bulk(EngineKind::Yade, &cyl, 1, 0.25)
            .unwrap_err()
            .to_string();
        assert!(y.contains("EEPA"), "{y}");
        let funnel = root().join("fixtures/bulk/repose.toml");
        let d = deck_bulk(EngineKind::Liggghts, &funnel, 1, 0.3).unwrap();
        // The plug: a primitive plane at the outlet, 95 mm·0.3 above the plate.
        let plug = format!(
            "primitive type 2 zplane {}",
            crate::engine::num(0.095 * 0.3)
        );
        assert!(d.files[0].1.contains(&plug), "{plug}");
        assert!(d.files[0].1.contains("unfix wplug\n"));
        // The packing is the native insertion: as many atoms as the native fill.
        let cfg = config::load_repose(&funnel).unwrap();
        let (p, _) = crate::protocol::export::repose_packing(&cfg, 1, 0.3).unwrap();
        assert!(d.files[1].1.contains(&format!("\n{} atoms\n", p.len())));
    }

    /// B14: a `cdt` deck under `edinburgh` says that its rolling load is k1·δ; an
    /// `epsd2` deck has no such line.
    #[test]
    fn edinburgh_cdt_decks_name_the_k1_delta_rolling_load() {
        let line = "loads the torque with k1·δ";
        let funnel = root().join("fixtures/bulk/ci/repose_funnel_eepa.toml");
        let d = deck_bulk(EngineKind::Liggghts, &funnel, 1, 0.3).unwrap();
        assert!(d.files[0].1.contains(line), "{}", d.files[0].1);
        let cyl = root().join("fixtures/bulk/ci/repose_cylinder_eepa.toml");
        let d = deck_bulk(EngineKind::Liggghts, &cyl, 1, 0.25).unwrap();
        assert!(!d.files[0].1.contains(line));
    }
}
