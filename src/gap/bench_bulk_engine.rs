//! Engine-produced truth for the bulk bench (issue 8: "where an engine can
//! produce the truth, use it for some cases, so the truth is not the diagnosing
//! code"), beside [`super::bench_bulk`] (native truth) as
//! [`super::bench_engine`] is beside the contact bench.
//!
//! The "measured" data of these cases are LIGGGHTS 3.8.0 runs of the bench's
//! sealed compression cell: the bench model's configuration
//! ([`super::bench_bulk::tests`]: the seed paper's soil without rolling
//! resistance, scale [`SCALE`], platen rates [`RATES_M_S`]) written as a deck by
//! `engine::bulk::compression_deck` (`edinburgh tangential history`, the native
//! insertion at the same seed as its particles). The hidden effect is LIGGGHTS
//! `rolling_friction epsd2` (elastic–plastic rolling spring capped at μr R* |F_n|,
//! Ai et al. 2011 model C as LIGGGHTS has it; `contact::rolling::RollingModel::Epsd2`)
//! with coefficient μr ∈ [`MU_R`] on the particle and the wall law alike; not
//! `cdt`, whose platen never leaves the LIGGGHTS sample (docs/engines.md B3) and
//! whose load is k1·δ under `edinburgh` (B14). The catalogue's
//! `rolling_resistance` is the native CDT (constant torque μr R* F_el), so the
//! diagnosing code has a different rolling law than the truth.
//!
//! LIGGGHTS differs from the native bench model also where no catalogue effect
//! reaches: Mindlin total-displacement tangential spring instead of the linear
//! incremental one (B12: the bed settles looser), its step 0.01·T_R (B2). Those
//! differences are measured by a control without rolling at seeds
//! [`CORRECTION_SEEDS`] and removed by an offset per observation (the
//! engine-minus-native mean difference, [`offsets`]) added to the native model
//! ([`WithBaseline`] with offsets). `control@liggghts` is the same control at
//! the truth seeds [`TRUTH_SEEDS`], which the offsets were not computed from:
//! its answer must be "no gap". Observed: axial strain [pct] (paper Eq. 1) and
//! solid fraction at h0 [1] at both rates, the faster held out; not the load
//! transmission (the deck reads the platen force only, not the floor's).
//!
//! Recorded under [`reference_dir`] with a manifest (`xcheck gap
//! record-engine-truth --bulk`), one data-format CSV per set.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::bench::{BenchReport, BenchResult, CaseDir, Truth, observation, summarise};
use super::bench_bulk::{RATES_M_S, SCALE, catalogue, holdout, rate};
use super::bench_engine::{WithBaseline, offset_key};
use super::bulk::{BulkSimulator, Protocol};
use super::diagnose::{self, Options};
use super::measured::{self, MeasuredSet, Replicate};
use super::model::{Query, Simulator};
use crate::contact::RollingModel;
use crate::engine::{Deck, EngineKind};
use crate::error::{Error, Result};
use crate::protocol::config::CompressionConfig;

/// Sub-folder of [`super::bench_engine::REFERENCE_DIR`] holding the record.
pub const SUBDIR: &str = "bulk";

/// Manifest file of the record.
pub const MANIFEST: &str = "manifest.json";

/// The bench configuration file the decks are written from.
pub const CONFIG_FILE: &str = "fixtures/bulk/compression.toml";

/// Rolling friction coefficients μr [-] of the hidden `epsd2` (within the native
/// bench's truth range [0.2, 0.45] and the candidate's bounds [0, 0.5]).
pub const MU_R: [f64; 2] = [0.2, 0.4];

/// Seeds of the truth sets (control and `epsd2`): the native bench's truth seeds.
pub const TRUTH_SEEDS: [u64; 3] = [101, 102, 103];

/// Seeds of the correction control, disjoint from [`TRUTH_SEEDS`].
pub const CORRECTION_SEEDS: [u64; 3] = [201, 202, 203];

/// Quantities observed: (name, unit of the data file).
pub const QUANTITIES: [(&str, &str); 2] = [("axial_strain", "pct"), ("solid_fraction", "1")];

/// One recorded set: a configuration run at every rate for its seeds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TruthSet {
    /// File stem of its data (`<name>.csv`).
    pub name: &'static str,
    /// `epsd2` coefficient, `None` for a control (no rolling friction).
    pub mu_r: Option<f64>,
    /// Seeds.
    pub seeds: &'static [u64],
}

/// The recorded sets: the correction control, the control case and one `epsd2`
/// set per [`MU_R`].
pub fn sets() -> [TruthSet; 4] {
    [
        TruthSet {
            name: "correction",
            mu_r: None,
            seeds: &CORRECTION_SEEDS,
        },
        TruthSet {
            name: "control",
            mu_r: None,
            seeds: &TRUTH_SEEDS,
        },
        TruthSet {
            name: "epsd2_mu_r_0.2",
            mu_r: Some(MU_R[0]),
            seeds: &TRUTH_SEEDS,
        },
        TruthSet {
            name: "epsd2_mu_r_0.4",
            mu_r: Some(MU_R[1]),
            seeds: &TRUTH_SEEDS,
        },
    ]
}

