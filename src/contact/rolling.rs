//! Rolling resistance slot.

use glam::DVec3;
use serde::{Deserialize, Serialize};

/// The rolling-resistance model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RollingModel {
    /// None.
    None,
    /// Constant directional torque τ = −μr R* |F_n| ω̂_rel (Ai et al. 2011 model A;
    /// EDEM "rolling friction"; LIGGGHTS `rolling_friction cdt`).
    Cdt,
    /// Elastic–plastic spring: k_r = 2.25 k_n μr² R*², incremental spring torque
    /// capped at μr R* |F_n| (Ai et al. 2011 EPSD, LIGGGHTS `epsd2`: no rolling damper).
    Epsd2,
}

/// Parameters of the rolling slot.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Rolling {
    /// Model.
    pub model: RollingModel,
    /// Rolling friction coefficient μr [-].
    pub friction: f64,
}

impl Default for Rolling {
    fn default() -> Self {
        Self {
            model: RollingModel::None,
            friction: 0.0,
        }
    }
}

impl Rolling {
    /// Rolling torque on body i [N·m] for the relative angular velocity
    /// ω_rel = ω_i − ω_j, normal load |F_n|, normal stiffness k_n, radius R*.
    #[allow(clippy::too_many_arguments)]
    pub fn torque(
        &self,
        spring: &mut DVec3,
        omega_rel: DVec3,
        normal: DVec3,
        load: f64,
        k_n: f64,
        r_star: f64,
        dt: f64,
    ) -> DVec3 {
        let limit = self.friction * r_star * load.abs();
        // Only the rolling part (perpendicular to the normal) is resisted.
        let w = omega_rel - normal * omega_rel.dot(normal);
        match self.model {
            RollingModel::None => DVec3::ZERO,
            RollingModel::Cdt => {
                let l = w.length();
                if l > 0.0 { -limit * w / l } else { DVec3::ZERO }
            }
            RollingModel::Epsd2 => {
                let k_r = 2.25 * k_n * self.friction.powi(2) * r_star.powi(2);
                let projected = *spring - normal * spring.dot(normal);
                *spring = projected - k_r * w * dt;
                let m = spring.length();
                if m > limit && m > 0.0 {
                    *spring *= limit / m;
                }
                *spring
            }
        }
    }
}
