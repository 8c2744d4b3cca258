//! The CI-scale bulk bench: twin experiments on the native bulk solver (issue 8,
//! "checked on withheld effects", bulk part).
//!
//! Bench model: the seed paper's calibrated soil (`fixtures/bulk/
//! compression.toml`) **without rolling resistance** (CDT switched off on both
//! laws), sealed compression at [`SCALE`] (≈ 60–90 particles) at two platen rates
//! ([`RATES_M_S`]; the faster held out), observed through the axial strain
//! (paper Eq. 1) and the solid fraction at h0. Cases: `rolling_resistance`
//! (truth μr drawn in [0.2, 0.45]), `wall_friction` (truth μw drawn in
//! [0.1, 0.15] against the model's assumed 0.5 for steel: the bed packs denser
//! along slippery walls), `bonds` (truth σ̄c = τ̄c drawn in [150, 300] kPa: the
//! bonded bed compresses far less) and one control. The truth is the same solver with the
//! hidden effect at seeds [`TRUTH_FIRST_SEED`]…+3; the model runs seeds 1–3, so
//! the noise is the
//! solver's own seed-to-seed spread (no added noise). The data are written in
//! the data format and read back when an output directory is given.
//!
//! The angle of repose is not used: at the scales that run in minutes
//! (0.18–0.3, 100–400 particles) the lifting-cylinder heap has a seed-to-seed
//! spread of tens of degrees (docs/gap.md). Tried and dropped at this scale,
//! because the twin answered "no gap" (the effect is below the seed spread of
//! the cell): size_distribution with fines 0.875 and width ≈ 1, and
//! coarse_graining K = 1.48 (≈ 25 particles: the spread grows with K); and
//! moisture V ∈ [8e-12, 2e-11] m³, diagnosed as rolling resistance (both loosen
//! the cell; docs/gap.md).
//!
//! Cases whose truth is a LIGGGHTS run instead (`rolling_friction epsd2`,
//! `control@liggghts`): [`super::bench_bulk_engine`].
//!
//! Cost: the fit is the grid only (`Options::iterations = 0`), so every case
//! asks the (shared, cached) model for the same runs.

use std::collections::BTreeMap;
use std::collections::btree_map::Entry;
use std::path::Path;
use std::time::Instant;

use super::bench::{BenchReport, BenchResult, CaseDir, Signal, Truth, observation, summarise};
use super::bulk::{BulkSimulator, BulkTest, COMPRESSION_QUANTITIES, Protocol};
use super::diagnose::{self, Holdout, Options, Score};
use super::effects::{Active, Candidate, by_name};
use super::measured::{Condition, MeasuredSet};
use super::model::{Query, Simulator};
use super::rng::SplitMix64;
use crate::contact::RollingModel;
use crate::error::{Error, Result};
use crate::protocol::config::{BulkCommon, Seating};

/// Geometry scale of the bench compression cell (16 mm × 40 mm, ≈ 60–90 particles).
pub const SCALE: f64 = 0.2;

/// Platen rates of the compression observations [m/s]; the last is held out.
pub const RATES_M_S: [f64; 2] = [0.02, 0.05];

/// First seed of the truth's replicates (four of them).
pub const TRUTH_FIRST_SEED: u64 = 101;

/// First seeds of the full bench's draws of the model's seeds (three each).
pub const FULL_MODEL_FIRST_SEEDS: [u64; 3] = [1, 51, 1001];

/// First seeds of the full bench's truth replicates (four seeds a control block,
/// two blocks each).
pub const FULL_TRUTH_FIRST_SEEDS: [u64; 3] = [TRUTH_FIRST_SEED, 301, 401];

/// Platen rates of the full bench [m/s]: one above the rate effect's reference
/// (50 mm/s) in training, the fastest held out.
pub const FULL_RATES_M_S: [f64; 3] = [0.02, 0.1, 0.2];

