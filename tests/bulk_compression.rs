//! Sealed uniaxial compression at CI scale: the protocol runs end to end and its
//! metrics fall in bands around the paper's values (measured ε = 28.12 %, EDEM
//! 27.84–28.39 %; seed paper, "Uniaxial seal compression" results).

use std::path::Path;

use dem_xcheck::protocol::{compression, config};

#[test]
fn compression_at_ci_scale_gives_a_plausible_strain() {
    let mut cfg = config::load_compression(Path::new("fixtures/bulk/compression.toml")).unwrap();
    // CI: the paper's fast rate option (50 mm/s) and a looser settle criterion.
    cfg.rate_m_s = 0.05;
    cfg.common.solver.settle_velocity_m_s = 0.02;
    let r = compression::run(&cfg, 3, 0.2).unwrap();
    assert!(r.particles > 40, "{} particles", r.particles);
    assert!(
        r.peak_force_n >= r.target_force_n,
        "peak {} < target {}",
        r.peak_force_n,
        r.target_force_n
    );
    assert!(r.h1_m < r.h0_m && r.h0_m < 0.2 * 0.2);
    // Eq. 1 of the paper, from the two recorded heights.
    assert_eq!(r.axial_strain, (r.h0_m - r.h1_m) / r.h0_m);
    assert!(
        (0.10..0.50).contains(&r.axial_strain),
        "axial strain {}",
        r.axial_strain
    );
    assert!(
        (0.30..0.68).contains(&r.solid_fraction_h0),
        "solid fraction {}",
        r.solid_fraction_h0
    );
    // The curve loads to the target and unloads to zero force.
    let last = r.curve.last().unwrap();
    assert!(last.force_n <= 0.0 && last.phase == 2);
    assert!(r.curve.iter().any(|p| p.phase == 1) && r.curve.iter().any(|p| p.phase == 2));
}

/// Load transmission to the floor (Janssen 1895): the platen load that the cylinder
/// wall does not carry by friction. Without wall friction the floor carries all of it
/// (force balance at quasi-static load: F_floor = F_platen + W, ratio 1); with the
/// paper's steel wall (μw 0.5) the wall carries a share, so the ratio is below 1.
#[test]
fn load_transmission_is_one_without_wall_friction_and_less_with_it() {
    let mut cfg = config::load_compression(Path::new("fixtures/bulk/compression.toml")).unwrap();
    cfg.rate_m_s = 0.05;
    cfg.common.solver.settle_velocity_m_s = 0.02;
    let mut slippery = cfg.clone();
    slippery.common.wall_law.tangential.friction = 0.0;
    let free = compression::run(&slippery, 3, 0.2).unwrap();
    // Inertia of a 50 mm/s platen on ≈ 60 spheres is a few per cent of the load.
    assert!(
        (free.load_transmission - 1.0).abs() < 0.05,
        "μw = 0: transmission {}",
        free.load_transmission
    );
    let rough = compression::run(&cfg, 3, 0.2).unwrap();
    println!(
        "load transmission: μw = 0 {}, μw = 0.5 {}",
        free.load_transmission, rough.load_transmission
    );
    assert!(
        rough.load_transmission < free.load_transmission - 0.05,
        "μw = 0.5: transmission {} (μw = 0: {})",
        rough.load_transmission,
        free.load_transmission
    );
}

