//! The native tillage soil-bin run: bed preparation (insertion, settling, strike-off,
//! re-settling; saved as JSON and reused for every speed), then one pass per speed:
//! the tool (a translating mesh wall) enters at working depth, crosses the bin at
//! constant speed, is lifted out vertically at the same speed before the end wall,
//! and the soil settles for `settle_after_s` before the bed is measured.
//!
//! Coordinates: X along the travel direction (bin from x = 0 to L), Y across
//! (−W/2 … W/2, the tool on y = 0), Z up (floor at z = 0). `scale` multiplies every
//! length of the bin and of the tool; particle sizes are those of the soil times the
//! coarse-graining factor.

use std::time::Instant;

use glam::DVec3;
use serde::{Deserialize, Serialize};

use super::coarse::coarse_grain;
use super::compact::{self, CompactionRecord};
use super::config::TillageConfig;
use super::measure::{self, Grain, Profile};
use super::tool::Triangle;
use crate::bulk::insert::{Region, Xoshiro256StarStar};
use crate::bulk::vtk::VtkSeries;
use crate::bulk::{Motion, Solver, System, Wall, diagnostics};
use crate::error::Error;
use crate::protocol::config::BulkCommon;
use crate::protocol::{fill, new_system, set_time_step, settle};

/// Lengths of one run at its scale [m].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Geometry {
    /// Scale applied to the configuration.
    pub scale: f64,
    /// Coarse-graining factor.
    pub coarse_graining: f64,
    /// Bin length.
    pub length_m: f64,
    /// Bin width.
    pub width_m: f64,
    /// Nominal soil depth (strike-off height).
    pub depth_m: f64,
    /// Tool working depth below the undisturbed surface.
    pub tool_depth_m: f64,
    /// Measured section [x0, x1].
    pub measured_m: (f64, f64),
    /// Tip x where the tool is lifted out.
    pub lift_x_m: f64,
    /// Ditch threshold below the undisturbed surface.
    pub ditch_threshold_m: f64,
    /// Displacement above which a particle counts as disturbed.
    pub disturbed_threshold_m: f64,
    /// Largest particle diameter.
    pub d_max_m: f64,
    /// Smallest particle diameter.
    pub d_min_m: f64,
}

impl Geometry {
    /// The geometry of `cfg` at `scale` with the coarse-grained soil `soil`.
    pub fn new(cfg: &TillageConfig, soil: &BulkCommon, scale: f64) -> Self {
        let d: Vec<f64> = soil.species.iter().map(|s| 2.0 * s.radius_m).collect();
        let d_max = d.iter().cloned().fold(0.0, f64::max);
        let d_min = d.iter().cloned().fold(f64::INFINITY, f64::min);
        let length = cfg.bin_length_m * scale;
        Self {
            scale,
            coarse_graining: cfg.coarse_graining,
            length_m: length,
            width_m: cfg.bin_width_m * scale,
            depth_m: cfg.soil_depth_m * scale,
            tool_depth_m: cfg.tool_depth_m * scale,
            measured_m: (cfg.measured_start * length, cfg.measured_end * length),
            lift_x_m: cfg.lift_at * length,
            // Threshold: the configured depth at this scale, but never below one
            // largest radius (the roughness of a settled surface of spheres).
            ditch_threshold_m: (cfg.ditch_threshold_m * scale).max(0.5 * d_max),
            disturbed_threshold_m: (cfg.disturbed_threshold_m * scale).max(0.5 * d_min),
            d_max_m: d_max,
            d_min_m: d_min,
        }
    }
}

/// A settled bed, saved once and reused for every speed.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Bed {
    /// Identifies the inputs (configuration, scale, coarse-graining, seed).
    pub key: String,
    /// Seed of the insertion.
    pub seed: u64,
    /// Geometry.
    pub geometry: Geometry,
    /// The settled state (walls: floor, sides, ends; no tool).
    pub system: System,
    /// Mean surface height of the settled bed [m].
    pub surface_z_m: f64,
    /// Bulk density of the bed: mass / (L·W·mean height of the bed surface) [kg/m³]
    /// ([`bulk_density`]).
    pub bulk_density_kg_m3: f64,
    /// Simulated settling time [s] (with the compaction strokes).
    pub settle_time_s: f64,
    /// Platen compaction, when configured (the platen is the bed's last wall,
    /// inactive).
    #[serde(default)]
    pub compaction: Option<CompactionRecord>,
    /// Wall-clock time of the preparation [s].
    pub wall_time_s: f64,
}

