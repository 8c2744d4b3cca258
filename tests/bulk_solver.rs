//! Bulk solver checks against closed forms: resting spheres (plane, STL mesh, cone
//! flank), elastic momentum/energy balance, and bitwise determinism 1 vs 2 threads.

use dem_xcheck::bulk::insert::{Region, Xoshiro256StarStar, insert};
use dem_xcheck::bulk::{Setup, Solver, Species, System, Wall, diagnostics, timestep};
use dem_xcheck::contact::normal::{Adhesion, ContactRadius, Eepa, EepaVariant, Stiffness};
use dem_xcheck::contact::{
    ContactLaw, Damping, DampingLaw, FrictionLimit, Material, NormalLaw, Rolling, RollingModel,
    Tangential, TangentialModel, TangentialSpring,
};
use glam::DVec3;

fn soil() -> Material {
    Material::from_shear_modulus(1.3e6, 0.38, 1251.0)
}

fn hertz(e: f64, mu: f64, rolling: Rolling) -> ContactLaw {
    ContactLaw::hertz_mindlin(e, mu, rolling)
}

fn eepa() -> ContactLaw {
    ContactLaw {
        normal: NormalLaw::Eepa(Eepa {
            variant: EepaVariant::Liggghts,
            k1: Stiffness::FromModulus,
            lambda_p: 0.543,
            n: 1.5,
            x: 1.75,
            f0_n: 0.0,
            adhesion: Adhesion::SurfaceEnergy(7.32),
            contact_radius: ContactRadius::Geometric,
        }),
        damping: Damping {
            normal: DampingLaw::LinearK1,
            tangential: DampingLaw::LinearK1,
            restitution: 0.4,
            ..Default::default()
        },
        tangential: Tangential {
            model: TangentialModel::Linear,
            friction: 0.55,
            stiffness_factor: 0.575,
            friction_limit: FrictionLimit::TotalNormal,
            spring: TangentialSpring::Incremental,
        },
        rolling: Rolling {
            model: RollingModel::Epsd2,
            friction: 0.35,
        },
        capillary: None,
        bond: None,
    }
}

fn system(radius: &[f64], law: ContactLaw, gravity: f64) -> System {
    let species = radius
        .iter()
        .map(|&r| Species {
            radius_m: r,
            material: soil(),
        })
        .collect();
    System::new(Setup {
        species,
        particle_law: law,
        wall_law: law,
        gravity: DVec3::new(0.0, 0.0, -gravity),
        time_step_s: 1.0,
        skin_m: 1e-3,
    })
}

fn set_dt(sys: &mut System) -> f64 {
    let lim = timestep::limits(sys, 0.05, timestep::BULK_SAFETY);
    sys.setup.time_step_s = lim.allowed_s;
    lim.allowed_s
}

/// k1 = (4/3)E*√R* against a wall of the same material (Hertz 1882).
fn hertz_overlap(load: f64, r: f64) -> f64 {
    let m = soil();
    let e_star = 1.0 / (2.0 * (1.0 - m.poisson_ratio.powi(2)) / m.youngs_modulus_pa);
    (load / (4.0 / 3.0 * e_star * r.sqrt())).powf(2.0 / 3.0)
}

#[test]
fn sphere_rests_on_a_plane_with_the_hertz_overlap() {
    let r = 2.5e-3;
    let mut sys = system(&[r], hertz(0.4, 0.5, Rolling::default()), 9.81);
    sys.add_wall(Wall::plane("floor", DVec3::ZERO, DVec3::Z, soil()));
    sys.add_particle(0, DVec3::new(0.0, 0.0, r + 1e-4));
    let dt = set_dt(&mut sys);
    let mut s = Solver::new(sys);
    s.run((0.15 / dt) as u64).unwrap();
    let m = s.system.particles.mass[0];
    let delta = r - s.system.particles.position[0].z;
    let want = hertz_overlap(m * 9.81, r);
    assert!(
        (delta / want - 1.0).abs() < 1e-3,
        "overlap {delta:e} vs Hertz {want:e}"
    );
    let fw = s.system.walls[0].force;
    assert!((fw.z / (-m * 9.81) - 1.0).abs() < 1e-3, "wall force {fw}");
}

