//! Bulk metrics of several engines compared with statistics (issue 5).
//!
//! Bulk DEM is chaotic: particle-by-particle agreement between engines is impossible
//! (`/work/shared/notes/perf-settle/CASE.md`), so each engine runs k seeds of the same
//! configuration and the *distributions* of the metrics are compared:
//!
//! * per metric and engine: mean, sample standard deviation (n − 1) and the 95 %
//!   confidence interval of the mean, x̄ ± t(0.975; n − 1)·s/√n (Student 1908; any
//!   statistics text, e.g. Montgomery & Runger, *Applied Statistics and Probability for
//!   Engineers*, §8.2);
//! * per metric and engine pair: Welch's two-sample t-test (Welch 1947, Biometrika 34,
//!   28–35), t = (x̄₁ − x̄₂)/√(s₁²/n₁ + s₂²/n₂), with the Welch–Satterthwaite degrees of
//!   freedom ν = (s₁²/n₁ + s₂²/n₂)² / [(s₁²/n₁)²/(n₁ − 1) + (s₂²/n₂)²/(n₂ − 1)]
//!   (Satterthwaite 1946, Biometrics Bulletin 2, 110–114) and the two-sided p-value
//!   2·(1 − F_t(|t|; ν)) from statrs' Student's t;
//! * a metric passes when p ≥ 0.05 (no significant difference) **or** the difference of
//!   the means is within the stated tolerance ([`Tolerance`]); a failure names the metric.
//! * compression stress–strain curves: mean ± sd over seeds on a common strain grid.
//!
//! The orchestration (running the engines) is [`compare_config`]; the rest is pure maths.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};
use statrs::distribution::{ContinuousCDF, StudentsT};

use crate::engine::bulk::{BulkMetrics, Producer};
use crate::error::{Error, Result};

/// Significance level of the Welch test.
pub const ALPHA: f64 = 0.05;

/// Summary of one metric over the seeds of one engine.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Number of values.
    pub n: usize,
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (n − 1); 0 for one value.
    pub sd: f64,
    /// Lower end of the 95 % confidence interval of the mean (NaN for n = 1).
    pub ci_lo: f64,
    /// Upper end of the 95 % confidence interval of the mean.
    pub ci_hi: f64,
}

/// Mean, sd and the 95 % interval x̄ ± t(0.975; n − 1)·s/√n.
pub fn summarize(x: &[f64]) -> Summary {
    let n = x.len();
    if n == 0 {
        return Summary {
            n,
            mean: f64::NAN,
            sd: f64::NAN,
            ci_lo: f64::NAN,
            ci_hi: f64::NAN,
        };
    }
    let (mean, sd) = crate::protocol::mean_sd(x);
    let half = if n > 1 {
        crate::doe::anova::t_quantile(0.975, (n - 1) as f64).unwrap_or(f64::NAN) * sd
            / (n as f64).sqrt()
    } else {
        f64::NAN
    };
    Summary {
        n,
        mean,
        sd,
        ci_lo: mean - half,
        ci_hi: mean + half,
    }
}

/// Result of Welch's test.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Welch {
    /// t statistic (x̄₁ − x̄₂)/SE.
    pub t: f64,
    /// Welch–Satterthwaite degrees of freedom.
    pub df: f64,
    /// Two-sided p-value.
    pub p: f64,
}

/// Welch's two-sample t-test from two summaries (needs n ≥ 2 each). Two samples of
/// zero spread give p = 1 when the means are equal and p = 0 otherwise.
pub fn welch(a: &Summary, b: &Summary) -> Option<Welch> {
    if a.n < 2 || b.n < 2 {
        return None;
    }
    let (va, vb) = (a.sd * a.sd / a.n as f64, b.sd * b.sd / b.n as f64);
    let se2 = va + vb;
    let diff = a.mean - b.mean;
    if se2 == 0.0 {
        let same = diff == 0.0;
        return Some(Welch {
            t: if same {
                0.0
            } else {
                diff.signum() * f64::INFINITY
            },
            df: (a.n + b.n - 2) as f64,
            p: if same { 1.0 } else { 0.0 },
        });
    }
    let t = diff / se2.sqrt();
    let df = welch_satterthwaite_df(&[(va, (a.n - 1) as f64), (vb, (b.n - 1) as f64)]);
    let dist = StudentsT::new(0.0, 1.0, df).ok()?;
    let p = (2.0 * (1.0 - dist.cdf(t.abs()))).clamp(0.0, 1.0);
    Some(Welch { t, df, p })
}

