//! Free collision of two spheres (or a sphere and a wall) with velocity Verlet
//! (kick–drift–kick, symplectic), translation and rotation. Body j starts at rest;
//! only relative motion matters (Galilean invariance). Normal along +x, the
//! tangential velocity along +y, spin about z.

use glam::DVec3;

use super::{ImpactOutcome, PairRun, path::sample as make_sample};
use crate::case::{Case, ImpactDriver};
use crate::contact::{Body, CohesionHistory, ContactForce, ContactState, Kinematics, evaluate};

struct Rigid {
    x: DVec3,
    v: DVec3,
    w: DVec3,
    inv_m: f64,
    inv_i: f64,
    radius: f64,
}

impl Rigid {
    fn new(body: &Body, x: DVec3, v: DVec3, w: DVec3) -> Self {
        match (body.mass_kg(), body.radius_m()) {
            (Some(m), Some(r)) => Rigid {
                x,
                v,
                w,
                inv_m: 1.0 / m,
                inv_i: 1.0 / (0.4 * m * r * r),
                radius: r,
            },
            _ => Rigid {
                x,
                v,
                w,
                inv_m: 0.0,
                inv_i: 0.0,
                radius: f64::INFINITY,
            },
        }
    }

    fn kick(&mut self, f: DVec3, tau: DVec3, h: f64) {
        self.v += f * self.inv_m * h;
        self.w += tau * self.inv_i * h;
    }
}

fn kinematics(i: &Rigid, j: &Rigid, wall: bool) -> Kinematics {
    let (normal, overlap) = if wall {
        (DVec3::X, i.radius - (j.x.x - i.x.x))
    } else {
        let d = j.x - i.x;
        (d.normalize(), i.radius + j.radius - d.length())
    };
    // Contact-point velocities, lever arms to the contact point.
    let vi = i.v + i.w.cross(normal * i.radius);
    let vj = if wall {
        j.v
    } else {
        j.v + j.w.cross(-normal * j.radius)
    };
    let vc = vi - vj;
    let rate = vc.dot(normal);
    Kinematics {
        overlap,
        overlap_rate: rate,
        normal,
        tangential_velocity: vc - normal * rate,
        relative_angular_velocity: i.w - j.w,
    }
}

/// Forces and torques (on i, on j) of one contact force.
fn loads(f: &ContactForce, kin: &Kinematics, ri: f64, rj: f64) -> [(DVec3, DVec3); 2] {
    let fi = -f.normal * kin.normal + f.tangential;
    let ti = (kin.normal * ri).cross(f.tangential) + f.rolling_torque;
    let tj = if rj.is_finite() {
        (kin.normal * rj).cross(f.tangential) - f.rolling_torque
    } else {
        DVec3::ZERO
    };
    [(fi, ti), (-fi, tj)]
}

/// Runs the collision until the bodies separate (or `max_time_s`).
pub fn run(case: &Case, d: &ImpactDriver) -> PairRun {
    let law = &case.law;
    let k = law.constants(case.pair());
    let wall = matches!(case.body_j, Body::Wall { .. });
    let ri = case.body_i.radius_m().unwrap_or(0.0);
    let xj = DVec3::new(
        ri + case.body_j.radius_m().unwrap_or(0.0) + d.initial_gap_m,
        0.0,
        0.0,
    );
    let v0 = DVec3::new(d.normal_speed_m_s, d.tangential_speed_m_s, 0.0);
    let mut i = Rigid::new(
        &case.body_i,
        DVec3::ZERO,
        v0,
        DVec3::new(0.0, 0.0, d.angular_velocity_rad_s),
    );
    let mut j = Rigid::new(&case.body_j, xj, DVec3::ZERO, DVec3::ZERO);
    let dt = d.time_step_s;
    let mut state = ContactState::default();
    let mut cohesion = CohesionHistory::default();
    let mut kin = kinematics(&i, &j, wall);
    let mut f = evaluate(law, &k, &kin, &mut state, Some(&mut cohesion), dt);
    let mut samples = vec![make_sample(0, 0.0, kin.overlap, &f, 0, &state)];
    let rel0 = i.v - j.v;
    let mut out = ImpactOutcome::default();
    let (mut touched, mut t_first) = (false, 0.0);
    let max_steps = (d.max_time_s / dt).ceil() as u64;
    for step in 1..=max_steps {
        let [(fi, ti), (fj, tj)] = loads(&f, &kin, ri, j.radius);
        i.kick(fi, ti, 0.5 * dt);
        j.kick(fj, tj, 0.5 * dt);
        i.x += i.v * dt;
        j.x += j.v * dt;
        kin = kinematics(&i, &j, wall);
        f = evaluate(law, &k, &kin, &mut state, Some(&mut cohesion), dt);
        let [(fi, ti), (fj, tj)] = loads(&f, &kin, ri, j.radius);
        i.kick(fi, ti, 0.5 * dt);
        j.kick(fj, tj, 0.5 * dt);
        let t = step as f64 * dt;
        samples.push(make_sample(step, t, kin.overlap, &f, 0, &state));
        if kin.overlap > 0.0 {
            if !touched {
                touched = true;
                t_first = t;
            }
            out.peak_force_n = out.peak_force_n.max(f.normal);
            out.peak_overlap_m = out.peak_overlap_m.max(kin.overlap);
        } else if touched {
            out.contact_time_s = t - t_first;
            out.separated = true;
            break;
        }
    }
    let rel = i.v - j.v;
    out.restitution = -rel.x / rel0.x;
    out.rebound_tangential_velocity_m_s = rel.y;
    out.rebound_angular_velocity_rad_s = i.w.z;
    out.rebound_angle_deg = rel.y.atan2(-rel.x).to_degrees();
    PairRun {
        case: case.name.clone(),
        samples,
        output_every: d.output_every,
        impact: Some(out),
    }
}
