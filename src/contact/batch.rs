//! Hertz–Mindlin with the total-displacement spring (the law LIGGGHTS runs as
//! `model hertz tangential history`), evaluated for a batch of contacts at once.
//!
//! [`super::evaluate`] takes one contact at a time through its roots, divisions
//! and branches. Here each step of the law is one short, branch-free loop over
//! [`LANES`] contacts held as a structure of arrays, which the compiler vectorises
//! (four lanes per instruction with AVX2, chosen at run time; without vectors the
//! batch was measured no faster, docs/bulk.md). It performs the same floating-point
//! operations in the same order as [`super::evaluate`] (rustc never contracts to
//! FMA), so the results are the same bits (tested below against `evaluate` itself).

use glam::DVec3;

use super::{
    ContactLaw, ContactState, DampingConstants, FrictionLimit, Kinematics, LawConstants, NormalLaw,
    RollingModel, TangentialModel, TangentialSpring,
};

/// Contacts per batch.
pub const LANES: usize = 16;

/// True when `law` is the one this module evaluates: Hertz normal force, Mindlin
/// k_t with the total-displacement spring, Coulomb on the total normal force, no
/// rolling resistance, no add-ons (damping may be any stiffness-root or constant law).
pub fn batchable(law: &ContactLaw) -> bool {
    let t = &law.tangential;
    matches!(law.normal, NormalLaw::Hertz(_))
        && t.model == TangentialModel::Mindlin
        && t.spring == TangentialSpring::TotalDisplacement
        && t.friction_limit == FrictionLimit::TotalNormal
        && law.rolling.model == RollingModel::None
        && !law.is_cohesive()
}

/// What a sphere–sphere contact brings to the batch: the centre-to-centre vector
/// d = x_j − x_i [m] and |d|², the radius sum [m], v_i − v_j [m/s] and
/// R_i ω_i + R_j ω_j [m/s] (the inputs of [`Kinematics::of_spheres`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geometry {
    /// x_j − x_i [m].
    pub d: DVec3,
    /// |d|² [m²] (below `sum`²: the spheres touch).
    pub dist2: f64,
    /// R_i + R_j [m].
    pub sum: f64,
    /// v_i − v_j [m/s].
    pub dv: DVec3,
    /// R_i ω_i + R_j ω_j [m/s].
    pub wr: DVec3,
}

/// Up to [`LANES`] touching sphere–sphere contacts, one lane each. Unused lanes hold
/// harmless values and are ignored.
#[derive(Debug, Clone)]
pub struct Batch {
    /// Contacts in the batch.
    len: usize,
    /// Geometry inputs.
    d: [[f64; LANES]; 3],
    dist2: [f64; LANES],
    sum: [f64; LANES],
    dv: [[f64; LANES]; 3],
    wr: [[f64; LANES]; 3],
    /// Kinematics.
    overlap: [f64; LANES],
    rate: [f64; LANES],
    normal: [[f64; LANES]; 3],
    v_t: [[f64; LANES]; 3],
    /// History: δmax and the spring displacement.
    max_overlap: [f64; LANES],
    spring: [[f64; LANES]; 3],
    /// Pair constants: k1, the two damping laws (constant, factor, m*), 8G*√R*.
    k1: [f64; LANES],
    damp_n: [[f64; LANES]; 3],
    damp_t: [[f64; LANES]; 3],
    prefactor: [f64; LANES],
    /// Outputs: total normal force (> 0 repulsive) and tangential force on i [N].
    force_n: [f64; LANES],
    force_t: [[f64; LANES]; 3],
}

impl Default for Batch {
    fn default() -> Self {
        let one = [1.0; LANES];
        let d = [[0.0; LANES], one, one];
        Self {
            len: 0,
            d: [one, [0.0; LANES], [0.0; LANES]],
            dist2: one,
            sum: [2.0; LANES],
            dv: [[0.0; LANES]; 3],
            wr: [[0.0; LANES]; 3],
            overlap: one,
            rate: [0.0; LANES],
            normal: [one, [0.0; LANES], [0.0; LANES]],
            v_t: [[0.0; LANES]; 3],
            max_overlap: one,
            spring: [[0.0; LANES]; 3],
            k1: one,
            damp_n: d,
            damp_t: d,
            prefactor: one,
            force_n: [0.0; LANES],
            force_t: [[0.0; LANES]; 3],
        }
    }
}

fn get(a: &[[f64; LANES]; 3], c: usize) -> DVec3 {
    DVec3::new(a[0][c], a[1][c], a[2][c])
}

fn set(a: &mut [[f64; LANES]; 3], c: usize, v: DVec3) {
    (a[0][c], a[1][c], a[2][c]) = (v.x, v.y, v.z);
}

fn set_damping(a: &mut [[f64; LANES]; 3], c: usize, d: &DampingConstants) {
    (a[0][c], a[1][c], a[2][c]) = (d.constant, d.factor, d.m_star);
}

