//! The CI-scale bulk bench (`xcheck gap bench --bulk`): twin experiments on the
//! native bulk solver with withheld bulk effects (rolling resistance, wall
//! friction, bonds) and a control. The truth is the solver with the hidden effect
//! at other seeds; the test checks the diagnosis against that known truth.
//!
//! Release only: a few minutes of DEM runs in release on 2 cores, far longer in
//! a debug build. `.ci/run` runs it with
//! `cargo test --release --test gap_bulk_bench -- --ignored`.

use std::path::Path;

use dem_xcheck::gap::bench::Truth;
use dem_xcheck::gap::bench_bulk;

#[test]
#[ignore = "release-only: minutes of native bulk DEM runs; .ci/run: cargo test --release --test gap_bulk_bench -- --ignored"]
fn bulk_bench_finds_the_withheld_bulk_effects() {
    let d = tempfile::tempdir().unwrap();
    let r = bench_bulk::run(
        Path::new(env!("CARGO_MANIFEST_DIR")),
        20261212,
        Some(d.path()),
    )
    .unwrap();
    println!("{}", r.text());
    // Three effects and one control (the CI-scale bench: two effects, one control,
    // plus bonded soil structure).
    assert_eq!(r.results.len(), 4);
    assert_eq!(
        r.results
            .iter()
            .filter(|x| x.truth == Truth::Control)
            .count(),
        1
    );
    let case = |id: &str| r.results.iter().find(|x| x.id == id).unwrap();
    // Rolling resistance: found first, and most of the held-out gap removed.
    let roll = case("rolling_resistance#1");
    assert_eq!(roll.answer, "rolling_resistance", "{}", r.text());
    assert!(roll.shrink_pct >= 70.0, "{}", r.text());
    // Bonds (σ̄c = τ̄c drawn in [150, 300] kPa): the strain drops far beyond the seed
    // spread (docs/gap.md: −15.8 % at 300 kPa, 19 standard errors); found first, with
    // most of the held-out gap removed (seed 20261212: 2.63e5 Pa, 3.50 → 0.76, 78 %).
    let bonds = case("bonds#1");
    assert_eq!(bonds.answer, "bonds", "{}", r.text());
    assert!(bonds.shrink_pct >= 70.0, "{}", r.text());
    // The control: no gap.
    assert!(r.controls_ok, "{}", r.text());
    // Wall friction μw ≈ 0.11 (model 0.5): through the load transmission to the floor
    // (Janssen; measured 0.95 ± 0.02 against the model's 0.77 ± 0.05 over six seeds at
    // 20 mm/s, docs/gap.md) it is found first, and the held-out gap shrinks.
    let wall = case("wall_friction#1");
    assert_eq!(wall.answer, "wall_friction", "{}", r.text());
    assert!(wall.shrink_pct >= 70.0, "{}", r.text());
    assert!(r.right_first >= 0.9, "{}", r.text());
    // The three effects move the data well beyond the truth's seed spread, so the
    // oracle model (the truth's own seeds without the effect) sees each; a control
    // has no signal to see.
    for x in &r.results {
        let visible = x.signal.map(|s| s.visible);
        let expected = (x.truth != Truth::Control).then_some(true);
        assert_eq!(visible, expected, "{}: {}", x.id, r.text());
    }
    assert_eq!((r.visible_effect_cases, r.visible_right), (3, 3));
    // The data sets are in the data format, readable without the bench.
    for x in &r.results {
        let f = d
            .path()
            .join(format!("bulk_{}", x.id.replace('#', "_")))
            .join("measured.csv");
        let set = dem_xcheck::gap::measured::load(&f).unwrap();
        // Three quantities (axial strain, solid fraction, load transmission) at two rates.
        assert_eq!(set.observations.len(), 6);
        assert!(set.observations.iter().all(|o| o.replicates.len() == 4));
    }
}

#[test]
#[ignore = "release-only: native bulk DEM runs; .ci/run: cargo test --release --test gap_bulk_bench -- --ignored"]
fn bulk_simulator_results_do_not_depend_on_the_thread_count() {
    use dem_xcheck::gap::bulk::BulkSimulator;
    use dem_xcheck::gap::model::{Query, Simulator};
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let run = |threads: usize| {
        let sim = BulkSimulator::new(bench_bulk::tests(root).unwrap(), vec![1, 2]);
        let q = Query {
            test: "compression",
            condition: None,
            quantity: "axial_strain",
        };
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| sim.simulate(&q, &[]).unwrap())
    };
    assert_eq!(format!("{:?}", run(1)), format!("{:?}", run(2)));
}

