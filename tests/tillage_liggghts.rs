//! The LIGGGHTS tillage deck: written for the CI bed (default and full bin), and,
//! with `--features live-engines`, run live at the smallest configuration and read
//! back with the native measurements.

use std::path::Path;

use dem_xcheck::tillage::cli::bed_for;
use dem_xcheck::tillage::config;
use dem_xcheck::tillage::liggghts::{Bin, write_deck};
use dem_xcheck::tillage::run::{self, Bed};

const SCALE: f64 = 0.2;

fn setup() -> (config::TillageConfig, Bed) {
    let c = config::load(Path::new("fixtures/tillage/ci.toml")).unwrap();
    let path = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!(
        "tillage_ci_bed_{}.json",
        run::bed_key(&c, SCALE, 1)
    ));
    let bed = bed_for(&c, SCALE, 1, &path).unwrap();
    (c, bed)
}

#[test]
fn deck_has_the_bed_the_tool_and_a_grid_along_the_bin() {
    let (c, bed) = setup();
    let dir = tempfile::tempdir().unwrap();
    let d = write_deck(&c, &bed, 20.0, Bin::Default, 2, &dir.path().join("d")).unwrap();
    let f = write_deck(&c, &bed, 20.0, Bin::Full, 2, &dir.path().join("f")).unwrap();
    let n = bed.system.particles.len();
    assert_eq!(d.atoms, n);
    // Full bin: 4000 mm × scale, tiled from the 1000 mm × scale bed.
    assert_eq!(f.atoms, 4 * n);
    assert!((f.length_m - 4.0 * SCALE).abs() < 1e-12);
    let deck = std::fs::read_to_string(dir.path().join("d/in.tillage")).unwrap();
    for s in [
        "processors   ${np} 1 1",
        "read_data    data.bed",
        "pair_style gran model edinburgh tangential history rolling_friction cdt",
        "fix tool all mesh/surface/stress file tool.stl type 2",
        "fix wtool all wall/gran model edinburgh tangential history rolling_friction cdt mesh n_meshes 1 meshes tool",
        "fix mv all move/mesh mesh tool linear",
        "soft_particles yes",
        "coefficientRollingFriction",
    ] {
        assert!(deck.contains(s), "missing {s:?}");
    }
    let data = std::fs::read_to_string(dir.path().join("d/data.bed")).unwrap();
    assert!(data.contains(&format!("{n} atoms")));
    assert_eq!(
        data.lines()
            .filter(|l| l.split_whitespace().count() == 7)
            .count(),
        n
    );
    let stl = std::fs::read_to_string(dir.path().join("d/tool.stl")).unwrap();
    assert_eq!(stl.matches("facet normal").count(), 12);
}

#[cfg(feature = "live-engines")]
#[test]
fn live_liggghts_tillage_gives_finite_plausible_ditch_and_draught() {
    use dem_xcheck::tillage::liggghts::{read_back, run_deck};
    let (c, bed) = setup();
    let dir = tempfile::tempdir().unwrap();
    let info = write_deck(&c, &bed, 20.0, Bin::Default, 2, dir.path()).unwrap();
    let wall = run_deck(&info, 1200).unwrap();
    let m = read_back(&c, &bed, &info, 20.0, wall).unwrap();
    eprintln!("{m:?}");
    assert_eq!(m.atoms_after, info.atoms);
    let g = bed.geometry;
    assert!(
        m.draught_mean_n.is_finite() && m.draught_mean_n > 0.0 && m.draught_mean_n < 200.0,
        "draught {} N",
        m.draught_mean_n
    );
    assert!(m.vertical_mean_n.is_finite());
    assert!(
        m.ditch_width_mean_m.is_finite() && (0.0..=g.width_m).contains(&m.ditch_width_mean_m),
        "ditch {} m",
        m.ditch_width_mean_m
    );
    assert!(m.disturbed_width_m > 0.0 && m.disturbed_width_m <= g.width_m);
}
