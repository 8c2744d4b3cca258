//! Sealed uniaxial compression (the paper's Fig. 3 and Eq. 1): a steel cylinder is
//! filled, the bed settles, a platen descends at a constant rate; h0 is the platen
//! height when the axial stress first reaches the seating stress (or, with
//! `seating = "sustained"`, last rises through it before the target); loading continues
//! until the platen force reaches the target (300 N), then the platen rises at the
//! same rate until it leaves the sample (force back to zero); h1 is that height.
//! Axial strain ε = (h0 − h1)/h0 (paper Eq. 1).

use std::f64::consts::PI;

use glam::DVec3;
use serde::Serialize;

use super::config::{CompressionConfig, Seating};
use super::{fill, new_system, set_time_step, settle};
use crate::bulk::insert::{Region, Xoshiro256StarStar};
use crate::bulk::vtk::VtkSeries;
use crate::bulk::{Motion, Solver, Wall, clump, diagnostics};
use crate::error::Error;

/// One sample of the stress–strain curve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CurvePoint {
    /// Time since the platen started [s].
    pub time_s: f64,
    /// Platen height above the floor [m].
    pub platen_z_m: f64,
    /// (h0 − z)/h0 (NaN before h0 is known).
    pub strain: f64,
    /// Platen force / cylinder cross-section [Pa].
    pub stress_pa: f64,
    /// Platen force [N].
    pub force_n: f64,
    /// 0 approach, 1 loading, 2 unloading.
    pub phase: u8,
}

/// Outcome of one compression run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CompressionResult {
    /// Seed.
    pub seed: u64,
    /// Scale.
    pub scale: f64,
    /// Particles inserted (bodies: spheres, or clumps with `particles.aspect_ratio`).
    pub particles: usize,
    /// Time step [s].
    pub time_step_s: f64,
    /// Height at the seating stress [m].
    pub h0_m: f64,
    /// Height when the platen leaves the sample [m].
    pub h1_m: f64,
    /// Axial strain (h0 − h1)/h0 (paper Eq. 1: the residual strain).
    pub axial_strain: f64,
    /// Strain at the turning point of the stroke, (h0 − h)/h0 when the platen force
    /// first reaches the target ([`Self::recovered_strain`] is this less `axial_strain`).
    pub peak_strain: f64,
    /// Largest platen force [N].
    pub peak_force_n: f64,
    /// Load transmission at the peak: (floor force − particle weight) / platen force, the
    /// part of the platen load that reaches the floor rather than the cylinder wall
    /// (Janssen 1895: 1 without wall friction, falling with μ_w K H/D).
    pub load_transmission: f64,
    /// Target force at this scale [N].
    pub target_force_n: f64,
    /// Solid fraction of the sample at h0 (particle volume / (A·h0)).
    pub solid_fraction_h0: f64,
    /// Coordination number at the end of settling.
    pub coordination_settled: f64,
    /// Parallel bonds formed when the settled bed was loaded (law slot `bond`).
    #[serde(skip_serializing_if = "is_zero")]
    pub bonds_formed: u64,
    /// Bonds broken by the end of the test (stress, or the pair left the list).
    #[serde(skip_serializing_if = "is_zero")]
    pub bonds_broken: u64,
    /// Settling time [s].
    pub settle_time_s: f64,
    /// Steps in all.
    pub steps: u64,
    /// Wall-clock time [s].
    pub wall_time_s: f64,
    /// Stress–strain curve.
    #[serde(skip)]
    pub curve: Vec<CurvePoint>,
}

/// Index of the floor wall of the compression cell.
const FLOOR: usize = 0;

/// The cylinder, floor and parked platen with their loose random fill: the state
/// both the native run and the engine decks (`protocol::export`) start from.
pub(crate) struct Filled {
    /// The system after insertion (time step set).
    pub sys: crate::bulk::System,
    /// Index of the platen wall.
    pub platen: usize,
    /// Particles inserted.
    pub n: usize,
}

