//! Two laws evaluated for a batch of contacts at once: Hertz–Mindlin with the
//! total-displacement spring (LIGGGHTS `model hertz tangential history`) and the
//! same tangential and damping slots under the LIGGGHTS `edinburgh` EEPA normal
//! law with surface-energy adhesion (`model edinburgh tangential history`).
//!
//! [`super::evaluate`] takes one contact at a time through its roots, divisions
//! and branches. Here each step of the law is one short, branch-free loop over
//! [`LANES`] contacts held as a structure of arrays, which the compiler vectorises
//! (four lanes per instruction with AVX2, chosen at run time; without vectors the
//! batch was measured no faster, docs/bulk.md). It performs the same floating-point
//! operations in the same order as [`super::evaluate`] (rustc never contracts to
//! FMA), so the results are the same bits (tested below against `evaluate` itself).
//! The one EEPA case the lanes do not take, a reload from the adhesive branch (it
//! lowers δp and selects the branch again), is handed back to the scalar law.

use glam::DVec3;

use super::normal::eepa::sphere_intersection_radius;
use super::normal::{Adhesion, ContactRadius, Eepa, EepaVariant, pow_inv_n, pow_n};
use super::{
    ContactLaw, ContactState, DampingConstants, FrictionLimit, Kinematics, LawConstants, NormalLaw,
    RollingModel, TangentialModel, TangentialSpring,
};

/// Contacts per batch.
pub const LANES: usize = 16;

/// True when `law` is one this module evaluates: the Hertz normal force, or the
/// LIGGGHTS EEPA ([`eepa_batchable`]), with Mindlin k_t and the total-displacement
/// spring, Coulomb on the total normal force, no rolling resistance, no add-ons
/// (damping may be any stiffness-root or constant law).
pub fn batchable(law: &ContactLaw) -> bool {
    let t = &law.tangential;
    let normal = match &law.normal {
        NormalLaw::Hertz(_) => true,
        NormalLaw::Eepa(e) => eepa_batchable(e),
        _ => false,
    };
    normal
        && t.model == TangentialModel::Mindlin
        && t.spring == TangentialSpring::TotalDisplacement
        && t.friction_limit == FrictionLimit::TotalNormal
        && law.rolling.model == RollingModel::None
        && !law.is_cohesive()
}

/// The EEPA the lanes evaluate: the `liggghts` variant with surface-energy
/// adhesion at the geometric contact radius (`fixKc off`), n = X = 1.5, λp > 0.
fn eepa_batchable(e: &Eepa) -> bool {
    e.variant == EepaVariant::Liggghts
        && matches!(e.adhesion, Adhesion::SurfaceEnergy(_))
        && e.contact_radius == ContactRadius::Geometric
        && e.n == 1.5
        && e.x == 1.5
        && e.lambda_p > 0.0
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

/// What a sphere–wall contact brings to the batch: the overlap and unit normal of
/// the wall's closest point (`bulk::wall::WallHit`), v_i − v_wall [m/s] and R_i ω_i
/// [m/s] (the inputs of [`Kinematics::of_spheres`] on the scalar wall path).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallGeometry {
    /// Overlap δ > 0 [m].
    pub overlap: f64,
    /// Unit normal from the sphere's centre towards the wall.
    pub normal: DVec3,
    /// v_i − v_wall [m/s].
    pub dv: DVec3,
    /// R_i ω_i [m/s].
    pub wr: DVec3,
}

