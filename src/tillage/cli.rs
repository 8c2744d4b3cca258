//! `xcheck bulk tillage CONFIG.toml --speeds 12,13,14 --out DIR [--scale S]
//! [--seeds N] [--vtk]`: prepares (or reuses) one settled bed per seed, runs a pass
//! per speed over a copy of it, and writes `metrics.json`, CSV and SVG plots.

use std::path::{Path, PathBuf};

use serde_json::json;

use super::config::{self, TillageConfig};
use super::run::{self, Bed, PassResult};
use crate::error::{Error, Result};
use crate::io::write_atomic;
use crate::protocol::mean_sd;
use crate::protocol::plot::{Series, line_plot};

/// The paper's field ditch widths at 12/13/14 km/h [mm] (seed paper, "Validation test").
pub const PAPER_FIELD_MM: [(f64, f64); 3] = [(12.0, 164.0), (13.0, 182.0), (14.0, 201.0)];
/// The paper's EDEM ditch widths at 12/13/14 km/h [mm].
pub const PAPER_EDEM_MM: [(f64, f64); 3] = [(12.0, 169.0), (13.0, 184.5), (14.0, 198.0)];

/// Arguments of `xcheck bulk tillage`.
#[derive(Debug, Clone, clap::Args)]
pub struct TillageArgs {
    /// Tillage configuration (TOML, e.g. fixtures/tillage/soil_bin.toml).
    pub config: PathBuf,
    /// Tool speeds [km/h] (default: the configuration's, the paper's 12,13,14).
    #[arg(long, value_delimiter = ',')]
    pub speeds: Option<Vec<f64>>,
    /// Output directory (metrics.json, CSV, SVG, beds, VTK).
    #[arg(long)]
    pub out: PathBuf,
    /// Geometry scale in (0, 1] of the bin and the tool; 1 = the configured bin.
    #[arg(long, default_value_t = 1.0)]
    pub scale: f64,
    /// Number of seeds (1, 2, …, N): one bed per seed.
    #[arg(long, default_value_t = 1)]
    pub seeds: u64,
    /// Coarse-graining factor (overrides the configuration's).
    #[arg(long)]
    pub coarse_graining: Option<f64>,
    /// Write a VTK (.vtp + .pvd) series per pass.
    #[arg(long)]
    pub vtk: bool,
    /// Print progress on stderr.
    #[arg(long)]
    pub progress: bool,
    /// Also write the LIGGGHTS decks of the same test (`liggghts/`, default and full bin).
    #[arg(long)]
    pub liggghts_deck: bool,
    /// Also run the default-bin LIGGGHTS deck of seed 1 for every speed on this many
    /// MPI ranks and add its measurements to metrics.json (`liggghts` section).
    #[arg(long)]
    pub liggghts: Option<usize>,
    /// Skip the native passes (bed, decks and LIGGGHTS only).
    #[arg(long)]
    pub no_native: bool,
}

fn write(path: &Path, text: &str) -> Result<()> {
    write_atomic(path, text.as_bytes())
}

/// Loads a bed from `path` when its key matches, else prepares and saves it.
pub fn bed_for(cfg: &TillageConfig, scale: f64, seed: u64, path: &Path) -> Result<Bed> {
    let key = run::bed_key(cfg, scale, seed);
    if let Ok(text) = std::fs::read_to_string(path)
        && let Ok(bed) = serde_json::from_str::<Bed>(&text)
        && bed.key == key
    {
        return Ok(bed);
    }
    let bed = run::prepare_bed(cfg, scale, seed)?;
    let text = serde_json::to_string(&bed)
        .map_err(|e| Error::Invalid(format!("{}: {e}", path.display())))?;
    write(path, &text)?;
    Ok(bed)
}

