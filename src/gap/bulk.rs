//! The bulk / tillage [`Simulator`]: each test of a data set is one of the
//! native bulk protocols (angle of repose `protocol::repose`, sealed compression
//! `protocol::compression`, the soil bin `tillage::run`) at a scale, run for the
//! model's seeds; the active effects act on its soil and apparatus through
//! [`Effect::apply_law`] (both contact laws) and [`Effect::apply_bulk`].
//!
//! Conditions (SI, as the data loader converts them): `speed_m_s` (tillage tool
//! speed), `depth_m` (tillage working depth, full size), `loading_rate_m_s`
//! (compression platen rate), `lift_speed_m_s` (lifting-cylinder repose).
//! Quantities: repose `aor` [deg], `heap_height` [m]; compression
//! `axial_strain` [pct, 100 (h0 − h1)/h0, seed paper Eq. 1], `solid_fraction`
//! [1], `load_transmission` [1, floor force less the weight over the platen force at
//! the peak: what a load cell under the cell would read, Janssen's wall-friction loss],
//! `peak_strain` [pct, at the turning point of the stroke], `recovered_strain`
//! [pct, peak less axial: the elastic spring-back on unloading] and `passing_4mm`
//! [1, the specimen's mass fraction passing a 4 mm sieve, read off the fill, so
//! it costs no run and is not stored]; tillage
//! `ditch_width` [m], `draught` [N], `disturbed_width` [m].
//! A protocol at scale s shrinks the apparatus and keeps the stresses
//! (`protocol` module: target forces ∝ s²), so lengths are returned at full
//! size (÷ s) and forces × 1/s²; angles and strains are scale-free.
//!
//! Every run is cached by (test, condition, applied effects with their
//! parameters), a tillage bed by its key (`tillage::run::bed_key`, which hashes
//! the soil after the effects), so a diagnosis re-uses runs. Seeds run in
//! parallel (rayon); each run is bit-identical for any thread count
//! (`bulk::forces`), so results do not depend on it.
//!
//! With a run store ([`BulkSimulator::with_store`]) every finished run is also
//! written to a directory, one JSON file per run named by the sha256 of what
//! determines it: the built configuration (condition and effects applied), the
//! scale, the tool speed, the seed and the executable's own sha256. A later
//! process with the same binary reads it back instead of running it again (bit
//! for bit: `serde_json` round-trips f64), so a diagnosis or a bench can be
//! repeated with another hold-out or catalogue at the cost of the new runs only
//! (`xcheck gap diagnose … --store DIR`, `xcheck gap bench --bulk … --store DIR`).
//! Another build never reads the runs of this one, unless it is told that it
//! runs the same simulations: `--store-build ID` keys the store to the build
//! `ID` (the sha256 printed when a store is opened) instead of this executable,
//! for a change that leaves every simulation alone (a scoring fix). It is the
//! user's claim; nothing checks it.
//!
//! Beds per condition ([`BulkSimulator::with_beds_per_condition`]): by default a
//! seed gives the same insertion, hence the same bed, at every condition (common
//! random numbers, as the tillage test wants: runs differ only in what is
//! varied). Then the error of a seed set's mean is shared by all conditions,
//! while the diagnosis scores residuals as independent. With beds per
//! condition, each condition runs at its own seed drawn from (seed, condition),
//! as a laboratory fills a new sample for every test, and the errors are
//! independent across conditions.

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, OnceLock};

use rayon::prelude::*;

use super::effects::{Active, BulkSetup, Scope};
use super::measured::{Condition, Replicate};
use super::model::{Query, Simulated, Simulator};
use crate::error::{Error, Result};
use crate::protocol::config::{BulkCommon, CompressionConfig, ReposeConfig, ReposeVariant};
use crate::tillage::config::TillageConfig;
use crate::tillage::run::Bed;

/// A bulk protocol with its configuration (full size).
#[derive(Debug, Clone)]
pub enum Protocol {
    /// Angle of repose.
    Repose(ReposeConfig),
    /// Sealed uniaxial compression.
    Compression(CompressionConfig),
    /// Tillage soil bin.
    Tillage(Box<TillageConfig>),
}

