//! `xcheck gap diagnose | bench`: thin clap adapters (wired by the lead into
//! the `xcheck` command line as `Gap(#[command(subcommand)] GapCommand)`).

use std::path::PathBuf;

use clap::{Args, Subcommand};

use super::diagnose::{self, Holdout, Options, Score};
use super::{bench, effects, measured, model, report};
use crate::error::Result;
use crate::protocol::config::Seating;

/// The gap subcommands.
#[derive(Debug, Subcommand)]
pub enum GapCommand {
    /// Diagnose the gap between measured data and a model: writes DIR/diagnosis.json,
    /// DIR/diagnosis.md and plots; prints a one-line verdict. Exit 0 no gap or explained, 1 otherwise.
    Diagnose(DiagnoseArgs),
    /// Twin experiments with withheld effects: confusion matrix and held-out shrink.
    /// Exit 0 when the goal is met (right first ≥ 90 %, no confident wrong answer on a
    /// control, out-of-catalogue cases "unexplained", mean discrepancy shrink ≥ 70 %).
    Bench(BenchArgs),
    /// Records the engine truth of the contact bench: LIGGGHTS 3.8.0 runs of the bench
    /// tests' twins at every peak overlap, into reference/liggghts-3.8.0/gap/ (needs LIGGGHTS);
    /// with --bulk, of the bulk bench's compression cell into reference/liggghts-3.8.0/gap/bulk/.
    RecordEngineTruth(RecordArgs),
}

/// Arguments of `gap record-engine-truth`.
#[derive(Debug, Args)]
pub struct RecordArgs {
    /// Repository root (the record goes to ROOT/reference/liggghts-3.8.0/gap).
    #[arg(long, default_value = ".")]
    pub root: PathBuf,
    /// The bulk bench's truth instead: LIGGGHTS compression runs (control, correction
    /// control, `rolling_friction epsd2` at two μr; ≈ 10 min on one core).
    #[arg(long)]
    pub bulk: bool,
}

/// Arguments of `gap diagnose`.
#[derive(Debug, Args)]
pub struct DiagnoseArgs {
    /// Measured data (CSV, docs/gap.md).
    #[arg(long)]
    pub measured: PathBuf,
    /// Model (TOML: simulator and tests).
    #[arg(long)]
    pub model: PathBuf,
    /// Candidate effects (TOML catalogue); default: every effect of the model's scopes
    /// (contact for pair models, contact and bulk for bulk models).
    #[arg(long)]
    pub effects: Option<PathBuf>,
    /// Hold-out: none | test=A,B | loo=test | loo=<condition> | <condition>=v1,v2 (file units).
    #[arg(long, default_value = "loo=test")]
    pub holdout: String,
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
    /// Threshold τ on the RMS of standardised residuals.
    #[arg(long, default_value_t = super::GAP_THRESHOLD, value_parser = positive)]
    pub threshold: f64,
    /// Nelder–Mead iterations per fit after the grid (0: the grid only; for costly bulk models).
    #[arg(long, default_value_t = Options::default().iterations)]
    pub iterations: usize,
    /// Keep every simulation in DIR and read back those a previous run of the same
    /// binary left there (bulk models; another hold-out costs only its new runs).
    #[arg(long)]
    pub store: Option<PathBuf>,
    /// Key the store to the build ID (the sha256 printed when a store opens)
    /// instead of this executable: only for a build that runs the same simulations.
    #[arg(long, requires = "store", value_name = "ID", value_parser = build_id)]
    pub store_build: Option<String>,
    /// Training gate: select a fitted effect only if its fit lowers the training
    /// −2 ln L by at least χ²_{k,1−α} in every fold (a likelihood-ratio test at
    /// level α, e.g. 0.05; off by default).
    #[arg(long, value_parser = alpha)]
    pub train_alpha: Option<f64>,
    /// With `--iterations 0`: one parabolic step from the grid's best point on each
    /// parameter, kept if it fits the training split better (one more run set per fit).
    #[arg(long)]
    pub refine: bool,
    /// Ranking score: `heldout` (penalised held-out −2 ln L, the default) or
    /// `pooled` (plus the training −2 ln L of the fit: every observation counts).
    #[arg(long, value_parser = score, default_value = "heldout")]
    pub score: Score,
    /// Quantities held out of the fit and the ranking (comma-separated): an
    /// explanation must also leave them without a gap, else the verdict is "no
    /// candidate explains the gap".
    #[arg(long, value_delimiter = ',')]
    pub check_quantities: Vec<String>,
}

