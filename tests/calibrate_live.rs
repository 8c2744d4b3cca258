//! `xcheck calibrate --engine liggghts`: one design point of a plan run through
//! LIGGGHTS 3.8.0 (`edinburgh`) via the bulk decks. Needs the engine; fails (does not
//! skip) when it is missing.
#![cfg(feature = "live-engines")]

use std::collections::BTreeMap;
use std::path::Path;

use dem_xcheck::calibrate::Simulator;
use dem_xcheck::calibrate::native::EngineSimulator;
use dem_xcheck::engine::EngineKind;

#[test]
fn one_design_point_runs_in_liggghts() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let work = tempfile::tempdir().unwrap();
    let sim = EngineSimulator {
        kind: EngineKind::Liggghts,
        configs: BTreeMap::from([(
            "compression".to_string(),
            root.join("fixtures/bulk/ci/compression_eepa.toml"),
        )]),
        scale: 0.25,
        work: work.path().into(),
    };
    let params = vec![("law.particle.normal.lambda_p".to_string(), 0.543)];
    let r = sim
        .run("compression", &params, 1)
        .unwrap_or_else(|e| panic!("{e}"));
    // The recorded LIGGGHTS runs of this config give ε = 0.24 ± 0.01 (reference/…/bulk);
    // a design point must land in the physical range of a sealed compression.
    let e = r["axial_strain_pct"];
    assert!((5.0..60.0).contains(&e), "{r:?}");
    assert!((r["axial_strain"] * 100.0 - e).abs() < 1e-12);
    // The platen stops at the target stress 300 N/(π·0.04²) = 59.7 kPa (force and area both scale with s²).
    assert!(r["peak_stress_pa"] >= 59_683.0 * 0.99, "{r:?}");
}

#[test]
fn one_repose_design_point_runs_in_liggghts() {
    // Issue 6: the LIGGGHTS repose points go through the bulk repose deck (lifting
    // cylinder, `edinburgh` + `epsd2`) and the native heap reading.
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let work = tempfile::tempdir().unwrap();
    let sim = EngineSimulator {
        kind: EngineKind::Liggghts,
        configs: BTreeMap::from([(
            "repose".to_string(),
            root.join("fixtures/bulk/ci/repose_cylinder_eepa.toml"),
        )]),
        scale: 0.25,
        work: work.path().into(),
    };
    let params = vec![("law.particle.normal.surface_energy_j_m2".to_string(), 7.32)];
    let r = sim
        .run("repose", &params, 1)
        .unwrap_or_else(|e| panic!("{e}"));
    // The override equals the file's value, so the point is the recorded seed 1.
    let rec = dem_xcheck::engine::bulk::load_recorded(
        &root.join("reference"),
        EngineKind::Liggghts,
        "repose_cylinder_eepa",
    )
    .unwrap();
    let want = &rec.runs.iter().find(|r| r.seed == 1).unwrap().metrics;
    for m in ["angle_of_repose_deg", "heap_height_m"] {
        let t = dem_xcheck::compare_bulk::tolerance(m);
        assert!(
            (r[m] - want[m]).abs() <= t.abs.max(t.rel * want[m].abs()),
            "{m}: point {} vs recorded {}",
            r[m],
            want[m]
        );
    }
    assert_eq!(r["angle_sd_deg"], r["angle_azimuth_sd_deg"]);
}
