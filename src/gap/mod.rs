//! Sim-to-real gap diagnosis (issue 8): where the gap lies, which unmodelled
//! effect explains it, and how far it shrinks on held-out data.
//!
//! The method follows Kennedy & O'Hagan (2001, JRSS-B 63:425) in spirit: the
//! measured value is z(x) = η(x, θ) + δ(x) + ε with δ(x) the discrepancy over the
//! control inputs x (speed, overlap, …); "where" is the standardised discrepancy
//! per observation and its trend in x, "which effect" is the model extension that
//! makes δ(x) shrink on held-out x (literature note §3.2, §3.5).
//!
//! Data flow (see `docs/gap.md`):
//!
//! ```text
//! measured.csv ──measured::load──► MeasuredSet ─┐
//! model.toml ──model::load──► Model (dyn Simulator) ─┼─► diagnose::diagnose ─► Diagnosis ─► report
//! effects.toml ──effects::load_catalogue──► [dyn Effect] ┘
//! bench::run: twin experiments through the same path, confusion matrix
//! ```
//!
//! - [`measured`]: the data format (scalar CSV + curve files), validated with
//!   file/line/column errors;
//! - [`model`]: the [`model::Simulator`] trait and its native two-particle and
//!   recorded implementations;
//! - [`bulk`]: the bulk / tillage simulator (repose, compression, soil bin);
//! - [`effects`]: candidate effects as plug-ins, one file each;
//! - [`residuals`]: standardised residuals, trends, curve segments;
//! - [`gap_test`]: is there a gap (RMS, largest score, levels per quantity);
//! - [`diagnose`]: hold-out splits, fitting, ranking, verdict;
//! - [`check`]: quantities held out of the fit, which an explanation must predict;
//! - [`report`]: `diagnosis.json`, `diagnosis.md`, SVG plots;
//! - [`bench`]: twin experiments with withheld effects (contact level);
//! - [`bench_bulk`]: the CI-scale bulk bench on the native solver;
//! - [`bench_engine`], [`bench_bulk_engine`]: cases with LIGGGHTS-produced truth
//!   (contact and bulk);
//! - [`cli`]: `xcheck gap diagnose | bench`.

pub mod bench;
pub mod bench_bulk;
pub mod bench_bulk_engine;
pub mod bench_engine;
pub mod bulk;
pub mod check;
pub mod cli;
pub mod diagnose;
pub mod effects;
pub mod gap_test;
pub mod measured;
pub mod model;
pub mod report;
pub mod residuals;
pub mod rng;

/// Threshold τ on the RMS of standardised residuals below which the data are
/// consistent with the model ("no gap"): 2, i.e. two standard deviations on
/// average (a 2σ rule; for Gaussian residuals E[z²] = 1).
pub const GAP_THRESHOLD: f64 = 2.0;

/// A number with `digits` significant digits in plain notation when its
/// magnitude is in [1e-3, 1e6) (trailing zeros trimmed), else scientific.
pub fn plain(v: f64, digits: usize) -> String {
    if !v.is_finite() || v == 0.0 {
        return crate::report::table::sig(v, digits);
    }
    let mag = v.abs().log10().floor() as i32;
    if !(-3..6).contains(&mag) {
        return crate::report::table::sig(v, digits);
    }
    let decimals = (digits as i32 - 1 - mag).max(0) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn plain_numbers() {
        assert_eq!(super::plain(12.0, 6), "12");
        assert_eq!(super::plain(14.5, 4), "14.5");
        assert_eq!(super::plain(-4.0, 3), "-4");
        assert_eq!(super::plain(0.0074, 2), "0.0074");
        assert_eq!(super::plain(1e-5, 2), "1.0e-5");
    }
}
