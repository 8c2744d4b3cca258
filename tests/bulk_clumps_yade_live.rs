//! The native clump inertia against YADE 2023.02a's own (cargo feature
//! `live-engines`): YADE integrates the union of an overlapping sphere pair on a
//! grid (`appendClumped`, `engine::yade::clump`), independently of
//! `bulk::clump::union_of_two`. Counting the lens twice, as the native code did
//! before 2026-12-17, is 9–17 % off in the transverse moment and fails here. A
//! missing engine FAILS ("not run: ... not found"); it never passes silently.
//! SI units.

#![cfg(feature = "live-engines")]

use std::f64::consts::PI;

use dem_xcheck::bulk::clump::{self, Dimer};
use dem_xcheck::bulk::{Setup, Species, System};
use dem_xcheck::contact::{ContactLaw, Material, Rolling};
use dem_xcheck::engine::{EngineKind, process, yade::clump as yade_clump};
use glam::{DQuat, DVec3};

/// Native mass and principal moments (ascending) of the dimer of aspect ratio α
/// with the volume of a sphere of radius `r_eq`, density ρ.
fn native(alpha: f64, r_eq: f64, rho: f64) -> (f64, [f64; 3]) {
    let d = Dimer {
        aspect_ratio: alpha,
    };
    let law = ContactLaw::hertz_mindlin(0.5, 0.5, Rolling::default());
    let mut sys = System::new(Setup {
        species: vec![Species {
            radius_m: d.member_radius(r_eq),
            material: Material::from_shear_modulus(1.3e6, 0.38, rho),
        }],
        particle_law: law,
        wall_law: law,
        gravity: DVec3::ZERO,
        time_step_s: 1.0,
        skin_m: 1e-4,
    });
    let (mass, volume) = (
        rho * 4.0 / 3.0 * PI * r_eq.powi(3),
        4.0 / 3.0 * PI * r_eq.powi(3),
    );
    let c = clump::add(
        &mut sys,
        0,
        DVec3::ZERO,
        DQuat::IDENTITY,
        &d.offsets(r_eq),
        mass,
        volume,
    );
    let i = sys.clumps.bodies[c].inverse_inertia_body.inverse();
    let mut m = [i.x_axis.x, i.y_axis.y, i.z_axis.z];
    m.sort_by(f64::total_cmp);
    (sys.clumps.bodies[c].mass_kg, m)
}

#[test]
fn yade_integrates_the_same_dimer_mass_and_inertia() {
    let exe = process::find_engine(EngineKind::Yade).unwrap_or_else(|e| panic!("{e}"));
    let (r_eq, rho) = (2.5e-3, 1251.0);
    for alpha in [1.2, 1.5, 2.0] {
        let d = Dimer {
            aspect_ratio: alpha,
        };
        let dir = tempfile::tempdir().unwrap();
        let y = yade_clump::run_dimer(
            &exe,
            d.member_radius(r_eq),
            d.separation(r_eq),
            rho,
            dir.path(),
        )
        .unwrap_or_else(|e| panic!("not run: {e}"));
        let (m, i) = native(alpha, r_eq, rho);
        println!(
            "α = {alpha}: native m {m:e} I {i:?}; yade m {:e} I {:?}",
            y.mass_kg, y.principal_inertia_kg_m2
        );
        // YADE's grid at 160 cells per radius is good to ≈ 1e-4 (docs/bulk.md).
        assert!((y.mass_kg / m - 1.0).abs() < 1e-3, "α = {alpha}: mass");
        for (k, (&a, &b)) in y.principal_inertia_kg_m2.iter().zip(&i).enumerate() {
            let rel = (a / b - 1.0).abs();
            assert!(rel < 1e-3, "α = {alpha}: moment {k}: {a} vs {b} ({rel:e})");
        }
    }
}