/// Welch–Satterthwaite effective degrees of freedom of a sum of variances of means
/// (Satterthwaite 1946, Biometrics Bulletin 2, 110–114):
/// ν = (Σ u_i²)² / Σ u_i⁴/ν_i, each term `(u_i², ν_i)` (for a mean of n_i values,
/// u_i² = s_i²/n_i and ν_i = n_i − 1). A term known exactly has ν_i = ∞ and adds
/// nothing to the denominator; `f64::INFINITY` when every term is known.
pub fn welch_satterthwaite_df(terms: &[(f64, f64)]) -> f64 {
    let num: f64 = terms.iter().map(|t| t.0).sum();
    let den: f64 = terms
        .iter()
        .filter(|t| t.1 > 0.0)
        .map(|&(v, nu)| v * v / nu)
        .sum();
    if den > 0.0 {
        num * num / den
    } else {
        f64::INFINITY
    }
}

/// Welch's test on raw samples.
pub fn welch_samples(a: &[f64], b: &[f64]) -> Option<Welch> {
    welch(&summarize(a), &summarize(b))
}

/// The tolerance under which a significant difference still passes:
/// |x̄₁ − x̄₂| ≤ max(abs, rel·|x̄_reference|).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Tolerance {
    /// Absolute tolerance (metric units).
    pub abs: f64,
    /// Relative tolerance (of the first engine's mean).
    pub rel: f64,
}

/// Stated tolerances per metric (see `docs/engines.md`, "Bulk"). They are the
/// engineering resolution of the calibration (the paper reads the angle of repose with
/// a protractor to about ±1°, and its strains differ by ≈ 0.5 percentage points between
/// EDEM and the experiment) widened for the documented law differences between engines.
pub fn tolerance(metric: &str) -> Tolerance {
    match metric {
        "angle_of_repose_deg" => Tolerance { abs: 2.0, rel: 0.0 },
        // The spread of the angle over the azimuths: the same 2° reading resolution.
        "angle_azimuth_sd_deg" => Tolerance { abs: 2.0, rel: 0.0 },
        // The heap height is the top of one sphere: one large sphere (d = 5 mm) of resolution.
        "heap_height_m" => Tolerance {
            abs: 0.005,
            rel: 0.0,
        },
        "axial_strain" => Tolerance {
            abs: 0.03,
            rel: 0.0,
        },
        "peak_stress_pa" => Tolerance {
            abs: 0.0,
            rel: 0.10,
        },
        "solid_fraction" => Tolerance {
            abs: 0.02,
            rel: 0.0,
        },
        "coordination" => Tolerance { abs: 0.5, rel: 0.0 },
        // The funnel's discharged fraction (by count): 5 % of the spheres.
        "discharged_fraction" => Tolerance {
            abs: 0.05,
            rel: 0.0,
        },
        "discharged_mass_kg" => Tolerance {
            abs: 0.0,
            rel: 0.05,
        },
        "z_cm_m" => Tolerance {
            abs: 0.0,
            rel: 0.02,
        },
        _ => Tolerance {
            abs: 0.0,
            rel: 0.05,
        },
    }
}

/// One metric compared between two engines.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PairRow {
    /// Metric.
    pub metric: String,
    /// First engine (the reference of the relative tolerance).
    pub a: String,
    /// Second engine.
    pub b: String,
    /// Summary of a.
    pub sa: Summary,
    /// Summary of b.
    pub sb: Summary,
    /// Welch test (None with fewer than two seeds on a side).
    pub welch: Option<Welch>,
    /// Tolerance applied.
    pub tolerance: Tolerance,
    /// Passed: p ≥ 0.05, or |Δ| within the tolerance.
    pub pass: bool,
}

