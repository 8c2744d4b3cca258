//! Live bulk runs of the CI-scale decks on LIGGGHTS and YADE (feature `live-engines`):
//! seed 1 of each recorded configuration is run now and its metrics must be within the
//! stated tolerance (`compare_bulk::tolerance`) of the recorded seed-1 metrics. About
//! 2 minutes for compression and settle on this machine (the `edinburgh` deck dominates:
//! its step is 4× the native one, see docs/engines.md, Bulk), 35 s for the YADE Luding
//! compression, 40 s for the YADE dimer (clump) compression (150 `appendClumped` dimers),
//! plus about 1 minute per
//! lifting-cylinder repose run (three: EEPA on LIGGGHTS, Hertz on both engines) and
//! 10 s (LIGGGHTS) / 70 s (YADE) for the Hertz funnel.
#![cfg(feature = "live-engines")]

use std::path::PathBuf;

use dem_xcheck::compare_bulk::tolerance;
use dem_xcheck::engine::EngineKind;
use dem_xcheck::engine::bulk::{load_recorded, run_bulk};

#[test]
fn engines_reproduce_their_recorded_bulk_metrics() {
    reproduce(&[
        ("compression_hertz", EngineKind::Liggghts),
        ("compression_hertz", EngineKind::Yade),
        ("compression_eepa", EngineKind::Liggghts),
        ("compression_luding", EngineKind::Yade),
        ("compression_hertz_dimer", EngineKind::Yade),
        ("settle", EngineKind::Liggghts),
        ("settle", EngineKind::Yade),
        ("repose_cylinder_eepa", EngineKind::Liggghts),
        ("repose_cylinder_hertz", EngineKind::Liggghts),
        ("repose_cylinder_hertz", EngineKind::Yade),
        ("repose_funnel_hertz", EngineKind::Liggghts),
        ("repose_funnel_hertz", EngineKind::Yade),
    ]);
}

/// The paper's EEPA soil in the funnel on LIGGGHTS (finding B14): 100 s (idle) to 4 min per seed at the
/// `edinburgh` step (1.55e-6 s, ≈ 1 M steps to the 1.5 s cap), so not in `.ci/run`.
#[test]
#[ignore = "needs LIGGGHTS and 2–4 min: cargo test --release --features live-engines --test bulk_engines_live -- --ignored"]
fn liggghts_reproduces_its_recorded_eepa_funnel() {
    reproduce(&[("repose_funnel_eepa", EngineKind::Liggghts)]);
}

/// Runs seed 1 of each (configuration, engine) now and compares it with its record.
fn reproduce(list: &[(&str, EngineKind)]) {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let tmp = tempfile::tempdir().unwrap();
    let mut bad = Vec::new();
    for &(stem, kind) in list {
        let cfg = root.join(format!("fixtures/bulk/ci/{stem}.toml"));
        let rec = load_recorded(&root.join("reference"), kind, stem).unwrap();
        let want = rec
            .runs
            .iter()
            .find(|r| r.seed == 1)
            .expect("seed 1 recorded");
        let dir = tmp.path().join(format!("{stem}.{kind}"));
        let got = run_bulk(kind, &cfg, 1, rec.scale, &dir).unwrap_or_else(|e| panic!("{e}"));
        for (m, &w) in &want.metrics {
            let g = got.metrics[m];
            let t = tolerance(m);
            let d = (g - w).abs();
            eprintln!("{stem} {kind} {m}: live {g} recorded {w}");
            if d.is_nan() || d > t.abs.max(t.rel * w.abs()) {
                bad.push(format!("{stem} {kind} {m}: live {g}, recorded {w}"));
            }
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}
