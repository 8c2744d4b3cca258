//! Polynomial model terms and the design matrix (Montgomery §10.2: the
//! regression model y = Xβ + ε).

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// Which polynomial model to fit to the factors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
pub enum ModelKind {
    /// Intercept and main effects.
    Linear,
    /// Main effects and all two-factor interactions.
    Interaction,
    /// Full second-order model: main effects, two-factor interactions, squares.
    Quadratic,
}

/// One monomial term: the exponent of every variable (all zero = intercept).
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct Term {
    /// Exponent per variable, in the order of the variable names.
    pub powers: Vec<u8>,
}

impl Term {
    /// The intercept for `n` variables.
    pub fn intercept(n: usize) -> Self {
        Term { powers: vec![0; n] }
    }
    /// The main effect of variable `i`.
    pub fn main(n: usize, i: usize) -> Self {
        let mut p = vec![0; n];
        p[i] = 1;
        Term { powers: p }
    }
    /// The product of variables `i` and `j` (`i == j` gives the square).
    pub fn product(n: usize, i: usize, j: usize) -> Self {
        let mut p = vec![0; n];
        p[i] += 1;
        p[j] += 1;
        Term { powers: p }
    }
    /// Total degree.
    pub fn order(&self) -> u32 {
        self.powers.iter().map(|&p| p as u32).sum()
    }
    /// True for the intercept.
    pub fn is_intercept(&self) -> bool {
        self.order() == 0
    }
    /// Hierarchy: `self` contains `other` when every exponent of `other` is
    /// at most that of `self` (so x1 ⊂ x1x2 and x1 ⊂ x1²).
    pub fn contains(&self, other: &Term) -> bool {
        self.powers.iter().zip(&other.powers).all(|(a, b)| b <= a)
    }
    /// Value of the monomial at `x`.
    pub fn eval(&self, x: &[f64]) -> f64 {
        self.powers
            .iter()
            .zip(x)
            .map(|(&p, &v)| v.powi(p as i32))
            .product()
    }
    /// Display name: `1`, `A`, `A*B`, `A^2`.
    pub fn name(&self, names: &[String]) -> String {
        if self.is_intercept() {
            return "intercept".into();
        }
        let mut parts = Vec::new();
        for (i, &p) in self.powers.iter().enumerate() {
            match p {
                0 => {}
                1 => parts.push(names[i].clone()),
                _ => parts.push(format!("{}^{}", names[i], p)),
            }
        }
        parts.join("*")
    }
}

/// The terms of a model over `k` factors (variables `0..k`), followed by the
/// main effects of `n_dummy` dummy columns (variables `k..k+n_dummy`), which
/// enter linearly only. Order: intercept, main effects, two-factor
/// interactions, squares, dummies — the order of Design-Expert's ANOVA table.
pub fn model_terms(k: usize, n_dummy: usize, kind: ModelKind) -> Vec<Term> {
    let n = k + n_dummy;
    let mut t = vec![Term::intercept(n)];
    t.extend((0..k).map(|i| Term::main(n, i)));
    if kind != ModelKind::Linear {
        for i in 0..k {
            for j in i + 1..k {
                t.push(Term::product(n, i, j));
            }
        }
    }
    if kind == ModelKind::Quadratic {
        t.extend((0..k).map(|i| Term::product(n, i, i)));
    }
    t.extend((k..n).map(|i| Term::main(n, i)));
    t
}

/// Model row vector x(·) for one point.
pub fn model_row(terms: &[Term], x: &[f64]) -> Vec<f64> {
    terms.iter().map(|t| t.eval(x)).collect()
}

/// The n × p design matrix X with X[i][j] = term_j(x_i).
pub fn design_matrix(terms: &[Term], runs: &[Vec<f64>]) -> DMatrix<f64> {
    DMatrix::from_fn(runs.len(), terms.len(), |i, j| terms[j].eval(&runs[i]))
}

/// Evaluate a polynomial Σ β_j term_j(x).
pub fn predict(terms: &[Term], coef: &[f64], x: &[f64]) -> f64 {
    terms.iter().zip(coef).map(|(t, b)| b * t.eval(x)).sum()
}