/// The key of a bed for `cfg` (soil and bin), `scale` and `seed`.
pub fn bed_key(cfg: &TillageConfig, scale: f64, seed: u64) -> String {
    use sha2::Digest;
    // The progress interval is output only, not an input of the bed.
    let mut common = cfg.common.clone();
    common.solver.progress_every_s = None;
    // "v2": the bulk density is measured from the mean surface height (not the
    // profile mean); beds saved before carry the old number.
    let text = serde_json::to_string(&(
        "v2",
        &common,
        cfg.bin_length_m,
        cfg.bin_width_m,
        cfg.soil_depth_m,
        cfg.coarse_graining,
        cfg.bed_settle_time_s,
        scale,
        seed,
        cfg.compaction,
    ))
    .unwrap_or_default();
    let h = sha2::Sha256::digest(text.as_bytes());
    h.iter().take(12).map(|b| format!("{b:02x}")).collect()
}

fn grains(sys: &System) -> Vec<Grain> {
    sys.particles
        .position
        .iter()
        .zip(&sys.particles.radius)
        .map(|(p, &r)| Grain {
            x: [p.x, p.y, p.z],
            r,
        })
        .collect()
}

fn bin_walls(sys: &mut System, g: &Geometry, c: &BulkCommon) {
    let m = c.wall_material;
    let w = 0.5 * g.width_m;
    sys.add_wall(Wall::plane("floor", DVec3::ZERO, DVec3::Z, m));
    sys.add_wall(Wall::plane(
        "side_y-",
        DVec3::new(0.0, -w, 0.0),
        DVec3::Y,
        m,
    ));
    sys.add_wall(Wall::plane(
        "side_y+",
        DVec3::new(0.0, w, 0.0),
        -DVec3::Y,
        m,
    ));
    sys.add_wall(Wall::plane("end_x0", DVec3::ZERO, DVec3::X, m));
    sys.add_wall(Wall::plane(
        "end_x1",
        DVec3::new(g.length_m, 0.0, 0.0),
        -DVec3::X,
        m,
    ));
}

/// Surface profile bins: about a quarter of the smallest diameter wide.
fn bins(g: &Geometry) -> usize {
    ((g.width_m / (0.25 * g.d_min_m)).round() as usize).max(8)
}

fn profile(sys: &System, g: &Geometry, x: f64) -> Profile {
    measure::surface_profile(
        &grains(sys),
        x,
        0.5 * g.d_max_m,
        (-0.5 * g.width_m, 0.5 * g.width_m),
        bins(g),
        0.0,
    )
}

/// Mean surface height of a profile, leaving out one largest diameter at each wall.
fn profile_mean(p: &Profile, g: &Geometry) -> f64 {
    let inner: Vec<f64> = p
        .y_m
        .iter()
        .zip(&p.z_m)
        .filter(|(y, _)| y.abs() < 0.5 * g.width_m - g.d_max_m)
        .map(|(_, z)| *z)
        .collect();
    inner.iter().sum::<f64>() / inner.len().max(1) as f64
}

/// Prepares the settled bed: random insertion (seeded) up to the height that settles
/// to about the soil depth, settling, strike-off of every particle whose centre
/// lies above the soil depth, a second settling and, when the configuration has a
/// target bulk density, platen compaction ([`compact::compact`]).
pub fn prepare_bed(cfg: &TillageConfig, scale: f64, seed: u64) -> Result<Bed, Error> {
    let clock = Instant::now();
    if !(scale > 0.0 && scale <= 1.0) {
        return Err(Error::Invalid(format!("scale {scale} is outside (0, 1]")));
    }
    let c = coarse_grain(&cfg.common, cfg.coarse_graining)?;
    let g = Geometry::new(cfg, &c, scale);
    if g.width_m < 4.0 * g.d_max_m || g.tool_depth_m < g.d_max_m {
        return Err(Error::Invalid(format!(
            "{}: scale {scale} leaves a bin {:.1} mm wide and a tool depth of {:.1} mm for \
             {:.1} mm particles (need width >= 4 d_max, depth >= d_max)",
            cfg.name,
            g.width_m * 1e3,
            g.tool_depth_m * 1e3,
            g.d_max_m * 1e3
        )));
    }
    let mut sys = new_system(&c);
    bin_walls(&mut sys, &g, &c);
    set_time_step(&mut sys, &c)?;
    // Settled solid fraction ≈ 0.6: fill 0.6/φ_insert (+10 %) times the depth.
    let fill_h = g.depth_m * 1.1 * 0.6 / c.solver.insert_fraction;
    let mut rng = Xoshiro256StarStar::seed(seed);
    let w = 0.5 * g.width_m;
    fill(
        &mut sys,
        &c,
        &Region::Box {
            min: DVec3::new(0.0, -w, 0.0),
            max: DVec3::new(g.length_m, w, fill_h),
        },
        &mut rng,
    );
    let mut s = Solver::new(sys);
    s.progress_every_s = c.solver.progress_every_s;
    let mut t_settle = settle(
        &mut s,
        &c,
        cfg.bed_settle_time_s,
        c.solver.max_settle_time_s,
    )?;
    // Strike-off: rebuild the system from the particles below the soil depth (their
    // contact histories restart; the second settling rebuilds them).
    let old = s.system;
    let mut sys = new_system(&c);
    sys.setup.time_step_s = old.setup.time_step_s;
    bin_walls(&mut sys, &g, &c);
    crate::bulk::clump::transfer(&old, &mut sys, |x| x.z <= g.depth_m);
    let mut s = Solver::new(sys);
    s.progress_every_s = c.solver.progress_every_s;
    t_settle += settle(
        &mut s,
        &c,
        0.25 * cfg.bed_settle_time_s,
        c.solver.max_settle_time_s,
    )?;
    let sys = s.system;
    let bed = Bed {
        key: bed_key(cfg, scale, seed),
        seed,
        geometry: g,
        surface_z_m: bed_surface(&sys, &g),
        bulk_density_kg_m3: bulk_density(&sys, &g),
        settle_time_s: t_settle,
        compaction: None,
        wall_time_s: clock.elapsed().as_secs_f64(),
        system: sys,
    };
    match &cfg.compaction {
        Some(settings) => compact_bed(cfg, bed, settings),
        None => Ok(bed),
    }
}

