//! The model under diagnosis: a [`Simulator`] maps (test, condition, quantity)
//! plus a set of active effects to per-seed simulated values.
//!
//! Implementations: [`PairSimulator`] (the native two-particle drivers, one case
//! per test) and [`RecordedSimulator`] (simulated values read from a file in the
//! data format, e.g. the paper's own simulation results; no effects). The bulk
//! solver (angle of repose, compression, tillage) plugs in as one more
//! implementation: `simulate` builds the protocol from the test and condition,
//! calls [`crate::gap::effects::Effect::apply_law`] on its contact law for each
//! active effect, runs `seeds()` seeds and returns the per-seed values.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use serde::Deserialize;

use super::effects::{Active, PairPost, Scope};
use super::measured::{self, Condition, MeasuredSet, Replicate};
use crate::case::{Case, Driver};
use crate::curve::Curve;
use crate::error::{CaseError, Error, Result};

/// What to simulate.
#[derive(Debug, Clone, Copy)]
pub struct Query<'a> {
    /// Test name.
    pub test: &'a str,
    /// Control input.
    pub condition: Option<&'a Condition>,
    /// Quantity.
    pub quantity: &'a str,
}

/// Per-seed results, with which active effects applied.
#[derive(Debug, Clone, PartialEq)]
pub struct Simulated {
    /// One value or curve per seed.
    pub replicates: Vec<Replicate>,
    /// For each active effect, whether it changed the model for this query.
    pub applied: Vec<bool>,
}

/// A simulator of the tests of a data set.
pub trait Simulator: Send + Sync {
    /// One-line description.
    fn describe(&self) -> String;
    /// Whether effects can be switched on.
    fn supports_effects(&self) -> bool;
    /// Simulates one query with the active effects.
    fn simulate(&self, q: &Query, effects: &[Active]) -> Result<Simulated>;
    /// For each active effect, whether it would change the model for this query
    /// (without simulating). Default: every effect applies.
    fn applies(&self, _q: &Query, effects: &[Active]) -> Result<Vec<bool>> {
        Ok(vec![true; effects.len()])
    }
    /// Number of simulations run so far.
    fn runs(&self) -> u64;
    /// Whether the simulated errors of different conditions are independent (each
    /// condition on its own random beds, or no seed spread at all). The gap test's
    /// level per quantity sums scores over the conditions and needs it
    /// ([`super::gap_test`]). Default: yes.
    fn independent_conditions(&self) -> bool {
        true
    }
    /// Scopes of the effects it can switch on (the default catalogue when no
    /// catalogue file is given).
    fn scopes(&self) -> Vec<Scope> {
        vec![Scope::Contact]
    }
    /// Keeps finished runs in `dir` and reads them back in later processes
    /// (`--store`); only simulators whose runs are costly keep them.
    fn keep_runs(&mut self, dir: &std::path::Path) -> Result<()> {
        Err(crate::error::Error::Invalid(format!(
            "--store {}: the model ({}) keeps no run store; only bulk models do",
            dir.display(),
            self.describe()
        )))
    }
}

/// A borrowed simulator is a simulator (so a wrapper can share a model's run cache).
impl<S: Simulator + ?Sized> Simulator for &S {
    fn describe(&self) -> String {
        (**self).describe()
    }
    fn supports_effects(&self) -> bool {
        (**self).supports_effects()
    }
    fn simulate(&self, q: &Query, effects: &[Active]) -> Result<Simulated> {
        (**self).simulate(q, effects)
    }
    fn applies(&self, q: &Query, effects: &[Active]) -> Result<Vec<bool>> {
        (**self).applies(q, effects)
    }
    fn runs(&self) -> u64 {
        (**self).runs()
    }
    fn independent_conditions(&self) -> bool {
        (**self).independent_conditions()
    }
    fn scopes(&self) -> Vec<Scope> {
        (**self).scopes()
    }
}

