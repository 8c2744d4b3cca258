//! Reproduction of the seed paper's statistics (Tables 3 and 6, Eq. 2, the
//! optimum) from its own data. The expected numbers are the paper's printed
//! values, read from `fixtures/seed-paper/*_paper.csv`, `eq2_paper_coefficients.csv`
//! and `targets_optimum.csv` (copied from `/work/shared/data/seed-paper/`),
//! compared at the printed number of decimals. The statistics the paper does
//! not print are checked against independent computations written out here
//! from their definitions.

use dem_xcheck::doe::anova::{AnovaOptions, AnovaRow, FitModel, FitReport, SsType};
use dem_xcheck::doe::cli::{FitOutcome, FitRequest, RegionKind, fit, optimize_models};
use dem_xcheck::doe::desirability::exact_target_solutions;
use dem_xcheck::doe::model::ModelKind;
use nalgebra::{DMatrix, DVector};
use std::path::PathBuf;

const PB_FACTORS: [&str; 7] = ["M1", "M2", "M3", "M4", "M5", "M6", "M7"];
const CCD_FACTORS: [&str; 2] = ["x1_dgamma_coded", "x2_lambda_p_coded"];
const CODING: [&str; 2] = ["x1_dgamma_coded=12:4", "x2_lambda_p_coded=0.45:0.125"];

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures/seed-paper")
        .join(name)
}

/// Rows of a CSV as strings (header, rows).
fn read_rows(name: &str) -> Vec<Vec<String>> {
    let mut r = csv::Reader::from_path(fixture(name)).unwrap();
    r.records()
        .map(|rec| rec.unwrap().iter().map(|s| s.to_string()).collect())
        .collect()
}

/// True when `value` rounds to the printed number `printed` (at its decimals).
fn matches_printed(value: f64, printed: &str) -> bool {
    let decimals = printed.split_once('.').map_or(0, |(_, d)| d.len());
    let p: f64 = printed.parse().unwrap();
    (value - p).abs() <= 0.5 * 10f64.powi(-(decimals as i32)) + 1e-9
}

fn assert_printed(what: &str, value: f64, printed: &str) {
    assert!(
        matches_printed(value, printed),
        "{what}: computed {value:.6}, paper prints {printed}"
    );
}

fn pb_fit(response: &str) -> FitOutcome {
    fit(&FitRequest {
        design: fixture("table2_pb_design.csv"),
        factors: PB_FACTORS.iter().map(|s| s.to_string()).collect(),
        response: response.into(),
        model: ModelKind::Linear,
        dummy: vec!["M8".into()],
        coding: vec![],
        alpha_snap: true,
        reduce: None,
        options: AnovaOptions::default(),
    })
    .unwrap()
}

fn ccd_fit(response: &str, snap: bool, reduce: Option<f64>) -> FitOutcome {
    fit(&FitRequest {
        design: fixture("table5_ccd_design.csv"),
        factors: CCD_FACTORS.iter().map(|s| s.to_string()).collect(),
        response: response.into(),
        model: ModelKind::Quadratic,
        dummy: vec![],
        coding: CODING.iter().map(|s| s.to_string()).collect(),
        alpha_snap: snap,
        reduce,
        options: AnovaOptions {
            ss_type: SsType::Partial,
            curvature: true,
        },
    })
    .unwrap()
}

fn response_column(paper: &str) -> &'static str {
    match paper {
        "AOR" => "AOR_deg",
        "strain" => "axial_strain_pct",
        _ => panic!("unknown response {paper}"),
    }
}

fn row<'a>(r: &'a FitReport, source: &str) -> &'a AnovaRow {
    match source {
        "model" => &r.model,
        "residual" => &r.residual,
        "total" => &r.total,
        s => r
            .term_rows
            .iter()
            .find(|t| t.source == s)
            .unwrap_or_else(|| panic!("no row {s}")),
    }
}