/// Compacts a settled bed by a platen to the target of `settings`
/// ([`compact::compact`]); the returned bed has the key of `cfg` (which should
/// carry these settings), its new surface and density, and the compaction record.
pub fn compact_bed(
    cfg: &TillageConfig,
    bed: Bed,
    settings: &compact::Compaction,
) -> Result<Bed, Error> {
    let clock = Instant::now();
    let c = coarse_grain(&cfg.common, cfg.coarse_graining)?;
    let g = bed.geometry;
    let density = |sys: &System| bulk_density(sys, &g);
    let bin = compact::Bin {
        area_m2: g.length_m * g.width_m,
        gap_m: c.solver.skin_m.max(0.5 * g.d_min_m),
        settle_min_s: 0.25 * cfg.bed_settle_time_s,
        density: &density,
    };
    let rho_max = c
        .species
        .iter()
        .map(|sp| sp.material.density_kg_m3)
        .fold(0.0, f64::max);
    let (s, rec) = compact::compact(bed.system, &c, settings, &bin, rho_max)?;
    let sys = s.system;
    Ok(Bed {
        key: bed_key(cfg, g.scale, bed.seed),
        seed: bed.seed,
        geometry: g,
        surface_z_m: bed_surface(&sys, &g),
        bulk_density_kg_m3: bulk_density(&sys, &g),
        settle_time_s: bed.settle_time_s + rec.time_s,
        compaction: Some(rec),
        wall_time_s: bed.wall_time_s + clock.elapsed().as_secs_f64(),
        system: sys,
    })
}

/// Mean surface height of a bed [m]: the mean of the profile means (walls left out)
/// at 9 cross-sections evenly along the bin.
pub fn bed_surface(sys: &System, g: &Geometry) -> f64 {
    let n = 9;
    (0..n)
        .map(|k| (k as f64 + 0.5) / n as f64 * g.length_m)
        .map(|x| profile_mean(&profile(sys, g, x), g))
        .sum::<f64>()
        / n as f64
}

/// Bulk density of a bed [kg/m³]: particle mass / (bin area × bed height), the bed
/// height being the mean height of the bed surface ([`measure::mean_surface_height`],
/// grid ¼ of the smallest diameter, one largest diameter from every wall left out).
pub fn bulk_density(sys: &System, g: &Geometry) -> f64 {
    let mass: f64 = sys.particles.mass.iter().sum();
    let m = g.d_max_m;
    let w = 0.5 * g.width_m;
    let height = measure::mean_surface_height(
        &grains(sys),
        (m, g.length_m - m),
        (-w + m, w - m),
        0.25 * g.d_min_m,
        0.0,
    );
    mass / (g.length_m * g.width_m * height)
}

/// One force / tracer sample.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sample {
    /// Time since the pass started [s].
    pub time_s: f64,
    /// Tool tip x [m].
    pub tip_x_m: f64,
    /// Draught: the soil's force on the tool against the travel direction [N].
    pub draught_n: f64,
    /// Vertical force of the soil on the tool, + up [N].
    pub vertical_n: f64,
    /// Lateral force [N].
    pub lateral_n: f64,
    /// Mean displacement (x, y, z) of each tracer region [m].
    pub tracers: Vec<[f64; 3]>,
}

/// A tracer region and its mean displacement after the pass.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Tracer {
    /// Centre x [m].
    pub x_m: f64,
    /// Box lower corner [m].
    pub lo_m: [f64; 3],
    /// Box upper corner [m].
    pub hi_m: [f64; 3],
    /// Particles in the box before the pass.
    pub particles: usize,
    /// Mean displacement after the pass (x, y, z) [m] (NaN when empty).
    pub displacement_m: [f64; 3],
}

