//! Which unmodelled effect, and how far the gap shrinks.
//!
//! 1. Baseline: every observation simulated with the model as it is, standardised
//!    ([`residuals::standardise`]); "no gap" when the RMS of z over all
//!    observations is at most τ = [`GAP_THRESHOLD`].
//! 2. For each candidate effect and each hold-out fold: parameters fitted on the
//!    training observations by direct search (a grid, then Nelder–Mead from the
//!    best grid point, `doe::desirability::nelder_mead_max`, in coordinates scaled
//!    to [0, 1]) minimising the training −2 ln L (below); scored on the held-out ones.
//! 3. Ranking by the penalised held-out Gaussian −2 ln L,
//!    A = Σ_held-out (z² + ln(σ²/u_meas²)) + 2k (the Akaike penalty, Akaike 1974,
//!    IEEE TAC 19:716, one term per observation; the ln term charges a candidate
//!    whose own seed spread, not its mean, makes z small),
//!    with Akaike weights w_i = exp(−ΔA_i/2)/Σ exp(−ΔA_j/2) over the candidates and
//!    "no effect" (Burnham & Anderson 2002, *Model Selection and Multimodel
//!    Inference* §2.9) as "how sure".
//! 4. Forward selection: the best effect is kept if it lowers A and removes at
//!    least 20 % of the held-out discrepancy above noise ([`discrepancy_shrink`]);
//!    the remaining candidates are tried on top of
//!    it, until the held-out RMS is at most τ or nothing helps.
//! 5. Verdict: "no gap"; "explained by …" when the selected effects bring the
//!    held-out RMS to at most τ; otherwise "no candidate explains the gap".

use std::time::Instant;

use serde::Serialize;

use super::GAP_THRESHOLD;
use super::effects::{Active, Candidate};
use super::gap_test::{GapScore, GapTest, Groups};
use super::measured::{MeasuredSet, condition_to_si};
use super::model::{Query, Simulator};
use super::residuals::{self, ObsResidual, Trend};
use crate::error::{Error, Result};

/// How observations are held out.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum Holdout {
    /// No hold-out: scored on the training data (reported as such).
    None,
    /// Hold out the observations at these values of a condition (SI).
    Condition {
        /// SI condition name.
        name: String,
        /// SI values.
        values: Vec<f64>,
    },
    /// Hold out whole tests.
    Tests(Vec<String>),
    /// Leave one test out, in turn.
    LeaveOneTestOut,
    /// Leave one value of a condition out, in turn.
    LeaveOneConditionOut(String),
}

impl Holdout {
    /// Parses `none`, `test=A,B`, `loo=test`, `loo=<condition>` or
    /// `<condition>=v1,v2` (condition names in file units, e.g. `speed_kmh=14`,
    /// converted to SI once here).
    pub fn parse(spec: &str) -> Result<Self> {
        let bad = |m: &str| {
            Error::Invalid(format!(
                "--holdout `{spec}`: {m} (forms: none | test=A,B | loo=test | loo=<condition> | <condition>=v1,v2)"
            ))
        };
        if spec == "none" {
            return Ok(Holdout::None);
        }
        let (k, v) = spec.split_once('=').ok_or_else(|| bad("no `=`"))?;
        let (k, v) = (k.trim(), v.trim());
        if v.is_empty() {
            return Err(bad("empty value"));
        }
        Ok(match k {
            "test" => Holdout::Tests(v.split(',').map(|s| s.trim().to_string()).collect()),
            "loo" if v == "test" => Holdout::LeaveOneTestOut,
            "loo" => Holdout::LeaveOneConditionOut(condition_to_si(v).0),
            _ => {
                let (name, f) = condition_to_si(k);
                let values = v
                    .split(',')
                    .map(|s| {
                        s.trim()
                            .parse::<f64>()
                            .map(|x| x * f)
                            .map_err(|_| bad(&format!("`{s}` is not a number")))
                    })
                    .collect::<Result<Vec<_>>>()?;
                Holdout::Condition { name, values }
            }
        })
    }

    /// The held-out observation indices of each fold.
    pub fn folds(&self, set: &MeasuredSet) -> Result<Vec<Vec<usize>>> {
        let n = set.observations.len();
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-300);
        let folds: Vec<Vec<usize>> = match self {
            Holdout::None => vec![(0..n).collect()],
            Holdout::Condition { name, values } => vec![
                (0..n)
                    .filter(|&i| {
                        set.observations[i].condition.as_ref().is_some_and(|c| {
                            &c.name == name && values.iter().any(|&v| close(v, c.value))
                        })
                    })
                    .collect(),
            ],
            Holdout::Tests(t) => {
                for name in t {
                    if !set.observations.iter().any(|o| &o.test == name) {
                        return Err(Error::Invalid(format!(
                            "--holdout: no observation of test `{name}`"
                        )));
                    }
                }
                vec![
                    (0..n)
                        .filter(|&i| t.contains(&set.observations[i].test))
                        .collect(),
                ]
            }
            Holdout::LeaveOneTestOut => {
                let mut tests: Vec<&str> = Vec::new();
                for o in &set.observations {
                    if !tests.contains(&o.test.as_str()) {
                        tests.push(&o.test);
                    }
                }
                tests
                    .iter()
                    .map(|t| (0..n).filter(|&i| set.observations[i].test == *t).collect())
                    .collect()
            }
            Holdout::LeaveOneConditionOut(name) => {
                let mut vals: Vec<f64> = Vec::new();
                for c in set.observations.iter().filter_map(|o| o.condition.as_ref()) {
                    if &c.name == name && !vals.iter().any(|&v| close(v, c.value)) {
                        vals.push(c.value);
                    }
                }
                vals.iter()
                    .map(|&v| {
                        (0..n)
                            .filter(|&i| {
                                set.observations[i]
                                    .condition
                                    .as_ref()
                                    .is_some_and(|c| &c.name == name && close(c.value, v))
                            })
                            .collect()
                    })
                    .collect()
            }
        };
        if folds.is_empty() || folds.iter().any(|f| f.is_empty()) {
            return Err(Error::Invalid(format!(
                "--holdout {self:?}: holds out no observation"
            )));
        }
        if *self != Holdout::None && folds.iter().any(|f| f.len() == n) {
            return Err(Error::Invalid(format!(
                "--holdout {self:?}: holds out every observation (nothing to train on)"
            )));
        }
        Ok(folds)
    }
}

/// Options of a diagnosis.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Options {
    /// τ: RMS of z at or below which there is no gap.
    pub threshold: f64,
    /// Largest number of effects combined by forward selection.
    pub max_effects: usize,
    /// Least relative shrink of the held-out discrepancy above noise,
    /// 1 − δ_after/δ_before with δ = √max(0, RMS² − 1), for an effect to be kept.
    pub min_shrink: f64,
    /// Nelder–Mead iterations per fit (0: the grid only).
    pub iterations: usize,
    /// With the grid only: the leading fitted candidate of each stage takes one
    /// parabolic step from its grid's best point ([`parabolic_step`]), kept if it
    /// lowers the training −2 ln L, and the stage is ranked again (one more run
    /// set per stage; a bulk fit then lands between grid levels).
    pub refine: bool,
    /// Training gate: with `Some(α)`, a fitted candidate may be selected only if
    /// its fit lowers the training −2 ln L by at least χ²_{k,1−α} in every fold
    /// (the likelihood-ratio test, Wilks 1938, Ann. Math. Stat. 9:60). A fit that
    /// only re-draws the noise of a chaotic bulk model then cannot win on the
    /// held-out split by luck. `None`: no gate.
    pub train_alpha: Option<f64>,
    /// What the candidates are ranked by.
    pub score: Score,
    /// Quantities held out of the fit and the ranking, which an explanation must
    /// also leave without a gap ([`super::check`]); empty: none.
    pub check_quantities: Vec<String>,
}

/// The score that ranks the candidates (lower is better).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Score {
    /// Penalised held-out −2 ln L: the prediction of the held-out split only.
    HeldOut,
    /// Held-out −2 ln L plus the training −2 ln L of the fit, every observation
    /// counted once, + 2k (Akaike 1974 on all the data, the held-out part
    /// predicted). A near-null candidate then pays for the training gap it leaves,
    /// and three held-out observations no longer decide alone.
    Pooled,
}

impl Score {
    /// `heldout` or `pooled`.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "heldout" => Some(Self::HeldOut),
            "pooled" => Some(Self::Pooled),
            _ => None,
        }
    }
}

impl Default for Options {
    fn default() -> Self {
        Self {
            threshold: GAP_THRESHOLD,
            max_effects: 5,
            min_shrink: 0.2,
            iterations: 30,
            refine: false,
            train_alpha: None,
            score: Score::HeldOut,
            check_quantities: Vec::new(),
        }
    }
}

/// A fitted parameter.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Fitted {
    /// Parameter.
    pub name: String,
    /// Value (SI).
    pub value: f64,
    /// Bounds.
    pub bounds: [f64; 2],
    /// Whether it ended on a bound (within 1 % of the range).
    pub at_bound: bool,
    /// The search bound it ended on, if that bound is not a physical limit
    /// ([`ParamSpec::edge`](super::effects::ParamSpec::edge)): the answer is
    /// then not confident.
    pub edge: Option<f64>,
}

/// The fit of one fold.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FoldFit {
    /// Held-out observation indices.
    pub held_out: Vec<usize>,
    /// Fitted parameters.
    pub params: Vec<Fitted>,
    /// Training RMS of z before and after.
    pub train_rms: [f64; 2],
    /// Training −2 ln L before and after (up to a constant).
    pub train_nll: [f64; 2],
    /// Whether the effect changes any training observation (if not, its
    /// parameters cannot be fitted and are left at the middle of their bounds).
    pub identifiable: bool,
}

