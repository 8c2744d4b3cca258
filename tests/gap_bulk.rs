//! The bulk / tillage simulator of `gap` (no solver runs here: those are in the
//! release-only bulk bench, `tests/gap_bulk_bench.rs`): the model file and its
//! errors, which effects apply to which test at which condition, and what the
//! bulk effects do to the soil (closed forms).

use std::path::{Path, PathBuf};

use dem_xcheck::contact::normal::{Adhesion, EepaVariant, NormalLaw};
use dem_xcheck::gap::bulk::apply_effects;
use dem_xcheck::gap::effects::{self, Active, BulkSetup};
use dem_xcheck::gap::measured::Condition;
use dem_xcheck::gap::model::{self, Query};
use dem_xcheck::protocol::config::Seating;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn active(name: &str, p: &[f64]) -> Active {
    Active {
        effect: effects::by_name(name).unwrap(),
        params: p.to_vec(),
    }
}

fn speed_kmh(v: f64) -> Condition {
    Condition {
        name: "speed_m_s".into(),
        value: v / 3.6,
        file_name: "speed_kmh".into(),
        factor: 1.0 / 3.6,
    }
}

fn soil() -> dem_xcheck::protocol::config::BulkCommon {
    dem_xcheck::protocol::config::load_compression(&root().join("fixtures/bulk/compression.toml"))
        .unwrap()
        .common
}

#[test]
fn the_seed_paper_bulk_model_loads_with_its_three_protocols() {
    let m = model::load(&root().join("fixtures/gap/seed-paper/model_bulk.toml")).unwrap();
    let d = m.simulator.describe();
    assert!(d.contains("2 seeds"), "{d}");
    for t in [
        "angle_of_repose = repose at scale 0.18",
        "compression = compression at scale 0.18",
        "tillage = tillage at scale 0.2",
    ] {
        assert!(d.contains(t), "{d}");
    }
    assert!(m.simulator.supports_effects());
    assert_eq!(m.simulator.runs(), 0);
}

#[test]
fn effects_apply_only_where_they_change_the_test() {
    let m = model::load(&root().join("fixtures/gap/seed-paper/model_bulk.toml")).unwrap();
    let sim = m.simulator.as_ref();
    let rate32 = Condition {
        name: "loading_rate_m_s".into(),
        value: 0.032,
        file_name: "loading_rate_mm_s".into(),
        factor: 1e-3,
    };
    let v14 = speed_kmh(14.0);
    let q = |test, condition, quantity| Query {
        test,
        condition,
        quantity,
    };
    let fx = [
        active("rate_dependence", &[0.05]),
        active("rolling_resistance", &[0.3]),
        active("wall_friction", &[0.8]),
    ];
    // The Johnson–Cook term is zero at or below 50 mm/s (32 mm/s platen, 50 mm/s lift);
    // the paper soil already has CDT rolling (μr = 0.35), so rolling_resistance never applies.
    assert_eq!(
        sim.applies(&q("compression", Some(&rate32), "axial_strain"), &fx)
            .unwrap(),
        vec![false, false, true]
    );
    assert_eq!(
        sim.applies(&q("angle_of_repose", None, "aor"), &fx)
            .unwrap(),
        vec![false, false, true]
    );
    assert_eq!(
        sim.applies(&q("tillage", Some(&v14), "ditch_width"), &fx)
            .unwrap(),
        vec![true, false, true]
    );
    // Nothing ran.
    assert_eq!(sim.runs(), 0);
}

#[test]
fn unknown_tests_quantities_and_conditions_are_errors_that_name_them() {
    let m = model::load(&root().join("fixtures/gap/seed-paper/model_bulk.toml")).unwrap();
    let sim = m.simulator.as_ref();
    let e = |test, c: Option<&Condition>, quantity| {
        sim.applies(
            &Query {
                test,
                condition: c,
                quantity,
            },
            &[],
        )
        .unwrap_err()
        .to_string()
    };
    assert!(e("heap", None, "aor").contains("test `heap` is not in the model"));
    let msg = e("compression", None, "ditch_width");
    assert!(
        msg.contains("quantity `ditch_width`") && msg.contains("axial_strain"),
        "{msg}"
    );
    let msg = e("compression", Some(&speed_kmh(12.0)), "axial_strain");
    assert!(
        msg.contains("condition `speed_kmh`") && msg.contains("loading_rate_m_s"),
        "{msg}"
    );
}

