//! Without the `live-engines` feature the live cross-engine tests are not built;
//! this test says so in the test output (as ignored, with the reason) and fails
//! if it is forced to run, so a missing live run is never counted as a pass.
#![cfg(not(feature = "live-engines"))]

#[test]
#[ignore = "not run: the live engine tests need `cargo test --features live-engines` and the engines (scripts/install-engines.sh)"]
fn live_engine_tests_not_run() {
    panic!("not run: build with --features live-engines");
}