#[test]
fn sphere_on_the_shared_edge_of_an_stl_mesh_is_counted_once() {
    let r = 2.5e-3;
    let stl = "solid sq\n facet normal 0 0 1\n  outer loop\n   vertex -0.01 -0.01 0\n   vertex 0.01 -0.01 0\n   vertex 0.01 0.01 0\n  endloop\n endfacet\n facet normal 0 0 1\n  outer loop\n   vertex -0.01 -0.01 0\n   vertex 0.01 0.01 0\n   vertex -0.01 0.01 0\n  endloop\n endfacet\nendsolid sq\n";
    let tris = dem_xcheck::bulk::stl::parse(stl.as_bytes(), 1.0).unwrap();
    let mut sys = system(&[r], hertz(0.4, 0.0, Rolling::default()), 9.81);
    sys.add_wall(Wall::mesh("square", tris, soil()));
    // On the diagonal: the closest point is on the shared edge of both triangles.
    sys.add_particle(0, DVec3::new(0.002, 0.002, r + 1e-4));
    let dt = set_dt(&mut sys);
    let mut s = Solver::new(sys);
    s.run((0.15 / dt) as u64).unwrap();
    let m = s.system.particles.mass[0];
    let delta = r - s.system.particles.position[0].z;
    let want = hertz_overlap(m * 9.81, r);
    assert!(
        (delta / want - 1.0).abs() < 1e-3,
        "overlap {delta:e} vs Hertz {want:e}"
    );
}

#[test]
fn sphere_rests_on_a_cone_flank_in_force_balance() {
    // Cone apex up, flank at θ = 20° to the horizontal; static friction 0.8 > tan θ and
    // EPSD2 rolling resistance μr = 0.6 > tan θ hold the sphere (Ai et al. 2011).
    let r = 2.5e-3;
    let theta = 20f64.to_radians();
    let roll = Rolling {
        model: RollingModel::Epsd2,
        friction: 0.6,
    };
    let mut sys = system(&[r], hertz(0.4, 0.8, roll), 9.81);
    let (h, rb) = (0.02, 0.02 / theta.tan());
    sys.add_wall(Wall::cone(
        "cone",
        DVec3::ZERO,
        DVec3::Z,
        rb,
        0.0,
        h,
        soil(),
    ));
    // Surface point at radius ρ0: z = h − ρ0 tanθ; outward surface normal (sinθ, 0, cosθ).
    let rho0 = 0.02;
    let surface = DVec3::new(rho0, 0.0, h - rho0 * theta.tan());
    let n_out = DVec3::new(theta.sin(), 0.0, theta.cos());
    sys.add_particle(0, surface + n_out * (r - hertz_overlap(1e-6, r)));
    let dt = set_dt(&mut sys);
    let mut s = Solver::new(sys);
    s.run((0.3 / dt) as u64).unwrap();
    let m = s.system.particles.mass[0];
    let x = s.system.particles.position[0];
    let delta = r - (x - surface).dot(n_out);
    let want = hertz_overlap(m * 9.81 * theta.cos(), r);
    assert!(
        (delta / want - 1.0).abs() < 2e-2,
        "overlap {delta:e} vs Hertz at mg cosθ {want:e}"
    );
    let fw = s.system.walls[0].force;
    assert!(
        (fw - DVec3::new(0.0, 0.0, -m * 9.81)).length() < 1e-3 * m * 9.81,
        "wall force {fw} vs weight {}",
        m * 9.81
    );
    assert!(s.system.particles.velocity[0].length() < 1e-4);
}

