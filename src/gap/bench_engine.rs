//! Engine-produced truth for the contact bench (issue 8: "where an engine can
//! produce the truth, use it for some cases, so the truth is not the diagnosing
//! code").
//!
//! The "measured" curves of these cases are real LIGGGHTS 3.8.0 runs of the
//! bench tests' LIGGGHTS twins (`fixtures/gap/contact/cases/gap_{pp,wall,
//! sticky}_liggghts.toml`: `edinburgh`, linear-k1 damping) at the bench's peak
//! overlaps, recorded under [`REFERENCE_DIR`] with a manifest
//! (`xcheck gap record-engine-truth`). LIGGGHTS differs from the bench model
//! (thakur variant) by the five variant options of docs/variants.md at once; the
//! five catalogue effects, applied as LIGGGHTS has them ([`liggghts_options`]),
//! turn the model into the engine's law. A case hides one option X: its model
//! has the other four switched on as a fixed baseline ([`WithBaseline`]), so
//! the only difference left between model and engine is X, which the diagnosis
//! must name. The control has all five: the answer must be "no gap". Which
//! option is hidden is known from the engine's source (docs/variants.md), not
//! from the diagnosing code. Noise as for the native twins: σ = 0.812 % × RMS
//! force per point, three replicates.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::bench::{
    BenchResult, MAX_OVERLAPS_M, Truth, bench_holdout, bench_tests, contact_catalogue,
    noisy_replicates, observation, shipped_case,
};
use super::diagnose::{self, Options};
use super::effects::{Active, Candidate, by_name};
use super::measured::{Condition, MeasuredSet};
use super::model::{PairSimulator, Query, Simulated, Simulator, apply_condition};
use super::rng::SplitMix64;
use crate::case::Case;
use crate::curve::Curve;
use crate::engine::EngineKind;
use crate::error::{Error, Result};

/// Folder of the recorded engine truth, relative to the repository root.
pub const REFERENCE_DIR: &str = "reference/liggghts-3.8.0/gap";

/// Manifest file of the recorded engine truth.
pub const MANIFEST: &str = "manifest.json";

/// The LIGGGHTS twins of the bench tests (test name → case).
pub fn twins() -> BTreeMap<String, Case> {
    BTreeMap::from([
        (
            "pp".to_string(),
            shipped_case(
                "gap_pp_liggghts.toml",
                include_str!("../../fixtures/gap/contact/cases/gap_pp_liggghts.toml"),
            ),
        ),
        (
            "wall".to_string(),
            shipped_case(
                "gap_wall_liggghts.toml",
                include_str!("../../fixtures/gap/contact/cases/gap_wall_liggghts.toml"),
            ),
        ),
        (
            "sticky".to_string(),
            shipped_case(
                "gap_sticky_liggghts.toml",
                include_str!("../../fixtures/gap/contact/cases/gap_sticky_liggghts.toml"),
            ),
        ),
    ])
}

/// The bench condition of a peak overlap [m].
pub fn overlap_condition(d: f64) -> Condition {
    Condition {
        name: "max_overlap_m".into(),
        value: d,
        file_name: "max_overlap_m".into(),
        factor: 1.0,
    }
}

/// The normal-force curve of `test` at peak overlap `d` [m] from a pair simulator
/// with `effects` on.
pub fn native_curve(sim: &PairSimulator, test: &str, d: f64, effects: &[Active]) -> Result<Curve> {
    let c = overlap_condition(d);
    let q = Query {
        test,
        condition: Some(&c),
        quantity: "normal_force",
    };
    match sim.simulate(&q, effects)?.replicates.into_iter().next() {
        Some(super::measured::Replicate::Curve(c)) => Ok(c),
        _ => Err(Error::Invalid(format!(
            "{test}: the pair simulator gave no curve"
        ))),
    }
}

/// File stem of a recorded curve: `<test>_<peak overlap in µm>um`.
pub fn stem(test: &str, d: f64) -> String {
    format!("{test}_{:.0}um", d * 1e6)
}

/// One recorded run (provenance).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Entry {
    /// Bench test.
    pub test: String,
    /// Peak overlap [m].
    pub max_overlap_m: f64,
    /// Twin case file.
    pub case_file: String,
    /// sha256 of the twin case file.
    pub case_sha256: String,
    /// sha256 of the deck.
    pub deck_sha256: String,
    /// Command run.
    pub command: String,
    /// Points in the curve.
    pub points: usize,
}

/// Manifest of the recorded engine truth.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Engine version string as printed by the engine.
    pub engine_version: String,
    /// Harness version.
    pub harness_version: String,
    /// UTC date of the recording.
    pub date: String,
    /// Stem → entry.
    pub runs: BTreeMap<String, Entry>,
}

