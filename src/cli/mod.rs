//! The `xcheck` command line: thin adapters from clap arguments to the library.

mod pair;
mod verify;

use std::path::PathBuf;

use clap::{Parser, Subcommand};

use crate::error::Result;

/// dem-xcheck: verification harness for DEM contact laws (EEPA) against closed
/// forms, published values, LIGGGHTS 3.8 and YADE 2023.02a. All values SI.
#[derive(Debug, Parser)]
#[command(name = "xcheck", version, about, long_about = None)]
pub struct Cli {
    /// Subcommand.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run one two-particle case: writes DIR/<case>.csv and DIR/<case>.svg.
    Pair(pair::PairArgs),
    /// Run the whole verification suite; exit 0 if every check passes, 1 if one fails, 2 on bad input.
    Verify(verify::VerifyArgs),
    /// List the case catalogue, one line each.
    Cases(verify::CasesArgs),
    /// Write the LIGGGHTS or YADE deck of a two-particle case.
    Deck(crate::engine::cli::DeckArgs),
    /// Write the deck, run the engine, parse its output into DIR/<case>.<engine>.csv.
    Run(crate::engine::cli::RunArgs),
    /// Compare two curve CSV files (per-branch and key-point errors); exit 1 if a row fails.
    Compare(crate::engine::cli::CompareArgs),
    /// Bulk metrics of several engines over seeds, compared with statistics (Welch tests, bands).
    CompareBulk(crate::engine::cli::CompareBulkArgs),
    /// Recorded engine references.
    #[command(subcommand)]
    Reference(ReferenceCommand),
    /// Differential testing of the Rust law against an engine on random valid cases.
    FuzzEngines(crate::engine::cli::FuzzArgs),
    /// Bulk tests of the paper on the native solver (angle of repose, sealed compression).
    #[command(subcommand)]
    Bulk(BulkCommand),
    /// Throughput benchmarks against LIGGGHTS on the same deck (particle-steps per second).
    Bench(crate::bulk::cli::BenchArgs),
    /// Calibration campaign: screening, response surface, desirability, verification.
    Calibrate(crate::calibrate::cli::CalibrateArgs),
    /// Sim-to-real gap diagnosis: where the gap lies, which effect explains it, how far it shrinks.
    #[command(subcommand)]
    Gap(crate::gap::cli::GapCommand),
    /// Design of experiments: designs, fits with ANOVA, desirability optimisation.
    #[command(subcommand)]
    Doe(crate::doe::cli::DoeCommand),
}

/// `xcheck bulk …`
#[derive(Debug, Subcommand)]
pub enum BulkCommand {
    /// Angle of repose (funnel or lifting cylinder): metrics.json, profiles, VTK on request.
    Repose(crate::bulk::cli::ReposeArgs),
    /// Sealed uniaxial compression: metrics.json, stress–strain CSV and SVG.
    Compression(crate::bulk::cli::CompressionArgs),
    /// High-speed tillage soil bin: ditch width, draught and soil displacement against speed.
    Tillage(crate::tillage::cli::TillageArgs),
}

/// `xcheck reference …`
#[derive(Debug, Subcommand)]
pub enum ReferenceCommand {
    /// Regenerate reference/ from the engines (all-or-nothing).
    Regenerate(crate::engine::cli::RegenerateArgs),
}

/// Default case catalogue: `fixtures/cases` of the working directory, else of the source tree.
pub fn default_cases_dir() -> PathBuf {
    let local = PathBuf::from("fixtures/cases");
    if local.is_dir() {
        local
    } else {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fixtures/cases")
    }
}

/// Runs a parsed command; returns the exit code.
pub fn run(cli: Cli) -> Result<i32> {
    match cli.command {
        Command::Pair(a) => pair::run(&a),
        Command::Verify(a) => verify::run(&a),
        Command::Cases(a) => verify::cases(&a),
        Command::Deck(a) => crate::engine::cli::deck(&a),
        Command::Run(a) => crate::engine::cli::run(&a),
        Command::Compare(a) => crate::engine::cli::compare(&a),
        Command::CompareBulk(a) => crate::engine::cli::compare_bulk(&a),
        Command::Reference(ReferenceCommand::Regenerate(a)) => crate::engine::cli::regenerate(&a),
        Command::FuzzEngines(a) => crate::engine::cli::fuzz(&a),
        Command::Bulk(BulkCommand::Repose(a)) => crate::bulk::cli::repose(&a),
        Command::Bulk(BulkCommand::Compression(a)) => crate::bulk::cli::compression(&a),
        Command::Bulk(BulkCommand::Tillage(a)) => crate::tillage::cli::tillage(&a),
        Command::Bench(a) => crate::bulk::cli::bench(&a),
        Command::Calibrate(a) => crate::calibrate::cli::run(&a),
        Command::Gap(c) => crate::gap::cli::run(&c),
        Command::Doe(c) => Ok(crate::doe::cli::run(&c)?),
    }
}
