//! The cohesion add-ons in the bulk solver: capillary bridges (Willett et al. 2000,
//! rupture at (1 + θ/2)V^{1/3}, Lian et al. 1993) and parallel bonds (Potyondy &
//! Cundall 2004) load pairs that are apart; checked against energy balances and
//! the harmonic-oscillator closed form, plus 1 vs 2 threads bit for bit.

use dem_xcheck::bulk::insert::{Region, Xoshiro256StarStar, insert};
use dem_xcheck::bulk::{Setup, Solver, Species, System, Wall, bonds, timestep};
use dem_xcheck::contact::{Capillary, ContactLaw, Material, ParallelBond, Rolling};
use glam::DVec3;

const R: f64 = 1.5e-3;

fn soil() -> Material {
    Material::from_shear_modulus(1.3e6, 0.38, 1251.0)
}

/// Elastic frictionless Hertz (e = 1): the only dissipation-free contact, so the
/// energy balance of the add-on is exact up to the integrator.
fn hertz(mu: f64) -> ContactLaw {
    ContactLaw::hertz_mindlin(1.0, mu, Rolling::default())
}

fn water(v: f64) -> Capillary {
    Capillary {
        volume_m3: v,
        surface_tension_n_m: 0.072,
        contact_angle_rad: 0.0,
    }
}

fn bond() -> ParallelBond {
    ParallelBond {
        normal_stiffness_pa_m: 1e8,
        shear_stiffness_pa_m: 4e7,
        radius_multiplier: 0.5,
        tensile_strength_pa: 1e4,
        shear_strength_pa: 1e4,
        formation_gap_m: 1e-5,
    }
}

fn system(law: ContactLaw, gravity: f64) -> System {
    let mut sys = System::new(Setup {
        species: vec![Species {
            radius_m: R,
            material: soil(),
        }],
        particle_law: law,
        wall_law: law,
        gravity: DVec3::new(0.0, 0.0, -gravity),
        time_step_s: 1.0,
        skin_m: 3e-4,
    });
    sys.setup.time_step_s = timestep::limits(&sys, 0.05, timestep::BULK_SAFETY).allowed_s;
    sys
}

/// Two equal spheres overlapping by 1 µm (the bridge forms in the first step),
/// moving apart at relative speed `v_rel`.
/// Step 2 µs (the stable step is 39 µs; this one resolves the bridge and the bond
/// oscillation, period 1.4 ms, to better than 1 %).
fn pair(law: ContactLaw, v_rel: f64) -> Solver {
    let mut sys = system(law, 0.0);
    sys.setup.time_step_s = 2e-6;
    sys.add_particle(0, DVec3::ZERO);
    sys.add_particle(0, DVec3::new(2.0 * R - 1e-6, 0.0, 0.0));
    sys.particles.velocity[0] = DVec3::new(-0.5 * v_rel, 0.0, 0.0);
    sys.particles.velocity[1] = DVec3::new(0.5 * v_rel, 0.0, 0.0);
    Solver::new(sys)
}

fn gap(s: &Solver) -> f64 {
    let p = &s.system.particles.position;
    (p[1] - p[0]).length() - 2.0 * R
}

/// m* of two equal spheres [kg].
fn m_star() -> f64 {
    0.5 * soil().density_kg_m3 * 4.0 / 3.0 * std::f64::consts::PI * R.powi(3)
}

/// Work of the bridge from contact to rupture, ∫₀^s_rup F ds [J] (trapezoid, 10⁵
/// intervals, on the Willett form whose values are checked in `contact::capillary`).
fn bridge_work(c: &Capillary, r_star: f64) -> f64 {
    let n = 100_000;
    let h = c.rupture_distance() / n as f64;
    (0..n)
        .map(|k| 0.5 * h * (c.force(r_star, k as f64 * h) + c.force(r_star, (k + 1) as f64 * h)))
        .sum()
}

