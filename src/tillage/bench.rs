//! `xcheck bench tillage`: particle-steps per second of the native solver and of
//! LIGGGHTS 3.8.0 on the same tillage deck, in one invocation. Both start from the
//! same prepared bed (LIGGGHTS reads it as `read_data`, as the tillage deck does),
//! place the tool the same way and advance it at the same speed for the same number
//! of steps at the same time step (the deck's, `liggghts::deck_time_step`). Timed: the native step loop after one priming step
//! (the first neighbour build), and LIGGGHTS's "Loop time" of its single `run`
//! (which excludes `read_data` and its set-up). Native threads = rayon pool size;
//! LIGGGHTS ranks = `mpirun -np`, with the deck's processor grid (`processors N 1 1`).

use std::path::{Path, PathBuf};
use std::time::Instant;

use glam::DVec3;
use serde::Serialize;

use super::cli::bed_for;
use super::coarse::coarse_grain;
use super::config::{self, TillageConfig};
use super::liggghts::{Bin, DeckOptions, deck_time_step, run_deck, write_deck_with};
use super::run::{Bed, tool_start};
use crate::bulk::{Motion, Solver, Wall};
use crate::error::{Error, Result};
use crate::io::write_atomic;

/// `xcheck bench tillage [CONFIG.toml] [--steps N] [--scale S] [--speed V] [--cores 1,2] [--rounds R] [--no-liggghts] [--out DIR]`.
#[derive(Debug, Clone, clap::Args)]
pub struct BenchTillageArgs {
    /// Tillage configuration (default: fixtures/tillage/soil_bin.toml).
    pub config: Option<PathBuf>,
    /// Tool-pass steps timed in each run.
    #[arg(long, default_value_t = 3000)]
    pub steps: u64,
    /// Geometry scale of the bin and tool.
    #[arg(long, default_value_t = 1.0)]
    pub scale: f64,
    /// Tool speed [km/h].
    #[arg(long, default_value_t = 12.0)]
    pub speed: f64,
    /// Core counts (threads for the native solver, MPI ranks for LIGGGHTS).
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    pub cores: Vec<usize>,
    /// Rounds: every round runs native and LIGGGHTS at each core count, interleaved.
    #[arg(long, default_value_t = 1)]
    pub rounds: usize,
    /// Skip LIGGGHTS (native only).
    #[arg(long)]
    pub no_liggghts: bool,
    /// Directory for the bed (`bed_seed1.json`, reused when its key matches), the
    /// LIGGGHTS runs and bench.json (default: a temp dir).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// One timed run.
#[derive(Debug, Clone, Serialize)]
pub struct BenchRun {
    /// `rust` or `liggghts`.
    pub engine: String,
    /// Threads or MPI ranks.
    pub cores: usize,
    /// Round (1-based).
    pub round: usize,
    /// Particles.
    pub particles: usize,
    /// Timed steps.
    pub steps: u64,
    /// Time step [s].
    pub time_step_s: f64,
    /// Wall time of the timed steps [s].
    pub loop_s: f64,
    /// particles × steps / loop time.
    pub particle_steps_per_s: f64,
    /// Mean draught −F_x on the tool over the run's force samples [N] (a check that
    /// both codes ran the same pass).
    pub draught_mean_n: f64,
    /// Mean vertical force F_z on the tool over the samples [N].
    pub vertical_mean_n: f64,
    /// 1-minute load average of the machine at the start and at the end of the run
    /// (`/proc/loadavg`; other processes share the cores), NaN when unreadable.
    pub load_average: (f64, f64),
    /// Native stage wall times [s] (integrate, walls, neighbour, pair forces, wall
    /// forces, gather), the priming step included; none for LIGGGHTS.
    pub stages_s: Option<[f64; 7]>,
}

/// Times `steps` steps of the pass at `speed_kmh` over `bed` on `threads` rayon
/// threads at `time_step_s`.
pub fn run_native(
    cfg: &TillageConfig,
    bed: &Bed,
    speed_kmh: f64,
    steps: u64,
    threads: usize,
    time_step_s: f64,
) -> Result<BenchRun> {
    let c = coarse_grain(&cfg.common, cfg.coarse_graining)?;
    let v = crate::units::kmh_to_m_s(speed_kmh);
    let tool = tool_start(cfg, bed)?;
    let mut sys = bed.system.clone();
    sys.setup.time_step_s = time_step_s;
    let n = sys.particles.len();
    let t = sys.add_wall(
        Wall::mesh("tool", tool.placed, c.wall_material)
            .with_motion(Motion::Velocity(DVec3::X * v)),
    );
    let record = ((cfg.record_every_s / time_step_s).round() as u64).max(1);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::Invalid(format!("rayon pool of {threads} threads: {e}")))?;
    let err = |e| Error::Invalid(format!("{}: bench step: {e}", cfg.name));
    pool.install(|| {
        let mut s = Solver::new(sys);
        s.step().map_err(err)?;
        let (mut fx, mut fz, mut k) = (0.0, 0.0, 0u64);
        let clock = Instant::now();
        for i in 1..=steps {
            s.step().map_err(err)?;
            if i.is_multiple_of(record) {
                let f = s.system.walls[t].force;
                fx -= f.x;
                fz += f.z;
                k += 1;
            }
        }
        let loop_s = clock.elapsed().as_secs_f64();
        let tm = &s.timers;
        let stages_s = Some(tm.seconds());
        Ok(BenchRun {
            engine: "rust".into(),
            cores: threads,
            round: 0,
            particles: n,
            steps,
            time_step_s,
            loop_s,
            particle_steps_per_s: n as f64 * steps as f64 / loop_s.max(1e-9),
            draught_mean_n: fx / k.max(1) as f64,
            vertical_mean_n: fz / k.max(1) as f64,
            stages_s,
            load_average: (f64::NAN, f64::NAN),
        })
    })
}

