//! Platen compaction of a settled bed to a target bulk density (issue 7, bed
//! preparation; the seed paper compacts its bin to 1251 kg/m³ wet).
//!
//! A plane platen facing down (the wall of the compression test,
//! `protocol::compression`: `Wall::plane` + `Motion::Velocity`) starts one gap above
//! the highest sphere and descends at `platen_speed_m_s` until the bulk density of
//! the bed (particle mass / (bin area × mean height of the bed surface),
//! `run::bulk_density`, checked every millisecond of simulated time) reaches the
//! stroke's stop density; it is then withdrawn at the same speed until it is clear of
//! the bed, deactivated, and the bed re-settles and is measured again. The bed
//! springs back when the platen leaves, so the stop
//! density of the next stroke is raised by the shortfall (`next_stroke`), for at
//! most `MAX_STROKES` strokes; a target outside the tolerance after them, or one that
//! would need the platen beyond the densest packing of spheres, is an error.

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::bulk::{Motion, Solver, Wall, diagnostics};
use crate::error::Error;
use crate::protocol::config::BulkCommon;

/// Random close packing of equal spheres, φ ≈ 0.64 (Scott & Kilgour 1969,
/// J. Phys. D 2:863): a bed of spheres of density ρ_p cannot be compacted (without
/// crushing) above 0.64 ρ_p; targets above it are rejected when the configuration
/// is read.
pub const RANDOM_CLOSE_PACKING: f64 = 0.64;

/// Densest packing of equal spheres, π/(3√2) ≈ 0.7405 (Kepler conjecture, Hales
/// 2005, Ann. Math. 162:1065): no stroke is driven to a stop density above it.
pub const DENSEST_PACKING: f64 = std::f64::consts::PI / (3.0 * std::f64::consts::SQRT_2);

/// Most platen strokes before an unreached target is an error.
pub const MAX_STROKES: usize = 5;

/// Compaction settings (`[tillage] target_bulk_density_kg_m3`, …).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Compaction {
    /// Target bulk density of the bed [kg/m³].
    pub target_bulk_density_kg_m3: f64,
    /// Accepted relative deviation of the compacted bed's bulk density from the target.
    pub tolerance: f64,
    /// Platen speed, down and up [m/s].
    pub platen_speed_m_s: f64,
}

/// One platen stroke.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Stroke {
    /// Bulk density of the bed at which the platen stopped [kg/m³].
    pub stop_density_kg_m3: f64,
    /// Platen height at the stop [m].
    pub platen_z_m: f64,
    /// Largest platen stress (force / bin area) [Pa].
    pub peak_stress_pa: f64,
    /// Bulk density of the bed after withdrawal and re-settling [kg/m³].
    pub density_after_kg_m3: f64,
    /// Steps of the stroke (down, up, re-settling).
    pub steps: u64,
}

/// What compaction did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CompactionRecord {
    /// The settings.
    pub settings: Compaction,
    /// Bulk density of the settled bed before compaction [kg/m³].
    pub density_before_kg_m3: f64,
    /// The strokes.
    pub strokes: Vec<Stroke>,
    /// Simulated time of the strokes and re-settling [s].
    pub time_s: f64,
}

/// What to do after a stroke that left the bed at `measured` [kg/m³].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Next {
    /// Within the tolerance: done.
    Done,
    /// Another stroke to this stop density [kg/m³].
    Stroke(f64),
}

/// The decision after stroke `done` (1-based) stopped at `stop` and left `measured`:
/// done within `tolerance` of `target`; else one more stroke with its stop raised by
/// the shortfall (the spring-back of the last stroke). Errors: overshoot (a bed
/// cannot be loosened by the platen), the stop beyond `max_stop` (the densest
/// packing), or no strokes left.
pub fn next_stroke(
    c: &Compaction,
    done: usize,
    stop: f64,
    measured: f64,
    max_stop: f64,
) -> Result<Next, String> {
    let target = c.target_bulk_density_kg_m3;
    if (measured - target).abs() <= c.tolerance * target {
        return Ok(Next::Done);
    }
    if measured > target {
        return Err(format!(
            "the bed overshot: {measured:.1} kg/m³ after stroke {done} (stop {stop:.1} kg/m³), \
             above {target} kg/m³ + {:.1} %; raise tillage.compaction_tolerance",
            100.0 * c.tolerance
        ));
    }
    let next = stop + (target - measured);
    if done >= MAX_STROKES || next > max_stop {
        return Err(format!(
            "the bed reached {measured:.1} kg/m³ after {done} platen stroke(s) (last stop \
             {stop:.1} kg/m³); the next stop, {next:.1} kg/m³, {}",
            if next > max_stop {
                format!(
                    "is beyond the densest packing of spheres ({max_stop:.1} kg/m³): the target is not reachable"
                )
            } else {
                format!("would exceed the {MAX_STROKES} strokes allowed")
            }
        ));
    }
    Ok(Next::Stroke(next))
}