fn model_error(text: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("model.toml");
    std::fs::write(&path, text.replace("ROOT", root().to_str().unwrap())).unwrap();
    match model::load(&path) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_bulk_model_files_name_the_field_and_line() {
    let head = "[model]\nname = \"m\"\nsimulator = \"bulk\"\nscale = 0.2\n";
    let msg = model_error(&format!(
        "{head}[tests.t]\nprotocol = \"funnel\"\nconfig = \"ROOT/fixtures/bulk/repose.toml\"\n"
    ));
    assert!(
        msg.contains("tests.t.protocol")
            && msg.contains(":6")
            && msg.contains("repose | compression | tillage"),
        "{msg}"
    );
    let msg = model_error(&format!("{head}[tests.t]\nprotocol = \"repose\"\n"));
    assert!(
        msg.contains("tests.t.config") && msg.contains("missing"),
        "{msg}"
    );
    let msg = model_error(&format!(
        "{head}[tests.t]\nprotocol = \"compression\"\nconfig = \"ROOT/fixtures/bulk/compression.toml\"\nscale = 1.5\n"
    ));
    assert!(
        msg.contains("tests.t.scale") && msg.contains("outside (0, 1]"),
        "{msg}"
    );
    let msg = model_error(&format!(
        "{}seeds = 0\n[tests.t]\nprotocol = \"compression\"\nconfig = \"ROOT/fixtures/bulk/compression.toml\"\n",
        head
    ));
    assert!(msg.contains("model.seeds"), "{msg}");
    let msg = model_error(&format!(
        "{}beds = \"fresh\"\n[tests.t]\nprotocol = \"compression\"\nconfig = \"ROOT/fixtures/bulk/compression.toml\"\n",
        head
    ));
    assert!(
        msg.contains("model.beds") && msg.contains(":5") && msg.contains("shared | per-condition"),
        "{msg}"
    );
    let msg = model_error(&format!(
        "{head}[tests.t]\nprotocol = \"compression\"\nconfig = \"ROOT/fixtures/bulk/nope.toml\"\n"
    ));
    assert!(msg.contains("nope.toml"), "{msg}");
    let msg = model_error(
        "[model]\nname = \"m\"\nsimulator = \"pair\"\n[tests.t]\nprotocol = \"repose\"\n",
    );
    assert!(
        msg.contains("tests.t") && msg.contains("no `case`"),
        "{msg}"
    );
}

#[test]
fn bulk_effects_change_the_soil_by_their_closed_forms() {
    let base = soil();
    let setup = |speed| BulkSetup {
        common: base.clone(),
        coarse_graining: 1.0,
        speed_m_s: speed,
    };
    // Wall friction: μ_wall = μw; the particle law is untouched.
    let mut s = setup(0.0);
    assert_eq!(
        apply_effects(&mut s, &[active("wall_friction", &[0.8])]),
        [true]
    );
    assert_eq!(s.common.wall_law.tangential.friction, 0.8);
    assert_eq!(s.common.particle_law, base.particle_law);
    // Wall adhesion: the liggghts variant has none at walls (not applicable); with the
    // thakur variant Δγ_wall = w · Δγ_particle = 0.25 × 7.32 J/m².
    let mut s = setup(0.0);
    assert_eq!(
        apply_effects(&mut s, &[active("wall_adhesion", &[0.25])]),
        [false]
    );
    if let NormalLaw::Eepa(w) = &mut s.common.wall_law.normal {
        w.variant = EepaVariant::Thakur;
    }
    assert_eq!(
        apply_effects(&mut s, &[active("wall_adhesion", &[0.25])]),
        [true]
    );
    let NormalLaw::Eepa(w) = s.common.wall_law.normal else {
        panic!("EEPA")
    };
    assert_eq!(w.adhesion, Adhesion::SurfaceEnergy(0.25 * 7.32));
    // Rate dependence at 14 km/h: λp = 0.543 (1 + c ln(3.8889/0.05)), c = 0.05.
    let mut s = setup(14.0 / 3.6);
    assert_eq!(
        apply_effects(&mut s, &[active("rate_dependence", &[0.05])]),
        [true]
    );
    let NormalLaw::Eepa(p) = s.common.particle_law.normal else {
        panic!("EEPA")
    };
    assert!(
        (p.lambda_p - 0.543 * (1.0 + 0.05 * 4.353_9)).abs() < 1e-4,
        "{}",
        p.lambda_p
    );
    // Size distribution: width 1 keeps the diameters; fines 0.8 → fractions (0.8, 0.2).
    let mut s = setup(0.0);
    apply_effects(&mut s, &[active("size_distribution", &[1.0, 0.8])]);
    assert!((s.common.species[0].radius_m - 1.5e-3).abs() < 1e-15);
    assert!((s.common.species[1].radius_m - 2.5e-3).abs() < 1e-15);
    assert!((s.common.mass_fractions[0] - 0.8).abs() < 1e-15);
    assert!((s.common.mass_fractions[1] - 0.2).abs() < 1e-12);
    // Coarse-graining multiplies the factor the protocol applies; K = 1 does not apply.
    let mut s = setup(0.0);
    assert_eq!(
        apply_effects(&mut s, &[active("coarse_graining", &[1.0])]),
        [false]
    );
    apply_effects(&mut s, &[active("coarse_graining", &[1.5])]);
    assert_eq!(s.coarse_graining, 1.5);
    // Rolling resistance on a soil without rolling: CDT with μr on both laws.
    let mut s = setup(0.0);
    s.common.particle_law.rolling.model = dem_xcheck::contact::RollingModel::None;
    s.common.wall_law.rolling.model = dem_xcheck::contact::RollingModel::None;
    assert_eq!(
        apply_effects(&mut s, &[active("rolling_resistance", &[0.3])]),
        [true]
    );
    assert_eq!(s.common.particle_law.rolling.friction, 0.3);
    assert_eq!(s.common.wall_law.rolling.friction, 0.3);
}

#[test]
fn moisture_puts_water_bridges_on_both_laws() {
    let base = soil();
    let mut s = BulkSetup {
        common: base.clone(),
        coarse_graining: 1.0,
        speed_m_s: 0.02,
    };
    assert_eq!(
        apply_effects(&mut s, &[active("moisture", &[1e-11])]),
        [true]
    );
    for law in [&s.common.particle_law, &s.common.wall_law] {
        let c = law.capillary.expect("bridge");
        assert_eq!(c.volume_m3, 1e-11);
        assert_eq!(c.surface_tension_n_m, 0.072);
        assert_eq!(c.contact_angle_rad, 0.0);
        // s_rup = V^{1/3} = 215.44 µm (Lian et al. 1993, θ = 0), within the reach.
        assert!((law.reach() - 2.154_43e-4).abs() < 1e-9);
    }
    // The rest of the soil is untouched; V = 0 (dry) does not apply.
    assert_eq!(s.common.particle_law.normal, base.particle_law.normal);
    let mut s = BulkSetup {
        common: base.clone(),
        coarse_graining: 1.0,
        speed_m_s: 0.02,
    };
    assert_eq!(
        apply_effects(&mut s, &[active("moisture", &[0.0])]),
        [false]
    );
    assert_eq!(s.common, base);
}

#[test]
fn bonds_put_parallel_bonds_on_the_particle_law_with_the_potyondy_cundall_stiffness() {
    let base = soil();
    let mut s = BulkSetup {
        common: base.clone(),
        coarse_graining: 1.0,
        speed_m_s: 0.02,
    };
    assert_eq!(apply_effects(&mut s, &[active("bonds", &[5e4])]), [true]);
    let b = s.common.particle_law.bond.expect("bond");
    // k̄n = Ē/(R_A + R_B) (P&C 2004) with Ē = E = 2G(1 + ν) = 2·1.3e6·1.38 = 3.588 MPa
    // and R_A = R_B = 1.5 mm: 1.196e9 Pa/m; k̄s = 0.4 k̄n; σ̄c = τ̄c = 50 kPa.
    assert!((b.normal_stiffness_pa_m / 1.196e9 - 1.0).abs() < 1e-12);
    assert!((b.shear_stiffness_pa_m / b.normal_stiffness_pa_m - 0.4).abs() < 1e-15);
    assert_eq!((b.tensile_strength_pa, b.shear_strength_pa), (5e4, 5e4));
    assert_eq!(b.radius_multiplier, 0.5);
    assert!((b.formation_gap_m - 6e-5).abs() < 1e-18);
    // No bonds to walls.
    assert_eq!(s.common.wall_law, base.wall_law);
}

#[test]
fn bad_capillary_and_bond_tables_name_the_field() {
    let text = std::fs::read_to_string(root().join("fixtures/bulk/compression.toml")).unwrap();
    let load = |extra: &str| {
        let t = text.replace(
            "[law.wall.normal]",
            &format!("{extra}\n\n[law.wall.normal]"),
        );
        dem_xcheck::protocol::config::parse_compression(&t, Path::new("c.toml"))
            .map(|c| c.common.particle_law)
            .map_err(|e| e.to_string())
    };
    let ok = load("[law.particle.capillary]\nvolume_m3 = 1e-11").unwrap();
    assert_eq!(ok.capillary.unwrap().surface_tension_n_m, 0.072);
    for (extra, field) in [
        (
            "[law.particle.capillary]\nvolume_m3 = -1e-11",
            "law.particle.capillary.volume_m3",
        ),
        (
            "[law.particle.capillary]\ncontact_angle_rad = 0.1",
            "law.particle.capillary.volume_m3",
        ),
        (
            "[law.particle.capillary]\nvolume_m3 = 1e-11\ncontact_angle_rad = 2.0",
            "law.particle.capillary.contact_angle_rad",
        ),
        (
            "[law.particle.bond]\nnormal_stiffness_pa_m = 1e9\nshear_stiffness_pa_m = 4e8\ntensile_strength_pa = 0\nshear_strength_pa = 1e5",
            "law.particle.bond.tensile_strength_pa",
        ),
        (
            "[law.particle.bond]\nnormal_stiffness_pa_m = 1e9\ntensile_strength_pa = 1e5\nshear_strength_pa = 1e5",
            "law.particle.bond.shear_stiffness_pa_m",
        ),
    ] {
        let e = load(extra).unwrap_err();
        assert!(e.contains(field), "{extra}: {e}");
    }
}

#[test]
fn a_wider_cell_keeps_the_fill_height_and_the_target_stress() {
    let cfg = dem_xcheck::protocol::config::load_compression(
        &root().join("fixtures/bulk/compression.toml"),
    )
    .unwrap();
    let wide = cfg.clone().with_inner_diameter(0.16).unwrap();
    let stress = |c: &dem_xcheck::protocol::config::CompressionConfig| {
        c.target_force_n / (std::f64::consts::PI * (0.5 * c.inner_diameter_m).powi(2))
    };
    // Paper: 300 N on 80 mm (59.7 kPa); 160 mm carries 4 × 300 N at the same stress.
    assert_eq!(wide.inner_diameter_m, 0.16);
    approx::assert_relative_eq!(wide.target_force_n, 1200.0, max_relative = 1e-12);
    approx::assert_relative_eq!(stress(&wide), stress(&cfg), max_relative = 1e-12);
    approx::assert_relative_eq!(stress(&cfg), 59_683.1, max_relative = 1e-5);
    assert_eq!(
        (wide.sample_height_m, wide.height_m, wide.seating_stress_pa),
        (cfg.sample_height_m, cfg.height_m, cfg.seating_stress_pa)
    );
}

#[test]
fn a_cell_diameter_beyond_the_cylinder_height_is_an_error() {
    let m = model::load(&root().join("fixtures/gap/seed-paper/model_bulk.toml")).unwrap();
    let c = Condition {
        name: "cell_diameter_m".into(),
        value: 0.25,
        file_name: "cell_diameter_mm".into(),
        factor: 1e-3,
    };
    let msg = m
        .simulator
        .applies(
            &Query {
                test: "compression",
                condition: Some(&c),
                quantity: "axial_strain",
            },
            &[],
        )
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("condition `cell_diameter_mm`") && msg.contains("cylinder height"),
        "{msg}"
    );
    let ok = Condition { value: 0.12, ..c };
    let q = Query {
        test: "compression",
        condition: Some(&ok),
        quantity: "axial_strain",
    };
    assert_eq!(m.simulator.applies(&q, &[]).unwrap(), Vec::<bool>::new());
    assert_eq!(m.simulator.runs(), 0);
}