/// Samples as CSV: time, tip x, forces, then dx, dy, dz of every tracer region.
pub fn samples_csv(r: &PassResult) -> String {
    let n = r.metrics.tracers.len();
    let mut s = String::from("time_s,tip_x_m,draught_n,vertical_n,lateral_n");
    for i in 0..n {
        s += &format!(",r{i}_dx_m,r{i}_dy_m,r{i}_dz_m");
    }
    s.push('\n');
    for p in &r.metrics.samples {
        s += &format!(
            "{:e},{:e},{:e},{:e},{:e}",
            p.time_s, p.tip_x_m, p.draught_n, p.vertical_n, p.lateral_n
        );
        for d in &p.tracers {
            s += &format!(",{:e},{:e},{:e}", d[0], d[1], d[2]);
        }
        s.push('\n');
    }
    s
}

/// Profiles before and after at every cross-section as CSV.
pub fn profiles_csv(r: &PassResult) -> String {
    let mut s = String::from("section,x_m,y_m,z_before_m,z_after_m\n");
    for (k, sec) in r.metrics.sections.iter().enumerate() {
        for ((y, zb), za) in sec
            .before
            .y_m
            .iter()
            .zip(&sec.before.z_m)
            .zip(&sec.after.z_m)
        {
            s += &format!("{k},{:e},{:e},{:e},{:e}\n", sec.x_m, y, zb, za);
        }
    }
    s
}