/// Compare every printed cell of a paper ANOVA table.
fn compare_table(
    paper_csv: &str,
    name_map: &dyn Fn(&str) -> String,
    fitter: &dyn Fn(&str) -> FitOutcome,
) {
    let rows = read_rows(paper_csv);
    let mut checked = 0;
    for resp in ["AOR", "strain"] {
        let o = fitter(response_column(resp));
        for r in rows.iter().filter(|r| r[0] == resp) {
            let src = name_map(&r[1]);
            let got = row(&o.report, &src);
            let what = format!("{paper_csv} {resp} {}", r[1]);
            assert_printed(&format!("{what} SS"), got.ss, &r[2]);
            assert_eq!(got.df.to_string(), r[3], "{what} df");
            if !r[4].is_empty() {
                assert_printed(&format!("{what} MS"), got.ms, &r[4]);
                checked += 1;
            }
            if !r[5].is_empty() {
                assert_printed(&format!("{what} F"), got.f.unwrap(), &r[5]);
                assert_printed(&format!("{what} P"), got.p.unwrap(), &r[6]);
                checked += 2;
            }
            checked += 2;
        }
    }
    assert!(checked > 60, "only {checked} cells compared");
}

fn pb_name(paper: &str) -> String {
    match paper {
        "e" => "M1",
        "u_s" => "M2",
        "u_r" => "M3",
        "dgamma" => "M4",
        "lambda_p" => "M5",
        "X" => "M6",
        "K_tm" => "M7",
        s => s,
    }
    .to_string()
}

fn ccd_name(paper: &str) -> String {
    match paper {
        "x1" => "x1_dgamma_coded",
        "x2" => "x2_lambda_p_coded",
        "x1x2" => "x1_dgamma_coded*x2_lambda_p_coded",
        "x1^2" => "x1_dgamma_coded^2",
        "x2^2" => "x2_lambda_p_coded^2",
        s => s,
    }
    .to_string()
}

/// The 12-run Plackett–Burman matrix written out here from the generator
/// `+ + - + + + - - - + -` (Plackett & Burman 1946), independent of the crate.
fn pb12_by_hand() -> Vec<[f64; 11]> {
    let g = [1., 1., -1., 1., 1., 1., -1., -1., -1., 1., -1.];
    let mut m = Vec::new();
    for i in 0..11 {
        let mut r = [0.0; 11];
        for (j, v) in r.iter_mut().enumerate() {
            *v = g[(j + 11 - i) % 11];
        }
        m.push(r);
    }
    m.push([-1.0; 11]);
    m
}

#[test]
fn table3_plackett_burman_anova_both_responses() {
    compare_table("table3_pb_anova_paper.csv", &pb_name, &pb_fit);
}

