//! Replicated parameter points across designs: two designs that share a point
//! (e.g. the Plackett–Burman centre run and the CCD centre runs, both at the
//! middle levels) must agree within their noise. The test is the two-sample t
//! test with the pooled pure-error variance of the centre replicates
//! (Montgomery, *Design and Analysis of Experiments*, §2.4.1).

use std::path::Path;

use serde::Serialize;
use statrs::distribution::{ContinuousCDF, StudentsT};

use super::DoeError;
use super::data::CsvTable;

/// The comparison of the centre runs of two designs for one response.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CentreComparison {
    /// Response.
    pub response: String,
    /// Centre responses of design A.
    pub a: Vec<f64>,
    /// Centre responses of design B.
    pub b: Vec<f64>,
    /// Mean of A minus mean of B.
    pub difference: f64,
    /// Pooled pure-error standard deviation.
    pub sd: f64,
    /// Degrees of freedom of the pooled variance.
    pub df: usize,
    /// t = difference / (sd √(1/nA + 1/nB)).
    pub t: f64,
    /// Two-sided P.
    pub p: f64,
    /// P < α.
    pub disagree: bool,
}

/// Responses of the rows whose factor columns are all 0 (centre runs).
pub fn centre_responses(
    t: &CsvTable,
    factors: &[String],
    response: &str,
) -> Result<Vec<f64>, DoeError> {
    let cols = factors
        .iter()
        .map(|f| t.numeric_column(f))
        .collect::<Result<Vec<_>, _>>()?;
    let y = t.numeric_column(response)?;
    Ok((0..y.len())
        .filter(|&i| cols.iter().all(|c| c[i] == 0.0))
        .map(|i| y[i])
        .collect())
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

fn ss(v: &[f64]) -> f64 {
    let m = mean(v);
    v.iter().map(|x| (x - m).powi(2)).sum()
}

/// Compares the centre runs of two designs at significance `alpha`.
pub fn compare_centres(
    a: Vec<f64>,
    b: Vec<f64>,
    response: &str,
    alpha: f64,
) -> Result<CentreComparison, DoeError> {
    if a.is_empty() || b.is_empty() {
        return Err(DoeError::bad_arg(
            "centre runs",
            format!("{response}: each design needs at least one centre run (all factors 0)"),
        ));
    }
    let df = a.len() + b.len() - 2;
    if df == 0 {
        return Err(DoeError::bad_arg(
            "centre runs",
            format!("{response}: one centre run each leaves no pure-error degrees of freedom"),
        ));
    }
    let sd = ((ss(&a) + ss(&b)) / df as f64).sqrt();
    let difference = mean(&a) - mean(&b);
    let t = difference / (sd * (1.0 / a.len() as f64 + 1.0 / b.len() as f64).sqrt());
    let dist = StudentsT::new(0.0, 1.0, df as f64)
        .map_err(|e| DoeError::bad_arg("centre runs", e.to_string()))?;
    let p = 2.0 * dist.sf(t.abs());
    Ok(CentreComparison {
        response: response.into(),
        a,
        b,
        difference,
        sd,
        df,
        t,
        p,
        disagree: p < alpha,
    })
}

/// Reads two design files and compares their centre runs for each response.
pub fn check_centres(
    a: &Path,
    factors_a: &[String],
    b: &Path,
    factors_b: &[String],
    responses: &[String],
    alpha: f64,
) -> Result<Vec<CentreComparison>, DoeError> {
    let (ta, tb) = (CsvTable::read(a)?, CsvTable::read(b)?);
    responses
        .iter()
        .map(|r| {
            compare_centres(
                centre_responses(&ta, factors_a, r)?,
                centre_responses(&tb, factors_b, r)?,
                r,
                alpha,
            )
        })
        .collect()
}

/// Human-readable lines.
pub fn format_centres(rows: &[CentreComparison]) -> String {
    let mut s = String::new();
    for r in rows {
        s.push_str(&format!(
            "{}: centre A {:.4} (n = {}), centre B {:.4} (n = {}), difference {:+.4}, pure-error sd {:.4} ({} df), t = {:.2}, P = {:.2e}: {}\n",
            r.response,
            mean(&r.a),
            r.a.len(),
            mean(&r.b),
            r.b.len(),
            r.difference,
            r.sd,
            r.df,
            r.t,
            r.p,
            if r.disagree { "the same parameter point disagrees beyond its noise" } else { "consistent" }
        ));
    }
    s
}
