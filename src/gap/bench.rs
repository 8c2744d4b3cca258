//! Twin experiments with withheld effects (issue 8, "checked on withheld effects").
//!
//! Each bench case builds "measured" data from a richer model, the bench model
//! with one effect switched on (or none: a control; or an effect outside the
//! catalogue), at a magnitude drawn at random (seeded), plus Gaussian noise at the
//! level of the seed paper's replicates ([`PAPER_REPLICATE_CV`] × RMS force of
//! the curve, three seeds). The data are written in the data format and read back
//! with [`measured::load`], then diagnosed with the model that lacks the effect.
//!
//! Magnitudes: an effect with parameters draws them (`wall_adhesion`: w); a switch
//! has no magnitude of its own, so the bench draws the model parameter that sets
//! the size of its signature (Δγ for `contact_radius` and `pull_off_cap`, f0 for
//! `f0_additive`, e for `damping_form`), applied to the model and the twin alike.
//! Ranges are chosen so that the effect's signature reaches the held-out
//! condition (largest peak overlap); an effect invisible there cannot be scored.

use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

use serde::Serialize;

use super::diagnose::{self, Diagnosis, Holdout, Options};
use super::effects::{Active, Candidate, Effect, EffectRef, PairPost, ParamSpec, Scope};
use super::measured::{self, Condition, MeasuredSet, Observation, Replicate};
use super::model::{PairSimulator, Query, Simulator};
use super::rng::SplitMix64;
use crate::case::Case;
use crate::contact::normal::{Adhesion, Stiffness};
use crate::error::Result;

/// Pooled coefficient of variation of the seed paper's verification replicates
/// (`verification_runs.csv`: AOR 38.1/37.66/37.88°, strain 27.84/28.39/28.04 %;
/// CV 0.581 % and 0.991 %, pooled √((0.581² + 0.991²)/2) = 0.812 %), recomputed in
/// `tests/gap_residuals.rs`.
pub const PAPER_REPLICATE_CV: f64 = 0.008_12;

/// Replicates per measured curve.
pub const REPLICATES: u64 = 3;

/// The bench model's tests (thakur variant, `fixtures/gap/contact/cases/`).
pub fn bench_tests() -> BTreeMap<String, Case> {
    BTreeMap::from([
        (
            "pp".to_string(),
            shipped_case(
                "gap_pp_thakur.toml",
                include_str!("../../fixtures/gap/contact/cases/gap_pp_thakur.toml"),
            ),
        ),
        (
            "wall".to_string(),
            shipped_case(
                "gap_wall_thakur.toml",
                include_str!("../../fixtures/gap/contact/cases/gap_wall_thakur.toml"),
            ),
        ),
        (
            "sticky".to_string(),
            shipped_case(
                "gap_sticky_thakur.toml",
                include_str!("../../fixtures/gap/contact/cases/gap_sticky_thakur.toml"),
            ),
        ),
    ])
}

/// A case shipped in `fixtures/gap/contact/cases/` (compiled in), parsed.
pub fn shipped_case(name: &str, text: &str) -> Case {
    let path = Path::new("fixtures/gap/contact/cases").join(name);
    crate::case::parse(text, &path, &crate::case::sha256_hex(text.as_bytes()))
        .expect("shipped bench case is valid")
}

/// Peak overlaps of the bench conditions [m]; the largest is held out.
pub const MAX_OVERLAPS_M: [f64; 3] = [4e-5, 7e-5, 1e-4];

/// The bench hold-out: the largest peak overlap (extrapolation, as 14 km/h is for the paper).
pub fn bench_holdout() -> Holdout {
    Holdout::Condition {
        name: "max_overlap_m".into(),
        values: vec![MAX_OVERLAPS_M[2]],
    }
}

/// Out-of-catalogue effect: loading stiffness k1 scaled by s.
pub struct StiffnessScale;
/// Instance.
pub static STIFFNESS_SCALE: StiffnessScale = StiffnessScale;
impl Effect for StiffnessScale {
    super::effects::describe!(
        "stiffness_scale",
        "k1 × s (bench only: not in the catalogue)",
        "bench",
        Contact
    );
    fn params(&self) -> Vec<ParamSpec> {
        vec![ParamSpec::new("s", 1.1, 1.3, "1")]
    }
    fn apply_pair(&self, case: &mut Case, _post: &mut PairPost, p: &[f64]) -> bool {
        let k1 = case.law.normal.constants(&case.pair()).k1;
        match super::effects::eepa_mut(&mut case.law) {
            Some(e) => {
                e.k1 = Stiffness::Given(k1 * p[0]);
                true
            }
            None => false,
        }
    }
}

