//! Quantities measured on a run. Each is a small function of the samples.

use crate::case::{Case, Expect};
use crate::contact::Branch;
use crate::pair::{PairRun, Sample};

use super::Runs;

type Q = Result<f64, String>;

/// Samples of a segment, starting at its turning point (the last sample of the
/// previous segment); all samples when `segment` is `None`.
fn segment(run: &PairRun, seg: Option<usize>) -> Vec<&Sample> {
    let Some(k) = seg else {
        return run.samples.iter().collect();
    };
    let first = run
        .samples
        .iter()
        .position(|s| s.segment == k && s.step > 0);
    let start = first
        .map(|i| i.saturating_sub(1))
        .unwrap_or(run.samples.len());
    run.samples[start..]
        .iter()
        .take_while(|s| s.segment <= k)
        .collect()
}

fn in_contact<'a>(samples: &[&'a Sample]) -> Vec<&'a Sample> {
    samples
        .iter()
        .copied()
        .filter(|s| s.overlap_m > 0.0)
        .collect()
}

fn non_empty<'a>(v: Vec<&'a Sample>, what: &str) -> Result<Vec<&'a Sample>, String> {
    if v.is_empty() {
        Err(format!("no samples in contact for {what}"))
    } else {
        Ok(v)
    }
}

fn argmin<'a>(v: &[&'a Sample]) -> &'a Sample {
    v.iter()
        .copied()
        .fold(v[0], |m, s| if s.force_n < m.force_n { s } else { m })
}

/// Force interpolated linearly at overlap `at` within monotone samples.
fn force_at(v: &[&Sample], at: f64) -> Q {
    v.windows(2)
        .find(|w| {
            (w[0].overlap_m - at) * (w[1].overlap_m - at) <= 0.0 && w[0].overlap_m != w[1].overlap_m
        })
        .map(|w| {
            let t = (at - w[0].overlap_m) / (w[1].overlap_m - w[0].overlap_m);
            w[0].force_n + t * (w[1].force_n - w[0].force_n)
        })
        .ok_or_else(|| format!("overlap {at:e} m is not crossed in the selected samples"))
}

/// ∫ F dδ by the trapezoid rule over consecutive samples.
fn work(v: &[&Sample], only_positive: bool) -> f64 {
    v.windows(2)
        .map(|w| {
            let f = 0.5 * (w[0].force_n + w[1].force_n);
            if only_positive && f <= 0.0 {
                0.0
            } else {
                f * (w[1].overlap_m - w[0].overlap_m)
            }
        })
        .sum()
}

/// Max |F_a − F_b| / max|F_a| over the steps both runs share.
fn curve_deviation(a: &PairRun, b: &PairRun) -> Q {
    if a.samples.len() != b.samples.len() {
        return Err(format!(
            "runs have {} and {} samples",
            a.samples.len(),
            b.samples.len()
        ));
    }
    let scale = a
        .samples
        .iter()
        .map(|s| s.force_n.abs())
        .fold(0.0, f64::max);
    let dev = a
        .samples
        .iter()
        .zip(&b.samples)
        .map(|(x, y)| (x.force_n - y.force_n).abs())
        .fold(0.0, f64::max);
    Ok(if scale > 0.0 { dev / scale } else { dev })
}

fn impact(run: &PairRun) -> Result<&crate::pair::ImpactOutcome, String> {
    run.impact
        .as_ref()
        .ok_or_else(|| "quantity needs the impact driver".to_string())
}

