//! Velocity Verlet (kick–drift–kick, symplectic; Swope et al. 1982, J. Chem. Phys.
//! 76:637) for translation and rotation of spheres, the scheme of LIGGGHTS
//! `fix nve/sphere`: v ← v + (Δt/2)F/m, x ← x + Δt v, forces, v ← v + (Δt/2)F/m;
//! the same for ω with I = (2/5)mR². Spheres need no orientation.

use rayon::prelude::*;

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
