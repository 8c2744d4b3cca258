//! The contact law, assembled from slots (normal, damping, tangential, rolling,
//! and the cohesion add-ons capillary and bond), after LIGGGHTS' granular pair
//! style. [`evaluate`] is the force law of the crate: the two-particle drivers and
//! the bulk solver call it; [`batch`] runs its Hertz–Mindlin total-displacement
//! case over vector lanes with the same operations (and bits) for the bulk solver.

pub mod batch;
pub mod bond;
pub mod capillary;
pub mod damping;
pub mod mixing;
pub mod normal;
pub mod rolling;
pub mod state;
pub mod tangential;

use glam::DVec3;
use serde::{Deserialize, Serialize};

pub use bond::{BondLoad, ParallelBond};
pub use capillary::Capillary;
pub use damping::{Damping, DampingConstants, DampingLaw};
pub use mixing::{Body, Material, PairParams};
pub use normal::{NormalConstants, NormalLaw, NormalResponse};
pub use rolling::{Rolling, RollingInput, RollingModel};
pub use state::{Branch, CohesionHistory, ContactState, NormalHistory, SavedContact};
pub use tangential::{FrictionLimit, Tangential, TangentialModel, TangentialSpring};

/// A complete contact law.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContactLaw {
    /// Normal slot (EEPA adhesion lives here: it shares the plastic history).
    pub normal: NormalLaw,
    /// Damping slot.
    pub damping: Damping,
    /// Tangential slot.
    pub tangential: Tangential,
    /// Rolling slot.
    pub rolling: Rolling,
    /// Cohesion add-on: capillary liquid bridges (off when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub capillary: Option<Capillary>,
    /// Cohesion add-on: breakable parallel bonds (off when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bond: Option<ParallelBond>,
}

/// Relative motion at a contact, from body i's point of view.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Kinematics {
    /// Overlap δ [m] (> 0 in contact).
    pub overlap: f64,
    /// dδ/dt [m/s] (> 0 approaching).
    pub overlap_rate: f64,
    /// Unit normal from i to j.
    pub normal: DVec3,
    /// Tangential relative velocity of i with respect to j at the contact point [m/s].
    pub tangential_velocity: DVec3,
    /// ω_i − ω_j [rad/s].
    pub relative_angular_velocity: DVec3,
}

impl Kinematics {
    /// Kinematics of two spheres touching with overlap δ along the unit normal `n`
    /// (i to j), from the relative centre velocity `dv` = v_i − v_j and the lever
    /// sum `wr` = R_i ω_i + R_j ω_j (lever arm = radius): the contact-point velocity
    /// v_i + ω_i × (R_i n) − v_j − ω_j × (−R_j n) is dv + wr × n, one cross product.
    #[inline(always)]
    pub fn of_spheres(overlap: f64, n: DVec3, dv: DVec3, wr: DVec3, omega_rel: DVec3) -> Self {
        let vc = dv + wr.cross(n);
        let rate = vc.dot(n);
        Self {
            overlap,
            overlap_rate: rate,
            normal: n,
            tangential_velocity: vc - n * rate,
            relative_angular_velocity: omega_rel,
        }
    }
}

/// Forces of one contact evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ContactForce {
    /// Total normal force [N], > 0 repulsive (after damping and `limit_force`).
    pub normal: f64,
    /// Hysteretic part, f0 included [N].
    pub hysteretic: f64,
    /// Normal damping part [N].
    pub damping: f64,
    /// Tangential force on body i [N].
    pub tangential: DVec3,
    /// Rolling torque on body i [N·m].
    pub rolling_torque: DVec3,
    /// Active branch.
    pub branch: Option<Branch>,
    /// Whether the tangential spring slid.
    pub sliding: bool,
    /// Normal force of the cohesion add-ons [N] (bridge < 0, bond either sign),
    /// included in `normal`.
    pub cohesion: f64,
}

/// Constants of one pair under one law, computed when the contact is created.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LawConstants {
    /// Pair mixing result.
    pub pair: PairParams,
    /// Normal-law constants.
    pub normal: NormalConstants,
    /// Normal damping of the pair.
    pub damping_normal: DampingConstants,
    /// Tangential damping of the pair.
    pub damping_tangential: DampingConstants,
    /// 8G*√R* of Mindlin's k_t [N/m^1.5] ([`Tangential::mindlin_prefactor`]).
    pub mindlin_prefactor: f64,
}

