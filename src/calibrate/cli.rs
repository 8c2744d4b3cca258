//! `xcheck calibrate PLAN.toml --out DIR [--emit slurm] [--point ID]`.

use std::path::PathBuf;

use clap::Args;

use super::campaign::Campaign;
use super::plan::Plan;
use super::simulator::{Simulator, SurrogateSimulator};
use crate::error::{Error, Result};

/// Arguments of `xcheck calibrate`.
#[derive(Debug, Args)]
pub struct CalibrateArgs {
    /// Plan file (TOML).
    pub plan: PathBuf,
    /// Campaign directory (created; a re-run resumes it).
    #[arg(long)]
    pub out: PathBuf,
    /// Instead of running, write a job-array script for the next stage (`slurm`).
    #[arg(long)]
    pub emit: Option<String>,
    /// Run one job `stage:index:test:seed` and record it (what the job array calls).
    #[arg(long)]
    pub point: Option<String>,
    /// Parallel jobs on local cores (default: all).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Run every design point with this engine instead of the plan's simulator.
    #[arg(long, value_enum)]
    pub engine: Option<crate::engine::cli::EngineArg>,
    /// With `--engine liggghts`: run each point under `mpirun -np N`.
    #[arg(long)]
    pub mpi: Option<u32>,
}

/// Builds the simulator a plan names (or the engine given on the command line).
pub fn simulator(
    plan: &Plan,
    engine: Option<crate::engine::cli::EngineArg>,
    out: &std::path::Path,
) -> Result<Box<dyn Simulator>> {
    let configs = || {
        plan.plan
            .configs
            .iter()
            .map(|(t, p)| (t.clone(), plan.dir.join(p)))
            .collect()
    };
    if let Some(e) = engine {
        return Ok(Box::new(super::native::EngineSimulator {
            kind: e.into(),
            configs: configs(),
            scale: plan.plan.scale,
            work: out.join("engine-runs"),
        }));
    }
    match plan.plan.simulator.as_str() {
        "surrogate" => Ok(Box::new(SurrogateSimulator {
            noise: plan.plan.surrogate_noise,
        })),
        "native" => Ok(Box::new(super::NativeSimulator {
            configs: plan
                .plan
                .configs
                .iter()
                .map(|(t, p)| (t.clone(), plan.dir.join(p)))
                .collect(),
            scale: plan.plan.scale,
        })),
        other => Err(Error::Invalid(format!(
            "simulator \"{other}\" is not available in this build"
        ))),
    }
}

/// Runs the command.
pub fn run(a: &CalibrateArgs) -> Result<i32> {
    if let Some(n) = a.mpi {
        // SAFETY: set once at start-up, before any thread of this process exists;
        // read by engine::bulk::launcher.
        unsafe { std::env::set_var("XCHECK_MPI_RANKS", n.to_string()) };
    }
    let plan = Plan::load(&a.plan)?;
    let sim = simulator(&plan, a.engine, &a.out)?;
    let campaign = Campaign {
        plan: &plan,
        dir: a.out.clone(),
        sim: sim.as_ref(),
    };
    if let Some(id) = &a.point {
        let r = campaign.run_job(&campaign.job_by_id(id)?)?;
        println!("{id}: {} {}", r.status, r.error.unwrap_or_default());
        return Ok(if r.status == "ok" { 0 } else { 1 });
    }
    if let Some(kind) = &a.emit {
        if kind != "slurm" {
            return Err(Error::Invalid(format!(
                "--emit {kind}: only `slurm` is supported"
            )));
        }
        match campaign.emit_slurm(&a.plan)? {
            Some(p) => println!("wrote {}", p.display()),
            None => println!(
                "screening and response-surface stages are complete; run without --emit to fit, optimise and verify"
            ),
        }
        return Ok(0);
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.jobs.unwrap_or(0))
        .build()
        .map_err(|e| Error::Invalid(e.to_string()))?;
    let s = pool.install(|| campaign.run())?;
    println!(
        "campaign {} ({} simulations, {} failed)",
        s.plan,
        s.simulations,
        s.failed.len()
    );
    println!("kept factors: {}", s.kept.join(", "));
    for (p, v) in &s.calibrated {
        println!("  {p} = {v:.6}");
    }
    for v in &s.verification {
        println!(
            "  {}: target {} mean {:.4} error {:+.2} %",
            v.response, v.target, v.mean, v.error_pct
        );
    }
    for w in &s.warnings {
        println!("warning: {w}");
    }
    println!("{}", a.out.join("report.md").display());
    Ok(0)
}
