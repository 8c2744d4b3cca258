//! The perf-settle throughput case (`/work/shared/notes/perf-settle/CASE.md`): 8000
//! spheres (r = 2.5 mm, ρ = 1251) on a jittered 20³ lattice settle in an open-top
//! 0.12 m box of five planes, Hertz–Mindlin with e = 0.4, μ = 0.55, dt = 5e-5 s,
//! skin 1 mm, 10 000 steps. The same particles are written as a LIGGGHTS data file
//! so that the engine runs the identical case (`in.settle`, adapted).

use std::path::Path;
use std::process::Command;
use std::time::Instant;

use glam::DVec3;
use serde::Serialize;

use crate::bulk::insert::Xoshiro256StarStar;
use crate::bulk::{Setup, Solver, Species, System, Wall, diagnostics};
use crate::contact::{ContactLaw, Material, Rolling, TangentialSpring};
use crate::error::Error;

/// Parameters of the case (defaults: CASE.md).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SettleCase {
    /// Lattice points per side.
    pub n_side: usize,
    /// Lattice spacing [m].
    pub spacing_m: f64,
    /// Radius [m].
    pub radius_m: f64,
    /// Jitter amplitude [m].
    pub jitter_m: f64,
    /// Seed of the jitter (our xoshiro256**, not Python's generator).
    pub seed: u64,
    /// Steps.
    pub steps: u64,
    /// Time step [s].
    pub time_step_s: f64,
    /// Skin [m].
    pub skin_m: f64,
    /// Tangential spring of the native law: incremental (CASE.md, YADE's Mindlin)
    /// or total displacement (LIGGGHTS `tangential history`, finding B8 of
    /// docs/engines.md), which `xcheck bench settle` runs beside LIGGGHTS.
    pub spring: TangentialSpring,
}

impl Default for SettleCase {
    fn default() -> Self {
        Self {
            n_side: 20,
            spacing_m: 6e-3,
            radius_m: 2.5e-3,
            jitter_m: 0.4e-3,
            seed: 20240601,
            steps: 10_000,
            time_step_s: 5e-5,
            skin_m: 1e-3,
            spring: TangentialSpring::Incremental,
        }
    }
}

/// E = 3.6e6 Pa, ν = 0.38, ρ = 1251 kg/m³.
pub fn material() -> Material {
    Material {
        youngs_modulus_pa: 3.6e6,
        poisson_ratio: 0.38,
        density_kg_m3: 1251.0,
    }
}

/// Hertz, Mindlin no-slip k_t with the given spring, Tsuji damping in both directions
/// from e = 0.4, Coulomb μ = 0.55 on the total normal force (LIGGGHTS `hertz
/// tangential history` with `TotalDisplacement`, YADE Mindlin with `Incremental`).
pub fn law(spring: TangentialSpring) -> ContactLaw {
    let mut law = ContactLaw::hertz_mindlin(0.4, 0.55, Rolling::default());
    law.tangential.spring = spring;
    law
}

/// A box of one species of `radius_m`: an open-top square container of side
/// `side_m` made of five planes of the particles' `material` (x = 0, x = l,
/// y = 0, y = l, z = 0), gravity −9.81 m/s² along z, the same `law` for particle
/// and wall contacts (the container of perf-settle CASE.md).
pub fn open_box(
    radius_m: f64,
    material: Material,
    law: ContactLaw,
    time_step_s: f64,
    skin_m: f64,
    side_m: f64,
) -> System {
    let mut sys = System::new(Setup {
        species: vec![Species { radius_m, material }],
        particle_law: law,
        wall_law: law,
        gravity: DVec3::new(0.0, 0.0, -9.81),
        time_step_s,
        skin_m,
    });
    let l = side_m;
    for (name, p, n) in [
        ("x0", DVec3::ZERO, DVec3::X),
        ("x1", DVec3::new(l, 0.0, 0.0), -DVec3::X),
        ("y0", DVec3::ZERO, DVec3::Y),
        ("y1", DVec3::new(0.0, l, 0.0), -DVec3::Y),
        ("z0", DVec3::ZERO, DVec3::Z),
    ] {
        sys.add_wall(Wall::plane(name, p, n, material));
    }
    sys
}

