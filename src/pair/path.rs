//! Prescribed piecewise-linear overlap path: each segment moves at constant
//! relative speed, as `fix move linear` in the LIGGGHTS deck (one `run` per
//! segment, n = round(|Δδ|/(vΔt)) steps, overlap from the segment start plus v·t).

use glam::DVec3;

use super::{PairRun, Sample};
use crate::case::{Case, PathDriver};
use crate::contact::{CohesionHistory, ContactState, Kinematics, evaluate};

/// Runs the path, recording every step.
pub fn run(case: &Case, p: &PathDriver) -> PairRun {
    let law = &case.law;
    let k = law.constants(case.pair());
    let mut state = ContactState::default();
    let mut cohesion = CohesionHistory::default();
    let dt = p.time_step_s;
    let mut samples = Vec::new();
    let mut step = 0u64;
    let mut overlap = p.waypoints_m[0];
    let mut eval = |overlap: f64, rate: f64, state: &mut ContactState| {
        let kin = Kinematics {
            overlap,
            overlap_rate: rate,
            normal: DVec3::X,
            ..Default::default()
        };
        evaluate(law, &k, &kin, state, Some(&mut cohesion), dt)
    };
    let first = eval(overlap, 0.0, &mut state);
    samples.push(sample(0, 0.0, overlap, &first, 0, &state));
    for (segment, w) in p.waypoints_m.windows(2).enumerate() {
        let (start, end) = (overlap, w[1]);
        let sign = (end - w[0]).signum();
        let rate = sign * p.speed_m_s;
        let n = ((end - start).abs() / (p.speed_m_s * dt)).round() as u64;
        // LIGGGHTS evaluates the contact once more at the start of each `run`.
        if overlap > 0.0 {
            eval(overlap, rate, &mut state);
        }
        for i in 1..=n {
            overlap = start + rate * (i as f64 * dt);
            step += 1;
            let f = eval(overlap, rate, &mut state);
            samples.push(sample(step, step as f64 * dt, overlap, &f, segment, &state));
        }
    }
    PairRun {
        case: case.name.clone(),
        samples,
        output_every: p.output_every,
        impact: None,
    }
}

pub(super) fn sample(
    step: u64,
    time_s: f64,
    overlap: f64,
    f: &crate::contact::ContactForce,
    segment: usize,
    s: &ContactState,
) -> Sample {
    Sample {
        step,
        time_s,
        overlap_m: overlap,
        force_n: f.normal,
        branch: f.branch.unwrap_or(crate::contact::Branch::Separated),
        segment,
        plastic_overlap_m: s.normal.plastic_overlap,
        k_adh: s.normal.k_adh,
        tangential_force_n: f.tangential.length(),
    }
}