/// Arguments of `gap bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Output directory (each case's data set, bench.json, bench.txt).
    #[arg(long)]
    pub out: PathBuf,
    /// Seed of the magnitudes and the noise.
    #[arg(long, default_value_t = 20261212)]
    pub seed: u64,
    /// Magnitudes drawn per catalogue effect (contact bench).
    #[arg(long, default_value_t = 2)]
    pub magnitudes: usize,
    /// The CI-scale bulk bench instead (native bulk solver: rolling_resistance,
    /// wall_friction, bonds, one control; a few minutes in release on 2 cores).
    #[arg(long)]
    pub bulk: bool,
    /// With --bulk: the full bulk bench (every bulk effect that acts on the compression
    /// cell, two magnitudes each, two controls, one effect outside the catalogue; in the 160 mm
    /// cell with the pooled score and --refine: ≈ 2300 runs, 2–4 h on 2 cores; use --store).
    #[arg(long, requires = "bulk")]
    pub full: bool,
    /// With --bulk: the engine-truth cases only (recorded LIGGGHTS runs as truth:
    /// rolling_resistance@liggghts at μr 0.2 and 0.4, control@liggghts; a few minutes).
    #[arg(long, requires = "bulk", conflicts_with = "full")]
    pub engine_truth: bool,
    /// With --bulk: the compression cell's full-size inner diameter [mm] (default: the
    /// fixture's 80, 160 with --full; same fill height and target stress; the bench scale applies).
    #[arg(long, requires = "bulk", conflicts_with = "engine_truth")]
    pub cell_diameter_mm: Option<f64>,
    /// With --bulk: keep every native run in DIR and read back the runs a previous
    /// bench of the same binary left there (the same bench again costs no run).
    #[arg(long, requires = "bulk", conflicts_with = "engine_truth")]
    pub store: Option<PathBuf>,
    /// With --store: key it to the build ID (the sha256 printed when a store opens)
    /// instead of this executable: only for a build that runs the same simulations.
    #[arg(long, requires = "store", value_name = "ID", value_parser = build_id)]
    pub store_build: Option<String>,
    /// With --bulk: the hold-out of every case, as in `gap diagnose --holdout`
    /// (default: the fastest platen rate, `loading_rate_mm_s=…`).
    #[arg(long, requires = "bulk", conflicts_with = "engine_truth")]
    pub holdout: Option<String>,
    /// With --bulk: seeds of the diagnosed model (default: 3).
    #[arg(long, requires = "bulk", conflicts_with = "engine_truth")]
    pub model_seeds: Option<u64>,
    /// With --bulk: the first seed of the diagnosed model (default: 1; with --full:
    /// 1,51); another first seed draws the model's seed error again, which every
    /// case and truth replicate of one draw shares; several (comma-separated) run
    /// the bench against each draw and pool the draws in one report.
    #[arg(
        long,
        requires = "bulk",
        conflicts_with = "engine_truth",
        value_delimiter = ','
    )]
    pub model_first_seed: Option<Vec<u64>>,
    /// With --bulk: seeds of the hidden truth (default: 4).
    #[arg(long, requires = "bulk", conflicts_with = "engine_truth")]
    pub truth_seeds: Option<u64>,
    /// With --bulk: the first seed of the hidden truth (default: 101; with --full:
    /// 101,301,401); several (comma-separated) replicate the bench on new truth
    /// beds with the same magnitudes and pool the replicates in one report.
    #[arg(
        long,
        requires = "bulk",
        conflicts_with = "engine_truth",
        value_delimiter = ','
    )]
    pub truth_first_seed: Option<Vec<u64>>,
    /// With --bulk: `shared` (one bed per seed at every rate; the CI bench's
    /// default), `truth-per-condition` (the hidden truth fills a new bed at every
    /// rate) or `per-condition` (model and truth do; the --full default).
    #[arg(long, requires = "bulk", conflicts_with = "engine_truth")]
    pub beds: Option<String>,
    /// With --bulk: `first` (h0 where the platen force first reaches the seating
    /// force; the CI bench's default) or `sustained` (its last rise before the
    /// target; the --full default).
    #[arg(long, requires = "bulk", conflicts_with = "engine_truth")]
    pub seating: Option<String>,
    /// With --bulk: the diagnosis's training gate, as in `gap diagnose --train-alpha`.
    #[arg(long, requires = "bulk", conflicts_with = "engine_truth", value_parser = alpha)]
    pub train_alpha: Option<f64>,
    /// With --bulk: the gap threshold τ, as in `gap diagnose --threshold`.
    #[arg(long, requires = "bulk", conflicts_with = "engine_truth", value_parser = positive)]
    pub threshold: Option<f64>,
    /// With --bulk: the diagnosis's ranking score, as in `gap diagnose --score` (default:
    /// heldout, pooled with --full).
    #[arg(long, requires = "bulk", conflicts_with = "engine_truth", value_parser = score)]
    pub score: Option<Score>,
    /// With --bulk: one parabolic step for each stage's leading candidate, as in `gap diagnose --refine`
    /// (always on with --full).
    #[arg(long, requires = "bulk", conflicts_with = "engine_truth")]
    pub refine: bool,
    /// With --bulk: run only these cases (comma-separated ids, e.g. `control#1,moisture#2`),
    /// with the same truths as in the whole bench.
    #[arg(
        long,
        requires = "bulk",
        conflicts_with = "engine_truth",
        value_delimiter = ','
    )]
    pub cases: Option<Vec<String>>,
    /// With --bulk: the compression quantities observed at every rate
    /// (comma-separated; default axial_strain,solid_fraction,load_transmission,
    /// with --full also passing_4mm; also peak_strain, recovered_strain).
    #[arg(
        long,
        requires = "bulk",
        conflicts_with = "engine_truth",
        value_delimiter = ','
    )]
    pub quantities: Option<Vec<String>>,
    /// With --bulk: compression quantities observed at every rate but held out of
    /// the fit and the ranking, which an explanation must also predict
    /// (comma-separated, or `none`; default: none, with --full recovered_strain).
    #[arg(
        long,
        requires = "bulk",
        conflicts_with = "engine_truth",
        value_delimiter = ','
    )]
    pub check_quantities: Option<Vec<String>>,
}

