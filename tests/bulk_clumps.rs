//! Rigid two-sphere clumps (`bulk::clump`) against closed forms: the free
//! symmetric top (conserved angular momentum, precession of the axis about L at
//! Ω = |L|/I⊥), a dimer dropped on a floor coming to rest flat on both members
//! (Hertz overlap of half the weight each), momentum balance of a collision, the
//! shaped fill (same count and mass as the spheres), bitwise determinism 1 vs 2
//! threads, and the configuration and deck errors. SI units throughout.

use std::f64::consts::PI;
use std::path::Path;

use dem_xcheck::bulk::clump::{self, Dimer};
use dem_xcheck::bulk::insert::{Region, Xoshiro256StarStar};
use dem_xcheck::bulk::{Setup, Solver, Species, System, Wall, timestep};
use dem_xcheck::contact::{ContactLaw, Material, Rolling};
use dem_xcheck::engine::EngineKind;
use dem_xcheck::engine::bulk::{compression_deck, deck_bulk};
use dem_xcheck::gap::effects::{BulkSetup, by_name};
use dem_xcheck::protocol::{self, config, export};
use glam::{DQuat, DVec3};

fn soil() -> Material {
    Material::from_shear_modulus(1.3e6, 0.38, 1251.0)
}

/// One species of member radius `r`, Hertz–Mindlin (e, μ) on both laws.
fn system(r: f64, e: f64, mu: f64, gravity: f64) -> System {
    let law = ContactLaw::hertz_mindlin(e, mu, Rolling::default());
    System::new(Setup {
        species: vec![Species {
            radius_m: r,
            material: soil(),
        }],
        particle_law: law,
        wall_law: law,
        gravity: DVec3::new(0.0, 0.0, -gravity),
        time_step_s: 1.0,
        skin_m: 2e-4,
    })
}

fn set_dt(sys: &mut System) -> f64 {
    let lim = timestep::limits(sys, 0.05, timestep::BULK_SAFETY);
    sys.setup.time_step_s = lim.allowed_s;
    lim.allowed_s
}

/// A dimer of two member spheres of radius `r`, centres 2h apart along the body x axis.
fn dimer(sys: &mut System, centre: DVec3, q: DQuat, r: f64, h: f64) -> usize {
    let m = 2.0 * soil().density_kg_m3 * 4.0 / 3.0 * PI * r.powi(3);
    let offsets = [DVec3::new(-h, 0.0, 0.0), DVec3::new(h, 0.0, 0.0)];
    clump::add(sys, 0, centre, q, &offsets, m, 0.0)
}

/// Moment of inertia [kg·m²] about a transverse axis through the midpoint of the
/// solid union of two spheres (radius r, centres at x = ±h, mass `mass`), by
/// summing discs: dI = ρ π a² (a²/4 + x²) dx, a² the larger cross-section.
fn transverse_inertia_by_discs(mass: f64, r: f64, h: f64) -> f64 {
    let n = 100_000;
    let dx = 2.0 * (h + r) / n as f64;
    let (mut v, mut i) = (0.0, 0.0);
    for k in 0..n {
        let x = -h - r + (k as f64 + 0.5) * dx;
        let a2 = (r * r - (x + h).powi(2))
            .max(r * r - (x - h).powi(2))
            .max(0.0);
        v += PI * a2 * dx;
        i += PI * a2 * (0.25 * a2 + x * x) * dx;
    }
    mass / v * i
}

fn axis(sys: &System, c: usize) -> DVec3 {
    let b = &sys.clumps.bodies[c];
    let p = &sys.particles.position;
    (p[b.first as usize + 1] - p[b.first as usize]).normalize()
}