/// A bench design: conditions, catalogue and the truth's magnitude ranges.
pub struct Design {
    /// Platen rates [m/s]; the last is held out.
    pub rates: Vec<f64>,
    /// The catalogue the diagnosis chooses from.
    pub catalogue: Vec<Candidate>,
    /// Per hidden effect: one range per parameter and magnitude drawn.
    pub truths: Vec<(&'static str, Vec<(f64, f64)>)>,
    /// Magnitudes drawn per hidden effect.
    pub magnitudes: usize,
    /// Controls (no hidden effect).
    pub controls: usize,
    /// The range of Δ of the out-of-catalogue case (λp raised by Δ), or `None`
    /// for no such case.
    pub out_of_catalogue: Option<(f64, f64)>,
    /// Compression quantities observed at every rate, with their units.
    pub quantities: Vec<(&'static str, &'static str)>,
    /// Compression quantities observed at every rate and held out of the fit
    /// and the ranking: an explanation must also predict them
    /// ([`crate::gap::check`]; empty: none).
    pub check_quantities: Vec<(&'static str, &'static str)>,
    /// Seeds of the diagnosed model (from a first seed of `model_first_seeds`).
    pub model_seeds: u64,
    /// First seed of the diagnosed model, one per draw of its seeds (1 alone by
    /// default). The model's seed error is shared by every case and every truth
    /// replicate of one draw; each further first seed runs the whole bench, with
    /// every truth replicate, against a new draw, and the report pools them.
    pub model_first_seeds: Vec<u64>,
    /// Seeds of the truth (from a first seed of `truth_first_seeds`).
    pub truth_seeds: u64,
    /// First seed of the truth, one per replicate of the bench ([`TRUTH_FIRST_SEED`]
    /// alone by default). Each replicate runs every case on its own truth beds, with
    /// the same magnitudes and the same model; the report pools them, so that the
    /// rate of right answers is not that of one draw of beds.
    pub truth_first_seeds: Vec<u64>,
    /// Full-size inner diameter of the cell [m] (the fixture's 0.08 when `None`),
    /// at the fixture's fill height and target stress; [`SCALE`] applies to it.
    pub cell_diameter_m: Option<f64>,
    /// The hold-out of every case ([`holdout`] of the rates when `None`).
    pub holdout: Option<Holdout>,
    /// Which simulators fill a new bed at every rate.
    pub beds: Beds,
    /// Which crossing of the seating force gives h0 in both model and truth.
    pub seating: Seating,
    /// The diagnosis's training gate ([`Options::train_alpha`]).
    pub train_alpha: Option<f64>,
    /// The diagnosis's ranking score ([`Options::score`]).
    pub score: Score,
    /// The diagnosis's gap threshold τ ([`Options::threshold`]).
    pub threshold: f64,
    /// One parabolic step for each stage's leading candidate ([`Options::refine`]).
    pub refine: bool,
    /// Only these cases of the plan (ids as `moisture#2`, `control#1`); `None`:
    /// all. The magnitudes are drawn for the whole plan first, so a case has the
    /// same truth whether it runs alone or with the others.
    pub cases: Option<Vec<String>>,
}

/// Which side of a twin experiment fills a new bed at every condition
/// ([`BulkSimulator::with_beds_per_condition`]) instead of one bed per seed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Beds {
    /// One bed per seed at every condition, model and truth (common random numbers).
    Shared,
    /// The truth fills a new bed per condition, as a laboratory a new sample per
    /// test; the model keeps one bed per seed.
    TruthPerCondition,
    /// Model and truth both fill a new bed per condition.
    PerCondition,
}

impl Beds {
    /// From the CLI spelling (`shared`, `truth-per-condition`, `per-condition`).
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "shared" => Ok(Beds::Shared),
            "truth-per-condition" => Ok(Beds::TruthPerCondition),
            "per-condition" => Ok(Beds::PerCondition),
            _ => Err(Error::Invalid(format!(
                "--beds `{s}`: expected shared, truth-per-condition or per-condition"
            ))),
        }
    }
}

/// The quantities of the CI bench: axial strain, solid fraction, load transmission.
const CI_QUANTITIES: [(&str, &str); 3] = [
    COMPRESSION_QUANTITIES[0],
    COMPRESSION_QUANTITIES[1],
    COMPRESSION_QUANTITIES[2],
];

/// The quantities of the full bench: the CI bench's and the specimen's sieve analysis.
const FULL_QUANTITIES: [(&str, &str); 4] = [
    CI_QUANTITIES[0],
    CI_QUANTITIES[1],
    CI_QUANTITIES[2],
    COMPRESSION_QUANTITIES[5],
];