#[test]
fn table3_residual_is_the_three_unprinted_columns_and_curvature_is_reported() {
    let design = read_rows("table2_pb_design.csv");
    let pb = pb12_by_hand();
    // The printed columns M1..M8 are the first 8 generator columns.
    for (i, r) in design.iter().take(12).enumerate() {
        for j in 0..8 {
            assert_eq!(
                r[1 + j].parse::<f64>().unwrap(),
                pb[i][j],
                "run {} M{}",
                i + 1,
                j + 1
            );
        }
    }
    for (resp, col) in [("AOR_deg", 9), ("axial_strain_pct", 10)] {
        let y: Vec<f64> = design.iter().map(|r| r[col].parse().unwrap()).collect();
        // SS of a ±1 contrast column over the 12 factorial runs: (Σ x y)²/12.
        let ss_col = |j: usize| (0..12).map(|i| pb[i][j] * y[i]).sum::<f64>().powi(2) / 12.0;
        let ss_m9_m11: f64 = (8..11).map(ss_col).sum();
        let o = pb_fit(resp);
        let r = &o.report;
        assert!(
            (r.residual.ss - ss_m9_m11).abs() < 1e-9,
            "{resp}: residual {} vs M9–M11 {}",
            r.residual.ss,
            ss_m9_m11
        );
        assert_eq!(r.residual.df, 3);
        // Model = the 7 factors plus the dummy M8.
        let m8 = ss_col(7);
        let m8_row = r.term_rows.iter().find(|t| t.source == "M8").unwrap();
        assert!((m8_row.ss - m8).abs() < 1e-9);
        assert_eq!(r.model.df, 8);
        // Orthogonal design: sequential and partial SS agree term by term.
        for (a, b) in r.ss_sequential.iter().zip(&r.ss_partial) {
            assert!((a - b).abs() < 1e-9 * (1.0 + a.abs()));
        }
        // Curvature: SS = n_F n_C (ȳ_F − ȳ_C)²/(n_F + n_C) (Montgomery eq. 6.30), 1 df.
        let yf = y[..12].iter().sum::<f64>() / 12.0;
        let yc = y[12];
        let ss_curv = 12.0 * 1.0 * (yf - yc).powi(2) / 13.0;
        let c = r.curvature.as_ref().expect("curvature row");
        assert!(
            (c.ss - ss_curv).abs() < 1e-9,
            "{resp}: curvature {} vs {}",
            c.ss,
            ss_curv
        );
        assert_eq!(c.df, 1);
        // Model + curvature + residual = corrected total (12 df).
        assert!((r.model.ss + c.ss + r.residual.ss - r.total.ss).abs() < 1e-9);
        assert_eq!(r.model.df + c.df + r.residual.df, 12);
        // The curvature F is tested against the 3-df residual; P from F(1, 3).
        let f = c.ss / (ss_m9_m11 / 3.0);
        assert!((c.f.unwrap() - f).abs() < 1e-9);
        // With one centre point there is no pure error.
        assert!(r.pure_error.is_none() && r.lack_of_fit.is_none());
    }
}

#[test]
fn table6_ccd_anova_both_responses_with_exact_sqrt2() {
    compare_table("table6_ccd_anova_paper.csv", &ccd_name, &|resp| {
        let o = ccd_fit(resp, true, None);
        assert_eq!(o.snapped, 4, "four ±1.414 cells snapped to ±√2");
        o
    });
}

#[test]
fn table6_is_not_reproduced_with_axial_points_at_1414() {
    // The notes: coding ±1.414 shifts sums of squares in the second decimal.
    let rows = read_rows("table6_ccd_anova_paper.csv");
    let mut mismatches = 0;
    for resp in ["AOR", "strain"] {
        let o = ccd_fit(response_column(resp), false, None);
        assert_eq!(o.snapped, 0);
        for r in rows.iter().filter(|r| r[0] == resp) {
            if !matches_printed(row(&o.report, &ccd_name(&r[1])).ss, &r[2]) {
                mismatches += 1;
            }
        }
    }
    assert!(mismatches > 0);
}

#[test]
fn eq2_coefficients_and_r2() {
    let eq = read_rows("eq2_paper_coefficients.csv");
    for r in &eq {
        let resp = response_column(&r[0]);
        let full = ccd_fit(resp, true, None);
        assert_printed(&format!("{resp} R²"), full.report.r2, &r[7]);
        assert_printed(&format!("{resp} adj R²"), full.report.adj_r2, &r[8]);
        // Eq. 2 is the hierarchical backward reduction (α = 0.05) of the full model.
        let red = ccd_fit(resp, true, Some(0.05));
        let names = ["intercept", "x1", "x2", "x1x2", "x1^2", "x2^2"];
        for (i, n) in names.iter().enumerate() {
            let src = if *n == "intercept" {
                "intercept".to_string()
            } else {
                ccd_name(n)
            };
            let j = red
                .report
                .terms
                .iter()
                .position(|t| t.name(&red.report.var_names) == src);
            match j {
                Some(j) => assert_printed(
                    &format!("{resp} {n}"),
                    red.report.coefficients[j],
                    &r[1 + i],
                ),
                None => assert_eq!(
                    r[1 + i],
                    "0",
                    "{resp}: term {n} dropped but the paper keeps it"
                ),
            }
        }
    }
}

