//! The dense-compression throughput case of `bench compression`: the confined
//! uniaxial compression of a settled bed with the EEPA `liggghts` variant, run by
//! the Rust solver and by LIGGGHTS 3.8.0 `edinburgh` on the same particles (after
//! `in.bulk_compress` of the LIGGGHTS note, `liggghts-edinburgh.md` §3).
//!
//! * bed: `n_side`² × `layers` spheres (r = 2.5 mm, ρ = 1251, E = 3.588 MPa,
//!   ν = 0.38) on a jittered lattice (spacing 6 mm) in a square box of four planes
//!   and a floor, settled by the Rust solver with the Hertz law of [`super::settle`]
//!   (not timed); the settled positions, at rest and without contact history, are
//!   the initial state of both engines;
//! * compression (timed): EEPA λp = 0.5, Δγ = 5 J/m², f0 = 0, n = X = 1.5, k1 from
//!   E*, linear-k1 damping with e = 0.5 in both directions, Mindlin tangential
//!   spring with μ = 0.5 on the total normal force, kept as the total tangential
//!   displacement as LIGGGHTS does, no rolling resistance
//!   (`pair_style gran model edinburgh tangential history`); a plane lid starts
//!   `lid_gap_m` above the highest sphere and descends at `lid_speed_m_s`;
//!   dt = 5e-6 s, skin 1.5 mm.

use std::path::Path;

use glam::DVec3;
use serde::Serialize;

use super::settle::{self, BenchRun};
use crate::bulk::insert::Xoshiro256StarStar;
use crate::bulk::{Motion, Solver, System, Wall};
use crate::contact::normal::{Adhesion, ContactRadius, Eepa, EepaVariant, Stiffness};
use crate::contact::{
    ContactLaw, Damping, DampingLaw, FrictionLimit, Material, NormalLaw, Rolling, Tangential,
    TangentialModel, TangentialSpring,
};
use crate::error::Error;

/// Parameters of the case.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DenseCompressionCase {
    /// Lattice points along x and y.
    pub n_side: usize,
    /// Lattice layers along z.
    pub layers: usize,
    /// Lattice spacing [m] (the box side is `n_side·spacing_m`).
    pub spacing_m: f64,
    /// Radius [m].
    pub radius_m: f64,
    /// Jitter amplitude [m].
    pub jitter_m: f64,
    /// Seed of the jitter.
    pub seed: u64,
    /// Settling steps (Hertz, dt 5e-5 s; not timed).
    pub settle_steps: u64,
    /// Compression steps (timed).
    pub steps: u64,
    /// Compression time step [s].
    pub time_step_s: f64,
    /// Skin [m].
    pub skin_m: f64,
    /// Lid speed [m/s].
    pub lid_speed_m_s: f64,
    /// Gap between the highest sphere top and the lid at the start [m].
    pub lid_gap_m: f64,
}

impl Default for DenseCompressionCase {
    fn default() -> Self {
        Self {
            n_side: 16,
            layers: 16,
            spacing_m: 6e-3,
            radius_m: 2.5e-3,
            jitter_m: 0.4e-3,
            seed: 20240601,
            settle_steps: 8000,
            steps: 6000,
            time_step_s: 5e-6,
            skin_m: 1.5e-3,
            lid_speed_m_s: 0.1,
            lid_gap_m: 0.2e-3,
        }
    }
}

/// G = 1.3 MPa, ν = 0.38 (E = 3.588 MPa), ρ = 1251 kg/m³.
pub fn material() -> Material {
    Material::from_shear_modulus(1.3e6, 0.38, 1251.0)
}

/// LIGGGHTS `edinburgh tangential history` with the parameters of `in.bulk_compress`.
pub fn law() -> ContactLaw {
    ContactLaw {
        normal: NormalLaw::Eepa(Eepa {
            variant: EepaVariant::Liggghts,
            k1: Stiffness::FromModulus,
            lambda_p: 0.5,
            n: 1.5,
            x: 1.5,
            f0_n: 0.0,
            adhesion: Adhesion::SurfaceEnergy(5.0),
            contact_radius: ContactRadius::Geometric,
        }),
        damping: Damping {
            normal: DampingLaw::LinearK1,
            tangential: DampingLaw::LinearK1,
            restitution: 0.5,
            coefficient_ns_m: 0.0,
            limit_force: true,
        },
        tangential: Tangential {
            model: TangentialModel::Mindlin,
            friction: 0.5,
            stiffness_factor: 0.0,
            friction_limit: FrictionLimit::TotalNormal,
            // `tangential history` keeps the total displacement (docs/engines.md, B8).
            spring: TangentialSpring::TotalDisplacement,
        },
        rolling: Rolling::default(),
        capillary: None,
        bond: None,
    }
}

fn side(c: &DenseCompressionCase) -> f64 {
    c.n_side as f64 * c.spacing_m
}

