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

/// The clumps of the YADE compression deck (`ci/compression_hertz_dimer.toml`, seed 1,
/// scale 0.25): the script's particle set-up alone (cut after its `XCHECK CLUMPS`
/// line) builds every dimer with `appendClumped` from `soil` members, and YADE's
/// total clump mass is ρ·Σ(4/3)πR³ with R³ = r³[4 − (1 + α)(2 − α)²]/2 = 1.6875 r³
/// for the member radius r at α = 1.5 (`bulk::clump::Dimer`), to YADE's grid
/// error (≈ 1e-4 at 160 cells per radius).
#[test]
fn yade_compression_deck_clumps_carry_the_native_mass() {
    let exe = process::find_engine(EngineKind::Yade).unwrap_or_else(|e| panic!("not run: {e}"));
    let cfg = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures/bulk/ci/compression_hertz_dimer.toml");
    let mut deck = dem_xcheck::engine::bulk::deck_bulk(EngineKind::Yade, &cfg, 1, 0.25).unwrap();
    let script = &mut deck.files[0].1;
    let cut = script.find("sphs = set(sph)").expect("the particle set-up");
    script.truncate(cut);
    script.push_str("out.close()\n");
    let rows: Vec<Vec<f64>> = deck.files[1]
        .1
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| l.split_whitespace().map(|w| w.parse().unwrap()).collect())
        .collect();
    let rho = 1251.0; // materials.soil.density_kg_m3 of the configuration
    let want: f64 = rows
        .iter()
        .map(|r| rho * 4.0 / 3.0 * PI * 1.6875 * r[3].powi(3) / 2.0)
        .sum();
    let dir = tempfile::tempdir().unwrap();
    deck.write(dir.path()).unwrap();
    let text = process::run_to_text(&exe, &deck, dir.path(), &[])
        .unwrap_or_else(|e| panic!("not run: {e}"));
    let w: Vec<&str> = text
        .lines()
        .find(|l| l.starts_with("XCHECK CLUMPS"))
        .expect("XCHECK CLUMPS line")
        .split_whitespace()
        .collect();
    let (n, m): (usize, f64) = (w[2].parse().unwrap(), w[3].parse().unwrap());
    println!("YADE: {n} clumps, {m:e} kg; closed form {want:e} kg");
    assert_eq!(2 * n, rows.len(), "every sphere is a member");
    assert!((m / want - 1.0).abs() < 1e-3, "clump mass {m} vs {want}");
}