/// Independent OLS by the normal equations, for PRESS and adequate precision.
fn normal_equations(x: &DMatrix<f64>, y: &DVector<f64>) -> DVector<f64> {
    (x.transpose() * x).try_inverse().unwrap() * x.transpose() * y
}

fn quad_row(x1: f64, x2: f64) -> [f64; 6] {
    [1.0, x1, x2, x1 * x2, x1 * x1, x2 * x2]
}

#[test]
fn ccd_statistics_the_paper_does_not_print() {
    let design = read_rows("table5_ccd_design.csv");
    let s2 = 2f64.sqrt();
    let coded = |v: &str| {
        let v: f64 = v.parse().unwrap();
        if (v.abs() - 1.414).abs() < 1e-9 {
            s2.copysign(v)
        } else {
            v
        }
    };
    for (resp, col) in [("AOR_deg", 3), ("axial_strain_pct", 4)] {
        let o = ccd_fit(resp, true, None);
        let r = &o.report;
        let y: Vec<f64> = design.iter().map(|r| r[col].parse().unwrap()).collect();
        // Pure error from the five centre replicates (runs 9–13).
        let c = &y[8..13];
        let cm = c.iter().sum::<f64>() / 5.0;
        let pe: f64 = c.iter().map(|v| (v - cm).powi(2)).sum();
        let p = r.pure_error.as_ref().unwrap();
        assert!((p.ss - pe).abs() < 1e-9 && p.df == 4);
        let lof = r.lack_of_fit.as_ref().unwrap();
        assert!((lof.ss - (r.residual.ss - pe)).abs() < 1e-9 && lof.df == 3);
        assert!((lof.f.unwrap() - (lof.ss / 3.0) / (pe / 4.0)).abs() < 1e-9);
        // PRESS by leaving each run out and refitting.
        let rows: Vec<[f64; 6]> = design
            .iter()
            .map(|r| quad_row(coded(&r[1]), coded(&r[2])))
            .collect();
        let mut press = 0.0;
        for i in 0..13 {
            let keep: Vec<usize> = (0..13).filter(|&j| j != i).collect();
            let x = DMatrix::from_fn(12, 6, |a, b| rows[keep[a]][b]);
            let yy = DVector::from_iterator(12, keep.iter().map(|&j| y[j]));
            let b = normal_equations(&x, &yy);
            let pred: f64 = (0..6).map(|k| rows[i][k] * b[k]).sum();
            press += (y[i] - pred).powi(2);
        }
        assert!(
            (r.press.unwrap() - press).abs() < 1e-8 * press,
            "{resp} PRESS"
        );
        let sst: f64 = y
            .iter()
            .map(|v| (v - y.iter().sum::<f64>() / 13.0).powi(2))
            .sum();
        assert!((r.pred_r2.unwrap() - (1.0 - press / sst)).abs() < 1e-10);
        // Adequate precision (Design-Expert): (max ŷ − min ŷ)/sqrt(p σ̂²/n).
        let x = DMatrix::from_fn(13, 6, |a, b| rows[a][b]);
        let b = normal_equations(&x, &DVector::from_column_slice(&y));
        let fitted = &x * &b;
        let sse: f64 = (0..13).map(|i| (y[i] - fitted[i]).powi(2)).sum();
        let ap = (fitted.max() - fitted.min()) / (6.0 * (sse / 7.0) / 13.0).sqrt();
        assert!(
            (r.adeq_precision.unwrap() - ap).abs() < 1e-8,
            "{resp} adeq precision"
        );
        // The paper: "the accuracy of central composite test is greater than 4".
        assert!(ap > 4.0);
    }
}