/// A finite positive number.
fn positive(s: &str) -> std::result::Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v > 0.0 && v.is_finite() => Ok(v),
        _ => Err(format!("`{s}` is not a positive number")),
    }
}

/// A ranking score by name.
fn score(s: &str) -> std::result::Result<Score, String> {
    Score::parse(s).ok_or_else(|| format!("`{s}` is not a score (heldout or pooled)"))
}

/// A significance level in (0, 1).
fn alpha(s: &str) -> std::result::Result<f64, String> {
    match s.parse::<f64>() {
        Ok(a) if a > 0.0 && a < 1.0 => Ok(a),
        _ => Err(format!("`{s}` is not a significance level in (0, 1)")),
    }
}

/// A build id of `--store-build`: a sha256 in hex.
fn build_id(s: &str) -> std::result::Result<String, String> {
    if super::bulk::is_build_id(s) {
        Ok(s.to_ascii_lowercase())
    } else {
        Err(format!("`{s}` is not a build id (64 hex digits)"))
    }
}

/// Runs a gap subcommand; returns the exit code.
pub fn run(cmd: &GapCommand) -> Result<i32> {
    match cmd {
        GapCommand::Diagnose(a) => {
            let set = measured::load(&a.measured)?;
            let mut m = model::load(&a.model)?;
            if let Some(id) = &a.store_build {
                super::bulk::key_store_to_build(id)?;
            }
            if let Some(dir) = &a.store {
                m.simulator.keep_runs(dir)?;
            }
            let candidates = match &a.effects {
                Some(p) => effects::load_catalogue(p)?,
                None => effects::catalogue_of(&m.simulator.scopes()),
            };
            let holdout = Holdout::parse(&a.holdout)?;
            let opts = Options {
                threshold: a.threshold,
                iterations: a.iterations,
                refine: a.refine,
                train_alpha: a.train_alpha,
                score: a.score,
                check_quantities: a.check_quantities.clone(),
                ..Options::default()
            };
            let d = diagnose::diagnose(&set, m.simulator.as_ref(), &candidates, &holdout, &opts)?;
            // The residuals index the fitted observations (every one where the
            // check quantities alone showed a gap and were fitted too).
            let fitted = super::check::fitted_by(&set, &d, &opts.check_quantities)?;
            let charts = report::charts(&d, &fitted, m.simulator.as_ref())?;
            report::write(&d, &charts, &a.out)?;
            println!("{}", d.verdict_line);
            Ok(match d.verdict {
                diagnose::Verdict::NoGap | diagnose::Verdict::Explained { .. } => 0,
                _ => 1,
            })
        }
        GapCommand::RecordEngineTruth(a) => {
            let dir = if a.bulk {
                super::bench_bulk_engine::record(&a.root)?
            } else {
                super::bench_engine::record(&a.root)?
            };
            println!("recorded {}", dir.display());
            Ok(0)
        }
        GapCommand::Bench(a) => {
            let r = if a.bulk {
                let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
                if a.engine_truth {
                    super::bench_bulk_engine::run(root, a.seed, Some(&a.out))?
                } else {
                    let mut design = if a.full {
                        super::bench_bulk::Design::full()
                    } else {
                        super::bench_bulk::Design::ci()
                    };
                    if let Some(id) = &a.store_build {
                        super::bulk::key_store_to_build(id)?;
                    }
                    if let Some(d) = a.cell_diameter_mm {
                        design.cell_diameter_m = Some(d * 1e-3);
                    }
                    if let Some(h) = &a.holdout {
                        design.holdout = Some(super::diagnose::Holdout::parse(h)?);
                    }
                    design.model_seeds = a.model_seeds.unwrap_or(design.model_seeds);
                    if let Some(m) = &a.model_first_seed {
                        design.model_first_seeds = m.clone();
                    }
                    design.truth_seeds = a.truth_seeds.unwrap_or(design.truth_seeds);
                    if let Some(f) = &a.truth_first_seed {
                        design.truth_first_seeds = f.clone();
                    }
                    if let Some(b) = &a.beds {
                        design.beds = super::bench_bulk::Beds::parse(b)?;
                    }
                    design.train_alpha = a.train_alpha;
                    if let Some(s) = a.score {
                        design.score = s;
                    }
                    if let Some(t) = a.threshold {
                        design.threshold = t;
                    }
                    design.refine |= a.refine;
                    design.cases = a.cases.clone();
                    if let Some(q) = &a.quantities {
                        design.quantities = super::bench_bulk::quantities_named(q, "--quantities")?;
                        // A default check quantity that is now fitted is fitted only.
                        let fitted = design.quantities.clone();
                        design.check_quantities.retain(|c| !fitted.contains(c));
                    }
                    if let Some(q) = &a.check_quantities {
                        design.check_quantities = if q == &["none"] {
                            Vec::new()
                        } else {
                            super::bench_bulk::quantities_named(q, "--check-quantities")?
                        };
                    }
                    if let Some(v) = &a.seating {
                        design.seating = Seating::parse(v).ok_or_else(|| {
                            crate::error::Error::Invalid(format!(
                                "--seating {v}: expected `first` or `sustained`"
                            ))
                        })?;
                    }
                    super::bench_bulk::run_design_with(
                        root,
                        a.seed,
                        Some(&a.out),
                        &design,
                        a.store.as_deref(),
                    )?
                }
            } else {
                bench::run(a.seed, a.magnitudes, Some(&a.out), &Options::default())?
            };
            let text = r.text();
            print!("{text}");
            let json = serde_json::to_string_pretty(&r)
                .map_err(|e| crate::error::Error::Invalid(e.to_string()))?;
            crate::io::write_atomic(&a.out.join("bench.json"), json.as_bytes())?;
            crate::io::write_atomic(&a.out.join("bench.txt"), text.as_bytes())?;
            Ok(if r.goal_met() { 0 } else { 1 })
        }
    }
}