#[test]
fn a_wet_pair_holds_together_where_a_dry_pair_separates() {
    // V = 1e-11 m³: s_rup = V^{1/3} = 215.4 µm. Kinetic energy of the relative
    // motion ½m*v² = half the bridge work: the bridge stops the pair before s_rup
    // and pulls it back; the same pair dry flies apart.
    let c = water(1e-11);
    let w = bridge_work(&c, 0.5 * R);
    let v_rel = (2.0 * 0.5 * w / m_star()).sqrt();
    let mut wet = pair(
        ContactLaw {
            capillary: Some(c),
            ..hertz(0.0)
        },
        v_rel,
    );
    let mut dry = pair(hertz(0.0), v_rel);
    let steps = (3.0 * c.rupture_distance() / v_rel / wet.system.setup.time_step_s) as u64;
    let mut max_gap = 0.0f64;
    for _ in 0..steps {
        wet.run(1).unwrap();
        max_gap = max_gap.max(gap(&wet));
    }
    dry.run(steps).unwrap();
    assert!(max_gap < c.rupture_distance(), "{max_gap}");
    assert!(wet.system.pair_contacts.cohesion[0].bridge, "bridge intact");
    // Dry: free flight, gap = v_rel·t (to the 1 µm start and the Hertz push).
    let t = steps as f64 * dry.system.setup.time_step_s;
    assert!(
        (gap(&dry) / (v_rel * t) - 1.0).abs() < 1e-2,
        "{}",
        gap(&dry)
    );
    assert!(gap(&dry) > 2.0 * c.rupture_distance());
    // Where the motion stops, the kinetic energy ½m*v² = W/2 plus the Hertz energy
    // of the 1 µm start, (8/15)E*√R* δ^{5/2}, went into the bridge: F(0)·1 µm over
    // the overlap, then ∫₀^{s_max} F ds (energy balance; velocity Verlet, 1 %).
    let n = 20_000;
    let h = max_gap / n as f64;
    let w_max: f64 = (0..n)
        .map(|k| 0.5 * h * (c.force(0.5 * R, k as f64 * h) + c.force(0.5 * R, (k + 1) as f64 * h)))
        .sum();
    let m = soil();
    let e_star = m.youngs_modulus_pa / (2.0 * (1.0 - m.poisson_ratio.powi(2)));
    let hertz_energy = 8.0 / 15.0 * e_star * (0.5 * R).sqrt() * 1e-6f64.powf(2.5);
    let absorbed = w_max + c.force(0.5 * R, 0.0) * 1e-6;
    let given = 0.5 * w + hertz_energy;
    assert!(
        (absorbed / given - 1.0).abs() < 1e-2,
        "{absorbed} vs {given}"
    );
}

#[test]
fn a_ruptured_bridge_does_not_re_form_until_the_next_contact() {
    // ½m*v² = 2W: the pair escapes, the bridge ruptures at s_rup, then the speed
    // is that of a pair with energy W left (½m*v'² = 2W − W).
    let c = water(1e-11);
    let w = bridge_work(&c, 0.5 * R);
    let v_rel = (2.0 * 2.0 * w / m_star()).sqrt();
    let mut s = pair(
        ContactLaw {
            capillary: Some(c),
            ..hertz(0.0)
        },
        v_rel,
    );
    s.run_while(10_000_000, |sys| {
        let p = &sys.particles.position;
        (p[1] - p[0]).length() - 2.0 * R < 1.2 * c.rupture_distance()
    })
    .unwrap();
    assert!(!s.system.pair_contacts.cohesion[0].bridge);
    assert_eq!(s.system.particles.force, vec![DVec3::ZERO; 2]);
    let v = (s.system.particles.velocity[1] - s.system.particles.velocity[0]).x;
    let want = (2.0 * w / m_star()).sqrt();
    assert!((v / want - 1.0).abs() < 1e-2, "{v} vs {want}");
    // Turn them round: they approach to 0.3 s_rup, apart all along and load-free.
    s.system.particles.velocity[0].x = 0.01;
    s.system.particles.velocity[1].x = -0.01;
    s.run_while(10_000_000, |sys| {
        assert_eq!(sys.particles.force, vec![DVec3::ZERO; 2], "no re-formation");
        let p = &sys.particles.position;
        (p[1] - p[0]).length() - 2.0 * R > 0.3 * c.rupture_distance()
    })
    .unwrap();
    assert!(s.system.pair_contacts.pairs == vec![(0, 1)]);
    // Into contact: the bridge forms again and pulls.
    s.run_while(10_000_000, |sys| {
        let p = &sys.particles.position;
        (p[1] - p[0]).length() - 2.0 * R > 0.0
    })
    .unwrap();
    s.run(1).unwrap();
    assert!(s.system.pair_contacts.cohesion[0].bridge);
}