#[test]
fn a_bench_cell_wider_than_the_cylinder_is_tall_is_an_error_naming_the_option() {
    use dem_xcheck::gap::bench_bulk;
    for d in [0.25, -0.08, f64::NAN] {
        let msg = bench_bulk::tests_in(&root(), Some(d), Seating::First)
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains("--cell-diameter-mm") && msg.contains("cylinder height (200 mm)"),
            "{msg}"
        );
    }
    let t = bench_bulk::tests_in(
        &root(),
        Some(bench_bulk::WIDE_CELL_DIAMETER_M),
        Seating::First,
    )
    .unwrap();
    assert_eq!(t.len(), 1);
}

#[test]
fn only_bulk_models_keep_a_run_store() {
    let dir = tempfile::tempdir().unwrap();
    let mut contact = model::load(&root().join("fixtures/gap/contact/model_thakur.toml")).unwrap();
    let msg = contact
        .simulator
        .keep_runs(dir.path())
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("--store") && msg.contains("keeps no run store"),
        "{msg}"
    );
    let mut bulk = model::load(&root().join("fixtures/gap/seed-paper/model_bulk.toml")).unwrap();
    let store = dir.path().join("runs");
    bulk.simulator.keep_runs(&store).unwrap();
    assert!(store.is_dir());
}

