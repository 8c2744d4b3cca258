//! One row of a verification report.

use serde::Serialize;

/// A check: a quantity of a case against an expected value and tolerance.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Check {
    /// Case name.
    pub case: String,
    /// Quantity (with its arguments).
    pub quantity: String,
    /// Expected value (SI).
    pub expected: f64,
    /// Measured value (SI).
    pub got: f64,
    /// |got − expected| / |expected| (absolute error when expected = 0).
    pub rel_err: f64,
    /// Relative tolerance.
    pub tol: f64,
    /// Absolute tolerance.
    pub abs_tol: f64,
    /// Whether it passed.
    pub pass: bool,
    /// Where the expected value comes from.
    pub source: String,
    /// Error text when the quantity could not be measured.
    pub error: Option<String>,
}

impl Check {
    /// Passes when |got − expected| ≤ max(rel_tol·|expected|, abs_tol).
    pub fn new(
        case: &str,
        quantity: &str,
        expected: f64,
        got: f64,
        rel_tol: f64,
        abs_tol: f64,
        source: &str,
    ) -> Self {
        let diff = (got - expected).abs();
        let rel_err = if expected != 0.0 {
            diff / expected.abs()
        } else {
            diff
        };
        let pass = got.is_finite() && diff <= (rel_tol * expected.abs()).max(abs_tol);
        Check {
            case: case.into(),
            quantity: quantity.into(),
            expected,
            got,
            rel_err,
            tol: rel_tol,
            abs_tol,
            pass,
            source: source.into(),
            error: None,
        }
    }

    /// A check whose quantity or expected value could not be computed: a failure.
    pub fn failed(case: &str, quantity: &str, error: &str, source: &str) -> Self {
        Check {
            case: case.into(),
            quantity: quantity.into(),
            expected: f64::NAN,
            got: f64::NAN,
            rel_err: f64::NAN,
            tol: 0.0,
            abs_tol: 0.0,
            pass: false,
            source: source.into(),
            error: Some(error.into()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tolerance_is_the_larger_of_relative_and_absolute() {
        assert!(Check::new("c", "q", 1.0, 1.0 + 9e-6, 1e-5, 0.0, "s").pass);
        assert!(!Check::new("c", "q", 1.0, 1.0 + 2e-5, 1e-5, 0.0, "s").pass);
        assert!(Check::new("c", "q", 0.0, 1e-13, 0.0, 1e-12, "s").pass);
        assert!(!Check::new("c", "q", 1.0, f64::NAN, 1.0, 1.0, "s").pass);
    }
}