impl ContactLaw {
    /// Hertz–Mindlin as LIGGGHTS `hertz tangential history` and YADE's Mindlin law
    /// build it: Hertz normal force, Mindlin no-slip k_t (none when μ = 0), Tsuji
    /// damping in both directions from restitution `e` (Tsuji et al. 1992), Coulomb
    /// μ|F_n| on the total normal force, the incremental spring, no add-ons.
    pub fn hertz_mindlin(e: f64, mu: f64, rolling: Rolling) -> Self {
        Self {
            normal: NormalLaw::Hertz(normal::Hertz {
                k1: normal::Stiffness::FromModulus,
            }),
            damping: Damping {
                normal: DampingLaw::HertzTsuji,
                tangential: DampingLaw::HertzTsuji,
                restitution: e,
                ..Default::default()
            },
            tangential: Tangential {
                model: if mu > 0.0 {
                    TangentialModel::Mindlin
                } else {
                    TangentialModel::None
                },
                friction: mu,
                stiffness_factor: 0.0,
                friction_limit: FrictionLimit::TotalNormal,
                spring: TangentialSpring::Incremental,
            },
            rolling,
            capillary: None,
            bond: None,
        }
    }

    /// True when a cohesion add-on (capillary, bond) may load a pair while apart.
    #[inline]
    pub fn is_cohesive(&self) -> bool {
        self.capillary.is_some() || self.bond.is_some()
    }

    /// Largest surface gap at which the law can still load a pair [m]: the
    /// capillary rupture distance, the tensile stretch of a bond, 0 without
    /// add-ons. The neighbour list keeps pairs up to skin + reach.
    pub fn reach(&self) -> f64 {
        let cap = self.capillary.map_or(0.0, |c| c.rupture_distance());
        let bond = self
            .bond
            .map_or(0.0, |b| b.formation_gap_m + b.tensile_stretch());
        cap.max(bond)
    }

    /// Mixes the pair and derives the law constants.
    pub fn constants(&self, pair: PairParams) -> LawConstants {
        let normal = self.normal.constants(&pair);
        let d = &self.damping;
        LawConstants {
            pair,
            normal,
            damping_normal: d.normal.constants(d, pair.m_star, normal.k1),
            damping_tangential: d.tangential.constants(d, pair.m_star, normal.k1),
            mindlin_prefactor: Tangential::mindlin_prefactor(pair.g_star, pair.r_star),
        }
    }
}

/// Normal load for the Coulomb limit, by policy.
#[inline]
fn friction_load(policy: FrictionLimit, total: f64, r: &NormalResponse, overlap: f64) -> f64 {
    match policy {
        FrictionLimit::TotalNormal => total.abs(),
        FrictionLimit::Thakur => {
            (r.force - r.f0 + r.k_adh * normal::pow_n(overlap, r.adhesion_exponent)).abs()
        }
    }
}