/// Compression quantities by name (the values of the option `flag`), with their
/// units; an unknown name is an error that lists the known ones.
pub fn quantities_named(names: &[String], flag: &str) -> Result<Vec<(&'static str, &'static str)>> {
    names
        .iter()
        .map(|n| {
            COMPRESSION_QUANTITIES
                .iter()
                .find(|(q, _)| q == n)
                .copied()
                .ok_or_else(|| {
                    let known: Vec<&str> = COMPRESSION_QUANTITIES.iter().map(|q| q.0).collect();
                    Error::Invalid(format!(
                        "{flag}: unknown compression quantity `{n}` (known: {})",
                        known.join(", ")
                    ))
                })
        })
        .collect()
}

impl Design {
    /// The names of the check quantities.
    pub fn check_names(&self) -> Vec<String> {
        self.check_quantities
            .iter()
            .map(|q| q.0.to_string())
            .collect()
    }

    /// The CI bench: rolling resistance, wall friction, bonds, one control (minutes).
    pub fn ci() -> Self {
        Self {
            rates: RATES_M_S.to_vec(),
            catalogue: catalogue(),
            truths: vec![
                ("rolling_resistance", vec![(0.2, 0.45)]),
                ("wall_friction", vec![(0.1, 0.15)]),
                ("bonds", vec![(1.5e5, 3e5)]),
            ],
            magnitudes: 1,
            controls: 1,
            out_of_catalogue: None,
            quantities: CI_QUANTITIES.to_vec(),
            check_quantities: Vec::new(),
            model_seeds: 3,
            model_first_seeds: vec![1],
            truth_seeds: 4,
            truth_first_seeds: vec![TRUTH_FIRST_SEED],
            cell_diameter_m: None,
            holdout: None,
            beds: Beds::Shared,
            seating: Seating::First,
            train_alpha: None,
            score: Score::HeldOut,
            threshold: crate::gap::GAP_THRESHOLD,
            refine: false,
            cases: None,
        }
    }

    /// The full bench: every bulk effect of the catalogue that acts on the
    /// compression cell (particle shape included), two magnitudes each, two
    /// controls and one effect outside the catalogue. Truth ranges are where the
    /// scan of docs/gap.md puts the signal above the seed spread; the rate
    /// coefficient's bounds are widened to ±0.3 so that 100–200 mm/s show it
    /// (λp × 1.1–1.4). Drawn in [0.5, 0.8] with bounds ±1 it was no better
    /// (docs/gap.md, 2026-12-18). Model and truth fill a new bed at every rate
    /// ([`Beds::PerCondition`]). Every case runs on three truth replicates against
    /// three draws of the model's seeds ([`FULL_TRUTH_FIRST_SEEDS`],
    /// [`FULL_MODEL_FIRST_SEEDS`]), pooled in one report.
    pub fn full() -> Self {
        let truths: Vec<(&'static str, Vec<(f64, f64)>)> = vec![
            ("rolling_resistance", vec![(0.2, 0.45)]),
            ("wall_friction", vec![(0.1, 0.2)]),
            ("size_distribution", vec![(1.3, 1.5), (0.3, 0.4)]),
            ("coarse_graining", vec![(1.4, 1.9)]),
            ("rate_dependence", vec![(0.2, 0.3)]),
            ("moisture", vec![]),
            ("bonds", vec![]),
            ("particle_shape", vec![]),
        ];
        let truths: Vec<_> = truths
            .into_iter()
            .filter(|(n, _)| by_name(n).is_some())
            .collect();
        let catalogue = truths
            .iter()
            .map(|(n, _)| {
                let mut c = Candidate::new(by_name(n).expect("filtered"));
                if *n == "rate_dependence" {
                    c.params[0].lo = -0.3;
                    c.params[0].hi = 0.3;
                }
                c
            })
            .collect();
        Self {
            rates: FULL_RATES_M_S.to_vec(),
            catalogue,
            truths,
            magnitudes: 2,
            controls: 2,
            // Δ in [0.08, 0.15] (the contact bench's range) moved the data by less
            // than the truth's seed spread: the oracle saw it on none of the three
            // replicates (docs/gap.md, "Two draws of the model's seeds").
            out_of_catalogue: Some((0.2, 0.3)),
            // Adding the peak and recovered strain (same runs) made it worse: 5 of 14
            // right against 7 (docs/gap.md). The specimen's sieve analysis (no run)
            // tells the size distribution from coarse graining, which mimic each other
            // on the other three (docs/gap.md, "A sieve analysis of the specimen").
            quantities: FULL_QUANTITIES.to_vec(),
            // The spring-back on unloading, which λp sets, checks every explanation
            // (same runs): the λp shift that moisture mimics on the three quantities
            // reads "unexplained" on all six draws (docs/gap.md, "Check quantities").
            check_quantities: vec![COMPRESSION_QUANTITIES[4]],
            model_seeds: 3,
            // Three draws of the model's seeds and three of the truth's, pooled: one draw
            // of either is one sample of its seed error, which all cases of the draw
            // share (model seeds 1–3: 45 of 48 right first; 51–53: 34 of 48; 1001–1003:
            // 35 of 48; docs/gap.md, "Two draws of the model's seeds", "A third draw").
            model_first_seeds: FULL_MODEL_FIRST_SEEDS.to_vec(),
            truth_seeds: 4,
            truth_first_seeds: FULL_TRUTH_FIRST_SEEDS.to_vec(),
            // Twice the fixture's cell: the seed spread is 3–4× smaller at 4× the cost.
            // With the pooled score, the refinement and the Student-t gap test with its
            // levels it gets 14, 15 and 16 of 16 effect cases right first on the truth
            // seeds from 101, 301 and 401 (docs/gap.md, "A level test per quantity").
            cell_diameter_m: Some(WIDE_CELL_DIAMETER_M),
            holdout: None,
            // Independent beds per rate, as independent samples would be: with shared
            // beds the held-out rate repeats the training rates' bed error (docs/gap.md,
            // "Tried: beds per condition").
            beds: Beds::PerCondition,
            // At 100–200 mm/s the first crossing often sits on the impact spike of the
            // platen's first touch; the sustained rise cuts the seed spread of ε
            // (docs/gap.md, "Tried: sustained seating").
            seating: Seating::Sustained,
            train_alpha: None,
            // Every observation counts: the training split carries the signature in
            // the wide cell (docs/gap.md, "Why the pooled score wins in the wide cell").
            score: Score::Pooled,
            threshold: crate::gap::GAP_THRESHOLD,
            refine: true,
            cases: None,
        }
    }
}