/// [`DampingConstants::coefficient`] of lane `c` at stiffness `s`, without a branch
/// (both sides are computed, one is kept: the same bits).
#[inline(always)]
fn damping(a: &[[f64; LANES]; 3], c: usize, s: f64) -> f64 {
    let root = a[1][c] * (s * a[2][c]).sqrt();
    if a[1][c] == 0.0 { a[0][c] } else { root }
}

impl Batch {
    /// True when no lane is free.
    pub fn is_full(&self) -> bool {
        self.len == LANES
    }

    /// Contacts in the batch.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when the batch holds no contact.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Frees every lane (the next [`Self::push`] fills lane 0).
    pub fn clear(&mut self) {
        self.len = 0;
    }

    /// Adds a contact with its history and pair constants; returns its lane.
    pub fn push(&mut self, g: &Geometry, state: &ContactState, k: &LawConstants) -> usize {
        let c = self.len;
        debug_assert!(c < LANES && g.dist2 < g.sum * g.sum);
        set(&mut self.d, c, g.d);
        self.dist2[c] = g.dist2;
        self.sum[c] = g.sum;
        set(&mut self.dv, c, g.dv);
        set(&mut self.wr, c, g.wr);
        self.max_overlap[c] = state.normal.max_overlap;
        set(&mut self.spring, c, state.shear_spring);
        self.k1[c] = k.normal.k1;
        set_damping(&mut self.damp_n, c, &k.damping_normal);
        set_damping(&mut self.damp_t, c, &k.damping_tangential);
        self.prefactor[c] = k.mindlin_prefactor;
        self.len += 1;
        c
    }