/// "Loop time of X on P procs for N steps with A atoms" → (X [s], P, N, A).
pub fn parse_loop_time(log: &str) -> Option<(f64, usize, u64, usize)> {
    let l = log.lines().rfind(|l| l.starts_with("Loop time of"))?;
    let w: Vec<&str> = l.split_whitespace().collect();
    // Loop time of X on P procs for N steps with A atoms
    Some((
        w.get(3)?.parse().ok()?,
        w.get(5)?.parse().ok()?,
        w.get(8)?.parse().ok()?,
        w.get(11)?.parse().ok()?,
    ))
}

/// Mean (−F_x, F_z) of the `tool_force.txt` rows (time fx fy fz) [N].
fn mean_tool_force(text: &str) -> (f64, f64) {
    let rows: Vec<Vec<f64>> = text
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| {
            l.split_whitespace()
                .filter_map(|s| s.parse().ok())
                .collect()
        })
        .filter(|v: &Vec<f64>| v.len() == 4)
        .collect();
    let k = rows.len().max(1) as f64;
    (
        -rows.iter().map(|r| r[1]).sum::<f64>() / k,
        rows.iter().map(|r| r[3]).sum::<f64>() / k,
    )
}

/// Writes the benchmark deck (the tillage deck with `steps` travel steps only) in
/// `dir` and times it on `ranks` MPI ranks.
pub fn run_liggghts(
    cfg: &TillageConfig,
    bed: &Bed,
    speed_kmh: f64,
    steps: u64,
    ranks: usize,
    time_step_s: f64,
    dir: &Path,
) -> Result<BenchRun> {
    let opts = DeckOptions {
        time_step_s: Some(time_step_s),
        bench_steps: Some(steps),
        tangential_damping: false,
    };
    let info = write_deck_with(cfg, bed, speed_kmh, Bin::Default, ranks, dir, opts)?;
    run_deck(&info, 24 * 3600)?;
    let log_path = dir.join("log.tillage");
    let log = std::fs::read_to_string(&log_path).unwrap_or_default();
    let (loop_s, procs, n_steps, atoms) = parse_loop_time(&log)
        .ok_or_else(|| Error::Engine(format!("no `Loop time` line in {}", log_path.display())))?;
    if procs != ranks || n_steps != steps || atoms != info.atoms {
        return Err(Error::Engine(format!(
            "{}: Loop time line says {procs} procs, {n_steps} steps, {atoms} atoms; expected {ranks}, {steps}, {}",
            log_path.display(),
            info.atoms
        )));
    }
    let forces = std::fs::read_to_string(dir.join("tool_force.txt")).unwrap_or_default();
    let (d, z) = mean_tool_force(&forces);
    Ok(BenchRun {
        engine: "liggghts".into(),
        cores: ranks,
        round: 0,
        particles: atoms,
        steps,
        time_step_s,
        loop_s,
        particle_steps_per_s: atoms as f64 * steps as f64 / loop_s.max(1e-9),
        draught_mean_n: d,
        vertical_mean_n: z,
        stages_s: None,
        load_average: (f64::NAN, f64::NAN),
    })
}

/// The 1-minute load average (`/proc/loadavg`, first field), NaN when unreadable.
pub fn load_average() -> f64 {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|t| t.split_whitespace().next()?.parse().ok())
        .unwrap_or(f64::NAN)
}

fn row(r: &BenchRun) {
    println!(
        "{:<9} {:>5} {:>5} {:>9} {:>7} {:>10.2} {:>16.4e} {:>11.2} {:>12.2} {:>5.1}→{:<5.1}",
        r.engine,
        r.cores,
        r.round,
        r.particles,
        r.steps,
        r.loop_s,
        r.particle_steps_per_s,
        r.draught_mean_n,
        r.vertical_mean_n,
        r.load_average.0,
        r.load_average.1
    );
    if let Some(st) = r.stages_s {
        println!("  {}", crate::bulk::StageTimers::line(&st));
    }
}

