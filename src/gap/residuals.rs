//! Where the gap lies: standardised residuals per observation, trends against
//! the conditions, and segment residuals of curves.
//!
//! Standardised residual (Kennedy & O'Hagan 2001: z = η + δ + ε; we report δ/σ):
//! z = (ȳ_sim − ȳ_meas)/σ with the combined standard uncertainty of a difference
//! of independent means (JCGM 100:2008 GUM §5.1.2), σ² = u_meas² + u_sim²,
//! u = s/√n from the replicates (s the sample standard deviation, Bessel-corrected),
//! or the stated `uncertainty` of the data file for the measurement. An
//! observation without replicates or stated uncertainty gets the pooled relative
//! spread of the replicated scalar observations of the run (`fallback_cv`), and is
//! flagged "assumed".

use serde::Serialize;
use statrs::distribution::{ContinuousCDF, Normal, StudentsT};

use super::measured::{Condition, MeasuredSet, Observation, Replicate};
use super::model::Simulated;
use crate::curve::Curve;
use crate::error::{Error, Result};

/// Sample mean and standard deviation (n − 1 in the denominator; `None` if n < 2):
/// [`crate::protocol::mean_sd`] with the single-value case made explicit.
pub fn mean_sd(v: &[f64]) -> (f64, Option<f64>) {
    let (m, sd) = crate::protocol::mean_sd(v);
    (m, (v.len() >= 2).then_some(sd))
}

/// Pooled coefficient of variation of replicated scalar groups,
/// CV_p² = Σ(n_i − 1)CV_i² / Σ(n_i − 1) (pooled variance, Montgomery §2.4.4, on
/// relative values). `None` when no group has two replicates.
pub fn pooled_cv(groups: &[Vec<f64>]) -> Option<f64> {
    // Each group relative to its mean (sd of g/m = CV).
    let relative: Vec<Vec<f64>> = groups
        .iter()
        .filter_map(|g| {
            let (m, s) = mean_sd(g);
            (s.is_some() && m != 0.0).then(|| g.iter().map(|x| x / m).collect())
        })
        .collect();
    pooled_variance(relative.iter().map(Vec::as_slice)).map(|(v, _)| v.sqrt())
}

/// Pooled CV of the replicated scalar observations of a measured set and the
/// simulated results (for observations without any spread).
pub fn fallback_cv(set: &MeasuredSet, sims: &[Simulated]) -> Option<f64> {
    let mut groups: Vec<Vec<f64>> = set.observations.iter().map(|o| o.scalars()).collect();
    for s in sims {
        groups.push(
            s.replicates
                .iter()
                .filter_map(|r| match r {
                    Replicate::Scalar(v) => Some(*v),
                    Replicate::Curve(_) => None,
                })
                .collect(),
        );
    }
    pooled_cv(&groups)
}

/// A monotone segment of a curve.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SegmentResidual {
    /// 0-based segment number (contact points only).
    pub index: usize,
    /// `loading` (overlap increasing) or `unloading` (decreasing).
    pub kind: String,
    /// Points in the segment.
    pub points: usize,
    /// RMS of the standardised point residuals.
    pub rms_z: f64,
    /// Mean standardised residual (sign: simulated above measured if > 0).
    pub mean_z: f64,
    /// Largest |F_sim − F_meas| [N].
    pub max_abs_dev_n: f64,
}

