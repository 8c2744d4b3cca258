//! Curve comparison and the engine tolerance policy, producing [`Check`] rows.
//!
//! Two curves are split into monotone segments of the overlap (a prescribed path
//! has one per waypoint leg; an impact has a loading and an unloading one). Within
//! segment k, the second curve is taken at the same step when it has one at the
//! same overlap (the decks write the same steps as `pair::path`, so the grids
//! coincide), else linearly interpolated at the overlaps of the first. Errors are normalised by max |F| of the first curve and
//! reported per branch (the branch is taken from the Rust curve). Key points:
//! peak force, δp (zero crossing on unloading), pull-off force and its overlap,
//! and the separation overlap.

use serde::Serialize;

use crate::case::{Case, Driver};
use crate::contact::normal::{ContactRadius, EepaVariant, Stiffness};
use crate::contact::{Body, NormalLaw};
use crate::curve::{Curve, CurvePoint};
use crate::engine::{Difference, EngineKind, Relation, mapping};

pub use crate::verify::Check;

impl Check {
    /// A row whose error is |got − expected| / `scale` (e.g. max |F| of a curve).
    pub fn scaled(
        case: &str,
        quantity: impl Into<String>,
        expected: f64,
        got: f64,
        scale: f64,
        tol: f64,
        source: impl Into<String>,
    ) -> Self {
        let rel_err = if scale > 0.0 {
            (got - expected).abs() / scale
        } else {
            (got - expected).abs()
        };
        let pass = rel_err.is_finite() && rel_err <= tol;
        Check {
            case: case.to_string(),
            quantity: quantity.into(),
            expected,
            got,
            rel_err,
            tol,
            abs_tol: 0.0,
            pass,
            source: source.into(),
            error: None,
        }
    }

    /// A fixed-format table line.
    pub fn line(&self) -> String {
        format!(
            "{:<4} {:<32} {:<28} expected {:>14.6e} got {:>14.6e} rel_err {:>9.2e} tol {:>8.1e}  {}",
            if self.pass { "ok" } else { "FAIL" },
            self.case,
            self.quantity,
            self.expected,
            self.got,
            self.rel_err,
            self.tol,
            self.source
        )
    }
}

/// Monotone segments of a curve: index ranges [a, b] (inclusive) over which the
/// overlap does not change direction. Turning points belong to both neighbours.
pub fn monotone_segments(points: &[CurvePoint]) -> Vec<(usize, usize)> {
    let mut segs = Vec::new();
    if points.is_empty() {
        return segs;
    }
    let mut start = 0;
    let mut dir = 0.0f64;
    for i in 1..points.len() {
        let d = (points[i].overlap_m - points[i - 1].overlap_m).signum();
        if points[i].overlap_m == points[i - 1].overlap_m {
            continue;
        }
        if dir == 0.0 {
            dir = d;
        } else if d != dir {
            segs.push((start, i - 1));
            start = i - 1;
            dir = d;
        }
    }
    segs.push((start, points.len() - 1));
    segs
}

/// Linear interpolation of force at overlap `x` within a monotone run of points.
fn interpolate(points: &[CurvePoint], x: f64) -> Option<f64> {
    if points.is_empty() {
        return None;
    }
    let inc = points.last()?.overlap_m >= points[0].overlap_m;
    let key = |p: &CurvePoint| if inc { p.overlap_m } else { -p.overlap_m };
    let kx = if inc { x } else { -x };
    let lo = key(&points[0]).min(key(points.last()?));
    let hi = key(&points[0]).max(key(points.last()?));
    if !(kx >= lo && kx <= hi) {
        return None;
    }
    let i = points.partition_point(|p| key(p) < kx);
    if i == 0 {
        return Some(points[0].force_n);
    }
    if i >= points.len() {
        return Some(points.last()?.force_n);
    }
    let (a, b) = (&points[i - 1], &points[i]);
    let (ka, kb) = (key(a), key(b));
    if kb == ka {
        return Some(b.force_n);
    }
    let w = (kx - ka) / (kb - ka);
    Some(a.force_n + w * (b.force_n - a.force_n))
}