/// Builds the walls and inserts the fill of a compression test (seeded).
pub(crate) fn filled_cylinder(
    cfg: &CompressionConfig,
    seed: u64,
    scale: f64,
) -> Result<Filled, Error> {
    let c = &cfg.common;
    let (radius, height) = (0.5 * cfg.inner_diameter_m * scale, cfg.height_m * scale);
    let mut sys = new_system(c);
    let floor = sys.add_wall(Wall::plane("floor", DVec3::ZERO, DVec3::Z, c.wall_material));
    debug_assert_eq!(floor, FLOOR);
    sys.add_wall(Wall::cylinder(
        "cylinder",
        DVec3::ZERO,
        DVec3::Z,
        radius,
        height,
        c.wall_material,
    ));
    // Platen: a plane facing down, parked above the cylinder while filling.
    let platen = sys.add_wall(Wall::plane(
        "platen",
        DVec3::new(0.0, 0.0, height),
        -DVec3::Z,
        c.wall_material,
    ));
    set_time_step(&mut sys, c)?;
    // Loose random fill; settled solid fraction ≈ 0.6, so the fill is taller by 0.6/φ_insert.
    let fill_h = (cfg.sample_height_m * scale * 0.6 / c.solver.insert_fraction).min(height);
    let mut rng = Xoshiro256StarStar::seed(seed);
    let region = Region::Frustum {
        axis: DVec3::ZERO,
        z0: 0.0,
        r0: radius,
        z1: fill_h,
        r1: radius,
    };
    let n = fill(&mut sys, c, &region, &mut rng);
    Ok(Filled { sys, platen, n })
}

/// Mass fraction of the specimen passing a square-mesh sieve of aperture
/// `aperture_m` [m] (a dry sieve analysis of the fill, ISO 3310-1 test sieves):
/// a body passes by its width, 2r for a sphere and the member diameter for a
/// dimer (its intermediate dimension). The fill is the one [`run`] inserts at
/// this seed and scale (the sealed cell keeps every particle), so the value
/// costs an insertion, not a run.
pub fn specimen_passing(
    cfg: &CompressionConfig,
    seed: u64,
    scale: f64,
    aperture_m: f64,
) -> Result<f64, Error> {
    let Filled { sys, .. } = filled_cylinder(cfg, seed, scale)?;
    let p = &sys.particles;
    let (mut passing, mut total) = (0.0, 0.0);
    for i in 0..p.len() {
        // Clump members share the clump's volume; mass = ρ V.
        let rho = sys.setup.species[p.species[i] as usize]
            .material
            .density_kg_m3;
        let m = rho * clump::particle_volume_m3(&sys, i);
        total += m;
        if 2.0 * p.radius[i] < aperture_m {
            passing += m;
        }
    }
    if total <= 0.0 || !total.is_finite() {
        return Err(Error::Invalid(format!(
            "{}: the compression fill is empty, no sieve analysis",
            cfg.common.name
        )));
    }
    Ok(passing / total)
}

/// Runs the test. `vtk`: a series written during the run (settled state and every
/// curve sample ×10).
pub fn run(cfg: &CompressionConfig, seed: u64, scale: f64) -> Result<CompressionResult, Error> {
    run_with(cfg, seed, scale, None)
}

