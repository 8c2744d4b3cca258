//! Wall friction: the sliding friction coefficient of the particle–wall law set
//! to μw (the harness's assumed steel value is 0.5; the paper gives none). Wall
//! friction carries part of the load of a confined bed to the walls (Janssen
//! 1895, Z. Ver. Dtsch. Ing. 39:1045) and drags the soil along a tool face; it is
//! calibrated separately from the particle friction in practice (Coetzee 2017,
//! Powder Technol. 310:104, §4.3; literature note §3.5). Bulk only: acts on the
//! particle–wall law of every wall (cylinder, plate, bin, tool).

use super::{BulkSetup, Effect, ParamSpec};

/// The effect.
pub struct WallFriction;

/// Registry instance.
pub static EFFECT: WallFriction = WallFriction;

impl Effect for WallFriction {
    super::describe!(
        "wall_friction",
        "particle–wall sliding friction μs,wall = μw",
        "Janssen 1895; Coetzee 2017 Powder Technol. 310:104 §4.3; literature note §3.5",
        Bulk
    );
    fn params(&self) -> Vec<ParamSpec> {
        vec![ParamSpec::new("mu_w", 0.1, 1.0, "1").limited(Some(0.0), None)]
    }
    fn apply_bulk(&self, s: &mut BulkSetup, p: &[f64]) -> bool {
        s.common.wall_law.tangential.friction = p[0].max(0.0);
        true
    }
}