/// How one candidate does, given the effects already selected.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CandidateScore {
    /// Effect name.
    pub effect: String,
    /// Description.
    pub summary: String,
    /// Source.
    pub source: String,
    /// Number of parameters.
    pub n_params: usize,
    /// Whether it changed the model for at least one observation.
    pub applicable: bool,
    /// Whether its fit passed the training gate of [`Options::train_alpha`] in
    /// every fold (always true without a gate).
    pub train_supported: bool,
    /// Per-fold fits (empty for a switch).
    pub folds: Vec<FoldFit>,
    /// Held-out χ² = Σz² before / after.
    pub heldout_chi2: [f64; 2],
    /// Held-out RMS of z before / after.
    pub heldout_rms: [f64; 2],
    /// Relative shrink 1 − after/before.
    pub shrink: f64,
    /// Held-out Gaussian −2 ln L before / after, up to a constant:
    /// Σ (z² + ln(σ²/u_meas²)) ([`residuals::ln_var_ratio`]).
    pub heldout_nll: [f64; 2],
    /// Training −2 ln L after the fit, each observation counted once
    /// ([`training_nll`]; in `aic` with [`Score::Pooled`] only).
    pub train_nll: f64,
    /// The ranking's score: penalised held-out −2 ln L + 2k (Akaike 1974), with
    /// [`Score::Pooled`] plus `train_nll`.
    pub aic: f64,
    /// Akaike weight among the candidates and "no effect".
    pub weight: f64,
    /// Held-out z per observation (index, before, after).
    pub per_observation: Vec<(usize, f64, f64)>,
    /// The after residuals of `per_observation` as gap-test inputs.
    #[serde(skip)]
    after_scores: Vec<GapScore>,
    #[serde(skip)]
    fold_params: Vec<Vec<f64>>,
}

/// One step of the forward selection.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Stage {
    /// Effects already selected before this stage.
    pub base: Vec<String>,
    /// Candidates ranked (best first) by [`Options::score`].
    pub ranking: Vec<CandidateScore>,
    /// Akaike weight of "no further effect".
    pub none_weight: f64,
    /// The effect selected at this stage, if any.
    pub selected: Option<String>,
}

/// The answer.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Verdict {
    /// The model agrees with the data within τ.
    NoGap,
    /// The selected effects explain the gap.
    Explained {
        /// Effects in order of selection.
        effects: Vec<String>,
        /// Akaike weight of the first effect at the first stage.
        confidence: f64,
        /// The selected effects' parameters fitted at the edge of their search
        /// range, as `effect.param = value (edge of [lo, hi])`.
        at_edge: Vec<String>,
        /// The check quantities disagree with the fit and agree only at another
        /// level of the effect's grid, as `effect.param = value, …`
        /// ([`super::check`]).
        check_level: Option<String>,
        /// The gap is clear ([`GapTest::clear`]): not only the 5 % bound sees it.
        clear_gap: bool,
    },
    /// No candidate explains the gap.
    Unexplained {
        /// The best partial reduction (effect, relative shrink), if any effect helped.
        best_partial: Option<(String, f64)>,
    },
    /// There is a gap; effects were not assessed (recorded model).
    GapNotAssessed,
}

impl Verdict {
    /// The first diagnosed effect, `no gap` or `unexplained` (bench column).
    pub fn answer(&self) -> String {
        match self {
            Verdict::NoGap => "no gap".into(),
            Verdict::Explained { effects, .. } => effects[0].clone(),
            Verdict::Unexplained { .. } | Verdict::GapNotAssessed => "unexplained".into(),
        }
    }

    /// The Akaike weight of the answer (effects only).
    pub fn weight(&self) -> Option<f64> {
        match self {
            Verdict::Explained { confidence, .. } => Some(*confidence),
            _ => None,
        }
    }

    /// Whether the answer names effects confidently: an Akaike weight of at least
    /// [`CONFIDENT_WEIGHT`], no selected parameter at the edge of its range, no
    /// check quantity that disputes the fit, and a clear gap.
    pub fn confident(&self) -> bool {
        match self {
            Verdict::Explained {
                confidence,
                at_edge,
                check_level,
                clear_gap,
                ..
            } => {
                *confidence >= CONFIDENT_WEIGHT
                    && at_edge.is_empty()
                    && check_level.is_none()
                    && *clear_gap
            }
            _ => false,
        }
    }
}

/// The selected fits that sit at the edge of their search range, one line each
/// (every fold's fit: one at the edge is enough).
fn edge_fits(selected: &[CandidateScore]) -> Vec<String> {
    let mut out = Vec::new();
    for c in selected {
        for p in c.folds.iter().flat_map(|f| &f.params) {
            if p.edge.is_none() {
                continue;
            }
            let line = format!(
                "{}.{} = {} (edge of [{}, {}])",
                c.effect,
                p.name,
                super::plain(p.value, 3),
                super::plain(p.bounds[0], 3),
                super::plain(p.bounds[1], 3)
            );
            if !out.contains(&line) {
                out.push(line);
            }
        }
    }
    out
}

/// Everything `diagnosis.json` holds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Diagnosis {
    /// Measured data file.
    pub measured: String,
    /// Model description.
    pub model: String,
    /// Hold-out.
    pub holdout: Holdout,
    /// Options.
    pub options: Options,
    /// Pooled CV used for observations without a spread (None: not needed).
    pub fallback_cv: Option<f64>,
    /// (1) Where: baseline residuals of every observation, ranked by |z|.
    pub residuals: Vec<ObsResidual>,
    /// (1) Trends against each condition.
    pub trends: Vec<Trend>,
    /// RMS of z over every observation, baseline.
    pub overall_rms: f64,
    /// The gap test on the baseline's normal scores (`gap_test`).
    pub gap_test: GapTest,
    /// (2) Which effect: forward-selection stages.
    pub stages: Vec<Stage>,
    /// Why effects were not assessed, if they were not.
    pub effects_note: Option<String>,
    /// (3) Held-out RMS of z before / after the selected effects.
    pub heldout_rms: [f64; 2],
    /// Absolute shrink of the held-out RMS.
    pub shrink_abs: f64,
    /// Relative shrink of the held-out RMS [%].
    pub shrink_pct: f64,
    /// Relative shrink of the held-out discrepancy above noise [%]: with
    /// E[z²] = 1 + δ²/σ² (no gap: E[z²] = 1), δ_rms = √max(0, RMS² − 1), and this is
    /// 100 (1 − δ_after/δ_before) (the Kennedy–O'Hagan δ(x), note §3.2).
    pub discrepancy_shrink_pct: f64,
    /// Held-out z per observation before / after (index, label, before, after).
    pub per_observation: Vec<(usize, String, f64, f64)>,
    /// The observations no fold holds out, z before / after the selected effects
    /// at the first fold's fit and the after z as a normal score (index, label,
    /// before, after, after z_normal): the verdict asks that they show no gap either.
    pub training_after: Vec<(usize, String, f64, f64, f64)>,
    /// Selected effects with their parameters (first fold's fit).
    pub selected: Vec<(String, Vec<Fitted>)>,
    /// The check quantities before and after the selected effects (`None`: no
    /// check quantities).
    pub check: Option<super::check::Check>,
    /// Verdict.
    pub verdict: Verdict,
    /// One-line verdict.
    pub verdict_line: String,
    /// Simulations run.
    pub simulations: u64,
    /// Wall time [s].
    pub wall_time_s: f64,
}

/// The data, the model and the model's residuals without effects.
pub(super) struct Ctx<'a> {
    set: &'a MeasuredSet,
    sim: &'a dyn Simulator,
    cv: Option<f64>,
    /// Residuals of every observation without effects.
    pub(super) baseline: Vec<ObsResidual>,
    /// The observations' groups of the level test.
    pub(super) groups: Groups,
}

impl<'a> Ctx<'a> {
    /// The baseline of `set` against `sim` ([`baseline`]).
    pub(super) fn new(set: &'a MeasuredSet, sim: &'a dyn Simulator) -> Result<Self> {
        let Baseline {
            cv,
            residuals,
            groups,
        } = baseline(set, sim)?;
        Ok(Self {
            set,
            sim,
            cv,
            baseline: residuals,
            groups,
        })
    }

    /// The gap test of the baseline.
    pub(super) fn gap_test(&self) -> GapTest {
        test_of(&self.baseline, &self.groups)
    }

    fn query(&self, i: usize) -> Query<'_> {
        let o = &self.set.observations[i];
        Query {
            test: &o.test,
            condition: o.condition.as_ref(),
            quantity: &o.quantity,
        }
    }

    /// Residual of observation i with the effects on (the baseline when none applies).
    pub(super) fn eval(&self, i: usize, effects: &[Active]) -> Result<(ObsResidual, bool)> {
        if effects.is_empty() {
            return Ok((self.baseline[i].clone(), false));
        }
        let q = self.query(i);
        if !self.sim.applies(&q, effects)?.iter().any(|&a| a) {
            return Ok((self.baseline[i].clone(), false));
        }
        let s = self.sim.simulate(&q, effects)?;
        Ok((
            residuals::standardise(i, &self.set.observations[i], &s, self.cv)?,
            true,
        ))
    }

    /// Σ over `idx` of `term` of each residual with the effects on.
    fn sum(&self, idx: &[usize], effects: &[Active], term: fn(&ObsResidual) -> f64) -> Result<f64> {
        let mut c = 0.0;
        for &i in idx {
            c += term(&self.eval(i, effects)?.0);
        }
        Ok(c)
    }

    /// χ² = Σ z² (the training RMS of the report).
    fn chi2(&self, idx: &[usize], effects: &[Active]) -> Result<f64> {
        self.sum(idx, effects, |r| r.z2)
    }

    /// Gaussian −2 ln L up to a constant, Σ (z² + ln(σ²/u_meas²)): the fit's
    /// objective and the ranking's score.
    fn nll(&self, idx: &[usize], effects: &[Active]) -> Result<f64> {
        self.sum(idx, effects, |r| r.z2 + r.ln_var_ratio)
    }
}