/// The native two-particle simulator: each test is a case.
///
/// Conditions understood: `max_overlap_m` (the positive waypoints of a path are
/// scaled so that the largest equals it), `speed_m_s` (path speed or impact
/// speed). Quantities: `normal_force` (curve), `peak_force` [N] (largest force),
/// `pull_off_force` [N] (largest tensile magnitude, −min F).
pub struct PairSimulator {
    /// Test name → case.
    pub tests: BTreeMap<String, Case>,
    runs: AtomicU64,
}

impl PairSimulator {
    /// A simulator of the given tests.
    pub fn new(tests: BTreeMap<String, Case>) -> Self {
        Self {
            tests,
            runs: AtomicU64::new(0),
        }
    }

    /// The case of a query with its condition and effects applied, and the post-map.
    pub fn build(&self, q: &Query, effects: &[Active]) -> Result<(Case, PairPost, Vec<bool>)> {
        let mut case = self.tests.get(q.test).cloned().ok_or_else(|| {
            Error::Invalid(format!(
                "test `{}` is not in the model (tests: {})",
                q.test,
                self.tests.keys().cloned().collect::<Vec<_>>().join(", ")
            ))
        })?;
        if let Some(c) = q.condition {
            apply_condition(&mut case, c)?;
        }
        let mut post = PairPost::default();
        let mut applied = vec![false; effects.len()];
        for i in super::effects::in_order(effects) {
            applied[i] = effects[i]
                .effect
                .apply_pair(&mut case, &mut post, &effects[i].params);
        }
        Ok((case, post, applied))
    }
}

pub(crate) fn apply_condition(case: &mut Case, c: &Condition) -> Result<()> {
    let bad = |m: &str| Error::Invalid(format!("condition `{}`: {m}", c.file_name));
    match (c.name.as_str(), &mut case.driver) {
        ("max_overlap_m", Driver::Path(p)) => {
            let max = p.waypoints_m.iter().cloned().fold(f64::MIN, f64::max);
            if c.value.is_nan() || c.value <= 0.0 {
                return Err(bad("must be > 0"));
            }
            for w in p.waypoints_m.iter_mut().filter(|w| **w > 0.0) {
                *w *= c.value / max;
            }
        }
        ("speed_m_s", Driver::Path(p)) if c.value > 0.0 => p.speed_m_s = c.value,
        ("speed_m_s", Driver::Impact(i)) if c.value > 0.0 => i.normal_speed_m_s = c.value,
        _ => {
            return Err(bad(
                "the pair simulator understands max_overlap_m (path) and speed_m_s > 0",
            ));
        }
    }
    Ok(())
}

/// The curve of a pair run with the post-map applied.
pub fn pair_curve(case: &Case, post: &PairPost) -> Curve {
    let mut c = Curve::from_run(&crate::pair::run(case));
    if post.force_offset_n != 0.0 {
        for p in c.points.iter_mut().filter(|p| p.overlap_m > 0.0) {
            p.force_n += post.force_offset_n;
        }
    }
    c
}

impl Simulator for PairSimulator {
    fn describe(&self) -> String {
        format!(
            "native two-particle drivers, tests: {}",
            self.tests
                .iter()
                .map(|(t, c)| format!("{t} = {}", c.name))
                .collect::<Vec<_>>()
                .join(", ")
        )
    }
    fn supports_effects(&self) -> bool {
        true
    }
    fn simulate(&self, q: &Query, effects: &[Active]) -> Result<Simulated> {
        let (case, post, applied) = self.build(q, effects)?;
        self.runs.fetch_add(1, Ordering::Relaxed);
        let curve = pair_curve(&case, &post);
        let forces = curve.points.iter().map(|p| p.force_n);
        let r = match q.quantity {
            "normal_force" => Replicate::Curve(curve),
            "peak_force" => Replicate::Scalar(forces.fold(f64::MIN, f64::max)),
            "pull_off_force" => Replicate::Scalar((-forces.fold(f64::MAX, f64::min)).max(0.0)),
            other => {
                return Err(Error::Invalid(format!(
                    "quantity `{other}`: the pair simulator gives normal_force (curve), peak_force, pull_off_force"
                )));
            }
        };
        Ok(Simulated {
            replicates: vec![r],
            applied,
        })
    }
    fn applies(&self, q: &Query, effects: &[Active]) -> Result<Vec<bool>> {
        Ok(self.build(q, effects)?.2)
    }
    fn runs(&self) -> u64 {
        self.runs.load(Ordering::Relaxed)
    }
}