/// Re-express a polynomial in coded units x_i = (z_i − c_i)/s_i as a
/// polynomial in natural units z (exact expansion of each monomial).
/// Returns (term, coefficient) pairs in a deterministic order, zero
/// coefficients dropped.
pub fn to_natural_polynomial(
    terms: &[Term],
    coef: &[f64],
    centre: &[f64],
    step: &[f64],
) -> Vec<(Term, f64)> {
    use std::collections::BTreeMap;
    let n = centre.len();
    let mut out: BTreeMap<Vec<u8>, f64> = BTreeMap::new();
    for (t, &b) in terms.iter().zip(coef) {
        // Start with the constant polynomial b, multiply by ((z_i − c_i)/s_i)^p.
        let mut poly: BTreeMap<Vec<u8>, f64> = BTreeMap::new();
        poly.insert(vec![0; n], b);
        for (i, &p) in t.powers.iter().enumerate() {
            for _ in 0..p {
                let mut next = BTreeMap::new();
                for (pw, c) in &poly {
                    let mut up = pw.clone();
                    up[i] += 1;
                    *next.entry(up).or_insert(0.0) += c / step[i];
                    *next.entry(pw.clone()).or_insert(0.0) += -c * centre[i] / step[i];
                }
                poly = next;
            }
        }
        for (pw, c) in poly {
            *out.entry(pw).or_insert(0.0) += c;
        }
    }
    let mut v: Vec<(Term, f64)> = out
        .into_iter()
        .filter(|(_, c)| *c != 0.0)
        .map(|(p, c)| (Term { powers: p }, c))
        .collect();
    v.sort_by(|a, b| {
        a.0.order()
            .cmp(&b.0.order())
            .then_with(|| b.0.powers.cmp(&a.0.powers))
    });
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quadratic_two_factor_terms() {
        let t = model_terms(2, 0, ModelKind::Quadratic);
        let names: Vec<String> = vec!["A".into(), "B".into()];
        let n: Vec<String> = t.iter().map(|t| t.name(&names)).collect();
        assert_eq!(n, ["intercept", "A", "B", "A*B", "A^2", "B^2"]);
        assert!(t[3].contains(&t[1]) && t[4].contains(&t[1]) && !t[4].contains(&t[2]));
    }

    #[test]
    fn natural_expansion_matches_direct_evaluation() {
        let t = model_terms(2, 0, ModelKind::Quadratic);
        let b = [20.5, -4.4, 1.1, 0.3, 5.2, 7.3];
        let (c, s) = ([12.0, 0.45], [4.0, 0.125]);
        let nat = to_natural_polynomial(&t, &b, &c, &s);
        for z in [[7.32, 0.543], [4.0, 0.2], [20.0, 0.7]] {
            let x = [(z[0] - c[0]) / s[0], (z[1] - c[1]) / s[1]];
            let direct = predict(&t, &b, &x);
            let via: f64 = nat.iter().map(|(t, c)| c * t.eval(&z)).sum();
            assert!((direct - via).abs() < 1e-9, "{direct} vs {via}");
        }
    }

    proptest::proptest! {
        #[test]
        fn natural_expansion_is_exact(
            b in proptest::collection::vec(-50.0f64..50.0, 6),
            c in proptest::collection::vec(-20.0f64..20.0, 2),
            st in proptest::collection::vec(0.1f64..10.0, 2),
            z in proptest::collection::vec(-30.0f64..30.0, 2),
        ) {
            let t = model_terms(2, 0, ModelKind::Quadratic);
            let nat = to_natural_polynomial(&t, &b, &c, &st);
            let x = [(z[0] - c[0]) / st[0], (z[1] - c[1]) / st[1]];
            let direct = predict(&t, &b, &x);
            let via: f64 = nat.iter().map(|(t, c)| c * t.eval(&z)).sum();
            proptest::prop_assert!((direct - via).abs() <= 1e-5 * (1.0 + direct.abs()));
        }
    }
}
