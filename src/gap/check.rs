//! Check quantities: measured quantities held out of the fit and the ranking,
//! which an explanation must also predict.
//!
//! The hold-out of [`super::diagnose`] splits the data by condition or test; a
//! check splits it by quantity. The candidates are fitted and ranked without the
//! check quantities; an answer "explained by E" then stands only if the model with
//! E, at its first fold's fit, leaves the check quantities without a gap (the gap
//! test of [`super::gap_test`]). This is a posterior predictive check on data the
//! fit did not see (Gelman, Meng & Stern 1996, Stat. Sinica 6:733), the
//! validation of a model on a quantity it was not calibrated on (Oberkampf & Roy
//! 2010, *Verification and Validation in Scientific Computing* §12.1). Two
//! effects that act alike on the fitted quantities but not on the check ones are
//! told apart this way, and an effect outside the catalogue that a catalogue
//! effect mimics on the fitted quantities reads "unexplained".
//!
//! An effect may be right and its fit wrong: fitted on part of the data, a
//! magnitude can absorb the seed error of the model and overshoot (a parameter
//! driven to the edge of its range, Brynjarsdóttir & O'Hagan 2014). So where one
//! effect is selected and the check fails at its fit, the levels of its fitting
//! grid are tried on the training split of every quantity, the check quantities
//! included (runs the fit has made): if one leaves no gap there, the effect is
//! consistent with all the data at some magnitude (a goodness-of-fit test of the
//! effect as a family, not of one estimate), and the answer stands, not
//! confident, naming that level.
//!
//! A gap on the check quantities alone is a gap, not diagnosed: the verdict is
//! "no candidate explains the gap", and the line says to fit those quantities
//! to diagnose it.

use std::borrow::Cow;

use serde::Serialize;

use super::diagnose::{
    Ctx, Diagnosis, Holdout, Verdict, grid_points, grid_to_params, selected_effects,
};
use super::effects::{Active, Candidate, by_name};
use super::gap_test::{GapScore, GapTest};
use super::measured::MeasuredSet;
use super::model::Simulator;
use crate::error::{Error, Result};

/// The check of a diagnosis (`check` in `diagnosis.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Check {
    /// Quantities held out of the fit and the ranking.
    pub quantities: Vec<String>,
    /// The gap test of the check observations against the model as it is.
    pub before: GapTest,
    /// The same with the selected effects at the first fold's fit (`None`: no
    /// effect selected).
    pub after: Option<GapTest>,
    /// Per check observation: label, z before, z after, z_N after (after = before
    /// without selected effects).
    pub observations: Vec<(String, f64, f64, f64)>,
    /// Where the check fails at the fit of a single selected effect: the grid
    /// level with the smallest RMS z_N among those that leave the training split
    /// of every quantity without a gap, as `effect.param = value, …` (`None`: the
    /// check passes at the fit, or no level does).
    pub consistent_level: Option<String>,
    /// Effects the check refuted at their fit, in order: each left the catalogue
    /// and the diagnosis ran again without it ([`refuted`]).
    pub refuted: Vec<Refuted>,
    /// The fitted quantities showed no gap and these did: the diagnosis fitted
    /// them too, and checked nothing ([`fit_too`]).
    pub fitted_too: bool,
}

/// An effect selected first whose fit leaves a gap on the check quantities.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Refuted {
    /// The effect.
    pub effect: String,
    /// The check's gap test at its first fold's fit.
    pub after: GapTest,
}

/// The first selected effect of `d` if its fit leaves a gap on the check
/// quantities (`check` of `d`): a posterior predictive check that fails rejects
/// the model it checks (Gelman, Meng & Stern 1996), and the next candidate may
/// explain both the fitted and the check quantities.
pub fn refuted(d: &Diagnosis, check: &Check, tau: f64) -> Option<Refuted> {
    let Verdict::Explained { effects, .. } = &d.verdict else {
        return None;
    };
    let after = check.after.as_ref().filter(|a| a.gap(tau))?;
    Some(Refuted {
        effect: effects[0].clone(),
        after: after.clone(),
    })
}

