//! The calibration workflow end to end on an analytic surrogate whose truth is
//! known (the paper's Eq. 2), plus resumption, failure recording and job arrays.

use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

use dem_xcheck::calibrate::campaign::Campaign;
use dem_xcheck::calibrate::simulator::Responses;
use dem_xcheck::calibrate::{Plan, Simulator, SurrogateSimulator};

fn plan() -> Plan {
    Plan::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/calibrate/surrogate.toml"))
        .unwrap()
}

/// Newton's method on the printed Eq. 2 (coded units) for A = 37.74, ε = 28.12,
/// from the paper's optimum: an independent solution to compare with.
fn eq2_solution() -> (f64, f64) {
    let (mut x1, mut x2) = ((7.32 - 12.0) / 4.0, (0.543 - 0.45) / 0.125);
    for _ in 0..50 {
        let f1 = 20.52 - 4.41 * x1 + 1.09 * x2 + 5.15 * x1 * x1 + 7.28 * x2 * x2 - 37.74;
        let f2 = 22.53 - 2.92 * x1 + 4.06 * x2 + 5.69 * x1 * x2 + 4.24 * x1 * x1
            - 3.05 * x2 * x2
            - 28.12;
        let (a, b) = (-4.41 + 10.3 * x1, 1.09 + 14.56 * x2);
        let (c, d) = (-2.92 + 5.69 * x2 + 8.48 * x1, 4.06 + 5.69 * x1 - 6.1 * x2);
        let det = a * d - b * c;
        x1 -= (d * f1 - b * f2) / det;
        x2 -= (a * f2 - c * f1) / det;
    }
    (12.0 + 4.0 * x1, 0.45 + 0.125 * x2)
}

#[test]
fn the_campaign_recovers_the_known_optimum() {
    let plan = plan();
    let dir = tempfile::tempdir().unwrap();
    let sim = SurrogateSimulator {
        noise: plan.plan.surrogate_noise,
    };
    let s = Campaign {
        plan: &plan,
        dir: dir.path().into(),
        sim: &sim,
    }
    .run()
    .unwrap();
    assert_eq!(s.kept, vec!["dgamma", "lambda_p"]);
    let get = |p: &str| s.calibrated.iter().find(|(k, _)| k == p).unwrap().1;
    let (dg, lp) = eq2_solution();
    assert!(
        (dg - 7.30).abs() < 0.01 && (lp - 0.544).abs() < 0.001,
        "Newton: {dg} {lp}"
    );
    assert!(
        (get("law.normal.surface_energy_j_m2") - dg).abs() < 0.05,
        "{:?}",
        s.calibrated
    );
    assert!(
        (get("law.normal.lambda_p") - lp).abs() < 0.003,
        "{:?}",
        s.calibrated
    );
    // Non-significant factors stay at their centres, as in the paper (e = 0.4, μs = 0.55, ...).
    assert_eq!(get("law.damping.restitution"), 0.4);
    assert_eq!(get("law.normal.x"), 1.75);
    for v in &s.verification {
        assert!(v.error_pct.abs() < 1.0, "{v:?}");
    }
    // 13 screening + 13 CCD points, two tests each, plus 3 × 2 verification runs.
    assert_eq!(s.simulations, 13 * 2 + 13 * 2 + 6);
    assert!(
        s.exact_solutions.len() >= 2,
        "Eq. 2 has several exact solutions"
    );
    assert!(dir.path().join("summary.json").is_file() && dir.path().join("report.md").is_file());
}

/// Fails the first time it sees one given point, counting every call.
struct Flaky {
    inner: SurrogateSimulator,
    calls: AtomicUsize,
    fail_lambda: Option<f64>,
}

impl Simulator for Flaky {
    fn name(&self) -> String {
        "flaky".into()
    }
    fn run(&self, test: &str, params: &[(String, f64)], seed: u64) -> Result<Responses, String> {
        self.calls.fetch_add(1, Ordering::SeqCst);
        let lp = params
            .iter()
            .find(|(k, _)| k == "law.normal.lambda_p")
            .unwrap()
            .1;
        if self.fail_lambda.is_some_and(|f| (f - lp).abs() < 1e-9) && test == "repose" {
            return Err("diverged: kinetic energy grew".into());
        }
        if self.fail_lambda.is_some_and(|f| (f - lp).abs() < 1e-9) {
            return Ok([("axial_strain_pct".to_string(), f64::NAN)].into());
        }
        self.inner.run(test, params, seed)
    }
}

