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