/// One test of the model.
#[derive(Debug, Clone)]
pub struct BulkTest {
    /// Protocol and configuration.
    pub protocol: Protocol,
    /// Geometry scale in (0, 1].
    pub scale: f64,
}

type Outputs = BTreeMap<&'static str, f64>;

/// The bulk simulator.
pub struct BulkSimulator {
    /// Test name → protocol.
    pub tests: BTreeMap<String, BulkTest>,
    /// Seeds run per query.
    pub seeds: Vec<u64>,
    runs: AtomicU64,
    cache: Mutex<HashMap<String, Arc<Vec<Outputs>>>>,
    beds: Mutex<HashMap<String, Arc<Bed>>>,
    store: Option<PathBuf>,
    stored: AtomicU64,
    beds_per_condition: bool,
}

/// The build a run store is keyed to: the executable's sha256, or the id set
/// by [`key_store_to_build`].
static STORE_BUILD: OnceLock<std::result::Result<String, String>> = OnceLock::new();

/// Keys every run store of this process to the build `id` (64 hex digits, the
/// id printed when a store is opened) instead of this executable (module doc).
/// Must come before any store is opened.
pub fn key_store_to_build(id: &str) -> Result<()> {
    let id = id.trim().to_ascii_lowercase();
    if !is_build_id(&id) {
        return Err(Error::Invalid(format!(
            "--store-build `{id}`: expected a build id of 64 hex digits (a sha256)"
        )));
    }
    STORE_BUILD.set(Ok(id)).map_err(|_| {
        Error::Invalid(
            "--store-build: the store's build is already set (once, before a store opens)".into(),
        )
    })
}

/// Whether `s` is a build id: a sha256 in hex (64 hex digits).
pub fn is_build_id(s: &str) -> bool {
    s.len() == 64 && s.bytes().all(|b| b.is_ascii_hexdigit())
}

/// The build id of the run store (hex), read once.
fn store_build_id() -> Result<&'static str> {
    STORE_BUILD
        .get_or_init(|| {
            let exe = std::env::current_exe().map_err(|e| e.to_string())?;
            let bytes = std::fs::read(&exe).map_err(|e| format!("{}: {e}", exe.display()))?;
            Ok(crate::case::sha256_hex(&bytes))
        })
        .as_deref()
        .map_err(|e| Error::Invalid(format!("run store: cannot identify the executable: {e}")))
}

/// The compression quantities the simulator returns, with their units in the data
/// file (docs/gap.md, "Model file"): five read off the run, then the specimen's
/// sieve analysis ([`SIEVE_APERTURE_M`]), which is read off the fill.
pub const COMPRESSION_QUANTITIES: [(&str, &str); 6] = [
    ("axial_strain", "pct"),
    ("solid_fraction", "1"),
    ("load_transmission", "1"),
    ("peak_strain", "pct"),
    ("recovered_strain", "pct"),
    (PASSING_4MM, "1"),
];

/// The sieve quantity of [`COMPRESSION_QUANTITIES`] (read off the fill).
const PASSING_4MM: &str = "passing_4mm";

/// The names of [`COMPRESSION_QUANTITIES`].
const COMPRESSION_NAMES: [&str; 6] = {
    let q = COMPRESSION_QUANTITIES;
    [q[0].0, q[1].0, q[2].0, q[3].0, q[4].0, q[5].0]
};

/// The compression quantities of a run (kept in the run store); the rest come
/// from the fill.
const COMPRESSION_RUN_NAMES: [&str; 5] = {
    let q = COMPRESSION_NAMES;
    [q[0], q[1], q[2], q[3], q[4]]
};

/// Aperture of `passing_4mm` [m]: the ISO 3310-1 4 mm test sieve, between the seed
/// paper's 3 and 5 mm sieve classes, so that it passes the fines by mass.
pub const SIEVE_APERTURE_M: f64 = 0.004;