/// Full-size diameter of the wide bench cell [m] (twice the paper's 80 mm).
pub const WIDE_CELL_DIAMETER_M: f64 = 0.16;

/// The catalogue of the CI bulk bench.
pub fn catalogue() -> Vec<Candidate> {
    ["rolling_resistance", "wall_friction", "bonds"]
        .iter()
        .map(|n| Candidate::new(by_name(n).expect("registered effect")))
        .collect()
}

fn no_rolling(c: &mut BulkCommon) {
    for law in [&mut c.particle_law, &mut c.wall_law] {
        law.rolling.model = RollingModel::None;
        law.rolling.friction = 0.0;
    }
}

/// The bench model's tests (`root`: the repository, for the fixture files).
pub fn tests(root: &Path) -> Result<BTreeMap<String, BulkTest>> {
    tests_in(root, None, Seating::First)
}

/// [`tests`] in a cell of full-size inner diameter `d` [m] (same fill height
/// and target stress), h0 read by `seating`.
pub fn tests_in(
    root: &Path,
    d: Option<f64>,
    seating: Seating,
) -> Result<BTreeMap<String, BulkTest>> {
    let mut compression =
        crate::protocol::config::load_compression(&root.join("fixtures/bulk/compression.toml"))?;
    if let Some(d) = d {
        compression = compression
            .with_inner_diameter(d)
            .map_err(|m| Error::Invalid(format!("--cell-diameter-mm {}: {m}", d * 1e3)))?;
    }
    no_rolling(&mut compression.common);
    compression.seating = seating;
    Ok(BTreeMap::from([(
        "compression".to_string(),
        BulkTest {
            protocol: Protocol::Compression(compression),
            scale: SCALE,
        },
    )]))
}

/// The platen-rate condition of the bench (SI value, file name in mm/s).
pub fn rate(v: f64) -> Condition {
    Condition {
        name: "loading_rate_m_s".into(),
        value: v,
        file_name: "loading_rate_mm_s".into(),
        factor: 1e-3,
    }
}

