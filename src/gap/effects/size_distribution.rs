//! Particle size distribution: width and fines fraction of the sieve classes.
//! The model's classes (the paper: 3 mm 64.54 %, 5 mm 35.46 % by mass) are
//! spread about their mass-weighted geometric mean diameter,
//! ln d_i' = ln d_g + s (ln d_i − ln d_g), ln d_g = Σ f_i ln d_i (the log-scale
//! width of a sieve analysis, Krumbein & Pettijohn 1938 φ scale), and the mass
//! fraction of the finest class is set to f (the others rescaled to keep their
//! proportions). The PSD changes packing density and repose angle (Roessler &
//! Katterfeld 2018, Particuology 40:161; literature note §3.5). With one class
//! only, the width acts and the fines fraction has no class to act on.

use super::{BulkSetup, Effect, ParamSpec};

/// The effect.
pub struct SizeDistribution;

/// Registry instance.
pub static EFFECT: SizeDistribution = SizeDistribution;

/// Diameters spread by `s` about the mass-weighted geometric mean (see the module).
pub fn widen(diameters: &[f64], fractions: &[f64], s: f64) -> Vec<f64> {
    let ln_g: f64 = diameters
        .iter()
        .zip(fractions)
        .map(|(d, f)| f * d.ln())
        .sum();
    diameters
        .iter()
        .map(|d| (ln_g + s * (d.ln() - ln_g)).exp())
        .collect()
}

/// Mass fractions with the finest class at `f`, the others rescaled.
pub fn with_fines(diameters: &[f64], fractions: &[f64], f: f64) -> Vec<f64> {
    let fine = (0..diameters.len())
        .min_by(|&a, &b| diameters[a].total_cmp(&diameters[b]))
        .unwrap_or(0);
    let rest: f64 = 1.0 - fractions[fine];
    fractions
        .iter()
        .enumerate()
        .map(|(i, &x)| {
            if i == fine {
                f
            } else if rest > 0.0 {
                x * (1.0 - f) / rest
            } else {
                0.0
            }
        })
        .collect()
}

impl Effect for SizeDistribution {
    super::describe!(
        "size_distribution",
        "sieve classes spread ×s in log-diameter about d_g; finest class at mass fraction f",
        "Krumbein & Pettijohn 1938 (φ scale); Roessler & Katterfeld 2018 Particuology 40:161",
        Bulk
    );
    fn params(&self) -> Vec<ParamSpec> {
        vec![
            ParamSpec::new("width", 0.5, 1.5, "1").limited(Some(0.0), None),
            ParamSpec::new("fines_fraction", 0.3, 0.9, "1").limited(Some(0.0), Some(1.0)),
        ]
    }
    fn apply_bulk(&self, s: &mut BulkSetup, p: &[f64]) -> bool {
        let c = &mut s.common;
        let d: Vec<f64> = c.species.iter().map(|x| 2.0 * x.radius_m).collect();
        let wide = widen(&d, &c.mass_fractions, p[0]);
        if c.species.len() > 1 {
            c.mass_fractions = with_fines(&d, &c.mass_fractions, p[1].clamp(0.0, 1.0));
        }
        for (sp, d) in c.species.iter_mut().zip(wide) {
            sp.radius_m = 0.5 * d;
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_classes_widen_about_their_geometric_mean() {
        let (d, f) = ([0.003, 0.005], [0.6454, 0.3546]);
        // d_g = exp(0.6454 ln 3 + 0.3546 ln 5) mm = exp(1.2798) mm = 3.5957 mm (hand calculation).
        let g = (0.6454 * 3f64.ln() + 0.3546 * 5f64.ln()).exp() * 1e-3;
        assert!((g - 3.5957e-3).abs() < 1e-7);
        let w = widen(&d, &f, 2.0);
        assert!((w[0] - g * (3e-3 / g).powi(2)).abs() < 1e-15);
        assert!((widen(&d, &f, 1.0)[1] - d[1]).abs() < 1e-15);
        let m = with_fines(&d, &f, 0.8);
        assert!((m[0] - 0.8).abs() < 1e-15 && (m[1] - 0.2).abs() < 1e-12);
    }
}