/// Out-of-catalogue effect: plasticity ratio λp raised by Δ.
pub struct PlasticityShift;
/// Instance.
pub static PLASTICITY_SHIFT: PlasticityShift = PlasticityShift;
impl Effect for PlasticityShift {
    super::effects::describe!(
        "plasticity_shift",
        "λp + Δ (bench only: not in the catalogue)",
        "bench",
        Contact
    );
    fn params(&self) -> Vec<ParamSpec> {
        vec![ParamSpec::new("delta", 0.08, 0.15, "1")]
    }
    fn apply_pair(&self, case: &mut Case, _post: &mut PairPost, p: &[f64]) -> bool {
        self.apply_law(&mut case.law, p)
    }
    /// The bulk bench's out-of-catalogue case: the same shift on both bulk laws.
    fn apply_law(&self, law: &mut crate::contact::ContactLaw, p: &[f64]) -> bool {
        match super::effects::eepa_mut(law) {
            Some(e) => {
                e.lambda_p = (e.lambda_p + p[0]).min(0.95);
                true
            }
            None => false,
        }
    }
}

/// What a bench case hides.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum Truth {
    /// A catalogue effect.
    Effect(String),
    /// Nothing: the answer must be "no gap".
    Control,
    /// An effect outside the catalogue: the answer must be "unexplained".
    OutOfCatalogue(String),
}

impl Truth {
    /// Row label of the confusion matrix.
    pub fn label(&self) -> String {
        match self {
            Truth::Effect(e) => e.clone(),
            Truth::Control => "control".into(),
            Truth::OutOfCatalogue(_) => "out-of-catalogue".into(),
        }
    }
    /// The right answer.
    pub fn expected(&self) -> String {
        match self {
            Truth::Effect(e) => e.clone(),
            Truth::Control => "no gap".into(),
            Truth::OutOfCatalogue(_) => "unexplained".into(),
        }
    }
}

/// One bench case's outcome.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BenchResult {
    /// Case id.
    pub id: String,
    /// Hidden truth.
    pub truth: Truth,
    /// Drawn magnitude: (what, value).
    pub magnitude: (String, f64),
    /// Diagnosed answer (first effect, `no gap` or `unexplained`).
    pub answer: String,
    /// Whether it is right.
    pub correct: bool,
    /// Akaike weight of the answer (effects only).
    pub confidence: Option<f64>,
    /// Whether the answer names its effects confidently
    /// ([`Verdict::confident`](super::diagnose::Verdict::confident): weight ≥ [`CONFIDENT_WEIGHT`], no fit at the
    /// edge of its range, no check quantity that disputes the fit, a clear gap).
    pub confident: bool,
    /// Held-out shrink of the RMS z [%].
    pub shrink_pct: f64,
    /// Held-out shrink of the discrepancy above noise [%] (`Diagnosis::discrepancy_shrink_pct`).
    pub discrepancy_shrink_pct: f64,
    /// Held-out RMS z before / after.
    pub heldout_rms: [f64; 2],
    /// One-line verdict.
    pub verdict_line: String,
    /// Simulations run by the diagnosis.
    pub simulations: u64,
    /// The hidden effect's signal: the gap test of the case's data against the
    /// truth's own seeds without the effect (an oracle model, free of the error
    /// of the diagnosed model's seed draw). `None` for controls and where the
    /// bench does not compute it (the contact bench).
    pub signal: Option<Signal>,
}

/// The hidden effect's gap seen by an oracle model ([`BenchResult::signal`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Signal {
    /// RMS of the normal scores z_N of the case's data against the oracle.
    pub rms_z: f64,
    /// Whether the gap test sees a gap against the oracle: if not, the effect
    /// moves the data by no more than the truth's own seed spread.
    pub visible: bool,
}

/// A bench case's folder under `out`: its data set is written there in the data
/// format (`measured.csv`) and read back, so the diagnosis sees what a user would
/// hand it; [`CaseDir::keep`] then writes the case's `diagnosis.json` and
/// `diagnosis.md` beside it (no plots: they would cost runs).
pub(crate) struct CaseDir(Option<std::path::PathBuf>);

impl CaseDir {
    /// `out/name`, or nothing without `out`.
    pub(crate) fn new(out: Option<&Path>, name: &str) -> Self {
        Self(out.map(|d| d.join(name)))
    }

    /// The data set as the diagnosis will read it.
    pub(crate) fn stage(&self, set: MeasuredSet) -> Result<MeasuredSet> {
        let Some(dir) = &self.0 else { return Ok(set) };
        let file = dir.join("measured.csv");
        measured::write(&set, &file)?;
        measured::load(&file)
    }

