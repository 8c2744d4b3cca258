//! Analysis of variance for a fitted polynomial model, with the statistics
//! Design-Expert reports.
//!
//! Sources: Montgomery, *Design and Analysis of Experiments* (8th ed.):
//! §10.3 (regression ANOVA, extra sum of squares), §6.8 (curvature from
//! centre points), §11.2 / §10.3 (lack of fit vs pure error), §10.6
//! (PRESS, R²_pred); Stat-Ease *Design-Expert* help, "ANOVA output" (adequate
//! precision).

use super::DoeError;
use super::design::Coding;
use super::fit::{OlsFit, ols};
use super::model::{Term, design_matrix, model_row};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};
use statrs::distribution::{ContinuousCDF, FisherSnedecor, StudentsT};

/// Upper tail P(F > f) of the F(d1, d2) distribution (statrs FisherSnedecor).
pub fn f_sf(f: f64, d1: f64, d2: f64) -> Option<f64> {
    FisherSnedecor::new(d1, d2).ok().map(|d| d.sf(f))
}

/// Quantile F(p; d1, d2), e.g. `f_quantile(0.95, 1.0, 3.0)` = 10.128.
pub fn f_quantile(p: f64, d1: f64, d2: f64) -> Option<f64> {
    FisherSnedecor::new(d1, d2).ok().map(|d| d.inverse_cdf(p))
}

/// Quantile t(p; ν) of Student's t, e.g. `t_quantile(0.975, 7.0)` = 2.3646.
pub fn t_quantile(p: f64, df: f64) -> Option<f64> {
    StudentsT::new(0.0, 1.0, df).ok().map(|d| d.inverse_cdf(p))
}

/// Which sums of squares are reported for the individual terms.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default, clap::ValueEnum)]
pub enum SsType {
    /// Partial (Type III, adjusted; Design-Expert's default): SS of a term
    /// given all the other terms.
    #[default]
    Partial,
    /// Sequential (Type I): SS of a term given the terms before it.
    Sequential,
}

/// The data to fit: runs (coded units) × variables, and one response.
#[derive(Debug, Clone)]
pub struct FitInput {
    /// Where the data came from (used in error messages).
    pub context: String,
    /// Variable names: factors, then dummy columns.
    pub var_names: Vec<String>,
    /// Number of leading variables that are factors.
    pub n_factors: usize,
    /// Coded levels, one row per run.
    pub runs: Vec<Vec<f64>>,
    /// Response name.
    pub response: String,
    /// Response values.
    pub y: Vec<f64>,
}

/// Options of [`anova`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AnovaOptions {
    /// SS type for the term rows.
    pub ss_type: SsType,
    /// Add the 1-df curvature contrast when the design has centre points
    /// and the model has no square terms.
    pub curvature: bool,
}

impl Default for AnovaOptions {
    fn default() -> Self {
        AnovaOptions {
            ss_type: SsType::Partial,
            curvature: true,
        }
    }
}

/// One line of an ANOVA table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AnovaRow {
    /// Source of variation.
    pub source: String,
    /// Sum of squares.
    pub ss: f64,
    /// Degrees of freedom.
    pub df: usize,
    /// Mean square SS/df.
    pub ms: f64,
    /// F value (MS / MS of the error it is tested against).
    pub f: Option<f64>,
    /// P(F_{df, df_err} > F).
    pub p: Option<f64>,
}

impl AnovaRow {
    fn new(source: &str, ss: f64, df: usize, err: Option<(f64, usize)>) -> Self {
        let ms = if df > 0 { ss / df as f64 } else { f64::NAN };
        let (f, p) = match err {
            Some((mse, dfe)) if dfe > 0 && df > 0 && mse > 0.0 => {
                let f = ms / mse;
                (Some(f), f_sf(f, df as f64, dfe as f64))
            }
            _ => (None, None),
        };
        AnovaRow {
            source: source.into(),
            ss,
            df,
            ms,
            f,
            p,
        }
    }
}

