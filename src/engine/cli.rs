//! Clap adapters for `xcheck deck`, `xcheck run` and `xcheck compare` (the lead
//! wires them into `src/cli/`). Each returns the process exit code.

use std::path::PathBuf;

use clap::{Args, ValueEnum};

use crate::compare::{Check, compare_curves};
use crate::curve::Curve;
use crate::engine::{EngineKind, deck as build_deck, run_case};
use crate::error::Result;

/// Engine selector.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum EngineArg {
    /// LIGGGHTS-PUBLIC 3.8.0.
    Liggghts,
    /// YADE 2023.02a.
    Yade,
}

impl From<EngineArg> for EngineKind {
    fn from(e: EngineArg) -> Self {
        match e {
            EngineArg::Liggghts => EngineKind::Liggghts,
            EngineArg::Yade => EngineKind::Yade,
        }
    }
}

/// `xcheck deck --engine liggghts|yade CASE.toml --out DIR [--seed K --scale S]`
#[derive(Debug, Clone, Args)]
pub struct DeckArgs {
    /// Engine.
    #[arg(long, value_enum)]
    pub engine: EngineArg,
    /// Case file, or a bulk configuration (`[compression]`, `[repose]` or `[settle]` table, fixtures/bulk/).
    pub case: PathBuf,
    /// Output directory (the deck goes to DIR/<case>.<engine>/).
    #[arg(long)]
    pub out: PathBuf,
    /// Bulk configurations: insertion seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Bulk configurations: geometry scale in (0, 1].
    #[arg(long, default_value_t = 1.0)]
    pub scale: f64,
}

/// `xcheck run --engine liggghts|yade CASE.toml --out DIR [--seed K --scale S]`
#[derive(Debug, Clone, Args)]
pub struct RunArgs {
    /// Engine.
    #[arg(long, value_enum)]
    pub engine: EngineArg,
    /// Case file, or a bulk configuration (`[compression]`, `[repose]` or `[settle]` table, fixtures/bulk/).
    pub case: PathBuf,
    /// Output directory: DIR/<case>.<engine>/ (deck, logs) and DIR/<case>.<engine>.csv
    /// (bulk: DIR/<config>.<engine>/metrics.json).
    #[arg(long)]
    pub out: PathBuf,
    /// Bulk configurations: insertion seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Bulk configurations: geometry scale in (0, 1].
    #[arg(long, default_value_t = 1.0)]
    pub scale: f64,
}

/// `xcheck compare-bulk CONFIG.toml --engines rust,liggghts,yade --seeds K --scale S --out DIR`
#[derive(Debug, Clone, Args)]
pub struct CompareBulkArgs {
    /// Bulk configuration (e.g. fixtures/bulk/ci/compression_eepa.toml).
    pub config: PathBuf,
    /// Producers, comma separated: rust, liggghts, yade.
    #[arg(long, value_delimiter = ',', default_value = "rust,liggghts")]
    pub engines: Vec<String>,
    /// Seeds per producer (1..=K; 3 in CI, 10 for a review).
    #[arg(long, default_value_t = 3)]
    pub seeds: u64,
    /// Geometry scale in (0, 1].
    #[arg(long, default_value_t = 1.0)]
    pub scale: f64,
    /// Output directory (report.md, comparison.json, SVG plots, engine runs).
    #[arg(long)]
    pub out: PathBuf,
    /// Also write each engine's runs as a reference record under
    /// DIR/<engine label>/bulk/<config stem>.json (+ manifest.json); used by
    /// scripts/regenerate-bulk-reference.sh.
    #[arg(long)]
    pub record: Option<PathBuf>,
}

/// Runs the seeds on every producer, writes the report; exit 1 when a metric fails.
pub fn compare_bulk(args: &CompareBulkArgs) -> Result<i32> {
    use crate::engine::bulk::Producer;
    let producers = args
        .engines
        .iter()
        .map(|e| {
            Producer::parse(e.trim()).ok_or_else(|| {
                crate::error::Error::Invalid(format!(
                    "--engines: unknown producer `{e}` (allowed: rust, liggghts, yade)"
                ))
            })
        })
        .collect::<Result<Vec<_>>>()?;
    if args.seeds == 0 {
        return Err(crate::error::Error::Invalid("--seeds: must be >= 1".into()));
    }
    let c = crate::compare_bulk::compare_config(
        &args.config,
        &producers,
        args.seeds,
        args.scale,
        &args.out,
    )?;
    crate::compare_bulk::write_report(&c, &args.out)?;
    if let Some(root) = &args.record {
        for (name, runs) in &c.groups {
            if let Some(kind) = EngineKind::parse(name) {
                let cmd =
                    crate::engine::bulk::deck_bulk(kind, &args.config, 1, args.scale)?.command();
                crate::engine::bulk::write_record(
                    root,
                    kind,
                    &args.config,
                    args.scale,
                    &cmd,
                    runs,
                )?;
            }
        }
    }
    for r in &c.rows {
        println!("{}", r.line());
    }
    println!("{}", args.out.join("report.md").display());
    Ok(i32::from(!c.failures().is_empty()))
}

fn bulk_dir(args_out: &std::path::Path, cfg: &std::path::Path, kind: EngineKind) -> PathBuf {
    let stem = cfg
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "bulk".into());
    args_out.join(format!("{stem}.{}", kind.name()))
}

