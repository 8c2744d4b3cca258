//! Robustness: the engine-output parsers, `Curve::from_csv`, the comparison and
//! `case::parse` never panic, on arbitrary bytes and on truncated or garbled real
//! outputs and case files. Failing inputs are kept in `fixtures/fuzz-regressions/`.

mod common;

use std::path::Path;

use common::*;
use dem_xcheck::compare::{compare_curves, key_points};
use dem_xcheck::curve::Curve;
use dem_xcheck::engine::{EngineKind, mapping, parse_output};
use proptest::prelude::*;
use proptest::test_runner::{Config, FileFailurePersistence};

fn config(cases: u32) -> Config {
    Config {
        cases: std::env::var("PROPTEST_CASES")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(cases),
        failure_persistence: Some(Box::new(FileFailurePersistence::Direct(
            "fixtures/fuzz-regressions/proptest-parsers.txt",
        ))),
        ..Config::default()
    }
}

/// Feeds one input to every parser; only panics count as failures.
fn exercise(bytes: &[u8]) {
    let text = String::from_utf8_lossy(bytes);
    for kind in EngineKind::ALL {
        if let Ok(o) = parse_output(kind, &text) {
            let k = key_points(&o.curve);
            assert!(k.peak_force_n.is_finite());
            let _ = compare_curves("fuzz", &o.curve, &o.curve, 1e-6, "fuzz");
        }
    }
    if let Ok(c) = Curve::from_csv(&text, Path::new("fuzz.csv"), "fuzz") {
        let _ = key_points(&c);
        let _ = compare_curves("fuzz", &c, &c, 1e-6, "fuzz");
    }
    if let Ok(case) = dem_xcheck::case::parse(&text, Path::new("fuzz.toml"), "0") {
        for kind in EngineKind::ALL {
            let _ = mapping(kind, &case);
        }
    }
}

/// Real engine outputs in the deck format, rebuilt from the recorded curves.
fn real_outputs() -> Vec<String> {
    let mut v = vec![];
    for kind in EngineKind::ALL {
        for name in [
            "eepa_pp_cycle",
            "engine_luding_pp_native",
            "engine_collision_hertz_e05",
        ] {
            let dir = dem_xcheck::engine::reference::folder(&reference_root(), kind);
            let Ok(c) = dem_xcheck::engine::reference::load_curve(&dir, kind, name) else {
                continue;
            };
            let mut s = format!("# dem-xcheck {name} | step time_s overlap_m force_n\n");
            for p in c.points.iter().take(200) {
                s.push_str(&format!(
                    "{} {:e} {:e} {:e}\n",
                    p.step, p.time_s, p.overlap_m, p.force_n
                ));
            }
            v.push(s);
            v.push(c.to_csv().lines().take(200).collect::<Vec<_>>().join("\n"));
        }
    }
    assert!(v.len() >= 4);
    v
}

fn real_cases() -> Vec<String> {
    dem_xcheck::engine::reference::case_files(&cases_dir())
        .unwrap()
        .iter()
        .map(|f| std::fs::read_to_string(f).unwrap())
        .collect()
}

/// Truncates at `cut` (as a fraction) and overwrites `n` bytes chosen by `seeds`.
fn garble(s: &str, cut: f64, edits: &[(usize, u8)]) -> Vec<u8> {
    let mut b = s.as_bytes().to_vec();
    b.truncate(((b.len() as f64) * cut) as usize);
    let len = b.len();
    for &(i, x) in edits {
        if len > 0 {
            b[i % len] = x;
        }
    }
    b
}

proptest! {
    #![proptest_config(config(256))]

    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..2048)) {
        exercise(&bytes);
    }

    #[test]
    fn arbitrary_number_lines_never_panic(lines in proptest::collection::vec("[0-9eE+\\-. naif#]{0,60}", 0..40)) {
        exercise(lines.join("\n").as_bytes());
    }

    #[test]
    fn garbled_real_outputs_never_panic(which in 0usize..64, cut in 0.0f64..1.0, edits in proptest::collection::vec((any::<usize>(), any::<u8>()), 0..8)) {
        let outs = real_outputs();
        exercise(&garble(&outs[which % outs.len()], cut, &edits));
    }

    #[test]
    fn garbled_real_cases_never_panic(which in 0usize..64, cut in 0.0f64..1.0, edits in proptest::collection::vec((any::<usize>(), any::<u8>()), 0..6)) {
        let cases = real_cases();
        exercise(&garble(&cases[which % cases.len()], cut, &edits));
    }
}

#[test]
fn untouched_real_outputs_parse() {
    for s in real_outputs().iter().filter(|s| s.starts_with('#')) {
        let o = parse_output(EngineKind::Liggghts, s).unwrap();
        assert!(o.curve.points.len() > 10);
    }
}

#[test]
fn regressions_never_panic() {
    let dir = root().join("fixtures/fuzz-regressions");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "input") {
            exercise(&std::fs::read(&p).unwrap());
            n += 1;
        }
    }
    assert!(n >= 5, "regression inputs missing in {}", dir.display());
}

#[test]
fn parser_errors_are_specific() {
    let e = parse_output(EngineKind::Yade, "50 5e-05 1e-6 nan\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("non-finite") && e.contains("line 1"), "{e}");
    let e = parse_output(EngineKind::Liggghts, "# nothing\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("no data"), "{e}");
    let e = parse_output(EngineKind::Liggghts, "1 2 3\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("expected 4 or 5 columns"), "{e}");
}
