//! Candidate effects: model extensions with bounded parameters, as plug-ins.
//!
//! **Adding an effect is one file**: write `effects/<name>.rs` with a unit
//! struct implementing [`Effect`] and a `pub static EFFECT`, then list the module
//! in the `effects!` invocation below (one word). Nothing else changes: the
//! catalogue file, the diagnosis, the bench and the report pick it up by name.
//!
//! An effect acts through hooks, one per kind of model, each defaulting to "does
//! not apply": [`Effect::apply_pair`] transforms a two-particle [`Case`] (plus an
//! optional force post-map, [`PairPost`]); [`Effect::apply_law`] transforms a
//! [`ContactLaw`], which the bulk simulator calls on its particle–particle and
//! particle–wall laws; [`Effect::apply_bulk`] transforms the particles and the
//! apparatus of a bulk test ([`BulkSetup`]: size distribution, wall laws,
//! coarse-graining, the loading speed of the test). A hook returns whether it
//! changed anything, so the diagnosis can say "not applicable".
//!
//! The metadata methods are written with [`describe!`] and parameters with
//! [`ParamSpec::new`], so an effect file holds only what is particular to it.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::case::Case;
use crate::contact::ContactLaw;
use crate::error::{Error, Result};

/// A bounded parameter of an effect (SI).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParamSpec {
    /// Name.
    pub name: String,
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
    /// Unit.
    pub unit: String,
    /// Physical limits of the parameter (`None`: unbounded on that side), which
    /// the search bounds must respect. A fit on a bound that is not one of them
    /// sits at the edge of what the catalogue allows ([`ParamSpec::edge`]).
    pub limits: [Option<f64>; 2],
}

impl ParamSpec {
    /// A parameter `name` in [lo, hi] with its unit, without physical limits.
    pub fn new(name: &str, lo: f64, hi: f64, unit: &str) -> Self {
        Self {
            name: name.into(),
            lo,
            hi,
            unit: unit.into(),
            limits: [None, None],
        }
    }

    /// The same with physical limits (e.g. a fraction in [0, 1], μ ≥ 0).
    pub fn limited(mut self, lo: Option<f64>, hi: Option<f64>) -> Self {
        self.limits = [lo, hi];
        self
    }

    /// Whether search bounds [lo, hi] lie within the physical limits.
    pub fn within_limits(&self, lo: f64, hi: f64) -> bool {
        self.limits[0].is_none_or(|l| lo >= l) && self.limits[1].is_none_or(|u| hi <= u)
    }

    /// The bound `v` sits on (within 1 % of the range), if any.
    pub fn bound_at(&self, v: f64) -> Option<f64> {
        let tol = 0.01 * (self.hi - self.lo);
        [self.lo, self.hi]
            .into_iter()
            .find(|b| (v - b).abs() <= tol)
    }

    /// The search bound `v` sits on, if that bound is not a physical limit: the
    /// data ask for at least as much as the catalogue allows, and the fit's
    /// optimum may lie beyond it (a misspecified model drives its parameters to
    /// the edge of their range: Brynjarsdóttir & O'Hagan 2014).
    pub fn edge(&self, v: f64) -> Option<f64> {
        self.bound_at(v)
            .filter(|b| !self.limits.contains(&Some(*b)))
    }
}

/// The metadata methods of an [`Effect`] impl: name, summary, source, scope and
/// (optionally) order.
macro_rules! describe {
    ($name:expr, $summary:expr, $source:expr, $scope:ident $(, order = $order:expr)?) => {
        fn name(&self) -> &'static str {
            $name
        }
        fn summary(&self) -> &'static str {
            $summary
        }
        fn source(&self) -> &'static str {
            $source
        }
        fn scope(&self) -> $crate::gap::effects::Scope {
            $crate::gap::effects::Scope::$scope
        }
        $(fn order(&self) -> u32 {
            $order
        })?
    };
}
pub(crate) use describe;

/// What a bulk effect may change: the soil (species, mass fractions, the
/// particle–particle and particle–wall laws, the wall material), a
/// coarse-graining factor applied on top of the protocol's (Thakur et al. 2016
/// rules, `tillage::coarse`), and, read-only in spirit, the characteristic
/// loading speed of the test at its condition [m/s] (platen rate, cylinder lift
/// speed, tool speed; 0 for the settling of a tillage bed).
#[derive(Debug, Clone, PartialEq)]
pub struct BulkSetup {
    /// Soil and walls.
    pub common: crate::protocol::config::BulkCommon,
    /// Extra coarse-graining factor K ≥ 1.
    pub coarse_graining: f64,
    /// Characteristic loading speed of the test [m/s].
    pub speed_m_s: f64,
}

