//! Edinburgh Elasto-Plastic Adhesion (EEPA) normal law.
//!
//! Branches (Thakur et al. 2014, Granular Matter 16:383, eqs. 1–3; Morrissey 2013):
//! * loading:       f = f0 + k1 δⁿ               if k2(δⁿ − δpⁿ) ≥ k1 δⁿ
//! * un/reloading:  f = f0 + k2(δⁿ − δpⁿ)        if k1 δⁿ > k2(δⁿ − δpⁿ) > −k_adh δ^X
//! * adhesive:      f = f0 − k_adh δ^X           otherwise
//!
//! with k2 = k1/(1 − λp) and δp = λp^(1/n) δmax on the virgin curve. With a
//! surface energy Δγ, k_adh follows from the pull-off force f_min = (3/2)πΔγa
//! (Morrissey 2013), a being a contact radius at the plastic overlap.
//!
//! The two variants are documented sets of choices; each choice is one method of
//! [`EepaVariant`] so that a quirk lives in exactly one place.

use serde::{Deserialize, Serialize};

use super::{NormalConstants, NormalResponse, Stiffness, pow_inv_n, pow_n};
use crate::contact::mixing::PairParams;
use crate::contact::state::{Branch, NormalHistory};

/// Iteration cap of the reload-from-adhesive fixed point (LIGGGHTS loops without
/// a cap; a public fork documents a hang there and caps it).
const MAX_RELOAD_ITERATIONS: usize = 64;

/// The named variants of EEPA.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EepaVariant {
    /// Exactly LIGGGHTS 3.8.0 `edinburgh` / `edinburgh/stiffness`
    /// (`src/normal_model_edinburgh.h`, as verified by running the Debian package).
    Liggghts,
    /// As published by Thakur et al. (2014) and Morrissey (2013).
    Thakur,
}

/// How the adhesive stiffness is obtained.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Adhesion {
    /// k_adh from the surface energy Δγ [J/m²] through f_min = (3/2)πΔγa.
    SurfaceEnergy(f64),
    /// k_adh given [N/m^X] (LIGGGHTS `fixKc on`; Thakur 2014 Table 1).
    Fixed(f64),
}

/// Contact radius a at the plastic overlap, entering f_min = (3/2)πΔγa.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ContactRadius {
    /// Radius of the circle where the two undeformed spheres intersect at
    /// centre distance Ri + Rj − δp (LIGGGHTS); against a plane a² = 2Riδp − δp².
    Geometric,
    /// Hertz contact radius a = √(R* δp).
    Hertz,
}

/// EEPA parameters (SI units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Eepa {
    /// Variant.
    pub variant: EepaVariant,
    /// Loading stiffness k1 [N/mⁿ] or its derivation from E*.
    pub k1: Stiffness,
    /// Contact plasticity ratio λp = 1 − k1/k2, in [0, 1).
    pub lambda_p: f64,
    /// Loading/unloading exponent n > 0.
    pub n: f64,
    /// Adhesive exponent X > 0.
    pub x: f64,
    /// Constant pull-off force f0 [N]; negative is attractive.
    pub f0_n: f64,
    /// Adhesion source.
    pub adhesion: Adhesion,
    /// Contact radius definition (the `liggghts` variant is always geometric).
    pub contact_radius: ContactRadius,
}

/// Outcome of one pass through the branch selection.
enum Pass {
    /// (f_hys, branch, k_adh, whether k_adh is the surface-energy value at the
    /// final δp and its contact radius: `NormalHistory::k_adh_current`).
    Done(f64, Branch, f64, bool),
    /// Reloading from below the adhesive curve: the plastic overlap was lowered.
    Lowered,
}

impl EepaVariant {
    /// k1 from E* when not given. LIGGGHTS: 2E*R* for n = 1 exactly, else the
    /// Hertz prefactor (4/3)E*√R* whatever n is (note §1.2). Thakur: (4/3)E*R*^(2−n),
    /// the dimensionally consistent form of Morrissey's thesis / LAMMPS `epa_nonlinear`.
    pub fn k1_from_modulus(self, n: f64, pair: &PairParams) -> f64 {
        match self {
            EepaVariant::Liggghts if n == 1.0 => 2.0 * pair.e_star * pair.r_star,
            EepaVariant::Liggghts => 4.0 / 3.0 * pair.e_star * pair.r_star.sqrt(),
            EepaVariant::Thakur => 4.0 / 3.0 * pair.e_star * pair.r_star.powf(2.0 - n),
        }
    }