#[test]
#[ignore = "release-only: ≈ 1 min of native bulk DEM runs; .ci/run: cargo test --release --test gap_bulk_bench -- --ignored"]
fn seed_paper_diagnoses_on_the_bulk_model_with_its_data_file_unchanged() {
    use dem_xcheck::gap::diagnose::{self, Holdout, Options, Verdict};
    use dem_xcheck::gap::{effects, measured, model};
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/gap/seed-paper");
    let set = measured::load(&dir.join("measured.csv")).unwrap();
    let m = model::load(&dir.join("model_bulk.toml")).unwrap();
    let cat = effects::load_catalogue(&dir.join("effects_bulk.toml")).unwrap();
    let opts = Options {
        iterations: 0,
        ..Options::default()
    };
    let d = diagnose::diagnose(
        &set,
        m.simulator.as_ref(),
        &cat,
        &Holdout::parse("speed_kmh=14").unwrap(),
        &opts,
    )
    .unwrap();
    println!("{}", d.verdict_line);
    // Five observations × two seeds, each run once (cached afterwards).
    assert_eq!(d.simulations, 10);
    // The data file has no spreads: σ comes from the pooled CV of the replicates, which
    // at this scale is the model's own seed spread, far above the paper's 0.81 %
    // (docs/gap.md): the small model cannot resolve the gap.
    let cv = d.fallback_cv.expect("assumed cv");
    assert!(cv > 0.1, "{cv}");
    if d.verdict == Verdict::NoGap {
        assert!(d.stages.is_empty());
    }
    // Ditch widths come back at full size (÷ scale 0.2): at scale 0.2 the bin is 60 mm
    // wide, so an unscaled width is at most 0.06 m · (fraction of the bin) and the
    // readings of this bed (9–15 mm raw) are above 20 mm only once divided by 0.2.
    let widths: Vec<f64> = d
        .residuals
        .iter()
        .filter(|r| r.quantity == "ditch_width")
        .map(|r| r.simulated)
        .collect();
    assert_eq!(widths.len(), 3);
    // And never wider than the full-size bin (0.3 m).
    assert!(widths.iter().all(|&w| w > 0.02 && w <= 0.3), "{widths:?}");
}

#[test]
#[ignore = "release-only: ≈ 30 s of native bulk DEM runs; .ci/run: cargo test --release --test gap_bulk_bench -- --ignored"]
fn moisture_loosens_and_bonds_stiffen_the_bench_compression() {
    // The bench model (seed paper soil without rolling, sealed compression at scale
    // 0.2, 20 mm/s), seeds 1–2. Measured over seeds 1–6 (docs/gap.md): water
    // bridges V = 1e-11 m³ lower the solid fraction at h0 from 0.455 ± 0.005 to
    // 0.426 ± 0.003 (the bridges hold open structures); bonds with σ̄c = τ̄c =
    // 300 kPa lower the axial strain from 20.6 ± 0.6 % to 4.8 ± 0.6 %.
    use dem_xcheck::gap::bulk::BulkSimulator;
    use dem_xcheck::gap::effects::{Active, by_name};
    use dem_xcheck::gap::measured::Condition;
    use dem_xcheck::gap::model::{Query, Simulator};
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let sim = BulkSimulator::new(bench_bulk::tests(root).unwrap(), vec![1, 2]);
    let rate = Condition {
        name: "loading_rate_m_s".into(),
        value: 0.02,
        file_name: "loading_rate_mm_s".into(),
        factor: 1e-3,
    };
    let mean = |quantity: &str, effects: &[Active]| {
        let q = Query {
            test: "compression",
            condition: Some(&rate),
            quantity,
        };
        let s = sim.simulate(&q, effects).unwrap();
        assert!(s.applied.iter().all(|a| *a));
        mean_over_seeds(&s)
    };
    let wet = [Active {
        effect: by_name("moisture").unwrap(),
        params: vec![1e-11],
    }];
    let bonded = [Active {
        effect: by_name("bonds").unwrap(),
        params: vec![3e5],
    }];
    let (phi_dry, phi_wet) = (mean("solid_fraction", &[]), mean("solid_fraction", &wet));
    assert!(
        phi_wet < phi_dry - 0.01,
        "solid fraction {phi_dry} → {phi_wet}"
    );
    let (eps, eps_bonded) = (mean("axial_strain", &[]), mean("axial_strain", &bonded));
    assert!(
        eps_bonded < 0.5 * eps,
        "axial strain {eps} % → {eps_bonded} %"
    );
    println!(
        "solid fraction dry {phi_dry:.4} wet {phi_wet:.4}; axial strain {eps:.2} % bonded {eps_bonded:.2} %"
    );
}

