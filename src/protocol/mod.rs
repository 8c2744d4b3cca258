//! Bulk test protocols on the native solver: the paper's sealed uniaxial compression
//! ([`compression`]) and angle of repose ([`repose`]), and the throughput case
//! ([`settle`]). Each protocol takes a validated configuration, a seed and a scale:
//! lengths of the apparatus are multiplied by `scale`, particle sizes are kept, and
//! target forces scale with the area (scale²), so a small version runs the same
//! protocol at the same stresses.

pub mod compression;
pub mod config;
pub mod dense_compression;
pub mod export;
pub mod plot;
pub mod repose;
pub mod settle;

use crate::bulk::clump::{self, Dimer};
use crate::bulk::insert::{
    Body, Region, Xoshiro256StarStar, insert, insert_bodies, number_fractions,
};
use crate::bulk::{Setup, Solver, System, timestep};
use crate::error::Error;
use config::BulkCommon;
use glam::{DQuat, DVec3};

pub use compression::CompressionResult;
pub use config::{CompressionConfig, ReposeConfig};
pub use repose::ReposeMetrics;

/// An empty system with the species, laws and gravity of `common` (time step set
/// later by [`set_time_step`], once the walls exist). With a clump shape the
/// member species follow the configured ones (index `k + n`, member radius), so
/// the law tables and the time-step limits cover them. A member species' density
/// is scaled by (R/r)³ so that its sphere mass, which the mixing rules turn into
/// the m* of the damping, is the clump's mass (the rigid-body mass, as LAMMPS
/// `pair granular` and LIGGGHTS multisphere use in the effective mass); the
/// members' own masses are set by `clump::add`.
pub fn new_system(common: &BulkCommon) -> System {
    let mut species = common.species.clone();
    if let Some(d) = common.shape {
        species.extend(common.species.iter().map(|s| {
            let r = d.member_radius(s.radius_m);
            let mut material = s.material;
            material.density_kg_m3 *= (s.radius_m / r).powi(3);
            crate::bulk::Species {
                radius_m: r,
                material,
            }
        }));
    }
    System::new(Setup {
        species,
        particle_law: common.particle_law,
        wall_law: common.wall_law,
        gravity: glam::DVec3::new(0.0, 0.0, -9.81),
        time_step_s: f64::NAN,
        skin_m: common.solver.skin_m,
    })
}

/// Sets the time step from the limits (or the requested step, checked against them).
pub fn set_time_step(sys: &mut System, common: &BulkCommon) -> Result<timestep::Limits, Error> {
    let lim = timestep::limits(
        sys,
        common.solver.max_overlap_fraction,
        common.solver.safety,
    );
    sys.setup.time_step_s = timestep::choose(&lim, common.solver.time_step_s)
        .map_err(|m| Error::Invalid(format!("{}: solver.time_step_s: {m}", common.name)))?;
    Ok(lim)
}

/// Fills `region` at the configured insertion solid fraction; returns the count
/// of spheres, or of clumps with a clump shape ([`dimer_body`]; the same count
/// as the spheres: each dimer keeps the volume and mass of its sphere).
pub fn fill(
    sys: &mut System,
    common: &BulkCommon,
    region: &Region,
    rng: &mut Xoshiro256StarStar,
) -> usize {
    let nf = number_fractions(sys, &common.mass_fractions);
    let v_mean: f64 = sys
        .setup
        .species
        .iter()
        .zip(&nf)
        .map(|(s, f)| f * s.volume_m3())
        .sum();
    let count = (common.solver.insert_fraction * region.volume() / v_mean).round() as usize;
    let Some(d) = common.shape else {
        return insert(sys, region, count.max(1), &nf, rng, 5000);
    };
    let spheres = common.species.clone();
    let n = spheres.len();
    let shape = |s: usize, rng: &mut Xoshiro256StarStar| dimer_body(d, &spheres, s, rng);
    let add = |sys: &mut System, b: &Body, centre: DVec3| {
        let s = b.members[0].0 - n;
        let sphere = spheres[s];
        let q = DQuat::from_rotation_arc(DVec3::X, (b.members[1].2 - b.members[0].2).normalize());
        let c = clump::add(
            sys,
            b.members[0].0,
            centre,
            q,
            &d.offsets(sphere.radius_m),
            sphere.mass_kg(),
            sphere.volume_m3(),
        );
        let first = sys.clumps.bodies[c].first as usize;
        (first..first + 2).collect()
    };
    // A dimer finds a free place less often than its sphere near the jamming
    // fraction: ten times the attempts.
    insert_bodies(sys, region, count.max(1), &nf, rng, 50_000, shape, add)
}

/// The dimer of configured species `s` (members of species `s + n`) with its
/// axis drawn uniformly on the unit sphere.
fn dimer_body(
    d: Dimer,
    spheres: &[crate::bulk::Species],
    s: usize,
    rng: &mut Xoshiro256StarStar,
) -> Body {
    let z = 2.0 * rng.uniform() - 1.0;
    let phi = 2.0 * std::f64::consts::PI * rng.uniform();
    let rho = (1.0 - z * z).max(0.0).sqrt();
    let axis = DVec3::new(rho * phi.cos(), rho * phi.sin(), z);
    let r_eq = spheres[s].radius_m;
    let (r, half) = (d.member_radius(r_eq), 0.5 * d.separation(r_eq));
    let m = s + spheres.len();
    Body {
        members: vec![(m, r, -half * axis), (m, r, half * axis)],
    }
}

/// RMS particle speed [m/s].
pub fn rms_speed(sys: &System) -> f64 {
    let v = &sys.particles.velocity;
    if v.is_empty() {
        return 0.0;
    }
    (v.iter().map(|x| x.length_squared()).sum::<f64>() / v.len() as f64).sqrt()
}

/// Runs until the RMS speed is below the settle threshold (after `min_time_s`) or
/// `max_time_s` has passed; returns the simulated time spent [s].
pub fn settle(
    s: &mut Solver,
    common: &BulkCommon,
    min_time_s: f64,
    max_time_s: f64,
) -> Result<f64, Error> {
    let t0 = s.system.time_s;
    let dt = s.system.setup.time_step_s;
    let max_steps = (max_time_s / dt).ceil() as u64;
    let v_stop = common.solver.settle_velocity_m_s;
    let check = ((1e-3 / dt) as u64).max(1);
    let mut k = 0u64;
    s.run_while(max_steps, |sys| {
        k += 1;
        !(k.is_multiple_of(check) && sys.time_s - t0 >= min_time_s && rms_speed(sys) < v_stop)
    })
    .map_err(|e| Error::Invalid(format!("{}: {e}", common.name)))?;
    Ok(s.system.time_s - t0)
}

/// Mean and sample standard deviation (n − 1); sd = 0 for one value.
pub fn mean_sd(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    let sd = if x.len() > 1 {
        (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
    } else {
        0.0
    };
    (m, sd)
}

/// Writes a file, mapping the error.
pub fn write_file(path: &std::path::Path, text: &str) -> Result<(), Error> {
    std::fs::write(path, text).map_err(|e| Error::Output {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}