/// Key points of a curve.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct KeyPoints {
    /// Largest force [N].
    pub peak_force_n: f64,
    /// Largest overlap [m].
    pub peak_overlap_m: f64,
    /// First zero crossing on an unloading segment (δp) [m].
    pub plastic_overlap_m: Option<f64>,
    /// Most negative force [N] (None when the force never goes below 0).
    pub pull_off_force_n: Option<f64>,
    /// Overlap of the pull-off force [m].
    pub pull_off_overlap_m: Option<f64>,
    /// Overlap of the last point with |F| > 1e-9 max |F| [m].
    pub separation_overlap_m: Option<f64>,
}

/// Key points of a curve (never panics; empty curves give zeros/None).
pub fn key_points(c: &Curve) -> KeyPoints {
    let pts = &c.points;
    let mut k = KeyPoints::default();
    for p in pts {
        k.peak_force_n = k.peak_force_n.max(p.force_n);
        k.peak_overlap_m = k.peak_overlap_m.max(p.overlap_m);
        if p.force_n < k.pull_off_force_n.unwrap_or(0.0) {
            k.pull_off_force_n = Some(p.force_n);
            k.pull_off_overlap_m = Some(p.overlap_m);
        }
    }
    'outer: for (a, b) in monotone_segments(pts) {
        if pts[b].overlap_m >= pts[a].overlap_m {
            continue;
        }
        for i in a + 1..=b {
            let (p, q) = (&pts[i - 1], &pts[i]);
            if p.force_n > 0.0 && q.force_n <= 0.0 && q.overlap_m > 0.0 {
                let w = p.force_n / (p.force_n - q.force_n);
                k.plastic_overlap_m = Some(p.overlap_m + w * (q.overlap_m - p.overlap_m));
                break 'outer;
            }
        }
    }
    // Ignore round-off forces at touching (|F| ≤ 1e-9 max |F|).
    let fmax = pts.iter().map(|p| p.force_n.abs()).fold(0.0, f64::max);
    k.separation_overlap_m = pts
        .iter()
        .rev()
        .find(|p| p.force_n.abs() > 1e-9 * fmax)
        .map(|p| p.overlap_m);
    k
}