impl Protocol {
    fn name(&self) -> &'static str {
        match self {
            Protocol::Repose(_) => "repose",
            Protocol::Compression(_) => "compression",
            Protocol::Tillage(_) => "tillage",
        }
    }

    fn common(&self) -> &BulkCommon {
        match self {
            Protocol::Repose(c) => &c.common,
            Protocol::Compression(c) => &c.common,
            Protocol::Tillage(c) => &c.common,
        }
    }

    fn common_mut(&mut self) -> &mut BulkCommon {
        match self {
            Protocol::Repose(c) => &mut c.common,
            Protocol::Compression(c) => &mut c.common,
            Protocol::Tillage(c) => &mut c.common,
        }
    }

    fn quantities(&self) -> &'static [&'static str] {
        match self {
            Protocol::Compression(_) => &COMPRESSION_NAMES,
            p => p.run_quantities(),
        }
    }

    /// The quantities one run gives (what the run store keeps).
    fn run_quantities(&self) -> &'static [&'static str] {
        match self {
            Protocol::Repose(_) => &["aor", "heap_height"],
            Protocol::Compression(_) => &COMPRESSION_RUN_NAMES,
            Protocol::Tillage(_) => &["ditch_width", "draught", "disturbed_width"],
        }
    }

    /// Applies a condition (SI) to the configuration.
    fn condition(&mut self, c: &Condition) -> Result<()> {
        let bad = |m: String| Error::Invalid(format!("condition `{}`: {m}", c.file_name));
        if !(c.value.is_finite() && c.value > 0.0) {
            return Err(bad(format!("{} is not positive", c.value)));
        }
        match (c.name.as_str(), self) {
            ("speed_m_s", Protocol::Tillage(_)) => {}
            ("depth_m", Protocol::Tillage(t)) if c.value < t.soil_depth_m => {
                t.tool_depth_m = c.value
            }
            ("loading_rate_m_s", Protocol::Compression(k)) => k.rate_m_s = c.value,
            // Full-size diameter, same fill height and target stress.
            ("cell_diameter_m", Protocol::Compression(k)) => {
                *k = k.clone().with_inner_diameter(c.value).map_err(bad)?
            }
            ("lift_speed_m_s", Protocol::Repose(r)) => match &mut r.variant {
                ReposeVariant::LiftingCylinder { lift_speed_m_s, .. } => *lift_speed_m_s = c.value,
                ReposeVariant::Funnel { .. } => {
                    return Err(bad("the funnel repose has no lift speed".into()));
                }
            },
            (_, p) => {
                return Err(bad(format!(
                    "the bulk {} test understands {}",
                    p.name(),
                    match p {
                        Protocol::Tillage(_) => "speed_m_s, depth_m (< the soil depth)",
                        Protocol::Compression(_) => "loading_rate_m_s, cell_diameter_m",
                        Protocol::Repose(_) => "lift_speed_m_s",
                    }
                )));
            }
        }
        Ok(())
    }

    /// The characteristic loading speed at a condition [m/s] (tillage: the tool
    /// speed from the condition, else the first configured speed).
    fn speed_m_s(&self, c: Option<&Condition>) -> f64 {
        match self {
            Protocol::Tillage(t) => c
                .filter(|c| c.name == "speed_m_s")
                .map(|c| c.value)
                .unwrap_or_else(|| crate::units::kmh_to_m_s(t.speeds_kmh[0])),
            Protocol::Compression(k) => k.rate_m_s,
            Protocol::Repose(r) => match &r.variant {
                ReposeVariant::LiftingCylinder { lift_speed_m_s, .. } => *lift_speed_m_s,
                ReposeVariant::Funnel { .. } => 0.0,
            },
        }
    }
}

/// Applies `effects` (in their `order`) to `setup`, calling `apply_law` on both
/// laws and `apply_bulk`; returns which effects changed something.
pub fn apply_effects(setup: &mut BulkSetup, effects: &[Active]) -> Vec<bool> {
    let mut applied = vec![false; effects.len()];
    for i in super::effects::in_order(effects) {
        let (e, p) = (effects[i].effect, &effects[i].params);
        let a = e.apply_law(&mut setup.common.particle_law, p);
        let b = e.apply_law(&mut setup.common.wall_law, p);
        let c = e.apply_bulk(setup, p);
        applied[i] = a || b || c;
    }
    applied
}

/// A built run: the protocol with condition and effects applied, and for a
/// tillage test the soil of the bed (settled at speed 0) and of the pass.
struct Built {
    test: BulkTest,
    pass_soil: Option<BulkCommon>,
    applied: Vec<bool>,
}

