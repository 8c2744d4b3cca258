//! `cargo run --example rust_curve -- CASE.toml`: prints the Rust curve CSV of a case.
fn main() {
    let p = std::env::args()
        .nth(1)
        .expect("usage: rust_curve CASE.toml");
    let case = dem_xcheck::case::load(std::path::Path::new(&p)).unwrap_or_else(|e| panic!("{e}"));
    print!(
        "{}",
        dem_xcheck::curve::Curve::from_run(&dem_xcheck::pair::run(&case)).to_csv()
    );
}
