//! Independent checks on textbook data sets with published ANOVA tables, so
//! that the statistics are not tuned to one paper. Sources are given per
//! test (D. C. Montgomery, *Design and Analysis of Experiments*, Wiley,
//! 5th–8th editions; the fixtures are in `fixtures/doe/`, see its README).

use dem_xcheck::doe::DoeError;
use dem_xcheck::doe::anova::{AnovaOptions, FitReport, f_quantile, f_sf, t_quantile};
use dem_xcheck::doe::cli::{DoeCommand, FitRequest, fit, run};
use dem_xcheck::doe::model::ModelKind;
use std::path::PathBuf;

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures/doe")
        .join(name)
}

fn fit_file(name: &str, factors: &[&str], model: ModelKind, snap: bool) -> FitReport {
    fit(&FitRequest {
        design: fixture(name),
        factors: factors.iter().map(|s| s.to_string()).collect(),
        response: "yield".into(),
        model,
        dummy: vec![],
        coding: vec![],
        alpha_snap: snap,
        reduce: None,
        options: AnovaOptions::default(),
    })
    .unwrap()
    .report
}

fn close(what: &str, got: f64, want: f64, tol: f64) {
    assert!(
        (got - want).abs() <= tol,
        "{what}: got {got:.6}, published {want}, tolerance {tol}"
    );
}

#[test]
fn montgomery_example_6_1_two_squared_factorial() {
    // Montgomery Example 6.1 / Table 6.3: SS_A = 208.33, SS_B = 75.00,
    // SS_AB = 8.33, SS_E = 31.34 on 8 df, SS_T = 323.00 on 11 df,
    // F_A = 53.15, F_B = 19.13, F_AB = 2.13.
    let r = fit_file(
        "montgomery_ex6_1_2x2.csv",
        &["A", "B"],
        ModelKind::Interaction,
        true,
    );
    let ss: Vec<f64> = r.term_rows.iter().map(|t| t.ss).collect();
    close("SS_A", ss[0], 208.33, 0.005);
    close("SS_B", ss[1], 75.00, 0.005);
    close("SS_AB", ss[2], 8.33, 0.005);
    // The book obtains SS_E = 31.34 by subtraction from the rounded SS
    // (323.00 − 208.33 − 75.00 − 8.33); the exact value is 31.333.
    close("SS_E", r.residual.ss, 31.34, 0.0075);
    assert_eq!(r.residual.df, 8);
    close("SS_T", r.total.ss, 323.00, 0.005);
    // The book divides by the rounded MS_E = 3.92 (exact 3.9167), so its F
    // values are 0.1 % low: compare at 0.2 %.
    close("F_A", r.term_rows[0].f.unwrap(), 53.15, 0.002 * 53.15);
    close("F_B", r.term_rows[1].f.unwrap(), 19.13, 0.002 * 19.13);
    close("F_AB", r.term_rows[2].f.unwrap(), 2.13, 0.005);
    // Replicates: all 8 residual df are pure error, no lack of fit.
    assert!(r.lack_of_fit.is_none());
    assert_eq!(r.pure_error.as_ref().unwrap().df, 8);
    // Regression coefficients are half the effects: A = 8.33, B = −5.00, AB = 1.67.
    close("β_A", r.coefficients[1], 8.333 / 2.0, 0.001);
    close("β_B", r.coefficients[2], -2.5, 1e-9);
    close("β_AB", r.coefficients[3], 1.667 / 2.0, 0.001);
}

#[test]
fn montgomery_example_6_6_curvature_from_centre_points() {
    // Montgomery Example 6.6: SS_A = 2.4025, SS_B = 0.4225, SS_AB = 0.0025,
    // SS_curvature = 0.0027, pure error 0.1720 on 4 df.
    let r = fit_file(
        "montgomery_ex6_6_centre.csv",
        &["A", "B"],
        ModelKind::Interaction,
        true,
    );
    close("SS_A", r.term_rows[0].ss, 2.4025, 5e-5);
    close("SS_B", r.term_rows[1].ss, 0.4225, 5e-5);
    close("SS_AB", r.term_rows[2].ss, 0.0025, 5e-5);
    let c = r.curvature.as_ref().unwrap();
    close("SS_curvature", c.ss, 0.0027, 5e-5);
    assert_eq!(c.df, 1);
    // The residual of the model with curvature is exactly the pure error.
    close("SS_E", r.residual.ss, 0.1720, 5e-5);
    assert_eq!(r.residual.df, 4);
    close("SS_PE", r.pure_error.as_ref().unwrap().ss, 0.1720, 5e-5);
}

