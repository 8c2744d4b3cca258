//! Rolling resistance none → CDT, τ = −μr R*|F_n| ω̂ (Ai et al. 2011 model A),
//! the shape surrogate of Wensrich & Katterfeld 2012 (literature note §3.5).
//! A bulk effect: a two-particle normal path has no rolling, so the pair hook
//! does not apply; a bulk simulator calls [`Effect::apply_law`].

use super::{Effect, ParamSpec, Scope};
use crate::contact::{ContactLaw, RollingModel};

/// The effect.
pub struct RollingResistance;

/// Registry instance.
pub static EFFECT: RollingResistance = RollingResistance;

impl Effect for RollingResistance {
    fn name(&self) -> &'static str {
        "rolling_resistance"
    }
    fn summary(&self) -> &'static str {
        "rolling friction none → CDT with coefficient μr"
    }
    fn source(&self) -> &'static str {
        "Ai et al. 2011 Powder Technol. 206:269; Wensrich & Katterfeld 2012 Powder Technol. 217:409"
    }
    fn scope(&self) -> Scope {
        Scope::Bulk
    }
    fn params(&self) -> Vec<ParamSpec> {
        vec![ParamSpec {
            name: "mu_r".into(),
            lo: 0.0,
            hi: 0.5,
            unit: "1".into(),
        }]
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