/// Runs the test (see the module docs); returns the exit code.
pub fn tillage(args: &TillageArgs) -> Result<i32> {
    let mut cfg = config::load(&args.config)?;
    if let Some(k) = args.coarse_graining {
        cfg.coarse_graining = k;
    }
    if args.progress {
        cfg.common.solver.progress_every_s = Some(10.0);
    }
    let speeds = args
        .speeds
        .clone()
        .unwrap_or_else(|| cfg.speeds_kmh.clone());
    if speeds.is_empty() || speeds.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
        return Err(Error::Invalid(format!(
            "--speeds {speeds:?}: need positive km/h values"
        )));
    }
    let out = &args.out;
    std::fs::create_dir_all(out).map_err(|e| Error::Output {
        path: out.clone(),
        message: e.to_string(),
    })?;
    let clock = std::time::Instant::now();
    let mut beds = Vec::new();
    let mut runs: Vec<PassResult> = Vec::new();
    for seed in 1..=args.seeds.max(1) {
        let bed = bed_for(
            &cfg,
            args.scale,
            seed,
            &out.join(format!("bed_seed{seed}.json")),
        )?;
        eprintln!(
            "tillage bed seed {seed}: {} particles, surface {:.4} m, bulk density {:.0} kg/m³ ({:.1} s)",
            bed.system.particles.len(),
            bed.surface_z_m,
            bed.bulk_density_kg_m3,
            bed.wall_time_s
        );
        if let Some(c) = &bed.compaction {
            for (k, st) in c.strokes.iter().enumerate() {
                eprintln!(
                    "  platen stroke {}: stop {:.1} kg/m³ at {:.4} m (peak {:.0} Pa), {:.1} kg/m³ after re-settling",
                    k + 1,
                    st.stop_density_kg_m3,
                    st.platen_z_m,
                    st.peak_stress_pa,
                    st.density_after_kg_m3
                );
            }
        }
        for &v in speeds.iter().filter(|_| !args.no_native) {
            let mut vtk = if args.vtk {
                Some(crate::bulk::vtk::VtkSeries::new(
                    &out.join("vtk"),
                    &format!("tillage_seed{seed}_{v}kmh"),
                )?)
            } else {
                None
            };
            let r = run::run_pass(&cfg, &bed, v, vtk.as_mut())?;
            let m = &r.metrics;
            eprintln!(
                "  {v} km/h: ditch {:.1} ± {:.1} mm, draught {:.2} N, vertical {:.2} N, disturbed {:.1} mm ({} steps, {:.1} s)",
                m.ditch_width_mean_m * 1e3,
                m.ditch_width_sd_m * 1e3,
                m.draught_mean_n,
                m.vertical_mean_n,
                m.disturbed_width_m * 1e3,
                m.steps,
                r.wall_time_s
            );
            let stem = format!("seed{seed}_{v}kmh");
            write(&out.join(format!("samples_{stem}.csv")), &samples_csv(&r))?;
            write(&out.join(format!("profiles_{stem}.csv")), &profiles_csv(&r))?;
            write_plots_for_pass(out, &stem, &r)?;
            runs.push(r);
        }
        beds.push(json!({
            "seed": seed,
            "particles": bed.system.particles.len(),
            "surface_z_m": bed.surface_z_m,
            "bulk_density_kg_m3": bed.bulk_density_kg_m3,
            "settle_time_s": bed.settle_time_s,
            "compaction": bed.compaction,
            "steps": bed.system.step,
            "time_step_s": bed.system.setup.time_step_s,
            "wall_time_s": bed.wall_time_s,
            "file": format!("bed_seed{seed}.json"),
        }));
    }
    // Per-speed summary over seeds.
    let scale = args.scale;
    let per_speed: Vec<serde_json::Value> = speeds
        .iter()
        .map(|&v| {
            let rs: Vec<&PassResult> = runs.iter().filter(|r| r.metrics.speed_kmh == v).collect();
            let w: Vec<f64> = rs.iter().map(|r| r.metrics.ditch_width_mean_m).collect();
            let d: Vec<f64> = rs.iter().map(|r| r.metrics.draught_mean_n).collect();
            let z: Vec<f64> = rs.iter().map(|r| r.metrics.vertical_mean_n).collect();
            let dw: Vec<f64> = rs.iter().map(|r| r.metrics.disturbed_width_m).collect();
            let (wm, wsd) = mean_sd(&w);
            json!({
                "speed_kmh": v,
                "speed_m_s": crate::units::kmh_to_m_s(v),
                "ditch_width_m": { "mean": wm, "sd": wsd, "values": w },
                "ditch_width_full_scale_equivalent_m": wm / scale,
                "draught_n": { "mean": mean_sd(&d).0, "sd": mean_sd(&d).1, "values": d },
                "vertical_force_n": { "mean": mean_sd(&z).0, "values": z },
                "disturbed_width_m": { "mean": mean_sd(&dw).0, "values": dw },
                "steady_draught": rs.iter().all(|r| r.metrics.steady_draught),
                "steady_ditch": rs.iter().all(|r| r.metrics.steady_ditch),
            })
        })
        .collect();
    let total_steps: u64 = runs.iter().map(|r| r.metrics.steps).sum();
    let pass_wall: f64 = runs.iter().map(|r| r.wall_time_s).sum();
    let particle_steps: f64 = runs
        .iter()
        .map(|r| r.metrics.steps as f64 * r.metrics.particles_before as f64)
        .sum();
    let mut lig = Vec::new();
    if let Some(ranks) = args.liggghts {
        let bed = bed_for(&cfg, args.scale, 1, &out.join("bed_seed1.json"))?;
        for &v in &speeds {
            let info = super::liggghts::write_deck(
                &cfg,
                &bed,
                v,
                super::liggghts::Bin::Default,
                ranks.max(1),
                &out.join(format!("liggghts/run_{v}kmh")),
            )?;
            let wall = super::liggghts::run_deck(&info, 24 * 3600)?;
            let m = super::liggghts::read_back(&cfg, &bed, &info, v, wall)?;
            eprintln!(
                "  LIGGGHTS {v} km/h: ditch {:.1} mm, draught {:.2} N, vertical {:.2} N ({:.1} s, {:.2e} particle-steps/s on {ranks} ranks)",
                m.ditch_width_mean_m * 1e3,
                m.draught_mean_n,
                m.vertical_mean_n,
                wall,
                m.particle_steps_per_s
            );
            lig.push(m);
        }
    }
    let doc = json!({
        "test": "tillage_soil_bin",
        "liggghts": lig,
        "config": cfg.name,
        "soil": cfg.common.name,
        "scale": scale,
        "coarse_graining": cfg.coarse_graining,
        "speeds_kmh": speeds,
        "steady_state_criterion": "draught running mean over the second half of the measured section within 10 % of its final value; first-half and second-half ditch-width means differ by at most the sum of their sds",
        "per_speed": per_speed,
        "paper": {
            "field_ditch_width_mm": PAPER_FIELD_MM,
            "edem_ditch_width_mm": PAPER_EDEM_MM,
            "source": "seed paper, Validation test (4000 x 300 x 200 mm bin, tool depth 60 mm)",
        },
        "beds": beds,
        "performance": {
            "pass_steps": total_steps,
            "pass_wall_time_s": pass_wall,
            "particle_steps_per_s": particle_steps / pass_wall.max(1e-9),
            "total_wall_time_s": clock.elapsed().as_secs_f64(),
            "threads": rayon::current_num_threads(),
        },
        "runs": runs.iter().map(|r| json!({
            "metrics": strip_samples(&r.metrics),
            "wall_time_s": r.wall_time_s,
            "particle_steps_per_s": r.particle_steps_per_s,
        })).collect::<Vec<_>>(),
    });
    write(
        &out.join("metrics.json"),
        &(serde_json::to_string_pretty(&doc).unwrap_or_default() + "\n"),
    )?;
    write_summary_plots(out, scale, &speeds, &runs)?;
    if args.liggghts_deck {
        super::liggghts::liggghts_deck(&cfg, scale, &out.join("liggghts"))?;
    }
    Ok(0)
}