fn paper_targets() -> (f64, f64, f64, f64, u8, u8) {
    let rows = read_rows("targets_optimum.csv");
    let get = |k: &str| rows.iter().find(|r| r[0] == k).unwrap()[1].clone();
    (
        get("target_AOR").parse().unwrap(),
        get("target_axial_strain").parse().unwrap(),
        get("opt_dgamma").parse().unwrap(),
        get("opt_lambda_p").parse().unwrap(),
        get("importance_AOR").parse().unwrap(),
        get("importance_strain").parse().unwrap(),
    )
}

/// The reduced (Eq. 2 structure) models, with coefficients either refitted
/// or replaced by the paper's printed Eq. 2 values.
fn paper_models(printed: bool) -> Vec<FitModel> {
    let eq = read_rows("eq2_paper_coefficients.csv");
    ["AOR", "strain"]
        .iter()
        .map(|resp| {
            let mut m = ccd_fit(response_column(resp), true, Some(0.05)).model;
            if printed {
                let r = eq.iter().find(|r| &r[0] == resp).unwrap();
                let names = ["1", "x1", "x2", "x1x2", "x1^2", "x2^2"];
                let powers = [[0, 0], [1, 0], [0, 1], [1, 1], [2, 0], [0, 2]];
                for (t, c) in m.terms.iter().zip(m.coefficients.iter_mut()) {
                    let i = powers.iter().position(|p| p[..] == t.powers[..]).unwrap();
                    assert_ne!(r[1 + i], "0", "{resp} {}", names[i]);
                    *c = r[1 + i].parse().unwrap();
                }
            }
            m
        })
        .collect()
}

#[test]
fn optimum_is_among_the_exact_solutions_and_the_others_are_reported() {
    let (t_aor, t_strain, dg, lp, _, _) = paper_targets();
    let s2 = 2f64.sqrt();
    for printed in [true, false] {
        let models = paper_models(printed);
        let (sols, degenerate) =
            exact_target_solutions(&models, &[(0, t_aor), (1, t_strain)]).unwrap();
        assert!(!degenerate);
        // Each solution really solves both equations.
        for s in &sols {
            assert!((models[0].predict(s) - t_aor).abs() < 1e-8);
            assert!((models[1].predict(s) - t_strain).abs() < 1e-8);
        }
        assert_eq!(sols.len(), 4, "printed={printed}: {sols:?}");
        let nat: Vec<(f64, f64)> = sols
            .iter()
            .map(|s| (12.0 + 4.0 * s[0], 0.45 + 0.125 * s[1]))
            .collect();
        // Δγ = 7.32 J/m², λp = 0.543 is not an exact solution of the printed
        // Eq. 2 (Design-Expert stops at D slightly below 1): the nearest exact
        // solution is Δγ = 7.300 / 7.305 J/m², λp = 0.5439 / 0.5440 (printed /
        // refitted coefficients). Accept one solution within 0.02 J/m² and 0.002,
        // i.e. within 0.005 and 0.016 coded units.
        let hit: Vec<usize> = (0..4)
            .filter(|&i| (nat[i].0 - dg).abs() <= 0.021 && (nat[i].1 - lp).abs() <= 0.0015)
            .collect();
        assert_eq!(hit.len(), 1, "printed={printed}: {nat:?}");
        // The paper's printed point is nearly on target: within 0.3° and 0.3 %.
        let xp = [(dg - 12.0) / 4.0, (lp - 0.45) / 0.125];
        assert!(
            (models[0].predict(&xp) - t_aor).abs() < 0.3,
            "{}",
            models[0].predict(&xp)
        );
        assert!(
            (models[1].predict(&xp) - t_strain).abs() < 0.3,
            "{}",
            models[1].predict(&xp)
        );
        // Which lie inside the rotatable circle (r = √2) and the axial square.
        let in_circle: Vec<usize> = (0..4)
            .filter(|&i| sols[i][0].hypot(sols[i][1]) <= s2)
            .collect();
        let in_square: Vec<usize> = (0..4)
            .filter(|&i| sols[i][0].abs().max(sols[i][1].abs()) <= s2)
            .collect();
        assert_eq!(
            in_circle, hit,
            "only the paper's optimum lies inside the circle"
        );
        assert_eq!(
            in_square.len(),
            2,
            "two solutions lie inside the axial square"
        );
    }
}