/// Runs LIGGGHTS on every twin at every bench overlap and writes the curves and
/// the manifest to `<root>/`[`REFERENCE_DIR`]; the folder is replaced only when
/// every run succeeded (staged next to it, then renamed).
pub fn record(root: &Path) -> Result<PathBuf> {
    let kind = EngineKind::Liggghts;
    let exe = crate::engine::process::find_engine(kind)?;
    let engine_version = crate::engine::process::version(kind, &exe)?;
    let dest = root.join(REFERENCE_DIR);
    let parent = dest.parent().expect("REFERENCE_DIR has a parent");
    crate::io::ensure_dir(parent)?;
    let staging = parent.join(format!(".staging-gap-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&staging);
    let mut runs = BTreeMap::new();
    for (test, twin) in twins() {
        for &d in &MAX_OVERLAPS_M {
            let mut case = twin.clone();
            apply_condition(&mut case, &overlap_condition(d))?;
            let s = stem(&test, d);
            case.name = format!("gap_truth_{s}");
            let run = crate::engine::run_case(kind, &case, &staging.join("work"))?;
            let curve = &run.output.curve;
            crate::io::write_atomic(&staging.join(format!("{s}.csv")), curve.to_csv().as_bytes())?;
            runs.insert(
                s,
                Entry {
                    test: test.clone(),
                    max_overlap_m: d,
                    case_file: twin.file.display().to_string(),
                    case_sha256: twin.sha256.clone(),
                    deck_sha256: run.deck.sha256(),
                    command: run.deck.command(),
                    points: curve.points.len(),
                },
            );
        }
    }
    let manifest = Manifest {
        engine_version,
        harness_version: crate::engine::HARNESS_VERSION.into(),
        date: crate::engine::reference::utc_now(),
        runs,
    };
    let json =
        serde_json::to_string_pretty(&manifest).map_err(|e| Error::Invalid(e.to_string()))? + "\n";
    crate::io::write_atomic(&staging.join(MANIFEST), json.as_bytes())?;
    let _ = std::fs::remove_dir_all(staging.join("work"));
    // The bulk bench's record lives inside this folder (`bench_bulk_engine`): kept.
    let bulk = dest.join(super::bench_bulk_engine::SUBDIR);
    if bulk.is_dir() {
        std::fs::rename(&bulk, staging.join(super::bench_bulk_engine::SUBDIR)).map_err(|e| {
            Error::Output {
                path: bulk.clone(),
                message: e.to_string(),
            }
        })?;
    }
    crate::io::replace_dir(&staging, &dest)?;
    Ok(dest)
}

/// Reads a recorded-truth manifest; a missing file names the `record` command
/// that writes it.
pub(crate) fn read_manifest<T: serde::de::DeserializeOwned>(
    path: &Path,
    record: &str,
) -> Result<T> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        Error::Invalid(format!(
            "{}: {e} (record it with `{record}`, needs LIGGGHTS)",
            path.display()
        ))
    })?;
    serde_json::from_str(&text).map_err(|e| Error::Invalid(format!("{}: {e}", path.display())))
}

/// The recorded engine curves (stem → curve), checked against the manifest: every
/// twin and overlap is present and the twin files are unchanged since recording.
pub fn load(root: &Path) -> Result<BTreeMap<String, Curve>> {
    let dir = root.join(REFERENCE_DIR);
    let mpath = dir.join(MANIFEST);
    let m: Manifest = read_manifest(&mpath, "xcheck gap record-engine-truth")?;
    let mut out = BTreeMap::new();
    for (test, twin) in twins() {
        for &d in &MAX_OVERLAPS_M {
            let s = stem(&test, d);
            let e = m
                .runs
                .get(&s)
                .ok_or_else(|| Error::Invalid(format!("{}: no run `{s}`", mpath.display())))?;
            if e.case_sha256 != twin.sha256 {
                return Err(Error::Invalid(format!(
                    "{}: run `{s}` was recorded from another version of {} (re-record)",
                    mpath.display(),
                    twin.file.display()
                )));
            }
            let curve = Curve::read(&dir.join(format!("{s}.csv")), "liggghts-3.8.0")?;
            out.insert(s, curve);
        }
    }
    Ok(out)
}

/// The five variant options as LIGGGHTS 3.8.0 `edinburgh` has them
/// (docs/variants.md; `normal_model_edinburgh.h`): geometric contact radius,
/// no Δγ adhesion at walls (fraction 0), f0 added after the branch choice,
/// linear-k1 damping, pull-off cap ½k2δpⁿ.
pub fn liggghts_options() -> Vec<Active> {
    [
        ("contact_radius", vec![]),
        ("wall_adhesion", vec![0.0]),
        ("f0_additive", vec![]),
        ("damping_form", vec![]),
        ("pull_off_cap", vec![]),
    ]
    .into_iter()
    .map(|(n, params)| Active {
        effect: by_name(n).expect("registered effect"),
        params,
    })
    .collect()
}