/// `xcheck compare A.csv B.csv`
#[derive(Debug, Clone, Args)]
pub struct CompareArgs {
    /// Reference curve (its branch column labels the per-branch errors).
    pub a: PathBuf,
    /// Curve to check.
    pub b: PathBuf,
    /// Tolerance relative to max |F| of A.
    #[arg(long, default_value_t = 1e-6)]
    pub rel_tol: f64,
}

/// Writes the deck; prints its directory. Exit 0.
pub fn deck(args: &DeckArgs) -> Result<i32> {
    if crate::engine::bulk::is_bulk_config(&args.case) {
        let kind: EngineKind = args.engine.into();
        let d = crate::engine::bulk::deck_bulk(kind, &args.case, args.seed, args.scale)?;
        let dir = bulk_dir(&args.out, &args.case, kind);
        d.write(&dir)?;
        println!("{}", dir.join(d.main_file()).display());
        println!("run: (cd {} && {})", dir.display(), d.command());
        return Ok(0);
    }
    let case = crate::case::load(&args.case)?;
    let kind: EngineKind = args.engine.into();
    let d = build_deck(kind, &case)?;
    let dir = args.out.join(format!("{}.{}", case.name, kind.name()));
    d.write(&dir)?;
    println!("{}", dir.join(d.main_file()).display());
    println!("run: (cd {} && {})", dir.display(), d.command());
    Ok(0)
}

/// Writes the deck, runs the engine, parses into DIR/<case>.<engine>.csv and
/// prints the checks against the Rust curve. Exit 1 when a check fails.
pub fn run(args: &RunArgs) -> Result<i32> {
    if crate::engine::bulk::is_bulk_config(&args.case) {
        let kind: EngineKind = args.engine.into();
        let dir = bulk_dir(&args.out, &args.case, kind);
        let m = crate::engine::bulk::run_bulk(kind, &args.case, args.seed, args.scale, &dir)?;
        println!("{}", dir.join("metrics.json").display());
        for (k, v) in &m.metrics {
            println!("{k} = {v}");
        }
        return Ok(0);
    }
    let case = crate::case::load(&args.case)?;
    let kind: EngineKind = args.engine.into();
    let r = run_case(kind, &case, &args.out)?;
    println!(
        "{}",
        args.out
            .join(format!("{}.{}.csv", case.name, kind.name()))
            .display()
    );
    let rows = crate::compare::check_engine(&case, kind, &r.output.curve, r.restitution);
    Ok(print_rows(&rows))
}

/// Compares two curve CSV files; prints the rows. Exit 1 when a row fails.
pub fn compare(args: &CompareArgs) -> Result<i32> {
    let a = Curve::read(&args.a, "a")?;
    let b = Curve::read(&args.b, "b")?;
    let name = args
        .a
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let rows = compare_curves(
        &name,
        &a,
        &b,
        args.rel_tol,
        &format!("{} vs {}", args.b.display(), args.a.display()),
    );
    Ok(print_rows(&rows))
}

/// Prints rows; returns 1 if any fails.
pub fn print_rows(rows: &[Check]) -> i32 {
    for r in rows {
        println!("{}", r.line());
    }
    i32::from(rows.iter().any(|r| !r.pass))
}

/// `xcheck reference regenerate [--cases DIR] [--out DIR]`
#[derive(Debug, Clone, Args)]
pub struct RegenerateArgs {
    /// Case catalogue.
    #[arg(long, default_value = "fixtures/cases")]
    pub cases: PathBuf,
    /// Reference root (gets liggghts-3.8.0/ and yade-2023.02a/).
    #[arg(long, default_value = "reference")]
    pub out: PathBuf,
}

/// Re-runs every case with a counterpart on both engines in a staging directory
/// and moves the references into place only when all succeeded.
pub fn regenerate(args: &RegenerateArgs) -> Result<i32> {
    crate::engine::reference::regenerate(&args.cases, &args.out)?;
    println!("references regenerated under {}", args.out.display());
    Ok(0)
}

/// `xcheck fuzz-engines --engine liggghts|yade --cases N --seed S --out DIR`
#[derive(Debug, Clone, Args)]
pub struct FuzzArgs {
    /// Engine.
    #[arg(long, value_enum)]
    pub engine: EngineArg,
    /// Number of random cases.
    #[arg(long, default_value_t = 8)]
    pub cases: usize,
    /// Seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Where reproducing case files and decks are written.
    #[arg(long, default_value = "out/fuzz")]
    pub out: PathBuf,
}

/// Differential fuzzing; exit 1 when a disagreement is not explained by a known quirk.
pub fn fuzz(args: &FuzzArgs) -> Result<i32> {
    let kind: EngineKind = args.engine.into();
    let r = crate::engine::fuzz::fuzz_engines(kind, args.cases, args.seed, &args.out)?;
    println!(
        "{kind}: {} cases, {} disagreements",
        r.cases_run,
        r.disagreements.len()
    );
    for d in &r.disagreements {
        println!(
            "  {} ({}): {}",
            d.case,
            d.known_quirk.as_deref().unwrap_or("unexplained: a finding"),
            d.case_file.display()
        );
        for f in &d.failures {
            println!("    {}", f.line());
        }
    }
    Ok(i32::from(
        r.disagreements.iter().any(|d| d.known_quirk.is_none()),
    ))
}