    /// Writes the diagnosis of the case.
    pub(crate) fn keep(&self, d: &Diagnosis) -> Result<()> {
        match &self.0 {
            Some(dir) => super::report::write(d, &[], dir),
            None => Ok(()),
        }
    }
}

impl BenchResult {
    /// A wrong answer that names an effect confidently (weight ≥
    /// [`CONFIDENT_WEIGHT`], no fit at the edge of its range, no check quantity
    /// that disputes the fit, a clear gap: [`Verdict::confident`]).
    pub fn confidently_wrong(&self) -> bool {
        !self.correct && self.confident
    }
}

pub use super::diagnose::CONFIDENT_WEIGHT;

/// The bench summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BenchReport {
    /// Seed.
    pub seed: u64,
    /// Cases.
    pub results: Vec<BenchResult>,
    /// Row labels.
    pub rows: Vec<String>,
    /// Column labels.
    pub columns: Vec<String>,
    /// Counts, rows × columns.
    pub matrix: Vec<Vec<usize>>,
    /// Fraction of effect cases with the right effect first.
    pub right_first: f64,
    /// Whether every control answered "no gap".
    pub controls_ok: bool,
    /// Controls answered "no gap", of all controls.
    pub controls_no_gap: [usize; 2],
    /// Confident wrong answers on controls (the goal allows none).
    pub controls_confident_wrong: usize,
    /// Whether every out-of-catalogue case answered "unexplained".
    pub out_of_catalogue_ok: bool,
    /// Wrong answers naming an effect with an Akaike weight of at least
    /// [`CONFIDENT_WEIGHT`]: the confident wrong answers the goal excludes.
    pub confident_wrong: usize,
    /// Mean held-out shrink of the RMS z over the correctly diagnosed effect cases [%].
    pub mean_shrink_pct: f64,
    /// Mean held-out discrepancy shrink over the correctly diagnosed effect cases
    /// [%] (`Diagnosis::discrepancy_shrink_pct`: the shrink of the gap above noise,
    /// which the RMS z cannot show below its floor of 1).
    pub mean_discrepancy_shrink_pct: f64,
    /// Smallest held-out discrepancy shrink over the correctly diagnosed effect cases [%].
    pub min_discrepancy_shrink_pct: f64,
    /// Effect cases whose hidden effect an oracle model sees
    /// ([`BenchResult::signal`]), and how many of them are right first.
    pub visible_effect_cases: usize,
    /// Of [`BenchReport::visible_effect_cases`], the right ones.
    pub visible_right: usize,
    /// Simulations (twins and diagnoses).
    pub simulations: u64,
    /// Wall time [s].
    pub wall_time_s: f64,
}

/// The catalogue of the contact bench: every contact-scope effect of the registry.
pub fn contact_catalogue() -> Vec<Candidate> {
    super::effects::catalogue_of(&[Scope::Contact])
}

fn set_surface_energy(tests: &mut BTreeMap<String, Case>, which: &[&str], g: f64) {
    for (name, c) in tests.iter_mut() {
        if which.contains(&name.as_str())
            && let Some(e) = super::effects::eepa_mut(&mut c.law)
        {
            e.adhesion = Adhesion::SurfaceEnergy(g);
        }
    }
}

struct Plan {
    id: String,
    truth: Truth,
    hidden: Option<Active>,
    magnitude: (String, f64),
    tests: BTreeMap<String, Case>,
}

