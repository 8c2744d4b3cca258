//! The shipped examples: engine-to-engine gaps at contact level, and the seed paper's data.

use std::path::Path;

use dem_xcheck::gap::diagnose::{self, Holdout, Options, Score, Verdict};
use dem_xcheck::gap::{effects, measured, model, report};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn liggghts_vs_thakur_recovers_the_variant_options() {
    let dir = root().join("fixtures/gap/contact");
    let set = measured::load(&dir.join("measured_liggghts.csv")).unwrap();
    let m = model::load(&dir.join("model_thakur.toml")).unwrap();
    let cat = effects::load_catalogue(&dir.join("effects.toml")).unwrap();
    // The default score, and the pooled score with the training gate: the twins'
    // five option switches are exact, so both must recover all five.
    let pooled_gated = Options {
        score: Score::Pooled,
        train_alpha: Some(0.05),
        ..Options::default()
    };
    for opts in [Options::default(), pooled_gated] {
        let d = diagnose::diagnose(
            &set,
            m.simulator.as_ref(),
            &cat,
            &Holdout::LeaveOneTestOut,
            &opts,
        )
        .unwrap();
        let out = tempfile::tempdir().unwrap();
        let charts = report::charts(&d, &set, m.simulator.as_ref()).unwrap();
        report::write(&d, &charts, out.path()).unwrap();
        println!(
            "{}",
            std::fs::read_to_string(out.path().join("diagnosis.md")).unwrap()
        );
        let Verdict::Explained { effects, .. } = &d.verdict else {
            panic!("{}", d.verdict_line)
        };
        let mut got = effects.clone();
        got.sort();
        assert_eq!(
            got,
            [
                "contact_radius",
                "damping_form",
                "f0_additive",
                "pull_off_cap",
                "wall_adhesion"
            ],
            "{:?}: {}",
            opts.score,
            d.verdict_line
        );
    }
}

#[test]
fn seed_paper_gap_lies_in_the_speed_trend_of_the_ditch_width() {
    let dir = root().join("fixtures/gap/seed-paper");
    let set = measured::load(&dir.join("measured.csv")).unwrap();
    let m = model::load(&dir.join("model.toml")).unwrap();
    let d = diagnose::diagnose(
        &set,
        m.simulator.as_ref(),
        &[],
        &Holdout::parse("speed_kmh=14").unwrap(),
        &Options::default(),
    )
    .unwrap();
    println!("{}\n{}", d.verdict_line, report::markdown(&d, &[]));
    let t = d
        .trends
        .iter()
        .find(|t| t.quantity == "ditch_width")
        .expect("ditch width trend");
    // 18.5 and 14.5 mm per km/h, hand-computed: Σ(x−x̄)y/Σ(x−x̄)² with x̄ = 13, Σ(x−x̄)² = 2.
    assert!(
        (t.measured.slope * t.file_unit_factor - 18.5).abs() < 1e-9,
        "{}",
        t.summary
    );
    assert!(
        (t.simulated.slope * t.file_unit_factor - 14.5).abs() < 1e-9,
        "{}",
        t.summary
    );
    assert!(
        t.summary
            .contains("simulated slope 14.5 vs measured 18.5 mm per km/h"),
        "{}",
        t.summary
    );
    assert!(d.effects_note.is_some());
    assert_eq!(d.per_observation.len(), 1, "only 14 km/h is held out");
}

#[test]
fn a_real_liggghts_run_is_explained_by_the_contact_radius() {
    let dir = root().join("fixtures/gap/contact");
    let set = measured::load(&dir.join("measured_liggghts_deck.csv")).unwrap();
    let m = model::load(&dir.join("model_thakur_deck.toml")).unwrap();
    let cat = effects::load_catalogue(&dir.join("effects.toml")).unwrap();
    let d = diagnose::diagnose(
        &set,
        m.simulator.as_ref(),
        &cat,
        &Holdout::None,
        &Options::default(),
    )
    .unwrap();
    println!("{}", report::markdown(&d, &[]));
    assert!(
        matches!(&d.verdict, Verdict::Explained { effects, .. } if effects[0] == "contact_radius"),
        "{}",
        d.verdict_line
    );
}

#[test]
fn a_check_quantity_is_left_out_of_the_fit_and_read_on_its_own() {
    // The seed paper against its recorded simulations, the angle of repose as a
    // check quantity (through the CLI: the plots index the fitted observations).
    let dir = root().join("fixtures/gap/seed-paper");
    let out = tempfile::tempdir().unwrap();
    let r = std::process::Command::new(env!("CARGO_BIN_EXE_xcheck"))
        .args(["gap", "diagnose", "--measured"])
        .arg(dir.join("measured.csv"))
        .arg("--model")
        .arg(dir.join("model.toml"))
        .args([
            "--holdout",
            "speed_kmh=14",
            "--check-quantities",
            "aor",
            "--out",
        ])
        .arg(out.path())
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert_eq!(
        r.status.code(),
        Some(0),
        "{stdout}{}",
        String::from_utf8_lossy(&r.stderr)
    );
    let d: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.path().join("diagnosis.json")).unwrap())
            .unwrap();
    let labels: Vec<&str> = d["residuals"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["label"].as_str().unwrap())
        .collect();
    assert_eq!(labels.len(), 4, "{labels:?}");
    assert!(labels.iter().all(|l| !l.contains("aor")), "{labels:?}");
    let c = &d["check"];
    assert_eq!(c["quantities"], serde_json::json!(["aor"]));
    // Hand-computed: the check set's pooled CV is that of the three simulated
    // angles 38.1, 37.66, 37.88° (s = 0.22, mean 37.88, CV 0.005808), so
    // u_meas = 0.005808 · 37.74 = 0.2192, u_sim = 0.22/√3 = 0.1270 and
    // z = (37.88 − 37.74)/√(0.2192² + 0.1270²) = 0.553.
    let z = c["observations"][0][1].as_f64().unwrap();
    assert!((z - 0.553).abs() < 2e-3, "{c}");
    assert!(c["after"].is_null(), "{c}");
    let md = std::fs::read_to_string(out.path().join("diagnosis.md")).unwrap();
    assert!(
        md.contains("### Check quantities (aor: not fitted, not ranked)"),
        "{md}"
    );
}
