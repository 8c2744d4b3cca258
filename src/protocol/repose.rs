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
    /// Mass that left the funnel [kg] (all of it for the cylinder).
    pub discharged_mass_kg: f64,
    /// True when less than 95 % left the funnel (a stable arch over the outlet).
    pub jammed: bool,
    /// Simulated time [s].
    pub time_s: f64,
    /// Steps.
    pub steps: u64,
    /// Wall-clock time [s].
    pub wall_time_s: f64,
}

/// The scaled apparatus of a repose run: what the native run builds and what the
/// engine decks (`engine::bulk`) reproduce. Lengths [m], speed [m/s].
#[derive(Debug, Clone, PartialEq)]
pub enum Apparatus {
    /// A cylinder standing on the plate, lifted at `lift_speed_m_s` after settling.
    Cylinder {
        /// Inner radius [m].
        radius_m: f64,
        /// Height [m].
        height_m: f64,
        /// Lift speed [m/s].
        lift_speed_m_s: f64,
        /// Top of the insertion region [m].
        fill_top_m: f64,
    },
    /// A funnel whose outlet (at `z_out_m`) is closed by a plug disc until release.
    Funnel {
        /// Outlet radius [m] (at least 2 d_max: the outlet must pass the largest sphere).
        r_out_m: f64,
        /// Top radius [m].
        r_top_m: f64,
        /// Funnel height [m].
        height_m: f64,
        /// Outlet height above the plate [m].
        z_out_m: f64,
        /// Radius of the plug disc [m] (r_out + d_max).
        plug_radius_m: f64,
        /// Top of the insertion region [m].
        fill_top_m: f64,
        /// Radius of the insertion region at its top [m].
        fill_radius_m: f64,
        /// The configured STL (triangles in m), replacing the analytic cone.
        mesh: Option<Vec<[DVec3; 3]>>,
    },
}

/// Largest particle diameter of a configuration [m].
pub fn d_max(c: &super::config::BulkCommon) -> f64 {
    2.0 * c.species.iter().map(|s| s.radius_m).fold(0.0, f64::max)
}

impl Apparatus {
    /// The apparatus of `cfg` at `scale` (STL read here).
    pub fn of(cfg: &ReposeConfig, scale: f64) -> Result<Self, Error> {
        if !(scale > 0.0 && scale <= 1.0) {
            return Err(Error::Invalid(format!("scale {scale} is outside (0, 1]")));
        }
        let c = &cfg.common;
        let d_max = d_max(c);
        Ok(match &cfg.variant {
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
                let z_out = outlet_height_m * scale;
                Apparatus::Funnel {
                    r_out_m: r_out,
                    r_top_m: r_top,
                    height_m: h,
                    z_out_m: z_out,
                    plug_radius_m: r_out + d_max,
                    fill_top_m: z_out + fill_fraction * h,
                    fill_radius_m: r_out + (r_top - r_out) * fill_fraction,
                    mesh: match mesh {
                        Some((path, unit)) => Some(stl::read(path, *unit)?),
                        None => None,
                    },
                }
            }
            ReposeVariant::LiftingCylinder {
                diameter_m,
                height_m,
                fill_height_m,
                lift_speed_m_s,
            } => {
                let h = height_m * scale;
                Apparatus::Cylinder {
                    radius_m: 0.5 * diameter_m * scale,
                    height_m: h,
                    lift_speed_m_s: *lift_speed_m_s,
                    // Loose random fill; settled solid fraction ≈ 0.6, so the fill is
                    // taller by 0.6/φ_insert.
                    fill_top_m: (fill_height_m * scale * 0.6 / c.solver.insert_fraction).min(h),
                }
            }
        })
    }

    /// Height of the funnel outlet [m]; `None` for the cylinder (every sphere is on
    /// the heap).
    pub fn outlet_height_m(&self) -> Option<f64> {
        match self {
            Apparatus::Funnel { z_out_m, .. } => Some(*z_out_m),
            Apparatus::Cylinder { .. } => None,
        }
    }

    /// The insertion region.
    pub fn fill_region(&self) -> Region {
        match *self {
            Apparatus::Cylinder {
                radius_m,
                fill_top_m,
                ..
            } => Region::Frustum {
                axis: DVec3::ZERO,
                z0: 0.0,
                r0: radius_m,
                z1: fill_top_m,
                r1: radius_m,
            },
            Apparatus::Funnel {
                r_out_m,
                z_out_m,
                fill_top_m,
                fill_radius_m,
                ..
            } => Region::Frustum {
                axis: DVec3::ZERO,
                z0: z_out_m,
                r0: r_out_m,
                z1: fill_top_m,
                r1: fill_radius_m,
            },
        }
    }
}