/// Runs the benchmark and prints one row per run, the ratios and the speed-up.
pub fn bench(a: &BenchTillageArgs) -> Result<i32> {
    let path = a.config.clone().unwrap_or_else(|| {
        let local = PathBuf::from("fixtures/tillage/soil_bin.toml");
        if local.is_file() {
            local
        } else {
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fixtures/tillage/soil_bin.toml")
        }
    });
    let cfg = config::load(&path)?;
    if a.steps == 0 || a.rounds == 0 || a.cores.contains(&0) {
        return Err(Error::Invalid(
            "bench tillage: --steps, --rounds and --cores must be positive".into(),
        ));
    }
    if !(a.scale.is_finite() && a.scale > 0.0 && a.scale <= 1.0) {
        return Err(Error::Invalid(format!(
            "bench tillage: --scale {} is not in (0, 1]",
            a.scale
        )));
    }
    let dir = match &a.out {
        Some(d) => d.clone(),
        None => std::env::temp_dir().join(format!("xcheck-bench-tillage-{}", std::process::id())),
    };
    std::fs::create_dir_all(&dir).map_err(|e| Error::Output {
        path: dir.clone(),
        message: e.to_string(),
    })?;
    let bed = bed_for(&cfg, a.scale, 1, &dir.join("bed_seed1.json"))?;
    let native_dt = bed.system.setup.time_step_s;
    let dt = deck_time_step(&cfg, native_dt, false)?;
    println!(
        "tillage: {} at scale {}, {} particles, {} km/h, {} steps at the deck's dt {:e} s (native step {:e} s)",
        path.display(),
        a.scale,
        bed.system.particles.len(),
        a.speed,
        a.steps,
        dt,
        native_dt,
    );
    println!(
        "{:<9} {:>5} {:>5} {:>9} {:>7} {:>10} {:>16} {:>11} {:>12} {:>11}",
        "engine",
        "cores",
        "round",
        "particles",
        "steps",
        "loop [s]",
        "particle-steps/s",
        "draught [N]",
        "vertical [N]",
        "load"
    );
    let mut rows: Vec<BenchRun> = Vec::new();
    for round in 1..=a.rounds {
        for &n in &a.cores {
            let l0 = load_average();
            let mut r = run_native(&cfg, &bed, a.speed, a.steps, n, dt)?;
            r.round = round;
            r.load_average = (l0, load_average());
            row(&r);
            rows.push(r);
            if !a.no_liggghts {
                let l0 = load_average();
                let mut l = run_liggghts(
                    &cfg,
                    &bed,
                    a.speed,
                    a.steps,
                    n,
                    dt,
                    &dir.join(format!("liggghts_np{n}_round{round}")),
                )?;
                l.round = round;
                l.load_average = (l0, load_average());
                row(&l);
                println!(
                    "  ratio rust/liggghts at {n} cores: {:.2}",
                    rows.last().map(|r| r.particle_steps_per_s).unwrap_or(0.0)
                        / l.particle_steps_per_s
                );
                rows.push(l);
            }
        }
    }
    for engine in ["rust", "liggghts"] {
        let mean = |c: usize| {
            let v: Vec<f64> = rows
                .iter()
                .filter(|r| r.engine == engine && r.cores == c)
                .map(|r| r.particle_steps_per_s)
                .collect();
            (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
        };
        if let (Some(one), Some(two)) = (mean(1), mean(2)) {
            println!("  {engine} speed-up 1 → 2 cores: {:.2}", two / one);
        }
    }
    let doc = serde_json::json!({
        "config": path,
        "scale": a.scale,
        "speed_kmh": a.speed,
        "time_step_s": dt,
        "native_time_step_s": native_dt,
        "runs": rows,
    });
    write_atomic(
        &dir.join("bench.json"),
        (serde_json::to_string_pretty(&doc).unwrap_or_default() + "\n").as_bytes(),
    )?;
    Ok(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn loop_time_line_is_read() {
        let log = "Loop time of 2 on 1 procs for 10 steps with 5 atoms\nx\nLoop time of 878.264 on 2 procs for 7535 steps with 31812 atoms\n";
        assert_eq!(parse_loop_time(log), Some((878.264, 2, 7535, 31812)));
        assert_eq!(parse_loop_time("no loop"), None);
    }

    #[test]
    fn tool_force_mean_skips_the_header() {
        let t = "# time_s fx_n fy_n fz_n\n0.1 -2 0 1\n0.2 -4 0 3\n";
        assert_eq!(mean_tool_force(t), (3.0, 2.0));
    }
}