fn system_with(c: &DenseCompressionCase, law: ContactLaw, dt: f64, skin: f64) -> System {
    super::settle::open_box(c.radius_m, material(), law, dt, skin, side(c))
}

/// Settles the lattice with the Hertz law of the settle case (deterministic,
/// whatever the thread count); returns the sphere centres.
pub fn settled_bed(c: &DenseCompressionCase) -> Result<Vec<DVec3>, Error> {
    let mut sys = system_with(c, settle::law(TangentialSpring::Incremental), 5e-5, 1e-3);
    let mut rng = Xoshiro256StarStar::seed(c.seed);
    let mut j = || (2.0 * rng.uniform() - 1.0) * c.jitter_m;
    for k in 0..c.layers {
        for jj in 0..c.n_side {
            for i in 0..c.n_side {
                let base =
                    DVec3::new(i as f64 + 0.5, jj as f64 + 0.5, k as f64 + 0.5) * c.spacing_m;
                sys.add_particle(0, base + DVec3::new(j(), j(), j()));
            }
        }
    }
    let mut s = Solver::new(sys);
    s.run(c.settle_steps)
        .map_err(|e| Error::Invalid(format!("dense compression bed: {e}")))?;
    Ok(s.system.particles.position)
}

/// Height of the lid at the start: highest sphere top + gap.
pub fn lid_start(c: &DenseCompressionCase, bed: &[DVec3]) -> f64 {
    bed.iter().map(|x| x.z).fold(f64::NEG_INFINITY, f64::max) + c.radius_m + c.lid_gap_m
}

/// The compression system: the bed at rest, five walls and the descending lid (last wall).
pub fn system(c: &DenseCompressionCase, bed: &[DVec3]) -> System {
    let mut sys = system_with(c, law(), c.time_step_s, c.skin_m);
    let z = lid_start(c, bed);
    sys.add_wall(
        Wall::plane("lid", DVec3::new(0.0, 0.0, z), -DVec3::Z, material())
            .with_motion(Motion::Velocity(DVec3::new(0.0, 0.0, -c.lid_speed_m_s))),
    );
    for x in bed {
        sys.add_particle(0, *x);
    }
    sys
}

/// Runs the compression natively on a local pool of `threads`; also returns the
/// final lid force [N] (force of the particles on the lid, upwards positive).
pub fn run_native(
    c: &DenseCompressionCase,
    bed: &[DVec3],
    threads: usize,
) -> Result<(BenchRun, f64), Error> {
    let mut s = Solver::new(system(c, bed));
    let run = super::settle::timed_run(&mut s, c.steps, threads, "dense compression")?;
    let lid = s.system.walls.last().map(|w| w.force.z).unwrap_or(f64::NAN);
    Ok((run, lid))
}

/// LIGGGHTS `read_data` file of the bed (atom_style granular: id type diameter density x y z).
pub fn liggghts_data(c: &DenseCompressionCase, bed: &[DVec3]) -> String {
    let l = side(c);
    let density = material().density_kg_m3;
    super::export::read_data(
        "dense compression bench",
        1,
        DVec3::splat(-0.001),
        DVec3::new(l + 0.001, l + 0.001, lid_start(c, bed) + 0.01),
        bed.iter().map(|&x| (x, c.radius_m, density)),
    )
}

/// A square lid (two triangles) at z = 0, 1 cm wider than the box on every side.
pub fn lid_stl(c: &DenseCompressionCase) -> String {
    let (a, b) = (-0.01, side(c) + 0.01);
    let p = |x: f64, y: f64| DVec3::new(x, y, 0.0);
    crate::bulk::stl::to_ascii(
        "lid",
        &[[p(a, a), p(b, a), p(b, b)], [p(a, a), p(b, b), p(a, b)]],
    )
}