/// A bed state the strokes act on: the solver, the bin area [m²], the gap above the
/// highest sphere where a stroke starts [m], and how the bed's density is measured.
pub struct Bin<'a> {
    /// Bin area L × W [m²].
    pub area_m2: f64,
    /// Clearance of the platen above the highest sphere at the start and end [m].
    pub gap_m: f64,
    /// Minimum re-settling time after a stroke [s].
    pub settle_min_s: f64,
    /// Bulk density of the bed [kg/m³] (mass / (area × surface)).
    pub density: &'a (dyn Fn(&crate::bulk::System) -> f64 + Sync),
}

/// Compacts the bed `sys` (see the module docs); returns it in a solver, with the
/// platen as its last wall (inactive). `max_particle_density` bounds the stop.
pub fn compact(
    mut sys: crate::bulk::System,
    common: &BulkCommon,
    settings: &Compaction,
    bin: &Bin,
    max_particle_density: f64,
) -> Result<(Solver, CompactionRecord), Error> {
    let z0 = diagnostics::top_height(&sys) + bin.gap_m;
    let platen = sys.add_wall(Wall::plane(
        "platen",
        DVec3::new(0.0, 0.0, z0),
        -DVec3::Z,
        common.wall_material,
    ));
    let mut s = Solver::new(sys);
    s.progress_every_s = common.solver.progress_every_s;
    let density_before = (bin.density)(&s.system);
    let t0 = s.system.time_s;
    let max_stop = DENSEST_PACKING * max_particle_density;
    let p = Platen {
        index: platen,
        z0,
        max_stop,
    };
    let mut strokes = Vec::new();
    let mut stop = settings.target_bulk_density_kg_m3;
    loop {
        let mut stroke = one_stroke(&mut s, common, settings, bin, &p, stop)?;
        stroke.density_after_kg_m3 = (bin.density)(&s.system);
        let measured = stroke.density_after_kg_m3;
        strokes.push(stroke);
        match next_stroke(settings, strokes.len(), stop, measured, max_stop)
            .map_err(|e| Error::Invalid(format!("{}: compaction: {e}", common.name)))?
        {
            Next::Done => break,
            Next::Stroke(next) => stop = next,
        }
    }
    let record = CompactionRecord {
        settings: *settings,
        density_before_kg_m3: density_before,
        strokes,
        time_s: s.system.time_s - t0,
    };
    Ok((s, record))
}

/// The platen: its wall index, its height at creation [m] and the largest stop
/// density [kg/m³] (the densest packing).
struct Platen {
    index: usize,
    z0: f64,
    max_stop: f64,
}

fn platen_z(s: &Solver, platen: usize, z0: f64) -> f64 {
    z0 + s.system.walls[platen].offset.z
}

/// Moves the platen at `v` [m/s, +z up] until `done(platen height, system)` or
/// `max_steps`; returns the steps and the largest platen stress [Pa].
fn drive(
    s: &mut Solver,
    platen: usize,
    z0: f64,
    v: f64,
    area: f64,
    max_steps: u64,
    mut done: impl FnMut(f64, &crate::bulk::System) -> bool + Send,
) -> Result<(u64, f64), String> {
    s.system.walls[platen].set_motion(Motion::Velocity(DVec3::Z * v));
    let mut peak = 0.0f64;
    let steps = s
        .run_while(max_steps, |sys| {
            let w = &sys.walls[platen];
            peak = peak.max(w.force.z / area);
            !done(z0 + w.offset.z, sys)
        })
        .map_err(|e| e.to_string())?;
    s.system.walls[platen].set_motion(Motion::Fixed);
    if steps >= max_steps {
        return Err(format!("the platen did not arrive in {max_steps} steps"));
    }
    Ok((steps, peak))
}