#[test]
fn elastic_gas_conserves_momentum_and_energy() {
    // No gravity, no walls, e = 1, no friction: Σmv exact to round-off; the energy
    // after all collisions equals the initial energy (Hertz is conservative).
    let mut sys = system(&[1.5e-3, 2.5e-3], hertz(1.0, 0.0, Rolling::default()), 0.0);
    let mut rng = Xoshiro256StarStar::seed(7);
    let region = Region::Box {
        min: DVec3::ZERO,
        max: DVec3::splat(0.03),
    };
    insert(&mut sys, &region, 60, &[0.5, 0.5], &mut rng, 1000);
    for v in sys.particles.velocity.iter_mut() {
        *v = DVec3::new(
            rng.uniform() - 0.5,
            rng.uniform() - 0.5,
            rng.uniform() - 0.5,
        ) * 0.4;
    }
    let dt = set_dt(&mut sys);
    let p0 = diagnostics::momentum(&sys);
    let e0 = diagnostics::kinetic_energy(&sys);
    let mut s = Solver::new(sys);
    s.run((0.02 / dt) as u64).unwrap();
    let p1 = diagnostics::momentum(&s.system);
    let e1 = diagnostics::kinetic_energy(&s.system);
    let scale: f64 = s.system.particles.mass.iter().sum::<f64>() * 0.2;
    assert!(
        (p1 - p0).length() < 1e-12 * scale,
        "momentum drift {}",
        (p1 - p0).length()
    );
    // Energy stored in contacts still touching is missing from KE; bound it loosely.
    assert!((e1 / e0 - 1.0).abs() < 5e-3, "energy {e0:e} → {e1:e}");
}

fn pour(threads: usize, law: ContactLaw) -> Vec<DVec3> {
    pour_with(threads, law, None).0
}

/// [`pour`] with a near-gap fraction of the pair stage; also returns the near-list
/// refreshes and the neighbour builds.
fn pour_with(threads: usize, law: ContactLaw, near: Option<f64>) -> (Vec<DVec3>, u64, u64) {
    let mut sys = system(&[1.5e-3, 2.5e-3], law, 9.81);
    let steel = Material::from_shear_modulus(7e10, 0.3, 7850.0);
    sys.add_wall(Wall::plane("floor", DVec3::ZERO, DVec3::Z, steel));
    sys.add_wall(Wall::cylinder(
        "tube",
        DVec3::ZERO,
        DVec3::Z,
        0.015,
        0.1,
        steel,
    ));
    let mut rng = Xoshiro256StarStar::seed(42);
    let region = Region::Frustum {
        axis: DVec3::ZERO,
        z0: 0.0,
        r0: 0.015,
        z1: 0.03,
        r1: 0.015,
    };
    insert(&mut sys, &region, 120, &[0.8, 0.2], &mut rng, 2000);
    for (k, v) in sys.particles.velocity.iter_mut().enumerate() {
        *v = DVec3::new(
            ((k * 37) % 11) as f64 - 5.0,
            ((k * 17) % 7) as f64 - 3.0,
            -2.0,
        ) * 0.05;
    }
    set_dt(&mut sys);
    let mut s = Solver::new(sys);
    if let Some(f) = near {
        s.set_near_gap_fraction(f).unwrap();
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| s.run(2500)).unwrap();
    assert!(
        s.system.builds > 1,
        "neighbour list must be rebuilt during the run"
    );
    assert!(s.touching_pairs() > 10);
    let p = s.system.particles.position.clone();
    (p, s.near_refreshes(), s.system.builds)
}

fn assert_same_bits(a: &[DVec3], b: &[DVec3]) {
    assert_eq!(a.len(), b.len());
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert_eq!(
            x.to_array().map(f64::to_bits),
            y.to_array().map(f64::to_bits),
            "particle {i}: {x} vs {y}"
        );
    }
}

#[test]
fn one_and_two_threads_give_bit_identical_positions() {
    assert_same_bits(&pour(1, eepa()), &pour(2, eepa()));
}