fn plan(seed: u64, magnitudes: usize) -> Vec<Plan> {
    let mut rng = SplitMix64::new(seed);
    let mut out = Vec::new();
    let catalogue = contact_catalogue();
    for c in &catalogue {
        for m in 0..magnitudes {
            let mut tests = bench_tests();
            let name = c.effect.name();
            let (magnitude, params) = match name {
                "contact_radius" => {
                    let g = rng.range(6.0, 14.0);
                    set_surface_energy(&mut tests, &["pp", "wall"], g);
                    (("surface_energy_j_m2".to_string(), g), vec![])
                }
                "wall_adhesion" => {
                    let w = rng.range(0.0, 0.5);
                    (("fraction".to_string(), w), vec![w])
                }
                "f0_additive" => {
                    let f0 = rng.range(-4e-3, -1.5e-3);
                    if let Some(e) =
                        super::effects::eepa_mut(&mut tests.get_mut("pp").expect("pp").law)
                    {
                        e.f0_n = f0;
                    }
                    (("f0_n".to_string(), f0), vec![])
                }
                "damping_form" => {
                    let e = rng.range(0.3, 0.7);
                    for c in tests.values_mut() {
                        c.law.damping.restitution = e;
                    }
                    (("restitution".to_string(), e), vec![])
                }
                "pull_off_cap" => {
                    // The cap is active at the held-out peak overlap (100 µm) only for
                    // Δγ ≳ 31 J/m² (f_min = 1.5πΔγa > ½k2δpⁿ); below, the held-out split
                    // cannot see it and the honest answer is "unexplained".
                    let g = rng.range(36.0, 60.0);
                    set_surface_energy(&mut tests, &["sticky"], g);
                    (("surface_energy_j_m2".to_string(), g), vec![])
                }
                _ => {
                    // A new contact effect: its parameters at random within bounds.
                    let p: Vec<f64> = c.params.iter().map(|s| rng.range(s.lo, s.hi)).collect();
                    (
                        (
                            c.params.first().map_or("switch".into(), |s| s.name.clone()),
                            p.first().copied().unwrap_or(1.0),
                        ),
                        p,
                    )
                }
            };
            out.push(Plan {
                id: format!("{name}#{}", m + 1),
                truth: Truth::Effect(name.into()),
                hidden: Some(Active {
                    effect: c.effect,
                    params,
                }),
                magnitude,
                tests,
            });
        }
    }
    for m in 0..2 {
        out.push(Plan {
            id: format!("control#{}", m + 1),
            truth: Truth::Control,
            hidden: None,
            magnitude: ("none".into(), 0.0),
            tests: bench_tests(),
        });
    }
    let outs: [EffectRef; 2] = [&STIFFNESS_SCALE, &PLASTICITY_SHIFT];
    for e in outs {
        let s = &e.params()[0];
        let v = rng.range(s.lo, s.hi);
        out.push(Plan {
            id: format!("{}#1", e.name()),
            truth: Truth::OutOfCatalogue(e.name().into()),
            hidden: Some(Active {
                effect: e,
                params: vec![v],
            }),
            magnitude: (s.name.clone(), v),
            tests: bench_tests(),
        });
    }
    out
}

/// A twin observation in the data format's terms (SI unit = file unit).
pub fn observation(
    test: &str,
    condition: Option<Condition>,
    quantity: &str,
    unit: &str,
    replicates: Vec<(u64, Replicate)>,
) -> Observation {
    Observation {
        test: test.to_string(),
        condition,
        quantity: quantity.into(),
        unit: unit.into(),
        unit_factor: 1.0,
        file_unit: unit.into(),
        replicates,
        uncertainty: None,
        line: 0,
    }
}

/// [`REPLICATES`] noisy copies of a clean curve: Gaussian noise of σ =
/// [`PAPER_REPLICATE_CV`] × RMS contact force on every point in contact.
pub fn noisy_replicates(
    clean: &crate::curve::Curve,
    producer: &str,
    rng: &mut SplitMix64,
) -> Vec<(u64, Replicate)> {
    let contact: Vec<f64> = clean
        .points
        .iter()
        .filter(|p| p.overlap_m > 0.0)
        .map(|p| p.force_n)
        .collect();
    let rms = (contact.iter().map(|f| f * f).sum::<f64>() / contact.len().max(1) as f64).sqrt();
    let sd = PAPER_REPLICATE_CV * rms;
    (1..=REPLICATES)
        .map(|seed| {
            let mut c = clean.clone();
            c.producer = producer.into();
            for pt in c.points.iter_mut().filter(|p| p.overlap_m > 0.0) {
                pt.force_n += sd * rng.normal();
            }
            (seed, Replicate::Curve(c))
        })
        .collect()
}

/// Builds the twin "measured" data of a plan: every test at every bench
/// condition, `REPLICATES` noisy replicates of the normal-force curve.
fn twin(p: &Plan, rng: &mut SplitMix64, runs: &mut u64) -> Result<MeasuredSet> {
    let sim = PairSimulator::new(p.tests.clone());
    let hidden: Vec<Active> = p.hidden.iter().cloned().collect();
    let mut observations = Vec::new();
    for test in p.tests.keys() {
        for &d in &MAX_OVERLAPS_M {
            let condition = Condition {
                name: "max_overlap_m".into(),
                value: d,
                file_name: "max_overlap_m".into(),
                factor: 1.0,
            };
            let q = Query {
                test,
                condition: Some(&condition),
                quantity: "normal_force",
            };
            let s = sim.simulate(&q, &hidden)?;
            let Replicate::Curve(clean) = &s.replicates[0] else {
                unreachable!("pair normal_force is a curve")
            };
            let replicates = noisy_replicates(clean, "bench-twin", rng);
            observations.push(observation(
                test,
                Some(condition),
                "normal_force",
                "N",
                replicates,
            ));
        }
    }
    *runs += sim.runs();
    Ok(MeasuredSet {
        file: "bench".into(),
        observations,
    })
}

