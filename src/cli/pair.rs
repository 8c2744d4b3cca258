//! `xcheck pair CASE.toml --out DIR`.

use std::path::PathBuf;

use clap::Args;

use crate::case;
use crate::curve::Curve;
use crate::error::Result;
use crate::io::write_atomic;
use crate::pair;
use crate::report::plot::force_overlap_chart;

/// Arguments of `xcheck pair`.
#[derive(Debug, Args)]
pub struct PairArgs {
    /// Case file (TOML).
    pub case: PathBuf,
    /// Output directory.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
}

/// Writes the curve CSV and SVG of one case.
pub fn write_case_outputs(
    c: &case::Case,
    run: &pair::PairRun,
    out: &std::path::Path,
) -> Result<Curve> {
    let curve = Curve::from_run(run);
    write_atomic(
        &out.join(format!("{}.csv", c.name)),
        curve.to_csv().as_bytes(),
    )?;
    let svg = force_overlap_chart(&c.name, &curve).to_svg();
    write_atomic(&out.join(format!("{}.svg", c.name)), svg.as_bytes())?;
    Ok(curve)
}

/// Runs the case.
pub fn run(a: &PairArgs) -> Result<i32> {
    let c = case::load(&a.case)?;
    let run = pair::run(&c);
    let curve = write_case_outputs(&c, &run, &a.out)?;
    let peak = curve
        .points
        .iter()
        .map(|p| p.force_n)
        .fold(f64::MIN, f64::max);
    let min = curve
        .points
        .iter()
        .map(|p| p.force_n)
        .fold(f64::MAX, f64::min);
    println!(
        "{}: {} steps, {} points written; peak force {peak:.6e} N, minimum force {min:.6e} N",
        c.name,
        run.samples.len() - 1,
        curve.points.len()
    );
    if let Some(i) = run.impact {
        println!(
            "  restitution {:.6}, contact time {:.6e} s, peak overlap {:.6e} m",
            i.restitution, i.contact_time_s, i.peak_overlap_m
        );
    }
    println!("  {}", a.out.join(format!("{}.csv", c.name)).display());
    Ok(0)
}
