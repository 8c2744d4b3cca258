//! The shipped examples: engine-to-engine gaps at contact level, and the seed paper's data.

use std::path::Path;

use dem_xcheck::gap::diagnose::{self, Holdout, Options, Verdict};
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
    let d = diagnose::diagnose(&set, m.simulator.as_ref(), &cat, &Holdout::LeaveOneTestOut, &Options::default()).unwrap();
    let out = tempfile::tempdir().unwrap();
    let charts = report::charts(&d, &set, m.simulator.as_ref()).unwrap();
    report::write(&d, &charts, out.path()).unwrap();
    println!("{}", std::fs::read_to_string(out.path().join("diagnosis.md")).unwrap());
    let Verdict::Explained { effects, .. } = &d.verdict else { panic!("{}", d.verdict_line) };
    let mut got = effects.clone();
    got.sort();
    assert_eq!(got, ["contact_radius", "damping_form", "f0_additive", "pull_off_cap", "wall_adhesion"], "{}", d.verdict_line);
}