#[test]
fn cli_adapter_writes_metrics_curves_and_plot() {
    // Through `bulk::cli::compression` (what `xcheck bulk compression` calls), at a
    // tiny scale with the paper's 50 mm/s option.
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string("fixtures/bulk/compression.toml")
        .unwrap()
        .replace("settle_velocity_m_s = 0.005", "settle_velocity_m_s = 0.03");
    let cfg = dir.path().join("c.toml");
    std::fs::write(&cfg, text).unwrap();
    let args = dem_xcheck::bulk::cli::CompressionArgs {
        config: cfg,
        out: dir.path().join("out"),
        scale: 0.15,
        seeds: 1,
        rate_m_s: Some(0.05),
        vtk: true,
        progress: false,
    };
    assert_eq!(dem_xcheck::bulk::cli::compression(&args).unwrap(), 0);
    let m: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("out/metrics.json")).unwrap(),
    )
    .unwrap();
    let eps = m["axial_strain"]["mean"].as_f64().unwrap();
    assert!(eps > 0.0 && eps < 0.6, "strain {eps}");
    assert_eq!(m["rate_m_s"].as_f64(), Some(0.05));
    let csv = std::fs::read_to_string(dir.path().join("out/curve_seed1.csv")).unwrap();
    assert!(
        csv.starts_with("time_s,platen_z_m,strain,stress_pa,force_n,phase\n")
            && csv.lines().count() > 10
    );
    // The turning point is a recorded row: the largest strain of the curve file.
    let strains: Vec<f64> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(2).unwrap().parse::<f64>().unwrap())
        .filter(|x| x.is_finite())
        .collect();
    let max = strains.iter().cloned().fold(f64::MIN, f64::max);
    let peak = m["peak_strain"]["mean"].as_f64().unwrap();
    assert!(
        (peak - max).abs() < 1e-12 && peak > eps,
        "peak {peak}, curve max {max}"
    );
    let recovered = m["recovered_strain"]["mean"].as_f64().unwrap();
    assert!(
        (recovered - (peak - eps)).abs() < 1e-12,
        "recovered {recovered}"
    );
    // 25, 50, 75 % of 300 N on 80 mm (59.68 kPa), rising along the loading branch.
    let at: Vec<f64> = ["14.9_kpa", "29.8_kpa", "44.8_kpa"]
        .iter()
        .map(|k| m["strain_at_stress"][k]["mean"].as_f64().unwrap())
        .collect();
    assert!(
        0.0 <= at[0] && at[0] < at[1] && at[1] < at[2] && at[2] < peak,
        "{at:?}"
    );
    assert!(
        std::fs::read_to_string(dir.path().join("out/stress_strain.svg"))
            .unwrap()
            .contains("<polyline")
    );
    assert!(dir.path().join("out/vtk/compression_seed1.pvd").exists());
}

