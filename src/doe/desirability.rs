//! Derringer–Suich desirability and its optimisation.
//!
//! Sources: Derringer, G. & Suich, R. (1980), "Simultaneous optimization of
//! several response variables", *J. Quality Technology* 12(4), 214–219;
//! Stat-Ease *Design-Expert* help, "Numerical optimization" (importance
//! r_i = 1..5, shown as "+" .. "+++++": D = (Π d_i^{r_i})^{1/Σ r_i}).

use super::DoeError;
use super::anova::FitModel;
use super::solve::{Poly2, solve_quadratic_pair};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// The goal for one response.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Goal {
    /// Target is best (Derringer & Suich eq. 4 with s = t = 1):
    /// d = (y − L)/(T − L) on [L, T], (U − y)/(U − T) on [T, U], 0 outside.
    Target {
        /// Lower limit L.
        low: f64,
        /// Target T.
        target: f64,
        /// Upper limit U.
        high: f64,
    },
    /// Minimise: d = 1 below L, (U − y)/(U − L) on [L, U], 0 above U.
    Minimize {
        /// Lower limit L.
        low: f64,
        /// Upper limit U.
        high: f64,
    },
    /// Maximise: d = 0 below L, (y − L)/(U − L) on [L, U], 1 above U.
    Maximize {
        /// Lower limit L.
        low: f64,
        /// Upper limit U.
        high: f64,
    },
}

impl Goal {
    /// A target goal, checking L < T < U.
    pub fn target(low: f64, target: f64, high: f64) -> Result<Self, DoeError> {
        if !(low < target && target < high) {
            return Err(DoeError::bad_arg(
                "target",
                format!("target {target} must lie strictly inside the limits [{low}, {high}]"),
            ));
        }
        Ok(Goal::Target { low, target, high })
    }

    /// Individual desirability d(y) ∈ [0, 1] (Derringer & Suich 1980, eqs. 1–4,
    /// linear shape: weights s = t = 1).
    pub fn desirability(&self, y: f64) -> f64 {
        match *self {
            Goal::Target { low, target, high } => {
                if y < low || y > high {
                    0.0
                } else if y <= target {
                    (y - low) / (target - low)
                } else {
                    (high - y) / (high - target)
                }
            }
            Goal::Minimize { low, high } => ((high - y) / (high - low)).clamp(0.0, 1.0),
            Goal::Maximize { low, high } => ((y - low) / (high - low)).clamp(0.0, 1.0),
        }
    }
}

/// Overall desirability D = (Π d_i^{r_i})^{1/Σ r_i} (Design-Expert; with all
/// r_i equal this is Derringer & Suich's geometric mean, eq. 5).
pub fn overall(d: &[f64], importance: &[u8]) -> f64 {
    if d.iter().any(|&v| v <= 0.0) {
        return 0.0;
    }
    let w: f64 = importance.iter().map(|&r| r as f64).sum();
    let s: f64 = d
        .iter()
        .zip(importance)
        .map(|(&v, &r)| r as f64 * v.ln())
        .sum();
    (s / w).exp()
}

/// The search region in coded units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Region {
    /// ‖x‖ ≤ radius (the rotatable circle / sphere).
    Circle {
        /// Radius.
        radius: f64,
    },
    /// |x_i| ≤ half for all i (cube or axial square).
    Box {
        /// Half width.
        half: f64,
    },
}

impl Region {
    /// True when x lies in the region (with 1e-9 slack).
    pub fn contains(&self, x: &[f64]) -> bool {
        match *self {
            Region::Circle { radius } => {
                x.iter().map(|v| v * v).sum::<f64>().sqrt() <= radius + 1e-9
            }
            Region::Box { half } => x.iter().all(|v| v.abs() <= half + 1e-9),
        }
    }
    fn excess(&self, x: &[f64]) -> f64 {
        match *self {
            Region::Circle { radius } => {
                (x.iter().map(|v| v * v).sum::<f64>().sqrt() - radius).max(0.0)
            }
            Region::Box { half } => x.iter().map(|v| (v.abs() - half).max(0.0)).sum(),
        }
    }
    fn scale(&self) -> f64 {
        match *self {
            Region::Circle { radius } => radius,
            Region::Box { half } => half,
        }
    }
}

/// One response with its goal and importance (1..=5).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ResponseGoal {
    /// Index of the model in the model list.
    pub model: usize,
    /// Goal.
    pub goal: Goal,
    /// Importance r ∈ 1..=5 ("+" .. "+++++").
    pub importance: u8,
}

/// The objective: D at x (coded units) for models and goals.
pub fn desirability_at(models: &[FitModel], goals: &[ResponseGoal], x: &[f64]) -> f64 {
    let d: Vec<f64> = goals
        .iter()
        .map(|g| g.goal.desirability(models[g.model].predict(x)))
        .collect();
    let r: Vec<u8> = goals.iter().map(|g| g.importance).collect();
    overall(&d, &r)
}

