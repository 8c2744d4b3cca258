//! The gap test: do the residuals of a set of observations show a gap?
//!
//! Three statistics of normal scores z_N ([`ObsResidual::gap_score`]), one family:
//! - the RMS of z_N against τ ([`super::GAP_THRESHOLD`]), a gap spread over the data;
//! - the largest |z_N|, a gap confined to a few observations;
//! - the largest |level score| of a (test, quantity) observed at two conditions or
//!   more: the Stouffer sum Σ z/√m of its m scores (Stouffer et al. 1949, *The
//!   American Soldier*; Whitlock 2005, J. Evol. Biol. 18:1368), a shift of the same
//!   sign at every condition that no single condition shows.
//!
//! The largest |z_N| and the level scores share one two-sided 5 % Bonferroni bound
//! Φ⁻¹(1 − 0.05/(2(N + G))) over the N observations and G levels (Dunn 1961).
//! Pooled residuals ([`super::residuals::pool_spreads`]) of one group share their
//! σ, so their level is not a sum of independent scores: it is Σ z_p/√m_p, a
//! Student t with the pooled ν (equal replicates per condition: the group's mean
//! difference over its standard error), read as a normal score.

use serde::Serialize;

use super::measured::MeasuredSet;
use super::residuals::{ObsResidual, normal_score};

/// Family-wise threshold on the largest of N normal scores: Φ⁻¹(1 − 0.05/(2N)),
/// the two-sided 5 % Bonferroni bound (Dunn 1961, JASA 56:52).
pub fn max_z_threshold(n: usize) -> f64 {
    max_z_threshold_at(n, 0.05)
}

/// The family-wise level of a clear gap ([`GapTest::clear`]).
pub const CLEAR_GAP_ALPHA: f64 = 0.01;

/// [`max_z_threshold`] at the family-wise level `alpha`: Φ⁻¹(1 − α/(2N)).
pub fn max_z_threshold_at(n: usize, alpha: f64) -> f64 {
    use statrs::distribution::{ContinuousCDF, Normal};
    Normal::new(0.0, 1.0)
        .expect("standard normal")
        .inverse_cdf(1.0 - alpha / (2.0 * n.max(1) as f64))
}

/// The (test, quantity) groups of a measured set's scalar observations; curves
/// belong to none (a curve's z is a signed RMS over its points, not a score to sum).
#[derive(Debug, Clone, PartialEq)]
pub struct Groups {
    /// Group of observation i (`None` for curves).
    pub of_obs: Vec<Option<usize>>,
    /// `test/quantity` of each group.
    pub names: Vec<String>,
}

impl Groups {
    /// Groups in order of first appearance.
    pub fn of(set: &MeasuredSet) -> Self {
        let mut keys: Vec<(&str, &str)> = Vec::new();
        let of_obs = set
            .observations
            .iter()
            .map(|o| {
                (!o.is_curve()).then(|| {
                    let key = (o.test.as_str(), o.quantity.as_str());
                    keys.iter().position(|k| *k == key).unwrap_or_else(|| {
                        keys.push(key);
                        keys.len() - 1
                    })
                })
            })
            .collect();
        let names = keys.iter().map(|(t, q)| format!("{t}/{q}")).collect();
        Self { of_obs, names }
    }

    /// No groups, hence no levels: for a model whose errors are shared by the
    /// conditions (common beds, [`super::model::Simulator::independent_conditions`]).
    pub fn none(set: &MeasuredSet) -> Self {
        Self {
            of_obs: vec![None; set.observations.len()],
            names: Vec::new(),
        }
    }
}

/// One observation's input to the gap test.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GapScore {
    /// Normal score ([`ObsResidual::gap_score`]).
    pub z: f64,
    /// Its (test, quantity) group ([`Groups`]).
    pub group: Option<usize>,
    /// Raw z and ν of a pooled residual, whose σ its group shares.
    pub pooled: Option<(f64, f64)>,
}

impl GapScore {
    /// The gap-test input of a residual.
    pub fn of(r: &ObsResidual, groups: &Groups) -> Self {
        Self {
            z: r.gap_score(),
            group: groups.of_obs.get(r.index).copied().flatten(),
            pooled: r.pooled.as_ref().map(|p| (p.z, p.dof)),
        }
    }
}

/// A group's level score.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Level {
    /// `test/quantity`.
    pub group: String,
    /// Conditions (observations) in the sum.
    pub m: usize,
    /// Level score, a normal score.
    pub z: f64,
}