    /// Contact radius at the plastic overlap δp. LIGGGHTS sets the wall's radius
    /// to 0 and d = Ri, which gives a = 0: no surface-energy adhesion at walls.
    pub fn contact_radius(self, choice: ContactRadius, pair: &PairParams, dp: f64) -> f64 {
        match (self, choice, pair.radius_j) {
            (EepaVariant::Liggghts, _, None) => 0.0,
            (_, ContactRadius::Hertz, _) => (pair.r_star * dp).sqrt(),
            (_, ContactRadius::Geometric, Some(rj)) => {
                sphere_intersection_radius(pair.radius_i, rj, dp)
            }
            (_, ContactRadius::Geometric, None) => {
                (2.0 * pair.radius_i * dp - dp * dp).max(0.0).sqrt()
            }
        }
    }

    /// Adhesive stiffness from Δγ at the current δp (`None`: the k2 line never
    /// reaches the pull-off force, so there is no adhesive branch).
    ///
    /// LIGGGHTS: magnitude f_min = 1.5πΔγa, capped at ½k2δpⁿ with δ_min = ½δp;
    /// δ_min = (δpⁿ − f_min/k2)^(1/n); k_adh = f_min/δ_min^X; f0 ignored.
    /// Thakur/Morrissey: total f_min = −1.5πΔγa, δ_min = [δpⁿ + (f_min − f0)/k2]^(1/n),
    /// k_adh = (f0 − f_min)/δ_min^X; no cap.
    pub fn k_adh_from_surface_energy(
        self,
        e: &Eepa,
        k: &NormalConstants,
        a: f64,
        dp: f64,
        dgamma: f64,
    ) -> Option<f64> {
        let dpn = pow_n(dp, k.n);
        let f_min = 1.5 * std::f64::consts::PI * dgamma * a;
        match self {
            EepaVariant::Liggghts => {
                let (f_min, d_min) = if f_min > 0.5 * k.k2 * dpn {
                    (0.5 * k.k2 * dpn, 0.5 * dp)
                } else {
                    (f_min, pow_inv_n(dpn - f_min / k.k2, k.n))
                };
                Some(if d_min > 0.0 {
                    f_min / pow_n(d_min, e.x)
                } else {
                    0.0
                })
            }
            EepaVariant::Thakur => {
                let depth = e.f0_n + f_min; // f0 − f_min(total), f_min(total) = −magnitude
                if depth <= 0.0 {
                    return Some(0.0);
                }
                let base = dpn - depth / k.k2;
                (base > 0.0).then(|| depth / pow_n(pow_inv_n(base, k.n), e.x))
            }
        }
    }

    /// Whether the contact radius follows δp when δp is lowered by a reload from
    /// the adhesive branch (LIGGGHTS keeps the radius of the evaluation's start).
    fn radius_follows_lowered_plastic_overlap(self) -> bool {
        matches!(self, EepaVariant::Thakur)
    }
}

/// The contact radius of an evaluation: at the δp it was fixed for, computed at
/// most once and only when asked.
struct ContactRadiusAt {
    plastic_overlap: f64,
    radius: Option<f64>,
}

impl ContactRadiusAt {
    fn radius(&mut self, e: &Eepa, pair: &PairParams) -> f64 {
        let dp = self.plastic_overlap;
        *self
            .radius
            .get_or_insert_with(|| e.variant.contact_radius(e.contact_radius, pair, dp))
    }
}

/// Radius of the intersection circle of two spheres whose centres are
/// d = ri + rj − δ apart: a² = ri² − [(d² − rj² + ri²)/(2d)]².
pub fn sphere_intersection_radius(ri: f64, rj: f64, overlap: f64) -> f64 {
    let d = ri + rj - overlap;
    let s = (d * d - rj * rj + ri * ri) / (2.0 * d);
    (ri * ri - s * s).max(0.0).sqrt()
}

impl Eepa {
    /// k1, k2 = k1/(1 − λp) and n for one pair.
    pub fn constants(&self, pair: &PairParams) -> NormalConstants {
        let k1 = match self.k1 {
            Stiffness::Given(k) => k,
            Stiffness::FromModulus => self.variant.k1_from_modulus(self.n, pair),
        };
        // LIGGGHTS: k2 = UnloadingStiffness·k1 with UnloadingStiffness = 1/(1 − λp).
        NormalConstants {
            k1,
            k2: k1 / (1.0 - self.lambda_p),
            n: self.n,
            plastic_ratio: self.plastic_ratio(),
        }
    }

