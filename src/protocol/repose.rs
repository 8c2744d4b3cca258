//! Angle of repose (the paper's Fig. 4): a funnel (205 mm high, 25 mm outlet,
//! 240 mm top, outlet 95 mm above the plate) is filled with its outlet blocked, the
//! outlet is opened, the soil discharges onto the plate and settles. The angle is
//! read from the heap's surface profile: in each of `azimuths` wedges the surface
//! height (highest sphere top per radial bin) is fitted by least squares over the
//! flank (from the summit outwards, between 10 % and 90 % of the heap height) and the angle is atan(−slope);
//! the paper averages 5 protractor readings. The lifting-cylinder variant fills a
//! cylinder standing on the plate and lifts it.

use std::f64::consts::PI;

use glam::DVec3;
use serde::Serialize;

use super::config::{ReposeConfig, ReposeVariant};
use super::{fill, mean_sd, new_system, rms_speed, set_time_step, settle};
use crate::bulk::insert::{Region, Xoshiro256StarStar};
use crate::bulk::vtk::VtkSeries;
use crate::bulk::{Motion, Solver, System, Wall, stl};
use crate::error::Error;

/// Outcome of one repose run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReposeMetrics {
    /// Seed.
    pub seed: u64,
    /// Scale.
    pub scale: f64,
    /// Particles.
    pub particles: usize,
    /// Time step [s].
    pub time_step_s: f64,
    /// Mean angle over the azimuths [°].
    pub angle_deg: f64,
    /// Sample standard deviation over the azimuths [°].
    pub angle_sd_deg: f64,
    /// Angle per azimuth [°] (NaN where the flank had fewer than 3 bins).
    pub angles_deg: Vec<f64>,
    /// Heap height above the plate [m].
    pub heap_height_m: f64,
    /// Fraction of the particles that left the funnel (1 for the cylinder).
    pub discharged_fraction: f64,
    /// True when less than 95 % left the funnel (a stable arch over the outlet).
    pub jammed: bool,
    /// Simulated time [s].
    pub time_s: f64,
    /// Steps.
    pub steps: u64,
    /// Wall-clock time [s].
    pub wall_time_s: f64,
}

/// Runs the test.
pub fn run(cfg: &ReposeConfig, seed: u64, scale: f64) -> Result<ReposeMetrics, Error> {
    run_with(cfg, seed, scale, None)
}

fn err(name: &str, e: impl std::fmt::Display) -> Error {
    Error::Invalid(format!("{name}: {e}"))
}