/// The residual of one observation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObsResidual {
    /// Index into the measured set.
    pub index: usize,
    /// Label `test/quantity@condition`.
    pub label: String,
    /// Test.
    pub test: String,
    /// Quantity.
    pub quantity: String,
    /// Condition.
    pub condition: Option<Condition>,
    /// Measured mean (SI; curves: RMS measured force over the contact points).
    pub measured: f64,
    /// Simulated mean (SI; curves: RMS simulated force at the same points).
    pub simulated: f64,
    /// Combined standard uncertainty σ (SI; curves: per point).
    pub sigma: f64,
    /// Where σ comes from: `replicates`, `stated`, `assumed cv`.
    pub sigma_source: String,
    /// Standardised residual (curves: sign of the mean × RMS of the point residuals).
    pub z: f64,
    /// z² (curves: mean of the squared point residuals); the χ² contribution.
    pub z2: f64,
    /// Welch–Satterthwaite degrees of freedom of σ when a side's spread comes from
    /// its replicates ([`crate::compare_bulk::welch_satterthwaite_df`]); `None` when σ
    /// is taken as known (stated or assumed uncertainties, curves).
    pub dof: Option<f64>,
    /// z as a standard normal score: the normal quantile with the tail probability
    /// of z under Student's t with `dof` ([`normal_score`]); z itself without `dof`.
    /// The gap tests use it, so that a σ from three seeds does not raise false gaps.
    pub z_normal: f64,
    /// The same residual with each side's spread pooled over the conditions of its
    /// test and quantity ([`pool_spreads`]; baseline residuals only).
    pub pooled: Option<PooledResidual>,
    /// ln(σ²/u_meas²) ≥ 0: the normalisation term of the Gaussian −2 ln L relative
    /// to the measurement alone (0 when the simulation has no spread). It charges a
    /// simulation whose seed spread, not its mean, brings z down.
    pub ln_var_ratio: f64,
    /// Curve segments, ranked by `rms_z` (largest first).
    pub segments: Vec<SegmentResidual>,
}

/// A scalar residual whose replicate spreads are pooled over the observations of
/// its test and quantity (all conditions): each side's s_p² is the within-group
/// mean square of a one-way layout, Σ(n_j − 1)s_j² / Σ(n_j − 1) (Montgomery,
/// *Design and Analysis of Experiments*, §3.3), with Σ(n_j − 1) degrees of freedom;
/// u = s_p/√n. It assumes the seed spread does not change with the condition.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PooledResidual {
    /// σ, σ² = s_p,meas²/n_meas + s_p,sim²/n_sim (SI).
    pub sigma: f64,
    /// (ȳ_sim − ȳ_meas)/σ.
    pub z: f64,
    /// Welch–Satterthwaite degrees of freedom of σ.
    pub dof: f64,
    /// z as a normal score ([`normal_score`]).
    pub z_normal: f64,
}

impl ObsResidual {
    /// The score the gap tests read: the pooled residual's normal score where there
    /// is one, else `z_normal`.
    pub fn gap_score(&self) -> f64 {
        self.pooled.as_ref().map_or(self.z_normal, |p| p.z_normal)
    }
}

/// Pooled variance Σ(n_j − 1)s_j² / Σ(n_j − 1) and Σ(n_j − 1) of replicate groups
/// (groups of one value add nothing); `None` without a group of two.
fn pooled_variance<'a>(groups: impl Iterator<Item = &'a [f64]>) -> Option<(f64, f64)> {
    let (mut ss, mut dof) = (0.0, 0.0);
    for g in groups.filter(|g| g.len() >= 2) {
        let (_, sd) = mean_sd(g);
        let k = g.len() as f64 - 1.0;
        ss += k * sd.unwrap_or(0.0).powi(2);
        dof += k;
    }
    (dof > 0.0).then(|| (ss / dof, dof))
}

/// Fills [`ObsResidual::pooled`] of the baseline residuals: for each scalar
/// observation whose measured spread comes from its replicates and whose
/// simulation has at least two seeds, both spreads pooled over the observations
/// of the same test and quantity ([`super::gap_test::Groups`]). With three seeds a side's s has 2 degrees of
/// freedom, and one condition's seeds can sit close together by chance; pooling
/// over the conditions gives the gap test a steadier σ and more freedom.
pub fn pool_spreads(set: &MeasuredSet, sims: &[Simulated], baseline: &mut [ObsResidual]) {
    let meas: Vec<Vec<f64>> = set.observations.iter().map(|o| o.scalars()).collect();
    let sim: Vec<Vec<f64>> = sims.iter().map(|s| scalars(&s.replicates)).collect();
    let eligible = |j: usize| {
        let o = &set.observations[j];
        !o.is_curve() && o.uncertainty.is_none() && meas[j].len() >= 2 && sim[j].len() >= 2
    };
    let groups = super::gap_test::Groups::of(set);
    for i in (0..baseline.len()).filter(|&i| eligible(i)) {
        let group: Vec<usize> = (0..baseline.len())
            .filter(|&j| eligible(j) && groups.of_obs[j] == groups.of_obs[i])
            .collect();
        let pm = pooled_variance(group.iter().map(|&j| meas[j].as_slice()));
        let ps = pooled_variance(group.iter().map(|&j| sim[j].as_slice()));
        let (Some((vm, dm)), Some((vs, ds))) = (pm, ps) else {
            continue;
        };
        let (um2, us2) = (vm / meas[i].len() as f64, vs / sim[i].len() as f64);
        let sigma = (um2 + us2).sqrt();
        if sigma.is_nan() || sigma <= 0.0 {
            continue;
        }
        let r = &baseline[i];
        let z = (r.simulated - r.measured) / sigma;
        // Satterthwaite with each side's pooled freedom.
        let dof = crate::compare_bulk::welch_satterthwaite_df(&[(um2, dm), (us2, ds)]);
        baseline[i].pooled = Some(PooledResidual {
            sigma,
            z,
            dof,
            z_normal: normal_score(z, Some(dof)),
        });
    }
}