/// The plate, the apparatus and its loose random fill: the state both the native run
/// and the engine decks (`protocol::export::repose_packing`) start from.
pub(crate) struct Filled {
    /// The system after insertion (time step set).
    pub sys: System,
    /// Index of the wall released after settling (plug or cylinder).
    pub release_wall: usize,
    /// The scaled apparatus.
    pub apparatus: Apparatus,
}

/// Builds the plate and apparatus walls and inserts the fill (seeded).
pub(crate) fn filled_apparatus(cfg: &ReposeConfig, seed: u64, scale: f64) -> Result<Filled, Error> {
    let c = &cfg.common;
    let apparatus = Apparatus::of(cfg, scale)?;
    let mut sys = new_system(c);
    sys.add_wall(Wall::plane("plate", DVec3::ZERO, DVec3::Z, c.wall_material));
    let release_wall = match &apparatus {
        Apparatus::Funnel {
            r_out_m,
            r_top_m,
            height_m,
            z_out_m,
            plug_radius_m,
            mesh,
            ..
        } => {
            sys.add_wall(match mesh {
                Some(t) => Wall::mesh("funnel", t.clone(), c.wall_material),
                None => Wall::cone(
                    "funnel",
                    DVec3::new(0.0, 0.0, *z_out_m),
                    DVec3::Z,
                    *r_out_m,
                    *r_top_m,
                    *height_m,
                    c.wall_material,
                ),
            });
            sys.add_wall(Wall::disc(
                "outlet-plug",
                DVec3::new(0.0, 0.0, *z_out_m),
                DVec3::Z,
                *plug_radius_m,
                c.wall_material,
            ))
        }
        Apparatus::Cylinder {
            radius_m, height_m, ..
        } => sys.add_wall(Wall::cylinder(
            "cylinder",
            DVec3::ZERO,
            DVec3::Z,
            *radius_m,
            *height_m,
            c.wall_material,
        )),
    };
    set_time_step(&mut sys, c)?;
    let mut rng = Xoshiro256StarStar::seed(seed);
    fill(&mut sys, c, &apparatus.fill_region(), &mut rng);
    Ok(Filled {
        sys,
        release_wall,
        apparatus,
    })
}

impl ReposeMetrics {
    /// The heap reading of the run.
    pub fn reading(&self) -> HeapReading {
        HeapReading {
            angles_deg: self.angles_deg.clone(),
            angle_deg: self.angle_deg,
            angle_sd_deg: self.angle_sd_deg,
            height_m: self.heap_height_m,
            discharged_fraction: self.discharged_fraction,
            discharged_mass_kg: self.discharged_mass_kg,
        }
    }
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
    let Filled {
        sys,
        release_wall,
        apparatus,
    } = filled_apparatus(cfg, seed, scale)?;
    let lift = match apparatus {
        Apparatus::Cylinder { lift_speed_m_s, .. } => Some(DVec3::new(0.0, 0.0, lift_speed_m_s)),
        Apparatus::Funnel { .. } => None,
    };
    let z_out = apparatus.outlet_height_m().unwrap_or(0.0);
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
    let p = &s.system.particles;
    let h = read_heap(
        &Bed {
            position: &p.position,
            radius: &p.radius,
            velocity: &p.velocity,
            mass: &p.mass,
        },
        cfg.azimuths,
        &apparatus,
        d_max(c),
    );
    Ok(ReposeMetrics {
        seed,
        scale,
        particles: n,
        time_step_s: dt,
        angle_deg: h.angle_deg,
        angle_sd_deg: h.angle_sd_deg,
        angles_deg: h.angles_deg,
        heap_height_m: h.height_m,
        discharged_fraction: h.discharged_fraction,
        discharged_mass_kg: h.discharged_mass_kg,
        jammed: lift.is_none() && h.discharged_fraction < 0.95,
        time_s: s.system.time_s,
        steps: s.system.step,
        wall_time_s: clock.elapsed().as_secs_f64(),
    })
}

