//! `cargo run --example fuzz_engines -- liggghts|yade N SEED OUT_DIR`: differential
//! fuzzing of the Rust law against an engine (`engine::fuzz::fuzz_engines`).
use std::path::PathBuf;

use dem_xcheck::engine::{EngineKind, fuzz::fuzz_engines};

fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let [kind, n, seed, out] = a.as_slice() else {
        eprintln!("usage: fuzz_engines liggghts|yade N SEED OUT_DIR");
        std::process::exit(2);
    };
    let kind = EngineKind::parse(kind).unwrap_or(EngineKind::Liggghts);
    match fuzz_engines(
        kind,
        n.parse().unwrap_or(4),
        seed.parse().unwrap_or(1),
        &PathBuf::from(out),
    ) {
        Ok(r) => {
            println!(
                "{kind}: {} cases, {} disagreements",
                r.cases_run,
                r.disagreements.len()
            );
            for d in &r.disagreements {
                println!(
                    "  {} ({}): {}",
                    d.case,
                    d.known_quirk.as_deref().unwrap_or("unexplained"),
                    d.case_file.display()
                );
                for f in &d.failures {
                    println!("    {}", f.line());
                }
            }
            std::process::exit(i32::from(
                r.disagreements.iter().any(|d| d.known_quirk.is_none()),
            ));
        }
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(2);
        }
    }
}