impl PairRow {
    /// One text line (`PASS`/`FAIL`, metric, means, p).
    pub fn line(&self) -> String {
        let p = self
            .welch
            .map(|w| format!("p = {:.3} (t = {:.3}, ν = {:.2})", w.p, w.t, w.df))
            .unwrap_or_else(|| "no test (n < 2)".into());
        format!(
            "{} {}: {} {:.5} ± {:.5} vs {} {:.5} ± {:.5}; Δ = {:.5}, tolerance {}; {p}",
            if self.pass { "PASS" } else { "FAIL" },
            self.metric,
            self.a,
            self.sa.mean,
            self.sa.sd,
            self.b,
            self.sb.mean,
            self.sb.sd,
            self.sb.mean - self.sa.mean,
            tol_text(&self.tolerance),
        )
    }
}

fn tol_text(t: &Tolerance) -> String {
    match (t.abs > 0.0, t.rel > 0.0) {
        (true, true) => format!("max({}, {} %)", t.abs, t.rel * 100.0),
        (true, false) => format!("{}", t.abs),
        _ => format!("{} %", t.rel * 100.0),
    }
}

/// Compares one metric's samples of two engines.
pub fn compare_metric(
    metric: &str,
    a: (&str, &[f64]),
    b: (&str, &[f64]),
    tol: Tolerance,
) -> PairRow {
    let (sa, sb) = (summarize(a.1), summarize(b.1));
    let w = welch(&sa, &sb);
    let diff = (sb.mean - sa.mean).abs();
    let within = diff <= tol.abs.max(tol.rel * sa.mean.abs());
    let pass = diff.is_finite() && (within || w.is_some_and(|w| w.p >= ALPHA));
    PairRow {
        metric: metric.into(),
        a: a.0.into(),
        b: b.0.into(),
        sa,
        sb,
        welch: w,
        tolerance: tol,
        pass,
    }
}

/// Values of a metric over runs (runs without it are skipped).
pub fn values(runs: &[BulkMetrics], metric: &str) -> Vec<f64> {
    runs.iter()
        .filter_map(|r| r.metrics.get(metric).copied())
        .collect()
}

/// Metric names present in every run of `runs`.
pub fn common_metrics(groups: &[&[BulkMetrics]]) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    if let Some(first) = groups.iter().find_map(|g| g.first()) {
        for k in first.metrics.keys() {
            if groups
                .iter()
                .all(|g| !g.is_empty() && g.iter().all(|r| r.metrics.contains_key(k)))
            {
                out.push(k.clone());
            }
        }
    }
    out
}

/// Compares every common metric for every pair of producers (in the given order).
pub fn compare_groups(groups: &[(String, Vec<BulkMetrics>)]) -> Vec<PairRow> {
    let refs: Vec<&[BulkMetrics]> = groups.iter().map(|g| g.1.as_slice()).collect();
    let metrics = common_metrics(&refs);
    let mut rows = Vec::new();
    for i in 0..groups.len() {
        for j in i + 1..groups.len() {
            for m in &metrics {
                let (a, b) = (values(&groups[i].1, m), values(&groups[j].1, m));
                rows.push(compare_metric(
                    m,
                    (&groups[i].0, &a),
                    (&groups[j].0, &b),
                    tolerance(m),
                ));
            }
        }
    }
    rows
}

/// A band: mean ± sd of y over curves on a common x grid.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Band {
    /// Grid.
    pub x: Vec<f64>,
    /// Mean.
    pub mean: Vec<f64>,
    /// Sample sd.
    pub sd: Vec<f64>,
}

/// Linear interpolation of a curve sorted by x (None outside it).
pub fn interp(curve: &[(f64, f64)], x: f64) -> Option<f64> {
    if curve.is_empty() || x < curve[0].0 || x > curve[curve.len() - 1].0 {
        return None;
    }
    let k = curve.partition_point(|p| p.0 < x);
    if k == 0 {
        return Some(curve[0].1);
    }
    let (a, b) = (curve[k - 1], curve[k]);
    if b.0 == a.0 {
        return Some(b.1);
    }
    Some(a.1 + (b.1 - a.1) * (x - a.0) / (b.0 - a.0))
}

