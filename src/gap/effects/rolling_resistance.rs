//! Rolling resistance none → CDT, τ = −μr R*|F_n| ω̂ (Ai et al. 2011 model A),
//! the shape surrogate of Wensrich & Katterfeld 2012 (literature note §3.5).
//! A bulk effect: a two-particle normal path has no rolling, so the pair hook
//! does not apply; the bulk simulator calls [`Effect::apply_law`] on the
//! particle–particle and the particle–wall law (a law that already has rolling
//! resistance is left alone: "not applicable").

use super::{Effect, ParamSpec};
use crate::contact::{ContactLaw, RollingModel};

/// The effect.
pub struct RollingResistance;

/// Registry instance.
pub static EFFECT: RollingResistance = RollingResistance;

impl Effect for RollingResistance {
    super::describe!(
        "rolling_resistance",
        "rolling friction none → CDT with coefficient μr",
        "Ai et al. 2011 Powder Technol. 206:269; Wensrich & Katterfeld 2012 Powder Technol. 217:409",
        Bulk
    );
    fn params(&self) -> Vec<ParamSpec> {
        vec![ParamSpec::new("mu_r", 0.0, 0.5, "1").limited(Some(0.0), None)]
    }
    fn apply_law(&self, law: &mut ContactLaw, p: &[f64]) -> bool {
        if law.rolling.model != RollingModel::None {
            return false;
        }
        law.rolling.model = RollingModel::Cdt;
        law.rolling.friction = p[0];
        true
    }
}