/// Up to [`LANES`] touching contacts, one lane each: sphere–sphere contacts
/// ([`Batch::push`]) or sphere–wall contacts ([`Batch::push_wall`]), not both at
/// once. Unused lanes hold harmless values and are ignored.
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
    /// History: δmax and the spring displacement; EEPA also δp, the previous
    /// overlap and k_adh.
    max_overlap: [f64; LANES],
    spring: [[f64; LANES]; 3],
    plastic_overlap: [f64; LANES],
    prev_overlap: [f64; LANES],
    k_adh: [f64; LANES],
    /// Pair constants: k1, the two damping laws (constant, factor, m*), 8G*√R*;
    /// EEPA also k2, λp^(1/n) and the two radii.
    k1: [f64; LANES],
    k2: [f64; LANES],
    plastic_ratio: [f64; LANES],
    radius_i: [f64; LANES],
    radius_j: [f64; LANES],
    /// Address of the `LawConstants` each lane's constants were copied from (0:
    /// none). A batch lives inside one pair stage, whose constants do not change.
    constants_of: [usize; LANES],
    /// Lanes left to the scalar law (an EEPA reload from the adhesive branch).
    scalar: [bool; LANES],
    /// The last evaluation was EEPA (its δp and k_adh go back to the history).
    eepa: bool,
    /// The lanes hold wall contacts: overlap and normal are given, not derived
    /// from the centres.
    walls: bool,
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
            plastic_overlap: [0.5; LANES],
            prev_overlap: one,
            k_adh: [0.0; LANES],
            k1: one,
            k2: [2.0; LANES],
            plastic_ratio: [0.5; LANES],
            radius_i: one,
            radius_j: one,
            constants_of: [0; LANES],
            scalar: [false; LANES],
            eepa: false,
            walls: false,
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

    /// Adds a contact with its history and pair constants; returns its lane. A lane
    /// recognises constants by their address, so the constants a batch was given
    /// must not change while the batch lives (the pair stage's table does not).
    pub fn push(&mut self, g: &Geometry, state: &ContactState, k: &LawConstants) -> usize {
        let c = self.len;
        debug_assert!(c < LANES && g.dist2 < g.sum * g.sum);
        debug_assert!(
            c == 0 || !self.walls,
            "sphere and wall contacts in one batch"
        );
        self.walls = false;
        set(&mut self.d, c, g.d);
        self.dist2[c] = g.dist2;
        self.sum[c] = g.sum;
        self.push_motion(g.dv, g.wr, state, k)
    }

    /// [`Batch::push`] for a sphere–wall contact (a batch holds one kind at a time).
    pub fn push_wall(&mut self, g: &WallGeometry, state: &ContactState, k: &LawConstants) -> usize {
        let c = self.len;
        debug_assert!(c < LANES && g.overlap > 0.0);
        debug_assert!(
            c == 0 || self.walls,
            "sphere and wall contacts in one batch"
        );
        self.walls = true;
        self.overlap[c] = g.overlap;
        set(&mut self.normal, c, g.normal);
        self.push_motion(g.dv, g.wr, state, k)
    }

    /// The velocities, history and constants of the next lane.
    #[inline(always)]
    fn push_motion(
        &mut self,
        dv: DVec3,
        wr: DVec3,
        state: &ContactState,
        k: &LawConstants,
    ) -> usize {
        let c = self.len;
        set(&mut self.dv, c, dv);
        set(&mut self.wr, c, wr);
        let h = &state.normal;
        self.max_overlap[c] = h.max_overlap;
        self.plastic_overlap[c] = h.plastic_overlap;
        self.prev_overlap[c] = h.prev_overlap;
        set(&mut self.spring, c, state.shear_spring);
        // The lane keeps the constants of the species pair it last held (one
        // species pair: written once per batch's lifetime).
        let address = std::ptr::from_ref(k) as usize;
        if self.constants_of[c] != address {
            self.constants_of[c] = address;
            self.set_constants(c, k);
        }
        self.len += 1;
        c
    }

    /// Writes the pair constants of lane `c`.
    fn set_constants(&mut self, c: usize, k: &LawConstants) {
        self.k1[c] = k.normal.k1;
        self.k2[c] = k.normal.k2;
        self.plastic_ratio[c] = k.normal.plastic_ratio;
        self.radius_i[c] = k.pair.radius_i;
        self.radius_j[c] = k.pair.radius_j.unwrap_or(0.0);
        set_damping(&mut self.damp_n, c, &k.damping_normal);
        set_damping(&mut self.damp_t, c, &k.damping_tangential);
        self.prefactor[c] = k.mindlin_prefactor;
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

    #[inline(always)]
    fn evaluate_lanes(&mut self, law: &ContactLaw, dt: f64) {
        self.eepa = matches!(law.normal, NormalLaw::Eepa(_));
        self.geometry_lanes();
        let mut k_t = [0.0; LANES];
        match &law.normal {
            NormalLaw::Eepa(e) => self.eepa_lanes(e, law.damping.limit_force, &mut k_t),
            _ => self.hertz_lanes(law.damping.limit_force, &mut k_t),
        }
        self.tangential_lanes(law, dt, &k_t);
    }

    // One lane index across many arrays: the form the loop vectoriser takes.
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    fn geometry_lanes(&mut self) {
        if !self.walls {
            for c in 0..LANES {
                // Normal and overlap from the centres (bulk/forces.rs pair path).
                let dist = self.dist2[c].sqrt();
                set(&mut self.normal, c, get(&self.d, c) / dist);
                self.overlap[c] = self.sum[c] - dist;
            }
        }
        for c in 0..LANES {
            // Contact-point velocity (bulk/forces.rs pair and wall paths).
            let (dv, wr) = (get(&self.dv, c), get(&self.wr, c));
            let n = get(&self.normal, c);
            let kin = Kinematics::of_spheres(self.overlap[c], n, dv, wr, DVec3::ZERO);
            self.rate[c] = kin.overlap_rate;
            set(&mut self.v_t, c, kin.tangential_velocity);
        }
    }

    /// Hertz (normal/hertz.rs): f = k1 δ·√δ, S_n = 1.5 k1 √δ; Mindlin k_t; the
    /// normal damping and the `limit_force` clip of [`super::evaluate`].
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    fn hertz_lanes(&mut self, clip: bool, k_t: &mut [f64; LANES]) {
        self.scalar = [false; LANES];
        for c in 0..LANES {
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
    }

    /// LIGGGHTS `edinburgh` with surface energy Δγ (normal/eepa.rs
    /// `plastic_overlap_law`, note §1.4): δp ← max(δp, λp^(1/n) δ); loading while
    /// k2(δⁿ − δpⁿ) ≥ k1δⁿ; else k_adh from f_min = 1.5πΔγa at the intersection
    /// radius a(δp), capped at ½k2δpⁿ, and the k2 line or the adhesive branch
    /// −k_adh δ^X. Then S_n = n k1 δ^(n−1), damping and the clip as in
    /// [`super::evaluate`]. A reload from the adhesive branch is left to the scalar
    /// law (`scalar`). n = X = 1.5 ([`eepa_batchable`]).
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    fn eepa_lanes(&mut self, e: &Eepa, clip: bool, k_t: &mut [f64; LANES]) {
        let Adhesion::SurfaceEnergy(dgamma) = e.adhesion else {
            unreachable!("eepa_batchable admits surface-energy adhesion only")
        };
        let f0 = e.f0_n;
        let clip = clip && f0 == 0.0;
        let (mut dn, mut dpn, mut f_unload) = ([0.0; LANES], [0.0; LANES], [0.0; LANES]);
        let (mut loading, mut capped) = ([false; LANES], [false; LANES]);
        let (mut f_min, mut base) = ([0.0; LANES], [0.0; LANES]);
        for c in 0..LANES {
            let d = self.overlap[c];
            let (p, q) = (self.plastic_overlap[c], self.plastic_ratio[c] * d);
            let dp = if q > p { q } else { p };
            self.plastic_overlap[c] = dp;
            dn[c] = pow_n(d, 1.5);
            dpn[c] = pow_n(dp, 1.5);
            f_unload[c] = self.k2[c] * (dn[c] - dpn[c]);
            loading[c] = f_unload[c] >= self.k1[c] * dn[c];
            // A wall (radius_j 0): a = 0, no adhesion (`EepaVariant::contact_radius`).
            let a = sphere_intersection_radius(self.radius_i[c], self.radius_j[c], dp);
            let a = if self.radius_j[c] == 0.0 { 0.0 } else { a };
            f_min[c] = 1.5 * std::f64::consts::PI * dgamma * a;
            capped[c] = f_min[c] > 0.5 * self.k2[c] * dpn[c];
            base[c] = dpn[c] - f_min[c] / self.k2[c];
        }
        // δ_min = (δpⁿ − f_min/k2)^(1/n): a cube root (a library call, so its own
        // loop), only where the k2 line needs it.
        let mut d_min = [0.0; LANES];
        for c in 0..self.len {
            if !loading[c] && !capped[c] {
                d_min[c] = pow_inv_n(base[c], 1.5);
            }
        }
        for c in 0..LANES {
            let (d, dp) = (self.overlap[c], self.plastic_overlap[c]);
            let (f_min, d_min) = if capped[c] {
                (0.5 * self.k2[c] * dpn[c], 0.5 * dp)
            } else {
                (f_min[c], d_min[c])
            };
            let k_adh = if d_min > 0.0 {
                f_min / pow_n(d_min, 1.5)
            } else {
                0.0
            };
            let f_adh = -k_adh * dn[c];
            let on_k2_line = f_unload[c] > f_adh;
            self.scalar[c] = !loading[c] && !on_k2_line && d > self.prev_overlap[c];
            let k_adh = if loading[c] { 0.0 } else { k_adh };
            let f_hys = if loading[c] {
                self.k1[c] * dn[c]
            } else if on_k2_line {
                f_unload[c]
            } else {
                f_adh
            };
            self.k_adh[c] = k_adh;
            self.max_overlap[c] = dp / self.plastic_ratio[c];
            let sd = d.sqrt();
            let s_n = 1.5 * self.k1[c] * sd;
            let damping = damping(&self.damp_n, c, s_n) * self.rate[c];
            let normal = (f_hys + f0) + damping;
            self.force_n[c] = if clip && normal < 0.0 && k_adh == 0.0 {
                0.0
            } else {
                normal
            };
            k_t[c] = self.prefactor[c] * sd;
        }
    }

    /// Total-displacement spring (tangential.rs `update_displacement`), Coulomb on
    /// the total normal force, tangential damping while sticking.
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    fn tangential_lanes(&mut self, law: &ContactLaw, dt: f64, k_t: &[f64; LANES]) {
        let mu = law.tangential.friction;
        for c in 0..LANES {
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
    /// spring; δp and k_adh under EEPA) and returns its (normal, tangential) force
    /// on i [N]. A lane whose overlap came out ≤ 0 (|d|² just below the radius sum
    /// squared, round-off) separates as [`super::evaluate`] does: history reset, no
    /// force. `None`: the lane is left to the scalar law, `state` is untouched.
    pub fn finish(&self, c: usize, state: &mut ContactState) -> Option<(f64, DVec3)> {
        if self.overlap[c] <= 0.0 {
            state.reset();
            return Some((0.0, DVec3::ZERO));
        }
        if self.scalar[c] {
            return None;
        }
        let h = &mut state.normal;
        h.max_overlap = self.max_overlap[c];
        h.prev_overlap = self.overlap[c];
        h.evaluations += 1;
        if self.eepa {
            h.plastic_overlap = self.plastic_overlap[c];
            h.k_adh = self.k_adh[c];
            // The lanes keep no cache: a scalar evaluation of this contact recomputes.
            h.k_adh_current = false;
        }
        state.shear_spring = get(&self.spring, c);
        Some((self.force_n[c], get(&self.force_t, c)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::{Body, Branch, ContactForce, Material, PairParams, Rolling, evaluate};

    fn law() -> ContactLaw {
        let mut law = ContactLaw::hertz_mindlin(0.4, 0.55, Rolling::default());
        law.tangential.spring = TangentialSpring::TotalDisplacement;
        law
    }

    /// LIGGGHTS `edinburgh tangential history` of the compression bench, f0 given.
    fn eepa_law(f0_n: f64) -> ContactLaw {
        let mut law = crate::protocol::dense_compression::law();
        if let NormalLaw::Eepa(e) = &mut law.normal {
            e.f0_n = f0_n;
        }
        law
    }

    /// Two species pairs (a lane keeps the constants it last held: they must follow
    /// the contact).
    fn constants(law: &ContactLaw) -> [LawConstants; 2] {
        let m = Material {
            youngs_modulus_pa: 3.6e6,
            poisson_ratio: 0.38,
            density_kg_m3: 1251.0,
        };
        let s = |radius_m| Body::Sphere {
            radius_m,
            material: m,
        };
        // Unequal radii: the intersection radius of EEPA is not symmetric in round-off.
        [(0.003, 0.002), (0.0025, 0.0025)]
            .map(|(a, b)| law.constants(PairParams::mix(&s(a), &s(b))))
    }

    /// A deterministic spread of contacts: light and deep overlaps, approaching
    /// and separating, springs from fresh to far past the Coulomb limit; for EEPA
    /// plastic overlaps from below the virgin line to above the overlap (loading,
    /// k2 line, adhesive branch, reload from it) and previous overlaps on both sides.
    fn contact(i: usize) -> (Geometry, ContactState) {
        let f = |k: usize| ((i * 7919 + k * 104_729) % 1000) as f64 / 1000.0;
        let n = DVec3::new(f(1) - 0.5, f(2) - 0.5, f(3) + 0.1).normalize();
        let sum = 0.005;
        let overlap = 1e-6 + f(8) * 2e-4;
        let d = n * (sum - overlap);
        let g = Geometry {
            d,
            dist2: d.length_squared(),
            sum,
            dv: DVec3::new(f(4) - 0.5, f(5) - 0.5, f(6) - 0.5) * 0.3,
            wr: DVec3::new(f(7) - 0.5, f(14) - 0.5, f(15) - 0.5) * 0.01,
        };
        let mut st = ContactState::default();
        st.normal.max_overlap = f(9) * 2e-4;
        st.normal.plastic_overlap = overlap * 1.6 * f(16);
        st.normal.prev_overlap = overlap * (0.99 + 0.02 * f(17));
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
    ) -> ContactForce {
        let dist = g.dist2.sqrt();
        let n = g.d / dist;
        let kin = Kinematics::of_spheres(g.sum - dist, n, g.dv, g.wr, DVec3::ZERO);
        evaluate(law, k, &kin, st, None, 5e-5)
    }

    /// Lane `c` of each batch (from history `st`) gives the forces and history of
    /// the scalar law, bit for bit; a lane left to the scalar law leaves `st` as is.
    fn assert_lanes_match(
        batches: [&Batch; 2],
        c: usize,
        st: &ContactState,
        (want, want_state): (&ContactForce, &ContactState),
    ) {
        for lanes in batches {
            let mut got_state = *st;
            match lanes.finish(c, &mut got_state) {
                Some((normal, tangential)) => {
                    assert_eq!(normal.to_bits(), want.normal.to_bits(), "normal, {c}");
                    assert_eq!(tangential, want.tangential, "tangential, case {c}");
                    assert_eq!(got_state, *want_state, "history, case {c}");
                    // The lanes keep no k_adh cache: a later scalar evaluation recomputes.
                    assert!(!got_state.normal.k_adh_current, "no cache after lanes, {c}");
                }
                None => assert_eq!(got_state, *st, "scalar lane {c} untouched"),
            }
        }
    }

    /// What the cases went through.
    #[derive(Debug, Default)]
    struct Seen {
        sliding: usize,
        separated: usize,
        scalar: usize,
        branches: Vec<Branch>,
    }

    /// Runs 200 cases and a round-off separation through the batch (portable loops
    /// and the path chosen at run time, AVX2 here) and through [`evaluate`], and
    /// asserts the same bits for every lane the batch keeps; a lane it leaves to
    /// the scalar law must leave the history untouched.
    fn assert_bits_of_evaluate(law: &ContactLaw) -> Seen {
        assert!(batchable(law));
        let pairs = constants(law);
        let mut cases: Vec<_> = (0..200).map(contact).collect();
        // |d|² one ulp below the radius sum squared: touching by the squared
        // distance, overlap 0 after the root (the general law separates it).
        let (mut edge, st) = cases[0];
        edge.dist2 = f64::from_bits((edge.sum * edge.sum).to_bits() - 1);
        cases.push((edge, st));
        let mut seen = Seen::default();
        let pair_of = |i: usize| &pairs[usize::from(i % 3 == 1)];
        // One batch for all chunks, as in the pair stage; 13 of 16 lanes, so each
        // lane sees both species pairs.
        let mut b = Batch::default();
        for (n, chunk) in cases.chunks(13).enumerate() {
            b.clear();
            for (c, (g, st)) in chunk.iter().enumerate() {
                b.push(g, st, pair_of(13 * n + c));
            }
            let mut portable = b.clone();
            portable.evaluate_lanes(law, 5e-5);
            b.evaluate(law, 5e-5);
            for (c, (g, st)) in chunk.iter().enumerate() {
                let mut want_state = *st;
                let want = reference(g, &mut want_state, law, pair_of(13 * n + c));
                assert_lanes_match([&b, &portable], c, st, (&want, &want_state));
                let mut probe = *st;
                seen.scalar += usize::from(b.finish(c, &mut probe).is_none());
                let limit = law.tangential.friction * want.normal.abs();
                let slides = want.tangential.length() >= limit * (1.0 - 1e-12);
                seen.sliding += usize::from(want.normal != 0.0 && slides);
                seen.separated += usize::from(want_state == ContactState::default());
                seen.branches.extend(want.branch);
            }
        }
        assert_eq!(seen.separated, 1, "the round-off separation");
        seen
    }

    #[test]
    fn the_batch_gives_the_bits_of_evaluate() {
        let seen = assert_bits_of_evaluate(&law());
        // Both Coulomb branches were exercised; Hertz needs no scalar lane.
        assert!(seen.sliding > 10 && seen.sliding < 190, "{seen:?}");
        assert_eq!(seen.scalar, 0);
    }

    #[test]
    fn eepa_lanes_give_the_bits_of_evaluate_on_every_branch() {
        for f0 in [0.0, -1e-3] {
            let seen = assert_bits_of_evaluate(&eepa_law(f0));
            let count = |b: Branch| seen.branches.iter().filter(|&&x| x == b).count();
            let k2 = count(Branch::Unloading) + count(Branch::Reloading);
            let (loading, adhesive) = (count(Branch::Loading), count(Branch::Adhesive));
            assert!(loading > 10 && k2 > 10 && adhesive > 10, "{seen:?}");
            assert!(seen.sliding > 10 && seen.sliding < 190, "{seen:?}");
            // Reloads from the adhesive branch are left to the scalar law.
            assert!(seen.scalar > 0, "{seen:?}");
        }
    }

    /// Wall lanes against the scalar wall path (bulk/forces.rs `wall_load`): the
    /// given overlap and normal, v_i − v_wall, R_i ω_i + 0, the sphere–wall
    /// constants (no second radius: no EEPA adhesion at a wall).
    fn assert_wall_bits_of_evaluate(law: &ContactLaw) -> Seen {
        let m = Material {
            youngs_modulus_pa: 3.6e6,
            poisson_ratio: 0.38,
            density_kg_m3: 1251.0,
        };
        let sphere = Body::Sphere {
            radius_m: 0.0025,
            material: m,
        };
        let wall = law.constants(PairParams::mix(&sphere, &Body::Wall { material: m }));
        let mut seen = Seen::default();
        let mut b = Batch::default();
        let cases: Vec<_> = (0..200).map(contact).collect();
        for chunk in cases.chunks(LANES) {
            b.clear();
            let walls: Vec<_> = chunk
                .iter()
                .map(|(g, st)| {
                    let dist = g.dist2.sqrt();
                    let w = WallGeometry {
                        overlap: g.sum - dist,
                        normal: g.d / dist,
                        dv: g.dv,
                        wr: g.wr + DVec3::ZERO * 0.0,
                    };
                    b.push_wall(&w, st, &wall);
                    w
                })
                .collect();
            let mut portable = b.clone();
            portable.evaluate_lanes(law, 5e-5);
            b.evaluate(law, 5e-5);
            for (c, (w, (_, st))) in walls.iter().zip(chunk).enumerate() {
                let kin = Kinematics::of_spheres(w.overlap, w.normal, w.dv, w.wr, DVec3::ZERO);
                let mut want_state = *st;
                let want = evaluate(law, &wall, &kin, &mut want_state, None, 5e-5);
                assert_eq!((b.normal(c), portable.normal(c)), (w.normal, w.normal));
                assert_lanes_match([&b, &portable], c, st, (&want, &want_state));
                let limit = law.tangential.friction * want.normal.abs();
                seen.sliding += usize::from(want.tangential.length() >= limit * (1.0 - 1e-12));
                seen.branches.extend(want.branch);
            }
        }
        seen
    }

    #[test]
    fn wall_lanes_give_the_bits_of_the_scalar_wall_law() {
        let seen = assert_wall_bits_of_evaluate(&law());
        assert!(seen.sliding > 10 && seen.sliding < 190, "{seen:?}");
        for f0 in [0.0, -1e-3] {
            let seen = assert_wall_bits_of_evaluate(&eepa_law(f0));
            let count = |b: Branch| seen.branches.iter().filter(|&&x| x == b).count();
            let k2 = count(Branch::Unloading) + count(Branch::Reloading);
            assert!(count(Branch::Loading) > 10 && k2 > 10, "{seen:?}");
        }
    }

    #[test]
    fn eepa_pull_off_cap_is_exercised() {
        // f_min = 1.5πΔγa above ½k2δpⁿ (note §1.4): light plastic overlaps.
        let law = eepa_law(0.0);
        let [k, _] = constants(&law);
        let NormalLaw::Eepa(e) = law.normal else {
            unreachable!()
        };
        let capped = (0..200)
            .map(contact)
            .filter(|(_, st)| {
                let dp = st.normal.plastic_overlap;
                let a = sphere_intersection_radius(k.pair.radius_i, k.pair.radius_j.unwrap(), dp);
                let Adhesion::SurfaceEnergy(dg) = e.adhesion else {
                    unreachable!()
                };
                1.5 * std::f64::consts::PI * dg * a > 0.5 * k.normal.k2 * pow_n(dp, 1.5)
            })
            .count();
        assert!(capped > 5 && capped < 195, "{capped} capped of 200");
    }

    #[test]
    fn only_the_plain_twins_are_batchable() {
        let mut law = law();
        law.tangential.spring = TangentialSpring::Incremental;
        assert!(!batchable(&law));
        let mut law = self::law();
        law.rolling.model = RollingModel::Cdt;
        assert!(!batchable(&law));
        for change in [
            |e: &mut Eepa| e.variant = EepaVariant::Thakur,
            |e: &mut Eepa| e.adhesion = Adhesion::Fixed(1e3),
            |e: &mut Eepa| e.contact_radius = ContactRadius::Hertz,
            |e: &mut Eepa| e.n = 1.0,
            |e: &mut Eepa| e.x = 1.0,
            |e: &mut Eepa| e.lambda_p = 0.0,
        ] {
            let mut law = eepa_law(0.0);
            let NormalLaw::Eepa(e) = &mut law.normal else {
                unreachable!()
            };
            change(e);
            assert!(!batchable(&law), "{law:?}");
        }
    }
}