/// A fitted model with its ANOVA table and summary statistics.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FitReport {
    /// Response name.
    pub response: String,
    /// Variable names (factors then dummies).
    pub var_names: Vec<String>,
    /// Number of factors.
    pub n_factors: usize,
    /// Model terms (intercept first), not including the curvature contrast.
    pub terms: Vec<Term>,
    /// Coefficients in coded units, one per term.
    pub coefficients: Vec<f64>,
    /// Standard errors of the coefficients.
    pub std_errors: Vec<f64>,
    /// Model row (SS of all terms together; its F is tested against the residual).
    pub model: AnovaRow,
    /// One row per non-intercept term, SS of the chosen [`SsType`].
    pub term_rows: Vec<AnovaRow>,
    /// Sequential (Type I) SS per non-intercept term.
    pub ss_sequential: Vec<f64>,
    /// Partial (Type III) SS per non-intercept term.
    pub ss_partial: Vec<f64>,
    /// Curvature contrast from the centre points (1 df), when fitted.
    pub curvature: Option<AnovaRow>,
    /// Residual (error) row.
    pub residual: AnovaRow,
    /// Lack of fit, when there are replicated points and df left over.
    pub lack_of_fit: Option<AnovaRow>,
    /// Pure error from replicated points, when there are any.
    pub pure_error: Option<AnovaRow>,
    /// Corrected total.
    pub total: AnovaRow,
    /// R² = 1 − SS_E/SS_T.
    pub r2: f64,
    /// Adjusted R² = 1 − (SS_E/df_E)/(SS_T/(n − 1)).
    pub adj_r2: f64,
    /// PRESS = Σ (e_i/(1 − h_ii))²; None when a leverage is 1.
    pub press: Option<f64>,
    /// Predicted R² = 1 − PRESS/SS_T.
    pub pred_r2: Option<f64>,
    /// Adequate precision (Design-Expert): (max ŷ − min ŷ)/sqrt(p σ̂²/n).
    pub adeq_precision: Option<f64>,
    /// Residual mean square σ̂².
    pub mse: f64,
    /// Residual degrees of freedom.
    pub df_resid: usize,
    /// Number of runs.
    pub n_runs: usize,
    /// Fitted values at the runs.
    pub fitted: Vec<f64>,
    /// (XᵀX)⁻¹ restricted to the model terms (row-major), for prediction intervals.
    pub xtx_inv: Vec<Vec<f64>>,
    /// Remarks (e.g. no pure-error df).
    pub notes: Vec<String>,
}

impl FitReport {
    /// Prediction ŷ(x) in coded units (curvature contrast taken as 0).
    pub fn predict(&self, x: &[f64]) -> f64 {
        super::model::predict(&self.terms, &self.coefficients, x)
    }
}

fn is_centre(run: &[f64]) -> bool {
    run.iter().all(|&v| v == 0.0)
}

fn sse_of(x_full: &DMatrix<f64>, cols: &[usize], y: &[f64], ctx: &str) -> Result<f64, DoeError> {
    let x = x_full.select_columns(cols);
    Ok(ols(&x, y, ctx)?.sse)
}

/// Pure-error SS and df from groups of runs at identical settings
/// (Montgomery §10.3.3 / eq. 11.x): SS_PE = Σ_groups Σ (y − ȳ_group)².
pub fn pure_error(runs: &[Vec<f64>], y: &[f64]) -> (f64, usize) {
    let mut seen = vec![false; runs.len()];
    let (mut ss, mut df) = (0.0, 0usize);
    for i in 0..runs.len() {
        if seen[i] {
            continue;
        }
        let g: Vec<usize> = (i..runs.len()).filter(|&j| runs[j] == runs[i]).collect();
        for &j in &g {
            seen[j] = true;
        }
        if g.len() > 1 {
            let m = g.iter().map(|&j| y[j]).sum::<f64>() / g.len() as f64;
            ss += g.iter().map(|&j| (y[j] - m).powi(2)).sum::<f64>();
            df += g.len() - 1;
        }
    }
    (ss, df)
}