/// The laws `contact::batch` evaluates in vector lanes: on one thread the pair
/// stage adds each load to its particles in contact order, on two it stores the
/// loads and the gather sums them; both must give the same bits.
#[test]
fn one_and_two_threads_give_bit_identical_positions_with_the_batched_laws() {
    let mut hertz_mindlin = hertz(0.4, 0.5, Rolling::default());
    hertz_mindlin.tangential.spring = TangentialSpring::TotalDisplacement;
    let mut edinburgh = eepa();
    if let NormalLaw::Eepa(e) = &mut edinburgh.normal {
        e.x = 1.5;
    }
    edinburgh.tangential = hertz_mindlin.tangential;
    edinburgh.rolling = Rolling::default();
    for law in [hertz_mindlin, edinburgh] {
        assert!(dem_xcheck::contact::batch::batchable(&law), "{law:?}");
        assert_same_bits(&pour(1, law), &pour(2, law));
    }
}

/// The batched pair stage reads only the near list (pairs within a fraction of the
/// skin at its last refresh). A pair left out must not be missed: the near gap equal
/// to the skin (one refresh per build, every skin pair read) and a tenth of it (many
/// refreshes between builds) give the same bits, on one thread and on two.
#[test]
fn the_near_list_gives_the_bits_of_the_whole_skin_list() {
    let mut law = hertz(0.4, 0.5, Rolling::default());
    law.tangential.spring = TangentialSpring::TotalDisplacement;
    assert!(dem_xcheck::contact::batch::batchable(&law));
    let (whole, refreshes, builds) = pour_with(1, law, Some(1.0));
    assert!(
        refreshes >= builds,
        "{refreshes} refreshes, {builds} builds"
    );
    for (threads, fraction) in [(1, 0.1), (2, 0.1), (2, 0.03)] {
        let (near, refreshes, builds) = pour_with(threads, law, Some(fraction));
        assert!(
            refreshes > builds + 10,
            "a gap of {fraction} skin must be refreshed between builds: {refreshes} refreshes, {builds} builds"
        );
        assert_same_bits(&whole, &near);
    }
}

#[test]
fn a_near_gap_outside_the_skin_is_an_error() {
    let mut s = Solver::new(system(&[1.5e-3], hertz(0.4, 0.5, Rolling::default()), 9.81));
    for bad in [0.0, -0.1, 1.5, f64::NAN] {
        let e = s.set_near_gap_fraction(bad).unwrap_err().to_string();
        assert!(
            e.contains("near gap fraction") && e.contains("(0, 1]"),
            "{e}"
        );
    }
    assert!(s.set_near_gap_fraction(1.0).is_ok());
}

#[test]
fn sphere_squeezed_between_two_walls_is_held_by_friction() {
    // Two vertical planes squeeze the sphere by δ each; with μ·2F_n > mg it sticks and
    // the two walls carry its weight through friction, upwards on the sphere.
    let r = 1.5e-3;
    let mut sys = system(&[r], hertz(0.4, 0.5, Rolling::default()), 9.81);
    let d = 2e-5;
    sys.add_wall(Wall::plane(
        "left",
        DVec3::new(-(r - d), 0.0, 0.0),
        DVec3::X,
        soil(),
    ));
    sys.add_wall(Wall::plane(
        "right",
        DVec3::new(r - d, 0.0, 0.0),
        -DVec3::X,
        soil(),
    ));
    sys.add_particle(0, DVec3::new(0.0, 0.0, 0.01));
    let dt = set_dt(&mut sys);
    let mut s = Solver::new(sys);
    s.run((0.1 / dt) as u64).unwrap();
    let m = s.system.particles.mass[0];
    let fz: f64 = s.system.walls.iter().map(|w| w.force.z).sum();
    assert!(
        (fz / (-m * 9.81) - 1.0).abs() < 1e-3,
        "walls carry {fz} N, weight {} N",
        m * 9.81
    );
    assert!(
        (s.system.particles.position[0].z - 0.01).abs() < 1e-4,
        "sphere slid to z = {}",
        s.system.particles.position[0].z
    );
}