/// Evaluates the contact law. Pure apart from the contact `state` and the add-ons'
/// `cohesion` history; no I/O. `cohesion` is `None` when the law has no add-on (the
/// bulk solver then keeps no add-on history); a cohesive law given `None` loads
/// the contact alone. When `overlap ≤ 0` the surfaces are apart: the contact
/// history is reset and only a bridge or a bond may still act.
#[inline]
pub fn evaluate(
    law: &ContactLaw,
    k: &LawConstants,
    kin: &Kinematics,
    state: &mut ContactState,
    cohesion: Option<&mut CohesionHistory>,
    dt: f64,
) -> ContactForce {
    let cohesion = cohesion.filter(|_| law.is_cohesive());
    if kin.overlap <= 0.0 {
        if let Some(h) = cohesion {
            return apart(law, k, kin, state, h, dt);
        }
        state.reset();
        return ContactForce {
            branch: Some(Branch::Separated),
            ..Default::default()
        };
    }
    let r = law
        .normal
        .respond(&k.normal, &k.pair, kin.overlap, &mut state.normal);
    let d = &law.damping;
    let gamma_n = k.damping_normal.coefficient(r.tangent_stiffness);
    let damping = gamma_n * kin.overlap_rate;
    let mut normal = r.force + damping;
    if d.limit_force && normal < 0.0 && r.k_adh == 0.0 && r.f0 == 0.0 {
        normal = 0.0;
    }
    let t = &law.tangential;
    let mut tangential = DVec3::ZERO;
    let mut sliding = false;
    // One k_t for the tangential and rolling slots.
    let k_t = if t.model != TangentialModel::None || law.rolling.model != RollingModel::None {
        t.stiffness(k.mindlin_prefactor, kin.overlap, r.tangent_stiffness)
    } else {
        0.0
    };
    if t.model != TangentialModel::None {
        let limit = t.friction * friction_load(t.friction_limit, normal, &r, kin.overlap);
        let (n, v_t) = (kin.normal, kin.tangential_velocity);
        (tangential, sliding) = match t.spring {
            TangentialSpring::Incremental => {
                let slid = t.update_spring(&mut state.shear_spring, n, v_t, k_t, dt, limit);
                (state.shear_spring, slid)
            }
            TangentialSpring::TotalDisplacement => {
                Tangential::update_displacement(&mut state.shear_spring, n, v_t, k_t, dt, limit)
            }
        };
        if !sliding {
            let gamma_t = k.damping_tangential.coefficient(k_t);
            tangential -= gamma_t * v_t;
            // The incremental spring caps the damped force too; LIGGGHTS caps only
            // the spring part (`tangential_model_history.h`).
            let length2 = tangential.length_squared();
            if t.spring == TangentialSpring::Incremental && length2 > limit * limit {
                tangential *= limit / length2.sqrt();
            }
        }
    }
    let rolling_torque = if law.rolling.model == RollingModel::None {
        DVec3::ZERO
    } else {
        let input = RollingInput {
            omega_rel: kin.relative_angular_velocity,
            normal: kin.normal,
            elastic_load: r.force,
            k1_overlap: k.normal.k1 * kin.overlap,
            total_load: normal,
            k_t,
            r_star: k.pair.r_star,
        };
        law.rolling.torque(&mut state.rolling_torque, &input, dt)
    };
    let mut cohesion_normal = 0.0;
    if let Some(h) = cohesion {
        // Added after the Coulomb limit: the friction load is the contact's own.
        let (c, shear) = cohesion_loads(law, k, kin, h, dt);
        cohesion_normal = c;
        normal += c;
        tangential += shear;
    }
    ContactForce {
        normal,
        hysteretic: r.force,
        damping,
        tangential,
        rolling_torque,
        branch: Some(r.branch),
        sliding,
        cohesion: cohesion_normal,
    }
}

/// Surfaces apart under a cohesive law: the contact history is forgotten, a
/// bridge (up to its rupture distance) or an intact bond still loads the pair.
fn apart(
    law: &ContactLaw,
    k: &LawConstants,
    kin: &Kinematics,
    state: &mut ContactState,
    cohesion: &mut CohesionHistory,
    dt: f64,
) -> ContactForce {
    state.reset();
    let (normal, tangential) = cohesion_loads(law, k, kin, cohesion, dt);
    ContactForce {
        normal,
        tangential,
        branch: Some(Branch::Separated),
        cohesion: normal,
        ..Default::default()
    }
}

/// Normal force (> 0 repulsive) and shear force on i of the cohesion add-ons,
/// updating their history: a bridge forms at contact (δ > 0) and ruptures beyond
/// s_rup (`capillary`); an intact bond loads until it breaks (`bond`).
#[inline(never)]
fn cohesion_loads(
    law: &ContactLaw,
    k: &LawConstants,
    kin: &Kinematics,
    h: &mut CohesionHistory,
    dt: f64,
) -> (f64, DVec3) {
    let mut normal = 0.0;
    let mut shear = DVec3::ZERO;
    match &law.capillary {
        Some(c) => {
            if kin.overlap > 0.0 {
                h.bridge = true;
            }
            if h.bridge {
                let s = -kin.overlap;
                if s > c.rupture_distance() {
                    h.bridge = false;
                } else {
                    normal -= c.force(k.pair.r_star, s);
                }
            }
        }
        None => h.bridge = false,
    }
    match &law.bond {
        Some(b) if h.bond => {
            let area = b.area(k.pair.radius_i, k.pair.radius_j);
            let l = b.load(
                area,
                kin.overlap,
                h.bond_overlap0_m,
                kin.normal,
                kin.tangential_velocity,
                &mut h.bond_shear_n,
                dt,
            );
            if l.broke {
                h.bond = false;
                h.bond_overlap0_m = 0.0;
            }
            normal += l.normal;
            shear += l.shear;
        }
        Some(_) => {}
        None => {
            h.bond = false;
            h.bond_shear_n = DVec3::ZERO;
            h.bond_overlap0_m = 0.0;
        }
    }
    (normal, shear)
}