/// Linear interpolation of a curve's force at time `t` (clamped at the ends).
pub fn force_at(c: &Curve, t: f64) -> f64 {
    let p = &c.points;
    let i = p.partition_point(|q| q.time_s < t);
    if i == 0 {
        return p[0].force_n;
    }
    if i >= p.len() {
        return p[p.len() - 1].force_n;
    }
    let (a, b) = (&p[i - 1], &p[i]);
    if b.time_s == a.time_s {
        return b.force_n;
    }
    a.force_n + (b.force_n - a.force_n) * (t - a.time_s) / (b.time_s - a.time_s)
}

fn scalars(r: &[Replicate]) -> Vec<f64> {
    r.iter()
        .filter_map(|r| match r {
            Replicate::Scalar(v) => Some(*v),
            _ => None,
        })
        .collect()
}

fn curves(r: &[Replicate]) -> Vec<&Curve> {
    r.iter()
        .filter_map(|r| match r {
            Replicate::Curve(c) => Some(c),
            _ => None,
        })
        .collect()
}

/// Standard uncertainty of a mean from replicates: s/√n (None if n < 2).
fn u_mean(v: &[f64]) -> Option<f64> {
    mean_sd(v).1.map(|s| s / (v.len() as f64).sqrt())
}

/// Standardises one observation against its simulation.
pub fn standardise(
    index: usize,
    o: &Observation,
    sim: &Simulated,
    fallback_cv: Option<f64>,
) -> Result<ObsResidual> {
    let no_sigma = || {
        Error::Invalid(format!(
            "{}:{}: {}: no replicates and no `uncertainty`, and no replicated observation to pool a spread from",
            "measured",
            o.line,
            o.label()
        ))
    };
    let base = ObsResidual {
        index,
        label: o.label(),
        test: o.test.clone(),
        quantity: o.quantity.clone(),
        condition: o.condition.clone(),
        measured: 0.0,
        simulated: 0.0,
        sigma: 0.0,
        sigma_source: String::new(),
        z: 0.0,
        z2: 0.0,
        dof: None,
        z_normal: 0.0,
        pooled: None,
        ln_var_ratio: 0.0,
        segments: Vec::new(),
    };
    if !o.is_curve() {
        let m = o.scalars();
        let s = scalars(&sim.replicates);
        if s.is_empty() {
            return Err(Error::Invalid(format!(
                "{}: the simulator returned a curve for a scalar",
                o.label()
            )));
        }
        let (ym, _) = mean_sd(&m);
        let (ys, _) = mean_sd(&s);
        let mut assumed = false;
        // (u, degrees of freedom of u; ∞ = taken as known) per side.
        let known = f64::INFINITY;
        let (um, dof_m) = match (o.uncertainty, u_mean(&m)) {
            (Some(u), _) => (u, known),
            (None, Some(u)) => (u, m.len() as f64 - 1.0),
            (None, None) => {
                assumed = true;
                (fallback_cv.ok_or_else(no_sigma)? * ym.abs(), known)
            }
        };
        let (us, dof_s) = match u_mean(&s) {
            Some(u) => (u, s.len() as f64 - 1.0),
            None if o.uncertainty.is_none() && s.len() == 1 && m.len() == 1 => {
                // Neither side has a spread: the simulation gets the pooled CV too.
                assumed = true;
                (fallback_cv.unwrap_or(0.0) * ys.abs(), known)
            }
            None => (0.0, known),
        };
        let sigma = (um * um + us * us).sqrt();
        if sigma.is_nan() {
            return Err(no_sigma());
        }
        // No spread on either side (every specimen passes a sieve, say): equal
        // means agree exactly (z = 0), unequal ones are an infinite residual.
        let z = match sigma > 0.0 {
            true => (ys - ym) / sigma,
            false if ys == ym => 0.0,
            false => (ys - ym).signum() * f64::INFINITY,
        };
        let dof = Some(crate::compare_bulk::welch_satterthwaite_df(&[
            (um * um, dof_m),
            (us * us, dof_s),
        ]))
        .filter(|d| d.is_finite());
        return Ok(ObsResidual {
            measured: ym,
            simulated: ys,
            sigma,
            sigma_source: if assumed {
                "assumed cv".into()
            } else if o.uncertainty.is_some() {
                "stated".into()
            } else {
                "replicates".into()
            },
            z,
            z2: z * z,
            dof,
            z_normal: normal_score(z, dof),
            ln_var_ratio: ln_var_ratio(um, us),
            ..base
        });
    }
    let mc = o.curves();
    let sc = curves(&sim.replicates);
    if sc.is_empty() {
        return Err(Error::Invalid(format!(
            "{}: the simulator returned a scalar for a curve",
            o.label()
        )));
    }
    let n = mc[0].points.len();
    if mc.iter().any(|c| c.points.len() != n) {
        return Err(Error::Invalid(format!(
            "line {}: {}: replicate curves have different numbers of points",
            o.line,
            o.label()
        )));
    }
    let idx: Vec<usize> = (0..n)
        .filter(|&k| mc[0].points[k].overlap_m > 0.0)
        .collect();
    if idx.is_empty() {
        return Err(Error::Invalid(format!(
            "line {}: {}: the curve never makes contact",
            o.line,
            o.label()
        )));
    }
    let times: Vec<f64> = idx.iter().map(|&k| mc[0].points[k].time_s).collect();
    let meas: Vec<Vec<f64>> = mc
        .iter()
        .map(|c| idx.iter().map(|&k| c.points[k].force_n).collect())
        .collect();
    let sims: Vec<Vec<f64>> = sc
        .iter()
        .map(|c| times.iter().map(|&t| force_at(c, t)).collect())
        .collect();
    let mean_of = |rows: &[Vec<f64>]| -> Vec<f64> {
        (0..idx.len())
            .map(|k| rows.iter().map(|r| r[k]).sum::<f64>() / rows.len() as f64)
            .collect()
    };
    // Pooled point variance over the curve, Σ_k Σ_r (F_rk − F̄_k)² / (K(n − 1)).
    let pooled_u = |rows: &[Vec<f64>], mean: &[f64]| -> Option<f64> {
        if rows.len() < 2 {
            return None;
        }
        let ss: f64 = rows
            .iter()
            .map(|r| {
                r.iter()
                    .zip(mean)
                    .map(|(a, b)| (a - b).powi(2))
                    .sum::<f64>()
            })
            .sum();
        let s2 = ss / (mean.len() as f64 * (rows.len() as f64 - 1.0));
        Some((s2 / rows.len() as f64).sqrt())
    };
    let fm = mean_of(&meas);
    let fs = mean_of(&sims);
    let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
    let mut assumed = false;
    let um = match (o.uncertainty, pooled_u(&meas, &fm)) {
        (Some(u), _) => u,
        (None, Some(u)) => u,
        (None, None) => {
            assumed = true;
            fallback_cv.ok_or_else(no_sigma)? * rms(&fm)
        }
    };
    let us = pooled_u(&sims, &fs).unwrap_or(0.0);
    let sigma = (um * um + us * us).sqrt();
    if sigma.is_nan() || sigma <= 0.0 {
        return Err(no_sigma());
    }
    let zk: Vec<f64> = fs.iter().zip(&fm).map(|(s, m)| (s - m) / sigma).collect();
    let z2 = zk.iter().map(|z| z * z).sum::<f64>() / zk.len() as f64;
    let mean_z = zk.iter().sum::<f64>() / zk.len() as f64;
    // Segments: maximal runs of one direction of the measured overlap.
    let ov: Vec<f64> = idx.iter().map(|&k| mc[0].points[k].overlap_m).collect();
    let dir = |k: usize| -> f64 {
        let (a, b) = if k == 0 {
            (0, 1.min(ov.len() - 1))
        } else {
            (k - 1, k)
        };
        (ov[b] - ov[a]).signum()
    };
    let mut bounds = vec![0];
    let mut cur = dir(0);
    for k in 1..ov.len() {
        let d = dir(k);
        if idx[k] != idx[k - 1] + 1 || (d != 0.0 && cur != 0.0 && d != cur) {
            bounds.push(k);
            cur = d;
        } else if cur == 0.0 {
            cur = d;
        }
    }
    bounds.push(ov.len());
    let mut segments = Vec::new();
    for w in bounds.windows(2) {
        let (a, b) = (w[0], w[1]);
        let z = &zk[a..b];
        let kind = if ov[b - 1] >= ov[a] && (b - a > 1 || dir(a) >= 0.0) {
            "loading"
        } else {
            "unloading"
        };
        segments.push(SegmentResidual {
            index: segments.len(),
            kind: kind.into(),
            points: z.len(),
            rms_z: rms(z),
            mean_z: z.iter().sum::<f64>() / z.len() as f64,
            max_abs_dev_n: (a..b).map(|j| (fs[j] - fm[j]).abs()).fold(0.0, f64::max),
        });
    }
    segments.sort_by(|a, b| b.rms_z.total_cmp(&a.rms_z).then(a.index.cmp(&b.index)));
    // Curves: σ is taken as known (pooled over K points), so z_normal = z.
    let z = mean_z.signum() * z2.sqrt();
    Ok(ObsResidual {
        measured: rms(&fm),
        simulated: rms(&fs),
        sigma,
        sigma_source: if assumed {
            "assumed cv".into()
        } else if o.uncertainty.is_some() {
            "stated".into()
        } else {
            "replicates".into()
        },
        z,
        z2,
        z_normal: z,
        ln_var_ratio: ln_var_ratio(um, us),
        segments,
        ..base
    })
}

