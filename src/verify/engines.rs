//! The cross-engine part of `xcheck verify --engines recorded|live`: for every
//! case × engine with a counterpart, the engine curve (recorded in `reference/` or
//! run now) against the Rust curve under the tolerance policy of `compare`.

use std::collections::BTreeMap;
use std::path::Path;

use crate::case::Case;
use crate::compare::check_engine;
use crate::curve::Curve;
use crate::engine::{EngineKind, mapping, reference, run_case};
use crate::error::Result;
use crate::report::plot::{Chart, Series, Style};
use crate::verify::Check;

/// Where the engine curves come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum EngineMode {
    /// No engine rows.
    None,
    /// The curves recorded in `reference/` (no engine needed).
    Recorded,
    /// Run every deck now (needs `liggghts` and `yade`).
    Live,
}

/// Rows, curves and the cases without counterpart.
#[derive(Debug, Default)]
pub struct EngineComparison {
    /// Check rows (policy of `compare::check_engine`).
    pub checks: Vec<Check>,
    /// Engine curves by case name.
    pub curves: BTreeMap<String, Vec<Curve>>,
    /// (case, engine, reason) of every case × engine without counterpart.
    pub no_counterpart: Vec<(String, String, String)>,
}

fn stale(case: &Case, kind: EngineKind, why: &str) -> Check {
    Check::failed(
        &case.name,
        &format!("{}:reference", kind.label()),
        why,
        "reference/ manifest",
    )
}

/// Compares every case with both engines.
pub fn compare_engines(
    cases: &[Case],
    mode: EngineMode,
    reference_root: &Path,
    work: &Path,
) -> Result<EngineComparison> {
    let mut out = EngineComparison::default();
    if mode == EngineMode::None {
        return Ok(out);
    }
    for kind in EngineKind::ALL {
        let dir = reference::folder(reference_root, kind);
        let manifest = if mode == EngineMode::Recorded {
            Some(reference::read_manifest(&dir)?)
        } else {
            None
        };
        for case in cases {
            if let Err(e) = mapping(kind, case) {
                out.no_counterpart
                    .push((case.name.clone(), kind.label().into(), e.reason.clone()));
                continue;
            }
            let (curve, restitution) = match &manifest {
                Some(m) => match m.cases.get(&case.name) {
                    None => {
                        out.checks.push(stale(
                            case,
                            kind,
                            "no recorded reference: run scripts/regenerate-reference.sh",
                        ));
                        continue;
                    }
                    Some(e) if e.case_sha256 != case.sha256 => {
                        out.checks.push(stale(case, kind, "case file changed since recording: run scripts/regenerate-reference.sh"));
                        continue;
                    }
                    Some(e) => (
                        reference::load_curve(&dir, kind, &case.name)?,
                        e.restitution,
                    ),
                },
                None => {
                    let r = run_case(kind, case, work)?;
                    (r.output.curve, r.restitution)
                }
            };
            out.checks
                .extend(check_engine(case, kind, &curve, restitution));
            out.curves.entry(case.name.clone()).or_default().push(curve);
        }
    }
    Ok(out)
}

/// Overlay of the Rust and engine curves (force in mN against overlap in µm).
pub fn overlay_chart(case: &str, rust: &Curve, engines: &[Curve]) -> Chart {
    let colors = ["#1f77b4", "#d62728", "#2ca02c"];
    let mut series = vec![Series {
        name: "rust".into(),
        points: xy(rust),
        color: colors[0].into(),
        style: Style::Line,
    }];
    for (k, c) in engines.iter().enumerate() {
        series.push(Series {
            name: c.producer.clone(),
            points: xy(c),
            color: colors[(k + 1) % 3].into(),
            style: Style::Dashed,
        });
    }
    Chart {
        title: case.into(),
        x_label: "overlap δ [µm]".into(),
        y_label: "normal force F [mN]".into(),
        series,
    }
}

/// Engine − Rust force difference [mN] at the same steps, against overlap.
pub fn difference_chart(case: &str, rust: &Curve, engines: &[Curve]) -> Chart {
    let colors = ["#d62728", "#2ca02c"];
    let series = engines
        .iter()
        .enumerate()
        .map(|(k, c)| {
            let by_step: BTreeMap<u64, f64> =
                rust.points.iter().map(|p| (p.step, p.force_n)).collect();
            let points = c
                .points
                .iter()
                .filter_map(|p| {
                    by_step
                        .get(&p.step)
                        .map(|f| (p.overlap_m * 1e6, (p.force_n - f) * 1e3))
                })
                .collect();
            Series {
                name: c.producer.clone(),
                points,
                color: colors[k % 2].into(),
                style: Style::Line,
            }
        })
        .collect();
    Chart {
        title: format!("{case}: difference"),
        x_label: "overlap δ [µm]".into(),
        y_label: "ΔF [mN]".into(),
        series,
    }
}

fn xy(c: &Curve) -> Vec<(f64, f64)> {
    c.points
        .iter()
        .map(|p| (p.overlap_m * 1e6, p.force_n * 1e3))
        .collect()
}
