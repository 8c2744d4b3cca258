//! `--store-build`: the run store's key is set once per process, before any
//! store opens (its own test binary: the key is process-wide).

use dem_xcheck::gap::bulk::key_store_to_build;

#[test]
fn the_store_build_is_set_once_and_must_be_a_sha256() {
    let bad = key_store_to_build("xyz").unwrap_err().to_string();
    assert!(
        bad.contains("--store-build") && bad.contains("64 hex digits"),
        "{bad}"
    );
    let id = "04E3CF4801DF7012B3D8C43F53B734F68EC162F756DDAE9790B5423A5D4A55F9";
    key_store_to_build(id).unwrap();
    let again = key_store_to_build(&id.to_ascii_lowercase())
        .unwrap_err()
        .to_string();
    assert!(again.contains("already set"), "{again}");
}
