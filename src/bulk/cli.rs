//! clap adapters for `xcheck bulk repose|compression CONFIG.toml --out DIR …` and
//! `xcheck bench settle|compression`, to be wired into the CLI by `cli::mod`. Each
//! function returns the exit code (0 on success); errors are returned to `main`.

use std::path::{Path, PathBuf};

use serde_json::json;

use crate::error::{Error, Result};
use crate::protocol::plot::{Series, line_plot};
use crate::protocol::{
    compression, config, dense_compression, mean_sd, repose, settle, write_file,
};

/// `xcheck bulk repose CONFIG.toml --out DIR [--scale S] [--seeds N] [--vtk]`.
#[derive(Debug, Clone, clap::Args)]
pub struct ReposeArgs {
    /// Repose configuration (TOML, e.g. fixtures/bulk/repose.toml).
    pub config: PathBuf,
    /// Output directory (metrics.json, VTK).
    #[arg(long)]
    pub out: PathBuf,
    /// Geometry scale in (0, 1]; 1 = the paper's apparatus.
    #[arg(long, default_value_t = 1.0)]
    pub scale: f64,
    /// Number of seeds (1, 2, …, N).
    #[arg(long, default_value_t = 1)]
    pub seeds: u64,
    /// Write a VTK (.vtp + .pvd) series per seed.
    #[arg(long)]
    pub vtk: bool,
    /// Print progress (steps per second) on stderr.
    #[arg(long)]
    pub progress: bool,
}

/// `xcheck bulk compression CONFIG.toml --out DIR [--scale S] [--seeds N] [--rate-m-s V] [--vtk]`.
#[derive(Debug, Clone, clap::Args)]
pub struct CompressionArgs {
    /// Compression configuration (TOML, e.g. fixtures/bulk/compression.toml).
    pub config: PathBuf,
    /// Output directory (metrics.json, curves CSV + SVG, VTK).
    #[arg(long)]
    pub out: PathBuf,
    /// Geometry scale in (0, 1]; 1 = the paper's cylinder.
    #[arg(long, default_value_t = 1.0)]
    pub scale: f64,
    /// Number of seeds (1, 2, …, N).
    #[arg(long, default_value_t = 1)]
    pub seeds: u64,
    /// Platen speed [m/s], overriding the configuration (paper: 0.008, 0.032, 0.05).
    #[arg(long)]
    pub rate_m_s: Option<f64>,
    /// Write a VTK (.vtp + .pvd) series per seed.
    #[arg(long)]
    pub vtk: bool,
    /// Print progress (steps per second) on stderr.
    #[arg(long)]
    pub progress: bool,
}

/// Which benchmark.
#[derive(Debug, Clone, clap::Subcommand)]
pub enum BenchCase {
    /// perf-settle: 8000 spheres, Hertz–Mindlin, 10 000 steps, Rust vs LIGGGHTS on 1 and 2 cores.
    Settle(BenchSettleArgs),
    /// Dense confined compression, EEPA `liggghts` variant, Rust vs LIGGGHTS `edinburgh`
    /// on 1 and 2 cores (and, given a configuration, the paper protocol timed natively).
    Compression(BenchCompressionArgs),
    /// The tillage soil bin (default deck): native vs LIGGGHTS on the same bed, tool
    /// and steps, 1 and 2 cores (`tillage::bench`).
    Tillage(crate::tillage::bench::BenchTillageArgs),
}

/// `xcheck bench …`.
#[derive(Debug, Clone, clap::Args)]
pub struct BenchArgs {
    /// Benchmark.
    #[command(subcommand)]
    pub case: BenchCase,
}

/// `xcheck bench settle [--steps N] [--cores 1,2] [--no-liggghts] [--out DIR]`.
#[derive(Debug, Clone, clap::Args)]
pub struct BenchSettleArgs {
    /// Steps (CASE.md: 10 000).
    #[arg(long, default_value_t = 10_000)]
    pub steps: u64,
    /// Core counts to run (threads for Rust, MPI ranks for LIGGGHTS).
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    pub cores: Vec<usize>,
    /// Skip LIGGGHTS (Rust only).
    #[arg(long)]
    pub no_liggghts: bool,
    /// Directory for the LIGGGHTS runs and bench.json (default: a temp dir).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print progress on stderr.
    #[arg(long)]
    pub progress: bool,
    /// Runs of each engine at each core count, alternating Rust and LIGGGHTS; the
    /// ratios use the best run of each (a shared machine only ever slows a run).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    pub repeat: u32,
}

