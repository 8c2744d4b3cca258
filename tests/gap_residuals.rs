//! Residual and trend maths against hand-computed values.

use std::path::Path;

use dem_xcheck::gap::diagnose::Holdout;
use dem_xcheck::gap::gap_test::max_z_threshold;
use dem_xcheck::gap::measured::{self, Replicate};
use dem_xcheck::gap::model::Simulated;
use dem_xcheck::gap::residuals::{self, line, mean_sd, pooled_cv};

#[test]
fn paper_ditch_width_slopes() {
    // Least squares through (12, 164), (13, 182), (14, 201): x̄ = 13, Σ(x−x̄)² = 2,
    // b = (−164 + 201)/2 = 18.5 mm per km/h; simulated (169, 184.5, 198): (198 − 169)/2 = 14.5.
    let x = [12.0, 13.0, 14.0];
    let m = line(&x, &[164.0, 182.0, 201.0]).unwrap();
    let s = line(&x, &[169.0, 184.5, 198.0]).unwrap();
    assert!((m.slope - 18.5).abs() < 1e-12 && (s.slope - 14.5).abs() < 1e-12);
    // Residuals of the measured line: 164 − (182.33 − 18.5) etc.; SSE = 1/6, se = √(SSE/1 / 2).
    let se = ((1.0f64 / 6.0) / 2.0).sqrt();
    assert!((m.slope_se - se).abs() < 1e-12, "{}", m.slope_se);
}

#[test]
fn paper_replicate_cv_is_pooled_from_the_verification_runs() {
    // verification_runs.csv: AOR 38.1/37.66/37.88, strain 27.84/28.39/28.04.
    let cv = pooled_cv(&[vec![38.1, 37.66, 37.88], vec![27.84, 28.39, 28.04]]).unwrap();
    let (m1, s1) = mean_sd(&[38.1, 37.66, 37.88]);
    let (m2, s2) = mean_sd(&[27.84, 28.39, 28.04]);
    let hand = (((s1.unwrap() / m1).powi(2) + (s2.unwrap() / m2).powi(2)) / 2.0).sqrt();
    assert!((cv - hand).abs() < 1e-15);
    assert!(
        (cv - dem_xcheck::gap::bench::PAPER_REPLICATE_CV).abs() < 5e-6,
        "{cv}"
    );
}

#[test]
fn standardised_residual_of_replicates() {
    // measured 10, 12 (mean 11, s = √2, u = 1); simulated 14, 14, 14 (u = 0): z = 3/1 = 3.
    let set = measured::parse(
        "test,condition_name,condition_value,quantity,value,unit,seed\nt,,,q,10,N,1\nt,,,q,12,N,2\n",
        Path::new("m.csv"),
    )
    .unwrap();
    let sim = Simulated {
        replicates: vec![Replicate::Scalar(14.0); 3],
        applied: vec![],
    };
    let r = residuals::standardise(0, &set.observations[0], &sim, None).unwrap();
    assert!(
        (r.z - 3.0).abs() < 1e-12 && r.sigma_source == "replicates",
        "{r:?}"
    );
    // A stated uncertainty overrides the spread: σ = √(0.5² + 0) → z = 6.
    let set = measured::parse(
        "test,condition_name,condition_value,quantity,value,unit,seed,uncertainty\nt,,,q,10,N,1,0.5\nt,,,q,12,N,2,0.5\n",
        Path::new("m.csv"),
    )
    .unwrap();
    let r = residuals::standardise(0, &set.observations[0], &sim, None).unwrap();
    assert!((r.z - 6.0).abs() < 1e-12 && r.sigma_source == "stated");
    // Simulated spread adds in quadrature: sim 13, 15 (u = 1), measured u = 1 → σ = √2, z = 3/√2.
    let sim = Simulated {
        replicates: vec![Replicate::Scalar(13.0), Replicate::Scalar(15.0)],
        applied: vec![],
    };
    let set = measured::parse(
        "test,condition_name,condition_value,quantity,value,unit,seed\nt,,,q,10,N,1\nt,,,q,12,N,2\n",
        Path::new("m.csv"),
    )
    .unwrap();
    let r = residuals::standardise(0, &set.observations[0], &sim, None).unwrap();
    assert!((r.z - 3.0 / 2f64.sqrt()).abs() < 1e-12);
}

