//! Bad input is data: `fixtures/bad/*.toml` holds inputs separated by `+++`, each
//! followed by a `#^` line with the text its error must contain. Each is loaded
//! through the library and through `xcheck pair`: exit code 2, no panic, no output.

use std::path::Path;
use std::process::Command;

fn blocks() -> Vec<(String, String)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/bad");
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let text = std::fs::read_to_string(entry.unwrap().path()).unwrap();
        for block in text.split("\n+++\n").skip(1) {
            let (input, expect) = block
                .rsplit_once("\n#^ ")
                .expect("each block ends with a #^ line");
            out.push((input.to_string() + "\n", expect.trim().to_string()));
        }
    }
    assert!(
        out.len() >= 15,
        "the bad-input catalogue lost entries: {}",
        out.len()
    );
    out
}

#[test]
fn every_bad_case_names_file_field_and_range() {
    for (input, expect) in blocks() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("bad.toml");
        std::fs::write(&file, &input).unwrap();
        let err = dem_xcheck::case::load(&file)
            .expect_err(&expect)
            .to_string();
        let shown = err
            .replace(&dir.path().display().to_string(), "")
            .replace("/bad.toml", "bad.toml");
        assert!(shown.contains(&expect), "expected `{expect}` in `{shown}`");
    }
}

#[test]
fn cli_exits_2_and_writes_nothing_on_bad_input() {
    for (input, expect) in blocks() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("bad.toml");
        std::fs::write(&file, &input).unwrap();
        let out = dir.path().join("out");
        let r = Command::new(env!("CARGO_BIN_EXE_xcheck"))
            .arg("pair")
            .arg(&file)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert_eq!(r.status.code(), Some(2), "{expect}");
        let stderr = String::from_utf8_lossy(&r.stderr);
        assert!(
            stderr.starts_with("error: ") && !stderr.contains("panicked"),
            "{stderr}"
        );
        assert!(!out.exists(), "a failed run left output for `{expect}`");
    }
}

#[test]
fn repose_deck_with_a_bad_scale_or_field_exits_2_naming_it() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().unwrap();
    let good =
        std::fs::read_to_string(root.join("fixtures/bulk/ci/repose_cylinder_eepa.toml")).unwrap();
    let bad = dir.path().join("bad_repose.toml");
    std::fs::write(
        &bad,
        good.replace("lift_speed_m_s = 0.05", "lift_speed_m_s = -0.05"),
    )
    .unwrap();
    for (cfg, scale, expect) in [
        (
            root.join("fixtures/bulk/ci/repose_cylinder_eepa.toml"),
            "1.5",
            "scale 1.5 is outside (0, 1]",
        ),
        (bad.clone(), "0.25", "repose.lift_speed_m_s"),
    ] {
        let out = dir.path().join("out");
        let r = Command::new(env!("CARGO_BIN_EXE_xcheck"))
            .args(["deck", "--engine", "liggghts"])
            .arg(&cfg)
            .args(["--seed", "1", "--scale", scale, "--out"])
            .arg(&out)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains(expect), "expected `{expect}` in `{stderr}`");
        assert!(!stderr.contains("panicked"), "{stderr}");
        assert!(!out.exists(), "output written on bad input");
    }
}

#[test]
fn gap_bench_diagnosis_options_out_of_range_exit_2_naming_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    for (flag, value, expect) in [
        (
            "--score",
            "best",
            "`best` is not a score (heldout or pooled)",
        ),
        (
            "--train-alpha",
            "1.5",
            "`1.5` is not a significance level in (0, 1)",
        ),
        ("--threshold", "0", "`0` is not a positive number"),
        (
            "--cases",
            "nope#1",
            "--cases: no case `nope#1` in this bench",
        ),
        (
            "--check-quantities",
            "spring_back",
            "unknown compression quantity `spring_back`",
        ),
        (
            "--check-quantities",
            "axial_strain",
            "`axial_strain` is fitted too (--quantities)",
        ),
    ] {
        let r = Command::new(env!("CARGO_BIN_EXE_xcheck"))
            .args(["gap", "bench", "--bulk", flag, value, "--out"])
            .arg(&out)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{stderr}");
        assert!(
            stderr.contains(flag) && stderr.contains(expect),
            "expected `{flag}` and `{expect}` in `{stderr}`"
        );
        assert!(!out.exists(), "output written on bad input");
    }
}

#[test]
fn gap_store_build_must_be_a_sha256_and_needs_a_store() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let store = dir.path().join("runs");
    let short = ["--store-build", "04e3cf48"];
    let hex64 = "04e3cf4801df7012b3d8c43f53b734f68ec162f756ddae9790b5423a5d4a55f9";
    for (args, expect) in [
        (
            vec!["--store", store.to_str().unwrap(), short[0], short[1]],
            "`04e3cf48` is not a build id (64 hex digits)",
        ),
        (
            vec!["--store-build", hex64],
            "the following required arguments were not provided",
        ),
    ] {
        let r = Command::new(env!("CARGO_BIN_EXE_xcheck"))
            .args(["gap", "bench", "--bulk", "--out"])
            .arg(&out)
            .args(&args)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{stderr}");
        assert!(
            stderr.contains("--store") && stderr.contains(expect),
            "expected `{expect}` in `{stderr}`"
        );
        assert!(
            !out.exists() && !store.exists(),
            "output written on bad input"
        );
    }
}