/// Whether the candidate changes any training observation at its mid-range or at
/// either end of its bounds. The mid-range alone is not enough: for a coefficient
/// whose bounds straddle its null value (`rate_dependence`, c ∈ [−0.1, 0.1]) the
/// mid-range is the null value, where the effect changes nothing.
fn identifiable(ctx: &Ctx, train: &[usize], base: &[Active], c: &Candidate) -> Result<bool> {
    let probes = [0.5, 0.0, 1.0].map(|u| {
        let p = c.params.iter().map(|s| s.lo + u * (s.hi - s.lo)).collect();
        with(base, c, p)
    });
    for probe in &probes {
        for &i in train {
            let applies = ctx.sim.applies(&ctx.query(i), probe)?;
            if applies.last().copied().unwrap_or(false) {
                return Ok(true);
            }
        }
    }
    Ok(false)
}

/// The training observations of a fold: all but the held-out ones, or all of
/// them when the fold holds out everything (`Holdout::None`).
fn train_of(held: &[usize], n: usize) -> Vec<usize> {
    if held.len() == n {
        held.to_vec()
    } else {
        (0..n).filter(|i| !held.contains(i)).collect()
    }
}

/// Training −2 ln L of the folds' effects, each observation counted once: the
/// sum over folds over F − 1 (every observation trains F − 1 of F folds); 0 when
/// nothing is held out.
fn training_nll(ctx: &Ctx, folds: &[Vec<usize>], effects: &[Vec<Active>]) -> Result<f64> {
    let n = ctx.set.observations.len();
    let mut sum = 0.0;
    for (held, eff) in folds.iter().zip(effects) {
        if held.len() < n {
            sum += ctx.nll(&train_of(held, n), eff)?;
        }
    }
    Ok(sum / trainings_per_observation(folds.len()))
}

/// F − 1: every observation trains F − 1 of F folds (1 for a single fold).
fn trainings_per_observation(n_folds: usize) -> f64 {
    n_folds.saturating_sub(1).max(1) as f64
}

fn with(base: &[Active], c: &Candidate, p: Vec<f64>) -> Vec<Active> {
    let mut v = base.to_vec();
    v.push(Active {
        effect: c.effect,
        params: p,
    });
    v
}

/// The fit's grid levels on each of `k` parameters, in coordinates scaled to
/// [0, 1]. One parameter: 9 levels (steps of 1/8 of the range; a bulk fit is the
/// grid alone, and 5 levels put μw = 0.1 and 0.325 around a truth of 0.18). Two
/// parameters: 5 levels each (25 points; 3 levels put a size-distribution truth
/// of width 1.49 and fines 0.36 at the corner 1.5, 0.3 and lost it to coarse
/// graining, docs/gap.md). More: 3 levels each. Grid runs are shared by every
/// case of a bench.
fn grid_levels(k: usize) -> Vec<f64> {
    let n = match k {
        1 => 9,
        2 => 5,
        _ => 3,
    };
    (0..n).map(|i| i as f64 / (n - 1) as f64).collect()
}

/// Parameters at the scaled coordinates `u` ∈ [0, 1]ᵏ of the search box
/// `bounds` (lo + u (hi − lo), u clamped to the box).
pub(super) fn grid_to_params(u: &[f64], bounds: &[[f64; 2]]) -> Vec<f64> {
    u.iter()
        .zip(bounds)
        .map(|(u, [lo, hi])| lo + u.clamp(0.0, 1.0) * (hi - lo))
        .collect()
}

/// Every point of the fit's grid on `k` parameters (scaled coordinates).
pub(super) fn grid_points(k: usize) -> Vec<Vec<f64>> {
    let levels = grid_levels(k);
    let mut grid: Vec<Vec<f64>> = vec![Vec::new()];
    for _ in 0..k {
        grid = grid
            .into_iter()
            .flat_map(|g| {
                levels.iter().map(move |&l| {
                    let mut h = g.clone();
                    h.push(l);
                    h
                })
            })
            .collect();
    }
    grid
}

/// Fits the candidate's parameters on `train` by maximum likelihood (grid, then
/// Nelder–Mead on Σ (z² + ln(σ²/u_meas²))).
fn fit(
    ctx: &Ctx,
    train: &[usize],
    base: &[Active],
    c: &Candidate,
    (iters, refine): (usize, bool),
) -> Result<Vec<f64>> {
    let k = c.params.len();
    let bounds: Vec<[f64; 2]> = c.params.iter().map(|s| [s.lo, s.hi]).collect();
    let to_p = |u: &[f64]| grid_to_params(u, &bounds);
    let levels = grid_levels(k);
    let grid = grid_points(k);
    let mut best = (f64::INFINITY, vec![0.5; k]);
    let mut err = None;
    let mut values = Vec::with_capacity(grid.len());
    for u in grid {
        match ctx.nll(train, &with(base, c, to_p(&u))) {
            Ok(v) => {
                if v < best.0 {
                    best = (v, u.clone());
                }
                values.push((u, v));
            }
            Err(e) => err = Some(e),
        }
    }
    if let Some(e) = err {
        return Err(e);
    }
    if iters == 0 {
        // Grid only (costly simulators: `--iterations 0`), with one parabolic step.
        let step = refine
            .then(|| parabolic_step(&levels, &values, &best.1))
            .flatten();
        if let Some(u) = step
            && ctx.nll(train, &with(base, c, to_p(&u)))? < best.0
        {
            return Ok(to_p(&u));
        }
        return Ok(to_p(&best.1));
    }
    let f = |u: &[f64]| -> f64 {
        -ctx.nll(train, &with(base, c, to_p(u)))
            .unwrap_or(f64::INFINITY)
    };
    let (u, _) = crate::doe::desirability::nelder_mead_max(&f, &best.1, 0.1, iters);
    let refined = -f(&u);
    Ok(if refined <= best.0 {
        to_p(&u)
    } else {
        to_p(&best.1)
    })
}

/// One step of successive parabolic interpolation on each axis of a grid
/// (Press et al., Numerical Recipes, §10.2): from the best point `best` of the
/// grid values `values`, each coordinate moves to the vertex of the parabola
/// through the best level and its two neighbours on that axis (the three
/// outermost levels when the best is at a bound), if the parabola is convex and
/// its vertex lies between the outer two. `None` when no coordinate moves.
fn parabolic_step(levels: &[f64], values: &[(Vec<f64>, f64)], best: &[f64]) -> Option<Vec<f64>> {
    if levels.len() < 3 {
        return None;
    }
    let at = |u: &[f64]| values.iter().find(|(g, _)| g == u).map(|(_, v)| *v);
    let mut step = best.to_vec();
    for axis in 0..best.len() {
        let j = levels.iter().position(|&l| l == best[axis])?;
        let m = j.clamp(1, levels.len() - 2);
        let y: Vec<f64> = (m - 1..=m + 1)
            .map(|i| {
                let mut u = best.to_vec();
                u[axis] = levels[i];
                at(&u)
            })
            .collect::<Option<_>>()?;
        let curvature = y[2] - 2.0 * y[1] + y[0];
        if curvature <= 0.0 || curvature.is_nan() {
            continue;
        }
        // Equal spacing h: vertex at x_m − h (y₊ − y₋) / (2 (y₊ − 2y_m + y₋)).
        let h = levels[m] - levels[m - 1];
        let x = levels[m] - h * (y[2] - y[0]) / (2.0 * curvature);
        if x > levels[m - 1] && x < levels[m + 1] {
            step[axis] = x;
        }
    }
    (step != best).then_some(step)
}

fn score(
    ctx: &Ctx,
    folds: &[Vec<usize>],
    base: &[Vec<Active>],
    c: &Candidate,
    opts: &Options,
    refine: bool,
) -> Result<CandidateScore> {
    let n = ctx.set.observations.len();
    let mut per = Vec::new();
    let mut after_n = Vec::new();
    let mut fold_fits = Vec::new();
    let mut fold_params = Vec::new();
    let mut applicable = false;
    let mut zero_param_cache: Option<Vec<(ObsResidual, bool)>> = None;
    let mut nll = 0.0;
    let mut nll_before = 0.0;
    let gate = train_gate(opts.train_alpha, c.params.len());
    let mut train_supported = true;
    let mut train_sum = 0.0;
    for (f, held) in folds.iter().enumerate() {
        let train = train_of(held, n);
        let mid: Vec<f64> = c.params.iter().map(|s| 0.5 * (s.lo + s.hi)).collect();
        let identifiable = !c.params.is_empty() && identifiable(ctx, &train, &base[f], c)?;
        let p = if c.params.is_empty() {
            Vec::new()
        } else if identifiable {
            fit(ctx, &train, &base[f], c, (opts.iterations, refine))?
        } else {
            mid
        };
        let eff = with(&base[f], c, p.clone());
        for &i in held {
            let before = ctx.eval(i, &base[f])?.0;
            nll_before += before.z2 + before.ln_var_ratio;
            let before = before.z;
            let (after, applied) = if c.params.is_empty() && base[f].is_empty() {
                if zero_param_cache.is_none() {
                    zero_param_cache = Some(
                        (0..n)
                            .map(|i| ctx.eval(i, &eff))
                            .collect::<Result<Vec<_>>>()?,
                    );
                }
                zero_param_cache.as_ref().expect("filled")[i].clone()
            } else {
                ctx.eval(i, &eff)?
            };
            let _ = applied;
            nll += after.z2 + after.ln_var_ratio;
            per.push((i, before, after.z));
            after_n.push(GapScore::of(&after, &ctx.groups));
        }
        let train_after = ctx.nll(&train, &eff)?;
        if held.len() < n {
            train_sum += train_after;
        }
        if !c.params.is_empty() {
            let tb = ctx.chi2(&train, &base[f])?;
            let ta = ctx.chi2(&train, &eff)?;
            let nt = train.len() as f64;
            let train_nll = [ctx.nll(&train, &base[f])?, train_after];
            train_supported &= train_nll[0] - train_nll[1] >= gate;
            fold_fits.push(FoldFit {
                held_out: held.clone(),
                params: p
                    .iter()
                    .zip(&c.params)
                    .map(|(v, s)| Fitted {
                        name: s.name.clone(),
                        value: *v,
                        bounds: [s.lo, s.hi],
                        at_bound: s.bound_at(*v).is_some(),
                        edge: s.edge(*v),
                    })
                    .collect(),
                train_rms: [(tb / nt).sqrt(), (ta / nt).sqrt()],
                train_nll,
                identifiable,
            });
        }
        if !applicable {
            // applicable if it changes any observation of the fold
            for &i in train.iter().chain(held) {
                if ctx
                    .sim
                    .applies(&ctx.query(i), &eff)?
                    .last()
                    .copied()
                    .unwrap_or(false)
                {
                    applicable = true;
                    break;
                }
            }
        }
        fold_params.push(p);
    }
    let train_nll = train_sum / trainings_per_observation(folds.len());
    let pooled = if opts.score == Score::Pooled {
        train_nll
    } else {
        0.0
    };
    per.sort_by_key(|x| x.0);
    let cb: f64 = per.iter().map(|x| x.1 * x.1).sum();
    let ca: f64 = per.iter().map(|x| x.2 * x.2).sum();
    let m = per.len() as f64;
    let rb = (cb / m).sqrt();
    let ra = (ca / m).sqrt();
    Ok(CandidateScore {
        effect: c.effect.name().into(),
        summary: c.effect.summary().into(),
        source: c.effect.source().into(),
        n_params: c.params.len(),
        applicable,
        train_supported,
        folds: fold_fits,
        heldout_chi2: [cb, ca],
        heldout_rms: [rb, ra],
        shrink: if rb > 0.0 { 1.0 - ra / rb } else { 0.0 },
        heldout_nll: [nll_before, nll],
        train_nll,
        aic: nll + pooled + 2.0 * c.params.len() as f64,
        weight: 0.0,
        per_observation: per,
        after_scores: after_n,
        fold_params,
    })
}