/// A cross-section reading.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Section {
    /// Position [m].
    pub x_m: f64,
    /// Undisturbed surface there (the bed before the pass) [m].
    pub z0_m: f64,
    /// Ditch width [m].
    pub ditch_width_m: f64,
    /// Profile before the pass.
    pub before: Profile,
    /// Profile after the pass.
    pub after: Profile,
}

/// Physics of one pass (bit-reproducible for a fixed bed and seed).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PassMetrics {
    /// Speed [km/h].
    pub speed_kmh: f64,
    /// Speed [m/s] (`units::kmh_to_m_s`).
    pub speed_m_s: f64,
    /// Seed (bed and cross-sections).
    pub seed: u64,
    /// Geometry.
    pub geometry: Geometry,
    /// Time step [s].
    pub time_step_s: f64,
    /// Steps of the pass.
    pub steps: u64,
    /// Settling time after the tool left [s].
    pub settle_after_s: f64,
    /// RMS particle speed when measured [m/s].
    pub rms_speed_at_measure_m_s: f64,
    /// Particles before / after; total mass before / after [kg].
    pub particles_before: usize,
    /// Particles after.
    pub particles_after: usize,
    /// Mass before [kg].
    pub mass_before_kg: f64,
    /// Mass after [kg].
    pub mass_after_kg: f64,
    /// Particles inside the bin at the end.
    pub particles_in_bin_after: usize,
    /// Undisturbed surface height (mean of the bed) [m].
    pub surface_z_m: f64,
    /// Ditch threshold [m].
    pub ditch_threshold_m: f64,
    /// Cross-sections.
    pub sections: Vec<Section>,
    /// Mean ditch width [m].
    pub ditch_width_mean_m: f64,
    /// Sample sd of the ditch widths [m].
    pub ditch_width_sd_m: f64,
    /// Mean draught over the measured section [N].
    pub draught_mean_n: f64,
    /// Sd of the draught samples over the measured section [N].
    pub draught_sd_n: f64,
    /// Mean vertical force over the measured section [N].
    pub vertical_mean_n: f64,
    /// Mean draught over the first / second half of the measured section [N].
    pub draught_halves_n: (f64, f64),
    /// Largest drift of the running mean of the draught over the second half of the
    /// measured section, relative to its final value.
    pub draught_running_mean_drift: f64,
    /// Ditch widths of the steady-check sections (`steady_sections` of them, not the
    /// reported ones) in the first / second half: (mean, sd) each.
    pub ditch_halves_m: Halves,
    /// Steady-state criterion: running-mean drift < 10 %.
    pub steady_draught: bool,
    /// Steady-state criterion (`ditch_halves` on the steady-check sections): the half
    /// means differ by at most the sum of their sds.
    pub steady_ditch: bool,
    /// Disturbed width (y-extent of particles of the measured section that moved more
    /// than the disturbed threshold) [m].
    pub disturbed_width_m: f64,
    /// Tracer regions.
    pub tracers: Vec<Tracer>,
    /// Force and tracer samples.
    pub samples: Vec<Sample>,
}

/// A pass with its timing.
#[derive(Debug, Clone, Serialize)]
pub struct PassResult {
    /// Physics.
    pub metrics: PassMetrics,
    /// Wall-clock time [s].
    pub wall_time_s: f64,
    /// Particle-steps per second.
    pub particle_steps_per_s: f64,
}

/// (mean, sd) of the ditch widths of the first and the second half [m].
pub type Halves = ((f64, f64), (f64, f64));

/// Steady-ditch criterion on sections (x, width) [m]: the mean widths of the
/// sections below and above `mid` differ by at most the sum of their sds (by at
/// most the sd of all sections when a half has one section; never less than
/// `threshold`; false when a half has none). Returns the halves' (mean, sd) and
/// the verdict.
fn ditch_halves(sections: &[(f64, f64)], mid: f64, threshold: f64) -> (Halves, bool) {
    let half = |first: bool| -> Vec<f64> {
        sections
            .iter()
            .filter(|s| (s.0 < mid) == first)
            .map(|s| s.1)
            .collect()
    };
    let (w1, w2) = (half(true), half(false));
    let (h1, h2) = (mean_sd(&w1), mean_sd(&w2));
    let steady = if w1.is_empty() || w2.is_empty() {
        false
    } else {
        let tol = if w1.len() > 1 && w2.len() > 1 {
            (h1.1 + h2.1).max(threshold)
        } else {
            let all: Vec<f64> = sections.iter().map(|s| s.1).collect();
            mean_sd(&all).1.max(threshold)
        };
        (h1.0 - h2.0).abs() <= tol
    };
    ((h1, h2), steady)
}