fn with_soil(test: &BulkTest, setup: &BulkSetup) -> Result<BulkTest> {
    let mut t = test.clone();
    match &mut t.protocol {
        Protocol::Tillage(c) => {
            c.common = setup.common.clone();
            c.coarse_graining *= setup.coarse_graining;
        }
        p => {
            *p.common_mut() =
                crate::tillage::coarse::coarse_grain(&setup.common, setup.coarse_graining)?
        }
    }
    Ok(t)
}

impl BulkSimulator {
    /// A simulator of the given tests, each run for `seeds`.
    pub fn new(tests: BTreeMap<String, BulkTest>, seeds: Vec<u64>) -> Self {
        Self {
            tests,
            seeds,
            runs: AtomicU64::new(0),
            cache: Mutex::new(HashMap::new()),
            beds: Mutex::new(HashMap::new()),
            store: None,
            stored: AtomicU64::new(0),
            beds_per_condition: false,
        }
    }

    /// Runs each condition on its own beds (module doc).
    pub fn with_beds_per_condition(mut self) -> Self {
        self.beds_per_condition = true;
        self
    }

    /// The seed a replicate `seed` runs at under condition `c`: `seed` itself,
    /// or with beds per condition one drawn from (seed, condition name, value).
    pub fn run_seed(&self, seed: u64, c: Option<&Condition>) -> u64 {
        match c.filter(|_| self.beds_per_condition) {
            None => seed,
            Some(c) => {
                let name = c.name.bytes().fold(0xCBF2_9CE4_8422_2325_u64, |h, b| {
                    (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01B3) // FNV-1a
                });
                super::rng::SplitMix64::new(seed ^ name ^ c.value.to_bits().rotate_left(17))
                    .next_u64()
            }
        }
    }

    /// Keeps every finished run in `dir` (created if missing) and reads runs
    /// back from it (module doc).
    pub fn with_store(mut self, dir: &Path) -> Result<Self> {
        self.keep_runs(dir)?;
        Ok(self)
    }

    /// Runs read back from the store (not counted in [`Simulator::runs`]).
    pub fn stored_runs(&self) -> u64 {
        self.stored.load(Ordering::Relaxed)
    }

    /// The store file of one run: the sha256 of everything that determines it.
    fn store_file(&self, b: &Built, q: &Query, seed: u64) -> Result<Option<PathBuf>> {
        let Some(dir) = &self.store else {
            return Ok(None);
        };
        let config = match &b.test.protocol {
            Protocol::Repose(c) => serde_json::to_string(c),
            Protocol::Compression(c) => serde_json::to_string(c),
            Protocol::Tillage(c) => serde_json::to_string(c),
        };
        let text = serde_json::to_string(&(
            "bulk-run-v1",
            store_build_id()?,
            b.test.protocol.name(),
            config.map_err(|e| Error::Invalid(format!("run store: {e}")))?,
            &b.pass_soil,
            b.test.scale.to_bits(),
            b.test.protocol.speed_m_s(q.condition).to_bits(),
            seed,
        ))
        .map_err(|e| Error::Invalid(format!("run store: {e}")))?;
        let name = format!("{}.json", crate::case::sha256_hex(text.as_bytes()));
        Ok(Some(dir.join(name)))
    }

    /// A stored run, if its file exists and holds every quantity of the protocol.
    fn load_stored(file: &Path, protocol: &Protocol) -> Option<Outputs> {
        let text = std::fs::read_to_string(file).ok()?;
        let map: BTreeMap<String, f64> = serde_json::from_str(&text).ok()?;
        let names = protocol.run_quantities();
        let out: Outputs = names
            .iter()
            .filter_map(|n| map.get(*n).map(|v| (*n, *v)))
            .collect();
        (out.len() == names.len()).then_some(out)
    }

    /// Every quantity of one run: the run's own ([`Self::run_or_load`]) and those
    /// of the fill (not stored).
    fn outputs(&self, b: &Built, q: &Query, seed: u64) -> Result<Outputs> {
        let mut out = self.run_or_load(b, q, seed)?;
        if let Protocol::Compression(cfg) = &b.test.protocol {
            let scale = b.test.scale;
            let p =
                crate::protocol::compression::specimen_passing(cfg, seed, scale, SIEVE_APERTURE_M)?;
            out.insert(PASSING_4MM, p);
        }
        Ok(out)
    }