fn strip_samples(m: &run::PassMetrics) -> serde_json::Value {
    let mut v = serde_json::to_value(m).unwrap_or_default();
    if let Some(o) = v.as_object_mut() {
        o.remove("samples");
        if let Some(serde_json::Value::Array(secs)) = o.get_mut("sections") {
            for s in secs {
                if let Some(so) = s.as_object_mut() {
                    so.remove("before");
                    so.remove("after");
                }
            }
        }
    }
    v
}

fn write_plots_for_pass(out: &Path, stem: &str, r: &PassResult) -> Result<()> {
    let m = &r.metrics;
    let t = |f: fn(&run::Sample) -> f64| -> Vec<(f64, f64)> {
        m.samples.iter().map(|p| (p.time_s, f(p))).collect()
    };
    write(
        &out.join(format!("forces_{stem}.svg")),
        &line_plot(
            &format!("Tool forces, {} km/h", m.speed_kmh),
            "time [s]",
            "force [N]",
            &[
                Series {
                    label: "draught".into(),
                    points: t(|p| p.draught_n),
                },
                Series {
                    label: "vertical".into(),
                    points: t(|p| p.vertical_n),
                },
            ],
        ),
    )?;
    let mut tracers = Vec::new();
    for (i, tr) in m.tracers.iter().enumerate() {
        for (k, axis) in ["X", "Y", "Z"].iter().enumerate() {
            tracers.push(Series {
                label: format!("region {i} {axis}"),
                points: m
                    .samples
                    .iter()
                    .map(|p| (p.time_s, p.tracers[i][k] * 1e3))
                    .collect(),
            });
        }
        let _ = tr;
    }
    write(
        &out.join(format!("tracers_{stem}.svg")),
        &line_plot(
            &format!("Tracer displacement (Fig. 13), {} km/h", m.speed_kmh),
            "time [s]",
            "mean displacement [mm]",
            &tracers,
        ),
    )?;
    let mut prof = Vec::new();
    for (k, s) in m.sections.iter().enumerate() {
        prof.push(Series {
            label: format!("x = {:.0} mm after", s.x_m * 1e3),
            points: s
                .after
                .y_m
                .iter()
                .zip(&s.after.z_m)
                .map(|(y, z)| (y * 1e3, z * 1e3))
                .collect(),
        });
        if k == 0 {
            prof.push(Series {
                label: "before".into(),
                points: s
                    .before
                    .y_m
                    .iter()
                    .zip(&s.before.z_m)
                    .map(|(y, z)| (y * 1e3, z * 1e3))
                    .collect(),
            });
        }
    }
    write(
        &out.join(format!("profiles_{stem}.svg")),
        &line_plot(
            &format!("Surface profiles, {} km/h", m.speed_kmh),
            "y [mm]",
            "surface z [mm]",
            &prof,
        ),
    )
}