#[test]
fn free_dimer_precesses_about_its_angular_momentum() {
    let (r, h) = (1e-3, 6e-4);
    let mut sys = system(r, 0.5, 0.5, 0.0);
    let q = DQuat::from_rotation_y(0.4);
    let c = dimer(&mut sys, DVec3::ZERO, q, r, h);
    let mass = 2.0 * sys.particles.mass[0];
    // Symmetric top: I⊥ of the solid union of the two spheres (uniform density,
    // the shared lens once), by discs along the axis.
    let i_perp = transverse_inertia_by_discs(mass, r, h);
    let l = DVec3::new(0.0, 0.0, 100.0 * i_perp); // Ω = |L|/I⊥ = 100 rad/s
    sys.clumps.bodies[c].angular_momentum = l;
    sys.clumps.bodies[c].velocity = DVec3::new(0.01, 0.0, 0.0);
    sys.setup.time_step_s = 1e-6;
    let a0 = axis(&sys, c);
    let mut s = Solver::new(sys);
    let steps = 50_000u64; // t = 0.05 s: 5 rad of precession
    s.run(steps).unwrap();
    let sys = &s.system;
    let t = steps as f64 * 1e-6;
    let b = &sys.clumps.bodies[c];
    // No torque: L exactly conserved; the centre drifts at V.
    assert_eq!(b.angular_momentum, l);
    assert!((b.position.x - 0.01 * t).abs() < 1e-12, "{}", b.position.x);
    // Rigid: the member distance stays 2h.
    let p = &sys.particles.position;
    assert!(((p[1] - p[0]).length() - 2.0 * h).abs() < 1e-15);
    // The axis keeps its angle to L and turns about L by Ω t (Goldstein, Classical
    // Mechanics, §5.6: free symmetric top).
    let a1 = axis(sys, c);
    assert!((a1.z - a0.z).abs() < 1e-6, "{} vs {}", a1.z, a0.z);
    let phi = |a: DVec3| a.y.atan2(a.x);
    let turned = (phi(a1) - phi(a0)).rem_euclid(2.0 * PI);
    let want = (100.0 * t).rem_euclid(2.0 * PI);
    assert!(
        (turned - want).abs() < 1e-4,
        "turned {turned} rad, Ω t = {want} rad"
    );
    // Members move with the clump's velocity field.
    let w = b.angular_velocity();
    let v1 = b.velocity + w.cross(p[1] - b.position);
    assert!((sys.particles.velocity[1] - v1).length() < 1e-15);
}

/// Hertz overlap of a sphere of radius r under load F on a wall of the same material.
fn hertz_overlap(load: f64, r: f64) -> f64 {
    let m = soil();
    let e_star = m.youngs_modulus_pa / (2.0 * (1.0 - m.poisson_ratio.powi(2)));
    (3.0 * load / (4.0 * e_star * r.sqrt())).powf(2.0 / 3.0)
}

#[test]
fn dimer_dropped_on_a_floor_rests_flat_on_both_members() {
    let (r, h) = (1.5e-3, 1e-3);
    let mut sys = system(r, 0.3, 0.5, 9.81);
    sys.add_wall(Wall::plane("floor", DVec3::ZERO, DVec3::Z, soil()));
    let c = dimer(
        &mut sys,
        DVec3::new(0.0, 0.0, 6e-3),
        DQuat::from_rotation_y(0.5),
        r,
        h,
    );
    set_dt(&mut sys);
    let mut s = Solver::new(sys);
    s.run_while(2_000_000, |sys| sys.time_s < 0.6).unwrap();
    let sys = &s.system;
    let tilt = axis(sys, c).z.abs().asin().to_degrees();
    assert!(tilt < 0.5, "axis tilted {tilt}°");
    let b = &sys.clumps.bodies[c];
    let weight = b.mass_kg * 9.81;
    // Each member carries half the weight: centre height r − δ(W/2).
    let want = r - hertz_overlap(0.5 * weight, r);
    assert!(
        (b.position.z - want).abs() < 1e-3 * r,
        "z {} vs {want}",
        b.position.z
    );
    assert!(
        (sys.walls[0].force.z + weight).abs() < 1e-3 * weight,
        "floor force {}",
        sys.walls[0].force.z
    );
    assert!(b.velocity.length() < 1e-4);
}

#[test]
fn colliding_dimers_conserve_momentum_and_never_pair_their_own_members() {
    let (r, h) = (1e-3, 5e-4);
    let mut sys = system(r, 0.5, 0.5, 0.0);
    let a = dimer(
        &mut sys,
        DVec3::new(-3e-3, 0.0, 0.0),
        DQuat::from_rotation_z(0.3),
        r,
        h,
    );
    let b = dimer(
        &mut sys,
        DVec3::new(3e-3, 4e-4, 0.0),
        DQuat::from_rotation_y(1.1),
        r,
        h,
    );
    sys.clumps.bodies[a].velocity = DVec3::new(0.5, 0.0, 0.0);
    sys.clumps.bodies[b].velocity = DVec3::new(-0.5, 0.05, 0.0);
    set_dt(&mut sys);
    let momentum = |sys: &System| {
        sys.clumps
            .bodies
            .iter()
            .fold(DVec3::ZERO, |acc, c| acc + c.velocity * c.mass_kg)
    };
    let p0 = momentum(&sys);
    let mut s = Solver::new(sys);
    let mut touched = 0;
    for _ in 0..4000 {
        s.run(1).unwrap();
        touched = touched.max(s.touching_pairs());
        for &(i, j) in &s.system.pair_contacts.pairs {
            let ci = s.system.clumps.of(i as usize);
            assert!(
                ci.is_none() || ci != s.system.clumps.of(j as usize),
                "pair ({i}, {j})"
            );
        }
    }
    assert!(touched > 0, "the dimers never touched");
    let p1 = momentum(&s.system);
    assert!((p1 - p0).length() < 1e-12 * p0.length(), "{p0} → {p1}");
    // The member arrays carry the same momentum as the clumps.
    let pm = (0..4).fold(DVec3::ZERO, |acc, i| {
        acc + s.system.particles.velocity[i] * s.system.particles.mass[i]
    });
    assert!((pm - p1).length() < 1e-12 * p0.length());
}

