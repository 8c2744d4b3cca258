//! Time-step limits: the Rayleigh time of the smallest sphere, the
//! central-difference limit of the stiffest normal branch (k2) of every
//! interaction, and that of the rotational mode of a sphere held by the
//! tangential springs of a full shell of contacts. A requested step above the
//! limit is an error.

use super::state::System;
use crate::case::{TIME_STEP_SAFETY, stable_time_step};
use crate::contact::{Body, ContactLaw, PairParams, Tangential};

/// Default safety factor on the contact limit (bulk: many simultaneous contacts).
pub const BULK_SAFETY: f64 = 0.2;
/// Default fraction of the Rayleigh time.
pub const RAYLEIGH_FRACTION: f64 = 0.25;
/// Contacts on one sphere for the rotational limit: the kissing number of equal
/// spheres (12), the most a dense packing of one size gives.
pub const SHELL_CONTACTS: f64 = 12.0;

/// Rayleigh time T_R = πR√(ρ/G)/(0.1631ν + 0.8766) [s] (Li, Xu & Thornton 2005,
/// Powder Technol. 160:219, eq. 1; the EDEM estimate).
pub fn rayleigh_time(radius_m: f64, density: f64, shear_modulus: f64, poisson: f64) -> f64 {
    std::f64::consts::PI * radius_m * (density / shear_modulus).sqrt() / (0.1631 * poisson + 0.8766)
}

/// Smallest Rayleigh time over the species [s].
pub fn min_rayleigh_time(species: &[super::state::Species]) -> f64 {
    species
        .iter()
        .map(|s| {
            rayleigh_time(
                s.radius_m,
                s.material.density_kg_m3,
                s.material.shear_modulus_pa(),
                s.material.poisson_ratio,
            )
        })
        .fold(f64::INFINITY, f64::min)
}

/// The limits of one system.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Limits {
    /// Smallest Rayleigh time [s].
    pub rayleigh_s: f64,
    /// Smallest undamped-or-damped central-difference limit over interactions [s],
    /// k2 tangent at `max_overlap_fraction`·R*, no safety factor.
    pub critical_s: f64,
    /// Central-difference limit 2/ω of the spin of a sphere under
    /// [`SHELL_CONTACTS`] tangential springs, ω² = z k_t R²/I (I = (2/5)mR²,
    /// k_t at `max_overlap_fraction`·R*), no safety factor: the contact count is
    /// already the worst case [s].
    pub rotational_s: f64,
    /// The allowed step: min(RAYLEIGH_FRACTION·T_R, safety·critical, rotational) [s].
    pub allowed_s: f64,
}

/// Rotational limit 2/ω, ω² = z k_t R_i²/I_i = 2.5 z k_t/m_i, for sphere i of
/// `pair` under z equal contacts (a spinning sphere held by its neighbours'
/// tangential springs at lever arm R_i; docs/bulk.md, Known limitations) [s].
pub fn rotational_limit(law: &ContactLaw, pair: &PairParams, max_overlap: f64, mass_i: f64) -> f64 {
    let k = law.normal.constants(pair);
    let overlap = max_overlap.max(1e-12);
    // Loading tangent n k1 δ^(n−1), the stiffness the linear tangential law scales.
    let s_n = k.n * k.k1 * overlap.powf(k.n - 1.0);
    let k_t = law.tangential.stiffness(
        Tangential::mindlin_prefactor(pair.g_star, pair.r_star),
        overlap,
        s_n,
    );
    if k_t <= 0.0 {
        return f64::INFINITY;
    }
    2.0 / (2.5 * SHELL_CONTACTS * k_t / mass_i).sqrt()
}

/// Limits for the species and walls of `sys`, with overlaps up to
/// `max_overlap_fraction`·R* and the safety factor `safety`.
pub fn limits(sys: &System, max_overlap_fraction: f64, safety: f64) -> Limits {
    let sp = &sys.setup.species;
    let rayleigh_s = min_rayleigh_time(sp);
    let mut critical_s = f64::INFINITY;
    let mut rotational_s = f64::INFINITY;
    let body = |s: &super::state::Species| Body::Sphere {
        radius_m: s.radius_m,
        material: s.material,
    };
    for a in sp {
        for b in sp {
            let pair = PairParams::mix(&body(a), &body(b));
            let t = stable_time_step(
                &sys.setup.particle_law,
                &pair,
                max_overlap_fraction * pair.r_star,
            ) / TIME_STEP_SAFETY;
            critical_s = critical_s.min(with_add_ons(t, &sys.setup.particle_law, &pair));
            rotational_s = rotational_s.min(rotational_limit(
                &sys.setup.particle_law,
                &pair,
                max_overlap_fraction * pair.r_star,
                a.mass_kg(),
            ));
        }
        for w in &sys.walls {
            let pair = PairParams::mix(
                &body(a),
                &Body::Wall {
                    material: w.material,
                },
            );
            let t = stable_time_step(
                &sys.setup.wall_law,
                &pair,
                max_overlap_fraction * pair.r_star,
            ) / TIME_STEP_SAFETY;
            critical_s = critical_s.min(with_add_ons(t, &sys.setup.wall_law, &pair));
        }
    }
    Limits {
        rayleigh_s,
        critical_s,
        rotational_s,
        allowed_s: (RAYLEIGH_FRACTION * rayleigh_s)
            .min(safety * critical_s)
            .min(rotational_s),
    }
}