/// Splits `set` into the observations to fit and those of the check
/// `quantities`, each in file order; `None` when there are no check quantities.
pub fn split(set: &MeasuredSet, quantities: &[String]) -> Result<Option<[MeasuredSet; 2]>> {
    if quantities.is_empty() {
        return Ok(None);
    }
    if let Some(q) = quantities
        .iter()
        .find(|q| !set.observations.iter().any(|o| &o.quantity == *q))
    {
        return Err(Error::Invalid(format!(
            "check quantity `{q}`: {} has no observation of it",
            set.file.display()
        )));
    }
    let (check, fit): (Vec<_>, Vec<_>) = set
        .observations
        .iter()
        .cloned()
        .partition(|o| quantities.contains(&o.quantity));
    if fit.is_empty() {
        return Err(Error::Invalid(format!(
            "check quantities {}: every observation of {} is one, nothing is left to fit",
            quantities.join(", "),
            set.file.display()
        )));
    }
    let part = |observations| MeasuredSet {
        file: set.file.clone(),
        observations,
    };
    Ok(Some([part(fit), part(check)]))
}

/// The observations of `set` that a diagnosis with the check `quantities` fits
/// (the ones its residuals index): `set` itself without check quantities.
pub fn fitted<'a>(set: &'a MeasuredSet, quantities: &[String]) -> Result<Cow<'a, MeasuredSet>> {
    Ok(match split(set, quantities)? {
        Some([fit, _]) => Cow::Owned(fit),
        None => Cow::Borrowed(set),
    })
}

/// The first answer with its check, or, where the check refutes it, the first
/// answer of the diagnoses without the refuted effects (`rediagnose` of the
/// remaining candidates) that passes its check (`recheck`); the effects refuted
/// on the way in [`Check::refuted`]. Without a passing answer the first stands.
pub fn replace_refuted(
    first: (Diagnosis, Check),
    candidates: &[Candidate],
    mut rediagnose: impl FnMut(&[Candidate]) -> Result<Diagnosis>,
    mut recheck: impl FnMut(&Diagnosis) -> Result<Check>,
    tau: f64,
) -> Result<(Diagnosis, Check)> {
    let mut pool = candidates.to_vec();
    let mut refuted_effects = Vec::new();
    let mut answer = None;
    let mut next = refuted(&first.0, &first.1, tau);
    while let Some(r) = next.take() {
        pool.retain(|c| c.effect.name() != r.effect);
        refuted_effects.push(r);
        let d = rediagnose(&pool)?;
        if !matches!(d.verdict, Verdict::Explained { .. }) {
            break;
        }
        let c = recheck(&d)?;
        next = refuted(&d, &c, tau);
        if next.is_none() {
            answer = Some((d, c));
        }
    }
    let (d, mut check) = answer.unwrap_or(first);
    check.refuted = refuted_effects;
    Ok((d, check))
}

/// The observations whose residuals `d` holds: [`fitted`], or every one of
/// `set` where `d` fitted the check quantities too ([`Check::fitted_too`]).
pub fn fitted_by<'a>(
    set: &'a MeasuredSet,
    d: &Diagnosis,
    quantities: &[String],
) -> Result<Cow<'a, MeasuredSet>> {
    if d.check.as_ref().is_some_and(|c| c.fitted_too) {
        return Ok(Cow::Borrowed(set));
    }
    fitted(set, quantities)
}

/// The diagnosis `d` of every quantity, made because the check quantities alone
/// show a gap (`check`, from the diagnosis without them, which found none): a
/// gap the fitted quantities do not see can only be diagnosed where it lies.
pub fn fit_too(d: &mut Diagnosis, mut check: Check, tau: f64) {
    d.verdict_line = format!(
        "a gap on the check quantities ({}) alone ({}), so they are fitted too: {}",
        check.quantities.join(", "),
        check.before.reason(tau),
        d.verdict_line
    );
    check.after = None;
    check.fitted_too = true;
    d.check = Some(check);
}