/// The standard normal score of a Student-t statistic with ν degrees of freedom:
/// sign(t)·Φ⁻¹(F_ν(|t|)), the normal quantile with the same tail probability
/// (the probability integral transform; from the upper tail for precision, so
/// |z_N| ≤ |t|). t itself when ν is `None`. With σ from a few seeds z is a Welch
/// statistic with Student-t tails (Welch 1947); this puts it on the normal scale
/// that τ and the Bonferroni bound of the gap tests assume.
pub fn normal_score(t: f64, dof: Option<f64>) -> f64 {
    let Some(nu) = dof else { return t };
    let (Ok(student), Ok(normal)) = (StudentsT::new(0.0, 1.0, nu), Normal::new(0.0, 1.0)) else {
        return t;
    };
    let upper = -normal.inverse_cdf(student.sf(t.abs()));
    t.signum() * upper.min(t.abs())
}

/// ln(σ²/u_meas²) = ln(1 + u_sim²/u_meas²), σ² = u_meas² + u_sim² (the GUM sum
/// above). The Gaussian −2 ln L of an observation is z² + ln σ² + ln 2π; u_meas
/// does not depend on the model, so z² + this term ranks models as −2 ln L does.
/// 0 when u_meas = 0 (no scale to compare u_sim with).
pub fn ln_var_ratio(u_meas: f64, u_sim: f64) -> f64 {
    if u_meas > 0.0 {
        (u_sim / u_meas).powi(2).ln_1p()
    } else {
        0.0
    }
}