/// The bench hold-out: the fastest platen rate of `rates`.
pub fn holdout(rates: &[f64]) -> Holdout {
    Holdout::Condition {
        name: "loading_rate_m_s".into(),
        values: vec![*rates.last().expect("at least one rate")],
    }
}

/// The observations of the bench: (test, condition, quantity, unit).
fn queries(design: &Design) -> Vec<(&'static str, Option<Condition>, &'static str, &'static str)> {
    let mut q = Vec::new();
    for &v in &design.rates {
        for &(quantity, unit) in design.quantities.iter().chain(&design.check_quantities) {
            q.push(("compression", Some(rate(v)), quantity, unit));
        }
    }
    q
}

/// The twin "measured" data: the truth simulator with the hidden effect.
fn twin(truth: &BulkSimulator, hidden: &[Active], design: &Design) -> Result<MeasuredSet> {
    let mut observations = Vec::new();
    for (test, condition, quantity, unit) in queries(design) {
        let s = truth.simulate(
            &Query {
                test,
                condition: condition.as_ref(),
                quantity,
            },
            hidden,
        )?;
        let replicates = truth.seeds.iter().copied().zip(s.replicates).collect();
        observations.push(observation(test, condition, quantity, unit, replicates));
    }
    Ok(MeasuredSet {
        file: "bulk-bench".into(),
        observations,
    })
}

/// A case: (id, truth, magnitude, hidden effect, truth seed block). Every case
/// but the second and later controls measures on block 0 (the same beds, so
/// cases differ only in the hidden effect); control m measures on block m − 1,
/// or every control would be the same data set.
type Case = (String, Truth, (String, f64), Option<Active>, u64);

/// Every draw of the model's seeds and every replicate's truth seeds (a block
/// per control, at least one) disjoint.
fn check_seeds(design: &Design) -> Result<()> {
    let span = design.controls.max(1) as u64 * design.truth_seeds;
    let last = |f: u64, n: u64| f.saturating_add(n - 1);
    let mut firsts = design.truth_first_seeds.clone();
    firsts.sort_unstable();
    let mut models = design.model_first_seeds.clone();
    models.sort_unstable();
    for (seeds, what) in [(&firsts, "truth"), (&models, "model")] {
        if seeds.is_empty() {
            return Err(Error::Invalid(format!(
                "bulk bench: no first {what} seed given"
            )));
        }
    }
    for &m0 in &models {
        let m1 = last(m0, design.model_seeds);
        if let Some(f) = firsts.iter().find(|&&f| f <= m1 && m0 <= last(f, span)) {
            return Err(Error::Invalid(format!(
                "bulk bench: truth seeds {f}–{} overlap the model's seeds {m0}–{m1}",
                last(*f, span)
            )));
        }
    }
    if let Some(w) = models
        .windows(2)
        .find(|w| w[1] <= last(w[0], design.model_seeds))
    {
        return Err(Error::Invalid(format!(
            "bulk bench: first model seeds {} and {} overlap: a draw uses {} seeds",
            w[0], w[1], design.model_seeds
        )));
    }
    if let Some(w) = firsts.windows(2).find(|w| w[1] <= last(w[0], span)) {
        return Err(Error::Invalid(format!(
            "bulk bench: first truth seeds {} and {} overlap: a replicate uses {span} seeds ({} per control block)",
            w[0], w[1], design.truth_seeds
        )));
    }
    Ok(())
}

/// The cases of a design.
fn plan(seed: u64, design: &Design) -> Vec<Case> {
    let mut rng = SplitMix64::new(seed);
    let mut out = Vec::new();
    for (name, ranges) in &design.truths {
        let e = by_name(name).expect("registered effect");
        for m in 0..design.magnitudes {
            // A range per parameter; where none is given, the upper 40 % of the bounds.
            let p: Vec<f64> = e
                .params()
                .iter()
                .enumerate()
                .map(|(i, s)| {
                    let (lo, hi) = ranges
                        .get(i)
                        .copied()
                        .unwrap_or((s.lo + 0.6 * (s.hi - s.lo), s.hi));
                    rng.range(lo, hi)
                })
                .collect();
            let last = p.len().saturating_sub(1);
            out.push((
                format!("{name}#{}", m + 1),
                Truth::Effect((*name).into()),
                e.params()
                    .get(last)
                    .map_or(("switch".into(), 1.0), |s| (s.name.clone(), p[last])),
                Some(Active {
                    effect: e,
                    params: p,
                }),
                0,
            ));
        }
    }
    for m in 0..design.controls {
        out.push((
            format!("control#{}", m + 1),
            Truth::Control,
            ("none".into(), 0.0),
            None,
            m as u64,
        ));
    }
    if let Some((lo, hi)) = design.out_of_catalogue {
        let e: super::effects::EffectRef = &super::bench::PLASTICITY_SHIFT;
        let s = &e.params()[0];
        let v = rng.range(lo, hi);
        out.push((
            format!("{}#1", e.name()),
            Truth::OutOfCatalogue(e.name().into()),
            (s.name.clone(), v),
            Some(Active {
                effect: e,
                params: vec![v],
            }),
            0,
        ));
    }
    out
}