/// Fit `terms` (intercept first) to the data and build the ANOVA table.
///
/// - Model SS = SS_T − SS_E(model terms); term SS: partial = SS_E(without
///   the term) − SS_E(full), sequential = drop in SS_E when the term is added
///   after the terms before it (Montgomery §10.3.3, extra sum of squares).
/// - Curvature (Montgomery eq. 6.30): a centre-point indicator column, whose
///   SS equals n_F n_C (ȳ_F − ȳ_C)²/(n_F + n_C) for a two-level design.
/// - Lack of fit: SS_LOF = SS_E − SS_PE, F = MS_LOF/MS_PE (Montgomery §10.3.3).
pub fn anova(input: &FitInput, terms: &[Term], opts: AnovaOptions) -> Result<FitReport, DoeError> {
    let n = input.y.len();
    let ctx = format!("{} (response {})", input.context, input.response);
    if terms.is_empty() || !terms[0].is_intercept() {
        return Err(DoeError::bad_arg(
            "model",
            "the first term must be the intercept",
        ));
    }
    let has_square = terms
        .iter()
        .any(|t| t.powers[..input.n_factors].iter().any(|&p| p >= 2));
    let n_centre = input.runs.iter().filter(|r| is_centre(r)).count();
    let use_curv = opts.curvature && !has_square && n_centre > 0 && n_centre < n;
    let p_model = terms.len();
    let mut x = design_matrix(terms, &input.runs);
    if use_curv {
        let c: Vec<f64> = input
            .runs
            .iter()
            .map(|r| if is_centre(r) { 1.0 } else { 0.0 })
            .collect();
        x = x.insert_column(p_model, 0.0);
        for i in 0..n {
            x[(i, p_model)] = c[i];
        }
    }
    let p = x.ncols();
    if n <= p {
        return Err(DoeError::NotEnoughRuns {
            context: ctx,
            message: format!("{n} runs leave no residual degrees of freedom for {p} parameters"),
        });
    }
    let full: OlsFit = ols(&x, &input.y, &ctx)?;
    let df_e = full.df_resid;
    let mse = full.sse / df_e as f64;
    let err = Some((mse, df_e));
    let ybar = input.y.iter().sum::<f64>() / n as f64;
    let sst: f64 = input.y.iter().map(|v| (v - ybar).powi(2)).sum();
    let all: Vec<usize> = (0..p).collect();
    let model_cols: Vec<usize> = (0..p_model).collect();
    let sse_model = if use_curv {
        sse_of(&x, &model_cols, &input.y, &ctx)?
    } else {
        full.sse
    };
    let model = AnovaRow::new("Model", sst - sse_model, p_model - 1, err);
    // Sequential SS.
    let mut ss_seq = Vec::new();
    let mut prev = sst;
    for j in 1..p_model {
        let cols: Vec<usize> = (0..=j).collect();
        let s = sse_of(&x, &cols, &input.y, &ctx)?;
        ss_seq.push(prev - s);
        prev = s;
    }
    // Partial SS.
    let mut ss_par = Vec::new();
    for j in 1..p_model {
        let cols: Vec<usize> = all.iter().cloned().filter(|&c| c != j).collect();
        ss_par.push(sse_of(&x, &cols, &input.y, &ctx)? - full.sse);
    }
    let chosen = match opts.ss_type {
        SsType::Partial => &ss_par,
        SsType::Sequential => &ss_seq,
    };
    let term_rows = (1..p_model)
        .map(|j| AnovaRow::new(&terms[j].name(&input.var_names), chosen[j - 1], 1, err))
        .collect();
    let curvature = if use_curv {
        Some(AnovaRow::new("Curvature", sse_model - full.sse, 1, err))
    } else {
        None
    };
    let residual = AnovaRow::new("Residual", full.sse, df_e, None);
    let (ss_pe, df_pe) = pure_error(&input.runs, &input.y);
    let mut notes = Vec::new();
    let (lack_of_fit, pure) = if df_pe > 0 && df_e > df_pe {
        let pe = (ss_pe / df_pe as f64, df_pe);
        (
            Some(AnovaRow::new(
                "Lack of Fit",
                full.sse - ss_pe,
                df_e - df_pe,
                Some(pe),
            )),
            Some(AnovaRow::new("Pure Error", ss_pe, df_pe, None)),
        )
    } else if df_pe > 0 {
        notes.push("all residual degrees of freedom are pure error: no lack-of-fit test".into());
        (None, Some(AnovaRow::new("Pure Error", ss_pe, df_pe, None)))
    } else {
        notes.push(
            "no replicated runs: no pure-error degrees of freedom, no lack-of-fit test".into(),
        );
        (None, None)
    };
    let total = AnovaRow::new("Cor Total", sst, n - 1, None);
    let r2 = 1.0 - full.sse / sst;
    let adj_r2 = 1.0 - mse / (sst / (n - 1) as f64);
    let press = if full.leverage.iter().all(|&h| h < 1.0 - 1e-10) {
        Some(
            full.residuals
                .iter()
                .zip(&full.leverage)
                .map(|(e, h)| (e / (1.0 - h)).powi(2))
                .sum::<f64>(),
        )
    } else {
        notes.push("a run has leverage 1: PRESS and predicted R² undefined".into());
        None
    };
    let pred_r2 = press.map(|pr| 1.0 - pr / sst);
    let (ymin, ymax) = full
        .fitted
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let adeq = if mse > 0.0 {
        Some((ymax - ymin) / (p as f64 * mse / n as f64).sqrt())
    } else {
        None
    };
    if use_curv {
        notes.push(
            "curvature fitted as a centre-point indicator: the intercept is the mean of the non-centre runs"
                .into(),
        );
    }
    let xtx_inv = (0..p_model)
        .map(|i| (0..p_model).map(|j| full.xtx_inv[(i, j)]).collect())
        .collect();
    Ok(FitReport {
        response: input.response.clone(),
        var_names: input.var_names.clone(),
        n_factors: input.n_factors,
        terms: terms.to_vec(),
        coefficients: full.coefficients[..p_model].to_vec(),
        std_errors: full.std_errors[..p_model].to_vec(),
        model,
        term_rows,
        ss_sequential: ss_seq,
        ss_partial: ss_par,
        curvature,
        residual,
        lack_of_fit,
        pure_error: pure,
        total,
        r2,
        adj_r2,
        press,
        pred_r2,
        adeq_precision: adeq,
        mse,
        df_resid: df_e,
        n_runs: n,
        fitted: full.fitted.clone(),
        xtx_inv,
        notes,
    })
}

