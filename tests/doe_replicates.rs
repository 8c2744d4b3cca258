//! The paper's Plackett–Burman centre run and its CCD centre runs use the same
//! nominal parameters yet disagree by about 18° and 19 points (seed-statistics
//! note): the tool must flag it. Expected numbers computed here from Tables 2 and 5.

use std::path::Path;

use dem_xcheck::doe::replicates::{check_centres, compare_centres};

#[test]
fn the_papers_two_centres_disagree() {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/seed-paper");
    let pb: Vec<String> = (1..=8).map(|i| format!("M{i}")).collect();
    let ccd = vec![
        "x1_dgamma_coded".to_string(),
        "x2_lambda_p_coded".to_string(),
    ];
    let rows = check_centres(
        &d.join("table2_pb_design.csv"),
        &pb,
        &d.join("table5_ccd_design.csv"),
        &ccd,
        &["AOR_deg".into(), "axial_strain_pct".into()],
        0.05,
    )
    .unwrap();
    // Table 2 run 13: 38.49°, 41.84 %; Table 5 runs 9–13: 20.45, 20.21, 20.84, 20.23, 20.89 and
    // 21.13, 23.94, 21.13, 22.53, 23.94 (means 20.524 and 22.534).
    assert!((rows[0].difference - (38.49 - 20.524)).abs() < 1e-9);
    assert!((rows[1].difference - (41.84 - 22.534)).abs() < 1e-9);
    // Deviations of the CCD centres from 20.524: −0.074, −0.314, 0.316, −0.294, 0.366
    // (sum of squares 0.42432, the pure error of Table 5); the single PB run adds none.
    let ss: f64 = [-0.074f64, -0.314, 0.316, -0.294, 0.366]
        .iter()
        .map(|d| d * d)
        .sum();
    assert!((ss - 0.42432).abs() < 1e-12);
    let sd_aor = (ss / 4.0).sqrt();
    assert!((rows[0].sd - sd_aor).abs() < 1e-9, "{}", rows[0].sd);
    assert_eq!(rows[0].df, 4);
    assert!(rows.iter().all(|r| r.disagree && r.p < 1e-3), "{rows:?}");
}

#[test]
fn replicates_within_noise_are_consistent() {
    // Two samples from one distribution: t = (1.0 − 1.1)/(s √(1/2 + 1/3)), s² = (0.02 + 0.02)/3.
    let r = compare_centres(vec![0.9, 1.1], vec![1.0, 1.2, 1.1], "y", 0.05).unwrap();
    let s = (0.04f64 / 3.0).sqrt();
    assert!((r.t - (-0.1 / (s * (0.5f64 + 1.0 / 3.0).sqrt()))).abs() < 1e-12);
    assert!(!r.disagree && r.p > 0.4);
}