    /// Evaluates every lane: the steps of [`super::evaluate`] for this law. On x86_64
    /// with AVX2 the loops run four lanes per instruction (chosen at run time; no
    /// fused multiply–add, so the bits are those of the scalar build).
    pub fn evaluate(&mut self, law: &ContactLaw, dt: f64) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2 (checked just above).
            return unsafe { self.evaluate_avx2(law, dt) };
        }
        self.evaluate_lanes(law, dt);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn evaluate_avx2(&mut self, law: &ContactLaw, dt: f64) {
        self.evaluate_lanes(law, dt);
    }

    // One lane index across many arrays: the form the loop vectoriser takes.
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    fn evaluate_lanes(&mut self, law: &ContactLaw, dt: f64) {
        let (mu, clip) = (law.tangential.friction, law.damping.limit_force);
        let mut k_t = [0.0; LANES];
        for c in 0..LANES {
            // Normal, overlap and contact-point velocity (bulk/forces.rs pair path).
            let dist = self.dist2[c].sqrt();
            let n = get(&self.d, c) / dist;
            let (dv, wr) = (get(&self.dv, c), get(&self.wr, c));
            let kin = Kinematics::of_spheres(self.sum[c] - dist, n, dv, wr, DVec3::ZERO);
            self.overlap[c] = kin.overlap;
            self.rate[c] = kin.overlap_rate;
            set(&mut self.normal, c, n);
            set(&mut self.v_t, c, kin.tangential_velocity);
        }
        for c in 0..LANES {
            // Hertz (normal/hertz.rs): f = k1 δ·√δ, S_n = 1.5 k1 √δ; Mindlin k_t.
            let d = self.overlap[c];
            // f64::max for overlaps that are not NaN (δ > 0 here).
            let m = self.max_overlap[c];
            self.max_overlap[c] = if d > m { d } else { m };
            let sd = d.sqrt();
            let s_n = 1.5 * self.k1[c] * sd;
            let damping = damping(&self.damp_n, c, s_n) * self.rate[c];
            let normal = self.k1[c] * (d * sd) + damping;
            self.force_n[c] = if clip && normal < 0.0 { 0.0 } else { normal };
            k_t[c] = self.prefactor[c] * sd;
        }
        for c in 0..LANES {
            // Total-displacement spring (tangential.rs `update_displacement`).
            let (n, v_t) = (get(&self.normal, c), get(&self.v_t, c));
            let limit = mu * self.force_n[c].abs();
            let s = get(&self.spring, c) + v_t * dt;
            let s = s - n * s.dot(n);
            let force = -k_t[c] * s;
            let f2 = force.length_squared();
            let sliding = f2 > limit * limit;
            let ratio = limit / f2.sqrt();
            set(&mut self.spring, c, if sliding { s * ratio } else { s });
            let damped = force - damping(&self.damp_t, c, k_t[c]) * v_t;
            set(
                &mut self.force_t,
                c,
                if sliding { force * ratio } else { damped },
            );
        }
    }

    /// Unit normal of lane `c`.
    pub fn normal(&self, c: usize) -> DVec3 {
        get(&self.normal, c)
    }

    /// Writes lane `c`'s history into `state` (δmax, previous overlap, count,
    /// spring) and returns its (normal, tangential) force on i [N]. A lane whose
    /// overlap came out ≤ 0 (|d|² just below the radius sum squared, round-off)
    /// separates as [`super::evaluate`] does: history reset, no force.
    pub fn finish(&self, c: usize, state: &mut ContactState) -> (f64, DVec3) {
        if self.overlap[c] <= 0.0 {
            state.reset();
            return (0.0, DVec3::ZERO);
        }
        let h = &mut state.normal;
        h.max_overlap = self.max_overlap[c];
        h.prev_overlap = self.overlap[c];
        h.evaluations += 1;
        state.shear_spring = get(&self.spring, c);
        (self.force_n[c], get(&self.force_t, c))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::{Body, Material, PairParams, Rolling, evaluate};

    fn law() -> ContactLaw {
        let mut law = ContactLaw::hertz_mindlin(0.4, 0.55, Rolling::default());
        law.tangential.spring = TangentialSpring::TotalDisplacement;
        law
    }

    fn constants(law: &ContactLaw) -> LawConstants {
        let m = Material {
            youngs_modulus_pa: 3.6e6,
            poisson_ratio: 0.38,
            density_kg_m3: 1251.0,
        };
        let s = Body::Sphere {
            radius_m: 0.0025,
            material: m,
        };
        law.constants(PairParams::mix(&s, &s))
    }

    /// A deterministic spread of contacts: light and deep overlaps, approaching
    /// and separating, springs from fresh to far past the Coulomb limit.
    fn contact(i: usize) -> (Geometry, ContactState) {
        let f = |k: usize| ((i * 7919 + k * 104_729) % 1000) as f64 / 1000.0;
        let n = DVec3::new(f(1) - 0.5, f(2) - 0.5, f(3) + 0.1).normalize();
        let sum = 0.005;
        let d = n * (sum - 1e-6 - f(8) * 2e-4);
        let g = Geometry {
            d,
            dist2: d.length_squared(),
            sum,
            dv: DVec3::new(f(4) - 0.5, f(5) - 0.5, f(6) - 0.5) * 0.3,
            wr: DVec3::new(f(7) - 0.5, f(14) - 0.5, f(15) - 0.5) * 0.01,
        };
        let mut st = ContactState::default();
        st.normal.max_overlap = f(9) * 2e-4;
        st.shear_spring = DVec3::new(f(10) - 0.5, f(11) - 0.5, f(12) - 0.5) * f(13) * 1e-4;
        st.normal.evaluations = 3;
        (g, st)
    }

    /// The scalar path of bulk/forces.rs: kinematics, then [`evaluate`].
    fn reference(
        g: &Geometry,
        st: &mut ContactState,
        law: &ContactLaw,
        k: &LawConstants,
    ) -> (f64, DVec3) {
        let dist = g.dist2.sqrt();
        let n = g.d / dist;
        let kin = Kinematics::of_spheres(g.sum - dist, n, g.dv, g.wr, DVec3::ZERO);
        let f = evaluate(law, k, &kin, st, None, 5e-5);
        (f.normal, f.tangential)
    }

    #[test]
    fn the_batch_gives_the_bits_of_evaluate() {
        let law = law();
        assert!(batchable(&law));
        let k = constants(&law);
        let mut cases: Vec<_> = (0..200).map(contact).collect();
        // |d|² one ulp below the radius sum squared: touching by the squared
        // distance, overlap 0 after the root (the general law separates it).
        let (mut edge, st) = cases[0];
        edge.dist2 = f64::from_bits((edge.sum * edge.sum).to_bits() - 1);
        cases.push((edge, st));
        let (mut sliding, mut separated) = (0, 0);
        for chunk in cases.chunks(13) {
            let mut b = Batch::default();
            for (g, st) in chunk {
                b.push(g, st, &k);
            }
            // The portable loops and the path chosen at run time (AVX2 here) alike.
            let mut portable = b.clone();
            portable.evaluate_lanes(&law, 5e-5);
            b.evaluate(&law, 5e-5);
            for (c, (g, st)) in chunk.iter().enumerate() {
                let mut portable_state = *st;
                let p = portable.finish(c, &mut portable_state);
                let mut want_state = *st;
                let (normal, tangential) = reference(g, &mut want_state, &law, &k);
                let mut got_state = *st;
                let got = b.finish(c, &mut got_state);
                assert_eq!(got.0.to_bits(), normal.to_bits(), "normal, case {c}");
                assert_eq!(got.1, tangential, "tangential, case {c}");
                assert_eq!(got_state, want_state, "history, case {c}");
                assert_eq!((p.0.to_bits(), p.1), (normal.to_bits(), tangential));
                assert_eq!(portable_state, want_state);
                let limit = law.tangential.friction * normal.abs();
                sliding +=
                    usize::from(normal > 0.0 && tangential.length() >= limit * (1.0 - 1e-12));
                separated += usize::from(want_state == ContactState::default());
            }
        }
        // Both Coulomb branches and the round-off separation were exercised.
        assert!(sliding > 10 && sliding < 190, "{sliding} sliding of 201");
        assert_eq!(separated, 1);
    }

    #[test]
    fn only_the_plain_hertz_mindlin_twin_is_batchable() {
        let mut law = law();
        law.tangential.spring = TangentialSpring::Incremental;
        assert!(!batchable(&law));
        let mut law = self::law();
        law.rolling.model = RollingModel::Cdt;
        assert!(!batchable(&law));
    }
}