/// A simulator whose model always carries `baseline` effects before the
/// candidate's and adds a fixed `offset` to chosen scalar observations: the model
/// of an engine-truth case. Contact bench: the engine's law minus one option
/// (`baseline` effects, no offsets). Bulk bench (`bench_bulk_engine`): the native
/// model shifted by the engine-minus-native difference of a control run per
/// observation (no baseline effects), the correction an engine's systematic
/// difference needs when no effect can represent it.
pub struct WithBaseline<S = PairSimulator> {
    /// The native model.
    pub inner: S,
    /// Effects always on.
    pub baseline: Vec<Active>,
    /// Added to every scalar replicate of an observation, by [`offset_key`]
    /// (SI, the quantity's unit).
    pub offsets: BTreeMap<String, f64>,
}

/// The key of an observation in [`WithBaseline::offsets`]: test, condition (SI
/// name and value) and quantity.
pub fn offset_key(test: &str, condition: Option<&Condition>, quantity: &str) -> String {
    match condition {
        Some(c) => format!("{test}|{}={:e}|{quantity}", c.name, c.value),
        None => format!("{test}||{quantity}"),
    }
}

impl<S> WithBaseline<S> {
    /// The model with `baseline` effects always on and no offsets.
    pub fn effects(inner: S, baseline: Vec<Active>) -> Self {
        Self {
            inner,
            baseline,
            offsets: BTreeMap::new(),
        }
    }

    fn all(&self, effects: &[Active]) -> Vec<Active> {
        self.baseline.iter().chain(effects).cloned().collect()
    }
}

impl<S: Simulator> Simulator for WithBaseline<S> {
    fn describe(&self) -> String {
        let names: Vec<&str> = self.baseline.iter().map(|a| a.effect.name()).collect();
        let mut d = self.inner.describe();
        if !names.is_empty() {
            d += &format!(" with {} always on", names.join(", "));
        }
        if !self.offsets.is_empty() {
            d += &format!(
                ", shifted by an engine-minus-native control offset on {} observations",
                self.offsets.len()
            );
        }
        d
    }
    fn supports_effects(&self) -> bool {
        true
    }
    fn simulate(&self, q: &Query, effects: &[Active]) -> Result<Simulated> {
        let mut s = self.inner.simulate(q, &self.all(effects))?;
        s.applied.drain(..self.baseline.len());
        if let Some(dx) = self
            .offsets
            .get(&offset_key(q.test, q.condition, q.quantity))
        {
            for r in &mut s.replicates {
                match r {
                    super::measured::Replicate::Scalar(v) => *v += dx,
                    super::measured::Replicate::Curve(_) => {
                        return Err(Error::Invalid(format!(
                            "{}/{}: an offset applies to scalar observations, not curves",
                            q.test, q.quantity
                        )));
                    }
                }
            }
        }
        Ok(s)
    }
    fn applies(&self, q: &Query, effects: &[Active]) -> Result<Vec<bool>> {
        let mut a = self.inner.applies(q, &self.all(effects))?;
        a.drain(..self.baseline.len());
        Ok(a)
    }
    fn runs(&self) -> u64 {
        self.inner.runs()
    }
    fn independent_conditions(&self) -> bool {
        self.inner.independent_conditions()
    }
    fn scopes(&self) -> Vec<super::effects::Scope> {
        self.inner.scopes()
    }
}

/// The "measured" set of the engine cases: every recorded curve with noisy
/// replicates as the native twins have them ([`noisy_replicates`]).
pub fn measured(curves: &BTreeMap<String, Curve>, rng: &mut SplitMix64) -> MeasuredSet {
    let mut observations = Vec::new();
    for test in twins().keys() {
        for &d in &MAX_OVERLAPS_M {
            let clean = &curves[&stem(test, d)];
            let replicates = noisy_replicates(clean, "liggghts-3.8.0", rng);
            observations.push(observation(
                test,
                Some(overlap_condition(d)),
                "normal_force",
                "N",
                replicates,
            ));
        }
    }
    MeasuredSet {
        file: REFERENCE_DIR.into(),
        observations,
    }
}