/// Tests the check observations `set` (of the data `all`) before and after the
/// effects that `d` selected, at the first fold's fit; where that fails, seeks a
/// consistent grid level ([`consistent_level`]).
pub fn run(
    all: &MeasuredSet,
    set: &MeasuredSet,
    sim: &dyn Simulator,
    d: &Diagnosis,
    holdout: &Holdout,
    tau: f64,
) -> Result<Check> {
    let ctx = Ctx::new(set, sim)?;
    let before = ctx.gap_test();
    let effects = selected_effects(d);
    let mut observations = Vec::new();
    let mut scores = Vec::new();
    for (i, b) in ctx.baseline.iter().enumerate() {
        let after = ctx.eval(i, &effects)?.0;
        observations.push((b.label.clone(), b.z, after.z, after.gap_score()));
        scores.push(GapScore::of(&after, &ctx.groups));
    }
    let after = (!effects.is_empty()).then(|| GapTest::of(&scores, &ctx.groups));
    let consistent_level = match &after {
        Some(a) if a.gap(tau) => consistent_level(all, sim, d, holdout, tau)?,
        _ => None,
    };
    Ok(Check {
        quantities: set.observations.iter().fold(Vec::new(), |mut v, o| {
            if !v.contains(&o.quantity) {
                v.push(o.quantity.clone());
            }
            v
        }),
        before,
        after,
        observations,
        consistent_level,
        refuted: Vec::new(),
        fitted_too: false,
    })
}

/// The level of the fitting grid of the one effect `d` selected at which the
/// first fold's training split of `all` (every quantity) shows no gap, the one
/// with the smallest RMS z_N if several do; `None` if none does or `d` selected
/// more or fewer than one effect.
fn consistent_level(
    all: &MeasuredSet,
    sim: &dyn Simulator,
    d: &Diagnosis,
    holdout: &Holdout,
    tau: f64,
) -> Result<Option<String>> {
    let [(name, fitted)] = d.selected.as_slice() else {
        return Ok(None);
    };
    let Some(effect) = by_name(name) else {
        return Ok(None);
    };
    let ctx = Ctx::new(all, sim)?;
    let held = holdout.folds(all)?.swap_remove(0);
    let mut train: Vec<usize> = (0..all.observations.len())
        .filter(|i| !held.contains(i))
        .collect();
    if train.is_empty() {
        // No hold-out: the fit saw every observation.
        train = held;
    }
    let bounds: Vec<[f64; 2]> = fitted.iter().map(|f| f.bounds).collect();
    let mut best: Option<(f64, Vec<f64>)> = None;
    for u in grid_points(fitted.len()) {
        let params = grid_to_params(&u, &bounds);
        let on = [Active {
            effect,
            params: params.clone(),
        }];
        let mut scores = Vec::with_capacity(train.len());
        for &i in &train {
            scores.push(GapScore::of(&ctx.eval(i, &on)?.0, &ctx.groups));
        }
        let g = GapTest::of(&scores, &ctx.groups);
        if !g.gap(tau) && best.as_ref().is_none_or(|b| g.rms < b.0) {
            best = Some((g.rms, params));
        }
    }
    Ok(best.map(|(_, params)| {
        fitted
            .iter()
            .zip(params)
            .map(|(f, v)| format!("{name}.{} = {}", f.name, super::plain(v, 3)))
            .collect::<Vec<_>>()
            .join(", ")
    }))
}