/// Compares curve `b` with reference curve `a` (branches from `a`): per-branch max
/// and RMS errors by max |F_a| against `rel_tol`, and the key points.
pub fn compare_curves(case: &str, a: &Curve, b: &Curve, rel_tol: f64, source: &str) -> Vec<Check> {
    let mut rows = Vec::new();
    let fmax = a.points.iter().map(|p| p.force_n.abs()).fold(0.0, f64::max);
    let omax = a
        .points
        .iter()
        .map(|p| p.overlap_m.abs())
        .fold(0.0, f64::max);
    let sa = monotone_segments(&a.points);
    let sb = monotone_segments(&b.points);
    rows.push(Check::scaled(
        case,
        "monotone_segments",
        sa.len() as f64,
        sb.len() as f64,
        1.0,
        0.0,
        format!("{source}: segment count"),
    ));
    let mut per_branch: std::collections::BTreeMap<String, (f64, f64, usize)> = Default::default();
    let mut compared = 0usize;
    // Steps identify samples in time: the turning point between two output steps can
    // fall on either side of a near-tie in overlap, so look steps up in the whole curve.
    let by_step: std::collections::HashMap<u64, &CurvePoint> =
        b.points.iter().map(|q| (q.step, q)).collect();
    for (k, &(i0, i1)) in sa.iter().enumerate() {
        let Some(&(j0, j1)) = sb.get(k) else { break };
        let seg_b = &b.points[j0..=j1];
        for p in &a.points[i0..=i1] {
            // Exactly touching: LIGGGHTS decides contact from rsq < radsum² (L §4), skip |δ| ≈ 0.
            if p.overlap_m.abs() <= 1e-12 * omax {
                continue;
            }
            // Same step at the same overlap: compare directly. Interpolating is
            // ill-conditioned next to a turning point between two output steps, where
            // two samples have almost the same overlap but different branches.
            let same = by_step
                .get(&p.step)
                .filter(|q| (q.overlap_m - p.overlap_m).abs() <= 1e-9 * omax)
                .map(|q| q.force_n);
            let Some(fb) = same.or_else(|| interpolate(seg_b, p.overlap_m)) else {
                continue;
            };
            let e = (fb - p.force_n).abs();
            compared += 1;
            for key in [
                p.branch
                    .map(|b| b.as_str().to_string())
                    .unwrap_or_else(|| "unknown".into()),
                "all".to_string(),
            ] {
                let en = per_branch.entry(key).or_insert((0.0, 0.0, 0));
                en.0 = en.0.max(e);
                en.1 += e * e;
                en.2 += 1;
            }
        }
    }
    let min_points = a.points.len().min(b.points.len()) / 2;
    rows.push(Check {
        case: case.into(),
        quantity: "compared_points".into(),
        expected: min_points as f64,
        got: compared as f64,
        rel_err: 0.0,
        tol: 0.0,
        pass: compared >= min_points && compared > 0,
        source: format!("{source}: points on the common grid (at least half of the shorter curve)"),
        abs_tol: 0.0,
        error: None,
    });
    let scale = if fmax > 0.0 { fmax } else { 1.0 };
    for (branch, (max, sum2, n)) in &per_branch {
        let rms = (sum2 / *n as f64).sqrt();
        rows.push(Check::scaled(
            case,
            format!("max_err[{branch}]"),
            0.0,
            *max,
            scale,
            rel_tol,
            format!("{source}: max |ΔF| / max |F| over {n} points"),
        ));
        rows.push(Check::scaled(
            case,
            format!("rms_err[{branch}]"),
            0.0,
            rms,
            scale,
            rel_tol,
            format!("{source}: RMS ΔF / max |F|"),
        ));
    }
    let (ka, kb) = (key_points(a), key_points(b));
    // Overlap key points move by up to one output interval between samplings.
    let spacing = a
        .points
        .windows(2)
        .map(|w| (w[1].overlap_m - w[0].overlap_m).abs())
        .fold(0.0, f64::max);
    let otol = rel_tol + if omax > 0.0 { spacing / omax } else { 0.0 };
    rows.push(Check::scaled(
        case,
        "peak_force",
        ka.peak_force_n,
        kb.peak_force_n,
        scale,
        rel_tol,
        format!("{source}: by max |F|"),
    ));
    rows.push(Check::scaled(
        case,
        "peak_overlap",
        ka.peak_overlap_m,
        kb.peak_overlap_m,
        omax,
        otol,
        format!("{source}: by max δ"),
    ));
    let mut opt = |name: &str, x: Option<f64>, y: Option<f64>, s: f64, tol: f64| match (x, y) {
        (None, None) => {}
        (x, y) => rows.push(Check::scaled(
            case,
            name,
            x.unwrap_or(f64::NAN),
            y.unwrap_or(f64::NAN),
            s,
            tol,
            format!("{source}: key point"),
        )),
    };
    opt(
        "plastic_overlap",
        ka.plastic_overlap_m,
        kb.plastic_overlap_m,
        omax,
        otol,
    );
    opt(
        "pull_off_force",
        ka.pull_off_force_n,
        kb.pull_off_force_n,
        scale,
        rel_tol,
    );
    opt(
        "pull_off_overlap",
        ka.pull_off_overlap_m,
        kb.pull_off_overlap_m,
        omax,
        otol,
    );
    opt(
        "separation_overlap",
        ka.separation_overlap_m,
        kb.separation_overlap_m,
        omax,
        otol,
    );
    rows
}

/// The case re-run with the `liggghts` EEPA variant and the same k1 (what LIGGGHTS computes).
pub fn as_liggghts_variant(case: &Case) -> Option<Case> {
    let NormalLaw::Eepa(mut e) = case.law.normal else {
        return None;
    };
    if e.variant == EepaVariant::Liggghts {
        return None;
    }
    let k = case.law.normal.constants(&case.pair());
    e.variant = EepaVariant::Liggghts;
    e.k1 = Stiffness::Given(k.k1);
    e.contact_radius = ContactRadius::Geometric;
    let mut c = case.clone();
    c.law.normal = NormalLaw::Eepa(e);
    Some(c)
}