/// The gap test's statistics of a set of scores.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GapTest {
    /// Observations N.
    pub n: usize,
    /// RMS of the normal scores.
    pub rms: f64,
    /// Largest |z_N|.
    pub max: f64,
    /// Levels of the groups with two observations or more, largest |z| first.
    pub levels: Vec<Level>,
    /// Bonferroni bound over the N scores and the levels.
    pub bound: f64,
}

impl GapTest {
    /// The statistics of `scores` (observations of `groups`).
    pub fn of(scores: &[GapScore], groups: &Groups) -> Self {
        let n = scores.len();
        let rms = (scores.iter().map(|s| s.z * s.z).sum::<f64>() / n.max(1) as f64).sqrt();
        let max = scores.iter().map(|s| s.z.abs()).fold(0.0, f64::max);
        let mut levels: Vec<Level> = (0..groups.names.len())
            .filter_map(|g| {
                let members: Vec<GapScore> = scores
                    .iter()
                    .filter(|s| s.group == Some(g))
                    .copied()
                    .collect();
                (members.len() >= 2).then(|| Level {
                    group: groups.names[g].clone(),
                    m: members.len(),
                    z: level_score(&members),
                })
            })
            .collect();
        levels.sort_by(|a, b| b.z.abs().total_cmp(&a.z.abs()));
        Self {
            n,
            rms,
            max,
            bound: max_z_threshold(n + levels.len()),
            levels,
        }
    }

    /// Largest |level score| (0 without levels).
    pub fn max_level(&self) -> f64 {
        self.levels.first().map_or(0.0, |l| l.z.abs())
    }

    /// Whether the scores show a gap: RMS above τ, or the largest |z_N| or the
    /// largest |level| above the bound.
    pub fn gap(&self, tau: f64) -> bool {
        self.beyond(tau, self.bound)
    }

    /// RMS above τ, or the largest |z_N| or |level| above `bound`.
    fn beyond(&self, tau: f64, bound: f64) -> bool {
        self.n > 0 && (self.rms > tau || self.max > bound || self.max_level() > bound)
    }

    /// Whether the gap is clear: RMS above τ, or the largest |z_N| or |level|
    /// beyond the Bonferroni bound at the family-wise level [`CLEAR_GAP_ALPHA`]
    /// (1 %) instead of 5 %. A gap that only the 5 % bound sees is one a model's
    /// seed error makes in one draw of twenty: an effect named for it cannot be
    /// surer than the gap it explains.
    pub fn clear(&self, tau: f64) -> bool {
        self.beyond(
            tau,
            max_z_threshold_at(self.n + self.levels.len(), CLEAR_GAP_ALPHA),
        )
    }

    /// Why [`GapTest::gap`] holds (or, when it does not, the statistics).
    pub fn reason(&self, tau: f64) -> String {
        let level = self.levels.first();
        if self.rms > tau {
            format!("RMS z_N {:.2} > τ = {:.1}", self.rms, tau)
        } else if self.max > self.bound {
            format!(
                "RMS z_N {:.2}, but largest |z_N| {:.2} > Bonferroni bound {:.2}",
                self.rms, self.max, self.bound
            )
        } else if let Some(l) = level.filter(|l| l.z.abs() > self.bound) {
            format!(
                "RMS z_N {:.2}, largest |z_N| {:.2}, but the level of {} over {} conditions is z_N {:.2}, beyond the Bonferroni bound {:.2}",
                self.rms, self.max, l.group, l.m, l.z, self.bound
            )
        } else {
            format!(
                "RMS of the normal scores z_N {:.2} ≤ {:.1}, largest |z_N| {:.2} and largest |level| {:.2} ≤ {:.2}",
                self.rms,
                tau,
                self.max,
                self.max_level(),
                self.bound
            )
        }
    }
}