#[test]
fn beds_per_condition_give_each_condition_its_own_seeds() {
    use dem_xcheck::gap::bench_bulk::{self, rate};
    use dem_xcheck::gap::bulk::BulkSimulator;
    let tests = bench_bulk::tests(&root()).unwrap();
    let shared = BulkSimulator::new(tests.clone(), vec![1, 2, 3]);
    let own = BulkSimulator::new(tests, vec![1, 2, 3]).with_beds_per_condition();
    let (slow, fast) = (rate(0.02), rate(0.05));
    for s in [1, 2, 3] {
        // Shared beds: a seed is its own run seed at every condition.
        assert_eq!(shared.run_seed(s, Some(&slow)), s);
        assert_eq!(shared.run_seed(s, Some(&fast)), s);
        // Own beds: a run seed per (seed, condition), the same on every call.
        assert_eq!(own.run_seed(s, Some(&slow)), own.run_seed(s, Some(&slow)));
        assert_ne!(own.run_seed(s, Some(&slow)), own.run_seed(s, Some(&fast)));
        assert_eq!(own.run_seed(s, None), s);
    }
    let all: std::collections::BTreeSet<u64> = [1, 2, 3]
        .iter()
        .flat_map(|&s| [slow.clone(), fast.clone()].map(|c| own.run_seed(s, Some(&c))))
        .collect();
    assert_eq!(all.len(), 6, "{all:?}");
    // The same from a model file.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("model.toml");
    let text = "[model]\nname = \"m\"\nsimulator = \"bulk\"\nscale = 0.2\nbeds = \"per-condition\"\n[tests.t]\nprotocol = \"compression\"\nconfig = \"ROOT/fixtures/bulk/compression.toml\"\n";
    std::fs::write(&path, text.replace("ROOT", root().to_str().unwrap())).unwrap();
    let m = model::load(&path).unwrap();
    assert!(
        m.simulator.describe().contains("own beds per condition"),
        "{}",
        m.simulator.describe()
    );
}