/// The final bed of a repose run, from whichever producer (native state, engine
/// `final.particles`): centres [m], radii [m], velocities [m/s], masses [kg].
#[derive(Debug, Clone, Copy)]
pub struct Bed<'a> {
    /// Centres [m].
    pub position: &'a [DVec3],
    /// Radii [m].
    pub radius: &'a [f64],
    /// Velocities [m/s].
    pub velocity: &'a [DVec3],
    /// Masses [kg].
    pub mass: &'a [f64],
}

/// What the heap reading gives (the same for every producer).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HeapReading {
    /// Angle per azimuth [°] (NaN where the flank had fewer than 2 bins).
    pub angles_deg: Vec<f64>,
    /// Mean over the finite azimuths [°] (NaN if none).
    pub angle_deg: f64,
    /// Sample standard deviation over the finite azimuths [°].
    pub angle_sd_deg: f64,
    /// Heap height above the plate [m].
    pub height_m: f64,
    /// Fraction of the particles below the outlet (1 for the cylinder).
    pub discharged_fraction: f64,
    /// Mass below the outlet [kg] (all of it for the cylinder).
    pub discharged_mass_kg: f64,
}

/// Reads the heap of a final bed: the angles of [`heap_angles_of`] over `azimuths`
/// wedges with radial bins of d_max/2, only spheres below the funnel outlet counted.
pub fn read_heap(bed: &Bed, azimuths: usize, apparatus: &Apparatus, d_max: f64) -> HeapReading {
    let z_max = apparatus.outlet_height_m().unwrap_or(f64::INFINITY);
    let (angles, height) = heap_angles_of(bed, azimuths, 0.5 * d_max, z_max);
    let finite: Vec<f64> = angles.iter().cloned().filter(|a| a.is_finite()).collect();
    let (m, sd) = if finite.is_empty() {
        (f64::NAN, f64::NAN)
    } else {
        mean_sd(&finite)
    };
    let below: Vec<usize> = (0..bed.position.len())
        .filter(|&i| bed.position[i].z < z_max)
        .collect();
    HeapReading {
        angles_deg: angles,
        angle_deg: m,
        angle_sd_deg: sd,
        height_m: height,
        discharged_fraction: below.len() as f64 / bed.position.len().max(1) as f64,
        discharged_mass_kg: below.iter().map(|&i| bed.mass[i]).sum(),
    }
}

/// Heap angles [°] in `azimuths` wedges around the z axis and the heap height [m] of a
/// native system (see [`heap_angles_of`]).
pub fn heap_angles(sys: &System, azimuths: usize, bin_m: f64, z_max: f64) -> (Vec<f64>, f64) {
    let p = &sys.particles;
    heap_angles_of(
        &Bed {
            position: &p.position,
            radius: &p.radius,
            velocity: &p.velocity,
            mass: &p.mass,
        },
        azimuths,
        bin_m,
        z_max,
    )
}

/// Heap angles [°] in `azimuths` wedges around the z axis and the heap height [m].
/// Only spheres with centres below `z_max` (the funnel outlet) count; the heap height
/// counts spheres slower than 5 cm/s; radial bins are `bin_m` wide.
pub fn heap_angles_of(bed: &Bed, azimuths: usize, bin_m: f64, z_max: f64) -> (Vec<f64>, f64) {
    let n = bed.position.len();
    let on_heap = |i: usize| bed.position[i].z < z_max;
    let height = (0..n)
        .filter(|&i| on_heap(i) && bed.velocity[i].length() < 0.05)
        .map(|i| bed.position[i].z + bed.radius[i])
        .fold(0.0, f64::max);
    let angles = (0..azimuths)
        .map(|k| {
            let phi0 = 2.0 * PI * k as f64 / azimuths as f64;
            let half = PI / azimuths as f64;
            let mut bins: Vec<f64> = Vec::new();
            for i in (0..n).filter(|&i| on_heap(i)) {
                let x = bed.position[i];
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
                bins[b] = bins[b].max(x.z + bed.radius[i]);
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