#[test]
#[ignore = "release-only: ≈ 1 min of native bulk DEM runs; .ci/run: cargo test --release --test gap_bulk_bench -- --ignored"]
fn a_wider_cell_transmits_more_of_the_platen_load_as_janssen_has_it() {
    // Janssen (1895), load on top of a column of height H in a cylinder of diameter
    // D: floor / platen = exp(−4 μw K H/D). Same fill height and stress, twice the
    // diameter (the wide bench cell, `bench_bulk::WIDE_CELL_DIAMETER_M`): the
    // exponent halves, ln T_wide / ln T_narrow = 1/2. Measured over seeds 1–4 at
    // 32 mm/s (docs/gap.md): 0.742 ± 0.067 → 0.883 ± 0.017, a log ratio of 0.42.
    use dem_xcheck::gap::bulk::BulkSimulator;
    use dem_xcheck::gap::measured::Condition;
    use dem_xcheck::gap::model::{Query, Simulator};
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let sim = BulkSimulator::new(bench_bulk::tests(root).unwrap(), vec![1, 2]);
    let transmission = |d: f64| {
        let c = Condition {
            name: "cell_diameter_m".into(),
            value: d,
            file_name: "cell_diameter_mm".into(),
            factor: 1e-3,
        };
        let q = Query {
            test: "compression",
            condition: Some(&c),
            quantity: "load_transmission",
        };
        mean_over_seeds(&sim.simulate(&q, &[]).unwrap())
    };
    let (narrow, wide) = (
        transmission(0.08),
        transmission(bench_bulk::WIDE_CELL_DIAMETER_M),
    );
    let ratio = wide.ln() / narrow.ln();
    println!("load transmission {narrow:.3} (80 mm) → {wide:.3} (160 mm): log ratio {ratio:.3}");
    assert!(narrow < wide && wide < 1.0, "{narrow} → {wide}");
    assert!(
        (0.25..0.75).contains(&ratio),
        "log ratio {ratio} (Janssen: 0.5)"
    );
}

/// The mean of a scalar observation over its seeds.
fn mean_over_seeds(s: &dem_xcheck::gap::model::Simulated) -> f64 {
    let v: Vec<f64> = s
        .replicates
        .iter()
        .map(|r| match r {
            dem_xcheck::gap::measured::Replicate::Scalar(x) => *x,
            _ => unreachable!("scalar"),
        })
        .collect();
    v.iter().sum::<f64>() / v.len() as f64
}

#[test]
#[ignore = "release-only: ≈ 10 s of native bulk DEM runs; .ci/run: cargo test --release --test gap_bulk_bench -- --ignored"]
fn a_run_store_gives_back_the_same_bits_without_running_again() {
    use dem_xcheck::gap::bulk::BulkSimulator;
    use dem_xcheck::gap::effects::{Active, by_name};
    use dem_xcheck::gap::model::{Query, Simulator};
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().unwrap();
    let q = Query {
        test: "compression",
        condition: None,
        quantity: "axial_strain",
    };
    let rolling = [Active {
        effect: by_name("rolling_resistance").unwrap(),
        params: vec![0.3],
    }];
    let fresh = || {
        BulkSimulator::new(bench_bulk::tests(root).unwrap(), vec![1])
            .with_store(dir.path())
            .unwrap()
    };
    let first = fresh();
    let a = first.simulate(&q, &rolling).unwrap();
    assert_eq!((first.runs(), first.stored_runs()), (1, 0));
    // A new process (here: a new simulator, empty memory cache) reads it back.
    let second = fresh();
    let b = second.simulate(&q, &rolling).unwrap();
    assert_eq!((second.runs(), second.stored_runs()), (0, 1));
    assert_eq!(a, b);
    // The sieve analysis is read off the fill, not kept in the store: a run read
    // back gives it too, the same as the fill's own at the run's seed (1) and scale.
    let passing = Query {
        quantity: "passing_4mm",
        ..q
    };
    let p = second.simulate(&passing, &[]).unwrap();
    let dem_xcheck::gap::bulk::Protocol::Compression(cfg) = &second.tests["compression"].protocol
    else {
        unreachable!("the bench test is a compression")
    };
    let scale = second.tests["compression"].scale;
    let direct = dem_xcheck::protocol::compression::specimen_passing(
        cfg,
        1,
        scale,
        dem_xcheck::gap::bulk::SIEVE_APERTURE_M,
    )
    .unwrap();
    assert_eq!(
        p.replicates,
        vec![dem_xcheck::gap::measured::Replicate::Scalar(direct)]
    );
    assert!(direct > 0.0 && direct < 1.0, "passing {direct}");
    for f in std::fs::read_dir(dir.path()).unwrap() {
        let text = std::fs::read_to_string(f.unwrap().path()).unwrap();
        assert!(
            text.contains("axial_strain") && !text.contains("passing"),
            "{text}"
        );
    }
    assert_eq!(second.runs(), 1, "another effect (here none) is a new run");
    // Another quantity of the same run is in the same file; another effect is a new run.
    let solid = Query {
        quantity: "solid_fraction",
        ..q
    };
    second.simulate(&solid, &rolling).unwrap();
    assert_eq!(second.stored_runs(), 1, "memory cache first");
    second.simulate(&q, &[]).unwrap();
    assert_eq!(second.runs(), 1, "memory cache");
    // A damaged file is run again, not trusted.
    for f in std::fs::read_dir(dir.path()).unwrap() {
        std::fs::write(f.unwrap().path(), "{").unwrap();
    }
    let third = fresh();
    assert_eq!(third.simulate(&q, &rolling).unwrap(), a);
    assert_eq!((third.runs(), third.stored_runs()), (1, 0));
}