#[test]
fn montgomery_example_11_2_central_composite() {
    // Montgomery Example 11.2 (Table 11.6 data; Design-Expert output in the
    // book): ŷ = 79.94 + 0.995 x1 + 0.515 x2 − 1.376 x1² − 1.001 x2² + 0.250 x1x2.
    // The book's axial points are ±1.414 as printed: fit without snapping.
    let r = fit_file(
        "montgomery_ex11_2_ccd.csv",
        &["x1", "x2"],
        ModelKind::Quadratic,
        false,
    );
    let want = [79.94, 0.995, 0.515, 0.250, -1.376, -1.001];
    for (j, w) in want.iter().enumerate() {
        close(&format!("β{j}"), r.coefficients[j], *w, 0.0005 + 1e-9);
    }
    // ANOVA of the book's Design-Expert output, compared at two decimals:
    // model 28.25 (5 df), residual 0.50 (7 df), lack of fit 0.28 (3 df),
    // pure error 0.21 (4 df), corrected total 28.74 (12 df).
    close("SS_model", r.model.ss, 28.25, 0.005);
    assert_eq!(r.model.df, 5);
    close("SS_resid", r.residual.ss, 0.50, 0.005);
    assert_eq!(r.residual.df, 7);
    let lof = r.lack_of_fit.as_ref().unwrap();
    close("SS_LOF", lof.ss, 0.28, 0.005);
    assert_eq!(lof.df, 3);
    let pe = r.pure_error.as_ref().unwrap();
    close("SS_PE", pe.ss, 0.21, 0.005);
    assert_eq!(pe.df, 4);
    // The corrected total depends on the data only: 28.74.
    close("SS_T", r.total.ss, 28.74, 0.005);
    // Snapping to √2 changes the coefficients only slightly (the book's α is 1.414).
    let s = fit_file(
        "montgomery_ex11_2_ccd.csv",
        &["x1", "x2"],
        ModelKind::Quadratic,
        true,
    );
    close("β1 (√2)", s.coefficients[1], 0.995, 0.002);
}

#[test]
fn distribution_quantiles_against_tables() {
    // Standard F and t tables (Montgomery Appendix III/IV; scipy.stats agrees).
    close(
        "F(0.95; 1, 3)",
        f_quantile(0.95, 1.0, 3.0).unwrap(),
        10.128,
        5e-4,
    );
    close(
        "F(0.95; 5, 7)",
        f_quantile(0.95, 5.0, 7.0).unwrap(),
        3.972,
        5e-4,
    );
    close(
        "F(0.99; 2, 10)",
        f_quantile(0.99, 2.0, 10.0).unwrap(),
        7.559,
        5e-4,
    );
    close("t(0.975; 7)", t_quantile(0.975, 7.0).unwrap(), 2.3646, 5e-5);
    close(
        "t(0.975; 10)",
        t_quantile(0.975, 10.0).unwrap(),
        2.2281,
        5e-5,
    );
    close("t(0.95; 4)", t_quantile(0.95, 4.0).unwrap(), 2.1318, 5e-5);
    close(
        "P(F(1,3) > 10.128)",
        f_sf(10.128, 1.0, 3.0).unwrap(),
        0.05,
        5e-5,
    );
}

fn bad_fit(text: &str, factors: &[&str], response: &str) -> DoeError {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("d.csv");
    std::fs::write(&p, text).unwrap();
    fit(&FitRequest {
        design: p,
        factors: factors.iter().map(|s| s.to_string()).collect(),
        response: response.into(),
        model: ModelKind::Linear,
        dummy: vec![],
        coding: vec![],
        alpha_snap: true,
        reduce: None,
        options: AnovaOptions::default(),
    })
    .unwrap_err()
}

#[test]
fn bad_input_is_a_typed_error_naming_file_line_and_column() {
    let e = bad_fit("A,y\n1,2\n-1,x3\n", &["A"], "y");
    match &e {
        DoeError::NonNumeric {
            line,
            col,
            column,
            value,
            ..
        } => {
            assert_eq!(
                (*line, *col, column.as_str(), value.as_str()),
                (3, 2, "y", "x3")
            );
        }
        other => panic!("{other:?}"),
    }
    assert!(e.to_string().contains("d.csv:3:2"), "{e}");
    assert!(
        matches!(bad_fit("A,y\n1,2\n", &["B"], "y"), DoeError::MissingColumn { ref column, .. } if column == "B")
    );
    // A and B identical: singular.
    let e = bad_fit("A,B,y\n1,1,2\n-1,-1,3\n1,1,4\n-1,-1,5\n", &["A", "B"], "y");
    assert!(
        matches!(
            e,
            DoeError::SingularDesign {
                params: 3,
                rank: 2,
                ..
            }
        ),
        "{e:?}"
    );
    // Wrong factor name in a coding.
    let e = fit(&FitRequest {
        design: fixture("montgomery_ex6_1_2x2.csv"),
        factors: vec!["A".into(), "B".into()],
        response: "yield".into(),
        model: ModelKind::Linear,
        dummy: vec![],
        coding: vec!["C=1:2".into()],
        alpha_snap: true,
        reduce: None,
        options: AnovaOptions::default(),
    })
    .unwrap_err();
    assert!(matches!(e, DoeError::UnknownFactor { ref name, .. } if name == "C"));
}

#[test]
fn check_coding_flags_the_seed_paper_table4() {
    let table =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fixtures/seed-paper/table4_ccd_coding.csv");
    let cols = dem_xcheck::doe::coding::check_level_table_file(&table).unwrap();
    // Table 4: the ±1 rows give Δγ = 12 ± 4, λp = 0.45 ± 0.125; the ±1.414 rows
    // (20/4 and 0.7/0.2) are at coded ±2 on those lines, not ±1.414.
    assert!(
        (cols[0].coding.centre - 12.0).abs() < 1e-12 && (cols[0].coding.step - 4.0).abs() < 1e-12
    );
    assert!(
        (cols[1].coding.centre - 0.45).abs() < 1e-12 && (cols[1].coding.step - 0.125).abs() < 1e-12
    );
    for c in &cols {
        assert_eq!(c.mismatches.len(), 2);
        for m in &c.mismatches {
            assert!((m.coded.abs() - 1.414).abs() < 1e-12);
            assert!((m.implied_coded.abs() - 2.0).abs() < 1e-9);
        }
    }
    assert_eq!(run(&DoeCommand::CheckCoding { table }).unwrap(), 1);
}