/// [`run`] with optional VTK output.
pub fn run_with(
    cfg: &CompressionConfig,
    seed: u64,
    scale: f64,
    mut vtk: Option<&mut VtkSeries>,
) -> Result<CompressionResult, Error> {
    let clock = std::time::Instant::now();
    let c = &cfg.common;
    if !(scale > 0.0 && scale <= 1.0) {
        return Err(Error::Invalid(format!("scale {scale} is outside (0, 1]")));
    }
    let (radius, height) = (0.5 * cfg.inner_diameter_m * scale, cfg.height_m * scale);
    let area = PI * radius * radius;
    let target = cfg.target_force_n * scale * scale;
    let seating = cfg.seating_stress_pa * area;
    let Filled { sys, platen, n } = filled_cylinder(cfg, seed, scale)?;
    let dt = sys.setup.time_step_s;
    let mut s = Solver::new(sys);
    s.progress_every_s = c.solver.progress_every_s;
    let settle_time = settle(&mut s, c, 0.05, c.solver.max_settle_time_s)?;
    let coordination_settled = diagnostics::Diagnostics::of(&s.system).coordination;
    // Bonded soil: the structure is cemented as settled, before the platen loads it.
    s.form_bonds();
    if let Some(v) = vtk.as_deref_mut() {
        v.frame(&s.system)?;
    }
    // Approach: start the platen 1 mm (or one skin) above the highest sphere.
    let top = diagnostics::top_height(&s.system);
    {
        let w = &mut s.system.walls[platen];
        w.offset = DVec3::new(0.0, 0.0, top + c.solver.skin_m.max(1e-3) - height);
        w.set_motion(Motion::Velocity(DVec3::new(0.0, 0.0, -cfg.rate_m_s)));
    }
    s.system.positions_at_build.clear();
    let platen_z = |s: &Solver| height + s.system.walls[platen].offset.z;
    let volume: f64 = (0..s.system.particles.len())
        .map(|i| clump::particle_volume_m3(&s.system, i))
        .sum();
    let record = ((cfg.record_every_s / dt).round() as u64).max(1);
    let weight: f64 = s.system.particles.mass.iter().sum::<f64>() * -s.system.setup.gravity.z;
    let (mut curve, mut h0, mut h1, mut peak) = (Vec::new(), f64::NAN, f64::NAN, 0.0f64);
    let mut transmission = f64::NAN;
    // Platen height when the target force is reached: the turning point of the stroke.
    let mut h_peak = f64::NAN;
    let mut phase = 0u8;
    let t_start = s.system.time_s;
    let sustained = cfg.seating == Seating::Sustained;
    let (mut f_prev, mut t_h0) = (0.0f64, f64::NAN);
    // Longest plausible run: the full stroke down and up, twice over.
    let max_steps = (4.0 * height / cfg.rate_m_s / dt) as u64 + 1000;
    let mut k = 0u64;
    let mut err = None;
    let mut frames = 0u64;
    while k < max_steps {
        if let Err(e) = s.step() {
            err = Some(e);
            break;
        }
        k += 1;
        let f = s.system.walls[platen].force.z; // particles push the platen up
        if f > peak {
            peak = f;
            // The floor (wall 0) is pushed down: its force on the particles is −force.z.
            transmission = (-s.system.walls[FLOOR].force.z - weight) / f;
        }
        let z = platen_z(&s);
        // h0: the first step at the seating force, or with `Seating::Sustained` the
        // last upward crossing before the target (docs/bulk.md, "Observables").
        let crossing = f >= seating && (h0.is_nan() || (sustained && f_prev < seating));
        if phase < 2 && crossing {
            (h0, t_h0, phase) = (z, s.system.time_s - t_start, 1);
        }
        f_prev = f;
        if phase == 1 && f >= target {
            phase = 2;
            h_peak = z;
            s.system.walls[platen].set_motion(Motion::Velocity(DVec3::new(0.0, 0.0, cfg.rate_m_s)));
        }
        let leaving = phase == 2 && f <= 0.0;
        if k.is_multiple_of(record)
            || leaving
            || (phase == 2 && curve.last().is_some_and(|p: &CurvePoint| p.phase == 1))
        {
            curve.push(CurvePoint {
                time_s: s.system.time_s - t_start,
                platen_z_m: z,
                strain: (h0 - z) / h0,
                stress_pa: f / area,
                force_n: f,
                phase,
            });
            frames += 1;
            if let Some(v) = vtk.as_deref_mut()
                && frames.is_multiple_of(10)
            {
                v.frame(&s.system)?;
            }
        }
        if leaving {
            h1 = z;
            break;
        }
    }
    if let Some(e) = err {
        return Err(Error::Invalid(format!("{}: {e}", c.name)));
    }
    if sustained {
        reread_strains(&mut curve, h0, t_h0);
    }
    if h0.is_nan() || h1.is_nan() {
        return Err(Error::Invalid(format!(
            "{}: the platen never {} (peak force {peak:.3} N, target {target:.3} N)",
            c.name,
            if h0.is_nan() {
                "reached the seating stress"
            } else {
                "left the sample"
            }
        )));
    }
    Ok(CompressionResult {
        seed,
        scale,
        particles: n,
        time_step_s: dt,
        h0_m: h0,
        h1_m: h1,
        axial_strain: (h0 - h1) / h0,
        peak_strain: (h0 - h_peak) / h0,
        peak_force_n: peak,
        load_transmission: transmission,
        target_force_n: target,
        solid_fraction_h0: volume / (area * h0),
        coordination_settled,
        bonds_formed: s.system.bonds_formed,
        bonds_broken: crate::bulk::bonds::counts(&s.system).broken,
        settle_time_s: settle_time,
        steps: s.system.step,
        wall_time_s: clock.elapsed().as_secs_f64(),
        curve,
    })
}