fn write_summary_plots(out: &Path, scale: f64, speeds: &[f64], runs: &[PassResult]) -> Result<()> {
    let per = |f: fn(&PassResult) -> f64| -> Vec<(f64, f64)> {
        speeds
            .iter()
            .map(|&v| {
                let x: Vec<f64> = runs
                    .iter()
                    .filter(|r| r.metrics.speed_kmh == v)
                    .map(f)
                    .collect();
                (v, mean_sd(&x).0)
            })
            .collect()
    };
    let paper = |p: &[(f64, f64); 3]| p.iter().map(|(v, w)| (*v, *w)).collect::<Vec<_>>();
    write(
        &out.join("ditch_width_vs_speed.svg"),
        &line_plot(
            "Ditch width against speed",
            "speed [km/h]",
            "ditch width [mm]",
            &[
                Series {
                    label: format!("native (÷ scale {scale})"),
                    points: per(|r| r.metrics.ditch_width_mean_m * 1e3)
                        .into_iter()
                        .map(|(v, w)| (v, w / scale))
                        .collect(),
                },
                Series {
                    label: "paper field".into(),
                    points: paper(&PAPER_FIELD_MM),
                },
                Series {
                    label: "paper EDEM".into(),
                    points: paper(&PAPER_EDEM_MM),
                },
            ],
        ),
    )?;
    let mut csv = String::from(
        "seed,speed_kmh,ditch_width_mean_m,ditch_width_sd_m,draught_mean_n,draught_sd_n,vertical_mean_n,disturbed_width_m,steady_draught,steady_ditch,steps,wall_time_s\n",
    );
    for r in runs {
        let m = &r.metrics;
        csv += &format!(
            "{},{},{:e},{:e},{:e},{:e},{:e},{:e},{},{},{},{:.3}\n",
            m.seed,
            m.speed_kmh,
            m.ditch_width_mean_m,
            m.ditch_width_sd_m,
            m.draught_mean_n,
            m.draught_sd_n,
            m.vertical_mean_n,
            m.disturbed_width_m,
            m.steady_draught,
            m.steady_ditch,
            m.steps,
            r.wall_time_s
        );
    }
    write(&out.join("summary.csv"), &csv)?;
    let draught: Vec<Series> = runs
        .iter()
        .map(|r| Series {
            label: format!("{} km/h seed {}", r.metrics.speed_kmh, r.metrics.seed),
            points: r
                .metrics
                .samples
                .iter()
                .map(|p| (p.time_s, p.draught_n))
                .collect(),
        })
        .collect();
    write(
        &out.join("draught_vs_time.svg"),
        &line_plot("Draught against time", "time [s]", "draught [N]", &draught),
    )?;
    let mut tr = Vec::new();
    for r in runs {
        for (k, axis) in ["X", "Y", "Z"].iter().enumerate() {
            tr.push(Series {
                label: format!("{} km/h {axis}", r.metrics.speed_kmh),
                points: r
                    .metrics
                    .tracers
                    .iter()
                    .map(|t| (t.x_m * 1e3, t.displacement_m[k] * 1e3))
                    .collect(),
            });
        }
    }
    write(
        &out.join("tracer_displacements.svg"),
        &line_plot(
            "Tracer regions: mean displacement after the pass",
            "region centre x [mm]",
            "displacement [mm]",
            &tr,
        ),
    )
}