/// Cross-section positions: `n` random x in the measured section (seeded; the same
/// for every speed), stratified: one uniform random position in each of `n` equal
/// sub-intervals, so the sections spread over the section and both halves hold some.
pub fn cross_sections(g: &Geometry, n: usize, seed: u64) -> Vec<f64> {
    let mut rng =
        Xoshiro256StarStar::seed(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15).wrapping_add(7));
    let (a, b) = g.measured_m;
    // Keep half a largest diameter (the profile slab) inside the section.
    let (a, b) = (a + 0.5 * g.d_max_m, b - 0.5 * g.d_max_m);
    let w = (b - a) / n as f64;
    (0..n).map(|i| a + w * (i as f64 + rng.uniform())).collect()
}

/// Tracer boxes: `n` regions along the tool line, centres evenly spaced across the
/// measured section (150 mm in the paper's 1500 mm area; here the section length /
/// n), each half a spacing long, the tool width wide, from the surface down to the
/// working depth.
pub fn tracer_boxes(
    g: &Geometry,
    tool_width: f64,
    surface: f64,
    n: usize,
) -> Vec<([f64; 3], [f64; 3])> {
    let (a, b) = g.measured_m;
    let dx = (b - a) / n as f64;
    let half_len = (0.25 * dx).max(g.d_max_m);
    let half_w = (0.5 * tool_width).max(g.d_max_m);
    (0..n)
        .map(|i| {
            let x = a + (i as f64 + 0.5) * dx;
            (
                [x - half_len, -half_w, surface - g.tool_depth_m],
                [x + half_len, half_w, surface + g.d_max_m],
            )
        })
        .collect()
}

fn mean_sd(v: &[f64]) -> (f64, f64) {
    if v.is_empty() {
        (f64::NAN, f64::NAN)
    } else {
        measure::mean_sd(v)
    }
}

/// The tool triangles at scale, tip at the origin.
pub fn tool_triangles(cfg: &TillageConfig, scale: f64) -> Result<(Vec<Triangle>, f64), Error> {
    let (tris, width) = match &cfg.tool_stl {
        Some((path, unit)) => {
            let t = crate::bulk::stl::read(path, *unit)?;
            let ys: Vec<f64> = t.iter().flatten().map(|v| v.y).collect();
            let w = ys.iter().cloned().fold(f64::MIN, f64::max)
                - ys.iter().cloned().fold(f64::MAX, f64::min);
            (t, w)
        }
        None => (cfg.tool.triangles(), cfg.tool.width_m()),
    };
    let tris = tris
        .into_iter()
        .map(|t| [t[0] * scale, t[1] * scale, t[2] * scale])
        .collect();
    Ok((tris, width * scale))
}

/// The tool at the start of a pass: its tip one largest diameter before the bin
/// (x = −front − d_max), on the tool line (y = 0), `tool_depth_m` below the bed's
/// surface. The LIGGGHTS deck places it the same way.
#[derive(Debug, Clone)]
pub struct ToolStart {
    /// Triangles at the start position [m].
    pub placed: Vec<Triangle>,
    /// Tip position [m].
    pub start: DVec3,
    /// Tool width across the travel [m].
    pub width_m: f64,
    /// Lowest point of the tool relative to its tip [m] (≤ 0).
    pub bottom_m: f64,
}

/// The tool of `cfg` placed for a pass over `bed`.
pub fn tool_start(cfg: &TillageConfig, bed: &Bed) -> Result<ToolStart, Error> {
    let g = bed.geometry;
    let (tris, width_m) = tool_triangles(cfg, g.scale)?;
    let front = tris.iter().flatten().map(|p| p.x).fold(f64::MIN, f64::max);
    let bottom_m = tris.iter().flatten().map(|p| p.z).fold(f64::MAX, f64::min);
    let start = DVec3::new(-front - g.d_max_m, 0.0, bed.surface_z_m - g.tool_depth_m);
    let placed = tris
        .iter()
        .map(|t| [t[0] + start, t[1] + start, t[2] + start])
        .collect();
    Ok(ToolStart {
        placed,
        start,
        width_m,
        bottom_m,
    })
}

