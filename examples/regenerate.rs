//! `cargo run --release --example regenerate -- CASES_DIR OUT_DIR`: runs every
//! case with a counterpart on both engines and replaces OUT_DIR/<engine>/ only
//! when all succeeded (`engine::reference::regenerate`).
use std::path::PathBuf;

fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let (cases, out) = match a.as_slice() {
        [c, o] => (PathBuf::from(c), PathBuf::from(o)),
        _ => (PathBuf::from("fixtures/cases"), PathBuf::from("reference")),
    };
    if let Err(e) = dem_xcheck::engine::reference::regenerate(&cases, &out) {
        eprintln!("error: {e}");
        std::process::exit(2);
    }
    println!("reference regenerated in {}", out.display());
}