fn shaped_compression(aspect: f64) -> config::CompressionConfig {
    let mut cfg = config::load_compression(Path::new("fixtures/bulk/compression.toml")).unwrap();
    cfg.common.shape = Some(Dimer {
        aspect_ratio: aspect,
    });
    cfg
}

/// The seed paper's soil as dimers poured into a 40 mm box: positions after `steps`.
fn pour(threads: usize, steps: u64) -> (System, usize) {
    let mut c = shaped_compression(1.5).common;
    // Below the jamming of random sequential addition, so the whole count fits.
    c.solver.insert_fraction = 0.2;
    let mut sys = protocol::new_system(&c);
    sys.add_wall(Wall::plane("floor", DVec3::ZERO, DVec3::Z, c.wall_material));
    protocol::set_time_step(&mut sys, &c).unwrap();
    let region = Region::Box {
        min: DVec3::new(0.0, 0.0, 0.0),
        max: DVec3::new(0.06, 0.06, 0.05),
    };
    let mut rng = Xoshiro256StarStar::seed(7);
    let n = protocol::fill(&mut sys, &c, &region, &mut rng);
    // Stir: every clump thrown at up to 0.5 m/s and spun (deterministic), so the
    // short run has collisions and neighbour rebuilds.
    for (k, b) in sys.clumps.bodies.iter_mut().enumerate() {
        let u = |j: usize| ((k * 7 + j * 13) % 17) as f64 / 16.0 - 0.5;
        b.velocity = DVec3::new(u(0), u(1), u(2));
        b.angular_momentum = DVec3::new(u(3), u(4), u(5)) * 1e-9;
    }
    let mut s = Solver::new(sys);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| s.run(steps)).unwrap();
    assert!(s.touching_pairs() > 10, "{} touching", s.touching_pairs());
    (s.system, n)
}

#[test]
fn shaped_fill_keeps_count_and_mass_and_is_bit_identical_on_1_and_2_threads() {
    let (a, n) = pour(1, 600);
    let (b, _) = pour(2, 600);
    assert!(
        a.particles.len() > 1024,
        "{} members: too few for a parallel split",
        a.particles.len()
    );
    assert_eq!(a.particles.len(), 2 * n);
    assert_eq!(a.clumps.bodies.len(), n);
    for i in 0..a.particles.len() {
        assert_eq!(
            a.particles.position[i].to_array(),
            b.particles.position[i].to_array(),
            "member {i}"
        );
    }
    assert!(a.builds > 1, "{} builds", a.builds);
    // The spheres of the same fill: the count formula is the same and each dimer
    // carries the mass and volume of its sphere.
    let mut c = config::load_compression(Path::new("fixtures/bulk/compression.toml"))
        .unwrap()
        .common;
    c.solver.insert_fraction = 0.2;
    let mut spheres = protocol::new_system(&c);
    let region = Region::Box {
        min: DVec3::ZERO,
        max: DVec3::new(0.06, 0.06, 0.05),
    };
    let ns = protocol::fill(&mut spheres, &c, &region, &mut Xoshiro256StarStar::seed(7));
    assert_eq!(ns, n);
    let mass = |s: &System| s.particles.mass.iter().sum::<f64>();
    let rel = (mass(&a) - mass(&spheres)).abs() / mass(&spheres);
    // Same count, species drawn by the same fractions but a different sequence.
    assert!(
        rel < 0.15,
        "mass {} vs spheres {}",
        mass(&a),
        mass(&spheres)
    );
    let vol: f64 = (0..a.particles.len())
        .map(|i| clump::particle_volume_m3(&a, i))
        .sum();
    let vol_clumps: f64 = a.clumps.bodies.iter().map(|b| b.volume_m3).sum();
    assert!((vol - vol_clumps).abs() < 1e-12 * vol);
    let rho = c.species[0].material.density_kg_m3;
    assert!((mass(&a) - rho * vol).abs() < 1e-9 * mass(&a));
}