/// `xcheck bench compression [CONFIG.toml] [--scale S] [--cores 1,2] [--steps N] [--no-liggghts] [--out DIR]`.
#[derive(Debug, Clone, clap::Args)]
pub struct BenchCompressionArgs {
    /// Compression configuration: when given, the paper protocol is also timed (native only).
    pub config: Option<PathBuf>,
    /// Geometry scale of the paper protocol.
    #[arg(long, default_value_t = 0.25)]
    pub scale: f64,
    /// Core counts (threads for Rust, MPI ranks for LIGGGHTS).
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    pub cores: Vec<usize>,
    /// Compression steps of the dense-bed case (dt 5e-6 s).
    #[arg(long, default_value_t = 6000)]
    pub steps: u64,
    /// Skip LIGGGHTS (Rust only).
    #[arg(long)]
    pub no_liggghts: bool,
    /// Directory for the LIGGGHTS runs and bench.json (default: a temp dir).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Runs of each engine at each core count, alternating Rust and LIGGGHTS; the
    /// ratios use the best run of each (a shared machine only ever slows a run).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    pub repeat: u32,
}

/// Throughputs of the bench runs, (engine, cores, particle-steps/s).
#[derive(Debug, Default)]
struct Rates(Vec<(String, usize, f64)>);

impl Rates {
    /// The best throughput of `engine` on `cores` over the runs.
    fn best(&self, engine: &str, cores: usize) -> Option<f64> {
        let rates = self.0.iter().filter(|r| r.0 == engine && r.1 == cores);
        rates.map(|r| r.2).reduce(f64::max)
    }

    /// Prints the Rust/LIGGGHTS ratio at each core count and the Rust 1 → 2
    /// thread speed-up, from the best run of each.
    fn print(&self, cores: &[usize], repeat: u32) {
        if repeat > 1 {
            println!("best of {repeat} runs each:");
        }
        for &n in cores {
            if let (Some(r), Some(l)) = (self.best("rust", n), self.best("liggghts", n)) {
                println!("  ratio rust/liggghts at {n} cores: {:.2}", r / l);
            }
        }
        if let (Some(one), Some(two)) = (self.best("rust", 1), self.best("rust", 2)) {
            println!("  rust speed-up 1 → 2 threads: {:.2}", two / one);
        }
    }
}

fn mkdir(p: &Path) -> Result<()> {
    std::fs::create_dir_all(p).map_err(|e| Error::Output {
        path: p.to_path_buf(),
        message: e.to_string(),
    })
}

fn json_text(v: &serde_json::Value) -> String {
    serde_json::to_string_pretty(v).unwrap_or_default() + "\n"
}

fn summary(values: &[f64]) -> serde_json::Value {
    let (m, sd) = mean_sd(values);
    json!({ "mean": m, "sd": sd, "values": values })
}

/// A VTK series `DIR/vtk/<name>.pvd` when requested.
fn vtk_series(
    on: bool,
    out: &std::path::Path,
    name: &str,
) -> Result<Option<super::vtk::VtkSeries>> {
    Ok(if on {
        Some(super::vtk::VtkSeries::new(&out.join("vtk"), name)?)
    } else {
        None
    })
}

/// Runs the repose test over the seeds; writes `metrics.json`.
pub fn repose(args: &ReposeArgs) -> Result<i32> {
    let mut cfg = config::load_repose(&args.config)?;
    if args.progress {
        cfg.common.solver.progress_every_s = Some(5.0);
    }
    mkdir(&args.out)?;
    let mut runs = Vec::new();
    for seed in 1..=args.seeds.max(1) {
        let mut vtk = vtk_series(args.vtk, &args.out, &format!("repose_seed{seed}"))?;
        let m = repose::run_with(&cfg, seed, args.scale, vtk.as_mut())?;
        eprintln!(
            "repose seed {seed}: angle {:.2}° ± {:.2}° ({} particles, {:.1} s)",
            m.angle_deg, m.angle_sd_deg, m.particles, m.wall_time_s
        );
        runs.push(m);
    }
    let angles: Vec<f64> = runs.iter().map(|m| m.angle_deg).collect();
    let doc = json!({
        "test": "angle_of_repose",
        "config": cfg.common.name,
        "scale": args.scale,
        "angle_deg": summary(&angles),
        "within_seed_sd_deg": runs.iter().map(|m| m.angle_sd_deg).collect::<Vec<_>>(),
        "paper": { "measured_deg": 37.74, "edem_deg": [38.1, 37.66, 37.88], "source": "seed paper, optimisation results" },
        "runs": runs,
    });
    write_file(&args.out.join("metrics.json"), &json_text(&doc))?;
    Ok(0)
}

