//! Two-particle drivers: a prescribed overlap path and a free collision. Both
//! call [`crate::contact::evaluate`], the force law the bulk solver uses too.

pub mod impact;
pub mod path;

use serde::Serialize;

use crate::case::{Case, Driver};
use crate::contact::Branch;

/// One evaluation of the contact.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Sample {
    /// Step number.
    pub step: u64,
    /// Time [s].
    pub time_s: f64,
    /// Overlap [m] (negative: gap).
    pub overlap_m: f64,
    /// Normal force [N], > 0 repulsive.
    pub force_n: f64,
    /// Active branch.
    pub branch: Branch,
    /// Path segment (0-based; 0 for impacts).
    pub segment: usize,
    /// Plastic overlap δp in the history after this step [m].
    pub plastic_overlap_m: f64,
    /// k_adh of this evaluation [N/m^X].
    pub k_adh: f64,
    /// Magnitude of the tangential force [N].
    pub tangential_force_n: f64,
}

/// Rebound state of a collision.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct ImpactOutcome {
    /// Normal restitution e = −v_n'/v_n of the relative velocity.
    pub restitution: f64,
    /// Contact duration [s].
    pub contact_time_s: f64,
    /// Peak normal force [N].
    pub peak_force_n: f64,
    /// Peak overlap [m].
    pub peak_overlap_m: f64,
    /// Relative tangential velocity of the centres after the impact [m/s].
    pub rebound_tangential_velocity_m_s: f64,
    /// Angular velocity of body i after the impact [rad/s] (about the impact-plane normal).
    pub rebound_angular_velocity_rad_s: f64,
    /// Rebound angle from the normal [deg].
    pub rebound_angle_deg: f64,
    /// Whether the contact ended (separation) within the time limit.
    pub separated: bool,
}

/// The result of a two-particle run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PairRun {
    /// Case name.
    pub case: String,
    /// Every step.
    pub samples: Vec<Sample>,
    /// Output interval of the case.
    pub output_every: u64,
    /// Collision outcome (impact driver only).
    pub impact: Option<ImpactOutcome>,
}

impl PairRun {
    /// The samples written to files: every `output_every` steps.
    pub fn output(&self) -> impl Iterator<Item = &Sample> {
        self.samples
            .iter()
            .filter(move |s| s.step % self.output_every == 0)
    }
}

/// Runs a case with its driver.
pub fn run(case: &Case) -> PairRun {
    match &case.driver {
        Driver::Path(p) => path::run(case, p),
        Driver::Impact(i) => impact::run(case, i),
    }
}