/// Runs one pass at `speed_kmh` over a copy of `bed`. `vtk`: frames every 20 samples.
pub fn run_pass(
    cfg: &TillageConfig,
    bed: &Bed,
    speed_kmh: f64,
    mut vtk: Option<&mut VtkSeries>,
) -> Result<PassResult, Error> {
    let clock = Instant::now();
    let g = bed.geometry;
    let v = crate::units::kmh_to_m_s(speed_kmh);
    if !(v.is_finite() && v > 0.0) {
        return Err(Error::Invalid(format!(
            "speed {speed_kmh} km/h is not positive"
        )));
    }
    let c = coarse_grain(&cfg.common, cfg.coarse_graining)?;
    let ToolStart {
        placed,
        start,
        width_m: tool_width,
        bottom_m: bottom,
    } = tool_start(cfg, bed)?;
    let (z_tip, x_tip0) = (start.z, start.x);
    let mut sys = bed.system.clone();
    let before = grains(&sys);
    let mass_before: f64 = sys.particles.mass.iter().sum();
    let n_before = sys.particles.len();
    let tool = sys.add_wall(
        Wall::mesh("tool", placed, c.wall_material).with_motion(Motion::Velocity(DVec3::X * v)),
    );
    let boxes = tracer_boxes(&g, tool_width, bed.surface_z_m, cfg.tracer_regions);
    let members: Vec<Vec<usize>> = boxes
        .iter()
        .map(|(lo, hi)| {
            (0..before.len())
                .filter(|&i| (0..3).all(|k| before[i].x[k] >= lo[k] && before[i].x[k] <= hi[k]))
                .collect()
        })
        .collect();
    let tracer_now = |sys: &System| -> Vec<[f64; 3]> {
        members
            .iter()
            .map(|m| {
                let mut d = [0.0; 3];
                for &i in m {
                    let p = sys.particles.position[i];
                    for (k, dk) in d.iter_mut().enumerate() {
                        *dk += (p[k] - before[i].x[k]) / m.len() as f64;
                    }
                }
                if m.is_empty() { [f64::NAN; 3] } else { d }
            })
            .collect()
    };
    let dt = sys.setup.time_step_s;
    let mut s = Solver::new(sys);
    s.progress_every_s = c.solver.progress_every_s;
    // Bonded soil (law slot `bond`): the settled bed is cemented before the tool enters.
    s.form_bonds();
    let record = ((cfg.record_every_s / dt).round() as u64).max(1);
    let t0 = s.system.time_s;
    let steps0 = s.system.step;
    let mut samples = Vec::new();
    // Phases: 0 travel, 1 lift, 2 settle.
    let mut phase = 0u8;
    let mut t_free = f64::NAN;
    let travel_time = (g.lift_x_m - x_tip0) / v;
    let lift_height = bed.surface_z_m + g.d_max_m - (z_tip + bottom) + 2.0 * g.d_max_m;
    let max_steps =
        ((travel_time + lift_height / v + cfg.settle_after_max_s) / dt * 1.2) as u64 + 100;
    let settle_time: f64;
    let mut k = 0u64;
    let mut frames = 0u64;
    loop {
        s.step()
            .map_err(|e| Error::Invalid(format!("{}: {e}", cfg.name)))?;
        k += 1;
        let w = &s.system.walls[tool];
        let tip = start + w.offset;
        match phase {
            0 if tip.x >= g.lift_x_m => {
                phase = 1;
                s.system.walls[tool].set_motion(Motion::Velocity(DVec3::Z * v));
            }
            1 if tip.z + bottom > bed.surface_z_m + 2.0 * g.d_max_m => {
                phase = 2;
                let w = &mut s.system.walls[tool];
                w.set_motion(Motion::Fixed);
                w.active = false;
                t_free = s.system.time_s;
            }
            _ => {}
        }
        if k.is_multiple_of(record) {
            let w = &s.system.walls[tool];
            samples.push(Sample {
                time_s: s.system.time_s - t0,
                tip_x_m: tip.x,
                draught_n: -w.force.x,
                vertical_n: w.force.z,
                lateral_n: w.force.y,
                tracers: tracer_now(&s.system),
            });
            frames += 1;
            if let Some(vt) = vtk.as_deref_mut()
                && frames.is_multiple_of(20)
            {
                vt.frame(&s.system)?;
            }
        }
        if phase == 2 {
            let since = s.system.time_s - t_free;
            if since >= cfg.settle_after_max_s
                || (since >= cfg.settle_after_s
                    && k.is_multiple_of(record)
                    && crate::protocol::rms_speed(&s.system) < c.solver.settle_velocity_m_s)
            {
                settle_time = since;
                break;
            }
        }
        if k >= max_steps {
            return Err(Error::Invalid(format!(
                "{}: the pass at {speed_kmh} km/h did not finish in {max_steps} steps (phase {phase})",
                cfg.name
            )));
        }
    }
    if let Some(vt) = vtk {
        vt.frame(&s.system)?;
    }
    let sys = &s.system;
    let after = grains(sys);
    // Forces over the measured section (tip inside it, travelling).
    let (a, b) = g.measured_m;
    let inside: Vec<&Sample> = samples
        .iter()
        .filter(|p| p.tip_x_m >= a && p.tip_x_m <= b && p.time_s <= travel_time)
        .collect();
    let dr: Vec<f64> = inside.iter().map(|p| p.draught_n).collect();
    let vz: Vec<f64> = inside.iter().map(|p| p.vertical_n).collect();
    let (draught_mean, draught_sd) = mean_sd(&dr);
    let half = dr.len() / 2;
    let halves = (mean_sd(&dr[..half]).0, mean_sd(&dr[half..]).0);
    // Running mean m(k) = mean of the first k samples; drift over the second half.
    let mut drift = 0.0f64;
    let mut acc = 0.0;
    let mut running = Vec::with_capacity(dr.len());
    for (i, x) in dr.iter().enumerate() {
        acc += x;
        running.push(acc / (i + 1) as f64);
    }
    if let Some(&last) = running.last() {
        for m in &running[half..] {
            drift = drift.max(((m - last) / last).abs());
        }
    } else {
        drift = f64::NAN;
    }
    // Ditch widths.
    let xs = cross_sections(&g, cfg.cross_sections, bed.seed);
    // A cross-section at x: the bed's profile gives the undisturbed surface z0.
    let read = |x: f64| {
        let before_p = profile(&bed.system, &g, x);
        let after_p = profile(sys, &g, x);
        let z0 = profile_mean(&before_p, &g);
        Section {
            x_m: x,
            z0_m: z0,
            ditch_width_m: measure::ditch_width(&after_p, z0, g.ditch_threshold_m, 0.0),
            before: before_p,
            after: after_p,
        }
    };
    let sections: Vec<Section> = xs.iter().map(|&x| read(x)).collect();
    let widths: Vec<f64> = sections.iter().map(|s| s.ditch_width_m).collect();
    let (wm, wsd) = mean_sd(&widths);
    // Steady-ditch check on its own, denser set of sections (same seed).
    let check: Vec<(f64, f64)> = cross_sections(&g, cfg.steady_sections, bed.seed)
        .into_iter()
        .map(|x| (x, read(x).ditch_width_m))
        .collect();
    let ((h1, h2), steady_ditch) = ditch_halves(&check, 0.5 * (a + b), g.ditch_threshold_m);
    // Disturbed width over the particles of the measured section.
    let sel: Vec<usize> = (0..before.len())
        .filter(|&i| before[i].x[0] >= a && before[i].x[0] <= b)
        .collect();
    let bsel: Vec<Grain> = sel.iter().map(|&i| before[i]).collect();
    let asel: Vec<Grain> = sel.iter().map(|&i| after[i]).collect();
    let disturbed = measure::disturbed_width(&bsel, &asel, g.disturbed_threshold_m);
    let final_d = tracer_now(sys);
    let tracers = boxes
        .iter()
        .zip(&members)
        .zip(final_d)
        .map(|(((lo, hi), m), d)| Tracer {
            x_m: 0.5 * (lo[0] + hi[0]),
            lo_m: *lo,
            hi_m: *hi,
            particles: m.len(),
            displacement_m: d,
        })
        .collect();
    let w = 0.5 * g.width_m;
    let in_bin = sys
        .particles
        .position
        .iter()
        .filter(|p| p.x >= 0.0 && p.x <= g.length_m && p.y.abs() <= w && p.z >= 0.0)
        .count();
    let steps = sys.step - steps0;
    let metrics = PassMetrics {
        speed_kmh,
        speed_m_s: v,
        seed: bed.seed,
        geometry: g,
        time_step_s: dt,
        steps,
        settle_after_s: settle_time,
        rms_speed_at_measure_m_s: crate::protocol::rms_speed(sys),
        particles_before: n_before,
        particles_after: sys.particles.len(),
        mass_before_kg: mass_before,
        mass_after_kg: sys.particles.mass.iter().sum(),
        particles_in_bin_after: in_bin,
        surface_z_m: bed.surface_z_m,
        ditch_threshold_m: g.ditch_threshold_m,
        sections,
        ditch_width_mean_m: wm,
        ditch_width_sd_m: wsd,
        draught_mean_n: draught_mean,
        draught_sd_n: draught_sd,
        vertical_mean_n: mean_sd(&vz).0,
        draught_halves_n: halves,
        draught_running_mean_drift: drift,
        ditch_halves_m: (h1, h2),
        steady_draught: drift < 0.1,
        steady_ditch,
        disturbed_width_m: disturbed,
        tracers,
        samples,
    };
    let wall = clock.elapsed().as_secs_f64();
    Ok(PassResult {
        particle_steps_per_s: (steps as f64 * n_before as f64) / wall.max(1e-9),
        metrics,
        wall_time_s: wall,
    })
}