/// The magnitude shown for a hidden option: the twin parameter that sets the
/// size of its signature (as the native bench draws them).
fn magnitude(option: &str) -> (String, f64) {
    let t = bench_tests();
    let eepa = |name: &str| match t[name].law.normal {
        crate::contact::NormalLaw::Eepa(e) => e,
        _ => unreachable!("bench tests are EEPA"),
    };
    let g = |name: &str| match eepa(name).adhesion {
        crate::contact::normal::Adhesion::SurfaceEnergy(g) => g,
        _ => 0.0,
    };
    match option {
        "contact_radius" => ("surface_energy_j_m2".into(), g("pp")),
        "wall_adhesion" => ("fraction".into(), 0.0),
        "f0_additive" => ("f0_n".into(), eepa("pp").f0_n),
        "damping_form" => ("restitution".into(), t["pp"].law.damping.restitution),
        "pull_off_cap" => ("surface_energy_j_m2".into(), g("sticky")),
        _ => ("switch".into(), 1.0),
    }
}

/// Diagnoses the engine-truth cases: one per catalogue option hidden, and one
/// control (every option on). `curves` from [`load`].
pub fn run_cases(
    curves: &BTreeMap<String, Curve>,
    rng: &mut SplitMix64,
    opts: &Options,
    out: Option<&Path>,
) -> Result<(Vec<BenchResult>, u64)> {
    let catalogue: Vec<Candidate> = contact_catalogue();
    let options = liggghts_options();
    let mut results = Vec::new();
    let mut simulations = 0;
    let hidden: Vec<Option<&str>> = options
        .iter()
        .map(|a| Some(a.effect.name()))
        .chain([None])
        .collect();
    for x in hidden {
        let id = format!("{}@liggghts", x.unwrap_or("control"));
        let case_dir = super::bench::CaseDir::new(out, &id.replace('@', "_"));
        let set = case_dir.stage(measured(curves, rng))?;
        let sim = WithBaseline::effects(
            PairSimulator::new(bench_tests()),
            options
                .iter()
                .filter(|a| Some(a.effect.name()) != x)
                .cloned()
                .collect(),
        );
        let d = diagnose::diagnose(&set, &sim, &catalogue, &bench_holdout(), opts)?;
        case_dir.keep(&d)?;
        simulations += d.simulations;
        let (truth, mag) = match x {
            Some(n) => (Truth::Effect(n.into()), magnitude(n)),
            None => (Truth::Control, ("none".into(), 0.0)),
        };
        results.push(BenchResult::of(&id, truth, mag, &d));
    }
    Ok((results, simulations))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An offset shifts every scalar replicate of its observation by exactly its
    /// value and leaves the others alone; on a curve it is an error.
    #[test]
    fn offsets_shift_only_their_scalar_observation() {
        let c = overlap_condition(7e-5);
        let q = |quantity| Query {
            test: "pp",
            condition: Some(&c),
            quantity,
        };
        let plain = PairSimulator::new(bench_tests());
        let mut sim = WithBaseline::effects(PairSimulator::new(bench_tests()), vec![]);
        sim.offsets
            .insert(offset_key("pp", Some(&c), "peak_force"), 0.25);
        sim.offsets
            .insert(offset_key("pp", Some(&c), "normal_force"), 1.0);
        let scalar = |s: Simulated| match &s.replicates[0] {
            super::super::measured::Replicate::Scalar(v) => *v,
            _ => panic!("scalar"),
        };
        let a = scalar(plain.simulate(&q("peak_force"), &[]).unwrap());
        let b = scalar(sim.simulate(&q("peak_force"), &[]).unwrap());
        assert_eq!(b, a + 0.25);
        let a = scalar(plain.simulate(&q("pull_off_force"), &[]).unwrap());
        let b = scalar(sim.simulate(&q("pull_off_force"), &[]).unwrap());
        assert_eq!(a, b);
        let e = sim
            .simulate(&q("normal_force"), &[])
            .unwrap_err()
            .to_string();
        assert!(e.contains("not curves"), "{e}");
    }

    /// The five options as LIGGGHTS has them turn every bench test into its
    /// LIGGGHTS twin (native liggghts variant), to round-off, at every overlap.
    #[test]
    fn the_liggghts_options_turn_the_model_into_the_twin() {
        let model = PairSimulator::new(bench_tests());
        let twin = PairSimulator::new(twins());
        let opts = liggghts_options();
        for test in twins().keys() {
            for &d in &MAX_OVERLAPS_M {
                let a = native_curve(&model, test, d, &opts).unwrap();
                let b = native_curve(&twin, test, d, &[]).unwrap();
                assert_eq!(a.points.len(), b.points.len(), "{test} {d}");
                let scale = b.points.iter().map(|p| p.force_n.abs()).fold(0.0, f64::max);
                for (p, r) in a.points.iter().zip(&b.points) {
                    assert!(
                        (p.force_n - r.force_n).abs() <= 1e-9 * scale,
                        "{test} {d}: {} vs {} at δ = {}",
                        p.force_n,
                        r.force_n,
                        r.overlap_m
                    );
                }
            }
        }
    }
}
