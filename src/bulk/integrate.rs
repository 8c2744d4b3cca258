//! Velocity Verlet (kick–drift–kick, symplectic; Swope et al. 1982, J. Chem. Phys.
//! 76:637) for translation and rotation of spheres, the scheme of LIGGGHTS
//! `fix nve/sphere`: v ← v + (Δt/2)F/m, x ← x + Δt v, forces, v ← v + (Δt/2)F/m;
//! the same for ω with I = (2/5)mR². Spheres need no orientation.

use glam::DVec3;
use rayon::prelude::*;

use super::forces::{PARTICLE_CHUNK, Packed};
use super::state::Particles;

/// First half: half kick with the forces of the previous step, then drift.
pub fn kick_drift(p: &mut Particles, dt: f64) {
    let h = 0.5 * dt;
    p.position
        .par_iter_mut()
        .zip(p.velocity.par_iter_mut())
        .zip(p.angular_velocity.par_iter_mut())
        .zip(p.force.par_iter().zip(p.torque.par_iter()))
        .zip(p.mass.par_iter().zip(p.radius.par_iter()))
        .with_min_len(512)
        .for_each(|((((x, v), w), (f, t)), (m, r))| {
            *v += *f * (h / *m);
            *x += *v * dt;
            *w += *t * (h / (0.4 * *m * *r * *r));
        });
}

/// Second half: half kick with the new forces.
pub fn kick(p: &mut Particles, dt: f64) {
    let h = 0.5 * dt;
    p.velocity
        .par_iter_mut()
        .zip(p.angular_velocity.par_iter_mut())
        .zip(p.force.par_iter().zip(p.torque.par_iter()))
        .zip(p.mass.par_iter().zip(p.radius.par_iter()))
        .with_min_len(512)
        .for_each(|(((v, w), (f, t)), (m, r))| {
            *v += *f * (h / *m);
            *w += *t * (h / (0.4 * *m * *r * *r));
        });
}

/// [`kick_drift`] fused with the packing of the contact records
/// ([`super::forces::pack`]) and the displacement checks of the neighbour list
/// and of the near list: returns the largest squared displacement since each of
/// `refs` = (positions at the build, at the near-list refresh), ∞ for a reference
/// that does not match the particles. Same arithmetic as [`kick_drift`], one pass.
pub(crate) fn kick_drift_pack(
    p: &mut Particles,
    refs: (&[DVec3], &[DVec3]),
    packed: &mut Vec<Packed>,
    dt: f64,
) -> (f64, f64) {
    let (at_build, at_near) = refs;
    const C: usize = PARTICLE_CHUNK;
    let h = 0.5 * dt;
    let n = p.len();
    packed.resize(n, Packed::default());
    let with_build = at_build.len() == n;
    if !with_build {
        // First step after particles were added: nothing to compare with.
        kick_drift(p, dt);
        for (i, b) in packed.iter_mut().enumerate() {
            *b = Packed::of(p, i);
        }
        return (f64::INFINITY, f64::INFINITY);
    }
    // Without a near list the build positions stand in for its reference, and its
    // maximum is neither computed nor returned.
    let with_near = at_near.len() == n;
    let at_near = if with_near { at_near } else { at_build };
    let Particles {
        position,
        velocity,
        angular_velocity,
        force,
        torque,
        radius,
        mass,
        species,
    } = p;
    let (force, torque, radius, mass, species) = (&*force, &*torque, &*radius, &*mass, &*species);
    let max = position
        .par_chunks_mut(C)
        .zip(velocity.par_chunks_mut(C))
        .zip(angular_velocity.par_chunks_mut(C))
        .zip(packed.par_chunks_mut(C))
        .zip(force.par_chunks(C).zip(torque.par_chunks(C)))
        .zip(mass.par_chunks(C).zip(radius.par_chunks(C)))
        .zip(species.par_chunks(C))
        .zip(at_build.par_chunks(C).zip(at_near.par_chunks(C)))
        .map(|(((((((x, v), w), b), (f, t)), (m, r)), s), (x0, xn))| {
            let (mut max, mut max_near) = (0.0f64, 0.0f64);
            let rows = x.iter_mut().zip(v).zip(w).zip(b);
            let inputs = f.iter().zip(t).zip(m).zip(r).zip(s).zip(x0.iter().zip(xn));
            for ((((x, v), w), b), (((((f, t), &m), &r), &s), (x0, xn))) in rows.zip(inputs) {
                *v += *f * (h / m);
                *x += *v * dt;
                *w += *t * (h / (0.4 * m * r * r));
                *b = Packed {
                    x: *x,
                    r,
                    v: *v,
                    species: s,
                    w: *w,
                };
                max = max.max((*x - *x0).length_squared());
                if with_near {
                    max_near = max_near.max((*x - *xn).length_squared());
                }
            }
            (max, max_near)
        })
        .reduce(|| (0.0, 0.0), |a, b| (a.0.max(b.0), a.1.max(b.1)));
    (max.0, if with_near { max.1 } else { f64::INFINITY })
}
