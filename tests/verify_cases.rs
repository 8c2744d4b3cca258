//! Walks `fixtures/cases`: every `[[expect]]` (published value, engine run or closed
//! form) must hold. The catalogue must cover the canonical suite.

use std::path::Path;

use dem_xcheck::verify;

fn cases() -> Vec<dem_xcheck::case::Case> {
    verify::catalogue(&Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/cases")).unwrap()
}

#[test]
fn every_check_of_the_catalogue_passes() {
    let cases = cases();
    let checks = verify::run_suite(&cases);
    let failed: Vec<_> = checks.iter().filter(|c| !c.pass).collect();
    assert!(
        failed.is_empty(),
        "{}",
        dem_xcheck::report::table::checks_text(&failed.into_iter().cloned().collect::<Vec<_>>())
    );
    assert!(checks.len() >= 100, "only {} checks", checks.len());
}

#[test]
fn catalogue_covers_the_canonical_suite() {
    let names: Vec<String> = cases().into_iter().map(|c| c.name).collect();
    for required in [
        "eepa_liggghts_fixture",
        "eepa_full_unload",
        "eepa_adhesive_thakur_geometric",
        "eepa_adhesive_thakur_hertz",
        "eepa_partial_reload",
        "eepa_reload_adhesive",
        "eepa_cycles",
        "eepa_f0_liggghts",
        "eepa_f0_thakur",
        "eepa_paper_soil_liggghts",
        "eepa_wall_liggghts",
        "eepa_wall_thakur",
        "eepa_restitution_linear_k1",
        "eepa_restitution_hertz_tsuji",
        "eepa_elastic_limit",
        "eepa_linear_fixed_kadh",
        "chung_ooi_t1_glass",
        "chung_ooi_t2_al",
        "chung_ooi_t3_e05",
        "chung_ooi_t4_45deg",
    ] {
        assert!(
            names.iter().any(|n| n == required),
            "missing case {required}"
        );
    }
}

/// The two variants differ exactly where the documentation says: with f0 ≠ 0 the
/// LIGGGHTS pull-off is f0 − f_min, Thakur's is f_min; the difference is f0 up to the
/// different δ_min (independent numbers: f0 = −2 mN, f_min = 18.642 mN, note §2.3).
#[test]
fn f0_separates_the_variants_by_f0() {
    let cases = cases();
    let runs = verify::Runs::new(&cases);
    let min = |n: &str| {
        runs.get(n)
            .unwrap()
            .samples
            .iter()
            .map(|s| s.force_n)
            .fold(f64::MAX, f64::min)
    };
    let (l, t) = (min("eepa_f0_liggghts"), min("eepa_f0_thakur"));
    assert!((l - (-0.002 - 0.018642)).abs() < 3e-6, "{l}");
    assert!((t - (-0.018642)).abs() < 3e-6, "{t}");
}
