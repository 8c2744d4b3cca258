//! Coarse-graining scale: particle radii × K with the contact parameters scaled
//! so that the bulk stress–strain response is kept (Thakur, Ooi & Ahmadian 2016,
//! Powder Technol. 293:130, the rules of `tillage::coarse`). As an unmodelled
//! effect it is the particle-size artefact a coarse-grained model carries: the
//! rules keep stresses but not the ratio of particle size to apparatus size. The
//! factor multiplies the protocol's own (a tillage configuration's
//! `coarse_graining`); K = 1 is the model.

use super::{BulkSetup, Effect, ParamSpec};

/// The effect.
pub struct CoarseGraining;

/// Registry instance.
pub static EFFECT: CoarseGraining = CoarseGraining;

impl Effect for CoarseGraining {
    super::describe!(
        "coarse_graining",
        "particle radii × K with Thakur 2016 parameter scaling (forces ∝ K², stresses kept)",
        "Thakur, Ooi & Ahmadian 2016 Powder Technol. 293:130; src/tillage/coarse.rs",
        Bulk,
        order = 95
    );
    fn params(&self) -> Vec<ParamSpec> {
        vec![ParamSpec::new("k", 1.0, 2.0, "1").limited(Some(1.0), None)]
    }
    fn apply_bulk(&self, s: &mut BulkSetup, p: &[f64]) -> bool {
        if p[0] <= 1.0 {
            return false;
        }
        s.coarse_graining *= p[0];
        true
    }
}