#[test]
fn force_controlled_platen_stops_at_its_target_force() {
    // A plane descends on a sphere resting on the floor until the sphere pushes back
    // with 0.05 N; it then stays, and the sphere carries platen force + weight.
    let r = 2.5e-3;
    let mut sys = system(&[r], hertz(0.4, 0.0, Rolling::default()), 9.81);
    sys.add_wall(Wall::plane("floor", DVec3::ZERO, DVec3::Z, soil()));
    let platen = Wall::plane(
        "platen",
        DVec3::new(0.0, 0.0, 2.0 * r + 2e-4),
        -DVec3::Z,
        soil(),
    )
    .with_motion(dem_xcheck::bulk::Motion::StopAtForce {
        velocity: DVec3::new(0.0, 0.0, -0.01),
        target_force_n: 0.05,
    });
    sys.add_wall(platen);
    sys.add_particle(0, DVec3::new(0.0, 0.0, r));
    let dt = set_dt(&mut sys);
    let mut s = Solver::new(sys);
    s.run((0.2 / dt) as u64).unwrap();
    let p = &s.system.walls[1];
    assert_eq!(
        p.motion,
        dem_xcheck::bulk::Motion::Fixed,
        "platen never stopped (force {})",
        p.force
    );
    // Stopped at the first step with F ≥ 0.05 N; the sandwich then relaxes a little
    // (damped vibration about the static state at the stopped position).
    assert!(
        p.force.z > 0.045 && p.force.z < 0.06,
        "platen force {}",
        p.force
    );
    let m = s.system.particles.mass[0];
    let floor = -s.system.walls[0].force.z;
    assert!(
        (floor - (p.force.z + m * 9.81)).abs() < 1e-3 * floor,
        "floor {floor} vs platen {} + weight",
        p.force.z
    );
}

#[test]
fn system_state_round_trips_through_serde_and_resumes_identically() {
    let mut sys = system(&[1.5e-3], eepa(), 9.81);
    sys.add_wall(Wall::plane("floor", DVec3::ZERO, DVec3::Z, soil()));
    let mut rng = Xoshiro256StarStar::seed(3);
    let region = Region::Box {
        min: DVec3::ZERO,
        max: DVec3::new(0.02, 0.02, 0.02),
    };
    insert(&mut sys, &region, 40, &[1.0], &mut rng, 1000);
    set_dt(&mut sys);
    let mut a = Solver::new(sys);
    a.run(1500).unwrap();
    let saved = serde_json::to_string(&a.system).unwrap();
    let mut b = Solver::new(serde_json::from_str(&saved).unwrap());
    assert_eq!(a.system, b.system);
    a.run(500).unwrap();
    b.run(500).unwrap();
    assert_eq!(a.system.particles.position, b.system.particles.position);
}

#[test]
fn sphere_sits_in_a_faceted_stl_funnel_in_force_balance() {
    // A 5 mm sphere in the throat of a 24-facet funnel (outlet radius 1.5 mm): the
    // mesh walls carry exactly its weight, with no net horizontal force.
    let r = 2.5e-3;
    let tris = dem_xcheck::protocol::repose::funnel_mesh(1.5e-3, 20e-3, 20e-3, 0.0, 24);
    let text = dem_xcheck::bulk::stl::to_ascii("funnel", &tris);
    let tris = dem_xcheck::bulk::stl::parse(text.as_bytes(), 1.0).unwrap();
    let mut sys = system(&[r], hertz(0.4, 0.3, Rolling::default()), 9.81);
    sys.add_wall(Wall::mesh("funnel", tris, soil()));
    sys.add_particle(0, DVec3::new(0.0, 0.0, 3.5e-3));
    // 24 simultaneous contacts: the rotational mode of the tangential springs,
    // ω² = Σk_t R²/I = 60 k_t/m, is far above the single-contact normal mode the limit
    // is built on; at the default step the spin chatters. A quarter step is stable.
    let dt = set_dt(&mut sys) / 4.0;
    sys.setup.time_step_s = dt;
    let mut s = Solver::new(sys);
    s.run((0.2 / dt) as u64).unwrap();
    let m = s.system.particles.mass[0];
    let f = s.system.walls[0].force;
    assert!(
        (f.z / (-m * 9.81) - 1.0).abs() < 1e-3,
        "funnel carries {f}, weight {}",
        m * 9.81
    );
    assert!(
        f.truncate().length() < 1e-3 * m * 9.81,
        "net horizontal force {f}"
    );
    assert!(s.system.particles.velocity[0].length() < 1e-4);
    assert!(
        s.system.particles.position[0].z > 0.0,
        "fell through the outlet"
    );
}