/// Band of curves on `points` grid points over the strain range they all cover.
/// Each curve is made monotone in x first (a running maximum of strain, the loading
/// branch; later points with a lower strain are dropped).
pub fn band(curves: &[Vec<(f64, f64)>], points: usize) -> Option<Band> {
    let mono: Vec<Vec<(f64, f64)>> = curves
        .iter()
        .map(|c| {
            let mut out: Vec<(f64, f64)> = Vec::new();
            for &(x, y) in c {
                if x.is_finite() && y.is_finite() && out.last().is_none_or(|l| x > l.0) {
                    out.push((x, y));
                }
            }
            out
        })
        .filter(|c| c.len() >= 2)
        .collect();
    if mono.is_empty() || points < 2 {
        return None;
    }
    let lo = mono
        .iter()
        .map(|c| c[0].0)
        .fold(f64::NEG_INFINITY, f64::max);
    let hi = mono
        .iter()
        .map(|c| c[c.len() - 1].0)
        .fold(f64::INFINITY, f64::min);
    if hi <= lo {
        return None;
    }
    let mut b = Band {
        x: vec![],
        mean: vec![],
        sd: vec![],
    };
    for k in 0..points {
        let x = lo + (hi - lo) * k as f64 / (points - 1) as f64;
        let ys: Vec<f64> = mono.iter().filter_map(|c| interp(c, x)).collect();
        let (m, s) = crate::protocol::mean_sd(&ys);
        b.x.push(x);
        b.mean.push(m);
        b.sd.push(s);
    }
    Some(b)
}

/// The outcome of `compare-bulk` on one configuration.
#[derive(Debug, Clone, Serialize)]
pub struct BulkComparison {
    /// Configuration name.
    pub config: String,
    /// Test (`compression`, `settle`, `repose`).
    pub test: String,
    /// Scale.
    pub scale: f64,
    /// Per producer: runs.
    pub groups: Vec<(String, Vec<BulkMetrics>)>,
    /// Per producer: the law it ran.
    pub laws: Vec<(String, String)>,
    /// Per pair: what differs beyond the laws (the tangential spring, B8/B12; for
    /// Luding what the native twin does not copy), from `engine::bulk::pair_notes`.
    pub pair_notes: Vec<String>,
    /// Pair rows.
    pub rows: Vec<PairRow>,
    /// Per producer: stress–strain band (compression).
    pub bands: Vec<(String, Band)>,
}

impl BulkComparison {
    /// Failing rows.
    pub fn failures(&self) -> Vec<&PairRow> {
        self.rows.iter().filter(|r| !r.pass).collect()
    }