#[test]
fn desirability_search_finds_every_optimum() {
    let (t_aor, t_strain, dg, lp, r1, r2) = paper_targets();
    assert_eq!((r1, r2), (3, 4));
    let targets = [
        ("AOR_deg".to_string(), t_aor),
        ("axial_strain_pct".to_string(), t_strain),
    ];
    // Circle: the single D = 1 point is the paper's optimum.
    let o = optimize_models(
        paper_models(false),
        &targets,
        &[r1, r2],
        RegionKind::Circle,
        0.95,
    )
    .unwrap();
    assert_eq!(o.optima.len(), 1);
    let p = &o.optima[0];
    assert!((p.d - 1.0).abs() < 1e-9);
    assert!(
        (p.natural[0].unwrap() - dg).abs() < 0.02 && (p.natural[1].unwrap() - lp).abs() < 0.002
    );
    assert_eq!(o.exact.len(), 4);
    assert_eq!(o.exact.iter().filter(|p| p.inside_circle).count(), 1);
    // Axial square: D = 1 at two points, both must be returned.
    let o = optimize_models(
        paper_models(false),
        &targets,
        &[r1, r2],
        RegionKind::Box,
        0.95,
    )
    .unwrap();
    assert_eq!(o.optima.len(), 2, "{:?}", o.optima);
    for p in &o.optima {
        assert!((p.d - 1.0).abs() < 1e-9);
        assert!(
            o.exact
                .iter()
                .any(|e| (e.coded[0] - p.coded[0]).abs() < 1e-6
                    && (e.coded[1] - p.coded[1]).abs() < 1e-6)
        );
        // 95 % prediction intervals contain the target and are centred on it.
        for (name, y, lo, hi) in &p.predictions {
            assert!(lo < y && y < hi, "{name}");
            assert!(((lo + hi) / 2.0 - y).abs() < 1e-9);
        }
    }
}

#[test]
fn prediction_interval_by_hand_at_the_optimum() {
    // ŷ ± t(0.975; 8) sqrt(σ̂² (1 + x₀ᵀ(XᵀX)⁻¹x₀)) for the reduced AOR model,
    // computed here with the normal equations.
    let design = read_rows("table5_ccd_design.csv");
    let s2 = 2f64.sqrt();
    let coded = |v: &str| {
        let v: f64 = v.parse().unwrap();
        if (v.abs() - 1.414).abs() < 1e-9 {
            s2.copysign(v)
        } else {
            v
        }
    };
    let row = |x1: f64, x2: f64| [1.0, x1, x2, x1 * x1, x2 * x2];
    let rows: Vec<[f64; 5]> = design
        .iter()
        .map(|r| row(coded(&r[1]), coded(&r[2])))
        .collect();
    let y: Vec<f64> = design.iter().map(|r| r[3].parse().unwrap()).collect();
    let x = DMatrix::from_fn(13, 5, |a, b| rows[a][b]);
    let inv = (x.transpose() * &x).try_inverse().unwrap();
    let b = &inv * x.transpose() * DVector::from_column_slice(&y);
    let fitted = &x * &b;
    let sse: f64 = (0..13).map(|i| (y[i] - fitted[i]).powi(2)).sum();
    let x0 = DVector::from_row_slice(&row(-1.17, 0.744));
    let q = (x0.transpose() * &inv * &x0)[0];
    let t = 2.306004; // t(0.975; 8), standard table value
    let half = t * (sse / 8.0 * (1.0 + q)).sqrt();
    let m = &paper_models(false)[0];
    let (lo, hi) = m.prediction_interval(&[-1.17, 0.744], 0.95).unwrap();
    assert!(
        ((hi - lo) / 2.0 - half).abs() < 1e-5,
        "{} vs {half}",
        (hi - lo) / 2.0
    );
}

