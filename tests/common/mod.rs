//! Helpers shared by the engine tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use dem_xcheck::case::{self, Case};
use dem_xcheck::compare::{Check, monotone_segments};
use dem_xcheck::curve::Curve;
use dem_xcheck::engine::{EngineKind, mapping, reference};

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub fn cases_dir() -> PathBuf {
    root().join("fixtures/cases")
}

pub fn reference_root() -> PathBuf {
    root().join("reference")
}

pub fn load(name: &str) -> Case {
    case::load(&cases_dir().join(format!("{name}.toml"))).unwrap_or_else(|e| panic!("{e}"))
}

pub fn all_cases() -> Vec<Case> {
    reference::case_files(&cases_dir())
        .unwrap()
        .iter()
        .map(|f| case::load(f).unwrap_or_else(|e| panic!("{e}")))
        .collect()
}

/// Cases with a counterpart on `kind`.
pub fn mapped(kind: EngineKind) -> Vec<Case> {
    all_cases()
        .into_iter()
        .filter(|c| mapping(kind, c).is_ok())
        .collect()
}

pub fn recorded(kind: EngineKind, name: &str) -> Curve {
    reference::load_curve(&reference::folder(&reference_root(), kind), kind, name)
        .unwrap_or_else(|e| panic!("{e}"))
}

pub fn recorded_restitution(kind: EngineKind, name: &str) -> Option<f64> {
    let m = reference::read_manifest(&reference::folder(&reference_root(), kind)).unwrap();
    m.cases.get(name).and_then(|e| e.restitution)
}

pub fn failures(rows: &[Check]) -> String {
    rows.iter()
        .filter(|r| !r.pass)
        .map(|r| r.line())
        .collect::<Vec<_>>()
        .join("\n")
}

pub fn rust_curve(c: &Case) -> Curve {
    Curve::from_run(&dem_xcheck::pair::run(c))
}

/// Force at overlap `x` on monotone segment `seg` (linear interpolation).
pub fn force_at(c: &Curve, seg: usize, x: f64) -> f64 {
    let segs = monotone_segments(&c.points);
    let (a, b) = segs[seg];
    let pts = &c.points[a..=b];
    for w in pts.windows(2) {
        let (p, q) = (w[0], w[1]);
        let (lo, hi) = (p.overlap_m.min(q.overlap_m), p.overlap_m.max(q.overlap_m));
        if x >= lo && x <= hi && hi > lo {
            let t = (x - p.overlap_m) / (q.overlap_m - p.overlap_m);
            return p.force_n + t * (q.force_n - p.force_n);
        }
    }
    panic!("overlap {x} not on segment {seg}")
}

pub fn min_force(c: &Curve) -> f64 {
    c.points
        .iter()
        .map(|p| p.force_n)
        .fold(f64::INFINITY, f64::min)
}

pub fn max_abs_diff(a: &Curve, b: &Curve) -> f64 {
    let rows = dem_xcheck::compare::compare_curves("x", a, b, f64::INFINITY, "diff");
    rows.iter()
        .find(|r| r.quantity == "max_err[all]")
        .map(|r| r.got)
        .unwrap()
}

pub fn with_variant(c: &Case, thakur: bool) -> Case {
    use dem_xcheck::contact::NormalLaw;
    use dem_xcheck::contact::normal::{ContactRadius, EepaVariant};
    let mut c = c.clone();
    if let NormalLaw::Eepa(mut e) = c.law.normal {
        e.variant = if thakur {
            EepaVariant::Thakur
        } else {
            EepaVariant::Liggghts
        };
        if !thakur {
            e.contact_radius = ContactRadius::Geometric;
        }
        c.law.normal = NormalLaw::Eepa(e);
    }
    c
}

pub fn exists(p: &Path) -> bool {
    p.exists()
}