/// [`run`] with optional VTK output (frames every 10 ms of simulated time).
pub fn run_with(
    cfg: &ReposeConfig,
    seed: u64,
    scale: f64,
    mut vtk: Option<&mut VtkSeries>,
) -> Result<ReposeMetrics, Error> {
    let clock = std::time::Instant::now();
    let c = &cfg.common;
    if !(scale > 0.0 && scale <= 1.0) {
        return Err(Error::Invalid(format!("scale {scale} is outside (0, 1]")));
    }
    let d_max = 2.0 * c.species.iter().map(|s| s.radius_m).fold(0.0, f64::max);
    let mut sys = new_system(c);
    sys.add_wall(Wall::plane("plate", DVec3::ZERO, DVec3::Z, c.wall_material));
    let mut rng = Xoshiro256StarStar::seed(seed);
    let (release_wall, z_out, lift): (usize, f64, Option<DVec3>);
    match &cfg.variant {
        ReposeVariant::Funnel {
            height_m,
            outlet_diameter_m,
            top_diameter_m,
            outlet_height_m,
            fill_fraction,
            stl: mesh,
        } => {
            let h = height_m * scale;
            // The outlet must pass the largest sphere: at least 4 d_max whatever the scale.
            let r_out = 0.5 * (outlet_diameter_m * scale).max(4.0 * d_max);
            let r_top = (0.5 * top_diameter_m * scale).max(r_out + 2.0 * d_max);
            z_out = outlet_height_m * scale;
            let funnel = match mesh {
                Some((path, unit)) => {
                    Wall::mesh("funnel", stl::read(path, *unit)?, c.wall_material)
                }
                None => Wall::cone(
                    "funnel",
                    DVec3::new(0.0, 0.0, z_out),
                    DVec3::Z,
                    r_out,
                    r_top,
                    h,
                    c.wall_material,
                ),
            };
            sys.add_wall(funnel);
            release_wall = sys.add_wall(Wall::disc(
                "outlet-plug",
                DVec3::new(0.0, 0.0, z_out),
                DVec3::Z,
                r_out + d_max,
                c.wall_material,
            ));
            let zf = z_out + fill_fraction * h;
            let rf = r_out + (r_top - r_out) * fill_fraction;
            let region = Region::Frustum {
                axis: DVec3::ZERO,
                z0: z_out,
                r0: r_out,
                z1: zf,
                r1: rf,
            };
            set_time_step(&mut sys, c)?;
            fill(&mut sys, c, &region, &mut rng);
            lift = None;
        }
        ReposeVariant::LiftingCylinder {
            diameter_m,
            height_m,
            fill_height_m,
            lift_speed_m_s,
        } => {
            let r = 0.5 * diameter_m * scale;
            let h = height_m * scale;
            release_wall = sys.add_wall(Wall::cylinder(
                "cylinder",
                DVec3::ZERO,
                DVec3::Z,
                r,
                h,
                c.wall_material,
            ));
            z_out = 0.0;
            let region = Region::Frustum {
                axis: DVec3::ZERO,
                z0: 0.0,
                r0: r,
                z1: (fill_height_m * scale * 0.6 / c.solver.insert_fraction).min(h),
                r1: r,
            };
            set_time_step(&mut sys, c)?;
            fill(&mut sys, c, &region, &mut rng);
            lift = Some(DVec3::new(0.0, 0.0, *lift_speed_m_s));
        }
    }
    let n = sys.particles.len();
    let dt = sys.setup.time_step_s;
    let mut s = Solver::new(sys);
    s.progress_every_s = c.solver.progress_every_s;
    settle(&mut s, c, 0.05, c.solver.max_settle_time_s)?;
    if let Some(v) = vtk.as_deref_mut() {
        v.frame(&s.system)?;
    }
    // Release.
    match lift {
        None => s.system.walls[release_wall].active = false,
        Some(v) => s.system.walls[release_wall].set_motion(Motion::Velocity(v)),
    }
    s.system.positions_at_build.clear();
    let t_release = s.system.time_s;
    let frame_every = ((0.01 / dt) as u64).max(1);
    let max_steps = (cfg.max_time_s / dt) as u64;
    let check = ((1e-3 / dt) as u64).max(1);
    let v_stop = c.solver.settle_velocity_m_s;
    let mut k = 0u64;
    // Funnel: the run ends when the bed is still and nothing has left the funnel for
    // 0.2 s (all discharged, or a stable arch: then `jammed`).
    let in_funnel = |sys: &System| {
        sys.particles
            .position
            .iter()
            .filter(|x| x.z > z_out)
            .count()
    };
    let (mut last_count, mut last_change) = (usize::MAX, s.system.time_s);
    loop {
        s.step().map_err(|e| err(&c.name, e))?;
        k += 1;
        if let Some(v) = vtk.as_deref_mut()
            && k.is_multiple_of(frame_every)
        {
            v.frame(&s.system)?;
        }
        if k >= max_steps {
            break;
        }
        if k.is_multiple_of(check) {
            if lift.is_none() {
                let n_in = in_funnel(&s.system);
                if n_in != last_count {
                    (last_count, last_change) = (n_in, s.system.time_s);
                }
            }
            let quiet = s.system.time_s - t_release > 0.1 && rms_speed(&s.system) < v_stop;
            let done = match lift {
                // The cylinder must have cleared the heap before the reading.
                Some(_) => {
                    s.system.walls[release_wall].offset.z
                        > crate::bulk::diagnostics::top_height(&s.system)
                }
                None => s.system.time_s - last_change > 0.2,
            };
            if quiet && done {
                break;
            }
        }
    }
    let discharged = s
        .system
        .particles
        .position
        .iter()
        .filter(|x| x.z < z_out)
        .count() as f64
        / n.max(1) as f64;
    let (angles, height) = heap_angles(
        &s.system,
        cfg.azimuths,
        0.5 * d_max,
        if lift.is_some() { f64::INFINITY } else { z_out },
    );
    let finite: Vec<f64> = angles.iter().cloned().filter(|a| a.is_finite()).collect();
    let (m, sd) = if finite.is_empty() {
        (f64::NAN, f64::NAN)
    } else {
        mean_sd(&finite)
    };
    Ok(ReposeMetrics {
        seed,
        scale,
        particles: n,
        time_step_s: dt,
        angle_deg: m,
        angle_sd_deg: sd,
        angles_deg: angles,
        heap_height_m: height,
        discharged_fraction: if lift.is_some() { 1.0 } else { discharged },
        jammed: lift.is_none() && discharged < 0.95,
        time_s: s.system.time_s,
        steps: s.system.step,
        wall_time_s: clock.elapsed().as_secs_f64(),
    })
}