#[cfg(test)]
mod tests {
    use super::normal::{Adhesion, ContactRadius, Eepa, EepaVariant, Luding, Stiffness};
    use super::*;

    fn soil_pair() -> PairParams {
        let m = Material::from_shear_modulus(1.3e6, 0.38, 1251.0);
        let b = Body::Sphere {
            radius_m: 2.5e-3,
            material: m,
        };
        PairParams::mix(&b, &b)
    }

    fn eepa_law(limit: FrictionLimit) -> ContactLaw {
        ContactLaw {
            normal: NormalLaw::Eepa(Eepa {
                variant: EepaVariant::Thakur,
                k1: Stiffness::Given(1.0e5),
                lambda_p: 0.5,
                n: 1.5,
                x: 1.5,
                f0_n: 0.0,
                adhesion: Adhesion::Fixed(4.0e4),
                contact_radius: ContactRadius::Geometric,
            }),
            damping: Damping::default(),
            tangential: Tangential {
                model: TangentialModel::Mindlin,
                friction: 0.5,
                stiffness_factor: 0.0,
                friction_limit: limit,
                spring: TangentialSpring::Incremental,
            },
            rolling: Rolling {
                model: RollingModel::Cdt,
                friction: 0.3,
            },
            capillary: None,
            bond: None,
        }
    }

    /// Drives a contact to δ = 100 µm, back to 40 µm (adhesive branch for these
    /// parameters), then slides it fast: the spring force is capped at μ·load.
    fn sliding_on_adhesive_branch(limit: FrictionLimit) -> (ContactForce, f64) {
        let law = eepa_law(limit);
        let k = law.constants(soil_pair());
        let mut st = ContactState::default();
        let dt = 1e-6;
        let mut f = ContactForce::default();
        let path: Vec<f64> = (1..=100)
            .map(|i| i as f64 * 1e-6)
            .chain((40..100).rev().map(|i| i as f64 * 1e-6))
            .collect();
        for (n, d) in path.iter().enumerate() {
            let last = n + 1 == path.len();
            let kin = Kinematics {
                overlap: *d,
                normal: DVec3::X,
                tangential_velocity: if last {
                    DVec3::new(0.0, 10.0, 0.0)
                } else {
                    DVec3::ZERO
                },
                relative_angular_velocity: DVec3::new(0.0, 0.0, 2.0),
                ..Default::default()
            };
            f = evaluate(&law, &k, &kin, &mut st, None, dt);
        }
        (f, 40e-6)
    }