/// With a sustained seating, h0 is known only at the turning point: samples
/// before it are the approach (phase 0, strain NaN), the rest get (h0 − z)/h0.
fn reread_strains(curve: &mut [CurvePoint], h0: f64, t_h0: f64) {
    for p in curve {
        if p.time_s < t_h0 {
            (p.phase, p.strain) = (0, f64::NAN);
        } else {
            p.strain = (h0 - p.platen_z_m) / h0;
        }
    }
}

impl CompressionResult {
    /// Recovered (elastic) strain: peak less residual, the spring-back on unloading.
    pub fn recovered_strain(&self) -> f64 {
        self.peak_strain - self.axial_strain
    }
}

fn is_zero(n: &u64) -> bool {
    *n == 0
}

/// The curve as CSV (SI units).
pub fn curve_csv(curve: &[CurvePoint]) -> String {
    let mut s = String::from("time_s,platen_z_m,strain,stress_pa,force_n,phase\n");
    for p in curve {
        s += &format!(
            "{:e},{:e},{:e},{:e},{:e},{}\n",
            p.time_s, p.platen_z_m, p.strain, p.stress_pa, p.force_n, p.phase
        );
    }
    s
}

/// Fractions of the target stress at which [`strain_at_stress`] is reported.
pub const STRESS_FRACTIONS: [f64; 3] = [0.25, 0.5, 0.75];

/// Strain where the loading branch (phase 1) first reaches `stress_pa`, linear
/// between the two recorded points around the crossing; NaN when it never does.
pub fn strain_at_stress(curve: &[CurvePoint], stress_pa: f64) -> f64 {
    let loading: Vec<&CurvePoint> = curve.iter().filter(|p| p.phase == 1).collect();
    for w in loading.windows(2) {
        let (a, b) = (w[0], w[1]);
        if a.stress_pa < stress_pa && b.stress_pa >= stress_pa {
            let t = (stress_pa - a.stress_pa) / (b.stress_pa - a.stress_pa);
            return a.strain + t * (b.strain - a.strain);
        }
    }
    match loading.first() {
        Some(p) if p.stress_pa >= stress_pa => p.strain,
        _ => f64::NAN,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(strain: f64, stress_pa: f64, phase: u8) -> CurvePoint {
        CurvePoint {
            time_s: 0.0,
            platen_z_m: 0.0,
            strain,
            stress_pa,
            force_n: 0.0,
            phase,
        }
    }

    #[test]
    fn strain_at_stress_interpolates_the_first_loading_crossing() {
        // Linear loading σ = 100 kPa × ε up to ε = 0.3, then unloading back through
        // the same stresses: the reading is on the loading branch only.
        let mut c: Vec<CurvePoint> = (0..=30)
            .map(|k| point(0.01 * k as f64, 1e3 * k as f64, 1))
            .collect();
        c.extend(
            (0..=30)
                .rev()
                .map(|k| point(0.25 + 0.0017 * k as f64, 1e3 * k as f64, 2)),
        );
        for s in [2.5e3, 10e3, 15.3e3, 29e3] {
            assert!((strain_at_stress(&c, s) - s / 1e5).abs() < 1e-12, "{s}");
        }
        assert!(strain_at_stress(&c, 31e3).is_nan());
        assert_eq!(strain_at_stress(&c[5..], 1e3), 0.05);
    }
}