/// Ditch widths of the undisturbed bed at the cross-sections of `seed` (zero for a
/// flat bed; used by the tests).
pub fn undisturbed_ditch_widths(cfg: &TillageConfig, bed: &Bed) -> Vec<f64> {
    let g = bed.geometry;
    cross_sections(&g, cfg.cross_sections, bed.seed)
        .iter()
        .map(|&x| {
            let p = profile(&bed.system, &g, x);
            measure::ditch_width(&p, profile_mean(&p, &g), g.ditch_threshold_m, 0.0)
        })
        .collect()
}

/// Kinetic energy of a bed (a settled bed is near zero).
pub fn kinetic_energy(bed: &Bed) -> f64 {
    diagnostics::kinetic_energy(&bed.system)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn geometry() -> Geometry {
        Geometry {
            scale: 1.0,
            coarse_graining: 1.0,
            length_m: 1.0,
            width_m: 0.3,
            depth_m: 0.2,
            tool_depth_m: 0.06,
            measured_m: (0.3, 0.8),
            lift_x_m: 0.9,
            ditch_threshold_m: 0.01,
            disturbed_threshold_m: 0.005,
            d_max_m: 0.005,
            d_min_m: 0.003,
        }
    }

    #[test]
    fn random_cross_sections_are_seeded_stratified_and_inside_the_section() {
        let g = geometry();
        let a = cross_sections(&g, 5, 1);
        assert_eq!(a, cross_sections(&g, 5, 1));
        assert_ne!(a, cross_sections(&g, 5, 2));
        let (lo, hi) = (0.3 + 0.0025, 0.8 - 0.0025);
        let w = (hi - lo) / 5.0;
        for (i, x) in a.iter().enumerate() {
            // One section in each fifth of the measured section (so both halves hold some).
            assert!(
                *x >= lo + i as f64 * w && *x < lo + (i + 1) as f64 * w,
                "{a:?}"
            );
        }
        assert!(a.windows(2).all(|p| p[0] < p[1]));
    }

    #[test]
    fn tracer_boxes_are_evenly_spaced_along_the_tool_line() {
        let g = geometry();
        let b = tracer_boxes(&g, 0.04, 0.2, 10);
        assert_eq!(b.len(), 10);
        let centres: Vec<f64> = b.iter().map(|(lo, hi)| 0.5 * (lo[0] + hi[0])).collect();
        for p in centres.windows(2) {
            assert!((p[1] - p[0] - 0.05).abs() < 1e-12);
        }
        assert!((b[0].0[1] + 0.02).abs() < 1e-12 && (b[0].1[1] - 0.02).abs() < 1e-12);
        assert!((b[0].0[2] - 0.14).abs() < 1e-12);
    }

    #[test]
    fn a_random_section_through_a_synthetic_trench_reads_its_width() {
        // A grid bed with a straight trench along the tool line (11 spheres of 5 mm
        // removed, a 55 mm gap): every random cross-section reads it to a bin width.
        let g = geometry();
        let r = 0.0025;
        let mut grains = Vec::new();
        for ix in 0..200 {
            for iy in -60..=60 {
                let y = iy as f64 * 2.0 * r;
                if y.abs() < 0.03 {
                    continue;
                }
                grains.push(Grain {
                    x: [ix as f64 * 2.0 * r, y, 0.2 - r],
                    r,
                });
            }
        }
        for x in cross_sections(&g, 5, 7) {
            let p = measure::surface_profile(&grains, x, r, (-0.15, 0.15), 300, 0.0);
            let w = measure::ditch_width(&p, 0.2, g.ditch_threshold_m, 0.0);
            assert!((w - 0.055).abs() <= 0.0011, "{x}: {w}");
        }
    }

    /// Half means 0.11 ± 0.01414 m on both sides: steady; a second half at 0.06 m
    /// differs by 0.05 m > 0.01414 + 0.01414: not steady; one section in a half: the
    /// sd of all sections; an empty half: not steady.
    #[test]
    fn ditch_halves_compare_the_half_means_with_their_spread() {
        let s = |w: [f64; 4]| [0.1, 0.2, 0.3, 0.4].into_iter().zip(w).collect::<Vec<_>>();
        let ((h1, h2), steady) = ditch_halves(&s([0.10, 0.12, 0.10, 0.12]), 0.25, 0.01);
        assert!((h1.0 - 0.11).abs() < 1e-12 && (h2.0 - 0.11).abs() < 1e-12);
        assert!((h1.1 - 0.02f64.sqrt() / 10.0).abs() < 1e-12, "{h1:?}");
        assert!(steady);
        assert!(!ditch_halves(&s([0.10, 0.12, 0.05, 0.07]), 0.25, 0.01).1);
        // A threshold above the difference keeps it steady.
        assert!(ditch_halves(&s([0.10, 0.12, 0.05, 0.07]), 0.25, 0.06).1);
        // One section below 0.15: tolerance = sd of all four, 0.02217 ≥ 0.11 − 0.10;
        // with 0.05 first, 0.03697 < 0.11 − 0.05.
        let ((a, b), steady) = ditch_halves(&s([0.10, 0.12, 0.08, 0.13]), 0.15, 0.01);
        assert!(
            (a.0 - 0.10).abs() < 1e-12 && (b.0 - 0.11).abs() < 1e-12,
            "{a:?} {b:?}"
        );
        assert!(steady);
        assert!(!ditch_halves(&s([0.05, 0.12, 0.08, 0.13]), 0.15, 0.01).1);
        assert!(!ditch_halves(&s([0.10, 0.12, 0.08, 0.13]), 0.05, 0.01).1);
    }
}
