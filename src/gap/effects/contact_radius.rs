//! Contact radius at the plastic overlap: Hertz a = √(R*δp) → geometric
//! (intersection circle of the undeformed spheres; plane: a² = 2Rδp − δp²).
//! The `liggghts` variant always uses the geometric radius (docs/variants.md);
//! this switch is exact as a case transform (the `thakur` variant has both).

use super::{Effect, PairPost};
use crate::case::Case;
use crate::contact::ContactLaw;
use crate::contact::normal::{ContactRadius, EepaVariant};

/// The effect.
pub struct ContactRadiusGeometric;

/// Registry instance.
pub static EFFECT: ContactRadiusGeometric = ContactRadiusGeometric;

impl Effect for ContactRadiusGeometric {
    super::describe!(
        "contact_radius",
        "contact radius in f_min = (3/2)πΔγa: Hertz √(R*δp) → geometric intersection circle",
        "Morrissey 2013 (f_min = 1.5πΔγa); LIGGGHTS 3.8.0 normal_model_edinburgh.h (geometric a); docs/variants.md",
        Contact,
        order = 10
    );
    fn apply_pair(&self, case: &mut Case, _post: &mut PairPost, p: &[f64]) -> bool {
        self.apply_law(&mut case.law, p)
    }
    fn apply_law(&self, law: &mut ContactLaw, _p: &[f64]) -> bool {
        match super::eepa_mut(law) {
            Some(e) if e.variant == EepaVariant::Thakur && e.contact_radius == ContactRadius::Hertz => {
                e.contact_radius = ContactRadius::Geometric;
                true
            }
            _ => false,
        }
    }
}
