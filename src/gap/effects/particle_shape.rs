//! Particle shape: every sphere of the soil becomes a rigid two-sphere clump
//! (a dimer, `bulk::clump::Dimer`) of the same volume and mass, with
//! length/width = α. Elongated grains interlock and resist rolling, so a bed of
//! dimers packs and shears differently from spheres (multi-sphere particles:
//! Favier et al. 1999, Eng. Comput. 16:467; shape in DEM calibration: Coetzee
//! 2017, Powder Technol. 310:104). Bulk only; native solver only (the
//! engine decks refuse clumps).
//!
//! One parameter, α ∈ [1.2, 2] (from a slightly elongated grain to two touching
//! spheres; the seed paper models spheres, α = 1).

use super::{BulkSetup, Effect, ParamSpec};
use crate::bulk::clump::Dimer;

/// The effect.
pub struct ParticleShape;

/// Registry instance.
pub static EFFECT: ParticleShape = ParticleShape;

impl Effect for ParticleShape {
    super::describe!(
        "particle_shape",
        "two-sphere rigid clumps of aspect ratio α, same volume and mass as the spheres",
        "Favier et al. 1999 Eng. Comput. 16:467 (multi-sphere); Coetzee 2017 Powder Technol. 310:104",
        Bulk
    );
    fn params(&self) -> Vec<ParamSpec> {
        vec![ParamSpec::new("aspect_ratio", 1.2, 2.0, "1").limited(Some(1.0), None)]
    }
    fn apply_bulk(&self, s: &mut BulkSetup, p: &[f64]) -> bool {
        let a = p[0].min(2.0);
        if s.common.shape.is_some() || a <= 1.0 {
            return false;
        }
        s.common.shape = Some(Dimer { aspect_ratio: a });
        true
    }
}
