//! Live cross-check (cargo feature `live-engines`): runs every deck now, checks
//! that the engine reproduces the recorded reference within 1e-12 of max |F| and
//! that the Rust curve passes the tolerance policy. A missing engine FAILS with
//! "not run: <engine> not found"; it never passes silently.

#![cfg(feature = "live-engines")]

mod common;

use common::*;
use dem_xcheck::compare::check_engine;
use dem_xcheck::engine::{EngineKind, process, run_case};

/// Relative tolerance of a rerun against the recorded reference.
const RERUN_TOL: f64 = 1e-12;

fn live(kind: EngineKind) {
    let exe = process::find_engine(kind).unwrap_or_else(|e| panic!("{e}"));
    let version = process::version(kind, &exe).unwrap_or_else(|e| panic!("{e}"));
    let expected = match kind {
        EngineKind::Liggghts => "LIGGGHTS-PUBLIC 3.8.0",
        EngineKind::Yade => "2023.02a",
    };
    assert!(
        version.contains(expected),
        "{kind} version `{version}`: the reference is for {expected}"
    );
    let tmp = tempfile::tempdir().unwrap();
    let mut problems = vec![];
    let cases = mapped(kind);
    assert!(cases.len() >= 5);
    for case in &cases {
        let run = run_case(kind, case, tmp.path()).unwrap_or_else(|e| panic!("{e}"));
        let got = &run.output.curve;
        let rec = recorded(kind, &case.name);
        assert_eq!(
            got.points.len(),
            rec.points.len(),
            "{kind} {}: point count differs from the reference",
            case.name
        );
        let fmax = rec
            .points
            .iter()
            .map(|p| p.force_n.abs())
            .fold(0.0, f64::max)
            .max(1e-300);
        let omax = rec
            .points
            .iter()
            .map(|p| p.overlap_m.abs())
            .fold(0.0, f64::max)
            .max(1e-300);
        for (a, b) in rec.points.iter().zip(&got.points) {
            assert_eq!(a.step, b.step, "{kind} {}", case.name);
            assert!(
                (a.force_n - b.force_n).abs() <= RERUN_TOL * fmax,
                "{kind} {} step {}: F {} vs recorded {}",
                case.name,
                a.step,
                b.force_n,
                a.force_n
            );
            assert!(
                (a.overlap_m - b.overlap_m).abs() <= RERUN_TOL * omax,
                "{kind} {} step {}: δ {} vs recorded {}",
                case.name,
                a.step,
                b.overlap_m,
                a.overlap_m
            );
        }
        if let (Some(a), Some(b)) = (recorded_restitution(kind, &case.name), run.restitution) {
            assert!(
                (a - b).abs() <= RERUN_TOL,
                "{kind} {}: restitution {b} vs recorded {a}",
                case.name
            );
        }
        let f = failures(&check_engine(case, kind, got, run.restitution));
        if !f.is_empty() {
            problems.push(f);
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn liggghts_live_reproduces_the_reference_and_the_rust_curves() {
    live(EngineKind::Liggghts);
}

#[test]
fn yade_live_reproduces_the_reference_and_the_rust_curves() {
    live(EngineKind::Yade);
}

/// Every shrunk disagreement ever found by the differential fuzzer agrees now.
#[test]
fn fuzz_regression_cases_agree() {
    let dir = root().join("fixtures/fuzz-regressions");
    let tmp = tempfile::tempdir().unwrap();
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        let Some(stem) = name.strip_suffix(".case.input") else {
            continue;
        };
        let kind = if stem.contains("_yade_") {
            EngineKind::Yade
        } else {
            EngineKind::Liggghts
        };
        let case = dem_xcheck::case::load(&p).unwrap_or_else(|e| panic!("{e}"));
        let run = run_case(kind, &case, tmp.path()).unwrap_or_else(|e| panic!("{e}"));
        let f = failures(&check_engine(
            &case,
            kind,
            &run.output.curve,
            run.restitution,
        ));
        assert!(f.is_empty(), "{stem}:\n{f}");
        n += 1;
    }
    assert!(n >= 2);
}

/// A short differential fuzzing campaign per engine: no disagreement beyond the
/// policy that no known quirk explains.
#[test]
fn differential_fuzzing_finds_no_unexplained_disagreement() {
    for kind in EngineKind::ALL {
        let tmp = tempfile::tempdir().unwrap();
        let r = dem_xcheck::engine::fuzz::fuzz_engines(kind, 3, 20261212, tmp.path())
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(r.cases_run, 3);
        let unexplained: Vec<String> = r
            .disagreements
            .iter()
            .filter(|d| d.known_quirk.is_none())
            .map(|d| format!("{}:\n{}", d.case, failures(&d.failures)))
            .collect();
        assert!(unexplained.is_empty(), "{}", unexplained.join("\n"));
    }
}

/// `engine::reference::regenerate` (the lead's `xcheck reference regenerate`):
/// writes both engine folders with manifests, and leaves the output untouched when
/// a case fails.
#[test]
fn regenerate_writes_both_folders_and_is_all_or_nothing() {
    let cases = tempfile::tempdir().unwrap();
    let out = tempfile::tempdir().unwrap();
    for name in ["engine_luding_wall_native", "engine_hertz_pp"] {
        std::fs::copy(
            cases_dir().join(format!("{name}.toml")),
            cases.path().join(format!("{name}.toml")),
        )
        .unwrap();
    }
    dem_xcheck::engine::reference::regenerate(cases.path(), out.path())
        .unwrap_or_else(|e| panic!("{e}"));
    let l =
        dem_xcheck::engine::reference::read_manifest(&out.path().join("liggghts-3.8.0")).unwrap();
    let y =
        dem_xcheck::engine::reference::read_manifest(&out.path().join("yade-2023.02a")).unwrap();
    assert_eq!(l.cases.keys().collect::<Vec<_>>(), ["engine_hertz_pp"]);
    assert_eq!(y.cases.len(), 2);
    let before = std::fs::read(out.path().join("yade-2023.02a/manifest.json")).unwrap();
    std::fs::write(cases.path().join("broken.toml"), "[case]\nname = 1\n").unwrap();
    assert!(dem_xcheck::engine::reference::regenerate(cases.path(), out.path()).is_err());
    assert_eq!(
        std::fs::read(out.path().join("yade-2023.02a/manifest.json")).unwrap(),
        before
    );
}