/// Checks an engine curve (and restitution, for impacts) against the Rust run of
/// the case under the tolerance policy of the case × engine mapping.
pub fn check_engine(
    case: &Case,
    kind: EngineKind,
    engine: &Curve,
    restitution: Option<f64>,
) -> Vec<Check> {
    let label = kind.label();
    let m = match mapping(kind, case) {
        Ok(m) => m,
        Err(e) => {
            return vec![Check {
                case: case.name.clone(),
                quantity: "mapping".into(),
                expected: 0.0,
                got: f64::NAN,
                rel_err: f64::NAN,
                tol: 0.0,
                pass: false,
                source: format!("{label}: {e}"),
                abs_tol: 0.0,
                error: None,
            }];
        }
    };
    let run = crate::pair::run(case);
    let rust = Curve::from_run(&run);
    let mut rows = Vec::new();
    let push_restitution = |rows: &mut Vec<Check>, rust_e: Option<f64>, src: &str, tol: f64| {
        if let (Some(a), Some(b)) = (rust_e, restitution) {
            rows.push(Check::scaled(
                &case.name,
                "restitution",
                a,
                b,
                1.0,
                tol,
                format!("{label} vs {src}: absolute"),
            ));
        }
    };
    match &m.relation {
        Relation::Same { rel_tol } => {
            rows.extend(compare_curves(
                &case.name,
                &rust,
                engine,
                *rel_tol,
                &format!("{label} vs rust"),
            ));
            push_restitution(
                &mut rows,
                run.impact.map(|o| o.restitution),
                "rust",
                *rel_tol,
            );
        }
        Relation::ExpectedDifference {
            reason,
            difference: Difference::NoK2Lag { max_rel },
        } => {
            let all = compare_curves(
                &case.name,
                &rust,
                engine,
                *max_rel,
                &format!("{label} vs rust ({reason})"),
            );
            let diff = all
                .iter()
                .find(|r| r.quantity == "max_err[all]")
                .map(|r| r.rel_err)
                .unwrap_or(0.0);
            rows.extend(all);
            rows.push(Check {
                case: case.name.clone(),
                quantity: "k2_lag_difference".into(),
                expected: *max_rel,
                got: diff,
                rel_err: diff,
                tol: *max_rel,
                pass: diff > 1e-12 && diff <= *max_rel,
                source: format!("{label}: the YADE one-step k2 lag of the Rust luding law is visible (> 1e-12) and bounded by 2vΔt/δ_lim"),
                abs_tol: 0.0,
                error: None,
            });
        }
        Relation::ExpectedDifference {
            reason,
            difference: Difference::Variant,
        } => {
            let lig = as_liggghts_variant(case).unwrap_or_else(|| case.clone());
            let lig_run = crate::pair::run(&lig);
            let lig_curve = Curve::from_run(&lig_run);
            rows.extend(compare_curves(
                &case.name,
                &lig_curve,
                engine,
                1e-6,
                &format!("{label} vs rust liggghts variant"),
            ));
            push_restitution(
                &mut rows,
                lig_run.impact.map(|o| o.restitution),
                "rust liggghts variant",
                1e-6,
            );
            // The case's own variant: informational, the difference is by design.
            for mut r in compare_curves(
                &case.name,
                &rust,
                engine,
                f64::INFINITY,
                &format!(
                    "{label} vs rust {} (informational; by design: {reason})",
                    variant_name(case)
                ),
            ) {
                r.quantity = format!("{}:{}", variant_name(case), r.quantity);
                r.pass = true;
                rows.push(r);
            }
            rows.extend(expected_differences(case, &rust, engine, label));
        }
    }
    rows
}

fn variant_name(case: &Case) -> &'static str {
    match case.law.normal {
        NormalLaw::Eepa(e) if e.variant == EepaVariant::Thakur => "thakur",
        _ => "case",
    }
}