/// The record folder under `root`.
pub fn reference_dir(root: &Path) -> PathBuf {
    root.join(super::bench_engine::REFERENCE_DIR).join(SUBDIR)
}

/// The configuration of a set at a platen rate [m/s]: the bench model's
/// compression cell, with `epsd2` μr on both laws for a rolling set.
pub fn config(root: &Path, set: &TruthSet, rate_m_s: f64) -> Result<CompressionConfig> {
    let tests = super::bench_bulk::tests(root)?;
    let Protocol::Compression(mut cfg) = tests["compression"].protocol.clone() else {
        unreachable!("the bench test is a compression")
    };
    cfg.rate_m_s = rate_m_s;
    if let Some(mu) = set.mu_r {
        for law in [&mut cfg.common.particle_law, &mut cfg.common.wall_law] {
            law.rolling.model = RollingModel::Epsd2;
            law.rolling.friction = mu;
        }
    }
    Ok(cfg)
}

fn config_sha(root: &Path) -> Result<String> {
    let p = root.join(CONFIG_FILE);
    let bytes = std::fs::read(&p).map_err(|e| Error::Output {
        path: p.clone(),
        message: e.to_string(),
    })?;
    Ok(crate::case::sha256_hex(&bytes))
}

/// The LIGGGHTS deck of one run, as the code writes it today.
pub fn deck(root: &Path, set: &TruthSet, rate_m_s: f64, seed: u64) -> Result<Deck> {
    let cfg = config(root, set, rate_m_s)?;
    let sha = config_sha(root)?;
    Ok(crate::engine::bulk::compression_deck(EngineKind::Liggghts, &cfg, &sha, seed, SCALE)?.0)
}

/// Provenance of one recorded run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Run {
    /// Set name.
    pub set: String,
    /// `epsd2` μr, absent for a control.
    pub mu_r: Option<f64>,
    /// Platen rate [m/s].
    pub rate_m_s: f64,
    /// Seed of the native insertion (the deck's particles).
    pub seed: u64,
    /// sha256 of the deck files.
    pub deck_sha256: String,
    /// Command run (one rank: docs/engines.md B4).
    pub command: String,
    /// Particles.
    pub particles: usize,
    /// Time step [s].
    pub time_step_s: f64,
    /// Wall time of the run [s].
    pub wall_s: f64,
}

/// Manifest of the record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Engine version string as printed by the engine.
    pub engine_version: String,
    /// Harness version.
    pub harness_version: String,
    /// UTC date of the recording.
    pub date: String,
    /// Configuration file the decks are written from.
    pub config_file: String,
    /// Its sha256 at recording.
    pub config_sha256: String,
    /// Geometry scale.
    pub scale: f64,
    /// Runs.
    pub runs: Vec<Run>,
}

/// One run's observables in the data file's units: axial strain [pct] = 100 ε
/// (paper Eq. 1), solid fraction at h0 [1].
pub type Values = [f64; 2];

/// Runs LIGGGHTS on one set, rate [m/s] and seed in `dir`; returns the
/// provenance and the observables.
pub fn run_one(
    root: &Path,
    set: &TruthSet,
    rate_m_s: f64,
    seed: u64,
    dir: &Path,
) -> Result<(Run, Values)> {
    let t0 = Instant::now();
    let cfg = config(root, set, rate_m_s)?;
    let (deck, m) = crate::engine::bulk::run_compression(
        EngineKind::Liggghts,
        &cfg,
        &config_sha(root)?,
        seed,
        SCALE,
        dir,
    )?;
    let get = |k: &str| {
        m.metrics
            .get(k)
            .copied()
            .filter(|v| v.is_finite())
            .ok_or_else(|| {
                Error::Engine(format!(
                    "{}: LIGGGHTS gave no finite `{k}` ({} seed {seed} at {rate_m_s} m/s)",
                    dir.join(&deck.output).display(),
                    set.name
                ))
            })
    };
    let values = [100.0 * get("axial_strain")?, get("solid_fraction")?];
    let run = Run {
        set: set.name.into(),
        mu_r: set.mu_r,
        rate_m_s,
        seed,
        deck_sha256: deck.sha256(),
        command: deck.command(),
        particles: m.particles,
        time_step_s: m.time_step_s,
        wall_s: t0.elapsed().as_secs_f64(),
    };
    Ok((run, values))
}