/// RMS of standardised residuals, √(Σz²/N) over the given residuals (0 if none).
pub fn rms_z(r: &[&ObsResidual]) -> f64 {
    if r.is_empty() {
        return 0.0;
    }
    (r.iter().map(|o| o.z2).sum::<f64>() / r.len() as f64).sqrt()
}

/// A least-squares line y = a + b x with its standard error.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Line {
    /// Intercept a.
    pub intercept: f64,
    /// Slope b.
    pub slope: f64,
    /// Residual-based standard error of b (NaN with no residual degree of freedom).
    pub slope_se: f64,
}

/// OLS line through (x, y) (Montgomery, *Design and Analysis of Experiments*
/// §10.2, via `doe::fit::ols`): b = Σ(x−x̄)(y−ȳ)/Σ(x−x̄)².
pub fn line(x: &[f64], y: &[f64]) -> Result<Line> {
    let m = nalgebra::DMatrix::from_fn(x.len(), 2, |i, j| if j == 0 { 1.0 } else { x[i] });
    let f = crate::doe::fit::ols(&m, y, "trend")?;
    Ok(Line {
        intercept: f.coefficients[0],
        slope: f.coefficients[1],
        slope_se: f.std_errors[1],
    })
}

/// The trend of one (test, quantity) against one condition.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Trend {
    /// Test.
    pub test: String,
    /// Quantity.
    pub quantity: String,
    /// SI condition name.
    pub condition: String,
    /// Condition name in the data file.
    pub condition_file_name: String,
    /// Number of condition values.
    pub points: usize,
    /// Measured line (SI).
    pub measured: Line,
    /// Simulated line (SI).
    pub simulated: Line,
    /// Slope difference b_sim − b_meas (SI).
    pub slope_difference: f64,
    /// Its standard error from the observation uncertainties,
    /// √(Σ(x−x̄)²σᵢ²)/Σ(x−x̄)² (propagation through the OLS slope, GUM §5.1.2).
    pub slope_difference_se: f64,
    /// Two-sided p of z = Δb/se under the normal distribution.
    pub p_value: f64,
    /// Two-sided p of the residual t test of the slope of (y_sim − y_meas) on x,
    /// n − 2 degrees of freedom (NaN when n = 2).
    pub p_value_residual: f64,
    /// Display factor: slope in file units = slope (SI) × this.
    pub file_unit_factor: f64,
    /// Slope unit in the data file, e.g. `mm per speed_kmh`.
    pub file_unit: String,
    /// One-line summary in file units.
    pub summary: String,
}

