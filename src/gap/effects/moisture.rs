//! Moisture: capillary liquid bridges of water on both contact laws (particle–
//! particle and particle–wall), the `capillary` add-on of `contact::capillary`:
//! F = 2πRγ cos θ/(1 + 2.1S⁺ + 10S⁺²), S⁺ = (s/2)√(R/V), R = 2R* (Willett et al.
//! 2000, Langmuir 16:9396), acting from contact until the rupture distance
//! s_rup = (1 + θ/2)V^{1/3} (Lian, Thornton & Adams 1993), re-forming only at the
//! next contact. Water: γ = 0.072 N/m, θ = 0 (a wetting mineral surface).
//!
//! One parameter, the liquid volume of one bridge V [m³] in [0, 2e-11]: for the
//! paper's 3 and 5 mm particles V/R³ ≤ 0.006, the pendular regime (the closed
//! form's range). V = 0 is dry soil: not applicable. Wet soil settles looser (the
//! bridges hold open structures): lower solid fraction, higher angle of repose.

use super::{Effect, ParamSpec};
use crate::contact::{Capillary, ContactLaw};
use crate::contact::capillary::WATER_SURFACE_TENSION_N_M;

/// The effect.
pub struct Moisture;

/// Registry instance.
pub static EFFECT: Moisture = Moisture;

impl Effect for Moisture {
    super::describe!(
        "moisture",
        "capillary water bridges of volume V on every contact, rupture at (1 + θ/2)V^(1/3)",
        "Willett et al. 2000 Langmuir 16:9396; Lian, Thornton & Adams 1993 J. Colloid Interface Sci. 161:138",
        Bulk
    );
    fn params(&self) -> Vec<ParamSpec> {
        vec![ParamSpec::new("volume_m3", 0.0, 2e-11, "m3").limited(Some(0.0), None)]
    }
    fn apply_law(&self, law: &mut ContactLaw, p: &[f64]) -> bool {
        if p[0].is_nan() || p[0] <= 0.0 || law.capillary.is_some() {
            return false;
        }
        law.capillary = Some(Capillary {
            volume_m3: p[0],
            surface_tension_n_m: WATER_SURFACE_TENSION_N_M,
            contact_angle_rad: 0.0,
        });
        true
    }
}
