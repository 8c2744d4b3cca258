//! Non-finite state is caught here and reported as an error naming the particle
//! and the step, instead of spreading (after rapier's `quarantine.rs`).

use rayon::prelude::*;

use super::state::System;

/// A non-finite value in the state.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("step {step} (t = {time_s:.6e} s): particle {particle} has a non-finite {what}")]
pub struct NonFinite {
    /// Step.
    pub step: u64,
    /// Simulated time [s].
    pub time_s: f64,
    /// Lowest particle id with a non-finite value.
    pub particle: usize,
    /// Which quantity.
    pub what: &'static str,
}

/// Checks positions, velocities and angular velocities.
pub fn check(sys: &System) -> Result<(), NonFinite> {
    let p = &sys.particles;
    let bad = (0..p.len()).into_par_iter().find_first(|&i| {
        !(p.position[i].is_finite()
            && p.velocity[i].is_finite()
            && p.angular_velocity[i].is_finite())
    });
    match bad {
        None => Ok(()),
        Some(i) => {
            let what = if !p.position[i].is_finite() {
                "position"
            } else if !p.velocity[i].is_finite() {
                "velocity"
            } else {
                "angular velocity"
            };
            Err(NonFinite {
                step: sys.step,
                time_s: sys.time_s,
                particle: i,
                what,
            })
        }
    }
}