/// Simulated values read from a data file (same format as measured data).
pub struct RecordedSimulator {
    /// The recorded set.
    pub set: MeasuredSet,
}

impl Simulator for RecordedSimulator {
    fn describe(&self) -> String {
        format!("recorded simulation results `{}`", self.set.file.display())
    }
    fn supports_effects(&self) -> bool {
        false
    }
    fn simulate(&self, q: &Query, effects: &[Active]) -> Result<Simulated> {
        if !effects.is_empty() {
            return Err(Error::Invalid(
                "a recorded model cannot switch effects on".into(),
            ));
        }
        let same = |a: Option<&Condition>, b: Option<&Condition>| match (a, b) {
            (None, None) => true,
            (Some(a), Some(b)) => {
                a.name == b.name && (a.value - b.value).abs() <= 1e-9 * a.value.abs().max(1e-300)
            }
            _ => false,
        };
        let o = self
            .set
            .observations
            .iter()
            .find(|o| {
                o.test == q.test
                    && o.quantity == q.quantity
                    && same(o.condition.as_ref(), q.condition)
            })
            .ok_or_else(|| {
                Error::Invalid(format!(
                    "{}: no recorded simulation of {}/{} at this condition",
                    self.set.file.display(),
                    q.test,
                    q.quantity
                ))
            })?;
        Ok(Simulated {
            replicates: o.replicates.iter().map(|(_, r)| r.clone()).collect(),
            applied: Vec::new(),
        })
    }
    fn runs(&self) -> u64 {
        0
    }
}

