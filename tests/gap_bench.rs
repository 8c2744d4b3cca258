//! The CI-scale gap bench: twin experiments with withheld contact-level effects.

use dem_xcheck::gap::bench;
use dem_xcheck::gap::diagnose::Options;

#[test]
fn ci_bench_finds_the_withheld_effects() {
    let r = bench::run(20261212, 2, None, &Options::default()).unwrap();
    println!("{}", r.text());
    assert!(r.right_first >= 0.9, "{}", r.text());
    assert!(r.controls_ok, "{}", r.text());
    assert!(r.out_of_catalogue_ok, "{}", r.text());
    assert_eq!(r.confident_wrong, 0, "{}", r.text());
    assert!(r.mean_shrink_pct >= 70.0, "{}", r.text());
    assert!(r.min_discrepancy_shrink_pct >= 70.0, "{}", r.text());
    // Every effect of the contact catalogue is covered with at least two magnitudes.
    for e in bench::contact_catalogue() {
        let n = r
            .results
            .iter()
            .filter(|x| x.truth == bench::Truth::Effect(e.effect.name().into()))
            .count();
        assert!(n >= 2, "{}", e.effect.name());
    }
}

fn strip_times(mut r: bench::BenchReport) -> bench::BenchReport {
    r.wall_time_s = 0.0;
    r
}

#[test]
fn bench_is_deterministic_with_a_seed_and_the_file_round_trip_changes_nothing() {
    let opts = Options::default();
    let a = strip_times(bench::run(7, 1, None, &opts).unwrap());
    let b = strip_times(bench::run(7, 1, None, &opts).unwrap());
    assert_eq!(format!("{a:?}"), format!("{b:?}"));
    let d = tempfile::tempdir().unwrap();
    let c = strip_times(bench::run(7, 1, Some(d.path()), &opts).unwrap());
    let answers = |r: &bench::BenchReport| {
        r.results
            .iter()
            .map(|x| (x.id.clone(), x.answer.clone()))
            .collect::<Vec<_>>()
    };
    assert_eq!(answers(&a), answers(&c));
    assert!(d.path().join("control_1/measured.csv").is_file());
    // A different seed draws different magnitudes.
    let e = bench::run(8, 1, None, &opts).unwrap();
    assert_ne!(a.results[0].magnitude, e.results[0].magnitude);
}

#[test]
fn gap_cli_bench_and_diagnose() {
    use clap::Parser;
    #[derive(Parser)]
    struct Harness {
        #[command(subcommand)]
        cmd: dem_xcheck::gap::cli::GapCommand,
    }
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("bench");
    let h = Harness::parse_from([
        "gap",
        "bench",
        "--out",
        out.to_str().unwrap(),
        "--magnitudes",
        "1",
    ]);
    assert_eq!(dem_xcheck::gap::cli::run(&h.cmd).unwrap(), 0);
    assert!(out.join("bench.json").is_file() && out.join("bench.txt").is_file());
    // Every case's folder holds its data set and its diagnosis, which gives the bench's answer.
    let bench: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("bench.json")).unwrap()).unwrap();
    for r in bench["results"].as_array().unwrap() {
        let dir = out.join(r["id"].as_str().unwrap().replace(['#', '@'], "_"));
        assert!(dir.join("measured.csv").is_file() && dir.join("diagnosis.md").is_file());
        let d: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("diagnosis.json")).unwrap())
                .unwrap();
        let answer = match d["verdict"]["kind"].as_str().unwrap() {
            "explained" => d["verdict"]["effects"][0].as_str().unwrap().to_string(),
            "no_gap" => "no gap".into(),
            _ => "unexplained".into(),
        };
        assert_eq!(answer, r["answer"].as_str().unwrap(), "{}", dir.display());
    }
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/gap/seed-paper");
    let dout = d.path().join("paper");
    let h = Harness::parse_from([
        "gap",
        "diagnose",
        "--measured",
        root.join("measured.csv").to_str().unwrap(),
        "--model",
        root.join("model.toml").to_str().unwrap(),
        "--holdout",
        "speed_kmh=14",
        "--out",
        dout.to_str().unwrap(),
    ]);
    // No gap at the family-wise 5 % level: exit 0. The ditch width at 12 km/h
    // (169 simulated vs 164 mm measured, σ from the assumed CV) has z = 2.61, beyond
    // the bound of the five scores alone, Φ⁻¹(1 − 0.05/10) = 2.576, but within the
    // bound of the family with the ditch width's level, Φ⁻¹(1 − 0.05/12) = 2.638.
    // The report still shows the trend where the gap lies.
    assert_eq!(dem_xcheck::gap::cli::run(&h.cmd).unwrap(), 0);
    let md = std::fs::read_to_string(dout.join("diagnosis.md")).unwrap();
    assert!(
        md.contains("simulated slope 14.5 vs measured 18.5 mm per km/h"),
        "{md}"
    );
    assert!(dout.join("diagnosis.json").is_file() && dout.join("trend_0.svg").is_file());
    let d: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dout.join("diagnosis.json")).unwrap())
            .unwrap();
    let t = &d["gap_test"];
    let max = t["max"].as_f64().unwrap();
    assert!((max - 2.614).abs() < 1e-3, "{t}");
    assert!(
        (t["bound"].as_f64().unwrap() - 2.638257).abs() < 1e-5,
        "{t}"
    );
    assert_eq!(t["levels"][0]["group"], "tillage/ditch_width");
    assert_eq!(t["levels"][0]["m"], 3);
    assert_eq!(d["verdict"]["kind"], "no_gap");
    assert!(
        d["verdict_line"]
            .as_str()
            .unwrap()
            .contains("a trend significant on its own, not in the family"),
        "{}",
        d["verdict_line"]
    );
    // Bad hold-out spec: a clear error.
    let h = Harness::parse_from([
        "gap",
        "diagnose",
        "--measured",
        root.join("measured.csv").to_str().unwrap(),
        "--model",
        root.join("model.toml").to_str().unwrap(),
        "--holdout",
        "speed_kmh=15",
        "--out",
        dout.to_str().unwrap(),
    ]);
    let e = dem_xcheck::gap::cli::run(&h.cmd).unwrap_err().to_string();
    assert!(e.contains("holds out no observation"), "{e}");
}
