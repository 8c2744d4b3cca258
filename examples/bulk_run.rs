//! Runs a bulk test configuration once: `cargo run --release --example bulk_run -- CONFIG SCALE SEED`.
use dem_xcheck::protocol::{compression, config, repose};
use std::path::Path;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let path = Path::new(&a[1]);
    let scale: f64 = a[2].parse().unwrap();
    let seed: u64 = a.get(3).map(|s| s.parse().unwrap()).unwrap_or(1);
    let text = std::fs::read_to_string(path).unwrap();
    if text.contains("[compression]") {
        let cfg = config::load_compression(path).unwrap();
        let r = compression::run(&cfg, seed, scale).unwrap();
        println!("{}", serde_json::to_string_pretty(&r).unwrap());
    } else {
        let cfg = config::load_repose(path).unwrap();
        let r = repose::run(&cfg, seed, scale).unwrap();
        println!("{}", serde_json::to_string_pretty(&r).unwrap());
    }
}