/// Backward elimination with hierarchy (Design-Expert "backward, maintain
/// hierarchy"): repeatedly drop the factor term with the largest partial-F
/// P value above `alpha`, among the terms that no other remaining term
/// contains. Dummy-column terms and the intercept are never dropped.
/// Returns the final report and the dropped terms (in order).
pub fn reduce_hierarchical(
    input: &FitInput,
    terms: &[Term],
    alpha: f64,
    opts: AnovaOptions,
) -> Result<(FitReport, Vec<Term>), DoeError> {
    let mut terms = terms.to_vec();
    let mut dropped = Vec::new();
    let popts = AnovaOptions {
        ss_type: SsType::Partial,
        ..opts
    };
    loop {
        let rep = anova(input, &terms, popts)?;
        let mut worst: Option<(usize, f64)> = None;
        for j in 1..terms.len() {
            let t = &terms[j];
            let is_dummy = t.powers[input.n_factors..].iter().any(|&p| p > 0);
            let contained = terms.iter().any(|o| o != t && o.contains(t));
            if is_dummy || contained {
                continue;
            }
            if let Some(pv) = rep.term_rows[j - 1].p
                && pv > alpha
                && worst.is_none_or(|(_, w)| pv > w)
            {
                worst = Some((j, pv));
            }
        }
        match worst {
            Some((j, _)) if terms.len() > 2 => {
                dropped.push(terms.remove(j));
            }
            _ => return Ok((anova(input, &terms, opts)?, dropped)),
        }
    }
}