#[test]
fn bad_config_names_file_field_and_line() {
    let text = std::fs::read_to_string("fixtures/bulk/compression.toml")
        .unwrap()
        .replace("lambda_p = 0.543", "lambda_p = 1.5");
    let e = config::parse_compression(&text, Path::new("c.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("c.toml:")
            && e.contains("law.particle.normal.lambda_p")
            && e.contains("0 <= λp < 1"),
        "{e}"
    );
    let line: usize = e.split(':').nth(1).unwrap().parse().unwrap();
    assert!(
        text.lines()
            .nth(line - 1)
            .unwrap()
            .contains("lambda_p = 1.5"),
        "{e}"
    );
    let text = std::fs::read_to_string("fixtures/bulk/compression.toml")
        .unwrap()
        .replace("rate_m_s = 0.032", "rate_m_s = -1.0");
    let e = config::parse_compression(&text, Path::new("c.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("compression.rate_m_s") && e.contains("> 0"),
        "{e}"
    );
}

/// A fast platen (200 mm/s) strikes the top spheres before the bed carries it: the
/// force spikes through the seating force and falls back. `seating = "sustained"`
/// reads h0 at the last upward crossing before the target, so every loading-phase
/// sample carries at least the seating force; the first-crossing rule keeps the
/// dip. The rule only reads the run: h1 and the peak force are bit-identical.
#[test]
fn sustained_seating_reads_h0_after_the_impact_spike() {
    let mut cfg = config::load_compression(Path::new("fixtures/bulk/compression.toml")).unwrap();
    cfg.rate_m_s = 0.2;
    cfg.common.solver.settle_velocity_m_s = 0.02;
    let first = compression::run(&cfg, 3, 0.2).unwrap();
    cfg.seating = config::Seating::Sustained;
    let sustained = compression::run(&cfg, 3, 0.2).unwrap();
    assert_eq!(first.h1_m.to_bits(), sustained.h1_m.to_bits());
    assert_eq!(
        first.peak_force_n.to_bits(),
        sustained.peak_force_n.to_bits()
    );
    assert!(
        sustained.h0_m < first.h0_m,
        "{} vs {}",
        sustained.h0_m,
        first.h0_m
    );
    let seating_n = cfg.seating_stress_pa * std::f64::consts::PI * (0.2 * 0.04f64).powi(2);
    let loading = |r: &compression::CompressionResult| -> Vec<f64> {
        r.curve
            .iter()
            .filter(|p| p.phase == 1)
            .map(|p| p.force_n)
            .collect()
    };
    assert!(loading(&first).iter().any(|&f| f < seating_n));
    assert!(loading(&sustained).iter().all(|&f| f >= seating_n));
    // The approach before h0 has no strain; the rest is Eq. 1's (h0 − z)/h0.
    for p in &sustained.curve {
        if p.phase == 0 {
            assert!(p.strain.is_nan());
        } else {
            assert_eq!(p.strain, (sustained.h0_m - p.platen_z_m) / sustained.h0_m);
        }
    }
    assert_eq!(
        sustained.axial_strain,
        (sustained.h0_m - sustained.h1_m) / sustained.h0_m
    );
}

#[test]
fn an_unknown_seating_rule_is_an_error_naming_the_field() {
    let text = std::fs::read_to_string("fixtures/bulk/compression.toml")
        .unwrap()
        .replace(
            "record_every_s = 0.0005",
            "record_every_s = 0.0005\nseating = \"last\"",
        );
    let e = config::parse_compression(&text, Path::new("c.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("compression.seating") && e.contains("\"sustained\""),
        "{e}"
    );
}

/// The specimen's sieve analysis (`compression::specimen_passing`): the mass
/// passing 4 mm is the fines fraction of the fill, a sampling of the configured
/// mass fractions; whole classes pass or stay by their width.
#[test]
fn the_specimen_sieve_passes_the_fines_by_mass() {
    let cfg = config::load_compression(Path::new("fixtures/bulk/compression.toml")).unwrap();
    // 3 mm (64.54 % by mass) passes 4 mm, 5 mm does not: the passing fraction is
    // the fill's sampled fines fraction. At scale 0.5 (a 40 × 100 mm cell) seeds 1–4
    // scatter about it by ≈ 0.02.
    let mut seen = Vec::new();
    for seed in 1..=4 {
        let p = compression::specimen_passing(&cfg, seed, 0.5, 0.004).unwrap();
        assert!((p - 0.6454).abs() < 0.06, "seed {seed}: passing {p}");
        println!("seed {seed}: passing 4 mm {p}");
        seen.push(p);
    }
    // Same seed, same fill; another seed, another sample.
    assert_eq!(
        compression::specimen_passing(&cfg, 1, 0.5, 0.004).unwrap(),
        seen[0]
    );
    assert!(seen.iter().any(|&p| p != seen[0]));
    // Every particle passes 6 mm, none 2 mm.
    assert_eq!(
        compression::specimen_passing(&cfg, 1, 0.5, 0.006).unwrap(),
        1.0
    );
    assert_eq!(
        compression::specimen_passing(&cfg, 1, 0.5, 0.002).unwrap(),
        0.0
    );
    // A dimer passes by its member diameter: at α = 2 the 5 mm class is two
    // spheres of 5 mm × (1/2)^(1/3) = 3.97 mm (equal volume), so all of it passes
    // 4 mm; at α = 1.5 the member is 5 mm × (2/3.375)^(1/3) = 4.20 mm, and only the
    // fines pass.
    let mut dimers = cfg.clone();
    dimers.common.shape = Some(dem_xcheck::bulk::clump::Dimer { aspect_ratio: 2.0 });
    assert_eq!(
        compression::specimen_passing(&dimers, 1, 0.3, 0.004).unwrap(),
        1.0
    );
    dimers.common.shape = Some(dem_xcheck::bulk::clump::Dimer { aspect_ratio: 1.5 });
    let p = compression::specimen_passing(&dimers, 1, 0.3, 0.004).unwrap();
    assert!(p > 0.4 && p < 0.9, "α = 1.5: passing {p}");
    // The classes' member diameters, 3 and 5 mm × 0.8399 = 2.520 and 4.200 mm: each
    // class passes just above its width and stays just below it.
    let at = |aperture_mm: f64| {
        compression::specimen_passing(&dimers, 1, 0.3, 1e-3 * aperture_mm).unwrap()
    };
    assert_eq!(at(2.51), 0.0);
    assert_eq!(at(2.53), p);
    assert_eq!(at(4.19), p);
    assert_eq!(at(4.21), 1.0);
}
