//! Finding B12 (docs/engines.md, Bulk): the settled LIGGGHTS `edinburgh` bed is looser
//! than the native one from the same particles because LIGGGHTS' tangential spring
//! stores the total displacement (F_t = −k_t s with the current Mindlin k_t,
//! `tangential_model_history.h`), where the native default is incremental (YADE).
//! Native runs with `spring = "total_displacement"` at the LIGGGHTS step land on the
//! recorded LIGGGHTS coordination and solid fraction; the incremental runs do not.
//!
//! Release only (3 native seeds at a 4× smaller step: ≈ 1 min in release, several in a
//! debug build); `.ci/run` runs it with `cargo test --release -- --ignored`.

use std::collections::BTreeMap;
use std::path::PathBuf;

use dem_xcheck::engine::EngineKind;
use dem_xcheck::engine::bulk::{load_recorded, run_native};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

/// Per-seed metrics of the recorded LIGGGHTS runs and of native runs of each
/// configuration for the same seeds and scale.
fn runs(configs: &[&str]) -> Vec<Vec<BTreeMap<String, f64>>> {
    let rec = load_recorded(
        &root().join("reference"),
        EngineKind::Liggghts,
        "compression_eepa",
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let mut out = vec![rec.runs.iter().map(|r| r.metrics.clone()).collect()];
    for c in configs {
        let cfg = root().join("fixtures/bulk/ci").join(c);
        let native = rec.runs.iter().map(|r| {
            let m = run_native(&cfg, r.seed, rec.scale).unwrap_or_else(|e| panic!("{e}"));
            m.metrics
        });
        out.push(native.collect());
    }
    out
}

#[test]
#[ignore = "release only: 3 native seeds at the LIGGGHTS step; .ci/run runs it with --release --ignored"]
fn total_displacement_spring_reproduces_the_looser_liggghts_bed() {
    let all = runs(&[
        "compression_eepa_total_displacement.toml",
        "compression_eepa.toml",
    ]);
    for (metric, tolerance) in [("coordination", 0.15), ("solid_fraction", 0.012)] {
        let m: Vec<f64> = all
            .iter()
            .map(|r| mean(&r.iter().map(|x| x[metric]).collect::<Vec<_>>()))
            .collect();
        let (lig, td, inc) = (m[0], m[1], m[2]);
        eprintln!(
            "{metric}: LIGGGHTS {lig:.4}, native total displacement {td:.4}, incremental {inc:.4}"
        );
        assert!(
            (td - lig).abs() < tolerance,
            "{metric}: total displacement {td} vs LIGGGHTS {lig}"
        );
        // LIGGGHTS' bed is the looser one; the spring accounts for most of the gap.
        assert!(
            td < inc,
            "{metric}: total displacement {td} not below incremental {inc}"
        );
        if metric == "coordination" {
            assert!(
                (td - lig).abs() < 0.25 * (inc - lig).abs(),
                "{metric}: total displacement {td} vs LIGGGHTS {lig}, incremental {inc}"
            );
        }
    }
}