#[test]
fn a_wet_sphere_hangs_under_a_steel_ceiling_and_a_dry_one_falls() {
    // Sphere–plane bridge F(0) = 4πRγ = 1.357 mN against a weight of 0.173 mN
    // (ρ = 1251, R = 1.5 mm): it hangs at a gap where F(s) = mg; dry, it falls.
    let steel = Material::from_shear_modulus(7e10, 0.3, 7850.0);
    let c = water(1e-11);
    let run = |law: ContactLaw| {
        let mut sys = system(law, 9.81);
        sys.add_wall(Wall::plane(
            "ceiling",
            DVec3::new(0.0, 0.0, 0.01),
            -DVec3::Z,
            steel,
        ));
        sys.add_particle(0, DVec3::new(0.0, 0.0, 0.01 - R + 1e-7));
        sys.setup.time_step_s = timestep::limits(&sys, 0.05, timestep::BULK_SAFETY).allowed_s;
        let mut s = Solver::new(sys);
        s.run((0.05 / s.system.setup.time_step_s) as u64).unwrap();
        0.01 - R - s.system.particles.position[0].z
    };
    let hanging = run(ContactLaw {
        capillary: Some(c),
        ..hertz(0.0)
    });
    let fallen = run(hertz(0.0));
    assert!(hanging < c.rupture_distance(), "gap {hanging}");
    // Dry: free fall for 50 ms, ½g t² = 12.3 mm.
    assert!(
        (fallen / (0.5 * 9.81 * 0.05f64.powi(2)) - 1.0).abs() < 1e-2,
        "{fallen}"
    );
}

#[test]
fn a_bond_stretches_as_a_harmonic_oscillator_and_breaks_at_its_strength() {
    // k = k̄n Ā = 1e8·π(0.75 mm)² = 176.7 N/m. Below the strength the stretch
    // amplitude is v_rel/ω with ω = √(k/m*); above it the bond breaks for good.
    let b = bond();
    let k = b.normal_stiffness_pa_m * std::f64::consts::PI * (0.5 * R).powi(2);
    let omega = (k / m_star()).sqrt();
    let stretch_c = b.tensile_strength_pa / b.normal_stiffness_pa_m; // 100 µm
    let law = ContactLaw {
        bond: Some(b),
        ..hertz(0.0)
    };
    // Amplitude 60 % of the breaking stretch.
    let mut s = pair(law, 0.6 * stretch_c * omega);
    assert_eq!(s.form_bonds(), 1);
    let period = 2.0 * std::f64::consts::PI / omega;
    let mut max_gap = 0.0f64;
    for _ in 0..(period / s.system.setup.time_step_s) as u64 {
        s.run(1).unwrap();
        max_gap = max_gap.max(gap(&s));
    }
    // Stretch = gap + the 1 µm overlap at formation.
    assert!(
        ((max_gap + 1e-6) / (0.6 * stretch_c) - 1.0).abs() < 1e-2,
        "{max_gap}"
    );
    assert_eq!(
        bonds::counts(&s.system),
        bonds::BondCounts {
            formed: 1,
            intact: 1,
            broken: 0
        }
    );
    // Amplitude 150 %: breaks near the stretch σ̄c/k̄n, then flies apart with
    // ½m*v'² = ½m*v² − ½k·stretch_c² (energy of the bond at its strength).
    let v0 = 1.5 * stretch_c * omega;
    let mut s = pair(law, v0);
    s.form_bonds();
    s.run_while(10_000_000, |sys| sys.pair_contacts.cohesion[0].bond)
        .unwrap();
    let broke_at = gap(&s) + 1e-6;
    assert!((broke_at / stretch_c - 1.0).abs() < 2e-2, "{broke_at}");
    s.run(100).unwrap();
    let v = (s.system.particles.velocity[1] - s.system.particles.velocity[0]).x;
    let want = (v0 * v0 - stretch_c * stretch_c * omega * omega).sqrt();
    assert!((v / want - 1.0).abs() < 1e-2, "{v} vs {want}");
    assert_eq!(bonds::counts(&s.system).broken, 1);
    // Irreversible: brought back into contact, it stays broken.
    s.system.particles.velocity[0].x = 0.02;
    s.system.particles.velocity[1].x = -0.02;
    s.run_while(10_000_000, |sys| {
        let p = &sys.particles.position;
        (p[1] - p[0]).length() - 2.0 * R > -1e-6
    })
    .unwrap();
    assert!(s.touching_pairs() == 1);
    assert_eq!(bonds::counts(&s.system).intact, 0);
}