#[test]
fn failures_are_recorded_and_a_rerun_resumes() {
    let plan = plan();
    let dir = tempfile::tempdir().unwrap();
    // λp = 0.45 + 0.125·√2: the upper axial point of the CCD.
    let axial = 0.45 + 0.125 * 2f64.sqrt();
    let flaky = Flaky {
        inner: SurrogateSimulator { noise: 0.05 },
        calls: AtomicUsize::new(0),
        fail_lambda: Some(axial),
    };
    let s = Campaign {
        plan: &plan,
        dir: dir.path().into(),
        sim: &flaky,
    }
    .run()
    .unwrap();
    assert_eq!(s.failed.len(), 2, "{:?}", s.failed);
    assert!(
        s.failed.iter().any(|(_, e)| e.contains("diverged"))
            && s.failed.iter().any(|(_, e)| e.contains("NaN"))
    );
    let first = flaky.calls.load(Ordering::SeqCst);
    assert_eq!(first, 58);
    // Re-run with a healthy simulator: the two failed jobs are run again, and since
    // the refitted optimum moves, the 3 × 2 verification runs at the new point.
    let healthy = Flaky {
        inner: SurrogateSimulator { noise: 0.05 },
        calls: AtomicUsize::new(0),
        fail_lambda: None,
    };
    let s2 = Campaign {
        plan: &plan,
        dir: dir.path().into(),
        sim: &healthy,
    }
    .run()
    .unwrap();
    assert!(s2.failed.is_empty());
    assert_eq!(healthy.calls.load(Ordering::SeqCst), 2 + 6);
}

#[test]
fn slurm_emission_writes_one_task_per_pending_job() {
    let plan = plan();
    let dir = tempfile::tempdir().unwrap();
    let sim = SurrogateSimulator { noise: 0.05 };
    let c = Campaign {
        plan: &plan,
        dir: dir.path().into(),
        sim: &sim,
    };
    let script = c.emit_slurm(Path::new("plan.toml")).unwrap().unwrap();
    let text = std::fs::read_to_string(&script).unwrap();
    assert!(text.contains("#SBATCH --array=0-25"), "{text}");
    let commands = std::fs::read_to_string(dir.path().join("slurm/screening.commands")).unwrap();
    assert_eq!(commands.lines().count(), 26);
    // Each command is one `--point` job; running one records exactly that job.
    let id = commands
        .lines()
        .next()
        .unwrap()
        .split("--point ")
        .nth(1)
        .unwrap();
    let r = c.run_job(&c.job_by_id(id).unwrap()).unwrap();
    assert_eq!(r.status, "ok");
    // Point 0 of seed 1 runs with seed 1000 (each point its own packing).
    assert!(
        dir.path()
            .join("screening/p000-repose-s1000.json")
            .is_file()
    );
}

/// The native simulator runs one design point of the CI plan: the overrides reach
/// the bulk configuration and the compression protocol returns a strain (seed paper
/// Eq. 1) in a physical band. The whole CI plan runs end to end in `.ci/run`.
#[test]
fn native_simulator_runs_one_compression_point() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let plan = Plan::load(&root.join("fixtures/calibrate/ci_native.toml")).unwrap();
    let sim = dem_xcheck::calibrate::NativeSimulator {
        configs: plan
            .plan
            .configs
            .iter()
            .map(|(t, p)| (t.clone(), plan.dir.join(p)))
            .collect(),
        scale: plan.plan.scale,
    };
    let params = vec![
        ("law.particle.normal.lambda_p".to_string(), 0.6),
        ("law.particle.normal.surface_energy_j_m2".to_string(), 7.32),
    ];
    let r = sim.run("compression", &params, 3).unwrap();
    let strain = r["axial_strain_pct"];
    assert!((5.0..60.0).contains(&strain), "{r:?}");
    assert!((0.3..0.7).contains(&r["solid_fraction"]), "{r:?}");
    let bad = vec![("law.particle.nonsense.lambda_p".to_string(), 0.6)];
    assert!(
        sim.run("compression", &bad, 3)
            .unwrap_err()
            .contains("no table `nonsense`")
    );
    assert!(
        sim.run("shear_box", &params, 3)
            .unwrap_err()
            .contains("no configuration")
    );
}

/// A target outside the responses the design observed is an extrapolation: the
/// campaign still optimises (limits widened) and warns instead of stopping.
#[test]
fn a_target_outside_the_design_is_a_warning() {
    let mut plan = plan();
    // The surrogate's angle of repose stays below ≈ 60° over the CCD (Eq. 2 at ±√2).
    plan.targets[0].value = 90.0;
    let dir = tempfile::tempdir().unwrap();
    let sim = SurrogateSimulator { noise: 0.05 };
    let s = Campaign {
        plan: &plan,
        dir: dir.path().into(),
        sim: &sim,
    }
    .run()
    .unwrap();
    assert!(
        s.warnings
            .iter()
            .any(|w| w.contains("angle_of_repose_deg: target 90 lies outside the observed range")),
        "{:?}",
        s.warnings
    );
    assert!(!s.optima.is_empty());
}
