//! Ordinary least squares (Montgomery §10.2): β̂ = (XᵀX)⁻¹Xᵀy, computed from
//! the singular value decomposition of X for numerical stability.

use super::DoeError;
use nalgebra::{DMatrix, DVector};

/// The result of an OLS fit.
#[derive(Debug, Clone)]
pub struct OlsFit {
    /// β̂, one per column of X.
    pub coefficients: Vec<f64>,
    /// Standard errors se(β̂_j) = sqrt(σ̂² C_jj), C = (XᵀX)⁻¹ (Montgomery eq. 10.27);
    /// NaN when there are no residual degrees of freedom.
    pub std_errors: Vec<f64>,
    /// Fitted values ŷ = Xβ̂.
    pub fitted: Vec<f64>,
    /// Residuals e = y − ŷ.
    pub residuals: Vec<f64>,
    /// Residual sum of squares SS_E = eᵀe.
    pub sse: f64,
    /// Residual degrees of freedom n − p.
    pub df_resid: usize,
    /// (XᵀX)⁻¹, row-major p × p.
    pub xtx_inv: DMatrix<f64>,
    /// Diagonal of the hat matrix H = X(XᵀX)⁻¹Xᵀ (leverages).
    pub leverage: Vec<f64>,
}

/// Fit y = Xβ + ε by least squares. A rank-deficient X (relative singular
/// value below 1e-10) gives [`DoeError::SingularDesign`].
pub fn ols(x: &DMatrix<f64>, y: &[f64], context: &str) -> Result<OlsFit, DoeError> {
    let (n, p) = x.shape();
    if n < p {
        return Err(DoeError::NotEnoughRuns {
            context: context.into(),
            message: format!("{n} runs cannot fit a model with {p} parameters"),
        });
    }
    let svd = x.clone().svd(true, true);
    let s = &svd.singular_values;
    let smax = s.iter().cloned().fold(0.0, f64::max);
    let rank = s.iter().filter(|&&v| v > 1e-10 * smax.max(1e-300)).count();
    if rank < p || smax == 0.0 {
        return Err(DoeError::SingularDesign {
            context: context.into(),
            params: p,
            rank,
        });
    }
    let u = svd.u.as_ref().expect("u requested");
    let vt = svd.v_t.as_ref().expect("v_t requested");
    let yv = DVector::from_column_slice(y);
    // β = V Σ⁻¹ Uᵀ y
    let uty = u.transpose() * &yv;
    let mut w = DVector::zeros(p);
    for j in 0..p {
        w[j] = uty[j] / s[j];
    }
    let beta = vt.transpose() * w;
    // (XᵀX)⁻¹ = V Σ⁻² Vᵀ
    let mut vs = vt.transpose();
    for j in 0..p {
        let f = 1.0 / (s[j] * s[j]);
        for i in 0..p {
            vs[(i, j)] *= f;
        }
    }
    let xtx_inv = &vs * vt;
    let fitted = x * &beta;
    let residuals: Vec<f64> = (0..n).map(|i| y[i] - fitted[i]).collect();
    let sse: f64 = residuals.iter().map(|e| e * e).sum();
    let df_resid = n - p;
    let mse = if df_resid > 0 {
        sse / df_resid as f64
    } else {
        f64::NAN
    };
    let std_errors = (0..p).map(|j| (mse * xtx_inv[(j, j)]).sqrt()).collect();
    let leverage = (0..n)
        .map(|i| (0..p).map(|j| u[(i, j)] * u[(i, j)]).sum())
        .collect();
    Ok(OlsFit {
        coefficients: beta.iter().cloned().collect(),
        std_errors,
        fitted: fitted.iter().cloned().collect(),
        residuals,
        sse,
        df_resid,
        xtx_inv,
        leverage,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_line_textbook() {
        // y = 1 + 2x exactly plus a symmetric perturbation: slope and
        // intercept by the closed-form formulas b1 = Sxy/Sxx, b0 = ȳ − b1 x̄.
        let xs = [0.0, 1.0, 2.0, 3.0, 4.0];
        let ys = [1.1, 2.9, 5.2, 6.8, 9.0];
        let x = DMatrix::from_fn(5, 2, |i, j| if j == 0 { 1.0 } else { xs[i] });
        let f = ols(&x, &ys, "t").unwrap();
        let xb = 2.0;
        let yb: f64 = ys.iter().sum::<f64>() / 5.0;
        let sxy: f64 = xs.iter().zip(&ys).map(|(a, b)| (a - xb) * (b - yb)).sum();
        let b1 = sxy / 10.0;
        assert!((f.coefficients[1] - b1).abs() < 1e-12);
        assert!((f.coefficients[0] - (yb - b1 * xb)).abs() < 1e-12);
        // leverages sum to p
        assert!((f.leverage.iter().sum::<f64>() - 2.0).abs() < 1e-12);
    }

    #[test]
    fn singular_is_an_error() {
        let x = DMatrix::from_fn(4, 2, |i, _| i as f64);
        assert!(matches!(
            ols(&x, &[1.0, 2.0, 3.0, 4.0], "t"),
            Err(DoeError::SingularDesign { rank: 1, .. })
        ));
    }
}