/// Nelder–Mead maximisation of `f` from `x0` (Nelder & Mead 1965; standard
/// coefficients 1, 2, ½, ½). Deterministic.
pub fn nelder_mead_max(
    f: &dyn Fn(&[f64]) -> f64,
    x0: &[f64],
    size: f64,
    iters: usize,
) -> (Vec<f64>, f64) {
    let n = x0.len();
    let mut s: Vec<Vec<f64>> = vec![x0.to_vec()];
    for i in 0..n {
        let mut p = x0.to_vec();
        p[i] += size;
        s.push(p);
    }
    let mut v: Vec<f64> = s.iter().map(|p| f(p)).collect();
    for _ in 0..iters {
        let mut idx: Vec<usize> = (0..=n).collect();
        idx.sort_by(|&a, &b| v[b].total_cmp(&v[a]));
        s = idx.iter().map(|&i| s[i].clone()).collect();
        v = idx.iter().map(|&i| v[i]).collect();
        let spread = (1..=n)
            .map(|i| {
                s[i].iter()
                    .zip(&s[0])
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max)
            })
            .fold(0.0, f64::max);
        if spread < 1e-12 {
            break;
        }
        let c: Vec<f64> = (0..n)
            .map(|j| s[..n].iter().map(|p| p[j]).sum::<f64>() / n as f64)
            .collect();
        let along = |t: f64| -> Vec<f64> { (0..n).map(|j| c[j] + t * (s[n][j] - c[j])).collect() };
        let xr = along(-1.0);
        let fr = f(&xr);
        if fr > v[0] {
            let xe = along(-2.0);
            let fe = f(&xe);
            if fe > fr {
                s[n] = xe;
                v[n] = fe;
            } else {
                s[n] = xr;
                v[n] = fr;
            }
        } else if fr > v[n - 1] {
            s[n] = xr;
            v[n] = fr;
        } else {
            let (xc, fc) = if fr > v[n] {
                let x = along(-0.5);
                let fx = f(&x);
                (x, fx)
            } else {
                let x = along(0.5);
                let fx = f(&x);
                (x, fx)
            };
            if fc > v[n].max(fr) {
                s[n] = xc;
                v[n] = fc;
            } else {
                for i in 1..=n {
                    s[i] = (0..n)
                        .map(|j| s[0][j] + 0.5 * (s[i][j] - s[0][j]))
                        .collect();
                    v[i] = f(&s[i]);
                }
            }
        }
    }
    let b = (0..=n)
        .max_by(|&a, &b| v[a].total_cmp(&v[b]).then(b.cmp(&a)))
        .unwrap_or(0);
    (s[b].clone(), v[b])
}

/// Newton polish of "every target response equals its target" when there
/// are as many target goals as factors (finite-difference Jacobian).
fn polish_targets(models: &[FitModel], goals: &[ResponseGoal], x0: &[f64]) -> Option<Vec<f64>> {
    let k = x0.len();
    let tg: Vec<(usize, f64)> = goals
        .iter()
        .filter_map(|g| match g.goal {
            Goal::Target { target, .. } => Some((g.model, target)),
            _ => None,
        })
        .collect();
    if tg.len() != k {
        return None;
    }
    let r =
        |x: &[f64]| DVector::from_iterator(k, tg.iter().map(|&(m, t)| models[m].predict(x) - t));
    let mut x = x0.to_vec();
    for _ in 0..50 {
        let f0 = r(&x);
        if f0.norm() < 1e-13 {
            break;
        }
        let mut j = DMatrix::zeros(k, k);
        for c in 0..k {
            let h = 1e-7 * (1.0 + x[c].abs());
            let mut xp = x.clone();
            xp[c] += h;
            let mut xm = x.clone();
            xm[c] -= h;
            let d = (r(&xp) - r(&xm)) / (2.0 * h);
            j.set_column(c, &d);
        }
        let step = j.lu().solve(&f0)?;
        for c in 0..k {
            x[c] -= step[c];
        }
    }
    (r(&x).norm() < 1e-9 && x.iter().zip(x0).all(|(a, b)| (a - b).abs() < 0.05)).then_some(x)
}

/// A local optimum of D.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Optimum {
    /// Location, coded units.
    pub x: Vec<f64>,
    /// Overall desirability.
    pub d: f64,
}

