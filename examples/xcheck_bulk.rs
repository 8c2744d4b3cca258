//! Stand-in for the `xcheck bulk …` / `xcheck bench …` wiring until the lead's CLI
//! lands: `cargo run --release --example xcheck_bulk -- bulk repose fixtures/bulk/repose.toml --out out/`.
use clap::{Parser, Subcommand};
use dem_xcheck::bulk::cli;

#[derive(Parser)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Bulk tests.
    #[command(subcommand)]
    Bulk(Bulk),
    /// Benchmarks.
    Bench(cli::BenchArgs),
}

#[derive(Subcommand)]
enum Bulk {
    Repose(cli::ReposeArgs),
    Compression(cli::CompressionArgs),
}

fn main() {
    let r = match Cli::parse().cmd {
        Cmd::Bulk(Bulk::Repose(a)) => cli::repose(&a),
        Cmd::Bulk(Bulk::Compression(a)) => cli::compression(&a),
        Cmd::Bench(a) => cli::bench(&a),
    };
    match r {
        Ok(code) => std::process::exit(code),
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(2)
        }
    }
}