#[test]
fn fit_json_carries_the_coding_to_optimize() {
    use dem_xcheck::doe::anova::SsType;
    use dem_xcheck::doe::cli::{DoeCommand, optimize, run};
    let dir = tempfile::tempdir().unwrap();
    let mut files = Vec::new();
    for resp in ["AOR_deg", "axial_strain_pct"] {
        let json = dir.path().join(format!("{resp}.json"));
        let cmd = DoeCommand::Fit {
            design: fixture("table5_ccd_design.csv"),
            factors: CCD_FACTORS.iter().map(|s| s.to_string()).collect(),
            response: resp.into(),
            model: ModelKind::Quadratic,
            dummy: vec![],
            coding: CODING.iter().map(|s| s.to_string()).collect(),
            no_alpha_snap: false,
            reduce: Some(0.05),
            ss: SsType::Partial,
            no_curvature: false,
            json: Some(json.clone()),
        };
        assert_eq!(run(&cmd).unwrap(), 0);
        files.push(json);
    }
    let (t_aor, t_strain, dg, lp, r1, r2) = paper_targets();
    let o = optimize(
        &files,
        &[
            format!("AOR_deg={t_aor}"),
            format!("axial_strain_pct={t_strain}"),
        ],
        &[r1, r2],
        RegionKind::Circle,
        0.95,
    )
    .unwrap();
    assert!((o.alpha - 2f64.sqrt()).abs() < 1e-15);
    assert_eq!(o.optima.len(), 1);
    let n = &o.optima[0].natural;
    assert!(
        (n[0].unwrap() - dg).abs() < 0.02 && (n[1].unwrap() - lp).abs() < 0.002,
        "{n:?}"
    );
    // A target outside the observed response range is bad input.
    assert!(
        optimize(
            &files,
            &["AOR_deg=99".into()],
            &[3],
            RegionKind::Circle,
            0.95
        )
        .is_err()
    );
    // A broken JSON file names line and column.
    let bad = dir.path().join("bad.json");
    std::fs::write(&bad, "{\n  \"response\": 3\n}").unwrap();
    let e = optimize(&[bad], &[], &[], RegionKind::Circle, 0.95).unwrap_err();
    assert!(e.to_string().contains("bad.json:2:"), "{e}");
}

#[test]
fn pb_design_command_rebuilds_table2() {
    use dem_xcheck::doe::cli::{DesignKind, DoeCommand, run};
    use dem_xcheck::doe::design::CcdAlpha;
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("pb.csv");
    let cmd = DoeCommand::Design {
        kind: DesignKind::Pb,
        factors: 8,
        centre: 1,
        alpha: CcdAlpha::Rotatable,
        coding: vec!["x4=12:8".into()],
        out: out.clone(),
    };
    assert_eq!(run(&cmd).unwrap(), 0);
    let mut r = csv::Reader::from_path(&out).unwrap();
    let rows: Vec<Vec<String>> = r
        .records()
        .map(|x| x.unwrap().iter().map(String::from).collect())
        .collect();
    let table2 = read_rows("table2_pb_design.csv");
    assert_eq!(rows.len(), 13);
    for (a, b) in rows.iter().zip(&table2) {
        // columns run, x1..x8 (then D1..D3 and x4_natural) vs run, M1..M8.
        for j in 1..=8 {
            assert_eq!(a[j].parse::<f64>().unwrap(), b[j].parse::<f64>().unwrap());
        }
    }
    // Table 1: surface energy 4 / 20 J/m² at ∓1, 12 at the centre.
    let nat: Vec<f64> = rows.iter().map(|r| r[12].parse().unwrap()).collect();
    assert_eq!((nat[0], nat[1], nat[12]), (20.0, 4.0, 12.0));
}