    /// One-sentence verdict: every metric agrees, or the failing metrics with their pairs.
    pub fn verdict(&self) -> String {
        let fails = self.failures();
        if fails.is_empty() {
            "All metrics agree (p ≥ 0.05 or within tolerance).".to_string()
        } else {
            format!(
                "Failing metrics: {}.",
                fails
                    .iter()
                    .map(|r| format!("{} ({} vs {})", r.metric, r.a, r.b))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        }
    }
}

/// Builds the comparison from runs already made.
pub fn assemble(
    config: &str,
    test: &str,
    scale: f64,
    groups: Vec<(String, Vec<BulkMetrics>)>,
    laws: Vec<(String, String)>,
) -> BulkComparison {
    let rows = compare_groups(&groups);
    let bands = groups
        .iter()
        .filter_map(|(name, runs)| {
            let curves: Vec<Vec<(f64, f64)>> = runs.iter().map(|r| r.curve.clone()).collect();
            band(&curves, 40).map(|b| (name.clone(), b))
        })
        .collect();
    BulkComparison {
        config: config.into(),
        test: test.into(),
        scale,
        groups,
        laws,
        pair_notes: vec![],
        rows,
        bands,
    }
}

/// Runs `seeds` seeds (1..=seeds) of `config` on each producer, writes runs under
/// `out/<producer>/seed<k>/`, and compares.
pub fn compare_config(
    config: &Path,
    producers: &[Producer],
    seeds: u64,
    scale: f64,
    out: &Path,
) -> Result<BulkComparison> {
    let info = crate::engine::bulk::describe(config)?;
    let mut groups = Vec::new();
    let mut laws = Vec::new();
    for &p in producers {
        let mut runs = Vec::new();
        for seed in 1..=seeds {
            let dir = out.join(p.name()).join(format!("seed{seed}"));
            let m = crate::engine::bulk::run_producer(p, config, seed, scale, &dir)?;
            eprintln!(
                "{} seed {seed}: {}",
                p.name(),
                m.metrics
                    .iter()
                    .map(|(k, v)| format!("{k} = {v:.5}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
            runs.push(m);
        }
        laws.push((
            p.name().to_string(),
            crate::engine::bulk::law_label(p, &info),
        ));
        groups.push((p.name().to_string(), runs));
    }
    let mut c = assemble(&info.name, &info.test, scale, groups, laws);
    c.pair_notes = crate::engine::bulk::pair_notes(config, producers)?;
    Ok(c)
}

/// Writes `report.md`, `comparison.json`, and the SVG plots into `out`.
pub fn write_report(c: &BulkComparison, out: &Path) -> Result<()> {
    use crate::report::plot::{Chart, Series, Style};
    std::fs::create_dir_all(out).map_err(|e| Error::Output {
        path: out.to_path_buf(),
        message: e.to_string(),
    })?;
    let colors = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd"];
    let mut md = format!(
        "# compare-bulk: {} ({} test, scale {})\n\nSeeds per producer: {}. Statistics: mean, sample sd, 95 % CI of the mean \
         (Student t); Welch two-sample test per metric and pair (Welch–Satterthwaite ν); a metric passes when p ≥ {ALPHA} \
         or |Δ mean| is within the stated tolerance (docs/engines.md, \"Bulk\").\n\n## Laws compared\n\n",
        c.config,
        c.test,
        c.scale,
        c.groups
            .iter()
            .map(|(n, r)| format!("{n} {}", r.len()))
            .collect::<Vec<_>>()
            .join(", ")
    );
    for (p, l) in &c.laws {
        md += &format!("* **{p}**: {l}\n");
    }
    if !c.pair_notes.is_empty() {
        md += "\nPer pair:\n\n";
        for n in &c.pair_notes {
            md += &format!("* {n}\n");
        }
    }
    md += "\n## Per producer\n\n| producer | metric | n | mean | sd | 95 % CI |\n|---|---|---|---|---|---|\n";
    let refs: Vec<&[BulkMetrics]> = c.groups.iter().map(|g| g.1.as_slice()).collect();
    let metrics = common_metrics(&refs);
    for (name, runs) in &c.groups {
        for m in &metrics {
            let s = summarize(&values(runs, m));
            md += &format!(
                "| {name} | {m} | {} | {:.6} | {:.6} | [{:.6}, {:.6}] |\n",
                s.n, s.mean, s.sd, s.ci_lo, s.ci_hi
            );
        }
    }
    md += "\n## Pairwise (Welch)\n\n| result | metric | a | b | Δ mean (b − a) | tolerance | t | ν | p |\n|---|---|---|---|---|---|---|---|---|\n";
    for r in &c.rows {
        let (t, df, p) = r
            .welch
            .map(|w| {
                (
                    format!("{:.3}", w.t),
                    format!("{:.2}", w.df),
                    format!("{:.4}", w.p),
                )
            })
            .unwrap_or(("–".into(), "–".into(), "–".into()));
        md += &format!(
            "| {} | {} | {} | {} | {:.6} | {} | {t} | {df} | {p} |\n",
            if r.pass { "PASS" } else { "**FAIL**" },
            r.metric,
            r.a,
            r.b,
            r.sb.mean - r.sa.mean,
            tol_text(&r.tolerance)
        );
    }
    // Box plots: one chart per metric, producers at x = 1, 2, …
    md += "\n## Distributions\n\nBox plots (box: quartiles, bar: median, whiskers: min–max, dots: seeds).\n\n";
    for m in &metrics {
        let mut chart = Chart {
            title: format!("{m} over seeds"),
            x_label: c
                .groups
                .iter()
                .enumerate()
                .map(|(k, g)| format!("{} = {}", k + 1, g.0))
                .collect::<Vec<_>>()
                .join(", "),
            y_label: m.clone(),
            series: vec![],
        };
        for (k, (name, runs)) in c.groups.iter().enumerate() {
            let mut v = values(runs, m);
            v.sort_by(f64::total_cmp);
            if v.is_empty() {
                continue;
            }
            let x = (k + 1) as f64;
            let q = |f: f64| {
                let pos = f * (v.len() - 1) as f64;
                let (i, fr) = (pos.floor() as usize, pos.fract());
                v[i] + (v[(i + 1).min(v.len() - 1)] - v[i]) * fr
            };
            let (q1, q2, q3) = (q(0.25), q(0.5), q(0.75));
            let col = colors[k % colors.len()].to_string();
            let w = 0.2;
            chart.series.push(Series {
                name: name.clone(),
                points: vec![
                    (x - w, q1),
                    (x + w, q1),
                    (x + w, q3),
                    (x - w, q3),
                    (x - w, q1),
                ],
                color: col.clone(),
                style: Style::Line,
            });
            chart.series.push(Series {
                name: String::new(),
                points: vec![(x - w, q2), (x + w, q2)],
                color: col.clone(),
                style: Style::Line,
            });
            chart.series.push(Series {
                name: String::new(),
                points: vec![
                    (x, v[0]),
                    (x, q1),
                    (x, f64::NAN),
                    (x, q3),
                    (x, v[v.len() - 1]),
                ]
                .into_iter()
                .filter(|p| p.1.is_finite())
                .collect(),
                color: col.clone(),
                style: Style::Dashed,
            });
            chart.series.push(Series {
                name: String::new(),
                points: v.iter().map(|&y| (x, y)).collect(),
                color: col,
                style: Style::Markers,
            });
        }
        // Pad the x range with invisible points at an existing value.
        if let Some(y) = c.groups.iter().flat_map(|g| values(&g.1, m)).next() {
            chart.series.push(Series {
                name: String::new(),
                points: vec![(0.5, y), (c.groups.len() as f64 + 0.5, y)],
                color: "none".into(),
                style: Style::Markers,
            });
        }
        let file = format!("box_{m}.svg");
        write(&out.join(&file), &chart.to_svg())?;
        md += &format!("![{m}]({file})\n\n");
    }
    if !c.bands.is_empty() {
        let mut chart = Chart {
            title: format!("{}: axial stress vs strain, mean ± sd over seeds", c.config),
            x_label: "axial strain (h0 − z)/h0 [-]".into(),
            y_label: "axial stress [Pa]".into(),
            series: vec![],
        };
        for (k, (name, b)) in c.bands.iter().enumerate() {
            let col = colors[k % colors.len()].to_string();
            let pts = |f: f64| -> Vec<(f64, f64)> {
                b.x.iter()
                    .zip(b.mean.iter().zip(&b.sd))
                    .map(|(&x, (&m, &s))| (x, m + f * s))
                    .collect()
            };
            chart.series.push(Series {
                name: format!("{name} mean"),
                points: pts(0.0),
                color: col.clone(),
                style: Style::Line,
            });
            chart.series.push(Series {
                name: format!("{name} ± sd"),
                points: pts(1.0),
                color: col.clone(),
                style: Style::Dashed,
            });
            chart.series.push(Series {
                name: String::new(),
                points: pts(-1.0),
                color: col,
                style: Style::Dashed,
            });
        }
        write(&out.join("stress_strain_bands.svg"), &chart.to_svg())?;
        md += "## Stress–strain bands (loading branch)\n\n![bands](stress_strain_bands.svg)\n\n";
    }
    md += &format!("## Verdict\n\n{}\n", c.verdict());
    write(&out.join("report.md"), &md)?;
    let json = serde_json::to_string_pretty(c).map_err(|e| Error::Invalid(e.to_string()))?;
    write(&out.join("comparison.json"), &json)
}

fn write(path: &Path, text: &str) -> Result<()> {
    crate::io::write_atomic(path, text.as_bytes())
}

/// Groups loaded runs by producer name (helper of tests and the recorded check).
pub fn by_producer(runs: Vec<BulkMetrics>) -> BTreeMap<String, Vec<BulkMetrics>> {
    let mut m: BTreeMap<String, Vec<BulkMetrics>> = BTreeMap::new();
    for r in runs {
        m.entry(r.producer.clone()).or_default().push(r);
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    // Wikipedia, "Welch's t-test", Examples (example 1, equal sample sizes, unequal
    // variances): Welch t = −2.46, ν = 25.0, p = 0.021 (values quoted from the article's
    // table; the article's data sets A1 and A2 below).
    const A1: [f64; 15] = [
        27.5, 21.0, 19.0, 23.6, 17.0, 17.9, 16.9, 20.1, 21.9, 22.6, 23.1, 19.6, 19.0, 21.7, 21.4,
    ];
    const A2: [f64; 15] = [
        27.1, 22.0, 20.8, 23.4, 23.4, 23.5, 25.8, 22.0, 24.8, 20.2, 21.9, 22.1, 22.9, 20.5, 24.4,
    ];

    #[test]
    fn welch_satterthwaite_df_of_equal_terms_and_of_known_terms() {
        // Equal u² and ν: ν_eff = (2u²)² / (2u⁴/ν) = 2ν.
        assert!((welch_satterthwaite_df(&[(0.3, 3.0), (0.3, 3.0)]) - 6.0).abs() < 1e-12);
        // One term known exactly (ν = ∞): ν_eff = (u₁² + u₂²)² ν₁/u₁⁴.
        let inf = f64::INFINITY;
        let nu = welch_satterthwaite_df(&[(1.0, 2.0), (1.0, inf)]);
        assert!((nu - 8.0).abs() < 1e-12, "{nu}");
        // A zero-spread replicated side adds nothing: ν_eff = ν of the other.
        assert!((welch_satterthwaite_df(&[(2.0, 4.0), (0.0, 2.0)]) - 4.0).abs() < 1e-12);
        assert_eq!(welch_satterthwaite_df(&[(1.0, inf), (1.0, inf)]), inf);
    }

    #[test]
    fn welch_matches_the_worked_example() {
        let w = welch_samples(&A1, &A2).unwrap();
        assert!((w.t - (-2.46)).abs() < 0.005, "t = {}", w.t);
        assert!((w.df - 25.0).abs() < 0.05, "ν = {}", w.df);
        assert!((w.p - 0.021).abs() < 0.0005, "p = {}", w.p);
        // Independently (midpoint integration of the t density, see below): t = −2.455356,
        // ν = 24.988529, p = 0.021378.
        assert!((w.t + 2.455_356).abs() < 1e-6 && (w.df - 24.988_529).abs() < 1e-5);
        assert!((w.p - 0.021_378).abs() < 1e-5, "p = {}", w.p);
    }

    #[test]
    fn welch_small_samples_against_hand_values() {
        // a = [1, 2, 3, 4] (mean 2.5, s² = 5/3), b = [2, 4, 6] (mean 4, s² = 4):
        // SE² = 5/12 + 4/3 = 1.75, t = −1.5/√1.75 = −1.133893;
        // ν = 1.75² / ((5/12)²/3 + (4/3)²/2) = 3.234719.
        let w = welch_samples(&[1.0, 2.0, 3.0, 4.0], &[2.0, 4.0, 6.0]).unwrap();
        assert!((w.t + 1.133_893).abs() < 1e-6, "{}", w.t);
        assert!((w.df - 3.234_719).abs() < 1e-5, "{}", w.df);
        // p = 1 − 2∫₀^|t| f_ν(x) dx, computed independently by midpoint integration of
        // the t density Γ((ν+1)/2)/(√(νπ)Γ(ν/2))(1 + x²/ν)^(−(ν+1)/2) (2·10⁵ panels):
        // 0.333824. Table check: ν = 3 gives 0.3393, ν = 4 gives 0.3202.
        assert!((w.p - 0.333_824).abs() < 1e-5, "{}", w.p);
    }

    #[test]
    fn confidence_interval_uses_student_t() {
        // n = 4, mean 2.5, s = 1.290994; t(0.975; 3) = 3.182446 (any t table).
        let s = summarize(&[1.0, 2.0, 3.0, 4.0]);
        let half = 3.182_446 * 1.290_994 / 2.0;
        assert!((s.ci_lo - (2.5 - half)).abs() < 1e-5 && (s.ci_hi - (2.5 + half)).abs() < 1e-5);
    }

    #[test]
    fn pass_rule_and_degenerate_cases() {
        let tol = Tolerance { abs: 0.1, rel: 0.0 };
        // Clearly different but within tolerance: passes.
        let r = compare_metric(
            "m",
            ("a", &[1.0, 1.001, 0.999]),
            ("b", &[1.05, 1.051, 1.049]),
            tol,
        );
        assert!(r.welch.unwrap().p < 0.05 && r.pass);
        // Clearly different, outside tolerance: fails and names the metric.
        let r = compare_metric(
            "axial_strain",
            ("a", &[1.0, 1.001, 0.999]),
            ("b", &[1.5, 1.501, 1.499]),
            tol,
        );
        assert!(!r.pass && r.line().starts_with("FAIL axial_strain"));
        // Zero spread.
        assert_eq!(welch_samples(&[1.0, 1.0], &[1.0, 1.0]).unwrap().p, 1.0);
        assert_eq!(welch_samples(&[1.0, 1.0], &[2.0, 2.0]).unwrap().p, 0.0);
        assert!(welch_samples(&[1.0], &[2.0, 3.0]).is_none());
    }

    #[test]
    fn band_on_common_grid() {
        let c1 = vec![(0.0, 0.0), (1.0, 10.0), (0.5, 3.0)]; // last point dropped (unloading)
        let c2 = vec![(0.0, 0.0), (2.0, 40.0)];
        let b = band(&[c1, c2], 3).unwrap();
        assert_eq!(b.x, vec![0.0, 0.5, 1.0]);
        // at 0.5: 5 and 10 → mean 7.5, sd = 5/√2·… = 3.5355
        assert!((b.mean[1] - 7.5).abs() < 1e-12 && (b.sd[1] - 3.535_533_9).abs() < 1e-6);
        assert!((b.mean[2] - 15.0).abs() < 1e-12);
    }

    fn run(p: &str, seed: u64, strain: f64) -> BulkMetrics {
        BulkMetrics {
            producer: p.into(),
            test: "compression".into(),
            config: "t".into(),
            seed,
            scale: 0.25,
            particles: 10,
            time_step_s: 1e-5,
            metrics: [("axial_strain".to_string(), strain)].into_iter().collect(),
            curve: vec![(0.0, 0.0), (strain, 6e4)],
        }
    }

    #[test]
    fn report_has_tables_plots_and_names_failures() {
        let groups = vec![
            (
                "rust".to_string(),
                vec![
                    run("rust", 1, 0.20),
                    run("rust", 2, 0.21),
                    run("rust", 3, 0.22),
                ],
            ),
            (
                "liggghts".to_string(),
                vec![
                    run("liggghts", 1, 0.40),
                    run("liggghts", 2, 0.41),
                    run("liggghts", 3, 0.42),
                ],
            ),
        ];
        let c = assemble("t", "compression", 0.25, groups, vec![]);
        assert_eq!(c.failures().len(), 1);
        assert_eq!(c.failures()[0].metric, "axial_strain");
        let dir = tempfile::tempdir().unwrap();
        write_report(&c, dir.path()).unwrap();
        let md = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
        assert!(
            md.contains("| **FAIL** | axial_strain | rust | liggghts | 0.200000 |"),
            "{md}"
        );
        assert!(md.contains("Failing metrics: axial_strain (rust vs liggghts)"));
        for f in ["box_axial_strain.svg", "stress_strain_bands.svg"] {
            let svg = std::fs::read_to_string(dir.path().join(f)).unwrap();
            assert!(svg.starts_with("<svg") && !svg.contains("NaN"), "{f}");
        }
    }
}