/// A set's data in the data format: per rate and quantity one observation with a
/// replicate per seed. `values[(rate index, seed)]`.
fn data_set(set: &TruthSet, values: &BTreeMap<(usize, u64), Values>, file: &Path) -> MeasuredSet {
    let mut observations = Vec::new();
    for (i, &v) in RATES_M_S.iter().enumerate() {
        for (k, (quantity, unit)) in QUANTITIES.iter().enumerate() {
            let replicates = set
                .seeds
                .iter()
                .map(|&s| (s, Replicate::Scalar(values[&(i, s)][k])))
                .collect();
            observations.push(observation(
                "compression",
                Some(rate(v)),
                quantity,
                unit,
                replicates,
            ));
        }
    }
    MeasuredSet {
        file: file.to_path_buf(),
        observations,
    }
}

/// Every run of [`sets`] into `staging` (work folders under `staging/work`),
/// with each set's data file; returns the runs' provenance.
fn record_runs(root: &Path, staging: &Path) -> Result<Vec<Run>> {
    let mut runs = Vec::new();
    for set in sets() {
        let mut values = BTreeMap::new();
        for (i, &v) in RATES_M_S.iter().enumerate() {
            for &seed in set.seeds {
                let work =
                    staging
                        .join("work")
                        .join(format!("{}_{}mm_s_seed{seed}", set.name, v * 1e3));
                let (run, x) = run_one(root, &set, v, seed, &work)?;
                eprintln!(
                    "gap bulk truth: {} {} mm/s seed {seed}: strain {:.2} %, solid fraction {:.4} ({:.0} s)",
                    set.name,
                    v * 1e3,
                    x[0],
                    x[1],
                    run.wall_s
                );
                values.insert((i, seed), x);
                runs.push(run);
            }
        }
        let file = staging.join(format!("{}.csv", set.name));
        measured::write(&data_set(&set, &values, &file), &file)?;
    }
    Ok(runs)
}