/// Measures the quantity named by `e` on `run`.
pub fn measure(case: &Case, run: &PairRun, e: &Expect, runs: &Runs) -> Q {
    let seg = segment(run, e.segment);
    let contact = || non_empty(in_contact(&seg), &e.quantity);
    match e.quantity.as_str() {
        "peak_force" => match &run.impact {
            Some(i) if e.segment.is_none() => Ok(i.peak_force_n),
            _ => Ok(contact()?
                .iter()
                .map(|s| s.force_n)
                .fold(f64::MIN, f64::max)),
        },
        "peak_overlap" => match &run.impact {
            Some(i) => Ok(i.peak_overlap_m),
            None => Ok(contact()?
                .iter()
                .map(|s| s.overlap_m)
                .fold(f64::MIN, f64::max)),
        },
        "pull_off_force" => Ok(argmin(&contact()?).force_n),
        "pull_off_overlap" => Ok(argmin(&contact()?).overlap_m),
        "k_adh" => Ok(argmin(&contact()?).k_adh),
        // δp in the history: at the first sample of `branch` when given, else at the
        // last contact sample of the segment.
        "plastic_overlap" => {
            let c = contact()?;
            match e.branch.as_deref() {
                None => Ok(c.last().unwrap().plastic_overlap_m),
                Some(b) => {
                    let b = Branch::parse(b).ok_or_else(|| format!("unknown branch \"{b}\""))?;
                    c.iter()
                        .find(|s| s.branch == b)
                        .map(|s| s.plastic_overlap_m)
                        .ok_or_else(|| format!("no {} sample", b.as_str()))
                }
            }
        }
        "zero_force_overlap" => {
            let c = contact()?;
            force_zero_crossing(&c).ok_or_else(|| "the force does not cross zero".into())
        }
        "force_at_overlap" => {
            let at = e.at_m.ok_or("force_at_overlap needs at_m")?;
            force_at(&contact()?, at)
        }
        "loading_work" => Ok(work(&contact()?, false)),
        "recovered_work" => Ok(-work(&contact()?, true)),
        "min_force" => Ok(seg.iter().map(|s| s.force_n).fold(f64::MAX, f64::min)),
        "max_tangential_force" => Ok(seg.iter().map(|s| s.tangential_force_n).fold(0.0, f64::max)),
        "branch_samples" => {
            let b = e
                .branch
                .as_deref()
                .and_then(Branch::parse)
                .ok_or("branch_samples needs a valid branch")?;
            Ok(seg.iter().filter(|s| s.branch == b).count() as f64)
        }
        "curve_deviation" => {
            let name = e
                .curve
                .as_deref()
                .ok_or("curve_deviation needs `curve` (a closed-form curve)")?;
            let b = e.branch.as_deref().and_then(Branch::parse);
            let pts: Vec<_> = contact()?
                .into_iter()
                .filter(|s| b.is_none_or(|b| s.branch == b))
                .collect();
            super::closed_form::curve_deviation(name, case, &pts)
        }
        "matches_case" => {
            let other = e.case.as_deref().ok_or("matches_case needs `case`")?;
            let b = runs
                .get(other)
                .ok_or_else(|| format!("no case named \"{other}\" in the catalogue"))?;
            curve_deviation(run, b)
        }
        "swap_symmetry" => {
            let swapped = case.swapped().ok_or("swap_symmetry needs two spheres")?;
            curve_deviation(run, &crate::pair::run(&swapped))
        }
        "reload_matches_unload" => {
            let k = e
                .segment
                .ok_or("reload_matches_unload needs the reload segment")?;
            let reload = contact()?;
            let unload = in_contact(&segment(
                run,
                Some(k.checked_sub(1).ok_or("segment 0 has no predecessor")?),
            ));
            let scale = reload.iter().map(|s| s.force_n.abs()).fold(0.0, f64::max);
            let mut dev: f64 = 0.0;
            for s in reload.iter().filter(|s| s.branch == Branch::Reloading) {
                if let Ok(f) = force_at(&unload, s.overlap_m) {
                    dev = dev.max((f - s.force_n).abs());
                }
            }
            Ok(dev / scale)
        }
        "restitution" => Ok(impact(run)?.restitution),
        "contact_time" => Ok(impact(run)?.contact_time_s),
        "rebound_tangential_velocity" => Ok(impact(run)?.rebound_tangential_velocity_m_s),
        "rebound_angular_velocity" => Ok(impact(run)?.rebound_angular_velocity_rad_s),
        "rebound_angle_deg" => Ok(impact(run)?.rebound_angle_deg),
        other => Err(format!("unknown quantity \"{other}\"")),
    }
}

/// First overlap at which the force goes from > 0 to ≤ 0 (linear interpolation).
fn force_zero_crossing(v: &[&Sample]) -> Option<f64> {
    v.windows(2)
        .find(|w| w[0].force_n > 0.0 && w[1].force_n <= 0.0)
        .map(|w| {
            let t = w[0].force_n / (w[0].force_n - w[1].force_n);
            w[0].overlap_m + t * (w[1].overlap_m - w[0].overlap_m)
        })
}
