//! Handling of the constant pull-off force f0. Thakur/Morrissey put f0 inside
//! k_adh (the total pull-off is −f_min); LIGGGHTS adds f0 after the branch choice
//! and ignores it in k_adh (pull-off f0 − f_min; docs/variants.md).
//!
//! The law has no per-option switch, so this is a documented transform at the
//! case level: run the case with f0 = 0 and add f0 wherever the surfaces overlap
//! (`PairPost::force_offset_n`). With f0 = 0 the two variants' δ_min and k_adh
//! coincide, δ_min = (δpⁿ − f_min/k2)^(1/n), k_adh = f_min/δ_min^X, so the result
//! is the LIGGGHTS handling exactly. `limit_force` is switched off because with
//! f0 ≠ 0 it never clips (LIGGGHTS clips only when k_adh = 0 and f0 = 0).

use super::{Effect, PairPost};
use crate::case::Case;
use crate::contact::normal::EepaVariant;

/// The effect.
pub struct F0Additive;

/// Registry instance.
pub static EFFECT: F0Additive = F0Additive;

impl Effect for F0Additive {
    super::describe!(
        "f0_additive",
        "f0 added after the branch choice, ignored in k_adh (pull-off f0 − f_min) instead of inside k_adh",
        "Thakur et al. 2014 eqs. 1–3 vs LIGGGHTS 3.8.0 normal_model_edinburgh.h; docs/variants.md (f0 row)",
        Contact,
        order = 30
    );
    fn apply_pair(&self, case: &mut Case, post: &mut PairPost, _p: &[f64]) -> bool {
        match super::eepa_mut(&mut case.law) {
            Some(e) if e.variant == EepaVariant::Thakur && e.f0_n != 0.0 => {
                post.force_offset_n += e.f0_n;
                e.f0_n = 0.0;
                case.law.damping.limit_force = false;
                true
            }
            _ => false,
        }
    }
}