#[test]
fn trend_significance_of_the_paper_ditch_widths() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/gap/seed-paper");
    let set = measured::load(&root.join("measured.csv")).unwrap();
    let m = dem_xcheck::gap::model::load(&root.join("model.toml")).unwrap();
    let d = dem_xcheck::gap::diagnose::diagnose(
        &set,
        m.simulator.as_ref(),
        &[],
        &Holdout::None,
        &Default::default(),
    )
    .unwrap();
    let t = &d.trends[0];
    // σ_i = CV·√(meas² + sim²) per speed; se(Δb) = √(σ₁² + σ₃²)/2 in mm per km/h.
    let cv = d.fallback_cv.unwrap();
    let s = |a: f64, b: f64| cv * (a * a + b * b).sqrt();
    let se = (s(164.0, 169.0).powi(2) + s(201.0, 198.0).powi(2)).sqrt() / 2.0;
    assert!(
        (t.slope_difference_se * t.file_unit_factor - se).abs() < 1e-9,
        "{} vs {se}",
        t.slope_difference_se * t.file_unit_factor
    );
    // Residual t test on d = sim − meas = (5, 2.5, −3): slope −4, SSE = 1.5, se = √(1.5/2), t = −4.62, 1 dof.
    let tdist = statrs::distribution::StudentsT::new(0.0, 1.0, 1.0).unwrap();
    use statrs::distribution::ContinuousCDF;
    let p = 2.0 * tdist.sf(4.0 / (1.5f64 / 2.0).sqrt());
    assert!(
        (t.p_value_residual - p).abs() < 1e-9,
        "{} vs {p}",
        t.p_value_residual
    );
}

#[test]
fn curve_segments_split_loading_and_unloading() {
    let d = tempfile::tempdir().unwrap();
    let mk = |f: &dyn Fn(f64) -> f64| {
        let mut s = String::from("step,time_s,overlap_m,force_n,branch\n");
        for k in 0..=20 {
            let ov = if k <= 10 { k as f64 } else { (20 - k) as f64 } * 1e-6;
            s.push_str(&format!("{k},{},{ov:e},{:e},\n", k as f64 * 1e-3, f(ov)));
        }
        s
    };
    std::fs::write(d.path().join("m.csv"), mk(&|o| 1e3 * o)).unwrap();
    let set = measured::parse(
        "test,condition_name,condition_value,quantity,value,unit,seed,uncertainty,curve\nc,,,normal_force,,N,1,1e-4,m.csv\n",
        &d.path().join("data.csv"),
    )
    .unwrap();
    // Simulated: the same loading, 2e-4 N higher on unloading → z = 2 on unloading points only.
    let sim_curve =
        dem_xcheck::curve::Curve::from_csv(&mk(&|o| 1e3 * o), Path::new("s"), "s").unwrap();
    let mut sim_curve = sim_curve;
    for p in sim_curve.points.iter_mut().filter(|p| p.step > 10) {
        p.force_n += 2e-4;
    }
    let sim = Simulated {
        replicates: vec![Replicate::Curve(sim_curve)],
        applied: vec![],
    };
    let r = residuals::standardise(0, &set.observations[0], &sim, None).unwrap();
    assert_eq!(r.segments.len(), 2);
    assert_eq!(r.segments[0].kind, "unloading");
    assert!((r.segments[0].rms_z - 2.0).abs() < 1e-9, "{:?}", r.segments);
    assert!(r.segments[1].rms_z.abs() < 1e-9 && r.segments[1].kind == "loading");
}

#[test]
fn bonferroni_bound() {
    // Φ⁻¹(1 − 0.05/10) for N = 5: 2.5758.
    assert!((max_z_threshold(5) - 2.575829).abs() < 1e-5);
}

#[test]
fn variance_term_of_the_gaussian_likelihood() {
    // measured 10, 12 (u = 1); simulated 13, 15 (u = 1): σ² = 2, ln(σ²/u_meas²) = ln 2.
    let set = measured::parse(
        "test,condition_name,condition_value,quantity,value,unit,seed\nt,,,q,10,N,1\nt,,,q,12,N,2\n",
        Path::new("m.csv"),
    )
    .unwrap();
    let sim = Simulated {
        replicates: vec![Replicate::Scalar(13.0), Replicate::Scalar(15.0)],
        applied: vec![],
    };
    let r = residuals::standardise(0, &set.observations[0], &sim, None).unwrap();
    assert!((r.ln_var_ratio - 2f64.ln()).abs() < 1e-12, "{r:?}");
    // A simulation without spread adds nothing; the dimer runs of the wide-cell bench
    // (LT ± 0.107 against the model's ± 0.017) would add ln(1 + (0.107/0.017)²) = 3.704.
    assert_eq!(residuals::ln_var_ratio(1.0, 0.0), 0.0);
    assert!((residuals::ln_var_ratio(0.017, 0.107) - 3.70416).abs() < 1e-5);
}