    /// δp/δmax on the virgin curve, λp^(1/n) (note §1.2).
    fn plastic_ratio(&self) -> f64 {
        self.lambda_p.powf(1.0 / self.n)
    }

    /// Force at overlap δ > 0, updating the history.
    #[inline]
    pub fn respond(
        &self,
        k: &NormalConstants,
        pair: &PairParams,
        overlap: f64,
        h: &mut NormalHistory,
    ) -> NormalResponse {
        let (f_hys, branch, k_adh) = match (self.variant, self.adhesion) {
            (EepaVariant::Liggghts, Adhesion::Fixed(k_adh)) => {
                self.fixed_kc_liggghts(k, overlap, h, k_adh)
            }
            _ => self.plastic_overlap_law(k, pair, overlap, h),
        };
        h.k_adh = k_adh;
        NormalResponse {
            force: f_hys + self.f0_n,
            f0: self.f0_n,
            branch,
            k_adh,
            adhesion_exponent: self.x,
            tangent_stiffness: k.n * k.k1 * pow_n(overlap, k.n - 1.0),
        }
    }

    /// The law driven by the plastic overlap δp (LIGGGHTS default `fixKc off`,
    /// and both adhesion sources of the Thakur variant). Returns (f_hys, branch, k_adh).
    fn plastic_overlap_law(
        &self,
        k: &NormalConstants,
        pair: &PairParams,
        d: f64,
        h: &mut NormalHistory,
    ) -> (f64, Branch, f64) {
        // Step 1 (note §1.4): δp ← max(δp, λp^(1/n) δ). A new δp needs a new k_adh.
        let dp = h.plastic_overlap.max(k.plastic_ratio * d);
        h.k_adh_current &= dp == h.plastic_overlap;
        h.plastic_overlap = dp;
        // The contact radius at this δp, taken only if the k2 branch needs k_adh
        // (not on the loading branch).
        let mut a = ContactRadiusAt {
            plastic_overlap: h.plastic_overlap,
            radius: None,
        };
        let mut result = (0.0, Branch::Loading, 0.0);
        for _ in 0..MAX_RELOAD_ITERATIONS {
            match self.select_branch(k, pair, d, h, &mut a) {
                Pass::Done(f, b, kadh, current) => {
                    result = (f, b, kadh);
                    h.k_adh_current = current;
                    break;
                }
                Pass::Lowered => {
                    h.k_adh_current = false;
                    if self.variant.radius_follows_lowered_plastic_overlap() {
                        a = ContactRadiusAt {
                            plastic_overlap: h.plastic_overlap,
                            radius: None,
                        };
                    }
                    result = self.unloading_value(k, d, h);
                }
            }
        }
        let previous_max = h.max_overlap;
        if k.plastic_ratio > 0.0 {
            h.max_overlap = h.plastic_overlap / k.plastic_ratio;
        } else {
            h.max_overlap = h.max_overlap.max(d);
        }
        result.1 = self.branch_label(k, result.1, d, previous_max, h);
        result
    }

    /// Reviewer-facing branch label. The force is untouched: on the virgin curve
    /// LIGGGHTS sometimes takes the k2 path through round-off (note §1.4 step 4),
    /// and with λp = 0 every point passes the loading test; both are labelled by
    /// whether δ is a new maximum.
    fn branch_label(
        &self,
        k: &NormalConstants,
        b: Branch,
        d: f64,
        previous_max: f64,
        h: &NormalHistory,
    ) -> Branch {
        match b {
            Branch::Adhesive | Branch::Separated => b,
            _ if self.lambda_p == 0.0 => {
                if d >= previous_max {
                    Branch::Loading
                } else {
                    Branch::k2_branch(d, h.prev_overlap)
                }
            }
            _ if k.plastic_ratio * d >= h.plastic_overlap * (1.0 - 1e-12) => Branch::Loading,
            _ => b,
        }
    }

    fn unloading_value(
        &self,
        k: &NormalConstants,
        d: f64,
        h: &NormalHistory,
    ) -> (f64, Branch, f64) {
        let f = k.k2 * (pow_n(d, k.n) - pow_n(h.plastic_overlap, k.n));
        (f, Branch::k2_branch(d, h.prev_overlap), h.k_adh)
    }

