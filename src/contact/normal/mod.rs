//! Normal contact laws. Each returns the hysteretic (undamped) normal force and
//! the branch; damping and limits are separate slots.

pub mod eepa;
pub mod hertz;
pub mod linear;
pub mod luding;

use serde::{Deserialize, Serialize};

use super::mixing::PairParams;
use super::state::{Branch, NormalHistory};

pub use eepa::{Adhesion, ContactRadius, Eepa, EepaVariant};
pub use hertz::Hertz;
pub use linear::LinearSpring;
pub use luding::Luding;

/// Where a loading stiffness comes from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Stiffness {
    /// Derived from E* and R* by the law's rule.
    FromModulus,
    /// Given directly [N/mⁿ].
    Given(f64),
}

/// The normal law of a contact.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NormalLaw {
    /// Edinburgh Elasto-Plastic Adhesion (Thakur et al. 2014; Morrissey 2013).
    Eepa(Eepa),
    /// Hertz elastic sphere contact, f = (4/3)E*√R* δ^1.5.
    Hertz(Hertz),
    /// Luding (2008) linear hysteretic with constant k_c, YADE semantics.
    Luding(Luding),
    /// Linear elastic spring, f = k δ.
    Linear(LinearSpring),
}

/// What a normal law tells the other slots.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NormalResponse {
    /// Hysteretic normal force including the constant f0 [N], > 0 repulsive.
    pub force: f64,
    /// The constant pull-off force f0 included in `force` [N].
    pub f0: f64,
    /// Active branch.
    pub branch: Branch,
    /// Adhesive stiffness used in this evaluation [N/m^X] (0 if none).
    pub k_adh: f64,
    /// Adhesive exponent X (1 for laws without one).
    pub adhesion_exponent: f64,
    /// Tangent stiffness of the loading curve dF/dδ = n k1 δ^(n−1) [N/m].
    pub tangent_stiffness: f64,
}

/// Constants of a normal law for one pair, computed once per contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NormalConstants {
    /// Loading stiffness k1 [N/mⁿ].
    pub k1: f64,
    /// Unloading/reloading stiffness k2 [N/mⁿ].
    pub k2: f64,
    /// Loading exponent n.
    pub n: f64,
    /// δp/δmax on the virgin curve, λp^(1/n) (EEPA; 0 for the other laws).
    pub plastic_ratio: f64,
}

/// xⁿ with shortcuts for the exponents the laws use (1, 1.5, 1.75, 2, 0.5, 0);
/// `x·√x` for 1.5 differs from `powf` by at most an ulp or two and is several
/// times cheaper.
#[inline]
pub fn pow_n(x: f64, n: f64) -> f64 {
    if n == 1.5 {
        x * x.sqrt()
    } else if n == 1.0 {
        x
    } else if n == 0.5 {
        x.sqrt()
    } else if n == 1.75 {
        let s = x.sqrt();
        x * (s * s.sqrt())
    } else if n == 2.0 {
        x * x
    } else if n == 0.0 {
        1.0
    } else {
        powf_general(x, n)
    }
}

/// `x.powf(y)` behind a call LLVM cannot speculate. Inlined, `llvm.pow` counts as
/// cheap and speculatable: the optimiser evaluated it ahead of the shortcut tests
/// above on every contact and kept the shortcut's value (18 % of the EEPA
/// `bench compression` profile was libm `pow` whose results were thrown away).
#[cold]
#[inline(never)]
fn powf_general(x: f64, y: f64) -> f64 {
    x.powf(y)
}

/// x^(1/n), with the cube-root shortcut for n = 1.5.
#[inline]
pub fn pow_inv_n(x: f64, n: f64) -> f64 {
    if n == 1.5 {
        let c = x.cbrt();
        c * c
    } else if n == 1.0 {
        x
    } else {
        powf_general(x, 1.0 / n)
    }
}

impl NormalLaw {
    /// Per-pair constants (k1, k2, n).
    pub fn constants(&self, pair: &PairParams) -> NormalConstants {
        match self {
            NormalLaw::Eepa(e) => e.constants(pair),
            NormalLaw::Hertz(h) => h.constants(pair),
            NormalLaw::Luding(l) => l.constants(),
            NormalLaw::Linear(l) => l.constants(),
        }
    }

    /// Force for overlap `overlap` > 0 [m], updating the history.
    #[inline]
    pub fn respond(
        &self,
        k: &NormalConstants,
        pair: &PairParams,
        overlap: f64,
        hist: &mut NormalHistory,
    ) -> NormalResponse {
        let r = match self {
            NormalLaw::Eepa(e) => e.respond(k, pair, overlap, hist),
            NormalLaw::Hertz(h) => h.respond(k, overlap, hist),
            NormalLaw::Luding(l) => l.respond(k, pair, overlap, hist),
            NormalLaw::Linear(l) => l.respond(k, overlap, hist),
        };
        hist.prev_overlap = overlap;
        hist.evaluations += 1;
        r
    }

    /// Largest tangent stiffness dF/dδ reached up to overlap `max_overlap` [N/m]:
    /// the k2 branch for hysteretic laws (EDEM's EEPA estimator uses k2 for Δt).
    pub fn stiffest_tangent(&self, k: &NormalConstants, max_overlap: f64) -> f64 {
        k.n * k.k2.max(k.k1) * pow_n(max_overlap, k.n - 1.0)
    }

    /// Constant pull-off force f0 [N] (0 for laws without one).
    pub fn f0(&self) -> f64 {
        match self {
            NormalLaw::Eepa(e) => e.f0_n,
            _ => 0.0,
        }
    }
}