/// Applies the check to the verdict: an explanation that leaves a gap on the
/// check quantities explains nothing ("no candidate explains the gap") unless
/// another level of its grid fits every quantity (then it stands, not
/// confident); a gap on the check quantities alone is not diagnosed.
pub fn apply(d: &mut Diagnosis, check: Check, tau: f64) {
    let worst = |after: bool| {
        check
            .observations
            .iter()
            .map(|o| (o.0.as_str(), if after { o.3 } else { o.1 }))
            .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
            .map(|(l, z)| format!("largest {l} (z = {})", super::plain(z, 3)))
            .unwrap_or_default()
    };
    let names = check.quantities.join(", ");
    match (&mut d.verdict, &check.after) {
        (Verdict::Explained { check_level, .. }, Some(after))
            if after.gap(tau) && check.consistent_level.is_some() =>
        {
            let level = check.consistent_level.clone().unwrap_or_default();
            d.verdict_line.push_str(&format!(
                "; not confident: the check quantities ({names}) disagree at the fit ({}, {}) and agree at {level} on the training split",
                after.reason(tau),
                worst(true)
            ));
            *check_level = Some(level);
        }
        (Verdict::Explained { effects, .. }, Some(after)) if after.gap(tau) => {
            let best_partial = d
                .stages
                .first()
                .and_then(|s| s.ranking.iter().find(|c| c.effect == effects[0]))
                .map(|c| (c.effect.clone(), c.shrink));
            d.verdict_line = format!(
                "no candidate explains the gap: {} fits the other quantities (held-out RMS z {:.2} → {:.2}) but leaves a gap on the check quantities ({names}): {}, {}",
                effects.join(" + "),
                d.heldout_rms[0],
                d.heldout_rms[1],
                after.reason(tau),
                worst(true)
            );
            d.verdict = Verdict::Unexplained { best_partial };
        }
        (Verdict::NoGap, _) if check.before.gap(tau) => {
            d.verdict_line = format!(
                "no candidate explains the gap: a gap on the check quantities ({names}) alone, not diagnosed (they are not fitted; fit them to diagnose it): {}, {}; the fitted ones: {}",
                check.before.reason(tau),
                worst(false),
                d.verdict_line
            );
            d.verdict = Verdict::Unexplained { best_partial: None };
        }
        _ => {}
    }
    let list = |r: &[Refuted]| {
        r.iter()
            .map(|r| format!("{} ({})", r.effect, r.after.reason(tau)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    // A replacement names what it replaced; a first answer kept by its grid
    // level, or refuted with no replacement, names the others the check refuted.
    match (&d.verdict, check.refuted.split_first()) {
        (Verdict::Explained { effects, .. }, Some((first, _))) if effects[0] != first.effect => {
            d.verdict_line.push_str(&format!(
                "; the check quantities ({names}) refuted {} at the fit first",
                list(&check.refuted)
            ));
        }
        (v @ (Verdict::Explained { .. } | Verdict::Unexplained { .. }), Some((_, rest)))
            if !rest.is_empty() =>
        {
            let kept = matches!(v, Verdict::Explained { .. });
            d.verdict_line.push_str(&format!(
                "; {}the check also refutes {} at their fits",
                if kept { "without it, " } else { "" },
                list(rest)
            ));
        }
        _ => {}
    }
    d.check = Some(check);
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;
    use crate::gap::diagnose::{Holdout, Options, diagnose};
    use crate::gap::effects::{Active, Candidate, ParamSpec, by_name};
    use crate::gap::measured::{self, Replicate};
    use crate::gap::model::{Query, Simulated};

    /// Model: q = 10 + x and r = 5 + x, no seed spread; each active effect adds
    /// its p times the gains (on q, on r) the function gives its name.
    struct Lifts(fn(&str) -> (f64, f64));

    /// Every effect lifts q and r alike.
    const ALIKE: Lifts = Lifts(alike);
    /// `wall_friction` lifts q only, `moisture` r only, the others both alike.
    const BY_NAME: Lifts = Lifts(by_effect);

    fn alike(_: &str) -> (f64, f64) {
        (1.0, 1.0)
    }

    fn by_effect(name: &str) -> (f64, f64) {
        match name {
            "wall_friction" => (1.0, 0.0),
            "moisture" => (0.0, 1.0),
            _ => (1.0, 1.0),
        }
    }

    impl Simulator for Lifts {
        fn describe(&self) -> String {
            "mock, two quantities".into()
        }
        fn supports_effects(&self) -> bool {
            true
        }
        fn simulate(&self, q: &Query, effects: &[Active]) -> Result<Simulated> {
            let x = q.condition.map_or(0.0, |c| c.value);
            let (mut dq, mut dr) = (0.0, 0.0);
            for a in effects {
                let (gq, gr) = (self.0)(a.effect.name());
                dq += gq * a.params[0];
                dr += gr * a.params[0];
            }
            let v = match q.quantity {
                "q" => 10.0 + x + dq,
                _ => 5.0 + x + dr,
            };
            Ok(Simulated {
                replicates: vec![Replicate::Scalar(v), Replicate::Scalar(v)],
                applied: vec![true; effects.len()],
            })
        }
        fn runs(&self) -> u64 {
            0
        }
        fn independent_conditions(&self) -> bool {
            false
        }
    }

    /// Measured q = 11 + x and r = 5 + x + `r_shift` at x = 1, 2, 3, u = 0.1.
    fn data(r_shift: f64) -> MeasuredSet {
        data_u(r_shift, 0.1)
    }

    /// [`data`] with the uncertainty `u` of every value.
    fn data_u(r_shift: f64, u: f64) -> MeasuredSet {
        let mut csv = String::from(
            "test,condition_name,condition_value,quantity,value,unit,seed,uncertainty\n",
        );
        for x in [1.0, 2.0, 3.0] {
            for seed in [1, 2] {
                csv.push_str(&format!("t,x,{x},q,{},1,{seed},{u}\n", 11.0 + x));
                csv.push_str(&format!("t,x,{x},r,{},1,{seed},{u}\n", 5.0 + x + r_shift));
            }
        }
        measured::parse(&csv, Path::new("m.csv")).unwrap()
    }

    fn run(set: &MeasuredSet, sim: &dyn Simulator) -> Diagnosis {
        run_with(set, sim, &["moisture"])
    }

    /// The diagnosis of `set` with r checked, x = 3 held out, and the candidates
    /// `names`, each with p ∈ [0, 2].
    fn run_with(set: &MeasuredSet, sim: &dyn Simulator, names: &[&str]) -> Diagnosis {
        let cands: Vec<Candidate> = names
            .iter()
            .map(|n| Candidate {
                effect: by_name(n).unwrap(),
                params: vec![ParamSpec::new("p", 0.0, 2.0, "1")],
            })
            .collect();
        let opts = Options {
            check_quantities: vec!["r".into()],
            ..Options::default()
        };
        let holdout = Holdout::Condition {
            name: "x".into(),
            values: vec![3.0],
        };
        diagnose(set, sim, &cands, &holdout, &opts).unwrap()
    }

    #[test]
    fn split_keeps_file_order_and_names_what_is_wrong() {
        let set = data(0.0);
        let [fit, check] = split(&set, &["r".into()]).unwrap().unwrap();
        assert_eq!(fit.observations.len(), 3);
        assert!(fit.observations.iter().all(|o| o.quantity == "q"));
        let xs: Vec<f64> = check
            .observations
            .iter()
            .map(|o| o.condition.as_ref().unwrap().value)
            .collect();
        assert_eq!(xs, [1.0, 2.0, 3.0]);
        assert!(split(&set, &[]).unwrap().is_none());
        let e = split(&set, &["s".into()]).unwrap_err().to_string();
        assert!(
            e.contains("check quantity `s`: m.csv has no observation of it"),
            "{e}"
        );
        let e = split(&set, &["q".into(), "r".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("nothing is left to fit"), "{e}");
    }

    #[test]
    fn an_effect_that_fits_q_but_not_r_explains_nothing() {
        // Measured q is 1 above the model (10 u), r as the model. The candidate
        // lifts q and r alike: p = 1 fits q exactly and leaves r 1 too high, z = 10
        // at every x.
        let d = run(&data(0.0), &ALIKE);
        let c = d.check.as_ref().unwrap();
        assert_eq!(c.quantities, ["r"]);
        assert!(c.before.rms < 1e-9 && !c.before.gap(2.0));
        let after = c.after.as_ref().unwrap();
        assert!((after.rms - 10.0).abs() < 1e-3, "{}", after.rms);
        assert_eq!(d.verdict.answer(), "unexplained", "{}", d.verdict_line);
        assert!(
            d.verdict_line
                .contains("moisture fits the other quantities")
                && d.verdict_line.contains("check quantities (r)"),
            "{}",
            d.verdict_line
        );
        // The fit and the held-out shrink are those of q alone: 10 → 0.
        assert!((d.heldout_rms[0] - 10.0).abs() < 1e-9 && d.heldout_rms[1] < 1e-3);
    }

    #[test]
    fn an_effect_that_predicts_r_stands() {
        // As above, with the measured r 1 above the model too: p = 1 fits both.
        let d = run(&data(1.0), &ALIKE);
        assert_eq!(d.verdict.answer(), "moisture", "{}", d.verdict_line);
        let c = d.check.as_ref().unwrap();
        assert!((c.before.rms - 10.0).abs() < 1e-9);
        assert!(c.after.as_ref().unwrap().rms < 1e-3);
    }

    #[test]
    fn a_fit_the_check_disputes_stands_where_another_grid_level_fits_both() {
        // Measured q 1 above the model, r 0.5 above it, u 0.2. On q alone p = 1;
        // there r is z = 2.5 off at every x, a gap. On the training split (x = 1,
        // 2) the grid levels of p ∈ [0, 2] (steps of 0.25) leave: p = 0.75, q at
        // z = −1.25 and r at 1.25; p = 1, r at 2.5 and p = 0.5, q at −2.5, beyond
        // the bound 2.498 over four scores (Φ⁻¹(1 − 0.05/8)). Only p = 0.75 fits both.
        let d = run(&data_u(0.5, 0.2), &ALIKE);
        let c = d.check.as_ref().unwrap();
        assert!((c.after.as_ref().unwrap().rms - 2.5).abs() < 1e-3);
        assert_eq!(c.consistent_level.as_deref(), Some("moisture.p = 0.75"));
        assert_eq!(d.verdict.answer(), "moisture", "{}", d.verdict_line);
        assert!(!d.verdict.confident());
        assert!(
            d.verdict_line
                .contains("agree at moisture.p = 0.75 on the training split"),
            "{}",
            d.verdict_line
        );
    }

    #[test]
    fn an_effect_the_check_refutes_gives_way_to_the_next_that_passes() {
        // Measured q 1 above the model, r as the model. Both effects fit q at p = 1
        // (tied, ranked by name: bonds first); bonds then leaves r 1 too high
        // (z = 10 at every x) and leaves the catalogue; wall friction fits q and
        // leaves r as it was.
        let d = run_with(&data(0.0), &BY_NAME, &["bonds", "wall_friction"]);
        assert_eq!(d.verdict.answer(), "wall_friction", "{}", d.verdict_line);
        let c = d.check.as_ref().unwrap();
        assert_eq!(c.refuted.len(), 1);
        assert_eq!(c.refuted[0].effect, "bonds");
        assert!((c.refuted[0].after.rms - 10.0).abs() < 1e-3);
        assert!(c.after.as_ref().unwrap().rms < 1e-3);
        assert!((d.selected[0].1[0].value - 1.0).abs() < 1e-3);
        assert!(
            d.verdict_line.contains(
                "the check quantities (r) refuted bonds (RMS z_N 10.00 > τ = 2.0) at the fit first"
            ),
            "{}",
            d.verdict_line
        );
        // Without the candidate that passes, both checks fail: unexplained, with
        // bonds (the first answer) named.
        let d = run_with(&data(0.0), &BY_NAME, &["bonds"]);
        assert_eq!(d.verdict.answer(), "unexplained", "{}", d.verdict_line);
        assert!(d.verdict_line.contains("bonds fits the other quantities"));
        // Both lift r (z = 10): unexplained, the first answer named and the other
        // refuted effect listed.
        let d = run_with(&data(0.0), &ALIKE, &["bonds", "wall_friction"]);
        assert_eq!(d.verdict.answer(), "unexplained", "{}", d.verdict_line);
        assert_eq!(d.check.as_ref().unwrap().refuted.len(), 2);
        assert!(
            d.verdict_line.contains("bonds fits the other quantities")
                && d.verdict_line.ends_with(
                    "; the check also refutes wall_friction (RMS z_N 10.00 > τ = 2.0) at their fits"
                ),
            "{}",
            d.verdict_line
        );
    }

    #[test]
    fn a_gap_on_the_check_quantities_alone_is_diagnosed_with_them_fitted() {
        // q as the model, r 1 above it: no gap on the fitted quantity.
        let mut set = data(1.0);
        for o in set.observations.iter_mut().filter(|o| o.quantity == "q") {
            for (_, r) in &mut o.replicates {
                if let Replicate::Scalar(v) = r {
                    *v -= 1.0;
                }
            }
        }
        // Fitted on q and r, the candidate (lifting both alike) settles at p = 0.5
        // and leaves both 0.5 off (z = ∓5): unexplained.
        let d = run(&set, &ALIKE);
        assert_eq!(d.verdict.answer(), "unexplained", "{}", d.verdict_line);
        assert!(
            d.verdict_line.starts_with(
                "a gap on the check quantities (r) alone (RMS z_N 10.00 > τ = 2.0), so they are fitted too: no candidate explains the gap"
            ),
            "{}",
            d.verdict_line
        );
        assert!(d.check.as_ref().unwrap().fitted_too);
        assert_eq!(
            fitted_by(&set, &d, &["r".into()])
                .unwrap()
                .observations
                .len(),
            6
        );
        // An effect that lifts r alone (moisture here) explains it once r is fitted.
        let d = run(&set, &BY_NAME);
        assert_eq!(d.verdict.answer(), "moisture", "{}", d.verdict_line);
        assert!((d.selected[0].1[0].value - 1.0).abs() < 1e-3);
        assert_eq!(d.residuals.len(), 6);
    }
}