/// Runs the bench: `magnitudes` draws per catalogue effect, two controls, two
/// out-of-catalogue cases, then the engine-truth cases of [`super::bench_engine`]
/// (one per catalogue option and one control, from recorded LIGGGHTS runs). With `out`, each case's data set is written there in
/// the data format and diagnosed from the file (`<out>/<case>/measured.csv`);
/// without, the same data are diagnosed in memory.
pub fn run(
    seed: u64,
    magnitudes: usize,
    out: Option<&Path>,
    opts: &Options,
) -> Result<BenchReport> {
    let t0 = Instant::now();
    let mut rng = SplitMix64::new(seed ^ 0x5EED_0000_0000_0001);
    let catalogue = contact_catalogue();
    let mut results = Vec::new();
    let mut simulations = 0u64;
    for p in plan(seed, magnitudes) {
        let case_dir = CaseDir::new(out, &p.id.replace('#', "_"));
        let set = case_dir.stage(twin(&p, &mut rng, &mut simulations)?)?;
        let sim = PairSimulator::new(p.tests.clone());
        let d = diagnose::diagnose(&set, &sim, &catalogue, &bench_holdout(), opts)?;
        case_dir.keep(&d)?;
        simulations += d.simulations;
        results.push(BenchResult::of(&p.id, p.truth, p.magnitude, &d));
    }
    // Engine-produced truth: recorded LIGGGHTS runs (super::bench_engine).
    let curves = super::bench_engine::load(Path::new(env!("CARGO_MANIFEST_DIR")))?;
    let (engine, n) = super::bench_engine::run_cases(&curves, &mut rng, opts, out)?;
    results.extend(engine);
    simulations += n;
    Ok(summarise(seed, &catalogue, results, simulations, t0))
}

impl BenchResult {
    /// The outcome of a case from its diagnosis.
    pub fn of(id: &str, truth: Truth, magnitude: (String, f64), d: &Diagnosis) -> Self {
        let answer = d.verdict.answer();
        Self {
            id: id.to_string(),
            correct: answer == truth.expected(),
            truth,
            magnitude,
            confidence: d.verdict.weight(),
            confident: d.verdict.confident(),
            answer,
            shrink_pct: d.shrink_pct,
            discrepancy_shrink_pct: d.discrepancy_shrink_pct,
            heldout_rms: d.heldout_rms,
            verdict_line: d.verdict_line.clone(),
            simulations: d.simulations,
            signal: None,
        }
    }
}

/// The confusion matrix (rows: the catalogue, control, out-of-catalogue;
/// columns: the catalogue, no gap, unexplained) and the bench scores.
pub fn summarise(
    seed: u64,
    catalogue: &[Candidate],
    results: Vec<BenchResult>,
    simulations: u64,
    t0: Instant,
) -> BenchReport {
    let names: Vec<String> = catalogue
        .iter()
        .map(|c| c.effect.name().to_string())
        .collect();
    let mut rows = names.clone();
    rows.push("control".into());
    rows.push("out-of-catalogue".into());
    let mut columns = names;
    columns.push("no gap".into());
    columns.push("unexplained".into());
    let mut matrix = vec![vec![0; columns.len()]; rows.len()];
    for r in &results {
        let i = rows
            .iter()
            .position(|x| *x == r.truth.label())
            .expect("row");
        let j = columns.iter().position(|x| *x == r.answer).expect("column");
        matrix[i][j] += 1;
    }
    let effect_cases: Vec<&BenchResult> = results
        .iter()
        .filter(|r| matches!(r.truth, Truth::Effect(_)))
        .collect();
    let right = effect_cases.iter().filter(|r| r.correct).count();
    let visible: Vec<&&BenchResult> = effect_cases
        .iter()
        .filter(|r| r.signal.is_some_and(|s| s.visible))
        .collect();
    let good: Vec<&&BenchResult> = effect_cases.iter().filter(|r| r.correct).collect();
    let mean = |f: fn(&BenchResult) -> f64| {
        good.iter().map(|r| f(r)).sum::<f64>() / good.len().max(1) as f64
    };
    let controls: Vec<&BenchResult> = results
        .iter()
        .filter(|r| r.truth == Truth::Control)
        .collect();
    BenchReport {
        seed,
        right_first: right as f64 / effect_cases.len().max(1) as f64,
        controls_ok: controls.iter().all(|r| r.correct),
        controls_no_gap: [
            controls.iter().filter(|r| r.correct).count(),
            controls.len(),
        ],
        controls_confident_wrong: controls.iter().filter(|r| r.confidently_wrong()).count(),
        out_of_catalogue_ok: results
            .iter()
            .filter(|r| matches!(r.truth, Truth::OutOfCatalogue(_)))
            .all(|r| r.correct),
        confident_wrong: results.iter().filter(|r| r.confidently_wrong()).count(),
        mean_shrink_pct: mean(|r| r.shrink_pct),
        mean_discrepancy_shrink_pct: mean(|r| r.discrepancy_shrink_pct),
        min_discrepancy_shrink_pct: good
            .iter()
            .map(|r| r.discrepancy_shrink_pct)
            .fold(f64::INFINITY, f64::min),
        visible_effect_cases: visible.len(),
        visible_right: visible.iter().filter(|r| r.correct).count(),
        results,
        rows,
        columns,
        matrix,
        simulations,
        wall_time_s: t0.elapsed().as_secs_f64(),
    }
}

