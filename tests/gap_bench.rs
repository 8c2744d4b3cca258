//! The CI-scale gap bench: twin experiments with withheld contact-level effects.

use dem_xcheck::gap::bench;
use dem_xcheck::gap::diagnose::Options;

#[test]
fn ci_bench_finds_the_withheld_effects() {
    let r = bench::run(20261212, 2, None, &Options::default()).unwrap();
    println!("{}", r.text());
    assert!(r.right_first >= 0.9, "{}", r.text());
    assert!(r.controls_ok, "{}", r.text());
    assert!(r.out_of_catalogue_ok, "{}", r.text());
    assert!(r.mean_shrink_pct >= 70.0, "{}", r.text());
}