    /// One pass of steps 3–5 of note §1.4.
    fn select_branch(
        &self,
        k: &NormalConstants,
        pair: &PairParams,
        d: f64,
        h: &mut NormalHistory,
        a: &mut ContactRadiusAt,
    ) -> Pass {
        let dn = pow_n(d, k.n);
        let f_unload = k.k2 * (dn - pow_n(h.plastic_overlap, k.n));
        let f_load = k.k1 * dn;
        if f_unload >= f_load {
            return Pass::Done(f_load, Branch::Loading, 0.0, false);
        }
        // The surface-energy k_adh depends on δp and the contact radius only: the
        // last evaluation's value while both stay.
        let (k_adh, current) = match self.adhesion {
            Adhesion::Fixed(k_adh) => (Some(k_adh), false),
            Adhesion::SurfaceEnergy(_) if h.k_adh_current => (Some(h.k_adh), true),
            Adhesion::SurfaceEnergy(dg) => {
                let at_dp = a.plastic_overlap == h.plastic_overlap;
                let a = a.radius(self, pair);
                let k_adh =
                    self.variant
                        .k_adh_from_surface_energy(self, k, a, h.plastic_overlap, dg);
                (k_adh, at_dp && k_adh.is_some())
            }
        };
        let Some(k_adh) = k_adh else {
            return Pass::Done(f_unload, Branch::k2_branch(d, h.prev_overlap), 0.0, false);
        };
        let f_adh = -k_adh * pow_n(d, self.x);
        if f_unload > f_adh {
            return Pass::Done(
                f_unload,
                Branch::k2_branch(d, h.prev_overlap),
                k_adh,
                current,
            );
        }
        if d > h.prev_overlap {
            // Reloading from the adhesive branch: the new k2 line passes through the
            // previous adhesive point, δpⁿ = δ_oldⁿ + (k_adh/k2) δ_old^X (Thakur 2014 §2.2;
            // LIGGGHTS note §1.4 step 5).
            let prev = h.prev_overlap;
            h.plastic_overlap =
                pow_inv_n(pow_n(prev, k.n) + k_adh / k.k2 * pow_n(prev, self.x), k.n);
            return Pass::Lowered;
        }
        Pass::Done(f_adh, Branch::Adhesive, k_adh, current)
    }

