//! Tangential slot: a spring with history and a Coulomb cap.
//!
//! The spring is incremental, F_t ← R·F_t − k_t Δs (YADE Mindlin; Δs = v_t Δt),
//! rotated into the current tangent plane each step. LIGGGHTS stores the total
//! displacement instead; the two agree while k_t is constant and differ in the
//! path-dependence of a varying k_t (Mindlin's no-slip stiffness).

use glam::DVec3;
use serde::{Deserialize, Serialize};

/// The tangential law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TangentialModel {
    /// No tangential force.
    None,
    /// Mindlin no-slip stiffness k_t = 8G*√(R*δ) (Mindlin 1949; LIGGGHTS
    /// `edinburgh` for n ≠ 1; YADE 2023.02a `ks`).
    Mindlin,
    /// k_t = K_tm · n k1 δ^(n−1): the tangential stiffness factor times the normal
    /// loading tangent stiffness (EDEM's "tangential stiffness multiplier"; for n = 1
    /// K_tm = 2/7 gives Thakur 2014's k_t = (2/7)k1).
    Linear,
}

/// How the spring remembers the tangential motion.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TangentialSpring {
    /// The force is the history: F_t ← R·F_t − k_t v_t Δt, rotated with its
    /// magnitude kept (YADE `Law2_ScGeom_MindlinPhys_Mindlin`, incremental).
    #[default]
    Incremental,
    /// The displacement is the history: s ← P(s + v_t Δt) (projection onto the
    /// tangent plane, magnitude not kept), F_t = −k_t s with the current k_t, so a
    /// varying k_t rescales the whole force (LIGGGHTS 3.8 `tangential history`,
    /// `tangential_model_history.h`).
    TotalDisplacement,
}

/// What bounds the tangential force.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FrictionLimit {
    /// μ·|F_n| with the total normal force, damping and adhesion included (LIGGGHTS, YADE).
    TotalNormal,
    /// μ·|f_hys + k_adh δ^X − f0| (Thakur et al. 2014 eq. 13): adhesion adds to the load.
    Thakur,
}

/// Parameters of the tangential slot.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Tangential {
    /// Model.
    pub model: TangentialModel,
    /// Static friction coefficient μs.
    pub friction: f64,
    /// Tangential stiffness factor K_tm (linear model).
    pub stiffness_factor: f64,
    /// Coulomb limit policy.
    pub friction_limit: FrictionLimit,
    /// Spring history (incremental force or total displacement).
    #[serde(default)]
    pub spring: TangentialSpring,
}

impl Default for Tangential {
    fn default() -> Self {
        Self {
            model: TangentialModel::None,
            friction: 0.0,
            stiffness_factor: 0.0,
            friction_limit: FrictionLimit::TotalNormal,
            spring: TangentialSpring::Incremental,
        }
    }
}

impl Tangential {
    /// The pair's part of Mindlin's k_t = 8G*√(R*δ) = (8G*√R*)·√δ [N/m^1.5], for
    /// shear modulus G* and radius R*: computed once per pair, so that a contact
    /// takes one root, √δ, which the Hertz and EEPA normal laws take too.
    pub fn mindlin_prefactor(g_star: f64, r_star: f64) -> f64 {
        8.0 * g_star * r_star.sqrt()
    }

    /// Tangential stiffness [N/m] at overlap δ, given the pair's
    /// [`Self::mindlin_prefactor`] and the normal loading tangent stiffness `s_n`.
    #[inline]
    pub fn stiffness(&self, mindlin_prefactor: f64, overlap: f64, s_n: f64) -> f64 {
        match self.model {
            TangentialModel::None => 0.0,
            TangentialModel::Mindlin => mindlin_prefactor * overlap.sqrt(),
            TangentialModel::Linear => self.stiffness_factor * s_n,
        }
    }

    /// Advances the spring force: rotate the old force into the plane normal to
    /// `normal`, add −k_t v_t Δt, then cap at `limit` (Coulomb, sliding keeps the
    /// direction). Returns (spring force, sliding?).
    #[inline]
    pub fn update_spring(
        &self,
        spring: &mut DVec3,
        normal: DVec3,
        v_t: DVec3,
        k_t: f64,
        dt: f64,
        limit: f64,
    ) -> bool {
        let magnitude2 = spring.length_squared();
        let projected = *spring - normal * spring.dot(normal);
        let plen2 = projected.length_squared();
        // Keep the magnitude through the rotation (YADE `rotate`, LIGGGHTS shear
        // rotation): scale by |F|/|F_proj| = √(|F|²/|F_proj|²), one root.
        *spring = if plen2 > 0.0 {
            projected * (magnitude2 / plen2).sqrt()
        } else {
            DVec3::ZERO
        };
        *spring -= k_t * v_t * dt;
        let f2 = spring.length_squared();
        if f2 > limit * limit {
            *spring *= limit / f2.sqrt();
            true
        } else {
            false
        }
    }

    /// Advances a total-displacement spring (LIGGGHTS `tangential history`): add
    /// v_t Δt to `displacement`, project it onto the plane normal to `normal`, take
    /// F_t = −k_t s; above `limit` the force is scaled to the limit and the
    /// displacement follows (s = −F_t/k_t). Returns (spring force, sliding?).
    #[inline]
    pub fn update_displacement(
        displacement: &mut DVec3,
        normal: DVec3,
        v_t: DVec3,
        k_t: f64,
        dt: f64,
        limit: f64,
    ) -> (DVec3, bool) {
        let s = *displacement + v_t * dt;
        *displacement = s - normal * s.dot(normal);
        let force = -k_t * *displacement;
        let f2 = force.length_squared();
        if f2 > limit * limit {
            // s = −F_t/k_t with F_t scaled to the limit is s scaled by the same ratio.
            let ratio = limit / f2.sqrt();
            *displacement *= ratio;
            (force * ratio, true)
        } else {
            (force, false)
        }
    }
}