/// Stiffness the cohesion add-ons put in parallel with the contact [N/m]: the
/// steepest slope of the capillary force (`Capillary::max_stiffness`) plus the
/// larger of the bond's normal and shear stiffness k̄ Ā (Potyondy & Cundall 2004).
pub fn add_on_stiffness(law: &ContactLaw, pair: &PairParams) -> f64 {
    let cap = law.capillary.map_or(0.0, |c| c.max_stiffness(pair.r_star));
    let bond = law.bond.map_or(0.0, |b| {
        b.area(pair.radius_i, pair.radius_j) * b.normal_stiffness_pa_m.max(b.shear_stiffness_pa_m)
    });
    cap + bond
}

/// The contact limit `t_contact` with the add-on springs in parallel: ω² adds,
/// 1/t² = 1/t_contact² + 1/t_add², t_add = 2√(m*/k_add) (central difference of an
/// undamped spring). Unchanged without add-ons; for the paper's soil and a
/// pendular water bridge k_add is 3–4 orders below the contact stiffness, so the
/// step is unaffected (checked in the tests), while a stiff bond does lower it.
fn with_add_ons(t_contact: f64, law: &ContactLaw, pair: &PairParams) -> f64 {
    let k = add_on_stiffness(law, pair);
    if k <= 0.0 {
        return t_contact;
    }
    let t_add = 2.0 * (pair.m_star / k).sqrt();
    1.0 / (1.0 / (t_contact * t_contact) + 1.0 / (t_add * t_add)).sqrt()
}

/// Picks the step: `requested` if given and allowed (else an error), or the limit.
pub fn choose(limits: &Limits, requested: Option<f64>) -> Result<f64, String> {
    match requested {
        None => Ok(limits.allowed_s),
        Some(dt) if dt > 0.0 && dt <= limits.allowed_s => Ok(dt),
        Some(dt) => Err(format!(
            "time step {dt:e} s is above the limit {:.4e} s (Rayleigh {:.4e} s × {RAYLEIGH_FRACTION}, stiffest branch {:.4e} s × safety, rotational {:.4e} s)",
            limits.allowed_s, limits.rayleigh_s, limits.critical_s, limits.rotational_s
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_step_above_the_limit_is_an_error() {
        let l = Limits {
            rayleigh_s: 1e-4,
            critical_s: 1e-4,
            rotational_s: 1e-4,
            allowed_s: 2e-5,
        };
        assert_eq!(choose(&l, None), Ok(2e-5));
        assert_eq!(choose(&l, Some(1e-5)), Ok(1e-5));
        assert!(
            choose(&l, Some(3e-5))
                .unwrap_err()
                .contains("above the limit")
        );
    }

    #[test]
    fn rayleigh_time_of_the_settle_case() {
        // perf-settle CASE.md: r = 2.5 mm, ρ = 1251, G = 1.3043e6, ν = 0.38 → 2.59e-4 s.
        let t = rayleigh_time(2.5e-3, 1251.0, 1.3043e6, 0.38);
        assert!((t / 2.59e-4 - 1.0).abs() < 5e-3, "{t}");
    }

    #[test]
    fn rotational_limit_of_the_settle_case_has_the_closed_form_and_does_not_bind() {
        use crate::bulk::state::{Setup, Species};
        use crate::contact::{Material, Rolling};
        // perf-settle CASE.md: r = 2.5 mm, ρ = 1251, G = 1.3043e6, ν = 0.38, Hertz–Mindlin.
        let material = Material::from_shear_modulus(1.3043e6, 0.38, 1251.0);
        let law = ContactLaw::hertz_mindlin(0.4, 0.55, Rolling::default());
        let sys = System::new(Setup {
            species: vec![Species {
                radius_m: 2.5e-3,
                material,
            }],
            particle_law: law,
            wall_law: law,
            gravity: glam::DVec3::ZERO,
            time_step_s: f64::NAN,
            skin_m: 1e-3,
        });
        let l = limits(&sys, 0.05, BULK_SAFETY);
        // Pair: R* = r/2, δ = 0.05 R*, G* = G/(2(2 − ν)); k_t = 8G*√(R*δ) (Mindlin);
        // ω² = 12 k_t r²/((2/5) m r²), m = ρ(4/3)πr³ = 8.1878e-5 kg.
        let (r_star, m): (f64, f64) = (
            1.25e-3,
            1251.0 * 4.0 / 3.0 * std::f64::consts::PI * 2.5e-3_f64.powi(3),
        );
        let g_star = 1.3043e6 / (2.0 * (2.0 - 0.38));
        let k_t = 8.0 * g_star * (r_star * 0.05 * r_star).sqrt();
        let want = 2.0 / (12.0 * k_t / (0.4 * m)).sqrt();
        assert!(
            (l.rotational_s / want - 1.0).abs() < 1e-9,
            "{} vs {want}",
            l.rotational_s
        );
        assert!((m / 8.1878e-5 - 1.0).abs() < 1e-4);
        // ≈ 1.1e-4 s: above the case's fixed 5e-5 s and the other two limits (5.8e-5 s).
        assert!(
            l.rotational_s > 1.0e-4 && l.rotational_s < 1.2e-4,
            "{}",
            l.rotational_s
        );
        let others = (RAYLEIGH_FRACTION * l.rayleigh_s).min(BULK_SAFETY * l.critical_s);
        assert_eq!(l.allowed_s, others);
    }
}