impl BenchReport {
    /// Confusion matrix and per-case lines as text.
    pub fn text(&self) -> String {
        let w = self
            .columns
            .iter()
            .map(|c| c.len())
            .max()
            .unwrap_or(8)
            .max(8);
        let rw = self.rows.iter().map(|c| c.len()).max().unwrap_or(8).max(16);
        let mut s = format!(
            "confusion matrix (rows: hidden truth, columns: diagnosed first), seed {}\n",
            self.seed
        );
        s.push_str(&format!("{:rw$}", "", rw = rw));
        for c in &self.columns {
            s.push_str(&format!(" {c:>w$}"));
        }
        s.push('\n');
        for (r, row) in self.rows.iter().zip(&self.matrix) {
            s.push_str(&format!("{r:rw$}"));
            for v in row {
                s.push_str(&format!(" {v:>w$}"));
            }
            s.push('\n');
        }
        s.push_str("\ncase                      magnitude                          answer           ok  held-out RMS z       shrink  discrepancy shrink  oracle gap\n");
        for r in &self.results {
            let oracle = r.signal.map_or("–".into(), |g| {
                format!("{} {:.2}", if g.visible { "yes" } else { "no" }, g.rms_z)
            });
            s.push_str(&format!(
                "{:25} {:34} {:16} {:3} {:>7.2} → {:<8.2} {:>6.1} %  {:>6.1} %            {oracle}\n",
                r.id,
                format!(
                    "{} = {}",
                    r.magnitude.0,
                    crate::report::table::sig(r.magnitude.1, 3)
                ),
                r.answer,
                if r.correct { "yes" } else { "NO" },
                r.heldout_rms[0],
                r.heldout_rms[1],
                r.shrink_pct,
                r.discrepancy_shrink_pct
            ));
        }
        s.push_str(&format!(
            "\nright effect first: {:.0} % ({} effect cases); controls → no gap: {} of {} ({} confident wrong); out-of-catalogue → unexplained: {}; confident wrong answers (Akaike weight ≥ {CONFIDENT_WEIGHT}, no fit at the edge of its range, not disputed by a check quantity, on a clear gap): {} of {}; mean held-out shrink (right answers): {:.1} % (RMS z), {:.1} % (discrepancy above noise), smallest discrepancy shrink {:.1} %\nsimulations: {}; wall time: {:.2} s\n",
            100.0 * self.right_first,
            self.results.iter().filter(|r| matches!(r.truth, Truth::Effect(_))).count(),
            self.controls_no_gap[0],
            self.controls_no_gap[1],
            self.controls_confident_wrong,
            if self.out_of_catalogue_ok { "yes" } else { "NO" },
            self.confident_wrong,
            self.results.iter().filter(|r| !r.correct).count(),
            self.mean_shrink_pct,
            self.mean_discrepancy_shrink_pct,
            self.min_discrepancy_shrink_pct,
            self.simulations,
            self.wall_time_s
        ));
        if self.results.iter().any(|r| r.signal.is_some()) {
            s.push_str(&format!(
                "effect cases whose gap an oracle model sees (the truth's own seeds without the effect): {}, of them right first: {}\n",
                self.visible_effect_cases, self.visible_right
            ));
        }
        s.push_str(&self.replicate_lines());
        s
    }

    /// The goal of issue 8: the right effect first in at least 90 % of the effect
    /// cases, no confident wrong answer on a control, every out-of-catalogue case
    /// "unexplained", and a mean held-out shrink of the gap above noise of at
    /// least 70 % where the right effect is found.
    pub fn goal_met(&self) -> bool {
        self.right_first >= 0.9
            && self.controls_confident_wrong == 0
            && self.out_of_catalogue_ok
            && self.mean_discrepancy_shrink_pct >= 70.0
    }

