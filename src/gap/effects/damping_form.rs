//! Normal damping form: Tsuji-type γ = 2√(5/6)|β|√(S_n m*) → the linear
//! spring–dashpot form with the loading prefactor, γ = √(4m*k1/(1 + (π/ln e)²))
//! (Thakur et al. 2014 eqs. 6–7; LIGGGHTS `edinburgh` γn), same restitution e.
//! Exact as a case transform (`law.damping.normal`).

use super::{Effect, PairPost};
use crate::case::Case;
use crate::contact::{ContactLaw, DampingLaw};

/// The effect.
pub struct DampingForm;

/// Registry instance.
pub static EFFECT: DampingForm = DampingForm;

impl Effect for DampingForm {
    super::describe!(
        "damping_form",
        "normal damping γ = √(4m*k1/(1+(π/ln e)²)) (linear_k1, constant) instead of the model's form",
        "Thakur et al. 2014 eqs. 6–7; LIGGGHTS 3.8.0 edinburgh; Tsuji et al. 1992; docs/variants.md",
        Contact,
        order = 40
    );
    fn apply_pair(&self, case: &mut Case, _post: &mut PairPost, p: &[f64]) -> bool {
        self.apply_law(&mut case.law, p)
    }
    fn apply_law(&self, law: &mut ContactLaw, _p: &[f64]) -> bool {
        let d = &mut law.damping;
        if d.normal == DampingLaw::LinearK1 || d.normal == DampingLaw::Viscous || d.restitution >= 1.0 {
            return false;
        }
        d.normal = DampingLaw::LinearK1;
        true
    }
}