/// Runs every set at every rate and seed on LIGGGHTS and writes the data sets
/// (`<set>.csv`) and the manifest to [`reference_dir`]; the folder is replaced
/// only when every run succeeded (staged next to it, then renamed).
pub fn record(root: &Path) -> Result<PathBuf> {
    let kind = EngineKind::Liggghts;
    let exe = crate::engine::process::find_engine(kind)?;
    let engine_version = crate::engine::process::version(kind, &exe)?;
    let dest = reference_dir(root);
    let parent = dest.parent().expect("reference_dir has a parent");
    crate::io::ensure_dir(parent)?;
    let staging = parent.join(format!(".staging-gap-bulk-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&staging);
    // A failed run leaves the record as it was and removes the staged files.
    let runs = record_runs(root, &staging).inspect_err(|_| {
        let _ = std::fs::remove_dir_all(&staging);
    })?;
    let manifest = Manifest {
        engine_version,
        harness_version: crate::engine::HARNESS_VERSION.into(),
        date: crate::engine::reference::utc_now(),
        config_file: CONFIG_FILE.into(),
        config_sha256: config_sha(root)?,
        scale: SCALE,
        runs,
    };
    let json =
        serde_json::to_string_pretty(&manifest).map_err(|e| Error::Invalid(e.to_string()))? + "\n";
    crate::io::write_atomic(&staging.join(MANIFEST), json.as_bytes())?;
    let _ = std::fs::remove_dir_all(staging.join("work"));
    crate::io::replace_dir(&staging, &dest)?;
    Ok(dest)
}

/// The record: the manifest and every set's data (set name → data set), checked:
/// the configuration file is unchanged since recording, every set, rate and seed
/// has a run in the manifest and a replicate in its data file.
pub fn load(root: &Path) -> Result<(Manifest, BTreeMap<String, MeasuredSet>)> {
    let dir = reference_dir(root);
    let mpath = dir.join(MANIFEST);
    let m: Manifest =
        super::bench_engine::read_manifest(&mpath, "xcheck gap record-engine-truth --bulk")?;
    if m.config_sha256 != config_sha(root)? {
        return Err(Error::Invalid(format!(
            "{}: recorded from another version of {CONFIG_FILE} (re-record)",
            mpath.display()
        )));
    }
    let mut out = BTreeMap::new();
    for set in sets() {
        let file = dir.join(format!("{}.csv", set.name));
        let data = measured::load(&file)?;
        for &v in &RATES_M_S {
            for &seed in set.seeds {
                if !m
                    .runs
                    .iter()
                    .any(|r| r.set == set.name && r.rate_m_s == v && r.seed == seed)
                {
                    return Err(Error::Invalid(format!(
                        "{}: no run `{}` at {v} m/s seed {seed}",
                        mpath.display(),
                        set.name
                    )));
                }
            }
        }
        let want = RATES_M_S.len() * QUANTITIES.len();
        let complete = data.observations.len() == want
            && data
                .observations
                .iter()
                .all(|o| o.replicates.len() == set.seeds.len());
        if !complete {
            return Err(Error::Invalid(format!(
                "{}: expected {want} observations with {} seeds each",
                file.display(),
                set.seeds.len()
            )));
        }
        out.insert(set.name.to_string(), data);
    }
    Ok((m, out))
}

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

fn scalars(s: &super::model::Simulated) -> Vec<f64> {
    s.replicates
        .iter()
        .filter_map(|r| match r {
            Replicate::Scalar(v) => Some(*v),
            Replicate::Curve(_) => None,
        })
        .collect()
}

/// The engine-minus-native offset per observation of the correction control:
/// mean over [`CORRECTION_SEEDS`] of LIGGGHTS minus the mean of the native model
/// (no effects) at the same seeds, the same insertions (SI: strain in pct,
/// solid fraction in 1). Runs the native model at those seeds.
pub fn offsets(root: &Path, correction: &MeasuredSet) -> Result<(BTreeMap<String, f64>, u64)> {
    let native = BulkSimulator::new(super::bench_bulk::tests(root)?, CORRECTION_SEEDS.to_vec());
    let mut out = BTreeMap::new();
    for o in &correction.observations {
        let q = Query {
            test: &o.test,
            condition: o.condition.as_ref(),
            quantity: &o.quantity,
        };
        let n = mean(&scalars(&native.simulate(&q, &[])?));
        out.insert(
            offset_key(&o.test, o.condition.as_ref(), &o.quantity),
            mean(&o.scalars()) - n,
        );
    }
    Ok((out, native.runs()))
}

/// The engine-truth cases (`rolling_resistance@liggghts#1`, `#2`, `control@liggghts`)
/// diagnosed against `model` (the bench model, seeds 1–3; shared, so its cached
/// runs are re-used) shifted by [`offsets`]; with `out`, each case's data set is
/// written to `<out>/bulk_<case>/measured.csv` and diagnosed from that file.
/// Returns the results and the native runs of the correction.
pub fn run_cases(
    root: &Path,
    model: &BulkSimulator,
    out: Option<&Path>,
) -> Result<(Vec<BenchResult>, u64)> {
    let (_, data) = load(root)?;
    let (offsets, correction_runs) = offsets(root, &data["correction"])?;
    let sim = WithBaseline {
        inner: model,
        baseline: vec![],
        offsets,
    };
    let opts = Options {
        iterations: 0,
        ..Options::default()
    };
    let cases = [
        ("rolling_resistance@liggghts#1", "epsd2_mu_r_0.2", MU_R[0]),
        ("rolling_resistance@liggghts#2", "epsd2_mu_r_0.4", MU_R[1]),
        ("control@liggghts", "control", 0.0),
    ];
    let mut results = Vec::new();
    for (id, set_name, mu) in cases {
        let case_dir = CaseDir::new(out, &format!("bulk_{}", id.replace(['@', '#'], "_")));
        let set = case_dir.stage(data[set_name].clone())?;
        let d = diagnose::diagnose(&set, &sim, &catalogue(), &holdout(&RATES_M_S), &opts)
            .map_err(|e| Error::Invalid(format!("bulk bench case {id}: {e}")))?;
        case_dir.keep(&d)?;
        let (truth, magnitude) = if set_name == "control" {
            (Truth::Control, ("none".to_string(), 0.0))
        } else {
            (
                Truth::Effect("rolling_resistance".into()),
                ("mu_r (LIGGGHTS epsd2)".to_string(), mu),
            )
        };
        let r = BenchResult::of(id, truth, magnitude, &d);
        // Progress and the fitted parameters on stderr (the report has the answer only).
        let fitted: Vec<String> = d
            .selected
            .iter()
            .flat_map(|(e, p)| {
                p.iter()
                    .map(move |f| format!("{e}.{} = {:.3}", f.name, f.value))
            })
            .collect();
        eprintln!(
            "bulk bench: {id} → {} ({}; fitted: {})",
            r.answer,
            if r.correct { "right" } else { "wrong" },
            if fitted.is_empty() {
                "none".to_string()
            } else {
                fitted.join(", ")
            }
        );
        results.push(r);
    }
    Ok((results, correction_runs))
}

/// The engine-truth bulk bench on its own (`xcheck gap bench --bulk
/// --engine-truth`): the three cases against the bench model (seeds 1–3).
/// `seed` only labels the report (the cases draw nothing).
pub fn run(root: &Path, seed: u64, out: Option<&Path>) -> Result<BenchReport> {
    let t0 = Instant::now();
    let model = BulkSimulator::new(super::bench_bulk::tests(root)?, vec![1, 2, 3]);
    let (results, correction_runs) = run_cases(root, &model, out)?;
    Ok(summarise(
        seed,
        &catalogue(),
        results,
        model.runs() + correction_runs,
        t0,
    ))
}