/// The deck (after `in.bulk_compress` of the note, reading the bed from `data.compress`).
pub fn liggghts_deck(c: &DenseCompressionCase, bed: &[DVec3]) -> String {
    let m = material();
    format!(
        "# dense compression bench, written by dem-xcheck (after liggghts-decks/in.bulk_compress)
atom_style   granular
atom_modify  map array
boundary     f f f
newton       off
communicate  single vel yes
units        si
soft_particles yes
processors   * * 1
read_data    data.compress
neighbor     {skin} bin
neigh_modify delay 0
fix m1  all property/global youngsModulus peratomtype {e}
fix m2  all property/global poissonsRatio peratomtype {nu}
fix m3  all property/global coefficientRestitution peratomtypepair 1 0.5
fix m4  all property/global coefficientFriction peratomtypepair 1 0.5
fix m5  all property/global UnloadingStiffness peratomtypepair 1 2.0
fix m6  all property/global coefficientAdhesionStiffness peratomtypepair 1 0.0
fix m7  all property/global pullOffForce peratomtypepair 1 0.0
fix m8  all property/global surfaceEnergy peratomtypepair 1 5.0
fix m9  all property/global overlapExponent scalar 1.5
fix m10 all property/global adhesionExponent scalar 1.5
pair_style gran model edinburgh tangential history
pair_coeff * *
timestep {dt}
fix gravi all gravity 9.81 vector 0.0 0.0 -1.0
fix wz0 all wall/gran model edinburgh tangential history primitive type 1 zplane 0.0
fix wx0 all wall/gran model edinburgh tangential history primitive type 1 xplane 0.0
fix wx1 all wall/gran model edinburgh tangential history primitive type 1 xplane {l}
fix wy0 all wall/gran model edinburgh tangential history primitive type 1 yplane 0.0
fix wy1 all wall/gran model edinburgh tangential history primitive type 1 yplane {l}
fix lid all mesh/surface/stress file lid.stl type 1 move 0 0 {zlid}
fix wlid all wall/gran model edinburgh tangential history mesh n_meshes 1 meshes lid
fix mvlid all move/mesh mesh lid linear 0 0 -{v}
fix integr all nve/sphere
compute cn   all contact/atom
compute csum all reduce sum c_cn
variable zcm equal xcm(all,z)
variable coord equal c_csum/atoms
variable flid equal f_lid[3]
thermo_style custom step atoms ke v_zcm v_coord v_flid
thermo       {steps}
thermo_modify lost ignore norm no
run {steps}
",
        skin = c.skin_m,
        e = m.youngs_modulus_pa,
        nu = m.poisson_ratio,
        dt = c.time_step_s,
        l = side(c),
        zlid = lid_start(c, bed),
        v = c.lid_speed_m_s,
        steps = c.steps,
    )
}

/// Runs LIGGGHTS `edinburgh` on the bed in `dir`; also returns the final lid force [N].
pub fn run_liggghts(
    c: &DenseCompressionCase,
    bed: &[DVec3],
    ranks: usize,
    dir: &Path,
) -> Result<(BenchRun, f64), Error> {
    std::fs::create_dir_all(dir).map_err(|e| Error::Output {
        path: dir.to_path_buf(),
        message: e.to_string(),
    })?;
    super::write_file(&dir.join("data.compress"), &liggghts_data(c, bed))?;
    super::write_file(&dir.join("lid.stl"), &lid_stl(c))?;
    super::write_file(&dir.join("in.compress"), &liggghts_deck(c, bed))?;
    let text = settle::run_liggghts_timed(dir, "in.compress", ranks)?;
    parse_log(&text, ranks, bed.len(), c.steps).ok_or_else(|| {
        Error::Engine(format!(
            "no `Loop time` line in {}",
            dir.join(format!("log.np{ranks}")).display()
        ))
    })
}

/// Reads "Loop time of X on P procs" and the last thermo row (step atoms ke zcm coord flid).
pub fn parse_log(text: &str, ranks: usize, n: usize, steps: u64) -> Option<(BenchRun, f64)> {
    let loop_line = text.lines().find(|l| l.starts_with("Loop time of"))?;
    let loop_s: f64 = loop_line.split_whitespace().nth(3)?.parse().ok()?;
    let mut last = (f64::NAN, f64::NAN, f64::NAN);
    for l in text.lines() {
        let w: Vec<&str> = l.split_whitespace().collect();
        if w.len() == 6 && w[0] == steps.to_string() {
            last = (w[3].parse().ok()?, w[4].parse().ok()?, w[5].parse().ok()?);
        }
    }
    Some((
        BenchRun {
            engine: "liggghts".into(),
            cores: ranks,
            particles: n,
            steps,
            loop_s,
            particle_steps_per_s: n as f64 * steps as f64 / loop_s,
            z_cm_m: last.0,
            coordination: last.1,
            stages_s: None,
        },
        last.2,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deck_has_the_edinburgh_law_and_the_moving_lid() {
        let c = DenseCompressionCase::default();
        let bed = vec![
            DVec3::new(0.01, 0.01, 0.0025),
            DVec3::new(0.02, 0.01, 0.0025),
        ];
        let d = liggghts_deck(&c, &bed);
        assert!(d.contains("pair_style gran model edinburgh tangential history"));
        assert!(d.contains("move/mesh mesh lid linear 0 0 -0.1"));
        assert!((lid_start(&c, &bed) - (0.0025 + 2.5e-3 + 0.2e-3)).abs() < 1e-15);
        let log =
            "Loop time of 2.5 on 1 procs for 6000 steps with 2 atoms\n6000 2 1e-3 0.002 4.0 -3.5\n";
        let (r, f) = parse_log(log, 1, 2, 6000).unwrap();
        assert_eq!(r.loop_s, 2.5);
        assert_eq!((r.coordination, f), (4.0, -3.5));
    }
}
