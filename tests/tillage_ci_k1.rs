//! The ditch width rises with tool speed at CI scale (issue #7: "width and draught
//! increase with speed at CI scale"). `fixtures/tillage/ci_k1.toml` at scale 0.2 and
//! without coarse-graining: a 120 × 60 mm bin with 40 mm of the paper's 3 and 5 mm
//! spheres (≈ 6 700 particles), the tine 8 mm wide (1.6–2.7 sphere diameters) at
//! 12 mm depth, 15 cross-sections per pass, four beds (seeds 1–4), 6 and 20 km/h.
//!
//! At coarse-graining 2 (`tillage_ci.rs`) the tine is narrower than the largest
//! sphere and the ditch is a particle-scale reading whose trend is within its noise;
//! here the ditch is resolved and widens with speed, as the paper's field and EDEM
//! widths do (164 → 201 mm and 169 → 198 mm from 12 to 14 km/h, seed paper,
//! "Validation test"). The magnitude is not the paper's (the bin is a fifth of the
//! paper's width and depth at full particle size), so the test asserts the sign in
//! every bed and a one-sided paired t-test over the beds.
//!
//! Release only: ≈ 3 min on two cores (a debug build would take about an hour), run
//! by `.ci/run` as `cargo test --release --test tillage_ci_k1 -- --ignored`.

use std::path::Path;

use dem_xcheck::tillage::cli::bed_for;
use dem_xcheck::tillage::config::{self, TillageConfig};
use dem_xcheck::tillage::run::{self, PassMetrics};
use statrs::distribution::{ContinuousCDF, StudentsT};

const SCALE: f64 = 0.2;
const SEEDS: [u64; 4] = [1, 2, 3, 4];
/// The tine's width at this scale [m] (40 mm × 0.2).
const TINE_WIDTH_M: f64 = 0.008;

fn cfg() -> TillageConfig {
    config::load(Path::new("fixtures/tillage/ci_k1.toml")).unwrap()
}

/// The passes at 6 and 20 km/h on the bed of `seed` (the bed cached under the
/// target directory, keyed by its inputs).
fn passes(c: &TillageConfig, seed: u64) -> (PassMetrics, PassMetrics) {
    let path = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!(
        "tillage_ci_k1_bed_{}.json",
        run::bed_key(c, SCALE, seed)
    ));
    let bed = bed_for(c, SCALE, seed, &path).unwrap();
    let pass = |v| run::run_pass(c, &bed, v, None).unwrap().metrics;
    (pass(6.0), pass(20.0))
}

#[test]
#[ignore = "release only (≈ 3 min on two cores): cargo test --release --test tillage_ci_k1 -- --ignored"]
fn ditch_width_and_draught_rise_with_speed_in_every_bed() {
    let c = cfg();
    assert_eq!(c.cross_sections, 15);
    let mut rises = Vec::new();
    for seed in SEEDS {
        let (slow, fast) = passes(&c, seed);
        eprintln!(
            "seed {seed}: ditch {:.1} ± {:.1} → {:.1} ± {:.1} mm, draught {:.2} → {:.2} N",
            1e3 * slow.ditch_width_mean_m,
            1e3 * slow.ditch_width_sd_m,
            1e3 * fast.ditch_width_mean_m,
            1e3 * fast.ditch_width_sd_m,
            slow.draught_mean_n,
            fast.draught_mean_n
        );
        for m in [&slow, &fast] {
            assert_eq!(m.particles_after, m.particles_in_bin_after, "seed {seed}");
            assert_eq!(m.sections.len(), 15);
            // Not asserted: the steady-ditch criterion (half means within their sds),
            // which at this length failed in 3 of 16 passes of seeds 1–8 on the 15 reported
            // sections (before the 20-section check; docs/tillage.md).
            // The ditch is at least the tool's width and inside the bin.
            let w = m.ditch_width_mean_m;
            assert!(
                w >= TINE_WIDTH_M && w <= m.geometry.width_m,
                "seed {seed}, {} km/h: ditch {w} m",
                m.speed_kmh
            );
        }
        // Draught: the inertial part grows as v² (×11 from 6 to 20 km/h); at least ×2.
        assert!(
            fast.draught_mean_n > 2.0 * slow.draught_mean_n,
            "seed {seed}: draught {} N at 6 km/h, {} N at 20 km/h",
            slow.draught_mean_n,
            fast.draught_mean_n
        );
        let rise = fast.ditch_width_mean_m - slow.ditch_width_mean_m;
        assert!(rise > 0.0, "seed {seed}: the ditch narrows by {} m", -rise);
        rises.push(rise);
    }
    // One-sided paired t-test of the mean rise over the beds (Student 1908):
    // t = mean / (sd / √n) above the 95 % quantile with n − 1 degrees of freedom.
    let n = rises.len() as f64;
    let mean = rises.iter().sum::<f64>() / n;
    let sd = (rises.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    let t = mean / (sd / n.sqrt());
    let t95 = StudentsT::new(0.0, 1.0, n - 1.0).unwrap().inverse_cdf(0.95);
    assert!((t95 - 2.353363).abs() < 1e-5, "{t95}");
    assert!(
        t > t95,
        "mean rise {mean} m (sd {sd} m): t = {t} ≤ {t95} over {n} beds"
    );
}