    #[test]
    fn capillary_bridge_forms_at_contact_ruptures_at_s_rup_and_does_not_re_form_apart() {
        // Hertz soil pair R* = 1.25 mm with a water bridge V = 1e-12 m³ (s_rup = 100 µm).
        let c = Capillary {
            volume_m3: 1e-12,
            surface_tension_n_m: 0.072,
            contact_angle_rad: 0.0,
        };
        let law = ContactLaw {
            capillary: Some(c),
            ..hertz_mindlin(TangentialSpring::Incremental, 0.5)
        };
        let k = law.constants(soil_pair());
        let mut st = (ContactState::default(), CohesionHistory::default());
        let at = |st: &mut (ContactState, CohesionHistory), overlap: f64| {
            let kin = Kinematics {
                overlap,
                normal: DVec3::X,
                ..Default::default()
            };
            evaluate(&law, &k, &kin, &mut st.0, Some(&mut st.1), 1e-6)
        };
        // Apart before any contact: no bridge, no force.
        assert_eq!(at(&mut st, -50e-6).normal, 0.0);
        // In contact: Hertz plus F(0) = 2π(2R*)γ = 2π·2.5e-3·0.072 = 1.131 mN, attractive.
        let f0 = 2.0 * std::f64::consts::PI * 2.5e-3 * 0.072;
        let f = at(&mut st, 1e-6);
        assert!((f.cohesion + f0).abs() < 1e-15, "{f:?}");
        let hertz = k.normal.k1 * 1e-6f64.powf(1.5);
        assert!((f.normal - (hertz - f0)).abs() < 1e-12);
        // Apart at 50 µm: the Willett force, S⁺ = 25e-6·√(2.5e-3/1e-12) = 1.25,
        // F = F0/(1 + 2.625 + 15.625); the contact history is gone, the bridge kept.
        let f = at(&mut st, -50e-6);
        assert!((f.normal + f0 / 19.25).abs() < 1e-15, "{f:?}");
        assert_eq!(st.0.normal.evaluations, 0);
        assert!(st.1.bridge);
        // Beyond s_rup: ruptured; back at 50 µm: still nothing (no re-formation).
        assert_eq!(at(&mut st, -101e-6).normal, 0.0);
        assert!(!st.1.bridge);
        assert_eq!(at(&mut st, -50e-6).normal, 0.0);
        // The next contact forms it again.
        at(&mut st, 1e-7);
        assert!((at(&mut st, -50e-6).normal + f0 / 19.25).abs() < 1e-15);
    }

    #[test]
    fn coulomb_limit_by_policy() {
        // Adhesive branch: f = −k_adh δ^X; total_normal limits with μ|f|, thakur with
        // μ|f_hys + k_adh δ^X| = 0 here (Thakur et al. 2014 eq. 13).
        let (f, d) = sliding_on_adhesive_branch(FrictionLimit::TotalNormal);
        assert_eq!(f.branch, Some(Branch::Adhesive));
        let fa = -4.0e4 * d.powf(1.5);
        assert!((f.normal - fa).abs() < 1e-15 * fa.abs(), "{}", f.normal);
        assert!(f.sliding && (f.tangential.length() - 0.5 * fa.abs()).abs() < 1e-12 * fa.abs());
        let (g, _) = sliding_on_adhesive_branch(FrictionLimit::Thakur);
        assert!(g.sliding && g.tangential.length() < 1e-12);
    }

    #[test]
    fn cdt_rolling_torque_is_mu_r_r_star_load() {
        let (f, _) = sliding_on_adhesive_branch(FrictionLimit::TotalNormal);
        // τ = μr R* |F_n|, opposing ω_rel = +z.
        let expected = 0.3 * 1.25e-3 * f.normal.abs();
        assert!((f.rolling_torque.z + expected).abs() < 1e-12 * expected);
        assert_eq!(f.rolling_torque.x, 0.0);
    }

    #[test]
    fn luding_native_mode_interpolates_k2_with_one_step_lag() {
        // YADE native: k2 = k1 + (kp − k1) δmax/δ_lim with δ_lim = kp/(kp − k1)·φf·a*
        // (yade note §1a). k1 = 1e4, kp = 2e4, φf = 0.01, a* = R = 1 mm → δ_lim = 20 µm.
        let m = Material {
            youngs_modulus_pa: 7e10,
            poisson_ratio: 0.25,
            density_kg_m3: 2500.0,
        };
        let b = Body::Sphere {
            radius_m: 1e-3,
            material: m,
        };
        let pair = PairParams::mix(&b, &b);
        let law = NormalLaw::Luding(Luding {
            k1: 1e4,
            k2: 2e4,
            k_adh: 0.0,
            plasticity_depth: Some(0.01),
        });
        let k = law.constants(&pair);
        let mut h = NormalHistory::default();
        for i in 1..=10 {
            law.respond(&k, &pair, i as f64 * 1e-6, &mut h);
        }
        // First unloading step from δmax = 10 µm: k2 = 1e4 + 1e4·0.5 = 1.5e4;
        // δp was set with the k2 of the last loading step (δmax = 9 µm → k2 = 1.45e4).
        let dp = (1.0 - 1e4 / 1.45e4) * 10e-6;
        let r = law.respond(&k, &pair, 8e-6, &mut h);
        assert_eq!(r.branch, Branch::Unloading);
        assert!((r.force - 1.5e4 * (8e-6 - dp)).abs() < 1e-15, "{}", r.force);
    }