#[test]
fn separated_pair_in_the_verlet_list_carries_no_load_and_a_fresh_history() {
    // Head-on elastic collision of equal spheres (e = 1, frictionless Hertz, no
    // gravity): the velocities exchange (momentum and energy conservation of a
    // central elastic impact). Afterwards the pair is still in the neighbour list
    // (gap < skin) but apart: its history is fresh and each sphere feels exactly
    // zero force, through a neighbour rebuild as well.
    let r = 2.5e-3;
    let mut sys = system(&[r], hertz(1.0, 0.0, Rolling::default()), 0.0);
    sys.add_particle(0, DVec3::new(0.0, 0.0, 0.0));
    sys.add_particle(0, DVec3::new(2.0 * r + 2e-4, 0.0, 0.0));
    sys.particles.velocity[0] = DVec3::new(0.05, 0.0, 0.0);
    sys.particles.velocity[1] = DVec3::new(-0.05, 0.0, 0.0);
    set_dt(&mut sys);
    let mut s = Solver::new(sys);
    // Contact lasts well under 1 ms at 0.1 m/s; stop while the gap is below the skin.
    let gap = |s: &Solver| {
        let p = &s.system.particles.position;
        (p[1] - p[0]).length() - 2.0 * r
    };
    s.run_while(1_000_000, |sys| {
        let p = &sys.particles.position;
        sys.particles.velocity[0].x >= 0.0 || (p[1] - p[0]).length() - 2.0 * r < 1e-4
    })
    .unwrap();
    assert!(gap(&s) > 0.0 && gap(&s) < 1e-3, "gap {}", gap(&s));
    let v = &s.system.particles.velocity;
    // Exchange to the velocity-Verlet energy error of the contact (5e-3, as the
    // elastic gas); momentum exactly (equal and opposite loads).
    assert!((v[0].x / -0.05 - 1.0).abs() < 5e-3, "{v:?}");
    assert_eq!(v[0], -v[1]);
    assert_eq!(s.system.pair_contacts.pairs, vec![(0, 1)]);
    assert_eq!(s.touching_pairs(), 0);
    for _ in 0..3 {
        s.run(1).unwrap();
        assert_eq!(s.system.particles.force, vec![DVec3::ZERO; 2]);
        // A rebuild re-derives which pairs touch; the apart pair stays load-free.
        s.system.positions_at_build.clear();
    }
    assert_eq!(s.system.pair_contacts.states[0], Default::default());
}

/// The rotational limit (a sphere spinning under a full shell of 12 tangential
/// springs, `timestep::rotational_limit`) does not bind for the paper's soil: the
/// default steps stay min(¼ T_R, 0.2 × the k2 limit).
#[test]
fn rotational_limit_does_not_bind_for_the_paper_soil() {
    use dem_xcheck::protocol::{self, config};
    use std::path::Path;
    let cfg = config::load_compression(Path::new("fixtures/bulk/compression.toml")).unwrap();
    let sys = protocol::new_system(&cfg.common);
    let s = &cfg.common.solver;
    let lim = timestep::limits(&sys, s.max_overlap_fraction, s.safety);
    println!("{lim:?}");
    assert!(lim.rotational_s.is_finite() && lim.rotational_s > 0.0);
    assert!(lim.rotational_s > lim.allowed_s, "{lim:?}");
    let without = (timestep::RAYLEIGH_FRACTION * lim.rayleigh_s).min(s.safety * lim.critical_s);
    assert_eq!(lim.allowed_s, without);
}