/// One stroke: down to the stop density (error if the platen reaches the height of
/// the densest packing first), up until clear of the bed, re-settle.
fn one_stroke(
    s: &mut Solver,
    common: &BulkCommon,
    settings: &Compaction,
    bin: &Bin,
    p: &Platen,
    stop_density: f64,
) -> Result<Stroke, Error> {
    let (platen, z0, max_stop) = (p.index, p.z0, p.max_stop);
    let err = |e: String| Error::Invalid(format!("{}: compaction: {e}", common.name));
    let v = settings.platen_speed_m_s;
    let dt = s.system.setup.time_step_s;
    let mass: f64 = s.system.particles.mass.iter().sum();
    // The platen cannot go below the height of the densest packing of the bed.
    let h_floor = mass / (bin.area_m2 * max_stop);
    // Start one gap above the highest sphere.
    let top = diagnostics::top_height(&s.system);
    {
        let w = &mut s.system.walls[platen];
        w.offset = DVec3::new(0.0, 0.0, top + bin.gap_m - z0);
        w.active = true;
    }
    s.system.positions_at_build.clear();
    let steps_for = |dist: f64| (2.0 * dist.abs() / v / dt) as u64 + 1000;
    let check = ((1e-3 / dt) as u64).max(1);
    let mut k = 0u64;
    let density = bin.density;
    let (down, peak) = drive(
        s,
        platen,
        z0,
        -v,
        bin.area_m2,
        steps_for(top + bin.gap_m - h_floor),
        |z, sys| {
            k += 1;
            z <= h_floor || (k.is_multiple_of(check) && density(sys) >= stop_density)
        },
    )
    .map_err(err)?;
    if density(&s.system) < stop_density {
        return Err(err(format!(
            "the platen reached {:.4} m, the height of the densest packing of spheres, with \
             the bed at {:.1} kg/m³ below the stop density {stop_density:.1} kg/m³: the \
             target is not reachable",
            platen_z(s, platen, z0),
            density(&s.system)
        )));
    }
    let z_stop = platen_z(s, platen, z0);
    // Up until the platen is one gap above the highest sphere (the bed springs back
    // behind it); the top is checked every millisecond of simulated time.
    let mut k = 0u64;
    let gap = bin.gap_m;
    let (up, _) = drive(
        s,
        platen,
        z0,
        v,
        bin.area_m2,
        steps_for(top + gap - z_stop),
        move |z, sys| {
            k += 1;
            k.is_multiple_of(check) && z >= diagnostics::top_height(sys) + gap
        },
    )
    .map_err(err)?;
    s.system.walls[platen].active = false;
    let steps0 = s.system.step;
    crate::protocol::settle(s, common, bin.settle_min_s, common.solver.max_settle_time_s)?;
    Ok(Stroke {
        stop_density_kg_m3: stop_density,
        platen_z_m: z_stop,
        peak_stress_pa: peak,
        density_after_kg_m3: f64::NAN,
        steps: down + up + (s.system.step - steps0),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c() -> Compaction {
        Compaction {
            target_bulk_density_kg_m3: 700.0,
            tolerance: 0.02,
            platen_speed_m_s: 0.05,
        }
    }

    #[test]
    fn a_stroke_within_the_tolerance_ends_the_compaction() {
        // 2 % of 700 kg/m³ is 14 kg/m³.
        assert_eq!(next_stroke(&c(), 1, 700.0, 687.0, 900.0), Ok(Next::Done));
        assert_eq!(next_stroke(&c(), 1, 700.0, 713.0, 900.0), Ok(Next::Done));
    }

    #[test]
    fn the_next_stop_is_raised_by_the_spring_back() {
        // Stopped at 700, sprang back to 660: the next stop is 740.
        assert_eq!(
            next_stroke(&c(), 1, 700.0, 660.0, 900.0),
            Ok(Next::Stroke(740.0))
        );
    }

    #[test]
    fn an_unreachable_target_is_an_error_after_the_last_stroke_or_beyond_dense_packing() {
        let e = next_stroke(&c(), MAX_STROKES, 800.0, 660.0, 2000.0).unwrap_err();
        assert!(e.contains("5 strokes"), "{e}");
        let e = next_stroke(&c(), 1, 700.0, 500.0, 850.0).unwrap_err();
        assert!(
            e.contains("densest packing") && e.contains("not reachable"),
            "{e}"
        );
        let e = next_stroke(&c(), 1, 700.0, 720.0, 900.0).unwrap_err();
        assert!(e.contains("overshot"), "{e}");
    }

    #[test]
    fn densest_packing_is_keplers_value() {
        // π/(3√2) = 0.740480489… (Hales 2005).
        assert!((DENSEST_PACKING - 0.740_480_489).abs() < 1e-9);
    }
}
