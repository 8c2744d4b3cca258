//! What a calibration campaign runs: one test at one parameter point and seed.

use std::collections::BTreeMap;

/// Responses of one run, by name (SI, or the unit named in the response).
pub type Responses = BTreeMap<String, f64>;

/// A simulator: test name × parameters (field path → natural value) × seed → responses.
pub trait Simulator: Sync {
    /// Human-readable name for reports.
    fn name(&self) -> String;
    /// Runs `test` with the parameter overrides and seed.
    fn run(&self, test: &str, params: &[(String, f64)], seed: u64) -> Result<Responses, String>;
}

/// SplitMix64 (Steele, Lea & Flood 2014): a small seeded generator.
pub fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A standard normal deviate by Box–Muller from two SplitMix64 draws.
pub fn normal(state: &mut u64) -> f64 {
    let u1 = ((splitmix64(state) >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
    let u2 = ((splitmix64(state) >> 11) as f64) / (1u64 << 53) as f64;
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

/// An analytic stand-in whose truth is known: the paper's fitted response
/// surfaces (Eq. 2, coded with Δγ = 12 + 4x1 J/m², λp = 0.45 + 0.125x2), with
/// Gaussian noise of a given standard deviation. Other parameters have no effect.
/// It tests the workflow (screening must keep Δγ and λp, the optimum must land on
/// Eq. 2's exact solutions), not the physics.
#[derive(Debug, Clone)]
pub struct SurrogateSimulator {
    /// Noise standard deviation of each response (same unit as the response).
    pub noise: f64,
}

impl SurrogateSimulator {
    fn coded(params: &[(String, f64)]) -> Result<(f64, f64), String> {
        let get = |p: &str| {
            params
                .iter()
                .find(|(k, _)| k == p)
                .map(|(_, v)| *v)
                .ok_or_else(|| format!("surrogate needs parameter {p}"))
        };
        Ok((
            (get("law.normal.surface_energy_j_m2")? - 12.0) / 4.0,
            (get("law.normal.lambda_p")? - 0.45) / 0.125,
        ))
    }
}

impl Simulator for SurrogateSimulator {
    fn name(&self) -> String {
        format!("surrogate (paper Eq. 2 + N(0, {}²))", self.noise)
    }

    fn run(&self, test: &str, params: &[(String, f64)], seed: u64) -> Result<Responses, String> {
        let (x1, x2) = Self::coded(params)?;
        let mut state = params
            .iter()
            .fold(seed, |h, (_, v)| splitmix64(&mut (h ^ v.to_bits())));
        let e = self.noise * normal(&mut state);
        let mut r = Responses::new();
        match test {
            // Eq. 2 of the paper, printed coefficients.
            "repose" => r.insert(
                "angle_of_repose_deg".into(),
                20.52 - 4.41 * x1 + 1.09 * x2 + 5.15 * x1 * x1 + 7.28 * x2 * x2 + e,
            ),
            "compression" => r.insert(
                "axial_strain_pct".into(),
                22.53 - 2.92 * x1 + 4.06 * x2 + 5.69 * x1 * x2 + 4.24 * x1 * x1 - 3.05 * x2 * x2
                    + e,
            ),
            other => return Err(format!("surrogate has no test \"{other}\"")),
        };
        Ok(r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_deviates_have_unit_variance() {
        let mut s = 7u64;
        let v: Vec<f64> = (0..20000).map(|_| normal(&mut s)).collect();
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (v.len() - 1) as f64;
        assert!(
            mean.abs() < 0.03 && (var - 1.0).abs() < 0.04,
            "{mean} {var}"
        );
    }

    #[test]
    fn surrogate_reproduces_eq2_at_the_centre() {
        let s = SurrogateSimulator { noise: 0.0 };
        let p = vec![
            ("law.normal.surface_energy_j_m2".to_string(), 12.0),
            ("law.normal.lambda_p".to_string(), 0.45),
        ];
        assert_eq!(
            s.run("repose", &p, 1).unwrap()["angle_of_repose_deg"],
            20.52
        );
        assert_eq!(
            s.run("compression", &p, 1).unwrap()["axial_strain_pct"],
            22.53
        );
    }
}