/// Runs the bulk bench from the repository root `root`; with `out`, each case's
/// data set is written there (`<out>/bulk_<case>/measured.csv`) and diagnosed
/// from the file.
pub fn run(root: &Path, seed: u64, out: Option<&Path>) -> Result<BenchReport> {
    run_design(root, seed, out, &Design::ci())
}

/// [`run`] with any design ([`Design::ci`], [`Design::full`]).
pub fn run_design(
    root: &Path,
    seed: u64,
    out: Option<&Path>,
    design: &Design,
) -> Result<BenchReport> {
    run_design_with(root, seed, out, design, None)
}

/// [`run_design`], keeping the native runs in `store` and reading back those
/// it holds ([`BulkSimulator::with_store`]).
pub fn run_design_with(
    root: &Path,
    seed: u64,
    out: Option<&Path>,
    design: &Design,
    store: Option<&Path>,
) -> Result<BenchReport> {
    let t0 = Instant::now();
    for (what, n) in [("model", design.model_seeds), ("truth", design.truth_seeds)] {
        if n < 2 {
            return Err(Error::Invalid(format!(
                "bulk bench: {what} seeds {n}: at least 2 are needed for a seed spread"
            )));
        }
    }
    if let Some(q) = design
        .check_quantities
        .iter()
        .find(|q| design.quantities.contains(q))
    {
        return Err(Error::Invalid(format!(
            "--check-quantities: `{}` is fitted too (--quantities): a quantity is fitted or checked, not both",
            q.0
        )));
    }
    let tests = tests_in(root, design.cell_diameter_m, design.seating)?;
    check_seeds(design)?;
    // A simulator of the bench's tests at `seeds`, keeping its runs in the store.
    let simulator = |seeds: Vec<u64>, beds_per_condition: bool| -> Result<BulkSimulator> {
        let mut s = BulkSimulator::new(tests.clone(), seeds);
        if beds_per_condition {
            s = s.with_beds_per_condition();
        }
        match store {
            Some(dir) => s.with_store(dir),
            None => Ok(s),
        }
    };
    // The diagnosed model from first seed m: seeds m … m + n − 1 (n = model seeds).
    let model_draw = |m: u64| {
        simulator(
            (m..m.saturating_add(design.model_seeds)).collect(),
            design.beds == Beds::PerCondition,
        )
    };
    // Truth seed block b of the replicate from f: seeds f + b n … + n − 1 (n = truth seeds).
    let truth_block = |f: u64, b: u64| {
        let first = f + b * design.truth_seeds;
        simulator(
            (first..first + design.truth_seeds).collect(),
            design.beds != Beds::Shared,
        )
    };
    let opts = Options {
        iterations: 0,
        train_alpha: design.train_alpha,
        score: design.score,
        threshold: design.threshold,
        refine: design.refine,
        check_quantities: design.check_names(),
        ..Options::default()
    };
    let catalogue = &design.catalogue;
    let split = design
        .holdout
        .clone()
        .unwrap_or_else(|| holdout(&design.rates));
    let mut plan = plan(seed, design);
    if let Some(ids) = &design.cases {
        if let Some(bad) = ids.iter().find(|id| !plan.iter().any(|c| &c.0 == *id)) {
            let known: Vec<&str> = plan.iter().map(|c| c.0.as_str()).collect();
            return Err(Error::Invalid(format!(
                "--cases: no case `{bad}` in this bench (its cases: {})",
                known.join(", ")
            )));
        }
        plan.retain(|c| ids.contains(&c.0));
    }
    // Truth simulators by (replicate, block), made once: every model draw
    // diagnoses the same measured data.
    let mut truths: BTreeMap<(u64, u64), BulkSimulator> = BTreeMap::new();
    let mut models: Vec<BulkSimulator> = Vec::new();
    let runs = |models: &[BulkSimulator], truths: &BTreeMap<(u64, u64), BulkSimulator>| {
        let all = || models.iter().chain(truths.values());
        (
            all().map(BulkSimulator::runs).sum::<u64>(),
            all().map(BulkSimulator::stored_runs).sum::<u64>(),
        )
    };
    let mut results = Vec::new();
    for &m in &design.model_first_seeds {
        models.push(model_draw(m)?);
        for &f in &design.truth_first_seeds {
            for (id, t, magnitude, hidden, block) in plan.iter().cloned() {
                let hidden: Vec<Active> = hidden.into_iter().collect();
                let truth = match truths.entry((f, block)) {
                    Entry::Occupied(e) => e.into_mut(),
                    Entry::Vacant(e) => e.insert(truth_block(f, block)?),
                };
                let id = replicate_id(&id, design, m, f);
                let case_dir = CaseDir::new(out, &format!("bulk_{}", id.replace(['#', '@'], "_")));
                let set = case_dir.stage(twin(truth, &hidden, design)?)?;
                let model = models.last().expect("a model draw");
                let d = diagnose::diagnose(&set, model, catalogue, &split, &opts)
                    .map_err(|e| Error::Invalid(format!("bulk bench case {id}: {e}")))?;
                case_dir.keep(&d)?;
                let mut r = BenchResult::of(&id, t, magnitude, &d);
                if !hidden.is_empty() {
                    r.signal = Some(signal(&set, truth, design)?);
                }
                let (done, stored) = runs(&models, &truths);
                // Progress on stderr: a full bench runs for tens of minutes.
                eprintln!(
                    "bulk bench: {id} → {} ({}; {done} simulations so far, {stored} read from the store, {:.0} s)",
                    r.answer,
                    if r.correct { "right" } else { "wrong" },
                    t0.elapsed().as_secs_f64()
                );
                results.push(r);
            }
        }
    }
    let (done, _) = runs(&models, &truths);
    Ok(summarise(seed, catalogue, results, done, t0))
}

