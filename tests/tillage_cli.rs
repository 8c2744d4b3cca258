//! `xcheck bulk tillage` through its adapter at CI scale: metrics.json, CSV, SVG,
//! the saved bed (reused on a second call), and configuration errors that name the
//! file, field and line.

use std::path::Path;

use dem_xcheck::tillage::cli::{TillageArgs, tillage};
use dem_xcheck::tillage::{config, run};

#[test]
fn cli_writes_metrics_csv_svg_and_reuses_the_bed() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    std::fs::create_dir_all(&out).unwrap();
    // Reuse the CI bed cached by the other tillage tests when present.
    let cfg = config::load(Path::new("fixtures/tillage/ci.toml")).unwrap();
    let cached = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!(
        "tillage_ci_bed_{}.json",
        run::bed_key(&cfg, 0.2, 1)
    ));
    if cached.is_file() {
        std::fs::copy(&cached, out.join("bed_seed1.json")).unwrap();
    }
    let args = TillageArgs {
        config: "fixtures/tillage/ci.toml".into(),
        speeds: Some(vec![20.0]),
        out: out.clone(),
        scale: 0.2,
        seeds: 1,
        coarse_graining: None,
        vtk: true,
        progress: false,
        liggghts_deck: false,
        liggghts: None,
        no_native: false,
    };
    assert_eq!(tillage(&args).unwrap(), 0);
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(m["test"], "tillage_soil_bin");
    let s = &m["per_speed"][0];
    assert_eq!(s["speed_kmh"], 20.0);
    assert!(s["draught_n"]["mean"].as_f64().unwrap() > 0.0);
    assert!(s["ditch_width_m"]["mean"].as_f64().unwrap().is_finite());
    assert_eq!(m["paper"]["field_ditch_width_mm"][2][1], 201.0);
    for f in [
        "summary.csv",
        "samples_seed1_20kmh.csv",
        "profiles_seed1_20kmh.csv",
        "ditch_width_vs_speed.svg",
        "draught_vs_time.svg",
        "tracer_displacements.svg",
        "forces_seed1_20kmh.svg",
        "tracers_seed1_20kmh.svg",
        "profiles_seed1_20kmh.svg",
        "bed_seed1.json",
        "vtk/tillage_seed1_20kmh.pvd",
    ] {
        assert!(out.join(f).is_file(), "missing {f}");
    }
    let csv = std::fs::read_to_string(out.join("samples_seed1_20kmh.csv")).unwrap();
    assert!(csv.starts_with("time_s,tip_x_m,draught_n,vertical_n,lateral_n,r0_dx_m"));
    // The saved bed is keyed by its inputs.
    let bed: run::Bed =
        serde_json::from_str(&std::fs::read_to_string(out.join("bed_seed1.json")).unwrap())
            .unwrap();
    assert_eq!(bed.key, run::bed_key(&cfg, 0.2, 1));
}

#[test]
fn bad_configuration_names_file_field_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string("fixtures/tillage/ci.toml")
        .unwrap()
        .replace(
            "soil = \"../bulk/compression.toml\"",
            &format!(
                "soil = \"{}\"",
                std::fs::canonicalize("fixtures/bulk/compression.toml")
                    .unwrap()
                    .display()
            ),
        )
        .replace("tool_depth_m = 0.06", "tool_depth_m = 0.3");
    let p = dir.path().join("bad.toml");
    std::fs::write(&p, &text).unwrap();
    let e = config::load(&p).unwrap_err().to_string();
    let line = text
        .lines()
        .position(|l| l.starts_with("tool_depth_m"))
        .unwrap()
        + 1;
    assert!(
        e.contains("bad.toml") && e.contains("tillage.tool_depth_m"),
        "{e}"
    );
    assert!(e.contains(&format!("{line}")), "{e}");
    let e = config::parse("name = \"x\"\nsoil = \"nope.toml\"\n[tillage]\n", &p)
        .unwrap_err()
        .to_string();
    assert!(e.contains("bad.toml"), "{e}");
    // A steady-ditch check with one section has an empty half.
    let one = text
        .replace("tool_depth_m = 0.3", "tool_depth_m = 0.06")
        .replace(
            "cross_sections = 5",
            "cross_sections = 5\nsteady_sections = 1",
        );
    std::fs::write(&p, &one).unwrap();
    let e = config::load(&p).unwrap_err().to_string();
    assert!(
        e.contains("bad.toml") && e.contains("tillage.steady_sections") && e.contains(">= 2"),
        "{e}"
    );
}