/// Least training −2 ln L gain of a k-parameter fit under the gate α:
/// χ²_{k,1−α} (Wilks 1938); −∞ (no gate) without α. Switches have no fit to test.
fn train_gate(alpha: Option<f64>, k: usize) -> f64 {
    use statrs::distribution::{ChiSquared, ContinuousCDF};
    match alpha {
        Some(a) if k > 0 => ChiSquared::new(k as f64).map_or(0.0, |d| d.inverse_cdf(1.0 - a)),
        _ => f64::NEG_INFINITY,
    }
}

/// Akaike weights of the scores and of "no effect" (A = −2 ln L before); returns the latter.
fn akaike_weights(ranking: &mut [CandidateScore], none_aic: f64) -> f64 {
    let min = ranking.iter().map(|c| c.aic).fold(none_aic, f64::min);
    let w = |a: f64| (-(a - min) / 2.0).exp();
    let total: f64 = ranking.iter().map(|c| w(c.aic)).sum::<f64>() + w(none_aic);
    for c in ranking.iter_mut() {
        c.weight = w(c.aic) / total;
    }
    w(none_aic) / total
}

/// The Akaike weight from which an answer counts as confident: the effect is more
/// likely than every alternative together, "no effect" included (Burnham &
/// Anderson 2002 §2.9: the weight is the probability that the model is the best
/// of the set).
pub const CONFIDENT_WEIGHT: f64 = 0.5;

/// The data against the model without effects: the fallback CV for observations
/// without a spread, the standardised residuals (spreads pooled over a
/// quantity's rates, [`residuals::pool_spreads`]) and the level groups.
struct Baseline {
    cv: Option<f64>,
    residuals: Vec<ObsResidual>,
    groups: Groups,
}

fn baseline(set: &MeasuredSet, sim: &dyn Simulator) -> Result<Baseline> {
    let sims = set
        .observations
        .iter()
        .map(|o| {
            sim.simulate(
                &Query {
                    test: &o.test,
                    condition: o.condition.as_ref(),
                    quantity: &o.quantity,
                },
                &[],
            )
        })
        .collect::<Result<Vec<_>>>()?;
    let cv = residuals::fallback_cv(set, &sims);
    let mut residuals = set
        .observations
        .iter()
        .zip(&sims)
        .enumerate()
        .map(|(i, (o, s))| residuals::standardise(i, o, s, cv))
        .collect::<Result<Vec<_>>>()?;
    residuals::pool_spreads(set, &sims, &mut residuals);
    // Levels only where the conditions' errors are independent.
    let groups = if sim.independent_conditions() {
        Groups::of(set)
    } else {
        Groups::none(set)
    };
    Ok(Baseline {
        cv,
        residuals,
        groups,
    })
}

/// The gap test ("Where the gap lies") of the data against the model without
/// effects, as [`diagnose`] reads it before any fit.
pub fn gap_test(set: &MeasuredSet, sim: &dyn Simulator) -> Result<GapTest> {
    Ok(Ctx::new(set, sim)?.gap_test())
}

/// The gap test of residuals (their normal scores, [`GapScore::of`]).
fn test_of(residuals: &[ObsResidual], groups: &Groups) -> GapTest {
    let scores: Vec<GapScore> = residuals.iter().map(|r| GapScore::of(r, groups)).collect();
    GapTest::of(&scores, groups)
}

/// Runs the whole diagnosis: the fit, ranking and verdict on the observations
/// of every quantity but the check quantities, then the check
/// ([`super::check`]). The residuals' indices are those of the fitted
/// observations ([`super::check::split`]), or of every one where the check
/// quantities alone show a gap ([`super::check::fitted_by`]).
pub fn diagnose(
    set: &MeasuredSet,
    sim: &dyn Simulator,
    candidates: &[Candidate],
    holdout: &Holdout,
    opts: &Options,
) -> Result<Diagnosis> {
    let Some([fit, checked]) = super::check::split(set, &opts.check_quantities)? else {
        return diagnose_fitted(set, sim, candidates, holdout, opts);
    };
    let (t0, runs0) = (Instant::now(), sim.runs());
    let tau = opts.threshold;
    let first = diagnose_fitted(&fit, sim, candidates, holdout, opts)?;
    let first_check = super::check::run(set, &checked, sim, &first, holdout, tau)?;
    // A gap on the check quantities alone: diagnosed with them fitted.
    let every_quantity = if first.verdict == Verdict::NoGap && first_check.before.gap(tau) {
        Some(diagnose_fitted(set, sim, candidates, holdout, opts)?)
            .filter(|d| d.verdict != Verdict::NoGap)
    } else {
        None
    };
    let mut d = match every_quantity {
        Some(mut d) => {
            super::check::fit_too(&mut d, first_check, tau);
            d
        }
        None => {
            // A replacement for a refuted answer has no more effects than it.
            let same_size = Options {
                max_effects: first.selected.len().max(1),
                ..opts.clone()
            };
            let (mut d, check) = super::check::replace_refuted(
                (first, first_check),
                candidates,
                |pool| diagnose_fitted(&fit, sim, pool, holdout, &same_size),
                |d| super::check::run(set, &checked, sim, d, holdout, tau),
                tau,
            )?;
            super::check::apply(&mut d, check, tau);
            d
        }
    };
    d.simulations = sim.runs() - runs0;
    d.wall_time_s = t0.elapsed().as_secs_f64();
    Ok(d)
}