    /// Per draw of a replicated bench (the `@m…@t…` tail of the case ids): effect
    /// cases right first, controls and out-of-catalogue cases answered right,
    /// confident wrong answers. Empty when the bench has one draw.
    fn replicate_lines(&self) -> String {
        // Per draw: [right, cases] of effect cases, controls and out-of-catalogue
        // cases, and the confident wrong answers.
        let mut draws: BTreeMap<&str, ([[usize; 2]; 3], usize)> = BTreeMap::new();
        for r in &self.results {
            let Some((_, draw)) = r.id.split_once('@') else {
                continue;
            };
            let (counts, confident_wrong) = draws.entry(draw).or_default();
            let kind = match r.truth {
                Truth::Effect(_) => 0,
                Truth::Control => 1,
                Truth::OutOfCatalogue(_) => 2,
            };
            counts[kind][0] += usize::from(r.correct);
            counts[kind][1] += 1;
            *confident_wrong += usize::from(r.confidently_wrong());
        }
        if draws.is_empty() {
            return String::new();
        }
        let mut s = String::from(
            "\ndraw          effect cases right first  controls → no gap  out-of-catalogue → unexplained  confident wrong\n",
        );
        for (draw, ([e, c, o], wrong)) in draws {
            s.push_str(&format!(
                "@{draw:12} {:>6} of {:<17} {:>4} of {:<10} {:>4} of {:<24} {wrong}\n",
                e[0], e[1], c[0], c[1], o[0], o[1]
            ));
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gap::diagnose::Verdict;

    fn explained(confidence: f64, at_edge: &[&str]) -> Verdict {
        Verdict::Explained {
            effects: vec!["moisture".into()],
            confidence,
            at_edge: at_edge.iter().map(|s| s.to_string()).collect(),
            check_level: None,
            clear_gap: true,
        }
    }

    fn result(correct: bool, verdict: Option<Verdict>) -> BenchResult {
        BenchResult {
            id: "x".into(),
            truth: Truth::Control,
            magnitude: ("none".into(), 0.0),
            answer: "moisture".into(),
            correct,
            confidence: verdict.as_ref().and_then(Verdict::weight),
            confident: verdict.is_some_and(|v| v.confident()),
            shrink_pct: 0.0,
            discrepancy_shrink_pct: 0.0,
            heldout_rms: [1.0, 1.0],
            verdict_line: String::new(),
            simulations: 0,
            signal: None,
        }
    }

    #[test]
    fn only_wrong_answers_with_a_weight_of_a_half_or_more_are_confident() {
        assert!(result(false, Some(explained(0.5, &[]))).confidently_wrong());
        assert!(!result(false, Some(explained(0.29, &[]))).confidently_wrong());
        assert!(!result(false, None).confidently_wrong()); // "no gap" / "unexplained"
        assert!(!result(true, Some(explained(0.99, &[]))).confidently_wrong());
    }

    #[test]
    fn a_fit_at_the_edge_of_its_range_is_not_confident() {
        let edge = ["rate_dependence.c = 0.3 (edge of [-0.3, 0.3])"];
        assert!(!result(false, Some(explained(1.0, &edge))).confidently_wrong());
        assert!(!explained(1.0, &edge).confident());
        assert!(explained(1.0, &[]).confident());
    }

    #[test]
    fn an_answer_on_a_marginal_gap_is_not_confident() {
        let marginal = Verdict::Explained {
            effects: vec!["rolling_resistance".into()],
            confidence: 0.99,
            at_edge: Vec::new(),
            check_level: None,
            clear_gap: false,
        };
        assert!(!marginal.confident());
        assert!(!result(false, Some(marginal)).confidently_wrong());
    }

    #[test]
    fn the_shrinks_are_means_over_the_right_effect_cases() {
        // Right: (RMS shrink 60, discrepancy 90) and (80, 70); the wrong one and the
        // control do not count: means 70 and 80, smallest discrepancy 70.
        let case = |truth: Truth, correct: bool, shrink: f64, disc: f64| BenchResult {
            truth,
            answer: "wall_friction".into(),
            shrink_pct: shrink,
            discrepancy_shrink_pct: disc,
            ..result(correct, None)
        };
        let friction = || Truth::Effect("wall_friction".into());
        let results = vec![
            case(friction(), true, 60.0, 90.0),
            case(friction(), true, 80.0, 70.0),
            case(friction(), false, 5.0, 5.0),
            case(Truth::Control, true, 0.0, 0.0),
        ];
        let catalogue = crate::gap::bench_bulk::catalogue();
        let r = summarise(1, &catalogue, results, 0, Instant::now());
        assert!((r.mean_shrink_pct - 70.0).abs() < 1e-12);
        assert!((r.mean_discrepancy_shrink_pct - 80.0).abs() < 1e-12);
        assert!((r.min_discrepancy_shrink_pct - 70.0).abs() < 1e-12);
        assert!(
            r.text()
                .contains("70.0 % (RMS z), 80.0 % (discrepancy above noise)")
        );
    }

    #[test]
    fn the_goal_allows_an_unconfident_false_alarm_on_a_control_but_not_a_confident_one() {
        // Nine of ten effect cases right (90 %, discrepancy shrink 80 %), one
        // out-of-catalogue case "unexplained", two controls: one "no gap", one answered
        // with an effect at a weight `w`.
        let report = |w: f64, disc: f64| {
            let effect = |correct: bool| BenchResult {
                truth: Truth::Effect("wall_friction".into()),
                answer: "wall_friction".into(),
                discrepancy_shrink_pct: disc,
                ..result(correct, None)
            };
            let mut results: Vec<BenchResult> = (0..10).map(|i| effect(i < 9)).collect();
            results.push(BenchResult {
                truth: Truth::OutOfCatalogue("plasticity_shift".into()),
                answer: "unexplained".into(),
                ..result(true, None)
            });
            results.push(BenchResult {
                answer: "no gap".into(),
                ..result(true, None)
            });
            results.push(BenchResult {
                answer: "wall_friction".into(),
                ..result(false, Some(explained(w, &[])))
            });
            summarise(
                1,
                &crate::gap::bench_bulk::catalogue(),
                results,
                0,
                Instant::now(),
            )
        };
        let unsure = report(0.3, 80.0);
        assert_eq!(unsure.controls_no_gap, [1, 2]);
        assert_eq!(unsure.controls_confident_wrong, 0);
        assert!(!unsure.controls_ok && unsure.goal_met());
        assert!(
            unsure
                .text()
                .contains("controls → no gap: 1 of 2 (0 confident wrong)"),
            "{}",
            unsure.text()
        );
        assert!(!report(0.8, 80.0).goal_met());
        assert!(!report(0.3, 69.0).goal_met());
    }

    #[test]
    fn a_replicated_bench_counts_each_draw_on_its_own_line() {
        let case = |id: &str, truth: Truth, correct: bool, w: Option<f64>| BenchResult {
            id: id.into(),
            truth,
            answer: "wall_friction".into(),
            ..result(correct, w.map(|w| explained(w, &[])))
        };
        let friction = || Truth::Effect("wall_friction".into());
        let results = vec![
            case("wall_friction#1@m1@t101", friction(), true, Some(0.9)),
            case("control#1@m1@t101", Truth::Control, false, Some(0.8)),
            case("wall_friction#1@m51@t101", friction(), false, None),
            case("control#1@m51@t101", Truth::Control, true, None),
        ];
        let catalogue = crate::gap::bench_bulk::catalogue();
        let report = summarise(1, &catalogue, results, 0, Instant::now());
        let lines = report.replicate_lines();
        // Per draw: effect cases right of all, controls, out of catalogue, confident wrong.
        let rows: Vec<String> = lines
            .lines()
            .filter(|l| l.starts_with('@'))
            .map(|l| l.split_whitespace().collect::<Vec<_>>().join(" "))
            .collect();
        assert_eq!(
            rows,
            [
                "@m1@t101 1 of 1 0 of 1 0 of 0 1",
                "@m51@t101 0 of 1 1 of 1 0 of 0 0"
            ],
            "{lines}"
        );
        assert!(report.text().contains(&lines));
        let single = summarise(
            1,
            &catalogue,
            vec![case("wall_friction#1", friction(), true, None)],
            0,
            Instant::now(),
        );
        assert_eq!(single.replicate_lines(), "");
    }

    #[test]
    fn effect_cases_an_oracle_sees_are_counted_apart() {
        let case = |correct: bool, visible: Option<bool>| BenchResult {
            truth: Truth::Effect("wall_friction".into()),
            answer: "wall_friction".into(),
            signal: visible.map(|visible| Signal {
                rms_z: if visible { 2.5 } else { 0.7 },
                visible,
            }),
            ..result(correct, None)
        };
        let results = vec![
            case(true, Some(true)),
            case(false, Some(true)),
            case(false, Some(false)),
            case(true, None),
        ];
        let r = summarise(
            1,
            &crate::gap::bench_bulk::catalogue(),
            results,
            0,
            Instant::now(),
        );
        assert_eq!((r.visible_effect_cases, r.visible_right), (2, 1));
        assert_eq!(r.right_first, 0.5);
        let text = r.text();
        assert!(
            text.contains("yes 2.50") && text.contains("no 0.70"),
            "{text}"
        );
        assert!(text.contains("an oracle model sees (the truth's own seeds without the effect): 2, of them right first: 1"), "{text}");
    }
}