/// Heap angles [°] in `azimuths` wedges around the z axis and the heap height [m].
/// Only spheres with centres below `z_max` (the funnel outlet) count; the heap height
/// counts spheres slower than 5 cm/s; radial bins are `bin_m` wide.
pub fn heap_angles(sys: &System, azimuths: usize, bin_m: f64, z_max: f64) -> (Vec<f64>, f64) {
    let p = &sys.particles;
    let on_heap = |i: usize| p.position[i].z < z_max;
    let height = (0..p.len())
        .filter(|&i| on_heap(i) && p.velocity[i].length() < 0.05)
        .map(|i| p.position[i].z + p.radius[i])
        .fold(0.0, f64::max);
    let angles = (0..azimuths)
        .map(|k| {
            let phi0 = 2.0 * PI * k as f64 / azimuths as f64;
            let half = PI / azimuths as f64;
            let mut bins: Vec<f64> = Vec::new();
            for i in (0..p.len()).filter(|&i| on_heap(i)) {
                let x = p.position[i];
                let phi = x.y.atan2(x.x);
                let dphi = (phi - phi0 + 3.0 * PI).rem_euclid(2.0 * PI) - PI;
                if dphi.abs() > half {
                    continue;
                }
                let rho = (x.x * x.x + x.y * x.y).sqrt();
                let b = (rho / bin_m) as usize;
                if b >= 10_000 {
                    continue;
                }
                if bins.len() <= b {
                    bins.resize(b + 1, 0.0);
                }
                bins[b] = bins[b].max(x.z + p.radius[i]);
            }
            // Flank: from the highest bin outwards, bins whose surface lies between 10 %
            // and 90 % of the heap height (empty bins skipped).
            let peak = bins
                .iter()
                .enumerate()
                .fold(
                    (0, f64::NEG_INFINITY),
                    |a, (b, z)| if *z > a.1 { (b, *z) } else { a },
                )
                .0;
            let pts: Vec<(f64, f64)> = bins
                .iter()
                .enumerate()
                .skip(peak)
                .filter(|(_, z)| **z >= 0.1 * height && **z <= 0.9 * height)
                .map(|(b, z)| ((b as f64 + 0.5) * bin_m, *z))
                .collect();
            if pts.len() < 2 {
                return f64::NAN;
            }
            let n = pts.len() as f64;
            let (mx, my) = (
                pts.iter().map(|p| p.0).sum::<f64>() / n,
                pts.iter().map(|p| p.1).sum::<f64>() / n,
            );
            let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
            let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
            (-sxy / sxx).atan().to_degrees()
        })
        .collect();
    (angles, height)
}

/// A faceted funnel (frustum side only): `segments` quads (two triangles each)
/// between radius `r_out` at height `z_out` and `r_top` at `z_out + height`, with the
/// vertices on the circles. For STL export (`bulk::stl::to_ascii`) and mesh-wall runs.
pub fn funnel_mesh(
    r_out: f64,
    r_top: f64,
    height: f64,
    z_out: f64,
    segments: usize,
) -> Vec<[DVec3; 3]> {
    let p = |r: f64, z: f64, k: usize| {
        let phi = 2.0 * PI * k as f64 / segments as f64;
        DVec3::new(r * phi.cos(), r * phi.sin(), z)
    };
    let (z0, z1) = (z_out, z_out + height);
    (0..segments)
        .flat_map(|k| {
            let (a, b) = (p(r_out, z0, k), p(r_out, z0, k + 1));
            let (c, d) = (p(r_top, z1, k + 1), p(r_top, z1, k));
            [[a, b, c], [a, c, d]]
        })
        .collect()
}