/// A fitted response model as saved by `xcheck doe fit --json` and read by
/// `xcheck doe optimize`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitModel {
    /// Response name.
    pub response: String,
    /// Factor names (the optimisation variables).
    pub factors: Vec<String>,
    /// Model terms over the factors (dummy columns removed).
    pub terms: Vec<Term>,
    /// Coefficients in coded units.
    pub coefficients: Vec<f64>,
    /// (XᵀX)⁻¹ for the terms.
    pub xtx_inv: Vec<Vec<f64>>,
    /// Residual mean square.
    pub mse: f64,
    /// Residual degrees of freedom.
    pub df_resid: usize,
    /// Coding per factor (coded → natural), when given.
    pub coding: Vec<Option<Coding>>,
    /// Largest |coded level| of the design: the axial distance α of a CCD.
    pub axial: f64,
    /// Smallest observed response (default lower desirability limit).
    pub y_min: f64,
    /// Largest observed response (default upper desirability limit).
    pub y_max: f64,
}

impl FitModel {
    /// Build from a report; dummy columns must not appear in the model
    /// except as main effects, which are dropped (held at 0).
    pub fn from_report(rep: &FitReport, input: &FitInput, coding: Vec<Option<Coding>>) -> Self {
        let k = rep.n_factors;
        let keep: Vec<usize> = (0..rep.terms.len())
            .filter(|&j| rep.terms[j].powers[k..].iter().all(|&p| p == 0))
            .collect();
        let axial = input
            .runs
            .iter()
            .flat_map(|r| r[..k].iter())
            .fold(0.0f64, |a, v| a.max(v.abs()));
        let (y_min, y_max) = input
            .y
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        FitModel {
            response: rep.response.clone(),
            factors: rep.var_names[..k].to_vec(),
            terms: keep
                .iter()
                .map(|&j| Term {
                    powers: rep.terms[j].powers[..k].to_vec(),
                })
                .collect(),
            coefficients: keep.iter().map(|&j| rep.coefficients[j]).collect(),
            xtx_inv: keep
                .iter()
                .map(|&i| keep.iter().map(|&j| rep.xtx_inv[i][j]).collect())
                .collect(),
            mse: rep.mse,
            df_resid: rep.df_resid,
            coding,
            axial,
            y_min,
            y_max,
        }
    }

    /// ŷ(x), x in coded units.
    pub fn predict(&self, x: &[f64]) -> f64 {
        super::model::predict(&self.terms, &self.coefficients, x)
    }

    /// Two-sided prediction interval for a new observation at x
    /// (Montgomery eq. 10.42): ŷ ± t_{1−a/2, df_E} sqrt(σ̂² (1 + x₀ᵀ(XᵀX)⁻¹x₀)).
    /// Returns (low, high).
    pub fn prediction_interval(&self, x: &[f64], confidence: f64) -> Option<(f64, f64)> {
        let r = model_row(&self.terms, x);
        let mut q = 0.0;
        for i in 0..r.len() {
            for j in 0..r.len() {
                q += r[i] * self.xtx_inv[i][j] * r[j];
            }
        }
        let t = t_quantile(0.5 + confidence / 2.0, self.df_resid as f64)?;
        let half = t * (self.mse * (1.0 + q)).sqrt();
        let y = self.predict(x);
        Some((y - half, y + half))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pure_error_by_hand() {
        let runs = vec![vec![0.0], vec![0.0], vec![1.0], vec![0.0]];
        let (ss, df) = pure_error(&runs, &[1.0, 2.0, 9.0, 3.0]);
        assert_eq!(df, 2);
        assert!((ss - 2.0).abs() < 1e-12);
    }

    #[test]
    fn quantiles() {
        // Tables: F(0.95; 1, 3) = 10.128, t(0.975; 7) = 2.3646.
        assert!((f_quantile(0.95, 1.0, 3.0).unwrap() - 10.128).abs() < 5e-4);
        assert!((t_quantile(0.975, 7.0).unwrap() - 2.3646).abs() < 5e-5);
    }
}
