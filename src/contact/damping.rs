//! Viscous damping slot, normal and tangential chosen separately.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// A damping law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DampingLaw {
    /// No damping.
    None,
    /// γ = √(4 m* k1 / (1 + (π/ln e)²)), constant: the linear spring–dashpot
    /// formula with the loading prefactor k1 (Thakur et al. 2014 eqs. 6–7;
    /// LIGGGHTS `edinburgh` γn, also for n = 1.5, where it is independent of δ).
    LinearK1,
    /// γ = 2√(5/6)·|β|·√(S m*), β = ln e/√(ln²e + π²), S the tangent stiffness at the
    /// current overlap (Tsuji et al. 1992 form, as LIGGGHTS/EDEM `hertz`).
    HertzTsuji,
    /// A constant coefficient c [N·s/m] (YADE Luding `G0`).
    Viscous,
}

/// Parameters of the damping slot.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Damping {
    /// Normal damping law.
    pub normal: DampingLaw,
    /// Tangential damping law (applied while sticking).
    pub tangential: DampingLaw,
    /// Coefficient of restitution e ∈ (0, 1] used by `linear_k1` and `hertz_tsuji`.
    pub restitution: f64,
    /// Constant coefficient [N·s/m] used by `viscous`.
    pub coefficient_ns_m: f64,
    /// Clip a negative total normal force to 0 when the law has no adhesion in this
    /// evaluation (k_adh = 0 and f0 = 0): LIGGGHTS `limitForce on`, YADE Mindlin's clamp.
    pub limit_force: bool,
}

impl Default for Damping {
    fn default() -> Self {
        Self {
            normal: DampingLaw::None,
            tangential: DampingLaw::None,
            restitution: 1.0,
            coefficient_ns_m: 0.0,
            limit_force: true,
        }
    }
}

/// β = ln e / √(ln²e + π²) (≤ 0), the Tsuji/EDEM damping ratio.
pub fn beta(restitution: f64) -> f64 {
    let l = restitution.ln();
    l / (l * l + PI * PI).sqrt()
}

/// A damping law reduced to one pair: γ(s) = `constant` when `factor` is 0,
/// else `factor`·√(s·m*). Computed once per pair, so that neither ln e nor the
/// square roots of the constants are evaluated per contact.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DampingConstants {
    /// γ [N·s/m] of the laws that do not depend on the stiffness.
    pub constant: f64,
    /// Prefactor of √(s·m*) (HertzTsuji: 2√(5/6)|β|), 0 otherwise.
    pub factor: f64,
    /// m* [kg].
    pub m_star: f64,
}

impl DampingConstants {
    /// γ [N·s/m] at tangent stiffness `s`.
    #[inline]
    pub fn coefficient(&self, s: f64) -> f64 {
        if self.factor == 0.0 {
            self.constant
        } else {
            self.factor * (s * self.m_star).sqrt()
        }
    }
}

impl DampingLaw {
    /// The per-pair constants of this law for reduced mass m* and loading prefactor k1.
    pub fn constants(self, d: &Damping, m_star: f64, k1: f64) -> DampingConstants {
        let mut c = DampingConstants {
            m_star,
            ..Default::default()
        };
        if matches!(self, DampingLaw::LinearK1 | DampingLaw::HertzTsuji) && d.restitution >= 1.0 {
            return c;
        }
        match self {
            DampingLaw::None => {}
            DampingLaw::LinearK1 => {
                let r = PI / d.restitution.ln();
                c.constant = (4.0 * m_star * k1 / (1.0 + r * r)).sqrt();
            }
            DampingLaw::HertzTsuji => {
                c.factor = 2.0 * (5.0f64 / 6.0).sqrt() * beta(d.restitution).abs();
            }
            DampingLaw::Viscous => c.constant = d.coefficient_ns_m,
        }
        c
    }

    /// Damping coefficient γ [N·s/m] for reduced mass m*, loading prefactor k1 and
    /// tangent stiffness `s` at the current overlap. e = 1 gives exactly 0
    /// (LIGGGHTS: ln 1 = 0).
    pub fn coefficient(self, d: &Damping, m_star: f64, k1: f64, s: f64) -> f64 {
        self.constants(d, m_star, k1).coefficient(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_k1_gives_critical_damping_ratio_of_a_linear_oscillator() {
        // For a linear spring k, γ/(2√(mk)) = −ln e/√(π² + ln² e) (textbook result).
        let d = Damping {
            restitution: 0.5,
            ..Default::default()
        };
        let g = DampingLaw::LinearK1.coefficient(&d, 2.0, 800.0, 0.0);
        let zeta = g / (2.0 * (2.0f64 * 800.0).sqrt());
        let l = 0.5f64.ln();
        assert!((zeta - (-l / (PI * PI + l * l).sqrt())).abs() < 1e-14);
    }

    #[test]
    fn unit_restitution_switches_damping_off() {
        let d = Damping::default();
        assert_eq!(DampingLaw::LinearK1.coefficient(&d, 1.0, 1.0, 1.0), 0.0);
        assert_eq!(DampingLaw::HertzTsuji.coefficient(&d, 1.0, 1.0, 1.0), 0.0);
    }
}