/// Differences predicted by design, asserted.
fn expected_differences(case: &Case, rust: &Curve, engine: &Curve, label: &str) -> Vec<Check> {
    let mut rows = vec![];
    let NormalLaw::Eepa(e) = case.law.normal else {
        return rows;
    };
    let wall = matches!(case.body_j, Body::Wall { .. });
    let surface =
        matches!(e.adhesion, crate::contact::normal::Adhesion::SurfaceEnergy(g) if g > 0.0);
    if wall && surface && matches!(case.driver, Driver::Path(_)) {
        // LIGGGHTS: contact radius 0 at walls → no Δγ adhesion, only f0 (L §1.4, §1.7 item 3).
        let fmax = rust
            .points
            .iter()
            .map(|p| p.force_n.abs())
            .fold(0.0, f64::max)
            .max(1e-300);
        let f_min_engine = engine
            .points
            .iter()
            .filter(|p| p.overlap_m > 0.0)
            .map(|p| p.force_n)
            .fold(f64::INFINITY, f64::min);
        let expected = e.f0_n.min(0.0);
        rows.push(Check::scaled(
            &case.name,
            "wall_min_force",
            expected,
            f_min_engine.max(expected),
            fmax,
            1e-9,
            format!(
                "{label}: no surface-energy adhesion at a wall (L §1.7 item 3); only f0 = {}",
                e.f0_n
            ),
        ));
        let f_min_rust = rust
            .points
            .iter()
            .map(|p| p.force_n)
            .fold(f64::INFINITY, f64::min);
        rows.push(Check {
            case: case.name.clone(),
            quantity: "thakur:wall_adhesion".into(),
            expected,
            got: f_min_rust,
            rel_err: (f_min_rust - expected).abs() / fmax,
            tol: 0.0,
            pass: f_min_rust < expected - 1e-6 * fmax,
            source: "thakur keeps Δγ adhesion at walls (a² = 2Rδp − δp²): its pull-off is below the engine's".into(),
            abs_tol: 0.0,
            error: None,
        });
    }
    rows
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::Branch;

    fn pt(step: u64, overlap_m: f64, force_n: f64, branch: Option<Branch>) -> CurvePoint {
        CurvePoint {
            step,
            time_s: step as f64 * 1e-7,
            overlap_m,
            force_n,
            branch,
        }
    }

    /// Fuzz regression (fixtures/fuzz-regressions/fuzz_*_2_20, _1_10): a turning point
    /// between two output steps, where the engine's near-tie in overlap is flipped.
    #[test]
    fn a_turning_point_between_output_steps_compares_by_step() {
        let d = 1.0e-5;
        let a = Curve {
            producer: "rust".into(),
            points: vec![
                pt(0, 0.0, 0.0, Some(Branch::Separated)),
                pt(10, 0.5 * d, 0.3, Some(Branch::Loading)),
                pt(20, d, 1.0, Some(Branch::Loading)),
                pt(30, d - 2e-20, 0.6, Some(Branch::Unloading)),
                pt(40, 0.5 * d, 0.1, Some(Branch::Unloading)),
            ],
        };
        let mut b = a.clone();
        b.producer = "engine".into();
        b.points[3].overlap_m = d + 2e-20; // the near-tie flips: the turn moves one sample
        for p in &mut b.points {
            p.branch = None;
        }
        let rows = compare_curves("t", &a, &b, 1e-12, "test");
        let bad: Vec<_> = rows.iter().filter(|r| !r.pass).map(|r| r.line()).collect();
        assert!(bad.is_empty(), "{bad:#?}");
    }

    #[test]
    fn a_real_difference_fails_and_names_its_branch() {
        let a = Curve {
            producer: "rust".into(),
            points: (0..50)
                .map(|i| pt(i, i as f64 * 1e-7, i as f64 * 1e-3, Some(Branch::Loading)))
                .collect(),
        };
        let mut b = a.clone();
        b.points[25].force_n *= 1.01;
        let rows = compare_curves("t", &a, &b, 1e-6, "test");
        let r = rows
            .iter()
            .find(|r| r.quantity == "max_err[loading]")
            .unwrap();
        assert!(
            !r.pass && (r.rel_err - 0.01 * 25e-3 / 49e-3).abs() < 1e-12,
            "{}",
            r.line()
        );
    }

    #[test]
    fn key_points_of_an_adhesive_cycle() {
        let c = Curve {
            producer: "x".into(),
            points: vec![
                pt(0, 0.0, 0.0, None),
                pt(1, 2.0, 4.0, None),
                pt(2, 1.0, 0.0 - 1.0, None),
                pt(3, 0.5, -2.0, None),
                pt(4, 0.0, 0.0, None),
            ],
        };
        let k = key_points(&c);
        assert_eq!(k.peak_force_n, 4.0);
        assert_eq!(k.pull_off_force_n, Some(-2.0));
        assert_eq!(k.pull_off_overlap_m, Some(0.5));
        assert!((k.plastic_overlap_m.unwrap() - 1.2).abs() < 1e-12); // 2 − 4/(4+1)·1
        assert_eq!(k.separation_overlap_m, Some(0.5));
    }
}