/// The diagnosis of every observation of `set`.
fn diagnose_fitted(
    set: &MeasuredSet,
    sim: &dyn Simulator,
    candidates: &[Candidate],
    holdout: &Holdout,
    opts: &Options,
) -> Result<Diagnosis> {
    let t0 = Instant::now();
    let runs0 = sim.runs();
    let folds = holdout.folds(set)?;
    let ctx = Ctx::new(set, sim)?;
    let needs_cv = ctx.baseline.iter().any(|r| r.sigma_source == "assumed cv");
    let trends = residuals::trends(set, &ctx.baseline)?;
    let overall_rms = residuals::rms_z(&ctx.baseline.iter().collect::<Vec<_>>());
    let held_all: Vec<usize> = {
        let mut v: Vec<usize> = folds.iter().flatten().copied().collect();
        v.sort();
        v.dedup();
        v
    };
    let before_rms = residuals::rms_z(
        &held_all
            .iter()
            .map(|&i| &ctx.baseline[i])
            .collect::<Vec<_>>(),
    );
    let mut stages = Vec::new();
    let mut effects_note = None;
    let mut base: Vec<Vec<Active>> = vec![Vec::new(); folds.len()];
    let mut selected_names: Vec<String> = Vec::new();
    let mut selected_scores: Vec<CandidateScore> = Vec::new();
    let mut current_aic: f64 = held_all
        .iter()
        .map(|&i| ctx.baseline[i].z2 + ctx.baseline[i].ln_var_ratio)
        .sum();
    if opts.score == Score::Pooled {
        current_aic += training_nll(&ctx, &folds, &base)?;
    }
    let mut current_rms = before_rms;
    let mut first_weight = 0.0;
    let has_gap = |s: &[GapScore]| GapTest::of(s, &ctx.groups).gap(opts.threshold);
    let gap_test = ctx.gap_test();
    let gap = gap_test.gap(opts.threshold);
    // Held-out gap-test inputs at the current selection.
    let mut held_z: Vec<GapScore> = held_all
        .iter()
        .map(|&i| GapScore::of(&ctx.baseline[i], &ctx.groups))
        .collect();
    if !sim.supports_effects() {
        effects_note = Some(format!(
            "the model ({}) cannot switch effects on: effects need a live simulator",
            sim.describe()
        ));
    } else if gap {
        while selected_names.len() < opts.max_effects && (stages.is_empty() || has_gap(&held_z)) {
            let mut ranking = Vec::new();
            for c in candidates
                .iter()
                .filter(|c| !selected_names.iter().any(|s| s == c.effect.name()))
            {
                ranking.push(score(&ctx, &folds, &base, c, opts, false)?);
            }
            let by_score = |a: &CandidateScore, b: &CandidateScore| {
                a.aic.total_cmp(&b.aic).then(a.effect.cmp(&b.effect))
            };
            ranking.sort_by(by_score);
            if opts.refine && opts.iterations == 0 {
                // The leading fitted candidate gets its parabolic step, then the
                // stage is ranked again.
                if let Some(top) = ranking
                    .iter_mut()
                    .find(|c| c.applicable && c.train_supported && !c.folds.is_empty())
                {
                    let c = candidates
                        .iter()
                        .find(|c| c.effect.name() == top.effect)
                        .expect("ranked from candidates");
                    *top = score(&ctx, &folds, &base, c, opts, true)?;
                }
                ranking.sort_by(by_score);
            }
            let none_weight = akaike_weights(&mut ranking, current_aic);
            let best = ranking
                .iter()
                .find(|c| c.applicable && c.train_supported)
                .cloned();
            // Kept if it lowers A and removes at least `min_shrink` of the held-out
            // discrepancy above noise: a held-out split without a gap cannot confirm it.
            let accept = best.as_ref().filter(|b| {
                b.aic < current_aic
                    && discrepancy_shrink(current_rms, b.heldout_rms[1]) >= 100.0 * opts.min_shrink
            });
            if stages.is_empty() {
                first_weight = accept.map_or(0.0, |b| b.weight);
            }
            stages.push(Stage {
                base: selected_names.clone(),
                ranking: ranking.clone(),
                none_weight,
                selected: accept.map(|b| b.effect.clone()),
            });
            let Some(b) = accept.cloned() else { break };
            let cand = candidates
                .iter()
                .find(|c| c.effect.name() == b.effect)
                .expect("ranked from candidates");
            for (f, p) in b.fold_params.iter().enumerate() {
                base[f].push(Active {
                    effect: cand.effect,
                    params: p.clone(),
                });
            }
            current_aic = b.aic;
            current_rms = b.heldout_rms[1];
            held_z = b.after_scores.clone();
            selected_names.push(b.effect.clone());
            selected_scores.push(b);
        }
    }
    // Per observation before / after on the held-out folds.
    let mut per_observation = Vec::new();
    for (f, held) in folds.iter().enumerate() {
        for &i in held {
            let after = ctx.eval(i, &base[f])?.0.z;
            per_observation.push((i, ctx.baseline[i].label.clone(), ctx.baseline[i].z, after));
        }
    }
    per_observation.sort_by_key(|x| x.0);
    // Observations no fold holds out (one fold: its training split), at fold 0's fit.
    let mut training_after = Vec::new();
    let mut training_scores = Vec::new();
    if !selected_names.is_empty() {
        for i in (0..ctx.baseline.len()).filter(|i| !held_all.contains(i)) {
            let after = ctx.eval(i, &base[0])?.0;
            training_after.push((
                i,
                ctx.baseline[i].label.clone(),
                ctx.baseline[i].z,
                after.z,
                after.gap_score(),
            ));
            training_scores.push(GapScore::of(&after, &ctx.groups));
        }
    }
    let all_after: Vec<GapScore> = held_z.iter().chain(&training_scores).copied().collect();
    let after_rms = if selected_names.is_empty() {
        before_rms
    } else {
        current_rms
    };
    let verdict = if !gap {
        Verdict::NoGap
    } else if !sim.supports_effects() {
        Verdict::GapNotAssessed
    } else if !selected_names.is_empty() && !has_gap(&held_z) && !has_gap(&all_after) {
        Verdict::Explained {
            effects: selected_names.clone(),
            confidence: first_weight,
            at_edge: edge_fits(&selected_scores),
            check_level: None,
            clear_gap: gap_test.clear(opts.threshold),
        }
    } else {
        let best = stages
            .first()
            .and_then(|s| s.ranking.iter().find(|c| c.applicable && c.shrink > 0.0))
            .map(|c| (c.effect.clone(), c.shrink));
        Verdict::Unexplained { best_partial: best }
    };
    let mut residuals = ctx.baseline.clone();
    residuals.sort_by(|a, b| b.z2.total_cmp(&a.z2).then(a.index.cmp(&b.index)));
    let where_line = residuals
        .first()
        .map(|r| format!("largest gap {} (z = {})", r.label, super::plain(r.z, 3)))
        .unwrap_or_default();
    let pct = |x: f64| format!("{:.0} %", 100.0 * x);
    let why_gap = gap_test.reason(opts.threshold);
    let strongest_trend = trends.iter().min_by(|a, b| a.p_value.total_cmp(&b.p_value));
    let verdict_line = match &verdict {
        Verdict::NoGap => format!(
            "no gap: {why_gap} (RMS z {overall_rms:.2}){}",
            strongest_trend
                .filter(|t| t.p_value < 0.05)
                .map(|t| format!(
                    "; a trend significant on its own, not in the family: {}",
                    t.summary
                ))
                .unwrap_or_default()
        ),
        Verdict::Explained {
            effects,
            confidence,
            at_edge,
            clear_gap,
            ..
        } => format!(
            "gap explained by {} (Akaike weight {:.2}{}): held-out RMS z {:.2} → {:.2} ({} shrink); {where_line}",
            effects.join(" + "),
            confidence,
            if *confidence < CONFIDENT_WEIGHT {
                ", not confident: the alternatives together are more likely".to_string()
            } else if !at_edge.is_empty() {
                format!(
                    ", not confident: {} at the edge of the catalogue's range, the data may ask for more or for another effect",
                    at_edge.join(", ")
                )
            } else if !clear_gap {
                format!(
                    ", not confident: the gap is marginal ({}; none beyond the {} % bound), as the model's seed error makes it once in twenty draws",
                    gap_test.reason(opts.threshold),
                    100.0 * super::gap_test::CLEAR_GAP_ALPHA
                )
            } else {
                String::new()
            },
            before_rms,
            after_rms,
            pct(1.0 - after_rms / before_rms)
        ),
        Verdict::Unexplained { best_partial } => format!(
            "no candidate explains the gap: held-out RMS z {:.2}{}{}; {where_line}",
            before_rms,
            best_partial
                .as_ref()
                .map(|(e, s)| format!(" (best partial: {e}, {} shrink)", pct(*s)))
                .unwrap_or_default(),
            training_gap_note(
                &selected_names,
                &training_after,
                [
                    &GapTest::of(&training_scores, &ctx.groups),
                    &GapTest::of(&all_after, &ctx.groups)
                ],
                has_gap(&held_z)
            )
        ),
        Verdict::GapNotAssessed => format!(
            "gap ({}); effects not assessed (recorded model); {where_line}{}",
            why_gap,
            strongest_trend
                .map(|t| format!("; trend: {}", t.summary))
                .unwrap_or_default()
        ),
    };
    let selected = selected_scores
        .iter()
        .map(|s| {
            (
                s.effect.clone(),
                s.folds
                    .first()
                    .map(|f| f.params.clone())
                    .unwrap_or_default(),
            )
        })
        .collect();
    Ok(Diagnosis {
        measured: set.file.display().to_string(),
        model: sim.describe(),
        holdout: holdout.clone(),
        options: opts.clone(),
        fallback_cv: needs_cv.then_some(ctx.cv).flatten(),
        residuals,
        trends,
        overall_rms,
        gap_test,
        stages,
        effects_note,
        heldout_rms: [before_rms, after_rms],
        shrink_abs: before_rms - after_rms,
        shrink_pct: if before_rms > 0.0 {
            100.0 * (1.0 - after_rms / before_rms)
        } else {
            0.0
        },
        discrepancy_shrink_pct: discrepancy_shrink(before_rms, after_rms),
        per_observation,
        training_after,
        selected,
        check: None,
        verdict,
        verdict_line,
        simulations: sim.runs() - runs0,
        wall_time_s: t0.elapsed().as_secs_f64(),
    })
}

/// "; E leaves a gap on the training split: …" when the selected effects leave
/// the held-out split without a gap but not the observations no fold holds out:
/// the training split's RMS and largest score, and the largest level beyond its
/// bound of the test the verdict applies (`[training, held-out and training]`),
/// which may need both splits' conditions.
fn training_gap_note(
    selected: &[String],
    training_after: &[(usize, String, f64, f64, f64)],
    [training, both]: [&GapTest; 2],
    held_out_gap: bool,
) -> String {
    let worst = training_after
        .iter()
        .max_by(|a, b| a.4.abs().total_cmp(&b.4.abs()));
    match worst {
        Some(w) if !selected.is_empty() && !held_out_gap => {
            format!(
                "; {} leaves a gap on the training split: RMS z_N {:.2}, largest {} (z_N = {}, z = {}){}",
                selected.join(" + "),
                training.rms,
                w.1,
                super::plain(w.4, 3),
                super::plain(w.3, 3),
                both.levels
                    .first()
                    .filter(|l| l.z.abs() > both.bound)
                    .map(|l| format!(
                        ", level of {} over {} conditions of both splits z_N {:.2} > {:.2}",
                        l.group, l.m, l.z, both.bound
                    ))
                    .unwrap_or_default()
            )
        }
        _ => String::new(),
    }
}

/// 100 (1 − δ_after/δ_before) with δ = √max(0, RMS² − 1); 0 when there is no
/// discrepancy before.
pub fn discrepancy_shrink(before_rms: f64, after_rms: f64) -> f64 {
    let d = |r: f64| (r * r - 1.0).max(0.0).sqrt();
    if d(before_rms) > 0.0 {
        100.0 * (1.0 - d(after_rms) / d(before_rms))
    } else {
        0.0
    }
}