    /// LIGGGHTS `fixKc on`: constant k_adh, history holds δmax, and on the adhesive
    /// branch δmax = ((k2 + k_adh)/(k2 − k1)) δ (exact only for n = X = 1; note §1.5).
    fn fixed_kc_liggghts(
        &self,
        k: &NormalConstants,
        d: f64,
        h: &mut NormalHistory,
        k_adh: f64,
    ) -> (f64, Branch, f64) {
        h.max_overlap = h.max_overlap.max(d);
        let dn = pow_n(d, k.n);
        let dmn = pow_n(h.max_overlap, k.n);
        let f_unload = k.k2 * (dn - dmn) + k.k1 * dmn;
        h.plastic_overlap = pow_inv_n((k.k2 - k.k1) / k.k2 * dmn, k.n);
        if f_unload >= k.k1 * dn {
            return (k.k1 * dn, Branch::Loading, k_adh);
        }
        let f_adh = -k_adh * pow_n(d, self.x);
        if f_unload > f_adh {
            return (f_unload, Branch::k2_branch(d, h.prev_overlap), k_adh);
        }
        h.max_overlap = (k.k2 + k_adh) / (k.k2 - k.k1) * d;
        (f_adh, Branch::Adhesive, k_adh)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::mixing::{Body, Material, PairParams};
    use crate::contact::normal::NormalLaw;

    /// The LIGGGHTS-verified fixture of the literature note §1.9.
    fn fixture(variant: EepaVariant) -> (Eepa, PairParams) {
        let mat = Material {
            youngs_modulus_pa: 1e7,
            poisson_ratio: 0.3,
            density_kg_m3: 2600.0,
        };
        let b = Body::Sphere {
            radius_m: 1e-3,
            material: mat,
        };
        let e = Eepa {
            variant,
            k1: Stiffness::FromModulus,
            lambda_p: 0.543,
            n: 1.5,
            x: 1.5,
            f0_n: 0.0,
            adhesion: Adhesion::SurfaceEnergy(7.32),
            contact_radius: ContactRadius::Geometric,
        };
        (e, PairParams::mix(&b, &b))
    }

    #[test]
    fn liggghts_fixture_k1_and_peak_force() {
        let (e, p) = fixture(EepaVariant::Liggghts);
        let k = e.constants(&p);
        // note §1.9: k1 = 1.63815e5 N/m^1.5, k2 = 3.58459e5 N/m^1.5 (UnloadingStiffness 2.1882).
        assert!((k.k1 / 1.63815e5 - 1.0).abs() < 5e-6, "{}", k.k1);
        assert!((k.k2 / 3.58459e5 - 1.0).abs() < 5e-5, "{}", k.k2);
        let mut h = NormalHistory::default();
        let r = e.respond(&k, &p, 20e-6, &mut h);
        assert_eq!(r.branch, Branch::Loading);
        assert!((r.force / 1.4652e-2 - 1.0).abs() < 5e-5);
    }

    /// A load–unload–reload path [m]: loading to 20 µm, unloading just into the
    /// adhesive branch and reloading from it (δp lowered a little: LIGGGHTS's pull-off
    /// cap inactive), then deep into it and back (lowered a lot: capped), cycles at a
    /// fixed δp, loading to 30 µm and unloading to near separation.
    fn cyclic_path() -> Vec<f64> {
        let ramp =
            |a: f64, b: f64, n: usize| (1..=n).map(move |i| a + (b - a) * i as f64 / n as f64);
        let mut path: Vec<f64> = ramp(0.0, 20e-6, 40).collect();
        path.extend(ramp(20e-6, 9e-6, 30));
        path.extend(ramp(9e-6, 14e-6, 15));
        path.extend(ramp(14e-6, 4e-6, 30));
        path.extend(ramp(4e-6, 12e-6, 20));
        for _ in 0..3 {
            path.extend(ramp(12e-6, 6e-6, 15));
            path.extend(ramp(6e-6, 12e-6, 15));
        }
        path.extend(ramp(12e-6, 30e-6, 30));
        path.extend(ramp(30e-6, 0.5e-6, 60));
        path
    }

    #[test]
    fn the_reused_k_adh_gives_the_bits_of_the_recomputed_one() {
        let cases = [
            (EepaVariant::Liggghts, 1.5, 0.0),
            (EepaVariant::Liggghts, 1.75, 0.0),
            (EepaVariant::Thakur, 1.5, -1e-3),
            (EepaVariant::Thakur, 1.75, 0.0),
        ];
        for (variant, x, f0_n) in cases {
            let (mut e, p) = fixture(variant);
            (e.x, e.f0_n) = (x, f0_n);
            let law = NormalLaw::Eepa(e);
            let k = law.constants(&p);
            let (mut cached, mut fresh) = (NormalHistory::default(), NormalHistory::default());
            let (mut reused, mut adhesive, mut lowered) = (0, 0, 0);
            for d in cyclic_path() {
                // The reference recomputes k_adh at every evaluation.
                fresh.k_adh_current = false;
                reused += usize::from(cached.k_adh_current);
                let dp = fresh.plastic_overlap;
                let a = law.respond(&k, &p, d, &mut cached);
                let b = law.respond(&k, &p, d, &mut fresh);
                assert_eq!(
                    a.force.to_bits(),
                    b.force.to_bits(),
                    "{variant:?} X {x}, δ {d}"
                );
                assert_eq!((a.branch, a.k_adh.to_bits()), (b.branch, b.k_adh.to_bits()));
                // Every physical field (the flag, a cache, is left out of `==`).
                assert_eq!(cached, fresh, "{variant:?} X {x}, δ {d}");
                adhesive += usize::from(a.branch == Branch::Adhesive);
                lowered += usize::from(fresh.plastic_overlap < dp);
            }
            // The path takes every route of the cache: reuse, adhesion, a lowered δp.
            assert!(
                reused > 60 && adhesive > 5 && lowered > 0,
                "{reused} {adhesive} {lowered}"
            );
        }
    }

    #[test]
    fn intersection_radius_of_equal_spheres() {
        // a² = Rδ − δ²/4 for equal spheres (note §1.4 step 2).
        let (r, d) = (1e-3, 13.312e-6);
        let a = sphere_intersection_radius(r, r, d);
        assert!((a * a - (r * d - d * d / 4.0)).abs() < 1e-18);
    }
}