/// The initial state: lattice, jitter, five walls.
pub fn system(c: &SettleCase) -> System {
    let side = c.n_side as f64 * c.spacing_m;
    let contact_law = law(c.spring);
    let mut sys = open_box(
        c.radius_m,
        material(),
        contact_law,
        c.time_step_s,
        c.skin_m,
        side,
    );
    let mut rng = Xoshiro256StarStar::seed(c.seed);
    let mut j = || (2.0 * rng.uniform() - 1.0) * c.jitter_m;
    for k in 0..c.n_side {
        for jj in 0..c.n_side {
            for i in 0..c.n_side {
                let base =
                    DVec3::new(i as f64 + 0.5, jj as f64 + 0.5, k as f64 + 0.5) * c.spacing_m;
                let x = base + DVec3::new(j(), j(), j());
                sys.add_particle(0, x);
            }
        }
    }
    sys
}

/// One timed run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BenchRun {
    /// `rust` or `liggghts`.
    pub engine: String,
    /// Threads (Rust) or MPI ranks (LIGGGHTS).
    pub cores: usize,
    /// Particles.
    pub particles: usize,
    /// Steps.
    pub steps: u64,
    /// Loop wall time [s] (set-up excluded).
    pub loop_s: f64,
    /// N·steps / loop time.
    pub particle_steps_per_s: f64,
    /// Final centre-of-mass height [m].
    pub z_cm_m: f64,
    /// Final coordination number.
    pub coordination: f64,
    /// Per-stage wall time [s] (Rust only): integrate, walls, neighbour, pair forces, wall forces, gather.
    pub stages_s: Option<[f64; 7]>,
}

/// Runs the case natively on a local pool of `threads`.
pub fn run_native(c: &SettleCase, threads: usize, progress: bool) -> Result<BenchRun, Error> {
    let mut s = Solver::new(system(c));
    if progress {
        s.progress_every_s = Some(2.0);
    }
    timed_run(&mut s, c.steps, threads, "settle")
}

/// Runs `s` for `steps` on a local pool of `threads`: the loop's wall time (set-up
/// excluded) and the final state (`what` names the protocol in errors).
pub(crate) fn timed_run(
    s: &mut Solver,
    steps: u64,
    threads: usize,
    what: &str,
) -> Result<BenchRun, Error> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::Invalid(e.to_string()))?;
    let t = Instant::now();
    pool.install(|| s.run(steps))
        .map_err(|e| Error::Invalid(format!("{what}: {e}")))?;
    let loop_s = t.elapsed().as_secs_f64();
    let d = diagnostics::Diagnostics::of(&s.system);
    let n = s.system.particles.len();
    Ok(BenchRun {
        engine: "rust".into(),
        cores: threads,
        particles: n,
        steps,
        loop_s,
        particle_steps_per_s: n as f64 * steps as f64 / loop_s,
        z_cm_m: d.z_centre_of_mass_m,
        coordination: d.coordination,
        stages_s: Some(s.timers.seconds()),
    })
}

/// LIGGGHTS `read_data` file of the initial state (atom_style granular:
/// id type diameter density x y z).
pub fn liggghts_data(sys: &System, c: &SettleCase) -> String {
    let l = c.n_side as f64 * c.spacing_m;
    let p = &sys.particles;
    let atoms = (0..p.len()).map(|i| {
        let volume = 4.0 / 3.0 * std::f64::consts::PI * p.radius[i].powi(3);
        (p.position[i], p.radius[i], p.mass[i] / volume)
    });
    super::export::read_data(
        "settle throughput case",
        1,
        glam::DVec3::splat(-0.001),
        glam::DVec3::new(l + 0.001, l + 0.001, l + 0.02),
        atoms,
    )
}