/// Runs the compression test over the seeds; writes `metrics.json`, a curve CSV per
/// seed and `stress_strain.svg`.
pub fn compression(args: &CompressionArgs) -> Result<i32> {
    let mut cfg = config::load_compression(&args.config)?;
    if let Some(v) = args.rate_m_s {
        if v.is_nan() || v <= 0.0 {
            return Err(Error::Invalid(format!("--rate-m-s {v} is not positive")));
        }
        cfg.rate_m_s = v;
    }
    if args.progress {
        cfg.common.solver.progress_every_s = Some(5.0);
    }
    mkdir(&args.out)?;
    let mut runs = Vec::new();
    let mut series = Vec::new();
    for seed in 1..=args.seeds.max(1) {
        let mut vtk = vtk_series(args.vtk, &args.out, &format!("compression_seed{seed}"))?;
        let r = compression::run_with(&cfg, seed, args.scale, vtk.as_mut())?;
        eprintln!(
            "compression seed {seed}: strain {:.4} (h0 {:.4} m, h1 {:.4} m, {} particles, {:.1} s)",
            r.axial_strain, r.h0_m, r.h1_m, r.particles, r.wall_time_s
        );
        write_file(
            &args.out.join(format!("curve_seed{seed}.csv")),
            &compression::curve_csv(&r.curve),
        )?;
        series.push(Series {
            label: format!("seed {seed}"),
            points: r
                .curve
                .iter()
                .filter(|p| p.strain.is_finite())
                .map(|p| (100.0 * p.strain, p.stress_pa / 1e3))
                .collect(),
        });
        runs.push(r);
    }
    write_file(
        &args.out.join("stress_strain.svg"),
        &line_plot(
            &format!("{}: axial stress vs strain", cfg.common.name),
            "axial strain [%]",
            "axial stress [kPa]",
            &series,
        ),
    )?;
    let strains: Vec<f64> = runs.iter().map(|r| r.axial_strain).collect();
    let doc = json!({
        "test": "sealed_uniaxial_compression",
        "config": cfg.common.name,
        "scale": args.scale,
        "rate_m_s": cfg.rate_m_s,
        "axial_strain": summary(&strains),
        "h0_m": summary(&runs.iter().map(|r| r.h0_m).collect::<Vec<_>>()),
        "h1_m": summary(&runs.iter().map(|r| r.h1_m).collect::<Vec<_>>()),
        "solid_fraction_h0": summary(&runs.iter().map(|r| r.solid_fraction_h0).collect::<Vec<_>>()),
        "peak_strain": summary(&runs.iter().map(|r| r.peak_strain).collect::<Vec<_>>()),
        "recovered_strain": summary(&runs.iter().map(|r| r.recovered_strain()).collect::<Vec<_>>()),
        "strain_at_stress": strain_at_stresses(&cfg, &runs),
        "paper": { "measured": 0.2812, "edem": [0.2784, 0.2839, 0.2804], "source": "seed paper, Eq. 1 and optimisation results" },
        "runs": runs,
    });
    write_file(&args.out.join("metrics.json"), &json_text(&doc))?;
    Ok(0)
}

/// Loading-branch strain at fixed fractions of the target stress, over the runs
/// (`compression::strain_at_stress`), keyed by the stress in kPa. The target
/// stress does not depend on the scale (the target force goes with s²).
fn strain_at_stresses(
    cfg: &config::CompressionConfig,
    runs: &[compression::CompressionResult],
) -> serde_json::Value {
    let r = 0.5 * cfg.inner_diameter_m;
    let target_pa = cfg.target_force_n / (std::f64::consts::PI * r * r);
    let mut out = serde_json::Map::new();
    for f in compression::STRESS_FRACTIONS {
        let stress = f * target_pa;
        let v: Vec<f64> = runs
            .iter()
            .map(|run| compression::strain_at_stress(&run.curve, stress))
            .collect();
        out.insert(format!("{:.1}_kpa", stress / 1e3), summary(&v));
    }
    out.into()
}

/// Runs a benchmark and prints particle-steps/s (and ratios).
pub fn bench(args: &BenchArgs) -> Result<i32> {
    match &args.case {
        BenchCase::Settle(a) => bench_settle(a),
        BenchCase::Compression(a) => bench_compression(a),
        BenchCase::Tillage(a) => crate::tillage::bench::bench(a),
    }
}

