//! Pull-off cap: LIGGGHTS caps f_min at ½k2δpⁿ with δ_min = δp/2
//! (docs/variants.md; literature note §1.9 defect 3); Thakur has no cap.
//!
//! The law has no per-option switch for the cap, so this is a documented
//! transform at the case level: switch the law to the `liggghts` variant, which
//! carries the cap, with k1 pinned to the model's value. That isolates the cap
//! exactly when every other variant choice already agrees: geometric radius,
//! f0 = 0, surface-energy adhesion, and a sphere–sphere contact or Δγ = 0 (the
//! wall radius quirk). Otherwise the effect reports "not applicable". It runs last
//! (`order` 90), after `contact_radius`, `wall_adhesion` and `f0_additive` have
//! brought those choices into line. One further difference comes along: the
//! radius after a reload from the adhesive branch (docs/variants.md), which our
//! load–unload paths do not exercise. The smallest change to `eepa.rs` that would
//! make this a true switch is proposed in docs/gap.md.

use super::{Effect, PairPost};
use crate::case::Case;
use crate::contact::Body;
use crate::contact::normal::{Adhesion, ContactRadius, EepaVariant, Stiffness};

/// The effect.
pub struct PullOffCap;

/// Registry instance.
pub static EFFECT: PullOffCap = PullOffCap;

impl Effect for PullOffCap {
    super::describe!(
        "pull_off_cap",
        "pull-off magnitude capped at ½k2δpⁿ with δ_min = δp/2",
        "LIGGGHTS 3.8.0 normal_model_edinburgh.h; literature note §1.9 defect 3; docs/variants.md",
        Contact,
        order = 90
    );
    fn apply_pair(&self, case: &mut Case, _post: &mut PairPost, _p: &[f64]) -> bool {
        let pair = case.pair();
        let k1 = case.law.normal.constants(&pair).k1;
        let wall = matches!(case.body_j, Body::Wall { .. });
        match super::eepa_mut(&mut case.law) {
            Some(e)
                if e.variant == EepaVariant::Thakur
                    && e.contact_radius == ContactRadius::Geometric
                    && e.f0_n == 0.0 =>
            {
                match e.adhesion {
                    Adhesion::SurfaceEnergy(g) if g > 0.0 && !wall => {
                        e.variant = EepaVariant::Liggghts;
                        e.k1 = Stiffness::Given(k1);
                        true
                    }
                    _ => false,
                }
            }
            _ => false,
        }
    }
}
