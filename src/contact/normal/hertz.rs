//! Hertz elastic contact: f = k1 δ^1.5 with k1 = (4/3)E*√R* (Hertz 1882;
//! YADE `Law2_ScGeom_MindlinPhys_Mindlin` kno; LIGGGHTS `hertz`).

use serde::{Deserialize, Serialize};

use super::{NormalConstants, NormalResponse, Stiffness};
use crate::contact::mixing::PairParams;
use crate::contact::state::{Branch, NormalHistory};

/// Hertz parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Hertz {
    /// k1 [N/m^1.5], normally from E* and R*.
    pub k1: Stiffness,
}

impl Hertz {
    /// k1 = (4/3)E*√R*; k2 = k1 (elastic); n = 1.5.
    pub fn constants(&self, pair: &PairParams) -> NormalConstants {
        let k1 = match self.k1 {
            Stiffness::Given(k) => k,
            Stiffness::FromModulus => 4.0 / 3.0 * pair.e_star * pair.r_star.sqrt(),
        };
        NormalConstants {
            k1,
            k2: k1,
            n: 1.5,
            plastic_ratio: 0.0,
        }
    }

    /// Elastic force; the branch only records the direction of motion.
    #[inline]
    pub fn respond(&self, k: &NormalConstants, d: f64, h: &mut NormalHistory) -> NormalResponse {
        h.max_overlap = h.max_overlap.max(d);
        let branch = if d >= h.max_overlap {
            Branch::Loading
        } else {
            Branch::k2_branch(d, h.prev_overlap)
        };
        // δ^1.5 = δ·√δ (one sqrt, shared with the tangent stiffness).
        let sd = d.sqrt();
        NormalResponse {
            force: k.k1 * (d * sd),
            f0: 0.0,
            branch,
            k_adh: 0.0,
            adhesion_exponent: 1.0,
            // S_n = 1.5 k1 √δ = 2E*√(R*δ) (Tsuji et al. 1992).
            tangent_stiffness: 1.5 * k.k1 * sd,
        }
    }
}