fn bench_settle(a: &BenchSettleArgs) -> Result<i32> {
    // The LIGGGHTS twin: its `tangential history` keeps the total displacement (B8).
    let c = settle::SettleCase {
        steps: a.steps,
        spring: crate::contact::TangentialSpring::TotalDisplacement,
        ..Default::default()
    };
    let dir = match &a.out {
        Some(d) => d.clone(),
        None => std::env::temp_dir().join(format!("xcheck-bench-settle-{}", std::process::id())),
    };
    let mut rows = Vec::new();
    println!(
        "settle: {} spheres, {} steps, dt {:e} s",
        c.n_side.pow(3),
        c.steps,
        c.time_step_s
    );
    println!(
        "{:<9} {:>5} {:>10} {:>16} {:>10} {:>8}",
        "engine", "cores", "loop [s]", "particle-steps/s", "z_cm [m]", "coord"
    );
    let print = |r: &settle::BenchRun| {
        println!(
            "{:<9} {:>5} {:>10.3} {:>16.4e} {:>10.5} {:>8.3}",
            r.engine, r.cores, r.loop_s, r.particle_steps_per_s, r.z_cm_m, r.coordination
        );
        if let Some(st) = r.stages_s {
            println!("  {}", crate::bulk::StageTimers::line(&st));
        }
    };
    for &n in &a.cores {
        for _ in 0..a.repeat {
            let r = settle::run_native(&c, n, a.progress)?;
            print(&r);
            rows.push(r);
            if !a.no_liggghts {
                let l = settle::run_liggghts(&c, n, &dir.join(format!("liggghts_np{n}")))?;
                print(&l);
                rows.push(l);
            }
        }
    }
    let rates = rows
        .iter()
        .map(|r| (r.engine.clone(), r.cores, r.particle_steps_per_s));
    Rates(rates.collect()).print(&a.cores, a.repeat);
    mkdir(&dir)?;
    write_file(
        &dir.join("bench.json"),
        &json_text(&json!({ "case": c, "runs": rows })),
    )?;
    Ok(0)
}

fn bench_compression(a: &BenchCompressionArgs) -> Result<i32> {
    let c = dense_compression::DenseCompressionCase {
        steps: a.steps,
        ..Default::default()
    };
    let dir = match &a.out {
        Some(d) => d.clone(),
        None => {
            std::env::temp_dir().join(format!("xcheck-bench-compression-{}", std::process::id()))
        }
    };
    let bed = dense_compression::settled_bed(&c)?;
    println!(
        "dense compression: {} spheres, EEPA (liggghts variant / LIGGGHTS edinburgh), lid {} m/s, {} steps, dt {:e} s",
        bed.len(),
        c.lid_speed_m_s,
        c.steps,
        c.time_step_s
    );
    println!(
        "{:<9} {:>5} {:>10} {:>16} {:>10} {:>8} {:>10}",
        "engine", "cores", "loop [s]", "particle-steps/s", "z_cm [m]", "coord", "lid F [N]"
    );
    let mut rows = Vec::new();
    let mut rates = Rates::default();
    let mut record = |r: settle::BenchRun, f: f64| {
        println!(
            "{:<9} {:>5} {:>10.3} {:>16.4e} {:>10.5} {:>8.3} {:>10.4}",
            r.engine, r.cores, r.loop_s, r.particle_steps_per_s, r.z_cm_m, r.coordination, f
        );
        if let Some(st) = r.stages_s {
            println!("  {}", crate::bulk::StageTimers::line(&st));
        }
        rates
            .0
            .push((r.engine.clone(), r.cores, r.particle_steps_per_s));
        rows.push(json!({ "run": r, "lid_force_n": f }));
    };
    for &n in &a.cores {
        for _ in 0..a.repeat {
            let (r, f) = dense_compression::run_native(&c, &bed, n)?;
            record(r, f);
            if !a.no_liggghts {
                let dir = dir.join(format!("liggghts_np{n}"));
                let (l, fl) = dense_compression::run_liggghts(&c, &bed, n, &dir)?;
                record(l, fl);
            }
        }
    }
    rates.print(&a.cores, a.repeat);
    mkdir(&dir)?;
    write_file(
        &dir.join("bench.json"),
        &json_text(&json!({ "case": c, "runs": rows })),
    )?;
    if let Some(path) = &a.config {
        let cfg = config::load_compression(path)?;
        for &n in &a.cores {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| Error::Invalid(e.to_string()))?;
            let r = pool.install(|| compression::run(&cfg, 1, a.scale))?;
            println!(
                "paper protocol scale {} threads {n}: {} particles, {} steps, {:.2} s, {:.4e} particle-steps/s",
                a.scale,
                r.particles,
                r.steps,
                r.wall_time_s,
                r.particles as f64 * r.steps as f64 / r.wall_time_s
            );
        }
    }
    Ok(0)
}
