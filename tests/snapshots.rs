//! Snapshots of every curve (decimated to 41 points, 6 significant digits) and of
//! the check table, for review with `cargo insta review`. They complement the
//! analytic assertions of `verify_cases.rs`; they do not replace them.

use std::path::Path;

use dem_xcheck::report::table::{checks_text, sig};
use dem_xcheck::{curve::Curve, pair, verify};

const POINTS: usize = 41;

fn decimated(curve: &Curve) -> String {
    let n = curve.points.len();
    let mut s = String::from("step overlap_m force_n branch\n");
    for k in 0..POINTS {
        let p = &curve.points[k * (n - 1) / (POINTS - 1)];
        let b = p.branch.map(|b| b.as_str()).unwrap_or("-");
        s.push_str(&format!(
            "{} {} {} {b}\n",
            p.step,
            sig(p.overlap_m, 6),
            sig(p.force_n, 6)
        ));
    }
    s
}

#[test]
fn curves() {
    let cases =
        verify::catalogue(&Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/cases")).unwrap();
    for c in &cases {
        let curve = Curve::from_run(&pair::run(c));
        insta::assert_snapshot!(format!("curve_{}", c.name), decimated(&curve));
    }
}

#[test]
fn check_table() {
    let cases =
        verify::catalogue(&Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/cases")).unwrap();
    insta::assert_snapshot!("check_table", checks_text(&verify::run_suite(&cases)));
}