/// Deterministic multi-start search of D over `region`: Nelder–Mead from a
/// grid of starts (9 per axis for k ≤ 2, 5 for k = 3, 3 beyond) inside the
/// region, restarted once from its end point, polished by Newton on the
/// targets when possible; returns EVERY distinct optimum (coded distance
/// > 1e-4) whose D is within `tol` of the best, best first.
pub fn optimize(
    models: &[FitModel],
    goals: &[ResponseGoal],
    region: Region,
    tol: f64,
) -> Vec<Optimum> {
    let k = models.first().map(|m| m.factors.len()).unwrap_or(0);
    if k == 0 || goals.is_empty() {
        return vec![];
    }
    let obj = |x: &[f64]| -> f64 {
        let e = region.excess(x);
        if e > 0.0 {
            -e
        } else {
            desirability_at(models, goals, x)
        }
    };
    let per: usize = match k {
        1 | 2 => 9,
        3 => 5,
        _ => 3,
    };
    let a = region.scale();
    let mut found: Vec<Optimum> = Vec::new();
    let total = per.pow(k as u32);
    for s in 0..total {
        let mut x0 = Vec::with_capacity(k);
        let mut q = s;
        for _ in 0..k {
            x0.push(-a + 2.0 * a * (q % per) as f64 / (per - 1) as f64);
            q /= per;
        }
        if !region.contains(&x0) {
            continue;
        }
        let (x1, _) = nelder_mead_max(&obj, &x0, 0.1 * a, 4000);
        let (mut x2, mut f2) = nelder_mead_max(&obj, &x1, 0.01 * a, 4000);
        if let Some(xp) = polish_targets(models, goals, &x2)
            && region.contains(&xp)
        {
            let fp = obj(&xp);
            if fp >= f2 {
                x2 = xp;
                f2 = fp;
            }
        }
        if f2 > 0.0 {
            found.push(Optimum { x: x2, d: f2 });
        }
    }
    found.sort_by(|a, b| b.d.total_cmp(&a.d));
    let best = match found.first() {
        Some(o) => o.d,
        None => return vec![],
    };
    let mut out: Vec<Optimum> = Vec::new();
    for o in found.into_iter().filter(|o| o.d >= best - tol) {
        if !out.iter().any(|p| {
            p.x.iter()
                .zip(&o.x)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
                < 1e-4
        }) {
            out.push(o);
        }
    }
    out.sort_by(|a, b| b.d.total_cmp(&a.d).then(a.x[0].total_cmp(&b.x[0])));
    out
}

/// For two factors and two responses with models of degree ≤ 2: every real
/// point where both predictions equal the given targets (coded units), and
/// whether the resultant was degenerate (see [`super::solve`]).
pub fn exact_target_solutions(
    models: &[FitModel],
    targets: &[(usize, f64)],
) -> Result<(Vec<Vec<f64>>, bool), DoeError> {
    if targets.len() != 2 || models.iter().any(|m| m.factors.len() != 2) {
        return Err(DoeError::bad_arg(
            "target",
            "exact solutions need two factors and two target responses",
        ));
    }
    if models.iter().any(|m| m.terms.iter().any(|t| t.order() > 2)) {
        return Err(DoeError::bad_arg(
            "model",
            "exact solutions need models of degree ≤ 2",
        ));
    }
    let p: Vec<Poly2> = targets
        .iter()
        .map(|&(m, t)| Poly2::from_terms(&models[m].terms, &models[m].coefficients, t))
        .collect();
    let scan = 4.0 * models.iter().map(|m| m.axial).fold(1.0, f64::max);
    let s = solve_quadratic_pair(&p[0], &p[1], scan);
    Ok((
        s.points.into_iter().map(|(x, y)| vec![x, y]).collect(),
        s.degenerate,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn individual_desirabilities() {
        let g = Goal::target(20.0, 30.0, 40.0).unwrap();
        assert_eq!(g.desirability(30.0), 1.0);
        assert_eq!(g.desirability(25.0), 0.5);
        assert_eq!(g.desirability(37.5), 0.25);
        assert_eq!(g.desirability(41.0), 0.0);
        assert!(Goal::target(20.0, 45.0, 40.0).is_err());
        assert_eq!(
            Goal::Minimize {
                low: 0.0,
                high: 4.0
            }
            .desirability(1.0),
            0.75
        );
        assert_eq!(
            Goal::Maximize {
                low: 0.0,
                high: 4.0
            }
            .desirability(1.0),
            0.25
        );
        assert_eq!(
            Goal::Maximize {
                low: 0.0,
                high: 4.0
            }
            .desirability(5.0),
            1.0
        );
    }

    #[test]
    fn overall_weighted_geometric_mean() {
        // d = (0.5, 0.8), r = (3, 4): D = (0.5³ · 0.8⁴)^{1/7}.
        let d = overall(&[0.5, 0.8], &[3, 4]);
        assert!((d - (0.125f64 * 0.4096).powf(1.0 / 7.0)).abs() < 1e-14);
        assert_eq!(overall(&[0.0, 1.0], &[1, 1]), 0.0);
        assert!((overall(&[0.25, 1.0], &[1, 1]) - 0.5).abs() < 1e-15);
    }

    #[test]
    fn nelder_mead_finds_a_peak() {
        let f = |x: &[f64]| -(x[0] - 0.3).abs() - 2.0 * (x[1] + 0.2).abs();
        let (x, v) = nelder_mead_max(&f, &[1.0, 1.0], 0.2, 5000);
        assert!(
            (x[0] - 0.3).abs() < 1e-8 && (x[1] + 0.2).abs() < 1e-8,
            "{x:?} {v}"
        );
    }
}
