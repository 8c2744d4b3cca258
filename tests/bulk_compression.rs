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
