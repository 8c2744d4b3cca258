//! `cargo run --example engine_run -- liggghts|yade CASE.toml OUT_DIR`: the
//! `xcheck run` path without the CLI (used by scripts and during development).
use std::path::PathBuf;

use dem_xcheck::engine::cli::{EngineArg, RunArgs, run};

fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    if a.len() != 3 {
        eprintln!("usage: engine_run liggghts|yade CASE.toml OUT_DIR");
        std::process::exit(2);
    }
    let engine = if a[0] == "yade" {
        EngineArg::Yade
    } else {
        EngineArg::Liggghts
    };
    match run(&RunArgs {
        engine,
        case: PathBuf::from(&a[1]),
        out: PathBuf::from(&a[2]),
    }) {
        Ok(code) => std::process::exit(code),
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(2);
        }
    }
}