/// Where an effect acts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Scope {
    /// Contact level: identifiable from two-particle curves.
    Contact,
    /// Bulk level: needs a bulk simulator (angle of repose, compression, tillage).
    Bulk,
}

/// Post-processing of a two-particle run that an effect may request (for
/// choices that are not a switch of the law, documented per effect).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct PairPost {
    /// Constant force added wherever the surfaces overlap [N].
    pub force_offset_n: f64,
}

/// A candidate effect.
pub trait Effect: Send + Sync {
    /// Catalogue name.
    fn name(&self) -> &'static str;
    /// One-line description.
    fn summary(&self) -> &'static str;
    /// Source of the physics (paper, code, note section).
    fn source(&self) -> &'static str;
    /// Where it acts.
    fn scope(&self) -> Scope;
    /// Parameters with default bounds (empty for a switch).
    fn params(&self) -> Vec<ParamSpec> {
        Vec::new()
    }
    /// Application order when effects are combined (lower first).
    fn order(&self) -> u32 {
        50
    }
    /// Applies to a two-particle case; `false` = not applicable, case unchanged.
    fn apply_pair(&self, _case: &mut Case, _post: &mut PairPost, _p: &[f64]) -> bool {
        false
    }
    /// Applies to a contact law (bulk simulators); `false` = not applicable.
    fn apply_law(&self, _law: &mut ContactLaw, _p: &[f64]) -> bool {
        false
    }
    /// Applies to the particles or the apparatus of a bulk test (after
    /// [`Effect::apply_law`] on both laws); `false` = not applicable.
    fn apply_bulk(&self, _setup: &mut BulkSetup, _p: &[f64]) -> bool {
        false
    }
}

/// A static effect.
pub type EffectRef = &'static dyn Effect;

/// An effect switched on with parameter values.
#[derive(Clone)]
pub struct Active {
    /// The effect.
    pub effect: EffectRef,
    /// Parameter values (same order as `params`).
    pub params: Vec<f64>,
}

impl std::fmt::Debug for Active {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}{:?}", self.effect.name(), self.params)
    }
}

macro_rules! effects {
    ($($m:ident),* $(,)?) => {
        $(pub mod $m;)*
        /// Every registered effect, in registry order.
        pub fn registry() -> Vec<EffectRef> {
            vec![$(&$m::EFFECT),*]
        }
    };
}

effects!(
    contact_radius,
    wall_adhesion,
    f0_additive,
    damping_form,
    pull_off_cap,
    rolling_resistance,
    wall_friction,
    size_distribution,
    rate_dependence,
    coarse_graining,
    moisture,
    bonds,
    particle_shape,
);

/// Indices of `effects` in application order (`Effect::order`, lower first;
/// ties keep their order).
pub fn in_order(effects: &[Active]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..effects.len()).collect();
    order.sort_by_key(|&i| effects[i].effect.order());
    order
}

/// Every registered effect of the given scopes, with default bounds.
pub fn catalogue_of(scopes: &[Scope]) -> Vec<Candidate> {
    registry()
        .into_iter()
        .filter(|e| scopes.contains(&e.scope()))
        .map(Candidate::new)
        .collect()
}

/// The effect of a name.
pub fn by_name(name: &str) -> Option<EffectRef> {
    registry().into_iter().find(|e| e.name() == name)
}

/// A catalogue entry: an effect with (possibly narrowed) bounds.
#[derive(Clone)]
pub struct Candidate {
    /// The effect.
    pub effect: EffectRef,
    /// Parameter bounds.
    pub params: Vec<ParamSpec>,
}

impl std::fmt::Debug for Candidate {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.effect.name())
    }
}