#[test]
fn bad_bench_bed_and_seed_options_are_errors_that_name_them() {
    use dem_xcheck::gap::bench_bulk::{self, Beds, Design};
    assert_eq!(Beds::parse("shared").unwrap(), Beds::Shared);
    assert_eq!(
        Beds::parse("truth-per-condition").unwrap(),
        Beds::TruthPerCondition
    );
    let msg = Beds::parse("fresh").unwrap_err().to_string();
    assert!(msg.contains("--beds `fresh`"), "{msg}");
    for (model, truth, who) in [(1, 4, "model seeds 1"), (3, 0, "truth seeds 0")] {
        let design = Design {
            model_seeds: model,
            truth_seeds: truth,
            ..Design::ci()
        };
        let msg = bench_bulk::run_design(&root(), 1, None, &design)
            .unwrap_err()
            .to_string();
        assert!(msg.contains(who) && msg.contains("at least 2"), "{msg}");
    }
    let error = |design: Design| {
        bench_bulk::run_design(&root(), 1, None, &design)
            .unwrap_err()
            .to_string()
    };
    for (firsts, what) in [
        (vec![3], "truth seeds 3–6 overlap the model's seeds 1–3"),
        // The CI bench: one control, 4 truth seeds a replicate.
        (
            vec![101, 104],
            "first truth seeds 101 and 104 overlap: a replicate uses 4 seeds",
        ),
        (vec![], "no first truth seed"),
    ] {
        let msg = error(Design {
            truth_first_seeds: firsts,
            ..Design::ci()
        });
        assert!(msg.contains(what), "{msg}");
    }
    for (models, what) in [
        // Model seeds 103–105 lie in the truth seeds 101–104 of the CI bench.
        (
            vec![1, 103],
            "truth seeds 101–104 overlap the model's seeds 103–105",
        ),
        // Two draws of the model's three seeds from 1 and 3 share seed 3.
        (
            vec![3, 1],
            "first model seeds 1 and 3 overlap: a draw uses 3 seeds",
        ),
        (vec![], "no first model seed"),
    ] {
        let msg = error(Design {
            model_first_seeds: models,
            ..Design::ci()
        });
        assert!(msg.contains(what), "{msg}");
    }
    let q = bench_bulk::quantities_named(
        &["recovered_strain".into(), "solid_fraction".into()],
        "--quantities",
    )
    .unwrap();
    assert_eq!(
        q,
        vec![("recovered_strain", "pct"), ("solid_fraction", "1")]
    );
    let msg = bench_bulk::quantities_named(&["strain".into()], "--check-quantities")
        .unwrap_err()
        .to_string();
    assert!(
        msg.starts_with("--check-quantities: unknown compression quantity `strain`")
            && msg.contains("known: axial_strain"),
        "{msg}"
    );
}