#[test]
fn the_step_limit_ignores_a_water_bridge_and_sees_a_stiff_bond() {
    let dry = system(hertz(0.5), 9.81).setup.time_step_s;
    let wet = system(
        ContactLaw {
            capillary: Some(water(1e-11)),
            ..hertz(0.5)
        },
        9.81,
    )
    .setup
    .time_step_s;
    assert!((wet / dry - 1.0).abs() < 1e-3, "{wet} vs {dry}");
    let stiff = ContactLaw {
        bond: Some(ParallelBond {
            normal_stiffness_pa_m: 1e12,
            ..bond()
        }),
        ..hertz(0.5)
    };
    let bonded = system(stiff, 9.81).setup.time_step_s;
    // k = 1e12·π(0.75e-3)² = 1.767e6 N/m: 2√(m*/k) × safety 0.2 = 1.0e-6 s bound.
    let k = 1e12 * std::f64::consts::PI * (0.5 * R).powi(2);
    let t_add = 2.0 * (m_star() / k).sqrt();
    assert!(
        bonded < dry && bonded <= timestep::BULK_SAFETY * t_add,
        "{bonded}"
    );
}

fn pour(threads: usize) -> (Vec<DVec3>, bonds::BondCounts) {
    let law = ContactLaw {
        capillary: Some(water(1e-11)),
        bond: Some(bond()),
        ..hertz(0.5)
    };
    let mut sys = system(law, 9.81);
    let steel = Material::from_shear_modulus(7e10, 0.3, 7850.0);
    sys.add_wall(Wall::plane("floor", DVec3::ZERO, DVec3::Z, steel));
    sys.add_wall(Wall::cylinder(
        "tube",
        DVec3::ZERO,
        DVec3::Z,
        0.012,
        0.1,
        steel,
    ));
    sys.setup.time_step_s = timestep::limits(&sys, 0.05, timestep::BULK_SAFETY).allowed_s;
    let mut rng = Xoshiro256StarStar::seed(7);
    let region = Region::Frustum {
        axis: DVec3::ZERO,
        z0: 0.0,
        r0: 0.012,
        z1: 0.03,
        r1: 0.012,
    };
    insert(&mut sys, &region, 150, &[1.0], &mut rng, 2000);
    for (k, v) in sys.particles.velocity.iter_mut().enumerate() {
        *v = DVec3::new(
            ((k * 37) % 11) as f64 - 5.0,
            ((k * 17) % 7) as f64 - 3.0,
            -4.0,
        ) * 0.05;
    }
    let mut s = Solver::new(sys);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        s.run(1500)?;
        s.form_bonds();
        // Shake: the floor drops away, bonds and bridges are loaded and some break.
        s.system.walls[0].set_motion(dem_xcheck::bulk::Motion::Velocity(DVec3::new(
            0.0, 0.0, -0.3,
        )));
        s.run(1500)
    })
    .unwrap();
    let pc = &s.system.pair_contacts;
    let bridged = pc
        .states
        .iter()
        .zip(&pc.cohesion)
        .filter(|(st, h)| h.bridge && st.normal.evaluations == 0)
        .count();
    assert!(bridged > 0, "some pairs held apart by a bridge");
    (
        s.system.particles.position.clone(),
        bonds::counts(&s.system),
    )
}

#[test]
fn one_and_two_threads_give_bit_identical_positions_with_bridges_and_bonds() {
    let (a, ca) = pour(1);
    let (b, cb) = pour(2);
    assert_eq!(ca, cb);
    assert!(ca.formed > 0);
    for (i, (x, y)) in a.iter().zip(&b).enumerate() {
        assert_eq!(
            x.to_array().map(f64::to_bits),
            y.to_array().map(f64::to_bits),
            "particle {i}: {x} vs {y}"
        );
    }
}

#[test]
fn laws_without_add_ons_serialise_as_before() {
    let text = serde_json::to_string(&hertz(0.5)).unwrap();
    assert!(
        !text.contains("capillary") && !text.contains("bond"),
        "{text}"
    );
    let wet = serde_json::to_string(&ContactLaw {
        capillary: Some(water(1e-11)),
        ..hertz(0.5)
    })
    .unwrap();
    let back: ContactLaw = serde_json::from_str(&wet).unwrap();
    assert_eq!(back.capillary, Some(water(1e-11)));
}