/// The hidden effect's [`Signal`]: the diagnosis's gap test of the case's data
/// against its own truth seeds without the effect (`truth`, no effect applied),
/// an oracle model that shares the truth's beds and has no seed error of its own
/// draw. Where it sees no gap, no diagnosis can be asked to.
fn signal(set: &MeasuredSet, truth: &BulkSimulator, design: &Design) -> Result<Signal> {
    let tau = design.threshold;
    // The quantities the diagnosis fits, as it reads them before any fit.
    let fitted = crate::gap::check::fitted(set, &design.check_names())?;
    let g = diagnose::gap_test(&fitted, truth)?;
    Ok(Signal {
        rms_z: g.rms,
        visible: g.gap(tau),
    })
}

/// A case's id in a replicated bench: `@m<first model seed>` when the model's
/// seeds are drawn more than once, `@t<first truth seed>` when the truth's are
/// (`moisture#2@m51@t301`).
fn replicate_id(id: &str, design: &Design, m: u64, f: u64) -> String {
    let mut id = id.to_string();
    if design.model_first_seeds.len() > 1 {
        id.push_str(&format!("@m{m}"));
    }
    if design.truth_first_seeds.len() > 1 {
        id.push_str(&format!("@t{f}"));
    }
    id
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_case_id_names_the_draws_that_are_replicated() {
        let mut design = Design::ci();
        assert_eq!(replicate_id("moisture#2", &design, 1, 101), "moisture#2");
        design.truth_first_seeds = vec![101, 301];
        assert_eq!(
            replicate_id("moisture#2", &design, 1, 301),
            "moisture#2@t301"
        );
        design.model_first_seeds = vec![1, 51];
        assert_eq!(
            replicate_id("control#1", &design, 51, 301),
            "control#1@m51@t301"
        );
        design.truth_first_seeds = vec![101];
        assert_eq!(replicate_id("control#1", &design, 51, 101), "control#1@m51");
    }
}
