//! The contact law, assembled from slots (normal, damping, tangential, rolling),
//! after LIGGGHTS' granular pair style. [`evaluate`] is the only force law of the
//! crate: the two-particle drivers and the bulk solver both call it.

pub mod damping;
pub mod mixing;
pub mod normal;
pub mod rolling;
pub mod state;
pub mod tangential;

use glam::DVec3;
use serde::{Deserialize, Serialize};

pub use damping::{Damping, DampingLaw};
pub use mixing::{Body, Material, PairParams};
pub use normal::{NormalConstants, NormalLaw, NormalResponse};
pub use rolling::{Rolling, RollingInput, RollingModel};
pub use state::{Branch, ContactState, NormalHistory};
pub use tangential::{FrictionLimit, Tangential, TangentialModel};

/// A complete contact law.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContactLaw {
    /// Normal slot (EEPA adhesion lives here: it shares the plastic history).
    pub normal: NormalLaw,
    /// Damping slot.
    pub damping: Damping,
    /// Tangential slot.
    pub tangential: Tangential,
    /// Rolling slot.
    pub rolling: Rolling,
}

/// Relative motion at a contact, from body i's point of view.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Kinematics {
    /// Overlap δ [m] (> 0 in contact).
    pub overlap: f64,
    /// dδ/dt [m/s] (> 0 approaching).
    pub overlap_rate: f64,
    /// Unit normal from i to j.
    pub normal: DVec3,
    /// Tangential relative velocity of i with respect to j at the contact point [m/s].
    pub tangential_velocity: DVec3,
    /// ω_i − ω_j [rad/s].
    pub relative_angular_velocity: DVec3,
}

/// Forces of one contact evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ContactForce {
    /// Total normal force [N], > 0 repulsive (after damping and `limit_force`).
    pub normal: f64,
    /// Hysteretic part, f0 included [N].
    pub hysteretic: f64,
    /// Normal damping part [N].
    pub damping: f64,
    /// Tangential force on body i [N].
    pub tangential: DVec3,
    /// Rolling torque on body i [N·m].
    pub rolling_torque: DVec3,
    /// Active branch.
    pub branch: Option<Branch>,
    /// Whether the tangential spring slid.
    pub sliding: bool,
}

/// Constants of one pair under one law, computed when the contact is created.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LawConstants {
    /// Pair mixing result.
    pub pair: PairParams,
    /// Normal-law constants.
    pub normal: NormalConstants,
}

impl ContactLaw {
    /// Mixes the pair and derives the law constants.
    pub fn constants(&self, pair: PairParams) -> LawConstants {
        LawConstants { pair, normal: self.normal.constants(&pair) }
    }
}

/// Normal load for the Coulomb limit, by policy.
fn friction_load(policy: FrictionLimit, total: f64, r: &NormalResponse, overlap: f64) -> f64 {
    match policy {
        FrictionLimit::TotalNormal => total.abs(),
        FrictionLimit::Thakur => {
            (r.force - r.f0 + r.k_adh * overlap.powf(r.adhesion_exponent)).abs()
        }
    }
}

/// Evaluates the contact law. Pure apart from the contact `state`; no I/O.
/// When `overlap ≤ 0` the surfaces are apart: the history is reset and no force acts.
pub fn evaluate(law: &ContactLaw, k: &LawConstants, kin: &Kinematics, state: &mut ContactState, dt: f64) -> ContactForce {
    if kin.overlap <= 0.0 {
        state.reset();
        return ContactForce { branch: Some(Branch::Separated), ..Default::default() };
    }
    let r = law.normal.respond(&k.normal, &k.pair, kin.overlap, &mut state.normal);
    let d = &law.damping;
    let gamma_n = d.normal.coefficient(d, k.pair.m_star, k.normal.k1, r.tangent_stiffness);
    let damping = gamma_n * kin.overlap_rate;
    let mut normal = r.force + damping;
    if d.limit_force && normal < 0.0 && r.k_adh == 0.0 && r.f0 == 0.0 {
        normal = 0.0;
    }
    let t = &law.tangential;
    let mut tangential = DVec3::ZERO;
    let mut sliding = false;
    if t.model != TangentialModel::None {
        let k_t = t.stiffness(k.pair.g_star, k.pair.r_star, kin.overlap, r.tangent_stiffness);
        let limit = t.friction * friction_load(t.friction_limit, normal, &r, kin.overlap);
        sliding = t.update_spring(&mut state.shear_force, kin.normal, kin.tangential_velocity, k_t, dt, limit);
        tangential = state.shear_force;
        if !sliding {
            let gamma_t = d.tangential.coefficient(d, k.pair.m_star, k.normal.k1, k_t);
            tangential -= gamma_t * kin.tangential_velocity;
            if tangential.length() > limit {
                tangential *= limit / tangential.length();
            }
        }
    }
    let rolling_torque = if law.rolling.model == RollingModel::None {
        DVec3::ZERO
    } else {
        let k_t = t.stiffness(k.pair.g_star, k.pair.r_star, kin.overlap, r.tangent_stiffness);
        let input = RollingInput {
            omega_rel: kin.relative_angular_velocity,
            normal: kin.normal,
            elastic_load: r.force,
            total_load: normal,
            k_t,
            r_star: k.pair.r_star,
        };
        law.rolling.torque(&mut state.rolling_torque, &input, dt)
    };
    ContactForce { normal, hysteretic: r.force, damping, tangential, rolling_torque, branch: Some(r.branch), sliding }
}