/// The deck: `in.settle` of the note, with the box size and the step from `c`.
pub fn liggghts_deck(c: &SettleCase) -> String {
    let l = c.n_side as f64 * c.spacing_m;
    format!(
        "# settle throughput case, written by dem-xcheck (after perf-settle/in.settle)
atom_style   granular
atom_modify  map array
boundary     f f f
newton       off
communicate  single vel yes
units        si
soft_particles yes
processors   * * 1
read_data    data.settle
neighbor     {skin} bin
neigh_modify delay 0
fix m1 all property/global youngsModulus peratomtype 3.6e6
fix m2 all property/global poissonsRatio peratomtype 0.38
fix m3 all property/global coefficientRestitution peratomtypepair 1 0.4
fix m4 all property/global coefficientFriction peratomtypepair 1 0.55
pair_style gran model hertz tangential history
pair_coeff * *
timestep {dt}
fix wx0 all wall/gran model hertz tangential history primitive type 1 xplane 0.0
fix wx1 all wall/gran model hertz tangential history primitive type 1 xplane {l}
fix wy0 all wall/gran model hertz tangential history primitive type 1 yplane 0.0
fix wy1 all wall/gran model hertz tangential history primitive type 1 yplane {l}
fix wz0 all wall/gran model hertz tangential history primitive type 1 zplane 0.0
fix gravi  all gravity 9.81 vector 0.0 0.0 -1.0
fix integr all nve/sphere
compute cn   all contact/atom
compute csum all reduce sum c_cn
variable zcm equal xcm(all,z)
variable coord equal c_csum/atoms
thermo_style custom step atoms ke v_zcm v_coord
thermo       {steps}
thermo_modify lost ignore norm no
run {steps}
",
        skin = c.skin_m,
        dt = c.time_step_s,
        steps = c.steps
    )
}

/// Runs LIGGGHTS in `dir` (`liggghts`, or `mpirun --allow-run-as-root -np R liggghts`).
pub fn run_liggghts(c: &SettleCase, ranks: usize, dir: &Path) -> Result<BenchRun, Error> {
    std::fs::create_dir_all(dir).map_err(|e| Error::Output {
        path: dir.to_path_buf(),
        message: e.to_string(),
    })?;
    let sys = system(c);
    super::write_file(&dir.join("data.settle"), &liggghts_data(&sys, c))?;
    super::write_file(&dir.join("in.settle"), &liggghts_deck(c))?;
    let text = run_liggghts_timed(dir, "in.settle", ranks)?;
    parse_log(&text, ranks, sys.particles.len(), c.steps).ok_or_else(|| {
        Error::Engine(format!(
            "no `Loop time` line in {}",
            dir.join(format!("log.np{ranks}")).display()
        ))
    })
}

/// Reads "Loop time of X on P procs" and the last thermo row (step atoms ke zcm coord).
pub fn parse_log(text: &str, ranks: usize, n: usize, steps: u64) -> Option<BenchRun> {
    let loop_line = text.lines().find(|l| l.starts_with("Loop time of"))?;
    let loop_s: f64 = loop_line.split_whitespace().nth(3)?.parse().ok()?;
    let mut last = None;
    for l in text.lines() {
        let w: Vec<&str> = l.split_whitespace().collect();
        if w.len() == 5 && w[0] == steps.to_string() {
            last = Some((w[3].parse::<f64>().ok()?, w[4].parse::<f64>().ok()?));
        }
    }
    let (z_cm_m, coordination) = last.unwrap_or((f64::NAN, f64::NAN));
    Some(BenchRun {
        engine: "liggghts".into(),
        cores: ranks,
        particles: n,
        steps,
        loop_s,
        particle_steps_per_s: n as f64 * steps as f64 / loop_s,
        z_cm_m,
        coordination,
        stages_s: None,
    })
}

/// Runs the LIGGGHTS deck `deck` in `dir` on `ranks` MPI ranks (`mpirun` when > 1)
/// and returns the text of its log `log.np<ranks>`. `-screen none` with a mesh fix
/// crashes LIGGGHTS 3.8.0 (liggghts note §4), so the screen goes to /dev/null.
pub fn run_liggghts_timed(dir: &Path, deck: &str, ranks: usize) -> Result<String, Error> {
    let log = format!("log.np{ranks}");
    let mut cmd = if ranks > 1 {
        let mut m = Command::new("mpirun");
        m.args(["--allow-run-as-root", "-np", &ranks.to_string(), "liggghts"]);
        m
    } else {
        Command::new("liggghts")
    };
    cmd.current_dir(dir)
        .args(["-in", deck, "-log", &log, "-screen", "/dev/null"]);
    let out = cmd
        .output()
        .map_err(|e| Error::Engine(format!("liggghts not found or not runnable: {e}")))?;
    let text = std::fs::read_to_string(dir.join(&log)).unwrap_or_default();
    if !out.status.success() {
        let tail: Vec<&str> = text.lines().rev().take(10).collect();
        return Err(Error::Engine(format!(
            "liggghts failed ({}): {}",
            out.status,
            tail.into_iter().rev().collect::<Vec<_>>().join("\n")
        )));
    }
    Ok(text)
}