    fn hertz_mindlin(spring: TangentialSpring, friction: f64) -> ContactLaw {
        ContactLaw {
            normal: NormalLaw::Hertz(super::normal::Hertz {
                k1: Stiffness::FromModulus,
            }),
            damping: Damping::default(),
            tangential: Tangential {
                model: TangentialModel::Mindlin,
                friction,
                stiffness_factor: 0.0,
                friction_limit: FrictionLimit::TotalNormal,
                spring,
            },
            rolling: Rolling::default(),
            capillary: None,
            bond: None,
        }
    }

    /// Shears a contact by `steps` × 1 µm at δ1, then lowers the overlap to δ2 with
    /// no tangential motion; returns the tangential force before and after.
    fn shear_then_unload(spring: TangentialSpring, d1: f64, d2: f64) -> (DVec3, DVec3) {
        let law = hertz_mindlin(spring, 10.0);
        let k = law.constants(soil_pair());
        let mut st = ContactState::default();
        let dt = 1e-6;
        let kin = |overlap: f64, vy: f64| Kinematics {
            overlap,
            normal: DVec3::X,
            tangential_velocity: DVec3::new(0.0, vy, 0.0),
            ..Default::default()
        };
        let mut f1 = DVec3::ZERO;
        for _ in 0..5 {
            f1 = evaluate(&law, &k, &kin(d1, 1.0), &mut st, None, dt).tangential;
        }
        let f2 = evaluate(&law, &k, &kin(d2, 0.0), &mut st, None, dt).tangential;
        (f1, f2)
    }

    #[test]
    fn total_displacement_spring_follows_the_mindlin_stiffness_and_incremental_keeps_its_force() {
        // Mindlin k_t = 8G*√(R*δ): after 5 µm of shear at δ1 both springs hold
        // −k_t(δ1)·5 µm. Lowering δ to δ2 at rest: the total-displacement spring
        // (LIGGGHTS `tangential history`) gives −k_t(δ2)·5 µm = F1·√(δ2/δ1); the
        // incremental one (YADE) keeps F1.
        let p = soil_pair();
        let (d1, d2) = (40e-6, 10e-6);
        let kt1 = 8.0 * p.g_star * (p.r_star * d1).sqrt();
        for spring in [
            TangentialSpring::Incremental,
            TangentialSpring::TotalDisplacement,
        ] {
            let (f1, f2) = shear_then_unload(spring, d1, d2);
            assert!(
                (f1.y / (-kt1 * 5e-6) - 1.0).abs() < 1e-12,
                "{spring:?} {f1}"
            );
            let want = match spring {
                TangentialSpring::Incremental => f1.y,
                TangentialSpring::TotalDisplacement => f1.y * (d2 / d1).sqrt(),
            };
            assert!(
                (f2.y / want - 1.0).abs() < 1e-12,
                "{spring:?} {f2} vs {want}"
            );
        }
    }

    #[test]
    fn total_displacement_spring_slides_at_the_coulomb_limit_and_keeps_the_matching_displacement() {
        let law = hertz_mindlin(TangentialSpring::TotalDisplacement, 0.3);
        let k = law.constants(soil_pair());
        let mut st = ContactState::default();
        let kin = Kinematics {
            overlap: 20e-6,
            normal: DVec3::X,
            tangential_velocity: DVec3::new(0.0, 0.0, 5.0),
            ..Default::default()
        };
        let f = evaluate(&law, &k, &kin, &mut st, None, 1e-5);
        let fn_hertz = k.normal.k1 * 20e-6f64.powf(1.5);
        assert!(f.sliding);
        assert!((f.tangential.length() / (0.3 * fn_hertz) - 1.0).abs() < 1e-12);
        let kt = 8.0 * k.pair.g_star * (k.pair.r_star * 20e-6).sqrt();
        assert!((st.shear_spring + f.tangential / kt).length() < 1e-18);
    }
}