impl Candidate {
    /// A candidate with the effect's default bounds.
    pub fn new(effect: EffectRef) -> Self {
        Self {
            effect,
            params: effect.params(),
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCatalogue {
    effect: Vec<RawEntry>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawEntry {
    name: String,
    #[serde(default)]
    bounds: std::collections::BTreeMap<String, [f64; 2]>,
}

/// Reads an effects catalogue (`[[effect]] name = "…"`, optional
/// `bounds = { param = [lo, hi] }`).
pub fn load_catalogue(path: &Path) -> Result<Vec<Candidate>> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::Invalid(format!("{}: cannot read: {e}", path.display())))?;
    parse_catalogue(&text, path)
}

/// Parses an effects catalogue; errors name the file and line.
pub fn parse_catalogue(text: &str, path: &Path) -> Result<Vec<Candidate>> {
    let raw: RawCatalogue = crate::case::parse_toml(text, path)?;
    let mut out = Vec::new();
    for (i, r) in raw.effect.iter().enumerate() {
        let quoted = format!("\"{}\"", r.name);
        let line = text
            .lines()
            .position(|l| l.contains(&quoted))
            .map_or(0, |n| n + 1);
        let effect = by_name(&r.name).ok_or_else(|| {
            Error::Invalid(format!(
                "{}:{line}: effect[{i}]: unknown effect `{}` (known: {})",
                path.display(),
                r.name,
                registry()
                    .iter()
                    .map(|e| e.name())
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
        })?;
        let mut c = Candidate::new(effect);
        for (p, [lo, hi]) in &r.bounds {
            let Some(spec) = c.params.iter_mut().find(|s| &s.name == p) else {
                return Err(Error::Invalid(format!(
                    "{}:{line}: effect `{}` has no parameter `{p}`",
                    path.display(),
                    r.name
                )));
            };
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(Error::Invalid(format!(
                    "{}:{line}: effect `{}`: bounds of `{p}` must be finite with lo < hi",
                    path.display(),
                    r.name
                )));
            }
            if !spec.within_limits(*lo, *hi) {
                let side = |l: Option<f64>, inf: &str| l.map_or(inf.to_string(), |x| x.to_string());
                return Err(Error::Invalid(format!(
                    "{}:{line}: effect `{}`: bounds of `{p}` must lie within its physical limits [{}, {}]",
                    path.display(),
                    r.name,
                    side(spec.limits[0], "−∞"),
                    side(spec.limits[1], "∞")
                )));
            }
            spec.lo = *lo;
            spec.hi = *hi;
        }
        out.push(c);
    }
    Ok(out)
}

/// The EEPA normal law of a case, if it is one.
pub(crate) fn eepa_mut(law: &mut ContactLaw) -> Option<&mut crate::contact::normal::Eepa> {
    match &mut law.normal {
        crate::contact::NormalLaw::Eepa(e) => Some(e),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bound_is_an_edge_unless_it_is_a_physical_limit() {
        let w = ParamSpec::new("fraction", 0.0, 1.0, "1").limited(Some(0.0), Some(1.0));
        assert_eq!(w.edge(0.0), None); // w = 0 is LIGGGHTS's law, not a cut-off search
        assert_eq!(w.edge(0.995), None);
        let mu = ParamSpec::new("mu_w", 0.1, 1.0, "1").limited(Some(0.0), None);
        assert_eq!(mu.edge(0.1), Some(0.1));
        assert_eq!(mu.edge(0.105), Some(0.1)); // within 1 % of the range (0.009)
        assert_eq!(mu.edge(0.11), None);
        assert_eq!(mu.edge(1.0), Some(1.0));
        let c = ParamSpec::new("c", -0.3, 0.3, "1");
        assert_eq!(c.edge(0.3), Some(0.3));
        assert_eq!(c.edge(0.0), None);
    }

    #[test]
    fn search_bounds_must_lie_within_the_physical_limits() {
        let f = ParamSpec::new("fines_fraction", 0.3, 0.9, "1").limited(Some(0.0), Some(1.0));
        assert!(f.within_limits(0.0, 1.0));
        assert!(!f.within_limits(-0.1, 0.9));
        assert!(!f.within_limits(0.3, 1.2));
        assert!(ParamSpec::new("c", -0.1, 0.1, "1").within_limits(-5.0, 5.0));
    }

    #[test]
    fn every_default_range_lies_within_its_limits() {
        for c in catalogue_of(&[Scope::Contact, Scope::Bulk]) {
            for p in &c.params {
                assert!(
                    p.within_limits(p.lo, p.hi),
                    "{}.{}",
                    c.effect.name(),
                    p.name
                );
            }
        }
    }
}
