//! Linear elastic spring, f = k δ (Cundall & Strack 1979).

use serde::{Deserialize, Serialize};

use super::{NormalConstants, NormalResponse};
use crate::contact::state::{Branch, NormalHistory};

/// Linear spring parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LinearSpring {
    /// Spring stiffness k [N/m].
    pub k: f64,
}

impl LinearSpring {
    /// k1 = k2 = k, n = 1.
    pub fn constants(&self) -> NormalConstants {
        NormalConstants {
            k1: self.k,
            k2: self.k,
            n: 1.0,
            plastic_ratio: 0.0,
        }
    }

    /// Elastic force.
    pub fn respond(&self, k: &NormalConstants, d: f64, h: &mut NormalHistory) -> NormalResponse {
        h.max_overlap = h.max_overlap.max(d);
        let branch = if d >= h.max_overlap {
            Branch::Loading
        } else {
            Branch::k2_branch(d, h.prev_overlap)
        };
        NormalResponse {
            force: k.k1 * d,
            f0: 0.0,
            branch,
            k_adh: 0.0,
            adhesion_exponent: 1.0,
            tangent_stiffness: k.k1,
        }
    }
}