/// A loaded model.
pub struct Model {
    /// Name.
    pub name: String,
    /// File.
    pub file: PathBuf,
    /// The simulator.
    pub simulator: Box<dyn Simulator>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawModel {
    model: RawModelHead,
    #[serde(default)]
    tests: BTreeMap<String, RawTest>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawModelHead {
    name: String,
    simulator: String,
    recorded: Option<String>,
    scale: Option<f64>,
    seeds: Option<u64>,
    first_seed: Option<u64>,
    beds: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTest {
    case: Option<String>,
    protocol: Option<String>,
    config: Option<String>,
    scale: Option<f64>,
}

/// Reads a model file:
///
/// ```toml
/// [model]
/// name = "thakur"
/// simulator = "pair"          # or "recorded" (with recorded = "simulated.csv"), or "bulk"
/// [tests.pp]
/// case = "cases/pp_thakur.toml"   # relative to this file
/// ```
///
/// A bulk model (`simulator = "bulk"`, [`super::bulk::BulkSimulator`]) has
/// `scale` (geometry scale in (0, 1]), `seeds` (replicates per query, default 2),
/// `first_seed` (default 1) and `beds = "shared" | "per-condition"` (default
/// shared: one bed per seed at every condition; per-condition: a new bed at each,
/// [`super::bulk::BulkSimulator::with_beds_per_condition`]) in `[model]`, and per
/// test `protocol = "repose" | "compression" | "tillage"`, `config = "…toml"` and
/// an optional `scale`.
pub fn load(path: &Path) -> Result<Model> {
    let text = crate::case::read_text(path)?;
    let raw: RawModel = crate::case::parse_toml(&text, path)?;
    let base = path.parent().unwrap_or(Path::new("."));
    let field = |f: &str, m: String, allowed: &str| CaseError::Field {
        file: path.to_path_buf(),
        line: crate::case::line_of(&text, f),
        field: f.to_string(),
        message: m,
        allowed: allowed.to_string(),
    };
    let simulator: Box<dyn Simulator> = match raw.model.simulator.as_str() {
        "pair" => {
            if raw.tests.is_empty() {
                return Err(field(
                    "model.simulator",
                    "no [tests.NAME] tables".into(),
                    "at least one test with case = \"…\"",
                )
                .into());
            }
            let mut tests = BTreeMap::new();
            for (name, t) in raw.tests {
                let case = t.case.ok_or_else(|| {
                    field(
                        &format!("tests.{name}"),
                        "no `case`".into(),
                        "case = \"…toml\" (a two-particle case)",
                    )
                })?;
                tests.insert(name, crate::case::load(&base.join(case))?);
            }
            Box::new(PairSimulator::new(tests))
        }
        "bulk" => Box::new(bulk_simulator(&raw.model, raw.tests, base, &field)?),
        "recorded" => {
            let r = raw.model.recorded.ok_or_else(|| {
                field(
                    "model.recorded",
                    "missing".into(),
                    "a data file of simulated values",
                )
            })?;
            Box::new(RecordedSimulator {
                set: measured::load(&base.join(r))?,
            })
        }
        other => {
            return Err(field(
                "model.simulator",
                format!("unknown simulator \"{other}\""),
                "pair | recorded | bulk",
            )
            .into());
        }
    };
    Ok(Model {
        name: raw.model.name,
        file: path.to_path_buf(),
        simulator,
    })
}

fn bulk_simulator(
    head: &RawModelHead,
    raw: BTreeMap<String, RawTest>,
    base: &Path,
    field: &dyn Fn(&str, String, &str) -> CaseError,
) -> Result<super::bulk::BulkSimulator> {
    use super::bulk::{BulkSimulator, BulkTest, Protocol};
    let scale_ok = |f: &str, s: f64| {
        if s > 0.0 && s <= 1.0 {
            Ok(s)
        } else {
            Err(field(f, format!("{s} is outside (0, 1]"), "0 < scale <= 1"))
        }
    };
    if raw.is_empty() {
        return Err(field(
            "model.simulator",
            "no [tests.NAME] tables".into(),
            "at least one test with protocol and config",
        )
        .into());
    }
    let mut tests = BTreeMap::new();
    for (name, t) in raw {
        let f = |k: &str| format!("tests.{name}.{k}");
        let config = t.config.as_ref().ok_or_else(|| {
            field(
                &f("config"),
                "missing".into(),
                "a bulk or tillage configuration file",
            )
        })?;
        let path = base.join(config);
        let protocol = match t.protocol.as_deref() {
            Some("repose") => Protocol::Repose(crate::protocol::config::load_repose(&path)?),
            Some("compression") => {
                Protocol::Compression(crate::protocol::config::load_compression(&path)?)
            }
            Some("tillage") => Protocol::Tillage(Box::new(crate::tillage::config::load(&path)?)),
            other => {
                return Err(field(
                    &f("protocol"),
                    format!("{other:?} is not a bulk protocol"),
                    "repose | compression | tillage",
                )
                .into());
            }
        };
        let scale = match t.scale.or(head.scale) {
            Some(s) => scale_ok(&f("scale"), s)?,
            None => {
                return Err(field(
                    &f("scale"),
                    "missing (here or in [model])".into(),
                    "0 < scale <= 1",
                )
                .into());
            }
        };
        tests.insert(name, BulkTest { protocol, scale });
    }
    let n = head.seeds.unwrap_or(2);
    if n == 0 {
        return Err(field("model.seeds", "0".into(), ">= 1").into());
    }
    let first = head.first_seed.unwrap_or(1);
    let sim = BulkSimulator::new(tests, (first..first + n).collect());
    match head.beds.as_deref() {
        None | Some("shared") => Ok(sim),
        Some("per-condition") => Ok(sim.with_beds_per_condition()),
        Some(other) => Err(field(
            "model.beds",
            format!("\"{other}\" is not a bed policy"),
            "shared | per-condition",
        )
        .into()),
    }
}
