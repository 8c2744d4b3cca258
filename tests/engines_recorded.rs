//! The Rust curves (`pair::run`) against the recorded engine curves in
//! `reference/` under the tolerance policy of each case × engine. Always runs;
//! no engine needed. Also the engine quirk tests, each showing the engine's
//! behaviour next to the `liggghts` and `thakur` variants.

mod common;

use common::*;
use dem_xcheck::compare::check_engine;
use dem_xcheck::engine::{EngineKind, mapping, reference};

fn recorded_against_rust(kind: EngineKind) {
    let dir = reference::folder(&reference_root(), kind);
    let manifest = reference::read_manifest(&dir).unwrap_or_else(|e| panic!("{e}"));
    let mut checked = 0;
    let mut problems = vec![];
    for case in all_cases() {
        let csv = dir.join(format!("{}.csv", case.name));
        match mapping(kind, &case) {
            Err(_) => {
                if csv.exists() {
                    problems.push(format!(
                        "{}: stale reference {} for a case without counterpart",
                        case.name,
                        csv.display()
                    ));
                }
            }
            Ok(_) => {
                let Some(entry) = manifest.cases.get(&case.name) else {
                    problems.push(format!(
                        "{}: no recorded {kind} reference; run scripts/regenerate-reference.sh",
                        case.name
                    ));
                    continue;
                };
                if entry.case_sha256 != case.sha256 {
                    problems.push(format!("{}: case file changed since the {kind} reference was recorded; run scripts/regenerate-reference.sh", case.name));
                    continue;
                }
                let curve = recorded(kind, &case.name);
                assert_eq!(curve.points.len(), entry.points, "{}", case.name);
                let rows = check_engine(&case, kind, &curve, entry.restitution);
                assert!(rows.len() > 5, "{}: too few checks", case.name);
                let f = failures(&rows);
                if !f.is_empty() {
                    problems.push(f);
                }
                checked += 1;
            }
        }
    }
    assert!(checked >= 5, "only {checked} recorded {kind} cases");
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn liggghts_recorded_curves_match_rust_under_the_policy() {
    recorded_against_rust(EngineKind::Liggghts);
}

#[test]
fn yade_recorded_curves_match_rust_under_the_policy() {
    recorded_against_rust(EngineKind::Yade);
}

#[test]
fn manifests_name_the_engine_versions() {
    let l = reference::read_manifest(&reference::folder(&reference_root(), EngineKind::Liggghts))
        .unwrap();
    assert!(
        l.engine_version.contains("LIGGGHTS-PUBLIC 3.8.0"),
        "{}",
        l.engine_version
    );
    let y =
        reference::read_manifest(&reference::folder(&reference_root(), EngineKind::Yade)).unwrap();
    assert!(
        y.engine_version.contains("2023.02a"),
        "{}",
        y.engine_version
    );
    for m in [&l, &y] {
        for e in m.cases.values() {
            assert_eq!(e.deck_sha256.len(), 64);
            assert!(!e.command.is_empty());
        }
    }
}

/// The recorded decks are the decks the code writes today.
#[test]
fn recorded_deck_hashes_match_the_current_decks() {
    for kind in EngineKind::ALL {
        let m = reference::read_manifest(&reference::folder(&reference_root(), kind)).unwrap();
        for case in mapped(kind) {
            let d = dem_xcheck::engine::deck(kind, &case).unwrap();
            assert_eq!(
                m.cases[&case.name].deck_sha256,
                d.sha256(),
                "{kind} {}: deck changed; run scripts/regenerate-reference.sh",
                case.name
            );
        }
    }
}

// ---------------------------------------------------------------- quirks: LIGGGHTS

/// L §1.7 item 3: the contact radius at a wall is 0 in LIGGGHTS, so Δγ gives no
/// adhesion there. `liggghts` reproduces it; `thakur` keeps the adhesion.
#[test]
fn quirk_liggghts_wall_adhesion_is_zero() {
    let engine = recorded(EngineKind::Liggghts, "engine_pw_wall_adhesion_liggghts");
    let engine_t = recorded(EngineKind::Liggghts, "engine_pw_wall_adhesion_thakur");
    let lig = rust_curve(&load("engine_pw_wall_adhesion_liggghts"));
    let tha = rust_curve(&load("engine_pw_wall_adhesion_thakur"));
    let (fe, fl, ft) = (min_force(&engine), min_force(&lig), min_force(&tha));
    println!("wall pull-off: LIGGGHTS {fe:e} N, liggghts variant {fl:e} N, thakur {ft:e} N");
    assert_eq!(fe, 0.0, "LIGGGHTS has no Δγ adhesion at a wall");
    assert_eq!(fl, 0.0);
    assert!(ft < -0.03, "thakur keeps Δγ adhesion at a wall: {ft}");
    // The thakur case's deck differs only in naming k1 explicitly: same engine curve.
    assert!(max_abs_diff(&engine, &engine_t) < 1e-9);
}

/// L §1.7 item 4: with Δγ = 200 J/m² the f_min cap ½k2δpⁿ (δ_min = δp/2) is hit;
/// for n = 1.5 LIGGGHTS's minimum (−0.05789 N at 3.5e-5 m) is deeper than the cap
/// (−0.04942 N). `liggghts` matches it; `thakur` has no cap.
#[test]
fn quirk_liggghts_fmin_cap_for_n_not_1() {
    let case = load("engine_pp_fmin_cap_liggghts");
    let engine = recorded(EngineKind::Liggghts, "engine_pp_fmin_cap_liggghts");
    let lig = rust_curve(&case);
    let tha = rust_curve(&with_variant(&case, true));
    let k = case.law.normal.constants(&case.pair());
    // δp = λp^(1/n) δmax (L §1.2), cap = ½ k2 δpⁿ (L §1.4 step 5).
    let dp = 0.5f64.powf(1.0 / 1.5) * 1e-4;
    let cap = 0.5 * k.k2 * dp.powf(1.5);
    let (fe, fl, ft) = (
        force_at(&engine, 1, 3.5e-5),
        force_at(&lig, 1, 3.5e-5),
        force_at(&tha, 1, 3.5e-5),
    );
    println!(
        "at 3.5e-5 m on unloading: LIGGGHTS {fe:.6e} N, liggghts {fl:.6e} N, thakur {ft:.6e} N, cap −{cap:.6e} N"
    );
    assert!((cap - 0.04942).abs() < 1e-5, "cap {cap}");
    assert!((fe - -0.0578885).abs() < 1e-6, "{fe}");
    assert!((fl - fe).abs() < 1e-9);
    assert!(fe < -1.1 * cap, "LIGGGHTS goes deeper than its cap");
    // thakur (no cap): f_min > ½k2δpⁿ means the k2 line never reaches −f_min, so there
    // is no adhesive branch and limit_force clips the tension to 0.
    assert!((ft - fe).abs() > 1e-3, "thakur (no cap) differs: {ft}");
}

/// L §1.6: the edinburgh dashpot uses the constant k1 as if it were N/m; for
/// n = 1.5 input e = 0.5 gives ≈ 0.029. Both variants share the damping slot;
/// the Tsuji form with the tangent stiffness gives ≈ 0.5.
#[test]
fn quirk_liggghts_damping_at_n_1_5() {
    let case = load("engine_collision_edinburgh_e05");
    let e_engine = recorded_restitution(EngineKind::Liggghts, "engine_collision_edinburgh_e05")
        .expect("recorded restitution");
    let run = |c: &dem_xcheck::case::Case| dem_xcheck::pair::run(c).impact.unwrap().restitution;
    let e_lig = run(&case);
    let e_tha = run(&with_variant(&case, true));
    let mut tsuji = case.clone();
    tsuji.law.damping.normal = dem_xcheck::contact::DampingLaw::HertzTsuji;
    let e_tsuji = run(&tsuji);
    println!(
        "e (input 0.5): LIGGGHTS {e_engine:.5}, liggghts {e_lig:.5}, thakur {e_tha:.5}, hertz_tsuji damping {e_tsuji:.5}"
    );
    assert!(
        (e_engine - 0.029).abs() < 1e-3,
        "note §1.6: 0.029, got {e_engine}"
    );
    assert!((e_lig - e_engine).abs() < 1e-6);
    assert!((e_tha - e_lig).abs() < 1e-9, "same k1 for n = 1.5");
    assert!(e_tsuji > 0.45 && e_tsuji < 0.6, "{e_tsuji}");
}

/// L §1.5: `fixKc on` updates δmax = ((k2 + k_adh)/(k2 − k1))δ on the adhesive
/// branch, right only for n = X = 1: with n = 1.5 the contact stays attractive when
/// pushed back to 1.5e-4 m. `liggghts` reproduces it; `thakur` reloads normally.
#[test]
fn quirk_liggghts_fixkc_with_n_not_1() {
    let case = load("engine_fixkc_n15_liggghts");
    let engine = recorded(EngineKind::Liggghts, "engine_fixkc_n15_liggghts");
    let lig = rust_curve(&case);
    let tha = rust_curve(&load("engine_fixkc_n15_thakur"));
    let x = 1.5e-4 - 1e-6;
    let (fe, fl, ft) = (
        force_at(&engine, 2, x),
        force_at(&lig, 2, x),
        force_at(&tha, 2, x),
    );
    println!("reloaded to {x:e} m: LIGGGHTS {fe:.6e} N, liggghts {fl:.6e} N, thakur {ft:.6e} N");
    let stuck = -3.0e4 * x.powf(1.5); // −k_adh δ^X
    assert!(
        (fe - stuck).abs() < 1e-9 * stuck.abs() + 1e-12,
        "{fe} vs {stuck}"
    );
    assert!((fl - fe).abs() < 1e-12);
    let k1 = load("engine_fixkc_n15_thakur")
        .law
        .normal
        .constants(&case.pair())
        .k1;
    assert!(
        (ft - k1 * x.powf(1.5)).abs() < 1e-9,
        "thakur is back on the virgin curve: {ft}"
    );
    // n = X = 1: fixKc is right, both variants and both engines agree (within the policy).
    let n1 = recorded(EngineKind::Liggghts, "engine_fixkc_n1_liggghts");
    let n1y = recorded(EngineKind::Yade, "engine_fixkc_n1_liggghts");
    assert!(max_abs_diff(&n1, &n1y) < 1e-12 + 1e-9 * 0.15);
    assert!((min_force(&n1) - -0.03).abs() < 1e-12);
}

/// LIGGGHTS `hertz` defaults to limitForce off: the tensile dashpot force is not
/// clipped (e = 0.49999, note §1.6); with `limitForce on` it is (e = 0.5503), like
/// YADE Mindlin. Run result, recorded in docs/engines.md.
#[test]
fn quirk_liggghts_hertz_limit_force() {
    let clip = recorded_restitution(EngineKind::Liggghts, "engine_collision_hertz_e05").unwrap();
    let noclip =
        recorded_restitution(EngineKind::Liggghts, "engine_collision_hertz_e05_noclip").unwrap();
    let yade = recorded_restitution(EngineKind::Yade, "engine_collision_hertz_e05").unwrap();
    println!(
        "hertz e (input 0.5): LIGGGHTS limitForce off {noclip:.5}, on {clip:.5}, YADE {yade:.5}"
    );
    assert!((noclip - 0.49999).abs() < 1e-4);
    assert!((clip - 0.550).abs() < 2e-3);
    assert!((clip - yade).abs() < 1e-9);
}

// ---------------------------------------------------------------- quirks: YADE

/// Y §4 G1: a native Luding sphere–wall contact has a* = 0, so it is an elastic
/// spring of slope kp on loading and unloading (after a zero first step).
#[test]
fn quirk_yade_luding_wall_is_elastic_kp() {
    let engine = recorded(EngineKind::Yade, "engine_luding_wall_native");
    let kp = 2.0e4;
    let mut n = 0;
    for p in engine.points.iter().filter(|p| p.overlap_m > 1e-7) {
        assert!(
            (p.force_n / p.overlap_m - kp).abs() < 1e-6 * kp,
            "F/δ = {} at {}",
            p.force_n / p.overlap_m,
            p.overlap_m
        );
        n += 1;
    }
    assert!(n > 300);
    // The override repairs it: plasticity and adhesion at the wall, pull-off −0.03 N.
    let repaired = recorded(EngineKind::Yade, "engine_luding_wall_override");
    assert!((min_force(&repaired) - -0.03).abs() < 1e-9);
    let rust = rust_curve(&load("engine_luding_wall_native"));
    assert!(max_abs_diff(&engine, &rust) < 1e-9 * 0.2);
}

/// Y §1b: without the override YADE interpolates k2 with the previous step's
/// δmax (one-step lag) and caps δp. The Rust native luding law reproduces YADE;
/// LIGGGHTS `luding` has no lag (measured here, not in the notes); the override
/// mode (exact EEPA n = 1) differs by 0.0225 N (note §1b).
#[test]
fn quirk_yade_luding_k2_lag_without_override() {
    let case = load("engine_luding_pp_native");
    let yade = recorded(EngineKind::Yade, "engine_luding_pp_native");
    let lig = recorded(EngineKind::Liggghts, "engine_luding_pp_native");
    let rust = rust_curve(&case);
    let overridden = recorded(EngineKind::Yade, "engine_luding_pp_override");
    let fmax = 0.15;
    let (d_rust, d_lig, d_ovr) = (
        max_abs_diff(&rust, &yade),
        max_abs_diff(&yade, &lig),
        max_abs_diff(&yade, &overridden),
    );
    println!(
        "YADE native vs: Rust native {d_rust:e} N, LIGGGHTS luding {d_lig:e} N, YADE override {d_ovr:e} N"
    );
    assert!(d_rust < 1e-9 * fmax, "{d_rust}");
    // One step of vΔt = 1e-9 m against δ_lim = 2e-5 m: 5e-5 of max |F|.
    assert!(d_lig > 1e-7 * fmax && d_lig < 1e-4 * fmax, "{d_lig}");
    assert!(
        (d_ovr - 0.0225).abs() < 1e-3,
        "note §1b: 0.0225 N, got {d_ovr}"
    );
    assert!((min_force(&yade) - -2.49957e-2).abs() < 1e-6);
    assert!((min_force(&lig) - -0.025).abs() < 1e-9);
}