/// The active effects of a diagnosis's selection (first fold's parameters).
pub fn selected_effects(d: &Diagnosis) -> Vec<Active> {
    d.selected
        .iter()
        .filter_map(|(name, params)| {
            super::effects::by_name(name).map(|e| Active {
                effect: e,
                params: params.iter().map(|p| p.value).collect(),
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;
    use crate::gap::effects::{ParamSpec, by_name};
    use crate::gap::measured::{self, Replicate};
    use crate::gap::model::Simulated;

    /// `law(x, param)`: the mean and the half-spread h of two seeds at condition x;
    /// `param(name)` is the effect's first parameter (1 for a switch) or `None` when off.
    type Law = fn(f64, &dyn Fn(&str) -> Option<f64>) -> (f64, f64);

    /// A scalar simulator of two seeds, mean ± h (s = h√2, u_sim = h).
    struct Mock(Law);

    impl Simulator for Mock {
        fn describe(&self) -> String {
            "mock".into()
        }
        fn supports_effects(&self) -> bool {
            true
        }
        fn simulate(&self, q: &Query, effects: &[Active]) -> Result<Simulated> {
            let x = q.condition.map_or(0.0, |c| c.value);
            let param = |n: &str| {
                let a = effects.iter().find(|a| a.effect.name() == n)?;
                Some(a.params.first().copied().unwrap_or(1.0))
            };
            let (mean, half) = (self.0)(x, &param);
            Ok(Simulated {
                replicates: vec![
                    Replicate::Scalar(mean - half),
                    Replicate::Scalar(mean + half),
                ],
                applied: vec![true; effects.len()],
            })
        }
        fn runs(&self) -> u64 {
            0
        }
    }

    /// [`Mock`] whose effects change nothing at a parameter of 0 (as
    /// `rate_dependence` at c = 0): `applies` says so, and the baseline is used.
    struct NullAtZero(Law);

    impl Simulator for NullAtZero {
        fn describe(&self) -> String {
            "mock, null at 0".into()
        }
        fn supports_effects(&self) -> bool {
            true
        }
        fn simulate(&self, q: &Query, effects: &[Active]) -> Result<Simulated> {
            Mock(self.0).simulate(q, effects)
        }
        fn applies(&self, _q: &Query, effects: &[Active]) -> Result<Vec<bool>> {
            Ok(effects
                .iter()
                .map(|a| a.params.iter().any(|&p| p != 0.0))
                .collect())
        }
        fn runs(&self) -> u64 {
            0
        }
    }

    #[test]
    fn a_coefficient_whose_bounds_straddle_zero_is_fitted() {
        // rate_dependence, c ∈ [−0.1, 0.1]: its mid-range c = 0 changes nothing. The
        // model is 1 below the data everywhere; c shifts it up by 10c, so c = 0.1 (the
        // upper bound, a grid level) fits every observation exactly.
        let sim = NullAtZero(|x, on| {
            (
                10.0 + x - 1.0 + 10.0 * on("rate_dependence").unwrap_or(0.0),
                0.0,
            )
        });
        let cand = Candidate::new(by_name("rate_dependence").unwrap());
        assert_eq!((cand.params[0].lo, cand.params[0].hi), (-0.1, 0.1));
        let d = diagnose(
            &measured_line(),
            &sim,
            &[cand],
            &held_out_x3(),
            &Options::default(),
        )
        .unwrap();
        let fold = &d.stages[0].ranking[0].folds[0];
        assert!(fold.identifiable);
        assert!(
            (fold.params[0].value - 0.1).abs() < 1e-9,
            "{:?}",
            fold.params
        );
        // Held-out z = −1/0.1 = −10 before, 0 after.
        let c = &d.stages[0].ranking[0];
        assert!((c.heldout_rms[0] - 10.0).abs() < 1e-9 && c.heldout_rms[1].abs() < 1e-9);
        assert_eq!(d.verdict.answer(), "rate_dependence", "{}", d.verdict_line);
    }

    #[test]
    fn the_parabolic_step_lands_between_grid_levels() {
        // The model is 1 below the data; the effect makes it 10 + x + (p − 0.3):
        // p = 0.3 fits exactly, between the grid levels 0.25 and 0.5 of p ∈ [0, 2].
        // −2 ln L is quadratic in p, so one parabolic step through 0, 0.25, 0.5
        // lands on 0.3.
        let sim = Mock(|x, on| {
            (
                10.0 + x + on("wall_friction").map_or(-1.0, |p| p - 0.3),
                0.0,
            )
        });
        let cand = Candidate {
            effect: by_name("wall_friction").unwrap(),
            params: vec![ParamSpec::new("p", 0.0, 2.0, "1")],
        };
        let fitted = |refine| {
            let opts = Options {
                iterations: 0,
                refine,
                ..Options::default()
            };
            let set = measured_line();
            let d = diagnose(
                &set,
                &sim,
                std::slice::from_ref(&cand),
                &held_out_x3(),
                &opts,
            )
            .unwrap();
            let c = d.stages[0].ranking[0].clone();
            (c.folds[0].params[0].value, c.heldout_rms[1])
        };
        let (grid, grid_rms) = fitted(false);
        assert_eq!(grid, 0.25);
        // Held-out z = (0.25 − 0.3)/0.1 = −0.5 at the grid level.
        assert!((grid_rms - 0.5).abs() < 1e-9, "{grid_rms}");
        let (refined, refined_rms) = fitted(true);
        assert!((refined - 0.3).abs() < 1e-12, "{refined}");
        assert!(refined_rms < 1e-9, "{refined_rms}");
    }

    /// Model 1 below the data (q = 10 + x − 1); `size_distribution` (a, b) makes
    /// it 10 + x + (a − 0.75) + (x − 1.5)(b − 0.25), no seed spread.
    struct TwoParams;

    impl Simulator for TwoParams {
        fn describe(&self) -> String {
            "mock, a two-parameter effect".into()
        }
        fn supports_effects(&self) -> bool {
            true
        }
        fn simulate(&self, q: &Query, effects: &[Active]) -> Result<Simulated> {
            let x = q.condition.map_or(0.0, |c| c.value);
            let v = match effects.first().map(|a| &a.params[..]) {
                Some([a, b]) => 10.0 + x + (a - 0.75) + (x - 1.5) * (b - 0.25),
                _ => 10.0 + x - 1.0,
            };
            Ok(Simulated {
                replicates: vec![Replicate::Scalar(v), Replicate::Scalar(v)],
                applied: vec![true; effects.len()],
            })
        }
        fn runs(&self) -> u64 {
            0
        }
    }

    #[test]
    fn a_two_parameter_fit_reaches_the_quarter_levels() {
        // On the training split (x = 1, 2) only a = 0.75, b = 0.25 fits both points
        // (1 and x − 1.5 are independent there). Both are grid levels of the 5 × 5
        // grid on [0, 1]², none of a 3 × 3 one; the grid alone must find them.
        let cand = Candidate {
            effect: by_name("size_distribution").unwrap(),
            params: vec![
                ParamSpec::new("a", 0.0, 1.0, "1"),
                ParamSpec::new("b", 0.0, 1.0, "1"),
            ],
        };
        let opts = Options {
            iterations: 0,
            ..Options::default()
        };
        let d = diagnose(&measured_line(), &TwoParams, &[cand], &held_out_x3(), &opts).unwrap();
        let c = &d.stages[0].ranking[0];
        let p: Vec<f64> = c.folds[0].params.iter().map(|f| f.value).collect();
        assert_eq!(p, [0.75, 0.25]);
        // Held-out x = 3: z = −1/0.1 = −10 before, 0 after.
        assert!((c.heldout_rms[0] - 10.0).abs() < 1e-9 && c.heldout_rms[1] < 1e-9);
    }

    #[test]
    fn a_fit_at_the_edge_of_its_search_range_is_not_confident() {
        // The model is 1 below the data; the effect lifts it by p/2, p ∈ [0, 2]:
        // p = 2, the upper bound, fits exactly. As a search bound the answer is
        // right but not confident; as a physical limit (a fraction that cannot
        // exceed 2, say) it is confident.
        let sim = Mock(|x, on| {
            (
                10.0 + x - 1.0 + on("wall_friction").unwrap_or(0.0) / 2.0,
                0.0,
            )
        });
        let run = |spec: ParamSpec| {
            let cand = Candidate {
                effect: by_name("wall_friction").unwrap(),
                params: vec![spec],
            };
            diagnose(
                &measured_line(),
                &sim,
                &[cand],
                &held_out_x3(),
                &Options::default(),
            )
            .unwrap()
        };
        let search = run(ParamSpec::new("p", 0.0, 2.0, "1"));
        assert_eq!(search.verdict.answer(), "wall_friction");
        let Verdict::Explained {
            confidence,
            at_edge,
            ..
        } = &search.verdict
        else {
            panic!("{}", search.verdict_line)
        };
        assert!(*confidence > 0.99, "{confidence}");
        assert_eq!(
            at_edge,
            &["wall_friction.p = 2 (edge of [0, 2])".to_string()]
        );
        assert!(!search.verdict.confident());
        assert!(
            search.verdict_line.contains("not confident"),
            "{}",
            search.verdict_line
        );
        let limit = run(ParamSpec::new("p", 0.0, 2.0, "1").limited(Some(0.0), Some(2.0)));
        assert!(limit.verdict.confident(), "{}", limit.verdict_line);
        assert!(!limit.verdict_line.contains("not confident"));
    }

    #[test]
    fn only_the_leading_candidate_takes_the_parabolic_step() {
        // Wall friction fits exactly at p = 0.3 (between the levels 0.25 and 0.5).
        // Moisture shifts by (p − 0.3) x + 0.05 (x − 2): its training optimum is
        // p = 0.31, its grid value 0.25 (held-out z = −1 against −0.5 for wall
        // friction), so wall friction leads and only it moves off the grid.
        let sim = Mock(|x, on| {
            let shift = match (on("wall_friction"), on("moisture")) {
                (Some(p), _) => p - 0.3,
                (None, Some(p)) => (p - 0.3) * x + 0.05 * (x - 2.0),
                (None, None) => -1.0,
            };
            (10.0 + x + shift, 0.0)
        });
        let cands: Vec<Candidate> = ["wall_friction", "moisture"]
            .iter()
            .map(|n| Candidate {
                effect: by_name(n).unwrap(),
                params: vec![ParamSpec::new("p", 0.0, 2.0, "1")],
            })
            .collect();
        let opts = Options {
            iterations: 0,
            refine: true,
            ..Options::default()
        };
        let d = diagnose(&measured_line(), &sim, &cands, &held_out_x3(), &opts).unwrap();
        let p = |n: &str| {
            let c = d.stages[0].ranking.iter().find(|c| c.effect == n).unwrap();
            c.folds[0].params[0].value
        };
        assert!(
            (p("wall_friction") - 0.3).abs() < 1e-12,
            "{}",
            p("wall_friction")
        );
        assert_eq!(p("moisture"), 0.25);
        assert_eq!(d.stages[0].ranking[0].effect, "wall_friction");
    }

    #[test]
    fn the_parabolic_step_needs_a_convex_bracket() {
        let levels = [0.0, 0.5, 1.0];
        let grid = |y: [f64; 3]| -> Vec<(Vec<f64>, f64)> {
            levels.iter().zip(y).map(|(&l, v)| (vec![l], v)).collect()
        };
        // y = (u − 0.4)²: vertex 0.4 from the bracket 0, 0.5, 1.
        let q = |u: f64| (u - 0.4) * (u - 0.4);
        let v = grid([q(0.0), q(0.5), q(1.0)]);
        let step = parabolic_step(&levels, &v, &[0.5]).unwrap();
        assert!((step[0] - 0.4).abs() < 1e-12, "{step:?}");
        // Concave or flat: no step.
        assert_eq!(
            parabolic_step(&levels, &grid([0.0, 1.0, 0.0]), &[0.0]),
            None
        );
        assert_eq!(
            parabolic_step(&levels, &grid([1.0, 1.0, 1.0]), &[0.5]),
            None
        );
        // At a bound with the vertex beyond it: no step.
        let r = |u: f64| (u + 0.2) * (u + 0.2);
        assert_eq!(
            parabolic_step(&levels, &grid([r(0.0), r(0.5), r(1.0)]), &[0.0]),
            None
        );
        // Two levels cannot bracket.
        assert_eq!(parabolic_step(&[0.0, 1.0], &v[..2], &[0.0]), None);
    }

    #[test]
    fn a_large_z_from_two_replicates_is_not_a_gap() {
        // The model reads 0.3 below y = 10 + x (two equal seeds, no spread). With
        // u_meas = 0.1 stated, z = −3 at every x: a gap (RMS 3 > τ = 2). With the same
        // 0.1 from two replicates, z is a Student t: its own ν = 1 gives
        // P(t > 3) = 1/2 − atan(3)/π = 0.10242, z_N = 1.2679; pooled over the three
        // conditions ν = 3 (the simulation's zero spread adds none):
        // P(t > 3) = 1/2 − (√3/4 + π/3)/π = 0.028834, z_N = 1.8982, below τ and the
        // Bonferroni bound Φ⁻¹(1 − 0.05/6) = 2.394.
        let sim = Mock(|x, _| (10.0 + x - 0.3, 0.0));
        let run = |set: &MeasuredSet| {
            diagnose(set, &sim, &[], &held_out_x3(), &Options::default()).unwrap()
        };
        let stated = run(&measured_line());
        assert_ne!(stated.verdict.answer(), "no gap", "{}", stated.verdict_line);
        assert!(stated.residuals.iter().all(|r| r.pooled.is_none()));
        let mut csv =
            String::from("test,condition_name,condition_value,quantity,value,unit,seed\n");
        for x in [1.0, 2.0, 3.0] {
            for (seed, d) in [(1, -0.1), (2, 0.1)] {
                csv.push_str(&format!("t,x,{x},q,{},1,{seed}\n", 10.0 + x + d));
            }
        }
        let replicated = run(&measured::parse(&csv, Path::new("m.csv")).unwrap());
        for r in &replicated.residuals {
            assert!((r.z + 3.0).abs() < 1e-9 && (r.dof.unwrap() - 1.0).abs() < 1e-9);
            assert!((r.z_normal + 1.2679).abs() < 1e-3, "{}", r.z_normal);
            let p = r.pooled.as_ref().unwrap();
            assert!(
                (p.z + 3.0).abs() < 1e-9 && (p.dof - 3.0).abs() < 1e-9,
                "{p:?}"
            );
            assert!((r.gap_score() + 1.8982).abs() < 1e-3, "{p:?}");
        }
        assert_eq!(
            replicated.verdict.answer(),
            "no gap",
            "{}",
            replicated.verdict_line
        );
        assert!(replicated.verdict_line.contains("(RMS z 3.00)"));
    }

    #[test]
    fn an_effect_that_leaves_a_training_gap_does_not_explain_the_data() {
        // The model is 1 below the data everywhere (z = −10); the effect lifts it by p
        // at x ≥ 2 only, so p = 1 fixes the held-out x = 3 and x = 2 but leaves x = 1.
        let sim = Mock(|x, on| {
            let lift = if x >= 2.0 {
                on("wall_friction").unwrap_or(0.0)
            } else {
                0.0
            };
            (10.0 + x - 1.0 + lift, 0.0)
        });
        let cand = Candidate {
            effect: by_name("wall_friction").unwrap(),
            params: vec![ParamSpec::new("p", 0.0, 2.0, "1")],
        };
        let d = diagnose(
            &measured_line(),
            &sim,
            std::slice::from_ref(&cand),
            &held_out_x3(),
            &Options::default(),
        )
        .unwrap();
        // Selected (it removes the held-out gap) but not an explanation.
        assert_eq!(d.selected.len(), 1);
        assert_eq!(d.verdict.answer(), "unexplained", "{}", d.verdict_line);
        let left: Vec<(f64, f64)> = d.training_after.iter().map(|x| (x.2, x.3)).collect();
        assert_eq!(left.len(), 2);
        assert!(
            (left[0].0 + 10.0).abs() < 1e-9 && (left[0].1 + 10.0).abs() < 1e-9,
            "{left:?}"
        );
        assert!(left[1].1.abs() < 1e-3, "{left:?}");
        assert!(
            d.verdict_line
                .contains("wall_friction leaves a gap on the training split: RMS z_N 7.07"),
            "{}",
            d.verdict_line
        );
    }

    /// y = 10 + x at x = 1, 2, 3: two replicates ±0.1 each, u_meas = 0.1 stated
    /// (= s/√2 of the replicates; stated, so z is normal: no Student-t tails).
    fn measured_line() -> MeasuredSet {
        let mut csv = String::from(
            "test,condition_name,condition_value,quantity,value,unit,seed,uncertainty\n",
        );
        for x in [1.0, 2.0, 3.0] {
            for (seed, d) in [(1, -0.1), (2, 0.1)] {
                csv.push_str(&format!("t,x,{x},q,{},1,{seed},0.1\n", 10.0 + x + d));
            }
        }
        measured::parse(&csv, Path::new("m.csv")).unwrap()
    }

    /// [`Mock`] on shared beds: its errors are common to the conditions.
    struct SharedBeds(Law);

    impl Simulator for SharedBeds {
        fn describe(&self) -> String {
            "mock, shared beds".into()
        }
        fn supports_effects(&self) -> bool {
            true
        }
        fn simulate(&self, q: &Query, effects: &[Active]) -> Result<Simulated> {
            Mock(self.0).simulate(q, effects)
        }
        fn runs(&self) -> u64 {
            0
        }
        fn independent_conditions(&self) -> bool {
            false
        }
    }

    #[test]
    fn a_shift_at_every_condition_is_a_gap_where_the_conditions_are_independent() {
        // The model is 0.19 = 1.9 u below the data at x = 1, 2, 3, without seed spread:
        // z = −1.9 each, RMS 1.9 ≤ τ, |z| within Φ⁻¹(1 − 0.05/6) = 2.394; the level
        // −1.9·√3 = −3.291 is beyond the bound of 3 scores and 1 level,
        // Φ⁻¹(1 − 0.05/8) = 2.498.
        let law: Law = |x, _| (10.0 + x - 0.19, 0.0);
        let run = |sim: &dyn Simulator| {
            diagnose(
                &measured_line(),
                sim,
                &[],
                &held_out_x3(),
                &Options::default(),
            )
            .unwrap()
        };
        let d = run(&Mock(law));
        let t = &d.gap_test;
        assert!((t.levels[0].z + 1.9 * 3f64.sqrt()).abs() < 1e-9, "{t:?}");
        assert!((t.bound - 2.497705).abs() < 1e-5, "{t:?}");
        assert_eq!(d.verdict.answer(), "unexplained", "{}", d.verdict_line);
        // Shared beds: no level, the bound of the 3 scores alone, no gap.
        let d = run(&SharedBeds(law));
        assert!(d.gap_test.levels.is_empty());
        assert!((d.gap_test.bound - 2.393980).abs() < 1e-5);
        assert_eq!(d.verdict.answer(), "no gap", "{}", d.verdict_line);
    }

    fn switch(n: &str) -> Candidate {
        Candidate {
            effect: by_name(n).unwrap(),
            params: Vec::new(),
        }
    }

    fn held_out_x3() -> Holdout {
        Holdout::Condition {
            name: "x".into(),
            values: vec![3.0],
        }
    }

    #[test]
    fn a_noisy_candidate_pays_for_its_spread() {
        // The model reads 10; `wall_friction` gives 10 + x + 0.05 with u_sim = 0.01;
        // `moisture` gives 10 + x + 0.5 (5 u_meas off) with u_sim = 5.
        let sim = Mock(|x, on| {
            if on("wall_friction").is_some() {
                (10.0 + x + 0.05, 0.01)
            } else if on("moisture").is_some() {
                (10.0 + x + 0.5, 5.0)
            } else {
                (10.0, 0.0)
            }
        });
        let cands = [switch("moisture"), switch("wall_friction")];
        let d = diagnose(
            &measured_line(),
            &sim,
            &cands,
            &held_out_x3(),
            &Options::default(),
        )
        .unwrap();
        let rank = &d.stages[0].ranking;
        let get = |n: &str| rank.iter().find(|c| c.effect == n).unwrap();
        let (noisy, accurate) = (get("moisture"), get("wall_friction"));
        // z = 0.5/√(0.1² + 5²) = 0.09998 against 0.05/√(0.1² + 0.01²) = 0.4975:
        // χ² alone would pick the noisy candidate.
        assert!((noisy.heldout_chi2[1] - 0.25 / 25.01).abs() < 1e-9);
        assert!((accurate.heldout_chi2[1] - 0.0025 / 0.0101).abs() < 1e-9);
        // −2 ln L adds ln(1 + 5²/0.1²) = 7.824 and ln(1 + 0.01²/0.1²) = 0.00995.
        assert!((noisy.aic - (0.25 / 25.01 + 2501f64.ln())).abs() < 1e-9);
        assert!((accurate.aic - (0.0025 / 0.0101 + 1.01f64.ln())).abs() < 1e-9);
        assert_eq!(d.verdict.answer(), "wall_friction");
        // Akaike weight against the noisy one (and "no effect", A = 900): 1/(1 + e^(−ΔA/2)).
        let w = 1.0 / (1.0 + (-(noisy.aic - accurate.aic) / 2.0).exp());
        assert!((accurate.weight - w).abs() < 1e-9, "{}", accurate.weight);
    }

    #[test]
    fn a_held_out_split_without_a_gap_confirms_no_effect() {
        // The model is 1 below the data at x = 1, 2 (z = −10: a gap) and 0.09 below at
        // x = 3 (z = −0.9, held out: no gap). `wall_friction` fits all three exactly.
        let sim = Mock(|x, on| {
            let off = if on("wall_friction").is_some() {
                0.0
            } else if x < 2.5 {
                1.0
            } else {
                0.09
            };
            (10.0 + x - off, 0.0)
        });
        let d = diagnose(
            &measured_line(),
            &sim,
            &[switch("wall_friction")],
            &held_out_x3(),
            &Options::default(),
        )
        .unwrap();
        let c = &d.stages[0].ranking[0];
        // RMS z 0.9 → 0: a 100 % shrink of noise, but δ = √max(0, 0.81 − 1) = 0 before.
        assert!((c.heldout_rms[0] - 0.9).abs() < 1e-9 && c.heldout_rms[1].abs() < 1e-9);
        assert_eq!(discrepancy_shrink(0.9, 0.0), 0.0);
        assert_eq!(d.verdict.answer(), "unexplained", "{}", d.verdict_line);
    }

    /// `wall_friction` with one parameter p in [0, 2]: the model is `gap` below the
    /// data at x = 1, 2 (training) and 1.0 below at x = 3 (held out); p shifts it up
    /// by p·gap and p·1.0, so p = 1 fits every observation exactly.
    fn fitted(law: Law, alpha: Option<f64>) -> Diagnosis {
        let cand = Candidate {
            effect: by_name("wall_friction").unwrap(),
            params: vec![ParamSpec::new("p", 0.0, 2.0, "1")],
        };
        let opts = Options {
            train_alpha: alpha,
            ..Options::default()
        };
        diagnose(&measured_line(), &Mock(law), &[cand], &held_out_x3(), &opts).unwrap()
    }

    fn small_training_gap(x: f64, on: &dyn Fn(&str) -> Option<f64>) -> (f64, f64) {
        let g = if x < 2.5 { 0.1 } else { 1.0 };
        (
            10.0 + x - g * (1.0 - on("wall_friction").unwrap_or(0.0)),
            0.0,
        )
    }

    fn large_training_gap(x: f64, on: &dyn Fn(&str) -> Option<f64>) -> (f64, f64) {
        let g = if x < 2.5 { 0.3 } else { 1.0 };
        (
            10.0 + x - g * (1.0 - on("wall_friction").unwrap_or(0.0)),
            0.0,
        )
    }

    #[test]
    fn the_training_gate_rejects_a_fit_the_training_data_do_not_support() {
        // Training z = −1, −1 → 0: the fit lowers −2 ln L by 2 < χ²_{1,0.95} = 3.841.
        assert!((train_gate(Some(0.05), 1) - 3.841_458_820_694_124).abs() < 1e-9);
        let open = fitted(small_training_gap, None);
        assert_eq!(
            open.verdict.answer(),
            "wall_friction",
            "{}",
            open.verdict_line
        );
        let c = &open.stages[0].ranking[0];
        assert!(
            (c.folds[0].train_nll[0] - 2.0).abs() < 1e-9,
            "{:?}",
            c.folds[0]
        );
        assert!(c.folds[0].train_nll[1] < 1e-6, "{:?}", c.folds[0]);
        let gated = fitted(small_training_gap, Some(0.05));
        assert!(!gated.stages[0].ranking[0].train_supported);
        assert_eq!(
            gated.verdict.answer(),
            "unexplained",
            "{}",
            gated.verdict_line
        );
        // Training z = −3, −3: a gain of 18 passes the same gate.
        let strong = fitted(large_training_gap, Some(0.05));
        assert!(strong.stages[0].ranking[0].train_supported);
        assert_eq!(
            strong.verdict.answer(),
            "wall_friction",
            "{}",
            strong.verdict_line
        );
    }

    #[test]
    fn the_pooled_score_charges_a_re_draw_for_the_training_gap_it_leaves() {
        // The model is 0.3 below the data at x = 1, 2 (z = −3) and 0.25 below at the
        // held-out x = 3. `wall_friction` (p = 1) closes the training gap and leaves
        // z = +1.2 held out; `moisture` only re-draws the held-out point (z = 0).
        fn law(x: f64, on: &dyn Fn(&str) -> Option<f64>) -> (f64, f64) {
            let held = x > 2.5;
            let g = if held { 0.25 } else { 0.3 };
            if on("moisture").is_some() {
                return (10.0 + x - if held { 0.0 } else { g }, 0.0);
            }
            let p = on("wall_friction").unwrap_or(0.0);
            (
                10.0 + x - g * (1.0 - p) + if held && p > 0.0 { 0.12 } else { 0.0 },
                0.0,
            )
        }
        let cands = [
            switch("moisture"),
            Candidate {
                effect: by_name("wall_friction").unwrap(),
                params: vec![ParamSpec::new("p", 0.0, 2.0, "1")],
            },
        ];
        let run = |score| {
            let opts = Options {
                score,
                ..Options::default()
            };
            diagnose(&measured_line(), &Mock(law), &cands, &held_out_x3(), &opts).unwrap()
        };
        // Held out only: A = 0 (moisture) against 1.2² + 2 = 3.44, so moisture is
        // selected; it leaves the training split at z = −3, −3, so it explains nothing.
        let held = run(Score::HeldOut);
        assert_eq!(held.selected[0].0, "moisture");
        assert_eq!(
            held.verdict.answer(),
            "unexplained",
            "{}",
            held.verdict_line
        );
        assert!(
            held.verdict_line
                .contains("moisture leaves a gap on the training split: RMS z_N 3.00"),
            "{}",
            held.verdict_line
        );
        // Pooled: moisture adds its training 3² + 3² = 18; wall friction adds 0.
        let pooled = run(Score::Pooled);
        let get = |n: &str| {
            pooled.stages[0]
                .ranking
                .iter()
                .find(|c| c.effect == n)
                .unwrap()
        };
        assert!((get("moisture").aic - 18.0).abs() < 1e-9);
        assert!((get("wall_friction").aic - 3.44).abs() < 1e-6);
        assert_eq!(
            pooled.verdict.answer(),
            "wall_friction",
            "{}",
            pooled.verdict_line
        );
    }

    /// Three scores of 1.6 in one (test, quantity) group: the training split's two
    /// have the level 1.6·2/√2 = 2.263, within their bound Φ⁻¹(1 − 0.05/6) = 2.394;
    /// with the held-out one the level is 1.6·√3 = 2.771, beyond Φ⁻¹(1 − 0.05/8) =
    /// 2.498, and the note names it.
    #[test]
    fn the_training_note_names_a_level_only_both_splits_exceed() {
        let groups = Groups {
            of_obs: vec![Some(0); 3],
            names: vec!["compression/axial_strain".into()],
        };
        let score = |z| GapScore {
            z,
            group: Some(0),
            pooled: None,
        };
        let training = GapTest::of(&[score(1.6), score(1.6)], &groups);
        let both = GapTest::of(&[score(1.6), score(1.6), score(1.6)], &groups);
        assert!((training.levels[0].z - 1.6 * 2f64.sqrt()).abs() < 1e-12);
        assert!(
            (training.bound - 2.393980).abs() < 1e-5,
            "{}",
            training.bound
        );
        assert!((both.bound - 2.497705).abs() < 1e-5, "{}", both.bound);
        let after = [1, 2].map(|i| (i, format!("axial strain #{i}"), 2.5, 1.6, 1.6));
        let note = |held_out_gap| {
            training_gap_note(
                &["rate_dependence".into()],
                &after,
                [&training, &both],
                held_out_gap,
            )
        };
        assert!(
            note(false).ends_with(
                ", level of compression/axial_strain over 3 conditions of both splits z_N 2.77 > 2.50"
            ),
            "{}",
            note(false)
        );
        assert!(note(false).contains("RMS z_N 1.60"), "{}", note(false));
        assert_eq!(note(true), "");
    }
}
