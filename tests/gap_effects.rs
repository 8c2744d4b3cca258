//! The contact-level effects: where each applies, and that together they turn
//! the thakur variant into the liggghts variant exactly (the transforms are exact).

use std::path::Path;

use dem_xcheck::gap::effects::{self, Active, PairPost, Scope};
use dem_xcheck::gap::model::pair_curve;

fn case(name: &str) -> dem_xcheck::case::Case {
    dem_xcheck::case::load(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("fixtures/gap/contact/cases")
            .join(name),
    )
    .unwrap()
}

#[test]
fn each_effect_applies_where_its_option_differs() {
    let expect = [
        ("contact_radius", [true, true, false]),
        ("wall_adhesion", [false, true, false]),
        ("f0_additive", [true, false, false]),
        ("damping_form", [true, true, true]),
        ("pull_off_cap", [false, false, true]),
    ];
    for (name, want) in expect {
        let e = effects::by_name(name).unwrap();
        assert_eq!(e.scope(), Scope::Contact);
        for (file, w) in [
            "gap_pp_thakur.toml",
            "gap_wall_thakur.toml",
            "gap_sticky_thakur.toml",
        ]
        .iter()
        .zip(want)
        {
            let mut c = case(file);
            let before = c.clone();
            let p: Vec<f64> = e.params().iter().map(|s| s.lo).collect();
            let applied = e.apply_pair(&mut c, &mut PairPost::default(), &p);
            assert_eq!(applied, w, "{name} on {file}");
            if !applied {
                assert_eq!(c, before, "{name} changed {file} without applying");
            }
        }
    }
    // The bulk effect does not apply to a normal path.
    let r = effects::by_name("rolling_resistance").unwrap();
    assert_eq!(r.scope(), Scope::Bulk);
    assert!(!r.apply_pair(
        &mut case("gap_pp_thakur.toml"),
        &mut PairPost::default(),
        &[0.1]
    ));
}

#[test]
fn all_variant_options_together_reproduce_the_liggghts_variant() {
    let all: Vec<Active> = [
        "pull_off_cap",
        "f0_additive",
        "contact_radius",
        "damping_form",
        "wall_adhesion",
    ]
    .iter()
    .map(|n| Active {
        effect: effects::by_name(n).unwrap(),
        params: vec![0.0],
    })
    .collect();
    for t in ["pp", "pp70", "wall", "wall70", "sticky", "sticky70"] {
        let mut thakur = case(&format!("gap_{t}_thakur.toml"));
        let liggghts = case(&format!("gap_{t}_liggghts.toml"));
        let mut order = all.clone();
        order.sort_by_key(|a| a.effect.order());
        let mut post = PairPost::default();
        for a in &order {
            let p: &[f64] = if a.effect.params().is_empty() {
                &[]
            } else {
                &a.params
            };
            a.effect.apply_pair(&mut thakur, &mut post, p);
        }
        let a = pair_curve(&thakur, &post);
        let b = pair_curve(&liggghts, &PairPost::default());
        assert_eq!(a.points.len(), b.points.len());
        let dev = a
            .points
            .iter()
            .zip(&b.points)
            .map(|(p, q)| (p.force_n - q.force_n).abs())
            .fold(0.0, f64::max);
        assert!(dev < 1e-12, "{t}: largest force difference {dev:e} N");
        // and without the effects they differ
        let c = pair_curve(&case(&format!("gap_{t}_thakur.toml")), &PairPost::default());
        let dev0 = c
            .points
            .iter()
            .zip(&b.points)
            .map(|(p, q)| (p.force_n - q.force_n).abs())
            .fold(0.0, f64::max);
        assert!(dev0 > 1e-3, "{t}: {dev0:e}");
    }
}

/// The error of a catalogue file `e.toml` with this text.
fn catalogue_error(text: &str) -> String {
    effects::parse_catalogue(text, Path::new("e.toml"))
        .unwrap_err()
        .to_string()
}

#[test]
fn catalogue_file_errors_name_the_file_and_line() {
    let e = catalogue_error("[[effect]]\nname = \"particle_colour\"\n");
    assert!(
        e.contains("e.toml:2") && e.contains("unknown effect `particle_colour`"),
        "{e}"
    );
    let e = catalogue_error("[[effect]]\nname = \"wall_adhesion\"\nbounds = { w = [0, 1] }\n");
    assert!(e.contains("has no parameter `w`"), "{e}");
    let e =
        catalogue_error("[[effect]]\nname = \"wall_adhesion\"\nbounds = { fraction = [1, 0] }\n");
    assert!(e.contains("lo < hi"), "{e}");
    let e =
        catalogue_error("[[effect]]\nname = \"wall_friction\"\nbounds = { mu_w = [-0.2, 0.5] }\n");
    assert!(
        e.contains("e.toml:2") && e.contains("physical limits [0, ∞]"),
        "{e}"
    );
    let ok = effects::parse_catalogue(
        "[[effect]]\nname = \"wall_adhesion\"\nbounds = { fraction = [0, 0.5] }\n",
        Path::new("e.toml"),
    )
    .unwrap();
    assert_eq!(ok[0].params[0].hi, 0.5);
}
