//! Rate dependence of the contact plasticity: the plasticity ratio grows with the
//! loading speed of the test by the Johnson–Cook rate term (Johnson & Cook 1983,
//! Proc. 7th Int. Symp. Ballistics, 541),
//! λp(v) = λp0 · (1 + c · ln(max(v, v_ref)/v_ref)), clamped to [0.01, 0.95],
//! with v_ref = [`V_REF_M_S`] = 50 mm/s, the fastest of the quasi-static tests the
//! model was calibrated on (compression 32 mm/s, lift 50 mm/s), so the
//! calibration tests are unchanged and the tillage passes (3–4 m/s) are not.
//!
//! A protocol-level surrogate, stated as such: the native law has no
//! per-contact rate dependence (that needs a change to `src/contact/`), so the
//! speed is the test's characteristic speed ([`super::BulkSetup::speed_m_s`]:
//! tool, platen or cylinder speed), not the contact's impact speed. A tillage bed
//! settles with the quasi-static law; the pass runs with λp(tool speed).

use super::{BulkSetup, Effect, ParamSpec, eepa_mut};

/// Reference speed of the rate term [m/s].
pub const V_REF_M_S: f64 = 0.05;

/// The effect.
pub struct RateDependence;

/// Registry instance.
pub static EFFECT: RateDependence = RateDependence;

/// λp at speed `v` [m/s] with rate coefficient `c` (module formula).
pub fn lambda_p(lambda0: f64, c: f64, v: f64) -> f64 {
    (lambda0 * (1.0 + c * (v.max(V_REF_M_S) / V_REF_M_S).ln())).clamp(0.01, 0.95)
}

impl Effect for RateDependence {
    super::describe!(
        "rate_dependence",
        "plasticity ratio λp(v) = λp0(1 + c ln(v/v_ref)) above v_ref = 50 mm/s (test speed)",
        "Johnson & Cook 1983 (rate term); protocol-level surrogate, docs/gap.md",
        Bulk
    );
    fn params(&self) -> Vec<ParamSpec> {
        vec![ParamSpec::new("c", -0.1, 0.1, "1")]
    }
    fn apply_bulk(&self, s: &mut BulkSetup, p: &[f64]) -> bool {
        if s.speed_m_s <= V_REF_M_S || p[0] == 0.0 {
            return false;
        }
        let mut changed = false;
        for law in [&mut s.common.particle_law, &mut s.common.wall_law] {
            if let Some(e) = eepa_mut(law) {
                e.lambda_p = lambda_p(e.lambda_p, p[0], s.speed_m_s);
                changed = true;
            }
        }
        changed
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn johnson_cook_term_is_zero_below_the_reference_speed() {
        assert_eq!(super::lambda_p(0.543, 0.1, 0.032), 0.543);
        // 14 km/h = 3.8889 m/s: ln(3.8889/0.05) = 4.3539 (hand calculation).
        let v = 14.0 / 3.6;
        let want = 0.543 * (1.0 + 0.05 * 4.353_9);
        assert!((super::lambda_p(0.543, 0.05, v) - want).abs() < 1e-4);
        assert_eq!(super::lambda_p(0.9, 0.1, v), 0.95);
    }
}