/// Trends of scalar observations with ≥ 2 condition values (significance needs ≥ 3).
pub fn trends(set: &MeasuredSet, res: &[ObsResidual]) -> Result<Vec<Trend>> {
    let mut keys: Vec<(String, String, String)> = Vec::new();
    for r in res {
        if let (Some(c), false) = (&r.condition, set.observations[r.index].is_curve()) {
            let k = (r.test.clone(), r.quantity.clone(), c.name.clone());
            if !keys.contains(&k) {
                keys.push(k);
            }
        }
    }
    let mut out = Vec::new();
    for (test, quantity, cname) in keys {
        let g: Vec<&ObsResidual> = res
            .iter()
            .filter(|r| {
                r.test == test
                    && r.quantity == quantity
                    && r.condition.as_ref().is_some_and(|c| c.name == cname)
            })
            .collect();
        if g.len() < 2 {
            continue;
        }
        let x: Vec<f64> = g
            .iter()
            .map(|r| r.condition.as_ref().map_or(0.0, |c| c.value))
            .collect();
        let ym: Vec<f64> = g.iter().map(|r| r.measured).collect();
        let ys: Vec<f64> = g.iter().map(|r| r.simulated).collect();
        let measured = line(&x, &ym)?;
        let simulated = line(&x, &ys)?;
        let d: Vec<f64> = ys.iter().zip(&ym).map(|(a, b)| a - b).collect();
        let dl = line(&x, &d)?;
        let xm = x.iter().sum::<f64>() / x.len() as f64;
        let sxx: f64 = x.iter().map(|v| (v - xm).powi(2)).sum();
        let se = g
            .iter()
            .zip(&x)
            .map(|(r, v)| (v - xm).powi(2) * r.sigma.powi(2))
            .sum::<f64>()
            .sqrt()
            / sxx;
        let diff = simulated.slope - measured.slope;
        let normal = Normal::new(0.0, 1.0).expect("standard normal");
        let p = 2.0 * normal.sf((diff / se).abs());
        let p_res = if g.len() > 2 && dl.slope_se.is_finite() && dl.slope_se > 0.0 {
            let t = StudentsT::new(0.0, 1.0, (g.len() - 2) as f64).expect("dof > 0");
            2.0 * t.sf((dl.slope / dl.slope_se).abs())
        } else {
            f64::NAN
        };
        let o = &set.observations[g[0].index];
        let c = g[0].condition.as_ref().expect("grouped by condition");
        let factor = c.factor / o.unit_factor;
        let file_unit = format!(
            "{} per {}",
            o.file_unit,
            super::measured::condition_unit(&c.file_name)
        );
        let pl = super::plain;
        let summary = format!(
            "{test}/{quantity} vs {}: simulated slope {} vs measured {} {file_unit} (difference {} ± {}, p = {}{})",
            c.file_name,
            pl(simulated.slope * factor, 4),
            pl(measured.slope * factor, 4),
            pl(diff * factor, 3),
            pl(se * factor, 2),
            pl(p, 2),
            if p_res.is_finite() {
                format!("; residual t test p = {}", pl(p_res, 2))
            } else {
                String::new()
            },
        );
        out.push(Trend {
            test,
            quantity,
            condition: cname,
            condition_file_name: c.file_name.clone(),
            points: g.len(),
            measured,
            simulated,
            slope_difference: diff,
            slope_difference_se: se,
            p_value: p,
            p_value_residual: p_res,
            file_unit_factor: factor,
            file_unit,
            summary,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;
    use crate::gap::measured;

    #[test]
    fn a_student_t_quantile_maps_to_the_normal_quantile_of_the_same_tail() {
        // Published t quantiles (any t table, e.g. NIST/SEMATECH e-Handbook §1.3.6.7.2):
        // t(0.975; 5) = 2.571, t(0.975; 1) = 12.706, t(0.995; 3) = 5.841, against
        // Φ⁻¹(0.975) = 1.95996 and Φ⁻¹(0.995) = 2.57583.
        for (t, nu, z) in [
            (2.570_582, 5.0, 1.959_964),
            (12.706_205, 1.0, 1.959_964),
            (5.840_909, 3.0, 2.575_829),
        ] {
            assert!(
                (normal_score(t, Some(nu)) - z).abs() < 2e-5,
                "t {t}, ν {nu}"
            );
            assert!(
                (normal_score(-t, Some(nu)) + z).abs() < 2e-5,
                "t −{t}, ν {nu}"
            );
        }
        // Known σ: z unchanged; many degrees of freedom: close to z.
        assert_eq!(normal_score(3.0, None), 3.0);
        assert!((normal_score(3.0, Some(1e6)) - 3.0).abs() < 1e-4);
        assert_eq!(normal_score(0.0, Some(3.0)), 0.0);
        // Far in the tail (the t tail underflows nowhere here, the normal's would):
        // never above |t|.
        let far = normal_score(1e3, Some(1e4));
        assert!(far > 30.0 && far <= 1e3, "{far}");
    }

    #[test]
    fn pooled_spreads_are_the_within_condition_mean_squares() {
        // Measured x = 1: 1, 3 (s² = 2); x = 2: 2, 4, 6 (s² = 4) → s_p² = (2 + 2·4)/3 = 10/3,
        // ν_m = 3. Simulated x = 1: 3, 3 (s² = 0); x = 2: 5, 7 (s² = 2) → s_p² = 1, ν_s = 2.
        // At x = 1: u_m² = (10/3)/2, u_s² = 1/2, σ² = 13/6, z = (3 − 2)/σ,
        // ν = σ⁴ / ((5/3)²/3 + (1/2)²/2).
        let csv = "test,condition_name,condition_value,quantity,value,unit,seed\n\
                   t,x,1,q,1,1,1\nt,x,1,q,3,1,2\nt,x,2,q,2,1,1\nt,x,2,q,4,1,2\nt,x,2,q,6,1,3\n\
                   t,x,1,other,5,1,1\n";
        let set = measured::parse(csv, Path::new("m.csv")).unwrap();
        let sims: Vec<Simulated> = [vec![3.0, 3.0], vec![5.0, 7.0], vec![5.0, 6.0]]
            .into_iter()
            .map(|v| Simulated {
                replicates: v.into_iter().map(Replicate::Scalar).collect(),
                applied: Vec::new(),
            })
            .collect();
        let mut base: Vec<ObsResidual> = (0..3)
            .map(|i| standardise(i, &set.observations[i], &sims[i], Some(0.1)).unwrap())
            .collect();
        pool_spreads(&set, &sims, &mut base);
        let x1 = base.iter().find(|r| r.label == "t/q@x=1").unwrap();
        let p = x1.pooled.as_ref().unwrap();
        let s2: f64 = 13.0 / 6.0;
        assert!((p.sigma - s2.sqrt()).abs() < 1e-12, "{p:?}");
        assert!((p.z - 1.0 / s2.sqrt()).abs() < 1e-12, "{p:?}");
        let nu = s2 * s2 / ((5.0f64 / 3.0).powi(2) / 3.0 + 0.25 / 2.0);
        assert!((p.dof - nu).abs() < 1e-12, "{p:?}");
        assert_eq!(x1.gap_score(), p.z_normal);
        // One measured value (spread assumed from the CV): not pooled.
        let other = base.iter().find(|r| r.quantity == "other").unwrap();
        assert!(other.pooled.is_none());
        assert_eq!(other.gap_score(), other.z_normal);
    }

    #[test]
    fn replicated_sides_give_z_its_welch_satterthwaite_degrees_of_freedom() {
        // Measured 1, 2, 3, 4 (u² = (5/3)/4 = 5/12, n 4); simulated 2, 4, 6 (u² = 4/3,
        // n 3): ν = 1.75² / ((5/12)²/3 + (4/3)²/2) = 3.234719 (as in compare_bulk's
        // Welch test), z = (4 − 2.5)/√1.75 = 1.133893.
        let csv = "test,condition_name,condition_value,quantity,value,unit,seed\n\
                   t,x,1,q,1,1,1\nt,x,1,q,2,1,2\nt,x,1,q,3,1,3\nt,x,1,q,4,1,4\n";
        let set = measured::parse(csv, Path::new("m.csv")).unwrap();
        let sim = Simulated {
            replicates: [2.0, 4.0, 6.0].map(Replicate::Scalar).to_vec(),
            applied: Vec::new(),
        };
        let r = standardise(0, &set.observations[0], &sim, None).unwrap();
        assert!((r.z - 1.133_893).abs() < 1e-6, "{}", r.z);
        assert!((r.dof.unwrap() - 3.234_719).abs() < 1e-5, "{:?}", r.dof);
        assert!((r.z_normal - normal_score(r.z, r.dof)).abs() < 1e-15);
        assert!(r.z_normal < r.z);
        // A stated uncertainty and a simulation without spread: σ is known.
        let csv = "test,condition_name,condition_value,quantity,value,unit,seed,uncertainty\n\
                   t,x,1,q,1,1,1,0.5\nt,x,1,q,3,1,2,0.5\n";
        let set = measured::parse(csv, Path::new("m.csv")).unwrap();
        let sim = Simulated {
            replicates: vec![Replicate::Scalar(4.0); 2],
            applied: Vec::new(),
        };
        let r = standardise(0, &set.observations[0], &sim, None).unwrap();
        assert_eq!((r.z, r.dof, r.z_normal), (4.0, None, 4.0));
    }

    #[test]
    fn sides_without_spread_agree_exactly_or_not_at_all() {
        // Every specimen passes the sieve (1, 1, 1) on both sides: z = 0. Against a
        // simulation where none passes (0, 0), no spread can explain it: z = −∞.
        let csv = "test,condition_name,condition_value,quantity,value,unit,seed
                   t,x,1,q,1,1,1
t,x,1,q,1,1,2
t,x,1,q,1,1,3
";
        let set = measured::parse(csv, Path::new("m.csv")).unwrap();
        let sim = |v: f64| Simulated {
            replicates: vec![Replicate::Scalar(v); 2],
            applied: Vec::new(),
        };
        let r = standardise(0, &set.observations[0], &sim(1.0), None).unwrap();
        assert_eq!((r.z, r.z2, r.ln_var_ratio), (0.0, 0.0, 0.0));
        let r = standardise(0, &set.observations[0], &sim(0.0), None).unwrap();
        assert_eq!(r.z, f64::NEG_INFINITY);
        assert_eq!(r.z2, f64::INFINITY);
    }
}