/// Stouffer level of one group's scores: Σ z/√m, where the pooled members count as
/// one Student-t score normal_score(Σ z_p/√m_p, ν) of weight √m_p (their σ is one
/// estimate; the smallest ν when the members' replicate counts differ).
fn level_score(members: &[GapScore]) -> f64 {
    let (pooled, own): (Vec<&GapScore>, Vec<&GapScore>) =
        members.iter().partition(|s| s.pooled.is_some());
    let mut sum: f64 = own.iter().map(|s| s.z).sum();
    if !pooled.is_empty() {
        let root_m = (pooled.len() as f64).sqrt();
        let t = pooled
            .iter()
            .filter_map(|s| s.pooled)
            .map(|p| p.0)
            .sum::<f64>()
            / root_m;
        let nu = pooled
            .iter()
            .filter_map(|s| s.pooled)
            .map(|p| p.1)
            .fold(f64::INFINITY, f64::min);
        sum += root_m * normal_score(t, Some(nu));
    }
    sum / (members.len() as f64).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn known(z: f64, group: usize) -> GapScore {
        GapScore {
            z,
            group: Some(group),
            pooled: None,
        }
    }

    fn groups(n: usize) -> Groups {
        Groups {
            of_obs: Vec::new(),
            names: (0..n).map(|g| format!("t/q{g}")).collect(),
        }
    }

    #[test]
    fn the_level_of_known_scores_is_their_stouffer_sum() {
        // 2.0, 2.0, 2.0 in one group: 6/√3 = 3.4641; the lone score of group 1 has no level.
        let s = [known(2.0, 0), known(2.0, 0), known(2.0, 0), known(-1.0, 1)];
        let t = GapTest::of(&s, &groups(2));
        assert_eq!(t.levels.len(), 1);
        assert!((t.levels[0].z - 12f64.sqrt()).abs() < 1e-12);
        assert_eq!(t.levels[0].m, 3);
        // N + G = 5 tests: Φ⁻¹(1 − 0.005) = 2.575829.
        assert!((t.bound - 2.575829).abs() < 1e-5);
        assert!((t.rms - (13.0f64 / 4.0).sqrt()).abs() < 1e-12);
        assert!(t.gap(2.0), "{t:?}");
        assert!(t.reason(2.0).contains("level of t/q0 over 3 conditions"));
    }

    #[test]
    fn a_gap_only_the_five_per_cent_bound_sees_is_not_clear() {
        // One group of four scores of 1.5: level 3.0; N + G = 5 tests. The 5 % bound
        // Φ⁻¹(1 − 0.005) = 2.5758 sees it, the 1 % bound Φ⁻¹(1 − 0.001) = 3.0902
        // does not; RMS 1.5 < 2.
        let s = [known(1.5, 0); 4];
        let t = GapTest::of(&s, &groups(1));
        assert!((t.levels[0].z - 3.0).abs() < 1e-12);
        assert!(t.gap(2.0) && !t.clear(2.0), "{t:?}");
        assert!((max_z_threshold_at(5, 0.01) - 3.090232).abs() < 1e-5);
        // At 1.6 each the level 3.2 is beyond both: clear.
        assert!(GapTest::of(&[known(1.6, 0); 4], &groups(1)).clear(2.0));
        // An RMS above τ is clear whatever the bounds.
        assert!(GapTest::of(&[known(2.1, 0), known(-2.1, 0)], &groups(1)).clear(2.0));
    }

    #[test]
    fn scores_of_opposite_sign_cancel_in_the_level() {
        let s = [known(2.4, 0), known(-2.4, 0), known(0.3, 1), known(0.2, 1)];
        let t = GapTest::of(&s, &groups(2));
        assert!(t.levels[0].z.abs() < 0.36, "{t:?}");
        // largest 2.4 < Φ⁻¹(1 − 0.05/12) = 2.638, RMS 1.72 < 2: no gap.
        assert!(!t.gap(2.0), "{t:?}");
    }

    #[test]
    fn pooled_members_count_as_one_student_t_score() {
        // Three pooled z of 2 with ν = 14: Σz/√3 = 3.4641, whose t_14 upper tail
        // 0.001898 is the normal score 2.8946 — not the Stouffer sum of the three
        // separate normal scores, 3 × 1.8433/√3 = 3.1927.
        let p = |z: f64| GapScore {
            z: normal_score(z, Some(14.0)),
            group: Some(0),
            pooled: Some((z, 14.0)),
        };
        let t = GapTest::of(&[p(2.0), p(2.0), p(2.0)], &groups(1));
        assert!((t.levels[0].z - 2.8946).abs() < 1e-3, "{t:?}");
        assert!((p(2.0).z - 1.8433).abs() < 1e-3);
    }

    #[test]
    fn curves_and_single_conditions_have_no_level() {
        let curve = GapScore {
            z: 1.5,
            group: None,
            pooled: None,
        };
        let t = GapTest::of(&[curve, curve, known(1.0, 0)], &groups(1));
        assert!(t.levels.is_empty());
        assert!((t.bound - max_z_threshold(3)).abs() < 1e-15);
        assert!(!GapTest::of(&[], &groups(0)).gap(2.0));
    }
}
