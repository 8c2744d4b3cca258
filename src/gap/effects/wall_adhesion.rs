//! Wall adhesion: the surface energy acting at a wall is a fraction w of the
//! particle–particle Δγ. LIGGGHTS 3.8.0 sets the wall radius to 0, so a = 0 and
//! there is no Δγ adhesion at walls (literature note §1.9, defect 1): w = 0.
//! Exact as a case transform: Δγ_wall = w·Δγ on particle–wall cases. In a bulk
//! test the particle–wall law gets Δγ_wall = w·Δγ_particle (`apply_bulk`), except
//! with the liggghts variant, which has no Δγ adhesion at walls at all.

use super::{BulkSetup, Effect, PairPost, ParamSpec};
use crate::case::Case;
use crate::contact::Body;
use crate::contact::normal::{Adhesion, EepaVariant};

/// The effect.
pub struct WallAdhesion;

/// Registry instance.
pub static EFFECT: WallAdhesion = WallAdhesion;

impl Effect for WallAdhesion {
    super::describe!(
        "wall_adhesion",
        "surface energy at walls Δγ_wall = w·Δγ (LIGGGHTS: w = 0, no EEPA wall adhesion)",
        "literature note §1.9 defect 1 and §3.5 (wall friction/boundary adhesion); LIGGGHTS 3.8.0 normal_model_edinburgh.h",
        Contact
    );
    fn params(&self) -> Vec<ParamSpec> {
        vec![ParamSpec::new("fraction", 0.0, 1.0, "1").limited(Some(0.0), Some(1.0))]
    }
    fn order(&self) -> u32 {
        20
    }
    fn apply_pair(&self, case: &mut Case, _post: &mut PairPost, p: &[f64]) -> bool {
        if !matches!(case.body_j, Body::Wall { .. }) {
            return false;
        }
        match super::eepa_mut(&mut case.law) {
            Some(e) => match e.adhesion {
                Adhesion::SurfaceEnergy(g) if g > 0.0 => {
                    e.adhesion = Adhesion::SurfaceEnergy(g * p[0].clamp(0.0, 1.0));
                    true
                }
                _ => false,
            },
            None => false,
        }
    }
    fn apply_bulk(&self, s: &mut BulkSetup, p: &[f64]) -> bool {
        let g = match super::eepa_mut(&mut s.common.particle_law) {
            Some(e) => match e.adhesion {
                Adhesion::SurfaceEnergy(g) if g > 0.0 => g,
                _ => return false,
            },
            None => return false,
        };
        // The liggghts variant has no Δγ adhesion at walls whatever Δγ_wall (wall
        // radius 0, docs/variants.md): there the effect cannot act.
        match super::eepa_mut(&mut s.common.wall_law) {
            Some(e)
                if e.variant != EepaVariant::Liggghts
                    && matches!(e.adhesion, Adhesion::SurfaceEnergy(_)) =>
            {
                e.adhesion = Adhesion::SurfaceEnergy(g * p[0].clamp(0.0, 1.0));
                true
            }
            _ => false,
        }
    }
}