#[test]
fn aspect_ratio_is_validated_and_engine_decks_refuse_clumps() {
    let text = std::fs::read_to_string("fixtures/bulk/compression.toml").unwrap();
    let with = |a: &str| {
        text.replacen(
            "mass_fractions",
            &format!("aspect_ratio = {a}\nmass_fractions"),
            1,
        )
    };
    let e = config::parse_compression(&with("2.5"), Path::new("c.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("particles.aspect_ratio") && e.contains("c.toml"),
        "{e}"
    );
    let cfg = config::parse_compression(&with("1.5"), Path::new("c.toml")).unwrap();
    assert_eq!(cfg.common.shape, Some(Dimer { aspect_ratio: 1.5 }));
    assert_eq!(
        config::parse_compression(&with("1.0"), Path::new("c.toml"))
            .unwrap()
            .common
            .shape,
        None
    );
    // The packing carries the clumps: LIGGGHTS-PUBLIC has no `fix multisphere`, so its
    // deck refuses them; the YADE compression deck writes them as clumps.
    let p = export::compression_packing(&cfg, 1, 0.2).unwrap();
    assert!(p.has_clumps());
    let e = compression_deck(EngineKind::Liggghts, &cfg, "", 1, 0.2)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("particles.aspect_ratio") && e.contains("LIGGGHTS"),
        "{e}"
    );
    // YADE has no EEPA: its deck runs the elastic-limit twin of the CI soil.
    let cfg = config::load_compression(Path::new("fixtures/bulk/ci/compression_hertz_dimer.toml"))
        .unwrap();
    let (d, p) = compression_deck(EngineKind::Yade, &cfg, "", 1, 0.25).unwrap();
    let script = &d.files[0].1;
    assert!(
        script.contains("O.bodies.appendClumped(groups[k], discretization=160)"),
        "{script}"
    );
    assert!(script.contains("# DIFFERENCE: the Mindlin viscous damping"));
    let rows: Vec<Vec<f64>> = d.files[1]
        .1
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| l.split_whitespace().map(|w| w.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), p.len());
    assert_eq!(
        2 * p.bodies(),
        p.len(),
        "bodies are the clumps, as natively"
    );
    assert!(
        rows.iter().all(|r| r.len() == 5 && r[4] >= 0.0),
        "all dimers"
    );
    // Dimer closed forms at α = 1.5 (bulk::clump::Dimer): members of one clump are
    // consecutive, d = 2r(α − 1) = r apart, and each holds half the union
    // (2π/3)r³[4 − (1 + α)(2 − α)²] = (2π/3)·3.375·r³.
    for pair in rows.chunks(2) {
        let (a, b) = (&pair[0], &pair[1]);
        assert_eq!(a[4], b[4]);
        let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
        assert!((d - a[3]).abs() < 1e-12, "separation {d} vs r {}", a[3]);
    }
    for i in 0..p.len() {
        let half_union = PI / 3.0 * 3.375 * p.radius[i].powi(3);
        assert!((p.volume[i] - half_union).abs() < 1e-12 * half_union);
    }
}

/// The YADE repose deck writes spheres only: a clumped repose configuration is
/// refused with the field named.
#[test]
fn yade_repose_deck_refuses_clumps() {
    let path = Path::new("fixtures/bulk/ci/repose_cylinder_hertz.toml");
    let text = std::fs::read_to_string(path).unwrap().replacen(
        "mass_fractions",
        "aspect_ratio = 1.5\nmass_fractions",
        1,
    );
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("r.toml");
    std::fs::write(&cfg, text).unwrap();
    for kind in [EngineKind::Yade, EngineKind::Liggghts] {
        let e = deck_bulk(kind, &cfg, 1, 0.25).unwrap_err().to_string();
        assert!(e.contains("particles.aspect_ratio"), "{kind}: {e}");
    }
}

#[test]
fn particle_shape_effect_turns_the_soil_into_dimers_once() {
    let effect = by_name("particle_shape").expect("registered");
    let common = config::load_compression(Path::new("fixtures/bulk/compression.toml"))
        .unwrap()
        .common;
    let mut s = BulkSetup {
        common,
        coarse_graining: 1.0,
        speed_m_s: 0.02,
    };
    assert!(effect.apply_bulk(&mut s, &[1.6]));
    assert_eq!(s.common.shape, Some(Dimer { aspect_ratio: 1.6 }));
    assert!(
        !effect.apply_bulk(&mut s, &[1.8]),
        "a second shape must not stack"
    );
    // The member species follow the configured ones, with the dimer's member radius.
    let sys = protocol::new_system(&s.common);
    let n = s.common.species.len();
    assert_eq!(sys.setup.species.len(), 2 * n);
    for k in 0..n {
        let want = Dimer { aspect_ratio: 1.6 }.member_radius(s.common.species[k].radius_m);
        assert_eq!(sys.setup.species[n + k].radius_m, want);
    }
}