    /// One run, from the store when it holds it; a new run is stored.
    fn run_or_load(&self, b: &Built, q: &Query, seed: u64) -> Result<Outputs> {
        let file = self.store_file(b, q, seed)?;
        if let Some(f) = &file
            && let Some(out) = Self::load_stored(f, &b.test.protocol)
        {
            self.stored.fetch_add(1, Ordering::Relaxed);
            return Ok(out);
        }
        let out = self.run_one(b, q, seed)?;
        if let Some(f) = &file
            && out.values().all(|v| v.is_finite())
        {
            let json = serde_json::to_string(&out)
                .map_err(|e| Error::Invalid(format!("run store: {e}")))?;
            crate::io::write_atomic(f, json.as_bytes())?;
        }
        Ok(out)
    }

    fn test(&self, name: &str) -> Result<&BulkTest> {
        self.tests.get(name).ok_or_else(|| {
            Error::Invalid(format!(
                "test `{name}` is not in the model (tests: {})",
                self.tests.keys().cloned().collect::<Vec<_>>().join(", ")
            ))
        })
    }

    fn build(&self, q: &Query, effects: &[Active]) -> Result<Built> {
        let mut base = self.test(q.test)?.clone();
        if !base.protocol.quantities().contains(&q.quantity) {
            return Err(Error::Invalid(format!(
                "quantity `{}`: the bulk {} test gives {}",
                q.quantity,
                base.protocol.name(),
                base.protocol.quantities().join(", ")
            )));
        }
        if let Some(c) = q.condition {
            base.protocol.condition(c)?;
        }
        let setup_at = |speed: f64| {
            let mut s = BulkSetup {
                common: base.protocol.common().clone(),
                coarse_graining: 1.0,
                speed_m_s: speed,
            };
            let applied = apply_effects(&mut s, effects);
            (s, applied)
        };
        let speed = base.protocol.speed_m_s(q.condition);
        let (at_speed, mut applied) = setup_at(speed);
        if let Protocol::Tillage(_) = base.protocol {
            // The bed settles quasi-statically (speed 0); the pass runs at the tool speed.
            let (settling, bed_applied) = setup_at(0.0);
            for (a, b) in applied.iter_mut().zip(bed_applied) {
                *a |= b;
            }
            let test = with_soil(&base, &settling)?;
            let pass_soil = (at_speed.common != settling.common).then(|| {
                let Protocol::Tillage(c) = &test.protocol else {
                    unreachable!("tillage")
                };
                crate::tillage::coarse::coarse_grain(&at_speed.common, c.coarse_graining)
            });
            return Ok(Built {
                test,
                pass_soil: pass_soil.transpose()?,
                applied,
            });
        }
        Ok(Built {
            test: with_soil(&base, &at_speed)?,
            pass_soil: None,
            applied,
        })
    }

    fn key(q: &Query, effects: &[Active], applied: &[bool]) -> String {
        let mut k = format!("{}|", q.test);
        if let Some(c) = q.condition {
            k += &format!("{}={:x}|", c.name, c.value.to_bits());
        }
        for (e, _) in effects.iter().zip(applied).filter(|(_, a)| **a) {
            k += &format!(
                "{}{:x?};",
                e.effect.name(),
                e.params.iter().map(|p| p.to_bits()).collect::<Vec<_>>()
            );
        }
        k
    }

    fn bed(&self, cfg: &TillageConfig, scale: f64, seed: u64) -> Result<Arc<Bed>> {
        let key = crate::tillage::run::bed_key(cfg, scale, seed);
        if let Some(b) = self.beds.lock().expect("bed cache").get(&key) {
            return Ok(b.clone());
        }
        let b = Arc::new(crate::tillage::run::prepare_bed(cfg, scale, seed)?);
        self.beds.lock().expect("bed cache").insert(key, b.clone());
        Ok(b)
    }

