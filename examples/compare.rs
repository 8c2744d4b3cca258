//! `cargo run --example compare -- A.csv B.csv`: the `xcheck compare` path.
use dem_xcheck::engine::cli::{CompareArgs, compare};

fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let args = CompareArgs {
        a: a[0].clone().into(),
        b: a[1].clone().into(),
        rel_tol: 1e-6,
    };
    std::process::exit(compare(&args).unwrap_or_else(|e| {
        eprintln!("error: {e}");
        2
    }));
}
