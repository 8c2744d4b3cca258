//! The `xcheck` binary: exit codes, outputs and their formats.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn xcheck(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_xcheck"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap()
}

fn cases_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/cases")
}

#[test]
fn verify_passes_and_writes_a_report() {
    let out = tempfile::tempdir().unwrap();
    let r = xcheck(&["verify", "--out", out.path().to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert_eq!(r.status.code(), Some(0), "{stdout}");
    assert!(
        stdout
            .lines()
            .last()
            .unwrap()
            .ends_with(" passed, 0 failed"),
        "{stdout}"
    );
    for f in [
        "checks.json",
        "report.md",
        "eepa_liggghts_fixture.csv",
        "eepa_liggghts_fixture.svg",
    ] {
        assert!(out.path().join(f).is_file(), "{f}");
    }
    let csv = std::fs::read_to_string(out.path().join("eepa_liggghts_fixture.csv")).unwrap();
    assert!(csv.starts_with("step,time_s,overlap_m,force_n,branch\n"));
    let svg = std::fs::read_to_string(out.path().join("eepa_liggghts_fixture.svg")).unwrap();
    assert!(
        svg.starts_with("<svg") && svg.contains("adhesive") && svg.trim_end().ends_with("</svg>")
    );
}

#[test]
fn verify_json_has_one_row_per_check() {
    let r = xcheck(&["verify", "--json"]);
    assert_eq!(r.status.code(), Some(0));
    let rows: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
    let rows = rows.as_array().unwrap();
    assert!(rows.len() >= 100);
    for k in [
        "case", "quantity", "expected", "got", "rel_err", "tol", "pass", "source",
    ] {
        assert!(rows[0].get(k).is_some(), "{k}");
    }
}

#[test]
fn a_failing_check_exits_1() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(cases_dir().join("eepa_liggghts_fixture.toml")).unwrap();
    // The published peak force is 1.4652e-2 N; claim 10 % more.
    let wrong = text.replacen("value = 1.4652e-2", "value = 1.6117e-2", 1);
    assert_ne!(wrong, text);
    std::fs::write(dir.path().join("wrong.toml"), wrong).unwrap();
    let r = xcheck(&["verify", "--cases", dir.path().to_str().unwrap()]);
    assert_eq!(r.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&r.stdout).contains("FAIL"));
}

#[test]
fn bad_input_exits_2_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(cases_dir().join("eepa_liggghts_fixture.toml")).unwrap();
    std::fs::write(
        dir.path().join("bad.toml"),
        text.replacen("lambda_p = 0.543", "lambda_p = 1.5", 1),
    )
    .unwrap();
    let r = xcheck(&["verify", "--cases", dir.path().to_str().unwrap()]);
    assert_eq!(r.status.code(), Some(2));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        err.contains("bad.toml:")
            && err.contains("law.normal.lambda_p")
            && err.contains("0 <= λp < 1"),
        "{err}"
    );
}

#[test]
fn pair_writes_csv_and_svg() {
    let out = tempfile::tempdir().unwrap();
    let case = cases_dir().join("eepa_pp_cycle.toml");
    let r = xcheck(&[
        "pair",
        case.to_str().unwrap(),
        "--out",
        out.path().to_str().unwrap(),
    ]);
    assert_eq!(r.status.code(), Some(0));
    let csv = std::fs::read_to_string(out.path().join("eepa_pp_cycle.csv")).unwrap();
    // 48 000 steps written every 50 steps, plus step 0.
    assert_eq!(csv.lines().count(), 1 + 961);
    assert!(out.path().join("eepa_pp_cycle.svg").is_file());
}

#[test]
fn cases_lists_the_catalogue() {
    let r = xcheck(&["cases"]);
    assert_eq!(r.status.code(), Some(0));
    let n = std::fs::read_dir(cases_dir())
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .path()
                .extension()
                .is_some_and(|x| x == "toml")
        })
        .count();
    assert_eq!(String::from_utf8_lossy(&r.stdout).lines().count(), n);
}

#[test]
fn doe_fit_reproduces_table_6() {
    let design =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/seed-paper/table5_ccd_design.csv");
    let r = xcheck(&[
        "doe",
        "fit",
        design.to_str().unwrap(),
        "--factors",
        "x1_dgamma_coded,x2_lambda_p_coded",
        "--response",
        "AOR_deg",
        "--model",
        "quadratic",
    ]);
    assert_eq!(r.status.code(), Some(0));
    let s = String::from_utf8_lossy(&r.stdout);
    // Table 6 of the paper: model SS 658.76, F 12.75, P 0.0021.
    let model: Vec<f64> = s
        .lines()
        .find(|l| l.starts_with("Model"))
        .unwrap()
        .split_whitespace()
        .skip(1)
        .map(|v| v.parse().unwrap())
        .collect();
    let round = |v: f64, d: i32| (v * 10f64.powi(d)).round() / 10f64.powi(d);
    assert_eq!(
        (
            round(model[0], 2),
            model[1],
            round(model[3], 2),
            round(model[4], 4)
        ),
        (658.76, 5.0, 12.75, 0.0021),
        "{s}"
    );
}
