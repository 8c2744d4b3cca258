//! Bonded soil structure (compacted no-till soil): breakable parallel bonds
//! between the particles of the settled bed, the `bond` add-on of
//! `contact::bond` (Potyondy & Cundall 2004, Int. J. Rock Mech. Min. Sci.
//! 41:1329): F̄n = k̄n Ā (δ − δ₀), incremental F̄s with k̄s, Ā = π(λ̄ min(R₁, R₂))²,
//! broken for good once −F̄n/Ā ≥ σ̄c or |F̄s|/Ā ≥ τ̄c.
//!
//! The bonds form when the test starts loading the settled bed (compression: before
//! the platen moves; tillage: at the start of the pass), between pairs whose gap is
//! at most 2 % of the smallest diameter. Stiffness from the particle modulus as in
//! P&C 2004 (k̄n = Ē/(R_A + R_B), here Ē = E of the soil and R_A = R_B = the smallest
//! radius), k̄s = 0.4 k̄n (a stiffness ratio of 2.5, assumed), λ̄ = 0.5 (assumed).
//!
//! One parameter, the bond strength σ̄c = τ̄c [Pa] in [1e4, 3e5] (assumed range, from
//! bonds that break at the seating load to bonds that carry most of the sealed
//! compression's 60 kPa; the paper gives no value). Bonded soil compresses less:
//! lower axial strain.

use super::{BulkSetup, Effect, ParamSpec};
use crate::contact::ParallelBond;

/// The effect.
pub struct Bonds;

/// Registry instance.
pub static EFFECT: Bonds = Bonds;

impl Effect for Bonds {
    super::describe!(
        "bonds",
        "breakable parallel bonds between settled particles, strength σc = τc",
        "Potyondy & Cundall 2004 Int. J. Rock Mech. Min. Sci. 41:1329 (parallel bond)",
        Bulk
    );
    fn params(&self) -> Vec<ParamSpec> {
        vec![ParamSpec::new("strength_pa", 1e4, 3e5, "Pa").limited(Some(0.0), None)]
    }
    fn apply_bulk(&self, s: &mut BulkSetup, p: &[f64]) -> bool {
        let c = &mut s.common;
        let r_min = c
            .species
            .iter()
            .map(|sp| sp.radius_m)
            .fold(f64::INFINITY, f64::min);
        let e = c.species.first().map(|sp| sp.material.youngs_modulus_pa);
        let (Some(e), true) = (e, r_min.is_finite() && p[0] > 0.0) else {
            return false;
        };
        if c.particle_law.bond.is_some() {
            return false;
        }
        let kn = e / (2.0 * r_min);
        c.particle_law.bond = Some(ParallelBond {
            normal_stiffness_pa_m: kn,
            shear_stiffness_pa_m: 0.4 * kn,
            radius_multiplier: 0.5,
            tensile_strength_pa: p[0],
            shear_strength_pa: p[0],
            formation_gap_m: 0.02 * 2.0 * r_min,
        });
        true
    }
}
