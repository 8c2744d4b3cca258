//! Platen compaction of the tillage bed (`fixtures/tillage/ci_compacted.toml`: the
//! CI configuration with a target bulk density). The settled CI bed (cached under
//! the target directory by its key, the same file `tillage_ci` uses) is compacted;
//! its bulk density is measured here independently of the harness's surface
//! profiles: total particle mass (ρ (4/3) π r³ of every sphere) over the bin area
//! times the mean of the bed's surface height z_s(x, y) = max over spheres above
//! (x, y) of z + √(r² − ρ²), sampled on a grid.

use std::f64::consts::PI;
use std::path::Path;

use dem_xcheck::bulk::System;
use dem_xcheck::tillage::cli::bed_for;
use dem_xcheck::tillage::config::{self, TillageConfig};
use dem_xcheck::tillage::run::{self, Bed};

const SCALE: f64 = 0.2;

fn load(file: &str) -> TillageConfig {
    config::load(Path::new(file)).unwrap()
}

fn settled() -> Bed {
    let c = load("fixtures/tillage/ci.toml");
    let path = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!(
        "tillage_ci_bed_{}.json",
        run::bed_key(&c, SCALE, 1)
    ));
    bed_for(&c, SCALE, 1, &path).unwrap()
}

/// Mean surface height on a grid of spacing `h` over the bin minus `margin` at every
/// wall: the highest sphere surface above each grid point.
fn mean_surface(sys: &System, length: f64, width: f64, margin: f64, h: f64) -> f64 {
    let p = &sys.particles;
    let (nx, ny) = (
        ((length - 2.0 * margin) / h) as usize,
        ((width - 2.0 * margin) / h) as usize,
    );
    let mut sum = 0.0;
    for i in 0..nx {
        for j in 0..ny {
            let x = margin + (i as f64 + 0.5) * h;
            let y = -0.5 * width + margin + (j as f64 + 0.5) * h;
            let top = (0..p.len())
                .filter_map(|k| {
                    let c = p.position[k];
                    let d2 = (c.x - x).powi(2) + (c.y - y).powi(2);
                    let r2 = p.radius[k].powi(2);
                    (d2 < r2).then(|| c.z + (r2 - d2).sqrt())
                })
                .fold(0.0, f64::max);
            sum += top;
        }
    }
    sum / (nx * ny) as f64
}

#[test]
fn compacted_bed_reaches_the_target_bulk_density() {
    let cfg = load("fixtures/tillage/ci_compacted.toml");
    let ci = load("fixtures/tillage/ci.toml");
    // The fixture is ci.toml with compaction keys only.
    assert_eq!(
        TillageConfig {
            name: ci.name.clone(),
            description: ci.description.clone(),
            compaction: None,
            ..cfg.clone()
        },
        ci
    );
    let settings = cfg.compaction.expect("ci_compacted.toml has a target");
    let before = settled();
    let bed = run::compact_bed(&cfg, before.clone(), &settings).unwrap();
    let g = bed.geometry;
    let target = settings.target_bulk_density_kg_m3;
    let rho_p = cfg.common.species[0].material.density_kg_m3;
    let mass: f64 = bed
        .system
        .particles
        .radius
        .iter()
        .map(|r| rho_p * 4.0 / 3.0 * PI * r.powi(3))
        .sum();
    let density = |sys: &System| {
        mass / (g.length_m
            * g.width_m
            * mean_surface(sys, g.length_m, g.width_m, g.d_max_m, 0.2 * g.d_min_m))
    };
    let (loose, dense) = (density(&before.system), density(&bed.system));
    let rec = bed.compaction.as_ref().unwrap();
    eprintln!(
        "settled {loose:.1} kg/m³ (harness {:.1}), compacted {dense:.1} kg/m³ (harness {:.1}), \
         target {target}, strokes {:?}",
        before.bulk_density_kg_m3, bed.bulk_density_kg_m3, rec.strokes
    );
    // The settled bed is looser than the target, so the test compacts it.
    assert!(
        loose < target * (1.0 - settings.tolerance),
        "{loose} already within the target"
    );
    assert!(
        (dense - target).abs() <= settings.tolerance * target,
        "compacted {dense:.1} kg/m³, target {target} ± {} %",
        100.0 * settings.tolerance
    );
    // Same particles and mass; the bed is at rest and the platen has left.
    assert_eq!(bed.system.particles.len(), before.system.particles.len());
    assert!(run::kinetic_energy(&bed) < 1e-3);
    assert!(bed.system.walls.last().is_some_and(|w| !w.active));
    assert_eq!(bed.key, run::bed_key(&cfg, SCALE, 1));
    assert_ne!(bed.key, before.key);
}

#[test]
fn a_target_above_random_close_packing_is_an_error_naming_the_field() {
    // The paper's 1251 kg/m³ (wet bulk) equals this soil's particle density: above
    // 0.64 × 1251 ≈ 801 kg/m³ a bed of spheres cannot be compacted.
    let path = Path::new("fixtures/tillage/ci_compacted.toml");
    let text = std::fs::read_to_string(path).unwrap().replace(
        "target_bulk_density_kg_m3 = 720.0",
        "target_bulk_density_kg_m3 = 1251.0",
    );
    let e = config::parse(&text, path).unwrap_err().to_string();
    assert!(
        e.contains("tillage.target_bulk_density_kg_m3")
            && e.contains("ci_compacted.toml")
            && e.contains("801"),
        "{e}"
    );
    let line = text
        .lines()
        .position(|l| l.starts_with("target_bulk_density_kg_m3"))
        .unwrap()
        + 1;
    assert!(e.contains(&line.to_string()), "{e}");
    let bad = text.replace("compaction_tolerance = 0.03", "compaction_tolerance = 0.0");
    let bad = bad.replace("1251.0", "720.0");
    let e = config::parse(&bad, path).unwrap_err().to_string();
    assert!(e.contains("tillage.compaction_tolerance"), "{e}");
}