    /// One run of a built test at one seed: every quantity of its protocol.
    fn run_one(&self, b: &Built, q: &Query, seed: u64) -> Result<Outputs> {
        let scale = b.test.scale;
        let mut out = Outputs::new();
        match &b.test.protocol {
            Protocol::Repose(cfg) => {
                let m = crate::protocol::repose::run(cfg, seed, scale)?;
                if m.jammed || !m.angle_deg.is_finite() {
                    return Err(Error::Invalid(format!(
                        "{} seed {seed}: no angle of repose (jammed: {}, {:.0} % discharged)",
                        cfg.common.name,
                        m.jammed,
                        100.0 * m.discharged_fraction
                    )));
                }
                out.insert("aor", m.angle_deg);
                out.insert("heap_height", m.heap_height_m / scale);
            }
            Protocol::Compression(cfg) => {
                let m = crate::protocol::compression::run(cfg, seed, scale)?;
                out.insert("axial_strain", 100.0 * m.axial_strain);
                out.insert("solid_fraction", m.solid_fraction_h0);
                out.insert("load_transmission", m.load_transmission);
                // Read off the same stress–strain curve as the axial strain [%].
                out.insert("peak_strain", 100.0 * m.peak_strain);
                out.insert("recovered_strain", 100.0 * m.recovered_strain());
            }
            Protocol::Tillage(cfg) => {
                let mut bed = self.bed(cfg, scale, seed)?;
                if let Some(soil) = &b.pass_soil {
                    let mut pass = (*bed).clone();
                    pass.system.setup.particle_law = soil.particle_law;
                    pass.system.setup.wall_law = soil.wall_law;
                    crate::protocol::set_time_step(&mut pass.system, soil)?;
                    bed = Arc::new(pass);
                }
                let speed = b.test.protocol.speed_m_s(q.condition);
                let r = crate::tillage::run::run_pass(cfg, &bed, 3.6 * speed, None)?;
                out.insert("ditch_width", r.metrics.ditch_width_mean_m / scale);
                out.insert("draught", r.metrics.draught_mean_n / (scale * scale));
                out.insert("disturbed_width", r.metrics.disturbed_width_m / scale);
            }
        }
        self.runs.fetch_add(1, Ordering::Relaxed);
        Ok(out)
    }
}

impl Simulator for BulkSimulator {
    fn describe(&self) -> String {
        format!(
            "native bulk solver, {} seeds{}, tests: {}",
            self.seeds.len(),
            if self.beds_per_condition {
                " (own beds per condition)"
            } else {
                ""
            },
            self.tests
                .iter()
                .map(|(t, b)| format!("{t} = {} at scale {}", b.protocol.name(), b.scale))
                .collect::<Vec<_>>()
                .join(", ")
        )
    }
    fn supports_effects(&self) -> bool {
        true
    }
    fn simulate(&self, q: &Query, effects: &[Active]) -> Result<Simulated> {
        let b = self.build(q, effects)?;
        let key = Self::key(q, effects, &b.applied);
        let cached = self.cache.lock().expect("run cache").get(&key).cloned();
        let runs = match cached {
            Some(r) => r,
            None => {
                let r: Vec<Outputs> = self
                    .seeds
                    .par_iter()
                    .map(|&s| self.outputs(&b, q, self.run_seed(s, q.condition)))
                    .collect::<Result<_>>()?;
                let r = Arc::new(r);
                self.cache.lock().expect("run cache").insert(key, r.clone());
                r
            }
        };
        Ok(Simulated {
            replicates: runs
                .iter()
                .map(|o| Replicate::Scalar(o[q.quantity]))
                .collect(),
            applied: b.applied,
        })
    }
    fn applies(&self, q: &Query, effects: &[Active]) -> Result<Vec<bool>> {
        Ok(self.build(q, effects)?.applied)
    }
    fn runs(&self) -> u64 {
        self.runs.load(Ordering::Relaxed)
    }
    /// Shared beds (the default) repeat a seed's bed error at every condition.
    fn independent_conditions(&self) -> bool {
        self.beds_per_condition
    }
    fn scopes(&self) -> Vec<Scope> {
        vec![Scope::Contact, Scope::Bulk]
    }
    fn keep_runs(&mut self, dir: &Path) -> Result<()> {
        std::fs::create_dir_all(dir)
            .map_err(|e| Error::Invalid(format!("run store {}: {e}", dir.display())))?;
        eprintln!(
            "run store {}: keyed to build {}",
            dir.display(),
            store_build_id()?
        );
        self.store = Some(dir.to_path_buf());
        Ok(())
    }
}
